"""The structure the code keeps: the loop composes a topology's subsystem steps (phevsim.powertrains) and
stays short; no function of the package is long."""
import ast
from pathlib import Path

import phevsim

ROOT = Path(phevsim.__file__).parent


def _functions(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.end_lineno - node.lineno + 1


def test_the_loop_is_short_and_composes_the_powertrains_steps():
    run = dict(_functions(ROOT / "core" / "kernel.py"))["run"]
    assert run <= 120, f"kernel.run has {run} lines"
    src = (ROOT / "core" / "kernel.py").read_text(encoding="utf-8")
    steps = [n for n, _ in _functions(ROOT / "powertrains" / "through_the_road.py")]
    assert len(steps) >= 10
    for name in steps:   # every subsystem step of the topology is called by the loop
        assert f"pt.{name}(" in src, name
    assert "sh.genset(" in src


def test_no_function_in_the_package_is_over_150_lines():
    long = [(p.relative_to(ROOT).as_posix(), n, k) for p in ROOT.rglob("*.py") for n, k in _functions(p) if k > 150]
    assert not long, long


def test_the_tests_mirror_the_source_tree():
    """Every folder of tests (but its data and goldens) is named after a subpackage of the source, and each
    subpackage with tests of its own has its folder."""
    tests = Path(__file__).resolve().parents[1]
    folders = {d.name for d in tests.iterdir() if d.is_dir() and d.name not in ("data", "golden", "__pycache__")
               and not d.name.startswith(".")}
    packages = {d.name for d in ROOT.iterdir() if (d / "__init__.py").is_file()}
    assert folders and folders <= packages, folders - packages
    assert {"components", "powertrains", "validation", "studies", "gui"} <= folders
    names = [p.name for p in tests.rglob("test_*.py")]
    assert len(names) == len(set(names)), "a test file name twice"


def test_no_powertrain_step_books_an_account_by_name():
    """The powertrains' steps compute; the components book their own accounts (their ``book`` functions,
    from their group's first account): no account is indexed by name, and no two-way flow is split, in a
    topology's module."""
    from phevsim import powertrains
    for path in sorted(Path(powertrains.__file__).parent.glob("*.py")):
        src = path.read_text(encoding="utf-8")
        assert "acc[" not in src and "book_signed" not in src, path.name


def test_the_bus_step_books_through_its_components():
    """The high-voltage bus's step computes the powers; the motor's electrical side, the inverter, the pack,
    the DC-DC, the alternator and the cooling loop book their own accounts and write their own channels
    (their ``book``), so a loss added to one of them touches its module alone."""
    import inspect
    from phevsim.powertrains import through_the_road as pt
    src = inspect.getsource(pt.electrical.py_func if hasattr(pt.electrical, "py_func") else pt.electrical)
    assert "acc[" not in src and "out[row" not in src and "book_signed" not in src
    for call in ("motor.book_electrical(", "inverter.book(", "battery.book(", "dcdc.book(", "alternator.book(",
                 "thermal.book("):
        assert call in src, call
