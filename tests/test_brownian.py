"""Tests for srkmk.brownian: moments, exact aggregation (Chen's relation), reproducibility.

Statistical tolerances are Z_TOL = 5 standard errors of the estimator, with the standard
error estimated from the same sample (a Gaussian-tail false alarm rate of ~6e-7 per check;
all seeds are fixed so the outcome is deterministic anyway).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

import srkmk
from srkmk import BrownianPaths, Solver, coarsen, simulate, solve

Z_TOL = 5.0  # standard errors; see module docstring


def assert_mean(samples, expected, what):
    """|mean(samples) − expected| ≤ 5 SE, SE = std(samples)/√N."""
    samples = np.asarray(samples).ravel()
    se = samples.std(ddof=1) / np.sqrt(samples.size)
    est = samples.mean()
    assert abs(est - expected) <= Z_TOL * se, f"{what}: {est} vs {expected} (SE {se})"


def check_moments(dW, I10, h):
    """ΔW, I10 on steps of length h: zero means, Var ΔW = h, Var I10 = h³/3, Cov = h²/2.

    The second moments are estimated about the known mean 0, so each is a sample mean of
    products and its SE is the sample std of the products over √N.
    """
    x, y = dW.ravel(), I10.ravel()
    assert_mean(x, 0.0, "E dW")
    assert_mean(y, 0.0, "E I10")
    assert_mean(x * x, h, "Var dW")
    assert_mean(y * y, h**3 / 3, "Var I10")
    assert_mean(x * y, h**2 / 2, "Cov(dW, I10)")


# --------------------------------------------------------------------------- moments
def test_fine_moments():
    bp = BrownianPaths(n_paths=20000, n_noise=1, T=1.0, n_steps=4, seed=2024)
    assert bp.h == 0.25
    dW, I10 = bp.increments()
    assert dW.shape == I10.shape == (4, 20000, 1)
    check_moments(dW, I10, bp.h)


def test_fine_moments_are_sensitive():
    """Negative control: the same check rejects I10 with a wrong variance (ζ-term doubled)."""
    bp = BrownianPaths(n_paths=20000, n_noise=1, T=1.0, n_steps=4, seed=2024)
    dW, I10 = bp.increments()
    wrong = I10 + (I10 - 0.5 * bp.h * dW)  # Var = h³/3 + h³/4 (wrong), Cov unchanged
    with pytest.raises(AssertionError, match="Var I10"):
        check_moments(dW, wrong, bp.h)


def test_multidimensional_noise_components_independent():
    bp = BrownianPaths(n_paths=5000, n_noise=3, T=1.0, n_steps=4, seed=7)
    dW, I10 = bp.increments()
    assert dW.shape == (4, 5000, 3)
    for k in range(3):
        check_moments(dW[..., k], I10[..., k], bp.h)
    # E[ΔW_1 ΔW_2] = 0 (independent components), 5 SE.
    assert_mean(dW[..., 0] * dW[..., 1], 0.0, "Cov(dW1, dW2)")
    assert_mean(dW[..., 0] * I10[..., 2], 0.0, "Cov(dW1, I10_3)")


# --------------------------------------------------------------------------- exact aggregation
@pytest.fixture(scope="module")
def fine():
    bp = BrownianPaths(n_paths=50, n_noise=2, T=1.0, n_steps=64, seed=11)
    dW, I10 = bp.increments()
    return bp, dW, I10


@pytest.mark.parametrize("factor", [1, 2, 4, 16, 64])
def test_coarsen_matches_direct_reconstruction(fine, factor):
    bp, dW, I10 = fine
    h = bp.h
    cdW, cI10 = coarsen(dW, I10, h, factor)
    n_coarse = 64 // factor
    assert cdW.shape == cI10.shape == (n_coarse,) + dW.shape[1:]
    W = np.concatenate([np.zeros((1,) + dW.shape[1:]), np.cumsum(dW, axis=0)])  # W at t_0..t_64
    for c in range(n_coarse):
        k0, k1 = c * factor, (c + 1) * factor
        # ΔW over the coarse step, and
        # I10 = ∫ (W_s − W_{t0}) ds = Σ_k [I10_k + h (W_{t_k} − W_{t0})]  (exact for each piece).
        expected_dW = W[k1] - W[k0]
        expected_I10 = I10[k0:k1].sum(axis=0) + h * (W[k0:k1] - W[k0]).sum(axis=0)
        # 1e-14: sums of ≤ 64 terms of size ≤ ~1 in different order; rounding is ~1e-16 each.
        np.testing.assert_allclose(cdW[c], expected_dW, rtol=0, atol=1e-14)
        np.testing.assert_allclose(cI10[c], expected_I10, rtol=0, atol=1e-14)


def test_coarsen_sums_dW_exactly(fine):
    bp, dW, I10 = fine
    cdW, _ = coarsen(dW, I10, bp.h, 64)
    # 1e-14: reordering a 64-term float sum.
    np.testing.assert_allclose(cdW[0], dW.sum(axis=0), rtol=0, atol=1e-14)


def test_coarsen_two_halves_by_chen(fine):
    """Two adjacent intervals: I10 = Z_a + Z_b + ΔW_a h_b (MATH §6), with h_b = 32 h."""
    bp, dW, I10 = fine
    a_dW, a_I10 = coarsen(dW[:32], I10[:32], bp.h, 32)
    b_dW, b_I10 = coarsen(dW[32:], I10[32:], bp.h, 32)
    c_dW, c_I10 = coarsen(dW, I10, bp.h, 64)
    np.testing.assert_allclose(c_dW, a_dW + b_dW, rtol=0, atol=1e-14)  # rounding only
    np.testing.assert_allclose(c_I10, a_I10 + b_I10 + a_dW * (32 * bp.h), rtol=0, atol=1e-14)


def test_coarsen_associative(fine):
    bp, dW, I10 = fine
    h = bp.h
    d4 = coarsen(dW, I10, h, 4)
    d22 = coarsen(*coarsen(dW, I10, h, 2), 2 * h, 2)
    d8 = coarsen(dW, I10, h, 8)
    d242 = coarsen(*coarsen(*coarsen(dW, I10, h, 2), 2 * h, 4), 8 * h, 1)
    for a, b in ((d4, d22), (d8, d242)):
        for x, y in zip(a, b):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-14)  # rounding only


def test_coarsen_factor_one_is_identity(fine):
    bp, dW, I10 = fine
    a, b = coarsen(dW, I10, bp.h, 1)
    assert np.array_equal(a, dW) and np.array_equal(b, I10)


# --------------------------------------------------------------------------- aggregation in distribution
@pytest.fixture(scope="module")
def coarse_sample():
    bp = BrownianPaths(n_paths=20000, n_noise=1, T=1.0, n_steps=64, seed=99)
    dW, I10 = bp.increments()
    H = 16 * bp.h
    cdW, cI10 = coarsen(dW, I10, bp.h, 16)
    return H, cdW, cI10


def test_coarse_moments(coarse_sample):
    H, cdW, cI10 = coarse_sample
    assert H == 0.25 and cdW.shape == (4, 20000, 1)
    check_moments(cdW, cI10, H)


def test_coarse_I10_conditional_law_ks(coarse_sample):
    """I10 − (H/2)ΔW ~ N(0, H³/12), independent of ΔW, as when sampled on the coarse grid."""
    H, cdW, cI10 = coarse_sample
    resid = (cI10 - 0.5 * H * cdW).ravel()
    z = resid / np.sqrt(H**3 / 12)
    # p > 1e-3: a false-rejection rate of 0.1% for the exact law; the seed is fixed.
    assert stats.kstest(z, "norm").pvalue > 1e-3
    assert stats.kstest(cdW.ravel() / np.sqrt(H), "norm").pvalue > 1e-3
    assert_mean(resid * cdW.ravel(), 0.0, "Cov(dW, I10 - H/2 dW)")


def test_ks_detects_wrong_aggregation():
    """Negative control: aggregating without the Chen cross term is rejected."""
    bp = BrownianPaths(n_paths=20000, n_noise=1, T=1.0, n_steps=64, seed=99)
    dW, I10 = bp.increments()
    H = 16 * bp.h
    naive_I10 = I10.reshape(4, 16, 20000, 1).sum(axis=1)
    cdW = dW.reshape(4, 16, 20000, 1).sum(axis=1)
    z = (naive_I10 - 0.5 * H * cdW).ravel() / np.sqrt(H**3 / 12)
    assert stats.kstest(z, "norm").pvalue < 1e-3


# --------------------------------------------------------------------------- reproducibility, chunks
def test_paths_subrange_bitwise():
    bp = BrownianPaths(n_paths=10, n_noise=2, T=1.0, n_steps=16, seed=5)
    dW_all, I10_all = bp.increments(range(0, 10))
    dW_sub, I10_sub = bp.increments(range(3, 7))
    assert np.array_equal(dW_all[:, 3:7], dW_sub)
    assert np.array_equal(I10_all[:, 3:7], I10_sub)


def test_block_steps_bitwise():
    bp = BrownianPaths(n_paths=6, n_noise=1, T=2.0, n_steps=16, seed=5)
    parts = {}
    for block in (1, 4, 16):
        blocks = list(bp.blocks(range(6), block))
        assert len(blocks) == 16 // block
        assert all(d.shape == (block, 6, 1) for d, _ in blocks)
        parts[block] = (np.concatenate([d for d, _ in blocks]), np.concatenate([i for _, i in blocks]))
    for block in (1, 4):
        assert np.array_equal(parts[block][0], parts[16][0])
        assert np.array_equal(parts[block][1], parts[16][1])


def test_blocks_yield_fresh_arrays():
    """Consumers may keep yielded blocks; later blocks must not overwrite earlier ones."""
    bp = BrownianPaths(n_paths=3, n_noise=1, T=1.0, n_steps=8, seed=1)
    kept = list(bp.blocks(range(3), 2))
    ref_dW, ref_I10 = bp.increments()
    assert np.array_equal(np.concatenate([d for d, _ in kept]), ref_dW)
    assert np.array_equal(np.concatenate([i for _, i in kept]), ref_I10)


def _draw(seed):
    return BrownianPaths(n_paths=4, n_noise=1, T=1.0, n_steps=8, seed=seed).increments()


def test_same_seed_same_numbers():
    a, b = _draw(123), _draw(123)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    c = _draw(124)
    assert not np.array_equal(a[0], c[0])
    assert not np.array_equal(a[1], c[1])


def test_seed_types():
    int_draw = _draw(42)
    ss_draw = _draw(np.random.SeedSequence(42))
    assert np.array_equal(int_draw[0], ss_draw[0])  # an int seed is SeedSequence(int)
    g1 = _draw(np.random.default_rng(8))
    g2 = _draw(np.random.default_rng(8))
    assert np.array_equal(g1[0], g2[0]) and np.array_equal(g1[1], g2[1])
    assert not np.array_equal(g1[0], int_draw[0])
    assert _draw(np.int64(42))[0].tobytes() == int_draw[0].tobytes()
    none_draw = _draw(None)
    assert np.isfinite(none_draw[0]).all()


@pytest.mark.parametrize("seed", [-1, "a", 1.5, True])
def test_bad_seed(seed):
    with pytest.raises(ValueError, match="`seed`"):
        BrownianPaths(n_paths=2, n_noise=1, T=1.0, n_steps=4, seed=seed)


# --------------------------------------------------------------------------- bad input
def test_block_steps_must_divide():
    bp = BrownianPaths(n_paths=2, n_noise=1, T=1.0, n_steps=16, seed=0)
    with pytest.raises(ValueError, match="`block_steps`"):
        next(bp.blocks(range(2), 3))
    for bad in (0, -4, 2.0):
        with pytest.raises(ValueError, match="`block_steps`"):
            next(bp.blocks(range(2), bad))


@pytest.mark.parametrize("paths", [range(0, 3), range(-1, 2), range(0, 2, 2), [0, 1], range(2, 3)])
def test_paths_out_of_range(paths):
    bp = BrownianPaths(n_paths=2, n_noise=1, T=1.0, n_steps=4, seed=0)
    with pytest.raises(ValueError, match="`paths`"):
        next(bp.blocks(paths, 4))


def test_coarsen_factor_must_divide():
    dW = np.zeros((12, 3, 1))
    with pytest.raises(ValueError, match="`factor`"):
        coarsen(dW, dW, 0.1, 5)
    for bad in (0, -2, 2.5):
        with pytest.raises(ValueError, match="`factor`"):
            coarsen(dW, dW, 0.1, bad)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(n_paths=0), "n_paths"),
        (dict(n_noise=0), "n_noise"),
        (dict(T=-1.0), "T"),
        (dict(T=float("nan")), "T"),
        (dict(n_steps=2.0), "n_steps"),
    ],
)
def test_brownian_constructor_validation(kwargs, name):
    args = dict(n_paths=2, n_noise=1, T=1.0, n_steps=4, seed=0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"`{name}`"):
        BrownianPaths(**args)


# --------------------------------------------------------------------------- simulate / solve chunks
@pytest.fixture(scope="module")
def auv():
    return srkmk.auv_sde(), srkmk.initial_value()


def test_solve_independent_of_chunk_paths(auv):
    sde, y0 = auv
    out = {c: solve(sde, y0, 0.25, 2**-6, Solver("SRIW1"), n_paths=7, seed=3, chunk_paths=c) for c in (7, 3, 1)}
    assert out[7].shape == (7, 6) and np.isfinite(out[7]).all()
    # ≤ 1e-15 absolute: the state is O(1); only batch-size-dependent rounding is allowed.
    np.testing.assert_allclose(out[3], out[7], rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[1], out[7], rtol=0, atol=1e-15)
    # and the paths really differ from each other (the noise is per path)
    assert np.ptp(out[7][:, 0]) > 1e-6


def test_ambient_solve_bitwise_independent_of_chunk_paths(auv):
    """The ambient form is elementwise over paths, so chunking changes no bit."""
    sde, y0 = auv
    solver = Solver("SRIW1", form="ambient")
    out = {c: solve(sde, y0, 0.25, 2**-6, solver, n_paths=7, seed=3, chunk_paths=c) for c in (7, 3, 1)}
    assert np.array_equal(out[3], out[7]) and np.array_equal(out[1], out[7])


def test_simulate_independent_of_chunk_paths(auv):
    sde, y0 = auv
    runs = [(Solver("SRIW1"), 16), (Solver("SRI2"), 8), (Solver("EM", form="ambient"), 4)]
    res = {
        c: simulate(sde, y0, 0.25, runs, n_paths=7, seed=4, chunk_paths=c, save_trajectory=True)
        for c in (7, 3, 1)
    }
    for r, (_, steps) in enumerate(runs):
        assert res[7][r].shape == (steps + 1, 7, 6)
        for c in (3, 1):
            np.testing.assert_allclose(res[c][r], res[7][r], rtol=0, atol=1e-15)  # as above


def test_simulate_runs_share_paths_with_solve(auv):
    """The finest run inside a multi-run simulate equals that run alone (same fine-grid paths)."""
    sde, y0 = auv
    both = simulate(sde, y0, 0.25, [(Solver("SRIW1"), 16), (Solver("SRIW1"), 64)], n_paths=5, seed=9)
    fine = simulate(sde, y0, 0.25, [(Solver("SRIW1"), 64)], n_paths=5, seed=9)
    np.testing.assert_allclose(both[1], fine[0], rtol=0, atol=1e-15)  # same fine grid
