"""Every parameter of a vehicle has a description, a unit and a range in the schema (the catalogue that
`phevsim vehicle fields` prints and the GUI's editor reads)."""
import pytest

from phevsim.vehicle import config
from phevsim.vehicle.config import VehicleConfig
from phevsim.core.schema import declared_unit, field_catalogue


def _has_range(row) -> bool:
    return bool(row["bounds"] or row["pattern"] or row["choices"] or row["item_bounds"] or row.get("max_length"))


@pytest.mark.parametrize("vehicle", ["pttr", "thesis", "original", "stock", "series"])
def test_every_field_has_description_unit_and_range(vehicle):
    rows = field_catalogue(VehicleConfig, config.load_vehicle_config(vehicle))
    assert len(rows) > 200
    missing = {"description": [r["path"] for r in rows if not r["description"].strip()],
               "unit": [r["path"] for r in rows if not r["unit"]],
               "range": [r["path"] for r in rows if not _has_range(r)]}
    assert missing == {"description": [], "unit": [], "range": []}


def _walk(model, prefix=""):
    from phevsim.core.schema import Section
    for name, f in model.model_fields.items():
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, Section):
            yield from _walk(ann, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", name, f


def test_every_unit_is_declared_not_defaulted():
    """A dimensionless field says so (an explicit "-", or a name such as ``front_share``); no field gets
    "-" only because nothing gave a unit."""
    undeclared = [p for p, name, f in _walk(VehicleConfig) if declared_unit(name, f) is None]
    assert undeclared == []


def test_list_fields_bound_each_item():
    rows = {r["path"]: r for r in field_catalogue(VehicleConfig)}
    assert rows["transmission.ratios"]["item_bounds"] == {"gt": 0}
    assert rows["transmission.ratios"]["unit"] == "-"
    assert rows["engine.wot_torque_nm"]["unit"] == "N m" and rows["engine.wot_torque_nm"]["item_bounds"]["ge"] == 0
    with pytest.raises(Exception):
        config.load_vehicle_config("pttr", ["transmission.ratios=[4.5, -1.0]"])


def test_the_catalogue_names_the_choices():
    rows = {r["path"]: r for r in field_catalogue(VehicleConfig)}
    assert rows["transmission.shift_map"]["choices"] == ["normal", "eco", "sport"]
    assert rows["engine.engine_braking"]["choices"] == [True, False]
    assert {"all", "complete_model", "torque_converter"} <= set(rows["advancements"]["choices"])
    assert rows["motor.iron_loss_coefficient"]["unit"] == "W/(rad/s)^1.5"
    assert rows["chassis.drag_coefficient"]["unit"] == "-" and rows["chassis.mass_kg"]["unit"] == "kg"
