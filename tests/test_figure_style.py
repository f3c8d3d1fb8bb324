"""Every figure of the book shares one matplotlib style, ``srkmk.book.STYLE``.

The style sets the figure's width to the page's column and the legend and tick sizes, so a
legend reads at page width without zooming. These checks are static (no notebook is run):

* every notebook that imports matplotlib calls ``plt.style.use(skb.STYLE)`` in that cell;
* no notebook, and no plotting code of the library, asks for a figure wider than the style's
  (``figsize=(w, h)`` with a literal ``w``), or for a font size (``fontsize``,
  ``title_fontsize``, ``labelsize``, as a number or a name such as ``"small"``) below the
  style's legend size.

One check runs the chapters (at the test suite's reduced parameters, marked ``notebook``):
every figure a chapter shows, legends and labels included, is at most the column's width, so
the page never scales it, and its text, down.
"""
import ast
import base64
import json
import re
import warnings
from pathlib import Path

import matplotlib
import pytest
from matplotlib import font_manager

import srkmk.book as skb

from conftest import PARAMS, REPRODUCTION

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
LIBRARY = sorted((ROOT / "srkmk").rglob("*.py"))
STYLE = matplotlib.rc_params_from_file(skb.STYLE, use_default_template=False)
WIDTH = STYLE["figure.figsize"][0]
LEGEND_SIZE = STYLE["legend.fontsize"]
SIZE_KEYWORDS = ("fontsize", "title_fontsize", "labelsize")
USES_STYLE = re.compile(r"^plt\.style\.use\(skb\.STYLE\)\s*(#.*)?$", re.M)


def code_cells(path: Path) -> list[str]:
    cells = json.loads(path.read_text())["cells"]
    return ["".join(c["source"]) for c in cells if c["cell_type"] == "code"]


def parse(source: str) -> ast.AST:
    # IPython magics and shell lines are not Python; blank them, keeping line numbers
    code = "\n".join("" if line.lstrip()[:1] in "%!" else line for line in source.splitlines())
    with warnings.catch_warnings():   # a chapter's invalid escape is not this test's concern
        warnings.simplefilter("ignore")
        return ast.parse(code)


def points(value) -> float | None:
    """A font size in points, a name ("small") resolved at the style's base size."""
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str) and value in font_manager.font_scalings:
        return font_manager.font_scalings[value] * STYLE["font.size"]
    return None


def offences(source: str) -> list[str]:
    """Each keyword in ``source`` that asks for a figure wider than the style's or a font
    size below its legend size, with the line that says it."""
    found = []
    for node in ast.walk(parse(source)):
        if not isinstance(node, ast.Call):
            continue
        for kw in node.keywords:
            if kw.arg == "figsize" and isinstance(kw.value, ast.Tuple) and kw.value.elts:
                width = kw.value.elts[0]
                if isinstance(width, ast.Constant) and width.value > WIDTH:
                    found.append(f"line {node.lineno}: figsize width {width.value} > the "
                                 f"style's {WIDTH}: {ast.unparse(node)[:90]}")
            elif kw.arg in SIZE_KEYWORDS and isinstance(kw.value, ast.Constant):
                size = points(kw.value.value)
                if size is not None and size < LEGEND_SIZE:
                    found.append(f"line {node.lineno}: {kw.arg}={kw.value.value!r} ({size:.1f} pt)"
                                 f" < the style's legend size {LEGEND_SIZE}: {ast.unparse(node)[:90]}")
    return found


def test_style_sets_the_column_width_and_readable_legends():
    assert 6.5 <= WIDTH <= 7.5, "the figure's width is the page's column, about 7-7.5 in"
    assert STYLE["figure.dpi"] == 100
    assert min(STYLE["legend.fontsize"], STYLE["legend.title_fontsize"]) >= 9
    assert min(STYLE["xtick.labelsize"], STYLE["ytick.labelsize"]) >= 9


def test_style_is_package_data():
    assert 'srkmk.book" = ["*.mplstyle"]' in (ROOT / "pyproject.toml").read_text()
    assert Path(skb.STYLE).parent == Path(skb.__file__).parent
    assert "STYLE" in skb.__all__


def test_checks_catch_what_they_guard():
    """The checks flag a wide figure and a small legend (chapter 9's figures before the style)."""
    assert offences("fig, axs = plt.subplots(1, 2, figsize=(11, 4.3), sharey=True)")
    assert offences("ax.legend(fontsize=7, title=t, title_fontsize=7)")
    assert offences('ax.legend(fontsize="small")')
    assert not offences('fig, ax = plt.subplots(figsize=(plt.rcParams["figure.figsize"][0], 6))')
    assert not offences("ax.set_title('x', fontsize=10)")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_chapter_that_draws_uses_the_style(path):
    for source in code_cells(path):
        if re.search(r"^\s*(import matplotlib|from matplotlib)", source, re.M):
            assert USES_STYLE.search(source), (
                f"{path.name} imports matplotlib without plt.style.use(skb.STYLE) in that cell")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_no_chapter_figure_is_wider_or_its_text_smaller_than_the_style(path):
    found = [f"cell {i}, {o}" for i, source in enumerate(code_cells(path)) for o in offences(source)]
    assert not found, f"{path.name}:\n" + "\n".join(found)


def test_no_library_plot_is_wider_or_its_text_smaller_than_the_style():
    found = [f"{p.relative_to(ROOT)}, {o}" for p in LIBRARY for o in offences(p.read_text())]
    assert not found, "\n".join(found)


def png_width(data: bytes) -> int:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(data[16:20], "big")


def shown_widths(notebook: Path) -> list[int]:
    """The pixel width of every PNG an executed notebook shows."""
    cells = json.loads(notebook.read_text())["cells"]
    return [png_width(base64.b64decode(out["data"]["image/png"]))
            for c in cells if c["cell_type"] == "code" for out in c.get("outputs", [])
            if "image/png" in out.get("data", {})]


#: What ``bbox_inches="tight"`` may add to a figure that fits: its padding, 0.1 in a side.
SLACK_IN = 0.25


CHAPTERS = sorted(p.stem for p in PARAMS.glob("*.json") if p.stem != REPRODUCTION)


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_figure_shown_fits_the_column(run_notebook, name):
    executed = run_notebook(name).parents[1] / "notebooks" / f"{name}.ipynb"
    widths = shown_widths(executed)
    limit = (WIDTH + SLACK_IN) * STYLE["figure.dpi"]
    assert widths, f"{name} shows no figure"
    assert max(widths) <= limit, f"{name}: figures {widths} px wide, the column is {limit:.0f} px"


@pytest.mark.parametrize("legend", ["outside", "below"])
def test_a_legend_off_the_axes_stays_within_the_column(legend, tmp_path):
    """The style's constrained layout fits a legend right of the axes inside the figure's
    width; one below the axes adds height only. Without the style, the right legend widens
    the saved image beyond the column (the page then scales it, and its text, down)."""
    import matplotlib.pyplot as plt

    from srkmk.studies import log_axes

    def saved_width(style) -> int:
        with plt.style.context(style):
            fig, ax = plt.subplots()
            for k in range(6):
                ax.plot([2**-6, 2**-2], [1e-3 * (k + 1), 1e-1], label=f"scheme {k} (q = 2): 1.00")
            log_axes(ax, "strong error", "fitted order\ndotted: slope of the tableau's order", legend)
            path = tmp_path / f"{legend}.png"
            fig.savefig(path, dpi=STYLE["figure.dpi"], bbox_inches="tight")
            plt.close(fig)
        return png_width(path.read_bytes())

    limit = (WIDTH + SLACK_IN) * STYLE["figure.dpi"]
    assert saved_width(skb.STYLE) <= limit
    if legend == "outside":
        assert saved_width({"figure.figsize": STYLE["figure.figsize"]}) > limit
