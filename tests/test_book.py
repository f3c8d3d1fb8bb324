"""The CI book build: every notebook executed by papermill at reduced cost, then
``jupyter-book build -W`` (warnings are errors) with execution turned off.

The book is built once per module (``book_build``). The tests check that the build is clean;
that no built page loads a script, stylesheet or preload from the network (the book must read
right offline: MathJax is served from ``_static/mathjax``); that the paper's two figures are the
book's only numbered figures, "Figure 1" and "Figure 2" in chapter 5; that there is no empty
index page; that tables fit a 1280 px page; that the prose has no plain-text exponents, escaped
underscores or Python reprs outside math and code; and that the reproduction page lists every
verdict the chapters recorded, row for row, and every verdict their tables show. The source
checks (code width, length of the code cells a reader sees) need no build."""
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

from conftest import REPRODUCTION, ROOT, check_cost_record
from test_api_reference import documented_pages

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


def test_every_public_name_has_its_api_page(book_html):
    """Every entry of the API reference (book/api.md, tests/test_api_reference.py) has its page,
    generated from the docstring, with the object's anchor on it."""
    missing = []
    for name, page in documented_pages().items():
        html = book_html / "book" / "generated" / f"{page}.html"
        text = html.read_text(encoding="utf-8") if html.is_file() else ""
        if f'id="{page}"' not in text and f'id="module-{page}"' not in text:
            missing.append(name)
    assert missing == []
    assert "generated/srkmk.solve.html" in (book_html / "book" / "api.html").read_text(encoding="utf-8")


def test_book_loads_no_remote_scripts(book_html):
    pages = sorted(book_html.rglob("*.html"))
    assert (book_html / "notebooks" / f"{REPRODUCTION}.html") in pages, f"no built book in {book_html}"
    assert remote_assets(book_html) == []
    # MathJax is there, and served from the book itself
    mathjax = [
        (page, url) for page in pages for tag, url in page_assets(page)
        if tag == "script" and "mathjax" in url.lower()
    ]
    assert any(page.stem == REPRODUCTION for page, _ in mathjax), "the reproduction page loads no MathJax"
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
    reproduction = (book_html / "notebooks" / f"{REPRODUCTION}.html").read_text(encoding="utf-8")
    for n in (1, 2):   # cross-references resolve to the same names
        assert re.search(rf'href="05_underwater_vehicle\.html#[^"]*"><span[^>]*>Figure {n}<', reproduction), n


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


def test_code_cites_what_readers_have():
    """Docstrings and comments of the library, its benchmark and the tests cite the paper, the
    literature or a chapter of the book, never the developers' notes, which this repository does
    not hold (MATH.md and its sections)."""
    notes = re.compile(r"MATH(?:\.md|\s*§)")
    sources = [p for folder in ("srkmk", "benchmarks", "tests") for p in sorted((ROOT / folder).rglob("*.py"))
               if p != Path(__file__).resolve()]
    found = [f"{p.relative_to(ROOT)}:{n}" for p in sources
             for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if notes.search(line)]
    assert sources, ROOT
    assert found == []


def test_one_build_command():
    """The reproduction page gives the one build command, with -W, and no other."""
    cells = json.loads((ROOT / "notebooks" / f"{REPRODUCTION}.ipynb").read_text(encoding="utf-8"))["cells"]
    text = "".join("".join(cell["source"]) for cell in cells if cell["cell_type"] == "markdown")
    commands = re.findall(r"jupyter-book build[^`\n]*", text)
    assert commands and all(c.strip() == "jupyter-book build . -W" for c in commands), commands


# --- the text a reader sees, outside math and code ------------------------------------------------

VOID_TAGS = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}
SKIPPED_TAGS = {"script", "style", "pre", "code", "head", "svg"}
# plain-text exponents and escapes that mean a symbol was not written as MyST math, and dollar
# signs that mean math was not parsed (e.g. glued Markdown without the myst format)
PLAIN_MARKUP = (r"\_", "^-", "^{", "$")
# Python reprs: dicts and lists of strings, numpy scalars and arrays, lists of three or more integers
PYTHON_REPR = re.compile(r"\{\s*['\"][^'\"]*['\"]\s*:|\[\s*'[^']*'\s*[,\]]|\b(?:array|np\.\w+)\(|\[\d+(?:, \d+){2,}\]")


class _TextCollector(HTMLParser):
    """The text of a page outside math (``class="math ..."``), code, scripts and styles."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.parts: list[str] = []
        self._skip = 0   # depth inside a skipped element

    def handle_starttag(self, tag, attrs):
        if tag in VOID_TAGS:
            return
        classes = (dict(attrs).get("class") or "").split()
        if self._skip or tag in SKIPPED_TAGS or "math" in classes:
            self._skip += 1

    def handle_endtag(self, tag):
        if tag not in VOID_TAGS and self._skip:
            self._skip -= 1

    def handle_data(self, data):
        if not self._skip:
            self.parts.append(data)


def page_text(page: Path) -> str:
    """The text a reader sees on ``page`` outside math and code, whitespace collapsed."""
    collector = _TextCollector()
    collector.feed(page.read_text(encoding="utf-8"))
    return " ".join(" ".join(collector.parts).split())


def test_page_text_skips_math_and_code():
    """The checker itself, on a hand-written page (no book build needed)."""
    page = ('<html><head><title>t</title></head><body><p>Δ = <span class="math notranslate">\\(2^{-8}\\)</span>'
            ' and <code>sk.mr_terms</code><br>ok</p><pre>h = 2^-5</pre>'
            '<div class="math">\\[x_{1}^{-1}\\]</div><p>plain 2^-8</p></body></html>')
    collector = _TextCollector()
    collector.feed(page)
    text = " ".join(" ".join(collector.parts).split())
    assert text == "Δ = and ok plain 2^-8"
    assert PYTHON_REPR.search("{'EM': 0, 'SRI2': 1}") and PYTHON_REPR.search("['a', 'b']")
    assert PYTHON_REPR.search("levels [3, 4, 5]") and not PYTHON_REPR.search("0.712 [0.561, 0.896]")


class _MathCollector(_TextCollector):
    """The source text of a page's math (``class="math ..."``), which MathJax renders."""

    def __init__(self):
        super().__init__()
        self._math = 0   # depth inside a math element

    def handle_starttag(self, tag, attrs):
        if tag in VOID_TAGS:
            return
        if self._math or "math" in (dict(attrs).get("class") or "").split():
            self._math += 1

    def handle_endtag(self, tag):
        if tag not in VOID_TAGS and self._math:
            self._math -= 1

    def handle_data(self, data):
        if self._math:
            self.parts.append(data)


def math_text(html: str) -> str:
    collector = _MathCollector()
    collector.feed(html)
    return " ".join(collector.parts)


def test_math_text_reads_only_math():
    page = ('<p>a\\_b <span class="math notranslate">\\(x \\qquad (\\texttt{sk.llg\\_xi})\\)</span></p>'
            '<div class="math notranslate">\\[y_1\\]</div>')
    assert math_text(page) == "\\(x \\qquad (\\texttt{sk.llg\\_xi})\\) \\[y_1\\]"


def test_no_escaped_underscore_in_math(book_html):
    """MathJax shows ``\\_`` in text mode (``\\texttt{sk.llg\\_xi}``) as a backslash and an
    underscore: code names belong in prose, as code, not inside math."""
    found = [(page.relative_to(book_html).as_posix(), text[max(0, i - 40):i + 40])
             for page in book_pages(book_html) for text in [math_text(page.read_text(encoding="utf-8"))]
             for i in [m.start() for m in re.finditer(re.escape("\\_"), text)]]
    assert found == []


def book_pages(book_html: Path) -> list[Path]:
    pages = [p for p in sorted(book_html.rglob("*.html")) if p.name not in ("search.html",)]
    assert pages, f"no pages in {book_html}"
    return pages


def test_symbols_are_math_in_the_text(book_html):
    """No escaped underscore, no plain exponent (``^-``, ``^{``) and no unparsed ``$`` outside math
    and code: every symbol in prose, captions, tables and headings is MyST math."""
    found = [(page.relative_to(book_html).as_posix(), text[max(0, i - 40):i + 40])
             for page in book_pages(book_html) for text in [page_text(page)]
             for mark in PLAIN_MARKUP for i in [m.start() for m in re.finditer(re.escape(mark), text)]]
    assert found == []


def test_no_python_reprs_in_the_text(book_html):
    """No Python dict, list, array or numpy-scalar repr in prose, captions or tables."""
    found = [(page.relative_to(book_html).as_posix(), m.group(0), text[max(0, m.start() - 40):m.end() + 40])
             for page in book_pages(book_html) for text in [page_text(page)] for m in PYTHON_REPR.finditer(text)]
    assert found == []


# --- the reproduction page against the chapters' records -----------------------------------------

class _TableCollector(HTMLParser):
    """Every table of a page as a list of rows, each a list of cell texts (math kept as text)."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tables: list[list[list[str]]] = []
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th") and self.tables:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append(" ".join("".join(self._cell).split()))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def page_tables(page: Path) -> list[list[list[str]]]:
    collector = _TableCollector()
    collector.feed(page.read_text(encoding="utf-8"))
    return collector.tables


def rendered(text: str) -> str:
    """Text as Sphinx renders MyST markdown, for comparison: math delimiters, bold and code
    markers dropped, typographic quotes made plain, whitespace collapsed."""
    for old, new in (("\\(", ""), ("\\)", ""), ("$", ""), ("**", ""), ("`", ""), ("’", "'"), ("‘", "'"),
                     ("“", '"'), ("”", '"')):
        text = text.replace(old, new)
    return " ".join(text.split())


def interval_text(measured: float, lo: float, hi: float) -> str:
    return f"{measured:.3f} [{lo:.3f}, {hi:.3f}]"


def expected_cells(row: dict) -> list[str]:
    """The five cells the reproduction page must show for one claims.json row (claim, paper,
    measured, verdict, set-up), written out here independently of srkmk.book.records."""
    def plain(value):
        return "—" if value is None else (value if isinstance(value, str) else f"{value:g}")

    measured = row["measured"]
    if isinstance(measured, float) and row["lo"] is not None:
        measured = interval_text(measured, row["lo"], row["hi"])
    elif isinstance(measured, float) and row["rule"] == "bound":
        mantissa, exponent = f"{measured:.1e}".split("e")
        measured = ("0" if measured == 0 else f"{measured:.3g}" if 1e-2 <= abs(measured) < 1e3
                    else f"{mantissa}\\times10^{{{int(exponent)}}}")
    elif isinstance(measured, float):
        measured = f"{measured:.3f}"
    return [rendered(plain(v)) for v in (row["claim"], row["paper"], measured, row["verdict"], row["setup"])]


def chapter_records(run_notebook) -> dict:
    """chapter name -> its claims.json, for every chapter the CI book ran."""
    records = {}
    for name in run_notebook.chapters():
        path = run_notebook.root / "outputs" / name / "claims.json"
        if path.is_file():
            records[name] = json.loads(path.read_text())
    return records


def toc_chapters() -> list[str]:
    """The notebooks the book's table of contents lists, but the reproduction page."""
    names = re.findall(r"^\s*-\s*file:\s*notebooks/(\S+)", (ROOT / "_toc.yml").read_text(), flags=re.M)
    return [name for name in names if name != REPRODUCTION]


def test_every_chapter_records_its_verdicts(book_build, run_notebook):
    """Every chapter in the table of contents wrote claims.json and cost.json with at least one
    claim, and the reproduction page is the last chapter, followed by the API reference and the
    bibliography."""
    names = re.findall(r"^\s*-\s*file:\s*(\S+)", (ROOT / "_toc.yml").read_text(), flags=re.M)
    assert names[-3:] == [f"notebooks/{REPRODUCTION}", "book/api", "book/bibliography"], names
    assert sorted(toc_chapters()) == run_notebook.chapters()
    records = chapter_records(run_notebook)
    missing = [name for name in toc_chapters() if name not in records]
    assert missing == [], f"chapters without claims.json: {missing}"
    for name, record in records.items():
        assert record["chapter"] == name and record["claims"], name
        cost = json.loads((run_notebook.root / "outputs" / name / "cost.json").read_text())
        check_cost_record(cost, run_notebook.seconds[name])


def test_reproduction_rows_equal_the_chapters_records(book_build, run_notebook):
    """The reproduction page's claims tables are the chapters' claims.json, row for row and in
    order, and its own JSON holds the same rows."""
    records = chapter_records(run_notebook)
    assert records, "no chapter wrote claims.json"
    expected = [expected_cells(row) for name in sorted(records) for row in records[name]["claims"]]
    page = book_build.html / "notebooks" / f"{REPRODUCTION}.html"
    header = ["claim", "paper", "measured", "verdict", "set-up"]
    tables = [t for t in page_tables(page) if t and t[0] == header]
    shown = [[rendered(cell) for cell in row] for table in tables for row in table[1:]]
    assert shown == expected
    own = json.loads((run_notebook.root / "outputs" / REPRODUCTION / "reproduction.json").read_text())
    assert [{k: v for k, v in row.items() if k != "chapter"} for row in own["claims"]] == \
        [row for name in sorted(records) for row in records[name]["claims"]]
    assert own["missing"] == []
    # the list of what does not reproduce: every row whose verdict says it failed, in order
    negative = {"does not reproduce", "control fails", "inconsistent", "fails", "disagrees"}
    failed = [[cells[0], cells[2], cells[3]] for cells in expected if cells[3] in negative]
    failures = [t for t in page_tables(page)
                if t and t[0] == ["chapter", "claim", "measured", "verdict", "finding"]]
    assert len(failures) == (1 if failed else 0)
    assert [[rendered(c) for c in row[1:4]] for table in failures for row in table[1:]] == failed


ORDER_CELL = re.compile(r"(-?\d+\.\d{3}) \[(-?\d+\.\d{3}), (-?\d+\.\d{3})\](?:, (.+))?$")
VERDICT_WORDS = {"reproduces", "does not reproduce", "inconclusive", "control holds", "control fails",
                 "consistent", "inconsistent"}


def shown_verdicts(page: Path) -> list[tuple[str, str]]:
    """(order with interval, verdict) for every table row of a chapter that shows both, either
    in one cell ("0.505 [0.492, 0.518], consistent") or in an interval cell and a verdict cell."""
    pairs = []
    for table in page_tables(page):
        for row in table[1:]:
            verdicts = [rendered(c) for c in row if rendered(c) in VERDICT_WORDS]
            for cell in row:
                m = ORDER_CELL.match(rendered(cell))
                if m and m.group(4) in VERDICT_WORDS:
                    pairs.append((m.group(0).rsplit(", ", 1)[0], m.group(4)))
                elif m and m.group(4) is None and len(verdicts) == 1:
                    pairs.append((m.group(0), verdicts[0]))
    return pairs


def test_every_verdict_a_chapter_shows_is_recorded(book_build, run_notebook):
    """Every order-and-verdict pair in a chapter's tables is one of the chapter's claims.json rows,
    so no verdict a chapter computes and shows is missing from the reproduction page."""
    records = chapter_records(run_notebook)
    assert records, "no chapter wrote claims.json"
    for name, record in records.items():
        recorded = {(interval_text(r["measured"], r["lo"], r["hi"]), r["verdict"])
                    for r in record["claims"] if isinstance(r["measured"], float) and r["lo"] is not None}
        shown = shown_verdicts(book_build.html / "notebooks" / f"{name}.html")
        assert [pair for pair in shown if pair not in recorded] == [], name


ANY_INTERVAL = re.compile(r"^-?\d+(?:\.\d+)? \[-?\d+(?:\.\d+)?, -?\d+(?:\.\d+)?\]")


def short_orders(page: Path) -> list[str]:
    """Cells of a table with a verdict column that give an order with an interval at fewer or more
    than three decimals (``1 [0.986, 1.021]`` reads like the claim echoed back)."""
    found = []
    for table in page_tables(page):
        for row in table[1:]:
            if any(rendered(c) in VERDICT_WORDS for c in row):
                found += [rendered(c) for c in row if ANY_INTERVAL.match(rendered(c))
                          and not ORDER_CELL.match(rendered(c))]
    return found


def test_short_orders_are_found(tmp_path):
    page = tmp_path / "p.html"
    page.write_text("<table><tr><th>claim</th><th>measured</th><th>verdict</th></tr>"
                    "<tr><td>a</td><td>1 [0.986, 1.021]</td><td>consistent</td></tr>"
                    "<tr><td>b</td><td>1.003 [0.986, 1.021]</td><td>consistent</td></tr></table>")
    assert short_orders(page) == ["1 [0.986, 1.021]"]


def test_orders_beside_a_verdict_have_three_decimals(book_html):
    found = {page.relative_to(book_html).as_posix(): short_orders(page) for page in book_pages(book_html)}
    assert {page: cells for page, cells in found.items() if cells} == {}


def test_every_failed_row_belongs_to_a_finding(book_html):
    """The reproduction page's failures table gives every row a finding, and the text's counts of
    rows and findings are those of the table."""
    page = book_html / "notebooks" / "99_reproduction.html"
    tables = [t for t in page_tables(page) if t and [rendered(c) for c in t[0]][-1:] == ["finding"]]
    assert len(tables) == 1, "no failures table with a finding column"
    rows = [[rendered(c) for c in row] for row in tables[0][1:]]
    assert [row for row in rows if row[-1] == "none"] == []
    text = page_text(page)
    m = re.search(r"(\d+) failed rows? fall into (\d+) findings?", text)
    assert m, "the page does not count its failed rows and findings"
    assert (int(m.group(1)), int(m.group(2))) == (len(rows), len({row[-1] for row in rows}))


#: The longest inline math a claim's text may hold: MathJax does not break math, so a longer one
#: sets the least width of its table column (a 20-symbol SDE in a set-up pushed chapter 7's table
#: past the page, with its set-up column behind a scrollbar).
MAX_TABLE_MATH_SYMBOLS = 18


def test_claims_hold_no_math_too_wide_for_a_table_column(run_notebook):
    from test_book_sources import rendered_symbols

    wide = [(name, key, math) for name, record in chapter_records(run_notebook).items()
            for row in record["claims"] for key in ("claim", "setup", "paper") if isinstance(row[key], str)
            for math in re.findall(r"\$([^$]+)\$", row[key]) if rendered_symbols(math) > MAX_TABLE_MATH_SYMBOLS]
    assert wide == []
