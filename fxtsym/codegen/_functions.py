"""The shared generator: the ``casadi.Function`` s every code target emits for one controller.

For a controller of :mod:`fxtsym.controllers` (``prefix = "fxtsym_" + name``
with ``-`` -> ``_``):

``<prefix>_ctrl``
    The controller's ``step`` unchanged (inputs ``t, q, dq, fe, xa, W``, all
    outputs): what :func:`fxtsym.codegen.external_controller` loads.
``<prefix>_tau``
    Only ``tau_c = J^T u`` ((eq3), (s3_14) / (s3_32)) plus the guard values
    ``x, x_r, lower, upper, det J`` (common subexpressions eliminated).
``<prefix>_update_fn``
    The discrete-time update over one sample ``DT`` with ``q, dq, fe`` held
    (:data:`UPDATE_SCHEME`): exact zero-order hold of the linear admittance
    (eq10) in ``e = x_r - x_d`` (matrix exponential by mpmath at export time),
    explicit Euler ``W+ = W + DT dW`` for the weights ((s3_22) or the
    sigma-modification).
``<prefix>_both_fn``
    Torque and update in one evaluation (shared subexpressions).
``<prefix>_init_fn``
    ``xa(t0) = [x_d(t0); dx_d(t0)]``, ``W = 0``.

The guard set ``lower_i < x_i < upper_i`` is the scenario's safety set (step
outputs ``lower``, ``upper``) intersected with the domain of the law's barrier
(IBLF: its constant bound), so that every state the C accepts is one where
the law is defined. A code target (:mod:`fxtsym.codegen._c_code`) turns
these Functions into files; a new target reuses them.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import casadi as ca
import mpmath
import numpy as np

from fxtsym.codegen._errors import ExportError

__all__ = ["UPDATE_SCHEME", "PLANT_SUBSTEPS", "GUARD", "ControllerCode", "prefix_of", "check_name", "plant_rk4",
           "controller_code"]

#: discretisation used by ``<prefix>_update`` (also printed into the header)
UPDATE_SCHEME = (
    "xa: exact zero-order hold of (eq10) in e = x_r - x_d, per axis\n"
    "    [e; de](t+DT) = expm(A DT) [e; de](t) + int_0^DT expm(A s) ds B f_e(t),\n"
    "    A = [[0, 1], [-k_k/k_m, -k_b/k_m]], B = [0; 1/k_m]; x_r = x_d + e, dx_r = dx_d + de\n"
    "    with x_d, dx_d (xd) exact at t + DT (exact for f_e held over the sample);\n"
    "W:  explicit Euler, W(t+DT) = W(t) + DT dW(t), dW the weight law ((s3_22) or\n"
    "    S z2 - k4 W) evaluated at the sample (regressor S(Z) z2 held).")

#: classical RK4 steps per sample of the plant in the C scenario benchmark
PLANT_SUBSTEPS = 1

#: names of the guard outputs of the tau/update/both Functions, in order
GUARD = ("x", "x_r", "lower", "upper", "det_J")

_REQUIRED_IN = ("t", "q", "dq", "fe", "xa", "W")
_REQUIRED_OUT = ("tau", "dxa", "dW", "x", "x_r")


def prefix_of(name: str) -> str:
    """C symbol prefix of controller ``name``.

    Parameters
    ----------
    name : str
        Controller name (e.g. ``"fxt-nn"``).

    Returns
    -------
    str
        ``"fxtsym_"`` + ``name`` with ``-`` replaced by ``_`` (``"fxtsym_fxt_nn"``).
    """
    return "fxtsym_" + name.replace("-", "_")


def check_name(name: str) -> None:
    """Refuse a controller name that is not registered.

    Parameters
    ----------
    name : str
        Requested controller.

    Raises
    ------
    ExportError
        Naming the registered controllers (:data:`fxtsym.registry.CONTROLLERS`).
    """
    from fxtsym.registry import CONTROLLERS

    if name not in CONTROLLERS:
        raise ExportError(f"--controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")


@dataclass(frozen=True)
class ControllerCode:
    """The Functions generated for one controller (see the module docstring).

    Attributes
    ----------
    name, prefix : str
        Controller name and C prefix.
    step : casadi.Function
        The controller's step.
    ctrl, tau, update, both, init : casadi.Function
        The generated library Functions.
    n, m, n_xa, n_W : int
        Sizes of ``q`` (joints), ``fe`` (task axes), ``xa`` (``2 m``), ``W``.
    dt : float
        Sample time ``DT`` [s] of :attr:`update`.
    check_jacobian : bool
        The law inverts ``J`` ((eq4), model-based controllers): ``|det J| <= det_tol`` is singular.
    det_tol : float
        Singularity threshold.
    Ad, Bd : numpy.ndarray
        Per-axis ZOH matrices of (eq10), shapes ``(m, 2, 2)`` and ``(m, 2)``.
    plant_step, human_force, kinematics : casadi.Function
        Plant RK4 over one sample (eq1), the force profile (fe), ``q -> (x, J)``.
    q0, dq0 : tuple
        Initial joint state of the scenario.
    scenario : fxtsym.config.Scenario
    orientation : fxtsym.config.OrientationRef or None
        Explicit orientation reference of a pose task (``None``: the scenario's).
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
    m: int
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
        """The library Functions in generation order.

        Returns
        -------
        list of casadi.Function
            ``ctrl, tau, update, both, init``.
        """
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


def _check_step(step: ca.Function) -> None:
    ins, outs = list(step.name_in()), list(step.name_out())
    if ins != list(_REQUIRED_IN):
        raise ExportError(f"controller step must have inputs {list(_REQUIRED_IN)}, has {ins}")
    missing = [o for o in _REQUIRED_OUT if o not in outs]
    if not ({"lower", "upper"} <= set(outs) or "k_c" in outs):
        missing.append("lower/upper (or k_c)")
    if missing:
        raise ExportError(f"controller step lacks outputs {missing} (has {outs})")
    bad = [o for o in outs if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", o)]
    if bad:
        raise ExportError(f"controller output names {bad} are not C identifiers")


def _check_admittance(step: ca.Function, xd_fn: ca.Function, adm: tuple, m: int, seed: int = 3) -> None:
    """The exact ZOH needs the step's ``dxa`` to be (eq10); checked at random points before generating."""
    km, kb, kk = (np.asarray(v) for v in adm)
    rng = np.random.default_rng(seed)
    for _ in range(4):
        t = rng.uniform(0, 60)
        xa, fe = rng.normal(0, 0.1, 2 * m), rng.normal(0, 2, m)
        args = {"t": t, "q": rng.normal(0.8, 0.3, step.size1_in(1)), "dq": rng.normal(0, 0.3, step.size1_in(2)),
                "fe": fe, "xa": xa, "W": rng.normal(0, 1, step.size1_in(5))}
        got = np.asarray(step(**args)["dxa"]).ravel()
        xd, dxd, ddxd = (np.asarray(v).ravel() for v in xd_fn(t))
        want = np.concatenate([xa[m:], ddxd + (fe - kb * (xa[m:] - dxd) - kk * (xa[:m] - xd)) / km])
        if not np.allclose(got, want, rtol=1e-12, atol=1e-12):
            raise ExportError("the controller's dxa is not the admittance model (eq10) with the scenario's "
                              f"km, kb, kk: the exact ZOH update does not apply (max diff {np.max(abs(got - want))})")


def _guard_set(ctl, out: dict, step: ca.Function, m: int) -> tuple:
    """``(lower, upper)`` the C accepts: the safety set within the law's barrier domain."""
    names = set(step.name_out())
    if {"lower", "upper"} <= names:
        lo, hi = out["lower"], out["upper"]
    else:  # a step from before the safety-set outputs: the symmetric bound of the law
        return -out["k_c"], out["k_c"]
    asymmetric = bool(getattr(getattr(ctl.scenario, "constraints", None), "asymmetric", False))
    kd = getattr(ctl, "k_c_design", None)
    if asymmetric:
        if kd is not None:  # IBLF: the constant box of the law
            lo = ca.fmax(lo, ca.DM(list(kd[0])))
            hi = ca.fmin(hi, ca.DM(list(kd[1])))
        return lo, hi
    if "k_c" in names:  # symmetric: the law's barrier lives on |x| < k_c (IBLF: constant; literal: signed)
        lo, hi = ca.fmax(lo, -out["k_c"]), ca.fmin(hi, out["k_c"])
    return lo, hi


def _orientation_of(ctl):
    """An explicit orientation reference of the controller (older ``options.orientation``), else ``None``."""
    return getattr(getattr(ctl, "options", None), "orientation", None)


def plant_rk4(plant: ca.Function, dt: float, prefix: str, substeps: int = PLANT_SUBSTEPS) -> ca.Function:
    """``(q, dq, tau, fe) -> (q+, dq+)``: classical RK4 of the plant (eq1) over one sample, ``tau, fe`` held.

    Parameters
    ----------
    plant : casadi.Function
        ``plant(q, dq, tau, fe) -> ddq``.
    dt : float
        Sample time [s].
    prefix : str
        C prefix (the Function is ``<prefix>_plant_step``).
    substeps : int
        RK4 steps per sample.

    Returns
    -------
    casadi.Function
        ``<prefix>_plant_step(q, dq, tau, fe) -> (q_next, dq_next)``.
    """
    q, dq, tau, fe = (ca.SX.sym(nm, plant.sparsity_in(i)) for i, nm in enumerate(("q", "dq", "tau", "fe")))
    n = q.numel()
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


def controller_code(name: str, scenario=None, *, controller=None, step: ca.Function | None = None,
                    dt: float | None = None, det_tol: float | None = None,
                    check_jacobian: bool | None = None) -> ControllerCode:
    """Build the Functions that :func:`fxtsym.codegen.export_c` generates for controller ``name``.

    Parameters
    ----------
    name : str
        One of :data:`fxtsym.registry.CONTROLLERS` (any C-identifier-like name when ``controller``
        is given).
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
        For a redundant arm (``m < n``) the measure is ``sqrt(det(J J^T))``.
    check_jacobian : bool, optional
        Default: the law is model-based (it inverts J through (eq4)).

    Returns
    -------
    ControllerCode

    Raises
    ------
    ExportError
        Unknown controller, ``dt <= 0``, a step without the required inputs/outputs, or a
        ``dxa`` that is not (eq10) (the exact ZOH would not apply).
    """
    from fxtsym import config
    from fxtsym.admittance import desired_sx

    scenario = scenario if scenario is not None else config.paper_scenario()
    dt = float(scenario.sim.dt if dt is None else dt)
    if not (math.isfinite(dt) and dt > 0):
        raise ExportError(f"dt must be > 0, got {dt}")
    ctl = controller
    if ctl is None:
        from fxtsym.controllers import build_controller

        check_name(name)
        ctl = build_controller(name, scenario)
    scenario = ctl.scenario
    step = step if step is not None else ctl.step
    _check_step(step)
    prefix = prefix_of(name)
    n, m = step.size1_in(1), step.size1_in(3)
    n_xa, n_W = step.size1_in(4), step.size1_in(5)
    if n_xa != 2 * m:
        raise ExportError(f"xa must have 2 m = {2 * m} entries (m = size of fe), has {n_xa}")
    orientation = _orientation_of(ctl)
    J, qJ = ctl.task.J, ctl.task.q
    if check_jacobian is None:
        check_jacobian = not ctl.nn
    if det_tol is None:
        det_tol = 1e-9 * float(np.prod(scenario.lengths))
    adm = scenario.admittance

    # ctrl: the step unchanged under the exported name (an MX call keeps its exact operation sequence)
    mx = [ca.MX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
    ctrl = ca.Function(prefix + "_ctrl", mx, step.call(mx), list(step.name_in()), list(step.name_out()))

    sx = [ca.SX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
    args = dict(zip(step.name_in(), sx))
    out = step.call(args)
    Jq = ca.substitute(J, qJ, args["q"])
    detJ = ca.det(Jq) if Jq.size1() == Jq.size2() else ca.sqrt(ca.det(Jq @ Jq.T))
    lo, hi = _guard_set(ctl, out, step, m)
    guard = [out["x"], out["x_r"], lo, hi, detJ]
    ins = list(step.name_in())
    tau = ca.Function(prefix + "_tau", sx, [out["tau"], *guard], ins, ["tau", *GUARD], {"cse": True})

    t, fe, xa, W = args["t"], args["fe"], args["xa"], args["W"]
    xd0, dxd0, _ = desired_sx(t, scenario.trajectory, m, orientation)
    xd1 = ca.substitute(xd0, t, t + dt)
    dxd1 = ca.substitute(dxd0, t, t + dt)
    ts = ca.SX.sym("t")
    xd_fn = ca.Function("xd", [ts], list(desired_sx(ts, scenario.trajectory, m, orientation)))
    _check_admittance(step, xd_fn, (adm.km[:m], adm.kb[:m], adm.kk[:m]), m)
    Ad = np.zeros((m, 2, 2))
    Bd = np.zeros((m, 2))
    xr_next, dxr_next = [], []
    for i in range(m):
        Ad[i], Bd[i] = _zoh(adm.km[i], adm.kb[i], adm.kk[i], dt)
        e, de = xa[i] - xd0[i], xa[m + i] - dxd0[i]
        e1 = Ad[i, 0, 0] * e + Ad[i, 0, 1] * de + Bd[i, 0] * fe[i]
        de1 = Ad[i, 1, 0] * e + Ad[i, 1, 1] * de + Bd[i, 1] * fe[i]
        xr_next.append(xd1[i] + e1)
        dxr_next.append(dxd1[i] + de1)
    W_next = W + dt * out["dW"]
    xa_next = ca.vertcat(*xr_next, *dxr_next)
    update = ca.Function(prefix + "_update_fn", sx, [xa_next, W_next, *guard], ins,
                         ["xa_next", "W_next", *GUARD], {"cse": True})
    both = ca.Function(prefix + "_both_fn", sx, [out["tau"], xa_next, W_next, *guard], ins,
                       ["tau", "xa_next", "W_next", *GUARD], {"cse": True})
    t0 = ca.SX.sym("t0")
    a0, da0, _ = desired_sx(t0, scenario.trajectory, m, orientation)
    init = ca.Function(prefix + "_init_fn", [t0], [ca.vertcat(a0, da0), ca.SX.zeros(n_W)], ["t0"], ["xa", "W"])

    plant_step = plant_rk4(ctl.plant, dt, prefix)
    ht = ca.SX.sym("t")
    human_force = ca.Function(prefix + "_human_force", [ht], [ctl.human_force(ht)], ["t"], ["fe"])
    kinematics = ca.Function("kinematics", [ctl.task.q], [ctl.task.x, ctl.task.J], ["q"], ["x", "J"])
    return ControllerCode(name, prefix, step, ctrl, tau, update, both, init, n, m, n_xa, n_W, dt,
                          bool(check_jacobian), float(det_tol), Ad, Bd, plant_step, human_force, kinematics,
                          tuple(scenario.sim.q0), tuple(scenario.sim.dq0), scenario, orientation)
