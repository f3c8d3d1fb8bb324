"""Chapter 5, the underwater vehicle (the paper's Figures 1 and 2), at reduced cost.

Reduced parameters (tests/notebook_params/05_underwater_vehicle.json): 150 paths,
Δ = 2^-5 … 2^-10, reference gSRK1.5 (closed-form dexp⁻¹) at 2^-12, T = 1. Every figure
``<name>.png`` has the numbers it shows beside it in ``<name>.json``.

Tolerances, from measurements at these parameters (seeds 1–5 and 2024):
* 95% bootstrap half-widths of the fitted orders: gEM ≈ 0.045, gSRK1 ≈ 0.02,
  gSRK1.5 (q = 2) ≈ 0.04, gSRK1.5 (q = 1) ≈ 0.03.
* Fitted orders over those seeds: gEM 0.46–0.49, gSRK1 0.96–0.99, gSRK1.5 (q = 2)
  1.46–1.51, gSRK1.5 (q = 1) 1.03–1.05. gSRK1 and gSRK1.5 sit slightly below theory
  (pre-asymptotic curvature; at 2^-10 the reference error is ≈ 14% of gSRK1.5's error),
  which the bootstrap, covering Monte Carlo error only, does not capture.
So we require |order − theory| ≤ 0.15 for gEM and gSRK1.5 (≈ 3.5 half-widths) and ≤ 0.1
for gSRK1 (≈ 5 half-widths, to leave room for the systematic −0.03). The paper's
gSRK1.5 with q = 1 must stay clearly below 1.5: order ≤ 1.25 and 1.5 outside its interval
(its upper CI end was ≤ 1.08 on every seed).
"""
from __future__ import annotations

import math

import pytest

from conftest import read_json

NAME = "05_underwater_vehicle"
SCHEMES = ("gEM", "gSRK1", "gSRK1.5", "gSRK1.5 (q=1, paper)")
EXPECTED_Q = {"gEM": 0, "gSRK1": 0, "gSRK1.5": 2, "gSRK1.5 (q=1, paper)": 1}
# the claimed slopes Figure 1 draws: the paper's orders (q = 1 is claimed to give 1.5 too)
REFERENCE_SLOPES = {"gEM": 0.5, "gSRK1": 1.0, "gSRK1.5": 1.5, "gSRK1.5 (q=1, paper)": 1.5}
PAPER_Y0 = [math.sqrt(2), math.sqrt(2), 0.0, 0.0, math.sqrt(2), math.sqrt(2)]
FIGURES = ("figure1", "figure2", "casimir_scaling")


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook(NAME)


@pytest.fixture(scope="module")
def fig1(out):
    return read_json(out, "figure1.json")


@pytest.fixture(scope="module")
def fig2(out):
    return read_json(out, "figure2.json")


@pytest.mark.parametrize("name", FIGURES)
def test_figure_and_its_numbers_exist(out, name):
    assert (out / f"{name}.png").stat().st_size > 0, name
    assert read_json(out, f"{name}.json"), name


def test_figure1_schema(fig1, out):
    for key in ("schemes", "n_paths", "seed", "T", "ref_level", "levels", "reference", "wall_time_s",
                "reference_error_estimate"):
        assert key in fig1, key
    assert set(fig1["schemes"]) == set(SCHEMES)
    assert fig1["reference"] == "gSRK1.5 (closed-form dexp^-1)"
    assert fig1["T"] == 1.0
    assert fig1["ref_level"] > max(fig1["levels"])
    # the study's own wall time, within the chapter's (which also runs Figure 2)
    assert 0 < fig1["wall_time_s"] < read_json(out, "cost.json")["wall_seconds"], fig1["wall_time_s"]
    n = len(fig1["levels"])
    for label in SCHEMES:
        res = fig1["schemes"][label]
        assert res["q"] == EXPECTED_Q[label], label
        assert res["expected"] == REFERENCE_SLOPES[label], label
        for key in ("dt", "errors", "errors_se"):
            assert len(res[key]) == n, (label, key)
        assert res["dt"] == pytest.approx([fig1["T"] * 2.0**-level for level in fig1["levels"]])
        lo, hi = res["order_ci"]
        assert lo <= res["order"] <= hi, label
        assert all(e > 0 and math.isfinite(e) for e in res["errors"]), label
        assert all(se > 0 for se in res["errors_se"]), label   # the error bars drawn


def test_figure1_errors_decrease_with_step(fig1):
    # each halving of Δ cuts the error by ≥ 2^0.45 ≈ 1.37 for gEM, far above the ≈ 7% standard errors
    for label in SCHEMES:
        res = fig1["schemes"][label]
        pairs = sorted(zip(res["dt"], res["errors"]))
        errs = [e for _, e in pairs]
        assert errs == sorted(errs), label


def test_figure1_orders(fig1):
    s = fig1["schemes"]
    assert abs(s["gEM"]["order"] - 0.5) <= 0.15, s["gEM"]["order"]
    assert abs(s["gSRK1"]["order"] - 1.0) <= 0.1, s["gSRK1"]["order"]
    assert abs(s["gSRK1.5"]["order"] - 1.5) <= 0.15, s["gSRK1.5"]["order"]


def test_paper_truncation_q1_loses_order(fig1):
    # The paper's q = 1 for gSRK1.5 (Theorem 3.2) does not give order 1.5 (chapter 02).
    res = fig1["schemes"]["gSRK1.5 (q=1, paper)"]
    assert res["order"] <= 1.25, res["order"]
    assert res["order_ci"][1] < 1.5, res["order_ci"]


def test_figure2_schema_and_casimirs(fig2):
    for key in ("dt", "T", "seed", "y0", "max_casimir_error"):
        assert key in fig2, key
    assert fig2["T"] == 1.0
    assert fig2["y0"] == pytest.approx(PAPER_Y0)   # the paper's initial value, not a rescaled one
    errs = fig2["max_casimir_error"]
    assert set(errs) == {"SRK1", "gSRK1"}
    for label in errs:
        assert set(errs[label]) == {"C1", "C2"}
    # SRKMK keeps the Casimirs to rounding (measured ≈ 1e-14 over 1024 steps) ...
    assert errs["gSRK1"]["C1"] <= 1e-12 and errs["gSRK1"]["C2"] <= 1e-12, errs["gSRK1"]
    # ... the ambient SRK1 does not (measured ≈ 4e-2 and 3e-1 at Δ = 2^-10).
    assert errs["SRK1"]["C1"] >= 1e-8 and errs["SRK1"]["C2"] >= 1e-8, errs["SRK1"]


def test_casimir_scaling_figure(out):
    """The ambient drift over 100 paths falls like Δ (measured slopes 1.05 for C1, 1.15 for C2),
    its 5%–95% band brackets the median, and no 'previously recorded' band is drawn."""
    scan = read_json(out, "casimir_scaling.json")
    assert set(scan) == {"levels", "dt", "n_paths", "seed", "T", "C1", "C2"}
    for k in ("C1", "C2"):
        med, lo, hi = scan[k]["median"], scan[k]["p05"], scan[k]["p95"]
        assert len(med) == len(lo) == len(hi) == len(scan["levels"])
        assert all(a <= m <= b for a, m, b in zip(lo, med, hi)), k
        assert med == sorted(med, reverse=True), (k, "the drift must fall as Δ falls")
        assert 0.8 <= scan[k]["slope"] <= 1.4, (k, scan[k]["slope"])
