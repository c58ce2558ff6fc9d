"""Claims of the weight law (s3_22) and V3dot's first bounds (s3_24)-(s3_28), via Lemmas 3 and 5.

The (i, j)-component samplers and Lemma 3's threshold on q_c defined here are shared with
:mod:`.nn_v3_bound`.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym.claims._helpers import _conditional, _ev, _exponents, _first_failure, _identity, _ineq_result, _loguni, _signed, lemma3_n1, lemma3_n2, sig
from fxtsym.claims._registry import claim
from fxtsym.claims._symbols import K4, K5, N1, N2, P, Q, S, SIGMA, W, WH, WT, Z2
from fxtsym.verify import Context, Result, inequality


def printed_s3_22():
    """(s3_22) dW^_ij/dt (Remark 3's sign-preserving powers).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return S * Z2 - K4 * sig(WH, 2 * P - 1) - K5 * sig(WH, 2 * Q - 1)


def printed_s3_24_lines():
    """(s3_24) first and second lines, the (i, j) summand.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    return (-WT * printed_s3_22(), WT * (-S * Z2 + K4 * sig(WH, 2 * P - 1) + K5 * sig(WH, 2 * Q - 1)))


def printed_s3_27_line1():
    """(s3_27) first line, (i, j) summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return (-WT * S * Z2 + K4 * (sp.Abs(W) ** (2 * P) - sp.Abs(WT) ** (2 * P))
            + K5 * (N1 * sp.Abs(W) ** (2 * Q) - N2 * sp.Abs(WT) ** (2 * Q)))


def _w_samples(ctx: Context, n: int, *, q_range=(0.05, 0.95)) -> dict:
    """(i, j)-component samples: W, W^ real (log-uniform magnitudes, both signs), S in (0, 1], gains, exponents."""
    rng = ctx.rng
    w, wh = _signed(rng, -3, 2, n), _signed(rng, -3, 2, n)
    near = rng.random(n) < 0.25
    wh[near] = w[near] * rng.uniform(-2, 2, near.sum())
    p, q = _exponents(rng, n, q_range)
    integer = rng.random(n) < 0.3
    p = np.where(integer, rng.integers(2, 5, n).astype(float), p)  # 2p-1 odd integers (Lemma 5's hypothesis)
    return {"w": w, "w_hat": wh, "s": rng.uniform(1e-6, 1.0, n), "z2": _signed(rng, -3, 1, n),
            "k4": _loguni(rng, -3, 1, n), "k5": _loguni(rng, -3, 1, n), "p": p, "q": q}


def _w_samples_n12(ctx: Context, n: int) -> dict:
    """:func:`_w_samples` with arbitrary Lemma 3 constants n1, n2 (for identities in them)."""
    return dict(_w_samples(ctx, n), n1=_loguni(ctx.rng, -2, 0, n), n2=_loguni(ctx.rng, -3, 0, n))


@lru_cache(maxsize=1)
def lemma3_threshold() -> float:
    """Smallest q_c in (1/2, 1) from which (s3_25) with n1, n2 of q_c (as printed) holds for all W, W^.

    Both sides are homogeneous of degree 2q_c in (W, W^) and odd-symmetric, so W = 1 and a scan of t = W^
    suffice; bisection on q_c of max_t (lhs - rhs).

    Returns
    -------
    float
    """
    from scipy.optimize import brentq

    t = np.concatenate([-np.logspace(-12, 4, 30000)[::-1], [0.0], np.logspace(-12, 4, 30000)])

    def worst(q):
        lhs = (1 - t) * np.sign(t) * np.abs(t) ** (2 * q - 1)
        rhs = lemma3_n1(q) - lemma3_n2(q) * np.abs(1 - t) ** (2 * q)
        return float((lhs - rhs).max())

    return float(brentq(worst, 0.5 + 1e-9, 0.75, xtol=1e-10))


def _w_condition(s: dict) -> np.ndarray:
    """W > 0, W^ >= 0 and q_c above the (s3_25) threshold."""
    return (s["w"] > 0) & (s["w_hat"] >= 0) & (s["q"] >= lemma3_threshold())


def printed_s3_24():
    """(s3_24) third line, the (i, j) summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -WT * S * Z2 + K4 * WT * sig(WH, 2 * P - 1) + K5 * WT * sig(WH, 2 * Q - 1)


@claim("s3_24", section="III", summary="V3dot along (s3_22), W constant",
       printed=printed_s3_24,
       latex=r"\dot{V}_3&=-\sum_{i=1}^n{{\tilde{W}_i}^T\dot{\hat{W}}_{i}} \\ &=\sum_{i=1}^n{{\tilde{W}_{i}}^T\left(- S_{i}\left( Z \right) z_{2_i}+k_4{\hat{W}_{i}}^{2p_c-1}+k_5{\hat{W}_{i}}^{2q_c-1} \right)} \\ &=\sum_{i=1}^n{-{\tilde{W}_{i}}^TS_{i}\left( Z \right) z_{2_i}+}k_4\sum_{i=1}^n{{\tilde{W}_{i}}^T{\hat{W}_{i}}^{2p_c-1}+k_5\sum_{i=1}^n{{\tilde{W}_{i}}^T{\hat{W}_{i}}^{2q_c-1}}}")
def check_s3_24(printed, ctx: Context) -> Result:
    """(s3_24), all three lines, against SymPy's d/dt (1/2 W~^2) along (s3_22) with W constant.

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
    ref = sp.diff((W - WH) ** 2 / 2, WH) * printed_s3_22()  # W constant: dV3/dt = dV3/dW^ * dW^/dt
    l1, l2 = printed_s3_24_lines()
    parts = [_identity(x, ref, ctx, method=f"(s3_24) line {k} vs SymPy d/dt(1/2 W~^2) along (s3_22)",
                       sampler=lambda c, n: _w_samples(c, n)) for k, x in ((1, l1), (2, l2), (3, printed))]
    return _first_failure(parts, method=parts[-1].method,
                          note="W^^{2p-1} etc. as sign(W^)|W^|^r (Remark 3) = the real odd-ratio power")


def printed_s3_25():
    """Right-hand side of (s3_25); its left-hand side is W~ W^^{2q_c-1}.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return N1 * sp.Abs(W) ** (2 * Q) - N2 * sp.Abs(WT) ** (2 * Q)


@claim("s3_25", section="III", summary="Lemma 3 with exponent 2q_c - 1",
       printed=printed_s3_25,
       latex=r"{\tilde{W}_{i}}{\hat{W}_{i}}^{2q_c-1}\le n_1W_{i}^{2q_c}-n_2\tilde{W}_{i}^{2q_c}")
def check_s3_25(printed, ctx: Context) -> Result:
    """(s3_25) with n1, n2 of q_c (as printed) and of 2q_c-1; conditional on q_c >= threshold.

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
    s = _w_samples(ctx, ctx.samples, q_range=(0.5, 1.0))
    rng = ctx.rng
    qs = lemma3_threshold()
    near = rng.random(s["q"].size) < 0.2  # around the worst ratio W^/W ~ 0.02-0.05 for q_c near 1/2
    s["q"][near] = rng.uniform(0.5, qs, near.sum())
    s["w_hat"][near] = s["w"][near] * rng.uniform(0.001, 0.08, near.sum())
    lhs = (s["w"] - s["w_hat"]) * np.sign(s["w_hat"]) * np.abs(s["w_hat"]) ** (2 * s["q"] - 1)
    res = {}
    for name, arg in (("q_c", s["q"]), ("2q_c-1", 2 * s["q"] - 1)):
        ss = dict(s, n1=lemma3_n1(arg), n2=lemma3_n2(arg))
        res[name] = (_ev(printed, ss), ss)
    rhs, ss = res["q_c"]
    ok = s["q"] >= qs
    sub = lambda m: {k: v[m] for k, v in ss.items()}  # noqa: E731
    under = _ineq_result(lhs[ok], rhs[ok], sub(ok), method="(s3_25), n1, n2 of q_c (Lemma 3 as printed)")
    without = _ineq_result(lhs[~ok], rhs[~ok], sub(~ok), method="(s3_25), n1, n2 of q_c, q_c < threshold",
                           corrected="n_1, n_2 evaluated at 2q_c-1 (Lemma 3 applied with exponent 2q_c-1)")
    rhs_b, sb = res["2q_c-1"]
    alt = _ineq_result(lhs, rhs_b, sb, method="")
    return _conditional(under, without,
                        condition=f"q_c >= {qs:.5f} (threshold by bisection; the paper's q_c = 99/101 satisfies it)",
                        note=(f"with n1, n2 evaluated at 2q_c-1 (Lemma 3 applied with its own exponent) it holds "
                              f"for all 1/2 < q_c < 1: {alt.status} on {lhs.size} samples; not sharp (Lemma 3 is not)"))


def printed_s3_26():
    """Right-hand side of (s3_26); its left-hand side is W~ W^^{2p_c-1} = W~ (W - W~)^{2p_c-1}.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return sp.Abs(W) ** (2 * P) - sp.Abs(WT) ** (2 * P)


@claim("s3_26", section="III", summary="Lemma 5 with exponent 2p_c - 1",
       printed=printed_s3_26,
       latex=r"\tilde{W}_{i}{\hat{W}_{i}}^{2p_c-1}&=\tilde{W}_{i}\left( W_i-\tilde{W}_{i} \right) ^{2p_c-1} \\ &\le W_i^{2p_c}-\tilde{W_i}^{2p_c}")
def check_s3_26(printed, ctx: Context) -> Result:
    """(s3_26) (Lemma 5 with exponent 2p_c-1): conditional on W > 0, W^ >= 0.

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
    s = _w_samples(ctx, ctx.samples)
    rng = ctx.rng
    tight = rng.random(s["w"].size) < 0.15  # W -> 0+ with W^ > 0: Lemma 5's equality limit
    s["w_hat"][tight] = _loguni(rng, -2, 2, tight.sum())
    s["w"][tight] = s["w_hat"][tight] * 1e-12
    wt = s["w"] - s["w_hat"]
    lhs = wt * np.sign(s["w"] - wt) * np.abs(s["w"] - wt) ** (2 * s["p"] - 1)  # W~ (W - W~)^{2p-1}
    rhs = _ev(printed, s)
    cond = (s["w"] > 0) & (s["w_hat"] >= 0)
    sub = lambda m: {k: v[m] for k, v in s.items()}  # noqa: E731
    under = _ineq_result(lhs[cond], rhs[cond], sub(cond), tight=tight[cond], tight_desc="W -> 0+, W^ > 0",
                         method="(s3_26), W > 0 and W^ >= 0")
    without = _ineq_result(lhs[~cond], rhs[~cond], sub(~cond), method="(s3_26), W <= 0 or W^ < 0")
    same_sign = (s["w"] * s["w_hat"] >= 0) & ~cond
    also = inequality(lhs[same_sign], rhs[same_sign], sub(same_sign))
    return _conditional(under, without, condition="W_i > 0 and W^_i >= 0 elementwise (Lemma 5: a = W > 0, b = W~ < W)",
                        note=(f"by odd symmetry it also holds for W < 0, W^ <= 0 (worst rel violation "
                              f"{also.max_rel:.1g}); the paper gets W^ >= 0 from Lemma 6, but Lemma 6 needs a "
                              "positive forcing and (s3_22)'s forcing S z2 is negative whenever z2 < 0: "
                              "from W^ = 0, dW^/dt = S z2 < 0 leaves [0, inf)"))


def printed_s3_27():
    """(s3_27) second line, (i, j) summand (sigma: its (i, j) share, symbol).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -WT * S * Z2 - K4 * sp.Abs(WT) ** (2 * P) - K5 * N2 * sp.Abs(WT) ** (2 * Q) + SIGMA


@claim("s3_27", section="III", summary="V3dot bound from (s3_25), (s3_26)",
       printed=printed_s3_27,
       latex=r"\dot{V}_3\le& -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}+}k_4\sum_{i=1}^n{\sum_{j=1}^l{\left( {w_{ij}}^{2p_c}-{\tilde{w}_{ij}}^{2p_c} \right)}}\\ &+k_5\sum_{i=1}^n{\sum_{j=1}^l{\left( n_1{w_{ij}}^{2q_c}-n_2{\tilde{w}_{ij}}^{2q_c} \right)}} \\ =&-\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-k_4\sum_{i=1}^n{\sum_{j=1}^l{{\tilde{w}_{ij}}^{2p_c}}}\\ &-k_5n_2\sum_{i=1}^n{\sum_{j=1}^l{{\tilde{w}_{ij}}^{2q_c}}}+\sigma")
def check_s3_27(printed, ctx: Context) -> Result:
    """(s3_27): first line = second (with (s3_28)); the bound of (s3_24) under (s3_25)/(s3_26)'s conditions.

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
    ident = _identity(printed_s3_27_line1(), printed.subs(SIGMA, printed_s3_28()), ctx,
                      method="(s3_27) first line = second line with sigma of (s3_28)",
                      sampler=_w_samples_n12)
    if ident.status != "pass":
        return ident
    s = _w_samples(ctx, ctx.samples, q_range=(0.5, 1.0))
    s.update(n1=lemma3_n1(s["q"]), n2=lemma3_n2(s["q"]))
    lhs, rhs = _ev(printed_s3_24(), s), _ev(printed.subs(SIGMA, printed_s3_28()), s)
    cond = _w_condition(s)
    sub = lambda m: {k: v[m] for k, v in s.items()}  # noqa: E731
    under = _ineq_result(lhs[cond], rhs[cond], sub(cond), method="(s3_24) <= (s3_27), (i, j) summands, W > 0, W^ >= 0")
    without = _ineq_result(lhs[~cond], rhs[~cond], sub(~cond), method="(s3_24) <= (s3_27) otherwise")
    return _conditional(under, without, condition="the conditions of (s3_25) and (s3_26): W > 0, W^ >= 0, "
                        f"q_c >= {lemma3_threshold():.5f}", note="first line = second line: " + ident.method)


def printed_s3_28():
    """(s3_28) sigma, (i, j) summand.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return K4 * sp.Abs(W) ** (2 * P) + K5 * N1 * sp.Abs(W) ** (2 * Q)


@claim("s3_28", section="III", summary="sigma",
       printed=printed_s3_28,
       latex=r"\sigma =k_4\sum_{i=1}^n{\sum_{j=1}^l{{w_{ij}}^{2p_c}}}+k_5n_1\sum_{i=1}^n{\sum_{j=1}^l{{w_{ij}}^{2q_c}}}")
def check_s3_28(printed, ctx: Context) -> Result:
    """(s3_28): with this sigma, (s3_27)'s first line equals its second.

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
    return _identity(printed_s3_27_line1(), printed_s3_27().subs(SIGMA, printed), ctx,
                     method="(s3_27) first line = second line with this sigma",
                     sampler=_w_samples_n12)
