"""Reference signals of Section IV: human force (fe), desired trajectory (xd), admittance (eq10).

The admittance model (eq10), per task axis ``i``,

    k_m (xdd_r - xdd_d) + k_b (xd_r - xd_d) + k_k (x_r - x_d) = f_e ,

is integrated as part of the closed-loop state ``xa = [x_r; xd_r]`` (2 m
entries for m task axes); ``xdd_r`` is *solved from (eq10)*, never obtained by
differencing. ``x_d``, ``xd_d``, ``xdd_d`` are exact (CasADi AD in ``t`` of
the closed form (xd)). With ``x_r(0) = x_d(0)``, ``xd_r(0) = xd_d(0)`` the
error ``e = x_r - x_d`` obeys ``k_m e'' + k_b e' + k_k e = f_e`` from rest,
so ``x_r = x_d`` until the force starts at ``t_on`` ("x_d and x_r coincide
when f_e = 0").

The force profile (fe) is generalised to any ramp times: on
``[t_on, t_full)`` it is ``a (1 - cos(pi (t - t_on)/(t_full - t_on)))`` and on
``[t_release, t_off)`` it is ``a (1 + cos(pi (t - t_release)/(t_off - t_release)))``,
which equals the printed ``a (1 - cos pi t)`` / ``a (1 + cos pi t)`` for
Table I's times 20, 21, 30, 31 (checked in the tests) and stays continuous
for others.

For a 3-link arm the task space is the planar pose ``(x, y, phi)``; the
orientation reference ``phi_d(t) = offset + amp sin(freq t)`` is an
:class:`OrientationRef` (config.Trajectory has no field for it yet).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from fxtsym.config import Admittance, ConfigError, Scenario, Trajectory

__all__ = ["OrientationRef", "human_force_sx", "human_force", "desired_sx", "desired",
           "admittance_accel", "admittance_function", "reference_trajectory"]


@dataclass(frozen=True)
class OrientationRef:
    """Orientation reference of a pose task (3-link arm): ``phi_d = offset + amp sin(freq t)`` [rad]."""

    offset: float = 0.0
    """Mean end-effector angle [rad]."""
    amp: float = 0.0
    """Amplitude [rad]."""
    freq: float = 0.0
    """Angular rate [rad/s]."""


def _force_profile(t, adm: Admittance, *, lib):
    """Scalar shape ``s(t)`` of (fe) with ``f_e_i = a_i s(t)`` (NumPy or CasADi via ``lib``)."""
    up = adm.t_full - adm.t_on
    down = adm.t_off - adm.t_release
    ramp_up = 1 - lib.cos(math.pi * (t - adm.t_on) / up) if up > 0 else 2.0 + 0 * t
    ramp_dn = 1 + lib.cos(math.pi * (t - adm.t_release) / down) if down > 0 else 0 * t
    if lib is np:
        t = np.asarray(t, dtype=float)
        return np.select([t < adm.t_on, t < adm.t_full, t < adm.t_release, t < adm.t_off],
                         [0 * t, ramp_up, 2.0 + 0 * t, ramp_dn], 0 * t)
    return ca.if_else(t < adm.t_on, 0,
                      ca.if_else(t < adm.t_full, ramp_up,
                                 ca.if_else(t < adm.t_release, 2.0,
                                            ca.if_else(t < adm.t_off, ramp_dn, 0))))


def human_force_sx(t, adm: Admittance):
    """Human force (fe) as a CasADi column (one entry per axis of ``adm.a``)."""
    s = _force_profile(t, adm, lib=ca)
    return ca.vertcat(*[a * s for a in adm.a])


def human_force(t, adm: Admittance) -> np.ndarray:
    """Human force (fe) in NumPy: shape ``(len(t), m)``."""
    s = _force_profile(np.atleast_1d(np.asarray(t, dtype=float)), adm, lib=np)
    return s[:, None] * np.asarray(adm.a)[None, :]


def _desired_expr(t, traj: Trajectory, m: int, orientation: OrientationRef | None):
    cx, cy = traj.center
    xd = [cx + traj.radius * ca.cos(traj.omega * t), cy + traj.radius * ca.sin(traj.omega * t)]
    if m == 3:
        o = orientation or OrientationRef()
        xd.append(o.offset + o.amp * ca.sin(o.freq * t))
    elif m != 2:
        raise ConfigError([f"task-space dimension must be 2 (position) or 3 (pose), got {m}"])
    return ca.vertcat(*xd)


def desired_sx(t, traj: Trajectory, m: int = 2, orientation: OrientationRef | None = None):
    """Desired trajectory (xd) and its exact first and second time derivatives (AD in ``t``).

    Parameters
    ----------
    t : casadi.SX
        Scalar symbol (the derivatives are taken with respect to it).
    m : int
        Task dimension: 2 = (xd) as printed; 3 = (xd) plus ``phi_d`` of ``orientation``.

    Returns
    -------
    x_d, dx_d, ddx_d : casadi.SX
    """
    xd = _desired_expr(t, traj, m, orientation)
    dxd = ca.jacobian(xd, t)
    ddxd = ca.jacobian(dxd, t)
    return xd, dxd, ddxd


def desired(t, traj: Trajectory, m: int = 2, orientation: OrientationRef | None = None) -> np.ndarray:
    """(xd) in NumPy: shape ``(len(t), m)``."""
    ts = ca.SX.sym("t")
    f = ca.Function("xd", [ts], [_desired_expr(ts, traj, m, orientation)])
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return np.asarray(f.map(t.size)(t.reshape(1, -1))).T


def admittance_accel(xa, fe, x_d, dx_d, ddx_d, adm: Admittance):
    """``xdd_r`` solved from (eq10); returns ``(dxa, ddx_r)`` with ``dxa = [xd_r; xdd_r]``.

    ``xa = [x_r; xd_r]``; all arguments are CasADi columns of the task dimension ``m``
    (``xa`` has ``2 m``).
    """
    m = x_d.shape[0]
    xr, dxr = xa[:m], xa[m:]
    km, kb, kk = (ca.DM(list(v[:m])) for v in (adm.km, adm.kb, adm.kk))
    ddxr = ddx_d + (fe - kb * (dxr - dx_d) - kk * (xr - x_d)) / km
    return ca.vertcat(dxr, ddxr), ddxr


def admittance_function(scenario: Scenario, m: int = 2, orientation: OrientationRef | None = None) -> ca.Function:
    """``casadi.Function`` ``admittance(t, xa, fe) -> (dxa, x_d, dx_d, ddx_d, ddx_r)`` of (eq10)."""
    t, xa, fe = ca.SX.sym("t"), ca.SX.sym("xa", 2 * m), ca.SX.sym("fe", m)
    xd, dxd, ddxd = desired_sx(t, scenario.trajectory, m, orientation)
    dxa, ddxr = admittance_accel(xa, fe, xd, dxd, ddxd, scenario.admittance)
    return ca.Function("admittance", [t, xa, fe], [dxa, xd, dxd, ddxd, ddxr],
                       ["t", "xa", "fe"], ["dxa", "x_d", "dx_d", "ddx_d", "ddx_r"])


def reference_trajectory(scenario: Scenario, t_final: float, dt: float, m: int = 2,
                         orientation: OrientationRef | None = None, substeps: int = 4) -> tuple:
    """``(t, x_r, dx_r)`` on the grid ``k dt`` by fixed-step RK4 of (eq10) alone (cheap pre-check).

    Used to refuse, before the closed loop is run, a bound that crosses the
    reference. RK4 with ``substeps`` per sample on this linear, well-damped
    system is accurate to ~1e-12 m at 1 kHz.
    """
    f = admittance_function(scenario, m, orientation)
    t, xa = ca.SX.sym("t"), ca.SX.sym("xa", 2 * m)
    fe = lambda s: human_force_sx(s, scenario.admittance)[:m]  # noqa: E731
    rhs = lambda s, y: f(s, y, fe(s))[0]  # noqa: E731
    h = dt / substeps
    y, s = xa, t
    for _ in range(substeps):
        k1 = rhs(s, y)
        k2 = rhs(s + h / 2, y + h / 2 * k1)
        k3 = rhs(s + h / 2, y + h / 2 * k2)
        k4 = rhs(s + h, y + h * k3)
        y, s = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), s + h
    step = ca.Function("adm_step", [xa, t], [y])
    n = int(round(t_final / dt))
    grid = np.arange(n + 1) * dt
    xd0 = ca.Function("xd0", [t], list(desired_sx(t, scenario.trajectory, m, orientation)[:2]))(0.0)
    y0 = np.concatenate([np.asarray(xd0[0]).ravel(), np.asarray(xd0[1]).ravel()])
    ys = np.asarray(step.mapaccum("adm_sim", n)(y0, grid[:-1].reshape(1, -1)))
    ys = np.hstack([y0[:, None], ys]).T
    return grid, ys[:, :m], ys[:, m:]
