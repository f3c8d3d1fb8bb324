"""Exact weak errors without Monte Carlo, and the price of a weak accuracy.

Where one step's result is a smooth function of the step's Gaussians (ΔW, I_(1,0)) alone, its
mean is a two-dimensional Gauss–Hermite sum (:func:`srkmk.weak.gauss_hermite_increments`), exact
to rounding, and so is the mean after N independent steps. This module holds the book's
noise-free test problems (chapter 7):

* a matrix group with constant generators (:func:`quadrature_weak_error`), in SRKMK or ambient
  form, against E y(t) = exp(tA) y_0;
* geometric Brownian motion dX = aX dt + bX dW, X_0 = 1 (:func:`gbm_weak_error`), whose step
  is X_{n+1} = R X_n, against E X(t)^p = exp((pa + p(p−1)b²/2) t);
* the nonlinear SDE dX = −a² sin X cos³X dt + a cos²X dW with X(t) = arctan(aW_t + tan X_0)
  (Kloeden & Platen 1992, Sec. 4.4), one step (:func:`arctan_one_step_errors`),

and the cost model that turns a measured error constant into the work for a weak accuracy ε
(:func:`cost_plan`).
"""
from __future__ import annotations

import time

import numpy as np

from .. import _validation as check
from ..ensemble import expectation
from ..sde import ManifoldSDE
from ..solver import Solver
from ..sri import sri_step
from ..studies import local_slopes
from ..weak import gauss_hermite, gauss_hermite_increments, quadrature_mean
from .records import duration_text

#: One-step errors below this are the rounding of the 1600-node sums, not the scheme.
ROUNDING_FLOOR = 1e-12

#: The functionals of :func:`arctan_one_step_errors`.
SCALAR_FUNCTIONALS = {"x": lambda x: x, "x²": lambda x: x**2, "sin x": np.sin}


def quadrature_weak_error(sde: ManifoldSDE, solver: Solver, y0, generator, t: float, n_steps: int,
                          nodes: int = 40) -> float:
    """‖E y_N − E y(t)‖ (Frobenius) after ``n_steps`` steps of size t/N, without sampling error.

    ``sde`` is left multiplication on a matrix group with constant generators (as in
    :func:`srkmk.weak.quadrature_mean`) and ``generator`` (n, n) the matrix A = F_0 + ½ Σ F_k² of
    its mean, E y(t) = exp(tA) y_0; ``y0`` is (n, n).
    """
    from scipy.linalg import expm  # deferred: scipy is heavy

    generator = check.real_array("generator", generator)
    mean = quadrature_mean(sde, solver, y0, t, n_steps, nodes)
    if generator.shape != mean.shape:
        raise ValueError(f"`generator` must be the matrix A of E y(t) = exp(tA) y0, of shape {mean.shape}, "
                         f"got {generator.shape}.")
    return float(np.linalg.norm(mean - expm(t * generator) @ y0))


def above_floor(h, errors, floor: float = ROUNDING_FLOOR) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The one-step errors (L,) at steps ``h`` (L,) down to the first one below ``floor``, and the
    local slopes between them: returns h (K,), errors (K,) and slopes (K − 1,)."""
    h = np.asarray(h, dtype=float)
    errors = np.asarray(errors, dtype=float)
    small = errors < floor
    n = int(np.argmax(small)) if small.any() else len(errors)
    return h[:n], errors[:n], local_slopes(h[:n], errors[:n])


def monte_carlo_vs_exact(study, exact: dict) -> dict:
    """How far each Monte Carlo error of ``study`` (a :class:`srkmk.WeakStudy`) lies from the
    exact one: ``exact`` maps labels to exact errors (L,) at the study's levels; returns label ->
    ``{"quadrature": exact (L,), "deviation_in_half_widths": |MC − exact| / half-width (L,)}``."""
    out = {}
    for label, q in exact.items():
        res = study.schemes[label]
        if len(q) != len(res.errors):
            raise ValueError(f"`exact` must give one error per level of the study ({len(res.errors)}) for "
                             f"{label!r}, got {len(q)}.")
        q = [float(e) for e in q]
        out[label] = {"quadrature": q, "deviation_in_half_widths": [
            abs(e - qe) / w for e, qe, w in zip(res.errors, q, res.half_widths)]}
    return out


def comparison_table(study, comparison: dict, labels) -> str:
    """Markdown: per level Δ, the Monte Carlo error ± half-width and the exact error of each of
    ``labels`` (from :func:`monte_carlo_vs_exact`); unresolved levels are marked."""
    head = ["$\\Delta$"] + [f"{label}: {kind}" for label in labels for kind in ("Monte Carlo", "exact")]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, dt in enumerate(study.schemes[labels[0]].dt):
        row = [f"{dt:g}"]
        for label in labels:
            res = study.schemes[label]
            flag = "" if res.resolved[i] else " (not resolved)"
            row += [f"{res.errors[i]:.2e} ± {res.half_widths[i]:.1e}{flag}",
                    f"{comparison[label]['quadrature'][i]:.2e}"]
        rows.append("| " + " | ".join(row) + " |")
    return "\n".join(rows)


def _scalar_step(scheme: str, drift, diffusion, x0: float, h: float, nodes: int):
    """One step X_1 from ``x0`` at every node of the rule: weights (P,), X_1 (P,)."""
    weights, dW, I10 = gauss_hermite_increments(h, nodes)
    return weights, sri_step(scheme, drift, diffusion, x0 * np.ones((len(weights), 1)), h, dW, I10)[:, 0]


def gbm_weak_error(T: float, n_steps: int, power: int, *, a: float = 1.0, b: float = 1.0, scheme: str = "SRIW1",
                   nodes: int = 40) -> float:
    """|E X_N^p − E X(T)^p| for geometric Brownian motion dX = aX dt + bX dW, X_0 = 1, exactly.

    One step is X_{n+1} = R X_n with R a function of the step's Gaussians alone (the SDE is
    linear), so E X_N^p = (E R^p)^N, and E X(T)^p = exp((pa + p(p−1)b²/2) T).
    """
    n_steps = check.positive_int("n_steps", n_steps)
    power = check.positive_int("power", power)
    h = check.positive_float("T", T) / n_steps
    weights, R = _scalar_step(scheme, lambda x: a * x, lambda x: (b * x)[..., None], 1.0, h, nodes)
    rate = power * a + 0.5 * power * (power - 1) * b * b
    return float(abs((weights @ R**power) ** n_steps - np.exp(rate * T)))


def arctan_one_step_errors(h: float, *, a: float = 1.0, x0: float = 0.5, scheme: str = "SRIW1",
                           nodes: int = 40) -> dict:
    """One-step weak errors |E φ(X_1) − E φ(X(h))| of dX = −a² sin X cos³X dt + a cos²X dW.

    The numerical mean is the two-dimensional rule over (ΔW, I_(1,0)); the exact one a
    one-dimensional rule in W_h over X(h) = arctan(a W_h + tan x0). Returns a dict over
    :data:`SCALAR_FUNCTIONALS`, name -> error.
    """
    h = check.positive_float("h", h)

    def drift(x):
        return -a**2 * np.sin(x) * np.cos(x) ** 3

    def diffusion(x):
        return (a * np.cos(x) ** 2)[..., None]

    weights, X1 = _scalar_step(scheme, drift, diffusion, x0, h, nodes)
    z, w = gauss_hermite(nodes)
    X_h = np.arctan(a * np.sqrt(h) * z + np.tan(x0))  # exact, 1-D
    return {name: float(abs(weights @ phi(X1) - w @ phi(X_h))) for name, phi in SCALAR_FUNCTIONALS.items()}


# --- what a weak accuracy costs -------------------------------------------------------------------

#: How the book prices a weak accuracy ε, the bias plus the 95% Monte Carlo half-width of E φ
#: (chapters 7 and 9): each gets half.
WEAK_BUDGET = "bias <= eps/2, and N = ceil((2 * 1.96 * sigma / eps)^2) paths: 95% half-width 1.96 sigma / sqrt(N) = eps/2"


def paths_for_accuracy(sigma: float, eps: float) -> int:
    """The paths N = ⌈(2 · 1.96 σ / ε)²⌉ whose 95% Monte Carlo half-width 1.96 σ/√N is ε/2
    (:data:`WEAK_BUDGET`: the other half of ε is the bias's), for a spread σ ≥ 0 of φ."""
    return int(np.ceil((2 * 1.96 * sigma / check.positive_float("eps", eps)) ** 2))


def weak_costs(sde: ManifoldSDE, y0, solvers: dict, brownian, phi) -> dict:
    """Each solver's CPU time per path-step and the spread of φ, from one run on ``brownian``.

    Every solver runs alone on one thread (``workers=1``) over all of ``brownian``'s paths and
    steps, timed in CPU time (``time.process_time``), so that other processes on the machine do
    not inflate it. Returns label -> ``{"seconds_per_path_step", "sigma_phi", "mean_phi",
    "half_width_phi"}`` (σ_φ, E φ and its 95% half-width, for a scalar φ).
    """
    cost = {}
    for label, solver in solvers.items():
        start = time.process_time()           # CPU time, not wall time
        (stats,) = expectation(sde, y0, [(solver, brownian.n_steps)], brownian, phi, workers=1)
        seconds = time.process_time() - start
        cost[label] = {"seconds_per_path_step": seconds / (brownian.n_paths * brownian.n_steps),
                       "sigma_phi": float(np.sqrt(stats.variance[0])), "mean_phi": float(stats.mean[0]),
                       "half_width_phi": float(stats.half_width()[0])}
    return cost


def cost_plan(study, cost: dict, targets, T: float) -> list[tuple]:
    """The work to reach each weak accuracy ε in ``targets``, scheme by scheme.

    The error ε is split evenly (:data:`WEAK_BUDGET`): the bias C Δ^p = ε/2 fixes the number of steps T/Δ, with C and
    p fitted on the scheme's resolved levels of ``study`` (a :class:`srkmk.WeakStudy`, the
    measured order, not the claimed one), and the Monte Carlo half-width 1.96 σ_φ/√N = ε/2 fixes
    the number of paths N, with σ_φ the spread of φ itself. ``cost`` maps each label to
    ``{"seconds_per_path_step", "sigma_phi"}``; schemes without a fitted order are left out.

    Returns
    -------
    list of (ε, label, steps, paths, CPU-seconds)
    """
    plan = []
    for eps in targets:
        eps = check.positive_float("targets", eps)
        for label, res in study.schemes.items():
            if res.order is None:
                continue
            if label not in cost:
                raise ValueError(f"`cost` must have an entry for every fitted scheme, missing {label!r}.")
            ok = np.array(res.resolved)
            dt, err = np.array(res.dt)[ok], np.array(res.errors)[ok]
            p = res.order
            C = np.exp(np.mean(np.log(err) - p * np.log(dt)))        # e ≈ C Δ^p
            steps = int(np.ceil(T / (eps / (2 * C)) ** (1 / p)))     # bias ε/2
            N = paths_for_accuracy(cost[label]["sigma_phi"], eps)     # half-width ε/2
            plan.append((eps, label, steps, N, N * steps * cost[label]["seconds_per_path_step"]))
    return plan


def cheapest(plan: list[tuple], eps: float) -> tuple | None:
    """The row of ``plan`` (:func:`cost_plan`) with the least CPU time for accuracy ``eps``."""
    rows = [p for p in plan if p[0] == eps]
    return min(rows, key=lambda p: p[4]) if rows else None


def cost_table(plan: list[tuple]) -> str:
    """The plan of :func:`cost_plan` as a Markdown table, the cheapest scheme per ε in bold."""
    rows = [r"| $\varepsilon$ | scheme | steps $T/\Delta$ | paths $N$ | path-steps | CPU time |",
            "|---|---|---|---|---|---|"]
    for eps, label, steps, N, sec in plan:
        mark = " **(cheapest)**" if cheapest(plan, eps)[1] == label else ""
        rows.append(f"| {eps:g} | {label}{mark} | {steps:,} | {N:.2e} | {N * steps:.2e} | {duration_text(sec)} |")
    return "\n".join(rows)
