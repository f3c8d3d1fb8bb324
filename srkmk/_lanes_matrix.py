"""The lane kernels of the matrix actions: so(n) and gl(n) by left multiplication on (n, k)
matrices, and so(n) by conjugation on Sym(n) (the isospectral action), for any n.

The step is :func:`srkmk._lanes._advance`, compiled by :func:`srkmk._lanes.lane_kernel`; this
module gives it the action and algebra in the lane layout of :mod:`srkmk._lanes` (a matrix of a
lane is flat, entry (i, j, l) at (i n + j) LANES + l):

* vector forms: so(n) by the pairs i < j in row-major order, v_p = V[i, j] = −V[j, i]
  (:func:`srkmk.so`); gl(n) row-major, v[i n + j] = V[i, j] (:func:`srkmk.gl`);
* the exponential: a degree-:data:`TAYLOR_DEGREE` Taylor polynomial in Horner form of
  X 2⁻ˢ, squared s times, with s per path the least s ≥ 0 for which ‖X 2⁻ˢ‖₁ ≤ :data:`THETA`.
  The truncation error is below θ^(M+1)/(M+1)! = 5.8e-18 relative (Higham, *Functions of
  Matrices*, 2008, Sec. 10.3). Squarings are selects, so a path's result does not depend on its
  neighbours: every path squares max s times and keeps the squares it needs;
* dexp_Ω(h) = D exp(X)[H] exp(X)⁻¹ exactly, the Fréchet derivative by differentiating the same
  algorithm (Horner and squarings; Al-Mohy and Higham, SIAM J. Matrix Anal. Appl. 30, 2009),
  and exp(X)⁻¹ = exp(X)ᵀ on so(n), exp(−X) on gl(n). The numpy path uses the block exponential
  of :func:`srkmk.lie.dexp` with scipy's Padé ``expm``: both agree to rounding;
* dexp⁻¹ and its derivative: the truncated Bernoulli series on the bracket (no closed form);
* the radius flag OUTSIDE where the spectral norm ‖X‖₂ ≥ π: ‖X‖_F < π clears a path at once,
  and on the rare paths with ‖X‖_F ≥ π, ‖X‖₂² is the largest eigenvalue of XᵀX by power iteration
  (which approaches it from below: a path within the iteration's error of the radius may go
  unflagged, where the numpy path, with the exact norm, warns).

Scratch: the lane scratch ``lw`` of :func:`srkmk._lanes.workspace`, by the slots named there: the
series' T and S, the θ² and coefficient lanes for norms and scale factors, the squarings, and the
ten matrices, named below by their use.
"""
from __future__ import annotations

import math

from ._jit import LANES, helper
from ._lanes import (N_MATRICES, OUTSIDE, S_COEFFICIENTS, S_MATRICES, S_SERIES_S, S_SERIES_T, S_SQUARINGS,
                     S_THETA2, LaneAction)
from .lie import gl, so

#: ‖X 2⁻ˢ‖₁ ≤ THETA before the Taylor polynomial.
THETA = 0.125
#: Degree of the Taylor polynomial: THETA^(M+1)/(M+1)! = 5.8e-18.
TAYLOR_DEGREE = 10
_INVERSE_FACTORIALS = tuple(1.0 / math.factorial(k) for k in range(TAYLOR_DEGREE + 1))
#: Power iterations for ‖X‖₂ on the paths with ‖X‖_F ≥ π.
POWER_ITERATIONS = 200

# The ten matrices of the lane scratch: three operands of a caller (M_FIRST, M_SECOND, M_THIRD), the
# four of the exponential's Horner steps and squarings (_expm, _expm_frechet), three more of a caller.
M_FIRST, M_SECOND, M_THIRD, M_HORNER, M_HORNER_T, M_HORNER_D, M_HORNER_DT, M_FOURTH, M_FIFTH, M_SIXTH = (
    range(S_MATRICES, S_MATRICES + N_MATRICES))
# A lane of per-path numbers: the norm of _outside, the scale factor 2⁻ˢ of the exponential.
_NORM, _FACTOR = S_THETA2, S_COEFFICIENTS


@helper
def _matrix_size(skew, d):
    # n from the algebra dimension: d = n(n − 1)/2 for so(n), n² for gl(n)
    if skew:
        return int(0.5 + 0.5 * math.sqrt(1.0 + 8.0 * d) + 0.25)
    return int(math.sqrt(d) + 0.25)


# --- matrices of a lane --------------------------------------------------------------------------

@helper
def _hat(skew, n, v, A):
    if skew:
        for i in range(n):
            for l in range(LANES):
                A[(i * n + i) * LANES + l] = 0.0
        p = 0
        for i in range(n):
            for j in range(i + 1, n):
                for l in range(LANES):
                    A[(i * n + j) * LANES + l] = v[p * LANES + l]
                    A[(j * n + i) * LANES + l] = -v[p * LANES + l]
                p += 1
    else:
        for e in range(n * n * LANES):
            A[e] = v[e]


@helper
def _vee(skew, n, A, v):
    # so(n): the coordinates of the skew part (A − Aᵀ)/2
    if skew:
        p = 0
        for i in range(n):
            for j in range(i + 1, n):
                for l in range(LANES):
                    v[p * LANES + l] = 0.5 * (A[(i * n + j) * LANES + l] - A[(j * n + i) * LANES + l])
                p += 1
    else:
        for e in range(n * n * LANES):
            v[e] = A[e]


@helper
def _matmul(A, B, C, n, k, transpose_b):
    # C (n, k) = A (n, n) B, with B (n, k), or Bᵀ for a (k, n) B; each sum left to right
    for i in range(n):
        for j in range(k):
            c = (i * k + j) * LANES
            for l in range(LANES):
                C[c + l] = 0.0
            for r in range(n):
                a = (i * n + r) * LANES
                b = ((j * n + r) if transpose_b else (r * k + j)) * LANES
                for l in range(LANES):
                    C[c + l] += A[a + l] * B[b + l]


@helper
def _identity_plus(P, T, n, c):
    # P = T + c I
    for e in range(n * n * LANES):
        P[e] = T[e]
    for i in range(n):
        for l in range(LANES):
            P[(i * n + i) * LANES + l] += c


@helper
def _keep_squares(P, T, n, j, squarings):
    # P = T on the paths that square more than j times
    for e in range(n * n):
        for l in range(LANES):
            P[e * LANES + l] = T[e * LANES + l] if j < squarings[l] else P[e * LANES + l]


@helper
def _scaling(X, n, squarings, factor):
    """Per path, the least s ≥ 0 with ‖X‖₁ 2⁻ˢ ≤ THETA into squarings and 2⁻ˢ into factor; returns max s."""
    most = 0
    for l in range(LANES):
        norm = 0.0
        for j in range(n):
            column = 0.0
            for i in range(n):
                column += abs(X[(i * n + j) * LANES + l])
            norm = max(norm, column)
        s, f = 0, 1.0
        while norm * f > THETA and s < 1100:  # a non-finite X stops at once or at the cap
            s += 1
            f *= 0.5
        squarings[l], factor[l] = s, f
        most = max(most, s)
    return most


@helper
def _scale(X, n, factor, A):
    for e in range(n * n):
        for l in range(LANES):
            A[e * LANES + l] = X[e * LANES + l] * factor[l]


@helper
def _expm(X, E, n, lw, squarings):
    """E = exp(X) per path of the lane (module docstring); X is kept."""
    A, T, factor = lw[M_HORNER], lw[M_HORNER_T], lw[_FACTOR]
    most = _scaling(X, n, squarings, factor)
    _scale(X, n, factor, A)
    for e in range(n * n * LANES):
        E[e] = 0.0
    _identity_plus(E, E, n, _INVERSE_FACTORIALS[TAYLOR_DEGREE])
    for k in range(TAYLOR_DEGREE - 1, -1, -1):
        _matmul(A, E, T, n, n, False)
        _identity_plus(E, T, n, _INVERSE_FACTORIALS[k])
    for j in range(most):
        _matmul(E, E, T, n, n, False)
        _keep_squares(E, T, n, j, squarings)


@helper
def _expm_frechet(X, H, E, L, n, lw, squarings):
    """E = exp(X) and L = D exp(X)[H] per path: the derivative of the algorithm of :func:`_expm`."""
    A, T, dA, dT, factor = lw[M_HORNER], lw[M_HORNER_T], lw[M_HORNER_D], lw[M_HORNER_DT], lw[_FACTOR]
    most = _scaling(X, n, squarings, factor)
    _scale(X, n, factor, A)
    _scale(H, n, factor, dA)
    for e in range(n * n * LANES):
        E[e] = 0.0
        L[e] = 0.0
    _identity_plus(E, E, n, _INVERSE_FACTORIALS[TAYLOR_DEGREE])
    for k in range(TAYLOR_DEGREE - 1, -1, -1):
        # d(A E + c I) = dA E + A dE
        _matmul(dA, E, T, n, n, False)
        _matmul(A, L, dT, n, n, False)
        for e in range(n * n * LANES):
            L[e] = T[e] + dT[e]
        _matmul(A, E, T, n, n, False)
        _identity_plus(E, T, n, _INVERSE_FACTORIALS[k])
    for j in range(most):
        # d(E E) = E dE + dE E
        _matmul(E, L, T, n, n, False)
        _matmul(L, E, dT, n, n, False)
        for e in range(n * n * LANES):
            dT[e] += T[e]
        _keep_squares(L, dT, n, j, squarings)
        _matmul(E, E, T, n, n, False)
        _keep_squares(E, T, n, j, squarings)


# --- the algebra: bracket, the dexp⁻¹ series and its derivative, dexp -----------------------------

@helper
def _bracket(skew, n, a, b, out, A, B):
    # [a, b] = vee(A B − B A), A = hat a, B = hat b; out may be a or b
    _hat(skew, n, a, A)
    _hat(skew, n, b, B)
    p = 0
    for i in range(n):
        for j in range(i + 1 if skew else 0, n):
            o = p * LANES
            for l in range(LANES):
                out[o + l] = 0.0
            for r in range(n):
                for l in range(LANES):
                    out[o + l] += A[(i * n + r) * LANES + l] * B[(r * n + j) * LANES + l]
            for r in range(n):
                for l in range(LANES):
                    out[o + l] -= B[(i * n + r) * LANES + l] * A[(r * n + j) * LANES + l]
            p += 1


@helper
def _outside(skew, n, omega, fl, lw):
    # OUTSIDE where ‖hat Ω‖₂ ≥ π (module docstring)
    X, u, w, frobenius = lw[M_FIRST], lw[M_SECOND], lw[M_THIRD], lw[_NORM]
    _hat(skew, n, omega, X)
    for l in range(LANES):
        frobenius[l] = 0.0
    for e in range(n * n):
        for l in range(LANES):
            frobenius[l] += X[e * LANES + l] * X[e * LANES + l]
    for l in range(LANES):
        if frobenius[l] >= math.pi * math.pi:
            for i in range(n):
                u[i * LANES + l] = 1.0 + i  # not orthogonal to a top singular vector of a generic X
            rho = 0.0
            for _ in range(POWER_ITERATIONS):
                for i in range(n):  # w = X u, then u = Xᵀ w / |Xᵀ w|, rho = |Xᵀ w| / |u|
                    w[i * LANES + l] = 0.0
                    for j in range(n):
                        w[i * LANES + l] += X[(i * n + j) * LANES + l] * u[j * LANES + l]
                norm_u, norm_v = 0.0, 0.0
                for j in range(n):
                    norm_u += u[j * LANES + l] * u[j * LANES + l]
                    x = 0.0
                    for i in range(n):
                        x += X[(i * n + j) * LANES + l] * w[i * LANES + l]
                    u[j * LANES + l] = x
                    norm_v += x * x
                rho = math.sqrt(norm_v / norm_u) if norm_u > 0.0 else 0.0
                if norm_v == 0.0:
                    break
                scale = 1.0 / math.sqrt(norm_v)
                for j in range(n):
                    u[j * LANES + l] *= scale
            if not rho < math.pi * math.pi:  # rho estimates ‖X‖₂² from below
                fl[l] |= OUTSIDE


@helper
def _series(skew, coeffs, omega, h, out, fl, lw):
    # Σ_k coeffs[k] ad_Ω^k(h), T_k = [Ω, T_{k−1}]: srkmk._lanes._series on the matrix bracket, which
    # brackets a whole lane at once (from hat matrices) where so(3) and se(3) bracket path by path
    d = omega.shape[0] // LANES
    n = _matrix_size(skew, d)
    T, A, B = lw[S_SERIES_T], lw[M_FIRST], lw[M_SECOND]
    for e in range(d * LANES):
        T[e] = h[e]
        out[e] = coeffs[0] * h[e]
    for k in range(1, coeffs.shape[0]):
        _bracket(skew, n, omega, T, T, A, B)
        ck = coeffs[k]
        for e in range(d * LANES):
            out[e] += ck * T[e]
    _outside(skew, n, omega, fl, lw)


@helper
def _series_derivative(skew, coeffs, omega, domega, h, out, fl, lw):
    # d/ds Σ_k coeffs[k] ad_{Ω+s dΩ}^k(h): S_k = [dΩ, T_{k−1}] + [Ω, S_{k−1}], T_k = [Ω, T_{k−1}]
    d = omega.shape[0] // LANES
    n = _matrix_size(skew, d)
    T, S, A, B, U = lw[S_SERIES_T], lw[S_SERIES_S], lw[M_FIRST], lw[M_SECOND], lw[M_FOURTH]
    for e in range(d * LANES):
        T[e] = h[e]
        S[e] = 0.0
        out[e] = 0.0
    for k in range(1, coeffs.shape[0]):
        _bracket(skew, n, domega, T, U, A, B)
        _bracket(skew, n, omega, S, S, A, B)
        _bracket(skew, n, omega, T, T, A, B)
        ck = coeffs[k]
        for e in range(d * LANES):
            S[e] += U[e]
            out[e] += ck * S[e]
    _outside(skew, n, omega, fl, lw)


@helper
def _dexp(skew, omega, v, out, lw, squarings):
    # dexp_Ω(v) = vee(D exp(X)[V] exp(X)⁻¹), X = hat Ω, V = hat v
    n = _matrix_size(skew, omega.shape[0] // LANES)
    X, V, E, L, T, inverse = lw[M_FIRST], lw[M_SECOND], lw[M_THIRD], lw[M_FOURTH], lw[M_FIFTH], lw[M_SIXTH]
    _hat(skew, n, omega, X)
    _hat(skew, n, v, V)
    _expm_frechet(X, V, E, L, n, lw, squarings)
    if skew:  # exp(X)⁻¹ = exp(X)ᵀ
        _matmul(L, E, T, n, n, True)
    else:
        for e in range(n * n * LANES):
            X[e] = -X[e]
        _expm(X, inverse, n, lw, squarings)
        _matmul(L, inverse, T, n, n, False)
    _vee(skew, n, T, out)


# --- the actions ---------------------------------------------------------------------------------

@helper
def _act(skew, conjugate, omega, y0, out, lw, squarings):
    # exp(X) Y (left multiplication) or exp(X) Y exp(X)ᵀ (conjugation on Sym(n)), X = hat Ω
    n = _matrix_size(skew, omega.shape[0] // LANES)
    k = y0.shape[0] // (n * LANES)
    X, E, T = lw[M_FIRST], lw[M_SECOND], lw[M_THIRD]
    _hat(skew, n, omega, X)
    _expm(X, E, n, lw, squarings)
    if conjugate:
        _matmul(E, y0, T, n, n, False)
        _matmul(T, E, out, n, n, True)
    else:
        _matmul(E, y0, out, n, k, False)


@helper
def _generator(skew, conjugate, v, y, out):
    # λ_*(v)(Y) = V Y, or [V, Y] = V Y − Y V, V = hat v, from the coordinates of v
    n = _matrix_size(skew, v.shape[0] // LANES)
    k = y.shape[0] // (n * LANES)
    for e in range(n * k * LANES):
        out[e] = 0.0
    if skew:
        p = 0
        for a in range(n):
            for b in range(a + 1, n):
                # V[a, b] = v_p, V[b, a] = −v_p
                for j in range(k):
                    for l in range(LANES):
                        vp = v[p * LANES + l]
                        out[(a * k + j) * LANES + l] += vp * y[(b * k + j) * LANES + l]
                        out[(b * k + j) * LANES + l] -= vp * y[(a * k + j) * LANES + l]
                if conjugate:  # − Y V: column b gains Y[:, a] v_p, column a loses Y[:, b] v_p
                    for i in range(n):
                        for l in range(LANES):
                            vp = v[p * LANES + l]
                            out[(i * n + b) * LANES + l] -= y[(i * n + a) * LANES + l] * vp
                            out[(i * n + a) * LANES + l] += y[(i * n + b) * LANES + l] * vp
                p += 1
    else:
        for i in range(n):
            for r in range(n):
                for j in range(k):
                    for l in range(LANES):
                        out[(i * k + j) * LANES + l] += v[(i * n + r) * LANES + l] * y[(r * k + j) * LANES + l]


# The six operations of srkmk._lanes._advance per action: act, gen, gen_jvp (the generators are
# linear in y), dexp⁻¹ and its derivative by the series, and dexp; lw[S_SQUARINGS] holds the squarings.

def _operations(skew: bool, conjugate: bool) -> tuple:
    @helper
    def act(omega, y0, out, fl, lw):
        _act(skew, conjugate, omega, y0, out, lw, lw[S_SQUARINGS])

    @helper
    def gen(v, y, out):
        _generator(skew, conjugate, v, y, out)

    @helper
    def gen_jvp(v, y, dy, out):
        _generator(skew, conjugate, v, dy, out)

    @helper
    def dexpinv(coeffs, omega, h, out, fl, lw):
        _series(skew, coeffs, omega, h, out, fl, lw)

    @helper
    def dexpinv_d(coeffs, omega, domega, h, out, fl, lw):
        _series_derivative(skew, coeffs, omega, domega, h, out, fl, lw)

    @helper
    def dexp(omega, v, out, fl, lw):
        _dexp(skew, omega, v, out, lw, lw[S_SQUARINGS])

    return act, gen, gen_jvp, dexpinv, dexpinv_d, dexp


def _matrix_action(name: str, description: str, skew: bool, conjugate: bool, fits) -> LaneAction:
    # no closed-form dexp⁻¹, so no "closed" variant; the ambient form reads the generators only
    operations = _operations(skew, conjugate)
    return LaneAction(name, description, {"series": operations, "ambient": operations}, fits, matrices=True)


def _so_n(algebra) -> bool:
    n = algebra.matrix_size
    return n >= 2 and algebra is so(n)


SO_LEFT = _matrix_action("so_left", "so(n) acting on (n, k) by left multiplication", True, False,
                         lambda algebra, shape: _so_n(algebra) and len(shape) == 2 and shape[0] == algebra.matrix_size)
GL_LEFT = _matrix_action("gl_left", "gl(n) acting on (n, k) by left multiplication", False, False,
                         lambda algebra, shape: (algebra is gl(algebra.matrix_size) and len(shape) == 2
                                                 and shape[0] == algebra.matrix_size))
ISOSPECTRAL = _matrix_action("isospectral", "so(n) acting on Sym(n), (n, n), by conjugation", True, True,
                             lambda algebra, shape: _so_n(algebra) and shape == (algebra.matrix_size,) * 2)
