"""The six controllers of Section IV as CasADi Functions: IBLF, TVIBLF, FxTTVIBLF, each with and without NN.

Every controller is one ``casadi.Function`` :attr:`Controller.step` with named
inputs ``t, q, dq, fe, xa, W`` and named outputs (``tau, u, dxa, dW, z1, z2,
alpha, dalpha, x, dx, x_r, dx_r, ddx_r, x_d, k_c, dk_c, bound, V1, V2, V3``),
so that a C export computes the joint torque ``tau`` and the rates ``dxa``
(admittance state ``xa = [x_r; dx_r]``, (eq10)) and ``dW`` (NN weights) from
the measurements alone.

Design, per task axis ``i`` (conventions of the team notes):

* ``eta1 = x = fk(q)``, ``eta2 = J dq``; ``z1 = eta1 - x_r``, ``z2 = eta2 - alpha`` (s3_1).
* ``alpha`` (s3_9) with ``rho``, ``omega`` from the symbolic core
  :func:`fxtsym.blf.tviblf_sx` (reading ``omega="derived"``) and the
  fixed-time terms ``theta1 sig(z1)^(2p-1) k^(2p-2)/D^e1 + theta2 sig(z1)^(2q-1) k^(2q-2)/D^e2``,
  ``D = k^2 - eta1^2``, with ``e1, e2 = p-1, q-1`` (reading ``alpha_exponent="consistent"``,
  the exponents for which (s3_9) in (s3_8) gives (s3_10)) or ``p+1, q+1`` ("printed").
* ``dalpha`` = total time derivative of ``alpha`` by CasADi forward AD
  (:func:`casadi.jtimes`) through *every* argument: ``eta1`` (direction ``eta2``),
  ``x_r`` (``dx_r``), ``dx_r`` (``ddx_r`` from (eq10)), ``k_c`` (``dk_c``), ``dk_c`` (``ddk_c``).
* model-based ``u`` (s3_14): ``Gx + Mx dalpha + Cx alpha - f_e - g z1 - k1 z2
  - 2^-p k2 sig(z2)^(2p-1) - 2^-q k3 sig(z2)^(2q-1)`` with ``g = k^2/(k^2 - eta1^2)``;
  ``F_x`` is added only for reading ``model_based_known="all"``; ``tau = J^T u`` (eq3).
* NN ``u`` (s3_32): ``-W^T S(Z) - f_e - g z1 - k1 z2 [- fixed-time terms]``,
  ``Z = [q, dq, alpha, dalpha]``; weights by (s3_22)+Remark 3 (FxT) or
  ``S z2 - k4 W`` (traditional, IBLF+NN and TVIBLF+NN).
* TVIBLF = FxTTVIBLF without fixed-time terms (Remark 4): ``theta1 = theta2 = 0``, ``k2 = k3 = 0``.
* IBLF = TVIBLF with a constant bound ``k_c_i = min_t |k_c_i(t)| = |offset_i| - amp_i``
  (0.38 m on both axes for (kc); ``ControllerOptions.iblf_bound``), ``dk_c = ddk_c = 0``.

Powers ``sig(z)^r = sign(z)|z|^r``; where ``r = 2 q_c - 1 < 1`` is differentiated
(the ``theta2`` term of ``alpha``, inside ``dalpha``) the regularised
``z (z^2 + eps^2)^((r-1)/2)`` is used (``ControllerOptions.eps``, default 1e-4 m;
``eps = 0`` is the unregularised law). ``reg_scope="all"`` also regularises the
``2 q_c - 1`` powers of ``u`` and (s3_22), which are not differentiated.

Model-based controllers take ``W`` of size 0 (``n_W = 0``) and return ``dW`` of size 0.
``V3 = 1/2 sum_i |W_hat_i|^2`` is (s3_23) with the unknown ideal weights set to 0.
Output ``k_c`` is the bound the law uses (constant for IBLF), ``bound`` the
scenario's (kc) under reading ``kc_sign`` (the safety constraint).

Readings (:data:`READINGS`; ``fxtsym.config.Readings``): ``kc_sign="literal"``
feeds the printed, negative ``k_c2`` into the law; since every term is even in
``(k_c, dk_c, ddk_c)`` (omega odd, multiplied by ``dk_c``) the law equals the
``"abs"`` law (tested) and only the (empty) constraint set differs.
``theta="per_axis"`` transposes Table I's theta pairs (:func:`effective_theta`).
``x0="origin_at_q0"`` measures the task position from ``fk(q0)`` so that both
Table I's ``x(0) = [0, 0]`` and ``q(0)`` hold (a reading added here).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.admittance import OrientationRef, admittance_accel, desired_sx, human_force_sx
from fxtsym.config import READINGS, ConfigError, Scenario
from fxtsym.design import design_function
from fxtsym.task import TaskModel, task_model
from fxtsym.rbfnn import LAWS, adaptive_law, nn_output, rbf_features, signed_power

__all__ = ["CONTROLLERS", "READINGS", "ControllerOptions", "Controller", "TaskModel", "task_model",
           "build_controller", "validate", "bound_sx", "design_bound", "effective_theta", "STEP_INPUTS",
           "STEP_OUTPUTS"]

CONTROLLERS = ("iblf", "tviblf", "fxt", "iblf-nn", "tviblf-nn", "fxt-nn")


STEP_INPUTS = ("t", "q", "dq", "fe", "xa", "W")
STEP_OUTPUTS = ("tau", "u", "dxa", "dW", "z1", "z2", "alpha", "dalpha", "x", "dx", "x_r", "dx_r", "ddx_r",
                "x_d", "k_c", "dk_c", "bound", "V1", "V2", "V3")


@dataclass(frozen=True)
class ControllerOptions:
    """Controller options not (yet) in :mod:`fxtsym.config` (to be moved there by the lead).

    Every field is validated by :func:`validate`.
    """

    eps: float = 1e-4
    """Regularisation length of ``sig(z)^(2 q_c - 1)`` where it is differentiated [m]; 0 = exact law."""
    reg_scope: str = "alpha"
    """``"alpha"``: regularise only inside ``alpha`` (the differentiated power);
    ``"all"``: also the ``2 q_c - 1`` powers of ``u`` (s3_14)/(s3_32) and of the NN law (s3_22)."""
    iblf_bound: object = "min"
    """IBLF constant bound: ``"min"`` = ``min_t |k_c_i(t)| = |offset_i| - amp_i``, or a tuple per axis [m]."""
    nn_law: str = "auto"
    """``"auto"``: (s3_22) fixed-time law for fxt-nn, traditional ``S z2 - k4 W`` for iblf-nn/tviblf-nn;
    or force ``"fixed_time"`` / ``"sigma"`` for every NN controller."""
    orientation: OrientationRef = field(default_factory=OrientationRef)
    """Orientation reference ``phi_d(t)`` of the pose task (3-link arms only)."""
    blf_order: int = 8
    """Taylor terms of the TVIBLF core's near-zero branch (see :func:`fxtsym.blf.tviblf_sx`)."""
    blf_tau: float = 0.01
    """Taylor-branch radius of the TVIBLF core (fraction of ``k_c - |x_r|``). With ``blf_order = 8``
    V, rho, omega and their first partials agree with the core's default (order 16, tau 0.05) to
    ~1e-12 relative (measured in tests) at half the operation count."""


def effective_theta(scenario: Scenario) -> tuple:
    """``(theta1, theta2)`` per axis under ``readings.theta``.

    ``Gains`` stores the ``"pairs_per_axis"`` view ``theta1 = (10, 20)``,
    ``theta2 = (0.01, 0.01)`` (axis ``i`` takes Table I's ``i``-th printed pair);
    ``"per_axis"`` reads the printed ``theta_1 = [10, 0.01]``, ``theta_2 = [20, 0.01]``
    as per-axis vectors, i.e. the transpose of the stored 2 x 2 table.
    """
    g = scenario.gains
    if scenario.readings.theta == "per_axis":
        if g.n != 2:
            raise ConfigError(["readings.theta='per_axis' is a reading of Table I's 2 x 2 pairs (n = 2 only)"])
        return (g.theta1[0], g.theta2[0]), (g.theta1[1], g.theta2[1])
    return g.theta1, g.theta2


def bound_sx(t, scenario: Scenario):
    """``(k_c, dk_c, ddk_c)`` of (kc) under ``readings.kc_sign`` (SX columns; derivatives analytic by AD).

    ``"abs"``: ``|offset_i + amp_i cos(freq_i t + phase_i)|`` written as
    ``sign(offset_i) (...)`` (smooth; :func:`validate` ensures no sign change);
    ``"literal"``: as printed (``k_c2 < 0``).
    """
    c = scenario.constraints
    raw = ca.vertcat(*[o + a * ca.cos(w * t + p) for o, a, w, p in zip(c.offset, c.amp, c.freq, c.phase)])
    if scenario.readings.kc_sign == "abs":
        raw = ca.vertcat(*[(1.0 if o >= 0 else -1.0) * raw[i] for i, o in enumerate(c.offset)])
    dk = ca.jacobian(raw, t)
    return raw, dk, ca.jacobian(dk, t)


def design_bound(scenario: Scenario, options: ControllerOptions | None = None) -> tuple:
    """IBLF's constant bound per axis (``options.iblf_bound``)."""
    options = options or ControllerOptions()
    c = scenario.constraints
    if options.iblf_bound == "min":
        s = [1.0 if (o >= 0 or scenario.readings.kc_sign == "abs") else -1.0 for o in c.offset]
        return tuple(si * (abs(o) - abs(a)) for si, o, a in zip(s, c.offset, c.amp))
    return tuple(float(v) for v in options.iblf_bound)


def validate(name: str, scenario: Scenario, options: ControllerOptions | None = None) -> list:
    """Every structural problem of (controller, scenario, options), as messages naming the parameter."""
    options = options or ControllerOptions()
    out = []
    if name not in CONTROLLERS:
        out.append(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    r = scenario.readings
    for key, allowed in READINGS.items():
        v = getattr(r, key)
        if v not in allowed:
            out.append(f"readings.{key} must be one of {list(allowed)}, got {v!r}")
    n = len(scenario.masses)
    if n not in (2, 3):
        out.append(f"masses has {n} links; supported: 2 (position task) or 3 (pose task x, y, phi)")
    if len(scenario.lengths) != n:
        out.append(f"lengths has {len(scenario.lengths)} entries, masses has {n}")
    g = scenario.gains
    out += g.problems()
    for sec, fields_ in (("gains", ("theta1", "theta2", "kappa1", "k1", "k2", "k3")),
                         ("admittance", ("km", "kb", "kk", "a")),
                         ("constraints", ("offset", "amp", "freq", "phase"))):
        obj = getattr(scenario, sec)
        for f in fields_:
            if len(getattr(obj, f)) != n:
                out.append(f"{sec}.{f} has {len(getattr(obj, f))} entries, the task space has {n} axes")
    s = scenario.sim
    for f in ("q0", "dq0"):
        if len(getattr(s, f)) != n:
            out.append(f"sim.{f} has {len(getattr(s, f))} entries, the arm has {n} joints")
    c = scenario.constraints
    if r.kc_sign == "abs" and len(c.offset) == len(c.amp):
        for i, (o, a) in enumerate(zip(c.offset, c.amp)):
            if not abs(o) > abs(a):
                out.append(f"constraints: |offset[{i}]| = {abs(o)} must be > |amp[{i}]| = {abs(a)} "
                           f"so that |k_c{i + 1}(t)| > 0 for all t")
    if not (math.isfinite(options.eps) and options.eps >= 0):
        out.append(f"options.eps must be >= 0 (0 = unregularised), got {options.eps}")
    if options.reg_scope not in ("alpha", "all"):
        out.append(f"options.reg_scope must be 'alpha' or 'all', got {options.reg_scope!r}")
    if options.nn_law not in ("auto",) + LAWS:
        out.append(f"options.nn_law must be one of {['auto', *LAWS]}, got {options.nn_law!r}")
    if not (isinstance(options.blf_order, int) and options.blf_order >= 2):
        out.append(f"options.blf_order must be an integer >= 2, got {options.blf_order!r}")
    if not (0 < options.blf_tau <= 0.5):
        out.append(f"options.blf_tau must be in (0, 0.5], got {options.blf_tau}")
    if options.iblf_bound != "min":
        try:
            kb = tuple(float(v) for v in options.iblf_bound)
        except (TypeError, ValueError):
            out.append(f"options.iblf_bound must be 'min' or a tuple of {n} bounds, got {options.iblf_bound!r}")
        else:
            if len(kb) != n or any(not v > 0 for v in kb):
                out.append(f"options.iblf_bound must have {n} positive entries, got {list(kb)}")
    return out


@dataclass(frozen=True)
class Controller:
    """A built controller. :attr:`step` is the ``casadi.Function`` (see the module docstring).

    Attributes
    ----------
    name : str
        One of :data:`CONTROLLERS`.
    n : int
        Joints = task axes.
    l : int
        RBF nodes per axis (0 for model-based controllers).
    n_W : int
        Size of the ``W`` input (``n l``; 0 for model-based).
    n_xa : int
        Size of the admittance state ``xa`` (``2 n``).
    nn_law : str or None
        ``"fixed_time"`` (s3_22), ``"sigma"`` or ``None``.
    design : casadi.Function
        ``design(eta1, eta2, x_r, dx_r, ddx_r, k_c, dk_c, ddk_c) -> alpha, dalpha, gain, V1``
        (per axis), the stabilising function (s3_9) and its AD derivative.
    """

    name: str
    scenario: Scenario
    options: ControllerOptions
    task: TaskModel
    step: ca.Function
    design: ca.Function
    plant: ca.Function
    human_force: ca.Function
    bound: ca.Function
    n: int
    l: int
    n_W: int
    n_xa: int
    fixed_time: bool
    time_varying: bool
    nn: bool
    nn_law: str | None
    theta: tuple
    k_c_design: tuple | None

    def initial_admittance(self) -> np.ndarray:
        """``xa(0) = [x_d(0); dx_d(0)]``."""
        t = ca.SX.sym("t")
        xd, dxd, _ = desired_sx(t, self.scenario.trajectory, self.n, self.options.orientation)
        return np.asarray(ca.Function("xa0", [t], [ca.vertcat(xd, dxd)])(0.0)).ravel()

    def initial_state(self) -> np.ndarray:
        """Closed-loop state ``X(0) = [q0, dq0, x_r(0), dx_r(0), W(0) = 0]``."""
        s = self.scenario.sim
        return np.concatenate([s.q0, s.dq0, self.initial_admittance(), np.zeros(self.n_W)])


def build_controller(name: str, scenario: Scenario, options: ControllerOptions | None = None) -> Controller:
    """Build controller ``name`` (one of :data:`CONTROLLERS`) for ``scenario``.

    Raises
    ------
    ConfigError
        Listing every structural problem (unknown name/reading, dimension
        mismatch, a gain breaking the paper's conditions, bad option).
    """
    options = options or ControllerOptions()
    problems = validate(name, scenario, options)
    if problems:
        raise ConfigError(problems)
    base = name.removesuffix("-nn")
    nn = name.endswith("-nn")
    fixed_time = base == "fxt"
    time_varying = base != "iblf"
    g, rd = scenario.gains, scenario.readings
    task = task_model(scenario)
    n = task.n
    theta1, theta2 = effective_theta(scenario)
    eps_alpha = float(options.eps)
    eps_rest = eps_alpha if options.reg_scope == "all" else 0.0
    design = design_function(n, tuple(theta1), tuple(theta2), tuple(g.kappa1), g.p_c, g.q_c,
                              rd.alpha_exponent, rd.omega, eps_alpha, fixed_time, options.blf_order,
                              options.blf_tau)

    t = ca.SX.sym("t")
    q, dq = task.q, task.dq
    fe = ca.SX.sym("fe", n)
    xa = ca.SX.sym("xa", 2 * n)
    l = scenario.nn.nodes if nn else 0
    W = ca.SX.sym("W", n * l)

    x, dx = task.x, task.J @ dq
    x_d, dx_d, ddx_d = desired_sx(t, scenario.trajectory, n, options.orientation)
    dxa, ddxr = admittance_accel(xa, fe, x_d, dx_d, ddx_d, scenario.admittance)
    xr, dxr = xa[:n], xa[n:]
    kb, dkb, ddkb = bound_sx(t, scenario)
    if time_varying:
        k, dk, ddk, k_design = kb, dkb, ddkb, None
    else:
        k_design = design_bound(scenario, options)
        k, dk, ddk = ca.DM(list(k_design)), ca.DM.zeros(n), ca.DM.zeros(n)
    alpha, dalpha, gain, V1i = design(x, dx, xr, dxr, ddxr, k, dk, ddk)
    z1 = x - xr
    z2 = dx - alpha

    fb = -fe - gain * z1 - ca.DM(list(g.k1)) * z2
    if fixed_time:
        fb = (fb - 2.0 ** (-g.p_c) * ca.DM(list(g.k2)) * signed_power(z2, 2 * g.p_c - 1)
              - 2.0 ** (-g.q_c) * ca.DM(list(g.k3)) * signed_power(z2, 2 * g.q_c - 1, eps_rest))
    nn_law = None
    if nn:
        Z = ca.vertcat(q, dq, alpha, dalpha)
        S = rbf_features(Z, scenario.nn.centers, scenario.nn.width)
        u = -nn_output(W, S, n) + fb
        nn_law = options.nn_law if options.nn_law != "auto" else ("fixed_time" if fixed_time else "sigma")
        dW = adaptive_law(W, S, z2, law=nn_law, k4=g.k4, k5=g.k5, p_c=g.p_c, q_c=g.q_c, eps=eps_rest)
    else:
        u = task.Gx + task.Mx @ dalpha + task.Cx @ alpha + fb
        if rd.model_based_known == "all":
            u = u + task.Fx
        dW = ca.SX.zeros(0, 1)
    tau = task.J.T @ u
    V2 = 0.5 * ca.dot(z2, task.Mx @ z2)
    V3 = 0.5 * ca.sumsqr(W) if nn else ca.SX(0)
    outs = dict(tau=tau, u=u, dxa=dxa, dW=dW, z1=z1, z2=z2, alpha=alpha, dalpha=dalpha, x=x, dx=dx,
                x_r=xr, dx_r=dxr, ddx_r=ddxr, x_d=x_d, k_c=k * ca.SX.ones(n), dk_c=dk * ca.SX.ones(n),
                bound=kb, V1=ca.sum1(V1i), V2=V2, V3=V3)
    step = ca.Function(f"ctrl_{name.replace('-', '_')}", [t, q, dq, fe, xa, W], ca.cse([outs[o] for o in STEP_OUTPUTS]),
                       list(STEP_INPUTS), list(STEP_OUTPUTS))
    bt = ca.SX.sym("t")
    kbt, dkbt, ddkbt = bound_sx(bt, scenario)
    bound = ca.Function("bound", [bt], [kbt, dkbt, ddkbt], ["t"], ["k_c", "dk_c", "ddk_c"])
    hf = ca.Function("human_force", [bt], [human_force_sx(bt, scenario.admittance)], ["t"], ["fe"])
    return Controller(name, scenario, options, task, step, design, task.forward_dynamics(), hf, bound,
                      n, l, n * l, 2 * n, fixed_time, time_varying, nn, nn_law, (tuple(theta1), tuple(theta2)),
                      k_design)
