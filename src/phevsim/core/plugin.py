"""Plug-in supervisory controllers: a user's ``control(veh, inp, out, mem)`` compiled into the loop.

numba cannot cache a compiled function that takes another compiled function as an argument, so a
plug-in is not passed to the loop: phevsim generates a copy of the loop's module (``kernel.py``) in
which the plug-in's function is bound where the loop calls it (``PLUGIN = True``), beside a copy of
the user's file, both named after a hash of the file's content, in the compile cache's folder. numba
caches that module like the shipped one, so a second run of the same file does not compile again; an
edit of the file gives a new hash and a fresh compile.

The interface (inputs, outputs, memory) is declared in :mod:`phevsim.components.controller`
(``INPUTS``, ``OUTPUTS``, ``MEMORY_SIZE``) and described in docs/controllers.md.
"""
from __future__ import annotations

import hashlib
import importlib.util
import inspect
import re
import sys
import types
from pathlib import Path

import numba
import numpy as np

from . import kernel, layout
from ..components import controller
from ..errors import InputError

PARAMETERS = ("veh", "inp", "out", "mem")
INPUT_DTYPE = np.dtype([(n, t) for n, t, _i, _d in controller.INPUTS])
OUTPUT_DTYPE = np.dtype([(n, t) for n, t, _i, _d in controller.OUTPUTS])
OUTPUT_NAMES = tuple(n for n, _t, _i, _d in controller.OUTPUTS)
_LOADED: dict[str, types.ModuleType] = {}
_STUB = re.compile(r"# >>> plug-in controller\n.*?# <<< plug-in controller\n", re.S)


_RECORDS = None   # (input record, output record) at their initial values


def records():
    """(input record, output record, memory): what the loop is given (also without a plug-in), fresh
    copies of records at the declared initial values (built once)."""
    global _RECORDS
    if _RECORDS is None:
        ci = np.zeros(1, INPUT_DTYPE).view(np.recarray)
        co = np.zeros(1, OUTPUT_DTYPE).view(np.recarray)
        for name, _t, init, _d in controller.INPUTS:
            ci[0][name] = init
        for name, _t, init, _d in controller.OUTPUTS:
            co[0][name] = init
        _RECORDS = (ci, co)
    return _RECORDS[0].copy(), _RECORDS[1].copy(), np.zeros(controller.MEMORY_SIZE)


def _folder() -> Path:
    d = Path(numba.config.CACHE_DIR) / "controllers"
    d.mkdir(parents=True, exist_ok=True)
    return d


def _write_once(path: Path, text: str) -> None:
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return   # (rewriting would change its time stamp, and numba's cache keys on it)
    tmp = path.with_suffix(f".{id(text)}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def _import(name: str, path: Path) -> types.ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return mod


def _kernel_source(user_module: str) -> str:
    src = Path(kernel.__file__).read_text(encoding="utf-8")
    src = re.sub(r"^from \.\. import", "from phevsim import", src, flags=re.M)
    src = re.sub(r"^from \.\.(\w)", r"from phevsim.\1", src, flags=re.M)
    src = re.sub(r"^from \. import", "from phevsim.core import", src, flags=re.M)
    src = re.sub(r"^from \.(\w)", r"from phevsim.core.\1", src, flags=re.M)
    src = src.replace("\nPLUGIN = False\n", "\nPLUGIN = True\n", 1)
    # the plug-in's loop with numba's reference-counted memory: a user's control may create arrays
    src, n = re.subn(r"^from phevsim\.core\.jit import kernel, kernel_inline$",
                     "from phevsim.core.jit import kernel_with_nrt as kernel, kernel_inline_with_nrt as kernel_inline",
                     src, count=1, flags=re.M)
    if n != 1:
        raise RuntimeError("kernel.py does not import its decorators as the plug-in's copy expects")
    bind = (f"from {user_module} import control as _user_control\n"
            "_plugin_control = kernel_inline(_user_control)\n")
    src, n = _STUB.subn(bind, src, count=1)
    if n != 1:
        raise RuntimeError("kernel.py has no plug-in controller stub")
    return src


def load(path) -> types.ModuleType:
    """The generated loop module of the controller file ``path`` (its ``run`` and ``finish``), after
    checking the file: it must define ``control(veh, inp, out, mem)``. A bad file is an InputError of
    one line naming it."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"controller {path}: no such file")
    text = p.read_text(encoding="utf-8", errors="replace")
    try:
        compile(text, str(p), "exec")
    except SyntaxError as e:
        raise InputError(f"controller {p}: line {e.lineno}: {e.msg}") from None
    key = hashlib.sha1(text.encode() + Path(kernel.__file__).read_bytes()).hexdigest()[:16]
    if key in _LOADED:
        return _LOADED[key]
    folder = _folder()
    user_name, kernel_name = f"phevsim_controller_{key}", f"phevsim_kernel_{key}"
    user_path = folder / f"{user_name}.py"
    _write_once(user_path, text)
    try:
        user = sys.modules.get(user_name) or _import(user_name, user_path)
    except Exception as e:   # an error at import: a missing module, a name error at the top level
        raise InputError(f"controller {p}: {type(e).__name__}: {_one_line(e)}") from None
    fn = getattr(user, "control", None)
    if fn is None or not callable(fn):
        raise InputError(f"controller {p}: defines no function control(veh, inp, out, mem)")
    py = getattr(fn, "py_func", fn)   # (already decorated with numba: its Python function)
    try:
        params = list(inspect.signature(py).parameters)
    except (TypeError, ValueError):
        params = None
    if params is None or len(params) != len(PARAMETERS):
        raise InputError(f"controller {p}: control must take (veh, inp, out, mem); it takes "
                         f"({', '.join(params or [])})")
    from .jit import kernel_inline_with_nrt as kernel_inline
    for name, obj in list(vars(user).items()):   # the file's other functions: compiled where they are called
        if isinstance(obj, types.FunctionType) and obj.__module__ == user_name and name != "control":
            setattr(user, name, kernel_inline(obj))
    if hasattr(fn, "py_func"):   # the loop compiles it inlined: give it the plain function
        user._user_control_py = py
        text_bind = "_user_control_py"
    else:
        text_bind = "control"
    kpath = folder / f"{kernel_name}.py"
    _write_once(kpath, _kernel_source(user_name).replace("import control as _user_control",
                                                          f"import {text_bind} as _user_control"))
    mod = sys.modules.get(kernel_name) or _import(kernel_name, kpath)
    mod.CONTROLLER_FILE = str(p)
    _LOADED[key] = mod
    return mod


def _one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split())
    return msg[:300] + ("..." if len(msg) > 300 else "")


def compile_error(path, e: BaseException) -> InputError:
    """A one-line InputError for a plug-in numba could not compile or that raised inside the loop."""
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    # numba's messages start with the failing stage; the first line that names the problem is kept
    first = next((ln for ln in lines if not ln.startswith(("Failed in", "During:", "File \"", "^"))), lines[0] if lines else "")
    return InputError(f"controller {path}: numba cannot compile or run it: {type(e).__name__}: {first[:300]}")


def output_error(path, ks, t_s: float) -> InputError:
    i = int(ks[0].controller_error) - 1
    name = OUTPUT_NAMES[i] if 0 <= i < len(OUTPUT_NAMES) else "?"
    return InputError(f"controller {path}: output {name} is not finite at t = {t_s:.2f} s")
