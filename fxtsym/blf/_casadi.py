"""Stable CasADi evaluation of the IBLF cores (symmetric and asymmetric), including ``z1 = 0`` exactly.

Near ``z1 = 0`` a Taylor polynomial derived from the integrand's series replaces the closed form
(whose logarithms cancel catastrophically there); the closed form is evaluated at a *safe*
argument in that region so that neither branch of the ``if_else`` ever produces NaN/inf, which
would poison CasADi's derivatives.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from fxtsym.blf._asymmetric import K_L, K_U, AsymmetricDerivation, derive_asymmetric_default
from fxtsym.blf._derive import K_C, X_R, Z1, BLFDerivation, derive_paper

__all__ = ["ASYM_OUTPUTS", "sympy_to_casadi", "tviblf_sx", "tviblf_function", "tviblf_asym_sx",
           "tviblf_asym_function"]


_CASADI_FUNCS: Mapping[str, Callable] = {
    "log": ca.log, "exp": ca.exp, "sqrt": ca.sqrt, "atanh": ca.atanh, "atan": ca.atan,
    "tanh": ca.tanh, "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "Abs": ca.fabs,
    "sign": ca.sign, "log1p": ca.log1p, "asinh": ca.asinh, "sinh": ca.sinh, "cosh": ca.cosh,
    # --- issue 18: the rest of fxtsym.config's FORMULA_FUNCTIONS (bounds, fe, x_d) and Heaviside (fe, x_d);
    # Heaviside(x, H0) is H0 at x = 0 (SymPy's default 1/2: (1 + sign(x))/2 then)
    "asin": ca.asin, "acos": ca.acos, "atan2": ca.atan2,
    "Min": lambda *a: _fold(ca.fmin, a), "Max": lambda *a: _fold(ca.fmax, a),
    "Heaviside": lambda x, h0=0.5: ca.if_else(x > 0, 1, ca.if_else(x < 0, 0, h0)),
    # --- end issue 18
}


def _fold(f, args):
    out = args[0]
    for a in args[1:]:
        out = f(out, a)
    return out


def sympy_to_casadi(expr: sp.Expr, subs: Mapping[sp.Symbol, object]):
    """Translate a SymPy expression into CasADi (SX/MX/DM) by structural recursion.

    Parameters
    ----------
    expr : sympy.Expr
        Expression in symbols, rationals, ``pi``/``E`` and the functions CasADi has.
    subs : mapping
        SymPy symbol -> CasADi expression; every free symbol must be given.

    Returns
    -------
    casadi.SX or casadi.MX or casadi.DM or float
        The same expression in the types of ``subs``.

    Raises
    ------
    KeyError
        If a free symbol has no value in ``subs``.
    NotImplementedError
        If a function has no CasADi counterpart.
    """
    cache: dict = {}

    def rec(e):
        if e in cache:
            return cache[e]
        if e.is_Symbol:
            if e not in subs:
                raise KeyError(f"no CasADi value for symbol {e}")
            out = subs[e]
        elif e.is_Integer or e.is_Rational or e.is_Float:
            out = float(e)
        elif e.is_NumberSymbol:  # pi, E
            out = float(e)
        elif e.is_Add:
            out = 0
            for a in e.args:
                out = out + rec(a)
        elif e.is_Mul:
            out = 1
            for a in e.args:
                out = out * rec(a)
        elif e.is_Pow:
            b, x = e.args
            if x.is_Integer:
                out = ca.constpow(rec(b), int(x)) if int(x) >= 0 else 1 / ca.constpow(rec(b), -int(x))
            else:
                out = ca.power(rec(b), rec(x))
        elif e.func.__name__ in _CASADI_FUNCS:
            out = _CASADI_FUNCS[e.func.__name__](*[rec(a) for a in e.args])
        else:
            raise NotImplementedError(f"cannot translate {e.func.__name__} ({e}) to CasADi")
        cache[e] = out
        return out

    return rec(sp.sympify(expr))


def _horner(coeffs: Sequence, x):
    out = 0
    for c in reversed(coeffs):
        out = out * x + c
    return out


#: Taylor coefficients from the partial fractions of ``g`` (:func:`_pole_form`) where ``g`` has them;
#: ``False`` evaluates the derivation's coefficient expressions one by one (kept for the equivalence tests)
_POLE_TAYLOR = True


@lru_cache(maxsize=32)
def _pole_form(gain: sp.Expr):
    """``g = sum_i A_i (c_i + s_i z1)^(-p_i) + A_0`` (``A``, ``c`` free of ``z1``, ``s_i`` numbers), or ``None``.

    For the paper's (s3_2) ``g = k_c/2 (1/(k_c - eta1) + 1/(k_c + eta1))``: the Taylor coefficients are then
    ``sum_i A_i (-s_i)^j C(p_i + j - 1, j) c_i^(-p_i - j)``, one shared chain of powers of ``1/c_i``
    instead of a separate rational function per coefficient (what dominated the core's operations).
    """
    try:
        if not gain.is_rational_function(Z1):
            return None
        parts = sp.Add.make_args(sp.apart(sp.together(gain), Z1))
    except (sp.PolynomialError, NotImplementedError, TypeError, ValueError):
        return None
    const, poles = sp.Integer(0), []
    for term in parts:
        if not term.has(Z1):
            const += term
            continue
        A, base, p = sp.Integer(1), None, 0
        for f in sp.Mul.make_args(term):
            b, e = f.as_base_exp()
            if not f.has(Z1):
                A *= f
            elif base is None and e.is_Integer and e < 0 and sp.degree(b, Z1) == 1:
                base, p = b, -int(e)
            else:
                return None
        slope = sp.diff(base, Z1)
        if not slope.is_Number or slope == 0:
            return None
        poles.append((A, sp.expand(base.subs(Z1, 0)), float(slope), p))
    return const, tuple(poles)


def _pole_coefficients(form, order: int, params: tuple):
    """Scalar ``casadi.Function`` ``(*params) -> g_j, dg_j/dparam...`` (``j < order``) of :func:`_pole_form`."""
    from math import comb

    const, poles = form
    syms = [ca.SX.sym(str(p)) for p in params]
    sub = dict(zip(params, syms))
    g = [sympy_to_casadi(const, sub) if j == 0 else 0 for j in range(order)]
    for A, c, slope, p in poles:
        a, inv = sympy_to_casadi(A, sub), 1 / sympy_to_casadi(c, sub)
        pw = inv ** p if p > 1 else inv
        for j in range(order):  # pw = c^-(p + j)
            g[j] = g[j] + a * ((-slope) ** j * comb(p + j - 1, j)) * pw
            pw = pw * inv
    g = ca.vertcat(*g)
    return ca.Function("taylor", syms, ca.cse([g] + [ca.jacobian(g, x) for x in syms]))


#: (x_r, bounds...) inside the domain where the pole form is compared with the derivation's coefficients
_CHECK_POINTS = {2: ((0.1, 0.7), (-0.35, 1.3), (0.0, 0.4)),
                 3: ((0.1, -0.8, 0.6), (-0.3, -0.5, 1.1), (0.0, -0.4, 0.4))}


@lru_cache(maxsize=32)
def _checked_pole_coefficients(gain: sp.Expr, lists: tuple, params: tuple):
    """:func:`_pole_coefficients` if it reproduces the derivation's coefficient ``lists``, else ``None``.

    The laws' core must evaluate *the derivation's* Taylor branch (the verifier plants wrong coefficients
    and expects the core to carry them): the pole form is used only where it equals every coefficient at
    :data:`_CHECK_POINTS` to 1e-9 of the largest of its list, and the derivation's expressions otherwise.
    """
    form = _pole_form(gain)
    if form is None:
        return None
    f = _pole_coefficients(form, len(lists[0]), params)
    for pt in _CHECK_POINTS[len(params)]:
        sub = {p: ca.DM(v) for p, v in zip(params, pt)}
        got = [np.asarray(v, float).ravel() for v in f(*pt)]
        for g, cs in zip(got, lists):
            want = np.array([float(sympy_to_casadi(c, sub)) for c in cs])
            if not (np.all(np.isfinite(want)) and np.all(np.abs(g - want) <= 1e-9 * np.max(np.abs(want)))):
                return None
    return f


def _taylor_coefficients(d, pars: tuple, names: tuple) -> tuple:
    """The Taylor coefficient lists ``names`` of ``d`` (``g_j`` and ``dg_j/dp`` for each parameter) in CasADi.

    ``pars`` pairs each parameter symbol (``x_r`` first, then the bounds) with its CasADi value; ``names``
    are the derivation's attributes in the same order (``taylor_gain``, then one per parameter).
    """
    lists = tuple(tuple(getattr(d, nm)) for nm in names)
    f = _checked_pole_coefficients(d.gain, lists, tuple(p for p, _ in pars)) if _POLE_TAYLOR else None
    if f is None:
        sub = dict(pars)
        return tuple([sympy_to_casadi(c, sub) for c in cs] for cs in lists)
    vals = [v for _, v in pars]
    n = vals[0].numel() if hasattr(vals[0], "numel") else 1
    cols = [f(*[v[i] for v in vals]) if n > 1 else f(*vals) for i in range(n)]
    return tuple([ca.vertcat(*[c[q][j] for c in cols]) for j in range(d.order)] for q in range(len(names)))


def _gain(d, gj, z1, near, full: dict, far: dict):
    """``g(z1)``: the closed form, or for a ``g`` with a 0/0 at ``z1 = 0`` (a barrier given as V whose
    ``V_z1/z1`` SymPy does not cancel) its Taylor series ``sum_j g_j z1^j`` near 0 and the closed form at the
    safe argument elsewhere, like every other output of the core."""
    if getattr(d, "gain_regular", True):
        return sympy_to_casadi(d.gain, full)
    return ca.if_else(near, _horner(list(gj), z1), sympy_to_casadi(d.gain, far))


def tviblf_sx(z1, x_r, k_c, deriv: BLFDerivation | None = None, *, tau: float = 0.05) -> dict:
    """CasADi expressions of V, dV/dz1, dV/dx_r, dV/dk_c, rho, omega (elementwise).

    Works on scalars or column vectors (each element an axis ``i``) of SX/MX.

    Near ``z1 = 0`` (``|z1| < tau * (k_c - |x_r|)``, i.e. inside the Taylor
    series' disc of convergence, whose radius is the distance to the
    barrier's pole at ``eta1 = +-k_c``) the Taylor branch

        V     = sum_j g_j z1^(j+2)/(j+2)
        rho   = g(z1) - sum_j (d g_j/d x_r) z1^(j+1)/(j+2)
        omega = sum_j (d g_j/d k_c) z1^(j+1)/(j+2) + z1 g(z1)/k_c

    is used; elsewhere the closed form, evaluated at ``z1`` replaced by a safe
    value inside the near region so that it never returns NaN there.

    Parameters
    ----------
    z1, x_r, k_c : casadi.SX or casadi.MX
        Tracking error, reference and bound (same shape), ``k_c > 0``.
    deriv : BLFDerivation, optional
        The derivation to evaluate; the paper's (s3_2) by default.
    tau : float
        Switch radius as a fraction of ``k_c - |x_r|``; 0.05 balances the
        Taylor truncation ``tau^order`` against the closed form's cancellation
        ``eps / tau^2`` (both ~1e-13 relative, measured in tests).

    Returns
    -------
    dict
        ``V, dV_dz1, dV_dxr, dV_dkc, gain, rho, omega`` -> CasADi expression.
    """
    d = deriv if deriv is not None else derive_paper()
    radius = tau * (k_c - ca.fabs(x_r))
    near = ca.fabs(z1) < radius
    z_far = ca.if_else(near, radius, z1)
    far_subs = {Z1: z_far, X_R: x_r, K_C: k_c}
    cl = {name: sympy_to_casadi(getattr(d, name), far_subs) for name in ("V", "dV_dxr", "dV_dkc", "rho", "omega")}
    gj, gxr, gkc = _taylor_coefficients(d, ((X_R, x_r), (K_C, k_c)), ("taylor_gain", "taylor_dxr", "taylor_dkc"))
    w = [1.0 / (j + 2) for j in range(d.order)]
    gain = _gain(d, gj, z1, near, {Z1: z1, X_R: x_r, K_C: k_c}, {Z1: z_far, X_R: x_r, K_C: k_c})
    V_n = z1 * z1 * _horner([c * wj for c, wj in zip(gj, w)], z1)
    sxr = z1 * _horner([c * wj for c, wj in zip(gxr, w)], z1)
    skc = z1 * _horner([c * wj for c, wj in zip(gkc, w)], z1)
    rho_n = gain - sxr
    omega_n = skc + z1 * gain / k_c
    rho = ca.if_else(near, rho_n, cl["rho"])
    omega = ca.if_else(near, omega_n, cl["omega"])
    return {
        "V": ca.if_else(near, V_n, cl["V"]),
        "dV_dz1": sympy_to_casadi(d.dV_dz1, {Z1: z1, X_R: x_r, K_C: k_c}),
        "dV_dxr": ca.if_else(near, z1 * sxr, cl["dV_dxr"]),
        "dV_dkc": ca.if_else(near, z1 * skc, cl["dV_dkc"]),
        "gain": gain,
        "rho": rho,
        "omega": omega,
    }


def tviblf_function(deriv: BLFDerivation | None = None, *, tau: float = 0.05, name: str = "tviblf") -> ca.Function:
    """Scalar ``casadi.Function`` ``(z1, x_r, k_c) -> (V, dV_dz1, dV_dxr, dV_dkc, gain, rho, omega)``.

    Vectorise with ``.map(N)``. Domain: the constraint set ``|z1 + x_r| < |k_c|``. Outside it the
    barrier is infinite and the outputs are NaN: that NaN is the documented status "outside the set"
    (a CasADi Function cannot raise); callers check the set first, and ``fxtsym.sim`` stops a run at
    its first non-finite value (:class:`fxtsym.SimulationError`).

    Parameters
    ----------
    deriv : BLFDerivation, optional
        The derivation to evaluate; the paper's by default.
    tau : float
        Taylor-branch radius (see :func:`tviblf_sx`).
    name : str
        Name of the Function.

    Returns
    -------
    casadi.Function
    """
    z1, xr, kc = ca.SX.sym("z1"), ca.SX.sym("x_r"), ca.SX.sym("k_c")
    out = tviblf_sx(z1, xr, kc, deriv, tau=tau)
    names = ["V", "dV_dz1", "dV_dxr", "dV_dkc", "gain", "rho", "omega"]
    return ca.Function(name, [z1, xr, kc], [out[n] for n in names], ["z1", "x_r", "k_c"], names)


#: outputs of the asymmetric core, in the order of :func:`tviblf_asym_function`
ASYM_OUTPUTS = ("V", "dV_dz1", "dV_dxr", "dV_dkl", "dV_dku", "gain", "rho", "omega_l", "omega_u")


def tviblf_asym_sx(z1, x_r, k_l, k_u, deriv: AsymmetricDerivation | None = None, *, tau: float = 0.05) -> dict:
    """CasADi expressions of the asymmetric core (elementwise), finite and accurate at ``z1 = 0``.

    The analogue of :func:`tviblf_sx`: near ``z1 = 0`` (``|z1| < tau min(k_u - x_r, x_r - k_l)``,
    inside the disc of convergence of ``g``'s series, whose radius is the distance to the nearer
    pole at ``eta1 = k_l`` or ``k_u``) the Taylor branch

        V       = sum_j g_j z1^(j+2)/(j+2)
        rho     = g(z1) - sum_j (d g_j/d x_r) z1^(j+1)/(j+2)
        omega_b = sum_j (d g_j/d k_b) z1^(j+1)/(j+2),   b in {l, u}

    replaces the closed form, which is evaluated at a safe ``z1`` there. At ``k_l = -k``,
    ``k_u = k`` the radius is the symmetric one, ``tau (k - |x_r|)``.

    Parameters
    ----------
    z1, x_r, k_l, k_u : casadi.SX or casadi.MX
        Tracking error, reference, lower and upper bound (same shape), ``k_l < x_r, eta1 < k_u``.
    deriv : AsymmetricDerivation, optional
        The derivation to evaluate; :func:`fxtsym.blf.derive_asymmetric_default` by default.
    tau : float
        Switch radius as a fraction of the distance from ``x_r`` to the nearer bound.

    Returns
    -------
    dict
        :data:`ASYM_OUTPUTS` -> CasADi expression.
    """
    d = deriv if deriv is not None else derive_asymmetric_default()
    radius = tau * ca.fmin(k_u - x_r, x_r - k_l)
    near = ca.fabs(z1) < radius
    z_far = ca.if_else(near, radius, z1)
    names = ("V", "dV_dxr", "dV_dkl", "dV_dku", "rho", "omega_l", "omega_u")
    cl = {nm: sympy_to_casadi(getattr(d, nm), {Z1: z_far, X_R: x_r, K_L: k_l, K_U: k_u}) for nm in names}
    w = [1.0 / (j + 2) for j in range(d.order)]
    coeffs = _taylor_coefficients(d, ((X_R, x_r), (K_L, k_l), (K_U, k_u)),
                                  ("taylor_gain", "taylor_dxr", "taylor_dkl", "taylor_dku"))

    def series(cs):
        return _horner([c * wj for c, wj in zip(cs, w)], z1)

    full = {Z1: z1, X_R: x_r, K_L: k_l, K_U: k_u}
    gain = _gain(d, coeffs[0], z1, near, full, {Z1: z_far, X_R: x_r, K_L: k_l, K_U: k_u})
    s_xr, s_kl, s_ku = (z1 * series(c) for c in coeffs[1:])
    near_val = {"V": z1 * z1 * series(coeffs[0]), "dV_dxr": z1 * s_xr, "dV_dkl": z1 * s_kl,
                "dV_dku": z1 * s_ku, "rho": gain - s_xr, "omega_l": s_kl, "omega_u": s_ku}
    out = {nm: ca.if_else(near, near_val[nm], cl[nm]) for nm in names}
    out["dV_dz1"] = sympy_to_casadi(d.dV_dz1, full)
    out["gain"] = gain
    return {nm: out[nm] for nm in ASYM_OUTPUTS}


def tviblf_asym_function(deriv: AsymmetricDerivation | None = None, *, tau: float = 0.05,
                         name: str = "tviblf_asym") -> ca.Function:
    """Scalar ``casadi.Function`` ``(z1, x_r, k_l, k_u) -> ASYM_OUTPUTS`` of :func:`tviblf_asym_sx`.

    Parameters
    ----------
    deriv : AsymmetricDerivation, optional
        The derivation to evaluate; the default asymmetric integrand's by default.
    tau : float
        Taylor-branch radius (see :func:`tviblf_asym_sx`).
    name : str
        Name of the Function.

    Returns
    -------
    casadi.Function
    """
    z1, xr, kl, ku = (ca.SX.sym(s) for s in ("z1", "x_r", "k_l", "k_u"))
    out = tviblf_asym_sx(z1, xr, kl, ku, deriv, tau=tau)
    return ca.Function(name, [z1, xr, kl, ku], [out[n] for n in ASYM_OUTPUTS], ["z1", "x_r", "k_l", "k_u"],
                       list(ASYM_OUTPUTS))
