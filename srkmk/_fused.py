"""Fused SRI steps over whole blocks of steps, compiled: the integrator's fast path.

One kernel call advances a chunk of paths through a block of steps: for each path and
step it runs the stages of the SRI tableau (read as data), evaluates the Lie-algebra SDE
with its Itô correction (or the ambient coefficients of Eq. (1)), and applies the action.
The arithmetic is that of :func:`srkmk.sri.sri_step` with
:class:`srkmk.sde.LieAlgebraSDE`, written per path on flat rows:

* an algebra element is a row of length d, a state a row of length D (C order);
* the action (``act``, ``gen``, ``gen_jvp``), the algebra (``dexpinv``, ``dexpinv_d``, ``dexp``)
  and the maps (``maps``, ``maps_jvp``) are row functions passed to :func:`_advance`, which
  numba specialises for each combination. The built-in combinations have cached entry points
  (:data:`ENTRY_POINTS`); user row maps go through :data:`ROW_KERNELS`, compiled per process.

Flags returned per path: :data:`OUTSIDE` (a truncated dexp⁻¹ series was evaluated at |ω| ≥ π),
:data:`SINGULAR` (a closed-form dexp⁻¹ at |ω| = 2πk); a non-finite state stops the path and
records the step in ``bad``.
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import inline, jit
from ._kernels import (KIND_DEXP, KIND_DEXPINV, ZERO3, get3, outside_radius, put3, rotate,
                       rotation_coefficients, se3_dual_act_row, se3_dual_generator_row, se3_psi_d1_row,
                       se3_psi_row, series, series_derivative, so3_psi_d1_row, so3_psi_row, cross3)

OUTSIDE, SINGULAR = 1, 2


# --- so(3) acting on (3, k) matrices (k = 1: vectors in R³), state y[i k + j] = Y[i, j] ---------

# The dimensions of so(3) and of se(3) = se(3)*, passed to the block kernel as compile-time
# constants: with constant trip counts LLVM unrolls the component loops of the stages (gSRK1.5
# on the AUV: 15% faster than with the trip count read from the arrays).
_SO3, _SE3 = 3, 6

@inline
def _so3_act(omega, y0, out):
    w = get3(omega, 0)
    sinc, b = rotation_coefficients(w)
    k = y0.shape[0] // 3
    for j in range(k):
        r = rotate(sinc, b, w, (y0[j], y0[k + j], y0[2 * k + j]))
        out[j], out[k + j], out[2 * k + j] = r[0], r[1], r[2]


@inline
def _so3_gen(v, y, out):
    # λ_*(v)(Y) = v̂ Y, column by column v × Y e_j
    w = get3(v, 0)
    k = y.shape[0] // 3
    for j in range(k):
        r = cross3(w, (y[j], y[k + j], y[2 * k + j]))
        out[j], out[k + j], out[2 * k + j] = r[0], r[1], r[2]


@inline
def _so3_gen_jvp(v, y, dy, out):
    _so3_gen(v, dy, out)


@inline
def _so3_dexpinv_series(coeffs, omega, h, out):
    w = get3(omega, 0)
    put3(out, 0, series(coeffs, w, ZERO3, get3(h, 0), ZERO3)[0])
    return OUTSIDE if outside_radius(w) else 0


@inline
def _so3_dexpinv_d_series(coeffs, omega, domega, h, out):
    w = get3(omega, 0)
    put3(out, 0, series_derivative(coeffs, w, ZERO3, get3(domega, 0), ZERO3, get3(h, 0), ZERO3)[0])
    return OUTSIDE if outside_radius(w) else 0


@inline
def _so3_dexpinv_closed(coeffs, omega, h, out):
    value, bad = so3_psi_row(KIND_DEXPINV, get3(omega, 0), get3(h, 0))
    put3(out, 0, value)
    return SINGULAR if bad else 0


@inline
def _so3_dexpinv_d_closed(coeffs, omega, domega, h, out):
    value, bad = so3_psi_d1_row(KIND_DEXPINV, get3(omega, 0), get3(domega, 0), get3(h, 0))
    put3(out, 0, value)
    return SINGULAR if bad else 0


@inline
def _so3_dexp(omega, v, out):
    put3(out, 0, so3_psi_row(KIND_DEXP, get3(omega, 0), get3(v, 0))[0])


# --- se(3) acting on se(3)* = R⁶, y = (π, p) -------------------------------------------------

@inline
def _se3_act(omega, y0, out):
    pi, p = se3_dual_act_row(get3(omega, 0), get3(omega, 3), get3(y0, 0), get3(y0, 3))
    put3(out, 0, pi)
    put3(out, 3, p)


@inline
def _se3_gen(v, y, out):
    pi, p = se3_dual_generator_row(get3(v, 0), get3(v, 3), get3(y, 0), get3(y, 3))
    put3(out, 0, pi)
    put3(out, 3, p)


@inline
def _se3_gen_jvp(v, y, dy, out):
    _se3_gen(v, dy, out)  # the generator is linear in y


@inline
def _se3_dexpinv_series(coeffs, omega, h, out):
    w = get3(omega, 0)
    first, second = series(coeffs, w, get3(omega, 3), get3(h, 0), get3(h, 3))
    put3(out, 0, first)
    put3(out, 3, second)
    return OUTSIDE if outside_radius(w) else 0


@inline
def _se3_dexpinv_d_series(coeffs, omega, domega, h, out):
    w = get3(omega, 0)
    first, second = series_derivative(coeffs, w, get3(omega, 3), get3(domega, 0), get3(domega, 3),
                                      get3(h, 0), get3(h, 3))
    put3(out, 0, first)
    put3(out, 3, second)
    return OUTSIDE if outside_radius(w) else 0


@inline
def _se3_dexpinv_closed(coeffs, omega, h, out):
    first, second, bad = se3_psi_row(KIND_DEXPINV, get3(omega, 0), get3(omega, 3), get3(h, 0), get3(h, 3))
    put3(out, 0, first)
    put3(out, 3, second)
    return SINGULAR if bad else 0


@inline
def _se3_dexpinv_d_closed(coeffs, omega, domega, h, out):
    first, second, bad = se3_psi_d1_row(KIND_DEXPINV, get3(omega, 0), get3(omega, 3), get3(domega, 0),
                                        get3(domega, 3), get3(h, 0), get3(h, 3))
    put3(out, 0, first)
    put3(out, 3, second)
    return SINGULAR if bad else 0


@inline
def _se3_dexp(omega, v, out):
    first, second, _ = se3_psi_row(KIND_DEXP, get3(omega, 0), get3(omega, 3), get3(v, 0), get3(v, 3))
    put3(out, 0, first)
    put3(out, 3, second)


# --- Rⁿ acted on by translation: dexp = dexp⁻¹ = id ---------------------------------------------

@inline
def _tr_act(omega, y0, out):
    for i in range(out.shape[0]):
        out[i] = y0[i] + omega[i]


@inline
def _tr_gen(v, y, out):
    for i in range(out.shape[0]):
        out[i] = v[i]


@inline
def _tr_gen_jvp(v, y, dy, out):
    for i in range(out.shape[0]):
        out[i] = 0.0


@inline
def _tr_dexpinv(coeffs, omega, h, out):
    for i in range(out.shape[0]):
        out[i] = h[i]
    return 0


@inline
def _tr_dexpinv_d(coeffs, omega, domega, h, out):
    for i in range(out.shape[0]):
        out[i] = 0.0
    return 0


@inline
def _tr_dexp(omega, v, out):
    for i in range(out.shape[0]):
        out[i] = v[i]


# --- Affine maps f_k(y) = L_k y + c_k (srkmk.AffineMaps.params) ----------------------------------

@inline
def _affine_row(k, i, y, params):
    # (L_k y)_i over the nonzeros of row i, left to right (as AffineMaps does in numpy)
    indptr, cols, values = params[0], params[1], params[2]
    row = k * params[3].shape[1] + i
    acc = 0.0
    for n in range(indptr[row], indptr[row + 1]):
        acc += values[n] * y[cols[n]]
    return acc


@inline
def _affine_maps(k, y, params, out):
    c = params[3]
    for i in range(out.shape[0]):
        out[i] = _affine_row(k, i, y, params) + c[k, i]


@inline
def _affine_jvp(k, y, dy, params, out):
    for i in range(out.shape[0]):
        out[i] = _affine_row(k, i, dy, params)


# --- The coefficients of the two forms ------------------------------------------------------------
#
# Each form supplies four evaluators with one signature: the coefficients at X (``at_x``), the
# drift at a stage point (``drift``), the k-th diffusion column at a stage point (``column``)
# and the new state from the step's result (``finish``). ``ops`` are the action, algebra and
# map functions; ``ws`` the scratch vectors (yy, dy, f, g, v, jv, acc, corr, t1, t2, tk).

@inline
def _lie_at_x(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
              y, X, aX, bX, ws):
    # at Ω = 0: drift f_0(y) + ½ Σ Df_k(y)[F_k(y)], diffusion f_k(y)
    yy, dy, f, g, v, jv, acc, corr, t1, t2, tk = ws
    maps(0, y, params, aX)
    for k in range(1, m + 1):
        maps(k, y, params, f)
        for i in range(f.shape[0]):
            bX[k - 1, i] = f[i]
        if ito:
            gen(f, y, dy)
            maps_jvp(k, y, dy, params, jv)
            for i in range(aX.shape[0]):
                aX[i] += 0.5 * jv[i]
    return 0


@inline
def _lie_drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
               y, omega, out, ws):
    # dexp⁻¹_Ω(f_0(z) + ½ Σ Df_k(z)[λ_*(dexp_Ω g_k)(z)]) + ½ Σ ∂_Ω dexp⁻¹[g_k](f_k(z)), z = λ(Ω, y)
    yy, dy, f, g, v, jv, acc, corr, t1, t2, tk = ws
    act(omega, y, yy)
    maps(0, yy, params, acc)
    flag = 0
    if ito:
        for i in range(corr.shape[0]):
            corr[i] = 0.0
        for k in range(1, m + 1):
            maps(k, yy, params, f)
            flag |= dexpinv(coeffs, omega, f, g)
            dexp(omega, g, v)
            gen(v, yy, dy)
            maps_jvp(k, yy, dy, params, jv)
            for i in range(acc.shape[0]):
                acc[i] += 0.5 * jv[i]
            flag |= dexpinv_d(coeffs, omega, g, f, v)
            for i in range(corr.shape[0]):
                corr[i] += v[i]
    flag |= dexpinv(coeffs, omega, acc, out)
    if ito:
        for i in range(out.shape[0]):
            out[i] += 0.5 * corr[i]
    return flag


@inline
def _lie_column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, k,
                y, omega, out, ws):
    # g_k(Ω) = dexp⁻¹_Ω(f_k(λ(Ω, y)))
    yy, dy, f, g, v, jv, acc, corr, t1, t2, tk = ws
    act(omega, y, yy)
    maps(k, yy, params, f)
    return dexpinv(coeffs, omega, f, out)


@inline
def _lie_finish(act, y, new, yy):
    # Algorithm 3.1: y_{n+1} = λ(Ω_1, y_n)
    act(new, y, yy)
    for i in range(y.shape[0]):
        y[i] = yy[i]


@inline
def _ambient_drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                   y, z, out, ws):
    # F_0(z) + ½ Σ_k [λ_*(Df_k(z)[F_k(z)])(z) + D_z λ_*(f_k(z))(z)[F_k(z)]]
    yy, dy, f, g, v, jv, acc, corr, t1, t2, tk = ws
    maps(0, z, params, f)
    gen(f, z, out)
    for k in range(1, m + 1):
        maps(k, z, params, f)
        gen(f, z, tk)
        maps_jvp(k, z, tk, params, jv)
        gen(jv, z, t1)
        gen_jvp(f, z, tk, t2)
        for i in range(out.shape[0]):
            out[i] += 0.5 * (t1[i] + t2[i])
    return 0


@inline
def _ambient_column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, k,
                    y, z, out, ws):
    # F_k(z) = λ_*(f_k(z))(z)
    f = ws[2]
    maps(k, z, params, f)
    gen(f, z, out)
    return 0


@inline
def _ambient_at_x(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                  y, X, aX, bX, ws):
    tk = ws[10]
    for i in range(y.shape[0]):
        X[i] = y[i]
    _ambient_drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                   y, y, aX, ws)
    for k in range(1, m + 1):
        _ambient_column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, k,
                        y, y, tk, ws)
        for i in range(y.shape[0]):
            bX[k - 1, i] = tk[i]
    return 0


@inline
def _ambient_finish(act, y, new, yy):
    for i in range(y.shape[0]):
        y[i] = new[i]


# --- The block kernel -----------------------------------------------------------------------------

@inline
def _advance(at_x, drift, column, finish, act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params,
             ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status, vectors, stages, dim, D):
    """Advance the states Y (P, D) over the S steps of the increments, in place.

    tableau = (A0, A1, B0, B1, α, β1, β2, β3, β4); plan (4, s) int: needs_a, needs_b,
    h0_is_x, h1_is_x. dW (P, S, m); I10 (P, S, m) or empty; area (P, S, m, m) or empty
    (A = 0); ``general``: the general-noise form (double integrals) instead of the scalar
    form. ``dim`` and ``D`` are the lengths of an algebra (or ambient) row and of a state
    row, constants where the entry point knows them. traj (S, P, D) or empty; bad (P,) gets
    the first non-finite step or −1; status (P,) the flags. ``vectors`` and ``stages`` are
    the workspace (:func:`workspace`).
    """
    A0, A1, B0, B1, alpha, beta1, beta2, beta3, beta4 = tableau
    X, H, new, aX, y = vectors[0], vectors[1], vectors[2], vectors[3], vectors[4]
    ws = vectors[5:]
    bX, a_vals, b_vals, I, weights = stages
    P = Y.shape[0]
    S, m = dW.shape[1], dW.shape[2]
    s = alpha.shape[0]
    sqrt_h = math.sqrt(h)
    has_I10, has_area, save = I10.shape[0] > 0, area.shape[0] > 0, traj.shape[0] > 0
    for c in range(dim):
        X[c] = 0.0
    for p in range(P):
        for i in range(D):
            y[i] = Y[p, i]
        flag = 0
        bad[p] = -1
        for n in range(S):
            # random variables of the step
            i10 = 0.0
            if general:
                for k in range(m):
                    for l in range(m):
                        I[l, k] = 0.5 * dW[p, n, l] * dW[p, n, k] + (area[p, n, l, k] if has_area else 0.0)
                    I[k, k] -= 0.5 * h
                for i in range(s):
                    for k in range(m):
                        weights[i, k] = beta1[i] * dW[p, n, k] + beta2[i] * sqrt_h
            else:
                # β1 ΔW + β2 I_(1,1)/√h + β3 I_(1,0)/h + β4 I_(1,1,1)/h,
                # I_(1,1) = (ΔW² − h)/2, I_(1,1,1) = (ΔW³ − 3hΔW)/6
                w = dW[p, n, 0]
                i10 = I10[p, n, 0] / h if has_I10 else 0.0
                w2 = (w * w - h) / (2.0 * sqrt_h)
                w4 = (w * w - 3.0 * h) * w / (6.0 * h)
                for i in range(s):
                    weights[i, 0] = beta1[i] * w + beta2[i] * w2 + beta3[i] * i10 + beta4[i] * w4
            flag |= at_x(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, m,
                         y, X, aX, bX, ws)
            # stages H0_i (drift) and H1_i / H^(k)_i (diffusion), i = 1..s
            for i in range(s):
                if plan[0, i]:
                    if plan[2, i]:
                        for c in range(dim):
                            a_vals[i, c] = aX[c]
                    else:
                        for c in range(dim):
                            H[c] = X[c]
                        for j in range(i):
                            if A0[i, j] != 0.0:
                                for c in range(dim):
                                    H[c] += (A0[i, j] * h) * a_vals[j, c]
                            if B0[i, j] != 0.0:
                                for c in range(dim):
                                    H[c] += b_vals[j, 0, c] * (B0[i, j] * i10)
                        flag |= drift(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito,
                                      coeffs, m, y, H, new, ws)
                        for c in range(dim):
                            a_vals[i, c] = new[c]
                if plan[1, i]:
                    if plan[3, i]:
                        for k in range(m):
                            for c in range(dim):
                                b_vals[i, k, c] = bX[k, c]
                        continue
                    for k in range(m if general else 1):
                        for c in range(dim):
                            H[c] = X[c]
                        for j in range(i):
                            if A1[i, j] != 0.0:
                                for c in range(dim):
                                    H[c] += (A1[i, j] * h) * a_vals[j, c]
                            if B1[i, j] != 0.0:
                                if general:  # Σ_l B1_ij b^l(H^(l)_j) I_(l,k)/√h
                                    for l in range(m):
                                        scale = B1[i, j] * I[l, k] / sqrt_h
                                        for c in range(dim):
                                            H[c] += b_vals[j, l, c] * scale
                                else:
                                    for c in range(dim):
                                        H[c] += b_vals[j, 0, c] * (B1[i, j] * sqrt_h)
                        flag |= column(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito,
                                       coeffs, k + 1, y, H, new, ws)
                        for c in range(dim):
                            b_vals[i, k, c] = new[c]
            # X' = X + Σ α_i a(H0_i) h + Σ_i Σ_k w_ik b^k(H_i)
            for c in range(dim):
                new[c] = X[c]
            for i in range(s):
                if alpha[i] != 0.0:
                    for c in range(dim):
                        new[c] += (alpha[i] * h) * a_vals[i, c]
                if plan[1, i]:
                    for k in range(m if general else 1):
                        if weights[i, k] != 0.0:
                            for c in range(dim):
                                new[c] += b_vals[i, k, c] * weights[i, k]
            finish(act, y, new, ws[0])
            finite = True
            for i in range(D):
                finite &= math.isfinite(y[i])
            if not finite:
                bad[p] = n
                break
            if save:
                for i in range(D):
                    traj[n, p, i] = y[i]
        for i in range(D):
            Y[p, i] = y[i]
        status[p] = flag


def workspace(srkmk: bool, d: int, D: int, m: int, s: int) -> tuple:
    """The scratch arrays of :func:`_advance` (the kernels run without allocating)."""
    dim = d if srkmk else D
    vectors = tuple(np.zeros(n) for n in (dim,) * 4 + (D,) * 3 + (d,) * 6 + (D,) * 3)
    stages = (np.zeros((m, dim)), np.zeros((s, dim)), np.zeros((s, m, dim)), np.zeros((m, m)), np.zeros((s, m)))
    return vectors, stages


# --- Entry points ----------------------------------------------------------------------------------
#
# Per built-in action with affine maps: the SRKMK form with the series or the closed-form dexp⁻¹,
# and the ambient form (which uses no dexp⁻¹), each compiled and cached on first use. Compiling
# only the variant a solve needs keeps the first solve short. They are written out rather than
# made by a factory because numba's disk cache finds a kernel by its function's name and place
# in the source, so each cached variant must be a function of its own.

@jit(refcount=False)
def advance_so3_series(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                       vectors, stages):
    _advance(_lie_at_x, _lie_drift, _lie_column, _lie_finish,
             _so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_series, _so3_dexpinv_d_series, _so3_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, _SO3, Y.shape[1])


@jit(refcount=False)
def advance_so3_closed(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                       vectors, stages):
    _advance(_lie_at_x, _lie_drift, _lie_column, _lie_finish,
             _so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_closed, _so3_dexpinv_d_closed, _so3_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, _SO3, Y.shape[1])


@jit(refcount=False)
def advance_so3_ambient(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                        vectors, stages):
    _advance(_ambient_at_x, _ambient_drift, _ambient_column, _ambient_finish,
             _so3_act, _so3_gen, _so3_gen_jvp, _so3_dexp, _so3_dexp, _so3_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, vectors[0].shape[0], Y.shape[1])


@jit(refcount=False)
def advance_se3_series(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                       vectors, stages):
    _advance(_lie_at_x, _lie_drift, _lie_column, _lie_finish,
             _se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_series, _se3_dexpinv_d_series, _se3_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, _SE3, _SE3)


@jit(refcount=False)
def advance_se3_closed(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                       vectors, stages):
    _advance(_lie_at_x, _lie_drift, _lie_column, _lie_finish,
             _se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_closed, _se3_dexpinv_d_closed, _se3_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, _SE3, _SE3)


@jit(refcount=False)
def advance_se3_ambient(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                        vectors, stages):
    _advance(_ambient_at_x, _ambient_drift, _ambient_column, _ambient_finish,
             _se3_act, _se3_gen, _se3_gen_jvp, _se3_dexp, _se3_dexp, _se3_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, _SE3, _SE3)


@jit(refcount=False)
def advance_translation_series(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                               vectors, stages):
    _advance(_lie_at_x, _lie_drift, _lie_column, _lie_finish,
             _tr_act, _tr_gen, _tr_gen_jvp, _tr_dexpinv, _tr_dexpinv_d, _tr_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, vectors[0].shape[0], Y.shape[1])


@jit(refcount=False)
def advance_translation_ambient(params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad, status,
                                vectors, stages):
    _advance(_ambient_at_x, _ambient_drift, _ambient_column, _ambient_finish,
             _tr_act, _tr_gen, _tr_gen_jvp, _tr_dexp, _tr_dexp, _tr_dexp,
             _affine_maps, _affine_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj,
             bad, status, vectors, stages, vectors[0].shape[0], Y.shape[1])


#: Cached kernels for the built-in actions with affine maps: (action, variant) -> kernel.
ENTRY_POINTS = {
    ("so3_left", "series"): advance_so3_series,
    ("so3_left", "closed"): advance_so3_closed,
    ("so3_left", "ambient"): advance_so3_ambient,
    ("se3_dual", "series"): advance_se3_series,
    ("se3_dual", "closed"): advance_se3_closed,
    ("se3_dual", "ambient"): advance_se3_ambient,
    ("translation", "series"): advance_translation_series,
    ("translation", "ambient"): advance_translation_ambient,
}
ENTRY_POINTS["translation", "closed"] = advance_translation_series  # dexp⁻¹ = id either way

#: The row functions of each built-in action and variant, for user row maps:
#: (act, gen, gen_jvp, dexpinv, dexpinv_d, dexp).
ACTION_OPS = {
    ("so3_left", "series"):
        (_so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_series, _so3_dexpinv_d_series, _so3_dexp),
    ("so3_left", "closed"):
        (_so3_act, _so3_gen, _so3_gen_jvp, _so3_dexpinv_closed, _so3_dexpinv_d_closed, _so3_dexp),
    ("se3_dual", "series"):
        (_se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_series, _se3_dexpinv_d_series, _se3_dexp),
    ("se3_dual", "closed"):
        (_se3_act, _se3_gen, _se3_gen_jvp, _se3_dexpinv_closed, _se3_dexpinv_d_closed, _se3_dexp),
    ("translation", "series"): (_tr_act, _tr_gen, _tr_gen_jvp, _tr_dexpinv, _tr_dexpinv_d, _tr_dexp),
}
ACTION_OPS["so3_left", "ambient"] = ACTION_OPS["so3_left", "series"]
ACTION_OPS["se3_dual", "ambient"] = ACTION_OPS["se3_dual", "series"]
ACTION_OPS["translation", "closed"] = ACTION_OPS["translation", "ambient"] = ACTION_OPS["translation", "series"]


@jit(cache=False, refcount=False)
def advance_rows_series(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs,
                        tableau, plan, h, Y, dW, I10, area, general, traj, bad, status, vectors, stages):
    """The SRKMK block kernel for user row maps (compiled once per process and combination)."""
    _advance(_lie_at_x, _lie_drift, _lie_column, _lie_finish, act, gen, gen_jvp, dexpinv, dexpinv_d, dexp,
             maps, maps_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general, traj, bad,
             status, vectors, stages, vectors[0].shape[0], Y.shape[1])


@jit(cache=False, refcount=False)
def advance_rows_ambient(act, gen, gen_jvp, dexpinv, dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs,
                         tableau, plan, h, Y, dW, I10, area, general, traj, bad, status, vectors, stages):
    """The ambient block kernel for user row maps."""
    _advance(_ambient_at_x, _ambient_drift, _ambient_column, _ambient_finish, act, gen, gen_jvp, dexpinv,
             dexpinv_d, dexp, maps, maps_jvp, params, ito, coeffs, tableau, plan, h, Y, dW, I10, area, general,
             traj, bad, status, vectors, stages, vectors[0].shape[0], Y.shape[1])


#: The kernels for user row maps, per variant (the closed form differs only in its ops).
ROW_KERNELS = {"series": advance_rows_series, "closed": advance_rows_series, "ambient": advance_rows_ambient}
