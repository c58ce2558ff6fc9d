"""Lyapunov diagnostics along a closed-loop run: V, its measured rate against (s3_37), the residual set, min W.

The proofs of Theorems 1 and 2 rest on ``V = V_1 + V_2 (+ V_3)`` obeying

    dV/dt <= -alpha V^p_c - beta V^q_c + sigma_total                     (s3_37)

with ``alpha, beta`` of (s3_38) (model-based: ``v_1, v_2`` of (s3_19), ``sigma = 0``) and
``sigma_total = sigma + 1/2 |eps_bar|^2`` (the corrected sigma: (s3_36) adds the NN residual that
(s3_37) drops), and on ``W_hat >= 0`` for (s3_26). A run either honours these or shows where it
does not; this module measures both on the run's samples:

* ``V(t)`` from the controller's logged ``V1, V2, V3``. ``V_3 = 1/2 |W_hat|^2`` is (s3_23) with the
  unknown ideal weights set to 0 (the only computable reading; stated in every record).
* ``dV/dt`` at each sample ``t_k+`` by CasADi AD of ``V(t, X)`` along the closed-loop vector field
  with the torque ``tau_k`` held (ZOH) -- not a finite difference of the samples.
* The first time after which ``V`` stays inside Lemma 1's residual set, beside ``T_max`` of
  ``fxtsym tmax`` (model-based: the residual is 0 and the time is that of ``V <= 1e-9 V(0)``).
* ``min W_hat`` and whether it stays ``>= 0``.
"""
from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from fxtsym.models.admittance import admittance_function
from fxtsym.config import Scenario, paper_scenario

__all__ = ["lyapunov", "vdot_function", "bound_constants", "bound_scenario", "V_READING"]

#: the reading of V_3 used along a run (the ideal weights are unknown)
V_READING = "V = V1 + V2 + V3 with V3 = 1/2 |W_hat|^2 ((s3_23) with the ideal weights W* = 0)"
#: relative level at which a model-based V (residual set {0}) counts as having entered it
_ZERO_LEVEL = 1e-9


def vdot_function(ctrl) -> ca.Function:
    """``vdot(t, X, tau) -> (V, dV/dt)``: the Lyapunov function and its rate along the closed loop (AD).

    Parameters
    ----------
    ctrl : fxtsym.laws.controllers.Controller
        Its ``step``, ``plant`` and ``human_force`` define the loop; ``X = [q, dq, x_r, dx_r, W]``.

    Returns
    -------
    casadi.Function
        ``dV/dt = dV/dX . f(t, X, tau) + dV/dt|_X`` with the admittance (eq10) and the adaptive law's
        ``dW`` in ``f``; ``tau`` is the held torque of the sample.
    """
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    X, t, tau = ca.SX.sym("X", 2 * n + 2 * m + nW), ca.SX.sym("t"), ca.SX.sym("tau", n)
    q, dq, xa, W = X[:n], X[n:2 * n], X[2 * n:2 * n + 2 * m], X[2 * n + 2 * m:]
    fe = ctrl.human_force(t)
    out = ctrl.step(t=t, q=q, dq=dq, fe=fe, xa=xa, W=W)
    V = out["V1"] + out["V2"] + out["V3"]
    adm = admittance_function(ctrl.scenario, m)
    f = ca.vertcat(dq, ctrl.plant(q, dq, tau, fe), adm(t, xa, fe)[0], out["dW"] if nW else ca.SX(0, 1))
    dV = ca.jtimes(V, X, f) + ca.jacobian(V, t)
    return ca.Function("lyapunov_rate", [t, X, tau], [V, dV], ["t", "X", "tau"], ["V", "dV"])


def bound_constants(scenario: Scenario, controller: str, structure=None) -> dict | None:
    """The constants of (s3_37) for a fixed-time controller (``None`` for the others).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
        A registry name.
    structure : fxtsym.bounds._rate_constants.StructureConstants, optional
        The gain-free constants of the scenario's structure (``lambda_max(M_x)``, the barrier's ``c_up``), as a
        campaign's parent ships them to its workers; computed (memory, disk cache, or SymPy) if omitted.

    Returns
    -------
    dict or None
        ``alpha, beta, p, q, sigma, residual_V, T_max`` and ``which`` (``"model_free_nn"`` or
        ``"model_based"``), those of :func:`fxtsym.bounds.compute`.
    """
    from fxtsym.laws.registry import spec

    s = spec(controller)
    if not (s.fixed_time and s.bound):  # no theorem's bound for this law: none is printed beside its run
        return None
    from fxtsym.bounds._rate_constants import rate_constants

    # the bounds depend on the model, not on the perturbations of the true arm: one computation per model
    return rate_constants(bound_scenario(scenario), bool(s.nn), structure)


def bound_scenario(scenario: Scenario) -> Scenario:
    """The scenario the bound of a run is computed on: the run's without its ``[perturbation]`` (the true arm's).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    fxtsym.config.Scenario
    """
    return dataclasses.replace(scenario, perturbation=type(scenario.perturbation)())


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def lyapunov(res, scenario: Scenario | None = None, *, ctrl=None, rate: bool = False, structure=None) -> dict:
    """Lyapunov diagnostics of one run (see the module docstring).

    Parameters
    ----------
    res : fxtsym.SimResult
        The run (a truncated run of a blow-up is fine: its finite samples are used).
    scenario : fxtsym.config.Scenario, optional
        The run's scenario (default the paper's); gives the bound's constants.
    ctrl : fxtsym.laws.controllers.Controller, optional
        The controller of the run, needed for ``rate=True`` (built from ``scenario`` if omitted).
    rate : bool
        Also measure ``dV/dt`` by AD and compare it with (s3_37) (about a second per controller).
    structure : fxtsym.bounds._rate_constants.StructureConstants, optional
        The gain-free constants of the bound (see :func:`bound_constants`), computed if omitted.

    Returns
    -------
    dict
        Strict-JSON values: ``reading``, ``V0``, ``V_final``, ``V_max``, ``residual_V``, ``T_max``,
        ``t_enter_residual``, ``min_W``, ``W_nonnegative`` and, with ``rate``, ``rate_samples``,
        ``rate_violations``, ``rate_violation_fraction``, ``rate_max_excess``, ``rate_first_violation_t``.
    """
    scenario = scenario if scenario is not None else paper_scenario()
    V = np.asarray(res.V1) + np.asarray(res.V2) + np.asarray(res.V3)
    ok = np.isfinite(V)
    t = np.asarray(res.t)
    out = {"reading": V_READING, "V0": _finite(V[0]) if ok[0] else None,
           "V_final": _finite(V[ok][-1]) if ok.any() else None, "V_max": _finite(V[ok].max()) if ok.any() else None}
    W = np.asarray(res.W)
    if W.size:
        Wf = W[np.isfinite(W).all(axis=1)]
        out["min_W"] = _finite(Wf.min()) if Wf.size else None
        out["W_nonnegative"] = bool(Wf.size and Wf.min() >= 0)
    else:
        out["min_W"], out["W_nonnegative"] = None, None
    try:
        # the two-argument call where nothing is shipped: a stand-in of the old signature keeps working
        const = (bound_constants(scenario, res.controller) if structure is None
                 else bound_constants(scenario, res.controller, structure))
    except ValueError:  # a scenario tmax refuses (e.g. an unbounded workspace): no constants, say so
        const = None
        out["bound_note"] = "fxtsym tmax refuses this scenario: no (s3_37) constants"
    out["bound"] = None if const is None else {k: (_finite(v) if isinstance(v, float) else v) for k, v in const.items()}
    out["residual_V"] = None if const is None else _finite(const["residual_V"])
    out["T_max"] = None if const is None else _finite(const["T_max"])
    out["t_enter_residual"] = None
    if const is not None and ok.any():
        level = const["residual_V"] if const["residual_V"] > 0 else _ZERO_LEVEL * max(V[0], 1e-300)
        above = np.flatnonzero(~(V[ok] <= level))
        tt = t[ok]
        if above.size == 0:
            out["t_enter_residual"] = float(tt[0])
        elif above[-1] + 1 < tt.size:
            out["t_enter_residual"] = float(tt[above[-1] + 1])
        out["residual_level"] = _finite(level)
    if rate:
        out.update(_rate(res, scenario, ctrl, const, V))
    return out


def _compiled(f: ca.Function) -> ca.Function:
    """``f`` as C where a compiler exists (disk-cached): evaluated at every sample, 30-80x the interpreter's speed."""
    from fxtsym.codegen import GENERATED_CFLAGS, compiler_available, jit

    return (jit(f, ("-O1", *GENERATED_CFLAGS)) or f) if compiler_available() else f


def _rate(res, scenario, ctrl, const, V) -> dict:
    from fxtsym.laws.controllers import build_controller

    ctrl = ctrl if ctrl is not None else build_controller(res.controller, scenario)
    k = np.flatnonzero(np.isfinite(V) & np.isfinite(res.tau).all(axis=1))
    X = np.hstack([res.q, res.dq, res.x_r, res.dx_r, res.W])[k]
    fn = _compiled(vdot_function(ctrl)).map(k.size)
    _, dV = fn(res.t[k].reshape(1, -1), X.T, np.asarray(res.tau)[k].T)
    dV = np.asarray(dV).ravel()
    out = {"rate_samples": int(k.size)}
    if const is None:
        out["rate_note"] = "no fixed-time bound for this controller: dV/dt measured only"
        out["rate_max"] = _finite(dV.max()) if dV.size else None
        return out
    Vk = np.maximum(V[k], 0.0)
    rhs = -const["alpha"] * Vk ** const["p"] - const["beta"] * Vk ** const["q"] + const["sigma"]
    # a violation must exceed rounding of the larger side: V's terms reach 1e3..1e6 near the barrier
    tol = 1e-9 * np.maximum(np.abs(dV), np.abs(rhs)) + 1e-12
    excess = dV - rhs
    bad = np.flatnonzero(excess > tol)
    out.update(rate_violations=int(bad.size), rate_violation_fraction=float(bad.size / max(k.size, 1)),
               rate_max_excess=_finite(excess.max()) if excess.size else None,
               rate_first_violation_t=float(res.t[k][bad[0]]) if bad.size else None)
    return out
