"""Chapter 9, work–precision, at reduced cost (tests/notebook_params/09_work_precision.json).

Reduced: the vehicle at 40 paths, Δ = 2^-3 … 2^-9, reference at 2^-11 (checked against 2^-12);
S² at 30 paths, Δ = 2^-2 … 2^-7, reference at 2^-9; the weak SO(3) study at 1000 paths per timed
run, Δ = 1 … 2^-5; two timing rounds. About 30 s of notebook time on a loaded 2-core machine
(load average 6).

Times are not asserted (other processes share this machine). What is asserted: every scheme has
errors and times; each table is what the rule gives on the JSON's own times and errors,
recomputed here independently of the library; the reference's resolution flags follow its error
estimate; the three implementations of one scheme give the same per-path errors to 1e-12 of the
size of the state.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import PARAMS, check_cost_record, read_json

NAME = "09_work_precision"
STRONG = ("auv_work_precision", "sphere_work_precision")


@pytest.fixture(scope="module")
def out(run_notebook):
    return run_notebook(NAME)


def _params():
    return json.loads((PARAMS / f"{NAME}.json").read_text())


def _pick(methods, eps, error_key="errors"):
    """The rule, written again: the cheapest measured point with error <= eps."""
    best = None
    for label, res in methods.items():
        for level, err, sec in zip(res["levels"], res[error_key], res["seconds"]):
            if err is not None and sec is not None and err <= eps and (best is None or sec < best[2]):
                best = (label, level, sec, err)
    return best


def test_outputs_exist(out):
    for name in (*STRONG, "weak_work_precision"):
        for ext in (".png", ".json"):
            path = out / (name + ext)
            assert path.is_file() and path.stat().st_size > 0, path.name
    for name in ("claims.json", "cost.json", "parameters.json"):
        assert (out / name).is_file(), name


def test_parameters_are_recorded(out):
    recorded = read_json(out, "parameters.json")["parameters"]
    for key, value in _params().items():
        assert recorded[key] == value, key
    auv = read_json(out, "auv_work_precision.json")
    assert auv["n_paths"] == recorded["auv_paths"] and auv["levels"] == recorded["auv_levels"]
    assert auv["reference"]["level"] == recorded["auv_ref_level"]
    assert auv["rounds"] == recorded["rounds"]


@pytest.mark.parametrize("name", STRONG)
def test_every_scheme_has_errors_and_times(out, name):
    study = read_json(out, name + ".json")
    rounds = study["rounds"]
    assert len(study["methods"]) >= 8
    paths = {res["path"] for res in study["methods"].values()}
    assert paths == {"compiled", "numpy", "baseline"}
    for label, res in study["methods"].items():
        n = len(res["levels"])
        assert n >= 2, label
        for key in ("dt", "errors", "errors_se", "path_errors", "seconds", "seconds_rounds", "timing_blew_up"):
            assert len(res[key]) == n, (label, key)
        measured = [i for i, (e, t) in enumerate(zip(res["errors"], res["seconds"])) if e is not None and t]
        assert len(measured) >= 2, label
        for i in range(n):
            if res["errors"][i] is None or res["timing_blew_up"][i]:
                assert res["seconds"][i] is None and res["seconds_rounds"][i] == [], (label, i)
                continue
            assert res["errors"][i] > 0, (label, i)
            assert len(res["seconds_rounds"][i]) == rounds, (label, i)
            assert res["seconds"][i] == pytest.approx(float(np.median(res["seconds_rounds"][i])), rel=1e-12)
            assert len(res["path_errors"][i]) == study["n_paths"], (label, i)
            assert res["errors"][i] == pytest.approx(float(np.mean(res["path_errors"][i])), rel=1e-12)
    # the timed runs (each method's first call, then every round at every level) follow one
    # another inside the study
    timed = sum(res["first_call_s"] + sum(map(sum, res["seconds_rounds"])) for res in study["methods"].values())
    assert 0 < timed <= study["wall_time_s"], (timed, study["wall_time_s"])


@pytest.mark.parametrize("name", STRONG)
def test_table_is_the_rule_applied_to_the_json(out, name):
    study = read_json(out, name + ".json")
    ref = study["reference"]
    assert ref["error_estimate"] > 0 and ref["estimated_against_level"] == ref["level"] + 1
    assert [row["eps"] for row in study["cheapest"]] == study["targets"]
    for row in study["cheapest"]:
        assert row["resolved"] == (ref["error_estimate"] <= ref["margin"] * row["eps"]), row
        if not row["resolved"]:
            assert row["label"] is None
            continue
        best = _pick(study["methods"], row["eps"])
        if best is None:
            assert row["label"] is None
        else:
            assert (row["label"], row["level"], row["seconds"], row["error"]) == best, (row, best)
    assert any(row["label"] for row in study["cheapest"]), "no target reached at all"


def test_one_scheme_three_implementations_give_the_same_errors(out):
    """Per path and step, |e_a − e_b| ≤ ‖y_a − y_b‖; it must be at most 1e-12 of the size of the
    state (measured 3.7e-14 at full fidelity, the vehicle's SRIW1 baseline against srkmk's ambient
    SRK1.5 over 2^14 steps; relative to the errors themselves, down to 4e-6, the same rounding is
    up to 6e-11)."""
    pairs = {"auv_work_precision": [("SRK1.5 (ambient)", "SRIW1, numpy baseline"),
                                    ("SRK1.5 (ambient)", "SRK1.5 (ambient), numpy path"),
                                    ("gSRK1.5 (q = 2)", "gSRK1.5 (q = 2), numpy path")],
             "sphere_work_precision": [("SRK1 (ambient)", "SRI2, numpy baseline"),
                                       ("EM (ambient)", "EM, numpy baseline"),
                                       ("gSRK1 (q = 1)", "gSRK1 (q = 1), numpy path")]}
    recorded = {(p["fast"], p["slow"]): p for p in read_json(out, "implementations.json")["pairs"]}
    for name, pair_list in pairs.items():
        study = read_json(out, name + ".json")
        methods, size = study["methods"], study["reference"]["state_norm"]
        assert size > 0.5, size                          # |y| is of order one on both problems
        for a, b in pair_list:
            ra, rb = methods[a], methods[b]
            common = [lv for lv in rb["levels"] if lv in ra["levels"]]
            assert len(common) >= 2, (a, b)
            worst = 0.0
            for lv in common:
                pa, pb = ra["path_errors"][ra["levels"].index(lv)], rb["path_errors"][rb["levels"].index(lv)]
                assert (pa is None) == (pb is None), (a, b, lv)
                if pa is not None:
                    worst = max(worst, float(np.abs(np.array(pa) - np.array(pb)).max()) / size)
            assert worst <= 1e-12, (a, b, worst)
            assert recorded[(a, b)]["max_difference_per_state"] <= worst * (1 + 1e-12) + 1e-300, (a, b)


def test_higher_order_wins_at_small_errors_on_the_vehicle(out):
    """gSRK1.5 (q = 2) reaches smaller errors than gEM at every common step (measured ≥ 10× at
    2^-9), and its errors fall with the step."""
    methods = read_json(out, "auv_work_precision.json")["methods"]
    g15, gem = methods["gSRK1.5 (q = 2)"], methods["gEM"]
    assert all(a < b for a, b in zip(g15["errors"], gem["errors"]))
    assert all(a > b for a, b in zip(g15["errors"], g15["errors"][1:]))


def test_weak_table_and_projection(out):
    study = read_json(out, "weak_work_precision.json")
    n = study["n_paths"]
    for label, res in study["methods"].items():
        assert len(res["levels"]) == len(study["levels"]), label
        for b, sigma, need, run_s, sec in zip(res["errors"], res["sigma"], res["paths_needed"],
                                               res["run_seconds"], res["seconds"]):
            assert b > 0 and sigma > 0, label
            assert need == math.ceil((1.96 * sigma / b) ** 2), label   # the accuracy 2b: bias + half-width b
            assert sec == pytest.approx(run_s * need / n, rel=1e-12), label
    # the timed runs lie inside the study: each method's first call, then per level its rounds,
    # at least half of which took the median run_seconds or longer
    half = math.ceil(study["rounds"] / 2)
    timed = sum(res["first_call_s"] + half * sum(res["run_seconds"]) for res in study["methods"].values())
    assert 0 < timed <= study["wall_time_s"], (timed, study["wall_time_s"])
    for row in study["cheapest"]:
        # the weak budget, written again: bias <= ε/2, priced at N = ⌈(2 · 1.96 σ / ε)²⌉ paths
        eps, best = row["eps"], None
        for label, res in study["methods"].items():
            for level, b, sigma, run_s in zip(res["levels"], res["errors"], res["sigma"], res["run_seconds"]):
                sec = run_s * math.ceil((2 * 1.96 * sigma / eps) ** 2) / n
                if b <= eps / 2 and (best is None or sec < best[2]):
                    best = (label, level, sec, b)
        got = None if row["label"] is None else (row["label"], row["level"], row["seconds"], row["error"])
        assert (got is None) == (best is None), (row, best)
        if got is not None:
            assert got[:2] == best[:2] and got[2] == pytest.approx(best[2], rel=1e-12) and got[3] == best[3], (row, best)
    # gEM has weak order 1: halving Δ halves its exact bias (measured 0.49-0.50 at Δ ≤ 1/4)
    gem = study["methods"]["gEM"]["errors"]
    assert all(0.4 < b / a < 0.6 for a, b in zip(gem[2:], gem[3:]))


def test_claims_are_recorded(out, run_notebook):
    claims = read_json(out, "claims.json")
    assert claims["chapter"] == NAME
    rows = claims["claims"]
    agreements = [r for r in rows if r["rule"] == "bound"]
    assert len(agreements) == 6
    assert all(r["verdict"] == "holds" and r["measured"] <= 1e-12 for r in agreements)
    orders = [r for r in rows if r["rule"] == "tableau"]
    assert len(orders) == 8
    for r in orders:
        assert r["lo"] <= r["measured"] <= r["hi"], r
    check_cost_record(read_json(out, "cost.json"), run_notebook.seconds[NAME])
