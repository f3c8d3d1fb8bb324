"""Expectations at scale: exact statistics of per-path values, reduced on the workers.

* :class:`Statistics` holds a count and exact sums (integers), so merging is exact and any
  grouping or order of merging gives the same mean and variance, correctly rounded.
* :func:`expectation` runs a planned simulation chunk by chunk (:mod:`srkmk._runner`: in
  this process, on threads, on a ``concurrent.futures`` executor or a dask cluster) and sends
  back only the statistics of φ(y_T), bit-identical to a serial run.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from . import _path_kernels
from . import _validation as check
from ._runner import run_chunks
from .integrate import plan_task

# --- exact sums -----------------------------------------------------------------------------------

_SHIFT = 1127  # a double is M · 2^E with |M| < 2^53 and E ≥ −1127: sums are integers in units of 2^-1127
_HALF = 2**27
_BUCKETS = 2 * _SHIFT  # bucket e holds mantissas scaled by 2^(e − 1127); doubles need e < 2100


def _exact_sums(x: np.ndarray) -> list[int]:
    """Exact Σ_p x[p, j] for each column j, as Python integers in units of 2^-1127."""
    x = np.ascontiguousarray(x, dtype=float)
    high = np.zeros((x.shape[1], _BUCKETS), dtype=np.int64)
    low = np.zeros_like(high)
    _path_kernels.exact_accumulate(x, high, low)
    sums = []
    for h, l in zip(high, low):
        used = np.flatnonzero(h | l)
        sums.append(sum((int(h[e]) * _HALF + int(l[e])) << int(e) for e in used))
    return sums


def _exact_squares(x: np.ndarray) -> list[int]:
    """Exact Σ_p x[p, j]² per column: x² = a² + 2ab + b² with x = a + b split into 26-bit halves
    (Veltkamp), three products that a double holds exactly."""
    c = x * (2.0**27 + 1.0)
    a = c - (c - x)
    b = x - a
    return [s + t + u for s, t, u in zip(_exact_sums(a * a), _exact_sums(2.0 * a * b), _exact_sums(b * b))]


@dataclass(frozen=True)
class Statistics:
    """Count, exact sum and exact sum of squares of per-path values; merging is exact.

    Built with :meth:`of` from values (paths, *shape) and combined with ``+``; because the
    sums are exact integers, any grouping and any order of merging give the same result, and
    :attr:`mean` and :attr:`variance` are the correctly rounded sample mean and variance.

    Attributes
    ----------
    count : int
    shape : tuple of int
        Shape of one value.
    sums, squares : tuple of int
        Σ x and Σ x² per entry, in units of :math:`2^{-1127}` (flattened).
    """

    count: int
    shape: tuple
    sums: tuple
    squares: tuple

    @classmethod
    def of(cls, values) -> Statistics:
        """The statistics of ``values`` (paths, *shape), which must be finite."""
        values = check.real_array("values", values)
        if values.ndim == 0 or values.shape[0] == 0:
            raise ValueError(f"`values` must have a leading paths axis with at least one path, got {values.shape}.")
        flat = values.reshape(values.shape[0], -1)
        return cls(values.shape[0], values.shape[1:], tuple(_exact_sums(flat)), tuple(_exact_squares(flat)))

    def __add__(self, other: Statistics) -> Statistics:
        if not isinstance(other, Statistics) or other.shape != self.shape:
            raise ValueError(f"can only merge Statistics of the same shape {self.shape}, got {other.shape if isinstance(other, Statistics) else type(other).__name__}.")
        return Statistics(self.count + other.count, self.shape,
                          tuple(a + b for a, b in zip(self.sums, other.sums)),
                          tuple(a + b for a, b in zip(self.squares, other.squares)))

    @classmethod
    def merge(cls, parts) -> list[Statistics]:
        """Merge chunk results run by run: ``parts`` is an iterable of lists (one list per chunk,
        one Statistics per run, the same runs in every list); returns one list of the merged
        Statistics per run. Exact, so any grouping or order of the chunks gives the same result."""
        total = None
        for chunk in parts:
            total = list(chunk) if total is None else [a + b for a, b in zip(total, chunk, strict=True)]
        if total is None:
            raise ValueError("`parts` must hold at least one list of Statistics, got none.")
        return total

    @property
    def mean(self) -> np.ndarray:
        """The correctly rounded sample mean, shape ``shape``."""
        scale = self.count << _SHIFT
        return np.array([float(Fraction(s, scale)) for s in self.sums]).reshape(self.shape)

    @property
    def variance(self) -> np.ndarray:
        """The correctly rounded sample variance (divisor count − 1), shape ``shape``."""
        n = self.count
        if n < 2:
            return np.full(self.shape, np.nan)
        scale = 1 << _SHIFT
        # (Σx² − (Σx)²/n)/(n − 1) with Σx = s/B, Σx² = q/B: (q B n − s²) / (B² n (n − 1))
        return np.array([float(Fraction(q * scale * n - s * s, scale * scale * n * (n - 1)))
                         for s, q in zip(self.sums, self.squares)]).reshape(self.shape)

    def half_width(self, z: float = 1.96) -> np.ndarray:
        """z · √(variance/count): the half-width of the normal confidence interval of the mean."""
        z = check.positive_float("z", z)
        return z * np.sqrt(self.variance / self.count)


# --- expectations ---------------------------------------------------------------------------------

def functional_values(phi, y: np.ndarray, where: str) -> np.ndarray:
    """``phi(y)`` checked: a finite real array with one row per path; ``where`` names the states."""
    value = np.asarray(phi(y))
    if value.dtype.kind not in "biuf" or value.ndim == 0 or value.shape[0] != y.shape[0] \
            or not np.isfinite(value).all():
        got = "non-finite values" if value.dtype.kind in "biuf" and value.ndim else f"{value.dtype} {value.shape}"
        raise ValueError(
            f"`phi` must return a finite real array with one row per path, shape ({y.shape[0]}, ...), but at "
            f"{where} it returned {got}; keep the leading paths axis of its argument."
        )
    return value.astype(float, copy=False)


def check_functional(phi, task) -> tuple[int, ...]:
    """Check ``phi`` at the first initial states of ``task``; return the shape of one value."""
    if not callable(phi):
        raise TypeError(f"`phi` must be a callable (paths, *state_shape) -> (paths, ...), got {type(phi).__name__}.")
    return functional_values(phi, task.initial_states(range(min(4, task.brownian.n_paths))), "y0").shape[1:]


class _Reduce:
    """Per chunk: Statistics of phi(final states) for every run (a picklable callable)."""

    def __init__(self, phi):
        self.phi = phi

    def __call__(self, finals):
        return [Statistics.of(functional_values(self.phi, y, "the final states")) for y in finals]


def expectation(sde, y0, runs, brownian, phi, *, chunk_paths=None, workers=None, executor=None,
                progress=False) -> list[Statistics]:
    """E[φ(y_T)] for several runs on the same Brownian paths, reduced chunk by chunk.

    Workers send back only :class:`Statistics` (exact sums), never the paths, so the memory
    on the client is O(size of φ), whatever the number of paths; the result is bit-identical
    for any executor, chunking or completion order.

    Parameters
    ----------
    sde, y0, runs, brownian
        As in :func:`srkmk.simulate`.
    phi : callable ``(paths, *state_shape) -> (paths, *shape)``
        The functional, applied to the final states of each run on the worker.
    chunk_paths, workers, executor, progress
        As in :func:`srkmk.simulate`; with an executor the default chunk holds about 0.5 s
        of work.

    Returns
    -------
    list of Statistics
        One per run: ``mean``, ``variance``, ``half_width()``.
    """
    task = plan_task(sde, y0, runs, brownian, chunk_paths=chunk_paths, workers=workers, executor=executor,
                     reduce=_Reduce(phi))
    check_functional(phi, task)
    return Statistics.merge(chunk for _, chunk in run_chunks(task, workers=workers, executor=executor,
                                                             progress=progress))
