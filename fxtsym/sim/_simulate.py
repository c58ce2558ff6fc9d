""":func:`simulate`: validate, build (or fetch), run and turn the log into a :class:`fxtsym.SimResult`."""
from __future__ import annotations

from dataclasses import asdict

import numpy as np

from fxtsym.models.admittance import human_force, spike_force
from fxtsym.config import ConfigError, ControllerSettings, Scenario, paper_scenario
from fxtsym.laws.controllers import (Controller, validate)
from fxtsym.sim.results import SimResult, SimulationError
from fxtsym.sim._cache import _entry, _feasibility_problems, _sampling_verdict, _structure
from fxtsym.sim._sampling import warn as _sampling_warn
from fxtsym.sim._common import LOGGED
from fxtsym.sim._loop import Simulator, _initial_state, _validate_build, sensor_noise


def result_from_log(ctrl: Controller, Xs, Ls, grid, sizes, meta, scenario: Scenario | None = None) -> SimResult:
    """A :class:`SimResult` from the closed-loop states and the logged controller outputs.

    Parameters
    ----------
    ctrl : fxtsym.laws.controllers.Controller
        (or anything with its ``name, n, m, n_W, scenario``)
    Xs : numpy.ndarray
        States ``X`` on the samples, shape ``(N+1, 2 n + 2 m + n_W)``.
    Ls : numpy.ndarray
        The :data:`LOGGED` outputs concatenated, shape ``(N+1, sum(sizes))``.
    grid : numpy.ndarray
        Sample times ``t_k`` [s].
    sizes : dict
        Size of each :data:`LOGGED` output.
    meta : dict
        Run information (integrator, control mode, wall time, ...).
    scenario : fxtsym.config.Scenario, optional
        The run's scenario (default ``ctrl.scenario``): its human force and force spikes are logged.

    Returns
    -------
    SimResult
    """
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    sc = scenario if scenario is not None else ctrl.scenario
    cols, a = {}, 0
    for k in LOGGED:
        cols[k] = Ls[:, a:a + sizes[k]]
        a += sizes[k]
    fe = human_force(grid, sc.admittance)[:, :m]
    if sc.perturbation.spikes:
        fe = fe + spike_force(grid, sc.perturbation.spikes, m)
    ny = 2 * n + 2 * m
    return SimResult(controller=ctrl.name, t=grid, q=Xs[:, :n], dq=Xs[:, n:2 * n], x=cols["x"], dx=cols["dx"],
                     x_r=cols["x_r"], dx_r=cols["dx_r"], x_d=cols["x_d"], k_c=cols["bound"],
                     k_c_design=cols["k_c"], lower=cols["lower"], upper=cols["upper"], f_e=fe, u=cols["u"],
                     tau=cols["tau"], W=Xs[:, ny:ny + nW], V1=cols["V1"][:, 0], V2=cols["V2"][:, 0],
                     V3=cols["V3"][:, 0], alpha=cols["alpha"], dalpha=cols["dalpha"], z1=cols["z1"], z2=cols["z2"],
                     meta=meta)


def _finish(info, scenario, options, sim: Simulator, Xs, Ls, wall, failure, *, integrator, control, abstol, reltol,
            allow_infeasible, extra_meta=None) -> SimResult:
    """Result assembly, flags and the :class:`SimulationError` of :func:`simulate`."""
    from fxtsym.laws.controllers import effective_theta

    grid = np.arange(Xs.shape[0]) * sim.dt
    meta = {"wall_s": wall, "build_s": sim.build_s, "integrator": integrator, "control": control,
            "dt": sim.dt, "n_sub": sim.n_sub if integrator == "rk" else None, "t_final": sim.N * sim.dt,
            "compiled": sim.compiled, "readings": asdict(scenario.readings),
            "options": {k: (asdict(v) if hasattr(v, "__dataclass_fields__") else v)
                        for k, v in asdict(options).items()},
            "flags": [], "nn_law": info.nn_law,
            "theta": tuple(tuple(float(x) for x in v) for v in effective_theta(scenario)),
            "k_c_design": info.k_c_design}
    if scenario.perturbation.active:
        meta["perturbation"] = asdict(scenario.perturbation)
    if scenario.nn != paper_scenario().nn or scenario.readings.nn_gain != "drive":
        meta["nn"] = {"gamma": scenario.nn.gamma, "sigma_gamma": scenario.nn.sigma_gamma,
                      "sigma": scenario.nn.sigma_of(scenario.gains.k4), "nn_gain": scenario.readings.nn_gain}
    meta.update(extra_meta or {})
    if integrator == "cvodes":
        meta.update(abstol=abstol, reltol=reltol)
    if allow_infeasible and scenario.readings.kc_sign == "literal":
        meta["flags"].append("kc_sign='literal': a bound is <= 0, the constraint set is empty as printed")
    res = result_from_log(info, Xs, Ls, grid, sim.log_sizes, meta, scenario)
    finite = np.isfinite(Xs).all(axis=1) & np.isfinite(Ls).all(axis=1)
    marg = res.margin()
    out_k = np.flatnonzero((marg <= 0).any(axis=1) & np.isfinite(marg).all(axis=1))
    left_at = float(grid[out_k[0]]) if out_k.size else None
    if not finite.all() or failure is not None:
        k = int(np.flatnonzero(~finite)[0]) if not finite.all() else Xs.shape[0] - 1
        if failure is not None and (finite.all() or failure[0] < k):
            k, why = failure[0], failure[1]
        else:
            bad = [nm for nm, v in (("state", Xs[k]), ("controller output", Ls[k])) if not np.isfinite(v).all()]
            why = f"non-finite {' and '.join(bad)}"
        where = f"; left the constraint set at t = {left_at:g} s" if left_at is not None and left_at <= grid[k] \
            else ""
        raise SimulationError(f"{info.name}: {why} at t = {grid[k]:g} s{where}; state X = "
                              f"{np.array2string(Xs[k], precision=6, max_line_width=200)}",
                              grid[k], Xs[k], res.truncated(k), left_at)
    if left_at is not None:
        meta["flags"].append(f"left the constraint set at t = {left_at:g} s")
    return res


def simulate(scenario: Scenario | None, controller_name: str, *, integrator: str = "rk", control: str | None = None,
             options: ControllerSettings | None = None, t_final: float | None = None, dt: float | None = None,
             n_sub: int | None = None, compile: bool | str = "auto", abstol: float = 1e-10, reltol: float = 1e-9,
             allow_infeasible: bool = False, X0=None, check_sampling: bool = True) -> SimResult:
    """Simulate ``controller_name`` on ``scenario`` (default: the paper's Section IV).

    Every input is validated before the loop is built: controller name, readings,
    gains (the paper's conditions), options, the initial state inside the
    constraint set, a bound that is > 0 and does not cross the reference. The built loop is cached in the
    process and, compiled, on disk (see the module docstring); ``[perturbation]`` is honoured.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario or None
        Any valid scenario; ``None``: :func:`fxtsym.config.paper_scenario`.
    controller_name : str
        A key of :data:`fxtsym.laws.registry.REGISTRY`.
    integrator : {"rk", "cvodes"}
    control : {"zoh", "continuous"}, optional
        Overrides ``[sim] control``.
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.
    t_final, dt : float
        Default: ``scenario.sim`` (60 s, 1 kHz).
    n_sub : int, optional
        RK4 steps per sample (see :func:`build_simulator`).
    compile : bool or "auto"
        Compile the loop (see :func:`build_simulator`).
    abstol, reltol : float
        CVODES tolerances.
    allow_infeasible : bool
        Run even if a bound is ``<= 0`` (the literal reading of (kc)); the margin is then
        measured against the signed bound and is negative.
    X0 : array, optional
        Initial closed-loop state (default ``[q0, dq0, x_d(0), dx_d(0), 0]`` plus the offsets of
        ``[perturbation]``); not checked.
    check_sampling : bool
        Before the run, linearise the loop's sample map at the initial state (:func:`fxtsym.sim.sampling_check`,
        a few ms on the cached map) and issue a :class:`fxtsym.sim.SamplingWarning` naming a rate that would
        do if the rate is too low for the loop's fast modes.

    Returns
    -------
    SimResult

    Raises
    ------
    ConfigError
        Bad input (all problems listed).
    SimulationError
        NaN/inf or a solver failure, with the time, the state and the partial trajectory.
    """
    scenario = scenario or paper_scenario()
    options = options or scenario.controller
    control = scenario.sim.control if control is None else control
    if scenario.readings.x0 == "printed" and not scenario.plant.urdf:  # a joint task has no origin
        raise ConfigError(["readings.x0='printed': Table I's x(0) = [0, 0] is the singular configuration "
                           "q2 = pi (det J = l1 l2 sin q2 = 0) and contradicts q(0); only 'from_q0' runs"])
    problems = validate(controller_name, scenario, options)
    if problems:
        raise ConfigError(problems)
    _validate_build(scenario, integrator, control, dt, t_final, n_sub, abstol, reltol)
    # the loop does not depend on the run's length, the initial rates or the noise/offsets/seed
    loop_paths = ("sim.dq0", "perturbation.seed", "perturbation.q0_offset", "perturbation.dq0_offset",
                  "perturbation.q_noise", "perturbation.dq_noise")
    struct = _structure(scenario, loop_paths + ("sim.t_final",)) + (("noisy", scenario.perturbation.noisy),)
    key, e = _entry(scenario, controller_name, options, mode="fixed", integrator=integrator, control=control, dt=dt,
                    t_final=t_final, n_sub=n_sub, compile=compile, abstol=abstol, reltol=reltol, struct_key=struct)
    sim = e.sim
    if X0 is None:
        problems = _feasibility_problems(key, e, scenario, allow_infeasible)
        if problems:
            raise ConfigError(problems)
    X0v = _initial_state(scenario, e.info.xa0, e.info.n_W, X0)
    noise = sensor_noise(scenario, sim.N) if sim.noisy else None
    if check_sampling:  # issue 18: a rate too low for the fast modes, said before the run
        _sampling_warn(_sampling_verdict(key, e, X0v, controller=controller_name, control=control,
                                         integrator=integrator))
    Xs, Ls, wall, failure = sim.simulate(X0v, noise=noise)
    return _finish(e.info, scenario, options, sim, Xs, Ls, wall, failure, integrator=integrator, control=control,
                   abstol=abstol, reltol=reltol, allow_infeasible=allow_infeasible)


# ----------------------------------------------------------------------------- many runs, one loop
