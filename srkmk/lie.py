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
from dataclasses import dataclass
from functools import lru_cache
from math import factorial
from typing import Callable

import numpy as np

from . import _kernels
from ._series import bernoulli_fraction
from . import _validation as check

__all__ = [
    "LieAlgebra",
    "so3",
    "se3",
    "so",
    "gl",
    "abelian",
    "ad",
    "bernoulli",
    "dexp",
    "dexpinv",
    "dexpinv_derivative",
    "dexpinv_operator",
    "DexpinvOperator",
]


@dataclass(frozen=True, repr=False)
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
    ad_series : callable or None
        ``(coeffs, v, h) -> ((..., d), bool)``, compiled ``sum_k coeffs[k] ad_v^k(h)``
        for a 1-d float array ``coeffs``, and whether ``norm(v) >= pi`` anywhere.
        When None, the series is summed with ``bracket``.
    ad_series_derivative : callable or None
        ``(coeffs, v, dv, h) -> ((..., d), bool)``, ``d/ds`` of that sum at
        ``v + s dv``, ``s = 0``, and the same flag.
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
    ad_series: Callable | None = None
    ad_series_derivative: Callable | None = None

    def __repr__(self) -> str:
        return f"LieAlgebra({self.name!r}, dim={self.dim})"


# ----------------------------------------------------------------------------
# Input validation
# ----------------------------------------------------------------------------


def _last_axis(x, size, name, where, finite=False):
    """Return ``x`` as a real float array after checking that its last axis is ``size``."""
    x = check.real_array(name, x, finite=finite)
    if x.ndim == 0 or x.shape[-1] != size:
        raise ValueError(
            f"`{name}` must have last axis {size} for {where}, got shape {x.shape}; "
            f"pass an array of shape (..., {size})."
        )
    return x


def _square(x, size, name, where):
    """Return ``x`` as a real float array after checking it is ``(..., size, size)``."""
    x = check.real_array(name, x, finite=False)
    if x.ndim < 2 or x.shape[-2:] != (size, size):
        raise ValueError(
            f"`{name}` must have shape (..., {size}, {size}) for {where}, got shape "
            f"{x.shape}; pass a stack of {size}x{size} matrices."
        )
    return x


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
    return float(bernoulli_fraction(int(k)))


# ----------------------------------------------------------------------------
# so(3) and se(3): closed forms evaluated by the compiled kernels
# ----------------------------------------------------------------------------


def cross(a, b):
    """Cross product over the last axis, broadcasting over leading axes.

    Parameters
    ----------
    a, b : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (..., 3)
        ``a x b``; much faster than ``np.cross`` for batches ``(P, 3)``.
    """
    return _kernels.rows(_kernels.cross, _last_axis(a, 3, "a", "cross"), _last_axis(b, 3, "b", "cross"))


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


def _so3_exp(w):
    # Rodrigues: exp(W) = I + (sin theta/theta) W + ((1 - cos theta)/theta^2) W^2
    return _kernels.rows(_kernels.so3_exp, _last_axis(w, 3, "v", "so(3)"), tail=(3, 3))


def _omega_norm(v):
    # |ω|: for se(3) too, since the spectrum of ad_v depends on ω only
    return _kernels.rows(_kernels.norm3, v, tail=())


def _series_rows(kernel, coeffs, *arrays):
    """Apply a series kernel of :mod:`srkmk._kernels` to ``(..., d)`` arrays of one shape."""
    shape = arrays[-1].shape
    if len(shape) == 2 and all(a.flags.c_contiguous for a in arrays):
        return kernel(coeffs, *arrays)  # the common (paths, d) case
    out, outside = kernel(coeffs, *[np.ascontiguousarray(a.reshape(-1, shape[-1])) for a in arrays])
    return out.reshape(shape), outside


def _raise_singular(name):
    raise ValueError(
        f"the closed-form dexp^{{-1}} of {name} is singular where |omega| = 2 pi k (k >= 1): dexp is "
        "not invertible there, and some row of `v` is within about 1e-8 of such a point; take "
        "smaller steps, so that stage values stay well inside |omega| < 2 pi."
    )


def _compiled_forms(name, psi, psi_d1):
    """dexp⁻¹, its derivative and dexp from a ψ-kernel pair of :mod:`srkmk._kernels`,
    and the compiled ad-series (so(3) and se(3) share the se(3) series kernels)."""

    def checked(kernel, *arrays):
        out, singular = _kernels.rows(kernel, *arrays, kind=_kernels.KIND_DEXPINV)
        if singular:
            _raise_singular(name)
        return out

    return dict(
        dexpinv_closed=lambda v, h: checked(psi, v, h),
        dexpinv_closed_derivative=lambda v, dv, h: checked(psi_d1, v, dv, h),
        dexp_closed=lambda v, h: _kernels.rows(psi, v, h, kind=_kernels.KIND_DEXP)[0],
        ad_series=lambda coeffs, v, h: _series_rows(_kernels.ad_series, coeffs, v, h),
        ad_series_derivative=lambda coeffs, v, dv, h: _series_rows(_kernels.ad_series_derivative, coeffs, v, dv, h),
    )


so3 = LieAlgebra(
    name="so(3)",
    dim=3,
    matrix_size=3,
    hat=hat3,
    vee=vee3,
    bracket=lambda a, b: _kernels.rows(_kernels.cross, a, b),
    exp=_so3_exp,
    norm=_omega_norm,
    # J^{-1} = I - W/2 + c1 W^2, c1 = (1 - (theta/2) cot(theta/2))/theta^2, and
    # J = I + ((1 - cos theta)/theta^2) W + ((theta - sin theta)/theta^3) W^2
    **_compiled_forms("so(3)", _kernels.so3_psi, _kernels.so3_psi_d1),
)
"""so(3) in vector form ``omega in R^3``: ``ad_omega = hat(omega)``, bracket = cross."""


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


def _se3_exp(v):
    # exp(hat v) = [[R, J u], [0, 1]], J = I + ((1 - cos)/theta^2) W + ((theta - sin)/theta^3) W^2
    return _kernels.rows(_kernels.se3_exp, _last_axis(v, 6, "v", "se(3)"), tail=(4, 4))


se3 = LieAlgebra(
    name="se(3)",
    dim=6,
    matrix_size=4,
    hat=_se3_hat,
    vee=_se3_vee,
    # [(w1, u1), (w2, u2)] = (w1 x w2, w1 x u2 - w2 x u1)
    bracket=lambda a, b: _kernels.rows(_kernels.se3_bracket, a, b),
    exp=_se3_exp,
    norm=_omega_norm,
    # Phi(v)(h, k) = (psi(w) h, D psi(w)[u] h + psi(w) k) for psi = J^{-1}, J [PC05]
    **_compiled_forms("se(3)", _kernels.se3_psi, _kernels.se3_psi_d1),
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
        from scipy.linalg import expm  # imported on use: scipy.linalg costs 0.3 s of `import srkmk`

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
    """Adjoint action ``ad_v(h) = [v, h]``; ``v, h`` finite, of shape ``(..., d)``."""
    _, (v, h) = _prepare(algebra, None, v=v, h=h)
    return algebra.bracket(v, h)


def _prepare(algebra, q, **arrays):
    """Validate ``q`` and the ``(..., d)`` arrays; broadcast the arrays to one shape."""
    check.instance("algebra", algebra, LieAlgebra, "srkmk.so3")
    q = check.truncation_index(q)
    checked = [_last_axis(x, algebra.dim, name, algebra.name, finite=True) for name, x in arrays.items()]
    if all(x.shape == checked[0].shape for x in checked[1:]):
        return q, checked
    return q, np.broadcast_arrays(*checked)


def _warn_outside_radius(algebra, outside):
    if outside:
        warnings.warn(
            f"the dexp⁻¹ series for {algebra.name} is evaluated outside its convergence "
            "radius ‖Ω‖ < π (paper Eq. (3)); pass q=None for the closed form.",
            RuntimeWarning,
            stacklevel=3,
        )


def _coefficient_array(coeffs):
    out = np.array(coeffs)
    out.flags.writeable = False
    return out


@lru_cache(maxsize=None)
def _dexp_coefficients(q):
    # dexp: 1/(k+1)!, k = 0..q
    return _coefficient_array([1.0 / factorial(k + 1) for k in range(q + 1)])


@lru_cache(maxsize=None)
def _dexpinv_coefficients(q):
    # dexp^{-1}: B_k/k!, k = 0..q
    return _coefficient_array([float(bernoulli_fraction(k) / factorial(k)) for k in range(q + 1)])


def _outside_radius(algebra, v):
    return bool((algebra.norm(v) >= np.pi).any())


def _ad_series(algebra, v, h, coeffs, check_radius=True):
    """``(sum_k coeffs[k] ad_v^k(h), whether algebra.norm(v) >= pi anywhere)``.

    Compiled when the algebra has ``ad_series``; otherwise summed with ``bracket``
    (and the flag is False unless ``check_radius``).
    """
    if algebra.ad_series is not None:
        return algebra.ad_series(coeffs, v, h)
    # The series over any algebra's bracket, in numpy (user algebras, so(n), gl(n), no numba). It
    # stays apart from the compiled sums, which share the bracket but each run the loop in the order
    # of their layout: _kernels.ad_series (a row per path, for this numpy path), _lanes._series
    # (so(3), se(3) in SIMD lanes) and _lanes_matrix._series (matrix algebras in lanes).
    term = h
    out = coeffs[0] * h
    for ck in coeffs[1:]:
        term = algebra.bracket(v, term)
        if ck:
            out = out + ck * term
    return out, check_radius and _outside_radius(algebra, v)


def _ad_series_derivative(algebra, v, dv, h, coeffs):
    """``d/ds sum_k coeffs[k] ad_{v + s dv}^k(h)`` at ``s = 0``, and the flag of :func:`_ad_series`.

    Term by term, ``D(ad_v^k h)[dv] = S_k`` with ``S_k = [dv, T_{k-1}] + [v, S_{k-1}]``,
    ``T_k = ad_v^k h``, ``S_0 = 0``.
    """
    if algebra.ad_series_derivative is not None:
        return algebra.ad_series_derivative(coeffs, v, dv, h)
    outside = _outside_radius(algebra, v)
    if len(coeffs) == 1:
        return np.zeros_like(h), outside
    # S_1 = [dv, h], T_1 = [v, h]
    term, deriv = h, algebra.bracket(dv, h)
    out = coeffs[1] * deriv
    for ck in coeffs[2:]:
        term = algebra.bracket(v, term)
        deriv = algebra.bracket(dv, term) + algebra.bracket(v, deriv)
        if ck:
            out = out + ck * deriv
    return out, outside


def _dexp_block(algebra, v, h):
    """Exact ``dexp_v(h)`` for a matrix algebra via the block exponential.

    The top-right block ``D`` of ``expm([[X, H], [0, X]])`` is the derivative of
    ``expm`` at ``X`` in direction ``H``, so ``dexp_X(H) = D expm(X)^{-1}``
    [HLW06, Sec. III.4].
    """
    from scipy.linalg import expm  # imported on use, as in _matrix_algebra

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


@dataclass(frozen=True)
class DexpinvOperator:
    """dexp⁻¹_Ω, its derivative in Ω, and dexp_Ω for one algebra and truncation, validated once.

    Build it with :func:`dexpinv_operator`. Its methods take ``(..., d)`` float arrays of one
    shape and skip all input checks, for the integrator's inner loop.

    Policy at the edge of validity:

    * the truncated series (integer ``q``) issues a RuntimeWarning where ``algebra.norm(Ω) >= π``,
      outside the radius the paper states (Eq. (3)); the values are still returned, since the
      series may still be useful there (the truncation chapter measures how far);
    * the so(3)/se(3) closed forms (``q=None``) raise a ValueError where dexp_Ω is singular,
      |ω| = 2πk with k ≥ 1, instead of returning values of size 1e16.

    Attributes
    ----------
    algebra : LieAlgebra
    q : int or None
        Truncation index (the series keeps k = 0..q), or None for the closed form.
    """

    algebra: LieAlgebra
    q: int | None

    def __call__(self, v, h):
        """dexp⁻¹_v(h)."""
        if self.q is None:
            return self.algebra.dexpinv_closed(v, h)
        out, outside = _ad_series(self.algebra, v, h, _dexpinv_coefficients(self.q))
        _warn_outside_radius(self.algebra, outside)
        return out

    def derivative(self, v, dv, h):
        """d/ds dexp⁻¹_{v + s dv}(h) at s = 0, h fixed."""
        if self.q is None:
            return self.algebra.dexpinv_closed_derivative(v, dv, h)
        out, outside = _ad_series_derivative(self.algebra, v, dv, h, _dexpinv_coefficients(self.q))
        _warn_outside_radius(self.algebra, outside)
        return out

    def dexp(self, v, h):
        """The exact dexp_v(h): the closed form, or the block exponential for matrix algebras."""
        if self.algebra.dexp_closed is not None:
            return self.algebra.dexp_closed(v, h)
        return _dexp_block(self.algebra, v, h)


def dexpinv_operator(algebra, q=None) -> DexpinvOperator:
    """The :class:`DexpinvOperator` of ``algebra`` truncated at ``q`` (None: closed form).

    Raises ValueError if ``q`` is invalid, or if ``q`` is None and the algebra has no
    closed form.
    """
    check.instance("algebra", algebra, LieAlgebra, "srkmk.so3")
    q = check.truncation_index(q)
    if q is None and (algebra.dexpinv_closed is None or algebra.dexpinv_closed_derivative is None):
        raise ValueError(
            f"`q` is None, which requests the closed form, but {algebra.name} has no closed-form "
            "dexp⁻¹; pass an integer truncation index q, e.g. q=12."
        )
    return DexpinvOperator(algebra, q)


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
        return _ad_series(algebra, v, h, _dexp_coefficients(q), check_radius=False)[0]
    return DexpinvOperator(algebra, None).dexp(v, h)


def dexpinv(algebra, v, h, q=None):
    """Inverse of the right-trivialised dexp, ``dexp_v^{-1}(h)``.

    ``dexp_v^{-1}(h) = sum_{k>=0} B_k/k! ad_v^k(h) = h - [v,h]/2 + [v,[v,h]]/12 - ...``,
    convergent for ``||v|| < pi`` [IMNZ00, Thm. 2.8; HLW06, Lemma III.4.2; MK99].

    Parameters
    ----------
    algebra : LieAlgebra
    v, h : array_like, shape (..., d)
    q : int or None
        ``None``: the closed form (ValueError if the algebra has none, or at its
        singular points |omega| = 2 pi k). Integer ``q >= 0``: the series truncated
        after ``k = q``; a RuntimeWarning is issued if ``algebra.norm(v) >= pi``.

    Returns
    -------
    ndarray, shape (..., d)
    """
    q, (v, h) = _prepare(algebra, q, v=v, h=h)
    return dexpinv_operator(algebra, q)(v, h)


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
        As in :func:`dexpinv`.

    Returns
    -------
    ndarray, shape (..., d)
    """
    q, (v, dv, h) = _prepare(algebra, q, v=v, dv=dv, h=h)
    return dexpinv_operator(algebra, q).derivative(v, dv, h)
