"""Brownian motion with drift on the unit sphere S² ⊂ R³: isotropic noise, m = 3.

SO(3) acts on R³ by rotation (:func:`srkmk.rotation`), and every sphere is invariant. With

    f_0(x) = κ x × a,    f_k(x) = σ e_k  (k = 1, 2, 3),

the fields are F_0(x) = κ (x × a) × x = κ (a − (a·x) x), the tangential pull towards the
unit vector a, and F_k(x) = σ e_k × x, which together generate an isotropic Brownian
motion on S² with generator ½σ²Δ_S² (Hsu 2002, Sec. 3.3; Øksendal 2003, Ex. 5.4). The
noise is non-commutative: [F_j, F_k] = ±σ F_l for {j, k, l} = {1, 2, 3}. In Itô form

    dx = [κ (a − (a·x) x) − σ² x] dt + σ Σ_k (e_k × x) dW_k,

and the stationary law is the von Mises–Fisher distribution with density ∝ exp(c a·x),
c = 2κ/σ², for which E[a·x] = coth c − 1/c. All f_k are affine in x, so the SDE runs on
the compiled path (:class:`srkmk.AffineMaps`).
"""
from __future__ import annotations

import numpy as np

from .. import _validation as check
from ..actions import rotation
from ..manifolds import unit_sphere
from ..lie import so3
from ..sde import ManifoldSDE


def sphere_sde(kappa: float = 1.0, sigma: float = 1.0, axis=(0.0, 0.0, 1.0)) -> ManifoldSDE:
    """The drifted Brownian motion on S² of the module docstring, m = 3.

    Parameters
    ----------
    kappa : float
        Strength κ ≥ 0 of the pull towards ``axis``.
    sigma : float
        Noise strength σ > 0.
    axis : array, shape (3,)
        The direction a (normalised here).
    """
    kappa, sigma, a = sphere_parameters(kappa, sigma, axis)
    L = np.zeros((4, 3, 3))
    L[0] = -float(kappa) * so3.hat(a)  # κ x × a = −κ â x
    c = np.vstack([np.zeros(3), sigma * np.eye(3)])
    return ManifoldSDE.affine(rotation(), L, c, manifold=unit_sphere())


def sphere_parameters(kappa, sigma, axis) -> tuple[float, float, np.ndarray]:
    """(κ, σ, a) checked: κ ≥ 0 and σ > 0 finite, and the unit vector a (3,) along ``axis``."""
    if isinstance(kappa, bool) or not isinstance(kappa, (int, float)) or not np.isfinite(kappa) or kappa < 0:
        raise ValueError(f"`kappa` must be a finite number >= 0, got {kappa!r}.")
    sigma = check.positive_float("sigma", sigma)
    a = check.real_array("axis", axis)
    if a.shape != (3,) or not np.linalg.norm(a) > 0:
        raise ValueError(f"`axis` must be a nonzero vector of shape (3,), got {axis!r}.")
    return float(kappa), sigma, a / np.linalg.norm(a)
