"""Closed-loop simulation of the arm (eq1), the admittance reference (eq10) and a controller.

State ``X = [q (n), dq (n), x_r (n), dx_r (n), W (n l)]`` (``W`` empty for
model-based controllers); sample grid ``t_k = k dt``, ``k = 0..N``.

Control modes (``[sim] control``, overridden by ``simulate(control=...)``)
-------------------------------------------------------------------------
``"zoh"`` (sampled data, default 1 kHz): at ``t_k`` the controller
(:attr:`fxtsym.laws.controllers.Controller.step`) computes ``tau_k`` and ``dW_k``
from the sampled state and the measured ``f_e(t_k)``; over ``[t_k, t_k+dt)``
the plant and the admittance model are integrated with ``tau_k`` held and the
human force ``f_e(t)`` acting continuously on both, and the weights advance
by the held rate, ``W_{k+1} = W_k + dt dW_k`` (the digital adaptive law).
``"continuous"``: the controller is part of the ODE right-hand side.

Integrators
-----------
``"rk"``: CasADi's fixed-step ``integrator(..., "rk", ...)`` (classical RK4,
``n_sub`` steps per sample), expanded to SX, iterated by ``mapaccum`` over chunks of
:data:`CHUNK` samples (the last chunk padded and cut; building one 60 000-step ``mapaccum``
costs more than running it) and, when a C compiler is available, code-generated and compiled
once (see :func:`fxtsym.codegen.jit`). Between chunks Python runs: Ctrl-C stops a run within a
chunk (~ms), and a run whose state turned non-finite stops there. ``"cvodes"``: SUNDIALS CVODES
(BDF, ``abstol``/``reltol``), one integrator call per sample (restarted at
each sample: exact for ZOH, whose right-hand side jumps there), iterated by
``mapaccum`` over chunks of samples so that a solver failure is located to
its sample.

Perturbations (``[perturbation]``, :class:`fxtsym.config.Perturbation`)
---------------------------------------------------------------------
The controller is built from ``[plant]``; the simulated arm has the scaled masses and lengths
(:func:`fxtsym.models.plant.true_arm_function`), the controller sees ``q``, ``dq`` plus the sensor noise of
:func:`sensor_noise` (held over each sample), the force spikes add to ``f_e`` on the arm, on the
admittance model and in the controller's measurement, and the arm starts at the offset initial state.
With a perturbation the logged ``x``, ``dx`` are the true tip's (``fk`` of the true arm at the true
``q``, from the controller's task origin); ``z1``, ``u``, ... are what the controller computed.

Caches
------
Built loops are cached in the process (keyed by the scenario, the controller, the options and
everything :func:`build_simulator` takes) and on disk (compiled loops only: ``cache_dir()/sim/<key>``,
keyed besides by the fxtsym version, the hash of fxtsym's sources, the CasADi version, the compiler
and its flags). A corrupt entry is rebuilt. :func:`clear_cache` empties both.

One compiled loop for many runs
-------------------------------
:class:`ParametricSimulator` builds a loop whose varied gains (of :data:`RUNTIME_PATHS`), task origin,
true-arm scales, spike parameters and noise are inputs of the compiled Function: a campaign changes them
without a rebuild (:func:`simulator_for` caches one per structure). The gains it does not vary stay
compiled constants, so its loop costs what :func:`simulate`'s does.

Logged signals are the controller outputs at the sample times (for ZOH: the
values applied over the following interval). A non-finite value stops the
run with a :class:`SimulationError` carrying the time, the state and the
trajectory up to there; leaving the constraint set ``|x_i| < k_c_i(t)`` is
reported (``SimResult.summary()["left_constraints"]``), never hidden.

Modules (each small enough to read at once; every public name is re-exported here):

* :mod:`._common`: the constants (:data:`INTEGRATORS`, :data:`CONTROL_MODES`, :data:`CHUNK`,
  :data:`LOGGED`, :data:`RUNTIME_PATHS`);
* :mod:`._loop`: the step, the chunked loop, :func:`build_simulator`, :class:`Simulator`, :func:`sensor_noise`;
* :mod:`._feasibility`: :func:`check_feasible` and its compiled twin;
* :mod:`._cache`: the in-process and on-disk caches, :func:`clear_cache`, :func:`sim_cache_dir`;
* :mod:`._simulate`: :func:`simulate`, :func:`result_from_log`;
* :mod:`._parametric`: :class:`ParametricSimulator`, :func:`simulator_for`, :func:`runtime_paths`;
* :mod:`._c_backend`: :func:`simulate_c` (``--backend c``: the loop on the generated C);
* :mod:`._sampling`: :func:`sampling_check` (is the rate high enough for the loop's fast modes? the
  linearised sample map at the initial state, before the run; :class:`SamplingWarning`).
"""
from __future__ import annotations

# Every name is imported from its module on first access (PEP 562): `fxtsym simulate` with a loop on
# disk imports what it runs, not the parametric simulator, the C backend or SymPy (issue 20).
_MODULES = {
    "fxtsym.sim.results": ("RMSE_ERROR", "SimResult", "SimulationError"),
    "fxtsym.sim._c_backend": ("simulate_c",),
    "fxtsym.sim._cache": ("clear_cache", "sim_cache_dir"),
    "fxtsym.sim._common": ("CHUNK", "CONTROL_MODES", "INTEGRATORS", "LOGGED", "RUNTIME_PATHS"),
    "fxtsym.sim._feasibility": ("check_feasible",),
    "fxtsym.sim._loop": ("Simulator", "build_simulator", "sensor_noise"),
    "fxtsym.sim._parametric": ("ParametricSimulator", "runtime_paths", "simulator_for"),
    "fxtsym.sim._sampling": ("SamplingCheck", "SamplingWarning", "sampling_check"),
    "fxtsym.sim._simulate": ("result_from_log", "simulate"),
}
_LAZY = {name: mod for mod, names in _MODULES.items() for name in names}


from fxtsym._lazy import attach  # noqa: E402

__getattr__, __dir__ = attach(__name__, _LAZY)


__all__ = ["SimResult", "SimulationError", "RMSE_ERROR", "simulate", "simulate_c", "build_simulator", "Simulator", "INTEGRATORS",
           "CONTROL_MODES", "LOGGED", "check_feasible", "result_from_log", "CHUNK", "RUNTIME_PATHS",
           "runtime_paths", "ParametricSimulator", "simulator_for", "sensor_noise", "clear_cache", "sim_cache_dir",
           "sampling_check", "SamplingCheck", "SamplingWarning"]
