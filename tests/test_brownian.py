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
from srkmk import BrownianPaths, Increments, Solver, _random, levy, simulate, solve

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
    inc = bp.increments()
    assert inc.dW.shape == inc.I10.shape == (20000, 4, 1) and inc.area is None
    check_moments(inc.dW, inc.I10, bp.h)


def test_fine_moments_are_sensitive():
    """Negative control: the same check rejects I10 with a wrong variance (ζ-term doubled)."""
    bp = BrownianPaths(n_paths=20000, n_noise=1, T=1.0, n_steps=4, seed=2024)
    dW, I10 = bp.increments().dW, bp.increments().I10
    wrong = I10 + (I10 - 0.5 * bp.h * dW)  # Var = h³/3 + h³/4 (wrong), Cov unchanged
    with pytest.raises(AssertionError, match="Var I10"):
        check_moments(dW, wrong, bp.h)


def test_multidimensional_noise_components_independent():
    bp = BrownianPaths(n_paths=5000, n_noise=3, T=1.0, n_steps=4, seed=7)
    inc = bp.increments()
    dW, I10 = inc.dW, inc.I10
    assert dW.shape == (5000, 4, 3) and inc.area.shape == (5000, 4, 3, 3)
    for k in range(3):
        check_moments(dW[..., k], I10[..., k], bp.h)
    # E[ΔW_1 ΔW_2] = 0 (independent components), 5 SE.
    assert_mean(dW[..., 0] * dW[..., 1], 0.0, "Cov(dW1, dW2)")
    assert_mean(dW[..., 0] * I10[..., 2], 0.0, "Cov(dW1, I10_3)")


# --------------------------------------------------------------------------- exact aggregation
@pytest.fixture(scope="module")
def fine():
    bp = BrownianPaths(n_paths=50, n_noise=2, T=1.0, n_steps=64, seed=11)
    return bp, bp.increments()


@pytest.mark.parametrize("factor", [1, 2, 4, 16, 64])
def test_coarsen_matches_direct_reconstruction(fine, factor):
    bp, inc = fine
    h, dW, I10 = bp.h, inc.dW, inc.I10
    coarse = inc.coarsen(factor)
    n_coarse = 64 // factor
    assert coarse.h == pytest.approx(h * factor)
    assert coarse.dW.shape == coarse.I10.shape == (50, n_coarse, 2)
    W = np.concatenate([np.zeros((50, 1, 2)), np.cumsum(dW, axis=1)], axis=1)  # W at t_0..t_64
    for c in range(n_coarse):
        k0, k1 = c * factor, (c + 1) * factor
        # ΔW over the coarse step, and
        # I10 = ∫ (W_s − W_{t0}) ds = Σ_k [I10_k + h (W_{t_k} − W_{t0})]  (exact for each piece).
        expected_dW = W[:, k1] - W[:, k0]
        expected_I10 = I10[:, k0:k1].sum(axis=1) + h * (W[:, k0:k1] - W[:, k0:k0 + 1]).sum(axis=1)
        # 1e-14: sums of ≤ 64 terms of size ≤ ~1 in different order; rounding is ~1e-16 each.
        np.testing.assert_allclose(coarse.dW[:, c], expected_dW, rtol=0, atol=1e-14)
        np.testing.assert_allclose(coarse.I10[:, c], expected_I10, rtol=0, atol=1e-14)


def test_coarsen_two_halves_by_chen(fine):
    """Two adjacent intervals: I10 = Z_a + Z_b + ΔW_a h_b, with h_b = 32 h."""
    bp, inc = fine
    a = Increments(bp.h, inc.dW[:, :32], inc.I10[:, :32]).coarsen(32)
    b = Increments(bp.h, inc.dW[:, 32:], inc.I10[:, 32:]).coarsen(32)
    c = inc.coarsen(64)
    np.testing.assert_allclose(c.dW, a.dW + b.dW, rtol=0, atol=1e-14)  # rounding only
    np.testing.assert_allclose(c.I10, a.I10 + b.I10 + a.dW * (32 * bp.h), rtol=0, atol=1e-14)


def test_coarsen_associative(fine):
    _, inc = fine
    pairs = ((inc.coarsen(4), inc.coarsen(2).coarsen(2)), (inc.coarsen(8), inc.coarsen(2).coarsen(4).coarsen(1)))
    for a, b in pairs:
        assert a.h == pytest.approx(b.h)
        for x, y in ((a.dW, b.dW), (a.I10, b.I10), (a.area, b.area)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-14)  # rounding only


def test_coarsen_factor_one_is_identity(fine):
    _, inc = fine
    assert inc.coarsen(1) is inc


def test_stream_layout_unchanged_for_scalar_noise():
    """ΔW and I_(1,0) keep the values they had before Lévy areas were added: per path one
    stream, per step the pair (z, ζ); coarse grids summed left to right (bit for bit)."""
    bp = BrownianPaths(n_paths=3, n_noise=1, T=1.0, n_steps=16, seed=2024)
    grids = next(bp.blocks(range(3), 16, (1, 4), I10=True))
    root = np.random.SeedSequence(2024)
    h = 1.0 / 16
    z = np.stack([np.random.Generator(np.random.PCG64(np.random.SeedSequence(root.entropy, spawn_key=(p,))))
                  .standard_normal((16, 2, 1)) for p in range(3)])
    dW = np.sqrt(h) * z[:, :, 0]
    I10 = 0.5 * h * (dW + np.sqrt(h) * z[:, :, 1] / np.sqrt(3.0))
    assert np.array_equal(grids[1].dW, dW) and np.array_equal(grids[1].I10, I10)
    coarse_dW, coarse_I10 = dW[:, 0::4].copy(), I10[:, 0::4].copy()
    lagged = coarse_I10 * 0.0
    for j in range(1, 4):
        coarse_dW += dW[:, j::4]
        coarse_I10 += I10[:, j::4]
    for j in range(4):
        lagged += (h * (3 - j)) * dW[:, j::4]
    assert np.array_equal(grids[4].dW, coarse_dW)
    assert np.array_equal(grids[4].I10, coarse_I10 + lagged)


# --------------------------------------------------------------------------- aggregation in distribution
@pytest.fixture(scope="module")
def coarse_sample():
    bp = BrownianPaths(n_paths=20000, n_noise=1, T=1.0, n_steps=64, seed=99)
    coarse = bp.increments().coarsen(16)
    return coarse.h, coarse.dW, coarse.I10


def test_coarse_moments(coarse_sample):
    H, cdW, cI10 = coarse_sample
    assert H == 0.25 and cdW.shape == (20000, 4, 1)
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
    inc = bp.increments()
    H = 16 * bp.h
    naive_I10 = inc.I10.reshape(20000, 4, 16, 1).sum(axis=2)
    cdW = inc.dW.reshape(20000, 4, 16, 1).sum(axis=2)
    z = (naive_I10 - 0.5 * H * cdW).ravel() / np.sqrt(H**3 / 12)
    assert stats.kstest(z, "norm").pvalue < 1e-3


# --------------------------------------------------------------------------- reproducibility, chunks
def test_paths_subrange_bitwise():
    bp = BrownianPaths(n_paths=10, n_noise=2, T=1.0, n_steps=16, seed=5)
    full, sub = bp.increments(range(0, 10)), bp.increments(range(3, 7))
    for a, b in ((full.dW, sub.dW), (full.I10, sub.I10), (full.area, sub.area)):
        assert np.array_equal(a[3:7], b)


@pytest.mark.parametrize("levy_area", ["mr", "resampled"])
def test_small_chunks_drawn_by_numpy_equal_the_compiled_port(levy_area):
    """Chunks of fewer than NUMPY_STREAMS_BELOW paths are seeded and drawn by numpy itself, larger
    ones by the compiled port: the same numbers, bit for bit, areas and coarse grids included."""
    below = srkmk.brownian.NUMPY_STREAMS_BELOW
    bp = BrownianPaths(n_paths=2 * below, n_noise=3, T=1.0, n_steps=16, seed=5, levy_area=levy_area)
    assert bp._by_numpy(range(below - 1)) and bp._by_numpy(range(below)) == (not srkmk._jit.AVAILABLE)

    def grids(paths):
        (g,) = bp.blocks(paths, 16, (1, 4), I10=True)
        return [getattr(g[f], key) for f in (1, 4) for key in ("dW", "I10", "area")]
    whole = grids(range(2 * below))
    for start, size in ((0, 1), (below + 1, 1), (2, below - 1), (below, below)):
        for a, b in zip(whole, grids(range(start, start + size))):
            assert np.array_equal(a[start:start + size], b)


def test_paths_independent_of_n_paths():
    a = BrownianPaths(n_paths=4, n_noise=3, T=1.0, n_steps=8, seed=5).increments()
    b = BrownianPaths(n_paths=9, n_noise=3, T=1.0, n_steps=8, seed=5).increments()
    assert np.array_equal(a.dW, b.dW[:4]) and np.array_equal(a.area, b.area[:4])


@pytest.mark.parametrize("n_noise", [1, 3])
def test_block_steps_bitwise(n_noise):
    bp = BrownianPaths(n_paths=6, n_noise=n_noise, T=2.0, n_steps=16, seed=5)
    parts = {}
    for block in (1, 4, 16):
        blocks = [g[1] for g in bp.blocks(range(6), block, I10=True)]
        assert len(blocks) == 16 // block
        assert all(b.dW.shape == (6, block, n_noise) for b in blocks)
        parts[block] = [np.concatenate([getattr(b, key) for b in blocks], axis=1) for key in ("dW", "I10")]
        if n_noise > 1:
            parts[block].append(np.concatenate([b.area for b in blocks], axis=1))
    for block in (1, 4):
        for a, b in zip(parts[block], parts[16]):
            assert np.array_equal(a, b)


def test_blocks_yield_fresh_arrays():
    """Consumers may keep yielded blocks; later blocks must not overwrite earlier ones."""
    bp = BrownianPaths(n_paths=3, n_noise=1, T=1.0, n_steps=8, seed=1)
    kept = [g[1] for g in bp.blocks(range(3), 2, I10=True)]
    ref = bp.increments()
    assert np.array_equal(np.concatenate([b.dW for b in kept], axis=1), ref.dW)
    assert np.array_equal(np.concatenate([b.I10 for b in kept], axis=1), ref.I10)


def _draw(seed):
    inc = BrownianPaths(n_paths=4, n_noise=1, T=1.0, n_steps=8, seed=seed).increments()
    return inc.dW, inc.I10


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
    with pytest.raises(ValueError, match="`block_steps`"):
        next(bp.blocks(range(2), 4, (8,)))  # a block must hold whole coarse steps
    for bad in (0, -4, 2.0):
        with pytest.raises(ValueError, match="`block_steps`"):
            next(bp.blocks(range(2), bad))


@pytest.mark.parametrize("paths", [range(0, 3), range(-1, 2), range(0, 2, 2), [0, 1], range(2, 3), range(1, 1)])
def test_paths_out_of_range(paths):
    bp = BrownianPaths(n_paths=2, n_noise=1, T=1.0, n_steps=4, seed=0)
    with pytest.raises(ValueError, match="`paths`"):
        next(bp.blocks(paths, 4))


def test_coarsen_factor_must_divide():
    inc = Increments(0.1, np.zeros((3, 12, 1)), np.zeros((3, 12, 1)))
    with pytest.raises(ValueError, match="`factor`"):
        inc.coarsen(5)
    for bad in (0, -2, 2.5):
        with pytest.raises(ValueError, match="`factor`"):
            inc.coarsen(bad)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(n_paths=0), "n_paths"),
        (dict(n_noise=0), "n_noise"),
        (dict(T=-1.0), "T"),
        (dict(T=float("nan")), "T"),
        (dict(n_steps=2.0), "n_steps"),
        (dict(n_noise=2, levy_area="fourier"), "levy_area"),
        (dict(n_noise=2, n_terms=0), "n_terms"),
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
    return srkmk.auv_sde(), srkmk.auv_initial_value()


@pytest.mark.parametrize("solver", [Solver("SRIW1"), Solver("SRIW1", form="ambient")], ids=["srkmk", "ambient"])
def test_solve_bitwise_independent_of_chunk_paths(auv, solver):
    """Every path is integrated by the same arithmetic, whatever chunk it is in."""
    sde, y0 = auv
    out = {c: solve(sde, y0, 0.25, 2**-6, solver, n_paths=7, seed=3, chunk_paths=c) for c in (7, 3, 1)}
    assert out[7].shape == (7, 6) and np.isfinite(out[7]).all()
    assert np.array_equal(out[3], out[7]) and np.array_equal(out[1], out[7])
    assert np.ptp(out[7][:, 0]) > 1e-6  # and the paths really differ (the noise is per path)


def test_simulate_bitwise_independent_of_chunk_paths_and_workers(auv):
    sde, y0 = auv
    runs = [(Solver("SRIW1"), 16), (Solver("SRI2"), 8), (Solver("EM", form="ambient"), 4)]
    path = BrownianPaths(7, 1, 0.25, 16, seed=4)
    res = {
        (c, w): simulate(sde, y0, runs, path, chunk_paths=c, workers=w, save_trajectory=True)
        for c, w in ((7, 1), (3, 1), (1, 1), (3, 2), (2, 2))
    }
    for r, (_, steps) in enumerate(runs):
        assert res[7, 1][r].shape == (steps + 1, 7, 6)
        for key in res:
            assert np.array_equal(res[key][r], res[7, 1][r]), key


def test_simulate_runs_share_paths_with_solve(auv):
    """The finest run inside a multi-run simulate equals that run alone (same fine-grid paths)."""
    sde, y0 = auv
    path = BrownianPaths(5, 1, 0.25, 64, seed=9)
    both = simulate(sde, y0, [(Solver("SRIW1"), 16), (Solver("SRIW1"), 64)], path)
    fine = simulate(sde, y0, [(Solver("SRIW1"), 64)], path)
    assert np.array_equal(both[1], fine[0])


def test_areas_drawn_in_lanes_equal_each_path_drawn_alone():
    # 130 paths: two whole lanes of 64 and a partial one; the lane ziggurat against the scalar one
    bp = BrownianPaths(n_paths=130, n_noise=3, T=1.0, n_steps=8, seed=5)
    together = bp.increments()
    states = bp._area_states(range(130))
    for p in (0, 63, 64, 129):
        alone = bp.increments(range(p, p + 1))
        assert np.array_equal(alone.area[0], together.area[p]) and np.array_equal(alone.dW[0], together.dW[p])
        draws = _random.normals(states[p:p + 1].copy(), np.empty((1, 8 * levy.mr_normals(3, bp.n_terms))))
        xi = together.dW[p] / np.sqrt(bp.h)
        expected = levy.mr_areas(xi, draws.reshape(8, -1), bp.n_terms, bp.h)
        assert np.array_equal(expected, together.area[p])
