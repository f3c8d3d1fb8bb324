"""Fair numpy baselines: Rößler's SRI schemes in R^D, written the way a careful user would.

"A baseline is the best honest version of the other way." These functions are what a
numerical analyst would write in plain numpy to integrate Eq. (1) in its ambient coordinates,
without srkmk's Lie-algebra machinery or compiled kernels:

* the increments are drawn before the time loop (here taken from a :class:`srkmk.BrownianPaths`,
  so that errors are measured on the same paths as srkmk's; :func:`component_major`);
* arrays are component-major, the state is ``(D, paths)`` with the path index innermost and
  contiguous, so every arithmetic operation runs over a whole row of paths;
* nothing is concatenated or stacked in the loop; the fields write rows of preallocated arrays.

The schemes are Rößler's SRI class (Rößler 2010, SIAM J. Numer. Anal. 48(3), 922–952), read
from the same :class:`srkmk.SRITableau` data srkmk uses (EM, SRI2, SRIW1), in the two forms
written in :mod:`srkmk.tableaux`: the scalar-noise form (:func:`sri_scalar_noise`, m = 1) and
the general-noise form with the double integrals I_(l,k) (:func:`sri_general_noise`, any m).
The same schemes, applied to the same ambient coefficients, are srkmk's
``Solver(scheme, form="ambient")``; ``tests/test_workprecision.py`` checks that both agree on
the same paths to rounding.

Two models come with their ambient coefficients written out by hand, component-major:
:func:`auv_fields` (the underwater vehicle, m = 1, with its analytic Itô drift) and
:func:`sphere_fields` (Brownian motion with drift on S², m = 3).

Two comparisons for the benchmark (:mod:`srkmk.bench`), on the AUV: :func:`sriw1_written_out`,
SRIW1 written out by hand on the same fields (what :func:`sri_scalar_noise` must be at least as
fast as), and :func:`paths_first_auv`, the older paths-first style (normals drawn in the loop,
``hstack`` per field) that a fair baseline avoids.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import _validation as check
from ..brownian import Increments
from ..levy import i10
from ..models.auv import AUVParameters, auv_initial_value
from ..models.sphere import sphere_parameters
from ..tableaux import get_scheme


# --- increments -------------------------------------------------------------------------------

def component_major(increments: Increments) -> dict:
    """The increments of a block (srkmk's paths-first :class:`srkmk.Increments`) time-major and
    component-major, with the path index last and contiguous, as the schemes below read them.

    Parameters
    ----------
    increments : Increments
        E.g. ``BrownianPaths(...).increments()``, with I_(1,0); dW of shape (paths, steps, m).

    Returns
    -------
    dict
        ``"h"`` (float); ``"dW"`` and ``"I10"`` of shape (steps, m, paths); for m > 1 also
        ``"I"``, the double integrals I_(l,k) (Lévy areas included), shape (steps, m, m, paths).
    """
    check.instance("increments", increments, Increments, "srkmk.BrownianPaths(200, 1, 1.0, 2**10).increments()")
    inc = increments
    if inc.I10 is None:
        raise ValueError("`increments` must carry I_(1,0); take them from BrownianPaths.increments().")
    out = {"h": inc.h,
           "dW": np.ascontiguousarray(inc.dW.transpose(1, 2, 0)),
           "I10": np.ascontiguousarray(inc.I10.transpose(1, 2, 0))}
    if inc.dW.shape[2] > 1:
        out["I"] = np.ascontiguousarray(inc.iterated().transpose(1, 2, 3, 0))
    return out


# --- the two forms of an SRI step, looped over time -------------------------------------------

def _initial(x0, n_paths: int) -> np.ndarray:
    x0 = check.real_array("x0", x0)
    if x0.ndim == 1:
        return np.repeat(x0[:, None], n_paths, axis=1)
    if x0.ndim != 2 or x0.shape[1] != n_paths:
        raise ValueError(f"`x0` must have shape (D,) or (D, paths) = (D, {n_paths}), got {x0.shape}.")
    return np.array(x0, dtype=float, order="C")


def _entries(A, B, i):
    return [(j, float(A[i, j]), float(B[i, j])) for j in range(i) if A[i, j] or B[i, j]]


def _same_points(h0, h1) -> tuple[list[int], list[int]]:
    """For each stage i, the first stage whose H0 point (and H1 point) is the same combination as
    stage i's: a field is evaluated once per distinct point. (SRIW1's H0_3 is X, as H0_1 is: its
    drift is a(X), which the stage A1_43 reads.)"""
    first0, first1, seen0, seen1 = [], [], {}, {}
    for e0, e1 in zip(h0, h1):
        first0.append(seen0.setdefault(tuple((first0[j], A, first1[j], B) for j, A, B in e0), len(first0)))
        first1.append(seen1.setdefault(tuple((first0[j], A, first1[j], B) for j, A, B in e1), len(first1)))
    return first0, first1


def sri_scalar_noise(scheme, drift: Callable, diffusion: Callable, x0, h: float, dW, I10=None) -> np.ndarray:
    """Rößler's scalar-noise SRI scheme (m = 1) for dX = a(X) dt + b(X) dW, in numpy.

    With I_(1,1) = (ΔW² − h)/2 and I_(1,1,1) = (ΔW³ − 3hΔW)/6 (Rößler 2010, scalar-noise SRI; :mod:`srkmk.tableaux`):

        H0_i = X + Σ_j A0_ij a(H0_j) h + Σ_j B0_ij b(H1_j) I_(1,0)/h
        H1_i = X + Σ_j A1_ij a(H0_j) h + Σ_j B1_ij b(H1_j) √h
        X'   = X + Σ_i α_i a(H0_i) h + Σ_i (β1_i ΔW + β2_i I_(1,1)/√h + β3_i I_(1,0)/h
                                            + β4_i I_(1,1,1)/h) b(H1_i)

    Parameters
    ----------
    scheme : str or SRITableau
        ``"EM"``, ``"SRI2"`` or ``"SRIW1"``.
    drift, diffusion : callable ``(D, paths) -> (D, paths)``
        a(X) and b(X), component-major.
    x0 : array, shape (D,) or (D, paths)
    h : float
        The step.
    dW, I10 : array, shape (steps, paths) or (steps, 1, paths)
        ΔW and I_(1,0) on every step; I10 only for schemes that read it (SRIW1).

    Returns
    -------
    ndarray, shape (D, paths)
        The states after all steps.
    """
    t = get_scheme(scheme)
    h = check.positive_float("h", h)
    dW = check.real_array("dW", dW)
    if dW.ndim == 3 and dW.shape[1] == 1:
        dW = dW[:, 0]
    if dW.ndim != 2:
        raise ValueError(f"`dW` must have shape (steps, paths) or (steps, 1, paths), got {dW.shape}.")
    if t.needs_I10:
        if I10 is None:
            raise ValueError(f"`I10` is required by scheme {t.name!r}; pass I_(1,0) on every step.")
        I10 = check.real_array("I10", I10).reshape(dW.shape)
    x = _initial(x0, dW.shape[1])
    s, sqrt_h = t.stages, float(np.sqrt(h))
    h0 = [_entries(t.A0, t.B0, i) for i in range(s)]
    h1 = [_entries(t.A1, t.B1, i) for i in range(s)]
    first0, first1 = _same_points(h0, h1)
    # every a(H0_j) and b(H1_j) is read from the first stage at the same point
    h0, h1 = ([[(first0[j], A, first1[j], B) for j, A, B in e] for e in rows] for rows in (h0, h1))
    alpha = [(first0[i], float(a) * h) for i, a in enumerate(t.alpha) if a]
    weights = [(first1[i], float(t.beta1[i]), float(t.beta2[i]), float(t.beta3[i]), float(t.beta4[i]))
               for i in range(s) if t.beta1[i] or t.beta2[i] or t.beta3[i] or t.beta4[i]]
    used_a = {i for i, _ in alpha} | {ja for e in h0 + h1 for ja, A, _, _ in e if A}
    used_b = {i for i, *_ in weights} | {jb for e in h0 + h1 for _, _, jb, B in e if B}
    needs_I10 = t.needs_I10
    a_vals, b_vals = [None] * s, [None] * s
    for n in range(dW.shape[0]):
        w = dW[n]
        i10 = I10[n] / h if needs_I10 else None
        for i in range(s):
            if i in used_a:
                stage = x
                for ja, A, jb, B in h0[i]:
                    stage = stage + (A * h) * a_vals[ja] if A else stage
                    stage = stage + B * b_vals[jb] * i10 if B else stage
                a_vals[i] = drift(stage)
            if i in used_b:
                stage = x
                for ja, A, jb, B in h1[i]:
                    stage = stage + (A * h) * a_vals[ja] if A else stage
                    stage = stage + (B * sqrt_h) * b_vals[jb] if B else stage
                b_vals[i] = diffusion(stage)
        i11 = (w * w - h) / (2.0 * sqrt_h)                   # I_(1,1)/√h
        i111 = (w * w - 3.0 * h) * w / (6.0 * h)             # I_(1,1,1)/h
        out = x
        for i, ah in alpha:
            out = out + ah * a_vals[i]
        for i, b1, b2, b3, b4 in weights:
            weight = b1 * w
            if b2:
                weight = weight + b2 * i11
            if b3:
                weight = weight + b3 * i10
            if b4:
                weight = weight + b4 * i111
            out = out + b_vals[i] * weight
        x = out
    return x


def sri_general_noise(scheme, drift: Callable, column: Callable, x0, h: float, dW, I) -> np.ndarray:
    """Rößler's general-noise SRI scheme (any m) for dX = a(X) dt + Σ_k b^k(X) dW_k, in numpy.

    With the double integrals I_(l,k) (Rößler 2010, general-noise SRI, in the form written in
    :mod:`srkmk.tableaux`):

        H0_i    = X + Σ_j A0_ij a(H0_j) h
        H^(k)_i = X + Σ_j A1_ij a(H0_j) h + Σ_j Σ_l B1_ij b^l(H^(l)_j) I_(l,k)/√h
        X'      = X + Σ_i α_i a(H0_i) h + Σ_i Σ_k (β1_i ΔW_k + β2_i √h) b^k(H^(k)_i)

    Parameters
    ----------
    scheme : str or SRITableau
        ``"EM"`` or ``"SRI2"``.
    drift : callable ``(D, paths) -> (D, paths)``
    column : callable ``(k, (D, paths)) -> (D, paths)``
        The k-th diffusion column b^{k+1}, k = 0..m−1.
    x0 : array, shape (D,) or (D, paths)
    h : float
    dW : array, shape (steps, m, paths)
    I : array, shape (steps, m, m, paths)
        I_(l,k) on every step (only read by schemes with nonzero B1).

    Returns
    -------
    ndarray, shape (D, paths)
    """
    t = get_scheme(scheme)
    h = check.positive_float("h", h)
    dW = check.real_array("dW", dW, ndim=3)
    steps, m, paths = dW.shape
    uses_I = bool(t.B1.any())
    if uses_I:
        I = check.real_array("I", I)
        if I.shape != (steps, m, m, paths):
            raise ValueError(f"`I` must have shape (steps, m, m, paths) = {(steps, m, m, paths)}, got {I.shape}.")
    x = _initial(x0, paths)
    s, sqrt_h = t.stages, float(np.sqrt(h))
    h0 = [[(j, float(t.A0[i, j])) for j in range(i) if t.A0[i, j]] for i in range(s)]
    h1 = [_entries(t.A1, t.B1, i) for i in range(s)]
    alpha = [(i, float(a) * h) for i, a in enumerate(t.alpha) if a]
    weights = [(i, float(t.beta1[i]), float(t.beta2[i])) for i in range(s) if t.beta1[i] or t.beta2[i]]
    used_a = {i for i, _ in alpha} | {j for e in h1 for j, A, _ in e if A} | {j for e in h0 for j, _ in e}
    used_b = {i for i, *_ in weights} | {j for e in h1 for j, _, B in e if B}
    a_vals, b_vals = [None] * s, [None] * s          # b_vals[i][k] = b^k(H^(k)_i), (D, paths)
    for n in range(steps):
        for i in range(s):
            if i in used_a:
                stage = x
                for j, A in h0[i]:
                    stage = stage + (A * h) * a_vals[j]
                a_vals[i] = drift(stage)
            if i in used_b:
                base = x
                for j, A, _ in h1[i]:
                    base = base + (A * h) * a_vals[j] if A else base
                cols = []
                for k in range(m):
                    stage = base
                    for j, _, B in h1[i]:
                        if B:
                            for l_ in range(m):
                                stage = stage + b_vals[j][l_] * ((B / sqrt_h) * I[n, l_, k])
                    cols.append(column(k, stage))
                b_vals[i] = cols
        out = x
        for i, ah in alpha:
            out = out + ah * a_vals[i]
        for i, b1, b2 in weights:
            for k in range(m):
                weight = b1 * dW[n, k]
                if b2:
                    weight = weight + b2 * sqrt_h
                out = out + b_vals[i][k] * weight
        x = out
    return x


def sriw1_written_out(drift: Callable, diffusion: Callable, x0, h: float, dW, I10) -> np.ndarray:
    """Rößler's SRI1W1 for scalar noise written out by hand, component-major: the straightforward
    numpy version of ``sri_scalar_noise("SRIW1", ...)``, which reads the same scheme from its tableau.

    With I_(1,1) = (ΔW² − h)/2 and I_(1,1,1) = (ΔW³ − 3hΔW)/6 (Rößler 2010, SRI1W1; :mod:`srkmk.tableaux`):

        a = a(X), b = b(X)
        b2 = b(X + h a/4 + √h b/2),  b3 = b(X + h a − √h b),
        b4 = b(X + h a/4 + √h (−5 b + 3 b2 + b3/2)),  a2 = a(X + 3h a/4 + 3 b I_(1,0)/(2h))
        X' = X + h (a + 2 a2)/3 + (−ΔW − I_(1,1)/√h + 2 I_(1,0)/h − 2 I_(1,1,1)/h) b
               + (4ΔW/3 + 4 I_(1,1)/(3√h) − 4 I_(1,0)/(3h) + 5 I_(1,1,1)/(3h)) b2
               + (2ΔW/3 − I_(1,1)/(3√h) − 2 I_(1,0)/(3h) − 2 I_(1,1,1)/(3h)) b3 + (I_(1,1,1)/h) b4

    Parameters and result as :func:`sri_scalar_noise` (``I10`` required).
    """
    h = check.positive_float("h", h)
    dW = check.real_array("dW", dW)
    dW = dW.reshape(dW.shape[0], dW.shape[-1])
    I10 = check.real_array("I10", I10).reshape(dW.shape)
    x = _initial(x0, dW.shape[1])
    for w, J in zip(dW, I10):
        x = _sriw1_step(x, h, w, J, drift, diffusion)
    return x


def _sriw1_step(x, h: float, w, J, drift: Callable, diffusion: Callable):
    """One step of SRI1W1 written out (the formula of :func:`sriw1_written_out`), in whatever
    layout ``x``, ``w`` = ΔW and ``J`` = I_(1,0) broadcast in."""
    sh = float(np.sqrt(h))
    I11, I111 = (w * w - h) / 2, (w**3 - 3 * h * w) / 6
    a, b = drift(x), diffusion(x)
    b2 = diffusion(x + 0.25 * h * a + 0.5 * sh * b)
    b3 = diffusion(x + h * a - sh * b)
    b4 = diffusion(x + 0.25 * h * a + sh * (-5 * b + 3 * b2 + 0.5 * b3))
    a2 = drift(x + 0.75 * h * a + 1.5 * b * (J / h))
    return (x + h * (a + 2 * a2) / 3
            + (-w - I11 / sh + 2 * J / h - 2 * I111 / h) * b
            + (4 * w / 3 + 4 * I11 / (3 * sh) - 4 * J / (3 * h) + 5 * I111 / (3 * h)) * b2
            + (2 * w / 3 - I11 / (3 * sh) - 2 * J / (3 * h) - 2 * I111 / (3 * h)) * b3
            + (I111 / h) * b4)


def _cross(a, b):
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def paths_first_auv(scheme: str, n_paths: int, n_steps: int, T: float = 1.0, seed=0, increments=None,
                    params: AUVParameters | None = None) -> np.ndarray:
    """EM, SRI2 or SRIW1 for the AUV in R⁶ with its analytic Itô drift, paths first: the state is
    (paths, 6), the normals are drawn in the loop and each field is put together with ``hstack``.

    ``increments`` = (ΔW, I_(1,0)), each (n_steps, n_paths), replaces the normals drawn here
    (for checking against srkmk). Returns the final states (n_paths, 6).
    """
    if scheme not in ("EM", "SRI2", "SRIW1"):
        raise ValueError(f"`scheme` must be 'EM', 'SRI2' or 'SRIW1', got {scheme!r}.")
    (a0, b0), (a1, b1) = [(s[:3], s[3:]) for s in (params or AUVParameters()).scalings]

    def field(y, a, b):  # F(y) = (π × aπ + p × bp, p × aπ)
        pi, p = y[:, :3], y[:, 3:]
        return np.hstack([_cross(pi, a * pi) + _cross(p, b * p), _cross(p, a * pi)])

    def drift(y):  # F_0 + ½ F_1' F_1
        pi, p = y[:, :3], y[:, 3:]
        F = field(y, a1, b1)
        vpi, vp = F[:, :3], F[:, 3:]
        dF = np.hstack([_cross(vpi, a1 * pi) + _cross(pi, a1 * vpi) + _cross(vp, b1 * p) + _cross(p, b1 * vp),
                        _cross(vp, a1 * pi) + _cross(p, a1 * vpi)])
        return field(y, a0, b0) + 0.5 * dF

    rng = np.random.default_rng(seed)
    h = T / n_steps
    sh = np.sqrt(h)
    y = np.tile(auv_initial_value(params), (n_paths, 1))
    for n in range(n_steps):
        if increments is None:
            dW = sh * rng.standard_normal((n_paths, 1))
            I10 = i10(h, dW, rng.standard_normal((n_paths, 1)))
        else:
            dW, I10 = increments[0][n][:, None], increments[1][n][:, None]
        if scheme == "SRIW1":  # Rößler (2010), SRI1W1
            y = _sriw1_step(y, h, dW, I10, drift, lambda z: field(z, a1, b1))
            continue
        a, b = drift(y), field(y, a1, b1)
        if scheme == "EM":
            y = y + h * a + dW * b
        else:  # Rößler (2010), SRI2, scalar noise
            bp, bm = field(y + h * a + sh * b, a1, b1), field(y + h * a - sh * b, a1, b1)
            y = y + 0.5 * h * (a + drift(y + h * a)) + dW * b + (dW * dW - h) / (4 * sh) * (bp - bm)
    return y


# --- two models, their ambient coefficients written out ----------------------------------------

def auv_fields(params: AUVParameters | None = None) -> tuple[Callable, Callable]:
    """The underwater vehicle's ambient coefficients in R⁶, component-major (m = 1).

    With a = I⁻¹ and b = M⁻¹ as diagonals, the Kirchhoff field is
    F(y) = (π × aπ + p × bp, p × aπ), y = (π, p), and its derivative
    F'(y)[v] = (v_π × aπ + π × a v_π + v_p × bp + p × b v_p, v_p × aπ + p × a v_π).
    The Itô drift of Eq. (1) is F_0(y) + ½ F_1'(y) F_1(y), the diffusion F_1(y)
    (the paper's Sec. 4; :mod:`srkmk.models.auv`). Each cross product is written out row by
    row on rows of paths, with the diagonal entries as Python floats.

    Returns
    -------
    drift, diffusion : callable ``(6, paths) -> (6, paths)``
    """
    if params is not None and not isinstance(params, AUVParameters):
        raise TypeError(f"`params` must be AUVParameters or None, got {params!r}.")
    params = params or AUVParameters()
    if params.n_noise != 1:
        raise ValueError(f"`params` must have one noise for this baseline, got m = {params.n_noise}.")
    (a0, b0), (a1, b1) = [(tuple(map(float, s[:3])), tuple(map(float, s[3:]))) for s in params.scalings]

    def field(y, a, b, out):
        # (π × aπ + p × bp, p × aπ), one row at a time
        x0, x1, x2, p0, p1, p2 = y
        w0, w1, w2 = a[0] * x0, a[1] * x1, a[2] * x2
        u0, u1, u2 = b[0] * p0, b[1] * p1, b[2] * p2
        out[0] = x1 * w2 - x2 * w1 + p1 * u2 - p2 * u1
        out[1] = x2 * w0 - x0 * w2 + p2 * u0 - p0 * u2
        out[2] = x0 * w1 - x1 * w0 + p0 * u1 - p1 * u0
        out[3] = p1 * w2 - p2 * w1
        out[4] = p2 * w0 - p0 * w2
        out[5] = p0 * w1 - p1 * w0
        return out

    def diffusion(y):
        return field(y, a1, b1, np.empty_like(y))

    def drift(y):
        # F_0(y) + ½ F_1'(y)[v], v = F_1(y)
        out = field(y, a0, b0, np.empty_like(y))
        v = field(y, a1, b1, np.empty_like(y))
        x0, x1, x2, p0, p1, p2 = y
        v0, v1, v2, q0, q1, q2 = v
        w0, w1, w2 = a1[0] * x0, a1[1] * x1, a1[2] * x2          # aπ
        z0, z1, z2 = a1[0] * v0, a1[1] * v1, a1[2] * v2          # a v_π
        u0, u1, u2 = b1[0] * p0, b1[1] * p1, b1[2] * p2          # bp
        r0, r1, r2 = b1[0] * q0, b1[1] * q1, b1[2] * q2          # b v_p
        out[0] += 0.5 * (v1 * w2 - v2 * w1 + x1 * z2 - x2 * z1 + q1 * u2 - q2 * u1 + p1 * r2 - p2 * r1)
        out[1] += 0.5 * (v2 * w0 - v0 * w2 + x2 * z0 - x0 * z2 + q2 * u0 - q0 * u2 + p2 * r0 - p0 * r2)
        out[2] += 0.5 * (v0 * w1 - v1 * w0 + x0 * z1 - x1 * z0 + q0 * u1 - q1 * u0 + p0 * r1 - p1 * r0)
        out[3] += 0.5 * (q1 * w2 - q2 * w1 + p1 * z2 - p2 * z1)
        out[4] += 0.5 * (q2 * w0 - q0 * w2 + p2 * z0 - p0 * z2)
        out[5] += 0.5 * (q0 * w1 - q1 * w0 + p0 * z1 - p1 * z0)
        return out

    return drift, diffusion


def sphere_fields(kappa: float = 1.0, sigma: float = 1.0, axis=(0.0, 0.0, 1.0)) -> tuple[Callable, Callable]:
    """Brownian motion with drift on S² (:func:`srkmk.sphere_sde`), ambient and component-major.

    In Itô form in R³ (:mod:`srkmk.models.sphere`; F_0(x) = κ (x × a) × x),

        dx = [κ (|x|² a − (a·x) x) − σ² x] dt + σ Σ_k (e_k × x) dW_k,

    which is κ (a − (a·x) x) − σ² x on S². An ambient scheme leaves S², so the factor |x|²
    matters: it is what srkmk's ambient form integrates.

    with σ e_k × x = σ (0, −x_3, x_2), σ (x_3, 0, −x_1), σ (−x_2, x_1, 0) for k = 1, 2, 3.

    Returns
    -------
    drift : callable ``(3, paths) -> (3, paths)``
    column : callable ``(k, (3, paths)) -> (3, paths)``, k = 0, 1, 2
    """
    kappa, sigma, a = sphere_parameters(kappa, sigma, axis)
    a = a[:, None]
    kappa, s2 = float(kappa), sigma * sigma

    def drift(x):
        ax = a[0] * x[0] + a[1] * x[1] + a[2] * x[2]
        xx = x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
        return kappa * (xx * a - ax * x) - s2 * x

    # (i, j, sign): row i of σ e_k × x is sign · σ x_j
    rows = (((1, 2, -1.0), (2, 1, 1.0)), ((0, 2, 1.0), (2, 0, -1.0)), ((0, 1, -1.0), (1, 0, 1.0)))

    def column(k, x):
        out = np.zeros_like(x)
        for i, j, sign in rows[k]:
            out[i] = (sign * sigma) * x[j]
        return out

    return drift, column
