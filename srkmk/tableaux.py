"""Stochastic Runge–Kutta schemes of Rößler's SRI class, as validated data.

An SRI scheme with s stages for the Itô SDE dX = a(X) dt + Σ_k b^k(X) dW_k comes in two
forms (Rößler 2010, SIAM J. Numer. Anal. 48(3), 922–952):

* **scalar noise** (m = 1), with I_(1,1) = (ΔW² − h)/2 and I_(1,1,1) = (ΔW³ − 3hΔW)/6::

      H0_i = X + Σ_j A0_ij a(H0_j) h + Σ_j B0_ij b(H1_j) I_(1,0)/h
      H1_i = X + Σ_j A1_ij a(H0_j) h + Σ_j B1_ij b(H1_j) √h
      X'   = X + Σ_i α_i a(H0_i) h
               + Σ_i (β1_i ΔW + β2_i I_(1,1)/√h + β3_i I_(1,0)/h + β4_i I_(1,1,1)/h) b(H1_i)

* **general noise** (any m), with the double integrals I_(l,k) (Lévy areas included)::

      H0_i     = X + Σ_j A0_ij a(H0_j) h
      H^(k)_i  = X + Σ_j A1_ij a(H0_j) h + Σ_j Σ_l B1_ij b^l(H^(l)_j) I_(l,k)/√h
      X'       = X + Σ_i α_i a(H0_i) h + Σ_i Σ_k (β1_i ΔW_k + β2_i √h) b^k(H^(k)_i)

  The roles of √h and I/√h swap between the two forms. The general form has no B0, β3, β4:
  those would need I_(k,0) and I_(k,k,k) for m > 1, which srkmk does not simulate. Its
  strong order 1 conditions, from the Itô–Taylor expansion of b^k(H^(k)_i), are
  αᵀe = 1, β1ᵀe = 1, β2ᵀe = 0, β1ᵀB1e = 0, β2ᵀB1e = 1, β2ᵀA1e = 0, β2ᵀ(B1e)² = 0 and
  β2ᵀB1(B1e) = 0 (tested in ``tests/test_tableaux.py``).

The coefficients below use Rößler's symbols. They were checked against StochasticDiffEq.jl
(``constructSRIW1``) and are verified by the order conditions in ``tests/test_tableaux.py``.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as Fr

import numpy as np

from . import _validation as check


def _matrix(s: int, entries: dict[tuple[int, int], Fr]) -> np.ndarray:
    """Strictly lower-triangular s x s matrix from 1-based ``{(i, j): value}``."""
    out = np.zeros((s, s))
    for (i, j), value in entries.items():
        out[i - 1, j - 1] = float(value)
    return out


_COEFFICIENTS = ("A0", "A1", "B0", "B1", "alpha", "beta1", "beta2", "beta3", "beta4")


@dataclass(frozen=True, repr=False)
class SRITableau:
    """The coefficients of an explicit SRI scheme (Rößler 2010).

    Parameters
    ----------
    name : str
        Short name used by :func:`get_scheme`.
    strong_order : float
        Strong order of convergence for the noise class in ``noise``.
    weak_order : float
        Weak order of convergence for smooth functionals, as claimed by the source.
    noise : str
        ``"general"`` (any number m of noises, in the general form for m > 1) or
        ``"scalar"`` (m = 1 only).
    citation : str
    A0, A1, B0, B1 : ndarray, shape (s, s)
        Strictly lower-triangular stage matrices.
    alpha, beta1, beta2, beta3, beta4 : ndarray, shape (s,)
        Weights of the update.
    """

    name: str
    strong_order: float
    weak_order: float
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

    def __post_init__(self):
        for key in ("name", "citation"):
            if not isinstance(getattr(self, key), str):
                raise TypeError(f"`{key}` of a tableau must be a string, got {getattr(self, key)!r}.")
        for key in ("strong_order", "weak_order"):
            object.__setattr__(self, key, check.positive_float(key, getattr(self, key)))
        for key in _COEFFICIENTS:
            arr = np.array(check.real_array(key, getattr(self, key)))
            arr.flags.writeable = False
            object.__setattr__(self, key, arr)
        if self.alpha.ndim != 1 or len(self.alpha) == 0:
            raise ValueError(f"`alpha` of tableau {self.name!r} must have one weight per stage, got {self.alpha!r}.")
        s = len(self.alpha)
        for key in ("A0", "A1", "B0", "B1"):
            mat = getattr(self, key)
            if mat.shape != (s, s) or np.triu(mat).any():
                raise ValueError(
                    f"`{key}` of tableau {self.name!r} must be a strictly lower-triangular "
                    f"{s} x {s} matrix (explicit scheme with s = len(`alpha`) = {s} stages), got {mat.tolist()}."
                )
        for key in ("beta1", "beta2", "beta3", "beta4"):
            if np.shape(getattr(self, key)) != (s,):
                raise ValueError(
                    f"`{key}` of tableau {self.name!r} must have {s} entries, one per stage, "
                    f"got shape {np.shape(getattr(self, key))}."
                )
        if self.noise not in ("general", "scalar"):
            raise ValueError(f"`noise` must be 'general' or 'scalar', got {self.noise!r}.")
        if self.noise == "general" and (self.B0.any() or self.beta3.any() or self.beta4.any()):
            raise ValueError(
                f"tableau {self.name!r} has B0, beta3 or beta4 terms, which need I_(k,0) and "
                "I_(k,k,k) for m > 1 noises; declare it with noise='scalar'."
            )

    @property
    def stages(self) -> int:
        return len(self.alpha)

    def __repr__(self) -> str:
        return (f"SRITableau({self.name!r}, strong order {self.strong_order:g}, {self.noise} noise, "
                f"{self.stages} stages)")

    @property
    def needs_I10(self) -> bool:
        """Whether the scalar-noise step uses I_(1,0) (B0, β3 or β4 nonzero)."""
        return bool(self.B0.any() or self.beta3.any() or self.beta4.any())

    @property
    def needs_iterated(self) -> bool:
        """Whether the general-noise step uses the double integrals I_(l,k) (B1 or β2 nonzero)."""
        return bool(self.B1.any() or self.beta2.any())

    def check_noise(self, n_noise: int) -> None:
        """Raise a ValueError if the scheme cannot handle ``n_noise`` Wiener processes."""
        if self.noise == "scalar" and n_noise != 1:
            raise ValueError(
                f"scheme {self.name!r} supports scalar noise only (m = 1), got m = {n_noise}: its "
                "order rests on I_(1,0) and I_(1,1,1), and for m > 1 noises it would need the mixed "
                "integrals I_(k,0), I_(k,l,j), which srkmk does not simulate. Use 'SRI2' (strong "
                "order 1 for any m, with Lévy areas) or 'EM'."
            )


def _vector(*values) -> np.ndarray:
    return np.array([float(Fr(v)) for v in values])


#: Euler–Maruyama as an SRI tableau: strong order 0.5, any number of noises.
EM = SRITableau(
    name="EM",
    strong_order=0.5,
    weak_order=1.0,
    noise="general",
    citation="Euler–Maruyama; Kloeden & Platen (1992), Sec. 10.2.",
    A0=_matrix(1, {}), A1=_matrix(1, {}), B0=_matrix(1, {}), B1=_matrix(1, {}),
    alpha=_vector(1), beta1=_vector(1),
    beta2=_vector(0), beta3=_vector(0), beta4=_vector(0),
)

#: Rößler's SRI2: strong order 1, any number of noises (with Lévy areas for m > 1).
SRI2 = SRITableau(
    name="SRI2",
    strong_order=1.0,
    weak_order=1.0,
    noise="general",
    citation="Rößler (2010), SIAM J. Numer. Anal. 48(3), 922–952: the strong order 1.0 SRI scheme SRI2, "
    "in its scalar-noise form for m = 1 and its general-noise form for m > 1.",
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

#: Rößler's SRIW1: strong order 1.5, one noise (m = 1) only.
SRIW1 = SRITableau(
    name="SRIW1",
    strong_order=1.5,
    weak_order=2.0,
    noise="scalar",
    citation="Rößler (2010), SIAM J. Numer. Anal. 48(3), 922–952: the strong order 1.5 scheme "
    "SRI1W1 (weak order 2, the 'W'); coefficients as in StochasticDiffEq.jl constructSRIW1.",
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

#: The tableaux by name, ``"EM"``, ``"SRI2"`` and ``"SRIW1"``; see :func:`get_scheme`.
SCHEMES = {tab.name: tab for tab in (EM, SRI2, SRIW1)}


def get_scheme(scheme) -> SRITableau:
    """Return the tableau for a scheme name (``"EM"``, ``"SRI2"``, ``"SRIW1"``) or pass one through."""
    if isinstance(scheme, SRITableau):
        return scheme
    if scheme not in SCHEMES:
        raise ValueError(f"`scheme` must be one of {sorted(SCHEMES)} or an SRITableau, got {scheme!r}.")
    return SCHEMES[scheme]
