"""The fused SRI step across paths in SIMD lanes: the compiled fast path for built-in actions.

A chunk of P paths is cut into lanes of :data:`LANES` paths. Inside a lane every quantity is
held component-major, ``(components, LANES)`` with the path index innermost and contiguous, and
every loop of every stage ends in a loop over the lane with a branch-free body, which LLVM
compiles to packed AVX2 arithmetic. Each path's arithmetic is the same, operation for operation in
IEEE arithmetic, whatever its lane and its place in it, so results do not depend on the chunking.
One step, :func:`_advance`, compiled per action by :func:`lane_kernel`, runs the built-in actions
with affine maps (:data:`ENTRY_POINTS`, cached on disk) and with user row maps (:func:`row_kernel`
on :func:`row_maps`, compiled once per process); the matrix actions are in :mod:`srkmk._lanes_matrix`.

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
from functools import lru_cache
from itertools import accumulate
from math import prod  # by name: srkmk._flops swaps the module math for its counters

import numpy as np

from ._jit import helper, inline, inlined, jit
from ._kernels import (_B, _C, _C1, _SINC, FAST_X, KIND_DEXP, KIND_DEXPINV, ZERO3, _psi, _psi_d1, add3, bracket,
                       comb3, cross3, dot3, fast_coef, rotate, scale3, se3_dual_act, se3_dual_generator_row,
                       se3_psi_co, se3_psi_d1_co, singular, slow_coef)

# The composite row helpers of srkmk._kernels, inlined into the lane loops (their small callees,
# cross3 and the like, LLVM inlines itself).
_rotate, _bracket, _se3_dual_act = inlined(rotate), inlined(bracket), inlined(se3_dual_act)
_psi_in, _psi_d1_in, _se3_psi, _se3_psi_d1 = inlined(_psi), inlined(_psi_d1), inlined(se3_psi_co), inlined(se3_psi_d1_co)
_se3_generator = inlined(se3_dual_generator_row)

#: Paths per lane: four AVX2 vectors of doubles per component.
LANES = 64

#: Flags returned per path: a truncated dexp⁻¹ series was evaluated at |ω| ≥ π (OUTSIDE), a
#: closed-form dexp⁻¹ at |ω| = 2πk (SINGULAR).
OUTSIDE, SINGULAR = 1, 2

assert FAST_X < 1.0  # singular() needs θ² > 1, so only lanes on the exact path can be singular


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
    # Σ_k coeffs[k] ad_Ω^k(h), T_k = ad_Ω T_{k−1} (_kernels.series)
    T = lw[7]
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
    T, S = lw[7], lw[8]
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
    x, co = lw[0], lw[1:7]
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
    x, co = lw[0], lw[1:7]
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
    x, sinc, b = lw[0], lw[1], lw[2]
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
    x, sinc, b, c = lw[0], lw[1], lw[2], lw[3]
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
# ws = (yy, dy, f, g, v, jv, acc, corr, t1, t2, tk); fl the lane's flag words; lw the lane scratch.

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
    dy, f, jv = ws[1], ws[2], ws[5]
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
    yy, dy, f, g, v, jv, acc, corr = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6], ws[7]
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
    yy, f = ws[0], ws[2]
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
    f, jv, t1, t2, tk = ws[2], ws[5], ws[8], ws[9], ws[10]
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
    f = ws[2]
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

    The template of every lane kernel: :func:`lane_kernel` compiles a copy of it with its free
    names bound, the variant's stage functions (``at_x``, ``drift``, ``column``, ``finish``), the
    action (``act``, ``gen``, ``gen_jvp``), the algebra (``dexpinv``, ``dexpinv_d``, ``dexp``), the
    maps (``maps``, ``maps_jvp``, reading ``params``), all lane functions, and ``state_size``, the
    length D of a state where the action fixes it (0: ``Y.shape[1]``). tableau = (A0, A1, B0, B1,
    α, β1, β2, β3, β4); plan (4, s) int: needs_a, needs_b, h0_is_x, h1_is_x. dW (P, S, m); I10
    (P, S, m) or empty; area (P, S, m, m) or empty (A = 0); ``general``: the general-noise form
    (double integrals) instead of the scalar form. traj (S, P, D) or empty; bad (P,) gets the first
    non-finite step or −1; status (P,) the flags. ``vectors`` and ``stages`` are the workspace of
    :func:`workspace`, every vector there a lane and the lane scratch last in ``stages``.
    """
    D = Y.shape[1] if state_size == 0 else state_size
    A0, A1, B0, B1, alpha, beta1, beta2, beta3, beta4 = tableau
    X, H, new, aX, y = vectors[0], vectors[1], vectors[2], vectors[3], vectors[4]
    ws = vectors[5:]
    bX, a_vals, b_vals, I, weights, lanes = stages
    fl, first, src, noise, i10, scale = lanes[0], lanes[1], lanes[2], lanes[3], lanes[4], lanes[5]
    lw = lanes[6:]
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
            finish(act, y, new, ws[0], fl, lw)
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
    constant distances between rows. vectors: X, H, new, aX (dim); y, yy, dy (D); f, g, v, jv, acc,
    corr (d); t1, t2, tk (D). stages: b(X) (m, dim), a(H0_i) (s, dim), b^k(H_i) (s, m, dim), and
    per path I (m, m) and the weights (s, m), and the lane scratch: flags, first non-finite step,
    source path (int); ΔW (m); I_(1,0)/h, a stage scale, θ² and six coefficients (1); two algebra
    elements T, S of the series (max(6, d)); ten matrices ``matrix_size`` × ``matrix_size`` and the squarings
    of the matrix exponential (:mod:`srkmk._lanes_matrix`; ``matrix_size`` is 1 for the others).
    """
    dim = d if srkmk else D
    f8, i8 = np.float64, np.int64
    series, matrices = max(6, d) * LANES, matrix_size * matrix_size * LANES
    vector_shapes = [((n * LANES,), f8) for n in (dim,) * 4 + (D,) * 3 + (d,) * 6 + (D,) * 3]
    stage_shapes = [((m, dim * LANES), f8), ((s, dim * LANES), f8), ((s, m, dim * LANES), f8),
                    ((m, m, LANES), f8), ((s, m, LANES), f8)]
    lane_shapes = ([((LANES,), i8)] * 3 + [((m * LANES,), f8)] + [((LANES,), f8)] * 9
                   + [((series,), f8)] * 2 + [((matrices,), f8)] * 10 + [((LANES,), f8)])
    arrays = _aligned_zeros(vector_shapes + stage_shapes + lane_shapes)
    n_vectors, n_stages = len(vector_shapes), len(stage_shapes)
    vectors = tuple(arrays[:n_vectors])
    stages = tuple(arrays[n_vectors:n_vectors + n_stages]) + (tuple(arrays[n_vectors + n_stages:]),)
    return vectors, stages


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


def lane_kernel(name: str, variant: str, operations: tuple, maps: tuple = (_affine_maps, _affine_jvp),
                state_size: int = 0, cache: bool = True):
    """The compiled lane kernel ``name``: :func:`_advance` with its free names bound to the stage
    functions of ``variant`` (:data:`STAGES`), the six lane ``operations`` of an action (act,
    gen, gen_jvp, dexp⁻¹, its derivative, dexp), the lane ``maps`` (maps, maps_jvp) and
    ``state_size`` (0: read from the states). numba resolves the bound names at compile time, as
    it does module globals, and caches the kernel on disk under ``name`` (``cache=False`` for user
    row maps, compiled once per process). One source for every kernel, not inlined into entry points
    written out per variant: numba's inlining copies every block of it with the whole scope, which
    slows every kernel's compile (numba issue 8989)."""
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


#: The operations (act, gen, gen_jvp, dexp⁻¹, its derivative, dexp) of each built-in action of this
#: module and variant (the ambient form reads the generators only, which the series variant holds).
OPERATIONS = {
    ("so3_left", "series"): (_so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_series, _so3_dexpinv_d_series, _so3_dexp),
    ("so3_left", "closed"): (_so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_closed, _so3_dexpinv_d_closed, _so3_dexp),
    ("se3_dual", "series"): (_se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_series, _se3_dexpinv_d_series, _se3_dexp),
    ("se3_dual", "closed"): (_se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_closed, _se3_dexpinv_d_closed, _se3_dexp),
    ("translation", "series"): (_tr_act, _tr_gen, _tr_gen_jvp, _tr_dexpinv, _tr_dexpinv_d, _tr_dexp),
}
OPERATIONS["translation", "closed"] = OPERATIONS["translation", "series"]
for _action in ("so3_left", "se3_dual", "translation"):
    OPERATIONS[_action, "ambient"] = OPERATIONS[_action, "series"]

#: Cached lane kernels for the built-in actions with affine maps: (action, variant) -> kernel. The
#: dimension of se(3)* is a compile-time constant, so LLVM unrolls the component loops around the
#: lane loops; so(3) acts on R³ and on 3 × k matrices, whose size the states give.
ENTRY_POINTS = {
    (action, variant): lane_kernel(f"advance_{short}_{variant}", variant, OPERATIONS[action, variant], state_size=size)
    for action, short, size in (("so3_left", "so3", 0), ("se3_dual", "se3", 6), ("translation", "translation", 0))
    for variant in ("series", "closed", "ambient") if (action, variant) != ("translation", "closed")
}
ENTRY_POINTS["translation", "closed"] = ENTRY_POINTS["translation", "series"]  # dexp⁻¹ = id either way


@lru_cache(maxsize=None)
def row_kernel(variant: str, operations: tuple, maps: tuple):
    """The lane kernel for user row maps (:func:`row_maps`) on a built-in action, compiled once per
    process and combination."""
    return lane_kernel(f"advance_rows_{variant}", variant, operations, maps, cache=False)
