"""The fair numpy baselines and the work–precision measurement (srkmk.bench.baselines, srkmk.book.workprecision).

* The baselines are Rößler's SRI schemes in plain numpy, component-major. They are the same
  schemes as srkmk's ``form="ambient"`` on the same ambient coefficients, so on the same paths
  they must agree to rounding: measured ≤ 7e-15 relative (AUV: EM, SRI2, SRIW1; S², m = 3: EM,
  SRI2 with Mrongowius–Rößler areas). The bound is 1e-12.
* The selection of the cheapest scheme is checked on synthetic data whose answer is known.
* Bad input gives a ValueError (TypeError for a wrong type) naming the argument.
"""
from __future__ import annotations

import json
import time
from types import SimpleNamespace

import numpy as np
import pytest

import srkmk as sk
from srkmk.bench import baselines
from srkmk.book import workprecision as wp
from srkmk.book.workprecision import REFERENCE_MARGIN, Method, numpy_path, so3_weak_problem

AUV_SCHEMES = ("EM", "SRI2", "SRIW1")
SPHERE_SCHEMES = ("EM", "SRI2")


def _relative(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("scheme", AUV_SCHEMES)
def test_auv_baseline_equals_srkmk_ambient_on_shared_paths(scheme):
    """On a grid 4 times coarser than the path's (increments aggregated by Chen's relation)."""
    sde, y0 = sk.auv_sde(), sk.auv_initial_value()
    paths = sk.BrownianPaths(37, 1, 1.0, 2**9, seed=11)
    ours = sk.simulate(sde, y0, [(sk.Solver(scheme, form="ambient"), 2**7)], paths)[0]
    data = baselines.component_major(paths.increments(factor=4))
    drift, diffusion = baselines.auv_fields()
    theirs = baselines.sri_scalar_noise(scheme, drift, diffusion, y0, data["h"], data["dW"], data["I10"])
    assert theirs.shape == (6, 37)
    assert _relative(theirs.T, ours) <= 1e-12


@pytest.mark.parametrize("scheme", SPHERE_SCHEMES)
def test_sphere_baseline_equals_srkmk_ambient_on_shared_paths(scheme):
    sde, x0 = sk.models.sphere_sde(1.0, 0.8), np.array([0.0, 0.0, 1.0])
    paths = sk.BrownianPaths(29, 3, 1.0, 2**8, seed=12)
    ours = sk.simulate(sde, x0, [(sk.Solver(scheme, form="ambient"), 2**6)], paths)[0]
    data = baselines.component_major(paths.increments(factor=4))
    drift, column = baselines.sphere_fields(1.0, 0.8)
    theirs = baselines.sri_general_noise(scheme, drift, column, x0, data["h"], data["dW"], data["I"])
    assert _relative(theirs.T, ours) <= 1e-12
    # the ambient scheme leaves S² (so the |x|² in the drift matters), the test is not vacuous
    assert np.abs(np.linalg.norm(theirs, axis=0) - 1).max() > 1e-6


def test_baseline_fields_are_the_sdes_ambient_coefficients():
    """Off the manifold too: the drift F_0 + ½ F_1'F_1 and the diffusion, against srkmk's own."""
    rng = np.random.default_rng(0)
    y = rng.standard_normal((5, 6))
    drift, diffusion = baselines.auv_fields()
    sde = sk.auv_sde()
    assert np.allclose(drift(y.T.copy()).T, sde.ambient_drift(y), rtol=1e-12, atol=1e-12)
    assert np.allclose(diffusion(y.T.copy()).T, sde.ambient_diffusion(y)[..., 0], rtol=1e-12, atol=1e-14)
    x = rng.standard_normal((5, 3))
    drift3, column3 = baselines.sphere_fields(0.7, 1.3, (1.0, 2.0, 2.0))
    sph = sk.models.sphere_sde(0.7, 1.3, (1.0, 2.0, 2.0))
    assert np.allclose(drift3(x.T.copy()).T, sph.ambient_drift(x), rtol=1e-10, atol=1e-12)
    for k in range(3):
        assert np.allclose(column3(k, x.T.copy()).T, sph.ambient_column(k, x), rtol=1e-12, atol=1e-14)


def test_numpy_path_gives_the_compiled_numbers():
    sde, y0 = sk.auv_sde(), sk.auv_initial_value()
    plain = numpy_path(sde)
    assert plain.compiled is None and sde.compiled is not None
    paths = sk.BrownianPaths(9, 1, 1.0, 2**6, seed=1)
    a = sk.simulate(sde, y0, [(sk.Solver("SRIW1"), 2**6)], paths)[0]
    b = sk.simulate(plain, y0, [(sk.Solver("SRIW1"), 2**6)], paths)[0]
    assert _relative(b, a) <= 1e-12


def test_ambient_quadrature_matches_monte_carlo_of_srkmk_ambient():
    """The weak study's bias of the ambient SRK1.5 (quadrature of srkmk's ambient step) against a
    Monte Carlo mean of srkmk's compiled ambient solver: within 4 standard errors."""
    sde, y0, _ = so3_weak_problem(1.0)
    quad = sk.quadrature_mean(sde, sk.Solver("SRIW1", form="ambient"), y0, 1.0, 4)
    paths = sk.BrownianPaths(40_000, 1, 1.0, 4, seed=5)
    (stats,) = sk.expectation(sde, y0, [(sk.Solver("SRIW1", form="ambient"), 4)], paths, lambda y: y)
    se = np.sqrt(stats.variance / stats.count)
    assert np.all(np.abs(stats.mean - quad) <= 4 * se + 1e-12)


def _result(levels, errors, seconds):
    return SimpleNamespace(levels=levels, dt=[2.0**-lv for lv in levels], errors=errors, seconds=seconds)


def test_cheapest_schemes_on_synthetic_data():
    methods = {
        "slow and accurate": _result([1, 2, 3], [1e-2, 1e-3, 1e-4], [1.0, 2.0, 4.0]),
        "fast and rough": _result([1, 2, 3], [0.5, 5e-2, 5e-3], [0.1, 0.2, 0.4]),
        "blew up": _result([1, 2, 3], [None, 2e-3, 2e-4], [None, 1.5, 3.0]),
    }
    rows = wp.cheapest_schemes(methods, [1e-1, 1e-2, 1e-3, 1e-4, 1e-5],
                               resolved=[True, True, True, True, False])
    by_eps = {row["eps"]: row for row in rows}
    assert by_eps[1e-1]["label"] == "fast and rough" and by_eps[1e-1]["level"] == 2
    assert by_eps[1e-1]["runner_up"] == "slow and accurate" and by_eps[1e-1]["runner_up_seconds"] == 1.0
    assert by_eps[1e-2]["label"] == "fast and rough" and by_eps[1e-2]["seconds"] == 0.4
    # the error must be at most ε: 2e-3 (1.5 s) does not reach 1e-3, 1e-3 (2 s) does
    assert by_eps[1e-3]["label"] == "slow and accurate" and by_eps[1e-3]["level"] == 2
    assert by_eps[1e-3]["runner_up"] == "blew up" and by_eps[1e-3]["runner_up_seconds"] == 3.0
    assert by_eps[1e-4]["label"] == "slow and accurate" and by_eps[1e-4]["error"] == 1e-4
    assert by_eps[1e-4]["runner_up"] is None                     # 2e-4 does not reach 1e-4
    assert by_eps[1e-5]["resolved"] is False and by_eps[1e-5]["label"] is None
    # a target no point reaches
    (row,) = wp.cheapest_schemes(methods, [1e-6])
    assert row["resolved"] and row["label"] is None


def test_cheapest_schemes_takes_the_cheaper_point_not_the_finer_one():
    """Noisy timings can make a finer step faster; the rule takes the cheaper measured point."""
    methods = {"a": _result([1, 2], [1e-3, 1e-4], [0.5, 0.3])}
    (row,) = wp.cheapest_schemes(methods, [1e-2])
    assert row["level"] == 2 and row["seconds"] == 0.3


def test_a_small_study_is_consistent_and_serialisable():
    problem = wp.auv_problem()
    methods = [Method("gSRK1.5", sk.Solver("SRIW1")),
               Method("SRIW1, numpy baseline", sk.Solver("SRIW1", form="ambient"), "baseline", min_level=4)]
    start = time.perf_counter()
    study = wp.strong_work_precision(problem, methods, [3, 4, 5], sk.Solver("SRIW1", q=None), 7, 6,
                                     targets=[1.0, 1e-1, 1e-9], rounds=2, seed=4)
    elapsed = time.perf_counter() - start
    text = json.dumps(study.to_dict(), allow_nan=False)
    back = json.loads(text)
    base = back["methods"]["SRIW1, numpy baseline"]
    assert base["levels"] == [4, 5] and len(base["seconds_rounds"][0]) == 2
    g = back["methods"]["gSRK1.5"]
    assert g["levels"] == [3, 4, 5] and g["seconds"] == [float(np.median(r)) for r in g["seconds_rounds"]]
    # the timed runs (each method's first call, then every round at every level) follow one
    # another inside the study, which lies inside the call
    timed = sum(m["first_call_s"] + sum(map(sum, m["seconds_rounds"])) for m in back["methods"].values())
    assert 0 < timed <= back["wall_time_s"] <= elapsed, (timed, back["wall_time_s"], elapsed)
    assert all(len(pe) == 6 for pe in g["path_errors"])
    assert np.allclose(g["errors"], [np.mean(pe) for pe in g["path_errors"]], rtol=1e-14)
    est = back["reference"]["error_estimate"]
    assert [row["resolved"] for row in back["cheapest"]] == [est <= REFERENCE_MARGIN * e for e in (1.0, 1e-1, 1e-9)]
    assert back["cheapest"][2]["label"] is None
    assert "not resolved" in study.table()
    assert "AMD" in study.setting() or study.machine["cpu"] in study.setting()


def test_a_scheme_that_blows_up_is_recorded_not_fatal():
    """Ambient SRK1 on the vehicle blows up at coarse steps on some paths (at Δ = 2^-4 on the
    timing paths of seed 5, measured); blown-up levels get no error or no time, the others are kept."""
    problem = wp.auv_problem()
    methods = [Method("SRK1 (ambient)", sk.Solver("SRI2", form="ambient")), Method("gEM", sk.Solver("EM"))]
    study = wp.strong_work_precision(problem, methods, [3, 4, 5], sk.Solver("SRIW1", q=None), 7, 50,
                                     targets=[1.0], rounds=1, seed=4)
    res = study.methods["SRK1 (ambient)"]
    lost = [e is None or t is None for e, t in zip(res.errors, res.seconds)]
    assert any(lost) and not lost[-1], (res.errors, res.seconds)
    assert all(t is not None for t in study.methods["gEM"].seconds)
    json.dumps(study.to_dict(), allow_nan=False)


def test_bad_input_names_the_argument():
    problem = wp.auv_problem()
    ok = [Method("gEM", sk.Solver("EM"))]
    ref = sk.Solver("SRIW1", q=None)
    with pytest.raises(ValueError, match="`path`"):
        Method("x", sk.Solver("EM"), path="gpu")
    with pytest.raises(ValueError, match="`solver` of a baseline"):
        Method("x", sk.Solver("EM"), path="baseline")
    with pytest.raises(ValueError, match="`label`"):
        Method("", sk.Solver("EM"))
    with pytest.raises(ValueError, match="`min_level`"):
        Method("x", sk.Solver("EM"), min_level=-1)
    with pytest.raises(TypeError, match="`solver`"):
        Method("x", "EM")
    with pytest.raises(ValueError, match="`ref_level`"):
        wp.strong_work_precision(problem, ok, [3, 4], ref, 4, 4)
    with pytest.raises(ValueError, match="`levels`"):
        wp.strong_work_precision(problem, ok, [3], ref, 6, 4)
    with pytest.raises(ValueError, match="`methods`"):
        wp.strong_work_precision(problem, ok + ok, [3, 4], ref, 6, 4)
    with pytest.raises(ValueError, match="`methods`"):
        wp.strong_work_precision(problem, [Method("gEM", sk.Solver("EM"), max_level=2)], [3, 4], ref, 6, 4)
    with pytest.raises(ValueError, match="`targets`"):
        wp.strong_work_precision(problem, ok, [3, 4], ref, 6, 4, targets=[0.1, -1.0])
    with pytest.raises(ValueError, match="`n_paths`"):
        wp.strong_work_precision(problem, ok, [3, 4], ref, 6, 0)
    with pytest.raises(ValueError, match="`rounds`"):
        wp.strong_work_precision(problem, ok, [3, 4], ref, 6, 4, rounds=0)
    with pytest.raises(ValueError, match="`seed`"):
        wp.strong_work_precision(problem, ok, [3, 4], ref, 6, 4, seed=-1)
    with pytest.raises(TypeError, match="`problem`"):
        wp.strong_work_precision(sk.auv_sde(), ok, [3, 4], ref, 6, 4)
    with pytest.raises(ValueError, match="`targets`"):
        wp.cheapest_schemes({"a": _result([1], [0.1], [1.0])}, [])
    with pytest.raises(ValueError, match="`resolved`"):
        wp.cheapest_schemes({"a": _result([1], [0.1], [1.0])}, [0.1], resolved=[True, False])
    with pytest.raises(ValueError, match=r"`methods\['a'\]`"):
        wp.cheapest_schemes({"a": _result([1, 2], [0.1], [1.0])}, [0.1])
    with pytest.raises(ValueError, match="`n_paths`"):
        wp.weak_work_precision([0, 1], 0)
    with pytest.raises(ValueError, match="`levels`"):
        wp.weak_work_precision([0, 0], 10)


def test_baseline_bad_input_names_the_argument():
    drift, diffusion = baselines.auv_fields()
    y0 = sk.auv_initial_value()
    dW = np.zeros((4, 3))
    with pytest.raises(ValueError, match="`I10`"):
        baselines.sri_scalar_noise("SRIW1", drift, diffusion, y0, 0.1, dW)
    with pytest.raises(ValueError, match="`dW`"):
        baselines.sri_scalar_noise("EM", drift, diffusion, y0, 0.1, np.zeros(4))
    with pytest.raises(ValueError, match="`x0`"):
        baselines.sri_scalar_noise("EM", drift, diffusion, np.zeros((6, 2)), 0.1, dW)
    with pytest.raises(ValueError, match="`h`"):
        baselines.sri_scalar_noise("EM", drift, diffusion, y0, 0.0, dW)
    d3, c3 = baselines.sphere_fields()
    with pytest.raises(ValueError, match="`I`"):
        baselines.sri_general_noise("SRI2", d3, c3, np.array([0.0, 0.0, 1.0]), 0.1, np.zeros((4, 3, 2)),
                                    np.zeros((4, 3, 2)))
    with pytest.raises(ValueError, match="`kappa`"):
        baselines.sphere_fields(kappa=-1.0)
    with pytest.raises(ValueError, match="`sigma`"):
        baselines.sphere_fields(sigma=0.0)
    with pytest.raises(ValueError, match="`axis`"):
        baselines.sphere_fields(axis=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="`params`"):
        baselines.auv_fields(sk.auv_parameters(2))
    with pytest.raises(TypeError, match="`increments`"):
        baselines.component_major(np.zeros((2, 3, 1)))
