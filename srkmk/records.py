"""Figures with their numbers: every figure the book draws is saved with the data it shows.

A test, or a reader rerunning a chapter with other parameters, reads ``name.json`` instead
of scraping the image or the notebook's output.
"""
from __future__ import annotations

import json
import os
import platform
import time

from . import _jit


def _target(directory, name, argument: str = "directory") -> str:
    if not isinstance(directory, (str, os.PathLike)):
        raise TypeError(f"`{argument}` must be a path (str or os.PathLike), got {type(directory).__name__}.")
    if not isinstance(name, str) or not name or os.sep in name or name in (".", ".."):
        raise ValueError(f"`name` must be a file name without extension or directory, e.g. 'figure1'; got {name!r}.")
    os.makedirs(directory, exist_ok=True)
    return os.path.join(directory, name)


def save_json(directory, name: str, data) -> str:
    """Write ``data`` (JSON-serialisable) to ``directory/name.json``; return the path."""
    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"`data` must be JSON-serialisable (dicts, lists, str, finite numbers), but {exc}.") from None
    path = _target(directory, name) + ".json"
    with open(path, "w") as fh:
        fh.write(text)
    return path


def save_figure(fig, directory, name: str, data) -> str:
    """Write ``fig`` to ``directory/name.png`` and the numbers it shows to ``name.json``."""
    if not callable(getattr(fig, "savefig", None)):
        raise TypeError(f"`fig` must be a matplotlib Figure, got {type(fig).__name__}.")
    save_json(directory, name, data)
    path = os.path.join(directory, f"{name}.png")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path


class Chapter:
    """One executed chapter's record for the reproduction page: its claims and its cost.

    Create it in a chapter's first cell (the clock starts), add one :meth:`claim` per verdict
    the chapter computes, and call :meth:`finish` in its last cell. ``finish`` writes

    * ``output_dir/claims.json``: ``{"chapter", "title", "claims": [row, ...]}``, one row per
      claim with the keys of :meth:`claim`;
    * ``output_dir/cost.json``: ``{"chapter", "wall_seconds", "cpu", "cores", "load",
      "numba_cache"}``, the wall time since the chapter started, the machine (read at run time)
      and the numba cache state at the start (``"cold"``, ``"warm"`` or ``"disabled"``).

    The reproduction page reads these files from the same build, so none of its numbers is typed.
    """

    def __init__(self, name: str, output_dir, title: str = ""):
        if not isinstance(name, str) or not name:
            raise ValueError(f"`name` must be the chapter's notebook name, e.g. '07_weak_convergence'; got {name!r}.")
        _target(output_dir, "claims", "output_dir")  # checks the folder and makes it
        self.name, self.title, self.output_dir = name, title, output_dir
        self.claims: list[dict] = []
        self._start = time.perf_counter()
        self._cache = machine()["numba_cache"]

    def claim(self, claim: str, setup: str, verdict: str, *, paper=None, measured=None, lo=None, hi=None,
              rule: str = "claim") -> dict:
        """Record one verdict.

        Parameters
        ----------
        claim : str
            What is claimed, in MyST markdown (math in ``$...$``), e.g. ``"gSRK1.5 strong order"``.
        setup : str
            The set-up it was measured in, e.g. ``"(A) AUV, m = 1, q = 2"``.
        verdict : str
            The computed verdict (``srkmk.verdict``), never typed by hand.
        paper : float or str, optional
            The paper's value, if the paper makes the claim.
        measured, lo, hi : float, optional
            The measured value and its interval.
        rule : str
            Which rule gave the verdict: ``"claim"``, ``"control"``, ``"tableau"`` or ``"bound"``.
        """
        def number(key, value):
            if value is None or isinstance(value, str):
                return value
            value = float(value)
            if value != value or value in (float("inf"), float("-inf")):
                raise ValueError(f"`{key}` must be a finite number or None, got {value!r}.")
            return value

        for key, value in (("claim", claim), ("setup", setup), ("verdict", verdict), ("rule", rule)):
            if not isinstance(value, str) or not value:
                raise ValueError(f"`{key}` must be a non-empty string, got {value!r}.")
        row = {"claim": claim, "setup": setup, "paper": number("paper", paper), "measured": number("measured", measured),
               "lo": number("lo", lo), "hi": number("hi", hi), "verdict": verdict, "rule": rule}
        self.claims.append(row)
        return row

    def finish(self) -> dict:
        """Write ``claims.json`` and ``cost.json``; return the cost record."""
        save_json(self.output_dir, "claims", {"chapter": self.name, "title": self.title, "claims": self.claims})
        cost = {"chapter": self.name, "wall_seconds": time.perf_counter() - self._start,
                **{k: v for k, v in machine().items() if k != "numba_cache"}, "numba_cache": self._cache}
        save_json(self.output_dir, "cost", cost)
        return cost


def machine() -> dict:
    """The machine as read now: ``cpu`` (model name), ``cores`` (usable), ``load`` (1, 5 and 15
    minute averages, or None) and ``numba_cache`` (``"cold"``, ``"warm"`` or ``"disabled"``)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {"cpu": cpu, "cores": cores, "load": load, "numba_cache": _jit.cache_state()}
