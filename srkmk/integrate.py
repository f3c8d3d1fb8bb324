"""The driver: a simulation validated and planned once (:func:`plan_task`), then run chunk
by chunk (:mod:`srkmk._runner`); :func:`simulate` and :func:`solve` on top.

Shapes: states are ``(paths, *state_shape)``; trajectories are
``(steps + 1, paths, *state_shape)``. The step itself is :class:`srkmk.Solver` with its
planned :class:`srkmk.solver.Stepper`; the SRI step on Rⁿ is :func:`srkmk.sri.sri_step`.
"""
from __future__ import annotations

import numbers
from collections.abc import Callable

import numpy as np

from . import _validation as check
from ._runner import ChunkTask, available_cores, check_executor, default_chunk, run_chunks
from .brownian import BrownianPaths
from .sde import ManifoldSDE
from .solver import Solver


def _initial_state(y0, state_shape: tuple[int, ...], n_paths: int) -> np.ndarray:
    """``y0`` checked: one state (state_shape) for every path, or one per path."""
    y0 = check.real_array("y0", y0)
    if y0.shape == state_shape or y0.shape == (n_paths,) + state_shape:
        return y0
    raise ValueError(
        f"`y0` must have shape {state_shape} or (n_paths, *state_shape) = {(n_paths,) + state_shape}, "
        f"got {y0.shape}."
    )


def _check_runs(runs, n_steps: int) -> list[tuple[Solver, int]]:
    try:
        runs = list(runs)
    except TypeError:
        raise TypeError(f"`runs` must be a sequence of (Solver, n_steps) pairs, got {type(runs).__name__}.") from None
    if not runs:
        raise ValueError("`runs` must hold at least one (Solver, n_steps) pair, got none.")
    checked = []
    for run in runs:
        if not (isinstance(run, (tuple, list)) and len(run) == 2 and isinstance(run[0], Solver)):
            pair = isinstance(run, (tuple, list)) and len(run) == 2
            got = f"({type(run[0]).__name__}, {type(run[1]).__name__})" if pair else type(run).__name__
            raise TypeError(f"`runs` must hold (Solver, n_steps) pairs, got {got}; e.g. [(Solver('SRI2'), 2**8)].")
        steps = run[1]
        if isinstance(steps, bool) or not isinstance(steps, numbers.Integral) or steps < 1 or n_steps % steps:
            raise ValueError(
                f"`runs` must give each solver a number of steps that divides the Brownian path's {n_steps} "
                f"fine steps, got {steps!r}; use powers of two."
            )
        checked.append((run[0], steps))
    return checked


def plan_task(sde: ManifoldSDE, y0, runs, brownian: BrownianPaths, *, chunk_paths=None, workers=None,
              executor=None, save_trajectory: bool = False, reduce: Callable | None = None) -> ChunkTask:
    """Validate a simulation and plan it once: what every chunk of paths then runs.

    Shared by :func:`simulate` and :func:`srkmk.expectation`; see :func:`simulate`.
    """
    if not isinstance(sde, ManifoldSDE):
        raise TypeError(f"`sde` must be a srkmk.ManifoldSDE, got {type(sde).__name__}.")
    if not isinstance(brownian, BrownianPaths):
        raise TypeError(
            f"`brownian` must be a srkmk.BrownianPaths, got {type(brownian).__name__}; e.g. "
            f"BrownianPaths(n_paths, {sde.n_noise}, T, n_steps, seed)."
        )
    if brownian.n_noise != sde.n_noise:
        raise ValueError(
            f"`brownian` has {brownian.n_noise} noise(s) but the SDE has m = {sde.n_noise}; "
            f"build it with n_noise={sde.n_noise}."
        )
    runs = _check_runs(runs, brownian.n_steps)
    if not isinstance(save_trajectory, bool):
        raise TypeError(f"`save_trajectory` must be True or False, got {save_trajectory!r}.")
    state = _initial_state(y0, sde.state_shape, brownian.n_paths)
    sde.check_state("y0", state)
    check_executor(executor)
    factors = [brownian.n_steps // steps for _, steps in runs]
    m = sde.n_noise
    if chunk_paths is None and executor is not None:
        chunk_paths = default_chunk(runs, brownian.n_paths, executor)
    elif chunk_paths is None:  # at most 1000 paths, and at least one chunk per worker
        n_workers = available_cores() if workers is None else check.positive_int("workers", workers)
        chunk_paths = min(1000, -(-brownian.n_paths // n_workers))
    chunk_paths = check.positive_int("chunk_paths", chunk_paths)
    block = block_steps(brownian.n_steps, max(factors), chunk_paths * (3 * m + 2 * m * m))
    task = ChunkTask(sde, state, runs, brownian, block, chunk_paths, save_trajectory, reduce)
    sde.check_maps(task.initial_states(range(min(4, brownian.n_paths))))
    return task


def block_steps(fine_steps: int, coarsest_factor: int, doubles_per_step: int, budget: int = 2**18) -> int:
    """Fine steps per block: a multiple of ``coarsest_factor`` that divides ``fine_steps``,
    at most about ``budget`` doubles of increments per block (but at least one coarse step).

    The default, 2 MB of increments, keeps a block in the caches between drawing it and the
    kernel reading it, and its arrays small enough to be reused rather than mapped afresh per
    solve. Blocks never change a result."""
    coarse_steps = fine_steps // coarsest_factor
    target = max(coarsest_factor, min(4096, budget // max(doubles_per_step, 1)))
    best = 1
    for d in range(1, coarse_steps + 1):
        if coarse_steps % d == 0 and d * coarsest_factor <= target:
            best = d
    return best * coarsest_factor


def simulate(
    sde: ManifoldSDE,
    y0,
    runs,
    brownian: BrownianPaths,
    *,
    chunk_paths: int | None = None,
    workers: int | None = None,
    executor=None,
    progress=False,
    save_trajectory: bool = False,
) -> list[np.ndarray]:
    """Integrate several ``(solver, n_steps)`` runs on the same Brownian paths.

    The increments are drawn once, on the path's fine grid, block by block in time and
    chunk by chunk over paths, and aggregated exactly to each run's grid (Chen's relation,
    Lévy areas included), so memory stays at O(chunk_paths × m² × block) and the results
    are bit-identical for any ``chunk_paths``, ``workers`` or ``executor``: every path has
    its own random stream and is integrated by the same arithmetic.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape or (n_paths, *state_shape)
    runs : sequence of (Solver, int)
        Each solver with its number of steps; every n_steps must divide ``brownian.n_steps``.
    brownian : BrownianPaths
        The paths (n_paths, T, fine grid, seed, Lévy-area method).
    chunk_paths : int, optional
        Paths integrated together; bounds memory. Default: at most 1000, and small enough
        that every worker gets a chunk.
    workers : int, optional
        Threads that run chunks in parallel in this process (compiled kernels release the
        GIL). Default: the number of cores this process may use.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Run the chunks there instead, shipping the planned task once per worker.
    progress : bool, "terminal" or text stream
        Show a text progress bar (tqdm) on stderr (True), on the terminal that started the
        process ("terminal": in a Jupyter kernel, outside the notebook), or on the stream.
    save_trajectory : bool
        Return whole trajectories instead of final states.

    Returns
    -------
    list of ndarray
        Per run, the final states (n_paths, *state_shape), or with ``save_trajectory``
        the trajectories (n_steps + 1, n_paths, *state_shape).
    """
    task = plan_task(sde, y0, runs, brownian, chunk_paths=chunk_paths, workers=workers, executor=executor,
                     save_trajectory=save_trajectory)
    pieces = run_chunks(task, workers=workers, executor=executor, progress=progress)
    if len(task.chunks()) == 1:  # one chunk holds every path: its arrays are the results
        ((_, chunk),) = pieces
        return list(chunk)
    results = []
    for steps in (brownian.n_steps // f for f in task.factors):
        results.append(np.empty(((steps + 1,) if save_trajectory else ()) + (brownian.n_paths,) + sde.state_shape))
    for paths, chunk in pieces:
        for out, value in zip(results, chunk):
            if save_trajectory:
                out[:, paths.start:paths.stop] = value
            else:
                out[paths.start:paths.stop] = value
    return results


def solve(sde: ManifoldSDE, y0, T: float, h: float, solver: Solver | None = None, *, n_paths: int = 1, seed=0,
          levy_area: str = "mr", n_terms: int | None = None, **options) -> np.ndarray:
    """Solve ``sde`` on [0, T] with step ``h``.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape or (n_paths, *state_shape)
    T, h : float
        Final time and step; T must be a whole multiple of h.
    solver : Solver, optional
        Defaults to ``Solver("SRIW1")`` (gSRK1.5, SRKMK, default q) for one noise and
        ``Solver("SRI2")`` (gSRK1) for several.
    n_paths, seed, levy_area, n_terms
        The Brownian paths, as in :class:`BrownianPaths` (on the grid of step h).
    **options
        ``chunk_paths``, ``workers``, ``executor``, ``progress``, ``save_trajectory`` as in
        :func:`simulate`.

    Returns
    -------
    ndarray
        Final states (n_paths, *state_shape), or the trajectory
        (T/h + 1, n_paths, *state_shape) with ``save_trajectory=True``.
    """
    if not isinstance(sde, ManifoldSDE):
        raise TypeError(f"`sde` must be a srkmk.ManifoldSDE, got {type(sde).__name__}.")
    steps = check.n_steps(T, h)
    if solver is None:
        solver = Solver("SRIW1" if sde.n_noise == 1 else "SRI2")
    if not isinstance(solver, Solver):
        raise TypeError(f"`solver` must be a Solver, got {type(solver).__name__}; e.g. Solver('SRIW1').")
    brownian = BrownianPaths(n_paths, sde.n_noise, T, steps, seed, levy_area=levy_area, n_terms=n_terms)
    return simulate(sde, y0, [(solver, steps)], brownian, **options)[0]
