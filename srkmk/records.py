"""Figures with their numbers: every figure the book draws is saved with the data it shows.

A test, or a reader rerunning a chapter with other parameters, reads ``name.json`` instead
of scraping the image or the notebook's output.
"""
from __future__ import annotations

import json
import os


def _target(directory, name) -> str:
    if not isinstance(directory, (str, os.PathLike)):
        raise TypeError(f"`directory` must be a path (str or os.PathLike), got {directory!r}.")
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
