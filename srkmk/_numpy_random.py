"""numpy's SeedSequence, PCG64 and ``standard_normal``, ported bit for bit.

:class:`srkmk.BrownianPaths` gives every path its own numpy stream,
``Generator(PCG64(SeedSequence(entropy, spawn_key=(..., p))))``, so that a path's numbers do
not depend on the chunking. numpy makes them one path at a time, with a Python call per path
that holds the GIL; the same numbers come here from one compiled call per chunk and block,
without the GIL:

* ``SeedSequence``: O'Neill's ``seed_seq_fe`` hash as numpy implements it
  (``numpy/random/bit_generator.pyx``: ``hashmix``, ``mix``, ``mix_entropy`` and
  ``generate_state``), compiled; the words before a path's index are hashed once for all paths.
* ``PCG64``, compiled: the 128-bit LCG with the XSL-RR output (O'Neill, "PCG: a family of
  simple fast space-efficient statistically good algorithms for random number generation",
  2014), seeded as numpy's ``pcg64_set_seed``; 128-bit products from 32-bit halves.
* ``standard_normal``, compiled, in lanes of paths and without the GIL: numpy's 256-layer
  ziggurat (``random_standard_normal`` in ``numpy/random/src/distributions/distributions.c``)
  with numpy's own tables, which numba ships for its implementation of numpy's Generator.

The Lévy areas draw from another generator, :mod:`srkmk._random` (xoshiro256++ and a 128-layer
ziggurat), which is not numpy's and stays apart: it is cheaper, and the areas' numbers are its.

Without numba, :class:`srkmk.BrownianPaths` uses numpy's Generators themselves. Tests check
all of it against numpy, bit for bit, the ziggurat's rare branches included.
"""
from __future__ import annotations

import math
import operator

import numpy as np

from ._jit import AVAILABLE, helper, inline, jit
from ._random import EXPONENT_52

if AVAILABLE:  # numpy's ziggurat tables (ziggurat_constants.h), as numba copies them
    from numba.np.random import _constants as _zig
    _KI, _WI, _FI = (np.asarray(t) for t in (_zig.ki_double, _zig.wi_double, _zig.fi_double))
    _NOR_R, _NOR_INV_R = float(_zig.ziggurat_nor_r), float(_zig.ziggurat_nor_inv_r)
    _KF = _KI.astype(np.float64)  # exact: every bound is below 2^52
else:  # without numba, numpy draws the normals itself
    _KI = _WI = _FI = _KF = None
    _NOR_R = _NOR_INV_R = None

# uint64 constants as globals: numba freezes a global once, but types a call np.uint64(k) at every use
_U0, _U1, _U8, _U9, _U11, _U32, _U58, _U63, _U64 = (np.uint64(k) for k in (0, 1, 8, 9, 11, 32, 58, 63, 64))
_BYTE, _MASK32, _MASK52 = np.uint64(0xFF), np.uint64(0xFFFFFFFF), np.uint64(0x000FFFFFFFFFFFFF)

# --- SeedSequence (numpy/random/bit_generator.pyx), compiled over paths ----------------------

# numpy's constants, as uint64 (the hash works mod 2^32 in uint64 words)
_INIT_A, _MULT_A = np.uint64(0x43B0D7E5), np.uint64(0x931E8875)
_INIT_B, _MULT_B = np.uint64(0x8B51F9DD), np.uint64(0x58F38DED)
_MIX_MULT_L, _MIX_NEG_R = np.uint64(0xCA01F9DD), np.uint64(2**32 - 0x4973F715)  # -R mod 2^32
_XSHIFT = np.uint64(16)
#: numpy's default pool size, that of every SeedSequence srkmk makes.
POOL_SIZE = 4


def child_words(seed: np.random.SeedSequence, paths: range, suffix: tuple[int, ...] = (), n_words: int = 4,
                pool_size: int = POOL_SIZE) -> np.ndarray:
    """``SeedSequence(seed.entropy, spawn_key=seed.spawn_key + (p, *suffix), pool_size=pool_size)
    .generate_state(n_words, np.uint64)`` for every p in ``paths``: (len(paths), n_words) uint64.

    The words before p are the same for every path, so their part of the hash is done once."""
    prefix = _words(seed.entropy)
    prefix += [0] * max(0, pool_size - len(prefix))  # numpy pads whenever there is a spawn key
    prefix += _words(tuple(seed.spawn_key))
    out, pools = np.empty((len(paths), n_words), dtype=np.uint64), np.empty((2, pool_size), dtype=np.uint64)
    return _child_words(np.array(prefix, np.uint64), np.array(_words(tuple(suffix)), np.uint64),
                        np.uint64(paths.start), pools, out)


@helper
def _hash(value, hash_const, mult):
    """numpy's ``hashmix`` (mult = MULT_A), and ``generate_state``'s hash (MULT_B), on one word:
    (hash, next hash constant)."""
    value ^= hash_const
    hash_const = (hash_const * mult) & _MASK32
    value = (value * hash_const) & _MASK32
    return value ^ (value >> _XSHIFT), hash_const


@helper
def _mix(x, y):
    """numpy's ``mix``: L·x − R·y mod 2^32, then the xorshift."""
    result = (((_MIX_MULT_L * x) & _MASK32) + ((_MIX_NEG_R * y) & _MASK32)) & _MASK32
    return result ^ (result >> _XSHIFT)


@inline
def _mix_in(pool, word, hash_const):
    """``mix_entropy``'s step for a word past the pool's first fill: mix its hash into every
    entry of ``pool``, in place. Returns the next hash constant."""
    for i in range(pool.size):
        hashed, hash_const = _hash(word, hash_const, _MULT_A)
        pool[i] = _mix(pool[i], hashed)
    return hash_const


@jit(refcount=False)
def _child_words(prefix, tail, start, pools, out):
    """The words of :func:`child_words` for paths start, start + 1, …: row k of ``out`` (P, n_words)
    from the entropy ``prefix``, then the path's index (one word, two past 2^32), then ``tail``.
    ``pools`` (2, pool_size) is scratch: the pool of the shared prefix, and a path's."""
    shared, pool = pools[0], pools[1]
    pool_size = pool.size
    hash_const = _INIT_A
    for i in range(pool_size):  # mix_entropy: the pool's first fill, then its entries into each other
        shared[i], hash_const = _hash(prefix[i], hash_const, _MULT_A)
    for i_src in range(pool_size):
        for i_dst in range(pool_size):
            if i_src != i_dst:
                hashed, hash_const = _hash(shared[i_src], hash_const, _MULT_A)
                shared[i_dst] = _mix(shared[i_dst], hashed)
    for i in range(pool_size, prefix.size):
        hash_const = _mix_in(shared, prefix[i], hash_const)
    shared_const, p = hash_const, start
    for k in range(out.shape[0]):
        for i in range(pool_size):  # (a slice assignment would compile numba's shape-error strings: 2 s)
            pool[i] = shared[i]
        hash_const = _mix_in(pool, p & _MASK32, shared_const)
        if p > _MASK32:
            hash_const = _mix_in(pool, p >> _U32, hash_const)
        for word in tail:
            hash_const = _mix_in(pool, word, hash_const)
        hash_const = _INIT_B  # generate_state: 2 n_words uint32 words, paired into uint64
        for i in range(out.shape[1]):
            low, hash_const = _hash(pool[(2 * i) % pool_size], hash_const, _MULT_B)
            high, hash_const = _hash(pool[(2 * i + 1) % pool_size], hash_const, _MULT_B)
            out[k, i] = low | (high << _U32)
        p += _U1
    return out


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


# --- PCG64 (numpy/random/src/pcg64/pcg64.h) ---------------------------------------------------

_MULT_HI, _MULT_LO = np.uint64(2549297995355413924), np.uint64(4865540595714422341)


@helper
def _mulhi(a, b):
    """The high 64 bits of the 128-bit product of two uint64."""
    a0, a1, b0, b1 = a & _MASK32, a >> _U32, b & _MASK32, b >> _U32
    t = a1 * b0 + ((a0 * b0) >> _U32)
    w = (t & _MASK32) + a0 * b1
    return a1 * b1 + (t >> _U32) + (w >> _U32)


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
    x, rot = hi ^ lo, hi >> _U58
    return (x >> rot) | (x << ((_U64 - rot) & _U63)), hi, lo


@helper
def _next_double(hi, lo, inc_hi, inc_lo):
    r, hi, lo = next_uint64(hi, lo, inc_hi, inc_lo)
    return (r >> _U11) * (1.0 / 9007199254740992.0), hi, lo


@jit
def pcg64_states(seeds, out):
    """PCG64 states (4, P) from ``generate_state(4, np.uint64)`` words (P, 4), as numpy's
    ``pcg64_set_seed``: seed = words 0–1, increment = (words 2–3 << 1) | 1 (in 128 bits).
    Rows of the state: the high and low halves of the state, then of the increment."""
    for p in range(seeds.shape[0]):
        inc_hi = (seeds[p, 2] << _U1) | (seeds[p, 3] >> _U63)
        inc_lo = (seeds[p, 3] << _U1) | _U1
        hi, lo = _step(_U0, _U0, inc_hi, inc_lo)
        lo_sum = lo + seeds[p, 1]
        hi, lo = _step(hi + seeds[p, 0] + np.uint64(lo_sum < lo), lo_sum, inc_hi, inc_lo)
        out[0, p], out[1, p], out[2, p], out[3, p] = hi, lo, inc_hi, inc_lo
    return out


# --- standard_normal (numpy/random/src/distributions/distributions.c) ------------------------

@helper
def _first_test(r):
    """The ziggurat's first test on a draw r: (x, accepted); 99.3% of draws end here."""
    idx = np.int64(r & _BYTE)
    rabs = (r >> _U9) & _MASK52
    x = rabs * _WI[idx]
    if (r >> _U8) & _U1:
        x = -x
    return x, rabs < _KI[idx]


@helper
def _normal_after(r, hi, lo, inc_hi, inc_lo):
    """The normal of a draw r that failed the first test, drawing more: (x, hi, lo)."""
    while True:  # numpy's loop, from its first test on r (known to fail on the first pass)
        x, accepted = _first_test(r)
        if accepted:
            return x, hi, lo
        idx = np.int64(r & _BYTE)
        rabs = (r >> _U9) & _MASK52
        if idx == 0:  # the tail beyond ziggurat_nor_r (Marsaglia 1964)
            while True:
                u, hi, lo = _next_double(hi, lo, inc_hi, inc_lo)
                v, hi, lo = _next_double(hi, lo, inc_hi, inc_lo)
                xx, yy = -_NOR_INV_R * math.log1p(-u), -math.log1p(-v)
                if yy + yy > xx * xx:
                    return (-(_NOR_R + xx) if (rabs >> _U8) & _U1 else _NOR_R + xx), hi, lo
        u, hi, lo = _next_double(hi, lo, inc_hi, inc_lo)
        if (_FI[idx - 1] - _FI[idx]) * u + _FI[idx] < math.exp(-0.5 * x * x):
            return x, hi, lo
        r, hi, lo = next_uint64(hi, lo, inc_hi, inc_lo)


_LANES, _TILE = 64, 32


def standard_normals(states, out):
    """Fill out (P, N) with standard normals, row p from PCG64 stream p of ``states`` (4, P),
    advanced in place: numpy's ``Generator.standard_normal(out=out[p])``."""
    words = np.empty((6, _LANES), np.uint64)
    _standard_normals(states, out, words, words[5].view(np.float64), np.empty(_LANES, np.bool_),
                      np.empty(_TILE * _LANES))
    return out


@jit(refcount=False)
def _standard_normals(states, out, words, signed_2p52, accepted, tile):
    """:func:`standard_normals` on its scratch: ``words`` (6, 64) uint64, the rows the lane's PCG64
    states (hi, lo, inc_hi, inc_lo), its draws and their signed bits, which ``signed_2p52`` (64,)
    views as the doubles ±(2^52 + rabs); ``accepted`` (64,) bool and a tile (32 · 64,).

    Lanes of 64 paths draw their j-th normal together, branch-free so that the loop
    vectorises: the 52-bit uniform becomes a double by setting 2^52's exponent over it (exact,
    where AVX2 has no integer conversion), and the rare paths that fail the first test then
    finish on their own. Normals go out in tiles of 32 per path."""
    P, N = out.shape
    hi, lo, inc_hi, inc_lo, draw, signed_bits = words[0], words[1], words[2], words[3], words[4], words[5]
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
                    draw[p] = r
                    signed_bits[p] = ((r >> _U9) & _MASK52) | EXPONENT_52 \
                        | (((r >> _U8) & _U1) << _U63)
                for p in range(valid):
                    i = np.int64(draw[p] & _BYTE)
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
                    out[p0 + p, j0 + jj] = tile[jj * _LANES + p]
        for p in range(valid):
            states[0, p0 + p], states[1, p0 + p] = hi[p], lo[p]
