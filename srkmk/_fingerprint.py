"""A fingerprint of what determines a user function's machine code, to name its cached kernel.

numba finds a cached kernel by its name (and the source file of its template), not by what it
calls. A kernel bound to a user's row functions (:class:`srkmk.RowMaps`) is therefore cached under
a name that holds a hash of everything numba freezes into it when it compiles:

* the functions' code objects (bytecode, constants, names, nested code), by ``marshal``;
* the values of their closure cells and of the globals they read, which numba compiles in as
  constants: numbers, strings, tuples, numpy arrays and scalars (their bytes, dtype and shape),
  modules (by name), and other functions (recursively, by the same rule).

A changed body, constant, closure value or called function changes the hash, so the kernel is
compiled afresh; the same functions in a new process find the kernel on disk. A function that
reads any other kind of object gets no fingerprint (None), and its kernel is compiled once per
process, uncached, as before.
"""
from __future__ import annotations

import builtins
import dis
import hashlib
import marshal
import types

import numpy as np

_PLAIN = (bool, int, float, complex, str, bytes, type(None))


def fingerprint(*functions) -> str | None:
    """The hex hash of ``functions`` (plain functions or numba dispatchers), or None if one of
    them reads an object whose value cannot be hashed (module docstring)."""
    digest, seen = hashlib.sha256(), set()

    def add(value) -> bool:
        if isinstance(value, _PLAIN):
            digest.update(f"{type(value).__name__}:{value!r};".encode())
            return True
        if isinstance(value, (np.ndarray, np.generic)):
            array = np.asarray(value)
            digest.update(f"array:{array.dtype.str}:{array.shape};".encode())
            digest.update(np.ascontiguousarray(array).tobytes())
            return True
        if isinstance(value, tuple):
            digest.update(f"tuple:{len(value)};".encode())
            return all(add(item) for item in value)
        if isinstance(value, types.ModuleType):
            digest.update(f"module:{value.__name__};".encode())
            return True
        function = getattr(value, "py_func", value)  # a numba dispatcher compiles its py_func
        if isinstance(function, types.FunctionType):
            return add_function(function)
        return False

    def add_function(function: types.FunctionType) -> bool:
        if function in seen:
            digest.update(b"seen;")
            return True
        seen.add(function)
        digest.update(marshal.dumps(function.__code__))
        if not add(function.__defaults__ or ()):
            return False
        for cell in function.__closure__ or ():
            if not add(cell.cell_contents):
                return False
        for name in sorted(_global_names(function.__code__)):
            if name in function.__globals__:
                digest.update(f"global:{name};".encode())
                if not add(function.__globals__[name]):
                    return False
            elif not hasattr(builtins, name):
                return False  # a name bound later: its value is not known yet
        return True

    return digest.hexdigest()[:16] if all(add(fn) for fn in functions) else None


def _global_names(code: types.CodeType) -> set[str]:
    """The names a code object and the code nested in it read as globals."""
    names = {ins.argval for ins in dis.get_instructions(code) if ins.opname in ("LOAD_GLOBAL", "LOAD_NAME")}
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _global_names(const)
    return names
