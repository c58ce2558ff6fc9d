"""What a worker does: run a task (runs of one structure) and turn each result into a record's metrics.

A worker (a pool process or a Dask worker) builds one simulator per structure and reuses it for
every run of that structure: what varies between those runs is an input of the compiled loop
(:func:`fxtsym.sim.simulator_for`, cached per process), not a rebuild.
"""
from __future__ import annotations

import math
import time

import numpy as np

from fxtsym._io import finite_json

__all__ = ["run_task", "metrics", "runtime_paths", "accepted_paths", "simulate_run", "STATUSES"]

#: outcomes of a run
STATUSES = ("ok", "diverged", "infeasible", "error")


def accepted_paths() -> tuple:
    """The dotted paths the parametric simulator takes as inputs (:data:`fxtsym.sim.RUNTIME_PATHS`).

    Returns
    -------
    tuple of str
    """
    from fxtsym import sim

    return tuple(sim.RUNTIME_PATHS)


def runtime_paths(scenario, controller: str) -> tuple:
    """The accepted paths that change the runs of ``controller`` (the other accepted ones are inert).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str

    Returns
    -------
    tuple of str
    """
    from fxtsym import sim

    return tuple(sim.runtime_paths(scenario, controller))


def simulate_run(scenario, controller: str, vary: tuple):
    """One closed-loop run, on the cached parametric simulator of its structure.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``[sim] control`` is the run's control mode.
    controller : str
    vary : tuple of str
        The campaign's paths that are inputs of the simulator (see :func:`runtime_paths`).

    Returns
    -------
    fxtsym.SimResult
    """
    from fxtsym import sim

    return sim.simulator_for(scenario, controller, vary).run(scenario)


def _min(a) -> float | None:
    a = np.asarray(a, dtype=float)
    return float(np.nanmin(a)) if a.size and np.isfinite(a).any() else None


def metrics(res, scenario, rmse_t0: float, settle_tol: float) -> dict:
    """The metrics of a run record from its (possibly partial) trajectory.

    Parameters
    ----------
    res : fxtsym.SimResult
    scenario : fxtsym.config.Scenario
    rmse_t0 : float
        Start of ``rmse_after`` [s].
    settle_tol : float
        Settling tolerance [m].

    Returns
    -------
    dict
        ``rmse``, ``rmse_after`` (per axis), ``min_margin`` (the smaller of the two below),
        ``min_margin_law``, ``min_margin_scenario``, ``left_constraints`` (``|x_i| >= k_c_i`` at a
        sample), ``t_left``, ``max_abs_u``, ``settling_time``, ``min_W`` (``None`` without a network).
    """
    s = res.summary(t0=rmse_t0, settle_tol=settle_tol)
    ml, ms = _min(res.law_margin()), _min(res.margin())
    both = [v for v in (ml, ms) if v is not None]
    return {"rmse": s["rmse"], "rmse_after": s["rmse_after"]["values"], "min_margin": min(both) if both else None,
            "min_margin_law": ml, "min_margin_scenario": ms, "left_constraints": s["left_constraints"],
            "t_left": s["left_constraints_t"], "max_abs_u": s["max_abs_u"], "settling_time": s["settling_time"],
            "min_W": _min(res.W) if res.W.size else None}


def _lyapunov(res, scenario):
    from fxtsym.sim import diagnostics

    try:
        return diagnostics.lyapunov(res, scenario)
    except Exception as exc:  # a diagnostics bug must not cost the run's record
        return {"error": f"{type(exc).__name__}: {exc}"}


def _one(scenario, controller, vary, settings) -> dict:
    from fxtsym import ConfigError, SimulationError

    out = {"status": "ok", "message": None, "t_stop": None}
    res = None
    t0 = time.perf_counter()
    try:
        res = simulate_run(scenario, controller, vary)
    except SimulationError as exc:
        out.update(status="diverged", message=str(exc).split("; state X")[0], t_stop=exc.t)
        res = exc.partial if exc.partial is not None and len(exc.partial) > 1 else None
    except ConfigError as exc:
        out.update(status="infeasible", message="; ".join(exc.problems))
    except Exception as exc:  # recorded, never a crash of the campaign
        out.update(status="error", message=f"{type(exc).__name__}: {exc}"[:2000])
    wall = time.perf_counter() - t0
    if res is not None:
        try:
            out.update(metrics(res, scenario, settings["rmse_t0"], settings["settle_tol"]))
            lyap = _lyapunov(res, scenario) if settings.get("lyapunov", True) else None
            if lyap is not None:
                out["lyapunov"] = lyap
        except Exception as exc:
            out.update(status="error", message=f"metrics: {type(exc).__name__}: {exc}"[:2000])
    out["wall_s"] = wall if math.isfinite(wall) else None
    return finite_json(out)


def run_task(task: dict) -> list:
    """Run every run of a task (the worker function of the pool and of Dask).

    Parameters
    ----------
    task : dict
        ``{"runs": [(index, scenario, controller, vary), ...], "settings": {"control", "rmse_t0",
        "settle_tol", "lyapunov", "plugins"}}`` (``plugins``: :func:`fxtsym.plugins.refs` of the parent,
        loaded first).

    Returns
    -------
    list of tuple
        ``(index, outcome)`` per run; ``outcome`` holds ``status``, ``message``, the metrics of
        :func:`metrics` and ``wall_s``, strict-JSON ready.
    """
    from fxtsym import plugins

    plugins.load_all(task["settings"].get("plugins", ()), origin="the campaign's plugins")
    return [(i, _one(scn, ctrl, vary, task["settings"])) for i, scn, ctrl, vary in task["runs"]]


def _worker_init() -> None:
    """Pool initializer: Ctrl-C is the parent's to handle (it stops submitting and collects)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
