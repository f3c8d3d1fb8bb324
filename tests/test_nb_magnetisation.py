"""Chapter 8, thermal fluctuations of a magnetic moment (stochastic LLG), at reduced cost.

Reduced parameters (tests/notebook_params/08_magnetisation.json): equilibrium with 2000 paths per
ξ ∈ {0.5, 1, 2, 4, 7, 10}, T = 8, Δ = 2^-5; the law of m·ĥ with 2000 paths; strong orders with
100 paths, Δ = 2^-3 … 2^-7 against gSRK1 at 2^-10; relaxation with 300 paths.

Measured at these parameters with the chapter's seed 2026: ⟨m·ĥ⟩ − L(ξ) between −1.3 and +0.2
standard errors for the six ξ; bias at Δ = 2^-5 (against 2^-7, 500 paths) 6.6e-3 ± 7.1e-3 at
ξ = 0.5 and 1.0e-3 ± 1.4e-4 at ξ = 10; χ² p-values 0.34 and 0.03; gSRK1 strong order 1.06
[1.01, 1.11], gEM 0.49, renormalised Heun 0.56 [0.50, 0.61], Heun 0.61; |m| − 1 ≤ 1.3e-15 for gEM
and gSRK1, 0.12 for Heun without renormalisation at Δ = 2^-5 (and a blow-up at 2^-3). The
notebook ran in 40 s on the shared two-core machine at load 4–6.

The strong-order part alone over eight seeds (2026–2033) at these parameters: gSRK1 0.977–1.063,
gEM 0.464–0.557, renormalised Heun 0.544–0.634 (upper CI ends ≤ 0.684), Heun's error at the finest
step 9.6–12.6 times gSRK1's. The bounds below (gSRK1 ≥ 0.85, Heun in [0.35, 0.7], |gEM − ½| ≤ 0.15,
ratio > 3) lie beyond the worst seed.
"""
from __future__ import annotations

import math

import pytest

import srkmk as sk
from conftest import check_cost_record, read_json

NAME = "08_magnetisation"
FIGURES = ("bias", "equilibrium", "law", "norm", "strong", "relaxation", "work_precision")


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook(NAME)


def test_every_figure_has_its_numbers(out):
    for name in FIGURES:
        assert (out / f"{name}.png").stat().st_size > 0, name
        assert (out / f"{name}.json").is_file(), name
    for name in ("claims.json", "cost.json", "derivation.json", "relaxation_cost.json"):
        assert (out / name).is_file(), name


def test_derivation_checks(out):
    d = read_json(out, "derivation.json")
    assert d["sign_check"] <= 1e-15 and d["step1"] <= 1e-13 and d["step2"] <= 1e-13
    assert abs(d["flux"]["1.0"]) <= 1e-12
    assert min(abs(d["flux"]["0.9"]), abs(d["flux"]["1.1"])) >= 1e-3


def test_equilibrium_matches_the_langevin_function(out):
    """⟨m·ĥ⟩ within 3 half-widths of L(ξ) for every ξ; L(ξ) recomputed here, not read."""
    data = read_json(out, "equilibrium.json")
    rows = data["rows"]
    xis = [r["xi"] for r in rows]
    assert len(set(xis)) >= 5 and min(xis) <= 0.5 + 1e-12 and max(xis) >= 10 - 1e-12
    for r in rows:
        exact = sk.models.langevin(r["xi"])
        assert r["langevin"] == exact
        assert 0 < r["half_width"] < 0.05, r
        assert abs(r["mean"] - exact) <= 3 * r["half_width"], r
        assert sk.models.llg_xi(data["alpha"], data["field"], r["sigma"]) == pytest.approx(r["xi"], rel=1e-12)


def test_bias_is_measured(out):
    bias = read_json(out, "bias.json")
    assert len(bias) == 2
    for study in bias.values():
        res = study["schemes"]["gSRK1"]
        assert all(e >= 0 and math.isfinite(e) for e in res["errors"])
        assert res["errors"][-1] < res["errors"][0]


def test_law_of_alignment(out):
    data = read_json(out, "law.json")
    for xi, law in data["laws"].items():
        assert sum(law["p"]) == pytest.approx(1.0)
        assert sum(law["exact"]) == pytest.approx(1.0, rel=1e-12)
        assert law["p_value"] >= 1e-3, (xi, law["chi2"], law["dof"])


def test_norm(out):
    data = read_json(out, "norm.json")["max_deviation"]
    assert data["gEM"] <= 1e-12 and data["gSRK1"] <= 1e-12
    renormed = [v for k, v in data.items() if "renormalised" in k]
    free = [v for k, v in data.items() if k.startswith("Heun,") and "renormalised" not in k]
    assert renormed and max(renormed) <= 1e-12
    assert free and min(free) >= 1e-3


def test_strong_orders(out):
    schemes = read_json(out, "strong.json")["schemes"]
    gsrk1, heun = schemes["gSRK1"], schemes["Heun (renormalised)"]
    assert gsrk1["order"] >= 0.85, gsrk1["order_ci"]
    assert 0.35 <= heun["order"] <= 0.7, heun["order_ci"]
    assert gsrk1["order"] - heun["order"] >= 0.3
    assert abs(schemes["gEM"]["order"] - 0.5) <= 0.15
    assert heun["errors"][-1] > 3 * gsrk1["errors"][-1]


def test_relaxation_and_cost(out):
    data = read_json(out, "work_precision.json")
    gsrk1 = sorted((r for r in data["rows"] if r["scheme"] == "gSRK1"), key=lambda r: -r["step"])
    assert gsrk1[-1]["error"] < gsrk1[0]["error"] / 3
    for r in data["rows"]:
        assert len(r["all_seconds"]) == data["rounds"]
        assert r["seconds"] == min(r["all_seconds"])
    # the timed runs follow one another inside the chapter
    timed = sum(sum(r["all_seconds"]) for r in data["rows"])
    assert 0 < timed < read_json(out, "cost.json")["wall_seconds"], timed


def test_claims_are_recorded(out, run_notebook):
    claims = read_json(out, "claims.json")
    assert claims["chapter"] == NAME
    rows = claims["claims"]
    equilibrium = [r for r in rows if r["claim"].startswith("equilibrium")]
    assert len(equilibrium) == len(read_json(out, "equilibrium.json")["rows"])
    assert all(r["verdict"] in ("agrees", "marginal", "disagrees") for r in equilibrium)
    orders = {r["claim"].split(" strong")[0]: r for r in rows if "strong order" in r["claim"]}
    for label in ("gSRK1", "gEM", "Heun (renormalised)"):
        r = orders[label]
        assert r["verdict"] in ("reproduces", "inconclusive", "does not reproduce")
        assert r["lo"] <= r["measured"] <= r["hi"]
    check_cost_record(read_json(out, "cost.json"), run_notebook.seconds[NAME])
