"""Tests for srkmk.tableaux: structure of the SRI tableaux and Rößler's order conditions.

Order conditions source (verified line by line before asserting):
    SciML/StochasticDiffEq.jl, src/tableaus.jl, ``checkSRIOrder(RosslerSRI)`` — 25 conditions
    for SRI schemes with scalar noise (Rößler 2010, SIAM J. Numer. Anal. 48(3), Thm. 4.x/5.x).
    In Julia, ``sum(β' * B)`` is β·(B e), ``(B * e).^2`` is elementwise, and
    ``β' * B₁ * (B₁ * e)`` is β·(B₁(B₁ e)).  Conditions 1–9 give strong order 1.0,
    conditions 1–25 strong order 1.5.
Tableau coefficients cross-checked against the same file's ``constructSRIW1`` and Rößler (2010),
as chapter 1 states them (notebooks/01_theory.ipynb, "Rößler's SRI schemes for one noise",
Eq. nb01-eq-sri).

All checks use exact rational arithmetic: each float entry is mapped to
``Fraction(x).limit_denominator(1000)`` (every coefficient is a rational with a small
denominator, so this recovers it exactly; no floating tolerance is involved).
"""
from __future__ import annotations

from dataclasses import replace
from fractions import Fraction as Fr

import numpy as np
import pytest

from srkmk import EM, SCHEMES, SRI2, SRIW1, SRITableau, get_scheme

ALL = [EM, SRI2, SRIW1]
IDS = [t.name for t in ALL]


# --------------------------------------------------------------------------- exact helpers
def frac_vec(v):
    return [Fr(float(x)).limit_denominator(1000) for x in v]


def frac_mat(m):
    return [frac_vec(row) for row in m]


def dot(u, v):
    return sum((a * b for a, b in zip(u, v)), Fr(0))


def matvec(m, v):
    return [dot(row, v) for row in m]


def sq(v):
    return [x * x for x in v]


def order_conditions(t: SRITableau) -> dict[int, tuple[Fr, Fr]]:
    """{condition number: (value, required)} as in StochasticDiffEq.jl checkSRIOrder."""
    A0, A1, B0, B1 = (frac_mat(getattr(t, k)) for k in ("A0", "A1", "B0", "B1"))
    a = frac_vec(t.alpha)
    b1, b2, b3, b4 = (frac_vec(getattr(t, k)) for k in ("beta1", "beta2", "beta3", "beta4"))
    e = [Fr(1)] * t.stages
    A0e, A1e, B0e, B1e = matvec(A0, e), matvec(A1, e), matvec(B0, e), matvec(B1, e)
    B1B1e = matvec(B1, B1e)
    A1B0e = matvec(A1, B0e)
    return {
        # ---- strong order 1.0
        1: (dot(a, e), Fr(1)),
        2: (dot(b1, e), Fr(1)),
        3: (dot(b2, e), Fr(0)),
        4: (dot(b3, e), Fr(0)),
        5: (dot(b4, e), Fr(0)),
        6: (dot(b1, B1e), Fr(0)),
        7: (dot(b2, B1e), Fr(1)),
        8: (dot(b3, B1e), Fr(0)),
        9: (dot(b4, B1e), Fr(0)),
        # ---- additionally for strong order 1.5
        10: (dot(a, A0e), Fr(1, 2)),
        11: (dot(a, B0e), Fr(1)),
        12: (dot(a, sq(B0e)), Fr(3, 2)),
        13: (dot(b1, A1e), Fr(1)),
        14: (dot(b2, A1e), Fr(0)),
        15: (dot(b3, A1e), Fr(-1)),
        16: (dot(b4, A1e), Fr(0)),
        17: (dot(b1, sq(B1e)), Fr(1)),
        18: (dot(b2, sq(B1e)), Fr(0)),
        19: (dot(b3, sq(B1e)), Fr(-1)),
        20: (dot(b4, sq(B1e)), Fr(2)),
        21: (dot(b1, B1B1e), Fr(0)),
        22: (dot(b2, B1B1e), Fr(0)),
        23: (dot(b3, B1B1e), Fr(0)),
        24: (dot(b4, B1B1e), Fr(1)),
        25: (Fr(1, 2) * dot(b1, A1B0e) + Fr(1, 3) * dot(b3, A1B0e), Fr(0)),
    }


ORDER_1 = range(1, 10)
ORDER_15 = range(1, 26)


def failed(t: SRITableau, numbers) -> list[int]:
    conds = order_conditions(t)
    return [k for k in numbers if conds[k][0] != conds[k][1]]


# --------------------------------------------------------------------------- structure
@pytest.mark.parametrize("t", ALL, ids=IDS)
def test_shapes_and_strict_lower_triangularity(t):
    s = t.stages
    assert s == len(t.alpha) >= 1
    for key in ("A0", "A1", "B0", "B1"):
        mat = getattr(t, key)
        assert mat.shape == (s, s), key
        assert not np.triu(mat).any(), f"{key} must be strictly lower triangular"
    for key in ("alpha", "beta1", "beta2", "beta3", "beta4"):
        assert getattr(t, key).shape == (s,), key


@pytest.mark.parametrize(
    "t, order, noise, needs_I10, needs_iterated, stages",
    [
        (EM, 0.5, "general", False, False, 1),
        (SRI2, 1.0, "general", False, True, 3),
        (SRIW1, 1.5, "scalar", True, True, 4),
    ],
    ids=IDS,
)
def test_metadata(t, order, noise, needs_I10, needs_iterated, stages):
    assert t.strong_order == order
    assert t.noise == noise
    assert isinstance(t.citation, str) and t.citation.strip()
    assert t.needs_I10 == needs_I10 and t.needs_iterated == needs_iterated
    assert t.stages == stages


def test_schemes_registry():
    assert set(SCHEMES) == {"EM", "SRI2", "SRIW1"}
    for name, tab in SCHEMES.items():
        assert get_scheme(name) is tab
        assert get_scheme(tab) is tab


def test_coefficients_match_sources():
    """SRIW1 exactly as StochasticDiffEq.jl constructSRIW1 (Rößler's SRI1W1); SRI2 and EM as
    Rößler (2010) and chapter 1 (notebooks/01_theory.ipynb, "Rößler's SRI schemes for one noise")."""
    F = Fr
    z4 = [[F(0)] * 4 for _ in range(4)]

    def m4(entries):
        out = [row[:] for row in z4]
        for (i, j), v in entries.items():
            out[i - 1][j - 1] = F(v)
        return out

    assert frac_mat(SRIW1.A0) == m4({(2, 1): F(3, 4)})
    assert frac_mat(SRIW1.A1) == m4({(2, 1): F(1, 4), (3, 1): 1, (4, 3): F(1, 4)})
    assert frac_mat(SRIW1.B0) == m4({(2, 1): F(3, 2)})
    assert frac_mat(SRIW1.B1) == m4({(2, 1): F(1, 2), (3, 1): -1, (4, 1): -5, (4, 2): 3, (4, 3): F(1, 2)})
    assert frac_vec(SRIW1.alpha) == [F(1, 3), F(2, 3), 0, 0]
    assert frac_vec(SRIW1.beta1) == [-1, F(4, 3), F(2, 3), 0]
    assert frac_vec(SRIW1.beta2) == [-1, F(4, 3), F(-1, 3), 0]  # Julia: β₂ = -[1;-4/3;1/3;0]
    assert frac_vec(SRIW1.beta3) == [2, F(-4, 3), F(-2, 3), 0]
    assert frac_vec(SRIW1.beta4) == [-2, F(5, 3), F(-2, 3), 1]

    assert frac_mat(SRI2.A0) == [[0, 0, 0], [1, 0, 0], [0, 0, 0]]
    assert frac_mat(SRI2.A1) == [[0, 0, 0], [1, 0, 0], [1, 0, 0]]
    assert not SRI2.B0.any()
    assert frac_mat(SRI2.B1) == [[0, 0, 0], [1, 0, 0], [-1, 0, 0]]
    assert frac_vec(SRI2.alpha) == [F(1, 2), F(1, 2), 0]
    assert frac_vec(SRI2.beta1) == [1, 0, 0]
    assert frac_vec(SRI2.beta2) == [0, F(1, 2), F(-1, 2)]
    assert not SRI2.beta3.any() and not SRI2.beta4.any()

    assert frac_vec(EM.alpha) == [1] and frac_vec(EM.beta1) == [1]
    for key in ("A0", "A1", "B0", "B1", "beta2", "beta3", "beta4"):
        assert not getattr(EM, key).any(), key


def test_limit_denominator_is_exact():
    """The rational reconstruction reproduces each float coefficient exactly."""
    for t in ALL:
        for key in ("A0", "A1", "B0", "B1", "alpha", "beta1", "beta2", "beta3", "beta4"):
            arr = np.atleast_2d(getattr(t, key))
            for x in arr.ravel():
                assert float(Fr(float(x)).limit_denominator(1000)) == x


# --------------------------------------------------------------------------- order conditions
@pytest.mark.parametrize("t", [SRI2, SRIW1], ids=["SRI2", "SRIW1"])
@pytest.mark.parametrize("k", ORDER_1)
def test_order_one_conditions(t, k):
    value, required = order_conditions(t)[k]
    assert value == required, f"{t.name}: condition {k}: {value} != {required}"


@pytest.mark.parametrize("k", ORDER_15)
def test_sriw1_order_three_halves_conditions(k):
    value, required = order_conditions(SRIW1)[k]
    assert value == required, f"SRIW1: condition {k}: {value} != {required}"


def test_em_fails_order_one():
    # EM: β2 = 0, so condition 7 (β2·B1e = 1) cannot hold: the check can fail.
    assert 7 in failed(EM, ORDER_1)
    assert failed(EM, ORDER_1) == [7]


def test_sri2_is_not_order_three_halves():
    # SRI2 has B0 = 0, so α·(B0 e) = 1 (condition 11) fails: it is only order 1.0.
    assert failed(SRI2, ORDER_1) == []
    assert 11 in failed(SRI2, ORDER_15)


def _perturbed(t: SRITableau, key: str, index, delta=Fr(1, 7)) -> SRITableau:
    arr = getattr(t, key).copy()
    arr[index] += float(delta)
    return replace(t, **{key: arr})


def test_perturbed_sriw1_fails_only_higher_conditions():
    # A0[2,1] enters only α·(A0 e): the order-1.0 conditions still hold, condition 10 fails.
    bad = _perturbed(SRIW1, "A0", (1, 0))
    assert failed(bad, ORDER_1) == []
    assert failed(bad, ORDER_15) == [10]


def _nonzero_entries():
    out = []
    for key in ("A0", "A1", "B0", "B1", "alpha", "beta1", "beta2", "beta3", "beta4"):
        arr = getattr(SRIW1, key)
        for index in zip(*np.nonzero(arr)):
            out.append((key, tuple(int(i) for i in index)))
    return out


@pytest.mark.parametrize("key, index", _nonzero_entries(), ids=lambda v: str(v))
def test_any_single_perturbation_of_sriw1_breaks_a_condition(key, index):
    bad = _perturbed(SRIW1, key, index)
    assert failed(bad, ORDER_15), f"perturbing {key}{index} left all 25 conditions satisfied"


# --------------------------------------------------------------------------- general noise (m > 1)
def general_conditions(t: SRITableau) -> dict[str, tuple[Fr, Fr]]:
    """Strong order 1 for the general-noise form (module docstring of srkmk.tableaux):
    b^k(H^(k)_i) expanded to second order in the stage increments."""
    A1, B1 = frac_mat(t.A1), frac_mat(t.B1)
    a, b1, b2 = frac_vec(t.alpha), frac_vec(t.beta1), frac_vec(t.beta2)
    e = [Fr(1)] * t.stages
    A1e, B1e = matvec(A1, e), matvec(B1, e)
    return {
        "alpha.e = 1": (dot(a, e), Fr(1)),
        "beta1.e = 1": (dot(b1, e), Fr(1)),
        "beta2.e = 0": (dot(b2, e), Fr(0)),            # no O(√h) bias
        "beta1.B1e = 0": (dot(b1, B1e), Fr(0)),        # no ΔW_k I_(l,k)/√h term
        "beta2.B1e = 1": (dot(b2, B1e), Fr(1)),        # the Milstein term Σ (b^k)' b^l I_(l,k)
        "beta2.A1e = 0": (dot(b2, A1e), Fr(0)),        # no O(h^{3/2}) mean error
        "beta2.(B1e)^2 = 0": (dot(b2, sq(B1e)), Fr(0)),
        "beta2.B1(B1e) = 0": (dot(b2, matvec(B1, B1e)), Fr(0)),
    }


def general_failed(t: SRITableau) -> list[str]:
    return [k for k, (value, required) in general_conditions(t).items() if value != required]


def test_sri2_general_noise_conditions():
    assert general_failed(SRI2) == []


def test_em_fails_general_order_one():
    assert general_failed(EM) == ["beta2.B1e = 1"]


@pytest.mark.parametrize("key, index", [(k, i) for k, i in
                                        ((key, tuple(int(j) for j in index))
                                         for key in ("A1", "B1", "alpha", "beta1", "beta2")
                                         for index in zip(*np.nonzero(getattr(SRI2, key))))],
                         ids=lambda v: str(v))
def test_any_perturbation_of_sri2_breaks_a_general_condition(key, index):
    bad = _perturbed(SRI2, key, index)
    assert general_failed(bad), f"perturbing {key}{index} left the general-noise conditions satisfied"


# --------------------------------------------------------------------------- errors
def test_get_scheme_unknown_name():
    with pytest.raises(ValueError, match="`scheme`") as info:
        get_scheme("nope")
    msg = str(info.value)
    for name in ("EM", "SRI2", "SRIW1", "nope"):
        assert name in msg


@pytest.mark.parametrize("t", [EM, SRI2], ids=["EM", "SRI2"])
def test_general_schemes_accept_many_noises(t):
    for m in (1, 2, 3, 6):
        t.check_noise(m)


@pytest.mark.parametrize(
    "change, name",
    [
        (dict(A0=np.ones((3, 3))), "A0"),           # not strictly lower triangular
        (dict(B1=np.zeros((2, 2))), "B1"),          # wrong size
        (dict(beta2=np.zeros(4)), "beta2"),
        (dict(alpha=[0.5, 0.5, np.nan]), "alpha"),  # not finite
        (dict(beta1=["a", 0, 0]), "beta1"),         # not numbers
        (dict(noise="diagonal"), "noise"),
        (dict(B0=np.tril(np.ones((3, 3)), -1)), "B0"),  # B0 needs I_(k,0): not a general-noise scheme
    ],
)
def test_invalid_tableau_raises_value_error(change, name):
    """Validation raises ValueError (not assert), so it also holds under python -O."""
    with pytest.raises(ValueError, match=name):
        replace(SRI2, **change)
