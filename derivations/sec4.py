"""Claims of Section IV and Tables I-II: the two-link model, the simulation data and its consistency.

The printed model (:func:`fxtsym.plant.paper_two_link_printed`) is checked against
itself (``M``, ``C``, ``G`` by coefficient matching in the printed ``tau``) and against an
independent Euler-Lagrange derivation and forward kinematics of the point-mass arm
(:func:`derivations.sec2.euler_lagrange_tau`). The simulation data of Table I are
checked for consistency (``x(0)`` vs ``q(0)``, singularity of ``J``, feasibility of the
bounds (kc), admittance (eq10) with (fe) and (xd)).
"""
from __future__ import annotations

import math
from fractions import Fraction
from functools import lru_cache

import numpy as np
import sympy as sp

from derivations import sec2
from fxtsym import blf, plant
from fxtsym.verify import Claim, Context, Result, compare, sample_blf

__all__ = ["claims", "PAPER_PARAMS", "printed_kc", "printed_fe", "printed_alpha", "christoffel_C", "blf_by_definition"]

SEP = sec2.SEP
#: Table I: m1, m2 [kg], l1, l2 [m]; g = 9.81 m/s^2 (not printed)
PAPER_PARAMS = {"m1": 1.5, "m2": 1.0, "l1": 0.3, "l2": 0.3, "g": plant.GRAVITY}

_S = plant.planar_arm_sympy(2)
Q, DQ, DDQ = _S["q"], _S["dq"], _S["ddq"]
MS, LS, GS = _S["m"], _S["l"], _S["g"]
T = sp.Symbol("t", real=True)


def _subs_params(expr):
    return sp.sympify(expr).xreplace({MS[0]: PAPER_PARAMS["m1"], MS[1]: PAPER_PARAMS["m2"],
                                      LS[0]: PAPER_PARAMS["l1"], LS[1]: PAPER_PARAMS["l2"], GS: PAPER_PARAMS["g"]})


def _printed():
    return plant.paper_two_link_printed()


def christoffel_C():
    """Coriolis matrix from the Christoffel symbols of the printed ``M``."""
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
    s = sec2.arm_samples(ctx, n, params="paper", s2_min=s2_min)
    return s


def _eval(mat, s: dict) -> np.ndarray:
    """Evaluate a SymPy matrix in ``q, dq, ddq`` (and the arm parameters) at Table I parameters."""
    mat = sp.Matrix(_subs_params(mat))
    args = [*Q, *DQ, *DDQ]
    return sec2.eval_matrix_args(mat, args, [s[k] for k in ("q1", "q2", "dq1", "dq2", "ddq1", "ddq2")])


def _zero(mat) -> bool:
    return all(sec2.trig_zero(e) for e in sp.Matrix(mat))


# ============================================================================ model

def check_tau(printed, ctx: Context) -> Result:
    """Printed ``tau`` against the Euler-Lagrange equations of the point-mass arm (symbolic)."""
    el = sec2.euler_lagrange_tau(2)
    if _zero(sp.Matrix(printed) - el["tau"]):
        return Result("pass", "symbolic: Lagrangian of point masses at the link tips, d/dt dL/dqdot - dL/dq", 0.0, 0.0,
                      note="vertical plane, gravity along -x2 (G has c1, c12), g not printed (9.81 assumed elsewhere)")
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(el["tau"], s)
    return sec2.residual_result(a - b, np.abs(b) + 1, s, "symbolic nonzero; sampled at Table I parameters")


def check_M(printed, ctx: Context) -> Result:
    """Printed ``M`` = coefficients of ``qdd`` in the printed ``tau`` (symbolic), and vs Euler-Lagrange."""
    tau = _printed()["tau"]
    ok_tau = _zero(sp.Matrix(printed) - tau.jacobian(DDQ))
    ok_el = _zero(sp.Matrix(printed) - sec2.euler_lagrange_tau(2)["tau"].jacobian(DDQ))
    if ok_tau and ok_el:
        return Result("pass", "symbolic: M == d tau/d qdd (printed tau and Euler-Lagrange)", 0.0, 0.0)
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(tau.jacobian(DDQ), s)
    r = sec2.residual_result(a - b, np.abs(b), s, "symbolic nonzero; sampled at Table I parameters")
    if r.status == "pass":
        r.status = "fail"
        r.note = "matches the printed tau but not the Euler-Lagrange M"
    return r


def check_C(printed, ctx: Context) -> Result:
    """Printed ``C``: ``C qdot`` = velocity terms of the printed ``tau`` (``qdd = 0``, ``g = 0``)."""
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
    r = sec2.residual_result(a - b, hq[:, None, None] + 0 * b, s,
                              f"symbolic residual {sp.factor(diff[0])}, {sp.factor(diff[1])}; "
                              f"sampled {a.shape[0]} points at Table I parameters (dq in [-5, 5])",
                              corrected=CHRISTOFFEL_TEX + " (Christoffel symbols of the printed M)")
    r.note = (f"C12 = -m2 l1 l2 s2 lacks a qdot factor (dimensionally inconsistent); Christoffel C reproduces tau: "
              f"{chris_ok}; C12 = -m2 l1 l2 s2 qdot2 also reproduces tau: {alt_ok}, but then dM/dt - 2C is not "
              "skew (see sec4.prop2)")
    return r


def check_G(printed, ctx: Context) -> Result:
    """Printed ``G`` = printed ``tau`` at rest, and the gradient of the potential energy (symbolic)."""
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
    r = sec2.residual_result(a - b, np.abs(b), s, "symbolic nonzero; sampled at Table I parameters")
    if r.status == "pass":
        r.status = "fail"
    return r


def _fk_geometry():
    """Tip position of the two-link arm from its geometry (Fig. Twolink): independent of :mod:`fxtsym.plant`."""
    return sp.Matrix([LS[0] * sp.cos(Q[0]) + LS[1] * sp.cos(Q[0] + Q[1]),
                      LS[0] * sp.sin(Q[0]) + LS[1] * sp.sin(Q[0] + Q[1])])


def check_J(printed, ctx: Context) -> Result:
    """Printed ``J`` = ``d fk/dq`` (symbolic)."""
    ref = _fk_geometry().jacobian(Q)
    if _zero(sp.Matrix(printed) - ref):
        return Result("pass", "symbolic: J == d fk/dq, fk = [l1 c1 + l2 c12, l1 s1 + l2 s12]", 0.0, 0.0,
                      note=f"det J = {sp.simplify(sp.Matrix(printed).det())}: singular at q2 = 0, pi")
    s = _joint_samples(ctx)
    a, b = _eval(printed, s), _eval(ref, s)
    r = sec2.residual_result(a - b, np.abs(b) + 0.3, s, "symbolic nonzero; sampled")
    if r.status == "pass":
        r.status = "fail"
    return r


def check_F(printed, ctx: Context) -> Result:
    """``F(q, qdot)``: a transcription only (a disturbance; no claim about it). Its range is reported."""
    n = ctx.samples
    q1, q2 = ctx.rng.uniform(-np.pi, np.pi, (2, n))
    f = sec2.lambdify([Q[0], Q[1]], sp.Matrix(printed)[0])(q1, q2)
    return Result("unchecked", f"transcription; range sampled on {n} points",
                  note=f"no claim to check; F depends on q only (not on qdot), F2 = -F1, F1 in "
                       f"[{f.min():.4g}, {f.max():.4g}] (analytically [-8/3, 8]); unknown to the model-based law "
                       "(Section IV-A)")


def _mx_from(M, J, s):
    Mn, Jn = _eval(M, s), _eval(J, s)
    Ji = np.linalg.inv(Jn)
    return sec2.transpose(Ji) @ Mn @ Ji


def check_prop1(printed, ctx: Context) -> Result:
    """Property 1 for the printed model: ``Mx = J^-T M J^-1`` SPD at Table I parameters (printed ``M``, ``J``)."""
    s = _joint_samples(ctx)
    Mx = _mx_from(printed, _printed()["J"], s)
    return sec2.mx_spd(Mx, s, f"eigvalsh of J^-T M J^-1, {Mx.shape[0]} samples (Table I; |sin q2| >= 1e-3)")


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
    cp = sec2.cartesian_printed()
    Mxd = sec2.eval_matrix(cp["Mxdot"], vals)
    Cx = sec2.eval_matrix(cp["Cx"], vals)
    Sx = Mxd - 2 * Cx
    return (sec2.skew_residual(Nj), np.abs(Mdn) + 2 * np.abs(Cn)), (sec2.skew_residual(Sx), np.abs(Mxd) + 2 * np.abs(Cx))


def check_prop2(printed, ctx: Context) -> Result:
    """Property 2 for the printed model with the printed ``C``: ``dM/dt - 2C`` and ``dMx/dt - 2Cx`` skew?

    ``dM/dt``, ``dJ/dt`` by SymPy along ``qdot``; ``Cx`` and ``dMx/dt`` from the printed (eq4).
    """
    s = _joint_samples(ctx)
    (rj, sj), (rx, sx) = _prop2_residuals(sp.Matrix(printed), s)
    joint = sec2.residual_result(rj, sj, s, "joint")
    cart = sec2.residual_result(rx, sx, s, "cartesian")
    (cj, cjs), (cx_, cxs) = _prop2_residuals(christoffel_C(), s)
    chj = sec2.residual_result(cj, cjs, s, "joint")
    chx = sec2.residual_result(cx_, cxs, s, "cartesian")
    alt = sp.Matrix(printed).copy()
    alt[0, 1] = alt[0, 1] * DQ[1]
    (aj, ajs), _ = _prop2_residuals(alt, s)
    alt_r = sec2.residual_result(aj, ajs, s, "joint")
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


# ============================================================================ Table I data

Q0_PRINTED = (0.5236, 2.0944)
X0_PRINTED = (0.0, 0.0)


def _fk_num(q1, q2, l1=0.3, l2=0.3):
    return np.array([l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l1 * np.sin(q1) + l2 * np.sin(q1 + q2)])


def check_q0(printed, ctx: Context) -> Result:
    """Table I ``q(0) = [0.5236, 2.0944]`` as 4-decimal roundings of ``[pi/6, 2 pi/3]``."""
    ref = np.array([math.pi / 6, 2 * math.pi / 3])
    err = np.abs(np.asarray(printed, float) - ref)
    ok = bool(np.all(err <= 5e-5))
    x_r = _fk_num(*printed)
    x_e = _fk_num(*ref)
    return Result("pass" if ok else "fail", "exact comparison with pi/6, 2pi/3", float(err.max()),
                  float((err / ref).max()), None if ok else {"printed": list(printed), "pi/6, 2pi/3": ref.tolist()},
                  note=f"|q0 - (pi/6, 2pi/3)| = ({err[0]:.2g}, {err[1]:.2g}) rad; FK(printed q0) - FK(exact) = "
                       f"({x_r[0] - x_e[0]:.2g}, {x_r[1] - x_e[1]:.2g}) m")


def check_x0(printed, ctx: Context) -> Result:
    """Table I ``x(0) = [0, 0]`` against the forward kinematics of Table I's ``q(0)``."""
    fk = _fk_num(*Q0_PRINTED)
    err = np.abs(np.asarray(printed, float) - fk)
    ok = bool(np.all(err <= 1e-3))
    s2 = math.sin(Q0_PRINTED[1])
    note = (f"FK(q0) = ({fk[0]:.3g}, {fk[1]:.6g}) m; det J(q0) = l1 l2 sin q2 = {0.09 * s2:.4g}; x = [0, 0] "
            "would need q2 = pi (det J = 0, singular; see sec4.singular)")
    if ok:
        return Result("pass", "forward kinematics of q(0) (l1 = l2 = 0.3)", float(err.max()), None, note=note)
    return Result("fail", "forward kinematics of q(0) (l1 = l2 = 0.3)", float(err.max()), float(err.max() / 0.3),
                  {"printed_x0": list(printed), "FK_q0": fk.tolist()}, corrected="x(0) = [0, 0.3]^T", note=note)


def printed_kc():
    """(kc) as printed: ``(k_c1(t), k_c2(t))``."""
    return (sp.Rational(48, 100) + sp.Rational(1, 10) * sp.cos(sp.Rational(1, 5) * T - sp.pi / 3),
            -sp.Rational(48, 100) + sp.Rational(1, 10) * sp.sin(sp.Rational(1, 5) * T))


def _t_grid(ctx: Context, t_end=60.0):
    return np.sort(np.concatenate([np.linspace(0, t_end, ctx.samples), ctx.rng.uniform(0, t_end, 16)]))


def check_kc_feasible(printed, ctx: Context) -> Result:
    """(kc) with ``|x_i| <= k_c_i(t)``: the constraint set must be non-empty, i.e. ``k_c_i(t) > 0`` on [0, 60] s."""
    t = _t_grid(ctx)
    vals = [sec2.lambdify([T], k)(t) for k in printed]
    mins = [float(v.min()) for v in vals]
    maxs = [float(v.max()) for v in vals]
    bad = [i for i, v in enumerate(vals) if not np.all(v > 0)]
    method = f"dense grid of {t.size} times on [0, 60] s (and the extrema of a +- b sin/cos)"
    note = f"k_c1 in [{mins[0]:.3g}, {maxs[0]:.3g}], k_c2 in [{mins[1]:.3g}, {maxs[1]:.3g}]"
    if not bad:
        return Result("pass", method, note=note)
    i = bad[0]
    j = int(np.argmax(vals[i]))
    return Result("fail", method, float(-maxs[i]), None, {"axis": i + 1, "t": float(t[j]), f"k_c{i + 1}": maxs[i]},
                  corrected=r"k_{c_2}=\left|-0.48+0.1\sin(0.2t)\right|=0.48-0.1\sin(0.2t) (the reading kc_sign='abs')",
                  note=note + f"; max_t k_c{i + 1}(t) = {maxs[i]:.3g} < 0: |x_{i + 1}| <= k_c{i + 1} has no solution "
                              "for any t, and x(0) cannot satisfy it")


def check_xd_inside(printed, ctx: Context) -> Result:
    """With the ``|k_c|`` reading: ``x(0)`` (printed and FK), ``x_d(t)`` and ``x_r(t)`` strictly inside the bounds.

    ``x_r`` from the closed-form solution of (eq10) with the printed (fe), dense grid on [0, 60] s.
    """
    t = _t_grid(ctx)
    kc = np.abs(np.stack([sec2.lambdify([T], k)(t) for k in printed]))
    xd, _, _ = sec2.xd_paper(t)
    xr = np.stack([xd[i] + sec2.admittance_error(t, a)[0] for i, a in enumerate((1.0, 2.0))])
    m_d = (kc - np.abs(xd)).min(axis=1)
    m_r = (kc - np.abs(xr)).min(axis=1)
    kc0 = np.abs([float(k.subs(T, 0)) for k in printed])
    x0s = {"printed x(0)": np.array(X0_PRINTED), "FK(q0)": _fk_num(*Q0_PRINTED)}
    m0 = {k: (kc0 - np.abs(v)).min() for k, v in x0s.items()}
    ok = bool(np.all(m_d > 0) and np.all(m_r > 0) and all(v > 0 for v in m0.values()))
    method = f"dense grid of {t.size} times on [0, 60] s; x_r = x_d + closed-form (eq10) error"
    note = (f"min margins |k_c| - |.|: x_d ({m_d[0]:.3g}, {m_d[1]:.3g}) m, x_r ({m_r[0]:.3g}, {m_r[1]:.3g}) m, "
            + ", ".join(f"{k} {v:.3g} m" for k, v in m0.items()) + f"; max |x_r - x_d| = "
            f"{np.abs(xr - xd).max():.3g} m")
    if not ok:
        return Result("fail", method, note=note)
    return Result("conditional", method, condition="k_c2 read as |k_c2(t)| = 0.48 - 0.1 sin(0.2t) (kc.feasible fails "
                  "as printed); checked: margins > 0", note=note)


# ---------------------------------------------------------------------------- (kc) parity of the law

Z, XR, K = blf.Z1, blf.X_R, blf.K_C
KR = sp.Symbol("k", real=True)  # k_c without a sign assumption
DXR, DK, RHO, OMG = sp.symbols("dx_r dk_c rho omega", real=True)
TH1, TH2, KAP, PCS, QCS = sp.symbols("theta_1 theta_2 kappa_1 p_c q_c", positive=True)


def printed_alpha():
    """(s3_9) as printed (``rho``, ``omega`` as symbols), in ``z1, x_r, k, dx_r, dk_c``."""
    eta = Z + XR
    g = KR**2 - eta**2
    return (g * DXR * RHO / KR**2 - g * DK * OMG / KR**2 + Z * DK / KR
            - TH1 * Z ** (2 * PCS - 1) * KR ** (2 * PCS - 2) / g ** (PCS + 1)
            - TH2 * Z ** (2 * QCS - 1) * KR ** (2 * QCS - 2) / g ** (QCS + 1) - KAP * Z)


def _alpha_numeric(printed, *, theta1=20.0, theta2=0.01, kappa=22.0, p=Fraction(3), q=Fraction(99, 101)):
    e = sp.sympify(printed).xreplace({TH1: theta1, TH2: theta2, KAP: kappa, PCS: sp.Rational(p.numerator, p.denominator),
                                      QCS: sp.Rational(q.numerator, q.denominator)})
    den = float(p.denominator * q.denominator)
    f = sec2.lambdify_real([Z, XR, KR, DXR, DK, RHO, OMG], e)
    return lambda *v: f(*v, den=den)


@lru_cache(maxsize=1)
def _blf_integrands():
    d, x, kk = sp.symbols("d x kk", real=True)
    f = d * kk**2 / (kk**2 - (d + x) ** 2)
    return sp.lambdify((d, x, kk), [f, sp.diff(f, x), sp.diff(f, kk)], "numpy", cse=True)


def blf_by_definition(z, xr, k, nodes: int = 64, chunk: int = 10000):
    """``V``, ``rho``, ``omega`` of (s3_2)-(s3_6) *by definition* at any real ``k`` (also negative).

    Gauss-Legendre quadrature of the integrand of (s3_2) and of its SymPy partial
    derivatives in ``x_r`` and ``k_c`` (Leibniz), then ``rho = g - (dV/dx_r)/z1`` and
    ``omega = (dV/dk_c)/z1 + z1 g/k_c`` as (s3_4), (s3_6) define them.
    64 nodes are exact to rounding for ``k_c - |eta1| >= 0.05 |k_c|``.
    """
    F = _blf_integrands()
    t, w = np.polynomial.legendre.leggauss(nodes)
    u = 0.5 * (t + 1.0)
    out = [np.empty(z.size) for _ in range(3)]
    for c0 in range(0, z.size, chunk):
        sl = slice(c0, c0 + chunk)
        vals = F(z[sl, None] * u[None, :], xr[sl, None], k[sl, None])
        for i, v in enumerate(vals):
            out[i][sl] = 0.5 * z[sl] * (np.asarray(v) * w[None, :]).sum(axis=1)
    V, Vx, Vk = out
    g = k**2 / (k**2 - (z + xr) ** 2)
    return V, g - Vx / z, Vk / z + z * g / k


def _tviblf(z, xr, k):
    import casadi as ca

    zs, xs, ks = ca.SX.sym("z"), ca.SX.sym("x"), ca.SX.sym("k")
    out = blf.tviblf_sx(zs, xs, ks, blf.derive_paper(limits=False))
    F = ca.Function("f", [zs, xs, ks], [out["V"], out["rho"], out["omega"]]).map(z.size)
    V, rho, om = F(z[None, :], xr[None, :], k[None, :])
    return np.asarray(V).ravel(), np.asarray(rho).ravel(), np.asarray(om).ravel()


def check_kc_even(printed, ctx: Context) -> Result:
    """The law depends on ``k_c`` only through even combinations: literal ``k_c2 < 0`` law = ``|k_c2|`` law.

    ``V, rho, omega`` by their definitions (quadrature, :func:`blf_by_definition`) at ``-|k|``
    with rate ``-dk`` (the literal bound) and at ``+|k|`` with ``dk``, put into the printed
    (s3_9) (axis-2 gains, ``p_c = 3``, ``q_c = 99/101``, real odd roots); the project's
    :func:`fxtsym.blf.tviblf_sx` at ``+|k|`` is compared with the definition on a subset.
    ``u``'s ``k^2 z1/(k^2 - eta^2)`` is even by inspection.
    """
    from derivations.sec3 import printed_omega

    s = sample_blf(ctx, int(ctx.samples * 1.2))
    ok = (s["k_c"] - np.abs(s["eta1"])) > 0.05 * s["k_c"]  # quadrature exact to rounding
    s = {key: v[ok][:ctx.samples] for key, v in s.items()}
    z, xr, k, dxr, dk = s["z1"], s["x_r"], s["k_c"], s["dx_r"], s["dk_c"]
    V_a, rho_a, om_a = blf_by_definition(z, xr, k)
    V_l, rho_l, om_l = blf_by_definition(z, xr, -k)
    al = _alpha_numeric(printed)
    a_abs = al(z, xr, k, dxr, dk, rho_a, om_a)
    a_lit = al(z, xr, -k, dxr, -dk, rho_l, om_l)
    scale = (np.abs(dxr * rho_a) + np.abs(dk * om_a) + np.abs(z * dk / k) + 22 * np.abs(z)
             + np.abs(a_abs) + 1e-300)
    c = compare(a_lit, a_abs, s, scale=scale)
    cV = compare(V_l, V_a, s, scale=np.abs(V_a) + 1e-300)
    cr = compare(rho_l, rho_a, s)
    co = compare(om_l, -om_a, s, scale=np.abs(om_a) + np.abs(z / k) + 1e-300)
    m = min(z.size, 10000)
    sub = {key: v[:m] for key, v in s.items()}
    Vt, rt, ot = _tviblf(z[:m], xr[:m], k[:m])
    ct = max((compare(Vt, V_a[:m], sub, scale=np.abs(V_a[:m]) + 1e-300), compare(rt, rho_a[:m], sub),
              compare(ot, om_a[:m], sub, scale=np.abs(om_a[:m]) + np.abs(z[:m] / k[:m]))),
             key=lambda x: x.max_rel)
    # the printed omega (s3_7) is not odd in k (its x_r log term is even)
    po = sec2.lambdify([Z, XR, K], printed_omega())
    with np.errstate(all="ignore"):
        pom = compare(po(z, xr, -k), -po(z, xr, k), s, scale=np.abs(po(z, xr, k)) + 1e-300)
        principal = np.power(-k, 2 * 99 / 101 - 2)
    method = (f"(s3_2)-(s3_6) by quadrature at -|k| (rate -dk) vs +|k| (rate dk) in the printed (s3_9); "
              f"{z.size} samples (k_c - |eta1| >= 0.05 k_c); blf.tviblf_sx vs the definition on {m}")
    note = (f"V even (rel {cV.max_rel:.1g}), rho even (rel {cr.max_rel:.1g}), omega odd (rel {co.max_rel:.1g}); "
            f"blf.tviblf_sx at +|k| = definition (rel {ct.max_rel:.1g}); the printed omega (s3_7) is not odd "
            f"(rel {pom.max_rel:.2g}: its x_r log term is even); with principal real powers (-|k|)^(2q_c-2) is NaN "
            f"on {int(np.isnan(principal).mean() * 100)} % of the points")
    worst = max((c, cV, cr, co, ct), key=lambda x: x.max_rel)
    if worst.max_rel <= 1e-8 and worst.finite:
        return Result("conditional", method, c.max_abs, c.max_rel,
                      condition="omega the derived one (odd in k_c, not (s3_7) as printed), dk_c the derivative of "
                                "the literal k_c, k_c^(2q_c-2) read as the real odd root |k_c|^(-4/101); "
                                "checked on the samples", note=note)
    return Result("fail", method, worst.max_abs, worst.max_rel, worst.worst, note=note)


# ---------------------------------------------------------------------------- (fe), (eq10)

A_FE = sp.Symbol("a", positive=True)


def printed_fe():
    """(fe) as printed (``a`` for ``a_i``)."""
    return sp.Piecewise((0, T < 20), (A_FE * (1 - sp.cos(sp.pi * T)), T < 21), (2 * A_FE, T < 30),
                        (A_FE * (1 + sp.cos(sp.pi * T)), T < 31), (0, True))


def check_fe_continuity(printed, ctx: Context) -> Result:
    """(fe) is continuous and ``C^1`` at 20, 21, 30, 31 s (one-sided values of each piece, symbolic)."""
    printed = sp.piecewise_fold(sp.sympify(printed))
    pieces = list(printed.args) if isinstance(printed, sp.Piecewise) else []
    if len(pieces) < 2:
        return Result("unchecked", "symbolic", note="not a Piecewise")
    jumps = {}
    for (e0, c0), (e1, _) in zip(pieces[:-1], pieces[1:]):
        tb = c0.rhs if isinstance(c0, sp.StrictLessThan) else None
        if tb is None:
            return Result("unchecked", "symbolic", note=f"condition {c0} is not t < const")
        for order in (0, 1, 2):
            dl = sp.simplify(sp.diff(e0, T, order).subs(T, tb) - sp.diff(e1, T, order).subs(T, tb))
            jumps[(float(tb), order)] = dl
    c0_ok = all(v == 0 for (tb, o), v in jumps.items() if o == 0)
    c1_ok = all(v == 0 for (tb, o), v in jumps.items() if o == 1)
    j2 = {tb: v for (tb, o), v in jumps.items() if o == 2 and v != 0}
    note = ("f'' jumps by " + ", ".join(f"{sp.sstr(v)} at {tb:g} s" for tb, v in j2.items())
            + " (f_e is C^1, not C^2: x_r is C^3); the text says the force is 'applied at 20s and removed at 31s' "
              "(consistent) but later 'applied and removed (at 20s and 30s)' (30 s is where the ramp-down starts); "
              "f_e_i indexes Cartesian axes (eq10), though the text says 'applied to each link'")
    bad = {f"t={tb:g}, d^{o}": sp.sstr(v) for (tb, o), v in jumps.items() if o < 2 and v != 0}
    if c0_ok and c1_ok:
        return Result("pass", "symbolic one-sided values of f and f' at the breakpoints", 0.0, 0.0, note=note)
    return Result("fail", "symbolic one-sided values of f and f' at the breakpoints", None, None, bad, note=note)


def check_eq10_coincide(printed, ctx: Context) -> Result:
    """"x_d and x_r coincide when f_e = 0": exact for t <= 20 s, only asymptotic after the force (t >= 31 s).

    ``x_r`` by integrating the printed (eq10) (SciPy) and by the closed form; the envelope
    ``|e| <= E exp(-k_b/(2k_m) (t - 31))`` of the free damped oscillation after 31 s is checked too.
    """
    t = _t_grid(ctx)
    out = {}
    worst_before, env_ok = 0.0, True
    for axis, a in enumerate((1.0, 2.0)):
        num = sec2.integrate_eq10(printed, a, t, axis=axis)
        xd, _, _ = sec2.xd_paper(t)
        e, de = sec2.admittance_error(t, a)
        en = num[0] - xd[axis]
        before = t <= 20
        worst_before = max(worst_before, float(np.abs(en[before]).max()), float(np.abs(e[before]).max()))
        z, wd = 0.5, math.sqrt(100 / 20 - 0.25)
        e31, de31 = (float(v[0]) for v in sec2.admittance_error(np.array([31.0]), a))
        E = math.hypot(e31, (de31 + z * e31) / wd)
        after = t >= 31
        env_ok &= bool(np.all(np.abs(en[after]) <= E * np.exp(-z * (t[after] - 31)) * (1 + 1e-6) + 1e-12))
        out[axis + 1] = {tt: float(abs(sec2.admittance_error(np.array([tt]), a)[0][0])) for tt in (31, 35, 40, 60)}
    method = f"SciPy DOP853 of the printed (eq10) + closed form; {t.size} times x 2 axes"
    note = ("|x_r - x_d| after the force: " + "; ".join(
        f"axis {ax}: " + ", ".join(f"{v:.2g} m at {tt} s" for tt, v in d.items()) for ax, d in out.items()))
    if worst_before > 1e-9 or not env_ok:
        return Result("fail", method, worst_before, None, note=note + f"; max |x_r - x_d| on [0, 20] = {worst_before:.2g}")
    return Result("conditional", method, worst_before, None,
                  condition="exactly (x_r = x_d) for t <= 20 s (zero initial error, f_e = 0); for t >= 31 s only "
                            "asymptotically, |x_r - x_d| <= E exp(-(t - 31)/2) (checked on the grid)",
                  note=note + f"; max |x_r - x_d| on [0, 20] s = {worst_before:.2g} m (numerical)")


def check_singular(printed, ctx: Context) -> Result:
    """Section II's assumption "J non-singular" on Section IV's data: ``det J = l1 l2 sin q2``.

    Singular iff ``|x| in {0, l1 + l2}`` (``l1 = l2``). Checked along ``x_d``, ``x_r`` (closed form of (eq10))
    and at ``x(0)`` (printed and FK).
    """
    det = sp.simplify(sp.Matrix(printed).det())
    l1, l2 = 0.3, 0.3

    def abs_det(x):
        r2 = (x**2).sum(axis=0)
        c2 = np.clip((r2 - l1**2 - l2**2) / (2 * l1 * l2), -1, 1)
        return l1 * l2 * np.sqrt(1 - c2**2)

    t = _t_grid(ctx)
    xd, _, _ = sec2.xd_paper(t)
    xr = np.stack([xd[i] + sec2.admittance_error(t, a)[0] for i, a in enumerate((1.0, 2.0))])
    d_xd, d_xr = abs_det(xd).min(), abs_det(xr).min()
    d_x0p = float(abs_det(np.array(X0_PRINTED)[:, None])[0])
    d_x0 = float(abs_det(_fk_num(*Q0_PRINTED)[:, None])[0])
    method = f"det J = {det} (symbolic); |det J| along x_d, x_r on {t.size} times"
    note = (f"min |det J|: along x_d {d_xd:.4g}, along x_r {d_xr:.4g}, at FK(q0) {d_x0:.4g}, at printed x(0) = 0: "
            f"{d_x0p:.2g}; the origin (singular) lies inside the constraint box |x_i| <= |k_c_i|, so the BLF does "
            "not keep the arm away from the singularity, and lambda_max(M_x) is unbounded there")
    if det != sp.simplify(LS[0] * LS[1] * sp.sin(Q[1])):
        return Result("fail", method, note="det J is not l1 l2 sin q2: " + note)
    if d_xd > 0 and d_xr > 0 and d_x0 > 0:
        return Result("conditional", method, condition="0 < |x| < l1 + l2 (away from the origin and the workspace "
                      "boundary): holds along x_d, x_r and at FK(q0); violated at the printed x(0) = [0, 0]",
                      note=note)
    return Result("fail", method, note=note)


# ---------------------------------------------------------------------------- Tables

THETA_PRINTED = {"theta_1": (10, 0.01), "theta_2": (20, 0.01)}


def check_theta(printed, ctx: Context) -> Result:
    """Table I's ``theta_1 = [10, 0.01]``, ``theta_2 = [20, 0.01]``: pairs for scalar gains of (s3_9)."""
    return Result("unchecked", "ambiguous notation",
                  note="(s3_9) has scalar theta_1, theta_2 (no axis index), Table I prints pairs. Readings: "
                       "(a) 'pairs_per_axis' (default): the pair after theta_i is (theta_1, theta_2) of axis i, "
                       "theta_1 = (10, 20), theta_2 = (0.01, 0.01); (b) 'per_axis': theta_1 = (10, 0.01), "
                       "theta_2 = (20, 0.01). Both are positive, so Theorem 1's conditions hold either way")


TABLE2 = {"IBLF": (3.74e-2, 4.68e-2), "TVIBLF": (3.73e-2, 4.69e-2), "FxTTVIBLF": (3.2e-3, 8.63e-4),
          "IBLF+NN": (2.56e-2, None), "TVIBLF+NN": (2.56e-2, 2.74e-2), "FxTTVIBLF+NN": (6.10e-4, 7.71e-4)}
TABLE2_TYPO_READINGS = (2.73e-2, 2.59e-2)


def check_table2_typo(printed, ctx: Context) -> Result:
    """Table II's entry ``2.73.59 x 10^-2`` (IBLF+NN, joint 2)."""
    return Result("unchecked", "typo", note="'2.73.59' is not a number; plausible readings 2.73e-2 (next to "
                  "TVIBLF+NN's 2.74e-2) or 2.59e-2; the text's comparisons hold for both (table2.text). "
                  "Also: the \\label{table1} sits on this (second) table, whose caption is the RMSE table; "
                  "the parameter table has no label")


def check_table2_text(printed, ctx: Context) -> Result:
    """The text's reading of Table II: IBLF ~ TVIBLF; NNs reduce the error; the fixed-time terms reduce it most."""
    res = []
    for reading in TABLE2_TYPO_READINGS:
        t = {k: list(v) for k, v in printed.items()}
        t["IBLF+NN"][1] = reading
        similar = all(abs(t["IBLF"][j] - t["TVIBLF"][j]) / t["IBLF"][j] < 0.05
                      and abs(t["IBLF+NN"][j] - t["TVIBLF+NN"][j]) / t["TVIBLF+NN"][j] < 0.1 for j in range(2))
        nn = all(t[c + "+NN"][j] < t[c][j] for c in ("IBLF", "TVIBLF", "FxTTVIBLF") for j in range(2))
        fxt = all(t["FxTTVIBLF" + s][j] < min(t["IBLF" + s][j], t["TVIBLF" + s][j]) for s in ("", "+NN")
                  for j in range(2))
        res.append((similar, nn, fxt))
    ok = all(all(r) for r in res)
    return Result("pass" if ok else "fail", "comparison of the printed RMSE values (both readings of the typo)",
                  note=f"(IBLF ~ TVIBLF, NN smaller, FxT smallest) = {res[0]} / {res[1]} for the two readings; "
                       "rows are labelled 'Joint' but the tracked variables are Cartesian axes x_1, x_2")


def check_table1_conditions(printed, ctx: Context) -> Result:
    """Table I against the conditions the design needs (Lemma 1, 3, 5, 6, (s3_36), (eq10))."""
    g = printed
    q = Fraction(g["q_c"]).limit_denominator(1001)
    checks = {
        "p_c > 1": g["p_c"] > 1,
        "0 < q_c < 1": 0 < g["q_c"] < 1,
        "q_c ratio of odd integers (Lemmas 3, 6)": q.numerator % 2 == 1 and q.denominator % 2 == 1,
        "2p_c - 1 odd integer (Lemma 5 in (s3_26))": float(2 * g["p_c"] - 1).is_integer() and int(2 * g["p_c"] - 1) % 2 == 1,
        "2q_c - 1 = odd/odd (real sign-preserving z^(2q_c-1))": (2 * q - 1).numerator % 2 == 1,
        "1/2 < q_c < 1 (Lemma 6 with v = q_c)": 0.5 < g["q_c"] < 1,
        "k_1 - I/2 > 0 (s3_36)": all(k - 0.5 > 0 for k in g["k1"]),
        "k_2, k_3, kappa_1, k_4, k_5 > 0": all(x > 0 for x in (*g["k2"], *g["k3"], *g["kappa1"], g["k4"], g["k5"])),
        "theta > 0 (both readings)": all(x > 0 for pair in g["theta"] for x in pair),
        "k_m, k_b, k_k > 0 (stable admittance)": all(x > 0 for x in (g["km"], g["kb"], g["kk"])),
    }
    bad = [k for k, v in checks.items() if not v]
    return Result("pass" if not bad else "fail", "exact checks of the printed values",
                  counterexample={"violated": bad} if bad else None,
                  note=f"q_c = {q}, 2q_c - 1 = {2 * q - 1}; " + "; ".join(f"{k}: {v}" for k, v in checks.items()))


def check_table1_nn(printed, ctx: Context) -> Result:
    """Table I "NNs": ``Z`` has ``4n = 8`` entries as (s3_21)'s ``Z_i``, and ``l = 8`` centres."""
    zs, l_, c = printed["Z"], printed["l"], printed["C"]
    ok = len(zs) == 4 * 2 and len(c) == l_ and len(set(zs)) == len(zs)
    return Result("pass" if ok else "fail", "count", note=f"dim Z = {len(zs)}, l = {l_}, |C| = {len(c)}; each "
                  "centre is c_j * (1, ..., 1) in R^8 (one scalar per node), width B = 40 for all nodes")


# ============================================================================ claims

TEX = {
    "tau": r"\tau _1&=m_2l_{2}^{2}\left( \ddot{q}_1+\ddot{q}_2 \right) +m_2l_1l_2c_2\left( 2\ddot{q}_1+\ddot{q}_2 \right) +\left( m_1+m_2 \right) l_{1}^{2}\ddot{q}_1-\\ &m_2l_1l_2s_2\dot{q}_{2}^{2}-2m_2l_1l_2s_2\dot{q}_1\dot{q}_2+m_2l_2gc_{12}+\left( m_1+m_2 \right) l_1gc_1\\ \tau _2&=m_2l_1l_2c_2\ddot{q}_1+m_2l_1l_2s_2\dot{q}_{1}^{2}+m_2l_2gc_{12}+m_2l_{2}^{2}\left( \ddot{q}_1+\ddot{q}_2 \right)",
    "M": r"M\left( q \right) =\left[ \begin{matrix} m_2l_{2}^{2}+2m_2l_1l_2c_2+\left( m_1+m_2 \right) l_{1}^{2}& m_2l_{2}^{2}+m_2l_1l_2c_2\\ m_2l_{2}^{2}+m_2l_1l_2c_2& m_2l_{2}^{2}\\ \end{matrix} \right]",
    "C": r"C\left( q,\dot{q} \right) =\left[ \begin{matrix} -2m_2l_1l_2s_2\dot{q}_2& -m_2l_1l_2s_2\\ m_2l_1l_2s_2\dot{q}_1& 0\\ \end{matrix} \right]",
    "G": r"G\left( q \right) =\left[ \begin{array}{c} m_2l_2gc_{12}+\left( m_1+m_2 \right) l_1gc_1\\ m_2l_2gc_{12}\\ \end{array} \right]",
    "F": r"F\left( q,\dot{q} \right) =\left[ \begin{array}{c} 4c_1s_2 + 6c_{1}^{2}-2\\ -4c_1s_2-6c_{1}^{2}+2\\ \end{array} \right]",
    "J": r"J\left( q \right) =\left[ \begin{matrix} -l_1s_1-l_2s_{12}& -l_2s_{12}\\ l_1c_1+l_2c_{12}& l_2c_{12}\\ \end{matrix} \right]",
    "prop1": sec2.TEX["prop1"],
    "prop2": sec2.TEX["prop2"],
    "q0": r"$q\left(0\right)=\left[0.5236,2.0944\right]^T$",
    "x0": r"$x\left(0\right)=\left[0,0\right]^T$",
    "kc": r"k_{c_1}&=0.48+0.1\cos \left( 0.2t-\frac{\pi}{3} \right) \\ k_{c_2}&=-0.48+0.1\sin \left( 0.2t \right)",
    "kc.text": r"to satisfy $\left|x_i\right|\le k_{c_i}\left(t\right)$",
    "xd": r"x_{d_1}\left( t \right) &= 0.18\cos \left( 0.5t \right) \\ x_{d_2}\left( t \right) &=0.18\sin \left( 0.5t \right)",
    "fe": r"f_{e_i}\left( t \right) =\left\{ \begin{array}{l} 0\ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ t<20\ or\ t\ge 31\\ a_i\left( 1-\cos \pi t \right) \ \ \ \ \ \ 20\le t<21\\ 2a_i\ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ 21\le t<30\\ a_i\left( 1+\cos \pi t \right) \ \ \ \ \ \ 30\le t<31 \end{array} \right.",
    "coincide": r"The $x_d$ and $x_r$ coincide when $f_e=0$.",
    "singular": r"we assume the Jacobian is known and non-singular in this paper.",
    "s3_9": r"-\theta _1\frac{z_{1_i}^{2p_c-1}k_{c_i}^{2p_c-2}}{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) ^{p_c+1}}",
    "theta": r"$\theta_1=\left[10,0.01\right]$, $\theta_2=\left[20,0.01\right]$",
    "table2.typo": r"$2.73.59\times 10^{-2}$",
    "table2.text": r"It is clear that the tracking performance of IBLF and TVIBLF is similar. The tracking error is smaller when we apply NNs and integrate fixed-time techniques into the control design.",
    "conditions": r"${p_c}=3$, ${q_c}=\frac{99}{101}$",
    "conditions2": r"$k_1=diag\left[5,22\right]$, $k_2=diag\left[100,2000\right]$",
    "nn": r"$l=8$, $Z=\left[q_1,q_2,\dot{q}_1,\dot{q}_2,\alpha_1,\alpha_2,\dot{\alpha_1},\dot{\alpha_2}\right]^T$",
    "nn2": r"$C=\left[-25,-15,-5,-1,1,5,15,25\right]$, $B=40$",
}

TABLE1_GAINS = {"p_c": 3.0, "q_c": 99 / 101, "theta": ((10, 0.01), (20, 0.01)), "kappa1": (5, 22), "k1": (5, 22),
                "k2": (100, 2000), "k3": (200, 3000), "k4": 0.001, "k5": 0.001, "km": 20, "kb": 20, "kk": 100}
TABLE1_NN = {"l": 8, "Z": ("q1", "q2", "dq1", "dq2", "alpha1", "alpha2", "dalpha1", "dalpha2"),
             "C": (-25, -15, -5, -1, 1, 5, 15, 25), "B": 40}


def claims() -> list:
    """Claims of Section IV and Tables I-II."""
    P = _printed()
    return [
        Claim("sec4.tau", "IV", TEX["tau"], P["tau"], check_tau, "printed joint torques = Euler-Lagrange"),
        Claim("sec4.M", "IV", TEX["M"], P["M"], check_M, "M = coefficient of qdd in tau"),
        Claim("sec4.C", "IV", TEX["C"], P["C"], check_C, "C qdot = velocity terms of tau"),
        Claim("sec4.G", "IV", TEX["G"], P["G"], check_G, "G = tau at rest = dP/dq"),
        Claim("sec4.F", "IV", TEX["F"], P["F"], check_F, "disturbance (transcription)"),
        Claim("sec4.J", "IV", TEX["J"], P["J"], check_J, "J = d fk/dq"),
        Claim("sec4.prop1", "IV", TEX["prop1"] + SEP + TEX["M"], P["M"], check_prop1, "Property 1 for the printed model"),
        Claim("sec4.prop2", "IV", TEX["prop2"] + SEP + TEX["C"], P["C"], check_prop2, "Property 2 with the printed C"),
        Claim("sec4.singular", "II-A / IV", TEX["singular"] + SEP + TEX["J"], P["J"], check_singular,
              "J non-singular on Section IV's data"),
        Claim("table1.q0", "Table I", TEX["q0"], Q0_PRINTED, check_q0, "q(0) = (pi/6, 2pi/3) rounded"),
        Claim("table1.x0", "Table I", TEX["q0"] + SEP + TEX["x0"], X0_PRINTED, check_x0, "x(0) = FK(q(0))"),
        Claim("table1.theta", "Table I", TEX["theta"], THETA_PRINTED, check_theta, "theta gains as pairs"),
        Claim("table1.conditions", "Table I", TEX["conditions"] + SEP + TEX["conditions2"], TABLE1_GAINS,
              check_table1_conditions, "gains satisfy the design's conditions"),
        Claim("table1.nn", "Table I", TEX["nn"] + SEP + TEX["nn2"], TABLE1_NN, check_table1_nn, "NN dimensions"),
        Claim("kc.feasible", "IV", TEX["kc"] + SEP + TEX["kc.text"], printed_kc(), check_kc_feasible,
              "the constraint set |x_i| <= k_c_i(t) is non-empty"),
        Claim("xd.inside", "IV", TEX["kc"] + SEP + TEX["xd"], printed_kc(), check_xd_inside,
              "x(0), x_d, x_r strictly inside the bounds"),
        Claim("kc.even", "III / IV", TEX["kc"] + SEP + TEX["s3_9"], printed_alpha(), check_kc_even,
              "the law depends on k_c only through even combinations"),
        Claim("fe.continuity", "IV", TEX["fe"], printed_fe(), check_fe_continuity, "(fe) continuous and C^1"),
        Claim("eq10.coincide", "IV", TEX["coincide"], sec2.printed_eq10(), check_eq10_coincide,
              "x_r = x_d when f_e = 0"),
        Claim("table2.typo", "Table II", TEX["table2.typo"], "2.73.59e-2", check_table2_typo, "unreadable entry"),
        Claim("table2.text", "IV-B / Table II", TEX["table2.text"], TABLE2, check_table2_text,
              "the text's comparisons agree with Table II"),
    ]
