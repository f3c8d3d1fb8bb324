"""Shared fixtures: run the book's notebooks with papermill at reduced cost.

Each notebook's reduced parameters live in ``tests/notebook_params/<name>.json``; the
notebook writes its figures and JSON into the ``output_dir`` parameter, which the tests
read. A notebook runs at most once per session: the reproduction tests and the book
build (``test_book.py``) share the executed copies.

The reproduction page (``REPRODUCTION``) reads every chapter's ``claims.json`` and
``cost.json``, so the runner executes every other notebook before it, and passes it
``outputs_root``, the folder that holds the chapters' output folders.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PARAMS = Path(__file__).resolve().parent / "notebook_params"
REPRODUCTION = "99_reproduction"   # runs after every chapter: it reads their records


class NotebookRunner:
    """Execute ``notebooks/<name>.ipynb`` into ``<root>/notebooks`` with outputs in ``<root>/outputs/<name>``."""

    def __init__(self, root: Path):
        self.root = root
        self._done: dict[str, Path] = {}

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
            papermill.execute_notebook(
                str(ROOT / "notebooks" / f"{name}.ipynb"),
                str(self.root / "notebooks" / f"{name}.ipynb"),
                parameters={**params, "output_dir": str(output_dir)},
                kernel_name="python3",
                cwd=str(ROOT / "notebooks"),
                progress_bar=False,
            )
            self._done[name] = output_dir
        return self._done[name]


@pytest.fixture(scope="session")
def run_notebook(tmp_path_factory) -> NotebookRunner:
    """``run_notebook(name)`` executes a notebook once per session and returns its output folder."""
    return NotebookRunner(tmp_path_factory.mktemp("book"))


def read_json(folder: Path, filename: str) -> dict:
    return json.loads((folder / filename).read_text())
