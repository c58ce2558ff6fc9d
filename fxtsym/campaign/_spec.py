"""A campaign specification: its TOML layout, parsing and the checks that need no simulation.

Layout (every table optional except that a campaign needs at least one run)::

    [campaign]  name, base ("paper" or a scenario TOML relative to the spec), controllers, seed,
                seeds (Monte Carlo seeds per point), samples (points of the random/lhs axes)
    [run]       t_final, dt (-> [sim]), control ("zoh"/"continuous" -> [sim]), rmse_t0, settle_tol,
                lyapunov (true: the Lyapunov diagnostics in each record)
    [scenario]  inline tables of a scenario file over the base ([scenario.gains] k4 = 0.01)
    [axes]      "table.key", "table.key[i]" or "table.key[i].sub" = a list (grid) | {linspace|geomspace = [a, b, n]}
                | {lhs = [lo, hi]} | {random = [lo, hi]} (+ log, integer)
    [[points]]  explicit points: each sets several paths at once
    [montecarlo] "table.key" = {uniform|loguniform = [lo, hi]} | {normal = [mu, sd]} | {choice = [...]}
                 (+ size = k for a vector), drawn per Monte Carlo seed

The run set is the product grid axes x sampled points x explicit points x seeds x controllers.
"""
from __future__ import annotations

import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass, field, fields
from pathlib import Path

from fxtsym.config import TABLES, ConfigError, read_toml

__all__ = ["CampaignSpec", "Axis", "Draw", "RunSettings", "load_spec", "spec_from_dict", "valid_paths",
           "split_path", "SPEC_FORMAT"]

#: version of the spec layout, part of the hash (a changed meaning changes every hash)
SPEC_FORMAT = 1
GRID_KINDS = ("values", "linspace", "geomspace")
SAMPLED_KINDS = ("lhs", "random")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "choice")
_PATH = re.compile(r"([a-z_]+)\.([A-Za-z_0-9]+)((?:\[\d+\]|\.[A-Za-z_0-9]+)*)")
_STEP = re.compile(r"\[(\d+)\]|\.([A-Za-z_0-9]+)")
_CAMPAIGN_KEYS = ("name", "base", "controllers", "seed", "seeds", "samples")
_RUN_KEYS = ("t_final", "dt", "control", "rmse_t0", "settle_tol", "lyapunov")


@dataclass(frozen=True)
class Axis:
    """One axis of the campaign: a scenario parameter and how its values are chosen."""

    path: str
    """Dotted path ``table.key``, ``table.key[i]`` (one entry of a vector) or ``table.key[i].sub``
    (a field of one table of a list, e.g. ``perturbation.spikes[0].start``)."""
    kind: str
    """``"values"``, ``"linspace"``, ``"geomspace"`` (grids), ``"lhs"`` or ``"random"`` (sampled)."""
    values: tuple = ()
    """Grid values (grids only)."""
    low: float = 0.0
    """Lower end of a sampled range."""
    high: float = 1.0
    """Upper end of a sampled range."""
    log: bool = False
    """Sample uniformly in ``log`` (sampled axes; ``low > 0``)."""
    integer: bool = False
    """Round sampled values to integers."""

    @property
    def sampled(self) -> bool:
        """Whether the axis is part of the joint random/LHS design."""
        return self.kind in SAMPLED_KINDS


@dataclass(frozen=True)
class Draw:
    """A Monte Carlo perturbation: a scenario parameter drawn per seed."""

    path: str
    """Dotted path as for :class:`Axis`."""
    dist: str
    """``"uniform"``, ``"loguniform"``, ``"normal"`` or ``"choice"``."""
    args: tuple
    """``(lo, hi)``, ``(mu, sd)`` or the choices."""
    size: int | None = None
    """Draw a vector of ``size`` entries (``None``: a scalar)."""


@dataclass(frozen=True)
class RunSettings:
    """Run-level settings applied to every run."""

    t_final: float | None = None
    """Duration [s] (``[sim] t_final``; default: the base scenario's)."""
    dt: float | None = None
    """Sample time [s] (``[sim] dt``; default: the base scenario's)."""
    control: str = "zoh"
    """``"zoh"`` or ``"continuous"`` (``[sim] control`` where the scenario has it)."""
    rmse_t0: float = 10.0
    """Start of ``rmse_after`` [s]."""
    settle_tol: float = 5e-3
    """Tolerance of the settling time on ``max_i |x_i - x_r_i|`` [m]."""
    lyapunov: bool = True
    """Add :func:`fxtsym.sim.diagnostics.lyapunov` of each run to its record (key ``lyapunov``)."""


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed, checked campaign specification (see the module docstring for the layout)."""

    name: str
    """Name (default: the spec file's stem)."""
    base: dict
    """The base scenario as a dict in the TOML layout (base file under the inline ``[scenario]`` tables)."""
    controllers: tuple
    """Registry names, in run order."""
    seed: int
    """Campaign seed of the sampled axes and the Monte Carlo draws."""
    seeds: int
    """Monte Carlo seeds per point and controller."""
    samples: int
    """Points of the joint random/LHS design."""
    axes: tuple
    """The :class:`Axis` of each ``[axes]`` entry, in file order."""
    points: tuple
    """Explicit points, each a dict path -> value."""
    draws: tuple
    """The :class:`Draw` of each ``[montecarlo]`` entry."""
    run: RunSettings = field(default_factory=RunSettings)
    """Run-level settings."""
    source: str = ""
    """Where it was read from (for messages)."""
    raw: dict = field(default_factory=dict, repr=False)
    """The spec as parsed, with ``base`` resolved (what the hash covers)."""

    @property
    def hash(self) -> str:
        """SHA-256 of the spec (with the base scenario's content) and :data:`SPEC_FORMAT`."""
        text = json.dumps({"format": SPEC_FORMAT, "spec": self.raw}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def grid_axes(self) -> tuple:
        """The axes whose values are a grid."""
        return tuple(a for a in self.axes if not a.sampled)

    @property
    def sampled_axes(self) -> tuple:
        """The axes of the joint random/LHS design."""
        return tuple(a for a in self.axes if a.sampled)


def valid_paths() -> list:
    """Every ``table.key`` a campaign may set (the fields of each scenario table).

    Returns
    -------
    list of str
    """
    return [f"{t}.{f.name}" for t, cls in TABLES.items() for f in fields(cls)]


def split_path(path: str) -> tuple:
    """``"gains.k1[1]"`` -> ``("gains", "k1", (1,))``; ``"perturbation.spikes[0].start"`` ->
    ``("perturbation", "spikes", (0, "start"))``; ``"nn.gamma"`` -> ``("nn", "gamma", ())``.

    Parameters
    ----------
    path : str

    Returns
    -------
    tuple
        ``(table, key, steps)``: list indices (int) and sub-table keys (str) below the key.

    Raises
    ------
    ValueError
        If ``path`` is not of the form ``table.key`` followed by ``[i]`` / ``.sub`` steps.
    """
    m = _PATH.fullmatch(path) if isinstance(path, str) else None
    if not m:
        raise ValueError(f"{path!r} is not a parameter path 'table.key', 'table.key[i]' or 'table.key[i].sub'")
    steps = tuple(int(i) if i else k for i, k in _STEP.findall(m[3]))
    return m[1], m[2], steps


def path_problem(path: str) -> str | None:
    """Why ``path`` names no scenario parameter (with the valid paths nearby), or ``None``.

    Parameters
    ----------
    path : str

    Returns
    -------
    str or None
    """
    try:
        table, key, _ = split_path(path)
    except ValueError as exc:
        return str(exc)
    if table not in TABLES:
        near = difflib.get_close_matches(table, list(TABLES), n=3)
        return (f"{path!r}: no table [{table}]" + (f" (did you mean {', '.join(near)}?)" if near else "")
                + f"; tables: {', '.join(TABLES)}")
    names = [f.name for f in fields(TABLES[table])]
    if key not in names:
        near = difflib.get_close_matches(key, names, n=3)
        hint = f" (did you mean {', '.join(f'{table}.{k}' for k in near)}?)" if near else ""
        return f"{path!r}: [{table}] has no key {key!r}{hint}; valid: {', '.join(f'{table}.{k}' for k in names)}"
    return None


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _axis(path: str, v, out: list) -> Axis | None:
    where = f"[axes] {path!r}"
    if isinstance(v, list):
        if not v:
            out.append(f"{where} is empty: give at least one value")
            return None
        return Axis(path, "values", tuple(tuple(e) if isinstance(e, list) else e for e in v))
    if not isinstance(v, dict):
        out.append(f"{where} must be a list of values or a table {{linspace|geomspace|lhs|random = ...}}, got {v!r}")
        return None
    kinds = [k for k in GRID_KINDS[1:] + SAMPLED_KINDS if k in v]
    extra = sorted(set(v) - set(GRID_KINDS[1:] + SAMPLED_KINDS) - {"log", "integer"})
    if len(kinds) != 1 or extra:
        out.append(f"{where} must have exactly one of linspace, geomspace, lhs, random (and optionally log, "
                   f"integer), got keys {sorted(v)}")
        return None
    kind, arg = kinds[0], v[kinds[0]]
    log, integer = v.get("log", False), v.get("integer", False)
    if not (isinstance(log, bool) and isinstance(integer, bool)):
        out.append(f"{where}: log and integer must be true or false")
        return None
    if kind in ("linspace", "geomspace"):
        if not (isinstance(arg, list) and len(arg) == 3 and _number(arg[0]) and _number(arg[1])
                and isinstance(arg[2], int) and not isinstance(arg[2], bool)):
            out.append(f"{where}: {kind} must be [start, stop, num] with num an integer, got {arg!r}")
            return None
        if arg[2] < 1:
            out.append(f"{where} is empty: {kind} num = {arg[2]} must be >= 1")
            return None
        if kind == "geomspace" and not (arg[0] > 0 and arg[1] > 0):
            out.append(f"{where}: geomspace needs start and stop > 0, got {arg[:2]}")
            return None
        import numpy as np

        vals = (np.linspace if kind == "linspace" else np.geomspace)(arg[0], arg[1], arg[2])
        vals = [int(round(x)) for x in vals] if integer else [float(x) for x in vals]
        return Axis(path, kind, tuple(vals), integer=integer)
    if not (isinstance(arg, list) and len(arg) == 2 and all(_number(x) for x in arg) and arg[0] < arg[1]):
        out.append(f"{where}: {kind} must be [low, high] with finite low < high, got {arg!r}")
        return None
    if log and not arg[0] > 0:
        out.append(f"{where}: log = true needs low > 0, got {arg[0]}")
        return None
    return Axis(path, kind, (), float(arg[0]), float(arg[1]), log, integer)


def _draw(path: str, v, out: list) -> Draw | None:
    where = f"[montecarlo] {path!r}"
    if not isinstance(v, dict):
        out.append(f"{where} must be a table {{uniform|loguniform|normal|choice = ..., size = k}}, got {v!r}")
        return None
    kinds = [k for k in DISTRIBUTIONS if k in v]
    extra = sorted(set(v) - set(DISTRIBUTIONS) - {"size"})
    if len(kinds) != 1 or extra:
        out.append(f"{where} must have exactly one of {', '.join(DISTRIBUTIONS)} (and optionally size), "
                   f"got keys {sorted(v)}")
        return None
    dist, arg, size = kinds[0], v[kinds[0]], v.get("size")
    if size is not None and not (isinstance(size, int) and not isinstance(size, bool) and size >= 1):
        out.append(f"{where}: size must be an integer >= 1, got {size!r}")
        return None
    if dist == "choice":
        if not (isinstance(arg, list) and arg):
            out.append(f"{where} is empty: choice needs a non-empty list")
            return None
    elif not (isinstance(arg, list) and len(arg) == 2 and all(_number(x) for x in arg)):
        out.append(f"{where}: {dist} must be two finite numbers, got {arg!r}")
        return None
    elif dist in ("uniform", "loguniform") and not arg[0] <= arg[1]:
        out.append(f"{where}: {dist} needs low <= high, got {arg}")
        return None
    elif dist == "loguniform" and not arg[0] > 0:
        out.append(f"{where}: loguniform needs low > 0, got {arg[0]}")
        return None
    elif dist == "normal" and not arg[1] >= 0:
        out.append(f"{where}: normal needs sd >= 0, got {arg[1]}")
        return None
    return Draw(path, dist, tuple(arg), size)


def _int(out, where, v, lo):
    if not (isinstance(v, int) and not isinstance(v, bool) and v >= lo):
        out.append(f"{where} must be an integer >= {lo}, got {v!r}")
        return lo
    return v


def _base(raw_base, root: Path, out: list) -> dict:
    if raw_base in (None, "paper"):
        import tomllib
        from importlib import resources

        return tomllib.loads(resources.files("fxtsym").joinpath("data", "paper.toml").read_text())
    if not isinstance(raw_base, str):
        out.append(f"[campaign] base must be \"paper\" or a scenario TOML path, got {raw_base!r}")
        return {}
    p = Path(raw_base)
    p = p if p.is_absolute() else root / p
    try:
        data = read_toml(p)
    except ConfigError as exc:
        out.extend(f"[campaign] base: {m}" for m in exc.problems)
        return {}
    from fxtsym.config._scenario import absolute_paths

    data = absolute_paths(data, p.parent)
    pl = data.get("plugins")
    if isinstance(pl, dict) and isinstance(pl.get("modules"), list):
        from fxtsym import plugins

        try:  # the base's laws are names of the campaign too
            plugins.load_all(data["plugins"]["modules"], origin=f"[plugins] modules of {p}")
        except plugins.PluginError as exc:
            out.append(f"[campaign] base: {exc}")
    return data


def _merge(a: dict, b: dict) -> dict:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in a.items()}
    for k, v in b.items():
        out[k] = {**out[k], **v} if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def spec_from_dict(data: dict, root: str | Path = ".", name: str = "campaign", source: str = "") -> CampaignSpec:
    """A :class:`CampaignSpec` from the parsed TOML, every problem listed at once.

    Parameters
    ----------
    data : dict
        The spec's tables.
    root : str or pathlib.Path
        Directory a relative ``base`` is read from.
    name : str
        Default name.
    source : str
        Where the spec came from (prefix of the messages).

    Returns
    -------
    CampaignSpec

    Raises
    ------
    ConfigError
        Unknown tables or keys, unknown parameter paths (with the valid ones nearby), empty axes,
        malformed ranges or distributions, a path set twice.
    """
    from fxtsym.plugins import PluginError
    from fxtsym.laws.registry import names

    out: list = []
    pl = data.get("plugins", {})
    if not (isinstance(pl, dict) and set(pl) <= {"modules"}):
        out.append(f"[plugins] must be a table with modules = [module names or .py files], got {pl!r}")
    else:
        from fxtsym.config import Plugins

        try:  # before the controllers are checked: a plugin's law is a name of the campaign
            from fxtsym import plugins

            plugins.load_all(Plugins(**pl).modules, origin=f"[plugins] modules of {source or 'the campaign'}",
                             base=root)
        except ConfigError as exc:
            out += exc.problems
        except PluginError as exc:
            raise ConfigError([str(exc)]) from None
    for k in sorted(set(data) - {"campaign", "run", "scenario", "axes", "points", "montecarlo", "plugins"}):
        out.append(f"unknown table [{k}]; a campaign has [campaign], [run], [scenario], [axes], [[points]], "
                   "[montecarlo], [plugins]")
    c = data.get("campaign", {})
    run = data.get("run", {})
    for tname, t, keys in (("campaign", c, _CAMPAIGN_KEYS), ("run", run, _RUN_KEYS)):
        if not isinstance(t, dict):
            out.append(f"[{tname}] must be a table")
            continue
        bad = sorted(set(t) - set(keys))
        if bad:
            out.append(f"[{tname}] has unknown keys {bad}; known: {list(keys)}")
    c = c if isinstance(c, dict) else {}
    run = run if isinstance(run, dict) else {}
    base_file = _base(c.get("base"), Path(root), out)
    CONTROLLERS = names()
    ctrls = c.get("controllers", list(CONTROLLERS))
    if isinstance(ctrls, str):
        ctrls = [ctrls]
    if not isinstance(ctrls, list) or not ctrls:
        out.append(f"[campaign] controllers must be a non-empty list of {list(CONTROLLERS)}, got {ctrls!r}")
        ctrls = []
    unknown = [x for x in ctrls if x not in CONTROLLERS]
    if unknown:
        out.append(f"[campaign] controllers: unknown {unknown}; known: {list(CONTROLLERS)}")
    seed = _int(out, "[campaign] seed", c.get("seed", 0), 0)
    seeds = _int(out, "[campaign] seeds", c.get("seeds", 1), 1)
    samples = _int(out, "[campaign] samples", c.get("samples", 0), 0)
    inline = data.get("scenario", {})
    if not isinstance(inline, dict) or not all(isinstance(v, dict) for v in inline.values()):
        out.append("[scenario] must hold tables of a scenario file ([scenario.gains] k4 = ...)")
        inline = {}
    rs = RunSettings()
    kw = {}
    for k in ("t_final", "dt", "rmse_t0", "settle_tol"):
        if k in run:
            if not (_number(run[k]) and (run[k] > 0 or k == "rmse_t0" and run[k] >= 0)):
                out.append(f"[run] {k} must be a finite number > 0, got {run[k]!r}")
            else:
                kw[k] = float(run[k])
    if "lyapunov" in run:
        if not isinstance(run["lyapunov"], bool):
            out.append(f"[run] lyapunov must be true or false, got {run['lyapunov']!r}")
        else:
            kw["lyapunov"] = run["lyapunov"]
    if "control" in run:
        from fxtsym.sim import CONTROL_MODES

        if run["control"] not in CONTROL_MODES:
            out.append(f"[run] control must be one of {list(CONTROL_MODES)}, got {run['control']!r}")
        else:
            kw["control"] = run["control"]
    rs = RunSettings(**kw)

    seen: dict = {}

    def claim(path, where):
        why = path_problem(path)
        if why:
            out.append(f"{where}: {why}")
            return False
        if path in seen and seen[path] != where:
            out.append(f"{where}: {path!r} is already set by {seen[path]}")
            return False
        seen[path] = where
        return True

    axes_t = data.get("axes", {})
    axes = []
    if not isinstance(axes_t, dict):
        out.append("[axes] must be a table of path = values")
        axes_t = {}
    for path, v in axes_t.items():
        if claim(path, "[axes]"):
            a = _axis(path, v, out)
            if a is not None:
                axes.append(a)
    pts = data.get("points", [])
    if not (isinstance(pts, list) and all(isinstance(p, dict) for p in pts)):
        out.append("[[points]] must be an array of tables (each: path = value, ...)")
        pts = []
    for i, p in enumerate(pts):
        if not p:
            out.append(f"[[points]] #{i}: an empty point")
        for path in p:
            claim(path, "[[points]]")
    draws = []
    mc = data.get("montecarlo", {})
    if not isinstance(mc, dict):
        out.append("[montecarlo] must be a table of path = {distribution}")
        mc = {}
    for path, v in mc.items():
        if claim(path, "[montecarlo]"):
            d = _draw(path, v, out)
            if d is not None:
                draws.append(d)
    if any(a.sampled for a in axes) and samples < 1:
        out.append("[campaign] samples must be >= 1: the lhs/random axes "
                   f"{[a.path for a in axes if a.sampled]} need a number of points")
    if out:
        raise ConfigError([f"{source}: {m}" if source else m for m in out])
    base = _merge(base_file, inline)
    raw = {"campaign": {**c, "base": base}, "run": run, "axes": axes_t, "points": pts, "montecarlo": mc}
    # the laws' code is part of what the records mean: --resume after an edit of a plugin is another campaign
    from fxtsym.config import paper_scenario
    from fxtsym.sim._cache import plugin_key

    raw["laws"] = {x: plugin_key(x, paper_scenario()) for x in ctrls}
    pt = base.get("plant") if isinstance(base.get("plant"), dict) else {}
    if isinstance(pt.get("urdf"), str) and pt["urdf"]:  # likewise the robot's file: an edited URDF is another arm
        from fxtsym.config._urdf import read_urdf, resolve_urdf

        try:
            raw["robot"] = read_urdf(resolve_urdf(pt["urdf"])).digest
        except ValueError:
            pass  # the base scenario's own check names it
    return CampaignSpec(name=str(c.get("name", name)), base=base, controllers=tuple(ctrls), seed=seed,
                        seeds=seeds, samples=samples, axes=tuple(axes), points=tuple(dict(p) for p in pts),
                        draws=tuple(draws), run=rs, source=source, raw=raw)


def load_spec(path: str | Path) -> CampaignSpec:
    """Read a campaign TOML (see the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    CampaignSpec

    Raises
    ------
    ConfigError
        Naming the file and every problem.
    """
    p = Path(path)
    data = read_toml(p)
    return spec_from_dict(data, root=p.parent, name=p.stem, source=str(p))
