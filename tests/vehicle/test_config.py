"""Vehicle files: presets, advancements, overrides, validation (README "Vehicles, presets and advancements")."""
import pytest
import yaml

import phevsim
from phevsim import InputError
from phevsim.vehicle import config as cfgmod
from phevsim.vehicle.advancements import ADVANCEMENTS

META = {"name", "description", "advancements"}


def flat(cfg) -> dict:
    """{dotted.path: value} of a resolved vehicle (lists kept whole)."""
    out = {}

    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict) and k != "advancements":
                walk(v, prefix + k + ".")
            else:
                out[prefix + k] = v
    walk(cfg.model_dump(mode="json"), "")
    return out


def changed_paths(a, b):
    fa, fb = flat(a), flat(b)
    assert fa.keys() == fb.keys()
    return {k for k in fa if fa[k] != fb[k]} - META


def governed(name, *, differing=True):
    return {p for p, (o, t) in ADVANCEMENTS[name].params.items() if not differing or o != t}


REFERENCE = [n for n, a in ADVANCEMENTS.items() if a.tier == "reference"]
COMPLETE = [n for n, a in ADVANCEMENTS.items() if a.tier == "complete"]
ALL_GOVERNED = set().union(*(governed(n) for n in REFERENCE))
COMPLETE_GOVERNED = set().union(*(governed(n) for n in COMPLETE))


@pytest.fixture(scope="module")
def thesis():
    return phevsim.load_vehicle("thesis")


@pytest.fixture(scope="module")
def original():
    return phevsim.load_vehicle("original")


@pytest.fixture(scope="module")
def pttr():
    return phevsim.load_vehicle("pttr")


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


# ------------------------------------------------------------------------------------------------ presets
def test_presets_listed_and_load():
    names = phevsim.preset_names()
    assert {"thesis", "original", "pttr", "stock"} <= set(names)
    for n in names:
        v = phevsim.load_vehicle(n)
        assert isinstance(v, phevsim.VehicleConfig)
        assert v.name == n
        assert v.description


def test_pttr_is_the_default_vehicle():
    assert phevsim.DEFAULT_VEHICLE == "pttr"
    assert phevsim.load_vehicle().name == "pttr"


def test_each_preset_has_its_tiers_on(thesis, original, pttr):
    for name in REFERENCE:
        assert thesis.advancement_on(name) and pttr.advancement_on(name), name
        assert not original.advancement_on(name), name
    for name in COMPLETE:
        assert pttr.advancement_on(name), name
        assert not thesis.advancement_on(name) and not original.advancement_on(name), name


def test_original_differs_from_thesis_exactly_in_the_advancement_parameters(thesis, original):
    assert changed_paths(thesis, original) == ALL_GOVERNED


def _pttr_calibration_paths():
    """The values pttr.yaml writes itself (its calibration and assumptions), as dotted paths."""
    from importlib import resources
    data = yaml.safe_load(resources.files("phevsim").joinpath("presets", "pttr.yaml").read_text())
    out = set()

    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, prefix + k + ".")
            else:
                out.add(prefix + k)
    walk({k: v for k, v in data.items() if k not in META | {"base"}}, "")
    return out


def test_pttr_differs_from_thesis_in_the_complete_tier_and_its_own_calibration(thesis, pttr):
    # pttr.yaml writes the complete tier's values with its advancements and its calibration, nothing else
    assert changed_paths(thesis, pttr) == _pttr_calibration_paths()
    assert COMPLETE_GOVERNED <= _pttr_calibration_paths()


@pytest.mark.parametrize("name", REFERENCE)
def test_governed_values_in_both_presets(name, thesis, original):
    ft, fo = flat(thesis), flat(original)
    for path, (orig, th) in ADVANCEMENTS[name].params.items():
        assert ft[path] == th, f"thesis {path}"
        assert fo[path] == orig, f"original {path}"


@pytest.mark.parametrize("name", COMPLETE)
def test_complete_tier_values_in_thesis_and_pttr(name, thesis, pttr):
    ft, fp = flat(thesis), flat(pttr)
    for path, (without, with_) in ADVANCEMENTS[name].params.items():
        assert ft[path] == without, f"thesis {path}"
        assert fp[path] == with_, f"pttr {path}"


@pytest.mark.parametrize("name", REFERENCE)
def test_each_advancement_switches_alone(name, thesis):
    v = phevsim.load_vehicle("thesis", {f"advancements.{name}": False})
    assert not v.advancement_on(name)
    assert all(v.advancement_on(n) for n in REFERENCE if n != name)
    assert changed_paths(thesis, v) == governed(name)
    fv = flat(v)
    for path, (orig, _) in ADVANCEMENTS[name].params.items():
        assert fv[path] == orig, path


@pytest.mark.parametrize("name", COMPLETE)
def test_each_complete_advancement_comes_off_pttr_alone_and_goes_on_thesis_alone(name, thesis, pttr):
    off = phevsim.load_vehicle("pttr", {f"advancements.{name}": False})
    assert not off.advancement_on(name)
    assert all(off.advancement_on(n) for n in COMPLETE if n != name)
    assert changed_paths(pttr, off) == governed(name)
    on = phevsim.load_vehicle("thesis", {f"advancements.{name}": True})
    assert changed_paths(thesis, on) == governed(name)
    fon, foff = flat(on), flat(off)
    for path, (without, with_) in ADVANCEMENTS[name].params.items():
        assert fon[path] == with_ and foff[path] == without, path


@pytest.mark.parametrize("name", REFERENCE)
def test_each_advancement_applies_alone_to_the_original(name, original):
    v = phevsim.load_vehicle("original", [f"advancements.{name}=true"])
    assert changed_paths(original, v) == governed(name)
    fv = flat(v)
    for path, (_, th) in ADVANCEMENTS[name].params.items():
        assert fv[path] == th, path


REFERENCE_THESIS = {
    "chassis.mass_kg": 2250.0, "trailer.mass_kg": 344.0, "chassis.rolling_coefficient": 0.010,
    "chassis.air_density_kgpm3": 1.225, "chassis.drag_coefficient": 0.295, "chassis.frontal_area_m2": 2.295,
    "wheels.front_radius_m": 0.3281, "wheels.rear_radius_m": 0.3262, "wheels.inertia_per_wheel_kgm2": 1.60,
    "brakes.max_force_n": 20115.0, "brakes.front_share": 0.60, "engine.inertia_kgm2": 0.25,
    "front_differential.ratio": 2.64, "front_differential.efficiency": 0.97,
    "reducer.ratio": 2.474, "reducer.efficiency": 0.97, "rear_differential.ratio": 2.77,
    "rear_differential.efficiency": 0.97, "inverter.efficiency": 0.92,
    "battery.coulombic_efficiency": 0.99, "accessories.load_w": 1150.0, "charger.efficiency": 0.73,
    "driver.ki_pct_per_m": 0.3, "driver.pedal_full_travel_s": 0.3, "driver.integral_limit_pct": 15.0,
    "transmission.efficiency": 0.945, "dcdc.efficiency": 0.90,
}
REFERENCE_ORIGINAL = {
    "chassis.mass_kg": 2240.0, "trailer.mass_kg": 334.0, "wheels.front_radius_m": 0.343,
    "wheels.rear_radius_m": 0.343, "wheels.inertia_per_wheel_kgm2": 1.2, "brakes.max_force_n": 15600.0,
    "brakes.front_share": 1.0, "engine.inertia_kgm2": 0.10, "front_differential.efficiency": 0.99,
    "reducer.ratio": 2.57, "reducer.efficiency": 1.0, "rear_differential.efficiency": 0.99,
    "inverter.efficiency": 0.97, "motor.efficiency_scale": 1.0, "battery.coulombic_efficiency": 1.0,
    "accessories.load_w": 900.0, "charger.efficiency": 0.87, "driver.kp_pct_per_mps": 65.0,
    "driver.ki_pct_per_m": 1.0, "driver.pedal_full_travel_s": 0.1, "driver.integral_limit_pct": 100.0,
    "trailer.include_in_inertia": False, "brakes.force_to_torque": False,
    "inverter.loss_always_positive": False, "engine.efficiency_bound": False,
}


@pytest.mark.parametrize("preset, table", [("thesis", REFERENCE_THESIS), ("original", REFERENCE_ORIGINAL)])
def test_preset_values_match_the_spec(preset, table):
    f = flat(phevsim.load_vehicle(preset))
    wrong = {k: (f[k], v) for k, v in table.items() if f[k] != pytest.approx(v)}
    assert not wrong, f"{preset}: (found, reference) {wrong}"


def test_rear_total_ratio_spec(thesis, original):
    """The rear reduction: total 6.853 (thesis) vs 7.12 (original)."""
    assert thesis.reducer.ratio * thesis.rear_differential.ratio == pytest.approx(6.853, abs=0.005)
    assert original.reducer.ratio * original.rear_differential.ratio == pytest.approx(7.12, abs=0.005)


# ---------------------------------------------------------------------------------------------- overrides
def test_override_forms_agree(thesis):
    a = phevsim.load_vehicle("thesis", {"inverter.efficiency": 0.95})
    b = phevsim.load_vehicle("thesis", inverter__efficiency=0.95)
    c = phevsim.load_vehicle("thesis", ["inverter.efficiency=0.95"])
    assert a.inverter.efficiency == b.inverter.efficiency == c.inverter.efficiency == 0.95
    assert changed_paths(thesis, a) == {"inverter.efficiency"}
    assert a == b == c


def test_override_beats_advancement():
    v = phevsim.load_vehicle("original", {"inverter.efficiency": 0.95})
    assert v.inverter.efficiency == 0.95
    v = phevsim.load_vehicle("thesis", {"advancements.inverter_efficiency": False, "inverter.efficiency": 0.9})
    assert v.inverter.efficiency == 0.9


def test_override_all_advancements_off_gives_original(original):
    v = phevsim.load_vehicle("thesis", {"advancements.all": False})
    assert changed_paths(original, v) == set()


def test_override_value_parsed_as_yaml_scalar():
    v = phevsim.load_vehicle("thesis", ["trailer.enabled=true", "chassis.mass_kg=2300", "controller.mode=cs"])
    assert v.trailer.enabled is True
    assert v.chassis.mass_kg == 2300.0
    assert v.controller.mode == "cs"


@pytest.mark.parametrize("overrides", [
    {"no.such.field": 1},
    {"chassis.nope": 1},
    {"chasis.mass_kg": 2000},
    {"chassis.mass_kg.extra": 1},
    {"advancements.no_such_advancement": False},
    ["no.such.field=1"],
    ["chassis.mass_kg"],          # no '='
])
def test_override_of_missing_path_is_an_input_error(overrides):
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle("thesis", overrides)
    assert str(e.value).strip() and "\n" not in str(e.value)


def test_override_error_names_the_field():
    with pytest.raises(InputError, match="masss_kg"):
        phevsim.load_vehicle("thesis", {"chassis.masss_kg": 1})
    with pytest.raises(InputError, match="bogus"):
        phevsim.load_vehicle("thesis", chassis__bogus=1)


@pytest.mark.parametrize("path, value", [
    ("chassis.mass_kg", -5.0), ("chassis.mass_kg", 0.0), ("inverter.efficiency", 1.5),
    ("inverter.efficiency", 0.0), ("battery.cells_series", 0), ("motor.efficiency_scale", 1.2),
    ("wheels.front_radius_m", 3.0), ("brakes.front_share", 1.1), ("transmission.efficiency", -0.1),
    ("chassis.mass_kg", "heavy"), ("controller.mode", "turbo"), ("driver.pedal_full_travel_s", 0.0),
])
def test_values_out_of_range_rejected(path, value):
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle("thesis", {path: value})
    assert path.split(".")[-1] in str(e.value)


# ------------------------------------------------------------------------------------------- user files
def test_user_yaml_with_base_thesis(tmp_path, thesis):
    p = write(tmp_path, "mine.yaml", "base: thesis\nname: mine\nchassis:\n  mass_kg: 2300\n")
    v = phevsim.load_vehicle(str(p))
    assert v.name == "mine"
    assert v.chassis.mass_kg == 2300.0
    assert changed_paths(thesis, v) == {"chassis.mass_kg"}
    # the file wins over the advancement that governs the same parameter
    assert v.advancement_on("vehicle_mass")


def test_user_yaml_base_original_with_one_advancement(tmp_path, original):
    p = write(tmp_path, "o.yaml", "base: original\nadvancements:\n  brake_split: true\n")
    v = phevsim.load_vehicle(p)
    assert v.brakes.front_share == pytest.approx(0.6)
    assert changed_paths(original, v) == {"brakes.front_share"}


def test_user_yaml_sets_a_governed_parameter(tmp_path):
    p = write(tmp_path, "g.yaml", "base: thesis\nadvancements: {all: false}\ninverter:\n  efficiency: 0.95\n")
    v = phevsim.load_vehicle(str(p))
    assert v.inverter.efficiency == 0.95
    assert v.chassis.mass_kg == 2240.0  # the other advancements are off


def test_user_yaml_relative_base_chain(tmp_path, thesis):
    write(tmp_path, "a.yaml", "base: thesis\nchassis:\n  mass_kg: 2100\n")
    sub = tmp_path / "sub"
    sub.mkdir()
    write(sub, "b.yaml", "base: ../a.yaml\nbattery:\n  cells_parallel: 4\n")
    v = phevsim.load_vehicle(str(sub / "b.yaml"))
    assert v.chassis.mass_kg == 2100.0
    assert v.battery.cells_parallel == 4
    assert changed_paths(thesis, v) == {"chassis.mass_kg", "battery.cells_parallel"}


@pytest.mark.parametrize("files", [{"a.yaml": "base: b.yaml\n", "b.yaml": "base: a.yaml\n"},
                                   {"a.yaml": "base: a.yaml\n"}])
def test_base_loop_is_an_input_error(tmp_path, files):
    for name, text in files.items():
        write(tmp_path, name, text)
    with pytest.raises(InputError, match="loop"):
        phevsim.load_vehicle(str(tmp_path / "a.yaml"))


@pytest.mark.parametrize("text, field", [
    ("chassis:\n  masss_kg: 2000\n", "masss_kg"),
    ("base: thesis\nchassis:\n  masss_kg: 2000\n", "masss_kg"),
    ("base: thesis\nchasis:\n  mass_kg: 2000\n", "chasis"),
    ("base: thesis\nmotor:\n  peak_torque: 300\n", "peak_torque"),
    ("base: thesis\nengine:\n  fuel:\n    lhv: 1\n", "lhv"),
    ("base: thesis\nadvancements:\n  warp_drive: true\n", "warp_drive"),
])
def test_unknown_field_in_yaml_named(tmp_path, text, field):
    p = write(tmp_path, "bad.yaml", text)
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle(str(p))
    msg = str(e.value)
    assert field in msg
    assert str(p) in msg


@pytest.mark.parametrize("text, what", [
    ("base: thesis\nchassis:\n  mass_kg: -1\n", "mass_kg"),
    ("base: thesis\ninverter:\n  efficiency: 2\n", "efficiency"),
    ("base: thesis\nadvancements:\n  brake_split: maybe\n", "brake_split"),
    ("base: thesis\ntransmission:\n  upshift_light_mph: [12, 20]\n", "transmission"),
    ("base: thesis\nengine:\n  wot_speed_rpm: [1000, 900]\n  wot_torque_nm: [100, 120]\n", "engine"),
    ("chassis: [1, 2\n", "YAML"),
    ("- a\n- b\n", "mapping"),
    ("base: no_such_preset_or_file\n", "no_such_preset_or_file"),
])
def test_bad_yaml_content_rejected(tmp_path, text, what):
    p = write(tmp_path, "bad.yaml", text)
    with pytest.raises(InputError, match=what):
        phevsim.load_vehicle(str(p))


def test_unknown_preset_or_missing_file():
    with pytest.raises(InputError, match="no_such_preset"):
        phevsim.load_vehicle("no_such_preset")
    with pytest.raises(InputError):
        phevsim.load_vehicle("/nonexistent/dir/vehicle.yaml")


@pytest.mark.parametrize("preset", ["thesis", "original"])
def test_dumped_yaml_round_trips(tmp_path, preset):
    v = phevsim.load_vehicle(preset)
    p = write(tmp_path, "dump.yaml", cfgmod.dump_yaml(v))
    assert isinstance(yaml.safe_load(p.read_text()), dict)
    w = phevsim.load_vehicle(str(p))
    assert flat(w) == flat(v)


def test_empty_yaml_needs_required_sections(tmp_path):
    """A file without base lacks the required gear stages: an error naming one, not a crash."""
    p = write(tmp_path, "empty.yaml", "")
    with pytest.raises(InputError, match="differential"):
        phevsim.load_vehicle(str(p))


def test_resolved_config_validates_on_assignment(thesis):
    v = thesis.model_copy(deep=True)
    with pytest.raises(Exception):
        v.chassis.mass_kg = -1.0


def test_the_field_catalogue_lists_every_parameter_with_its_unit_bounds_and_value():
    from phevsim.vehicle.config import VehicleConfig
    from phevsim.core.schema import field_catalogue, unit_of
    v = phevsim.load_vehicle("thesis")
    rows = {r["path"]: r for r in field_catalogue(VehicleConfig, v)}
    assert rows["chassis.mass_kg"]["unit"] == "kg" and rows["chassis.mass_kg"]["value"] == 2250.0
    assert rows["chassis.mass_kg"]["bounds"] == {"gt": 100, "lt": 20000}
    assert rows["engine.fuel.tank_l"]["unit"] == "L"          # nested sections are walked
    assert rows["wheels.inertia_per_wheel_kgm2"]["unit"] == "kg m²"
    assert rows["transmission.shift_map"]["type"].startswith("one of")
    assert unit_of("drag_coefficient") == "-"


# ---- one source per value: complete thesis, presets naming their base, the table's values without ----
def _own(name):
    from phevsim.vehicle import preset_files
    return preset_files.own_values(name)


def _own_paths(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and k != "advancements":
            out.update(_own_paths(v, prefix + k + "."))
        elif k != "base":
            out[prefix + k] = v
    return out


def test_thesis_yaml_writes_every_value_of_the_thesis_vehicle(thesis):
    own = _own("thesis")
    assert "base" not in own
    written = _own_paths(own)
    unset = {p for p, v in flat(thesis).items() if v is None}          # optional fields left unset
    from phevsim.components.engine import FuelConfig
    derived = {f"engine.fuel.{k}" for k in FuelConfig.DERIVED_FROM}   # they follow from the fuel's name
    assert set(flat(thesis)) - unset - derived == set(written)
    assert all(flat(thesis)[p] == v for p, v in written.items() if p != "advancements")


@pytest.mark.parametrize("name", ["original", "pttr", "stock", "series"])
def test_a_derived_preset_names_its_base_and_writes_only_what_differs(name):
    own = _own(name)
    assert own["base"] in cfgmod.preset_names()
    base = flat(phevsim.load_vehicle(own["base"]))
    same = [p for p, v in _own_paths(own).items() if p not in META and base[p] == v]
    assert same == []


def test_the_table_holds_the_values_without_and_the_presets_the_values_with():
    from phevsim.vehicle import preset_files
    for name, a in ADVANCEMENTS.items():
        without_preset, with_preset, _ = cfgmod.adv.TIERS[a.tier]
        for p in a.paths:
            assert a.with_(p) == preset_files.own_value(with_preset, p), (name, p)
            if a.tier == "reference":
                assert isinstance(a.governs, dict) and a.without(p) == a.governs[p]
            else:   # the complete tier's values without are thesis.yaml's own: the table lists only the paths
                assert isinstance(a.governs, tuple) and a.without(p) == preset_files.own_value(without_preset, p)


def test_the_loading_rule(tmp_path):
    # off: the value without; a switch off on pttr gives thesis's value of a complete-tier parameter
    assert phevsim.load_vehicle("pttr", ["advancements.hv_wiring=false"]).battery.bus_resistance_ohm == 0.0
    # on where the tier's preset is not in the chain: its value from that preset
    th = phevsim.load_vehicle("thesis", ["advancements.torque_converter=true"])
    assert th.torque_converter.enabled is True
    assert phevsim.load_vehicle("original", ["advancements.vehicle_mass=true"]).chassis.mass_kg == 2250.0
    # a value of a file above the tier's presets wins whatever the switch
    stock = phevsim.load_vehicle("stock", ["advancements.accessory_load=false"])
    assert stock.accessories.load_w == 600.0
    assert phevsim.load_vehicle("pttr", ["advancements.all=false"]).motor.peak_torque_nm == 383.26
    f = write(tmp_path, "mine.yaml", "base: thesis\nchassis:\n  mass_kg: 2300\nadvancements:\n  vehicle_mass: false\n")
    assert phevsim.load_vehicle(str(f)).chassis.mass_kg == 2300.0
    g = write(tmp_path, "off.yaml", "base: pttr\nadvancements:\n  all: false\n  complete_model: false\n")
    assert phevsim.load_vehicle(str(g)).chassis.mass_kg == 2240.0
    assert phevsim.load_vehicle(str(g)).torque_converter.enabled is False
    # --set wins over everything
    assert phevsim.load_vehicle(str(f), ["chassis.mass_kg=2222"]).chassis.mass_kg == 2222.0


def test_a_file_without_base_gives_every_required_field(tmp_path, thesis):
    f = write(tmp_path, "bare.yaml", "name: bare\nchassis:\n  mass_kg: 1500\n")
    with pytest.raises(InputError) as e:
        phevsim.load_vehicle(str(f))
    msg = str(e.value)
    assert msg.startswith(f"{f}: missing required fields ") and "\n" not in msg
    for p in ("chassis.drag_coefficient", "wheels.free_radius_m", "thermal.motor.heat_capacity_j_per_k",
              "controller.mode", "rear_differential.ratio"):
        assert p in msg
    assert "chassis.mass_kg" not in msg.split(" (")[0]
    # a parameter an advancement governs is not missing: the advancement's rule gives it
    assert "wheels.front_radius_m" not in msg
    # a base file that lacks them: the error names that file, not the one above it
    top = write(tmp_path, "top.yaml", "base: bare.yaml\nname: top\n")
    with pytest.raises(InputError, match=r"bare\.yaml: missing required fields"):
        phevsim.load_vehicle(str(top))
    # given every value (today's thesis as one file without base), it loads to the same vehicle
    full = write(tmp_path, "full.yaml", cfgmod.dump_yaml(thesis))
    assert phevsim.load_vehicle(str(full)) == thesis


def test_defaults_are_neutral_or_required():
    """A field with a default has its neutral value: a switch off, a zero loss, load, mass or band, a unit
    scale or exponent, an unset optional value, or the normal choice; everything else is required."""
    from phevsim.core.schema import field_catalogue
    neutral_other = {"name": "custom", "description": "", "transmission.shift_map": "normal",
                     "controller.regen_torque_fraction": 1.0, "advancements": {}}
    for r in field_catalogue(cfgmod.VehicleConfig):
        if r["required"] or r["path"] in neutral_other:
            continue
        d = r["default"]
        if r["type"] == "bool":
            assert d is False, r["path"]
        elif r["path"].endswith(("_scale", "_exponent")):
            assert d == 1.0, r["path"]
        else:
            assert d in (None, 0.0), r["path"]
    req = set(cfgmod.required_paths())
    assert {"chassis.mass_kg", "wheels.front_radius_m", "transmission.ratios", "motor.peak_torque_nm",
            "battery.cell_capacity_ah"} <= req
