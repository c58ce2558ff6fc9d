"""What a worker does: run a task (runs of one structure) and turn each result into a record's metrics.

A worker (a pool process or a Dask worker) loads one simulator per structure and reuses it for
every run of that structure: what varies between those runs is an input of the compiled loop
(:func:`fxtsym.sim.simulator_for`, cached per process), not a rebuild. The parent built it before the
workers started (:func:`prebuild`), and computed the gain-free constants of each run's Lyapunov bound
(:func:`fxtsym.bounds._rate_constants.structure_constants`: SymPy and a certified search, seconds): a task
carries them, so a worker imports neither SymPy nor the certification.
"""
from __future__ import annotations

import math
import time

import numpy as np

from fxtsym._io import finite_json

__all__ = ["run_task", "prebuild", "metrics", "runtime_paths", "accepted_paths", "simulate_run", "STATUSES"]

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


def simulate_run(scenario, controller: str, vary: tuple, *, check_sampling: bool = True):
    """One closed-loop run, on the cached parametric simulator of its structure.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``[sim] control`` is the run's control mode.
    controller : str
    vary : tuple of str
        The campaign's paths that are inputs of the simulator (see :func:`runtime_paths`).
    check_sampling : bool
        Warn where the control rate is too low for the loop (a campaign's parent checked it already).

    Returns
    -------
    fxtsym.SimResult
    """
    from fxtsym import sim

    kw = {} if check_sampling else {"check_sampling": False}
    return sim.simulator_for(scenario, controller, vary, **kw).run(scenario)


def prebuild(tasks: list, progress=None) -> dict:
    """Build (or load from the disk cache) the simulator of every structure of ``tasks`` in this process.

    What a campaign's parent does before its workers start: each structure is built once, here, and stored
    in the disk cache (:func:`fxtsym.sim.simulator_for`), and the workers load it instead of each building
    it (two builds at once on two cores take twice as long as one). A structure that cannot be built (a
    refused scenario) is left to the workers, which record why per run.

    Parameters
    ----------
    tasks : list of dict
        As for :func:`run_task`.
    progress : callable, optional
        ``progress(i, n)`` before the ``i``-th of ``n`` structures.

    Each task also gets ``"bounds"``: ``{run index: StructureConstants}`` of the runs whose Lyapunov
    diagnostics print a bound (:func:`bound_structures`).

    Returns
    -------
    dict
        ``structures`` (how many), ``built`` (built here, not found in a cache), ``build_s`` (their build
        time [s]), ``refused`` (left to the workers) and the :func:`bound_structures` counts
        ``bound_structures``, ``bound_computed``, ``bound_s``, ``bound_left``.
    """
    from fxtsym import plugins, sim
    from fxtsym.sim._cache import BUILDS, _structure

    firsts, seen = [], set()
    for t in tasks:
        plugins.load_all(t["settings"].get("plugins", ()), origin="the campaign's plugins")
        for _, scn, ctrl, vary in t["runs"][:1]:  # a task holds runs of one structure
            k = (ctrl, tuple(vary), _structure(scn, tuple(vary)))
            if k not in seen:
                seen.add(k)
                firsts.append((scn, ctrl, vary))
    count, seconds, refused = BUILDS["count"], BUILDS["seconds"], 0
    for i, (scn, ctrl, vary) in enumerate(firsts):
        if progress is not None:
            progress(i, len(firsts))
        try:
            sim.simulator_for(scn, ctrl, vary)  # warns here, once per structure, if the rate is too low
        except Exception:  # noqa: BLE001 -- a refused structure: the workers record why, per run
            refused += 1
    return {"structures": len(firsts), "built": BUILDS["count"] - count,
            "build_s": round(BUILDS["seconds"] - seconds, 3), "refused": refused, **bound_structures(tasks)}


def bound_structures(tasks: list) -> dict:
    """Attach to each task the gain-free constants of its runs' Lyapunov bounds, computed once per structure here.

    Runs with ``lyapunov`` on and a fixed-time controller with a theorem's bound get
    ``task["bounds"][index]`` (:func:`fxtsym.bounds._rate_constants.structure_constants` of the run's
    bound scenario: from memory, the disk cache, or computed) where the structure is on disk or shared by
    several runs; a structure of one run is left to its worker (computing it here would only serialise
    what the workers do in parallel), as is one that fails here (the worker records why, as before).

    Parameters
    ----------
    tasks : list of dict
        As for :func:`run_task` (changed in place).

    Returns
    -------
    dict
        ``bound_structures`` (distinct structures), ``bound_computed`` (computed here, not found in a cache),
        ``bound_s`` (their time [s]) and ``bound_left`` (structures left to the workers).
    """
    from fxtsym.laws.registry import spec

    wanted = []
    for t in tasks:
        t["bounds"] = {}
        if not t["settings"].get("lyapunov", True):
            continue
        for i, scn, ctrl, _ in t["runs"]:
            try:
                s = spec(ctrl)
            except Exception:  # noqa: BLE001 -- an unknown law: the worker records why
                continue
            if s.fixed_time and s.bound:
                wanted.append((t, i, scn))
    if not wanted:
        return {"bound_structures": 0, "bound_computed": 0, "bound_s": 0.0, "bound_left": 0}
    from fxtsym.bounds import _rate_constants as R
    from fxtsym.sim.diagnostics import bound_scenario

    groups = {}
    for t, i, scn in wanted:
        b = bound_scenario(scn)
        groups.setdefault(R.structure_key(b), (b, []))[1].append((t, i))
    count, seconds, left = R.COMPUTED["count"], R.COMPUTED["seconds"], 0
    for b, members in groups.values():
        if len(members) < 2 and not R.on_disk(b):
            left += 1
            continue
        try:
            st = R.structure_constants(b)
        except Exception:  # noqa: BLE001 -- as the worker would fail: it records why, per run
            left += 1
            continue
        for t, i in members:
            t["bounds"][i] = st
    return {"bound_structures": len(groups), "bound_computed": R.COMPUTED["count"] - count,
            "bound_s": round(R.COMPUTED["seconds"] - seconds, 3), "bound_left": left}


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


def _lyapunov(res, scenario, structure=None):
    from fxtsym.sim import diagnostics

    try:
        return diagnostics.lyapunov(res, scenario, structure=structure)
    except Exception as exc:  # a diagnostics bug must not cost the run's record
        return {"error": f"{type(exc).__name__}: {exc}"}


def _one(scenario, controller, vary, settings, structure=None) -> dict:
    from fxtsym import ConfigError, SimulationError

    out = {"status": "ok", "message": None, "t_stop": None}
    res = None
    t0 = time.perf_counter()
    try:
        res = simulate_run(scenario, controller, vary, check_sampling=settings.get("check_sampling", True))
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
            lyap = _lyapunov(res, scenario, structure) if settings.get("lyapunov", True) else None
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
        "settle_tol", "lyapunov", "plugins", "cache_dir", "check_sampling"}, "bounds": {index: ...}}``
        (``plugins``: :func:`fxtsym.plugins.refs` of the parent, loaded first; ``cache_dir``: the parent's
        :func:`fxtsym.codegen.cache_dir`, where it built the simulators, used if this machine has it;
        ``check_sampling``: warn about the rate, default true; ``bounds``, optional: the gain-free constants
        of a run's Lyapunov bound, :func:`bound_structures`).

    Returns
    -------
    list of tuple
        ``(index, outcome)`` per run; ``outcome`` holds ``status``, ``message``, the metrics of
        :func:`metrics`, ``wall_s``, ``build_s`` (the time this process spent building a simulator for
        the run, 0 when it was in memory or on disk) and ``bound_setup_s`` (the time it spent computing the
        gain-free constants of the run's Lyapunov bound, 0 when the task carried them or a cache held them),
        strict-JSON ready.
    """
    from fxtsym import plugins
    from fxtsym.sim._cache import BUILDS

    settings = task["settings"]
    plugins.load_all(settings.get("plugins", ()), origin="the campaign's plugins")
    shipped = task.get("bounds") or {}
    computed = {"seconds": 0.0}
    if settings.get("lyapunov", True):
        from fxtsym.bounds._rate_constants import COMPUTED as computed  # light: the float path, no SymPy
    out = []
    with _cache_dir(settings.get("cache_dir")):
        for i, scn, ctrl, vary in task["runs"]:
            before, setup = BUILDS["seconds"], computed["seconds"]
            outcome = _one(scn, ctrl, vary, settings, shipped.get(i))
            outcome["build_s"] = round(BUILDS["seconds"] - before, 6)
            outcome["bound_setup_s"] = round(computed["seconds"] - setup, 6)
            out.append((i, outcome))
    return out


class _cache_dir:
    """``FXTSYM_CACHE_DIR`` set to the parent's cache for a task, where that directory exists here (a pool
    worker's environment is the one its server started with; a Dask worker may run elsewhere)."""

    def __init__(self, path):
        self.path = path

    def __enter__(self):
        import os

        self.old = os.environ.get("FXTSYM_CACHE_DIR")
        if self.path and os.path.isdir(self.path):
            os.environ["FXTSYM_CACHE_DIR"] = self.path
        return self

    def __exit__(self, *exc):
        import os

        if self.old is None:
            os.environ.pop("FXTSYM_CACHE_DIR", None)
        else:
            os.environ["FXTSYM_CACHE_DIR"] = self.old
        return False


def _worker_init() -> None:
    """Pool initializer: Ctrl-C is the parent's to handle (it stops submitting and collects)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
