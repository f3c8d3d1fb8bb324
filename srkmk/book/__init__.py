"""The book's machinery: what the executable chapters use beyond the integrator.

* :mod:`srkmk.book.records` — figures saved with their numbers; each chapter's claims and cost;
  the reproduction page's tables
* :mod:`srkmk.book.workprecision` — wall time against strong and weak error, on shared paths
* :mod:`srkmk.book.weak_checks` — exact weak errors by quadrature; the cost of a weak accuracy
* :mod:`srkmk.book.scaling` — a study on local dask clusters: bit-identity, CPU time, load
* :data:`STYLE` — the path of the figures' matplotlib style (``plt.style.use(skb.STYLE)``):
  the column's width, legends and ticks readable at it

The verdict rules (:func:`verdict`, :data:`ORDER_TOLERANCE`, :data:`CONTROL_CEILING`) live with
the study records in :mod:`srkmk.studies`, which judge their own orders; they are named here
too, for the chapters' claims.
"""
from pathlib import Path

from ..studies import CONTROL_CEILING, ORDER_TOLERANCE, format_order, studies_table, verdict
from .records import Chapter, machine, save_figure, save_json

#: Path of the book's matplotlib style, ``srkmk.mplstyle`` beside this file: figures 7.2 in
#: wide at 100 dpi (the page's column), constrained layout, legends and ticks at 9 pt. Every
#: chapter that draws calls ``plt.style.use(skb.STYLE)``.
STYLE = str(Path(__file__).with_name("srkmk.mplstyle"))

__all__ = ["Chapter", "machine", "save_figure", "save_json", "STYLE",
           "CONTROL_CEILING", "ORDER_TOLERANCE", "format_order", "studies_table", "verdict"]
