"""The book's machinery: what the executable chapters use beyond the integrator.

* :mod:`srkmk.book.records` — figures saved with their numbers; each chapter's claims and cost;
  the reproduction page's tables
* :mod:`srkmk.book.workprecision` — wall time against strong and weak error, on shared paths
* :mod:`srkmk.book.weak_checks` — exact weak errors by quadrature; the cost of a weak accuracy
* :mod:`srkmk.book.scaling` — a study on local dask clusters: bit-identity, CPU time, load

The verdict rules (:func:`verdict`, :data:`ORDER_TOLERANCE`, :data:`CONTROL_CEILING`) live with
the study records in :mod:`srkmk.studies`, which judge their own orders; they are named here
too, for the chapters' claims.
"""
from ..studies import CONTROL_CEILING, ORDER_TOLERANCE, format_order, studies_table, verdict
from .records import Chapter, machine, save_figure, save_json

__all__ = ["Chapter", "machine", "save_figure", "save_json",
           "CONTROL_CEILING", "ORDER_TOLERANCE", "format_order", "studies_table", "verdict"]
