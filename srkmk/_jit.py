"""The one door to numba: every compiled kernel in srkmk is declared through this module.

* :data:`AVAILABLE` is False when numba is missing or ``SRKMK_DISABLE_JIT=1`` is set; then
  :func:`jit` and :func:`inline` return the plain Python function, the kernels run as
  (slow) Python loops, and the integrator uses its vectorised numpy path throughout.
* Compiled kernels are cached on disk (numba ``cache=True``, in ``srkmk/__pycache__``).
  numba checks only the source file of the function it loads, not the files its callees
  live in, so a stale kernel could survive an edit of another kernel module. The stamp
  below hashes all kernel sources and drops the whole cache when any of them changes.
"""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

_DISABLED = os.environ.get("SRKMK_DISABLE_JIT", "").strip() not in ("", "0")

try:
    if _DISABLED:
        raise ImportError("disabled by SRKMK_DISABLE_JIT")
    import numba as _numba
except ImportError:
    _numba = None

#: Whether kernels are compiled (numba importable and not disabled).
AVAILABLE = _numba is not None

#: Paths per lane of every lane kernel (:mod:`srkmk._lanes`, :mod:`srkmk._path_kernels`): four
#: AVX2 vectors of doubles per component.
LANES = 64

# Kernels use IEEE arithmetic: no fast-math reassociation or contraction into fused
# multiply-adds. With either, a kernel loaded from the disk cache rounded differently from the
# same kernel compiled in the running process (contraction: 1.9e-15 on 10 of 1200 AUV paths;
# reassociation, once the stage loops were unrolled: 4.4e-16 on 2), so a dask worker with a
# warm cache and a fresh client would disagree. IEEE costs no measurable speed here.
_PACKAGE = Path(__file__).resolve().parent
_KERNEL_SOURCES = ("_jit.py", "_series.py", "_random.py", "_numpy_random.py", "_kernels.py",
                   "_path_kernels.py", "_lanes.py", "_lanes_matrix.py")


def _refresh_cache() -> None:
    """Drop srkmk's numba cache files if any kernel source changed since they were written."""
    digest = hashlib.sha256()
    for name in _KERNEL_SOURCES:
        path = _PACKAGE / name
        if path.exists():
            digest.update(path.read_bytes())
    cache = _PACKAGE / "__pycache__"
    stamp = cache / "srkmk-kernels.stamp"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        if cache.is_dir():
            for entry in cache.iterdir():
                if entry.suffix in (".nbi", ".nbc"):
                    entry.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:  # a read-only install: numba then caches elsewhere, and sources cannot change
        pass


if AVAILABLE:
    _refresh_cache()

    class _Helper(_numba.core.registry.CPUDispatcher):
        """A dispatcher compiled without Python's entry point: calling it from Python would jump
        to a null function pointer, so it refuses instead."""

        def __call__(self, *args, **kwargs):
            name = self.py_func.__qualname__
            raise TypeError(f"{self.py_func.__module__}.{name} is a compiled helper, callable from "
                            f"compiled code only; to call it from Python, use "
                            f"srkmk._jit.python_callable({name})(...)")
else:
    _Helper = type(None)


def jit(fn=None, *, cache: bool = True, refcount: bool = True):
    """Compile a kernel: ``nogil`` (threads run kernels in parallel) and cached on disk.

    ``cache=False`` is for kernels bound to user functions that have no fingerprint
    (:func:`srkmk._lanes.row_kernel`): numba finds a cached kernel by its name, not by the
    functions it calls, so only a name that holds their fingerprint may be cached. ``refcount=False`` compiles
    without numba's reference counting of arrays: the kernel may then not allocate, but its
    hot loop is free of the atomic increments that every array passed to a helper costs
    (about half the time of a fused step, and contention between threads).
    """
    if fn is None:
        return lambda f: jit(f, cache=cache, refcount=refcount)
    if not AVAILABLE:
        return fn
    return _numba.njit(cache=cache, nogil=True, _nrt=refcount)(fn)


def helper(fn):
    """Compile a small helper on scalars and tuples (LLVM inlines it into its callers).

    Helpers are not cached on disk: a kernel compiled against a helper loaded from the cache
    would get its object code, which LLVM cannot inline, and so different machine code (and,
    with fused multiply-adds, different rounding) than the same kernel compiled in a process
    that compiled the helper. Uncached, every process compiles every kernel the same way, and
    results are bit-identical across processes, whatever their caches held.

    Helpers are called from compiled code only, so they are compiled without the wrappers that
    let Python call a function (numba's CPython and C wrappers), which would only add to the
    compile time of a cold first solve. Called from Python, a helper raises TypeError; :func:`python_callable`
    compiles it with them.
    """
    if not AVAILABLE:
        return fn
    return _Helper(py_func=fn, locals={}, targetoptions={"nopython": True, "no_cpython_wrapper": True,
                                                         "no_cfunc_wrapper": True})


@functools.lru_cache(maxsize=None)
def python_callable(fn):
    """A helper of :func:`helper` compiled again, with the wrappers a call from Python needs (for
    tests of a helper alone), once per helper. Plain functions and kernels are returned as they are."""
    if not AVAILABLE or not isinstance(fn, _Helper):
        return fn
    return _numba.njit(cache=False)(fn.py_func)


def inline(fn):
    """Compile a helper that numba inlines into its callers: for helpers on arrays, and for
    those that take other compiled functions as arguments (their callers stay cacheable)."""
    if not AVAILABLE:
        return fn
    return _numba.njit(inline="always")(fn)


def cache_state() -> str:
    """``"disabled"`` without numba, ``"warm"`` if srkmk's disk cache holds compiled kernels
    (of the current sources), else ``"cold"``."""
    if not AVAILABLE:
        return "disabled"
    root = os.environ.get("NUMBA_CACHE_DIR")
    cache = Path(root) if root else _PACKAGE / "__pycache__"
    try:
        return "warm" if any(cache.rglob("*.nbi")) else "cold"
    except OSError:
        return "cold"


def inlined(fn):
    """A helper, compiled again to be inlined by numba into its callers: for the bodies of the lane
    loops of :mod:`srkmk._lanes`, which LLVM vectorises only if they hold no calls (it does not
    inline the larger helpers by itself)."""
    if not AVAILABLE:
        return fn
    return _numba.njit(inline="always")(fn.py_func)


def is_compiled(fn) -> bool:
    """Whether ``fn`` is a numba-compiled function (a dispatcher)."""
    return AVAILABLE and isinstance(fn, _numba.core.registry.CPUDispatcher)


def compile_rows(fn):
    """``fn`` as a compiled row function: compiled as is if it is not already (no disk cache)."""
    if fn is None or not AVAILABLE or is_compiled(fn):
        return fn
    return _numba.njit(nogil=True)(fn)
