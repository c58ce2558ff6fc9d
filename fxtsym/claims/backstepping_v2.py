"""Claims of the second backstepping step: V2 of (s3_12), the model-based law (s3_14) and the bounds
(s3_13)-(s3_17).

These involve the robot: the two-link model of :mod:`fxtsym.plant` (Christoffel ``C``,
Cartesian terms of (eq4)), with time derivatives by CasADi AD.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from fxtsym import blf
from fxtsym.claims._helpers import _axis_samples, _blf_axes, _concat, _conditional, _equal_result, _ev, _exponents, _first_failure, _identity, _ineq_result, _loguni, _signed, sig
from fxtsym.claims._registry import claim
from fxtsym.claims._symbols import CA, CROSS, CROSS_I, CZ, DEN, FE, FX, GX, K, K1, K2, K3, L3, L4, LK2, LK3, LMAX, MDA, MZD, N, NZ2, P, Q, QM, U, V2, Z, Z2
from fxtsym.verify import Context, Result


def printed_s3_16_final():
    """(s3_16) last line.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -CROSS - L3 * V2**P - L4 * V2**Q


PRINTED_S3_17 = {"lambda3": LK2 / LMAX**P * N ** (1 - P), "lambda4": LK3 / LMAX**Q}


@lru_cache(maxsize=1)
def _plant_functions() -> dict:
    """CasADi functions of Section IV's arm (Christoffel C): Cartesian terms of (eq4) and the true V2dot.

    ``V2dot`` is d/dt (1/2 z2^T M_x(q) z2) by AD (``jtimes``) along the joint-space dynamics (eq1) with
    ``tau = J^T (u + f_e)`` -- independent of (eq3)/(eq4), so it also checks the Cartesian transform.
    """
    import casadi as ca

    from fxtsym import plant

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


def _s3_15_groups(ctx: Context) -> dict:
    """Per-axis samples for (s3_15), n = 1..4 axes, aggregated; kinds 1, 2 are Lemma 4's equality cases."""
    rng = ctx.rng
    counts = (1, 2, 3, 4)
    per = -(-ctx.samples // len(counts))
    groups = []
    line1 = printed_s3_15_line1()
    for m in counts:
        b = _blf_axes(ctx, per, m)
        z2 = _signed(rng, -3, 2, (m, per))
        k1, k2, k3 = _loguni(rng, -8, 2, (m, per)), _loguni(rng, -2, 3, (m, per)), _loguni(rng, -2, 3, (m, per))
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = np.flatnonzero(kind == 1), np.flatnonzero(kind == 2)
        b["z1"][:, kind > 0] = 0.0
        z2[:, A] = rng.choice([-1.0, 1.0], (m, A.size)) * _loguni(rng, 0, 2, A.size)
        k2[:, A] = _loguni(rng, -2, 3, A.size)
        k3[:, A] = k2[:, A] * 1e-14
        k1[:, A] = k2[:, A] * 1e-14
        z2[:, B] = 1e-200  # not 0: z2^{2q_c-1} is unbounded at 0 for q_c < 1/2 (see s3_14)
        jj = rng.integers(0, m, B.size)
        z2[jj, B] = _signed(rng, -3, 0, B.size)
        k3[:, B] = _loguni(rng, -2, 3, B.size)
        k2[:, B] = k3[:, B] * 1e-14
        k1[:, B] = k3[:, B] * 1e-14
        lhs = sum(_ev(line1, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i], "k1": k1[i],
                              "k2": k2[i], "k3": k3[i], "p": p, "q": q}) for i in range(m))
        cross = sum(_ev(CROSS_I, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i]})
                    for i in range(m))
        groups.append({"cross": cross, "z2tz2": (z2**2).sum(0), "lmin_k2": k2.min(0), "lmin_k3": k3.min(0),
                       "n": np.full(per, float(m)), "p": p, "q": q, "_lhs": lhs, "_tight": kind > 0})
    return _concat(groups)


def _s3_16_samples(ctx: Context) -> dict:
    """Arm samples for (s3_16)/(s3_17): M(q), M_x(q), their top eigenvectors; kinds 1/2: z2 along them."""
    f = _plant_functions()
    rng = ctx.rng
    n = ctx.samples
    j = _joint_samples(ctx, n)
    _, _, _, _, mx, mj = _call(f["terms"], j["q"], j["dq"], j["z2"], j["dalpha"])
    Mx = mx.T.reshape(n, 2, 2)
    Mj = mj.T.reshape(n, 2, 2)
    Mx = 0.5 * (Mx + Mx.transpose(0, 2, 1))
    ex, vx = np.linalg.eigh(Mx)
    ej, vj = np.linalg.eigh(Mj)
    z2 = j["z2"].T.copy()
    kind = rng.choice(3, n, p=[0.6, 0.2, 0.2])
    c = _signed(rng, -3, 1, n)
    z2[kind == 1] = (vx[:, :, 1] * c[:, None])[kind == 1]
    z2[kind == 2] = (vj[:, :, 1] * c[:, None])[kind == 2]
    b = _blf_axes(ctx, n, 2)
    b["z1"][:, kind > 0] = 0.0
    cross = sum(_ev(CROSS_I, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[:, i]})
                for i in range(2))
    k2, k3 = _loguni(rng, -2, 3, (2, n)), _loguni(rng, -2, 3, (2, n))
    p, q = _exponents(rng, n)
    return {"cross": cross, "z2tz2": (z2**2).sum(1), "lmin_k2": k2.min(0), "lmin_k3": k3.min(0),
            "n": np.full(n, 2.0), "p": p, "q": q, "V2": 0.5 * np.einsum("ni,nij,nj->n", z2, Mx, z2),
            "lmax_Mx": ex[:, 1], "lmax_Mj": ej[:, 1], "qf_Mx": np.einsum("ni,nij,nj->n", z2, Mx, z2),
            "qf_Mj": np.einsum("ni,nij,nj->n", z2, Mj, z2), "q1": j["q"][0], "q2": j["q"][1], "kind": kind}


_READINGS = {"Mx": ("lmax_Mx", "qf_Mx", 1), "joint": ("lmax_Mj", "qf_Mj", 2)}
_COND_MX = ("M in (s3_16)/(s3_17) read as the Cartesian inertia M_x of V2 = 1/2 z2^T M_x z2 (s3_12), "
            "lambda_max(M_x) at the current state (joint-space M(q), the paper's M elsewhere, fails)")


def _lmax_note() -> str:
    """lambda_max(M_x) near the singular configuration inside Section IV's constraint box."""
    f = _plant_functions()
    c = 1.0 / 600.0  # |x| = 0.6 |cos(q2/2)| = 1e-3 for l1 = l2 = 0.3
    qq = np.array([[0.0], [2 * np.arccos(c)]])
    mx, fk = (np.asarray(o, float) for o in f["mx_at"](qq))
    lm = np.linalg.eigvalsh(mx.reshape(2, 2).T).max()
    return (f"lambda_max(M_x) = {lm:.3g} at |x| = {np.linalg.norm(fk):.1g} (q2 -> pi, singular J); the Section IV box "
            "|x_i| <= k_c_i contains x = 0, so a constant lambda_3, lambda_4 over it is 0")


def check_s3_17(which: str):
    """(s3_17): (s3_16)'s final bound with this lambda, for both readings of M.

    Parameters
    ----------
    which : str
        ``'lambda3'`` or ``'lambda4'``.

    Returns
    -------
    callable
        The check ``(printed, ctx) -> Result`` of that constant.
    """
    def check(printed, ctx: Context) -> Result:
        s = _s3_16_samples(ctx)
        lhs = _ev(printed_s3_15(), s)
        lam = dict(PRINTED_S3_17, **{which: printed})
        final = printed_s3_16_final().subs({L3: lam["lambda3"], L4: lam["lambda4"]})
        out = {}
        for name, (lm, qf, _k) in _READINGS.items():
            r = dict(s, lmax_M=s[lm], z2tMz2=s[qf])
            out[name] = _ineq_result(lhs, _ev(final, r), r, tight=s["kind"] == 1,
                                     method=f"(s3_15) <= -cross - lambda3 V2^p - lambda4 V2^q, M := {name}",
                                     tight_desc="z2 along the top eigenvector of M_x")
        return _conditional(out["Mx"], out["joint"], condition=_COND_MX)
    return check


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


def printed_s3_15():
    """(s3_15) bound (second and third lines).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -CROSS - LK2 * N ** (1 - P) * (NZ2 / 2) ** P - LK3 * (NZ2 / 2) ** Q


@claim("s3_15", section="III", summary="bound of V2dot (Lemmas 4, 8)",
       printed=printed_s3_15,
       latex=r"&\le -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-\lambda _{\min}\left( k_2 \right) n^{1-p_c}\left( \frac{1}{2}\left\| z_2 \right\| ^2 \right) ^{p_c}\\ &\ \ \    -\lambda _{\min}\left( k_3 \right) \left( \frac{1}{2}\left\| z_2 \right\| ^2 \right) ^{q_c}")
def check_s3_15(printed, ctx: Context) -> Result:
    """(s3_15): first line <= bound (Lemmas 4, 8), sharp where Lemma 4 is an equality and k1 -> 0.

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
    s = _s3_15_groups(ctx)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    return _ineq_result(lhs, _ev(printed, s), s, method="first line of (s3_15) <= its bound, n = 1..4 axes, "
                        "diagonal gains", tight=tight,
                        tight_desc="k1 -> 0, z1 = 0 and Lemma 4's equality cases (equal |z2_i|, one z2_i)")


def printed_s3_16():
    """(s3_16) first two lines (the bound in 1/2 z2^T M z2).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return (-CROSS - LK2 / LMAX**P * N ** (1 - P) * (QM / 2) ** P - LK3 / LMAX**Q * (QM / 2) ** Q)


@claim("s3_16", section="III", summary="V2dot <= -cross - lambda3 V2^p - lambda4 V2^q",
       printed=printed_s3_16,
       latex=r"\dot{V}_2\le &- \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\frac{\lambda _{\min}\left( k_2 \right)}{\lambda _{\max}\left( M \right) ^{p_c}} n^{1-p_c}\left( \frac{1}{2}z_{2}^{T}Mz_2 \right) ^{p_c}\\ &-\frac{\lambda _{\min}\left( k_3 \right)}{\lambda _{\max}\left( M \right) ^{q_c}}\left( \frac{1}{2}z_{2}^{T}Mz_2 \right) ^{q_c}\\ =&- \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\lambda _3V_2  ^{p_c}-\lambda _4V_2 ^{q_c}")
def check_s3_16(printed, ctx: Context) -> Result:
    """(s3_16) with M := M_x and M := joint-space M(q) (Lemma 8, and the '=' with V2 of (s3_12)).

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
    s = _s3_16_samples(ctx)
    lhs = _ev(printed_s3_15(), s)
    final = printed_s3_16_final().subs({L3: PRINTED_S3_17["lambda3"], L4: PRINTED_S3_17["lambda4"]})
    out = {}
    for name, (lm, qf, k) in _READINGS.items():
        r = dict(s, lmax_M=s[lm], z2tMz2=s[qf])
        rhs1, rhs2 = _ev(printed, r), _ev(final, r)
        lemma8 = _ineq_result(lhs, rhs1, r, method=f"(s3_15) <= (s3_16) lines 1-2, M := {name}",
                              tight=s["kind"] == k, tight_desc=f"z2 along the top eigenvector of {name}")
        final_ok = _ineq_result(lhs, rhs2, r, method=f"(s3_15) <= (s3_16) last line, M := {name}",
                                tight=s["kind"] == 1, tight_desc="z2 along the top eigenvector of M_x")
        same = _equal_result(rhs1, rhs2, r, method=f"(s3_16) '=' with V2 of (s3_12), M := {name}",
                             scale=np.abs(rhs1) + np.abs(rhs2))
        out[name] = _first_failure([lemma8, final_ok, same], method=lemma8.method)
    return _conditional(out["Mx"], out["joint"], condition=_COND_MX, note=_lmax_note())


@claim("s3_17.lambda3", section="III", summary="lambda3",
       printed=PRINTED_S3_17["lambda3"],
       latex=r"&\lambda _3=\frac{\lambda _{\min}\left( k_2 \right)}{\lambda _{\max}\left( M \right) ^{p_c}} n^{1-{p_c}}")
def check_s3_17_lambda3(printed, ctx: Context) -> Result:
    """Check (s3_17.lambda3): lambda3.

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
    return check_s3_17("lambda3")(printed, ctx)


@claim("s3_17.lambda4", section="III", summary="lambda4",
       printed=PRINTED_S3_17["lambda4"],
       latex=r"&\lambda _4=\frac{\lambda _{\min}\left( k_3 \right)}{\lambda _{\max}\left( M \right) ^{q_c}}")
def check_s3_17_lambda4(printed, ctx: Context) -> Result:
    """Check (s3_17.lambda4): lambda4.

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
    return check_s3_17("lambda4")(printed, ctx)
