"""Python reference twins of the C wrapper, on the in-memory Functions, and example measurements.

Each ``reference_*`` is the logic of ``<prefix>_*`` in the template
``controller.c.in`` (status checks in the order of the codes, the defined
output on failure) evaluated with the CasADi Functions of
:class:`fxtsym.codegen.ControllerCode`; the tests compare the compiled C with
them call by call.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from fxtsym.codegen._c_code import STATUS

__all__ = ["guard_status", "reference_init", "reference_step", "reference_update", "reference_step_update",
           "reference_loop", "measured_rows", "format_rows"]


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


def reference_init(code, t0: float) -> tuple:
    """Python twin of ``<prefix>_init``.

    Parameters
    ----------
    code : ControllerCode
    t0 : float
        Initial time [s].

    Returns
    -------
    tuple
        ``(status, xa, W)``.
    """
    if not math.isfinite(t0):
        return STATUS["E_NONFINITE_INPUT"], np.zeros(code.n_xa), np.zeros(code.n_W)
    xa, W = _vectors(code.init(t0))
    return STATUS["OK"], xa, W


def reference_step(code, t, q, dq, fe, xa, W) -> tuple:
    """Python twin of ``<prefix>_step``.

    Parameters
    ----------
    code : ControllerCode
    t, q, dq, fe, xa, W
        Time and measurements, admittance state and weights (the step's inputs).

    Returns
    -------
    tuple
        ``(status, tau)``; ``tau = 0`` unless the status is OK.
    """
    if not _finite(t, q, dq, fe, xa, W):
        return STATUS["E_NONFINITE_INPUT"], np.zeros(code.n)
    tau, x, xr, lo, hi, detj = _vectors(code.tau(t, q, dq, fe, xa, W))
    st = guard_status(code, x, xr, lo, hi, detj[0])
    if st == STATUS["OK"] and not _finite(tau):
        st = STATUS["E_NONFINITE_OUTPUT"]
    return st, (tau if st == STATUS["OK"] else np.zeros(code.n))


def reference_update(code, t, q, dq, fe, xa, W) -> tuple:
    """Python twin of ``<prefix>_update``.

    Parameters
    ----------
    code : ControllerCode
    t, q, dq, fe, xa, W
        As :func:`reference_step`.

    Returns
    -------
    tuple
        ``(status, xa_next, W_next)``; on failure ``W`` is held and ``xa`` advances only when
        ``t, fe, xa`` are finite.
    """
    xa, W = np.asarray(xa, dtype=float).ravel(), np.asarray(W, dtype=float).ravel()
    if not _finite(t, fe, xa):
        return STATUS["E_NONFINITE_INPUT"], xa, W
    xa1, W1, x, xr, lo, hi, detj = _vectors(code.update(t, q, dq, fe, xa, W))
    if not _finite(t, q, dq, fe, xa, W):
        st = STATUS["E_NONFINITE_INPUT"]
    else:
        st = guard_status(code, x, xr, lo, hi, detj[0])
        if st == STATUS["OK"] and not _finite(W1):
            st = STATUS["E_NONFINITE_OUTPUT"]
    if not _finite(xa1):
        return (STATUS["E_NONFINITE_OUTPUT"] if st == STATUS["OK"] else st), xa, W
    return st, xa1, (W1 if st == STATUS["OK"] else W)


def reference_step_update(code, t, q, dq, fe, xa, W) -> tuple:
    """Python twin of ``<prefix>_step_update``.

    Parameters
    ----------
    code : ControllerCode
    t, q, dq, fe, xa, W
        As :func:`reference_step`.

    Returns
    -------
    tuple
        ``(status, tau, xa_next, W_next)`` with the rules of :func:`reference_step` and
        :func:`reference_update`.
    """
    xa, W = np.asarray(xa, dtype=float).ravel(), np.asarray(W, dtype=float).ravel()
    zero = np.zeros(code.n)
    if not _finite(t, fe, xa):
        return STATUS["E_NONFINITE_INPUT"], zero, xa, W
    tau, xa1, W1, x, xr, lo, hi, detj = _vectors(code.both(t, q, dq, fe, xa, W))
    if not _finite(t, q, dq, fe, xa, W):
        st = STATUS["E_NONFINITE_INPUT"]
    else:
        st = guard_status(code, x, xr, lo, hi, detj[0])
        if st == STATUS["OK"] and not (_finite(tau) and _finite(W1)):
            st = STATUS["E_NONFINITE_OUTPUT"]
    if not _finite(xa1):
        return (STATUS["E_NONFINITE_OUTPUT"] if st == STATUS["OK"] else st), zero, xa, W
    ok = st == STATUS["OK"]
    return st, (tau if ok else zero), xa1, (W1 if ok else W)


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
        Columns ``t, step_status, update_status, tau (n), xa (n_xa)``.
    """
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n, m = code.n, code.m
    out = []
    xa = W = None
    for k, r in enumerate(rows):
        t, q, dq, fe = r[0], r[1:1 + n], r[1 + n:1 + 2 * n], r[1 + 2 * n:1 + 2 * n + m]
        if k == 0:
            _, xa, W = reference_init(code, t)
        s1, tau = reference_step(code, t, q, dq, fe, xa, W)
        s2, xa, W = reference_update(code, t, q, dq, fe, xa, W)
        out.append(np.concatenate([[t, s1, s2], tau, xa]))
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
    from fxtsym.admittance import desired_sx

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
