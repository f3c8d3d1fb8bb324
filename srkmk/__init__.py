"""srkmk: strong stochastic Runge–Kutta–Munthe-Kaas methods for Itô SDEs on manifolds.

The flat namespace is the integrator; see the modules for details:

* :mod:`srkmk.lie` — so(3), se(3), so(n), gl(n); exp, dexp, dexp⁻¹ (series and closed forms)
* :mod:`srkmk.actions` — group actions on Rⁿ, matrix groups, S², Sym(n), se(3)*
* :mod:`srkmk.maps` — maps f_k as affine data or compiled row functions (the fast path)
* :mod:`srkmk.sde` — the SDE (1) and its Lie-algebra form with the Itô correction
* :mod:`srkmk.manifolds` — manifolds a state may be declared to lie on (checked at the door)
* :mod:`srkmk.tableaux` — Euler–Maruyama, Rößler SRI2 and SRIW1 as data
* :mod:`srkmk.sri` — the SRI step on Rⁿ, vectorised over paths
* :mod:`srkmk.solver` — :class:`Solver` (scheme, form, truncation) and its planned step
* :mod:`srkmk.integrate` — planning a simulation; :func:`simulate` and :func:`solve`
* :mod:`srkmk.levy` — iterated integrals and Lévy areas (Mrongowius–Rößler)
* :mod:`srkmk.brownian` — shared Brownian increments and exact aggregation
* :mod:`srkmk.ensemble` — exact statistics and expectations on executors and dask clusters
* :mod:`srkmk.studies` — the study record shared by strong and weak studies, and its verdicts
* :mod:`srkmk.convergence` — strong-convergence studies with error bars
* :mod:`srkmk.weak` — weak-convergence studies with Monte Carlo error bars
* :mod:`srkmk.heun` — the ambient stochastic Heun scheme, a baseline
* :mod:`srkmk.models` — the underwater vehicle of Sec. 4 (also here, flat); Brownian motion on
  S²; the stochastic Landau–Lifshitz–Gilbert equation (thermal magnetisation)

The book's machinery (records of a chapter, claims tables, the work–precision harness, the
weak-accuracy cost model, dask scaling runs) is :mod:`srkmk.book`; the benchmark is
``python -m srkmk.bench``. Neither is imported by the integrator.
"""
from . import models
from .actions import Action, isospectral, left_multiplication, rotation, se3_dual, translation
from .brownian import BrownianPaths, Increments
from .convergence import ConvergenceStudy, SchemeConvergence, bootstrap_orders, strong_convergence
from .ensemble import Statistics, expectation
from .integrate import simulate, solve
from .levy import LEVY_AREA_METHODS, iterated_integrals, mr_areas, mr_terms
from .lie import (DexpinvOperator, LieAlgebra, abelian, ad, bernoulli, dexp, dexpinv, dexpinv_derivative,
                  dexpinv_operator, gl, se3, so, so3)
from .manifolds import Manifold, orthogonal_group, unit_sphere
from .maps import AffineMaps, RowMaps
from .models.auv import AUVParameters, auv_casimirs, auv_initial_value, auv_parameters, auv_sde
from .sde import LieAlgebraSDE, ManifoldSDE, directional_derivative
from .solver import DEFAULT_Q, DEFAULT_Q_SEVERAL_NOISES, Solver
from .studies import fit_order
from .tableaux import EM, SCHEMES, SRI2, SRIW1, SRITableau, get_scheme
from .weak import WeakConvergence, WeakStudy, noise_free_study, quadrature_mean, weak_convergence

__all__ = [
    # the manifold, the group and its algebra
    "Action", "isospectral", "left_multiplication", "rotation", "se3_dual", "translation",
    "DexpinvOperator", "LieAlgebra", "abelian", "ad", "bernoulli", "dexp", "dexpinv", "dexpinv_derivative",
    "dexpinv_operator", "gl", "se3", "so", "so3",
    # the SDE and its maps
    "ManifoldSDE", "LieAlgebraSDE", "directional_derivative", "AffineMaps", "RowMaps",
    "Manifold", "orthogonal_group", "unit_sphere",
    # schemes, solver and driver
    "EM", "SRI2", "SRIW1", "SCHEMES", "SRITableau", "get_scheme",
    "Solver", "DEFAULT_Q", "DEFAULT_Q_SEVERAL_NOISES", "simulate", "solve",
    # the noise
    "BrownianPaths", "Increments", "LEVY_AREA_METHODS", "iterated_integrals", "mr_areas", "mr_terms",
    # ensembles and studies
    "Statistics", "expectation",
    "ConvergenceStudy", "SchemeConvergence", "strong_convergence", "bootstrap_orders", "fit_order",
    "WeakConvergence", "WeakStudy", "weak_convergence", "noise_free_study", "quadrature_mean",
    # the paper's model, for the first example
    "AUVParameters", "auv_casimirs", "auv_initial_value", "auv_parameters", "auv_sde",
    # subpackage
    "models",
]
