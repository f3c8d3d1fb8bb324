"""Compiled kernels for the so(3) and se(3) closed forms, one pass over the rows.

(The kernels over paths, Lévy areas, Chen aggregation and exact sums, are in
:mod:`srkmk._path_kernels`.)

Each kernel takes C-contiguous ``(n, 3)`` or ``(n, 6)`` float arrays and loops over
rows in compiled code (numba), so a batch of paths costs one call instead of the
dozens of small numpy operations that the cross products would need. The Python
wrappers in :mod:`srkmk.lie` broadcast and reshape.

All closed forms come from one structure (Iserles et al. 2000, Sec. 2; Park & Chung
2005): an analytic function of W = hat(ω), reduced by W³ = −θ²W to

    ψ(W) = I + p(x) W + r(x) W²,    x = ω·ω,

with the first two ω-derivatives (primes are d/dx, and Dx[a] = 2 ω·a)

    Dψ[a]h     = p a×h + r (a×(ω×h) + ω×(a×h)) + 2(ω·a)(p' ω×h + r' ω×(ω×h))
    D²ψ[a,b]h  = r (a×(b×h) + b×(a×h)) + 2(ω·b)(p' a×h + r'(a×(ω×h) + ω×(a×h)))
                 + 2(a·b)(p' ω×h + r' ω×(ω×h)) + 2(ω·a)(p' b×h + r'(b×(ω×h) + ω×(b×h)))
                 + 4(ω·a)(ω·b)(p'' ω×h + r'' ω×(ω×h)).

KIND_DEXP:    p = (1 − cos θ)/θ², r = (θ − sin θ)/θ³  (the left Jacobian J = dexp_ω)
KIND_DEXPINV: p = −1/2,          r = c1(x) = (1 − (θ/2)cot(θ/2))/θ²  (J⁻¹ = dexp⁻¹_ω)

An se(3) function of ad_v = [[W, 0], [U, W]] is [[ψ(W), 0], [Dψ(W)[U], ψ(W)]].
Coefficients use a Taylor polynomial for x ≤ x0 and the closed form beyond; the
switch points keep both branches within a few ulp (tested in ``tests/test_lie.py``).
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import helper as _helper
from ._jit import inline as _inline
from ._jit import jit as _jit
from ._series import SERIES, truncated

KIND_DEXP, KIND_DEXPINV = 0, 1

# Coefficient ids, their series and switch points x0 = θ0².
COEFFICIENTS = ("sinc", "b", "b'", "b''", "c", "c'", "c''", "c1", "c1'", "c1''")
_SWITCH = {"sinc": 1.0, "b": 1.0, "b'": 4.0, "b''": 4.0, "c": 2.0, "c'": 6.0, "c''": 6.0,
           "c1": 1.0, "c1'": 4.0, "c1''": 6.0}
_SINC, _B, _C, _C1 = 0, 1, 4, 7
_X0 = np.array([_SWITCH[name] for name in COEFFICIENTS])
_rows = [truncated(SERIES[name], _SWITCH[name]) for name in COEFFICIENTS]
_NTERMS = np.array([len(row) for row in _rows])
# One shorter Taylor polynomial, _FAST_TERMS terms for every coefficient, reaches unit roundoff on
# [0, FAST_X]; the lane kernels evaluate it on every path, branch-free, and take the exact path
# on the rest. On the vehicle, θ² of the stages exceeds FAST_X = 0.5 on 0.3% of them at Δ = 2^-7
# and on none at 2^-10 (where 36% exceed 1e-2 and the largest is 0.24).
FAST_X = 0.5
_FAST_TERMS = max(len(truncated(SERIES[name], min(FAST_X, _SWITCH[name]))) for name in COEFFICIENTS)
_TAYLOR = np.zeros((len(_rows), max(_NTERMS)))
for _i, _row in enumerate(_rows):
    _TAYLOR[_i, : len(_row)] = _row



def rows(kernel, *arrays, kind=None, tail=None):
    """Apply a row kernel to ``(..., d)`` float arrays: broadcast, flatten, call, reshape.

    ``tail`` is the trailing output shape (default: that of the last array). Kernels that
    return ``(out, flag)`` get ``(reshaped out, flag)`` back.
    """
    args = (kind,) if kind is not None else ()
    n = arrays[0].shape[0] if arrays[0].ndim == 2 else -1
    if n >= 0 and all(a.ndim == 2 and a.shape[0] == n and a.flags.c_contiguous for a in arrays):
        result = kernel(*args, *arrays)  # the common (paths, d) case
        shape = (n,) + (arrays[-1].shape[-1:] if tail is None else tail)
    else:
        arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
        result = kernel(*args, *(np.ascontiguousarray(a.reshape(-1, a.shape[-1])) for a in arrays))
        shape = arrays[0].shape[:-1] + (arrays[-1].shape[-1:] if tail is None else tail)
    if isinstance(result, tuple):
        return result[0].reshape(shape), result[1]
    return result.reshape(shape)


@_helper
def _sinc_closed(x):  # sin θ/θ
    t = math.sqrt(x)
    return math.sin(t) / t


@_helper
def _b_closed(x):  # (1 − cos θ)/θ² = 2 sin²(θ/2)/θ²
    s = math.sin(0.5 * math.sqrt(x))
    return 2.0 * s * s / x


@_helper
def _c_closed(x):  # (θ − sin θ)/θ³
    t = math.sqrt(x)
    return (t - math.sin(t)) / (x * t)


@_helper
def _db_closed(x):  # b' = (sinc/2 − b)/x
    return (0.5 * _sinc_closed(x) - _b_closed(x)) / x


@_helper
def _dc_closed(x):  # c' = (b − 3c)/(2x)
    return (_b_closed(x) - 3.0 * _c_closed(x)) / (2.0 * x)


@_helper
def _c1_closed(x):  # c1 = (1 − s cot s)/x, s = θ/2
    s = 0.5 * math.sqrt(x)
    return (1.0 - s / math.tan(s)) / x


@_helper
def _dc1_closed(x):  # c1' = 1/(8x sin² s) − 1/x² + 1/(4xθ tan s)
    t = math.sqrt(x)
    s = 0.5 * t
    sn = math.sin(s)
    return 1.0 / (8.0 * x * sn * sn) - 1.0 / (x * x) + 1.0 / (4.0 * x * t * math.tan(s))


@_helper
def _closed(k, x):
    """Closed form of coefficient k, used only for x > x0 (θ bounded away from 0)."""
    if k == 0:
        return _sinc_closed(x)
    if k == 1:
        return _b_closed(x)
    if k == 2:
        return _db_closed(x)
    if k == 3:  # b'' = ((c − b)/4 − 2b')/x
        return (0.25 * (_c_closed(x) - _b_closed(x)) - 2.0 * _db_closed(x)) / x
    if k == 4:
        return _c_closed(x)
    if k == 5:
        return _dc_closed(x)
    if k == 6:  # c'' = (b' − 5c')/(2x)
        return (_db_closed(x) - 5.0 * _dc_closed(x)) / (2.0 * x)
    if k == 7:
        return _c1_closed(x)
    if k == 8:
        return _dc1_closed(x)
    # c1'' = −(g'' + 2c1')/x, g = s cot s, g'' = (2s² cos s/sin³ s − s/sin² s − cot s)/(64 s³)
    s = 0.5 * math.sqrt(x)
    sn = math.sin(s)
    cs = math.cos(s) / sn
    g2 = (2.0 * s * s * cs / (sn * sn) - s / (sn * sn) - cs) / (64.0 * s**3)
    return -(g2 + 2.0 * _dc1_closed(x)) / x


@_inline
def _taylor(k, n, x):
    # the first n Taylor terms of coefficient k at x, by Horner
    out = _TAYLOR[k, n - 1]
    for j in range(n - 2, -1, -1):
        out = out * x + _TAYLOR[k, j]
    return out


@_helper
def _coef_exact(k, x):
    # the Taylor polynomial that reaches unit roundoff up to the switch point, the closed form beyond
    if x > _X0[k]:
        return _closed(k, x)
    return _taylor(k, _NTERMS[k], x)


@_inline
def fast_coef(k, x):
    """Coefficient k at 0 ≤ x ≤ FAST_X by Horner on a fixed number of Taylor terms, unrolled and
    branch-free (exact to unit roundoff there; the lane kernels evaluate it on every path)."""
    return _taylor(k, _FAST_TERMS, x)


@_inline
def slow_coef(k, x):
    """Coefficient k at any x ≥ 0 (the full Taylor polynomials and the closed forms)."""
    return _coef_exact(np.int64(k), x)  # one compiled slow path for every k, not one per literal k


@_inline
def _coef(k, x):
    """Coefficient k at x = θ² ≥ 0. SRKMK stages mostly have x ≤ FAST_X = 0.5, where a fixed
    number of Taylor terms, unrolled, reaches unit roundoff; larger x take the exact path."""
    if x <= FAST_X:
        return fast_coef(k, x)
    return slow_coef(k, x)


@_jit
def coefficient(k, x):
    """Coefficient ``COEFFICIENTS[k]`` at each entry of the 1-d array ``x >= 0``."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = _coef(k, x[i])
    return out


# --- 3-vector arithmetic on tuples ---------------------------------------------------

@_helper
def cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@_helper
def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@_helper
def comb3(s, a, t, b):
    """s a + t b."""
    return (s * a[0] + t * b[0], s * a[1] + t * b[1], s * a[2] + t * b[2])


@_helper
def scale3(s, a):
    return (s * a[0], s * a[1], s * a[2])


@_helper
def add3(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@_helper
def _get(arr, i, offset):
    return (arr[i, offset], arr[i, offset + 1], arr[i, offset + 2])


@_helper
def _put(arr, i, offset, v):
    arr[i, offset], arr[i, offset + 1], arr[i, offset + 2] = v[0], v[1], v[2]


# --- ψ(W) = I + pW + rW² and its derivatives at one row ---------------------------------

@_helper
def _coefficients(kind, x, order):
    """(p, p', p'', r, r', r'') of the given kind; derivatives above ``order`` are 0."""
    p1 = p2 = r1 = r2 = 0.0
    if kind == KIND_DEXP:
        p, r = _coef(_B, x), _coef(_C, x)
        if order >= 1:
            p1, r1 = _coef(_B + 1, x), _coef(_C + 1, x)
        if order >= 2:
            p2, r2 = _coef(_B + 2, x), _coef(_C + 2, x)
    else:
        p, r = -0.5, _coef(_C1, x)
        if order >= 1:
            r1 = _coef(_C1 + 1, x)
        if order >= 2:
            r2 = _coef(_C1 + 2, x)
    return p, p1, p2, r, r1, r2


@_helper
def _psi(co, w, h):
    # ψ(ω)h = h + p ω×h + r ω×(ω×h)
    wh = cross3(w, h)
    return add3(h, comb3(co[0], wh, co[3], cross3(w, wh)))


@_helper
def _psi_d1(co, w, a, h):
    # Dψ[a]h = p a×h + r (a×(ω×h) + ω×(a×h)) + 2(ω·a)(p' ω×h + r' ω×(ω×h))
    wh = cross3(w, h)
    wwh = cross3(w, wh)
    ah = cross3(a, h)
    wa2 = 2.0 * dot3(w, a)
    first = comb3(co[0], ah, co[3], add3(cross3(a, wh), cross3(w, ah)))
    return add3(first, comb3(wa2 * co[1], wh, wa2 * co[4], wwh))


@_helper
def _psi_d2(co, w, a, b, h):
    # D²ψ[a,b]h, see the module docstring
    p1, p2, r, r1, r2 = co[1], co[2], co[3], co[4], co[5]
    wh = cross3(w, h)
    wwh = cross3(w, wh)
    ah, bh = cross3(a, h), cross3(b, h)
    wa2, wb2, ab2 = 2.0 * dot3(w, a), 2.0 * dot3(w, b), 2.0 * dot3(a, b)
    out = comb3(r, add3(cross3(a, bh), cross3(b, ah)), wb2 * p1, ah)
    out = add3(out, comb3(wb2 * r1, add3(cross3(a, wh), cross3(w, ah)), ab2 * p1, wh))
    out = add3(out, comb3(ab2 * r1, wwh, wa2 * p1, bh))
    out = add3(out, comb3(wa2 * r1, add3(cross3(b, wh), cross3(w, bh)), wa2 * wb2 * p2, wh))
    return add3(out, comb3(wa2 * wb2 * r2, wwh, 0.0, wwh))


# --- Row helpers on tuples, shared by the batched kernels below and by srkmk._lanes --------

ZERO3 = (0.0, 0.0, 0.0)


@_helper
def bracket(w1, u1, w2, u2):
    # se(3): [(ω1, u1), (ω2, u2)] = (ω1×ω2, ω1×u2 − ω2×u1); so(3) is the subalgebra u = 0
    return cross3(w1, w2), comb3(1.0, cross3(w1, u2), -1.0, cross3(w2, u1))


@_helper
def outside_radius(w):
    # the dexp⁻¹ series converges for |ω| < π (the spectrum of ad_v depends on ω only)
    return math.sqrt(dot3(w, w)) >= math.pi


@_helper
def singular(kind, x):
    """Whether dexp_ω is singular to working precision: θ = |ω| within ~1e-8 of 2πk, k ≥ 1."""
    return kind == KIND_DEXPINV and x > 1.0 and abs(math.sin(0.5 * math.sqrt(x))) < 1e-8


@_helper
def series(coeffs, w, u, hw, hu):
    """Σ_k coeffs[k] ad_v^k(h) for v = (ω, u), h = (hw, hu) in se(3) (u = hu = 0: so(3)).

    One path, the loop over k inside (for :func:`ad_series`); the lane kernels' sum
    (:func:`srkmk._lanes._series`) runs the loop over k outside the loop over a lane's paths, so that
    the lane loop vectorises, with the same :func:`bracket` and the same operations per path."""
    tw, tu = hw, hu  # T_k = ad_v^k h
    sw, su = scale3(coeffs[0], tw), scale3(coeffs[0], tu)
    for k in range(1, coeffs.shape[0]):
        tw, tu = bracket(w, u, tw, tu)
        sw, su = comb3(1.0, sw, coeffs[k], tw), comb3(1.0, su, coeffs[k], tu)
    return sw, su


@_helper
def series_derivative(coeffs, w, u, a, b, hw, hu):
    """d/ds Σ_k coeffs[k] ad_{v + s dv}^k(h) at s = 0, dv = (a, b).

    D(ad_v^k h)[dv] = S_k with S_k = [dv, T_{k-1}] + [v, S_{k-1}], T_k = ad_v^k h, S_0 = 0.
    """
    tw, tu = hw, hu
    sw, su = ZERO3, ZERO3  # S_k
    ow, ou = ZERO3, ZERO3
    for k in range(1, coeffs.shape[0]):
        dw, du = bracket(a, b, tw, tu)
        vw, vu = bracket(w, u, sw, su)
        sw, su = add3(dw, vw), add3(du, vu)
        tw, tu = bracket(w, u, tw, tu)
        ow, ou = comb3(1.0, ow, coeffs[k], sw), comb3(1.0, ou, coeffs[k], su)
    return ow, ou


@_helper
def so3_psi_row(kind, w, h):
    """ψ(ω)h for the function of ``kind``, and whether it is singular there."""
    x = dot3(w, w)
    return _psi(_coefficients(kind, x, 0), w, h), singular(kind, x)


@_helper
def so3_psi_d1_row(kind, w, a, h):
    x = dot3(w, w)
    return _psi_d1(_coefficients(kind, x, 1), w, a, h), singular(kind, x)


@_helper
def se3_psi_co(co, w, u, h, k):
    # Ψ(v)(h, k) = (ψ(ω)h, Dψ(ω)[u]h + ψ(ω)k), co = (p, p', p'', r, r', r'') at x = ω·ω
    return _psi(co, w, h), add3(_psi_d1(co, w, u, h), _psi(co, w, k))


@_helper
def se3_psi_d1_co(co, w, u, a, b, h, k):
    # DΨ(v)[(a, b)](h, k) = (Dψ[a]h, D²ψ[u, a]h + Dψ[b]h + Dψ[a]k)
    second = add3(_psi_d2(co, w, u, a, h), add3(_psi_d1(co, w, b, h), _psi_d1(co, w, a, k)))
    return _psi_d1(co, w, a, h), second


@_helper
def se3_psi_row(kind, w, u, h, k):
    x = dot3(w, w)
    first, second = se3_psi_co(_coefficients(kind, x, 1), w, u, h, k)
    return first, second, singular(kind, x)


@_helper
def se3_psi_d1_row(kind, w, u, a, b, h, k):
    x = dot3(w, w)
    first, second = se3_psi_d1_co(_coefficients(kind, x, 2), w, u, a, b, h, k)
    return first, second, singular(kind, x)


@_helper
def rotation_coefficients(w):
    """(sin θ/θ, (1 − cos θ)/θ²) for Rodrigues' formula."""
    x = dot3(w, w)
    return _coef(_SINC, x), _coef(_B, x)


@_helper
def rotate(sinc, b, w, x):
    # Rodrigues: R x = x + (sin θ/θ) ω×x + ((1 − cos θ)/θ²) ω×(ω×x)
    wx = cross3(w, x)
    return add3(x, comb3(sinc, wx, b, cross3(w, wx)))


@_helper
def se3_translation(w, u, b, c):
    # r = J u, J = I + b W + c W², b = (1 − cos θ)/θ², c = (θ − sin θ)/θ³
    wu = cross3(w, u)
    return add3(u, comb3(b, wu, c, cross3(w, wu)))


@_helper
def se3_dual_act(sinc, b, c, w, u, pi, p):
    # Λ(exp(ω, u), (π, p)) = (Rπ + r × Rp, Rp), R = exp(ω̂), r = J u   (paper Sec. 2.4, example 4)
    Rp = rotate(sinc, b, w, p)
    return add3(rotate(sinc, b, w, pi), cross3(se3_translation(w, u, b, c), Rp)), Rp


@_helper
def se3_dual_generator_row(w, u, pi, p):
    # λ_*(ω, u)(π, p) = (ω×π + u×p, ω×p)
    return add3(cross3(w, pi), cross3(u, p)), cross3(w, p)


# --- Batched kernels over rows -------------------------------------------------------------

@_jit
def norm3(v):
    """Euclidean norm of the first three entries of each row (|ω| for so(3), se(3))."""
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
    return out


@_jit
def cross(a, b):
    out = np.empty_like(a)
    for i in range(a.shape[0]):
        _put(out, i, 0, cross3(_get(a, i, 0), _get(b, i, 0)))
    return out


@_jit
def se3_bracket(v1, v2):
    out = np.empty_like(v1)
    for i in range(v1.shape[0]):
        w, u = bracket(_get(v1, i, 0), _get(v1, i, 3), _get(v2, i, 0), _get(v2, i, 3))
        _put(out, i, 0, w)
        _put(out, i, 3, u)
    return out


@_helper
def _get_pair(arr, i):
    """Row i of an (n, 6) se(3) array as (ω, u), or of an (n, 3) so(3) array as (ω, 0)."""
    return _get(arr, i, 0), (_get(arr, i, 3) if arr.shape[1] == 6 else ZERO3)


@_helper
def _put_pair(arr, i, w, u):
    _put(arr, i, 0, w)
    if arr.shape[1] == 6:
        _put(arr, i, 3, u)


@_jit
def ad_series(coeffs, v, H):
    """Σ_k coeffs[k] ad_v^k(h) per row of (n, 3) so(3) or (n, 6) se(3) arrays.

    Returns the (n, d) sums and whether some row has |ω| ≥ π (outside the radius of
    the dexp⁻¹ series).
    """
    out = np.empty_like(H)
    outside = False
    for i in range(H.shape[0]):
        w, u = _get_pair(v, i)
        outside |= outside_radius(w)
        hw, hu = _get_pair(H, i)
        sw, su = series(coeffs, w, u, hw, hu)
        _put_pair(out, i, sw, su)
    return out, outside


@_jit
def ad_series_derivative(coeffs, v, dv, H):
    """d/ds Σ_k coeffs[k] ad_{v + s dv}^k(h) at s = 0 per row, and the flag of :func:`ad_series`."""
    out = np.empty_like(H)
    outside = False
    for i in range(H.shape[0]):
        w, u = _get_pair(v, i)
        a, b = _get_pair(dv, i)
        outside |= outside_radius(w)
        hw, hu = _get_pair(H, i)
        ow, ou = series_derivative(coeffs, w, u, a, b, hw, hu)
        _put_pair(out, i, ow, ou)
    return out, outside


@_jit
def so3_psi(kind, w, h):
    """ψ(ω)h per row, and whether it is singular anywhere (see :func:`singular`)."""
    out = np.empty_like(h)
    bad = False
    for i in range(h.shape[0]):
        value, flag = so3_psi_row(kind, _get(w, i, 0), _get(h, i, 0))
        _put(out, i, 0, value)
        bad |= flag
    return out, bad


@_jit
def so3_psi_d1(kind, w, a, h):
    out = np.empty_like(h)
    bad = False
    for i in range(h.shape[0]):
        value, flag = so3_psi_d1_row(kind, _get(w, i, 0), _get(a, i, 0), _get(h, i, 0))
        _put(out, i, 0, value)
        bad |= flag
    return out, bad


@_jit
def se3_psi(kind, v, H):
    out = np.empty_like(H)
    bad = False
    for i in range(H.shape[0]):
        first, second, flag = se3_psi_row(kind, _get(v, i, 0), _get(v, i, 3), _get(H, i, 0), _get(H, i, 3))
        _put(out, i, 0, first)
        _put(out, i, 3, second)
        bad |= flag
    return out, bad


@_jit
def se3_psi_d1(kind, v, dv, H):
    out = np.empty_like(H)
    bad = False
    for i in range(H.shape[0]):
        first, second, flag = se3_psi_d1_row(kind, _get(v, i, 0), _get(v, i, 3), _get(dv, i, 0),
                                             _get(dv, i, 3), _get(H, i, 0), _get(H, i, 3))
        _put(out, i, 0, first)
        _put(out, i, 3, second)
        bad |= flag
    return out, bad


@_helper
def _put_rotation(out, i, sinc, b, w):
    for j in range(3):
        e = (1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0, 1.0 if j == 2 else 0.0)
        col = rotate(sinc, b, w, e)
        out[i, 0, j], out[i, 1, j], out[i, 2, j] = col[0], col[1], col[2]


@_jit
def so3_exp(w):
    out = np.empty((w.shape[0], 3, 3))
    for i in range(w.shape[0]):
        wi = _get(w, i, 0)
        sinc, b = rotation_coefficients(wi)
        _put_rotation(out, i, sinc, b, wi)
    return out


@_jit
def se3_exp(v):
    # exp(ω, u) = [[R, J u], [0, 1]]
    out = np.zeros((v.shape[0], 4, 4))
    for i in range(v.shape[0]):
        w, u = _get(v, i, 0), _get(v, i, 3)
        sinc, b = rotation_coefficients(w)
        _put_rotation(out, i, sinc, b, w)
        Ju = se3_translation(w, u, b, _coef(_C, dot3(w, w)))
        out[i, 0, 3], out[i, 1, 3], out[i, 2, 3], out[i, 3, 3] = Ju[0], Ju[1], Ju[2], 1.0
    return out
