"""Study records: what a convergence study measured, how its orders are judged and shown.

A study runs several schemes at step sizes :math:`Δ = T 2^{-ℓ}` and fits each scheme's order, the
least-squares slope of log error against log Δ, with a 95% interval. The strong studies of
:mod:`srkmk.convergence` and the weak studies of :mod:`srkmk.weak` keep the same record
(:class:`StudyRecord` with one :class:`SchemeRecord` per scheme), print it with the same
table and formatter (:func:`format_order`) and draw it with the same plot.

One function judges a measured order (:func:`verdict`). It has three rules, because an order
can be measured for three reasons:

* ``"claim"``: a paper (or the literature) claims the order; the study checks the claim;
* ``"control"``: a negative control, whose claim is that the order collapses to about ½ or
  below (:data:`CONTROL_CEILING`);
* ``"tableau"``: no one claims anything about this problem (a user's own model); the order is
  only compared with the order of the scheme's tableau.
"""
from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass

import numpy as np

from . import _validation as check

#: Half-width of the band around a claimed order within which the whole 95% interval of a
#: measured order must lie for the claim to count as reproduced.
ORDER_TOLERANCE = 0.1

#: The order a negative control collapses to: it holds when the whole 95% interval lies at or
#: below ``CONTROL_CEILING + ORDER_TOLERANCE``.
CONTROL_CEILING = 0.5

#: The rules of :func:`verdict`, and the words each can return.
RULES = {
    "claim": ("reproduces", "does not reproduce", "inconclusive"),
    "control": ("control holds", "control fails", "inconclusive"),
    "tableau": ("consistent", "inconsistent", "inconclusive"),
}


def verdict(order_ci, claim, tolerance: float = ORDER_TOLERANCE, *, rule: str = "claim") -> str:
    """The verdict on a measured order, from its 95% interval ``order_ci`` = [lo, hi].

    Parameters
    ----------
    order_ci : [float, float]
        The interval of the measured order, lo ≤ hi.
    claim : float or None
        The order claimed (``rule="claim"``) or the tableau's order (``rule="tableau"``). For
        ``rule="control"`` it is not used and may be None.
    tolerance : float
        Half-width of the band (:data:`ORDER_TOLERANCE`).
    rule : {"claim", "control", "tableau"}
        * ``"claim"``: "reproduces" if the whole interval lies within ``claim ± tolerance``,
          "does not reproduce" if it lies wholly outside, "inconclusive" if it straddles an edge.
        * ``"control"``: a negative control, whose claim is that the order collapses to about ½
          or below: "control holds" if the whole interval lies at or below
          :data:`CONTROL_CEILING` + ``tolerance``, "control fails" if it lies wholly above,
          "inconclusive" otherwise.
        * ``"tableau"``: no claim, only the tableau's order: "consistent", "inconsistent" or
          "inconclusive", with the band of ``"claim"``. Never "reproduces": there is nothing to
          reproduce.

    Returns
    -------
    str
        One of the words of ``RULES[rule]``.
    """
    rule = check_rule(rule)
    ci = check.real_array("order_ci", order_ci)
    if ci.shape != (2,) or ci[0] > ci[1]:
        raise ValueError(f"`order_ci` must be an interval [low, high] with low <= high, got {order_ci!r}.")
    lo, hi = ci
    if not (rule == "control" and claim is None) and (
            isinstance(claim, bool) or not isinstance(claim, numbers.Real) or not np.isfinite(claim)):
        raise ValueError(f"`claim` must be a finite real order, got {claim!r}.")
    tolerance = check.positive_float("tolerance", tolerance)
    holds, fails, unsure = RULES[rule]
    if rule == "control":
        ceiling = CONTROL_CEILING + tolerance
        return holds if hi <= ceiling else (fails if lo > ceiling else unsure)
    if claim - tolerance <= lo and hi <= claim + tolerance:
        return holds
    if hi < claim - tolerance or lo > claim + tolerance:
        return fails
    return unsure


def format_order(order, order_ci) -> str:
    """An order and its interval as ``"0.712 [0.561, 0.896]"``.

    The order and both bounds are always printed at three decimals, so that a reader can check
    a verdict against the ±0.1 band even when a bound lies near its edge. A study that refused
    to fit (``order`` None) gives ``"not resolved"``.
    """
    if order is None:
        return "not resolved"
    ci = check.real_array("order_ci", order_ci)
    if ci.shape != (2,):
        raise ValueError(f"`order_ci` must be an interval [low, high], got {order_ci!r}.")
    return f"{float(order):.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


# --- fitting orders -------------------------------------------------------------------------------

def _positive_series(name: str, values, length: int | None = None) -> np.ndarray:
    """``values`` checked: a 1-d array of positive finite numbers (of ``length``)."""
    values = check.real_array(name, values, ndim=1)
    if length is not None and values.shape != (length,):
        raise ValueError(f"`{name}` must have one entry per step size in `dt` ({length}), got shape {values.shape}.")
    if not (values > 0).all():
        raise ValueError(f"`{name}` must be positive to fit a slope in log-log scale, got {values.tolist()}.")
    return values


def step_sizes(dt) -> np.ndarray:
    """``dt`` checked: positive step sizes, at least two distinct."""
    dt = _positive_series("dt", dt)
    if len(set(dt.tolist())) < 2:
        raise ValueError(f"`dt` must hold at least two distinct step sizes, got {dt.tolist()}.")
    return dt


def fit_order(dt: np.ndarray, errors: np.ndarray) -> float:
    """Least-squares slope of log(errors) against log(dt); both (L,), positive."""
    dt = step_sizes(dt)
    errors = _positive_series("errors", errors, len(dt))
    return float(np.polyfit(np.log(dt), np.log(errors), 1)[0])


def slopes(dt: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """Least-squares slopes of log(errors[b]) against log(dt) for every row b of ``errors`` (B, L)."""
    x = np.log(dt) - np.log(dt).mean()
    logs = np.log(errors)
    return (logs - logs.mean(axis=1, keepdims=True)) @ x / (x @ x)


def local_slopes(dt, errors) -> np.ndarray:
    """Slopes between successive levels, log(e_i/e_{i+1}) / log(Δ_i/Δ_{i+1}); (L,) -> (L − 1,)."""
    dt = step_sizes(dt)
    errors = _positive_series("errors", errors, len(dt))
    return np.log2(errors[:-1] / errors[1:]) / np.log2(dt[:-1] / dt[1:])


def check_levels(levels) -> list[int]:
    """Validate step-size levels: at least two distinct integers ℓ ≥ 0 (Δ = T 2^-ℓ)."""
    if isinstance(levels, (str, bytes)) or not hasattr(levels, "__iter__"):
        raise TypeError(f"`levels` must be a sequence of integers ℓ (steps T 2^-ℓ), got {levels!r}; e.g. range(3, 9).")
    levels = list(levels)
    for level in levels:
        if isinstance(level, bool) or not isinstance(level, numbers.Integral) or level < 0:
            raise ValueError(
                f"`levels` must hold non-negative integers ℓ (steps T 2^-ℓ), got {level!r} in {levels!r}; "
                "e.g. levels=range(3, 9)."
            )
    levels = [int(level) for level in levels]
    if len(levels) < 2 or len(set(levels)) != len(levels):
        raise ValueError(f"`levels` must hold at least two distinct integers, got {levels!r}.")
    return levels


def check_reference_level(levels: list, ref_level) -> int:
    """``ref_level`` checked to be a positive integer finer than every one of ``levels``."""
    ref_level = check.positive_int("ref_level", ref_level)
    if max(levels) >= ref_level:
        raise ValueError(
            f"`ref_level` must exceed every one of `levels` (max {max(levels)}), got {ref_level}; "
            "the reference must be finer than the solutions it judges."
        )
    return ref_level


def check_rule(rule) -> str:
    """``rule`` checked: one of :data:`RULES`."""
    if not isinstance(rule, str) or rule not in RULES:
        raise ValueError(f"`rule` must be one of {sorted(RULES)}, got {rule!r}; use 'claim' for an order a "
                         "paper claims, 'control' for a negative control, 'tableau' for a model of your own.")
    return rule


# --- the records ----------------------------------------------------------------------------------

class SchemeRecord:
    """What every per-scheme result of a study has: ``label``, ``dt``, ``errors``, ``order``,
    ``order_ci``, ``expected`` (the tableau's order) and ``rule`` (of :func:`verdict`).

    Subclasses add their own uncertainty (:meth:`bars`) and their own table columns
    (:meth:`cells`).
    """

    @property
    def verdict(self) -> str:
        """:func:`~srkmk.studies.verdict` of the fitted order against ``expected`` under ``rule``; "not
        resolved" when no order was fitted."""
        return self.judge(self.expected)

    def judge(self, claim) -> str:
        """:func:`~srkmk.studies.verdict` of the fitted order against ``claim`` under this record's rule."""
        if self.order_ci is None:
            return "not resolved"
        return verdict(self.order_ci, claim, rule=self.rule)

    @property
    def order_text(self) -> str:
        """:func:`format_order` of the fitted order."""
        return format_order(self.order, self.order_ci)

    def claim_fields(self, claim=None) -> dict:
        """The keyword arguments of :meth:`srkmk.book.Chapter.claim` for this order: ``paper`` (the
        claimed order, ``claim`` or else ``expected``), ``measured``, ``lo``, ``hi``,
        ``verdict`` and ``rule``."""
        claim = self.expected if claim is None else claim
        lo, hi = (None, None) if self.order_ci is None else self.order_ci
        return {"paper": claim, "measured": self.order, "lo": lo, "hi": hi, "verdict": self.judge(claim),
                "rule": self.rule}

    def bars(self) -> tuple[np.ndarray, np.ndarray]:
        """The error bars (L,) and which levels were fitted (L,) bool."""
        raise NotImplementedError

    def cells(self) -> dict:
        """Extra table columns: header -> text."""
        return {}


@dataclass
class StudyRecord:
    """What every study records: its schemes (label -> :class:`SchemeRecord`), the reference
    it measured against, the Brownian paths (``n_paths``, ``seed``, ``levy_area``, ``n_terms``),
    ``T``, the ``levels`` ℓ of the steps Δ = T 2^-ℓ and its wall time.

    ``table()`` and ``plot()`` report it; ``to_dict()`` records it for :func:`srkmk.book.save_json`.
    """

    schemes: dict
    reference: str
    n_paths: int
    seed: int | None
    T: float
    levels: list
    levy_area: str | None = None
    n_terms: int | None = None
    wall_time_s: float | None = None

    #: Axis label and legend title of :meth:`plot` (set by each kind of study).
    error_label = "error"
    order_label = "fitted order"

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def verdicts(self) -> dict:
        """label -> each scheme's :attr:`SchemeRecord.verdict`."""
        return {label: res.verdict for label, res in self.schemes.items()}

    def table(self, claims: dict | None = None) -> str:
        """A Markdown table: scheme, claimed order, fitted order [95% CI] (:func:`format_order`),
        the study's own columns and the :func:`verdict` (``claims`` maps scheme labels to the
        order to judge them against, overriding the schemes' own)."""
        return studies_table({"": self}, claims)

    def plot(self, ax=None, slopes: bool = True, legend: str = "inside"):
        """Errors against Δ on log–log axes (Δ in base 2) with their error bars; levels not
        fitted are hollow; dotted reference slopes at each scheme's tableau order.

        ``legend="outside"`` puts the legend right of the axes, off the data, and
        ``legend="below"`` under the axis label (for panels side by side).
        Returns the matplotlib Axes.
        """
        import matplotlib.pyplot as plt  # deferred: matplotlib is heavy and optional

        if legend not in LEGEND_PLACES:
            raise ValueError(f"`legend` must be one of {LEGEND_PLACES}, got {legend!r}.")
        ax = plt.subplots()[1] if ax is None else ax   # size: the style's (srkmk.book.STYLE)
        for res in self.schemes.values():
            dt, err = np.array(res.dt), np.array(res.errors)
            bar, ok = res.bars()
            label = res.label + ("" if res.order is None else f": {res.order:.2f}")
            line = ax.errorbar(dt, err, yerr=bar, ls="-", marker="", capsize=2, label=label)[0]
            ax.plot(dt[ok], err[ok], "o", color=line.get_color(), ms=4)
            ax.plot(dt[~ok], err[~ok], "o", mfc="none", color=line.get_color(), ms=4)
            if slopes and ok.any():
                anchor = np.flatnonzero(ok)[0]
                ax.plot(dt, err[anchor] * (dt / dt[anchor]) ** res.expected, ":", color=line.get_color(), lw=1)
        title = self.order_label + ("\ndotted: slope of the tableau's order" if slopes else "")
        return log_axes(ax, self.error_label, title, legend)


#: Where :meth:`StudyRecord.plot` puts its legend.
LEGEND_PLACES = ("inside", "outside", "below")


def log_axes(ax, ylabel: str, legend_title: str, legend: str = "inside"):
    """Finish a convergence plot: log–log axes against the step size Δ (base 2), grid, legend
    inside the axes, right of them (``legend="outside"``) or below the axis label
    (``legend="below"``), at the style's legend size (``srkmk.book.STYLE``'s constrained layout
    keeps a legend outside the axes within the figure's width)."""
    from matplotlib.transforms import offset_copy  # deferred, as in StudyRecord.plot

    if legend not in LEGEND_PLACES:
        raise ValueError(f"`legend` must be one of {LEGEND_PLACES}, got {legend!r}.")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel(r"step size $\Delta$")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="major", alpha=0.3)
    where = {"inside": {},
             "outside": {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0)},
             # anchored 34 pt under the axes: below the tick labels and the axis label
             "below": {"loc": "upper center", "bbox_to_anchor": (0.5, 0.0),
                       "bbox_transform": offset_copy(ax.transAxes, ax.figure, y=-34, units="points")},
             }[legend]
    ax.legend(title=legend_title, **where)
    return ax


def studies_table(studies: dict, claims: dict | None = None) -> str:
    """One Markdown table of several studies, with a first column naming each study (the keys
    of ``studies``; omitted when the only key is ""). ``claims`` maps scheme labels to the order
    to judge them against, overriding each scheme's own claim."""
    if not isinstance(studies, dict) or not all(isinstance(s, StudyRecord) for s in studies.values()):
        raise TypeError(f"`studies` must be a non-empty dict of name -> ConvergenceStudy or WeakStudy, "
                        f"got {type(studies).__name__}.")
    if claims is not None and not isinstance(claims, dict):
        raise TypeError(f"`claims` must be a dict of scheme label -> claimed order, or None; "
                        f"got {type(claims).__name__}.")
    named = list(studies) != [""]
    results = [(name, label, res) for name, study in studies.items() for label, res in study.schemes.items()]
    extra = list(dict.fromkeys(key for *_, res in results for key in res.cells()))
    tableau_only = all(res.rule == "tableau" for *_, res in results)
    columns = (["study"] if named else []) + ["scheme", "tableau order" if tableau_only else "claim",
                                              "fitted order [95% CI]"] + extra + ["verdict"]
    rows = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for name, label, res in results:
        claim = res.expected if claims is None or label not in claims else claims[label]
        own = res.cells()
        cells = ([name] if named else []) + [label, f"{claim:g}", res.order_text] + \
            [own.get(key, "") for key in extra] + [res.judge(claim)]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)
