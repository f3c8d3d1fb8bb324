"""Strong orders of EM, SRI2 and SRIW1 on a scalar SDE with a known solution, and the argument
validation of ``solve``/``Solver``.

The schemes are Rößler's (2010) SRI schemes (chapter 1, notebooks/01_theory.ipynb, "Rößler's SRI
schemes for one noise", Eq. nb01-eq-sri); the strong error E|X(T) − X_h(T)| and its fitted order
are the paper's Eq. (6) with a bootstrap interval over paths, as in chapter 1's "Numerical check:
without the correction SRKMK solves a different SDE". The test equation is chapter 3's with b = 0
(notebooks/03_examples_rn_so3.ipynb, "Rⁿ acted on by translation"; Kloeden & Platen 1992).

The SDE (Itô)  dX = −a² sin X cos³X dt + a cos²X dW  has X(t) = arctan(a W_t + tan X_0)
(Itô's formula: with f(w) = arctan(w + c), f' = cos²X and ½ f'' = −sin X cos³X).
All step sizes run on the same Brownian paths: increments are drawn on a fine grid and
aggregated exactly (``Increments.coarsen``); the exact solution uses the summed ΔW.
"SRI2 general" is Rößler's general-noise form of SRI2 (double integrals in the stages), run
here with m = 1, where it must match the order and accuracy of the scalar-noise form.
"""
from __future__ import annotations

import numpy as np
import pytest

import srkmk
from srkmk import EM, SRI2, SRIW1, BrownianPaths, Solver, bootstrap_orders, fit_order, solve
from srkmk.sri import sri_step

A = 1.0
X0 = 0.5
T = 1.0


def drift(x):
    return -(A**2) * np.sin(x) * np.cos(x) ** 3


def diffusion(x):
    return (A * np.cos(x) ** 2)[..., None]


def exact(W_T):
    return np.arctan(A * W_T + np.tan(X0))


def column(k, x):
    return diffusion(x)[..., k]


def path_errors(tableaux, n_paths, levels, fine_level=12, seed=20240601, chunk=500, general=()):
    """|X_exact(T) − X_h(T)| per path and level, for h = T 2^-ℓ, ℓ in ``levels``.

    Returns {name: ndarray (n_paths, L)} (and {name + " general": ...} for the tableaux in
    ``general``, run in the general-noise form); paths are processed in chunks (memory),
    every scheme and every level sees the same Brownian paths.
    """
    bp = BrownianPaths(n_paths=n_paths, n_noise=1, T=T, n_steps=2**fine_level, seed=seed)
    runs = [(t, False) for t in tableaux] + [(t, True) for t in general]
    out = {t.name + (" general" if g else ""): np.empty((n_paths, len(levels))) for t, g in runs}
    for start in range(0, n_paths, chunk):
        paths = range(start, min(start + chunk, n_paths))
        fine = bp.increments(paths)
        x_ref = exact(fine.dW.sum(axis=1))  # (paths, 1)
        for li, level in enumerate(levels):
            inc = fine.coarsen(2 ** (fine_level - level))
            I = inc.iterated()
            for t, g in runs:
                x = np.full((len(paths), 1), X0)
                for n in range(inc.steps):
                    if g:
                        x = sri_step(t, drift, diffusion, x, inc.h, inc.dW[:, n], I=I[:, n], column=column)
                    else:
                        x = sri_step(t, drift, diffusion, x, inc.h, inc.dW[:, n], inc.I10[:, n])
                out[t.name + (" general" if g else "")][start:paths.stop, li] = np.abs(x - x_ref)[:, 0]
    return out


LEVELS = list(range(3, 9))  # h = 2^-3 … 2^-8
DT = np.array([T * 2.0**-level for level in LEVELS])
TABLE = [(EM, 0.5), (SRI2, 1.0), (SRIW1, 1.5)]


@pytest.fixture(scope="module")
def errors_2000():
    return path_errors([t for t, _ in TABLE], n_paths=2000, levels=LEVELS, general=[SRI2])


@pytest.mark.parametrize("tableau, order", TABLE, ids=[t.name for t, _ in TABLE])
def test_strong_order(errors_2000, tableau, order):
    pe = errors_2000[tableau.name]
    assert np.isfinite(pe).all()
    errors = pe.mean(axis=0)
    assert np.all(np.diff(errors) < 0), f"{tableau.name}: errors not decreasing with h: {errors}"
    slope = fit_order(DT, errors)
    boot = bootstrap_orders(DT, pe, n_bootstrap=500, seed=1)
    # ±0.15 (the brief's tolerance): the bootstrap SE of the slope at 2000 paths is ≈ 0.01–0.03
    # (asserted below, so the tolerance is not swamped by noise), the rest covers the
    # pre-asymptotic bias at h = 2^-3. The gap to the neighbouring order is 0.5, so a scheme
    # that lost half an order fails.
    assert boot.std(ddof=1) < 0.05, f"{tableau.name}: order too noisy (SE {boot.std(ddof=1)})"
    assert abs(slope - order) <= 0.15, f"{tableau.name}: fitted order {slope:.3f}, expected {order}"


def test_general_noise_form_of_sri2_matches_the_scalar_form(errors_2000):
    """With m = 1 the general-noise form of SRI2 keeps order 1 and the scalar form's accuracy.
    The two differ in where √h and I_(1,1)/√h enter (measured: error ratio 0.96–1.04)."""
    general, scalar = errors_2000["SRI2 general"], errors_2000["SRI2"]
    assert abs(fit_order(DT, general.mean(axis=0)) - 1.0) <= 0.15
    ratio = general.mean(axis=0) / scalar.mean(axis=0)
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio


def test_sriw1_needs_the_true_I10():
    """Negative control: SRIW1 fed I10 = (h/2) ΔW (ζ dropped) loses order 1.5, on the same paths
    on which the true I10 gives it. Shows the order test can fail for a wrong random variable."""
    levels = list(range(5, 11))  # finer h: the ζ-term's order-1 error dominates only there
    dt = np.array([T * 2.0**-level for level in levels])
    bp = BrownianPaths(n_paths=1000, n_noise=1, T=T, n_steps=2**10, seed=5)
    fine = bp.increments()
    x_ref = exact(fine.dW.sum(axis=1))
    wrong, right = [], []
    for level in levels:
        inc = fine.coarsen(2 ** (10 - level))
        h, dW, I10 = inc.h, inc.dW, inc.I10
        x = np.full((1000, 1), X0)
        y = x.copy()
        for n in range(inc.steps):
            x = sri_step(SRIW1, drift, diffusion, x, h, dW[:, n], 0.5 * h * dW[:, n])
            y = sri_step(SRIW1, drift, diffusion, y, h, dW[:, n], I10[:, n])
        wrong.append(np.abs(x - x_ref)[:, 0])
        right.append(np.abs(y - x_ref)[:, 0])
    wrong, right = np.array(wrong).T, np.array(right).T
    slope_wrong = fit_order(dt, wrong.mean(axis=0))
    slope_right = fit_order(dt, right.mean(axis=0))
    # Same ±0.15 acceptance band as test_strong_order (bootstrap SE here ≈ 0.015, measured 1.21
    # for the wrong I10): the correct scheme is inside, the wrong one outside.
    assert abs(slope_right - 1.5) <= 0.15, slope_right
    assert slope_wrong < 1.5 - 0.15, f"wrong I10 still gives order {slope_wrong:.3f}"


def test_bootstrap_ci(errors_2000):
    pe = errors_2000["SRIW1"]
    slope = fit_order(DT, pe.mean(axis=0))
    boot = bootstrap_orders(DT, pe, n_bootstrap=1000, seed=7)
    assert boot.shape == (1000,)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    assert hi - lo > 0
    assert lo <= slope <= hi
    # reproducible from its seed
    assert np.array_equal(boot, bootstrap_orders(DT, pe, n_bootstrap=1000, seed=7))


def test_bootstrap_matches_fit_without_resampling():
    """A 'resample' that keeps every path once reproduces fit_order; check via 1 path."""
    dt = np.array([0.5, 0.25, 0.125])
    pe = np.array([[0.4, 0.1, 0.025]])  # one path: every resample is that path, slope 2
    boot = bootstrap_orders(dt, pe, n_bootstrap=10, seed=0)
    # 1e-12: exact slope 2 of exact powers of 2 in log space, rounding only.
    np.testing.assert_allclose(boot, 2.0, rtol=0, atol=1e-12)
    assert abs(fit_order(dt, pe[0]) - 2.0) < 1e-12


def test_fit_order_exact_power_law():
    dt = 2.0 ** -np.arange(3, 9)
    assert abs(fit_order(dt, 3.0 * dt**1.5) - 1.5) < 1e-12  # rounding only


@pytest.mark.slow
@pytest.mark.parametrize("tableau, order", TABLE, ids=[t.name for t, _ in TABLE])
def test_strong_order_slow(tableau, order):
    levels = list(range(3, 11))  # h = 2^-3 … 2^-10
    dt = np.array([T * 2.0**-level for level in levels])
    pe = path_errors([tableau], n_paths=20000, levels=levels, chunk=1000, seed=777)[tableau.name]
    slope = fit_order(dt, pe.mean(axis=0))
    boot = bootstrap_orders(dt, pe, n_bootstrap=500, seed=2)
    # ±0.1: at 20000 paths the bootstrap SE is ≈ 3× smaller than at 2000 (asserted < 0.02),
    # and the longer range of h dilutes the pre-asymptotic bias of the coarsest steps.
    assert boot.std(ddof=1) < 0.02
    assert abs(slope - order) <= 0.1, f"{tableau.name}: fitted order {slope:.3f}, expected {order}"


# --------------------------------------------------------------------------- Solver and solve (bad input: test_bad_input.py)
@pytest.fixture(scope="module")
def auv():
    return srkmk.auv_sde(), srkmk.auv_initial_value()


def test_solver_accepts_valid_q():
    assert Solver("SRIW1", q=None).truncation_for(1) is None
    assert Solver("SRIW1", q=0).truncation_for(1) == 0
    assert Solver("SRIW1").truncation_for(1) == srkmk.DEFAULT_Q["SRIW1"]
    assert Solver("SRI2").truncation_for(1) == 0 and Solver("SRI2").truncation_for(3) == 1
    assert Solver("SRI2", q=2).truncation_for(3) == 2


def test_solver_rejects_uncorrected_ambient():
    with pytest.raises(ValueError, match="`ito_correction=False`.*ambient"):
        Solver("SRI2", form="ambient", ito_correction=False)
    Solver("SRI2", form="srkmk", ito_correction=False)  # allowed for the srkmk form


def test_solve_accepts_per_path_y0(auv):
    sde, y0 = auv
    y = np.broadcast_to(y0, (3, 6)).copy()
    a = solve(sde, y, 0.25, 2**-4, Solver("SRI2"), n_paths=3, seed=1)
    b = solve(sde, y0, 0.25, 2**-4, Solver("SRI2"), n_paths=3, seed=1)
    assert np.array_equal(a, b)


@pytest.fixture(scope="module")
def two_noise_sde():
    params = srkmk.AUVParameters(
        inertia=((3, 1, 2), (1, 0.5, 1.5), (1, 1, 1)),
        mass=((20, 55, 101), (55, 78, 120), (50, 50, 50)),
    )
    sde = srkmk.auv_sde(params)
    assert sde.n_noise == 2
    return sde


@pytest.mark.parametrize("form", ["srkmk", "ambient"])
def test_sriw1_rejects_two_noises(two_noise_sde, form):
    y0 = srkmk.auv_initial_value()
    with pytest.raises(ValueError, match=r"scheme 'SRIW1'.*scalar noise.*I_\(k,0\).*Use 'SRI2'"):
        solve(two_noise_sde, y0, 0.25, 2**-4, Solver("SRIW1", form=form), n_paths=2)


@pytest.mark.parametrize("scheme", ["EM", "SRI2"])
def test_general_schemes_run_with_two_noises(two_noise_sde, scheme):
    y0 = srkmk.auv_initial_value()
    out = solve(two_noise_sde, y0, 0.25, 2**-4, Solver(scheme), n_paths=3, seed=0)
    assert out.shape == (3, 6) and np.isfinite(out).all()
    # SRKMK keeps the Casimirs to rounding, also with two noises.
    c1, c2 = srkmk.auv_casimirs(out)
    # 1e-12: 4 steps of group actions on O(1) states; exact invariance up to rounding.
    np.testing.assert_allclose(c1, 2.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c2, 4.0, rtol=0, atol=1e-12)
