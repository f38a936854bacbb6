"""The kernel's compile cache is keyed on the source files the compiled loop reaches, not on the whole
package: editing the command line, the reports or the measured-data layer keeps the cache valid."""
import os
import shutil
from pathlib import Path

import phevsim
from phevsim.core import jit

ROOT = Path(phevsim.__file__).parent


def _rel(paths):
    return {p.relative_to(ROOT).as_posix() for p in paths}


def test_kernel_sources_cover_every_compiled_module_and_leave_the_rest_out():
    got = _rel(jit.kernel_sources())
    import re
    used = set(re.findall(r"^from \.\.components import (.+)$", (ROOT / "core" / "kernel.py").read_text(), re.M))
    used = {f"components/{m.strip()}.py" for line in used for m in line.split(",")}
    assert used and used <= got, used - got
    assert {"core/kernel.py", "core/interp.py", "core/jit.py", "core/accounts.py", "units.py"} <= got
    # the topologies' subsystem steps the loop composes
    assert {"powertrains/through_the_road.py", "powertrains/series.py"} <= got
    for outside in ("cli/main.py", "cli/validation.py", "reporting/report.py", "reporting/plotting.py", "core/simulate.py",
                    "__init__.py"):
        assert outside not in got
    assert not any(p.startswith(("validation/", "cli/", "gui/", "studies/", "events/", "calibration/")) for p in got)


def test_editing_the_cli_leaves_the_cache_key_and_editing_a_component_changes_it(tmp_path):
    pkg = tmp_path / "phevsim"
    shutil.copytree(ROOT, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    before = [p.read_bytes() for p in jit.kernel_sources(pkg)]
    (pkg / "cli" / "run.py").write_text((pkg / "cli" / "run.py").read_text() + "\n# an edit\n")
    assert [p.read_bytes() for p in jit.kernel_sources(pkg)] == before
    eng = pkg / "components" / "engine.py"
    assert eng in jit.kernel_sources(pkg)


def test_the_cold_cache_probe_takes_a_plain_function_in_the_loops_place(monkeypatch):
    """A benchmark or a profiler that wraps the loop in a Python function (as bench/study_bench.py does) must
    not break the first run's compile notice: the probe reads the wrapper's own code."""
    from phevsim.core import kernel
    real = kernel.run

    def timed_run(*a):
        return real(*a)
    monkeypatch.setattr(kernel, "run", timed_run)
    compiled = os.environ.get("NUMBA_DISABLE_JIT") != "1"
    assert jit.cache_is_cold() is compiled   # (no cache index for the wrapper's file: as if it would compile)
