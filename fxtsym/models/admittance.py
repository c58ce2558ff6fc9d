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

Both can instead be given as formulas in ``t`` (issue 18): ``[admittance] fe`` (one per task axis,
replacing the trapezoid) and ``[trajectory] x_d`` (replacing the circle; ``dx_d``, ``ddx_d`` are then
SymPy's exact derivatives); see :mod:`fxtsym.config._signals`. The same CasADi translation feeds the
controllers, the simulator, the code generation and the NumPy twins here.

For a 3-link arm the task space is the planar pose ``(x, y, phi)``; the
orientation reference ``phi_d(t) = offset + amp sin(freq t)`` is
``Trajectory.orientation`` (the ``phi_offset``, ``phi_amp``, ``phi_freq`` keys
of ``[trajectory]``) unless an explicit :class:`~fxtsym.config.OrientationRef`
is passed.
"""
from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

# OrientationRef lives in fxtsym.config; re-exported here so `from fxtsym.models.admittance import OrientationRef` keeps working
from fxtsym.config import Admittance, ConfigError, OrientationRef, Scenario, Trajectory
from fxtsym.config._signals import parse_signal, reference_derivatives

__all__ = ["OrientationRef", "human_force_sx", "human_force", "desired_sx", "desired", "casadi_signal",
           "admittance_accel", "admittance_function", "reference_trajectory", "reference_step", "spike_force_sx",
           "spike_force", "spike_parameters"]


def casadi_signal(exprs, t):
    """Formulas of ``[admittance] fe`` / ``[trajectory] x_d`` (SymPy, in ``fxtsym.config.T``) as a CasADi column.

    Parameters
    ----------
    exprs : sequence of sympy.Expr
    t : casadi.SX or casadi.MX or float
        Time [s].

    Returns
    -------
    casadi.SX or casadi.MX or casadi.DM
        ``len(exprs)`` entries (``+ 0 t`` keeps a constant a function of ``t``).
    """
    from fxtsym.blf import sympy_to_casadi
    from fxtsym.config import T

    return ca.vertcat(*[sympy_to_casadi(e, {T: t}) + 0 * t for e in exprs])


@lru_cache(maxsize=64)
def _force_function(texts: tuple) -> ca.Function:
    t = ca.SX.sym("t")
    return ca.Function("fe", [t], [casadi_signal([parse_signal(e) for e in texts], t)])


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
    """Human force (fe) as a CasADi expression.

    Parameters
    ----------
    t : casadi.SX or casadi.MX or float
        Time [s] (scalar).
    adm : fxtsym.config.Admittance
        Force scalings ``a_i`` and ramp times of ``[admittance]``.

    Returns
    -------
    casadi.SX or casadi.MX
        Column ``f_e(t)`` [N], one entry per entry of ``adm.a``.
    """
    if adm.fe:  # formulas of [admittance] fe replace the trapezoid
        return casadi_signal([parse_signal(e) for e in adm.fe], t)
    s = _force_profile(t, adm, lib=ca)
    return ca.vertcat(*[a * s for a in adm.a])


def human_force(t, adm: Admittance) -> np.ndarray:
    """Human force (fe) evaluated in NumPy.

    Parameters
    ----------
    t : float or array_like
        Times [s].
    adm : fxtsym.config.Admittance
        Force scalings ``a_i`` and ramp times of ``[admittance]``.

    Returns
    -------
    numpy.ndarray
        ``f_e`` [N], shape ``(len(t), len(adm.a))`` (``len(adm.fe)`` columns when ``fe`` is given).
    """
    if adm.fe:  # the CasADi translation the loop runs, evaluated on the grid
        t = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        return np.asarray(_force_function(tuple(adm.fe)).map(t.size)(t.reshape(1, -1))).T.reshape(t.size, -1)
    s = _force_profile(np.atleast_1d(np.asarray(t, dtype=float)), adm, lib=np)
    return s[:, None] * np.asarray(adm.a)[None, :]


def spike_parameters(spikes, m: int) -> np.ndarray:
    """The force spikes of ``[perturbation] spikes`` as one flat vector ``[amp (m), start, duration]`` per spike.

    Parameters
    ----------
    spikes : sequence of fxtsym.config.ForceSpike
    m : int
        Task axes.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(spikes) (m + 2),)``.
    """
    return np.array([v for sp in spikes for v in (*sp.amp[:m], sp.start, sp.duration)], dtype=float)


def spike_force_sx(t, params, m: int):
    """Sum of rectangular force pulses ``amp_j`` on ``start_j <= t < start_j + duration_j`` (CasADi).

    Parameters
    ----------
    t : casadi.SX or float
        Time [s].
    params : casadi.SX or casadi.DM or array_like
        :func:`spike_parameters` (numbers or symbols).
    m : int
        Task axes.

    Returns
    -------
    casadi.SX
        ``m`` entries [N] (zero without spikes).
    """
    k = m + 2
    n_sp = int(params.shape[0] if hasattr(params, "shape") else len(params)) // k
    out = ca.SX.zeros(m, 1) if n_sp == 0 else 0
    for j in range(n_sp):
        p = params[j * k:(j + 1) * k]
        on = ca.logic_and(t >= p[m], t < p[m] + p[m + 1])
        out = out + ca.if_else(on, p[:m], ca.DM.zeros(m))
    return out


def spike_force(t, spikes, m: int) -> np.ndarray:
    """:func:`spike_force_sx` in NumPy (for the logged ``f_e``).

    Parameters
    ----------
    t : array_like
        Times [s].
    spikes : sequence of fxtsym.config.ForceSpike
    m : int
        Task axes.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(t), m)``.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.zeros((t.size, m))
    for sp in spikes:
        on = (t >= sp.start) & (t < sp.start + sp.duration)
        out[on] += np.asarray(sp.amp[:m], dtype=float)
    return out


def _orientation(traj: Trajectory, orientation: OrientationRef | None) -> OrientationRef:
    """The explicit ``orientation`` if given, else ``phi_d`` of ``[trajectory]``."""
    return traj.orientation if orientation is None else orientation


def _desired_expr(t, traj: Trajectory, m: int, orientation: OrientationRef | None):
    if traj.x_d:  # formulas of [trajectory] x_d replace the circle (and phi_d if they give it); any m
        return _formula_reference(t, traj, m, orientation)[0]
    if m not in (2, 3):
        raise ConfigError([f"the circle (xd) is a tip path of m = 2 (position) or 3 (pose) axes; the task has m = {m}: "
                           "give [trajectory] x_d, one formula per axis"])
    cx, cy = traj.center
    xd = [cx + traj.radius * ca.cos(traj.omega * t), cy + traj.radius * ca.sin(traj.omega * t)]
    if m == 3:
        o = _orientation(traj, orientation)
        xd.append(o.offset + o.amp * ca.sin(o.freq * t))
    return ca.vertcat(*xd)


def _formula_reference(t, traj: Trajectory, m: int, orientation: OrientationRef | None) -> tuple:
    """``x_d, dx_d, ddx_d`` of ``[trajectory] x_d``: SymPy's derivatives translated to CasADi.

    A pose task with 2 formulas (x, y) takes ``phi_d`` of the ``phi_*`` keys (or ``orientation``),
    differentiated by CasADi AD as for the circle.
    """
    if not (len(traj.x_d) == m or m == 3 and len(traj.x_d) == 2):
        raise ConfigError([f"[trajectory] x_d has {len(traj.x_d)} entries, the task has m = {m} axes"])
    d = [reference_derivatives(e) for e in traj.x_d]
    parts = [casadi_signal([v[k] for v in d], t) for k in range(3)]
    if len(traj.x_d) < m:
        o = _orientation(traj, orientation)
        phi = o.offset + o.amp * ca.sin(o.freq * t) + 0 * t
        dphi = ca.jacobian(phi, t)
        parts = [ca.vertcat(parts[0], phi), ca.vertcat(parts[1], dphi), ca.vertcat(parts[2], ca.jacobian(dphi, t))]
    return tuple(parts)


def desired_sx(t, traj: Trajectory, m: int = 2, orientation: OrientationRef | None = None):
    """Desired trajectory (xd) and its exact first and second time derivatives.

    The circle is differentiated by CasADi AD in ``t``; the formulas of ``[trajectory] x_d`` by SymPy.

    Parameters
    ----------
    t : casadi.SX
        Scalar symbol (the derivatives are taken with respect to it).
    traj : fxtsym.config.Trajectory
        Circle of (xd) or the formulas ``x_d`` and, for ``m = 3``, the orientation ``phi_d``
        (``traj.orientation``; unused when ``x_d`` has 3 entries).
    m : int
        Task dimension: 2 = (xd) as printed; 3 = (xd) plus ``phi_d``.
    orientation : fxtsym.config.OrientationRef, optional
        Overrides ``traj.orientation`` for ``m = 3``; ignored for ``m = 2``.

    Returns
    -------
    x_d, dx_d, ddx_d : casadi.SX
        Columns of length ``m``: position (pose), velocity, acceleration.

    Raises
    ------
    fxtsym.config.ConfigError
        If ``m`` is not 2 or 3.
    """
    if traj.x_d:  # SymPy's exact derivatives of the formulas
        return _formula_reference(t, traj, m, orientation)
    xd = _desired_expr(t, traj, m, orientation)
    dxd = ca.jacobian(xd, t)
    ddxd = ca.jacobian(dxd, t)
    return xd, dxd, ddxd


def desired(t, traj: Trajectory, m: int = 2, orientation: OrientationRef | None = None) -> np.ndarray:
    """Desired trajectory (xd) evaluated in NumPy.

    Parameters
    ----------
    t : float or array_like
        Times [s].
    traj : fxtsym.config.Trajectory
        Circle of (xd) and, for ``m = 3``, the orientation ``phi_d`` (``traj.orientation``).
    m : int
        Task dimension (2 or 3), as in :func:`desired_sx`.
    orientation : fxtsym.config.OrientationRef, optional
        Overrides ``traj.orientation`` for ``m = 3``.

    Returns
    -------
    numpy.ndarray
        ``x_d``, shape ``(len(t), m)``.

    Raises
    ------
    fxtsym.config.ConfigError
        If ``m`` is not 2 or 3.
    """
    ts = ca.SX.sym("t")
    f = ca.Function("xd", [ts], [_desired_expr(ts, traj, m, orientation)])
    t = np.atleast_1d(np.asarray(t, dtype=float))
    return np.asarray(f.map(t.size)(t.reshape(1, -1))).T


def admittance_accel(xa, fe, x_d, dx_d, ddx_d, adm: Admittance):
    """Reference acceleration ``xdd_r`` solved from (eq10).

    Parameters
    ----------
    xa : casadi.SX or casadi.MX
        Admittance state ``[x_r; xd_r]`` (``2 m`` entries).
    fe : casadi.SX or casadi.MX
        Human force (fe), ``m`` entries [N].
    x_d, dx_d, ddx_d : casadi.SX or casadi.MX
        Desired trajectory (xd) and its first two time derivatives, ``m`` entries each.
    adm : fxtsym.config.Admittance
        ``k_m``, ``k_b``, ``k_k`` of (eq10); the first ``m`` entries are used.

    Returns
    -------
    dxa : casadi.SX or casadi.MX
        State rate ``[xd_r; xdd_r]`` (``2 m`` entries).
    ddx_r : casadi.SX or casadi.MX
        ``xdd_r`` (``m`` entries).

    Raises
    ------
    fxtsym.config.ConfigError
        If ``km``, ``kb`` or ``kk`` has fewer than ``m`` entries.
    """
    m = x_d.shape[0]
    short = [f"[admittance] {k} has {len(getattr(adm, k))} entries, the task has m = {m} axes"
             for k in ("km", "kb", "kk") if len(getattr(adm, k)) < m]
    if short:
        raise ConfigError(short)
    xr, dxr = xa[:m], xa[m:]
    km, kb, kk = (ca.DM(list(v[:m])) for v in (adm.km, adm.kb, adm.kk))
    ddxr = ddx_d + (fe - kb * (dxr - dx_d) - kk * (xr - x_d)) / km
    return ca.vertcat(dxr, ddxr), ddxr


def admittance_function(scenario: Scenario, m: int = 2, orientation: OrientationRef | None = None) -> ca.Function:
    """(eq10) with (xd) as one ``casadi.Function``.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``trajectory`` and ``admittance`` tables are used.
    m : int
        Task dimension (2 or 3), as in :func:`desired_sx`.
    orientation : fxtsym.config.OrientationRef, optional
        Overrides ``scenario.trajectory.orientation`` for ``m = 3``.

    Returns
    -------
    casadi.Function
        ``admittance(t, xa, fe) -> (dxa, x_d, dx_d, ddx_d, ddx_r)``.

    Raises
    ------
    fxtsym.config.ConfigError
        If ``m`` is not 2 or 3, or ``[admittance]`` has fewer than ``m`` gains.
    """
    t, xa, fe = ca.SX.sym("t"), ca.SX.sym("xa", 2 * m), ca.SX.sym("fe", m)
    xd, dxd, ddxd = desired_sx(t, scenario.trajectory, m, orientation)
    dxa, ddxr = admittance_accel(xa, fe, xd, dxd, ddxd, scenario.admittance)
    return ca.Function("admittance", [t, xa, fe], [dxa, xd, dxd, ddxd, ddxr],
                       ["t", "xa", "fe"], ["dxa", "x_d", "dx_d", "ddx_d", "ddx_r"])


def reference_step(scenario: Scenario, dt: float, m: int = 2, orientation: OrientationRef | None = None,
                   substeps: int = 4, n_spikes: int = 0) -> ca.Function:
    """One sample of the RK4 of (eq10) alone, driven by (fe) plus ``n_spikes`` force spikes.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    dt : float
        Sample time [s].
    m : int
        Task dimension.
    orientation : fxtsym.config.OrientationRef, optional
        As for :func:`desired_sx`.
    substeps : int
        RK4 steps per sample.
    n_spikes : int
        Number of force spikes whose :func:`spike_parameters` are the input ``sp``.

    Returns
    -------
    casadi.Function
        ``adm_step(xa, t, sp) -> xa_next``.
    """
    f = admittance_function(scenario, m, orientation)
    t, xa = ca.SX.sym("t"), ca.SX.sym("xa", 2 * m)
    spp = ca.SX.sym("sp", n_spikes * (m + 2))

    def fe(s):
        base = human_force_sx(s, scenario.admittance)[:m]
        return base + spike_force_sx(s, spp, m) if n_spikes else base

    rhs = lambda s, y: f(s, y, fe(s))[0]  # noqa: E731
    h = dt / substeps
    y, s = xa, t
    for _ in range(int(substeps)):
        k1 = rhs(s, y)
        k2 = rhs(s + h / 2, y + h / 2 * k1)
        k3 = rhs(s + h / 2, y + h / 2 * k2)
        k4 = rhs(s + h, y + h * k3)
        y, s = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), s + h
    return ca.Function("adm_step", [xa, t, spp], [y], ["xa", "t", "sp"], ["xa_next"])


def reference_trajectory(scenario: Scenario, t_final: float, dt: float, m: int = 2,
                         orientation: OrientationRef | None = None, substeps: int = 4, spikes=()) -> tuple:
    """Reference ``x_r`` of (eq10) alone, by fixed-step RK4 from ``x_r(0) = x_d(0)`` (cheap pre-check).

    Used to refuse, before the closed loop is run, a bound that crosses the
    reference. RK4 with ``substeps`` per sample on this linear, well-damped
    system is accurate to ~1e-12 m at 1 kHz.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``trajectory`` and ``admittance`` tables are used.
    t_final : float
        End time [s], >= 0; the grid is ``k dt``, ``k = 0 .. round(t_final / dt)``.
    dt : float
        Sampling period [s], > 0.
    m : int
        Task dimension (2 or 3), as in :func:`desired_sx`.
    orientation : fxtsym.config.OrientationRef, optional
        Overrides ``scenario.trajectory.orientation`` for ``m = 3``.
    substeps : int
        RK4 steps per sample, >= 1.
    spikes : sequence of fxtsym.config.ForceSpike
        Force spikes added to (fe) (``[perturbation] spikes``).

    Returns
    -------
    t : numpy.ndarray
        Grid, shape ``(N + 1,)``.
    x_r, dx_r : numpy.ndarray
        Reference position and velocity, shape ``(N + 1, m)``.

    Raises
    ------
    ValueError
        If ``t_final``, ``dt`` or ``substeps`` is out of range.
    fxtsym.config.ConfigError
        If ``m`` is not 2 or 3, or ``[admittance]`` has fewer than ``m`` gains.
    """
    problems = []
    if not (math.isfinite(t_final) and t_final >= 0):
        problems.append(f"t_final must be finite and >= 0, got {t_final}")
    if not (math.isfinite(dt) and dt > 0):
        problems.append(f"dt must be finite and > 0, got {dt}")
    if int(substeps) != substeps or substeps < 1:
        problems.append(f"substeps must be an integer >= 1, got {substeps}")
    if problems:
        raise ValueError("reference_trajectory: " + "; ".join(problems))
    f3 = reference_step(scenario, dt, m, orientation, substeps, len(spikes))
    t, xa = ca.SX.sym("t"), ca.SX.sym("xa", 2 * m)
    step = ca.Function("adm_step", [xa, t], [f3(xa, t, ca.DM(spike_parameters(spikes, m)))])
    n = int(round(t_final / dt))
    grid = np.arange(n + 1) * dt
    xd0 = ca.Function("xd0", [t], list(desired_sx(t, scenario.trajectory, m, orientation)[:2]))(0.0)
    y0 = np.concatenate([np.asarray(xd0[0]).ravel(), np.asarray(xd0[1]).ravel()])
    ys = y0[None, :]
    if n > 0:  # casadi's mapaccum refuses N = 0 (t_final < dt / 2: the grid is t = 0 alone)
        ys = np.hstack([y0[:, None], np.asarray(step.mapaccum("adm_sim", n)(y0, grid[:-1].reshape(1, -1)))]).T
    return grid, ys[:, :m], ys[:, m:]
