"""Chapter 01 (theory): dexp⁻¹ truncation slopes and the Itô-correction study.

Runs ``notebooks/01_theory.ipynb`` at the reduced parameters of
``tests/notebook_params/01_theory.json`` (100 paths, levels 3..8, reference level 11)
and checks its JSON output.
"""
from __future__ import annotations

import pytest

from conftest import read_json

NOMINAL = {"gEM": 0.5, "gSRK1": 1.0, "gSRK1.5": 1.5}
# Orders the corrected schemes must reach (the book's thresholds for "order 0.5/1/1.5 on the AUV").
THRESHOLD = {"gEM": 0.4, "gSRK1": 0.85, "gSRK1.5": 1.35}
# The 95% interval must exclude these: half of gEM's order, and the next-lower scheme's order otherwise.
EXCLUDED = {"gEM": 0.25, "gSRK1": 0.5, "gSRK1.5": 1.0}


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook("01_theory")


def test_figures_exist(out):
    for name in ("dexpinv_truncation.png", "dexpinv_radius.png", "ito_correction.png"):
        assert (out / name).stat().st_size > 0, name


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


def test_ito_correction_schema(out):
    d = read_json(out, "ito_correction.json")
    assert set(d) >= {"with", "without", "n_paths", "seed", "T", "ref_level"}
    for fam in ("with", "without"):
        assert set(d[fam]) == set(NOMINAL)
        for r in d[fam].values():
            assert set(r) >= {"dt", "errors", "order", "order_ci"}
            assert len(r["dt"]) == len(r["errors"]) == len(d["levels"])
            assert r["order_ci"][0] <= r["order"] <= r["order_ci"][1]


def test_corrected_orders(out):
    """With the correction the nominal orders come back.

    Reduced run (100 paths, levels 3..8): gEM 0.45 ± 0.02, gSRK1 0.91 ± 0.02,
    gSRK1.5 1.38 ± 0.03 (bootstrap s.e.). We require the threshold within two bootstrap
    standard errors, and the 95% interval to exclude the next-lower scheme's order
    (EXCLUDED: no order is lost).
    """
    d = read_json(out, "ito_correction.json")["with"]
    for label, r in d.items():
        assert r["order"] + 2 * r["order_se"] >= THRESHOLD[label], (label, r["order"], r["order_se"])
        assert r["order_ci"][0] > EXCLUDED[label], (label, r["order_ci"])


def test_uncorrected_errors_plateau(out):
    """Without the correction (paper's Eq. (5) as printed) the errors stay flat.

    Reduced run: every scheme's error is about 1.74 at both ends (finest/coarsest 0.96–1.08),
    fitted slopes within ±0.03 of zero, while the corrected errors at the finest step are
    0.22 (gEM), 0.03 (gSRK1), 0.002 (gSRK1.5). Criteria: finest > 0.5 × coarsest, slope < 0.25,
    and the uncorrected finest error > 3 × the corrected one.
    """
    d = read_json(out, "ito_correction.json")
    for label, r in d["without"].items():
        assert r["errors"][-1] > 0.5 * r["errors"][0], (label, r["errors"])
        assert r["order"] < 0.25, (label, r["order"])
        assert r["errors"][-1] > 3 * d["with"][label]["errors"][-1], label
