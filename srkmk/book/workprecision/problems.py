"""What the work–precision chapter compares: the problems and the methods (label, solver, path).

A :class:`Problem` is an SDE with its initial value, final time and the ambient fields of the
numpy baseline (:mod:`srkmk.bench.baselines`); a :class:`Method` is one way to solve it (srkmk's
compiled kernel, srkmk's numpy step, or the baseline). :func:`work_precision_methods` lists every
scheme that applies to a problem's number of noises.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ... import _validation as check
from ...actions import left_multiplication
from ...bench import baselines
from ...lie import so3
from ...models.auv import auv_initial_value, auv_sde
from ...models.sphere import sphere_sde
from ...sde import ManifoldSDE
from ...solver import Solver

PATHS = ("compiled", "numpy", "baseline")

@dataclass(frozen=True)
class Method:
    """One way to solve a problem.

    Attributes
    ----------
    label : str
        Name in tables and plots, e.g. ``"gSRK1.5 (q = 2)"``.
    solver : Solver
        The scheme, form and truncation; for ``path="baseline"`` only its scheme is read
        (the baseline is always ambient).
    path : {"compiled", "numpy", "baseline"}
        srkmk's compiled kernel, srkmk's vectorised numpy step, or the numpy baseline of
        :mod:`srkmk.bench.baselines`.
    min_level, max_level : int, optional
        Steps Δ = T 2^-ℓ outside [min_level, max_level] are not run (an ambient scheme that
        blows up at coarse steps; a numpy path too slow at fine ones).
    """

    label: str
    solver: Solver
    path: str = "compiled"
    min_level: int | None = None
    max_level: int | None = None

    def __post_init__(self):
        if not isinstance(self.label, str) or not self.label:
            raise ValueError(f"`label` must be a non-empty string, got {self.label!r}.")
        check.instance("solver", self.solver, Solver, "srkmk.Solver('SRIW1')")
        if self.path not in PATHS:
            raise ValueError(f"`path` must be one of {PATHS}, got {self.path!r}.")
        if self.path == "baseline" and self.solver.form != "ambient":
            raise ValueError(f"`solver` of a baseline must have form='ambient' (the baseline is ambient), "
                             f"got form={self.solver.form!r} for {self.label!r}.")
        for name in ("min_level", "max_level"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
                raise ValueError(f"`{name}` must be a non-negative integer or None, got {value!r}.")

    def levels(self, levels: Sequence[int]) -> list[int]:
        """The levels of ``levels`` this method runs."""
        lo = -1 if self.min_level is None else self.min_level
        hi = 10**9 if self.max_level is None else self.max_level
        return [level for level in levels if lo <= level <= hi]


@dataclass(frozen=True)
class Problem:
    """A test problem: the SDE, its initial value and final time, and the baseline's fields.

    ``fields`` are the ambient coefficients, component-major, for :mod:`srkmk.bench.baselines`:
    (drift, diffusion) for m = 1 and (drift, column) for m > 1.
    """

    name: str
    sde: ManifoldSDE
    y0: np.ndarray
    T: float
    fields: tuple


def auv_problem(T: float = 1.0) -> Problem:
    """The underwater vehicle of the paper's Sec. 4 (m = 1), from its y_0."""
    return Problem("AUV on se(3)*, m = 1", auv_sde(), auv_initial_value(), check.positive_float("T", T),
                   baselines.auv_fields())


def sphere_problem(kappa: float = 1.0, sigma: float = 0.8, T: float = 1.0) -> Problem:
    """Brownian motion with drift on S² (m = 3, non-commuting noise), from the north pole."""
    return Problem(f"S², m = 3 (κ = {kappa:g}, σ = {sigma:g})", sphere_sde(kappa, sigma), np.array([0.0, 0.0, 1.0]),
                   check.positive_float("T", T), baselines.sphere_fields(kappa, sigma))


def numpy_path(sde: ManifoldSDE) -> ManifoldSDE:
    """The same SDE without its compiled maps, so that :func:`srkmk.simulate` runs its numpy step."""
    check.instance("sde", sde, ManifoldSDE, "srkmk.auv_sde()")
    return ManifoldSDE(sde.action, sde.f0, sde.f, sde.f_jvp, manifold=sde.manifold)


def work_precision_methods(problem: Problem, *, numpy_max_level: int | None = None,
                    ambient_min_level: int | None = None) -> list[Method]:
    """Every srkmk scheme that applies to the problem's m, and the fair baseline.

    m = 1: gEM, gSRK1 (q = 0), gSRK1.5 with q = 1 (the paper's), q = 2 (the default) and the
    closed form; the ambient EM, SRK1, SRK1.5; gSRK1.5 (q = 2) and SRK1.5 on the numpy path; the
    baseline SRIW1. m > 1: gEM, gSRK1 with q = 0 (drops the Lévy-area bracket) and q = 1 (the
    default), the ambient EM and SRK1; gSRK1 (q = 1) on the numpy path; the baseline EM and SRI2.
    """
    m = problem.sde.n_noise
    amb, npl = {"min_level": ambient_min_level}, {"max_level": numpy_max_level}
    if m == 1:
        return [
            Method("gEM", Solver("EM")),
            Method("gSRK1", Solver("SRI2")),
            Method("gSRK1.5 (q = 1)", Solver("SRIW1", q=1)),
            Method("gSRK1.5 (q = 2)", Solver("SRIW1", q=2)),
            Method("gSRK1.5 (closed form)", Solver("SRIW1", q=None)),
            Method("EM (ambient)", Solver("EM", form="ambient"), **amb),
            Method("SRK1 (ambient)", Solver("SRI2", form="ambient"), **amb),
            Method("SRK1.5 (ambient)", Solver("SRIW1", form="ambient"), **amb),
            Method("gSRK1.5 (q = 2), numpy path", Solver("SRIW1", q=2), "numpy", **npl),
            Method("SRK1.5 (ambient), numpy path", Solver("SRIW1", form="ambient"), "numpy",
                   min_level=ambient_min_level, max_level=numpy_max_level),
            Method("SRIW1, numpy baseline", Solver("SRIW1", form="ambient"), "baseline", **amb),
        ]
    return [
        Method("gEM", Solver("EM")),
        Method("gSRK1 (q = 0)", Solver("SRI2", q=0)),
        Method("gSRK1 (q = 1)", Solver("SRI2", q=1)),
        Method("EM (ambient)", Solver("EM", form="ambient"), **amb),
        Method("SRK1 (ambient)", Solver("SRI2", form="ambient"), **amb),
        Method("gSRK1 (q = 1), numpy path", Solver("SRI2", q=1), "numpy", **npl),
        Method("EM, numpy baseline", Solver("EM", form="ambient"), "baseline", **amb),
        Method("SRI2, numpy baseline", Solver("SRI2", form="ambient"), "baseline", **amb),
    ]


#: The closed-form SO(3) problem of the weak chapter: f_0, f_1 constant in so(3), y_0 = I.
SO3_F0, SO3_F1 = (0.3, 0.0, 0.5), (0.0, 0.8, 0.2)

def so3_weak_problem(T: float = 1.0):
    """The weak chapter's SO(3) test: ``(sde, y0, exact)`` with E y(T) = exp(T(f̂_0 + ½ f̂_1²)) y_0."""
    from scipy.linalg import expm  # deferred: scipy.linalg is heavy


    T = check.positive_float("T", T)
    sde = ManifoldSDE.affine(left_multiplication(so3), np.zeros((2, 3, 9)), np.array([SO3_F0, SO3_F1]))
    F0, F1 = so3.hat(np.array(SO3_F0)), so3.hat(np.array(SO3_F1))
    return sde, np.eye(3), expm(T * (F0 + 0.5 * F1 @ F1))
