"""Claims of the second backstepping step: V2 of (s3_12), the model-based law (s3_14), V2dot (s3_13) and
its value under the law (s3_15, first line).

These involve the robot: the two-link model of :mod:`fxtsym.models.plant` (Christoffel ``C``,
Cartesian terms of (eq4)), with time derivatives by CasADi AD; the arm's CasADi functions and
samplers defined here are shared with :mod:`.backstepping_v2_bound`.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from fxtsym import blf, claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _axis_samples, _blf_axes, _equal_result, _ev, _exponents, _identity, _loguni, _signed, sig
from fxtsym_fxttviblf.claims._symbols import CA, CZ, DEN, FE, FX, GX, K, K1, K2, K3, MDA, MZD, P, Q, U, Z, Z2


@lru_cache(maxsize=1)
def _plant_functions() -> dict:
    """CasADi functions of Section IV's arm (Christoffel C): Cartesian terms of (eq4) and the true V2dot.

    ``V2dot`` is d/dt (1/2 z2^T M_x(q) z2) by AD (``jtimes``) along the joint-space dynamics (eq1) with
    ``tau = J^T (u + f_e)`` -- independent of (eq3)/(eq4), so it also checks the Cartesian transform.
    """
    import casadi as ca

    from fxtsym.models import plant

    m = plant.export_plant_model(plant.paper_arm())
    cart = m.cartesian()
    q, dq = m.q, m.dq
    z2, da, u, fe = (ca.SX.sym(n, 2) for n in ("z2", "dalpha", "u", "f_e"))
    Mx, Cx, Gx, Fx = cart["Mx"], cart["Cx"], cart["Gx"], cart["Fx"]
    alpha = m.J @ dq - z2                                          # (s3_1), (eq2)
    ddq = ca.solve(m.M, m.J.T @ (u + fe) - m.C @ dq - m.G - m.F)    # (eq1)
    dz2 = m.J @ ddq + m.Jdot @ dq - da
    V2 = 0.5 * ca.dot(z2, Mx @ z2)                                 # (s3_12)
    V2dot = ca.jtimes(V2, ca.vertcat(q, z2), ca.vertcat(dq, dz2))
    dMx = ca.jtimes(Mx, q, dq)
    # Section IV's C as printed, for the Property 2 note
    pr = plant.paper_two_link_printed()
    sym = plant.planar_arm_sympy(2)
    arm = m.arm
    sub = {sym["g"]: arm.gravity}
    sub.update({sym["q"][i]: q[i] for i in range(2)})
    sub.update({sym["dq"][i]: dq[i] for i in range(2)})
    sub.update({sym["m"][i]: arm.masses[i] for i in range(2)})
    sub.update({sym["l"][i]: arm.lengths[i] for i in range(2)})
    Cp = ca.vertcat(*[ca.horzcat(*[blf.sympy_to_casadi(pr["C"][i, j], sub) for j in range(2)]) for i in range(2)])
    Ji = ca.inv(m.J)
    Cxp = Ji.T @ (Cp - m.M @ Ji @ m.Jdot) @ Ji
    f = {
        "terms": ca.Function("terms", [q, dq, z2, da], [Gx, Fx, Mx @ da, Cx @ alpha, ca.reshape(Mx, 4, 1),
                                                         ca.reshape(m.M, 4, 1)]),
        "vdot": ca.Function("vdot", [q, dq, z2, da, u, fe], [V2dot, Mx @ dz2, Cx @ z2]),
        "skew": ca.Function("skew", [q, dq, z2], [ca.dot(z2, (dMx - 2 * Cx) @ z2), ca.dot(z2, (dMx - 2 * Cxp) @ z2),
                                                  ca.dot(z2, dMx @ z2)]),
        "mx_at": ca.Function("mx_at", [q], [ca.reshape(ca.substitute(Mx, dq, ca.DM.zeros(2)), 4, 1), m.fk]),
    }
    return f


def _call(fn, *args) -> list:
    """Evaluate a CasADi function column-wise over samples (``map``)."""
    n = args[0].shape[1]
    return [np.asarray(o, float) for o in fn.map(n)(*args)]


def _joint_samples(ctx: Context, n: int) -> dict:
    """q with |sin q2| log-uniform down to 1e-3 (towards the singular J, where M_x blows up), dq, z2, ..."""
    rng = ctx.rng
    d = _loguni(rng, -3, np.log10(np.pi / 2), n)
    q2 = rng.choice([-1.0, 1.0], n) * np.where(rng.random(n) < 0.5, d, np.pi - d)
    return {"q": np.vstack([rng.uniform(-np.pi, np.pi, n), q2]), "dq": _signed(rng, -1, 1, (2, n)),
            "z2": _signed(rng, -3, 1, (2, n)), "dalpha": _signed(rng, -2, 2, (2, n)),
            "u": _signed(rng, -2, 2, (2, n)), "f_e": _signed(rng, -2, 2, (2, n))}


def _axis_dict(b: dict, i: int, extra: dict) -> dict:
    """Axis ``i`` of per-axis arrays as a flat sample dict."""
    out = {k: b[k][i] for k in ("z1", "x_r", "k_c")}
    out.update({k: (v[i] if np.ndim(v) == 2 else v) for k, v in extra.items()})
    return out


def _plant_v2dot_check(printed_terms, ctx: Context, *, closed_loop: bool, method: str, note="") -> Result:
    """Sum over the two axes of a per-axis summand vs the true V2dot of the arm."""
    f = _plant_functions()
    n = ctx.samples
    j = _joint_samples(ctx, n)
    b = _blf_axes(ctx, n, 2)
    rng = ctx.rng
    gains = {"k1": _loguni(rng, -2, 2, (2, n)), "k2": _loguni(rng, -2, 3, (2, n)), "k3": _loguni(rng, -2, 3, (2, n))}
    p, q = _exponents(rng, n)
    Gx, Fx, MDA_, CA_, _, _ = _call(f["terms"], j["q"], j["dq"], j["z2"], j["dalpha"])
    axes = [_axis_dict(b, i, dict(gains, z2=j["z2"], f_e=j["f_e"], Gx=Gx, Fx=Fx, Mx_dalpha=MDA_, Cx_alpha=CA_,
                                  p=p, q=q)) for i in range(2)]
    u = np.vstack([_ev(printed_s3_14(), a) for a in axes]) if closed_loop else j["u"]
    V2dot, MZD_, CZ_ = _call(f["vdot"], j["q"], j["dq"], j["z2"], j["dalpha"], u, j["f_e"])
    for i, a in enumerate(axes):
        a.update(u=u[i], Mx_dz2=MZD_[i], Cx_z2=CZ_[i])
    a_val = sum(_ev(printed_terms, a) for a in axes)
    ref = V2dot.reshape(-1)
    scale = sum(np.abs(j["z2"][i]) * (np.abs(u[i]) + np.abs(j["f_e"][i]) + np.abs(Gx[i]) + np.abs(Fx[i])
                                      + np.abs(MDA_[i]) + np.abs(CA_[i]) + np.abs(MZD_[i]) + np.abs(CZ_[i]))
                for i in range(2))
    s = {"q1": j["q"][0], "q2": j["q"][1], "dq1": j["dq"][0], "dq2": j["dq"][1], "z2_1": j["z2"][0],
         "z2_2": j["z2"][1]}
    return _equal_result(a_val, ref, s, method=f"{method}; {n} samples of the Section IV arm", scale=scale,
                         note=note)


def _half_q_note() -> str:
    """For q_c < 1/2 the fixed-time terms z^{2q_c-1} are unbounded at 0 (the paper only asks 0 < q_c < 1)."""
    z = np.array([1e-3, 1e-6, 1e-9])
    val = np.abs(z) ** (2 * 0.3 - 1)
    return ("for q_c < 1/2 the term z2^{2q_c-1} of (s3_14)/(s3_32) (and z1^{2q_c-1} of (s3_9)) is unbounded at 0: "
            f"q_c = 0.3 gives |z|^(-0.4) = {val[0]:.3g}, {val[1]:.3g}, {val[2]:.3g} at |z| = 1e-3, 1e-6, 1e-9 "
            "(the paper only requires 0 < q_c < 1; Lemma 6, used for (s3_22), requires q_c > 1/2)")


def printed_s3_14():
    """(s3_14), the i-th component of u (diagonal gains).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return (GX + FX + MDA + CA - FE - K**2 * Z / DEN - K1 * Z2
            - K2 * sig(Z2, 2 * P - 1) / 2**P - K3 * sig(Z2, 2 * Q - 1) / 2**Q)


@claim("s3_14", section="III", summary="u: in (s3_13) it gives the first line of (s3_15)",
       printed=printed_s3_14,
       latex=r"u=& G_x+F_x+M_x\dot{\alpha}+C_x\alpha -f_e -\frac{k_{c}^{2}z_1}{k_{c}^{2}-\eta _{1}^{2}}\\ &-k_1z_2-\frac{1}{2^{p_c}}k_2{z_2}^{2p_c-1}-\frac{1}{2^{q_c}}k_3{z_2}^{2q_c-1}")
def check_s3_14(printed, ctx: Context) -> Result:
    """(s3_14) substituted into (s3_13) must give the first line of (s3_15) (symbolic).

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
    return _identity(printed_s3_13().subs(U, printed), printed_s3_15_line1(), ctx, note=_half_q_note(),
                     method="(s3_14) into (s3_13) gives the first line of (s3_15)",
                     sampler=lambda c, n: dict(_axis_samples(c, n), **{k: _signed(c.rng, -2, 2, n) for k in
                                                                      ("Gx", "Fx", "Mx_dalpha", "Cx_alpha", "f_e")},
                                               **{k: _loguni(c.rng, -2, 2, n) for k in ("k1", "k2", "k3")}))


def printed_s3_13_skew():
    """(s3_13) middle form z2^T(M_x z2dot + C_x z2), the i-th summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return Z2 * (MZD + CZ)


@claim("s3_13.skew", section="III", summary="V2dot = z2^T(M_x z2dot + C_x z2) (Property 2)",
       printed=printed_s3_13_skew,
       latex=r"\dot{V}_2&=z_{2}^{T}M_x\dot{z}_2+\frac{1}{2}z_{2}^{T}\dot{M}_xz_2=z_{2}^{T}\left( M_x\dot{z}_2+C_xz_2 \right)")
def check_s3_13_skew(printed, ctx: Context) -> Result:
    """(s3_13) middle form against the AD derivative of V2 (needs Property 2, Christoffel C).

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
    f = _plant_functions()
    j = _joint_samples(ctx, min(ctx.samples, 5000))
    sk, skp, ref = (o.reshape(-1) for o in _call(f["skew"], j["q"], j["dq"], j["z2"]))
    rel = np.abs(sk) / np.maximum(np.abs(ref), 1e-300)
    relp = np.abs(skp) / np.maximum(np.abs(ref), 1e-300)
    note = (f"Property 2 with the Christoffel C: max |z2^T(dMx/dt - 2Cx)z2| / |z2^T dMx/dt z2| = {rel.max():.2g}; "
            f"with Section IV's printed C it is {relp.max():.3g} (median {np.median(relp):.3g}): "
            "Property 2, hence this step, fails for the printed C")
    return _plant_v2dot_check(printed, ctx, closed_loop=False, note=note,
                              method="z2^T(M_x z2dot + C_x z2) vs d/dt(1/2 z2^T M_x z2) by AD along (eq1)")


def printed_s3_13():
    """(s3_13) final form z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha), the i-th summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return Z2 * (U + FE - GX - FX - MDA - CA)


@claim("s3_13", section="III", summary="V2dot = z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha)",
       printed=printed_s3_13,
       latex=r"&=z_{2}^{T}\left( u+f_e-G_x-F_x-M_x\dot{\alpha}-C_x\alpha \right)")
def check_s3_13(printed, ctx: Context) -> Result:
    """(s3_13) final form against the AD derivative of V2 along the joint-space dynamics (eq1).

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
    return _plant_v2dot_check(printed, ctx, closed_loop=False,
                              method="z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha) vs d/dt(1/2 z2^T M_x z2) "
                                     "by AD along (eq1) with tau = J^T(u + f_e), arbitrary u")


def printed_s3_15_line1():
    """(s3_15) first line, the i-th summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return Z2 * (-K**2 * Z / DEN - K1 * Z2 - K2 * sig(Z2, 2 * P - 1) / 2**P - K3 * sig(Z2, 2 * Q - 1) / 2**Q)


@claim("s3_15.line1", section="III", summary="V2dot under (s3_14)",
       printed=printed_s3_15_line1,
       latex=r"\dot{V}_2&=z_{2}^{T}\left( -\frac{k_{c}^{2}z_1}{k_{c}^{2}-\eta _{1}^{2}}-k_1z_2-\frac{1}{2^{p_c}}k_2{z_2}^{2p_c-1}-\frac{1}{2^{q_c}}k_3{z_2}^{2q_c-1} \right)")
def check_s3_15_line1(printed, ctx: Context) -> Result:
    """(s3_15) first line against the arm's V2dot under the controller (s3_14).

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
    return _plant_v2dot_check(printed, ctx, closed_loop=True,
                              method="true V2dot of the arm under u of (s3_14) vs first line of (s3_15)")


# ----------------------------------------------------------------------------- certificates
# The Cartesian identities in SymPy on the two-link arm of :func:`fxtsym.models.plant.planar_arm_sympy` (masses,
# lengths, gravity symbolic; Christoffel C; G and F arbitrary vectors): the residual's numerator, over the
# common denominator (a power of det J = l1 l2 sin q2, nonzero off the singular configurations), expands to
# 0 after expand_trig and cos/sin -> c/s and is reduced modulo c^2 + s^2 - 1.

import sympy as sp  # noqa: E402

from fxtsym.certify import Domain, Problem  # noqa: E402
from fxtsym import certificate  # noqa: E402


@lru_cache(maxsize=1)
def _arm_sympy() -> dict:
    """SymPy two-link arm: q, dq, M, C, J, Jdot, J^-1, M_x, dM_x/dt, C_x and generic vectors."""
    from fxtsym.models import plant

    d = plant.planar_arm_sympy(2)
    q, dq, M, C, J = d["q"], d["dq"], d["M"], d["C"], d["J"]
    Jd = sum((J.diff(q[j]) * dq[j] for j in range(2)), sp.zeros(2, 2))
    Ji = J.inv()
    Mx = Ji.T * M * Ji
    vec = {n: sp.Matrix(sp.symbols(f"{n}_1:3", real=True)) for n in ("z2", "z2dot", "dalpha", "u", "f_e", "G", "F")}
    return {"q": q, "dq": dq, "M": M, "C": C, "J": J, "Jd": Jd, "Ji": Ji, "Mx": Mx,
            "dMx": sum((Mx.diff(q[j]) * dq[j] for j in range(2)), sp.zeros(2, 2)),
            "Cx": Ji.T * (C - M * Ji * Jd) * Ji, **vec}


@lru_cache(maxsize=16)
def _trig_zero(expr) -> bool:
    """Whether ``expr`` (rational in sin/cos of the joint angles) is 0 wherever its denominator is not."""
    a = _arm_sympy()
    num, _ = sp.fraction(sp.together(expr))
    cs, ideal = {}, []
    for i in range(2):
        c, s = sp.symbols(f"c_{i} s_{i}", real=True)
        cs[sp.cos(a["q"][i])], cs[sp.sin(a["q"][i])] = c, s
        ideal.append(c**2 + s**2 - 1)
    n = sp.expand(sp.expand_trig(num).xreplace(cs))
    if n == 0:
        return True
    if n.has(*a["q"]):
        return False
    _, rem = sp.reduced(n, ideal, *sorted(n.free_symbols, key=str))
    return rem == 0


def _arm_problem(name, residual):
    """The identity ``residual = 0`` on the arm: symbolic (residual 0 kept) or, if not 0, branch and bound on
    a box of states off the singular configurations (a refutation point)."""
    a = _arm_sympy()
    text = ("two-link arm, masses, lengths, gravity symbolic, Christoffel C, G and F arbitrary; every state with "
            "sin q2 != 0 (J invertible)")
    # a point where the residual is clearly not 0 disproves it: skip the (slow) symbolic attempt
    probe = {v: sp.Rational(3 + i, 7 + 2 * i) + (1 if v == a["q"][1] else 0)
             for i, v in enumerate(sorted(residual.free_symbols, key=str))}
    nonzero = abs(complex(sp.N(residual.xreplace(probe), 30))) > 1e-6
    if not nonzero and _trig_zero(residual):
        return Problem(name, Domain(text + ": numerator 0 modulo cos^2 + sin^2 = 1 (SymPy)",
                                    ((sp.Symbol("c0", real=True), 0.0, 0.0),)), sp.Integer(0), "eq", 1e-9)
    paper = {"m1": 1.5, "m2": 1.0, "l1": 0.3, "l2": 0.3, "g": 9.81}  # Section IV's arm
    fixed = {v: sp.nsimplify(paper[str(v)]) for v in residual.free_symbols if str(v) in paper}
    coords = []
    for v in sorted(residual.free_symbols - set(fixed), key=str):
        lo, hi = (0.2, 2.9) if v == a["q"][1] else (-3.1, 3.1) if v == a["q"][0] else (-1.0, 1.0)
        coords.append((v, lo, hi))
    return Problem(name, Domain(text + "; Section IV's arm, q2 in [0.2, 2.9], q1 in [-3.1, 3.1], the other "
                                "variables in [-1, 1]", tuple(coords), fixed=fixed), residual, "eq", 1e-9)


def _per_axis(expr, values: dict, i: int):
    """The i-th summand: symbol -> i-th component."""
    return sp.sympify(expr).xreplace({s: v[i] for s, v in values.items()})


@certificate("s3_13.skew")
def certify_s3_13_skew(printed):
    """(s3_13) middle form: ``sum_i z2_i ((M_x z2dot)_i + (C_x z2)_i) = z2^T M_x z2dot + 1/2 z2^T dM_x/dt z2`` for
    every ``z2, z2dot`` and state (Property 2, symbolic).

    Parameters
    ----------
    printed : object
        The printed summand, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    a = _arm_sympy()
    z2, zd = a["z2"], a["z2dot"]
    vals = {Z2: z2, MZD: a["Mx"] * zd, CZ: a["Cx"] * z2}
    lhs = sum(_per_axis(printed, vals, i) for i in range(2))
    v2dot = (z2.T * a["Mx"] * zd)[0] + (z2.T * a["dMx"] * z2)[0] / 2
    return _arm_problem("z2^T(M_x z2dot + C_x z2) = d/dt(1/2 z2^T M_x z2)", lhs - v2dot)


def _s3_13_residual(printed):
    """``sum_i printed_i - V2dot`` along (eq1) with ``tau = J^T (u + f_e)``, ``u`` arbitrary."""
    a = _arm_sympy()
    z2, J, M, C = a["z2"], a["J"], a["M"], a["C"]
    u, fe, G, F, da = a["u"], a["f_e"], a["G"], a["F"], a["dalpha"]
    alpha = J * a["dq"] - z2                                            # (s3_1), (eq2)
    ddq = M.inv() * (J.T * (u + fe) - C * a["dq"] - G - F)             # (eq1)
    zdot = J * ddq + a["Jd"] * a["dq"] - da
    v2dot = (z2.T * a["Mx"] * zdot)[0] + (z2.T * a["dMx"] * z2)[0] / 2
    vals = {Z2: z2, U: u, FE: fe, GX: a["Ji"].T * G, FX: a["Ji"].T * F, MDA: a["Mx"] * da, CA: a["Cx"] * alpha}
    return sum(_per_axis(printed, vals, i) for i in range(2)) - v2dot


@certificate("s3_13")
def certify_s3_13(printed):
    """(s3_13) final form against ``d/dt(1/2 z2^T M_x z2)`` along (eq1), every ``u``, ``f_e``, state (symbolic).

    Parameters
    ----------
    printed : object
        The printed summand, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _arm_problem("z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha) = V2dot along (eq1)",
                        _s3_13_residual(printed))


@certificate("s3_15.line1")
def certify_s3_15_line1(printed):
    """(s3_15) first line: the per-axis identity ``printed = (s3_13)`` with ``u`` of (s3_14) (SymPy), and
    (s3_13) as printed, which holds for every ``u`` (so for this one).

    Parameters
    ----------
    printed : object
        The printed first line, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    per_axis = sp.simplify(sp.sympify(printed) - printed_s3_13().subs(U, printed_s3_14()))
    dom = Domain("every value of the per-axis symbols (symbolic)", ((sp.Symbol("c0", real=True), 0.0, 0.0),))
    return [Problem("line 1 = (s3_13) with u of (s3_14), per axis", dom, per_axis, "eq", 1e-9),
            _arm_problem("(s3_13) for every u", _s3_13_residual(printed_s3_13()))]
