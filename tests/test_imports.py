"""The package's modules import each other without a cycle, and the kernel's compile-cache key depends
only on the sources the compiled loop reaches.

The import graph is read from the source with :mod:`ast` (nothing is imported): every ``import`` and
``from ... import`` of a module of the package, at any depth of the file (inside functions too),
relative imports resolved against the importing module's package. ``from pkg import name`` is an edge
to ``pkg.name`` when that is a module of the package, else to ``pkg``."""
import ast
import shutil
from pathlib import Path

import numba
import pytest

import phevsim
from phevsim.core import jit

ROOT = Path(phevsim.__file__).parent


def _modules(root: Path) -> dict[str, tuple[Path, bool]]:
    """{dotted module name: (file, is a package's __init__)} of every module under ``root``."""
    mods = {}
    for path in sorted(root.rglob("*.py")):
        parts = [root.name, *path.relative_to(root).with_suffix("").parts]
        is_pkg = parts[-1] == "__init__"
        mods[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return mods


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    mods = _modules(root)
    top = root.name

    def module_of(name: str) -> str | None:   # the longest prefix of name that is a module
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph = {}
    for mod, (path, is_pkg) in mods.items():
        pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = ".".join(pkg[:len(pkg) - node.level + 1] + (node.module.split(".") if node.module else []))
                else:
                    base = node.module or ""
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                if t == top or t.startswith(top + "."):
                    dep = module_of(t)
                    if dep is not None and dep != mod:
                        deps.add(dep)
        graph[mod] = deps
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle (a list of modules, the first repeated at the end) per group of modules that import
    each other, found by a depth-first walk; empty when the graph has none."""
    state, stack, cycles, in_cycle = {}, [], [], set()

    def walk(v):
        state[v] = "open"
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == "open":
                loop = stack[stack.index(w):] + [w]
                if not in_cycle.intersection(loop):
                    cycles.append(loop)
                in_cycle.update(loop)
            elif w not in state:
                walk(w)
        stack.pop()
        state[v] = "done"

    for v in sorted(graph):
        if v not in state:
            walk(v)
    return cycles


def test_the_graph_reads_relative_imports_and_imports_inside_functions():
    g = import_graph()
    assert "phevsim.components.engine" in g["phevsim.core.kernel"]   # from .components import ..., engine
    assert "phevsim.core.jit" in g["phevsim.components.engine"]      # from ..jit import kernel
    assert "phevsim.gui" in g["phevsim.cli.gui"]                     # inside the gui command: from .gui import serve
    assert "phevsim.events.performance" in g["phevsim.cli.events"]


def test_the_cycle_finder_names_a_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert find_cycles(g) == [["a", "b", "c", "a"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_in_the_package():
    """Counting the imports inside functions: every module's imports form a graph without a cycle."""
    cycles = find_cycles(import_graph())
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


@pytest.fixture
def package_copy(tmp_path):
    pkg = tmp_path / "phevsim"
    shutil.copytree(ROOT, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    return pkg


def test_the_cache_key_is_the_one_numba_uses():
    assert numba.config.CACHE_DIR.endswith("numba-" + jit._source_hash())


@pytest.mark.parametrize("edited", ["cli/main.py", "cli/run.py", "reporting/report.py", "cli/common.py", "validation/io.py", "gui/app.py"])
def test_editing_a_module_the_kernel_does_not_reach_keeps_the_cache_key(package_copy, edited):
    key = jit._source_hash(package_copy)
    assert key == jit._source_hash()   # the copy has the same sources
    f = package_copy / edited
    f.write_text(f.read_text(encoding="utf-8") + "\n# an edit\n", encoding="utf-8")
    assert jit._source_hash(package_copy) == key


@pytest.mark.parametrize("edited", ["core/kernel.py", "components/engine.py", "core/interp.py", "core/accounts.py"])
def test_editing_a_source_of_the_kernel_changes_the_cache_key(package_copy, edited):
    key = jit._source_hash(package_copy)
    f = package_copy / edited
    f.write_text(f.read_text(encoding="utf-8") + "\n# an edit\n", encoding="utf-8")
    assert jit._source_hash(package_copy) != key
