"""Monte Carlo at scale: executors, a real dask LocalCluster, exact statistics, faults, and
the weak-convergence study.

The cluster is started by the tests (2 worker processes, 1 thread each) and shut down at
the end; nothing is mocked.
"""
from __future__ import annotations

import os
import signal
import threading
import time
import uuid
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from fractions import Fraction

import numpy as np
import pytest
from scipy.linalg import expm

import srkmk as sk
from srkmk.weak import quadrature_mean


# --- exact statistics ------------------------------------------------------------------------------

def test_statistics_mean_and_variance_are_exact():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((1001, 3)) * np.array([1e-8, 1.0, 1e8]) + np.array([1.0, -3.0, 1e9])
    s = sk.Statistics.of(x)
    for j in range(3):
        exact = [Fraction(v) for v in x[:, j]]
        mean = sum(exact) / len(exact)
        assert s.mean[j] == float(mean)
        assert s.variance[j] == float(sum((v - mean) ** 2 for v in exact) / (len(exact) - 1))


def test_statistics_merge_in_any_order_is_bit_identical():
    x = np.random.default_rng(1).standard_normal((500, 2, 2))
    whole = sk.Statistics.of(x)
    parts = [sk.Statistics.of(x[i:i + 37]) for i in range(0, 500, 37)]
    rng = np.random.default_rng(2)
    for _ in range(5):
        order = rng.permutation(len(parts))
        merged = parts[order[0]]
        for k in order[1:]:
            merged = merged + parts[k]
        assert merged == whole
        assert np.array_equal(merged.mean, whole.mean) and np.array_equal(merged.variance, whole.variance)
    # whereas floating-point sums in another order differ
    naive = sum(x[i:i + 37].sum(axis=0) for i in range(0, 500, 37)) / 500
    assert np.abs(naive - x.mean(axis=0)).max() <= 1e-15


def test_statistics_reject_bad_values():
    with pytest.raises(ValueError, match="`values`"):
        sk.Statistics.of(np.array([1.0, np.nan]))
    with pytest.raises(ValueError, match="same shape"):
        sk.Statistics.of(np.ones((3, 2))) + sk.Statistics.of(np.ones((3, 3)))


# --- executors and a dask cluster ------------------------------------------------------------------

@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    with Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture(scope="module")
def problem():
    sde, y0 = sk.auv_sde(), sk.auv_initial_value()
    path = sk.BrownianPaths(1200, 1, 1.0, 2**6, seed=11)
    runs = [(sk.Solver("SRIW1"), 2**6), (sk.Solver("EM"), 2**4)]
    return sde, y0, runs, path, sk.simulate(sde, y0, runs, path, workers=1)


def _same(a, b):
    # bit-identical; on failure, the message says by how much and where
    for run, (x, y) in enumerate(zip(a, b)):
        if not np.array_equal(x, y):
            rows = np.flatnonzero((x != y).reshape(len(x), -1).any(axis=1))
            raise AssertionError(f"run {run}: max |difference| {np.abs(x - y).max():.3e} on paths {rows[:10]}")
    return True


@pytest.mark.parametrize("chunk", [500, 173])
def test_executors_are_bit_identical_to_serial(problem, client, chunk):
    sde, y0, runs, path, serial = problem
    with ThreadPoolExecutor(2) as pool:
        assert _same(sk.simulate(sde, y0, runs, path, executor=pool, chunk_paths=chunk), serial)
    with ProcessPoolExecutor(2) as pool:
        assert _same(sk.simulate(sde, y0, runs, path, executor=pool, chunk_paths=chunk), serial)
    assert _same(sk.simulate(sde, y0, runs, path, executor=client, chunk_paths=chunk), serial)


def test_the_matrix_lane_kernel_on_dask_is_bit_identical_to_serial(client):
    # chapter 4's isospectral flow through the kernels of srkmk._lanes_matrix, re-planned on the workers
    son, C, D = sk.so(4), np.diag([1.0, 0.5, -0.5, -1.0]), np.diag([0.0, 1.0, 0.0, -1.0])
    basis = np.eye(16).reshape(16, 4, 4)
    L = np.stack([0.5 * son.vee(C @ basis - basis @ C).T, 0.6 * son.vee(basis @ D - D @ basis).T])
    sde, Y0 = sk.ManifoldSDE.affine(sk.isospectral(4), L), np.eye(4) + 0.3 * np.ones((4, 4))
    path = sk.BrownianPaths(300, 1, 1.0, 2**5, seed=11)
    runs = [(sk.Solver("SRIW1"), 2**5), (sk.Solver("SRI2", form="ambient"), 2**4)]
    assert sk.Solver("SRIW1").compiled_for(sde)
    assert _same(sk.simulate(sde, Y0, runs, path, executor=client, chunk_paths=77),
                 sk.simulate(sde, Y0, runs, path, workers=1))


@pytest.mark.parametrize("workers", [1, 2])
def test_dask_expectation_equals_the_exact_mean_of_the_final_states(problem, client, workers):
    sde, y0, runs, path, serial = problem
    stats = sk.expectation(sde, y0, runs, path, lambda y: y * y, executor=client, chunk_paths=97 * workers)
    local = sk.expectation(sde, y0, runs, path, lambda y: y * y, workers=workers, chunk_paths=300)
    for s, t, y in zip(stats, local, serial):
        assert s == t
        exact = [float(sum(Fraction(v) for v in (y * y)[:, j]) / len(y)) for j in range(6)]
        assert np.array_equal(s.mean, np.array(exact))
        assert s.count == 1200 and s.half_width().shape == (6,)


def test_a_killed_worker_is_retried_and_the_result_is_unchanged(client):
    from distributed import Event, Queue, get_worker

    base, token = sk.auv_sde(), uuid.uuid4().hex
    release, entered = Event(f"release-{token}"), Queue(f"entered-{token}")
    held = {"waited": False}

    def f0(y):  # on a worker, the first call sends the worker's pid and waits for `release`
        if not held["waited"]:
            try:
                get_worker()
            except ValueError:  # not on a worker: the check at the call, and the serial run
                return base.f0(y)
            Queue(f"entered-{token}").put(os.getpid())
            Event(f"release-{token}").wait(timeout=120)
            held["waited"] = True
        return base.f0(y)

    sde, y0 = sk.ManifoldSDE(base.action, f0, base.f, base.f_jvp), sk.auv_initial_value()
    path = sk.BrownianPaths(1000, 1, 1.0, 2**4, seed=12)
    runs = [(sk.Solver("SRIW1"), 2**4)]
    serial = sk.simulate(sde, y0, runs, path, workers=1)
    out = {}

    def run():
        try:
            out["r"] = sk.simulate(sde, y0, runs, path, executor=client, chunk_paths=250)
        except BaseException as error:  # raised again below, in the test's thread
            out["error"] = error

    thread = threading.Thread(target=run)
    thread.start()
    # the victim is a worker that holds a chunk of this run unfinished: the run cannot be over
    victim = entered.get(timeout=60)
    os.kill(victim, signal.SIGKILL)
    release.set()
    thread.join(timeout=300)
    assert not thread.is_alive()
    if "error" in out:
        raise out["error"]
    assert _same(out["r"], serial)
    # a new worker process takes its place, once the scheduler has noticed the death
    deadline = time.time() + 60
    while True:
        try:
            pids = set(client.run(os.getpid).values())
        except OSError:  # the scheduler still lists the dead worker (CommClosedError)
            pids = {victim}
        if (victim not in pids and len(pids) == 2) or time.time() > deadline:
            break
        time.sleep(0.2)
    assert victim not in pids and len(pids) == 2


def _failing_map(y):
    raise ZeroDivisionError("the user's map failed at a state")


def test_a_failing_user_map_raises_on_the_client_with_its_message(client):
    base = sk.auv_sde()
    calls = {"n": 0}

    def f0(y):  # passes the check at the call, fails on the workers
        calls["n"] += 1
        if calls["n"] > 1:
            _failing_map(y)
        return base.f0(y)

    sde = sk.ManifoldSDE(base.action, f0, base.f, base.f_jvp)
    with pytest.raises(ZeroDivisionError, match="the user's map failed"):
        sk.simulate(sde, sk.auv_initial_value(), [(sk.Solver("SRI2"), 8)], sk.BrownianPaths(8, 1, 1.0, 8),
                    executor=client, chunk_paths=4)


# --- weak convergence ------------------------------------------------------------------------------

F0V, F1V = np.array([0.3, 0.0, 0.5]), np.array([0.0, 0.8, 0.2])


@pytest.fixture(scope="module")
def rotation_sde():
    """SO(3), constant non-commuting f_0, f_1: E[Y(T)] = exp(T (f̂_0 + ½ f̂_1²)) Y_0."""
    sde = sk.ManifoldSDE.affine(sk.left_multiplication(sk.so3), np.zeros((2, 3, 9)), np.stack([F0V, F1V]))
    F0, F1 = sk.so3.hat(F0V), sk.so3.hat(F1V)
    return sde, expm(F0 + 0.5 * F1 @ F1)


def test_weak_order_of_gem_on_the_closed_form(rotation_sde):
    """200 000 paths, Δ = 1, 1/2, 1/4 (errors 0.041, 0.020, 0.010; half-widths ≈ 3.5e-3)."""
    sde, exact = rotation_sde
    study = sk.weak_convergence(sde, np.eye(3), 1.0, {"gEM": sk.Solver("EM")}, lambda y: y, range(0, 3),
                                200_000, exact=exact, seed=3)
    res = study.schemes["gEM"]
    assert all(res.resolved), res
    assert res.order_ci[0] <= 1.0 <= res.order_ci[1], res
    # the Monte Carlo estimates agree with the exact quadrature of each level within 2.5 half-widths
    for level, err, hw in zip(study.levels, res.errors, res.half_widths):
        quad = np.linalg.norm(quadrature_mean(sde, sk.Solver("EM"), np.eye(3), 1.0, 2**level) - exact)
        assert abs(err - quad) <= 2.5 * hw, (level, err, quad, hw)


def test_weak_study_flags_levels_hidden_by_noise(rotation_sde):
    sde, exact = rotation_sde
    study = sk.weak_convergence(sde, np.eye(3), 1.0, {"gEM": sk.Solver("EM")}, lambda y: y, range(3, 7), 2000,
                                exact=exact, seed=4)
    res = study.schemes["gEM"]
    assert not any(res.resolved) and res.order is None and res.verdict == "not resolved"


def test_quadrature_is_converged_and_checks_its_input(rotation_sde):
    sde, _ = rotation_sde
    # the outermost Gauss–Hermite nodes put |Ω| past π, where gSRK1.5's q = 2 series warns
    with pytest.warns(RuntimeWarning, match="convergence radius"):
        a = quadrature_mean(sde, sk.Solver("SRIW1"), np.eye(3), 1.0, 4, nodes=40)
    with pytest.warns(RuntimeWarning, match="convergence radius"):
        b = quadrature_mean(sde, sk.Solver("SRIW1"), np.eye(3), 1.0, 4, nodes=60)
    assert np.abs(a - b).max() <= 1e-13
    with pytest.raises(ValueError, match="constant"):
        quadrature_mean(sk.auv_sde(), sk.Solver("EM"), np.eye(3), 1.0, 4)


def test_weak_study_against_a_reference_run(rotation_sde):
    """Differences to a finer run on the same paths have a much smaller variance."""
    sde, exact = rotation_sde
    study = sk.weak_convergence(sde, np.eye(3), 1.0, {"gEM": sk.Solver("EM")}, lambda y: y, range(0, 4), 20_000,
                                reference=sk.Solver("EM"), ref_level=8, seed=5)
    res = study.schemes["gEM"]
    assert all(res.resolved) and abs(res.order - 1.0) <= 0.15, res
    with pytest.raises(ValueError, match="exactly one reference"):
        sk.weak_convergence(sde, np.eye(3), 1.0, {"gEM": sk.Solver("EM")}, lambda y: y, range(0, 4), 100,
                            exact=exact, richardson=True)
