"""Claims of the neural adaptive part: D(Z) (s3_20), (s3_21), the weight law (s3_22) and V3's bounds
(s3_24)-(s3_31), via Lemmas 3-5.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym.claims._helpers import _concat, _conditional, _equal_result, _ev, _exponents, _first_failure, _identity, _ineq_result, _loguni, _signed, lemma3_n1, lemma3_n2, sig
from fxtsym.claims._registry import claim
from fxtsym.claims._symbols import CA, EPS, FX, GX, HW, K4, K5, L5, L6, LL, MDA, N, N1, N2, P, Q, S, SIGMA, V3, W, WH, WHS, WT, Z2, ZWS
from fxtsym.claims.backstepping_v2 import printed_s3_14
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


def printed_s3_20():
    """(s3_20), D_i (the i-th component).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -GX - FX - MDA - CA


@claim("s3_20", section="III", summary="D collects the model terms of (s3_14)",
       printed=printed_s3_20,
       latex=r"D\left( Z \right) =-G_x-F_x-M_x\dot{\alpha}-C_x\alpha={W}^TS\left( Z \right) +\epsilon")
def check_s3_20(printed, ctx: Context) -> Result:
    """D of (s3_20): (s3_32) with ideal weights (W^ = W, W^T S = D - eps) must be (s3_14)'s u plus eps.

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
    # (s3_32) is printed after (s3_20); imported here because nn_theorem imports this module
    from fxtsym.claims.nn_theorem import printed_s3_32

    u32 = printed_s3_32(Z2).subs(WHS, printed - EPS)
    return _identity(u32, printed_s3_14() + EPS, ctx,
                     method="(s3_32) with z := z2, W^ = W and W^T S = D - eps vs (s3_14) + eps",
                     note="the NN law with ideal weights is the model-based law plus the approximation error eps; "
                          "hence V2dot gets + z2^T eps (see s3_33)")


def printed_s3_21(l: int = 3):
    """(s3_21) D_i = W_i^T S_i + eps_i for ``l`` nodes.

    Parameters
    ----------
    l : int, optional
        Nodes of the network.

    Returns
    -------
    sympy.Expr
        ``D_i``.
    """
    w = sp.symbols(f"w_1:{l + 1}", real=True)
    s = sp.symbols(f"s_1:{l + 1}", positive=True)
    return sum(wi * si for wi, si in zip(w, s)) + EPS


@claim("s3_21", section="III", summary="rows of (s3_20)",
       printed=printed_s3_21,
       latex=r"D_i\left( Z_i \right) ={W_i}^TS_i\left( Z_i \right) +\epsilon _i")
def check_s3_21(printed, ctx: Context) -> Result:
    """(s3_21) as the rows of (s3_20)'s W^T S, with W as defined in the text vs W = blockdiag(W_i).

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
    nn, l = 2, 3
    size = min(ctx.samples, 20000)
    Wi, Si, eps = _signed(rng, -2, 2, (size, nn, l)), rng.uniform(0, 1, (size, nn, l)), _signed(rng, -3, 0, (size, nn))
    S = Si.reshape(size, nn * l)
    rows = np.zeros((size, nn, nn * l))  # W = diag[W_1^T, ..., W_n^T] in R^{n x nl}, as printed
    cols = np.zeros((size, nn * l, nn))  # W = blockdiag(W_1, ..., W_n) in R^{nl x n}
    for i in range(nn):
        rows[:, i, i * l:(i + 1) * l] = Wi[:, i]
        cols[:, i * l:(i + 1) * l, i] = Wi[:, i]
    per_axis = np.stack([_ev(printed, {**{f"w_{j + 1}": Wi[:, i, j] for j in range(l)},
                                       **{f"s_{j + 1}": Si[:, i, j] for j in range(l)}, "eps": eps[:, i]})
                         for i in range(nn)], axis=1)
    s = {"sample": np.arange(size, dtype=float)}
    compact = np.einsum("nki,nk->ni", cols, S) + eps
    under = _equal_result(per_axis.reshape(-1), compact.reshape(-1), {"entry": np.arange(2 * size, dtype=float)},
                          method=f"(s3_21) vs rows of W^T S + eps, W = blockdiag(W_i) in R^(nl x n); {size} samples")
    try:
        np.matmul(rows.transpose(0, 2, 1), S[:, :, None])
        without = _equal_result(per_axis.reshape(-1), np.full(2 * size, np.nan), s, method="as printed")
    except ValueError as exc:
        without = Result("fail", "W^T S with W = diag[W_1^T, ..., W_n^T] in R^(n x nl) as printed", None, None,
                         {"n": nn, "l": l}, note=f"W^T S is undefined: ({nn * l} x {nn})(({nn * l}) x 1): {exc}; "
                                                 "W S would be the vector of W_i^T S_i")
    del s
    return _conditional(under, without, condition="W read as blockdiag(W_1, ..., W_n) in R^(nl x n) "
                                                  "(as printed, W in R^(n x nl) and W^T S does not exist)")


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
