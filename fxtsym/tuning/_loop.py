"""The designed gains in the closed loop: ``max |u|``, the safety margin and the measured settling times."""
from __future__ import annotations

import math

import numpy as np

from fxtsym.config import Scenario

__all__ = ["check_in_loop", "SETTLE_TOL"]

#: ``max_i |z1_i| <= SETTLE_TOL`` [m] stands in for "converged" where the residual set is ``{0}`` (sigma = 0)
SETTLE_TOL = 1e-3


def _enter_and_stay(t, y, level):
    """First time after which ``y <= level`` for the rest of the run (``None`` if it is above at the end)."""
    inside = y <= level
    if not inside[-1]:
        return None
    out = np.flatnonzero(~inside)
    return float(t[out[-1] + 1]) if out.size else float(t[0])


def check_in_loop(scenario: Scenario, controller: str, *, residual_V: float, E: float, simulate=None) -> dict:
    """Simulate ``controller`` with the scenario's gains and measure what the bounds promise.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The designed scenario.
    controller : str
        ``"fxt"`` or ``"fxt-nn"``.
    residual_V : float
        The certified residual level ``Omega`` (0 for the model-based law).
    E : float
        The target ``|z1_i|`` bound [m].
    simulate : callable, optional
        Default :func:`fxtsym.sim.simulate` (the scenario's ``[sim]`` run).

    Returns
    -------
    dict
        ``ok`` (the run finished), ``max_abs_u`` (and per axis), ``min_margin``, ``left_constraints``,
        ``t_settle_E`` (``max |z1| <= E`` from then on), ``t_settle_1mm``, ``t_V_residual`` (``V_1 + V_2 <=
        Omega`` from then on; ``None`` where ``Omega`` is 0 or infinite), ``z1_end``, ``wall_s``; on a
        failed run ``ok = False`` and ``error``.
    """
    from fxtsym.sim.results import SimulationError

    if simulate is None:
        from fxtsym.sim import simulate
    try:
        r = simulate(scenario, controller)
    except SimulationError as exc:
        return {"ok": False, "error": " ".join(str(exc).split())[:400], "t_fail": exc.t, "max_abs_u": math.inf, "max_abs_u_per_axis": None,
                "min_margin": None}
    s = r.summary()
    t = np.asarray(r.t, dtype=float)
    z = np.abs(np.asarray(r.z1, dtype=float)).max(axis=1)
    V = np.asarray(r.V1, dtype=float) + np.asarray(r.V2, dtype=float)
    finite_level = math.isfinite(residual_V) and residual_V > 0
    return {"ok": True, "max_abs_u": s["max_abs_u"], "max_abs_u_per_axis": s["max_abs_u_per_axis"],
            "t_max_abs_u": float(t[int(np.argmax(np.abs(r.u).max(axis=1)))]),
            "min_margin": s["min_margin"], "left_constraints": s["left_constraints"],
            "t_settle_E": _enter_and_stay(t, z, E), "t_settle_1mm": _enter_and_stay(t, z, SETTLE_TOL),
            "t_V_residual": _enter_and_stay(t, V, residual_V) if finite_level else None,
            "V0": float(V[0]), "z1_max": float(z.max()), "z1_end": float(z[-1]), "t_final": float(t[-1]),
            "wall_s": float(r.meta.get("wall_s", math.nan)) + float(r.meta.get("build_s", 0.0))}
