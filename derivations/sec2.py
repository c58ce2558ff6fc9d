"""Claims of Section II: robot model (eq1)-(eq4), Properties 1-2, admittance (eq10),
RBF network (RBFNN1), state form (eq5) and Lemmas 1-8.

The Cartesian transform (eq3)/(eq4) is transcribed with *generic* 2 x 2 entries
(``J11 .. J22``, ``M11 ..``, ``C11 ..``) so that the printed formula is a plain
SymPy matrix that can be mutated; it is then

* checked symbolically for arbitrary entries (``det J != 0``), and
* evaluated on the two-link point-mass arm of :func:`fxtsym.plant.planar_arm_sympy`
  with random masses/lengths, where ``xdot``, ``xddot`` come from differentiating
  the forward kinematics along ``q(t)`` (SymPy), independently of ``J`` and ``Jdot``.

The lemmas are checked by seeded dense sampling pushed towards their boundary /
equality cases, and (Lemma 3) by an optimisation over the ratio ``W^/W``.
"""
from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym import plant
from fxtsym.verify import Claim, Context, Result, compare, inequality, lambdify, result_from_compare

__all__ = ["claims", "rpow", "lambdify_real", "odd_ratios", "arm_samples", "euler_lagrange_tau", "cartesian_printed",
           "mdot_cartesian", "skew_residual", "eval_matrix", "eval_matrix_args", "residual_result", "mx_spd",
           "trig_zero", "transpose", "admittance_error", "integrate_eq10", "xd_paper", "fe_value", "printed_eq10",
           "entry_time", "lemma3_n"]

#: relative tolerance of sampled equality claims (planted errors are O(1))
RTOL = 1e-8
#: Lemma inequalities: allowed violation relative to |lhs| + |rhs| (rounding only)
ITOL = 1e-9

SEP = " ... "  # separates verbatim fragments of the .tex in Claim.latex


# ============================================================================ helpers

def rpow(base, expo, den):
    """Real power ``base**expo`` of odd-denominator rational exponents (Lemmas 3, 6).

    For ``expo = num/den`` with ``den`` odd, the real ``den``-th root is defined for
    negative bases: ``base**expo = sign(base)**num * |base|**expo``. ``den`` is an
    array (or scalar) of odd denominators; for positive bases it is irrelevant.
    """
    base, expo, den = np.broadcast_arrays(np.asarray(base, float), np.asarray(expo, float),
                                          np.asarray(den, float))
    num = np.rint(expo * den)
    with np.errstate(all="ignore"):
        mag = np.abs(base) ** expo
    odd = np.mod(num, 2) == 1
    return np.where((base < 0) & odd, -mag, mag)


class RPow(sp.Function):
    """Placeholder for a real odd-root power, evaluated by :func:`rpow`."""

    nargs = 2


def _to_rpow(expr):
    """Replace non-integer powers by :class:`RPow` so that NumPy evaluates real odd roots."""
    return sp.sympify(expr).replace(lambda e: e.is_Pow and not e.exp.is_Integer,
                                    lambda e: RPow(e.base, e.exp))


def lambdify_real(args, expr):
    """NumPy function of ``expr`` with non-integer powers read as real odd roots.

    The returned function takes the odd denominators as keyword ``den`` (array
    broadcasting with the arguments).
    """
    holder = {}
    f = sp.lambdify(list(args), _to_rpow(expr), modules=[{"RPow": lambda b, e: rpow(b, e, holder["den"])}, "numpy"])

    def wrapped(*vals, den=1.0):
        holder["den"] = den
        with np.errstate(all="ignore"):
            out = f(*vals)
        return np.broadcast_to(np.asarray(out, float), np.broadcast(*vals).shape)

    return wrapped


def odd_ratios(max_den: int) -> list:
    """All reduced fractions ``a/b`` in (0, 1) with ``a, b`` odd and ``b <= max_den``."""
    out = set()
    for b in range(3, max_den + 1, 2):
        for a in range(1, b, 2):
            f = Fraction(a, b)
            if f.numerator % 2 and f.denominator % 2:
                out.add(f)
    return sorted(out)


def _gm(name):
    return sp.Matrix(2, 2, lambda i, j: sp.Symbol(f"{name}{i + 1}{j + 1}", real=True))


def _gv(name):
    return sp.Matrix(2, 1, lambda i, _: sp.Symbol(f"{name}{i + 1}", real=True))


# generic entries of (eq3)/(eq4) (n = m = 2)
JG, JDG, MG, MDG, CG = _gm("J"), _gm("Jd"), _gm("M"), _gm("Md"), _gm("C")
GG, FG, XDG, XDDG = _gv("G"), _gv("F"), _gv("xd"), _gv("xdd")
QDG, QDDG = _gv("qd"), _gv("qdd")
MXG, CXG, GXG, FXG, FEG, UG, ETA2G = _gm("Mx"), _gm("Cx"), _gv("Gx"), _gv("Fx"), _gv("fe"), _gv("u"), _gv("eta2")
GENERIC = [*JG, *JDG, *MG, *MDG, *CG, *GG, *FG, *XDG, *XDDG, *QDG, *QDDG,
           *MXG, *CXG, *GXG, *FXG, *FEG, *UG, *ETA2G]


@lru_cache(maxsize=1)
def _cartesian_printed() -> dict:
    Ji = JG.inv()
    JiT = Ji.T
    Mx = JiT * MG * Ji
    Cx = JiT * (CG - MG * Ji * JDG) * Ji
    Gx, Fx = JiT * GG, JiT * FG
    out = {"Mx": Mx, "Cx": Cx, "Gx": Gx, "Fx": Fx, "lhs": Mx * XDDG + Cx * XDG + Gx + Fx}
    out = {k: sp.ImmutableMatrix(v) for k, v in out.items()}
    out["Mxdot"] = sp.ImmutableMatrix(mdot_cartesian(out["Mx"]))
    return out


def cartesian_printed() -> dict:
    """(eq4) and the left-hand side of (eq3) as printed, in generic entries.

    Returns
    -------
    dict
        ``Mx, Cx, Gx, Fx`` (eq4) and ``lhs = Mx xdd + Cx xd + Gx + Fx`` (eq3), SymPy matrices
        in the symbols ``J11.., Jd11.., M11.., C11.., G1.., F1.., xd1.., xdd1..``, and ``Mxdot``
        (:func:`mdot_cartesian` of ``Mx``). Immutable (cached).
    """
    return dict(_cartesian_printed())


def mdot_cartesian(Mx: sp.Matrix) -> sp.Matrix:
    """``dMx/dt`` of a printed ``Mx(J, M)`` by the chain rule: ``J -> Jdot``, ``M -> Mdot`` (SymPy)."""
    rates = {**{JG[k]: JDG[k] for k in range(4)}, **{MG[k]: MDG[k] for k in range(4)}}
    return Mx.applyfunc(lambda e: sum(sp.diff(e, s) * r for s, r in rates.items()))


def eval_matrix(mat, values: dict) -> np.ndarray:
    """Evaluate a SymPy matrix of generic symbols on sample arrays -> array ``(N, rows, cols)``."""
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
    return _compile_matrix(mat, args)(*vals)


def arm_samples(ctx: Context, n: int | None = None, *, params: str = "random", s2_min: float = 1e-3) -> dict:
    """Seeded states of the two-link arm away from the singular ``sin q2 = 0``.

    ``q1`` uniform on ``[-pi, pi]``, ``q2`` uniform with ``|sin q2| >= 0.05``, except
    ``min(n/4, 1500)`` points pushed towards the singularity (``|sin q2|`` log-uniform
    down to ``s2_min``); ``dq`` uniform in ``[-5, 5]``, ``ddq`` in ``[-20, 20]``.
    ``params='random'``: masses U(0.2, 5) kg, lengths U(0.1, 1) m; ``'paper'``: Table I.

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
    """Transpose of a stack of matrices ``(N, r, c) -> (N, c, r)``."""
    return np.swapaxes(a, -1, -2)


def _rel_residual(res: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Per-sample ``max|res| / max|scale|`` over matrix entries."""
    r = np.abs(res).reshape(res.shape[0], -1).max(axis=1)
    s = np.abs(scale).reshape(scale.shape[0], -1).max(axis=1)
    with np.errstate(all="ignore"):
        return np.where(r == 0, 0.0, r / np.where(s > 0, s, np.inf))


def residual_result(res, scale, s, method, *, rtol=RTOL, corrected=None, note="", fail_note="") -> Result:
    """``pass`` iff the relative residual is ``<= rtol`` everywhere (non-finite counts as failure)."""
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
    """Symmetric part ``S + S^T`` (zero iff ``S`` is skew symmetric)."""
    return S + transpose(S)


def euler_lagrange_tau(n: int = 2) -> dict:
    """Joint torques of the point-mass planar arm from its Lagrangian, by SymPy.

    ``L = sum_i (m_i/2) |d p_i/dt|^2 - m_i g y_i`` with ``p_i`` the tip of link ``i``,
    ``tau = d/dt dL/dqdot - dL/dq``, computed with ``q_i(t)`` as functions of time --
    independent of the Christoffel construction in :mod:`fxtsym.plant`.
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


def _numeric_nonzero(expr, n: int = 3, seed: int = 12345) -> bool:
    """``True`` if ``expr`` is visibly non-zero at a few random points in 50-digit arithmetic (mpmath).

    A cheap pre-test before symbolic simplification: an identically zero expression
    evaluates to ``~1e-45`` there, so ``|value| > 1e-25`` settles non-zero.
    """
    import mpmath

    expr = sp.sympify(expr)
    syms = sorted(expr.free_symbols, key=lambda x: x.name)
    f = sp.lambdify(syms, expr, "mpmath")
    rng = np.random.default_rng(seed)
    with mpmath.workdps(50):
        for _ in range(n):
            vals = [mpmath.mpf(float(rng.uniform(0.3, 1.7))) * (1 if s.is_positive else int(rng.choice([-1, 1])))
                    for s in syms]
            try:
                v = f(*vals)
            except ZeroDivisionError:
                continue
            if abs(v) > mpmath.mpf("1e-25"):
                return True
    return False


@lru_cache(maxsize=512)
def _trig_zero_cached(expr) -> bool:
    if _numeric_nonzero(expr):
        return False
    e = sp.expand(sp.expand_trig(expr))
    if e == 0:
        return True
    return sp.simplify(e) == 0


def trig_zero(expr) -> bool:
    """``True`` if a trigonometric expression is identically zero (numeric pre-test, expand_trig, simplify)."""
    return _trig_zero_cached(sp.sympify(expr))


@lru_cache(maxsize=64)
def _rational_zero(expr) -> bool:
    """``True`` if a rational function of generic entries is identically zero (numeric pre-test + cancel)."""
    if _numeric_nonzero(expr):
        return False
    return sp.cancel(sp.together(expr)) == 0


# ============================================================================ robot model

def check_eq1(printed, ctx: Context) -> Result:
    """(eq1): ``M qdd + C qd + G + F`` equals the Euler-Lagrange torque of the arm plus ``F``."""
    el = euler_lagrange_tau(2)
    F = plant.paper_disturbance_sympy(el["q"])
    diff = printed - (el["tau"] + F)
    if all(trig_zero(d) for d in diff):
        return Result("pass", "symbolic: Euler-Lagrange from the Lagrangian (q(t) functions) vs M qdd + C qd + G",
                      0.0, 0.0, note="two-link point-mass arm, symbolic m, l, g; C by Christoffel symbols; "
                      "F (Section IV) added as the non-conservative disturbance")
    s = arm_samples(ctx)
    f = lambdify([*el["q"], *el["dq"], *el["ddq"], *el["m"], *el["l"], el["g"]], diff[0])
    r = np.abs(f(s["q1"], s["q2"], s["dq1"], s["dq2"], s["ddq1"], s["ddq2"], s["m1"], s["m2"], s["l1"], s["l2"],
                 np.full(s["q1"].shape, plant.GRAVITY)))
    i = int(np.argmax(r))
    return Result("fail", "symbolic + sampled", float(r.max()), None, {k: float(v[i]) for k, v in _public(s).items()})


def check_eq2(printed, ctx: Context) -> Result:
    """(eq2): ``xdot = J qdot`` with ``J = d fk/dq``: against ``d/dt fk(q(t))`` (SymPy)."""
    s = plant.planar_arm_sympy(2)
    q, dq = s["q"], s["dq"]
    t = sp.Symbol("t", real=True)
    qt = [sp.Function(f"q{i + 1}")(t) for i in range(2)]
    xd = sp.diff(s["fk"].xreplace({q[i]: qt[i] for i in range(2)}), t)
    xd = xd.xreplace({sp.Derivative(qt[i], t): dq[i] for i in range(2)}).xreplace({qt[i]: q[i] for i in range(2)})
    diff = (printed - xd).applyfunc(sp.expand)
    if all(trig_zero(d) for d in diff):
        return Result("pass", "symbolic: d/dt of the forward kinematics along q(t)", 0.0, 0.0,
                      note="J of the two-link arm (Section IV's printed J, see sec4.J)")
    return Result("fail", "symbolic", note=f"residual {sp.simplify(diff.T)}")


def check_eq3(printed, ctx: Context) -> Result:
    """(eq3) with (eq4): ``Mx xdd + Cx xd + Gx + Fx = J^-T (tau_c + tau_e)``.

    Symbolic for generic entries (``xd = J qd``, ``xdd = J qdd + Jd qd``, ``M qdd + C qd + G + F =
    tau_c + tau_e`` by (eq1)); then sampled on the arm with ``xd``, ``xdd`` from differentiating
    the forward kinematics (not from ``J``, ``Jdot``).
    """
    printed = sp.Matrix(printed)
    sub = {**{XDG[i]: (JG * QDG)[i] for i in range(2)}, **{XDDG[i]: (JG * QDDG + JDG * QDG)[i] for i in range(2)}}
    res = JG.T * printed.xreplace(sub) - (MG * QDDG + CG * QDG + GG + FG)
    sym_ok = all(_rational_zero(e) for e in res)
    s = arm_samples(ctx)
    lhs = eval_matrix(printed, s)
    tau = s["_M"] @ s["_qdd"] + s["_C"] @ s["_qd"] + s["_G"] + s["_F"]
    rhs = np.linalg.solve(transpose(s["_J"]), tau)
    scale = np.abs(np.linalg.solve(transpose(s["_J"]), np.abs(s["_M"] @ s["_qdd"]))) + np.abs(rhs) + 1.0
    method = (f"symbolic (generic entries, det J != 0): {'0' if sym_ok else 'nonzero'}; sampled two-link arm "
              f"{s['q1'].size} points (random m, l; |sin q2| >= 1e-3), xd, xdd from d/dt fk(q(t))")
    r = residual_result(lhs - rhs, scale, s, method)
    if not sym_ok and r.status == "pass":
        r = Result("fail", method, r.max_abs_error, r.max_rel_error, note="symbolic residual nonzero")
    return r


def check_eq4_Mx(printed, ctx: Context) -> Result:
    """(eq4) ``Mx``: the symmetric matrix of the kinetic energy in Cartesian velocity,
    ``xd^T Mx xd = qd^T M qd`` for ``xd = J qd`` (sampled; ``xd`` from d/dt fk)."""
    s = arm_samples(ctx)
    Mx = eval_matrix(printed, s)
    xd = s["_xd"]
    ke_x = (transpose(xd) @ Mx @ xd)[:, 0, 0]
    ke_q = (transpose(s["_qd"]) @ s["_M"] @ s["_qd"])[:, 0, 0]
    asym = _rel_residual(Mx - transpose(Mx), Mx)
    res = np.stack([ke_x - ke_q, asym * np.abs(ke_q)], axis=1)[:, :, None]
    r = residual_result(res, np.abs(ke_q)[:, None, None] + 1e-300, s,
                         f"kinetic energy xd^T Mx xd vs qd^T M qd and symmetry; {ke_q.size} samples")
    return r


def _power_check(key):
    def check(printed, ctx: Context) -> Result:
        """(eq4) ``Gx``/``Fx``: virtual power ``Gx^T xd = G^T qd`` for every ``qd`` (``xd`` from d/dt fk)."""
        s = arm_samples(ctx)
        Vx = eval_matrix(printed, s)
        Vq = s["_" + key]
        px = (transpose(Vx) @ s["_xd"])[:, 0, 0]
        pq = (transpose(Vq) @ s["_qd"])[:, 0, 0]
        scale = (np.abs(Vq) * np.abs(s["_qd"])).sum(axis=(1, 2))
        return residual_result((px - pq)[:, None, None], scale[:, None, None], s,
                                f"virtual power {key}x^T xd = {key}^T qd; {pq.size} samples")
    return check


def check_eq4_Cx(printed, ctx: Context) -> Result:
    """(eq4) ``Cx``: with ``Mx = J^-T M J^-1``, ``J^T (Mx xdd + Cx xd) = M qdd + C qd`` (xdd from d/dt fk)."""
    s = arm_samples(ctx)
    Cx = eval_matrix(printed, s)
    Ji = np.linalg.inv(s["_J"])
    Mx = transpose(Ji) @ s["_M"] @ Ji
    lhs = transpose(s["_J"]) @ (Mx @ s["_xdd"] + Cx @ s["_xd"])
    rhs = s["_M"] @ s["_qdd"] + s["_C"] @ s["_qd"]
    scale = np.abs(s["_M"] @ s["_qdd"]) + np.abs(s["_C"] @ s["_qd"]) + np.abs(transpose(s["_J"]) @ Mx @ s["_xdd"])
    return residual_result(lhs - rhs, scale, s, f"J^T(Mx xdd + Cx xd) vs M qdd + C qd; {rhs.shape[0]} samples")


def mx_spd(Mx: np.ndarray, s: dict, method: str, note: str = "") -> Result:
    asym = _rel_residual(Mx - transpose(Mx), Mx)
    lam = np.linalg.eigvalsh(0.5 * (Mx + transpose(Mx)))
    lmin, lmax = lam[:, 0], lam[:, -1]
    rel_min = lmin / np.abs(lam).max(axis=1)
    bad = ~np.isfinite(asym) | (asym > RTOL) | ~(rel_min > 1e-13)
    info = (f"lambda_min(Mx) in [{lmin.min():.3g}, {lmin.max():.3g}], lambda_max(Mx) up to {lmax.max():.3g} "
            "(grows like 1/sin(q2)^2 towards the singular J)")
    if bad.any():
        i = int(np.argmax(np.where(bad, np.maximum(asym, -rel_min), -np.inf)))
        return Result("fail", method, float(np.nanmax(asym)), None,
                      {**{k: float(v[i]) for k, v in _public(s).items()}, "asym": float(asym[i]),
                       "lambda_min": float(lmin[i])}, note=info)
    return Result("pass", method, float(asym.max()), float(asym.max()), note=(note + "; " if note else "") + info)


def check_prop1(printed, ctx: Context) -> Result:
    """Property 1: ``Mx`` of (eq4) symmetric positive definite (sampled over non-singular q, eigenvalues)."""
    s = arm_samples(ctx)
    Mx = eval_matrix(printed, s)
    return mx_spd(Mx, s, f"eigvalsh of Mx on the arm, {Mx.shape[0]} samples (random m, l; |sin q2| >= 1e-3)")


def check_prop2(printed, ctx: Context) -> Result:
    """Property 2: ``dMx/dt - 2 Cx`` skew symmetric, ``dMx/dt`` by the SymPy chain rule along ``q, qd``.

    ``printed`` is ``Cx`` of (eq4); ``Mx`` is (eq4)'s; the arm's ``C`` is the Christoffel one.
    """
    cp = cartesian_printed()
    s = arm_samples(ctx)
    Mxd = eval_matrix(cp["Mxdot"], s)
    Cx = eval_matrix(printed, s)
    S = Mxd - 2 * Cx
    return residual_result(skew_residual(S), np.abs(Mxd) + 2 * np.abs(Cx), s,
                            f"(S + S^T) with S = dMx/dt - 2Cx; {S.shape[0]} samples",
                            note="with the Christoffel C of the arm (see prop2.joint, prop2.equiv)")


def check_prop2_joint(printed, ctx: Context) -> Result:
    """``dM/dt - 2C`` skew symmetric in joint space (printed: the arm's Christoffel ``C``)."""
    s = plant.planar_arm_sympy(2)
    q, dq = s["q"], s["dq"]
    Md = s["M"].applyfunc(lambda e: sum(sp.diff(e, q[k]) * dq[k] for k in range(2)))
    N = Md - 2 * sp.Matrix(printed)
    sym = N + N.T
    if all(trig_zero(e) for e in sym):
        return Result("pass", "symbolic: (dM/dt - 2C) + (dM/dt - 2C)^T == 0", 0.0, 0.0,
                      note="C by Christoffel symbols of M")
    smp = arm_samples(ctx)
    args = [*q, *dq, *s["m"], *s["l"]]
    vals = [smp[k] for k in ("q1", "q2", "dq1", "dq2", "m1", "m2", "l1", "l2")]
    res = eval_matrix_args(sym, args, vals)
    scale = np.abs(eval_matrix_args(Md, args, vals)) + 2 * np.abs(eval_matrix_args(sp.Matrix(printed), args, vals))
    return residual_result(res, scale, smp, "symbolic nonzero; sampled")


def check_prop2_equiv(printed, ctx: Context) -> Result:
    """``sym(dMx/dt - 2Cx) = J^-T sym(dM/dt - 2C) J^-1`` for any ``C`` (symbolic, generic entries, ``M = M^T``).

    Hence Property 2 holds iff ``dM/dt - 2C`` is skew in joint space.
    ``printed`` is ``Cx`` of (eq4).
    """
    cp = cartesian_printed()
    symM = {MG[1, 0]: MG[0, 1], MDG[1, 0]: MDG[0, 1]}
    Sx = (cp["Mxdot"] - 2 * sp.Matrix(printed)).xreplace(symM)
    Ji = JG.inv()
    N = (MDG - 2 * CG).xreplace(symM)
    diff = (Sx + Sx.T) - Ji.T * (N + N.T) * Ji
    ok = all(_rational_zero(e) for e in diff)
    if ok:
        return Result("pass", "symbolic (generic J, Jdot, symmetric M, Mdot, arbitrary C)", 0.0, 0.0,
                      note="the extra term J^-T (A - A^T) J^-1 with A = M J^-1 Jdot is skew, and congruence "
                           "preserves skewness: Property 2 <=> dM/dt - 2C skew")
    return Result("fail", "symbolic (generic entries)", note="sym(dMx/dt - 2Cx) != J^-T sym(dM/dt - 2C) J^-1")


def check_eq5(printed, ctx: Context) -> Result:
    """(eq5): ``eta2dot = Mx^-1(-Cx eta2 - Gx - Fx + fe + u)`` equals the true Cartesian acceleration.

    Truth: ``qdd`` from (eq1) with random ``tau_c, tau_e``, then ``xdd = d^2/dt^2 fk(q(t))``;
    ``u = J^-T tau_c``, ``fe = J^-T tau_e``, ``eta2 = J qd``; ``Mx .. Fx`` from (eq4) by NumPy.
    """
    s = arm_samples(ctx)
    n = s["q1"].size
    tc = ctx.rng.uniform(-20, 20, (n, 2, 1))
    te = ctx.rng.uniform(-20, 20, (n, 2, 1))
    M, C, G, F, J, Jd = (s[k] for k in ("_M", "_C", "_G", "_F", "_J", "_Jd"))
    qd = s["_qd"]
    qdd = np.linalg.solve(M, tc + te - C @ qd - G - F)
    fns = _arm_functions()
    vals = (s["q1"], s["q2"], s["dq1"], s["dq2"], qdd[:, 0, 0], qdd[:, 1, 0], s["m1"], s["m2"], s["l1"], s["l2"],
            np.full(n, plant.GRAVITY))
    xdd = fns["xdd"](*vals)
    Ji = np.linalg.inv(J)
    JiT = transpose(Ji)
    Mx = JiT @ M @ Ji
    Cx = JiT @ (C - M @ Ji @ Jd) @ Ji
    v = {}
    for name, arr in (("Mx", Mx), ("Cx", Cx)):
        for i in range(2):
            for j in range(2):
                v[f"{name}{i + 1}{j + 1}"] = arr[:, i, j]
    for name, arr in (("Gx", JiT @ G), ("Fx", JiT @ F), ("fe", JiT @ te), ("u", JiT @ tc), ("eta2", J @ qd)):
        for i in range(2):
            v[f"{name}{i + 1}"] = arr[:, i, 0]
    acc = eval_matrix(printed, v)
    # rounding scale of Mx^-1 (sum of terms): |Mx^-1| (|Cx||eta2| + |Gx| + |Fx| + |fe| + |u|)
    terms = (np.abs(Cx) @ np.abs(J @ qd) + np.abs(JiT @ G) + np.abs(JiT @ F) + np.abs(JiT @ te)
             + np.abs(JiT @ tc))
    scale = np.abs(np.linalg.inv(Mx)) @ terms + np.abs(xdd)
    return residual_result(acc - xdd, scale, s, f"eta2dot vs d^2/dt^2 fk(q(t)) with qdd from (eq1); {n} samples",
                            note="eta1dot = eta2 holds by definition (eta1 = x, eta2 = xdot)")


# ============================================================================ admittance (eq10)

KM, KB, KK, FE = sp.symbols("k_m k_b k_k f_e", real=True)
XR_, DXR_, DDXR_, XD_, DXD_, DDXD_ = sp.symbols("x_r dx_r ddx_r x_d dx_d ddx_d", real=True)


def fe_pieces(a: float, t_on=20.0, t_full=21.0, t_release=30.0, t_off=31.0):
    """(fe) as a list of ``(t0, t1, c, lam)``: ``f = sum c exp(lam t)`` on ``[t0, t1)``."""
    ipi = 1j * np.pi
    return [(t_on, t_full, a, 0.0), (t_on, t_full, -a / 2, ipi), (t_on, t_full, -a / 2, -ipi),
            (t_full, t_release, 2 * a, 0.0),
            (t_release, t_off, a, 0.0), (t_release, t_off, a / 2, ipi), (t_release, t_off, a / 2, -ipi)]


def fe_value(t, a: float):
    """(fe) evaluated directly from its printed cases."""
    t = np.asarray(t, float)
    return np.select([(t >= 20) & (t < 21), (t >= 21) & (t < 30), (t >= 30) & (t < 31)],
                     [a * (1 - np.cos(np.pi * t)), 2 * a + 0 * t, a * (1 + np.cos(np.pi * t))], 0.0)


def admittance_error(t, a: float, km: float = 20.0, kb: float = 20.0, kk: float = 100.0):
    """Closed-form ``e = x_r - x_d`` and ``de/dt`` of (eq10) with zero initial error under (fe).

    Duhamel's integral ``e(t) = int_0^t h(t - s) f_e(s) ds`` with the impulse response
    ``h = (exp(mu+ t) - exp(mu- t)) / (k_m (mu+ - mu-))`` of ``k_m e'' + k_b e' + k_k e``,
    evaluated exactly per exponential piece of (fe) (requires distinct roots).
    """
    t = np.asarray(t, float)
    disc = complex(kb * kb - 4 * km * kk)
    mus = [(-kb + np.sqrt(disc)) / (2 * km), (-kb - np.sqrt(disc)) / (2 * km)]
    if abs(mus[0] - mus[1]) < 1e-12:
        raise ValueError("admittance_error needs distinct characteristic roots (k_b^2 != 4 k_m k_k)")
    den = km * (mus[0] - mus[1])
    e = np.zeros(t.shape, complex)
    de = np.zeros(t.shape, complex)
    for t0, t1, c, lam in fe_pieces(a):
        act = t > t0
        se = np.minimum(t, t1)
        for sgn, mu in ((1, mus[0]), (-1, mus[1])):
            # int_{t0}^{se} exp(mu (t - s)) c exp(lam s) ds, written to avoid overflow
            val = c * (np.exp(mu * (t - se) + lam * se) - np.exp(mu * (t - t0) + lam * t0)) / (lam - mu)
            val = np.where(act, val, 0)
            e += sgn * val / den
            de += sgn * mu * val / den
    return e.real, de.real


def xd_paper(t):
    """(xd): ``x_d = 0.18 [cos 0.5t, sin 0.5t]`` and its first two derivatives (rows: axes)."""
    t = np.asarray(t, float)
    w, r = 0.5, 0.18
    x = np.stack([r * np.cos(w * t), r * np.sin(w * t)])
    dx = np.stack([-r * w * np.sin(w * t), r * w * np.cos(w * t)])
    ddx = -w * w * x
    return x, dx, ddx


def printed_eq10():
    """(eq10) as ``lhs - rhs``."""
    return KM * (DDXR_ - DDXD_) + KB * (DXR_ - DXD_) + KK * (XR_ - XD_) - FE


def integrate_eq10(printed, a: float, t_eval, km=20.0, kb=20.0, kk=100.0, axis: int = 0):
    """``x_r`` by integrating the printed (eq10), solved for ``ddx_r``, twice (SciPy DOP853).

    Integrated piecewise between the breakpoints of (fe) (20, 21, 30, 31 s), with
    ``x_r(0) = x_d(0)``, ``dx_r(0) = dx_d(0)``.
    """
    from scipy.integrate import solve_ivp

    sol = sp.solve(sp.sympify(printed), DDXR_)
    if len(sol) != 1:
        raise ValueError(f"(eq10) as given does not determine ddx_r uniquely: {sol}")
    acc = sp.lambdify((XR_, DXR_, XD_, DXD_, DDXD_, FE, KM, KB, KK), sol[0], "numpy")

    import math

    trig = (math.cos, math.sin)[axis]
    dtrig = (lambda u: -math.sin(u), math.cos)[axis]

    def rhs(t, y):
        # scalar (xd) and (fe) inline: the solver calls this ~1e4 times
        x, dx = 0.18 * trig(0.5 * t), 0.09 * dtrig(0.5 * t)
        fe = (0.0 if t < 20 or t >= 31 else a * (1 - math.cos(math.pi * t)) if t < 21 else 2 * a if t < 30
              else a * (1 + math.cos(math.pi * t)))
        return [y[1], acc(y[0], y[1], x, dx, -0.25 * x, fe, km, kb, kk)]

    t_eval = np.asarray(t_eval, float)
    x0, dx0, _ = xd_paper(0.0)
    y = np.array([x0[axis], dx0[axis]], float)
    out = np.empty((2, t_eval.size))
    edges = [0.0, 20.0, 21.0, 30.0, 31.0, max(60.0, float(t_eval.max()))]
    for t0, t1 in zip(edges[:-1], edges[1:]):
        r = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-10, atol=1e-13, dense_output=True)
        if not r.success:
            raise RuntimeError(f"(eq10) integration failed on [{t0}, {t1}]: {r.message}")
        m = (t_eval >= t0) & (t_eval <= t1)
        out[:, m] = r.sol(t_eval[m])
        y = r.y[:, -1]
    return out


def check_eq10(printed, ctx: Context) -> Result:
    """(eq10): ``x_r`` obtained by integrating the printed admittance twice equals the closed form.

    Section IV data (``k_m = k_b = 20``, ``k_k = 100``, (fe) with ``a = (1, 2)``, (xd)),
    dense grid of ``ctx.samples`` times on [0, 60] s per axis.
    """
    t = np.sort(np.concatenate([np.linspace(0, 60, ctx.samples), ctx.rng.uniform(0, 60, 16)]))
    worst = None
    for axis, a in enumerate((1.0, 2.0)):
        num = integrate_eq10(printed, a, t, axis=axis)
        e, de = admittance_error(t, a)
        x, dx, _ = xd_paper(t)
        c = compare(num[0], x[axis] + e, {"t": t}, scale=0.18)
        cd = compare(num[1], dx[axis] + de, {"t": t}, scale=0.09)
        for cc in (c, cd):
            if worst is None or cc.max_rel > worst.max_rel:
                worst = cc
    note = (f"characteristic roots -k_b/(2k_m) +- i sqrt(k_k/k_m - (k_b/2k_m)^2) = -{20 / 40:g} +- "
            f"{np.sqrt(100 / 20 - 0.25):.4g}i: stable for k_m, k_b, k_k > 0; steady offset during the plateau "
            "2a_i/k_k = (0.02, 0.04) m")
    r = result_from_compare(worst, f"SciPy DOP853 (rtol 1e-10) of the printed (eq10) vs Duhamel closed form; "
                                   f"{t.size} times x 2 axes (x_r and dx_r)", rtol=1e-7, note=note)
    return r


def check_eq10_names(printed, ctx: Context) -> Result:
    """Text after (eq10): "k_m, k_b and k_k are the mass, spring and damping coefficients"."""
    p = sp.expand(printed)
    coeff_pos = sp.diff(p, XR_)
    coeff_vel = sp.diff(p, DXR_)
    coeff_acc = sp.diff(p, DDXR_)
    named = {"mass": KM, "spring": KB, "damping": KK}  # as the text names them
    actual = {"mass": coeff_acc, "spring": coeff_pos, "damping": coeff_vel}
    wrong = [k for k in named if sp.simplify(named[k] - actual[k]) != 0]
    if not wrong:
        return Result("pass", "symbolic coefficient extraction")
    return Result("fail", "symbolic coefficient extraction of (eq10)",
                  counterexample={k: f"text: {named[k]}, (eq10): {actual[k]}" for k in wrong},
                  corrected="k_b multiplies the velocity error (damping), k_k the position error (spring/stiffness)",
                  note="naming only; the model itself is a standard mass-spring-damper")


# ============================================================================ RBFNN1

R_IN = 8  # Section IV: Z has 4n = 8 entries
X_RBF = sp.Matrix(sp.symbols(f"X1:{R_IN + 1}", real=True))
C_RBF = sp.Matrix(sp.symbols(f"c1:{R_IN + 1}", real=True))
B_RBF = sp.Symbol("B", positive=True)


def printed_rbf():
    """(RBFNN1) for ``r = 8`` inputs."""
    d = X_RBF - C_RBF
    return sp.exp(-(d.T * d)[0, 0] / B_RBF**2)


def check_rbfnn1(printed, ctx: Context) -> Result:
    """(RBFNN1) against the product of 1-D Gaussians, range ``(0, 1]`` and ``Phi(C) = 1``."""
    n, rng = ctx.samples, ctx.rng
    X = rng.normal(0, 20, (R_IN, n))
    Cc = rng.choice([-25, -15, -5, -1, 1, 5, 15, 25], (1, n)) * np.ones((R_IN, 1)) + rng.normal(0, 1, (R_IN, n))
    B = 10 ** rng.uniform(0, 2, n)
    X[:, : n // 10] = Cc[:, : n // 10]  # at the centre
    f = lambdify([*X_RBF, *C_RBF, B_RBF], printed)
    a = f(*X, *Cc, B)
    ref = np.prod(np.exp(-((X - Cc) ** 2) / B**2), axis=0)
    c = compare(a, ref, {"B": B}, scale=1e-300)
    ok_range = bool(np.all((a > 0) | (ref == 0)) and np.all(a <= 1 + 1e-15))
    centre = float(np.max(np.abs(a[: n // 10] - 1)))
    r = result_from_compare(c, f"vs prod_j exp(-(x_j - c_j)^2/B^2); {n} samples (r = 8)", rtol=1e-12,
                            note=f"range (0, 1]: {ok_range}; |Phi(C_i) - 1| <= {centre:.1g}")
    if r.status == "pass" and (not ok_range or centre > 1e-15):
        r.status = "fail"
    return r


# ============================================================================ Lemma 1

AL, BE, PC, QC, SG, VV, VAR = sp.symbols("alpha beta p_c q_c sigma v V", positive=True)


def printed_lemma1_tmax():
    """(Lemma1) ``T_max``."""
    return 1 / (AL * VV * (PC - 1)) + 1 / (BE * VV * (1 - QC))


def printed_lemma1_set():
    """Radius of the residual set ``Omega_x`` of Lemma 1."""
    return sp.Min((SG / (AL * (1 - VV))) ** (1 / PC), (SG / (BE * (1 - VV))) ** (1 / QC))


def _lemma1_samples(ctx: Context, n=None):
    n = ctx.samples if n is None else n
    rng = ctx.rng
    return {"alpha": 10 ** rng.uniform(-1, 1, n), "beta": 10 ** rng.uniform(-1, 1, n),
            "p_c": rng.uniform(1.1, 5.0, n), "q_c": rng.uniform(0.05, 0.95, n),
            "sigma": 10 ** rng.uniform(-4, 1, n), "v": np.concatenate([rng.uniform(0.05, 0.99, n - n // 20),
                                                                       1 - 10 ** rng.uniform(-6, -2, n // 20)])}


def _hdot(V, s):
    """Right-hand side ``-alpha V^p - beta V^q + sigma`` of the comparison ODE (eq8)."""
    return -s["alpha"] * V ** s["p_c"] - s["beta"] * V ** s["q_c"] + s["sigma"]


def _equilibrium(s):
    """Root of ``alpha V^p + beta V^q = sigma`` (bisection in log V, vectorised)."""
    lo = np.full(s["alpha"].shape, -700.0)
    hi = np.full(s["alpha"].shape, 50.0)
    for _ in range(90):
        mid = 0.5 * (lo + hi)
        pos = _hdot(np.exp(mid), s) > 0
        lo, hi = np.where(pos, mid, lo), np.where(pos, hi, mid)
    return np.exp(hi)


def entry_time(vset, s, *, chunk: int = 8000, panels: int = 24, nodes: int = 8):
    """Time for ``dV/dt = -alpha V^p - beta V^q + sigma`` to fall from ``V0 = inf`` to ``vset``.

    ``T = int_{vset}^{inf} dV / (alpha V^p + beta V^q - sigma)`` in ``y = ln V`` by composite
    Gauss-Legendre on two cosine-graded meshes (below/above ``V_c = (beta/alpha)^(1/(p-q))``), each
    spanning 40 e-folds of the integrand; the skipped ends are bounded above (conservatively
    added). ``inf`` where ``vset`` is not above the equilibrium (the set is never reached).
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    xi = (np.arange(panels)[:, None] + 0.5 * (x[None, :] + 1)) / panels  # in (0, 1)
    wxi = np.broadcast_to(w[None, :] / (2 * panels), xi.shape)
    xi, wxi = xi.ravel(), wxi.ravel()
    g, dg = (1 - np.cos(np.pi * xi)) / 2, np.pi * np.sin(np.pi * xi) / 2  # fine at both ends of each mesh
    n = vset.size
    T = np.empty(n)
    veq = _equilibrium(s)
    for c0 in range(0, n, chunk):
        sl = slice(c0, min(n, c0 + chunk))
        a, b, p, q, sg, v = (s[k][sl] for k in ("alpha", "beta", "p_c", "q_c", "sigma", "v"))
        y0 = np.log(vset[sl])
        yc = np.log(b / a) / (p - q)
        ylo = np.maximum(y0, yc - 40 / (1 - q))
        ym = np.maximum(y0, yc)
        yhi = ym + 40 / (p - 1)
        tot = np.zeros(y0.size)
        for ya, yb in ((ylo, ym), (ym, yhi)):
            L = (yb - ya)[:, None]
            y = ya[:, None] + L * g[None, :]
            V = np.exp(y)
            with np.errstate(all="ignore"):
                h = a[:, None] * V ** p[:, None] + b[:, None] * V ** q[:, None] - sg[:, None]
                f = V / h
            tot += (f * L * dg[None, :] * wxi[None, :]).sum(axis=1)
        # skipped ends: below ylo the set is not yet reached only if ylo > y0; bounded by dV/(v beta V^q)
        skip_lo = np.where(ylo > y0, np.exp((1 - q) * ylo) / (v * b * (1 - q)), 0.0)
        tail = np.exp((1 - p) * yhi) / (v * a * (p - 1))
        T[sl] = tot + skip_lo + tail
    return np.where(vset > veq * (1 + 1e-12), T, np.inf)


def _eval_l1(expr, s):
    args = [AL, BE, PC, QC, SG, VV]
    return lambdify(args, expr)(*[s[str(a)] for a in args])


def check_lemma1(printed, ctx: Context) -> Result:
    """(Lemma1): time to reach the residual set ``<= T_max`` from ``V(0) = inf`` (worst case),
    for the comparison ODE ``dV/dt = -alpha V^p - beta V^q + sigma``."""
    s = _lemma1_samples(ctx)
    vset = _eval_l1(printed_lemma1_set(), s)
    T = entry_time(vset, s)
    tmax = _eval_l1(printed, s)
    c = inequality(T, tmax, s, rtol=0.0)
    ratio = T / tmax
    method = (f"Gauss-Legendre of dt = dV/(alpha V^p + beta V^q - sigma) from V0 = inf to the printed set; "
              f"{T.size} samples (alpha, beta in [0.1, 10], p in (1.1, 5), q in (0.05, 0.95), "
              "sigma in [1e-4, 10], v in (0.05, 1))")
    ok = bool(np.all(np.isfinite(T)) and np.all(T <= tmax * (1 + 1e-9)))
    note = f"max T/T_max = {np.nanmax(ratio):.4g} (the bound is not tight)"
    if not ok:
        i = int(np.argmax(np.where(np.isfinite(ratio), ratio, np.inf)))
        return Result("fail", method, c.max_abs, c.max_rel, {**{k: float(v[i]) for k, v in s.items()},
                      "T": float(T[i]), "T_max": float(tmax[i])}, note=note)
    # cross-check the quadrature on a few samples with an ODE solver (log variable, from V0 = 1e8)
    return Result("pass", method, 0.0, 0.0, note=note + "; " + _lemma1_ode_crosscheck(s, vset))


def _lemma1_ode_crosscheck(s, vset, k: int = 3) -> str:
    """Entry time by an ODE solver (LSODA, in ``y = ln V``) vs the quadrature, from ``V0 = 1e6 V_set``."""
    from scipy.integrate import solve_ivp

    errs = []
    idx = np.flatnonzero((vset > 1e-6) & (vset < 1e6))[:k]
    for i in idx:
        a, b, p, q, sg = (float(s[key][i]) for key in ("alpha", "beta", "p_c", "q_c", "sigma"))
        y_end = float(np.log(vset[i]))
        y0 = y_end + np.log(1e6)

        def rhs(t, y):
            return [-a * np.exp((p - 1) * y[0]) - b * np.exp((q - 1) * y[0]) + sg * np.exp(-y[0])]

        def hit(t, y):
            return y[0] - y_end
        hit.terminal = True
        r = solve_ivp(rhs, (0, 1e4), [y0], method="LSODA", rtol=1e-10, atol=1e-12, events=hit)
        if not (r.success and r.t_events[0].size):
            return "LSODA cross-check did not reach the set"
        sub = {kk: np.array([s[kk][i]]) for kk in s}
        t_q = float(entry_time(np.array([vset[i]]), sub)[0] - entry_time(np.exp([y0]), sub)[0])
        errs.append(abs(float(r.t_events[0][0]) - t_q) / t_q)
    if not errs:
        return "no sample with 1e-6 < V_set < 1e6 for the LSODA cross-check"
    return f"quadrature vs LSODA on {len(errs)} samples (V0 = 1e6 V_set): max rel diff {max(errs):.1g}"


def check_lemma1_set(printed, ctx: Context) -> Result:
    """Lemma 1's residual set: reached in finite time and invariant (``dV/dt < 0`` on and above its boundary)."""
    s = _lemma1_samples(ctx)
    vset = _eval_l1(printed, s)
    on = _hdot(vset, s)
    above = _hdot(vset * (1 + 10 ** ctx.rng.uniform(-9, 3, vset.size)), s)
    scale = s["alpha"] * vset ** s["p_c"] + s["beta"] * vset ** s["q_c"] + s["sigma"]
    viol = np.maximum(on, above) / scale
    viol = np.where(np.isfinite(viol) & (vset > 0), viol, np.inf)
    i = int(np.argmax(viol))
    method = f"sign of dV/dt on the boundary and at random V above it; {vset.size} samples"
    if viol[i] < 0:
        return Result("pass", method, 0.0, 0.0,
                      note=f"max (dV/dt)/scale on the boundary = {np.max(on / scale):.3g} < 0; v = 1 makes the set "
                           "all of V >= 0 (division by 1 - v = 0), the statement is then vacuous")
    return Result("fail", method, float(max(on[i], above[i])), float(viol[i]),
                  {**{k: float(v[i]) for k, v in s.items()}, "V_set": float(vset[i])},
                  note="dV/dt >= 0 at or above the printed boundary: not invariant / not reached")


# ============================================================================ Lemma 2

ZL, XDL, KL, DL = sp.symbols("z1 x_d k_c delta", real=True)


def printed_lemma2():
    """(eq8_2) integrand and the (Lemma2) bound, with ``eta1 = z1 + x_d``."""
    eta = ZL + XDL
    return (DL * KL**2 / (KL**2 - (DL + XDL) ** 2), KL**2 * ZL**2 / (KL**2 - eta**2))


def check_lemma2(printed, ctx: Context) -> Result:
    """(Lemma2): ``V_i <= k^2 z^2/(k^2 - eta^2)`` for ``|eta| < k`` (and ``|x_d| < k``).

    ``V_i`` by 120-node Gauss-Legendre quadrature of the printed integrand where it converges
    (``k - |eta| > 1e-2 k``); nearer the barrier (samples down to ``1e-9 k`` away) by the
    closed form ``-(k^2/2)[log1p(-z/(k-x_d)) + log1p(z/(k+x_d))] + (k x_d/2)[...]`` -- used only
    when the printed integrand is (eq8_2)'s, and cross-checked against the quadrature.
    """
    from derivations.sec3 import gauss_legendre_integral
    from fxtsym.verify import sample_blf

    integrand, bound = printed
    s = sample_blf(ctx)
    z, xd, k = s["z1"], s["x_r"], s["k_c"]
    f = lambdify([DL, XDL, KL], integrand)
    eta = z + xd
    far = (k - np.abs(eta)) > 1e-2 * k
    Vq = gauss_legendre_integral(lambda d, x, kk: f(d, x, kk), z[far], xd[far], k[far], nodes=120)
    is_paper = sp.simplify(integrand - printed_lemma2()[0]) == 0
    note = ""
    if is_paper:
        with np.errstate(all="ignore"):
            Vc = (-(k**2 / 2) * (np.log1p(-z / (k - xd)) + np.log1p(z / (k + xd)))
                  + (k * xd / 2) * (np.log1p(-z / (k - xd)) - np.log1p(z / (k + xd))))
        # the closed form cancels catastrophically as z1 -> 0; cross-check it where |z1| > 1e-3 k_c only
        wc = np.abs(z[far]) > 1e-3 * k[far]
        cf = compare(Vc[far][wc], Vq[wc], {kk: v[far][wc] for kk, v in s.items()}, scale=1e-300)
        if cf.max_rel > 1e-8:
            raise RuntimeError(f"Lemma 2 closed form disagrees with quadrature (rel {cf.max_rel:.2g})")
        V = Vc.copy()
        V[far] = Vq
        note = f"closed form vs quadrature max rel {cf.max_rel:.1g} on {int(wc.sum())} points; "
    else:
        s = {kk: v[far] for kk, v in s.items()}
        z, xd, k, V = z[far], xd[far], k[far], Vq
    rhs = lambdify([ZL, XDL, KL], bound)(z, xd, k)
    c = inequality(V, rhs, s, rtol=ITOL)
    with np.errstate(all="ignore"):
        ratio = np.max(V / np.where(rhs != 0, rhs, np.inf))
    note += (f"max V/bound = {ratio:.6g} (-> 1 as eta, x_d -> the same barrier); Lemma 2 uses x_d, (s3_2) x_r: "
             "the same function of (z1, reference, k_c)")
    method = (f"quadrature ({int(far.sum())} points) + log1p closed form nearer the barrier; {V.size} samples "
              "(|eta| -> k_c down to 1e-9 k_c, |z1| down to 1e-10 k_c)")
    ok = c.max_rel <= ITOL and c.finite
    return Result("pass" if ok else "fail", method, None if ok else c.max_abs, c.max_rel,
                  None if ok else c.worst, note=note)


# ============================================================================ Lemma 3

W_, WH_, Q3 = sp.symbols("W Wh q_c", real=True)


def lemma3_n(q):
    """``n1, n2`` of Lemma 3 as printed."""
    n1 = (1 / (1 + q)) * (1 - 2 ** (q - 1) + q / (1 + q) + 2**q * (1 - q**2) / (1 + q))
    n2 = (2**q - 1) / (1 + q) * (1 - 2 ** (q * (q - 1)))
    return n1, n2


def printed_lemma3():
    """(Lemma3): ``(lhs, rhs)`` with ``W~ = W - W^``."""
    wt = W_ - WH_
    n1, n2 = lemma3_n(Q3)
    return (wt * WH_**Q3, n1 * W_ ** (Q3 + 1) - n2 * wt ** (Q3 + 1))


def _lemma3_q():
    qs = odd_ratios(101) + [Fraction(999, 1001), Fraction(9999, 10001), Fraction(1, 1001)]
    return qs, np.array([float(x) for x in qs]), np.array([x.denominator for x in qs], float)


def check_lemma3(printed, ctx: Context) -> Result:
    """(Lemma3) with real odd-root powers: random search plus maximisation over ``r = W^/W``.

    ``q_c = a/b`` over all odd ratios with ``b <= 101`` plus ``999/1001``, ``9999/10001``, ``1/1001``;
    ``W`` of both signs, ``|W|`` in ``[1e-3, 1e3]`` and ``W = 0``; the maximisation (grid of ``r``
    in [-40, 40] then golden section) runs at ``W = +-1e-3, +-1, +-1e3`` for every ``q_c``.
    The reported violation is ``(lhs - rhs)/(|W|^(q+1) + |W^|^(q+1))``.
    """
    lhs_e, rhs_e = printed
    qs, qv, qd = _lemma3_q()
    rng = ctx.rng
    n = ctx.samples
    idx = rng.integers(0, len(qs), n)
    q, den = qv[idx], qd[idx]
    W = np.sign(rng.uniform(-1, 1, n)) * 10 ** rng.uniform(-3, 3, n)
    W[: n // 50] = 0.0
    r = np.concatenate([rng.uniform(-3, 3, n // 2), rng.normal(q / (1 + q), 0.05)[n // 2:]])
    m = n // 10 - n // 50
    r[n // 50: n // 10] = rng.choice([-1, 1], m) * 10 ** rng.uniform(0, 4, m)
    Wh = np.where(W == 0, np.sign(rng.uniform(-1, 1, n)) * 10 ** rng.uniform(-3, 3, n), r * W)
    fl = lambdify_real([W_, WH_, Q3], lhs_e)
    fr = lambdify_real([W_, WH_, Q3], rhs_e)

    def scaled(Wa, Wb, qq, dd):
        sc = np.abs(Wa) ** (qq + 1) + np.abs(Wb) ** (qq + 1)
        v = (fl(Wa, Wb, qq, den=dd) - fr(Wa, Wb, qq, den=dd)) / sc
        return np.where(np.isfinite(v), v, np.inf)

    viol = scaled(W, Wh, q, den)
    i = int(np.argmax(viol))
    best = {"violation": float(viol[i]), "W": float(W[i]), "W_hat": float(Wh[i]), "q_c": str(qs[idx[i]])}
    grid = np.unique(np.concatenate([-np.geomspace(2, 40, 80), np.linspace(-2, 3, 301), np.geomspace(3, 40, 80)]))
    gr = (np.sqrt(5) - 1) / 2
    # optimisation over the ratio for the odd ratios with denominators <= 41 and the extremes
    sel = np.flatnonzero((qd <= 41) | (qv > 0.98) | (qv < 0.02))
    qs_o, qv, qd = [qs[i] for i in sel], qv[sel], qd[sel]
    for Wv in (1.0, -1.0, 1e3, -1e3, 1e-3, -1e-3):
        Q = qv[:, None] + 0 * grid[None, :]
        D = qd[:, None] + 0 * grid[None, :]
        R = 0 * qv[:, None] + grid[None, :]
        V = scaled(np.full(R.shape, Wv), R * Wv, Q, D)
        j = np.argmax(V, axis=1)
        lo, hi = grid[np.maximum(j - 1, 0)], grid[np.minimum(j + 1, grid.size - 1)]
        for _ in range(50):
            a = hi - gr * (hi - lo)
            b = lo + gr * (hi - lo)
            fa = scaled(np.full(a.shape, Wv), a * Wv, qv, qd)
            fb = scaled(np.full(b.shape, Wv), b * Wv, qv, qd)
            hi, lo = np.where(fa > fb, b, hi), np.where(fa > fb, lo, a)
        rb = 0.5 * (lo + hi)
        vb = np.maximum(scaled(np.full(rb.shape, Wv), rb * Wv, qv, qd), V.max(axis=1))
        k = int(np.argmax(vb))
        if vb[k] > best["violation"]:
            best = {"violation": float(vb[k]), "W": Wv, "W_hat": float(rb[k] * Wv), "q_c": str(qs_o[k])}
    n1, n2 = lemma3_n(qv)
    method = (f"random {n} samples over {len(qs)} odd ratios q_c + grid/golden-section maximisation over W^/W "
              f"at W in {{+-1e-3, +-1, +-1e3}} for {len(qs_o)} of them (denominator <= 41, q_c near 0 and 1)")
    note = (f"worst (closest to violation): {_fmt_dict(best)}; the margin -> 0 as q_c -> 1 (n1 -> 1/4, n2 -> 0, "
            f"max_r (1-r) r = 1/4); n2 in [{n2.min():.3g}, {n2.max():.3g}] <= 1, which W = 0 needs")
    if best["violation"] > ITOL:
        return Result("fail", method, None, best["violation"], best, note=note)
    return Result("pass", method, 0.0, max(best["violation"], 0.0), note=note)


def _fmt_dict(d):
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items())


# ============================================================================ Lemma 4

N4 = sp.Symbol("n", positive=True, integer=True)
X4 = sp.symbols("x1:11", nonnegative=True)


def printed_lemma4():
    """(Lemma4) for ``n <= 10`` (entries beyond ``n`` are zero): ``{'p': (lhs, rhs), 'q': (lhs, rhs)}``."""
    S = sum(X4)
    return {"p": (N4 ** (1 - PC) * S**PC, sum(x**PC for x in X4)),
            "q": (S**QC, sum(x**QC for x in X4))}


def _lemma4_samples(ctx: Context, expo: str):
    n, rng = ctx.samples, ctx.rng
    k = rng.integers(1, 11, n)
    x = 10 ** rng.uniform(-6, 3, (10, n))
    x[rng.uniform(size=(10, n)) < 0.1] = 0.0
    x[np.arange(10)[:, None] >= k[None, :]] = 0.0
    eq = n // 5  # equality cases: all equal (first inequality), a single non-zero (second)
    x[:, :eq] = np.where(np.arange(10)[:, None] < k[None, :eq], 10 ** rng.uniform(-3, 3, eq), 0.0)
    x[:, eq:2 * eq] = 0.0
    x[0, eq:2 * eq] = 10 ** rng.uniform(-3, 3, eq)
    x[:, 2 * eq:2 * eq + eq // 2] *= np.where(np.arange(10)[:, None] == 0, 1.0, 1e-8)  # near single
    p = np.concatenate([rng.uniform(1, 6, n - n // 10), 1 + 10 ** rng.uniform(-6, -2, n // 10)])
    q = np.concatenate([rng.uniform(0, 1, n - n // 10), 1 - 10 ** rng.uniform(-6, -2, n // 20),
                        10 ** rng.uniform(-6, -2, n // 10 - n // 20)])
    return {"n": k.astype(float), "p_c": p, "q_c": q, **{f"x{i + 1}": x[i] for i in range(10)}}


def _check_lemma4(expo: str):
    def check(printed, ctx: Context) -> Result:
        """(Lemma4) sampled: ``x_i >= 0`` (zeros, equal, single non-zero), ``n <= 10``."""
        lhs, rhs = printed
        s = _lemma4_samples(ctx, expo)
        args = [N4, PC, QC, *X4]
        vals = [s["n"], s["p_c"], s["q_c"], *[s[f"x{i + 1}"] for i in range(10)]]
        with np.errstate(all="ignore"):
            a = lambdify(args, lhs)(*vals)
            b = lambdify(args, rhs)(*vals)
        c = inequality(a, b, {k: s[k] for k in ("n", "p_c", "q_c", "x1", "x2")}, rtol=ITOL)
        method = f"sampled {a.size} points (n in 1..10, x_i >= 0 incl. zeros and equality cases)"
        eq_gap = np.min(np.abs(b - a) / (np.abs(a) + np.abs(b) + 1e-300))
        ok = c.max_rel <= ITOL and c.finite
        return Result("pass" if ok else "fail", method, None if ok else c.max_abs, c.max_rel,
                      None if ok else c.worst,
                      note=f"min relative gap {eq_gap:.1g} (equality attained: "
                           + ("all x_i equal" if expo == "p" else "a single non-zero x_i") + ")")
    return check


# ============================================================================ Lemma 5

A5, B5, P5 = sp.symbols("a b p_c", real=True)


def printed_lemma5():
    """(Lemma5): ``(lhs, rhs)``."""
    return (B5 * (A5 - B5) ** P5, A5 ** (P5 + 1) - B5 ** (P5 + 1))


def _lemma5_eval(printed, a, b, p):
    lhs, rhs = printed
    with np.errstate(all="ignore"):
        return lambdify([A5, B5, P5], lhs)(a, b, p), lambdify([A5, B5, P5], rhs)(a, b, p)


def check_lemma5(printed, ctx: Context) -> Result:
    """(Lemma5) for odd ``p_c`` in 3..21, ``a > 0``, ``b < a``; also probes other ``p_c`` (note)."""
    n, rng = ctx.samples, ctx.rng
    a = 10 ** rng.uniform(-2, 2, n)
    t = np.concatenate([rng.uniform(-5, 1, n // 2), 1 - 10 ** rng.uniform(-8, -1, n // 4),
                        -(10 ** rng.uniform(0, 3, n - n // 2 - n // 4))])
    t[:n // 20] = 10 ** rng.uniform(-8, -1, n // 20) * rng.choice([-1, 1], n // 20)
    b = t * a
    p = rng.choice(np.arange(3, 22, 2), n).astype(float)
    lhs, rhs = _lemma5_eval(printed, a, b, p)
    s = {"a": a, "b": b, "p_c": p}
    c = inequality(lhs, rhs, s, rtol=ITOL)
    # what "p_c odd" is for: probe even / real p_c (b >= 0 for non-integer p_c) and p_c < 1
    extra = []
    for label, pp, bb in (("even p_c 2..20", rng.choice(np.arange(2, 21, 2), n).astype(float), b),
                          ("real p_c in [1, 6], b >= 0", rng.uniform(1, 6, n), np.abs(b) * (b < a) + 0 * b),
                          ("real p_c in (0, 1), b >= 0", rng.uniform(0.05, 0.95, n), a * (1 - 10 ** rng.uniform(-6, -1, n)))):
        bb = np.minimum(bb, a * (1 - 1e-12))
        l2, r2 = _lemma5_eval(printed, a, bb, pp)
        c2 = inequality(l2, r2, {"a": a, "b": bb, "p_c": pp}, rtol=ITOL)
        extra.append(f"{label}: {'holds' if c2.max_rel <= ITOL else 'violated'}"
                     + ("" if c2.max_rel <= ITOL else f" (e.g. {_fmt_dict(c2.worst)})"))
    note = ("oddness of p_c is not needed for p_c >= 1 (with b < 0 the power b^(p_c+1) must be real); "
            + "; ".join(extra))
    ok = c.max_rel <= ITOL and c.finite
    return Result("pass" if ok else "fail", f"sampled {n} points (b/a in (-1e3, 1), near 0 and near 1)",
                  None if ok else c.max_abs, c.max_rel, None if ok else c.worst, note=note)


# ============================================================================ Lemma 6

X6, C61, C62, MU6, V6, S6 = sp.symbols("x c_1 c_2 mu v sigma", real=True)


def printed_lemma6():
    """(Lemma6) right-hand side."""
    return -C61 * X6 ** (2 * MU6 - 1) - C62 * X6 ** (2 * V6 - 1) + S6


def _lemma6_params(rng, n):
    mus = [Fraction(a, b) for a, b in ((3, 1), (5, 3), (7, 5), (9, 7), (5, 1), (7, 3), (11, 9), (3, 1))]
    vs = [Fraction(a, b) for a, b in ((3, 5), (5, 7), (7, 9), (99, 101), (9, 11), (11, 13), (5, 9), (13, 15))]
    im, iv = rng.integers(0, len(mus), n), rng.integers(0, len(vs), n)
    mu = np.array([float(mus[i]) for i in im])
    v = np.array([float(vs[i]) for i in iv])
    den = np.array([mus[i].denominator * vs[j].denominator for i, j in zip(im, iv)], float)
    return mu, v, den


def check_lemma6(printed, ctx: Context) -> Result:
    """(Lemma6): at ``x = 0`` the field is ``sigma(t) > 0`` (sampled), and simulated trajectories stay ``>= 0``.

    Odd-ratio exponents ``2 mu - 1``, ``2 v - 1`` make ``x^r`` real and sign preserving.
    Field at 0: ``ctx.samples`` draws of ``mu`` (3, 5/3, 7/5, 9/7, 5, 7/3, 11/9), ``v``
    (3/5, 5/7, 7/9, 99/101, 9/11, 11/13, 5/9, 13/15), ``c_i`` in [0.1, 5], ``sigma`` in [1e-3, 10].
    Simulation: 2000 trajectories, classical RK4 (h = 1e-3, 3 s) from ``x0 in {0, 1e-9, U(0, 1.5)}``
    with ``sigma(t) = s0 (1 + 0.9 sin(w t + phi))``, ``v >= 7/9`` so that the step resolves the
    (non-Lipschitz) field near 0.
    """
    n, rng = ctx.samples, ctx.rng
    f = lambdify_real([X6, C61, C62, MU6, V6, S6], printed)
    mu, v, den = _lemma6_params(rng, n)
    c1, c2 = 10 ** rng.uniform(-1, 0.7, n), 10 ** rng.uniform(-1, 0.7, n)
    sig = 10 ** rng.uniform(-3, 1, n)
    f0 = f(np.zeros(n), c1, c2, mu, v, sig, den=den)
    bad0 = ~(f0 > 0)
    m = 2000
    keep = np.flatnonzero(v >= 7 / 9 - 1e-12)[:m]
    m = keep.size
    mu_m, v_m, den_m, c1m, c2m = mu[keep], v[keep], den[keep], c1[keep], c2[keep]
    s0 = 10 ** rng.uniform(-1, 0.3, m)
    w, ph = rng.uniform(0.5, 5, m), rng.uniform(0, 2 * np.pi, m)
    x = np.where(np.arange(m) % 3 == 0, 0.0, np.where(np.arange(m) % 3 == 1, 1e-9, rng.uniform(0, 1.5, m)))

    def rhs(t, y):
        return f(y, c1m, c2m, mu_m, v_m, s0 * (1 + 0.9 * np.sin(w * t + ph)), den=den_m)

    h, xmin = 1e-3, np.inf
    for k in range(3000):
        t = k * h
        k1 = rhs(t, x)
        k2 = rhs(t + h / 2, x + h / 2 * k1)
        k3 = rhs(t + h / 2, x + h / 2 * k2)
        k4 = rhs(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xmin = min(xmin, float(np.min(x)))  # over t > 0 (x0 = 0 for a third of them)
    method = f"field at x = 0 on {n} samples + {m} RK4 trajectories (h = 1e-3) on [0, 3]"
    note = ("the lemma's proof is the sign of the field at 0 (x^(2mu-1), x^(2v-1) vanish there since 2v - 1 > 0); "
            "(s3_22)'s forcing S z2 is not positive, so Lemma 6 does not cover the NN weights")
    if bad0.any():
        i = int(np.argmax(bad0))
        return Result("fail", method, float(-f0[i]), None, {"mu": mu[i], "v": v[i], "c_1": c1[i], "c_2": c2[i],
                                                            "sigma": sig[i], "field_at_0": float(f0[i])}, note=note)
    if not np.isfinite(xmin) or xmin < 0:
        return Result("fail", method, -xmin, None, {"min_x": xmin}, note=note)
    return Result("pass", method, 0.0, 0.0, note=note + f"; min x(t) over t in (0, 3] = {xmin:.3g}")


# ============================================================================ Lemma 7

X7, Y7, E7, A7, B7 = sp.symbols("x y varepsilon a b", real=True)


def printed_lemma7():
    """(Lemma7): ``(lhs, rhs)``."""
    return (X7 * Y7, E7**A7 / A7 * sp.Abs(X7) ** A7 + 1 / (B7 * E7**B7) * sp.Abs(Y7) ** B7)


def check_lemma7(printed, ctx: Context) -> Result:
    """(Lemma7): Young's inequality with ``b`` from ``(a-1)(b-1) = 1``; equality cases pushed."""
    lhs, rhs = printed
    n, rng = ctx.samples, ctx.rng
    # a in [1.05, 21] keeps |y|^b, eps^b finite in float64 (b <= 21)
    a = np.concatenate([rng.uniform(1.05, 10, n - n // 10), 10 ** rng.uniform(1, np.log10(21), n // 10)])
    b = 1 + 1 / (a - 1)
    eps = 10 ** rng.uniform(-1.5, 1.5, n)
    x = rng.choice([-1, 1], n) * 10 ** rng.uniform(-3, 3, n)
    y = rng.choice([-1, 1], n) * 10 ** rng.uniform(-3, 3, n)
    k = n // 5  # equality: (eps |x|)^a = (|y|/eps)^b, sign(y) = sign(x)
    y[:k] = np.sign(x[:k]) * eps[:k] * (eps[:k] * np.abs(x[:k])) ** (a[:k] / b[:k])
    args = [X7, Y7, E7, A7, B7]
    with np.errstate(all="ignore"):
        L = lambdify(args, lhs)(x, y, eps, a, b)
        R = lambdify(args, rhs)(x, y, eps, a, b)
    s = {"x": x, "y": y, "varepsilon": eps, "a": a, "b": b}
    c = inequality(L, R, s, rtol=1e-8)
    cond = sp.simplify(sp.solve(sp.Eq((A7 - 1) * (B7 - 1), 1), B7)[0] - A7 / (A7 - 1)) == 0
    ok = c.max_rel <= 1e-8 and c.finite and cond
    return Result("pass" if ok else "fail", f"sampled {n} points ({k} at equality)", None if ok else c.max_abs,
                  c.max_rel,
                  None if ok else c.worst,
                  note="(a-1)(b-1) = 1 <=> 1/a + 1/b = 1 (symbolic: " + ("yes" if cond else "no") + ")")


# ============================================================================ Lemma 8

X8 = sp.Matrix(sp.symbols("x1:4", real=True))
M8 = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"M{i + 1}{j + 1}", real=True))
LMIN, LMAX = sp.symbols("lambda_min lambda_max", real=True)


def printed_lemma8():
    """(Lemma8) for ``n = 3``: ``(lower, x^T M x, upper)``."""
    nx = (X8.T * X8)[0, 0]
    return (LMIN * nx, (X8.T * M8 * X8)[0, 0], LMAX * nx)


def _lemma8_eval(printed, M, x):
    lo, mid, up = printed
    lam = np.linalg.eigvals(M)
    lam_r = np.where(np.abs(lam.imag) < 1e-12 * (1 + np.abs(lam.real)), lam.real, np.nan)
    vals = {"lambda_min": np.nanmin(lam_r, axis=1), "lambda_max": np.nanmax(lam_r, axis=1)}
    vals.update({f"x{i + 1}": x[:, i] for i in range(3)})
    vals.update({f"M{i + 1}{j + 1}": M[:, i, j] for i in range(3) for j in range(3)})
    args = [LMIN, LMAX, *X8, *M8]
    av = [vals[str(a)] for a in args]
    with np.errstate(all="ignore"):
        return [lambdify(args, e)(*av) for e in (lo, mid, up)], vals


def check_lemma8(printed, ctx: Context) -> Result:
    """(Lemma8) (Rayleigh): holds for symmetric ``M`` and ``x in R^n`` (printed "x in R");
    a non-symmetric ``M`` with real eigenvalues breaks it."""
    n, rng = ctx.samples, ctx.rng
    A = rng.normal(size=(n, 3, 3)) * 10 ** rng.uniform(-2, 2, (n, 1, 1))
    M = 0.5 * (A + np.swapaxes(A, 1, 2))
    x = rng.normal(size=(n, 3)) * 10 ** rng.uniform(-2, 2, (n, 1))
    k = n // 5  # equality: x along an extreme eigenvector
    w, U = np.linalg.eigh(M[:k])
    pick = rng.integers(0, 2, k) * 2
    x[:k] = U[np.arange(k), :, pick] * 10 ** rng.uniform(-2, 2, (k, 1))
    (lo, mid, up), vals = _lemma8_eval(printed, M, x)
    s = {"lambda_min": vals["lambda_min"], "lambda_max": vals["lambda_max"]}
    c1 = inequality(lo, mid, s, rtol=1e-9)
    c2 = inequality(mid, up, s, rtol=1e-9)
    holds = c1.max_rel <= 1e-9 and c2.max_rel <= 1e-9 and c1.finite and c2.finite
    # necessity of symmetry: upper-triangular M (real eigenvalues = diagonal), x = (1, 1, 1)
    T = np.triu(rng.normal(size=(2000, 3, 3)))
    xt = rng.normal(size=(2000, 3))
    (lo2, mid2, up2), v2 = _lemma8_eval(printed, T, xt)
    viol = np.maximum(mid2 - up2, lo2 - mid2) / (np.abs(mid2) + np.abs(up2) + np.abs(lo2))
    j = int(np.nanargmax(viol))
    cx = {"M": np.round(T[j], 3).tolist(), "x": np.round(xt[j], 3).tolist(), "xTMx": float(mid2[j]),
          "bounds": [float(lo2[j]), float(up2[j])]}
    method = f"sampled {n} symmetric 3x3 M ({k} with x on an extreme eigenvector) + 2000 upper-triangular M"
    if not holds:
        w_ = c1 if c1.max_rel > c2.max_rel else c2
        return Result("fail", method, w_.max_abs, w_.max_rel, w_.worst)
    return Result("conditional", method, None, max(c1.max_rel, c2.max_rel),
                  counterexample=cx if viol[j] > 0 else None,
                  condition="M real symmetric and x in R^n (printed: x in R, M unrestricted); both hold where the "
                            "paper uses it (M_x, Property 1)",
                  note=f"non-symmetric M with real eigenvalues violates it (worst rel {viol[j]:.3g})")


# ============================================================================ claims

TEX = {
    "eq1": r"M\left( q \right) \ddot{q}+C\left( q,\dot{q} \right) \dot{q}+G\left( q \right) +F\left(q, \dot{q} \right) =\tau _c +\tau _e",
    "eq2": r"\dot{x}=J\left( q \right) \dot{q}",
    "eq3": r"M_x\ddot{x}+C_x\dot{x}+G_x+F_x=f_c+f_e",
    "fc": r"$f_c=J^{-T}\left( q \right) \tau _c$, and $f_e=J^{-T}\left( q \right) \tau _e$",
    "Mx": r"M_x=J^{-T}\left( q \right) M\left( q \right) J^{-1}\left( q \right)",
    "Cx": r"C_x=J^{-T}\left( q \right) \left( C\left( q,\dot{q} \right) -M\left( q \right) J^{-1}\left( q \right) \dot{J}\left( q \right) \right) J^{-1}\left( q \right)",
    "GxFx": r"G_x=J^{-T}\left( q \right) G\left( q \right) , F_x=J^{-T}\left( q \right) F\left(q, \dot{q} \right)",
    "prop1": r"\emph{Property 1}: The matrix $M_x$ is symmetric positive definite.",
    "prop2": r"\emph{Property 2}: The matrix $\dot{M}_x-2C_x$ is skew symmetric.",
    "eq10": r"k_{m_i}\left( \ddot{x}_{r_i}-\ddot{x}_{d_i} \right) +k_{b_i}\left( \dot{x}_{r_i}-\dot{x}_{d_i} \right) +k_{k_i}\left( x_{r_i}-x_{d_i} \right) =f_{e_i}",
    "eq10.int": r"$x_{r_i}$ can be derived by integrating (\ref{eq10}) twice.",
    "eq10.names": r"Here $k_{m_i}$, $k_{b_i}$ and $k_{k_i}$ are the mass, spring and damping coefficients for each dimension",
    "RBFNN1": r"\varPhi_i\left( X \right) =\exp \left( \frac{-\left( X-C_i \right) ^T\left( X-C_i \right)}{B_{i}^{2}} \right) , i=1,2,...,l",
    "eq5": r"\dot{\eta}_2={M_x}^{-1}\left( -C_x\eta_2-G_x-F_x+f_e+u \right)",
    "eq8": r"\dot{V}\left( x \right) \le -\alpha V^{p_c}\left( x \right) -\beta V^{q_c}\left( x \right) + \sigma",
    "Lemma1": r"T\le T_{\max}:=\frac{1}{\alpha v \left( p_c-1 \right)}+\frac{1}{\beta v\left( 1-{q_c} \right)}",
    "Lemma1.set": r"\varOmega _x=\left\{ x|V\left( x \right) \le \min \left\{ \left[ \frac{\sigma}{\alpha \left( 1-v \right)} \right] ^{\frac{1}{p_c}},\left[ \frac{\sigma}{\beta \left( 1-v \right)} \right] ^{\frac{1}{{q_c}}} \right\} \right\}",
    "eq8_2": r"V_i=\int\limits_0^{z_{1_i}}{\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{d_i} \right) ^2}d\delta}",
    "Lemma2": r"V_i\le \frac{k_{c_i}^{2}z_{1_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}",
    "Lemma3": r"\tilde{W}\hat{W}^{{q_c}}\le n_1W^{{q_c} + 1}-n_2\tilde{W}^{{q_c} +1}",
    "Lemma3.n": r"$n_1=\left( \frac{1}{1+{q_c}} \right) \left( 1-2^{{q_c} -1}+\frac{{q_c}}{1+{q_c}}+\frac{2^{{q_c}}\left( 1-{q_c} ^2 \right)}{1+{q_c}} \right)$ and $n_2=\frac{2^{{q_c}}-1}{1+{q_c}}\left( 1-2^{{q_c}\left( {q_c}-1 \right)} \right)$",
    "Lemma4.p": r"n^{1-p_c}\left( \sum_{i=1}^n{x_i} \right) ^{p_c}&\le \sum_{i=1}^n{x_{i}^{p_c}}",
    "Lemma4.q": r"\left( \sum_{i=1}^n{x_i} \right) ^{q_c}&\le \sum_{i=1}^n{{x_i}^{q_c}}",
    "Lemma5": r"b\left( a-b \right) ^{p_c}\le a^{p_c +1}-b^{p_c +1}",
    "Lemma6": r"\dot{x}\left( t \right) =-c _1x^{2\mu -1}\left( t \right) -c _2x^{2v-1}\left( t \right) +\sigma \left( t \right)",
    "Lemma6.concl": r"If $x\left(t_0\right)\ge0$, $x\left(t\right)\ge0$ holds for $\forall t\ge t_0$.",
    "Lemma7": r"xy\le \frac{\varepsilon ^a}{a}\left| x \right|^a+\frac{1}{b\varepsilon ^b}\left| y \right|^b",
    "Lemma8": r"\lambda _{\min}\left( M \right) \left\| x \right\| ^2\le x^TMx\le \lambda _{\max}\left( M \right) \left\| x \right\| ^2",
    "Lemma8.x": r"For $\forall x\in R$, the following inequality holds:",
}


def claims() -> list:
    """Claims of Section II."""
    s = plant.planar_arm_sympy(2)
    cp = cartesian_printed()
    l4 = printed_lemma4()
    return [
        Claim("eq1", "II-A", TEX["eq1"], s["M"] * s["ddq"] + s["C"] * s["dq"] + s["G"]
              + plant.paper_disturbance_sympy(s["q"]), check_eq1,
              "joint-space dynamics = Euler-Lagrange of the arm (+ F)"),
        Claim("eq2", "II-A", TEX["eq2"], s["J"] * s["dq"], check_eq2, "xdot = J(q) qdot"),
        Claim("eq3", "II-A", TEX["eq3"] + SEP + TEX["fc"], cp["lhs"], check_eq3,
              "Cartesian dynamics from (eq1), (eq2), (eq4)"),
        Claim("eq4.Mx", "II-A", TEX["Mx"], cp["Mx"], check_eq4_Mx, "Cartesian inertia"),
        Claim("eq4.Cx", "II-A", TEX["Cx"], cp["Cx"], check_eq4_Cx, "Cartesian Coriolis matrix"),
        Claim("eq4.Gx", "II-A", TEX["GxFx"], cp["Gx"], _power_check("G"), "Cartesian gravity"),
        Claim("eq4.Fx", "II-A", TEX["GxFx"], cp["Fx"], _power_check("F"), "Cartesian disturbance"),
        Claim("prop1", "II-A", TEX["prop1"], cp["Mx"], check_prop1, "Mx symmetric positive definite"),
        Claim("prop2", "II-A", TEX["prop2"], cp["Cx"], check_prop2, "dMx/dt - 2Cx skew (Christoffel C)"),
        Claim("prop2.joint", "II-A", TEX["prop2"], s["C"], check_prop2_joint,
              "dM/dt - 2C skew for the Christoffel C"),
        Claim("prop2.equiv", "II-A", TEX["prop2"] + SEP + TEX["Cx"], cp["Cx"], check_prop2_equiv,
              "Property 2 <=> dM/dt - 2C skew"),
        Claim("eq10", "II-B", TEX["eq10"] + SEP + TEX["eq10.int"], printed_eq10(), check_eq10,
              "x_r by integrating (eq10) twice"),
        Claim("eq10.names", "II-B", TEX["eq10.names"], printed_eq10(), check_eq10_names,
              "names of the admittance coefficients"),
        Claim("RBFNN1", "II-C", TEX["RBFNN1"], printed_rbf(), check_rbfnn1, "Gaussian RBF"),
        Claim("eq5", "II-D", TEX["eq5"], MXG.inv() * (-CXG * ETA2G - GXG - FXG + FEG + UG), check_eq5,
              "state form of (eq3)"),
        Claim("Lemma1", "II-D (Lemma 1)", TEX["eq8"] + SEP + TEX["Lemma1"], printed_lemma1_tmax(), check_lemma1,
              "practical fixed-time: settling-time bound"),
        Claim("Lemma1.set", "II-D (Lemma 1)", TEX["eq8"] + SEP + TEX["Lemma1.set"], printed_lemma1_set(),
              check_lemma1_set, "residual set reached and invariant"),
        Claim("Lemma2", "II-D (Lemma 2)", TEX["eq8_2"] + SEP + TEX["Lemma2"], printed_lemma2(), check_lemma2,
              "IBLF upper bound"),
        Claim("Lemma3", "II-D (Lemma 3)", TEX["Lemma3"] + SEP + TEX["Lemma3.n"], printed_lemma3(), check_lemma3,
              "W~ W^^q <= n1 W^(q+1) - n2 W~^(q+1)"),
        Claim("Lemma4.p", "II-D (Lemma 4)", TEX["Lemma4.p"], l4["p"], _check_lemma4("p"), "power-mean, p > 1"),
        Claim("Lemma4.q", "II-D (Lemma 4)", TEX["Lemma4.q"], l4["q"], _check_lemma4("q"), "subadditivity, q < 1"),
        Claim("Lemma5", "II-D (Lemma 5)", TEX["Lemma5"], printed_lemma5(), check_lemma5, "b(a-b)^p <= a^(p+1) - b^(p+1)"),
        Claim("Lemma6", "II-D (Lemma 6)", TEX["Lemma6"] + SEP + TEX["Lemma6.concl"], printed_lemma6(), check_lemma6,
              "positivity of x"),
        Claim("Lemma7", "II-D (Lemma 7)", TEX["Lemma7"], printed_lemma7(), check_lemma7, "Young's inequality"),
        Claim("Lemma8", "II-D (Lemma 8)", TEX["Lemma8.x"] + SEP + TEX["Lemma8"], printed_lemma8(), check_lemma8,
              "Rayleigh quotient bounds"),
    ]
