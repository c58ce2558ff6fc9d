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
of the generated source; see :func:`compiled`). ``"cvodes"``: SUNDIALS CVODES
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

import csv
import hashlib
import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import casadi as ca
import numpy as np

from fxtsym.admittance import admittance_function, human_force, reference_trajectory
from fxtsym.config import ConfigError, Scenario, Trajectory, paper_scenario
from fxtsym.controllers import Controller, ControllerOptions, build_controller

__all__ = ["SimResult", "SimulationError", "simulate", "build_simulator", "Simulator", "INTEGRATORS",
           "CONTROL_MODES", "PAPER_RMSE", "LOGGED", "three_link_scenario", "three_link_options", "compiled",
           "check_feasible"]

INTEGRATORS = ("rk", "cvodes")
CONTROL_MODES = ("zoh", "continuous")

#: Table II of the paper: RMSE per axis [m] (the printed "2.73.59e-2" read as 2.73e-2)
PAPER_RMSE = {
    "iblf": (3.74e-2, 4.68e-2), "tviblf": (3.73e-2, 4.69e-2), "fxt": (3.2e-3, 8.63e-4),
    "iblf-nn": (2.56e-2, 2.73e-2), "tviblf-nn": (2.56e-2, 2.74e-2), "fxt-nn": (6.10e-4, 7.71e-4),
}

#: logged controller outputs (name -> per-axis?) in SimResult order
LOGGED = ("x", "dx", "x_r", "dx_r", "x_d", "bound", "k_c", "u", "tau", "z1", "z2", "alpha", "dalpha",
          "V1", "V2", "V3")

RMSE_ERROR = "task-space tracking error x - x_r per axis [m], over the samples t_k"


class SimulationError(RuntimeError):
    """A run produced NaN/inf (or a solver failure).

    Attributes
    ----------
    t : float
        Sample time at which the first non-finite value appeared (or the solver failed).
    state : numpy.ndarray
        Closed-loop state ``X`` at ``t``.
    partial : SimResult or None
        The trajectory up to (excluding) ``t``.
    left_at : float or None
        First sample time with ``|x_i| >= k_c_i`` (the usual cause: the BLF's logarithms), if any.
    """

    def __init__(self, message, t, state, partial=None, left_at=None):
        super().__init__(message)
        self.t = float(t)
        self.state = np.asarray(state, dtype=float)
        self.partial = partial
        self.left_at = left_at


@dataclass
class SimResult:
    """A closed-loop trajectory on the samples ``t_k`` (arrays of shape ``(N+1, dim)``).

    ``k_c`` is the safety bound of the scenario ``|k_c(t)|`` (reading ``kc_sign``; signed for
    ``"literal"``); ``k_c_design`` is the bound the controller uses (constant for IBLF).
    ``f_e`` is the human force (fe); ``u`` the Cartesian control force, ``tau = J^T u``.
    ``V1, V2, V3`` are (s3_2), (s3_12), (s3_23) (the latter with ideal weights 0).
    """

    controller: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    x_r: np.ndarray
    dx_r: np.ndarray
    x_d: np.ndarray
    k_c: np.ndarray
    k_c_design: np.ndarray
    f_e: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    W: np.ndarray
    V1: np.ndarray
    V2: np.ndarray
    V3: np.ndarray
    alpha: np.ndarray
    dalpha: np.ndarray
    z1: np.ndarray
    z2: np.ndarray
    meta: dict = field(default_factory=dict)

    ARRAYS = ("t", "q", "dq", "x", "dx", "x_r", "dx_r", "x_d", "k_c", "k_c_design", "f_e", "u", "tau", "W",
              "V1", "V2", "V3", "alpha", "dalpha", "z1", "z2")

    def __len__(self):
        return self.t.size

    def error(self) -> np.ndarray:
        """Tracking error ``x - x_r`` (the error of the RMSE)."""
        return self.x - self.x_r

    def margin(self) -> np.ndarray:
        """Safety margin ``k_c(t) - |x|`` per axis (negative = outside the constraint set)."""
        return self.k_c - np.abs(self.x)

    def truncated(self, k: int) -> "SimResult":
        """The first ``k`` samples."""
        kw = {a: getattr(self, a)[:k] for a in self.ARRAYS}
        return replace(self, **kw)

    def summary(self, t0: float = 10.0, settle_tol: float = 5e-3) -> dict:
        """JSON-able summary: RMSE per axis (of ``x - x_r``), RMSE after ``t0``, safety margin, effort.

        ``settling_time``: the first sample time after which ``max_i |x_i - x_r_i| <= settle_tol``
        for the rest of the run (``None`` if never).
        """
        e = self.error()
        rmse = np.sqrt(np.mean(e**2, axis=0))
        after = self.t >= t0
        rmse_after = np.sqrt(np.mean(e[after] ** 2, axis=0)) if after.any() else np.full(e.shape[1], np.nan)
        marg = self.margin()
        kmin = np.unravel_index(np.argmin(marg), marg.shape)
        bad = np.flatnonzero((marg <= 0).any(axis=1))
        emax = np.abs(e).max(axis=1)
        above = np.flatnonzero(emax > settle_tol)
        if above.size == 0:
            settle = float(self.t[0])
        elif above[-1] + 1 < self.t.size:
            settle = float(self.t[above[-1] + 1])
        else:
            settle = None
        out = {
            "controller": self.controller,
            "rmse": rmse.tolist(),
            "rmse_error": RMSE_ERROR,
            "rmse_after": {"t0": t0, "values": rmse_after.tolist()},
            "min_margin": float(marg[kmin]),
            "min_margin_axis": int(kmin[1]) + 1,
            "min_margin_t": float(self.t[kmin[0]]),
            "min_margin_per_axis": marg.min(axis=0).tolist(),
            "left_constraints": bool(bad.size),
            "left_constraints_t": float(self.t[bad[0]]) if bad.size else None,
            "max_abs_u": float(np.abs(self.u).max()),
            "max_abs_u_per_axis": np.abs(self.u).max(axis=0).tolist(),
            "max_abs_tau": float(np.abs(self.tau).max()),
            "settling_time": settle,
            "settling_tol": settle_tol,
            "paper_rmse": list(PAPER_RMSE[self.controller]) if self.controller in PAPER_RMSE and e.shape[1] == 2
            else None,
        }
        out.update({k: self.meta[k] for k in ("wall_s", "build_s", "integrator", "control", "dt", "n_sub",
                                              "t_final", "compiled", "readings", "options", "flags")
                    if k in self.meta})
        return out

    def save_npz(self, path) -> Path:
        """All arrays plus ``meta`` (as JSON text) to ``path`` (``.npz``)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, controller=self.controller, meta=json.dumps(self.meta, default=str),
                            **{a: getattr(self, a) for a in self.ARRAYS})
        return path

    @classmethod
    def load_npz(cls, path) -> "SimResult":
        d = np.load(path, allow_pickle=False)
        return cls(controller=str(d["controller"]), meta=json.loads(str(d["meta"])),
                   **{a: d[a] for a in cls.ARRAYS})

    def save_csv(self, path) -> Path:
        """One row per sample; columns ``t, q1.., dq1.., x1.., ...`` (1-based axis suffixes)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols, header = [], []
        for a in self.ARRAYS:
            v = getattr(self, a)
            v = v.reshape(v.shape[0], -1)
            cols.append(v)
            header += [a] if v.shape[1] == 1 and a in ("t", "V1", "V2", "V3") else \
                [f"{a}{j + 1}" for j in range(v.shape[1])]
        data = np.hstack(cols)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(data.tolist())
        return path


# ----------------------------------------------------------------------------- compilation

def _cache_dir() -> Path:
    d = os.environ.get("FXTSYM_CACHE_DIR")
    return Path(d) if d else Path(tempfile.gettempdir()) / f"fxtsym-jit-{os.getuid()}"


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def compiled(fun: ca.Function, flags=("-O2",)) -> ca.Function | None:
    """``fun`` code-generated to C, compiled to a shared library and loaded (``None`` without a compiler).

    The library is cached under ``$FXTSYM_CACHE_DIR`` (default: a per-user temp dir)
    keyed by the SHA-256 of the generated source and the flags, so each distinct
    simulator is compiled once per machine.
    """
    cc = _compiler()
    if cc is None:
        return None
    cache = _cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        cname = f"{fun.name()}.c"
        gen = ca.CodeGenerator(cname, {"with_header": False})
        gen.add(fun)
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            gen.generate()
        finally:
            os.chdir(cwd)
        src = (Path(tmp) / cname).read_bytes()
        key = hashlib.sha256(src + " ".join(flags).encode()).hexdigest()[:24]
        lib = cache / f"{fun.name()}_{key}.so"
        if not lib.exists():
            part = cache / f".{lib.name}.{os.getpid()}.tmp"
            cmd = [cc, *flags, "-shared", "-fPIC", "-o", str(part), str(Path(tmp) / cname), "-lm"]
            proc = subprocess.run(cmd, capture_output=True, text=True)
            if proc.returncode != 0:
                return None
            os.replace(part, lib)
    return ca.external(fun.name(), str(lib))


# ----------------------------------------------------------------------------- the simulator

def three_link_scenario() -> Scenario:
    """A 3-link planar arm with task ``(x, y, phi)`` (m = n = 3) through the same code (F = 0).

    Links 0.3, 0.3, 0.2 m, masses 1.5, 1.0, 1.0 kg; ``q(0) = (pi/6, 2 pi/3, -5 pi/6)``
    (tip at (0.2, 0.3), ``phi = q1 + q2 + q3 = 0``); reading ``x0 = "origin_at_q0"``
    (task position measured from the initial tip, as for the 2-link reading of
    Table I's ``x(0) = 0``) so the wrist stays 0.12-0.48 m from the base and
    ``M_x`` well conditioned. Table I's gains on axes 1, 2; the orientation
    axis has gains scaled to its ~1/100 smaller inertia (``k3 / M_x33`` sets the
    ZOH stability limit of the fixed-time loop). Bounds (kc) plus
    ``0.5 + 0.1 cos(0.2 t)`` rad on ``phi``; human force ``a = (1, 2, 0.2)``;
    ``phi_d`` from :func:`three_link_options`.
    """
    from fxtsym.config import Admittance, Constraints, Gains, Readings, SimSettings

    g = Gains(theta1=(10, 20, 1), theta2=(0.01, 0.01, 0.01), kappa1=(5, 22, 5), k1=(5, 22, 1),
              k2=(100, 2000, 1), k3=(200, 3000, 2))
    adm = Admittance(km=(20, 20, 20), kb=(20, 20, 20), kk=(100, 100, 100), a=(1, 2, 0.2))
    con = Constraints(offset=(0.48, -0.48, 0.5), amp=(0.1, 0.1, 0.1), freq=(0.2, 0.2, 0.2),
                      phase=(-math.pi / 3, -math.pi / 2, 0.0))
    sim = SimSettings(q0=(math.pi / 6, 2 * math.pi / 3, -5 * math.pi / 6), dq0=(0, 0, 0))
    return Scenario(masses=(1.5, 1.0, 1.0), lengths=(0.3, 0.3, 0.2), gains=g, admittance=adm,
                    constraints=con, trajectory=Trajectory(), readings=Readings(x0="origin_at_q0"), sim=sim)


def three_link_options(**kw) -> ControllerOptions:
    """Options for :func:`three_link_scenario`: ``phi_d = 0.1 sin(0.5 t)`` rad."""
    from fxtsym.admittance import OrientationRef

    return ControllerOptions(orientation=OrientationRef(0.0, 0.1, 0.5), **kw)


def check_feasible(ctrl: Controller, t_final: float, dt: float, *, allow_infeasible: bool = False) -> list:
    """Problems with the initial state, the bound and the reference (checked on the sample grid).

    * ``k_c_i(t) > 0`` for all samples (a bound ``<= 0`` is refused unless
      ``allow_infeasible``, for the literal reading of (kc): then ``|k_c|`` is used below);
    * ``J(q0)`` non-singular;
    * ``|x_i(0)| < k_c_i(0)`` (and ``< `` the IBLF's constant bound);
    * ``|x_r_i(t)| < k_c_i(t)`` along the admittance reference (eq10) (RK4 of (eq10) alone).
    """
    sc = ctrl.scenario
    out = []
    n = ctrl.n
    grid = np.arange(int(round(t_final / dt)) + 1) * dt
    kb = np.asarray(ctrl.bound.map(grid.size)(grid.reshape(1, -1))[0]).T
    bad = np.argwhere(~(kb > 0))
    if bad.size:
        k, i = bad[0]
        msg = (f"constraints axis {i + 1}: bound k_c{i + 1}(t={grid[k]:g}) = {kb[k, i]:.4g} must be > 0 "
               f"(readings.kc_sign={sc.readings.kc_sign!r}: |x_{i + 1}| <= k_c{i + 1} is then empty)")
        if not allow_infeasible:
            out.append(msg)
        kb = np.abs(kb)
    tf = ctrl.task.function()
    q0, dq0 = np.asarray(sc.sim.q0), np.asarray(sc.sim.dq0)
    J0 = np.asarray(tf(q0, dq0)[2])
    if abs(np.linalg.det(J0)) < 1e-9:
        out.append(f"sim.q0 = {list(q0)}: the Jacobian is singular (det J = {np.linalg.det(J0):.3g}); "
                   "(eq4) needs a non-singular J")
    x0 = np.asarray(tf(q0, dq0)[0]).ravel()
    kdes = np.asarray(ctrl.k_c_design) if ctrl.k_c_design is not None else None
    for i in range(n):
        if not abs(x0[i]) < kb[0, i]:
            out.append(f"sim.q0: initial state outside the constraint set: |x{i + 1}(0)| = {abs(x0[i]):.4g} "
                       f"must be < k_c{i + 1}(0) = {kb[0, i]:.4g}")
        if kdes is not None and not abs(x0[i]) < abs(kdes[i]):
            out.append(f"sim.q0: |x{i + 1}(0)| = {abs(x0[i]):.4g} must be < the IBLF bound {abs(kdes[i]):.4g}")
    _, xr, _ = reference_trajectory(sc, t_final, dt, n, ctrl.options.orientation)
    for i in range(n):
        over = np.flatnonzero(~(np.abs(xr[:, i]) < kb[:, i]))
        if over.size:
            k = over[0]
            out.append(f"constraints axis {i + 1}: the bound crosses the reference: |x_r{i + 1}(t={grid[k]:g})| = "
                       f"{abs(xr[k, i]):.4g} >= k_c{i + 1} = {kb[k, i]:.4g}")
        if kdes is not None:
            over = np.flatnonzero(~(np.abs(xr[:, i]) < abs(kdes[i])))
            if over.size:
                out.append(f"options.iblf_bound axis {i + 1}: |x_r{i + 1}(t={grid[over[0]]:g})| = "
                           f"{abs(xr[over[0], i]):.4g} >= the IBLF bound {abs(kdes[i]):.4g}")
    return out


@dataclass
class Simulator:
    """A built (and possibly compiled) simulator for one controller, mode, integrator and grid."""

    ctrl: Controller
    integrator: str
    control: str
    dt: float
    N: int
    n_sub: int
    log: ca.Function
    run: object
    compiled: bool
    build_s: float
    nx: int
    log_sizes: dict
    chunk: int = 0
    abstol: float = 1e-10
    reltol: float = 1e-9

    def simulate(self, X0: np.ndarray | None = None) -> tuple:
        """``(X (N+1, nx), L (N+1, nlog), wall_s, failure)``; ``failure`` = (k, message) or None."""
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
    n, nW = ctrl.n, ctrl.n_W
    q, dq, xa, W = X[:n], X[n:2 * n], X[2 * n:4 * n], X[4 * n:4 * n + nW]
    fe = ctrl.human_force(t)
    out = ctrl.step(t=t, q=q, dq=dq, fe=fe, xa=xa, W=W)
    return out, ca.vertcat(*[out[k] for k in LOGGED]), {k: out[k].shape[0] for k in LOGGED}


def build_simulator(ctrl: Controller, *, integrator: str = "rk", control: str = "zoh", dt: float | None = None,
                    t_final: float | None = None, n_sub: int | None = None, compile: bool | str = "auto",
                    abstol: float = 1e-10, reltol: float = 1e-9, chunk: int | None = None) -> Simulator:
    """Build the closed loop of ``ctrl`` (see the module docstring); validates the arguments first.

    Parameters
    ----------
    n_sub : int
        RK4 steps per sample (``"rk"``); default 1 for ZOH (tau is held: the plant alone is smooth)
        and 4 for continuous control (the fixed-time loop is stiff, ``|lambda| ~ 1e3 /s``).
    compile : bool or "auto"
        Code-generate and compile the ``mapaccum`` loop (``"rk"`` only); ``"auto"``: if a compiler exists.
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
    n, nW = ctrl.n, ctrl.n_W
    nx = 4 * n + nW
    adm = admittance_function(ctrl.scenario, n, ctrl.options.orientation)
    hf, plant = ctrl.human_force, ctrl.plant

    Xs, ts = ca.SX.sym("X", nx), ca.SX.sym("t")
    _, logv, sizes = _log_expr(ctrl, Xs, ts)
    logf = ca.Function("log", [Xs, ts], ca.cse([logv]), ["X", "t"], ["log"])

    s = ca.SX.sym("s")  # local time within the sample interval
    sym = ca.SX if integrator == "rk" else ca.MX
    if control == "zoh":
        Y, p = ca.SX.sym("Y", 4 * n), ca.SX.sym("p", n + 1)
        tt = p[n] + s
        fe = hf(tt)
        ode = ca.vertcat(Y[n:2 * n], plant(Y[:n], Y[n:2 * n], p[:n], fe), adm(tt, Y[2 * n:], fe)[0])
        dae = {"x": Y, "p": p, "t": s, "ode": ode}
    else:
        Y, p = ca.SX.sym("Y", nx), ca.SX.sym("p", 1)
        tt = p[0] + s
        fe = hf(tt)
        o = ctrl.step(t=tt, q=Y[:n], dq=Y[n:2 * n], fe=fe, xa=Y[2 * n:4 * n], W=Y[4 * n:])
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
        Ynext = F(x0=X[:4 * n], p=ca.vertcat(out["tau"], tk))["xf"]
        Xnext = ca.vertcat(Ynext, X[4 * n:] + dt * out["dW"])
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
        if compile is True or (compile == "auto" and _compiler() is not None):
            c = compiled(run)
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


def _result(ctrl: Controller, Xs, Ls, grid, sizes, meta) -> SimResult:
    n, nW = ctrl.n, ctrl.n_W
    cols, a = {}, 0
    for k in LOGGED:
        cols[k] = Ls[:, a:a + sizes[k]]
        a += sizes[k]
    fe = human_force(grid, ctrl.scenario.admittance)[:, :n]
    return SimResult(controller=ctrl.name, t=grid, q=Xs[:, :n], dq=Xs[:, n:2 * n], x=cols["x"], dx=cols["dx"],
                     x_r=cols["x_r"], dx_r=cols["dx_r"], x_d=cols["x_d"], k_c=cols["bound"],
                     k_c_design=cols["k_c"], f_e=fe, u=cols["u"], tau=cols["tau"], W=Xs[:, 4 * n:4 * n + nW],
                     V1=cols["V1"][:, 0], V2=cols["V2"][:, 0], V3=cols["V3"][:, 0], alpha=cols["alpha"],
                     dalpha=cols["dalpha"], z1=cols["z1"], z2=cols["z2"], meta=meta)


def simulate(scenario: Scenario | None, controller_name: str, *, integrator: str = "rk", control: str = "zoh",
             options: ControllerOptions | None = None, t_final: float | None = None, dt: float | None = None,
             n_sub: int | None = None, compile: bool | str = "auto", abstol: float = 1e-10, reltol: float = 1e-9,
             allow_infeasible: bool = False, X0=None) -> SimResult:
    """Simulate ``controller_name`` on ``scenario`` (default: the paper's Section IV).

    Every input is validated before the loop is built: controller name, readings,
    gains (the paper's conditions), options, the initial state inside the
    constraint set, a bound that is > 0 and does not cross the reference.

    Parameters
    ----------
    integrator : {"rk", "cvodes"}
    control : {"zoh", "continuous"}
    t_final, dt : float
        Default: ``scenario.sim`` (60 s, 1 kHz).
    allow_infeasible : bool
        Run even if a bound is ``<= 0`` (the literal reading of (kc)); the margin is then
        measured against the signed bound and is negative.
    X0 : array, optional
        Initial closed-loop state (default ``[q0, dq0, x_d(0), dx_d(0), 0]``); not checked.

    Raises
    ------
    ConfigError
        Bad input (all problems listed).
    SimulationError
        NaN/inf or a solver failure, with the time, the state and the partial trajectory.
    """
    scenario = scenario or paper_scenario()
    options = options or ControllerOptions()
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
    res = _result(ctrl, Xs, Ls, grid, sim.log_sizes, meta)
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
