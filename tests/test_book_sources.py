"""The book's sources, checked without building it: the introduction's "How the book is organised"
names every page of the table of contents in its order, and display equations fit the column."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
#: The widest line of a display equation, in rendered symbols, that fits the book's column at
#: its default font (the Heun scheme's two equations on one line, 65, did not; 53 fits).
MAX_DISPLAY_SYMBOLS = 56


def toc_pages() -> list[str]:
    """The pages of _toc.yml after the root, as paths from the repository's top."""
    return re.findall(r"^\s*-\s*file:\s*(\S+)", (ROOT / "_toc.yml").read_text(), flags=re.M)


def organised_pages(intro: str) -> list[str]:
    """The pages the intro's "How the book is organised" lists, as paths from the top."""
    section = intro[intro.index("## How the book is organised"):]
    targets = re.findall(r"^- \{doc\}`(?:[^<`]*<)?([^>`]+)>?`", section, flags=re.M)
    return [str((Path("book") / target).as_posix()).replace("book/../", "") for target in targets]


def test_the_intro_lists_every_chapter_of_the_toc_in_order():
    assert organised_pages((ROOT / "book" / "intro.md").read_text()) == toc_pages()


def test_the_check_sees_a_missing_chapter():
    intro = (ROOT / "book" / "intro.md").read_text()
    dropped = re.sub(r"^- \{doc\}`\.\./notebooks/08_magnetisation`.*\n(  .*\n)*", "", intro, flags=re.M)
    assert dropped != intro
    assert organised_pages(dropped) != toc_pages()


def display_lines(markdown: str) -> list[str]:
    """Every rendered line of every ``$$ … $$`` display: split at ``\\\\`` (rows of aligned,
    pmatrix, …)."""
    return [line for block in re.findall(r"\$\$(.*?)\$\$", markdown, flags=re.S)
            for line in re.split(r"\\\\|\n", block) if line.strip()]


def rendered_symbols(line: str) -> int:
    """About how many symbols a line of LaTeX shows: sizing and spacing macros count nothing,
    other macros one symbol, braces, scripts' carets and underscores, ``&`` and spaces nothing."""
    line = re.sub(r"\\(?:big|Big|bigg|Bigg|left|right|mathrm|operatorname|tfrac|frac|mathsf|mathbb|hat|tilde"
                  r"|begin\{\w+\}|end\{\w+\}|qquad|quad|[,;!])", "", line)
    line = re.sub(r"\\[a-zA-Z]+", "x", line)
    return len(re.sub(r"[{}_^&\s]", "", line))


def markdown_sources() -> list[tuple[str, str]]:
    sources = [("book/intro.md", (ROOT / "book" / "intro.md").read_text())]
    for nb in NOTEBOOKS:
        cells = json.loads(nb.read_text())["cells"]
        sources += [(nb.stem, "".join(c["source"])) for c in cells if c["cell_type"] == "markdown"]
    return sources


def test_display_equations_fit_the_column():
    wide = [(name, rendered_symbols(line), line.strip()[:80]) for name, text in markdown_sources()
            for line in display_lines(text) if rendered_symbols(line) > MAX_DISPLAY_SYMBOLS]
    assert wide == []


def test_the_width_check_sees_the_heun_scheme_on_one_line():
    one_line = (r"$$ \tilde m = m + F_0(m)\Delta + \sum_k F_k(m)\Delta W_k, \qquad m' = m + \tfrac12\big[F_0(m) + "
                r"F_0(\tilde m)\big]\Delta + \tfrac12 \sum_k \big[F_k(m) + F_k(\tilde m)\big]\Delta W_k, $$")
    assert rendered_symbols(display_lines(one_line)[0]) > MAX_DISPLAY_SYMBOLS
    aligned = one_line.replace(r"\qquad", r"\\\\")
    assert all(rendered_symbols(line) <= MAX_DISPLAY_SYMBOLS for line in display_lines(aligned))


def test_the_calculus_is_stated_where_a_user_looks():
    """README's usage, ManifoldSDE's docstring and chapter 1 each say that f_0 is the Stratonovich
    drift and that srkmk adds the Itô correction."""
    import srkmk as sk

    readme = (ROOT / "README.md").read_text()
    usage = readme[readme.index("## Usage"):readme.index("## Your own model")]
    theory = "".join(text for name, text in markdown_sources() if name == "01_theory")
    for where, text in (("README usage", usage), ("ManifoldSDE", sk.ManifoldSDE.__doc__), ("chapter 1", theory)):
        assert "Stratonovich" in text and "correction" in text, where


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_code_cells_compile_without_warnings(notebook):
    """No code cell has an invalid escape sequence or other compile-time warning, which Jupyter
    would print into the page."""
    import warnings

    for i, cell in enumerate(json.loads(notebook.read_text())["cells"]):
        if cell["cell_type"] != "code":
            continue
        source = "\n".join(line for line in "".join(cell["source"]).splitlines() if not line.lstrip().startswith("%"))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            compile(source, f"{notebook.stem} cell {i}", "exec")
        assert [str(w.message) for w in caught] == [], (notebook.stem, i)
