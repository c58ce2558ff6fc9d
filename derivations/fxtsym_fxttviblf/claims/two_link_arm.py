"""Claims of Section IV's printed two-link model: tau, M, C, G, F, J and Properties 1-2 for it.

The printed model (:func:`fxtsym.models.plant.paper_two_link_printed`) is checked against
itself (``M``, ``C``, ``G`` by coefficient matching in the printed ``tau``) and against an
independent Euler-Lagrange derivation and forward kinematics of the point-mass arm
(:func:`fxtsym_fxttviblf.claims._helpers.euler_lagrange_tau`).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.models import plant
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, lambdify
from fxtsym_fxttviblf.claims._helpers import arm_samples, euler_lagrange_tau, eval_matrix, eval_matrix_args, mx_spd, not_applicable, residual_result, skew_residual, transpose, trig_zero
from fxtsym_fxttviblf.claims.arm_model import ID_TOL, JDG, JG, MDG, MG, CG, arm_domain, cartesian_printed, spd_problems


#: Table I: m1, m2 [kg], l1, l2 [m]; g = 9.81 m/s^2 (not printed)
PAPER_PARAMS = {"m1": 1.5, "m2": 1.0, "l1": 0.3, "l2": 0.3, "g": plant.GRAVITY}
_S = plant.planar_arm_sympy(2)
Q, DQ, DDQ = _S["q"], _S["dq"], _S["ddq"]
MS, LS, GS = _S["m"], _S["l"], _S["g"]


def _subs_params(expr):
    return sp.sympify(expr).xreplace({MS[0]: PAPER_PARAMS["m1"], MS[1]: PAPER_PARAMS["m2"],
                                      LS[0]: PAPER_PARAMS["l1"], LS[1]: PAPER_PARAMS["l2"], GS: PAPER_PARAMS["g"]})


def _printed():
    return plant.paper_two_link_printed()


def christoffel_C():
    """Coriolis matrix from the Christoffel symbols of the printed ``M``.

    Returns
    -------
    sympy.Matrix
    """
    M = _printed()["M"]
    C = sp.zeros(2, 2)
    for i in range(2):
        for j in range(2):
            C[i, j] = sp.simplify(sum(sp.Rational(1, 2) * (sp.diff(M[i, j], Q[k]) + sp.diff(M[i, k], Q[j])
                                                           - sp.diff(M[j, k], Q[i])) * DQ[k] for k in range(2)))
    return C


CHRISTOFFEL_TEX = (r"C=\left[\begin{matrix}-m_2l_1l_2s_2\dot{q}_2 & -m_2l_1l_2s_2(\dot{q}_1+\dot{q}_2)\\"
                   r" m_2l_1l_2s_2\dot{q}_1 & 0\end{matrix}\right]")


def _joint_samples(ctx: Context, n=None, *, s2_min=1e-3):
    """Seeded ``q, dq, ddq`` (Table I parameters), ``|sin q2| >= 0.05`` except points pushed to ``s2_min``."""
    s = arm_samples(ctx, n, params="paper", s2_min=s2_min)
    return s


def _eval(mat, s: dict) -> np.ndarray:
    """Evaluate a SymPy matrix in ``q, dq, ddq`` (and the arm parameters) at Table I parameters."""
    mat = sp.Matrix(_subs_params(mat))
    args = [*Q, *DQ, *DDQ]
    return eval_matrix_args(mat, args, [s[k] for k in ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2")])


def _zero(mat) -> bool:
    return all(trig_zero(e) for e in sp.Matrix(mat))


def _fk_geometry():
    """Tip position of the two-link arm from its geometry (Fig. Twolink): independent of :mod:`fxtsym.models.plant`."""
    return sp.Matrix([LS[0] * sp.cos(Q[0]) + LS[1] * sp.cos(Q[0] + Q[1]),
                      LS[0] * sp.sin(Q[0]) + LS[1] * sp.sin(Q[0] + Q[1])])


def _mx_from(M, J, s):
    Mn, Jn = _eval(M, s), _eval(J, s)
    Ji = np.linalg.inv(Jn)
    return transpose(Ji) @ Mn @ Ji


def _prop2_residuals(C, s):
    """Joint ``(N + N^T)`` with ``N = dM/dt - 2C`` and Cartesian ``S + S^T`` with ``S = dMx/dt - 2Cx``."""
    P = _printed()
    M, J = P["M"], P["J"]
    Md = M.applyfunc(lambda e: sum(sp.diff(e, Q[k]) * DQ[k] for k in range(2)))
    Jd = J.applyfunc(lambda e: sum(sp.diff(e, Q[k]) * DQ[k] for k in range(2)))
    Mn, Mdn, Cn, Jn, Jdn = (_eval(x, s) for x in (M, Md, C, J, Jd))
    Nj = Mdn - 2 * Cn
    vals = {}
    for name, arr in (("J", Jn), ("Jd", Jdn), ("M", Mn), ("Md", Mdn), ("C", Cn)):
        for i in range(2):
            for j in range(2):
                vals[f"{name}{i + 1}{j + 1}"] = arr[:, i, j]
    cp = cartesian_printed()
    Mxd = eval_matrix(cp["Mxdot"], vals)
    Cx = eval_matrix(cp["Cx"], vals)
    Sx = Mxd - 2 * Cx
    return (skew_residual(Nj), np.abs(Mdn) + 2 * np.abs(Cn)), (skew_residual(Sx), np.abs(Mxd) + 2 * np.abs(Cx))


@claim("sec4.tau", section="IV", summary="printed joint torques = Euler-Lagrange",
       printed=lambda: _printed()["tau"],
       latex=r"\tau _1&=m_2l_{2}^{2}\left( \ddot{q}_1+\ddot{q}_2 \right) +m_2l_1l_2c_2\left( 2\ddot{q}_1+\ddot{q}_2 \right) +\left( m_1+m_2 \right) l_{1}^{2}\ddot{q}_1-\\ &m_2l_1l_2s_2\dot{q}_{2}^{2}-2m_2l_1l_2s_2\dot{q}_1\dot{q}_2+m_2l_2gc_{12}+\left( m_1+m_2 \right) l_1gc_1\\ \tau _2&=m_2l_1l_2c_2\ddot{q}_1+m_2l_1l_2s_2\dot{q}_{1}^{2}+m_2l_2gc_{12}+m_2l_{2}^{2}\left( \ddot{q}_1+\ddot{q}_2 \right)")
def check_tau(printed, ctx: Context) -> Result:
    """Printed ``tau`` against the Euler-Lagrange equations of the point-mass arm (symbolic).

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
    if _zero(sp.Matrix(printed) - el["tau"]):
        return Result("pass", "symbolic: Lagrangian of point masses at the link tips, d/dt dL/dqdot - dL/dq", 0.0, 0.0,
                      note="vertical plane, gravity along -x2 (G has c1, c12), g not printed (9.81 assumed elsewhere)")
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(el["tau"], s)
    return residual_result(a - b, np.abs(b) + 1, s, "symbolic nonzero; sampled at Table I parameters")


@claim("sec4.M", section="IV", summary="M = coefficient of qdd in tau",
       printed=lambda: _printed()["M"],
       latex=r"M\left( q \right) =\left[ \begin{matrix} m_2l_{2}^{2}+2m_2l_1l_2c_2+\left( m_1+m_2 \right) l_{1}^{2}& m_2l_{2}^{2}+m_2l_1l_2c_2\\ m_2l_{2}^{2}+m_2l_1l_2c_2& m_2l_{2}^{2}\\ \end{matrix} \right]")
def check_M(printed, ctx: Context) -> Result:
    """Printed ``M`` = coefficients of ``qdd`` in the printed ``tau`` (symbolic), and vs Euler-Lagrange.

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
    tau = _printed()["tau"]
    ok_tau = _zero(sp.Matrix(printed) - tau.jacobian(DDQ))
    ok_el = _zero(sp.Matrix(printed) - euler_lagrange_tau(2)["tau"].jacobian(DDQ))
    if ok_tau and ok_el:
        return Result("pass", "symbolic: M == d tau/d qdd (printed tau and Euler-Lagrange)", 0.0, 0.0)
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(tau.jacobian(DDQ), s)
    r = residual_result(a - b, np.abs(b), s, "symbolic nonzero; sampled at Table I parameters")
    if r.status == "pass":
        r.status = "fail"
        r.note = "matches the printed tau but not the Euler-Lagrange M"
    return r


@claim("sec4.C", section="IV", summary="C qdot = velocity terms of tau",
       printed=lambda: _printed()["C"],
       latex=r"C\left( q,\dot{q} \right) =\left[ \begin{matrix} -2m_2l_1l_2s_2\dot{q}_2& -m_2l_1l_2s_2\\ m_2l_1l_2s_2\dot{q}_1& 0\\ \end{matrix} \right]")
def check_C(printed, ctx: Context) -> Result:
    """Printed ``C``: ``C qdot`` = velocity terms of the printed ``tau`` (``qdd = 0``, ``g = 0``).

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
    P = _printed()
    vel = P["tau"].xreplace({DDQ[0]: 0, DDQ[1]: 0, GS: 0})
    diff = (sp.Matrix(printed) * DQ - vel).applyfunc(sp.expand)
    if _zero(diff):
        return Result("pass", "symbolic: C qdot == tau(qdd = 0, g = 0)", 0.0, 0.0)
    s = _joint_samples(ctx)
    a, b = _eval(sp.Matrix(printed) * DQ, s), _eval(vel, s)
    alt = sp.Matrix(printed).copy()
    alt[0, 1] = alt[0, 1] * DQ[1]
    alt_ok = _zero(alt * DQ - vel)
    chris_ok = _zero(christoffel_C() * DQ - vel)
    # scale: the size of the velocity terms without the sin(q2) factor (h (1 + |dq|^2)), h = m2 l1 l2
    hq = PAPER_PARAMS["m2"] * PAPER_PARAMS["l1"] * PAPER_PARAMS["l2"] * (1 + s["dq1"] ** 2 + s["dq2"] ** 2)
    r = residual_result(a - b, hq[:, None, None] + 0 * b, s,
                              f"symbolic residual {sp.factor(diff[0])}, {sp.factor(diff[1])}; "
                              f"sampled {a.shape[0]} points at Table I parameters (dq in [-5, 5])",
                              corrected=CHRISTOFFEL_TEX + " (Christoffel symbols of the printed M)")
    r.note = (f"C12 = -m2 l1 l2 s2 lacks a qdot factor (dimensionally inconsistent); Christoffel C reproduces tau: "
              f"{chris_ok}; C12 = -m2 l1 l2 s2 qdot2 also reproduces tau: {alt_ok}, but then dM/dt - 2C is not "
              "skew (see sec4.prop2)")
    return r


@claim("sec4.G", section="IV", summary="G = tau at rest = dP/dq",
       printed=lambda: _printed()["G"],
       latex=r"G\left( q \right) =\left[ \begin{array}{c} m_2l_2gc_{12}+\left( m_1+m_2 \right) l_1gc_1\\ m_2l_2gc_{12}\\ \end{array} \right]")
def check_G(printed, ctx: Context) -> Result:
    """Printed ``G`` = printed ``tau`` at rest, and the gradient of the potential energy (symbolic).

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
    P = _printed()
    rest = P["tau"].xreplace({DDQ[0]: 0, DDQ[1]: 0, DQ[0]: 0, DQ[1]: 0})
    y1 = LS[0] * sp.sin(Q[0])
    y2 = y1 + LS[1] * sp.sin(Q[0] + Q[1])
    pot = MS[0] * GS * y1 + MS[1] * GS * y2
    grad = sp.Matrix([sp.diff(pot, q) for q in Q])
    ok = _zero(sp.Matrix(printed) - rest) and _zero(sp.Matrix(printed) - grad)
    if ok:
        return Result("pass", "symbolic: G == tau(qdd = qdot = 0) == dP/dq, P = g (m1 y1 + m2 y2)", 0.0, 0.0)
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(grad, s)
    r = residual_result(a - b, np.abs(b), s, "symbolic nonzero; sampled at Table I parameters")
    if r.status == "pass":
        r.status = "fail"
    return r


@claim("sec4.F", section="IV", summary="disturbance (transcription)",
       printed=lambda: _printed()["F"],
       latex=r"F\left( q,\dot{q} \right) =\left[ \begin{array}{c} 4c_1s_2 + 6c_{1}^{2}-2\\ -4c_1s_2-6c_{1}^{2}+2\\ \end{array} \right]")
def check_F(printed, ctx: Context) -> Result:
    """``F(q, qdot)``: a transcription only (a disturbance; no claim about it). Its range is reported.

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
    n = ctx.samples
    q1, q2 = ctx.rng.uniform(-np.pi, np.pi, (2, n))
    f = lambdify([Q[0], Q[1]], sp.Matrix(printed)[0])(q1, q2)
    return Result("unchecked", f"transcription; range sampled on {n} points",
                  note=f"no claim to check; F depends on q only (not on qdot), F2 = -F1, F1 in "
                       f"[{f.min():.4g}, {f.max():.4g}] (analytically [-8/3, 8]); unknown to the model-based law "
                       "(Section IV-A)")


@claim("sec4.J", section="IV", summary="J = d fk/dq",
       printed=lambda: _printed()["J"],
       latex=r"J\left( q \right) =\left[ \begin{matrix} -l_1s_1-l_2s_{12}& -l_2s_{12}\\ l_1c_1+l_2c_{12}& l_2c_{12}\\ \end{matrix} \right]")
def check_J(printed, ctx: Context) -> Result:
    """Printed ``J`` = ``d fk/dq`` (symbolic).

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
    ref = _fk_geometry().jacobian(Q)
    if _zero(sp.Matrix(printed) - ref):
        return Result("pass", "symbolic: J == d fk/dq, fk = [l1 c1 + l2 c12, l1 s1 + l2 s12]", 0.0, 0.0,
                      note=f"det J = {sp.simplify(sp.Matrix(printed).det())}: singular at q2 = 0, pi")
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(ref, s)
    r = residual_result(a - b, np.abs(b) + 0.3, s, "symbolic nonzero; sampled")
    if r.status == "pass":
        r.status = "fail"
    return r


@claim("sec4.prop1", section="IV", summary="Property 1 for the printed model",
       printed=lambda: _printed()["M"],
       latex=(r"\emph{Property 1}: The matrix $M_x$ is symmetric positive definite.", r"M\left( q \right) =\left[ \begin{matrix} m_2l_{2}^{2}+2m_2l_1l_2c_2+\left( m_1+m_2 \right) l_{1}^{2}& m_2l_{2}^{2}+m_2l_1l_2c_2\\ m_2l_{2}^{2}+m_2l_1l_2c_2& m_2l_{2}^{2}\\ \end{matrix} \right]"))
def check_prop1(printed, ctx: Context) -> Result:
    """Property 1 for the printed model: ``Mx = J^-T M J^-1`` SPD at Table I parameters (printed ``M``, ``J``).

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
    s = _joint_samples(ctx)
    Mx = _mx_from(printed, _printed()["J"], s)
    return mx_spd(Mx, s, f"eigvalsh of J^-T M J^-1, {Mx.shape[0]} samples (Table I; |sin q2| >= 1e-3)")


@claim("sec4.prop2", section="IV", summary="Property 2 with the printed C",
       printed=lambda: _printed()["C"],
       latex=(r"\emph{Property 2}: The matrix $\dot{M}_x-2C_x$ is skew symmetric.", r"C\left( q,\dot{q} \right) =\left[ \begin{matrix} -2m_2l_1l_2s_2\dot{q}_2& -m_2l_1l_2s_2\\ m_2l_1l_2s_2\dot{q}_1& 0\\ \end{matrix} \right]"))
def check_prop2(printed, ctx: Context) -> Result:
    """Property 2 for the printed model with the printed ``C``: ``dM/dt - 2C`` and ``dMx/dt - 2Cx`` skew?

    ``dM/dt``, ``dJ/dt`` by SymPy along ``qdot``; ``Cx`` and ``dMx/dt`` from the printed (eq4).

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
    s = _joint_samples(ctx)
    (rj, sj), (rx, sx) = _prop2_residuals(sp.Matrix(printed), s)
    joint = residual_result(rj, sj, s, "joint")
    cart = residual_result(rx, sx, s, "cartesian")
    (cj, cjs), (cx_, cxs) = _prop2_residuals(christoffel_C(), s)
    chj = residual_result(cj, cjs, s, "joint")
    chx = residual_result(cx_, cxs, s, "cartesian")
    alt = sp.Matrix(printed).copy()
    alt[0, 1] = alt[0, 1] * DQ[1]
    (aj, ajs), _ = _prop2_residuals(alt, s)
    alt_r = residual_result(aj, ajs, s, "joint")
    method = (f"sampled {rj.shape[0]} points at Table I parameters: sym(dM/dt - 2C) and sym(dMx/dt - 2Cx) "
              "with (eq4), dM/dt, dJ/dt by SymPy")
    note = (f"with the Christoffel C: joint {chj.status} (rel {chj.max_rel_error:.1g}), Cartesian {chx.status} "
            f"(rel {chx.max_rel_error:.1g}); with C12 = -m2 l1 l2 s2 qdot2: joint {alt_r.status} "
            f"(rel {alt_r.max_rel_error:.2g})")
    if joint.status == "pass" and cart.status == "pass":
        return Result("pass", method, max(joint.max_abs_error, cart.max_abs_error),
                      max(joint.max_rel_error, cart.max_rel_error), note=note)
    worst = joint if joint.status == "fail" else cart  # joint space: well conditioned
    return Result("fail", method, worst.max_abs_error, worst.max_rel_error, worst.counterexample,
                  corrected=CHRISTOFFEL_TEX, note=f"joint space {joint.status}, Cartesian {cart.status}; " + note)


not_applicable('a transcription of the friction model F of Section IV',
               'sec4.F')


# ----------------------------------------------------------------------------- certificates

_TABLE1 = {MS[0]: sp.Rational(3, 2), MS[1]: sp.Integer(1), LS[0]: sp.Rational(3, 10), LS[1]: sp.Rational(3, 10),
           GS: sp.Rational(981, 100)}
_PI = float(np.pi)


def _joint_domain(what: str, residuals) -> Domain:
    """Table I, ``q in [-pi, pi]^2``, ``qdot in [-5, 5]^2`` (the coordinates the residuals hold)."""
    used = {str(x) for r in residuals for x in sp.sympify(r).free_symbols}
    coords = tuple((coord(n), lo, hi) for n, lo, hi in (("q1", -_PI, _PI), ("q2", -_PI, _PI), ("dq1", -5.0, 5.0),
                                                         ("dq2", -5.0, 5.0)) if n in used)
    return Domain(f"{what}: printed two-link model at Table I (m1 = 1.5, m2 = 1 kg, l1 = l2 = 0.3 m, g = 9.81); "
                  "q in [-pi, pi]^2, qdot in [-5, 5]^2", coords, fixed=_TABLE1)


@certificate("sec4.C")
def certify_sec4_C(printed):
    """(sec4.C) ``C qdot`` = the velocity terms of the printed ``tau`` (``qdd = 0``, ``g = 0``), per entry.

    Parameters
    ----------
    printed : object
        The printed ``C``, or a planted error (or the Christoffel ``C``) in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    vel = _printed()["tau"].xreplace({DDQ[0]: 0, DDQ[1]: 0, GS: 0})
    res = list((sp.Matrix(printed) * DQ - vel).applyfunc(sp.expand))
    dom = _joint_domain("C qdot = tau(qdd = 0, g = 0)", res)
    return [Problem(f"(C qdot - tau_vel)[{i}] = 0", dom, r, kind="eq", tol=ID_TOL) for i, r in enumerate(res)]


@certificate("sec4.prop1")
def certify_sec4_prop1(printed):
    """(sec4.prop1) ``Mx = J^-T M J^-1`` positive definite for the printed ``M``, ``J`` at Table I.

    Parameters
    ----------
    printed : object
        The printed ``M``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    J = _printed()["J"]
    Ji = J.inv()
    return spd_problems("Mx", Ji.T * sp.Matrix(printed) * Ji, J, "Property 1 for the printed M, J (Sylvester on "
                        "det(J)^2 Mx)", params="paper")


@certificate("sec4.prop2")
def certify_sec4_prop2(printed):
    """(sec4.prop2) with the printed ``C`` at Table I: ``N + N^T = 0`` for ``N = dM/dt - 2C`` (joint
    space; equivalent to Property 2 by prop2.equiv), then ``S + S^T = 0`` for ``S = dMx/dt - 2Cx`` of
    (eq4) with the printed ``M``, ``J``.

    Parameters
    ----------
    printed : object
        The printed ``C``, or a planted error (or the Christoffel ``C``) in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    P = _printed()
    C = sp.Matrix(printed)
    rate = lambda mat: mat.applyfunc(lambda e: sum(sp.diff(e, Q[k]) * DQ[k] for k in range(2)))  # noqa: E731
    Md, Jd = rate(P["M"]), rate(P["J"])
    N = Md - 2 * C
    joint = [sp.expand(2 * N[0, 0]), sp.expand(N[0, 1] + N[1, 0]), sp.expand(2 * N[1, 1])]
    jd = _joint_domain("dM/dt - 2C skew", joint)
    out = [Problem(f"joint (N + N^T)[{k}] = 0", jd, r, kind="eq", tol=ID_TOL)
           for k, r in zip(("11", "12", "22"), joint)]
    sub = {}
    for gen, val in ((JG, P["J"]), (JDG, Jd), (MG, P["M"]), (MDG, Md), (CG, C)):
        for k in range(4):
            sub[gen[k]] = val[k]
    cp = cartesian_printed()
    S = cp["Mxdot"].xreplace(sub) - 2 * cp["Cx"].xreplace(sub)
    cart = [2 * S[0, 0], S[0, 1] + S[1, 0], 2 * S[1, 1]]
    used = set().union(*(sp.sympify(r).free_symbols for r in cart))
    cd = arm_domain("dMx/dt - 2Cx skew (eq4)", params="paper", used=used)
    out += [Problem(f"Cartesian (S + S^T)[{k}] = 0", cd, r, kind="eq", tol=ID_TOL)
            for k, r in zip(("11", "12", "22"), cart)]
    return out
