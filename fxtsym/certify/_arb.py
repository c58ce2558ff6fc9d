"""SymPy expressions evaluated in arb ball arithmetic (python-flint): rigorous enclosures over boxes.

:func:`compile_arb` turns an expression into a function of arb balls whose value encloses the
expression's range over the balls. Where a ball operation would lose the range (arb returns NaN for
``x**n`` or ``sqrt`` on a ball touching 0), the interval is rebuilt from its end points: integer powers
and real powers ``x**q`` (monotone in each argument, so the hull of the corner values) and the odd-ratio
power ``sign(x)|x|^r`` (monotone). An undefined value (log of a ball reaching 0 or below, a real power of
a negative base) is NaN, which no test accepts: the box is split, never proven.

:func:`compile_acb` is the complex counterpart for analytic expressions (Cauchy bounds of the Taylor
branch, :mod:`._taylor`); it raises :class:`Unsupported` on non-analytic operations.
"""
from __future__ import annotations

from typing import Callable, Sequence

import sympy as sp
from flint import acb, arb
from sympy.codegen.cfunctions import log1p

__all__ = ["Unsupported", "compile_arb", "compile_acb", "ival", "lo", "hi", "nan"]

NAN = arb("nan")


class Unsupported(ValueError):
    """An expression the arb compiler cannot evaluate rigorously."""


def nan() -> arb:
    """An undefined value (accepted by no test).

    Returns
    -------
    flint.arb
    """
    return NAN


def ival(a, b) -> arb:
    """The ball enclosing ``[a, b]``.

    Parameters
    ----------
    a, b : float or flint.arb
        End points.

    Returns
    -------
    flint.arb
    """
    return arb(a).union(arb(b))


def lo(x: arb) -> arb:
    """A ball enclosing the lower end of ``x``.

    Parameters
    ----------
    x : flint.arb

    Returns
    -------
    flint.arb
    """
    return x.lower()


def hi(x: arb) -> arb:
    """A ball enclosing the upper end of ``x``.

    Parameters
    ----------
    x : flint.arb

    Returns
    -------
    flint.arb
    """
    return x.upper()


def _finite(x: arb) -> bool:
    return x.is_finite()


def _abs(x: arb) -> arb:
    if not _finite(x):
        return NAN
    if x >= 0:
        return x
    if x <= 0:
        return -x
    return ival(0, max(-x.lower(), x.upper()))


def _ipow(x: arb, n: int) -> arb:
    if not _finite(x):
        return NAN
    if n == 0:
        return arb(1)
    if n < 0:
        d = _ipow(x, -n)
        return NAN if d.contains(0) else 1 / d
    if n == 1:
        return x
    if n % 2 == 0:
        a = _abs(x)
        return ival(a.lower() ** n if a.lower() > 0 else 0, a.upper() ** n)
    return ival(_spow(x.lower(), n), _spow(x.upper(), n))


def _spow(p: arb, n: int) -> arb:
    """Odd integer power of a (tiny) point ball of either sign."""
    return -((-p) ** n) if p < 0 else p ** n


def _rpow(x: arb, q: arb, nonneg: bool) -> arb:
    """``x**q`` for a real exponent: hull of the corner values (monotone in x and in q)."""
    if not (_finite(x) and _finite(q)):
        return NAN
    if not x >= 0:
        if nonneg and x.upper() >= 0:  # rounding below 0 of a quantity nonnegative by construction
            x = ival(0, x.upper())
        else:
            return NAN
    xs = (x.lower(), x.upper())
    qs = (q.lower(), q.upper())
    vals = []
    for a in xs:
        for b in qs:
            if not a > 0:  # 0, or a rounding of 0 below it: x >= 0 was established above
                if not b > 0:
                    return NAN
                vals.append(arb(0))
            else:
                vals.append(a ** b)
    out = vals[0]
    for v in vals[1:]:
        out = out.union(v)
    # the corner balls around 0 may overlap 0 slightly: a power of x >= 0 is >= 0
    return out


def _signed_pow(x: arb, r: arb) -> arb:
    """``sign(x)|x|^r`` (r > 0): increasing, so the hull of its end values."""
    if not (_finite(x) and _finite(r)) or not r > 0:
        return NAN

    def one(p):
        a = _rpow(_abs(p), r, True)
        return -a if p < 0 else a
    return one(x.lower()).union(one(x.upper()))


def _sign(x: arb) -> arb:
    if x > 0:
        return arb(1)
    if x < 0:
        return arb(-1)
    if x >= 0:
        return ival(0, 1)
    if x <= 0:
        return ival(-1, 0)
    return ival(-1, 1)


def _log(x: arb) -> arb:
    return x.log() if x > 0 else NAN


def _log1p(x: arb) -> arb:
    return x.log1p() if x > -1 else NAN


def _minmax(f):
    def g(*xs):
        out = xs[0]
        for x in xs[1:]:
            out = f(out, x)
        return out
    return g


def _signed_parts(expr: sp.Mul):
    """``(base, r, rest)`` if ``expr`` is ``sign(b) * |b|**r * rest`` (Remark 3's odd-ratio power), else None."""
    args = list(expr.args)
    signs = [a for a in args if isinstance(a, sp.sign)]
    for s in signs:
        b = s.args[0]
        for p in args:
            if p.is_Pow and isinstance(p.base, sp.Abs) and p.base.args[0] == b:
                rest = [a for a in args if a is not s and a is not p]
                return b, p.exp, rest
    return None


def _number(expr, mode):
    if expr.is_Integer:
        return arb(int(expr)) if mode == "arb" else acb(int(expr))
    if expr.is_Rational:
        v = arb(int(expr.p)) / arb(int(expr.q))
        return v if mode == "arb" else acb(v)
    if expr is sp.pi:
        return arb.pi() if mode == "arb" else acb(arb.pi())
    if expr is sp.E:
        return arb.const_e() if mode == "arb" else acb(arb.const_e())
    if expr.is_Float:
        # a printed decimal is the real number it denotes: its ball encloses the decimal exactly
        v = arb(str(expr))
        return v if mode == "arb" else acb(v)
    if expr.is_number and expr.is_real:
        v = arb(str(sp.N(expr, 30)))  # e.g. sqrt(2): 30 digits, ball of the last digit
        return v.union(v + arb(10) ** -28).union(v - arb(10) ** -28) if mode == "arb" else acb(v)
    raise Unsupported(f"number {expr} is not real")


def _build(expr, index: dict, mode: str) -> Callable:
    if expr.is_Symbol:
        if expr not in index:
            raise Unsupported(f"free symbol {expr} is not a coordinate of the domain")
        i = index[expr]
        return lambda v: v[i]
    if expr.is_number:
        c = _number(expr, mode)
        return lambda v: c
    if expr.is_Add:
        fs = [_build(a, index, mode) for a in expr.args]

        def add(v):
            s = fs[0](v)
            for f in fs[1:]:
                s = s + f(v)
            return s
        return add
    if expr.is_Mul:
        sp_parts = _signed_parts(expr) if mode == "arb" else None
        if sp_parts is not None:
            b, r, rest = sp_parts
            fb, fr = _build(b, index, mode), _build(r, index, mode)
            frest = _build(sp.Mul(*rest), index, mode)
            return lambda v: _signed_pow(fb(v), fr(v)) * frest(v)
        fs = [_build(a, index, mode) for a in expr.args]

        def mul(v):
            s = fs[0](v)
            for f in fs[1:]:
                s = s * f(v)
            return s
        return mul
    if expr.is_Pow:
        fb = _build(expr.base, index, mode)
        if expr.exp.is_Integer:
            n = int(expr.exp)
            if mode == "arb":
                if n == -1:  # a ball containing 0 gives an infinite (non-finite) quotient: never proven
                    return lambda v: 1 / fb(v)
                return lambda v: _ipow(fb(v), n)
            return lambda v: fb(v) ** n if n >= 0 else 1 / fb(v) ** (-n)
        fe = _build(expr.exp, index, mode)
        if mode == "acb":
            return lambda v: (fe(v) * fb(v).log()).exp()
        nonneg = bool(expr.base.is_nonnegative)
        return lambda v: _rpow(fb(v), fe(v), nonneg)
    fn = expr.func
    fs = [_build(a, index, mode) for a in expr.args]
    if mode == "acb":
        table = {sp.log: lambda x: x.log(), log1p: lambda x: x.log1p(), sp.exp: lambda x: x.exp()}
    else:
        table = {sp.log: _log, log1p: _log1p, sp.exp: lambda x: x.exp(), sp.Abs: _abs, sp.sign: _sign,
                 sp.Min: _minmax(lambda a, b: a.min(b)), sp.Max: _minmax(lambda a, b: a.max(b)),
                 sp.sin: lambda x: x.sin(), sp.cos: lambda x: x.cos(), sp.atanh: lambda x: x.atanh()}
    name = getattr(fn, "__name__", str(fn))
    if fn not in table and name == "RPow":  # fxtsym.claims' placeholder of a real odd-root power
        table[fn] = lambda b, e: _signed_pow(b, e)
    if mode == "arb":
        table[_SPow] = _signed_pow
        table[_NPow] = lambda b, e: _rpow(b, e, True)
    if fn not in table:
        raise Unsupported(f"{name} is not supported in {mode} mode")
    f = table[fn]
    if len(fs) == 1:
        f0 = fs[0]
        return lambda v: f(f0(v))
    return lambda v: f(*[g(v) for g in fs])


def compile_arb(expr, args: Sequence[sp.Symbol]) -> Callable:
    """Rigorous ball evaluation of a SymPy expression.

    Parameters
    ----------
    expr : sympy.Expr
        Real expression in ``args``.
    args : sequence of sympy.Symbol
        Its coordinates, in call order.

    Returns
    -------
    callable
        ``f(balls) -> flint.arb`` (``balls`` a sequence of arb, one per arg); the value encloses the
        expression's range over the balls, NaN where it may be undefined.

    Raises
    ------
    Unsupported
        If the expression holds an operation, or a free symbol, that cannot be evaluated.
    """
    index = {s: i for i, s in enumerate(args)}
    return _build(sp.sympify(expr), index, "arb")


def compile_acb(expr, args: Sequence[sp.Symbol]) -> Callable:
    """Complex ball evaluation (principal branches) of an analytic SymPy expression.

    Parameters
    ----------
    expr : sympy.Expr
        Expression built from ``+ * **``, ``log``, ``log1p`` and ``exp``.
    args : sequence of sympy.Symbol
        Its arguments, in call order.

    Returns
    -------
    callable
        ``f(balls) -> flint.acb``.

    Raises
    ------
    Unsupported
        On a non-analytic operation (``Abs``, ``sign``, ``Min``, ...).
    """
    index = {s: i for i, s in enumerate(args)}
    return _build(sp.sympify(expr), index, "acb")


class _SPow(sp.Function):
    """``sign(b)|b|^r``, kept whole through common-subexpression elimination."""

    nargs = 2


class _NPow(sp.Function):
    """``b^r`` of a base known to be nonnegative (``|b|^r`` or an assumption), kept whole through CSE."""

    nargs = 2


def _protect(expr):
    """Mark the powers whose enclosure needs to know their form (odd-ratio powers, powers of nonnegative
    bases) before CSE names their bases with assumption-free symbols."""
    def mul(e):
        parts = _signed_parts(e)
        if parts is None:
            return e
        b, r, rest = parts
        return _SPow(b, r) * sp.Mul(*rest)

    e = sp.sympify(expr).replace(lambda x: x.is_Mul and _signed_parts(x) is not None, mul)
    return e.replace(lambda x: x.is_Pow and not x.is_number and not x.exp.is_Integer and bool(x.base.is_nonnegative),
                     lambda x: _NPow(x.base, x.exp))


def compile_arb_many(exprs: Sequence, args: Sequence[sp.Symbol]) -> Callable:
    """Ball evaluation of several expressions at once, their common subexpressions computed once.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
        E.g. a residual and its gradient.
    args : sequence of sympy.Symbol
        Their coordinates.

    Returns
    -------
    callable
        ``f(balls) -> list of flint.arb``, one per expression.

    Raises
    ------
    Unsupported
        As :func:`compile_arb`.
    """
    reps, outs = sp.cse([_protect(e) for e in exprs], optimizations=None)
    index = {s: i for i, s in enumerate(args)}
    steps = []
    for sym, e in reps:
        steps.append(_build(e, index, "arb"))
        index[sym] = len(index)
    finals = [_build(e, index, "arb") for e in outs]

    def run(balls):
        env = list(balls)
        for st in steps:
            env.append(st(env))
        return [f(env) for f in finals]
    return run
