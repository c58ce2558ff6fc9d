"""Claims of Lemmas 3-5: the power inequalities the stability proof uses (W~ W^^q of Lemma 3, the
power-mean and subadditivity bounds of Lemma 4, b(a-b)^p of Lemma 5).

Each is checked by seeded dense sampling pushed towards its boundary / equality cases,
and Lemma 3 also by an optimisation over the ratio ``W^/W``. Lemmas 6-8 are in
:mod:`.positivity_young_rayleigh`.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, inequality, lambdify
from fxtsym_fxttviblf.claims._helpers import ITOL, lambdify_real
from fxtsym_fxttviblf.claims._helpers._certify import odd_real
from fxtsym_fxttviblf.claims.fixed_time_lemma import PC, QC


def odd_ratios(max_den: int) -> list:
    """All reduced fractions ``a/b`` in (0, 1) with ``a, b`` odd and ``b <= max_den``.

    Parameters
    ----------
    max_den : int
        Largest denominator.

    Returns
    -------
    list of fractions.Fraction
    """
    out = set()
    for b in range(3, max_den + 1, 2):
        for a in range(1, b, 2):
            f = Fraction(a, b)
            if f.numerator % 2 and f.denominator % 2:
                out.add(f)
    return sorted(out)


W_, WH_, Q3 = sp.symbols("W Wh q_c", real=True)


def lemma3_n(q):
    """``n1, n2`` of Lemma 3 as printed.

    Parameters
    ----------
    q : sympy.Expr or float
        The exponent ``q_c``.

    Returns
    -------
    tuple
        ``(n1, n2)``.
    """
    n1 = (1 / (1 + q)) * (1 - 2 ** (q - 1) + q / (1 + q) + 2**q * (1 - q**2) / (1 + q))
    n2 = (2**q - 1) / (1 + q) * (1 - 2 ** (q * (q - 1)))
    return n1, n2


def _lemma3_q():
    qs = odd_ratios(101) + [Fraction(999, 1001), Fraction(9999, 10001), Fraction(1, 1001)]
    return qs, np.array([float(x) for x in qs]), np.array([x.denominator for x in qs], float)


def _fmt_dict(d):
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items())


N4 = sp.Symbol("n", positive=True, integer=True)
X4 = sp.symbols("x1:11", nonnegative=True)


def printed_lemma4():
    """(Lemma4) for ``n <= 10`` (entries beyond ``n`` are zero): ``{'p': (lhs, rhs), 'q': (lhs, rhs)}``.

    Returns
    -------
    dict
        The formula as printed (uncorrected).
    """
    S = sum(X4)
    return {"p": (N4 ** (1 - PC) * S**PC, sum(x**PC for x in X4)),
            "q": (S**QC, sum(x**QC for x in X4))}


def _lemma4_samples(ctx: Context, expo: str):
    n, rng = ctx.samples, ctx.rng
    k = rng.integers(1, 11, n)
    x = 10 ** rng.uniform(-6, 3, (10, n))
    x[rng.uniform(size=(10, n)) < 0.1] = 0.0
    x[np.arange(10)[:, None] >= k[None, :]] = 0.0
    eq = n // 5  # equality cases: all equal (first inequality), a single non-zero (second)
    x[:, :eq] = np.where(np.arange(10)[:, None] < k[None, :eq], 10 ** rng.uniform(-3, 3, eq), 0.0)
    x[:, eq:2 * eq] = 0.0
    x[0, eq:2 * eq] = 10 ** rng.uniform(-3, 3, eq)
    x[:, 2 * eq:2 * eq + eq // 2] *= np.where(np.arange(10)[:, None] == 0, 1.0, 1e-8)  # near single
    p = np.concatenate([rng.uniform(1, 6, n - n // 10), 1 + 10 ** rng.uniform(-6, -2, n // 10)])
    q = np.concatenate([rng.uniform(0, 1, n - n // 10), 1 - 10 ** rng.uniform(-6, -2, n // 20),
                        10 ** rng.uniform(-6, -2, n // 10 - n // 20)])
    return {"n": k.astype(float), "p_c": p, "q_c": q, **{f"x{i + 1}": x[i] for i in range(10)}}


def _check_lemma4(expo: str):
    def check(printed, ctx: Context) -> Result:
        """(Lemma4) sampled: ``x_i >= 0`` (zeros, equal, single non-zero), ``n <= 10``."""
        lhs, rhs = printed
        s = _lemma4_samples(ctx, expo)
        args = [N4, PC, QC, *X4]
        vals = [s["n"], s["p_c"], s["q_c"], *[s[f"x{i + 1}"] for i in range(10)]]
        with np.errstate(all="ignore"):
            a = lambdify(args, lhs)(*vals)
            b = lambdify(args, rhs)(*vals)
        c = inequality(a, b, {k: s[k] for k in ("n", "p_c", "q_c", "x1", "x2")}, rtol=ITOL)
        method = f"sampled {a.size} points (n in 1..10, x_i >= 0 incl. zeros and equality cases)"
        eq_gap = np.min(np.abs(b - a) / (np.abs(a) + np.abs(b) + 1e-300))
        ok = c.max_rel <= ITOL and c.finite
        return Result("pass" if ok else "fail", method, None if ok else c.max_abs, c.max_rel,
                      None if ok else c.worst,
                      note=f"min relative gap {eq_gap:.1g} (equality attained: "
                           + ("all x_i equal" if expo == "p" else "a single non-zero x_i") + ")")
    return check


A5, B5, P5 = sp.symbols("a b p_c", real=True)


def _lemma5_eval(printed, a, b, p):
    lhs, rhs = printed
    with np.errstate(all="ignore"):
        return lambdify([A5, B5, P5], lhs)(a, b, p), lambdify([A5, B5, P5], rhs)(a, b, p)


def printed_lemma3():
    """(Lemma3): ``(lhs, rhs)`` with ``W~ = W - W^``.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    wt = W_ - WH_
    n1, n2 = lemma3_n(Q3)
    return (wt * WH_**Q3, n1 * W_ ** (Q3 + 1) - n2 * wt ** (Q3 + 1))


@claim("Lemma3", section="II-D (Lemma 3)", summary="W~ W^^q <= n1 W^(q+1) - n2 W~^(q+1)",
       printed=printed_lemma3,
       latex=(r"\tilde{W}\hat{W}^{{q_c}}\le n_1W^{{q_c} + 1}-n_2\tilde{W}^{{q_c} +1}", r"$n_1=\left( \frac{1}{1+{q_c}} \right) \left( 1-2^{{q_c} -1}+\frac{{q_c}}{1+{q_c}}+\frac{2^{{q_c}}\left( 1-{q_c} ^2 \right)}{1+{q_c}} \right)$ and $n_2=\frac{2^{{q_c}}-1}{1+{q_c}}\left( 1-2^{{q_c}\left( {q_c}-1 \right)} \right)$"))
def check_lemma3(printed, ctx: Context) -> Result:
    """(Lemma3) with real odd-root powers: random search plus maximisation over ``r = W^/W``.

    ``q_c = a/b`` over all odd ratios with ``b <= 101`` plus ``999/1001``, ``9999/10001``, ``1/1001``;
    ``W`` of both signs, ``|W|`` in ``[1e-3, 1e3]`` and ``W = 0``; the maximisation (grid of ``r``
    in [-40, 40] then golden section) runs at ``W = +-1e-3, +-1, +-1e3`` for every ``q_c``.
    The reported violation is ``(lhs - rhs)/(|W|^(q+1) + |W^|^(q+1))``.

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
    lhs_e, rhs_e = printed
    qs, qv, qd = _lemma3_q()
    rng = ctx.rng
    n = ctx.samples
    idx = rng.integers(0, len(qs), n)
    q, den = qv[idx], qd[idx]
    W = np.sign(rng.uniform(-1, 1, n)) * 10 ** rng.uniform(-3, 3, n)
    W[: n // 50] = 0.0
    r = np.concatenate([rng.uniform(-3, 3, n // 2), rng.normal(q / (1 + q), 0.05)[n // 2:]])
    m = n // 10 - n // 50
    r[n // 50: n // 10] = rng.choice([-1, 1], m) * 10 ** rng.uniform(0, 4, m)
    Wh = np.where(W == 0, np.sign(rng.uniform(-1, 1, n)) * 10 ** rng.uniform(-3, 3, n), r * W)
    fl = lambdify_real([W_, WH_, Q3], lhs_e)
    fr = lambdify_real([W_, WH_, Q3], rhs_e)

    def scaled(Wa, Wb, qq, dd):
        sc = np.abs(Wa) ** (qq + 1) + np.abs(Wb) ** (qq + 1)
        v = (fl(Wa, Wb, qq, den=dd) - fr(Wa, Wb, qq, den=dd)) / sc
        return np.where(np.isfinite(v), v, np.inf)

    viol = scaled(W, Wh, q, den)
    i = int(np.argmax(viol))
    best = {"violation": float(viol[i]), "W": float(W[i]), "W_hat": float(Wh[i]), "q_c": str(qs[idx[i]])}
    grid = np.unique(np.concatenate([-np.geomspace(2, 40, 80), np.linspace(-2, 3, 301), np.geomspace(3, 40, 80)]))
    gr = (np.sqrt(5) - 1) / 2
    # optimisation over the ratio for the odd ratios with denominators <= 41 and the extremes
    sel = np.flatnonzero((qd <= 41) | (qv > 0.98) | (qv < 0.02))
    qs_o, qv, qd = [qs[i] for i in sel], qv[sel], qd[sel]
    for Wv in (1.0, -1.0, 1e3, -1e3, 1e-3, -1e-3):
        Q = qv[:, None] + 0 * grid[None, :]
        D = qd[:, None] + 0 * grid[None, :]
        R = 0 * qv[:, None] + grid[None, :]
        V = scaled(np.full(R.shape, Wv), R * Wv, Q, D)
        j = np.argmax(V, axis=1)
        lo, hi = grid[np.maximum(j - 1, 0)], grid[np.minimum(j + 1, grid.size - 1)]
        for _ in range(50):
            a = hi - gr * (hi - lo)
            b = lo + gr * (hi - lo)
            fa = scaled(np.full(a.shape, Wv), a * Wv, qv, qd)
            fb = scaled(np.full(b.shape, Wv), b * Wv, qv, qd)
            hi, lo = np.where(fa > fb, b, hi), np.where(fa > fb, lo, a)
        rb = 0.5 * (lo + hi)
        vb = np.maximum(scaled(np.full(rb.shape, Wv), rb * Wv, qv, qd), V.max(axis=1))
        k = int(np.argmax(vb))
        if vb[k] > best["violation"]:
            best = {"violation": float(vb[k]), "W": Wv, "W_hat": float(rb[k] * Wv), "q_c": str(qs_o[k])}
    n1, n2 = lemma3_n(qv)
    method = (f"random {n} samples over {len(qs)} odd ratios q_c + grid/golden-section maximisation over W^/W "
              f"at W in {{+-1e-3, +-1, +-1e3}} for {len(qs_o)} of them (denominator <= 41, q_c near 0 and 1)")
    note = (f"worst (closest to violation): {_fmt_dict(best)}; the margin -> 0 as q_c -> 1 (n1 -> 1/4, n2 -> 0, "
            f"max_r (1-r) r = 1/4); n2 in [{n2.min():.3g}, {n2.max():.3g}] <= 1, which W = 0 needs")
    if best["violation"] > ITOL:
        return Result("fail", method, None, best["violation"], best, note=note)
    return Result("pass", method, 0.0, max(best["violation"], 0.0), note=note)


@claim("Lemma4.p", section="II-D (Lemma 4)", summary="power-mean, p > 1",
       printed=lambda: printed_lemma4()["p"],
       latex=r"n^{1-p_c}\left( \sum_{i=1}^n{x_i} \right) ^{p_c}&\le \sum_{i=1}^n{x_{i}^{p_c}}")
def check_Lemma4_p(printed, ctx: Context) -> Result:
    """Check (Lemma4.p): power-mean, p > 1.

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
    return _check_lemma4("p")(printed, ctx)


@claim("Lemma4.q", section="II-D (Lemma 4)", summary="subadditivity, q < 1",
       printed=lambda: printed_lemma4()["q"],
       latex=r"\left( \sum_{i=1}^n{x_i} \right) ^{q_c}&\le \sum_{i=1}^n{{x_i}^{q_c}}")
def check_Lemma4_q(printed, ctx: Context) -> Result:
    """Check (Lemma4.q): subadditivity, q < 1.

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
    return _check_lemma4("q")(printed, ctx)


def printed_lemma5():
    """(Lemma5): ``(lhs, rhs)``.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    return (B5 * (A5 - B5) ** P5, A5 ** (P5 + 1) - B5 ** (P5 + 1))


@claim("Lemma5", section="II-D (Lemma 5)", summary="b(a-b)^p <= a^(p+1) - b^(p+1)",
       printed=printed_lemma5,
       latex=r"b\left( a-b \right) ^{p_c}\le a^{p_c +1}-b^{p_c +1}")
def check_lemma5(printed, ctx: Context) -> Result:
    """(Lemma5) for odd ``p_c`` in 3..21, ``a > 0``, ``b < a``; also probes other ``p_c`` (note).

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
    n, rng = ctx.samples, ctx.rng
    a = 10 ** rng.uniform(-2, 2, n)
    t = np.concatenate([rng.uniform(-5, 1, n // 2), 1 - 10 ** rng.uniform(-8, -1, n // 4),
                        -(10 ** rng.uniform(0, 3, n - n // 2 - n // 4))])
    t[:n // 20] = 10 ** rng.uniform(-8, -1, n // 20) * rng.choice([-1, 1], n // 20)
    b = t * a
    p = rng.choice(np.arange(3, 22, 2), n).astype(float)
    lhs, rhs = _lemma5_eval(printed, a, b, p)
    s = {"a": a, "b": b, "p_c": p}
    c = inequality(lhs, rhs, s, rtol=ITOL)
    # what "p_c odd" is for: probe even / real p_c (b >= 0 for non-integer p_c) and p_c < 1
    extra = []
    for label, pp, bb in (("even p_c 2..20", rng.choice(np.arange(2, 21, 2), n).astype(float), b),
                          ("real p_c in [1, 6], b >= 0", rng.uniform(1, 6, n), np.abs(b) * (b < a) + 0 * b),
                          ("real p_c in (0, 1), b >= 0", rng.uniform(0.05, 0.95, n), a * (1 - 10 ** rng.uniform(-6, -1, n)))):
        bb = np.minimum(bb, a * (1 - 1e-12))
        l2, r2 = _lemma5_eval(printed, a, bb, pp)
        c2 = inequality(l2, r2, {"a": a, "b": bb, "p_c": pp}, rtol=ITOL)
        extra.append(f"{label}: {'holds' if c2.max_rel <= ITOL else 'violated'}"
                     + ("" if c2.max_rel <= ITOL else f" (e.g. {_fmt_dict(c2.worst)})"))
    note = ("oddness of p_c is not needed for p_c >= 1 (with b < 0 the power b^(p_c+1) must be real); "
            + "; ".join(extra))
    ok = c.max_rel <= ITOL and c.finite
    return Result("pass" if ok else "fail", f"sampled {n} points (b/a in (-1e3, 1), near 0 and near 1)",
                  None if ok else c.max_abs, c.max_rel, None if ok else c.worst, note=note)


# ----------------------------------------------------------------------------- certification specs

def _ray_slices(name, residual, u, v, *, u_range=(-1, 1), text=""):
    """The four slices ``u = +-1, |v| <= 1`` and ``v = +-1, |u| <= 1`` of the plane's rays (the residual is
    positively homogeneous in ``(u, v)``, proven when certifying): every ray from 0 meets one of them."""
    t = coord("t")
    out = []
    for fix, free, val in ((u, v, 1), (u, v, -1), (v, u, 1), (v, u, -1)):
        out.append(Problem(f"{name}, {fix} = {val}", Domain(text + f"; slice {fix} = {val}, |{free}| <= |{fix}|",
                                                            ((t, -1.0, 1.0),), subs={fix: sp.Integer(val), free: t}),
                           residual, cone=(u, v)))
    return out


#: the exponents certified for Lemma 3 (the paper's q_c = 99/101 first)
LEMMA3_Q = (Fraction(99, 101), Fraction(1, 3), Fraction(3, 5), Fraction(5, 7))


@certificate("Lemma3")
def certify_lemma3(printed):
    """(Lemma3) for all real ``W, W^`` (odd-root powers) at the paper's ``q_c = 99/101`` and at 1/3, 3/5, 5/7:
    four ray slices of the plane, homogeneous of degree ``q_c + 1``.

    Parameters
    ----------
    printed : object
        ``(lhs, rhs)``, or a planted error in their place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    lhs, rhs = printed
    out = []
    for q in LEMMA3_Q:
        qq = sp.Rational(q.numerator, q.denominator)
        r = odd_real(sp.expand((lhs - rhs).xreplace({Q3: qq}), power_base=False))
        out += _ray_slices(f"q_c = {q}", r, W_, WH_, text=f"W, W^ real (odd-root powers), q_c = {q}")
    return out


def _lemma4_problem(printed, expo, n, val):
    lhs, rhs = printed
    xs = X4[:n]
    r = (lhs - rhs).xreplace({N4: n, (PC if expo == "p" else QC): val, **{x: 0 for x in X4[n:]}})
    r = r.xreplace({(QC if expo == "p" else PC): 1})  # the other exponent does not occur
    coords = [coord(f"s{i + 1}") for i in range(n - 1)]
    # symmetric in the x_i (checked): the slice max_i x_i = x_n = 1 covers every ray; else one slice per index
    symmetric = all(sp.expand(r.xreplace({xs[i]: xs[-1], xs[-1]: xs[i]}) - r) == 0 for i in range(n - 1))
    out = []
    for m in ([n - 1] if symmetric else range(n)):
        others = [x for i, x in enumerate(xs) if i != m]
        subs = {xs[m]: sp.Integer(1), **{x: c for x, c in zip(others, coords)}}
        dom = Domain(f"x_i >= 0, n = {n}, {expo}_c = {val}; slice x_{m + 1} = max_i x_i = 1 (homogeneous"
                     + (", symmetric in the x_i)" if symmetric else ")"), tuple((c, 0.0, 1.0) for c in coords),
                     subs=subs)
        # equality where all x_i are equal (p_c > 1): the corner s_i = 1 of the slice
        touch = ({c: 1 for c in coords},) if expo == "p" else ()
        out.append(Problem(f"n = {n}, x_{m + 1} = 1", dom, r, cone=tuple(xs), touch=touch))
    return out


@certificate("Lemma4.p")
def certify_lemma4_p(printed):
    """(Lemma4.p) at the paper's ``p_c = 3``, ``n = 2, 3``: ``x_n = max x_i = 1``, the others in [0, 1].

    Parameters
    ----------
    printed : object
        ``(lhs, rhs)``, or a planted error in their place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return [p for n in (2, 3) for p in _lemma4_problem(printed, "p", n, sp.Integer(3))]


@certificate("Lemma4.q")
def certify_lemma4_q(printed):
    """(Lemma4.q) at the paper's ``q_c = 99/101``, ``n = 2, 3``: ``x_n = max x_i = 1``, the others in [0, 1].

    Parameters
    ----------
    printed : object
        ``(lhs, rhs)``, or a planted error in their place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return [p for n in (2, 3) for p in _lemma4_problem(printed, "q", n, sp.Rational(99, 101))]


@certificate("Lemma5")
def certify_lemma5(printed):
    """(Lemma5) for ``a > 0, b < a`` at the paper's ``p_c = 3`` (and 5): slices ``a = 1, b in [-1, 1]`` and
    ``b = -1, a in [0, 1]`` cover every ray of the cone (homogeneous of degree ``p_c + 1``).

    Parameters
    ----------
    printed : object
        ``(lhs, rhs)``, or a planted error in their place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    lhs, rhs = printed
    t = coord("t")
    out = []
    for p in (3, 5):
        r = (lhs - rhs).xreplace({P5: p})
        text = f"a > 0, b < a, p_c = {p}"
        out.append(Problem(f"p_c = {p}, a = 1", Domain(text + "; slice a = 1, b in [-1, 1]", ((t, -1.0, 1.0),),
                                                          subs={A5: sp.Integer(1), B5: t}), r, cone=(A5, B5)))
        out.append(Problem(f"p_c = {p}, b = -1", Domain(text + "; slice b = -1, a in [0, 1]", ((t, 0.0, 1.0),),
                                                           subs={A5: t, B5: sp.Integer(-1)}), r, cone=(A5, B5)))
    return out
