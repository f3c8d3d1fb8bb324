"""The benchmark's measurements: each section prints its lines and returns what the cost JSON
records (:mod:`srkmk.bench.costs`). Rates are M path-steps per second on the underwater vehicle
(T = 1) unless said otherwise, medians and min–max ranges over rounds of alternated calls in one
process (:mod:`srkmk.bench.timing`).
"""
from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import tracemalloc

import numpy as np

from .. import _jit
from .._lanes import LANES
from ..actions import isospectral, left_multiplication
from ..book.workprecision import auv_problem, strong_work_precision, work_precision_methods
from ..brownian import BrownianPaths
from ..convergence import strong_convergence
from ..ensemble import expectation
from ..integrate import plan_task, simulate
from ..levy import i10
from ..lie import so
from ..models.auv import auv_initial_value, auv_sde
from ..models.sphere import sphere_sde
from ..sde import ManifoldSDE
from ..solver import Solver
from . import baselines, flops as flop_count
from .timing import Spread, alternated, rates, ratio

SRKMK = {"gEM": Solver("EM"), "gSRK1": Solver("SRI2"), "gSRK1.5": Solver("SRIW1")}
BASELINE = {"gEM": "EM", "gSRK1": "SRI2", "gSRK1.5": "SRIW1"}
FIGURE1 = {"levels": list(range(7, 15)), "ref_level": 16, "n_paths": 1000}


def _solve(sde, y0, solver, n_paths, level, seed=1, workers=1):
    """A call that runs one srkmk solve of ``n_paths`` × 2^level steps (compiled and run once here)."""
    runs = [(solver, 2**level)]
    path = BrownianPaths(n_paths, sde.n_noise, 1.0, 2**level, seed)
    simulate(sde, y0, runs, BrownianPaths(4, sde.n_noise, 1.0, 2**level, seed), workers=1)
    return lambda: simulate(sde, y0, runs, path, workers=workers)


def _auv_increments(n_paths: int, level: int, seed: int = 1):
    """ΔW and I_(1,0), each (2^level, 1, n_paths), drawn by numpy (as a numpy user would)."""
    h = 2.0**-level
    z = np.random.default_rng(seed).standard_normal((2, 2**level, 1, n_paths))
    dW = np.sqrt(h) * z[0]
    return h, dW, i10(h, dW, z[1])


def _numpy_auv(scheme: str, n_paths: int, level: int, written_out: bool = False, drawn=None):
    """A call that runs the fair numpy baseline (:func:`baselines.sri_scalar_noise`; or SRIW1
    written out by hand) on the AUV, drawing its increments first unless ``drawn`` are given."""
    drift, diffusion = baselines.auv_fields()
    y0 = auv_initial_value()

    def run():
        h, dW, I10 = drawn or _auv_increments(n_paths, level)
        if written_out:
            return baselines.sriw1_written_out(drift, diffusion, y0, h, dW, I10)
        return baselines.sri_scalar_noise(scheme, drift, diffusion, y0, h, dW, I10)
    return run


def throughput(n_paths: int, level: int, rounds: int) -> dict[str, Spread]:
    """srkmk's three schemes against the fair numpy baseline of each, the SRIW1 written out by
    hand and the paths-first numpy SRIW1, all in the same alternated rounds, each drawing its
    own increments. Returns the Spreads of rates and of the gSRK1.5 / numpy SRIW1 ratio."""
    sde, y0, work = auv_sde(), auv_initial_value(), n_paths * 2**level
    calls = {label: _solve(sde, y0, solver, n_paths, level) for label, solver in SRKMK.items()}
    calls.update({f"numpy {BASELINE[label]}": _numpy_auv(BASELINE[label], n_paths, level) for label in SRKMK})
    calls["numpy SRIW1, written out"] = _numpy_auv("SRIW1", n_paths, level, written_out=True)
    calls["numpy SRIW1, paths first"] = lambda: baselines.paths_first_auv("SRIW1", n_paths, 2**level)
    for call in calls.values():
        call()
    seconds = alternated(calls, rounds)
    out = {name: rates(s, work) for name, s in seconds.items()}
    for label in SRKMK:
        base = f"numpy {BASELINE[label]}"
        out[f"{label} / {base}"] = ratio(seconds[base], seconds[label])
        print(f"  {label:8s} srkmk {out[label].text()}   {base:12s} {out[base].text()}   "
              f"ratio {out[f'{label} / {base}'].text()}")
    for name in ("numpy SRIW1, written out", "numpy SRIW1, paths first"):
        print(f"  {name:31s} {out[name].text()}   numpy SRIW1 runs {ratio(seconds[name], seconds['numpy SRIW1']).text()}"
              " times as fast")
    return out


class _Replay:
    """Stands in for a BrownianPaths whose blocks were drawn beforehand (the kernel alone)."""

    def __init__(self, path: BrownianPaths, blocks: dict):
        self.n_paths, self.n_steps, self._blocks = path.n_paths, path.n_steps, blocks

    def blocks(self, paths, block_steps, factors=(1,), **_):
        return iter(self._blocks[paths.start])


def where_the_time_goes(n_paths: int, level: int, rounds: int) -> dict[str, Spread]:
    """gSRK1.5 taken apart, in alternated rounds: the whole solve; drawing its increments alone
    (the same chunks and blocks); the solve on increments drawn beforehand (kernel, workspace and
    initial states: :meth:`ChunkTask.run` on a replay of the blocks); the rest is planning and
    threads. Next to it the numpy SRIW1 on increments drawn beforehand, for the ratio without
    either side's drawing."""
    sde, y0, work = auv_sde(), auv_initial_value(), n_paths * 2**level
    solve = _solve(sde, y0, SRKMK["gSRK1.5"], n_paths, level)
    path = BrownianPaths(n_paths, 1, 1.0, 2**level, seed=1)
    task = plan_task(sde, y0, [(SRKMK["gSRK1.5"], 2**level)], path, workers=1)

    def draw(chunk):
        return [grids for grids in path.blocks(chunk, task.block, (1,), I10=task.I10, areas=task.areas)]
    replay = copy.copy(task)
    replay.brownian = _Replay(path, {chunk.start: draw(chunk) for chunk in task.chunks()})
    drawn = _auv_increments(n_paths, level)
    calls = {"solve": solve,
             "draw": lambda: [draw(chunk) for chunk in task.chunks()],
             "kernel": lambda: [replay.run(chunk) for chunk in task.chunks()],
             "numpy SRIW1 on drawn increments": _numpy_auv("SRIW1", n_paths, level, drawn=drawn),
             "numpy draws": lambda: _auv_increments(n_paths, level)}
    for call in calls.values():
        call()
    seconds = alternated(calls, rounds)
    per = {name: Spread.of(s / work * 1e9) for name, s in seconds.items()}  # ns per path-step
    share = {name: Spread.of(seconds[name] / seconds["solve"]) for name in ("draw", "kernel")}
    rest = Spread.of(1 - (seconds["draw"] + seconds["kernel"]) / seconds["solve"])
    print(f"  whole solve {per['solve'].text(0)} ns per path-step, {len(task.chunks())} chunk(s) of "
          f"{task.chunk_paths} paths, blocks of {task.block} steps")
    print(f"  drawing the increments {per['draw'].text(0)} ns ({share['draw'].text(2)} of the solve)")
    print(f"  kernel on drawn increments {per['kernel'].text(0)} ns ({share['kernel'].text(2)}); "
          f"the rest (planning, threads) {rest.text(2)}")
    pre = ratio(seconds["numpy SRIW1 on drawn increments"], seconds["kernel"])
    print(f"  numpy SRIW1 on drawn increments {per['numpy SRIW1 on drawn increments'].text(0)} ns, its draws "
          f"{per['numpy draws'].text(0)} ns; gSRK1.5 / numpy SRIW1 without either's drawing {pre.text()}")
    return {"draw share": share["draw"], "kernel share": share["kernel"], "ratio without drawing": pre}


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


def kernel_rate(sde, y0, solver, n_paths, level, repeats=3, seed=1) -> Spread:
    """M path-steps per second of the compiled step alone on increments drawn before the timing
    (process CPU time, one call over the whole grid)."""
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
    return rates(times, n_paths * 2**level)


def flops(n_paths: int, level: int, repeats: int) -> None:
    """Flops per path-step of each kernel (counted, :mod:`srkmk.bench.flops`) and the rate they reach."""
    sde, y0 = auv_sde(), auv_initial_value()
    ghz, scalar, simd = core_peaks()
    print(f"  one core at {ghz:.2f} GHz: peak {scalar:.1f} GFLOP/s scalar, {simd:.1f} with AVX2 (4 and 16 flops a "
          "cycle: two multiply and two add pipes, no FMA)")
    kernels = dict(SRKMK, **{"gSRK1.5 closed": Solver("SRIW1", q=None), "SRK1.5 ambient": Solver("SRIW1", form="ambient")})
    for label, solver in kernels.items():
        counted = flop_count.count(solver.scheme.name, solver.form, solver.q)
        rate = kernel_rate(sde, y0, solver, n_paths, level, repeats)
        gflops = counted["flops"] * rate.median / 1e3
        print(f"  {label:15s} {counted['flops']:7.1f} flops + {counted['sqrt']:.0f} sqrt per path-step; kernel alone "
              f"{rate.text()} M path-steps/s, median {gflops:5.1f} GFLOP/s ({gflops / simd:.0%} of the AVX2 peak)")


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


def two_workers(n_paths: int, level: int, rounds: int) -> None:
    """gSRK1.5 on one worker and on two, alternated, next to the same for a trivially parallel
    loop (the machine's own ceiling)."""
    sde, y0 = auv_sde(), auv_initial_value()
    calls = {w: _solve(sde, y0, SRKMK["gSRK1.5"], n_paths, level, workers=w) for w in (1, 2)}
    calls[2]()
    seconds = alternated(calls, 2 * rounds)
    work = n_paths * 2**level
    print(f"  gSRK1.5 1 worker {rates(seconds[1], work).text()}, 2 workers {rates(seconds[2], work).text()}; "
          f"speed-up {ratio(seconds[1], seconds[2]).text()} ({2 * rounds} rounds)")
    if _jit.AVAILABLE:  # as Python, the loop would take hours
        spin_rounds = 4 * work  # about as long as the solve on one core (0.05 µs a round)
        _spin_seconds(1, 2)
        spin = alternated({1: lambda: _spin_seconds(1, spin_rounds), 2: lambda: _spin_seconds(2, spin_rounds)},
                          2 * rounds)
        print(f"  a trivially parallel loop (L1 only, nothing shared), the same rounds: speed-up "
              f"{ratio(spin[1], spin[2]).text()}")


def linearity(level: int, rounds: int) -> None:
    """The cost per path-step at 128, 1024 and 10240 paths (whole lanes), the fixed cost per step
    (intercept of the smallest and largest size, round by round), and the cost of one path."""
    sde, y0 = auv_sde(), auv_initial_value()
    sizes = (2 * LANES, 16 * LANES, 160 * LANES)
    seconds = alternated({n: _solve(sde, y0, SRKMK["gSRK1.5"], n, level) for n in sizes}, 2 * rounds + 1)
    steps = 2**level
    for n in sizes:
        print(f"  {n:6d} paths: {Spread.of(seconds[n] / (n * steps) * 1e9).text(0)} ns per path-step")
    small, large = sizes[0], sizes[-1]
    per_step = {n: seconds[n] / steps for n in sizes}
    intercept = Spread.of((per_step[small] - small * (per_step[large] - per_step[small]) / (large - small)) * 1e6)
    print(f"  fixed cost per step {intercept.text()} µs (the line through {small} and {large} paths, round by round); "
          f"{large} vs {sizes[1]} paths per path-step {ratio(per_step[large] / large, per_step[sizes[1]] / sizes[1]).text()}")
    lane = alternated({n: _solve(sde, y0, SRKMK["gSRK1.5"], n, level) for n in (1, LANES)}, rounds)
    print(f"  one path {Spread.of(lane[1] / steps * 1e6).text(1)} µs per step, one lane of {LANES} paths "
          f"{Spread.of(lane[LANES] / steps * 1e6).text(1)} µs per step (a partial lane is padded to a whole one)")


def several_noises(n_paths: int, level: int, rounds: int) -> dict[str, Spread]:
    """gSRK1 on S² with m = 3 and Mrongowius–Rößler areas, and the share of the area generation."""
    sde, x0 = sphere_sde(1.0, 0.8), np.array([0.0, 0.0, 1.0])
    path = BrownianPaths(n_paths, 3, 1.0, 2**level, seed=1)

    def sample(areas):
        for _ in path.blocks(range(n_paths), 2**level, (1,), areas=areas):
            pass
    seconds = alternated({"solve": _solve(sde, x0, Solver("SRI2"), n_paths, level),
                          "with areas": lambda: sample(True), "without": lambda: sample(False)}, rounds)
    work = n_paths * 2**level
    rate = rates(seconds["solve"], work)
    areas = Spread.of((seconds["with areas"] - seconds["without"]) / work * 1e9)
    share = Spread.of((seconds["with areas"] - seconds["without"]) / seconds["solve"])
    print(f"  gSRK1 on S^2, m = 3, {path.n_terms} Fourier terms: {rate.text()} M path-steps/s; areas {areas.text(0)} ns "
          f"per path-step ({share.text(2)} of the solve)")
    task = plan_task(sde, x0, [(Solver("SRI2"), 2**level)], path, workers=1)
    mb = task.chunk_paths * task.block * (3 * 3 + 3 * 3) * 8 / 2**20
    print(f"  one chunk of {task.chunk_paths} paths holds about {mb:.0f} MB of increments "
          f"(chunk × block × (m² + 3m) doubles, block = {task.block} steps)")
    return {"gSRK1 on S2": rate}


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


def matrix_actions(n_paths: int, level: int, rounds: int) -> None:
    """Chapter 4's isospectral flow on Sym(4) and linear maps on SO(4), compiled (affine maps)
    against the same model as numpy callables, which runs the numpy step: that one once, on the
    same paths and at most 2^3 steps (a numpy step costs the same at every step)."""
    small, steps = n_paths, min(level, 3)
    for name, (compiled, numpy_maps, y0) in _matrix_models().items():
        for label, solver in SRKMK.items():
            fast = rates(alternated({"": _solve(compiled, y0, solver, n_paths, level)}, rounds)[""], n_paths * 2**level)
            slow = rates(alternated({"": _solve(numpy_maps, y0, solver, small, steps)}, 1)[""], small * 2**steps)
            print(f"  {name}, {label}: compiled {fast.text(3)}, numpy callables ({small} paths × 2^{steps} steps) "
                  f"{slow.median:.4f}: {fast.median / slow.median:.0f}x")


def first_solve(rounds: int) -> dict[str, Spread]:
    """``import srkmk`` and the first solve of one path in a fresh process: each round a cold
    process (an empty temporary ``NUMBA_CACHE_DIR``), then a warm one on the cache it filled.
    The first solve is the wall time of the whole command, as a user waits for it; the import
    is timed inside the warm process."""
    code = ("import time; t = time.perf_counter(); import srkmk as sk; t1 = time.perf_counter(); "
            "sk.solve(sk.auv_sde(), sk.auv_initial_value(), 1.0, 2**-10); print(t1 - t)")
    seconds = {"first solve, cold": [], "first solve, warm": [], "import": []}
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            env.pop("SRKMK_DISABLE_JIT", None)
            for state in ("first solve, cold", "first solve, warm"):
                start = time.perf_counter()
                out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
                seconds[state].append(time.perf_counter() - start)
            seconds["import"].append(float(out.stdout.strip().splitlines()[-1]))
    out = {name: Spread.of(values) for name, values in seconds.items()}
    print(f"  first solve (one path, 2^10 steps) in a fresh process: cold {out['first solve, cold'].text(1)} s, "
          f"warm {out['first solve, warm'].text(1)} s; import srkmk {out['import'].text(2)} s ({rounds} rounds)")
    return out


#: The README's own model (Brownian motion on S² with the drift f_0(x) = κ (a·x) x × a and three
#: constant noises) as numpy callables and as row functions; run as a script with the paths, the
#: level and the forms, it prints the wall seconds of a first and a later solve of each form.
OWN_MODEL = """
import json, sys, time
import numpy as np
import srkmk as sk

kappa, sigma, a = 2.0, 0.5, np.array([0.0, 0.0, 1.0])
f0 = lambda x: kappa * (x @ a)[:, None] * np.cross(x, a)
f = tuple(lambda x, k=k: np.broadcast_to(sigma * np.eye(3)[k], x.shape) for k in range(3))
f_jvp = tuple(lambda x, dx: np.zeros_like(x) for _ in range(3))


def evaluate(k, y, params, out):
    if k == 0:
        s = params[0] * y[2]
        out[0], out[1], out[2] = s * y[1], -s * y[0], 0.0
    else:
        out[0] = out[1] = out[2] = 0.0
        out[k - 1] = params[1]


def jvp(k, y, dy, params, out):
    out[0] = out[1] = out[2] = 0.0


forms = {"numpy callables": sk.ManifoldSDE(sk.rotation(), f0, f, f_jvp),
         "row functions": sk.ManifoldSDE.from_rows(sk.rotation(), evaluate, jvp, np.array([kappa, sigma]), 3)}
n_paths, level = int(sys.argv[1]), int(sys.argv[2])
seconds, finals = {}, {}
for name in sys.argv[3:]:
    for call in ("first", "later"):
        start = time.perf_counter()
        finals[name] = sk.solve(forms[name], np.array([0.6, 0.0, 0.8]), 1.0, 2.0**-level, sk.Solver("SRI2"),
                                n_paths=n_paths, seed=3)
        seconds[f"{name}, {call}"] = time.perf_counter() - start
if len(finals) == 2:
    seconds["difference"] = float(np.abs(finals["numpy callables"] - finals["row functions"]).max())
print(json.dumps(seconds))
"""


def own_model(n_paths: int, level: int, rounds: int) -> dict[str, Spread]:
    """The README's own model (:data:`OWN_MODEL`, ``n_paths`` × 2^level steps of gSRK1) in fresh
    processes: each round one process with an empty ``NUMBA_CACHE_DIR`` times the first and a
    later solve of both forms (the row functions' first solve compiles their kernel), and a second
    process on the cache it filled times the row functions' first solve again (loaded, not
    compiled)."""
    found = {name: [] for name in ("own numpy, first", "own numpy, later", "own rows, cold", "own rows, cached",
                                   "own rows, later")}
    with tempfile.TemporaryDirectory() as folder:
        script = os.path.join(folder, "own_model.py")
        with open(script, "w") as fh:
            fh.write(OWN_MODEL)
        for r in range(rounds):
            env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(folder, f"cache{r}"))
            env.pop("SRKMK_DISABLE_JIT", None)

            def seconds(*forms):
                out = subprocess.run([sys.executable, script, str(n_paths), str(level), *forms], env=env,
                                     capture_output=True, text=True, check=True)
                return json.loads(out.stdout.strip().splitlines()[-1])

            first, again = seconds("numpy callables", "row functions"), seconds("row functions")
            assert first["difference"] <= 1e-12, first["difference"]   # the two forms solve the same SDE
            for name, value in (("own numpy, first", first["numpy callables, first"]),
                                ("own numpy, later", first["numpy callables, later"]),
                                ("own rows, cold", first["row functions, first"]),
                                ("own rows, cached", again["row functions, first"]),
                                ("own rows, later", first["row functions, later"])):
                found[name].append(value)
    out = {name: Spread.of(values) for name, values in found.items()}
    print(f"  numpy callables: first solve {out['own numpy, first'].text(2)} s, later {out['own numpy, later'].text(2)} s")
    print(f"  row functions: first solve {out['own rows, cold'].text(2)} s with an empty cache, "
          f"{out['own rows, cached'].text(2)} s from the cache, later {out['own rows, later'].text(2)} s ({rounds} rounds)")
    return out


def figure1() -> None:
    tracemalloc.start()
    start = time.perf_counter()
    strong_convergence(auv_sde(), auv_initial_value(), 1.0, SRKMK, FIGURE1["levels"], Solver("SRIW1", q=None),
                       FIGURE1["ref_level"], n_paths=FIGURE1["n_paths"], seed=2024)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(f"  Figure 1 study: {elapsed:.0f} s, peak traced memory {peak:.0f} MB")


def work_precision() -> None:
    """The AUV's strong work–precision study of :mod:`srkmk.book.workprecision` (200 shared paths)."""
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
