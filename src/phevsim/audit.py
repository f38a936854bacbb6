"""Energy flow audit (docs/spec.md, 14. Energy audit): per component, energy in and out split into positive (driving,
source -> wheels) and negative (back-driven, wheels -> source) flow, losses, and efficiency each way;
road load split into positive and negative energy; and the closure

    sources - sinks - losses - change of stored energy = residual   (reported in % of the positive
    tractive energy the cycle required at the wheels)

Sources are fuel and the battery's stored energy (plus, booked separately so that it shows, any
energy the bus drew beyond the pack's limit); sinks are aerodynamic drag, rolling resistance, parasitic drag,
friction brakes and accessories; losses are every component's (in - out, the HV wiring's I²R among them)
and the battery's internal loss; stored energy is kinetic (with the rotating parts) and potential (grade). The heat rejected by
the thermal model is the same energy as the motor and inverter losses, so it is kept as its own
account and not counted again.
"""
from __future__ import annotations

from dataclasses import dataclass

from .accounts import A
from .units import J_PER_KWH, m_to_km


@dataclass
class FlowRow:
    component: str
    in_pos_kwh: float
    in_neg_kwh: float
    out_pos_kwh: float
    out_neg_kwh: float

    @property
    def loss_kwh(self):
        return (self.in_pos_kwh + self.in_neg_kwh) - (self.out_pos_kwh + self.out_neg_kwh)

    @property
    def efficiency_driving(self):
        return self.out_pos_kwh / self.in_pos_kwh if self.in_pos_kwh > 1e-9 else None

    @property
    def efficiency_backdriven(self):
        return self.in_neg_kwh / self.out_neg_kwh if self.out_neg_kwh < -1e-9 else None

    def as_dict(self):
        return {"component": self.component, "in_pos_kwh": self.in_pos_kwh, "in_neg_kwh": self.in_neg_kwh,
                "out_pos_kwh": self.out_pos_kwh, "out_neg_kwh": self.out_neg_kwh, "loss_kwh": self.loss_kwh,
                "efficiency_driving": self.efficiency_driving, "efficiency_backdriven": self.efficiency_backdriven}


class Audit:
    def __init__(self, acc, distance_m: float):
        self.acc = acc
        self.distance_km = m_to_km(distance_m)
        k = lambda name: float(acc[A[name]]) / J_PER_KWH  # noqa: E731
        self._k = k
        stored_loss = k("battery_loss")
        term_pos, term_neg = k("battery_out_pos"), k("battery_out_neg")
        loss_dis = k("battery_loss_discharging")
        loss_chg = stored_loss - loss_dis
        wl_dis, wl_chg = k("wiring_loss_discharging"), -k("wiring_loss_charging")   # both >= 0
        # battery: in = chemical energy released (discharging) or stored (charging, negative), out = its
        # terminals; the HV wiring: in = the pack's terminals, out = the bus (inverter and DC-DC)
        self.rows = [
            FlowRow("engine", k("fuel"), 0.0, k("engine_out_pos") + k("alternator_in"), k("engine_out_neg")),
            FlowRow("clutch", k("pump_in_pos"), k("pump_in_neg"), k("clutch_out_pos"), k("clutch_out_neg")),
            FlowRow("transmission", k("clutch_out_pos"), k("clutch_out_neg"), k("transmission_out_pos"),
                    k("transmission_out_neg")),
            FlowRow("front_differential", k("transmission_out_pos"), k("transmission_out_neg"),
                    k("front_diff_out_pos"), k("front_diff_out_neg")),
            FlowRow("battery", term_pos + loss_dis, term_neg + loss_chg, term_pos, term_neg),
            FlowRow("hv_wiring", term_pos, term_neg, term_pos - wl_dis, term_neg - wl_chg),
            FlowRow("inverter", k("inverter_dc_pos"), k("inverter_dc_neg"), k("motor_elec_pos"), k("motor_elec_neg")),
            FlowRow("motor", k("motor_elec_pos"), k("motor_elec_neg"), k("motor_mech_pos"), k("motor_mech_neg")),
            FlowRow("reducer", k("motor_mech_pos"), k("motor_mech_neg"), k("reducer_out_pos"), k("reducer_out_neg")),
            FlowRow("rear_differential", k("reducer_out_pos"), k("reducer_out_neg"), k("rear_diff_out_pos"),
                    k("rear_diff_out_neg")),
            FlowRow("dcdc", k("dcdc_in"), 0.0, k("accessories") - k("alternator_out"), 0.0),
            FlowRow("alternator", k("alternator_in"), 0.0, k("alternator_out"), 0.0),
            # a series hybrid's generator (with its inverter): the engine's shaft power in, the bus out
            FlowRow("generator", k("generator_in"), 0.0, k("generator_out"), 0.0),
            # the driven tyres: in, the driveline's positive work at the wheels; out, what reaches the car
            FlowRow("tyres", k("tractive_pos"), 0.0, k("tractive_pos") - k("tyre_slip"), 0.0),
        ]
        self.battery_loss_kwh = stored_loss
        self.road = {
            "tractive_pos_kwh": k("tractive_pos"), "tractive_neg_kwh": k("tractive_neg"),
            "required_pos_kwh": k("required_pos"), "required_neg_kwh": k("required_neg"),
            "aero_kwh": k("aero"), "rolling_kwh": k("rolling"), "parasitic_kwh": k("parasitic"),
            "brake_front_kwh": k("brake_front"),
            "brake_rear_kwh": k("brake_rear"), "grade_pos_kwh": k("grade_pos"), "grade_neg_kwh": k("grade_neg"),
            "kinetic_change_kwh": k("ke_end") - k("ke_start"), "shift_inertia_exchange_kwh": k("shift_exchange"),
            "accessories_kwh": k("accessories"),
        }

    @property
    def losses_kwh(self):
        return {r.component: r.loss_kwh for r in self.rows}

    @property
    def sources_kwh(self):
        return {"fuel": self._k("fuel"), "battery_stored_released": -self._k("battery_stored_change"),
                "battery_limit_shortfall": self._k("battery_unserved")}

    @property
    def sinks_kwh(self):
        r = self.road
        return {"aero": r["aero_kwh"], "rolling": r["rolling_kwh"], "parasitic": r["parasitic_kwh"],
                "brakes": r["brake_front_kwh"] + r["brake_rear_kwh"],
                "accessories": r["accessories_kwh"]}

    @property
    def stored_change_kwh(self):
        r = self.road
        return {"kinetic": r["kinetic_change_kwh"], "potential": r["grade_pos_kwh"] + r["grade_neg_kwh"],
                "engine_rotor": self._k("engine_rotor_steps") + self._k("engine_rotor_transfers")}

    @property
    def residual_kwh(self):
        losses = sum(v for k, v in self.losses_kwh.items() if k != "battery") + self.battery_loss_kwh
        losses += self.road["shift_inertia_exchange_kwh"]
        return (sum(self.sources_kwh.values()) - sum(self.sinks_kwh.values()) - losses
                - sum(self.stored_change_kwh.values()))

    @property
    def residual_pct(self):
        """The residual in % of the positive tractive energy; null below
        plausibility.MIN_TRACTIVE_FOR_PCT_KWH (a % of almost nothing says nothing)."""
        from .plausibility import MIN_TRACTIVE_FOR_PCT_KWH
        ref = self.road["required_pos_kwh"]
        return 100.0 * self.residual_kwh / ref if ref >= MIN_TRACTIVE_FOR_PCT_KWH else None

    def per_km(self, kwh):
        """Wh per km driven; null below plausibility.MIN_DISTANCE_PER_KM_M."""
        from .plausibility import MIN_DISTANCE_PER_KM_M
        return 1000.0 * kwh / self.distance_km if 1000.0 * self.distance_km >= MIN_DISTANCE_PER_KM_M else None

    def as_dict(self):
        return {
            "components": [r.as_dict() for r in self.rows],
            "battery_internal_loss_kwh": self.battery_loss_kwh,
            "road": self.road,
            "sources_kwh": self.sources_kwh,
            "sinks_kwh": self.sinks_kwh,
            "stored_change_kwh": self.stored_change_kwh,
            "losses_kwh": {**{k: v for k, v in self.losses_kwh.items() if k != "battery"},
                           "battery": self.battery_loss_kwh,
                           "shift_inertia_exchange": self.road["shift_inertia_exchange_kwh"]},
            "positive_tractive_wh_per_km": self.per_km(self.road["required_pos_kwh"]),
            "residual_kwh": self.residual_kwh,
            "audit_residual_pct": self.residual_pct,
        }
