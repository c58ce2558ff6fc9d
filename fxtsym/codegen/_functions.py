"""The shared generator: the ``casadi.Function`` s every code target emits for one controller.

For a controller of :mod:`fxtsym.laws.controllers` (``prefix = "fxtsym_" + name`` with ``-`` -> ``_``) and the
export options (:class:`ExportOptions`: which of the reference, the bounds and the gains are runtime
inputs), over the law :func:`fxtsym.laws.controllers.law_function` (inputs ``t, q, dq, fe, e, W, origin``,
the runtime inputs ``in_*`` and gains ``g_*``; ``e = [x_r - x_d; dx_r - dx_d]`` the admittance error):

``<prefix>_tau``
    ``tau_c = J^T u`` ((eq3), (s3_14) / (s3_32)) plus the guard values ``x, x_r, lower, upper, det J``.
``<prefix>_both``
    ``tau``, the weight rate ``dW`` and the guard values in one evaluation (shared subexpressions).
``<prefix>_eval_fn``
    Every output of the law (:data:`fxtsym.laws.controllers.STEP_OUTPUTS`).
``<prefix>_sched``
    The scenario's schedules of the runtime inputs at ``t`` (``<prefix>_scenario_inputs``).
``<prefix>_desired``
    The scenario's ``x_d, dx_d, ddx_d`` at ``t`` (harnesses: ``e = xa - [x_d; dx_d]``).
``<prefix>_human_force``
    The scenario's ``f_e(t)`` (``<prefix>_scenario_force``).
``<prefix>_ctrl``
    The controller's ``step`` unchanged (``t, q, dq, fe, xa, W``): what
    :func:`fxtsym.codegen.external_controller` loads.

The discrete update (:data:`UPDATE_SCHEME`) is hand-written C: (eq10) in ``e`` is linear,
time-invariant and independent of ``x_d``, so its zero-order hold is exact for any runtime reference
and any ``dt``. The guard set ``lower_i < x_i < upper_i`` is the safety set (the runtime bound or the
scenario's) intersected with the domain of the law's barrier (IBLF: its constant bound).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from fxtsym.codegen._core import export_design
from fxtsym.codegen._errors import ExportError
from fxtsym.codegen._rewrite import rewrite

__all__ = ["UPDATE_SCHEME", "PLANT_SUBSTEPS", "GUARD", "TAU_LIMIT", "W_LIMIT_MAX", "GAIN_LIMIT", "ZOH_ORDER",
           "ExportOptions", "check_options", "ControllerCode", "prefix_of", "check_name", "plant_rk4",
           "controller_code", "zoh_series_remainder"]

#: Taylor order of the in-C zero-order hold for a dt other than DT (remainder bound: :func:`zoh_series_remainder`)
ZOH_ORDER = 14

#: discretisation used by ``<prefix>_update`` / ``_step_update`` (also printed into the header)
UPDATE_SCHEME = (
    "e:  exact zero-order hold of (eq10) in e = x_r - x_d, per axis (independent of x_d: exact for any\n"
    "    reference, runtime or scenario), over the dt given to the call:\n"
    "    [e; de](t+dt) = expm(A dt) [e; de](t) + int_0^dt expm(A s) ds B f_e(t),\n"
    "    A = [[0, 1], [-k_k/k_m, -k_b/k_m]], B = [0; 1/k_m]  (f_e held over the sample).\n"
    "    dt == DT: the matrices computed at export (mpmath, 50 digits).  Other dt: the exponential of\n"
    "    the augmented 3x3 matrix [[A, B], [0, 0]] dt by scaling and squaring (h = dt/2^s with\n"
    "    ||[[A, B], [0, 0]]||_inf h <= 1/2) of its Taylor series to order 14, whose remainder is\n"
    "    <= r^15/15! (16/(16 - r)) <= 2.4e-17 (r <= 1/2) before the s squarings.\n"
    "W:  explicit Euler, W(t+dt) = W(t) + dt dW(t), dW the weight law ((s3_22) or S z2 - k4 W)\n"
    "    evaluated at the sample (regressor S(Z) and z2 held); first order in dt.")

#: classical RK4 steps per sample of the plant in the C scenario benchmark
PLANT_SUBSTEPS = 1

#: an IBLF whose constant box lies inside the scenario's bound at every t (``iblf_bound = "min"``, symmetric)
#: is guarded by that box alone, without evaluating the time-varying bound (``False``: both, intersected)
CONSTANT_IBLF_GUARD = True

#: ``_step`` and ``_step_update`` first evaluate ``<prefix>_branch`` (the law's branch conditions ``a < b``:
#: the Taylor branches of the barrier core near ``z1 = 0``); where none holds they call
#: ``<prefix>_tau_fast`` / ``<prefix>_both_fast``, the same law with every condition false, so that the
#: branch not taken is not computed (an SX ``if_else`` computes both), else the full Functions
#: (:func:`fxtsym.codegen._rewrite.rewrite`). ``False``: the full Functions only
FAST_PATH = True

#: with :data:`FAST_PATH`, also ``<prefix>_tau_near`` / ``<prefix>_both_near``: the law with every branch
#: condition true, called where every one holds (every axis on the Taylor branch of the core, where the closed
#: loop spends most samples); the full Functions then run only where the axes disagree
NEAR_PATH = True

#: names of the guard outputs of the tau/both Functions, in order
GUARD = ("x", "x_r", "lower", "upper", "det_J")

#: without ``--tau-max``: ``|tau_j|`` above this [N m] is status ``E_TAU_LIMIT`` (a sanity limit, not a rating)
TAU_LIMIT = 1e6
#: largest ``|W_i|`` [N] the C accepts (lower for the fixed-time law, see :func:`controller_code`)
W_LIMIT_MAX = 1e6
#: ``--gains runtime``: ``k4``, ``k5`` above this are ``E_GAINS`` (keeps the weight update finite)
GAIN_LIMIT = 1e100

_REQUIRED_IN = ("t", "q", "dq", "fe", "xa", "W")
_REQUIRED_OUT = ("tau", "dxa", "dW", "x", "x_r")
_CHOICES = {"reference": ("runtime", "scenario"), "bounds": ("auto", "runtime", "scenario"),
            "gains": ("compiled", "runtime")}


def zoh_series_remainder(order: int = ZOH_ORDER, r: float = 0.5) -> float:
    """Bound on the truncation error of the Taylor series of ``expm(X)`` for ``||X|| <= r``.

    Parameters
    ----------
    order : int
        Last term kept (``X^order / order!``).
    r : float
        Norm bound (``< order + 2``).

    Returns
    -------
    float
        ``r^(K+1)/(K+1)! * (K+2)/(K+2-r)`` with ``K = order`` (the tail is dominated by a geometric series
        of ratio ``r/(K+2)``).
    """
    k = order
    return r ** (k + 1) / math.factorial(k + 1) * (k + 2) / (k + 2 - r)


@dataclass(frozen=True)
class ExportOptions:
    """What of the law is an input of the exported C, and the limits of its calls."""

    reference: str = "runtime"
    """``"runtime"``: ``x_d, dx_d, ddx_d`` are fields of ``<prefix>_inputs``; ``"scenario"``: compiled (xd)."""
    bounds: str = "auto"
    """``"runtime"``: the bound and its two rates are fields of ``<prefix>_inputs``; ``"scenario"``: compiled (kc);
    ``"auto"``: ``"runtime"`` unless the law's constant bound is taken from the scenario's ``k_c(t)`` (IBLF with
    ``[controller] iblf_bound = "min"`` or asymmetric bounds), which a runtime bound would contradict."""
    gains: str = "compiled"
    """``"runtime"``: ``kappa1, theta1, theta2, k1, k2, k3, k4, k5`` live in the state (``<prefix>_set_gains``)."""
    tau_max: tuple | None = None
    """Per-joint torque limits [N m] (``--tau-max``): tau is clipped, status ``SATURATED``; ``None``: no clipping."""
    dt_min: float | None = None
    """Smallest dt [s] of ``_update``/``_step_update``; default ``DT / 1000``."""
    dt_max: float | None = None
    """Largest dt [s]; default ``10 DT``."""


def check_options(options: ExportOptions, scenario, name: str, controller=None) -> ExportOptions:
    """Refuse contradicting export options before any generation; fill the dt range defaults.

    Parameters
    ----------
    options : ExportOptions
    scenario : fxtsym.config.Scenario
    name : str
        Controller name (IBLF's constant bound).
    controller : fxtsym.laws.controllers.Controller, optional
        Its ``options`` override ``scenario.controller``.

    Returns
    -------
    ExportOptions
        With ``dt_min``, ``dt_max`` and ``tau_max`` (tuple of float) resolved.

    Raises
    ------
    ExportError
        Naming the option (``--reference``, ``--bounds``, ``--gains``, ``--tau-max``, ``--dt-min``,
        ``--dt-max``) and the broken condition.
    """
    from fxtsym.laws.registry import REGISTRY

    for opt, ok in _CHOICES.items():
        val = getattr(options, opt)
        if val not in ok:
            raise ExportError(f"--{opt} must be one of {', '.join(ok)}, got {val!r}")
    n = len(scenario.sim.q0)
    tau_max = options.tau_max
    if tau_max is not None:
        try:
            tau_max = tuple(float(v) for v in tau_max)
        except (TypeError, ValueError):
            raise ExportError(f"--tau-max must be {n} numbers (one per joint), got {options.tau_max!r}") from None
        if len(tau_max) != n:
            raise ExportError(f"--tau-max needs one limit per joint (n = {n}), got {len(tau_max)}: {list(tau_max)}")
        if not all(math.isfinite(v) and v > 0 for v in tau_max):
            raise ExportError(f"--tau-max must be finite and > 0 on every joint, got {list(tau_max)}")
    dt = float(scenario.sim.dt)
    lo = dt / 1000 if options.dt_min is None else options.dt_min
    hi = 10 * dt if options.dt_max is None else options.dt_max
    for opt, v in (("--dt-min", lo), ("--dt-max", hi)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise ExportError(f"{opt} must be a finite number > 0 [s], got {v!r}")
    lo, hi = float(lo), float(hi)
    if not lo < hi:
        raise ExportError(f"--dt-min {lo:g} s must be < --dt-max {hi:g} s (the valid dt range is empty)")
    if not lo <= dt <= hi:
        raise ExportError(f"the scenario's sample time [sim] dt = {dt:g} s (the default dt of the header, _DT) must lie "
                          f"in [--dt-min, --dt-max] = [{lo:g}, {hi:g}] s")
    spec = REGISTRY.get(name)
    ctl_opts = getattr(controller, "options", None) or scenario.controller
    constant_from_scenario = (spec is not None and not spec.time_varying
                              and (scenario.constraints.asymmetric or ctl_opts.iblf_bound == "min"))
    bounds = options.bounds
    if bounds == "auto":
        bounds = "scenario" if constant_from_scenario else "runtime"
    if bounds == "runtime" and constant_from_scenario:
        raise ExportError(
            f"--bounds runtime contradicts {name}: its constant bound is taken from the scenario's k_c(t) "
            f"({'the tightest box of [constraints] lower/upper' if scenario.constraints.asymmetric else '[controller] iblf_bound = min'}"
            "), which a runtime bound replaces; pass --bounds scenario, or (symmetric bounds) set [controller] "
            "iblf_bound to numbers, then the runtime k_c is the safety set and the law keeps that constant")
    return ExportOptions(options.reference, bounds, options.gains, tau_max, lo, hi)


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
        Naming the registered controllers (:func:`fxtsym.laws.registry.names`).
    """
    from fxtsym.laws.registry import names

    CONTROLLERS = names()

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
    law : casadi.Function
        :func:`fxtsym.laws.controllers.law_function` for the export options.
    ctrl, tau, both, eval_fn, sched, desired, human_force : casadi.Function
        The generated library Functions (``sched`` is ``None`` when nothing is a runtime input).
    n, m, n_xa, n_W : int
        Sizes of ``q`` (joints), ``fe`` (task axes), ``e`` (``2 m``), ``W``.
    dt : float
        Default sample time ``DT`` [s] (the scenario's).
    options : ExportOptions
        Resolved export options (dt range, torque limits).
    input_names : tuple of str
        Fields of ``<prefix>_inputs`` (each ``m`` doubles), in order.
    gain_names : tuple of str
        Fields of ``<prefix>_gains`` (``--gains runtime``), in order; empty otherwise.
    default_gains : dict
        Their values from the scenario (``theta`` under ``readings.theta``).
    origin : tuple of float
        Default task origin ``(x, y)`` [m] in the base frame (:func:`fxtsym.models.task.task_origin`).
    w_limit : float
        Largest accepted ``|W_i|`` [N].
    nn_law : str or None
        ``"fixed_time"``, ``"sigma"`` or ``None``.
    check_jacobian : bool
        The law inverts ``J`` ((eq4), model-based controllers): ``|det J| <= det_tol`` is singular.
    det_tol : float
        Singularity threshold.
    A, B : numpy.ndarray
        Per-axis (eq10) in ``e``: shapes ``(m, 2, 2)`` and ``(m, 2)``.
    Ad, Bd : numpy.ndarray
        Their exact ZOH over ``dt``, shapes ``(m, 2, 2)`` and ``(m, 2)``.
    plant_step, kinematics : casadi.Function
        Plant RK4 over one sample (eq1), ``q -> (x, J)`` (default origin).
    q0, dq0 : tuple
        Initial joint state of the scenario.
    scenario : fxtsym.config.Scenario
    orientation : fxtsym.config.OrientationRef or None
        Explicit orientation reference of a pose task (``None``: the scenario's).
    tau_fast, both_fast : casadi.Function or None
        ``tau`` and ``both`` with every branch condition false (:data:`FAST_PATH`); ``None`` without one.
    branch : casadi.Function or None
        ``<prefix>_branch``: 0 when no branch condition of the law holds (the fast Functions run), 1 when every
        one holds (the near Functions), 2 otherwise (the full Functions).
    tau_near, both_near : casadi.Function or None
        ``tau`` and ``both`` with every branch condition true (:data:`NEAR_PATH`); ``None`` without them.
    """

    name: str
    prefix: str
    step: ca.Function
    law: ca.Function
    ctrl: ca.Function
    tau: ca.Function
    both: ca.Function
    eval_fn: ca.Function
    sched: ca.Function | None
    desired: ca.Function
    human_force: ca.Function
    n: int
    m: int
    n_xa: int
    n_W: int
    dt: float
    options: ExportOptions
    input_names: tuple
    gain_names: tuple
    default_gains: dict = field(repr=False)
    origin: tuple
    w_limit: float
    nn_law: str | None
    check_jacobian: bool
    det_tol: float
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    Ad: np.ndarray = field(repr=False)
    Bd: np.ndarray = field(repr=False)
    plant_step: ca.Function | None = field(default=None, repr=False)
    kinematics: ca.Function | None = field(default=None, repr=False)
    q0: tuple = ()
    dq0: tuple = ()
    scenario: object = field(default=None, repr=False)
    orientation: object = field(default=None, repr=False)
    tau_fast: ca.Function | None = field(default=None, repr=False)
    both_fast: ca.Function | None = field(default=None, repr=False)
    branch: ca.Function | None = field(default=None, repr=False)
    tau_near: ca.Function | None = field(default=None, repr=False)
    both_near: ca.Function | None = field(default=None, repr=False)

    def functions(self) -> list:
        """The library Functions in generation order.

        Returns
        -------
        list of casadi.Function
            ``tau, both, eval_fn, [sched], desired, human_force, ctrl, [tau_fast, both_fast, branch,
            tau_near, both_near]``.
        """
        return [f for f in (self.tau, self.both, self.eval_fn, self.sched, self.desired, self.human_force,
                            self.ctrl, self.tau_fast, self.both_fast, self.branch, self.tau_near, self.both_near)
                if f is not None]


def _zoh(km: float, kb: float, kk: float, dt: float) -> tuple:
    """Exact ZOH matrices of ``km e'' + kb e' + kk e = f`` over ``dt`` (mpmath, 50 digits)."""
    import mpmath  # here, not at the top: a warm-cache `fxtsym simulate` imports this package (issue 20)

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


def _constant_box_inside(ctl, bounds: str) -> bool:
    """Whether the scenario's (kc) bound holds the IBLF's constant box at every t, in floating point.

    ``[controller] iblf_bound = "min"`` with symmetric bounds is ``k_d = |o| - |a|`` and the bound is
    ``|o + a cos(w t + p)|`` (written ``sign(o) (o + a cos)``, or ``o >= 0``): with ``|cos| <= 1`` and
    rounding monotone, ``fl(o + fl(a c)) >= fl(o - |a|)``, so ``max(-k_c(t), -k_d) = -k_d`` exactly. Then the
    guard needs no time-varying bound (issue 20: its 2 cos and 4 fmin/fmax were a tenth of the IBLF step).
    """
    sc = ctl.scenario
    opts = getattr(ctl, "options", None) or sc.controller
    c = getattr(sc, "constraints", None)
    return (bounds == "scenario" and getattr(ctl, "k_c_design", None) is not None and c is not None
            and not c.asymmetric and opts.iblf_bound == "min"
            and (sc.readings.kc_sign == "abs" or all(o >= 0 for o in c.offset)))


def _guard_set(ctl, out: dict, m: int, bounds: str = "runtime") -> tuple:
    """``(lower, upper)`` the C accepts: the safety set within the law's barrier domain."""
    lo, hi = out["lower"], out["upper"]
    kd = getattr(ctl, "k_c_design", None)
    if CONSTANT_IBLF_GUARD and _constant_box_inside(ctl, bounds):
        k = ca.DM([float(v) for v in kd])
        return -k + 0 * out["k_c"], k + 0 * out["k_c"]
    if bool(getattr(getattr(ctl.scenario, "constraints", None), "asymmetric", False)):
        if kd is not None:  # IBLF: the constant box of the law
            lo = ca.fmax(lo, ca.DM(list(kd[0])))
            hi = ca.fmin(hi, ca.DM(list(kd[1])))
        return lo, hi
    # symmetric: the law's barrier lives on |x| < k_c (IBLF: constant; literal: signed)
    return ca.fmax(lo, -out["k_c"]), ca.fmin(hi, out["k_c"])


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


def _default_gains(scenario) -> dict:
    from fxtsym.laws.controllers import effective_theta

    g = scenario.gains
    th1, th2 = effective_theta(scenario)
    return dict(kappa1=tuple(g.kappa1), theta1=tuple(th1), theta2=tuple(th2), k1=tuple(g.k1), k2=tuple(g.k2),
                k3=tuple(g.k3), k4=float(g.k4), k5=float(g.k5))


def _w_limit(scenario, nn_law, gains_runtime: bool) -> float:
    """Largest ``|W_i|`` with every term of the weight law finite: ``k |W|^(2 p_c - 1) <= 1e200``."""
    if nn_law != "fixed_time":
        return W_LIMIT_MAX
    g = scenario.gains
    k = GAIN_LIMIT if gains_runtime else max(g.k4, g.k5, 1.0)
    return float(min(W_LIMIT_MAX, 10.0 ** ((200.0 - math.log10(k)) / (2 * g.p_c - 1))))


def controller_code(name: str, scenario=None, *, controller=None, step: ca.Function | None = None,
                    options: ExportOptions | None = None, det_tol: float | None = None,
                    check_jacobian: bool | None = None) -> ControllerCode:
    """Build the Functions that :func:`fxtsym.codegen.export_c` generates for controller ``name``.

    Parameters
    ----------
    name : str
        One of :func:`fxtsym.laws.registry.names` (any C-identifier-like name when ``controller``
        is given).
    scenario : fxtsym.config.Scenario, optional
        Default: :func:`fxtsym.config.paper_scenario`.
    controller : fxtsym.laws.controllers.Controller, optional
        Already built controller (skips :func:`fxtsym.laws.controllers.build_controller`).
    step : casadi.Function, optional
        Replace the controller's step for ``<prefix>_ctrl`` (same IO names); used to test the machinery.
    options : ExportOptions, optional
        Runtime inputs, dt range, torque limits (default: runtime reference and bounds, compiled gains).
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
        Unknown controller, contradicting options (:func:`check_options`), a step without the
        required inputs/outputs, or a ``dxa`` that is not (eq10) (the exact ZOH would not apply).
    """
    from fxtsym import config
    from fxtsym.models.admittance import desired_sx
    from fxtsym.laws.controllers import RUNTIME_GAINS, law_function, runtime_input_names
    from fxtsym.models.task import task_origin

    scenario = scenario if scenario is not None else config.paper_scenario()
    opts = check_options(options or ExportOptions(), scenario, name, controller)
    dt = float(scenario.sim.dt)
    ctl = controller
    if ctl is None:
        from fxtsym.laws.controllers import build_controller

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
    if check_jacobian is None:
        check_jacobian = not ctl.nn
    if det_tol is None:
        det_tol = 1e-9 * float(np.prod(scenario.lengths))
    adm = scenario.admittance

    # ctrl: the step unchanged under the exported name (an MX call keeps its exact operation sequence)
    mx = [ca.MX.sym(step.name_in(i), step.sparsity_in(i)) for i in range(step.n_in())]
    ctrl = ca.Function(prefix + "_ctrl", mx, step.call(mx), list(step.name_in()), list(step.name_out()))

    ts = ca.SX.sym("t")
    xd_fn = ca.Function("xd", [ts], list(desired_sx(ts, scenario.trajectory, m, orientation)))
    _check_admittance(step, xd_fn, (adm.km[:m], adm.kb[:m], adm.kk[:m]), m)

    law = law_function(ctl, reference=opts.reference, bounds=opts.bounds, gains=opts.gains)
    sx = [ca.SX.sym(law.name_in(i), law.sparsity_in(i)) for i in range(law.n_in())]
    args = dict(zip(law.name_in(), sx))
    out = law.call(args)
    # the step and step_update over the export's stabilising function (fxtsym.codegen._core: the barrier
    # core's near branch and rates from SymPy's forms); _eval_fn and _ctrl keep the simulator's
    design = export_design(ctl) if opts.gains == "compiled" else None
    out_x = out if design is None else law_function(
        replace(ctl, design=design), reference=opts.reference, bounds=opts.bounds, gains=opts.gains).call(args)
    Jq = ca.substitute(ctl.task.J, ctl.task.q, args["q"])
    detJ = ca.det(Jq) if Jq.size1() == Jq.size2() else ca.sqrt(ca.det(Jq @ Jq.T))
    lo, hi = _guard_set(ctl, out, m, opts.bounds)
    guard = [out["x"], out["x_r"], lo, hi, detJ]
    ins = list(law.name_in())
    # the step and the fused step_update are rewritten (exact algebra, fxtsym.codegen._rewrite); _ctrl and
    # _eval_fn keep the law's own operations
    tau_law = ca.Function(prefix + "_tau", sx, [out_x["tau"], *guard], ins, ["tau", *GUARD], {"cse": True})
    both_law = ca.Function(prefix + "_both", sx, [out_x["tau"], out_x["dW"], *guard], ins, ["tau", "dW", *GUARD],
                           {"cse": True})
    tau, both = rewrite(tau_law), rewrite(both_law)
    tau_fast = both_fast = branch = tau_near = both_near = None
    if FAST_PATH:
        tau_fast, branch, count = rewrite(tau_law, branch=True, name=prefix + "_tau_fast")
        both_fast, _, _ = rewrite(both_law, branch=True, name=prefix + "_both_fast")
        if NEAR_PATH:
            tau_near, _, _ = rewrite(tau_law, branch=True, assume=1.0, name=prefix + "_tau_near")
            both_near, _, _ = rewrite(both_law, branch=True, assume=1.0, name=prefix + "_both_near")
        branch = ca.Function(prefix + "_branch", branch.sx_in(), branch.call(branch.sx_in()),
                             list(branch.name_in()), ["branch"], {"cse": True})
        if count == 0:  # nothing to specialise: the fast Functions would be the full ones
            tau_fast = both_fast = branch = tau_near = both_near = None
    eval_fn = ca.Function(prefix + "_eval_fn", sx, [out[k] for k in law.name_out()], ins,
                          [k for k in law.name_out()], {"cse": True})

    input_names = runtime_input_names(scenario, reference=opts.reference, bounds=opts.bounds)
    ref = desired_sx(ts, scenario.trajectory, m, orientation)
    from fxtsym.laws.controllers import bounds_sx

    sched_src = dict(zip(("x_d", "dx_d", "ddx_d"), ref))
    sched_src.update({k: v for k, v in bounds_sx(ts, scenario).items() if k not in ("lower", "upper")})
    sched = None
    if input_names:
        sched = ca.Function(prefix + "_sched", [ts], [sched_src[k] + 0 * ts for k in input_names], ["t"],
                            ["in_" + k for k in input_names], {"cse": True})
    desired = ca.Function(prefix + "_desired", [ts], [v + 0 * ts for v in ref], ["t"], ["x_d", "dx_d", "ddx_d"],
                          {"cse": True})
    human_force = ca.Function(prefix + "_human_force", [ts], [ctl.human_force(ts)], ["t"], ["fe"])

    A = np.zeros((m, 2, 2))
    B = np.zeros((m, 2))
    Ad = np.zeros((m, 2, 2))
    Bd = np.zeros((m, 2))
    for i in range(m):
        A[i] = [[0.0, 1.0], [-adm.kk[i] / adm.km[i], -adm.kb[i] / adm.km[i]]]
        B[i] = [0.0, 1.0 / adm.km[i]]
        Ad[i], Bd[i] = _zoh(adm.km[i], adm.kb[i], adm.kk[i], dt)
    plant_step = plant_rk4(ctl.plant, dt, prefix)
    kinematics = ca.Function("kinematics", [ctl.task.q], [ctl.task.x, ctl.task.J], ["q"], ["x", "J"])
    gain_names = RUNTIME_GAINS if opts.gains == "runtime" else ()
    return ControllerCode(name, prefix, step, law, ctrl, tau, both, eval_fn, sched, desired, human_force, n, m,
                          n_xa, n_W, dt, opts, tuple(input_names), tuple(gain_names), _default_gains(scenario),
                          tuple(float(v) for v in task_origin(scenario)), _w_limit(scenario, ctl.nn_law, bool(gain_names)),
                          ctl.nn_law, bool(check_jacobian), float(det_tol), A, B, Ad, Bd, plant_step, kinematics,
                          tuple(scenario.sim.q0), tuple(scenario.sim.dq0), scenario, orientation, tau_fast, both_fast,
                          branch, tau_near, both_near)
