"""Work–precision: which scheme, at which step, reaches a given error in the least time.

**Strong** (:func:`strong_work_precision`). For one problem and a list of :class:`Method`\\ s:

1. *Errors*, on shared Brownian paths. One :class:`srkmk.BrownianPaths` on the grid
   T 2^-(L+1) serves every method and every step Δ = T 2^-ℓ: srkmk's runs aggregate it exactly
   (Chen's relation), and the numpy baseline takes its increments from the same object. The
   error is E‖y_ref(T) − y_Δ(T)‖ (mean over paths, with its standard error), against a reference
   solver at T 2^-L. The reference's own error is estimated against the same solver one level
   finer, E‖y_L(T) − y_{L+1}(T)‖. A target ε counts as *resolved* only when that estimate is at
   most :data:`REFERENCE_MARGIN` × ε.
2. *Times*, in one process, one worker. Each method is first called once on 4 paths;
   that first call (numba compile or cache load) is reported separately and excluded. Then every
   (method, step) runs ``rounds`` times in interleaved rounds (round r runs the methods in an order
   rotated by r), on fresh paths on its own grid T 2^-ℓ, so that the time includes drawing the
   increments as a user's run would. The time reported is the median over rounds, in seconds of
   wall time.
3. *The cheapest scheme per ε*: among all measured (method, step) whose mean error is at most ε,
   the one with the least median time (:func:`cheapest_schemes`; :data:`RULE`). No interpolation: a
   point counts only if it was measured.

The methods (:func:`work_precision_methods`): srkmk's SRKMK and ambient solvers on the compiled path,
the same solver on the vectorised numpy path, and the fair numpy baseline of
:mod:`srkmk.bench.baselines`. The numpy path runs in the same process: an SDE built from the same
action and maps but without their compiled form (``ManifoldSDE(action, f0, f, f_jvp)``) makes the
driver use its numpy step (:func:`numpy_path`). Its Brownian increments are still drawn by the
compiled generator, so it measures the step, not the sampling; ``SRKMK_DISABLE_JIT=1`` would make
both Python loops.

**Weak** (:func:`weak_work_precision`), on the closed-form SO(3) problem of the weak chapter:
the bias b(Δ) of each SRKMK scheme is exact (Gauss–Hermite quadrature,
:func:`srkmk.weak.quadrature_mean`; for the ambient SRK1.5, whose step is linear in y there, the
same quadrature of the baseline's step), the spread σ of φ(y) = y is measured, and the cost of
estimating E φ at step Δ is that of N(Δ) = ⌈(3 · 1.96 σ / b(Δ))²⌉ paths, the number that makes the
Monte Carlo half-width a third of the bias. The total error is then at most 4/3 b(Δ), and the
cheapest point with b(Δ) ≤ ε is tabulated per ε.

Absolute times are this machine's (:func:`srkmk.book.machine` is recorded with every study);
ratios travel better.
"""
from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import _validation as check
from ..actions import left_multiplication
from ..ensemble import expectation
from ..lie import so3
from ..bench import baselines
from ..brownian import BrownianPaths, Increments
from ..integrate import simulate
from ..models.auv import auv_initial_value, auv_sde
from ..models.sphere import sphere_sde
from .records import load_average, machine
from ..sde import ManifoldSDE
from ..solver import Solver
from ..studies import check_levels
from ..weak import quadrature_mean

#: A target ε is resolved when the reference's estimated error is at most this fraction of ε.
REFERENCE_MARGIN = 0.1

#: How the cheapest scheme per ε is chosen.
RULE = ("the cheapest measured (scheme, step) whose mean error is at most ε (median time over "
        "rounds; no interpolation between measured steps)")

PATHS = ("compiled", "numpy", "baseline")


# --- what is compared ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Method:
    """One way to solve a problem.

    Attributes
    ----------
    label : str
        Name in tables and plots, e.g. ``"gSRK1.5 (q = 2)"``.
    solver : Solver
        The scheme, form and truncation; for ``path="baseline"`` only its scheme is read
        (the baseline is always ambient).
    path : {"compiled", "numpy", "baseline"}
        srkmk's compiled kernel, srkmk's vectorised numpy step, or the numpy baseline of
        :mod:`srkmk.bench.baselines`.
    min_level, max_level : int, optional
        Steps Δ = T 2^-ℓ outside [min_level, max_level] are not run (an ambient scheme that
        blows up at coarse steps; a numpy path too slow at fine ones).
    """

    label: str
    solver: Solver
    path: str = "compiled"
    min_level: int | None = None
    max_level: int | None = None

    def __post_init__(self):
        if not isinstance(self.label, str) or not self.label:
            raise ValueError(f"`label` must be a non-empty string, got {self.label!r}.")
        check.instance("solver", self.solver, Solver, "srkmk.Solver('SRIW1')")
        if self.path not in PATHS:
            raise ValueError(f"`path` must be one of {PATHS}, got {self.path!r}.")
        if self.path == "baseline" and self.solver.form != "ambient":
            raise ValueError(f"`solver` of a baseline must have form='ambient' (the baseline is ambient), "
                             f"got form={self.solver.form!r} for {self.label!r}.")
        for name in ("min_level", "max_level"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
                raise ValueError(f"`{name}` must be a non-negative integer or None, got {value!r}.")

    def levels(self, levels: Sequence[int]) -> list[int]:
        """The levels of ``levels`` this method runs."""
        lo = -1 if self.min_level is None else self.min_level
        hi = 10**9 if self.max_level is None else self.max_level
        return [level for level in levels if lo <= level <= hi]


@dataclass(frozen=True)
class Problem:
    """A test problem: the SDE, its initial value and final time, and the baseline's fields.

    ``fields`` are the ambient coefficients, component-major, for :mod:`srkmk.bench.baselines`:
    (drift, diffusion) for m = 1 and (drift, column) for m > 1.
    """

    name: str
    sde: ManifoldSDE
    y0: np.ndarray
    T: float
    fields: tuple


def auv_problem(T: float = 1.0) -> Problem:
    """The underwater vehicle of the paper's Sec. 4 (m = 1), from its y_0."""
    return Problem("AUV on se(3)*, m = 1", auv_sde(), auv_initial_value(), check.positive_float("T", T),
                   baselines.auv_fields())


def sphere_problem(kappa: float = 1.0, sigma: float = 0.8, T: float = 1.0) -> Problem:
    """Brownian motion with drift on S² (m = 3, non-commuting noise), from the north pole."""
    return Problem(f"S², m = 3 (κ = {kappa:g}, σ = {sigma:g})", sphere_sde(kappa, sigma), np.array([0.0, 0.0, 1.0]),
                   check.positive_float("T", T), baselines.sphere_fields(kappa, sigma))


def numpy_path(sde: ManifoldSDE) -> ManifoldSDE:
    """The same SDE without its compiled maps, so that :func:`srkmk.simulate` runs its numpy step."""
    check.instance("sde", sde, ManifoldSDE, "srkmk.auv_sde()")
    return ManifoldSDE(sde.action, sde.f0, sde.f, sde.f_jvp)


def work_precision_methods(problem: Problem, *, numpy_max_level: int | None = None,
                    ambient_min_level: int | None = None) -> list[Method]:
    """Every srkmk scheme that applies to the problem's m, and the fair baseline.

    m = 1: gEM, gSRK1 (q = 0), gSRK1.5 with q = 1 (the paper's), q = 2 (the default) and the
    closed form; the ambient EM, SRK1, SRK1.5; gSRK1.5 (q = 2) and SRK1.5 on the numpy path; the
    baseline SRIW1. m > 1: gEM, gSRK1 with q = 0 (drops the Lévy-area bracket) and q = 1 (the
    default), the ambient EM and SRK1; gSRK1 (q = 1) on the numpy path; the baseline EM and SRI2.
    """
    m = problem.sde.n_noise
    amb, npl = {"min_level": ambient_min_level}, {"max_level": numpy_max_level}
    if m == 1:
        return [
            Method("gEM", Solver("EM")),
            Method("gSRK1", Solver("SRI2")),
            Method("gSRK1.5 (q = 1)", Solver("SRIW1", q=1)),
            Method("gSRK1.5 (q = 2)", Solver("SRIW1", q=2)),
            Method("gSRK1.5 (closed form)", Solver("SRIW1", q=None)),
            Method("EM (ambient)", Solver("EM", form="ambient"), **amb),
            Method("SRK1 (ambient)", Solver("SRI2", form="ambient"), **amb),
            Method("SRK1.5 (ambient)", Solver("SRIW1", form="ambient"), **amb),
            Method("gSRK1.5 (q = 2), numpy path", Solver("SRIW1", q=2), "numpy", **npl),
            Method("SRK1.5 (ambient), numpy path", Solver("SRIW1", form="ambient"), "numpy",
                   min_level=ambient_min_level, max_level=numpy_max_level),
            Method("SRIW1, numpy baseline", Solver("SRIW1", form="ambient"), "baseline", **amb),
        ]
    return [
        Method("gEM", Solver("EM")),
        Method("gSRK1 (q = 0)", Solver("SRI2", q=0)),
        Method("gSRK1 (q = 1)", Solver("SRI2", q=1)),
        Method("EM (ambient)", Solver("EM", form="ambient"), **amb),
        Method("SRK1 (ambient)", Solver("SRI2", form="ambient"), **amb),
        Method("gSRK1 (q = 1), numpy path", Solver("SRI2", q=1), "numpy", **npl),
        Method("EM, numpy baseline", Solver("EM", form="ambient"), "baseline", **amb),
        Method("SRI2, numpy baseline", Solver("SRI2", form="ambient"), "baseline", **amb),
    ]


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


# --- the records --------------------------------------------------------------------------------

@dataclass
class MethodResult:
    """Errors and times of one method over its steps.

    Attributes
    ----------
    label, path : str
    scheme, form : str
        The tableau's name and the solver's form ("srkmk" or "ambient").
    q : int or None
        dexp⁻¹ truncation index (None: closed form, or ambient).
    strong_order : float
        The tableau's claimed strong order.
    levels : list of int
        Δ = T 2^-ℓ for ℓ in levels.
    dt : list of float
    errors, errors_se : list of float or None
        Mean strong error over paths and its standard error; None where the solution blew up.
    path_errors : list of (list of float or None)
        Per level, ‖y_ref(T) − y_Δ(T)‖ on every path (for a bootstrap of the order).
    seconds : list of float or None
        Median wall time over the rounds, seconds, of one run of all paths; None where not timed.
    seconds_rounds : list of list of float
        Per level, the time of every round.
    first_call_s : float
        The first call, on 4 paths at the coarsest level: compile or cache load (excluded above).
    timing_blew_up : list of bool
        Per level, whether a timed run (on other paths than the errors') blew up; its level then
        has no time.
    """

    label: str
    path: str
    scheme: str
    form: str
    q: int | None
    strong_order: float
    levels: list
    dt: list
    errors: list
    errors_se: list
    path_errors: list = field(default_factory=list)
    seconds: list = field(default_factory=list)
    seconds_rounds: list = field(default_factory=list)
    first_call_s: float | None = None
    timing_blew_up: list = field(default_factory=list)


@dataclass
class WorkPrecision:
    """The result of :func:`strong_work_precision` or :func:`weak_work_precision`.

    ``cheapest`` holds one row per target ε: ``{"eps", "resolved", "label", "level", "dt",
    "error", "seconds", "runner_up", "runner_up_seconds"}`` (label None when no measured point
    reaches ε or the reference does not resolve it). ``to_dict()`` records everything for
    :func:`srkmk.book.save_json`; ``table()`` renders ``cheapest`` as Markdown; ``plot()`` draws error
    against time.
    """

    kind: str
    problem: str
    n_paths: int
    seed: int | None
    T: float
    levels: list
    targets: list
    methods: dict
    cheapest: list
    rule: str
    reference: dict
    rounds: int
    machine: dict
    load: list
    wall_time_s: float
    notes: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)

    def table(self) -> str:
        """Markdown: per ε, the cheapest scheme, its step, time and error, and the runner-up."""
        rows = ["| $\\varepsilon$ | cheapest | $\\Delta$ | time | its error | runner-up | time ratio |",
                "|---|---|---|---|---|---|---|"]
        for row in self.cheapest:
            eps = _latex_power(row["eps"])
            if not row["resolved"]:
                rows.append(f"| {eps} | not resolved by the reference | | | | | |")
            elif row["label"] is None:
                rows.append(f"| {eps} | no measured point reaches it | | | | | |")
            else:
                ratio = (f"{row['runner_up_seconds'] / row['seconds']:.2f}" if row["runner_up"] else "")
                rows.append(f"| {eps} | {row['label']} | $2^{{-{row['level']}}}$ | {_seconds(row['seconds'])} "
                            f"| {row['error']:.2e} | {row['runner_up'] or '—'} | {ratio} |")
        return "\n".join(rows)

    def setting(self) -> str:
        """One Markdown paragraph: the machine, the load, the timing protocol and the reference."""
        mach = self.machine
        load = " → ".join("n/a" if v is None else f"{v:.1f}" for v in self.load)
        text = (f"Measured on {mach['cpu']} ({mach['cores']} cores usable, one worker used), 1-minute load "
                f"average {load} over the study ({self.wall_time_s:.0f} s), numba cache {mach['numba_cache']} at "
                f"the start; times are medians of {self.rounds} interleaved rounds, first calls excluded. "
                "Absolute times are this machine's; ratios travel better.")
        ref = self.reference
        if self.kind == "strong":
            text += (f" Reference: {ref['label']} at $\\Delta = 2^{{-{ref['level']}}}$ on the same "
                     f"{self.n_paths} paths; against the same solver at $2^{{-{ref['estimated_against_level']}}}$ it "
                     f"differs by {ref['error_estimate']:.1e} ± {ref['error_estimate_se']:.0e} on average, so it "
                     f"resolves a target $\\varepsilon$ when that is at most {ref['margin']:g} $\\varepsilon$.")
        return text

    def plot(self, ax=None, x: str = "seconds", methods: Sequence[str] | None = None):
        """Error against median time (``x="seconds"``) or against the step (``x="dt"``, base-2
        axis), log–log, one line per method, the targets as grey lines; returns the Axes."""
        import matplotlib.pyplot as plt  # deferred: matplotlib is heavy and needed only to plot

        if x not in ("seconds", "dt"):
            raise ValueError(f"`x` must be 'seconds' or 'dt', got {x!r}.")
        ax = plt.subplots(figsize=(7.5, 4.6))[1] if ax is None else ax
        styles = {"compiled": "-", "numpy": "--", "baseline": ":"}
        # one colour per scheme (tableau, form, q): its implementations differ in line style only
        schemes = list(dict.fromkeys((r.scheme, r.form, r.q) for r in self.methods.values()))
        for label, res in self.methods.items():
            if methods is not None and label not in methods:
                continue
            pts = [(s, e) for s, e in zip(getattr(res, x), res.errors) if s is not None and e is not None]
            if pts:
                xs, es = np.array(pts).T
                color = plt.cm.tab10(schemes.index((res.scheme, res.form, res.q)) % 10)
                ax.plot(xs, es, styles[res.path], color=color, marker="o", ms=3.5, lw=1.2, label=label)
        for row in self.cheapest:
            ax.axhline(row["eps"], color="0.75", lw=0.6, zorder=0)
        ax.set_xscale("log", base=2 if x == "dt" else 10)
        ax.set_yscale("log")
        ax.set_xlabel("step size Δ" if x == "dt" else "median wall time of one run, s (one core)")
        ax.set_ylabel("strong error" if self.kind == "strong" else "weak error (exact bias)")
        ax.grid(True, which="major", alpha=0.3)
        return ax

    def legend(self, fig):
        """One legend for the figure, outside the axes, on the right."""
        handles, labels = fig.axes[0].get_legend_handles_labels()
        title = ("colour: scheme; line: implementation\nsolid: compiled, dashed: numpy path,\n"
                 "dotted: numpy baseline") if self.kind == "strong" else "compiled"
        return fig.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5),
                          title=title, title_fontsize=7)


def _latex_power(x: float) -> str:
    exponent = np.log10(x)
    if abs(exponent - round(exponent)) < 1e-9:
        return f"$10^{{{int(round(exponent))}}}$"
    return f"{x:g}"


def _seconds(s: float) -> str:
    for unit, size in (("years", 3.15e7), ("days", 86400.0), ("h", 3600.0), ("min", 60.0), ("s", 1.0)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{1e3 * s:.3g} ms"


# --- the selection ------------------------------------------------------------------------------

def cheapest_schemes(methods: dict, targets: Sequence[float], resolved: Sequence[bool] | None = None) -> list[dict]:
    """Per target ε, the cheapest measured (method, level) whose error is at most ε (:data:`RULE`).

    Parameters
    ----------
    methods : dict of label -> MethodResult (or any object with ``levels``, ``dt``, ``errors``
        and ``seconds``, lists of equal length; None entries are skipped)
    targets : sequence of float, each > 0
    resolved : sequence of bool, optional
        Per target, whether the reference resolves it; unresolved targets get no scheme.

    Returns
    -------
    list of dict, one per target (see :class:`WorkPrecision`).
    """
    targets = check.real_array("targets", targets, ndim=1)
    if len(targets) == 0 or not (targets > 0).all():
        raise ValueError(f"`targets` must be a non-empty list of positive errors, got {targets.tolist()}.")
    if resolved is None:
        resolved = [True] * len(targets)
    if len(resolved) != len(targets):
        raise ValueError(f"`resolved` must have one flag per target ({len(targets)}), got {len(resolved)}.")
    if not isinstance(methods, dict) or not methods:
        raise ValueError(f"`methods` must be a non-empty dict of label -> result, got {methods!r}.")
    for label, res in methods.items():
        n = len(res.levels)
        if not (len(res.dt) == len(res.errors) == len(res.seconds) == n):
            raise ValueError(f"`methods[{label!r}]` must have levels, dt, errors and seconds of equal length, got "
                             f"{n}, {len(res.dt)}, {len(res.errors)}, {len(res.seconds)}.")
    rows = []
    for eps, ok in zip(targets.tolist(), resolved):
        row = {"eps": eps, "resolved": bool(ok), "label": None, "level": None, "dt": None, "error": None,
               "seconds": None, "runner_up": None, "runner_up_seconds": None}
        if ok:
            best = {}  # per method, its cheapest point with error <= eps
            for label, res in methods.items():
                for level, dt, err, sec in zip(res.levels, res.dt, res.errors, res.seconds):
                    if err is None or sec is None or not err <= eps:
                        continue
                    if label not in best or sec < best[label][3]:
                        best[label] = (level, dt, err, sec)
            ranked = sorted(best.items(), key=lambda item: item[1][3])
            if ranked:
                label, (level, dt, err, sec) = ranked[0]
                row.update(label=label, level=level, dt=dt, error=err, seconds=sec)
                if len(ranked) > 1:
                    row.update(runner_up=ranked[1][0], runner_up_seconds=ranked[1][1][3])
        rows.append(row)
    return rows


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
    ref_level = check.positive_int("ref_level", ref_level)
    if ref_level <= max(levels):
        raise ValueError(f"`ref_level` must exceed every one of `levels` (max {max(levels)}), got {ref_level}.")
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
    ref, finer = ref.reshape(n_paths, -1), finer.reshape(n_paths, -1)
    ref_err = np.linalg.norm(ref - finer, axis=1)
    results = {}
    for method in methods:
        own = method.levels(levels)
        errors, ses, per_path = [], [], []
        for level in own:
            y = finals[method.label][level]
            if y is not None and not np.isfinite(np.linalg.norm(y.reshape(n_paths, -1) - ref, axis=1)).all():
                y = None
            if y is None:
                errors.append(None)
                ses.append(None)
                per_path.append(None)
                continue
            e = np.linalg.norm(y.reshape(n_paths, -1) - ref, axis=1)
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
                   "state_norm": float(np.linalg.norm(ref, axis=1).mean()),
                   "levy_area": brownian.levy_area, "n_terms": brownian.n_terms},
        rounds=rounds, machine={**machine(), "numba_cache": cache}, load=[load0, load_average()],
        wall_time_s=time.perf_counter() - start)


# --- the weak study -----------------------------------------------------------------------------

#: The closed-form SO(3) problem of the weak chapter: f_0, f_1 constant in so(3), y_0 = I.
SO3_F0, SO3_F1 = (0.3, 0.0, 0.5), (0.0, 0.8, 0.2)


@dataclass
class WeakMethodResult:
    """Exact bias and projected cost of one scheme over its steps (:func:`weak_work_precision`).

    Attributes
    ----------
    label, path, scheme, form : str
    q : int or None
    weak_order : float
        The tableau's claimed weak order.
    levels : list of int
    dt : list of float
    errors : list of float
        The exact weak error (bias) ‖E y_Δ(T) − E y(T)‖_F, by quadrature.
    sigma : list of float
        The measured spread (Σ_j Var φ_j)^½ of φ(y_Δ(T)) = y_Δ(T) over ``n_paths`` paths.
    paths_needed : list of int
        N = ⌈(3 · 1.96 σ / bias)²⌉: the Monte Carlo half-width is a third of the bias.
    run_seconds : list of float
        Median wall time of a run of ``n_paths`` paths (over the rounds), seconds.
    seconds : list of float
        The projected cost of N paths, run_seconds × N / n_paths, seconds on one core.
    first_call_s : float
    """

    label: str
    path: str
    scheme: str
    form: str
    q: int | None
    weak_order: float
    levels: list
    dt: list
    errors: list
    sigma: list
    paths_needed: list
    run_seconds: list
    seconds: list
    first_call_s: float | None = None


def so3_weak_problem(T: float = 1.0):
    """The weak chapter's SO(3) test: ``(sde, y0, exact)`` with E y(T) = exp(T(f̂_0 + ½ f̂_1²)) y_0."""
    from scipy.linalg import expm  # deferred: scipy.linalg is heavy


    T = check.positive_float("T", T)
    sde = ManifoldSDE.affine(left_multiplication(so3), np.zeros((2, 3, 9)), np.array([SO3_F0, SO3_F1]))
    F0, F1 = so3.hat(np.array(SO3_F0)), so3.hat(np.array(SO3_F1))
    return sde, np.eye(3), expm(T * (F0 + 0.5 * F1 @ F1))


def _ambient_quadrature_mean(scheme, T: float, n_steps: int, nodes: int = 40) -> np.ndarray:
    """E y_N of an ambient SRI scheme on the linear SO(3) test, by Gauss–Hermite quadrature.

    The SDE dY = A Y dt + F_1 Y dW, A = f̂_0 + ½ f̂_1², is linear, so one step is
    Y_{n+1} = R Y_n with R the step applied to Y = I; the steps are independent and
    E Y_N = (E R)^N Y_0, E R over the two Gaussians of (ΔW, I_(1,0)) (as in the weak chapter).
    """

    F0, F1 = so3.hat(np.array(SO3_F0)), so3.hat(np.array(SO3_F1))
    A = F0 + 0.5 * F1 @ F1
    h = T / n_steps
    z, w = np.polynomial.hermite_e.hermegauss(nodes)
    w = w / w.sum()
    z1, z2 = (g.ravel() for g in np.meshgrid(z, z, indexing="ij"))
    weights = np.outer(w, w).ravel()
    dW = np.sqrt(h) * z1
    I10 = 0.5 * h * (dW + np.sqrt(h) * z2 / np.sqrt(3.0))

    def times(M):  # Y -> M Y on component-major (9, nodes), rows of Y flattened row-major
        return lambda y: np.einsum("ij,jkp->ikp", M, y.reshape(3, 3, -1)).reshape(9, -1)

    eye = np.repeat(np.eye(3).reshape(9, 1), len(weights), axis=1)
    R = baselines.sri_scalar_noise(scheme, times(A), times(F1), eye, h, dW[None], I10[None])
    ER = (R * weights).sum(axis=1).reshape(3, 3)
    return np.linalg.matrix_power(ER, n_steps)


def weak_work_precision(levels, n_paths: int, *, T: float = 1.0, targets=(1e-2, 1e-3, 1e-4, 1e-5),
                        rounds: int = 3, seed: int = 0, ambient: bool = True, progress=None) -> WorkPrecision:
    """Projected cost per target weak error on the weak chapter's closed-form SO(3) problem.

    For gEM, gSRK1, gSRK1.5 (q = 2) and gSRK1.5 (closed form) — and, with ``ambient``, SRK1.5
    applied in the ambient 3 × 3 matrices — at every Δ = T 2^-ℓ: the exact bias by quadrature,
    the spread σ and the wall time of a run of ``n_paths`` paths (one core, median over
    interleaved rounds, first call excluded), and the projected cost of the N(Δ) paths that make
    the Monte Carlo half-width a third of the bias (module docstring). Per target ε, the cheapest
    point with bias ≤ ε (:func:`cheapest_schemes`).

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
        Include the ambient SRK1.5 (its bias by quadrature of the numpy baseline's step, which
        is the same scheme; its time from srkmk's compiled ambient solver).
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
            means = [quadrature_mean(sde, s, y0, T, 2**level) if s.form == "srkmk"
                     else _ambient_quadrature_mean(s.scheme, T, 2**level) for level in levels]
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
        need = [int(np.ceil((3 * 1.96 * sd / b) ** 2)) for sd, b in zip(sigma[label], bias[label])]
        results[label] = WeakMethodResult(
            label=label, path="compiled", scheme=s.scheme.name, form=s.form,
            q=s.truncation_for(1) if s.form == "srkmk" else None, weak_order=s.scheme.weak_order,
            levels=levels, dt=[T * 2.0**-level for level in levels], errors=bias[label], sigma=sigma[label],
            paths_needed=need, run_seconds=run_s, seconds=[t * n / n_paths for t, n in zip(run_s, need)],
            first_call_s=first[label])
    rows = cheapest_schemes(results, targets)
    return WorkPrecision(
        kind="weak", problem="SO(3) by left multiplication, m = 1, constant f_0, f_1 (closed-form mean)",
        n_paths=n_paths, seed=int(seed), T=float(T), levels=levels, targets=targets.tolist(), methods=results,
        cheapest=rows, rule=RULE.replace("mean error", "exact bias") + "; cost projected to N(Δ) paths",
        reference={"label": "exact mean exp(T(f0^ + f1^2/2)) y0; bias by 40 x 40-node Gauss-Hermite quadrature",
                   "level": None, "error_estimate": 0.0, "margin": None},
        rounds=rounds, machine={**machine(), "numba_cache": cache}, load=[load0, load_average()],
        wall_time_s=time.perf_counter() - start,
        notes={"paths_rule": "N = ceil((3 * 1.96 * sigma / bias)^2): Monte Carlo half-width = bias / 3",
               "f0": list(SO3_F0), "f1": list(SO3_F1)})
