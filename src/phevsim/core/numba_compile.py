"""A faster first compile: four of numba's front-end steps without their repeated work.

phevsim's loop is one function into which numba inlines (``inline="always"``) every subsystem step and
component function: thousands of blocks and tens of thousands of variables. Four steps of numba's front
end then repeat work or cost (blocks) x (variables), and on that IR they were most of the first compile:

- **Copies of a callee** (``copy``): numba inlines a callee by copying its IR block by block, each block
  with ``copy.deepcopy`` and a memo of its own (``numba.core.inline_closurecall.InlineWorker.inline_ir``).
  Every variable refers to the function's scope, which holds every variable of the function, so each
  block's copy copies the whole scope again: (blocks) x (variables) a copy (numba's issue "Spurious
  deep copies in inlining", numba#8989, open). :class:`_SharedMemoCopy` makes the block copies of one
  callee share one memo per scope: they then share one copy of the scope, as the original blocks do.
- **A callee's front end at every call site** (``callees``): for each call it inlines, numba runs the
  callee's untyped passes again, its own inlining included, so a function inlined at many sites of
  functions that are themselves inlined is rebuilt at each of them. Within one top-level inlining pass
  the callee's IR is built once (per function, flags and contexts) and each call site gets a copy of
  it under a fresh name, as a fresh build gives.
- **SSA reconstruction** (``ssa``, ``numba.core.ssa._run_ssa``) fixes one multiply-assigned variable at
  a time, and each fix rewrites every block of the function twice (fresh names for the definitions,
  then the uses), though only the blocks that name the variable change. :func:`_install_ssa` passes
  numba's rewrite only those blocks (from an index, made once per function, of the blocks each variable
  appears in) and keeps the others as they are.
- **Liveness** (``live``, ``numba.core.analysis.compute_live_map``, run after every pass that changes
  the IR) keeps, for every block, the set of every variable defined on a path to it, and unions those
  sets around the graph until they settle. :func:`live_map` runs the same two fix points on bit sets
  (a Python integer a block, a bit a variable) and returns the same dict of sets.

The IR is numba's own, statement for statement up to the numbers in the inlined variables' names (the
handlers see the same statements in the same order; the tests compare the typed IR with and without
them, and the live maps of random control-flow graphs), so the compiled loop and every result are the same (the golden outputs are unchanged). They wrap
numba's functions and do not replace their logic; where a numba version no longer has these internals
nothing is changed (:func:`install` says which are in place). ``PHEVSIM_NUMBA_STOCK`` leaves numba's own
in place: ``1`` all four, or a comma-separated list of ``copy``, ``callees``, ``ssa``, ``live``
(``bench/compile_time.py`` compares them).
"""
import contextlib
import copy
import functools
import os

import numpy as np

_PATCHES = {}  # part -> [(object, attribute, numba's own, the wrapper)]
_CALLEES = []  # one dict per outermost inlining pass in progress: a callee's key -> its untyped IR
_COPIES = []   # one dict per inline_ir call in progress: id(scope) -> the memo its blocks' copies share
_SSA_INDEX = []   # one dict per _run_ssa call in progress: variable name -> labels of the blocks naming it


class _SharedMemoCopy:
    """The ``copy`` module as numba's inliner sees it: inside an ``inline_ir`` call, the deep copies of
    the blocks of one scope share one memo; everything else is :mod:`copy` itself."""

    def deepcopy(self, x, memo=None):
        if memo is None and _COPIES:
            scope = getattr(x, "scope", None)
            if scope is not None:
                memo = _COPIES[-1].setdefault(id(scope), {})
        return copy.deepcopy(x, memo)

    def __getattr__(self, name):
        return getattr(copy, name)


def _install_copy() -> bool:
    try:
        from numba.core import inline_closurecall as icc
        worker = icc.InlineWorker
        original = worker.inline_ir
    except (ImportError, AttributeError):
        return False
    if "copy" in _PATCHES:
        return True
    if getattr(icc, "copy", None) is not copy:   # not the structure this was written for: leave it
        return False

    @functools.wraps(original)
    def inline_ir(self, *args, **kwargs):
        _COPIES.append({})
        try:
            return original(self, *args, **kwargs)
        finally:
            _COPIES.pop()

    _patch("copy", [(icc, "copy", copy, _SharedMemoCopy()), (worker, "inline_ir", original, inline_ir)])
    return True


def _patch(part, sites):
    for obj, attr, _, new in sites:
        setattr(obj, attr, new)
    _PATCHES[part] = sites


@contextlib.contextmanager
def stock():
    """numba's own passes while the block runs (for comparisons); the faster ones again after it."""
    for sites in _PATCHES.values():
        for obj, attr, own, _ in sites:
            setattr(obj, attr, own)
    try:
        yield
    finally:
        for sites in _PATCHES.values():
            for obj, attr, _, new in sites:
                setattr(obj, attr, new)


def _callee_key(worker, func, enable_ssa):
    flags = tuple(sorted((k, repr(v)) for k, v in worker.flags.values().items() if k != "enable_ssa"))
    return (func, enable_ssa, id(worker.typingctx), id(worker.targetctx), flags, repr(worker.locals))


def _install_callee_ir() -> bool:
    try:
        from numba.core import bytecode, untyped_passes
        from numba.core import inline_closurecall as icc
        worker, inliner = icc.InlineWorker, untyped_passes.InlineInlinables
        original_run, original_untyped, original_inline = (inliner.run_pass, worker.run_untyped_passes,
                                                           worker.inline_function)
        bytecode.FunctionIdentity._unique_ids
    except (ImportError, AttributeError):
        return False
    if "callees" in _PATCHES:
        return True
    inlining = []   # True while an inline_function call asks for its callee's IR

    @functools.wraps(original_run)
    def run_pass(self, state):
        if _CALLEES:   # a callee's own inlining, within the outermost pass: its cache
            return original_run(self, state)
        _CALLEES.append({})
        try:
            return original_run(self, state)
        finally:
            _CALLEES.pop()

    @functools.wraps(original_inline)
    def inline_function(self, *args, **kwargs):
        inlining.append(True)
        try:
            return original_inline(self, *args, **kwargs)
        finally:
            inlining.pop()

    @functools.wraps(original_untyped)
    def run_untyped_passes(self, func, enable_ssa=False):
        if not (_CALLEES and inlining and inlining[-1]):
            return original_untyped(self, func, enable_ssa)
        inlining.append(False)   # (the callee's own pipeline runs with this wrapper as numba's)
        try:
            cache = _CALLEES[0]
            key = _callee_key(self, func, enable_ssa)
            if key not in cache:
                cache[key] = original_untyped(self, func, enable_ssa)
            self.flags.enable_ssa = enable_ssa   # (as numba's own leaves the flags)
            ir = cache[key].copy()   # new blocks (inline_ir deep-copies them before it changes anything)
            ir.func_id = copy.copy(ir.func_id)   # and a name of its own, as a fresh run gives
            uid = next(bytecode.FunctionIdentity._unique_ids)
            ir.func_id.unique_id, ir.func_id.unique_name = uid, f"{ir.func_id.func_qualname}${uid}"
            return ir
        finally:
            inlining.pop()

    _patch("callees", [(inliner, "run_pass", original_run, run_pass),
                       (worker, "run_untyped_passes", original_untyped, run_untyped_passes),
                       (worker, "inline_function", original_inline, inline_function)])
    return True


def _occurrences(blocks) -> dict:
    """Variable name -> the labels (in the blocks' order) of the blocks whose statements name it."""
    index = {}
    for label, block in blocks.items():
        for stmt in block.body:
            for var in stmt.list_vars():
                labels = index.setdefault(var.name, [])
                if not labels or labels[-1] != label:
                    labels.append(label)
    return index


def _install_ssa() -> bool:
    try:
        from numba.core import ssa
        original_run_ssa, original_rewrite = ssa._run_ssa, ssa._run_block_rewrite
        ssa._fresh_vars, ssa._fix_ssa_vars   # (the two callers of the rewrite this narrows)
    except (ImportError, AttributeError):
        return False
    if "ssa" in _PATCHES:
        return True

    @functools.wraps(original_run_ssa)
    def _run_ssa(blocks):
        _SSA_INDEX.append(_occurrences(blocks) if blocks else {})
        try:
            return original_run_ssa(blocks)
        finally:
            _SSA_INDEX.pop()

    @functools.wraps(original_rewrite)
    def _run_block_rewrite(blocks, states, handler):
        varname = states.get("varname")
        if not _SSA_INDEX or varname is None:
            return original_rewrite(blocks, states, handler)
        # the blocks that do not name the variable come out of the rewrite unchanged: keep them
        named = original_rewrite({lb: blocks[lb] for lb in _SSA_INDEX[-1].get(varname, ()) if lb in blocks},
                                 states, handler)
        out = dict(blocks)
        out.update(named)
        return out

    _patch("ssa", [(ssa, "_run_ssa", original_run_ssa, _run_ssa),
                   (ssa, "_run_block_rewrite", original_rewrite, _run_block_rewrite)])
    return True


def live_map(cfg, blocks, var_use_map, var_def_map):
    """numba's ``analysis.compute_live_map`` (the variables alive at the entry of each block: the same
    two fix points, definitions reaching each block, then uses pushed back to the predecessors where
    they are defined or reach) on bit sets: one Python integer a block, a bit a variable, instead of a
    set of names a block. The result is the same dict of sets."""
    bit = {}

    def mask(names):
        m = 0
        for n in names:
            i = bit.get(n)
            if i is None:
                i = bit[n] = len(bit)
            m |= 1 << i
        return m
    use = {k: mask(var_use_map.get(k, ())) for k in blocks}
    dfn = {k: mask(var_def_map.get(k, ())) for k in blocks}
    topo = cfg.topo_order()
    succ = {k: [o for o, _ in cfg.successors(k)] for k in topo}
    pred = {k: [i for i, _ in cfg.predecessors(k)] for k in topo}

    reach = {}   # the definitions (or uses) reaching a block's entry: numba's def_reach
    changed = True
    while changed:
        changed = False
        for k in topo:
            old = reach.get(k, 0)
            r = old | dfn.get(k, 0) | use.get(k, 0)
            if r != old or k not in reach:
                reach[k] = r
                changed = changed or r != old
            for o in succ[k]:
                old_o = reach.get(o, 0)
                new_o = old_o | r
                if new_o != old_o:
                    reach[o] = new_o
                    changed = True

    live = dict(use)   # numba's liveness: a use, reaching the predecessor and not defined in it
    changed = True
    while changed:
        changed = False
        for k in reversed(topo):
            for i in pred[k]:
                cur = live[i]
                new = cur | (live[k] & reach.get(i, 0) & ~dfn.get(i, 0))
                if new != cur:
                    live[i] = new
                    changed = True

    names = np.array(list(bit) or [""], dtype=object)
    width = max(len(bit), 1)
    out = {}
    for k in blocks:
        m = live[k]
        if not m:
            out[k] = set()
            continue
        bits = np.unpackbits(np.frombuffer(m.to_bytes((width + 7) // 8, "little"), np.uint8),
                             bitorder="little")
        out[k] = set(names[np.flatnonzero(bits)].tolist())
    return out


def _install_live_map() -> bool:
    try:
        from numba.core import analysis, ir_utils
        own = analysis.compute_live_map
        if ir_utils.compute_live_map is not own:
            return False
    except (ImportError, AttributeError):
        return False
    if "live" in _PATCHES:
        return True

    @functools.wraps(own)
    def compute_live_map(cfg, blocks, var_use_map, var_def_map):
        return live_map(cfg, blocks, var_use_map, var_def_map)
    _patch("live", [(analysis, "compute_live_map", own, compute_live_map),
                    (ir_utils, "compute_live_map", own, compute_live_map)])
    return True


_PARTS = {"copy": _install_copy, "callees": _install_callee_ir, "ssa": _install_ssa, "live": _install_live_map}


def install() -> dict:
    """Puts them in place (once per process) but those ``PHEVSIM_NUMBA_STOCK`` names (``1``: all).
    Returns which are in place: ``{"copy": bool, "callees": bool, "ssa": bool, "live": bool}`` (a part an
    earlier call put in place stays; :func:`stock` lifts them for a block)."""
    stock = os.environ.get("PHEVSIM_NUMBA_STOCK", "")
    stock = set(_PARTS) if stock.strip() == "1" else {s.strip() for s in stock.split(",")}
    for name, put in _PARTS.items():
        if name not in stock:
            put()
    return {name: name in _PATCHES for name in _PARTS}
