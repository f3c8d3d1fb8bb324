"""Chapter 6, several noises (m > 1): Lévy areas and strong order 1, at reduced cost.

Reduced parameters (tests/notebook_params/06_several_noises.json): S² with 200 paths,
Δ = 2^-3 … 2^-8, ambient SRI2 reference at 2^-11; the AUV (m = 2, 3) with 100 paths,
Δ = 2^-6 … 2^-9, reference at 2^-13; controls with 100 paths, reference at 2^-10; T = 1.

Measured at these parameters with seeds 2025 (the chapter's), 1, 2, 3 and 4; fitted orders
with 95% bootstrap intervals over paths:

* S²: gSRK1 with the default q = 1: 1.011–1.029 (half-widths ≈ 0.025); q = 2 and the closed
  form 1.008–1.023; gEM 0.486–0.504; gSRK1 with q = 0 0.486–0.505 (upper CI ends ≤ 0.54).
  So |order − 1| ≤ 0.1 and |gEM − 0.5| ≤ 0.1 (≥ 3 half-widths beyond the worst seed), and
  q = 0 ≤ 0.65 with its upper CI end < 0.8.
* AUV, gSRK1 with q = 1: 0.913–0.983 (m = 2), 0.754–0.954 (m = 3, half-widths ≈ 0.1: few
  paths of a strongly driven problem); q = 0: 0.27–0.42. We require q = 1 ≥ 0.65 (about one
  half-width below the worst seed, and well above the 0.5 that lost areas give), q = 0 ≤ 0.65
  and a gap q1 − q0 ≥ 0.25 (measured ≥ 0.39).
* Negative controls (A = 0, fresh areas on every grid), gSRK1: 0.28–0.57 on every problem and
  seed, at least 0.34 below the same problem's gSRK1 with aggregated areas. We require ≤ 0.7
  and a gap ≥ 0.25.
* The reference check (30 paths): fits against the ambient reference and against gSRK1 (q = 2)
  at the same fine step differ by 0.050–0.083 here (the AUV reference at 2^-13 is coarse; in the
  full run at 2^-15 the difference is 0.017). We require ≤ 0.15. The two references differ by
  0.45–0.65 times gSRK1's error at the finest step; we require < 1.
* Area moments: E A²/(h²/4) within 2.6 standard errors of 1 (we allow 5, the standard error
  being computed in the chapter); E I²/(h²/2) 0.979–1.044 (we allow ±0.1); correlation of
  fresh coarse areas with the Chen aggregate |ρ| ≤ 0.017 on 5000 paths (we allow
  5/√5000 ≈ 0.07); the Chen aggregate correlates with itself.
* Invariants: gSRK1 ≤ 5e-14 over 50 paths × 2^10 steps (we require ≤ 1e-12), the ambient
  scheme ≥ 1.9e-3 (we require ≥ 1e-6).
* Cost: at h = 2^-12 (11 Fourier terms for m = 3), sampling ΔW and areas took 2.9–4.7 times as
  long as ΔW alone; we require > 1.5 (a timing on a shared machine, hence the wide margin).

The chapter ran in 24–39 s at these parameters on the shared two-core machine.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import srkmk as sk
import srkmk.book as skb
from conftest import read_json

NAME = "06_several_noises"
PROBLEMS = {"sphere": 3, "auv_m2": 2, "auv_m3": 3}
METHODS = ("commutative", "resampled")


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook(NAME)


@pytest.fixture(scope="module")
def conv(out):
    return read_json(out, "convergence.json")


def scheme(study, label):
    return study["schemes"][label]


def test_outputs_exist(out):
    for name in ("orders.png", "controls.png", "area_cost.png", "convergence.json", "brackets.json",
                 "invariants.json", "area_cost.json", "blowup.json", "refcheck.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name


def test_every_figure_has_its_numbers(out, conv):
    """Each figure's JSON beside it (skb.save_figure) holds the numbers the figure shows."""
    for figure in ("orders", "controls", "area_cost"):
        assert (out / f"{figure}.png").is_file() and (out / f"{figure}.json").is_file(), figure
    assert read_json(out, "orders.json") == conv["orders"]
    assert read_json(out, "controls.json") == conv["controls"]
    cost = read_json(out, "area_cost.json")
    assert len(cost["rows"]) == len(cost["area_share_of_solve"]) > 0


def test_studies_record_areas_and_truncation(conv):
    assert conv["default_q_several_noises"] == sk.DEFAULT_Q_SEVERAL_NOISES
    # the studies and the controls ran one after another, inside the chapter
    walls = conv["wall_time_s"]
    studies = sum(walls["studies"].values()) + sum(walls["controls"].values())
    assert 0 < studies < walls["chapter"], walls
    for pid, m in PROBLEMS.items():
        study = conv["orders"][pid]
        h_ref = study["T"] * 2.0 ** -study["ref_level"]
        assert conv["n_noise"][pid] == m
        assert study["levy_area"] == "mr"
        assert study["n_terms"] == sk.mr_terms(m, h_ref), pid
        assert study["ref_level"] > max(study["levels"])
        assert study["wall_time_s"] == conv["wall_time_s"]["studies"][pid]
        # the default q for SRI2 with m > 1 is 1; q = 0 and q = 2 as requested
        assert scheme(study, "gSRK1 (default)")["q"] == 1
        assert scheme(study, "gSRK1 q=0")["q"] == 0 and scheme(study, "gSRK1 q=2")["q"] == 2
        for res in study["schemes"].values():
            assert len(res["errors"]) == len(study["levels"])
            assert all(e > 0 and math.isfinite(e) for e in res["errors"]), res["label"]
            lo, hi = res["order_ci"]
            assert lo <= res["order"] <= hi, res["label"]
        for method in METHODS:
            control = conv["controls"][pid][method]
            assert control["levy_area"] == method
            h_control = control["T"] * 2.0 ** -control["ref_level"]
            expected = None if method == "commutative" else sk.mr_terms(m, h_control)
            assert control["n_terms"] == expected, (pid, method)
    assert scheme(conv["orders"]["sphere"], "gSRK1 closed")["q"] is None


def test_area_moments(conv):
    """E A²/(h²/4) within 5 standard errors of 1 on the fine grid and on a coarse step, and
    fresh coarse areas uncorrelated with the Chen aggregate of the same increments."""
    moments, n = conv["area_moments"], conv["moment_paths"]
    for name, values in moments.items():
        assert abs(values["EA2"] - 1.0) <= 5 * values["EA2_se"], (name, values)
        assert abs(values["EI2"] - 1.0) <= 0.1, (name, values)
    assert moments["coarse, Chen"]["corr_with_chen"] == pytest.approx(1.0)
    assert abs(moments["coarse, fresh"]["corr_with_chen"]) <= 5 / math.sqrt(n), moments


def test_brackets_do_not_vanish(out):
    data = read_json(out, "brackets.json")
    # [f_k, f_l] = σ² e_k × e_l on S² (computed by the library, checked against np.cross)
    assert data["sphere_check"] <= 1e-15
    for value in data["brackets"]["sphere"].values():
        assert np.linalg.norm(value) == pytest.approx(data["sigma"] ** 2)
    assert min(data["auv_bracket_norms"]) > 0.1


def test_sphere_orders(conv):
    s = conv["orders"]["sphere"]
    for label in ("gSRK1 (default)", "gSRK1 q=2", "gSRK1 closed"):
        assert abs(scheme(s, label)["order"] - 1.0) <= 0.1, (label, scheme(s, label)["order"])
    assert abs(scheme(s, "gEM")["order"] - 0.5) <= 0.1, scheme(s, "gEM")["order"]
    # q = 0 drops the area term: order 1/2, its interval far below 1
    q0 = scheme(s, "gSRK1 q=0")
    assert q0["order"] <= 0.65 and q0["order_ci"][1] < 0.8, q0["order_ci"]


def test_auv_orders(conv):
    for pid in ("auv_m2", "auv_m3"):
        s = conv["orders"][pid]
        q1, q0 = scheme(s, "gSRK1 (default)"), scheme(s, "gSRK1 q=0")
        assert q1["order"] >= 0.65, (pid, q1["order"])
        assert q0["order"] <= 0.65, (pid, q0["order"])
        assert q1["order"] - q0["order"] >= 0.25, (pid, q1["order"], q0["order"])


def test_negative_controls_fall_to_one_half(conv):
    for pid in PROBLEMS:
        default = scheme(conv["orders"][pid], "gSRK1 (default)")["order"]
        for method in METHODS:
            (res,) = conv["controls"][pid][method]["schemes"].values()
            assert res["order"] <= 0.7, (pid, method, res["order"])
            assert default - res["order"] >= 0.25, (pid, method, res["order"])


def test_reference_check(out):
    data = read_json(out, "refcheck.json")
    assert data["max_order_difference"] <= 0.15, data["max_order_difference"]
    for pid in PROBLEMS:
        problem = data["problems"][pid]
        assert 0 < problem["distance"] < problem["ambient"]["errors"][-1], (pid, problem)


def test_invariants(out):
    data = read_json(out, "invariants.json")["max_deviation"]
    for pid in PROBLEMS:
        assert max(data[pid]["gSRK1"].values()) <= 1e-12, (pid, data[pid]["gSRK1"])
        assert min(data[pid]["SRK1 (ambient)"].values()) >= 1e-6, (pid, data[pid]["SRK1 (ambient)"])


def test_cost(out, conv):
    data = read_json(out, "area_cost.json")
    keys = ("sample_areas=False", "sample_areas=True", "solve_commutative", "solve_mr")
    for row in data["rows"]:
        assert row["n_m2"] == sk.mr_terms(2, row["h"]) and row["n_m3"] == sk.mr_terms(3, row["h"])
    # seconds per path-step, each the best of five timed calls of n_paths × steps path-steps: the
    # five calls of every entry took at least five times it, one after another in the chapter
    timed = 5 * data["n_paths"] * data["steps"] * sum(row[key] for row in data["rows"] for key in keys)
    assert 0 < timed < conv["wall_time_s"]["chapter"], timed
    assert data["area_share_of_solve"] == pytest.approx(
        [(row["solve_mr"] - row["solve_commutative"]) / row["solve_mr"] for row in data["rows"]], rel=1e-12)
    finest = min(data["rows"], key=lambda row: row["h"])
    assert finest["sample_areas=True"] > 1.5 * finest["sample_areas=False"], finest
    assert data["chen_over_sampling"] == pytest.approx(
        data["chen_time_per_path_step"] / data["rows"][-1]["sample_areas=True"], rel=1e-12)


def test_blowup_schema(out):
    data = read_json(out, "blowup.json")
    assert set(data["errors"]) == {"gSRK1, q = 1", "gSRK1, closed form", "SRK1 (ambient)"}
    for outcomes in data["errors"].values():
        assert set(outcomes) == {str(level) for level in data["levels"]}
        for message in outcomes.values():
            assert message is None or "NaN or inf" in message
