"""Shared fixtures: run the book's notebooks with papermill at reduced cost.

Each notebook's reduced parameters live in ``tests/notebook_params/<name>.json``; the
notebook writes its figures and JSON into the ``output_dir`` parameter, which the tests
read. A notebook runs at most once per session: the reproduction tests and the book
build (``test_book.py``) share the executed copies.

The reproduction page (``REPRODUCTION``) reads every chapter's ``claims.json`` and
``cost.json``, so the runner executes every other notebook before it, and passes it
``outputs_root``, the folder that holds the chapters' output folders.

Markers, applied here by the fixtures a test uses, so that no test file has to remember them:

- ``book``: the test needs the built book (``book_build`` in tests/test_book.py), which
  executes every notebook and runs ``jupyter-book build -W``;
- ``notebook``: the test needs executed notebooks (``run_notebook``), but not the book;
- ``slow``: set by hand on long convergence checks. They run only when asked for, by a ``-m``
  expression that names them (``-m slow``); any other selection leaves them out. (pytest's
  ``addopts = "-m 'not slow'"`` would do that only until a command line passes its own ``-m``,
  which replaces it.)
- ``cold``: set by hand on the tests that compile kernels in fresh processes with an empty numba
  cache (the cold-against-warm bits, a user's kernel loaded by a second process, the benchmark's
  cold first solve); a warm cache cannot speed them up.

``python -m pytest`` runs all but the slow tests; ``python -m pytest -m "not notebook and not
book and not cold"`` runs the library's tests alone, the test loop while working on the library.
"""
from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PARAMS = Path(__file__).resolve().parent / "notebook_params"
REPRODUCTION = "99_reproduction"   # runs after every chapter: it reads their records


class NotebookRunner:
    """Execute ``notebooks/<name>.ipynb`` into ``<root>/notebooks`` with outputs in ``<root>/outputs/<name>``.

    ``seconds[name]`` is the wall time of that notebook's execution, measured here around
    papermill: every time a notebook records of itself lies within it."""

    def __init__(self, root: Path):
        self.root = root
        self._done: dict[str, Path] = {}
        self.seconds: dict[str, float] = {}

    def names(self) -> list[str]:
        """Every notebook with reduced parameters, the reproduction page last."""
        names = sorted(p.stem for p in PARAMS.glob("*.json"))
        return [name for name in names if name != REPRODUCTION] + [REPRODUCTION]

    def chapters(self) -> list[str]:
        """Every notebook but the reproduction page."""
        return self.names()[:-1]

    def __call__(self, name: str) -> Path:
        if name not in self._done:
            import papermill

            params = json.loads((PARAMS / f"{name}.json").read_text())
            if name == REPRODUCTION:
                for chapter in self.chapters():
                    self(chapter)
                params["outputs_root"] = str(self.root / "outputs")
            output_dir = self.root / "outputs" / name
            output_dir.mkdir(parents=True, exist_ok=True)
            (self.root / "notebooks").mkdir(exist_ok=True)
            start = time.perf_counter()
            papermill.execute_notebook(
                str(ROOT / "notebooks" / f"{name}.ipynb"),
                str(self.root / "notebooks" / f"{name}.ipynb"),
                parameters={**params, "output_dir": str(output_dir)},
                kernel_name="python3",
                cwd=str(ROOT / "notebooks"),
                progress_bar=False,
            )
            self.seconds[name] = time.perf_counter() - start
            self._done[name] = output_dir
        return self._done[name]


@pytest.fixture(scope="session")
def run_notebook(tmp_path_factory) -> NotebookRunner:
    """``run_notebook(name)`` executes a notebook once per session and returns its output folder."""
    return NotebookRunner(tmp_path_factory.mktemp("book"))


@pytest.hookimpl(tryfirst=True)   # before pytest's own -m selection reads the markers
def pytest_collection_modifyitems(config, items):
    """Mark the tests that need the built book or executed notebooks; leave out the slow tests
    unless the ``-m`` expression names them."""
    for item in items:
        if "book_build" in item.fixturenames:
            item.add_marker(pytest.mark.book)
        elif "run_notebook" in item.fixturenames:
            item.add_marker(pytest.mark.notebook)
    if re.search(r"\bslow\b", config.getoption("markexpr") or ""):
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if not item.get_closest_marker("slow")]


def read_json(folder: Path, filename: str) -> dict:
    return json.loads((folder / filename).read_text())


def cpu_model() -> str:
    """The first "model name" of /proc/cpuinfo, read here apart from srkmk's own reading."""
    lines = Path("/proc/cpuinfo").read_text().splitlines()
    return next(line.split(":", 1)[1].strip() for line in lines if line.startswith("model name"))


def check_cost_record(cost: dict, notebook_seconds: float) -> None:
    """A chapter's ``cost.json`` (``srkmk.book.Chapter.finish``) is of this run on this machine:
    its wall time lies within the notebook's execution as the runner timed it, and it names the
    CPU model and the number of usable cores read here."""
    assert 0 < cost["wall_seconds"] <= notebook_seconds, (cost, notebook_seconds)
    assert cost["cpu"] == cpu_model() and cost["cores"] == len(os.sched_getaffinity(0)), cost
    assert cost["numba_cache"] in ("cold", "warm", "disabled"), cost
