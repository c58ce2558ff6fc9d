"""Claims of the first backstepping step: V1dot (s3_8)-(s3_11), the stabilising function (s3_9)
and Remark 1's limits of rho and omega at z1 = 0 (s3_111).

Checked by substitution (SymPy, where the identity closes) and by seeded, vectorised
sampling; inequality claims must hold on every sample and be attained where the cited
lemma is an equality (see :func:`fxtsym_fxttviblf.claims._helpers._ineq_result`).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
from fxtsym.laws.printed import printed_omega
from fxtsym.verify import Context, Result, compare, evaluate, ill_conditioned, inequality, sample_blf, symbolic_zero
from fxtsym_fxttviblf.claims._helpers import _axis_samples, _concat, _deriv, _equal_result, _ev, _first_failure, _ineq_result, _lemma4_groups, _sampled_equal, _signed, _sym_zero, _terms_scale, sig
from fxtsym_fxttviblf.claims._symbols import ALPHA, ARGS, CROSS, DEN, ETA, DKC, DXR, GAIN, K, KAP1, L1, L2, N, OMEGA, P, Q, RHO, TH1, TH2, V1, V1I, XR, Z, Z2


def corrected_s3_9():
    """(s3_9) with the exponents p_c-1, q_c-1 that make (s3_10) hold exactly.

    Returns
    -------
    sympy.Expr
        The corrected form.
    """
    return printed_s3_9(P - 1, Q - 1)


def corrected_s3_10():
    """What (s3_9) *as printed* gives in (s3_8): the theta terms carry an extra 1/(k^2-eta^2)^2.

    Returns
    -------
    sympy.Expr
        The corrected form.
    """
    X = Z**2 * K**2 / DEN
    return Z * Z2 * K**2 / DEN - KAP1 * Z**2 * K**2 / DEN - (TH1 * X**P + TH2 * X**Q) / DEN**2


PRINTED_S3_1111 = {"lambda1": TH1 * N ** (1 - P), "lambda2": TH2}


def _v1dot(alpha):
    """(s3_3) with z1dot = z2 + alpha - x_rdot and the decompositions (s3_4), (s3_6) (rho, omega as there defined)."""
    return GAIN * Z * (Z2 + alpha - DXR) + Z * (GAIN - RHO) * DXR + Z * (-Z * K / DEN + OMEGA) * DKC


def _blf_numeric(s: dict) -> dict:
    """Float64 closed forms (SymPy-derived) of rho, omega, dV/dx_r, dV/dk_c, V on well-conditioned samples."""
    d = _deriv()
    return {name: evaluate(getattr(d, name), ARGS, s) for name in ("rho", "omega", "dV_dxr", "dV_dkc", "V")}


def _check_s3_11_with(s11, lam1, lam2, ctx: Context) -> Result:
    """(s3_11) with the given lambdas."""
    groups = []
    for g in _lemma4_groups(ctx, None, ctx.samples):
        m, Vi = g["m"], g["V"]
        th1, th2 = g["a"][0], g["b"][0]  # theta is one constant for all axes
        per = Vi.shape[1]
        cross = np.where(g["kind"] == 0, _signed(ctx.rng, -3, 3, per), 0.0)
        lhs = cross - th1 * (Vi ** g["p"]).sum(0) - th2 * (Vi ** g["q"]).sum(0)  # (s3_112) summed over i
        groups.append({"cross": cross, "V1": Vi.sum(0), "n": np.full(per, float(m)), "theta1": th1,
                       "theta2": th2, "p": g["p"], "q": g["q"], "_lhs": lhs, "_tight": g["kind"] > 0})
    s = _concat(groups)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    rhs = _ev(s11.subs({L1: lam1, L2: lam2}), s)
    return _ineq_result(lhs, rhs, s, method="(s3_112) summed over n = 1..6 axes <= (s3_11) with (s3_1111)",
                        tight=tight, tight_desc="Lemma 4's equality cases: equal V1_i (p_c), one V1_i (q_c)")


def check_s3_1111(which: str):
    """(s3_1111): (s3_11) with this lambda holds and is attained where Lemma 4 is an equality.

    Parameters
    ----------
    which : str
        ``'lambda1'`` or ``'lambda2'``.

    Returns
    -------
    callable
        The check ``(printed, ctx) -> Result`` of that constant.
    """
    def check(printed, ctx: Context) -> Result:
        lam = dict(PRINTED_S3_1111, **{which: printed})
        return _check_s3_11_with(printed_s3_11(), lam["lambda1"], lam["lambda2"], ctx)
    return check


def printed_s3_8():
    """(s3_8), the i-th summand, rho_i/omega_i as symbols.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return (Z * Z2 * K**2 / DEN + ALPHA * Z * K**2 / DEN + (-Z**2 * K * DKC) / DEN
            - Z * RHO * DXR * DEN / DEN + Z * OMEGA * DKC * DEN / DEN)


@claim("s3_8", section="III", summary="V1dot after substituting (s3_4)-(s3_7)",
       printed=printed_s3_8,
       latex=r"\dot{V}_1=&\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^2}}+\sum_{i=1}^n{\frac{\alpha _iz_{1_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta_{1_i}}^2}}+\sum_{i=1}^n{\frac{-z_{1_i}^{2}k_{c_i}\dot{k}_{c_i}}{k_{c_i}^{2}-\eta _{1_i}^2}}\\ &-\sum_{i=1}^n{\frac{z_{1_i}\rho _i\dot{x}_{r_i}\left( k_{c_i}^{2}-\eta _{1_i}^2 \right)}{k_{c_i}^{2}-\eta _{1_i}^2}}+\sum_{i=1}^n{\frac{z_{1_i}\omega _i\dot{k}_{c_i}\left( k_{c_i}^{2}-\eta _{1_i}^2 \right)}{k_{c_i}^{2}-\eta _{1_i}^2}}")
def check_s3_8(printed, ctx: Context) -> Result:
    """(s3_8) against the chain rule of (s3_3) with the SymPy-derived dV/dx_r and dV/dk_c.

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
    d = _deriv()
    ref = GAIN * Z * (Z2 + ALPHA - DXR) + d.dV_dxr * DXR + d.dV_dkc * DKC
    method = ("(s3_3) with z1dot = z2 + alpha - x_rdot and SymPy dV/dx_r, dV/dk_c; "
              "rho, omega as defined by (s3_4), (s3_6)")
    note = "holds with omega as defined by (s3_6), not with the printed (s3_7) (see s3_7)"
    if _sym_zero(printed.subs({RHO: d.rho, OMEGA: d.omega}) - ref):
        return Result("pass", f"symbolic: {method}", 0.0, 0.0, note=note)
    s = _axis_samples(ctx)
    keep = ~ill_conditioned(s, limit=10**9)  # float64 closed forms are the error source there, not the formula
    s = {k: v[keep] for k, v in s.items()}
    bn = _blf_numeric(s)
    a = _ev(printed, dict(s, rho=bn["rho"], omega=bn["omega"]))
    t1 = _ev(GAIN * Z * (Z2 + ALPHA - DXR), s)
    b = t1 + bn["dV_dxr"] * s["dx_r"] + bn["dV_dkc"] * s["dk_c"]
    scale = np.abs(t1) + np.abs(bn["dV_dxr"] * s["dx_r"]) + np.abs(bn["dV_dkc"] * s["dk_c"])
    return _equal_result(a, b, s, method=f"sampled (symbolic identity did not close): {method}; "
                                         f"{a.size} well-conditioned samples", scale=scale, note=note)


def printed_s3_9(p_exp=P + 1, q_exp=Q + 1):
    """(s3_9) alpha_i as printed (denominator exponents p_c+1, q_c+1); other exponents give its corrections.

    Parameters
    ----------
    p_exp : sympy.Expr, optional
        Exponent of the p_c denominator (printed: ``p_c + 1``).
    q_exp : sympy.Expr, optional
        Exponent of the q_c denominator (printed: ``q_c + 1``).

    Returns
    -------
    sympy.Expr
        ``alpha_i``.
    """
    return (DEN * DXR * RHO / K**2 - DEN * DKC * OMEGA / K**2 + Z * DKC / K
            - TH1 * sig(Z, 2 * P - 1) * K ** (2 * P - 2) / DEN**p_exp
            - TH2 * sig(Z, 2 * Q - 1) * K ** (2 * Q - 2) / DEN**q_exp - KAP1 * Z)


@claim("s3_9", section="III", summary="alpha: with (s3_8) it gives (s3_10)",
       printed=printed_s3_9,
       latex=r"\alpha _i=&\frac{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) \dot{x}_{r_i}\rho _i}{k_{c_i}^{2}}-\frac{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) \dot{k}_{c_i}\omega _i}{k_{c_i}^{2}}+\frac{z_{1_i}\dot{k}_{c_i}}{k_{c_i}}\\ &-\theta _1\frac{z_{1_i}^{2p_c-1}k_{c_i}^{2p_c-2}}{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) ^{p_c+1}}-\theta _2\frac{z_{1_i}^{2q_c-1}k_{c_i}^{2q_c-2}}{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) ^{{q_c}+1}}-\kappa_{1_i}z_{1_i}")
def check_s3_9(printed, ctx: Context) -> Result:
    """(s3_9) substituted into (s3_8) must give (s3_10).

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
    s = _axis_samples(ctx)
    target = _ev(printed_s3_10(), s)
    method = "(s3_9) into (s3_8) [rho, omega arbitrary: their terms cancel] vs printed (s3_10)"

    def run(alpha):
        e = _v1dot(alpha)
        return _equal_result(_ev(e, s), target, s, method=f"{method}; {target.size} samples",
                             scale=_terms_scale(e, s))

    res = run(printed)
    if res.status == "fail":
        ok = run(corrected_s3_9())
        res.corrected = (r"\alpha_i=\dots-\theta_1\frac{z_{1_i}^{2p_c-1}k_{c_i}^{2p_c-2}}{(k_{c_i}^2-\eta_{1_i}^2)^{p_c-1}}"
                         r"-\theta_2\frac{z_{1_i}^{2q_c-1}k_{c_i}^{2q_c-2}}{(k_{c_i}^2-\eta_{1_i}^2)^{q_c-1}}-\kappa_{1_i}z_{1_i}")
        res.note = (f"with (s3_9) as printed, (s3_8) gets -theta1 z1^{{2p}} k^{{2p}}/(k^2-eta^2)^{{p+2}}: "
                    f"(s3_10)'s terms "
                    f"divided by (k^2-eta^2)^2; exponents p_c-1, q_c-1 re-checked: {ok.status} "
                    f"(max rel err {ok.max_rel_error:.2g})")
    return res


def printed_s3_10():
    """(s3_10), the i-th summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    X = Z**2 * K**2 / DEN
    return Z * Z2 * K**2 / DEN - KAP1 * Z**2 * K**2 / DEN - TH1 * X**P - TH2 * X**Q


@claim("s3_10", section="III", summary="V1dot with alpha of (s3_9)",
       printed=printed_s3_10,
       latex=r"\dot{V}_1=&\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\sum_{i=1}^n{\frac{\kappa_{1_i}z_{1_i}^{2}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}\\ &-\theta_1\sum_{i=1}^n{\left( \frac{z_{1_i}^{2}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2} \right) ^{p_c}} -\theta_2\sum_{i=1}^n{\left( \frac{z_{1_i}^{2}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2} \right) ^{q_c}}")
def check_s3_10(printed, ctx: Context) -> Result:
    """(s3_10) against (s3_8) with the printed (s3_9); the inequality reading is checked separately.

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
    s = _axis_samples(ctx)
    ref_e = _v1dot(printed_s3_9())
    ref, scale = _ev(ref_e, s), _terms_scale(ref_e, s)
    method = f"(s3_8) with the printed (s3_9) (rho, omega cancel) vs (s3_10); {ref.size} samples"
    a = _ev(printed, s)
    res = _equal_result(a, ref, s, method=method, scale=scale)
    if res.status != "fail":
        return res
    corr = _equal_result(_ev(corrected_s3_10(), s), ref, s, method=method, scale=scale)
    alt_e = _v1dot(corrected_s3_9())
    alt = _equal_result(a, _ev(alt_e, s), s, method=method, scale=_terms_scale(alt_e, s))
    small = (s["k_c"] ** 2 - s["eta1"] ** 2) <= 1.0
    sub = {k: v[small] for k, v in s.items()}
    in_small = _ineq_result(ref[small], a[small], sub, method="")
    sup = {k: v[~small] for k, v in s.items()}
    in_large = _ineq_result(ref[~small], a[~small], sup, method="")
    res.corrected = (r"\dot V_1=\dots-\theta_1\sum_i\frac{1}{(k_{c_i}^2-\eta_{1_i}^2)^2}"
                     r"\Big(\frac{z_{1_i}^2k_{c_i}^2}{k_{c_i}^2-\eta_{1_i}^2}\Big)^{p_c}-\theta_2\sum_i\frac{1}{(k_{c_i}^2-\eta_{1_i}^2)^2}"
                     r"\Big(\frac{z_{1_i}^2k_{c_i}^2}{k_{c_i}^2-\eta_{1_i}^2}\Big)^{q_c}"
                     r" (with (s3_9) as printed); or keep (s3_10) and use exponents p_c-1, q_c-1 in (s3_9)")
    res.note = (f"corrected form re-checked: {corr.status} (max rel err {corr.max_rel_error:.2g}); printed (s3_10) "
                f"with (s3_9)'s exponents p_c-1, q_c-1: {alt.status} (max rel err {alt.max_rel_error:.2g}); "
                f"read as an inequality V1dot <= (s3_10) it holds iff k_c^2-eta1^2 <= 1: "
                f"{in_small.status} on the {int(small.sum())} samples with k^2-eta^2 <= 1, "
                f"{in_large.status} on the {int((~small).sum())} with k^2-eta^2 > 1 "
                f"(worst violation {in_large.max_rel_error:.2g} relative); Section IV's bounds k_c <= 0.58 satisfy it")
    return res


def printed_s3_112():
    """(s3_112), the i-th summand (V1_i as the symbol ``V1i``).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return Z * Z2 * K**2 / DEN - TH1 * V1I**P - TH2 * V1I**Q


@claim("s3_112", section="III", summary="Lemma 2 applied to (s3_10)",
       printed=printed_s3_112,
       latex=r"\dot{V}_1\le \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\theta _1\sum_{i=1}^n{\left( V_{1_i} \right) ^{p_c}}-\theta _2\sum_{i=1}^n{\left( V_{1_i} \right) ^{q_c}}")
def check_s3_112(printed, ctx: Context) -> Result:
    """(s3_112) from (s3_10) by Lemma 2 (V1_i <= k^2 z1^2/(k^2-eta^2)) and dropping the kappa1 term.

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
    s = _axis_samples(ctx)
    V = np.maximum(evaluate(_deriv().V, ARGS, s), 0.0)
    X = s["z1"] ** 2 * s["k_c"] ** 2 / (s["k_c"] ** 2 - s["eta1"] ** 2)
    lhs = _ev(printed_s3_10(), s)  # V1dot with (s3_9) corrected so that (s3_10) is exact
    valid = _ineq_result(lhs, _ev(printed, dict(s, V1i=V)), dict(s, V1i=V),
                         method="(s3_10) <= (s3_112) with V1_i from the closed form of (s3_2)")
    # the step's bound: Lemma 2 taken as an equality and kappa1 -> 0 must reproduce (s3_10)
    s_eq = dict(s, V1i=X, kappa1=np.zeros_like(X))
    same = _equal_result(_ev(printed, s_eq), _ev(printed_s3_10(), s_eq), s_eq,
                         scale=_terms_scale(printed_s3_10(), s_eq),
                         method="(s3_112) with V1_i := k^2 z1^2/(k^2-eta^2), kappa1 = 0 equals (s3_10)")
    lemma2 = inequality(V, X, s)
    printed_alpha = _ev(corrected_s3_10(), s)  # V1dot with (s3_9) as printed
    rhs = _ev(printed, dict(s, V1i=V))
    viol = printed_alpha - rhs > 1e-9 * (np.abs(printed_alpha) + np.abs(rhs))
    big = (s["k_c"] ** 2 - s["eta1"] ** 2) > 1
    note = (f"Lemma 2 holds on all samples (max V/bound {np.max(V / np.where(X > 0, X, np.inf)):.3g}; "
            f"worst rel violation {lemma2.max_rel:.1g}); with (s3_9) as printed V1dot <= (s3_112) is violated on "
            f"{int(viol.sum())} samples, all with k^2-eta^2 > 1: {bool(np.all(big[viol]))}")
    return _first_failure([valid, same], method=valid.method, note=note)


def printed_s3_11():
    """(s3_11) right-hand side (``cross`` = the sum of z1 z2 k^2/(k^2-eta^2) over the axes).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return CROSS - L1 * V1**P - L2 * V1**Q


@claim("s3_11", section="III", summary="Lemma 4 over the n axes",
       printed=printed_s3_11,
       latex=r"\dot{V}_1\le \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}^2}}}-\lambda _1V_{1}^{p_c}-\lambda _2V_{1}^{{q_c}}")
def check_s3_11(printed, ctx: Context) -> Result:
    """(s3_112) summed over the axes <= (s3_11) with (s3_1111)'s lambdas: valid and sharp (Lemma 4).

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
    return _check_s3_11_with(printed, PRINTED_S3_1111["lambda1"], PRINTED_S3_1111["lambda2"], ctx)


@claim("s3_1111.lambda1", section="III", summary="lambda1 of (s3_11)",
       printed=PRINTED_S3_1111["lambda1"],
       latex=r"\lambda _1&=\theta _1n^{1-p_c}")
def check_s3_1111_lambda1(printed, ctx: Context) -> Result:
    """Check (s3_1111.lambda1): lambda1 of (s3_11).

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
    return check_s3_1111("lambda1")(printed, ctx)


@claim("s3_1111.lambda2", section="III", summary="lambda2 of (s3_11)",
       printed=PRINTED_S3_1111["lambda2"],
       latex=r"\lambda _2&=\theta _2")
def check_s3_1111_lambda2(printed, ctx: Context) -> Result:
    """Check (s3_1111.lambda2): lambda2 of (s3_11).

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
    return check_s3_1111("lambda2")(printed, ctx)


@claim("s3_111.rho", section="III (Remark 1)", summary="limit of rho",
       printed=K**2 / (K**2 - XR**2),
       latex=r"\lim_{z_{1_i}\rightarrow 0} \rho _i&=\frac{k_{c_i}^{2}}{k_{c_i}^{2}-x_{r_i}^{2}}")
def check_s3_111_rho(printed, ctx: Context) -> Result:
    """None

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
    lim = _deriv().rho_limit
    if symbolic_zero(sp.simplify(printed - lim)):
        return Result("pass", "symbolic: sympy.limit(rho, z1 -> 0) of the derived rho", 0.0, 0.0)
    return _sampled_equal(printed + 0 * Z, lim + 0 * Z, ctx, method="sympy.limit vs printed",
                          corrected=sp.latex(lim))


@claim("s3_111.omega", section="III (Remark 1)", summary="limit of omega",
       printed=(XR**2 - 3 * XR * K) / (K**2 - XR**2),
       latex=r"\lim_{z_{1_i}\rightarrow 0} \omega _i&=\frac{x_{r_i}^{2}-3x_{r_i}k_{c_i}}{k_{c_i}^{2}-x_{r_i}^{2}}")
def check_s3_111_omega(printed, ctx: Context) -> Result:
    """None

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
    lim = _deriv().omega_limit
    of_printed = sp.simplify(sp.limit(printed_omega(), Z, 0))
    note = ("equals the limit of the printed (s3_7) omega" if symbolic_zero(printed - of_printed)
            else f"the printed (s3_7) omega tends to {of_printed}")
    if symbolic_zero(sp.simplify(printed - lim)):
        return Result("pass", "symbolic: sympy.limit(omega, z1 -> 0)", 0.0, 0.0, note=note)
    s = sample_blf(ctx, 2000)
    a = evaluate(printed, ARGS, s)
    b = evaluate(lim + 0 * Z, ARGS, s)
    c = compare(a, b, s, scale=1.0)
    return Result("fail", "symbolic: sympy.limit(omega, z1 -> 0) of the omega defined by (s3_6); sampled mismatch",
                  c.max_abs, c.max_rel, c.worst, corrected=f"lim omega_i = {sp.latex(lim)}",
                  note=note + "; the true omega is O(z1)")


def _limit_problem(name, printed, limit):
    """``|printed - limit| <= tol`` over ``|x_r| < k_c`` (slice ``k_c = 1``; degree 0 in ``(x_r, k_c)``)."""
    a = coord("a")
    dom = Domain("k_c > 0, |x_r| < k_c; certified on the slice k_c = 1 (degree 0 in (x_r, k_c)), |x_r| <= 0.98 k_c",
                 ((a, -0.98, 0.98),), subs={K: sp.Integer(1), XR: a})
    return Problem(name, dom, printed - limit, "eq", 1e-9, 1 + sp.Abs(limit), cone=(XR, K))


@certificate("s3_111.rho")
def certify_s3_111_rho(printed):
    """(s3_111) rho's limit against the ``z1``-coefficient of ``z1 rho`` (Taylor branch of :mod:`fxtsym.blf`).

    Parameters
    ----------
    printed : object
        The printed limit, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _limit_problem("lim rho", printed, _deriv().rho_limit)


@certificate("s3_111.omega")
def certify_s3_111_omega(printed):
    """(s3_111) omega's limit against the limit of the omega defined by (s3_6).

    Parameters
    ----------
    printed : object
        The printed limit, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _limit_problem("lim omega", printed, _deriv().omega_limit)


# ----------------------------------------------------------------------------- certificates
#
# The claims of this step are linear in the positive gains (kappa1, theta1, theta2, lambda's): over all
# positive gains, ``r = A0 + sum_j c_j A_j <= 0`` holds iff ``A0 <= 0`` and every ``A_j <= 0`` (let one
# gain grow, the others shrink), and an identity iff every coefficient is 0. So each coefficient is
# certified on its own, with the gains' full range covered exactly; a coefficient's counterexample is
# one of the claim at large enough gains.

#: the paper's exponents (Table I), where a coefficient still depends on them
PAPER_PQ = {P: sp.Integer(3), Q: sp.Rational(99, 101)}
#: identity tolerance (relative to ``1 + |terms|``)
CERT_TOL = 1e-9
_WP, _DP = sp.Symbol("w", positive=True), sp.Symbol("D", positive=True)


def _linear_parts(r, params):
    """``(A0, {c: A_c})`` with ``r = A0 + sum c A_c`` and no ``A`` depending on ``params``; ``None`` if
    ``r`` is not linear in them."""
    r = sp.sympify(r)
    parts = {}
    for c in params:
        d = sp.diff(r, c)
        if d.free_symbols & set(params):
            return None
        if d != 0:
            parts[c] = d
    return r.xreplace({c: 0 for c in params}), parts


def _blf_zero_symbolically(expr) -> bool:
    """Whether ``expr`` (in z1, x_r, k_c) is 0 on the whole TVIBLF domain, by SymPy: ``z1 = +-w``,
    ``eta1 = +-sqrt(k_c^2 - D)`` with ``w, k_c, D > 0`` (every point of the domain with ``z1 != 0``; at
    ``z1 = 0`` by continuity), each of the four sign cases simplified to 0."""
    for sz in (1, -1):
        for se in (1, -1):
            e = sp.sympify(expr).xreplace({XR: se * sp.sqrt(K**2 - _DP) - sz * _WP}).xreplace({Z: sz * _WP})
            e = sp.powsimp(sp.expand_power_base(e, force=False))
            if not (e == 0 or sp.simplify(e) == 0):
                return False
    return True


def _drop_unused(problem: Problem) -> Problem:
    """``problem`` without the coordinates its residual (and scale) do not depend on (fixed at their
    midpoint: the claim is then certified for every value of them)."""
    d = problem.domain
    used = (d.substitute(problem.residual).free_symbols | d.substitute(problem.scale).free_symbols)
    keep = tuple(c for c in d.coords if c[0] in used)
    if len(keep) == len(d.coords) or not keep:
        return problem
    mid = {c[0]: sp.nsimplify((c[1] + c[2]) / 2) for c in d.coords if c[0] not in used}
    gone = ", ".join(str(c[0]) for c in d.coords if c[0] not in used)
    dom = Domain(f"{d.text} ({gone}: every value, the residual does not depend on it)", keep,
                 subs={k: sp.sympify(v).xreplace(mid) for k, v in d.subs.items()}, fixed=d.fixed)
    return dataclasses.replace(problem, domain=dom)


def _blf_identity_problem(name, residual, scale):
    """An identity on the TVIBLF slice: proven symbolically (residual 0 in every sign case of
    :func:`_blf_zero_symbolically`, kept as the residual 0) or left to branch and bound (refutation)."""
    from fxtsym_fxttviblf.claims._helpers._certify import blf_problem

    if _blf_zero_symbolically(residual):
        dom = Domain("z1 = +-w, eta1 = +-sqrt(k_c^2 - D), w, k_c, D > 0 (every point of the TVIBLF domain "
                     "k_c > 0, |eta1| < k_c); SymPy simplifies the residual to 0 in all four sign cases",
                     ((coord("w"), 0.0, 1.0),), subs={})
        return Problem(name, dom, sp.Integer(0), "eq", CERT_TOL)
    return blf_problem(name, residual, Z, XR, K, kind="eq", tol=CERT_TOL, scale=scale)


def _s3_9_problems(alpha, reference):
    """``(s3_8)`` with ``alpha`` equals ``reference``: each coefficient of the gains an identity."""
    r = _v1dot(alpha) - reference
    lp = _linear_parts(r, (KAP1, TH1, TH2))
    if lp is None:
        return [_blf_identity_problem("V1dot(alpha) = (s3_10) at Table I's gains",
                                      r.xreplace({KAP1: 5, TH1: 10, TH2: 20, **PAPER_PQ,
                                                  Z2: sp.Rational(1, 2), DXR: 1, DKC: 1, RHO: 1, OMEGA: 1}),
                                      1 + sp.Abs(reference.xreplace({KAP1: 5, TH1: 10, TH2: 20, **PAPER_PQ,
                                                                     Z2: sp.Rational(1, 2)})))]
    a0, parts = lp
    out = []
    for c, a in [(None, a0), *parts.items()]:
        a = sp.cancel(a) if not a.has(sp.Abs, sp.sign) else a
        if a == 0:
            continue
        a = a.xreplace(PAPER_PQ)
        # symbols that do not cancel (z2, x_rdot, ...) are fixed: the coefficient must vanish for all of them
        a = a.xreplace({s: sp.Rational(1, 2) for s in a.free_symbols - {Z, XR, K}})
        out.append(_blf_identity_problem(f"coefficient of {c or 1} (p_c = 3, q_c = 99/101)", a,
                                         1 + sp.Abs(a)))
    return out or [_blf_identity_problem("every coefficient", sp.Integer(0), sp.Integer(1))]


@certificate("s3_9")
def certify_s3_9(printed):
    """(s3_9) into (s3_8) equals (s3_10): the coefficients of ``kappa1, theta1, theta2`` (and the rest, where
    ``rho, omega, x_rdot, k_cdot, z2`` cancel) are identities on the TVIBLF domain, at Table I's exponents.

    Parameters
    ----------
    printed : object
        The printed ``alpha_i``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_9_problems(printed, printed_s3_10())


def s3_10_condition(printed=None):
    """(s3_10) read as ``V1dot <= (s3_10)`` with (s3_9) as printed: it holds iff ``k_c^2 - eta1^2 <= 1``.

    The residual is ``sum_j theta_j X^{r_j} (1 - (k_c^2 - eta1^2)^{-2})`` (``X = z1^2 k_c^2/(k_c^2 -
    eta1^2)``): per coefficient, at Table I's exponents, on ``k_c in [0.05, 1]`` (where the condition
    always holds), on ``k_c in [1, 2]`` with ``k_c^2 - eta1^2 = t in [0.01, 1]``, and outside the
    condition (``k_c in [1.1, 2]``, ``|eta1| <= 0.4 k_c``: ``k_c^2 - eta1^2 >= 1.016``), where it must be
    refuted.

    Parameters
    ----------
    printed : sympy.Expr, optional
        (s3_10) (default: as printed), or a planted error in its place.

    Returns
    -------
    tuple of (list of Problem, list of Problem)
        The problems inside the condition (to certify) and outside it (to refute).
    """
    printed = printed_s3_10() if printed is None else printed
    r = _v1dot(printed_s3_9()) - printed
    lp = _linear_parts(r, (KAP1, TH1, TH2))
    a0, parts = lp if lp is not None else (r.xreplace({KAP1: 5, TH1: 10, TH2: 20}), {})
    coeffs = [(c, sp.cancel(a) if not a.has(sp.Abs, sp.sign) else a) for c, a in [(None, a0), *parts.items()]]
    coeffs = [(c, a.xreplace(PAPER_PQ)) for c, a in coeffs if a != 0]
    k, a, e, t = coord("k"), coord("a"), coord("e"), coord("t")
    inside, outside, done = [], [], []
    X = Z**2 * K**2 / DEN
    for c, co in coeffs:
        co = co.xreplace({s: sp.Rational(1, 2) for s in co.free_symbols - {Z, XR, K}})
        lbl = f"coefficient of {c or 1}"
        for rr in PAPER_PQ.values():  # the factored form, where SymPy proves it equal (no cancellation in arb)
            clean = X**rr * (1 - DEN**-2)
            if _blf_zero_symbolically(co - clean):
                # X^r >= 0: the sign is the second factor's (equality where z1 = 0)
                co, lbl = 1 - DEN**-2, ("sign factor 1 - (k_c^2 - eta1^2)^-2 of the coefficients X^r (1 - (k_c^2 - "
                                         "eta1^2)^-2) of theta1, theta2 (X^r >= 0)")
                break
        sign_factor = co == 1 - DEN**-2
        if any(co == seen for seen in done):  # theta1's and theta2's sign factors are one problem
            continue
        done.append(co)
        # k_c <= 1: k_c^2 - eta1^2 as k_c^2 (1 - (eta1/k_c)^2), no cancellation in arb
        co_a = 1 - (K**2 * (1 - (ETA / K) ** 2)) ** -2 if sign_factor else co
        for sgn in (1, -1):
            d1 = Domain(f"k_c in [0.05, 1], |x_r| <= 0.98 k_c, eta1 = {'+' if sgn > 0 else '-'}k_c sqrt(1 - s), "
                        "s = 1 - eta1^2/k_c^2 in [0.001999, 1] (|eta1| <= 0.999 k_c; k_c^2 - eta1^2 <= 1)",
                        ((k, 0.05, 1.0), (a, -0.98, 0.98), (t, 0.001999, 1.0)),
                        subs={K: k, XR: a * k, Z: sgn * k * sp.sqrt(1 - t) - a * k})
            # equality at k_c = 1, eta1 = 0 (a corner of the box) once X^r >= 0 is factored out
            inside.append(_drop_unused(Problem(f"{lbl}, k_c <= 1, eta1 {'>' if sgn > 0 else '<'}= 0", d1, co_a,
                                               touch=({k: 1, t: 1, a: 0},) if sign_factor else ())))
        for sgn in (1, -1):
            d2 = Domain(f"k_c in [1, 2], |x_r| <= 0.98 k_c, eta1 = {'+' if sgn > 0 else '-'}sqrt(k_c^2 - t), "
                        "t = k_c^2 - eta1^2 in [0.01, 1]",
                        ((k, 1.0, 2.0), (a, -0.98, 0.98), (t, 0.01, 1.0)),
                        subs={K: k, XR: a * k, Z: sgn * sp.sqrt(k**2 - t) - a * k})
            inside.append(_drop_unused(Problem(f"{lbl}, k_c >= 1, k_c^2 - eta1^2 <= 1, "
                                               f"eta1 {'>' if sgn > 0 else '<'}= 0", d2, co)))
        d3 = Domain("outside the condition: k_c in [1.1, 2], |x_r| <= 0.98 k_c, |eta1| <= 0.4 k_c "
                    "(k_c^2 - eta1^2 >= 1.016)", ((k, 1.1, 2.0), (a, -0.98, 0.98), (e, -0.4, 0.4)),
                    subs={K: k, XR: a * k, Z: k * e - a * k})
        outside.append(_drop_unused(Problem(f"{lbl}, k_c^2 - eta1^2 > 1 (refuted)", d3, co)))
    return inside, outside


@certificate("s3_10")
def certify_s3_10(printed):
    """(s3_10) as an identity with (s3_9) as printed is refuted; read as ``V1dot <= (s3_10)`` it holds iff
    ``k_c^2 - eta1^2 <= 1`` (:func:`s3_10_condition`): the problems inside the condition first, then one
    outside it, refuted there (so the identity is refuted too).

    Parameters
    ----------
    printed : object
        The printed (s3_10), or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    inside, outside = s3_10_condition(printed)
    return inside + outside


def _lemma2_problem():
    """Lemma 2 on the TVIBLF slice: ``V1_i/z1^2 - k_c^2/(k_c^2 - eta1^2) <= 0`` (Taylor branch at 0)."""
    from fxtsym_fxttviblf.claims._helpers._certify import blf_problem

    V = _deriv().V
    return blf_problem("Lemma 2: V1_i <= k_c^2 z1^2/(k_c^2 - eta1^2)", V / Z**2 - K**2 / DEN, Z, XR, K, order=2,
                       part=V / Z**2)


@certificate("s3_112")
def certify_s3_112(printed):
    """(s3_10) <= (s3_112) with ``V1_i`` of (s3_2): linear in ``kappa1, theta1, theta2 > 0``; the coefficient
    ``-X`` of ``kappa1`` on the TVIBLF slice, those of the thetas, ``V1_i^r - X^r`` (any ``r > 0``, so all
    ``p_c``, ``q_c``), by Lemma 2 (``t -> t^r`` is increasing on ``t >= 0``); any other coefficient (a
    planted error) at Table I's exponents on the slice.

    Parameters
    ----------
    printed : object
        The printed (s3_112), or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    from fxtsym_fxttviblf.claims._helpers._certify import blf_problem, odd_real

    V = _deriv().V
    X = Z**2 * K**2 / DEN
    r = printed_s3_10() - sp.sympify(printed).xreplace({V1I: V})
    lp = _linear_parts(r, (KAP1, TH1, TH2))
    parts = [(None, r.xreplace({KAP1: 5, TH1: 10, TH2: 20}))] if lp is None else [(None, lp[0]), *lp[1].items()]
    out, lemma2 = [], False
    for c, a in parts:
        if a == 0:
            continue
        if any(sp.expand(a - (V**e - X**e)) == 0 for e in (P, Q)):
            if not lemma2:
                out.append(_lemma2_problem())
                lemma2 = True
            continue
        if sp.expand(a + X) == 0:  # -X = -z1^2 k_c^2/(k_c^2 - eta1^2), z1^2 >= 0: its sign factor
            out.append(blf_problem(f"coefficient of {c}: -z1^2 k_c^2/(k_c^2 - eta1^2), its sign factor "
                                   "-k_c^2/(k_c^2 - eta1^2) (z1^2 >= 0)", -K**2 / DEN, Z, XR, K, kind="lt"))
            continue
        a = odd_real(a.xreplace(PAPER_PQ))
        a = a.xreplace({s: sp.Rational(1, 2) for s in a.free_symbols - {Z, XR, K}})
        out.append(blf_problem(f"coefficient of {c or 1} (p_c = 3, q_c = 99/101)", a, Z, XR, K))
    return out


#: per-axis values V1_i (or x_i) of the sums over the axes
_XS = sp.symbols("x1:5", nonnegative=True)
#: the paper's exponents at which the power-mean coefficients are certified, and the axis counts
_P_VALUES, _Q_VALUES, _N_VALUES = (sp.Integer(3),), (sp.Rational(99, 101),), (2, 3)


def _slice_problems(name, expr, xs, text, root=None):
    """``expr <= 0`` for ``x_i >= 0`` on the slices ``x_m = max_i x_i = 1`` (one slice if ``expr`` is
    symmetric in the ``x_i``; homogeneity proven when certifying), equality corners as touch points.

    With ``root = q < 1`` the other ``x_i`` are ``s_i^(1/q)`` (a bijection of [0, 1]): ``x^q`` has an
    infinite slope at 0, ``s`` a finite one, so the mean-value and monotone-face forms apply there."""
    n = len(xs)
    # nonnegative coordinates: real powers of a ball reaching 0 stay defined
    coords = [sp.Symbol(f"s{i + 1}", nonnegative=True) for i in range(n - 1)]
    symmetric = all(sp.expand(expr.xreplace({xs[i]: xs[-1], xs[-1]: xs[i]}) - expr) == 0 for i in range(n - 1))
    out = []
    for m in ([n - 1] if symmetric else range(n)):
        others = [x for i, x in enumerate(xs) if i != m]
        subs = {xs[m]: sp.Integer(1), **{x: (c if root is None else c ** (1 / root)) for x, c in zip(others, coords)}}
        touch = tuple(pt for pt in ({c: 1 for c in coords}, {c: 0 for c in coords})
                      if sp.simplify(expr.xreplace({xs[m]: 1, **{x: pt[c] for x, c in zip(others, coords)}})) == 0)
        dom = Domain(f"{text}; slice {xs[m]} = max = 1 (homogeneous" + (", symmetric)" if symmetric else ")")
                     + ("" if root is None else f", the others x_i = s_i^(1/{root})"),
                     tuple((c, 0.0, 1.0) for c in coords), subs=subs)
        out.append(Problem(f"{name}, {xs[m]} = 1", dom, expr, cone=tuple(xs), touch=touch))
    return out


def _gain_problems(r, gains, xs, what, fixed_gains):
    """``r <= 0`` over positive ``gains`` and ``x_i >= 0``: a slice problem per coefficient of the gains,
    at the exponents ``_P_VALUES``/``_Q_VALUES`` (gains at ``fixed_gains`` where ``r`` is not linear)."""
    lp = _linear_parts(r, gains)
    parts = [(None, r.xreplace(fixed_gains))] if lp is None else [(None, lp[0]), *lp[1].items()]
    out = []
    for c, a in parts:
        if a == 0 or sp.simplify(a) == 0:
            continue
        for pv in _P_VALUES:
            for qv in _Q_VALUES:
                e = a.xreplace({P: pv, Q: qv})
                if any(e == p.residual for p in out):
                    continue
                root = qv if e.has(xs[0] ** qv) and not e.has(xs[0] ** pv) else None
                out += _slice_problems(f"coefficient of {c or 1}, p_c = {pv}, q_c = {qv}", e, xs,
                                       f"{what}, x_i >= 0, n = {len(xs)}, p_c = {pv}, q_c = {qv}", root)
    return out


def _s3_11_problems(s11, lam1, lam2):
    """(s3_112) summed over n axes <= ``s11`` with the given lambdas, n in ``_N_VALUES``."""
    out = []
    for n in _N_VALUES:
        xs = _XS[:n]
        lhs = CROSS - TH1 * sum(x**P for x in xs) - TH2 * sum(x**Q for x in xs)
        rhs = sp.sympify(s11).xreplace({L1: lam1, L2: lam2}).xreplace({V1: sum(xs), N: n})
        out += _gain_problems(lhs - rhs, (TH1, TH2), xs, "(s3_112) summed <= (s3_11), x_i = V1_i",
                              {TH1: 10, TH2: 20})
    return out


@certificate("s3_11")
def certify_s3_11(printed):
    """(s3_112) summed over the axes <= (s3_11) with (s3_1111): linear in ``theta1, theta2 > 0``, each
    coefficient a power-mean inequality (Lemma 4) at the paper's ``p_c = 3``, ``q_c = 99/101``, ``n = 2, 3``
    axes, on the slice ``max_i V1_i = 1``.

    Parameters
    ----------
    printed : object
        The printed (s3_11), or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_11_problems(printed, PRINTED_S3_1111["lambda1"], PRINTED_S3_1111["lambda2"])


@certificate("s3_1111.lambda1")
def certify_s3_1111_lambda1(printed):
    """(s3_11) with this ``lambda1`` (as :func:`certify_s3_11`).

    Parameters
    ----------
    printed : object
        The printed ``lambda1``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_11_problems(printed_s3_11(), printed, PRINTED_S3_1111["lambda2"])


@certificate("s3_1111.lambda2")
def certify_s3_1111_lambda2(printed):
    """(s3_11) with this ``lambda2`` (as :func:`certify_s3_11`).

    Parameters
    ----------
    printed : object
        The printed ``lambda2``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_11_problems(printed_s3_11(), PRINTED_S3_1111["lambda1"], printed)
