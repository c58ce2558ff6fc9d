"""Numerics shared by the claims: tolerances, real odd-root powers, evaluation of SymPy
expressions on samples (float64, mpmath where ill-conditioned), and quadrature.

The seeded samplers of the paper's domains and the result builders every check ends with
are in :mod:`._sampling`.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.verify import Context, Result, compare, evaluate, ill_conditioned, result_from_compare, sample_blf
from fxtsym_fxttviblf.claims._symbols import ARGS


#: Lemma inequalities: allowed violation relative to |lhs| + |rhs| (rounding only)
ITOL = 1e-9


def rpow(base, expo, den):
    """Real power ``base**expo`` of odd-denominator rational exponents (Lemmas 3, 6).

    For ``expo = num/den`` with ``den`` odd, the real ``den``-th root is defined for
    negative bases: ``base**expo = sign(base)**num * |base|**expo``. ``den`` is an
    array (or scalar) of odd denominators; for positive bases it is irrelevant.

    Parameters
    ----------
    base : array_like
        Bases (any sign).
    expo : array_like
        Exponents ``num/den``.
    den : array_like
        Odd denominators of ``expo``.

    Returns
    -------
    numpy.ndarray
        The real power.
    """
    base, expo, den = np.broadcast_arrays(np.asarray(base, float), np.asarray(expo, float),
                                          np.asarray(den, float))
    num = np.rint(expo * den)
    with np.errstate(all="ignore"):
        mag = np.abs(base) ** expo
    odd = np.mod(num, 2) == 1
    return np.where((base < 0) & odd, -mag, mag)


class RPow(sp.Function):
    """Placeholder for a real odd-root power, evaluated by :func:`rpow`."""

    nargs = 2


def _to_rpow(expr):
    """Replace non-integer powers by :class:`RPow` so that NumPy evaluates real odd roots."""
    return sp.sympify(expr).replace(lambda e: e.is_Pow and not e.exp.is_Integer,
                                    lambda e: RPow(e.base, e.exp))


def lambdify_real(args, expr):
    """NumPy function of ``expr`` with non-integer powers read as real odd roots.

    The returned function takes the odd denominators as keyword ``den`` (array
    broadcasting with the arguments).

    Parameters
    ----------
    args : sequence of sympy.Symbol
        Arguments of the function.
    expr : sympy.Expr
        Expression with odd-root rational powers.
    """
    holder = {}
    f = sp.lambdify(list(args), _to_rpow(expr), modules=[{"RPow": lambda b, e: rpow(b, e, holder["den"])}, "numpy"])

    def wrapped(*vals, den=1.0):
        holder["den"] = den
        with np.errstate(all="ignore"):
            out = f(*vals)
        return np.broadcast_to(np.asarray(out, float), np.broadcast(*vals).shape)

    return wrapped


def _numeric_nonzero(expr, n: int = 3, seed: int = 12345) -> bool:
    """``True`` if ``expr`` is visibly non-zero at a few random points in 50-digit arithmetic (mpmath).

    A cheap pre-test before symbolic simplification: an identically zero expression
    evaluates to ``~1e-45`` there, so ``|value| > 1e-25`` settles non-zero.
    """
    import mpmath

    expr = sp.sympify(expr)
    syms = sorted(expr.free_symbols, key=lambda x: x.name)
    f = sp.lambdify(syms, expr, "mpmath")
    rng = np.random.default_rng(seed)
    with mpmath.workdps(50):
        for _ in range(n):
            vals = [mpmath.mpf(float(rng.uniform(0.3, 1.7))) * (1 if s.is_positive else int(rng.choice([-1, 1])))
                    for s in syms]
            try:
                v = f(*vals)
            except ZeroDivisionError:
                continue
            if abs(v) > mpmath.mpf("1e-25"):
                return True
    return False


@lru_cache(maxsize=512)
def _trig_zero_cached(expr) -> bool:
    if _numeric_nonzero(expr):
        return False
    e = sp.expand(sp.expand_trig(expr))
    if e == 0:
        return True
    return sp.simplify(e) == 0


def trig_zero(expr) -> bool:
    """``True`` if a trigonometric expression is identically zero (numeric pre-test, expand_trig, simplify).

    Parameters
    ----------
    expr : sympy.Expr
        Trigonometric expression.
    """
    return _trig_zero_cached(sp.sympify(expr))


#: relative tolerance of sampled equality claims; planted errors are O(1)
RTOL_DESIGN = 1e-7


def _deriv():
    return blf.derive_paper()


def _evaluate(expr, args, samples, *, precise=None):
    """:func:`fxtsym.verify.evaluate`; where mpmath returns a complex value (a log of a negative number,
    e.g. in a planted error) the point is NaN instead of a TypeError."""
    try:
        return evaluate(expr, args, samples, precise=precise)
    except TypeError:
        import mpmath

        out = evaluate(expr, args, samples)
        f = sp.lambdify(list(args), expr, modules=[{"log1p": mpmath.log1p}, "mpmath"])
        vals = [np.asarray(samples[str(a)], float) for a in args]
        with mpmath.workdps(40):
            for i in np.flatnonzero(precise):
                try:
                    r = f(*[mpmath.mpf(float(v[i])) for v in vals])
                    out[i] = float(r) if mpmath.im(r) == 0 else np.nan
                except (ZeroDivisionError, ValueError):
                    out[i] = np.nan
        return out


def gauss_legendre_integral(f, z1, x_r, k_c, nodes: int = 200):
    """``int_0^{z1} f(delta, x_r, k_c) d delta`` by Gauss-Legendre, vectorised over samples.

    Parameters
    ----------
    f : callable
        Vectorised integrand ``f(delta, x_r, k_c)``.
    z1 : numpy.ndarray
        Upper limits.
    x_r : numpy.ndarray
        Reference per sample.
    k_c : numpy.ndarray
        Bound per sample.
    nodes : int, optional
        Gauss-Legendre nodes.

    Returns
    -------
    numpy.ndarray
        The integral per sample.
    """
    t, w = np.polynomial.legendre.leggauss(nodes)
    s = 0.5 * (t + 1.0)
    delta = z1[:, None] * s[None, :]
    vals = f(delta, x_r[:, None], k_c[:, None])
    return 0.5 * z1 * (vals * w[None, :]).sum(axis=1)


def _sampled_equal(printed, reference, ctx: Context, *, method: str, corrected=None, note="", scale=None,
                   fail_note="") -> Result:
    s = sample_blf(ctx)
    mask = ill_conditioned(s)
    a = _evaluate(printed, ARGS, s, precise=mask)
    b = _evaluate(reference, ARGS, s, precise=mask)
    sc = None if scale is None else _evaluate(scale, ARGS, s, precise=mask)
    c = compare(a, b, s, scale=sc)
    return result_from_compare(c, f"{method}; {s['z1'].size} samples (mpmath on {int(mask.sum())})",
                               rtol=RTOL_DESIGN, corrected=corrected, note=note, fail_note=fail_note)


#: relative slack allowed on the extremal samples of an inequality claim (where the cited lemma is an equality)
TIGHT = 1e-6
#: relative violation of an inequality tolerated as rounding
INEQ_RTOL = 1e-9


def sig(x, r):
    """``sign(x)|x|^r``: the real value of the odd-ratio power ``x^r`` (Remark 3).

    Parameters
    ----------
    x : sympy.Expr
        Base.
    r : sympy.Expr
        Exponent.

    Returns
    -------
    sympy.Expr
        ``sign(x) * abs(x)**r``.
    """
    return sp.sign(x) * sp.Abs(x) ** r


def lemma3_n1(q):
    """``n_1`` of Lemma 3 as printed (SymPy or NumPy argument).

    Parameters
    ----------
    q : sympy.Expr or array_like
        The exponent ``q_c``.

    Returns
    -------
    sympy.Expr or numpy.ndarray
        ``n_1(q_c)``.
    """
    return (1 / (1 + q)) * (1 - 2 ** (q - 1) + q / (1 + q) + 2 ** q * (1 - q**2) / (1 + q))


def lemma3_n2(q):
    """``n_2`` of Lemma 3 as printed.

    Parameters
    ----------
    q : sympy.Expr or array_like
        The exponent ``q_c``.

    Returns
    -------
    sympy.Expr or numpy.ndarray
        ``n_2(q_c)``.
    """
    return (2 ** q - 1) / (1 + q) * (1 - 2 ** (q * (q - 1)))


def _ev(expr, s: dict) -> np.ndarray:
    """Float64 value of ``expr`` on the flat sample dict ``s`` (keys = symbol names)."""
    expr = sp.sympify(expr)
    size = np.asarray(next(iter(s.values()))).size
    args = sorted(expr.free_symbols, key=lambda x: x.name)
    missing = [a.name for a in args if a.name not in s]
    if missing:
        raise KeyError(f"no samples for symbol(s) {missing} of {expr}")
    if not args:
        return np.full(size, float(expr))
    with np.errstate(all="ignore"):
        out = evaluate(expr, args, s)
    return np.broadcast_to(np.asarray(out, float), (size,)).copy()


def _terms_scale(expr, s: dict) -> np.ndarray:
    """Sum of the absolute values of the terms of ``expr``: the scale of its rounding error."""
    return sum(np.abs(_ev(t, s)) for t in sp.Add.make_args(sp.expand(expr)))


def _sym_zero(expr) -> bool:
    """``True`` if ``expr`` expands / cancels to 0 (no full ``simplify``: mutated inputs must stay fast)."""
    e = sp.expand(expr)
    if e == 0:
        return True
    try:
        return sp.cancel(sp.together(e)) == 0
    except (sp.PolynomialError, TypeError):  # pragma: no cover - exotic inputs
        return False
