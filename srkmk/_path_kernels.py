"""Compiled kernels over the paths of a chunk: Lévy areas, Chen aggregation, exact sums.

* :func:`mr_areas`, :func:`mr_areas_streams`: the Mrongowius–Rößler (2022) Lévy areas, a
  truncated Fourier series plus their tail approximation (see :mod:`srkmk.levy`), from given
  normals or from each path's own xoshiro256++ stream (:mod:`srkmk._random`).
* :func:`chen_coarsen`: increments, I_(k,0) and areas on a coarser grid by Chen's relation
  (see :meth:`srkmk.Increments.coarsen`).
* :func:`exact_accumulate`: per-column fixed-point buckets that make sums of doubles exact
  (see :class:`srkmk.Statistics`).

All in IEEE arithmetic, sums left to right, so results do not depend on the cache or process.
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import LANES
from ._jit import helper as _helper
from ._jit import jit as _jit
from . import _random as ziggurat
from ._random import next_uint64, normal_after


# --- Lévy areas (srkmk.levy) ------------------------------------------------------------------------
#
# Lanes of LANES paths (or rows), as in srkmk._lanes: a lane of n numbers is a flat array (n LANES,),
# entry (i, l) at i LANES + l, so that the loops over a lane vectorise. Each path's arithmetic, and
# the order in which it draws from its stream, are those of a path alone: the results do not
# depend on the lanes.


@_helper
def _lane_areas(xi, normals, n, valid, inverse, tail, scale, acc, out):
    """One step's Mrongowius–Rößler areas for the first ``valid`` paths of a lane: xi (m LANES,)
    = ΔW/√h, normals (K LANES,), K = 2mn + m + m(m−1)/2, laid out as ζ (m × n), η (m × n), Ψ (m),
    G (pairs k < l); ``inverse`` = (1/r)_{r=1..n}; writes A into out (valid, m, m)."""
    m = xi.shape[0] // LANES
    root2 = math.sqrt(2.0)
    g = 2 * m * n + m  # index of G_01
    for k in range(m):
        for p in range(valid):
            out[p, k, k] = 0.0
        for l in range(k + 1, m):
            # Σ_r [ζ_kr (η_lr + √2 ξ_l) − ζ_lr (η_kr + √2 ξ_k)] / r
            for p in range(valid):
                acc[p] = 0.0
            for r in range(n):
                zk, zl = (k * n + r) * LANES, (l * n + r) * LANES
                ek, el = (m * n + k * n + r) * LANES, (m * n + l * n + r) * LANES
                for p in range(valid):
                    acc[p] += (normals[zk + p] * (normals[el + p] + root2 * xi[l * LANES + p])
                               - normals[zl + p] * (normals[ek + p] + root2 * xi[k * LANES + p])) * inverse[r]
            # tail: a_n (Ψ_k ξ_l − Ψ_l ξ_k + G_kl)
            psi_k, psi_l = (2 * m * n + k) * LANES, (2 * m * n + l) * LANES
            for p in range(valid):
                acc[p] += tail * (normals[psi_k + p] * xi[l * LANES + p] - normals[psi_l + p] * xi[k * LANES + p]
                                  + normals[g * LANES + p])
                out[p, k, l] = scale * acc[p]
                out[p, l, k] = -scale * acc[p]
            g += 1


@_jit
def mr_areas(xi, normals, n, h, tail):
    """Areas per row from given normals: xi (S, m), normals (S, 2mn + m + m(m−1)/2) -> (S, m, m).
    ``tail`` = a_n = √(2 ψ'(n + 1)); see :func:`srkmk.levy.mr_areas`."""
    S, m, K = xi.shape[0], xi.shape[1], normals.shape[1]
    out = np.empty((S, m, m))
    inverse = 1.0 / np.arange(1.0, n + 1.0)
    xi_lane, normals_lane, acc = np.empty(m * LANES), np.empty(K * LANES), np.empty(LANES)
    for s0 in range(0, S, LANES):
        valid = min(LANES, S - s0)
        for p in range(valid):
            for k in range(m):
                xi_lane[k * LANES + p] = xi[s0 + p, k]
            for j in range(K):
                normals_lane[j * LANES + p] = normals[s0 + p, j]
        _lane_areas(xi_lane, normals_lane, n, valid, inverse, tail, h / (2.0 * math.pi), acc, out[s0:s0 + valid])
    return out


@_jit
def mr_areas_streams(states, dW, h, n, tail, out):
    """Areas of dW (P, S, m) into out (P, S, m, m), drawing each path's normals step by step
    from its xoshiro256++ stream (row p of ``states``, advanced in place).

    A lane's paths draw their j-th normal together: the first ziggurat test on every path,
    branch-free, then the rare paths that failed it finish on their own (``normal_after``)."""
    P, S, m = dW.shape
    K = 2 * m * n + m + m * (m - 1) // 2
    normals, xi, acc = np.empty(K * LANES), np.empty(m * LANES), np.empty(LANES)
    s0, s1, s2, s3 = np.empty(LANES, np.uint64), np.empty(LANES, np.uint64), np.empty(LANES, np.uint64), np.empty(LANES, np.uint64)
    first, top52 = np.empty(LANES, dtype=np.uint64), np.empty(LANES, dtype=np.uint64)
    top52_plus_2p52 = top52.view(np.float64)
    accepted = np.empty(LANES, dtype=np.bool_)
    inverse = 1.0 / np.arange(1.0, n + 1.0)
    root_h = math.sqrt(h)
    for p0 in range(0, P, LANES):
        valid = min(LANES, P - p0)
        for p in range(valid):
            s0[p], s1[p], s2[p], s3[p] = states[p0 + p, 0], states[p0 + p, 1], states[p0 + p, 2], states[p0 + p, 3]
        for s in range(S):
            for k in range(m):
                for p in range(valid):
                    xi[k * LANES + p] = dW[p0 + p, s, k] / root_h
            for j in range(K):
                for p in range(valid):
                    first[p], s0[p], s1[p], s2[p], s3[p] = next_uint64(s0[p], s1[p], s2[p], s3[p])
                    top52[p] = (first[p] >> np.uint64(12)) | ziggurat.EXPONENT_52
                rejected = False
                for p in range(valid):  # accept_at_once, with the uniform's 53 bits made a double exactly
                    u = first[p]
                    i = np.int64(u & np.uint64(127))
                    last_bit = 1.0 if (u >> np.uint64(11)) & np.uint64(1) else 0.0
                    U = (2.0 * (top52_plus_2p52[p] - 4503599627370496.0) + last_bit) * ziggurat.UNIT
                    x = U * ziggurat.X[i]
                    normals[j * LANES + p] = -x if (u >> np.uint64(7)) & np.uint64(1) else x
                    accepted[p] = U < ziggurat.K[i]
                    rejected |= not accepted[p]
                if rejected:
                    for p in range(valid):
                        if not accepted[p]:
                            normals[j * LANES + p], s0[p], s1[p], s2[p], s3[p] = normal_after(
                                first[p], s0[p], s1[p], s2[p], s3[p])
            _lane_areas(xi, normals, n, valid, inverse, tail, h / (2.0 * math.pi), acc, out[p0:p0 + valid, s])
        for p in range(valid):
            states[p0 + p, 0], states[p0 + p, 1], states[p0 + p, 2], states[p0 + p, 3] = s0[p], s1[p], s2[p], s3[p]
    return out


# --- Chen aggregation (srkmk.brownian) ------------------------------------------------------------

@_jit
def chen_coarsen(dW, I10, area, h, factor, dW_out, I10_out, area_out):
    """Increments (P, S, m) and, when given (non-empty), I_(k,0) and areas (P, S, m, m) on the
    grid ``factor`` times coarser, into the ``*_out`` arrays (Chen's relation, see
    :meth:`srkmk.Increments.coarsen`). Every sum runs left to right in IEEE arithmetic."""
    P, S, m = dW.shape
    with_I10, with_area = I10.shape[0] > 0, area.shape[0] > 0
    prefix = np.empty(m)
    before = np.empty(m)
    for p in range(P):
        for J in range(S // factor):
            first = J * factor
            for k in range(m):
                total, i10, lagged = 0.0, 0.0, 0.0
                for j in range(factor):
                    x = dW[p, first + j, k]
                    total += x
                    if with_I10:
                        i10 += I10[p, first + j, k]
                        lagged += x * (h * float(factor - 1 - j))
                dW_out[p, J, k] = total
                if with_I10:
                    I10_out[p, J, k] = i10 + lagged
            if with_area:
                for k in range(m):
                    prefix[k] = 0.0
                    for l in range(m):
                        area_out[p, J, k, l] = 0.0
                for j in range(factor):
                    i = first + j
                    for k in range(m):
                        prefix[k] += dW[p, i, k]
                        before[k] = prefix[k] - dW[p, i, k]  # ΔW of the group's steps before j
                    for k in range(m):
                        for l in range(m):
                            chen = before[k] * dW[p, i, l] - before[l] * dW[p, i, k]
                            area_out[p, J, k, l] += area[p, i, k, l] + 0.5 * chen
    return dW_out


# --- exact sums (srkmk.ensemble) -----------------------------------------------------------------

@_jit
def exact_accumulate(x, high, low):
    """Add every x[p, c] exactly into the fixed-point buckets of column c: x = M 2^(e − 1127)
    with |M| < 2^53 goes to bucket e, split into 27-bit halves (high[c, e] += M // 2^27,
    low[c, e] += M mod 2^27) so that int64 buckets take 2^36 values without overflow."""
    P, C = x.shape
    for p in range(P):
        for c in range(C):
            v = x[p, c]
            if v != 0.0:
                mantissa, exponent = math.frexp(v)
                M = np.int64(mantissa * 9007199254740992.0)  # 2^53: exact
                e = exponent - 53 + 1127
                high[c, e] += M // 134217728  # 2^27
                low[c, e] += M % 134217728
    return high
