"""The constants of the rate bound (s3_37) of many runs of one structure: the certified part once, the gains' per run.

The Lyapunov diagnostics of a run (:mod:`fxtsym.sim.diagnostics`) need ``alpha, beta, sigma_total``, the
residual set and ``T_max`` of :func:`fxtsym.bounds.compute` (or its model-based ``v_1, v_2, T_max``). Of
those, two numbers do not depend on the gains and take seconds each, in SymPy: ``lambda_max(M_x)`` on
the workspace (certified, checked against the closed form) and the barrier's ``c_up``
(:func:`fxtsym.bounds.barrier_constants`). :func:`structure_constants` computes them once per structure --
in the process and on disk (:func:`fxtsym._io.disk_memo`) -- and a campaign's parent ships them to its
workers, which then import neither SymPy nor the certification; :func:`rate_constants` is the rest of
:func:`fxtsym.bounds.compute` for one run: the same functions on the same numbers, so equal to the bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.bounds._constants import (alpha_beta, lambdas, model_based_v, residual_set, sigma_bound,
                                      tmax_classical, v_for_residual)
from fxtsym.bounds._workspace import gain_problems, workspace_problems
from fxtsym.config import TABLES, ConfigError, Scenario

__all__ = ["StructureConstants", "structure_constants", "structure_key", "on_disk", "rate_constants", "COMPUTED"]

#: the tables the gain-free constants do not read (the rest of the scenario keys them)
_PER_RUN = ("gains", "nn", "perturbation")
#: what SymPy and the certification compute from, besides the scenario: a change of these is a new entry
_SOURCES = ("bounds", "blf", "models", "config", "certify", "plugins.py")
#: :func:`structure_constants` computed here (not found in memory or on disk): ``count`` and ``seconds``
COMPUTED = {"count": 0, "seconds": 0.0}
_MEMORY: dict = {}
_SOURCE_KEY: list = []


@dataclass(frozen=True)
class StructureConstants:
    """What :func:`fxtsym.bounds.compute` takes from the arm, the constraints and the barrier (not the gains)."""

    problems: tuple
    """What :func:`fxtsym.bounds.workspace_problems` refuses (then nothing else is computed)."""
    lam_max_mx: float | None = None
    """``lambda_max(M_x)`` on the workspace as :func:`fxtsym.bounds.compute` uses it (``MatrixBound.estimate``;
    ``inf`` where unbounded)."""
    c_up: float | None = None
    """The barrier's Lemma-2-type constant ``V1 <= c_up z1^2 g``; ``None``: the inequality is broken."""


def structure_key(scenario: Scenario) -> tuple:
    """The part of ``scenario`` the gain-free constants depend on (hashable): every table but the per-run ones.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    tuple
        ``(table, value)`` pairs without ``gains``, ``nn`` and ``perturbation``, and the URDF's content key.
    """
    from fxtsym.config._urdf import robot_key

    return tuple((t, getattr(scenario, t)) for t in TABLES if t not in _PER_RUN) + (("urdf", robot_key(scenario.plant)),)


def _disk_key(key: tuple) -> str:
    """The :func:`fxtsym._io.disk_memo` file stem of a structure: its repr, the sources, the libraries, the plugins."""
    from importlib.metadata import PackageNotFoundError, version
    from pathlib import Path

    from fxtsym import plugins
    from fxtsym._io import source_key

    if not _SOURCE_KEY:
        root = Path(__file__).resolve().parent.parent
        files = []
        for rel in _SOURCES:
            p = root / rel
            files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
        libs = []
        for dist in ("fxtsym", "sympy", "mpmath", "numpy", "casadi", "python-flint", "adam-robotics"):
            try:
                libs.append(f"{dist}={version(dist)}")
            except PackageNotFoundError:
                libs.append(f"{dist}=none")
        _SOURCE_KEY.append(source_key(*files, extra="|".join(libs)))
    # a plugin may register the barrier (its code is part of the constants, not of the scenario's text)
    return source_key(extra=f"{_SOURCE_KEY[0]}|{plugins.fingerprint()}|{key!r}")


def _compute(scenario: Scenario) -> StructureConstants:
    from fxtsym.bounds._barrier import barrier_constants
    from fxtsym.bounds._result import _mx_bounds, mx_workspace

    problems = tuple(workspace_problems(scenario))
    if problems:  # fxtsym.bounds.compute stops here too
        return StructureConstants(problems)
    # two links: the cheap whole set, with its check against the closed form; more: the workspace search alone
    lm = _mx_bounds(scenario, scenario.bounds)[0] if scenario.n == 2 else mx_workspace(scenario, scenario.bounds)
    return StructureConstants((), float(lm.estimate), barrier_constants(scenario).c_up)


def _disk_path(key: tuple):
    from fxtsym.codegen import cache_dir

    return cache_dir() / "bounds" / f"structure_{_disk_key(key)}.pickle"  # where fxtsym._io.disk_memo keeps it


def on_disk(scenario: Scenario) -> bool:
    """Whether the disk cache holds :func:`structure_constants` of ``scenario`` (loading it costs milliseconds).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    bool
    """
    key = structure_key(scenario)
    return key in _MEMORY or _disk_path(key).is_file()


def structure_constants(scenario: Scenario) -> StructureConstants:
    """The gain-free constants of ``scenario`` (:class:`StructureConstants`), from memory, the disk or computed.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    StructureConstants

    Raises
    ------
    RuntimeError
        The certified ``lambda_max(M_x)`` disagrees with the closed form (as :func:`fxtsym.bounds.compute`).
    """
    import time

    key = structure_key(scenario)
    got = _MEMORY.get(key)
    if got is None:
        from fxtsym._io import disk_memo

        def compute():
            t0 = time.perf_counter()
            out = _compute(scenario)
            COMPUTED["count"] += 1
            COMPUTED["seconds"] += time.perf_counter() - t0
            return out

        got = disk_memo("bounds", f"structure_{_disk_key(key)}", compute,
                        valid=lambda v: isinstance(v, StructureConstants))
        if len(_MEMORY) >= 32:
            _MEMORY.pop(next(iter(_MEMORY)))
        _MEMORY[key] = got
    return got


def rate_constants(scenario: Scenario, nn: bool, structure: StructureConstants | None = None) -> dict:
    """``alpha, beta, p, q, sigma, residual_V, T_max`` of (s3_37) for one run, as :func:`fxtsym.bounds.compute`.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The run's scenario (its gains).
    nn : bool
        The model-free (NN) law of Theorem 2 (``sigma_total``, ``T_max`` at the chosen ``v``); else the
        model-based ``v_1, v_2`` of (s3_19) with ``sigma = 0``.
    structure : StructureConstants, optional
        Of this scenario's structure (:func:`structure_constants`, computed if omitted).

    Returns
    -------
    dict
        ``which`` (``"model_free_nn"`` or ``"model_based"``), ``alpha``, ``beta``, ``p``, ``q``, ``sigma``,
        ``residual_V``, ``T_max``; NaN where the barrier breaks ``V1 <= c_up z1^2 g``.

    Raises
    ------
    ConfigError
        What :func:`fxtsym.bounds.tmax_problems` (or ``[bounds] residual_max``) refuses.
    """
    # the order of fxtsym.bounds.compute: its checks first (tmax_problems = gain_problems + workspace_problems),
    # then the same functions on the same numbers
    problems = gain_problems(scenario, None)
    if problems and structure is None:  # refused: nothing to compute
        raise ConfigError(problems + workspace_problems(scenario))
    st = structure if structure is not None else structure_constants(scenario)
    problems += list(st.problems)
    if problems:
        raise ConfigError(problems)
    settings, g = scenario.bounds, scenario.gains
    p, q, m, l = g.p_c, g.q_c, g.n, scenario.nn.nodes
    c_up = st.c_up if st.c_up is not None else 1.0
    lam = lambdas(g, l, st.lam_max_mx, lemma3_exponent=settings.lemma3_exponent, c_up=c_up)
    alpha, beta = alpha_beta(lam, p)
    _, sig_tot = sigma_bound(g, l, settings.W_bar, settings.eps_vector(m), lemma3_exponent=settings.lemma3_exponent)
    if settings.v is not None:
        vv = settings.v
    elif settings.residual_max is not None and alpha > 0 and beta > 0:
        vv = v_for_residual(alpha, beta, p, q, sig_tot, settings.residual_max)
    else:
        vv = 0.5 if sig_tot > 0 else 1.0
    if nn:
        T, om = tmax_classical(alpha, beta, p, q, vv), residual_set(alpha, beta, p, q, sig_tot, vv)
        if st.c_up is None:
            alpha = beta = T = om = math.nan
        return {"which": "model_free_nn", "alpha": alpha, "beta": beta, "p": p, "q": q, "sigma": sig_tot,
                "residual_V": om, "T_max": T}
    v1, v2 = model_based_v(lam, p)
    T = tmax_classical(v1, v2, p, q, 1.0)
    if st.c_up is None:
        v1 = v2 = T = math.nan
    return {"which": "model_based", "alpha": v1, "beta": v2, "p": p, "q": q, "sigma": 0.0, "residual_V": 0.0,
            "T_max": T}
