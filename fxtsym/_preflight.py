"""Checks before the work: the size of a run (steps, memory) and the command-line numbers.

A command estimates its work from the scenario and its options and refuses (exit 2) a run above
the limits, which ``--max-work`` and ``--max-memory`` raise: a typo like ``--rate 1e9`` would
otherwise allocate tens of GB before the first step.
"""
from __future__ import annotations

import math

__all__ = ["MAX_STEPS", "MAX_MEMORY_GB", "work_estimate", "check_work", "number_problem", "add_work_options",
           "reach_problems"]

#: default limit on integrator steps of one command (``--max-work``)
MAX_STEPS = 1e8
#: default limit on the estimated memory of one command [GB] (``--max-memory``)
MAX_MEMORY_GB = 4.0
#: copies of the sampled trajectory alive at once (chunk outputs, the SimResult arrays, the CSV block)
_COPIES = 3


def work_estimate(scenario, controller: str, t_final: float, dt: float, n_sub: int = 1, runs: int = 1,
                  concurrent: bool = False) -> dict:
    """Integrator steps and memory of ``runs`` closed-loop runs of ``controller``.

    The stored trajectory holds about ``20 n + n l`` floats per sample (``n`` task axes, ``l`` RBF
    nodes for the NN controllers): measured 40 and 56 for the paper's two-link arm.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
        Registry name.
    t_final, dt : float
        Duration and sampling period [s].
    n_sub : int
        Integrator steps per sample.
    runs : int
        Runs of the command.
    concurrent : bool
        Whether the runs' trajectories are held at once (memory times ``runs``); default: one after the other.

    Returns
    -------
    dict
        ``samples``, ``steps`` and ``bytes`` (estimates).
    """
    n = len(scenario.gains.kappa1)
    nodes = int(getattr(scenario.nn, "nodes", 0)) if "nn" in controller else 0
    samples = math.floor(t_final / dt) + 1
    floats = 20 * n + n * nodes + 8
    return {"samples": samples * runs, "steps": samples * max(int(n_sub), 1) * runs,
            "bytes": samples * floats * 8 * _COPIES * (runs if concurrent else 1)}


def check_work(estimate: dict, max_steps: float | None = None, max_memory_gb: float | None = None) -> None:
    """Refuse a run whose estimate exceeds the limits, naming the options that raise them.

    Parameters
    ----------
    estimate : dict
        From :func:`work_estimate`.
    max_steps : float, optional
        Limit on steps (default :data:`MAX_STEPS`).
    max_memory_gb : float, optional
        Limit on memory [GB] (default :data:`MAX_MEMORY_GB`).

    Raises
    ------
    ValueError
        Stating the estimate, the limit and how to raise it.
    """
    max_steps = MAX_STEPS if max_steps is None else max_steps
    max_memory_gb = MAX_MEMORY_GB if max_memory_gb is None else max_memory_gb
    out = []
    if estimate["steps"] > max_steps:
        out.append(f"the run needs {estimate['steps']:,} integrator steps ({estimate['samples']:,} samples), "
                   f"above the limit {max_steps:,.0f}: lower --t-final/--rate/--n-sub or raise --max-work")
    gb = estimate["bytes"] / 1e9
    if gb > max_memory_gb:
        out.append(f"the run needs about {gb:.3g} GB for its trajectory, above the limit {max_memory_gb:g} GB: "
                   f"lower --t-final/--rate or raise --max-memory")
    if out:
        raise ValueError("; ".join(out))


def number_problem(option: str, value, *, low: float | None = None, strict: bool = True,
                   high: float | None = None, unit: str = "") -> str | None:
    """Why a command-line number is unusable (not finite, out of range), or ``None``.

    Parameters
    ----------
    option : str
        The option (``"--rate"``), for the message.
    value : float or None
        ``None`` (not given) passes.
    low : float, optional
        Lower bound.
    strict : bool
        ``value > low`` (True) or ``value >= low``.
    high : float, optional
        Upper bound (inclusive).
    unit : str
        Unit for the message.

    Returns
    -------
    str or None
    """
    if value is None:
        return None
    u = f" [{unit}]" if unit else ""
    if not math.isfinite(value):
        return f"{option} must be a finite number{u}, got {value}"
    if low is not None and not (value > low if strict else value >= low):
        return f"{option} must be {'>' if strict else '>='} {low:g}{u}, got {value:g}"
    if high is not None and value > high:
        return f"{option} must be <= {high:g}{u}, got {value:g}"
    return None


def add_work_options(parser) -> None:
    """Add ``--max-work STEPS`` and ``--max-memory GB`` to a subcommand's parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--max-work", type=float, default=MAX_STEPS, metavar="STEPS",
                        help=f"refuse a run above this many integrator steps (default {MAX_STEPS:.0e})")
    parser.add_argument("--max-memory", type=float, default=MAX_MEMORY_GB, metavar="GB",
                        help=f"refuse a run whose trajectory needs more memory (default {MAX_MEMORY_GB:g} GB)")


def reach_problems(scenario) -> list:
    """A reference circle no arm of these links reaches (every envelope and bound would be non-finite).

    The task origin is a reachable point, so every reachable ``x_d`` is within twice the sum of the
    link lengths of it.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    list of str
        Naming ``[trajectory] radius`` and ``center`` (empty if the circle may be reachable).
    """
    if scenario.plant.urdf:  # a joint-space reference: checked against the joint limits instead
        return []
    tr, reach = scenario.trajectory, sum(scenario.plant.lengths)
    if tr.x_d:  # issue 18: a reference given as formulas, sampled on the run's grid
        from fxtsym.config._signals import reach_problems as formula_reach

        return formula_reach(scenario)
    far = tr.radius + math.hypot(*tr.center[:2])
    if not far <= 2 * reach:
        return [f"[trajectory] radius + |center| = {far:.4g} m: the reference circle leaves every point the arm "
                f"reaches (links sum to {reach:.4g} m, so |x_d| <= {2 * reach:.4g} m from the task origin)"]
    return []
