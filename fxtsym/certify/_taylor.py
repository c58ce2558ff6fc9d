"""The Taylor branch of a removable singularity, in interval form with a bounded remainder.

For a residual ``G`` with ``F = z**m G`` analytic in ``z`` on ``|z| < R`` (``R`` a stated lower
bound of the radius of analyticity), ``G(z) = sum_{j=m}^{N-1} F_j z^(j-m) + T`` with
``|T| <= M rho^-m q^(N-m) / (1 - q)``, ``q = |z|/rho``, ``M = max_{|t| = rho} |F(t)|`` (Cauchy's
estimate ``|F_j| <= M / rho^j``). ``F_j`` are SymPy's Taylor coefficients (the first ``m`` are checked
to vanish symbolically), evaluated in arb; ``M`` is bounded in acb on complex balls covering the circle.
So boxes containing ``z = 0``, where the closed form is 0/0, can be proven.
"""
from __future__ import annotations

import math
import sympy as sp
from flint import acb, arb

from fxtsym.certify._arb import compile_acb, compile_arb
from fxtsym.certify._domains import Domain, Singular

__all__ = ["TaylorBranch", "NotRemovable"]

#: pieces of the circle |t| = rho covered by complex balls in the Cauchy bound
_ARCS = 24


class NotRemovable(ValueError):
    """The stated singularity is not removable (a low Taylor coefficient does not vanish)."""


class TaylorBranch:
    """Interval Taylor enclosure of a residual near its removable singularity.

    Parameters
    ----------
    residual : sympy.Expr
        ``G`` in the claim's symbols.
    singular : Singular
        The singular variable, order, radius bound and number of terms.
    domain : Domain
        Where (its substitutions map the claim's symbols to coordinates).

    Raises
    ------
    NotRemovable
        If ``F = z**m G`` has a non-vanishing coefficient below ``z**m``.
    fxtsym.certify.Unsupported
        If ``F`` cannot be evaluated in acb (not analytic) or a coefficient not in arb.
    """

    def __init__(self, residual, singular: Singular, domain: Domain):
        z, m, n = singular.var, singular.order, singular.terms
        part = residual if singular.part is None else singular.part
        F = _prepare(sp.expand(_fix(domain, part) * z**m), z, domain)
        rest = domain.substitute(sp.sympify(residual) - part) if singular.part is not None else sp.Integer(0)
        self._rest = compile_arb(rest, domain.symbols)
        coeffs, g = [], F
        for j in range(n):  # F^(j)(0)/j!: cheap once the logs are split and the rational parts apart
            c = g.subs(z, 0) / sp.factorial(j)
            # one fraction, factored: the terms cancel exactly instead of in ball arithmetic
            coeffs.append(c if c.has(sp.log) else sp.factor(sp.cancel(c)))
            g = sp.diff(g, z)
        for j in range(m):
            if coeffs[j] != 0 and sp.simplify(coeffs[j]) != 0:
                raise NotRemovable(f"coefficient of {z}^{j} of {z}^{m} * residual is {coeffs[j]}, not 0")
        self.var, self.m, self.n = z, m, n
        others = sorted((F.free_symbols | sp.sympify(singular.radius).free_symbols) - {z}, key=str)
        self.others = others
        coords = domain.symbols
        # the other claim symbols as functions of the coordinates (enclosures over a box)
        self._other_fns = [compile_arb(domain.substitute(s), coords) for s in others]
        self._z_fn = compile_arb(domain.substitute(z), coords)
        self._coeff_fns = [compile_arb(c, [z, *others]) for c in coeffs[m:]]
        self._radius_fn = compile_arb(singular.radius, others)
        self._F_acb = compile_acb(F, [z, *others])

    def enclose(self, balls) -> arb | None:
        """Enclosure of the residual over a box, or ``None`` where the branch does not apply.

        The branch applies where ``|z| <= 0.6 rho``, ``rho = 0.8 R`` (``R`` the radius bound over the box).

        Parameters
        ----------
        balls : sequence of flint.arb
            The box's coordinates as balls.

        Returns
        -------
        flint.arb or None
        """
        zb = self._z_fn(balls)
        ob = [f(balls) for f in self._other_fns]
        R = self._radius_fn(ob)
        if not (zb.is_finite() and R.is_finite() and R > 0):
            return None
        rho = R.lower() * arb(0.8)
        za = max(abs(zb.lower()), abs(zb.upper()))
        if not za <= rho * arb(0.6):
            return None
        # Cauchy bound on the circle |t| = rho, the other symbols as real balls
        M = arb(0)
        oc = [acb(b) for b in ob]
        rho_f = float(rho.lower())
        half = rho_f * math.pi / _ARCS * 1.02
        for i in range(_ARCS):
            th = 2 * math.pi * i / _ARCS
            t = acb(arb(rho_f * math.cos(th), half), arb(rho_f * math.sin(th), half))
            try:
                v = abs(self._F_acb([t, *oc]))
            except (ValueError, ZeroDivisionError):
                return None
            if not v.is_finite():
                return None
            M = M.max(v.upper())
        # every point of the circle is within an arc length rho pi/_ARCS < half of a centre: covered
        rho_in = arb(rho_f)
        q = za / rho_in
        if not q < 1:
            return None
        tail = M / rho_in ** self.m * q ** (self.n - self.m) / (1 - q)
        total = arb(0)
        for j in reversed(range(len(self._coeff_fns))):
            total = total * zb + self._coeff_fns[j]([arb(0), *ob])
        rest = self._rest(balls)
        return total + tail.union(-tail) + rest


def _positive_on(expr, domain: Domain) -> bool:
    """Whether ``expr`` (claim symbols) is certainly positive on the whole root box of ``domain``."""
    try:
        f = compile_arb(sp.expand(domain.substitute(expr)), domain.symbols)
    except Exception:
        return False
    root = domain.root()
    from fxtsym.certify._arb import ival

    v = f([ival(a, b) if a != b else arb(a) for a, b in zip(root.lo, root.hi)])
    return bool(v.is_finite() and v > 0)


def _split_log(arg, domain: Domain):
    """``log(arg)`` as a sum of logs of its factors, each made positive on the domain (certified in arb);
    ``log(arg)`` unchanged where that is not possible."""
    num, den = sp.fraction(sp.factor(arg))
    out, sign = sp.Integer(0), 1
    for part, s in ((num, 1), (den, -1)):
        c, fl = sp.factor_list(part)
        if c != 1:
            if not c.is_number:
                return sp.log(arg)
            sign *= 1 if c > 0 else -1
            out += s * sp.log(abs(c))
        for base, n in fl:
            if _positive_on(base, domain):
                out += s * n * sp.log(base)
            elif _positive_on(-base, domain):
                out += s * n * sp.log(-base)
                sign *= (-1) ** n
            else:
                return sp.log(arg)
    return out if sign == 1 else sp.log(arg)


def _prepare(F, z, domain: Domain):
    """``F`` with logs split into logs of factors positive on the domain and rational parts in partial
    fractions in ``z``: a form whose repeated derivatives in ``z`` stay small."""
    from sympy.codegen.cfunctions import log1p

    F = F.replace(log1p, lambda u: sp.log(1 + u))
    F = sp.expand(F.replace(sp.log, lambda a: _split_log(a, domain)))
    out = sp.Integer(0)
    for t in sp.Add.make_args(F):
        if not t.has(sp.log) and t.has(z):
            try:
                t = sp.apart(sp.cancel(t), z)
            except (sp.PolynomialError, NotImplementedError):
                pass
        out += t
    return out


def _fix(domain: Domain, expr):
    """``expr`` with the domain's fixed values (exponents) applied, the claim symbols kept."""
    e = sp.sympify(expr)
    if domain.fixed:
        e = e.xreplace({k: sp.nsimplify(v) if isinstance(v, float) else sp.sympify(v)
                        for k, v in domain.fixed.items()})
    return e
