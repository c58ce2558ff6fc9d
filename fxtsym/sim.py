"""Closed-loop simulation of the arm (eq1), the admittance reference (eq10) and a controller.

State ``X = [q (n), dq (n), x_r (n), dx_r (n), W (n l)]`` (``W`` empty for
model-based controllers); sample grid ``t_k = k dt``, ``k = 0..N``.

Control modes
-------------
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
``n_sub`` steps per sample), expanded to SX, iterated by ``mapaccum`` and, when
a C compiler is available, code-generated and compiled once (cached by the hash
of the generated source; see :func:`fxtsym.codegen.jit`). ``"cvodes"``: SUNDIALS CVODES
(BDF, ``abstol``/``reltol``), one integrator call per sample (restarted at
each sample: exact for ZOH, whose right-hand side jumps there), iterated by
``mapaccum`` over chunks of samples so that a solver failure is located to
its sample.

Logged signals are the controller outputs at the sample times (for ZOH: the
values applied over the following interval). A non-finite value stops the
run with a :class:`SimulationError` carrying the time, the state and the
trajectory up to there; leaving the constraint set ``|x_i| < k_c_i(t)`` is
reported (``SimResult.summary()["left_constraints"]``), never hidden.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import casadi as ca
import numpy as np

from fxtsym.admittance import admittance_function, human_force, reference_trajectory
from fxtsym.codegen import compiler_available, jit
from fxtsym.config import ConfigError, ControllerSettings, Scenario, paper_scenario
from fxtsym.controllers import Controller, build_controller
from fxtsym.results import RMSE_ERROR, SimResult, SimulationError

__all__ = ["SimResult", "SimulationError", "RMSE_ERROR", "simulate", "build_simulator", "Simulator", "INTEGRATORS",
           "CONTROL_MODES", "LOGGED", "check_feasible", "result_from_log"]

INTEGRATORS = ("rk", "cvodes")
CONTROL_MODES = ("zoh", "continuous")

#: logged controller outputs (name -> per-axis?) in SimResult order
LOGGED = ("x", "dx", "x_r", "dx_r", "x_d", "bound", "k_c", "u", "tau", "z1", "z2", "alpha", "dalpha",
          "V1", "V2", "V3", "lower", "upper")

# ----------------------------------------------------------------------------- the simulator

def check_feasible(ctrl: Controller, t_final: float, dt: float, *, allow_infeasible: bool = False) -> list:
    """Problems with the initial state, the bound and the reference (checked on the sample grid).

    * ``lower_i(t) < upper_i(t)`` for all samples (for (kc): ``k_c_i(t) > 0``; a bound ``<= 0`` is
      refused unless ``allow_infeasible``, for the literal reading of (kc): then ``|k_c|`` is used below);
    * ``J(q0)`` of full row rank;
    * ``lower_i(0) < x_i(0) < upper_i(0)`` (and inside the IBLF's constant bound);
    * ``lower_i(t) < x_r_i(t) < upper_i(t)`` along the admittance reference (eq10) (RK4 of (eq10) alone).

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
    sc = ctrl.scenario
    out = []
    m = ctrl.m
    grid = np.arange(int(round(t_final / dt)) + 1) * dt
    lo, hi = (np.asarray(v).T for v in ctrl.bound.map(grid.size)(grid.reshape(1, -1)))
    bad = np.argwhere(~(hi - lo > 0))
    if bad.size:
        k, i = bad[0]
        if sc.constraints.asymmetric:
            out.append(f"[constraints] axis {i + 1}: lower({grid[k]:g}) = {lo[k, i]:.4g} must be < "
                       f"upper = {hi[k, i]:.4g}")
        else:
            msg = (f"[constraints] axis {i + 1}: bound k_c{i + 1}(t={grid[k]:g}) = {hi[k, i]:.4g} must be > 0 "
                   f"(readings.kc_sign={sc.readings.kc_sign!r}: |x_{i + 1}| <= k_c{i + 1} is then empty)")
            if not allow_infeasible:
                out.append(msg)
            hi = np.abs(hi)
            lo = -hi
    tf = ctrl.task.function()
    q0, dq0 = np.asarray(sc.sim.q0), np.asarray(sc.sim.dq0)
    J0 = np.asarray(tf(q0, dq0)[2])
    sv = np.linalg.svd(J0, compute_uv=False)
    if sv.min() < 1e-6 * max(sv.max(), 1e-300):
        out.append(f"[sim] q0 = {[float(v) for v in q0]}: the Jacobian is singular (singular values {sv.round(9).tolist()}); "
                   "(eq4) needs J of full rank")
    x0 = np.asarray(tf(q0, dq0)[0]).ravel()
    kdes = ctrl.k_c_design
    if kdes is not None:
        klo, khi = (np.asarray(kdes[0]), np.asarray(kdes[1])) if sc.constraints.asymmetric else \
            (-np.abs(kdes), np.abs(kdes))
    for i in range(m):
        if not lo[0, i] < x0[i] < hi[0, i]:
            out.append(f"[sim] q0: initial state outside the constraint set: x{i + 1}(0) = {x0[i]:.4g} must be in "
                       f"({lo[0, i]:.4g}, {hi[0, i]:.4g})")
        if kdes is not None and not klo[i] < x0[i] < khi[i]:
            out.append(f"[sim] q0: x{i + 1}(0) = {x0[i]:.4g} must be inside the IBLF bound ({klo[i]:.4g}, {khi[i]:.4g})")
    _, xr, _ = reference_trajectory(sc, t_final, dt, m)
    for i in range(m):
        over = np.flatnonzero(~((lo[:, i] < xr[:, i]) & (xr[:, i] < hi[:, i])))
        if over.size:
            k = over[0]
            out.append(f"[constraints] axis {i + 1}: the bound crosses the reference: x_r{i + 1}(t={grid[k]:g}) = "
                       f"{xr[k, i]:.4g} is not in ({lo[k, i]:.4g}, {hi[k, i]:.4g})")
        if kdes is not None:
            over = np.flatnonzero(~((klo[i] < xr[:, i]) & (xr[:, i] < khi[i])))
            if over.size:
                out.append(f"[controller] iblf_bound axis {i + 1}: x_r{i + 1}(t={grid[over[0]]:g}) = "
                           f"{xr[over[0], i]:.4g} is outside the IBLF bound ({klo[i]:.4g}, {khi[i]:.4g})")
    return out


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
    """``log(X, t)``: the :data:`LOGGED` controller outputs."""
    run: object
    """The ``mapaccum`` loop (compiled where a compiler exists), or a cache of them for CVODES."""
    compiled: bool
    """Whether :attr:`run` is compiled C."""
    build_s: float
    """Time to build (and compile) [s]."""
    nx: int
    """Closed-loop state size ``2 n + 2 m + n_W``."""
    log_sizes: dict
    """Size of each logged output."""
    chunk: int = 0
    """Samples per CVODES call (0: the whole ``mapaccum``)."""
    abstol: float = 1e-10
    """CVODES absolute tolerance."""
    reltol: float = 1e-9
    """CVODES relative tolerance."""

    def simulate(self, X0: np.ndarray | None = None) -> tuple:
        """Run the loop from ``X0``.

        Parameters
        ----------
        X0 : numpy.ndarray, optional
            Initial state (default :meth:`fxtsym.controllers.Controller.initial_state`).

        Returns
        -------
        tuple
            ``(X (N+1, nx), L (N+1, nlog), wall_s, failure)``; ``failure`` = (k, message) or None.
        """
        X0 = self.ctrl.initial_state() if X0 is None else np.asarray(X0, dtype=float)
        t0 = time.perf_counter()
        grid = np.arange(self.N + 1) * self.dt
        failure = None
        if self.chunk == 0:
            # numpy buffers in and out: converting the DM results costs more than the loop itself
            buf, evaluate = self.run.buffer()
            x0 = np.ascontiguousarray(X0, dtype=float)
            tg = np.ascontiguousarray(grid[:-1])
            Xo = np.empty((self.N, self.nx))  # C-order (N, nx) = column-major (nx, N)
            Lo = np.empty((self.N, self.run.size1_out(1)))
            buf.set_arg(0, memoryview(x0))
            buf.set_arg(1, memoryview(tg))
            buf.set_res(0, memoryview(Xo))
            buf.set_res(1, memoryview(Lo))
            evaluate()
            Xs = np.hstack([X0[:, None], Xo.T])
            Ls = Lo.T
        else:
            Xs_l, Ls_l, X = [X0[:, None]], [], X0
            for a in range(0, self.N, self.chunk):
                b = min(a + self.chunk, self.N)
                try:
                    Xc, Lc = self.run[b - a](X, grid[a:b].reshape(1, -1))
                except RuntimeError:
                    # locate the failing sample by single steps from the chunk's start
                    Xc, Lc = [], []
                    for j in range(a, b):
                        try:
                            Xj, Lj = self.run[1](X, grid[j])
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
        Lf = np.asarray(self.log(Xs[:, k_last], grid[k_last])) if np.all(np.isfinite(Xs[:, k_last])) else \
            np.full((Ls.shape[0], 1), np.nan)
        Ls = np.hstack([Ls, Lf])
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


def _log_expr(ctrl: Controller, X, t):
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    q, dq, xa, W = X[:n], X[n:2 * n], X[2 * n:2 * n + 2 * m], X[2 * n + 2 * m:2 * n + 2 * m + nW]
    fe = ctrl.human_force(t)
    out = ctrl.step(t=t, q=q, dq=dq, fe=fe, xa=xa, W=W)
    return out, ca.vertcat(*[out[k] for k in LOGGED]), {k: out[k].shape[0] for k in LOGGED}


def build_simulator(ctrl: Controller, *, integrator: str = "rk", control: str = "zoh", dt: float | None = None,
                    t_final: float | None = None, n_sub: int | None = None, compile: bool | str = "auto",
                    abstol: float = 1e-10, reltol: float = 1e-9, chunk: int | None = None) -> Simulator:
    """Build the closed loop of ``ctrl`` (see the module docstring); validates the arguments first.

    Parameters
    ----------
    ctrl : fxtsym.controllers.Controller
    integrator : {"rk", "cvodes"}
    control : {"zoh", "continuous"}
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
        Samples per CVODES call (default ``min(N, 200)``).

    Returns
    -------
    Simulator

    Raises
    ------
    ConfigError
        Naming every bad argument.
    """
    problems = []
    if integrator not in INTEGRATORS:
        problems.append(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    if control not in CONTROL_MODES:
        problems.append(f"control must be one of {CONTROL_MODES}, got {control!r}")
    dt = float(ctrl.scenario.sim.dt if dt is None else dt)
    t_final = float(ctrl.scenario.sim.t_final if t_final is None else t_final)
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
    t_build = time.perf_counter()
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    ny = 2 * n + 2 * m  # plant and admittance state; W follows
    nx = ny + nW
    adm = admittance_function(ctrl.scenario, m)
    hf, plant = ctrl.human_force, ctrl.plant

    Xs, ts = ca.SX.sym("X", nx), ca.SX.sym("t")
    _, logv, sizes = _log_expr(ctrl, Xs, ts)
    logf = ca.Function("log", [Xs, ts], ca.cse([logv]), ["X", "t"], ["log"])

    s = ca.SX.sym("s")  # local time within the sample interval
    sym = ca.SX if integrator == "rk" else ca.MX
    if control == "zoh":
        Y, p = ca.SX.sym("Y", ny), ca.SX.sym("p", n + 1)
        tt = p[n] + s
        fe = hf(tt)
        ode = ca.vertcat(Y[n:2 * n], plant(Y[:n], Y[n:2 * n], p[:n], fe), adm(tt, Y[2 * n:], fe)[0])
        dae = {"x": Y, "p": p, "t": s, "ode": ode}
    else:
        Y, p = ca.SX.sym("Y", nx), ca.SX.sym("p", 1)
        tt = p[0] + s
        fe = hf(tt)
        o = ctrl.step(t=tt, q=Y[:n], dq=Y[n:2 * n], fe=fe, xa=Y[2 * n:ny], W=Y[ny:])
        ode = ca.vertcat(Y[n:2 * n], plant(Y[:n], Y[n:2 * n], o["tau"], fe), o["dxa"], o["dW"])
        dae = {"x": Y, "p": p, "t": s, "ode": ode}

    if integrator == "rk":
        F = ca.integrator("F", "rk", dae, 0.0, dt, {"number_of_finite_elements": n_sub, "simplify": True}).expand()
    else:
        F = ca.integrator("F", "cvodes", dae, 0.0, dt, {"abstol": abstol, "reltol": reltol,
                                                          "max_num_steps": 100000})
    X, tk = sym.sym("X", nx), sym.sym("t")
    out, logx, _ = _log_expr(ctrl, X, tk)
    if control == "zoh":
        Ynext = F(x0=X[:ny], p=ca.vertcat(out["tau"], tk))["xf"]
        Xnext = ca.vertcat(Ynext, X[ny:] + dt * out["dW"])
    else:
        Xnext = F(x0=X, p=tk)["xf"]
    outs = [Xnext, logx]
    if sym is ca.SX:
        outs = ca.cse(outs)
    step = ca.Function("fxtsym_step", [X, tk], outs, ["X", "t"], ["X_next", "log"])
    is_compiled = False
    chunk_n = 0
    if integrator == "rk":
        run = step.mapaccum("fxtsym_sim", N)
        if compile is True or (compile == "auto" and compiler_available()):
            c = jit(run)
            if c is not None:
                run, is_compiled = c, True
            elif compile is True:
                raise RuntimeError("compilation of the simulator failed (set compile=False)")
    else:
        chunk_n = chunk or min(N, 200)
        run = _Mapaccums(step)
    build_s = time.perf_counter() - t_build
    return Simulator(ctrl, integrator, control, dt, N, n_sub, logf, run, is_compiled, build_s, nx, sizes,
                     chunk_n, abstol, reltol)


def result_from_log(ctrl: Controller, Xs, Ls, grid, sizes, meta) -> SimResult:
    """A :class:`SimResult` from the closed-loop states and the logged controller outputs.

    Parameters
    ----------
    ctrl : fxtsym.controllers.Controller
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

    Returns
    -------
    SimResult
    """
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    cols, a = {}, 0
    for k in LOGGED:
        cols[k] = Ls[:, a:a + sizes[k]]
        a += sizes[k]
    fe = human_force(grid, ctrl.scenario.admittance)[:, :m]
    ny = 2 * n + 2 * m
    return SimResult(controller=ctrl.name, t=grid, q=Xs[:, :n], dq=Xs[:, n:2 * n], x=cols["x"], dx=cols["dx"],
                     x_r=cols["x_r"], dx_r=cols["dx_r"], x_d=cols["x_d"], k_c=cols["bound"],
                     k_c_design=cols["k_c"], lower=cols["lower"], upper=cols["upper"], f_e=fe, u=cols["u"],
                     tau=cols["tau"], W=Xs[:, ny:ny + nW], V1=cols["V1"][:, 0], V2=cols["V2"][:, 0],
                     V3=cols["V3"][:, 0], alpha=cols["alpha"], dalpha=cols["dalpha"], z1=cols["z1"], z2=cols["z2"],
                     meta=meta)


def simulate(scenario: Scenario | None, controller_name: str, *, integrator: str = "rk", control: str = "zoh",
             options: ControllerSettings | None = None, t_final: float | None = None, dt: float | None = None,
             n_sub: int | None = None, compile: bool | str = "auto", abstol: float = 1e-10, reltol: float = 1e-9,
             allow_infeasible: bool = False, X0=None) -> SimResult:
    """Simulate ``controller_name`` on ``scenario`` (default: the paper's Section IV).

    Every input is validated before the loop is built: controller name, readings,
    gains (the paper's conditions), options, the initial state inside the
    constraint set, a bound that is > 0 and does not cross the reference.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario or None
        Any valid scenario; ``None``: :func:`fxtsym.config.paper_scenario`.
    controller_name : str
        A key of :data:`fxtsym.registry.REGISTRY`.
    integrator : {"rk", "cvodes"}
    control : {"zoh", "continuous"}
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
        Initial closed-loop state (default ``[q0, dq0, x_d(0), dx_d(0), 0]``); not checked.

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
    if scenario.readings.x0 == "printed":
        raise ConfigError(["readings.x0='printed': Table I's x(0) = [0, 0] is the singular configuration "
                           "q2 = pi (det J = l1 l2 sin q2 = 0) and contradicts q(0); only 'from_q0' runs"])
    ctrl = build_controller(controller_name, scenario, options)
    sim = build_simulator(ctrl, integrator=integrator, control=control, dt=dt, t_final=t_final, n_sub=n_sub,
                          compile=compile, abstol=abstol, reltol=reltol)
    if X0 is None:
        problems = check_feasible(ctrl, sim.N * sim.dt, sim.dt, allow_infeasible=allow_infeasible)
        if problems:
            raise ConfigError(problems)
    Xs, Ls, wall, failure = sim.simulate(X0)
    grid = np.arange(Xs.shape[0]) * sim.dt
    meta = {"wall_s": wall, "build_s": sim.build_s, "integrator": integrator, "control": control,
            "dt": sim.dt, "n_sub": sim.n_sub if integrator == "rk" else None, "t_final": sim.N * sim.dt,
            "compiled": sim.compiled, "readings": asdict(scenario.readings),
            "options": {k: (asdict(v) if hasattr(v, "__dataclass_fields__") else v)
                        for k, v in asdict(options).items()},
            "flags": [], "nn_law": ctrl.nn_law, "theta": ctrl.theta, "k_c_design": ctrl.k_c_design}
    if integrator == "cvodes":
        meta.update(abstol=abstol, reltol=reltol)
    if allow_infeasible and scenario.readings.kc_sign == "literal":
        meta["flags"].append("kc_sign='literal': a bound is <= 0, the constraint set is empty as printed")
    res = result_from_log(ctrl, Xs, Ls, grid, sim.log_sizes, meta)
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
        raise SimulationError(f"{controller_name}: {why} at t = {grid[k]:g} s{where}; state X = "
                              f"{np.array2string(Xs[k], precision=6, max_line_width=200)}",
                              grid[k], Xs[k], res.truncated(k), left_at)
    if left_at is not None:
        meta["flags"].append(f"left the constraint set at t = {left_at:g} s")
    return res
