"""The CI book build: every notebook executed by papermill at reduced cost, then
``jupyter-book build -W`` (warnings are errors) with execution turned off."""
from __future__ import annotations

import re
import shutil
import subprocess

from conftest import ROOT


def test_book_builds_without_warnings(run_notebook):
    for name in run_notebook.names():
        run_notebook(name)
    book = run_notebook.root
    shutil.copytree(ROOT / "book", book / "book", dirs_exist_ok=True)
    shutil.copy(ROOT / "_toc.yml", book / "_toc.yml")
    config = (ROOT / "_config.yml").read_text()
    config, count = re.subn(r"(?m)^(\s*execute_notebooks:).*$", r'\1 "off"', config)
    assert count == 1, "_config.yml must set execute.execute_notebooks"
    (book / "_config.yml").write_text(config)
    result = subprocess.run(
        [shutil.which("jupyter-book") or "jupyter-book", "build", str(book), "-W", "-n", "--keep-going"],
        capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    html = book / "_build" / "html"
    for name in run_notebook.names():
        assert (html / "notebooks" / f"{name}.html").exists()
    assert (html / "book" / "reproduction.html").exists()
