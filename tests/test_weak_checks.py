"""The library side of chapter 7: exact weak errors by quadrature, the cost model, the scaling record."""
import math
import os
import time

import numpy as np
import pytest

import srkmk as sk
from srkmk.book import scaling
from srkmk.book import weak_checks as wc


def _so3():
    c = np.array([[0.3, 0.0, 0.5], [0.0, 0.8, 0.2]])
    sde = sk.ManifoldSDE.affine(sk.left_multiplication(sk.so3), np.zeros((2, 3, 9)), c)
    F0, F1 = sk.so3.hat(c[0]), sk.so3.hat(c[1])
    return sde, F0 + 0.5 * F1 @ F1


def test_quadrature_weak_error_of_gem_is_first_order():
    sde, A = _so3()
    n = np.array([8, 16, 32, 64])
    errors = [wc.quadrature_weak_error(sde, sk.Solver("EM"), np.eye(3), A, 1.0, k) for k in n]
    assert sk.fit_order(1.0 / n, errors) == pytest.approx(1.0, abs=0.05)


def test_quadrature_weak_error_checks_the_generator_shape():
    sde, _ = _so3()
    with pytest.raises(ValueError, match="`generator`"):
        wc.quadrature_weak_error(sde, sk.Solver("EM"), np.eye(3), np.eye(2), 1.0, 4)


@pytest.mark.parametrize("n", [1, 4, 32])
def test_gbm_weak_error_of_euler_is_the_closed_form(n):
    """EM: E R = 1 + a h, so E X_N = (1 + a T/N)^N exactly."""
    a = 1.0
    expected = abs((1 + a / n) ** n - math.exp(a))
    assert wc.gbm_weak_error(1.0, n, 1, scheme="EM") == pytest.approx(expected, rel=1e-12)


def test_gbm_weak_error_of_sriw1_is_second_order_for_the_mean():
    n = np.array([16, 32, 64, 128])
    errors = [wc.gbm_weak_error(1.0, k, 1) for k in n]
    assert sk.fit_order(1.0 / n, errors) == pytest.approx(2.0, abs=0.05)


def test_arctan_one_step_error_of_euler_is_second_order():
    h = 2.0 ** -np.arange(4, 9)
    errors = [wc.arctan_one_step_errors(x, scheme="EM") for x in h]
    assert set(errors[0]) == set(wc.SCALAR_FUNCTIONALS)
    assert sk.fit_order(h, [e["x"] for e in errors]) == pytest.approx(2.0, abs=0.1)


def test_above_floor_stops_at_the_first_error_below_the_floor():
    h = 2.0 ** -np.arange(5)
    err = np.array([1e-6, 1e-8, 1e-10, 1e-13, 1e-11])
    kept_h, kept_err, slopes = wc.above_floor(h, err)
    assert kept_h.tolist() == h[:3].tolist() and kept_err.tolist() == err[:3].tolist()
    np.testing.assert_allclose(slopes, [np.log2(100)] * 2)


def _study(C=0.2, p=1.5):
    dt = [0.5, 0.25, 0.125]
    res = sk.WeakConvergence("s", dt, [C * d**p for d in dt], [0.0] * 3, [True] * 3, p, [p - 0.1, p + 0.1], 2.0)
    return sk.WeakStudy({"s": res}, "exact", 0, None, 1.0, [1, 2, 3])


def test_cost_plan_splits_the_accuracy_between_bias_and_noise():
    (eps, label, steps, N, seconds), = wc.cost_plan(_study(), {"s": {"sigma_phi": 0.5,
                                                                      "seconds_per_path_step": 1e-6}}, [1e-2], 1.0)
    assert steps == math.ceil(1.0 / (1e-2 / (2 * 0.2)) ** (1 / 1.5))
    assert N == math.ceil((2 * 1.96 * 0.5 / 1e-2) ** 2)
    assert seconds == pytest.approx(N * steps * 1e-6)
    plan = [(1e-2, "a", 10, 100, 5.0), (1e-2, "b", 10, 100, 3.0)]
    assert wc.cheapest(plan, 1e-2)[1] == "b" and wc.cheapest(plan, 1e-3) is None
    assert "b **(cheapest)**" in wc.cost_table(plan)


def test_cost_plan_names_a_missing_cost():
    with pytest.raises(ValueError, match="`cost`"):
        wc.cost_plan(_study(), {}, [1e-2], 1.0)


def test_paths_for_accuracy_is_the_budget_of_half_of_eps():
    assert wc.paths_for_accuracy(0.5, 1e-2) == math.ceil((2 * 1.96 * 0.5 / 1e-2) ** 2)
    n = wc.paths_for_accuracy(0.3, 1e-3)
    assert 1.96 * 0.3 / np.sqrt(n) <= 0.5e-3 < 1.96 * 0.3 / np.sqrt(n - 1)
    with pytest.raises(ValueError, match="`eps`"):
        wc.paths_for_accuracy(0.3, 0.0)


def test_monte_carlo_vs_exact_counts_half_widths():
    dt = [0.5, 0.25]
    res = sk.WeakConvergence("s", dt, [0.1, 0.05], [0.02, 0.02], [True, True], None, None, 1.0)
    study = sk.WeakStudy({"s": res}, "exact", 100, 0, 1.0, [1, 2])
    cmp = wc.monte_carlo_vs_exact(study, {"s": [0.09, 0.06]})
    np.testing.assert_allclose(cmp["s"]["deviation_in_half_widths"], [0.5, 0.5])
    assert "$\\Delta$" in wc.comparison_table(study, cmp, ["s"])


RUNS = {"in-process": {"workers": "2 threads", "wall_s": 4.0, "cpu_s": 3.0, "load": [0.5, 0.6]},
        "dask, 1 worker": {"workers": 1, "wall_s": 10.0, "cpu_s": 9.0, "load": [0.5, 0.7]},
        "dask, 2 workers": {"workers": 2, "wall_s": 6.0, "cpu_s": 10.0, "load": [3.5, 4.0]}}


def test_scaling_summary_and_caveat():
    summary = scaling.scaling_summary(RUNS, 2)
    assert summary["speedup"] == pytest.approx(10 / 6)
    assert summary["efficiency"] == pytest.approx(10 / 12)
    assert summary["cpu_ratio"] == pytest.approx(10 / 9)
    assert summary["core_share"] == pytest.approx(10 / 12)
    assert summary["load_max"] == 4.0
    loaded = scaling.scaling_caveat({**summary, "cores": 2})
    assert "2 cores" in loaded and "4.0" in loaded and "says little" in loaded
    assert "says little" in scaling.scaling_caveat({**summary, "cores": 2, "load_max": 1.5})
    assert "unknown" in scaling.scaling_caveat({**summary, "load_max": None})
    quiet = scaling.scaling_caveat({**summary, "cores": 16, "load_max": 1.0})
    assert "the library's" in quiet
    assert "| dask, 2 workers | 2 | 6.0 s | 10.0 s | 3.5 → 4.0 | 1.67 |" in scaling.scaling_table(RUNS)


def test_projection():
    p = scaling.projection(cpu_seconds=36.0, n_paths=1000, steps_per_path=12, paths=10**6)
    assert p["core_seconds_per_path"] == pytest.approx(0.036)
    assert p["core_seconds_per_path_step"] == pytest.approx(0.003)
    assert p["core_hours"] == pytest.approx(10.0) and p["workers_for_one_hour"] == 10


def test_meter_records_cpu_and_load():
    outer = time.process_time()
    with scaling.meter() as used:
        inner = time.process_time()
        while time.process_time() - inner < 0.05:  # 50 ms of this process's CPU
            sum(i * i for i in range(1000))
        time.sleep(0.1)  # and wall time that is not CPU time: a wall clock would count it
    outer = time.process_time() - outer
    assert 0.05 <= used["cpu_s"] <= outer, (used, outer)
    # the 1-minute load average before and after (it moves by a few hundredths in 50 ms)
    assert used["load"] == pytest.approx([os.getloadavg()[0]] * 2, abs=1.0), used


def test_functionals():
    y = np.arange(12.0).reshape(4, 3)
    assert sk.weak.identity(y) is y
    np.testing.assert_array_equal(sk.weak.Component(1, power=2)(y), y[:, 1:2] ** 2)
