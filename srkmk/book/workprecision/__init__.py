"""Work–precision: which scheme, at which step, reaches a given error in the least time.

**Strong** (:func:`strong_work_precision`). For one problem and a list of :class:`Method`\\ s:

1. *Errors*, on shared Brownian paths. One :class:`srkmk.BrownianPaths` on the grid
   :math:`T 2^{-(L+1)}` serves every method and every step :math:`Δ = T 2^{-ℓ}`: srkmk's runs aggregate it exactly
   (Chen's relation), and the numpy baseline takes its increments from the same object. The
   error is E‖y_ref(T) − y_Δ(T)‖ (mean over paths, with its standard error), against a reference
   solver at :math:`T 2^{-L}`. The reference's own error is estimated against the same solver one level
   finer, E‖y_L(T) − y_{L+1}(T)‖. A target ε counts as *resolved* only when that estimate is at
   most :data:`REFERENCE_MARGIN` × ε.
2. *Times*, in one process, one worker. Each method is first called once on 4 paths;
   that first call (numba compile or cache load) is reported separately and excluded. Then every
   (method, step) runs ``rounds`` times in interleaved rounds (round r runs the methods in an order
   rotated by r), on fresh paths on its own grid :math:`T 2^{-ℓ}`, so that the time includes drawing the
   increments as a user's run would. The time reported is the median over rounds, in seconds of
   wall time.
3. *The cheapest scheme per ε*: among all measured (method, step) whose mean error is at most ε,
   the one with the least median time (:func:`cheapest_schemes`; :data:`RULE`). No interpolation: a
   point counts only if it was measured.

The methods (:func:`work_precision_methods`): srkmk's SRKMK and ambient solvers on the compiled path,
the same solver on the vectorised numpy path, and the fair numpy baseline of
:mod:`srkmk.bench.baselines`. The numpy path runs in the same process: an SDE built from the same
action and maps but without their compiled form (``ManifoldSDE(action, f0, f, f_jvp)``) makes the
driver use its numpy step (:func:`numpy_path`). Its Brownian increments are still drawn by the
compiled generator, so it measures the step, not the sampling; ``SRKMK_DISABLE_JIT=1`` would make
both Python loops.

**Weak** (:func:`weak_work_precision`), on the closed-form SO(3) problem of the weak chapter:
the bias b(Δ) of each scheme, SRKMK or ambient, is exact (Gauss–Hermite quadrature,
:func:`srkmk.weak.quadrature_mean`), and the spread σ of φ(y) = y is measured. A weak accuracy ε
is the bias plus the 95% Monte Carlo half-width, each given half
(:data:`srkmk.book.weak_checks.WEAK_BUDGET`, the rule of the weak chapter too): a step reaches ε
when b(Δ) ≤ ε/2, at the cost of N(ε) = ⌈(2 · 1.96 σ / ε)²⌉ paths. The cheapest such point is
tabulated per ε (:func:`cheapest_weak`).

Absolute times are this machine's (:func:`srkmk.book.machine` is recorded with every study);
ratios travel better.
"""
from .harness import REFERENCE_MARGIN, strong_work_precision, weak_work_precision
from .problems import (SO3_F0, SO3_F1, Method, Problem, auv_problem, numpy_path, so3_weak_problem, sphere_problem,
                       work_precision_methods)
from .results import RULE, MethodResult, WeakMethodResult, WorkPrecision, cheapest_schemes, cheapest_weak

__all__ = ["REFERENCE_MARGIN", "RULE", "SO3_F0", "SO3_F1", "Method", "MethodResult", "Problem", "WeakMethodResult",
           "WorkPrecision", "auv_problem", "cheapest_schemes", "cheapest_weak", "numpy_path", "so3_weak_problem",
           "sphere_problem", "strong_work_precision", "weak_work_precision", "work_precision_methods"]
