"""Floating-point operations per path-step of the compiled kernels, counted as they execute.

The method: in a process with ``SRKMK_DISABLE_JIT=1`` the lane kernel of :mod:`srkmk._lanes` is
plain Python, the same source numba compiles. It runs there on one full lane of AUV paths for
two steps, with every state, increment and workspace entry a :class:`Counted` float, which
counts each addition, subtraction, multiplication and division it takes part in (numpy scalars
defer to it), and with ``math.sqrt`` counted apart. Operations on the tableau's and the step's
constants alone (A0_ij h, √h) are not per path and are not counted; comparisons, selects, loads
and stores are not flops. The count is exact for the arithmetic of the compiled kernel as long
as LLVM keeps it, which IEEE arithmetic (no fast-math, :mod:`srkmk._jit`) requires: it may not
remove, fuse or reassociate a floating-point operation. Increments (the random number
generation) are not part of the kernel and are not counted.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import types

import numpy as np

from .. import _jit, _lanes
from ..brownian import BrownianPaths
from ..models.auv import auv_initial_value, auv_sde
from ..solver import _EMPTY3, _EMPTY4, Solver, plan_stepper


class Counted(float):
    """A float that counts the +, −, ×, ÷ it takes part in (class attribute ``ops``)."""

    __array_ufunc__ = None  # numpy scalars and arrays defer to the reflected operators below
    ops = 0

    def _count(self, value):
        Counted.ops += 1
        return Counted(value)

    def __add__(self, other):
        return self._count(float(self) + float(other))

    def __radd__(self, other):
        return self._count(float(other) + float(self))

    def __sub__(self, other):
        return self._count(float(self) - float(other))

    def __rsub__(self, other):
        return self._count(float(other) - float(self))

    def __mul__(self, other):
        return self._count(float(self) * float(other))

    def __rmul__(self, other):
        return self._count(float(other) * float(self))

    def __truediv__(self, other):
        return self._count(float(self) / float(other))

    def __rtruediv__(self, other):
        return self._count(float(other) / float(self))

    def __neg__(self):
        return Counted(-float(self))


def _counted(array: np.ndarray) -> np.ndarray:
    if array.dtype.kind != "f":
        return array
    return np.array([Counted(v) for v in array.ravel()], dtype=object).reshape(array.shape)


def _count_in_this_process(scheme: str, form: str, q) -> dict:
    """The count for ``Solver(scheme, form=form, q=q)`` on the AUV (JIT disabled in this process)."""
    assert not _jit.AVAILABLE, "run with SRKMK_DISABLE_JIT=1: the kernels must be plain Python"
    sqrt_calls = [0]

    def sqrt(x):
        sqrt_calls[0] += 1
        return math.sqrt(x)

    counting = types.SimpleNamespace(sqrt=sqrt, isfinite=math.isfinite, pi=math.pi)
    _lanes.math = counting
    sde = auv_sde()
    _jit.AVAILABLE = True  # let the Stepper plan the compiled path; its kernels stay Python here
    try:
        stepper = plan_stepper(Solver(scheme, form=form, q=q), sde)
    finally:
        _jit.AVAILABLE = False
    entry, constants = stepper.kernel, stepper.constants
    entry.__globals__["math"] = counting  # the kernel is a copy of _lanes._advance with globals of its own
    P, S = _lanes.LANES, 2
    (grids,) = BrownianPaths(P, 1, S * 2.0**-10, S, seed=1).blocks(range(P), S, (1,), I10=stepper.uses_I10)
    inc = grids[1]
    Y = _counted(np.tile(auv_initial_value(), (P, 1)))
    I10 = _counted(inc.I10) if stepper.uses_I10 else _EMPTY3
    vectors, stages = _lanes.workspace(form == "srkmk", 6, 6, 1, stepper.plan.tableau.stages)
    vectors = tuple(_counted(v) for v in vectors)
    stages = tuple(_counted(a) for a in stages[:-1]) + (tuple(_counted(a) for a in stages[-1]),)
    bad, status = np.empty(P, dtype=np.int64), np.empty(P, dtype=np.int64)
    Counted.ops = 0
    entry(*constants, inc.h, Y, _counted(inc.dW), I10, _EMPTY4, False, _EMPTY3, bad, status, vectors, stages)
    return {"flops": Counted.ops / (P * S), "sqrt": sqrt_calls[0] / (P * S)}  # √h once a call: 1/(P S)


def count(scheme: str, form: str = "srkmk", q="default") -> dict:
    """Flops per path-step of the AUV kernel of ``Solver(scheme, form=form, q=q)``, counted in a
    subprocess (module docstring): ``{"flops": ..., "sqrt": ...}``."""
    code = (f"import json; from srkmk.bench.flops import _count_in_this_process as c; "
            f"print(json.dumps(c({scheme!r}, {form!r}, {q!r})))")
    env = dict(os.environ, SRKMK_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])
