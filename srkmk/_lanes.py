"""The fused SRI step across paths in SIMD lanes: the compiled fast path for built-in actions.

A chunk of P paths is cut into lanes of :data:`LANES` paths. Inside a lane every quantity is
held component-major, ``(components, LANES)`` with the path index innermost and contiguous, and
every loop of every stage ends in a loop over the lane with a branch-free body, which LLVM
compiles to packed AVX2 arithmetic. Each path's arithmetic is the same, operation for operation in
IEEE arithmetic, whatever its lane and its place in it, so results do not depend on the chunking.
One step, :func:`_advance`, compiled per action by :func:`lane_kernel`, runs the built-in actions
with affine maps (cached on disk) and with user row maps (:func:`row_kernel` on :func:`row_maps`,
compiled once per process). Each compiled action is one record, a :class:`LaneAction` (its
operations, state size, scratch and kernels), which :attr:`srkmk.Action.kernel` holds:
:data:`SO3_LEFT`, :data:`SE3_DUAL` and :data:`TRANSLATION` here, the matrix actions in
:mod:`srkmk._lanes_matrix`.

No branch depends on a path inside a lane loop:

* the coefficients sin θ/θ, (1 − cos θ)/θ², …, c1'' of the closed forms (:mod:`srkmk._kernels`)
  are the Taylor polynomial that is exact to rounding for θ² ≤ FAST_X, evaluated on every path;
  a lane that holds a path beyond FAST_X (a mask OR-reduced over the lane) then recomputes them
  on the exact scalar path, for those paths only. Its trigonometry never enters the lane loop;
* the flags OUTSIDE and SINGULAR of each path are OR-ed into its word by selects;
* a non-finite state is found by an OR-reduction over the lane, then its paths are named.

A partial last lane repeats its first path in the empty slots; their results are dropped.
Shapes: a lane of n components is a flat array (n LANES,), entry (i, l) at i LANES + l (LLVM then
sees constant distances between rows); a state's components are in C order, y[i k + j] = Y[i, j].
"""
from __future__ import annotations

import math
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import accumulate
from math import prod  # by name: srkmk._flops swaps the module math for its counters

import numpy as np

from ._jit import LANES, helper, inline, inlined, jit
from ._kernels import (_B, _C, _C1, _SINC, FAST_X, KIND_DEXP, KIND_DEXPINV, ZERO3, _psi, _psi_d1, add3, bracket,
                       comb3, cross3, dot3, fast_coef, rotate, scale3, se3_dual_act, se3_dual_generator_row,
                       se3_psi_co, se3_psi_d1_co, singular, slow_coef)
from .lie import se3, so3

# The composite row helpers of srkmk._kernels, inlined into the lane loops (their small callees,
# cross3 and the like, LLVM inlines itself).
_rotate, _bracket, _se3_dual_act = inlined(rotate), inlined(bracket), inlined(se3_dual_act)
_psi_in, _psi_d1_in, _se3_psi, _se3_psi_d1 = inlined(_psi), inlined(_psi_d1), inlined(se3_psi_co), inlined(se3_psi_d1_co)
_se3_generator = inlined(se3_dual_generator_row)

#: Flags returned per path: a truncated dexp⁻¹ series was evaluated at |ω| ≥ π (OUTSIDE), a
#: closed-form dexp⁻¹ at |ω| = 2πk (SINGULAR).
OUTSIDE, SINGULAR = 1, 2

assert FAST_X < 1.0  # singular() needs θ² > 1, so only lanes on the exact path can be singular


# --- the workspace, by name -------------------------------------------------------------------------
#
# The kernels never allocate: _advance and its callees read their scratch from the tuples of lanes
# that workspace() makes, at these indices. numba reads a module global as a constant, so
# ws[W_F] compiles exactly as ws[2] would.
#
# vectors: the step's X, a stage's H, the new X, a(X) (dim); the state y (D); then the scratch
# ws = vectors[V_SCRATCH:] of the stage functions.
V_X, V_H, V_NEW, V_AX, V_Y, V_SCRATCH = range(6)
# ws: yy, dy (D); f, g, v, jv, acc, corr (d); t1, t2, tk (D).
W_YY, W_DY, W_F, W_G, W_V, W_JV, W_ACC, W_CORR, W_T1, W_T2, W_TK = range(11)
# lanes = stages[-1]: the flag words, the first non-finite step, the source path (int); ΔW (m);
# I_(1,0)/h, a stage's scale (1); then the scratch lw = lanes[L_SCRATCH:] of the operations.
L_FLAGS, L_FIRST, L_SOURCE, L_NOISE, L_I10, L_SCALE, L_SCRATCH = range(7)
# lw: θ² (1); six closed-form coefficients, lw[S_COEFFICIENTS:S_COEFFICIENTS_END] (1 each); the
# series' T and S (max(6, d)); N_MATRICES matrices n × n from S_MATRICES (srkmk._lanes_matrix; n = 1
# for the other actions); the squarings of the matrix exponential (1).
S_THETA2 = 0
S_COEFFICIENTS, S_COEFFICIENTS_END = 1, 7
S_SERIES_T, S_SERIES_S = 7, 8
S_MATRICES, N_MATRICES = 9, 10
S_SQUARINGS = S_MATRICES + N_MATRICES


# --- lane helpers -----------------------------------------------------------------------------------

# Rows of the two 3-vectors of a lane of six (ω, u or π, p), and the two ways of _affine: numpy
# scalars, not Python constants, for which numba would compile a helper once per value.
_FIRST, _SECOND = np.int64(0), np.int64(3)
_WITH_C, _WITHOUT_C = np.bool_(True), np.bool_(False)


@helper
def _get3(a, row, l):
    return (a[row * LANES + l], a[(row + 1) * LANES + l], a[(row + 2) * LANES + l])


@helper
def _put3(a, row, l, v):
    a[row * LANES + l], a[(row + 1) * LANES + l], a[(row + 2) * LANES + l] = v[0], v[1], v[2]


@helper
def _squares(omega, x):
    """x = ω·ω per path of the lane; whether some path has x > FAST_X (the exact path)."""
    slow = False
    for l in range(LANES):
        x[l] = dot3(_get3(omega, _FIRST, l), _get3(omega, _FIRST, l))
        slow |= x[l] > FAST_X
    return slow


@helper
def _coefs(k, x, out, slow):
    # coefficient k of srkmk._kernels at x: the polynomial on every path, then the exact
    # value on the paths beyond FAST_X, if the lane has any (_kernels._coef, path by path).
    # Callers pass k as an int64, not a literal: one compiled helper for every coefficient.
    for l in range(LANES):
        out[l] = fast_coef(k, x[l])
    if slow:
        for l in range(LANES):
            if x[l] > FAST_X:
                out[l] = slow_coef(k, x[l])


@helper
def _psi_coefficients(kind, order, x, slow, co, fl):
    """(p, p', p'', r, r', r'') of ``kind`` into co[0..5] (_kernels._coefficients), the entries
    above ``order`` left unset; SINGULAR into the flags of the paths where dexp is singular."""
    if kind == KIND_DEXP:
        _coefs(np.int64(_B), x, co[0], slow)
        _coefs(np.int64(_C), x, co[3], slow)
        if order >= 1:
            _coefs(np.int64(_B + 1), x, co[1], slow)
            _coefs(np.int64(_C + 1), x, co[4], slow)
        if order >= 2:
            _coefs(np.int64(_B + 2), x, co[2], slow)
            _coefs(np.int64(_C + 2), x, co[5], slow)
    else:
        _coefs(np.int64(_C1), x, co[3], slow)
        if order >= 1:
            _coefs(np.int64(_C1 + 1), x, co[4], slow)
        if order >= 2:
            _coefs(np.int64(_C1 + 2), x, co[5], slow)
        if slow:
            for l in range(LANES):
                if singular(kind, x[l]):
                    fl[l] |= SINGULAR


@inline
def _co(kind, order, co, l):
    # the tuple _kernels._coefficients returns, at path l: zeros above the order, p = −1/2 for dexp⁻¹
    p = co[0][l] if kind == KIND_DEXP else -0.5
    p1 = co[1][l] if kind == KIND_DEXP and order >= 1 else 0.0
    p2 = co[2][l] if kind == KIND_DEXP and order >= 2 else 0.0
    r1 = co[4][l] if order >= 1 else 0.0
    r2 = co[5][l] if order >= 2 else 0.0
    return p, p1, p2, co[3][l], r1, r2


@helper
def _pair(a, l, six):
    # an so(3) element as (ω, 0), an se(3) element as (ω, u)
    return _get3(a, _FIRST, l), (_get3(a, _SECOND, l) if six else ZERO3)


@helper
def _put_pair(a, l, six, w, u):
    _put3(a, _FIRST, l, w)
    if six:
        _put3(a, _SECOND, l, u)


@helper
def _outside(omega, fl):
    # the dexp⁻¹ series converges for |ω| < π (_kernels.outside_radius)
    for l in range(LANES):
        w = _get3(omega, _FIRST, l)
        fl[l] |= OUTSIDE * (math.sqrt(dot3(w, w)) >= math.pi)


# --- dexp⁻¹ and dexp on so(3) (six = False) and se(3) (six = True) --------------------------------

@inline
def _series(coeffs, six, omega, h, out, fl, lw):
    # Σ_k coeffs[k] ad_Ω^k(h), T_k = ad_Ω T_{k−1} (_kernels.series, there with k inside; here the
    # loop over k is outside the lane loop, which then vectorises; _lanes_matrix._series is the same
    # sum on the matrix bracket, a whole lane per bracket)
    T = lw[S_SERIES_T]
    for l in range(LANES):
        tw, tu = _pair(h, l, six)
        _put_pair(T, l, six, tw, tu)
        _put_pair(out, l, six, scale3(coeffs[0], tw), scale3(coeffs[0], tu))
    for k in range(1, coeffs.shape[0]):
        ck = coeffs[k]
        for l in range(LANES):
            w, u = _pair(omega, l, six)
            tw, tu = _pair(T, l, six)
            tw, tu = _bracket(w, u, tw, tu)
            sw, su = _pair(out, l, six)
            _put_pair(T, l, six, tw, tu)
            _put_pair(out, l, six, comb3(1.0, sw, ck, tw), comb3(1.0, su, ck, tu))
    _outside(omega, fl)


@inline
def _series_derivative(coeffs, six, omega, domega, h, out, fl, lw):
    # d/ds Σ_k coeffs[k] ad_{Ω+s dΩ}^k(h): S_k = [dΩ, T_{k−1}] + [Ω, S_{k−1}] (_kernels.series_derivative)
    T, S = lw[S_SERIES_T], lw[S_SERIES_S]
    for l in range(LANES):
        tw, tu = _pair(h, l, six)
        _put_pair(T, l, six, tw, tu)
        _put_pair(S, l, six, ZERO3, ZERO3)
        _put_pair(out, l, six, ZERO3, ZERO3)
    for k in range(1, coeffs.shape[0]):
        ck = coeffs[k]
        for l in range(LANES):
            w, u = _pair(omega, l, six)
            a, b = _pair(domega, l, six)
            tw, tu = _pair(T, l, six)
            sw, su = _pair(S, l, six)
            dw, du = _bracket(a, b, tw, tu)
            vw, vu = _bracket(w, u, sw, su)
            sw, su = add3(dw, vw), add3(du, vu)
            tw, tu = _bracket(w, u, tw, tu)
            ow, ou = _pair(out, l, six)
            _put_pair(T, l, six, tw, tu)
            _put_pair(S, l, six, sw, su)
            _put_pair(out, l, six, comb3(1.0, ow, ck, sw), comb3(1.0, ou, ck, su))
    _outside(omega, fl)


@inline
def _psi_lanes(kind, six, omega, h, out, fl, lw):
    # ψ(Ω)h: so(3) h + p ω×h + r ω×(ω×h), se(3) Ψ(v)(h, k) (_kernels.so3_psi_row, se3_psi_row)
    order = 1 if six else 0
    x, co = lw[S_THETA2], lw[S_COEFFICIENTS:S_COEFFICIENTS_END]
    slow = _squares(omega, x)
    _psi_coefficients(kind, order, x, slow, co, fl)
    for l in range(LANES):
        w, u = _pair(omega, l, six)
        hw, hu = _pair(h, l, six)
        c = _co(kind, order, co, l)
        if six:
            first, second = _se3_psi(c, w, u, hw, hu)
        else:
            first, second = _psi_in(c, w, hw), ZERO3
        _put_pair(out, l, six, first, second)


@inline
def _psi_d1_lanes(kind, six, omega, domega, h, out, fl, lw):
    # DΨ(Ω)[dΩ]h (_kernels.so3_psi_d1_row, se3_psi_d1_row)
    order = 2 if six else 1
    x, co = lw[S_THETA2], lw[S_COEFFICIENTS:S_COEFFICIENTS_END]
    slow = _squares(omega, x)
    _psi_coefficients(kind, order, x, slow, co, fl)
    for l in range(LANES):
        w, u = _pair(omega, l, six)
        a, b = _pair(domega, l, six)
        hw, hu = _pair(h, l, six)
        c = _co(kind, order, co, l)
        if six:
            first, second = _se3_psi_d1(c, w, u, a, b, hw, hu)
        else:
            first, second = _psi_d1_in(c, w, a, hw), ZERO3
        _put_pair(out, l, six, first, second)


# --- the actions: act, gen, gen_jvp, dexp⁻¹ (series, closed), its derivative, dexp ---------------
#
# so(3) on (3, k) matrices (k = 1: R³), y[i k + j] = Y[i, j]

@helper
def _so3_act(omega, y0, out, fl, lw):
    # Rodrigues, column by column (_kernels.rotate)
    x, co = lw[S_THETA2], lw[S_COEFFICIENTS:S_COEFFICIENTS_END]
    sinc, b = co[0], co[1]
    slow = _squares(omega, x)
    _coefs(np.int64(_SINC), x, sinc, slow)
    _coefs(np.int64(_B), x, b, slow)
    k = y0.shape[0] // (3 * LANES)
    for j in range(k):
        for l in range(LANES):
            column = (y0[j * LANES + l], y0[(k + j) * LANES + l], y0[(2 * k + j) * LANES + l])
            r = _rotate(sinc[l], b[l], _get3(omega, _FIRST, l), column)
            out[j * LANES + l], out[(k + j) * LANES + l], out[(2 * k + j) * LANES + l] = r[0], r[1], r[2]


@helper
def _so3_gen(v, y, out):
    # λ_*(v)(Y) = v̂ Y, column by column v × Y e_j
    k = y.shape[0] // (3 * LANES)
    for j in range(k):
        for l in range(LANES):
            r = cross3(_get3(v, _FIRST, l), (y[j * LANES + l], y[(k + j) * LANES + l], y[(2 * k + j) * LANES + l]))
            out[j * LANES + l], out[(k + j) * LANES + l], out[(2 * k + j) * LANES + l] = r[0], r[1], r[2]


@helper
def _so3_gen_jvp(v, y, dy, out):
    _so3_gen(v, dy, out)


@helper
def _so3_dexpinv_series(coeffs, omega, h, out, fl, lw):
    _series(coeffs, False, omega, h, out, fl, lw)


@helper
def _so3_dexpinv_d_series(coeffs, omega, domega, h, out, fl, lw):
    _series_derivative(coeffs, False, omega, domega, h, out, fl, lw)


@helper
def _so3_dexpinv_closed(coeffs, omega, h, out, fl, lw):
    _psi_lanes(KIND_DEXPINV, False, omega, h, out, fl, lw)


@helper
def _so3_dexpinv_d_closed(coeffs, omega, domega, h, out, fl, lw):
    _psi_d1_lanes(KIND_DEXPINV, False, omega, domega, h, out, fl, lw)


@helper
def _so3_dexp(omega, v, out, fl, lw):
    _psi_lanes(KIND_DEXP, False, omega, v, out, fl, lw)


# se(3) on se(3)* = R⁶, y = (π, p)

@helper
def _se3_act(omega, y0, out, fl, lw):
    x, co = lw[S_THETA2], lw[S_COEFFICIENTS:S_COEFFICIENTS_END]
    sinc, b, c = co[0], co[1], co[2]
    slow = _squares(omega, x)
    _coefs(np.int64(_SINC), x, sinc, slow)
    _coefs(np.int64(_B), x, b, slow)
    _coefs(np.int64(_C), x, c, slow)
    for l in range(LANES):
        pi, p = _se3_dual_act(sinc[l], b[l], c[l], _get3(omega, _FIRST, l), _get3(omega, _SECOND, l),
                             _get3(y0, _FIRST, l), _get3(y0, _SECOND, l))
        _put3(out, _FIRST, l, pi)
        _put3(out, _SECOND, l, p)


@helper
def _se3_gen(v, y, out):
    for l in range(LANES):
        pi, p = _se3_generator(_get3(v, _FIRST, l), _get3(v, _SECOND, l), _get3(y, _FIRST, l), _get3(y, _SECOND, l))
        _put3(out, _FIRST, l, pi)
        _put3(out, _SECOND, l, p)


@helper
def _se3_gen_jvp(v, y, dy, out):
    _se3_gen(v, dy, out)  # the generator is linear in y


@helper
def _se3_dexpinv_series(coeffs, omega, h, out, fl, lw):
    _series(coeffs, True, omega, h, out, fl, lw)


@helper
def _se3_dexpinv_d_series(coeffs, omega, domega, h, out, fl, lw):
    _series_derivative(coeffs, True, omega, domega, h, out, fl, lw)


@helper
def _se3_dexpinv_closed(coeffs, omega, h, out, fl, lw):
    _psi_lanes(KIND_DEXPINV, True, omega, h, out, fl, lw)


@helper
def _se3_dexpinv_d_closed(coeffs, omega, domega, h, out, fl, lw):
    _psi_d1_lanes(KIND_DEXPINV, True, omega, domega, h, out, fl, lw)


@helper
def _se3_dexp(omega, v, out, fl, lw):
    _psi_lanes(KIND_DEXP, True, omega, v, out, fl, lw)


# Rⁿ acted on by translation: dexp = dexp⁻¹ = id

@helper
def _tr_act(omega, y0, out, fl, lw):
    for i in range(out.shape[0] // LANES):
        for l in range(LANES):
            out[i * LANES + l] = y0[i * LANES + l] + omega[i * LANES + l]


@helper
def _tr_gen(v, y, out):
    for i in range(out.shape[0] // LANES):
        for l in range(LANES):
            out[i * LANES + l] = v[i * LANES + l]


@helper
def _tr_gen_jvp(v, y, dy, out):
    for i in range(out.shape[0] // LANES):
        for l in range(LANES):
            out[i * LANES + l] = 0.0


@helper
def _tr_dexpinv(coeffs, omega, h, out, fl, lw):
    _tr_gen(h, omega, out)


@helper
def _tr_dexpinv_d(coeffs, omega, domega, h, out, fl, lw):
    _tr_gen_jvp(h, omega, omega, out)


@helper
def _tr_dexp(omega, v, out, fl, lw):
    _tr_gen(v, omega, out)


# --- affine maps f_k(y) = L_k y + c_k (srkmk.AffineMaps.params) -----------------------------------

@helper
def _affine(k, y, params, out, with_c):
    # (L_k y)_i (+ c_ki) over the nonzeros of row i, summed left to right from 0.0 as
    # srkmk.AffineMaps does, in as few passes over the lane as the row has nonzeros: the first
    # starts the sum, the last adds c. (Without c it adds 0.0, which changes no bit: a sum begun
    # at +0.0 is never −0.0.)
    indptr, cols, values, c = params
    for i in range(out.shape[0] // LANES):
        row = k * c.shape[1] + i
        first, last = indptr[row], indptr[row + 1] - 1
        ci = c[k, i] if with_c else 0.0
        if last < first:
            for l in range(LANES):
                out[i * LANES + l] = 0.0 + ci
            continue
        v, col = values[first], cols[first]
        if first == last:
            for l in range(LANES):
                out[i * LANES + l] = (0.0 + v * y[col * LANES + l]) + ci
            continue
        for l in range(LANES):
            out[i * LANES + l] = 0.0 + v * y[col * LANES + l]
        for n in range(first + 1, last):
            v, col = values[n], cols[n]
            for l in range(LANES):
                out[i * LANES + l] += v * y[col * LANES + l]
        v, col = values[last], cols[last]
        for l in range(LANES):
            out[i * LANES + l] = (out[i * LANES + l] + v * y[col * LANES + l]) + ci


@helper
def _affine_maps(k, y, params, out):
    _affine(k, y, params, out, _WITH_C)


@helper
def _affine_jvp(k, y, dy, params, out):
    _affine(k, dy, params, out, _WITHOUT_C)


@lru_cache(maxsize=None)
def row_maps(evaluate, jvp) -> tuple:
    """User row maps (:class:`srkmk.RowMaps`) as lane maps: each path of the lane is passed to the
    row function as a strided view of the lane (path l of a lane of n components is the view
    ``a[l::LANES]``), so the function reads and writes the lane in place, with the arithmetic it
    does on a row. One pair per pair of row functions: the kernel is compiled once for it."""
    @inline
    def maps(k, y, params, out):
        for l in range(LANES):
            evaluate(k, y[l::LANES], params, out[l::LANES])

    @inline
    def maps_jvp(k, y, dy, params, out):
        for l in range(LANES):
            jvp(k, y[l::LANES], dy[l::LANES], params, out[l::LANES])

    return maps, maps_jvp


# --- the coefficients of the two forms (srkmk.sde.LieAlgebraSDE and Eq. (1), on lanes) -------------
#
# ws the stage functions' scratch (W_YY, ..., W_TK); fl the lane's flag words; lw the lane scratch.

@helper
def _add_half(out, a):
    for i in range(out.shape[0] // LANES):
        for l in range(LANES):
            out[i * LANES + l] += 0.5 * a[i * LANES + l]


@helper
def _copy(out, a):
    for e in range(out.shape[0]):
        out[e] = a[e]


@helper
def _axpy(out, a, x):
    # out += a x, entry by entry (a a constant of the tableau)
    for e in range(out.shape[0]):
        out[e] += a * x[e]


@helper
def _axpy_lanes(out, x, scale):
    # out += x scale, scale (LANES,) one number per path
    for i in range(out.shape[0] // LANES):
        for l in range(LANES):
            out[i * LANES + l] += x[i * LANES + l] * scale[l]


@inline
def _lie_at_x(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
              y, X, aX, bX, ws, fl, lw):
    # at Ω = 0: drift f_0(y) + ½ Σ Df_k(y)[F_k(y)], diffusion f_k(y)
    dy, f, jv = ws[W_DY], ws[W_F], ws[W_JV]
    maps(np.int64(0), y, params, aX)
    for k in range(1, m + 1):
        maps(k, y, params, f)
        _copy(bX[k - 1], f)
        if ito:
            gen(f, y, dy)
            maps_jvp(k, y, dy, params, jv)
            _add_half(aX, jv)


@inline
def _lie_drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
               y, omega, out, ws, fl, lw):
    # dexp⁻¹_Ω(f_0(z) + ½ Σ Df_k(z)[λ_*(dexp_Ω g_k)(z)]) + ½ Σ ∂_Ω dexp⁻¹[g_k](f_k(z)), z = λ(Ω, y)
    yy, dy, f, g, v = ws[W_YY], ws[W_DY], ws[W_F], ws[W_G], ws[W_V]
    jv, acc, corr = ws[W_JV], ws[W_ACC], ws[W_CORR]
    act(omega, y, yy, fl, lw)
    maps(np.int64(0), yy, params, acc)
    if ito:
        for i in range(corr.shape[0] // LANES):
            for l in range(LANES):
                corr[i * LANES + l] = 0.0
        for k in range(1, m + 1):
            maps(k, yy, params, f)
            dexpinv(coeffs, omega, f, g, fl, lw)
            dexp(omega, g, v, fl, lw)
            gen(v, yy, dy)
            maps_jvp(k, yy, dy, params, jv)
            _add_half(acc, jv)
            dexpinv_d(coeffs, omega, g, f, v, fl, lw)
            for i in range(corr.shape[0] // LANES):
                for l in range(LANES):
                    corr[i * LANES + l] += v[i * LANES + l]
    dexpinv(coeffs, omega, acc, out, fl, lw)
    if ito:
        _add_half(out, corr)


@inline
def _lie_column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, k,
                y, omega, out, ws, fl, lw):
    # g_k(Ω) = dexp⁻¹_Ω(f_k(λ(Ω, y)))
    yy, f = ws[W_YY], ws[W_F]
    act(omega, y, yy, fl, lw)
    maps(k, yy, params, f)
    dexpinv(coeffs, omega, f, out, fl, lw)


@inline
def _lie_finish(act, y, new, yy, fl, lw):
    # Algorithm 3.1: y_{n+1} = λ(Ω_1, y_n)
    act(new, y, yy, fl, lw)
    _copy(y, yy)


@inline
def _ambient_drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                   y, z, out, ws, fl, lw):
    # F_0(z) + ½ Σ_k [λ_*(Df_k(z)[F_k(z)])(z) + D_z λ_*(f_k(z))(z)[F_k(z)]]
    f, jv, t1, t2, tk = ws[W_F], ws[W_JV], ws[W_T1], ws[W_T2], ws[W_TK]
    maps(np.int64(0), z, params, f)
    gen(f, z, out)
    for k in range(1, m + 1):
        maps(k, z, params, f)
        gen(f, z, tk)
        maps_jvp(k, z, tk, params, jv)
        gen(jv, z, t1)
        gen_jvp(f, z, tk, t2)
        for i in range(out.shape[0] // LANES):
            for l in range(LANES):
                out[i * LANES + l] += 0.5 * (t1[i * LANES + l] + t2[i * LANES + l])


@inline
def _ambient_column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, k,
                    y, z, out, ws, fl, lw):
    # F_k(z) = λ_*(f_k(z))(z)
    f = ws[W_F]
    maps(k, z, params, f)
    gen(f, z, out)


@inline
def _ambient_at_x(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                  y, X, aX, bX, ws, fl, lw):
    _copy(X, y)
    _ambient_drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                   y, y, aX, ws, fl, lw)
    for k in range(1, m + 1):
        _ambient_column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, k,
                        y, y, bX[k - 1], ws, fl, lw)


@inline
def _ambient_finish(act, y, new, yy, fl, lw):
    _copy(y, new)


# --- the block kernel -----------------------------------------------------------------------------

def _advance(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status, vectors, stages):
    """Advance the states Y (P, D) over the S steps of the increments, in place, LANES paths at a time.

    The template of every lane kernel. Thirteen names here are not globals of this module but
    free names, bound per kernel by :func:`lane_kernel` (:data:`TEMPLATE_NAMES`; the table of what
    each is bound to is in its docstring): the variant's stage functions (``at_x``, ``drift``,
    ``column``, ``finish``), the action (``act``, ``gen``, ``gen_jvp``), the algebra (``dexpinv``,
    ``dexpinv_d``, ``dexp``), the maps (``maps``, ``maps_jvp``, reading ``params``) and
    ``state_size``, the length D of a state where the action fixes it (0: ``Y.shape[1]``). The
    workspace slots are named at the top of the module. tableau = (A0, A1, B0, B1,
    α, β1, β2, β3, β4); plan (4, s) int: needs_a, needs_b, h0_is_x, h1_is_x. dW (P, S, m); I10
    (P, S, m) or empty; area (P, S, m, m) or empty (A = 0); ``general``: the general-noise form
    (double integrals) instead of the scalar form. traj (S, P, D) or empty; bad (P,) gets the first
    non-finite step or −1; status (P,) the flags. ``vectors`` and ``stages`` are the workspace of
    :func:`workspace`.
    """
    D = Y.shape[1] if state_size == 0 else state_size
    A0, A1, B0, B1, alpha, beta1, beta2, beta3, beta4 = tableau
    X, H, new, aX, y = vectors[V_X], vectors[V_H], vectors[V_NEW], vectors[V_AX], vectors[V_Y]
    ws = vectors[V_SCRATCH:]
    bX, a_vals, b_vals, I, weights, lanes = stages
    fl, first, src = lanes[L_FLAGS], lanes[L_FIRST], lanes[L_SOURCE]
    noise, i10, scale = lanes[L_NOISE], lanes[L_I10], lanes[L_SCALE]
    lw = lanes[L_SCRATCH:]
    P = Y.shape[0]
    S, m = dW.shape[1], dW.shape[2]
    s = alpha.shape[0]
    sqrt_h = math.sqrt(h)
    has_I10, has_area, save = I10.shape[0] > 0, area.shape[0] > 0, traj.shape[0] > 0
    X[:] = 0.0
    for p0 in range(0, P, LANES):
        valid = min(LANES, P - p0)
        for l in range(LANES):
            src[l] = p0 + min(l, valid - 1)  # the empty slots of a last lane repeat its first path
            fl[l] = 0
            first[l] = -1
        for i in range(D):
            for l in range(LANES):
                y[i * LANES + l] = Y[src[l], i]
        for n in range(S):
            # random variables of the step, per path
            for k in range(m):
                for l in range(LANES):
                    noise[k * LANES + l] = dW[src[l], n, k]
            if general:
                for k in range(m):
                    for j in range(m):
                        for l in range(LANES):
                            I[j, k, l] = 0.5 * noise[j * LANES + l] * noise[k * LANES + l]
                        if has_area:
                            for l in range(LANES):
                                I[j, k, l] += area[src[l], n, j, k]
                    for l in range(LANES):
                        I[k, k, l] -= 0.5 * h
                for i in range(s):
                    for k in range(m):
                        for l in range(LANES):
                            weights[i, k, l] = beta1[i] * noise[k * LANES + l] + beta2[i] * sqrt_h
            else:
                # β1 ΔW + β2 I_(1,1)/√h + β3 I_(1,0)/h + β4 I_(1,1,1)/h,
                # I_(1,1) = (ΔW² − h)/2, I_(1,1,1) = (ΔW³ − 3hΔW)/6
                for l in range(LANES):
                    i10[l] = I10[src[l], n, 0] / h if has_I10 else 0.0
                for i in range(s):
                    for l in range(LANES):
                        w = noise[l]
                        w2 = (w * w - h) / (2.0 * sqrt_h)
                        w4 = (w * w - 3.0 * h) * w / (6.0 * h)
                        weights[i, 0, l] = beta1[i] * w + beta2[i] * w2 + beta3[i] * i10[l] + beta4[i] * w4
            at_x(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                 y, X, aX, bX, ws, fl, lw)
            # stages H0_i (drift) and H1_i / H^(k)_i (diffusion), i = 1..s
            for i in range(s):
                if plan[0, i]:
                    if plan[2, i]:
                        _copy(a_vals[i], aX)
                    else:
                        _copy(H, X)
                        for j in range(i):
                            if A0[i, j] != 0.0:
                                _axpy(H, A0[i, j] * h, a_vals[j])
                            if B0[i, j] != 0.0:
                                for l in range(LANES):
                                    scale[l] = B0[i, j] * i10[l]
                                _axpy_lanes(H, b_vals[j, 0], scale)
                        drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito,
                              coeffs, m, y, H, a_vals[i], ws, fl, lw)
                if plan[1, i]:
                    if plan[3, i]:
                        for k in range(m):
                            _copy(b_vals[i, k], bX[k])
                        continue
                    for k in range(m if general else 1):
                        _copy(H, X)
                        for j in range(i):
                            if A1[i, j] != 0.0:
                                _axpy(H, A1[i, j] * h, a_vals[j])
                            if B1[i, j] != 0.0:
                                if general:  # Σ_l B1_ij b^l(H^(l)_j) I_(l,k)/√h
                                    for j2 in range(m):
                                        for l in range(LANES):
                                            scale[l] = B1[i, j] * I[j2, k, l] / sqrt_h
                                        _axpy_lanes(H, b_vals[j, j2], scale)
                                else:
                                    _axpy(H, B1[i, j] * sqrt_h, b_vals[j, 0])
                        column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito,
                               coeffs, k + 1, y, H, b_vals[i, k], ws, fl, lw)
            # X' = X + Σ α_i a(H0_i) h + Σ_i Σ_k w_ik b^k(H_i)
            _copy(new, X)
            for i in range(s):
                if alpha[i] != 0.0:
                    _axpy(new, alpha[i] * h, a_vals[i])
                weighted = beta1[i] != 0.0 or beta2[i] != 0.0 or (not general and (beta3[i] != 0.0
                                                                                  or beta4[i] != 0.0))
                if plan[1, i] and weighted:
                    for k in range(m if general else 1):
                        _axpy_lanes(new, b_vals[i, k], weights[i, k])
            finish(act, y, new, ws[W_YY], fl, lw)
            finite = True
            for i in range(D):
                for l in range(LANES):
                    finite &= math.isfinite(y[i * LANES + l])
            if not finite:
                # a path's first non-finite step (the solve then raises); its lane runs on
                for l in range(LANES):
                    if first[l] < 0:
                        for i in range(D):
                            if not math.isfinite(y[i * LANES + l]):
                                first[l] = n
            if save:
                for l in range(valid):
                    for i in range(D):
                        traj[n, p0 + l, i] = y[i * LANES + l]
        for l in range(valid):
            for i in range(D):
                Y[p0 + l, i] = y[i * LANES + l]
            status[p0 + l] = fl[l]
            bad[p0 + l] = first[l]


def workspace(srkmk: bool, d: int, D: int, m: int, s: int, matrix_size: int = 1) -> tuple:
    """The scratch arrays of :func:`_advance`, (vectors, stages); the kernels do not allocate.

    Lanes of n components are flat, (n LANES,) with entry (i, l) at i LANES + l, so that LLVM sees
    constant distances between rows. ``vectors`` and the lanes (``stages[-1]``) hold the slots named
    in "the workspace, by name" at the top of this module (V_*, W_*, L_*, S_*), with dim = d for the
    SRKMK form (``srkmk``), D for the ambient one, and ``matrix_size`` the n of the matrices of
    :mod:`srkmk._lanes_matrix` (1 for the other actions). ``stages`` = (b(X) (m, dim), a(H0_i)
    (s, dim), b^k(H_i) (s, m, dim), I per path (m, m), the weights per path (s, m), the lanes).
    """
    dim = d if srkmk else D
    f8, i8 = np.float64, np.int64
    lane, series, matrix = (LANES,), (max(6, d) * LANES,), (matrix_size * matrix_size * LANES,)
    vector_shapes = _slots([(V_X, 4, (dim * LANES,), f8), (V_Y, 1, (D * LANES,), f8)], V_SCRATCH)
    vector_shapes += _slots([(W_YY, 2, (D * LANES,), f8), (W_F, 6, (d * LANES,), f8), (W_T1, 3, (D * LANES,), f8)])
    stage_shapes = [((m, dim * LANES), f8), ((s, dim * LANES), f8), ((s, m, dim * LANES), f8),
                    ((m, m, LANES), f8), ((s, m, LANES), f8)]
    lane_shapes = _slots([(L_FLAGS, 3, lane, i8), (L_NOISE, 1, (m * LANES,), f8), (L_I10, 2, lane, f8)], L_SCRATCH)
    lane_shapes += _slots([(S_THETA2, 1, lane, f8), (S_COEFFICIENTS, S_COEFFICIENTS_END - S_COEFFICIENTS, lane, f8),
                           (S_SERIES_T, 2, series, f8), (S_MATRICES, N_MATRICES, matrix, f8),
                           (S_SQUARINGS, 1, lane, f8)])
    arrays = _aligned_zeros(vector_shapes + stage_shapes + lane_shapes)
    n_vectors, n_stages = len(vector_shapes), len(stage_shapes)
    vectors = tuple(arrays[:n_vectors])
    stages = tuple(arrays[n_vectors:n_vectors + n_stages]) + (tuple(arrays[n_vectors + n_stages:]),)
    return vectors, stages


def _slots(groups, end=None) -> list:
    """The (shape, dtype) of every slot of ``groups``, (first slot, count, shape, dtype) in slot order;
    checks that the groups cover the slots from 0 (to ``end``) without a gap."""
    shapes = []
    for first, count, shape, dtype in groups:
        assert first == len(shapes), "the named slots are consecutive"
        shapes += [(shape, dtype)] * count
    assert end is None or len(shapes) == end
    return shapes


def _aligned_zeros(shapes) -> list:
    """Zero arrays of the (shape, dtype) pairs, dtype np.float64 or np.int64, carved from one buffer
    so that each starts on a 64-byte cache line (numpy aligns small arrays to 16 bytes only). The
    lane loops then load and store whole AVX2 vectors that never straddle two cache lines (no bit
    depends on it). One allocation for the whole workspace, not one per array."""
    sizes = [prod(shape) for shape, _ in shapes]
    starts = list(accumulate((-(-n // 8) * 8 for n in sizes), initial=0))  # whole lines apart
    raw = np.zeros(starts[-1] + 8)
    base = (-raw.__array_interface__["data"][0] % 64) // 8
    words = {np.float64: raw, np.int64: raw.view(np.int64)}  # zero bits are 0 either way
    out = []
    for (shape, dtype), start, n in zip(shapes, starts, sizes):
        flat = words[dtype][base + start:base + start + n]
        out.append(flat if len(shape) == 1 else flat.reshape(shape))
    return out


# --- Kernels ----------------------------------------------------------------------------------------

#: The stage functions of each variant: the SRKMK step in the algebra (with the series or the
#: closed-form dexp⁻¹, which the operations hold), and the ambient SRI step.
_LIE = (_lie_at_x, _lie_drift, _lie_column, _lie_finish)
_AMBIENT = (_ambient_at_x, _ambient_drift, _ambient_column, _ambient_finish)
STAGES = {"series": _LIE, "closed": _LIE, "ambient": _AMBIENT}
_CACHED_NAMES: set[str] = set()

#: The free names of :func:`_advance`, which :func:`lane_kernel` binds per kernel (its docstring
#: says what each one is); ``tests/test_fused.py`` checks that these are all its free names.
TEMPLATE_NAMES = ("at_x", "drift", "column", "finish", "act", "gen", "gen_jvp", "dexpinv", "dexpinv_d", "dexp",
                  "maps", "maps_jvp", "state_size")


def lane_kernel(name: str, variant: str, operations: tuple, maps: tuple = (_affine_maps, _affine_jvp),
                state_size: int = 0, cache: bool = True):
    """The compiled lane kernel ``name``: :func:`_advance` with its free names bound.

    The template's free names (:data:`TEMPLATE_NAMES`) are bound here, and only here:

    ==============================================  ==============================================
    name                                            bound to
    ==============================================  ==============================================
    ``at_x``, ``drift``, ``column``, ``finish``     the stage functions of ``variant``
                                                    (:data:`STAGES`): the coefficients at X, the
                                                    drift a(H), the diffusion column b^k(H), and
                                                    the state after the step
    ``act``, ``gen``, ``gen_jvp``                   the action λ(Ω, y), its generator λ_*(v)(y)
                                                    and the generator's derivative in y
    ``dexpinv``, ``dexpinv_d``, ``dexp``            the algebra's dexp⁻¹ (series or closed form),
                                                    its derivative in Ω, and dexp
    ``maps``, ``maps_jvp``                          the maps f_k(y) and Df_k(y)[dy], reading
                                                    ``params`` (affine, or user row maps)
    ``state_size``                                  the length D of a state where the action fixes
                                                    it, a compile-time constant (0: ``Y.shape[1]``)
    ==============================================  ==============================================

    ``operations`` are the action's and algebra's six (act, gen, gen_jvp, dexpinv, dexpinv_d, dexp),
    as a :class:`LaneAction` holds them per variant; ``maps`` is (maps, maps_jvp). numba resolves
    the bound names at compile time, as it does module globals, and caches the kernel on disk under
    ``name`` (``cache=False``: compiled once per process, for user row maps without a fingerprint). One source for every
    kernel, not inlined into entry points written out per variant: numba's inlining copies every
    block of it with the whole scope, which slows every kernel's compile (numba issue 8989)."""
    if cache:  # numba's cache finds a kernel by its name: another kernel of the same name would be loaded
        if name in _CACHED_NAMES:
            raise RuntimeError(f"two cached lane kernels named {name!r}")
        _CACHED_NAMES.add(name)
    at_x, drift, column, finish = STAGES[variant]
    act, gen, gen_jvp, dexpinv, dexpinv_d, dexp = operations
    names = dict(at_x=at_x, drift=drift, column=column, finish=finish, act=act, gen=gen, gen_jvp=gen_jvp,
                 dexpinv=dexpinv, dexpinv_d=dexpinv_d, dexp=dexp, maps=maps[0], maps_jvp=maps[1],
                 state_size=state_size)
    kernel = types.FunctionType(_advance.__code__, {**_advance.__globals__, **names}, name)
    kernel.__qualname__, kernel.__doc__ = name, _advance.__doc__
    return jit(kernel, cache=cache, refcount=False)


_ROW_KERNELS: dict = {}  # the lane kernels of user row maps, by cache name or by (variant, operations, maps)


def row_kernel(variant: str, operations: tuple, maps: tuple, name: str | None = None):
    """The lane kernel for user row maps (:func:`row_maps`) on a built-in action.

    With ``name`` (:meth:`LaneAction.kernel` makes it from :attr:`srkmk.RowMaps.fingerprint`, the
    hash of what the user's functions compile to) the kernel is cached on disk under it, so a new
    process with the same functions loads it instead of compiling it; row functions with the same
    fingerprint share one kernel. Without it the kernel is compiled once per process and
    combination."""
    key = (variant, operations, maps) if name is None else name
    if key not in _ROW_KERNELS:
        _ROW_KERNELS[key] = lane_kernel(name or f"advance_rows_{variant}", variant, operations, maps,
                                        cache=name is not None)
    return _ROW_KERNELS[key]


# --- compiled actions -----------------------------------------------------------------------------

_LANE_ACTIONS: dict[str, LaneAction] = {}  # every LaneAction by name, for unpickling


@dataclass(frozen=True, eq=False, repr=False)
class LaneAction:
    """The compiled lane implementation of an action, :attr:`srkmk.Action.kernel`: all that the
    integrator needs to run it in lanes, in one record next to its operations.

    Parameters
    ----------
    name : str
        Names the record and its cached kernels, ``advance_{name}_{variant}``.
    description : str
        The algebra and the states it acts on, in words.
    operations : dict
        Per variant it compiles (``"series"``, ``"closed"`` and ``"ambient"``, :data:`STAGES`), the
        six lane operations bound into :func:`_advance` (act, gen, gen_jvp, dexpinv, dexpinv_d,
        dexp; :func:`lane_kernel`). A variant it lacks runs on the numpy path.
    fits : callable ``(algebra, state_shape) -> bool``
        Whether it implements an action of ``algebra`` on states of shape ``state_shape``.
    state_size : int
        The length of a state where the action fixes it (a compile-time constant, so LLVM unrolls
        the component loops); 0: read from the states.
    matrices : bool
        Whether its lane scratch holds :data:`N_MATRICES` n × n matrices, n the algebra's matrix size.

    Attributes
    ----------
    kernels : dict
        Per variant, its cached lane kernel for affine maps (compiled on first call); variants
        whose stages and operations are the same share one kernel.
    """

    name: str
    description: str
    operations: dict
    fits: Callable
    state_size: int = 0
    matrices: bool = False
    kernels: dict = field(init=False)

    def __post_init__(self):
        if self.name in _LANE_ACTIONS:
            raise RuntimeError(f"two compiled lane actions named {self.name!r}")
        kernels = {}
        for variant, operations in self.operations.items():
            same = [v for v in kernels if STAGES[v] is STAGES[variant] and self.operations[v] == operations]
            kernels[variant] = kernels[same[0]] if same else lane_kernel(
                f"advance_{self.name}_{variant}", variant, operations, state_size=self.state_size)
        object.__setattr__(self, "kernels", kernels)
        _LANE_ACTIONS[self.name] = self

    def __repr__(self) -> str:
        return f"LaneAction({self.name!r}: {self.description})"

    def __reduce__(self):
        # by name: its kernels and operations are compiled functions of this process
        return _lane_action, (self.name,)

    def kernel(self, variant: str, row_maps: tuple | None = None, fingerprint: str | None = None):
        """Its lane kernel of ``variant`` for affine maps, or for user ``row_maps`` (:func:`row_maps`),
        cached on disk when the row functions have a ``fingerprint`` (:func:`row_kernel`)."""
        if row_maps is None:
            return self.kernels[variant]
        name = None if fingerprint is None else f"advance_rows_{self.name}_{variant}_{fingerprint}"
        return row_kernel(variant, self.operations[variant], row_maps, name)

    def matrix_size(self, algebra) -> int:
        """The n of its scratch matrices for ``algebra`` (1 when it has none)."""
        return algebra.matrix_size if self.matrices else 1


def _lane_action(name: str) -> LaneAction:
    return _LANE_ACTIONS[name]


_SO3_SERIES = (_so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_series, _so3_dexpinv_d_series, _so3_dexp)
_SE3_SERIES = (_se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_series, _se3_dexpinv_d_series, _se3_dexp)
_TRANSLATION = (_tr_act, _tr_gen, _tr_gen_jvp, _tr_dexpinv, _tr_dexpinv_d, _tr_dexp)

# The ambient form reads the generators only, which the series variant holds. so(3) acts on R³ and
# on 3 × k matrices, whose size the states give; the dimension of se(3)* is a compile-time constant.
SO3_LEFT = LaneAction(
    "so3_left", "so(3) acting on (3,) or (3, k) by rotation",
    {"series": _SO3_SERIES, "ambient": _SO3_SERIES,
     "closed": (_so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_closed, _so3_dexpinv_d_closed, _so3_dexp)},
    fits=lambda algebra, shape: algebra is so3 and shape[0] == 3 and len(shape) <= 2)
SE3_DUAL = LaneAction(
    "se3_dual", "se(3) acting on (6,) = se(3)*",
    {"series": _SE3_SERIES, "ambient": _SE3_SERIES,
     "closed": (_se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_closed, _se3_dexpinv_d_closed, _se3_dexp)},
    fits=lambda algebra, shape: algebra is se3 and shape == (6,), state_size=6)
TRANSLATION = LaneAction(
    "translation", "R^n acting on (n,) by translation",
    {"series": _TRANSLATION, "closed": _TRANSLATION, "ambient": _TRANSLATION},  # dexp⁻¹ = id either way
    fits=lambda algebra, shape: algebra.name.startswith("R^") and shape == (algebra.dim,))
