"""The closed loop as a CasADi Function: the sampled or continuous step, chunked ``mapaccum``, compiled once."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from fxtsym.models.admittance import spike_force_sx, spike_parameters
from fxtsym.codegen import GENERATED_CFLAGS, compiler_available, jit
from fxtsym.config import ConfigError, Scenario
from fxtsym.laws.controllers import (RUNTIME_GAINS, RUNTIME_NN_GAINS, Controller, runtime_law,
                                runtime_values)
from fxtsym.sim._common import CHUNK, CONTROL_MODES, INTEGRATORS, LOGGED


#: compiler flags of the simulator's loop: -O1 compiles in half the time of -O2 and runs as fast (measured
#: side by side on the paper's loops: fxt build 0.59 vs 1.38 s, run 0.065 s both); neither reassociates
#: floating point, so the numbers are the same to the bit
JIT_FLAGS = ("-O1", *GENERATED_CFLAGS)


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
    ``k + offsets[i]`` of an array of ``n_steps + 1`` rows (the caller fills the others); with
    ``stop_nonfinite``, a run whose state turned non-finite ends with the chunk where it did (its last
    rows NaN).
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
    # a run that stopped ends at its stop chunk: the rows after it are never written, so never resident (a
    # 10-kHz run that stops at 14 s holds 14 s, not 60)
    end = min(done, n_steps) + 1
    for i, o in enumerate(outs):
        o[done + offsets[i]:end] = np.nan
    return [o[:end] for o in outs]


# ----------------------------------------------------------------------------- feasibility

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
    """The ``mapaccum`` over :attr:`rk_chunk` samples (compiled where a compiler exists); for CVODES a cache of
    per-sample ``mapaccum``s, or (continuous control without noise) one solve across the samples."""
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
    dae_compiled: bool = False
    """CVODES: whether the right-hand side and its Jacobian are compiled C."""

    def simulate(self, X0: np.ndarray | None = None, P=None, noise=None) -> tuple:
        """Run the loop from ``X0``.

        Parameters
        ----------
        X0 : numpy.ndarray, optional
            Initial state (default :meth:`fxtsym.laws.controllers.Controller.initial_state`).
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
            k_last = Xs.shape[0] - 1  # N, or the end of the chunk where the run stopped
            Ls[k_last] = np.asarray(self.log(Xs[k_last], grid[k_last], *extras_last)).ravel() \
                if np.all(np.isfinite(Xs[k_last])) else np.nan
            return Xs, Ls, time.perf_counter() - t0, None
        elif isinstance(self.run, _CvodesGrid):
            Pv = np.asarray(P, dtype=float).ravel() if self.n_par else np.zeros(0)
            Xs, failure = self.run.run(X0, self.N, Pv)
            Ls = self.run.logs(Xs, grid, Pv)
            return Xs.T, Ls, time.perf_counter() - t0, failure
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
                            failure = (j, _failure_message(exc, grid[j], self.dt))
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
            from fxtsym.models.task import true_arm

            self.arm = true_arm(ctrl.task)
        self.mismatch = mismatch
        if self.perturbed:
            qs, dqs, lss, o_ = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ls", n), ca.SX.sym("origin", 2)
            if ctrl.task.kind == "joint":  # the true joint angles are the task coordinates
                x = qs
            else:
                pos = self.arm(qs, dqs, ca.DM.zeros(n), ca.DM.zeros(m), ca.DM.ones(n), lss)[1]
                x = pos - o_
                if m == 3:
                    x = ca.vertcat(x, ca.sum1(qs))
            self.true_x = ca.Function("true_x", [qs, dqs, lss, o_], [x, ca.jtimes(x, qs, dqs)])
        if mode == "fixed" and self.perturbed:
            from fxtsym.models.task import task_origin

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
    ctrl : fxtsym.laws.controllers.Controller
    integrator : {"rk", "cvodes"}
    control : {"zoh", "continuous"}, optional
        Default ``[sim] control`` of the controller's scenario.
    dt, t_final : float, optional
        Default: ``[sim]`` of the controller's scenario.
    n_sub : int
        RK4 steps per sample (``"rk"``); default 1 for ZOH (tau is held: the plant alone is smooth)
        and 4 for continuous control (the fixed-time loop is stiff, ``|lambda| ~ 1e3 /s``).
    compile : bool or "auto"
        Code-generate and compile the ``mapaccum`` loop (``"rk"``), or the right-hand side with its Jacobian
        and the logged outputs (``"cvodes"``); ``"auto"``: if a compiler exists.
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
        :func:`fxtsym.laws.controllers.runtime_law`); the others are compiled constants.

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
    from fxtsym.models.admittance import admittance_function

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

    dae_compiled = False
    # continuous control: the law is in each of the 4 n_sub RK4 stages. Expanded, the loop's C repeats it that
    # often (0.45-0.65 MB, 6-12 s of gcc); the stages as calls of one compiled right-hand side give the same
    # operations in the same order (the same numbers to the bit) for a tenth of the compile time
    staged = integrator == "rk" and control == "continuous"
    if integrator == "rk":
        F = ca.integrator("F", "rk", dae, 0.0, dt, {"number_of_finite_elements": n_sub, "simplify": True})
        if not staged:
            F = F.expand()
    else:
        dae, dae_compiled = _compiled_dae(dae, compile)
        cv_opts = {"abstol": abstol, "reltol": reltol, "max_num_steps": CVODES_MAX_STEPS}
        if control == "continuous" and not nnz:  # nothing changes at the samples: one solve across them
            chunk_n = chunk or min(N, 200)
            run = _CvodesGrid(dae, cv_opts, dt, chunk_n, _compiled_log(logf) if dae_compiled else logf)
            build_s = time.perf_counter() - t_build
            return Simulator(ctrl, integrator, control, dt, N, n_sub, logf, run, False, build_s, nx, sizes,
                             chunk_n, abstol, reltol, 0, npar, False, None, dae_compiled)
        F = ca.integrator("F", "cvodes", dae, 0.0, dt, cv_opts)
    if staged:
        sym = ca.MX
    X, tk = sym.sym("X", nx), sym.sym("t")
    P, nz = sym.sym("P", npar), sym.sym("nz", nnz)
    if staged:  # the logged outputs at the sample from the same SX as the expanded step's
        logx = logf(*([X, tk] + ([P] if npar else []) + ([nz] if nnz else [])))
    else:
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
            c, lib = jit(run, JIT_FLAGS, with_path=True)
            if c is not None:
                run, is_compiled, library = c, True, str(lib)
            elif compile is True:
                raise RuntimeError("compilation of the simulator failed (set compile=False)")
    else:
        chunk_n = chunk or min(N, 200)
        run = _Mapaccums(step)
    build_s = time.perf_counter() - t_build
    return Simulator(ctrl, integrator, control, dt, N, n_sub, logf, run, is_compiled, build_s, nx, sizes,
                     chunk_n, abstol, reltol, rk_chunk, npar, bool(nnz), library, dae_compiled)


#: CVODES steps allowed per output interval (a sample) before it gives up (``CV_TOO_MUCH_WORK``): CasADi's
#: default. Where the paper's runs stop, the step size has collapsed (~1e-17 s) and any limit gives up in the
#: same sample: 1000, 10000 and 100000 gave the same runs to the bit, 10000 a tenth of the time of 100000
CVODES_MAX_STEPS = 10000


def _compiled_dae(dae: dict, compile) -> tuple:
    """The DAE with its right-hand side and Jacobian compiled (``(dae, compiled?)``).

    CVODES evaluates the right-hand side at every step and the Jacobian at every Newton setup: the
    same expressions as C instead of CasADi's virtual machine (disk-cached by :func:`fxtsym.codegen.jit`).
    """
    if not (compile is True or (compile == "auto" and compiler_available())):
        return dae, False
    ins = [dae["t"], dae["x"], dae["p"]]
    f = ca.Function("fxtsym_ode", ins, ca.cse([dae["ode"]]), ["t", "x", "p"], ["ode"])
    c = jit(f, JIT_FLAGS, extra=(f.jacobian(),))  # jac_fxtsym_ode: the derivatives CVODES asks for
    if c is None:
        if compile is True:
            raise RuntimeError("compilation of the simulator's right-hand side failed (set compile=False)")
        return dae, False
    t, x, p = (ca.MX.sym(n, v.size1()) for n, v in zip(("t", "x", "p"), ins))
    return {"x": x, "p": p, "t": t, "ode": c(t, x, p)}, True


def _compiled_log(logf: ca.Function) -> ca.Function:
    """The logged outputs as C (evaluated at every sample after the solve; the interpreter takes ~20 us each).

    Renamed: a C function named ``log`` would be libm's.
    """
    ins = logf.sx_in()
    f = ca.Function("fxtsym_log", ins, logf.call(ins), logf.name_in(), logf.name_out())
    return jit(f, JIT_FLAGS) or logf


class _CvodesGrid:
    """CVODES across the samples of a chunk (continuous control without noise: the right-hand side is smooth
    across the sample times, so the solve need not restart at each; the states are output on the sample grid).

    Called through its buffers: when CVODES gives up inside a chunk, the states of the samples it completed
    are already written, so the failing sample is known without a second solve.
    """

    def __init__(self, dae: dict, opts: dict, dt: float, chunk: int, logf: ca.Function):
        self.chunk, self.dt, self.logf = chunk, dt, logf
        self.fun = ca.integrator("F", "cvodes", dae, 0.0, [dt * (k + 1) for k in range(chunk)], opts)

    def run(self, X0, N: int, Pv) -> tuple:
        """States on the samples ``0..k`` (``k <= N``, columns) and the failure ``(k, message)`` or ``None``."""
        X = np.array(X0, dtype=float)
        Xs, failure = [X[:, None].copy()], None  # X is the solver's input buffer
        buf, evaluate = self.fun.buffer()
        out = np.empty((self.chunk, X.size))  # column-major (nx, chunk)
        p = np.empty(self.fun.size1_in(2))
        buf.set_arg(0, memoryview(X))
        buf.set_arg(2, memoryview(p))
        buf.set_res(0, memoryview(out))
        for a in range(0, N, self.chunk):
            b = min(a + self.chunk, N)
            p[0], p[1:] = a * self.dt, Pv
            out[:] = np.nan
            try:
                evaluate()
            except RuntimeError as exc:  # the last chunk runs past N: a failure there is outside the run
                done = int(np.argmax(~np.isfinite(out).all(axis=1)))
                if done < b - a:
                    failure = (a + done, _failure_message(exc, (a + done) * self.dt, self.dt))
                    b = a + done
            Xs.append(out[:b - a].T.copy())
            if failure is not None or b == a:
                break
            X[:] = out[b - a - 1]
        return np.hstack(Xs), failure

    def logs(self, Xs: np.ndarray, grid: np.ndarray, Pv) -> np.ndarray:
        """The logged outputs on the states ``Xs`` (nx, K), shape (K, nlog) (NaN where a state is not finite)."""
        K = Xs.shape[1]
        fun = self.logf.map(K)
        args = [np.ascontiguousarray(Xs.T), np.ascontiguousarray(grid[:K])]  # column-major (nx, K), (1, K)
        if len(Pv):
            args.append(np.ascontiguousarray(np.broadcast_to(np.asarray(Pv, dtype=float), (K, len(Pv)))))
        L = np.empty((K, fun.size1_out(0)))
        buf, evaluate = fun.buffer()
        for i, a in enumerate(args):
            buf.set_arg(i, memoryview(a))
        buf.set_res(0, memoryview(L))
        evaluate()
        L[~np.isfinite(Xs).all(axis=0)] = np.nan
        return L


def _failure_message(exc: Exception, t: float, dt: float) -> str:
    msg = next((ln for ln in str(exc).splitlines() if "mxstep" in ln or "CV_" in ln), str(exc).splitlines()[0])
    return f"cvodes failed on [{t:g}, {t + dt:g}] s ({msg.strip()[:160]})"


# ----------------------------------------------------------------------------- caches
