"""Maps f_0, …, f_m : M → g given as data or as compiled row functions: the fast path.

A :class:`srkmk.ManifoldSDE` always carries the maps as numpy callables, batched over paths.
When it also carries them in one of the two forms below, and its action has a compiled
implementation (``action.kernel``, as the built-in actions of :mod:`srkmk.actions` do), the
integrator runs whole blocks of steps in one compiled kernel instead (see :mod:`srkmk.integrate`):

* :class:`AffineMaps`, f_k(y) = L_k y + c_k: linear, constant and affine maps, which cover
  the underwater vehicle (f_k = −diag(I_k⁻¹, M_k⁻¹) y) and Brownian motions with constant
  noise generators. No compilation beyond srkmk's own cached kernels.
* :class:`RowMaps`, user functions on one state: ``evaluate(k, y, params, out)`` writes f_k(y)
  into ``out`` (d,) and ``jvp(k, y, dy, params, out)`` writes Df_k(y)[dy], for k = 0..m, with
  y, dy the state flattened in C order, shape (D,). Write them as plain Python on scalars and
  arrays (the subset numba compiles); srkmk compiles them once per process.

States are flattened in C order: for SO(3), y[3 i + j] = Y[i, j].
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _jit
from . import _validation as check
from ._fingerprint import fingerprint


@dataclass(frozen=True, eq=False)
class AffineMaps:
    """f_k(y) = L_k y + c_k for k = 0..m, with y flattened in C order.

    Parameters
    ----------
    L : array, shape (m + 1, d, D)
        Linear parts (d = algebra dimension, D = state size). Zeros cost nothing: only the
        nonzero entries are stored and used.
    c : array, shape (m + 1, d), optional
        Constant parts; default 0.
    """

    L: np.ndarray
    c: np.ndarray | None = None

    def __post_init__(self):
        L = check.real_array("L", self.L)
        if L.ndim != 3 or L.shape[0] < 2:
            raise ValueError(
                f"`L` must have shape (m + 1, d, D): one (d, D) matrix for f_0 and one per noise, "
                f"got shape {L.shape}."
            )
        c = np.zeros(L.shape[:2]) if self.c is None else check.real_array("c", self.c)
        if c.shape != L.shape[:2]:
            raise ValueError(f"`c` must have shape (m + 1, d) = {L.shape[:2]}, got {c.shape}.")
        # compressed rows: the nonzeros of row i of L_k are entries indptr[k d + i] : indptr[k d + i + 1]
        k, i, j = np.nonzero(L)
        rows = k * L.shape[1] + i
        indptr = np.searchsorted(rows, np.arange(L.shape[0] * L.shape[1] + 1)).astype(np.int64)
        for name, value in (("L", L), ("c", c), ("_indptr", indptr), ("_cols", j.astype(np.int64)),
                            ("_values", L[k, i, j])):
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @property
    def n_noise(self) -> int:
        return self.L.shape[0] - 1

    @property
    def dim(self) -> int:
        return self.L.shape[1]

    @property
    def size(self) -> int:
        return self.L.shape[2]

    @property
    def params(self) -> tuple:
        """The data as the compiled kernels read it: (indptr, cols, values, c)."""
        return self._indptr, self._cols, self._values, self.c

    def _linear(self, k: int, y: np.ndarray) -> np.ndarray:
        # L_k y over the stored nonzeros, row by row and left to right, as the kernels do: unlike
        # a BLAS product, the result of one path does not depend on how many are evaluated together
        flat = y.reshape(y.shape[0], -1)
        out = np.zeros((y.shape[0], self.dim))
        for i in range(self.dim):
            row = k * self.dim + i
            for n in range(self._indptr[row], self._indptr[row + 1]):
                out[:, i] += self._values[n] * flat[:, self._cols[n]]
        return out

    def evaluate(self, k: int) -> Callable:
        """f_k as a batched numpy callable ``(paths, *state_shape) -> (paths, d)``."""
        return lambda y: self._linear(k, y) + self.c[k]

    def jvp(self, k: int) -> Callable:
        """Df_k(y)[dy] = L_k dy as a batched numpy callable."""
        return lambda y, dy: self._linear(k, dy)


@dataclass(frozen=True, eq=False)
class RowMaps:
    """User maps f_0..f_m as row functions for the compiled fast path (module docstring).

    Attributes
    ----------
    evaluate : callable ``(k, y, params, out) -> None``
        Writes f_k(y), shape (d,), for one flattened state y, shape (D,); k = 0..m.
    jvp : callable ``(k, y, dy, params, out) -> None``
        Writes Df_k(y)[dy] (used for k = 1..m).
    params : ndarray
        Passed through to both (model constants).
    n_noise : int
        m.
    dim : int
        Algebra dimension d.
    fingerprint : str or None
        A hash of what ``evaluate`` and ``jvp`` compile to (their code, constants, closures and the
        globals they read; :mod:`srkmk._fingerprint`), under which the lane kernel bound to them is
        cached on disk: a second process with the same functions loads it instead of compiling
        it, and a changed body or constant compiles afresh. None when a function reads an object
        that cannot be hashed; its kernel is then compiled once per process.
    """

    evaluate: Callable
    jvp: Callable
    params: np.ndarray
    n_noise: int
    dim: int
    fingerprint: str | None = field(init=False)

    def __post_init__(self):
        for name in ("evaluate", "jvp"):
            if not callable(getattr(self, name)):
                raise ValueError(f"`{name}` must be a row function (k, y, ...) -> None, got {getattr(self, name)!r}.")
        check.positive_int("n_noise", self.n_noise)
        check.positive_int("dim", self.dim)
        object.__setattr__(self, "params", np.ascontiguousarray(check.real_array("params", self.params)))
        object.__setattr__(self, "fingerprint", fingerprint(self.evaluate, self.jvp))
        object.__setattr__(self, "evaluate", _jit.compile_rows(self.evaluate))
        object.__setattr__(self, "jvp", _jit.compile_rows(self.jvp))

    def evaluate_batch(self, k: int) -> Callable:
        """f_k as a batched callable ``(paths, *state_shape) -> (paths, d)``, looping over rows."""
        def f(y):
            flat = np.ascontiguousarray(y, dtype=float).reshape(y.shape[0], -1)
            out = np.empty((flat.shape[0], self.dim))
            for p in range(flat.shape[0]):
                self.evaluate(k, flat[p], self.params, out[p])
            return out
        return f

    def jvp_batch(self, k: int) -> Callable:
        """Df_k(y)[dy] as a batched callable, looping over rows."""
        def jvp(y, dy):
            flat = np.ascontiguousarray(y, dtype=float).reshape(y.shape[0], -1)
            dflat = np.ascontiguousarray(dy, dtype=float).reshape(dy.shape[0], -1)
            out = np.empty((flat.shape[0], self.dim))
            for p in range(flat.shape[0]):
                self.jvp(k, flat[p], dflat[p], self.params, out[p])
            return out
        return jvp
