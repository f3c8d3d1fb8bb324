"""Weak-convergence studies: |E φ(y_h(T)) − E φ(y(T))| against h, with Monte Carlo error bars.

A weak study is a Monte Carlo estimate of a small bias: with N paths its statistical
half-width is about 1.96 σ/√N, and a level whose error is not clearly above it measures
noise, not the scheme. :func:`weak_convergence` therefore

* streams statistics from the workers (:func:`srkmk.expectation`'s exact merging), so N can be
  10⁶–10⁸ on a cluster with O(size of φ) memory on the client;
* estimates each level's error against an exact value, or — on the same Brownian paths, so
  that most of the noise cancels — against a finer reference run, or against a Richardson
  extrapolation of the solver's own two finest levels;
* flags every level whose error is below :data:`RESOLUTION` × its half-width, fits the order
  only on the others, and refuses (order None) when fewer than two remain.

For vector-valued φ the error is the Euclidean norm of the mean difference, and the
half-width z·√(Σ_j Var_j / N).
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from . import _validation as check
from ._runner import run_chunks
from .brownian import BrownianPaths
from .convergence import _levels, _log_axes, fit_order, slopes, verdict
from .ensemble import Statistics, check_functional, functional_values
from .integrate import plan_task
from .maps import AffineMaps
from .sde import ManifoldSDE
from .solver import Solver, Stepper

#: A level counts as resolved when its error is at least this many half-widths.
RESOLUTION = 2.0


@dataclass
class WeakConvergence:
    """Weak errors of one solver over step sizes, with the fitted order.

    Attributes
    ----------
    label : str
    dt, errors, half_widths : list of float
        Per level: Δ, the error estimate and its 95% Monte Carlo half-width.
    resolved : list of bool
        Whether error ≥ RESOLUTION × half-width; only resolved levels enter the fit.
    order : float or None
        Least-squares slope of log error against log Δ over the resolved levels (None when
        fewer than two are resolved).
    order_ci : [float, float] or None
        95% interval from a parametric bootstrap of the level means.
    expected : float
        The scheme's claimed weak order.
    """

    label: str
    dt: list
    errors: list
    half_widths: list
    resolved: list
    order: float | None
    order_ci: list | None
    expected: float

    @property
    def verdict(self) -> str:
        if self.order_ci is None:
            return "not resolved"
        return verdict(self.order_ci, self.expected)


@dataclass
class WeakStudy:
    """The result of :func:`weak_convergence`; ``table()`` and ``plot()`` report it, ``to_dict()``
    records it (for :func:`srkmk.save_json`)."""

    schemes: dict
    reference: str
    n_paths: int
    seed: int | None
    T: float
    levels: list
    levy_area: str | None
    n_terms: int | None
    wall_time_s: float

    def to_dict(self) -> dict:
        return asdict(self)

    def table(self) -> str:
        rows = ["| scheme | claim | fitted weak order [95% CI] | levels fitted | verdict |", "|---|---|---|---|---|"]
        for res in self.schemes.values():
            fitted = "–" if res.order is None else f"{res.order:.2f} [{res.order_ci[0]:.2f}, {res.order_ci[1]:.2f}]"
            rows.append(f"| {res.label} | {res.expected:g} | {fitted} | {sum(res.resolved)} of "
                        f"{len(res.resolved)} | {res.verdict} |")
        return "\n".join(rows)

    def plot(self, ax=None):
        """Errors with 95% half-widths on log axes; unresolved levels hollow; dotted claimed slopes."""
        import matplotlib.pyplot as plt  # deferred: matplotlib is heavy and needed only to plot

        ax = plt.subplots(figsize=(6.4, 4.4))[1] if ax is None else ax
        for res in self.schemes.values():
            dt, err, hw = (np.array(v) for v in (res.dt, res.errors, res.half_widths))
            ok = np.array(res.resolved)
            label = res.label + ("" if res.order is None else f": {res.order:.2f}")
            line = ax.errorbar(dt, err, yerr=np.minimum(hw, 0.999 * err), ls="-", marker="", capsize=2,
                               label=label)[0]
            ax.plot(dt[ok], err[ok], "o", color=line.get_color(), ms=5)
            ax.plot(dt[~ok], err[~ok], "o", mfc="none", color=line.get_color(), ms=5)
            if ok.any():
                anchor = np.flatnonzero(ok)[0]
                ax.plot(dt, err[anchor] * (dt / dt[anchor]) ** res.expected, ":", color=line.get_color(), lw=1)
        return _log_axes(ax, r"weak error $|E\,\varphi(y_\Delta(T)) - E\,\varphi(y(T))|$",
                        "fitted weak order (hollow: not resolved)")


class _WeakReduce:
    """Per chunk, the statistics of the per-path differences each level's error is the mean of."""

    def __init__(self, phi, mode, n_runs, exact, richardson):
        self.phi, self.mode, self.n_runs, self.exact, self.richardson = phi, mode, n_runs, exact, richardson

    def __call__(self, finals):
        values = [functional_values(self.phi, y, "the final states") for y in finals]
        if self.mode == "exact":
            return [Statistics.of(v - self.exact) for v in values]
        if self.mode == "reference":
            return [Statistics.of(v - values[-1]) for v in values[:-1]]
        out = []  # Richardson: per solver, R = (2^p φ(y_L) − φ(y_{L−1}))/(2^p − 1) from its two finest levels
        for first, n_levels, p in self.richardson:
            fine, coarse = values[first + n_levels - 1], values[first + n_levels - 2]
            extrapolated = (2.0**p * fine - coarse) / (2.0**p - 1.0)
            out += [Statistics.of(values[first + i] - extrapolated) for i in range(n_levels - 2)]
        return out


def _fit(dt, stats: list[Statistics], z: float, n_bootstrap: int, seed) -> tuple:
    means = np.array([s.mean.ravel() for s in stats])             # (L, K)
    se = np.array([np.sqrt(s.variance.ravel() / s.count) for s in stats])
    errors = np.linalg.norm(means, axis=1)
    half = z * np.sqrt((se**2).sum(axis=1))
    resolved = errors >= RESOLUTION * half
    if resolved.sum() < 2:
        return errors, half, resolved, None, None
    dt = np.asarray(dt)[resolved]
    rng = np.random.default_rng(seed)
    draws = means[resolved] + se[resolved] * rng.standard_normal((n_bootstrap,) + means[resolved].shape)
    boot = slopes(dt, np.linalg.norm(draws, axis=2))                   # (B,)
    return errors, half, resolved, fit_order(dt, errors[resolved]), np.percentile(boot, [2.5, 97.5]).tolist()


def weak_convergence(
    sde: ManifoldSDE,
    y0,
    T: float,
    solvers: dict,
    phi,
    levels,
    n_paths: int,
    *,
    exact=None,
    reference: Solver | None = None,
    ref_level: int | None = None,
    richardson: bool = False,
    seed=0,
    levy_area: str = "mr",
    n_terms: int | None = None,
    chunk_paths: int | None = None,
    workers: int | None = None,
    executor=None,
    progress=False,
    n_bootstrap: int = 2000,
) -> WeakStudy:
    """Weak errors of several solvers at Δ = T 2^-ℓ, with 95% half-widths and fitted orders.

    Parameters
    ----------
    sde, y0, T
    solvers : dict of label -> Solver
    phi : callable ``(paths, *state_shape) -> (paths, ...)``
        The functional; E φ(y(T)) is estimated.
    levels : sequence of int
    n_paths : int
        N, the Monte Carlo sample size.
    exact : array, optional
        The exact E φ(y(T)) (e.g. from a closed form).
    reference, ref_level : Solver and int, optional
        A finer run on the same paths; each level's error is the mean of φ(y_Δ) − φ(y_ref).
    richardson : bool
        Reference each solver by the Richardson extrapolation of its own two finest levels,
        (2^p φ(y_{Δ}) − φ(y_{2Δ}))/(2^p − 1) with p its claimed weak order; the errors are
        reported for the other levels.
    seed, levy_area, n_terms
        The Brownian paths (:class:`srkmk.BrownianPaths`).
    chunk_paths, workers, executor, progress
        As in :func:`srkmk.simulate`.
    n_bootstrap : int
        Draws of the parametric bootstrap of the order's interval.

    Returns
    -------
    WeakStudy
    """
    modes = [exact is not None, reference is not None or ref_level is not None, bool(richardson)]
    if sum(modes) != 1:
        raise ValueError("give exactly one reference: `exact=` (a value), `reference=` with `ref_level=` "
                         "(a finer run on the same paths), or `richardson=True`.")
    if not isinstance(solvers, dict) or not solvers or not all(isinstance(s, Solver) for s in solvers.values()):
        raise TypeError(f"`solvers` must be a non-empty dict of label -> Solver, got {solvers!r}.")
    check.instance("sde", sde, ManifoldSDE, "srkmk.auv_sde()")
    levels = sorted(_levels(levels))  # coarse to fine
    n_paths = check.positive_int("n_paths", n_paths)
    n_bootstrap = check.positive_int("n_bootstrap", n_bootstrap)
    fine = levels[-1]
    runs = [(solver, 2**level) for solver in solvers.values() for level in levels]
    if modes[1]:
        if not isinstance(reference, Solver):
            raise TypeError(f"`reference` must be a Solver, got {reference!r}.")
        ref_level = check.positive_int("ref_level", ref_level)
        if ref_level <= fine:
            raise ValueError(f"`ref_level` must exceed every one of `levels` (max {fine}), got {ref_level}.")
        runs.append((reference, 2**ref_level))
        fine, description = ref_level, f"{reference.label} at T 2^-{ref_level} on the same paths"
    elif modes[0]:
        exact = check.real_array("exact", exact)
        description = "exact value"
    else:
        if len(levels) < 4:
            raise ValueError(f"`richardson=True` needs at least 4 levels (2 to extrapolate, 2 to fit), got {levels}.")
        description = "Richardson extrapolation of each solver's two finest levels"
    brownian = BrownianPaths(n_paths, sde.n_noise, T, 2**fine, seed, levy_area=levy_area, n_terms=n_terms)
    blocks = [(i * len(levels), len(levels), solver.scheme.weak_order) for i, solver in enumerate(solvers.values())]
    mode = "exact" if modes[0] else ("reference" if modes[1] else "richardson")
    reduce = _WeakReduce(phi, mode, len(runs), exact, blocks)
    task = plan_task(sde, y0, runs, brownian, chunk_paths=chunk_paths, workers=workers, executor=executor,
                     reduce=reduce)
    value_shape = check_functional(phi, task)
    if exact is not None and exact.shape != value_shape:
        raise ValueError(f"`exact` must have the shape of one value of `phi`, {value_shape}, got {exact.shape}.")
    start = time.perf_counter()
    total = None
    for _, chunk in run_chunks(task, workers=workers, executor=executor, progress=progress):
        total = chunk if total is None else [a + b for a, b in zip(total, chunk)]
    wall = time.perf_counter() - start
    shown = levels if mode != "richardson" else levels[:-2]
    per_solver = len(shown)
    results = {}
    for i, (label, solver) in enumerate(solvers.items()):
        dt = [T * 2.0**-level for level in shown]
        stats = total[i * per_solver:(i + 1) * per_solver]
        errors, half, resolved, fitted, ci = _fit(dt, stats, 1.96, n_bootstrap, seed=12345 + i)
        results[label] = WeakConvergence(label, dt, errors.tolist(), half.tolist(), resolved.tolist(),
                                         fitted, ci, solver.scheme.weak_order)
    return WeakStudy(results, description, n_paths, seed if isinstance(seed, int) else None, float(T), shown,
                     brownian.levy_area, brownian.n_terms, wall)


def quadrature_mean(sde: ManifoldSDE, solver: Solver, y0, T: float, n_steps: int, nodes: int = 40) -> np.ndarray:
    """E[y_N] of an SRKMK solver on a matrix group with constant generators, by quadrature.

    With f_0, f_1 constant and λ(Ω, Y) = exp(Ω) Y, one step is Y_{n+1} = exp(Ω_1) Y_n with
    Ω_1 a function of the step's (ΔW, I_(1,0)) alone, independent of Y_n; the steps are
    independent, so E[Y_N] = (E exp Ω_1)^N Y_0. The expectation over the two Gaussians is a
    tensor Gauss–Hermite rule with ``nodes``² points, exact to rounding for this smooth
    integrand (40 nodes: ~1e-15). This gives each scheme's weak error on the closed-form
    test of E[Y(T)] = exp(T (f_0 + ½ f_1²)) Y_0 without Monte Carlo noise.

    Parameters
    ----------
    sde : ManifoldSDE
        Left multiplication on a matrix group, one noise, constant maps (AffineMaps with L = 0).
    solver : Solver
        A solver of the SRKMK form.
    y0 : array, shape (n, n)
    T : float
    n_steps : int
    nodes : int
        Gauss–Hermite points per Gaussian.

    Returns
    -------
    ndarray, shape (n, n)
    """
    check.instance("sde", sde, ManifoldSDE, "ManifoldSDE.affine(left_multiplication(so3), zeros((2, 3, 9)), c)")
    check.instance("solver", solver, Solver, "Solver('SRIW1')")
    maps = sde.compiled
    if (not isinstance(maps, AffineMaps) or maps.L.any() or sde.n_noise != 1
            or not sde.action.name.startswith("left multiplication")):
        raise ValueError(
            "`sde` must be left multiplication on a matrix group with one noise and constant maps "
            "(ManifoldSDE.affine with L = 0) for `quadrature_mean`."
        )
    if solver.form != "srkmk":
        raise ValueError(f"`solver` must be of the SRKMK form for `quadrature_mean`, got form={solver.form!r}.")
    y0 = check.real_array("y0", y0)
    if y0.shape != sde.state_shape:
        raise ValueError(f"`y0` must be one state of shape {sde.state_shape}, got {y0.shape}.")
    n_steps = check.positive_int("n_steps", n_steps)
    h = check.positive_float("T", T) / n_steps
    z, w = np.polynomial.hermite_e.hermegauss(check.positive_int("nodes", nodes))  # weight exp(−z²/2)
    w = w / w.sum()
    z1, z2 = (a.ravel() for a in np.meshgrid(z, z, indexing="ij"))
    weights = np.outer(w, w).ravel()
    dW = np.sqrt(h) * z1[:, None]
    I10 = 0.5 * h * (dW + np.sqrt(h) * z2[:, None] / np.sqrt(3.0))
    base = np.broadcast_to(np.eye(sde.state_shape[0]), (len(weights),) + sde.state_shape)
    step = Stepper(solver, sde).step(np.ascontiguousarray(base), h, dW, I10)  # exp(Ω_1) for every node
    M = np.einsum("p,pij->ij", weights, step)
    return np.linalg.matrix_power(M, n_steps) @ y0
