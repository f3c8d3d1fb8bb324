"""Tests for srkmk.actions: generators, their y-derivatives, the action axiom, invariants.

Every action is checked against an independent formula: finite differences for the
generator and its Jacobian, and an explicit group-level computation (scipy's expm of the
hat matrix, the SE(3) matrix product) for the action axiom.
"""
import pickle

import numpy as np
import pytest
from scipy.linalg import expm

import srkmk
from srkmk import isospectral, left_multiplication, se3, se3_dual, so, so3, translation


def relerr(a, b):
    """max |a - b| / max(|b|, tiny): relative error in the max norm."""
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def _sym(rng, shape):
    a = rng.standard_normal(shape)
    return a + np.swapaxes(a, -1, -2)


def _rotation(rng, paths):
    return expm(so3.hat(rng.standard_normal((paths, 3))))


# One entry per action: (id, factory, function drawing a batch of states on M).
CASES = [
    ("translation3", lambda: translation(3), lambda rng, P: rng.standard_normal((P, 3))),
    ("leftmult_so3", lambda: left_multiplication(so3), _rotation),
    ("leftmult_so3_cols2", lambda: left_multiplication(so3, columns=2),
     lambda rng, P: rng.standard_normal((P, 3, 2))),
    ("leftmult_so4", lambda: left_multiplication(so(4)), lambda rng, P: expm(so(4).hat(rng.standard_normal((P, 6))))),
    ("isospectral4", lambda: isospectral(4), lambda rng, P: _sym(rng, (P, 4, 4))),
    ("se3_dual", se3_dual, lambda rng, P: rng.standard_normal((P, 6))),
]
IDS = [c[0] for c in CASES]
P = 5


@pytest.fixture(params=CASES, ids=IDS)
def case(request):
    name, factory, draw = request.param
    rng = np.random.default_rng(IDS.index(name) + 100)
    return factory(), draw, rng


def test_state_shape_and_act_shape(case):
    action, draw, rng = case
    y = draw(rng, P)
    assert y.shape[1:] == action.state_shape
    omega = 0.5 * rng.standard_normal((P, action.algebra.dim))
    assert action.act(omega, y).shape == y.shape
    assert action.generator(omega, y).shape == y.shape
    assert action.generator_jvp(omega, y, draw(rng, P)).shape == y.shape


def test_generator_is_derivative_of_action(case):
    action, draw, rng = case
    y = draw(rng, P)
    v = rng.standard_normal((P, action.algebra.dim))
    # Central difference with s = 1e-5: truncation O(s^2 |v|^3 |y|) ~ 1e-10 relative, rounding
    # O(eps/s) ~ 1e-11 (expm is accurate to a few eps); 1e-8 leaves margin but still catches
    # any sign or factor error, which would be O(1).
    s = 1e-5
    fd = (action.act(s * v, y) - action.act(-s * v, y)) / (2 * s)
    assert relerr(action.generator(v, y), fd) < 1e-8


def test_generator_jvp_is_derivative_in_y(case):
    action, draw, rng = case
    y = draw(rng, P)
    dy = draw(rng, P)  # any direction in the ambient space of the states
    v = rng.standard_normal((P, action.algebra.dim))
    s = 1e-5
    fd = (action.generator(v, y + s * dy) - action.generator(v, y - s * dy)) / (2 * s)
    # The generators here are linear in y, so the central difference is exact up to
    # rounding O(eps |y| / s) ~ 1e-11; a nonlinear mistake would be O(1).
    assert relerr(action.generator_jvp(v, y, dy), fd) < 1e-8


def test_act_zero_is_identity(case):
    action, draw, rng = case
    y = draw(rng, P)
    out = action.act(np.zeros((P, action.algebra.dim)), y)
    # exp(0) is computed as I exactly (Rodrigues, expm of 0), so equality holds to rounding.
    assert relerr(out, y) < 1e-15


# --- Action axiom against explicit group-level formulas --------------------------------


def _se3_matrix(omega):
    # independent of the library's closed-form SE(3) exponential
    return expm(se3.hat(omega))


def _se3_dual_apply(G, y):
    """Λ((R, r), (π, p)) = (Rπ + r × Rp, Rp), written out directly (chapter 4,
    notebooks/04_examples_sym_se3star.ipynb, "The dual se(3)* of the Euclidean algebra")."""
    R, r = G[..., :3, :3], G[..., :3, 3]
    Rpi = np.einsum("pij,pj->pi", R, y[:, :3])
    Rp = np.einsum("pij,pj->pi", R, y[:, 3:])
    return np.concatenate([Rpi + np.cross(r, Rp), Rp], axis=-1)


def _explicit(name, omega, y):
    """The action of exp(Ω) on y from matrices, independently of srkmk.actions."""
    if name == "translation3":
        return y + omega
    if name.startswith("leftmult_so3"):
        return expm(so3.hat(omega)) @ y
    if name == "leftmult_so4":
        return expm(so(4).hat(omega)) @ y
    if name == "isospectral4":
        Q = expm(so(4).hat(omega))
        return Q @ y @ np.swapaxes(Q, -1, -2)
    if name == "se3_dual":
        return _se3_dual_apply(_se3_matrix(omega), y)
    raise AssertionError(name)


def _explicit_product(name, o1, o2, y):
    """Action of exp(Ω1) exp(Ω2) on y, with the group product done on matrices."""
    if name == "translation3":
        return y + o1 + o2
    if name.startswith("leftmult_so3"):
        return expm(so3.hat(o1)) @ expm(so3.hat(o2)) @ y
    if name == "leftmult_so4":
        return expm(so(4).hat(o1)) @ expm(so(4).hat(o2)) @ y
    if name == "isospectral4":
        Q = expm(so(4).hat(o1)) @ expm(so(4).hat(o2))
        return Q @ y @ np.swapaxes(Q, -1, -2)
    if name == "se3_dual":
        return _se3_dual_apply(_se3_matrix(o1) @ _se3_matrix(o2), y)
    raise AssertionError(name)


@pytest.mark.parametrize("name", IDS)
def test_act_matches_explicit_group_action(name):
    action, draw = dict((c[0], (c[1](), c[2])) for c in CASES)[name]
    rng = np.random.default_rng(7)
    y = draw(rng, P)
    omega = rng.standard_normal((P, action.algebra.dim))  # |Ω| ~ 1-2: well beyond small angles
    # Both sides are exponentials computed to a few eps and one or two products: 1e-13.
    assert relerr(action.act(omega, y), _explicit(name, omega, y)) < 1e-13


@pytest.mark.parametrize("name", IDS)
def test_action_axiom(name):
    action, draw = dict((c[0], (c[1](), c[2])) for c in CASES)[name]
    rng = np.random.default_rng(11)
    y = draw(rng, P)
    o1 = rng.standard_normal((P, action.algebra.dim))
    o2 = rng.standard_normal((P, action.algebra.dim))
    lhs = action.act(o1, action.act(o2, y))
    # A right action or a wrong composition order would give an O(1) mismatch for these
    # non-commuting Ω1, Ω2; rounding of two exponentials and products is ~1e-15.
    assert relerr(lhs, _explicit_product(name, o1, o2, y)) < 1e-13
    if name != "translation3":
        # The order matters: Λ(exp Ω2 exp Ω1) is different, so the test can tell.
        assert relerr(lhs, _explicit_product(name, o2, o1, y)) > 1e-3


def test_se3_dual_generator_formula():
    """λ_*(ω, u)(π, p) = (ω×π + u×p, ω×p), written out with numpy.cross (chapter 4,
    notebooks/04_examples_sym_se3star.ipynb, "The dual se(3)* of the Euclidean algebra")."""
    rng = np.random.default_rng(3)
    v, y = rng.standard_normal((P, 6)), rng.standard_normal((P, 6))
    w, u, pi, p = v[:, :3], v[:, 3:], y[:, :3], y[:, 3:]
    expected = np.concatenate([np.cross(w, pi) + np.cross(u, p), np.cross(w, p)], axis=1)
    assert relerr(se3_dual().generator(v, y), expected) < 1e-15


# --- Invariants after many random steps ---------------------------------------------------

N_STEPS = 10_000
PATHS = 4


def _random_walk(action, y, rng, n_steps, scale=0.3):
    for _ in range(n_steps):
        y = action.act(scale * rng.standard_normal((y.shape[0], action.algebra.dim)), y)
    return y


def test_so3_invariants_after_many_steps():
    rng = np.random.default_rng(2024)
    action = left_multiplication(so3)
    Y = _random_walk(action, _rotation(rng, PATHS), rng, N_STEPS)
    # Each step loses O(eps) orthogonality; 1e4 steps accumulate at most ~1e4 eps = 2e-12 in
    # the worst case, typically ~sqrt(1e4) eps; measured 2e-14. 1e-12 is the brief's bound.
    orth = np.linalg.norm(np.swapaxes(Y, -1, -2) @ Y - np.eye(3), axis=(1, 2))
    assert orth.max() <= 1e-12
    assert np.abs(np.linalg.det(Y) - 1.0).max() <= 1e-12


def _sym4_eigen_drift(n_steps):
    rng = np.random.default_rng(99)
    action = isospectral(4)
    Y0 = _sym(rng, (PATHS, 4, 4))
    Y = _random_walk(action, Y0, rng, n_steps)
    ev0, ev = np.linalg.eigvalsh(Y0), np.linalg.eigvalsh(Y)
    # relative to the spectral radius: eigenvalues are perturbed by ~eps ||Y|| per step.
    return np.abs(ev - ev0).max() / np.abs(ev0).max(), np.abs(Y - np.swapaxes(Y, -1, -2)).max()


def test_sym4_eigenvalues_after_many_steps():
    # Measured 1e-14 at 1e4 steps; the brief's 1e-12 bound (see the SO(3) test for the
    # accumulation argument). ~3 s: scipy expm per batched call.
    drift, asym = _sym4_eigen_drift(N_STEPS)
    assert drift <= 1e-12
    assert asym <= 1e-12


def test_se3_dual_casimirs_after_many_steps():
    rng = np.random.default_rng(5)
    action = se3_dual()
    y0 = rng.standard_normal((PATHS, 6))
    y = _random_walk(action, y0, rng, N_STEPS)
    c1_0, c2_0 = srkmk.auv_casimirs(y0)
    c1, c2 = srkmk.auv_casimirs(y)
    pi_norm, p_norm = np.linalg.norm(y[:, :3], axis=1), np.linalg.norm(y[:, 3:], axis=1)
    # π random-walks to |π| ~ 10-50 under the translations, so π·p is computed with
    # cancellation; its rounding error scales with |π||p| (the dot product's condition),
    # so the relative error is measured against that (measured ~1e-14).
    assert np.max(np.abs(c1 - c1_0) / (pi_norm * p_norm)) <= 1e-12
    assert np.max(np.abs(c2 - c2_0) / p_norm**2) <= 1e-12
    # and the state did move a lot, so the invariance is not trivial
    assert np.min(pi_norm / np.linalg.norm(y0[:, :3], axis=1)) > 2


def test_each_built_in_action_holds_the_compiled_record_that_fits_it():
    # the record of a compiled action (srkmk._lanes.LaneAction) says which algebra and states it takes
    expected = {"translation": translation(3), "so3_left": left_multiplication(so3, columns=2),
                "se3_dual": se3_dual(), "so_left": left_multiplication(so(4)),
                "gl_left": left_multiplication(srkmk.gl(3), columns=2), "isospectral": isospectral(3)}
    for name, action in expected.items():
        assert action.kernel.name == name and action.kernel.fits(action.algebra, action.state_shape)
        assert pickle.loads(pickle.dumps(action.kernel)) is action.kernel  # by name, not its compiled functions
    assert srkmk.rotation().kernel is expected["so3_left"].kernel
    assert left_multiplication(se3).kernel is None
    rotation = srkmk.rotation()
    with pytest.raises(ValueError, match="`kernel` must be the compiled implementation"):
        srkmk.Action("rotation with se(3)*'s kernel", so3, (3,), rotation.act, rotation.generator,
                     kernel=se3_dual().kernel)
