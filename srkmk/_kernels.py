"""Compiled kernels for the so(3) and se(3) closed forms, one pass over the rows.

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
from numba import njit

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
# Shorter Taylor polynomials suffice for smaller x: _NTERMS_TIER[k, t] terms reach unit
# roundoff on [0, _TIERS[t]] (SRKMK stages mostly have θ² well below 1).
_TIERS = np.array([1e-3, 1e-2, 0.1, 0.5])
_NTERMS_TIER = np.array([[len(truncated(SERIES[name], min(t, _SWITCH[name]))) for t in _TIERS]
                         for name in COEFFICIENTS])
_TAYLOR = np.zeros((len(_rows), max(_NTERMS)))
for _i, _row in enumerate(_rows):
    _TAYLOR[_i, : len(_row)] = _row

def rows(kernel, *arrays, kind=None, tail=None):
    """Apply a row kernel to ``(..., d)`` float arrays: broadcast, flatten, call, reshape.

    ``tail`` is the trailing output shape (default: that of the last array).
    """
    args = (kind,) if kind is not None else ()
    n = arrays[0].shape[0] if arrays[0].ndim == 2 else -1
    if n >= 0 and all(a.ndim == 2 and a.shape[0] == n and a.flags.c_contiguous for a in arrays):
        out = kernel(*args, *arrays)  # the common (paths, d) case
        return out if tail is None else out.reshape((n,) + tail)
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
    shape = arrays[0].shape[:-1]
    out = kernel(*args, *(np.ascontiguousarray(a.reshape(-1, a.shape[-1])) for a in arrays))
    return out.reshape(shape + (arrays[-1].shape[-1:] if tail is None else tail))


# Fused multiply-add and reassociation let LLVM pipeline the row loops (about 1.5x faster);
# results stay within a few ulp of strict IEEE evaluation (tests/test_lie.py checks 1e-14).
_FASTMATH = {"contract", "reassoc", "nsz"}
_jit = njit(cache=True, nogil=True, fastmath=_FASTMATH)
_inline = njit(cache=True, inline="always", fastmath=_FASTMATH)


@_jit
def _sinc_closed(x):  # sin θ/θ
    t = math.sqrt(x)
    return math.sin(t) / t


@_jit
def _b_closed(x):  # (1 − cos θ)/θ² = 2 sin²(θ/2)/θ²
    s = math.sin(0.5 * math.sqrt(x))
    return 2.0 * s * s / x


@_jit
def _c_closed(x):  # (θ − sin θ)/θ³
    t = math.sqrt(x)
    return (t - math.sin(t)) / (x * t)


@_jit
def _db_closed(x):  # b' = (sinc/2 − b)/x
    return (0.5 * _sinc_closed(x) - _b_closed(x)) / x


@_jit
def _dc_closed(x):  # c' = (b − 3c)/(2x)
    return (_b_closed(x) - 3.0 * _c_closed(x)) / (2.0 * x)


@_jit
def _c1_closed(x):  # c1 = (1 − s cot s)/x, s = θ/2
    s = 0.5 * math.sqrt(x)
    return (1.0 - s / math.tan(s)) / x


@_jit
def _dc1_closed(x):  # c1' = 1/(8x sin² s) − 1/x² + 1/(4xθ tan s)
    t = math.sqrt(x)
    s = 0.5 * t
    sn = math.sin(s)
    return 1.0 / (8.0 * x * sn * sn) - 1.0 / (x * x) + 1.0 / (4.0 * x * t * math.tan(s))


@_jit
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
def _coef(k, x):
    if x > _X0[k]:
        return _closed(k, x)
    # Horner on as many Taylor terms as the smallest tier containing x needs.
    n = _NTERMS[k]
    for t in range(_TIERS.shape[0]):
        if x <= _TIERS[t]:
            n = _NTERMS_TIER[k, t]
            break
    out = _TAYLOR[k, n - 1]
    for j in range(n - 2, -1, -1):
        out = out * x + _TAYLOR[k, j]
    return out


@_jit
def coefficient(k, x):
    """Coefficient ``COEFFICIENTS[k]`` at each entry of the 1-d array ``x >= 0``."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = _coef(k, x[i])
    return out


# --- 3-vector arithmetic on tuples ---------------------------------------------------

@_inline
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@_inline
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@_inline
def _comb(s, a, t, b):
    """s a + t b."""
    return (s * a[0] + t * b[0], s * a[1] + t * b[1], s * a[2] + t * b[2])


@_inline
def _scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@_inline
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@_inline
def _get(arr, i, offset):
    return (arr[i, offset], arr[i, offset + 1], arr[i, offset + 2])


@_inline
def _put(arr, i, offset, v):
    arr[i, offset], arr[i, offset + 1], arr[i, offset + 2] = v[0], v[1], v[2]


# --- ψ(W) = I + pW + rW² and its derivatives at one row ---------------------------------

@_inline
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


@_inline
def _psi(co, w, h):
    # ψ(ω)h = h + p ω×h + r ω×(ω×h)
    wh = _cross(w, h)
    return _add(h, _comb(co[0], wh, co[3], _cross(w, wh)))


@_inline
def _psi_d1(co, w, a, h):
    # Dψ[a]h = p a×h + r (a×(ω×h) + ω×(a×h)) + 2(ω·a)(p' ω×h + r' ω×(ω×h))
    wh = _cross(w, h)
    wwh = _cross(w, wh)
    ah = _cross(a, h)
    wa2 = 2.0 * _dot(w, a)
    first = _comb(co[0], ah, co[3], _add(_cross(a, wh), _cross(w, ah)))
    return _add(first, _comb(wa2 * co[1], wh, wa2 * co[4], wwh))


@_inline
def _psi_d2(co, w, a, b, h):
    # D²ψ[a,b]h, see the module docstring
    p1, p2, r, r1, r2 = co[1], co[2], co[3], co[4], co[5]
    wh = _cross(w, h)
    wwh = _cross(w, wh)
    ah, bh = _cross(a, h), _cross(b, h)
    wa2, wb2, ab2 = 2.0 * _dot(w, a), 2.0 * _dot(w, b), 2.0 * _dot(a, b)
    out = _comb(r, _add(_cross(a, bh), _cross(b, ah)), wb2 * p1, ah)
    out = _add(out, _comb(wb2 * r1, _add(_cross(a, wh), _cross(w, ah)), ab2 * p1, wh))
    out = _add(out, _comb(ab2 * r1, wwh, wa2 * p1, bh))
    out = _add(out, _comb(wa2 * r1, _add(_cross(b, wh), _cross(w, bh)), wa2 * wb2 * p2, wh))
    return _add(out, _comb(wa2 * wb2 * r2, wwh, 0.0, wwh))


# --- Batched kernels ---------------------------------------------------------------------

@_jit
def norm3(v):
    """Euclidean norm of the first three entries of each row (|ω| for so(3), se(3))."""
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
    return out


@_jit
def scale_columns(y, s):
    """``y[i, j] s[j]`` for an (n, d) array ``y`` and a (d,) array ``s`` (numpy broadcasts
    this product over a last axis of length 6 several times slower)."""
    out = np.empty_like(y)
    for i in range(y.shape[0]):
        for j in range(y.shape[1]):
            out[i, j] = y[i, j] * s[j]
    return out


@_jit
def cross(a, b):
    out = np.empty_like(a)
    for i in range(a.shape[0]):
        _put(out, i, 0, _cross(_get(a, i, 0), _get(b, i, 0)))
    return out


@_jit
def se3_bracket(v1, v2):
    # [(ω1, u1), (ω2, u2)] = (ω1×ω2, ω1×u2 − ω2×u1)
    out = np.empty_like(v1)
    for i in range(v1.shape[0]):
        w, u = _bracket(_get(v1, i, 0), _get(v1, i, 3), _get(v2, i, 0), _get(v2, i, 3))
        _put(out, i, 0, w)
        _put(out, i, 3, u)
    return out


@_inline
def _bracket(w1, u1, w2, u2):
    # se(3): [(ω1, u1), (ω2, u2)] = (ω1×ω2, ω1×u2 − ω2×u1); so(3) is the subalgebra u = 0
    return _cross(w1, w2), _comb(1.0, _cross(w1, u2), -1.0, _cross(w2, u1))


@_inline
def _get_pair(arr, i):
    """Row i of an (n, 6) se(3) array as (ω, u), or of an (n, 3) so(3) array as (ω, 0)."""
    return _get(arr, i, 0), (_get(arr, i, 3) if arr.shape[1] == 6 else (0.0, 0.0, 0.0))


@_inline
def _put_pair(arr, i, w, u):
    _put(arr, i, 0, w)
    if arr.shape[1] == 6:
        _put(arr, i, 3, u)


@_inline
def _outside(w):
    # the dexp⁻¹ series converges for |ω| < π (the spectrum of ad_v depends on ω only)
    return math.sqrt(_dot(w, w)) >= math.pi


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
        outside |= _outside(w)
        tw, tu = _get_pair(H, i)  # T_k = ad_v^k h
        sw, su = _scale(coeffs[0], tw), _scale(coeffs[0], tu)
        for k in range(1, coeffs.shape[0]):
            tw, tu = _bracket(w, u, tw, tu)
            sw, su = _comb(1.0, sw, coeffs[k], tw), _comb(1.0, su, coeffs[k], tu)
        _put_pair(out, i, sw, su)
    return out, outside


@_jit
def ad_series_derivative(coeffs, v, dv, H):
    """d/ds Σ_k coeffs[k] ad_{v + s dv}^k(h) at s = 0 per row, as :func:`ad_series`.

    D(ad_v^k h)[dv] = S_k with S_k = [dv, T_{k-1}] + [v, S_{k-1}], T_k = ad_v^k h, S_0 = 0.
    Returns the (n, d) derivatives and the |ω| ≥ π flag.
    """
    out = np.empty_like(H)
    outside = False
    for i in range(H.shape[0]):
        w, u = _get_pair(v, i)
        a, b = _get_pair(dv, i)
        outside |= _outside(w)
        tw, tu = _get_pair(H, i)
        sw, su = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)  # S_k
        ow, ou = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        for k in range(1, coeffs.shape[0]):
            dw, du = _bracket(a, b, tw, tu)
            vw, vu = _bracket(w, u, sw, su)
            sw, su = _add(dw, vw), _add(du, vu)
            tw, tu = _bracket(w, u, tw, tu)
            ow, ou = _comb(1.0, ow, coeffs[k], sw), _comb(1.0, ou, coeffs[k], su)
        _put_pair(out, i, ow, ou)
    return out, outside


@_jit
def so3_psi(kind, w, h):
    out = np.empty_like(h)
    for i in range(h.shape[0]):
        wi = _get(w, i, 0)
        co = _coefficients(kind, _dot(wi, wi), 0)
        _put(out, i, 0, _psi(co, wi, _get(h, i, 0)))
    return out


@_jit
def so3_psi_d1(kind, w, a, h):
    out = np.empty_like(h)
    for i in range(h.shape[0]):
        wi = _get(w, i, 0)
        co = _coefficients(kind, _dot(wi, wi), 1)
        _put(out, i, 0, _psi_d1(co, wi, _get(a, i, 0), _get(h, i, 0)))
    return out


@_jit
def se3_psi(kind, v, H):
    # Ψ(v)(h, k) = (ψ(ω)h, Dψ(ω)[u]h + ψ(ω)k)
    out = np.empty_like(H)
    for i in range(H.shape[0]):
        w, u, h, k = _get(v, i, 0), _get(v, i, 3), _get(H, i, 0), _get(H, i, 3)
        co = _coefficients(kind, _dot(w, w), 1)
        _put(out, i, 0, _psi(co, w, h))
        _put(out, i, 3, _add(_psi_d1(co, w, u, h), _psi(co, w, k)))
    return out


@_jit
def se3_psi_d1(kind, v, dv, H):
    # DΨ(v)[(a, b)](h, k) = (Dψ[a]h, D²ψ[u, a]h + Dψ[b]h + Dψ[a]k)
    out = np.empty_like(H)
    for i in range(H.shape[0]):
        w, u, h, k = _get(v, i, 0), _get(v, i, 3), _get(H, i, 0), _get(H, i, 3)
        a, b = _get(dv, i, 0), _get(dv, i, 3)
        co = _coefficients(kind, _dot(w, w), 2)
        _put(out, i, 0, _psi_d1(co, w, a, h))
        _put(out, i, 3, _add(_psi_d2(co, w, u, a, h), _add(_psi_d1(co, w, b, h), _psi_d1(co, w, a, k))))
    return out


@_inline
def _rotate(sinc, b, w, x):
    # Rodrigues: R x = x + (sin θ/θ) ω×x + ((1 − cos θ)/θ²) ω×(ω×x)
    wx = _cross(w, x)
    return _add(x, _comb(sinc, wx, b, _cross(w, wx)))


@_inline
def _put_rotation(out, i, sinc, b, w):
    for j in range(3):
        e = (1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0, 1.0 if j == 2 else 0.0)
        col = _rotate(sinc, b, w, e)
        out[i, 0, j], out[i, 1, j], out[i, 2, j] = col[0], col[1], col[2]


@_jit
def so3_exp(w):
    out = np.empty((w.shape[0], 3, 3))
    for i in range(w.shape[0]):
        wi = _get(w, i, 0)
        x = _dot(wi, wi)
        _put_rotation(out, i, _coef(_SINC, x), _coef(_B, x), wi)
    return out


@_jit
def se3_exp(v):
    # exp(ω, u) = [[R, J u], [0, 1]], J = I + b W + c W²
    out = np.zeros((v.shape[0], 4, 4))
    for i in range(v.shape[0]):
        w, u = _get(v, i, 0), _get(v, i, 3)
        x = _dot(w, w)
        b = _coef(_B, x)
        _put_rotation(out, i, _coef(_SINC, x), b, w)
        wu = _cross(w, u)
        Ju = _add(u, _comb(b, wu, _coef(_C, x), _cross(w, wu)))
        out[i, 0, 3], out[i, 1, 3], out[i, 2, 3], out[i, 3, 3] = Ju[0], Ju[1], Ju[2], 1.0
    return out


@_jit
def se3_dual_act(omega, y):
    # Λ(exp(ω, u), (π, p)) = (Rπ + r × Rp, Rp), R = exp(ω̂), r = J u
    out = np.empty_like(y)
    for i in range(y.shape[0]):
        w, u = _get(omega, i, 0), _get(omega, i, 3)
        x = _dot(w, w)
        sinc, b = _coef(_SINC, x), _coef(_B, x)
        wu = _cross(w, u)
        r = _add(u, _comb(b, wu, _coef(_C, x), _cross(w, wu)))
        Rp = _rotate(sinc, b, w, _get(y, i, 3))
        _put(out, i, 0, _add(_rotate(sinc, b, w, _get(y, i, 0)), _cross(r, Rp)))
        _put(out, i, 3, Rp)
    return out


@_jit
def se3_dual_generator(v, y):
    # λ_*(ω, u)(π, p) = (ω×π + u×p, ω×p)
    out = np.empty_like(y)
    for i in range(y.shape[0]):
        w, u, pi, p = _get(v, i, 0), _get(v, i, 3), _get(y, i, 0), _get(y, i, 3)
        _put(out, i, 0, _add(_cross(w, pi), _cross(u, p)))
        _put(out, i, 3, _cross(w, p))
    return out
