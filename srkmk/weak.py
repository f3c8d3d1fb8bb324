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

import numbers
import time
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from ._runner import run_chunks
from .brownian import BrownianPaths
from .levy import i10
from .studies import (SchemeRecord, StudyRecord, check_levels, check_rule, fit_order, local_slopes, slopes,
                      step_sizes)
from .ensemble import Statistics, check_functional, functional_values
from .integrate import plan_task
from .maps import AffineMaps
from .sde import ManifoldSDE
from .solver import NumpyStepper, Solver

#: A level counts as resolved when its error is at least this many half-widths.
RESOLUTION = 2.0


@dataclass
class WeakConvergence(SchemeRecord):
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
        The scheme's weak order (its tableau's claim).
    rule : {"tableau", "claim", "control"}
        How :attr:`verdict` judges the order (:func:`srkmk.studies.verdict`).
    """

    label: str
    dt: list
    errors: list
    half_widths: list
    resolved: list
    order: float | None
    order_ci: list | None
    expected: float
    rule: str = "tableau"

    def bars(self):
        """The 95% half-widths (capped below the error, for log axes) and the resolved levels."""
        err = np.array(self.errors)
        return np.minimum(np.array(self.half_widths), 0.999 * err), np.array(self.resolved, dtype=bool)

    def cells(self) -> dict:
        return {"levels resolved": f"{sum(self.resolved)} of {len(self.resolved)}"}


@dataclass
class WeakStudy(StudyRecord):
    """The result of :func:`weak_convergence` or :func:`noise_free_study` (a
    :class:`srkmk.studies.StudyRecord`); ``table()`` and ``plot()`` report it, ``to_dict()``
    records it (for :func:`srkmk.book.save_json`)."""

    error_label = r"weak error $|E\,\varphi(y_\Delta(T)) - E\,\varphi(y(T))|$"
    order_label = "fitted weak order (hollow: not resolved)"


def identity(y: np.ndarray) -> np.ndarray:
    """φ(y) = y: every entry of the state (paths, *state_shape), so E φ is the mean state."""
    return y


@dataclass(frozen=True)
class Component:
    """φ(y) = y[:, index]^power for states (paths, d): one component as a (paths, 1) array."""

    index: int
    power: int = 1

    def __call__(self, y: np.ndarray) -> np.ndarray:
        return y[:, self.index:self.index + 1] ** self.power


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
    rule: str = "tableau",
) -> WeakStudy:
    """Weak errors of several solvers at :math:`Δ = T 2^{-ℓ}`, with 95% half-widths and fitted orders.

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
    rule : {"tableau", "claim", "control"}
        How each scheme's verdict judges its order (:func:`srkmk.studies.verdict`): ``"tableau"`` (the
        default) against the tableau's weak order, "consistent" or "inconsistent"; pass
        ``"claim"`` when the orders are claimed in the literature for this problem.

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
    levels = sorted(check_levels(levels))  # coarse to fine
    rule = check_rule(rule)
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
    total = Statistics.merge(chunk for _, chunk in run_chunks(task, workers=workers, executor=executor,
                                                                progress=progress))
    wall = time.perf_counter() - start
    shown = levels if mode != "richardson" else levels[:-2]
    per_solver = len(shown)
    results = {}
    for i, (label, solver) in enumerate(solvers.items()):
        dt = [T * 2.0**-level for level in shown]
        stats = total[i * per_solver:(i + 1) * per_solver]
        errors, half, resolved, fitted, ci = _fit(dt, stats, 1.96, n_bootstrap, seed=12345 + i)
        results[label] = WeakConvergence(label, dt, errors.tolist(), half.tolist(), resolved.tolist(),
                                         fitted, ci, solver.scheme.weak_order, rule)
    return WeakStudy(results, description, n_paths, seed if isinstance(seed, int) else None, float(T), shown,
                     brownian.levy_area, brownian.n_terms, wall)


def noise_free_study(errors: dict, dt, expected: dict, levels, T: float, *,
                     reference: str = "exact value, by quadrature", rule: str = "tableau") -> WeakStudy:
    """A :class:`WeakStudy` from weak errors without Monte Carlo noise (e.g. by quadrature).

    Without sampling error the uncertainty of an order is how far the levels are from the
    asymptotic regime. So the order is fitted on the finer half of the levels, and its
    "interval" spans that fit and the local slope of the finest pair (:func:`local_slopes`);
    every level counts as resolved, with half-width 0.

    Parameters
    ----------
    errors : dict of label -> array (L,)
        Positive weak errors per step size, coarse to fine.
    dt : array (L,)
        The step sizes :math:`Δ = T 2^{-ℓ}`.
    expected : dict of label -> float
        Each scheme's tableau (or claimed) weak order.
    levels : sequence of int (L,)
        The levels ℓ.
    T : float
    reference : str
        What the errors were measured against.
    rule : {"tableau", "claim", "control"}
        As in :func:`weak_convergence`.
    """
    rule = check_rule(rule)
    if not isinstance(errors, dict) or not errors:
        raise TypeError(f"`errors` must be a non-empty dict of label -> weak errors, got {type(errors).__name__}.")
    if not isinstance(expected, dict) or not set(errors) <= set(expected) or not all(
            isinstance(expected[k], numbers.Real) and not isinstance(expected[k], bool) for k in errors):
        raise ValueError(f"`expected` must map every label of `errors` {sorted(errors)} to an order, "
                         f"got {expected!r}.")
    dt = step_sizes(dt)
    levels = check_levels(levels)
    T = check.positive_float("T", T)
    if len(levels) != len(dt):
        raise ValueError(f"`dt` must have one step size per level in `levels` ({len(levels)}), got {len(dt)}.")
    half, n = len(dt) // 2, len(dt)
    schemes = {}
    for label, err in errors.items():
        err = np.asarray(err, dtype=float)
        fine = fit_order(dt[half:], err[half:])
        ci = sorted([fine, float(local_slopes(dt, err)[-1])])
        schemes[label] = WeakConvergence(label, dt.tolist(), err.tolist(), [0.0] * n, [True] * n, fine, ci,
                                         float(expected[label]), rule)
    return WeakStudy(schemes, reference, 0, None, T, levels, None, None, 0.0)


def gauss_hermite(nodes: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Hermite nodes z (nodes,) and weights w (nodes,), Σ w = 1, for the expectation over
    one standard normal: E g(Z) ≈ Σ_i w_i g(z_i), exact for polynomials of degree < 2 nodes."""
    z, w = np.polynomial.hermite_e.hermegauss(check.positive_int("nodes", nodes))  # weight exp(−z²/2)
    return z, w / w.sum()


def gauss_hermite_increments(h: float, nodes: int = 40) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tensor Gauss–Hermite rule over one step's (ΔW, I_(1,0)) of a scalar Brownian motion.

    Returns weights (P,), ΔW (P, 1) and I_(1,0) (P, 1), P = nodes², so that
    E g(ΔW, I_(1,0)) ≈ Σ_p weights[p] g(ΔW[p], I_(1,0)[p]): ΔW = √h ξ and I_(1,0) from ξ and
    an independent ζ (:func:`srkmk.levy.i10`), each on the rule of :func:`gauss_hermite`.
    """
    h = check.positive_float("h", h)
    z, w = gauss_hermite(nodes)
    z1, z2 = (a.ravel() for a in np.meshgrid(z, z, indexing="ij"))
    dW = np.sqrt(h) * z1[:, None]
    return np.outer(w, w).ravel(), dW, i10(h, dW, z2[:, None])


def quadrature_mean(sde: ManifoldSDE, solver: Solver, y0, T: float, n_steps: int, nodes: int = 40) -> np.ndarray:
    """E[y_N] of a solver on a matrix group with constant generators, by quadrature.

    With f_0, f_1 constant and λ(Ω, Y) = exp(Ω) Y, one SRKMK step is Y_{n+1} = exp(Ω_1) Y_n
    with Ω_1 a function of the step's (ΔW, I_(1,0)) alone, independent of Y_n; an ambient step
    (``form="ambient"``) of dY = (F_0 + ½ F_1²) Y dt + F_1 Y dW is Y_{n+1} = R Y_n with R
    likewise a function of (ΔW, I_(1,0)) alone, because every stage is linear in Y. Either way
    the steps are independent, so E[Y_N] = (E M)^N Y_0 with M = exp(Ω_1) or R, the step taken
    from Y = I. The expectation over the two Gaussians is a tensor Gauss–Hermite rule with
    ``nodes**2`` points (:func:`gauss_hermite_increments`), exact to rounding for this smooth
    integrand (40 nodes: ~1e-15). This gives each scheme's weak error on the closed-form test of
    E[Y(T)] = exp(T (f_0 + ½ f_1²)) Y_0 without Monte Carlo noise.

    Parameters
    ----------
    sde : ManifoldSDE
        Left multiplication on a matrix group, one noise, constant maps (AffineMaps with L = 0).
    solver : Solver
        Of either form, "srkmk" or "ambient".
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
    y0 = check.real_array("y0", y0)
    if y0.shape != sde.state_shape:
        raise ValueError(f"`y0` must be one state of shape {sde.state_shape}, got {y0.shape}.")
    n_steps = check.positive_int("n_steps", n_steps)
    h = check.positive_float("T", T) / n_steps
    weights, dW, I10 = gauss_hermite_increments(h, nodes)
    base = np.broadcast_to(np.eye(sde.state_shape[0]), (len(weights),) + sde.state_shape)
    step = NumpyStepper(solver, sde).step(np.ascontiguousarray(base), h, dW, I10)  # M for every node
    M = np.einsum("p,pij->ij", weights, step)
    return np.linalg.matrix_power(M, n_steps) @ y0
