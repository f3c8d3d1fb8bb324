"""Speed and memory: ``python -m srkmk.benchmarks [--quick] [--figure1] [--first-solve] [--work-precision] [--ensemble]``.

All rates are path-steps per second on the underwater vehicle (T = 1), best of several
repeats, measured in one process so that ratios are meaningful on a noisy machine.

* **Throughput** at 1000 paths × 2^10 steps, one worker: srkmk's gEM, gSRK1, gSRK1.5 against
  two numpy implementations of the same scheme in R⁶ with the analytic Itô drift of the AUV,
  both timed with drawing their normals, as srkmk is: the old-style one (:func:`numpy_auv`,
  paths first, normals drawn in the loop, ``hstack`` per field), kept so that the change of
  baseline is visible, and the fair one (:func:`fair_numpy_rate`, :mod:`srkmk.baselines`:
  component-major, increments drawn before the loop). The fair ratio is the one to quote.
* **Flops**: per path-step of each kernel, counted as it executes (:mod:`srkmk._flops`), and the
  GFLOP/s the kernel alone reaches next to the core's scalar and AVX2 peaks (:func:`core_peaks`).
* **Two workers**: gSRK1.5 on both cores against one: the median and spread of interleaved
  paired runs, next to the same for a trivially parallel loop (:func:`_spin`), the most two
  threads gain on these cores.
* **Linearity**: the cost per path-step at 128, 1024 and 10240 paths (whole lanes), the fixed cost
  per step (the intercept), and the cost of one path, which a partial lane pads to a whole one.
* **Several noises**: gSRK1 on S² (m = 3) with Mrongowius–Rößler areas, and the share of the
  area generation.
* **Matrix actions**: chapter 4's isospectral flow on Sym(4) and linear maps on SO(4), compiled
  (affine maps) against the same model as numpy callables, which runs the numpy step (at 2^6
  steps: rates per path-step).
* ``--figure1``: the paper-fidelity Figure 1 study (1000 paths, Δ = 2^-7 … 2^-14, reference
  gSRK1.5 with the closed-form dexp⁻¹ at 2^-16), wall time and peak memory.
* ``--first-solve``: a first solve in a fresh process with an empty compile cache.
* ``--work-precision``: the time for 200 paths to reach strong error 1e-2, 1e-3, 1e-4.
* ``--ensemble``: 10⁶ paths of gSRK1.5, 2^6 steps, on 1 and 2 workers of a dask LocalCluster.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
import tracemalloc

import numpy as np

from .. import _jit
from . import baselines, flops as _flops
from .._lanes import LANES
from ..actions import isospectral, left_multiplication
from ..brownian import BrownianPaths
from ..convergence import strong_convergence
from ..ensemble import expectation
from ..integrate import plan_task, simulate
from ..levy import i10
from ..lie import so
from ..models.auv import AUVParameters, auv_initial_value, auv_sde
from ..sde import ManifoldSDE
from ..solver import Solver
from ..book.workprecision import auv_problem, strong_work_precision, work_precision_methods
from ..models.sphere import sphere_sde

SRKMK = {"gEM": Solver("EM"), "gSRK1": Solver("SRI2"), "gSRK1.5": Solver("SRIW1")}
BASELINE = {"gEM": "EM", "gSRK1": "SRI2", "gSRK1.5": "SRIW1"}
FIGURE1 = {"levels": list(range(7, 15)), "ref_level": 16, "n_paths": 1000}


# --- the numpy baseline -------------------------------------------------------------------------

def _cross(a, b):
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def numpy_auv(scheme: str, n_paths: int, n_steps: int, T: float = 1.0, seed=0, increments=None,
              params: AUVParameters | None = None) -> np.ndarray:
    """EM, SRI2 or SRIW1 for the AUV in R⁶ with its analytic Itô drift, vectorised over paths.

    ``increments`` = (ΔW, I_(1,0)), each (n_steps, n_paths), replaces the normals drawn here
    (for checking against srkmk). Returns the final states (n_paths, 6).
    """
    (a0, b0), (a1, b1) = [(s[:3], s[3:]) for s in (params or AUVParameters()).scalings]

    def field(y, a, b):  # F(y) = (π × aπ + p × bp, p × aπ)
        pi, p = y[:, :3], y[:, 3:]
        return np.hstack([_cross(pi, a * pi) + _cross(p, b * p), _cross(p, a * pi)])

    def drift(y):  # F_0 + ½ F_1' F_1
        pi, p = y[:, :3], y[:, 3:]
        F = field(y, a1, b1)
        vpi, vp = F[:, :3], F[:, 3:]
        dF = np.hstack([_cross(vpi, a1 * pi) + _cross(pi, a1 * vpi) + _cross(vp, b1 * p) + _cross(p, b1 * vp),
                        _cross(vp, a1 * pi) + _cross(p, a1 * vpi)])
        return field(y, a0, b0) + 0.5 * dF

    rng = np.random.default_rng(seed)
    h = T / n_steps
    sh = np.sqrt(h)
    y = np.tile(auv_initial_value(params), (n_paths, 1))
    for n in range(n_steps):
        if increments is None:
            dW = sh * rng.standard_normal((n_paths, 1))
            I10 = i10(h, dW, rng.standard_normal((n_paths, 1)))
        else:
            dW, I10 = increments[0][n][:, None], increments[1][n][:, None]
        a, b = drift(y), field(y, a1, b1)
        if scheme == "EM":
            y = y + h * a + dW * b
        elif scheme == "SRI2":  # Rößler (2010), SRI2, scalar noise
            bp, bm = field(y + h * a + sh * b, a1, b1), field(y + h * a - sh * b, a1, b1)
            y = y + 0.5 * h * (a + drift(y + h * a)) + dW * b + (dW * dW - h) / (4 * sh) * (bp - bm)
        else:  # Rößler (2010), SRI1W1
            I11, I111 = (dW * dW - h) / 2, (dW**3 - 3 * h * dW) / 6
            b2 = field(y + 0.25 * h * a + 0.5 * sh * b, a1, b1)
            b3 = field(y + h * a - sh * b, a1, b1)
            b4 = field(y + 0.25 * h * a + sh * (-5 * b + 3 * b2 + 0.5 * b3), a1, b1)
            a2 = drift(y + 0.75 * h * a + 1.5 * b * I10 / h)
            y = (y + h * (a + 2 * a2) / 3
                 + (-dW - I11 / sh + 2 * I10 / h - 2 * I111 / h) * b
                 + (4 * dW / 3 + 4 * I11 / (3 * sh) - 4 * I10 / (3 * h) + 5 * I111 / (3 * h)) * b2
                 + (2 * dW / 3 - I11 / (3 * sh) - 2 * I10 / (3 * h) - 2 * I111 / (3 * h)) * b3
                 + (I111 / h) * b4)
    return y


# --- measurements -------------------------------------------------------------------------------

def _best(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def srkmk_rate(sde, y0, solver, n_paths, level, workers=1, repeats=3, seed=1) -> float:
    """Path-steps per second of one srkmk run (compiled and warmed up first)."""
    runs = [(solver, 2**level)]
    simulate(sde, y0, runs, BrownianPaths(4, sde.n_noise, 1.0, 2**level, seed), workers=1)
    path = BrownianPaths(n_paths, sde.n_noise, 1.0, 2**level, seed)
    return n_paths * 2**level / _best(lambda: simulate(sde, y0, runs, path, workers=workers), repeats)


def numpy_rate(scheme, n_paths, level, repeats=3) -> float:
    numpy_auv(scheme, 8, 8)
    return n_paths * 2**level / _best(lambda: numpy_auv(scheme, n_paths, 2**level), repeats)


def fair_numpy_rate(scheme, n_paths, level, repeats=3, seed=1) -> float:
    """Path-steps per second of the fair numpy baseline (:mod:`srkmk.baselines`): component-major
    arrays, the increments drawn with numpy before the time loop (their drawing is timed too, as
    srkmk's is)."""
    drift, diffusion = baselines.auv_fields()
    y0, n, h = auv_initial_value(), 2**level, 2.0**-level

    def run(paths):
        z = np.random.default_rng(seed).standard_normal((2, n, 1, paths))
        dW = np.sqrt(h) * z[0]
        baselines.sri_scalar_noise(scheme, drift, diffusion, y0, h, dW, i10(h, dW, z[1]))

    run(8)
    return n_paths * n / _best(lambda: run(n_paths), repeats)


def core_peaks() -> tuple[float, float, float]:
    """(GHz, scalar and AVX2 peak GFLOP/s) of one core, by the model below.

    The clock is the first ``cpu MHz`` of /proc/cpuinfo (2.45 GHz if absent). Zen 3 issues to
    four floating-point pipes a cycle, two that multiply and two that add. srkmk's kernels may
    not contract a multiply and an add into an FMA (IEEE arithmetic, :mod:`srkmk._jit`), so a
    cycle retires at most 4 flops on scalars and 4 × 4 = 16 on AVX2 vectors of four doubles.
    """
    ghz = 2.45
    try:
        with open("/proc/cpuinfo") as info:
            ghz = next(float(line.split(":")[1]) for line in info if line.startswith("cpu MHz")) / 1e3
    except (OSError, StopIteration, ValueError):
        pass
    return ghz, 4 * ghz, 16 * ghz


def kernel_rate(sde, y0, solver, n_paths, level, repeats=3, seed=1) -> float:
    """Path-steps per second of the compiled step alone, on increments drawn before the timing
    (median of ``repeats``, process CPU time)."""
    path = BrownianPaths(n_paths, sde.n_noise, 1.0, 2**level, seed)
    stepper = plan_task(sde, y0, [(solver, 2**level)], path, workers=1).steppers[0]
    (grids,) = path.blocks(range(n_paths), 2**level, (1,), I10=stepper.uses_I10, areas=stepper.uses_iterated)
    y = np.array(np.broadcast_to(y0, (n_paths,) + sde.state_shape))
    stepper.advance(y[:4].copy(), BrownianPaths(4, sde.n_noise, 2.0**(1 - level), 2, seed).increments())  # compile
    times = []
    for _ in range(repeats):
        start = time.process_time()
        stepper.advance(y.copy(), grids[1])
        times.append(time.process_time() - start)
    return n_paths * 2**level / float(np.median(times))


def flops(n_paths: int, level: int, repeats: int) -> None:
    """Flops per path-step of each kernel (counted, :mod:`srkmk._flops`) and the rate they reach."""
    sde, y0 = auv_sde(), auv_initial_value()
    ghz, scalar, simd = core_peaks()
    print(f"  one core at {ghz:.2f} GHz: peak {scalar:.1f} GFLOP/s scalar, {simd:.1f} with AVX2 (4 and 16 flops a "
          "cycle: two multiply and two add pipes, no FMA)")
    kernels = dict(SRKMK, **{"gSRK1.5 closed": Solver("SRIW1", q=None), "SRK1.5 ambient": Solver("SRIW1", form="ambient")})
    for label, solver in kernels.items():
        counted = _flops.count(solver.scheme.name, solver.form, solver.q)
        rate = kernel_rate(sde, y0, solver, n_paths, level, repeats)
        gflops = counted["flops"] * rate / 1e9
        print(f"  {label:15s} {counted['flops']:7.1f} flops + {counted['sqrt']:.0f} sqrt per path-step; kernel alone "
              f"{rate / 1e6:6.2f} M path-steps/s = {gflops:5.1f} GFLOP/s ({gflops / simd:.0%} of the AVX2 peak)")


def throughput(n_paths: int, level: int, repeats: int) -> dict:
    sde, y0 = auv_sde(), auv_initial_value()
    rows = {}
    for label, solver in SRKMK.items():
        ours = srkmk_rate(sde, y0, solver, n_paths, level, repeats=repeats)
        base = numpy_rate(BASELINE[label], n_paths, level, repeats)
        fair = fair_numpy_rate(BASELINE[label], n_paths, level, repeats)
        rows[label] = (ours, base, fair)
        print(f"  {label:8s} srkmk {ours / 1e6:6.2f}   {BASELINE[label]:5s} numpy, old style {base / 1e6:5.2f} "
              f"(ratio {ours / base:5.2f}), fair {fair / 1e6:5.2f} (ratio {ours / fair:5.2f})")
    closed = srkmk_rate(sde, y0, Solver("SRIW1", q=None), n_paths, level, repeats=repeats)
    ambient = srkmk_rate(sde, y0, Solver("SRIW1", form="ambient"), n_paths, level, repeats=repeats)
    print(f"  gSRK1.5 closed-form dexp^-1 {closed / 1e6:.2f};  srkmk ambient SRIW1 {ambient / 1e6:.2f}")
    return rows


@_jit.jit
def _spin(a, rounds):
    """A loop with nothing to share and no memory traffic (a stays in L1): what two threads can
    gain on these cores at best, measured next to srkmk's two workers."""
    for _ in range(rounds):
        for i in range(a.shape[0]):
            a[i] = a[i] * 0.999999 + 1e-7
    return a[0]


def _spin_seconds(threads: int, rounds: int) -> float:
    """Wall time of ``rounds`` rounds of :func:`_spin` shared out over ``threads`` threads."""
    work = [threading.Thread(target=_spin, args=(np.ones(512), rounds // threads)) for _ in range(threads)]
    start = time.perf_counter()
    for thread in work:
        thread.start()
    for thread in work:
        thread.join()
    return time.perf_counter() - start


def two_workers(n_paths: int, level: int, repeats: int) -> None:
    """gSRK1.5 on one worker and on two, in interleaved pairs (this machine's cores are noisy),
    next to the same pairs of a trivially parallel loop (the machine's own ceiling)."""
    sde, y0 = auv_sde(), auv_initial_value()
    path = BrownianPaths(n_paths, 1, 1.0, 2**level, seed=1)
    runs = [(SRKMK["gSRK1.5"], 2**level)]
    simulate(sde, y0, runs, path, workers=2)  # compile outside the timing
    rounds = 4 * n_paths * 2**level  # about as long as the solve on one core (0.05 µs a round)
    _spin_seconds(1, 2)
    pairs, spin = [], []
    for _ in range(2 * repeats):
        pairs.append((_best(lambda: simulate(sde, y0, runs, path, workers=1), 1),
                      _best(lambda: simulate(sde, y0, runs, path, workers=2), 1)))
        if _jit.AVAILABLE:  # as Python, the loop would take hours
            spin.append(_spin_seconds(1, rounds) / _spin_seconds(2, rounds))
    pairs, spin = np.array(pairs), np.array(spin)
    speedup = pairs[:, 0] / pairs[:, 1]
    one, two = np.median(pairs, axis=0)
    steps = n_paths * 2**level
    print(f"  gSRK1.5 1 worker {steps / one / 1e6:.2f}, 2 workers {steps / two / 1e6:.2f} (medians): speed-up of "
          f"{len(pairs)} interleaved pairs median {np.median(speedup):.2f}, spread {speedup.min():.2f}-{speedup.max():.2f}")
    if spin.size:
        print(f"  a trivially parallel loop (L1 only, nothing shared), the same pairs: median {np.median(spin):.2f}, "
              f"spread {spin.min():.2f}-{spin.max():.2f}")


def linearity(level: int, repeats: int) -> None:
    sde, y0 = auv_sde(), auv_initial_value()
    sizes = (2 * LANES, 16 * LANES, 160 * LANES)  # whole lanes; the same steps for all
    rounds = 2 * repeats + 1  # at 128 paths a step takes about 20 µs: 5% noise moves an intercept by 1 µs
    # seconds per step, in rounds of the three sizes in turn: a slow spell of the machine then
    # slows one round's sizes alike, and each round gives its own fit of the fixed cost
    per_step = np.array([[n / srkmk_rate(sde, y0, SRKMK["gSRK1.5"], n, level, repeats=1) for n in sizes]
                         for _ in range(rounds)])
    for n, best in zip(sizes, per_step.min(axis=0)):
        print(f"  {n:6d} paths: {best / n * 1e9:6.0f} ns per path-step (best of {rounds})")
    small, large = sizes[0], sizes[-1]

    def intercept(times):  # µs per step at no paths, on the line through the smallest and largest size
        return (times[..., 0] - small * (times[..., -1] - times[..., 0]) / (large - small)) * 1e6
    best, rounds_fit = per_step.min(axis=0), intercept(per_step)
    ratio = best[-1] / large / (best[1] / sizes[1])
    print(f"  fixed cost per step ≈ {intercept(best):.2f} µs (intercept of {small} and {large} paths, from each "
          f"size's best of {rounds}: the machine's slow spells only add time); single rounds "
          f"{np.median(rounds_fit):.2f} median, {rounds_fit.min():.2f} to {rounds_fit.max():.2f}; "
          f"{large} vs {sizes[1]}: {ratio:.2f}x")
    # a partial lane is padded to LANES paths: 1 path costs what a lane costs
    lane = {n: 1e6 / srkmk_rate(sde, y0, SRKMK["gSRK1.5"], n, level, repeats=repeats) * n for n in (1, LANES)}
    print(f"  one path {lane[1]:.1f} µs per step, one lane of {LANES} paths {lane[LANES]:.1f} µs per step")


def several_noises(n_paths: int, level: int, repeats: int) -> None:
    sde, x0 = sphere_sde(1.0, 0.8), np.array([0.0, 0.0, 1.0])
    rate = srkmk_rate(sde, x0, Solver("SRI2"), n_paths, level, repeats=repeats)
    path = BrownianPaths(n_paths, 3, 1.0, 2**level, seed=1)

    def sample(areas):
        for _ in path.blocks(range(n_paths), 2**level, (1,), areas=areas):
            pass
    with_areas, without = _best(lambda: sample(True), repeats), _best(lambda: sample(False), repeats)
    total = n_paths * 2**level / rate
    print(f"  gSRK1 on S^2, m = 3, {path.n_terms} Fourier terms: {rate / 1e6:.2f} M path-steps/s; "
          f"areas {1e9 * (with_areas - without) / (n_paths * 2**level):.0f} ns of "
          f"{1e9 * total / (n_paths * 2**level):.0f} ns per path-step "
          f"({100 * (with_areas - without) / total:.0f}%)")
    task = plan_task(sde, x0, [(Solver("SRI2"), 2**level)], path, workers=1)
    mb = task.chunk_paths * task.block * (3 * 3 + 3 * 3) * 8 / 2**20
    print(f"  one chunk of {task.chunk_paths} paths holds about {mb:.0f} MB of increments "
          f"(chunk × block × (m² + 3m) doubles, block = {task.block} steps)")


def figure1() -> None:
    tracemalloc.start()
    start = time.perf_counter()
    strong_convergence(auv_sde(), auv_initial_value(), 1.0, SRKMK, FIGURE1["levels"], Solver("SRIW1", q=None),
                       FIGURE1["ref_level"], n_paths=FIGURE1["n_paths"], seed=2024)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(f"  Figure 1 study: {elapsed:.0f} s, peak traced memory {peak:.0f} MB")


def first_solve() -> None:
    code = ("import time; t = time.perf_counter(); import srkmk as sk; "
            "sk.solve(sk.auv_sde(), sk.auv_initial_value(), 1.0, 2.0**-10, n_paths=100); "
            "print(f'{time.perf_counter() - t:.1f}')")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    print(f"  first gSRK1.5 solve (100 paths, 2^10 steps) in a fresh process: {cold.stdout.strip()} s "
          f"with an empty compile cache, {warm.stdout.strip()} s with it filled")


def work_precision() -> None:
    """The AUV's strong work–precision study of :mod:`srkmk.workprecision` (200 shared paths)."""
    problem = auv_problem()
    study = strong_work_precision(problem, work_precision_methods(problem, numpy_max_level=9, ambient_min_level=5),
                                  range(4, 13), Solver("SRIW1", q=None), 14, 200, targets=(1e-2, 1e-3, 1e-4),
                                  rounds=3, seed=3)
    print(f"  reference error ≈ {study.reference['error_estimate']:.1e}; {study.rule}")
    for row in study.cheapest:
        cell = row["label"] and f"{row['label']} at 2^-{row['level']}: {row['seconds'] * 1e3:.1f} ms"
        print(f"  error {row['eps']:.0e}: {cell or 'not reached or not resolved'}")


def ensemble(n_paths: int = 10**6, level: int = 6) -> None:
    """E[y_T] over ``n_paths`` paths of gSRK1.5: one worker in this process against two workers of a
    dask LocalCluster (processes), each warmed up first."""
    from distributed import Client, LocalCluster  # deferred: dask is optional

    sde, y0 = auv_sde(), auv_initial_value()
    runs = [(SRKMK["gSRK1.5"], 2**level)]

    def run(paths, **options):
        return expectation(sde, y0, runs, BrownianPaths(paths, 1, 1.0, 2**level, seed=5), lambda y: y, **options)

    run(1000, workers=1)
    start = time.perf_counter()
    serial = run(n_paths, workers=1)
    one = time.perf_counter() - start
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        run(20_000, executor=client)
        start = time.perf_counter()
        parallel = run(n_paths, executor=client)
        two = time.perf_counter() - start
    assert serial[0] == parallel[0], "the cluster's result must equal the serial one bit for bit"
    cost = one / (n_paths * 2**level)
    print(f"  {n_paths:.0e} paths x 2^{level} steps, E[y_T]: 1 worker {one:.1f} s, 2 workers {two:.1f} s "
          f"(parallel efficiency {one / (2 * two):.0%}; results bit-identical)")
    print(f"  {cost * 1e9:.0f} ns per path-step; 10^8 paths of 2^{level} steps in 10 minutes need about "
          f"{1e8 * 2**level * cost / 600:.0f} such cores")


def _matrix_models() -> dict:
    """(compiled, numpy callables, y0) of the isospectral flow on Sym(4) and of SO(4)."""
    son, C, D = so(4), np.diag([1.0, 0.5, -0.5, -1.0]), np.diag([0.0, 1.0, 0.0, -1.0])
    maps = (lambda Y: 0.5 * son.vee(C @ Y - Y @ C), lambda Y: 0.6 * son.vee(Y @ D - D @ Y))
    basis = np.eye(16).reshape(16, 4, 4)
    L = np.stack([f(basis).T for f in maps])
    Y0 = np.array([[1.0, 0.6, 0.3, 0.2], [0.6, 1.0, 0.4, 0.1], [0.3, 0.4, 1.0, 0.5], [0.2, 0.1, 0.5, 1.0]])
    sym = (ManifoldSDE.affine(isospectral(4), L),
           ManifoldSDE(isospectral(4), maps[0], (maps[1],), (lambda Y, dY: maps[1](dY),)), Y0)
    L = 0.3 * np.random.default_rng(0).standard_normal((2, 6, 16))  # f_k(Q) = L_k vec(Q)
    linear = [lambda Q, Lk=Lk: Q.reshape(len(Q), 16) @ Lk.T for Lk in L]
    rotation = (ManifoldSDE.affine(left_multiplication(son), L),
                ManifoldSDE(left_multiplication(son), linear[0], (linear[1],), (lambda Q, dQ: linear[1](dQ),)),
                np.eye(4))
    return {"Sym(4), isospectral": sym, "SO(4), left multiplication": rotation}


def matrix_actions(n_paths: int, level: int, repeats: int) -> None:
    for name, (compiled, numpy_maps, y0) in _matrix_models().items():
        for label, solver in SRKMK.items():
            fast = srkmk_rate(compiled, y0, solver, n_paths, level, repeats=repeats)
            slow = srkmk_rate(numpy_maps, y0, solver, n_paths, min(level, 6), repeats=1)
            print(f"  {name}, {label}: compiled {fast / 1e6:.3f}, numpy callables {slow / 1e6:.4f}: "
                  f"{fast / slow:.0f}x")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--paths", type=int, default=1000, help="paths per run (default 1000)")
    parser.add_argument("--level", type=int, default=10, help="2^level steps on [0, 1] (default 10)")
    parser.add_argument("--quick", action="store_true", help="one repeat per measurement")
    for flag in ("figure1", "first-solve", "work-precision", "ensemble"):
        parser.add_argument(f"--{flag}", action="store_true")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else 3
    print(f"load average {os.getloadavg()[0]:.2f}; rates in M path-steps/s, best of {repeats}")
    print(f"AUV, {args.paths} paths x 2^{args.level} steps, one worker:")
    throughput(args.paths, args.level, repeats)
    print("Flops (AUV, kernel alone, one worker):")
    flops(args.paths, args.level, repeats)
    print("Both cores:")
    two_workers(args.paths, args.level, repeats)
    print("Cost against paths (gSRK1.5):")
    linearity(args.level, repeats)
    print("Several noises:")
    several_noises(args.paths, args.level, repeats)
    print("Matrix actions, one worker:")
    matrix_actions(args.paths, args.level, repeats)
    if args.figure1:
        figure1()
    if args.first_solve:
        first_solve()
    if args.work_precision:
        work_precision()
    if args.ensemble:
        ensemble()
    print(f"peak resident memory of this process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10:.0f} MB")


if __name__ == "__main__":
    main()
