"""srkmk: strong stochastic Runge–Kutta–Munthe-Kaas methods for Itô SDEs on manifolds.

The flat public namespace; see the modules for details:

* :mod:`srkmk.lie` — so(3), se(3), so(n), gl(n); exp, dexp, dexp⁻¹ (series and closed forms)
* :mod:`srkmk.actions` — group actions on Rⁿ, matrix groups, S², Sym(n), se(3)*
* :mod:`srkmk.maps` — maps f_k as affine data or compiled row functions (the fast path)
* :mod:`srkmk.sde` — the SDE (1) and its Lie-algebra form with the Itô correction
* :mod:`srkmk.tableaux` — Euler–Maruyama, Rößler SRI2 and SRIW1 as data
* :mod:`srkmk.sri` — the SRI step on Rⁿ, vectorised over paths
* :mod:`srkmk.solver` — :class:`Solver` (scheme, form, truncation) and its planned step
* :mod:`srkmk.integrate` — planning a simulation; :func:`simulate` and :func:`solve`
* :mod:`srkmk.levy` — iterated integrals and Lévy areas (Mrongowius–Rößler)
* :mod:`srkmk.brownian` — shared Brownian increments and exact aggregation
* :mod:`srkmk.ensemble` — exact statistics and expectations on executors and dask clusters
* :mod:`srkmk.studies` — the study record shared by strong and weak studies; verdicts
* :mod:`srkmk.convergence` — strong-convergence studies with error bars
* :mod:`srkmk.weak` — weak-convergence studies with Monte Carlo error bars
* :mod:`srkmk.weak_checks` — exact weak errors by quadrature; the cost of a weak accuracy
* :mod:`srkmk.scaling` — a study on local dask clusters: bit-identity, CPU time, load
* :mod:`srkmk.models` — the underwater vehicle of Sec. 4; Brownian motion on S²; the stochastic
  Landau–Lifshitz–Gilbert equation (thermal magnetisation)
* :mod:`srkmk.heun`, :mod:`srkmk.baselines` — baselines: ambient stochastic Heun; fair numpy SRI
* :mod:`srkmk.workprecision` — wall time against strong and weak error, on shared paths
* :mod:`srkmk.records` — figures saved with their numbers; each chapter's claims and cost
"""
from .actions import Action, isospectral, left_multiplication, rotation, se3_dual, translation
from .brownian import BrownianPaths, Increments
from .ensemble import Statistics, expectation
from .studies import CONTROL_CEILING, ORDER_TOLERANCE, fit_order, format_order, studies_table, verdict
from .weak import WeakConvergence, WeakStudy, noise_free_study, quadrature_mean, weak_convergence
from .convergence import ConvergenceStudy, SchemeConvergence, bootstrap_orders, strong_convergence
from .integrate import simulate, solve
from .levy import LEVY_AREA_METHODS, iterated_integrals, mr_areas, mr_terms
from .lie import (DexpinvOperator, LieAlgebra, abelian, ad, bernoulli, dexp, dexpinv, dexpinv_derivative,
                  dexpinv_operator, gl, se3, so, so3)
from .maps import AffineMaps, RowMaps
from .models.auv import AUVParameters, auv_casimirs, auv_initial_value, auv_parameters, auv_sde
from .models.sphere import sphere_sde
from .models.llg import (Alignment, AlignmentHistogram, boltzmann_density, field_direction, langevin,
                         llg_equation, llg_sde, llg_sigma, llg_xi, sphere_quadrature)
from .records import Chapter, machine, save_figure, save_json
from .sde import LieAlgebraSDE, ManifoldSDE, directional_derivative
from .solver import DEFAULT_Q, DEFAULT_Q_SEVERAL_NOISES, Solver
from .tableaux import EM, SCHEMES, SRI2, SRIW1, SRITableau, get_scheme

__all__ = [
    "Action", "isospectral", "left_multiplication", "rotation", "se3_dual", "translation",
    "BrownianPaths", "Increments",
    "Statistics", "expectation", "WeakConvergence", "WeakStudy", "weak_convergence",
    "CONTROL_CEILING", "ORDER_TOLERANCE", "format_order", "noise_free_study", "quadrature_mean",
    "ConvergenceStudy", "SchemeConvergence", "bootstrap_orders", "fit_order",
    "strong_convergence", "studies_table", "verdict",
    "simulate", "solve",
    "LEVY_AREA_METHODS", "iterated_integrals", "mr_areas", "mr_terms",
    "DexpinvOperator", "LieAlgebra", "abelian", "ad", "bernoulli", "dexp", "dexpinv", "dexpinv_derivative",
    "dexpinv_operator", "gl", "se3", "so", "so3",
    "AffineMaps", "RowMaps",
    "AUVParameters", "auv_casimirs", "auv_initial_value", "auv_parameters", "auv_sde",
    "sphere_sde", "Alignment", "AlignmentHistogram", "boltzmann_density", "field_direction", "langevin",
    "llg_equation", "llg_sde", "llg_sigma", "llg_xi", "sphere_quadrature", "Chapter", "machine", "save_figure", "save_json",
    "LieAlgebraSDE", "ManifoldSDE", "directional_derivative",
    "DEFAULT_Q", "DEFAULT_Q_SEVERAL_NOISES", "Solver",
    "EM", "SCHEMES", "SRI2", "SRIW1", "SRITableau", "get_scheme",
]
