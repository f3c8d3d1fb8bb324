"""The fused, compiled step (srkmk._fused) against the vectorised numpy step, and the
behaviour that must not depend on which of the two runs.

Both paths evaluate the same formulas in a different order of floating-point operations
(and the kernels contract multiply-adds), so they agree to rounding: per step a few ulp,
propagated over 32 steps by flows with O(1) Lipschitz constants. We require 1e-13 relative.
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import srkmk as sk
from srkmk import _jit
from srkmk.integrate import plan_task

pytestmark = pytest.mark.skipif(not _jit.AVAILABLE, reason="numba is not available")


def fused_and_generic(sde, y0, solver, n_steps=32, n_paths=4, seed=3, T=0.5):
    """Final states of one block of steps through the fused kernel and through numpy."""
    path = sk.BrownianPaths(n_paths, sde.n_noise, T, n_steps, seed)
    task = plan_task(sde, y0, [(solver, n_steps)], path)
    stepper = task.steppers[0]
    assert stepper.fused is not None, "expected the compiled path"
    (grids,) = path.blocks(range(n_paths), n_steps, (1,), I10=stepper.uses_I10, areas=stepper.uses_iterated)
    y = task.initial_states(range(n_paths))
    fused = stepper.advance(y.copy(), grids[1])
    stepper.fused = None
    generic = stepper.advance(y.copy(), grids[1])
    return fused, generic


def relerr(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def _so3_affine(m, seed=0):
    rng = np.random.default_rng(seed)
    L = 0.3 * rng.standard_normal((m + 1, 3, 9))
    c = 0.5 * rng.standard_normal((m + 1, 3))
    return sk.ManifoldSDE.affine(sk.left_multiplication(sk.so3), L, c), sk.so3.exp(np.array([0.3, -0.2, 0.5]))


def _rn_affine(m, seed=1):
    rng = np.random.default_rng(seed)
    L = 0.3 * rng.standard_normal((m + 1, 4, 4))
    return sk.ManifoldSDE.affine(sk.translation(4), L, 0.5 * rng.standard_normal((m + 1, 4))), np.ones(4)


MANIFOLDS = {
    "AUV on se(3)*": lambda: (sk.auv_sde(), sk.auv_initial_value()),
    "AUV m=2": lambda: (sk.auv_sde(sk.auv_parameters(2)), sk.auv_initial_value()),
    "S^2 m=3": lambda: (sk.sphere_sde(1.0, 0.8), np.array([0.6, 0.0, 0.8])),
    "SO(3) m=1": lambda: _so3_affine(1),
    "SO(3) m=3": lambda: _so3_affine(3),
    "R^4 m=1": lambda: _rn_affine(1),
    "R^4 m=2": lambda: _rn_affine(2),
}


def _solvers(m):
    schemes = ("EM", "SRI2", "SRIW1") if m == 1 else ("EM", "SRI2")
    out = [sk.Solver(s, q=q) for s in schemes for q in ("default", None, 0, 1, 2, 4)]
    out += [sk.Solver(s, form="ambient") for s in schemes]
    out += [sk.Solver(s, ito_correction=False) for s in schemes]
    return out


@pytest.mark.parametrize("name", list(MANIFOLDS))
def test_fused_equals_generic(name):
    sde, y0 = MANIFOLDS[name]()
    worst = {}
    for solver in _solvers(sde.n_noise):
        fused, generic = fused_and_generic(sde, y0, solver)
        key = f"{solver.label} {solver.form} q={solver.q} ito={solver.ito_correction}"
        worst[key] = relerr(fused, generic)
        assert np.abs(generic - generic[0]).max() > 1e-3  # the paths did move apart
    assert max(worst.values()) <= 1e-13, {k: f"{v:.1e}" for k, v in worst.items() if v > 1e-13}


# --- user row maps on the compiled path ---------------------------------------------------------

def _attitude_rows(k, y, params, out):
    # f_0(Y) = ω0 + κ (Y e3) × e3, f_1(Y) = σ (c + Y e1), Y row-major in y (chapter 3's attitude model)
    if k == 0:
        b0, b1, b2 = y[2], y[5], y[8]  # Y e3
        out[0] = params[0] + params[3] * b1
        out[1] = params[1] - params[3] * b0
        out[2] = params[2]
    else:
        out[0] = params[4] * (params[5] + y[0])
        out[1] = params[4] * (params[6] + y[3])
        out[2] = params[4] * (params[7] + y[6])


def _attitude_jvp(k, y, dy, params, out):
    if k == 0:
        out[0] = params[3] * dy[5]
        out[1] = -params[3] * dy[2]
        out[2] = 0.0
    else:
        out[0], out[1], out[2] = params[4] * dy[0], params[4] * dy[3], params[4] * dy[6]


def test_user_row_maps_compiled_equal_their_numpy_evaluation():
    params = np.array([0.3, 0.0, 0.2, 1.0, 0.8, 0.0, 0.5, 0.0])
    sde = sk.ManifoldSDE.from_rows(sk.left_multiplication(sk.so3), _attitude_rows, _attitude_jvp, params, n_noise=1)
    Y0 = sk.so3.exp(np.array([0.4, -0.9, 0.3]))
    e1, e3 = np.eye(3)[0], np.eye(3)[2]
    Y = np.stack([Y0, sk.so3.exp(np.array([0.1, 0.2, -0.3]))])
    np.testing.assert_allclose(sde.f0(Y), params[:3] + np.cross(Y @ e3, e3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(sde.f[0](Y), 0.8 * (params[5:8] + Y @ e1), rtol=0, atol=1e-15)
    for solver in (sk.Solver("SRIW1"), sk.Solver("SRI2", form="ambient")):  # each compiles once (~5 s)
        fused, generic = fused_and_generic(sde, Y0, solver)
        assert relerr(fused, generic) <= 1e-13, solver


# --- the same policies on both paths --------------------------------------------------------------

def _blow_up_sde():
    # dy = y² dt on R (f_1 small): explodes before t = 1/y0 = 0.5
    L = np.zeros((2, 1, 1))
    L[1, 0, 0] = 1e-3
    base = sk.ManifoldSDE.affine(sk.translation(1), L)
    return sk.ManifoldSDE(base.action, lambda y: y * y, base.f, base.f_jvp)


def test_nonfinite_states_raise_with_step_and_paths():
    sde = _blow_up_sde()  # generic path (the drift is a numpy map)
    with pytest.raises(FloatingPointError, match=r"gEM \(EM, q = 0\) became NaN or inf at step \d+ .*path\(s\) \[0, 1, 2\]"):
        sk.solve(sde, np.array([2.0]), 1.0, 2.0**-6, sk.Solver("EM"), n_paths=3, chunk_paths=3)
    L = np.zeros((2, 1, 1))
    L[0, 0, 0], L[1, 0, 0] = 2000.0, 1e-3  # dy = 2000 y dt: SRI2 grows y ~1e6-fold a step of 0.5
    compiled = sk.ManifoldSDE.affine(sk.translation(1), L)
    with pytest.raises(FloatingPointError, match=r"at step \d+ \(t = .*path\(s\) \[0, 1\]"):
        sk.solve(compiled, np.array([1.0]), 64.0, 0.5, sk.Solver("SRI2"), n_paths=2, chunk_paths=2)


def test_series_outside_radius_warns_and_closed_form_at_2pi_raises():
    sde, y0 = sk.auv_sde(), sk.auv_initial_value()
    with pytest.warns(RuntimeWarning, match="outside its convergence radius"):
        sk.solve(sde, y0, 4.0, 2.0, sk.Solver("SRIW1", q=2), n_paths=8, seed=0)
    # a constant generator of length 2π: the first stage of gSRK1 sits at |ω| = 2π
    L = np.zeros((2, 3, 3))
    c = np.zeros((2, 3))
    c[0] = [2 * np.pi, 0.0, 0.0]
    sde = sk.ManifoldSDE.affine(sk.rotation(), L, c)
    with pytest.raises(ValueError, match="singular"):
        sk.solve(sde, np.array([0.0, 0.0, 1.0]), 1.0, 1.0, sk.Solver("SRI2", q=None), n_paths=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sk.solve(sde, np.array([0.0, 0.0, 1.0]), 1.0, 0.5, sk.Solver("SRI2", q=None), n_paths=1)


def test_no_jit_fallback_runs_and_agrees(tmp_path):
    """With SRKMK_DISABLE_JIT=1 the kernels run as Python and the numpy path is used."""
    script = textwrap.dedent("""
        import numpy as np, srkmk as sk
        from srkmk import _jit
        assert not _jit.AVAILABLE
        y = sk.solve(sk.auv_sde(), sk.auv_initial_value(), 0.25, 2.0**-4, sk.Solver("SRIW1"), n_paths=3, seed=7)
        z = sk.solve(sk.sphere_sde(), np.array([0.0, 0.0, 1.0]), 0.25, 2.0**-4, sk.Solver("SRI2"), n_paths=3, seed=7)
        np.save(r"{out}", np.concatenate([y.ravel(), z.ravel()]))
    """).format(out=tmp_path / "nojit.npy")
    env = dict(os.environ, SRKMK_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", script], check=True, env=env, timeout=600)
    y = sk.solve(sk.auv_sde(), sk.auv_initial_value(), 0.25, 2.0**-4, sk.Solver("SRIW1"), n_paths=3, seed=7)
    z = sk.solve(sk.sphere_sde(), np.array([0.0, 0.0, 1.0]), 0.25, 2.0**-4, sk.Solver("SRI2"), n_paths=3, seed=7)
    np.testing.assert_allclose(np.load(tmp_path / "nojit.npy"), np.concatenate([y.ravel(), z.ravel()]),
                               rtol=0, atol=1e-13)
