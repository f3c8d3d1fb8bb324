"""Input checks shared by the public entry points.

Every check names the argument in backticks, says what was expected and what was
given, and suggests a fix: ValueError for a wrong value, TypeError for a wrong kind
of object.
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


def nonnegative_int(name: str, value) -> int:
    """Return ``value`` after checking that it is an integer >= 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"`{name}` must be a non-negative integer, got {value!r}.")
    return int(value)


def state_shape(name: str, value) -> tuple[int, ...]:
    """Return ``value`` after checking that it is the shape of one state: a non-empty tuple of
    positive ints."""
    if not isinstance(value, tuple) or not value or not all(
            isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in value):
        raise ValueError(f"`{name}` must be a non-empty tuple of positive ints, e.g. (3,) or (3, 3), got {value!r}.")
    return value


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


def flag(name: str, value) -> bool:
    """Return ``value`` after checking that it is True or False."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"`{name}` must be True or False, got {value!r}.")
    return bool(value)


def function(name: str, value, signature: str):
    """Return ``value`` after checking that it is callable (``signature`` describes it)."""
    if not callable(value):
        raise TypeError(f"`{name}` must be a callable {signature}, got {value!r}.")
    return value


def instance(name: str, value, cls, example: str):
    """Return ``value`` after checking that it is a ``cls``; ``example`` shows how to make one."""
    if not isinstance(value, cls):
        raise TypeError(f"`{name}` must be a srkmk {cls.__name__}, got {type(value).__name__}; e.g. {example}.")
    return value


def seed_sequence(seed) -> np.random.SeedSequence:
    """``seed`` (int >= 0, SeedSequence, Generator or None) as a SeedSequence."""
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(int(seed.integers(2**63)))
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        return np.random.SeedSequence(seed)
    raise ValueError(
        f"`seed` must be a non-negative int, a numpy SeedSequence or Generator, or None, got {seed!r}."
    )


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


def real_array(name: str, value, shape_tail: tuple[int, ...] | None = None, *, finite: bool = True,
               ndim: int | None = None) -> np.ndarray:
    """Return ``value`` as a float array, checking its kind, trailing shape, rank and finiteness."""
    if np.iscomplexobj(value):
        raise ValueError(f"`{name}` must be real, got a complex array; pass its real part if that is meant.")
    if isinstance(value, (str, bytes)) or getattr(value, "dtype", None) is not None and value.dtype.kind in "SU":
        raise ValueError(f"`{name}` must be an array of real numbers, got text {value!r:.40}.")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`{name}` must be an array of real numbers, got {type(value).__name__}.") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"`{name}` must be a {ndim}-d array, got shape {arr.shape}.")
    if shape_tail is not None and (arr.ndim < len(shape_tail) or arr.shape[arr.ndim - len(shape_tail):] != shape_tail):
        raise ValueError(
            f"`{name}` must have shape (..., {', '.join(map(str, shape_tail))}), got {arr.shape}."
        )
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite, but it contains NaN or inf.")
    return arr
