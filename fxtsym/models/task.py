"""Task space of an ``n``-link planar arm: the plant (eq1), the task map and its (eq4) coefficients.

What is controlled
------------------
``kind="position"`` (n = 2): ``x = fk(q)``, the tip position (m = 2 axes, the paper's case).
``kind="joint"`` (a URDF plant, :mod:`fxtsym.models.urdf`): ``x = q``, ``J = I``; (eq4) is (eq1).
``kind="pose"`` (n >= 3): ``x = [fk(q); q1 + ... + qn]``, tip position and end-effector angle
``phi`` (m = 3 axes). With reading ``x0="origin_at_q0"`` the position is measured from ``fk(q0)``
(:func:`task_origin`). For n = 2 and n = 3 the task Jacobian ``J`` is square and (eq4) is the
paper's ``M_x = J^-T M J^-1`` etc. (:func:`fxtsym.models.plant.cartesian_coefficients`); the control
torque is ``tau = J^T u``.

Redundancy resolution (n > 3, ``[plant] redundancy = "pinv_damping"``)
----------------------------------------------------------------------
With more joints than task axes (m = 3 < n) ``J`` has no inverse. The Cartesian law ``u`` of
(s3_14) is kept, and the joint space is split with the *dynamically consistent* inverse
(Khatib's): ``M_x = (J M^-1 J^T)^-1`` and ``J^# = M^-1 J^T M_x`` (n x m), which satisfies
``J J^# = I`` and, for a square ``J``, is ``J^-1`` (so n <= 3 is the same law). The torque is

    tau = J^T u + N^T tau_0,    N^T = I - J^T J^#T,    tau_0 = -k_null dq.

``N^T`` maps any joint torque into the torques that produce *no task acceleration*:
``J M^-1 N^T = 0`` exactly (because ``J M^-1 J^T J^#T = J M^-1``). The task thus obeys

    M_x ddx + C_x dx + G_x + F_x = u + f_e                                              (eq4)

whatever ``tau_0`` is: the barrier-Lyapunov design, which only sees (eq4), is untouched. The
``n - 3`` remaining directions (the *self-motion*: joint motion with ``dx = 0``, the elbows
folding while the tip and its angle hold) are invisible to the task law; undamped they would
keep swinging (gravity's null-space part and the coupling of the task motion excite them,
nothing removes their energy). ``tau_0 = -k_null dq`` is a joint damping: when the task is at
rest (``dq`` is pure self-motion), its power is ``dq^T N^T tau_0 = -k_null |dq|^2 <= 0``, so it
drains the self-motion energy and the self-motion stays bounded and settles (to a rest of
gravity on the self-motion manifold) instead of drifting.

The coefficients of (eq4), derived from (eq1) with ``ddx = J ddq + Jdot dq``, are

    M_x = (J M^-1 J^T)^-1,   G_x = J^#T G + mu_N,   F_x = J^#T F,
    C_x dx + mu_N = Cb dq    with   Cb = J^#T C - M_x Jdot   (m x n).

``C_x`` is kept an ``m x m`` matrix acting on ``dx`` (the controllers use ``C_x alpha``):
``C_x = Cb J^# = J^#T (C - M J^# Jdot) J^#`` (``J^#T M J^# = M_x``). It reduces to (eq4)'s
``J^-T (C - M J^-1 Jdot) J^-1`` for a square ``J`` and it keeps Property 2 in task space:
``dM_x/dt - 2 C_x`` is skew symmetric (with ``J^#T M = M_x J`` and ``J dJ^#/dt = -Jdot J^#``,
``dM_x/dt - 2 C_x = J^#T (dM/dt - 2C) J^# + M_x Jdot J^# - (M_x Jdot J^#)^T``), which the
Lyapunov step ``V2 = z2^T M_x z2 / 2`` (s3_12) relies on. What ``C_x dx`` misses is the force
the self-motion velocity ``dq_N = (I - J^# J) dq`` exerts on the task, ``mu_N = Cb dq_N``: a
known function of ``q, dq`` (zero for n <= 3 and whenever ``dq_N = 0``), so it is lumped into
``G_x`` (compensated by the model-based laws like gravity) rather than into the unknown ``F_x``.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from fxtsym.config import ConfigError, Scenario
from fxtsym.models.plant import PlanarArm, cartesian_coefficients, export_plant_model

__all__ = ["TaskModel", "task_model", "task_origin", "dynamically_consistent_coefficients",
           "null_space_torque", "coordinates", "true_arm"]


@dataclass(frozen=True)
class TaskModel:
    """Plant (eq1) and task map of an ``n``-link planar arm as SX in ``q``, ``dq``.

    Build it with :func:`task_model`. See the module docstring for the task of each ``n`` and
    the redundancy resolution of ``n > 3``.

    Attributes
    ----------
    arm : fxtsym.models.plant.PlanarArm or fxtsym.models.urdf.UrdfArm
    kind : str
        ``"position"`` (n = 2), ``"pose"`` (n >= 3) or ``"joint"`` (a URDF plant).
    q, dq : casadi.SX
        Joint angles and rates (n x 1 symbols).
    M, C, G, F : casadi.SX
        (eq1) in joint space.
    x, J, Jdot : casadi.SX
        Task coordinates (m), task Jacobian (m x n) and its time derivative (CasADi AD).
    Mx, Cx, Gx, Fx : casadi.SX
        (eq4): ``M_x ddx + C_x dx + G_x + F_x = u + f_e`` (m x m, m x m, m, m).
    Jsharp : casadi.SX
        ``J^#`` (n x m): ``J^-1`` for n <= 3, the dynamically consistent inverse for n > 3.
    tau_null : casadi.SX
        Null-space torque ``(I - J^T J^#T)(-k_null dq)`` (n); zero for n <= 3.
    redundancy : str or None
        ``"pinv_damping"`` for n > 3, ``None`` otherwise.
    k_null : float
        Null-space joint damping [N m s/rad] (0 for n <= 3, where there is no null space).
    bias : casadi.SX or None
        ``C dq + G`` evaluated directly (a URDF plant's RNEA), which the simulated plant uses instead of
        ``C @ dq + G``; ``None``: from the matrices.
    coriolis_rnea : casadi.Function or None
        ``h(q, w) = C(q, w) w`` (a URDF plant's RNEA), for :meth:`coriolis`; ``None``: ``C_x`` itself.
    """

    arm: PlanarArm  # or a fxtsym.models.urdf.UrdfArm (kind "joint")
    kind: str
    q: ca.SX
    dq: ca.SX
    M: ca.SX
    C: ca.SX
    G: ca.SX
    F: ca.SX
    x: ca.SX
    J: ca.SX
    Jdot: ca.SX
    Mx: ca.SX
    Cx: ca.SX
    Gx: ca.SX
    Fx: ca.SX
    Jsharp: ca.SX | None = None
    tau_null: ca.SX | None = None
    redundancy: str | None = None
    k_null: float = 0.0
    bias: ca.SX | None = None
    coriolis_rnea: ca.Function | None = None

    @property
    def n(self) -> int:
        """Joints of the arm."""
        return self.arm.n

    @property
    def m(self) -> int:
        """Task axes (2 for position, 3 for pose)."""
        return self.x.shape[0]

    def coriolis(self, v) -> ca.SX:
        """``C_x(q, dq) v``: the matrix product, or, for a URDF joint task, two RNEA passes.

        ``h(q, w) = C(q, w) w`` is quadratic in ``w`` with the symmetric Christoffel symbols, so
        ``C(q, dq) v = (h(q, dq + v) - h(q, dq - v)) / 4`` exactly, without forming the ``n x n`` matrix.

        Parameters
        ----------
        v : casadi.SX
            A task-space vector (m).

        Returns
        -------
        casadi.SX
        """
        if self.coriolis_rnea is None:
            return self.Cx @ v
        h = self.coriolis_rnea
        return 0.25 * (h(self.q, self.dq + v) - h(self.q, self.dq - v))

    def torque(self, u) -> ca.SX:
        """Joint torque realising the Cartesian force ``u``.

        Parameters
        ----------
        u : casadi.SX or casadi.DM or array_like
            Cartesian control force (m).

        Returns
        -------
        casadi.SX
            ``tau`` (n): exactly ``J^T u`` for n <= 3; ``J^T u + (I - J^T J^#T)(-k_null dq)`` for
            n > 3 (the null-space term gives no task acceleration).
        """
        tau = self.J.T @ u
        if self.redundancy is not None:
            tau = tau + self.tau_null
        return tau

    def torque_function(self) -> ca.Function:
        """:meth:`torque` as a function.

        Returns
        -------
        casadi.Function
            ``torque(q, dq, u) -> tau``.
        """
        u = ca.SX.sym("u", self.m)
        return ca.Function("torque", [self.q, self.dq, u], [self.torque(u)], ["q", "dq", "u"], ["tau"])

    def forward_dynamics(self) -> ca.Function:
        """(eq1) solved for the joint accelerations, with ``tau_e = J^T f_e``.

        Returns
        -------
        casadi.Function
            ``plant(q, dq, tau, fe) -> ddq`` with ``tau`` of size n and ``fe`` of size m.
        """
        tau, fe = ca.SX.sym("tau", self.n), ca.SX.sym("fe", self.m)
        if self.bias is None:  # the planar arm's expression, operation for operation (its runs are bit-stable)
            rhs = tau + self.J.T @ fe - self.C @ self.dq - self.G - self.F
        else:
            rhs = tau + self.J.T @ fe - self.bias - self.F
        ddq = ca.solve(self.M, rhs)
        return ca.Function("plant", [self.q, self.dq, tau, fe], [ddq], ["q", "dq", "tau", "fe"], ["ddq"])

    def function(self) -> ca.Function:
        """The task quantities as one function.

        Returns
        -------
        casadi.Function
            ``task(q, dq) -> x, dx, J, Jdot, M, C, G, F, Mx, Cx, Gx, Fx``.
        """
        names = ["x", "dx", "J", "Jdot", "M", "C", "G", "F", "Mx", "Cx", "Gx", "Fx"]
        vals = [self.x, self.J @ self.dq, self.J, self.Jdot, self.M, self.C, self.G, self.F,
                self.Mx, self.Cx, self.Gx, self.Fx]
        return ca.Function("task", [self.q, self.dq], vals, ["q", "dq"], names)


def dynamically_consistent_coefficients(M, C, G, F, J, Jdot, dq) -> dict:
    """(eq4) of a redundant arm (full-row-rank ``J``, m < n) under the dynamically consistent inverse.

    See the module docstring for the derivation and the choice of ``C_x``.

    Parameters
    ----------
    M, C : casadi.SX
        Joint inertia and Coriolis matrices (n x n).
    G, F : casadi.SX
        Gravity and disturbance torques (n).
    J, Jdot : casadi.SX
        Task Jacobian (m x n) and its time derivative.
    dq : casadi.SX
        Joint rates (n), for the self-motion coupling ``mu_N``.

    Returns
    -------
    dict
        ``Mx = (J M^-1 J^T)^-1``, ``Cx = (J^#T C - Mx Jdot) J^#``, ``Gx = J^#T G + mu_N``,
        ``Fx = J^#T F``, ``Jsharp = M^-1 J^T Mx`` and ``mu_N = (J^#T C - Mx Jdot)(I - J^# J) dq``.
    """
    MiJT = ca.solve(M, J.T)
    Mx = ca.inv(J @ MiJT)
    # the solve and the inverse round asymmetrically; M_x is symmetric in exact arithmetic
    Mx = 0.5 * (Mx + Mx.T)
    Js = MiJT @ Mx
    Cb = Js.T @ C - Mx @ Jdot
    mu = Cb @ (dq - Js @ (J @ dq))
    return {"Mx": Mx, "Cx": Cb @ Js, "Gx": Js.T @ G + mu, "Fx": Js.T @ F, "Jsharp": Js, "mu_N": mu}


def null_space_torque(J, Jsharp, tau0) -> ca.SX:
    """Project a joint torque into the task's null space.

    Parameters
    ----------
    J : casadi.SX
        Task Jacobian (m x n).
    Jsharp : casadi.SX
        Dynamically consistent inverse ``M^-1 J^T M_x`` (n x m).
    tau0 : casadi.SX
        Joint torque (n).

    Returns
    -------
    casadi.SX
        ``(I - J^T J^#T) tau0``, which gives ``J M^-1 (.) = 0``: no task acceleration.
    """
    return tau0 - J.T @ (Jsharp.T @ tau0)


def _plant_problems(plant) -> list:
    out = list(plant.problems())
    if plant.urdf:
        return out
    if plant.n < 2 and not any(p.startswith("[plant] masses") for p in out):
        out.append(f"[plant] masses has {plant.n} links; a task space needs n >= 2")
    if plant.n > 3 and plant.redundancy != "pinv_damping":
        out.append(f"[plant] redundancy {plant.redundancy!r} is not implemented; use 'pinv_damping'")
    return out


def coordinates(task: TaskModel, q, origin) -> ca.SX:
    """The task coordinates ``x(q)`` of ``task`` with the origin as an argument (the runtime law, the loop).

    Parameters
    ----------
    task : TaskModel
    q : casadi.SX
        Joint positions (n).
    origin : casadi.SX
        Task origin (2) in the base frame; unused by the joint task.

    Returns
    -------
    casadi.SX
        ``fk(q) - origin`` (position), with ``phi = q_1 + ... + q_n`` (pose); ``q`` (joint).
    """
    if task.kind == "joint":
        return q
    pm = export_plant_model(task.arm)
    pos = ca.substitute(pm.fk, pm.q, q) - origin
    return pos if task.kind == "position" else ca.vertcat(pos, ca.sum1(q))


def true_arm(task: TaskModel) -> ca.Function:
    """The simulated arm with scaled parameters: :func:`fxtsym.models.plant.true_arm_function` or its URDF twin.

    Parameters
    ----------
    task : TaskModel

    Returns
    -------
    casadi.Function
        ``true_arm(q, dq, tau, fe, mass_scale, length_scale) -> ddq, pos``.
    """
    if task.kind == "joint":
        from fxtsym.models.urdf import urdf_true_arm_function

        return urdf_true_arm_function(task.arm)
    from fxtsym.models.plant import true_arm_function

    return true_arm_function(task.arm, task.kind)


def _joint_task(scenario: Scenario) -> TaskModel:
    """A URDF plant's joint-space task: ``x = q``, ``J = I`` and (eq4) is (eq1) itself."""
    from fxtsym.models.urdf import UrdfArm, export_urdf_model, missing_extra

    why = missing_extra()
    if why:
        raise ConfigError([f"[plant] urdf = {scenario.plant.urdf!r}: {why}"])
    pm = export_urdf_model(UrdfArm.from_plant(scenario.plant))
    n = pm.arm.n
    eye = ca.SX.eye(n)
    return TaskModel(pm.arm, "joint", pm.q, pm.dq, pm.M, pm.C, pm.G, pm.F, pm.q, eye, ca.SX.zeros(n, n),
                     pm.M, pm.C, pm.G, pm.F, Jsharp=eye, tau_null=ca.SX.zeros(n, 1), bias=pm.bias,
                     coriolis_rnea=pm.coriolis_rnea)


def task_model(scenario: Scenario, *, angle_addition: bool | None = None) -> TaskModel:
    """Build the :class:`TaskModel` of the scenario's arm.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        ``[plant]`` (masses, lengths, gravity, disturbance, redundancy, k_null), and ``sim.q0``
        with ``readings.x0`` for the task origin.
    angle_addition : bool, optional
        See :func:`fxtsym.models.plant.export_plant_model` (``False`` for interval arithmetic).

    Returns
    -------
    TaskModel
        Position task for n = 2, pose task for n = 3 (square, (eq4)), pose task with the
        ``"pinv_damping"`` redundancy resolution for n > 3.

    Raises
    ------
    ConfigError
        Before any symbolic work, if ``[plant]`` is invalid (e.g. ``[plant] masses`` with fewer
        than 2 links).
    """
    plant = scenario.plant
    problems = _plant_problems(plant)
    if problems:
        raise ConfigError(problems)
    if plant.urdf:
        return _joint_task(scenario)
    n = plant.n
    arm = PlanarArm.from_plant(plant)
    pm = export_plant_model(arm, angle_addition=angle_addition)
    q, dq = pm.q, pm.dq
    pos = pm.fk - ca.DM(list(task_origin(scenario)))
    if n == 2:
        x, kind = pos, "position"
    else:
        x, kind = ca.vertcat(pos, ca.sum1(q)), "pose"
    J = ca.jacobian(x, q)
    Jdot = ca.jtimes(J, q, dq)
    if n <= 3:
        c = cartesian_coefficients(pm.M, pm.C, pm.G, pm.F, J, Jdot)
        return TaskModel(arm, kind, q, dq, pm.M, pm.C, pm.G, pm.F, x, J, Jdot, c["Mx"], c["Cx"], c["Gx"], c["Fx"],
                         Jsharp=ca.inv(J), tau_null=ca.SX.zeros(n, 1))
    c = dynamically_consistent_coefficients(pm.M, pm.C, pm.G, pm.F, J, Jdot, dq)
    k_null = float(plant.k_null)
    tau_null = null_space_torque(J, c["Jsharp"], -k_null * dq)
    return TaskModel(arm, kind, q, dq, pm.M, pm.C, pm.G, pm.F, x, J, Jdot, c["Mx"], c["Cx"], c["Gx"], c["Fx"],
                     Jsharp=c["Jsharp"], tau_null=tau_null, redundancy=plant.redundancy, k_null=k_null)


def task_origin(scenario: Scenario) -> tuple:
    """Origin of the task position in the base frame under ``readings.x0``.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The arm (lengths), ``sim.q0`` and the reading ``x0``.

    Returns
    -------
    tuple of float
        ``fk(q0)`` for ``x0="origin_at_q0"`` (Table I's ``x(0) = [0, 0]`` and ``q(0)`` both hold),
        the base ``(0, 0)`` otherwise.
    """
    if scenario.readings.x0 != "origin_at_q0" or scenario.plant.urdf:  # a joint task has no origin
        return (0.0, 0.0)
    # the plant's own fk Function at q0 (not a float twin of it), so that x(0) = fk(q0) - origin is
    # exactly 0, not an ulp, whatever form fk takes: the unregularised law's sig(z1)^(2 q_c - 1) is
    # singular exactly there (reports/reproduction.md)
    pm = export_plant_model(PlanarArm.from_plant(scenario.plant))
    fk = ca.Function("fk", [pm.q], [pm.fk])
    return tuple(float(v) for v in np.asarray(fk(np.asarray(scenario.sim.q0, dtype=float))).ravel())
