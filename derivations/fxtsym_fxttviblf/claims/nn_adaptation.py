"""Claims of the weight law (s3_22) and V3dot's first bounds (s3_24)-(s3_28), via Lemmas 3 and 5.

The (i, j)-component samplers and Lemma 3's threshold on q_c defined here are shared with
:mod:`.nn_v3_bound`.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, inequality
from fxtsym_fxttviblf.claims._helpers import _conditional, _ev, _exponents, _first_failure, _identity, _ineq_result, _loguni, _signed, lemma3_n1, lemma3_n2, sig
from fxtsym_fxttviblf.claims._symbols import K4, K5, N1, N2, P, Q, S, SIGMA, W, WH, WT, Z2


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


# ---------------------------------------------------------------- certificates (issue 11)

#: the paper's exponents (Table I), exact
P_C, Q_C = sp.Integer(3), sp.Rational(99, 101)


def _quadrant_slices(name, residual, syms, *, text, touch_all=False, touch=()):
    """Slices ``x_k = max_i x_i = 1`` (the others in [0, 1]) of the closed orthant ``x_i >= 0``: every ray
    of the orthant meets one of them (the residual is positively homogeneous in ``syms``, proven when
    certifying); one slice if the residual is symmetric in ``syms`` (checked), else one per index.
    ``touch_all``: equality where all ``x_i`` are equal (the slice's corner ``x = 1``); ``touch``: other
    equality points (``symbol -> number``, with max 1), used on the slices through them."""
    # on the orthant, |x| = x and the odd-ratio power sign(x)|x|^r = x^r (r > 0; 0 at x = 0 either way): the
    # second-order form then needs no DiracDelta
    nonneg = {x: sp.Symbol(x.name, nonnegative=True) if touch_all or touch else x for x in syms}
    r = sp.sympify(residual).xreplace(nonneg)
    r = r.xreplace({sp.sign(x): sp.Integer(1) for x in nonneg.values() if x.is_nonnegative})
    touch = [{nonneg.get(k, k): v for k, v in pt.items()} for pt in touch]
    syms = list(nonneg.values())
    symmetric = all(sp.expand(r.xreplace({syms[i]: syms[-1], syms[-1]: syms[i]}) - r) == 0
                    for i in range(len(syms) - 1))
    # nonnegative coordinates: a ball [0, h] may reach below 0 by rounding, and a real power of it is then
    # clamped at 0 instead of undefined
    coords = [sp.Symbol(f"s{i + 1}", nonnegative=True) for i in range(len(syms) - 1)]
    out = []
    for m in ([len(syms) - 1] if symmetric else range(len(syms))):
        others = [x for i, x in enumerate(syms) if i != m]
        subs = {syms[m]: sp.Integer(1), **dict(zip(others, coords))}
        dom = Domain(text + f"; slice {syms[m]} = max = 1, the others in [0, 1]"
                     + (" (symmetric in them)" if symmetric else ""), tuple((c, 0.0, 1.0) for c in coords),
                     subs=subs)
        pts = [{c: 1 for c in coords}] if touch_all and coords else []
        pts += [{c: pt[x] for x, c in zip(others, coords)} for pt in touch if pt.get(syms[m]) == 1]
        out.append(Problem(f"{name}, {syms[m]} = 1", dom, r, cone=tuple(syms), touch=tuple(pts)))
    return out


def _gain_parts(residual, gains):
    """``{g: part_g}`` with ``residual = sum_g g part_g`` and no part depending on a gain (checked
    symbolically), or ``None``. The gains range over ``(0, inf)`` independently, so the claim holds iff every
    part is ``<= 0``: a part positive somewhere, with its gain large and the others small, violates it."""
    r = sp.sympify(residual)
    parts = {g: sp.diff(r, g) for g in gains}
    if any(p.free_symbols & set(gains) for p in parts.values()):
        return None
    rest = sp.expand(r - sum(g * p for g, p in parts.items()))
    return parts if rest == 0 else None


def _box_problem(name, residual, text, *, ranges=None, kind="le", tol=0.0, fixed=None, scale=sp.Integer(1)):
    """A problem over a bounded box of the residual's own symbols: ``[0, 1]`` for nonnegative ones, ``[-1, 1]``
    otherwise (or ``ranges[symbol]``)."""
    fixed = dict(fixed or {})
    r = sp.sympify(residual).xreplace(fixed)
    ranges = dict(ranges or {})
    syms = sorted(r.free_symbols | sp.sympify(scale).free_symbols, key=str)
    coords = tuple((s, *ranges.get(s, (0.0, 1.0) if s.is_nonnegative else (-1.0, 1.0))) for s in syms)
    lo_hi = ", ".join(f"{s} in [{a:g}, {b:g}]" for s, a, b in coords)
    return Problem(name, Domain(f"{text}; bounded part {lo_hi}" if coords else text, coords), r, kind, tol,
                   sp.sympify(scale).xreplace(fixed))


def _s3_25_residual(printed, q):
    """lhs - rhs of (s3_25) with Lemma 3's n1, n2 of ``q`` (a number or a symbol) as printed."""
    r = WT * sig(WH, 2 * Q - 1) - sp.sympify(printed).xreplace({N1: lemma3_n1(Q), N2: lemma3_n2(Q)})
    return r.xreplace({Q: q})


def _homogeneous(expr, syms, degree) -> bool:
    """``expr(l x) = l^degree expr(x)`` for ``l > 0``, symbolically."""
    lam = sp.Symbol("lambda_h", positive=True)
    scaled = sp.sympify(expr).xreplace({s: lam * s for s in syms})
    scaled = scaled.replace(lambda e: isinstance(e, sp.Abs), lambda e: sp.Abs(sp.factor_terms(e.args[0])))
    d = sp.expand(sp.expand_power_base(scaled, force=True) - lam**degree * expr)
    return d == 0


@lru_cache(maxsize=1)
def lemma3_threshold_bracket() -> tuple:
    """A bracket ``(q_lo, q_hi)`` (rationals, width 2-3e-4) of :func:`lemma3_threshold` and a point of
    violation at ``q_lo`` on the slice ``W = 1`` (``W^ = t0``): the certificate of (s3_25) proves, in arb,
    the violation at ``q_lo`` and the claim for all ``q_c`` in ``[q_hi, 99/101]``.

    Returns
    -------
    tuple
        ``(q_lo, q_hi, t0)`` as SymPy rationals.
    """
    qs = lemma3_threshold()
    q_lo = sp.Rational(int(np.floor(qs * 1e4)) - 1, 10**4)
    q_hi = sp.Rational(int(np.ceil(qs * 1e4)) + 1, 10**4)
    t = np.linspace(1e-3, 0.2, 200001)
    q = float(q_lo)
    r = (1 - t) * t ** (2 * q - 1) - (lemma3_n1(q) - lemma3_n2(q) * (1 - t) ** (2 * q))
    return q_lo, q_hi, sp.Rational(int(round(t[int(np.argmax(r))] * 1e6)), 10**6)


@certificate("s3_25")
def certify_s3_25(printed):
    """(s3_25) with n1, n2 of q_c (as printed), for all real ``W, W^`` (odd-ratio powers): at the paper's
    ``q_c = 99/101`` on the four ray slices (homogeneous of degree ``2 q_c``); the condition of the sampler
    (``q_c`` above a threshold) as a certified bracket ``[q_lo, q_hi]`` of the threshold: violated at
    ``q_lo`` (a point, in arb) and holding for every ``q_c`` in ``[q_hi, 99/101]`` (``q_c`` a coordinate of
    the slices; homogeneity of degree ``2 q_c`` proven symbolically here, else a bounded box).

    Parameters
    ----------
    printed : object
        The printed right-hand side, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    from fxtsym_fxttviblf.claims.inequality_lemmas import _ray_slices

    out = _ray_slices("q_c = 99/101", _s3_25_residual(printed, Q_C), W, WH,
                      text="W, W^ real (odd-ratio powers), n1, n2 of q_c (Lemma 3), q_c = 99/101")
    q_lo, q_hi, t0 = lemma3_threshold_bracket()
    qc, t = coord("q_c"), coord("t")
    rq = _s3_25_residual(printed, qc)
    text = f"W, W^ real, n1, n2 of q_c, q_c in [{q_hi}, 99/101] (above the threshold's bracket)"
    if _homogeneous(rq, (W, WH), 2 * qc):
        for fix, free, val in ((W, WH, 1), (W, WH, -1), (WH, W, 1), (WH, W, -1)):
            out.append(Problem(f"q_c in [{q_hi}, 99/101], {fix} = {val}",
                               Domain(text + f"; homogeneous of degree 2 q_c in (W, W^) (symbolic): slice "
                                      f"{fix} = {val}, |{free}| <= 1", ((qc, float(q_hi), float(Q_C)), (t, -1.0, 1.0)),
                                      subs={fix: sp.Integer(val), free: t}), rq))
    else:
        out.append(_box_problem(f"q_c in [{q_hi}, 99/101]", rq, text, ranges={qc: (float(q_hi), float(Q_C)),
                                                                             W: (-2.0, 2.0), WH: (-2.0, 2.0)}))
    viol = -_s3_25_residual(printed, q_lo).xreplace({W: 1, WH: t0})
    out.append(Problem(f"q_c = {q_lo} violates it (the threshold is above {q_lo})",
                       Domain(f"the point q_c = {q_lo}, W = 1, W^ = {t0}: lhs - rhs > 0 there", ((t, 0.0, 0.0),)),
                       viol, kind="lt"))
    return out


@certificate("s3_26")
def certify_s3_26(printed):
    """(s3_26) (Lemma 5 with exponent 2p_c - 1) under its condition ``W > 0, W^ >= 0``, at the paper's
    ``p_c = 3`` and at ``p_c = 2``: the closed quadrant's slices ``W = 1`` and ``W^ = 1`` (homogeneous of
    degree ``2 p_c``; equality on the face ``W = 0``).

    Parameters
    ----------
    printed : object
        The printed right-hand side, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    out = []
    for p in (P_C, sp.Integer(2)):
        r = (WT * sig(WH, 2 * P - 1) - sp.sympify(printed)).xreplace({P: p})
        out += _quadrant_slices(f"p_c = {p}", r, (W, WH), text=f"W >= 0, W^ >= 0 (the condition), p_c = {p}")
    return out


def _s3_27_problems(residual, name, text):
    """(s3_27)-type residual at the paper's exponents: split by the gains k4, k5 (each part on the quadrant
    slices), else one bounded box."""
    r = residual.xreplace({P: P_C, Q: Q_C, N1: lemma3_n1(Q_C), N2: lemma3_n2(Q_C)})
    parts = _gain_parts(r, (K4, K5))
    if parts is None:
        return [_box_problem(name, r, text, ranges={W: (0.0, 1.0), WH: (0.0, 1.0)})]
    return [pr for g, part in parts.items()
            for pr in _quadrant_slices(f"{name}, {g} part", part, (W, WH),
                                       text=text + f"; residual = k4 A + k5 B (symbolic): part of {g}")]


@certificate("s3_27")
def certify_s3_27(printed):
    """(s3_27): first line = second with sigma of (s3_28) (symbolic), and (s3_24) <= (s3_27) under the
    conditions ``W > 0, W^ >= 0`` at the paper's ``p_c = 3, q_c = 99/101`` (above (s3_25)'s threshold):
    the residual is ``k4 A + k5 B`` (symbolic), each part on the quadrant slices of ``(W, W^)``.

    Parameters
    ----------
    printed : object
        The printed second line, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    bound = sp.sympify(printed).xreplace({SIGMA: printed_s3_28()})
    ident = _box_problem("line 1 = line 2", printed_s3_27_line1() - bound,
                         "W, W^, S, z2 real, gains, n1, n2 > 0, p_c = 3, q_c = 99/101", kind="eq", tol=1e-12,
                         fixed={P: P_C, Q: Q_C})
    return [ident] + _s3_27_problems(printed_s3_24() - bound, "(s3_24) <= (s3_27)",
                                     "W >= 0, W^ >= 0, p_c = 3, q_c = 99/101 (the conditions)")
