"""The SRI step, the SRKMK step (Algorithm 3.1) and the driver.

Shapes: states are ``(paths, *state_shape)``, algebra elements ``(paths, d)``,
increments ``(paths, m)``; trajectories are ``(steps + 1, paths, *state_shape)``.

Each run of :func:`simulate` is planned once: the tableau plan, the dexp⁻¹ operator for q
and, when the SDE's maps and action have compiled forms (:mod:`srkmk.maps`), the fused
kernel, which advances a chunk of paths through a whole block of steps in one call: across
paths in SIMD lanes for affine maps (:mod:`srkmk._lanes`), path by path for user row maps
(:mod:`srkmk._fused`). Otherwise the vectorised numpy step below runs, looping in Python over
time steps only. Both give the same numbers to rounding (``tests/test_fused.py``).
"""
from __future__ import annotations

import numbers

from collections.abc import Callable
from dataclasses import dataclass
from math import factorial

import numpy as np

from . import _jit
from . import _validation as check
from . import levy
from ._runner import ChunkTask, available_cores, run_chunks
from ._series import bernoulli_fraction
from .brownian import BrownianPaths, Increments
from .sde import ManifoldSDE
from .tableaux import SRITableau, get_scheme

#: Default dexp⁻¹ truncation index per scheme for one noise, chosen from measurement (the
#: truncation chapter): q = 0 keeps orders 0.5 and 1, but order 1.5 needs q = 2, not the
#: paper's q = 1.
DEFAULT_Q = {"EM": 0, "SRI2": 0, "SRIW1": 2}

#: The same for m > 1 noises (the several-noises chapter): with q = 0, gSRK1 drops the term
#: Σ_{k<l} [f_k, f_l] A_kl, the Lévy areas times the brackets of the f_k, and falls to
#: order 0.5 on non-commutative noise; q = 1 keeps the first bracket and order 1.
DEFAULT_Q_SEVERAL_NOISES = {"EM": 0, "SRI2": 1}


@dataclass(frozen=True)
class TableauPlan:
    """What the step needs from an :class:`SRITableau`, derived once per solve.

    Attributes
    ----------
    tableau : SRITableau
    needs_a, needs_b : tuple of bool, length s
        Whether a(H0_i), b(H1_i) enter the step at all.
    h0_is_x, h1_is_x : tuple of bool, length s
        Whether stage H0_i, H1_i equals X, so a(X), b(X) can be reused.
    h0_entries, h1_entries : tuple, length s
        Per row i, ``(j, A_ij, B_ij)`` for the nonzero entries of (A0, B0), (A1, B1), as
        Python floats (indexing numpy arrays costs more per step than the arithmetic).
    scalar_weights : tuple of (k, ndarray (s, 1, 1))
        β_1 and the nonzero β_2..β_4 (k = 0..3) of the scalar-noise update.
    """

    tableau: SRITableau
    needs_a: tuple
    needs_b: tuple
    h0_is_x: tuple
    h1_is_x: tuple
    h0_entries: tuple
    h1_entries: tuple
    scalar_weights: tuple

    @classmethod
    def of(cls, scheme) -> TableauPlan:
        if isinstance(scheme, TableauPlan):
            return scheme
        t = get_scheme(scheme)
        s = t.stages
        betas = np.stack([t.beta1, t.beta2, t.beta3, t.beta4])

        def entries(A, B, i):
            return tuple((j, float(A[i, j]), float(B[i, j])) for j in range(i) if A[i, j] or B[i, j])

        def flags(values):
            return tuple(bool(v) for v in values)

        return cls(
            tableau=t,
            needs_a=flags((t.alpha != 0) | t.A0.any(axis=0) | t.A1.any(axis=0)),
            needs_b=flags(betas.any(axis=0) | t.B0.any(axis=0) | t.B1.any(axis=0)),
            h0_is_x=flags(~(t.A0.any(axis=1) | t.B0.any(axis=1))),
            h1_is_x=flags(~(t.A1.any(axis=1) | t.B1.any(axis=1))),
            h0_entries=tuple(entries(t.A0, t.B0, i) for i in range(s)),
            h1_entries=tuple(entries(t.A1, t.B1, i) for i in range(s)),
            scalar_weights=tuple((k, beta[:, None, None]) for k, beta in enumerate(betas) if k == 0 or beta.any()),
        )

    def kernel_data(self) -> tuple[tuple, np.ndarray]:
        """The tableau as the fused kernel reads it: (A0, A1, B0, B1, α, β1..β4) and the flags."""
        t = self.tableau
        coefficients = tuple(np.array(getattr(t, key)) for key in
                             ("A0", "A1", "B0", "B1", "alpha", "beta1", "beta2", "beta3", "beta4"))
        plan = np.array([self.needs_a, self.needs_b, self.h0_is_x, self.h1_is_x], dtype=np.int64)
        return coefficients, plan


def _weighted(b: np.ndarray, w) -> np.ndarray:
    """Σ_k b[..., k] w[:, k]: diffusion (paths, D, m) times noise weights (paths, m) or a scalar."""
    if b.shape[-1] == 1:
        return b[..., 0] * w
    return (b @ w[:, :, None])[..., 0]


def _accumulate(total: np.ndarray, term: np.ndarray, x: np.ndarray) -> np.ndarray:
    """total + term, in place unless ``total`` is still the step's input ``x``."""
    if total is x:
        return x + term
    total += term
    return total


def sri_step(
    scheme,
    drift: Callable,
    diffusion: Callable,
    x: np.ndarray,
    h: float,
    dW: np.ndarray,
    I10: np.ndarray | None = None,
    I: np.ndarray | None = None,
    *,
    at_x: tuple[np.ndarray, np.ndarray] | None = None,
    column: Callable | None = None,
) -> np.ndarray:
    """One step of an SRI scheme (Rößler 2010) for dX = a(X) dt + Σ_k b^k(X) dW_k.

    The scalar-noise form runs unless the double integrals ``I`` are given; then the
    general-noise form runs (:mod:`srkmk.tableaux` gives both).

    Parameters
    ----------
    scheme : SRITableau, TableauPlan or name
    drift : callable ``(paths, D) -> (paths, D)``
    diffusion : callable ``(paths, D) -> (paths, D, m)``
    x : ndarray, shape (paths, D)
    h : float
    dW : ndarray, shape (paths, m)
    I10 : ndarray, shape (paths, m), optional
        I_(1,0) on this step, for schemes that use it (scalar noise).
    I : ndarray, shape (paths, m, m), optional
        The double Itô integrals I_(l,k) on this step (general form).
    at_x : (a(x), b(x)), optional
        The coefficients at x, if the caller has them cheaply (SRKMK at Ω = 0).
    column : callable ``(k, (paths, D)) -> (paths, D)``, optional
        The k-th diffusion column b^{k+1} alone; required by the general form.

    Returns
    -------
    ndarray, shape (paths, D)
    """
    plan = TableauPlan.of(scheme)
    check.function("drift", drift, "(paths, D) -> (paths, D)")
    check.function("diffusion", diffusion, "(paths, D) -> (paths, D, m)")
    if column is not None:
        check.function("column", column, "(k, (paths, D)) -> (paths, D)")
    x = check.real_array("x", x, ndim=2)
    h = check.positive_float("h", h)
    dW = check.real_array("dW", dW, ndim=2)
    if dW.shape[0] != x.shape[0]:
        raise ValueError(f"`dW` must have shape (paths, m) with paths = {x.shape[0]} as in `x`, got {dW.shape}.")
    paths, m = dW.shape
    if I10 is not None:
        I10 = check.real_array("I10", I10)
        if I10.shape != dW.shape:
            raise ValueError(f"`I10` must have the shape of `dW`, {dW.shape}, got {I10.shape}.")
    if I is not None:
        I = check.real_array("I", I)
        if I.shape != (paths, m, m):
            raise ValueError(f"`I` must have shape (paths, m, m) = {(paths, m, m)}, got {I.shape}.")
    if I is not None and column is None:
        raise ValueError("`column` is required by the general-noise form (when `I` is given).")
    if at_x is None:
        at_x = drift(x), diffusion(x)
    for name, value, shape in (("drift", at_x[0], x.shape), ("diffusion", at_x[1], x.shape + (m,))):
        if np.shape(value) != shape:
            raise ValueError(
                f"`{name}` returned shape {np.shape(value)} at `x` {x.shape} with `dW` {dW.shape}; it must "
                f"return {shape}, (paths, D) for the drift and (paths, D, m) for the diffusion."
            )
    if plan.tableau.needs_I10 and I is None and I10 is None:
        raise ValueError(f"`I10` is required by scheme {plan.tableau.name!r}; pass I_(1,0) increments.")
    return _sri_step(plan, drift, diffusion, x, h, dW, I10, I, at_x=at_x, column=column)


def _sri_step(plan, drift, diffusion, x, h, dW, I10, I, *, at_x=None, column=None):
    """:func:`sri_step` on checked arguments, for the integrator's inner loop."""
    t = plan.tableau
    general = I is not None
    sqrt_h = float(np.sqrt(h))
    ax, bx = at_x if at_x is not None else (None, None)
    a_vals: list[np.ndarray | None] = [None] * t.stages
    b_vals: list[np.ndarray | None] = [None] * t.stages  # (paths, D, m)
    i10_over_h = I10 / h if I10 is not None else None

    def stage(entries, noise):
        # H0_i = X + Σ_j A0_ij a(H0_j) h + Σ_j B0_ij b(H1_j) I_(1,0)/h, and H1_i with (A1, B1, √h)
        value = x
        for j, A, B in entries:
            if A:
                value = _accumulate(value, (A * h) * a_vals[j], x)
            if B and noise is not None:
                value = _accumulate(value, _weighted(b_vals[j], B * noise), x)
        return value

    for i in range(t.stages):
        if plan.needs_a[i]:
            if plan.h0_is_x[i]:
                if ax is None:
                    ax = drift(x)
                a_vals[i] = ax
            else:
                a_vals[i] = drift(stage(plan.h0_entries[i], None if general else i10_over_h))
        if plan.needs_b[i]:
            if plan.h1_is_x[i]:
                if bx is None:
                    bx = diffusion(x)
                b_vals[i] = bx
            elif general:
                # H^(k)_i = X + Σ_j A1_ij a(H0_j) h + Σ_j Σ_l B1_ij b^l(H^(l)_j) I_(l,k)/√h
                base = stage(plan.h1_entries[i], None)
                noise = sum(B * np.einsum("pdl,plk->pdk", b_vals[j], I)
                            for j, _, B in plan.h1_entries[i] if B) / sqrt_h
                b_vals[i] = np.stack([column(k, base + noise[..., k]) for k in range(I.shape[-1])], axis=-1)
            else:
                b_vals[i] = diffusion(stage(plan.h1_entries[i], sqrt_h))
    out = x
    for i, alpha in enumerate(t.alpha.tolist()):
        if alpha:
            out = _accumulate(out, (alpha * h) * a_vals[i], x)
    if general:
        # X' += Σ_i Σ_k (β1_i ΔW_k + β2_i √h) b^k(H^(k)_i)
        for i in range(t.stages):
            if plan.needs_b[i] and (t.beta1[i] or t.beta2[i]):
                out = _accumulate(out, _weighted(b_vals[i], t.beta1[i] * dW + t.beta2[i] * sqrt_h), x)
        return out
    # X' += Σ_i (β1_i ΔW + β2_i I_(1,1)/√h + β3_i I_(1,0)/h + β4_i I_(1,1,1)/h) b(H1_i),
    # I_(1,1) = (ΔW² − h)/2, I_(1,1,1) = (ΔW³ − 3hΔW)/6; weights of all stages at once (s, paths, m)
    weights = None
    for k, beta in plan.scalar_weights:
        if k == 0:
            noise = dW
        elif k == 1:
            noise = (dW * dW - h) / (2.0 * sqrt_h)
        elif k == 2:
            noise = i10_over_h
        else:
            noise = (dW * dW - 3.0 * h) * dW / (6.0 * h)
        if weights is None:
            weights = beta * noise
        else:
            weights += beta * noise
    for i in range(t.stages):
        if plan.needs_b[i]:
            out = _accumulate(out, _weighted(b_vals[i], weights[i]), x)
    return out


_SHORT_NAMES = {"EM": "EM", "SRI2": "SRK1", "SRIW1": "SRK1.5"}


@dataclass(frozen=True)
class Solver:
    """How to integrate an SDE on a manifold.

    Attributes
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


def _dexpinv_coefficients(q: int | None) -> np.ndarray:
    # B_k/k!, k = 0..q, for the series in the fused kernel (unused for the closed form)
    return np.array([float(bernoulli_fraction(k) / factorial(k)) for k in range((q or 0) + 1)])


_EMPTY3, _EMPTY4 = np.empty((0, 0, 0)), np.empty((0, 0, 0, 0))


class Stepper:
    """One solver's step for one SDE, planned once per solve.

    ``advance(y, increments)`` moves the states ``y`` (paths, *state_shape) through every
    step of one block of increments; ``uses_I10`` and ``uses_iterated`` say which random
    variables it reads; ``fused`` whether the compiled kernel runs.
    """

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
        self.fused = self._fused_kernel()

    def _fused_kernel(self):
        """The compiled block kernel and its constant arguments, or None (numpy path)."""
        sde, solver = self.sde, self.solver
        kernel, maps = sde.action.kernel, sde.compiled
        if not _jit.AVAILABLE or kernel is None or maps is None:
            return None
        from . import _fused, _lanes
        from .maps import AffineMaps

        q = self.q
        variant = "ambient" if solver.form == "ambient" else ("closed" if q is None else "series")
        if isinstance(maps, AffineMaps):
            entry, workspace = _lanes.ENTRY_POINTS[kernel, variant], _lanes.workspace
        else:
            ops = _fused.ACTION_OPS[kernel, variant] + (maps.evaluate, maps.jvp)
            kernel_for_rows = _fused.ROW_KERNELS[variant]

            def entry(params, *args):
                kernel_for_rows(*ops, params, *args)
            workspace = _fused.workspace
        tableau, plan = self.plan.kernel_data()
        constants = (maps.params, solver.ito_correction, _dexpinv_coefficients(q), tableau, plan)
        return entry, constants, workspace

    def advance(self, y: np.ndarray, inc: Increments, trajectory: np.ndarray | None = None,
                where: tuple[range, int] = (range(0), 0)) -> np.ndarray:
        """Advance ``y`` through the steps of ``inc``; write each new state into ``trajectory``.

        ``where`` = (path indices, index of the block's first step), for error messages.
        """
        y = check.real_array("y", y)
        shape = self.sde.state_shape
        if y.ndim == 0 or y.shape[1:] != shape:
            raise ValueError(f"`y` must have shape (paths, *state_shape) = (paths, *{shape}), got {y.shape}.")
        check.instance("inc", inc, Increments, "BrownianPaths(...).increments()")
        if inc.dW.shape[0] != y.shape[0] or inc.dW.shape[2] != self.sde.n_noise or (self.uses_I10 and inc.I10 is None):
            raise ValueError(
                f"`inc` must hold increments (paths, steps, m) for the {y.shape[0]} paths of `y` and m = "
                f"{self.sde.n_noise}{' with I10' if self.uses_I10 else ''}, got dW of shape {inc.dW.shape}"
                f"{' and no I10' if self.uses_I10 and inc.I10 is None else ''}."
            )
        if trajectory is not None and (not isinstance(trajectory, np.ndarray)
                                       or trajectory.shape != (inc.steps,) + y.shape):
            raise ValueError(f"`trajectory` must be an array of shape (steps, *y.shape) = "
                             f"{(inc.steps,) + y.shape}, or None; got {getattr(trajectory, 'shape', trajectory)}.")
        if self.fused is not None:
            return self._advance_fused(y, inc, trajectory, where)
        with np.errstate(over="ignore", invalid="ignore"):  # a non-finite state is reported below
            return self._advance_numpy(y, inc, trajectory, where)

    def _advance_numpy(self, y, inc, trajectory, where):
        for n in range(inc.steps):
            I = None
            if self.uses_iterated:
                I = levy._iterated_integrals(inc.dW[:, n], None if inc.area is None else inc.area[:, n], inc.h)
            y = self._step(y, inc.h, inc.dW[:, n], inc.I10[:, n] if self.uses_I10 else None, I)
            finite = np.isfinite(y.reshape(y.shape[0], -1)).all(axis=1)
            if not finite.all():
                self._raise_nonfinite(np.flatnonzero(~finite), n, inc.h, where)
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

    def _advance_fused(self, y, inc, trajectory, where):
        entry, constants, workspace = self.fused
        P, S = y.shape[0], inc.steps
        # the kernel writes the states in place: a read-only array (np.broadcast_to) is copied
        Y = np.require(y.reshape(P, -1), dtype=float, requirements=("C", "W"))
        general = self.sde.n_noise > 1
        I10 = np.ascontiguousarray(inc.I10) if self.uses_I10 else _EMPTY3
        area = np.ascontiguousarray(inc.area) if general and inc.area is not None else _EMPTY4
        traj = np.empty((S, P, Y.shape[1])) if trajectory is not None else _EMPTY3
        bad, status = np.empty(P, dtype=np.int64), np.empty(P, dtype=np.int64)
        from ._fused import OUTSIDE, SINGULAR

        vectors, stages = workspace(self.solver.form == "srkmk", self.sde.action.algebra.dim, Y.shape[1],
                                    self.sde.n_noise, self.plan.tableau.stages)
        entry(*constants, inc.h, Y, np.ascontiguousarray(inc.dW), I10, area, general, traj, bad, status,
              vectors, stages)

        if (bad >= 0).any():
            first = bad[bad >= 0].min()
            self._raise_nonfinite(np.flatnonzero(bad == first), int(first), inc.h, where)
        flags = np.bitwise_or.reduce(status)
        if flags & SINGULAR:
            from .lie import _raise_singular

            _raise_singular(self.sde.action.algebra.name)
        if flags & OUTSIDE:
            from .lie import _warn_outside_radius

            _warn_outside_radius(self.sde.action.algebra, True)
        if trajectory is not None:
            trajectory[...] = traj.reshape(trajectory.shape)
        return Y.reshape(y.shape)

    def describe(self) -> str:
        """The solver in words, e.g. "gSRK1 (SRI2, q = 1)" or "SRK1 (SRI2, ambient)"."""
        s = self.solver
        if s.form == "ambient":
            detail = "ambient"
        else:
            detail = "closed-form dexp⁻¹" if self.q is None else f"q = {self.q}"
        return f"{s.label} ({s.scheme.name}, {detail})"

    def _raise_nonfinite(self, paths_bad, n, h, where):
        paths, first_step = where
        index = [paths[p] if len(paths) else int(p) for p in paths_bad[:5]]
        more = f" and {len(paths_bad) - 5} more" if len(paths_bad) > 5 else ""
        step = first_step + n + 1
        raise FloatingPointError(
            f"the solution of {self.describe()} became NaN or inf at step {step} (t = {step * h:.6g}) on "
            f"path(s) {index}{more}: the SDE may blow up, a map may return NaN, or h = {h:.3g} is too large "
            "for it; try a smaller step."
        )


def _initial_state(y0, state_shape: tuple[int, ...], n_paths: int) -> np.ndarray:
    """``y0`` checked: one state (state_shape) for every path, or one per path."""
    y0 = check.real_array("y0", y0)
    if y0.shape == state_shape or y0.shape == (n_paths,) + state_shape:
        return y0
    raise ValueError(
        f"`y0` must have shape {state_shape} or (n_paths, *state_shape) = {(n_paths,) + state_shape}, "
        f"got {y0.shape}."
    )


def _check_runs(runs, n_steps: int) -> list[tuple[Solver, int]]:
    try:
        runs = list(runs)
    except TypeError:
        raise TypeError(f"`runs` must be a sequence of (Solver, n_steps) pairs, got {runs!r}.") from None
    if not runs:
        raise ValueError("`runs` must hold at least one (Solver, n_steps) pair, got none.")
    checked = []
    for run in runs:
        if not (isinstance(run, (tuple, list)) and len(run) == 2 and isinstance(run[0], Solver)):
            raise TypeError(f"`runs` must hold (Solver, n_steps) pairs, got {run!r}.")
        steps = run[1]
        if isinstance(steps, bool) or not isinstance(steps, numbers.Integral) or steps < 1 or n_steps % steps:
            raise ValueError(
                f"`runs` must give each solver a number of steps that divides the Brownian path's {n_steps} "
                f"fine steps, got {steps!r}; use powers of two."
            )
        checked.append((run[0], steps))
    return checked


def plan_task(sde: ManifoldSDE, y0, runs, brownian: BrownianPaths, *, chunk_paths=None, workers=None,
              executor=None, save_trajectory: bool = False, reduce: Callable | None = None) -> ChunkTask:
    """Validate a simulation and plan it once: what every chunk of paths then runs.

    Shared by :func:`simulate` and :func:`srkmk.expectation`; see :func:`simulate`.
    """
    if not isinstance(sde, ManifoldSDE):
        raise TypeError(f"`sde` must be a srkmk.ManifoldSDE, got {type(sde).__name__}.")
    if not isinstance(brownian, BrownianPaths):
        raise TypeError(
            f"`brownian` must be a srkmk.BrownianPaths, got {type(brownian).__name__}; e.g. "
            f"BrownianPaths(n_paths, {sde.n_noise}, T, n_steps, seed)."
        )
    if brownian.n_noise != sde.n_noise:
        raise ValueError(
            f"`brownian` has {brownian.n_noise} noise(s) but the SDE has m = {sde.n_noise}; "
            f"build it with n_noise={sde.n_noise}."
        )
    runs = _check_runs(runs, brownian.n_steps)
    if not isinstance(save_trajectory, bool):
        raise TypeError(f"`save_trajectory` must be True or False, got {save_trajectory!r}.")
    state = _initial_state(y0, sde.state_shape, brownian.n_paths)
    steppers = [Stepper(solver, sde) for solver, _ in runs]
    factors = [brownian.n_steps // steps for _, steps in runs]
    m = sde.n_noise
    if chunk_paths is None and executor is not None:
        from .ensemble import default_chunk

        chunk_paths = default_chunk(runs, brownian, executor)
    elif chunk_paths is None:  # at most 1000 paths, and at least one chunk per worker
        n_workers = available_cores() if workers is None else check.positive_int("workers", workers)
        chunk_paths = min(1000, -(-brownian.n_paths // n_workers))
    chunk_paths = check.positive_int("chunk_paths", chunk_paths)
    task = ChunkTask(
        steppers=steppers,
        factors=factors,
        brownian=brownian,
        y0=state,
        block=_block_steps(brownian.n_steps, max(factors), chunk_paths * (3 * m + 2 * m * m)),
        I10=any(s.uses_I10 for s in steppers),
        areas=any(s.uses_iterated for s in steppers),
        chunk_paths=chunk_paths,
        save_trajectory=save_trajectory,
        reduce=reduce,
    )
    sde.check_maps(task.initial_states(range(min(4, brownian.n_paths))))
    return task


def _block_steps(fine_steps: int, coarsest_factor: int, doubles_per_step: int, budget: int = 2**23) -> int:
    """Fine steps per block: a multiple of ``coarsest_factor`` that divides ``fine_steps``,
    at most about ``budget`` doubles of increments per block (but at least one coarse step)."""
    coarse_steps = fine_steps // coarsest_factor
    target = max(coarsest_factor, min(4096, budget // max(doubles_per_step, 1)))
    best = 1
    for d in range(1, coarse_steps + 1):
        if coarse_steps % d == 0 and d * coarsest_factor <= target:
            best = d
    return best * coarsest_factor


def simulate(
    sde: ManifoldSDE,
    y0,
    runs,
    brownian: BrownianPaths,
    *,
    chunk_paths: int | None = None,
    workers: int | None = None,
    executor=None,
    progress=False,
    save_trajectory: bool = False,
) -> list[np.ndarray]:
    """Integrate several ``(solver, n_steps)`` runs on the same Brownian paths.

    The increments are drawn once, on the path's fine grid, block by block in time and
    chunk by chunk over paths, and aggregated exactly to each run's grid (Chen's relation,
    Lévy areas included), so memory stays at O(chunk_paths × m² × block) and the results
    are bit-identical for any ``chunk_paths``, ``workers`` or ``executor``: every path has
    its own random stream and is integrated by the same arithmetic.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape or (n_paths, *state_shape)
    runs : sequence of (Solver, int)
        Each solver with its number of steps; every n_steps must divide ``brownian.n_steps``.
    brownian : BrownianPaths
        The paths (n_paths, T, fine grid, seed, Lévy-area method).
    chunk_paths : int, optional
        Paths integrated together; bounds memory. Default: at most 1000, and small enough
        that every worker gets a chunk.
    workers : int, optional
        Threads that run chunks in parallel in this process (compiled kernels release the
        GIL). Default: the number of cores this process may use.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Run the chunks there instead (see :mod:`srkmk.ensemble`).
    progress : bool, "terminal" or text stream
        Show a text progress bar (tqdm) on stderr (True), on the terminal that started the
        process ("terminal": in a Jupyter kernel, outside the notebook), or on the stream.
    save_trajectory : bool
        Return whole trajectories instead of final states.

    Returns
    -------
    list of ndarray
        Per run, the final states (n_paths, *state_shape), or with ``save_trajectory``
        the trajectories (n_steps + 1, n_paths, *state_shape).
    """
    task = plan_task(sde, y0, runs, brownian, chunk_paths=chunk_paths, workers=workers, executor=executor,
                     save_trajectory=save_trajectory)
    n_paths = brownian.n_paths
    results = []
    for stepper, factor in zip(task.steppers, task.factors):
        steps = brownian.n_steps // factor
        results.append(np.empty(((steps + 1,) if save_trajectory else ()) + (n_paths,) + sde.state_shape))
    for paths, chunk in run_chunks(task, workers=workers, executor=executor, progress=progress):
        for out, value in zip(results, chunk):
            if save_trajectory:
                out[:, paths.start:paths.stop] = value
            else:
                out[paths.start:paths.stop] = value
    return results


def solve(sde: ManifoldSDE, y0, T: float, h: float, solver: Solver | None = None, *, n_paths: int = 1, seed=0,
          levy_area: str = "mr", n_terms: int | None = None, **options) -> np.ndarray:
    """Solve ``sde`` on [0, T] with step ``h``.

    Parameters
    ----------
    sde : ManifoldSDE
    y0 : array, shape state_shape or (n_paths, *state_shape)
    T, h : float
        Final time and step; T must be a whole multiple of h.
    solver : Solver, optional
        Defaults to ``Solver("SRIW1")`` (gSRK1.5, SRKMK, default q) for one noise and
        ``Solver("SRI2")`` (gSRK1) for several.
    n_paths, seed, levy_area, n_terms
        The Brownian paths, as in :class:`BrownianPaths` (on the grid of step h).
    **options
        ``chunk_paths``, ``workers``, ``executor``, ``progress``, ``save_trajectory`` as in
        :func:`simulate`.

    Returns
    -------
    ndarray
        Final states (n_paths, *state_shape), or the trajectory
        (T/h + 1, n_paths, *state_shape) with ``save_trajectory=True``.
    """
    if not isinstance(sde, ManifoldSDE):
        raise TypeError(f"`sde` must be a srkmk.ManifoldSDE, got {type(sde).__name__}.")
    steps = check.n_steps(T, h)
    if solver is None:
        solver = Solver("SRIW1" if sde.n_noise == 1 else "SRI2")
    if not isinstance(solver, Solver):
        raise TypeError(f"`solver` must be a Solver, got {solver!r}; e.g. Solver('SRIW1').")
    brownian = BrownianPaths(n_paths, sde.n_noise, T, steps, seed, levy_area=levy_area, n_terms=n_terms)
    return simulate(sde, y0, [(solver, steps)], brownian, **options)[0]
