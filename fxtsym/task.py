"""Task space of an ``n``-link planar arm: the plant (eq1) and the task map with its (eq4) coefficients.

``kind="position"`` (n = 2): ``x = fk(q)``; ``kind="pose"`` (n = 3): ``x = [fk(q); q1 + q2 + q3]``,
so that the task has as many axes as the arm has joints and (eq4) is square.
With reading ``x0="origin_at_q0"`` the position is measured from ``fk(q0)`` (:func:`task_origin`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from fxtsym.config import ConfigError, Scenario
from fxtsym.plant import PlanarArm, cartesian_coefficients, export_plant_model

__all__ = ["TaskModel", "task_model", "task_origin"]


@dataclass(frozen=True)
class TaskModel:
    """Plant (eq1) and task map of an ``n``-link planar arm as SX in ``q``, ``dq``.

    ``kind="position"`` (n = 2): ``x = fk(q)``; ``kind="pose"`` (n = 3):
    ``x = [fk(q); q1 + q2 + q3]`` so that ``m = n`` and (eq4) is square.
    With reading ``x0="origin_at_q0"`` the position is measured from ``fk(q0)``.
    ``Mx, Cx, Gx, Fx`` are (eq4).
    """

    arm: PlanarArm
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

    @property
    def n(self) -> int:
        return self.arm.n

    def forward_dynamics(self) -> ca.Function:
        """``plant(q, dq, tau, fe) -> ddq`` of (eq1) with ``tau_e = J^T f_e``."""
        tau, fe = ca.SX.sym("tau", self.n), ca.SX.sym("fe", self.n)
        rhs = tau + self.J.T @ fe - self.C @ self.dq - self.G - self.F
        ddq = ca.solve(self.M, rhs)
        return ca.Function("plant", [self.q, self.dq, tau, fe], [ddq], ["q", "dq", "tau", "fe"], ["ddq"])

    def function(self) -> ca.Function:
        """``task(q, dq) -> x, dx, J, Jdot, M, C, G, F, Mx, Cx, Gx, Fx``."""
        names = ["x", "dx", "J", "Jdot", "M", "C", "G", "F", "Mx", "Cx", "Gx", "Fx"]
        vals = [self.x, self.J @ self.dq, self.J, self.Jdot, self.M, self.C, self.G, self.F,
                self.Mx, self.Cx, self.Gx, self.Fx]
        return ca.Function("task", [self.q, self.dq], vals, ["q", "dq"], names)


def task_model(scenario: Scenario) -> TaskModel:
    """Build the :class:`TaskModel` of the scenario's arm (Section IV's F for 2 links, F = 0 otherwise)."""
    n = len(scenario.masses)
    if n not in (2, 3):
        raise ConfigError([f"masses has {n} links; the task map is defined for 2 (position) or 3 (pose)"])
    arm = PlanarArm(scenario.masses, scenario.lengths, disturbance="paper" if n == 2 else "none")
    pm = export_plant_model(arm)
    q, dq = pm.q, pm.dq
    pos = pm.fk
    pos = pm.fk - ca.DM(list(task_origin(scenario)))
    if n == 2:
        x, kind = pos, "position"
    else:
        x, kind = ca.vertcat(pos, ca.sum1(q)), "pose"
    J = ca.jacobian(x, q)
    Jdot = ca.jtimes(J, q, dq)
    c = cartesian_coefficients(pm.M, pm.C, pm.G, pm.F, J, Jdot)
    return TaskModel(arm, kind, q, dq, pm.M, pm.C, pm.G, pm.F, x, J, Jdot, c["Mx"], c["Cx"], c["Gx"], c["Fx"])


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
    if scenario.readings.x0 != "origin_at_q0":
        return (0.0, 0.0)
    angle, x, y = 0.0, 0.0, 0.0
    for qi, li in zip(scenario.sim.q0, scenario.lengths):
        angle += qi
        x += li * math.cos(angle)
        y += li * math.sin(angle)
    return (x, y)
