"""The compiled generator of the Lévy-area normals (srkmk._random): xoshiro256++ against a
plain-Python reference, and the ziggurat normals against the normal law.

Tolerances: 5 standard errors (seeds fixed), KS and chi-square p-values > 1e-3.
"""
import numpy as np
from scipy import stats

from srkmk import _jit, _random

MASK = 2**64 - 1


def xoshiro_reference(state, count):
    """xoshiro256++ (Blackman & Vigna 2021) in Python integers."""
    s = [int(x) for x in state]
    rotl = lambda x, k: ((x << k) | (x >> (64 - k))) & MASK  # noqa: E731
    out = []
    for _ in range(count):
        out.append((rotl((s[0] + s[3]) & MASK, 23) + s[0]) & MASK)
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
    return out, s


def test_xoshiro_matches_reference():
    state = np.random.SeedSequence(7).generate_state(4, np.uint64)
    expected, final = xoshiro_reference(state, 1000)
    s = tuple(np.uint64(x) for x in state)
    next_uint64 = _jit.python_callable(_random.next_uint64)
    got = []
    with np.errstate(over="ignore"):
        for _ in range(1000):
            u, *s = next_uint64(*s)
            got.append(int(u) % 2**64)
            s = [np.uint64(int(x) % 2**64) for x in s]  # keep the Python-side state unsigned
    assert got == expected and [int(x) for x in s] == final
    assert expected[0] != expected[1]


def test_xoshiro_first_output_of_state_1234():
    out, _ = xoshiro_reference([1, 2, 3, 4], 1)
    assert out == [41943041]  # rotl(1 + 4, 23) + 1


def _normals(n, seed=3, rows=1):
    state = np.stack([np.random.SeedSequence(seed, spawn_key=(k,)).generate_state(4, np.uint64)
                      for k in range(rows)])
    with np.errstate(over="ignore"):
        return _random.normals(state, np.empty((rows, n)))


def assert_mean(samples, expected, what):
    se = samples.std(ddof=1) / np.sqrt(samples.size)
    assert abs(samples.mean() - expected) <= 5 * se, f"{what}: {samples.mean()} vs {expected} (SE {se})"


def test_ziggurat_normal_law():
    x = _normals(4_000_000).ravel()
    assert_mean(x, 0.0, "mean")
    assert_mean(x * x, 1.0, "variance")
    assert_mean(x**3, 0.0, "third moment")
    assert_mean(x**4, 3.0, "fourth moment")
    assert stats.kstest(x[:1_000_000], "norm").pvalue > 1e-3
    # tail beyond the base layer's edge r: the only place the tail algorithm acts
    tail = np.abs(x) > _random._R
    assert_mean(tail.astype(float), 2 * stats.norm.sf(_random._R), "P(|Z| > r)")
    # 100 equiprobable bins (every layer and wedge of the ziggurat is visited)
    edges = stats.norm.ppf(np.linspace(0, 1, 101))
    counts = np.histogram(x, edges)[0]
    assert stats.chisquare(counts).pvalue > 1e-3


def test_ziggurat_consecutive_values_uncorrelated():
    x = _normals(2_000_000).ravel()
    assert_mean(x[1:] * x[:-1], 0.0, "lag-1 correlation")
    assert_mean(x[1:] ** 2 * x[:-1] ** 2, 1.0, "lag-1 correlation of squares")


def test_streams_are_independent_and_reproducible():
    a, b = _normals(1000, rows=2), _normals(1000, rows=2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[0], a[1])
    wide = _normals(200_000, rows=2)
    assert_mean(wide[0] * wide[1], 0.0, "cross-stream correlation")
