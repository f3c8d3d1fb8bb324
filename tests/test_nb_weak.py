"""Chapter 7, weak convergence of SRKMK, at reduced cost.

Reduced parameters (tests/notebook_params/07_weak_convergence.json): SO(3) with one noise,
N = 40 000 paths at Δ = 1, 1/2, 1/4; SO(3) with three noises, N = 20 000 at the same Δ; the
AUV at N = 2 000, Δ = 2^-3 … 2^-6, against gSRK1.5 (closed form) at 2^-8, and at N = 1 000
against Richardson extrapolation (Δ = 2^-3 … 2^-7). The quadrature and one-step studies run at
full resolution: they are deterministic and cost about a second.

Measured at these parameters, default seed 2025 and seeds 1–5 (six runs):

* Deterministic, so seed-free (Gauss–Hermite quadrature, no Monte Carlo): on SO(3) with one
  noise gEM 1.00 [1.00, 1.00], gSRK1 (q = 0) equal to gEM to rounding, gSRK1 (closed form)
  1.00, gSRK1.5 1.49 [1.49, 1.50] with q = 2 and with the closed form, gSRK1.5 with q = 1 1.00;
  SRIW1 on the linear problems 2.00 (ambient SO(3)), 1.98 (GBM, E X), 1.95 (GBM, E X²); local
  slopes of the one-step error 3.00, 3.00, 2.99 (linear problems, E X on the nonlinear SDE),
  2.50 (gSRK1.5 on SO(3)), 2.48 and 2.46 (x², sin x on the nonlinear SDE). The bands
  (±0.03 … ±0.06) only absorb the last digits of the fits; the question asked of them, 1.5 or 2
  (2.5 or 3), is ten times wider.
* Monte Carlo against quadrature (SO(3), m = 1): the largest deviation |MC − exact| was
  1.23 half-widths (seed 2025) and 0.14–0.57 (seeds 1–5). The bound is 2.5: the deviation of
  a norm is at most the norm of the noise vector, whose 95% radius is about one half-width, so
  2.5 half-widths is a > 4σ event.
* SO(3), m = 3, gEM against an independent 3-D quadrature written in this file (exact errors
  0.0755, 0.0373, 0.0185): Monte Carlo 0.069–0.078, 0.031–0.042, 0.014–0.024, half-widths
  0.022; the same 2.5 half-width bound.
* gSRK1.5 on SO(3) at N = 40 000: Monte Carlo errors at most 8.6e-3 against 2 half-widths
  ≈ 1.9e-2, never resolved (its exact errors are 3.4e-3 and below).
* AUV, gSRK1.5 against the fine reference: 1.32–1.50, upper interval ends 1.53–1.70; we require
  the upper end below 1.9, i.e. "does not reproduce" weak order 2 (margin ≈ 3 standard deviations
  of the fitted slope). gSRK1.5's errors were at most 0.36 of gSRK1's at every level, in both
  studies and every run (we require < 1). gSRK1's errors against Richardson were 0.80–1.27 times
  those against the fine reference on the shared levels (we require 2/3 … 3/2).
* Cost and scaling are checked for their arithmetic, and their times only against the
  chapter's own wall time, which holds them; no speed is asserted: other processes load this
  2-core machine (load averages 3–7 while measuring).
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest
from scipy.linalg import expm

import srkmk as sk
import srkmk.book as skb
from srkmk.studies import verdict
from srkmk.weak import RESOLUTION, quadrature_mean

from conftest import PARAMS, check_cost_record, read_json

NAME = "07_weak_convergence"
SCHEMES = ("gEM", "gSRK1", "gSRK1.5")
MONTE_CARLO = ("so3_m1_monte_carlo", "so3_m3_monte_carlo", "auv_reference", "auv_richardson")


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook(NAME)


@pytest.fixture(scope="module")
def res(out):
    return read_json(out, "weak_convergence.json")


def _params():
    import json

    return json.loads((PARAMS / f"{NAME}.json").read_text())


def test_outputs_exist(out):
    """Every figure is saved with the numbers it shows (skb.save_figure), plus the record."""
    for name in ("so3_monte_carlo", "so3_quadrature", "one_step_slopes", "so3_three_noises",
                 "auv_weak"):
        for ext in (".png", ".json"):
            path = out / (name + ext)
            assert path.is_file() and path.stat().st_size > 0, path.name
    assert (out / "weak_convergence.json").is_file()
    shown = read_json(out, "so3_monte_carlo.json")
    assert set(shown["schemes"]) == set(SCHEMES)


def test_parameters_and_set_up_are_recorded(res):
    params = _params()
    for key, value in params.items():
        assert res["parameters"][key] == value, key
    m1, m3 = res["so3_m1_monte_carlo"], res["so3_m3_monte_carlo"]
    assert m1["n_paths"] == params["n_paths"] and m1["levels"] == params["levels"]
    assert m3["n_paths"] == params["n_paths_m3"] and m3["levels"] == params["levels_m3"]
    assert res["auv_reference"]["n_paths"] == params["auv_paths"]
    assert res["auv_reference"]["levels"] == params["auv_levels"]
    # Richardson uses the two finest levels to extrapolate and reports the others
    assert res["auv_richardson"]["levels"] == params["rich_levels"][:-2]
    seeds = [res[key]["seed"] for key in MONTE_CARLO]
    assert len(set(seeds)) == len(seeds), seeds
    assert m1["reference"] == m3["reference"] == "exact value"
    expected = f"gSRK1.5 at T 2^-{params['auv_ref_level']} on the same paths"
    assert res["auv_reference"]["reference"] == expected
    assert res["auv_richardson"]["reference"].startswith("Richardson")
    assert m1["levy_area"] is None and m3["levy_area"] == "mr"
    # the default number of Mrongowius–Rößler terms for m = 3 at the finest step
    assert m3["n_terms"] == sk.mr_terms(3, m3["T"] * 2.0 ** -max(m3["levels"]))
    assert res["resolution"] == RESOLUTION


def test_closed_form_is_the_mean(res):
    """E y(T) = exp(T(f̂0 + ½ f̂1²)) y0: the chapter's value, and gEM's exact mean at
    Δ = 2^-12 (weak error ≈ 0.04 Δ ≈ 1e-5) lands on it; without the ½ f̂1² the gap would be
    ≈ 0.40."""
    m1 = res["so3_m1_monte_carlo"]
    f0, f1 = np.array(m1["f0"]), np.array(m1["f1"])
    F0, F1 = sk.so3.hat(f0), sk.so3.hat(f1)
    assert np.linalg.norm(F0 @ F1 - F1 @ F0) > 0.1          # the test is non-commutative
    exact = expm(m1["T"] * (F0 + 0.5 * F1 @ F1))
    assert np.abs(np.array(m1["exact"]) - exact).max() <= 1e-12
    sde = sk.ManifoldSDE.affine(sk.left_multiplication(sk.so3), np.zeros((2, 3, 9)),
                                np.stack([f0, f1]))
    fine = quadrature_mean(sde, sk.Solver("EM"), np.eye(3), m1["T"], 2**12)
    assert np.linalg.norm(fine - exact) <= 3e-5


def test_quadrature_orders(res):
    """Deterministic (no Monte Carlo): gEM 1.00, gSRK1 (q = 0) identical to gEM, gSRK1 closed
    form 1.00, gSRK1.5 1.49 [1.49, 1.50] for q = 2 and closed form, the paper's q = 1 1.00."""
    q = res["so3_m1_quadrature"]["schemes"]
    assert abs(q["gEM"]["order"] - 1.0) <= 0.03
    assert np.allclose(q["gSRK1"]["errors"], q["gEM"]["errors"], rtol=1e-12, atol=0)
    assert abs(q["gSRK1 (closed form)"]["order"] - 1.0) <= 0.03
    for label in ("gSRK1.5", "gSRK1.5 (closed form)"):
        lo, hi = q[label]["order_ci"]
        assert 1.45 <= lo <= hi <= 1.55, (label, lo, hi)
        assert res["so3_m1_quadrature"]["verdicts"][label] == "does not reproduce"
    assert abs(q["gSRK1.5 (q=1, paper)"]["order"] - 1.0) <= 0.05
    assert res["so3_m1_quadrature"]["verdicts"]["gEM"] == "reproduces"


def test_one_step_exponents(res):
    """Local slopes at the smallest h above the 1e-12 floor: 3.00 for the linear problems and
    for E X on the nonlinear SDE, 2.50 for gSRK1.5 on SO(3), 2.48 (x²) and 2.46 (sin x) on the
    nonlinear SDE, still rising towards 2.5. Weak order 2 needs 3; the bands (±0.05, ±0.06)
    separate 2.5 from 3 by ten times their width."""
    fits = res["one_step_exponents"]["fits"]
    for key in ("(a) SO(3), ambient: y", "(b) geometric BM: X²", "(c) nonlinear SDE: x"):
        assert abs(fits[key]["r"] - 3.0) <= 0.05, (key, fits[key]["r"])
    for key in ("SO(3), Lie algebra, q = 2: y", "SO(3), Lie algebra, closed form: y"):
        assert abs(fits[key]["r"] - 2.5) <= 0.05, (key, fits[key]["r"])
    for key in ("(c) nonlinear SDE: x²", "(c) nonlinear SDE: sin x"):
        assert abs(fits[key]["r"] - 2.5) <= 0.06, (key, fits[key]["r"])
    h = np.array(res["one_step_exponents"]["h"])
    for key, fit in fits.items():
        kept = h >= fit["h_min"]
        assert min(np.array(fit["errors"])[kept]) >= 1e-12, key   # the rounding floor is respected


def test_sriw1_has_weak_order_two_on_linear_problems(res):
    """Measured 2.00 (ambient SO(3)), 1.98 (GBM, E X), 1.95 (GBM, E X²), all 'reproduces'."""
    lin = res["sriw1_linear_quadrature"]
    for label, r in lin["schemes"].items():
        assert abs(r["order"] - 2.0) <= 0.06, (label, r["order"])
        assert lin["verdicts"][label] == "reproduces", label


@pytest.mark.parametrize("key", MONTE_CARLO)
def test_monte_carlo_flags_and_fits_follow_the_rule(res, key):
    study = res[key]
    for label, r in study["schemes"].items():
        err, hw = np.array(r["errors"]), np.array(r["half_widths"])
        assert np.all(hw > 0) and np.all(np.isfinite(err)), (key, label)
        assert r["resolved"] == (err >= RESOLUTION * hw).tolist(), (key, label)
        if sum(r["resolved"]) < 2:
            assert r["order"] is None and r["order_ci"] is None, (key, label)
            assert study["verdicts"][label] == "not resolved"
        else:
            lo, hi = r["order_ci"]
            assert lo <= r["order"] <= hi, (key, label)
            assert study["verdicts"][label] == verdict(r["order_ci"], r["expected"])


def test_monte_carlo_agrees_with_quadrature(res):
    """Every Monte Carlo error lies within 2.5 half-widths of the exact (quadrature) error."""
    m1 = res["so3_m1_monte_carlo"]
    for label, cmp in m1["monte_carlo_vs_quadrature"].items():
        assert max(cmp["deviation_in_half_widths"]) <= 2.5, (label, cmp)
    # gSRK1 with q = 0 is gEM here, path by path
    assert m1["gsrk1_identical_to_gem"]
    assert np.allclose(m1["schemes"]["gSRK1"]["errors"], m1["schemes"]["gEM"]["errors"],
                       rtol=1e-12, atol=0)


def test_gsrk15_is_hidden_by_the_noise_at_reduced_cost(res):
    """gSRK1.5's exact errors (3.4e-3 at Δ = 1) are far below 2 half-widths (≈ 1.9e-2)."""
    r = res["so3_m1_monte_carlo"]["schemes"]["gSRK1.5"]
    assert not any(r["resolved"]) and r["order"] is None


def _gem_mean_three_noises(f0, sigma, T, n_steps, nodes=20):
    """E y_N of gEM for constant f_k = σ e_k: Ω = f0 h + σ ΔW, a 3-D Gauss–Hermite rule."""
    z, w = np.polynomial.hermite_e.hermegauss(nodes)
    w = w / w.sum()
    h = T / n_steps
    grid = np.stack(np.meshgrid(z, z, z, indexing="ij"), axis=-1).reshape(-1, 3)
    weights = np.einsum("i,j,k->ijk", w, w, w).ravel()
    step = np.einsum("p,pij->ij", weights, sk.so3.exp(f0 * h + sigma * np.sqrt(h) * grid))
    return np.linalg.matrix_power(step, n_steps)


def test_three_noises_gem_against_an_independent_quadrature(res):
    """gEM needs no Lévy areas, so its exact mean has a 3-D quadrature; the Monte Carlo errors
    must lie within 2.5 half-widths of it."""
    m3 = res["so3_m3_monte_carlo"]
    f0, sigma, exact = np.array(m3["f0"]), m3["sigma"], np.array(m3["exact"])
    r = m3["schemes"]["gEM"]
    for level, err, hw in zip(m3["levels"], r["errors"], r["half_widths"]):
        quad = np.linalg.norm(_gem_mean_three_noises(f0, sigma, m3["T"], 2**level) - exact)
        assert abs(err - quad) <= 2.5 * hw, (level, err, quad, hw)


def test_auv_higher_order_is_more_accurate_and_below_order_two(res):
    for key in ("auv_reference", "auv_richardson"):
        s = res[key]["schemes"]
        assert all(a < b for a, b in zip(s["gSRK1.5"]["errors"], s["gSRK1"]["errors"])), key
    r = res["auv_reference"]["schemes"]["gSRK1.5"]
    assert r["order"] is not None and r["order_ci"][1] < 1.9, r
    assert res["auv_reference"]["verdicts"]["gSRK1.5"] == "does not reproduce"


def test_auv_references_agree(res):
    ref, rich = res["auv_reference"], res["auv_richardson"]
    for level, err in zip(rich["levels"], rich["schemes"]["gSRK1"]["errors"]):
        other = ref["schemes"]["gSRK1"]["errors"][ref["levels"].index(level)]
        assert 2 / 3 <= err / other <= 3 / 2, (level, err, other)


def test_cost_arithmetic(res):
    cost, ref = res["cost"], res["auv_reference"]["schemes"]
    params = _params()
    assert {p["eps"] for p in cost["plan"]} == set(res["parameters"]["targets"])
    for label, c in cost["per_scheme"].items():
        assert 0.1 < c["sigma_phi"] < 10, (label, c)
        # the 95% half-width of E φ over the cost run's paths, 1.96 σ_φ / √N
        assert c["half_width_phi"] == pytest.approx(1.96 * c["sigma_phi"] / math.sqrt(params["cost_paths"]),
                                                    rel=1e-12), (label, c)
    # CPU seconds per path-step of one run each over cost_paths × 2^cost_level path-steps: the runs
    # follow one another in the chapter, and a process's CPU time grows at most as fast as the
    # wall clock times its usable cores
    solves = sum(c["seconds_per_path_step"] for c in cost["per_scheme"].values())
    solves *= params["cost_paths"] * 2 ** params["cost_level"]
    assert 0 < solves < res["chapter_wall_time_s"] * len(os.sched_getaffinity(0)), solves
    for p in cost["plan"]:
        r = ref[p["scheme"]]
        ok = np.array(r["resolved"])
        dt, err = np.array(r["dt"])[ok], np.array(r["errors"])[ok]
        C = math.exp(np.mean(np.log(err) - r["order"] * np.log(dt)))
        T = res["parameters"]["T"]
        assert p["steps"] == math.ceil(T / (p["eps"] / (2 * C)) ** (1 / r["order"])), p
        sigma = cost["per_scheme"][p["scheme"]]["sigma_phi"]
        assert p["paths"] == math.ceil((2 * 1.96 * sigma / p["eps"]) ** 2), p
        per_step = cost["per_scheme"][p["scheme"]]["seconds_per_path_step"]
        assert p["core_seconds"] == pytest.approx(p["paths"] * p["steps"] * per_step, rel=1e-12)
    for eps in res["parameters"]["targets"]:
        rows = [p for p in cost["plan"] if p["eps"] == eps]
        assert cost["cheapest"][f"{eps:g}"] == min(rows, key=lambda p: p["core_seconds"])["scheme"]
    assert params["cost_level"] == res["parameters"]["cost_level"]


def test_scaling_is_bit_identical_and_the_projection_adds_up(res):
    sc = res["scaling"]
    assert sc["bit_identical"] is True
    assert set(sc["runs"]) == {"in-process", "dask, 1 worker", "dask, 2 workers"}
    for name, run in sc["runs"].items():
        assert len(run["load"]) == 2, name
    # the in-process study and the dask runs followed one another, inside the chapter
    assert 0 < sum(run["wall_s"] for run in sc["runs"].values()) < res["chapter_wall_time_s"], sc["runs"]
    for name, run in sc["runs"].items():
        assert run["cpu_s"] > 0, name
    n = res["so3_m1_monte_carlo"]["n_paths"]
    one = sc["runs"]["dask, 1 worker"]["cpu_s"]               # the projection uses CPU time
    proj = sc["projection"]
    assert proj["core_hours"] == pytest.approx(1e8 * one / n / 3600, rel=1e-12)
    assert proj["workers_for_one_hour"] == math.ceil(proj["core_hours"])
    steps = len(SCHEMES) * sum(2**level for level in res["so3_m1_monte_carlo"]["levels"])
    assert proj["core_seconds_per_path_step"] == pytest.approx(one / n / steps, rel=1e-12)


def test_every_verdict_is_recorded_for_the_reproduction_page(out, res, run_notebook):
    """Every fitted weak order of every study is a row of claims.json (rule "claim"), with its
    interval and verdict; "not resolved" makes no row. The one-step claim of (c) is recorded too."""
    claims = read_json(out, "claims.json")["claims"]
    recorded = {(c["measured"], c["lo"], c["hi"], c["verdict"]) for c in claims}
    studies = ("so3_m1_monte_carlo", "so3_m1_quadrature", "sriw1_linear_quadrature", "so3_m3_monte_carlo",
               "auv_reference", "auv_richardson")
    fitted = [(r["order"], *r["order_ci"], res[s]["verdicts"][label])
              for s in studies for label, r in res[s]["schemes"].items() if r["order"] is not None]
    assert set(fitted) <= recorded
    assert len(claims) == len(fitted) + 1
    assert all(c["rule"] == "claim" for c in claims)
    assert any("one-step" in c["claim"] for c in claims)
    cost = read_json(out, "cost.json")
    assert cost["chapter"] == NAME
    check_cost_record(cost, run_notebook.seconds[NAME])


def test_scaling_run_records_load_and_cores(res):
    """Issue 14: the scaling run says how loaded the machine was and how many cores it has."""
    summary = res["scaling"]["summary"]
    assert summary["cores"] == len(os.sched_getaffinity(0)), summary
    loads = [x for run in res["scaling"]["runs"].values() for x in run["load"]]
    assert None not in loads and summary["load_max"] == max(loads), (summary, loads)
    assert all(len(run["load"]) == 2 for run in res["scaling"]["runs"].values())
