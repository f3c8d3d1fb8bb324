"""Strong-convergence studies on shared Brownian paths (paper Eq. (6)), and how to report them.

The strong error at step h is err(h) = E‖y_ref(T) − y_h(T)‖, estimated by the mean over
paths of the Euclidean norm. The order is the least-squares slope of log err against
log h; its uncertainty comes from a bootstrap over paths (resampling whole paths keeps
the correlation between step sizes that the shared paths induce).

One rule decides whether a measured order reproduces a claimed one (:func:`verdict`): the
95% interval of the fitted order must lie within ±0.1 of the claim.
"""
from __future__ import annotations

import numbers
import time
from dataclasses import asdict, dataclass

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths
from .integrate import simulate
from .solver import Solver
from .sde import ManifoldSDE


#: Half-width of the band around a claimed order within which the whole 95% interval of a
#: measured order must lie for the claim to count as reproduced.
ORDER_TOLERANCE = 0.1


def verdict(order_ci, claim: float, tolerance: float = ORDER_TOLERANCE) -> str:
    """"reproduces" if the interval ``order_ci`` lies within ``claim ± tolerance``,
    "does not reproduce" if it lies wholly outside, and "inconclusive" if it straddles an edge."""
    ci = check.real_array("order_ci", order_ci)
    if ci.shape != (2,) or ci[0] > ci[1]:
        raise ValueError(f"`order_ci` must be an interval [low, high] with low <= high, got {order_ci!r}.")
    lo, hi = ci
    if isinstance(claim, bool) or not isinstance(claim, numbers.Real) or not np.isfinite(claim):
        raise ValueError(f"`claim` must be a finite real order, got {claim!r}.")
    tolerance = check.positive_float("tolerance", tolerance)
    if claim - tolerance <= lo and hi <= claim + tolerance:
        return "reproduces"
    if hi < claim - tolerance or lo > claim + tolerance:
        return "does not reproduce"
    return "inconclusive"


def _positive_series(name: str, values, length: int | None = None) -> np.ndarray:
    """``values`` checked: a 1-d array of positive finite numbers (of ``length``)."""
    values = check.real_array(name, values, ndim=1)
    if length is not None and values.shape != (length,):
        raise ValueError(f"`{name}` must have one entry per step size in `dt` ({length}), got shape {values.shape}.")
    if not (values > 0).all():
        raise ValueError(f"`{name}` must be positive to fit a slope in log-log scale, got {values.tolist()}.")
    return values


def _step_sizes(dt) -> np.ndarray:
    dt = _positive_series("dt", dt)
    if len(set(dt.tolist())) < 2:
        raise ValueError(f"`dt` must hold at least two distinct step sizes, got {dt.tolist()}.")
    return dt


def fit_order(dt: np.ndarray, errors: np.ndarray) -> float:
    """Least-squares slope of log(errors) against log(dt); both (L,), positive."""
    dt = _step_sizes(dt)
    errors = _positive_series("errors", errors, len(dt))
    return float(np.polyfit(np.log(dt), np.log(errors), 1)[0])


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
    dt = _step_sizes(dt)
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


def slopes(dt: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """Least-squares slopes of log(errors[b]) against log(dt) for every row b of ``errors`` (B, L)."""
    x = np.log(dt) - np.log(dt).mean()
    logs = np.log(errors)
    return (logs - logs.mean(axis=1, keepdims=True)) @ x / (x @ x)


@dataclass
class SchemeConvergence:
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

    @classmethod
    def of(cls, label: str, solver: Solver, dt, path_errors, *, n_noise: int = 1,
           n_bootstrap: int = 2000) -> SchemeConvergence:
        """Mean errors, their standard errors, the fitted order and its bootstrap interval.

        ``path_errors`` (paths, L) are the per-path errors at the step sizes ``dt`` (L,), e.g.
        against an exact solution on the same paths; ``solver`` supplies q and the claim.
        """
        check.instance("solver", solver, Solver, "srkmk.Solver('SRI2')")
        boot = bootstrap_orders(dt, path_errors, n_bootstrap)
        dt, path_errors = np.asarray(dt, dtype=float), np.asarray(path_errors, dtype=float)
        errors = path_errors.mean(axis=0)
        return cls(
            label=label,
            q=solver.truncation_for(n_noise) if solver.form == "srkmk" else None,
            dt=dt.tolist(),
            errors=errors.tolist(),
            errors_se=(path_errors.std(axis=0, ddof=1) / np.sqrt(path_errors.shape[0])).tolist(),
            order=fit_order(dt, errors),
            order_ci=np.percentile(boot, [2.5, 97.5]).tolist(),
            order_se=float(boot.std(ddof=1)),
            expected=solver.scheme.strong_order,
            form=solver.form,
        )

    @property
    def verdict(self) -> str:
        """:func:`verdict` of the fitted order against ``expected``."""
        return verdict(self.order_ci, self.expected)


@dataclass
class ConvergenceStudy:
    """The result of :func:`strong_convergence`.

    ``table()`` and ``plot()`` report it; ``to_dict()`` records it (with every parameter, the
    Lévy-area method and its number of terms), for :func:`srkmk.save_json`.
    """

    schemes: dict
    reference: str
    n_paths: int
    seed: int | None
    T: float
    levels: list
    ref_level: int
    levy_area: str | None = None
    n_terms: int | None = None
    wall_time_s: float | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    def table(self, claims: dict | None = None) -> str:
        """A Markdown table: scheme, q, claimed order, fitted order [95% CI], error at the
        finest step, and the :func:`verdict` (``claims`` overrides the schemes' own orders)."""
        return studies_table({"": self}, claims)

    def plot(self, ax=None, slopes: bool = True):
        """Errors against Δ on log axes, ±1.96 standard errors, and dotted reference slopes
        at each scheme's claimed order; returns the matplotlib Axes."""
        import matplotlib.pyplot as plt  # deferred: matplotlib is heavy and needed only to plot

        ax = plt.subplots(figsize=(6.4, 4.4))[1] if ax is None else ax
        for res in self.schemes.values():
            dt, err = np.array(res.dt), np.array(res.errors)
            line = ax.errorbar(dt, err, yerr=1.96 * np.array(res.errors_se), marker="o", ms=4, capsize=2,
                               label=f"{res.label}: {res.order:.2f}")[0]
            if slopes:
                ax.plot(dt, err[0] * (dt / dt[0]) ** res.expected, ":", color=line.get_color(), lw=1)
        return _log_axes(ax, r"strong error $E\,\|y_{\mathrm{ref}}(T) - y_\Delta(T)\|$",
                        "fitted order (dotted: claimed slope)")


def _log_axes(ax, ylabel: str, legend_title: str):
    """Finish a convergence plot: log–log axes against the step size Δ, grid and legend."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("step size Δ")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, title=legend_title, title_fontsize=8)
    return ax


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
    **options,
) -> ConvergenceStudy:
    """Strong errors of several solvers at Δ = T 2^-ℓ against a reference on the same paths.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape
    T : float
    solvers : dict of label -> Solver
    levels : sequence of int
        Step sizes Δ = T 2^-ℓ, each ℓ < ``ref_level``.
    reference : Solver
        Run with Δ = T 2^-ref_level on the same Brownian paths.
    ref_level : int
    n_paths, seed, chunk_paths
        As in :func:`srkmk.simulate`; results do not depend on ``chunk_paths``.
    n_bootstrap : int
        Resamples for the order's uncertainty.

    Returns
    -------
    ConvergenceStudy
    """
    levels = _levels(levels)
    ref_level = check.positive_int("ref_level", ref_level)
    if max(levels) >= ref_level:
        raise ValueError(
            f"`ref_level` must exceed every one of `levels` (max {max(levels)}), got {ref_level}; "
            "the reference must be finer than the solutions it judges."
        )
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
    finals = simulate(sde, y0, runs, brownian, **options)
    wall_time = time.perf_counter() - start
    ref = finals[0].reshape(n_paths, -1)
    dt = np.array([T * 2.0**-level for level in levels])
    results = {}
    for label, solver in solvers.items():
        path_errors = np.stack(
            [np.linalg.norm(finals[1 + keys.index((label, level))].reshape(n_paths, -1) - ref, axis=1)
             for level in levels],
            axis=1,
        )
        results[label] = SchemeConvergence.of(label, solver, dt, path_errors, n_noise=sde.n_noise,
                                              n_bootstrap=n_bootstrap)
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
    )


_COLUMNS = ("scheme", "q", "claim", "fitted order [95% CI]", "error at finest Δ", "verdict")


def studies_table(studies: dict, claims: dict | None = None) -> str:
    """One Markdown table of several studies, with a first column naming each study (the keys
    of ``studies``; omitted when the only key is ""). ``claims`` maps scheme labels to the order
    to judge them against, overriding each scheme's own claim."""
    if not isinstance(studies, dict) or not all(isinstance(s, ConvergenceStudy) for s in studies.values()):
        raise TypeError(f"`studies` must be a dict of name -> ConvergenceStudy, got {studies!r}.")
    if claims is not None and not isinstance(claims, dict):
        raise TypeError(f"`claims` must be a dict of scheme label -> claimed order, or None; got {claims!r}.")
    named = list(studies) != [""]
    columns = (("study",) if named else ()) + _COLUMNS
    rows = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for name, study in studies.items():
        for label, res in study.schemes.items():
            claim = res.expected if claims is None or label not in claims else claims[label]
            q = "—" if res.form == "ambient" else ("closed form" if res.q is None else str(res.q))
            lo, hi = res.order_ci
            cells = ([name] if named else []) + [
                label, q, f"{claim:g}", f"{res.order:.3f} [{lo:.3f}, {hi:.3f}]", f"{res.errors[-1]:.2e}",
                verdict(res.order_ci, claim)]
            rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _levels(levels) -> list[int]:
    """Validate step-size levels: at least two distinct integers ℓ ≥ 0 (Δ = T 2^-ℓ)."""
    if isinstance(levels, (str, bytes)) or not hasattr(levels, "__iter__"):
        raise TypeError(f"`levels` must be a sequence of integers ℓ (steps T 2^-ℓ), got {levels!r}; e.g. range(3, 9).")
    levels = list(levels)
    for level in levels:
        if isinstance(level, bool) or not isinstance(level, numbers.Integral) or level < 0:
            raise ValueError(
                f"`levels` must hold non-negative integers ℓ (steps T 2^-ℓ), got {level!r} in {levels!r}; "
                "e.g. levels=range(3, 9)."
            )
    levels = [int(level) for level in levels]
    if len(levels) < 2 or len(set(levels)) != len(levels):
        raise ValueError(f"`levels` must hold at least two distinct integers, got {levels!r}.")
    return levels
