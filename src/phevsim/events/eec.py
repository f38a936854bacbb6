"""The on-road Emissions & Energy Consumption event and its metrics.

The event (cycle ``eec``): to-track, 3 city/highway periods, an 1083 s key-off soak, 4 periods,
from-track; 10 875 s; started at 100 % SOC with the emissions trailer, CD until the SOC reaches the
CS switch, then CS. Metric definitions (all per km of distance driven in the phase):

* ``cd_range_km``: distance driven until the CD -> CS switch (the whole event if it never switches).
* ``cd_battery_energy_kwh``: net battery (terminal) energy out over CD; ``cd_fuel_l``: fuel over CD.
* ``cs_fuel_lge_per_100km``: CS fuel energy in litres of gasoline equivalent (8.90 kWh/Lge) per 100 km.
* ``total_range_km`` = CD range + CS range on the tank, CS range = tank [Lge] / CS fuel [Lge/km].
* UF = SAE J2841 utility factor of the CD range in miles (fleet or multi-day curve).
* ``uf_fuel_lge_per_100km`` = UF * CD fuel + (1 - UF) * CS fuel (Lge/100 km), also in Wh/km.
* AC electric energy = battery energy / charger efficiency (73 %); ``uf_ac_electric_wh_per_km`` =
  UF * CD AC Wh/km + (1 - UF) * CS AC Wh/km (CS net battery energy is usually negative: the pack was
  recharged by the engine, a credit).
* ``uf_total_wh_per_km`` = UF-weighted fuel Wh/km + UF-weighted AC electric Wh/km.
* ``uf_wtw_petroleum_wh_per_km`` = fuel Wh/km x petroleum factor of the fuel + AC Wh/km x grid factor;
  ``uf_wtw_ghg_g_per_km`` likewise with the g CO2e/kWh factors (data/energy_factors.yaml).
* per city/highway period: SOC used (percentage points), trace miss (% of the period's driving time
  with |v - v_target| > 2 mph), distance.
"""
from __future__ import annotations


from ..vehicle import config as cfgmod
from ..vehicle import measured
from ..components.charger import ac_energy_j
from ..cycles import load_cycle
from ..errors import InputError
from ..vehicle import plausibility as plaus
from .metrics import (charge_corrected_fuel_j, energy_factors, epa_label_electric, epa_label_mpg,
                      net_energy_pct_of_fuel, uf_weighted, utility_factor)
from ..core.simulate import load_vehicle, simulate
from ..units import J_PER_KWH, J_PER_LGE, KWH_PER_LGE, MPH_TO_MPS, j_to_wh, km_to_mi, m_to_km

EEC_SOC0 = 1.0
# The on-road driver's speed bias [%]: tuned (docs/calibration.md, `phevsim calibrate eec`) so that the
# thesis drives the same share of its schedule as the measured vehicle drove of the event's (the
# measured-figures file: distance_mi driven of event_schedule_mi scheduled).
EEC_DRIVER_SPEED_BIAS_PCT = -0.95
MEASURED_DISTANCE_MI = measured.value("distance_mi")
EVENT_SCHEDULE_MI = measured.value("event_schedule_mi")


def eec_vehicle(vehicle=cfgmod.DEFAULT_VEHICLE, overrides=None, trailer: bool = True) -> cfgmod.VehicleConfig:
    """The vehicle as driven on the event: with the emissions trailer (unless ``trailer`` is false)
    and, where the vehicle file and overrides leave ``driver.speed_bias_pct`` unset, the on-road
    driver's tuned speed bias. The event always pulls the trailer: an override of ``trailer.enabled``
    is refused (``trailer=False`` / ``--no-trailer`` drives without it)."""
    if "trailer.enabled" in cfgmod.parse_overrides(overrides):
        raise InputError("--set trailer.enabled: the E&EC event sets the emissions trailer itself; "
                         "use --no-trailer to drive it without")
    veh = load_vehicle(vehicle, overrides)
    event = {"trailer.enabled": bool(trailer)}
    if veh.driver.speed_bias_pct is None:
        event["driver.speed_bias_pct"] = EEC_DRIVER_SPEED_BIAS_PCT
    return load_vehicle(veh, event)


def period_table(result) -> list[dict]:
    df = result.timeseries
    t = df.time_s.to_numpy()
    rows = []
    for name, a, b in result.cycle.segments:
        m = (t >= a) & (t <= b)
        seg = df[m]
        if seg.empty:
            continue
        drive = seg.target_speed_mps > 0
        miss = drive & ((seg.speed_mps - seg.target_speed_mps).abs() > 2 * MPH_TO_MPS)
        rows.append({"segment": name, "start_s": a, "end_s": b,
                     "soc_used_pct": 100.0 * float(seg.soc.iloc[0] - seg.soc.iloc[-1]),
                     "trace_miss_pct": 100.0 * float(miss.sum()) / max(int(drive.sum()), 1),
                     "distance_km": m_to_km(float(seg.distance_m.iloc[-1] - seg.distance_m.iloc[0])),
                     "fuel_l": float(seg.fuel_rate_gps.sum()) * result.output_dt_s / 1000.0
                     / result.vehicle.engine.fuel.density_kg_per_l,
                     "motor_max_temp_c": float(seg.motor_temp_c.max()),
                     "mode_end": int(seg["mode"].iloc[-1])})
    return rows


def eec_metrics(result, uf_curve: str = "fleet", factors: str = "ecocar_reference", tank_l: float | None = None) -> dict:
    """The event's metrics from its result; ``tank_l`` defaults to the vehicle's ``engine.fuel.tank_l``."""
    s = result.summary
    a = result.account
    veh = result.vehicle
    fuel = veh.engine.fuel
    total_km = s["distance_km"]
    switched = s["cd_cs_switch_distance_km"] is not None
    # never switched: all the distance driven in CD (a PHEV that never depleted), or none (a vehicle
    # held in CS, e.g. the conventional stock preset)
    cd_km = s["cd_cs_switch_distance_km"] if switched else m_to_km(a("cd_distance_m"))
    cs_km = m_to_km(a("cs_distance_m"))
    cd_batt_j = a("cd_battery_net")
    cs_batt_j = a("cs_battery_net")
    cd_fuel_j, cs_fuel_j = a("cd_fuel"), a("cs_fuel")
    lge = lambda j: j / J_PER_LGE  # noqa: E731
    cd_fuel_lge_100 = 100.0 * lge(cd_fuel_j) / cd_km if cd_km > 0 else 0.0
    cs_per_km = cs_km * 1000.0 >= plaus.MIN_DISTANCE_PER_KM_M
    cs_fuel_lge_100 = 100.0 * lge(cs_fuel_j) / cs_km if cs_per_km else None
    # the CS part's net energy change (SAE J1711's NEC: its charge x the nominal voltage), from the SOC at the
    # switch (or at the start, a run held in CS) to the end
    from ..components import controller as ctl
    from .metrics import net_energy_change_kwh
    soc_cs0 = float(result.controller_state[ctl.S_SWITCH_SOC]) if switched else result.soc0
    cs_nec_j = net_energy_change_kwh(veh, soc_cs0, s["soc_end"]) * J_PER_KWH if cs_km > 0 else 0.0
    cs_nec = net_energy_pct_of_fuel(cs_nec_j, cs_fuel_j)
    cs_corr_j = charge_corrected_fuel_j(cs_fuel_j, cs_nec_j)
    cs_fuel_corr_100 = 100.0 * lge(cs_corr_j) / cs_km if (cs_per_km and cs_corr_j is not None) else None
    if tank_l is None:
        tank_l = fuel.tank_l
    tank_lge = tank_l * fuel.density_kg_per_l * fuel.lower_heating_value_j_per_kg / J_PER_LGE
    cs_range = tank_lge / (cs_fuel_lge_100 / 100.0) if cs_fuel_lge_100 else None
    uf = utility_factor(km_to_mi(cd_km), uf_curve)
    chg = veh.charger
    wh_km = lambda j, km: j_to_wh(j) / km if km > 0 else 0.0  # noqa: E731
    cd_ac = wh_km(ac_energy_j(chg, cd_batt_j), cd_km)
    cs_ac = wh_km(ac_energy_j(chg, cs_batt_j), cs_km)
    cd_fuel_wh = wh_km(cd_fuel_j, cd_km)
    cs_fuel_wh = wh_km(cs_fuel_j, cs_km)
    f = energy_factors(factors)
    fk = "e85" if fuel.name.upper().startswith("E85") else "gasoline"
    uf_fuel_wh = uf_weighted(uf, cd_fuel_wh, cs_fuel_wh)
    uf_ac = uf_weighted(uf, cd_ac, cs_ac)
    periods = period_table(result)
    ch = [p for p in periods if p["segment"].startswith("city_highway")]
    m = {
        "vehicle": veh.name,
        "trailer": veh.trailer.enabled,
        "distance_km": total_km,
        "distance_mi": km_to_mi(total_km),
        "cycle_distance_km": s["cycle_distance_km"],
        "trace_miss_pct": s["trace_miss_pct"],
        "trace_miss_s": s["trace_miss_s"],
        "mean_abs_speed_error_cd_mph": s["mean_abs_speed_error_cd_mph"],
        "mean_abs_speed_error_cs_mph": s["mean_abs_speed_error_cs_mph"],
        "cd_cs_switch_time_s": s["cd_cs_switch_time_s"],
        "cd_cs_switch_soc": veh.controller.cs_switch_soc if switched else None,
        "cd_range_km": cd_km,
        "cd_range_mi": km_to_mi(cd_km),
        "cd_battery_energy_kwh": cd_batt_j / J_PER_KWH,
        "cd_battery_wh_per_mi": j_to_wh(cd_batt_j) / km_to_mi(cd_km) if cd_km > 0 else None,
        "cd_fuel_l": cd_fuel_j / (fuel.lower_heating_value_j_per_kg * fuel.density_kg_per_l),
        "cd_fuel_lge_per_100km": cd_fuel_lge_100,
        "cs_distance_km": cs_km,
        "cs_fuel_l": cs_fuel_j / (fuel.lower_heating_value_j_per_kg * fuel.density_kg_per_l),
        "cs_fuel_lge_per_100km": cs_fuel_lge_100,
        "cs_battery_net_kwh": cs_batt_j / J_PER_KWH,
        "cs_net_energy_pct_of_fuel": cs_nec,
        "cs_charge_balanced": None if cs_nec is None else abs(cs_nec) <= plaus.NEC_LIMIT_PCT,
        "cs_fuel_lge_per_100km_corrected": cs_fuel_corr_100,
        "tank_l": tank_l,
        "tank_lge": tank_lge,
        "cs_range_km": cs_range,
        "total_range_km": cd_km + cs_range if cs_range is not None else None,
        "uf_curve": uf_curve,
        "utility_factor": uf,
        "uf_fuel_lge_per_100km": 100.0 * uf_fuel_wh / (1000.0 * KWH_PER_LGE),
        "uf_fuel_wh_per_km": uf_fuel_wh,
        "uf_ac_electric_wh_per_km": uf_ac,
        "uf_total_wh_per_km": uf_fuel_wh + uf_ac,
        "uf_wtw_petroleum_wh_per_km": uf_fuel_wh * f[fk]["petroleum_wh_per_wh"] + uf_ac * f["grid"]["petroleum_wh_per_wh"],
        "uf_wtw_ghg_g_per_km": (uf_fuel_wh * f[fk]["ghg_g_per_kwh"] + uf_ac * f["grid"]["ghg_g_per_kwh"]) / 1000.0,
        "energy_factors": factors,
        "soc_used_pct": [p["soc_used_pct"] for p in ch],
        "trace_miss_pct_per_period": [p["trace_miss_pct"] for p in ch],
        "periods": periods,
        "fuel_total_l": s["fuel_l"],
        "motor_max_temp_c": s["motor_max_temp_c"],
        "inverter_max_temp_c": s["inverter_max_temp_c"],
        "motor_derated_s": s["motor_derated_s"],
        "motor_shutdowns": s["motor_shutdowns"],
        "motor_fault_s": s["motor_fault_s"],
        "audit_residual_pct": s["audit_residual_pct"],
    }
    m["uf_method"] = "cd_range"   # the headline uf_* figures: UF(CD range) x CD + (1 - UF) x CS
    m["uf_j1711"] = j1711_uf_weighting(result, uf_curve, factors)
    # the run's warnings, but its whole-run charge balance: the event's CS part is checked instead
    m["warnings"] = ([w for w in s["warnings"] if w["code"] != "charge_not_balanced"]
                     + plaus.check_charge_balance("cs_fuel_lge_per_100km", cs_nec))
    return m


def j1711_uf_weighting(result, uf_curve: str = "fleet", factors: str = "ecocar_reference") -> dict:
    """The UF weighting as SAE J1711 weights a charge-depleting test, cycle by cycle (metrics.uf_cycle_weights),
    the event's driving segments taken as its cycles: each segment up to and including the one in which the
    controller switches to CS (the transition cycle, counted as charge depleting as J1711 counts it) weighted
    by its own UF increment, the CS figure (the segments after it) by 1 - UF(R_CDC). Per segment: fuel
    [Lge/100 km] and AC electric energy [Wh/km] (battery energy / charger efficiency); the weighted fuel, AC
    electric and total energy, and the WTW petroleum and GHG of them. A vehicle that never switches: every
    segment is charge depleting (no CS figure); a vehicle held in CS: all CS (UF 0)."""
    from .metrics import uf_cycle_weights
    df = result.timeseries
    t = df.time_s.to_numpy()
    dt = result.output_dt_s
    veh = result.vehicle
    fuel = veh.engine.fuel
    switch = result.summary["cd_cs_switch_time_s"]
    held_cs = switch is None and int(df["mode"].iloc[0]) == 1
    segs = []
    for name, a, b in result.cycle.segments:
        m = (t > a) & (t <= b)
        dist_km = m_to_km(float(df.distance_m[m].iloc[-1] - df.distance_m[(t <= a)].iloc[-1])) if m.any() else 0.0
        fuel_j = float(df.fuel_rate_gps[m].sum()) * dt / 1000.0 * fuel.lower_heating_value_j_per_kg
        batt_j = float(df.battery_power_kw[m].sum()) * dt * 1000.0
        segs.append({"segment": name, "start_s": a, "end_s": b, "distance_km": dist_km, "fuel_j": fuel_j, "battery_j": batt_j})
    driven = [s for s in segs if s["distance_km"] > 0.01]
    if held_cs:
        n_cd = 0
    elif switch is None:
        n_cd = len(driven)
    else:
        n_cd = next((i + 1 for i, s in enumerate(driven) if s["end_s"] >= switch), len(driven))
    ends_mi, d = [], 0.0
    for s in driven:
        d += km_to_mi(s["distance_km"])
        ends_mi.append(d)
    w_cd, w_cs = uf_cycle_weights(ends_mi, n_cd, uf_curve) if n_cd else ([], 1.0)
    chg = veh.charger
    f = energy_factors(factors)
    fk = "e85" if fuel.name.upper().startswith("E85") else "gasoline"

    def per_km(j, km):
        return j_to_wh(j) / km if km > 0 else 0.0
    cs = driven[n_cd:]
    cs_km = sum(s["distance_km"] for s in cs)
    cs_fuel = per_km(sum(s["fuel_j"] for s in cs), cs_km)
    cs_ac = per_km(ac_energy_j(chg, sum(s["battery_j"] for s in cs)), cs_km)
    if not cs:
        w_cs = 0.0 if n_cd else w_cs
    rows = []
    fuel_wh = ac_wh = 0.0
    for j, s in enumerate(driven):
        cd = j < n_cd
        fw, aw = per_km(s["fuel_j"], s["distance_km"]), per_km(ac_energy_j(chg, s["battery_j"]), s["distance_km"])
        w = w_cd[j] if cd else None
        if cd:
            fuel_wh += w * fw
            ac_wh += w * aw
        rows.append({"segment": s["segment"], "mode": "cd" if cd else "cs", "transition": cd and j == n_cd - 1 and switch is not None,
                     "end_mi": ends_mi[j], "uf_weight": w, "fuel_lge_per_100km": 100.0 * fw / (1000.0 * KWH_PER_LGE),
                     "ac_electric_wh_per_km": aw})
    fuel_wh += w_cs * cs_fuel
    ac_wh += w_cs * cs_ac
    return {"method": "SAE J1711 cycle-by-cycle: each CD cycle (through the transition cycle) by its UF increment, "
                      "CS by 1 - UF(R_CDC); the event's segments as cycles",
            "uf_curve": uf_curve, "r_cdc_mi": ends_mi[n_cd - 1] if n_cd else 0.0,
            "uf_r_cdc": 1.0 - w_cs if (n_cd and cs) else (1.0 if n_cd else 0.0),
            "cs_weight": w_cs, "uf_fuel_lge_per_100km": 100.0 * fuel_wh / (1000.0 * KWH_PER_LGE),
            "uf_fuel_wh_per_km": fuel_wh, "uf_ac_electric_wh_per_km": ac_wh, "uf_total_wh_per_km": fuel_wh + ac_wh,
            "uf_wtw_petroleum_wh_per_km": fuel_wh * f[fk]["petroleum_wh_per_wh"] + ac_wh * f["grid"]["petroleum_wh_per_wh"],
            "uf_wtw_ghg_g_per_km": (fuel_wh * f[fk]["ghg_g_per_kwh"] + ac_wh * f["grid"]["ghg_g_per_kwh"]) / 1000.0,
            "cycles": rows}


def run_eec(vehicle=cfgmod.DEFAULT_VEHICLE, overrides=None, fault=None, trailer: bool = True, uf_curve: str = "fleet",
            factors: str = "ecocar_reference", dt_s: float = 0.01, progress=None):
    """Simulate the whole E&EC event; returns (metrics, result)."""
    veh = eec_vehicle(vehicle, overrides, trailer)
    res = simulate(veh, load_cycle("eec"), dt_s=dt_s, soc0=EEC_SOC0, fault=fault, progress=progress)
    return eec_metrics(res, uf_curve, factors), res


FOUR_CYCLE = (("505", 0.29), ("hwfet", 0.12), ("us06_city", 0.14), ("us06_highway", 0.45))


def four_cycle(vehicle=cfgmod.DEFAULT_VEHICLE, overrides=None, dt_s: float = 0.01) -> dict:
    """EcoCAR 4-cycle: 505, HWFET, US06 city, US06 highway weighted 0.29/0.12/0.14/0.45, for CD
    (electric, from 90 % SOC) and CS (from the CS target SOC, controller forced to CS). A vehicle
    held in CS (``controller.mode: cs``, e.g. the stock car) has no CD figures (null). Each CS row has
    its charge balance (net battery energy in % of the fuel energy) and its charge-corrected fuel
    (metrics.CHARGE_CORRECTION_EFFICIENCY); the weighted figures both ways; EPA label-adjusted figures
    where the cycle has a label equation (505: city, HWFET: highway)."""
    veh = load_vehicle(vehicle, overrides)
    cs_veh = load_vehicle(veh, {"controller.mode": "cs"})
    has_cd = veh.controller.mode != "cs"
    rows = []
    warnings = []
    cd_wh = cs_lge = cs_lge_corr = cs_wh = 0.0
    for name, w in FOUR_CYCLE:
        c = load_cycle(name)
        rcd = simulate(veh, c, dt_s=dt_s, soc0=0.9) if has_cd else None
        rcs = simulate(cs_veh, c, dt_s=dt_s, soc0=veh.controller.cs_target_soc)
        scs = rcs.summary
        d_cs = scs["distance_km"]
        from .metrics import net_energy_change_kwh
        nec_j = net_energy_change_kwh(cs_veh, scs["soc_start"], scs["soc_end"]) * J_PER_KWH   # J1711's NEC
        nec = net_energy_pct_of_fuel(nec_j, scs["fuel_energy_kwh"] * J_PER_KWH)
        corr_j = charge_corrected_fuel_j(scs["fuel_energy_kwh"] * J_PER_KWH, nec_j)
        cd_elec = rcd.summary["electric_wh_per_km"] if has_cd else None
        row = {"cycle": name, "weight": w,
               "cd_electric_wh_per_km": cd_elec,
               "cd_electric_wh_per_km_label": (epa_label_electric(cd_elec)
                                               if name in ("505", "hwfet") and has_cd else None),
               "cd_trace_miss_pct": rcd.summary["trace_miss_pct"] if has_cd else None,
               "cs_fuel_lge_per_100km": 100.0 * scs["fuel_lge"] / d_cs,
               "cs_net_energy_pct_of_fuel": nec,
               "cs_fuel_lge_per_100km_corrected": (100.0 * corr_j / J_PER_LGE / d_cs if corr_j is not None else None),
               "cs_fuel_mpg_label": epa_label_mpg(scs["fuel_mpg_corrected"] or scs["fuel_mpg"],
                                                  {"505": "city", "hwfet": "highway"}.get(name, "")),
               "cs_electric_wh_per_km": scs["battery_net_kwh"] * 1000.0 / d_cs,
               "cs_trace_miss_pct": scs["trace_miss_pct"]}
        rows.append(row)
        for src, r in (("CD", rcd), ("CS", rcs)):
            if r is not None:
                warnings += [dict(x, message=f"{name} {src}: {x['message']}") for x in r.summary["warnings"]
                             if x["code"] != "charge_not_balanced"]
        warnings += [dict(x, message=f"{name} CS: {x['message']}")
                     for x in plaus.check_charge_balance("cs_fuel_lge_per_100km", nec)]
        if has_cd:
            cd_wh += w * row["cd_electric_wh_per_km"]
        cs_lge += w * row["cs_fuel_lge_per_100km"]
        cs_lge_corr = (cs_lge_corr + w * row["cs_fuel_lge_per_100km_corrected"]
                       if cs_lge_corr is not None and row["cs_fuel_lge_per_100km_corrected"] is not None else None)
        cs_wh += w * row["cs_electric_wh_per_km"]
    return {"vehicle": veh.name, "cycles": rows, "cd_electric_wh_per_km": cd_wh if has_cd else None,
            "cd_ac_electric_wh_per_km": cd_wh / veh.charger.efficiency if has_cd else None,
            "cs_fuel_lge_per_100km": cs_lge, "cs_fuel_lge_per_100km_corrected": cs_lge_corr,
            "cs_electric_wh_per_km": cs_wh, "warnings": warnings}
