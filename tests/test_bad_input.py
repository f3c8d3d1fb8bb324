"""Bad-input battery: every public entry point, every argument, every kind of wrong value.

Each entry below is a public callable with one valid call and the domain of each of
its arguments. The battery replaces one argument at a time by every value of the
generic "outside the domain" list of its kind (zero, negative, fractional, NaN, a
string, None, a wrong shape, …), so the cases are generated, not picked. Every case
must raise ValueError or TypeError

* from srkmk's own code (the raising frame is in the package, not in numpy), and
* with a message that names the argument in backticks.

A second family builds SDEs whose user maps are wrong (shape, paths axis, NaN) and
requires the first solve to name the map.

``python tests/test_bad_input.py`` lists every case and what it raises.
"""
from __future__ import annotations

import math
import tempfile
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest

import srkmk as sk
import srkmk.book as skb
from srkmk.studies import verdict
from srkmk.weak import quadrature_mean
from srkmk.solver import plan_stepper
from srkmk.sri import sri_step

PACKAGE = Path(sk.__file__).resolve().parent


# --- Generic values outside each kind of domain -----------------------------------------

def positive_int(optional=False):
    return _with_none([("zero", 0), ("negative", -2), ("fractional", 2.5), ("string", "3"), ("bool", True),
                       ("nan", math.nan)], optional)


def nonnegative_int(optional=False):
    return _with_none([("negative", -1), ("fractional", 1.5), ("string", "2"), ("bool", True)], optional)


def positive_real(optional=False):
    return _with_none([("zero", 0.0), ("negative", -0.5), ("nan", math.nan), ("inf", math.inf),
                       ("string", "1.0"), ("bool", True), ("complex", 1j)], optional)


def real_array(valid, optional=False, shape=True):
    valid = np.asarray(valid, dtype=float)
    bad = [("nan entry", _poison(valid, math.nan)), ("inf entry", _poison(valid, math.inf)),
           ("strings", "abc"), ("complex", valid + 1j)]
    if shape and valid.ndim:
        bad.append(("wrong last axis", np.concatenate([valid, valid[..., :1]], axis=-1)))
    if shape and not valid.ndim:
        bad.append(("array for a scalar", np.ones(3)))
    return _with_none(bad, optional)


def a_callable(optional=False):
    return _with_none([("string", "f"), ("number", 3)], optional)


def instance(optional=False):
    return _with_none([("string", "x"), ("number", 3), ("list", [1, 2])], optional)


def not_a_sequence():
    return [("string", "ab"), ("number", 3), ("None", None)]


def name_choice(optional=False):
    return _with_none([("unknown name", "nope"), ("number", 3)], optional)


def flag():
    return [("string", "yes"), ("number", 2), ("None", None)]


def seed():
    return [("negative", -1), ("fractional", 2.5), ("string", "seed"), ("list of strings", ["a"])]


def _with_none(values, optional):
    return values if optional else values + [("None", None)]


def _poison(valid, value):
    arr = np.array(valid, dtype=float, copy=True)
    arr.reshape(-1)[0] = value
    return arr


# --- Small valid problems ---------------------------------------------------------------

def affine_sde(action, m=1, seed=0):
    rng = np.random.default_rng(seed)
    d, D = action.algebra.dim, int(np.prod(action.state_shape))
    return sk.ManifoldSDE.affine(action, 0.3 * rng.standard_normal((m + 1, d, D)))


SO3 = sk.left_multiplication(sk.so3)
R2 = sk.translation(2)
SDE = affine_sde(SO3)
SDE2 = affine_sde(SO3, m=2)
PATHS = sk.BrownianPaths(4, 1, 1.0, 8, seed=1)
PATHS2 = sk.BrownianPaths(4, 2, 1.0, 8, seed=1)
INC = PATHS.increments()
STEPPER = plan_stepper(sk.Solver("SRIW1"), SDE)
STATS = sk.Statistics.of(np.arange(6.0).reshape(3, 2))
STUDY = sk.strong_convergence(SDE, np.eye(3), 1.0, {"gEM": sk.Solver("EM")}, [1, 2], sk.Solver("SRIW1"), 4,
                              n_paths=4, n_bootstrap=100)
OUTPUTS = tempfile.mkdtemp(prefix="srkmk-bad-input-")
FIGURE = matplotlib.figure.Figure()
CONSTANT_SDE = sk.ManifoldSDE.affine(SO3, np.zeros((2, 3, 9)), np.array([[0.3, 0.0, 0.5], [0.0, 0.8, 0.2]]))
PHI = lambda y: y.reshape(y.shape[0], -1)  # noqa: E731


def row_evaluate(k, y, params, out):
    out[:] = 0.0


def row_jvp(k, y, dy, params, out):
    out[:] = 0.0


def vector_field(y):
    return np.zeros((y.shape[0], 3))


def act_identity(omega, y):
    return y


def generator_zero(v, y):
    return np.zeros_like(y)


@dataclass
class Entry:
    """A public callable, one valid call, and the domain of each argument."""

    name: str
    call: object
    valid: dict
    domains: dict
    positional: tuple = ()
    expected_name: dict = field(default_factory=dict)  # argument -> name the message must use

    def cases(self):
        for arg, bad_values in self.domains.items():
            for label, value in bad_values:
                yield f"{self.name}:{arg}={label}", self, arg, value


ENTRIES = [
    # actions
    Entry("translation", sk.translation, {"n": 2}, {"n": positive_int()}),
    Entry("isospectral", sk.isospectral, {"n": 3}, {"n": positive_int()}),
    Entry("left_multiplication", sk.left_multiplication, {"algebra": sk.so3, "columns": 2},
          {"algebra": instance(), "columns": positive_int(optional=True)}),
    Entry("Action", sk.Action,
          {"name": "user", "algebra": sk.so3, "state_shape": (3,), "act": act_identity,
           "generator": generator_zero, "generator_jvp": None, "kernel": None},
          {"name": [("number", 3), ("None", None)], "algebra": instance(), "state_shape": positive_int() +
           [("tuple with zero", (3, 0)), ("tuple of strings", ("3",))], "act": a_callable(),
           "generator": a_callable(), "generator_jvp": a_callable(optional=True),
           "kernel": name_choice(optional=True)}),
    # Lie algebras and dexp^{-1}
    Entry("gl", sk.gl, {"n": 2}, {"n": positive_int()}),
    Entry("so", sk.so, {"n": 3}, {"n": positive_int()}),
    Entry("abelian", sk.abelian, {"n": 2}, {"n": positive_int()}),
    Entry("bernoulli", sk.bernoulli, {"k": 4}, {"k": nonnegative_int()}),
    Entry("ad", sk.ad, {"algebra": sk.so3, "v": np.ones(3), "h": np.arange(3.0)},
          {"algebra": instance(), "v": real_array(np.ones(3)), "h": real_array(np.arange(3.0))}),
    Entry("dexp", sk.dexp, {"algebra": sk.so3, "v": np.ones(3), "h": np.arange(3.0), "q": 2},
          {"algebra": instance(), "v": real_array(np.ones(3)), "h": real_array(np.arange(3.0)),
           "q": nonnegative_int(optional=True)}),
    Entry("dexpinv", sk.dexpinv, {"algebra": sk.se3, "v": np.ones(6), "h": np.arange(6.0), "q": None},
          {"algebra": instance(), "v": real_array(np.ones(6)), "h": real_array(np.arange(6.0)),
           "q": nonnegative_int(optional=True)}),
    Entry("dexpinv_derivative", sk.dexpinv_derivative,
          {"algebra": sk.so3, "v": np.ones(3), "dv": np.ones(3), "h": np.arange(3.0), "q": 3},
          {"algebra": instance(), "v": real_array(np.ones(3)), "dv": real_array(np.ones(3)),
           "h": real_array(np.arange(3.0)), "q": nonnegative_int(optional=True)}),
    Entry("dexpinv_operator", sk.dexpinv_operator, {"algebra": sk.so3, "q": 2},
          {"algebra": instance(), "q": nonnegative_int(optional=True)}),
    # maps and SDEs
    Entry("AffineMaps", sk.AffineMaps, {"L": np.zeros((2, 3, 9)), "c": np.zeros((2, 3))},
          {"L": real_array(np.zeros((2, 3, 9)), shape=False) + [("one map", np.zeros((1, 3, 9))),
                                                               ("matrix", np.zeros((3, 9)))],
           "c": real_array(np.zeros((2, 3)), optional=True)}),
    Entry("RowMaps", sk.RowMaps,
          {"evaluate": row_evaluate, "jvp": row_jvp, "params": np.zeros(2), "n_noise": 1, "dim": 3},
          {"evaluate": a_callable(), "jvp": a_callable(), "params": real_array(np.zeros(2), shape=False),
           "n_noise": positive_int(), "dim": positive_int()}),
    Entry("ManifoldSDE", sk.ManifoldSDE,
          {"action": SO3, "f0": vector_field, "f": (vector_field,), "f_jvp": None, "compiled": None},
          {"action": instance(), "f0": a_callable(), "f": a_callable() + [("empty", ())],
           "f_jvp": a_callable(optional=True) + [("too many", (vector_field, vector_field))],
           "compiled": instance(optional=True)}),
    Entry("unit_sphere", sk.unit_sphere, {"dim": 3}, {"dim": positive_int()}),
    Entry("orthogonal_group", sk.orthogonal_group, {"n": 3, "special": True}, {"n": positive_int(), "special": flag()}),
    Entry("Manifold", sk.Manifold,
          {"name": "S²", "state_shape": (3,), "residual": vector_field, "tolerance": 1e-12, "fix": "normalise it"},
          {"name": [("number", 3), ("empty", "")], "state_shape": [("int", 3), ("tuple with zero", (3, 0)), ("tuple of strings", ("3",))],
           "residual": a_callable(), "tolerance": positive_real(), "fix": [("number", 3), ("None", None)]}),
    Entry("ManifoldSDE.check_state", sk.models.sphere_sde().check_state, {"argument": "y0", "y": np.array([0.6, 0, 0.8])},
          {"y": [("off the sphere", np.array([0.6, 0.0, 0.9])), ("zero", np.zeros(3))]},
          expected_name={"y": "y0"}),
    Entry("ManifoldSDE.affine", sk.ManifoldSDE.affine, {"action": SO3, "L": np.zeros((2, 3, 9)), "c": None},
          {"action": instance(), "L": real_array(np.zeros((2, 3, 9))),
           "c": real_array(np.zeros((2, 3)), optional=True),
           "manifold": instance(optional=True) + [("wrong shape", sk.unit_sphere())]}),
    Entry("ManifoldSDE.from_rows", sk.ManifoldSDE.from_rows,
          {"action": SO3, "evaluate": row_evaluate, "jvp": row_jvp, "params": np.zeros(1), "n_noise": 1},
          {"action": instance(), "evaluate": a_callable(), "jvp": a_callable(),
           "params": real_array(np.zeros(1), shape=False), "n_noise": positive_int()}),
    Entry("directional_derivative", sk.directional_derivative,
          {"fun": vector_field, "y": np.ones((2, 3)), "v": np.ones((2, 3))},
          {"fun": a_callable(), "y": real_array(np.ones((2, 3))), "v": real_array(np.ones((2, 3)))}),
    # schemes
    Entry("get_scheme", sk.get_scheme, {"scheme": "SRI2"}, {"scheme": name_choice()}),
    Entry("Solver", sk.Solver, {"scheme": "SRI2", "form": "srkmk", "q": 1, "ito_correction": True},
          {"scheme": name_choice(), "form": name_choice(), "q": nonnegative_int(optional=True),
           "ito_correction": flag()}),
    Entry("plan_stepper", plan_stepper, {"solver": sk.Solver("SRI2"), "sde": SDE},
          {"solver": instance(), "sde": instance()}),
    Entry("Solver.step", sk.Solver("SRIW1").step, {"sde": SDE, "y": np.tile(np.eye(3), (4, 1, 1)), "h": 0.125,
                                                  "dW": INC.dW[:, 0], "I10": INC.I10[:, 0], "I": None},
          {"sde": instance(), "y": real_array(np.tile(np.eye(3), (4, 1, 1))), "h": positive_real(),
           "dW": real_array(INC.dW[:, 0]), "I10": real_array(INC.I10[:, 0])}),
    Entry("Stepper.step", STEPPER.step, {"y": np.tile(np.eye(3), (4, 1, 1)), "h": 0.125,
                                         "dW": INC.dW[:, 0], "I10": INC.I10[:, 0], "I": None},
          {"y": real_array(np.tile(np.eye(3), (4, 1, 1))), "h": positive_real(),
           "dW": real_array(INC.dW[:, 0]), "I10": real_array(INC.I10[:, 0])}),
    Entry("Stepper.advance", STEPPER.advance, {"y": np.tile(np.eye(3), (4, 1, 1)), "inc": INC, "trajectory": None},
          {"y": real_array(np.tile(np.eye(3), (4, 1, 1))) + [("one state", np.eye(3)),
                                                             ("fewer paths than inc", np.tile(np.eye(3), (2, 1, 1)))],
           "inc": instance() + [("no I10", sk.Increments(INC.h, INC.dW)),
                                ("two noises", sk.Increments(INC.h, np.zeros((4, 8, 2)), np.zeros((4, 8, 2))))],
           "trajectory": instance(optional=True) + [("wrong shape", np.zeros((8, 4, 3)))]}),
    Entry("sri_step", sri_step,
          {"scheme": "SRI2", "drift": lambda x: -x, "diffusion": lambda x: x[..., None], "x": np.ones((4, 1)),
           "h": 0.1, "dW": np.zeros((4, 1)), "I10": None, "I": None},
          {"scheme": name_choice(), "drift": a_callable(), "diffusion": a_callable(),
           "x": real_array(np.ones((4, 1)), shape=False) + [("no paths axis", np.ones(1))],
           "h": positive_real(), "dW": real_array(np.zeros((4, 1)))}),
    Entry("SRITableau", sk.SRITableau, {key: getattr(sk.SRI2, key) for key in (
        "name", "strong_order", "weak_order", "noise", "citation", "A0", "A1", "B0", "B1", "alpha", "beta1",
        "beta2", "beta3", "beta4")},
          {"name": [("number", 3)], "strong_order": positive_real(), "weak_order": positive_real(),
           "noise": name_choice(), "citation": [("number", 3)],
           "A0": real_array(sk.SRI2.A0) + [("upper triangle", np.ones((3, 3)))],
           "B1": real_array(sk.SRI2.B1), "alpha": real_array(sk.SRI2.alpha) + [("no stages", np.zeros(0))],
           "beta1": real_array(sk.SRI2.beta1), "beta4": real_array(sk.SRI2.beta4)}),
    # Brownian paths and Lévy areas
    Entry("BrownianPaths", sk.BrownianPaths,
          {"n_paths": 4, "n_noise": 2, "T": 1.0, "n_steps": 8, "seed": 3, "levy_area": "mr", "n_terms": None},
          {"n_paths": positive_int(), "n_noise": positive_int(), "T": positive_real(), "n_steps": positive_int(),
           "seed": seed(), "levy_area": name_choice(), "n_terms": positive_int(optional=True)}),
    Entry("BrownianPaths.blocks", PATHS2.blocks, {"paths": range(4), "block_steps": 4, "factors": (1, 2),
                                                  "I10": False, "areas": True},
          {"paths": instance() + [("outside", range(2, 6)), ("empty", range(0)), ("strided", range(0, 4, 2))],
           "block_steps": positive_int() + [("not a divisor", 3)],
           "factors": not_a_sequence() + [("empty", ()), ("zero", (0,)), ("not dividing the block", (1, 8))],
           "I10": flag(), "areas": flag()}),
    Entry("BrownianPaths.increments", PATHS.increments, {"paths": range(2), "factor": 2},
          {"paths": [("string", "x"), ("number", 3)], "factor": positive_int() + [("not a divisor", 3)]}),
    Entry("Increments", sk.Increments, {"h": 0.125, "dW": INC.dW, "I10": INC.I10, "area": None},
          {"h": positive_real(), "dW": real_array(INC.dW) + [("matrix", INC.dW[0])],
           "I10": real_array(INC.I10, optional=True),
           "area": real_array(np.zeros(INC.dW.shape + (1,)), optional=True)}),
    Entry("Increments.coarsen", INC.coarsen, {"factor": 2}, {"factor": positive_int() + [("not a divisor", 3)]}),
    Entry("iterated_integrals", sk.iterated_integrals,
          {"dW": np.ones((4, 2)), "area": np.zeros((4, 2, 2)), "h": 0.1},
          {"dW": real_array(np.ones((4, 2))), "area": real_array(np.zeros((4, 2, 2)), optional=True),
           "h": positive_real()}),
    Entry("mr_terms", sk.mr_terms, {"m": 2, "h": 0.01}, {"m": positive_int(), "h": positive_real()}),
    Entry("mr_areas", sk.mr_areas,
          {"xi": np.ones((4, 2)), "normals": np.ones((4, 15)), "n": 3, "h": 0.01},
          {"xi": real_array(np.ones((4, 2))), "normals": real_array(np.ones((4, 15))),
           "n": positive_int(), "h": positive_real()}),
    # driving
    Entry("simulate", sk.simulate,
          {"sde": SDE, "y0": np.eye(3), "runs": [(sk.Solver("SRI2"), 8)], "brownian": PATHS, "chunk_paths": 2,
           "workers": 1, "executor": None, "progress": False, "save_trajectory": False},
          {"sde": instance(), "y0": real_array(np.eye(3)), "runs": instance() + [
              ("empty", []), ("solver name", [("SRI2", 8)]), ("steps not dividing", [(sk.Solver("SRI2"), 3)]),
              ("zero steps", [(sk.Solver("SRI2"), 0)])],
           "brownian": instance(), "chunk_paths": positive_int(optional=True),
           "workers": positive_int(optional=True), "executor": instance(optional=True),
           "progress": [("number", 3), ("string", "yes")], "save_trajectory": flag()}),
    Entry("solve", sk.solve,
          {"sde": SDE, "y0": np.eye(3), "T": 1.0, "h": 0.25, "solver": sk.Solver("SRI2"), "n_paths": 2,
           "seed": 0, "levy_area": "mr", "n_terms": None},
          {"sde": instance(), "y0": real_array(np.eye(3)), "T": positive_real(), "h": positive_real() +
           [("not dividing T", 0.3)], "solver": instance(optional=True), "n_paths": positive_int(),
           "seed": seed(), "levy_area": name_choice(), "n_terms": positive_int(optional=True)}),
    # studies
    Entry("strong_convergence", sk.strong_convergence,
          {"sde": SDE, "y0": np.eye(3), "T": 1.0, "solvers": {"gEM": sk.Solver("EM")}, "levels": [1, 2],
           "reference": sk.Solver("SRIW1"), "ref_level": 4, "n_paths": 4, "seed": 0, "levy_area": "mr",
           "n_terms": None, "n_bootstrap": 100},
          {"sde": instance(), "y0": real_array(np.eye(3)), "T": positive_real(),
           "solvers": instance() + [("empty", {}), ("names", {"gEM": "EM"})],
           "levels": not_a_sequence() + [("fractional", [1.5, 2]), ("one level", [2]), ("repeated", [2, 2]),
                                   ("negative", [-1, 2]), ("not below ref_level", [2, 4])],
           "reference": instance(), "ref_level": positive_int(), "n_paths": positive_int(), "seed": seed(),
           "levy_area": name_choice(), "n_terms": positive_int(optional=True),
           "n_bootstrap": positive_int() + [("too few", 10)]}),
    Entry("fit_order", sk.fit_order, {"dt": np.array([0.5, 0.25]), "errors": np.array([0.2, 0.1])},
          {"dt": real_array(np.array([0.5, 0.25])) + [("zero step", np.array([0.5, 0.0]))],
           "errors": real_array(np.array([0.2, 0.1])) + [("zero error", np.array([0.2, 0.0]))]}),
    Entry("bootstrap_orders", sk.bootstrap_orders,
          {"dt": np.array([0.5, 0.25]), "path_errors": np.ones((5, 2)), "n_bootstrap": 10, "seed": 1},
          {"dt": real_array(np.array([0.5, 0.25])), "path_errors": real_array(np.ones((5, 2))),
           "n_bootstrap": positive_int(), "seed": seed()}),
    Entry("expectation", sk.expectation,
          {"sde": SDE, "y0": np.eye(3), "runs": [(sk.Solver("EM"), 4)], "brownian": PATHS, "phi": PHI,
           "chunk_paths": 2, "workers": 1, "executor": None, "progress": False},
          {"sde": instance(), "y0": real_array(np.eye(3)), "runs": instance(), "brownian": instance(),
           "phi": a_callable() + [("wrong output", lambda y: "x"), ("nan output", lambda y: np.full((len(y), 2),
                                                                                                       np.nan))],
           "chunk_paths": positive_int(optional=True), "workers": positive_int(optional=True)}),
    Entry("weak_convergence", sk.weak_convergence,
          {"sde": SDE, "y0": np.eye(3), "T": 1.0, "solvers": {"gEM": sk.Solver("EM")}, "phi": PHI,
           "levels": [1, 2], "n_paths": 8, "exact": np.eye(3).ravel(), "seed": 0, "n_bootstrap": 100},
          {"sde": instance(), "y0": real_array(np.eye(3)), "T": positive_real(),
           "solvers": instance() + [("empty", {})], "phi": a_callable(), "levels": not_a_sequence() + [
               ("fractional", [1.5, 2]), ("one level", [2])], "n_paths": positive_int(),
           "exact": real_array(np.eye(3).ravel()), "seed": seed(), "n_bootstrap": positive_int()}),
    Entry("verdict", verdict, {"order_ci": [0.95, 1.02], "claim": 1.0, "tolerance": 0.1},
          {"order_ci": real_array(np.array([0.95, 1.02])) + [("reversed", [1.02, 0.95])],
           "claim": [("nan", math.nan), ("string", "1"), ("None", None)], "tolerance": positive_real()}),
    Entry("verdict[rule]", verdict, {"order_ci": [0.3, 0.45], "claim": None, "rule": "control"},
          {"rule": name_choice()}),
    Entry("format_order", skb.format_order, {"order": 0.7, "order_ci": [0.6, 0.8]},
          {"order_ci": real_array(np.array([0.6, 0.8]))}),
    Entry("noise_free_study", sk.noise_free_study,
          {"errors": {"a": [0.4, 0.2, 0.1]}, "dt": [1.0, 0.5, 0.25], "expected": {"a": 1.0}, "levels": [0, 1, 2],
           "T": 1.0, "rule": "claim"},
          {"errors": instance() + [("empty", {}), ("negative", {"a": [-0.4, 0.2, 0.1]})],
           "dt": real_array(np.array([1.0, 0.5, 0.25])), "expected": instance() + [("missing", {"b": 1.0})],
           "levels": not_a_sequence() + [("one level", [2])], "T": positive_real(), "rule": name_choice()}),
    Entry("studies_table", skb.studies_table, {"studies": {"AUV": STUDY}, "claims": None},
          {"studies": instance() + [("study not in a dict", STUDY), ("values not studies", {"AUV": 3})],
           "claims": [("list", [0.5]), ("number", 3)]}),
    Entry("ConvergenceStudy.table", STUDY.table, {"claims": {"gEM": 0.5}}, {"claims": [("list", [0.5]),
                                                                                       ("number", 3)]}),
    Entry("quadrature_mean", quadrature_mean,
          {"sde": CONSTANT_SDE, "solver": sk.Solver("EM"), "y0": np.eye(3), "T": 1.0, "n_steps": 4, "nodes": 8},
          {"sde": instance() + [("not constant", SDE)], "solver": instance(),
           "y0": real_array(np.eye(3)), "T": positive_real(), "n_steps": positive_int(), "nodes": positive_int()}),
    Entry("SchemeConvergence.of", sk.SchemeConvergence.of,
          {"label": "gEM", "solver": sk.Solver("EM"), "dt": np.array([0.5, 0.25]), "path_errors": np.ones((5, 2)),
           "n_noise": 1, "n_bootstrap": 10},
          {"solver": instance(), "dt": real_array(np.array([0.5, 0.25])),
           "path_errors": real_array(np.ones((5, 2))) + [("negative", -np.ones((5, 2)))],
           "n_bootstrap": positive_int()}),
    Entry("save_json", skb.save_json, {"directory": OUTPUTS, "name": "record", "data": {"a": 1}},
          {"directory": [("number", 3), ("None", None)], "name": [("empty", ""), ("path", "a/b"), ("number", 3)],
           "data": [("array", np.ones(2)), ("nan", {"a": math.nan}), ("object", object())]}),
    # the stochastic LLG model (chapter 8)
    Entry("llg_sde", sk.models.llg_sde, {"field": (0.0, 0.0, 1.0), "alpha": 0.1, "sigma": 0.5},
          {"field": real_array(np.array([0.0, 0.0, 1.0])),
           "alpha": [("negative", -0.1), ("nan", math.nan), ("string", "0.1"), ("None", None)],
           "sigma": positive_real()}),
    Entry("llg_equation", sk.models.llg_equation, {"m": np.array([[1.0, 0.0, 0.0]]), "field": (0.0, 0.0, 1.0),
                                            "alpha": 0.1, "sigma": 0.5},
          {"m": real_array(np.array([[1.0, 0.0, 0.0]])), "field": real_array(np.array([0.0, 0.0, 1.0])),
           "alpha": [("negative", -0.1), ("None", None)], "sigma": positive_real()}),
    Entry("llg_xi", sk.models.llg_xi, {"alpha": 0.1, "field": (0.0, 0.0, 1.0), "sigma": 0.5},
          {"alpha": [("negative", -0.1), ("None", None)], "field": real_array(np.array([0.0, 0.0, 1.0])),
           "sigma": positive_real()}),
    Entry("llg_sigma", sk.models.llg_sigma, {"xi": 2.0, "alpha": 0.1, "field": (0.0, 0.0, 1.0)},
          {"xi": positive_real(), "alpha": positive_real(),
           "field": real_array(np.array([0.0, 0.0, 1.0])) + [("zero", np.zeros(3))]}),
    Entry("field_direction", sk.models.field_direction, {"field": (0.0, 0.0, 2.0)},
          {"field": real_array(np.array([0.0, 0.0, 2.0])) + [("zero", np.zeros(3))]}),
    Entry("langevin", sk.models.langevin, {"xi": 2.0},
          {"xi": [("negative", -0.1), ("nan", math.nan), ("inf", math.inf), ("string", "2"), ("None", None)]}),
    Entry("boltzmann_density", sk.models.boltzmann_density, {"x": 0.5, "xi": 2.0},
          {"x": [("outside [-1, 1]", 1.5), ("nan", math.nan), ("string", "x")],
           "xi": [("negative", -1.0), ("nan", math.nan), ("None", None)]}),
    Entry("sphere_quadrature", sk.models.sphere_quadrature, {"n_theta": 4, "n_phi": 8},
          {"n_theta": positive_int(), "n_phi": positive_int()}),
    Entry("Alignment", sk.models.Alignment, {"field": (0.0, 0.0, 1.0)},
          {"field": real_array(np.array([0.0, 0.0, 1.0])) + [("zero", np.zeros(3))]}),
    Entry("AlignmentHistogram", sk.models.AlignmentHistogram, {"field": (0.0, 0.0, 1.0), "edges": np.linspace(-1, 1, 5)},
          {"field": [("zero", np.zeros(3)), ("None", None)],
           "edges": real_array(np.linspace(-1, 1, 5), shape=False) + [("decreasing", np.linspace(1, -1, 5)),
                                                                     ("not to 1", np.linspace(-1, 0.5, 5))]}),
    Entry("Chapter", skb.Chapter, {"name": "99_bad_input", "output_dir": OUTPUTS, "title": ""},
          {"name": [("empty", ""), ("number", 3), ("None", None)], "output_dir": [("number", 3), ("None", None)]}),
    Entry("Chapter.claim", skb.Chapter("99_bad_input", OUTPUTS).claim,
          {"claim": "order", "setup": "(A)", "verdict": "reproduces", "paper": 1.0, "measured": 1.0, "lo": 0.9,
           "hi": 1.1, "rule": "claim"},
          {"claim": [("empty", ""), ("number", 3)], "setup": [("empty", ""), ("None", None)],
           "verdict": [("empty", ""), ("None", None)], "measured": [("nan", math.nan), ("inf", math.inf)],
           "lo": [("nan", math.nan)], "rule": [("empty", ""), ("number", 1)]}),
    Entry("save_figure", skb.save_figure, {"fig": FIGURE, "directory": OUTPUTS, "name": "figure", "data": {}},
          {"fig": instance(), "directory": [("number", 3)], "name": [("empty", ""), ("path", "a/b")],
           "data": [("nan", [math.nan])]}),
    Entry("Statistics.of", sk.Statistics.of, {"values": np.ones((3, 2))},
          {"values": real_array(np.ones((3, 2)), shape=False) + [("scalar", 1.0), ("no rows", np.ones((0, 2)))]}),
    Entry("Statistics.half_width", STATS.half_width, {"z": 1.96}, {"z": positive_real()}),
    # models
    Entry("auv_parameters", sk.auv_parameters, {"n_noise": 2}, {"n_noise": positive_int()}),
    Entry("AUVParameters", sk.AUVParameters, {},
          {"inertia": instance() + [("one row", ((3.0, 1.0, 2.0),)), ("zero inertia", ((0, 1, 2), (1, 1, 1)))],
           "mass": instance() + [("negative mass", ((-20.0, 55.0, 101.0), (55.0, 78.0, 120.0)))],
           "y0": real_array(sk.auv_initial_value())}),
    Entry("auv_sde", sk.auv_sde, {"params": None}, {"params": instance(optional=True)}),
    Entry("auv_initial_value", sk.auv_initial_value, {"params": None}, {"params": instance(optional=True)}),
    Entry("auv_casimirs", sk.auv_casimirs, {"y": np.ones((2, 6))}, {"y": real_array(np.ones((2, 6)))}),
    Entry("sphere_sde", sk.models.sphere_sde, {"kappa": 1.0, "sigma": 0.5, "axis": (0.0, 0.0, 1.0)},
          {"kappa": [("nan", math.nan), ("inf", math.inf), ("string", "1"), ("None", None), ("negative", -1.0)],
           "sigma": positive_real(), "axis": real_array(np.array([0.0, 0.0, 1.0])) + [("zero", np.zeros(3))]}),
]


# --- User maps that are wrong, found at the first solve ---------------------------------

def _constant(shape_of):
    return lambda y: np.ones(shape_of(y))


MAP_MISTAKES = {
    "wrong algebra dimension": lambda y: np.ones((y.shape[0], 4)),
    "no paths axis": lambda y: np.ones(3),
    "paths axis only": lambda y: np.ones(y.shape[0]),
    "transposed": lambda y: np.ones((3, y.shape[0])),
    "NaN": lambda y: np.full((y.shape[0], 3), np.nan),
    "inf": lambda y: np.full((y.shape[0], 3), np.inf),
    "a list": lambda y: "x",
}


def map_cases():
    for n_paths in (1, 2):
        for mistake, bad in MAP_MISTAKES.items():
            yield f"f0 {mistake}, n_paths={n_paths}", n_paths, "f0", sk.ManifoldSDE(SO3, bad, (vector_field,))
            yield f"f[1] {mistake}, n_paths={n_paths}", n_paths, "f[1]", sk.ManifoldSDE(
                SO3, vector_field, (vector_field, bad))
            yield f"f_jvp[0] {mistake}, n_paths={n_paths}", n_paths, "f_jvp[0]", sk.ManifoldSDE(
                SO3, vector_field, (vector_field,), (lambda y, dy, bad=bad: bad(y),))
            user_action = sk.Action("user", sk.so3, (3, 3), lambda omega, y, bad=bad: bad(y), generator_zero)
            yield f"action.act {mistake}, n_paths={n_paths}", n_paths, "action.act", sk.ManifoldSDE(
                user_action, vector_field, (vector_field,))


# --- Running the cases ------------------------------------------------------------------

def run_case(entry: Entry, arg: str, value):
    """Call ``entry`` with ``arg`` replaced; return the exception, or None when it passed."""
    kwargs = dict(entry.valid, **{arg: value})
    try:
        result = entry.call(**kwargs)
        if hasattr(result, "__next__"):  # generators must check at the call, before iterating
            return None
    except Exception as exc:  # noqa: BLE001 - any exception is inspected by the caller
        return exc
    return None


def raised_in_package(exc: BaseException) -> bool:
    frames = traceback.extract_tb(exc.__traceback__)
    return bool(frames) and Path(frames[-1].filename).resolve().is_relative_to(PACKAGE)


def verdict(exc: BaseException | None, name: str) -> str | None:
    """None if ``exc`` is a good report about ``name``, else what is wrong."""
    if exc is None:
        return "accepted silently"
    if not isinstance(exc, (ValueError, TypeError)):
        return f"raised {type(exc).__name__}, not ValueError/TypeError: {exc}"
    if f"`{name}`" not in str(exc) and f"`{name.split('[')[0]}" not in str(exc):
        return f"message does not name `{name}`: {exc}"
    if not raised_in_package(exc):
        return f"raised outside srkmk ({traceback.extract_tb(exc.__traceback__)[-1].filename}): {exc}"
    return None


ARGUMENT_CASES = [c for entry in ENTRIES for c in entry.cases()]


@pytest.mark.parametrize("case, entry, arg, value", ARGUMENT_CASES, ids=[c[0] for c in ARGUMENT_CASES])
def test_bad_argument_is_rejected_at_the_call(case, entry, arg, value):
    problem = verdict(run_case(entry, arg, value), entry.expected_name.get(arg, arg))
    assert problem is None, f"{case}: {problem}"


def test_every_valid_call_passes():
    # The battery means something only if the unmutated calls succeed.
    for entry in ENTRIES:
        result = entry.call(**entry.valid)
        if hasattr(result, "__next__"):
            next(result)


def test_every_public_callable_is_in_the_battery():
    covered = {entry.name.split(".")[0] for entry in ENTRIES}
    exempt = {"LieAlgebra", "DexpinvOperator", "LieAlgebraSDE", "TableauPlan", "SchemeConvergence",
              "ConvergenceStudy", "WeakConvergence", "WeakStudy", "rotation", "se3_dual",
              "machine"}  # machine() takes no arguments
    public = {name for space in (sk, sk.models, skb) for name in space.__all__
              if callable(getattr(space, name)) and not isinstance(getattr(space, name), type)
              or name in {"Action", "AffineMaps", "RowMaps", "ManifoldSDE", "Solver", "BrownianPaths",
                          "Increments", "Statistics", "AUVParameters", "Chapter", "Alignment",
                          "AlignmentHistogram", "Manifold"}}
    assert public - exempt <= covered, sorted(public - exempt - covered)


MAP_CASES = list(map_cases())


@pytest.mark.parametrize("case, n_paths, name, sde", MAP_CASES, ids=[c[0] for c in MAP_CASES])
def test_wrong_user_map_is_named_at_the_first_solve(case, n_paths, name, sde):
    try:
        sk.solve(sde, np.eye(3), 1.0, 0.5, sk.Solver("EM", q=0), n_paths=n_paths)
        exc = None
    except Exception as error:  # noqa: BLE001
        exc = error
    problem = verdict(exc, name)
    assert problem is None, f"{case}: {problem}"


def listing() -> str:
    """Every case and what it raises, as a Markdown table."""
    rows = ["| case | raises |", "|---|---|"]
    for case, entry, arg, value in ARGUMENT_CASES:
        exc = run_case(entry, arg, value)
        rows.append(f"| `{case}` | {type(exc).__name__ if exc else 'nothing'}: {exc} |")
    for case, n_paths, name, sde in MAP_CASES:
        try:
            sk.solve(sde, np.eye(3), 1.0, 0.5, sk.Solver("EM", q=0), n_paths=n_paths)
            rows.append(f"| `{case}` | nothing |")
        except Exception as exc:  # noqa: BLE001
            rows.append(f"| `{case}` | {type(exc).__name__}: {exc} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(listing())
