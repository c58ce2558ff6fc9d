"""Built loops cached in the process and on disk, keyed by everything that changes them."""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from collections import OrderedDict
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import casadi as ca
import numpy as np

from fxtsym.config import TABLES, Scenario
from fxtsym.config._urdf import robot_key
from fxtsym.laws.controllers import (Controller, build_controller)
from fxtsym.sim._common import CHUNK, RUNTIME_PATHS
from fxtsym.sim._feasibility import _Feasibility, _REF_FUNS, _kin_function
from fxtsym.sim._loop import Simulator, _initial_state, build_simulator
from fxtsym.sim._sampling import _FUNCTIONS as _SAMPLING_FUNCTIONS, sampling_function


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
    samp_source: object = None
    """The loop's one-sample map and Jacobians (:func:`fxtsym.sim._sampling.sampling_function`; issue 18), or
    ``(file, sha256)`` of it in a disk entry: loaded on the first use of :attr:`samp` (a warm run whose
    sampling verdict is in :attr:`feas` never loads the 2 MB map)."""

    @property
    def samp(self) -> ca.Function | None:
        """The sampling map (loaded from the disk entry on first use; ``None`` for a law without one).

        Returns
        -------
        casadi.Function or None
        """
        if isinstance(self.samp_source, tuple):
            path, digest = self.samp_source
            if _sha256(path) != digest:
                raise ValueError(f"{path}: damaged")
            self.samp_source = ca.Function.load(str(path))
        return self.samp_source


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
#: the parametric simulators of this process, by structure (:func:`fxtsym.sim.simulator_for`)
_SIMULATORS = _LRU(32)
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
    _SAMPLING_FUNCTIONS.clear()
    _SIMULATORS.clear()
    if disk:
        shutil.rmtree(cache_dir(), ignore_errors=True)


#: what builds a loop (hashed into every disk-cache key): the modules that make the controller, the arm,
#: the admittance model and the loop, the settings, the shipped scenario and the JIT driver
_LOOP_SOURCES = ("models", "laws", "sim", "blf", "config", "codegen/_build.py", "data/paper.toml", "plugins.py")


def _source_hash() -> str:
    """SHA-256 of the sources that build a loop (:data:`_LOOP_SOURCES`): a change of them invalidates the disk cache."""
    if not _SOURCE_HASH:
        root = Path(__file__).resolve().parent.parent  # the fxtsym package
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


def plugin_key(controller_name: str, scenario: Scenario) -> str:
    """The hash of the plugin code a loop is built from: the law's plugin, the scenario's ``[plugins]`` and
    every plugin that registered a barrier (a plugin's constants are part of the law, not of the scenario).

    Parameters
    ----------
    controller_name : str
    scenario : fxtsym.config.Scenario

    Returns
    -------
    str
        :func:`fxtsym.plugins.fingerprint` of those plugins.
    """
    from fxtsym import plugins
    from fxtsym.laws.registry import spec

    scenario.plugins.load()
    mods = set(scenario.plugins.modules)
    sp = spec(controller_name)
    names = {sp.plugin}
    names |= {p.name for p in plugins.loaded()
              if p.ref in mods or any(r.startswith("barrier:") for r in p.registered)}
    return plugins.fingerprint(names) + _law_source_key(sp.build)


_PROCESS_NONCE: list = []


def _law_source_key(fn) -> str:
    """The hash of the file the law function is defined in (a law registered by a script, or by a module a
    plugin imports, is covered too); a law with no source file (a notebook cell, ``exec``) gets a key of this
    process only, so its disk entries are never reused by another process."""
    import inspect

    try:
        path = inspect.getsourcefile(fn)
        if path:
            return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except (TypeError, OSError):
        pass
    if not _PROCESS_NONCE:
        _PROCESS_NONCE.append(os.urandom(8).hex())
    return "process-" + _PROCESS_NONCE[0]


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
    if scenario.plant.urdf:  # the scenario names the robot; its dynamics are the file's content
        out.append(("plant.urdf#content", robot_key(scenario.plant)))
    return tuple(out)


#: the format of a disk-cache entry (an entry of another format is a miss)
_ENTRY_FORMAT = 2
#: the files of an entry besides ``meta.json`` (``samp.casadi`` only where the loop has a sampling map)
_ENTRY_FILES = ("log.casadi", "kin.casadi", "bound.casadi", "samp.casadi", "run.so")
#: loops this process built (not loaded): ``count`` and ``seconds`` (what a campaign reports per worker)
BUILDS = {"count": 0, "seconds": 0.0}


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _discard(d: Path) -> None:
    """Remove an entry: renamed away first (atomic), so that no reader meets it half-deleted."""
    trash = d.with_name(f".trash-{d.name}-{os.getpid()}-{os.urandom(4).hex()}")
    try:
        os.rename(d, trash)
    except OSError:
        return  # gone already, or replaced by another process
    shutil.rmtree(trash, ignore_errors=True)


def _publish(tmp: Path, dest: Path) -> None:
    """Move a complete entry ``tmp`` to ``dest`` in one rename; if another process published ``dest`` first
    (same key: the same loop), its entry stays and ``tmp`` is dropped."""
    try:
        os.rename(tmp, dest)  # a directory is never visible half-written
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        if not dest.is_dir():
            raise


def _save_entry(key: str, e: _Entry) -> None:
    """Write a disk-cache entry (compiled loops only), complete and atomically; never fatal.

    The entry holds everything a process needs to run the loop without building it: the compiled library
    (copied into the entry), the log, kinematics, bound and sampling Functions, the
    controller's :class:`_Info` and the SHA-256 of every file (checked on load: a damaged entry is rebuilt).
    """
    if not e.sim.compiled or not e.sim.library:
        return
    root = sim_cache_dir()
    tmp = None
    try:
        root.mkdir(parents=True, exist_ok=True)
        if (root / key / "meta.json").is_file():
            _save_feas(key, e)  # the loop is there already (another process or an earlier call)
            return
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root))
        s = e.sim
        # a copy, not a hard link: the entry does not share an inode with the library loaded in this process
        shutil.copyfile(s.library, tmp / "run.so")
        s.log.save(str(tmp / "log.casadi"))
        e.kin.save(str(tmp / "kin.casadi"))
        e.bound.save(str(tmp / "bound.casadi"))
        if e.samp is not None:  # issue 18: the sampling check's map
            e.samp.save(str(tmp / "samp.casadi"))
        files = {f: _sha256(tmp / f) for f in _ENTRY_FILES if (tmp / f).is_file()}
        meta = dict(format=_ENTRY_FORMAT, files=files, integrator=s.integrator, control=s.control, dt=s.dt, N=s.N,
                    n_sub=s.n_sub, nx=s.nx, log_sizes=s.log_sizes, chunk=s.chunk, abstol=s.abstol, reltol=s.reltol,
                    rk_chunk=s.rk_chunk, n_par=s.n_par, noisy=s.noisy, run_name=s.run.name(),
                    info={k: v for k, v in asdict(e.info).items() if k != "scenario"})
        (tmp / "meta.json").write_text(json.dumps(meta))
        (tmp / "feas.json").write_text(json.dumps(_feas_json(e)))
        _publish(tmp, root / key)
    except OSError:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _feas_json(e: _Entry) -> dict:
    return {json.dumps(list(k)): v for k, v in e.feas.items()}


def _save_feas(key: str, e: _Entry) -> None:
    """Replace the feasibility results of an entry on disk (one small file, ``os.replace``: atomic)."""
    d = sim_cache_dir() / key
    if not (d / "meta.json").is_file():
        return
    part = d / f".feas.{os.getpid()}.{os.urandom(4).hex()}.tmp"
    try:
        part.write_text(json.dumps(_feas_json(e)))
        os.replace(part, d / "feas.json")
    except OSError:
        part.unlink(missing_ok=True)


def _small_path(kind: str, key: str) -> Path:
    return sim_cache_dir().parent / f"sim-{kind}" / f"{key}.json"


def load_small(kind: str, key: str):
    """A small JSON result cached on disk beside the loops (``sim-<kind>/<key>.json``), or ``None``.

    Parameters
    ----------
    kind : str
        What it is (a directory name).
    key : str
        :func:`_key` of what it depends on.

    Returns
    -------
    object or None
        The stored value, ``None`` when missing or unreadable.
    """
    try:
        return json.loads(_small_path(kind, key).read_text())["value"]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def save_small(kind: str, key: str, value) -> None:
    """Store ``value`` (JSON-able) for :func:`load_small`, atomically (``os.replace``); never fatal.

    Parameters
    ----------
    kind : str
    key : str
    value : object
    """
    path = _small_path(kind, key)
    part = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(4).hex()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        part.write_text(json.dumps({"value": value}))
        os.replace(part, path)
    except OSError:  # an unusable cache (a file where its directory should be, read-only): the value is not kept
        with contextlib.suppress(OSError):
            part.unlink()


def _load_entry(key: str, scenario: Scenario) -> _Entry | None:
    """A disk-cache entry, or ``None`` (missing, of another format, damaged: a damaged one is removed and the
    caller rebuilds)."""
    d = sim_cache_dir() / key
    if not (d / "meta.json").is_file():
        return None
    try:
        meta = json.loads((d / "meta.json").read_text())
        files = meta["files"]
        if meta.get("format") != _ENTRY_FORMAT or "run.so" not in files or "log.casadi" not in files:
            raise ValueError("an entry of another format")
        for f, digest in files.items():  # a truncated or altered file is a rebuild, never a crash in dlopen
            if f not in _ENTRY_FILES or (f != "samp.casadi" and _sha256(d / f) != digest):  # samp: when loaded
                raise ValueError(f"{f}: damaged")
        library = str(d / "run.so")
        run = ca.external(meta["run_name"], library)
        log = ca.Function.load(str(d / "log.casadi"))
        kin = ca.Function.load(str(d / "kin.casadi"))
        bound = ca.Function.load(str(d / "bound.casadi"))
        samp = (d / "samp.casadi", files["samp.casadi"]) if "samp.casadi" in files else None
        i = meta["info"]
        kd = i["k_c_design"]
        if kd is not None:
            kd = tuple(tuple(v) for v in kd) if isinstance(kd[0], list) else tuple(kd)
        info = _Info(i["name"], i["n"], i["m"], i["l"], i["n_W"], i["nn_law"], tuple(tuple(v) for v in i["theta"]), kd,
                     tuple(i["xa0"]), scenario)
        sim = Simulator(info, meta["integrator"], meta["control"], meta["dt"], meta["N"], meta["n_sub"], log, run,
                        True, 0.0, meta["nx"], meta["log_sizes"], meta["chunk"], meta["abstol"], meta["reltol"],
                        meta["rk_chunk"], meta["n_par"], meta["noisy"], library)
        try:
            feas = {tuple(json.loads(k)): v for k, v in json.loads((d / "feas.json").read_text()).items()}
        except (OSError, ValueError):  # feasibility results are recomputed on demand
            feas = {}
        return _Entry(sim, info, kin, bound, None, feas, samp)
    except Exception:  # noqa: BLE001 -- any damage means: rebuild
        _discard(d)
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
               abstol, reltol, CHUNK, rg, plugin_key(controller_name, scenario),
               scenario.barrier.spec,  # a [barrier] name stands for the registered text: key on the text
               robot_key(scenario.plant))
    e = _MEMORY.get(key)
    if e is None and integrator == "rk" and compile is not False:
        e = _load_entry(key, scenario)
        if e is not None:
            _MEMORY[key] = e
    if e is None:
        import time

        t_build = time.perf_counter()
        ctrl = build_controller(controller_name, scenario, options)
        sim = build_simulator(ctrl, integrator=integrator, control=control, dt=dt, t_final=t_final, n_sub=n_sub,
                              compile=compile, abstol=abstol, reltol=reltol, mode=mode, runtime_gains=runtime_gains)
        info = _info(ctrl)
        # keep what a run needs, not the controller's symbolic graphs
        e = _Entry(replace(sim, ctrl=info), info, _kin_function(ctrl), ctrl.bound,
                   samp_source=sampling_function(ctrl, control=sim.control, n_sub=sim.n_sub, integrator=integrator,
                                          strict=False))
        BUILDS["count"] += 1
        BUILDS["seconds"] += time.perf_counter() - t_build
        _MEMORY[key] = e
        _save_entry(key, e)
    tf = float(scenario.sim.t_final if t_final is None else t_final)
    N = int(round(tf / e.sim.dt))
    if N != e.sim.N:
        e = _Entry(replace(e.sim, N=N), e.info, e.kin, e.bound, e.ctrl, e.feas, e.samp_source)
    return key, e


def _feasibility_problems(key: str, e: _Entry, scenario: Scenario, allow_infeasible: bool) -> list:
    p = scenario.perturbation
    fk = (e.sim.N, e.sim.dt, bool(allow_infeasible), repr(scenario.sim.q0), repr(p.q0_offset), repr(p.spikes))
    if fk not in e.feas:
        from fxtsym.models.task import task_origin

        f = _Feasibility(scenario, e.info.m, e.kin, e.info.k_c_design, e.bound, e.sim.N * e.sim.dt, e.sim.dt,
                         allow_infeasible)
        q_true = np.asarray(scenario.sim.q0) + np.asarray(p.per_joint("q0_offset", scenario.n))
        e.feas[fk] = f.problems(scenario.sim.q0, task_origin(scenario), p.spikes, q_true)
        _save_feas(key, e)
    return e.feas[fk]


def _sampling_verdict(key: str, e: _Entry, X0, *, controller: str, control: str, integrator: str):
    """:func:`fxtsym.sim._sampling.evaluate` of entry ``e`` at ``X0``, kept with the feasibility results (the
    verdict depends on the loop, ``X0`` and the rate only; a warm run then loads no sampling map)."""
    from dataclasses import asdict

    from fxtsym.sim._sampling import SamplingCheck, evaluate

    X0 = np.asarray(X0, dtype=float).ravel()
    sk = ("sampling", X0.tobytes().hex(), e.sim.dt, control, e.sim.n_sub, integrator, controller)
    if sk in e.feas:
        try:
            d = dict(e.feas[sk])
            d["excluded"] = tuple(d["excluded"])
            return SamplingCheck(**d)
        except (TypeError, KeyError):  # a verdict of another format: checked again
            pass
    check = evaluate(e.samp, X0, (e.info.n, e.info.m, e.info.n_W), controller=controller, dt=e.sim.dt,
                     control=control, n_sub=e.sim.n_sub, integrator=integrator)
    e.feas[sk] = asdict(check)
    _save_feas(key, e)
    return check


# ----------------------------------------------------------------------------- results
