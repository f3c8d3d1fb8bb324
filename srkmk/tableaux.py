"""Stochastic Runge–Kutta schemes of Rößler's SRI class, as validated data.

An SRI scheme with s stages for the Itô SDE dX = a(X) dt + b(X) dW reads
(Rößler 2010, SIAM J. Numer. Anal. 48(3), Eq. (3.1), scalar noise):

    H0_i = X + Σ_j A0_ij a(H0_j) h + Σ_j B0_ij b(H1_j) I_(1,0)/h
    H1_i = X + Σ_j A1_ij a(H0_j) h + Σ_j B1_ij b(H1_j) √h
    X'   = X + Σ_i α_i a(H0_i) h
             + Σ_i (β1_i ΔW + β2_i I_(1,1)/√h + β3_i I_(1,0)/h + β4_i I_(1,1,1)/h) b(H1_i)

The coefficients below use Rößler's symbols. They were checked against
StochasticDiffEq.jl (``constructSRIW1``) and are verified by the order
conditions in ``tests/test_tableaux.py``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction as Fr

import numpy as np


def _matrix(s: int, entries: dict[tuple[int, int], Fr]) -> np.ndarray:
    """Strictly lower-triangular s x s matrix from 1-based ``{(i, j): value}``."""
    out = np.zeros((s, s))
    for (i, j), value in entries.items():
        out[i - 1, j - 1] = float(value)
    return out


def _row_entries(A: np.ndarray, B: np.ndarray, i: int) -> tuple:
    return tuple((j, float(A[i, j]), float(B[i, j])) for j in range(i) if A[i, j] or B[i, j])


@dataclass(frozen=True)
class SRITableau:
    """The coefficients of an explicit SRI scheme (Rößler 2010).

    Attributes
    ----------
    name : str
        Short name used by :func:`get_scheme`.
    strong_order : float
        Strong order of convergence for the noise class in ``noise``.
    noise : str
        ``"general"`` (any number m of noises) or ``"scalar"`` (m = 1 only).
    random_variables : tuple of str
        The random variables the step needs, among ``"dW"``, ``"I10"``.
    needs_a, needs_b : tuple of bool, length s
        Whether a(H0_i), b(H1_i) enter the step at all (derived).
    h0_is_x, h1_is_x : tuple of bool, length s
        Whether stage H0_i, H1_i equals X, so a(X), b(X) can be reused (derived).
    h0_entries, h1_entries : tuple, length s
        Per row i, ``(j, A_ij, B_ij)`` for the nonzero entries of (A0, B0), (A1, B1) as
        Python floats (derived; indexing numpy arrays costs more per step than the arithmetic).
    beta_terms : tuple of (k, ndarray (s, 1, 1))
        β_1 and the nonzero β_2..β_4 (k = 0..3), shaped to weight (stages, paths, m) (derived).
    has_noise : tuple of bool, length s
        Whether some β_k[i] ≠ 0 (derived).
    citation : str
    A0, A1, B0, B1 : ndarray, shape (s, s)
        Strictly lower-triangular stage matrices.
    alpha, beta1, beta2, beta3, beta4 : ndarray, shape (s,)
        Weights of the update.
    """

    name: str
    strong_order: float
    noise: str
    citation: str
    A0: np.ndarray
    A1: np.ndarray
    B0: np.ndarray
    B1: np.ndarray
    alpha: np.ndarray
    beta1: np.ndarray
    beta2: np.ndarray
    beta3: np.ndarray
    beta4: np.ndarray
    random_variables: tuple[str, ...] = field(init=False)
    needs_a: tuple[bool, ...] = field(init=False, repr=False)
    needs_b: tuple[bool, ...] = field(init=False, repr=False)
    h0_is_x: tuple[bool, ...] = field(init=False, repr=False)
    h1_is_x: tuple[bool, ...] = field(init=False, repr=False)
    h0_entries: tuple = field(init=False, repr=False)
    h1_entries: tuple = field(init=False, repr=False)
    beta_terms: tuple = field(init=False, repr=False)
    has_noise: tuple[bool, ...] = field(init=False, repr=False)

    def __post_init__(self):
        s = len(self.alpha)
        for key in ("A0", "A1", "B0", "B1"):
            mat = getattr(self, key)
            assert mat.shape == (s, s) and not np.triu(mat).any(), f"{key} must be strictly lower triangular"
        for key in ("beta1", "beta2", "beta3", "beta4"):
            assert getattr(self, key).shape == (s,), f"{key} must have {s} entries"
        assert self.noise in ("general", "scalar")
        if self.noise == "general":
            # Only the Euler–Maruyama structure extends to m noises without iterated integrals.
            assert not (self.B0.any() or self.B1.any() or self.beta2.any() or self.beta3.any() or self.beta4.any())
        needs_i10 = self.B0.any() or self.beta3.any() or self.beta4.any()
        object.__setattr__(self, "random_variables", ("dW", "I10") if needs_i10 else ("dW",))
        # The evaluation plan of the generic step: skip unused stages, reuse stages equal to X.
        betas = np.stack([self.beta1, self.beta2, self.beta3, self.beta4])
        derived = {
            "needs_a": (self.alpha != 0) | self.A0.any(axis=0) | self.A1.any(axis=0),
            "needs_b": betas.any(axis=0) | self.B0.any(axis=0) | self.B1.any(axis=0),
            "h0_is_x": ~(self.A0.any(axis=1) | self.B0.any(axis=1)),
            "h1_is_x": ~(self.A1.any(axis=1) | self.B1.any(axis=1)),
        }
        for key, value in derived.items():
            object.__setattr__(self, key, tuple(bool(v) for v in value))
        object.__setattr__(self, "h0_entries", tuple(_row_entries(self.A0, self.B0, i) for i in range(s)))
        object.__setattr__(self, "h1_entries", tuple(_row_entries(self.A1, self.B1, i) for i in range(s)))
        object.__setattr__(self, "beta_terms", tuple(
            (k, beta[:, None, None]) for k, beta in enumerate(betas) if k == 0 or beta.any()))
        object.__setattr__(self, "has_noise", tuple(bool(v) for v in betas.any(axis=0)))

    @property
    def stages(self) -> int:
        return len(self.alpha)

    def check_noise(self, n_noise: int) -> None:
        """Raise a ValueError if the scheme cannot handle ``n_noise`` Wiener processes."""
        if self.noise == "scalar" and n_noise != 1:
            raise ValueError(
                f"scheme {self.name!r} supports scalar noise only (m = 1), got m = {n_noise}; "
                "use 'EM' for m > 1 noises."
            )


def _vector(*values) -> np.ndarray:
    return np.array([float(Fr(v)) for v in values])


EM = SRITableau(
    name="EM",
    strong_order=0.5,
    noise="general",
    citation="Euler–Maruyama; Kloeden & Platen (1992), Sec. 10.2.",
    A0=_matrix(1, {}), A1=_matrix(1, {}), B0=_matrix(1, {}), B1=_matrix(1, {}),
    alpha=_vector(1), beta1=_vector(1),
    beta2=_vector(0), beta3=_vector(0), beta4=_vector(0),
)

SRI2 = SRITableau(
    name="SRI2",
    strong_order=1.0,
    noise="scalar",
    citation="Rößler (2010), SIAM J. Numer. Anal. 48(3), 922–952: the strong order 1.0 SRI scheme SRI2.",
    A0=_matrix(3, {(2, 1): Fr(1)}),
    A1=_matrix(3, {(2, 1): Fr(1), (3, 1): Fr(1)}),
    B0=_matrix(3, {}),
    B1=_matrix(3, {(2, 1): Fr(1), (3, 1): Fr(-1)}),
    alpha=_vector("1/2", "1/2", 0),
    beta1=_vector(1, 0, 0),
    beta2=_vector(0, "1/2", "-1/2"),
    beta3=_vector(0, 0, 0),
    beta4=_vector(0, 0, 0),
)

SRIW1 = SRITableau(
    name="SRIW1",
    strong_order=1.5,
    noise="scalar",
    citation="Rößler (2010), SIAM J. Numer. Anal. 48(3), 922–952: the strong order 1.5 scheme "
    "SRI1W1; coefficients as in StochasticDiffEq.jl constructSRIW1.",
    A0=_matrix(4, {(2, 1): Fr(3, 4)}),
    A1=_matrix(4, {(2, 1): Fr(1, 4), (3, 1): Fr(1), (4, 3): Fr(1, 4)}),
    B0=_matrix(4, {(2, 1): Fr(3, 2)}),
    B1=_matrix(4, {(2, 1): Fr(1, 2), (3, 1): Fr(-1), (4, 1): Fr(-5), (4, 2): Fr(3), (4, 3): Fr(1, 2)}),
    alpha=_vector("1/3", "2/3", 0, 0),
    beta1=_vector(-1, "4/3", "2/3", 0),
    beta2=_vector(-1, "4/3", "-1/3", 0),
    beta3=_vector(2, "-4/3", "-2/3", 0),
    beta4=_vector(-2, "5/3", "-2/3", 1),
)

SCHEMES = {tab.name: tab for tab in (EM, SRI2, SRIW1)}


def get_scheme(scheme) -> SRITableau:
    """Return the tableau for a scheme name (``"EM"``, ``"SRI2"``, ``"SRIW1"``) or pass one through."""
    if isinstance(scheme, SRITableau):
        return scheme
    if scheme not in SCHEMES:
        raise ValueError(f"`scheme` must be one of {sorted(SCHEMES)} or an SRITableau, got {scheme!r}.")
    return SCHEMES[scheme]
