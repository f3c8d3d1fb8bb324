"""Chapter 01 (theory): dexp⁻¹ truncation slopes and the Itô-correction study.

Runs ``notebooks/01_theory.ipynb`` at the reduced parameters of
``tests/notebook_params/01_theory.json`` (100 paths, levels 3..8, reference level 11).
Every figure ``<name>.png`` has the numbers it shows beside it in ``<name>.json``; the tests
check what each figure must show through that file.
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import read_json

FIGURES = ("dexpinv_truncation", "dexpinv_radius", "ito_correction")
NOMINAL = {"gEM": 0.5, "gSRK1": 1.0, "gSRK1.5": 1.5}
# Orders the corrected schemes must reach (the book's thresholds for "order 0.5/1/1.5 on the AUV").
THRESHOLD = {"gEM": 0.4, "gSRK1": 0.85, "gSRK1.5": 1.35}
# The 95% interval must exclude these: half of gEM's order, and the next-lower scheme's order otherwise.
EXCLUDED = {"gEM": 0.25, "gSRK1": 0.5, "gSRK1.5": 1.0}
CORRECTED, PRINTED = "corrected", "as printed"   # the chapter's two families of solvers


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook("01_theory")


@pytest.fixture(scope="module")
def ito(out):
    return read_json(out, "ito_correction.json")


def family(ito, name):
    return {label: ito["schemes"][f"{label}, {name}"] for label in NOMINAL}


@pytest.mark.parametrize("name", FIGURES)
def test_figure_and_its_numbers_exist(out, name):
    assert (out / f"{name}.png").stat().st_size > 0, name
    assert read_json(out, f"{name}.json"), name


def test_dexpinv_truncation_slopes(out):
    """Small-θ slope of the truncation error = index of the first non-zero dropped Bernoulli term.

    Deterministic (no sampling): q = 0 -> 1, odd q -> q + 1, even q >= 2 -> q + 2, because
    B_3 = B_5 = ... = 0. Measured deviations are <= 0.06 (q = 10, where the fit window
    reaches θ = 1.5); tolerance ±0.1.
    """
    d = read_json(out, "dexpinv_truncation.json")
    assert set(d) >= {"theta", "errors", "slopes", "expected_slopes", "se3"}
    assert len(d["theta"]) >= 10
    for q in d["q"]:
        q = str(q)
        expected = 1 if q == "0" else (int(q) + 1 if int(q) % 2 else int(q) + 2)
        assert d["expected_slopes"][q] == expected
        assert len(d["errors"][q]) == len(d["theta"])
        for slopes in (d["slopes"], d["se3"]["slopes"]):
            assert slopes[q] is not None, f"q = {q}: no points in the fit window"
            assert abs(slopes[q] - expected) < 0.1, (q, slopes[q], expected)
    # B_3 = 0: q = 2 and q = 3 are the same operator, bit for bit
    assert d["errors"]["2"] == d["errors"]["3"]


def test_dexpinv_radius_figure(out):
    """The radius figure must show more terms helping inside θ < 2π and hurting beyond it.

    Worst case over directions, q = 2, 8, 16, 32, 64 (measured at θ = 5: 2.3, 0.55, 0.088,
    2.3e-3, 1.5e-6; at θ = 7: 12, 24, 58, 320, 1e4): strictly monotone in q at θ = 4..5.5 and
    at θ = 7..7.5.
    """
    d = read_json(out, "dexpinv_radius.json")
    theta = np.array(d["theta"])
    qs = sorted(d["errors"], key=int)
    assert [int(q) for q in qs] == [2, 8, 16, 32, 64]
    errors = np.array([d["errors"][q] for q in qs])          # (q, theta)
    assert errors.shape == (len(qs), len(theta))
    assert theta.min() < np.pi and theta.max() > 2 * np.pi + 1
    inside = (theta >= 4.0) & (theta <= 5.5)
    beyond = (theta >= 7.0) & (theta <= 7.5)
    assert inside.any() and beyond.any()
    assert np.all(np.diff(errors[:, inside], axis=0) < 0), "more terms must help for θ < 2π"
    assert np.all(np.diff(errors[:, beyond], axis=0) > 0), "more terms must hurt for θ > 2π"


def test_ito_correction_schema(ito):
    assert set(ito) >= {"schemes", "n_paths", "seed", "T", "levels", "ref_level", "reference"}
    assert ito["reference"] == "SRK1.5"   # ambient SRIW1, no dexp⁻¹ involved
    assert set(ito["schemes"]) == {f"{label}, {fam}" for label in NOMINAL for fam in (CORRECTED, PRINTED)}
    for r in ito["schemes"].values():
        assert len(r["dt"]) == len(r["errors"]) == len(r["errors_se"]) == len(ito["levels"])
        assert r["order_ci"][0] <= r["order"] <= r["order_ci"][1]
        assert r["expected"] == NOMINAL[r["label"].split(",")[0]]   # the dotted slopes drawn


def test_corrected_orders(ito):
    """With the correction the nominal orders come back.

    Reduced run (100 paths, levels 3..8): gEM 0.45 ± 0.02, gSRK1 0.91 ± 0.02,
    gSRK1.5 1.38 ± 0.03 (bootstrap s.e.). We require the threshold within two bootstrap
    standard errors, and the 95% interval to exclude the next-lower scheme's order
    (EXCLUDED: no order is lost).
    """
    for label, r in family(ito, CORRECTED).items():
        assert r["order"] + 2 * r["order_se"] >= THRESHOLD[label], (label, r["order"], r["order_se"])
        assert r["order_ci"][0] > EXCLUDED[label], (label, r["order_ci"])
        errs = [e for _, e in sorted(zip(r["dt"], r["errors"]))]
        assert errs == sorted(errs), (label, "errors must fall with Δ")


def test_uncorrected_errors_plateau(ito):
    """Without the correction (paper's Eq. (5) as printed) the errors stay flat.

    Reduced run: every scheme's error is about 1.74 at both ends (finest/coarsest 0.96–1.08),
    fitted slopes within ±0.03 of zero, while the corrected errors at the finest step are
    0.22 (gEM), 0.03 (gSRK1), 0.002 (gSRK1.5). Criteria: finest > 0.5 × coarsest, slope < 0.25,
    and the uncorrected finest error > 3 × the corrected one.
    """
    corrected = family(ito, CORRECTED)
    for label, r in family(ito, PRINTED).items():
        assert r["errors"][-1] > 0.5 * r["errors"][0], (label, r["errors"])
        assert r["order"] < 0.25, (label, r["order"])
        assert r["errors"][-1] > 3 * corrected[label]["errors"][-1], label


def test_every_verdict_is_recorded_for_the_reproduction_page(out, ito):
    """Six orders, each judged against the paper's claim (rule "claim"), are in claims.json
    with the study's order, interval and verdict; the chapter's cost is recorded too."""
    from srkmk.studies import verdict

    claims = read_json(out, "claims.json")["claims"]
    assert len(claims) == len(ito["schemes"]) == 6
    recorded = {(c["measured"], c["lo"], c["hi"], c["verdict"]) for c in claims}
    for r in ito["schemes"].values():
        assert r["rule"] == "claim"
        assert (r["order"], *r["order_ci"], verdict(r["order_ci"], r["expected"])) in recorded
    assert read_json(out, "cost.json")["chapter"] == "01_theory"
