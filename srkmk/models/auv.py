"""The autonomous underwater vehicle of the paper's Sec. 4.

An ellipsoidal rigid body in an ideal fluid (Holmes, Jenkins & Leonard 1998), perturbed
by Wiener processes (Malham & Wiese 2008). The state is y = (π, p) ∈ se(3)* ≅ R⁶,
angular and linear momentum; SE(3) acts by Λ((R, r), (π, p)) = (Rπ + r × Rp, Rp).

The Kirchhoff fields are F_i(y) = (π × ω_i + p × u_i, p × ω_i) with ω_i = I_i⁻¹π and
u_i = M_i⁻¹p. With this action, λ_*(f_i(y))(y) = F_i(y) requires

    f_i(y) = −(I_i⁻¹ π, M_i⁻¹ p),

the opposite sign of the paper's text, whose sign is inconsistent with its own action.
The f_i are linear, so the SDE is built from :class:`srkmk.AffineMaps` (and runs on the
compiled path). The Casimirs C_1 = π·p and C_2 = |p|² are invariant under the action.

Several noises: the paper has m = 1. :func:`auv_parameters` extends it to m = 2 and 3 by
giving the extra noises the paper's noise diagonals I_1 = diag(1, 0.5, 1.5) and
M_1 = diag(55, 78, 120), cyclically permuted over the body axes: I_2 = diag(0.5, 1.5, 1),
M_2 = diag(78, 120, 55), I_3 = diag(1.5, 1, 0.5), M_3 = diag(120, 55, 78). Every noise then
has the paper's strength, acting about different principal axes, so the noise fields do
not commute (the several-noises chapter measures their brackets).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _validation as check
from ..actions import se3_dual
from ..sde import ManifoldSDE

_PAPER_INERTIA = ((3.0, 1.0, 2.0), (1.0, 0.5, 1.5))
_PAPER_MASS = ((20.0, 55.0, 101.0), (55.0, 78.0, 120.0))


def _diagonal(name, values):
    arr = check.real_array(name, values)
    if arr.shape != (3,) or np.any(arr <= 0):
        raise ValueError(f"`{name}` must hold diagonals of 3 positive entries each, got {values!r}.")
    return arr


@dataclass(frozen=True)
class AUVParameters:
    """Inertia and mass matrices (diagonals) of the drift (index 0) and noise (1..m) terms.

    The defaults are the paper's (m = 1); :func:`auv_parameters` gives m = 2 and 3.
    """

    inertia: tuple = _PAPER_INERTIA
    mass: tuple = _PAPER_MASS
    y0: np.ndarray = field(
        default_factory=lambda: np.array([np.sqrt(2.0), np.sqrt(2.0), 0.0, 0.0, np.sqrt(2.0), np.sqrt(2.0)])
    )

    def __post_init__(self):
        for name in ("inertia", "mass"):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
                raise TypeError(f"`{name}` must be a sequence of diagonals (3 entries each), got {value!r}.")
        if len(self.inertia) != len(self.mass) or len(self.inertia) < 2:
            raise ValueError(
                f"`inertia` and `mass` must hold the same number (>= 2) of diagonals, got "
                f"{len(self.inertia)} and {len(self.mass)}."
            )
        _ = self.scalings  # checks every diagonal
        y0 = check.real_array("y0", self.y0)
        if y0.shape != (6,):
            raise ValueError(f"`y0` must be a state (π, p) of shape (6,), got shape {y0.shape}.")

    @property
    def n_noise(self) -> int:
        return len(self.inertia) - 1

    @property
    def scalings(self) -> list[np.ndarray]:
        """Per term i, the (6,) diagonal of diag(I_i⁻¹, M_i⁻¹)."""
        return [
            np.concatenate([1.0 / _diagonal("inertia", I), 1.0 / _diagonal("mass", M)])
            for I, M in zip(self.inertia, self.mass)
        ]


def auv_parameters(n_noise: int = 1) -> AUVParameters:
    """The paper's vehicle with m = ``n_noise`` ∈ {1, 2, 3} noises (module docstring)."""
    n_noise = check.positive_int("n_noise", n_noise)
    if n_noise > 3:
        raise ValueError(f"`n_noise` must be 1, 2 or 3 (the paper's noise and two permutations), got {n_noise}.")
    inertia, mass = list(_PAPER_INERTIA), list(_PAPER_MASS)
    for shift in range(1, n_noise):
        inertia.append(tuple(np.roll(_PAPER_INERTIA[1], -shift)))
        mass.append(tuple(np.roll(_PAPER_MASS[1], -shift)))
    return AUVParameters(inertia=tuple(inertia), mass=tuple(mass))


def _parameters(params) -> AUVParameters:
    if params is None:
        return AUVParameters()
    if not isinstance(params, AUVParameters):
        raise TypeError(
            f"`params` must be AUVParameters or None, got {type(params).__name__}; e.g. srkmk.auv_parameters(n_noise=2)."
        )
    return params


def auv_sde(params: AUVParameters | None = None) -> ManifoldSDE:
    """The AUV SDE on se(3)*, with f_i(y) = −diag(I_i⁻¹, M_i⁻¹) y and m = len(inertia) − 1."""
    scalings = _parameters(params).scalings
    L = np.stack([-np.diag(s) for s in scalings])  # (m + 1, 6, 6)
    return ManifoldSDE.affine(se3_dual(), L)


def auv_initial_value(params: AUVParameters | None = None) -> np.ndarray:
    """y_0 = (π_0, p_0) = ((√2, √2, 0), (0, √2, √2)), shape (6,)."""
    return _parameters(params).y0.copy()


def kirchhoff_field(y: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """F(y) = (π × ω + p × u, p × ω), ω = I⁻¹π, u = M⁻¹p, written out independently of the action."""
    pi, p = y[..., :3], y[..., 3:]
    omega, u = scale[:3] * pi, scale[3:] * p
    return np.concatenate([np.cross(pi, omega) + np.cross(p, u), np.cross(p, omega)], axis=-1)


def auv_casimirs(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C_1 = π·p and C_2 = |p|², each of shape y.shape[:-1]."""
    y = check.real_array("y", y, (6,))
    pi, p = y[..., :3], y[..., 3:]
    return np.sum(pi * p, axis=-1), np.sum(p * p, axis=-1)
