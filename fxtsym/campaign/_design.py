"""The runs of a campaign: sampling designs, Monte Carlo draws, and every run's validated scenario.

Run ``index = (point * seeds + seed) * len(controllers) + c``: the first runs cover every controller
of the first point and seed, so ``--limit`` gives a smoke run of each controller. The Monte Carlo
draws depend on the campaign seed and the seed number only, so every point and every controller
meets the same perturbations for a given seed (common random numbers: differences between
controllers are not sampling noise).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, fields

import numpy as np

from fxtsym.campaign._spec import CampaignSpec, split_path
from fxtsym.config import TABLES, ConfigError, Scenario, from_dict

__all__ = ["Run", "design_points", "draws_for_seed", "build_runs", "run_count"]


@dataclass(frozen=True)
class Run:
    """One run: a scenario, a controller, and where it sits in the campaign."""

    index: int
    """Run index (see the module docstring)."""
    point: int
    """Index of the design point."""
    seed: int
    """Monte Carlo seed number ``0 .. seeds - 1``."""
    controller: str
    """Registry name."""
    params: dict
    """Every value the campaign set, path -> value (axes, points and draws)."""
    scenario: Scenario
    """The run's validated scenario."""


def _sampler(kind: str, d: int, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng([seed, 1 if kind == "lhs" else 2])
    if kind == "random":
        return rng.random((n, d))
    from scipy.stats import qmc

    try:
        lhs = qmc.LatinHypercube(d=d, rng=rng)
    except TypeError:  # scipy < 1.15 names it seed
        lhs = qmc.LatinHypercube(d=d, seed=rng)
    return lhs.random(n)


def _scale(a, u: np.ndarray) -> list:
    v = np.exp(np.log(a.low) + u * (np.log(a.high) - np.log(a.low))) if a.log else a.low + u * (a.high - a.low)
    return [int(round(x)) for x in v] if a.integer else [float(x) for x in v]


def _plain(v):
    if isinstance(v, tuple):
        return [_plain(e) for e in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


def design_points(spec: CampaignSpec) -> list:
    """The design points: grid axes x the joint random/LHS sample x the explicit points.

    Parameters
    ----------
    spec : CampaignSpec

    Returns
    -------
    list of dict
        path -> value per point (at least one point, possibly empty, when there are no axes).
    """
    blocks = [[{a.path: _plain(v)} for v in a.values] for a in spec.grid_axes]
    sampled = spec.sampled_axes
    if sampled:
        cols = {}
        for kind in ("lhs", "random"):
            ax = [a for a in sampled if a.kind == kind]
            if ax:
                u = _sampler(kind, len(ax), spec.samples, spec.seed)
                cols.update({a.path: _scale(a, u[:, j]) for j, a in enumerate(ax)})
        blocks.append([{a.path: cols[a.path][i] for a in sampled} for i in range(spec.samples)])
    if spec.points:
        blocks.append([{k: _plain(v) for k, v in p.items()} for p in spec.points])
    return [dict(kv for part in combo for kv in part.items()) for combo in itertools.product(*blocks)]


def _has_field(table: str, key: str) -> bool:
    return table in TABLES and key in {f.name for f in fields(TABLES[table])}


def draws_for_seed(spec: CampaignSpec, s: int) -> dict:
    """The Monte Carlo values of seed number ``s`` (independent of the point and the controller).

    Where the scenario has ``[perturbation] seed`` (the noise generator of the run) and the spec
    does not set it, it is derived from the campaign seed and ``s`` as well.

    Parameters
    ----------
    spec : CampaignSpec
    s : int

    Returns
    -------
    dict
        path -> value.
    """
    rng = np.random.default_rng([spec.seed, 3, s])
    out = {}
    for d in spec.draws:
        if d.dist == "uniform":
            v = rng.uniform(d.args[0], d.args[1], d.size)
        elif d.dist == "loguniform":
            v = np.exp(rng.uniform(np.log(d.args[0]), np.log(d.args[1]), d.size))
        elif d.dist == "normal":
            v = rng.normal(d.args[0], d.args[1], d.size)
        else:
            k = rng.integers(len(d.args), size=d.size)
            v = [d.args[i] for i in np.atleast_1d(k)] if d.size is not None else d.args[int(k)]
        out[d.path] = _plain(v.tolist() if isinstance(v, np.ndarray) else v)
    if (spec.draws or spec.seeds > 1) and _has_field("perturbation", "seed") and "perturbation.seed" not in out \
            and "perturbation.seed" not in {a.path for a in spec.axes}:
        out["perturbation.seed"] = int(np.random.SeedSequence([spec.seed, 4, s]).generate_state(1)[0])
    return out


def run_count(spec: CampaignSpec) -> int:
    """Number of runs of ``spec`` (without building them).

    Parameters
    ----------
    spec : CampaignSpec

    Returns
    -------
    int
    """
    n = 1
    for a in spec.grid_axes:
        n *= len(a.values)
    n *= spec.samples if spec.sampled_axes else 1
    n *= len(spec.points) or 1
    return n * spec.seeds * len(spec.controllers)


def _settings(spec: CampaignSpec) -> dict:
    sim = {k: v for k, v in (("t_final", spec.run.t_final), ("dt", spec.run.dt)) if v is not None}
    if _has_field("sim", "control"):
        sim["control"] = spec.run.control
    return {"sim": sim} if sim else {}


def scenario_data(spec: CampaignSpec, params: dict, base: Scenario) -> dict:
    """The scenario dict of one run: the base, the run settings, then ``params`` at their paths.

    Parameters
    ----------
    spec : CampaignSpec
    params : dict
        path -> value.
    base : Scenario
        The base scenario (for the current value of a vector whose one entry ``[i]`` is set).

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        If an index ``[i]`` is beyond the vector.
    """
    data = {k: dict(v) if isinstance(v, dict) else v for k, v in spec.base.items()}
    for t, tab in _settings(spec).items():
        data[t] = {**data.get(t, {}), **tab}
    for path, v in params.items():
        table, key, steps = split_path(path)
        tab = data.setdefault(table, {})
        if not steps:
            tab[key] = v
            continue
        cur = _to_plain(tab[key] if key in tab else getattr(getattr(base, table), key))
        node = cur = cur if isinstance(cur, (list, dict)) else [cur]
        for j, step in enumerate(steps):
            last = j == len(steps) - 1
            where = f"{table}.{key}" + "".join(f"[{x}]" if isinstance(x, int) else f".{x}" for x in steps[:j])
            if isinstance(step, int):
                if not isinstance(node, list) or step >= len(node):
                    size = len(node) if isinstance(node, list) else "no"
                    raise ValueError(f"{path}: index {step} is beyond {where}, which has {size} entries")
            elif not isinstance(node, dict):
                raise ValueError(f"{path}: {where} is not a table, it has no key {step!r}")
            if last:
                node[step] = v
            else:
                node = node[step]
        tab[key] = cur
    return data


def _to_plain(v):
    """A settings value as TOML-layout data (dataclasses as dicts, tuples as lists), copied."""
    from dataclasses import asdict, is_dataclass

    if is_dataclass(v):
        return _to_plain(asdict(v))
    if isinstance(v, dict):
        return {k: _to_plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_to_plain(x) for x in v]
    return v


def _ranges(ix: list) -> str:
    parts, start = [], ix[0]
    for a, b in zip(ix, ix[1:] + [None]):
        if b != a + 1:
            parts.append(str(start) if start == a else f"{start}-{a}")
            start = b
    return ", ".join(parts)


def _short(params: dict) -> str:
    text = ", ".join(f"{k}={v}" for k, v in params.items())
    return text if len(text) <= 160 else text[:157] + "..."


def build_runs(spec: CampaignSpec, limit: int | None = None) -> list:
    """Every run of ``spec`` with its scenario, all validated before any run.

    Parameters
    ----------
    spec : CampaignSpec
    limit : int, optional
        Return only the first ``limit`` runs (every run is still validated: a smoke run catches
        the bad scenarios of the whole campaign).

    Returns
    -------
    list of Run

    Raises
    ------
    ConfigError
        The base scenario's problems, or every problem of every generated scenario, each with the
        indices of the runs it breaks and the values that break it.
    """
    try:
        base = from_dict(spec.base)
    except ConfigError as exc:
        raise ConfigError([f"{spec.source or 'campaign'}: base scenario: {p}" for p in exc.problems]) from None
    pts = design_points(spec)
    draws = [draws_for_seed(spec, s) for s in range(spec.seeds)]
    nc = len(spec.controllers)
    n = len(pts) * spec.seeds * nc
    runs, bad = [], {}
    for ps in range(-(-n // nc)):
        p, s = divmod(ps, spec.seeds)
        params = {**pts[p], **draws[s]}
        first = ps * nc
        idx = list(range(first, min(first + nc, n)))
        try:
            scn = from_dict(scenario_data(spec, params, base))
        except ConfigError as exc:
            for m in exc.problems:
                bad.setdefault(m, ([], params))[0].extend(idx)
            continue
        except ValueError as exc:
            bad.setdefault(str(exc), ([], params))[0].extend(idx)
            continue
        runs += [Run(i, p, s, spec.controllers[i - first], params, scn) for i in idx]
    if bad:
        msgs = [f"{m} -- run{'s' if len(ix) > 1 else ''} {_ranges(ix)} (first: {_short(pr)})"
                for m, (ix, pr) in bad.items()]
        if len(msgs) > 50:
            msgs = msgs[:50] + [f"... and {len(msgs) - 50} more problems"]
        raise ConfigError([f"{spec.source or 'campaign'}: generated scenarios are invalid "
                           f"({len({i for ix, _ in bad.values() for i in ix})} of {n} runs):"] + msgs)
    return runs if limit is None else runs[:limit]
