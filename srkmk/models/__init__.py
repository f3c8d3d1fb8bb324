"""Models: the paper's underwater vehicle (Sec. 4), Brownian motion on S², the stochastic LLG equation.

* :mod:`srkmk.models.auv` — the autonomous underwater vehicle of the paper's Sec. 4 on se(3)*
* :mod:`srkmk.models.sphere` — Brownian motion with drift on S² (isotropic noise, m = 3)
* :mod:`srkmk.models.llg` — the stochastic Landau–Lifshitz–Gilbert equation of a macrospin and
  its Boltzmann equilibrium
"""
from .auv import AUVParameters, auv_casimirs, auv_initial_value, auv_parameters, auv_sde
from .llg import (Alignment, AlignmentHistogram, boltzmann_density, field_direction, langevin, llg_equation,
                  llg_sde, llg_sigma, llg_xi, sphere_quadrature)
from .sphere import sphere_sde

__all__ = [
    "AUVParameters", "auv_casimirs", "auv_initial_value", "auv_parameters", "auv_sde",
    "sphere_sde",
    "Alignment", "AlignmentHistogram", "boltzmann_density", "field_direction", "langevin", "llg_equation",
    "llg_sde", "llg_sigma", "llg_xi", "sphere_quadrature",
]
