"""Thermal fluctuations of a single-domain magnetic moment: the stochastic Landau–Lifshitz–Gilbert equation.

A moment m ∈ S² in a constant effective field h, with Gilbert damping α ≥ 0 and thermal noise of
strength σ > 0, follows in reduced units (time in units of 1/(γ H), field in units of H, the
Landau–Lifshitz form; Brown 1963, Phys. Rev. 130, 1677; García-Palacios & Lázaro 1998, Phys. Rev. B
58, 14937) the Stratonovich SDE

    dm = −m × (h dt + σ ∘ dW) − α m × (m × (h dt + σ ∘ dW)),    W a 3-dimensional Wiener process.

**As srkmk's Eq. (1).** SO(3) acts by rotation, λ_*(v)(m) = v × m (:func:`srkmk.rotation`), so a
field written as v × m with v = f(m) ∈ so(3) ≅ R³ is F(m) = f(m) × m. Since −m × u = u × m and
−α m × (m × u) = α (m × u) × m, the equation's field for a "force" u is (u + α m × u) × m, and

    f_0(m) = h + α m × h,    f_k(m) = σ (e_k + α m × e_k),   k = 1, 2, 3,

affine in m: f_k(m) = L_k m + c_k with L_0 = −α ĥ, c_0 = h, L_k = −α σ ê_k, c_k = σ e_k (â x = a × x).
The noise is non-commutative (the f_k do not commute in so(3)), so strong order 1 needs Lévy areas.

**Fluctuation–dissipation.** On |m| = 1 the noise fields are F_k = σ (e_k × m + α P e_k) with
P = I − m mᵀ, so the diffusion matrix is Σ_k F_k F_kᵀ = σ² (1 + α²) P (the cross terms cancel) and the
Itô correction ½ Σ_k F_k' F_k = −σ² (1 + α²) m is normal to the sphere: the noise is an isotropic
Brownian motion on S² with generator ½ σ² (1 + α²) Δ_S². The drift F_0 = h × m + α P h is a
precession about h, which preserves every function of m·h and is divergence-free on S², plus the
gradient α ∇_S(h·m). The Fokker–Planck equation is therefore solved by the Boltzmann density

    p(m) ∝ exp(ξ m·ĥ),    ξ = 2 α |h| / (σ² (1 + α²)),

(:func:`llg_xi`; :func:`llg_sigma` inverts it), with ⟨m·ĥ⟩ = L(ξ) = coth ξ − 1/ξ (:func:`langevin`)
and m·ĥ distributed with density :math:`ξ e^{ξx}` / (2 sinh ξ) on [−1, 1] (:func:`boltzmann_density`).

Shapes follow srkmk: states are ``(paths, 3)``, algebra elements ``(paths, 3)``.
"""
from __future__ import annotations

import numbers

import numpy as np

from .. import _validation as check
from ..actions import rotation
from ..manifolds import unit_sphere
from ..lie import so3
from ..sde import ManifoldSDE


def _alpha(alpha) -> float:
    if isinstance(alpha, bool) or not isinstance(alpha, numbers.Real) or not np.isfinite(alpha) or alpha < 0:
        raise ValueError(f"`alpha` (Gilbert damping) must be a finite number >= 0, got {alpha!r}.")
    return float(alpha)


def _field(field) -> np.ndarray:
    h = check.real_array("field", field, finite=False)
    if h.shape != (3,):
        raise ValueError(f"`field` must be a vector of shape (3,), got shape {h.shape}; e.g. field=(0, 0, 1).")
    if not np.all(np.isfinite(h)):
        raise ValueError(f"`field` must be finite, got {field!r}.")
    return h


def _sigma(sigma) -> float:
    if isinstance(sigma, bool) or not isinstance(sigma, numbers.Real) or not np.isfinite(sigma) or sigma <= 0:
        raise ValueError(f"`sigma` (noise strength) must be a finite number > 0, got {sigma!r}.")
    return float(sigma)


def _xi(xi) -> np.ndarray:
    if isinstance(xi, bool):
        raise ValueError(f"`xi` must be a number or an array of numbers >= 0, got {xi!r}.")
    x = check.real_array("xi", xi, finite=False)
    if not np.all(np.isfinite(x)) or np.any(x < 0):
        raise ValueError(f"`xi` must be finite and >= 0 (ξ = 2α|h| / (σ²(1 + α²))), got {xi!r}.")
    return x


def llg_sde(field=(0.0, 0.0, 1.0), alpha: float = 0.1, sigma: float = 0.5) -> ManifoldSDE:
    """The stochastic LLG equation of the module docstring as a :class:`srkmk.ManifoldSDE`, m = 3.

    Parameters
    ----------
    field : array, shape (3,)
        The effective field h (reduced units); any finite vector, zero included.
    alpha : float
        Gilbert damping α ≥ 0.
    sigma : float
        Thermal noise strength σ > 0; see :func:`llg_sigma` for the σ of a given ξ.

    Returns
    -------
    ManifoldSDE
        ``ManifoldSDE.affine(rotation(), L, c)`` with L of shape (4, 3, 3) and c of shape (4, 3),
        which runs on the compiled path. States are (paths, 3) on the unit sphere.
    """
    h, a, s = _field(field), _alpha(alpha), _sigma(sigma)
    L = np.empty((4, 3, 3))
    c = np.empty((4, 3))
    L[0], c[0] = -a * so3.hat(h), h                      # h + α m × h = h − α ĥ m
    for k, e in enumerate(np.eye(3), start=1):
        L[k], c[k] = -a * s * so3.hat(e), s * e          # σ (e_k + α m × e_k)
    return ManifoldSDE.affine(rotation(), L, c, manifold=unit_sphere())


def llg_equation(m, field, alpha: float, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """The fields of the Stratonovich equation as written, −m × u − α m × (m × u), evaluated directly.

    Parameters
    ----------
    m : array, shape (paths, 3)
    field, alpha, sigma
        As in :func:`llg_sde`.

    Returns
    -------
    drift : ndarray, shape (paths, 3)
        The field of u = h.
    noise : ndarray, shape (paths, 3, 3)
        ``noise[..., k]`` is the field of u = σ e_k.

    This is an independent transcription of the equation, used to check :func:`llg_sde`.
    """
    m = check.real_array("m", m, (3,))
    h, a, s = _field(field), _alpha(alpha), _sigma(sigma)

    def of(u):
        mu = np.cross(m, u)
        return -mu - a * np.cross(m, mu)

    noise = np.stack([of(np.broadcast_to(s * e, m.shape)) for e in np.eye(3)], axis=-1)
    return of(np.broadcast_to(h, m.shape)), noise


def llg_xi(alpha: float, field, sigma: float) -> float:
    """The fluctuation–dissipation parameter ξ = 2 α |h| / (σ² (1 + α²)) of the stationary law ∝ exp(ξ m·ĥ).

    Parameters
    ----------
    alpha, field, sigma
        As in :func:`llg_sde`; ξ = 0 when α = 0 or h = 0 (the uniform law).
    """
    h, a, s = _field(field), _alpha(alpha), _sigma(sigma)
    return 2.0 * a * float(np.linalg.norm(h)) / (s * s * (1.0 + a * a))


def llg_sigma(xi: float, alpha: float, field) -> float:
    """The noise strength σ = √(2 α |h| / (ξ (1 + α²))) that gives the stationary law ∝ exp(ξ m·ĥ).

    Parameters
    ----------
    xi : float
        Target ξ > 0.
    alpha : float
        Gilbert damping α > 0 (with α = 0 the law is uniform for every σ).
    field : array, shape (3,)
        The field h ≠ 0.
    """
    if np.ndim(xi) != 0 or not float(_xi(xi)) > 0:
        raise ValueError(f"`xi` must be one finite number > 0, got {xi!r}.")
    a = _alpha(alpha)
    if a == 0:
        raise ValueError("`alpha` must be > 0 to reach ξ > 0: without damping the stationary law is uniform.")
    norm = float(np.linalg.norm(_field(field)))
    if not norm > 0:
        raise ValueError(f"`field` must be nonzero to reach ξ > 0, got {field!r}.")
    return float(np.sqrt(2.0 * a * norm / (float(xi) * (1.0 + a * a))))


def field_direction(field) -> np.ndarray:
    """The unit vector ĥ = h / |h|, shape (3,); a zero field has no direction (ValueError)."""
    h = _field(field)
    norm = float(np.linalg.norm(h))
    if not norm > 0:
        raise ValueError(f"`field` must be nonzero where its direction ĥ is needed, got {field!r}.")
    return h / norm


# L(ξ) = Σ_{n≥1} 2^{2n} B_{2n} ξ^{2n−1} / (2n)! (from the Laurent series of coth; Abramowitz & Stegun
# 4.5.67): 1/3, −1/45, 2/945, −1/4725, 2/93555, −1382/638512875, used for |ξ| < 0.25, where the next
# term is below 3e-16 of L(ξ); above, coth ξ − 1/ξ loses at most 3 eps/ξ² < 5e-15 to cancellation.
_LANGEVIN_SERIES = np.array([1 / 3, -1 / 45, 2 / 945, -1 / 4725, 2 / 93555, -1382 / 638512875])
_SERIES_BELOW = 0.25


def langevin(xi):
    """The Langevin function L(ξ) = coth ξ − 1/ξ = ⟨m·ĥ⟩ under the law ∝ exp(ξ m·ĥ) on S².

    Parameters
    ----------
    xi : float or array, ξ ≥ 0
        A Taylor series in ξ² is used below 0.25, so L(0) = 0 and L(ξ) ≈ ξ/3 to full precision.

    Returns
    -------
    float or ndarray, the shape of ``xi``.
    """
    x = _xi(xi)
    small = x < _SERIES_BELOW
    tiny = np.where(small, x, 0.0)
    series = tiny * np.polyval(_LANGEVIN_SERIES[::-1], tiny * tiny)
    safe = np.where(small, 1.0, x)
    value = np.where(small, series, 1.0 / np.tanh(safe) - 1.0 / safe)
    return float(value) if value.ndim == 0 else value


def boltzmann_density(x, xi):
    """The density :math:`ξ e^{ξx}` / (2 sinh ξ) of m·ĥ on [−1, 1] under the law ∝ exp(ξ m·ĥ) on S².

    Written as :math:`ξ e^{ξ(x − 1)} / (1 − e^{−2ξ})`, which neither overflows for large ξ nor loses digits
    for small ξ (``expm1``); the limit at ξ = 0 is the uniform density ½.

    Parameters
    ----------
    x : float or array in [−1, 1]
    xi : float, ξ ≥ 0
    """
    if np.ndim(xi) != 0:
        raise ValueError(f"`xi` must be one number >= 0, got shape {np.shape(xi)}.")
    k = float(_xi(xi))
    x = check.real_array("x", x)
    if np.any(np.abs(x) > 1):
        raise ValueError("`x` must lie in [-1, 1], the range of m·ĥ on the unit sphere.")
    norm = 0.5 if k == 0 else k / -np.expm1(-2.0 * k)
    value = norm * np.exp(k * (x - 1.0))
    return float(value) if value.ndim == 0 else value


def sphere_quadrature(n_theta: int = 48, n_phi: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (n_theta n_phi, 3) and weights of a product rule on S²: Gauss–Legendre in cos θ, the
    trapezoidal rule in φ. Exact for polynomials of degree < min(2 n_theta, n_phi); the weights sum to 4π."""
    n_theta, n_phi = check.positive_int("n_theta", n_theta), check.positive_int("n_phi", n_phi)
    z, wz = np.polynomial.legendre.leggauss(n_theta)
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    Z, PHI = np.meshgrid(z, phi, indexing="ij")
    r = np.sqrt(1.0 - Z**2)
    nodes = np.stack([r * np.cos(PHI), r * np.sin(PHI), Z], axis=-1).reshape(-1, 3)
    return nodes, np.repeat(wz, n_phi) * (2.0 * np.pi / n_phi)


class Alignment:
    """The functional φ(m) = m·ĥ, (paths, 3) -> (paths,), for :func:`srkmk.expectation` (picklable)."""

    def __init__(self, field):
        self.direction = field_direction(field)

    def __call__(self, m):
        return np.asarray(m) @ self.direction


class AlignmentHistogram:
    """φ(m) = the indicator of the bin of m·ĥ among ``edges``, (paths, 3) -> (paths, bins).

    Its expectation is the probability of each bin, with a Monte Carlo error bar per bin.

    Parameters
    ----------
    field : array, shape (3,), nonzero
    edges : array, shape (bins + 1,), increasing, from −1 to 1
    """

    def __init__(self, field, edges):
        self.direction = field_direction(field)
        e = check.real_array("edges", edges, ndim=1)
        if e.size < 2 or np.any(np.diff(e) <= 0) or e[0] != -1.0 or e[-1] != 1.0:
            raise ValueError(f"`edges` must increase from -1 to 1, e.g. np.linspace(-1, 1, 21); got {edges!r}.")
        self.edges = e

    def __call__(self, m):
        x = np.clip(np.asarray(m) @ self.direction, -1.0, 1.0)
        bins = np.clip(np.searchsorted(self.edges, x, side="right") - 1, 0, self.edges.size - 2)
        out = np.zeros((x.shape[0], self.edges.size - 1))
        out[np.arange(x.shape[0]), bins] = 1.0
        return out
