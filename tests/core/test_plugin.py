"""Plug-in supervisory controllers (phevsim.core.plugin): the interface leaves the car alone when the
plug-in keeps the shipped requests, the example ECMS runs and balances its charge, a bad controller
file gets one line and exit 2, and the compiled plug-in is cached by the file's content."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import phevsim
from phevsim.core import accounts as ac
from phevsim.errors import InputError

from entry_point import one_line_error

ROOT = Path(__file__).resolve().parents[2]
ECMS = ROOT / "examples" / "ecms.py"
RULE_BASED = ROOT / "examples" / "rule_based.py"
# (it creates an array: a plug-in's loop runs with numba's reference-counted memory, the shipped one without)
KEEP = ("import numpy as np\n\n\ndef control(veh, inp, out, mem):\n    scratch = np.zeros(2)\n"
        "    scratch[0] = 1.0\n    mem[0] += scratch[0]\n")


def _cli(*args, cwd=None):
    exe = Path(sys.executable).with_name("phevsim")
    return subprocess.run([str(exe), *args], capture_output=True, text=True, cwd=cwd or ROOT, timeout=1800)


def test_a_plugin_that_keeps_the_shipped_requests_changes_nothing(tmp_path):
    f = tmp_path / "keep.py"
    f.write_text(KEEP)
    cs = phevsim.load_vehicle("pttr", {"controller.mode": "cs"})   # the engine and the motor both at work
    a = phevsim.simulate(cs, "505", soc0=0.385)
    b = phevsim.simulate(cs, "505", soc0=0.385, controller=f)
    for name in ("fuel", "battery_out_pos", "battery_out_neg", "brake_front", "brake_rear", "kinetic_steps"):
        i = ac.A[name]
        assert b.accounts[i] == pytest.approx(a.accounts[i], rel=1e-9, abs=1e-6), name
    assert np.array_equal(a.timeseries.gear.to_numpy(), b.timeseries.gear.to_numpy())


def test_the_shipped_controller_is_an_implementation_of_the_interface():
    """examples/rule_based.py clears the requests it is handed and calls the shipped controller's
    controller.control from its own memory: the run is the shipped one (accounts, gears, modes), in charge
    depleting and sustaining, with the converter, engine braking and the traction limit (pttr) and without
    (thesis)."""
    for veh, cyc, soc0 in (("pttr", "udds", 0.25), ("thesis", "us06", None),
                           (phevsim.load_vehicle("pttr", {"controller.mode": "cs"}), "505", 0.385)):
        a = phevsim.simulate(veh, cyc, soc0=soc0)
        b = phevsim.simulate(veh, cyc, soc0=soc0, controller=RULE_BASED)
        assert b.accounts == pytest.approx(a.accounts, rel=1e-12, abs=1e-9), (veh, cyc)
        for ch in ("gear", "mode", "engine_on", "motor_torque_nm"):
            assert np.array_equal(a.timeseries[ch].to_numpy(), b.timeseries[ch].to_numpy()), (veh, cyc, ch)
    assert a.summary["fuel_kg"] > 0.0


def test_the_shipped_controller_reads_only_the_interface():
    """controller.control reads the declared inputs and writes the declared outputs, and the powertrain's
    controller step fills every input a plug-in reads (but the shipped requests, which plugin_requests
    adds)."""
    import inspect
    import re
    from phevsim.components import controller
    from phevsim.powertrains import through_the_road
    src = inspect.getsource(controller.control)
    inputs = {n for n, *_ in controller.INPUTS}
    read = set(re.findall(r"\binp\.(\w+)", src))
    assert read and read <= inputs, read - inputs
    assert set(re.findall(r"\bout\.(\w+) = ", src)) == {"engine_torque_nm", "motor_torque_nm", "friction_brake_n"}
    filled = set(re.findall(r"^\s+i\.(\w+) = ", inspect.getsource(through_the_road.controller_requests), re.M))
    assert filled == {n for n in inputs if not n.startswith("rule_")}, inputs ^ filled


def test_ecms_runs_closes_its_audit_and_balances_its_charge():
    """From 25 % SOC (charge depleting to the switch, then sustaining) and in a charge-sustaining run from
    the target: another strategy burns another fuel (measured: 2.84 against 2.99 kg, and 1.42 against
    1.41 kg), the audit closes, and the sustaining run is charge-balanced (SAE J1711: the net battery
    energy within 1 % of the fuel energy)."""
    shipped = phevsim.simulate("pttr", "udds", soc0=0.25)
    ecms = phevsim.simulate("pttr", "udds", soc0=0.25, controller=ECMS)
    assert abs(ecms.audit.residual_pct) <= 0.01
    f0, f1 = shipped.summary["fuel_kg"], ecms.summary["fuel_kg"]
    assert f0 > 0.0 and abs(f1 - f0) / f0 >= 0.01
    cs = phevsim.load_vehicle("pttr", {"controller.mode": "cs"})
    ecms_cs = phevsim.simulate(cs, "udds", soc0=cs.controller.cs_target_soc, controller=ECMS)
    assert abs(ecms_cs.audit.residual_pct) <= 0.01
    assert ecms_cs.summary["charge_sustaining"] and ecms_cs.summary["charge_balanced"]
    assert abs(ecms_cs.summary["net_energy_pct_of_fuel"]) <= 1.0
    assert ecms_cs.timeseries.soc.min() >= cs.controller.cs_soc_floor


@pytest.mark.parametrize("body,needle", [
    ("def control():\n    return 0.0\n", "control must take (veh, inp, out, mem)"),
    ("def step(veh, inp, out, mem):\n    pass\n", "defines no function control"),
    ("def control(veh, inp, out, mem)\n    pass\n", "line 1"),
    ("import no_such_module_here\n", "ModuleNotFoundError"),
])
def test_a_bad_file_is_refused_before_it_compiles(tmp_path, body, needle):
    f = tmp_path / "bad.py"
    f.write_text(body)
    with pytest.raises(InputError, match="controller .*bad.py") as e:
        phevsim.simulate("pttr", "505", controller=f)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_a_missing_file_is_refused(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        phevsim.simulate("pttr", "505", controller=tmp_path / "none.py")


def test_the_cli_gives_one_line_and_exit_2_for_a_wrong_signature_and_a_nan_output(tmp_path):
    sig = tmp_path / "sig.py"
    sig.write_text("def control():\n    return 0.0\n")
    r = _cli("run", "--controller", str(sig), "--cycle", "udds")
    one_line_error(r.returncode, r.stderr, "sig.py")
    nan = tmp_path / "nan.py"
    nan.write_text(ECMS.read_text().replace("return ", "return float('nan') * ", 1))
    r = _cli("run", "--controller", str(nan), "--cycle", "udds")
    one_line_error(r.returncode, r.stderr, "motor_torque_nm is not finite at t =", "nan.py")


def test_an_exception_inside_the_loop_is_one_line(tmp_path):
    f = tmp_path / "raises.py"
    f.write_text("def control(veh, inp, out, mem):\n    if inp.time_s > 5.0:\n        raise ValueError('stop here')\n")
    with pytest.raises(InputError, match=r"controller .*raises.py: .*ValueError: stop here"):
        phevsim.simulate("pttr", "505", controller=f)


def test_the_compiled_plugin_is_cached_by_the_file_content(tmp_path):
    """A second process running the same file finds its loop compiled (no compile); an edit compiles anew."""
    probe = ("import sys, phevsim, phevsim.core.plugin as p, phevsim.core.jit as j\n"
             "m = p.load(sys.argv[1]); print(j.cache_is_cold(m.run))\n"
             "phevsim.simulate('pttr', '505', controller=sys.argv[1])\n")
    f = tmp_path / "keep2.py"
    f.write_text(KEEP + f"# a file of its own: {os.getpid()} {tmp_path.name} {os.urandom(8).hex()}\n")
    env = dict(os.environ)
    first = subprocess.run([sys.executable, "-c", probe, str(f)], capture_output=True, text=True, env=env, timeout=1800)
    second = subprocess.run([sys.executable, "-c", probe, str(f)], capture_output=True, text=True, env=env, timeout=1800)
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    assert first.stdout.split()[0] == "True" and second.stdout.split()[0] == "False"
    f.write_text(KEEP + f"# edited: {os.urandom(8).hex()}\n")
    third = subprocess.run([sys.executable, "-c", "import sys, phevsim.core.plugin as p, phevsim.core.jit as j\n"
                            "print(j.cache_is_cold(p.load(sys.argv[1]).run))", str(f)],
                           capture_output=True, text=True, env=env, timeout=600)
    assert third.stdout.split()[0] == "True"


def test_the_interface_is_declared_once():
    from phevsim.core import plugin
    from phevsim.components import controller
    assert plugin.INPUT_DTYPE.names == tuple(n for n, *_ in controller.INPUTS)
    assert plugin.OUTPUT_NAMES == ("engine_torque_nm", "motor_torque_nm", "friction_brake_n", "engine_on", "gear")
    for name, _t, _i, doc in controller.INPUTS + controller.OUTPUTS:
        assert doc and name in (ROOT / "docs" / "controllers.md").read_text(), name
