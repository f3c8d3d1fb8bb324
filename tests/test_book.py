"""The CI book build: every notebook executed by papermill at reduced cost, then
``jupyter-book build -W`` (warnings are errors) with execution turned off.

The book is built once per module (``book_build``); one test checks that the build is
clean, another that no built page loads a script, stylesheet or preload from the network
(the book must read right offline: MathJax is served from ``_static/mathjax``)."""
from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from html.parser import HTMLParser
from pathlib import Path

import pytest

from conftest import ROOT

REMOTE_PREFIXES = ("http:", "https:", "//")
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
