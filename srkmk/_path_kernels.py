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

from ._jit import helper as _helper
from ._jit import jit as _jit
from ._random import fill_normals


# --- Lévy areas (srkmk.levy) ------------------------------------------------------------------------

@_helper
def _mr_area_step(xi, normals, n, inverse, tail, scale, out):
    """One step's Mrongowius–Rößler areas: xi (m,) = ΔW/√h, normals (2mn + m + m(m−1)/2,)
    laid out as ζ (m × n), η (m × n), Ψ (m), G (pairs k < l), ``inverse`` = (1/r)_{r=1..n};
    writes A into out (m, m)."""
    m = xi.shape[0]
    root2 = math.sqrt(2.0)
    g = 2 * m * n + m  # index of G_01
    for k in range(m):
        out[k, k] = 0.0
        for l in range(k + 1, m):
            # Σ_r [ζ_kr (η_lr + √2 ξ_l) − ζ_lr (η_kr + √2 ξ_k)] / r
            acc = 0.0
            for r in range(n):
                zk, zl = normals[k * n + r], normals[l * n + r]
                ek, el = normals[m * n + k * n + r], normals[m * n + l * n + r]
                acc += (zk * (el + root2 * xi[l]) - zl * (ek + root2 * xi[k])) * inverse[r]
            # tail: a_n (Ψ_k ξ_l − Ψ_l ξ_k + G_kl)
            acc += tail * (normals[2 * m * n + k] * xi[l] - normals[2 * m * n + l] * xi[k] + normals[g])
            g += 1
            out[k, l] = scale * acc
            out[l, k] = -scale * acc


@_jit
def mr_areas(xi, normals, n, h, tail):
    """Areas per row from given normals: xi (S, m), normals (S, 2mn + m + m(m−1)/2) -> (S, m, m).
    ``tail`` = a_n = √(2 ψ'(n + 1)); see :func:`srkmk.levy.mr_areas`."""
    out = np.empty((xi.shape[0], xi.shape[1], xi.shape[1]))
    inverse = 1.0 / np.arange(1.0, n + 1.0)
    for s in range(xi.shape[0]):
        _mr_area_step(xi[s], normals[s], n, inverse, tail, h / (2.0 * math.pi), out[s])
    return out


@_jit
def mr_areas_streams(states, dW, h, n, tail, out):
    """Areas of dW (P, S, m) into out (P, S, m, m), drawing each path's normals step by step
    from its xoshiro256++ stream (row p of ``states``, advanced in place)."""
    P, S, m = dW.shape
    normals = np.empty(2 * m * n + m + m * (m - 1) // 2)
    xi = np.empty(m)
    inverse = 1.0 / np.arange(1.0, n + 1.0)
    root_h = math.sqrt(h)
    for p in range(P):
        for s in range(S):
            fill_normals(states, p, normals)
            for k in range(m):
                xi[k] = dW[p, s, k] / root_h
            _mr_area_step(xi, normals, n, inverse, tail, h / (2.0 * math.pi), out[p, s])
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
