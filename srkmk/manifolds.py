"""Manifolds a state may be declared to lie on, so that an initial value off it is refused.

An action's orbits are manifolds, and an SRKMK path stays on the orbit of its initial value, whatever
that value is: the rotation of R³ keeps every sphere |x| = r, left multiplication keeps every coset
of SO(n). So srkmk never guesses which orbit a user means. A user who means one, the unit sphere or
the rotation group, says so with ``ManifoldSDE(..., manifold=unit_sphere())``; then
:func:`srkmk.simulate`, :func:`srkmk.solve` and :func:`srkmk.expectation` refuse an initial value
that is not on it, with the distance and the fix.

A :class:`Manifold` is a record: a name, the state shape it needs (or None for any), a residual
that is zero on the manifold, the tolerance that counts as zero, and the fix to suggest.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _validation as check


@dataclass(frozen=True)
class Manifold:
    """A manifold M that states may be declared to lie on.

    Attributes
    ----------
    name : str
        E.g. ``"the unit sphere S²"``.
    state_shape : tuple of int or None
        The shape of one point of M, or None if the residual takes any shape.
    residual : callable ``(paths, *state_shape) -> (paths,)``
        A distance from M, zero on M.
    tolerance : float
        Residuals at most this count as on M (rounding of a state given in decimals).
    fix : str
        How to put a state on M, for the error message.
    """

    name: str
    state_shape: tuple[int, ...] | None
    residual: Callable
    tolerance: float
    fix: str

    def __post_init__(self):
        for key in ("name", "fix"):
            if not isinstance(getattr(self, key), str) or not getattr(self, key):
                raise ValueError(f"`{key}` must be a non-empty string, got {getattr(self, key)!r}.")
        if self.state_shape is not None:
            check.state_shape("state_shape", self.state_shape)
        check.function("residual", self.residual, "(paths, *state_shape) -> (paths,)")
        object.__setattr__(self, "tolerance", check.positive_float("tolerance", self.tolerance))

    def check(self, argument: str, y: np.ndarray) -> None:
        """Raise ValueError naming ``argument`` if a state of ``y`` (paths, *state_shape) is off M."""
        distance = np.asarray(self.residual(y), dtype=float)
        worst = int(np.argmax(distance))
        if not distance[worst] <= self.tolerance:
            raise ValueError(
                f"`{argument}` must lie on {self.name} (residual at most {self.tolerance:g}), got a residual of "
                f"{distance[worst]:.3g} (path {worst}); {self.fix}, or leave `manifold=None` to integrate on the "
                "orbit of the initial value."
            )


def unit_sphere(dim: int = 3) -> Manifold:
    """The unit sphere S^(dim−1) = {x ∈ R^dim : |x| = 1}; residual ||x| − 1|."""
    dim = check.positive_int("dim", dim)
    return Manifold(f"the unit sphere S^{dim - 1}" if dim != 3 else "the unit sphere S²", (dim,),
                    lambda x: np.abs(np.linalg.norm(x.reshape(len(x), -1), axis=1) - 1.0), 1e-12,
                    "divide it by its norm, y0 / np.linalg.norm(y0)")


def orthogonal_group(n: int = 3, *, special: bool = True) -> Manifold:
    """SO(n) (``special=True``) or O(n): the n × n matrices Y with YᵀY = I (and det Y = 1);
    residual max |YᵀY − I|, plus |det Y − 1| for SO(n)."""
    n = check.positive_int("n", n)
    check.flag("special", special)

    def residual(y):
        y = y.reshape(len(y), n, n)
        r = np.abs(np.swapaxes(y, 1, 2) @ y - np.eye(n)).max(axis=(1, 2))
        return r + np.abs(np.linalg.det(y) - 1.0) if special else r

    return Manifold(f"{'SO' if special else 'O'}({n})", (n, n), residual, 1e-12,
                    "replace it by the nearest orthogonal matrix, scipy.linalg.polar(y0)[0]")
