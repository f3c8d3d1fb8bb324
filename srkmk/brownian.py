"""Brownian increments shared across step sizes.

Each path p has its own random stream, ``SeedSequence(entropy, spawn_key=(..., p))``,
so a path's increments do not depend on how paths are split into chunks or how time
is split into blocks. On every fine step of length h we draw two standard normals
per noise, z and ζ, and set (Kloeden & Platen 1992, Sec. 10.4)

    ΔW = √h z,    I_(1,0) = ∫ (W_s − W_{t_n}) ds = (h/2) (ΔW + √h ζ / √3),

so Var ΔW = h, Var I_(1,0) = h³/3, Cov(ΔW, I_(1,0)) = h²/2. Coarser grids are
obtained exactly by Chen's relation (:func:`coarsen`).

Shapes are time first: increments of a block are ``(steps, paths, m)``.
"""
from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from . import _validation as check


def _seed_sequence(seed) -> np.random.SeedSequence:
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(int(seed.integers(2**63)))
    if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0):
        return np.random.SeedSequence(seed)
    raise ValueError(
        f"`seed` must be a non-negative int, a numpy SeedSequence or Generator, or None, got {seed!r}."
    )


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
    """

    def __init__(self, n_paths: int, n_noise: int, T: float, n_steps: int, seed=0):
        self.n_paths = check.positive_int("n_paths", n_paths)
        self.n_noise = check.positive_int("n_noise", n_noise)
        self.T = check.positive_float("T", T)
        self.n_steps = check.positive_int("n_steps", n_steps)
        self.h = self.T / self.n_steps
        self._root = _seed_sequence(seed)

    def _stream(self, path: int) -> np.random.Generator:
        root = self._root
        return np.random.Generator(
            np.random.PCG64(np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (path,)))
        )

    def blocks(self, paths: range, block_steps: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Yield the fine increments of ``paths`` block by block in time.

        Parameters
        ----------
        paths : range
            The path indices of this chunk (a sub-range of ``range(n_paths)``).
        block_steps : int
            Fine steps per block; must divide ``n_steps``.

        Yields
        ------
        dW, I10 : ndarray, shape (block_steps, len(paths), m)
        """
        block_steps = check.positive_int("block_steps", block_steps)
        if self.n_steps % block_steps:
            raise ValueError(
                f"`block_steps` must divide n_steps={self.n_steps}, got {block_steps}; use a power of two."
            )
        if not isinstance(paths, range) or paths.step != 1 or paths.start < 0 or paths.stop > self.n_paths:
            raise ValueError(f"`paths` must be a contiguous range inside range({self.n_paths}), got {paths!r}.")
        streams = [self._stream(p) for p in paths]
        sqrt_h = np.sqrt(self.h)
        z = np.empty((block_steps, len(paths), 2, self.n_noise))
        for _ in range(self.n_steps // block_steps):
            # Sampling is the one place that loops over paths: one call per path and block.
            for k, stream in enumerate(streams):
                z[:, k] = stream.standard_normal((block_steps, 2, self.n_noise))
            dW = sqrt_h * z[:, :, 0]
            yield dW, 0.5 * self.h * (dW + sqrt_h * z[:, :, 1] / np.sqrt(3.0))

    def increments(self, paths: range | None = None) -> tuple[np.ndarray, np.ndarray]:
        """All fine increments of ``paths`` at once, shape ``(n_steps, len(paths), m)`` each.

        Convenient for small problems; large studies should iterate :meth:`blocks`.
        """
        paths = range(self.n_paths) if paths is None else paths
        ((dW, I10),) = self.blocks(paths, self.n_steps)
        return dW, I10


def coarsen(dW: np.ndarray, I10: np.ndarray, h: float, factor: int) -> tuple[np.ndarray, np.ndarray]:
    """Aggregate fine increments to a grid ``factor`` times coarser, exactly.

    Over r = ``factor`` consecutive fine steps of length h (Chen's relation, applied r − 1 times):

        ΔW = Σ_k ΔW_k,    I_(1,0) = Σ_k I_(1,0),k + h Σ_k (r − 1 − k) ΔW_k.

    Parameters
    ----------
    dW, I10 : ndarray, shape (n, ...)
        Fine increments, time first; n must be a multiple of ``factor``.
    h : float
        The fine step.
    factor : int
        Coarsening ratio r >= 1.

    Returns
    -------
    dW, I10 : ndarray, shape (n // factor, ...)
    """
    factor = check.positive_int("factor", factor)
    if factor == 1:
        return dW, I10
    n = dW.shape[0]
    if n % factor:
        raise ValueError(f"`factor` must divide the number of fine steps {n}, got {factor}.")
    shape = (n // factor, factor) + dW.shape[1:]
    fine_dW = dW.reshape(shape)
    lag = h * np.arange(factor - 1, -1, -1, dtype=float).reshape((1, factor) + (1,) * (dW.ndim - 1))
    return fine_dW.sum(axis=1), I10.reshape(shape).sum(axis=1) + (lag * fine_dW).sum(axis=1)
