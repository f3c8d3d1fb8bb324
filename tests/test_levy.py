"""Tests for srkmk.levy and the Lévy areas of srkmk.BrownianPaths (m > 1 noises).

Statistical tolerances are 5 standard errors of each estimator, estimated from the same
sample (seeds are fixed, so the outcome is deterministic; a correct law fails a 5-SE check
with probability ~6e-7).

About the error bound of Mrongowius & Rößler, rms error ≤ C/n with C = √m h/(√12 π): it holds
for the coupling constructed in their proof, in which the simulated tail is tied to the true
one. Simulation draws the tail independently, so there is no true area on the same
probability space to compare with, and against an independent reference every tail model
errs by O(n^{-1/2}) (test_plain_fourier_truncation_error). We therefore test what the bound
rests on and what it implies: the tail model reproduces the exact conditional covariance of
the tail (test_mr_conditional_covariance), and the law of the simulated area is within C/n of
the law of a far more accurate one in the Wasserstein-2 distance, which is bounded by the
rms error of any coupling (test_mr_law_within_bound). That the areas give strong order 1 is
measured by the convergence tests (tests/test_several_noises.py).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import polygamma

from srkmk import BrownianPaths, Increments, iterated_integrals, levy, mr_areas, mr_terms

Z_TOL = 5.0


def assert_mean(samples, expected, what):
    samples = np.asarray(samples).ravel()
    se = samples.std(ddof=1) / np.sqrt(samples.size)
    assert abs(samples.mean() - expected) <= Z_TOL * se, f"{what}: {samples.mean()} vs {expected} (SE {se})"


# --------------------------------------------------------------------------- the term rule
def test_mr_terms_rule():
    # n = ⌈√m/(√12 π √h)⌉: √3/(√12 π 2^-5) = 5.09 -> 6 (m = 3); √6/(√12 π 2^-5) = 7.2 -> 8 (m = 6)
    assert mr_terms(3, 2.0**-10) == 6
    assert mr_terms(6, 2.0**-10) == 8
    assert mr_terms(2, 1.0) == 1
    for m, h in ((2, 2.0**-6), (3, 2.0**-13), (5, 1e-3)):
        n = mr_terms(m, h)
        assert levy.mr_error_bound(m, h, n) <= h**1.5 < levy.mr_error_bound(m, h, n - 1) if n > 1 else True
    assert levy.mr_normals(3, 6) == 2 * 3 * 6 + 3 + 3


# --------------------------------------------------------------------------- moments on the fine grid
@pytest.fixture(scope="module")
def sample():
    bp = BrownianPaths(n_paths=20000, n_noise=3, T=1.0, n_steps=4, seed=31)
    return bp.h, bp.increments(), bp


def test_areas_antisymmetric(sample):
    _, inc, _ = sample
    assert np.array_equal(inc.area, -np.swapaxes(inc.area, -1, -2))
    assert not np.diagonal(inc.area, axis1=-2, axis2=-1).any()


@pytest.mark.parametrize("k, l", [(0, 1), (0, 2), (1, 2)])
def test_area_moments(sample, k, l):
    h, inc, _ = sample
    A, dW = inc.area[..., k, l], inc.dW
    I = inc.iterated()[..., k, l]
    assert_mean(A, 0.0, "E A")
    assert_mean(A * A, h**2 / 4, "E A^2")
    assert_mean(I * I, h**2 / 2, "E I^2")
    for j in range(3):
        assert_mean(A * dW[..., j], 0.0, f"E A dW_{j}")
    # given ΔW, Var(A_kl | ΔW) = h²/12 + h (ΔW_k² + ΔW_l²)/12
    assert_mean(A * A - (h**2 + h * (dW[..., k] ** 2 + dW[..., l] ** 2)) / 12, 0.0, "Var(A | dW)")


def test_area_moments_are_sensitive(sample):
    """Negative control: the same checks reject areas without the tail (one Fourier term)."""
    h, inc, _ = sample
    rng = np.random.default_rng(0)
    zeta, eta = rng.standard_normal((2,) + inc.dW.shape + (1,))
    truncated = levy.fourier_areas(inc.dW / np.sqrt(h), zeta, eta, h)[..., 0, 1]
    with pytest.raises(AssertionError, match="E A\\^2"):
        assert_mean(truncated**2, h**2 / 4, "E A^2")


def test_iterated_integrals_identity(sample):
    """I_(k,l) + I_(l,k) = ΔW_k ΔW_l − h δ_kl, exactly up to rounding."""
    h, inc, _ = sample
    I = inc.iterated()
    dW = inc.dW
    sym = I + np.swapaxes(I, -1, -2)
    np.testing.assert_allclose(sym, dW[..., :, None] * dW[..., None, :] - h * np.eye(3), rtol=0, atol=1e-15)
    assert iterated_integrals(dW, None, h).shape == I.shape


# --------------------------------------------------------------------------- the tail model
def test_mr_conditional_covariance():
    """The Gaussian tail of MR has the tail's exact conditional covariance given ξ: for the
    pair (k, l) 2ψ'(n+1)(1 + ξ_k² + ξ_l²)/(2π)², and for pairs sharing an index, e.g.
    (0, 1) and (0, 2), 2ψ'(n+1) ξ_1 ξ_2/(2π)² (unit step)."""
    n, N, m = 2, 200000, 3
    rng = np.random.default_rng(5)
    xi = rng.standard_normal((N, m))
    normals = rng.standard_normal((N, levy.mr_normals(m, n)))
    zeta = normals[:, : m * n].reshape(N, m, n)
    eta = normals[:, m * n: 2 * m * n].reshape(N, m, n)
    tail = mr_areas(xi, normals, n, 1.0) - levy.fourier_areas(xi, zeta, eta, 1.0)
    scale = 2.0 * float(polygamma(1, n + 1)) / (2.0 * math.pi) ** 2
    assert_mean(tail[:, 0, 1] ** 2 - scale * (1 + xi[:, 0] ** 2 + xi[:, 1] ** 2), 0.0, "Var tail_01")
    assert_mean(tail[:, 0, 1] * tail[:, 0, 2] - scale * xi[:, 1] * xi[:, 2], 0.0, "Cov(tail_01, tail_02)")
    assert_mean(tail[:, 0, 1] * tail[:, 1, 2] + scale * xi[:, 0] * xi[:, 2], 0.0, "Cov(tail_01, tail_12)")


def test_plain_fourier_truncation_error():
    """Without a tail model, n terms miss the tail: rms error vs a reference with the same
    leading terms and 4096 more is sqrt(E Var(tail)) = √(6 ψ'(n+1))/(2π) h, i.e. ~ n^{-1/2}."""
    N, m, extra, h = 4000, 2, 4096, 0.5
    rng = np.random.default_rng(7)
    xi = rng.standard_normal((N, m))
    zeta, eta = rng.standard_normal((2, N, m, extra))
    reference = levy.fourier_areas(xi, zeta, eta, h)[:, 0, 1]
    rms = []
    for n in (1, 2, 4, 8, 16):
        err = levy.fourier_areas(xi, zeta[..., :n], eta[..., :n], h)[:, 0, 1] - reference
        expected = math.sqrt(6 * (polygamma(1, n + 1) - polygamma(1, extra + 1))) / (2 * math.pi) * h
        assert_mean(err**2, expected**2, f"rms error, n = {n}")
        rms.append(np.sqrt(np.mean(err**2)))
    slope = np.polyfit(np.log([1, 2, 4, 8, 16]), np.log(rms), 1)[0]
    assert -0.6 <= slope <= -0.4, slope


def test_mr_law_within_bound():
    """W2 distance (sorted samples, ξ fixed) between the law of the MR area with n terms and
    that of MR with 64 terms: ≤ C/n, and at the Monte Carlo floor. The truncated Fourier sum
    without a tail is ~C/n away and converges like 1/n: the tail model is what closes the gap."""
    N, m = 100000, 2
    xi = np.tile([1.0, -0.5], (N, 1))
    rng = np.random.default_rng(11)

    def mr_law(n):
        return np.sort(mr_areas(xi, rng.standard_normal((N, levy.mr_normals(m, n))), n, 1.0)[:, 0, 1])

    reference, second = mr_law(64), mr_law(64)
    floor = np.sqrt(np.mean((reference - second) ** 2))  # sampling noise of the W2 estimate
    C = math.sqrt(m) / (math.sqrt(12) * math.pi)
    plain = []
    for n in (1, 2, 4, 8):
        w2 = np.sqrt(np.mean((mr_law(n) - reference) ** 2))
        assert w2 <= C / n, (n, w2, C / n)
        assert w2 <= 2.0 * floor, (n, w2, floor)
        zeta, eta = rng.standard_normal((2, N, m, n))
        truncated = np.sort(levy.fourier_areas(xi, zeta, eta, 1.0)[:, 0, 1])
        plain.append(np.sqrt(np.mean((truncated - reference) ** 2)))
    assert plain[0] > 10 * floor
    slope = np.polyfit(np.log([1, 2, 4, 8]), np.log(plain), 1)[0]
    assert -1.15 <= slope <= -0.85, slope


# --------------------------------------------------------------------------- Chen aggregation
@pytest.fixture(scope="module")
def fine3():
    bp = BrownianPaths(n_paths=40, n_noise=3, T=1.0, n_steps=64, seed=17)
    return bp, bp.increments()


@pytest.mark.parametrize("factor", [2, 8, 64])
def test_chen_matches_direct_integration(fine3, factor):
    """Coarse I_(k,l) = Σ_j [(W_k(t_j) − W_k(s)) ΔW_l,j + I_(k,l),j] over the fine steps j."""
    bp, inc = fine3
    coarse = inc.coarsen(factor)
    fine_I = inc.iterated()
    for c in range(64 // factor):
        steps = range(c * factor, (c + 1) * factor)
        W = np.zeros((40, 3))
        direct = np.zeros((40, 3, 3))
        for j in steps:
            direct += W[:, :, None] * inc.dW[:, j, None, :] + fine_I[:, j]
            W += inc.dW[:, j]
        np.testing.assert_allclose(coarse.iterated()[:, c], direct, rtol=0, atol=1e-14)


def test_chen_aggregation_chunk_and_n_paths_invariant():
    a = BrownianPaths(n_paths=5, n_noise=3, T=1.0, n_steps=32, seed=2)
    b = BrownianPaths(n_paths=12, n_noise=3, T=1.0, n_steps=32, seed=2)
    whole = next(a.blocks(range(5), 32, (1, 8)))[8]
    parts = [g[8] for g in b.blocks(range(2, 5), 8, (1, 8))]
    assert np.array_equal(whole.area[2:5], np.concatenate([p.area for p in parts], axis=1))
    assert np.array_equal(whole.dW[2:5], np.concatenate([p.dW for p in parts], axis=1))


def test_aggregated_areas_have_coarse_moments():
    bp = BrownianPaths(n_paths=20000, n_noise=2, T=1.0, n_steps=16, seed=41)
    coarse = bp.increments().coarsen(16)
    H, A, dW = coarse.h, coarse.area[..., 0, 1], coarse.dW
    assert_mean(A * A, H**2 / 4, "E A^2")
    assert_mean(A * A - (H**2 + H * (dW[..., 0] ** 2 + dW[..., 1] ** 2)) / 12, 0.0, "Var(A | dW)")


# --------------------------------------------------------------------------- methods and controls
def test_area_method_never_changes_dW():
    paths = {method: BrownianPaths(6, 3, 1.0, 16, seed=8, levy_area=method).increments()
             for method in ("mr", "commutative", "resampled")}
    paths["more terms"] = BrownianPaths(6, 3, 1.0, 16, seed=8, n_terms=20).increments()
    for inc in paths.values():
        assert np.array_equal(inc.dW, paths["mr"].dW)
    assert paths["commutative"].area is None
    assert np.array_equal(paths["resampled"].area, paths["mr"].area)  # the fine grid is the same
    assert not np.array_equal(paths["more terms"].area, paths["mr"].area)


def test_resampled_areas_break_chen_but_keep_the_law():
    bp = BrownianPaths(20000, 2, 1.0, 8, seed=3, levy_area="resampled")
    grids = next(bp.blocks(range(20000), 8, (1, 8)))
    chen = grids[1].coarsen(8)
    fresh = grids[8]
    assert np.array_equal(fresh.dW, chen.dW)
    assert np.abs(fresh.area - chen.area).max() > 0.1  # different areas on the coarse grid ...
    H, A = fresh.h, fresh.area[..., 0, 1]
    assert_mean(A * A, H**2 / 4, "E A^2")  # ... with the right law


def test_scalar_noise_has_no_areas():
    bp = BrownianPaths(3, 1, 1.0, 4, seed=0)
    assert bp.levy_area is None and bp.n_terms is None
    assert bp.increments().area is None


def test_record_of_the_method():
    bp = BrownianPaths(3, 3, 1.0, 2**10, seed=0)
    assert bp.describe()["levy_area"] == "mr" and bp.describe()["n_terms"] == mr_terms(3, 2.0**-10)
    assert BrownianPaths(3, 3, 1.0, 8, seed=0, levy_area="commutative").n_terms is None


def test_increments_record_shapes():
    inc = Increments(0.1, np.zeros((2, 4, 3)), area=np.zeros((2, 4, 3, 3)))
    assert inc.steps == 4 and inc.iterated().shape == (2, 4, 3, 3)
