"""The CI book build: every notebook executed by papermill at reduced cost, then
``jupyter-book build -W`` (warnings are errors) with execution turned off.

The book is built once per module (``book_build``). The tests check that the build is clean;
that no built page loads a script, stylesheet or preload from the network (the book must read
right offline: MathJax is served from ``_static/mathjax``); that the paper's two figures are the
book's only numbered figures, "Figure 1" and "Figure 2" in chapter 5; that there is no empty
index page; and that tables fit a 1280 px page. The source checks (code width, length of the
code cells a reader sees) need no build."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from dataclasses import dataclass
from html import unescape
from html.parser import HTMLParser
from pathlib import Path

import pytest

from conftest import ROOT

REMOTE_PREFIXES = ("http:", "https:", "//")
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
# Characters per line of code and output a reader can see (shown or folded cells): at 1280 px
# the book's code column holds 74 characters without a scroll bar (measured in Chromium).
MAX_SHOWN_WIDTH = 74
MAX_CODE_WIDTH = 100       # every other code line (cells removed from the book)
MAX_SHOWN_CELL_LINES = 30  # code cells a reader sees unfolded; plumbing is tagged hide/remove
MAX_TABLE_COLUMNS = 7
FOLDED_TAGS = {"hide-input", "hide-cell"}          # in the book, one click away
REMOVED_TAGS = {"remove-cell", "remove-input"}     # not in the book
# <link rel=...> values whose href the browser fetches while loading the page
FETCHED_LINK_RELS = {"stylesheet", "preload", "modulepreload"}


class _AssetCollector(HTMLParser):
    """Collect ``(tag, url)`` for every ``<script src>`` and fetched ``<link href>``."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.assets: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        attrs = {name.lower(): (value or "") for name, value in attrs}
        if tag == "script" and "src" in attrs:
            self.assets.append(("script", attrs["src"].strip()))
        elif tag == "link" and "href" in attrs:
            rels = set(attrs.get("rel", "").lower().split())
            if rels & FETCHED_LINK_RELS:
                self.assets.append((f"link rel={'/'.join(sorted(rels))}", attrs["href"].strip()))

    handle_startendtag = handle_starttag


def page_assets(page: Path) -> list[tuple[str, str]]:
    """``(tag, url)`` of the scripts, stylesheets and preloads that ``page`` loads."""
    collector = _AssetCollector()
    collector.feed(page.read_text(encoding="utf-8", errors="replace"))
    collector.close()
    return collector.assets


def is_remote(url: str) -> bool:
    return url.lower().startswith(REMOTE_PREFIXES)


def remote_assets(html_dir: Path) -> list[str]:
    """Every remote script/stylesheet/preload referenced by a ``*.html`` page under
    ``html_dir``, as ``"page: <tag> url"`` lines; empty when the book is self-contained."""
    return [
        f"{page.relative_to(html_dir)}: <{tag}> {url}"
        for page in sorted(Path(html_dir).rglob("*.html"))
        for tag, url in page_assets(page)
        if is_remote(url)
    ]


@dataclass
class BookBuild:
    html: Path
    result: subprocess.CompletedProcess


@pytest.fixture(scope="module")
def book_build(run_notebook) -> BookBuild:
    """Build the book once from the papermill-executed notebooks."""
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
    return BookBuild(html=book / "_build" / "html", result=result)


@pytest.fixture(scope="module")
def book_html(book_build) -> Path:
    """The built book's ``_build/html`` folder."""
    return book_build.html


def test_book_builds_without_warnings(book_build, run_notebook):
    result = book_build.result
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    for name in run_notebook.names():
        assert (book_build.html / "notebooks" / f"{name}.html").exists()
    assert (book_build.html / "book" / "reproduction.html").exists()


def test_book_loads_no_remote_scripts(book_html):
    pages = sorted(book_html.rglob("*.html"))
    assert (book_html / "book" / "reproduction.html") in pages, f"no built book in {book_html}"
    assert remote_assets(book_html) == []
    # MathJax is there, and served from the book itself
    mathjax = [
        (page, url) for page in pages for tag, url in page_assets(page)
        if tag == "script" and "mathjax" in url.lower()
    ]
    assert any(page.name == "reproduction.html" for page, _ in mathjax), "reproduction.html loads no MathJax"
    for page, url in mathjax:
        assert (page.parent / url.split("?")[0]).is_file(), f"{page.relative_to(book_html)}: {url} missing"


def test_remote_assets_flags_remote_urls(tmp_path):
    """The checker itself, on a hand-written page (no book build needed)."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "page.html").write_text(
        '<html><head>'
        '<script src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js"></script>'
        '<script defer src="//cdn.example.org/require.js"></script>'
        '<SCRIPT SRC=" HTTP://example.org/a.js"></SCRIPT>'
        '<link rel="stylesheet" href="https://fonts.example.org/font.css">'
        '<link rel="preload" as="font" href="https://fonts.example.org/f.woff2"/>'
        '<script src="../_static/mathjax/tex-chtml.js"></script>'
        '<script>window.MathJax = {"src": "https://not.a.script.tag"}</script>'
        '<link rel="stylesheet" href="../_static/styles/theme.css">'
        '<link rel="canonical" href="https://example.org/page.html">'
        '<a href="https://example.org">a link is not loaded</a>'
        '</head></html>'
    )
    assert remote_assets(tmp_path) == [
        "sub/page.html: <script> https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js",
        "sub/page.html: <script> //cdn.example.org/require.js",
        "sub/page.html: <script> HTTP://example.org/a.js",
        "sub/page.html: <link rel=stylesheet> https://fonts.example.org/font.css",
        "sub/page.html: <link rel=preload> https://fonts.example.org/f.woff2",
    ]
    (tmp_path / "sub" / "page.html").write_text('<script src="../_static/x.js"></script>')
    assert remote_assets(tmp_path) == []


def caption_numbers(page: Path) -> list[str]:
    """The numbers Sphinx printed in front of figure captions on ``page``, e.g. ["Figure 1"]."""
    html = page.read_text(encoding="utf-8")
    return [m.strip() for m in re.findall(r'<span class="caption-number">([^<]*)</span>', html)]


def test_paper_figures_carry_the_paper_numbers(book_html):
    """The paper's Figures 1 and 2 are the book's only numbered figures, under those names;
    every other figure is described in the text around it, without a number."""
    pages = sorted(book_html.rglob("*.html"))
    numbered = {page.relative_to(book_html).as_posix(): caption_numbers(page) for page in pages}
    numbered = {page: numbers for page, numbers in numbered.items() if numbers}
    assert numbered == {"notebooks/05_underwater_vehicle.html": ["Figure 1", "Figure 2"]}
    html = (book_html / "notebooks" / "05_underwater_vehicle.html").read_text(encoding="utf-8")
    for n in (1, 2):
        caption = re.search(rf'caption-number">Figure {n} </span><span class="caption-text">([^<]*)', html)
        assert caption and re.match(rf"\(the paper[’']s Figure {n}\)", caption.group(1)), n
    reproduction = (book_html / "book" / "reproduction.html").read_text(encoding="utf-8")
    for n in (1, 2):   # cross-references resolve to the same names
        assert re.search(rf'href="\.\./notebooks/05_underwater_vehicle\.html#[^"]*"><span[^>]*>Figure {n}<',
                         reproduction), n


def test_no_empty_index_page(book_html):
    """The book has no index entries, so it has no index page and no page links to one."""
    assert not (book_html / "genindex.html").exists()
    for page in sorted(book_html.rglob("*.html")):
        assert "genindex" not in page.read_text(encoding="utf-8"), page.relative_to(book_html)


def test_tables_fit_the_page(book_html):
    """No table in the book is wider than MAX_TABLE_COLUMNS columns (transpose wide ones)."""
    for page in sorted(book_html.rglob("*.html")):
        html = page.read_text(encoding="utf-8")
        for row in re.findall(r"<tr[^>]*>(.*?)</tr>", html, flags=re.S):
            columns = len(re.findall(r"<t[hd][\s>]", row))
            assert columns <= MAX_TABLE_COLUMNS, (page.relative_to(book_html), columns)


def code_cells(notebook: Path):
    for cell in json.loads(notebook.read_text(encoding="utf-8"))["cells"]:
        if cell["cell_type"] == "code":
            yield "".join(cell["source"]), set(cell.get("metadata", {}).get("tags", []))


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_code_fits_and_shown_cells_are_short(notebook):
    for source, tags in code_cells(notebook):
        width = MAX_CODE_WIDTH if tags & REMOVED_TAGS else MAX_SHOWN_WIDTH
        for line in source.splitlines():
            assert len(line) <= width, (notebook.name, len(line), line)
        if not tags & (FOLDED_TAGS | REMOVED_TAGS):
            assert source.count("\n") + 1 <= MAX_SHOWN_CELL_LINES, (notebook.name, source[:80])


def test_printed_output_fits_the_page(book_html):
    """Printed output (stdout, warnings) of every chapter fits the code column at 1280 px.
    The parameters cell papermill injects into the CI book (temporary paths) is not checked."""
    for page in sorted((book_html / "notebooks").glob("*.html")):
        html = page.read_text(encoding="utf-8")
        html = re.sub(r'<div class="cell tag_injected-parameters.*?(?=<div class="cell )', "", html,
                      flags=re.S)
        for block in re.findall(r'<div class="cell_output docutils container">(.*?)</pre>', html,
                                flags=re.S):
            for line in unescape(re.sub(r"<[^>]+>", "", block.split("<pre>", 1)[-1])).splitlines():
                assert len(line) <= MAX_SHOWN_WIDTH, (page.name, len(line), line)


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebooks_cite_what_readers_have(notebook):
    """Cite the paper or a chapter, never the developers' notes (MATH.md and its sections)."""
    text = notebook.read_text(encoding="utf-8")
    assert "MATH" not in text, notebook.name
    assert sum("parameters" in tags for _, tags in code_cells(notebook)) == 1, notebook.name


def test_one_build_command():
    """The reproduction page gives the one build command, with -W, and no other."""
    text = (ROOT / "book" / "reproduction.md").read_text(encoding="utf-8")
    commands = re.findall(r"jupyter-book build[^`\n]*", text)
    assert commands and all(c.strip() == "jupyter-book build . -W" for c in commands), commands
