"""Running a planned simulation chunk by chunk: in this process, on threads, or on an executor.

A :class:`ChunkTask` holds everything a chunk of paths needs (the planned steppers, the
Brownian path, the initial states); :meth:`ChunkTask.run` integrates one chunk. The same
method runs serially, on threads (compiled kernels and numpy's random generators release
the GIL), on a ``concurrent.futures`` executor or on a dask cluster. Every path has its own
random stream and is integrated by the same arithmetic, so results are bit-identical
however the chunks are split, scheduled or completed.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths


@dataclass(frozen=True, eq=False)
class ChunkTask:
    """A planned simulation (built by :func:`srkmk.integrate.plan_task`).

    Attributes
    ----------
    steppers : list of Stepper
        One per run.
    factors : list of int
        Each run's coarsening ratio of the Brownian path's fine grid.
    brownian : BrownianPaths
    y0 : ndarray, shape state_shape or (n_paths, *state_shape)
        The initial state of every path, or one per path.
    block : int
        Fine steps per block of increments.
    I10, areas : bool
        Whether some run needs I_(1,0), the Lévy areas.
    chunk_paths : int
    save_trajectory : bool
    reduce : callable or None
        Applied to a chunk's results before they leave the worker (e.g. statistics).
    """

    steppers: list
    factors: list
    brownian: BrownianPaths
    y0: np.ndarray
    block: int
    I10: bool
    areas: bool
    chunk_paths: int
    save_trajectory: bool
    reduce: Callable | None = None

    def chunks(self) -> list[range]:
        n = self.brownian.n_paths
        return [range(start, min(start + self.chunk_paths, n)) for start in range(0, n, self.chunk_paths)]

    @property
    def n_blocks(self) -> int:
        return self.brownian.n_steps // self.block

    def initial_states(self, paths: range) -> np.ndarray:
        """A fresh array of the initial states of ``paths``, shape (len(paths), *state_shape)."""
        shape = self.steppers[0].sde.state_shape
        if self.y0.shape == shape:
            return np.array(np.broadcast_to(self.y0, (len(paths),) + shape))
        return np.array(self.y0[paths.start:paths.stop])

    def run(self, paths: range, on_block: Callable | None = None):
        """Integrate the paths of one chunk; return per run the final states or trajectories
        (or ``reduce`` of them)."""
        ys = [self.initial_states(paths) for _ in self.steppers]
        trajectories = []
        if self.save_trajectory:
            for y, factor in zip(ys, self.factors):
                traj = np.empty((self.brownian.n_steps // factor + 1,) + y.shape)
                traj[0] = y
                trajectories.append(traj)
        done = [0] * len(self.steppers)
        grids = sorted(set(self.factors))
        for increments in self.brownian.blocks(paths, self.block, grids, I10=self.I10, areas=self.areas):
            for r, (stepper, factor) in enumerate(zip(self.steppers, self.factors)):
                inc = increments[factor]
                out = trajectories[r][done[r] + 1: done[r] + 1 + inc.steps] if self.save_trajectory else None
                ys[r] = stepper.advance(ys[r], inc, out, where=(paths, done[r]))
                done[r] += inc.steps
            if on_block is not None:
                on_block(1)
        results = trajectories if self.save_trajectory else ys
        return results if self.reduce is None else self.reduce(results)


def available_cores() -> int:
    """The number of cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def progress_bar(progress, total: int, unit: str = "block"):
    """A text tqdm bar (see :func:`progress_stream`), or a no-op with ``update`` and ``close``."""
    stream = progress_stream(progress)
    if stream is None:
        return _NoBar()
    from tqdm.std import tqdm  # plain text on any stream: no widget, no JavaScript in notebooks

    return tqdm(total=total, unit=unit, file=stream, leave=False, dynamic_ncols=True)


def progress_stream(progress):
    """Where a progress bar goes: None for ``False``; stderr for ``True``; the terminal that
    started the process for ``"terminal"`` (in a Jupyter kernel: not into the notebook); or
    the given text stream."""
    if progress is None or progress is False:
        return None
    if progress is True:
        return sys.stderr
    if isinstance(progress, str) and progress == "terminal":
        try:  # a kernel captures sys.stderr; fileno() is then its copy of the original stream
            return open(sys.stderr.fileno(), "w", closefd=False)
        except (OSError, ValueError, AttributeError):
            return sys.__stderr__
    if callable(getattr(progress, "write", None)) and not isinstance(progress, str):
        return progress
    raise TypeError(
        f"`progress` must be True, False, 'terminal' or a text stream such as sys.stderr, got {progress!r}."
    )


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def run_chunks(task: ChunkTask, *, workers: int | None = None, executor=None,
               progress=False) -> Iterator[tuple[range, object]]:
    """``(paths, task.run(paths))`` for every chunk, in chunk order; the arguments are checked at the call."""
    if workers is not None:
        check.positive_int("workers", workers)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(
            f"`executor` must be a concurrent.futures.Executor or a dask.distributed.Client, got {executor!r}."
        )
    progress_stream(progress)  # checks it
    return _chunk_results(task, workers, executor, progress)


def _chunk_results(task, workers, executor, progress):
    chunks = task.chunks()
    if executor is not None:
        from .ensemble import run_on_executor

        yield from run_on_executor(task, chunks, executor, progress)
        return
    n_threads = min(workers or available_cores(), len(chunks))
    bar = progress_bar(progress, len(chunks) * task.n_blocks)
    try:
        if n_threads <= 1:
            for paths in chunks:
                yield paths, task.run(paths, bar.update)
            return
        with ThreadPoolExecutor(n_threads) as pool:
            futures = [pool.submit(task.run, paths, bar.update) for paths in chunks]
            for paths, future in zip(chunks, futures):
                yield paths, future.result()
    finally:
        bar.close()

