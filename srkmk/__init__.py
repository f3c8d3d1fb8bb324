"""srkmk: strong stochastic Runge–Kutta–Munthe-Kaas methods for Itô SDEs on manifolds.

The flat public namespace; see the modules for details:

* :mod:`srkmk.lie` — so(3), se(3), so(n), gl(n); exp, dexp, dexp⁻¹ (series and closed forms)
* :mod:`srkmk.actions` — group actions on Rⁿ, matrix groups, Sym(n), se(3)*
* :mod:`srkmk.sde` — the SDE (1) and its Lie-algebra form with the Itô correction
* :mod:`srkmk.tableaux` — Euler–Maruyama, Rößler SRI2 and SRIW1 as data
* :mod:`srkmk.integrate` — the generic SRI step, SRKMK (Algorithm 3.1), solvers
* :mod:`srkmk.brownian` — shared Brownian increments and exact aggregation
* :mod:`srkmk.convergence` — strong-convergence studies with error bars
* :mod:`srkmk.models.auv` — the underwater vehicle of Sec. 4
"""
from .actions import Action, isospectral, left_multiplication, se3_dual, translation
from .brownian import BrownianPaths, coarsen
from .convergence import ConvergenceStudy, SchemeConvergence, bootstrap_orders, fit_order, strong_convergence
from .integrate import DEFAULT_Q, Solver, simulate, solve, sri_step
from .lie import LieAlgebra, abelian, ad, bernoulli, dexp, dexpinv, dexpinv_derivative, gl, se3, so, so3
from .models.auv import AUVParameters, auv_sde, casimirs, initial_value
from .sde import LieAlgebraSDE, ManifoldSDE, directional_derivative
from .tableaux import EM, SCHEMES, SRI2, SRIW1, SRITableau, get_scheme

__all__ = [
    "Action", "isospectral", "left_multiplication", "se3_dual", "translation",
    "BrownianPaths", "coarsen",
    "ConvergenceStudy", "SchemeConvergence", "bootstrap_orders", "fit_order", "strong_convergence",
    "DEFAULT_Q", "Solver", "simulate", "solve", "sri_step",
    "LieAlgebra", "abelian", "ad", "bernoulli", "dexp", "dexpinv", "dexpinv_derivative", "gl", "se3", "so", "so3",
    "AUVParameters", "auv_sde", "casimirs", "initial_value",
    "LieAlgebraSDE", "ManifoldSDE", "directional_derivative",
    "EM", "SCHEMES", "SRI2", "SRIW1", "SRITableau", "get_scheme",
]
