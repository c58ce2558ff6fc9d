"""The stabilising function (s3_9) of the TVIBLF backstepping and its total time derivative.

Built once per distinct set of gains and readings (cached) as a ``casadi.Function``
``design(eta1, eta2, x_r, dx_r, ddx_r, k_c, dk_c, ddk_c) -> alpha, dalpha, gain, V1``
(per axis) over the symbolic core :mod:`fxtsym.blf`.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import sympy as sp

from fxtsym import blf
from fxtsym.rbfnn import signed_power

__all__ = ["design_function"]


def _printed_omega_sx(z1, xr, k, order: int = 4, tau: float = 1e-3):
    """(s3_7) *as printed* (reading ``omega="printed"``), with a SymPy Taylor branch near ``z1 = 0``."""
    from fxtsym.printed import printed_omega  # the single transcription of (s3_7)

    expr = printed_omega()
    Z, XR, K = blf.Z1, blf.X_R, blf.K_C
    ser = sp.series(expr, Z, 0, order).removeO()
    radius = tau * (ca.fabs(k) - ca.fabs(xr))
    near = ca.fabs(z1) < radius
    zf = ca.if_else(near, radius, z1)
    far = blf.sympy_to_casadi(expr, {Z: zf, XR: xr, K: k})
    nr = blf.sympy_to_casadi(ser, {Z: z1, XR: xr, K: k})
    return ca.if_else(near, nr, far)


@lru_cache(maxsize=64)
def design_function(m: int, theta1: tuple, theta2: tuple, kappa1: tuple, p_c: float, q_c: float,
                     exponent: str, omega: str, eps: float, fixed_time: bool, blf_order: int,
                     blf_tau: float) -> ca.Function:
    syms = {nm: ca.SX.sym(nm, m) for nm in ("eta1", "eta2", "x_r", "dx_r", "ddx_r", "k_c", "dk_c", "ddk_c")}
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
        alpha = (alpha
                 - ca.DM(list(theta1)) * signed_power(z1, 2 * p_c - 1) * ca.power(k2, p_c - 1) / ca.power(D, e1)
                 - ca.DM(list(theta2)) * signed_power(z1, 2 * q_c - 1, eps) * ca.power(k2, q_c - 1)
                 / ca.power(D, e2))
    args = ca.vertcat(eta1, xr, dxr, k, dk)
    rates = ca.vertcat(syms["eta2"], dxr, syms["ddx_r"], dk, syms["ddk_c"])
    dalpha = ca.jtimes(alpha, args, rates)
    names = list(syms)
    return ca.Function("design", [syms[nm] for nm in names], ca.cse([alpha, dalpha, core["gain"], core["V"]]),
                       names, ["alpha", "dalpha", "gain", "V1"])
