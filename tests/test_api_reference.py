"""The book's API reference (book/api.md) lists every public name, and nothing else.

The page documents each name of ``srkmk.__all__``, ``srkmk.models.__all__`` and
``srkmk.book.__all__`` in an ``autosummary`` table under its namespace (``.. currentmodule::``),
from which Sphinx generates one page per object, and each public module (its docstring). The paper's vehicle is in both ``srkmk`` and
``srkmk.models``: its five names are documented once, flat, and the models section names them
as aliases ("`srkmk.models.auv_sde` is {py:func}`srkmk.auv_sde`"). That every entry has its
generated page in the built book is checked in tests/test_book.py, which builds it. These checks
read the page's source and need no build."""
from __future__ import annotations

import importlib
import pkgutil
import re

import pytest

from conftest import ROOT

API_PAGE = ROOT / "book" / "api.md"
NAMESPACES = ("srkmk", "srkmk.models", "srkmk.book")
_MISSING = object()


def autosummary_entries(page: str) -> list[str]:
    """The full names in the page's ``autosummary`` tables: ``currentmodule`` + entry."""
    names, module = [], None
    for block in re.findall(r"```\{eval-rst\}\n(.*?)```", page, flags=re.S):
        lines = block.splitlines()
        for i, line in enumerate(lines):
            if match := re.match(r"\.\. currentmodule:: (\S+)", line):
                module = match.group(1)
            elif line.startswith(".. autosummary::"):
                for entry in lines[i + 1:]:
                    if entry and not entry.startswith(" "):
                        break
                    entry = entry.strip()
                    if entry and not entry.startswith(":"):
                        names.append(f"{module}.{entry.lstrip('~')}")
    return names


def alias_entries(page: str) -> dict[str, str]:
    """``alias -> documented name`` for the entries that name another entry's object."""
    return dict(re.findall(r"`([\w.]+)`\s+is\s+\{py:\w+\}`([\w.]+)`", page))


def public_names() -> list[str]:
    """Every name the three public namespaces export, in full."""
    return [f"{namespace}.{name}" for namespace in NAMESPACES
            for name in importlib.import_module(namespace).__all__]


def public_modules() -> list[str]:
    """The package's modules but the private ones (``_lanes``) and the benchmark CLI."""
    import srkmk
    return [info.name for info in pkgutil.walk_packages(srkmk.__path__, "srkmk.")
            if not any(part.startswith("_") for part in info.name.split("."))
            and not info.name.startswith("srkmk.bench")]


def resolve(fullname: str):
    """The object ``fullname`` names (a module is imported), or ``_MISSING``."""
    module, _, name = fullname.rpartition(".")
    try:
        return importlib.import_module(fullname)
    except ImportError:
        return getattr(importlib.import_module(module), name, _MISSING)


def reference_problems(page: str) -> list[str]:
    """What is wrong with the page's entries: a public name or module without an entry, an entry
    for a name that does not exist or is not public, a name listed twice, or an alias for another
    object."""
    entries, aliases = autosummary_entries(page), alias_entries(page)
    listed = entries + list(aliases)
    public = list(dict.fromkeys(public_names() + public_modules()))   # srkmk.models is both
    problems = [f"{name} has no entry" for name in public if name not in listed]
    problems += [f"{name} is listed {listed.count(name)} times" for name in sorted(set(listed))
                 if listed.count(name) > 1]
    problems += [f"{name} is not an object" for name in listed if resolve(name) is _MISSING]
    problems += [f"{name} is not public" for name in listed if name not in public]
    problems += [f"{alias} is not {target}" for alias, target in aliases.items()
                 if target not in entries or resolve(alias) is not resolve(target)]
    return problems


def new_problems(changed: str, page: str) -> list[str]:
    """The problems of ``changed`` that ``page`` does not have."""
    before = reference_problems(page)
    return [problem for problem in reference_problems(changed) if problem not in before]


def documented_pages() -> dict[str, str]:
    """Each public name -> the name of its generated page (``book/generated/<page>.html``)."""
    page = API_PAGE.read_text(encoding="utf-8")
    pages = {name: name for name in autosummary_entries(page)}
    pages.update(alias_entries(page))
    return pages


def test_every_public_name_has_one_entry():
    page = API_PAGE.read_text(encoding="utf-8")
    assert reference_problems(page) == []
    assert len(autosummary_entries(page)) + len(alias_entries(page)) == len(set(public_names() + public_modules()))


@pytest.mark.parametrize("name", ["solve", "ManifoldSDE", "models", "mr_terms", "heun", "book.records"])
def test_the_check_sees_a_missing_name(name):
    """Removing one entry from the page is reported: the test can fail."""
    page = API_PAGE.read_text(encoding="utf-8")
    dropped = re.sub(rf"(?m)^   {name}\n", "", page, count=1)
    assert dropped != page
    assert new_problems(dropped, page) == [f"srkmk.{name} has no entry"]


def test_the_check_sees_entries_that_are_not_public():
    page = API_PAGE.read_text(encoding="utf-8")
    extra = page.replace("   solve\n", "   solve\n   _jit\n   no_such_name\n", 1)
    assert new_problems(extra, page) == [
        "srkmk.no_such_name is not an object", "srkmk._jit is not public", "srkmk.no_such_name is not public"]
    alias = page.replace("`srkmk.models.auv_sde` is {py:func}`srkmk.auv_sde`",
                         "`srkmk.models.auv_sde` is {py:func}`srkmk.auv_casimirs`")
    assert new_problems(alias, page) == ["srkmk.models.auv_sde is not srkmk.auv_casimirs"]


def test_generated_stubs_are_not_committed():
    """autosummary writes book/generated/ at every build; git ignores it."""
    assert "book/generated/" in (ROOT / ".gitignore").read_text().splitlines()
