"""The compiled lane step (srkmk._lanes, srkmk._lanes_matrix) against the vectorised numpy step, and the
behaviour that must not depend on which of the two runs.

Both paths evaluate the same formulas in a different order of floating-point operations
(the kernels in IEEE arithmetic, numpy with BLAS), so they agree to rounding: per step a few ulp,
propagated over 32 steps by flows with O(1) Lipschitz constants. We require 1e-13 relative.
"""
from __future__ import annotations

import builtins
import dis
import json
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from scipy.linalg import expm_frechet

import srkmk as sk
from srkmk import _jit
from srkmk import _lanes_matrix as lm
from srkmk import _lanes
from srkmk._lanes import L_SCRATCH, LANES, OUTSIDE, S_SQUARINGS, _copy, workspace
from srkmk.integrate import plan_task
from srkmk.lie import _dexpinv_coefficients
from srkmk.solver import _EMPTY3, _EMPTY4, NumpyStepper, plan_stepper

pytestmark = pytest.mark.skipif(not _jit.AVAILABLE, reason="numba is not available")


def fused_and_generic(sde, y0, solver, n_steps=32, n_paths=4, seed=3, T=0.5):
    """Final states of one block of steps through the fused kernel and through numpy."""
    path = sk.BrownianPaths(n_paths, sde.n_noise, T, n_steps, seed)
    task = plan_task(sde, y0, [(solver, n_steps)], path)
    stepper = task.steppers[0]
    assert stepper.compiled, "expected the compiled path"
    (grids,) = path.blocks(range(n_paths), n_steps, (1,), I10=stepper.uses_I10, areas=stepper.uses_iterated)
    y = task.initial_states(range(n_paths))
    fused = stepper.advance(y.copy(), grids[1])
    generic = NumpyStepper(solver, sde).advance(y.copy(), grids[1])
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


def _matrix_affine(action, m, scale, seed):
    rng = np.random.default_rng(seed)
    d, D = action.algebra.dim, int(np.prod(action.state_shape))
    L = scale * rng.standard_normal((m + 1, d, D))
    return sk.ManifoldSDE.affine(action, L, scale * rng.standard_normal((m + 1, d)))


def _sym4():
    # chapter 4's isospectral flow: f_0 = κ vee(CY − YC), f_1 = σ vee(YD − DY), linear in Y
    son, C, D = sk.so(4), np.diag([1.0, 0.5, -0.5, -1.0]), np.diag([0.0, 1.0, 0.0, -1.0])
    basis = np.eye(16).reshape(16, 4, 4)  # L_k has the columns f_k(E_j)
    L = np.stack([0.5 * son.vee(C @ basis - basis @ C).T, 0.6 * son.vee(basis @ D - D @ basis).T])
    Y0 = np.array([[1.0, 0.6, 0.3, 0.2], [0.6, 1.0, 0.4, 0.1], [0.3, 0.4, 1.0, 0.5], [0.2, 0.1, 0.5, 1.0]])
    return sk.ManifoldSDE.affine(sk.isospectral(4), L), Y0


MANIFOLDS = {
    "AUV on se(3)*": lambda: (sk.auv_sde(), sk.auv_initial_value()),
    "AUV m=2": lambda: (sk.auv_sde(sk.auv_parameters(2)), sk.auv_initial_value()),
    "S^2 m=3": lambda: (sk.models.sphere_sde(1.0, 0.8), np.array([0.6, 0.0, 0.8])),
    "SO(3) m=1": lambda: _so3_affine(1),
    "SO(3) m=3": lambda: _so3_affine(3),
    "R^4 m=1": lambda: _rn_affine(1),
    "R^4 m=2": lambda: _rn_affine(2),
    "Sym(4) m=1": _sym4,
    "Sym(3) m=2": lambda: (_matrix_affine(sk.isospectral(3), 2, 0.3, 5), np.diag([1.0, 0.2, -0.5]) + 0.1),
    "SO(4) m=2": lambda: (_matrix_affine(sk.left_multiplication(sk.so(4)), 2, 0.2, 6),
                          sk.so(4).exp(np.array([0.3, -0.2, 0.5, 0.1, 0.0, -0.4]))),
    "GL(3) on 3x2 m=1": lambda: (_matrix_affine(sk.left_multiplication(sk.gl(3), columns=2), 1, 0.3, 7),
                                 np.array([[1.0, 0.2], [-0.3, 0.8], [0.5, 0.1]])),
}


def _solvers(m, closed=True):
    schemes = ("EM", "SRI2", "SRIW1") if m == 1 else ("EM", "SRI2")
    truncations = ("default", None, 0, 1, 2, 4) if closed else ("default", 0, 1, 2, 4)
    out = [sk.Solver(s, q=q) for s in schemes for q in truncations]
    out += [sk.Solver(s, form="ambient") for s in schemes]
    out += [sk.Solver(s, ito_correction=False) for s in schemes]
    return out


@pytest.mark.parametrize("name", list(MANIFOLDS))
def test_fused_equals_generic(name):
    sde, y0 = MANIFOLDS[name]()
    worst = {}
    for solver in _solvers(sde.n_noise, sde.action.algebra.dexpinv_closed is not None):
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
        z = sk.solve(sk.models.sphere_sde(), np.array([0.0, 0.0, 1.0]), 0.25, 2.0**-4, sk.Solver("SRI2"), n_paths=3, seed=7)
        np.save(r"{out}", np.concatenate([y.ravel(), z.ravel()]))
    """).format(out=tmp_path / "nojit.npy")
    env = dict(os.environ, SRKMK_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", script], check=True, env=env, timeout=600)
    y = sk.solve(sk.auv_sde(), sk.auv_initial_value(), 0.25, 2.0**-4, sk.Solver("SRIW1"), n_paths=3, seed=7)
    z = sk.solve(sk.models.sphere_sde(), np.array([0.0, 0.0, 1.0]), 0.25, 2.0**-4, sk.Solver("SRI2"), n_paths=3, seed=7)
    np.testing.assert_allclose(np.load(tmp_path / "nojit.npy"), np.concatenate([y.ravel(), z.ravel()]),
                               rtol=0, atol=1e-13)


# --- the lane kernels (srkmk._lanes): partial lanes, chunkings, per-path flags -------------------------

@pytest.mark.parametrize("name", ["AUV on se(3)*", "S^2 m=3", "SO(3) m=1", "R^4 m=2", "Sym(4) m=1", "SO(4) m=2"])
@pytest.mark.parametrize("n_paths", [1, 7, 105])  # 105 = 64 + 41: a full lane and a partial one
def test_lanes_equal_generic_for_path_counts_off_the_lane_width(name, n_paths):
    assert n_paths % LANES  # a partial last lane (1 and 7: the only lane)
    sde, y0 = MANIFOLDS[name]()
    worst = {}
    for solver in _solvers(sde.n_noise, sde.action.algebra.dexpinv_closed is not None):
        fused, generic = fused_and_generic(sde, y0, solver, n_steps=8, n_paths=n_paths)
        worst[f"{solver.label} {solver.form} q={solver.q} ito={solver.ito_correction}"] = relerr(fused, generic)
    assert max(worst.values()) <= 1e-13, {k: f"{v:.1e}" for k, v in worst.items() if v > 1e-13}


@pytest.mark.parametrize("name, solver", [("AUV on se(3)*", sk.Solver("SRIW1")), ("AUV on se(3)*", sk.Solver("SRIW1", q=None)),
                                          ("AUV on se(3)*", sk.Solver("SRIW1", form="ambient")),
                                          ("Sym(4) m=1", sk.Solver("SRIW1"))])
def test_lanes_are_bit_identical_across_chunkings_and_workers(name, solver):
    sde, y0 = MANIFOLDS[name]()
    path = sk.BrownianPaths(1000, 1, 0.5, 64, seed=11)
    runs = [(solver, 64)]
    reference = sk.simulate(sde, y0, runs, path, chunk_paths=1000, workers=1)[0]
    for chunk, workers in ((1, 1), (7, 2), (64, 1), (64, 2), (1000, 2)):
        other = sk.simulate(sde, y0, runs, path, chunk_paths=chunk, workers=workers)[0]
        assert np.array_equal(other, reference), (chunk, workers)


def _kernel_call(sde, solver, Y, dW, I10):
    """One call of the compiled kernel of ``solver`` on given states and increments: (Y, bad, status)."""
    stepper = plan_stepper(solver, sde)
    vectors, stages, bad, status = stepper.workspace(Y.shape[0])
    stepper.kernel(*stepper.constants, 2.0**-6, Y, dW, I10, _EMPTY4, False, _EMPTY3, bad, status, vectors, stages)
    return Y, bad, status


def test_the_template_binds_exactly_its_free_names():
    # the names of _advance that are neither this module's globals nor builtins are those that
    # lane_kernel binds, and its docstring documents (TEMPLATE_NAMES)
    loaded = {i.argval for i in dis.get_instructions(_lanes._advance) if i.opname == "LOAD_GLOBAL"}
    assert loaded - set(vars(_lanes)) - set(dir(builtins)) == set(_lanes.TEMPLATE_NAMES)
    assert all(f"``{name}``" in _lanes.lane_kernel.__doc__ for name in _lanes.TEMPLATE_NAMES)


def test_a_helper_called_from_python_raises_and_python_callable_compiles_it():
    # helpers have no CPython entry point (srkmk._jit.helper): a call from Python must refuse,
    # not jump to a null pointer
    with pytest.raises(TypeError, match=r"srkmk\._lanes_matrix\._matmul is a compiled helper.*python_callable"):
        lm._matmul(np.eye(2).ravel(), np.eye(2).ravel(), np.zeros(4), 2, 2, False)
    a = np.arange(4.0 * LANES)
    out = np.zeros(4 * LANES)
    _jit.python_callable(_copy)(out, a)
    assert np.array_equal(out, a)
    assert _jit.python_callable(sk.solve) is sk.solve


@pytest.mark.parametrize("sizes", [(True, 6, 6, 1, 4), (False, 3, 3, 3, 3), (True, 6, 16, 2, 1, 4)])
def test_every_lane_of_the_workspace_starts_on_a_cache_line(sizes):
    vectors, stages = workspace(*sizes)
    lanes = list(vectors) + list(stages[:-1]) + list(stages[-1])
    for a in lanes:
        assert a.flags.c_contiguous and a.flags.writeable and not a.any()
        rows = a.reshape(-1, a.shape[-1])
        assert all(row.ctypes.data % 64 == 0 for row in rows)  # every row of a stage array too
    assert {a.dtype for a in stages[-1][:3]} == {np.dtype(np.int64)}
    # carved from one buffer: no two arrays share a byte
    spans = sorted((a.ctypes.data, a.ctypes.data + a.nbytes) for a in lanes)
    assert all(end <= start for (_, end), (start, _) in zip(spans, spans[1:]))


def test_a_lane_flags_only_its_path_outside_the_series_radius():
    P = LANES + 5
    rng = np.random.default_rng(4)
    dW = 2.0**-3 * rng.standard_normal((P, 4, 1))
    dW[LANES + 2, 1, 0] = 40.0  # |Ω| ≫ π on one path of the second (partial) lane, and dW[3] in the first
    dW[3, 2, 0] = -40.0
    Y = np.tile(sk.auv_initial_value(), (P, 1))
    _, bad, status = _kernel_call(sk.auv_sde(), sk.Solver("SRIW1", q=2), Y, dW, 0.01 * dW)
    assert np.flatnonzero(status & OUTSIDE).tolist() == [3, LANES + 2]
    assert (np.delete(bad, [3, LANES + 2]) == -1).all()  # the other paths stay finite


def test_a_non_finite_state_on_one_path_of_a_lane_names_that_path():
    sde, y0 = sk.auv_sde(), sk.auv_initial_value()
    Y0 = np.tile(y0, (10, 1))
    Y0[6] *= 1e200  # finite, but the quadratic vector fields overflow on the first step
    stepper = plan_task(sde, y0, [(sk.Solver("SRIW1"), 4)], sk.BrownianPaths(10, 1, 1.0, 4, 0)).steppers[0]
    (grids,) = sk.BrownianPaths(10, 1, 1.0, 4, 0).blocks(range(10), 4, (1,), I10=True)
    with pytest.raises(FloatingPointError, match=r"at step 1 .*path\(s\) \[6\]:"):
        stepper.advance(Y0, grids[1])


@pytest.mark.parametrize("kind", ["read-only", "broadcast", "non-contiguous", "Fortran order", "int", "float32"])
def test_advance_and_simulate_take_any_real_state_array(kind):
    sde, y0 = sk.auv_sde(), sk.auv_initial_value()
    base = np.tile(y0, (4, 1))
    arrays = {"read-only": base.copy(), "broadcast": np.broadcast_to(y0, (4, 6)),
              "non-contiguous": np.repeat(base, 2, axis=1)[:, ::2], "Fortran order": np.asfortranarray(base),
              "int": np.ones((4, 6), dtype=int), "float32": base.astype(np.float32)}
    y = arrays[kind]
    y.flags.writeable = kind not in ("read-only", "broadcast")
    expected = base if kind not in ("int", "float32") else y.astype(float)
    path = sk.BrownianPaths(4, 1, 1.0, 8, 0)
    stepper = plan_task(sde, y0, [(sk.Solver("SRIW1"), 8)], path).steppers[0]
    (grids,) = path.blocks(range(4), 8, (1,), I10=True)
    want = stepper.advance(expected.copy(), grids[1])
    assert np.array_equal(stepper.advance(y, grids[1]), want)
    assert np.array_equal(sk.simulate(sde, y, [(sk.Solver("SRIW1"), 8)], path)[0],
                          sk.simulate(sde, expected.copy(), [(sk.Solver("SRIW1"), 8)], path)[0])


@pytest.mark.cold
def test_a_cold_and_a_warm_cache_give_the_same_bits(tmp_path):
    """Kernels compiled in the process and kernels loaded from the disk cache agree bit for bit; the
    kernels compiled from one template with the same signature (se(3)* with the series, the closed
    form and ambient) are cached apart, and a warm process loads each of them."""
    script = textwrap.dedent("""
        import json, sys
        import numpy as np, srkmk as sk
        from srkmk import _lanes, _lanes_matrix
        sys.path.insert(0, r"{tests}")
        from test_fused import _sym4
        solvers = [sk.Solver("SRIW1"), sk.Solver("SRIW1", q=None), sk.Solver("SRIW1", form="ambient")]
        ys = [sk.solve(sk.auv_sde(), sk.auv_initial_value(), 0.25, 2.0**-6, s, n_paths=70, seed=5) for s in solvers]
        sym, Y0 = _sym4()  # and a kernel of srkmk._lanes_matrix
        ys.append(sk.solve(sym, Y0, 0.25, 2.0**-6, sk.Solver("SRIW1"), n_paths=70, seed=5))
        np.save(r"{out}", np.concatenate([y.ravel() for y in ys]))
        kernels = [_lanes.SE3_DUAL.kernels[v] for v in ("series", "closed", "ambient")]
        kernels.append(_lanes_matrix.ISOSPECTRAL.kernels["series"])
        print(json.dumps([sum(k.stats.cache_hits.values()) for k in kernels]))
    """)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    results, hits = [], []
    for run in ("cold", "warm"):
        out = tmp_path / f"{run}.npy"
        done = subprocess.run([sys.executable, "-c", script.format(out=out, tests=os.path.dirname(__file__))],
                              check=True, env=env, timeout=600, capture_output=True, text=True)
        results.append(np.load(out))
        hits.append(json.loads(done.stdout.strip().splitlines()[-1]))
    assert hits == [[0, 0, 0, 0], [1, 1, 1, 1]]
    here = [sk.solve(sk.auv_sde(), sk.auv_initial_value(), 0.25, 2.0**-6, s, n_paths=70, seed=5).ravel()
            for s in (sk.Solver("SRIW1"), sk.Solver("SRIW1", q=None), sk.Solver("SRIW1", form="ambient"))]
    sym, Y0 = _sym4()
    here.append(sk.solve(sym, Y0, 0.25, 2.0**-6, sk.Solver("SRIW1"), n_paths=70, seed=5).ravel())
    assert np.array_equal(results[0], results[1]) and np.array_equal(results[0], np.concatenate(here))
    # the three se(3)* kernels differ, so a kernel loaded under another's name would show
    auv = results[0][:3 * 70 * 6].reshape(3, -1)
    assert all(np.abs(auv[i] - auv[j]).max() > 1e-9 for i, j in ((0, 1), (0, 2), (1, 2)))


# --- the matrix actions (srkmk._lanes_matrix): exponential, dexp, invariants, flags ---------------

def _lane_scratch(n):
    # the lane scratch lw of the kernels' workspace for n × n matrices
    return workspace(True, n * n, n * n, 1, 1, n)[1][-1][L_SCRATCH:]


def _to_lanes(matrices):
    # (LANES, n, n) -> the flat lane layout, entry (i, j, l) at (i n + j) LANES + l
    return np.ascontiguousarray(np.moveaxis(matrices.reshape(LANES, -1), 0, -1)).ravel()


def _from_lanes(flat, n):
    return np.moveaxis(flat.reshape(n * n, LANES), -1, 0).reshape(LANES, n, n)


@pytest.mark.parametrize("n", [2, 4, 6])
def test_lane_exponential_and_its_derivative_match_scipy_at_every_scale(n):
    rng = np.random.default_rng(n)
    # norms from 1e-3 to 30: no squaring up to 8 of them
    X = rng.standard_normal((LANES, n, n)) * np.logspace(-3, 1.5, LANES)[:, None, None] / n
    H = rng.standard_normal((LANES, n, n))
    lw = _lane_scratch(n)
    E, L = np.zeros(n * n * LANES), np.zeros(n * n * LANES)
    squarings = lw[S_SQUARINGS]
    _jit.python_callable(lm._expm_frechet)(_to_lanes(X), _to_lanes(H), E, L, n, lw, squarings)
    assert squarings.max() >= 7 and squarings.min() == 0  # paths squared and paths not
    for p in range(LANES):
        want_E, want_L = expm_frechet(X[p], H[p])
        assert np.abs(_from_lanes(E, n)[p] - want_E).max() <= 1e-13 * np.abs(want_E).max()
        assert np.abs(_from_lanes(L, n)[p] - want_L).max() <= 1e-13 * np.abs(want_L).max()
    exp_alone = np.zeros_like(E)
    _jit.python_callable(lm._expm)(_to_lanes(X), exp_alone, n, lw, squarings)
    assert np.array_equal(exp_alone, E)  # one algorithm (scipy's batched expm is the less accurate
    # one here: 1.6e-13 against 3.4e-15 on the path of norm 26, against 40 digits of mpmath)


@pytest.mark.parametrize("algebra", [sk.so(4), sk.gl(3)], ids=lambda a: a.name)
def test_lane_dexp_and_series_match_the_library(algebra):
    rng = np.random.default_rng(1)
    n, d, skew = algebra.matrix_size, algebra.dim, algebra is sk.so(4)
    v, dv, h = (0.4 * rng.standard_normal((LANES, d)) for _ in range(3))
    lanes = [np.ascontiguousarray(a.T).ravel() for a in (v, dv, h)]
    lw, out, fl = _lane_scratch(n), np.zeros(d * LANES), np.zeros(LANES, dtype=np.int64)
    _jit.python_callable(lm._dexp)(skew, lanes[0], lanes[2], out, lw, lw[S_SQUARINGS])
    assert relerr(out.reshape(d, LANES).T, sk.dexp(algebra, v, h)) <= 1e-13
    coeffs = np.array(_dexpinv_coefficients(6))
    _jit.python_callable(lm._series)(skew, coeffs, lanes[0], lanes[2], out, fl, lw)
    assert relerr(out.reshape(d, LANES).T, sk.dexpinv(algebra, v, h, q=6)) <= 1e-13
    _jit.python_callable(lm._series_derivative)(skew, coeffs, lanes[0], lanes[1], lanes[2], out, fl, lw)
    assert relerr(out.reshape(d, LANES).T, sk.dexpinv_derivative(algebra, v, dv, h, q=6)) <= 1e-13
    assert not fl.any()


def test_matrix_lanes_flag_only_the_paths_outside_the_radius():
    n, son = 4, sk.so(4)
    rng = np.random.default_rng(2)
    v = 0.5 * rng.standard_normal((LANES, 6))
    v[5] *= 20.0  # ‖·‖₂ ≫ π
    v[9] = [np.pi, 0, 0, 0, 0, 0]  # on the radius: flagged (the series needs ‖·‖₂ < π)
    v[11] = [0.9 * np.pi, 0, 0, 0, 0, 0.9 * np.pi]  # ‖·‖_F > π but ‖·‖₂ = 0.9 π
    lw, fl = _lane_scratch(n), np.zeros(LANES, dtype=np.int64)
    _jit.python_callable(lm._outside)(True, n, np.ascontiguousarray(v.T).ravel(), fl, lw)
    assert np.flatnonzero(fl & OUTSIDE).tolist() == np.flatnonzero(son.norm(v) >= np.pi).tolist() == [5, 9]


def test_matrix_kernels_keep_the_invariants_to_rounding():
    # the eigenvalues on Sym(4), orthogonality and det on SO(4), over 256 steps of every scheme
    sym, Y0 = MANIFOLDS["Sym(4) m=1"]()
    so4, Q0 = MANIFOLDS["SO(4) m=2"]()
    for solver in (sk.Solver("EM"), sk.Solver("SRI2"), sk.Solver("SRIW1"), sk.Solver("SRIW1", q=0)):
        assert solver.compiled_for(sym)
        Y = sk.solve(sym, Y0, 1.0, 2.0**-8, solver, n_paths=70, seed=3)
        assert np.abs(np.linalg.eigvalsh(Y) - np.linalg.eigvalsh(Y0)).max() <= 1e-13
        assert np.abs(Y - np.swapaxes(Y, 1, 2)).max() <= 1e-13
        if solver.scheme.name != "SRIW1":
            Q = sk.solve(so4, Q0, 1.0, 2.0**-8, solver, n_paths=70, seed=3)
            assert np.abs(np.swapaxes(Q, 1, 2) @ Q - np.eye(4)).max() <= 1e-13
            assert np.abs(np.linalg.det(Q) - 1.0).max() <= 1e-13


def _sym4_rows(k, y, params, out):
    # chapter 4's maps on one row-major state: f_0 = κ vee(CY − YC), f_1 = σ vee(YD − DY), C, D diagonal
    p = 0
    for i in range(4):
        for j in range(i + 1, 4):
            if k == 0:
                out[p] = params[0] * (params[2 + i] - params[2 + j]) * y[4 * i + j]
            else:
                out[p] = params[1] * (params[6 + j] - params[6 + i]) * y[4 * i + j]
            p += 1


_sym4_rows_compiled = _jit.compile_rows(_sym4_rows)  # a row function calls compiled functions only


def _sym4_rows_jvp(k, y, dy, params, out):
    _sym4_rows_compiled(k, dy, params, out)  # the maps are linear


def test_user_row_maps_run_compiled_on_a_matrix_action():
    affine, Y0 = _sym4()
    params = np.array([0.5, 0.6, 1.0, 0.5, -0.5, -1.0, 0.0, 1.0, 0.0, -1.0])
    rows = sk.ManifoldSDE.from_rows(sk.isospectral(4), _sym4_rows, _sym4_rows_jvp, params, n_noise=1)
    Y = np.stack([Y0, Y0 + np.diag([0.3, 0.0, -0.2, 0.1])])
    assert relerr(rows.f0(Y), affine.f0(Y)) <= 1e-15 and relerr(rows.f[0](Y), affine.f[0](Y)) <= 1e-15
    fused, generic = fused_and_generic(rows, Y0, sk.Solver("SRIW1"))
    assert relerr(fused, generic) <= 1e-13
