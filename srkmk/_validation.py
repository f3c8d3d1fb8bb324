"""Input checks shared by the public entry points.

Every check raises :class:`ValueError` with one sentence that names the
argument, says what was expected and what was given, and suggests a fix.
"""
from __future__ import annotations

import numbers

import numpy as np


def positive_float(name: str, value) -> float:
    """Return ``value`` as a float after checking that it is finite and > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"`{name}` must be a positive real number, got {value!r}.")
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"`{name}` must be a positive finite number, got {value!r}.")
    return value


def positive_int(name: str, value) -> int:
    """Return ``value`` after checking that it is an integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"`{name}` must be a positive integer, got {value!r}.")
    return int(value)


def truncation_index(value) -> int | None:
    """Validate a dexp^{-1} truncation index: ``None`` (closed form) or an int >= 0."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(
            f"`q` must be a non-negative integer or None, got {value!r}; "
            "pass q=None for the closed form."
        )
    return int(value)


def n_steps(T: float, h: float) -> int:
    """Number of steps of size ``h`` in ``[0, T]``; ``T`` must be a multiple of ``h``."""
    T = positive_float("T", T)
    h = positive_float("h", h)
    n = round(T / h)
    if n < 1 or abs(n * h - T) > 1e-9 * T:
        raise ValueError(
            f"`T` must be a whole multiple of the step `h`, got T={T!r} and h={h!r} "
            f"(T/h = {T / h!r}); choose h = T / N for an integer N."
        )
    return n


def finite_array(name: str, value, shape_tail: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float array, checking finiteness and its trailing shape."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`{name}` must be an array of real numbers, got {type(value).__name__}.") from exc
    if shape_tail is not None and arr.shape[arr.ndim - len(shape_tail):] != shape_tail:
        raise ValueError(
            f"`{name}` must have shape (..., {', '.join(map(str, shape_tail))}), got {arr.shape}."
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite, but it contains NaN or inf.")
    return arr
