"""The one place that decides how phevsim's kernel is compiled.

Every function of the hot loop is decorated with :func:`kernel` (or :func:`kernel_inline`, the same
inlined into its callers): numba ``njit`` with an on-disk cache. With ``NUMBA_DISABLE_JIT=1`` numba turns the decorator into a no-op, so the same code runs as
plain Python for debugging and coverage.

numba's cache only notices changes to the file of the function it compiled, not to the functions
it inlined from other modules. phevsim therefore keeps its cache in a folder named after a hash of
the source files the compiled loop reaches: the loop's module and every module of the package it
imports, followed through their imports (read from the source, not by importing it). Any edit to a
component starts a fresh cache; an edit to the command line, the reports or the measured-data layer
does not. The folder is under ``$NUMBA_CACHE_DIR`` if set, else ``~/.cache/phevsim``.

Importing this module also puts :mod:`.numba_compile` in place: four of numba's front-end steps
without their repeated work, which cuts the first compile by more than half and changes nothing it produces.
"""
import hashlib
import os
import sys
from pathlib import Path

import numba
from numba import njit

from . import numba_compile


PACKAGE_ROOT = Path(__file__).resolve().parent.parent   # the phevsim package's folder
KERNEL_ROOTS = ("core.kernel",)   # the compiled loop's modules; everything they import is hashed with them
KERNEL_ENTRY = ("core.kernel", "run")   # the compiled loop's module and function: its cache index marks a warm cache


def _module_file(root: Path, dotted: str) -> Path | None:
    base = root.joinpath(*dotted.split("."))
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def kernel_sources(root: Path | None = None) -> list[Path]:
    """The package's source files the compiled loop reaches: the modules of :data:`KERNEL_ROOTS` and,
    transitively, every module of the package they import (relative or ``phevsim.`` imports, at any
    depth of the file, read with :mod:`ast`)."""
    import ast
    root = root or PACKAGE_ROOT
    todo, seen = list(KERNEL_ROOTS), {}
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        path = _module_file(root, mod)
        if path is None:
            continue
        seen[mod] = path
        pkg = mod.split(".")[:-1] if path.name != "__init__.py" else mod.split(".")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg[:len(pkg) - node.level + 1] + (node.module.split(".") if node.module else [])
                elif node.module and node.module.split(".")[0] == "phevsim":
                    base = node.module.split(".")[1:]
                else:
                    continue
                if base:   # (``from . import x``: x, not the package's own __init__)
                    todo.append(".".join(base))
                todo.extend(".".join(base + [a.name]) for a in node.names)
            elif isinstance(node, ast.Import):
                todo.extend(".".join(a.name.split(".")[1:]) for a in node.names if a.name.startswith("phevsim."))
    return sorted(set(seen.values()))


def _source_hash(root: Path | None = None) -> str:
    """The cache key: numba's version and the path and content of every file of :func:`kernel_sources`
    (of the package at ``root``, default this one)."""
    h = hashlib.sha1(numba.__version__.encode())
    root = root or PACKAGE_ROOT
    for p in kernel_sources(root):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "phevsim")
    return os.path.join(base, "numba-" + _source_hash())


numba.config.CACHE_DIR = _cache_dir()
numba_compile.install()   # two of numba's front-end passes without their repeated work (a faster first compile)


def cache_is_cold(dispatcher=None) -> bool:
    """True when the compiled loop is not in the cache yet (no index file of ``kernel.run`` in the folder
    numba keeps it in, under the cache folder named after the sources' hash) and not compiled in this
    process: the next run compiles. One directory listing, no loading of the compiled code. Without
    ``dispatcher``: :data:`KERNEL_ENTRY`'s (read by name: the kernel imports this module, not the other
    way round)."""
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        return False
    if dispatcher is None:   # the loaded kernel's, if it is loaded (this module does not import the kernel)
        dispatcher = getattr(sys.modules.get(f"{PACKAGE_ROOT.name}.{KERNEL_ENTRY[0]}"), KERNEL_ENTRY[1], None)
    if dispatcher is None:   # not loaded: its index file anywhere under the cache folder
        folder, stem, name = numba.config.CACHE_DIR, KERNEL_ENTRY[0].rpartition(".")[2], KERNEL_ENTRY[1]
    else:
        if getattr(dispatcher, "signatures", None):
            return False
        py = getattr(dispatcher, "py_func", dispatcher)   # (a plain function: a wrapper a benchmark put in its place)
        try:
            from numba.core.caching import _UserProvidedCacheLocator
            loc = _UserProvidedCacheLocator.from_function(py, py.__code__.co_filename)
            folder = loc.get_cache_path()
        except Exception:   # another numba layout: look anywhere under the cache folder
            folder = numba.config.CACHE_DIR
        name = py.__qualname__
        stem = os.path.splitext(os.path.basename(py.__code__.co_filename))[0]
    for _, _, files in os.walk(folder):
        if any(f.startswith(f"{stem}.{name}-") and f.endswith(".nbi") for f in files):
            return False
    return True


# The loop creates no array: every array it touches is made by the caller, who keeps it alive for the
# call. So it is compiled without numba's reference-counted memory (``_nrt=False``): with it, every pass
# of a component's packed data (a NamedTuple holding its maps) into an inlined step increfs and decrefs
# each of its arrays, an atomic operation each, and those were more than half of a step's time
# (docs/performance.md). A plug-in controller's loop keeps them (:func:`kernel_with_nrt`): a user's
# control may create arrays.
OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy", "_nrt": False}


def kernel(fn):
    # error_model="numpy": a float division by zero gives inf/nan, which the kernel's non-finite
    # guard reports with the time and the component, instead of raising inside the compiled loop
    return njit(**OPTIONS)(fn)


def kernel_inline(fn):
    """:func:`kernel`, inlined by numba into its callers (``inline="always"``, before LLVM). Used for
    the small hot helpers called many times a step (the table look-ups, the battery, the controller):
    their call overhead with NamedTuple arguments was about a third of the loop (docs/performance.md);
    inlining them costs compile time and changes no result. The first call compiles in 35-40 s on a
    2-core machine (``bench/compile_time.py``: numba's typing 16 s, which includes compiling the
    functions the loop calls without inlining, lowering with LLVM 15 s, inlining 5 s), with the four
    front-end steps of :mod:`.numba_compile` in place; with numba's own, about 100 s. Without numba's
    inlining the loop compiles faster but runs 3 times slower, with only the powertrain's subsystem
    steps apart 2.3 times slower."""
    return njit(**OPTIONS, inline="always")(fn)


def kernel_with_nrt(fn):
    """:func:`kernel` with numba's reference-counted memory: a plug-in controller's loop, whose control
    may create arrays."""
    return njit(**dict(OPTIONS, _nrt=True))(fn)


def kernel_inline_with_nrt(fn):
    """:func:`kernel_inline` with numba's reference-counted memory (a plug-in controller's functions)."""
    return njit(**dict(OPTIONS, _nrt=True), inline="always")(fn)
