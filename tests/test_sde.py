"""Tests for srkmk.sde: the numerical directional derivative, the ambient coefficients of
Eq. (1) on the AUV, and the Itô correction of the Lie-algebra SDE (chapter 1,
notebooks/01_theory.ipynb: "The SDE on the manifold", Eq. nb01-eq-sde, and "Theorem 2.1 and the
Itô correction", Eq. nb01-eq-lie-sde)."""
import numpy as np
import pytest

from srkmk import (
    AUVParameters,
    ManifoldSDE,
    auv_sde,
    directional_derivative,
    auv_initial_value,
    left_multiplication,
    se3_dual,
    so3,
)
from srkmk.models.auv import kirchhoff_field


def relerr(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


# --- directional_derivative -----------------------------------------------------------------


def _fun_vec(y):
    # smooth, nonlinear, couples components: R^3 -> R^2
    return np.stack([np.sin(y[:, 0]) * np.exp(0.5 * y[:, 1]), y[:, 0] * y[:, 2] ** 3 + np.cos(y[:, 1] * y[:, 2])], axis=1)


def _jvp_vec(y, v):
    a, b, c = y[:, 0], y[:, 1], y[:, 2]
    da, db, dc = v[:, 0], v[:, 1], v[:, 2]
    e = np.exp(0.5 * b)
    d0 = np.cos(a) * e * da + 0.5 * np.sin(a) * e * db
    s = -np.sin(b * c)
    d1 = c**3 * da + 3 * a * c**2 * dc + s * (c * db + b * dc)
    return np.stack([d0, d1], axis=1)


def _fun_mat(Y):
    # matrix-valued input (paths, 3, 3) -> (paths, 3, 3): Y^2 + sin(Y) elementwise
    return Y @ Y + np.sin(Y)


def _jvp_mat(Y, V):
    return Y @ V + V @ Y + np.cos(Y) * V


@pytest.mark.parametrize("scale", [1e-3, 1.0, 30.0])
def test_directional_derivative_vector(scale):
    rng = np.random.default_rng(1)
    y = rng.standard_normal((50, 3))
    v = scale * rng.standard_normal((50, 3))
    got = directional_derivative(_fun_vec, y, v)
    exact = _jvp_vec(y, v)
    # Error per path, relative to ||Df(y)|| |v| (operator norm of the exact Jacobian): relative
    # to |Df(y)[v]| itself the error is unbounded wherever Df[v] happens to cancel. The
    # docstring claims ~eps^(2/3) = 4e-11; the constant is (1+|y|)^2 |D^3 f| / (6 |Df|), up to
    # ~10 for this polynomial-trigonometric f on |y| <= 3, so 1e-9 (measured max 5e-10).
    J = np.stack([_jvp_vec(y, np.broadcast_to(e, y.shape)) for e in np.eye(3)], axis=2)
    scale_ref = np.linalg.norm(J, ord=2, axis=(1, 2)) * np.linalg.norm(v, axis=1)
    err = np.linalg.norm(got - exact, axis=1) / scale_ref
    assert err.max() <= 1e-9


def test_directional_derivative_exponential_pure_relative():
    """For f(y) = exp(A y) every derivative is of the same size, so the error is small
    relative to Df(y)[v] itself, path by path and component by component."""
    rng = np.random.default_rng(21)
    A = rng.standard_normal((4, 4)) / 2
    y = rng.standard_normal((40, 4))
    v = rng.standard_normal((40, 4))
    fun = lambda z: np.exp(z @ A.T)  # noqa: E731
    exact = np.exp(y @ A.T) * (v @ A.T)
    got = directional_derivative(fun, y, v)
    # Component k: truncation relative to exact is (eps^(1/3)(1+|y|) a_k.v/|v|)^2/6 < 1e-9 for
    # these sizes; rounding is eps^(2/3) |f_k| (1+|y|)^-1 / |v|-scaled, so divide by the size
    # of the gradient times |v|, |f_k| |a_k| |v|, not by |a_k . v|, which may cancel.
    size = np.exp(y @ A.T) * np.linalg.norm(A, axis=1) * np.linalg.norm(v, axis=1, keepdims=True)
    err = np.abs(got - exact) / size
    assert err.max() <= 1e-9


def test_directional_derivative_matrix_input():
    rng = np.random.default_rng(2)
    Y = rng.standard_normal((20, 3, 3))
    V = rng.standard_normal((20, 3, 3))
    got = directional_derivative(_fun_mat, Y, V)
    exact = _jvp_mat(Y, V)
    err = np.linalg.norm(got - exact, axis=(1, 2)) / np.linalg.norm(exact, axis=(1, 2))
    assert err.max() <= 1e-9  # as above


def test_directional_derivative_zero_direction():
    rng = np.random.default_rng(3)
    y = rng.standard_normal((4, 3))
    v = np.zeros((4, 3))
    v[1] = rng.standard_normal(3)  # one path nonzero: zero paths must still give exactly 0
    got = directional_derivative(_fun_vec, y, v)
    assert np.all(got[[0, 2, 3]] == 0.0)
    assert np.all(np.isfinite(got))
    assert relerr(got[1], _jvp_vec(y[1:2], v[1:2])[0]) <= 1e-9


def test_directional_derivative_is_linear_in_scaling():
    """It must be homogeneous in v (step chosen per |v|): D f[c v] = c D f[v]."""
    rng = np.random.default_rng(4)
    y, v = rng.standard_normal((10, 3)), rng.standard_normal((10, 3))
    a = directional_derivative(_fun_vec, y, 1e4 * v)
    b = directional_derivative(_fun_vec, y, v)
    assert relerr(a, 1e4 * b) <= 1e-9


# --- AUV: λ_* f_i are the Kirchhoff fields ----------------------------------------------------


@pytest.fixture(scope="module")
def auv():
    return auv_sde(), AUVParameters().scalings


def _states(seed=0, paths=8):
    rng = np.random.default_rng(seed)
    return np.vstack([auv_initial_value()[None], rng.standard_normal((paths - 1, 6))])


def test_vector_fields_are_kirchhoff(auv):
    sde, scalings = auv
    y = _states()
    # same products, possibly in another order: agreement to a few ulps
    assert relerr(sde.vector_field(sde.f0, y), kirchhoff_field(y, scalings[0])) <= 1e-14
    assert relerr(sde.vector_field(sde.f[0], y), kirchhoff_field(y, scalings[1])) <= 1e-14


def test_paper_sign_gives_wrong_field(auv):
    """With f_i = +(I⁻¹π, M⁻¹p), as printed in the paper, λ_* f_i is −F_i, not F_i."""
    sde, scalings = auv
    y = _states()
    action = se3_dual()
    for s in scalings:
        F = kirchhoff_field(y, s)
        wrong = action.generator(y * s, y)  # the paper's sign
        assert relerr(wrong, F) > 1.0  # it is −F: relative error 2
        assert relerr(wrong, -F) <= 1e-14


def _fd_jacobian_vector(fun, y, v, s=1e-4):
    # central difference; for a quadratic field (Kirchhoff) it is exact up to rounding
    return (fun(y + s * v) - fun(y - s * v)) / (2 * s)


def test_ambient_drift_matches_independent_formula(auv):
    sde, (s0, s1) = auv
    y = _states(5)
    F1 = kirchhoff_field(y, s1)
    F1prime_F1 = _fd_jacobian_vector(lambda z: kirchhoff_field(z, s1), y, F1)
    expected = kirchhoff_field(y, s0) + 0.5 * F1prime_F1
    # Kirchhoff fields are quadratic, so the central difference has no truncation error;
    # rounding is eps |F| / s ~ 1e-12 relative.
    assert relerr(sde.ambient_drift(y), expected) <= 1e-10


def test_ambient_diffusion_shape_and_value(auv):
    sde, (_, s1) = auv
    y = _states(6)
    b = sde.ambient_diffusion(y)
    assert b.shape == (y.shape[0], 6, 1)
    assert relerr(b[..., 0], kirchhoff_field(y, s1)) <= 1e-14


# --- The Itô correction of the Ω-SDE ---------------------------------------------------------


def _fd_directional(fun, x, v, s=1e-4):
    """Fourth-order central difference of fun at x in direction v: error O(s^4) ~ 1e-16·C."""
    return (8 * (fun(x + s * v) - fun(x - s * v)) - (fun(x + 2 * s * v) - fun(x - 2 * s * v))) / (12 * s)


def _check_ito_correction(sde, y0, omega, q, k=0):
    corr = sde.lie_algebra_sde(q, True)
    plain = sde.lie_algebra_sde(q, False)
    g = corr.diffusion(omega, y0)[..., k]
    Dg_g = _fd_directional(lambda o: corr.diffusion(o, y0)[..., k], omega, g)
    np.testing.assert_array_equal(corr.column(k, omega, y0), g)
    diff = corr.drift(omega, y0) - plain.drift(omega, y0)
    return diff, 0.5 * Dg_g


# q=None is the closed form; 0, 1, 2 are truncations (3 = 2 since B_3 = 0).
@pytest.mark.parametrize("q", [None, 0, 1, 2, 3])
def test_ito_correction_is_half_Dg_g_auv(auv, q):
    sde, _ = auv
    rng = np.random.default_rng(10)
    y0 = _states(7, 6)
    omega = 0.4 * rng.standard_normal((6, 6))  # |ω| < π: inside the series' radius
    diff, expected = _check_ito_correction(sde, y0, omega, q)
    # 4th-order differences with s = 1e-4: truncation ~1e-16 C, rounding ~eps/s ~ 1e-12.
    # 1e-7 relative (the brief's tolerance) still rejects any missing term, e.g. a dropped
    # ∂dexpinv part, which changes the result at O(|Ω|) ~ 0.4 relative.
    assert relerr(diff, expected) <= 1e-7
    assert np.max(np.abs(expected)) > 1e-3  # the correction is not trivially zero


def test_ito_correction_q_dependence_is_real(auv):
    """Sanity: truncations q = 0 and closed form give different corrections at Ω ≠ 0."""
    sde, _ = auv
    rng = np.random.default_rng(11)
    y0 = _states(8, 4)
    omega = 0.4 * rng.standard_normal((4, 6))
    a = sde.lie_algebra_sde(0, True).drift(omega, y0)
    b = sde.lie_algebra_sde(None, True).drift(omega, y0)
    assert relerr(a, b) > 1e-3


@pytest.mark.parametrize("q", [None, 0, 1, 2])
def test_ito_correction_at_zero_auv(auv, q):
    sde, (s0, s1) = auv
    y0 = _states(9, 5)
    zero = np.zeros((5, 6))
    corr = sde.lie_algebra_sde(q, True)
    plain = sde.lie_algebra_sde(q, False)
    diff = corr.drift(zero, y0) - plain.drift(zero, y0)
    # ½ Df_1(y0)[F_1(y0)] with f_1 = −s1·y linear: −½ s1 F_1(y0)
    expected = -0.5 * s1 * kirchhoff_field(y0, s1)
    assert relerr(diff, expected) <= 1e-14
    # and the uncorrected drift at 0 is f_0(y0) = −s0 y0
    assert relerr(plain.drift(zero, y0), -s0 * y0) <= 1e-15


@pytest.mark.parametrize("q", [None, 0, 2])
@pytest.mark.parametrize("ito", [True, False])
def test_at_zero_matches_drift_and_diffusion_at_zero(auv, q, ito):
    sde, _ = auv
    y0 = _states(12, 5)
    lie = sde.lie_algebra_sde(q, ito)
    a0, b0 = lie.at_zero(y0)
    a, b = lie.drift(np.zeros((5, 6)), y0), lie.diffusion(np.zeros((5, 6)), y0)
    assert b0.shape == b.shape == (5, 6, 1)
    assert relerr(a0, a) <= 1e-14
    assert relerr(b0, b) <= 1e-15
    assert relerr(lie.drift(np.zeros((5, 6)), y0), a) == 0
    assert relerr(lie.diffusion(np.zeros((5, 6)), y0), b) == 0


# A nonlinear SDE on SO(3): f_1 depends nonlinearly on Y, so Df_1 ≠ f_1 and the dexp part
# of ∂_Ω Λ_0 matters (for the linear AUV it enters too, but here the jvp is non-trivial).
_C = np.array([[1.0, 0.3, -0.2], [0.3, 2.0, 0.5], [-0.2, 0.5, -1.0]])


def _f1_so3(Y):
    # so(3)-valued and nonlinear: sin of the vee of the skew part of Y C
    M = Y @ _C
    return np.sin(so3.vee(M - np.swapaxes(M, -1, -2)))


def _f1_so3_jvp(Y, dY):
    M = Y @ _C
    dM = dY @ _C
    return np.cos(so3.vee(M - np.swapaxes(M, -1, -2))) * so3.vee(dM - np.swapaxes(dM, -1, -2))


def _f0_so3(Y):
    return np.stack([Y[:, 0, 1], Y[:, 2, 2] ** 2, np.cos(Y[:, 1, 0])], axis=1)


def _so3_sde(with_jvp=True):
    return ManifoldSDE(left_multiplication(so3), _f0_so3, [_f1_so3], f_jvp=[_f1_so3_jvp] if with_jvp else None)


@pytest.mark.parametrize("q", [None, 0, 1, 2])
def test_ito_correction_nonlinear_so3(q):
    from scipy.linalg import expm

    rng = np.random.default_rng(13)
    Y0 = expm(so3.hat(rng.standard_normal((6, 3))))
    omega = 0.5 * rng.standard_normal((6, 3))
    sde = _so3_sde()
    diff, expected = _check_ito_correction(sde, Y0, omega, q)
    assert relerr(diff, expected) <= 1e-7  # as for the AUV
    # at Ω = 0: ½ Df_1(Y0)[F_1(Y0)] with F_1(Y) = hat(f_1(Y)) Y
    zero = np.zeros((6, 3))
    d0 = sde.lie_algebra_sde(q, True).drift(zero, Y0) - sde.lie_algebra_sde(q, False).drift(zero, Y0)
    F1 = so3.hat(_f1_so3(Y0)) @ Y0
    assert relerr(d0, 0.5 * _f1_so3_jvp(Y0, F1)) <= 1e-14


def test_ambient_drift_nonlinear_so3():
    """F_0 + ½ F_1'F_1 with F_1' from finite differences of Y ↦ hat(f_1(Y)) Y."""
    from scipy.linalg import expm

    rng = np.random.default_rng(14)
    Y = expm(so3.hat(rng.standard_normal((6, 3))))
    F1 = lambda Z: so3.hat(_f1_so3(Z)) @ Z  # noqa: E731
    expected = so3.hat(_f0_so3(Y)) @ Y + 0.5 * _fd_directional(F1, Y, F1(Y))
    # 4th-order difference: error ~1e-12 relative; 1e-9 catches a missing term (O(1)).
    for sde in (_so3_sde(True), _so3_sde(False)):
        assert relerr(sde.ambient_drift(Y), expected) <= 1e-9


# --- Exact JVP vs the numerical fallback -----------------------------------------------------


@pytest.mark.parametrize("q", [None, 0, 2])
def test_numerical_jvp_fallback_matches_exact(auv, q):
    exact, _ = auv
    numeric = ManifoldSDE(exact.action, exact.f0, exact.f)  # f_jvp=None: finite differences
    assert numeric.f_jvp is None
    rng = np.random.default_rng(15)
    y0 = _states(16, 6)
    omega = 0.4 * rng.standard_normal((6, 6))
    for o in (omega, np.zeros_like(omega)):
        a = exact.lie_algebra_sde(q, True).drift(o, y0)
        b = numeric.lie_algebra_sde(q, True).drift(o, y0)
        # the fallback is accurate to ~eps^(2/3) on the correction term (see above);
        # 1e-8 relative on the whole drift is the brief's bound.
        assert relerr(b, a) <= 1e-8
    assert relerr(numeric.ambient_drift(y0), exact.ambient_drift(y0)) <= 1e-8


def test_nonlinear_fallback_matches_exact_jvp():
    from scipy.linalg import expm

    rng = np.random.default_rng(17)
    Y0 = expm(so3.hat(rng.standard_normal((5, 3))))
    omega = 0.5 * rng.standard_normal((5, 3))
    a = _so3_sde(True).lie_algebra_sde(None, True).drift(omega, Y0)
    b = _so3_sde(False).lie_algebra_sde(None, True).drift(omega, Y0)
    assert relerr(b, a) <= 1e-8


def test_manifold_sde_validation():
    action = se3_dual()
    f = lambda y: -y  # noqa: E731
    with pytest.raises(TypeError, match="f"):
        ManifoldSDE(action, f, f)  # a bare callable, not a sequence
    with pytest.raises(TypeError, match="f"):
        ManifoldSDE(action, f, [])
    with pytest.raises(TypeError, match="f_jvp"):
        ManifoldSDE(action, f, [f], f_jvp=[f, f])
    sde = ManifoldSDE(action, f, [f, f])
    assert sde.n_noise == 2 and sde.state_shape == (6,)


def test_user_action_without_generator_jvp_uses_finite_differences():
    # A user-built Action may omit generator_jvp: the ambient drift then differentiates
    # the generator numerically (error ~ eps^(2/3) relative, so 1e-8 is ample).
    import srkmk as sk

    exact = sk.se3_dual()
    user = sk.Action(exact.name, exact.algebra, exact.state_shape, exact.act, exact.generator)
    base = sk.auv_sde()
    numeric = sk.ManifoldSDE(user, base.f0, base.f, base.f_jvp)
    y = np.random.default_rng(3).standard_normal((5, 6))
    np.testing.assert_allclose(numeric.ambient_drift(y), base.ambient_drift(y), rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"action": "se3"}, "`action`"),
        ({"f0": 3.0}, "`f0`"),
        ({"f": ()}, "`f`"),
        ({"f": (1.0,)}, "`f`"),
        ({"f_jvp": (None,)}, "`f_jvp`"),
    ],
)
def test_manifold_sde_rejects_bad_input(kwargs, match):
    import srkmk as sk

    base = sk.auv_sde()
    args = {"action": base.action, "f0": base.f0, "f": base.f, "f_jvp": base.f_jvp, **kwargs}
    with pytest.raises(TypeError, match=match):
        sk.ManifoldSDE(**args)
