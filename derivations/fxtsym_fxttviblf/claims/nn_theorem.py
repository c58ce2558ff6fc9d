"""Claims of Theorem 2 (neural controller): the NN law (s3_32) and the closed-loop bounds (s3_33)-(s3_38)."""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, inequality
from fxtsym_fxttviblf.claims._helpers import _PARTS3, _axis_samples, _blf_axes, _combo_check, _combo_samples, _concat, _ev, _exponents, _identity, _ineq_result, _loguni, _signed, sig
from fxtsym_fxttviblf.claims._nn_law import printed_s3_32
from fxtsym_fxttviblf.claims._symbols import AL_C, BE_C, CA, CROSS, CROSS_I, DEN, EBAR2, EPS, FE, FX, GX, K, K1, K2, K3, L1, L2, L3, L4, L5, L6, MDA, NZ2, P, Q, QK1, SIGMA, U, V, V1, V2, V3, WHS, WS, Z, Z2, ZB, ZE, ZWS
from fxtsym_fxttviblf.claims.backstepping_v1 import printed_s3_11
from fxtsym_fxttviblf.claims.backstepping_v2 import printed_s3_13, printed_s3_14
from fxtsym_fxttviblf.claims.backstepping_v2_bound import PRINTED_S3_17
from fxtsym_fxttviblf.claims.nn_adaptation import P_C, Q_C, _box_problem, _gain_parts, _quadrant_slices
from fxtsym_fxttviblf.claims.nn_approximation import printed_s3_20
from fxtsym_fxttviblf.claims.nn_v3_bound import printed_s3_30


PRINTED_S3_38 = {"alpha": 3 ** (1 - P) * sp.Min(L1, L3, L5), "beta": sp.Min(L2, L4, L6)}


def check_s3_38(which: str):
    """(s3_38): the Lemma 4 step of (s3_37) (n = 3) with this constant holds and is sharp.

    Parameters
    ----------
    which : str
        ``'alpha'`` or ``'beta'``.

    Returns
    -------
    callable
        The check ``(printed, ctx) -> Result`` of that constant.
    """
    def check(printed, ctx: Context) -> Result:
        c = dict(PRINTED_S3_38, **{which: printed})
        rhs = printed_s3_37_line2().subs({AL_C: c["alpha"], BE_C: c["beta"], SIGMA: 0})
        return _combo_check(printed_s3_37_line1(), rhs, ctx, _PARTS3,
                            method=f"(s3_37) Lemma 4 step (n = 3) with {which} as printed, V = V1 + V2 + V3")
    return check


def _nn_samples(ctx: Context) -> dict:
    """Samples of the NN closed loop for (s3_33)/(s3_36): n = 1..3 axes, random SPD M_x, |eps_i| <= eps_bar_i.

    kind 1 (n = 1): z1 = 0, W^ = W, eps = z2, eps_bar = |z2| (Young's and Lemma 4's/8's equality cases);
    kind 2 (n = 1): z1 = 0, W^ = W, eps = 0, k1 -> 0.
    """
    rng = ctx.rng
    counts = (1, 2, 3)
    per = -(-ctx.samples // len(counts))
    # (s3_13) with u of (s3_32) (z := z2) and -G_x - F_x - M_x alphadot - C_x alpha = D = W^T S + eps (s3_20)
    true_e = printed_s3_13().subs(U, printed_s3_32(Z2)).subs(GX, -(WS + EPS) - FX - MDA - CA)
    groups = []
    for m in counts:
        b = _blf_axes(ctx, per, m)
        z2 = _signed(rng, -3, 1, (m, per))
        k1, k2, k3 = _loguni(rng, -2, 2, (m, per)), _loguni(rng, -2, 3, (m, per)), _loguni(rng, -2, 3, (m, per))
        ws, whs = _signed(rng, -2, 2, (m, per)), _signed(rng, -2, 2, (m, per))
        ebar = _loguni(rng, -3, 1, (m, per))
        eps = ebar * np.where(rng.random((m, per)) < 0.2, rng.choice([-1.0, 1.0], (m, per)),
                              rng.uniform(-1, 1, (m, per)))
        p, q = _exponents(rng, per)
        lam = _loguni(rng, -2, 3, (per, m))
        Qm, _ = np.linalg.qr(rng.standard_normal((per, m, m)))
        Mx = np.einsum("nij,nj,nkj->nik", Qm, lam, Qm)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2]) if m == 1 else np.zeros(per, int)
        t = kind > 0
        b["z1"][:, t] = 0.0
        whs[:, t] = ws[:, t]
        k1_ = kind == 1
        eps[:, k1_] = z2[:, k1_]
        ebar[:, k1_] = np.abs(z2[:, k1_])
        k2_ = kind == 2
        eps[:, k2_] = 0.0
        k1[:, k2_] = 1e-14 * np.minimum(k2[:, k2_], k3[:, k2_])
        axes = [{"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i], "k1": k1[i], "k2": k2[i],
                 "k3": k3[i], "W_S": ws[i], "What_S": whs[i], "eps": eps[i], "p": p, "q": q} for i in range(m)]
        groups.append({
            "_lhs": sum(_ev(true_e, a) for a in axes), "kind": kind.astype(float),
            "cross": sum(_ev(CROSS_I, a) for a in axes),
            "z2tWtS": (z2 * (ws - whs)).sum(0), "z2teps": (z2 * eps).sum(0),
            "V2": 0.5 * np.einsum("in,nij,jn->n", z2, Mx, z2), "lmax_M": lam.max(1), "lmin_k2": k2.min(0),
            "lmin_k3": k3.min(0), "n": np.full(per, float(m)), "z2tz2": (z2**2).sum(0),
            "z2tk1z2": (k1 * z2**2).sum(0), "ebar2": (ebar**2).sum(0), "p": p, "q": q})
    return _concat(groups)


_LAM34 = {L3: PRINTED_S3_17["lambda3"], L4: PRINTED_S3_17["lambda4"]}


def _s3_37_samples(ctx: Context) -> tuple:
    """Aggregated samples for (s3_37): the three partial bounds and their sum ``lhs``."""
    s, tight = _combo_samples(ctx, 3, _PARTS3)
    rng = ctx.rng
    n = tight.size
    s["sigma"] = _loguni(rng, -6, 2, n)
    s["ebar2"] = _loguni(rng, -6, 2, n)
    s["z2tz2"] = _loguni(rng, -4, 2, n)
    half = tight | (rng.random(n) < 0.1)  # k1 = 1/2 I: the dropped -z2^T(k1 - I/2)z2 is 0
    s["z2tk1z2"] = s["z2tz2"] * np.where(half, 0.5, 0.5 + _loguni(rng, -3, 2, n))
    s["cross"], s["z2tWtS"] = _signed(rng, -3, 3, n), _signed(rng, -3, 3, n)
    s["cross"][half] = 0.0
    s["z2tWtS"][half] = 0.0
    lhs = _ev(printed_s3_11() + printed_s3_36() + printed_s3_30(), s)  # V1dot + V2dot + V3dot bounds
    return s, lhs, half, tight


@claim("s3_32", section="III", summary="NN controller",
       printed=printed_s3_32,
       latex=r"u=&-\hat{W}^TS\left( Z \right) -f_e-\frac{k_{c}^{2}z_1}{k_{c}^{2}-\eta _{1}^{2}}-k_1z_2\\ &-\frac{1}{2^{p_c}}k_2z^{2p_c-1}-\frac{1}{2^{q_c}}k_3z^{2q_c-1}")
def check_s3_32(printed, ctx: Context) -> Result:
    """(s3_32) with ideal weights against (s3_14) + eps; the printed ``z`` is undefined.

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
    def run(u):
        return _identity(u.subs(WHS, printed_s3_20() - EPS), printed_s3_14() + EPS, ctx,
                         method="(s3_32) with W^ = W, W^T S = D - eps of (s3_20) vs (s3_14) + eps",
                         sampler=lambda c, n: dict(_axis_samples(c, n), z=_signed(c.rng, -3, 1, n),
                                                   **{k: _signed(c.rng, -2, 2, n) for k in
                                                      ("Gx", "Fx", "Mx_dalpha", "Cx_alpha", "f_e", "eps")},
                                                   **{k: _loguni(c.rng, -2, 2, n) for k in ("k1", "k2", "k3")}))

    res = run(printed)
    if res.status == "fail" and printed.has(ZB):
        ok = run(printed.subs(ZB, Z2))
        res.corrected = r"\dots-\frac{1}{2^{p_c}}k_2z_2^{2p_c-1}-\frac{1}{2^{q_c}}k_3z_2^{2q_c-1}"
        res.note = (f"the printed z (undefined; z drawn independently here) must be z2 (typo); "
                    f"with z := z2: {ok.status}")
    return res


def printed_s3_33(sign=-1):
    """(s3_33); ``sign=+1`` is the corrected ``+ z2^T eps``.

    Parameters
    ----------
    sign : int, optional
        Sign of the ``z2^T eps`` term (printed: -1).

    Returns
    -------
    sympy.Expr
        The right-hand side.
    """
    return ZWS - CROSS - L3 * V2**P - L4 * V2**Q + sign * ZE


@claim("s3_33", section="III", summary="V2dot under (s3_32)",
       printed=printed_s3_33,
       latex=r"\dot{V}_2\le z_{2}^{T}\tilde{W}^TS\left( Z \right) -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-\lambda _3 V_2  ^{p_c}-\lambda _4 V_2  ^{q_c}-z_{2}^{T}\epsilon")
def check_s3_33(printed, ctx: Context) -> Result:
    """(s3_33) against V2dot of the NN loop ((s3_13), (s3_32) with z := z2, (s3_20)).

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
    s = _nn_samples(ctx)
    lhs, kind = s.pop("_lhs"), s.pop("kind")
    method = ("V2dot of the NN loop ((s3_13) with (s3_32), z := z2, and D = W^T S + eps) <= (s3_33), "
              "lambda3/4 with M := M_x")
    res = _ineq_result(lhs, _ev(printed.subs(_LAM34), s), s, method=method, tight=kind == 2,
                       tight_desc="n = 1, z1 = 0, W^ = W, eps = 0, k1 -> 0")
    if res.status == "fail":
        ok = _ineq_result(lhs, _ev(printed_s3_33(+1).subs(_LAM34), s), s, method=method, tight=kind == 2,
                          tight_desc="n = 1, z1 = 0, W^ = W, eps = 0, k1 -> 0")
        res.corrected = (r"\dot V_2\le z_2^T\tilde W^TS-\sum_i\frac{z_{1_i}z_{2_i}k_{c_i}^2}{k_{c_i}^2-\eta_{1_i}^2}"
                         r"-\lambda_3V_2^{p_c}-\lambda_4V_2^{q_c}+z_2^T\epsilon")
        res.note = (f"with D = W^T S + eps the loop has + z2^T eps; corrected form re-checked: {ok.status}; "
                    "harmless after (s3_35), which bounds +z2^T eps as well; the dropped -z2^T k1 z2 is "
                    "needed again in (s3_36)")
    return res


def printed_s3_35():
    """Right-hand side of (s3_35); its left-hand side is -z2^T eps.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return NZ2 / 2 + EBAR2 / 2


@claim("s3_35", section="III", summary="Young's inequality",
       printed=printed_s3_35,
       latex=r"-z_{2}^{T}\epsilon \le \frac{1}{2}z_{2}^{T}z_2+\frac{1}{2}\left\| \overline{\epsilon } \right\| ^2")
def check_s3_35(printed, ctx: Context) -> Result:
    """(s3_35): Young's inequality (Lemma 7, a = b = 2) under Assumption 1.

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
    rng = ctx.rng
    groups = []
    for m in (1, 2, 3, 4):
        per = -(-ctx.samples // 4)
        z2 = _signed(rng, -3, 2, (m, per))
        ebar = _loguni(rng, -3, 2, (m, per))
        eps = ebar * np.where(rng.random((m, per)) < 0.2, rng.choice([-1.0, 1.0], (m, per)),
                              rng.uniform(-1, 1, (m, per)))
        tight = rng.random(per) < 0.2
        eps[:, tight] = -z2[:, tight]
        ebar[:, tight] = np.abs(z2[:, tight])
        groups.append({"_lhs": -(z2 * eps).sum(0), "_plus": (z2 * eps).sum(0), "_tight": tight.astype(float),
                       "z2tz2": (z2**2).sum(0), "ebar2": (ebar**2).sum(0), "n": np.full(per, float(m))})
    s = _concat(groups)
    lhs, plus, tight = s.pop("_lhs"), s.pop("_plus"), s.pop("_tight") > 0
    rhs = _ev(printed, s)
    res = _ineq_result(lhs, rhs, s, method="-z2^T eps <= (s3_35), |eps_i| <= eps_bar_i (Assumption 1)", tight=tight,
                       tight_desc="eps = -z2, |eps_i| = eps_bar_i (Young's equality case)")
    both = inequality(plus, rhs, s)
    res.note += f"; the same bound holds for +z2^T eps (worst rel violation {both.max_rel:.1g})"
    return res


def printed_s3_36():
    """(s3_36) right-hand side (``z2tk1z2 - z2tz2/2`` = z2^T (k1 - I/2) z2).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return ZWS - CROSS - (QK1 - NZ2 / 2) - L3 * V2**P - L4 * V2**Q + EBAR2 / 2


@claim("s3_36", section="III", summary="V2dot bound with Young",
       printed=printed_s3_36,
       latex=r"\dot{V}_2\le& z_{2}^{T}\tilde{W}^TS\left( Z \right) -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-z_{2}^{T}\left( k_1-\frac{1}{2}I \right) z_2\\ &-\lambda _3 V_2  ^{p_c}-\lambda _4 V_2  ^{q_c}+\frac{1}{2}\left\| \bar{\epsilon} \right\| ^2")
def check_s3_36(printed, ctx: Context) -> Result:
    """(s3_36) against V2dot of the NN loop, sharp at Young's and Lemma 4/8's equality cases.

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
    s = _nn_samples(ctx)
    lhs, kind = s.pop("_lhs"), s.pop("kind")
    return _ineq_result(lhs, _ev(printed.subs(_LAM34), s), s, tight=kind == 1,
                        method="V2dot of the NN loop (s3_13)+(s3_32) (z := z2, D = W^T S + eps) <= (s3_36), "
                               "lambda3/4 with M := M_x",
                        tight_desc="n = 1, z1 = 0, W^ = W, eps = z2, eps_bar = |z2|",
                        note="holds directly from V2dot; it does not follow from (s3_33) as printed "
                             "(which dropped -z2^T k1 z2 and has -z2^T eps)")


def printed_s3_37_line1():
    """(s3_37) first line.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -L1 * V1**P - L2 * V1**Q - L3 * V2**P - L4 * V2**Q - L5 * V3**P - L6 * V3**Q


@claim("s3_37.line1", section="III", summary="V = V1 + V2 + V3",
       printed=printed_s3_37_line1,
       latex=r"\dot{V}&\le -\lambda _1V_{1}^{p_c}-\lambda _2V_{1}^{{q_c}}-\lambda _3{V_2}^{p_c}-\lambda _4{V_2}^{q_c}-\lambda _5V_{3}^{{p_c}}-\lambda _6V_{3}^{{q_c}}")
def check_s3_37_line1(printed, ctx: Context) -> Result:
    """(s3_37) first line against (s3_11) + (s3_36) + (s3_30).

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
    s, lhs, half, _ = _s3_37_samples(ctx)
    method = "(s3_11) + (s3_36) + (s3_30) <= (s3_37) first line"
    res = _ineq_result(lhs, _ev(printed, s), s, method=method, tight=half, tight_desc="k1 = I/2")
    if res.status == "fail":
        corr = printed + SIGMA + EBAR2 / 2
        ok = _ineq_result(lhs, _ev(corr, s), s, method=method, tight=half, tight_desc="k1 = I/2")
        res.corrected = r"\dot V\le-\lambda_1V_1^{p_c}-\dots-\lambda_6V_3^{q_c}+\sigma+\frac{1}{2}\|\bar\epsilon\|^2"
        res.note = (f"the first line drops sigma of (s3_30) and 1/2||eps_bar||^2 of (s3_36); corrected re-checked: "
                    f"{ok.status}")
    return res


def printed_s3_37_line2(extra=0):
    """(s3_37) second line (``extra`` is added to sigma: the correction).

    Parameters
    ----------
    extra : sympy.Expr, optional
        Added to sigma (0 as printed).

    Returns
    -------
    sympy.Expr
        The right-hand side.
    """
    return -AL_C * V**P - BE_C * V**Q + SIGMA + extra


@claim("s3_37.line2", section="III", summary="Vdot <= -alpha V^p - beta V^q + sigma",
       printed=printed_s3_37_line2,
       latex=r"&\le -\alpha V^{p_c}-\beta V^{q_c} + \sigma")
def check_s3_37_line2(printed, ctx: Context) -> Result:
    """(s3_37) second line (alpha, beta of (s3_38)) against (s3_11) + (s3_36) + (s3_30).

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
    s, lhs, half, tight = _s3_37_samples(ctx)
    sub = {AL_C: PRINTED_S3_38["alpha"], BE_C: PRINTED_S3_38["beta"]}
    method = "(s3_11) + (s3_36) + (s3_30) <= (s3_37) second line, alpha, beta of (s3_38)"
    res = _ineq_result(lhs, _ev(printed.subs(sub), s), s, method=method, tight=tight,
                       tight_desc="k1 = I/2 and Lemma 4's equality cases")
    if res.status == "fail":
        ok = _ineq_result(lhs, _ev((printed + EBAR2 / 2).subs(sub), s), s, method=method, tight=tight,
                          tight_desc="k1 = I/2 and Lemma 4's equality cases")
        l1 = _ev(printed_s3_37_line1(), s)
        lines = inequality(l1, _ev(printed.subs(sub), s), s)
        res.corrected = r"\dot V\le-\alpha V^{p_c}-\beta V^{q_c}+\sigma' ,\ \sigma'=\sigma+\frac{1}{2}\|\bar\epsilon\|^2"
        res.note = (f"sigma must include 1/2||eps_bar||^2 of (s3_36); corrected re-checked: {ok.status}; "
                    f"(printed first line) <= (printed second line) holds (worst rel violation {lines.max_rel:.1g})")
    return res


@claim("s3_38.alpha", section="III", summary="alpha",
       printed=PRINTED_S3_38["alpha"],
       latex=r"&\alpha =3^{1-{p_c}}\min \left( \lambda _1,\lambda _3,\lambda _5 \right)")
def check_s3_38_alpha(printed, ctx: Context) -> Result:
    """Check (s3_38.alpha): alpha.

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
    return check_s3_38("alpha")(printed, ctx)


@claim("s3_38.beta", section="III", summary="beta",
       printed=PRINTED_S3_38["beta"],
       latex=r"&\beta =\min \left( \lambda _2,\lambda _4,\lambda _6 \right)")
def check_s3_38_beta(printed, ctx: Context) -> Result:
    """Check (s3_38.beta): beta.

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
    return check_s3_38("beta")(printed, ctx)


@certificate("s3_35")
def certify_s3_35(printed):
    """(s3_35) per axis (the vector inequality is the sum over the axes): ``-z2 eps <= printed`` with
    ``z2tz2 = z2^2``, ``ebar2 = ebar^2``, ``|eps| <= ebar`` (Assumption 1); homogeneous of degree 2 in
    ``(z2, eps, ebar)``: the slices ``ebar = 1, |z2| <= 1`` and ``z2 = +-1, ebar <= 1`` cover every ray.

    Parameters
    ----------
    printed : object
        The printed right-hand side, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    eb = sp.Symbol("ebar", nonnegative=True)
    s_, t_ = coord("s"), coord("t")
    r = -Z2 * EPS - sp.sympify(printed).xreplace({NZ2: Z2**2, EBAR2: eb**2})
    text = "z2, eps real, |eps| <= ebar (Assumption 1), per axis"
    return [Problem("ebar = 1", Domain(text + "; slice ebar = 1, |z2| <= 1, eps = s ebar",
                                       ((t_, -1.0, 1.0), (s_, -1.0, 1.0)), subs={eb: sp.Integer(1), Z2: t_, EPS: s_}),
                    r, cone=(Z2, EPS, eb), touch=({t_: 1, s_: -1}, {t_: -1, s_: 1}))] + [
        Problem(f"z2 = {v}", Domain(text + f"; slice z2 = {v}, ebar = t in [0, 1], eps = s t",
                                    ((t_, 0.0, 1.0), (s_, -1.0, 1.0)),
                                    subs={Z2: sp.Integer(v), eb: t_, EPS: s_ * t_}), r, cone=(Z2, EPS, eb),
                touch=({t_: 1, s_: -v},))
        for v in (1, -1)]


# ---------------------------------------------------------------- certificates (issue 11)


def _real_abs_pow(expr):
    """``|x^r| -> |x|^r`` (real ``x``, principal power): arb cannot raise a negative ball to a real power."""
    return expr.replace(lambda e: isinstance(e, sp.Abs) and e.args[0].is_Pow,
                        lambda e: sp.Abs(e.args[0].base) ** e.args[0].exp)


@certificate("s3_32")
def certify_s3_32(printed):
    """(s3_32) with ideal weights (``W^ = W``, ``W^T S = D - eps``) = (s3_14) + eps, at the paper's exponents, on
    a bounded box of its symbols (the printed ``z`` free: it is undefined).

    Parameters
    ----------
    printed : object
        The printed law, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    r = _real_abs_pow(sp.sympify(printed).subs(WHS, printed_s3_20() - EPS) - printed_s3_14() - EPS)
    r = sp.expand(r.xreplace({P: P_C, Q: Q_C}))
    rng = {Z: (-0.5, 0.5), sp.Symbol("x_r", real=True): (-0.4, 0.4)}
    return _box_problem("u of (s3_32) = (s3_14) + eps", r, "the NN law with ideal weights, p_c = 3, q_c = 99/101, "
                        "|x_r|, |z1| < k_c/2", kind="eq", tol=1e-9, ranges={**rng, K: (1.0, 2.0)})


def _v2dot_problems(printed):
    """V2dot of the NN loop (n = 1: M_x a positive number) minus the printed bound, per sign of ``z2``."""
    t, eb, mx = sp.Symbol("t", nonnegative=True), sp.Symbol("ebar", nonnegative=True), sp.Symbol("M_x", positive=True)
    from fxtsym_fxttviblf.claims._symbols import LK2, LK3, LMAX, N, QK1

    true = printed_s3_13().subs(U, printed_s3_32(Z2)).subs(GX, -(WS + EPS) - FX - MDA - CA)
    rhs = sp.sympify(printed).subs(_LAM34).xreplace({
        ZWS: Z2 * (WS - WHS), ZE: Z2 * EPS, V2: mx * Z2**2 / 2, LMAX: mx, LK2: K2, LK3: K3, N: 1, CROSS: CROSS_I,
        NZ2: Z2**2, QK1: K1 * Z2**2, EBAR2: eb**2})
    r0 = _real_abs_pow((true - rhs).xreplace({P: P_C, Q: Q_C}))
    s_, a_, b_ = coord("s"), coord("a"), coord("b")
    out = []
    for sgn in (1, -1):
        r = sp.simplify(r0.xreplace({Z2: sgn * t}))
        text = (f"n = 1, z2 = {'+' if sgn > 0 else '-'}t (t >= 0), |eps| <= ebar (Assumption 1), p_c = 3, "
                f"q_c = 99/101, M_x > 0")
        if r.free_symbols <= {t, EPS, eb}:
            # homogeneous of degree 2 in (z2, eps, ebar) (proven when certifying): slices ebar = 1 and t = 1
            out.append(Problem(f"z2 {'>' if sgn > 0 else '<'}= 0, ebar = 1",
                               Domain(text + "; slice ebar = 1, t in [0, 1], eps = s", ((a_, 0.0, 1.0), (s_, -1.0, 1.0)),
                                      subs={eb: sp.Integer(1), t: a_, EPS: s_}), r, cone=(t, EPS, eb),
                               touch=({a_: 1, s_: sgn},)))
            out.append(Problem(f"z2 {'>' if sgn > 0 else '<'}= 0, t = 1",
                               Domain(text + "; slice t = 1, ebar = b in [0, 1], eps = s b",
                                      ((b_, 0.0, 1.0), (s_, -1.0, 1.0)), subs={t: sp.Integer(1), eb: b_, EPS: s_ * b_}),
                               r, cone=(t, EPS, eb), touch=({b_: 1, s_: sgn},)))
        else:
            out.append(_box_problem(f"z2 {'>' if sgn > 0 else '<'}= 0", r.xreplace({EPS: s_ * eb}),
                                    text + ", eps = s ebar", ranges={K: (1.0, 2.0)}))
    return out


@certificate("s3_33")
def certify_s3_33(printed):
    """(s3_33) for one axis (``n = 1``: Lemma 4 and 8 are then identities): V2dot of the NN loop ((s3_13) with
    (s3_32), ``z := z2``, ``D = W^T S + eps``) minus the bound, simplified by SymPy (the weights, the BLF and the
    power terms cancel), per sign of ``z2``.

    Parameters
    ----------
    printed : object
        The printed bound, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _v2dot_problems(printed)


@certificate("s3_36")
def certify_s3_36(printed):
    """(s3_36) for one axis, as :func:`certify_s3_33`: what is left is Young's inequality, homogeneous of
    degree 2 in ``(z2, eps, ebar)``, equality at ``eps = z2 = +-ebar`` (second-order form there).

    Parameters
    ----------
    printed : object
        The printed bound, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _v2dot_problems(printed)


def _s3_37_residual(bound):
    c = sp.Symbol("c_k1", nonnegative=True)  # k1 >= I/2: z2^T k1 z2 = (1/2 + c) ||z2||^2
    r = printed_s3_11() + printed_s3_36() + printed_s3_30() - sp.sympify(bound)
    return r.xreplace({QK1: (sp.Rational(1, 2) + c) * NZ2, P: P_C, Q: Q_C})


@certificate("s3_37.line1")
def certify_s3_37_line1(printed):
    """(s3_37) first line against (s3_11) + (s3_36) + (s3_30), at the paper's exponents, ``k1 >= I/2``, on a
    bounded box of the aggregates.

    Parameters
    ----------
    printed : object
        The printed first line, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _box_problem("(s3_11) + (s3_36) + (s3_30) <= line 1", _s3_37_residual(printed),
                        "aggregates of the three bounds, k1 >= I/2, p_c = 3, q_c = 99/101")


@certificate("s3_37.line2")
def certify_s3_37_line2(printed):
    """(s3_37) second line (alpha, beta of (s3_38), ``V = V1 + V2 + V3``) against (s3_11) + (s3_36) + (s3_30),
    as :func:`certify_s3_37_line1`.

    Parameters
    ----------
    printed : object
        The printed second line, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    b = sp.sympify(printed).xreplace({AL_C: PRINTED_S3_38["alpha"], BE_C: PRINTED_S3_38["beta"], V: V1 + V2 + V3})
    return _box_problem("(s3_11) + (s3_36) + (s3_30) <= line 2", _s3_37_residual(b),
                        "aggregates of the three bounds, k1 >= I/2, p_c = 3, q_c = 99/101")


def _s3_38_problems(alpha, beta):
    """(s3_37)'s Lemma 4 step (n = 3, sigma = 0) with these constants: split into the lambda1,3,5 and the
    lambda2,4,6 parts (symbolic); per part, one case per smallest lambda (``lambda_k = m``, the others
    ``m + d``), split by ``m, d`` (symbolic), each piece on the slices of the orthant of ``(V1, V2, V3)``."""
    r = (printed_s3_37_line1() - printed_s3_37_line2().xreplace(
        {AL_C: alpha, BE_C: beta, SIGMA: 0, V: V1 + V2 + V3})).xreplace({P: P_C, Q: Q_C})
    groups = ((L1, L3, L5), (L2, L4, L6))
    split = [r.xreplace({g: 0 for g in groups[1 - i]}) for i in range(2)]
    text = "V1, V2, V3 >= 0, lambdas > 0, p_c = 3, q_c = 99/101"
    if sp.expand(r - split[0] - split[1]) != 0:
        return [_box_problem("Lemma 4 step", r, text)]
    m, d1, d2 = sp.Symbol("m", positive=True), sp.Symbol("d1", nonnegative=True), sp.Symbol("d2", nonnegative=True)
    out, seen = [], set()
    for part, grp in zip(split, groups):
        for k, lk in enumerate(grp):
            rest = [x for x in grp if x is not lk]
            rc = part.xreplace({lk: m, rest[0]: m + d1, rest[1]: m + d2})
            name = f"{', '.join(map(str, grp))}: {lk} smallest"
            pieces = _gain_parts(rc, (m, d1, d2))
            if pieces is None:
                out.append(_box_problem(name, rc, text))
                continue
            for g, pc in pieces.items():
                pc = sp.sympify(pc)
                if pc == 0 or (-pc).is_nonnegative or sp.srepr(pc) in seen:  # -V2^p <= 0 (V_i >= 0); a repeat
                    continue
                seen.add(sp.srepr(pc))
                out += _quadrant_slices(f"{name}, {g} part", pc, (V1, V2, V3), touch_all=g == m and grp[0] == L1,
                                        text=text + f"; {lk} = m, the others m + d (d >= 0), part of {g} (the d "
                                        "parts are -V_j^r <= 0 by SymPy's sign rules)")
    return out


@certificate("s3_38.alpha")
def certify_s3_38_alpha(printed):
    """(s3_38.alpha): the Lemma 4 step of (s3_37) with this alpha (and the printed beta); see
    :func:`_s3_38_problems`.

    Parameters
    ----------
    printed : object
        The printed alpha, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_38_problems(printed, PRINTED_S3_38["beta"])


@certificate("s3_38.beta")
def certify_s3_38_beta(printed):
    """(s3_38.beta): the Lemma 4 step of (s3_37) with this beta (and the printed alpha).

    Parameters
    ----------
    printed : object
        The printed beta, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_38_problems(PRINTED_S3_38["alpha"], printed)
