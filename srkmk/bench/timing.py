"""How the benchmark times: rounds of alternated calls in one process, reported as medians
with their ranges.

A shared machine's speed drifts. Each round calls every contender once, in an order rotated
from round to round, so that a slow spell falls on all of them alike; a quantity is then the
median over rounds with the min–max range (:class:`Spread`), and a ratio is the median of the
per-round ratios, never a ratio of best runs.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Spread:
    """The median and range of ``n`` measurements of one quantity, and the measurements."""

    median: float
    min: float
    max: float
    n: int
    values: tuple[float, ...]

    @classmethod
    def of(cls, values) -> Spread:
        values = np.asarray(values, dtype=float).ravel()
        if values.size == 0 or not np.isfinite(values).all():
            raise ValueError(f"`values` must be one or more finite numbers, got {values!r}.")
        return cls(float(np.median(values)), float(values.min()), float(values.max()), int(values.size),
                   tuple(float(v) for v in values))

    def text(self, digits: int = 2) -> str:
        """``"median (min–max)"``."""
        return f"{self.median:.{digits}f} ({self.min:.{digits}f}–{self.max:.{digits}f})"


def alternated(calls: dict[str, Callable[[], object]], rounds: int) -> dict[str, np.ndarray]:
    """Wall seconds of every call in each of ``rounds`` rounds, the order rotated each round:
    ``{name: array of shape (rounds,)}``, round r of every name measured in the same round."""
    names = list(calls)
    seconds = {name: [] for name in names}
    for r in range(rounds):
        first = r % len(names)
        for name in names[first:] + names[:first]:
            start = time.perf_counter()
            calls[name]()
            seconds[name].append(time.perf_counter() - start)
    return {name: np.array(values) for name, values in seconds.items()}


def rates(seconds: np.ndarray, path_steps: int) -> Spread:
    """M path-steps per second of runs of ``path_steps`` path-steps that took ``seconds``."""
    return Spread.of(path_steps / np.asarray(seconds) / 1e6)


def ratio(slow: np.ndarray, fast: np.ndarray) -> Spread:
    """How many times faster ``fast`` ran than ``slow``, round by round (the seconds of one
    :func:`alternated` call each)."""
    return Spread.of(np.asarray(slow) / np.asarray(fast))
