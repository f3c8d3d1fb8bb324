"""The house: every module imports on its own, the modules' imports form no cycle, and no
import hides inside a function except one that defers a heavy or optional package.

A function-level import used to dodge a cycle is a room doing two jobs (STYLE.md); the
graph below is built from the modules' own source, so a new cycle fails here whatever
order the modules happen to be imported in.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "srkmk"
#: Packages a function may import on use, because they are heavy to import or optional.
DEFERRABLE = {"scipy", "matplotlib", "dask", "distributed", "cloudpickle", "tqdm"}


def module_names() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def source(name: str) -> Path:
    path = PACKAGE.parent.joinpath(*name.split("."))
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


def resolve(node: ast.ImportFrom | ast.Import, module: str) -> list[str]:
    """The absolute names a node imports (for ``from . import x``, the submodule x if it is one)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    package = module if source(module).name == "__init__.py" else module.rpartition(".")[0]
    if node.level:
        base = package.split(".")
        base = base[: len(base) - node.level + 1]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module
    names = [target]
    known = set(module_names())
    names += [f"{target}.{alias.name}" for alias in node.names if f"{target}.{alias.name}" in known]
    return names


def imports(module: str) -> tuple[set[str], list[tuple[int, str]]]:
    """(srkmk modules imported at module level, [(line, imported name)] of imports inside functions)."""
    tree = ast.parse(source(module).read_text())
    known = set(module_names())
    top, inner = set(), []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                visit(child, True)
            elif isinstance(child, (ast.Import, ast.ImportFrom)):
                for name in resolve(child, module):
                    if in_function:
                        inner.append((child.lineno, name))
                    elif name in known and name != module and not module.startswith(name + "."):
                        top.add(name)  # (a package is initialised before its modules: no edge to it)
            else:
                visit(child, in_function)

    visit(tree, False)
    return top, inner


def test_the_library_has_modules():
    assert {"srkmk", "srkmk.integrate", "srkmk.solver", "srkmk.sri", "srkmk._runner", "srkmk.ensemble"} \
        <= set(module_names())


@pytest.mark.parametrize("module", module_names())
def test_module_imports_in_a_fresh_interpreter(module):
    result = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True,
                            cwd=PACKAGE.parent)
    assert result.returncode == 0, result.stderr[-2000:]


def test_no_import_cycle():
    graph = {m: imports(m)[0] for m in module_names()}
    # a package's __init__ re-exports its modules: edges into a package are edges into __init__
    state, path = {}, []

    def visit(m):
        state[m] = "open"
        path.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                cycle = path[path.index(n):] + [n]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n)
        path.pop()
        state[m] = "done"

    for m in graph:
        if m not in state:
            visit(m)


def test_the_checker_finds_a_cycle(tmp_path, monkeypatch):
    # the cycle check must be able to fail: a two-module package that imports itself around
    pkg = tmp_path / "srkmk"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("from .a import x\n\ndef f():\n    from . import a\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", pkg)
    assert imports("srkmk.b") == ({"srkmk.a"}, [(4, "srkmk"), (4, "srkmk.a")])
    with pytest.raises(AssertionError, match="import cycle"):
        test_no_import_cycle()


def test_function_level_imports_only_defer_heavy_packages():
    offenders = []
    for module in module_names():
        lines = source(module).read_text().splitlines()
        for line, name in imports(module)[1]:
            root = name.split(".")[0]
            if root not in DEFERRABLE:
                offenders.append(f"{module}:{line} imports {name} inside a function")
            elif "#" not in lines[line - 1]:
                offenders.append(f"{module}:{line} defers {name} without a comment saying why")
    assert not offenders, "\n".join(offenders)


def test_readme_layout_table_matches_the_tree():
    # the README's table of paths: every path it names exists, and every library module is named
    readme = (PACKAGE.parent / "README.md").read_text()
    table = readme[readme.index("| path | contents |"):]
    table = table[:table.index("\n\n")]
    named = set()
    for row in table.splitlines():
        if row.startswith("| `"):
            named |= {cell.strip("`") for cell in row.split("|")[1].replace(",", " ").split()}
    missing = sorted(p for p in named if not (PACKAGE.parent / p).exists())
    assert not missing, f"README names paths that do not exist: {missing}"
    modules = {str(p.relative_to(PACKAGE.parent)) for p in PACKAGE.glob("*.py")} - {"srkmk/__init__.py"}
    unnamed = sorted(m for m in modules if m not in named and "srkmk/models/" not in m)
    assert not unnamed, f"README's table of paths does not name {unnamed}"


#: The integrator's own subpackages; everything else under srkmk/ is the core.
NOT_CORE = ("srkmk.book", "srkmk.bench")


def importers_of(package: str, graph: dict) -> list[str]:
    """The core modules whose module-level or deferred imports reach into ``package``."""
    return sorted(m for m, names in graph.items() if not m.startswith(NOT_CORE)
                  and any(n == package or n.startswith(package + ".") for n in names))


def test_the_core_does_not_import_the_book_or_the_benchmark():
    graph = {m: imports(m)[0] | {name for _, name in imports(m)[1]} for m in module_names()}
    for package in NOT_CORE:
        assert package in graph, f"{package} is missing"
        offenders = importers_of(package, graph)
        assert not offenders, f"the core imports {package}: {offenders}"


def test_the_core_check_can_fail():
    graph = {"srkmk.solver": {"srkmk.book.records"}, "srkmk.book.records": {"srkmk.studies"}}
    assert importers_of("srkmk.book", graph) == ["srkmk.solver"]


def test_the_flat_namespace_is_the_integrator():
    import srkmk
    import srkmk.book
    import srkmk.models

    assert not set(srkmk.__all__) & set(srkmk.book.__all__), "book machinery in the flat namespace"
    moved = set(srkmk.models.__all__) - {n for n in srkmk.models.__all__ if n.startswith(("auv_", "AUV"))}
    assert not moved & set(srkmk.__all__), "a model other than the paper's AUV in the flat namespace"
    assert all(hasattr(srkmk, name) for name in srkmk.__all__)
