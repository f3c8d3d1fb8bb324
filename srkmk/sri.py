"""The SRI step of Rößler (2010) on Rⁿ, vectorised over paths, and its plan.

:func:`sri_step` is one step of an SRI scheme for dX = a(X) dt + Σ_k b^k(X) dW_k, with the
tableau read as data (:mod:`srkmk.tableaux`); :class:`TableauPlan` is what the step derives
from a tableau once per solve. SRKMK (Algorithm 3.1) runs this step in the Lie algebra
(:mod:`srkmk.solver`); the compiled lane kernels of :mod:`srkmk._lanes` do the same arithmetic.

Shapes: ``x`` (paths, D), drift (paths, D), diffusion (paths, D, m), ``dW`` (paths, m).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from .tableaux import SRITableau, get_scheme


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
        # as nested lists: a solve plans its tableau once, and a tiny numpy reduction costs more than a list's
        A0, A1, B0, B1 = (getattr(t, key).tolist() for key in ("A0", "A1", "B0", "B1"))
        betas = np.stack([t.beta1, t.beta2, t.beta3, t.beta4])

        def used_column(j, *matrices):
            return any(M[i][j] for M in matrices for i in range(s))

        def x_row(i, A, B):  # the stage is X itself: row i of (A, B) is zero
            return not any(A[i]) and not any(B[i])

        def entries(A, B, i):
            return tuple((j, A[i][j], B[i][j]) for j in range(i) if A[i][j] or B[i][j])

        weights = betas.tolist()
        return cls(
            tableau=t,
            needs_a=tuple(bool(t.alpha[j]) or used_column(j, A0, A1) for j in range(s)),
            needs_b=tuple(any(w[j] for w in weights) or used_column(j, B0, B1) for j in range(s)),
            h0_is_x=tuple(x_row(i, A0, B0) for i in range(s)),
            h1_is_x=tuple(x_row(i, A1, B1) for i in range(s)),
            h0_entries=tuple(entries(A0, B0, i) for i in range(s)),
            h1_entries=tuple(entries(A1, B1, i) for i in range(s)),
            scalar_weights=tuple((k, beta[:, None, None]) for k, beta in enumerate(betas) if k == 0 or any(weights[k])),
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
