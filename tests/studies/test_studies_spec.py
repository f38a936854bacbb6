"""Study files: a bad one gets one line naming the file and the key, exit 2; the output keys a study
accepts are the keys the events really return."""
import textwrap

import pytest
from typer.testing import CliRunner

import phevsim
from phevsim.cli import app
from phevsim.studies import StudyError, load_study
from phevsim.studies import spec as specmod

runner = CliRunner()

GOOD = """\
name: t
vehicle: thesis
events: [{type: cycle, cycle: udds, dt_s: 0.1}]
outputs: [udds.fuel_kg]
inputs:
  chassis.mass_kg: {low: 2100, high: 2400}
sampling: {method: lhs, samples: 4, seed: 1}
"""


def write(tmp_path, text, name="study.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def one_line_error(*args):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("phevsim: error:"), r.stderr
    return lines[0]


@pytest.mark.parametrize("old,new,words", [
    ("seed: 1}", "seed: 1, colour: red}", ["sampling.colour", "unknown field"]),
    ("name: t\n", "name: t\nbogus: 1\n", ["bogus", "unknown field"]),
    ("{low: 2100, high: 2400}", "{dist: gamma, low: 2100, high: 2400}", ["inputs.chassis.mass_kg.dist",
                                                                          "unknown distribution 'gamma'"]),
    ("{low: 2100, high: 2400}", "{low: 2500, high: 2400}", ["inputs.chassis.mass_kg.low", "not below the upper"]),
    ("{low: 2100, high: 2400}", "{low: 2100, high: 2400, sd: 3}", ["inputs.chassis.mass_kg.sd", "not a parameter"]),
    ("{low: 2100, high: 2400}", "{dist: normal, mean: 2200}", ["inputs.chassis.mass_kg.sd", "needs mean, sd"]),
    ("{low: 2100, high: 2400}", "{dist: normal, mean: 2200, sd: -1}", ["inputs.chassis.mass_kg.sd", "above 0"]),
    ("{low: 2100, high: 2400}", "{dist: triangular, low: 1, mode: 5, high: 3}", ["inputs.chassis.mass_kg.mode"]),
    ("{low: 2100, high: 2400}", "{dist: discrete, values: [1, 2], weights: [1]}", ["inputs.chassis.mass_kg.weights"]),
    ("chassis.mass_kg:", "chassis.mass_gg:", ["inputs.chassis.mass_gg", "no field 'chassis.mass_gg'"]),
    ("chassis.mass_kg:", "chassis:", ["inputs.chassis", "a section, not a field"]),
    ("chassis.mass_kg:", "advancements.warp_drive:", ["inputs.advancements.warp_drive", "no advancement"]),
    ("[udds.fuel_kg]", "[udds.fuel_gallons]", ["outputs[0]", "no output 'fuel_gallons'"]),
    ("[udds.fuel_kg]", "[hwfet.fuel_kg]", ["outputs[0]", "no event named 'hwfet'"]),
    ("[udds.fuel_kg]", "[]", ["outputs", "at least one output"]),
    ("{type: cycle, cycle: udds, dt_s: 0.1}", "{type: drag_race}", ["events[0].type", "'drag_race'"]),
    ("{type: cycle, cycle: udds, dt_s: 0.1}", "{type: cycle, cycle: nowhere}", ["events[0].cycle", "no such"]),
    ("{type: cycle, cycle: udds, dt_s: 0.1}", "{type: cycle, cycle: udds, dt: 0.1}", ["events[0].dt", "unknown field"]),
    ("{type: cycle, cycle: udds, dt_s: 0.1}", "{type: performance, mode: sideways}", ["events[0].mode"]),
    ("method: lhs", "method: quasi", ["sampling.method", "'quasi'"]),
    ("vehicle: thesis", "vehicle: no_such_car", ["vehicle", "no such preset"]),
    ("seed: 1}", "seed: 1}\nanalysis: [fourier]", ["analysis[0]", "'fourier'"]),
    ("seed: 1}", "seed: 1}\nanalysis: [sobol]", ["sampling.method", "saltelli"]),
    ("seed: 1}", "seed: 1}\nanalysis: [pareto]", ["pareto", "objectives"]),
])
def test_a_bad_study_file_gets_one_line_naming_the_file_and_the_key(tmp_path, old, new, words):
    assert old in GOOD
    p = write(tmp_path, GOOD.replace(old, new))
    line = one_line_error("study", p, "--out", tmp_path / "out")
    assert str(p) in line, line
    for w in words:
        assert w in line, line
    assert not (tmp_path / "out").exists()   # nothing ran, nothing was written


def test_a_good_study_file_loads(tmp_path):
    s = load_study(write(tmp_path, GOOD))
    assert s.outputs == ["udds.fuel_kg"] and s.input_paths == ["chassis.mass_kg"] and s.method == "lhs"


def test_not_yaml_and_not_a_mapping(tmp_path):
    assert "not valid YAML" in one_line_error("study", write(tmp_path, "name: [t\n"))
    assert "a study file is a YAML mapping" in one_line_error("study", write(tmp_path, "- 1\n"))
    assert "no such study file" in one_line_error("study", tmp_path / "missing.yaml")


def test_calibration_file_checks(tmp_path):
    base = """\
    name: c
    vehicle: thesis
    calibrate:
      parameters: {motor.peak_torque_nm: {low: 300, high: 400}}
      fit: [accel_0_60_motor_s]
      held_out: [accel_0_60_hybrid_s]
      budget: {evaluations: 10}
    """
    load_study(write(tmp_path, base))
    for old, new, word in [("low: 300", "low: 500", "calibrate.parameters.motor.peak_torque_nm.low"),
                           ("[accel_0_60_motor_s]", "[top_speed]", "calibrate.fit[0]"),
                           ("[accel_0_60_hybrid_s]", "[accel_0_60_motor_s]", "calibrate.held_out"),
                           ("motor.peak_torque_nm:", "controller.mode:", "is a number"),
                           ("{evaluations: 10}", "{}", "calibrate.budget")]:
        with pytest.raises(StudyError, match=word.replace("[", r"\[").replace("]", r"\]")):
            load_study(write(tmp_path, base.replace(old, new)))


def _numeric_keys(d):
    return {k for k, v in d.items() if not k.endswith("_balanced")
            and (v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)))}


def test_the_event_keys_are_the_keys_the_events_return():
    from phevsim.events.eec import eec_metrics, eec_vehicle, four_cycle
    from phevsim.events.performance import run_performance
    r = phevsim.simulate("thesis", "udds", dt_s=0.1)
    assert set(specmod.CYCLE_KEYS) == _numeric_keys(r.summary) - {"dt_s"}
    figs, _ = run_performance("thesis", "hybrid", dt_s=0.05)
    assert set(specmod.PERFORMANCE_KEYS) == _numeric_keys(figs)
    m = eec_metrics(phevsim.simulate(eec_vehicle("thesis"), phevsim.load_cycle("eec_city_highway"), dt_s=0.1,
                                     soc0=1.0))
    assert set(specmod.EEC_KEYS) == _numeric_keys(m)
    assert set(specmod.EEC_LIST_KEYS) <= set(m)
    assert set(specmod.FOUR_CYCLE_KEYS) == _numeric_keys(four_cycle("thesis", dt_s=0.1))
