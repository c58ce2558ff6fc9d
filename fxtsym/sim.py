"""Closed-loop simulation of the arm (eq1), the admittance reference (eq10) and a controller.

State ``X = [q (n), dq (n), x_r (n), dx_r (n), W (n l)]`` (``W`` empty for
model-based controllers); sample grid ``t_k = k dt``, ``k = 0..N``.

Control modes (``[sim] control``, overridden by ``simulate(control=...)``)
-------------------------------------------------------------------------
``"zoh"`` (sampled data, default 1 kHz): at ``t_k`` the controller
(:attr:`fxtsym.controllers.Controller.step`) computes ``tau_k`` and ``dW_k``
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
(:func:`fxtsym.plant.true_arm_function`), the controller sees ``q``, ``dq`` plus the sensor noise of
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
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import tempfile
import time
from collections import OrderedDict
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import casadi as ca
import numpy as np

from fxtsym.admittance import human_force, reference_step, spike_force, spike_force_sx, spike_parameters
from fxtsym.codegen import compiler_available, jit
from fxtsym.config import TABLES, ConfigError, ControllerSettings, Scenario, paper_scenario
from fxtsym.controllers import (RUNTIME_GAINS, RUNTIME_NN_GAINS, Controller, build_controller, runtime_law,
                                runtime_values, validate)
from fxtsym.results import RMSE_ERROR, SimResult, SimulationError

__all__ = ["SimResult", "SimulationError", "RMSE_ERROR", "simulate", "build_simulator", "Simulator", "INTEGRATORS",
           "CONTROL_MODES", "LOGGED", "check_feasible", "result_from_log", "CHUNK", "RUNTIME_PATHS",
           "runtime_paths", "ParametricSimulator", "simulator_for", "sensor_noise", "clear_cache", "sim_cache_dir"]

INTEGRATORS = ("rk", "cvodes")
CONTROL_MODES = ("zoh", "continuous")
#: samples per call of the compiled ``mapaccum`` (``"rk"``)
CHUNK = 1000

#: logged controller outputs (name -> per-axis?) in SimResult order
LOGGED = ("x", "dx", "x_r", "dx_r", "x_d", "bound", "k_c", "u", "tau", "z1", "z2", "alpha", "dalpha",
          "V1", "V2", "V3", "lower", "upper")

#: the Perturbation fields (every one is a runtime path of :class:`ParametricSimulator`)
_PERT_FIELDS = ("mass_scale", "length_scale", "q_noise", "dq_noise", "spikes", "q0_offset", "dq0_offset", "seed")
#: dotted scenario paths that :class:`ParametricSimulator` takes as inputs (no rebuild)
RUNTIME_PATHS = (tuple(f"gains.{k}" for k in RUNTIME_GAINS) + tuple(f"nn.{k}" for k in RUNTIME_NN_GAINS)
                 + ("sim.q0", "sim.dq0") + tuple(f"perturbation.{k}" for k in _PERT_FIELDS))


# ----------------------------------------------------------------------------- helpers

def sensor_noise(scenario: Scenario, N: int) -> np.ndarray | None:
    """The measurement noise of ``[perturbation]`` on the samples ``t_0 .. t_N``.

    ``numpy.random.default_rng(seed).standard_normal((N + 1, 2 n))`` times ``[q_noise, dq_noise]``
    (per joint): row ``k`` is added to the measured ``[q, dq]`` at ``t_k`` and held over the sample.
    The same seed gives the same sequence in any process.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    N : int
        Samples of the run.

    Returns
    -------
    numpy.ndarray or None
        Shape ``(N + 1, 2 n)``; ``None`` without noise.
    """
    p, n = scenario.perturbation, scenario.n
    if not p.noisy:
        return None
    std = np.array(p.per_joint("q_noise", n) + p.per_joint("dq_noise", n))
    return np.random.default_rng(p.seed).standard_normal((N + 1, 2 * n)) * std


def _initial_state(scenario: Scenario, xa0, n_W: int, X0=None) -> np.ndarray:
    if X0 is not None:
        return np.asarray(X0, dtype=float)
    s, p, n = scenario.sim, scenario.perturbation, scenario.n
    q0 = np.asarray(s.q0) + np.asarray(p.per_joint("q0_offset", n))
    dq0 = np.asarray(s.dq0) + np.asarray(p.per_joint("dq0_offset", n))
    return np.concatenate([q0, dq0, np.asarray(xa0, dtype=float), np.zeros(n_W)])


def _run_chunks(fun: ca.Function, x0, n_steps: int, chunk: int, mapped: list, *, stop_nonfinite: bool,
                offsets=None) -> list:
    """Run a ``mapaccum`` over ``chunk`` steps ``ceil(n_steps / chunk)`` times through numpy buffers.

    ``mapped``: per further input an array of shape ``(n_pad, rows)`` (sliced per chunk), or
    ``("const", array (chunk, rows))`` (the same for every chunk). Output ``i`` of step ``k`` goes to row
    ``k + offsets[i]`` of an array of ``n_steps + 1`` rows (the caller fills the others); rows past a
    stop (non-finite state) are NaN.
    """
    n_chunks = -(-n_steps // chunk)
    n_pad = n_chunks * chunk
    offsets = offsets or [0] * fun.n_out()
    outs = [np.empty((n_pad + 1, fun.size1_out(i))) for i in range(fun.n_out())]
    buf, evaluate = fun.buffer()
    x = np.ascontiguousarray(x0, dtype=float)
    const = [isinstance(a, tuple) for a in mapped]
    mapped = [np.ascontiguousarray(a[1] if c else a, dtype=float) for a, c in zip(mapped, const)]
    for j, arr in enumerate(mapped):
        if const[j]:
            buf.set_arg(j + 1, memoryview(arr))
    done = n_pad
    for c in range(n_chunks):
        a = c * chunk
        buf.set_arg(0, memoryview(x))
        for j, arr in enumerate(mapped):
            if not const[j]:
                buf.set_arg(j + 1, memoryview(arr[a:a + chunk]))
        for i, o in enumerate(outs):
            buf.set_res(i, memoryview(o[a + offsets[i]:a + offsets[i] + chunk]))
        evaluate()
        x = outs[0][a + offsets[0] + chunk - 1]
        if stop_nonfinite and not np.isfinite(x).all():
            done = a + chunk
            break
    for i, o in enumerate(outs):
        o[done + offsets[i]:] = np.nan
    return [o[:n_steps + 1] for o in outs]


# ----------------------------------------------------------------------------- feasibility

class _Feasibility:
    """The checks of :func:`check_feasible`, with what does not change between runs computed once."""

    def __init__(self, scenario: Scenario, m: int, kin: ca.Function, k_c_design, bound: ca.Function,
                 t_final: float, dt: float, allow_infeasible: bool):
        sc = scenario
        self.scenario, self.m, self.kin, self.dt = sc, m, kin, dt
        self.N = int(round(t_final / dt))
        self.grid = np.arange(self.N + 1) * dt
        grid = self.grid
        self.bound_problems = []
        c = sc.constraints
        if c.asymmetric:
            lo, hi = (np.asarray(v).T for v in bound.map(grid.size)(grid.reshape(1, -1)))
        else:  # (kc) in numpy: the same formula as fxtsym.controllers.bound_sx
            raw = np.stack([o + a * np.cos(w * grid + p) for o, a, w, p in zip(c.offset, c.amp, c.freq, c.phase)], 1)
            if sc.readings.kc_sign == "abs":
                raw = raw * np.array([1.0 if o >= 0 else -1.0 for o in c.offset])
            lo, hi = -raw, raw
        bad = np.argwhere(~(hi - lo > 0))
        if bad.size:
            k, i = bad[0]
            if c.asymmetric:
                self.bound_problems.append(f"[constraints] axis {i + 1}: lower({grid[k]:g}) = {lo[k, i]:.4g} must be "
                                           f"< upper = {hi[k, i]:.4g}")
            else:
                msg = (f"[constraints] axis {i + 1}: bound k_c{i + 1}(t={grid[k]:g}) = {hi[k, i]:.4g} must be > 0 "
                       f"(readings.kc_sign={sc.readings.kc_sign!r}: |x_{i + 1}| <= k_c{i + 1} is then empty)")
                if not allow_infeasible:
                    self.bound_problems.append(msg)
                hi = np.abs(hi)
                lo = -hi
        self.lo, self.hi = lo, hi
        kdes = k_c_design
        self.kdes = None
        if kdes is not None:
            self.kdes = (np.asarray(kdes[0]), np.asarray(kdes[1])) if c.asymmetric else \
                (-np.abs(np.asarray(kdes)), np.abs(np.asarray(kdes)))
        self._ref = {}

    def reference(self, spikes) -> np.ndarray:
        """``x_r`` of (eq10) alone on the grid (RK4, 4 substeps; compiled), with the force spikes."""
        key = tuple(spikes)
        if key not in self._ref:
            self._ref = {k: v for k, v in self._ref.items() if k == ()}  # keep the unperturbed one
            self._ref[key] = _reference(self.scenario, self.N, self.dt, self.m, spikes)
        return self._ref[key]

    def problems(self, q0, origin, spikes=(), q0_true=None) -> list:
        """Messages naming the parameter and the broken condition (see :func:`check_feasible`)."""
        out = list(self.bound_problems)
        m, lo, hi, grid = self.m, self.lo, self.hi, self.grid
        q0 = np.asarray(q0, dtype=float)
        pos, J0 = (np.asarray(v) for v in self.kin(q0))
        sv = np.linalg.svd(J0, compute_uv=False)
        if sv.min() < 1e-6 * max(sv.max(), 1e-300):
            out.append(f"[sim] q0 = {[float(v) for v in q0]}: the Jacobian is singular (singular values "
                       f"{sv.round(9).tolist()}); (eq4) needs J of full rank")

        def task_x(q, p):
            x = p.ravel() - np.asarray(origin)
            return np.concatenate([x, [q.sum()]]) if m == 3 else x

        starts = [("[sim] q0", task_x(q0, pos))]
        if q0_true is not None and not np.array_equal(np.asarray(q0_true), q0):
            q1 = np.asarray(q0_true, dtype=float)
            starts.append(("[perturbation] q0_offset", task_x(q1, np.asarray(self.kin(q1)[0]))))
        for where, x0 in starts:
            for i in range(m):
                if not lo[0, i] < x0[i] < hi[0, i]:
                    out.append(f"{where}: initial state outside the constraint set: x{i + 1}(0) = {x0[i]:.4g} must be "
                               f"in ({lo[0, i]:.4g}, {hi[0, i]:.4g})")
                if self.kdes is not None and not self.kdes[0][i] < x0[i] < self.kdes[1][i]:
                    out.append(f"{where}: x{i + 1}(0) = {x0[i]:.4g} must be inside the IBLF bound "
                               f"({self.kdes[0][i]:.4g}, {self.kdes[1][i]:.4g})")
        xr = self.reference(tuple(spikes))
        for i in range(m):
            over = np.flatnonzero(~((lo[:, i] < xr[:, i]) & (xr[:, i] < hi[:, i])))
            if over.size:
                k = over[0]
                out.append(f"[constraints] axis {i + 1}: the bound crosses the reference: x_r{i + 1}(t={grid[k]:g}) = "
                           f"{xr[k, i]:.4g} is not in ({lo[k, i]:.4g}, {hi[k, i]:.4g})")
            if self.kdes is not None:
                klo, khi = self.kdes
                over = np.flatnonzero(~((klo[i] < xr[:, i]) & (xr[:, i] < khi[i])))
                if over.size:
                    out.append(f"[controller] iblf_bound axis {i + 1}: x_r{i + 1}(t={grid[over[0]]:g}) = "
                               f"{xr[over[0], i]:.4g} is outside the IBLF bound ({klo[i]:.4g}, {khi[i]:.4g})")
        return out


_REF_FUNS: dict = {}


def _reference(scenario: Scenario, N: int, dt: float, m: int, spikes) -> np.ndarray:
    """(eq10) alone by RK4 (4 substeps per sample), as :func:`fxtsym.admittance.reference_trajectory`, compiled."""
    from fxtsym.admittance import desired_sx

    key = (repr(scenario.trajectory), repr(scenario.admittance), dt, m, len(spikes))
    if key not in _REF_FUNS:
        step = reference_step(scenario, dt, m, n_spikes=len(spikes))
        ch = min(CHUNK, max(N, 1))
        run = step.mapaccum("fxtsym_ref", ch)
        c = jit(run) if compiler_available() else None
        t = ca.SX.sym("t")
        xd = desired_sx(t, scenario.trajectory, m)
        y0 = ca.Function("xa0", [t], [ca.vertcat(xd[0], xd[1])])
        _REF_FUNS[key] = (c if c is not None else run, ch, np.asarray(y0(0.0)).ravel())
    run, ch, y0 = _REF_FUNS[key]
    if N == 0:
        return y0[None, :m]
    n_pad = -(-N // ch) * ch
    grid = np.arange(n_pad) * dt
    mapped = [grid[:, None]]
    if spikes:
        mapped.append(("const", np.broadcast_to(spike_parameters(spikes, m), (ch, len(spikes) * (m + 2)))))
    (ys,) = _run_chunks(run, y0, N, ch, mapped, stop_nonfinite=False, offsets=[1])
    ys[0] = y0
    return ys[:, :m]


def _kin_function(ctrl: Controller) -> ca.Function:
    """``kin(q) -> pos, J``: the model's tip position (the function of :func:`fxtsym.task.task_origin`) and task J."""
    from fxtsym.plant import export_plant_model

    pm = export_plant_model(ctrl.task.arm)
    x = pm.fk if ctrl.task.kind == "position" else ca.vertcat(pm.fk, ca.sum1(pm.q))
    return ca.Function("kin", [pm.q], [pm.fk, ca.jacobian(x, pm.q)], ["q"], ["pos", "J"])


def check_feasible(ctrl: Controller, t_final: float, dt: float, *, allow_infeasible: bool = False) -> list:
    """Problems with the initial state, the bound and the reference (checked on the sample grid).

    * ``lower_i(t) < upper_i(t)`` for all samples (for (kc): ``k_c_i(t) > 0``; a bound ``<= 0`` is
      refused unless ``allow_infeasible``, for the literal reading of (kc): then ``|k_c|`` is used below);
    * ``J(q0)`` of full row rank;
    * ``lower_i(0) < x_i(0) < upper_i(0)`` (and inside the IBLF's constant bound), also for the
      perturbed start ``q0 + [perturbation] q0_offset``;
    * ``lower_i(t) < x_r_i(t) < upper_i(t)`` along the admittance reference (eq10) with the force spikes
      of ``[perturbation]`` (RK4 of (eq10) alone, compiled).

    Parameters
    ----------
    ctrl : fxtsym.controllers.Controller
    t_final, dt : float
        The run's duration and sample time [s].
    allow_infeasible : bool
        Accept an empty constraint set (reading ``kc_sign="literal"``).

    Returns
    -------
    list of str
        Messages naming the parameter and the broken condition.
    """
    from fxtsym.task import task_origin

    sc = ctrl.scenario
    f = _Feasibility(sc, ctrl.m, _kin_function(ctrl), ctrl.k_c_design, ctrl.bound, t_final, dt, allow_infeasible)
    p = sc.perturbation
    q_true = np.asarray(sc.sim.q0) + np.asarray(p.per_joint("q0_offset", sc.n))
    return f.problems(sc.sim.q0, task_origin(sc), p.spikes, q_true)


# ----------------------------------------------------------------------------- building the loop

@dataclass
class Simulator:
    """A built (and possibly compiled) simulator for one controller, mode, integrator and grid."""

    ctrl: Controller
    """The controller in the loop."""
    integrator: str
    """``"rk"`` or ``"cvodes"``."""
    control: str
    """``"zoh"`` or ``"continuous"``."""
    dt: float
    """Sample time [s]."""
    N: int
    """Number of samples."""
    n_sub: int
    """RK4 steps per sample."""
    log: ca.Function
    """``log(X, t[, P][, nz])``: the :data:`LOGGED` controller outputs."""
    run: object
    """The ``mapaccum`` over :attr:`rk_chunk` samples (compiled where a compiler exists), or a cache of them
    for CVODES."""
    compiled: bool
    """Whether :attr:`run` is compiled C."""
    build_s: float
    """Time to build (and compile) [s]."""
    nx: int
    """Closed-loop state size ``2 n + 2 m + n_W``."""
    log_sizes: dict
    """Size of each logged output."""
    chunk: int = 0
    """Samples per CVODES call (0 for ``"rk"``)."""
    abstol: float = 1e-10
    """CVODES absolute tolerance."""
    reltol: float = 1e-9
    """CVODES relative tolerance."""
    rk_chunk: int = CHUNK
    """Samples per call of the ``"rk"`` ``mapaccum``."""
    n_par: int = 0
    """Size of the runtime parameter input ``P`` (0: none)."""
    noisy: bool = False
    """Whether the loop takes the sensor noise input ``nz`` (``2 n`` per sample)."""
    library: str | None = None
    """The compiled library of :attr:`run`, if any."""

    def simulate(self, X0: np.ndarray | None = None, P=None, noise=None) -> tuple:
        """Run the loop from ``X0``.

        Parameters
        ----------
        X0 : numpy.ndarray, optional
            Initial state (default :meth:`fxtsym.controllers.Controller.initial_state`).
        P : array_like, optional
            The runtime parameters (:attr:`n_par` entries).
        noise : numpy.ndarray, optional
            Sensor noise, shape ``(N + 1, 2 n)`` (zeros if the loop takes noise and none is given).

        Returns
        -------
        tuple
            ``(X (N+1, nx), L (N+1, nlog), wall_s, failure)``; ``failure`` = (k, message) or None.
        """
        X0 = self.ctrl.initial_state() if X0 is None else np.asarray(X0, dtype=float)
        t0 = time.perf_counter()
        grid = np.arange(self.N + 1) * self.dt
        failure = None
        extras_last = []
        if self.noisy:
            noise = np.zeros((self.N + 1, 2 * self.ctrl.n)) if noise is None else np.asarray(noise, dtype=float)
        if self.integrator == "rk":
            ch = self.rk_chunk
            n_pad = -(-self.N // ch) * ch
            mapped = [(np.arange(n_pad) * self.dt)[:, None]]
            if self.n_par:
                Pv = np.asarray(P, dtype=float).ravel()
                mapped.append(("const", np.broadcast_to(Pv, (ch, Pv.size))))
                extras_last.append(Pv)
            if self.noisy:
                nz = np.zeros((n_pad, noise.shape[1]))
                nz[:self.N] = noise[:self.N]
                mapped.append(nz)
                extras_last.append(noise[self.N])
            Xs, Ls = _run_chunks(self.run, X0, self.N, ch, mapped, stop_nonfinite=True, offsets=[1, 0])
            Xs[0] = X0
            k_last = self.N
            Ls[k_last] = np.asarray(self.log(Xs[k_last], grid[k_last], *extras_last)).ravel() \
                if np.all(np.isfinite(Xs[k_last])) else np.nan
            return Xs, Ls, time.perf_counter() - t0, None
        else:
            extra = []
            if self.n_par:
                Pv = np.asarray(P, dtype=float).ravel()
                extra.append(np.repeat(Pv[:, None], self.N + 1, 1))
                extras_last.append(Pv)
            if self.noisy:
                extra.append(noise.T)
                extras_last.append(noise[self.N])
            Xs_l, Ls_l, X = [X0[:, None]], [], X0
            for a in range(0, self.N, self.chunk):
                b = min(a + self.chunk, self.N)
                try:
                    Xc, Lc = self.run[b - a](X, grid[a:b].reshape(1, -1), *[e[:, a:b] for e in extra])
                except RuntimeError:
                    # locate the failing sample by single steps from the chunk's start
                    Xc, Lc = [], []
                    for j in range(a, b):
                        try:
                            Xj, Lj = self.run[1](X, grid[j], *[e[:, j] for e in extra])
                        except RuntimeError as exc:
                            msg = next((ln for ln in str(exc).splitlines() if "mxstep" in ln or "CV_" in ln),
                                       str(exc).splitlines()[0])
                            failure = (j, f"{self.integrator} failed on [{grid[j]:g}, {grid[j + 1]:g}] s "
                                          f"({msg.strip()[:160]})")
                            break
                        X = np.asarray(Xj).ravel()
                        Xc.append(X)
                        Lc.append(np.asarray(Lj).ravel())
                    if Xc:
                        Xs_l.append(np.array(Xc).T)
                        Ls_l.append(np.array(Lc).T)
                    break
                Xc, Lc = np.asarray(Xc), np.asarray(Lc)
                Xs_l.append(Xc)
                Ls_l.append(Lc)
                X = Xc[:, -1]
            Xs = np.hstack(Xs_l)
            Ls = np.hstack(Ls_l) if Ls_l else np.zeros((sum(self.log_sizes.values()), 0))
        k_last = Xs.shape[1] - 1
        Lf = np.asarray(self.log(Xs[:, k_last], grid[k_last], *extras_last)) \
            if np.all(np.isfinite(Xs[:, k_last])) else np.full((Ls.shape[0], 1), np.nan)
        Ls = np.hstack([Ls, Lf.reshape(-1, 1)])
        wall = time.perf_counter() - t0
        return Xs.T, Ls.T, wall, failure


class _Mapaccums(dict):
    """``step.mapaccum(m)`` built on first use, keyed by ``m``."""

    def __init__(self, step):
        super().__init__()
        self.step = step

    def __missing__(self, m):
        self[m] = self.step.mapaccum(f"fxtsym_sim{m}", m)
        return self[m]


class _Loop:
    """What the closed loop is made of: the law, the true arm, the force, the noise and the parameters.

    ``mode="fixed"``: everything from the controller's scenario as constants (no perturbation: exactly
    :attr:`Controller.step` and :attr:`Controller.plant`); ``"runtime"``: the gains, the origin, the
    scales and the spikes are the entries of the input ``P`` (:func:`_param_layout`), noise an input.
    """

    def __init__(self, ctrl: Controller, mode: str, runtime_gains=None):
        sc, n, m = ctrl.scenario, ctrl.n, ctrl.m
        self.ctrl, self.mode = ctrl, mode
        pert = sc.perturbation
        self.n_sp = len(pert.spikes)
        self.layout = _param_layout(n, m, self.n_sp) if mode == "runtime" else {}
        self.n_par = sum(b - a for a, b in self.layout.values())
        self.noisy = mode == "runtime" or pert.noisy
        self.perturbed = mode == "runtime" or pert.active
        self.rlaw = runtime_law(ctrl, runtime_gains) if mode == "runtime" else None
        mismatch = mode == "runtime" or pert.plant_mismatch
        self.arm = None
        if mismatch or self.perturbed:
            from fxtsym.plant import true_arm_function

            self.arm = true_arm_function(ctrl.task.arm, ctrl.task.kind)
        self.mismatch = mismatch
        if self.perturbed:
            qs, dqs, lss, o_ = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ls", n), ca.SX.sym("origin", 2)
            pos = self.arm(qs, dqs, ca.DM.zeros(n), ca.DM.zeros(m), ca.DM.ones(n), lss)[1]
            x = pos - o_
            if m == 3:
                x = ca.vertcat(x, ca.sum1(qs))
            self.true_x = ca.Function("true_x", [qs, dqs, lss, o_], [x, ca.jtimes(x, qs, dqs)])
        if mode == "fixed" and self.perturbed:
            from fxtsym.task import task_origin

            self.const = dict(origin=ca.DM(list(task_origin(sc))), ms=ca.DM(list(pert.per_joint("mass_scale", n))),
                              ls=ca.DM(list(pert.per_joint("length_scale", n))),
                              sp=ca.DM(spike_parameters(pert.spikes, m)))

    def part(self, P, name):
        if self.mode == "runtime":
            a, b = self.layout[name]
            return P[a:b]
        return self.const[name]

    def force(self, t, P):
        fe = self.ctrl.human_force(t)
        if self.n_sp:
            fe = fe + spike_force_sx(t, self.part(P, "sp"), self.ctrl.m)
        return fe

    def plant(self, q, dq, tau, fe, P):
        if not self.mismatch:
            return self.ctrl.plant(q, dq, tau, fe)
        return self.arm(q, dq, tau, fe, self.part(P, "ms"), self.part(P, "ls"))[0]

    def law(self, t, q, dq, fe, xa, W, P) -> dict:
        if self.mode == "fixed":
            return self.ctrl.step(t=t, q=q, dq=dq, fe=fe, xa=xa, W=W)
        g = {f"g_{k}": self.part(P, k) for k in RUNTIME_GAINS + RUNTIME_NN_GAINS}
        return self.rlaw(t=t, q=q, dq=dq, fe=fe, xa=xa, W=W, origin=self.part(P, "origin"), **g)

    def outputs(self, X, t, P, nz):
        """The law's outputs on the state ``X`` (measured through the noise), the logged vector, the sizes."""
        ctrl = self.ctrl
        n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
        q, dq, xa, W = X[:n], X[n:2 * n], X[2 * n:2 * n + 2 * m], X[2 * n + 2 * m:2 * n + 2 * m + nW]
        fe = self.force(t, P)
        qm, dqm = (q + nz[:n], dq + nz[n:]) if nz is not None else (q, dq)
        out = self.law(t, qm, dqm, fe, xa, W, P)
        if self.perturbed:  # the true tip, from the controller's origin
            out = dict(out)
            out["x"], out["dx"] = self.true_x(q, dq, self.part(P, "ls"), self.part(P, "origin"))
        return out, ca.vertcat(*[out[k] for k in LOGGED]), {k: out[k].shape[0] for k in LOGGED}


def _param_layout(n: int, m: int, n_sp: int) -> dict:
    """Entries of the runtime input ``P``: name -> (start, stop)."""
    sizes = [(k, 1 if k in ("k4", "k5") else m) for k in RUNTIME_GAINS] + [(k, 1) for k in RUNTIME_NN_GAINS]
    sizes += [("origin", 2), ("ms", n), ("ls", n), ("sp", n_sp * (m + 2))]
    out, a = {}, 0
    for k, sz in sizes:
        out[k] = (a, a + sz)
        a += sz
    return out


def _param_vector(scenario: Scenario, layout: dict, origin) -> np.ndarray:
    n, m, p = scenario.n, scenario.m, scenario.perturbation
    vals = runtime_values(scenario)
    vals.update(origin=np.asarray(origin, dtype=float), ms=np.asarray(p.per_joint("mass_scale", n)),
                ls=np.asarray(p.per_joint("length_scale", n)), sp=spike_parameters(p.spikes, m))
    out = np.empty(max(b for _, b in layout.values()))
    for k, (a, b) in layout.items():
        out[a:b] = vals[k]
    return out


def _validate_build(scenario, integrator, control, dt, t_final, n_sub, abstol, reltol) -> tuple:
    problems = []
    if integrator not in INTEGRATORS:
        problems.append(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    if control not in CONTROL_MODES:
        problems.append(f"control must be one of {CONTROL_MODES}, got {control!r}")
    dt = float(scenario.sim.dt if dt is None else dt)
    t_final = float(scenario.sim.t_final if t_final is None else t_final)
    if not (math.isfinite(dt) and dt > 0):
        problems.append(f"dt must be > 0, got {dt}")
    elif not (math.isfinite(t_final) and t_final >= dt):
        problems.append(f"t_final must be >= dt = {dt}, got {t_final}")
    n_sub = (1 if control == "zoh" else 4) if n_sub is None else n_sub
    if not (isinstance(n_sub, int) and n_sub >= 1):
        problems.append(f"n_sub must be an integer >= 1, got {n_sub!r}")
    if not (abstol > 0 and reltol > 0):
        problems.append(f"abstol and reltol must be > 0, got {abstol}, {reltol}")
    if problems:
        raise ConfigError(problems)
    N = int(round(t_final / dt))
    if abs(N * dt - t_final) > 1e-9 * t_final:
        raise ConfigError([f"t_final = {t_final} must be a multiple of dt = {dt}"])
    return dt, t_final, n_sub, N


def build_simulator(ctrl: Controller, *, integrator: str = "rk", control: str | None = None, dt: float | None = None,
                    t_final: float | None = None, n_sub: int | None = None, compile: bool | str = "auto",
                    abstol: float = 1e-10, reltol: float = 1e-9, chunk: int | None = None,
                    mode: str = "fixed", runtime_gains=None) -> Simulator:
    """Build the closed loop of ``ctrl`` (see the module docstring); validates the arguments first.

    Parameters
    ----------
    ctrl : fxtsym.controllers.Controller
    integrator : {"rk", "cvodes"}
    control : {"zoh", "continuous"}, optional
        Default ``[sim] control`` of the controller's scenario.
    dt, t_final : float, optional
        Default: ``[sim]`` of the controller's scenario.
    n_sub : int
        RK4 steps per sample (``"rk"``); default 1 for ZOH (tau is held: the plant alone is smooth)
        and 4 for continuous control (the fixed-time loop is stiff, ``|lambda| ~ 1e3 /s``).
    compile : bool or "auto"
        Code-generate and compile the ``mapaccum`` loop (``"rk"`` only); ``"auto"``: if a compiler exists.
    abstol, reltol : float
        CVODES tolerances.
    chunk : int, optional
        Samples per CVODES call (default ``min(N, 200)``) or per ``"rk"`` ``mapaccum`` call (default
        :data:`CHUNK`).
    mode : {"fixed", "runtime"}
        ``"runtime"``: the gains, the task origin, the true-arm scales and the force spikes are the input
        ``P`` and the sensor noise the input ``nz`` (:class:`ParametricSimulator`); ``"fixed"``: constants of
        the scenario (its ``[perturbation]`` included).
    runtime_gains : iterable of str, optional
        For ``mode="runtime"``: which of the gains are inputs (default all; see
        :func:`fxtsym.controllers.runtime_law`); the others are compiled constants.

    Returns
    -------
    Simulator

    Raises
    ------
    ConfigError
        Naming every bad argument.
    """
    control = ctrl.scenario.sim.control if control is None else control
    if mode not in ("fixed", "runtime"):
        raise ConfigError([f"mode must be 'fixed' or 'runtime', got {mode!r}"])
    dt, t_final, n_sub, N = _validate_build(ctrl.scenario, integrator, control, dt, t_final, n_sub, abstol, reltol)
    t_build = time.perf_counter()
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    ny = 2 * n + 2 * m  # plant and admittance state; W follows
    nx = ny + nW
    from fxtsym.admittance import admittance_function

    adm = admittance_function(ctrl.scenario, m)
    lp = _Loop(ctrl, mode, runtime_gains)
    npar, nnz = lp.n_par, 2 * n if lp.noisy else 0

    Xs, ts = ca.SX.sym("X", nx), ca.SX.sym("t")
    Ps, nzs = ca.SX.sym("P", npar), ca.SX.sym("nz", nnz)
    _, logv, sizes = lp.outputs(Xs, ts, Ps, nzs if nnz else None)
    log_in = [Xs, ts] + ([Ps] if npar else []) + ([nzs] if nnz else [])
    log_names = ["X", "t"] + (["P"] if npar else []) + (["nz"] if nnz else [])
    logf = ca.Function("log", log_in, ca.cse([logv]), log_names, ["log"])

    s = ca.SX.sym("s")  # local time within the sample interval
    sym = ca.SX if integrator == "rk" else ca.MX
    if control == "zoh":
        Y, p = ca.SX.sym("Y", ny), ca.SX.sym("p", n + 1 + npar)
        tt = p[n] + s
        Pp = p[n + 1:]
        fe = lp.force(tt, Pp)
        ode = ca.vertcat(Y[n:2 * n], lp.plant(Y[:n], Y[n:2 * n], p[:n], fe, Pp), adm(tt, Y[2 * n:], fe)[0])
        dae = {"x": Y, "p": p, "t": s, "ode": ode}
    else:
        Y, p = ca.SX.sym("Y", nx), ca.SX.sym("p", 1 + npar + nnz)
        tt = p[0] + s
        Pp, nzp = p[1:1 + npar], (p[1 + npar:] if nnz else None)
        fe = lp.force(tt, Pp)
        qm, dqm = (Y[:n] + nzp[:n], Y[n:2 * n] + nzp[n:]) if nnz else (Y[:n], Y[n:2 * n])
        o = lp.law(tt, qm, dqm, fe, Y[2 * n:ny], Y[ny:], Pp)
        ode = ca.vertcat(Y[n:2 * n], lp.plant(Y[:n], Y[n:2 * n], o["tau"], fe, Pp), o["dxa"], o["dW"])
        dae = {"x": Y, "p": p, "t": s, "ode": ode}

    if integrator == "rk":
        F = ca.integrator("F", "rk", dae, 0.0, dt, {"number_of_finite_elements": n_sub, "simplify": True}).expand()
    else:
        F = ca.integrator("F", "cvodes", dae, 0.0, dt, {"abstol": abstol, "reltol": reltol,
                                                          "max_num_steps": 100000})
    X, tk = sym.sym("X", nx), sym.sym("t")
    P, nz = sym.sym("P", npar), sym.sym("nz", nnz)
    out, logx, _ = lp.outputs(X, tk, P, nz if nnz else None)
    if control == "zoh":
        Ynext = F(x0=X[:ny], p=ca.vertcat(out["tau"], tk, P))["xf"]
        Xnext = ca.vertcat(Ynext, X[ny:] + dt * out["dW"])
    else:
        Xnext = F(x0=X, p=ca.vertcat(tk, P, nz) if (npar or nnz) else tk)["xf"]
    outs = [Xnext, logx]
    if sym is ca.SX:
        outs = ca.cse(outs)
    ins, names = [X, tk] + ([P] if npar else []) + ([nz] if nnz else []), log_names
    step = ca.Function("fxtsym_step", ins, outs, names, ["X_next", "log"])
    is_compiled = False
    chunk_n, rk_chunk, library = 0, 0, None
    if integrator == "rk":
        rk_chunk = chunk or CHUNK  # the last chunk is padded: the loop does not depend on N
        run = step.mapaccum("fxtsym_sim" if mode == "fixed" else "fxtsym_psim", rk_chunk)
        if compile is True or (compile == "auto" and compiler_available()):
            c, lib = jit(run, with_path=True)
            if c is not None:
                run, is_compiled, library = c, True, str(lib)
            elif compile is True:
                raise RuntimeError("compilation of the simulator failed (set compile=False)")
    else:
        chunk_n = chunk or min(N, 200)
        run = _Mapaccums(step)
    build_s = time.perf_counter() - t_build
    return Simulator(ctrl, integrator, control, dt, N, n_sub, logf, run, is_compiled, build_s, nx, sizes,
                     chunk_n, abstol, reltol, rk_chunk, npar, bool(nnz), library)


# ----------------------------------------------------------------------------- caches

@dataclass
class _Info:
    """What a result needs of the controller (all of it stored in a disk-cache entry)."""

    name: str
    n: int
    m: int
    l: int
    n_W: int
    nn_law: str | None
    theta: tuple
    k_c_design: tuple | None
    xa0: tuple
    scenario: Scenario = field(repr=False, default=None)

    def initial_state(self) -> np.ndarray:
        """``X(0)`` of :attr:`scenario` (with its ``[perturbation]`` offsets).

        Returns
        -------
        numpy.ndarray
        """
        return _initial_state(self.scenario, self.xa0, self.n_W)


def _info(ctrl: Controller) -> _Info:
    return _Info(ctrl.name, ctrl.n, ctrl.m, ctrl.l, ctrl.n_W, ctrl.nn_law, ctrl.theta, ctrl.k_c_design,
                 tuple(float(v) for v in ctrl.initial_admittance()), ctrl.scenario)


@dataclass
class _Entry:
    """A built loop as the caches keep it."""

    sim: Simulator
    info: _Info
    kin: ca.Function
    bound: ca.Function
    ctrl: Controller | None = None
    feas: dict = field(default_factory=dict)


class _LRU(OrderedDict):
    """A dict that keeps its ``maxsize`` most recently used entries (built loops are megabytes each)."""

    def __init__(self, maxsize: int):
        super().__init__()
        self.maxsize = maxsize

    def get(self, key, default=None):
        if key in self:
            self.move_to_end(key)
            return self[key]
        return default

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        self.move_to_end(key)
        while len(self) > self.maxsize:
            self.popitem(last=False)


#: the built loops of this process (most recently used)
_MEMORY = _LRU(32)
_SOURCE_HASH: list = []


def sim_cache_dir() -> Path:
    """Where built simulators are cached on disk: ``fxtsym.codegen.cache_dir() / "sim"``.

    Returns
    -------
    pathlib.Path
        ``$FXTSYM_CACHE_DIR/sim`` or ``~/.cache/fxtsym/sim``.
    """
    from fxtsym.codegen import cache_dir

    return cache_dir() / "sim"


def clear_cache(disk: bool = True) -> None:
    """Forget the built simulators of this process and (``disk``) remove the on-disk cache.

    Parameters
    ----------
    disk : bool
        Also remove ``cache_dir()`` (compiled libraries and simulator entries).
    """
    from fxtsym.codegen import cache_dir

    _MEMORY.clear()
    _REF_FUNS.clear()
    _SIMULATORS.clear()
    if disk:
        shutil.rmtree(cache_dir(), ignore_errors=True)


#: what builds a loop (hashed into every disk-cache key): the modules that make the controller, the arm,
#: the admittance model and the loop, the settings, the shipped scenario and the JIT driver
_LOOP_SOURCES = ("admittance.py", "controllers.py", "design.py", "plant.py", "rbfnn.py", "registry.py", "sim.py",
                 "task.py", "blf", "config", "codegen/_build.py", "data/paper.toml")


def _source_hash() -> str:
    """SHA-256 of the sources that build a loop (:data:`_LOOP_SOURCES`): a change of them invalidates the disk cache."""
    if not _SOURCE_HASH:
        root = Path(__file__).resolve().parent
        h = hashlib.sha256()
        for rel in _LOOP_SOURCES:
            p = root / rel
            files = sorted(p.rglob("*.py")) if p.is_dir() else [p]
            for f in files:
                if f.is_file():
                    h.update(str(f.relative_to(root)).encode())
                    h.update(f.read_bytes())
        _SOURCE_HASH.append(h.hexdigest())
    return _SOURCE_HASH[0]


def _key(*parts) -> str:
    import fxtsym
    from fxtsym.codegen._build import GENERATED_CFLAGS, compiler_id

    text = json.dumps([fxtsym.__version__, _source_hash(), ca.__version__, compiler_id(), list(GENERATED_CFLAGS),
                       *[repr(p) for p in parts]])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _structure(scenario: Scenario, paths=RUNTIME_PATHS) -> tuple:
    """``scenario`` as ``(path, repr(value))`` pairs without ``paths`` (of spikes only their count is kept)."""
    out = []
    for t in TABLES:
        obj = getattr(scenario, t)
        for f in fields(obj):
            p, v = f"{t}.{f.name}", getattr(obj, f.name)
            if p == "perturbation.spikes" and p in paths:
                out.append((p, f"{len(v)} spikes"))
            elif p not in paths:
                out.append((p, repr(v)))
    return tuple(out)


def _save_entry(key: str, e: _Entry) -> None:
    """Write a disk-cache entry (compiled loops only), atomically; never fatal."""
    if not e.sim.compiled or not e.sim.library:
        return
    root = sim_cache_dir()
    try:
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
        s = e.sim
        meta = dict(integrator=s.integrator, control=s.control, dt=s.dt, N=s.N, n_sub=s.n_sub, nx=s.nx,
                    log_sizes=s.log_sizes, chunk=s.chunk, abstol=s.abstol, reltol=s.reltol, rk_chunk=s.rk_chunk,
                    n_par=s.n_par, noisy=s.noisy, library=s.library, run_name=s.run.name(),
                    info={k: v for k, v in asdict(e.info).items() if k != "scenario"},
                    feas={json.dumps(list(k)): v for k, v in e.feas.items()})
        (tmp / "meta.json").write_text(json.dumps(meta))
        s.log.save(str(tmp / "log.casadi"))
        e.kin.save(str(tmp / "kin.casadi"))
        e.bound.save(str(tmp / "bound.casadi"))
        dest = root / key
        if dest.exists():
            shutil.rmtree(dest, ignore_errors=True)
        os.replace(tmp, dest)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True) if "tmp" in locals() else None


def _load_entry(key: str, scenario: Scenario) -> _Entry | None:
    """A disk-cache entry, or ``None`` (missing, corrupt, or its library gone: the caller rebuilds)."""
    d = sim_cache_dir() / key
    if not (d / "meta.json").is_file():
        return None
    try:
        meta = json.loads((d / "meta.json").read_text())
        run = ca.external(meta["run_name"], meta["library"])
        log = ca.Function.load(str(d / "log.casadi"))
        kin = ca.Function.load(str(d / "kin.casadi"))
        bound = ca.Function.load(str(d / "bound.casadi"))
        i = meta["info"]
        kd = i["k_c_design"]
        if kd is not None:
            kd = tuple(tuple(v) for v in kd) if isinstance(kd[0], list) else tuple(kd)
        info = _Info(i["name"], i["n"], i["m"], i["l"], i["n_W"], i["nn_law"], tuple(tuple(v) for v in i["theta"]), kd,
                     tuple(i["xa0"]), scenario)
        sim = Simulator(info, meta["integrator"], meta["control"], meta["dt"], meta["N"], meta["n_sub"], log, run,
                        True, 0.0, meta["nx"], meta["log_sizes"], meta["chunk"], meta["abstol"], meta["reltol"],
                        meta["rk_chunk"], meta["n_par"], meta["noisy"], meta["library"])
        feas = {tuple(json.loads(k)): v for k, v in meta["feas"].items()}
        return _Entry(sim, info, kin, bound, None, feas)
    except Exception:  # noqa: BLE001 -- any damage means: rebuild
        shutil.rmtree(d, ignore_errors=True)
        return None


def _entry(scenario: Scenario, controller_name: str, options, *, mode: str, integrator, control, dt, t_final, n_sub,
           compile, abstol, reltol, struct_key, runtime_gains=None) -> tuple:
    """The built loop for these arguments: from the process cache, the disk cache, or built (and stored).

    The loop does not depend on the run's length (chunks of :data:`CHUNK` samples), so one entry serves
    every ``t_final``.
    """
    from dataclasses import replace

    dt_v = float(scenario.sim.dt if dt is None else dt)
    rg = None if runtime_gains is None else sorted(runtime_gains)
    key = _key(mode, struct_key, controller_name, repr(options), integrator, control, dt_v, n_sub, compile != False,  # noqa: E712
               abstol, reltol, CHUNK, rg)
    e = _MEMORY.get(key)
    if e is None and integrator == "rk" and compile is not False:
        e = _load_entry(key, scenario)
        if e is not None:
            _MEMORY[key] = e
    if e is None:
        ctrl = build_controller(controller_name, scenario, options)
        sim = build_simulator(ctrl, integrator=integrator, control=control, dt=dt, t_final=t_final, n_sub=n_sub,
                              compile=compile, abstol=abstol, reltol=reltol, mode=mode, runtime_gains=runtime_gains)
        info = _info(ctrl)
        # keep what a run needs, not the controller's symbolic graphs
        e = _Entry(replace(sim, ctrl=info), info, _kin_function(ctrl), ctrl.bound)
        _MEMORY[key] = e
        _save_entry(key, e)
    tf = float(scenario.sim.t_final if t_final is None else t_final)
    N = int(round(tf / e.sim.dt))
    if N != e.sim.N:
        e = _Entry(replace(e.sim, N=N), e.info, e.kin, e.bound, e.ctrl, e.feas)
    return key, e


def _feasibility_problems(key: str, e: _Entry, scenario: Scenario, allow_infeasible: bool) -> list:
    p = scenario.perturbation
    fk = (e.sim.N, e.sim.dt, bool(allow_infeasible), repr(scenario.sim.q0), repr(p.q0_offset), repr(p.spikes))
    if fk not in e.feas:
        from fxtsym.task import task_origin

        f = _Feasibility(scenario, e.info.m, e.kin, e.info.k_c_design, e.bound, e.sim.N * e.sim.dt, e.sim.dt,
                         allow_infeasible)
        q_true = np.asarray(scenario.sim.q0) + np.asarray(p.per_joint("q0_offset", scenario.n))
        e.feas[fk] = f.problems(scenario.sim.q0, task_origin(scenario), p.spikes, q_true)
        _save_entry(key, e)
    return e.feas[fk]


# ----------------------------------------------------------------------------- results

def result_from_log(ctrl: Controller, Xs, Ls, grid, sizes, meta, scenario: Scenario | None = None) -> SimResult:
    """A :class:`SimResult` from the closed-loop states and the logged controller outputs.

    Parameters
    ----------
    ctrl : fxtsym.controllers.Controller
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
    from fxtsym.controllers import effective_theta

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
             allow_infeasible: bool = False, X0=None) -> SimResult:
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
        A key of :data:`fxtsym.registry.REGISTRY`.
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
    if scenario.readings.x0 == "printed":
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
    Xs, Ls, wall, failure = sim.simulate(X0v, noise=noise)
    return _finish(e.info, scenario, options, sim, Xs, Ls, wall, failure, integrator=integrator, control=control,
                   abstol=abstol, reltol=reltol, allow_infeasible=allow_infeasible)


# ----------------------------------------------------------------------------- many runs, one loop

def runtime_paths(scenario: Scenario, controller: str) -> tuple:
    """The :data:`RUNTIME_PATHS` that change the run of ``controller`` (the others are accepted and inert).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
        A key of :data:`fxtsym.registry.REGISTRY`.

    Returns
    -------
    tuple of str

    Raises
    ------
    ConfigError
        Unknown controller.
    """
    from fxtsym.registry import CONTROLLERS, spec

    if controller not in CONTROLLERS:
        raise ConfigError([f"controller must be one of {', '.join(CONTROLLERS)}, got {controller!r}"])
    sp = spec(controller)
    out = ["gains.kappa1", "gains.k1"]
    if sp.fixed_time:
        out += ["gains.theta1", "gains.theta2", "gains.k2", "gains.k3"]
    if sp.nn:
        law = scenario.controller.nn_law
        law = law if law != "auto" else ("fixed_time" if sp.fixed_time else "sigma")
        out += ["gains.k4", "gains.k5", "nn.gamma"] if law == "fixed_time" else \
            ["gains.k4", "nn.sigma_gamma", "nn.sigma"]
    out += ["sim.q0", "sim.dq0"] + [f"perturbation.{k}" for k in _PERT_FIELDS]
    return tuple(out)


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
        A key of :data:`fxtsym.registry.REGISTRY`.
    vary : tuple of str
        Paths (of :data:`RUNTIME_PATHS`) that runs may change.
    **sim_kw
        ``integrator`` (``"rk"`` only), ``control``, ``options``, ``n_sub``, ``compile``, ``allow_infeasible``
        as for :func:`simulate`.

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
        unknown = set(sim_kw) - {"integrator", "control", "options", "n_sub", "compile", "allow_infeasible"}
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
        if scenario.readings.x0 != "origin_at_q0":
            return (0.0, 0.0)
        if not hasattr(self, "_origin_cache") or self._origin_cache[0] != scenario.sim.q0:
            pos = np.asarray(self.entry.kin(np.asarray(scenario.sim.q0, dtype=float))[0]).ravel()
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


_SIMULATORS = _LRU(32)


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
