"""Speed and memory benchmark: ``python -m srkmk.benchmarks [--paths N] [--level L] [--figure1]``.

Prints path-steps per second and peak memory for gEM, gSRK1, gSRK1.5 (SRKMK) and for
ambient SRIW1 on the underwater vehicle, then estimates the wall time of the
paper-fidelity Figure 1 study (1000 paths, Δ = 2^-7 … 2^-14, reference gSRK1.5 with the
closed-form dexp⁻¹ at 2^-16). ``--figure1`` also runs that study and times it.
"""
from __future__ import annotations

import argparse
import resource
import time
import tracemalloc

from .convergence import strong_convergence
from .integrate import Solver, solve
from .models.auv import auv_sde, initial_value

CASES = {
    "gEM": Solver("EM"),
    "gSRK1": Solver("SRI2"),
    "gSRK1.5": Solver("SRIW1"),
    "gSRK1.5 (closed form)": Solver("SRIW1", q=None),
    "SRIW1 ambient": Solver("SRIW1", form="ambient"),
}
FIGURE1 = {"levels": list(range(7, 15)), "ref_level": 16, "n_paths": 1000}


def measure(solver: Solver, n_paths: int, level: int) -> tuple[float, float]:
    """(path-steps per second, peak traced memory in MB) of one solve on the AUV, T = 1."""
    sde, y0 = auv_sde(), initial_value()
    solve(sde, y0, 1.0, 2.0**-6, solver, n_paths=4)  # compile and warm up
    tracemalloc.start()
    start = time.perf_counter()
    solve(sde, y0, 1.0, 2.0**-level, solver, n_paths=n_paths, seed=1)
    elapsed = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return n_paths * 2**level / elapsed, peak / 2**20


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--paths", type=int, default=1000, help="paths per run (default 1000)")
    parser.add_argument("--level", type=int, default=10, help="2^level steps on [0, 1] (default 10)")
    parser.add_argument("--figure1", action="store_true", help="also run the paper-fidelity Figure 1 study")
    args = parser.parse_args(argv)

    print(f"AUV, T = 1, {args.paths} paths, 2^{args.level} steps")
    rates = {}
    for name, solver in CASES.items():
        rate, peak = measure(solver, args.paths, args.level)
        rates[name] = rate
        print(f"  {name:24s} {rate / 1e6:6.2f} M path-steps/s   peak traced memory {peak:7.1f} MB")

    steps = sum(2**level for level in FIGURE1["levels"])
    ref_steps = 2 ** FIGURE1["ref_level"]
    estimate = FIGURE1["n_paths"] * (
        sum(steps / rates[name] for name in ("gEM", "gSRK1", "gSRK1.5")) + ref_steps / rates["gSRK1.5 (closed form)"]
    )
    print(f"Estimated Figure 1 study (1000 paths, levels 7-14, reference 2^-16): {estimate:.0f} s")

    if args.figure1:
        tracemalloc.start()
        start = time.perf_counter()
        strong_convergence(
            auv_sde(), initial_value(), 1.0,
            {name: CASES[name] for name in ("gEM", "gSRK1", "gSRK1.5")},
            FIGURE1["levels"], CASES["gSRK1.5 (closed form)"], FIGURE1["ref_level"],
            n_paths=FIGURE1["n_paths"], seed=2024,
        )
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        print(f"Figure 1 study: {elapsed:.0f} s, peak traced memory {peak:.0f} MB")
    print(f"Peak resident memory of this process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10:.0f} MB")


if __name__ == "__main__":
    main()
