"""The ambient stochastic Heun scheme: the baseline that micromagnetics codes use.

For the Stratonovich SDE dy = F_0(y) dt + Σ_k F_k(y) ∘ dW_k, whose Itô form is srkmk's Eq. (1)
with F_i(y) = λ_*(f_i(y))(y), one step of the stochastic Heun (trapezoidal predictor–corrector)
scheme (Rümelin 1982, SIAM J. Numer. Anal. 19, 604; Kloeden & Platen 1992; used for the stochastic
LLG equation by García-Palacios & Lázaro 1998, Phys. Rev. B 58, 14937) is, with increments ΔW_k over a step h,

    ỹ      = y + F_0(y) h + Σ_k F_k(y) ΔW_k,
    y'     = y + ½ [F_0(y) + F_0(ỹ)] h + ½ Σ_k [F_k(y) + F_k(ỹ)] ΔW_k,

optionally followed by the renormalisation y' ← |y_0| y' / |y'| that keeps a moment on its sphere.
Heun converges to the Stratonovich solution with strong order 1 for commutative noise and
strong order ½ otherwise, since it uses no Lévy areas (Rümelin 1982; Clark & Cameron 1980 show
that no scheme using only ΔW can do better). Renormalisation does not change that.

The scheme is numpy, vectorised over paths, with a Python loop over time steps only: the best
honest version of "integrate the ambient equation and project", not a compiled kernel. It reads
the same Brownian increments as srkmk (:meth:`srkmk.BrownianPaths.blocks`, which never change
ΔW with the Lévy-area method), so errors are measured on shared paths.

Shapes are paths first: states (paths, *state_shape), trajectories (steps + 1, paths, *state_shape).
"""
from __future__ import annotations

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths
from .convergence import SchemeConvergence, path_errors
from .integrate import block_steps, simulate
from .sde import ManifoldSDE
from .solver import Solver
from .studies import check_levels, check_reference_level

def _fields(sde: ManifoldSDE, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F_0(y) (paths, D) and [F_1 … F_m](y) (paths, D, m) of the flattened states y (paths, D)."""
    shape = (y.shape[0],) + sde.state_shape
    ys = y.reshape(shape)
    drift = sde.vector_field(sde.f0, ys).reshape(y.shape)
    noise = sde.ambient_diffusion(ys).reshape(y.shape + (sde.n_noise,))
    return drift, noise


def heun_step(sde: ManifoldSDE, y: np.ndarray, h: float, dW: np.ndarray) -> np.ndarray:
    """One stochastic Heun step of the flattened states y (paths, D) with increments dW (paths, m)."""
    a, b = _fields(sde, y)
    predictor = y + a * h + np.einsum("pdk,pk->pd", b, dW)
    a2, b2 = _fields(sde, predictor)
    return y + 0.5 * (a + a2) * h + 0.5 * np.einsum("pdk,pk->pd", b + b2, dW)


def stochastic_heun(sde: ManifoldSDE, y0, brownian: BrownianPaths, n_steps: int | None = None, *,
         renormalise: bool = False, save_trajectory: bool = False) -> np.ndarray:
    """Integrate ``sde`` in its Stratonovich form with the ambient stochastic Heun scheme.

    Parameters
    ----------
    sde : ManifoldSDE
        Its ambient Stratonovich fields F_i(y) = λ_*(f_i(y))(y) are used.
    y0 : array, shape state_shape or (n_paths, *state_shape)
    brownian : BrownianPaths
        The paths; the same object given to :func:`srkmk.simulate` gives the same ΔW.
    n_steps : int, optional
        Steps of Heun over [0, T]; must divide ``brownian.n_steps``. Default: the fine grid.
    renormalise : bool
        After every step rescale each state to the Euclidean norm of its initial value (on S²:
        m ← m / |m|), as micromagnetics codes do.
    save_trajectory : bool
        Return the whole trajectory instead of the final states.

    Returns
    -------
    ndarray
        Final states (n_paths, *state_shape), or the trajectory (n_steps + 1, n_paths, *state_shape).
    """
    check.instance("sde", sde, ManifoldSDE, "srkmk.models.llg.llg_sde()")
    check.instance("brownian", brownian, BrownianPaths, "srkmk.BrownianPaths(100, 3, 1.0, 1024)")
    if brownian.n_noise != sde.n_noise:
        raise ValueError(f"`brownian` must have the SDE's {sde.n_noise} noises, got n_noise={brownian.n_noise}.")
    n_steps = brownian.n_steps if n_steps is None else check.positive_int("n_steps", n_steps)
    if brownian.n_steps % n_steps:
        raise ValueError(f"`n_steps` must divide the path's n_steps={brownian.n_steps}, got {n_steps}.")
    renormalise = check.flag("renormalise", renormalise)
    save_trajectory = check.flag("save_trajectory", save_trajectory)
    P, shape = brownian.n_paths, sde.state_shape
    y0 = check.real_array("y0", y0)
    if y0.shape not in (shape, (P,) + shape):
        raise ValueError(f"`y0` must have shape {shape} or (n_paths, *state_shape) = {(P,) + shape}, got {y0.shape}.")
    y = np.array(np.broadcast_to(y0, (P,) + shape), dtype=float).reshape(P, -1)
    radius = np.linalg.norm(y, axis=1, keepdims=True)
    if renormalise and not (radius > 0).all():
        raise ValueError("`y0` must be nonzero on every path to renormalise to its norm.")
    factor = brownian.n_steps // n_steps
    trajectory = np.empty((n_steps + 1, P, y.shape[1])) if save_trajectory else None
    if save_trajectory:
        trajectory[0] = y
    n = 0
    block = block_steps(brownian.n_steps, factor, 2 * P * sde.n_noise)
    for grids in brownian.blocks(range(P), block, (factor,), areas=False):
        inc = grids[factor]
        with np.errstate(over="ignore", invalid="ignore"):  # a blow-up is reported below, per block
            for j in range(inc.steps):
                y = heun_step(sde, y, inc.h, inc.dW[:, j])
                if renormalise:
                    y *= radius / np.linalg.norm(y, axis=1, keepdims=True)
                n += 1
                if save_trajectory:
                    trajectory[n] = y
        if not np.isfinite(y).all():
            bad = int(np.count_nonzero(~np.isfinite(y).all(axis=1)))
            raise ValueError(
                f"Heun produced NaN or inf on {bad} path(s) by step {n} with h = {inc.h:g}; use a smaller step."
            )
    if save_trajectory:
        return trajectory.reshape((n_steps + 1, P) + shape)
    return y.reshape((P,) + shape)


def heun_convergence(sde: ManifoldSDE, y0, T: float, levels, reference: Solver, ref_level: int, *,
                     n_paths: int = 100, seed=0, renormalise: bool = True, levy_area: str = "mr",
                     claim: float = 0.5, label: str | None = None, n_bootstrap: int = 2000,
                     rule: str = "claim") -> SchemeConvergence:
    """Strong errors of Heun at Δ = T 2^-ℓ against an srkmk reference on the same Brownian paths.

    The paths are those of :func:`srkmk.strong_convergence` with the same ``n_paths``, ``T``,
    ``ref_level``, ``seed`` and ``levy_area``, so the result can sit in the same study.

    Parameters
    ----------
    sde, y0, T, levels, reference, ref_level, n_paths, seed, levy_area, n_bootstrap
        As in :func:`srkmk.strong_convergence`.
    renormalise : bool
        As in :func:`stochastic_heun`.
    claim : float
        The order the result is judged against (its ``expected``): ½ for non-commutative noise.
    label : str, optional
        Default "Heun (renormalised)" or "Heun".
    rule : str
        How the order is judged against ``claim`` (:func:`srkmk.studies.verdict`); "claim" by default,
        since ½ is the literature's order for Heun on non-commutative noise.

    Returns
    -------
    SchemeConvergence
        With ``form="ambient"`` and ``q=None``; mean errors, standard errors, the fitted order
        and its 95% bootstrap interval over paths.
    """
    check.instance("sde", sde, ManifoldSDE, "srkmk.models.llg.llg_sde()")
    check.instance("reference", reference, Solver, "srkmk.Solver('SRI2')")
    levels = check_levels(levels)
    ref_level = check_reference_level(levels, ref_level)
    claim = check.positive_float("claim", claim)
    brownian = BrownianPaths(n_paths, sde.n_noise, T, 2**ref_level, seed, levy_area=levy_area)
    ref = simulate(sde, y0, [(reference, 2**ref_level)], brownian)[0]
    finals = [stochastic_heun(sde, y0, brownian, 2**level, renormalise=renormalise) for level in levels]
    dt = np.array([float(T) * 2.0**-level for level in levels])
    return SchemeConvergence.from_errors(label or ("Heun (renormalised)" if renormalise else "Heun"), dt,
                                         path_errors(ref, finals), claim, n_bootstrap=n_bootstrap, rule=rule)
