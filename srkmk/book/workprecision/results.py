"""The work–precision records, their tables and plots, and the rule that picks the cheapest scheme.

:class:`MethodResult` (strong) and :class:`WeakMethodResult` (weak) hold one method's errors and
times over its steps; :class:`WorkPrecision` holds a study and renders it; :func:`cheapest_schemes`
applies :data:`RULE`.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from types import SimpleNamespace

import numpy as np

from ... import _validation as check
from ..records import duration_text
from ..weak_checks import paths_for_accuracy

#: How the cheapest scheme per ε is chosen.
RULE = ("the cheapest measured (scheme, step) whose mean error is at most ε (median time over "
        "rounds; no interpolation between measured steps)")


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
        rows = ["| $\\varepsilon$ | cheapest | $\\Delta$ | time | its error | runner-up | runner-up's time / cheapest's |",
                "|---|---|---|---|---|---|---|"]
        for row in self.cheapest:
            eps = _latex_power(row["eps"])
            if not row["resolved"]:
                rows.append(f"| {eps} | not resolved by the reference | | | | | |")
            elif row["label"] is None:
                rows.append(f"| {eps} | no measured point reaches it | | | | | |")
            else:
                ratio = (f"{row['runner_up_seconds'] / row['seconds']:.2f}" if row["runner_up"] else "")
                rows.append(f"| {eps} | {row['label']} | $2^{{-{row['level']}}}$ | {duration_text(row['seconds'])} "
                            f"| {row['error']:.2e} | {row['runner_up'] or '—'} | {ratio} |")
        return "\n".join(rows)

    def setting(self) -> str:
        """One Markdown paragraph: the machine, the load, the timing protocol and the reference."""
        mach = self.machine
        load = " → ".join("n/a" if v is None else f"{v:.1f}" for v in self.load)
        text = (f"Measured on {mach['cpu']} ({mach['cores']} cores usable, one worker used), 1-minute load "
                f"average {load} over the study ({self.wall_time_s:.0f} s), numba cache {mach['numba_cache']} at "
                f"the start; times are medians of {self.rounds} interleaved rounds, first calls excluded. "
                "Absolute times are this machine's; ratios travel better. The last column is the time of the "
                "runner-up, the second cheapest scheme at its own cheapest step, over the cheapest's.")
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
        ax = plt.subplots()[1] if ax is None else ax   # size: the style's (srkmk.book.STYLE)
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

    def legend(self, fig, ncol: int = 3):
        """One legend for the figure, below the axes in ``ncol`` columns, so that all its
        entries read at the page's width (the figure grows downwards, not sideways)."""
        handles, labels = fig.axes[0].get_legend_handles_labels()
        title = ("colour: scheme; line: implementation (solid: compiled, dashed: numpy path, "
                 "dotted: numpy baseline)") if self.kind == "strong" else "compiled"
        return fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                          ncol=min(ncol, len(labels)), title=title)


def _latex_power(x: float) -> str:
    exponent = np.log10(x)
    if abs(exponent - round(exponent)) < 1e-9:
        return f"$10^{{{int(round(exponent))}}}$"
    return f"{x:g}"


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
        The paths of the accuracy ε = 2 · bias that the step reaches under the weak budget,
        N = :func:`srkmk.book.weak_checks.paths_for_accuracy` (σ, 2 · bias).
    run_seconds : list of float
        Median wall time of a run of ``n_paths`` paths (over the rounds), seconds.
    seconds : list of float
        The projected cost of those N paths, run_seconds × N / n_paths, seconds on one core.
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


def cheapest_weak(methods: dict, targets: Sequence[float], n_paths: int) -> list[dict]:
    """Per target weak accuracy ε, the cheapest measured (method, level) under the weak budget.

    A step reaches ε when its exact bias is at most ε/2; it is priced at the N paths of
    :func:`srkmk.book.weak_checks.paths_for_accuracy` (σ, ε) of its measured spread σ, at its
    measured time per path (``run_seconds / n_paths``). Then :func:`cheapest_schemes` picks the
    cheapest. ``methods`` maps labels to :class:`WeakMethodResult`; the rows are those of
    :class:`WorkPrecision`, with ``error`` the bias and ``seconds`` the projected cost for ε.
    """
    targets = check.real_array("targets", targets, ndim=1)
    rows = []
    for eps in targets.tolist():
        priced = {label: SimpleNamespace(
            levels=res.levels, dt=res.dt, errors=res.errors,
            seconds=[run * paths_for_accuracy(sd, eps) / n_paths for run, sd in zip(res.run_seconds, res.sigma)])
            for label, res in methods.items()}
        (row,) = cheapest_schemes(priced, [eps / 2])
        rows.append({**row, "eps": eps})
    return rows
