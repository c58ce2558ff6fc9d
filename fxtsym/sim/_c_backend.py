"""``fxtsym simulate --backend c``: the closed loop with the controller's step replaced by its generated C.

Here, in the simulator, and not in :mod:`fxtsym.codegen`: the loop uses the export, the export never uses the
loop (no import circle between the two packages).
"""
from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["simulate_c"]


def simulate_c(scenario=None, controller_name: str = "fxt-nn", *, build_dir=None, cc: str | None = None,
               integrator: str = "rk", control: str = "zoh", options=None, t_final: float | None = None,
               dt: float | None = None, n_sub: int | None = None, abstol: float = 1e-10, reltol: float = 1e-9):
    """:func:`fxtsym.sim.simulate` with the controller's step replaced by its generated C.

    The exported library is loaded with :func:`external_controller` and put in place of
    :attr:`Controller.step`; :func:`fxtsym.sim.build_simulator` then builds the same closed
    loop (a CasADi integrator, the plant (eq1) and (eq10)) around it, evaluated by CasADi's
    virtual machine (``compile=False``: the loop calls into the loaded library).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario, optional
        Default: the paper's.
    controller_name : str
        Controller (:func:`fxtsym.laws.registry.names`).
    build_dir : path, optional
        See :func:`external_controller`.
    cc : str, optional
        Compiler.
    integrator, control, t_final, dt, n_sub, abstol, reltol
        As :func:`fxtsym.sim.build_simulator`.
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.

    Returns
    -------
    fxtsym.sim.SimResult
        With ``meta["backend"] = "c"``.

    Raises
    ------
    fxtsym.config.ConfigError
        Infeasible initial state or reference (as :func:`fxtsym.sim.simulate`).
    fxtsym.sim.SimulationError
        Non-finite state or output, with the partial result.
    """
    from fxtsym import config
    from fxtsym.codegen import external_controller
    from fxtsym.codegen._functions import check_name
    from fxtsym.laws.controllers import build_controller
    from fxtsym.sim.results import SimulationError
    from fxtsym.sim._feasibility import check_feasible
    from fxtsym.sim._loop import build_simulator
    from fxtsym.sim._simulate import result_from_log

    scenario = scenario if scenario is not None else config.paper_scenario()
    check_name(controller_name)
    ctrl = build_controller(controller_name, scenario, options)
    ext = external_controller(controller_name, scenario, build_dir, cc=cc, controller=ctrl)
    ctrl_c = dataclasses.replace(ctrl, step=ext)
    simulator = build_simulator(ctrl_c, integrator=integrator, control=control, dt=dt, t_final=t_final,
                                    n_sub=n_sub, compile=False, abstol=abstol, reltol=reltol)
    problems = check_feasible(ctrl, simulator.N * simulator.dt, simulator.dt)
    if problems:
        raise config.ConfigError(problems)
    Xs, Ls, wall, failure = simulator.simulate()
    grid = np.arange(Xs.shape[0]) * simulator.dt
    meta = {"backend": "c", "wall_s": wall, "build_s": simulator.build_s, "integrator": integrator,
            "control": control, "dt": simulator.dt, "t_final": simulator.N * simulator.dt, "compiled": False,
            "library": ext.name()}
    res = result_from_log(ctrl, Xs, Ls, grid, simulator.log_sizes, meta)
    finite = np.isfinite(Xs).all(axis=1) & np.isfinite(Ls).all(axis=1)
    if not finite.all() or failure is not None:
        k = int(np.flatnonzero(~finite)[0]) if not finite.all() else failure[0]
        why = failure[1] if failure is not None and finite.all() else "non-finite state or controller output"
        raise SimulationError(f"{controller_name} (C backend): {why} at t = {grid[k]:g} s", grid[k], Xs[k],
                                  res.truncated(k))
    return res
