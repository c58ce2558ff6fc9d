"""The control-effort proxy of the gain design: the law (s3_14)'s feedback at the initial state, per axis.

At ``t = 0`` the tracking error ``z_1(0) = x(0) - x_r(0)`` and the barrier gain ``g(0)`` do not depend on the
gains; the stabilising function (s3_9) then gives ``|z_2(0)| = |dx(0) - alpha(0)| <= a_i`` with

    a_i = |dx_i(0)| + |dx_r,i(0)| + kappa1_i e_i + theta1_i e_i^(2p-1) g_i^(p-1) + theta2_i e_i^(2q-1) g_i^(q-1)

(``e_i = |z_1,i(0)|``, in the ``q``-terms ``max(e_i, eps)`` as the regularised law; ``rho/g = 1`` taken for
the feed-forward), and the proxy of ``|u_i(0)|`` is

    u_i = g_i e_i + k1_i a_i + 2^(-p) k2_i a_i^(2p-1) + 2^(-q) k3_i a_i^(2q-1)
          [+ |G_x,i(0)| + ||M_x(0)||_inf |dz1_i(0)| (kappa1_i + (2p-1) theta1_i e_i^(2p-2) + (2q-1) theta2_i e_i^(2q-2))
           for the model-based law, whose u carries G_x + M_x dalpha]

(the NN law's ``W(0) = 0``). It is a generalised posynomial of the gains: log-log convex, so the design NLP
stays convex in the log-gains. It is a proxy, not a bound: the design checks ``max |u|`` in the loop and
calibrates the proxy by the measured ratio (:mod:`fxtsym.tuning._design`).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from fxtsym.config import Scenario

__all__ = ["InitialState", "initial_state", "effort_proxy", "proxy_values"]


@dataclass(frozen=True)
class InitialState:
    """The gain-independent quantities of the loop at ``t = 0`` that the effort proxy uses."""

    e: tuple
    """``|z_1,i(0)| = |x_i(0) - x_r,i(0)|`` [m] per axis."""
    g: tuple
    """Barrier gain ``g_i(0)`` of (s3_3) per axis (1 at the centre of the paper's barrier)."""
    ff: tuple
    """``|dx_i(0)| + |dx_r,i(0)|`` [m/s]: the feed-forward part of ``|z_2(0)|``."""
    dz1: tuple
    """``|dz_1,i(0)| = |dx_i(0) - dx_r,i(0)|`` [m/s]."""
    gx: tuple
    """``|G_x,i(q(0))|`` [N] (model-based law only)."""
    mx_norm: float
    """``||M_x(q(0))||_inf`` [kg] (model-based law only)."""
    model_based: bool
    """The law carries ``G_x + M_x dalpha + C_x alpha`` (``fxt``) or an NN instead (``fxt-nn``)."""
    u0: tuple
    """``|u_i(0)|`` of the scenario's own gains, from the controller itself (a check of the proxy)."""
    eps: float
    """``[controller] eps``: ``sig(z_1)^(2q-1)`` in ``alpha`` has the slope ``eps^(2q-2)`` at 0, so the
    ``q``-terms use ``max(e_i, eps)``."""


def initial_state(scenario: Scenario, controller: str) -> InitialState:
    """:class:`InitialState` of ``controller`` on ``scenario`` (one controller evaluation at ``t = 0``).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
        ``"fxt"`` or ``"fxt-nn"``.

    Returns
    -------
    InitialState
    """
    from fxtsym.laws.controllers import build_controller

    ctrl = build_controller(controller, scenario)
    X0 = ctrl.initial_state()
    n, m = ctrl.n, ctrl.m
    q, dq, xa, W = X0[:n], X0[n:2 * n], X0[2 * n:2 * n + 2 * m], X0[2 * n + 2 * m:]
    out = ctrl.step(t=0.0, q=q, dq=dq, fe=np.zeros(m), xa=xa, W=W)
    o = {k: np.asarray(v, dtype=float).ravel() for k, v in out.items()}
    zeros = np.zeros(m)
    if scenario.constraints.asymmetric:
        d = ctrl.design(eta1=o["x"], eta2=o["dx"], x_r=o["x_r"], dx_r=o["dx_r"], ddx_r=o["ddx_r"], k_l=o["lower"],
                        dk_l=zeros, ddk_l=zeros, k_u=o["upper"], dk_u=zeros, ddk_u=zeros)
    else:
        d = ctrl.design(eta1=o["x"], eta2=o["dx"], x_r=o["x_r"], dx_r=o["dx_r"], ddx_r=o["ddx_r"], k_c=o["k_c"],
                        dk_c=o["dk_c"], ddk_c=zeros)
    g = np.asarray(d["gain"], dtype=float).ravel()
    tf = ctrl.task.function()(q, dq)
    Mx = np.asarray(tf[8], dtype=float)
    Gx = np.asarray(tf[10], dtype=float).ravel()
    fl = lambda a: tuple(float(x) for x in a)  # noqa: E731
    return InitialState(fl(np.abs(o["z1"])), fl(g), fl(np.abs(o["dx"]) + np.abs(o["dx_r"])),
                        fl(np.abs(o["dx"] - o["dx_r"])), fl(np.abs(Gx)), float(np.abs(Mx).sum(axis=1).max()),
                        not ctrl.nn, fl(np.abs(o["u"])), float(ctrl.options.eps))


def effort_proxy(s0: InitialState, theta1, theta2, kappa1, k1, k2, k3, p, q) -> list:
    """The proxy of ``|u_i(0)|`` per axis (module docstring) as CasADi expressions (or floats).

    Parameters
    ----------
    s0 : InitialState
    theta1, theta2, kappa1, k1, k2, k3 : sequence
        Per-axis gains (CasADi scalars or floats).
    p, q : float or casadi expression
        ``p_c``, ``q_c``.

    Returns
    -------
    list
        One expression per axis [N].
    """
    out = []
    for i, (e, g, ff) in enumerate(zip(s0.e, s0.g, s0.ff)):
        eq = max(e, s0.eps, 1e-12)  # the regularised sig(z1)^(2q-1): finite slope eps^(2q-2) at 0
        a = ff + kappa1[i] * e + theta1[i] * e ** (2 * p - 1) * g ** (p - 1) + theta2[i] * eq ** (2 * q - 1) * g ** (q - 1)
        u = g * e + k1[i] * a + 2 ** (-p) * k2[i] * a ** (2 * p - 1) + 2 ** (-q) * k3[i] * a ** (2 * q - 1)
        if s0.model_based:
            slope = kappa1[i] + (2 * p - 1) * theta1[i] * e ** (2 * p - 2) * g ** (p - 1) \
                + (2 * q - 1) * theta2[i] * eq ** (2 * q - 2) * g ** (q - 1)
            u = u + s0.gx[i] + s0.mx_norm * s0.dz1[i] * slope
        out.append(u)
    return out


def proxy_values(s0: InitialState, gains, p: float, q: float) -> np.ndarray:
    """:func:`effort_proxy` evaluated for a :class:`fxtsym.config.Gains`.

    Parameters
    ----------
    s0 : InitialState
    gains : fxtsym.config.Gains
    p, q : float
        ``p_c``, ``q_c``.

    Returns
    -------
    numpy.ndarray
        One value per axis [N].
    """
    g = gains
    return np.array([float(ca.DM(x)) for x in effort_proxy(s0, g.theta1, g.theta2, g.kappa1, g.k1, g.k2, g.k3, p, q)])
