"""Strong-convergence studies on shared Brownian paths (paper Eq. (6), MATH §7).

The strong error at step h is err(h) = E‖y_ref(T) − y_h(T)‖, estimated by the mean over
paths of the Euclidean norm. The order is the least-squares slope of log err against
log h; its uncertainty comes from a bootstrap over paths (resampling whole paths keeps
the correlation between step sizes that the shared paths induce).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths
from .integrate import Solver, simulate
from .sde import ManifoldSDE


def fit_order(dt: np.ndarray, errors: np.ndarray) -> float:
    """Least-squares slope of log(errors) against log(dt)."""
    return float(np.polyfit(np.log(dt), np.log(errors), 1)[0])


def bootstrap_orders(dt: np.ndarray, path_errors: np.ndarray, n_bootstrap: int = 2000, seed=12345) -> np.ndarray:
    """Fitted orders of ``n_bootstrap`` resamples of the paths.

    Parameters
    ----------
    dt : ndarray, shape (L,)
    path_errors : ndarray, shape (paths, L)
        ‖y_ref(T) − y_h(T)‖ per path and step size.
    """
    rng = np.random.default_rng(seed)
    n = path_errors.shape[0]
    counts = rng.multinomial(n, np.full(n, 1.0 / n), size=n_bootstrap)  # (B, paths)
    means = counts @ path_errors / n  # (B, L)
    x = np.log(dt) - np.log(dt).mean()
    logs = np.log(means)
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
    """

    label: str
    q: int | None
    dt: list
    errors: list
    errors_se: list
    order: float
    order_ci: list
    order_se: float


@dataclass
class ConvergenceStudy:
    """The result of :func:`strong_convergence`; ``to_dict``/``to_json`` for notebooks."""

    schemes: dict
    reference: str
    n_paths: int
    seed: int | None
    T: float
    levels: list
    ref_level: int
    levy_area: str | None = None
    n_terms: int | None = None

    def to_dict(self) -> dict:
        return asdict(self)

    def to_json(self, path) -> None:
        with open(path, "w") as fh:
            json.dump(self.to_dict(), fh, indent=2)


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
    levels = [int(level) for level in levels]
    if len(levels) < 2 or any(level < 0 for level in levels) or len(set(levels)) != len(levels):
        raise ValueError(f"`levels` must hold at least two distinct non-negative integers, got {levels!r}.")
    ref_level = check.positive_int("ref_level", ref_level)
    if max(levels) >= ref_level:
        raise ValueError(
            f"`ref_level` must exceed every level (max {max(levels)}), got {ref_level}; "
            "the reference must be finer than the solutions it judges."
        )
    if not isinstance(solvers, dict) or not solvers:
        raise ValueError(f"`solvers` must be a non-empty dict of label -> Solver, got {solvers!r}.")
    runs = [(reference, 2**ref_level)]
    keys = []
    for label, solver in solvers.items():
        for level in levels:
            runs.append((solver, 2**level))
            keys.append((label, level))
    brownian = BrownianPaths(n_paths, sde.n_noise, T, 2**ref_level, seed, levy_area=levy_area, n_terms=n_terms)
    finals = simulate(sde, y0, runs, brownian, **options)
    ref = finals[0].reshape(n_paths, -1)
    dt = np.array([T * 2.0**-level for level in levels])
    results = {}
    for label, solver in solvers.items():
        path_errors = np.stack(
            [np.linalg.norm(finals[1 + keys.index((label, level))].reshape(n_paths, -1) - ref, axis=1)
             for level in levels],
            axis=1,
        )
        errors = path_errors.mean(axis=0)
        boot = bootstrap_orders(dt, path_errors, n_bootstrap)
        results[label] = SchemeConvergence(
            label=label,
            q=solver.truncation_for(sde.n_noise) if solver.form == "srkmk" else None,
            dt=dt.tolist(),
            errors=errors.tolist(),
            errors_se=(path_errors.std(axis=0, ddof=1) / np.sqrt(n_paths)).tolist(),
            order=fit_order(dt, errors),
            order_ci=np.percentile(boot, [2.5, 97.5]).tolist(),
            order_se=float(boot.std(ddof=1)),
        )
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
    )
