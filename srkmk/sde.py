"""Itô SDEs on manifolds, paper Eq. (1), and their Lie-algebra form (the book's theory chapter).

Given an action λ and maps f_0, …, f_m : M → g, the SDE is

    dy = [F_0(y) + ½ Σ_i F_i'(y) F_i(y)] dt + Σ_i F_i(y) dW^i,    F_i(y) = λ_*(f_i(y))(y).

About a base point y_0, with Λ_0(Ω) = λ(Ω, y_0) and g_i(Ω) = dexp⁻¹_Ω(f_i(Λ_0(Ω))),
y(t) = Λ_0(Ω(t)) where

    dΩ = [g_0(Ω) + ½ Σ_i Dg_i(Ω)[g_i(Ω)]] dt + Σ_i g_i(Ω) dW^i,    Ω(0) = 0.

The ½ Σ Dg_i[g_i] term is the Itô correction missing from the paper's Eq. (5); without
it SRKMK converges to a different process (the book's theory chapter).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import _validation as check
from .actions import Action
from .lie import dexpinv_operator
from .manifolds import Manifold
from .maps import AffineMaps, RowMaps

_FD_SCALE = np.finfo(float).eps ** (1.0 / 3.0)


def directional_derivative(fun: Callable, y: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Central-difference approximation of Dfun(y)[v], batched over paths.

    Uses the step ε = eps^(1/3) (1 + |y|) / |v| per path, which balances the O(ε²)
    truncation error against the O(eps/ε) rounding error: the error relative to
    ‖Df(y)‖ |v| is about eps^(2/3) ≈ 4e-11 for smooth ``fun`` with derivatives of
    moderate size (measured ≤ 5e-10 in ``tests/test_sde.py``).

    Parameters
    ----------
    fun : callable ``(paths, *shape) -> (paths, *out_shape)``
    y, v : ndarray, shape (paths, *shape)
    """
    check.function("fun", fun, "(paths, *shape) -> (paths, *out_shape)")
    y = check.real_array("y", y)
    v = check.real_array("v", v)
    if y.ndim < 1 or v.shape != y.shape:
        raise ValueError(f"`v` must have the shape of `y`, (paths, *shape) = {y.shape}, got {v.shape}.")
    return _central_difference(fun, y, v)


def _central_difference(fun: Callable, y: np.ndarray, v: np.ndarray) -> np.ndarray:
    axes = tuple(range(1, y.ndim))
    y_norm = np.sqrt(np.sum(y * y, axis=axes))
    v_norm = np.sqrt(np.sum(v * v, axis=axes))
    eps = _FD_SCALE * (1.0 + y_norm) / np.where(v_norm > 0, v_norm, 1.0)
    step = eps.reshape((-1,) + (1,) * (y.ndim - 1)) * v
    diff = fun(y + step) - fun(y - step)
    return diff / (2.0 * eps.reshape((-1,) + (1,) * (diff.ndim - 1)))


def _stack_last(columns: list[np.ndarray]) -> np.ndarray:
    """Stack m arrays (paths, d) on a new last axis: (paths, d, m); a view when m = 1."""
    if len(columns) == 1:
        return columns[0][..., None]
    return np.stack(columns, axis=-1)


def _check_output(name: str, value, expected: tuple[int, ...], what: str) -> None:
    shape = np.shape(value)
    if shape != expected:
        raise ValueError(
            f"`{name}` returned shape {shape} for {expected[0]} state(s); it must return {what} of shape "
            f"{expected}, one row per path. Check that it keeps the leading paths axis."
        )
    if not np.all(np.isfinite(value)):
        raise ValueError(f"`{name}` returned NaN or inf at the initial state; check the map and y0.")


@dataclass(frozen=True, eq=False, repr=False)
class ManifoldSDE:
    """An SDE (1) on a manifold, defined by an action and maps f_i : M → g.

    The maps generate the fields F_i(y) = λ_*(f_i(y))(y), and ``f0`` generates the *Stratonovich*
    drift: srkmk solves dy = F_0 dt + Σ F_k ∘ dW_k, the Itô SDE
    dy = [F_0 + ½ Σ F_k′F_k] dt + Σ F_k dW_k, adding the correction ½ Σ F_k′F_k itself
    (:meth:`ambient_drift` returns the Itô drift). For a model given in Itô form with drift b,
    choose f0 so that F_0 = b − ½ Σ F_k′F_k (chapter 1 of the book shows how).

    Parameters
    ----------
    action : Action
    f0 : callable ``(paths, *state_shape) -> (paths, d)``
        Drift generator: F_0(y) = λ_*(f0(y))(y) is the Stratonovich drift.
    f : tuple of callables, same signature
        Diffusion generators f_1, …, f_m.
    f_jvp : tuple of callables ``(y, dy) -> (paths, d)`` or None
        Df_i(y)[dy] for i = 1..m. When None, :func:`directional_derivative` is used.
    compiled : AffineMaps or RowMaps, optional
        The same maps in a form the compiled integrator reads (:mod:`srkmk.maps`); use
        :meth:`affine` or :meth:`from_rows` to build an SDE with it.
    manifold : Manifold, optional
        The manifold the states lie on, e.g. :func:`srkmk.unit_sphere` for the rotation of R³.
        Given, :func:`srkmk.simulate` and :func:`srkmk.solve` refuse an initial value off it
        (:meth:`check_state`); None (the default) integrates on the orbit of whatever y0 is given.
    """

    action: Action
    f0: Callable
    f: tuple[Callable, ...]
    f_jvp: tuple[Callable, ...] | None = None
    compiled: AffineMaps | RowMaps | None = None
    manifold: Manifold | None = None

    def __repr__(self) -> str:
        maps = {AffineMaps: "affine maps", RowMaps: "compiled row maps"}.get(type(self.compiled), "numpy maps")
        return f"ManifoldSDE({self.action.name}, m = {self.n_noise}, {maps})"

    def __post_init__(self):
        if not isinstance(self.action, Action):
            raise TypeError(
                f"`action` must be an srkmk Action, got {type(self.action).__name__}; "
                "e.g. srkmk.se3_dual() or srkmk.Action(name, algebra, state_shape, act, generator)."
            )
        if not callable(self.f0):
            raise TypeError(f"`f0` must be a callable M -> g, got {self.f0!r}.")
        if (callable(self.f) or not isinstance(self.f, Sequence) or len(self.f) == 0
                or not all(callable(fi) for fi in self.f)):
            raise TypeError(
                f"`f` must be a non-empty sequence of callables f_1..f_m, got {type(self.f).__name__}; "
                "for one noise pass f=(f1,)."
            )
        object.__setattr__(self, "f", tuple(self.f))
        if self.f_jvp is not None:
            if (not isinstance(self.f_jvp, Sequence) or len(self.f_jvp) != len(self.f)
                    or not all(callable(j) for j in self.f_jvp)):
                raise TypeError(
                    f"`f_jvp` must hold one Jacobian-vector product per diffusion map ({len(self.f)}), "
                    f"got {type(self.f_jvp).__name__}; pass None to use finite differences."
                )
            object.__setattr__(self, "f_jvp", tuple(self.f_jvp))
        if self.manifold is not None:
            if not isinstance(self.manifold, Manifold):
                raise TypeError(f"`manifold` must be a srkmk Manifold or None, got {type(self.manifold).__name__}; "
                                "e.g. srkmk.unit_sphere().")
            if self.manifold.state_shape not in (None, self.state_shape):
                raise ValueError(f"`manifold` {self.manifold.name} holds states of shape {self.manifold.state_shape}, "
                                 f"but {self.action.name} acts on states of shape {self.state_shape}.")
        if self.compiled is not None:
            if not isinstance(self.compiled, (AffineMaps, RowMaps)):
                raise TypeError(f"`compiled` must be AffineMaps, RowMaps or None, got {type(self.compiled).__name__}.")
            size = int(np.prod(self.state_shape))
            c = self.compiled
            if c.n_noise != self.n_noise or c.dim != self.action.algebra.dim or \
                    (isinstance(c, AffineMaps) and c.size != size):
                raise ValueError(
                    f"`compiled` maps must have m = {self.n_noise} noises, algebra dimension "
                    f"{self.action.algebra.dim} and state size {size}, got m = {c.n_noise}, d = {c.dim}."
                )

    @classmethod
    def affine(cls, action: Action, L, c=None, *, manifold: Manifold | None = None) -> ManifoldSDE:
        """The SDE with affine maps f_k(y) = L_k y + c_k (see :class:`srkmk.AffineMaps`).

        Parameters
        ----------
        action : Action
        L : array, shape (m + 1, d, D)
            Index 0 is the drift generator f_0; D is the flattened state size.
        c : array, shape (m + 1, d), optional
        manifold : Manifold, optional
            As in :class:`ManifoldSDE`.
        """
        check.instance("action", action, Action, "srkmk.se3_dual()")
        maps = AffineMaps(L, c)
        size = int(np.prod(action.state_shape))
        if maps.dim != action.algebra.dim or maps.size != size:
            raise ValueError(
                f"`L` must have shape (m + 1, d, D) = (m + 1, {action.algebra.dim}, {size}) for {action.name}, "
                f"got {maps.L.shape}; d is the algebra dimension and D the flattened state size."
            )
        m = maps.n_noise
        return cls(action, maps.evaluate(0), tuple(maps.evaluate(k) for k in range(1, m + 1)),
                   tuple(maps.jvp(k) for k in range(1, m + 1)), compiled=maps, manifold=manifold)

    @classmethod
    def from_rows(cls, action: Action, evaluate: Callable, jvp: Callable, params, n_noise: int, *,
                  manifold: Manifold | None = None) -> ManifoldSDE:
        """The SDE with user maps written as row functions (see :class:`srkmk.RowMaps`).

        ``evaluate(k, y, params, out)`` writes f_k(y) and ``jvp(k, y, dy, params, out)``
        writes Df_k(y)[dy] for one flattened state; srkmk compiles both with numba. ``manifold``
        is as in :class:`ManifoldSDE`.
        """
        check.instance("action", action, Action, "srkmk.se3_dual()")
        maps = RowMaps(evaluate, jvp, params, n_noise, action.algebra.dim)
        return cls(action, maps.evaluate_batch(0), tuple(maps.evaluate_batch(k) for k in range(1, n_noise + 1)),
                   tuple(maps.jvp_batch(k) for k in range(1, n_noise + 1)), compiled=maps, manifold=manifold)

    @property
    def n_noise(self) -> int:
        return len(self.f)

    @property
    def state_shape(self) -> tuple[int, ...]:
        return self.action.state_shape

    def _jvp(self, i: int, y: np.ndarray, dy: np.ndarray) -> np.ndarray:
        """Df_{i+1}(y)[dy]."""
        if self.f_jvp is not None:
            return self.f_jvp[i](y, dy)
        return _central_difference(self.f[i], y, dy)

    def check_state(self, argument: str, y: np.ndarray) -> None:
        """Raise ValueError naming ``argument`` if a state of ``y`` (one state, or (paths,
        *state_shape)) is off the declared :attr:`manifold`; nothing when none is declared."""
        if self.manifold is not None:
            self.manifold.check(argument, np.asarray(y, dtype=float).reshape((-1,) + self.state_shape))

    def check_maps(self, y: np.ndarray) -> None:
        """Evaluate every map once at the states ``y`` (paths, *state_shape) and check its output.

        Raises ValueError naming the map that returns the wrong shape or a non-finite value,
        so that a mistake in a user map is reported at the call, not deep inside a step. A
        user-defined action (one without a compiled implementation) is checked too.
        """
        paths, d = y.shape[0], self.action.algebra.dim
        algebra_shape, algebra = (paths, d), f"an element of {self.action.algebra.name}"
        _check_output("f0", self.f0(y), algebra_shape, algebra)
        for i, fi in enumerate(self.f):
            value = fi(y)
            _check_output(f"f[{i}]", value, algebra_shape, algebra)
            if self.f_jvp is not None:
                _check_output(f"f_jvp[{i}]", self.f_jvp[i](y, y), algebra_shape, algebra)
            if self.action.kernel is None:
                _check_output("action.generator", self.action.generator(value, y), y.shape, "a tangent vector")
        if self.action.kernel is None:
            _check_output("action.act", self.action.act(np.zeros(algebra_shape), y), y.shape, "a state")

    # --- Ambient coefficients of Eq. (1) -------------------------------------------------

    def vector_field(self, fi: Callable, y: np.ndarray) -> np.ndarray:
        """F_i(y) = λ_*(f_i(y))(y), shape (paths, *state_shape)."""
        return self.action.generator(fi(y), y)

    def ambient_drift(self, y: np.ndarray) -> np.ndarray:
        """F_0(y) + ½ Σ_i F_i'(y) F_i(y), shape (paths, *state_shape).

        F_i'(y)[v] = λ_*(Df_i(y)[v])(y) + D_y[λ_*(w)(y)][v] with w = f_i(y) held fixed.
        """
        gen, gen_jvp = self.action.generator, self.action.generator_jvp
        drift = self.vector_field(self.f0, y)
        for i, fi in enumerate(self.f):
            w = fi(y)
            Fi = gen(w, y)
            if gen_jvp is None:
                dgen = _central_difference(lambda z, w=w: gen(w, z), y, Fi)
            else:
                dgen = gen_jvp(w, y, Fi)
            drift = drift + 0.5 * (gen(self._jvp(i, y, Fi), y) + dgen)
        return drift

    def ambient_column(self, k: int, y: np.ndarray) -> np.ndarray:
        """F_{k+1}(y), the k-th diffusion column, shape (paths, *state_shape)."""
        return self.vector_field(self.f[k], y)

    def ambient_diffusion(self, y: np.ndarray) -> np.ndarray:
        """[F_1(y), …, F_m(y)] stacked on a last axis, shape (paths, *state_shape, m)."""
        return np.stack([self.vector_field(fi, y) for fi in self.f], axis=-1)

    def lie_algebra_sde(self, q: int | None, ito_correction: bool = True) -> LieAlgebraSDE:
        """The Ω-SDE about any base point, with dexp⁻¹ truncated at ``q`` (None: closed form).

        ``ito_correction=False`` gives the paper-literal Eq. (5), which omits ½ Σ Dg_i[g_i].
        """
        return LieAlgebraSDE(self, q, ito_correction)


class LieAlgebraSDE:
    """Coefficients of the Ω-SDE about a base point y_0, batched over paths.

    Built once per solve: the dexp⁻¹ operator is validated here, and every method takes
    the base points ``y0`` (paths, *state_shape) of the current step as an argument.
    ``drift`` is (paths, d), ``diffusion`` (paths, d, m), ``column`` (paths, d).
    """

    def __init__(self, sde: ManifoldSDE, q: int | None, ito_correction: bool = True):
        if not isinstance(ito_correction, bool):
            raise TypeError(f"`ito_correction` must be True or False, got {ito_correction!r}.")
        self.sde, self.ito_correction = sde, ito_correction
        self.dexpinv = dexpinv_operator(sde.action.algebra, q)

    def drift(self, omega: np.ndarray, y0: np.ndarray) -> np.ndarray:
        """g_0(Ω) + ½ Σ_i Dg_i(Ω)[g_i(Ω)] (without the sum if ``ito_correction`` is off).

        With y = Λ_0(Ω) and dy_i = λ_*(dexp_Ω g_i)(y),

            Dg_i(Ω)[g_i] = ∂_Ω dexp⁻¹[g_i](f_i(y)) + dexp⁻¹_Ω(Df_i(y)[dy_i]),

        and since dexp⁻¹_Ω is linear, the drift is evaluated with one dexp⁻¹ for g_0 and
        the Df_i terms together: dexp⁻¹_Ω(f_0(y) + ½ Σ Df_i(y)[dy_i]) + ½ Σ ∂_Ω dexp⁻¹[g_i](f_i(y)).
        """
        act, sde, dexpinv = self.sde.action, self.sde, self.dexpinv
        y = act.act(omega, y0)
        h = sde.f0(y)
        if not self.ito_correction:
            return dexpinv(omega, h)
        derivatives = []
        for i, fi in enumerate(sde.f):
            fy = fi(y)
            g = dexpinv(omega, fy)
            dy = act.generator(dexpinv.dexp(omega, g), y)
            h = h + 0.5 * sde._jvp(i, y, dy)
            derivatives.append(dexpinv.derivative(omega, g, fy))
        return dexpinv(omega, h) + 0.5 * sum(derivatives[1:], derivatives[0])

    def column(self, k: int, omega: np.ndarray, y0: np.ndarray) -> np.ndarray:
        """g_{k+1}(Ω) = dexp⁻¹_Ω(f_{k+1}(Λ_0(Ω)))."""
        return self.dexpinv(omega, self.sde.f[k](self.sde.action.act(omega, y0)))

    def diffusion(self, omega: np.ndarray, y0: np.ndarray) -> np.ndarray:
        """[g_1(Ω), …, g_m(Ω)] stacked on a last axis."""
        y = self.sde.action.act(omega, y0)
        return _stack_last([self.dexpinv(omega, fi(y)) for fi in self.sde.f])

    def at_zero(self, y0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Drift and diffusion at Ω = 0, where Λ_0 = id, dexp⁻¹_0 = id and dexp_0 = id.

        There Dg_i(0)[g_i] = −½[f_i, f_i] + Df_i(y_0)[F_i(y_0)] = Df_i(y_0)[F_i(y_0)], so the
        drift is f_0(y_0) + ½ Σ Df_i(y_0)[F_i(y_0)], for every q.
        """
        sde = self.sde
        fys = [fi(y0) for fi in sde.f]
        drift = sde.f0(y0)
        if self.ito_correction:
            for i, fy in enumerate(fys):
                drift = drift + 0.5 * sde._jvp(i, y0, sde.action.generator(fy, y0))
        return drift, _stack_last(fys)
