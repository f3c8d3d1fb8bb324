"""Matrix Lie algebras and the derivative of the exponential map.

An algebra element in vector form is an array of shape ``(..., d)``; its matrix
form (``hat``) has shape ``(..., n, n)``. Every function broadcasts over the
leading axes, so a batch of paths ``(P, d)`` is evaluated in one call.

The right-trivialised derivative of the exponential,
``d/dt exp(Omega(t)) = dexp_Omega(Omega') exp(Omega)``, and its inverse are

    dexp_v(h)    = sum_k ad_v^k(h) / (k+1)!          = phi(ad_v) h,  phi(z) = (e^z - 1)/z
    dexpinv_v(h) = sum_k B_k / k! ad_v^k(h)          = z/(e^z - 1) at z = ad_v,

with Bernoulli numbers ``B_1 = -1/2``; the series of ``dexpinv`` converges for
``||ad_v|| < pi`` [IMNZ00, Thm. 2.8; HLW06, Lemma III.4.2; MK99].

For so(3) and se(3) these functions have closed forms. All of them come from
one structure: an analytic function of ``W = hat(omega)``, reduced by
Cayley-Hamilton (``W^3 = -theta^2 W``) to ``psi(W) = I + p(x) W + r(x) W^2``
with ``x = omega . omega``. The se(3) forms are lifted from it because the
lower-left block of ``f([[W, 0], [U, W]])`` is the directional derivative
``Df(W)[U]`` [PC05].

References
----------
IMNZ00 : A. Iserles, H. Z. Munthe-Kaas, S. P. Norsett, A. Zanna, "Lie-group
    methods", Acta Numerica 9 (2000) 215-365.
HLW06 : E. Hairer, C. Lubich, G. Wanner, "Geometric Numerical Integration",
    2nd ed., Springer (2006), ch. III and IV.
MK99 : H. Munthe-Kaas, "High order Runge-Kutta methods on manifolds",
    Appl. Numer. Math. 29 (1999) 115-127.
PC05 : F. C. Park, W. K. Chung, "Geometric integration on Euclidean group
    with application to articulated multibody systems", IEEE T-RO 21(5)
    (2005) 850-863.
"""

from __future__ import annotations

import warnings
from bisect import bisect_left
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from math import comb, factorial
from typing import Callable

import numpy as np
from scipy.linalg import expm

__all__ = [
    "LieAlgebra",
    "so3",
    "se3",
    "so",
    "gl",
    "abelian",
    "hat3",
    "vee3",
    "cross",
    "ad",
    "bernoulli",
    "dexp",
    "dexpinv",
    "dexpinv_derivative",
]


@dataclass(frozen=True)
class LieAlgebra:
    """A matrix Lie algebra with its vector-form operations.

    Attributes
    ----------
    name : str
        Display name, e.g. ``"so(3)"``.
    dim : int
        Dimension ``d`` of the vector form ``(..., d)``.
    matrix_size : int
        Size ``n`` of the matrix form ``(..., n, n)``.
    hat, vee : callable
        ``(..., d) -> (..., n, n)`` and its inverse.
    bracket : callable
        ``(..., d), (..., d) -> (..., d)``, ``[a, b] = vee(hat a hat b - hat b hat a)``.
    exp : callable
        ``(..., d) -> (..., n, n)``, the group element ``expm(hat v)``.
    norm : callable
        ``(..., d) -> (...)``, the norm in the convergence condition
        ``||Omega|| < pi`` of the ``dexp^{-1}`` series [IMNZ00, Thm. 2.8].
    dexpinv_closed : callable or None
        ``(v, h) -> (..., d)``, closed-form ``dexp_v^{-1}(h)``.
    dexpinv_closed_derivative : callable or None
        ``(v, dv, h) -> (..., d)``, ``d/ds dexp^{-1}_{v + s dv}(h)`` at ``s = 0``.
    dexp_closed : callable or None
        ``(v, h) -> (..., d)``, closed-form ``dexp_v(h)``.
    """

    name: str
    dim: int
    matrix_size: int
    hat: Callable
    vee: Callable
    bracket: Callable
    exp: Callable
    norm: Callable
    dexpinv_closed: Callable | None = None
    dexpinv_closed_derivative: Callable | None = None
    dexp_closed: Callable | None = None


# ----------------------------------------------------------------------------
# Input validation
# ----------------------------------------------------------------------------


def _last_axis(x, size, name, where):
    """Return ``x`` as a float array after checking that its last axis is ``size``."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != size:
        raise ValueError(
            f"`{name}` must have last axis {size} for {where}, got shape {x.shape}; "
            f"pass an array of shape (..., {size})."
        )
    return x


def _square(x, size, name, where):
    """Return ``x`` as a float array after checking it is ``(..., size, size)``."""
    x = np.asarray(x, dtype=float)
    if x.ndim < 2 or x.shape[-2:] != (size, size):
        raise ValueError(
            f"`{name}` must have shape (..., {size}, {size}) for {where}, got shape "
            f"{x.shape}; pass a stack of {size}x{size} matrices."
        )
    return x


def _check_q(q):
    """Validate a truncation index: ``None`` or an integer ``>= 0`` (not bool)."""
    is_int = isinstance(q, (int, np.integer)) and not isinstance(q, (bool, np.bool_))
    if q is not None and not (is_int and q >= 0):
        raise ValueError(
            f"`q` must be a non-negative integer or None, got {q!r}; "
            "pass q=None for the closed form."
        )
    return None if q is None else int(q)


def _check_size(n, name, minimum):
    """Validate an integer matrix size ``n >= minimum``."""
    is_int = isinstance(n, (int, np.integer)) and not isinstance(n, (bool, np.bool_))
    if not (is_int and n >= minimum):
        raise ValueError(
            f"`n` must be an integer >= {minimum} for {name}(n), got {n!r}; "
            f"pass e.g. n={max(minimum, 3)}."
        )
    return int(n)


# ----------------------------------------------------------------------------
# Bernoulli numbers
# ----------------------------------------------------------------------------


@lru_cache(maxsize=None)
def _bernoulli_fraction(k):
    """Exact Bernoulli number ``B_k`` (``B_1 = -1/2``) as a Fraction."""
    if k == 0:
        return Fraction(1)
    if k > 1 and k % 2 == 1:
        return Fraction(0)
    # sum_{j=0}^{k} C(k+1, j) B_j = 0
    return -sum(comb(k + 1, j) * _bernoulli_fraction(j) for j in range(k)) / (k + 1)


def bernoulli(k):
    """Bernoulli number ``B_k`` with the convention ``B_1 = -1/2``.

    Parameters
    ----------
    k : int
        Index ``k >= 0``.

    Returns
    -------
    float
        ``B_k`` (computed exactly with fractions, then rounded); ``B_k = 0`` for
        odd ``k >= 3``. These are the coefficients of ``z/(e^z - 1) = sum B_k z^k/k!``
        [HLW06, Lemma III.4.2].
    """
    is_int = isinstance(k, (int, np.integer)) and not isinstance(k, (bool, np.bool_))
    if not (is_int and k >= 0):
        raise ValueError(f"`k` must be a non-negative integer, got {k!r}; pass e.g. k=2.")
    return float(_bernoulli_fraction(int(k)))


# ----------------------------------------------------------------------------
# Scalar coefficient functions of x = theta^2: Taylor near 0, closed form beyond
# ----------------------------------------------------------------------------

# Relative truncation tolerance of the Taylor branch (one unit roundoff).
_TAYLOR_TOL = 2.0**-53


@dataclass(frozen=True)
class _Coefficient:
    """Analytic ``f(x)``, ``x >= 0``: Horner-Taylor for ``x <= x0``, ``closed`` beyond.

    ``limits[n-1]`` is the largest ``x`` for which the first ``n`` Taylor terms
    reach relative accuracy ``_TAYLOR_TOL``; a call uses only as many terms as
    the largest ``x`` in the batch needs, so the small-angle case is cheap.
    """

    taylor: tuple
    limits: tuple
    closed: Callable | None
    x0: float

    @classmethod
    def from_series(cls, coeffs, closed, x0):
        """Build from exact Taylor coefficients ``coeffs`` (Fractions) of ``f``."""
        c = np.array([float(ck) for ck in coeffs] or [0.0])
        if closed is None:
            return cls(tuple(c), (np.inf,) * len(c), None, np.inf)
        grid = x0 * np.geomspace(1e-18, 1.0, 2000)
        terms = np.abs(c)[None, :] * grid[:, None] ** np.arange(len(c))
        # tail_n(x) = sum_{k >= n} |c_k| x^k, n = 1..len(c)
        tails = np.cumsum(terms[:, ::-1], axis=1)[:, ::-1][:, 1:]
        value = np.abs(np.polynomial.polynomial.polyval(grid, c))
        ok = tails <= _TAYLOR_TOL * value[:, None]
        # n terms suffice on [0, grid[first failure - 1]]; on all of [0, x0] -> inf
        n = int(np.argmax(ok.all(axis=0))) + 1
        if n >= len(c) - 1:
            raise RuntimeError("Taylor series too short for the chosen switch point x0.")
        first_fail = np.argmin(ok[:, :n], axis=0)
        limits = np.where(ok[:, :n].all(axis=0), np.inf, np.where(first_fail > 0, grid[first_fail - 1], 0.0))
        limits = np.maximum.accumulate(limits)
        return cls(tuple(c[:n]), tuple(limits), closed, float(x0))

    def __call__(self, x):
        """Evaluate ``f`` on an array ``x >= 0`` of any shape."""
        x = np.asarray(x, dtype=float)
        xmax = float(x.max()) if x.size else 0.0
        n = bisect_left(self.limits, xmax) + 1
        # clip so that the unused Taylor value at x > x0 cannot overflow
        xs = np.minimum(x, self.x0) if xmax > self.x0 else x
        out = np.full(x.shape, self.taylor[n - 1])
        for ck in reversed(self.taylor[: n - 1]):
            out *= xs
            out += ck
        if xmax > self.x0:
            big = x > self.x0
            out[big] = self.closed(x[big])
        return out


def _family(coeffs, closed, x0):
    """``(f, f', f'')`` as _Coefficient objects from Taylor coefficients of ``f``.

    ``closed`` and ``x0`` are 3-tuples (value, first, second derivative in x).
    """
    out = []
    for closed_m, x0_m in zip(closed, x0):
        out.append(_Coefficient.from_series(coeffs, closed_m, x0_m))
        # d/dx sum c_k x^k = sum (k+1) c_{k+1} x^k
        coeffs = [k * ck for k, ck in enumerate(coeffs)][1:]
    return tuple(out)


_NTAYLOR = 40  # exact Taylor coefficients kept before truncation to the switch point


def _alternating_factorial(shift):
    """Taylor coefficients ``(-1)^k / (2k + shift)!`` of sin/cos-type functions of x."""
    return [Fraction((-1) ** k, factorial(2 * k + shift)) for k in range(_NTAYLOR)]


# Closed forms, used only where x > x0 (so theta is bounded away from 0).
def _sinc_closed(x):
    # sin(theta)/theta
    t = np.sqrt(x)
    return np.sin(t) / t


def _b_closed(x):
    # (1 - cos theta)/theta^2 = 2 sin^2(theta/2)/theta^2
    s = np.sin(0.5 * np.sqrt(x))
    return 2.0 * s * s / x


def _c_closed(x):
    # (theta - sin theta)/theta^3
    t = np.sqrt(x)
    return (t - np.sin(t)) / (x * t)


def _db_closed(x):
    # b' = (sinc/2 - b)/x
    return (0.5 * _sinc_closed(x) - _b_closed(x)) / x


def _d2b_closed(x):
    # b'' = (sinc'/2 - 2 b')/x with sinc' = (c - b)/2
    return (0.25 * (_c_closed(x) - _b_closed(x)) - 2.0 * _db_closed(x)) / x


def _dc_closed(x):
    # c' = (b - 3c)/(2x)
    return (_b_closed(x) - 3.0 * _c_closed(x)) / (2.0 * x)


def _d2c_closed(x):
    # c'' = (b' - 5c')/(2x)
    return (_db_closed(x) - 5.0 * _dc_closed(x)) / (2.0 * x)


def _c1_closed(x):
    # c1 = (1 - t cot t)/x, t = theta/2
    t = 0.5 * np.sqrt(x)
    return (1.0 - t / np.tan(t)) / x


def _dc1_closed(x):
    # c1' = 1/(8 x sin^2 t) - 1/x^2 + 1/(4 x theta tan t)
    theta = np.sqrt(x)
    t = 0.5 * theta
    s = np.sin(t)
    return 1.0 / (8.0 * x * s * s) - 1.0 / (x * x) + 1.0 / (4.0 * x * theta * np.tan(t))


def _d2c1_closed(x):
    # c1'' = -(g'' + 2 c1')/x, g = t cot t, g'' = (2t^2 cos t/s^3 - t/s^2 - cos t/s)/(64 t^3)
    t = 0.5 * np.sqrt(x)
    s = np.sin(t)
    cs = np.cos(t) / s
    g2 = (2.0 * t * t * cs / (s * s) - t / (s * s) - cs) / (64.0 * t**3)
    return -(g2 + 2.0 * _dc1_closed(x)) / x


# Switch points x0 = theta0^2, chosen so that the closed form (with its
# cancellation ~ eps/x^m for the m-th derivative) and the truncated Taylor
# series both have relative error <= 1e-14 at the switch.
_SINC = _Coefficient.from_series(_alternating_factorial(1), _sinc_closed, 1.0)
_B = _family(_alternating_factorial(2), (_b_closed, _db_closed, _d2b_closed), (1.0, 4.0, 4.0))
_C = _family(_alternating_factorial(3), (_c_closed, _dc_closed, _d2c_closed), (2.0, 6.0, 6.0))
# c1(x) = sum_k (-1)^k B_{2k+2}/(2k+2)! x^k = 1/12 + x/720 + x^2/30240 + ...
_C1 = _family(
    [(-1) ** k * _bernoulli_fraction(2 * k + 2) / factorial(2 * k + 2) for k in range(_NTAYLOR)],
    (_c1_closed, _dc1_closed, _d2c1_closed),
    (1.0, 4.0, 6.0),
)
_MINUS_HALF = _family([Fraction(-1, 2)], (None, None, None), (np.inf,) * 3)


# ----------------------------------------------------------------------------
# so(3) helpers
# ----------------------------------------------------------------------------


def cross(a, b):
    """Cross product over the last axis, broadcasting over leading axes.

    Parameters
    ----------
    a, b : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3)
        ``a x b``; faster than ``np.cross`` for batches ``(P, 3)``.
    """
    a = _last_axis(a, 3, "a", "cross")
    b = _last_axis(b, 3, "b", "cross")
    return _cross(a, b)


def _cross(a, b):
    """Unchecked cross product of float arrays ``(..., 3)``."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def _dot(a, b):
    """Dot product over the last axis of ``(..., 3)`` arrays."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def hat3(w):
    """so(3) hat map: ``(..., 3) -> (..., 3, 3)`` with ``hat3(w) @ x == cross(w, x)``."""
    w = _last_axis(w, 3, "w", "so(3)")
    out = np.zeros(w.shape + (3,))
    out9 = out.reshape(w.shape[:-1] + (9,))
    # W = [[0, -w2, w1], [w2, 0, -w0], [-w1, w0, 0]] in row-major positions
    out9[..., [7, 2, 3]] = w
    out9[..., [5, 6, 1]] = -w
    return out


def vee3(W):
    """so(3) vee map: ``(..., 3, 3) -> (..., 3)``, the inverse of :func:`hat3`.

    The skew part ``(W - W^T)/2`` is used, so ``vee3`` of a commutator is exact.
    """
    W = _square(W, 3, "W", "so(3)")
    return 0.5 * np.stack(
        (W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]),
        axis=-1,
    )


class _QuadraticAt:
    """``psi(W) = I + p(x) W + r(x) W^2`` and its derivatives at a fixed ``omega``.

    Derivatives are with respect to ``omega``; ``p', r'`` are ``d/dx``,
    ``x = omega . omega``, so ``D x[a] = 2 omega . a``.
    """

    def __init__(self, series, w, order):
        self.w = w
        x = _dot(w, w)
        # coefficient values with a trailing axis for (..., 3) products
        self.p = tuple(f(x)[..., None] for f in series.p[: order + 1])
        self.r = tuple(f(x)[..., None] for f in series.r[: order + 1])

    def orbit(self, h):
        """``(h, omega x h, omega x (omega x h))``, shared by all operations."""
        wh = _cross(self.w, h)
        return h, wh, _cross(self.w, wh)

    def apply(self, H):
        # psi(omega) h = h + p omega x h + r omega x (omega x h)
        h, wh, wwh = H
        return h + self.p[0] * wh + self.r[0] * wwh

    def d1(self, a, H):
        # D psi[a] h = p a x h + r (a x (w x h) + w x (a x h)) + 2(w.a)(p' w x h + r' w x (w x h))
        h, wh, wwh = H
        ah = _cross(a, h)
        wa2 = 2.0 * _dot(self.w, a)[..., None]
        return (
            self.p[0] * ah
            + self.r[0] * (_cross(a, wh) + _cross(self.w, ah))
            + wa2 * (self.p[1] * wh + self.r[1] * wwh)
        )

    def d2(self, a, b, H):
        # D^2 psi[a, b] h = r (a x (b x h) + b x (a x h))
        #   + 2(w.b)(p' a x h + r'(a x (w x h) + w x (a x h)))
        #   + 2(a.b)(p' w x h + r' w x (w x h))
        #   + 2(w.a)(p' b x h + r'(b x (w x h) + w x (b x h)))
        #   + 4(w.a)(w.b)(p'' w x h + r'' w x (w x h))
        h, wh, wwh = H
        w = self.w
        p, dp, d2p = self.p
        r, dr, d2r = self.r
        ah, bh = _cross(a, h), _cross(b, h)
        wa2 = 2.0 * _dot(w, a)[..., None]
        wb2 = 2.0 * _dot(w, b)[..., None]
        ab2 = 2.0 * _dot(a, b)[..., None]
        return (
            r * (_cross(a, bh) + _cross(b, ah))
            + wb2 * (dp * ah + dr * (_cross(a, wh) + _cross(w, ah)))
            + ab2 * (dp * wh + dr * wwh)
            + wa2 * (dp * bh + dr * (_cross(b, wh) + _cross(w, bh)))
            + (wa2 * wb2) * (d2p * wh + d2r * wwh)
        )


@dataclass(frozen=True)
class _QuadraticSeries:
    """Analytic ``psi(W) = I + p(x) W + r(x) W^2``, ``W = hat(omega)``, ``x = |omega|^2``.

    ``p`` and ``r`` are ``(f, f', f'')`` triples of :class:`_Coefficient`.
    """

    p: tuple
    r: tuple

    def at(self, w, order):
        """Evaluate coefficients (and ``order`` x-derivatives) at ``omega``."""
        return _QuadraticAt(self, w, order)


# Left Jacobian J = dexp for so(3): p = (1 - cos)/theta^2, r = (theta - sin)/theta^3.
_DEXP3 = _QuadraticSeries(_B, _C)
# J^{-1} = dexp^{-1} for so(3): p = -1/2, r = c1 = (1 - (theta/2) cot(theta/2))/theta^2.
_DEXPINV3 = _QuadraticSeries(_MINUS_HALF, _C1)


def _rodrigues(w, x, a, b):
    """``R = I + a W + b W^2 = cos(theta) I + a W + b w w^T`` as ``(..., 3, 3)``."""
    bw = b[..., None] * w
    R = bw[..., :, None] * w[..., None, :]
    R9 = R.reshape(w.shape[:-1] + (9,))
    # I + b W^2 = (1 - b x) I + b w w^T, and 1 - b x = cos(theta)
    R9[..., ::4] += (1.0 - b * x)[..., None]
    aw = a[..., None] * w
    R9[..., [7, 2, 3]] += aw
    R9[..., [5, 6, 1]] -= aw
    return R


def _so3_exp(w):
    # Rodrigues: exp(W) = I + (sin theta/theta) W + ((1 - cos theta)/theta^2) W^2
    w = _last_axis(w, 3, "v", "so(3)")
    x = _dot(w, w)
    return _rodrigues(w, x, _SINC(x), _B[0](x))


def _so3_norm(w):
    return np.sqrt(_dot(w, w))


def _so3_dexp(w, h):
    J = _DEXP3.at(w, 0)
    return J.apply(J.orbit(h))


def _so3_dexpinv(w, h):
    Jinv = _DEXPINV3.at(w, 0)
    return Jinv.apply(Jinv.orbit(h))


def _so3_dexpinv_derivative(w, dw, h):
    Jinv = _DEXPINV3.at(w, 1)
    return Jinv.d1(dw, Jinv.orbit(h))


so3 = LieAlgebra(
    name="so(3)",
    dim=3,
    matrix_size=3,
    hat=hat3,
    vee=vee3,
    bracket=_cross,
    exp=_so3_exp,
    norm=_so3_norm,
    dexpinv_closed=_so3_dexpinv,
    dexpinv_closed_derivative=_so3_dexpinv_derivative,
    dexp_closed=_so3_dexp,
)
"""so(3) in vector form ``omega in R^3``: ``ad_omega = hat(omega)``, bracket = cross."""


# ----------------------------------------------------------------------------
# se(3): v = (omega, u), ad_v = [[W, 0], [U, W]]
# ----------------------------------------------------------------------------


def _se3_hat(v):
    # hat(v) = [[W, u], [0, 0]]
    v = _last_axis(v, 6, "v", "se(3)")
    out = np.zeros(v.shape[:-1] + (4, 4))
    out[..., :3, :3] = hat3(v[..., :3])
    out[..., :3, 3] = v[..., 3:]
    return out


def _se3_vee(X):
    X = _square(X, 4, "X", "se(3)")
    return np.concatenate((vee3(X[..., :3, :3]), X[..., :3, 3]), axis=-1)


def _se3_bracket(v1, v2):
    # [(w1, u1), (w2, u2)] = (w1 x w2, w1 x u2 - w2 x u1)
    w1, u1 = v1[..., :3], v1[..., 3:]
    w2, u2 = v2[..., :3], v2[..., 3:]
    return np.concatenate((_cross(w1, w2), _cross(w1, u2) - _cross(w2, u1)), axis=-1)


def _se3_exp(v):
    # exp(hat v) = [[R, J u], [0, 1]], J = I + ((1 - cos)/theta^2) W + ((theta - sin)/theta^3) W^2
    v = _last_axis(v, 6, "v", "se(3)")
    w, u = v[..., :3], v[..., 3:]
    J = _DEXP3.at(w, 0)
    x = _dot(w, w)
    out = np.zeros(v.shape[:-1] + (4, 4))
    out[..., :3, :3] = _rodrigues(w, x, _SINC(x), J.p[0][..., 0])
    out[..., :3, 3] = J.apply(J.orbit(u))
    out[..., 3, 3] = 1.0
    return out


def _se3_norm(v):
    # the spectrum of ad_v depends on omega only
    return _so3_norm(v[..., :3])


def _se3_lift(series):
    """``Phi(v)(h, k) = (psi(w) h, D psi(w)[u] h + psi(w) k)`` for ``v = (w, u)`` [PC05]."""

    def phi(v, H):
        w, u = v[..., :3], v[..., 3:]
        psi = series.at(w, 1)
        h = psi.orbit(H[..., :3])
        k = psi.orbit(H[..., 3:])
        return np.concatenate((psi.apply(h), psi.d1(u, h) + psi.apply(k)), axis=-1)

    return phi


def _se3_dexpinv_derivative(v, dv, H):
    # D Phi(v)[(a, b)](h, k) = (D psi[a] h, D^2 psi[u, a] h + D psi[b] h + D psi[a] k)
    w, u = v[..., :3], v[..., 3:]
    a, b = dv[..., :3], dv[..., 3:]
    psi = _DEXPINV3.at(w, 2)
    h = psi.orbit(H[..., :3])
    k = psi.orbit(H[..., 3:])
    top = psi.d1(a, h)
    bottom = psi.d2(u, a, h) + psi.d1(b, h) + psi.d1(a, k)
    return np.concatenate((top, bottom), axis=-1)


se3 = LieAlgebra(
    name="se(3)",
    dim=6,
    matrix_size=4,
    hat=_se3_hat,
    vee=_se3_vee,
    bracket=_se3_bracket,
    exp=_se3_exp,
    norm=_se3_norm,
    dexpinv_closed=_se3_lift(_DEXPINV3),
    dexpinv_closed_derivative=_se3_dexpinv_derivative,
    dexp_closed=_se3_lift(_DEXP3),
)
"""se(3) in vector form ``v = (omega, u) in R^6`` (angular part first) [PC05].

The closed ``dexp^{-1}`` is ``[[J^{-1}, 0], [C, J^{-1}]]`` with
``C = -U/2 + c1 (W U + U W) + (omega . u) c2 W^2``, ``c2 = 2 c1'``.
"""


# ----------------------------------------------------------------------------
# Generic matrix algebras
# ----------------------------------------------------------------------------


def _matrix_algebra(name, dim, n, hat, vee):
    """LieAlgebra with bracket, exp and spectral norm computed from matrices."""

    def bracket(a, b):
        A, B = hat(a), hat(b)
        return vee(A @ B - B @ A)

    def exp(v):
        return expm(hat(v))

    def norm(v):
        return np.linalg.norm(hat(v), ord=2, axis=(-2, -1))

    return LieAlgebra(name=name, dim=dim, matrix_size=n, hat=hat, vee=vee, bracket=bracket, exp=exp, norm=norm)


@lru_cache(maxsize=None)
def so(n):
    """The algebra so(n) of skew-symmetric ``n x n`` matrices, ``n >= 2``.

    Basis: for the ``k``-th pair ``(i, j)``, ``i < j`` in row-major order
    (``np.triu_indices(n, 1)``), ``hat(v)[i, j] = v_k`` and ``hat(v)[j, i] = -v_k``;
    ``d = n(n-1)/2``. (This basis differs from :data:`so3` for ``n = 3``.)
    No closed forms: ``dexp`` uses the block exponential, ``dexpinv`` the series.
    """
    n = _check_size(n, "so", 2)
    name = f"so({n})"
    iu, ju = np.triu_indices(n, 1)
    d = len(iu)

    def hat(v):
        v = _last_axis(v, d, "v", name)
        out = np.zeros(v.shape[:-1] + (n, n))
        out[..., iu, ju] = v
        out[..., ju, iu] = -v
        return out

    def vee(X):
        # coordinates of the skew part (X - X^T)/2
        X = _square(X, n, "X", name)
        return 0.5 * (X[..., iu, ju] - X[..., ju, iu])

    return _matrix_algebra(name, d, n, hat, vee)


@lru_cache(maxsize=None)
def gl(n):
    """The algebra gl(n) of all real ``n x n`` matrices; ``vee`` flattens row-major, ``d = n^2``."""
    n = _check_size(n, "gl", 1)
    name = f"gl({n})"

    def hat(v):
        v = _last_axis(v, n * n, "v", name)
        return v.reshape(v.shape[:-1] + (n, n))

    def vee(X):
        X = _square(X, n, "X", name)
        return X.reshape(X.shape[:-2] + (n * n,))

    return _matrix_algebra(name, n * n, n, hat, vee)


@lru_cache(maxsize=None)
def abelian(n):
    """R^n under translation, as the matrices ``[[0, v], [0, 0]]`` of size ``n + 1``.

    The bracket vanishes, so ``exp = I + hat(v)``, ``dexp = dexp^{-1} = id``, the
    derivative of ``dexp^{-1}`` is zero and ``norm = 0`` (the series always converges).
    """
    n = _check_size(n, "abelian", 1)
    name = f"R^{n}"

    def hat(v):
        v = _last_axis(v, n, "v", name)
        out = np.zeros(v.shape[:-1] + (n + 1, n + 1))
        out[..., :n, n] = v
        return out

    def vee(X):
        X = _square(X, n + 1, "X", name)
        return X[..., :n, n].copy()

    def bracket(a, b):
        return np.zeros(np.broadcast_shapes(a.shape, b.shape))

    def exp(v):
        return np.eye(n + 1) + hat(v)

    def norm(v):
        return np.zeros(np.shape(v)[:-1])

    def identity(v, h):
        return np.broadcast_to(h, np.broadcast_shapes(v.shape, h.shape)).copy()

    def zero_derivative(v, dv, h):
        return np.zeros(np.broadcast_shapes(v.shape, dv.shape, h.shape))

    return LieAlgebra(
        name=name,
        dim=n,
        matrix_size=n + 1,
        hat=hat,
        vee=vee,
        bracket=bracket,
        exp=exp,
        norm=norm,
        dexpinv_closed=identity,
        dexpinv_closed_derivative=zero_derivative,
        dexp_closed=identity,
    )


# ----------------------------------------------------------------------------
# dexp, dexp^{-1} and the derivative of dexp^{-1}
# ----------------------------------------------------------------------------


def ad(algebra, v, h):
    """Adjoint action ``ad_v(h) = [v, h]``; ``v, h`` of shape ``(..., d)``."""
    return algebra.bracket(_last_axis(v, algebra.dim, "v", algebra.name), _last_axis(h, algebra.dim, "h", algebra.name))


def _prepare(algebra, q, **arrays):
    """Validate ``q`` and the ``(..., d)`` arrays; broadcast the arrays to one shape."""
    q = _check_q(q)
    checked = [_last_axis(x, algebra.dim, name, algebra.name) for name, x in arrays.items()]
    return q, np.broadcast_arrays(*checked)


def _warn_outside_radius(algebra, v):
    if np.any(algebra.norm(v) >= np.pi):
        warnings.warn(
            f"the dexp^{{-1}} series for {algebra.name} is evaluated outside its convergence "
            "radius ||Omega|| < pi (paper Eq. (3)); pass q=None for the closed form.",
            RuntimeWarning,
            stacklevel=3,
        )


@lru_cache(maxsize=None)
def _dexp_coefficients(q):
    # dexp: 1/(k+1)!, k = 0..q
    return tuple(1.0 / factorial(k + 1) for k in range(q + 1))


@lru_cache(maxsize=None)
def _dexpinv_coefficients(q):
    # dexp^{-1}: B_k/k!, k = 0..q
    return tuple(float(_bernoulli_fraction(k) / factorial(k)) for k in range(q + 1))


def _ad_series(algebra, v, h, coeffs):
    """``sum_k coeffs[k] ad_v^k(h)``."""
    term = h
    out = coeffs[0] * h
    for ck in coeffs[1:]:
        term = algebra.bracket(v, term)
        if ck:
            out = out + ck * term
    return out


def _dexp_block(algebra, v, h):
    """Exact ``dexp_v(h)`` for a matrix algebra via the block exponential.

    The top-right block ``D`` of ``expm([[X, H], [0, X]])`` is the derivative of
    ``expm`` at ``X`` in direction ``H``, so ``dexp_X(H) = D expm(X)^{-1}``
    [HLW06, Sec. III.4].
    """
    X, H = algebra.hat(v), algebra.hat(h)
    n = X.shape[-1]
    Z = np.zeros(X.shape[:-2] + (2 * n, 2 * n))
    Z[..., :n, :n] = X
    Z[..., n:, n:] = X
    Z[..., :n, n:] = H
    E = expm(Z)
    # D expm(X)^{-1} = (expm(X)^{-T} D^T)^T
    DT = np.linalg.solve(E[..., :n, :n].swapaxes(-1, -2), E[..., :n, n:].swapaxes(-1, -2))
    return algebra.vee(DT.swapaxes(-1, -2))


def dexp(algebra, v, h, q=None):
    """Right-trivialised derivative of the exponential, ``dexp_v(h)``.

    ``d/dt exp(Omega(t)) = dexp_Omega(Omega') exp(Omega)`` with
    ``dexp_v(h) = sum_{k>=0} ad_v^k(h)/(k+1)!`` [IMNZ00, Sec. 2.4; HLW06, Lemma III.4.1].

    Parameters
    ----------
    algebra : LieAlgebra
    v, h : array_like, shape (..., d)
    q : int or None
        ``None``: the closed form if the algebra has one, otherwise the exact
        value from the block exponential. Integer ``q >= 0``: the series
        truncated after ``k = q``.

    Returns
    -------
    ndarray, shape (..., d)
    """
    q, (v, h) = _prepare(algebra, q, v=v, h=h)
    if q is not None:
        return _ad_series(algebra, v, h, _dexp_coefficients(q))
    if algebra.dexp_closed is not None:
        return algebra.dexp_closed(v, h)
    return _dexp_block(algebra, v, h)


def _closed_form(algebra, field, what):
    f = getattr(algebra, field)
    if f is None:
        raise ValueError(
            f"`q` is None, which requests the closed form, but {algebra.name} has no "
            f"closed-form {what}; pass an integer truncation index q, e.g. q=12."
        )
    return f


def dexpinv(algebra, v, h, q=None):
    """Inverse of the right-trivialised dexp, ``dexp_v^{-1}(h)``.

    ``dexp_v^{-1}(h) = sum_{k>=0} B_k/k! ad_v^k(h) = h - [v,h]/2 + [v,[v,h]]/12 - ...``,
    convergent for ``||v|| < pi`` [IMNZ00, Thm. 2.8; HLW06, Lemma III.4.2; MK99].

    Parameters
    ----------
    algebra : LieAlgebra
    v, h : array_like, shape (..., d)
    q : int or None
        ``None``: the closed form (ValueError if the algebra has none).
        Integer ``q >= 0``: the series truncated after ``k = q``; a
        RuntimeWarning is issued if ``algebra.norm(v) >= pi`` anywhere.

    Returns
    -------
    ndarray, shape (..., d)
    """
    q, (v, h) = _prepare(algebra, q, v=v, h=h)
    if q is None:
        return _closed_form(algebra, "dexpinv_closed", "dexp^{-1}")(v, h)
    _warn_outside_radius(algebra, v)
    return _ad_series(algebra, v, h, _dexpinv_coefficients(q))


def dexpinv_derivative(algebra, v, dv, h, q=None):
    """Directional derivative ``d/ds dexp^{-1}_{v + s dv}(h)`` at ``s = 0``, ``h`` fixed.

    Term by term, ``D(ad_v^k h)[dv] = sum_{j<k} ad_v^j ad_dv ad_v^{k-1-j} h``,
    evaluated by the recursion ``S_k = [dv, T_{k-1}] + [v, S_{k-1}]`` with
    ``T_k = ad_v^k h``.

    Parameters
    ----------
    algebra : LieAlgebra
    v, dv, h : array_like, shape (..., d)
    q : int or None
        ``None``: ``algebra.dexpinv_closed_derivative`` (ValueError if none).
        Integer ``q >= 0``: derivative of the series truncated after ``k = q``.

    Returns
    -------
    ndarray, shape (..., d)
    """
    q, (v, dv, h) = _prepare(algebra, q, v=v, dv=dv, h=h)
    if q is None:
        return _closed_form(algebra, "dexpinv_closed_derivative", "derivative of dexp^{-1}")(v, dv, h)
    _warn_outside_radius(algebra, v)
    coeffs = _dexpinv_coefficients(q)
    term = h
    deriv = np.zeros_like(h)
    out = np.zeros_like(h)
    for ck in coeffs[1:]:
        # S_k = [dv, T_{k-1}] + [v, S_{k-1}],  T_k = [v, T_{k-1}]
        deriv = algebra.bracket(dv, term) + algebra.bracket(v, deriv)
        term = algebra.bracket(v, term)
        if ck:
            out = out + ck * deriv
    return out
