"""Sphinx glue for the book's API reference (book/api.md), loaded from ``_config.yml``.

The reference documents each object under its public name (``srkmk.solve``, not
``srkmk.integrate.solve``), while the docstrings were written inside their own modules, as
plain text for ``help()``. These hooks make the two agree:

* a module constant's ``#:`` comment is read from the module that assigns it (autodoc reads
  only the module it documents, here the namespace ``srkmk`` that merely imports it);
* a cross-reference that names an object by another path (``verdict`` inside
  ``srkmk.studies``, ``srkmk.levy.mr_terms``) links to that object's page in the reference,
  and one to an object outside the reference (a helper, a private base class) is plain code;
  a name that does not exist still warns;
* the docstrings are written for ``help()``, in plain text: ``|x|`` is a norm and
  ``(paths, *state_shape)`` a shape, not reST substitutions or emphasis; outside literals these
  two characters are escaped before napoleon reads the docstring;
* a table's summary does not stop at "Sec." or "Eq.";
* class attributes are shown without their values, as constants are (``:no-value:`` in the
  data template);
* the stubs autosummary writes to ``book/generated/`` are built although ``_toc.yml`` does not
  list them (``only_build_toc_files`` would otherwise exclude them from every build after the
  first), and written afresh at every build.
"""
from __future__ import annotations

import importlib
import inspect
import re
import shutil
import sys
from pathlib import Path

from sphinx.ext import autosummary
from sphinx.ext.autodoc import AttributeDocumenter
from sphinx.pycode import ModuleAnalyzer

# ``literal``, `interpreted` and :role:`target` spans, left as they are
_MARKUP = re.compile(r"``.+?``|(?::[\w:.-]+:)?`[^`]+`_{0,2}")
# a star that opens a name without closing it (``*state_shape``, not ``*emphasis*``), and a bar
_PLAIN = re.compile(r"(?<![\w*\\])\*(?=[A-Za-z_]\w*(?![\w*]))|(?<!\\)\|")
_PROSE = ("data", "attribute", "property")   # documented by prose, without numpydoc sections
GENERATED = "book/generated/"   # the autosummary :toctree: of book/api.md
PACKAGE = "srkmk"


def _keep_generated_stubs(app, config):
    """Undo sphinx-external-toc's exclusion of the generated stubs (its handler runs at priority 900)."""
    config.exclude_patterns = [p for p in config.exclude_patterns if not p.startswith(GENERATED)]


def _fresh_stubs(app):
    """Delete the stubs of the last build before autosummary writes this build's: a stub left
    from a name since removed would otherwise be built, and fail."""
    shutil.rmtree(Path(app.srcdir) / GENERATED, ignore_errors=True)


def _defining_modules(obj, name):
    """The package's modules that bind ``name`` to ``obj``."""
    return [mod for modname, mod in sorted(sys.modules.items())
            if modname.split(".")[0] == PACKAGE and mod is not None and getattr(mod, name, None) is obj]


def _constant_comment(name, obj):
    """A module constant's ``#:`` comment, read where it is assigned, or None."""
    attr = name.rsplit(".", 1)[-1]
    for mod in _defining_modules(obj, attr):
        try:
            analyzer = ModuleAnalyzer.for_module(mod.__name__)
            analyzer.analyze()
        except Exception:   # a compiled or source-less module: no comments to read
            continue
        comment = analyzer.attr_docs.get(("", attr))
        if comment:
            return list(comment)
    return None


def _escape_plain(line):
    """``line`` with the plain-text ``*name`` and ``|`` escaped outside literals and roles."""
    if line.lstrip().startswith(("..", "| ")):   # a directive or a line block
        return line
    pieces, start = [], 0
    for span in _MARKUP.finditer(line):
        pieces += [_PLAIN.sub(r"\\\g<0>", line[start:span.start()]), span.group(0)]
        start = span.end()
    return "".join(pieces + [_PLAIN.sub(r"\\\g<0>", line[start:])])


def _prepare_docstring(app, what, name, obj, options, lines):
    """Before napoleon: a constant's comment as its docstring, then plain text made reST-safe."""
    if what == "data":
        lines[:] = _constant_comment(name, obj) or lines
    lines[:] = [_escape_plain(line) for line in lines]
    if what in _PROSE:
        app.env.temp_data.setdefault("srkmk_prose", {})[name] = list(lines)


def _keep_prose(app, what, name, obj, options, lines):
    """After napoleon: an attribute's docstring is prose, so undo napoleon's reading of its
    first line as ``type: description`` ("Short name in the paper's style: gEM, ...")."""
    if what in _PROSE:
        lines[:] = app.env.temp_data.get("srkmk_prose", {}).pop(name, lines)


_MISSING = object()


def _lookup(path):
    """The object a dotted ``path`` names, or ``_MISSING``."""
    parts = path.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for part in parts[cut:]:
            obj = getattr(obj, part, _MISSING)
            if obj is _MISSING:
                break
        return obj
    return _MISSING


def _public_names(env):
    """id(object) -> (objtype, public name) for every object the reference documents."""
    cache = getattr(env.app, "_srkmk_public_names", None)   # ids: per process, never pickled
    if cache is None:
        cache = {}
        for fullname, entry in env.get_domain("py").objects.items():
            if entry.aliased or entry.objtype == "module":
                continue
            obj = _lookup(fullname)
            if obj is not _MISSING and not isinstance(obj, (int, str, type(None))):   # interned
                cache.setdefault(id(obj), (entry.objtype, fullname))
        env.app._srkmk_public_names = cache
    return cache


def _resolve_by_object(app, env, node, contnode):
    """Link a Python reference that names a documented object by another path: in the scope of
    the page's object and of the modules it and its bases were written in, else by the one object
    the name means in the package; an object outside the reference is plain code."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = [module and f"{module}.{cls}" if cls else None, module]
    # the modules where the documented object, or the class and its bases, were written
    page = node["refdoc"].rsplit("/", 1)[-1] if node["refdoc"].startswith(GENERATED) else None
    for context in (_lookup(f"{module}.{cls}") if module and cls else _MISSING,
                    _lookup(page) if page else _MISSING):
        for base in inspect.getmro(context) if inspect.isclass(context) else [context]:
            defined_in = getattr(base, "__module__", None)
            if isinstance(defined_in, str):
                scopes += [defined_in, f"{defined_in}.{base.__qualname__}" if inspect.isclass(base) else None]
    candidates = [target] + [f"{scope}.{target}" for scope in scopes if scope]
    public = _public_names(env)
    for path in candidates:
        obj = _lookup(path)
        if obj is _MISSING or id(obj) not in public:
            continue
        _, fullname = public[id(obj)]
        return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder, "obj", fullname,
                                                 node, contnode)
    # a name that one module of the package binds to one object (a summary on book/api.md is
    # read without the context of its module)
    found = {id(obj): obj for mod in list(sys.modules.values())
             if getattr(mod, "__name__", "").split(".")[0] == PACKAGE
             for obj in [_lookup(f"{mod.__name__}.{target}")] if obj is not _MISSING}
    if len(found) == 1 and id(obj := next(iter(found.values()))) in public:
        return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder, "obj",
                                                 public[id(obj)][1], node, contnode)
    # an object that exists but is not in the reference (a helper, a base class): plain code
    if found or any(_lookup(path) is not _MISSING for path in candidates):
        return contnode
    return None


class _AttributeDocumenter(AttributeDocumenter):
    """A class attribute without its value: the docstring says what it holds (the values are
    reprs such as the LaTeX axis labels of the studies)."""

    def should_suppress_value_header(self) -> bool:
        return True


def setup(app):
    # the summaries in the tables are first sentences; "(Sec. 2.4)" and "Eq. (5)" end none
    autosummary.WELL_KNOWN_ABBREVIATIONS = tuple(sorted(
        set(autosummary.WELL_KNOWN_ABBREVIATIONS) | {"Sec.", "Secs.", "Eq.", "Eqs.", "Thm.", "Fig.", "cf."}))
    app.setup_extension("sphinx.ext.autodoc")
    app.add_autodocumenter(_AttributeDocumenter, override=True)
    app.connect("config-inited", _keep_generated_stubs, priority=950)
    app.connect("builder-inited", _fresh_stubs, priority=400)   # autosummary writes them at 500
    app.connect("autodoc-process-docstring", _prepare_docstring, priority=400)   # napoleon: 500
    app.connect("autodoc-process-docstring", _keep_prose, priority=600)
    app.connect("missing-reference", _resolve_by_object)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
