"""Tests for srkmk.integrate: the SRKMK step (Algorithm 3.1) and the driver on the manifolds
of Sec. 2.4: exactness for commuting constant generators on SO(3), reduction to plain SRK
on Rⁿ, and isospectrality on Sym(n)."""
import numpy as np
import pytest
from scipy.linalg import expm

import srkmk
import srkmk as sk
from srkmk import BrownianPaths, ManifoldSDE, Solver, isospectral, left_multiplication, simulate, so, so3, translation

SCHEMES = ["EM", "SRI2", "SRIW1"]


def relerr(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


# --- SO(3) with constant commuting generators: SRKMK is exact ----------------------------------
# (chapter 3, notebooks/03_examples_rn_so3.ipynb, "An exactly solvable case: constant, commuting
# coefficients")

AXIS = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
ALPHA, BETA = 0.7, 1.3


def _constant_sde():
    def f0(y):
        return np.broadcast_to(ALPHA * AXIS, (y.shape[0], 3)).copy()

    def f1(y):
        return np.broadcast_to(BETA * AXIS, (y.shape[0], 3)).copy()

    return ManifoldSDE(left_multiplication(so3), f0, [f1], f_jvp=[lambda y, dy: np.zeros((y.shape[0], 3))])


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("q", ["default", None, 0, 2])
def test_so3_commuting_constant_generators_exact(scheme, q):
    T, n_steps, n_paths, seed = 1.0, 2**5, 3, 42
    rng = np.random.default_rng(0)
    y0 = expm(so3.hat(rng.standard_normal(3)))
    sde = _constant_sde()
    path = BrownianPaths(n_paths, 1, T, n_steps, seed)
    (yT,) = simulate(sde, y0, [(Solver(scheme, q=q), n_steps)], path)
    W_T = path.increments().dW.sum(axis=1)  # (paths, 1)
    exact = expm(so3.hat(ALPHA * T * AXIS + BETA * W_T * AXIS)) @ y0
    # All brackets vanish, so each step is exactly exp(α n h + β n ΔW) (the SRI weights sum
    # to 1 for a, to 1 for ΔW and to 0 for the other noise terms): only rounding of 32
    # Rodrigues products and of the summed exponent remains, ~1e-15.
    assert np.abs(yT - exact).max() <= 1e-12
    orth = np.abs(np.swapaxes(yT, -1, -2) @ yT - np.eye(3)).max()
    assert orth <= 1e-12
    assert np.abs(np.linalg.det(yT) - 1.0).max() <= 1e-12


def test_so3_exactness_is_not_trivial():
    """The check above has teeth: the ambient SRK in R^9 is not exact for this problem."""
    T, n_steps, n_paths, seed = 1.0, 2**5, 3, 42
    rng = np.random.default_rng(0)
    y0 = expm(so3.hat(rng.standard_normal(3)))
    path = BrownianPaths(n_paths, 1, T, n_steps, seed)
    (yT,) = simulate(_constant_sde(), y0, [(Solver("SRI2", form="ambient"), n_steps)], path)
    exact = expm(so3.hat(ALPHA * T * AXIS + BETA * path.increments().dW.sum(axis=1) * AXIS)) @ y0
    # order-1 scheme at h = 2^-5: error ~h ~ 1e-2 to 1e-3, far above rounding
    assert np.abs(yT - exact).max() > 1e-6


# --- Rⁿ by translation: SRKMK is plain SRK ------------------------------------------------------
# (chapter 3, notebooks/03_examples_rn_so3.ipynb, "Rⁿ acted on by translation")

_A = np.array([[0.3, -1.0, 0.2], [0.5, 0.1, -0.4], [-0.2, 0.6, 0.3]])


def _rn_f0(y):
    # y @ _A.T written out elementwise: BLAS matmul may round differently for different batch
    # sizes, which would make the chunking test below fail for reasons outside srkmk.
    Ay = sum(y[:, j, None] * _A[:, j] for j in range(3))
    return np.sin(Ay) - 0.5 * y


def _rn_f1(y):
    return 0.4 * np.cos(y) + 0.2 * y[:, ::-1] ** 2 / (1 + y * y)


def _rn_f1_jvp(y, dy):
    d = -0.4 * np.sin(y) * dy
    r = y[:, ::-1]
    dr = dy[:, ::-1]
    d += 0.2 * (2 * r * dr / (1 + y * y) - r * r * 2 * y * dy / (1 + y * y) ** 2)
    return d


def _rn_f2(y):
    return 0.3 * np.tanh(y)


def test_rn_jvp_helper_is_right():
    rng = np.random.default_rng(5)
    y, v = rng.standard_normal((6, 3)), rng.standard_normal((6, 3))
    s = 1e-6
    fd = (_rn_f1(y + s * v) - _rn_f1(y - s * v)) / (2 * s)
    assert relerr(_rn_f1_jvp(y, v), fd) < 1e-8  # central difference, error ~s^2 + eps/s


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("q", ["default", None])
@pytest.mark.parametrize("with_jvp", [True, False])
def test_rn_srkmk_equals_ambient_srk(scheme, q, with_jvp):
    sde = ManifoldSDE(translation(3), _rn_f0, [_rn_f1], f_jvp=[_rn_f1_jvp] if with_jvp else None)
    y0 = np.array([0.3, -0.8, 1.1])
    runs = [(Solver(scheme, q=q), 2**6), (Solver(scheme, form="ambient"), 2**6)]
    a, b = simulate(sde, y0, runs, BrownianPaths(8, 1, 1.0, 2**6, seed=3), save_trajectory=True)
    # Same arithmetic up to association (0 + Ω then y + Ω, vs y + ...); per-step rounding
    # differences ~eps are propagated by a Lipschitz-O(1) flow over T = 1: 1e-13 relative
    # (measured ~1.5e-15). A missing Itô correction would differ by O(h) ~ 1e-2.
    # Without f_jvp the correction uses central differences, whose rounding error
    # (~eps^(2/3) relative, ~1e-11 of the ~0.1-sized correction) is not a smooth function of
    # y: inputs differing by one ulp give derivatives differing by ~eps|y|/step ~ 1e-11, times
    # h/2 per step, over 64 steps: up to ~1e-12 (measured 1.3e-13), so 1e-11 there.
    assert relerr(a, b) <= (1e-13 if with_jvp else 1e-11)


@pytest.mark.parametrize("scheme", ["EM", "SRI2"])
def test_rn_two_noises(scheme):
    """EM and SRI2 handle m = 2 noises; SRKMK on translation still equals the ambient form."""
    sde = ManifoldSDE(translation(3), _rn_f0, [_rn_f1, _rn_f2])
    y0 = np.array([0.3, -0.8, 1.1])
    runs = [(Solver(scheme), 64), (Solver(scheme, form="ambient"), 64)]
    a, b = simulate(sde, y0, runs, BrownianPaths(8, 2, 1.0, 64, seed=4))
    assert relerr(a, b) <= 1e-11  # no f_jvp: finite differences, as above


# --- Sym(n): isospectral flow with nonlinear so(n)-valued generators ---------------------------
# (chapter 4, notebooks/04_examples_sym_se3star.ipynb, "Isospectral flows on Sym(n)")

N = 4
_CM = np.diag([1.0, -0.5, 0.8, 2.0]) + 0.3 * np.ones((N, N))
_DM = np.array([[0.0, 1.0, 0.0, 0.5], [1.0, 0.0, -1.0, 0.0], [0.0, -1.0, 0.0, 0.3], [0.5, 0.0, 0.3, 0.0]])


def _comm_vee(Y, M):
    # Y, M symmetric => Y M − M Y is skew, an element of so(n)
    return so(N).vee(Y @ M - M @ Y)


def _sym_f0(Y):
    return _comm_vee(Y @ Y, _DM) * 0.3  # quadratic in Y


def _sym_f1(Y):
    return 0.5 * np.tanh(_comm_vee(Y, _CM))  # smooth and nonlinear


def _sym_sde():
    return ManifoldSDE(isospectral(N), _sym_f0, [_sym_f1])  # no jvp: numerical fallback


def _eig_drift(traj):
    ev = np.linalg.eigvalsh(traj)  # (steps+1, paths, N)
    return np.abs(ev - ev[0]).max() / np.abs(ev[0]).max()


@pytest.fixture(scope="module")
def sym_runs():
    rng = np.random.default_rng(8)
    Y0 = rng.standard_normal((3, N, N))
    Y0 = 0.5 * (Y0 + np.swapaxes(Y0, -1, -2))
    runs = [(Solver(s), 2**6) for s in SCHEMES] + [(Solver("SRI2", form="ambient"), 2**6)]
    trajs = simulate(_sym_sde(), Y0, runs, BrownianPaths(3, 1, 1.0, 2**6, seed=9), save_trajectory=True)
    return dict(zip(SCHEMES + ["ambient"], trajs))


@pytest.mark.parametrize("scheme", SCHEMES)
def test_sym_srkmk_preserves_eigenvalues(sym_runs, scheme):
    traj = sym_runs[scheme]
    assert traj.shape == (2**6 + 1, 3, N, N)
    # Every step is an orthogonal conjugation; rounding ~eps per step over 64 steps.
    assert _eig_drift(traj) <= 1e-12
    assert np.abs(traj - np.swapaxes(traj, -1, -2)).max() <= 1e-12
    # and the matrices did move, so this is not trivially true
    assert np.abs(traj[-1] - traj[0]).max() > 1e-2


def test_sym_ambient_srk_does_not_preserve_eigenvalues(sym_runs):
    # the ambient scheme's local error is not tangent to the isospectral orbit: O(h) drift
    assert _eig_drift(sym_runs["ambient"]) >= 1e-8


def test_sym_closed_form_unavailable_for_so_n():
    with pytest.raises(ValueError, match="closed"):
        simulate(_sym_sde(), np.eye(N), [(Solver("SRI2", q=None), 4)], BrownianPaths(1, 1, 1.0, 4))


# --- Driver properties ------------------------------------------------------------------------


def test_results_do_not_depend_on_chunking():
    sde = ManifoldSDE(translation(3), _rn_f0, [_rn_f1], f_jvp=[_rn_f1_jvp])
    y0 = np.array([0.3, -0.8, 1.1])
    runs = [(Solver("SRIW1"), 16), (Solver("SRIW1"), 64)]
    path = BrownianPaths(7, 1, 1.0, 64, seed=1)
    a = simulate(sde, y0, runs, path, chunk_paths=7)
    b = simulate(sde, y0, runs, path, chunk_paths=3, workers=2)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("n_noise, budget", [(1, 2**13), (3, 2**15)])
def test_results_do_not_depend_on_the_block_size(monkeypatch, n_noise, budget):
    # the increments are drawn and aggregated block by block in time; any block budget gives
    # the same bits, for several grids at once and with Lévy areas (m = 3)
    from srkmk import integrate

    if n_noise == 1:
        sde, y0 = sk.auv_sde(), sk.auv_initial_value()
        runs = [(Solver("SRIW1"), 64), (Solver("SRI2"), 16), (Solver("SRIW1", form="ambient"), 4)]
    else:
        sde, y0 = sk.models.sphere_sde(1.0, 0.8), np.array([0.0, 0.0, 1.0])
        runs = [(Solver("SRI2"), 64), (Solver("SRI2"), 8)]
    path = BrownianPaths(70, n_noise, 1.0, 64, seed=3)
    results, blocks = [], []
    original = integrate.block_steps
    for doubles in (2**23, budget, 1):
        monkeypatch.setattr(integrate, "block_steps", lambda *a, doubles=doubles: original(*a, budget=doubles))
        blocks.append(integrate.plan_task(sde, y0, runs, path).block)
        results.append(simulate(sde, y0, runs, path))
    coarsest = 64 // min(steps for _, steps in runs)  # the smallest block: one coarse step
    assert blocks[0] == 64 > blocks[1] > blocks[2] == coarsest, blocks
    for other in results[1:]:
        for x, y in zip(results[0], other):
            assert np.array_equal(x, y)


def test_solve_matches_simulate():
    sde = ManifoldSDE(translation(3), _rn_f0, [_rn_f1], f_jvp=[_rn_f1_jvp])
    y0 = np.array([0.3, -0.8, 1.1])
    a = srkmk.solve(sde, y0, 1.0, 2.0**-5, Solver("SRI2"), n_paths=4, seed=2)
    (b,) = simulate(sde, y0, [(Solver("SRI2"), 32)], BrownianPaths(4, 1, 1.0, 32, seed=2))
    assert np.array_equal(a, b)


def test_blow_up_is_reported_for_the_first_failing_chunk_whatever_the_threads():
    # Ambient SRK1 on the three-noise vehicle blows up at h = 1/8 on several paths. The error
    # must name the same step and paths serially and on threads, whichever chunk finishes first.
    sde = sk.auv_sde(sk.auv_parameters(n_noise=3))
    path = sk.BrownianPaths(240, 3, 1.0, 8, seed=7)
    messages = set()
    for workers in (1, 2, 2, 2):
        with pytest.raises(FloatingPointError) as raised:
            sk.simulate(sde, sk.auv_initial_value(), [(sk.Solver("SRI2", form="ambient"), 8)], path,
                        chunk_paths=16, workers=workers)
        messages.add(str(raised.value))
    assert len(messages) == 1, messages
