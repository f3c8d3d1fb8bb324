"""The benchmark (``python -m srkmk.bench``): its numpy baselines solve the same equation with the
same scheme as srkmk, the fair baseline evaluates each field once per distinct stage point, and
a tiny run writes a cost record whose numbers are the ones it printed, its ratios taken round by
round from its own rates. No speed is asserted here."""
import json

import numpy as np
import pytest

import srkmk as sk
from srkmk.bench import baselines, costs
from srkmk.bench.__main__ import main


@pytest.mark.parametrize("scheme", ["EM", "SRI2", "SRIW1"])
def test_numpy_baseline_is_the_same_scheme(scheme):
    n_paths, n_steps = 5, 2**7
    path = sk.BrownianPaths(n_paths, 1, 1.0, n_steps, seed=4)
    inc = path.increments()
    ours = baselines.paths_first_auv(scheme, n_paths, n_steps, increments=(inc.dW[:, :, 0].T, inc.I10[:, :, 0].T))
    (theirs,) = sk.simulate(sk.auv_sde(), sk.auv_initial_value(), [(sk.Solver(scheme, form="ambient"), n_steps)], path)
    # same formulas in a different order of operations, over 128 steps of the AUV
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-11)
    assert np.abs(theirs - sk.auv_initial_value()).max() > 0.1


def _auv_data(n_paths=6, n_steps=2**7):
    return baselines.component_major(sk.BrownianPaths(n_paths, 1, 1.0, n_steps, seed=8).increments())


def test_sriw1_written_out_is_the_tableau_driven_baseline():
    data, (drift, diffusion) = _auv_data(), baselines.auv_fields()
    y0 = sk.auv_initial_value()
    by_hand = baselines.sriw1_written_out(drift, diffusion, y0, data["h"], data["dW"], data["I10"])
    from_tableau = baselines.sri_scalar_noise("SRIW1", drift, diffusion, y0, data["h"], data["dW"], data["I10"])
    np.testing.assert_allclose(by_hand, from_tableau, rtol=0, atol=1e-12)
    assert np.abs(by_hand - y0[:, None]).max() > 0.1


@pytest.mark.parametrize("scheme, drifts, diffusions", [("EM", 1, 1), ("SRI2", 2, 3), ("SRIW1", 2, 4)])
def test_the_baseline_evaluates_each_stage_point_once(scheme, drifts, diffusions):
    # SRIW1's H0_3 is X, as H0_1 is: a(X) is evaluated once a step, not twice
    data, (drift, diffusion) = _auv_data(n_steps=2**4), baselines.auv_fields()
    calls = {"a": 0, "b": 0}

    def counted(key, field):
        def call(x):
            calls[key] += 1
            return field(x)
        return call
    baselines.sri_scalar_noise(scheme, counted("a", drift), counted("b", diffusion), sk.auv_initial_value(),
                               data["h"], data["dW"], data["I10"])
    assert calls == {"a": drifts * 2**4, "b": diffusions * 2**4}


@pytest.mark.cold
def test_a_tiny_run_records_what_it_printed(tmp_path, capsys):
    path = tmp_path / "costs.json"
    found = main(["--quick", "--paths", "64", "--level", "6", "--json", str(path)])
    out = capsys.readouterr().out
    data = json.loads(path.read_text())
    by_name = {q["name"]: q for q in data["quantities"]}
    assert list(by_name) == list(costs.MEASURED)
    for name, q in by_name.items():
        values = np.array(q["values"])
        once = name in ("import", "first solve, cold", "first solve, warm") or name.startswith("own ")
        assert q["n"] == len(values) == (1 if once else 2)
        assert q["min"] == values.min() <= q["median"] == np.median(values) <= q["max"] == values.max(), name
        assert q["unit"] == costs.MEASURED[name][1]
        assert found[name].values == tuple(q["values"])
    # the ratio is gSRK1.5's rate over numpy's, round by round (the same rounds), not of best runs
    ours, numpy = np.array(by_name["gSRK1.5"]["values"]), np.array(by_name["numpy SRIW1"]["values"])
    np.testing.assert_allclose(by_name["gSRK1.5 / numpy SRIW1"]["values"], ours / numpy, rtol=1e-12)
    ratio = by_name["gSRK1.5 / numpy SRIW1"]
    assert ratio["min"] <= np.median(ours) / np.median(numpy) <= ratio["max"]
    # the printed lines are the recorded numbers
    assert f"gSRK1.5  srkmk {found['gSRK1.5'].text()}" in out
    assert f"ratio {found['gSRK1.5 / numpy SRIW1'].text()}" in out
    assert f"cold {found['first solve, cold'].text(1)} s" in out
    # a cold first solve compiles; the warm one reads the cache the cold one filled
    assert by_name["first solve, cold"]["median"] > by_name["first solve, warm"]["median"]
    # a user's row functions: compiled in the first process, loaded in the next, then fast
    rows = {key: by_name[f"own rows, {key}"]["median"] for key in ("cold", "cached", "later")}
    assert rows["cold"] > rows["cached"] > rows["later"], rows
    assert data["machine"]["cores"] >= 1 and len(data["machine"]["load_before"]) == 3
    assert data["command"] == "python -m srkmk.bench --quick --paths 64 --level 6 --json " + str(path)
    table = costs.render(data)
    assert table.count("\n| ") == len(costs.MEASURED) + 1  # the header and one row per quantity
