"""Records of an executed chapter: its figures with their numbers, its claims and its cost.

Every figure the book draws is saved with the data it shows (:func:`save_figure`), so a test,
or a reader rerunning a chapter with other parameters, reads ``name.json`` instead of scraping
the image or the notebook's output. Every verdict a chapter computes is recorded with
:class:`Chapter`, and the reproduction page reads those records from the same build
(:func:`read_chapters`, :func:`claims_table`, :func:`costs_table`), so none of its numbers is
typed.
"""
from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

from .. import _jit
from ..studies import RULES, format_order


def _target(directory, name, argument: str = "directory") -> str:
    if not isinstance(directory, (str, os.PathLike)):
        raise TypeError(f"`{argument}` must be a path (str or os.PathLike), got {type(directory).__name__}.")
    if not isinstance(name, str) or not name or os.sep in name or name in (".", ".."):
        raise ValueError(f"`name` must be a file name without extension or directory, e.g. 'figure1'; got {name!r}.")
    os.makedirs(directory, exist_ok=True)
    return os.path.join(directory, name)


#: File names that :class:`Chapter` writes; :func:`save_json` and :func:`save_figure` refuse
#: them, so that a figure cannot overwrite a chapter's record.
RESERVED_NAMES = ("claims", "cost")


def save_json(directory, name: str, data) -> str:
    """Write ``data`` (JSON-serialisable) to ``directory/name.json``; return the path.

    ``name`` may not be one of :data:`RESERVED_NAMES`, which hold the chapter's record."""
    if name in RESERVED_NAMES:
        raise ValueError(f"`name` {name!r} is reserved for the chapter's record (srkmk.book.Chapter writes "
                         f"{', '.join(n + '.json' for n in RESERVED_NAMES)}); choose another, e.g. 'area_{name}'.")
    return _write_json(directory, name, data)


def _write_json(directory, name: str, data) -> str:
    try:
        text = json.dumps(data, indent=2, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise type(exc)(f"`data` must be JSON-serialisable (dicts, lists, str, finite numbers), but {exc}.") from None
    path = _target(directory, name) + ".json"
    with open(path, "w") as fh:
        fh.write(text)
    return path


def save_figure(fig, directory, name: str, data) -> str:
    """Write ``fig`` to ``directory/name.png`` and the numbers it shows to ``name.json``."""
    if not callable(getattr(fig, "savefig", None)):
        raise TypeError(f"`fig` must be a matplotlib Figure, got {type(fig).__name__}.")
    save_json(directory, name, data)   # checks `name` first
    path = os.path.join(directory, f"{name}.png")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    return path


#: Verdicts that say a claim failed; the reproduction page prints them in bold.
NEGATIVE_VERDICTS = frozenset(words[1] for words in RULES.values())

#: Verdicts that say a claim failed: the negative words of the order rules and of the bounds.
FAILED_VERDICTS = NEGATIVE_VERDICTS | {"fails", "disagrees"}

#: The book's findings: why a claim fails, each stated once, as (source, title, explanation), the
#: source "paper", "literature" or "book" (an order no one claims). A chapter names the finding of a
#: claim it records (:meth:`Chapter.claim`), and the reproduction page groups the failed rows by
#: finding (:func:`findings_text`), so every failure is explained where it is listed.
FINDINGS = {
    "ito-correction": (
        "paper", "The Itô correction missing from Eq. (5)",
        "without $\\tfrac12\\sum_i \\mathrm Dg_i[g_i]$ in the Lie-algebra SDE, SRKMK converges to a "
        "different process, and its strong error against Eq. (1) stops falling ({doc}`01_theory`)."),
    "truncation-q1": (
        "paper", "Theorem 3.2's $q = 1$ for gSRK1.5",
        "the first dropped term, $\\tfrac1{12}\\operatorname{ad}_\\Omega^2$, has a mean of size $O(h)$ in the "
        "drift, which limits the order to 1 ({doc}`02_truncation`, {doc}`05_underwater_vehicle`); $q = 2$ "
        "or the closed form restores 1.5."),
    "auv-sign": (
        "paper", "The sign of $f_i$ in the AUV model",
        "only $f_i = -(I_i^{-1}\\pi, M_i^{-1}p)$ is consistent with the paper's action "
        "({doc}`05_underwater_vehicle`)."),
    "truncation-several-noises": (
        "paper", "Theorem 3.2's $q = 0$ for gSRK1 with several noises",
        "$q = 0$ drops the Lévy-area term $-\\sum_{l<k}[f_l, f_k]A_{lk}$, so gSRK1 falls to order 1/2 "
        "for non-commuting noises ({doc}`06_several_noises`); $q = 1$ restores order 1."),
    "sriw1-weak-order": (
        "literature", "SRIW1's weak order 2 on nonlinear problems",
        "SRIW1 is built for strong order 1.5; its one-step mean error falls like $h^{5/2}$ on nonlinear "
        "problems, so gSRK1.5 and SRIW1 reach weak order 3/2, and order 2 only on linear ones "
        "({doc}`07_weak_convergence`)."),
    "below-theorem": (
        "book", "gSRK1.5 below Theorem 3.2's $q$",
        "with $q = 0$ the truncation drops $-\\tfrac12[\\Omega, \\cdot\\,]$ as well, and gSRK1.5 falls to order 1, "
        "as a $q$ below the theorem's $2\\gamma - 2$ may ({doc}`02_truncation`); the row checks that the "
        "truncation matters, and no one claims 1.5 for it."),
    "auv-coarse-steps": (
        "book", "gEM on the vehicle at the steps we can afford",
        "the vehicle's noise is strong, and at the coarse end of the affordable steps gEM's errors are still "
        "of the size of the state (three noises, {doc}`06_several_noises`) or its local slope still rising "
        "towards 1 (weak order, {doc}`07_weak_convergence`): the fit reaches outside the asymptotic range."),
    "heun-preasymptotic": (
        "literature", "Heun's strong order 1/2 at these steps",
        "on non-commuting noise Heun's error still carries a part that falls at order 1 over the measured "
        "steps, so its fitted slope lies above 1/2; on the finest steps alone it comes closer "
        "({doc}`08_magnetisation`)."),
}

#: The rules a claim may be judged by: those of :func:`srkmk.studies.verdict` (orders) and "bound", a
#: measured size against a stated bound (e.g. a Casimir kept to rounding, at most 1e-12).
CLAIM_RULES = (*RULES, "bound")


class Chapter:
    """One executed chapter's record for the reproduction page: its claims and its cost.

    Create it in a chapter's first cell (the clock starts), add one :meth:`claim` per verdict
    the chapter computes, and call :meth:`finish` in its last cell. ``finish`` writes

    * ``output_dir/claims.json``: ``{"chapter", "title", "claims": [row, ...]}``, one row per
      claim with the keys of :meth:`claim`;
    * ``output_dir/cost.json``: ``{"chapter", "wall_seconds", "cpu", "cores", "load",
      "numba_cache", "finished"}``: the wall time since the chapter started, the machine (read
      at run time), the numba cache state at the start (``"cold"``, ``"warm"`` or
      ``"disabled"``) and the UTC time of ``finish``.

    The reproduction page reads these files from the same build (:func:`read_chapters`), so
    none of its numbers is typed.
    """

    def __init__(self, name: str, output_dir, title: str = ""):
        if not isinstance(name, str) or not name:
            raise ValueError(f"`name` must be the chapter's notebook name, e.g. '07_weak_convergence'; got {name!r}.")
        if not isinstance(title, str):
            raise ValueError(f"`title` must be a string (the chapter's heading), got {type(title).__name__}.")
        _target(output_dir, "claims", "output_dir")  # checks the folder and makes it
        self.name, self.title, self.output_dir = name, title, output_dir
        self.claims: list[dict] = []
        self._start = time.perf_counter()
        self._cache = machine()["numba_cache"]

    def __repr__(self) -> str:
        return f"Chapter({self.name!r}, {len(self.claims)} claims)"

    def claim(self, claim: str, setup: str, verdict: str, *, paper=None, measured=None, lo=None, hi=None,
              rule: str = "claim", finding: str | None = None) -> dict:
        """Record one verdict and return its row.

        Parameters
        ----------
        claim : str
            What is claimed, in MyST markdown (math in ``$...$``), e.g. ``"gSRK1.5 strong order"``.
        setup : str
            The set-up it was measured in, e.g. ``"1000 paths, $\\Delta = 2^{-7}\\dots2^{-14}$"``.
        verdict : str
            The computed verdict (:func:`srkmk.studies.verdict`, or a comparison with a bound), never
            typed by hand. For an order rule it must be one of that rule's words.
        paper : float or str, optional
            The paper's value (or the tableau's order), if there is one.
        measured : float or str, optional
            The measured value; ``lo`` and ``hi`` its interval (orders: the 95% interval).
        rule : str
            Which rule gave the verdict: ``"claim"``, ``"control"``, ``"tableau"`` (the rules of
            :func:`srkmk.studies.verdict`) or ``"bound"``.
        finding : str, optional
            The key in :data:`FINDINGS` that explains this claim when it fails. The reproduction
            page lists every failed claim under its finding, and one without a finding as
            unexplained.

        Text may not contain "|", which would end a table cell: write ``\\lvert x\\rvert``.
        """
        def number(key, value):
            if value is None or isinstance(value, str):
                return value
            if isinstance(value, bool):
                raise ValueError(f"`{key}` must be a finite number, a string or None, got {value!r}.")
            value = float(value)
            if value != value or value in (float("inf"), float("-inf")):
                raise ValueError(f"`{key}` must be a finite number or None, got {value!r}.")
            return value

        for key, value in (("claim", claim), ("setup", setup), ("verdict", verdict), ("rule", rule)):
            if not isinstance(value, str) or not value:
                raise ValueError(f"`{key}` must be a non-empty string, got {value!r}.")
        if rule not in CLAIM_RULES:
            raise ValueError(f"`rule` must be one of {list(CLAIM_RULES)}, got {rule!r}.")
        if rule in RULES and verdict not in RULES[rule]:
            raise ValueError(f"`verdict` must be one of {list(RULES[rule])} under rule {rule!r}, got {verdict!r}; "
                             "compute it with srkmk.studies.verdict(order_ci, claim, rule=rule).")
        if finding is not None and finding not in FINDINGS:
            raise ValueError(f"`finding` must be one of {list(FINDINGS)} or None, got {finding!r}.")
        row = {"claim": claim, "setup": setup, "paper": number("paper", paper), "measured": number("measured", measured),
               "lo": number("lo", lo), "hi": number("hi", hi), "verdict": verdict, "rule": rule, "finding": finding}
        if (row["lo"] is None) != (row["hi"] is None):
            raise ValueError(f"`lo` and `hi` must be given together, got lo={lo!r}, hi={hi!r}.")
        if rule in RULES and not all(isinstance(row[k], float) for k in ("measured", "lo", "hi")):
            raise ValueError(f"a claim under rule {rule!r} is an order: give `measured`, `lo` and `hi` as numbers.")
        for key, value in row.items():
            if isinstance(value, str) and "|" in value:
                raise ValueError(f"`{key}` must not contain '|', which ends a table cell; got {value!r}. "
                                 "Write \\lvert x\\rvert or \\lVert x\\rVert in math.")
        self.claims.append(row)
        return row

    def finish(self) -> dict:
        """Write ``claims.json`` and ``cost.json``; return the cost record."""
        _write_json(self.output_dir, "claims", {"chapter": self.name, "title": self.title, "claims": self.claims})
        cost = {"chapter": self.name, "wall_seconds": time.perf_counter() - self._start,
                **{k: v for k, v in machine().items() if k != "numba_cache"}, "numba_cache": self._cache,
                "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        _write_json(self.output_dir, "cost", cost)
        return cost


def load_average() -> float | None:
    """The 1-minute load average, or None where the platform has none."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return None


def machine() -> dict:
    """The machine as read now: ``cpu`` (model name), ``cores`` (usable), ``load`` (1, 5 and 15
    minute averages, or None) and ``numba_cache`` (``"cold"``, ``"warm"`` or ``"disabled"``)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {"cpu": cpu, "cores": cores, "load": load, "numba_cache": _jit.cache_state()}


# --- the reproduction page ------------------------------------------------------------------------

def read_chapters(outputs_root) -> list[dict]:
    """Every chapter record under ``outputs_root``: one dict per ``*/claims.json``, sorted by
    chapter name, with the keys of ``claims.json`` and ``"cost"`` (its ``cost.json``, or None)."""
    if not isinstance(outputs_root, (str, os.PathLike)):
        raise TypeError(f"`outputs_root` must be a path (str or os.PathLike), got {type(outputs_root).__name__}.")
    root = Path(outputs_root)
    if not root.is_dir():
        raise ValueError(f"`outputs_root` must be the folder that holds each chapter's output folder, "
                         f"got {str(root)!r}, which is not a directory.")
    chapters = []
    for path in sorted(root.glob("*/claims.json")):
        record = json.loads(path.read_text())
        if not {"chapter", "title", "claims"} <= set(record):
            raise ValueError(f"{path} is not a chapter record: it lacks 'chapter', 'title' or 'claims'.")
        cost = path.with_name("cost.json")
        record["cost"] = json.loads(cost.read_text()) if cost.is_file() else None
        chapters.append(record)
    return sorted(chapters, key=lambda record: record["chapter"])


def measured_text(row: dict) -> str:
    """The measured cell of a claim row: an order with its interval (:func:`srkmk.studies.format_order`),
    a size in scientific notation (rule "bound"), a number, or the chapter's own text."""
    measured, lo, hi = row["measured"], row["lo"], row["hi"]
    if measured is None:
        return "—"
    if isinstance(measured, str):
        return measured
    if lo is not None:
        return format_order(measured, [lo, hi])
    if row["rule"] == "bound":
        return _scientific(measured)
    return f"{measured:.3f}"


def _scientific(value: float) -> str:
    """``value`` as MyST math, e.g. ``$8.0\\times10^{-15}$``; plainly (``2``, ``0.045``) between
    0.01 and 1000."""
    if value == 0:
        return "$0$"
    if 1e-2 <= abs(value) < 1e3:
        return f"{value:.3g}"
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"${mantissa}\\times10^{{{int(exponent)}}}$"


def _cell(value) -> str:
    if value is None:
        return "—"
    return value if isinstance(value, str) else f"{value:g}"


def _verdict_cell(verdict: str) -> str:
    return f"**{verdict}**" if verdict in NEGATIVE_VERDICTS else verdict


#: Columns of :func:`claims_table`: the set-up, the longest, comes last.
CLAIM_COLUMNS = ("claim", "paper", "measured", "verdict", "set-up")


def claims_table(claims: list) -> str:
    """A Markdown table of claim rows (:meth:`Chapter.claim`): claim, set-up, paper value,
    measured value (:func:`measured_text`) and verdict, negative verdicts in bold."""
    if not isinstance(claims, list) or not all(isinstance(row, dict) for row in claims):
        raise TypeError(f"`claims` must be a list of claim rows (dicts), got {type(claims).__name__}.")
    rows = ["| " + " | ".join(CLAIM_COLUMNS) + " |", "|" + "---|" * len(CLAIM_COLUMNS)]
    for row in claims:
        cells = (row["claim"], _cell(row["paper"]), _unbroken(measured_text(row)), _verdict_cell(row["verdict"]),
                 row["setup"])
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _unbroken(text: str) -> str:
    """An order with its interval kept on one line (no-break spaces), so that narrow table
    columns do not split "0.510 [0.497, 0.522]" over three lines."""
    return text.replace(" ", "\u00a0") if text[:1] in "-0123456789" and "[" in text else text


def failed_rows(chapters: list) -> list[dict]:
    """Every claim row of ``chapters`` (:func:`read_chapters`) whose verdict says it failed
    (:data:`FAILED_VERDICTS`), with its ``"chapter"``."""
    return [dict(row, chapter=record["chapter"]) for record in chapters for row in record["claims"]
            if row["verdict"] in FAILED_VERDICTS]


def _finding_numbers(failed: list) -> dict:
    """finding key -> its number on the page, in the order of :data:`FINDINGS`, for the findings
    of ``failed`` rows."""
    present = {row.get("finding") for row in failed}
    return {key: n for n, key in enumerate((k for k in FINDINGS if k in present), start=1)}


def failures_table(chapters: list) -> str:
    """A Markdown table of every failed claim row (:func:`failed_rows`): the chapter's number (a
    link), claim, measured value, verdict and the number of its finding (:func:`findings_text`;
    "none" for a row no finding explains); "None." when nothing failed."""
    failed = failed_rows(chapters)
    numbers = _finding_numbers(failed)
    rows = ["| chapter | claim | measured | verdict | finding |", "|---|---|---|---|---|"]
    for row in failed:
        number = row["chapter"].split("_", 1)[0].lstrip("0") or row["chapter"]
        finding = numbers.get(row.get("finding"), "**none**")
        rows.append(f"| {{doc}}`{number} <{row['chapter']}>` | {row['claim']} "
                    f"| {_unbroken(measured_text(row))} | {_verdict_cell(row['verdict'])} | {finding} |")
    return "\n".join(rows) if len(rows) > 2 else "None."


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def findings_text(chapters: list) -> str:
    """The findings that explain the failed rows (:func:`failed_rows`), numbered as in
    :func:`failures_table`, each with its title, explanation and how many rows it explains,
    and a last paragraph naming the rows no finding explains (none in a consistent build)."""
    failed = failed_rows(chapters)
    if not failed:
        return "No claim failed in this build."
    numbers = _finding_numbers(failed)
    sources = [FINDINGS[key][0] for key in numbers]
    parts = [f"{_count(len(failed), 'failed row')} fall into {_count(len(numbers), 'finding')}: "
             f"{sources.count('paper')} about the paper's claims, {sources.count('literature')} about claims "
             f"from the literature that the book tests, and {sources.count('book')} about orders the book "
             "measures where no one claims them.", ""]
    for key, n in numbers.items():
        _, title, text = FINDINGS[key]
        count = sum(row.get("finding") == key for row in failed)
        parts.append(f"{n}. **{title}** ({_count(count, 'row')}): {text}")
    unexplained = [row for row in failed if row.get("finding") not in FINDINGS]
    if unexplained:
        parts += ["", f"**{len(unexplained)} failed {'row has' if len(unexplained) == 1 else 'rows have'} no "
                  "finding:** " + "; ".join(f"{row['claim']} ({{doc}}`{row['chapter']}`)" for row in unexplained)
                  + "."]
    return "\n".join(parts)


def duration_text(seconds: float) -> str:
    """A duration for a table: "420 ms", "52.4 s", "7 min 27 s", "3.2 h", "1.5 days", "2e+03 years"
    (three significant digits, minutes and whole seconds in between)."""
    if seconds < 1:
        return f"{1e3 * seconds:.3g} ms"
    if seconds < 60:
        return f"{seconds:.3g} s"
    if seconds < 3600:
        whole = int(round(seconds))
        return f"{whole // 60} min {whole % 60:02d} s"
    for unit, size in (("years", 3.15e7), ("days", 86400.0), ("h", 3600.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"


def _load_text(load) -> str:
    return "—" if load is None else " / ".join(f"{value:.2f}" for value in load)


def costs_table(chapters: list) -> str:
    """A Markdown table of each chapter's cost (:func:`read_chapters`): wall time, load (1, 5
    and 15 minute averages when it finished), numba cache at its start, and the machine."""
    if not isinstance(chapters, list) or not all(isinstance(c, dict) and "cost" in c for c in chapters):
        raise TypeError("`chapters` must be the list that srkmk.read_chapters returns.")
    rows = ["| chapter | wall time | load (1 / 5 / 15 min) | numba cache | machine |", "|---|---|---|---|---|"]
    for record in chapters:
        cost = record["cost"]
        if cost is None:
            rows.append(f"| {record['title'] or record['chapter']} | — | — | — | — |")
            continue
        rows.append(f"| {record['title'] or record['chapter']} | {duration_text(cost['wall_seconds'])} "
                    f"| {_load_text(cost['load'])} | {cost['numba_cache']} "
                    f"| {cost['cpu']}, {cost['cores']} cores |")
    return "\n".join(rows)
