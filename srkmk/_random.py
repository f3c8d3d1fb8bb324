"""Compiled standard normals for the Lévy areas: xoshiro256++ and the ziggurat method.

The Lévy areas of m > 1 noises need 2mn + m + m(m−1)/2 normals per step (about 40 for
m = 3 at h = 2^-10), so their generation must be cheap: numpy's generators cost about
12–20 ns per normal here, these kernels about 3 ns.

* **xoshiro256++** (Blackman & Vigna, "Scrambled linear pseudorandom number generators",
  ACM TOMS 47(4), 2021): 256 bits of state, one 64-bit output per call. Each path's state
  comes from numpy's SeedSequence (:meth:`srkmk.BrownianPaths`), so streams stay per path.
* **Ziggurat** (Marsaglia & Tsang, "The ziggurat method for generating random variables",
  J. Stat. Softw. 5(8), 2000), 128 layers, with Doornik's remedy (2005) for the correlation
  of the original: the layer index, the sign and the 53-bit uniform come from disjoint bits
  of the 64-bit output.

States are (paths, 4) uint64 arrays, updated in place between calls and held in registers
within one.

This is not the generator of :mod:`srkmk._numpy_random` (numpy's PCG64 and 256-layer ziggurat,
ported so that the increments ΔW are numpy's own numbers): the areas have streams of their own,
and drawing them from PCG64, whose 128-bit products cost more, would change every Lévy area.
"""
from __future__ import annotations

import math

import numpy as np

from ._jit import helper, jit

# Marsaglia–Tsang 128-layer normal ziggurat: r = x-coordinate of the base layer's right
# edge, v = area of every layer. X[i] is the right edge of layer i (X[0]: the base, width
# v/f(r), which holds the tail; X[127] = r; X[1] the top), K[i] the accept-at-once bound
# X[i−1]/X[i] of a uniform in [0, 1) (K[0] = r/X[0], K[1] = 0), F[i] = f(X[i]), F[0] = 1.
_R = 3.442619855899
_V = 9.91256303526217e-3


def _tables():
    f = lambda x: math.exp(-0.5 * x * x)  # noqa: E731
    X, K, F = np.zeros(128), np.zeros(128), np.zeros(128)
    q = _V / f(_R)
    X[0], K[0], F[0] = q, _R / q, 1.0
    X[127], F[127] = _R, f(_R)
    d, t = _R, _R
    for i in range(126, 0, -1):
        d = math.sqrt(-2.0 * math.log(_V / d + f(d)))
        K[i + 1] = d / t
        t = d
        X[i], F[i] = d, f(d)
    return X, K, F


X, K, F = _tables()
UNIT = 2.0**-53
#: The bits of 2^52: set over a 52-bit integer a, they make the double 2^52 + a exactly. Lane loops
#: convert integers to doubles this way: AVX2 has no instruction for 64-bit integers, and a loop
#: with a conversion would not vectorise.
EXPONENT_52 = np.uint64(0x4330000000000000)


@helper
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@helper
def next_uint64(s0, s1, s2, s3):
    """One xoshiro256++ output and the next state: (output, s0, s1, s2, s3)."""
    result = _rotl(s0 + s3, 23) + s0
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    return result, s0, s1, s2, _rotl(s3, 45)


@helper
def next_double(s0, s1, s2, s3):
    """A uniform double in [0, 1) from the top 53 bits, and the next state."""
    u, s0, s1, s2, s3 = next_uint64(s0, s1, s2, s3)
    return (u >> np.uint64(11)) * UNIT, s0, s1, s2, s3


@helper
def accept_at_once(u):
    """The ziggurat's first test on one output u: (x, i, negative, accepted), x = U X[i] ≥ 0."""
    i = np.int64(u & np.uint64(127))
    negative = (u >> np.uint64(7)) & np.uint64(1)
    U = (u >> np.uint64(11)) * UNIT
    return U * X[i], i, negative, U < K[i]


@helper
def normal_after(u, s0, s1, s2, s3):
    """The ziggurat's normal when its draw u failed the first test: (x, s0, s1, s2, s3)."""
    while True:
        x, i, negative, _ = accept_at_once(u)
        if i == 0:  # the tail beyond r (Marsaglia 1964)
            while True:
                a, s0, s1, s2, s3 = next_double(s0, s1, s2, s3)
                b, s0, s1, s2, s3 = next_double(s0, s1, s2, s3)
                xx, yy = -math.log(1.0 - a) / _R, -math.log(1.0 - b)
                if yy + yy >= xx * xx:
                    return (-(_R + xx) if negative else _R + xx), s0, s1, s2, s3
        c, s0, s1, s2, s3 = next_double(s0, s1, s2, s3)
        if F[i] + c * (F[i - 1] - F[i]) < math.exp(-0.5 * x * x):
            return (-x if negative else x), s0, s1, s2, s3
        u, s0, s1, s2, s3 = next_uint64(s0, s1, s2, s3)
        x, i, negative, accepted = accept_at_once(u)
        if accepted:
            return (-x if negative else x), s0, s1, s2, s3


@helper
def normal(s0, s1, s2, s3):
    """A standard normal (ziggurat) and the next state: (x, s0, s1, s2, s3)."""
    u, s0, s1, s2, s3 = next_uint64(s0, s1, s2, s3)
    x, i, negative, accepted = accept_at_once(u)
    if accepted:
        return (-x if negative else x), s0, s1, s2, s3
    return normal_after(u, s0, s1, s2, s3)


@helper
def fill_normals(state, p, out):
    """Fill the 1-d array ``out`` with normals from row p of ``state`` (paths, 4), advanced in place."""
    s0, s1, s2, s3 = state[p, 0], state[p, 1], state[p, 2], state[p, 3]
    for j in range(out.shape[0]):
        out[j], s0, s1, s2, s3 = normal(s0, s1, s2, s3)
    state[p, 0], state[p, 1], state[p, 2], state[p, 3] = s0, s1, s2, s3


@jit
def normals(state, out):
    """Fill ``out`` (paths, n) with standard normals, row p from stream p (for tests)."""
    for p in range(out.shape[0]):
        fill_normals(state, p, out[p])
    return out
