"""The shared study record: verdict rules, the one order formatter, quadrature, merging, I_(1,0)."""
import numpy as np
import pytest

import srkmk as sk
import srkmk.book as skb
from srkmk.ensemble import Statistics
from srkmk.levy import i10
from srkmk.studies import CONTROL_CEILING, ORDER_TOLERANCE, RULES, local_slopes
from srkmk.weak import gauss_hermite_increments


@pytest.mark.parametrize("ci, claim, rule, expected", [
    ([0.95, 1.05], 1.0, "claim", "reproduces"),
    ([0.561, 0.8957], 1.0, "claim", "does not reproduce"),
    ([0.85, 0.95], 1.0, "claim", "inconclusive"),
    ([0.30, 0.60], None, "control", "control holds"),
    ([0.30, 0.60], 1.5, "control", "control holds"),
    ([0.61, 0.90], None, "control", "control fails"),
    ([0.40, 0.70], None, "control", "inconclusive"),
    ([0.95, 1.05], 1.0, "tableau", "consistent"),
    ([1.20, 1.30], 1.0, "tableau", "inconsistent"),
    ([1.05, 1.15], 1.0, "tableau", "inconclusive"),
])
def test_verdict_rules(ci, claim, rule, expected):
    assert skb.verdict(ci, claim, rule=rule) == expected
    assert expected in RULES[rule]


def test_control_ceiling_is_one_half_plus_the_tolerance():
    edge = CONTROL_CEILING + ORDER_TOLERANCE
    assert skb.verdict([0.2, edge], None, rule="control") == "control holds"
    assert skb.verdict([edge + 1e-9, 1.0], None, rule="control") == "control fails"


def test_default_rule_is_the_paper_claim_rule():
    assert skb.verdict([0.95, 1.05], 1.0) == "reproduces"


def test_format_order_is_three_decimals():
    assert skb.format_order(0.7123, [0.5614, 0.8957]) == "0.712 [0.561, 0.896]"
    assert skb.format_order(None, None) == "not resolved"


def _strong(rule):
    dt = np.array([0.5, 0.25, 0.125])
    rng = np.random.default_rng(1)
    errors = dt**0.5 * (1 + 0.05 * rng.standard_normal((200, 3)))
    return sk.SchemeConvergence.of("gEM", sk.Solver("EM"), dt, errors, rule=rule)


def test_a_study_without_a_claim_never_says_reproduces():
    res = _strong("tableau")
    study = sk.ConvergenceStudy({"gEM": res}, "exact", 200, 0, 1.0, [1, 2, 3], ref_level=3)
    assert res.verdict in RULES["tableau"]
    assert "reproduce" not in study.table()
    assert "tableau order" in study.table()
    claimed = _strong("claim")
    assert claimed.verdict == "reproduces" and claimed.order_text in study.table()


def test_strong_and_weak_records_share_one_base():
    assert issubclass(sk.ConvergenceStudy, sk.studies.StudyRecord)
    assert issubclass(sk.WeakStudy, sk.studies.StudyRecord)
    assert issubclass(sk.SchemeConvergence, sk.studies.SchemeRecord)
    assert issubclass(sk.WeakConvergence, sk.studies.SchemeRecord)


def test_noise_free_study_fits_the_finer_half_and_brackets_with_the_last_local_slope():
    dt = 2.0 ** -np.arange(6)
    err = 0.3 * dt**2 * (1 + dt)
    study = sk.noise_free_study({"s": err}, dt, {"s": 2.0}, range(6), 1.0, rule="claim")
    res = study.schemes["s"]
    assert res.order == pytest.approx(sk.fit_order(dt[3:], err[3:]))
    assert res.order_ci == sorted([res.order, float(local_slopes(dt, err)[-1])])
    assert all(res.resolved) and study.n_paths == 0
    assert res.verdict == skb.verdict(res.order_ci, 2.0)


def _constant_so3():
    c = np.array([[0.3, 0.0, 0.5], [0.0, 0.8, 0.2]])
    return sk.ManifoldSDE.affine(sk.left_multiplication(sk.so3), np.zeros((2, 3, 9)), c), c


def test_quadrature_mean_takes_ambient_solvers_and_converges_to_the_closed_form():
    from scipy.linalg import expm

    sde, c = _constant_so3()
    F0, F1 = sk.so3.hat(c[0]), sk.so3.hat(c[1])
    exact = expm(F0 + 0.5 * F1 @ F1)
    errors = [np.linalg.norm(sk.quadrature_mean(sde, sk.Solver("SRIW1", form="ambient"), np.eye(3), 1.0, n)
                             - exact) for n in (16, 32, 64)]
    assert errors[0] > errors[1] > errors[2]
    assert sk.fit_order(1.0 / np.array([16, 32, 64]), errors) == pytest.approx(2.0, abs=0.15)


def test_gauss_hermite_increments_have_the_moments_of_dw_and_i10():
    h = 0.25
    w, dW, I10 = gauss_hermite_increments(h, 20)
    assert w.sum() == pytest.approx(1.0)
    assert w @ dW[:, 0] ** 2 == pytest.approx(h)
    assert w @ I10[:, 0] ** 2 == pytest.approx(h**3 / 3)         # E I_(1,0)² = h³/3
    assert w @ (dW[:, 0] * I10[:, 0]) == pytest.approx(h**2 / 2)  # E ΔW I_(1,0) = h²/2


def test_i10_is_the_formula():
    dW, z = np.array([0.3, -0.1]), np.array([1.0, 2.0])
    np.testing.assert_array_equal(i10(0.5, dW, z), 0.5 * 0.5 * (dW + np.sqrt(0.5) * z / np.sqrt(3.0)))


def test_statistics_merge_equals_the_sum_in_any_order():
    rng = np.random.default_rng(0)
    chunks = [[Statistics.of(rng.standard_normal((5, 2))), Statistics.of(rng.standard_normal((5, 1)))]
              for _ in range(4)]
    merged = Statistics.merge(chunks)
    assert merged == Statistics.merge(chunks[::-1])
    assert merged[0] == chunks[0][0] + chunks[1][0] + chunks[2][0] + chunks[3][0]
    with pytest.raises(ValueError, match="`parts`"):
        Statistics.merge([])


def _auv_study(**kw):
    return sk.strong_convergence(sk.auv_sde(), sk.auv_initial_value(), 1.0, {"gSRK1.5": sk.Solver("SRIW1")}, [3, 4],
                                 sk.Solver("SRIW1", form="ambient"), 6, n_paths=100, seed=2022, n_bootstrap=100, **kw)


def test_strong_convergence_records_the_warnings_it_would_show():
    import warnings

    with warnings.catch_warnings(record=True) as shown:
        warnings.simplefilter("always", RuntimeWarning)
        plain = _auv_study()
    study = _auv_study(record_warnings=True)
    shown = [w for w in shown if issubclass(w.category, RuntimeWarning)]
    assert plain.warnings is None
    assert sum(study.warnings.values()) == len(shown)
    assert study.to_dict()["schemes"] == plain.to_dict()["schemes"]
    summary = study.warning_summary()
    assert "^{" not in summary
    if shown:
        assert summary.startswith(f"{len(shown)} RuntimeWarnings") and "dexp⁻¹" in summary
    else:
        assert summary == "no RuntimeWarnings"
