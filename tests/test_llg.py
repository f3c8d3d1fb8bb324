"""The stochastic LLG model (srkmk.models.llg) and the stochastic Heun baseline (srkmk.heun).

Joint tests: the generator of the action applied to f_k equals the equation's field as written;
the library's Itô coefficients make the Boltzmann law with ξ = 2α|h|/(σ²(1 + α²)) stationary
(and a wrong ξ not); the Langevin function and the density at their limits; |m| = 1 to rounding
for every SRKMK scheme; Heun reads srkmk's increments; Heun's strong order on sLLG is measured.
"""
from __future__ import annotations

import numpy as np
import pytest

import srkmk as sk
import srkmk.book as skb
from srkmk import heun

RNG = np.random.default_rng(20261218)
CASES = [(np.array([0.3, -0.5, 1.1]), 0.4, 0.7), (np.array([0.0, 2.0, 0.0]), 0.05, 1.3),
         (np.array([0.0, 0.0, 0.0]), 0.0, 0.2)]


def unit_vectors(n, rng=RNG):
    m = rng.normal(size=(n, 3))
    return m / np.linalg.norm(m, axis=1, keepdims=True)


def test_sphere_quadrature():
    x, w = sk.models.sphere_quadrature(10, 20)
    assert x.shape == (200, 3) and np.allclose(np.linalg.norm(x, axis=1), 1)
    assert np.sum(w) == pytest.approx(4 * np.pi, rel=1e-14)
    assert np.sum(w * x[:, 0] ** 2 * x[:, 2] ** 4) == pytest.approx(4 * np.pi / 35, rel=1e-13)


@pytest.mark.parametrize("field, alpha, sigma", CASES)
def test_generator_against_the_equation(field, alpha, sigma):
    """λ_*(f_k(m))(m) = f_k(m) × m is the field −m × u − α m × (m × u) of the equation as written."""
    sde = sk.models.llg_sde(field, alpha, sigma)
    m = unit_vectors(50)
    drift, noise = sk.models.llg_equation(m, field, alpha, sigma)
    assert np.abs(sde.vector_field(sde.f0, m) - drift).max() <= 1e-15 * (1 + np.linalg.norm(field))
    assert np.abs(sde.ambient_diffusion(m) - noise).max() <= 1e-15
    # the affine data: f_0(m) = h + α m × h, f_k(m) = σ (e_k + α m × e_k)
    assert np.allclose(sde.f0(m), field + alpha * np.cross(m, field), atol=1e-15, rtol=0)
    for k, e in enumerate(np.eye(3)):
        assert np.allclose(sde.f[k](m), sigma * (e + alpha * np.cross(m, e)), atol=1e-15, rtol=0)
    assert sde.compiled is not None and sde.action.kernel.name == "so3_left"


def test_noise_does_not_commute():
    sde = sk.models.llg_sde((0, 0, 1.0), 0.3, 0.5)
    f = [fk(np.array([[1.0, 0, 0]]))[0] for fk in sde.f]
    assert np.linalg.norm(sk.so3.bracket(f[0], f[1])) > 0.1


@pytest.mark.parametrize("field, alpha, sigma", CASES)
def test_ito_coefficients_isotropic_tangent_diffusion(field, alpha, sigma):
    """The derivation of ξ: Σ F_k F_kᵀ = σ²(1 + α²) P and ½ Σ F_k' F_k = −σ²(1 + α²) m on |m| = 1,
    checked on the library's own Itô coefficients (ambient_drift uses the action's jvp)."""
    sde = sk.models.llg_sde(field, alpha, sigma)
    m = unit_vectors(50)
    c = sigma**2 * (1 + alpha**2)
    B = sde.ambient_diffusion(m)
    P = np.eye(3) - m[:, :, None] * m[:, None, :]
    assert np.abs(B @ B.transpose(0, 2, 1) - c * P).max() <= 1e-14
    drift, _ = sk.models.llg_equation(m, field, alpha, sigma)
    assert np.abs(sde.ambient_drift(m) - (drift - c * m)).max() <= 1e-14


@pytest.mark.parametrize("field, alpha, sigma", CASES[:2])
def test_boltzmann_law_is_stationary(field, alpha, sigma):
    """∫ (L g) p dσ = 0 on S² for the generator L g = b·∇g + ½ tr(B Bᵀ ∇²g) of the library's Itô
    coefficients, p ∝ exp(ξ m·ĥ) with ξ from llg_xi, and polynomial test functions g; with a wrong
    ξ (±10%) the same integrals are far from 0."""
    sde = sk.models.llg_sde(field, alpha, sigma)
    xi = sk.models.llg_xi(alpha, field, sigma)
    u = sk.models.field_direction(field)
    x, w = sk.models.sphere_quadrature()
    b, B = sde.ambient_drift(x), sde.ambient_diffusion(x)
    D = B @ B.transpose(0, 2, 1)
    # test functions g(x) = a·x + xᵀ S x + (c·x)³ with gradient and Hessian in closed form
    residuals = {}
    for factor in (1.0, 0.9, 1.1):
        p = np.exp(factor * xi * (x @ u))
        worst = 0.0
        for trial in range(6):
            rng = np.random.default_rng(trial)
            a, S, cv = rng.normal(size=3), rng.normal(size=(3, 3)), rng.normal(size=3)
            S = S + S.T
            cx = x @ cv
            grad = a + x @ S * 2 + 3 * cx[:, None] ** 2 * cv
            hess = 2 * S + 6 * cx[:, None, None] * cv[:, None] * cv[None, :]
            Lg = np.einsum("pi,pi->p", b, grad) + 0.5 * np.einsum("pij,pij->p", D, hess)
            worst = max(worst, abs(np.sum(w * p * Lg)) / np.sum(w * p * np.abs(Lg)))
        residuals[factor] = worst
    assert residuals[1.0] <= 1e-13, residuals
    assert residuals[0.9] >= 1e-3 and residuals[1.1] >= 1e-3, residuals


def test_xi_and_sigma_are_inverse():
    for xi in (0.5, 1.0, 3.0, 10.0):
        for alpha in (0.05, 0.5, 2.0):
            field = (0.0, 1.5, -0.5)
            sigma = sk.models.llg_sigma(xi, alpha, field)
            assert sk.models.llg_xi(alpha, field, sigma) == pytest.approx(xi, rel=1e-14)
    assert sk.models.llg_xi(0.0, (0, 0, 1.0), 0.3) == 0.0 and sk.models.llg_xi(0.2, (0, 0, 0.0), 0.3) == 0.0


def test_langevin_function():
    assert sk.models.langevin(0.0) == 0.0
    for xi in (1e-8, 1e-4, 0.01, 0.1, 0.2, 0.2499):
        series = xi / 3 - xi**3 / 45 + 2 * xi**5 / 945 - xi**7 / 4725 + 2 * xi**9 / 93555
        assert sk.models.langevin(xi) == pytest.approx(series, rel=1e-15)
    # continuity at the series switch, against the closed form in extended precision
    for xi in (0.2499999, 0.25, 0.2500001, 0.3):
        ref = float(1 / np.tanh(np.longdouble(xi)) - 1 / np.longdouble(xi))
        assert sk.models.langevin(xi) == pytest.approx(ref, rel=1e-13)
    for xi in (50.0, 1e3, 1e8, 1e300):
        assert sk.models.langevin(xi) == pytest.approx(1 - 1 / xi, rel=1e-15)
    values = sk.models.langevin(np.linspace(0, 20, 2001))
    assert values.shape == (2001,) and np.all(np.diff(values) > 0) and values[-1] < 1


def test_boltzmann_density():
    z, wz = np.polynomial.legendre.leggauss(80)
    for xi in (0.0, 1e-9, 0.3, 2.0, 10.0, 40.0):
        p = sk.models.boltzmann_density(z, xi)
        assert np.sum(wz * p) == pytest.approx(1.0, rel=1e-12)
        assert np.sum(wz * z * p) == pytest.approx(sk.models.langevin(xi), abs=1e-12)
    assert sk.models.boltzmann_density(0.3, 0.0) == 0.5
    assert sk.models.boltzmann_density(0.3, 1e-12) == pytest.approx(0.5, rel=1e-11)
    assert sk.models.boltzmann_density(1.0, 1e4) == pytest.approx(1e4)       # no overflow
    assert sk.models.boltzmann_density(-1.0, 1e4) == 0.0
    assert sk.models.boltzmann_density(0.5, 2.0) == pytest.approx(2 * np.exp(1.0) / (2 * np.sinh(2.0)), rel=1e-15)


def test_functionals():
    m = unit_vectors(1000)
    field = (0.0, 3.0, 4.0)
    assert np.allclose(sk.models.Alignment(field)(m), m @ np.array([0, 0.6, 0.8]))
    edges = np.linspace(-1, 1, 11)
    H = sk.models.AlignmentHistogram(field, edges)(m)
    assert H.shape == (1000, 10) and np.all(H.sum(axis=1) == 1)
    x = m @ np.array([0, 0.6, 0.8])
    assert np.array_equal(H.sum(axis=0), np.histogram(x, edges)[0])
    edge = sk.models.AlignmentHistogram((0, 0, 1.0), edges)(np.array([[0, 0, 1.0], [0, 0, -1.0]]))
    assert edge[0, -1] == 1 and edge[1, 0] == 1


@pytest.mark.parametrize("scheme, q", [("EM", "default"), ("EM", None), ("SRI2", "default"), ("SRI2", 0),
                                       ("SRI2", 2), ("SRI2", None)])
def test_norm_is_kept_by_every_srkmk_scheme(scheme, q):
    sde = sk.models.llg_sde((0.2, 0.0, 1.0), 0.3, 0.9)
    y0 = unit_vectors(64, np.random.default_rng(5))
    traj = sk.solve(sde, y0, 4.0, 2.0**-7, sk.Solver(scheme, q=q), n_paths=64, seed=11, save_trajectory=True)
    assert traj.shape == (4 * 2**7 + 1, 64, 3)
    assert np.abs(np.linalg.norm(traj, axis=-1) - 1).max() <= 1e-12


def test_sriw1_refuses_several_noises():
    with pytest.raises(ValueError, match="SRIW1"):
        sk.solve(sk.models.llg_sde(), np.array([1.0, 0, 0]), 1.0, 0.125, sk.Solver("SRIW1"), n_paths=2)


def test_heun_uses_srkmks_increments():
    """stochastic_heun equals a hand-written Heun loop on BrownianPaths.increments, on every
    grid, and does not depend on the block size (the same ΔW whatever the Lévy-area method)."""
    sde = sk.models.llg_sde((0.0, 0.0, 1.0), 0.5, 0.8)
    x0 = np.array([1.0, 0.0, 0.0])
    for method in ("mr", "commutative"):
        brownian = sk.BrownianPaths(7, 3, 1.0, 64, seed=4, levy_area=method)
        for factor in (1, 4):
            inc = brownian.increments(factor=factor)
            y = np.tile(x0, (7, 1))
            for j in range(inc.steps):
                dW = inc.dW[:, j]
                F = lambda z: (np.cross(sde.f0(z), z), sde.ambient_diffusion(z))  # noqa: E731
                a, B = F(y)
                pred = y + a * inc.h + np.einsum("pik,pk->pi", B, dW)
                a2, B2 = F(pred)
                y = y + 0.5 * (a + a2) * inc.h + 0.5 * np.einsum("pik,pk->pi", B + B2, dW)
            got = heun.stochastic_heun(sde, x0, brownian, 64 // factor)
            assert np.abs(got - y).max() <= 1e-14, (method, factor)


def test_heun_norm():
    sde = sk.models.llg_sde((0.0, 0.0, 1.0), 0.5, 0.8)
    brownian = sk.BrownianPaths(50, 3, 2.0, 256, seed=9)
    x0 = np.array([1.0, 0.0, 0.0])
    free = heun.stochastic_heun(sde, x0, brownian, 64, save_trajectory=True)
    fixed = heun.stochastic_heun(sde, x0, brownian, 64, renormalise=True, save_trajectory=True)
    assert free.shape == fixed.shape == (65, 50, 3)
    assert np.abs(np.linalg.norm(fixed, axis=-1) - 1).max() <= 1e-15 * 4
    assert np.abs(np.linalg.norm(free, axis=-1) - 1).max() >= 1e-4


@pytest.mark.slow
def test_heun_strong_order_is_one_half_and_gsrk1_one():
    """Measured, on 200 shared paths against gSRK1 at Δ = 2^-12 (T = 1, ξ = 2): Heun with
    renormalisation 0.56 [0.53, 0.59], gSRK1 0.98 [0.95, 1.01] (seed 3). Claims ½ and 1 ± 0.1."""
    field, alpha = (0.0, 0.0, 1.0), 0.5
    sde = sk.models.llg_sde(field, alpha, sk.models.llg_sigma(2.0, alpha, field))
    x0 = np.array([1.0, 0.0, 0.0])
    ref, levels, kw = sk.Solver("SRI2"), range(3, 9), {"n_paths": 200, "seed": 3}
    res = heun.heun_convergence(sde, x0, 1.0, levels, ref, 12, **kw)
    study = sk.strong_convergence(sde, x0, 1.0, {"gSRK1": sk.Solver("SRI2")}, levels, ref, 12, **kw)
    assert skb.verdict(res.order_ci, 0.5) == "reproduces", res.order_ci
    assert skb.verdict(study.schemes["gSRK1"].order_ci, 1.0) == "reproduces", study.schemes["gSRK1"].order_ci
    # the renormalised Heun error is far above gSRK1's at the finest step
    assert res.errors[-1] > 5 * study.schemes["gSRK1"].errors[-1]


BAD = [
    (lambda: sk.models.llg_sde((0, 0, 1.0), -0.1, 0.5), "alpha"),
    (lambda: sk.models.llg_sde((0, 0, 1.0), float("nan"), 0.5), "alpha"),
    (lambda: sk.models.llg_sde((0, 0, 1.0), 0.1, 0.0), "sigma"),
    (lambda: sk.models.llg_sde((0, 0, 1.0), 0.1, -1.0), "sigma"),
    (lambda: sk.models.llg_sde((0, 1.0), 0.1, 0.5), "field"),
    (lambda: sk.models.llg_sde(np.eye(3), 0.1, 0.5), "field"),
    (lambda: sk.models.llg_sde((0, np.nan, 1.0), 0.1, 0.5), "field"),
    (lambda: sk.models.llg_sde((0, np.inf, 1.0), 0.1, 0.5), "field"),
    (lambda: sk.models.llg_xi(-1.0, (0, 0, 1.0), 0.5), "alpha"),
    (lambda: sk.models.llg_xi(0.1, (0, 0, 1.0), 0.0), "sigma"),
    (lambda: sk.models.llg_sigma(0.0, 0.1, (0, 0, 1.0)), "xi"),
    (lambda: sk.models.llg_sigma(-2.0, 0.1, (0, 0, 1.0)), "xi"),
    (lambda: sk.models.llg_sigma(np.inf, 0.1, (0, 0, 1.0)), "xi"),
    (lambda: sk.models.llg_sigma(1.0, 0.0, (0, 0, 1.0)), "alpha"),
    (lambda: sk.models.llg_sigma(1.0, 0.1, (0, 0, 0.0)), "field"),
    (lambda: sk.models.field_direction((0, 0, 0.0)), "field"),
    (lambda: sk.models.Alignment((0, 0, 0.0)), "field"),
    (lambda: sk.models.AlignmentHistogram((0, 0, 1.0), [-1, 0.5, 0.2, 1]), "edges"),
    (lambda: sk.models.langevin(-0.1), "xi"),
    (lambda: sk.models.langevin(np.nan), "xi"),
    (lambda: sk.models.boltzmann_density(0.0, -1.0), "xi"),
    (lambda: sk.models.boltzmann_density(1.5, 1.0), "x"),
    (lambda: sk.models.llg_equation(np.ones((2, 2)), (0, 0, 1.0), 0.1, 0.5), "m"),
    (lambda: heun.stochastic_heun(sk.models.llg_sde(), np.ones(3), sk.BrownianPaths(2, 3, 1.0, 8), 3), "n_steps"),
    (lambda: heun.stochastic_heun(sk.models.llg_sde(), np.ones(2), sk.BrownianPaths(2, 3, 1.0, 8)), "y0"),
    (lambda: heun.stochastic_heun(sk.models.llg_sde(), np.ones(3), sk.BrownianPaths(2, 2, 1.0, 8)), "brownian"),
    (lambda: heun.stochastic_heun(sk.models.llg_sde(), np.zeros(3), sk.BrownianPaths(2, 3, 1.0, 8), renormalise=True),
     "y0"),
    (lambda: heun.heun_convergence(sk.models.llg_sde(), np.ones(3), 1.0, [2, 3], sk.Solver("SRI2"), 3), "ref_level"),
]


@pytest.mark.parametrize("call, name", BAD, ids=[f"{i}-{n}" for i, (_, n) in enumerate(BAD)])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        call()


def test_heun_blows_up_with_a_clear_error():
    sde = sk.models.llg_sde((0.0, 0.0, 1.0), 0.5, 30.0)
    with pytest.raises(ValueError, match="NaN or inf"):
        heun.stochastic_heun(sde, np.array([1.0, 0, 0]), sk.BrownianPaths(200, 3, 8.0, 8, seed=1))
