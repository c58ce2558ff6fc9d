"""Derivation of the symmetric IBLF (s3_2): V, its partials, rho, omega and their z1 -> 0 limits.

Given an integrand ``f(delta; x_r, k_c) = delta g(delta + x_r)`` (the paper's (s3_2) by default),
``V(z1, x_r, k_c) = int_0^{z1} f d delta`` is closed by SymPy (never hand-typed), and with
``z1, x_r, k_c`` independent and ``eta1 = z1 + x_r``::

    dV/dx_r = z1 * (g(z1) - rho)                (s3_4)
    dV/dk_c = z1 * (-z1 * g(z1) / k_c + omega)  (s3_6)

define ``rho`` and ``omega`` for any integrand (``g(z1) = k_c^2/(k_c^2 - eta1^2)`` for the paper).
The helpers here (real logarithms, log1p differences, Taylor coefficients, exact tidying) are shared
with the asymmetric core (:mod:`fxtsym.blf._asymmetric`).
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp
from sympy.codegen.cfunctions import log1p

__all__ = ["DELTA", "Z1", "X_R", "K_C", "ETA1", "BLFDerivation", "BLFIntegrationError", "BLFDomainError",
           "paper_integrand", "derive", "derive_paper", "check_domain"]

#: integration variable delta of (s3_2)
DELTA = sp.Symbol("delta", real=True)
#: tracking error z1 = eta1 - x_r (s3_1)
Z1 = sp.Symbol("z1", real=True)
#: reference trajectory x_r (eq10)
X_R = sp.Symbol("x_r", real=True)
#: constraint bound k_c(t) > 0
K_C = sp.Symbol("k_c", positive=True)
#: eta1 = z1 + x_r as an expression (not an independent symbol)
ETA1 = Z1 + X_R


class BLFIntegrationError(ValueError):
    """SymPy could not close the integral of the supplied integrand."""


class BLFDomainError(ValueError):
    """A point outside the BLF's domain (k_c <= 0 or |x_r| >= k_c)."""


def paper_integrand() -> sp.Expr:
    """Integrand of the TVIBLF (s3_2).

    Returns
    -------
    sympy.Expr
        ``delta k_c^2 / (k_c^2 - (delta + x_r)^2)``.
    """
    return DELTA * K_C**2 / (K_C**2 - (DELTA + X_R) ** 2)


def check_domain(x_r: float, k_c: float, z1: float | None = None, *, name: str = "") -> None:
    """Refuse a point outside the symmetric BLF's domain.

    Parameters
    ----------
    x_r : float
        Reference ``x_r``; must satisfy ``|x_r| < k_c``.
    k_c : float
        Bound; must be ``> 0``.
    z1 : float, optional
        Tracking error; if given, ``|z1 + x_r| < k_c`` is required.
    name : str
        Where the point comes from, quoted in the message.

    Raises
    ------
    BLFDomainError
        Naming the parameter and the broken condition.
    """
    where = f" ({name})" if name else ""
    if not k_c > 0:
        raise BLFDomainError(f"k_c{where} must be > 0, got k_c={k_c!r}")
    if not abs(x_r) < k_c:
        raise BLFDomainError(f"x_r{where} must satisfy |x_r| < k_c, got x_r={x_r!r}, k_c={k_c!r}")
    if z1 is not None and not abs(z1 + x_r) < k_c:
        raise BLFDomainError(
            f"eta1 = z1 + x_r{where} must satisfy |eta1| < k_c, got eta1={z1 + x_r!r}, k_c={k_c!r}")


def _domain_points(n: int, seed: int = 7) -> list[dict]:
    rng = random.Random(seed)
    pts = []
    for _ in range(n):
        k = rng.uniform(0.2, 3.0)
        xr = rng.uniform(-0.95, 0.95) * k
        eta = rng.uniform(-0.95, 0.95) * k
        pts.append({K_C: k, X_R: xr, Z1: eta - xr})
    return pts


def _real_logs(expr: sp.Expr, delta: sp.Symbol, pts: list | None = None,
               domain: str = "|eta1| < k_c") -> sp.Expr:
    """Rewrite ``log(a)`` from a rational antiderivative as ``log(s*a)`` with ``s*a > 0`` on the domain.

    ``int da/(a) = log|a|``; the sign of each argument is constant on the
    domain (no pole is crossed inside it), so it is read at the domain points ``pts``
    (symmetric ones by default) and checked to be constant.
    """
    pts = _domain_points(24) if pts is None else pts

    def fix(arg):
        arg = sp.factor(sp.cancel(arg))
        signs = set()
        for p in pts:
            val = complex(arg.subs({delta: p[Z1]}).subs(p).evalf())
            if abs(val.imag) > 1e-12 * max(1.0, abs(val)):
                raise BLFIntegrationError(f"log argument {arg} is complex on the domain")
            signs.add(val.real > 0)
        if len(signs) != 1:
            raise BLFIntegrationError(
                f"log argument {arg} changes sign on the domain {domain} (a pole inside the domain?)")
        return sp.log(arg if signs.pop() else -arg)

    return expr.replace(sp.log, fix)


def _definite(anti: sp.Expr) -> sp.Expr:
    """``F(z1) - F(0)`` with each ``c log(a(delta))`` written ``c log1p((a(z1) - a(0))/a(0))``.

    The logs of ``F(z1) - F(0)`` cancel for small ``z1``; in log1p form the
    absolute rounding error drops from ``eps k_c^2`` to ``eps k_c |z1|``.
    Falls back to the plain difference where a log's coefficient depends on delta.
    """
    plain = anti.subs(DELTA, Z1) - anti.subs(DELTA, 0)
    out = sp.Integer(0)
    for term in sp.Add.make_args(sp.expand(anti)):
        logs = [a for a in term.atoms(sp.log) if a.has(DELTA)]
        if not logs:
            out += term.subs(DELTA, Z1) - term.subs(DELTA, 0)
            continue
        if len(logs) != 1:
            return plain
        coeff = sp.cancel(term / logs[0])
        if coeff.has(DELTA) or coeff.has(sp.log):
            return plain
        a = logs[0].args[0]
        ratio = sp.factor(sp.cancel((a.subs(DELTA, Z1) - a.subs(DELTA, 0)) / a.subs(DELTA, 0)))
        out += coeff * log1p(ratio)
    return out


def _taylor(g: sp.Expr, order: int, params: tuple = (X_R, K_C)):
    """Taylor coefficients ``g_j`` of ``g(delta)`` at 0 and their partials in each of ``params``.

    Returns ``(coeff, d coeff/d params[0], d coeff/d params[1], ...)``, each a tuple of ``order`` terms.

    For rational ``g = P/Q`` (every polynomial barrier) by the recurrence
    ``Q_0 c_j = P_j - sum_i Q_i c_{j-i}`` on expanded polynomial numerators
    ``c_j = N_j / Q_0^(j+1)`` -- exact cancellation (e.g. ``d g_0/d k_c = -2 k_c x_r^2/(k_c^2-x_r^2)^2``
    keeps relative accuracy as ``x_r -> 0``) at a fraction of ``sympy.series``' cost;
    ``Q_0`` is kept factored for accuracy near ``|x_r| -> k_c``. Other ``g`` fall back to ``sympy.series``.
    """
    g = sp.cancel(g)
    if g.is_rational_function(DELTA):
        P, Q = sp.fraction(g)
        Pc = sp.Poly(P, DELTA).all_coeffs()[::-1]
        Qc = sp.Poly(Q, DELTA).all_coeffs()[::-1]
        pc = lambda i: Pc[i] if i < len(Pc) else 0  # noqa: E731
        qc = lambda i: Qc[i] if i < len(Qc) else 0  # noqa: E731
        Q0 = sp.expand(Qc[0])
        Q0f = sp.factor(Q0)
        N = []
        for j in range(order):
            acc = pc(j) * Q0**j - sum(qc(i) * N[j - i] * Q0 ** (i - 1) for i in range(1, j + 1))
            N.append(sp.expand(acc))
        coeff = tuple(N[j] / Q0f ** (j + 1) for j in range(order))

        def dcoeff(sym):
            return tuple(sp.expand(sp.diff(N[j], sym) * Q0 - (j + 1) * N[j] * sp.diff(Q0, sym)) / Q0f ** (j + 2)
                         for j in range(order))

        return (coeff, *(dcoeff(s) for s in params))
    ser = sp.series(g, DELTA, 0, order).removeO()
    coeff = tuple(sp.factor(ser.coeff(DELTA, j)) for j in range(order))
    return (coeff, *(tuple(sp.factor(sp.diff(c, s)) for c in coeff) for s in params))


def _tidy(expr: sp.Expr) -> sp.Expr:
    """Cancel the rational part of ``expr`` exactly and collect each logarithm's coefficient.

    E.g. rho = g - (1/z1) dV/dx_r: ``g`` cancels symbolically against the rational part of
    ``dV/dx_r``, which would otherwise cancel numerically near the boundary (both ~ 1/(k_c - |eta1|)).
    """
    logs: dict = {}
    rest = []
    for t in sp.Add.make_args(sp.expand(expr)):
        atoms = [a for a in t.atoms(sp.log, log1p)]
        if len(atoms) == 1:
            logs.setdefault(atoms[0], []).append(t / atoms[0])
        else:
            rest.append(t)
    out = sp.factor(sp.cancel(sp.Add(*rest)))
    for a, cs in logs.items():
        out += sp.factor(sp.cancel(sp.Add(*cs))) * a
    return out


@dataclass(frozen=True)
class BLFDerivation:
    """Everything derived from one BLF integrand.

    Attributes
    ----------
    integrand : sympy.Expr
        ``f(delta; x_r, k_c)`` in the symbols :data:`DELTA`, :data:`X_R`, :data:`K_C`.
    V : sympy.Expr
        Closed-form ``V(z1, x_r, k_c)`` of (s3_2).
    dV_dz1, dV_dxr, dV_dkc : sympy.Expr
        Partial derivatives with ``z1, x_r, k_c`` independent.
    gain : sympy.Expr
        ``g(z1) = f(z1)/z1`` (``k_c^2/(k_c^2 - eta1^2)`` for the paper).
    rho, omega : sympy.Expr
        Closed forms of (s3_4)/(s3_6)'s rho and omega.
    rho_limit, omega_limit : sympy.Expr
        ``lim_{z1 -> 0}`` of rho and omega (Remark 1, (s3_111)).
    taylor_gain : tuple of sympy.Expr
        Coefficients ``g_j(x_r, k_c)`` of ``g(delta) = sum_j g_j delta^j``.
    taylor_dxr, taylor_dkc : tuple of sympy.Expr
        Their partial derivatives in ``x_r`` and ``k_c``, factored.
    gain_regular : bool
        Whether ``gain`` is free of a 0/0 at ``z1 = 0`` (always for an integrand: ``g = f/delta`` is
        cancelled; a barrier given as V may keep ``V_z1/z1``, then the core takes its Taylor branch).
    source : str
        ``"integrand"`` (closed by SymPy from ``f``) or ``"V"`` (given as V, :func:`fxtsym.blf.derive_v`).
    """

    integrand: sp.Expr
    V: sp.Expr
    dV_dz1: sp.Expr
    dV_dxr: sp.Expr
    dV_dkc: sp.Expr
    gain: sp.Expr
    rho: sp.Expr
    omega: sp.Expr
    rho_limit: sp.Expr
    omega_limit: sp.Expr
    taylor_gain: tuple = field(repr=False)
    taylor_dxr: tuple = field(repr=False)
    taylor_dkc: tuple = field(repr=False)
    gain_regular: bool = True
    source: str = "integrand"

    @property
    def order(self) -> int:
        """Number of Taylor terms of the gain used near ``z1 = 0``."""
        return len(self.taylor_gain)


def derive(integrand: sp.Expr, *, order: int = 16, limits: bool = True) -> BLFDerivation:
    """Derive V, its partials, rho, omega and their z1 -> 0 limits from an integrand.

    Parameters
    ----------
    integrand : sympy.Expr
        ``f(delta; x_r, k_c)``, must vanish like ``delta`` at ``delta = 0`` (an
        IBLF integrand ``delta * g``), in the symbols :data:`DELTA`,
        :data:`X_R`, :data:`K_C`.
    order : int
        Taylor terms of ``g`` kept for the near-zero branch.
    limits : bool or "sympy"
        ``True``: ``rho_limit``/``omega_limit`` by L'Hopital on the closed forms (Remark 1's
        method); ``"sympy"``: by ``sympy.limit`` (slow, may not terminate for some integrands);
        ``False``: from the Taylor coefficients (``g_0`` and 0, by construction).

    Returns
    -------
    BLFDerivation

    Raises
    ------
    BLFIntegrationError
        If SymPy cannot close the integral, or the integrand is not of the form
        ``delta * g`` with ``g`` finite at ``delta = 0``; the message names the integrand.
    ValueError
        If ``order < 2``.
    """
    integrand = sp.sympify(integrand)
    extra = integrand.free_symbols - {DELTA, X_R, K_C}
    if extra:
        raise BLFIntegrationError(
            f"integrand {integrand} has symbols {sorted(map(str, extra))} besides delta, x_r, k_c")
    if not order >= 2:
        raise ValueError(f"order must be >= 2, got {order}")
    g = sp.cancel(integrand / DELTA)
    g0 = sp.simplify(g.subs(DELTA, 0))
    if g0.has(sp.zoo, sp.oo, sp.nan) or g0 == 0 and sp.simplify(g) == 0:
        raise BLFIntegrationError(f"integrand {integrand} is not delta * g(delta) with g finite at 0")
    anti = sp.integrate(integrand, DELTA)
    if anti.has(sp.Integral):
        raise BLFIntegrationError(f"SymPy could not integrate the BLF integrand {integrand} in delta")
    anti = _real_logs(anti, DELTA)
    V = _definite(anti)
    dV_dz1 = integrand.subs(DELTA, Z1)
    dV_dxr = _tidy(sp.diff(V, X_R))
    dV_dkc = _tidy(sp.diff(V, K_C))
    gain = g.subs(DELTA, Z1)
    rho = _tidy(gain - dV_dxr / Z1)
    omega = _tidy(dV_dkc / Z1 + Z1 * gain / K_C)
    taylor, t_xr, t_kc = _taylor(g, order)
    taylor_g0 = taylor[0]
    if limits == "sympy":
        rho_lim = sp.simplify(sp.limit(rho, Z1, 0))
        omega_lim = sp.simplify(sp.limit(omega, Z1, 0))
    elif limits:
        # L'Hopital (Remark 1's method) on the derived closed forms: dV/dx_r and dV/dk_c vanish at z1 = 0
        rho_lim = sp.simplify(gain.subs(Z1, 0) - sp.diff(dV_dxr, Z1).subs(Z1, 0))
        omega_lim = sp.simplify(sp.diff(dV_dkc, Z1).subs(Z1, 0))
    else:
        rho_lim, omega_lim = taylor_g0, sp.Integer(0)
    return BLFDerivation(integrand, V, dV_dz1, dV_dxr, dV_dkc, gain, rho, omega, rho_lim, omega_lim,
                         taylor, t_xr, t_kc)


@lru_cache(maxsize=4)
def derive_paper(order: int = 16, limits: bool = True) -> BLFDerivation:
    """:func:`derive` for the paper's integrand (s3_2), cached.

    Parameters
    ----------
    order : int
        Taylor terms of the gain for the near-zero branch.
    limits : bool or "sympy"
        How the z1 -> 0 limits are taken (see :func:`derive`).

    Returns
    -------
    BLFDerivation
    """
    return derive(paper_integrand(), order=order, limits=limits)


