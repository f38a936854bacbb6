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

The closure names no account: the rows are the components' declared ``AUDIT_ROWS`` and its terms are the
accounts by their declared role (``phevsim.core.layout``: source, loss, sink, stored; flows enter through the
rows), each added into its label with its sign. (``road`` is a view of the chassis's accounts by name, for
the tables and the GUI; the closure does not read it.)
"""
from __future__ import annotations

from dataclasses import dataclass

from .accounts import A, ACCOUNT_DECL, AUDIT_ROWS
from ..units import J_PER_KWH, m_to_km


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
        self.rows = [FlowRow(r.component, self._sum(r.in_pos), self._sum(r.in_neg), self._sum(r.out_pos),
                             self._sum(r.out_neg)) for r in AUDIT_ROWS]
        self.battery_loss_kwh = k("battery_loss")
        self.road = {
            "tractive_pos_kwh": k("tractive_pos"), "tractive_neg_kwh": k("tractive_neg"),
            "required_pos_kwh": k("required_pos"), "required_neg_kwh": k("required_neg"),
            "aero_kwh": k("aero"), "rolling_kwh": k("rolling"), "parasitic_kwh": k("parasitic"),
            "brake_front_kwh": k("brake_front"),
            "brake_rear_kwh": k("brake_rear"), "grade_pos_kwh": k("grade_pos"), "grade_neg_kwh": k("grade_neg"),
            "kinetic_change_kwh": k("ke_end") - k("ke_start"), "shift_inertia_exchange_kwh": k("shift_exchange"),
            "accessories_kwh": k("accessories"),
        }

    def _sum(self, terms: dict) -> float:
        return sum(sign * self._k(name) for name, sign in terms.items())

    def _by_role(self, role: str) -> dict:
        """{label: kWh} of the accounts declared with ``role``, each added into its label with its sign."""
        out: dict = {}
        for a in ACCOUNT_DECL.values():
            if a.role == role:
                key = a.label or a.name
                out[key] = out.get(key, 0.0) + a.sign * self._k(a.name)
        return out

    @property
    def losses_kwh(self):
        """Each row's loss (in - out), then the losses outside the rows (role loss)."""
        return {**{r.component: r.loss_kwh for r in self.rows}, **self._by_role("loss")}

    @property
    def sources_kwh(self):
        return self._by_role("source")

    @property
    def sinks_kwh(self):
        return self._by_role("sink")

    @property
    def stored_change_kwh(self):
        return self._by_role("stored")

    @property
    def residual_kwh(self):
        return (sum(self.sources_kwh.values()) - sum(self.sinks_kwh.values()) - sum(self.losses_kwh.values())
                - sum(self.stored_change_kwh.values()))

    @property
    def residual_pct(self):
        """The residual in % of the positive tractive energy; null below
        plausibility.MIN_TRACTIVE_FOR_PCT_KWH (a % of almost nothing says nothing)."""
        from ..vehicle.plausibility import MIN_TRACTIVE_FOR_PCT_KWH
        ref = self.road["required_pos_kwh"]
        return 100.0 * self.residual_kwh / ref if ref >= MIN_TRACTIVE_FOR_PCT_KWH else None

    def per_km(self, kwh):
        """Wh per km driven; null below plausibility.MIN_DISTANCE_PER_KM_M."""
        from ..vehicle.plausibility import MIN_DISTANCE_PER_KM_M
        return 1000.0 * kwh / self.distance_km if 1000.0 * self.distance_km >= MIN_DISTANCE_PER_KM_M else None

    def as_dict(self):
        return {
            "components": [r.as_dict() for r in self.rows],
            "battery_internal_loss_kwh": self.battery_loss_kwh,
            "road": self.road,
            "sources_kwh": self.sources_kwh,
            "sinks_kwh": self.sinks_kwh,
            "stored_change_kwh": self.stored_change_kwh,
            "losses_kwh": self.losses_kwh,
            "positive_tractive_wh_per_km": self.per_km(self.road["required_pos_kwh"]),
            "residual_kwh": self.residual_kwh,
            "audit_residual_pct": self.residual_pct,
        }
