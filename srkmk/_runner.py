"""Running a planned simulation chunk by chunk: in this process, on threads, on an executor
or on a dask cluster.

A :class:`ChunkTask` holds what a chunk of paths needs: the SDE, the initial states, the
runs ``(Solver, n_steps)``, the Brownian path and the block length. It plans its steppers
from those on construction, so a worker that receives one (pickled) re-plans it once; nothing
is reverse-engineered. :meth:`ChunkTask.run` integrates one chunk.

* Serially, or on threads (the compiled kernels, the increments' generator among them, release the GIL):
  one path, :func:`run_chunks` with ``workers``, or a ``ThreadPoolExecutor`` as ``executor``.
* On another ``concurrent.futures`` executor (processes): the task is serialised once with
  cloudpickle and planned once per worker process.
* On a ``dask.distributed.Client``: the task is scattered once to every worker.

Chunks are submitted in a bounded window (4 per worker) and yielded in chunk order. Every
path has its own random stream and is integrated by the same arithmetic, so results are
bit-identical however the chunks are split, scheduled or completed. Progress is counted in
blocks of steps everywhere (a remote chunk counts all its blocks when it returns).
"""
from __future__ import annotations

import os
import sys
import uuid
from collections import OrderedDict
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, ThreadPoolExecutor, wait

import numpy as np

from . import _validation as check
from .brownian import BrownianPaths
from .sde import ManifoldSDE
from .solver import plan_stepper


class ChunkTask:
    """A validated, planned simulation (built by :func:`srkmk.integrate.plan_task`).

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : ndarray, shape state_shape or (n_paths, *state_shape)
        The initial state of every path, or one per path.
    runs : list of (Solver, int)
        Each solver with its number of steps on ``brownian``'s interval.
    brownian : BrownianPaths
    block : int
        Fine steps per block of increments.
    chunk_paths : int
    save_trajectory : bool
    reduce : callable or None
        Applied to a chunk's results before they leave the worker (e.g. statistics).

    Attributes
    ----------
    steppers : list of srkmk.solver.Stepper
        One per run, planned here (:func:`srkmk.solver.plan_stepper`).
    factors : list of int
        Each run's coarsening ratio of the Brownian path's fine grid.
    I10, areas : bool
        Whether some run needs I_(1,0), the Lévy areas.
    """

    def __init__(self, sde: ManifoldSDE, y0: np.ndarray, runs: list, brownian: BrownianPaths, block: int,
                 chunk_paths: int, save_trajectory: bool, reduce: Callable | None = None):
        self.sde, self.y0, self.runs, self.brownian = sde, y0, list(runs), brownian
        self.block, self.chunk_paths, self.save_trajectory, self.reduce = block, chunk_paths, save_trajectory, reduce
        self.steppers = [plan_stepper(solver, sde) for solver, _ in self.runs]
        self.factors = [brownian.n_steps // steps for _, steps in self.runs]
        self.I10 = any(s.uses_I10 for s in self.steppers)
        self.areas = any(s.uses_iterated for s in self.steppers)
        self.token = uuid.uuid4().hex  # names this task in a worker's cache of planned tasks

    def __reduce__(self):
        # ship the recipe, not the planned steppers (compiled entry points do not pickle): a
        # worker re-plans on unpickling
        task = (self.sde, self.y0, self.runs, self.brownian, self.block, self.chunk_paths,
                self.save_trajectory, self.reduce)
        return _replanned, (self.token, task)

    def __repr__(self) -> str:
        runs = ", ".join(f"{s.label}×{n}" for s, n in self.runs)
        return f"ChunkTask({self.brownian.n_paths} paths in chunks of {self.chunk_paths}, runs [{runs}])"

    def chunks(self) -> list[range]:
        n = self.brownian.n_paths
        return [range(start, min(start + self.chunk_paths, n)) for start in range(0, n, self.chunk_paths)]

    @property
    def n_blocks(self) -> int:
        return self.brownian.n_steps // self.block

    def initial_states(self, paths: range) -> np.ndarray:
        """A fresh C-contiguous float array of the initial states of ``paths``, (len(paths), *state_shape)."""
        shape = self.sde.state_shape
        if self.y0.shape == shape:
            return np.array(np.broadcast_to(self.y0, (len(paths),) + shape), dtype=float)
        return np.array(self.y0[paths.start:paths.stop], dtype=float)

    def run(self, paths: range, on_block: Callable | None = None):
        """Integrate the paths of one chunk; return per run the final states or trajectories
        (or ``reduce`` of them)."""
        ys = [self.initial_states(paths) for _ in self.steppers]
        work = [stepper.workspace(len(paths)) for stepper in self.steppers]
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
                ys[r] = stepper.advance_unchecked(ys[r], inc, out, (paths, done[r]), work[r])
                done[r] += inc.steps
            if on_block is not None:
                on_block(1)
        results = trajectories if self.save_trajectory else ys
        return results if self.reduce is None else self.reduce(results)


# --- a worker's planned tasks -----------------------------------------------------------------------

_PLANNED: OrderedDict = OrderedDict()  # this process's planned tasks, by token (the newest four)


def _replanned(token: str, task: tuple) -> ChunkTask:
    """The task named ``token``, planned once per process (the unpickling side of ChunkTask)."""
    planned = _PLANNED.get(token)
    if planned is None:
        planned = ChunkTask(*task)
        planned.token = token
        _PLANNED[token] = planned
        while len(_PLANNED) > 4:
            _PLANNED.popitem(last=False)
    return planned


def _run_chunk(task: ChunkTask, start: int, stop: int):
    """Run the chunk ``range(start, stop)`` of a task (the function every remote task calls)."""
    return task.run(range(start, stop))


def _run_blob(blob: bytes, token: str, start: int, stop: int):
    task = _PLANNED.get(token)
    if task is None:
        import cloudpickle  # deferred: needed only for process executors

        task = cloudpickle.loads(blob)
    return task.run(range(start, stop))


# --- executors ------------------------------------------------------------------------------------

def available_cores() -> int:
    """The number of cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def is_dask_client(executor) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed" and hasattr(executor, "scatter")


def check_executor(executor):
    """``executor`` checked: None, a ``concurrent.futures.Executor`` or a dask client."""
    if executor is None or isinstance(executor, Executor) or is_dask_client(executor):
        return executor
    raise TypeError(
        f"`executor` must be a concurrent.futures.Executor or a dask.distributed.Client, "
        f"got {type(executor).__name__}."
    )


def executor_workers(executor) -> int:
    """The number of workers (threads) of a checked executor or dask client."""
    if is_dask_client(executor):
        return max(1, sum(executor.nthreads().values()))
    # concurrent.futures has no public worker count; both of its executors keep it here
    return max(1, getattr(executor, "_max_workers", None) or os.cpu_count() or 1)


def default_chunk(runs, n_paths: int, executor, seconds: float = 0.5, per_path_step: float = 1e-6) -> int:
    """Paths per chunk for an executor: about ``seconds`` of work at ``per_path_step`` seconds
    per path-step, between 64 and 50 000, and at least two chunks per worker."""
    steps = sum(int(n) for _, n in runs)
    by_time = int(seconds / (steps * per_path_step))
    by_workers = -(-n_paths // (2 * executor_workers(executor)))
    return max(64, min(50_000, by_time, by_workers))


# --- progress -------------------------------------------------------------------------------------

def progress_bar(progress, total: int):
    """A text tqdm bar counting blocks (see :func:`progress_stream`), or a no-op with ``update`` and ``close``."""
    stream = progress_stream(progress)
    if stream is None:
        return _NoBar()
    from tqdm.std import tqdm  # deferred: optional; plain text on any stream, no widget in notebooks

    return tqdm(total=total, unit="block", file=stream, leave=False, dynamic_ncols=True)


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
        f"`progress` must be True, False, 'terminal' or a text stream such as sys.stderr, "
        f"got {type(progress).__name__}."
    )


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


# --- running --------------------------------------------------------------------------------------

def run_chunks(task: ChunkTask, *, workers: int | None = None, executor=None,
               progress=False) -> Iterator[tuple[range, object]]:
    """``(paths, task.run(paths))`` for every chunk, in chunk order; the arguments are checked at the call."""
    if workers is not None:
        check.positive_int("workers", workers)
    check_executor(executor)
    progress_stream(progress)  # checks it
    return _chunk_results(task, workers, executor, progress)


def _chunk_results(task, workers, executor, progress):
    chunks = task.chunks()
    bar = progress_bar(progress, len(chunks) * task.n_blocks)
    try:
        if executor is None:
            n_threads = min(workers or available_cores(), len(chunks))
            if n_threads <= 1:
                for paths in chunks:
                    yield paths, task.run(paths, bar.update)
                return
            with ThreadPoolExecutor(n_threads) as pool:
                yield from _on_threads(task, chunks, pool, n_threads, bar)
            return
        if isinstance(executor, ThreadPoolExecutor):
            yield from _on_threads(task, chunks, executor, executor_workers(executor), bar)
            return
        yield from _remote(task, chunks, executor, bar)
    finally:
        bar.close()


def _on_threads(task, chunks, pool, n_threads, bar):
    # threads share the planned task: nothing is pickled, and blocks report progress as they finish
    yield from _windowed(lambda paths: pool.submit(task.run, paths, bar.update), chunks, n_threads, wait)


def _remote(task, chunks, executor, bar):
    n_blocks = task.n_blocks

    def counted(results):
        for paths, result in results:
            bar.update(n_blocks)
            yield paths, result

    workers = executor_workers(executor)
    if is_dask_client(executor):
        from distributed import wait as dask_wait  # deferred: dask is optional

        shipped = executor.scatter(task, broadcast=True, hash=False)

        def submit(paths):
            return executor.submit(_run_chunk, shipped, paths.start, paths.stop, pure=False)

        yield from counted(_windowed(submit, chunks, workers, dask_wait))
        return
    import cloudpickle  # deferred: needed only for process executors

    blob = cloudpickle.dumps(task)

    def submit(paths):
        return executor.submit(_run_blob, blob, task.token, paths.start, paths.stop)

    yield from counted(_windowed(submit, chunks, workers, wait))


def _windowed(submit, chunks, workers, wait_first):
    """Keep at most 4 × workers chunks in flight; yield finished ones in chunk order.

    A result (or its error) is taken only when its turn comes, so an error is always that of
    the first failing chunk in order, whatever the order of completion."""
    pending, finished, next_index = {}, {}, 0

    def collect():
        for future in wait_first(list(pending), return_when=FIRST_COMPLETED).done:
            finished[pending.pop(future)] = future

    try:
        for index, paths in enumerate(chunks):
            pending[submit(paths)] = index
            while len(pending) >= 4 * workers or (index == len(chunks) - 1 and pending):
                collect()
                while next_index in finished:
                    yield chunks[next_index], finished.pop(next_index).result()
                    next_index += 1
    finally:
        for future in pending:
            future.cancel()
