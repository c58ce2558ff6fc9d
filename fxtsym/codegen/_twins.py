"""Python reference twins of the C wrapper, on the in-memory Functions, and example measurements.

Each ``reference_*`` is the logic of ``<prefix>_*`` in the template
``controller.c.in`` (status checks in the order of the codes, the defined
output on failure) evaluated with the CasADi Functions of
:class:`fxtsym.codegen.ControllerCode`; the tests compare the compiled C with
them call by call.
"""
from __future__ import annotations


import casadi as ca
import numpy as np

from fxtsym.codegen._c_code import STATUS

__all__ = ["guard_status", "reference_inputs", "reference_init", "law_arguments", "torque_status",
           "reference_step", "reference_update", "reference_step_update", "zoh_matrices", "reference_loop",
           "measured_rows", "format_rows"]


def _finite(*arrays) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


def guard_status(code, x, xr, lower, upper, detj) -> int:
    """Status of the guard checks on ``x, x_r`` and the set ``lower < . < upper`` (``guard_status`` in C).

    Parameters
    ----------
    code : ControllerCode
        The export (``check_jacobian``, ``det_tol``).
    x, xr, lower, upper : array_like
        Task position, reference and the guard set, one entry per task axis.
    detj : float
        ``det J`` (``sqrt(det(J J^T))`` for a redundant arm).

    Returns
    -------
    int
        ``E_BOUND`` (empty set ``lower_i >= upper_i``), ``E_OUTSIDE``, ``E_SINGULAR`` or ``OK``.
    """
    x, xr, lo, hi = (np.asarray(v, dtype=float).ravel() for v in (x, xr, lower, upper))
    if not np.all(lo < hi):
        return STATUS["E_BOUND"]
    if not (np.all((lo < x) & (x < hi)) and np.all((lo < xr) & (xr < hi))):
        return STATUS["E_OUTSIDE"]
    if code.check_jacobian and not abs(float(detj)) > code.det_tol:
        return STATUS["E_SINGULAR"]
    return STATUS["OK"]


def _vectors(values) -> list:
    return [np.asarray(v, dtype=float).ravel() for v in values]


def reference_inputs(code, t: float) -> dict:
    """Python twin of ``<prefix>_scenario_inputs``: the scenario's schedules of the runtime inputs.

    Parameters
    ----------
    code : ControllerCode
    t : float
        Time [s].

    Returns
    -------
    dict
        ``{field: array of m}`` (empty when nothing is a runtime input).
    """
    if code.sched is None:
        return {}
    out = code.sched.call({"t": t})
    return {k: np.asarray(out["in_" + k], float).ravel() for k in code.input_names}


def reference_init(code) -> tuple:
    """Python twin of ``<prefix>_init``.

    Parameters
    ----------
    code : ControllerCode

    Returns
    -------
    tuple
        ``(status, e, W, origin, gains)`` (``gains`` the defaults, or ``None`` when compiled).
    """
    gains = dict(code.default_gains) if code.gain_names else None
    return STATUS["OK"], np.zeros(code.n_xa), np.zeros(code.n_W), np.array(code.origin), gains


def _gains_status(code, gains) -> int:
    from fxtsym.codegen._functions import GAIN_LIMIT

    if not code.gain_names:
        return STATUS["OK"]
    vec = [np.asarray(gains[k], float) for k in code.gain_names if k not in ("k4", "k5")]
    k4, k5 = float(gains["k4"]), float(gains["k5"])
    if not (all(np.all(v > 0) for v in vec) and np.all(np.asarray(gains["k1"], float) - 0.5 > 0)):
        return STATUS["E_GAINS"]
    if not (0 < k4 <= GAIN_LIMIT and 0 < k5 <= GAIN_LIMIT):
        return STATUS["E_GAINS"]
    return STATUS["OK"]


def law_arguments(code, t, q, dq, fe, inp, e, W, origin=None, gains=None) -> dict:
    """Arguments of the exported law Functions (``code.tau``, ``code.both``, ``code.eval_fn``).

    Parameters
    ----------
    code : ControllerCode
    t, q, dq, fe
        Time and measurements.
    inp : dict
        Runtime inputs ``{field: array}`` (:func:`reference_inputs`).
    e, W : array_like
        Admittance error and weights (the state).
    origin : array_like, optional
        Task origin; default ``code.origin``.
    gains : dict, optional
        Runtime gains; default the scenario's.

    Returns
    -------
    dict
        Keyword arguments by input name.
    """
    args = {"t": t, "q": q, "dq": dq, "fe": fe, "e": e, "W": W,
            "origin": code.origin if origin is None else origin}
    for k in code.input_names:
        args["in_" + k] = inp[k]
    g = code.default_gains if gains is None else gains
    for k in code.gain_names:
        args["g_" + k] = g[k]
    return args


def _precheck(code, t, q, dq, fe, inp, e, W, origin, gains) -> int:
    g = code.default_gains if gains is None else gains
    o = code.origin if origin is None else origin
    vals = [t, q, dq, fe, e, W, o, *(inp[k] for k in code.input_names)]
    vals += [g[k] for k in code.gain_names]
    if not _finite(*vals):
        return STATUS["E_NONFINITE_INPUT"]
    st = _gains_status(code, g)
    if st != STATUS["OK"]:
        return st
    if np.any(np.abs(np.asarray(W, float)) > code.w_limit):
        return STATUS["E_W_LIMIT"]
    return STATUS["OK"]


def torque_status(code, tau) -> tuple:
    """``(status, tau)`` of the torque checks (``torque_status`` in C).

    Parameters
    ----------
    code : ControllerCode
    tau : array_like
        The law's torque.

    Returns
    -------
    tuple
        ``E_NONFINITE_OUTPUT``; with ``--tau-max`` ``SATURATED`` and the clipped torque; else
        ``E_TAU_LIMIT`` above :data:`fxtsym.codegen.TAU_LIMIT`; or ``OK``.
    """
    from fxtsym.codegen._functions import TAU_LIMIT

    tau = np.asarray(tau, float).copy()
    if not _finite(tau):
        return STATUS["E_NONFINITE_OUTPUT"], tau
    tm = code.options.tau_max
    if tm is not None:
        tm = np.asarray(tm, float)
        clipped = np.clip(tau, -tm, tm)
        return (STATUS["SATURATED"] if np.any(clipped != tau) else STATUS["OK"]), clipped
    if np.any(np.abs(tau) > TAU_LIMIT):
        return STATUS["E_TAU_LIMIT"], tau
    return STATUS["OK"], tau


def _valid(st) -> bool:
    return st in (STATUS["OK"], STATUS["SATURATED"])


def reference_step(code, t, q, dq, fe, inp, e, W, origin=None, gains=None) -> tuple:
    """Python twin of ``<prefix>_step``.

    Parameters
    ----------
    code : ControllerCode
    t, q, dq, fe, inp, e, W, origin, gains
        As :func:`law_arguments`.

    Returns
    -------
    tuple
        ``(status, tau)``; ``tau = 0`` unless the status is OK or SATURATED.
    """
    st = _precheck(code, t, q, dq, fe, inp, e, W, origin, gains)
    if st != STATUS["OK"]:
        return st, np.zeros(code.n)
    out = code.tau.call(law_arguments(code, t, q, dq, fe, inp, e, W, origin, gains))
    tau, x, xr, lo, hi, detj = _vectors(out[k] for k in code.tau.name_out())
    st = guard_status(code, x, xr, lo, hi, detj[0])
    if st == STATUS["OK"]:
        st, tau = torque_status(code, tau)
    return st, (tau if _valid(st) else np.zeros(code.n))


def zoh_matrices(code, dt: float) -> tuple:
    """Per-axis exact ZOH ``(Ad, Bd)`` of (eq10) in ``e`` over ``dt`` (mpmath, 50 digits).

    Parameters
    ----------
    code : ControllerCode
    dt : float
        Sample time [s].

    Returns
    -------
    tuple of numpy.ndarray
        Shapes ``(m, 2, 2)``, ``(m, 2)``.
    """
    from fxtsym.codegen._functions import _zoh

    if dt == code.dt:
        return code.Ad, code.Bd
    adm = code.scenario.admittance
    pairs = [_zoh(adm.km[i], adm.kb[i], adm.kk[i], dt) for i in range(code.m)]
    return np.array([a for a, _ in pairs]), np.array([b for _, b in pairs])


def _advance(code, dt, fe, e) -> np.ndarray:
    e = np.asarray(e, float).copy()
    fe = np.asarray(fe, float)
    if not _finite(fe, e):
        return e
    Ad, Bd = zoh_matrices(code, dt)
    m = code.m
    out = e.copy()
    for i in range(m):
        out[i] = Ad[i, 0, 0] * e[i] + Ad[i, 0, 1] * e[m + i] + Bd[i, 0] * fe[i]
        out[m + i] = Ad[i, 1, 0] * e[i] + Ad[i, 1, 1] * e[m + i] + Bd[i, 1] * fe[i]
    return out


def reference_step_update(code, t, dt, q, dq, fe, inp, e, W, origin=None, gains=None) -> tuple:
    """Python twin of ``<prefix>_step_update``.

    Parameters
    ----------
    code : ControllerCode
    t, dt
        Time and sample time [s].
    q, dq, fe, inp, e, W, origin, gains
        As :func:`law_arguments`.

    Returns
    -------
    tuple
        ``(status, tau, e_next, W_next)``: ``E_DT`` leaves the state; otherwise ``e`` advances when
        ``fe`` and ``e`` are finite, ``W`` only when the status is OK or SATURATED.
    """
    e, W = np.asarray(e, dtype=float).ravel(), np.asarray(W, dtype=float).ravel()
    zero = np.zeros(code.n)
    o = code.options
    if not (o.dt_min <= dt <= o.dt_max):
        return STATUS["E_DT"], zero, e, W
    st = _precheck(code, t, q, dq, fe, inp, e, W, origin, gains)
    tau, W1 = zero, W
    if st == STATUS["OK"]:
        out = code.both.call(law_arguments(code, t, q, dq, fe, inp, e, W, origin, gains))
        tau, dW, x, xr, lo, hi, detj = _vectors(out[k] for k in code.both.name_out())
        st = guard_status(code, x, xr, lo, hi, detj[0])
        if st == STATUS["OK"]:
            st, tau = torque_status(code, tau)
        if _valid(st):
            W1 = W + dt * dW
            if not _finite(W1):
                st, W1 = STATUS["E_NONFINITE_OUTPUT"], W
    return st, (tau if _valid(st) else zero), _advance(code, dt, fe, e), W1


def reference_update(code, t, dt, q, dq, fe, inp, e, W, origin=None, gains=None) -> tuple:
    """Python twin of ``<prefix>_update``.

    Parameters
    ----------
    code : ControllerCode
    t, dt, q, dq, fe, inp, e, W, origin, gains
        As :func:`reference_step_update`.

    Returns
    -------
    tuple
        ``(status, e_next, W_next)``.
    """
    st, _, e1, W1 = reference_step_update(code, t, dt, q, dq, fe, inp, e, W, origin, gains)
    return st, e1, W1


def reference_loop(code, rows: np.ndarray) -> np.ndarray:
    """What the example ``main.c`` prints for input ``rows``, computed in Python.

    Parameters
    ----------
    code : ControllerCode
    rows : array_like
        One sample per row: ``t, q (n), dq (n), fe (m)``.

    Returns
    -------
    numpy.ndarray
        Columns ``t, step_status, update_status, tau (n), e (2 m)`` (``e`` after the update).
    """
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n, m = code.n, code.m
    out = []
    _, e, W, _, _ = reference_init(code)
    for r in rows:
        t, q, dq, fe = r[0], r[1:1 + n], r[1 + n:1 + 2 * n], r[1 + 2 * n:1 + 2 * n + m]
        inp = reference_inputs(code, t)
        s1, tau = reference_step(code, t, q, dq, fe, inp, e, W)
        s2, e, W = reference_update(code, t, code.dt, q, dq, fe, inp, e, W)
        out.append(np.concatenate([[t, s1, s2], tau, e]))
    return np.array(out)


def _solve(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    if J.shape[0] == J.shape[1]:
        return np.linalg.solve(J, r)
    return np.linalg.lstsq(J, r, rcond=None)[0]  # redundant arm: minimum-norm joint step


def measured_rows(code, t, offset: float = 0.02) -> np.ndarray:
    """Plausible measurements ``t, q, dq, fe`` per row: the arm exactly on ``x_d(t) + offset d(t)``.

    ``d(t) = [cos 3t, sin 2t, ...]`` keeps ``z1`` away from 0; ``q`` solves the
    kinematics by Newton from the scenario's ``q0`` (then from the previous sample),
    ``dq = J^-1 dx`` (minimum norm for a redundant arm) and ``fe`` is the profile (fe).

    Parameters
    ----------
    code : ControllerCode
    t : array_like
        Sample times [s].
    offset : float
        Distance from ``x_d`` [m].

    Returns
    -------
    numpy.ndarray
        Shape ``(len(t), 1 + 2 n + m)``.
    """
    from fxtsym.models.admittance import desired_sx

    m = code.m
    ts = ca.SX.sym("t")
    xd, dxd, _ = desired_sx(ts, code.scenario.trajectory, m, code.orientation)
    d = ca.vertcat(*[ca.cos(3 * ts) if i % 2 == 0 else ca.sin(2 * ts) for i in range(m)])
    target = ca.Function("target", [ts], [xd + offset * d, dxd + offset * ca.jacobian(d, ts)])
    q = np.array(code.q0, dtype=float)
    rows = []
    for k, tk in enumerate(np.atleast_1d(np.asarray(t, dtype=float))):
        x_t, dx_t = _vectors(target(tk))
        for _ in range(50):
            x, J = (np.asarray(v, dtype=float) for v in code.kinematics(q))
            step = _solve(J, x_t - x.ravel())
            q = q + step
            if np.max(np.abs(step)) < 1e-15:
                break
        if k == 0:
            q = np.mod(q + np.pi, 2 * np.pi) - np.pi
        J = np.asarray(code.kinematics(q)[1], dtype=float)
        dq = _solve(J, dx_t)
        fe = np.asarray(code.human_force(tk), dtype=float).ravel()
        rows.append(np.concatenate([[tk], q, dq, fe]))
    return np.array(rows)


def format_rows(rows, header: str) -> str:
    """Rows as text with ``%.17g`` numbers (round-trip exact), as ``main.c`` reads them.

    Parameters
    ----------
    rows : array_like
        2-D array of numbers.
    header : str
        Comment line (written after ``# ``).

    Returns
    -------
    str
        The file contents.
    """
    lines = [f"# {header}"]
    lines += [" ".join(f"{v:.17g}" for v in r) for r in np.atleast_2d(rows)]
    return "\n".join(lines) + "\n"
