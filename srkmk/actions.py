"""Lie group actions as small records (Munthe-Kaas 1999; paper Sec. 2.3–2.4).

An :class:`Action` of a group G with algebra g on a manifold M holds

* ``act(Ω, y) = Λ(exp Ω, y)``, the Lie algebra action λ,
* ``generator(v, y) = λ_*(v)(y) = d/ds λ(s v, y)|_{s=0}``, the vector field v generates,
* ``generator_jvp(v, y, dy) = D_y[λ_*(v)(y)][dy]``, its derivative in y (used for the
  ambient Itô drift ½ Σ F_i' F_i),

batched with paths first: Ω, v are ``(paths, d)`` and y, dy are ``(paths, *state_shape)``.
Users can build their own :class:`Action` from the same fields.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _kernels
from ._kernels import rows
from .lie import LieAlgebra, abelian, se3, so


@dataclass(frozen=True)
class Action:
    """A left Lie algebra action λ(Ω, y) = Λ(exp Ω, y) on a manifold.

    Attributes
    ----------
    name : str
    algebra : LieAlgebra
    state_shape : tuple of int
        Shape of one point of M, e.g. ``(3, 3)`` for SO(3).
    act : callable ``(Ω (paths, d), y (paths, *state_shape)) -> (paths, *state_shape)``
    generator : callable ``(v (paths, d), y) -> (paths, *state_shape)``
    generator_jvp : callable ``(v, y, dy) -> (paths, *state_shape)``, optional
        D_y[λ_*(v)(y)][dy]; when None, :func:`srkmk.directional_derivative` is used.
    """

    name: str
    algebra: LieAlgebra
    state_shape: tuple[int, ...]
    act: Callable
    generator: Callable
    generator_jvp: Callable | None = None


def translation(n: int) -> Action:
    """Rⁿ acted on by translation: λ(v, y) = y + v, λ_*(v)(y) = v (Sec. 2.4, example 1)."""
    return Action(
        name=f"translation on R^{n}",
        algebra=abelian(n),
        state_shape=(n,),
        act=lambda omega, y: y + omega,
        generator=lambda v, y: np.broadcast_to(v, y.shape).copy(),
        generator_jvp=lambda v, y, dy: np.zeros_like(dy),
    )


def left_multiplication(algebra: LieAlgebra, columns: int | None = None) -> Action:
    """A matrix Lie group acting on (n, k) matrices by λ(v, Y) = exp(v) Y, λ_*(v)(Y) = v̂ Y.

    With k = n (the default) and Y in the group this is the group acting on itself
    (Sec. 2.4, example 2); orthogonality and det are invariant for SO(n).
    """
    n = algebra.matrix_size
    return Action(
        name=f"left multiplication by exp({algebra.name})",
        algebra=algebra,
        state_shape=(n, n if columns is None else columns),
        act=lambda omega, y: algebra.exp(omega) @ y,
        generator=lambda v, y: algebra.hat(v) @ y,
        generator_jvp=lambda v, y, dy: algebra.hat(v) @ dy,
    )


def isospectral(n: int) -> Action:
    """SO(n) acting on symmetric matrices by conjugation (Sec. 2.4, example 3).

    λ(v, Y) = exp(v̂) Y exp(−v̂) and λ_*(v)(Y) = [v̂, Y]; the eigenvalues of Y are invariant.
    """
    algebra = so(n)

    def act(omega, y):
        Q = algebra.exp(omega)
        return Q @ y @ np.swapaxes(Q, -1, -2)

    def commutator(v, y):
        V = algebra.hat(v)
        return V @ y - y @ V

    return Action(
        name=f"isospectral conjugation on Sym({n})",
        algebra=algebra,
        state_shape=(n, n),
        act=act,
        generator=commutator,
        generator_jvp=lambda v, y, dy: commutator(v, dy),
    )


def _se3_dual_generator(v, y):
    # λ_*(ω, u)(π, p) = (ω×π + u×p, ω×p)   (MATH §8)
    return rows(_kernels.se3_dual_generator, v, y)


def _se3_dual_act(omega, y):
    # Λ((R, r), (π, p)) = (Rπ + r × (Rp), Rp), with (R, r) = exp(Ω) in SE(3)   (MATH §8)
    return rows(_kernels.se3_dual_act, omega, y)


def se3_dual() -> Action:
    """SE(3) acting on se(3)* ≅ R⁶, y = (π, p) (Sec. 2.4, example 4, and Sec. 4).

    The action is linear in y, so its generator's derivative in y is the generator itself.
    The Casimirs π·p and |p|² are invariant.
    """
    return Action(
        name="SE(3) on se(3)*",
        algebra=se3,
        state_shape=(6,),
        act=_se3_dual_act,
        generator=_se3_dual_generator,
        generator_jvp=lambda v, y, dy: _se3_dual_generator(v, dy),
    )
