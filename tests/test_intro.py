"""The introduction's "How the book is organised" names every page of the table of contents, in
its order, and nothing else."""
from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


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
