"""srkmk: strong stochastic Runge–Kutta–Munthe-Kaas methods for Itô SDEs on manifolds.

The flat public namespace; see the modules for details:

* :mod:`srkmk.lie` — so(3), se(3), so(n), gl(n); exp, dexp, dexp⁻¹ (series and closed forms)
* :mod:`srkmk.actions` — group actions on Rⁿ, matrix groups, S², Sym(n), se(3)*
* :mod:`srkmk.maps` — maps f_k as affine data or compiled row functions (the fast path)
* :mod:`srkmk.sde` — the SDE (1) and its Lie-algebra form with the Itô correction
* :mod:`srkmk.tableaux` — Euler–Maruyama, Rößler SRI2 and SRIW1 as data
* :mod:`srkmk.integrate` — the SRI step, SRKMK (Algorithm 3.1), solvers, the driver
* :mod:`srkmk.levy` — iterated integrals and Lévy areas (Mrongowius–Rößler)
* :mod:`srkmk.brownian` — shared Brownian increments and exact aggregation
* :mod:`srkmk.convergence` — strong-convergence studies with error bars
* :mod:`srkmk.ensemble` — chunks on executors and dask clusters; exact expectations
* :mod:`srkmk.weak` — weak-convergence studies with Monte Carlo error bars
* :mod:`srkmk.models` — the underwater vehicle of Sec. 4; Brownian motion on S²
* :mod:`srkmk.records` — figures saved with the numbers they show (JSON)
"""
from .actions import Action, isospectral, left_multiplication, rotation, se3_dual, translation
from .brownian import BrownianPaths, Increments
from .ensemble import Statistics, expectation
from .weak import WeakConvergence, WeakStudy, weak_convergence
from .convergence import (ORDER_TOLERANCE, ConvergenceStudy, SchemeConvergence, bootstrap_orders, fit_order,
                          strong_convergence, studies_table, verdict)
from .integrate import DEFAULT_Q, DEFAULT_Q_SEVERAL_NOISES, Solver, Stepper, TableauPlan, simulate, solve, sri_step
from .levy import LEVY_AREA_METHODS, iterated_integrals, mr_areas, mr_terms
from .lie import (DexpinvOperator, LieAlgebra, abelian, ad, bernoulli, dexp, dexpinv, dexpinv_derivative,
                  dexpinv_operator, gl, se3, so, so3)
from .maps import AffineMaps, RowMaps
from .models.auv import AUVParameters, auv_parameters, auv_sde, casimirs, initial_value
from .models.sphere import sphere_sde
# Chapter 8 (stochastic LLG and the Heun baseline); not yet in __all__, which needs their cases in
# tests/test_bad_input.py's battery (their bad-input tests are in tests/test_llg.py for now).
from .models.llg import (Alignment, AlignmentHistogram, boltzmann_density, field_direction, langevin,  # noqa: F401
                         llg_equation, llg_sde, llg_sigma, llg_xi, sphere_quadrature)
from .heun import heun_convergence, stochastic_heun  # noqa: F401
# Chapter 9 (work–precision); not yet in __all__, which needs their cases in tests/test_bad_input.py's
# battery (their bad-input tests are in tests/test_workprecision.py for now).
from .workprecision import (WorkPrecision, auv_problem, cheapest_schemes, sphere_problem,  # noqa: F401
                           strong_work_precision, weak_work_precision, work_precision_methods)
from .records import Chapter, machine, save_figure, save_json
from .sde import LieAlgebraSDE, ManifoldSDE, directional_derivative
from .tableaux import EM, SCHEMES, SRI2, SRIW1, SRITableau, get_scheme

__all__ = [
    "Action", "isospectral", "left_multiplication", "rotation", "se3_dual", "translation",
    "BrownianPaths", "Increments",
    "Statistics", "expectation", "WeakConvergence", "WeakStudy", "weak_convergence",
    "ORDER_TOLERANCE", "ConvergenceStudy", "SchemeConvergence", "bootstrap_orders", "fit_order",
    "strong_convergence", "studies_table", "verdict",
    "DEFAULT_Q", "DEFAULT_Q_SEVERAL_NOISES", "Solver", "Stepper", "TableauPlan", "simulate", "solve", "sri_step",
    "LEVY_AREA_METHODS", "iterated_integrals", "mr_areas", "mr_terms",
    "DexpinvOperator", "LieAlgebra", "abelian", "ad", "bernoulli", "dexp", "dexpinv", "dexpinv_derivative",
    "dexpinv_operator", "gl", "se3", "so", "so3",
    "AffineMaps", "RowMaps",
    "AUVParameters", "auv_parameters", "auv_sde", "casimirs", "initial_value",
    "sphere_sde", "Chapter", "machine", "save_figure", "save_json",
    "LieAlgebraSDE", "ManifoldSDE", "directional_derivative",
    "EM", "SCHEMES", "SRI2", "SRIW1", "SRITableau", "get_scheme",
]
