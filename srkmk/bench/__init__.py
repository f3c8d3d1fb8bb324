"""srkmk's benchmark: ``python -m srkmk.bench`` (speed, flops, memory; :mod:`srkmk.bench.__main__`).

Not part of the integrator: the library's core never imports this package.

* :mod:`srkmk.bench.__main__` — the command line: the benchmark, ``readme``, ``record``, ``time``;
* :mod:`srkmk.bench.speed` — the measurements, one function per section of the output;
* :mod:`srkmk.bench.timing` — alternated rounds in one process, medians with min–max ranges;
* :mod:`srkmk.bench.costs` — the cost JSON (``benchmarks/costs.json``) and README.md's table from it;
* :mod:`srkmk.bench.baselines` — fair numpy SRI schemes in R^D, component-major, on srkmk's own
  increments (also the numpy path of the book's work–precision chapter);
* :mod:`srkmk.bench.flops` — flops per path-step of the compiled kernels, counted as they execute.
"""
