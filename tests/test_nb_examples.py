"""Chapters 03 and 04: the four example manifolds of the paper's Sec. 2.4, at reduced cost.

Every figure ``<name>.png`` has the numbers it shows beside it in ``<name>.json``; the tests
check what each figure must show through that file. The checks that are not figures are in
``examples_rn_so3.json`` and ``examples_sym_se3star.json``.

Tolerances. Invariants and exactness checks are deterministic rounding-level quantities: SRKMK
must keep them to 1e-12 relative to the invariant's scale (the observed values are ~1e-14 after
~500 steps), and the ambient schemes must visibly lose them (≥ 1e-8; observed 1e-4 to 5e-2).
Orders come from the reduced path counts in tests/notebook_params (100–200 paths), where the
95% bootstrap intervals over paths are about ±0.05 to ±0.06 wide (measured: e.g. gSRK1.5 on SO(3)
1.41 [1.36, 1.47], on Sym(4) 1.44 [1.38, 1.50]). We require the interval to reach within 0.15
of the theoretical order (about three half-widths) on either side and the point estimate to be
within 0.25 of it; a wrong Itô correction or dexp⁻¹ would miss by far more (chapters 01, 02).
"""
from __future__ import annotations

import pytest

from conftest import read_json

THEORY = {"gEM": 0.5, "gSRK1": 1.0, "gSRK1.5": 1.5}
CI_SLACK, POINT_SLACK = 0.15, 0.25
FIGURES = {"03_examples_rn_so3": ["rn_convergence", "so3_invariants", "so3_convergence"],
           "04_examples_sym_se3star": ["sym_eigenvalues", "sym_convergence", "se3star_casimirs"]}


@pytest.fixture(scope="module")
def out03(run_notebook):
    return run_notebook("03_examples_rn_so3")


@pytest.fixture(scope="module")
def out04(run_notebook):
    return run_notebook("04_examples_sym_se3star")


def check_convergence_figure(study, levels_key="levels"):
    """A convergence figure: gEM, gSRK1, gSRK1.5 with errors that fall, the claimed slopes drawn
    (``expected``), and fitted orders consistent with them."""
    schemes = study["schemes"]
    assert set(schemes) == set(THEORY)
    for label, o in schemes.items():
        theory = THEORY[label]
        assert o["expected"] == theory
        assert len(o["dt"]) == len(o["errors"]) == len(o["errors_se"]) == len(study[levels_key])
        assert o["errors"][-1] < o["errors"][0], (label, "errors must fall with Δ")
        lo, hi = o["order_ci"]
        assert hi >= theory - CI_SLACK and lo <= theory + CI_SLACK, (label, o["order_ci"], theory)
        assert abs(o["order"] - theory) <= POINT_SLACK, (label, o["order"], theory)


@pytest.mark.parametrize("notebook, name", [(nb, name) for nb, names in FIGURES.items() for name in names])
def test_figure_and_its_numbers_exist(run_notebook, notebook, name):
    out = run_notebook(notebook)
    assert (out / f"{name}.png").stat().st_size > 0, name
    assert read_json(out, f"{name}.json"), name


def test_rn_srkmk_is_plain_srk(out03):
    rn = read_json(out03, "examples_rn_so3.json")["rn"]
    assert rn["max_srkmk_minus_ambient"] <= 1e-12
    assert set(rn["max_diff_per_scheme"]) == set(THEORY)


def test_rn_convergence_figure_against_exact_solution(out03):
    study = read_json(out03, "rn_convergence.json")
    assert study["reference"] == "exact solution"
    check_convergence_figure(study)


def test_so3_invariants_figure(out03):
    so3 = read_json(out03, "so3_invariants.json")
    # scale of both invariants is 1 (‖YᵀY − I‖ for ‖Y‖₂ = 1; det Y = 1)
    for key in ("max_orthogonality_error", "max_det_error"):
        assert so3[key]["gSRK1"] <= 1e-12, (key, so3[key])
        assert so3[key]["SRK1"] >= 1e-8, (key, so3[key])


def test_so3_exact_for_commuting_constant_coefficients(out03):
    so3 = read_json(out03, "examples_rn_so3.json")["so3"]
    assert so3["exact_commuting_error"] <= 1e-12
    assert so3["exact_errors_per_scheme"]["SRK1.5"] >= 1e-8   # the ambient scheme is not exact


def test_so3_convergence_figure(out03):
    study = read_json(out03, "so3_convergence.json")
    assert study["reference"] == "SRK1.5"
    check_convergence_figure(study)


def test_sym_eigenvalues_figure(out04):
    sym = read_json(out04, "sym_eigenvalues.json")
    scale = max(abs(v) for v in sym["eigenvalues_y0"])
    assert sym["max_eigenvalue_error"]["gSRK1"] <= 1e-12 * scale
    assert sym["max_eigenvalue_error"]["SRK1"] >= 1e-8
    # the ambient error is a change of spectrum, not a loss of symmetry
    assert max(sym["max_asymmetry"].values()) <= 1e-12 * scale


def test_sym_convergence_figure(out04):
    study = read_json(out04, "sym_convergence.json")
    assert study["reference"] == "SRK1.5"
    check_convergence_figure(study)


def test_se3star_casimirs_figure(out04):
    se3 = read_json(out04, "se3star_casimirs.json")
    for k in ("C1", "C2"):
        scale = abs(se3["casimirs_y0"][k])
        assert se3["max_casimir_error"]["gSRK1.5"][k] <= 1e-12 * scale
        assert se3["max_casimir_error"]["SRK1.5"][k] >= 1e-8


def test_se3star_sign_of_f(out04):
    se3 = read_json(out04, "examples_sym_se3star.json")["se3star"]
    assert se3["kirchhoff_mismatch"] <= 1e-14
    assert se3["paper_sign_mismatch"] >= 1e-3   # the printed + sign gives −F_i


def test_fast_path_for_a_user_model(out03):
    # The row-function and affine forms of the SO(3) attitude model run the compiled step and give
    # the numpy callables' answer to rounding (1e-12: ≤ 2^6 steps of O(1) rotations, a few ulp each).
    fast = read_json(out03, "examples_rn_so3.json")["fast_path"]
    assert fast["compiled"]
    assert fast["max_difference"] <= 1e-12
    assert set(fast["timings_s"]) == {f"{form}, {call}" for form in ("row functions", "affine maps", "numpy callables")
                                      for call in ("first call", "later call")}
