"""docs/parameters.md carries the parameter tables `phevsim vehicle fields --markdown` writes from the schema."""
from pathlib import Path

from typer.testing import CliRunner

from phevsim.vehicle import config
from phevsim.cli import app

DOC = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"
BEGIN, END = "<!-- BEGIN parameter-tables -->", "<!-- END parameter-tables -->"


def test_the_doc_carries_the_tables_the_command_writes():
    r = CliRunner().invoke(app, ["vehicle", "fields", "--markdown"])
    assert r.exit_code == 0, r.output
    doc = DOC.read_text(encoding="utf-8").split(BEGIN, 1)[1].split(END, 1)[0]
    assert doc.strip() == r.stdout.strip(), "docs/parameters.md is stale: `phevsim vehicle fields --markdown`"


def test_every_parameter_and_preset_is_in_the_tables():
    text = DOC.read_text(encoding="utf-8")
    from phevsim.core.schema import field_catalogue
    for row in field_catalogue(config.VehicleConfig):
        assert f"| `{row['path']}` |" in text, row["path"]
    header = next(line for line in text.splitlines() if line.startswith("| field |"))
    for name in config.preset_names():
        assert f" {name} |" in header, name
