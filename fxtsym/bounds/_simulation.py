"""The closed loop beside the bounds: when ``V`` of a fixed-time run enters the residual set, and the
``lambda_max(M_x)`` over the radii the run visits (the bound covers only runs that stay in its workspace)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from fxtsym.bounds._certification import lambda_max_cartesian
from fxtsym.bounds._constants import alpha_beta, lambdas, model_based_v, tmax_classical
from fxtsym.config import Scenario
from fxtsym.models.task import task_origin

__all__ = ["compare_with_simulation", "fixed_time_controllers"]


def fixed_time_controllers() -> list:
    """The registered fixed-time, time-varying controllers (model-based and with NN).

    Returns
    -------
    list of str
        Registered names (:func:`fxtsym.laws.registry.specs`) whose bound is the one ``tmax`` computes.
    """
    from fxtsym.laws.registry import bounded

    return list(bounded())


def _entry_times(t, V, level):
    inside = V <= level
    first = float(t[np.argmax(inside)]) if inside.any() else None
    stay = None
    if inside.any() and inside[-1]:
        last_out = np.where(~inside)[0]
        stay = float(t[last_out[-1] + 1]) if last_out.size else float(t[0])
    return first, stay


def _visited_bounds(scenario: Scenario, res, r_lo: float, r_hi: float, nn: bool) -> dict:
    """Certified ``lambda_max(M_x)`` and the resulting ``T_max`` over the radii a run actually visited."""
    if scenario.n != 2:
        return {"lambda_max_Mx_visited": None, "T_max_visited": None,
                "visited_reason": "computed for the 2-link arm only (over the visited radii)"}
    st_ = dataclasses.replace(res.settings, workspace="annulus", r_min=r_lo, r_max=max(r_hi, r_lo * (1 + 1e-9)))
    mb = lambda_max_cartesian(scenario, st_)
    if mb.unbounded:
        return {"lambda_max_Mx_visited": None, "T_max_visited": math.inf, "visited_reason": mb.reason}
    g = scenario.gains
    bc = getattr(res, "barrier", None)
    c_up = 1.0 if bc is None else bc.c_up
    if c_up is None:
        return {"lambda_max_Mx_visited": mb.value, "T_max_visited": None,
                "visited_reason": f"no T_max: the barrier breaks {bc.upper.statement} ({bc.upper.reason})"}
    lam = lambdas(g, scenario.nn.nodes, mb.value, lemma3_exponent=res.settings.lemma3_exponent, c_up=c_up)
    if nn:
        a, b = alpha_beta(lam, g.p_c)
        T = tmax_classical(a, b, g.p_c, g.q_c, res.v)
    else:
        a, b = model_based_v(lam, g.p_c)
        T = tmax_classical(a, b, g.p_c, g.q_c, 1.0)
    return {"lambda_max_Mx_visited": mb.value, "T_max_visited": T}


def _run(simulate, scenario: Scenario, name: str, fallback: bool) -> tuple:
    """``(SimResult | None, mode, error)``: the default run, else continuous CVODES until ``t_on``."""
    try:
        return simulate(scenario, name), "default (fxtsym.sim defaults)", None
    except Exception as exc:  # noqa: BLE001 - a failing run is reported, not fatal for the bounds
        err = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    if not fallback:
        return None, "default", err
    # the residual set is entered before the human force starts at t_on; CVODES on the continuous loop
    t_end = min(scenario.sim.t_final, scenario.admittance.t_on)
    try:
        r = simulate(scenario, name, control="continuous", integrator="cvodes", t_final=t_end)
    except Exception as exc:  # noqa: BLE001
        return None, "default and continuous CVODES fallback", err + f"; fallback: {type(exc).__name__}: {exc}"
    return r, f"continuous CVODES on [0, {t_end:g}] s (the default run failed: {err[:160]})", None


def compare_with_simulation(scenario: Scenario, res, *, fallback: bool = True, simulate=None) -> dict:
    """Times at which the closed loop's ``V`` enters the residual set, beside ``T_max``.

    Also the radii ``|x(t)|`` the run visits and the certified ``lambda_max(M_x)`` and ``T_max`` over them
    (two links): the bound only covers a run that stays in the workspace it was computed for.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The scenario the bounds were computed for.
    res : TmaxResult
        :func:`fxtsym.bounds.compute`.
    fallback : bool
        Retry a failed default run with continuous control and CVODES until ``t_on``.
    simulate : callable, optional
        ``simulate(scenario, name, **kw) -> SimResult``; default :func:`fxtsym.sim.simulate`.

    Returns
    -------
    dict
        ``{"available": True, "runs": [...]}``, one row per fixed-time controller (an ``error`` where
        it failed).
    """
    if simulate is None:
        from fxtsym.sim import simulate
    runs = []
    for name in fixed_time_controllers():
        r, mode, err = _run(simulate, scenario, name, fallback)
        if r is None:
            runs.append({"controller": str(name), "mode": mode, "error": err})
            continue
        runs.append(_row(scenario, res, name, mode, r))
    return {"available": True, "runs": runs}


def _row(scenario: Scenario, res, name: str, mode: str, r) -> dict:
    t = np.asarray(r.t, dtype=float).ravel()
    V = np.asarray(r.V1, dtype=float).ravel() + np.asarray(r.V2, dtype=float).ravel()
    nn = "nn" in str(name).lower()
    level = res.residual_V if nn else res.model_based["residual_V"]
    T_bound = res.T_max if nn else res.model_based["T_max"]
    row = {"controller": str(name), "mode": mode, "t_final": float(t[-1]), "V": "V1 + V2", "V0": float(V[0]),
           "V_end": float(V[-1]), "V_min": float(np.min(V)), "residual_V": level, "T_max": T_bound}
    row["t_enter"], row["t_enter_and_stay"] = _entry_times(t, V, level)
    V3 = getattr(r, "V3", None)
    if nn and V3 is not None:
        V3 = np.asarray(V3, dtype=float).ravel()
        if V3.size == V.size and np.all(np.isfinite(V3)):
            # fxtsym.sim's V3 takes the ideal weights as 0 (not the W_bar of sigma)
            row["t_enter_V1_V2_V3"], row["t_enter_and_stay_V1_V2_V3"] = _entry_times(t, V + V3, level)
    z1 = getattr(r, "z1", None)
    if z1 is not None and math.isfinite(level):
        z1 = np.asarray(z1, dtype=float)
        z1 = z1 if z1.ndim == 2 and z1.shape[0] == t.size else z1.T
        # sigma = 0 (model-based): Omega = {0}; 1 mm stands in for "converged"
        bc = getattr(res, "barrier", None)
        c_low = 0.5 if bc is None else bc.c_low
        # V >= V_1 >= c_low z1^2 (the paper's 1/2); no constant (a barrier that breaks it): 1 mm, as at sigma = 0
        zlev = math.sqrt(level / c_low) if level > 0 and c_low is not None else 1e-3
        if c_low == 0.5 and level > 0:
            zlev = math.sqrt(2 * level)
        row["z1_level"] = zlev
        row["t_z1_enter"], row["t_z1_enter_and_stay"] = _entry_times(t, np.max(np.abs(z1), axis=1), zlev)
    for frac in (1e-2, 1e-4):
        row[f"t_V_below_{frac:g}_V0"] = _entry_times(t, V, frac * V[0])[0]
    x = getattr(r, "x", None)
    if x is not None and not scenario.plant.urdf:  # base-frame radii are a planar arm's (a joint box has none)
        x = np.asarray(x, dtype=float)
        x = x if x.ndim == 2 and x.shape[0] == t.size else x.T
        o = task_origin(scenario)
        rad = np.hypot(x[:, 0] + o[0], x[:, 1] + o[1])
        row["radius_range"] = (float(rad.min()), float(rad.max()))
        if res.settings.workspace == "annulus":
            row["inside_annulus"] = bool(res.settings.r_min <= rad.min() and rad.max() <= res.settings.r_max)
        row.update(_visited_bounds(scenario, res, float(rad.min()), float(rad.max()), nn))
    return row
