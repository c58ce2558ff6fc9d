"""The stabilising function (s3_9) of the TVIBLF backstepping and its total time derivative.

Built once per distinct set of gains, readings and barrier (cached) as a ``casadi.Function`` per
axis over the symbolic core :mod:`fxtsym.blf`:

* symmetric bounds ``|eta1| < k_c``: ``design(eta1, eta2, x_r, dx_r, ddx_r, k_c, dk_c, ddk_c)``;
* asymmetric bounds ``k_l < eta1 < k_u``:
  ``design(eta1, eta2, x_r, dx_r, ddx_r, k_l, dk_l, ddk_l, k_u, dk_u, ddk_u)``;

both ``-> alpha, dalpha, gain, V1``. For any barrier ``f = delta g``, (s3_3) reads
``dV1/dt = z1 g (z2 + alpha - dx_r) + V_xr dx_r + sum_b V_kb dk_b`` and

    alpha = (rho dx_r - sum_b (V_kb/z1) dk_b)/g - kappa1 z1 - theta1 sig(z1)^(2p-1) g^(p-1)
            - theta2 sig(z1)^(2q-1) g^(q-1)

(``rho = g - V_xr/z1``) gives ``dV1/dt = z1 g z2 - kappa1 z1^2 g - theta1 (z1^2 g)^p
- theta2 (z1^2 g)^q``, i.e. (s3_10). For the paper's ``g = k^2/D``, ``D = k^2 - eta1^2``, this is
(s3_9) with the exponents ``p-1, q-1`` of ``D`` (reading ``alpha_exponent="consistent"``);
``"printed"`` divides both fixed-time terms by ``D^2`` (the printed ``D^(p+1)``), with
``D = (k_u - eta1)(eta1 - k_l)`` for asymmetric bounds. ``dalpha`` is the total time derivative by
CasADi forward AD (:func:`casadi.jtimes`) through every argument.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

from fxtsym import blf  # lazy: the SymPy core is imported when a law is built
from fxtsym.laws.rbfnn import signed_power

__all__ = ["design_function", "SYMMETRIC_INPUTS", "ASYMMETRIC_INPUTS", "OUTPUTS"]

#: inputs of the symmetric design Function
SYMMETRIC_INPUTS = ("eta1", "eta2", "x_r", "dx_r", "ddx_r", "k_c", "dk_c", "ddk_c")
#: inputs of the asymmetric design Function
ASYMMETRIC_INPUTS = ("eta1", "eta2", "x_r", "dx_r", "ddx_r", "k_l", "dk_l", "ddk_l", "k_u", "dk_u", "ddk_u")
#: outputs of both
OUTPUTS = ("alpha", "dalpha", "gain", "V1")


def _printed_omega_sx(z1, xr, k, order: int = 4, tau: float = 1e-3):
    """(s3_7) *as printed* (reading ``omega="printed"``), with a SymPy Taylor branch near ``z1 = 0``."""
    import sympy as sp

    from fxtsym.laws.printed import printed_omega  # the single transcription of (s3_7)

    expr = printed_omega()
    Z, XR, K = blf.Z1, blf.X_R, blf.K_C
    ser = sp.series(expr, Z, 0, order).removeO()
    radius = tau * (ca.fabs(k) - ca.fabs(xr))
    near = ca.fabs(z1) < radius
    zf = ca.if_else(near, radius, z1)
    far = blf.sympy_to_casadi(expr, {Z: zf, XR: xr, K: k})
    nr = blf.sympy_to_casadi(ser, {Z: z1, XR: xr, K: k})
    return ca.if_else(near, nr, far)


#: fuse the powers of each fixed-time term into one ``exp(e log B)`` (:func:`_power_product`);
#: ``False`` builds the term power by power, as printed (kept for the equivalence tests)
_FUSED_POWERS = True


def _power_product(lead, factors):
    """``lead * prod_i b_i^e_i`` (every ``b_i > 0``) with as few libm calls as exact algebra allows.

    Factors whose exponents agree in magnitude share one base (``b^e c^-e = (b/c)^e``); an integer
    exponent becomes multiplications; the rest is one ``exp(sum e log B)``, whose time derivative
    (``dalpha``, forward AD) reuses the ``exp`` and needs no further power: a ``pow`` and its
    derivative's ``pow`` per factor is what dominated the step (issue 9).
    """
    groups = {}
    for b, e in factors:
        # (2q-1-1)/2 and q-1 differ by an ulp in floating point: one exponent (|change| <= 1e-15 |log b|)
        key = next((g for g in groups if abs(g - abs(e)) <= 1e-15 * abs(e)), abs(e))
        num, den = groups.get(key, (1, 1))
        groups[key] = (num * b, den) if e > 0 else (num, den * b)
    out, logs = lead, 0
    for e, (num, den) in groups.items():
        base = num if isinstance(den, int) else (den if isinstance(num, int) else num / den)
        inv = isinstance(num, int)  # only negative exponents: base^-e
        if float(e).is_integer():
            p = ca.constpow(base, int(e))
            out = out / p if inv else out * p
        else:
            logs = logs + (-e if inv else e) * ca.log(base)
    return out if isinstance(logs, int) else out * ca.exp(logs)


def _fixed_term(theta, z1, r, eps, base, e, den=None, e_den=0.0):
    """``theta sig(z1)^r base^e / den^e_den`` of (s3_9), fused (:func:`_power_product`) or as printed."""
    th = ca.DM(list(theta))
    if not _FUSED_POWERS:
        out = th * signed_power(z1, r, eps) * ca.power(base, e)
        return out if den is None else out / ca.power(den, e_den)
    factors = [(base, e)] + ([] if den is None else [(den, -e_den)])
    if r < 1 and eps > 0:  # sig(z1)^r regularised = z1 (z1^2 + eps^2)^((r-1)/2) (rbfnn.signed_power)
        return th * _power_product(z1, [(z1 * z1 + eps * eps, (r - 1) / 2), *factors])
    # an odd integer r is already a polynomial; a real r > 1 keeps sign(z1)|z1|^r (log 0 at z1 = 0)
    return th * _power_product(signed_power(z1, r, eps), factors)


def _fixed_time(z1, gain, D, theta1, theta2, p_c, q_c, eps, exponent):
    """``theta1 sig(z1)^(2p-1) g^(p-1) + theta2 sig(z1)^(2q-1) g^(q-1)``, over ``D^2`` if ``"printed"``."""
    if not _FUSED_POWERS:
        t1 = _fixed_term(theta1, z1, 2 * p_c - 1, 0.0, gain, p_c - 1)
        t2 = _fixed_term(theta2, z1, 2 * q_c - 1, eps, gain, q_c - 1)
        return (t1 + t2) / (D * D) if exponent == "printed" else t1 + t2
    d, e_d = (D, 2.0) if exponent == "printed" else (None, 0.0)
    return (_fixed_term(theta1, z1, 2 * p_c - 1, 0.0, gain, p_c - 1, d, e_d)
            + _fixed_term(theta2, z1, 2 * q_c - 1, eps, gain, q_c - 1, d, e_d))


def _check(exponent, omega, barrier, asymmetric):
    problems = []
    if exponent not in ("consistent", "printed"):
        problems.append(f"exponent must be 'consistent' or 'printed', got {exponent!r}")
    if omega not in ("derived", "printed"):
        problems.append(f"omega must be 'derived' or 'printed', got {omega!r}")
    elif omega == "printed" and (barrier.strip() or asymmetric):
        problems.append("omega='printed' is a reading of the paper's symmetric barrier (s3_7); "
                        "it applies to no user barrier and to no asymmetric bounds")
    if problems:
        raise ValueError("; ".join(problems))


def _function(syms, args, rates, alpha, gain, V):
    dalpha = ca.jtimes(alpha, ca.vertcat(*args), ca.vertcat(*rates))
    names = list(syms)
    return ca.Function("design", [syms[nm] for nm in names], ca.cse([alpha, dalpha, gain, V]), names,
                       list(OUTPUTS))


def _asymmetric(m, theta1, theta2, kappa1, p_c, q_c, exponent, eps, fixed_time, deriv, tau):
    s = {nm: ca.SX.sym(nm, m) for nm in ASYMMETRIC_INPUTS}
    eta1, xr, dxr, kl, dkl, ku, dku = (s[nm] for nm in ("eta1", "x_r", "dx_r", "k_l", "dk_l", "k_u", "dk_u"))
    z1 = eta1 - xr
    core = blf.tviblf_asym_sx(z1, xr, kl, ku, deriv, tau=tau)
    g = core["gain"]
    alpha = (dxr * core["rho"] - dkl * core["omega_l"] - dku * core["omega_u"]) / g - ca.DM(list(kappa1)) * z1
    if fixed_time:
        alpha = alpha - _fixed_time(z1, g, (ku - eta1) * (eta1 - kl), theta1, theta2, p_c, q_c, eps, exponent)
    return _function(s, (eta1, xr, dxr, kl, dkl, ku, dku),
                     (s["eta2"], dxr, s["ddx_r"], dkl, s["ddk_l"], dku, s["ddk_u"]), alpha, g, core["V"])


def _user_symmetric(m, theta1, theta2, kappa1, p_c, q_c, exponent, eps, fixed_time, deriv, tau):
    s = {nm: ca.SX.sym(nm, m) for nm in SYMMETRIC_INPUTS}
    eta1, xr, dxr, k, dk = (s[nm] for nm in ("eta1", "x_r", "dx_r", "k_c", "dk_c"))
    z1 = eta1 - xr
    # the barrier is taken at |k_c| (its domain is k_c > 0), so that the literal (negative) k_c2 of
    # reading kc_sign="literal" is a valid point: then dV/dk_c = sign(k_c) (dV/dk_c)(|k_c|)
    sk = ca.sign(k)
    core = blf.tviblf_sx(z1, xr, sk * k, deriv, tau=tau)
    g = core["gain"]
    alpha = (dxr * core["rho"] - sk * dk * core["omega"]) / g + z1 * dk / k - ca.DM(list(kappa1)) * z1
    if fixed_time:
        alpha = alpha - _fixed_time(z1, g, k * k - eta1 * eta1, theta1, theta2, p_c, q_c, eps, exponent)
    return _function(s, (eta1, xr, dxr, k, dk), (s["eta2"], dxr, s["ddx_r"], dk, s["ddk_c"]), alpha, g, core["V"])


@lru_cache(maxsize=64)
def design_function(m: int, theta1: tuple, theta2: tuple, kappa1: tuple, p_c: float, q_c: float,
                    exponent: str, omega: str, eps: float, fixed_time: bool, blf_order: int,
                    blf_tau: float, barrier: str = "", asymmetric: bool = False) -> ca.Function:
    """The stabilising function (s3_9) and its time derivative as a cached ``casadi.Function``.

    Parameters
    ----------
    m : int
        Number of task axes (every input and output has ``m`` entries).
    theta1, theta2 : tuple of float
        Fixed-time gains per axis (used when ``fixed_time``).
    kappa1 : tuple of float
        ``kappa_1`` per axis.
    p_c, q_c : float
        Fixed-time exponents, ``p_c > 1``, ``0 < q_c < 1``.
    exponent : {"consistent", "printed"}
        Reading ``alpha_exponent``: powers ``p-1, q-1`` (for which (s3_9) in (s3_8) gives (s3_10))
        or the printed ``p+1, q+1`` of ``D`` (module docstring).
    omega : {"derived", "printed"}
        Reading ``omega``: the core's derived omega or (s3_7) as printed (paper's symmetric
        barrier only).
    eps : float
        Regularisation length of ``sig(z1)^(2 q_c - 1)`` (differentiated inside ``dalpha``); 0 = exact.
    fixed_time : bool
        Whether the ``theta1``, ``theta2`` terms are included (FxTTVIBLF).
    blf_order : int
        Taylor terms of the core's near-zero branch.
    blf_tau : float
        Taylor-branch radius of the core (fraction of the distance from ``x_r`` to the bound).
    barrier : str
        ``[barrier] integrand`` as SymPy text; ``""`` = the paper's (s3_2), or for asymmetric
        bounds its generalisation :func:`fxtsym.blf.asymmetric_integrand`.
    asymmetric : bool
        Bounds ``k_l < eta1 < k_u`` (inputs :data:`ASYMMETRIC_INPUTS`) instead of ``|eta1| < k_c``
        (:data:`SYMMETRIC_INPUTS`).

    Returns
    -------
    casadi.Function
        Named ``"design"``, inputs :data:`SYMMETRIC_INPUTS` or :data:`ASYMMETRIC_INPUTS`, outputs
        :data:`OUTPUTS` (``alpha``, ``dalpha``, ``gain`` = ``g(z1)``, ``V1`` per axis).

    Raises
    ------
    ValueError
        For an unknown reading, or ``omega="printed"`` with a user barrier or asymmetric bounds.
    fxtsym.blf.BarrierError
        If ``barrier`` fails the core's checks (:func:`fxtsym.blf.barrier_problems`).
    """
    _check(exponent, omega, barrier, asymmetric)
    if asymmetric or barrier.strip():
        deriv = blf.barrier_derivation(barrier, asymmetric=asymmetric, order=blf_order, limits=False)
        build = _asymmetric if asymmetric else _user_symmetric
        return build(m, theta1, theta2, kappa1, p_c, q_c, exponent, eps, fixed_time, deriv, blf_tau)
    # the paper's symmetric barrier, written out ((s3_9) with D = k^2 - eta1^2)
    syms = {nm: ca.SX.sym(nm, m) for nm in SYMMETRIC_INPUTS}
    eta1, xr, dxr, k, dk = (syms[nm] for nm in ("eta1", "x_r", "dx_r", "k_c", "dk_c"))
    z1 = eta1 - xr
    # V, rho, gain are even and omega is odd in k_c (V depends on k_c^2 only), so the core is
    # evaluated at |k_c|: identical for k_c > 0, and the literal (negative) k_c2 keeps the
    # core's stable Taylor branch instead of dividing 0/0 at z1 = 0
    sk = ca.sign(k)
    core = blf.tviblf_sx(z1, xr, sk * k, blf.derive_paper(order=blf_order, limits=False), tau=blf_tau)
    om = sk * core["omega"] if omega == "derived" else _printed_omega_sx(z1, xr, k)
    D = k * k - eta1 * eta1
    k2 = k * k
    alpha = D * dxr * core["rho"] / k2 - D * dk * om / k2 + z1 * dk / k - ca.DM(list(kappa1)) * z1
    if fixed_time:
        e1, e2 = (p_c - 1, q_c - 1) if exponent == "consistent" else (p_c + 1, q_c + 1)
        # k^(2p-2) written (k^2)^(p-1): real also for the literal (negative) k_c2
        alpha = (alpha - _fixed_term(theta1, z1, 2 * p_c - 1, 0.0, k2, p_c - 1, D, e1)
                 - _fixed_term(theta2, z1, 2 * q_c - 1, eps, k2, q_c - 1, D, e2))
    args = ca.vertcat(eta1, xr, dxr, k, dk)
    rates = ca.vertcat(syms["eta2"], dxr, syms["ddx_r"], dk, syms["ddk_c"])
    dalpha = ca.jtimes(alpha, args, rates)
    names = list(syms)
    return ca.Function("design", [syms[nm] for nm in names], ca.cse([alpha, dalpha, core["gain"], core["V"]]),
                       names, ["alpha", "dalpha", "gain", "V1"])
