"""The golden outputs (tests/golden/goldens.py): every preset's accounts, summary and 1 s time series on
the standard events, at dt 0.01 and 0.1, equal to the stored ones -- accounts and summaries within
1e-9 relative, the time series within their storage quantum, the discrete channels (gear, mode, key,
engine on) exactly. A change of structure must leave them; a change of physics regenerates them in a
commit of its own that lists each difference and its cause (``goldens.py --diff``)."""
from __future__ import annotations

import pytest

from . import goldens as g

STORED = g.load()
CASES = g.cases()


def test_every_case_is_stored_and_the_file_is_compact():
    assert sorted(STORED) == sorted(g.case_id(c) for c in CASES)
    assert g.DATA.stat().st_size <= 5e6


@pytest.mark.parametrize("case", CASES, ids=[g.case_id(c) for c in CASES])
def test_golden(case):
    diffs = g.differences(STORED[g.case_id(case)], g.run_case(case))
    assert not diffs, f"{len(diffs)} differences from the golden outputs:\n" + "\n".join(diffs[:20])


def test_the_comparison_sees_a_change():
    cid = g.case_id(CASES[0])
    now = {k: dict(v) for k, v in STORED[cid].items()}
    acc = dict(now["accounts"])
    name = next(k for k, v in acc.items() if v)
    acc[name] *= 1 + 1e-8
    now["accounts"] = acc
    ts = dict(now["timeseries"])
    ts["gear"] = ts["gear"].copy()
    ts["gear"][3] += 1
    now["timeseries"] = ts
    d = g.differences(STORED[cid], now)
    assert any(line.startswith(f"accounts {name}:") for line in d) and any("channel gear" in line for line in d)
