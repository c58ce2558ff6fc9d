"""``fxtsym simulate --backend c``: the closed loop with the controller's step replaced by its generated C.

Here, in the simulator, and not in :mod:`fxtsym.codegen`: the loop uses the export, the export never uses the
loop (no import circle between the two packages).

The export, its shared library and (``integrator="rk"``) the loop around it are cached in
``cache_dir() / "c-backend" / <key>``, keyed like the simulator cache (the fxtsym version and loop sources, the
codegen sources, CasADi, the compiler, the scenario, the law and its plugins, the loop's settings): a second
run loads them instead of exporting, compiling and building again, and nothing is written to the working
directory. An entry is published by one ``rename`` (complete or absent) and checked by the SHA-256 of its
files on load (a damaged one is rebuilt).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

__all__ = ["simulate_c", "c_cache_dir"]

_CODEGEN_HASH: list = []


def c_cache_dir() -> Path:
    """Where the C backend's exports, libraries and loops are cached: ``fxtsym.codegen.cache_dir() / "c-backend"``.

    Returns
    -------
    pathlib.Path
    """
    from fxtsym.codegen import cache_dir

    return cache_dir() / "c-backend"


def _codegen_hash() -> str:
    """SHA-256 of every file of :mod:`fxtsym.codegen` (generator, wrapper templates): they make the export."""
    if not _CODEGEN_HASH:
        root = Path(__file__).resolve().parent.parent / "codegen"
        h = hashlib.sha256()
        for f in sorted(root.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts:
                h.update(str(f.relative_to(root)).encode())
                h.update(f.read_bytes())
        _CODEGEN_HASH.append(h.hexdigest())
    return _CODEGEN_HASH[0]


def _files_ok(d: Path, files: dict) -> bool:
    from fxtsym.sim._cache import _sha256

    return all((d / f).is_file() and _sha256(d / f) == digest for f, digest in files.items())


def _library(d: Path, name: str, scenario, ctrl, cc) -> Path:
    """The compiled export in entry ``d`` (built and published there if missing or damaged)."""
    from fxtsym.codegen import CompileError, ExportError, compile_shared, export_c, prefix_of
    from fxtsym.sim._cache import _discard, _publish, _sha256

    lib = d / f"lib{prefix_of(name)}.so"
    try:
        stamp = json.loads((d / "library.json").read_text())
        if _files_ok(d, stamp["files"]):
            return lib
    except (OSError, ValueError, KeyError, TypeError):
        pass
    if d.exists():
        _discard(d)
    d.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{d.name}.", dir=d.parent))
    try:
        # the library only serves <prefix>_ctrl (the step itself): compiled schedules, every controller accepted
        export_c(name, scenario, tmp, force=True, controller=ctrl, reference="scenario", bounds="scenario")
        try:
            compile_shared(tmp, prefix_of(name), cc=cc)
        except CompileError as exc:
            raise ExportError(f"--backend c: the C compiler failed on the generated controller {name!r} "
                              f"(export kept nowhere; `fxtsym export-c --controller {name} --build` shows the "
                              f"same): {str(exc)[:2000]}") from None
        (tmp / "library.json").write_text(json.dumps({"files": {lib.name: _sha256(tmp / lib.name)}}))
        _publish(tmp, d)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return lib


def _load_loop(d: Path, scenario):
    """The cached loop of entry ``d``: ``(simulator fields, info, kin, bound, samp, sizes)`` or ``None``."""
    import casadi as ca

    from fxtsym.sim._cache import _Info, _discard

    loop = d / "loop"
    try:
        lib_stamp = json.loads((d / "library.json").read_text())
        meta = json.loads((loop / "meta.json").read_text())
        if not (_files_ok(d, lib_stamp["files"]) and _files_ok(loop, meta["files"])):
            raise ValueError("damaged")
        fns = {f: ca.Function.load(str(loop / f"{f}.casadi")) if f"{f}.casadi" in meta["files"] else None
               for f in ("run", "log", "kin", "bound", "samp")}
        if any(fns[f] is None for f in ("run", "log", "kin", "bound")):
            raise ValueError("incomplete")
        i = meta["info"]
        kd = i["k_c_design"]
        if kd is not None:
            kd = tuple(tuple(v) for v in kd) if isinstance(kd[0], list) else tuple(kd)
        info = _Info(i["name"], i["n"], i["m"], i["l"], i["n_W"], i["nn_law"], tuple(tuple(v) for v in i["theta"]),
                     kd, tuple(i["xa0"]), scenario)
        return meta, info, fns
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 -- any damage means: rebuild
        _discard(loop)
        return None


def _save_loop(d: Path, sim, info, fns: dict) -> None:
    """Publish the loop of entry ``d`` (``d/loop``, one rename); never fatal."""
    from fxtsym.sim._cache import _publish, _sha256

    tmp = None
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".loop.", dir=d))
        for f, fn in fns.items():
            if fn is not None:  # no sampling map for some plugin laws
                fn.save(str(tmp / f"{f}.casadi"))
        meta = {"files": {p.name: _sha256(p) for p in tmp.iterdir()}, "dt": sim.dt, "n_sub": sim.n_sub,
                "nx": sim.nx, "log_sizes": sim.log_sizes, "rk_chunk": sim.rk_chunk, "n_par": sim.n_par,
                "noisy": sim.noisy, "info": {k: v for k, v in dataclasses.asdict(info).items() if k != "scenario"}}
        (tmp / "meta.json").write_text(json.dumps(meta))
        _publish(tmp, d / "loop")
    except OSError:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def simulate_c(scenario=None, controller_name: str = "fxt-nn", *, build_dir=None, cc: str | None = None,
               integrator: str = "rk", control: str = "zoh", options=None, t_final: float | None = None,
               dt: float | None = None, n_sub: int | None = None, abstol: float = 1e-10, reltol: float = 1e-9,
               check_sampling: bool = False):
    """:func:`fxtsym.sim.simulate` with the controller's step replaced by its generated C.

    The exported library is loaded with ``casadi.external`` and put in place of
    :attr:`Controller.step`; :func:`fxtsym.sim.build_simulator` then builds the same closed
    loop (a CasADi integrator, the plant (eq1) and (eq10)) around it, evaluated by CasADi's
    virtual machine (``compile=False``: the loop calls into the loaded library). Without ``build_dir``
    the export, the library and (RK4) the loop are cached (:func:`c_cache_dir`, see the module docstring).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario, optional
        Default: the paper's.
    controller_name : str
        Controller (:func:`fxtsym.laws.registry.names`).
    build_dir : path, optional
        Export into this directory (see :func:`fxtsym.codegen.external_controller`) instead of the cache.
    cc : str, optional
        Compiler.
    integrator, control, t_final, dt, n_sub, abstol, reltol
        As :func:`fxtsym.sim.build_simulator`.
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.
    check_sampling : bool
        Warn (:class:`fxtsym.sim.SamplingWarning`) if the rate is too low for the loop, as
        :func:`fxtsym.sim.sampling_check` (on the cached map).

    Returns
    -------
    fxtsym.sim.SimResult
        With ``meta["backend"] = "c"`` and ``meta["cache"]`` (``"hit"``, ``"built"`` or ``"off"``).

    Raises
    ------
    fxtsym.config.ConfigError
        Infeasible initial state or reference (as :func:`fxtsym.sim.simulate`).
    fxtsym.codegen.ExportError
        No compiler (:class:`fxtsym.codegen.CompilerNotFoundError`), or the compiler failed on the export
        (the message holds its output).
    fxtsym.sim.SimulationError
        Non-finite state or output, with the partial result.
    """
    import casadi as ca

    from fxtsym import config
    from fxtsym.codegen import external_controller, find_compiler, prefix_of
    from fxtsym.codegen._build import compiler_id
    from fxtsym.codegen._functions import check_name
    from fxtsym.config._urdf import robot_key
    from fxtsym.laws.controllers import build_controller
    from fxtsym.models.task import task_origin
    from fxtsym.sim._cache import _info, _key, _structure, plugin_key
    from fxtsym.sim._feasibility import _Feasibility, _kin_function
    from fxtsym.sim._loop import Simulator, build_simulator
    from fxtsym.sim._sampling import evaluate, sampling_function, warn
    from fxtsym.sim.results import SimulationError
    from fxtsym.sim._simulate import result_from_log

    scenario = scenario if scenario is not None else config.paper_scenario()
    check_name(controller_name)
    find_compiler(cc)  # no compiler: said before any work
    t_build = time.perf_counter()
    opts = options or scenario.controller
    control = scenario.sim.control if control is None else control
    n_sub_v = (1 if control == "zoh" else 4) if n_sub is None else n_sub
    d = None
    if build_dir is None:
        key = _key("c-backend", _codegen_hash(), _structure(scenario, ()), controller_name, repr(opts), integrator,
                   control, None if dt is None else float(dt), n_sub, abstol, reltol, compiler_id(cc),
                   plugin_key(controller_name, scenario), scenario.barrier.spec, robot_key(scenario.plant))
        d = c_cache_dir() / key
    hit = _load_loop(d, scenario) if d is not None and integrator == "rk" else None
    if hit is not None:
        meta, info, fns = hit
        tf = float(scenario.sim.t_final if t_final is None else t_final)
        simulator = Simulator(info, "rk", control, meta["dt"], int(round(tf / meta["dt"])), meta["n_sub"],
                              fns["log"], fns["run"], False, 0.0, meta["nx"], meta["log_sizes"], 0, abstol, reltol,
                              meta["rk_chunk"], meta["n_par"], meta["noisy"], None)
        kin, bound, samp, ctrl_like = fns["kin"], fns["bound"], fns["samp"], info
        X0 = np.concatenate([scenario.sim.q0, scenario.sim.dq0, info.xa0, np.zeros(info.n_W)])
        cache = "hit"
    else:
        ctrl = build_controller(controller_name, scenario, options)
        if d is None:
            ext = external_controller(controller_name, scenario, build_dir, cc=cc, controller=ctrl)
        else:
            ext = ca.external(prefix_of(controller_name) + "_ctrl",
                              str(_library(d, controller_name, scenario, ctrl, cc)))
        simulator = build_simulator(dataclasses.replace(ctrl, step=ext), integrator=integrator, control=control,
                                    dt=dt, t_final=t_final, n_sub=n_sub, compile=False, abstol=abstol,
                                    reltol=reltol)
        kin, bound = _kin_function(ctrl), ctrl.bound
        samp = sampling_function(ctrl, control=control, n_sub=n_sub_v, integrator=integrator, strict=False)
        info, ctrl_like, X0 = _info(ctrl), ctrl, ctrl.initial_state()
        if d is not None and integrator == "rk":
            _save_loop(d, simulator, info, {"run": simulator.run, "log": simulator.log, "kin": kin, "bound": bound,
                                            "samp": samp})
        cache = "off" if d is None else "built"
    build_s = 0.0 if cache == "hit" else time.perf_counter() - t_build
    p = scenario.perturbation
    feas = _Feasibility(scenario, info.m, kin, info.k_c_design, bound, simulator.N * simulator.dt, simulator.dt,
                        False)
    q_true = np.asarray(scenario.sim.q0) + np.asarray(p.per_joint("q0_offset", scenario.n))
    problems = feas.problems(scenario.sim.q0, task_origin(scenario), p.spikes, q_true)
    if problems:
        raise config.ConfigError(problems)
    if check_sampling:
        from fxtsym.sim._loop import _initial_state

        warn(evaluate(samp, _initial_state(scenario, info.xa0, info.n_W), (info.n, info.m, info.n_W),
                      controller=controller_name, dt=simulator.dt, control=control, n_sub=n_sub_v,
                      integrator=integrator))
    Xs, Ls, wall, failure = simulator.simulate(X0)
    grid = np.arange(Xs.shape[0]) * simulator.dt
    meta = {"backend": "c", "cache": cache, "wall_s": wall, "build_s": build_s, "integrator": integrator,
            "control": control, "dt": simulator.dt, "t_final": simulator.N * simulator.dt, "compiled": False,
            "library": prefix_of(controller_name) + "_ctrl"}
    res = result_from_log(ctrl_like, Xs, Ls, grid, simulator.log_sizes, meta, scenario)
    finite = np.isfinite(Xs).all(axis=1) & np.isfinite(Ls).all(axis=1)
    if not finite.all() or failure is not None:
        k = int(np.flatnonzero(~finite)[0]) if not finite.all() else failure[0]
        why = failure[1] if failure is not None and finite.all() else "non-finite state or controller output"
        raise SimulationError(f"{controller_name} (C backend): {why} at t = {grid[k]:g} s", grid[k], Xs[k],
                                  res.truncated(k))
    return res
