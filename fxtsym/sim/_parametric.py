"""One compiled loop for many runs: the gains and perturbations a campaign varies are inputs."""
from __future__ import annotations

from dataclasses import fields

import numpy as np

from fxtsym.config import TABLES, ConfigError, Scenario, paper_scenario
from fxtsym.laws.controllers import (validate)
from fxtsym.sim.results import SimResult
from fxtsym.sim._cache import _SIMULATORS, _entry, _sampling_verdict, _structure
from fxtsym.sim._common import RUNTIME_PATHS, _PERT_FIELDS
from fxtsym.sim._feasibility import _Feasibility
from fxtsym.sim._loop import _initial_state, _param_layout, _param_vector, sensor_noise
from fxtsym.sim._simulate import _finish


def runtime_paths(scenario: Scenario, controller: str) -> tuple:
    """The :data:`RUNTIME_PATHS` that change the run of ``controller`` (the others are accepted and inert).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
        A key of :data:`fxtsym.laws.registry.REGISTRY`.

    Returns
    -------
    tuple of str

    Raises
    ------
    ConfigError
        Unknown controller.
    """
    from fxtsym.laws.registry import names, spec

    CONTROLLERS = names()

    if controller not in CONTROLLERS:
        raise ConfigError([f"controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}"])
    spec(controller)
    out = [p for p in _GAIN_INPUTS if p in _live_gains(scenario, controller)]
    out += ["sim.q0", "sim.dq0"] + [f"perturbation.{k}" for k in _PERT_FIELDS]
    return tuple(out)


#: the gain paths the runtime law takes as inputs, and their input names
_GAIN_INPUTS = {"gains.kappa1": "g_kappa1", "gains.k1": "g_k1", "gains.theta1": "g_theta1", "gains.theta2": "g_theta2",
                "gains.k2": "g_k2", "gains.k3": "g_k3", "gains.k4": "g_k4", "gains.k5": "g_k5",
                "nn.gamma": "g_gamma", "nn.sigma_gamma": "g_sigma_gamma", "nn.sigma": "g_sigma"}
_LIVE: dict = {}


def _live_gains(scenario: Scenario, controller: str) -> set:
    """The gain paths whose runtime input reaches the law's outputs (CasADi dependency, not the law's flags:
    a plugin's law may read any gain of the blocks, or none). Built once per law and structure."""
    import casadi as ca

    from fxtsym.laws.controllers import build_controller, runtime_law
    from fxtsym.config._urdf import robot_key
    from fxtsym.sim._cache import _key, load_small, plugin_key, save_small

    key = (controller, _structure(scenario, tuple(_GAIN_INPUTS)), plugin_key(controller, scenario),
           scenario.barrier.spec, robot_key(scenario.plant))
    if key not in _LIVE:
        # on disk too: a campaign asks before any run, and building the law symbolically takes a second
        disk = _key("live-gains", *key)
        got = load_small("live-gains", disk)
        if not (isinstance(got, list) and set(got) <= set(_GAIN_INPUTS)):
            law = runtime_law(build_controller(controller, scenario))
            outs = ca.vertcat(*[ca.vec(o) for o in law.call(law.sx_in())])
            ins = dict(zip(law.name_in(), law.sx_in()))
            got = sorted(p for p, nm in _GAIN_INPUTS.items() if ins[nm].numel() and ca.depends_on(outs, ins[nm]))
            save_small("live-gains", disk, got)
        _LIVE[key] = set(got)
    return _LIVE[key]


def _differences(a: Scenario, b: Scenario) -> list:
    """Dotted paths at which two scenarios differ."""
    out = []
    for t in TABLES:
        x, y = getattr(a, t), getattr(b, t)
        if x != y:
            out += [f"{t}.{f.name}" for f in fields(x) if getattr(x, f.name) != getattr(y, f.name)]
    return out


class ParametricSimulator:
    """One compiled loop of ``controller`` on ``scenario`` whose ``vary`` paths are inputs (see the module docstring).

    The gains of ``vary`` (of :data:`RUNTIME_PATHS`; the others are compiled constants), the task origin
    (``sim.q0``), the true-arm scales, the force spikes (their number is fixed by the base scenario) and
    the sensor noise are inputs of the compiled Function; :meth:`run` of a scenario that differs from the
    base only at ``vary`` paths equals :func:`simulate` of it to rounding. Built once per structure (and
    cached on disk like :func:`simulate`'s loops).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The base scenario.
    controller : str
        A key of :data:`fxtsym.laws.registry.REGISTRY`.
    vary : tuple of str
        Paths (of :data:`RUNTIME_PATHS`) that runs may change.
    **sim_kw
        ``integrator`` (``"rk"`` only), ``control``, ``options``, ``n_sub``, ``compile``, ``allow_infeasible``,
        ``check_sampling`` as for :func:`simulate` (the rate is checked once, here, at the base scenario).

    Raises
    ------
    ConfigError
        A path of ``vary`` that is not a runtime path, or an argument :func:`simulate` refuses.
    """

    def __init__(self, scenario: Scenario, controller: str, vary: tuple = (), **sim_kw):
        scenario = scenario or paper_scenario()
        vary = tuple(vary)
        bad = [p for p in vary if p not in RUNTIME_PATHS]
        if bad:
            raise ConfigError([f"vary: {p!r} is not a runtime path (one of {', '.join(RUNTIME_PATHS)}); "
                               "changing it needs another simulator" for p in bad])
        unknown = set(sim_kw) - {"integrator", "control", "options", "n_sub", "compile", "allow_infeasible",
                                 "check_sampling"}
        if unknown:
            raise ConfigError([f"ParametricSimulator: unknown option(s) {sorted(unknown)}"])
        if sim_kw.get("integrator", "rk") != "rk":
            raise ConfigError(["ParametricSimulator: integrator must be 'rk' (the compiled fixed-step loop)"])
        options = sim_kw.get("options") or scenario.controller
        problems = validate(controller, scenario, options)
        if scenario.readings.x0 == "printed":
            problems.append("readings.x0='printed' does not run (see fxtsym.simulate)")
        if problems:
            raise ConfigError(problems)
        self.base, self.controller, self.vary, self.options = scenario, controller, vary, options
        self.control = sim_kw.get("control") or scenario.sim.control
        self.allow_infeasible = bool(sim_kw.get("allow_infeasible", False))
        self.compile = sim_kw.get("compile", "auto")
        self.n_sub = sim_kw.get("n_sub")
        # the gains not in vary are compiled constants (a loop as fast as simulate()'s); the rest are inputs
        gains = tuple(p.split(".")[1] for p in vary if p.startswith(("gains.", "nn.")))
        fixed_gains = tuple(p for p in RUNTIME_PATHS if p.startswith(("gains.", "nn.")) and p not in vary)
        struct = _structure(scenario, tuple(p for p in RUNTIME_PATHS if p not in fixed_gains))
        self.key, self.entry = _entry(scenario, controller, options, mode="runtime", integrator="rk",
                                      control=self.control, dt=None, t_final=None, n_sub=self.n_sub,
                                      compile=self.compile, abstol=1e-10, reltol=1e-9, struct_key=struct,
                                      runtime_gains=gains)
        e = self.entry
        self._layout = _param_layout(e.info.n, e.info.m, len(scenario.perturbation.spikes))
        self._feas = _Feasibility(scenario, e.info.m, e.kin, e.info.k_c_design, e.bound, e.sim.N * e.sim.dt, e.sim.dt,
                                  self.allow_infeasible)
        # issue 18: the rate checked once per built loop, at the base scenario (a campaign warns once per
        # structure, i.e. per controller, not per run)
        from fxtsym.sim._sampling import warn

        #: the :class:`fxtsym.sim.SamplingCheck` of the base scenario's initial state (kept in the disk entry)
        self.sampling = _sampling_verdict(self.key, e, _initial_state(scenario, e.info.xa0, e.info.n_W),
                                          controller=controller, control=self.control, integrator="rk")
        if sim_kw.get("check_sampling", True):
            warn(self.sampling, stacklevel=3)

    @property
    def build_s(self) -> float:
        """Time to build (and compile) the loop [s] (0 when it came from the disk cache)."""
        return self.entry.sim.build_s

    def check(self, scenario: Scenario) -> list:
        """Why ``scenario`` cannot run on this simulator (other paths than ``vary``, or :func:`check_feasible`).

        Parameters
        ----------
        scenario : fxtsym.config.Scenario

        Returns
        -------
        list of str
        """
        out = [f"{p}: differs from the base scenario but is not in vary = {list(self.vary)}"
               for p in _differences(self.base, scenario) if p not in self.vary]
        if out:
            return out
        ns, nb = len(scenario.perturbation.spikes), len(self.base.perturbation.spikes)
        if ns != nb:
            return [f"perturbation.spikes: {ns} spikes, the simulator was built for {nb} (the count is fixed)"]
        p = scenario.perturbation
        q_true = np.asarray(scenario.sim.q0) + np.asarray(p.per_joint("q0_offset", scenario.n))
        return self._feas.problems(scenario.sim.q0, self._origin(scenario), p.spikes, q_true)

    def _origin(self, scenario: Scenario) -> tuple:
        if scenario.readings.x0 != "origin_at_q0" or scenario.plant.urdf:
            return (0.0, 0.0)
        if not hasattr(self, "_origin_cache") or self._origin_cache[0] != scenario.sim.q0:
            pos = np.asarray(self.entry.kin(np.asarray(scenario.sim.q0, dtype=float))[0]).ravel()[:2]
            self._origin_cache = (scenario.sim.q0, tuple(float(v) for v in pos))
        return self._origin_cache[1]

    def run(self, scenario: Scenario) -> SimResult:
        """Simulate ``scenario`` (the base with other values at ``vary`` paths) on the compiled loop.

        Parameters
        ----------
        scenario : fxtsym.config.Scenario

        Returns
        -------
        SimResult
            As :func:`simulate` of ``scenario`` (equal to rounding), with ``meta["parametric"] = True``.

        Raises
        ------
        ConfigError
            ``scenario`` differs from the base elsewhere than at ``vary``, or is infeasible.
        SimulationError
            As :func:`simulate`.
        """
        problems = self.check(scenario)
        if problems:
            raise ConfigError(problems)
        e = self.entry
        sim = e.sim
        origin = self._origin(scenario)
        P = _param_vector(scenario, self._layout, origin)
        X0 = _initial_state(scenario, e.info.xa0, e.info.n_W)
        noise = sensor_noise(scenario, sim.N)
        Xs, Ls, wall, failure = sim.simulate(X0, P=P, noise=noise)
        return _finish(e.info, scenario, self.options, sim, Xs, Ls, wall, failure, integrator="rk",
                       control=self.control, abstol=1e-10, reltol=1e-9, allow_infeasible=self.allow_infeasible,
                       extra_meta={"parametric": True})




def simulator_for(scenario: Scenario, controller: str, vary: tuple = (), **sim_kw) -> ParametricSimulator:
    """A :class:`ParametricSimulator`, cached in the process by the scenario without its ``vary`` paths.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
    vary : tuple of str
    **sim_kw
        As for :class:`ParametricSimulator`.

    Returns
    -------
    ParametricSimulator
        One whose base may differ from ``scenario`` at ``vary`` paths (its runs take every value from the
        scenario given to :meth:`ParametricSimulator.run`).
    """
    scenario = scenario or paper_scenario()
    key = (_structure(scenario, tuple(vary)), controller, tuple(sorted(vary)),
           tuple(sorted((k, repr(v)) for k, v in sim_kw.items())))
    ps = _SIMULATORS.get(key)
    if ps is None:
        ps = _SIMULATORS[key] = ParametricSimulator(scenario, controller, tuple(vary), **sim_kw)
    return ps
