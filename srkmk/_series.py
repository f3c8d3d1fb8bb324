"""Exact Taylor coefficients (as Fractions) of the so(3) closed-form coefficients.

All coefficients are analytic functions of x = θ²:

* sinc(x) = sin θ/θ          = Σ (−1)^k x^k/(2k+1)!
* b(x)    = (1 − cos θ)/θ²   = Σ (−1)^k x^k/(2k+2)!
* c(x)    = (θ − sin θ)/θ³   = Σ (−1)^k x^k/(2k+3)!
* c1(x)   = (1 − (θ/2) cot(θ/2))/θ² = Σ (−1)^k B_{2k+2}/(2k+2)! x^k
  (from t cot t = Σ (−1)^n 2^{2n} B_{2n} t^{2n}/(2n)!, Abramowitz & Stegun 4.3.70)

and their first two x-derivatives, obtained term by term.
"""
from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from math import comb, factorial

N_TERMS = 40  # exact terms kept before truncation at a switch point
UNIT_ROUNDOFF = 2.0**-53


@lru_cache(maxsize=None)
def bernoulli_fraction(k: int) -> Fraction:
    """Exact Bernoulli number B_k with B_1 = −1/2, from Σ_{j≤k} C(k+1, j) B_j = 0."""
    if k == 0:
        return Fraction(1)
    if k > 1 and k % 2 == 1:
        return Fraction(0)
    return -sum(comb(k + 1, j) * bernoulli_fraction(j) for j in range(k)) / (k + 1)


def _alternating_factorial(shift: int) -> list[Fraction]:
    return [Fraction((-1) ** k, factorial(2 * k + shift)) for k in range(N_TERMS)]


def _derivative(coeffs: list[Fraction]) -> list[Fraction]:
    # d/dx Σ c_k x^k = Σ (k + 1) c_{k+1} x^k
    return [k * ck for k, ck in enumerate(coeffs)][1:]


def _family(coeffs: list[Fraction]) -> list[list[Fraction]]:
    first = _derivative(coeffs)
    return [coeffs, first, _derivative(first)]


SERIES: dict[str, list[Fraction]] = {"sinc": _alternating_factorial(1)}
for _name, _coeffs in (
    ("b", _alternating_factorial(2)),
    ("c", _alternating_factorial(3)),
    ("c1", [(-1) ** k * bernoulli_fraction(2 * k + 2) / factorial(2 * k + 2) for k in range(N_TERMS)]),
):
    for _order, _series in enumerate(_family(_coeffs)):
        SERIES[_name + "'" * _order] = _series


def truncated(coeffs: list[Fraction], x0: float) -> list[float]:
    """The shortest prefix of ``coeffs`` whose tail is below unit roundoff on [0, x0].

    All these series alternate or have positive terms decaying geometrically, so the
    relative tail bound Σ_{k≥n} |c_k| x0^k ≤ u |f(x0)| at x0 holds on all of [0, x0].
    """
    value = abs(float(sum(c * Fraction(x0) ** k for k, c in enumerate(coeffs))))
    for n in range(1, len(coeffs)):
        tail = sum(abs(float(c)) * x0**k for k, c in enumerate(coeffs[n:], start=n))
        if tail <= UNIT_ROUNDOFF * value:
            return [float(c) for c in coeffs[:n]]
    raise RuntimeError(f"{N_TERMS} Taylor terms are too few for the switch point x0 = {x0}.")
