"""The calibrate command: re-runs a calibration against the measured figures."""
from __future__ import annotations

import json
import sys
from typing import Optional

import typer

from .common import JsonOpt, app, emit_json, guarded, out
from ..errors import InputError
from ..reporting.jsonsafe import clean


@app.command()
@guarded
def calibrate(what: str = typer.Argument(..., help="pttr | table | performance | eec | driver | energy"),
              vehicle: Optional[str] = typer.Option(None, "--vehicle", "-v",
                                                    help="performance, eec, energy: preset or YAML file (default "
                                                         "thesis, whose calibrations these are); pttr, table: pttr"),
              as_json: bool = JsonOpt):
    """Re-run a calibration against the measured figures and print the tuned values and residuals.

    pttr: every tuning of the complete model (the motor's losses, the launch, the event's CD energy), the values
    found beside the preset's; table: the tuned-parameter table docs/calibration.md carries (Markdown);
    performance, eec, driver, energy: the reference model's (thesis's) calibrations."""
    from ..calibration import calibrate as calibration
    if what == "driver" and vehicle is not None:
        raise InputError("calibrate driver --vehicle: the pedal map is tuned on the original preset (the "
                         "reference's 7.6 % trace miss); --vehicle does not apply")
    if what in ("pttr", "table"):
        if vehicle not in (None, "pttr"):
            raise InputError(f"calibrate {what} --vehicle {vehicle}: the complete model's calibration is the pttr "
                             "preset's; for a vehicle of your own, `phevsim study` calibrates on the same engine")
        if what == "table":
            if as_json:
                emit_json({"rows": calibration.tuned_parameter_rows("pttr")})
            else:
                sys.stdout.write(calibration.tuned_parameter_table("pttr"))
            return
        result = calibration.calibrate_complete("pttr")
    else:
        vehicle = vehicle or "thesis"
        if what == "performance":
            result = calibration.calibrate_performance(vehicle)
        elif what == "eec":
            result = calibration.calibrate_eec(vehicle)
        elif what == "driver":
            result = calibration.calibrate_pedal_map()
        elif what == "energy":
            result = calibration.energy_gap(vehicle)
        else:
            raise InputError(f"calibrate {what!r}: choose pttr, table, performance, eec, driver or energy")
    if as_json:
        emit_json(result)
    else:
        out.print_json(json.dumps(clean(result)))
