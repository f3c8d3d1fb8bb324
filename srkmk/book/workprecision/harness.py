"""Running a work–precision study: errors on shared paths, then interleaved timing rounds.

:func:`strong_work_precision` and :func:`weak_work_precision` follow the protocol of
:mod:`srkmk.book.workprecision`.
"""
from __future__ import annotations

import time
import warnings
from collections.abc import Sequence

import numpy as np

from ... import _validation as check
from ...bench import baselines
from ...brownian import BrownianPaths, Increments
from ...convergence import path_errors
from ...ensemble import expectation
from ...integrate import simulate
from ...solver import Solver
from ...studies import check_levels, check_reference_level
from ...weak import quadrature_mean
from ..records import load_average, machine
from ..weak_checks import WEAK_BUDGET, paths_for_accuracy
from .problems import SO3_F0, SO3_F1, Method, Problem, numpy_path, so3_weak_problem
from .results import RULE, MethodResult, WeakMethodResult, WorkPrecision, cheapest_schemes, cheapest_weak

#: A target ε is resolved when the reference's estimated error is at most this fraction of ε.
REFERENCE_MARGIN = 0.1

# --- running one method -------------------------------------------------------------------------

def _baseline(problem: Problem, method: Method, inc: Increments) -> np.ndarray:
    """The baseline's final states (paths, D) from srkmk's increments."""
    data = baselines.component_major(inc)
    drift, other = problem.fields
    if problem.sde.n_noise == 1:
        x = baselines.sri_scalar_noise(method.solver.scheme, drift, other, problem.y0, data["h"], data["dW"],
                                       data["I10"])
    else:
        x = baselines.sri_general_noise(method.solver.scheme, drift, other, problem.y0, data["h"], data["dW"],
                                        data["I"])
    return x.T


def _all_finals(problem: Problem, methods: list[Method], levels: list[int], brownian: BrownianPaths,
                reference: Solver, ref_level: int) -> tuple:
    """The reference, its check one level finer, and every method's final states per level on
    ``brownian`` (None where the solution blew up).

    The increments are drawn once per group: one :func:`srkmk.simulate` for the reference and all
    compiled runs, one for the numpy-path runs, one pass of the path for all baselines. A group in
    which a run blows up is rerun one (method, level) at a time to find it.
    """
    sde, y0 = problem.sde, problem.y0
    finals = {method.label: {} for method in methods}
    ref_runs = [(reference, 2**ref_level), (reference, 2 ** (ref_level + 1))]
    for path, model in (("compiled", sde), ("numpy", None)):
        group = [m for m in methods if m.path == path]
        if path == "numpy":
            if not group:
                continue
            model = numpy_path(sde)
        keys = [(m.label, level) for m in group for level in m.levels(levels)]
        runs = [(m.solver, 2**level) for m in group for level in m.levels(levels)]
        extra = ref_runs if path == "compiled" else []
        try:
            ys = simulate(model, y0, extra + runs, brownian, workers=1)
        except FloatingPointError:
            ys = simulate(model, y0, extra, brownian, workers=1) if extra else []
            for run in runs:
                try:
                    ys += simulate(model, y0, [run], brownian, workers=1)
                except FloatingPointError:
                    ys.append(None)
        if extra:
            ref, finer, ys = ys[0], ys[1], ys[2:]
        for (label, level), y in zip(keys, ys):
            finals[label][level] = y
    group = [m for m in methods if m.path == "baseline"]
    if group:
        factors = sorted({brownian.n_steps // 2**level for m in group for level in m.levels(levels)})
        grids = _coarse_increments(brownian, factors)
        for m in group:
            for level in m.levels(levels):
                with np.errstate(over="ignore", invalid="ignore"):
                    y = _baseline(problem, m, grids[brownian.n_steps // 2**level])
                finals[m.label][level] = y if np.isfinite(y).all() else None
    return ref, finer, finals


def _coarse_increments(brownian: BrownianPaths, factors: list[int]) -> dict:
    """Increments of every path on the grids ``factors`` times coarser, block by block (bounded memory)."""
    block = max(max(factors), min(brownian.n_steps, 2**12))
    parts = {f: [] for f in factors}
    areas = brownian.n_noise > 1
    for grids in brownian.blocks(range(brownian.n_paths), block, factors, I10=True, areas=areas):
        for f in factors:
            parts[f].append(grids[f])
    out = {}
    for f, blocks in parts.items():
        area = np.concatenate([b.area for b in blocks], axis=1) if blocks[0].area is not None else None
        out[f] = Increments(blocks[0].h, np.concatenate([b.dW for b in blocks], axis=1),
                            np.concatenate([b.I10 for b in blocks], axis=1), area)
    return out


def _timed_run(problem: Problem, method: Method, n_paths: int, level: int, seed) -> tuple[float, bool]:
    """Wall seconds of one run of ``n_paths`` paths at Δ = T 2^-level, increments included, and
    whether the run finished (False: a path blew up, and the time is not that of a whole run)."""
    brownian = BrownianPaths(n_paths, problem.sde.n_noise, problem.T, 2**level, seed)
    sde = numpy_path(problem.sde) if method.path == "numpy" else problem.sde
    start = time.perf_counter()
    try:
        if method.path == "baseline":  # Lévy areas only for a scheme that reads them, as srkmk does
            areas = problem.sde.n_noise > 1 and method.solver.scheme.needs_iterated
            (grids,) = brownian.blocks(range(n_paths), 2**level, (1,), I10=True, areas=areas)
            with np.errstate(over="ignore", invalid="ignore"):
                finished = bool(np.isfinite(_baseline(problem, method, grids[1])).all())
        else:
            simulate(sde, problem.y0, [(method.solver, 2**level)], brownian, workers=1)
            finished = True
    except FloatingPointError:
        finished = False
    return time.perf_counter() - start, finished

# --- the strong study ---------------------------------------------------------------------------

def _seed_and_targets(seed, targets) -> tuple[int, np.ndarray]:
    """``seed`` (an int >= 0) and ``targets`` (positive errors, (K,)) checked."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"`seed` must be a non-negative integer, got {seed!r}.")
    targets = check.real_array("targets", targets, ndim=1)
    if len(targets) == 0 or not (targets > 0).all():
        raise ValueError(f"`targets` must be a non-empty list of positive errors, got {targets.tolist()}.")
    return int(seed), targets


def strong_work_precision(problem: Problem, methods: Sequence[Method], levels, reference: Solver, ref_level: int,
                          n_paths: int, *, targets=(1e-1, 1e-2, 1e-3, 1e-4, 1e-5), rounds: int = 3, seed: int = 0,
                          progress=None) -> WorkPrecision:
    """Strong error against median wall time for every method, on shared paths (module docstring).

    Parameters
    ----------
    problem : Problem
        :func:`auv_problem` or :func:`sphere_problem`.
    methods : sequence of Method
        Labels must be distinct.
    levels : sequence of int
        Steps Δ = T 2^-ℓ (each method runs those within its own bounds).
    reference : Solver
        Run at T 2^-ref_level, and at T 2^-(ref_level + 1) for its own error estimate.
    ref_level : int
        Larger than every level.
    n_paths : int
        Paths of every run (errors and times).
    targets : sequence of float
        The errors ε to price.
    rounds : int
        Interleaved timing rounds (the median is reported).
    seed : int
        The shared paths use ``seed``; the timed runs use ``seed + 1``.
    progress : callable, optional
        ``progress(message)`` is called as the study advances (e.g. ``print``).

    Returns
    -------
    WorkPrecision
        Times in seconds (wall, one core), errors in the state's Euclidean norm.
    """
    check.instance("problem", problem, Problem, "srkmk.book.workprecision.auv_problem()")
    methods = list(methods)
    if not methods or not all(isinstance(m, Method) for m in methods):
        raise ValueError(f"`methods` must be a non-empty sequence of Method, got {methods!r}.")
    labels = [m.label for m in methods]
    if len(set(labels)) != len(labels):
        raise ValueError(f"`methods` must have distinct labels, got {labels}.")
    levels = sorted(check_levels(levels))
    check.instance("reference", reference, Solver, "srkmk.Solver('SRIW1', q=None)")
    ref_level = check_reference_level(levels, ref_level)
    n_paths = check.positive_int("n_paths", n_paths)
    rounds = check.positive_int("rounds", rounds)
    seed, targets = _seed_and_targets(seed, targets)
    say = progress or (lambda message: None)
    start, load0 = time.perf_counter(), load_average()
    T, m = problem.T, problem.sde.n_noise
    for method in methods:
        method.solver.scheme.check_noise(m)
        if not method.levels(levels):
            raise ValueError(f"`methods` entry {method.label!r} runs none of `levels` {levels} "
                             f"(min_level {method.min_level}, max_level {method.max_level}).")

    # 0. the first call of every method, before anything else compiled its kernels
    cache = machine()["numba_cache"]
    first_calls = {}
    for method in methods:
        say(f"first call: {method.label}")
        first_calls[method.label] = _timed_run(problem, method, min(4, n_paths), method.levels(levels)[0],
                                               seed + 1)[0]

    # 1. errors on shared paths
    brownian = BrownianPaths(n_paths, m, T, 2 ** (ref_level + 1), seed)
    say("errors on shared paths")
    ref, finer, finals = _all_finals(problem, methods, levels, brownian, reference, ref_level)
    ref_err = path_errors(finer, [ref])[:, 0]
    results = {}
    for method in methods:
        own = method.levels(levels)
        errors, ses, per_path = [], [], []
        for level in own:
            y = finals[method.label][level]
            e = None if y is None else path_errors(ref, [y])[:, 0]
            if e is None or not np.isfinite(e).all():
                errors.append(None)
                ses.append(None)
                per_path.append(None)
                continue
            per_path.append(e.tolist())
            errors.append(float(e.mean()))
            ses.append(float(e.std(ddof=1) / np.sqrt(n_paths)) if n_paths > 1 else 0.0)
        s = method.solver
        results[method.label] = MethodResult(
            label=method.label, path=method.path, scheme=s.scheme.name, form=s.form,
            q=s.truncation_for(m) if s.form == "srkmk" else None, strong_order=s.scheme.strong_order,
            levels=own, dt=[T * 2.0**-level for level in own], errors=errors, errors_se=ses, path_errors=per_path)

    # 2. times: interleaved rounds (the first calls were timed before anything ran)
    for method in methods:
        results[method.label].first_call_s = first_calls[method.label]
    times = {label: [[] for _ in res.levels] for label, res in results.items()}
    blew_up = {label: [False for _ in res.levels] for label, res in results.items()}
    for r in range(rounds):
        say(f"timing round {r + 1} of {rounds}")
        order = methods[r % len(methods):] + methods[:r % len(methods)]
        for method in order:
            res = results[method.label]
            for i, (level, err) in enumerate(zip(res.levels, res.errors)):
                if err is not None and not blew_up[method.label][i]:
                    seconds, finished = _timed_run(problem, method, n_paths, level, seed + 1)
                    times[method.label][i].append(seconds)
                    blew_up[method.label][i] = not finished
    for label, res in results.items():
        res.seconds_rounds = [[] if bad else t for t, bad in zip(times[label], blew_up[label])]
        res.seconds = [float(np.median(t)) if t else None for t in res.seconds_rounds]
        res.timing_blew_up = list(blew_up[label])

    # 3. the cheapest per target
    estimate = float(ref_err.mean())
    resolved = [bool(estimate <= REFERENCE_MARGIN * eps) for eps in targets.tolist()]
    rows = cheapest_schemes(results, targets, resolved)
    return WorkPrecision(
        kind="strong", problem=problem.name, n_paths=n_paths, seed=int(seed), T=float(T), levels=levels,
        targets=targets.tolist(), methods=results, cheapest=rows, rule=RULE,
        reference={"label": f"{reference.label} ({'closed form' if reference.q is None else reference.q})",
                   "level": ref_level, "error_estimate": estimate,
                   "error_estimate_se": float(ref_err.std(ddof=1) / np.sqrt(n_paths)) if n_paths > 1 else 0.0,
                   "estimated_against_level": ref_level + 1, "margin": REFERENCE_MARGIN,
                   "state_norm": float(np.linalg.norm(ref.reshape(n_paths, -1), axis=1).mean()),
                   "levy_area": brownian.levy_area, "n_terms": brownian.n_terms},
        rounds=rounds, machine={**machine(), "numba_cache": cache}, load=[load0, load_average()],
        wall_time_s=time.perf_counter() - start)


def weak_work_precision(levels, n_paths: int, *, T: float = 1.0, targets=(1e-2, 1e-3, 1e-4, 1e-5),
                        rounds: int = 3, seed: int = 0, ambient: bool = True, progress=None) -> WorkPrecision:
    """Projected cost per target weak error on the weak chapter's closed-form SO(3) problem.

    For gEM, gSRK1, gSRK1.5 (q = 2) and gSRK1.5 (closed form) — and, with ``ambient``, SRK1.5
    applied in the ambient 3 × 3 matrices — at every Δ = T 2^-ℓ: the exact bias by quadrature,
    the spread σ and the wall time of a run of ``n_paths`` paths (one core, median over
    interleaved rounds, first call excluded). Per target ε, the cheapest point under the weak
    budget, bias ≤ ε/2 and the N paths whose 95% half-width is ε/2
    (:func:`~srkmk.book.weak_checks.paths_for_accuracy`, :func:`cheapest_weak`).

    Parameters
    ----------
    levels : sequence of int
        Δ = T 2^-ℓ.
    n_paths : int
        Paths of each timed run (σ is estimated from them).
    T : float
    targets : sequence of float
    rounds : int
    seed : int
    ambient : bool
        Include the ambient SRK1.5 (its bias by the same quadrature of srkmk's ambient step,
        which is linear in y on this problem; its time from srkmk's compiled ambient solver).
    progress : callable, optional

    Returns
    -------
    WorkPrecision
        ``kind = "weak"``; ``methods`` hold :class:`WeakMethodResult`.
    """


    levels = sorted(check_levels(levels))
    n_paths = check.positive_int("n_paths", n_paths)
    rounds = check.positive_int("rounds", rounds)
    T = check.positive_float("T", T)
    check.flag("ambient", ambient)
    seed, targets = _seed_and_targets(seed, targets)
    say = progress or (lambda message: None)
    start, load0, cache = time.perf_counter(), load_average(), machine()["numba_cache"]
    sde, y0, exact = so3_weak_problem(T)
    solvers = {"gEM": Solver("EM"), "gSRK1": Solver("SRI2"), "gSRK1.5 (q = 2)": Solver("SRIW1", q=2),
               "gSRK1.5 (closed form)": Solver("SRIW1", q=None)}
    if ambient:
        solvers["SRK1.5 (ambient)"] = Solver("SRIW1", form="ambient")

    def identity(y):
        return y

    def run(solver, paths, level):
        brownian = BrownianPaths(paths, 1, T, 2**level, seed)
        begin = time.perf_counter()
        (stats,) = expectation(sde, y0, [(solver, 2**level)], brownian, identity, workers=1)
        return time.perf_counter() - begin, float(np.sqrt(stats.variance.sum()))

    with warnings.catch_warnings():  # at Δ near 1 a few nodes and paths leave the dexp⁻¹ series' radius
        warnings.filterwarnings("ignore", message="the dexp⁻¹ series", category=RuntimeWarning)
        first = {label: run(s, min(4, n_paths), levels[0])[0] for label, s in solvers.items()}
        bias = {}
        for label, s in solvers.items():
            say(f"bias by quadrature: {label}")
            means = [quadrature_mean(sde, s, y0, T, 2**level) for level in levels]
            bias[label] = [float(np.linalg.norm(mean - exact)) for mean in means]
        times = {label: [[] for _ in levels] for label in solvers}
        sigma = {label: [None] * len(levels) for label in solvers}
        labels = list(solvers)
        for r in range(rounds):
            say(f"timing round {r + 1} of {rounds}")
            for label in labels[r % len(labels):] + labels[:r % len(labels)]:
                for i, level in enumerate(levels):
                    seconds, spread = run(solvers[label], n_paths, level)
                    times[label][i].append(seconds)
                    sigma[label][i] = spread
    results = {}
    for label, s in solvers.items():
        run_s = [float(np.median(t)) for t in times[label]]
        need = [paths_for_accuracy(sd, 2 * b) for sd, b in zip(sigma[label], bias[label])]
        results[label] = WeakMethodResult(
            label=label, path="compiled", scheme=s.scheme.name, form=s.form,
            q=s.truncation_for(1) if s.form == "srkmk" else None, weak_order=s.scheme.weak_order,
            levels=levels, dt=[T * 2.0**-level for level in levels], errors=bias[label], sigma=sigma[label],
            paths_needed=need, run_seconds=run_s, seconds=[t * n / n_paths for t, n in zip(run_s, need)],
            first_call_s=first[label])
    rows = cheapest_weak(results, targets, n_paths)
    return WorkPrecision(
        kind="weak", problem="SO(3) by left multiplication, m = 1, constant f_0, f_1 (closed-form mean)",
        n_paths=n_paths, seed=int(seed), T=float(T), levels=levels, targets=targets.tolist(), methods=results,
        cheapest=rows, rule=RULE.replace("mean error", "exact bias") + " / 2; cost projected to N(ε) paths",
        reference={"label": "exact mean exp(T(f0^ + f1^2/2)) y0; bias by 40 x 40-node Gauss-Hermite quadrature",
                   "level": None, "error_estimate": 0.0, "margin": None},
        rounds=rounds, machine={**machine(), "numba_cache": cache}, load=[load0, load_average()],
        wall_time_s=time.perf_counter() - start,
        notes={"paths_rule": WEAK_BUDGET,
               "f0": list(SO3_F0), "f1": list(SO3_F1)})
