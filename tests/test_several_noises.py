"""Strong order with several noises (m > 1): Lévy areas, their aggregation, and SRKMK on S².

Measured with these set-ups (400 paths, h = 2^-3 … 2^-8, reference on the same paths at 2^-11,
fitted slopes with 95% bootstrap intervals):

* R², dX = A X dt + Σ B_k X dW_k with [B_1, B_2] ≠ 0, SRI2 against SRI2: 0.994 [0.972, 1.018]
  with the Mrongowius–Rößler areas; 0.503 [0.479, 0.528] with A = 0 (commutative approximation)
  and 0.484 [0.462, 0.505] with areas drawn afresh on every grid. EM: 0.494.
* S², the drifted Brownian motion of srkmk.models.sphere (m = 3), gSRK1 against ambient SRI2:
  1.005 [0.987, 1.021] with the default q = 1; 0.480 [0.457, 0.502] with q = 0 (which the
  paper's Theorem 3.2 would allow) and 0.495 [0.472, 0.517] with A = 0. gEM: 0.482.

We require ≥ 0.9 for order 1 (≥ 4 half-widths below the measured value) and ≤ 0.65 for the
negative controls (≥ 6 half-widths above their measured 0.48–0.50, and far from 1).
"""
from __future__ import annotations

import numpy as np
import pytest

import srkmk as sk

LEVELS = list(range(3, 9))
REF_LEVEL = 11
N_PATHS = 400

B1 = 0.8 * np.array([[0.0, 1.0], [0.0, 0.0]])
B2 = 0.8 * np.array([[0.0, 0.0], [1.0, 0.0]])
A = np.array([[-0.2, 0.3], [0.1, -0.1]])


def linear_sde():
    """dX = A X dt + B_1 X dW_1 + B_2 X dW_2 (Itô) on R²: f_0 = (A − ½ Σ B_k²) y, f_k = B_k y."""
    return sk.ManifoldSDE.affine(sk.translation(2), np.stack([A - 0.5 * (B1 @ B1 + B2 @ B2), B1, B2]))


def orders(sde, y0, solvers, reference, levy_area):
    study = sk.strong_convergence(sde, y0, 1.0, solvers, LEVELS, reference, REF_LEVEL,
                                  n_paths=N_PATHS, seed=1, levy_area=levy_area)
    assert study.levy_area == levy_area
    return {label: res.order for label, res in study.schemes.items()}, study


def test_noise_is_non_commutative():
    assert np.abs(B1 @ B2 - B2 @ B1).max() > 0.5


@pytest.fixture(scope="module")
def linear_orders():
    solvers = {"EM": sk.Solver("EM"), "SRI2": sk.Solver("SRI2")}
    return {method: orders(linear_sde(), np.array([1.0, 0.5]), solvers, sk.Solver("SRI2"), method)
            for method in ("mr", "commutative", "resampled")}


def test_linear_sde_order_one_with_areas(linear_orders):
    o, study = linear_orders["mr"]
    assert study.n_terms == sk.mr_terms(2, 2.0**-REF_LEVEL)
    assert o["SRI2"] >= 0.9, o
    assert abs(o["EM"] - 0.5) <= 0.1, o


@pytest.mark.parametrize("control", ["commutative", "resampled"])
def test_linear_sde_negative_controls_fall_to_one_half(linear_orders, control):
    o, _ = linear_orders[control]
    assert o["SRI2"] <= 0.65, o


@pytest.fixture(scope="module")
def sphere_orders():
    sde, x0 = sk.models.sphere_sde(1.0, 0.8), np.array([1.0, 0.0, 0.0])
    solvers = {"gSRK1": sk.Solver("SRI2"), "gSRK1 q=0": sk.Solver("SRI2", q=0), "gEM": sk.Solver("EM")}
    reference = sk.Solver("SRI2", form="ambient")
    return {method: orders(sde, x0, solvers, reference, method)[0] for method in ("mr", "commutative")}


def test_srkmk_on_the_sphere_order_one(sphere_orders):
    o = sphere_orders["mr"]
    assert o["gSRK1"] >= 0.9, o
    assert abs(o["gEM"] - 0.5) <= 0.1, o


def test_srkmk_needs_q_one_with_several_noises(sphere_orders):
    """q = 0 drops Σ [f_k, f_l] A_kl: the order falls to 1/2, as with A = 0."""
    assert sphere_orders["mr"]["gSRK1 q=0"] <= 0.65, sphere_orders["mr"]
    assert sphere_orders["commutative"]["gSRK1"] <= 0.65, sphere_orders["commutative"]


# --- invariants with m = 3 ---------------------------------------------------------------------

def test_invariants_to_rounding_with_three_noises():
    n_steps, seed = 2**10, 5
    sphere = sk.simulate(sk.models.sphere_sde(1.0, 0.8), np.array([0.0, 0.6, 0.8]), [(sk.Solver("SRI2"), n_steps)],
                         sk.BrownianPaths(4, 3, 1.0, n_steps, seed), save_trajectory=True)[0]
    assert np.abs(np.linalg.norm(sphere, axis=-1) - 1.0).max() <= 1e-12
    rng = np.random.default_rng(2)
    L = 0.5 * rng.standard_normal((4, 3, 9))
    so3 = sk.ManifoldSDE.affine(sk.left_multiplication(sk.so3), L, rng.standard_normal((4, 3)))
    Y = sk.simulate(so3, np.eye(3), [(sk.Solver("SRI2"), n_steps)], sk.BrownianPaths(4, 3, 1.0, n_steps, seed),
                    save_trajectory=True)[0]
    assert np.abs(np.swapaxes(Y, -1, -2) @ Y - np.eye(3)).max() <= 1e-12
    assert np.abs(np.linalg.det(Y) - 1.0).max() <= 1e-12
    auv = sk.simulate(sk.auv_sde(sk.auv_parameters(3)), sk.auv_initial_value(), [(sk.Solver("SRI2"), n_steps)],
                      sk.BrownianPaths(4, 3, 1.0, n_steps, seed), save_trajectory=True)[0]
    c1, c2 = sk.auv_casimirs(auv)
    assert np.abs(c1 - 2.0).max() <= 1e-12 and np.abs(c2 - 4.0).max() <= 1e-12
    for traj in (sphere, Y, auv):  # the states did move
        assert np.abs(traj[-1] - traj[0]).max() > 0.1
