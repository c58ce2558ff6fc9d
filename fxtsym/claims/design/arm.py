"""Design claims on the scenario's arm: its task model (eq4) and Properties 1-2, on sampled configurations.

The subject is :func:`fxtsym.models.task.task_model` of the scenario (position task for n = 2, pose task
for n = 3, the dynamically consistent redundancy resolution for n > 3). Configurations are drawn
uniformly in ``[-pi, pi]^n`` with rates in ``[-2, 2]^n``; those with ``cond(J) > 1e4`` (near a
kinematic singularity, where M_x blows up) are dropped and counted. Time derivatives are CasADi AD.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from fxtsym.claims.design._common import Subject, design_claim, resolve
from fxtsym.verify import Context, Result

__all__ = ["TASK", "task_of", "check_mx_spd", "check_property2", "check_eq4"]

#: relative tolerance of the matrix identities
RTOL = 1e-9
#: configurations at most
MAX_POINTS = 2000
#: configurations with a worse condition number of J are dropped
MAX_COND = 1e4
_SECTION = "design: arm"


@lru_cache(maxsize=4)
def task_of(scenario):
    """The scenario's task model (cached: the three arm claims share it).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``[plant]``, ``[sim] q0`` and ``[readings] x0``.

    Returns
    -------
    fxtsym.models.task.TaskModel
    """
    from fxtsym.models.task import task_model

    return task_model(scenario)


#: the scenario's task model
TASK = Subject("the scenario's task model", task_of)


def _resolve_task(subject, ctx: Context):
    """``(task model, None)``, or ``(None, unchecked Result)`` when the task model refuses the arm."""
    try:
        return resolve(subject, ctx), None
    except (ValueError, NotImplementedError) as exc:  # ConfigError is a ValueError
        return None, Result("unchecked", "task_model refused the arm",
                            note=f"{type(exc).__name__}: {exc}".replace("\n", " "))


def _evaluate(tm, ctx: Context) -> tuple:
    """Sampled configurations and, per configuration, the arrays the three claims need."""
    n, m = tm.n, tm.m
    q, dq = tm.q, tm.dq
    u, fe = ca.SX.sym("u", m), ca.SX.sym("fe", m)
    tau = tm.torque_function()(q, dq, u)
    ddq = tm.forward_dynamics()(q, dq, tau, fe)
    dx = tm.J @ dq
    ddx = tm.J @ ddq + tm.Jdot @ dq
    lhs = tm.Mx @ ddx + tm.Cx @ dx + tm.Gx + tm.Fx
    eq4 = lhs - (u + fe)
    eq4_scale = ca.fabs(tm.Mx @ ddx) + ca.fabs(tm.Cx @ dx) + ca.fabs(tm.Gx) + ca.fabs(tm.Fx) + ca.fabs(u) + ca.fabs(fe)
    Mxd = ca.jtimes(tm.Mx, q, dq)
    Md = ca.jtimes(tm.M, q, dq)
    outs = {"J": tm.J, "Mx": tm.Mx, "Mxd": Mxd, "Cx": tm.Cx, "Md": Md, "C": tm.C, "eq4": eq4,
            "eq4_scale": eq4_scale}
    f = ca.Function("arm", [q, dq, u, fe], list(outs.values()))
    N = min(ctx.samples, MAX_POINTS)
    rng = ctx.rng
    smp = {"q": rng.uniform(-np.pi, np.pi, (n, N)), "dq": rng.uniform(-2, 2, (n, N)),
           "u": rng.uniform(-10, 10, (m, N)), "fe": rng.uniform(-5, 5, (m, N))}
    res = f.map(N)(smp["q"], smp["dq"], smp["u"], smp["fe"])
    vals = {}
    for (name, expr), r in zip(outs.items(), res):
        rows, cols = expr.shape
        vals[name] = np.asarray(r).reshape(rows, N, cols).transpose(1, 0, 2)
    cond = np.linalg.cond(vals["J"])
    keep = np.isfinite(cond) & (cond <= MAX_COND)
    vals = {k: v[keep] for k, v in vals.items()}
    points = {f"{k}{i + 1}": smp[k][i, keep] for k in ("q", "dq") for i in range(n)}
    return vals, points, int((~keep).sum())


def _rel(res: np.ndarray, scale: np.ndarray) -> np.ndarray:
    r = np.abs(res).reshape(res.shape[0], -1).max(axis=1)
    s = np.abs(scale).reshape(scale.shape[0], -1).max(axis=1)
    with np.errstate(all="ignore"):
        out = np.where(r == 0, 0.0, r / np.where(s > 0, s, np.inf))
    return np.where(np.isfinite(out), out, np.inf)


def _residual_result(rel: np.ndarray, points: dict, method: str, note: str, fail_note: str) -> Result:
    if rel.size == 0:
        return Result("unchecked", method, note="every sampled configuration was near-singular")
    i = int(np.argmax(rel))
    if rel[i] <= RTOL:
        return Result("pass", method, None, float(rel[i]), note=note)
    return Result("fail", method, None, float(rel[i]), {k: float(v[i]) for k, v in points.items()},
                  note=fail_note)


def _method(tm, kept: int, dropped: int, what: str) -> str:
    return (f"{what}; {kept} configurations of the {tm.n}-link arm ({tm.kind} task, m = {tm.m}), "
            f"{dropped} with cond(J) > {MAX_COND:g} dropped")


@design_claim("design.arm.Mx_spd", section=_SECTION, printed=TASK,
              summary="M_x symmetric positive definite on sampled configurations (Property 1)",
              latex=r"M_x=\left(J M^{-1} J^T\right)^{-1}=M_x^T\succ0")
def check_mx_spd(subject, ctx: Context) -> Result:
    """Property 1 for the scenario's arm: ``M_x`` symmetric (relative residual) and positive definite.

    Parameters
    ----------
    subject : Subject or fxtsym.models.task.TaskModel
        The scenario's task model, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    tm, refused = _resolve_task(subject, ctx)
    if refused:
        return refused
    vals, points, dropped = _evaluate(tm, ctx)
    Mx = vals["Mx"]
    method = _method(tm, Mx.shape[0], dropped, "eigvalsh of M_x")
    if Mx.shape[0] == 0:
        return Result("unchecked", method, note="every sampled configuration was near-singular")
    asym = _rel(Mx - np.swapaxes(Mx, 1, 2), Mx)
    lam = np.linalg.eigvalsh(0.5 * (Mx + np.swapaxes(Mx, 1, 2)))
    rel_min = lam[:, 0] / np.abs(lam).max(axis=1)
    bad = (asym > RTOL) | ~(rel_min > 1e-13)
    info = f"lambda_min(M_x) in [{lam[:, 0].min():.3g}, {lam[:, 0].max():.3g}]"
    if bad.any():
        i = int(np.argmax(np.where(bad, np.maximum(asym, -rel_min), -np.inf)))
        cx = {k: float(v[i]) for k, v in points.items()}
        cx.update(asym=float(asym[i]), lambda_min=float(lam[i, 0]))
        return Result("fail", method, None, float(asym.max()), cx,
                      note=f"not symmetric positive definite on {int(bad.sum())} configurations; {info}")
    return Result("pass", method, None, float(asym.max()), note=info)


@design_claim("design.arm.prop2", section=_SECTION, printed=TASK,
              summary="dM_x/dt - 2 C_x skew symmetric (Property 2)",
              latex=r"\emph{Property 2}: The matrix $\dot{M}_x-2C_x$ is skew symmetric.")
def check_property2(subject, ctx: Context) -> Result:
    """Property 2 for the scenario's arm: ``S = dM_x/dt - 2 C_x`` has ``S + S^T = 0``, ``dM_x/dt`` by AD.

    Claimed for every ``n`` by :mod:`fxtsym.models.task` (for n > 3 with its choice of ``C_x``); the
    joint-space ``dM/dt - 2C`` (the Christoffel ``C``), from which it follows, is reported too.

    Parameters
    ----------
    subject : Subject or fxtsym.models.task.TaskModel
        The scenario's task model, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    tm, refused = _resolve_task(subject, ctx)
    if refused:
        return refused
    vals, points, dropped = _evaluate(tm, ctx)
    S = vals["Mxd"] - 2 * vals["Cx"]
    rel = _rel(S + np.swapaxes(S, 1, 2), np.abs(vals["Mxd"]) + 2 * np.abs(vals["Cx"]))
    Sj = vals["Md"] - 2 * vals["C"]
    rel_j = _rel(Sj + np.swapaxes(Sj, 1, 2), np.abs(vals["Md"]) + 2 * np.abs(vals["C"]))
    joint = f"joint space dM/dt - 2C: max rel residual {rel_j.max():.2g}" if rel_j.size else ""
    extra = "" if tm.n <= 3 else f"; n = {tm.n} > 3: C_x = (J^#T C - M_x Jdot) J^# of fxtsym.models.task"
    return _residual_result(rel, points, _method(tm, rel.size, dropped, "(S + S^T) with S = dM_x/dt - 2C_x"),
                            joint + extra, "dM_x/dt - 2C_x is not skew symmetric; " + joint + extra)


@design_claim("design.arm.eq4", section=_SECTION, printed=TASK,
              summary="(eq4) consistent with the joint-space model (eq1) under tau = J^T u",
              latex=r"M_x\ddot{x}+C_x\dot{x}+G_x+F_x=u+f_e")
def check_eq4(subject, ctx: Context) -> Result:
    """(eq4) along the joint-space dynamics: ``ddq`` of (eq1) under the law's torque, then ``ddx = J ddq + Jdot dq``.

    With random ``u`` and ``f_e``, ``tau`` = the task model's torque (``J^T u``, plus the null-space
    damping for n > 3) and ``tau_e = J^T f_e``; (eq4) must give back ``u + f_e``.

    Parameters
    ----------
    subject : Subject or fxtsym.models.task.TaskModel
        The scenario's task model, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    tm, refused = _resolve_task(subject, ctx)
    if refused:
        return refused
    vals, points, dropped = _evaluate(tm, ctx)
    rel = _rel(vals["eq4"], vals["eq4_scale"])
    return _residual_result(rel, points, _method(tm, rel.size, dropped, "M_x ddx + C_x dx + G_x + F_x - u - f_e"),
                            "relative to the sum of |terms|", "(eq4) does not match the joint-space dynamics")
