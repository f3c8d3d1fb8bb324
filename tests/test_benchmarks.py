"""The numpy baselines of the benchmark solve the same equation with the same scheme as srkmk:
on the same increments they agree with srkmk's ambient solvers to rounding. (The benchmark
itself is run with ``python -m srkmk.bench``; no timing is asserted here.)"""
import numpy as np
import pytest

import srkmk as sk
from srkmk.bench.__main__ import numpy_auv


@pytest.mark.parametrize("scheme", ["EM", "SRI2", "SRIW1"])
def test_numpy_baseline_is_the_same_scheme(scheme):
    n_paths, n_steps = 5, 2**7
    path = sk.BrownianPaths(n_paths, 1, 1.0, n_steps, seed=4)
    inc = path.increments()
    ours = numpy_auv(scheme, n_paths, n_steps, increments=(inc.dW[:, :, 0].T, inc.I10[:, :, 0].T))
    (theirs,) = sk.simulate(sk.auv_sde(), sk.auv_initial_value(), [(sk.Solver(scheme, form="ambient"), n_steps)], path)
    # same formulas in a different order of operations, over 128 steps of the AUV
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-11)
    assert np.abs(theirs - sk.auv_initial_value()).max() > 0.1


def test_the_benchmark_runs_end_to_end_at_a_tiny_size(capsys):
    # every default section of `python -m srkmk.bench` runs (a renamed name fails here, not
    # in a user's hands); no timing is asserted
    from srkmk.bench import __main__ as benchmarks

    benchmarks.main(["--quick", "--paths", "64", "--level", "6"])
    out = capsys.readouterr().out
    for section in ("gSRK1.5", "fair", "Flops", "Both cores", "Cost against paths", "Several noises"):
        assert section in out, section
