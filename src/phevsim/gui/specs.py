"""The jobs the page asks for, from its inputs: a run of the chosen event, the HTML report or the
comparison with a measured log. Each spec is {purpose, kind, label, params (for the worker), public
(the params kept with the run)}; a wrong input raises :class:`.page.FieldError` naming it."""
from __future__ import annotations

from ..vehicle import config as cfgmod
from ..errors import InputError
from ..core.simulate import Fault
from .page import FieldError, clean_msg, number, safe_filename, strip_option


def job_spec(gui, purpose: str, s, st: dict) -> dict:
    """The job of ``purpose`` ("run", "report", "validate") for session ``s`` and the page's inputs ``st``."""
    dt = number(st["dt"], "dt", "the time step")
    if purpose == "validate":
        return _validation_spec(gui, s, st, dt)
    try:
        cfg = gui.current_vehicle(s)
    except InputError as e:
        raise FieldError("report" if purpose == "report" else "run", clean_msg(e, s.folder)) from None
    if purpose == "report":
        return _report_spec(s, cfg, dt)
    event = st["event"]
    p = {"vehicle": cfg, "dt_s": dt}
    public = {"dt_s": dt}
    if event == "cycle":
        label = _cycle_spec(gui, s, st, p, public)
    elif event == "performance":
        label = _performance_spec(st, p, public)
    elif event == "eec":
        label = _eec_spec(st, p, public)
    elif event == "four_cycle":
        label = "4-cycle"
    else:
        raise FieldError("run", f"unknown event {event!r}")
    return {"purpose": "run", "kind": event, "label": f"{cfg.name} · {label}", "params": p, "public": public}


def _report_spec(s, cfg, dt) -> dict:
    """The report of the vehicle as edited: written as a YAML file the worker reads."""
    folder = s.folder / "report"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{safe_filename(cfg.name, 'vehicle')}.yaml"
    path.write_text(cfgmod.dump_yaml(cfg), encoding="utf-8")
    return {"purpose": "report", "kind": "report", "label": f"report of {cfg.name}",
            "params": {"vehicle_file": str(path), "dt_s": dt, "tmp_dir": str(folder)}, "public": {}}


def _cycle_spec(gui, s, st, p, public) -> str:
    """A drive-cycle run's params (into ``p`` and ``public``); its label."""
    soc0 = number(st["soc0"], "soc0", "the initial SOC")
    out_dt = number(st["output_dt"], "output-dt", "the output interval", required=False)
    cyc = st["cycle"]
    label_cyc = cyc
    if isinstance(cyc, str) and cyc.startswith("upload:"):
        path = gui.store.upload_path(s.id, cyc.split(":", 1)[1])
        if path is None:
            raise FieldError("cycle", "the uploaded cycle is no longer kept: upload it again")
        cyc, label_cyc = str(path), path.stem
    fault = _fault(st["cycle_fault"], "cycle-fault")
    p.update(cycle=cyc, speed_unit=st["speed_unit"], soc0=soc0, output_dt_s=out_dt, fault=fault)
    public.update(soc0=soc0, output_dt_s=out_dt, fault=fault, cycle=label_cyc)
    return f"{label_cyc} · SOC {soc0:g}" + (f" · fault {fault}" if fault else "")


def _performance_spec(st, p, public) -> str:
    """The performance events' params (into ``p`` and ``public``); their label."""
    soc0 = number(st["soc0"], "soc0", "the initial SOC")
    launch = number(st["perf_launch"], "perf-launch", "the launch target")
    traction = "on" in (st["perf_traction"] or [])
    p.update(mode=st["perf_mode"], traction=traction, soc0=soc0, launch_target_mph=launch)
    public.update(soc0=soc0, mode=st["perf_mode"], traction=traction, launch_target_mph=launch)
    return f"performance, {st['perf_mode']}" + (", traction limit" if traction else "")


def _eec_spec(st, p, public) -> str:
    """The E&EC event's params (into ``p`` and ``public``); its label."""
    out_dt = number(st["output_dt"], "output-dt", "the output interval", required=False)
    fault = _fault(st["eec_fault"], "eec-fault")
    trailer = "on" in (st["eec_trailer"] or [])
    p.update(trailer=trailer, fault=fault, uf_curve=st["eec_uf"], factors=st["eec_factors"], output_dt_s=out_dt)
    public.update(trailer=trailer, fault=fault, uf_curve=st["eec_uf"], factors=st["eec_factors"],
                  output_dt_s=out_dt)
    return "E&EC" + ("" if trailer else " (no trailer)") + (f" · fault {fault}" if fault else "")


def _validation_spec(gui, s, st, dt) -> dict:
    """The comparison of the vehicle as edited with the uploaded log (and channel map)."""
    files = s.validation_files
    log = gui.store.upload_path(s.id, files.get("log"))
    if log is None:
        raise FieldError("val", "upload the measured log first")
    cmap = gui.store.upload_path(s.id, files.get("map"))
    try:
        cfg = gui.current_vehicle(s)
    except InputError as e:
        raise FieldError("val", clean_msg(e, s.folder)) from None
    offset = number(st["val_offset"], "val", "the offset", required=False)
    soc0 = number(st["val_soc0"], "val", "the initial SOC", required=False)
    filt = (st["val_filter"] or "").strip() or None
    p = {"vehicle": cfg, "data": str(log), "channel_map": str(cmap) if cmap else None, "cycle": st["val_cycle"],
         "segments": st["val_segments"], "filter": filt, "offset_s": offset, "soc0": soc0, "dt_s": dt}
    return {"purpose": "validate", "kind": "validate", "label": f"{cfg.name} against {log.name}", "params": p,
            "public": {}}


def _fault(text, where: str) -> str | None:
    """The motor fault typed in ``where`` (None if empty), checked as ``--fault`` takes it."""
    fault = (text or "").strip() or None
    try:
        Fault.parse(fault)
    except InputError as e:
        raise FieldError(where, strip_option(str(e))) from None
    return fault
