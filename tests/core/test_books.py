"""The loop's books are laid out from what the components declare (phevsim.core.layout.book_layout,
phevsim.core.accounts): every account and channel declared once with a known role or type, every flow in an
audit row, every energy account counted by the closure or a row, the closure computed from the roles
alone, and docs/outputs.md carrying the tables `phevsim outputs --markdown` prints."""
from pathlib import Path

import pytest
from typer.testing import CliRunner

import phevsim
from phevsim.core import accounts as ac
from phevsim.core import layout
from phevsim.core.audit import Audit
from phevsim.cli import app
from phevsim.core.layout import Account, AuditRow, Channel
from phevsim.units import J_PER_KWH

DOC = Path(__file__).resolve().parents[2] / "docs" / "outputs.md"
BEGIN, END = "<!-- BEGIN outputs-tables -->", "<!-- END outputs-tables -->"


def test_every_name_has_one_index_and_constant():
    assert len(set(ac.ACCOUNTS)) == ac.N_ACCOUNTS and len(set(ac.CHANNELS)) == ac.N_CHANNELS
    for i, n in enumerate(ac.ACCOUNTS):
        assert getattr(ac, f"A_{n.upper()}") == i == ac.A[n]
    for i, n in enumerate(ac.CHANNELS):
        assert getattr(ac, f"C_{n.upper()}") == i == ac.C[n]
    assert ac.CHANNELS[0] == "time_s"


def test_every_energy_account_is_counted():
    """An energy account (in J, not a statistic) enters the closure by its role or an audit row: one that
    did neither would be energy the audit never sees."""
    in_rows = {n for r in ac.AUDIT_ROWS for side in (r.in_pos, r.in_neg, r.out_pos, r.out_neg) for n in side}
    for a in ac.ACCOUNT_DECL.values():
        assert a.role in layout.ROLES
        if a.role == "flow":
            assert a.name in in_rows, a.name
        if a.role != "statistic":
            assert a.unit == "J", a.name


class _Mod:
    def __init__(self, **kw):
        self.__dict__.update(kw)


@pytest.mark.parametrize("groups, message", [
    ([("a", _Mod(ACCOUNTS=(Account("x", "J", "flow", ""),)))], "in no audit row"),
    ([("a", _Mod(ACCOUNTS=(Account("x", "J", "heat", ""),)))], "role 'heat'"),
    ([("a", _Mod(ACCOUNTS=(Account("x", "J", "sink", ""),))), ("b", _Mod(ACCOUNTS=(Account("x", "J", "sink", ""),)))],
     "declared by a and b"),
    ([("a", _Mod(AUDIT_ROWS=(AuditRow("r", {"nope": 1.0}, {}, {}, {}),)))], "no account ['nope']"),
    ([("a", _Mod(CHANNELS=(Channel("c", "-", "bool", "held", ""),)))], "kind 'bool'"),
    ([("a", _Mod(CHANNELS=(Channel("c", "-", "float", "later", ""),)))], "initial 'later'"),
])
def test_a_bad_declaration_is_refused_with_its_name(groups, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        layout.book_layout(groups)


def test_the_closure_follows_from_the_roles():
    """The residual is sources - sinks - losses - stored, each the sum of the accounts of that role (by sign)
    and the rows' in - out: recomputed here from the declarations alone, it is the audit's."""
    r = phevsim.simulate("pttr", "505", soc0=0.9)
    acc = r.accounts
    by_role = {role: sum(a.sign * acc[ac.A[a.name]] for a in ac.ACCOUNT_DECL.values() if a.role == role)
               for role in ("source", "sink", "loss", "stored")}
    rows = 0.0
    for row in ac.AUDIT_ROWS:
        side = lambda terms: sum(s * acc[ac.A[n]] for n, s in terms.items())  # noqa: E731
        rows += side(row.in_pos) + side(row.in_neg) - side(row.out_pos) - side(row.out_neg)
    residual = (by_role["source"] - by_role["sink"] - by_role["loss"] - rows - by_role["stored"]) / J_PER_KWH
    audit = Audit(acc, acc[ac.A["distance_m"]])
    assert residual == pytest.approx(audit.residual_kwh, abs=1e-12)
    assert abs(audit.residual_pct) < 1e-6
    assert by_role["source"] > 0.0 and rows > 0.0 and by_role["sink"] > 0.0   # (not an empty closure)


def test_the_first_row_holds_the_declared_start_values():
    r = phevsim.simulate("thesis", "udds", soc0=0.7, v0_mps=0.0)
    row0 = r.timeseries.iloc[0]
    for name, ch in ac.CHANNEL_DECL.items():
        if ch.initial == "zero":
            assert row0[name] == 0.0, name
    assert row0.time_s == 0.0 and row0.soc == 0.7 and row0.speed_mps == 0.0
    for name in ac.INT_CHANNELS:
        assert str(r.timeseries[name].dtype) == "int64", name


def test_the_doc_carries_the_tables_the_command_prints():
    res = CliRunner().invoke(app, ["outputs", "--markdown"])
    assert res.exit_code == 0, res.output
    doc = DOC.read_text(encoding="utf-8").split(BEGIN, 1)[1].split(END, 1)[0]
    assert doc.strip() == res.stdout.strip(), "docs/outputs.md is stale: `phevsim outputs --markdown`"


def test_the_json_lists_every_channel_and_account():
    import json
    res = CliRunner().invoke(app, ["outputs", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert [c["name"] for c in d["channels"]] == ac.CHANNELS
    assert [a["name"] for a in d["accounts"]] == ac.ACCOUNTS


def test_a_group_books_from_its_first_index_with_its_own_offsets():
    """A component that books its own accounts (dcdc.book) adds its offsets (layout.offset, from its own
    declarations) to its group's first index (A0_/C0_): that lands on the generated constant of each name,
    for every group and every name it declares."""
    for group, mod in ac.BOOK_GROUPS:
        for a in getattr(mod, "ACCOUNTS", ()):
            assert getattr(ac, f"A0_{group.upper()}") + layout.offset(mod.ACCOUNTS, a.name) == ac.A[a.name]
        for c in getattr(mod, "CHANNELS", ()):
            assert getattr(ac, f"C0_{group.upper()}") + layout.offset(mod.CHANNELS, c.name) == ac.C[c.name]
    from phevsim.components import dcdc
    assert ac.A0_DCDC + dcdc.IN == ac.A_DCDC_IN and ac.A0_DCDC + dcdc.ACCESSORIES == ac.A_ACCESSORIES
    assert ac.C0_DCDC + dcdc.ACCESSORY_POWER == ac.C_ACCESSORY_POWER_KW
    with pytest.raises(ValueError, match="'nothing' is not among"):
        layout.offset(dcdc.ACCOUNTS, "nothing")


def test_the_dcdc_books_its_own_accounts_and_channel():
    """The DC-DC's step books what it drew and what the accessories received (its own accounts, at its
    group's first index) and writes its channel: with the key on through a run, the accessories' energy is
    their load times the time with the key on, the draw that over the efficiency, and the channel the load."""
    r = phevsim.simulate("thesis", "udds", dt_s=0.1)
    veh = phevsim.load_vehicle("thesis")
    load_w, eta = veh.accessories.load_w, veh.dcdc.efficiency
    t_s = float(r.timeseries["time_s"].iloc[-1])
    assert r.account("accessories") == pytest.approx(load_w * t_s, rel=1e-9)
    assert r.account("dcdc_in") == pytest.approx(load_w * t_s / eta, rel=1e-9)
    assert r.timeseries["accessory_power_kw"].iloc[1:].to_numpy() == pytest.approx(load_w * 1e-3, rel=1e-12)
