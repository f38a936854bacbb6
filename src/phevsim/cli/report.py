"""The report command: a self-contained HTML validation report."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from ..errors import InputError
from .common import JsonOpt, SetOpt, VehicleOpt, app, emit_json, guarded, out
from .validation import (CycleOpt, DataOpt, FilterOpt, MapOpt, OffsetOpt, SegmentsOpt, _check_offset,
                         _eec_progress)


@app.command()
@guarded
def report(vehicle: str = VehicleOpt, set_: Optional[List[str]] = SetOpt,
           out_dir: Path = typer.Option(..., "--out", help="directory of the report (writes DIR/index.html)"),
           force: bool = typer.Option(False, "--force", help="overwrite an existing DIR/index.html"),
           data: Optional[Path] = DataOpt, map_: Optional[Path] = MapOpt, cycle: Optional[str] = CycleOpt,
           segments: Optional[str] = SegmentsOpt, filter_: Optional[str] = FilterOpt, offset: Optional[float] = OffsetOpt,
           dt: float = typer.Option(0.01, "--dt", help="simulation time step, in s"),
           study: Optional[Path] = typer.Option(None, "--study", help="a design study's folder (phevsim study "
                                                "--out DIR): its analyses and plots as the report's last section"),
           as_json: bool = JsonOpt):
    """Self-contained HTML validation report (scoreboard, performance and E&EC tables, energy audit,
    trace-following plots, the comparison with a measured log given with --data/--map, and a design
    study's section given with --study)."""
    from ..reporting.report import build_report
    if data is None and (cycle is not None or filter_ is not None or offset is not None or segments is not None):
        raise InputError("--cycle/--segments/--filter/--offset: only with a measured log (--data FILE)")
    _check_offset(offset)
    segments = segments or "auto"
    if as_json:
        r = build_report(vehicle, set_, out_dir, force, data, map_, cycle, segments, filter_, offset, dt,
                         study=study)
    else:
        with _eec_progress() as prog:
            task = prog.add_task(f"report: E&EC {vehicle}", total=1.0)
            r = build_report(vehicle, set_, out_dir, force, data, map_, cycle, segments, filter_, offset, dt,
                             eec_progress=lambda d, n: prog.update(task, completed=d / n), study=study)
    if as_json:
        emit_json({k: r[k] for k in ("report", "figures", "bytes", "vehicle", "scoreboard")})
        return
    out.print(f"wrote {r['report']} ({r['figures']} figures, {r['bytes'] / 1e6:.1f} MB)")
