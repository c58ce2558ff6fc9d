"""Derivation of the asymmetric time-varying IBLF ``k_l(t) < eta1 < k_u(t)`` (beyond the paper).

The integrand is ``f(delta; x_r, k_l, k_u) = delta g(delta + x_r; k_l, k_u)``. The default

    g(eta) = c^2 / ((k_u - eta)(eta - k_l)),   c = (k_u - k_l)/2,

is chosen because (i) it is positive exactly on ``(k_l, k_u)``; (ii) it has a simple pole at each
end, so ``V = int_0^{z1} f`` grows like ``-log`` of the distance to the nearer bound (a barrier) yet
closes in elementary functions, like the paper's; (iii) with ``k_l = -k``, ``k_u = k`` it *is* the
paper's ``k^2/(k^2 - eta^2)`` (so the symmetric law is a special case, tested to 1e-12); (iv) it is
scale-free: ``g = 1`` at the centre of the safe set, as the paper's ``g(0) = 1``, so gains keep
their meaning. With ``z1, x_r, k_l, k_u`` independent, ``dV1/dt`` of (s3_3) becomes

    dV1/dt = z1 g (eta2 - dx_r) + V_xr dx_r + V_kl dk_l + V_ku dk_u,

and the design terms generalise (s3_4)/(s3_6)::

    V_xr = z1 (g(z1) - rho),    V_kl = z1 omega_l,    V_ku = z1 omega_u,

so ``alpha = (rho dx_r - omega_l dk_l - omega_u dk_u)/g - kappa1 z1 - (fixed-time terms)`` turns
``dV1/dt`` into ``z1 g z2 - kappa1 z1^2 g - ...`` exactly as (s3_9) turns (s3_8) into (s3_10). For
``k_l = -k``, ``k_u = k``: ``omega_u - omega_l = omega - z1 g/k`` (the chain rule
``V_kc = V_ku - V_kl``), which is the paper's ``-omega/g + z1/k`` coefficient of ``dk_c`` in (s3_9).
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from fxtsym.blf._derive import (DELTA, X_R, Z1, BLFDomainError, BLFIntegrationError, _definite, _real_logs,
                                _taylor, _tidy)

__all__ = ["K_L", "K_U", "AsymmetricDerivation", "asymmetric_integrand", "derive_asymmetric",
           "derive_asymmetric_default", "check_asymmetric_domain"]

#: lower bound k_l(t)
K_L = sp.Symbol("k_l", real=True)
#: upper bound k_u(t) > k_l(t)
K_U = sp.Symbol("k_u", real=True)


def asymmetric_integrand() -> sp.Expr:
    """The default asymmetric integrand (module docstring), the paper's (s3_2) at ``k_l = -k_c, k_u = k_c``.

    Returns
    -------
    sympy.Expr
        ``delta ((k_u - k_l)/2)^2 / ((k_u - delta - x_r)(delta + x_r - k_l))``.
    """
    eta = DELTA + X_R
    return DELTA * ((K_U - K_L) / 2) ** 2 / ((K_U - eta) * (eta - K_L))


def check_asymmetric_domain(x_r: float, k_l: float, k_u: float, z1: float | None = None, *,
                            name: str = "") -> None:
    """Refuse a point outside the asymmetric BLF's domain ``k_l < x_r < k_u`` (and ``k_l < eta1 < k_u``).

    Parameters
    ----------
    x_r : float
        Reference.
    k_l, k_u : float
        Lower and upper bound, ``k_l < k_u``.
    z1 : float, optional
        Tracking error; if given, ``k_l < z1 + x_r < k_u`` is required.
    name : str
        Where the point comes from, quoted in the message.

    Raises
    ------
    BLFDomainError
        Naming the parameter and the broken condition.
    """
    where = f" ({name})" if name else ""
    if not k_l < k_u:
        raise BLFDomainError(f"k_l{where} must be < k_u, got k_l={k_l!r}, k_u={k_u!r}")
    if not k_l < x_r < k_u:
        raise BLFDomainError(f"x_r{where} must satisfy k_l < x_r < k_u, got x_r={x_r!r}, k_l={k_l!r}, k_u={k_u!r}")
    if z1 is not None and not k_l < z1 + x_r < k_u:
        raise BLFDomainError(f"eta1 = z1 + x_r{where} must satisfy k_l < eta1 < k_u, got eta1={z1 + x_r!r}, "
                             f"k_l={k_l!r}, k_u={k_u!r}")


def asymmetric_points(n: int, seed: int = 7, margin: float = 0.025) -> list:
    """Seeded points ``{k_l, k_u, x_r, z1}`` of the domain, ``margin`` (fraction of the width) from the bounds.

    Parameters
    ----------
    n : int
        Number of points.
    seed : int
        Seed of :class:`random.Random`.
    margin : float
        Minimum distance of ``x_r`` and ``eta1`` from the bounds, as a fraction of ``k_u - k_l``.

    Returns
    -------
    list of dict
        SymPy symbol -> float.
    """
    rng = random.Random(seed)
    pts = []
    for _ in range(n):
        lo = rng.uniform(-2.0, 1.0)
        w = rng.uniform(0.2, 3.0)
        xr = lo + w * rng.uniform(margin, 1 - margin)
        eta = lo + w * rng.uniform(margin, 1 - margin)
        pts.append({K_L: lo, K_U: lo + w, X_R: xr, Z1: eta - xr})
    return pts


@dataclass(frozen=True)
class AsymmetricDerivation:
    """Everything derived from one asymmetric IBLF integrand (module docstring for the definitions).

    Attributes
    ----------
    integrand : sympy.Expr
        ``f(delta; x_r, k_l, k_u)`` in :data:`DELTA`, :data:`X_R`, :data:`K_L`, :data:`K_U`.
    V : sympy.Expr
        Closed-form ``V(z1, x_r, k_l, k_u)``.
    dV_dz1, dV_dxr, dV_dkl, dV_dku : sympy.Expr
        Partial derivatives with ``z1, x_r, k_l, k_u`` independent.
    gain : sympy.Expr
        ``g(z1) = f(z1)/z1``.
    rho, omega_l, omega_u : sympy.Expr
        ``g - V_xr/z1``, ``V_kl/z1``, ``V_ku/z1``.
    rho_limit, omega_l_limit, omega_u_limit : sympy.Expr
        Their limits as ``z1 -> 0``.
    taylor_gain : tuple of sympy.Expr
        Coefficients ``g_j(x_r, k_l, k_u)`` of ``g(delta) = sum_j g_j delta^j``.
    taylor_dxr, taylor_dkl, taylor_dku : tuple of sympy.Expr
        Their partial derivatives in ``x_r``, ``k_l``, ``k_u``.
    gain_regular : bool
        Whether ``gain`` is free of a 0/0 at ``z1 = 0`` (see :class:`fxtsym.blf.BLFDerivation`).
    source : str
        ``"integrand"`` or ``"V"`` (a barrier given as V).
    """

    integrand: sp.Expr
    V: sp.Expr
    dV_dz1: sp.Expr
    dV_dxr: sp.Expr
    dV_dkl: sp.Expr
    dV_dku: sp.Expr
    gain: sp.Expr
    rho: sp.Expr
    omega_l: sp.Expr
    omega_u: sp.Expr
    rho_limit: sp.Expr
    omega_l_limit: sp.Expr
    omega_u_limit: sp.Expr
    taylor_gain: tuple = field(repr=False)
    taylor_dxr: tuple = field(repr=False)
    taylor_dkl: tuple = field(repr=False)
    taylor_dku: tuple = field(repr=False)
    gain_regular: bool = True
    source: str = "integrand"

    @property
    def order(self) -> int:
        """Number of Taylor terms of the gain used near ``z1 = 0``."""
        return len(self.taylor_gain)


def derive_asymmetric(integrand: sp.Expr, *, order: int = 16, limits: bool = True) -> AsymmetricDerivation:
    """Derive V, its partials, rho, omega_l, omega_u and their z1 -> 0 limits from an asymmetric integrand.

    Parameters
    ----------
    integrand : sympy.Expr
        ``f(delta; x_r, k_l, k_u) = delta g`` with ``g`` finite at ``delta = 0``.
    order : int
        Taylor terms of ``g`` kept for the near-zero branch (>= 2).
    limits : bool or "sympy"
        ``True``: L'Hopital on the closed forms; ``"sympy"``: ``sympy.limit``; ``False``: from
        the Taylor coefficients (``g_0``, 0, 0 by construction).

    Returns
    -------
    AsymmetricDerivation

    Raises
    ------
    BLFIntegrationError
        If the integrand has other symbols, is not ``delta g`` with ``g`` finite at 0, or SymPy
        cannot close the integral; the message names the integrand.
    ValueError
        If ``order < 2``.
    """
    integrand = sp.sympify(integrand)
    extra = integrand.free_symbols - {DELTA, X_R, K_L, K_U}
    if extra:
        raise BLFIntegrationError(
            f"integrand {integrand} has symbols {sorted(map(str, extra))} besides delta, x_r, k_l, k_u")
    if not order >= 2:
        raise ValueError(f"order must be >= 2, got {order}")
    g = sp.cancel(integrand / DELTA)
    g0 = sp.simplify(g.subs(DELTA, 0))
    if g0.has(sp.zoo, sp.oo, sp.nan) or g0 == 0 and sp.simplify(g) == 0:
        raise BLFIntegrationError(f"integrand {integrand} is not delta * g(delta) with g finite at 0")
    anti = sp.integrate(integrand, DELTA)
    if anti.has(sp.Integral):
        raise BLFIntegrationError(f"SymPy could not integrate the BLF integrand {integrand} in delta")
    anti = _real_logs(anti, DELTA, asymmetric_points(24), "k_l < eta1 < k_u")
    V = _tidy(_definite(anti))
    gain = g.subs(DELTA, Z1)
    dV = {s: _tidy(sp.diff(V, s)) for s in (X_R, K_L, K_U)}
    rho = _tidy(gain - dV[X_R] / Z1)
    om_l, om_u = _tidy(dV[K_L] / Z1), _tidy(dV[K_U] / Z1)
    taylor, t_xr, t_kl, t_ku = _taylor(g, order, (X_R, K_L, K_U))
    if limits == "sympy":
        lims = tuple(sp.simplify(sp.limit(e, Z1, 0)) for e in (rho, om_l, om_u))
    elif limits:
        # L'Hopital: V_xr, V_kl, V_ku vanish at z1 = 0
        lims = (sp.simplify(gain.subs(Z1, 0) - sp.diff(dV[X_R], Z1).subs(Z1, 0)),
                sp.simplify(sp.diff(dV[K_L], Z1).subs(Z1, 0)), sp.simplify(sp.diff(dV[K_U], Z1).subs(Z1, 0)))
    else:
        lims = (taylor[0], sp.Integer(0), sp.Integer(0))
    return AsymmetricDerivation(integrand, V, integrand.subs(DELTA, Z1), dV[X_R], dV[K_L], dV[K_U], gain,
                                rho, om_l, om_u, *lims, taylor, t_xr, t_kl, t_ku)


@lru_cache(maxsize=4)
def derive_asymmetric_default(order: int = 16, limits: bool = True) -> AsymmetricDerivation:
    """:func:`derive_asymmetric` for :func:`asymmetric_integrand`, cached.

    Parameters
    ----------
    order : int
        Taylor terms of the gain for the near-zero branch.
    limits : bool or "sympy"
        How the z1 -> 0 limits are taken (see :func:`derive_asymmetric`).

    Returns
    -------
    AsymmetricDerivation
    """
    from pathlib import Path

    from fxtsym._io import disk_memo, source_key

    # seconds of SymPy (integrate, cancel, Taylor): kept on disk, keyed by the blf sources and SymPy's version
    srcs = sorted(Path(__file__).parent.glob("*.py"))
    key = source_key(*srcs, extra=f"|{sp.__version__}|{order}|{limits}")
    return disk_memo("sympy", f"asymmetric_{key}", lambda: derive_asymmetric(asymmetric_integrand(), order=order,
                                                                            limits=limits),
                     valid=lambda out: isinstance(out, AsymmetricDerivation))
