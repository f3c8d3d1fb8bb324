"""Solvers: which scheme, form and truncation integrate an SDE (:class:`Solver`), and
one solver's step for one SDE, planned once per solve (a :class:`Stepper`, by :func:`plan_stepper`).

A :class:`LaneStepper` runs a compiled block kernel across paths in SIMD lanes (:mod:`srkmk._lanes`,
:mod:`srkmk._lanes_matrix`) when the SDE's maps have a compiled form (:mod:`srkmk.maps`: affine
maps, or user row maps called path by path inside the lanes) and its action a compiled
implementation. Otherwise a :class:`NumpyStepper` runs the vectorised numpy step of
:mod:`srkmk.sri`, looping in Python over time steps only. Both give the same numbers to rounding
(``tests/test_fused.py``).

Shapes: states ``(paths, *state_shape)``, algebra elements ``(paths, d)``, increments
``(paths, m)`` per step or ``(paths, steps, m)`` per block.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from . import _jit, _lanes
from . import _validation as check
from .brownian import Increments
from .lie import _dexpinv_coefficients, _raise_singular, _warn_outside_radius
from .maps import AffineMaps
from .sde import ManifoldSDE
from .sri import TableauPlan, _sri_step
from .tableaux import SRITableau, get_scheme

#: Default dexp⁻¹ truncation index per scheme for one noise, chosen from measurement (the
#: truncation chapter): q = 0 keeps orders 0.5 and 1, but order 1.5 needs q = 2, not the
#: paper's q = 1.
DEFAULT_Q = {"EM": 0, "SRI2": 0, "SRIW1": 2}

#: The same for m > 1 noises (the several-noises chapter): with q = 0, gSRK1 drops the term
#: Σ_{k<l} [f_k, f_l] A_kl, the Lévy areas times the brackets of the f_k, and falls to
#: order 0.5 on non-commutative noise; q = 1 keeps the first bracket and order 1.
DEFAULT_Q_SEVERAL_NOISES = {"EM": 0, "SRI2": 1}


_SHORT_NAMES = {"EM": "EM", "SRI2": "SRK1", "SRIW1": "SRK1.5"}


@dataclass(frozen=True, repr=False)
class Solver:
    """How to integrate an SDE on a manifold: a scheme, a form and a dexp⁻¹ truncation.

    Parameters
    ----------
    scheme : str or SRITableau
        ``"EM"`` (strong order 0.5, any m), ``"SRI2"`` (strong order 1, any m: Rößler's
        scalar-noise form for m = 1 and his general-noise form with Lévy areas for m > 1) or
        ``"SRIW1"`` (strong order 1.5, m = 1 only).
    form : {"srkmk", "ambient"}
        ``"srkmk"``: Algorithm 3.1, the SRI step in the Lie algebra followed by the
        action, so the solution stays on M. ``"ambient"``: the SRI step applied directly
        to the ambient coefficients of Eq. (1).
    q : int, None or "default"
        dexp⁻¹ truncation index for ``"srkmk"``; None is the closed form and
        ``"default"`` is :data:`DEFAULT_Q` for the scheme (one noise) or
        :data:`DEFAULT_Q_SEVERAL_NOISES` (m > 1).
    ito_correction : bool
        Include ½ Σ Dg_i[g_i] in the Lie-algebra drift. ``False`` is the paper-literal
        Eq. (5), which converges to a different process; use it only to show that.

    Examples
    --------
    >>> import srkmk as sk
    >>> sk.Solver("SRI2", q=1)
    Solver('SRI2', form='srkmk', q=1)
    """

    scheme: str | SRITableau = "SRIW1"
    form: str = "srkmk"
    q: int | None | str = "default"
    ito_correction: bool = True

    def __post_init__(self):
        object.__setattr__(self, "scheme", get_scheme(self.scheme))
        if self.form not in ("srkmk", "ambient"):
            raise ValueError(f"`form` must be 'srkmk' or 'ambient', got {self.form!r}.")
        if self.q != "default":
            check.truncation_index(self.q)
        if not isinstance(self.ito_correction, bool):
            raise ValueError(f"`ito_correction` must be True or False, got {self.ito_correction!r}.")
        if self.form == "ambient" and not self.ito_correction:
            raise ValueError(
                "`ito_correction=False` applies to form='srkmk' only; the ambient form always solves Eq. (1)."
            )

    def __repr__(self) -> str:
        options = f", form={self.form!r}"
        if self.form == "srkmk":
            options += f", q={self.q!r}" + ("" if self.ito_correction else ", ito_correction=False")
        return f"Solver({self.scheme.name!r}{options})"

    def truncation_for(self, n_noise: int = 1) -> int | None:
        """The dexp⁻¹ truncation index used with ``n_noise`` Wiener processes (None: closed form)."""
        if self.q != "default":
            return self.q
        return (DEFAULT_Q if n_noise == 1 else DEFAULT_Q_SEVERAL_NOISES).get(self.scheme.name, 2)

    @property
    def label(self) -> str:
        """Short name in the paper's style: gEM, gSRK1, gSRK1.5 (SRKMK) or SRK1 (ambient)."""
        name = _SHORT_NAMES.get(self.scheme.name, self.scheme.name)
        return ("g" + name) if self.form == "srkmk" else name

    def step(self, sde: ManifoldSDE, y, h: float, dW, I10=None, I=None) -> np.ndarray:
        """One step of this solver on ``sde``: the one way to take a single step.

        Parameters
        ----------
        sde : ManifoldSDE
        y : array, shape (paths, *state_shape)
        h : float
        dW : array, shape (paths, m)
        I10 : array, shape (paths, m), optional
            I_(1,0) on this step; required by SRIW1 (one noise).
        I : array, shape (paths, m, m), optional
            The double Itô integrals I_(k,l) (:func:`srkmk.iterated_integrals`); required by
            SRI2 with m > 1.

        Returns
        -------
        ndarray, shape (paths, *state_shape)
            The states after one step, by the vectorised numpy step (the compiled kernels of
            :func:`srkmk.simulate` give the same numbers to rounding).
        """
        return NumpyStepper(self, sde).step(y, h, dW, I10, I)

    def compiled_for(self, sde: ManifoldSDE) -> bool:
        """Whether :func:`srkmk.simulate` runs this solver on ``sde`` with the compiled kernel."""
        return plan_stepper(self, sde).compiled


_EMPTY3, _EMPTY4 = np.empty((0, 0, 0)), np.empty((0, 0, 0, 0))


class Stepper(Protocol):
    """One solver's step for one SDE, planned once per solve by :func:`plan_stepper` (internal):
    what the driver (:mod:`srkmk._runner`) calls.

    Two implementations: :class:`LaneStepper`, the compiled block kernel across paths in SIMD
    lanes, and :class:`NumpyStepper`, the vectorised numpy step. A stepper is shared by the threads
    that run chunks, so its scratch lives in a :meth:`workspace` per chunk.

    Attributes
    ----------
    solver : Solver
    sde : ManifoldSDE
    uses_I10, uses_iterated : bool
        Whether it reads I_(1,0) (one noise), the double integrals (m > 1).
    compiled : bool
        Whether the compiled kernel runs.
    """

    solver: Solver
    sde: ManifoldSDE
    uses_I10: bool
    uses_iterated: bool
    compiled: bool

    def workspace(self, n_paths: int):
        """Scratch for :meth:`advance_unchecked` on ``n_paths`` paths (None if it needs none)."""

    def advance(self, y: np.ndarray, inc: Increments, trajectory: np.ndarray | None = None,
                where: tuple[range, int] = (range(0), 0)) -> np.ndarray:
        """Advance ``y`` through the steps of ``inc`` (checked; ``y`` is not modified)."""

    def advance_unchecked(self, y: np.ndarray, inc: Increments, trajectory: np.ndarray | None,
                          where: tuple[range, int], work) -> np.ndarray:
        """:meth:`advance` on arguments as the driver makes them; ``y`` may be overwritten."""

    def step(self, y: np.ndarray, h: float, dW: np.ndarray, I10=None, I=None) -> np.ndarray:
        """One step of the vectorised numpy path."""

    def describe(self) -> str:
        """The solver in words."""


def plan_stepper(solver: Solver, sde: ManifoldSDE) -> Stepper:
    """The stepper of ``solver`` on ``sde``: a :class:`LaneStepper` when numba is available, the
    action has a compiled implementation (``sde.action.kernel``) for the solver's form and the maps
    a compiled form (``sde.compiled``: :mod:`srkmk.maps`), else a :class:`NumpyStepper`."""
    plain = NumpyStepper(solver, sde)
    record, maps = sde.action.kernel, sde.compiled
    if not _jit.AVAILABLE or record is None or maps is None:
        return plain
    variant = "ambient" if solver.form == "ambient" else ("closed" if plain.q is None else "series")
    if variant not in record.operations:
        return plain
    # affine maps run across paths in SIMD lanes; user row maps are called path by path inside the lanes
    if isinstance(maps, AffineMaps):
        kernel = record.kernel(variant)
    else:
        kernel = record.kernel(variant, _lanes.row_maps(maps.evaluate, maps.jvp), maps.fingerprint)
    tableau, plan = plain.plan.kernel_data()
    # B_k/k!, k = 0..q, for the series (the closed form reads none)
    coefficients = np.array(_dexpinv_coefficients(plain.q or 0))
    return LaneStepper(plain, kernel, (maps.params, solver.ito_correction, coefficients, tableau, plan))


class NumpyStepper:
    """The :class:`Stepper` of the vectorised numpy step (:mod:`srkmk.sri`), looping in Python over
    the time steps only.

    Attributes beyond the protocol's: ``plan`` (the :class:`srkmk.sri.TableauPlan`), ``q`` (the
    dexp⁻¹ truncation) and ``lie`` (the Ω-SDE of the SRKMK form, None for the ambient form).
    """

    compiled = False

    def __init__(self, solver: Solver, sde: ManifoldSDE):
        check.instance("solver", solver, Solver, "srkmk.Solver('SRI2')")
        check.instance("sde", sde, ManifoldSDE, "srkmk.auv_sde()")
        tableau, m = solver.scheme, sde.n_noise
        tableau.check_noise(m)
        self.solver, self.sde = solver, sde
        self.plan = TableauPlan.of(tableau)
        self.uses_I10 = m == 1 and tableau.needs_I10
        self.uses_iterated = m > 1 and tableau.needs_iterated
        self.q = solver.truncation_for(m)
        self.lie = sde.lie_algebra_sde(self.q, solver.ito_correction) if solver.form == "srkmk" else None

    def __repr__(self) -> str:
        return f"NumpyStepper({self.describe()}, {self.sde!r})"

    def workspace(self, n_paths: int) -> None:
        return None

    def advance(self, y: np.ndarray, inc: Increments, trajectory: np.ndarray | None = None,
                where: tuple[range, int] = (range(0), 0)) -> np.ndarray:
        """Advance ``y`` through the steps of ``inc``; write each new state into ``trajectory``.

        ``y`` (paths, *state_shape) is not modified: a read-only, non-contiguous or integer
        array is copied to float. ``trajectory`` is (steps, paths, *state_shape) or None;
        ``where`` = (path indices, index of the block's first step), for error messages.
        """
        y = _checked_advance(self, y, inc, trajectory)
        return self.advance_unchecked(y, inc, trajectory, where, self.workspace(y.shape[0]))

    def advance_unchecked(self, y, inc, trajectory, where, work):
        """:meth:`advance` on checked arguments (``work`` is unused)."""
        with np.errstate(over="ignore", invalid="ignore"):  # a non-finite state is reported below
            I = inc.iterated() if self.uses_iterated else None
            for n in range(inc.steps):
                y = self._step(y, inc.h, inc.dW[:, n], inc.I10[:, n] if self.uses_I10 else None,
                               None if I is None else I[:, n])
                finite = np.isfinite(y.reshape(y.shape[0], -1)).all(axis=1)
                if not finite.all():
                    _raise_nonfinite(self, np.flatnonzero(~finite), n, inc.h, where)
                if trajectory is not None:
                    trajectory[n] = y
        return y

    def step(self, y: np.ndarray, h: float, dW: np.ndarray, I10=None, I=None) -> np.ndarray:
        """One step of the vectorised numpy path from the states ``y`` (paths, *state_shape).

        ``dW`` is (paths, m); ``I10`` (paths, m) is required when ``uses_I10`` and the
        double integrals ``I`` (paths, m, m) when ``uses_iterated``.
        """
        sde = self.sde
        y = check.real_array("y", y, sde.state_shape)
        if y.shape[1:] != sde.state_shape:
            raise ValueError(f"`y` must have shape (paths, *state_shape) = (paths, *{sde.state_shape}), got {y.shape}.")
        h = check.positive_float("h", h)
        shape = (y.shape[0], sde.n_noise)
        dW = check.real_array("dW", dW)
        if dW.shape != shape:
            raise ValueError(f"`dW` must have shape (paths, m) = {shape}, got {dW.shape}.")
        if self.uses_I10:
            I10 = check.real_array("I10", I10)
            if I10.shape != shape:
                raise ValueError(f"`I10` must have shape (paths, m) = {shape}, got {I10.shape}.")
        if self.uses_iterated:
            I = check.real_array("I", I)
            if I.shape != shape + (sde.n_noise,):
                raise ValueError(f"`I` must have shape (paths, m, m) = {shape + (sde.n_noise,)}, got {I.shape}.")
        return self._step(y, h, dW, I10 if self.uses_I10 else None, I if self.uses_iterated else None)

    def _step(self, y, h, dW, I10, I):
        sde, plan = self.sde, self.plan
        if self.lie is not None:
            # Algorithm 3.1: one SRI step for Ω from Ω = 0, then y_{n+1} = λ(Ω_1, y_n).
            lie = self.lie
            x = np.zeros((y.shape[0], sde.action.algebra.dim))
            omega = _sri_step(plan, lambda om: lie.drift(om, y), lambda om: lie.diffusion(om, y), x, h, dW, I10, I,
                              at_x=lie.at_zero(y), column=lambda k, om: lie.column(k, om, y))
            return sde.action.act(omega, y)
        shape, m = sde.state_shape, sde.n_noise
        size = int(np.prod(shape))

        def unflat(x):
            return x.reshape((-1,) + shape)

        x = _sri_step(plan,
                      lambda x: sde.ambient_drift(unflat(x)).reshape(-1, size),
                      lambda x: sde.ambient_diffusion(unflat(x)).reshape(-1, size, m),
                      y.reshape(-1, size), h, dW, I10, I,
                      column=lambda k, x: sde.ambient_column(k, unflat(x)).reshape(-1, size))
        return unflat(x)

    def describe(self) -> str:
        """The solver in words, e.g. "gSRK1 (SRI2, q = 1)" or "SRK1 (SRI2, ambient)"."""
        s = self.solver
        if s.form == "ambient":
            detail = "ambient"
        else:
            detail = "closed-form dexp⁻¹" if self.q is None else f"q = {self.q}"
        return f"{s.label} ({s.scheme.name}, {detail})"


class LaneStepper:
    """The :class:`Stepper` of a compiled lane kernel (:mod:`srkmk._lanes`): whole blocks of steps
    across paths in SIMD lanes, for an action with a compiled implementation and compiled maps.

    Parameters
    ----------
    numpy : NumpyStepper
        The same solver on the same SDE: its plan, its single numpy :meth:`step` and its words.
    kernel : compiled function
        The lane kernel (:meth:`srkmk._lanes.LaneAction.kernel`).
    constants : tuple
        The kernel's leading arguments: (maps' params, ito_correction, dexp⁻¹ coefficients,
        tableau, plan).
    """

    compiled = True

    def __init__(self, numpy: NumpyStepper, kernel, constants: tuple):
        self.numpy, self.kernel, self.constants = numpy, kernel, constants
        self.solver, self.sde, self.plan, self.q = numpy.solver, numpy.sde, numpy.plan, numpy.q
        self.uses_I10, self.uses_iterated = numpy.uses_I10, numpy.uses_iterated

    def __repr__(self) -> str:
        return f"LaneStepper({self.describe()}, {self.sde!r})"

    def workspace(self, n_paths: int) -> tuple:
        """The kernel's scratch for ``n_paths`` paths: (vectors, stages) of :func:`srkmk._lanes.workspace`,
        and the per-path first non-finite step and flags, (n_paths,) int each."""
        sde, action = self.sde, self.sde.action
        vectors, stages = _lanes.workspace(self.solver.form == "srkmk", action.algebra.dim,
                                           int(np.prod(sde.state_shape)), sde.n_noise, self.plan.tableau.stages,
                                           action.kernel.matrix_size(action.algebra))
        return vectors, stages, np.empty(n_paths, dtype=np.int64), np.empty(n_paths, dtype=np.int64)

    def advance(self, y: np.ndarray, inc: Increments, trajectory: np.ndarray | None = None,
                where: tuple[range, int] = (range(0), 0)) -> np.ndarray:
        """As :meth:`NumpyStepper.advance`, by the compiled kernel."""
        y = _checked_advance(self, y, inc, trajectory)
        return self.advance_unchecked(y, inc, trajectory, where, self.workspace(y.shape[0]))

    def advance_unchecked(self, y, inc, trajectory, where, work):
        """:meth:`advance` on checked arguments: ``y`` a C-contiguous float array, which the kernel
        overwrites, and ``work`` from :meth:`workspace` for ``len(y)`` paths."""
        vectors, stages, bad, status = work
        P, S = y.shape[0], inc.steps
        Y = y.reshape(P, -1)
        general = self.sde.n_noise > 1
        I10 = np.ascontiguousarray(inc.I10) if self.uses_I10 else _EMPTY3
        area = np.ascontiguousarray(inc.area) if general and inc.area is not None else _EMPTY4
        # the kernel writes the trajectory in place when it is laid out as (steps, paths, D)
        direct = trajectory is not None and trajectory.flags.c_contiguous and trajectory.dtype == np.float64
        if trajectory is None:
            traj = _EMPTY3
        else:
            traj = trajectory.reshape(S, P, Y.shape[1]) if direct else np.empty((S, P, Y.shape[1]))
        self.kernel(*self.constants, inc.h, Y, np.ascontiguousarray(inc.dW), I10, area, general, traj, bad, status,
                    vectors, stages)

        if (bad >= 0).any():
            first = bad[bad >= 0].min()
            _raise_nonfinite(self, np.flatnonzero(bad == first), int(first), inc.h, where)
        flags = np.bitwise_or.reduce(status)
        if flags & _lanes.SINGULAR:
            _raise_singular(self.sde.action.algebra.name)
        if flags & _lanes.OUTSIDE:
            _warn_outside_radius(self.sde.action.algebra, True)
        if trajectory is not None and not direct:
            trajectory[...] = traj.reshape(trajectory.shape)
        return y

    def step(self, y: np.ndarray, h: float, dW: np.ndarray, I10=None, I=None) -> np.ndarray:
        """One step of the vectorised numpy path (:meth:`NumpyStepper.step`)."""
        return self.numpy.step(y, h, dW, I10, I)

    def describe(self) -> str:
        """The solver in words (:meth:`NumpyStepper.describe`)."""
        return self.numpy.describe()


def _checked_advance(stepper: Stepper, y, inc, trajectory) -> np.ndarray:
    """The states ``y`` of :meth:`Stepper.advance` as a fresh float array, its arguments checked."""
    y = check.real_array("y", y)
    shape = stepper.sde.state_shape
    if y.ndim == 0 or y.shape[1:] != shape:
        raise ValueError(f"`y` must have shape (paths, *state_shape) = (paths, *{shape}), got {y.shape}.")
    check.instance("inc", inc, Increments, "BrownianPaths(...).increments()")
    m, uses_I10 = stepper.sde.n_noise, stepper.uses_I10
    if inc.dW.shape[0] != y.shape[0] or inc.dW.shape[2] != m or (uses_I10 and inc.I10 is None):
        raise ValueError(
            f"`inc` must hold increments (paths, steps, m) for the {y.shape[0]} paths of `y` and m = "
            f"{m}{' with I10' if uses_I10 else ''}, got dW of shape {inc.dW.shape}"
            f"{' and no I10' if uses_I10 and inc.I10 is None else ''}."
        )
    if trajectory is not None and (not isinstance(trajectory, np.ndarray)
                                   or trajectory.shape != (inc.steps,) + y.shape):
        raise ValueError(f"`trajectory` must be an array of shape (steps, *y.shape) = "
                         f"{(inc.steps,) + y.shape}, or None; got {getattr(trajectory, 'shape', trajectory)}.")
    if trajectory is not None and not trajectory.flags.writeable:
        raise ValueError("`trajectory` must be a writeable array; pass np.empty((steps, *y.shape)) or None.")
    return np.array(y, dtype=float, order="C")


def _raise_nonfinite(stepper: Stepper, paths_bad, n, h, where):
    paths, first_step = where
    index = [paths[p] if len(paths) else int(p) for p in paths_bad[:5]]
    more = f" and {len(paths_bad) - 5} more" if len(paths_bad) > 5 else ""
    step = first_step + n + 1
    raise FloatingPointError(
        f"the solution of {stepper.describe()} became NaN or inf at step {step} (t = {step * h:.6g}) on "
        f"path(s) {index}{more}: the SDE may blow up, a map may return NaN, or h = {h:.3g} is too large "
        "for it; try a smaller step."
    )
