"""Export the controllers as standalone C99 (``fxtsym export-c``) and simulate the generated C.

For a controller of :mod:`fxtsym.controllers` this module builds five
``casadi.Function`` s and generates them with CasADi's ``CodeGenerator``
into one C file ``<prefix>_casadi.c`` (``prefix = "fxtsym_" + name`` with
``-`` -> ``_``):

``<prefix>_ctrl``
    The controller's ``step`` unchanged (inputs ``t, q, dq, fe, xa, W``, all
    outputs): what :func:`external_controller` loads with ``casadi.external``.
``<prefix>_tau``
    Only ``tau_c = J^T u`` ((eq3), (s3_14) / (s3_32)) plus the guard values
    ``x, x_r, k_c, det J`` (common subexpressions eliminated).
``<prefix>_update_fn``
    The discrete-time update over one sample ``DT`` with ``q, dq, fe`` held
    (:data:`UPDATE_SCHEME`): exact zero-order-hold discretisation of the
    linear admittance (eq10) in the error ``e = x_r - x_d`` (the matrix
    exponential is evaluated with mpmath at export time) and explicit Euler
    for the weights, ``W+ = W + DT * dW`` with ``dW`` the law (s3_22) or the
    sigma-modification at the sample.
``<prefix>_both_fn``
    Torque and update in one evaluation (shared subexpressions).
``<prefix>_init_fn``
    ``xa(t0) = [x_d(t0); dx_d(t0)]``, ``W = 0``.

A hand-written C99 wrapper (template ``codegen/templates/controller.c.in``)
gives the status-checked, allocation-free, reentrant API
``<prefix>_init / _step / _update / _step_update / _eval`` documented in the
generated header ``<prefix>.h`` (layout, units, status codes, defined
outputs). :func:`reference_step`, :func:`reference_update` and
:func:`reference_step_update` are the same logic in Python on the in-memory
Functions (used by the tests to check the C). :func:`external_controller`
and :func:`simulate_c` run the generated C inside CasADi's closed-loop
simulation (:mod:`fxtsym.sim`).

The generated files are build artifacts (never committed) and are written
deterministically: the same controller and scenario give the same bytes.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import mpmath
import numpy as np

__all__ = ["STATUS", "UPDATE_SCHEME", "ExportError", "CompilerNotFoundError", "CompileError",
           "ControllerCode", "ExportResult", "prefix_of", "controller_code", "export_c", "find_compiler",
           "compile_shared", "build_example", "external_controller", "reference_step",
           "reference_update", "reference_init", "reference_loop", "reference_step_update", "simulate_c",
           "measured_rows", "planned_files", "check_out_dir", "format_rows", "compile_objects", "STRICT_CFLAGS", "CASADI_EXTRA_CFLAGS",
           "template_dir", "register_cli", "sx_op_counts"]

#: status codes of the C API (same numbers as the ``<PREFIX>_*`` macros of the header)
STATUS = {
    "OK": 0,
    "E_NONFINITE_INPUT": 1,
    "E_BOUND": 2,
    "E_OUTSIDE": 3,
    "E_SINGULAR": 4,
    "E_NONFINITE_OUTPUT": 5,
    "E_NULL": 6,
    "E_EVAL": 7,
}

#: discretisation used by ``<prefix>_update`` (also printed into the header)
UPDATE_SCHEME = (
    "xa: exact zero-order hold of (eq10) in e = x_r - x_d, per axis\n"
    "    [e; de](t+DT) = expm(A DT) [e; de](t) + int_0^DT expm(A s) ds B f_e(t),\n"
    "    A = [[0, 1], [-k_k/k_m, -k_b/k_m]], B = [0; 1/k_m]; x_r = x_d + e, dx_r = dx_d + de\n"
    "    with x_d, dx_d (xd) exact at t + DT (exact for f_e held over the sample);\n"
    "W:  explicit Euler, W(t+DT) = W(t) + DT dW(t), dW the weight law ((s3_22) or\n"
    "    S z2 - k4 W) evaluated at the sample (regressor S(Z) z2 held).")

#: flags every hand-written C file is compiled with (and the generated code, plus the extra below)
STRICT_CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: CasADi's generated entry points take ``(iw, w, mem)`` work pointers that a function without work
#: vectors never reads: ``-Wunused-parameter`` (from -Wextra) is the one warning the generated C needs off
CASADI_EXTRA_CFLAGS = ("-Wno-unused-parameter",)

_TITLES = {"iblf": "IBLF", "tviblf": "TVIBLF", "fxt": "FxTTVIBLF", "iblf-nn": "IBLF+NN",
           "tviblf-nn": "TVIBLF+NN", "fxt-nn": "FxTTVIBLF+NN"}

#: layout notes and SI units of the step Function's inputs/outputs for the header
_DOCS = {
    "t": ("time", "s"),
    "q": ("joint angles", "rad"),
    "dq": ("joint rates", "rad/s"),
    "fe": ("measured human force f_e at the end effector, task frame (eq3)", "N"),
    "xa": ("admittance state [x_r; dx_r] (eq10)", "m; m/s"),
    "W": ("NN weights W_hat, axis i's l weights contiguous (s3_21)", "N"),
    "tau": ("control torque tau_c = J^T u (eq3)", "N m"),
    "u": ("task-space control force f_c (s3_14)/(s3_32)", "N"),
    "dxa": ("rate of xa: [dx_r; ddx_r] (eq10)", "m/s; m/s^2"),
    "dW": ("rate of W (s3_22) / sigma-modification", "N/s"),
    "z1": ("tracking error eta1 - x_r (s3_1)", "m"),
    "z2": ("velocity error eta2 - alpha (s3_1)", "m/s"),
    "alpha": ("stabilising function (s3_9)", "m/s"),
    "dalpha": ("time derivative of alpha", "m/s^2"),
    "x": ("end-effector position eta1 = fk(q)", "m"),
    "dx": ("end-effector velocity eta2 = J dq (eq2)", "m/s"),
    "x_r": ("reference x_r (eq10)", "m"),
    "dx_r": ("reference velocity", "m/s"),
    "ddx_r": ("reference acceleration from (eq10)", "m/s^2"),
    "x_d": ("desired trajectory (xd)", "m"),
    "k_c": ("bound used by the law (kc) (IBLF: constant)", "m"),
    "dk_c": ("its time derivative", "m/s"),
    "bound": ("time-varying bound (kc) of the scenario", "m"),
    "V1": ("TVIBLF V1 (s3_2)", "m^2"),
    "V2": ("V2 = 1/2 z2^T Mx z2 (s3_12)", "J"),
    "V3": ("V3 = 1/2 |W_hat|^2 (s3_23, ideal W = 0)", "N^2"),
}

_REQUIRED_IN = ("t", "q", "dq", "fe", "xa", "W")
_REQUIRED_OUT = ("tau", "dxa", "dW", "x", "x_r", "k_c")


class ExportError(ValueError):
    """Bad export request (unknown controller, unwritable or occupied output directory, ...)."""


class CompilerNotFoundError(ExportError):
    """No C compiler on this machine."""


class CompileError(RuntimeError):
    """The C compiler rejected the generated code (message holds the command and its output)."""


def template_dir() -> Path:
    """``codegen/templates`` of the source tree (hand-written C templates)."""
    d = Path(__file__).resolve().parents[1] / "codegen" / "templates"
    if not (d / "controller.c.in").is_file():
        raise ExportError(f"C templates not found in {d} (export-c needs the fxtsym source tree)")
    return d


def prefix_of(name: str) -> str:
    """C symbol prefix of controller ``name``: ``fxtsym_`` + name with ``-`` -> ``_``."""
    return "fxtsym_" + name.replace("-", "_")


def _controllers():
    from fxtsym import controllers

    return controllers


def _check_name(name: str) -> None:
    names = _controllers().CONTROLLERS
    if name not in names:
        raise ExportError(f"--controller must be one of {', '.join(names)}, got {name!r}")


@dataclass(frozen=True)
class ControllerCode:
    """The Functions that are generated for one controller (see the module docstring).

    Attributes
    ----------
    n, n_xa, n_W : int
        Sizes of ``q``, ``xa``, ``W``.
    dt : float
        Sample time ``DT`` [s] of :attr:`update`.
    check_jacobian : bool
        The law inverts ``J`` ((eq4), model-based controllers): ``|det J| <= det_tol`` is singular.
    Ad, Bd : numpy.ndarray
        Per-axis ZOH matrices of (eq10), shapes ``(n, 2, 2)`` and ``(n, 2)``.
    """

    name: str
    prefix: str
    step: ca.Function
    ctrl: ca.Function
    tau: ca.Function
    update: ca.Function
    both: ca.Function
    init: ca.Function
    n: int
    n_xa: int
    n_W: int
    dt: float
    check_jacobian: bool
    det_tol: float
    Ad: np.ndarray = field(repr=False)
    Bd: np.ndarray = field(repr=False)
    plant_step: ca.Function | None = field(default=None, repr=False)
    human_force: ca.Function | None = field(default=None, repr=False)
    kinematics: ca.Function | None = field(default=None, repr=False)
    q0: tuple = ()
    dq0: tuple = ()
    scenario: object = field(default=None, repr=False)
    orientation: object = field(default=None, repr=False)

    def functions(self) -> list:
        """The library Functions in generation order."""
        return [self.ctrl, self.tau, self.update, self.both, self.init]


def _zoh(km: float, kb: float, kk: float, dt: float) -> tuple:
    """Exact ZOH matrices of ``km e'' + kb e' + kk e = f`` over ``dt`` (mpmath, 50 digits)."""
    with mpmath.workdps(50):
        aug = mpmath.matrix([[0, 1, 0], [-mpmath.mpf(kk) / km, -mpmath.mpf(kb) / km, 1 / mpmath.mpf(km)],
                             [0, 0, 0]])
        E = mpmath.expm(aug * mpmath.mpf(dt))
        Ad = np.array([[float(E[i, j]) for j in range(2)] for i in range(2)])
        Bd = np.array([float(E[0, 2]), float(E[1, 2])])
    return Ad, Bd


def _sym_inputs(f: ca.Function) -> list:
    return [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]


def _check_step(step: ca.Function) -> None:
    ins, outs = step.name_in(), step.name_out()
    if list(ins) != list(_REQUIRED_IN):
        raise ExportError(f"controller step must have inputs {list(_REQUIRED_IN)}, has {list(ins)}")
    missing = [o for o in _REQUIRED_OUT if o not in outs]
    if missing:
        raise ExportError(f"controller step lacks outputs {missing} (has {list(outs)})")
    bad = [o for o in outs if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", o)]
    if bad:
        raise ExportError(f"controller output names {bad} are not C identifiers")


def _check_admittance(step: ca.Function, xd_fn: ca.Function, Ad_ct: tuple, n: int, seed: int = 3) -> None:
    """The exact ZOH needs the step's ``dxa`` to be (eq10); check it at random points before generating."""
    km, kb, kk = (np.asarray(v) for v in Ad_ct)
    rng = np.random.default_rng(seed)
    for _ in range(4):
        t = rng.uniform(0, 60)
        xa, fe = rng.normal(0, 0.1, 2 * n), rng.normal(0, 2, n)
        args = {"t": t, "q": rng.normal(0.8, 0.3, step.size1_in(1)), "dq": rng.normal(0, 0.3, step.size1_in(2)),
                "fe": fe, "xa": xa, "W": rng.normal(0, 1, step.size1_in(5))}
        got = np.asarray(step(**args)["dxa"]).ravel()
        xd, dxd, ddxd = (np.asarray(v).ravel() for v in xd_fn(t))
        want = np.concatenate([xa[n:], ddxd + (fe - kb * (xa[n:] - dxd) - kk * (xa[:n] - xd)) / km])
        if not np.allclose(got, want, rtol=1e-12, atol=1e-12):
            raise ExportError("the controller's dxa is not the admittance model (eq10) with the scenario's "
                              f"km, kb, kk: the exact ZOH update does not apply (max diff {np.max(abs(got - want))})")


def controller_code(name: str, scenario=None, *, controller=None, step: ca.Function | None = None,
                    dt: float | None = None, det_tol: float | None = None,
                    check_jacobian: bool | None = None) -> ControllerCode:
    """Build the Functions that :func:`export_c` generates for controller ``name``.

    Parameters
    ----------
    name : str
        One of :data:`fxtsym.controllers.CONTROLLERS` (any C-identifier-like name when ``step`` is given).
    scenario : fxtsym.config.Scenario, optional
        Default: :func:`fxtsym.config.paper_scenario`.
    controller : fxtsym.controllers.Controller, optional
        Already built controller (skips :func:`fxtsym.controllers.build_controller`).
    step : casadi.Function, optional
        Replace the controller's step (same IO names); used to test the machinery.
    dt : float, optional
        Sample time of the update [s]; default ``scenario.sim.dt`` (1 ms).
    det_tol : float, optional
        ``|det J|`` at or below which a model-based law reports ``E_SINGULAR``;
        default ``1e-9 * prod(lengths)`` (``det J = l1 l2 sin q2`` for the paper's arm).
    check_jacobian : bool, optional
        Default: the law is model-based (``not controller.nn``: it inverts J through (eq4)).
    """
    from fxtsym import config
    from fxtsym.admittance import desired_sx

    scenario = scenario if scenario is not None else config.paper_scenario()
    dt = float(scenario.sim.dt if dt is None else dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ExportError(f"dt must be > 0, got {dt}")
    ctl = controller
    if ctl is None:
        _check_name(name)
        ctl = _controllers().build_controller(name, scenario)
    scenario = ctl.scenario
    step = step if step is not None else ctl.step
    _check_step(step)
    prefix = prefix_of(name)
    n = step.size1_in(1)
    n_xa, n_W = step.size1_in(4), step.size1_in(5)
    if n_xa != 2 * n:
        raise ExportError(f"xa must have 2 n = {2 * n} entries, has {n_xa}")
    orientation = ctl.options.orientation
    J, qJ = ctl.task.J, ctl.task.q
    if check_jacobian is None:
        check_jacobian = not ctl.nn
    if det_tol is None:
        det_tol = 1e-9 * float(np.prod(scenario.lengths))
    adm = scenario.admittance

    # ctrl: the step unchanged under the exported name (an MX call keeps its exact operation sequence)
    mx = [ca.MX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
    ctrl = ca.Function(prefix + "_ctrl", mx, step.call(mx), list(step.name_in()), list(step.name_out()))

    sx = _sym_inputs(step)
    args = dict(zip(step.name_in(), sx))
    out = step.call(args)
    q = args["q"]
    detJ = ca.det(ca.substitute(J, qJ, q))
    guard = [out["x"], out["x_r"], out["k_c"], detJ]
    tau = ca.Function(prefix + "_tau", sx, [out["tau"], *guard], list(step.name_in()),
                      ["tau", "x", "x_r", "k_c", "det_J"], {"cse": True})

    t, fe, xa, W = args["t"], args["fe"], args["xa"], args["W"]
    xd0, dxd0, _ = desired_sx(t, scenario.trajectory, n, orientation)
    xd1 = ca.substitute(xd0, t, t + dt)
    dxd1 = ca.substitute(dxd0, t, t + dt)
    ts = ca.SX.sym("t")
    xd_fn = ca.Function("xd", [ts], list(desired_sx(ts, scenario.trajectory, n, orientation)))
    _check_admittance(step, xd_fn, (adm.km[:n], adm.kb[:n], adm.kk[:n]), n)
    Ad = np.zeros((n, 2, 2))
    Bd = np.zeros((n, 2))
    xr_next, dxr_next = [], []
    for i in range(n):
        Ad[i], Bd[i] = _zoh(adm.km[i], adm.kb[i], adm.kk[i], dt)
        e, de = xa[i] - xd0[i], xa[n + i] - dxd0[i]
        e1 = Ad[i, 0, 0] * e + Ad[i, 0, 1] * de + Bd[i, 0] * fe[i]
        de1 = Ad[i, 1, 0] * e + Ad[i, 1, 1] * de + Bd[i, 1] * fe[i]
        xr_next.append(xd1[i] + e1)
        dxr_next.append(dxd1[i] + de1)
    W_next = W + dt * out["dW"]
    update = ca.Function(prefix + "_update_fn", sx,
                         [ca.vertcat(*xr_next, *dxr_next), W_next, *guard], list(step.name_in()),
                         ["xa_next", "W_next", "x", "x_r", "k_c", "det_J"], {"cse": True})
    both = ca.Function(prefix + "_both_fn", sx,
                       [out["tau"], ca.vertcat(*xr_next, *dxr_next), W_next, *guard], list(step.name_in()),
                       ["tau", "xa_next", "W_next", "x", "x_r", "k_c", "det_J"], {"cse": True})
    t0 = ca.SX.sym("t0")
    a0, da0, _ = desired_sx(t0, scenario.trajectory, n, orientation)
    init = ca.Function(prefix + "_init_fn", [t0], [ca.vertcat(a0, da0), ca.SX.zeros(n_W)], ["t0"], ["xa", "W"])

    plant_step = _plant_rk4(ctl.plant, dt, prefix)
    ht = ca.SX.sym("t")
    human_force = ca.Function(prefix + "_human_force", [ht], [ctl.human_force(ht)], ["t"], ["fe"])
    kinematics = ca.Function("kinematics", [ctl.task.q], [ctl.task.x, ctl.task.J], ["q"], ["x", "J"])
    return ControllerCode(name, prefix, step, ctrl, tau, update, both, init, n, n_xa, n_W, dt, bool(check_jacobian),
                          float(det_tol), Ad, Bd, plant_step, human_force, kinematics, tuple(scenario.sim.q0),
                          tuple(scenario.sim.dq0), scenario, orientation)


#: classical RK4 steps per sample of the plant in the C scenario benchmark
PLANT_SUBSTEPS = 1


def _plant_rk4(plant: ca.Function, dt: float, prefix: str, substeps: int = PLANT_SUBSTEPS) -> ca.Function:
    """``(q, dq, tau, fe) -> (q+, dq+)``: classical RK4 of (eq1) over one sample, ``tau, fe`` held."""
    n = plant.size1_in(0)
    q, dq, tau, fe = (ca.SX.sym(nm, n) for nm in ("q", "dq", "tau", "fe"))
    y = ca.vertcat(q, dq)
    h = dt / substeps

    def f(y_):
        return ca.vertcat(y_[n:], plant(y_[:n], y_[n:], tau, fe))

    for _ in range(substeps):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(prefix + "_plant_step", [q, dq, tau, fe], [y[:n], y[n:]], ["q", "dq", "tau", "fe"],
                       ["q_next", "dq_next"], {"cse": True})


# --------------------------------------------------------------------------- Python reference of the C wrapper

def _finite(*arrays) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


def _guard_status(code: ControllerCode, x, xr, kc, detj) -> int:
    x, xr, kc = (np.asarray(v, dtype=float).ravel() for v in (x, xr, kc))
    if not np.all(kc > 0):
        return STATUS["E_BOUND"]
    if not (np.all(np.abs(x) < kc) and np.all(np.abs(xr) < kc)):
        return STATUS["E_OUTSIDE"]
    if code.check_jacobian and not abs(float(detj)) > code.det_tol:
        return STATUS["E_SINGULAR"]
    return STATUS["OK"]


def reference_init(code: ControllerCode, t0: float) -> tuple:
    """Python twin of ``<prefix>_init``: ``(status, xa, W)``."""
    if not math.isfinite(t0):
        return STATUS["E_NONFINITE_INPUT"], np.zeros(code.n_xa), np.zeros(code.n_W)
    xa, W = code.init(t0)
    return STATUS["OK"], np.asarray(xa, dtype=float).ravel(), np.asarray(W, dtype=float).ravel()


def reference_step(code: ControllerCode, t, q, dq, fe, xa, W) -> tuple:
    """Python twin of ``<prefix>_step`` on the in-memory Function: ``(status, tau)``."""
    if not _finite(t, q, dq, fe, xa, W):
        return STATUS["E_NONFINITE_INPUT"], np.zeros(code.n)
    tau, x, xr, kc, detj = (np.asarray(v, dtype=float).ravel() for v in code.tau(t, q, dq, fe, xa, W))
    st = _guard_status(code, x, xr, kc, detj[0])
    if st == STATUS["OK"] and not _finite(tau):
        st = STATUS["E_NONFINITE_OUTPUT"]
    return st, (tau if st == STATUS["OK"] else np.zeros(code.n))


def reference_update(code: ControllerCode, t, q, dq, fe, xa, W) -> tuple:
    """Python twin of ``<prefix>_update``: ``(status, xa_next, W_next)``."""
    xa, W = np.asarray(xa, dtype=float).ravel(), np.asarray(W, dtype=float).ravel()
    if not _finite(t, fe, xa):
        return STATUS["E_NONFINITE_INPUT"], xa, W
    xa1, W1, x, xr, kc, detj = (np.asarray(v, dtype=float).ravel() for v in code.update(t, q, dq, fe, xa, W))
    if not _finite(t, q, dq, fe, xa, W):
        st = STATUS["E_NONFINITE_INPUT"]
    else:
        st = _guard_status(code, x, xr, kc, detj[0])
        if st == STATUS["OK"] and not _finite(W1):
            st = STATUS["E_NONFINITE_OUTPUT"]
    if not _finite(xa1):
        return (STATUS["E_NONFINITE_OUTPUT"] if st == STATUS["OK"] else st), xa, W
    return st, xa1, (W1 if st == STATUS["OK"] else W)


def reference_step_update(code: ControllerCode, t, q, dq, fe, xa, W) -> tuple:
    """Python twin of ``<prefix>_step_update``: ``(status, tau, xa_next, W_next)``."""
    xa, W = np.asarray(xa, dtype=float).ravel(), np.asarray(W, dtype=float).ravel()
    zero = np.zeros(code.n)
    if not _finite(t, fe, xa):
        return STATUS["E_NONFINITE_INPUT"], zero, xa, W
    tau, xa1, W1, x, xr, kc, detj = (np.asarray(v, dtype=float).ravel() for v in code.both(t, q, dq, fe, xa, W))
    if not _finite(t, q, dq, fe, xa, W):
        st = STATUS["E_NONFINITE_INPUT"]
    else:
        st = _guard_status(code, x, xr, kc, detj[0])
        if st == STATUS["OK"] and not (_finite(tau) and _finite(W1)):
            st = STATUS["E_NONFINITE_OUTPUT"]
    if not _finite(xa1):
        return (STATUS["E_NONFINITE_OUTPUT"] if st == STATUS["OK"] else st), zero, xa, W
    ok = st == STATUS["OK"]
    return st, (tau if ok else zero), xa1, (W1 if ok else W)


def reference_loop(code: ControllerCode, rows: np.ndarray) -> np.ndarray:
    """What the example ``main.c`` prints for input ``rows`` (``t, q, dq, fe`` per row), in Python.

    Returns an array with columns ``t, step_status, update_status, tau (n), xa (n_xa)``.
    """
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n = code.n
    out = []
    xa = W = None
    for k, r in enumerate(rows):
        t, q, dq, fe = r[0], r[1:1 + n], r[1 + n:1 + 2 * n], r[1 + 2 * n:1 + 3 * n]
        if k == 0:
            _, xa, W = reference_init(code, t)
        s1, tau = reference_step(code, t, q, dq, fe, xa, W)
        s2, xa, W = reference_update(code, t, q, dq, fe, xa, W)
        out.append(np.concatenate([[t, s1, s2], tau, xa]))
    return np.array(out)


# --------------------------------------------------------------------------- rendering

def _render(text: str, values: dict) -> str:
    def sub(m):
        key = m.group(1)
        if key not in values:
            raise KeyError(f"template placeholder {{{{{key}}}}} has no value")
        return str(values[key])

    out = re.sub(r"\{\{([A-Za-z_][A-Za-z0-9_]*)\}\}", sub, text)
    if "{{" in out:
        raise ValueError("unrendered placeholder left in template")
    return out


def _c_double(x: float) -> str:
    return repr(float(x)) if "e" in repr(float(x)) or "." in repr(float(x)) else repr(float(x)) + ".0"


def _TAGGED(code: ControllerCode) -> tuple:
    return (("CTRL", code.ctrl), ("TAU", code.tau), ("UPDATE", code.update), ("BOTH", code.both),
            ("INIT", code.init))


def _sizes(code: ControllerCode) -> tuple:
    """Work-array macros (Python's sz_* of each Function, at least 1) and the stack bound in bytes."""
    lines, stack = [], 0
    for tag, f in _TAGGED(code):
        sz = {"ARG": max(1, f.sz_arg()), "RES": max(1, f.sz_res()), "IW": max(1, f.sz_iw()),
              "W": max(1, f.sz_w())}
        for k, v in sz.items():
            lines.append(f"#define {code.prefix.upper()}_{tag}_SZ_{k} {v}")
        stack = max(stack, 8 * (sz["ARG"] + sz["RES"] + sz["IW"] + sz["W"]))
    # + the wrapper's own locals (guards, next state, eval's tau)
    stack += 8 * (6 * code.n + code.n_xa + max(1, code.n_W) + 4)
    return "\n".join(lines), stack


def _size_asserts(code: ControllerCode) -> str:
    out = []
    for tag, f in _TAGGED(code):
        for k in ("ARG", "RES", "IW", "W"):
            out.append(f"FXT_ASSERT({tag.lower()}_{k.lower()}, {code.prefix.upper()}_{tag}_SZ_{k} >= "
                       f"{f.name()}_SZ_{k});")
    return "\n".join(out)


def _doc_line(name: str, size: int) -> str:
    what, unit = _DOCS.get(name, ("see fxtsym.controllers", "-"))
    return f" *   {name:<7} [{size:>2}]  {what} [{unit}]"


def _scenario_note(scenario) -> str:
    r = scenario.readings
    return (f"masses {list(scenario.masses)} kg, lengths {list(scenario.lengths)} m; readings "
            f"kc_sign={r.kc_sign}, theta={r.theta}, alpha_exponent={r.alpha_exponent}, omega={r.omega}, "
            f"model_based_known={r.model_based_known}")


def _values(code: ControllerCode, scenario) -> dict:
    step = code.step
    P = code.prefix.upper()
    args_doc = [" * Inputs of _step/_update/_eval (CasADi step Function inputs t, q, dq, fe, xa, W):"]
    for i in range(step.n_in()):
        args_doc.append(_doc_line(step.name_in(i), step.numel_in(i)))
    args_doc.append(" *   (xa and W are passed in the state struct; W has NW = n*l entries, 0 for the")
    args_doc.append(" *    model-based laws, whose struct keeps one unused slot for C99.)")
    args_doc.append(" * Outputs of _eval (struct fields, in this order):")
    for i in range(step.n_out()):
        args_doc.append(_doc_line(step.name_out(i), step.numel_out(i)))
    fields = []
    for i in range(step.n_out()):
        fields.append(f"  double {step.name_out(i)}[{max(1, step.numel_out(i))}];")
    eval_res = [f"  res[{i}] = out->{step.name_out(i)};" for i in range(step.n_out())]
    eval_finite = " && ".join(f"all_finite(out->{step.name_out(i)}, {step.numel_out(i)})"
                              for i in range(step.n_out()))
    sizes, stack = _sizes(code)
    singular = (f"|det J(q)| <= {P}_DET_TOL: the law inverts J ((eq4))." if code.check_jacobian
                else "never returned by this law (it does not invert J).")
    upd = "\n".join(" *   " + line for line in UPDATE_SCHEME.splitlines())
    rate = 1.0 / code.dt
    return {
        "prefix": code.prefix, "PREFIX": P, "name": code.name, "title": _TITLES.get(code.name, code.name),
        "scenario_note": _scenario_note(scenario), "n": code.n, "nxa": code.n_xa, "nw": code.n_W,
        "nw_alloc": max(1, code.n_W), "dt": repr(code.dt), "dt_c": _c_double(code.dt),
        "rate_hz": f"{rate:g}", "check_jacobian": int(code.check_jacobian),
        "det_tol_c": _c_double(code.det_tol), "args_doc": "\n".join(args_doc), "update_doc": upd,
        "singular_doc": singular, "sizes": sizes, "stack_bytes": stack, "outputs_struct": "\n".join(fields),
        "size_asserts": _size_asserts(code), "eval_res": "\n".join(eval_res), "eval_finite": eval_finite,
        "q0": "{" + ", ".join(_c_double(v) for v in code.q0) + "}",
        "dq0": "{" + ", ".join(_c_double(v) for v in code.dq0) + "}",
        "plant_substeps": PLANT_SUBSTEPS,
    }


def _generate_casadi(functions: list, basename: str) -> dict:
    """CasADi ``CodeGenerator`` output ``{filename: bytes}`` for ``functions`` in one C file + header."""
    opts = {"with_header": True, "casadi_real": "double", "casadi_int": "long long int", "verbose": False}
    cg = ca.CodeGenerator(basename + ".c", opts)
    for f in functions:
        cg.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + os.sep)
        return {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir())}


def measured_rows(code: ControllerCode, t: np.ndarray, offset: float = 0.02) -> np.ndarray:
    """Plausible measurements ``t, q, dq, fe`` per row: the arm exactly on ``x_d(t) + offset d(t)``.

    ``d(t) = [cos 3t, sin 2t, ...]`` keeps ``z1`` away from 0; ``q`` solves the
    kinematics by Newton from the scenario's ``q0`` (then from the previous
    sample), ``dq = J^-1 dx`` and ``fe`` is the profile (fe).
    """
    from fxtsym.admittance import desired_sx

    n = code.n
    ts = ca.SX.sym("t")
    xd, dxd, _ = desired_sx(ts, code.scenario.trajectory, n, code.orientation)
    d = ca.vertcat(*[ca.cos(3 * ts) if i % 2 == 0 else ca.sin(2 * ts) for i in range(n)])
    target = ca.Function("target", [ts], [xd + offset * d, dxd + offset * ca.jacobian(d, ts)])
    q = np.array(code.q0, dtype=float)
    rows = []
    for k, tk in enumerate(np.atleast_1d(np.asarray(t, dtype=float))):
        x_t, dx_t = (np.asarray(v, dtype=float).ravel() for v in target(tk))
        for _ in range(50):
            x, J = (np.asarray(v, dtype=float) for v in code.kinematics(q))
            step = np.linalg.solve(J, x_t - x.ravel())
            q = q + step
            if np.max(np.abs(step)) < 1e-15:
                break
        if k == 0:
            q = np.mod(q + np.pi, 2 * np.pi) - np.pi
        J = np.asarray(code.kinematics(q)[1], dtype=float)
        dq = np.linalg.solve(J, dx_t)
        fe = np.asarray(code.human_force(tk), dtype=float).ravel()
        rows.append(np.concatenate([[tk], q, dq, fe]))
    return np.array(rows)


def format_rows(rows: np.ndarray, header: str) -> str:
    """Rows as text with ``%.17g`` numbers (round-trip exact)."""
    lines = [f"# {header}"]
    lines += [" ".join(f"{v:.17g}" for v in r) for r in np.atleast_2d(rows)]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    out_dir : pathlib.Path
    prefix : str
    files : tuple of pathlib.Path
        Every file written (sorted).
    code : ControllerCode
    manifest : dict
        Sizes, instruction counts and the SHA-256 of every file (also in ``fxtsym_export.json``).
    """

    out_dir: Path
    prefix: str
    files: tuple
    code: ControllerCode = field(repr=False)
    manifest: dict = field(repr=False)


def planned_files(name: str, *, bench: bool = False) -> list:
    """Names of the files :func:`export_c` writes for ``name`` (known before any work)."""
    p = prefix_of(name)
    files = [f"{p}_casadi.c", f"{p}_casadi.h", f"{p}.h", f"{p}.c", "main.c", "Makefile", "CMakeLists.txt",
             "example_input.txt", "fxtsym_export.json"]
    if bench:
        files += [f"{p}_plant_casadi.c", f"{p}_plant_casadi.h", "bench_step.c", "bench_scenario.c"]
    return sorted(files)


def check_out_dir(out_dir: Path, names: list, force: bool) -> None:
    """Refuse an unusable output directory or files that would be overwritten without ``force``."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ExportError(f"--out {str(out_dir)!r} exists and is not a directory")
    probe = out_dir
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise ExportError(f"--out {str(out_dir)!r} is not writable (no write permission on {str(probe)!r})")
    if out_dir.is_dir() and not force:
        existing = [nm for nm in names if (out_dir / nm).exists()]
        if existing:
            raise ExportError(f"--out {str(out_dir)!r} already has {', '.join(existing)}; "
                              "pass --force to overwrite")


def export_c(name: str, scenario=None, out_dir=None, *, force: bool = False, bench: bool = False,
             controller=None, step: ca.Function | None = None, dt: float | None = None,
             example_seconds: float = 0.2) -> ExportResult:
    """Generate the C99 library, header, Makefile, CMakeLists.txt and example of controller ``name``.

    Parameters
    ----------
    name : str
        Controller (:data:`fxtsym.controllers.CONTROLLERS`).
    scenario : fxtsym.config.Scenario, optional
    out_dir : path, optional
        Default ``codegen/build/<name>`` under the current directory.
    force : bool
        Overwrite existing files of the same names.
    bench : bool
        Also write the plant step (eq1) and the C benchmark harnesses (``bench_step.c``,
        ``bench_scenario.c``).
    controller, step, dt
        See :func:`controller_code`.

    Raises
    ------
    ExportError
        Unknown controller, unusable output directory, files present without ``force``
        (all checked before the controller is built).
    """
    from fxtsym import config

    if step is None and controller is None:
        _check_name(name)
    out_dir = Path(out_dir) if out_dir is not None else Path("codegen") / "build" / name
    names = planned_files(name, bench=bench)
    check_out_dir(out_dir, names, force)
    tdir = template_dir()
    scenario = scenario if scenario is not None else config.paper_scenario()
    code = controller_code(name, scenario, controller=controller, step=step, dt=dt)
    values = _values(code, code.scenario)
    p = code.prefix
    contents = _generate_casadi(code.functions(), p + "_casadi")
    contents[f"{p}.h"] = _render((tdir / "controller.h.in").read_text(), values).encode()
    contents[f"{p}.c"] = _render((tdir / "controller.c.in").read_text(), values).encode()
    for tpl, out_name in (("main.c.in", "main.c"), ("Makefile.in", "Makefile"),
                          ("CMakeLists.txt.in", "CMakeLists.txt")):
        contents[out_name] = _render((tdir / tpl).read_text(), values).encode()
    header = (f"t q[{code.n}] dq[{code.n}] fe[{code.n}]: {example_seconds:g} s at {values['rate_hz']} Hz, "
              "arm on x_d(t) + 0.02 [cos 3t, sin 2t] m")
    t = np.arange(int(round(example_seconds / code.dt))) * code.dt
    contents["example_input.txt"] = format_rows(measured_rows(code, t), header).encode()
    if bench:
        contents.update(_generate_casadi([code.plant_step, code.human_force], p + "_plant_casadi"))
        for tpl, out_name in (("bench_step.c.in", "bench_step.c"), ("bench_scenario.c.in", "bench_scenario.c")):
            contents[out_name] = _render((tdir / tpl).read_text(), values).encode()
    manifest = {
        "controller": name, "prefix": p, "casadi": ca.__version__, "dt": code.dt, "n": code.n,
        "n_xa": code.n_xa, "n_W": code.n_W, "check_jacobian": code.check_jacobian, "det_tol": code.det_tol,
        "update_scheme": UPDATE_SCHEME, "status": STATUS,
        "functions": {f.name(): {"n_instructions": int(f.n_instructions()), "sz_w": int(f.sz_w()),
                                 **sx_op_counts(f)} for f in code.functions()},
        "files": {k: hashlib.sha256(v).hexdigest() for k, v in sorted(contents.items())},
    }
    contents["fxtsym_export.json"] = (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()
    if sorted(contents) != names:
        raise AssertionError(f"planned files {names} != generated {sorted(contents)}")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        for k, v in contents.items():
            (out_dir / k).write_bytes(v)
    except OSError as exc:
        raise ExportError(f"cannot write to --out {str(out_dir)!r}: {exc}") from None
    return ExportResult(out_dir, p, tuple(sorted(out_dir / k for k in contents)), code, manifest)


def sx_op_counts(f: ca.Function) -> dict:
    """Instruction statistics of an SX Function per call.

    ``flops``: operations other than loads/stores of inputs, outputs and constants;
    ``transcendental``: those calling libm (exp, log1p, sin, cos, pow, ...);
    ``pow``: real powers ``pow(x, c)`` (OP_POW and OP_CONSTPOW, both a libm ``pow`` call in the C).
    """
    if not f.is_a("SXFunction"):
        return {"flops": None, "transcendental": None, "pow": None}
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    cheap = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_FABS,
             ca.OP_SIGN, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR,
             ca.OP_IF_ELSE_ZERO, ca.OP_FMIN, ca.OP_FMAX, ca.OP_INV, ca.OP_ASSIGN, ca.OP_SQRT,
             ca.OP_COPYSIGN, ca.OP_FLOOR, ca.OP_CEIL}
    flops = trans = pw = 0
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in skip:
            continue
        flops += 1
        trans += op not in cheap
        pw += op in (ca.OP_POW, ca.OP_CONSTPOW)
    return {"flops": flops, "transcendental": trans, "pow": pw}


# --------------------------------------------------------------------------- compiling

def find_compiler(cc: str | None = None) -> list:
    """The C compiler command as an argument list.

    ``cc`` (e.g. ``--cc``) if given, else ``$CC`` if set -- either must exist, no silent
    fallback -- else the first of ``cc``, ``gcc``, ``clang`` on PATH.

    Raises
    ------
    CompilerNotFoundError
        Naming what was tried.
    """
    explicit = cc or os.environ.get("CC")
    if explicit:
        argv = shlex.split(explicit)
        if argv and shutil.which(argv[0]):
            return argv
        src = "--cc" if cc else "$CC"
        raise CompilerNotFoundError(f"C compiler {explicit!r} ({src}) not found on PATH")
    for cand in ("cc", "gcc", "clang"):
        if shutil.which(cand):
            return [cand]
    raise CompilerNotFoundError("no C compiler found (tried cc, gcc, clang on PATH): install gcc or set CC")


def _run(cmd: list, cwd: Path) -> None:
    try:
        r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=600)
    except FileNotFoundError as exc:
        raise CompilerNotFoundError(f"cannot run {cmd[0]!r}: {exc}") from None
    if r.returncode != 0:
        raise CompileError(f"command failed ({r.returncode}): {shlex.join(cmd)}\n{r.stdout}{r.stderr}")


def compile_objects(out_dir: Path, sources: list, *, cc=None, opt: str = "-O2", extra=(), pic: bool = True) -> list:
    """Compile ``sources`` (names in ``out_dir``) with :data:`STRICT_CFLAGS`; generated CasADi files
    (``*_casadi.c``) get :data:`CASADI_EXTRA_CFLAGS` in addition. Returns the object paths."""
    argv = find_compiler(cc)
    objs = []
    for src in sources:
        flags = [*STRICT_CFLAGS, opt, *extra]
        if src.endswith("_casadi.c"):
            flags += list(CASADI_EXTRA_CFLAGS)
        if pic:
            flags.append("-fPIC")
        obj = Path(out_dir) / (Path(src).stem + ".o")
        _run([*argv, *flags, "-c", src, "-o", obj.name], Path(out_dir))
        objs.append(obj)
    return objs


def compile_shared(out_dir, prefix: str, *, cc=None, opt: str = "-O2", extra=()) -> Path:
    """Build ``lib<prefix>.so`` (generated functions + wrapper) in ``out_dir``."""
    out_dir = Path(out_dir)
    objs = compile_objects(out_dir, [f"{prefix}_casadi.c", f"{prefix}.c"], cc=cc, opt=opt, extra=extra)
    lib = out_dir / f"lib{prefix}.so"
    _run([*find_compiler(cc), "-shared", "-o", lib.name, *[o.name for o in objs], "-lm"], out_dir)
    return lib


def build_example(out_dir, *, cc=None) -> Path:
    """``make`` in an export directory (the shipped Makefile); returns the path of ``main``."""
    out_dir = Path(out_dir)
    make = shutil.which("make")
    if make is None:
        raise CompilerNotFoundError("'make' not found: install make to build with the shipped Makefile")
    _run([make, "-s", "CC=" + shlex.join(find_compiler(cc))], out_dir)
    return out_dir / "main"


def external_controller(name: str, scenario=None, build_dir=None, *, cc=None, controller=None) -> ca.Function:
    """The generated C of controller ``name`` loaded with ``casadi.external``.

    Same inputs and outputs as :attr:`fxtsym.controllers.Controller.step`. The export is
    regenerated into ``build_dir`` (default ``codegen/build/external/<name>``) and the shared
    library rebuilt only when the generated bytes changed.
    """
    build_dir = Path(build_dir) if build_dir is not None else Path("codegen") / "build" / "external" / name
    _check_name(name)
    find_compiler(cc)
    p = prefix_of(name)
    lib = build_dir / f"lib{p}.so"
    stamp = build_dir / "fxtsym_export.json"
    old = stamp.read_bytes() if stamp.is_file() else None
    export_c(name, scenario, build_dir, force=True, controller=controller)
    if not (lib.is_file() and old == stamp.read_bytes()):
        compile_shared(build_dir, p, cc=cc)
    return ca.external(p + "_ctrl", str(lib.resolve()))


def simulate_c(scenario=None, controller_name: str = "fxt-nn", *, build_dir=None, cc=None, integrator: str = "rk",
               control: str = "zoh", options=None, t_final: float | None = None, dt: float | None = None,
               n_sub: int | None = None, abstol: float = 1e-10, reltol: float = 1e-9):
    """:func:`fxtsym.sim.simulate` with the controller's step replaced by its generated C.

    The exported library is loaded with :func:`external_controller` and put in place of
    :attr:`Controller.step`; :func:`fxtsym.sim.build_simulator` then builds the same closed
    loop (a CasADi integrator, the plant (eq1) and (eq10)) around it, evaluated by CasADi's
    virtual machine (``compile=False``: the loop calls into the loaded library).

    Returns
    -------
    fxtsym.sim.SimResult
        With ``meta["backend"] = "c"``.

    Raises
    ------
    fxtsym.sim.SimulationError
        As :func:`fxtsym.sim.simulate` (non-finite state or output), with the partial result.
    """
    import dataclasses

    from fxtsym import config, sim

    scenario = scenario if scenario is not None else config.paper_scenario()
    _check_name(controller_name)
    ctrl = _controllers().build_controller(controller_name, scenario, options)
    ext = external_controller(controller_name, scenario, build_dir, cc=cc, controller=ctrl)
    ctrl_c = dataclasses.replace(ctrl, step=ext)
    simulator = sim.build_simulator(ctrl_c, integrator=integrator, control=control, dt=dt, t_final=t_final,
                                    n_sub=n_sub, compile=False, abstol=abstol, reltol=reltol)
    problems = sim.check_feasible(ctrl, simulator.N * simulator.dt, simulator.dt)
    if problems:
        raise config.ConfigError(problems)
    Xs, Ls, wall, failure = simulator.simulate()
    grid = np.arange(Xs.shape[0]) * simulator.dt
    meta = {"backend": "c", "wall_s": wall, "build_s": simulator.build_s, "integrator": integrator,
            "control": control, "dt": simulator.dt, "t_final": simulator.N * simulator.dt, "compiled": False,
            "library": ext.name()}
    res = sim._result(ctrl, Xs, Ls, grid, simulator.log_sizes, meta)
    finite = np.isfinite(Xs).all(axis=1) & np.isfinite(Ls).all(axis=1)
    if not finite.all() or failure is not None:
        k = int(np.flatnonzero(~finite)[0]) if not finite.all() else failure[0]
        why = failure[1] if failure is not None and finite.all() else "non-finite state or controller output"
        raise sim.SimulationError(f"{controller_name} (C backend): {why} at t = {grid[k]:g} s", grid[k], Xs[k],
                                  res.truncated(k))
    return res


# --------------------------------------------------------------------------- CLI

def _cmd_export(args) -> int:
    from fxtsym import config

    _check_name(args.controller)
    scenario = config.load(args.config)
    out_dir = Path(args.out) if args.out else Path("codegen") / "build" / args.controller
    check_out_dir(out_dir, planned_files(args.controller, bench=args.bench), args.force)
    if args.build:
        find_compiler(args.cc)
    res = export_c(args.controller, scenario, out_dir, force=args.force, bench=args.bench)
    print(f"{res.prefix}: {len(res.files)} files -> {res.out_dir}")
    if args.build:
        try:
            main = build_example(res.out_dir, cc=args.cc)
        except CompileError as exc:
            raise ExportError(f"the shipped Makefile failed in {str(res.out_dir)!r}: {exc}") from None
        print(f"built {main} and lib{res.prefix}.a/.so with the shipped Makefile")
    return 0


def register_cli(subparsers) -> None:
    """Add ``export-c`` to the ``fxtsym`` command line."""
    names = _controllers().CONTROLLERS
    p = subparsers.add_parser("export-c", help="generate a standalone C99 library of a controller")
    p.add_argument("--controller", required=True, metavar="NAME",
                   help=f"controller to export: {', '.join(names)}")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (default: the paper's Section IV)")
    p.add_argument("--out", metavar="DIR", help="output directory (default codegen/build/NAME)")
    p.add_argument("--force", action="store_true", help="overwrite existing files in the output directory")
    p.add_argument("--build", action="store_true", help="also run the shipped Makefile (needs a C compiler)")
    p.add_argument("--bench", action="store_true", help="also write the plant and the C benchmark harnesses")
    p.add_argument("--cc", metavar="CC", help="C compiler for --build (default $CC, cc, gcc, clang)")
    p.set_defaults(func=_cmd_export)


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use: fxtsym export-c --controller NAME")
