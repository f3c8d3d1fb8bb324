"""The generic SRI step, the SRKMK step (Algorithm 3.1) and the driver.

Shapes: states are ``(paths, *state_shape)``, algebra elements ``(paths, d)``,
increments ``(paths, m)``; trajectories are ``(steps + 1, paths, *state_shape)``.
The driver loops over time steps only; every operation is vectorised over paths.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths, coarsen
from .sde import ManifoldSDE
from .tableaux import SRITableau, get_scheme

#: Default dexp⁻¹ truncation index per scheme, chosen from measurement (MATH §4 and the
#: truncation chapter): q = 0 keeps orders 0.5 and 1, but order 1.5 needs q = 2.
DEFAULT_Q = {"EM": 0, "SRI2": 0, "SRIW1": 2}


def _weighted(b: np.ndarray, w) -> np.ndarray:
    """Σ_k b[..., k] w[:, k]: diffusion (paths, D, m) times noise weights (paths, m) or a scalar."""
    if b.shape[-1] == 1:
        return b[..., 0] * w
    return (b @ w[:, :, None])[..., 0]


def _accumulate(total: np.ndarray, term: np.ndarray, x: np.ndarray) -> np.ndarray:
    """total + term, in place unless ``total`` is still the step's input ``x``."""
    if total is x:
        return x + term
    total += term
    return total


def sri_step(
    tableau: SRITableau,
    drift: Callable,
    diffusion: Callable,
    x: np.ndarray,
    h: float,
    dW: np.ndarray,
    I10: np.ndarray | None = None,
    at_x: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """One step of an SRI scheme (Rößler 2010) for dX = a(X) dt + b(X) dW.

    Parameters
    ----------
    tableau : SRITableau
    drift : callable ``(paths, D) -> (paths, D)``
    diffusion : callable ``(paths, D) -> (paths, D, m)``
    x : ndarray, shape (paths, D)
    h : float
    dW, I10 : ndarray, shape (paths, m)
        ΔW and I_(1,0) on this step (I10 only for schemes that use it).
    at_x : (a(x), b(x)), optional
        The coefficients at x, if the caller has them cheaply (SRKMK at Ω = 0).

    Returns
    -------
    ndarray, shape (paths, D)
    """
    # Stages (i = 1..s, j < i):
    #   H0_i = X + Σ_j A0_ij a(H0_j) h + Σ_j B0_ij b(H1_j) I_(1,0)/h
    #   H1_i = X + Σ_j A1_ij a(H0_j) h + Σ_j B1_ij b(H1_j) √h
    t = tableau
    sqrt_h = float(np.sqrt(h))
    ax, bx = at_x if at_x is not None else (None, None)
    a_vals: list[np.ndarray | None] = [None] * t.stages
    b_vals: list[np.ndarray | None] = [None] * t.stages
    i10_over_h = I10 / h if I10 is not None else None
    if "I10" in t.random_variables and I10 is None:
        raise ValueError(f"`I10` is required by scheme {t.name!r}; pass I_(1,0) increments.")

    def stage(entries, noise):
        value = x
        for j, A, B in entries:
            if A:
                value = _accumulate(value, (A * h) * a_vals[j], x)
            if B:
                value = _accumulate(value, _weighted(b_vals[j], B * noise), x)
        return value

    for i in range(t.stages):
        if t.needs_a[i]:
            if t.h0_is_x[i]:
                if ax is None:
                    ax = drift(x)
                a_vals[i] = ax
            else:
                a_vals[i] = drift(stage(t.h0_entries[i], i10_over_h))
        if t.needs_b[i]:
            if t.h1_is_x[i]:
                if bx is None:
                    bx = diffusion(x)
                b_vals[i] = bx
            else:
                b_vals[i] = diffusion(stage(t.h1_entries[i], sqrt_h))  # B1 ≠ 0 only for m = 1
    # X' = X + Σ α_i a(H0_i) h + Σ (β1_i ΔW + β2_i I_(1,1)/√h + β3_i I_(1,0)/h + β4_i I_(1,1,1)/h) b(H1_i)
    # with I_(1,1) = (ΔW² − h)/2 and I_(1,1,1) = (ΔW³ − 3hΔW)/6 (scalar noise); the noise
    # weights of all stages are formed at once, (stages, paths, m).
    weights = None
    for k, beta in t.beta_terms:
        if k == 0:
            noise = dW
        elif k == 1:
            noise = (dW * dW - h) / (2.0 * sqrt_h)
        elif k == 2:
            noise = i10_over_h
        else:
            noise = (dW * dW - 3.0 * h) * dW / (6.0 * h)
        if weights is None:
            weights = beta * noise
        else:
            weights += beta * noise
    out = x
    for i, alpha in enumerate(t.alpha.tolist()):
        if alpha:
            out = _accumulate(out, (alpha * h) * a_vals[i], x)
        if t.has_noise[i]:
            out = _accumulate(out, _weighted(b_vals[i], weights[i]), x)
    return out


_SHORT_NAMES = {"EM": "EM", "SRI2": "SRK1", "SRIW1": "SRK1.5"}


@dataclass(frozen=True)
class Solver:
    """How to integrate an SDE on a manifold.

    Attributes
    ----------
    scheme : str or SRITableau
        ``"EM"``, ``"SRI2"`` (strong order 1) or ``"SRIW1"`` (strong order 1.5).
    form : {"srkmk", "ambient"}
        ``"srkmk"``: Algorithm 3.1, the SRI step in the Lie algebra followed by the
        action, so the solution stays on M. ``"ambient"``: the SRI step applied directly
        to the ambient coefficients of Eq. (1).
    q : int, None or "default"
        dexp⁻¹ truncation index for ``"srkmk"``; None is the closed form and
        ``"default"`` is :data:`DEFAULT_Q` for the scheme.
    ito_correction : bool
        Include ½ Σ Dg_i[g_i] in the Lie-algebra drift (MATH §2). ``False`` is the
        paper-literal Eq. (5), which converges to a different process; use it only to
        show that.
    """

    scheme: str | SRITableau = "SRIW1"
    form: str = "srkmk"
    q: int | None | str = "default"
    ito_correction: bool = True

    def __post_init__(self):
        object.__setattr__(self, "scheme", get_scheme(self.scheme))
        if self.form not in ("srkmk", "ambient"):
            raise ValueError(f"`form` must be 'srkmk' or 'ambient', got {self.form!r}.")
        if self.q != "default":
            check.truncation_index(self.q)
        if not isinstance(self.ito_correction, bool):
            raise ValueError(f"`ito_correction` must be True or False, got {self.ito_correction!r}.")
        if self.form == "ambient" and not self.ito_correction:
            raise ValueError(
                "`ito_correction=False` applies to form='srkmk' only; the ambient form always solves Eq. (1)."
            )

    @property
    def truncation(self) -> int | None:
        """The dexp⁻¹ truncation index actually used (None: closed form)."""
        return DEFAULT_Q.get(self.scheme.name, 2) if self.q == "default" else self.q

    @property
    def label(self) -> str:
        """Short name in the paper's style: gEM, gSRK1, gSRK1.5 (SRKMK) or SRK1 (ambient)."""
        name = _SHORT_NAMES.get(self.scheme.name, self.scheme.name)
        return ("g" + name) if self.form == "srkmk" else name

    def stepper(self, sde: ManifoldSDE) -> Callable:
        """The step map ``(y, h, dW, I10) -> y_next`` for ``sde``; y is (paths, *state_shape)."""
        tableau = self.scheme
        tableau.check_noise(sde.n_noise)
        if self.form == "srkmk":
            q, correction, act = self.truncation, self.ito_correction, sde.action.act
            dim = sde.action.algebra.dim

            def srkmk_step(y, h, dW, I10):
                # Algorithm 3.1: one SRI step for Ω from Ω = 0, then y_{n+1} = λ(Ω_1, y_n).
                lie = sde.lie_algebra_sde(y, q, correction)
                x = np.zeros((y.shape[0], dim))
                omega = sri_step(tableau, lie.drift, lie.diffusion, x, h, dW, I10, at_x=lie.at_zero())
                return act(omega, y)

            return srkmk_step

        shape, m = sde.state_shape, sde.n_noise
        size = int(np.prod(shape))

        def drift(x):
            return sde.ambient_drift(x.reshape((-1,) + shape)).reshape(-1, size)

        def diffusion(x):
            return sde.ambient_diffusion(x.reshape((-1,) + shape)).reshape(-1, size, m)

        def ambient_step(y, h, dW, I10):
            return sri_step(tableau, drift, diffusion, y.reshape(-1, size), h, dW, I10).reshape(y.shape)

        return ambient_step


def _block_steps(fine_steps: int, coarsest_factor: int, target: int = 4096) -> int:
    """Fine steps per block: a multiple of ``coarsest_factor`` that divides ``fine_steps``."""
    coarse_steps = fine_steps // coarsest_factor
    best = 1
    for d in range(1, coarse_steps + 1):
        if coarse_steps % d == 0 and d * coarsest_factor <= max(target, coarsest_factor):
            best = d
    return best * coarsest_factor


def _initial_state(y0, state_shape: tuple[int, ...], n_paths: int) -> np.ndarray:
    y0 = check.finite_array("y0", y0)
    if y0.shape == state_shape:
        return np.broadcast_to(y0, (n_paths,) + state_shape).copy()
    if y0.shape == (n_paths,) + state_shape:
        return y0.copy()
    raise ValueError(
        f"`y0` must have shape {state_shape} or (n_paths, *state_shape) = {(n_paths,) + state_shape}, "
        f"got {y0.shape}."
    )


def simulate(
    sde: ManifoldSDE,
    y0,
    T: float,
    runs,
    *,
    n_paths: int = 1,
    seed=0,
    chunk_paths: int = 1000,
    save_trajectory: bool = False,
) -> list[np.ndarray]:
    """Integrate several ``(solver, n_steps)`` runs on the same Brownian paths.

    The increments are drawn once, on the finest grid (the largest ``n_steps``), block
    by block in time and chunk by chunk over paths, and aggregated exactly to each
    run's grid, so memory stays at O(chunk_paths × block) and the results do not
    depend on ``chunk_paths``.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape or (n_paths, *state_shape)
    T : float
        Final time.
    runs : sequence of (Solver, int)
        Each solver with its number of steps; every n_steps must divide the largest.
    n_paths : int
    seed : int, SeedSequence, Generator or None
    chunk_paths : int
        Paths integrated together (vectorised); bounds memory.
    save_trajectory : bool
        Return whole trajectories instead of final states.

    Returns
    -------
    list of ndarray
        Per run, the final states (n_paths, *state_shape), or with ``save_trajectory``
        the trajectories (n_steps + 1, n_paths, *state_shape).
    """
    T = check.positive_float("T", T)
    n_paths = check.positive_int("n_paths", n_paths)
    chunk_paths = check.positive_int("chunk_paths", chunk_paths)
    runs = list(runs)
    if not runs:
        raise ValueError("`runs` must hold at least one (Solver, n_steps) pair, got none.")
    for solver, steps in runs:
        if not isinstance(solver, Solver):
            raise ValueError(f"`runs` must hold (Solver, n_steps) pairs, got {solver!r}.")
        check.positive_int("n_steps", steps)
    fine_steps = max(steps for _, steps in runs)
    for _, steps in runs:
        if fine_steps % steps:
            raise ValueError(
                f"every run's `n_steps` must divide the finest {fine_steps}, got {steps}; use powers of two."
            )
    state = _initial_state(y0, sde.state_shape, n_paths)
    steppers = [solver.stepper(sde) for solver, _ in runs]
    factors = [fine_steps // steps for _, steps in runs]
    block = _block_steps(fine_steps, max(factors))
    brownian = BrownianPaths(n_paths, sde.n_noise, T, fine_steps, seed)
    h_fine = brownian.h

    results = []
    for steps in (steps for _, steps in runs):
        shape = ((steps + 1,) if save_trajectory else ()) + state.shape
        results.append(np.empty(shape))
    for start in range(0, n_paths, chunk_paths):
        paths = range(start, min(start + chunk_paths, n_paths))
        ys = [state[start:paths.stop].copy() for _ in runs]
        counters = [0] * len(runs)
        if save_trajectory:
            for out, y in zip(results, ys):
                out[0, start:paths.stop] = y
        for dW_fine, I10_fine in brownian.blocks(paths, block):
            for r, (step, factor) in enumerate(zip(steppers, factors)):
                dW, I10 = coarsen(dW_fine, I10_fine, h_fine, factor)
                h = h_fine * factor
                y = ys[r]
                for n in range(dW.shape[0]):
                    y = step(y, h, dW[n], I10[n])
                    if save_trajectory:
                        results[r][counters[r] + n + 1, start:paths.stop] = y
                counters[r] += dW.shape[0]
                ys[r] = y
        if not save_trajectory:
            for out, y in zip(results, ys):
                out[start:paths.stop] = y
    return results


def solve(sde: ManifoldSDE, y0, T: float, h: float, solver: Solver | None = None, **options) -> np.ndarray:
    """Solve ``sde`` on [0, T] with step ``h``.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape or (n_paths, *state_shape)
    T, h : float
        Final time and step; T must be a whole multiple of h.
    solver : Solver, optional
        Defaults to ``Solver("SRIW1")``: gSRK1.5 (SRKMK) with the default q.
    **options
        ``n_paths``, ``seed``, ``chunk_paths``, ``save_trajectory`` as in :func:`simulate`.

    Returns
    -------
    ndarray
        Final states (n_paths, *state_shape), or the trajectory
        (T/h + 1, n_paths, *state_shape) with ``save_trajectory=True``.
    """
    steps = check.n_steps(T, h)
    solver = Solver() if solver is None else solver
    if not isinstance(solver, Solver):
        raise ValueError(f"`solver` must be a Solver, got {solver!r}; e.g. Solver('SRIW1').")
    return simulate(sde, y0, T, [(solver, steps)], **options)[0]
