"""Claims of V3's fixed-time bound: Lemma 4 over the weights (s3_29), (s3_30) in V3, and its constants
lambda5, lambda6 (s3_31).
"""
from __future__ import annotations

import itertools

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _concat, _conditional, _ev, _exponents, _first_failure, _identity, _ineq_result, _loguni, _signed, lemma3_n1, lemma3_n2
from fxtsym_fxttviblf.claims._symbols import HW, K4, K5, L5, L6, LL, N, N2, P, Q, SIGMA, V3, ZWS
from fxtsym_fxttviblf.claims.nn_adaptation import (P_C, Q_C, _box_problem, _gain_parts, _quadrant_slices, _w_condition, _w_samples,
                                                   lemma3_threshold, printed_s3_24, printed_s3_28)


SP_, SQ_ = sp.Symbol("sum_i_wtw_p", nonnegative=True), sp.Symbol("sum_i_wtw_q", nonnegative=True)


def printed_s3_29_lines():
    """(s3_29) lines 1 and 2 (``2^p_c`` read as ``2^{p_c}``); SP_/SQ_ = sum_i (W~_i^T W~_i)^{p_c / q_c}.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    line1 = -ZWS - K4 * LL ** (1 - P) * SP_ - K5 * N2 * SQ_ + SIGMA
    line2 = (-ZWS - 2**P * K4 * LL ** (1 - P) * (1 / 2**P) * SP_
             - 2**Q * K5 * N2 * (1 / 2**Q) * SQ_ + SIGMA)
    return line1, line2


PRINTED_S3_31 = {"lambda5": 2**P * K4 * LL ** (1 - P) * N ** (1 - P), "lambda6": 2**Q * K5 * N2}


def _wt_groups(ctx: Context) -> dict:
    """Aggregated W~ samples for (s3_29): n = 1..3 axes, l in (1, 2, 4, 8); kinds 1/2 = Lemma 4's equality cases."""
    rng = ctx.rng
    shapes = [(n, l) for n in (1, 2, 3) for l in (1, 2, 4, 8)]
    per = -(-ctx.samples // len(shapes))
    groups = []
    for n, l in shapes:
        wt = _signed(rng, -3, 2, (n, l, per))
        k4, k5 = _loguni(rng, -3, 1, per), _loguni(rng, -3, 1, per)
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = kind == 1, kind == 2
        wt[:, :, A] = rng.choice([-1.0, 1.0], (n, l, A.sum())) * _loguni(rng, 0, 1.5, A.sum())
        k5[A] = k4[A] * 1e-14
        wt[:, :, B] = 0.0
        jj = rng.integers(0, n * l, B.sum())
        flat = wt.reshape(n * l, per)
        flat[jj, np.flatnonzero(B)] = _signed(rng, -3, 0, B.sum())
        k4[B] = k5[B] * 1e-14
        n2 = lemma3_n2(q)
        zws = np.where(kind > 0, 0.0, _signed(rng, -3, 3, per))
        sigma = np.where(kind > 0, 0.0, _loguni(rng, -4, 2, per))
        a = np.abs(wt)
        lhs = -zws - k4 * (a ** (2 * p)).sum((0, 1)) - k5 * n2 * (a ** (2 * q)).sum((0, 1)) + sigma  # (s3_27)
        row = (wt**2).sum(1)  # W~_i^T W~_i
        groups.append({"_lhs": lhs, "_tight": (kind > 0).astype(float), "z2tWtS": zws, "sigma": sigma,
                       "half_wtw": 0.5 * row.sum(0), "sum_i_wtw_p": (row**p).sum(0), "sum_i_wtw_q": (row**q).sum(0),
                       "k4": k4, "k5": k5, "n2": n2, "n": np.full(per, float(n)), "l": np.full(per, float(l)),
                       "p": p, "q": q})
    return _concat(groups)


def _check_s3_29_with(s29, lam5, lam6, ctx: Context) -> Result:
    """(s3_29) with the given lambdas."""
    l1, l2 = printed_s3_29_lines()
    mid = _identity(l1, l2, ctx, method="(s3_29) lines 1 and 2, 2^p_c read as 2^{p_c}")
    s = _wt_groups(ctx)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    chain = _ineq_result(lhs, _ev(s29.subs({L5: lam5, L6: lam6}), s), s,
                         method="(s3_27) second line <= (s3_29) last line, lambda5/6 of (s3_31)", tight=tight,
                         tight_desc="Lemma 4's equality cases: all |w~_ij| equal (p_c), one w~_ij (q_c)")
    return _first_failure([mid, chain], method=chain.method)


def check_s3_31(which: str):
    """(s3_31): (s3_29) with this lambda holds and is sharp.

    Parameters
    ----------
    which : str
        ``'lambda5'`` or ``'lambda6'``.

    Returns
    -------
    callable
        The check ``(printed, ctx) -> Result`` of that constant.
    """
    def check(printed, ctx: Context) -> Result:
        lam = dict(PRINTED_S3_31, **{which: printed})
        return _check_s3_29_with(printed_s3_29(), lam["lambda5"], lam["lambda6"], ctx)
    return check


def printed_s3_29():
    """(s3_29) last line.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -ZWS - L5 * HW**P - L6 * HW**Q + SIGMA


@claim("s3_29", section="III", summary="Lemma 4 over j, then over i",
       printed=printed_s3_29,
       latex=r"\dot{V}_3\le& -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-k_4l^{1-{p_c}}\sum_{i=1}^n{\left( \sum_{j=1}^l{{\tilde{w}_{ij}}^2} \right) ^{p_c}}\\ &-k_5n_2\sum_{i=1}^n{\left( \sum_{j=1}^l{{\tilde{w}_{ij}}^2} \right) ^{q_c}}+\sigma \\ =&-\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-2^p_c k_4l^{1-{p_c}}\frac{1}{2^{p_c}}\sum_{i=1}^n{\left( {\tilde{W}_i}^T\tilde{W}_i \right) ^{p_c}}\\ &-2^q_c k_5n_2\frac{1}{2^{q_c}}\sum_{i=1}^n{\left( {\tilde{W}_i}^T\tilde{W}_i \right) ^{q_c}}+\sigma \\ \le& -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-\lambda _5\left( \frac{1}{2}\sum_{i=1}^n{{\tilde{W}_i}^T\tilde{W}_i} \right) ^{p_c}\\ &-\lambda _6\left( \frac{1}{2}\sum_{i=1}^n{{\tilde{W}_i}^T\tilde{W}_i} \right) ^{q_c}+\sigma")
def check_s3_29(printed, ctx: Context) -> Result:
    """(s3_29): (s3_27) <= last line with (s3_31)'s lambdas (Lemma 4 twice), sharp; middle line identity.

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
    return _check_s3_29_with(printed, PRINTED_S3_31["lambda5"], PRINTED_S3_31["lambda6"], ctx)


def printed_s3_30():
    """(s3_30) right-hand side.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -ZWS - L5 * V3**P - L6 * V3**Q + SIGMA


@claim("s3_30", section="III", summary="V3dot <= ... - lambda5 V3^p - lambda6 V3^q + sigma",
       printed=printed_s3_30,
       latex=r"\dot{V}_3\le -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-\lambda _5 V_3  ^{p_c}-\lambda _6V_3  ^{q_c}+\sigma")
def check_s3_30(printed, ctx: Context) -> Result:
    """(s3_30) = (s3_29) with V3 of (s3_23); and V3dot of (s3_24) <= it under the conditions.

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
    ident = _identity(printed_s3_29().subs(HW, V3), printed, ctx,
                      method="(s3_29) with V3 = 1/2 sum W~_i^T W~_i (s3_23)")
    if ident.status != "pass":
        return ident
    # the whole V3 chain against the true V3dot, aggregated over (i, j) per sample
    rng = ctx.rng
    groups = []
    for n, l in ((1, 1), (1, 3), (2, 2), (3, 4)):
        per = -(-ctx.samples // 4)
        ws = [_w_samples(ctx, per, q_range=(0.5, 1.0)) for _ in range(n * l)]
        positive = rng.random(per) < 0.4  # rows where every weight satisfies W > 0, W^ >= 0
        for w in ws:
            w["w"][positive], w["w_hat"][positive] = np.abs(w["w"][positive]), np.abs(w["w_hat"][positive])
        p, q, k4, k5 = ws[0]["p"], ws[0]["q"], ws[0]["k4"], ws[0]["k5"]
        comp = [dict(w, p=p, q=q, k4=k4, k5=k5, n1=lemma3_n1(q), n2=lemma3_n2(q)) for w in ws]
        z2 = [_signed(rng, -3, 1, per) for _ in range(n)]
        for c_, w in enumerate(comp):
            w["z2"] = z2[c_ // l]
        groups.append({
            "_lhs": sum(_ev(printed_s3_24(), w) for w in comp),
            "_cond": np.all([_w_condition(w) for w in comp], axis=0).astype(float),
            "z2tWtS": sum((w["w"] - w["w_hat"]) * w["s"] * w["z2"] for w in comp),
            "V3": sum(0.5 * (w["w"] - w["w_hat"]) ** 2 for w in comp),
            "sigma": sum(_ev(printed_s3_28(), w) for w in comp), "k4": k4, "k5": k5, "n2": lemma3_n2(q),
            "n": np.full(per, float(n)), "l": np.full(per, float(l)), "p": p, "q": q})
    s = _concat(groups)
    lhs, cond = s.pop("_lhs"), s.pop("_cond") > 0
    rhs = _ev(printed.subs({L5: PRINTED_S3_31["lambda5"], L6: PRINTED_S3_31["lambda6"]}), s)
    sub = lambda m: {k: v[m] for k, v in s.items()}  # noqa: E731
    under = _ineq_result(lhs[cond], rhs[cond], sub(cond), method="V3dot of (s3_24) <= (s3_30), W > 0, W^ >= 0")
    without = _ineq_result(lhs[~cond], rhs[~cond], sub(~cond), method="V3dot of (s3_24) <= (s3_30) otherwise")
    return _conditional(under, without, condition="the conditions of (s3_25), (s3_26): W > 0, W^ >= 0, "
                        f"q_c >= {lemma3_threshold():.5f}", note=ident.method)


@claim("s3_31.lambda5", section="III", summary="lambda5",
       printed=PRINTED_S3_31["lambda5"],
       latex=r"&\lambda _5=2^{p_c}k_4l^{1-{p_c}}n^{1-{p_c}}")
def check_s3_31_lambda5(printed, ctx: Context) -> Result:
    """Check (s3_31.lambda5): lambda5.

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
    return check_s3_31("lambda5")(printed, ctx)


@claim("s3_31.lambda6", section="III", summary="lambda6",
       printed=PRINTED_S3_31["lambda6"],
       latex=r"&\lambda _6=2^{q_c}k_5n_2")
def check_s3_31_lambda6(printed, ctx: Context) -> Result:
    """Check (s3_31.lambda6): lambda6.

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
    return check_s3_31("lambda6")(printed, ctx)


# ---------------------------------------------------------------- certificates (issue 11)

#: (n, l) certified for the Lemma 4 chains: (s3_29) depends on them through n l only
_NL = ((1, 2), (1, 3), (2, 2))


def _even_orthant(r, syms) -> bool:
    """Whether ``r`` is even in each of ``syms`` (symbolically): then the orthant ``syms >= 0`` covers all."""
    return all(sp.expand(r.xreplace({x: -x}) - r) == 0 for x in syms)


def _s3_29_problems(bound, lam5, lam6):
    """(s3_27) second line <= ``bound`` (lambda5, lambda6 given) for the ``(n, l)`` of :data:`_NL`."""
    n2 = lemma3_n2(Q_C)
    out = []
    for n, l in _NL:
        wt = sp.symbols(f"wt_1:{n * l + 1}", real=True)
        lhs = -ZWS - K4 * sum(sp.Abs(x) ** (2 * P) for x in wt) - K5 * N2 * sum(sp.Abs(x) ** (2 * Q) for x in wt) + SIGMA
        rhs = sp.sympify(bound).xreplace({L5: lam5, L6: lam6}).xreplace(
            {HW: sum(x**2 for x in wt) / 2, N: n, LL: l})
        r = (lhs - rhs).xreplace({P: P_C, Q: Q_C, N2: n2})
        text = f"W~ real, n = {n}, l = {l}, p_c = 3, q_c = 99/101, n2 of q_c"
        parts = _gain_parts(r, (K4, K5))
        if parts is None or not all(_even_orthant(pt, wt) for pt in parts.values()):
            out.append(_box_problem(f"n = {n}, l = {l}", r, text, fixed={N2: n2}))
            continue
        for g, part in parts.items():
            out += _quadrant_slices(f"n = {n}, l = {l}, {g} part", part, wt, touch_all=g == K4,
                                    text=text + f"; residual = k4 A + k5 B (symbolic), even in each w~_ij: "
                                    f"orthant w~ >= 0, part of {g}")
    return out


@certificate("s3_29")
def certify_s3_29(printed):
    """(s3_29): (s3_27)'s second line <= the last line with (s3_31)'s lambdas (Lemma 4 over j, then i) at the
    paper's exponents, ``n l = 2, 3, 4``: split by the gains (symbolic), even in each ``w~_ij``, each part on
    the orthant's slices ``max |w~_ij| = 1`` (equality where all ``|w~_ij|`` are equal: second-order form).

    Parameters
    ----------
    printed : object
        The printed last line, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_29_problems(printed, PRINTED_S3_31["lambda5"], PRINTED_S3_31["lambda6"])


@certificate("s3_31.lambda5")
def certify_s3_31_lambda5(printed):
    """(s3_31.lambda5): (s3_29) with this lambda5 (and the printed lambda6), as :func:`certify_s3_29`.

    Parameters
    ----------
    printed : object
        The printed lambda5, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_29_problems(printed_s3_29(), printed, PRINTED_S3_31["lambda6"])


@certificate("s3_31.lambda6")
def certify_s3_31_lambda6(printed):
    """(s3_31.lambda6): (s3_29) with this lambda6 (and the printed lambda5), as :func:`certify_s3_29`.

    Parameters
    ----------
    printed : object
        The printed lambda6, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_29_problems(printed_s3_29(), PRINTED_S3_31["lambda5"], printed)


@certificate("s3_30")
def certify_s3_30(printed):
    """(s3_30): = (s3_29) with ``V3 = 1/2 sum W~^T W~`` (identity, symbolic), and the whole chain V3dot of
    (s3_24) <= (s3_30) (sigma of (s3_28), lambdas of (s3_31)) under ``W >= 0, W^ >= 0`` at the paper's
    exponents for ``n l = 1, 2``: split by the gains, each part on the slices of the orthant of
    ``(W_ij, W^_ij)``.

    Parameters
    ----------
    printed : object
        The printed right-hand side, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    from fxtsym_fxttviblf.claims._symbols import N1, S, W, WH, Z2

    out = [_box_problem("(s3_29) with V3", printed_s3_29().xreplace({HW: V3}) - printed,
                        "symbols of (s3_29), p_c = 3, q_c = 99/101", kind="eq", tol=1e-12, fixed={P: P_C, Q: Q_C})]
    n1, n2 = lemma3_n1(Q_C), lemma3_n2(Q_C)
    for n, l in ((1, 1), (1, 2)):
        m = n * l
        ws, whs = sp.symbols(f"w_1:{m + 1}", real=True), sp.symbols(f"wh_1:{m + 1}", real=True)
        ss, zs = sp.symbols(f"s_1:{m + 1}", positive=True), sp.symbols(f"zz_1:{m + 1}", real=True)
        one = [{W: w, WH: wh, S: s_, Z2: z} for w, wh, s_, z in zip(ws, whs, ss, zs)]
        lhs = sum(printed_s3_24().xreplace(d) for d in one)
        rhs = sp.sympify(printed).xreplace({L5: PRINTED_S3_31["lambda5"], L6: PRINTED_S3_31["lambda6"]}).xreplace({
            V3: sum((w - wh) ** 2 for w, wh in zip(ws, whs)) / 2, SIGMA: sum(printed_s3_28().xreplace(d) for d in one),
            ZWS: sum((w - wh) * s_ * z for w, wh, s_, z in zip(ws, whs, ss, zs)), N: n, LL: l})
        r = (lhs - rhs).xreplace({P: P_C, Q: Q_C, N1: n1, N2: n2})
        text = f"W >= 0, W^ >= 0 (the conditions), n = {n}, l = {l}, p_c = 3, q_c = 99/101"
        parts = _gain_parts(r, (K4, K5))
        if parts is None:
            out.append(_box_problem(f"n = {n}, l = {l}", r, text,
                                    ranges={**{w: (0.0, 1.0) for w in ws}, **{w: (0.0, 1.0) for w in whs}}))
            continue
        for g, part in parts.items():
            # equality of the k4 part where each weight has W = 0 or W^ = 0 (Lemma 5's equality cases) and all
            # |W~| are equal (Lemma 4's)
            eqs = [{x: v for w, wh, b in zip(ws, whs, bits) for x, v in ((w, b), (wh, 1 - b))}
                   for bits in itertools.product((0, 1), repeat=m)] if g == K4 else []
            out += _quadrant_slices(f"n = {n}, l = {l}, {g} part", part, ws + whs, touch=tuple(eqs),
                                    text=text + f"; residual = k4 A + k5 B (symbolic), part of {g}")
    return out
