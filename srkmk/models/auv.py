"""The autonomous underwater vehicle of the paper's Sec. 4 (MATH §8).

An ellipsoidal rigid body in an ideal fluid (Holmes, Jenkins & Leonard 1998), perturbed
by one Wiener process (Malham & Wiese 2008). The state is y = (π, p) ∈ se(3)* ≅ R⁶,
angular and linear momentum; SE(3) acts by Λ((R, r), (π, p)) = (Rπ + r × Rp, Rp).

The Kirchhoff fields are F_i(y) = (π × ω_i + p × u_i, p × ω_i) with ω_i = I_i⁻¹π and
u_i = M_i⁻¹p. With this action, λ_*(f_i(y))(y) = F_i(y) requires

    f_i(y) = −(I_i⁻¹ π, M_i⁻¹ p),

the opposite sign of the paper's text, whose sign is inconsistent with its own action.
The f_i are linear, so Df_i(y)[v] = f_i(v). The Casimirs C_1 = π·p and C_2 = |p|² are
invariant under the action.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _kernels
from .. import _validation as check
from ..actions import se3_dual
from ..sde import ManifoldSDE


def _diagonal(name, values):
    arr = check.finite_array(name, values, (3,))
    if arr.shape != (3,) or np.any(arr <= 0):
        raise ValueError(f"`{name}` must be 3 positive diagonal entries, got {values!r}.")
    return arr


@dataclass(frozen=True)
class AUVParameters:
    """Inertia and mass matrices (diagonals) of the drift (index 0) and noise (index 1) terms."""

    inertia: tuple = ((3.0, 1.0, 2.0), (1.0, 0.5, 1.5))
    mass: tuple = ((20.0, 55.0, 101.0), (55.0, 78.0, 120.0))
    y0: np.ndarray = field(
        default_factory=lambda: np.array([np.sqrt(2.0), np.sqrt(2.0), 0.0, 0.0, np.sqrt(2.0), np.sqrt(2.0)])
    )

    def __post_init__(self):
        if len(self.inertia) != len(self.mass) or len(self.inertia) < 2:
            raise ValueError(
                f"`inertia` and `mass` must hold the same number (>= 2) of diagonals, got "
                f"{len(self.inertia)} and {len(self.mass)}."
            )
        check.finite_array("y0", self.y0, (6,))

    @property
    def scalings(self) -> list[np.ndarray]:
        """Per term i, the (6,) diagonal of diag(I_i⁻¹, M_i⁻¹)."""
        return [
            np.concatenate([1.0 / _diagonal("inertia", I), 1.0 / _diagonal("mass", M)])
            for I, M in zip(self.inertia, self.mass)
        ]


def _linear_generator(scale: np.ndarray):
    """f(y) = −diag(scale) y, batched over paths: (paths, 6) -> (paths, 6)."""
    neg = -scale

    def f(y):
        if y.ndim == 2 and y.dtype == np.float64 and y.flags.c_contiguous:  # the integrator's (paths, 6)
            return _kernels.scale_columns(y, neg)
        return y * neg

    return f


def _linear_jvp(fi):
    """Df(y)[dy] = f(dy) for a linear f."""
    return lambda y, dy: fi(dy)


def auv_sde(params: AUVParameters | None = None) -> ManifoldSDE:
    """The AUV SDE on se(3)*: m = len(inertia) − 1 noises (m = 1 in the paper)."""
    params = AUVParameters() if params is None else params
    f = [_linear_generator(s) for s in params.scalings]
    return ManifoldSDE(
        action=se3_dual(),
        f0=f[0],
        f=tuple(f[1:]),
        f_jvp=tuple(_linear_jvp(fi) for fi in f[1:]),
    )


def initial_value(params: AUVParameters | None = None) -> np.ndarray:
    """y_0 = (π_0, p_0) = ((√2, √2, 0), (0, √2, √2)), shape (6,)."""
    return (AUVParameters() if params is None else params).y0.copy()


def kirchhoff_field(y: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """F(y) = (π × ω + p × u, p × ω), ω = I⁻¹π, u = M⁻¹p, written out independently of the action."""
    pi, p = y[..., :3], y[..., 3:]
    omega, u = scale[:3] * pi, scale[3:] * p
    return np.concatenate([np.cross(pi, omega) + np.cross(p, u), np.cross(p, omega)], axis=-1)


def casimirs(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C_1 = π·p and C_2 = |p|², each of shape y.shape[:-1]."""
    pi, p = y[..., :3], y[..., 3:]
    return np.sum(pi * p, axis=-1), np.sum(p * p, axis=-1)
