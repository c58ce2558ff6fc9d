"""The planar arm, as the claims of Sections II and IV use it: seeded samples, evaluation of
SymPy matrices on them, the independent Euler-Lagrange torque, residual results.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym.models import plant
from fxtsym.verify import Context, Result, lambdify


#: relative tolerance of sampled equality claims (planted errors are O(1))
RTOL_MODEL = 1e-8


def eval_matrix(mat, values: dict) -> np.ndarray:
    """Evaluate a SymPy matrix of generic symbols on sample arrays -> array ``(N, rows, cols)``.

    Parameters
    ----------
    mat : sympy.Matrix
        Matrix in generic symbols.
    values : dict
        Symbol name -> array of N samples (or scalar).

    Returns
    -------
    numpy.ndarray
        Shape ``(N, rows, cols)``.
    """
    mat = sp.Matrix(mat)
    syms = sorted(mat.free_symbols, key=lambda s: s.name)
    missing = [s.name for s in syms if s.name not in values]
    if missing:
        raise KeyError(f"no sample values for {missing}")
    n = next(iter(values.values())).shape[0]
    out = np.empty((n, *mat.shape))
    for i in range(mat.shape[0]):
        for j in range(mat.shape[1]):
            e = mat[i, j]
            if not e.free_symbols:
                out[:, i, j] = float(e)
                continue
            args = sorted(e.free_symbols, key=lambda s: s.name)
            with np.errstate(all="ignore"):
                out[:, i, j] = lambdify(args, e)(*[values[a.name] for a in args])
    return out


@lru_cache(maxsize=1)
def _arm_functions():
    """Lambdified two-link arm (symbolic masses/lengths): M, Mdot, C (Christoffel), G, F, J, Jdot, x, xd, xdd.

    ``xd``/``xdd`` are the first/second time derivatives of the forward kinematics
    along ``q(t)`` by SymPy -- not built from ``J``/``Jdot``.
    """
    s = plant.planar_arm_sympy(2)
    q, dq, ddq = s["q"], s["dq"], s["ddq"]
    t = sp.Symbol("t", real=True)
    qt = [sp.Function(f"q{i + 1}")(t) for i in range(2)]
    to_t = {q[i]: qt[i] for i in range(2)}
    back = {}
    for i in range(2):
        back[sp.Derivative(qt[i], (t, 2))] = ddq[i]
        back[sp.Derivative(qt[i], t)] = dq[i]
    fk_t = s["fk"].xreplace(to_t)
    xd = sp.diff(fk_t, t).xreplace(back).xreplace({qt[i]: q[i] for i in range(2)})
    xdd = sp.diff(fk_t, t, 2).xreplace(back).xreplace({qt[i]: q[i] for i in range(2)})
    J = s["J"]
    Jd = J.applyfunc(lambda e: sum(sp.diff(e, q[k]) * dq[k] for k in range(2)))
    Md = s["M"].applyfunc(lambda e: sum(sp.diff(e, q[k]) * dq[k] for k in range(2)))
    args = [*q, *dq, *ddq, *s["m"], *s["l"], s["g"]]
    F = plant.paper_disturbance_sympy(q)
    mats = {"M": s["M"], "Md": Md, "C": s["C"], "G": s["G"], "F": F, "J": J, "Jd": Jd,
            "x": s["fk"], "xd": xd, "xdd": xdd}
    return {k: _compile_matrix(m, args) for k, m in mats.items()}


def _compile_matrix(mat, args):
    """Vectorised evaluator ``(*vals) -> (N, rows, cols)`` of a SymPy matrix."""
    fs = [[lambdify(args, mat[i, j]) for j in range(mat.shape[1])] for i in range(mat.shape[0])]

    def f(*vals):
        n = np.broadcast(*vals).shape[0]
        out = np.empty((n, *mat.shape))
        for i, row in enumerate(fs):
            for j, fij in enumerate(row):
                out[:, i, j] = fij(*vals)
        return out

    return f


def eval_matrix_args(mat, args, vals):
    """Evaluate ``mat`` (compiled once per matrix and argument tuple) on sample arrays.

    Parameters
    ----------
    mat : sympy.Matrix
        Matrix to evaluate.
    args : sequence of sympy.Symbol
        Its arguments, in the order of ``vals``.
    vals : sequence of numpy.ndarray
        One array of N samples per argument.

    Returns
    -------
    numpy.ndarray
        Shape ``(N, rows, cols)``.
    """
    return _compile_matrix(mat, args)(*vals)


def arm_samples(ctx: Context, n: int | None = None, *, params: str = "random", s2_min: float = 1e-3) -> dict:
    """Seeded states of the two-link arm away from the singular ``sin q2 = 0``.

    ``q1`` uniform on ``[-pi, pi]``, ``q2`` uniform with ``|sin q2| >= 0.05``, except
    ``min(n/4, 1500)`` points pushed towards the singularity (``|sin q2|`` log-uniform
    down to ``s2_min``); ``dq`` uniform in ``[-5, 5]``, ``ddq`` in ``[-20, 20]``.
    ``params='random'``: masses U(0.2, 5) kg, lengths U(0.1, 1) m; ``'paper'``: Table I.
    Parameters
    ----------
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.
    n : int, optional
        Number of samples (default ``ctx.samples``).
    params : str, optional
        ``'random'`` masses/lengths per sample or ``'paper'`` (Table I).
    s2_min : float, optional
        Smallest ``abs(sin q2)`` kept (distance from the singular arm).


    Returns
    -------
    dict
        Arrays of generic entries (``J11``, ``Jd11``, ``M11``, ``Md11``, ``C11``, ``G1``, ``F1``,
        ``xd1``, ``xdd1``, ``qd1``, ``qdd1``) and the raw ``q1, q2, dq1, dq2, ddq1, ddq2,
        m1, m2, l1, l2`` plus stacked arrays ``_M``, ``_C``, ... of shape ``(N, 2, 2)`` / ``(N, 2, 1)``.
    """
    n = ctx.samples if n is None else n
    rng = ctx.rng
    q1 = rng.uniform(-np.pi, np.pi, n)
    q2 = rng.uniform(-np.pi, np.pi, n)
    k = min(n // 4, 1500)
    s2 = 10.0 ** rng.uniform(np.log10(s2_min), np.log10(0.05), k)
    q2[:k] = np.where(rng.uniform(size=k) < 0.5, np.arcsin(s2), np.pi - np.arcsin(s2)) * np.sign(
        rng.uniform(-1, 1, k))
    bad = np.abs(np.sin(q2[k:])) < 0.05
    q2[k:][bad] = np.sign(q2[k:][bad] + 1e-300) * np.pi / 2
    dq = rng.uniform(-5, 5, (2, n))
    ddq = rng.uniform(-20, 20, (2, n))
    if params == "paper":
        m = np.array([[1.5], [1.0]]) * np.ones(n)
        l_ = np.array([[0.3], [0.3]]) * np.ones(n)
    else:
        m = rng.uniform(0.2, 5.0, (2, n))
        l_ = rng.uniform(0.1, 1.0, (2, n))
    vals = (q1, q2, dq[0], dq[1], ddq[0], ddq[1], m[0], m[1], l_[0], l_[1], np.full(n, plant.GRAVITY))
    fns = _arm_functions()
    out = {"q1": q1, "q2": q2, "dq1": dq[0], "dq2": dq[1], "ddq1": ddq[0], "ddq2": ddq[1],
           "m1": m[0], "m2": m[1], "l1": l_[0], "l2": l_[1]}
    for name, f in fns.items():
        arr = f(*vals)
        out["_" + name] = arr
        gen = {"M": "M", "Md": "Md", "C": "C", "J": "J", "Jd": "Jd"}
        if name in gen:
            for i in range(2):
                for j in range(2):
                    out[f"{gen[name]}{i + 1}{j + 1}"] = arr[:, i, j]
        elif name in ("G", "F", "xd", "xdd"):
            for i in range(2):
                out[f"{name}{i + 1}"] = arr[:, i, 0]
    out["_qd"] = np.stack([dq[0], dq[1]], axis=1)[:, :, None]
    out["_qdd"] = np.stack([ddq[0], ddq[1]], axis=1)[:, :, None]
    for i in range(2):
        out[f"qd{i + 1}"] = dq[i]
        out[f"qdd{i + 1}"] = ddq[i]
    return out


def _public(s: dict) -> dict:
    """Sample coordinates reported in a counterexample."""
    return {k: s[k] for k in ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "m1", "m2", "l1", "l2") if k in s}


def transpose(a):
    """Transpose of a stack of matrices ``(N, r, c) -> (N, c, r)``.

    Parameters
    ----------
    a : numpy.ndarray
        Stack of matrices ``(N, r, c)``.

    Returns
    -------
    numpy.ndarray
        ``(N, c, r)``.
    """
    return np.swapaxes(a, -1, -2)


def _rel_residual(res: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Per-sample ``max|res| / max|scale|`` over matrix entries."""
    r = np.abs(res).reshape(res.shape[0], -1).max(axis=1)
    s = np.abs(scale).reshape(scale.shape[0], -1).max(axis=1)
    with np.errstate(all="ignore"):
        return np.where(r == 0, 0.0, r / np.where(s > 0, s, np.inf))


def residual_result(res, scale, s, method, *, rtol=RTOL_MODEL, corrected=None, note="", fail_note="") -> Result:
    """``pass`` iff the relative residual is ``<= rtol`` everywhere (non-finite counts as failure).

    Parameters
    ----------
    res : numpy.ndarray
        Residual (printed minus reference) per sample.
    scale : numpy.ndarray
        Magnitude the residual is relative to.
    s : dict
        The samples (for the counterexample).
    method : str
        How it was checked.
    rtol : float, optional
        Relative tolerance.
    corrected : str, optional
        Corrected form reported on failure.
    note : str, optional
        Note on success.
    fail_note : str, optional
        Note on failure (default ``note``).

    Returns
    -------
    fxtsym.verify.Result
    """
    rel = _rel_residual(res, scale)
    rel = np.where(np.isfinite(rel), rel, np.inf)
    i = int(np.argmax(rel))
    ok = bool(rel[i] <= rtol)
    absmax = float(np.nanmax(np.abs(res))) if np.isfinite(res).all() else float("inf")
    return Result("pass" if ok else "fail", method, absmax, float(rel[i]),
                  None if ok else {**{k: float(v[i]) for k, v in _public(s).items()},
                                   "residual": float(np.abs(res[i]).max())},
                  corrected=None if ok else corrected, note=note if ok else (fail_note or note))


def skew_residual(S: np.ndarray) -> np.ndarray:
    """Symmetric part ``S + S^T`` (zero iff ``S`` is skew symmetric).

    Parameters
    ----------
    S : numpy.ndarray
        Stack of square matrices ``(N, n, n)``.

    Returns
    -------
    numpy.ndarray
        ``S + S^T`` per sample.
    """
    return S + transpose(S)


def euler_lagrange_tau(n: int = 2) -> dict:
    """Joint torques of the point-mass planar arm from its Lagrangian, by SymPy.

    ``L = sum_i (m_i/2) |d p_i/dt|^2 - m_i g y_i`` with ``p_i`` the tip of link ``i``,
    ``tau = d/dt dL/dqdot - dL/dq``, computed with ``q_i(t)`` as functions of time --
    independent of the Christoffel construction in :mod:`fxtsym.models.plant`.

    Parameters
    ----------
    n : int, optional
        Number of links.
    """
    s = plant.planar_arm_sympy(n)
    q, dq, ddq, m, l, g = s["q"], s["dq"], s["ddq"], s["m"], s["l"], s["g"]
    t = sp.Symbol("t", real=True)
    qt = [sp.Function(f"q{i + 1}")(t) for i in range(n)]
    ang, px, py, L = 0, 0, 0, 0
    for i in range(n):
        ang = ang + qt[i]
        px, py = px + l[i] * sp.cos(ang), py + l[i] * sp.sin(ang)
        L += m[i] / 2 * (sp.diff(px, t) ** 2 + sp.diff(py, t) ** 2) - m[i] * g * py
    back = {}
    for i in range(n):
        back[sp.Derivative(qt[i], (t, 2))] = ddq[i]
        back[sp.Derivative(qt[i], t)] = dq[i]
    tau = []
    for i in range(n):
        v = sp.Symbol("v_tmp")
        dL_dv = sp.diff(L.subs(sp.Derivative(qt[i], t), v), v).subs(v, sp.Derivative(qt[i], t))
        e = sp.diff(dL_dv, t) - sp.diff(L, qt[i])
        e = e.xreplace(back).xreplace({qt[k]: q[k] for k in range(n)})
        tau.append(sp.expand(sp.expand_trig(e)))
    return {"tau": sp.Matrix(tau), "q": q, "dq": dq, "ddq": ddq, "m": m, "l": l, "g": g}


def mx_spd(Mx: np.ndarray, s: dict, method: str, note: str = "") -> Result:
    """Property 1 on samples: ``Mx`` symmetric (relative residual) and positive definite (eigenvalues).

    Parameters
    ----------
    Mx : numpy.ndarray
        Stack of matrices ``(N, 2, 2)``.
    s : dict
        The samples (for the counterexample).
    method : str
        How it was checked.
    note : str, optional
        Note added to the result.

    Returns
    -------
    fxtsym.verify.Result
        ``pass`` iff every matrix is symmetric and positive definite.
    """
    asym = _rel_residual(Mx - transpose(Mx), Mx)
    lam = np.linalg.eigvalsh(0.5 * (Mx + transpose(Mx)))
    lmin, lmax = lam[:, 0], lam[:, -1]
    rel_min = lmin / np.abs(lam).max(axis=1)
    bad = ~np.isfinite(asym) | (asym > RTOL_MODEL) | ~(rel_min > 1e-13)
    info = (f"lambda_min(Mx) in [{lmin.min():.3g}, {lmin.max():.3g}], lambda_max(Mx) up to {lmax.max():.3g} "
            "(grows like 1/sin(q2)^2 towards the singular J)")
    if bad.any():
        i = int(np.argmax(np.where(bad, np.maximum(asym, -rel_min), -np.inf)))
        return Result("fail", method, float(np.nanmax(asym)), None,
                      {**{k: float(v[i]) for k, v in _public(s).items()}, "asym": float(asym[i]),
                       "lambda_min": float(lmin[i])}, note=info)
    return Result("pass", method, float(asym.max()), float(asym.max()), note=(note + "; " if note else "") + info)
