"""A whole scenario (every table of the TOML file), the cross-table checks, and loading.

:func:`check` holds every condition that couples two tables (counts per axis and per joint, the
bound staying positive or ``k_l < k_u`` over the run, a user barrier being a barrier); each table
checks its own fields. :func:`from_dict` lists every problem of every table at once.
"""
from __future__ import annotations

import math

from dataclasses import dataclass, field, fields, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from fxtsym.config._admittance import Admittance
from fxtsym.config._barrier import Barrier
from fxtsym.config._base import ConfigError, parse_number, raise_if, read_toml, with_field_docs
from fxtsym.config._bounds import BoundsSettings
from fxtsym.config._constraints import Constraints
from fxtsym.config._controller import ControllerSettings
from fxtsym.config._gains import Gains
from fxtsym.config._nn import NNConfig
from fxtsym.config._perturbation import Perturbation
from fxtsym.config._plugins import Plugins
from fxtsym.config._plant import Plant
from fxtsym.config._readings import Readings
from fxtsym.config._signals import signal_problems
from fxtsym.config._sim import SimSettings
from fxtsym.config._trajectory import Trajectory

__all__ = ["Scenario", "TABLES", "check", "from_dict", "load", "paper_scenario", "PAPER_TOML", "get_path", "absolute_paths",
           "with_paths", "PATH_SEP"]


@with_field_docs
@dataclass(frozen=True)
class Scenario:
    """Every table of a scenario file; the defaults are Section IV / Table I with the default readings."""

    plant: Plant = field(default_factory=Plant)
    """``[plant]``: the arm (eq1)."""
    gains: Gains = field(default_factory=Gains)
    """``[gains]``: (s3_9), (s3_14), (s3_22)."""
    admittance: Admittance = field(default_factory=Admittance)
    """``[admittance]``: (eq10) and (fe)."""
    nn: NNConfig = field(default_factory=NNConfig)
    """``[nn]``: the RBF network (s3_20)."""
    constraints: Constraints = field(default_factory=Constraints)
    """``[constraints]``: (kc), or asymmetric bounds."""
    trajectory: Trajectory = field(default_factory=Trajectory)
    """``[trajectory]``: (xd)."""
    readings: Readings = field(default_factory=Readings)
    """``[readings]``: the named readings of the paper."""
    sim: SimSettings = field(default_factory=SimSettings)
    """``[sim]``: duration, sampling, initial state."""
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    """``[controller]``: regularisation, IBLF bound, NN law, core accuracy."""
    bounds: BoundsSettings = field(default_factory=BoundsSettings)
    """``[bounds]``: assumptions of ``fxtsym tmax``."""
    barrier: Barrier = field(default_factory=Barrier)
    """``[barrier]``: the IBLF integrand (the paper's by default)."""
    perturbation: Perturbation = field(default_factory=Perturbation)
    """``[perturbation]``: the simulated arm against the controller's model (default: none)."""
    plugins: Plugins = field(default_factory=Plugins)
    """``[plugins]``: the plugins the scenario's laws, barrier and claims come from (default: none)."""

    def __post_init__(self):
        raise_if(check(self))

    @property
    def masses(self) -> tuple:
        """``plant.masses``."""
        return self.plant.masses

    @property
    def lengths(self) -> tuple:
        """``plant.lengths``."""
        return self.plant.lengths

    @property
    def n(self) -> int:
        """Joints of the arm."""
        return self.plant.n

    @property
    def m(self) -> int:
        """Task-space axes (2 for n = 2, 3 for n >= 3)."""
        return self.plant.m


#: TOML table name -> settings class: the fields of :class:`Scenario` (each field's default factory is its class)
TABLES = {f.name: f.default_factory for f in fields(Scenario)}


def _count(out: list, where: str, value, want: int, what: str) -> None:
    if len(value) != want:
        out.append(f"{where} has {len(value)} entries, {what}")


@lru_cache(maxsize=64)
def _asymmetric_gap(lower: tuple, upper: tuple, t_final: float, dt: float) -> list:
    """The first sample per axis at which ``k_u - k_l <= 0`` on the control grid, as problems."""
    import sympy as sp

    from fxtsym.config._constraints import T, parse_time_expression

    grid = np.arange(int(round(t_final / dt)) + 1) * dt
    out = []
    for i, (lo, hi) in enumerate(zip(lower, upper)):
        f = sp.lambdify(T, [parse_time_expression(lo), parse_time_expression(hi)], "numpy")
        try:
            with np.errstate(all="ignore"):  # a pole or log(0) is reported below, not warned about
                kl, ku = (np.broadcast_to(np.asarray(v, dtype=float), grid.shape) for v in f(grid))
        except (TypeError, ValueError):  # complex values (sqrt of a negative number)
            out.append(f"[constraints] lower[{i}]/upper[{i}] are not real on the run's time grid")
            continue
        bad = ~(np.isfinite(kl) & np.isfinite(ku))
        if bad.any():
            out.append(f"[constraints] lower[{i}]/upper[{i}] not finite at t = {grid[np.argmax(bad)]:g} s")
            continue
        crossed = np.flatnonzero(ku - kl <= 0)
        if crossed.size:
            k = int(crossed[0])  # the first sample at which the constraint set is empty
            out.append(f"[constraints] lower[{i}] = {kl[k]:.6g} >= upper[{i}] = {ku[k]:.6g} at t = {grid[k]:g} s: "
                       "k_l < k_u must hold at every time of the run")
    return out


def check(s: Scenario) -> list:
    """Every condition that couples two tables of ``s``.

    Parameters
    ----------
    s : Scenario

    Returns
    -------
    list of str
        Messages naming the TOML path (``[gains] k1``) and the broken condition.
    """
    out = []
    n, m = s.plant.n, s.plant.m
    if n < (1 if s.plant.urdf else 2):  # a URDF arm may have one joint; a planar task needs two axes
        return out  # [plant] reported it; counts per axis are meaningless
    axes = s.plant.axes_text()
    if s.plant.urdf and s.plant.problems():
        return out  # [plant] reported it; nothing else can be checked against a robot that is not there
    for name in ("theta1", "theta2", "kappa1", "k1", "k2", "k3"):
        _count(out, f"[gains] {name}", getattr(s.gains, name), m, axes)
    for name in ("km", "kb", "kk") + (() if s.admittance.fe else ("a",)):  # fe given: the trapezoid's a is unused
        _count(out, f"[admittance] {name}", getattr(s.admittance, name), m, axes)
    out += signal_problems(s)  # issue 18: [admittance] fe, [trajectory] x_d on the run's grid
    c = s.constraints
    if c.asymmetric:
        _count(out, "[constraints] upper", c.upper, m, axes)
        if not out and len(c.lower) == len(c.upper) == m and not c.problems():
            out += _asymmetric_gap(c.lower, c.upper, s.sim.t_final, s.sim.dt)
    else:
        _count(out, "[constraints] offset", c.offset, m, axes)
        if s.readings.kc_sign == "abs":
            for i, (o, a) in enumerate(zip(c.offset, c.amp)):
                if not abs(o) > abs(a):
                    out.append(f"[constraints] |offset[{i}]| = {abs(o)} must be > |amp[{i}]| = {abs(a)} "
                               f"so that |k_c{i + 1}(t)| > 0 for all t")
    for name in ("q0", "dq0"):
        _count(out, f"[sim] {name}", getattr(s.sim, name), n, f"the arm has n = {n} joints")
    out += s.perturbation.count_problems(n, m)
    if s.plant.urdf and any(v != 1.0 for v in s.perturbation.length_scale):
        out.append("[perturbation] length_scale: a URDF robot's geometry is its joints' origins and is not scaled; "
                   "perturb its links with mass_scale (mass and inertia of each joint's link group)")
    if s.readings.theta == "per_axis" and m != 2:
        out.append("[readings] theta='per_axis' is a reading of Table I's 2 x 2 pairs (m = 2 axes only)")
    if s.readings.kc_sign == "literal" and c.asymmetric:
        out.append("[readings] kc_sign='literal' is a reading of the symmetric (kc); asymmetric bounds have none")
    if s.readings.omega == "printed" and (c.asymmetric or not s.barrier.is_paper):
        out.append("[readings] omega='printed' is (s3_7) of the paper's symmetric barrier; with asymmetric "
                   "bounds or a user [barrier] only 'derived' exists")
    kb = s.controller.iblf_bound
    if kb != "min" and not s.controller.problems():
        _count(out, "[controller] iblf_bound", tuple(kb), m, axes)
        if c.asymmetric:
            out.append("[controller] iblf_bound: a constant symmetric bound; with asymmetric [constraints] "
                       "the IBLF controllers take 'min' (the tightest constant box)")
    if s.plant.urdf:
        out += _joint_space_problems(s)
    elif math.isfinite(s.trajectory.radius) and all(map(math.isfinite, s.trajectory.center)):
        from fxtsym._preflight import reach_problems

        out += reach_problems(s)
    if len(s.bounds.eps_bar) not in (1, m):
        out.append(f"[bounds] eps_bar has {len(s.bounds.eps_bar)} entries, need 1 or m = {m}")
    if not s.barrier.is_paper and not s.barrier.problems():
        out += _barrier_problems(s.barrier, c.asymmetric)
    return out


def _joint_space_problems(s: Scenario) -> list:
    """A URDF plant's joint-space task: a reference given, and the constraints inside the joint limits.

    The bounds are sampled on the run's grid (at most :data:`fxtsym.config._signals.MAX_GRID` points) and
    compared with the URDF's position limits shrunk by ``[plant] limit_margin``; the reference ``x_d`` must lie
    inside the constraints at every sample, or no law can track it (the admittance reference then too,
    when the human lets go). Cached on the tables it reads and the file's content: a campaign builds a
    scenario per run (17 ms each for the UR5 otherwise), as :func:`_asymmetric_gap` is for the bounds.
    """
    from fxtsym.config._urdf import robot_key

    return list(_joint_space_checks(s.plant, s.constraints, s.trajectory, s.sim, robot_key(s.plant)))


@lru_cache(maxsize=64)
def _joint_space_checks(plant, c, tr, st, robot: str) -> tuple:
    # robot: the URDF's content key, only for the cache (the limits are the file's, the plant names the file)
    import sympy as sp

    from fxtsym.config._constraints import T, parse_time_expression
    from fxtsym.config._signals import MAX_GRID, numeric, parse_signal

    out, p = [], plant
    if not tr.x_d:
        return (f"[trajectory] x_d: a URDF plant is controlled in joint space; give the reference of each of its "
                f"{p.n} joints {list(p.joints)} as formulas in t [rad or m] (the paper's circle is a tip path)",)
    lo, hi = p.joint_limits()
    if not (math.isfinite(st.t_final) and math.isfinite(st.dt) and st.dt > 0) or c.problems() or len(tr.x_d) != p.n:
        return tuple(out)
    N = int(round(st.t_final / st.dt)) + 1
    grid = np.linspace(0.0, st.t_final, min(N, MAX_GRID))
    try:
        if c.asymmetric:
            if len(c.lower) != p.n or len(c.upper) != p.n:
                return tuple(out)
            exprs = [(parse_time_expression(a), parse_time_expression(b)) for a, b in zip(c.lower, c.upper)]
            fns = [sp.lambdify(T, list(e), "numpy") for e in exprs]
            with np.errstate(all="ignore"):
                bounds = [tuple(np.broadcast_to(np.asarray(v, dtype=float), grid.shape) for v in f(grid)) for f in fns]
        else:
            if len(c.offset) != p.n:
                return tuple(out)
            bounds = []
            for o, a, w, ph in zip(c.offset, c.amp, c.freq, c.phase):
                k = np.abs(o + a * np.cos(w * grid + ph))
                bounds.append((-k, k))
        with np.errstate(all="ignore"):
            xd = [np.broadcast_to(np.asarray(numeric(parse_signal(e))(grid), dtype=float), grid.shape) for e in tr.x_d]
    except (ValueError, TypeError, NotImplementedError, KeyError, RecursionError):
        return tuple(out)  # the tables' own checks name it
    margin = p.limit_margin
    for i, ((kl, ku), r) in enumerate(zip(bounds, xd)):
        name = p.joints[i]
        if not (np.isfinite(kl).all() and np.isfinite(ku).all() and np.isfinite(r).all()):
            continue  # reported by the bounds' and the signals' own checks
        if math.isfinite(lo[i]):
            k = int(np.argmin(kl))
            if not kl[k] >= lo[i] + margin:
                out.append(f"[constraints] axis {i} ({name}): lower bound {kl[k]:.6g} at t = {grid[k]:g} s is below the "
                           f"URDF limit {lo[i]:.6g} + [plant] limit_margin {margin:g}")
        if math.isfinite(hi[i]):
            k = int(np.argmax(ku))
            if not ku[k] <= hi[i] - margin:
                out.append(f"[constraints] axis {i} ({name}): upper bound {ku[k]:.6g} at t = {grid[k]:g} s is above the "
                           f"URDF limit {hi[i]:.6g} - [plant] limit_margin {margin:g}")
        bad = np.flatnonzero(~((kl < r) & (r < ku)))
        if bad.size:
            k = int(bad[0])
            out.append(f"[trajectory] x_d[{i}] ({name}) = {r[k]:.6g} at t = {grid[k]:g} s is outside the constraints "
                       f"({kl[k]:.6g}, {ku[k]:.6g}): the reference is infeasible")
    q0 = st.q0
    if len(q0) == p.n:
        for i, v in enumerate(q0):
            if math.isfinite(lo[i]) and not lo[i] <= v <= hi[i]:
                out.append(f"[sim] q0[{i}] ({p.joints[i]}) = {v} is outside the URDF limits [{lo[i]}, {hi[i]}]")
    return tuple(out)


def _barrier_problems(b: Barrier, asymmetric: bool) -> list:
    """The barrier's own conditions (:func:`fxtsym.blf.barrier_problems`); a name through the live registry."""
    from fxtsym import blf

    if b.key == "name":
        name = b.name.strip()
        entry = blf.barriers().get(name)  # read now: a plugin may register after import
        if entry is None:
            known = sorted(blf.barriers())
            return [f"[barrier] name {name!r} is not a registered barrier; known: {known or 'none'} "
                    "(fxtsym.blf.register_barrier)"]
        if entry.asymmetric != asymmetric:
            want = "asymmetric (k_l, k_u)" if entry.asymmetric else "symmetric (k_c)"
            have = "asymmetric lower/upper" if asymmetric else "symmetric (kc)"
            return [f"[barrier] name {name!r} is written for {want} bounds, but [constraints] are {have}"]
        return [f"[barrier] name {name!r}: {p}" for p in blf.barrier_problems(entry.spec, asymmetric=asymmetric)]
    return blf.barrier_problems(b.spec, asymmetric=asymmetric)


def _table(out: list, key: str, val, base):
    cls = TABLES[key]
    if not isinstance(val, dict):
        out.append(f"[{key}] must be a table, got {type(val).__name__}")
        return None
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(val) - names)
    n_before = len(out)
    if unknown:
        out.append(f"[{key}] has unknown keys {unknown}; known: {sorted(names)}")
    kw = {}
    for k, v in val.items():
        if k not in names:
            continue  # reported above; the known keys are still checked, so every problem shows at once
        try:
            kw[k] = parse_number(v)
        except ValueError as exc:
            out.append(f"[{key}] {k}: cannot read {v!r} as a number ({exc})")
    try:
        table = replace(base, **kw)
    except ConfigError as exc:
        out.extend(exc.problems)
    except (TypeError, ValueError, OverflowError) as exc:
        out.append(f"[{key}]: {exc}")
    else:
        return table if len(out) == n_before else None
    return None


def from_dict(data: dict, base: Scenario | None = None) -> Scenario:
    """Scenario from a nested dict in the TOML layout, overriding ``base``.

    Parameters
    ----------
    data : dict
        Tables by name (:data:`TABLES`).
    base : Scenario, optional
        What the file overrides (default: :func:`paper_scenario`).

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigError
        Listing every problem of every table and every cross-table condition at once.
    """
    base = base if base is not None else paper_scenario()
    out, kw = [], {}
    if isinstance(data, dict) and isinstance(data.get("plugins"), dict):
        # before any other table: a [barrier] or a law may be the plugin's
        t = _table(out, "plugins", data["plugins"], base.plugins)
        if t is not None:
            t.load()  # relative paths: the working directory (load() makes a file's absolute)
            kw["plugins"] = t
        data = {k: v for k, v in data.items() if k != "plugins"}
    for key, val in data.items():
        if key in TABLES:
            t = _table(out, key, val, getattr(base, key))
            if t is not None:
                kw[key] = t
        elif key in ("masses", "lengths"):
            out.append(f"top-level key {key!r} belongs in [plant] ([plant] {key} = ...)")
        else:
            out.append(f"unknown top-level key {key!r}; known tables: {', '.join(TABLES)}")
    if out:
        raise ConfigError(out)
    return replace(base, **kw)


def absolute_paths(data, folder: Path):
    """A scenario's data with the paths it names made absolute: ``[plugins] modules`` and ``[plant] urdf``.

    A path in a scenario file is the file's neighbour; stored absolute, it means the same from any working
    directory and on every worker. A module name, and a robot's name of ``example-robot-data``, stay names.

    Parameters
    ----------
    data : dict
        The file's tables (anything else is returned as it is, for the checks to name).
    folder : pathlib.Path
        The file's directory.

    Returns
    -------
    dict
    """
    if not isinstance(data, dict):
        return data
    pl = data.get("plugins")
    if isinstance(pl, dict) and isinstance(pl.get("modules"), list):
        from fxtsym.plugins import absolute_refs

        data = dict(data, plugins=dict(pl, modules=absolute_refs(pl["modules"], folder)))
    pt = data.get("plant")
    if isinstance(pt, dict) and isinstance(pt.get("urdf"), str) and pt["urdf"]:
        from fxtsym.config._urdf import ERD_PREFIX, ROBOTS

        ref = pt["urdf"]
        if ref not in ROBOTS and not ref.startswith(ERD_PREFIX) and not Path(ref).expanduser().is_absolute():
            data = dict(data, plant=dict(pt, urdf=str((folder / ref).resolve())))
    return data


def load(path: str | Path | None) -> Scenario:
    """Read a scenario file.

    Parameters
    ----------
    path : str or pathlib.Path or None
        A TOML file whose tables override the paper's; ``None``: :func:`paper_scenario`.

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigError
        Naming the file, the table and the key of every problem.
    """
    if path is None:
        return paper_scenario()
    from fxtsym.plugins import PluginError

    try:
        return from_dict(absolute_paths(read_toml(path), Path(path).parent))
    except PluginError as exc:
        raise PluginError(f"{path}: {exc}") from None
    except ConfigError as exc:
        if any(str(path) in p for p in exc.problems):
            raise
        raise ConfigError([f"{path}: {p}" for p in exc.problems]) from None


#: the shipped scenario file of Section IV / Table I
PAPER_TOML = "paper.toml"


@lru_cache(maxsize=1)
def paper_scenario() -> Scenario:
    """Section IV / Table I: the shipped ``fxtsym/data/paper.toml`` over the dataclass defaults.

    Returns
    -------
    Scenario
    """
    import tomllib

    text = resources.files("fxtsym").joinpath("data", PAPER_TOML).read_text()
    return from_dict(tomllib.loads(text), base=Scenario())


#: separator of a dotted scenario path (``"gains.k1"`` = ``[gains] k1``)
PATH_SEP = "."


def _split(path: str) -> tuple:
    if not isinstance(path, str) or path.count(PATH_SEP) != 1:
        raise ConfigError([f"scenario path {path!r} must be 'table.key' (e.g. 'gains.k1')"])
    table, key = path.split(PATH_SEP)
    if table not in TABLES:
        raise ConfigError([f"scenario path {path!r}: unknown table {table!r}; known: {', '.join(TABLES)}"])
    names = {f.name for f in fields(TABLES[table])}
    if key not in names:
        raise ConfigError([f"scenario path {path!r}: [{table}] has no key {key!r}; known: {sorted(names)}"])
    return table, key


def get_path(scenario: Scenario, path: str):
    """The value at a dotted path (``"nn.gamma"`` = ``[nn] gamma``).

    Parameters
    ----------
    scenario : Scenario
    path : str
        ``"table.key"``.

    Returns
    -------
    object
        The stored (validated, coerced) value.

    Raises
    ------
    ConfigError
        If the path names no table or key.
    """
    table, key = _split(path)
    return getattr(getattr(scenario, table), key)


def with_paths(scenario: Scenario, values: dict) -> Scenario:
    """``scenario`` with the values at dotted paths replaced, validated like a scenario file.

    Parameters
    ----------
    scenario : Scenario
        The base.
    values : dict of str to object
        ``{"gains.k1": [4, 20], "perturbation.seed": 3}`` (TOML-like values).

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigError
        Listing every bad path and every violated condition.
    """
    data, bad = {}, []
    for path, v in values.items():
        try:
            table, key = _split(path)
        except ConfigError as exc:
            bad += exc.problems
            continue
        data.setdefault(table, {})[key] = list(v) if isinstance(v, tuple) else v
    if bad:
        raise ConfigError(bad)
    return from_dict(data, base=scenario)
