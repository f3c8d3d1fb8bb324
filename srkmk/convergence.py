"""Strong-convergence studies on shared Brownian paths (paper Eq. (6)), and how to report them.

The strong error at step h is err(h) = E‖y_ref(T) − y_h(T)‖, estimated by the mean over
paths of the Euclidean norm. The order is the least-squares slope of log err against
log h; its uncertainty comes from a bootstrap over paths (resampling whole paths keeps
the correlation between step sizes that the shared paths induce).

The record, its table and plot and the rule that judges an order (:func:`srkmk.studies.verdict`) are
shared with the weak studies (:mod:`srkmk.studies`). A study judges a paper's claim only when
asked to (``rule="claim"``); by default it compares each order with its tableau's
(``rule="tableau"``: "consistent" or "inconsistent").
"""
from __future__ import annotations

import textwrap
import time
import warnings
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths
from .integrate import simulate
from .sde import ManifoldSDE
from .solver import Solver
from .studies import (SchemeRecord, StudyRecord, check_levels, check_reference_level, check_rule, fit_order,
                      slopes, step_sizes)

__all__ = ["ConvergenceStudy", "SchemeConvergence", "bootstrap_orders", "path_errors", "strong_convergence"]


def path_errors(reference: np.ndarray, finals) -> np.ndarray:
    """The strong error ‖y_ref(T) − y_Δ(T)‖ on every path, the Euclidean norm of the flattened state.

    Parameters
    ----------
    reference : array, shape (paths, *state_shape)
        The reference's final states.
    finals : sequence of L arrays, each of shape (paths, *state_shape)
        Final states on the same Brownian paths, e.g. one per step size.

    Returns
    -------
    ndarray, shape (paths, L)
    """
    ref = np.asarray(reference).reshape(len(reference), -1)
    return np.stack([np.linalg.norm(np.asarray(y).reshape(len(ref), -1) - ref, axis=1) for y in finals], axis=1)


def bootstrap_orders(dt: np.ndarray, path_errors: np.ndarray, n_bootstrap: int = 2000, seed=12345) -> np.ndarray:
    """Fitted orders of ``n_bootstrap`` resamples of the paths.

    Parameters
    ----------
    dt : ndarray, shape (L,)
    path_errors : ndarray, shape (paths, L)
        ‖y_ref(T) − y_h(T)‖ per path and step size.
    n_bootstrap : int
    seed : int, SeedSequence, Generator or None
    """
    dt = step_sizes(dt)
    path_errors = check.real_array("path_errors", path_errors, ndim=2)
    if path_errors.shape[1] != len(dt) or path_errors.shape[0] < 1 or (path_errors < 0).any():
        raise ValueError(
            f"`path_errors` must be non-negative, of shape (paths, {len(dt)}), one column per step size in `dt`, "
            f"got shape {path_errors.shape}."
        )
    n_bootstrap = check.positive_int("n_bootstrap", n_bootstrap)
    rng = np.random.default_rng(check.seed_sequence(seed))
    n = path_errors.shape[0]
    counts = rng.multinomial(n, np.full(n, 1.0 / n), size=n_bootstrap)  # (B, paths)
    means = counts @ path_errors / n  # (B, L)
    return slopes(dt, means)


@dataclass
class SchemeConvergence(SchemeRecord):
    """Strong errors of one solver over step sizes, with the fitted order.

    Attributes
    ----------
    label : str
    q : int or None
        dexp⁻¹ truncation index used (None: closed form).
    dt : list of float, length L
    errors : list of float
        Mean strong error per step size.
    errors_se : list of float
        Standard error of each mean (path-to-path spread / √paths).
    order : float
        Least-squares slope of log errors against log dt.
    order_ci : [float, float]
        95% bootstrap interval of the order over paths.
    order_se : float
        Bootstrap standard deviation of the order.
    expected : float
        The scheme's strong order (its tableau's claim).
    form : {"srkmk", "ambient"}
        The solver's form (q applies to "srkmk" only).
    rule : {"tableau", "claim", "control"}
        How :attr:`verdict` judges the order (:func:`srkmk.studies.verdict`).
    """

    label: str
    q: int | None
    dt: list
    errors: list
    errors_se: list
    order: float
    order_ci: list
    order_se: float
    expected: float
    form: str = "srkmk"
    rule: str = "tableau"

    @classmethod
    def of(cls, label: str, solver: Solver, dt, path_errors, *, n_noise: int = 1,
           n_bootstrap: int = 2000, rule: str = "tableau") -> SchemeConvergence:
        """Mean errors, their standard errors, the fitted order and its bootstrap interval.

        ``path_errors`` (paths, L) are the per-path errors at the step sizes ``dt`` (L,), e.g.
        against an exact solution on the same paths; ``solver`` supplies q and the tableau's
        order; ``rule`` says how :attr:`verdict` judges it.
        """
        rule = check_rule(rule)
        check.instance("solver", solver, Solver, "srkmk.Solver('SRI2')")
        return cls.from_errors(label, dt, path_errors, solver.scheme.strong_order, form=solver.form,
                               q=solver.truncation_for(n_noise) if solver.form == "srkmk" else None,
                               n_bootstrap=n_bootstrap, rule=rule)

    @classmethod
    def from_errors(cls, label: str, dt, path_errors, expected: float, *, form: str = "ambient",
                    q: int | None = None, n_bootstrap: int = 2000, rule: str = "tableau") -> SchemeConvergence:
        """:meth:`of` for a scheme that is not an srkmk :class:`Solver` (e.g. a baseline), judged
        against the order ``expected``."""
        rule = check_rule(rule)
        boot = bootstrap_orders(dt, path_errors, n_bootstrap)
        dt, path_errors = np.asarray(dt, dtype=float), np.asarray(path_errors, dtype=float)
        errors = path_errors.mean(axis=0)
        return cls(
            label=label,
            q=q,
            dt=dt.tolist(),
            errors=errors.tolist(),
            errors_se=(path_errors.std(axis=0, ddof=1) / np.sqrt(path_errors.shape[0])).tolist(),
            order=fit_order(dt, errors),
            order_ci=np.percentile(boot, [2.5, 97.5]).tolist(),
            order_se=float(boot.std(ddof=1)),
            expected=float(expected),
            form=form,
            rule=rule,
        )

    def bars(self):
        """±1.96 standard errors of each mean error; every level is fitted."""
        return 1.96 * np.array(self.errors_se), np.ones(len(self.dt), dtype=bool)

    def cells(self) -> dict:
        q = "—" if self.form == "ambient" else ("closed form" if self.q is None else str(self.q))
        return {"$q$": q, r"error at finest $\Delta$": f"{self.errors[-1]:.2e}"}


@dataclass
class ConvergenceStudy(StudyRecord):
    """The result of :func:`strong_convergence` (a :class:`srkmk.studies.StudyRecord`).

    Besides the shared fields it records ``ref_level``, the level of the reference run, and
    ``warnings``, the messages of the warnings the run raised (with ``warnings="record"``).
    """

    ref_level: int | None = None
    warnings: dict | None = None

    error_label = r"strong error $E\,\|y_{\mathrm{ref}}(T) - y_\Delta(T)\|$"
    order_label = "fitted order"

    def warning_summary(self, width: int = 72) -> str:
        """The recorded RuntimeWarnings as text: how many, and the most frequent message wrapped
        at ``width`` columns."""
        if self.warnings is None:
            return "warnings were not recorded (pass record_warnings=True)"
        if not self.warnings:
            return "no RuntimeWarnings"
        message = max(self.warnings, key=self.warnings.get)
        return f"{sum(self.warnings.values())} RuntimeWarnings, e.g.:\n" + textwrap.fill(message, width)


def strong_convergence(
    sde: ManifoldSDE,
    y0,
    T: float,
    solvers: dict,
    levels,
    reference: Solver,
    ref_level: int,
    *,
    n_paths: int = 100,
    seed: int = 0,
    levy_area: str = "mr",
    n_terms: int | None = None,
    n_bootstrap: int = 2000,
    rule: str = "tableau",
    record_warnings: bool = False,
    **options,
) -> ConvergenceStudy:
    """Strong errors of several solvers at :math:`Δ = T 2^{-ℓ}` against a reference on the same paths.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape
    T : float
    solvers : dict of label -> Solver
    levels : sequence of int
        Step sizes :math:`Δ = T 2^{-ℓ}`, each ℓ < ``ref_level``.
    reference : Solver
        Run with :math:`Δ = T 2^{-r}`, r = ``ref_level``, on the same Brownian paths.
    ref_level : int
    n_paths, seed, chunk_paths
        As in :func:`srkmk.simulate`; results do not depend on ``chunk_paths``.
    n_bootstrap : int
        Resamples for the order's uncertainty.
    rule : {"tableau", "claim", "control"}
        How each scheme's :attr:`~SchemeConvergence.verdict` judges its order
        (:func:`srkmk.studies.verdict`): ``"tableau"`` (the default) compares it with the tableau's order
        ("consistent"/"inconsistent"); pass ``"claim"`` only when a paper claims these orders for
        this problem ("reproduces"/"does not reproduce"), and ``"control"`` for a negative control.
    record_warnings : bool
        Catch every RuntimeWarning the run raises (e.g. a truncated dexp⁻¹ series evaluated
        outside its radius) and record the messages with their counts in
        :attr:`ConvergenceStudy.warnings` instead of showing them;
        :meth:`ConvergenceStudy.warning_summary` prints them.

    Returns
    -------
    ConvergenceStudy
    """
    levels = check_levels(levels)
    rule = check_rule(rule)
    record_warnings = check.flag("record_warnings", record_warnings)
    ref_level = check_reference_level(levels, ref_level)
    if not isinstance(solvers, dict) or not solvers or not all(isinstance(s, Solver) for s in solvers.values()):
        raise TypeError(f"`solvers` must be a non-empty dict of label -> Solver, got {solvers!r}.")
    if not isinstance(reference, Solver):
        raise TypeError(f"`reference` must be a Solver, got {reference!r}; e.g. Solver('SRIW1', q=None).")
    n_bootstrap = check.positive_int("n_bootstrap", n_bootstrap)
    if n_bootstrap < 100:
        raise ValueError(f"`n_bootstrap` must be at least 100 for a 95% interval, got {n_bootstrap}.")
    runs = [(reference, 2**ref_level)]
    keys = []
    for label, solver in solvers.items():
        for level in levels:
            runs.append((solver, 2**level))
            keys.append((label, level))
    if not isinstance(sde, ManifoldSDE):
        raise TypeError(f"`sde` must be a srkmk.ManifoldSDE, got {type(sde).__name__}.")
    brownian = BrownianPaths(n_paths, sde.n_noise, T, 2**ref_level, seed, levy_area=levy_area, n_terms=n_terms)
    start = time.perf_counter()
    if record_warnings:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            finals = simulate(sde, y0, runs, brownian, **options)
        recorded = {}
        for w in caught:
            if issubclass(w.category, RuntimeWarning):
                recorded[str(w.message)] = recorded.get(str(w.message), 0) + 1
            else:  # only RuntimeWarnings are recorded; show the others as usual
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    else:
        finals = simulate(sde, y0, runs, brownian, **options)
        recorded = None
    wall_time = time.perf_counter() - start
    dt = np.array([T * 2.0**-level for level in levels])
    results = {}
    for label, solver in solvers.items():
        errors = path_errors(finals[0], [finals[1 + keys.index((label, level))] for level in levels])
        results[label] = SchemeConvergence.of(label, solver, dt, errors, n_noise=sde.n_noise,
                                              n_bootstrap=n_bootstrap, rule=rule)
    return ConvergenceStudy(
        schemes=results,
        reference=reference.label,
        n_paths=n_paths,
        seed=seed if isinstance(seed, int) else None,
        T=float(T),
        levels=levels,
        ref_level=ref_level,
        levy_area=brownian.levy_area,
        n_terms=brownian.n_terms,
        wall_time_s=wall_time,
        warnings=recorded,
    )
