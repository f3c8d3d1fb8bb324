"""Brownian increments shared across step sizes, with Lévy areas for m > 1 noises.

Each path p has its own random streams, so a path's increments depend neither on how
paths are split into chunks nor on how time is split into blocks:

* ``Generator(PCG64(SeedSequence(entropy, spawn_key=(..., p))))`` gives, on every fine step
  of length h, two standard normals per noise, z and ζ (drawn, bit for bit, by the compiled
  port of numpy's seeding, PCG64 and ziggurat in :mod:`srkmk._numpy_random`; by numpy itself
  without numba and for chunks of fewer than :data:`NUMPY_STREAMS_BELOW` paths), and
  (Kloeden & Platen 1992, Sec. 10.4)

      ΔW = √h z,    I_(k,0) = ∫ (W_k(s) − W_k(t_n)) ds = (h/2) (ΔW_k + √h ζ_k / √3);

* for m > 1, ``spawn_key=(..., p, 1)`` seeds the path's xoshiro256++ stream of the normals of
  the Lévy areas A_kl (:mod:`srkmk.levy`; a compiled ziggurat, since each step needs about
  2mn of them). The area method and its number of terms therefore never change ΔW.

Coarser grids are built from the fine one exactly by Chen's relation
(:meth:`Increments.coarsen`), so every grid sees the same path and the same areas.

Shapes are paths first: ΔW and I_(k,0) of a block are ``(paths, steps, m)``, the areas
``(paths, steps, m, m)``.
"""
from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from . import _jit, _numpy_random, _path_kernels
from . import _validation as check
from . import levy


_EMPTY3, _EMPTY4 = np.empty((0, 0, 0)), np.empty((0, 0, 0, 0))

#: Chunks of fewer paths are seeded and drawn by numpy itself: the same numbers as the compiled
#: port, which a solve of a path or two then need not compile; for so few paths numpy's own
#: generators cost little next to the step of their lane.
NUMPY_STREAMS_BELOW = 4


def _given(x: np.ndarray | None, empty: np.ndarray) -> np.ndarray:
    """``x`` as a contiguous array for a kernel, or ``empty`` (the kernel's "not given")."""
    return empty if x is None else np.ascontiguousarray(x)


@dataclass(frozen=True)
class Increments:
    """The Brownian increments of one block of steps for a chunk of paths.

    Attributes
    ----------
    h : float
        The step.
    dW : ndarray, shape (paths, steps, m)
    I10 : ndarray, shape (paths, steps, m), or None
        I_(k,0) = ∫ (W_k(s) − W_k(t_n)) ds, when requested.
    area : ndarray, shape (paths, steps, m, m), or None
        Lévy areas A_kl; None means A = 0 (m = 1, or the commutative approximation).
    """

    h: float
    dW: np.ndarray
    I10: np.ndarray | None = None
    area: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "h", check.positive_float("h", self.h))
        dW = check.real_array("dW", self.dW, ndim=3)
        object.__setattr__(self, "dW", dW)
        if self.I10 is not None:
            I10 = check.real_array("I10", self.I10)
            if I10.shape != dW.shape:
                raise ValueError(f"`I10` must have the shape of `dW`, (paths, steps, m) = {dW.shape}, got {I10.shape}.")
            object.__setattr__(self, "I10", I10)
        if self.area is not None:
            area = check.real_array("area", self.area)
            if area.shape != dW.shape + dW.shape[-1:]:
                raise ValueError(
                    f"`area` must have shape (paths, steps, m, m) = {dW.shape + dW.shape[-1:]}, got {area.shape}."
                )
            object.__setattr__(self, "area", area)

    @classmethod
    def _unchecked(cls, h: float, dW: np.ndarray, I10: np.ndarray | None, area: np.ndarray | None) -> Increments:
        """Increments made by srkmk itself, consistent by construction: no checks in the inner loop."""
        inc = object.__new__(cls)
        for name, value in (("h", h), ("dW", dW), ("I10", I10), ("area", area)):
            object.__setattr__(inc, name, value)
        return inc

    @property
    def steps(self) -> int:
        return self.dW.shape[1]

    def iterated(self) -> np.ndarray:
        """I_(k,l) = ½ (ΔW_k ΔW_l − h δ_kl) + A_kl, shape (paths, steps, m, m)."""
        return levy._iterated_integrals(self.dW, self.area, self.h)

    def coarsen(self, factor: int) -> Increments:
        """The increments on a grid ``factor`` times coarser, exactly (Chen's relation).

        Over r = ``factor`` fine steps j = 0..r−1 of a coarse step, with S_j = Σ_{i<j} ΔW_i,

            ΔW   = Σ_j ΔW_j,
            I_(k,0) = Σ_j I_(k,0),j + h Σ_j (r − 1 − j) ΔW_k,j,
            A_kl = Σ_j A_kl,j + ½ Σ_j (S_j,k ΔW_j,l − S_j,l ΔW_j,k),

        the last from I_(k,l)[s,u] = I_(k,l)[s,t] + I_(k,l)[t,u] + ΔW_k[s,t] ΔW_l[t,u].
        """
        factor = check.positive_int("factor", factor)
        if factor == 1:
            return self
        if self.steps % factor:
            raise ValueError(f"`factor` must divide the {self.steps} steps of the block, got {factor}.")
        P, S, m = self.dW.shape
        coarse = (P, S // factor, m)
        dW = np.empty(coarse)
        I10 = None if self.I10 is None else np.empty(coarse)
        area = None if self.area is None else np.empty(coarse + (m,))
        _path_kernels.chen_coarsen(np.ascontiguousarray(self.dW), _given(self.I10, _EMPTY3), _given(self.area, _EMPTY4),
                              self.h, factor, dW, _given(I10, _EMPTY3), _given(area, _EMPTY4))
        return Increments._unchecked(self.h * factor, dW, I10, area)


class BrownianPaths:
    """An m-dimensional Brownian motion on [0, T], sampled on a fine uniform grid.

    Parameters
    ----------
    n_paths : int
        Number of independent paths.
    n_noise : int
        Dimension m of the Wiener process.
    T : float
        Final time.
    n_steps : int
        Number of fine steps; the fine step is ``h = T / n_steps``.
    seed : int, SeedSequence, Generator or None
        Source of randomness. The same seed gives the same paths.
    levy_area : {"mr", "commutative", "resampled"}
        How the Lévy areas are obtained for m > 1 (ignored for m = 1, where A = 0):
        ``"mr"`` (default) simulates them on the fine grid (Mrongowius–Rößler) and
        aggregates them exactly; ``"commutative"`` sets A = 0; ``"resampled"`` draws fresh
        areas on every grid, which breaks Chen's relation between grids. The last two
        are negative controls for non-commutative noise.
    n_terms : int, optional
        Fourier terms of the area simulation; default :func:`srkmk.levy.mr_terms` of
        (m, h), which keeps the root-mean-square area error below :math:`h^{3/2}`.
    """

    def __init__(self, n_paths: int, n_noise: int, T: float, n_steps: int, seed=0, *,
                 levy_area: str = "mr", n_terms: int | None = None):
        self.n_paths = check.positive_int("n_paths", n_paths)
        self.n_noise = check.positive_int("n_noise", n_noise)
        self.T = check.positive_float("T", T)
        self.n_steps = check.positive_int("n_steps", n_steps)
        self.h = self.T / self.n_steps
        self._root = check.seed_sequence(seed)
        levy.levy_area_method(levy_area)
        if n_terms is not None:
            check.positive_int("n_terms", n_terms)
        if self.n_noise == 1:
            self.levy_area, self.n_terms = None, None
        else:
            self.levy_area = levy_area
            self.n_terms = None if levy_area == "commutative" else levy.n_terms(n_terms, self.n_noise, self.h)

    def describe(self) -> dict:
        """The path's parameters, for the record of a study."""
        return {"n_paths": self.n_paths, "n_noise": self.n_noise, "T": self.T, "n_steps": self.n_steps,
                "levy_area": self.levy_area, "n_terms": self.n_terms}

    def _seed(self, *key: int) -> np.random.SeedSequence:
        root = self._root
        return np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + key)

    @staticmethod
    def _by_numpy(paths: range) -> bool:
        """Whether numpy itself seeds and draws the streams of ``paths`` (see NUMPY_STREAMS_BELOW)."""
        return not _jit.AVAILABLE or len(paths) < NUMPY_STREAMS_BELOW

    def _seed_words(self, paths: range, *key: int) -> np.ndarray:
        """``self._seed(p, *key).generate_state(4, np.uint64)`` for p in ``paths``: (paths, 4)."""
        if self._by_numpy(paths):
            return np.array([self._seed(p, *key).generate_state(4, np.uint64) for p in paths])
        return _numpy_random.child_words(self._root, paths, key)

    def _streams(self, paths: range):
        """The paths' numpy streams ``Generator(PCG64(self._seed(p)))``: the Generators themselves
        (see :meth:`_by_numpy`), or, compiled, their PCG64 states (4, paths)."""
        if self._by_numpy(paths):
            return [np.random.Generator(np.random.PCG64(self._seed(p))) for p in paths]
        return _numpy_random.pcg64_states(self._seed_words(paths), np.empty((4, len(paths)), np.uint64))

    @staticmethod
    def _fill(streams, z: np.ndarray) -> None:
        """z[k] ← the next z[k].size standard normals of stream k, as ``standard_normal(out=z[k])``."""
        if isinstance(streams, list):
            for k, stream in enumerate(streams):
                stream.standard_normal(out=z[k])
            return
        _numpy_random.standard_normals(streams, z.reshape(len(z), -1))  # z is contiguous: a view

    def _area_states(self, paths: range, *key: int) -> np.ndarray:
        """xoshiro256++ states (paths, 4) for the areas, seeded from SeedSequence(…, path, 1, *key)."""
        return self._seed_words(paths, 1, *key)

    def _check_paths(self, paths) -> range:
        if not isinstance(paths, range) or paths.step != 1 or paths.start < 0 or paths.stop > self.n_paths \
                or len(paths) == 0:
            raise ValueError(
                f"`paths` must be a non-empty contiguous range inside range({self.n_paths}), got {paths!r}."
            )
        return paths

    def blocks(self, paths: range, block_steps: int, factors: Sequence[int] = (1,), *,
               I10: bool = False, areas: bool = True) -> Iterator[dict[int, Increments]]:
        """The increments of ``paths`` block by block in time, on several grids (checked at the call).

        Parameters
        ----------
        paths : range
            The path indices of this chunk (a contiguous sub-range of ``range(n_paths)``).
        block_steps : int
            Fine steps per block; must divide ``n_steps`` and be a multiple of every factor.
        factors : sequence of int
            Coarsening ratios of the grids wanted (1 is the fine grid).
        I10 : bool
            Also form I_(k,0).
        areas : bool
            Form the Lévy areas (m > 1 with ``levy_area`` other than "commutative").

        Returns
        -------
        iterator of dict of factor -> Increments
        """
        paths = self._check_paths(paths)
        block_steps = check.positive_int("block_steps", block_steps)
        if isinstance(factors, (str, bytes)) or not isinstance(factors, Sequence) or not factors:
            raise TypeError(f"`factors` must be a non-empty sequence of positive integers, got {factors!r}.")
        factors = [check.positive_int("factors", f) for f in factors]
        if self.n_steps % block_steps or any(block_steps % f for f in factors):
            raise ValueError(
                f"`block_steps` must divide n_steps={self.n_steps} and be a multiple of every one of `factors` "
                f"{sorted(factors)}, got {block_steps}; use powers of two."
            )
        return self._blocks(paths, block_steps, factors, check.flag("I10", I10), check.flag("areas", areas))

    def _blocks(self, paths, block_steps, factors, I10, areas):
        m, h = self.n_noise, self.h
        areas = areas and self.levy_area in ("mr", "resampled")
        streams = self._streams(paths)
        area_states = self._area_states(paths) if areas else None
        resampled = {f: self._area_states(paths, f)
                     for f in factors if f > 1 and areas and self.levy_area == "resampled"}
        sqrt_h = np.sqrt(h)
        z = np.empty((len(paths), block_steps, 2, m))
        for _ in range(self.n_steps // block_steps):
            self._fill(streams, z)
            dW = sqrt_h * z[:, :, 0]
            fine = Increments._unchecked(
                h, dW,
                I10=levy.i10(h, dW, z[:, :, 1]) if I10 else None,
                area=self._areas(dW, h, self.n_terms, area_states) if areas else None,
            )
            grids = self._chen_grids(fine, factors)
            for f, states in resampled.items():
                coarse = grids[f]
                n = levy.mr_terms(m, coarse.h) if self.n_terms is None else self.n_terms
                grids[f] = Increments._unchecked(coarse.h, coarse.dW, coarse.I10,
                                                  self._areas(coarse.dW, coarse.h, n, states))
            yield grids

    @staticmethod
    def _chen_grids(fine: Increments, factors: list[int]) -> dict[int, Increments]:
        """The increments on every grid of ``factors``, each aggregated from the coarsest grid
        already made whose ratio divides it (Chen's relation is exact, so the order of
        aggregation changes only rounding; nesting makes a study of many grids cost about
        one pass over the fine grid)."""
        made = {1: fine}
        for f in sorted(set(factors)):
            base = max(g for g in made if f % g == 0)
            made[f] = made[base].coarsen(f // base)
        return {f: made[f] for f in factors}

    def _areas(self, dW: np.ndarray, h: float, n: int, states: np.ndarray) -> np.ndarray:
        """Mrongowius–Rößler areas of ΔW (paths, steps, m) from one stream per path."""
        out = np.empty(dW.shape + (self.n_noise,))
        with np.errstate(over="ignore"):  # the generator's integer arithmetic wraps by design
            return _path_kernels.mr_areas_streams(states, np.ascontiguousarray(dW), h, n, levy.tail_scale(n), out)

    def increments(self, paths: range | None = None, factor: int = 1) -> Increments:
        """All increments of ``paths`` at once, on the grid ``factor`` times coarser than the fine one.

        Convenient for small problems and checks; large runs should iterate :meth:`blocks`.
        """
        paths = range(self.n_paths) if paths is None else paths
        factor = check.positive_int("factor", factor)
        if self.n_steps % factor:
            raise ValueError(f"`factor` must divide the path's n_steps={self.n_steps}, got {factor}.")
        (grids,) = self.blocks(paths, self.n_steps, (factor,), I10=True)
        return grids[factor]
