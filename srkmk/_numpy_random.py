"""numpy's SeedSequence, PCG64 and ``standard_normal``, compiled, bit for bit.

:class:`srkmk.BrownianPaths` gives every path its own numpy stream,
``Generator(PCG64(SeedSequence(entropy, spawn_key=(..., p))))``, so that a path's numbers do
not depend on the chunking. Made one path at a time by numpy, these streams cost about 15 µs
each to create and 11 ns per normal to fill, while holding the GIL for the per-path calls:
for one noise that is about a sixth of a gSRK1.5 step, and the part that did not scale on
two workers. The kernels here make the same numbers without Python and without the GIL:

* ``SeedSequence``: O'Neill's ``seed_seq_fe`` hash as numpy implements it
  (``numpy/random/bit_generator.pyx``: ``hashmix``, ``mix``, ``mix_entropy`` and
  ``generate_state``), on 32-bit words.
* ``PCG64``: the 128-bit LCG with the XSL-RR output (O'Neill, "PCG: a family of simple fast
  space-efficient statistically good algorithms for random number generation", 2014),
  seeded as numpy's ``pcg64_set_seed``; 128-bit products from 32-bit halves.
* ``standard_normal``: numpy's 256-layer ziggurat (``random_standard_normal`` in
  ``numpy/random/src/distributions/distributions.c``) with numpy's own tables, which numba
  ships for its implementation of numpy's Generator.

Without numba, :class:`srkmk.BrownianPaths` uses numpy's Generators themselves. Tests check
these kernels against numpy, bit for bit, including the ziggurat's rare branches.

Words are held in uint64 and masked to 32 bits where numpy's arithmetic is on uint32.
"""
from __future__ import annotations

import math
import operator

import numpy as np

from ._jit import AVAILABLE, helper, jit
from ._random import EXPONENT_52

if AVAILABLE:  # numpy's ziggurat tables (ziggurat_constants.h), as numba copies them
    from numba.np.random import _constants as _zig
    _KI, _WI, _FI = (np.asarray(t) for t in (_zig.ki_double, _zig.wi_double, _zig.fi_double))
    _NOR_R, _NOR_INV_R = float(_zig.ziggurat_nor_r), float(_zig.ziggurat_nor_inv_r)
    _KF = _KI.astype(np.float64)  # exact: every bound is below 2^52
else:  # without numba, numpy draws the normals itself
    _KI = _WI = _FI = _KF = None
    _NOR_R = _NOR_INV_R = None

# --- SeedSequence (numpy/random/bit_generator.pyx) ---------------------------------------------

_MASK32 = np.uint64(0xFFFFFFFF)
_INIT_A, _MULT_A = np.uint64(0x43B0D7E5), np.uint64(0x931E8875)
_INIT_B, _MULT_B = np.uint64(0x8B51F9DD), np.uint64(0x58F38DED)
_MIX_MULT_L, _MIX_MULT_R = np.uint64(0xCA01F9DD), np.uint64(0x4973F715)
_XSHIFT = np.uint64(16)
#: numpy's default pool size, that of every SeedSequence srkmk makes.
POOL_SIZE = 4


def entropy_words(seed: np.random.SeedSequence, pool_size: int = POOL_SIZE) -> np.ndarray:
    """The 32-bit words a child ``SeedSequence(seed.entropy, spawn_key=seed.spawn_key + key,
    pool_size=pool_size)`` hashes before the words of ``key``: the run entropy padded with
    zeros to the pool size (numpy pads whenever there is a spawn key), then the words of
    ``seed.spawn_key``."""
    run = _words(seed.entropy)
    run = run + [0] * max(0, pool_size - len(run))
    return np.array(run + _words(tuple(seed.spawn_key)), dtype=np.uint64)


def _words(x) -> list[int]:
    """numpy's ``_coerce_to_uint32_array`` for ints and (nested) sequences of ints."""
    if isinstance(x, (int, np.integer)):
        n = operator.index(x)
        if n < 0:
            raise ValueError(f"seed entropy must be non-negative, got {n}.")
        words = [n & 0xFFFFFFFF]
        while n >= 2**32:
            n >>= 32
            words.append(n & 0xFFFFFFFF)
        return words
    return [w for v in x for w in _words(v)]


@helper
def _hashmix(value, hash_const):
    """numpy's ``hashmix``: (mixed value, next hash constant)."""
    value = (value ^ hash_const) & _MASK32
    hash_const = (hash_const * _MULT_A) & _MASK32
    value = (value * hash_const) & _MASK32
    return value ^ (value >> _XSHIFT), hash_const


@helper
def _mix(x, y):
    result = (_MIX_MULT_L * x - _MIX_MULT_R * y) & _MASK32
    return result ^ (result >> _XSHIFT)


@helper
def _append_words(entropy, n, value):
    """Append the 32-bit words of ``value`` ≥ 0 (at least one) to ``entropy`` at n; the new n."""
    entropy[n] = value & _MASK32
    n += 1
    value >>= np.uint64(32)
    while value > 0:
        entropy[n] = value & _MASK32
        n += 1
        value >>= np.uint64(32)
    return n


@helper
def _pool(entropy, n, pool):
    """``mix_entropy``: the pool of the first n words of ``entropy``, into ``pool``."""
    size = pool.shape[0]
    hash_const = _INIT_A
    for i in range(size):
        pool[i], hash_const = _hashmix(entropy[i] if i < n else np.uint64(0), hash_const)
    for i_src in range(size):
        for i_dst in range(size):
            if i_src != i_dst:
                mixed, hash_const = _hashmix(pool[i_src], hash_const)
                pool[i_dst] = _mix(pool[i_dst], mixed)
    for i_src in range(size, n):
        for i_dst in range(size):
            mixed, hash_const = _hashmix(entropy[i_src], hash_const)
            pool[i_dst] = _mix(pool[i_dst], mixed)


@helper
def _generate_state64(pool, out):
    """``generate_state(len(out), np.uint64)`` from the pool: little-endian pairs of words."""
    hash_const = _INIT_B
    for i in range(2 * out.shape[0]):
        value = (pool[i % pool.shape[0]] ^ hash_const) & _MASK32
        hash_const = (hash_const * _MULT_B) & _MASK32
        value = (value * hash_const) & _MASK32
        value ^= value >> _XSHIFT
        if i % 2 == 0:
            out[i // 2] = value
        else:
            out[i // 2] |= value << np.uint64(32)


@jit
def child_states(prefix, pool_size, first_path, suffix, out):
    """``SeedSequence(entropy, spawn_key=key + (p, *suffix), pool_size=pool_size)
    .generate_state(W, np.uint64)`` for p = first_path, first_path + 1, … into the rows of
    out (paths, W), where ``prefix = entropy_words(SeedSequence(entropy, spawn_key=key))``."""
    entropy = np.empty(prefix.shape[0] + 2 * (1 + suffix.shape[0]), dtype=np.uint64)
    entropy[:prefix.shape[0]] = prefix
    pool = np.empty(pool_size, dtype=np.uint64)
    for i in range(out.shape[0]):
        n = _append_words(entropy, prefix.shape[0], np.uint64(first_path + i))
        for v in suffix:
            n = _append_words(entropy, n, v)
        _pool(entropy, n, pool)
        _generate_state64(pool, out[i])
    return out


# --- PCG64 (numpy/random/src/pcg64/pcg64.h) ---------------------------------------------------

_MULT_HI, _MULT_LO = np.uint64(2549297995355413924), np.uint64(4865540595714422341)


@helper
def _mulhi(a, b):
    """The high 64 bits of the 128-bit product of two uint64."""
    a0, a1, b0, b1 = a & _MASK32, a >> np.uint64(32), b & _MASK32, b >> np.uint64(32)
    t = a1 * b0 + ((a0 * b0) >> np.uint64(32))
    w = (t & _MASK32) + a0 * b1
    return a1 * b1 + (t >> np.uint64(32)) + (w >> np.uint64(32))


@helper
def _step(hi, lo, inc_hi, inc_lo):
    """state · multiplier + inc mod 2^128, on (hi, lo) halves."""
    new_hi = _mulhi(lo, _MULT_LO) + lo * _MULT_HI + hi * _MULT_LO
    new_lo = lo * _MULT_LO
    lo = new_lo + inc_lo
    return new_hi + inc_hi + np.uint64(lo < new_lo), lo


@helper
def next_uint64(hi, lo, inc_hi, inc_lo):
    """One PCG64 output and the state's next (hi, lo) halves: (output, hi, lo)."""
    hi, lo = _step(hi, lo, inc_hi, inc_lo)
    x, rot = hi ^ lo, hi >> np.uint64(58)
    return (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63))), hi, lo


@helper
def _next_double(hi, lo, inc_hi, inc_lo):
    r, hi, lo = next_uint64(hi, lo, inc_hi, inc_lo)
    return (r >> np.uint64(11)) * (1.0 / 9007199254740992.0), hi, lo


@jit
def pcg64_states(seeds, out):
    """PCG64 states (4, P) from ``generate_state(4, np.uint64)`` words (P, 4), as numpy's
    ``pcg64_set_seed``: seed = words 0–1, increment = (words 2–3 << 1) | 1 (in 128 bits).
    Rows of the state: the high and low halves of the state, then of the increment."""
    for p in range(seeds.shape[0]):
        inc_hi = (seeds[p, 2] << np.uint64(1)) | (seeds[p, 3] >> np.uint64(63))
        inc_lo = (seeds[p, 3] << np.uint64(1)) | np.uint64(1)
        hi, lo = _step(np.uint64(0), np.uint64(0), inc_hi, inc_lo)
        lo_sum = lo + seeds[p, 1]
        hi, lo = _step(hi + seeds[p, 0] + np.uint64(lo_sum < lo), lo_sum, inc_hi, inc_lo)
        out[0, p], out[1, p], out[2, p], out[3, p] = hi, lo, inc_hi, inc_lo
    return out


# --- standard_normal (numpy/random/src/distributions/distributions.c) ------------------------

@helper
def _first_test(r):
    """The ziggurat's first test on a draw r: (x, accepted); 99.3% of draws end here."""
    idx = np.int64(r & np.uint64(0xFF))
    rabs = (r >> np.uint64(9)) & np.uint64(0x000FFFFFFFFFFFFF)
    x = rabs * _WI[idx]
    if (r >> np.uint64(8)) & np.uint64(1):
        x = -x
    return x, rabs < _KI[idx]


@helper
def _normal_after(r, hi, lo, inc_hi, inc_lo):
    """The normal of a draw r that failed the first test, drawing more: (x, hi, lo)."""
    while True:
        idx = np.int64(r & np.uint64(0xFF))
        rabs = (r >> np.uint64(9)) & np.uint64(0x000FFFFFFFFFFFFF)
        x, _ = _first_test(r)
        if idx == 0:  # the tail beyond r (Marsaglia 1964)
            while True:
                u, hi, lo = _next_double(hi, lo, inc_hi, inc_lo)
                v, hi, lo = _next_double(hi, lo, inc_hi, inc_lo)
                xx, yy = -_NOR_INV_R * math.log1p(-u), -math.log1p(-v)
                if yy + yy > xx * xx:
                    return (-(_NOR_R + xx) if (rabs >> np.uint64(8)) & np.uint64(1) else _NOR_R + xx), hi, lo
        u, hi, lo = _next_double(hi, lo, inc_hi, inc_lo)
        if (_FI[idx - 1] - _FI[idx]) * u + _FI[idx] < math.exp(-0.5 * x * x):
            return x, hi, lo
        r, hi, lo = next_uint64(hi, lo, inc_hi, inc_lo)
        x, accepted = _first_test(r)
        if accepted:
            return x, hi, lo


_LANES, _TILE = 64, 32


@jit
def standard_normals(states, out):
    """Fill out (P, …) with standard normals, row p in C order from PCG64 stream p of
    ``states`` (4, P), advanced in place: numpy's ``Generator.standard_normal(out=out[p])``.

    Lanes of 64 paths draw their j-th normal together, branch-free so that the loop
    vectorises: the 52-bit uniform becomes a double by setting 2^52's exponent over it (exact,
    where AVX2 has no integer conversion), and the rare paths that fail the first test then
    finish on their own. Normals go out in tiles of 32 per path."""
    flat = out.reshape(out.shape[0], -1)
    P, N = flat.shape
    hi, lo = np.empty(_LANES, np.uint64), np.empty(_LANES, np.uint64)
    inc_hi, inc_lo = np.empty(_LANES, np.uint64), np.empty(_LANES, np.uint64)
    draw, signed_bits, layer = np.empty(_LANES, np.uint64), np.empty(_LANES, np.uint64), np.empty(_LANES, np.int64)
    signed_2p52 = signed_bits.view(np.float64)  # ±(2^52 + rabs)
    accepted = np.empty(_LANES, np.bool_)
    tile = np.empty(_TILE * _LANES)
    for p0 in range(0, P, _LANES):
        valid = min(_LANES, P - p0)
        for p in range(valid):
            q = p0 + p
            hi[p], lo[p], inc_hi[p], inc_lo[p] = states[0, q], states[1, q], states[2, q], states[3, q]
        for j0 in range(0, N, _TILE):
            width = min(_TILE, N - j0)
            for jj in range(width):
                all_accepted = True
                for p in range(valid):
                    r, hi[p], lo[p] = next_uint64(hi[p], lo[p], inc_hi[p], inc_lo[p])
                    draw[p], layer[p] = r, np.int64(r & np.uint64(0xFF))
                    signed_bits[p] = ((r >> np.uint64(9)) & np.uint64(0x000FFFFFFFFFFFFF)) | EXPONENT_52 \
                        | (((r >> np.uint64(8)) & np.uint64(1)) << np.uint64(63))
                for p in range(valid):
                    i = layer[p]
                    rabs = abs(signed_2p52[p]) - 4503599627370496.0
                    x = rabs * _WI[i]
                    tile[jj * _LANES + p] = -x if signed_2p52[p] < 0.0 else x
                    accepted[p] = rabs < _KF[i]
                    all_accepted &= accepted[p]
                if not all_accepted:
                    for p in range(valid):
                        if not accepted[p]:
                            tile[jj * _LANES + p], hi[p], lo[p] = _normal_after(draw[p], hi[p], lo[p],
                                                                                inc_hi[p], inc_lo[p])
            for p in range(valid):
                for jj in range(width):
                    flat[p0 + p, j0 + jj] = tile[jj * _LANES + p]
        for p in range(valid):
            states[0, p0 + p], states[1, p0 + p] = hi[p], lo[p]
    return out
