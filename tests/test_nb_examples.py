"""Chapters 03 and 04: the four example manifolds of the paper's Sec. 2.4 (MATH §9), at reduced cost.

Tolerances. Invariants and exactness checks are deterministic rounding-level quantities: SRKMK
must keep them to 1e-12 relative to the invariant's scale (the observed values are ~1e-14 after
~500 steps), and the ambient schemes must visibly lose them (≥ 1e-8; observed 1e-4 to 5e-2).
Orders come from the reduced path counts in tests/notebook_params (100–200 paths), where the
95% bootstrap intervals over paths are about ±0.05 to ±0.06 wide (measured: e.g. gSRK1.5 on SO(3)
1.41 [1.36, 1.47], on Sym(4) 1.44 [1.38, 1.50]). We require the interval to reach within 0.15
of the theoretical order (about three half-widths) on either side and the point estimate to be
within 0.25 of it; a wrong Itô correction or dexp⁻¹ would miss by far more (MATH §2, §4).
"""
from __future__ import annotations

import pytest

from conftest import read_json

THEORY = {"gEM": 0.5, "gSRK1": 1.0, "gSRK1.5": 1.5}
CI_SLACK, POINT_SLACK = 0.15, 0.25
PNG_03 = ["rn_convergence.png", "so3_invariants.png", "so3_convergence.png"]
PNG_04 = ["sym_eigenvalues.png", "sym_convergence.png", "se3star_casimirs.png"]


@pytest.fixture(scope="module")
def out03(run_notebook):
    return run_notebook("03_examples_rn_so3")


@pytest.fixture(scope="module")
def out04(run_notebook):
    return run_notebook("04_examples_sym_se3star")


def check_orders(orders):
    assert set(orders) == set(THEORY)
    for label, o in orders.items():
        theory = THEORY[label]
        assert o["theoretical"] == theory
        lo, hi = o["order_ci"]
        assert hi >= theory - CI_SLACK and lo <= theory + CI_SLACK, (label, o["order_ci"], theory)
        assert abs(o["order"] - theory) <= POINT_SLACK, (label, o["order"], theory)


def test_rn_srkmk_is_plain_srk(out03):
    rn = read_json(out03, "examples_rn_so3.json")["rn"]
    assert rn["max_srkmk_minus_ambient"] <= 1e-12
    assert set(rn["max_diff_per_scheme"]) == set(THEORY)


def test_rn_orders_against_exact_solution(out03):
    check_orders(read_json(out03, "examples_rn_so3.json")["rn"]["orders"])


def test_so3_invariants(out03):
    so3 = read_json(out03, "examples_rn_so3.json")["so3"]
    # scale of both invariants is 1 (‖YᵀY − I‖ for ‖Y‖₂ = 1; det Y = 1)
    for key in ("max_orthogonality_error", "max_det_error"):
        assert so3[key]["gSRK1"] <= 1e-12, (key, so3[key])
        assert so3[key]["SRK1"] >= 1e-8, (key, so3[key])


def test_so3_exact_for_commuting_constant_coefficients(out03):
    so3 = read_json(out03, "examples_rn_so3.json")["so3"]
    assert so3["exact_commuting_error"] <= 1e-12
    assert so3["exact_errors_per_scheme"]["SRK1.5"] >= 1e-8   # the ambient scheme is not exact


def test_so3_orders(out03):
    check_orders(read_json(out03, "examples_rn_so3.json")["so3"]["orders"])


def test_sym_eigenvalues(out04):
    sym = read_json(out04, "examples_sym_se3star.json")["sym"]
    scale = max(abs(v) for v in sym["eigenvalues_y0"])
    assert sym["max_eigenvalue_error"]["gSRK1"] <= 1e-12 * scale
    assert sym["max_eigenvalue_error"]["SRK1"] >= 1e-8


def test_sym_orders(out04):
    check_orders(read_json(out04, "examples_sym_se3star.json")["sym"]["orders"])


def test_se3star_casimirs_and_sign(out04):
    se3 = read_json(out04, "examples_sym_se3star.json")["se3star"]
    for k in ("C1", "C2"):
        scale = abs(se3["casimirs_y0"][k])
        assert se3["max_casimir_error"]["gSRK1.5"][k] <= 1e-12 * scale
        assert se3["max_casimir_error"]["SRK1.5"][k] >= 1e-8
    assert se3["kirchhoff_mismatch"] <= 1e-14
    assert se3["paper_sign_mismatch"] >= 1e-3   # the printed + sign gives −F_i


@pytest.mark.parametrize("name", PNG_03)
def test_figures_03(out03, name):
    assert (out03 / name).stat().st_size > 0


@pytest.mark.parametrize("name", PNG_04)
def test_figures_04(out04, name):
    assert (out04 / name).stat().st_size > 0
