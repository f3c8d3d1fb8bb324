"""How a study scales on a local dask cluster: bit-identical results, wall and CPU time, load.

:func:`dask_scaling` runs the same study on a ``LocalCluster`` with 1, …, n worker processes
and checks that every run gives the study of the in-process run, bit for bit (the statistics
are merged exactly, so neither the number of workers nor the order in which chunks finish may
change a digit). Wall time alone says little on a shared machine: every run also records the
CPU time its workers used and the load average (1 minute) before and after it, and
:func:`scaling_caveat` says when the efficiency cannot be read as the library's.
"""
from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np

from .. import _validation as check
from .records import load_average, machine


@contextmanager
def meter():
    """Measure the block: yields a dict that on exit holds ``cpu_s`` (this process's CPU
    seconds) and ``load`` ([1-minute load average before, after])."""
    record = {"load": [load_average()]}
    start = time.process_time()
    try:
        yield record
    finally:
        record["cpu_s"] = time.process_time() - start
        record["load"].append(load_average())


def _without_wall_time(study) -> dict:
    d = study.to_dict()
    d.pop("wall_time_s")
    return d


def dask_scaling(run, reference, worker_counts, *, setup=None) -> dict:
    """Run ``run(executor=client)`` on local dask clusters of each size in ``worker_counts``.

    Parameters
    ----------
    run : callable
        Called as ``run(executor=client)``; runs the study and returns it (a study record with
        ``wall_time_s``), e.g. ``functools.partial(srkmk.weak_convergence, sde, y0, ...)``.
    reference : study record
        The same study run in process; every dask run must equal it, wall time aside.
    worker_counts : iterable of int
        Worker processes (one thread each) of the clusters.
    setup : callable, optional
        Run once on every worker before the study (e.g. a warnings filter).

    Returns
    -------
    dict
        ``"dask, 1 worker"``, ``"dask, 2 workers"``, … -> ``{"workers", "wall_s", "cpu_s",
        "load"}``: wall time of the study, CPU seconds of all workers, load average before and
        after.
    """
    from distributed import Client, LocalCluster  # deferred: dask is optional

    counts = sorted({check.positive_int("worker_counts", n) for n in worker_counts})
    if not counts:
        raise ValueError("`worker_counts` must hold at least one number of workers, got none.")
    if not callable(run):
        raise TypeError(f"`run` must be a callable run(executor=client) -> study, got {type(run).__name__}.")
    expected = _without_wall_time(reference)
    runs = {}
    for n in counts:
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            if setup is not None:
                client.run(setup)
            load, cpu = load_average(), client.run(time.process_time)
            study = run(executor=client)
            used = sum(t - cpu[w] for w, t in client.run(time.process_time).items())
            runs[f"dask, {n} worker" + "s" * (n > 1)] = {"workers": n, "wall_s": study.wall_time_s, "cpu_s": used,
                                                       "load": [load, load_average()]}
        if _without_wall_time(study) != expected:
            raise RuntimeError(f"the study on {n} dask worker(s) differs from the in-process run; results must "
                               "be bit-identical for any executor (a bug in srkmk: please report it).")
    return runs


def scaling_summary(runs: dict, workers: int) -> dict:
    """Speed-up, parallel efficiency, CPU ratio and core share of ``workers`` against one worker.

    ``runs`` is what :func:`dask_scaling` returns (and may hold other entries). ``cpu_ratio`` is
    the CPU time of ``workers`` workers over that of one (its excess over 1 is what distributing
    costs); ``core_share`` the fraction of their cores the workers got during the run.
    """
    one = runs["dask, 1 worker"]
    big = runs[f"dask, {workers} worker" + "s" * (workers > 1)]
    speedup = one["wall_s"] / big["wall_s"]
    loads = [x for s in runs.values() for x in s["load"] if x is not None]
    return {"speedup": speedup, "efficiency": speedup / workers, "cpu_ratio": big["cpu_s"] / one["cpu_s"],
            "core_share": big["cpu_s"] / (big["wall_s"] * workers), "load_max": max(loads) if loads else None,
            "cores": machine()["cores"]}


def scaling_caveat(summary: dict) -> str:
    """One sentence on how far the efficiency of :func:`scaling_summary` can be trusted here.

    The load average counts the workers themselves; a load above the number of cores means
    that other processes competed with them. On two cores or fewer the workers fill the
    machine, so any other load shows in the wall time.
    """
    cores, load = summary["cores"], summary["load_max"]
    where = f"{cores} core" + "s" * (cores > 1)
    if load is None:
        return (f"This ran on {where}, and the load average is unknown here, so the efficiency cannot "
                "be told apart from competition by other processes; compare the CPU times instead.")
    where += f" at a load average of up to {load:.1f}"
    if load > cores:
        return (f"This ran on {where}, more than the cores: other processes competed with the workers, "
                "so this efficiency says little about the library; compare the CPU times instead.")
    if cores <= 2:
        return (f"This ran on {where}: on two cores the workers fill the machine and any other load "
                "shows in the wall time, so this efficiency says little; compare the CPU times instead.")
    return f"This ran on {where}, with cores to spare, so the efficiency is the library's."


def scaling_table(runs: dict) -> str:
    """The runs as a Markdown table, with the speed-up against the one-worker dask run."""
    one = runs["dask, 1 worker"]
    rows = ["| run | workers | wall time | CPU time | load before → after | speed-up |",
            "|---|---|---|---|---|---|"]
    for name, s in runs.items():
        load = " → ".join("–" if x is None else f"{x:.1f}" for x in s["load"])
        rows.append(f"| {name} | {s['workers']} | {s['wall_s']:.1f} s | {s['cpu_s']:.1f} s | {load} "
                    f"| {one['wall_s'] / s['wall_s']:.2f} |")
    return "\n".join(rows)


def projection(cpu_seconds: float, n_paths: int, steps_per_path: int, paths: int = 10**8) -> dict:
    """What ``paths`` paths would cost at the CPU time ``cpu_seconds`` that ``n_paths`` took, with
    ``steps_per_path`` path-steps per path: core-seconds per path and per path-step, core-hours,
    and the workers that would finish in an hour."""
    per_path = cpu_seconds / n_paths
    hours = paths * per_path / 3600
    return {"paths": paths, "core_seconds_per_path": per_path,
            "core_seconds_per_path_step": per_path / steps_per_path, "core_hours": hours,
            "workers_for_one_hour": int(np.ceil(hours))}
