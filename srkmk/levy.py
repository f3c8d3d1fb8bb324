"""Iterated Itô integrals of an m-dimensional Brownian motion, and their Lévy areas.

On a step [t, t + h] the double Itô integrals I_(k,l) = ∫ (W_k(s) − W_k(t)) dW_l(s) split as

    I_(k,l) = ½ (ΔW_k ΔW_l − h δ_kl) + A_kl,

with the Lévy area A_kl = ½ (I_(k,l) − I_(l,k)) antisymmetric (Kloeden & Platen 1992,
Sec. 5.8). Only A needs simulating. Writing ξ = ΔW/√h and ζ_{k,r}, η_{k,r} iid N(0, 1)
independent of ξ, the Fourier series of the Brownian bridge gives (Kloeden, Platen &
Wright 1992; Milstein 1995)

    A_kl = h/(2π) Σ_{r≥1} (1/r) [ζ_{k,r}(η_{l,r} + √2 ξ_l) − ζ_{l,r}(η_{k,r} + √2 ξ_k)].

Mrongowius & Rößler ("On the approximation and simulation of iterated stochastic integrals
and the corresponding Lévy areas in terms of a multidimensional Brownian motion", Stoch.
Anal. Appl., 2022, doi:10.1080/07362994.2021.1922291) keep n terms and replace the tail by
a Gaussian with the same conditional covariance:

    tail_kl ≈ h/(2π) a_n [Ψ_k ξ_l − Ψ_l ξ_k + G_kl],    a_n = √(2 ψ'(n + 1)) = √(2 Σ_{r>n} r⁻²),

with Ψ_k, G_kl (k < l) iid N(0, 1): the Ψ part is the exact law of the √2 ξ ζ tail, and the
G part matches the variance of the ζ η tail. The root-mean-square error of each A_kl is then
at most C/n with C = √m h/(√12 π) (their error estimate, also LevyArea.jl's ``errcoeff``), so
strong order 1 (error ≲ :math:`h^{3/2}`) needs n = ⌈√m/(√12 π √h)⌉ terms (:func:`mr_terms`).
One step costs 2mn + m + m(m−1)/2 normals (:func:`mr_normals`).

Shapes: ξ is ``(..., m)``; the normals of a step are ``(..., mr_normals(m, n))`` laid out
as ζ (m × n), η (m × n), Ψ (m), G (m(m−1)/2, upper triangle row by row); areas are
``(..., m, m)``.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from . import _path_kernels
from . import _validation as check

#: Ways to obtain the Lévy areas on every grid of a Brownian path.
LEVY_AREA_METHODS = {
    "mr": "Mrongowius–Rößler: Fourier series with n terms plus a Gaussian tail, aggregated "
    "exactly to coarser grids by Chen's relation",
    "commutative": "A = 0 on every step of every grid (exact for commutative noise, otherwise "
    "strong order 0.5: a negative control)",
    "resampled": "fresh Mrongowius–Rößler areas on every grid, not aggregated (strong order 0.5: "
    "a negative control that shows why aggregation matters)",
}


def mr_terms(m: int, h: float) -> int:
    """Fourier terms n for a root-mean-square area error ≤ :math:`h^{3/2}`: n = ⌈√m / (√12 π √h)⌉ ≥ 1."""
    m, h = check.positive_int("m", m), check.positive_float("h", h)
    return max(1, math.ceil(math.sqrt(m) / (math.sqrt(12.0) * math.pi * math.sqrt(h))))


def i10(h: float, dW: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """The iterated integral I_(k,0) = ∫ (W_k(s) − W_k(t)) ds over a step of length ``h``.

    Given ΔW_k it is Gaussian with mean h ΔW_k / 2 and variance h³/12, so with ζ_k ~ N(0, 1)
    independent of ΔW (Kloeden & Platen 1992, Sec. 10.4):

        I_(k,0) = ½ h (ΔW_k + √h ζ_k / √3).

    ``dW`` and ``zeta`` have the same shape (any), and so has the result.
    """
    return 0.5 * h * (dW + np.sqrt(h) * zeta / np.sqrt(3.0))


def mr_error_bound(m: int, h: float, n: int) -> float:
    """Bound C/n, C = √m h/(√12 π), on the root-mean-square error of each simulated A_kl."""
    return math.sqrt(m) * h / (math.sqrt(12.0) * math.pi * n)


def mr_normals(m: int, n: int) -> int:
    """Standard normals per step: 2mn (ζ, η) + m (Ψ) + m(m−1)/2 (G)."""
    return 2 * m * n + m + m * (m - 1) // 2


@lru_cache(maxsize=None)
def tail_scale(n: int) -> float:
    # a_n = √(2 ψ'(n + 1)), ψ' the trigamma function: Σ_{r>n} 1/r² = ψ'(n + 1); cached, since
    # every block of every chunk asks for the same few n
    from scipy.special import polygamma  # deferred: scipy costs 0.3 s of `import srkmk`

    return math.sqrt(2.0 * float(polygamma(1, n + 1)))


def fourier_areas(xi: np.ndarray, zeta: np.ndarray, eta: np.ndarray, h: float) -> np.ndarray:
    """The Fourier sum of A over the terms given, without a tail (the reference for tests).

    Parameters
    ----------
    xi : ndarray, shape (..., m)
        ΔW/√h.
    zeta, eta : ndarray, shape (..., m, n)
    h : float

    Returns
    -------
    ndarray, shape (..., m, m)
    """
    r = np.arange(1, zeta.shape[-1] + 1, dtype=float)
    # M_kl = Σ_r ζ_kr (η_lr + √2 ξ_l) / r, and A = h/(2π) (M − Mᵀ)
    shifted = (eta + math.sqrt(2.0) * xi[..., :, None]) / r
    M = np.einsum("...kr,...lr->...kl", zeta, shifted)
    return (h / (2.0 * math.pi)) * (M - np.swapaxes(M, -1, -2))


def mr_areas(xi: np.ndarray, normals: np.ndarray, n: int, h: float) -> np.ndarray:
    """Mrongowius–Rößler Lévy areas from ξ and one step's normals (module docstring).

    Parameters
    ----------
    xi : ndarray, shape (..., m)
        ΔW/√h.
    normals : ndarray, shape (..., mr_normals(m, n))
    n : int
        Fourier terms.
    h : float

    Returns
    -------
    ndarray, shape (..., m, m)
        Antisymmetric areas A.
    """
    xi = check.real_array("xi", xi)
    normals = check.real_array("normals", normals)
    n, h = check.positive_int("n", n), check.positive_float("h", h)
    if xi.ndim < 1 or normals.shape != xi.shape[:-1] + (mr_normals(xi.shape[-1], n),):
        m = xi.shape[-1] if xi.ndim else 0
        raise ValueError(
            f"`normals` must have shape (..., mr_normals(m, n)) = {xi.shape[:-1] + (mr_normals(m, n),)} "
            f"for `xi` of shape {xi.shape} and n = {n}, got {normals.shape}."
        )
    m = xi.shape[-1]
    lead = xi.shape[:-1]
    rows = np.ascontiguousarray(xi).reshape(-1, m)
    draws = np.ascontiguousarray(normals).reshape(rows.shape[0], -1)
    return _path_kernels.mr_areas(rows, draws, n, h, tail_scale(n)).reshape(lead + (m, m))


def iterated_integrals(dW: np.ndarray, area: np.ndarray | None, h: float) -> np.ndarray:
    """I_(k,l) = ½ (ΔW_k ΔW_l − h δ_kl) + A_kl.

    Parameters
    ----------
    dW : ndarray, shape (..., m)
    area : ndarray, shape (..., m, m), or None for A = 0
    h : float

    Returns
    -------
    ndarray, shape (..., m, m)
    """
    dW = check.real_array("dW", dW)
    if dW.ndim < 1:
        raise ValueError(f"`dW` must have shape (..., m), got a scalar {dW!r}.")
    h = check.positive_float("h", h)
    if area is not None:
        area = check.real_array("area", area)
        if area.shape != dW.shape + dW.shape[-1:]:
            raise ValueError(f"`area` must have shape (..., m, m) = {dW.shape + dW.shape[-1:]} for `dW` of shape "
                             f"{dW.shape}, got {area.shape}.")
    return _iterated_integrals(dW, area, h)


def _iterated_integrals(dW: np.ndarray, area: np.ndarray | None, h: float) -> np.ndarray:
    """:func:`iterated_integrals` on checked arguments."""
    out = 0.5 * (dW[..., :, None] * dW[..., None, :] - h * np.eye(dW.shape[-1]))
    return out if area is None else out + area


def levy_area_method(method: str) -> str:
    """Validate a Lévy-area method name (see :data:`LEVY_AREA_METHODS`)."""
    if method not in LEVY_AREA_METHODS:
        raise ValueError(
            f"`levy_area` must be one of {sorted(LEVY_AREA_METHODS)}, got {method!r}; "
            "'mr' (Mrongowius–Rößler) is the default for m > 1."
        )
    return method


def n_terms(value, m: int, h: float) -> int:
    """The number of Fourier terms: ``value`` if given, else :func:`mr_terms` (m, h)."""
    return mr_terms(m, h) if value is None else check.positive_int("n_terms", value)
