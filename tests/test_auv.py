"""Tests on the underwater vehicle of Sec. 4 (chapter 5, notebooks/05_underwater_vehicle.ipynb,
"The model"): Casimirs, all solvers run, and strong convergence of SRKMK to the solution of
Eq. (1) — with the Itô correction at orders 0.5, 1, 1.5; without it (the paper-literal Eq. (5))
not at all (chapter 1, notebooks/01_theory.ipynb, "Numerical check: without the correction SRKMK
solves a different SDE"); and gSRK1.5 with the paper's q = 1 below order 1.5 (chapter 2,
notebooks/02_truncation.ipynb, "Why q = 1 is not enough for order 1.5").

Run with ``pytest -s`` to see the measured orders and their bootstrap 95% intervals.
"""
import warnings

import numpy as np
import pytest

import srkmk
from srkmk import BrownianPaths, Solver, auv_sde, auv_casimirs, auv_initial_value, simulate, strong_convergence

T = 1.0
SCHEMES = ["EM", "SRI2", "SRIW1"]
REFERENCE = Solver("SRIW1", form="ambient")  # the ambient solution of Eq. (1)


@pytest.fixture(scope="module")
def sde():
    return auv_sde()


# --- Casimirs (Figure 2) ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def casimir_runs(sde):
    runs = [(Solver("SRI2"), 2**10), (Solver("SRI2", form="ambient"), 2**10)]
    g, a = simulate(sde, auv_initial_value(), runs, BrownianPaths(1, 1, T, 2**10, seed=2024), save_trajectory=True)
    return g, a


def _casimir_drift(traj):
    c1, c2 = auv_casimirs(traj)
    return np.abs(c1 - c1[0]).max(), np.abs(c2 - c2[0]).max()


def test_casimirs_initial_values():
    c1, c2 = auv_casimirs(auv_initial_value())
    assert abs(c1 - 2.0) < 1e-15 and abs(c2 - 4.0) < 1e-15


def test_gsrk1_keeps_casimirs(casimir_runs):
    g, _ = casimir_runs
    assert g.shape == (2**10 + 1, 1, 6)
    d1, d2 = _casimir_drift(g)
    print(f"\ngSRK1 Casimir drift: {d1:.2e}, {d2:.2e}")
    # Every step is an exact group action, which leaves C_1 = 2, C_2 = 4 invariant: only
    # rounding of 1024 steps accumulates (measured < 2e-15; chapter 5's "The paper's Figure 2: the
    # Casimirs along one path" shows the same); 1e-12 is the bound of the book's claim tables.
    assert d1 <= 1e-12 and d2 <= 1e-12
    # the state did evolve (the check is not vacuous)
    assert np.abs(g[-1] - g[0]).max() > 0.1


def test_ambient_srk1_drifts_off_casimirs(casimir_runs):
    _, a = casimir_runs
    d1, d2 = _casimir_drift(a)
    print(f"\nSRK1 (ambient) Casimir drift: {d1:.2e}, {d2:.2e}")
    # The ambient scheme's local error is O(h^1.5) in an arbitrary direction of R^6, so it leaves
    # the level sets of the Casimirs (chapter 5, "The paper's Figure 2: the Casimirs along one
    # path", measures the drift against Δ); measured |ΔC| ~ 2e-3..5e-3 at h = 2^-10, so 1e-8 is
    # a very safe lower bound.
    assert d1 >= 1e-8 and d2 >= 1e-8


# --- Every scheme in both forms runs -------------------------------------------------------------


def test_all_solvers_run_and_are_finite(sde):
    solvers = [Solver(s, form=f) for s in SCHEMES for f in ("srkmk", "ambient")]
    outs = simulate(sde, auv_initial_value(), [(s, 2**6) for s in solvers], BrownianPaths(4, 1, T, 2**6, seed=5))
    for solver, y in zip(solvers, outs):
        assert y.shape == (4, 6), solver.label
        assert np.all(np.isfinite(y)), solver.label
        if solver.form == "srkmk":
            # on M by construction: the Casimir level sets C_1 = 2, C_2 = 4 (rounding only)
            c1, c2 = auv_casimirs(y)
            assert np.abs(c1 - 2).max() < 1e-12 and np.abs(c2 - 4).max() < 1e-12, solver.label
    # (No accuracy bound on the ambient forms at this h: measured, ambient SRK1 is
    # unstable at h = 2^-4, error ~1e30 or NaN on some of 100 paths, and still ~2 at 2^-6.)
    labels = [s.label for s in solvers]
    assert labels == ["gEM", "EM", "gSRK1", "SRK1", "gSRK1.5", "SRK1.5"]


# --- Strong convergence to Eq. (1) ---------------------------------------------------------------
#
# Default run: 200 paths, T = 1, reference ambient SRIW1 at Δ = 2^-13, levels 4..10
# (about 8 s on one core). Measured with this set-up over seeds 0-3:
#   gEM 0.445-0.481, gSRK1 0.955-0.972, gSRK1.5 (q=2) 1.43-1.47, gSRK1.5 (q=1) 1.06-1.08,
# bootstrap 95% half-widths ~0.03, 0.02, 0.035, 0.025 (with 100 paths: gEM 0.42-0.50, so
# 200 paths keeps the gEM bound 0.4 several standard errors away). The paper-literal
# variants (no Itô correction): slopes -0.02..0.01 with errors flat at ~1.6-1.8.
# The slow test below (500 paths, reference 2^-14, levels 4..11) measured gEM 0.481,
# gSRK1 0.961, gSRK1.5 1.444 (q=2) and 1.442 (closed form), q=1 1.060 (1.007 over 8..11).

LEVELS = list(range(4, 11))
REF_LEVEL = 13
N_PATHS = 200

SOLVERS = {
    "gEM": Solver("EM"),
    "gSRK1": Solver("SRI2"),
    "gSRK1.5": Solver("SRIW1"),
    "gSRK1.5 q=1": Solver("SRIW1", q=1),
    "gEM paper": Solver("EM", ito_correction=False),
    "gSRK1 paper": Solver("SRI2", ito_correction=False),
    "gSRK1.5 paper": Solver("SRIW1", ito_correction=False),
}


def _report(study, title):
    lines = [f"\n{title}: {study.n_paths} paths, reference {study.reference} at 2^-{study.ref_level}, "
             f"levels {study.levels[0]}..{study.levels[-1]}"]
    for label, s in study.schemes.items():
        errs = " ".join(f"{e:.2e}" for e in s.errors)
        lines.append(f"  {label:15s} q={s.q!s:4s} order {s.order:6.3f}  95% CI [{s.order_ci[0]:.3f}, "
                     f"{s.order_ci[1]:.3f}]  errors {errs}")
    print("\n".join(lines))


@pytest.fixture(scope="module")
def study(sde):
    with warnings.catch_warnings():
        # At the coarsest level a few SRIW1 stages (B1[4,1] = -5) reach ||Ω|| >= π, where the
        # library warns that the truncated dexp⁻¹ series is outside its radius; expected here.
        warnings.filterwarnings("ignore", message=".*convergence radius", category=RuntimeWarning)
        result = strong_convergence(
            sde, auv_initial_value(), T, SOLVERS, LEVELS, REFERENCE, REF_LEVEL, n_paths=N_PATHS, seed=0
        )
    _report(result, "AUV strong convergence")
    return result


def test_study_metadata(study):
    assert study.levels == LEVELS and study.ref_level == REF_LEVEL and study.n_paths == N_PATHS
    assert study.reference == "SRK1.5"
    assert study.schemes["gSRK1.5"].q == 2 and study.schemes["gSRK1.5 q=1"].q == 1
    assert study.schemes["gEM"].q == 0 and study.schemes["gSRK1"].q == 0
    for s in study.schemes.values():
        assert np.all(np.isfinite(s.errors)) and len(s.errors) == len(LEVELS)
        assert s.order_ci[0] <= s.order <= s.order_ci[1]


@pytest.mark.parametrize("label, bound", [("gEM", 0.4), ("gSRK1", 0.85), ("gSRK1.5", 1.35)])
def test_srkmk_converges_to_eq1(study, label, bound):
    """The key test: with the Itô correction SRKMK converges to the solution of Eq. (1) at the
    schemes' orders 0.5, 1, 1.5. Each bound is the nominal order minus ~0.1-0.15, i.e. about
    two bootstrap standard errors below the nominal order (and below the measured range above);
    a scheme converging at the next lower order (or not at all) fails."""
    s = study.schemes[label]
    assert s.order >= bound, f"{label}: order {s.order:.3f}, CI {s.order_ci}"
    assert s.errors[-1] < s.errors[0]


def test_orders_are_ordered(study):
    o = {k: study.schemes[k].order for k in ("gEM", "gSRK1", "gSRK1.5")}
    assert o["gEM"] < o["gSRK1"] < o["gSRK1.5"]
    # and at the finest level the higher-order schemes are more accurate
    e = {k: study.schemes[k].errors[-1] for k in ("gEM", "gSRK1", "gSRK1.5")}
    assert e["gSRK1.5"] < e["gSRK1"] < e["gEM"]


@pytest.mark.parametrize("scheme", ["gEM", "gSRK1", "gSRK1.5"])
def test_paper_literal_variant_does_not_converge(study, scheme):
    """Without ½ Σ Dg_i[g_i] (the paper's Eq. (5) as printed) SRKMK converges to a different
    process: the errors against the solution of Eq. (1) stay flat (chapter 1,
    notebooks/01_theory.ipynb, "Numerical check: without the correction SRKMK solves a different
    SDE")."""
    s = study.schemes[f"{scheme} paper"]
    good = study.schemes[scheme]
    # measured: finest/coarsest error ratio 0.98-1.07, slopes -0.02..0.01, errors ~1.6
    assert s.errors[-1] > 0.5 * s.errors[0]
    assert s.order < 0.2
    assert min(s.errors) > 0.25
    # the corrected scheme on the same paths is far more accurate at the finest level, so the
    # plateau is a property of the variant, not of the reference
    assert good.errors[-1] < 0.2 * s.errors[-1]


def test_gsrk15_paper_q1_is_below_order_15(study):
    """With q = 1 (the paper's rule q ≥ 2γ − 2) gSRK1.5 is only order ≈ 1.0-1.16, while the
    default q = 2 keeps ≈ 1.44 (chapter 2, notebooks/02_truncation.ipynb, "What reproduces and
    what does not" and "Why q = 1 is not enough for order 1.5")."""
    q1, q2 = study.schemes["gSRK1.5 q=1"], study.schemes["gSRK1.5"]
    print(f"\ngSRK1.5 q=1: {q1.order:.3f} {q1.order_ci};  q=2: {q2.order:.3f} {q2.order_ci}")
    # measured q=1 1.06-1.08 (CI upper <= 1.11) and q2 - q1 = 0.37-0.41 over seeds 0-3;
    # 1.25 sits > 5 standard errors above, and well below the q = 2 order.
    assert q1.order < 1.25
    assert q2.order - q1.order > 0.2
    assert q1.order_ci[1] < q2.order_ci[0]
    # and q = 1 is not useless: it still converges at about order 1
    assert q1.order > 0.85


# --- Slow: more paths and a finer reference -------------------------------------------------------


@pytest.mark.slow
def test_convergence_orders_many_paths(sde):
    """500 paths, reference at 2^-14, levels 4..11; the closed form (q=None) as well."""
    solvers = {
        "gEM": Solver("EM"),
        "gSRK1": Solver("SRI2"),
        "gSRK1.5": Solver("SRIW1"),
        "gSRK1.5 q=1": Solver("SRIW1", q=1),
        "gSRK1.5 exact": Solver("SRIW1", q=None),
    }
    study = strong_convergence(
        sde, auv_initial_value(), T, solvers, list(range(4, 12)), REFERENCE, 14, n_paths=500, seed=1
    )
    _report(study, "AUV strong convergence (slow)")
    s = study.schemes
    assert s["gEM"].order >= 0.4
    assert s["gSRK1"].order >= 0.85
    assert s["gSRK1.5"].order >= 1.35
    assert s["gSRK1.5 exact"].order >= 1.35
    # q=1: clearly below 1.35 and separated from q=2 by the bootstrap intervals
    assert s["gSRK1.5 q=1"].order < 1.25
    assert s["gSRK1.5 q=1"].order_ci[1] < s["gSRK1.5"].order_ci[0]
    # at small h the q=1 order tends to 1 (chapter 2, "Why q = 1 is not enough for order 1.5":
    # a local mean error of O(h²) caps the global order at 1): the slope over the finest four levels
    errs = np.array(s["gSRK1.5 q=1"].errors[-4:])
    dt = np.array(s["gSRK1.5 q=1"].dt[-4:])
    fine_slope = srkmk.fit_order(dt, errs)
    print(f"\ngSRK1.5 q=1 slope over levels 8..11: {fine_slope:.3f}")
    assert fine_slope < 1.25
