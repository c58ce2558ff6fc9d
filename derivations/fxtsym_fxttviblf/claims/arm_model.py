"""Claims of Section II-A: the robot model (eq1)-(eq4) and Properties 1-2.

The Cartesian transform (eq3)/(eq4) is transcribed with *generic* 2 x 2 entries
(``J11 .. J22``, ``M11 ..``, ``C11 ..``) so that the printed formula is a plain
SymPy matrix that can be mutated; it is then

* checked symbolically for arbitrary entries (``det J != 0``), and
* evaluated on the two-link point-mass arm of :func:`fxtsym.models.plant.planar_arm_sympy`
  with random masses/lengths, where ``xdot``, ``xddot`` come from differentiating
  the forward kinematics along ``q(t)`` (SymPy), independently of ``J`` and ``Jdot``.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.models import plant
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, lambdify
from fxtsym_fxttviblf.claims._helpers import _numeric_nonzero, _public, _rel_residual, arm_samples, euler_lagrange_tau, eval_matrix, eval_matrix_args, mx_spd, residual_result, skew_residual, transpose, trig_zero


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
    """``dMx/dt`` of a printed ``Mx(J, M)`` by the chain rule: ``J -> Jdot``, ``M -> Mdot`` (SymPy).

    Parameters
    ----------
    Mx : sympy.Matrix
        ``Mx`` in the generic entries of ``J`` and ``M``.

    Returns
    -------
    sympy.Matrix
        ``dMx/dt``.
    """
    rates = {**{JG[k]: JDG[k] for k in range(4)}, **{MG[k]: MDG[k] for k in range(4)}}
    return Mx.applyfunc(lambda e: sum(sp.diff(e, s) * r for s, r in rates.items()))


@lru_cache(maxsize=64)
def _rational_zero(expr) -> bool:
    """``True`` if a rational function of generic entries is identically zero (numeric pre-test + cancel)."""
    if _numeric_nonzero(expr):
        return False
    return sp.cancel(sp.together(expr)) == 0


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


@claim("eq1", section="II-A", summary="joint-space dynamics = Euler-Lagrange of the arm (+ F)",
       printed=lambda: plant.planar_arm_sympy(2)["M"] * plant.planar_arm_sympy(2)["ddq"] + plant.planar_arm_sympy(2)["C"] * plant.planar_arm_sympy(2)["dq"] + plant.planar_arm_sympy(2)["G"] + plant.paper_disturbance_sympy(plant.planar_arm_sympy(2)["q"]),
       latex=r"M\left( q \right) \ddot{q}+C\left( q,\dot{q} \right) \dot{q}+G\left( q \right) +F\left(q, \dot{q} \right) =\tau _c +\tau _e")
def check_eq1(printed, ctx: Context) -> Result:
    """(eq1): ``M qdd + C qd + G + F`` equals the Euler-Lagrange torque of the arm plus ``F``.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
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


@claim("eq2", section="II-A", summary="xdot = J(q) qdot",
       printed=lambda: plant.planar_arm_sympy(2)["J"] * plant.planar_arm_sympy(2)["dq"],
       latex=r"\dot{x}=J\left( q \right) \dot{q}")
def check_eq2(printed, ctx: Context) -> Result:
    """(eq2): ``xdot = J qdot`` with ``J = d fk/dq``: against ``d/dt fk(q(t))`` (SymPy).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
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


@claim("eq3", section="II-A", summary="Cartesian dynamics from (eq1), (eq2), (eq4)",
       printed=lambda: cartesian_printed()["lhs"],
       latex=(r"M_x\ddot{x}+C_x\dot{x}+G_x+F_x=f_c+f_e", r"$f_c=J^{-T}\left( q \right) \tau _c$, and $f_e=J^{-T}\left( q \right) \tau _e$"))
def check_eq3(printed, ctx: Context) -> Result:
    """(eq3) with (eq4): ``Mx xdd + Cx xd + Gx + Fx = J^-T (tau_c + tau_e)``.

    Symbolic for generic entries (``xd = J qd``, ``xdd = J qdd + Jd qd``, ``M qdd + C qd + G + F =
    tau_c + tau_e`` by (eq1)); then sampled on the arm with ``xd``, ``xdd`` from differentiating
    the forward kinematics (not from ``J``, ``Jdot``).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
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


@claim("eq4.Mx", section="II-A", summary="Cartesian inertia",
       printed=lambda: cartesian_printed()["Mx"],
       latex=r"M_x=J^{-T}\left( q \right) M\left( q \right) J^{-1}\left( q \right)")
def check_eq4_Mx(printed, ctx: Context) -> Result:
    """(eq4) ``Mx``: the symmetric matrix of the kinetic energy in Cartesian velocity,
    ``xd^T Mx xd = qd^T M qd`` for ``xd = J qd`` (sampled; ``xd`` from d/dt fk).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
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


@claim("eq4.Cx", section="II-A", summary="Cartesian Coriolis matrix",
       printed=lambda: cartesian_printed()["Cx"],
       latex=r"C_x=J^{-T}\left( q \right) \left( C\left( q,\dot{q} \right) -M\left( q \right) J^{-1}\left( q \right) \dot{J}\left( q \right) \right) J^{-1}\left( q \right)")
def check_eq4_Cx(printed, ctx: Context) -> Result:
    """(eq4) ``Cx``: with ``Mx = J^-T M J^-1``, ``J^T (Mx xdd + Cx xd) = M qdd + C qd`` (xdd from d/dt fk).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    s = arm_samples(ctx)
    Cx = eval_matrix(printed, s)
    Ji = np.linalg.inv(s["_J"])
    Mx = transpose(Ji) @ s["_M"] @ Ji
    lhs = transpose(s["_J"]) @ (Mx @ s["_xdd"] + Cx @ s["_xd"])
    rhs = s["_M"] @ s["_qdd"] + s["_C"] @ s["_qd"]
    scale = np.abs(s["_M"] @ s["_qdd"]) + np.abs(s["_C"] @ s["_qd"]) + np.abs(transpose(s["_J"]) @ Mx @ s["_xdd"])
    return residual_result(lhs - rhs, scale, s, f"J^T(Mx xdd + Cx xd) vs M qdd + C qd; {rhs.shape[0]} samples")


@claim("eq4.Gx", section="II-A", summary="Cartesian gravity",
       printed=lambda: cartesian_printed()["Gx"],
       latex=r"G_x=J^{-T}\left( q \right) G\left( q \right) , F_x=J^{-T}\left( q \right) F\left(q, \dot{q} \right)")
def check_eq4_Gx(printed, ctx: Context) -> Result:
    """Check (eq4.Gx): Cartesian gravity.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    return _power_check("G")(printed, ctx)


@claim("eq4.Fx", section="II-A", summary="Cartesian disturbance",
       printed=lambda: cartesian_printed()["Fx"],
       latex=r"G_x=J^{-T}\left( q \right) G\left( q \right) , F_x=J^{-T}\left( q \right) F\left(q, \dot{q} \right)")
def check_eq4_Fx(printed, ctx: Context) -> Result:
    """Check (eq4.Fx): Cartesian disturbance.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    return _power_check("F")(printed, ctx)


@claim("prop1", section="II-A", summary="Mx symmetric positive definite",
       printed=lambda: cartesian_printed()["Mx"],
       latex=r"\emph{Property 1}: The matrix $M_x$ is symmetric positive definite.")
def check_prop1(printed, ctx: Context) -> Result:
    """Property 1: ``Mx`` of (eq4) symmetric positive definite (sampled over non-singular q, eigenvalues).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    s = arm_samples(ctx)
    Mx = eval_matrix(printed, s)
    return mx_spd(Mx, s, f"eigvalsh of Mx on the arm, {Mx.shape[0]} samples (random m, l; |sin q2| >= 1e-3)")


@claim("prop2", section="II-A", summary="dMx/dt - 2Cx skew (Christoffel C)",
       printed=lambda: cartesian_printed()["Cx"],
       latex=r"\emph{Property 2}: The matrix $\dot{M}_x-2C_x$ is skew symmetric.")
def check_prop2(printed, ctx: Context) -> Result:
    """Property 2: ``dMx/dt - 2 Cx`` skew symmetric, ``dMx/dt`` by the SymPy chain rule along ``q, qd``.

    ``printed`` is ``Cx`` of (eq4); ``Mx`` is (eq4)'s; the arm's ``C`` is the Christoffel one.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    cp = cartesian_printed()
    s = arm_samples(ctx)
    Mxd = eval_matrix(cp["Mxdot"], s)
    Cx = eval_matrix(printed, s)
    S = Mxd - 2 * Cx
    return residual_result(skew_residual(S), np.abs(Mxd) + 2 * np.abs(Cx), s,
                            f"(S + S^T) with S = dMx/dt - 2Cx; {S.shape[0]} samples",
                            note="with the Christoffel C of the arm (see prop2.joint, prop2.equiv)")


@claim("prop2.joint", section="II-A", summary="dM/dt - 2C skew for the Christoffel C",
       printed=lambda: plant.planar_arm_sympy(2)["C"],
       latex=r"\emph{Property 2}: The matrix $\dot{M}_x-2C_x$ is skew symmetric.")
def check_prop2_joint(printed, ctx: Context) -> Result:
    """``dM/dt - 2C`` skew symmetric in joint space (printed: the arm's Christoffel ``C``).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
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


@claim("prop2.equiv", section="II-A", summary="Property 2 <=> dM/dt - 2C skew",
       printed=lambda: cartesian_printed()["Cx"],
       latex=(r"\emph{Property 2}: The matrix $\dot{M}_x-2C_x$ is skew symmetric.", r"C_x=J^{-T}\left( q \right) \left( C\left( q,\dot{q} \right) -M\left( q \right) J^{-1}\left( q \right) \dot{J}\left( q \right) \right) J^{-1}\left( q \right)"))
def check_prop2_equiv(printed, ctx: Context) -> Result:
    """``sym(dMx/dt - 2Cx) = J^-T sym(dM/dt - 2C) J^-1`` for any ``C`` (symbolic, generic entries, ``M = M^T``).

    Hence Property 2 holds iff ``dM/dt - 2C`` is skew in joint space.
    ``printed`` is ``Cx`` of (eq4).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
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


# ----------------------------------------------------------------------------- certificates
#
# The generic entries of (eq3)/(eq4) are replaced by the two-link arm's (symbolic m, l; xd, xdd from
# d/dt fk(q(t))). Every identity below is then a rational identity in the atoms sin q1, cos q1, sin q2,
# cos q2, sin(q1 + q2), cos(q1 + q2) (no sin^2 + cos^2 = 1 needed), which the engine cancels exactly:
# it holds at every q with det J = l1 l2 sin q2 != 0. The box is what branch and bound searches when
# the cancellation fails (a planted error).

#: distance of the certified boxes from the singular arm: |q2| in [S2_GAP, pi - S2_GAP]
S2_GAP = 0.05
#: tolerance of an identity's residual where no symbolic proof closes (a planted error is O(1))
ID_TOL = 1e-9
_PI = float(np.pi)


def _rate(mat: sp.Matrix, q, dq) -> sp.Matrix:
    """``d/dt`` of a matrix of ``q`` along ``qdot`` (chain rule, SymPy)."""
    return mat.applyfunc(lambda e: sum(sp.diff(e, q[k]) * dq[k] for k in range(len(q))))


@lru_cache(maxsize=1)
def arm_substitution() -> dict:
    """The two-link arm in place of (eq3)/(eq4)'s generic entries, and its symbols.

    ``xd``, ``xdd`` are ``d/dt``, ``d^2/dt^2`` of the forward kinematics along ``q(t)`` (independent
    of ``J`` and ``Jdot``); ``Jdot``, ``Mdot`` by the chain rule; ``C`` the Christoffel one of
    :func:`fxtsym.models.plant.planar_arm_sympy`, ``F`` the paper's disturbance (Section IV).

    Returns
    -------
    dict
        ``sub`` (generic symbol -> arm expression, for ``J, Jd, M, Md, C, G, F, xd, xdd, qd, qdd``),
        the arm's matrices ``J, Jd, M, Md, C, G, F, xd, xdd`` and symbols ``q, dq, ddq, m, l, g``.
    """
    a = plant.planar_arm_sympy(2)
    q, dq, ddq = a["q"], a["dq"], a["ddq"]
    t = sp.Symbol("t", real=True)
    qt = [sp.Function(f"q{i + 1}")(t) for i in range(2)]
    fkt = a["fk"].xreplace({q[i]: qt[i] for i in range(2)})

    def back(e):
        e = e.xreplace({sp.Derivative(qt[i], (t, 2)): ddq[i] for i in range(2)})
        e = e.xreplace({sp.Derivative(qt[i], t): dq[i] for i in range(2)})
        return e.xreplace({qt[i]: q[i] for i in range(2)})

    out = {"J": a["J"], "Jd": _rate(a["J"], q, dq), "M": a["M"], "Md": _rate(a["M"], q, dq), "C": a["C"],
           "G": a["G"], "F": plant.paper_disturbance_sympy(q), "xd": back(sp.diff(fkt, t)),
           "xdd": back(sp.diff(fkt, t, 2))}
    sub = {}
    for gen, key in ((JG, "J"), (JDG, "Jd"), (MG, "M"), (MDG, "Md"), (CG, "C"), (GG, "G"), (FG, "F"),
                     (XDG, "xd"), (XDDG, "xdd"), (QDG, "dq"), (QDDG, "ddq")):
        val = out[key] if key in out else (dq if key == "dq" else ddq)
        for k in range(len(gen)):
            sub[gen[k]] = val[k]
    out.update(sub=sub, q=q, dq=dq, ddq=ddq, m=a["m"], l=a["l"], g=a["g"])
    return out


def arm_domain(what: str, *, side: int = 1, accel: bool = False, params: str = "random", extra=(),
               symbolic: bool = True, used=None) -> Domain:
    """The domain of a two-link arm claim: joint angles, rates (and accelerations), masses and lengths.

    Parameters
    ----------
    what : str
        What is certified there (first words of the domain's text).
    side : int, optional
        ``+1``: ``q2 in [S2_GAP, pi - S2_GAP]``, ``-1``: its mirror (``sin q2 = 0`` is the singular arm).
    accel : bool, optional
        Include ``qdd in [-20, 20]^2``.
    params : str, optional
        ``'random'``: ``m_i in [0.2, 5]`` kg, ``l_i in [0.1, 1]`` m (coordinates); ``'paper'``: Table I
        (fixed: m1 = 1.5, m2 = 1, l1 = l2 = 0.3).
    extra : sequence of (sympy.Symbol, float, float), optional
        Further coordinates (e.g. torques).
    symbolic : bool, optional
        Say in the text that a symbolic proof covers every non-singular ``q`` (identities).
    used : set of sympy.Symbol, optional
        The claim's symbols the residuals hold: the other coordinates are left out (branch and bound
        would split them for nothing).

    Returns
    -------
    Domain

    Raises
    ------
    ValueError
        If ``side`` is not +1 or -1 or ``params`` is unknown.
    """
    if side not in (1, -1):
        raise ValueError(f"arm_domain: side must be +1 or -1, got {side!r}")
    if params not in ("random", "paper"):
        raise ValueError(f"arm_domain: params must be 'random' or 'paper', got {params!r}")
    a = arm_substitution()
    q, dq, ddq, m, l, g = a["q"], a["dq"], a["ddq"], a["m"], a["l"], a["g"]
    q2 = (S2_GAP, _PI - S2_GAP) if side > 0 else (-_PI + S2_GAP, -S2_GAP)
    coords = [(coord("q1"), -_PI, _PI), (coord("q2"), *q2), (coord("dq1"), -5.0, 5.0), (coord("dq2"), -5.0, 5.0)]
    if accel:
        coords += [(coord("ddq1"), -20.0, 20.0), (coord("ddq2"), -20.0, 20.0)]
    subs = {s: c for s, (c, _, _) in zip([*q, *dq, *ddq], coords) if s != c}
    fixed = {g: sp.Rational(981, 100)}
    if params == "random":
        pc = [(coord(str(s)), lo, hi) for s, lo, hi in ((m[0], 0.2, 5.0), (m[1], 0.2, 5.0), (l[0], 0.1, 1.0),
                                                        (l[1], 0.1, 1.0))]
        coords += pc
        subs.update({s: c for s, (c, _, _) in zip([*m, *l], pc)})
        ptext = "m_i in [0.2, 5] kg, l_i in [0.1, 1] m"
    else:
        fixed.update({m[0]: sp.Rational(3, 2), m[1]: sp.Integer(1), l[0]: sp.Rational(3, 10),
                      l[1]: sp.Rational(3, 10)})
        ptext = "Table I: m1 = 1.5, m2 = 1 kg, l1 = l2 = 0.3 m"
    coords += list(extra)
    if used is not None:
        names = {str(x) for x in used}
        coords = [c for c in coords if str(c[0]) in names]
        subs = {k: v for k, v in subs.items() if v in {c for c, _, _ in coords}}
    have = {str(c) for c, _, _ in coords}
    box = ", ".join(t for k, t in (("q1", "q1 in [-pi, pi]"), ("q2", f"q2 in [{q2[0]:.4g}, {q2[1]:.4g}]"),
                                   ("dq1", "qdot in [-5, 5]^2"), ("ddq1", "qddot in [-20, 20]^2")) if k in have)
    box = box or "no coordinate"
    text = f"{what}: two-link arm, {ptext}, g = 9.81; " + (
        "symbolic: a rational identity in sin/cos of q1, q2, q1 + q2, so every q with det J = l1 l2 sin q2 != 0"
        f" and every real rate; box searched otherwise: {box}" if symbolic else f"certified box: {box}")
    return Domain(text, tuple(coords), subs=subs, fixed=fixed)


def identity_problems(name: str, residuals, what: str, **kw) -> list:
    """Problems ``|r| <= ID_TOL`` for each residual entry on :func:`arm_domain` (``q2 > 0`` side).

    Parameters
    ----------
    name : str
        Prefix of the problems' names.
    residuals : sequence of sympy.Expr
        The entries, in the arm's symbols.
    what : str
        What is certified (domain text).
    **kw
        Passed to :func:`arm_domain`.

    Returns
    -------
    list of Problem
    """
    residuals = [sp.sympify(r) for r in residuals]
    dom = arm_domain(what, used=set().union(*(r.free_symbols for r in residuals)), **kw)
    return [Problem(f"{name}[{i}] = 0", dom, sp.sympify(r), kind="eq", tol=ID_TOL) for i, r in enumerate(residuals)]


@certificate("eq4.Mx")
def certify_eq4_Mx(printed):
    """(eq4.Mx) on the two-link arm: ``xd^T Mx xd = qd^T M qd`` (``xd`` = d/dt fk) and ``Mx = Mx^T``.

    Together they fix ``Mx`` (a symmetric matrix is fixed by its quadratic form; ``xd`` spans R^2 where
    ``det J != 0``).

    Parameters
    ----------
    printed : object
        ``Mx`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    a = arm_substitution()
    Mx = sp.Matrix(printed).xreplace(a["sub"])
    ke = (a["xd"].T * Mx * a["xd"] - a["dq"].T * a["M"] * a["dq"])[0]
    return identity_problems("eq4.Mx", [ke, Mx[0, 1] - Mx[1, 0]], "kinetic energy and symmetry of Mx")


@certificate("eq4.Cx")
def certify_eq4_Cx(printed):
    """(eq4.Cx) on the two-link arm: ``J^T (Mx xdd + Cx xd) = M qdd + C qd``, ``Mx = J^-T M J^-1``,
    ``xd``, ``xdd`` = d/dt, d^2/dt^2 fk.

    Parameters
    ----------
    printed : object
        ``Cx`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    a = arm_substitution()
    J, M = a["J"], a["M"]
    Ji = J.inv()
    Cx = sp.Matrix(printed).xreplace(a["sub"])
    # J^T Mx = M J^-1 exactly (Mx of (eq4)); the claim is about Cx
    res = M * Ji * a["xdd"] + J.T * Cx * a["xd"] - (M * a["ddq"] + a["C"] * a["dq"])
    return identity_problems("eq4.Cx", list(res), "J^T (Mx xdd + Cx xd) = M qdd + C qd", accel=True)


def _power_problems(key, printed):
    a = arm_substitution()
    V = sp.Matrix(printed).xreplace(a["sub"])
    r = (V.T * a["xd"] - a[key].T * a["dq"])[0]
    return identity_problems(f"eq4.{key}x", [r], f"virtual power {key}x^T xd = {key}^T qd for every qd")


@certificate("eq4.Gx")
def certify_eq4_Gx(printed):
    """(eq4.Gx) on the two-link arm: ``Gx^T xd = G^T qd`` for every ``qd`` (so ``Gx = J^-T G``).

    Parameters
    ----------
    printed : object
        ``Gx`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _power_problems("G", printed)


@certificate("eq4.Fx")
def certify_eq4_Fx(printed):
    """(eq4.Fx) on the two-link arm with the paper's ``F``: ``Fx^T xd = F^T qd`` for every ``qd``.

    Parameters
    ----------
    printed : object
        ``Fx`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _power_problems("F", printed)


def _without_q1(e, q1):
    """``e`` at ``q1 = 0``, simplified, when ``de/dq1 == 0`` is proven (SymPy); else ``e`` unchanged."""
    if not trig_zero(sp.expand(sp.diff(sp.expand_trig(e), q1))):
        return e
    e0 = sp.expand(e.xreplace({q1: 0}))
    e2 = sp.factor(sp.trigsimp(e0))
    return e2 if trig_zero(e0 - e2) else e0


def _sign_part(e):
    """``e`` without the factors SymPy proves positive (``m_i, l_i > 0`` by assumption; positive numbers):
    the sign of ``e`` is that of the rest (boxes of wide positive products enclose poorly in ball
    arithmetic, so dividing them out keeps branch and bound low-dimensional)."""
    f = sp.factor(e)
    keep = [a for a in sp.Mul.make_args(f) if not a.is_positive]
    return sp.Mul(*keep)


def spd_problems(name: str, Mx: sp.Matrix, J: sp.Matrix, what: str, **kw) -> list:
    """Property 1 as problems: ``A = det(J)^2 Mx`` (a polynomial in the atoms: ``J^-1 = adj J / det J``)
    symmetric, ``tr A > 0`` and ``det A > 0`` (a symmetric 2 x 2 matrix is positive definite iff both;
    the positive factor ``det(J)^2`` keeps the signs), on both sides ``q2 > 0``, ``q2 < 0``.

    ``tr A`` and ``det A`` are invariants of the rotation ``q1``: where ``d/dq1 == 0`` is proven
    symbolically they are certified at ``q1 = 0`` (simplified, equality checked), for every ``q1``; the
    factors SymPy proves positive are divided out (the sign is the rest's).

    Parameters
    ----------
    name : str
        Prefix of the problems' names.
    Mx : sympy.Matrix
        ``Mx`` in the arm's symbols.
    J : sympy.Matrix
        The arm's Jacobian (its determinant clears ``Mx``'s denominators).
    what : str
        What is certified (domain text).
    **kw
        Passed to :func:`arm_domain`.

    Returns
    -------
    list of Problem
    """
    q1 = arm_substitution()["q"][0]
    d = J.det()
    A = (d**2 * sp.Matrix(Mx)).applyfunc(sp.cancel)
    tr = _sign_part(_without_q1(A[0, 0] + A[1, 1], q1))
    det = _sign_part(_without_q1(sp.expand(A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]), q1))
    free = ("" if q1 in (tr.free_symbols | det.free_symbols) else " (tr, det proven independent of q1)") + \
        "; factors SymPy proves positive (m_i, l_i > 0) divided out of tr, det"
    sym_r = A[0, 1] - A[1, 0]
    out = []
    for side in (1, -1):
        sg = "q2 > 0" if side > 0 else "q2 < 0"
        strict = arm_domain(what + free, side=side, symbolic=False, used=tr.free_symbols | det.free_symbols, **kw)
        sym = arm_domain(what, side=side, used=sym_r.free_symbols, **kw)
        out += [Problem(f"{name} symmetric ({sg})", sym, sym_r, kind="eq", tol=ID_TOL),
                Problem(f"{name} tr > 0 ({sg})", strict, -tr, kind="lt"),
                Problem(f"{name} det > 0 ({sg})", strict, -det, kind="lt")]
    return out


@certificate("prop1")
def certify_prop1(printed):
    """(prop1) on the two-link arm (m, l in a box): ``Mx`` of (eq4) symmetric positive definite.

    Parameters
    ----------
    printed : object
        ``Mx`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    a = arm_substitution()
    Mx = sp.Matrix(printed).xreplace(a["sub"])
    return spd_problems("Mx", Mx, a["J"], "Property 1 (Sylvester on det(J)^2 Mx)")


@certificate("prop2")
def certify_prop2(printed):
    """(prop2) on the two-link arm: ``S + S^T = 0`` for ``S = dMx/dt - 2 Cx`` (printed ``Cx``,
    ``dMx/dt`` by the chain rule, the Christoffel ``C``).

    Parameters
    ----------
    printed : object
        ``Cx`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    a = arm_substitution()
    S = cartesian_printed()["Mxdot"].xreplace(a["sub"]) - 2 * sp.Matrix(printed).xreplace(a["sub"])
    return identity_problems("S + S^T", [2 * S[0, 0], S[0, 1] + S[1, 0], 2 * S[1, 1]],
                             "dMx/dt - 2Cx skew")
