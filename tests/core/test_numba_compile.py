"""The faster first compile (core/numba_compile.py): in place, less work, and numba's own IR and results."""
import copy
import io
import json
import os
import re

import numpy as np
import pytest
from numba import njit
from numba.core import inline_closurecall as icc
from hypothesis import given, settings
from hypothesis import strategies as st
from numba.core import analysis, ir, ssa, untyped_passes
from numba.core.controlflow import CFGraph

from phevsim.core import jit, numba_compile

pytestmark = pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="compiles with numba")

# a tree of inlined functions as the kernel's are (module-level, three deep, a callee at several call
# sites, variables assigned on several paths), built afresh in a namespace of its own for every compile
_SOURCE = """
@njit(inline="always")
def leaf(x, k):
    y = x - k
    if x <= k:
        y = 0.5 * x
    return y


@njit(inline="always")
def mid(x, k):
    s = 0.0
    for i in range(3):
        s += leaf(x + i, k)
    if s < 1.0:
        s = leaf(s, 0.1)
    return s


@njit(inline="always")
def upper(x, k):
    return mid(x, k) + leaf(x, 2.0 * k)


@njit
def top(a, k):
    out = np.empty_like(a)
    for i in range(a.size):
        out[i] = upper(a[i], k) - leaf(a[i], k)
    return out
"""


def _python(a, k):
    def leaf(x, k):
        return x - k if x > k else 0.5 * x

    def mid(x, k):
        s = sum(leaf(x + i, k) for i in range(3))
        return leaf(s, 0.1) if s < 1.0 else s
    return np.array([mid(x, k) + leaf(x, 2.0 * k) - leaf(x, k) for x in a])


def _compile(a):
    """Compiles a fresh tree; returns (its typed IR without numbers or addresses, its result)."""
    namespace = {"njit": njit, "np": np}
    exec(compile(_SOURCE, "<inlined tree>", "exec"), namespace)
    top = namespace["top"]
    result = top(a, 1.5)
    buf = io.StringIO()
    top.inspect_types(file=buf)
    # the inliner numbers the variables it creates (process-wide counters): compare without numbers
    return re.sub(r"\d+", "N", re.sub(r"0x[0-9a-f]+", "ADDR", buf.getvalue())), result


def _counting(monkeypatch):
    """Counts numba's work: copies of a scope (numba's Scope has no __deepcopy__ of its own: this one
    copies it as the default would), untyped front ends run, and SSA block passes."""
    counts = {"scope copies": 0, "front ends": 0, "ssa block passes": 0}

    def deepcopy_scope(self, memo):
        counts["scope copies"] += 1
        new = ir.Scope.__new__(ir.Scope)
        memo[id(self)] = new
        new.__dict__.update(copy.deepcopy(self.__dict__, memo))
        return new
    monkeypatch.setattr(ir.Scope, "__deepcopy__", deepcopy_scope, raising=False)

    extract = untyped_passes.ExtractByteCode.run_pass

    def extract_counted(self, state):
        counts["front ends"] += 1
        return extract(self, state)
    monkeypatch.setattr(untyped_passes.ExtractByteCode, "run_pass", extract_counted)

    block_pass = ssa._run_ssa_block_pass

    def block_pass_counted(*args):
        counts["ssa block passes"] += 1
        return block_pass(*args)
    monkeypatch.setattr(ssa, "_run_ssa_block_pass", block_pass_counted)
    return counts


def test_all_three_are_in_place_with_the_kernels_numba():
    # jit installs them when it is imported; on a numba whose internals changed shape this fails (and
    # the first compile is slow again)
    assert jit.numba_compile is numba_compile
    assert numba_compile.install() == {"copy": True, "callees": True, "ssa": True, "live": True}
    assert isinstance(icc.copy, numba_compile._SharedMemoCopy)


def test_the_same_ir_and_results_as_numbas_own_with_less_work(monkeypatch):
    a = np.linspace(-1.0, 6.0, 29)
    _compile(a)   # (numba's own implementations the tree uses, np.empty_like's, compiled before counting)
    counts = _counting(monkeypatch)
    faster, result = _compile(a)
    work = dict(counts)
    for k in counts:
        counts[k] = 0
    with numba_compile.stock():
        assert not isinstance(icc.copy, numba_compile._SharedMemoCopy)
        own, own_result = _compile(a)
    assert isinstance(icc.copy, numba_compile._SharedMemoCopy)   # back in place after the block
    assert faster == own
    np.testing.assert_array_equal(result, own_result)
    np.testing.assert_allclose(result, _python(a, 1.5), rtol=0, atol=1e-12)
    # one copy of a scope per copy of a callee, not one per block; each callee's front end once; SSA
    # passes over the blocks naming a variable, not over all of them
    for k in counts:
        assert 0 < work[k] < counts[k], (k, work[k], counts[k])


def test_outside_an_inlining_the_stand_in_is_the_copy_module():
    obj = {"a": [1, 2, {"b": 3}]}
    c = numba_compile._SharedMemoCopy().deepcopy(obj)
    assert c == obj and c["a"] is not obj["a"]
    assert numba_compile._SharedMemoCopy().copy is copy.copy


def test_numbas_own_passes_on_request():
    # in a fresh process (jit installs them at import): what PHEVSIM_NUMBA_STOCK names stays numba's own
    import subprocess
    import sys
    code = ("import json; from phevsim.core import numba_compile as n; from numba.core import ssa;"
            "print(json.dumps([n.install(), not hasattr(ssa._run_ssa, '__wrapped__')]))")
    seen = {}
    for stock in ("1", "ssa, copy"):
        p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                           env={**os.environ, "PHEVSIM_NUMBA_STOCK": stock})
        assert p.returncode == 0, p.stderr[-2000:]
        seen[stock] = json.loads(p.stdout.strip().splitlines()[-1])
    assert seen["1"][0] == {"copy": False, "callees": False, "ssa": False, "live": False}
    assert seen["ssa, copy"][0] == {"copy": False, "callees": True, "ssa": False, "live": True}
    assert seen["1"][1] and seen["ssa, copy"][1]   # numba's own SSA function in place, not the wrapper (functools.wraps sets __wrapped__)


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_the_live_map_on_bit_sets_is_numbas_own(data):
    # random control-flow graphs (a chain that may break, plus jumps anywhere: loops, joins, dead blocks)
    # with random uses and definitions of a few variables in each block
    n = data.draw(st.integers(1, 25), label="blocks")
    g = CFGraph()
    for i in range(n):
        g.add_node(i)
    for i in range(n - 1):
        if data.draw(st.booleans(), label=f"falls through {i}"):
            g.add_edge(i, i + 1)
    for a, b in data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=2 * n),
                          label="jumps"):
        g.add_edge(a, b)
    g.set_entry_point(0)
    g.process()
    names = [f"v{j}" for j in range(data.draw(st.integers(1, 12), label="variables"))]
    sets = st.sets(st.sampled_from(names))
    uses = {i: data.draw(sets, label=f"uses {i}") for i in range(n)}
    defs = {i: data.draw(sets, label=f"defs {i}") for i in range(n)}
    blocks = dict.fromkeys(range(n))
    with numba_compile.stock():
        own = analysis.compute_live_map(g, blocks, uses, defs)
    ours = analysis.compute_live_map(g, blocks, uses, defs)
    assert ours == own and list(ours) == list(own)
