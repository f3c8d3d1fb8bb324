"""Tests for srkmk.lie: algebras, exp, dexp, dexp^{-1} and its derivative."""

from fractions import Fraction
from math import factorial

import numpy as np
import pytest
from scipy.linalg import expm

from srkmk import _kernels
from srkmk._series import bernoulli_fraction
from srkmk.lie import (
    _dexp_block,
    abelian,
    ad,
    bernoulli,
    cross,
    dexp,
    dexpinv,
    dexpinv_derivative,
    gl,
    hat3,
    se3,
    so,
    so3,
    vee3,
)

ALGEBRAS = [so3, se3, so(4), so(2), gl(2), gl(3), abelian(3)]
IDS = [a.name for a in ALGEBRAS]
CLOSED = [so3, se3]


def rand(rng, algebra, shape=(), scale=1.0):
    return scale * rng.standard_normal(shape + (algebra.dim,))


def with_angle(rng, algebra, theta):
    """Random element whose rotation part has |omega| = theta (all of v for so(3))."""
    v = rng.standard_normal(algebra.dim)
    v[:3] *= theta / np.linalg.norm(v[:3])
    return v


def relerr(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


ANGLES = [0.0, 1e-8, 1e-3, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.1, np.pi - 1e-6]


# ---------------------------------------------------------------- structure


@pytest.mark.parametrize("alg", ALGEBRAS, ids=IDS)
def test_hat_vee_roundtrip(alg):
    rng = np.random.default_rng(0)
    v = rand(rng, alg, (5, 2))
    X = alg.hat(v)
    assert X.shape == (5, 2, alg.matrix_size, alg.matrix_size)
    np.testing.assert_array_equal(alg.vee(X), v)


@pytest.mark.parametrize("alg", ALGEBRAS, ids=IDS)
def test_bracket_antisymmetry_jacobi_and_commutator(alg):
    rng = np.random.default_rng(1)
    a, b, c = (rand(rng, alg, (7,)) for _ in range(3))
    br = alg.bracket
    np.testing.assert_allclose(br(a, b), -br(b, a), atol=1e-14)
    jac = br(a, br(b, c)) + br(b, br(c, a)) + br(c, br(a, b))
    np.testing.assert_allclose(jac, 0, atol=1e-12)
    A, B = alg.hat(a), alg.hat(b)
    np.testing.assert_allclose(br(a, b), alg.vee(A @ B - B @ A), atol=1e-13)
    np.testing.assert_allclose(ad(alg, a, b), br(a, b), atol=0)


def test_hat3_cross():
    rng = np.random.default_rng(2)
    w, x = rng.standard_normal((2, 10, 3))
    np.testing.assert_allclose(hat3(w) @ x[..., None], cross(w, x)[..., None], atol=1e-14)
    np.testing.assert_allclose(cross(w, x), np.cross(w, x), atol=1e-14)
    np.testing.assert_allclose(cross(w[0], x), np.cross(w[0], x), atol=1e-14)
    np.testing.assert_array_equal(vee3(hat3(w)), w)


def test_bernoulli():
    assert bernoulli(0) == 1.0 and bernoulli(1) == -0.5
    assert bernoulli(2) == pytest.approx(1 / 6) and bernoulli(4) == pytest.approx(-1 / 30)
    assert all(bernoulli(k) == 0.0 for k in range(3, 30, 2))
    assert bernoulli_fraction(12) == Fraction(-691, 2730)
    with pytest.raises(ValueError, match="`k`"):
        bernoulli(-1)


# ---------------------------------------------------------------- exp


@pytest.mark.parametrize("alg", CLOSED, ids=lambda a: a.name)
def test_exp_closed_form_vs_expm(alg):
    rng = np.random.default_rng(3)
    vs = [with_angle(rng, alg, t) for t in list(rng.uniform(0, 3.1, 20)) + ANGLES]
    for v in vs:
        assert relerr(alg.exp(v), expm(alg.hat(v))) <= 1e-12
    batch = np.array(vs)
    # equal up to roundoff (the batch may use more Taylor terms than a single call)
    np.testing.assert_allclose(alg.exp(batch), np.array([alg.exp(v) for v in vs]), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(alg.exp(np.zeros(alg.dim)), np.eye(alg.matrix_size))


@pytest.mark.parametrize("alg", [so(4), gl(3), abelian(3)], ids=lambda a: a.name)
def test_exp_generic(alg):
    rng = np.random.default_rng(4)
    v = rand(rng, alg, (3,))
    np.testing.assert_allclose(alg.exp(v), expm(alg.hat(v)), atol=1e-13)


# ---------------------------------------------------------------- coefficients


def _reference(coeffs, x):
    """Exact evaluation (Fractions) of a long Taylor series."""
    X, s, p = Fraction(x), Fraction(0), Fraction(1)
    for c in coeffs:
        s += c * p
        p *= X
    return float(s)


def _derivative_coeffs(coeffs, m):
    for _ in range(m):
        coeffs = [k * c for k, c in enumerate(coeffs)][1:]
    return coeffs


_ALT = {s: [Fraction((-1) ** k, factorial(2 * k + s)) for k in range(70)] for s in (1, 2, 3)}
_C1_SERIES = [(-1) ** k * bernoulli_fraction(2 * k + 2) / factorial(2 * k + 2) for k in range(70)]
_SERIES = {"sinc": _ALT[1], "b": _ALT[2], "c": _ALT[3], "c1": _C1_SERIES}
COEFFS = [(k, name) for k, name in enumerate(_kernels.COEFFICIENTS)]


def _coefficient(k, x):
    return _kernels.coefficient(k, np.atleast_1d(np.asarray(x, dtype=float)))


@pytest.mark.parametrize("k,name", COEFFS)
def test_coefficients_accurate_and_continuous_across_switch(k, name):
    base = name.rstrip("'")
    ref = _derivative_coeffs(_SERIES[base], len(name) - len(base))
    x0 = _kernels._X0[k]
    below, above = _coefficient(k, np.nextafter(x0, 0))[0], _coefficient(k, np.nextafter(x0, np.inf))[0]
    assert abs(below - above) <= 1e-13 * abs(above)
    for x in [0.0, 1e-10, 1e-4, 0.1, 0.5 * x0, x0 * (1 - 1e-9), x0 * (1 + 1e-9), 1.5 * x0]:
        assert abs(_coefficient(k, x)[0] - _reference(ref, x)) <= 1e-14 * abs(_reference(ref, x))
    # a mixed batch uses the closed form only where x > x0 and agrees elementwise
    xs = np.array([1e-6, 0.5 * x0, 1.5 * x0])
    np.testing.assert_array_equal(_coefficient(k, xs), [_coefficient(k, x)[0] for x in xs])


@pytest.mark.parametrize("k,name", COEFFS)
def test_fast_polynomial_rounds_correctly_up_to_fast_x(k, name):
    # the one polynomial the lane kernels evaluate on every path with θ² ≤ FAST_X: within an ulp
    # or two of the exact value there (its rounding is Horner's), and continuous into the exact path
    base = name.rstrip("'")
    ref = _derivative_coeffs(_SERIES[base], len(name) - len(base))
    x = np.concatenate([np.linspace(0.0, _kernels.FAST_X, 401), np.geomspace(1e-8, _kernels.FAST_X, 101)])
    exact = np.array([_reference(ref, v) for v in x])
    assert np.all(np.abs(_coefficient(k, x) - exact) <= 2 * np.spacing(np.abs(exact)))
    below, above = _coefficient(k, _kernels.FAST_X)[0], _coefficient(k, np.nextafter(_kernels.FAST_X, 1))[0]
    assert abs(below - above) <= 2 * np.spacing(abs(above))


def test_c1_closed_form_taylor_values():
    c1 = [_coefficient(_kernels.COEFFICIENTS.index(name), 0.0)[0] for name in ("c1", "c1'", "c1''")]
    assert c1[0] == pytest.approx(1 / 12, rel=1e-15)
    assert c1[1] == pytest.approx(1 / 720, rel=1e-15)
    assert c1[2] == pytest.approx(2 / 30240, rel=1e-15)


# ---------------------------------------------------------------- psi kernels


@pytest.mark.parametrize("kind", [_kernels.KIND_DEXP, _kernels.KIND_DEXPINV])
def test_quadratic_series_derivatives_vs_finite_differences(kind):
    # D psi (so(3) kernel) and D^2 psi (inside the se(3) derivative kernel) against
    # central differences; eps = 1e-5 gives truncation ~1e-10, rounding ~1e-11.
    rng = np.random.default_rng(5)
    eps = 1e-5
    for theta in (0.3, 1.7, 2.6):
        w = with_angle(rng, so3, theta)[None]
        a, h = rng.standard_normal((2, 1, 3))
        # each psi kernel returns (values, singular flag)
        fd1 = (_kernels.so3_psi(kind, w + eps * a, h)[0] - _kernels.so3_psi(kind, w - eps * a, h)[0]) / (2 * eps)
        np.testing.assert_allclose(_kernels.so3_psi_d1(kind, w, a, h)[0], fd1, atol=1e-8)
        v = np.concatenate([w, rng.standard_normal((1, 3))], axis=1)
        dv, H = rng.standard_normal((2, 1, 6))
        fd = (_kernels.se3_psi(kind, v + eps * dv, H)[0] - _kernels.se3_psi(kind, v - eps * dv, H)[0]) / (2 * eps)
        np.testing.assert_allclose(_kernels.se3_psi_d1(kind, v, dv, H)[0], fd, atol=1e-8)


# ---------------------------------------------------------------- dexp / dexpinv


def _matrix_of(func, alg, v):
    """Matrix of the linear map h -> func(v, h), built column by column."""
    return np.stack([func(v, e) for e in np.eye(alg.dim)], axis=-1)


@pytest.mark.parametrize("alg", CLOSED, ids=lambda a: a.name)
def test_dexpinv_closed_vs_series(alg):
    rng = np.random.default_rng(6)
    for theta in [0.0, 1e-8, 1e-3, 0.5, 1.0, 1.5, 1.99]:
        v = with_angle(rng, alg, theta)
        h = rand(rng, alg)
        assert relerr(dexpinv(alg, v, h), dexpinv(alg, v, h, q=40)) <= 1e-12
    for theta in [3.0, 3.1, np.pi - 1e-6]:
        v = with_angle(rng, alg, theta)
        # exact inverse of the dexp matrix (dexp series converges everywhere)
        M = np.linalg.inv(_matrix_of(lambda v_, h_: dexp(alg, v_, h_), alg, v))
        assert relerr(_matrix_of(lambda v_, h_: dexpinv(alg, v_, h_), alg, v), M) <= 1e-11
    # batched equals a loop of single calls
    V, H = rand(rng, alg, (8,), 1.2), rand(rng, alg, (8,))
    np.testing.assert_allclose(dexpinv(alg, V, H), [dexpinv(alg, v, h) for v, h in zip(V, H)], rtol=0, atol=1e-15)


@pytest.mark.parametrize("alg", CLOSED, ids=lambda a: a.name)
def test_dexp_closed_vs_series(alg):
    rng = np.random.default_rng(7)
    for theta in [0.0, 1e-8, 0.7, 2.0, 3.1]:
        v, h = with_angle(rng, alg, theta), rand(rng, alg)
        assert relerr(dexp(alg, v, h), dexp(alg, v, h, q=60)) <= 1e-12


@pytest.mark.parametrize(
    "alg,scale,q",
    [(so3, 1.0, None), (se3, 1.0, None), (gl(3), 0.3, 60), (so(4), 0.4, 60), (abelian(3), 1.0, None)],
    ids=["so3", "se3", "gl3", "so4", "R3"],
)
def test_dexp_identity_and_inverse(alg, scale, q):
    rng = np.random.default_rng(8)
    eps = 1e-5
    for _ in range(3):
        om, H = rand(rng, alg, scale=scale), rand(rng, alg)
        fd = (expm(alg.hat(om + eps * H)) - expm(alg.hat(om - eps * H))) / (2 * eps) @ expm(-alg.hat(om))
        np.testing.assert_allclose(alg.hat(dexp(alg, om, H)), fd, atol=1e-8)
        if alg.dexp_closed is not None and alg is not abelian(3):
            np.testing.assert_allclose(dexp(alg, om, H), _dexp_block(alg, om, H), atol=1e-13)
        assert relerr(dexpinv(alg, om, dexp(alg, om, H), q=q), H) <= 1e-12


def test_se3_dexpinv_block_formula():
    rng = np.random.default_rng(9)
    for theta in (0.4, 1.3, 2.2):
        v = with_angle(rng, se3, theta)
        w, u = v[:3], v[3:]
        th2 = w @ w
        t = np.sqrt(th2) / 2
        c1 = (1 - t / np.tan(t)) / th2
        c2 = 2 * (1 / (8 * th2 * np.sin(t) ** 2) - 1 / th2**2 + 1 / (4 * th2**1.5 * np.tan(t)))
        W, U = hat3(w), hat3(u)
        Jinv = np.eye(3) - W / 2 + c1 * W @ W
        C = -U / 2 + c1 * (W @ U + U @ W) + (w @ u) * c2 * W @ W
        M = _matrix_of(lambda v_, h_: dexpinv(se3, v_, h_), se3, v)
        np.testing.assert_allclose(M[:3, :3], Jinv, atol=1e-12)
        np.testing.assert_allclose(M[3:, 3:], Jinv, atol=1e-12)
        np.testing.assert_allclose(M[:3, 3:], 0, atol=0)
        np.testing.assert_allclose(M[3:, :3], C, atol=1e-11)


def test_series_q2_equals_q3():
    rng = np.random.default_rng(10)
    for alg in (so3, se3, so(4)):
        v, h = rand(rng, alg, (4,), 0.5), rand(rng, alg, (4,))
        np.testing.assert_array_equal(dexpinv(alg, v, h, q=2), dexpinv(alg, v, h, q=3))
        np.testing.assert_allclose(dexpinv(alg, v, h, q=0), h)


# ---------------------------------------------------------------- dexpinv derivative


@pytest.mark.parametrize("alg", CLOSED + [so(4), abelian(2)], ids=lambda a: a.name)
def test_dexpinv_derivative(alg):
    rng = np.random.default_rng(11)
    eps = 1e-5
    has_closed = alg.dexpinv_closed_derivative is not None
    for scale in (1e-3, 0.4, 0.9):
        v, dv, h = rand(rng, alg, (5,), scale), rand(rng, alg, (5,)), rand(rng, alg, (5,))
        qs = ([None] if has_closed else []) + [40]
        for q in qs:
            fd = (dexpinv(alg, v + eps * dv, h, q=q) - dexpinv(alg, v - eps * dv, h, q=q)) / (2 * eps)
            np.testing.assert_allclose(dexpinv_derivative(alg, v, dv, h, q=q), fd, atol=1e-7)
        if has_closed:
            np.testing.assert_allclose(
                dexpinv_derivative(alg, v, dv, h), dexpinv_derivative(alg, v, dv, h, q=40), atol=1e-12
            )
    if has_closed:
        for theta in (2.7, 3.1):
            v, dv, h = with_angle(rng, alg, theta), rand(rng, alg), rand(rng, alg)
            fd = (dexpinv(alg, v + eps * dv, h) - dexpinv(alg, v - eps * dv, h)) / (2 * eps)
            np.testing.assert_allclose(dexpinv_derivative(alg, v, dv, h), fd, rtol=1e-7, atol=1e-7)


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("q", [-1, 1.5, True, "3"])
def test_bad_q(q):
    with pytest.raises(ValueError, match="`q` must be a non-negative integer or None"):
        dexpinv(so3, np.ones(3), np.ones(3), q=q)
    with pytest.raises(ValueError, match="`q`"):
        dexp(so3, np.ones(3), np.ones(3), q=q)


def test_bad_shapes():
    with pytest.raises(ValueError, match=r"`h` must have last axis 6 for se\(3\), got shape \(5, 3\)"):
        dexpinv(se3, np.zeros(6), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="`v`"):
        dexp(so3, np.zeros(4), np.zeros(3))
    with pytest.raises(ValueError, match="`dv`"):
        dexpinv_derivative(so3, np.zeros(3), np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="`n`"):
        so(1)


def test_no_closed_form():
    with pytest.raises(ValueError, match=r"so\(4\) has no closed-form dexp⁻¹"):
        dexpinv(so(4), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="integer truncation index"):
        dexpinv_derivative(gl(2), np.zeros(4), np.zeros(4), np.zeros(4))


def test_series_warns_outside_radius():
    v = np.array([[0.1, 0, 0], [3.2, 0, 0]])
    with pytest.warns(RuntimeWarning, match="convergence"):
        dexpinv(so3, v, np.ones(3), q=4)
    with pytest.warns(RuntimeWarning, match="convergence"):
        dexpinv_derivative(so3, v, np.ones(3), np.ones(3), q=4)


def test_scalar_and_broadcast_inputs():
    rng = np.random.default_rng(12)
    V = rand(rng, so3, (4,))
    h = rand(rng, so3)
    out = dexpinv(so3, V, h)
    assert out.shape == (4, 3)
    np.testing.assert_allclose(out[1], dexpinv(so3, V[1], h), atol=1e-15)
    assert dexp(so(3), V, h, q=3).shape == (4, 3)
