"""Lie group actions as small records (Munthe-Kaas 1999; paper Sec. 2.3–2.4).

An :class:`Action` of a group G with algebra g on a manifold M holds

* ``act(Ω, y) = Λ(exp Ω, y)``, the Lie algebra action λ,
* ``generator(v, y) = λ_*(v)(y) = d/ds λ(s v, y)|_{s=0}``, the vector field v generates,
* ``generator_jvp(v, y, dy) = D_y[λ_*(v)(y)][dy]``, its derivative in y (used for the
  ambient Itô drift ½ Σ F_i' F_i),

batched with paths first: Ω, v are ``(paths, d)`` and y, dy are ``(paths, *state_shape)``.
Users can build their own :class:`Action` from the same fields.

The built-in actions (on Rⁿ, so(3), se(3), and so(n) and gl(n) for any n) also hold a compiled
implementation (``kernel``, a :class:`srkmk._lanes.LaneAction`), which the integrator uses for
whole blocks of steps when the SDE's maps are given in a compiled form (:mod:`srkmk.maps`).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from ._lanes import SE3_DUAL, SO3_LEFT, TRANSLATION, LaneAction
from ._lanes_matrix import GL_LEFT, ISOSPECTRAL, SO_LEFT
from .lie import LieAlgebra, abelian, cross, se3, so, so3


@dataclass(frozen=True, eq=False, repr=False)
class Action:
    """A left Lie algebra action λ(Ω, y) = Λ(exp Ω, y) on a manifold.

    Parameters
    ----------
    name : str
    algebra : LieAlgebra
    state_shape : tuple of int
        Shape of one point of M, e.g. ``(3, 3)`` for SO(3).
    act : callable ``(Ω (paths, d), y (paths, *state_shape)) -> (paths, *state_shape)``
    generator : callable ``(v (paths, d), y) -> (paths, *state_shape)``
    generator_jvp : callable ``(v, y, dy) -> (paths, *state_shape)``, optional
        D_y[λ_*(v)(y)][dy]; when None, :func:`srkmk.directional_derivative` is used.
    kernel : LaneAction, optional
        The compiled implementation of this action, e.g. ``srkmk.rotation().kernel``; it must fit
        the algebra and the state shape.
    """

    name: str
    algebra: LieAlgebra
    state_shape: tuple[int, ...]
    act: Callable
    generator: Callable
    generator_jvp: Callable | None = None
    kernel: LaneAction | None = None

    def __repr__(self) -> str:
        return f"Action({self.name!r}, {self.algebra.name}, state_shape={self.state_shape})"

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise TypeError(f"`name` must be a string that describes the action, got {self.name!r}.")
        _algebra_argument("algebra", self.algebra)
        shape = check.state_shape("state_shape", self.state_shape)
        check.function("act", self.act, "(Ω (paths, d), y (paths, *state_shape)) -> (paths, *state_shape)")
        check.function("generator", self.generator, "(v (paths, d), y) -> (paths, *state_shape)")
        if self.generator_jvp is not None:
            check.function("generator_jvp", self.generator_jvp, "(v, y, dy) -> (paths, *state_shape), or None")
        if self.kernel is not None and not (isinstance(self.kernel, LaneAction)
                                            and self.kernel.fits(self.algebra, shape)):
            raise ValueError(
                f"`kernel` must be the compiled implementation (a LaneAction, such as srkmk.rotation().kernel) "
                f"of an action of {self.algebra.name} on states of shape {shape}, or None; got {self.kernel!r}."
            )


def _algebra_argument(name: str, algebra) -> LieAlgebra:
    if not isinstance(algebra, LieAlgebra):
        raise TypeError(
            f"`{name}` must be an srkmk LieAlgebra such as srkmk.so3 or srkmk.so(4), "
            f"got {algebra!r} of type {type(algebra).__name__}."
        )
    return algebra


def translation(n: int) -> Action:
    """Rⁿ acted on by translation: λ(v, y) = y + v, λ_*(v)(y) = v (Sec. 2.4, example 1)."""
    algebra = abelian(n)
    return Action(
        name=f"translation on R^{algebra.dim}",
        algebra=algebra,
        state_shape=(algebra.dim,),
        act=lambda omega, y: y + omega,
        generator=lambda v, y: np.broadcast_to(v, y.shape).copy(),
        generator_jvp=lambda v, y, dy: np.zeros_like(dy),
        kernel=TRANSLATION,
    )


def left_multiplication(algebra: LieAlgebra, columns: int | None = None) -> Action:
    """A matrix Lie group acting on (n, k) matrices by λ(v, Y) = exp(v) Y, λ_*(v)(Y) = v̂ Y.

    With k = n (the default) and Y in the group this is the group acting on itself
    (Sec. 2.4, example 2); orthogonality and det are invariant for SO(n).
    """
    algebra = _algebra_argument("algebra", algebra)
    n = algebra.matrix_size
    k = n if columns is None else check.positive_int("columns", columns)
    return Action(
        name=f"left multiplication by exp({algebra.name})",
        algebra=algebra,
        state_shape=(n, k),
        act=lambda omega, y: algebra.exp(omega) @ y,
        generator=lambda v, y: algebra.hat(v) @ y,
        generator_jvp=lambda v, y, dy: algebra.hat(v) @ dy,
        # the compiled left multiplication of so(3) (its own basis), so(n) and gl(n), if one fits
        kernel=next((kernel for kernel in (SO3_LEFT, SO_LEFT, GL_LEFT) if kernel.fits(algebra, (n, k))), None),
    )


def rotation() -> Action:
    """SO(3) acting on R³ by rotation: λ(v, x) = exp(v̂) x, λ_*(v)(x) = v × x.

    Every sphere |x| = r is invariant, so this is the action for SDEs on S².
    """
    return Action(
        name="rotation of R^3",
        algebra=so3,
        state_shape=(3,),
        act=lambda omega, x: np.einsum("...ij,...j->...i", so3.exp(omega), x),
        generator=lambda v, x: cross(v, x),
        generator_jvp=lambda v, x, dx: cross(v, dx),
        kernel=SO3_LEFT,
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
        name=f"isospectral conjugation on Sym({algebra.matrix_size})",
        algebra=algebra,
        state_shape=(algebra.matrix_size, algebra.matrix_size),
        act=act,
        generator=commutator,
        generator_jvp=lambda v, y, dy: commutator(v, dy),
        kernel=ISOSPECTRAL,
    )


def _se3_dual_act(omega, y):
    # Λ((R, r), (π, p)) = (Rπ + r × (Rp), Rp), with (R, r) = exp(Ω) in SE(3)   (paper Sec. 2.4, example 4)
    E = se3.exp(omega)
    R, r = E[..., :3, :3], E[..., :3, 3]
    Rpi = np.einsum("...ij,...j->...i", R, y[..., :3])
    Rp = np.einsum("...ij,...j->...i", R, y[..., 3:])
    return np.concatenate([Rpi + cross(r, Rp), Rp], axis=-1)


def _se3_dual_generator(v, y):
    # λ_*(ω, u)(π, p) = (ω×π + u×p, ω×p)   (paper Sec. 2.4, example 4)
    w, u = np.ascontiguousarray(v[..., :3]), np.ascontiguousarray(v[..., 3:])
    pi, p = np.ascontiguousarray(y[..., :3]), np.ascontiguousarray(y[..., 3:])
    return np.concatenate([cross(w, pi) + cross(u, p), cross(w, p)], axis=-1)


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
        kernel=SE3_DUAL,
    )
