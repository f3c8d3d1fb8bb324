"""Speed and memory: ``python -m srkmk.bench [--quick] [--json PATH] [--figure1] [--work-precision] [--ensemble]``.

Every rate is a median with its min–max range over rounds in which the contenders run in
alternation, in one process (:mod:`srkmk.bench.timing`); a ratio is the median of the
per-round ratios. The default run (meant to take at most about six minutes on a quiet machine with
a warm numba cache) writes the cost JSON
(``benchmarks/costs.json``, :mod:`srkmk.bench.costs`) that the README's cost table is
generated from.

* **Throughput** at 1000 paths × 2^10 steps, one worker: srkmk's gEM, gSRK1, gSRK1.5 against
  the fair numpy baseline of the same scheme in R⁶ with the analytic Itô drift of the AUV
  (:mod:`srkmk.bench.baselines`: component-major, increments drawn before the loop, each
  distinct stage's field evaluated once), every contender timed with drawing its own
  increments. Next to it, SRIW1 written out by hand (the baseline must be at least as fast)
  and the older paths-first numpy SRIW1.
* **Where gSRK1.5's time goes**: its increments drawn alone, its kernel on increments drawn
  beforehand, and the rest; and the ratio to numpy with neither side's drawing.
* **Flops**: per path-step of each kernel, counted as it executes (:mod:`srkmk.bench.flops`),
  and the GFLOP/s the kernel alone reaches next to the core's scalar and AVX2 peaks.
* **Two workers**, **linearity** in the number of paths, **several noises** (gSRK1 on S², m = 3),
  **matrix actions** (Sym(4), SO(4); compiled against numpy callables). The numpy callables
  multiply matrices through BLAS, whose threads fight other jobs for the cores: on a loaded
  machine they ran 50 times slower than with ``OPENBLAS_NUM_THREADS=1``, which a shared machine
  wants set.
* **First solve**: ``import srkmk`` and a first solve of one path in fresh processes, with an
  empty numba cache and with the cache filled.
* ``--figure1``: the paper-fidelity Figure 1 study (1000 paths, Δ = 2^-7 … 2^-14, reference
  gSRK1.5 with the closed-form dexp⁻¹ at 2^-16), wall time and peak memory.
* ``--work-precision``: the time for 200 paths to reach strong error 1e-2, 1e-3, 1e-4.
* ``--ensemble``: 10⁶ paths of gSRK1.5, 2^6 steps, on 1 and 2 workers of a dask LocalCluster.

Other commands:

* ``python -m srkmk.bench readme [--json PATH] [--readme PATH]``: rewrite README.md's cost table
  from the JSON;
* ``python -m srkmk.bench record NAME SECONDS...``: add a wall time measured elsewhere
  (``book-build``, ``test-suite``, ``fast-tests``) to the JSON;
* ``python -m srkmk.bench time NAME -- COMMAND...``: run COMMAND, and record its wall time as NAME.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time

from .. import _jit
from . import costs, speed


def run(argv=None) -> dict:
    """The benchmark (module docstring); returns ``{name: Spread}`` of the cost quantities."""
    parser = argparse.ArgumentParser(prog="python -m srkmk.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--paths", type=int, default=1000, help="paths per run (default 1000)")
    parser.add_argument("--level", type=int, default=10, help="2^level steps on [0, 1] (default 10)")
    parser.add_argument("--rounds", type=int, default=5, help="alternated rounds per measurement (default 5)")
    parser.add_argument("--quick", action="store_true", help="two rounds, one first solve; writes no JSON "
                        "unless --json is given")
    parser.add_argument("--json", nargs="?", const=str(costs.JSON_PATH),
                        help=f"where to write the cost JSON (default {costs.JSON_PATH}; with --quick only if given)")
    for flag in ("figure1", "work-precision", "ensemble"):
        parser.add_argument(f"--{flag}", action="store_true")
    args = parser.parse_args(argv)
    rounds = 2 if args.quick else args.rounds
    load = os.getloadavg()
    size = f"{args.paths} paths × 2^{args.level} steps, one worker"
    print(f"load average {load[0]:.2f}; M path-steps/s, medians (min–max) of {rounds} alternated rounds")
    sections = [
        (f"AUV, {size}, each drawing its own increments:", lambda: speed.throughput(args.paths, args.level, rounds)),
        ("Where gSRK1.5's time goes (AUV, one worker; ns per path-step):",
         lambda: speed.where_the_time_goes(args.paths, args.level, rounds)),
        ("Flops (AUV, kernel alone, one worker):", lambda: speed.flops(args.paths, args.level, rounds)),
        ("Both cores:", lambda: speed.two_workers(args.paths, args.level, rounds)),
        ("Cost against paths (gSRK1.5):", lambda: speed.linearity(args.level, rounds)),
        ("Several noises:", lambda: speed.several_noises(args.paths, args.level, rounds)),
        ("Matrix actions, one worker:", lambda: speed.matrix_actions(args.paths, args.level, rounds)),
        ("First solve:", lambda: speed.first_solve(1 if args.quick else 3)),
        (f"Your own model (gSRK1, S², m = 3, {args.paths} paths × 2^{args.level} steps):",
         lambda: speed.own_model(args.paths, args.level, 1 if args.quick else 2)),
        ("Figure 1 study:", speed.figure1 if args.figure1 else None),
        ("Work-precision:", speed.work_precision if args.work_precision else None),
        ("Ensemble:", speed.ensemble if args.ensemble else None),
    ]
    found = {}
    for title, measure in sections:
        if measure is None:
            continue
        print(title)
        start = time.perf_counter()
        found.update(measure() or {})
        print(f"  [section {time.perf_counter() - start:.1f} s]")
    print(f"peak resident memory of this process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10:.0f} MB")
    path = args.json or (None if args.quick else costs.JSON_PATH)
    if path is not None:
        sizes = {"gSRK1 on S2": f"{args.paths} paths × 2^{args.level} steps",
                 "own numpy, first": f"gSRK1, {args.paths} paths × 2^{args.level} steps"}
        measured = {name: (found[name].values, sizes.get(name, size)) for name in costs.MEASURED}
        costs.write(measured, costs.machine_record(load), costs.command_line(argv if argv is not None else sys.argv[1:]),
                    path)
        print(f"wrote {path}; `python -m srkmk.bench readme` puts it into README.md")
    return found


def readme(argv) -> None:
    parser = argparse.ArgumentParser(prog="python -m srkmk.bench readme",
                                     description="Rewrite README.md's cost table from the cost JSON.")
    parser.add_argument("--json", default=costs.JSON_PATH)
    parser.add_argument("--readme", default=costs.README_PATH)
    args = parser.parse_args(argv)
    costs.rewrite_readme(costs.read(args.json), args.readme)
    print(f"rewrote the cost table of {args.readme} from {args.json}")


def record(argv) -> None:
    parser = argparse.ArgumentParser(prog="python -m srkmk.bench record",
                                     description="Add a wall time measured elsewhere to the cost JSON.")
    parser.add_argument("name", choices=sorted(costs.RECORDED))
    parser.add_argument("seconds", type=float, nargs="+", help="one or more wall times, in seconds")
    parser.add_argument("--command", help="the command that was timed")
    parser.add_argument("--json", default=costs.JSON_PATH)
    args = parser.parse_args(argv)
    costs.record(args.name, args.seconds, args.command, args.json)
    print(f"recorded {args.name}: {args.seconds} s in {args.json}")


def time_command(argv) -> int:
    parser = argparse.ArgumentParser(prog="python -m srkmk.bench time",
                                     usage="python -m srkmk.bench time NAME [--json PATH] -- COMMAND...",
                                     description="Run a command and record its wall time in the cost JSON.")
    parser.add_argument("name", choices=sorted(costs.RECORDED))
    parser.add_argument("--json", default=costs.JSON_PATH)
    if "--" not in argv or argv.index("--") == len(argv) - 1:
        parser.error("give the command to time after --")
    args = parser.parse_args(argv[:argv.index("--")])
    command = argv[argv.index("--") + 1:]
    cache = _jit.cache_state()
    start = time.perf_counter()
    code = subprocess.run(command).returncode
    seconds = time.perf_counter() - start
    if code:
        print(f"`{' '.join(command)}` failed (exit {code}) after {seconds:.1f} s; nothing recorded")
        return code
    costs.record(args.name, [seconds], " ".join(command), args.json, cache)
    print(f"recorded {args.name}: {seconds:.1f} s in {args.json}")
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    commands = {"readme": readme, "record": record, "time": time_command}
    if argv and argv[0] in commands:
        return commands[argv[0]](argv[1:])
    return run(argv)


if __name__ == "__main__":
    result = main()
    sys.exit(result if isinstance(result, int) else 0)
