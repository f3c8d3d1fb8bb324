"""A user's compiled model (ManifoldSDE.from_rows) is cached on disk across processes, under the
fingerprint of its row functions (srkmk._fingerprint): a second process loads the kernel instead of
compiling it, and a changed body, constant, closure value or called function changes the name."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from srkmk import _jit
from srkmk._fingerprint import fingerprint

ROOT = Path(__file__).resolve().parents[1]

#: A user's script: Brownian motion on S² with a nonlinear drift, as row functions; it prints the
#: lane kernel's cache hits and misses and the solution.
MODEL = '''
import json
import numpy as np
import srkmk as sk
from srkmk import _lanes

KAPPA = 2.0
A = np.array([0.0, 0.0, 1.0])


def evaluate(k, y, params, out):
    if k == 0:   # f_0(x) = κ (a·x) x × a
        s = KAPPA * (y[0] * A[0] + y[1] * A[1] + y[2] * A[2])
        out[0] = s * (y[1] * A[2] - y[2] * A[1])
        out[1] = s * (y[2] * A[0] - y[0] * A[2])
        out[2] = s * (y[0] * A[1] - y[1] * A[0])
    else:        # f_k = σ e_k
        out[0] = out[1] = out[2] = 0.0
        out[k - 1] = params[0]


def jvp(k, y, dy, params, out):
    out[0] = out[1] = out[2] = 0.0


sde = sk.ManifoldSDE.from_rows(sk.rotation(), evaluate, jvp, np.array([0.5]), 3)
x = sk.solve(sde, np.array([0.6, 0.0, 0.8]), 1.0, 2**-6, sk.Solver("SRI2"), n_paths=2)
(kernel,) = _lanes._ROW_KERNELS.values()
print(json.dumps({"hits": sum(kernel.stats.cache_hits.values()), "misses": sum(kernel.stats.cache_misses.values()),
                  "fingerprint": sde.compiled.fingerprint, "x": x.tolist()}))
'''


def run(script: Path, cache: Path) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache),
           "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not _jit.AVAILABLE, reason="the disk cache is numba's")
@pytest.mark.cold
def test_a_second_process_loads_a_user_row_model_from_the_cache(tmp_path):
    script = tmp_path / "model.py"
    script.write_text(MODEL)
    cold = run(script, tmp_path / "cache")
    warm = run(script, tmp_path / "cache")
    assert (cold["hits"], cold["misses"]) == (0, 1)       # compiled, and written to the cache
    assert (warm["hits"], warm["misses"]) == (1, 0)       # loaded: no compile in the second process
    assert warm["fingerprint"] == cold["fingerprint"] and warm["x"] == cold["x"]   # the same bits


K = 2.0


def _row(k, y, params, out):
    out[0] = K * np.sin(y[0])


def _scaled(c):
    def row(k, y, params, out):
        out[0] = c * y[0]
    return row


def _calls_row(k, y, params, out):
    _row(k, y, params, out)


def test_the_fingerprint_follows_what_the_functions_compile_to(monkeypatch):
    base = fingerprint(_row, _row)
    assert base is not None and base == fingerprint(_row, _row)
    monkeypatch.setattr(sys.modules[__name__], "K", 3.0)              # a global constant changed
    assert fingerprint(_row, _row) != base
    assert fingerprint(_scaled(1.0)) == fingerprint(_scaled(1.0)) != fingerprint(_scaled(2.0))  # closures
    before = fingerprint(_calls_row)
    monkeypatch.setattr(sys.modules[__name__], "K", 4.0)              # a called function's constant
    assert fingerprint(_calls_row) != before

    def body_a(k, y, params, out):
        out[0] = y[0]

    def body_b(k, y, params, out):
        out[0] = y[0] + 1.0

    assert fingerprint(body_a) != fingerprint(body_b)                 # a changed body


def test_a_function_reading_an_opaque_object_gets_no_fingerprint():
    opaque = object()

    def row(k, y, params, out):
        out[0] = id(opaque)

    assert fingerprint(row) is None
