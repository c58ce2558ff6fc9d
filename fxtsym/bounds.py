"""Fixed-time bounds from the gains: lambda_1..lambda_6, alpha, beta, sigma, the residual set and T_max.

Implements the constants of the stability proofs of Section III and Lemma 1:

* ``lambda_1, lambda_2`` (s3_1111), ``lambda_3, lambda_4`` (s3_17), ``lambda_5, lambda_6`` (s3_31),
  ``n_1, n_2`` (Lemma 3), ``v_1, v_2`` (s3_19, model-based), ``alpha, beta`` (s3_38),
  ``sigma`` (s3_28) from a stated bound ``|w_ij| <= W_bar`` on the ideal weights and
  ``|eps_i| <= eps_bar_i`` (Assumption 1), the residual set ``Omega_x`` and ``T_max`` of (Lemma1).
* The least upper bound of the settling time of ``dV/dt <= -alpha V^p - beta V^q``,
  ``T* = Gamma(m) Gamma(1 - m) / ((p - q) alpha^m beta^(1 - m))``, ``m = (1 - q)/(p - q)``
  (substitute ``V = (beta/alpha)^(1/(p-q)) u`` in ``int_0^inf dV/(alpha V^p + beta V^q)`` and use
  ``int_0^inf u^(s-1)/(1 + u^k) du = Gamma(s/k) Gamma(1 - s/k)/k``), beside Lemma 1's classical bound.
* A certified upper bound of ``lambda_max(M_x)`` over the constrained workspace (interval
  arithmetic, :mod:`mpmath.iv`, branch and bound), which ``lambda_3, lambda_4`` need.
* Which ``lambda`` limits ``alpha`` and ``beta`` and the sensitivity ``dT_max/d log g`` of
  ``T_max`` to every gain (SymPy derivatives of the active branch of each ``min``).

Readings (the paper treats the gains as scalars; Table I gives them per axis):

* ``theta_1, theta_2, k_2, k_3`` are per axis: ``lambda_1 = n^(1-p) min_i theta1_i``,
  ``lambda_2 = min_i theta2_i``, ``lambda_min(k_2) = min_i k2_i`` (diagonal gains), etc.
* ``lambda_3, lambda_4`` use ``lambda_max(M_x)``, since ``V_2 = 1/2 z_2^T M_x z_2`` (s3_12); the paper
  prints the joint-space ``lambda_max(M)`` (both are reported).
* (s3_25) applies Lemma 3 with the exponent ``2 q_c - 1``, so ``n_1, n_2`` belong to ``2 q_c - 1``
  (``lemma3_exponent = "applied"``, default); ``"printed"`` keeps the ``n_1, n_2`` of ``q_c``.
* (s3_37) needs ``sigma + 1/2 ||eps_bar||^2`` (from (s3_36)); the paper drops the second term.
  The residual set uses the sum (``sigma_total``); ``sigma`` is (s3_28) alone.
* Workspace: the constrained set ``|x_i| < k_c_i(t)`` (with ``|k_c_i|``, see ``Readings.kc_sign``) is a
  box containing ``x = 0`` where ``J`` is singular (``q_2 = pi`` for ``l_1 = l_2``), so ``lambda_max(M_x)`` is
  unbounded on it; the default workspace is therefore the annulus ``r_min <= |x| <= r_max``
  intersected with the box (see :class:`BoundsSettings`).

Extra TOML table ``[bounds]`` (parsed here, stripped before :func:`fxtsym.config.from_dict`)::

    [bounds]
    W_bar = 1.0              # assumed |w_ij| <= W_bar for the ideal weights (s3_28)
    eps_bar = 0.1            # Assumption 1, scalar or one per axis
    v = 0.5                  # Lemma 1's v in (0, 1]; --v overrides
    residual_max = 1e-3      # or: choose the largest v with Omega_x (in V) <= residual_max
    r_min = 0.1              # annulus [m]
    r_max = 0.4
    workspace = "annulus"    # or "box" (unbounded lambda_max(M_x) for the 2-link arm)
    box = "union"            # "union" (max_t k_c: every point the state may visit) or "intersection"
    lemma3_exponent = "applied"
    rtol = 1e-6              # branch-and-bound gap of the certified bound
    simulate = true          # compare with fxtsym.sim runs in the report
"""
from __future__ import annotations

import dataclasses
import heapq
import importlib
import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from fxtsym import config as cfg
from fxtsym.config import ConfigError, Gains, Scenario
from fxtsym.plant import planar_arm_sympy

__all__ = ["BoundsSettings", "MatrixBound", "TmaxResult", "load_bounds_config", "validate", "lemma3_constants",
           "lambdas", "alpha_beta", "model_based_v", "sigma_bound", "tmax_classical", "tmax_tight",
           "residual_set", "v_for_residual", "radius_range", "lambda_max_cartesian", "lambda_max_joint",
           "lambda_max_mx_closed_form", "sensitivity", "compute", "compare_with_simulation",
           "reference_envelope", "write_report", "register_cli"]

_V_DEFAULT = 0.5


# ----------------------------------------------------------------------------- settings

@dataclass(frozen=True)
class BoundsSettings:
    """Assumptions of the bounds that the paper does not fix (TOML table ``[bounds]``)."""

    W_bar: float = 1.0
    """Assumed bound ``|w_ij| <= W_bar`` on every ideal NN weight (s3_28); an assumption, not a paper value."""
    eps_bar: tuple = (0.1, 0.1)
    """``eps_bar_i`` of Assumption 1 per axis (a scalar is broadcast); an assumption."""
    v: float | None = None
    """Lemma 1's ``v`` in ``(0, 1]``; ``None``: from ``residual_max`` if given, else 0.5."""
    residual_max: float | None = None
    """If set (and ``v`` is not): the largest ``v`` whose residual set (in ``V``) is ``<= residual_max``."""
    r_min: float = 0.1
    """Inner radius [m] of the annulus workspace. The reference of Section IV stays in
    ``0.124 <= |x_r| <= 0.226`` from the base under reading ``x0="from_q0"``, ``0.12 .. 0.48`` under ``"origin_at_q0"`` (circle of radius 0.18 moved by the admittance response to (fe);
    see :func:`reference_envelope`); 0.1 leaves a margin for the tracking error and stays clear of the
    singular ``x = 0``."""
    r_max: float = 0.55
    """Outer radius [m] (base frame); contains ``fk(q(0)) = (0, 0.3)`` and, under reading
    ``x0="origin_at_q0"`` (reference circle centred at fk(q0)), the reference's radii up to 0.52 (measured by reference_envelope). For the 2-link arm
    ``lambda_max(M_x) = m_2 + m_1/sin^2 q_2`` is largest next to the singular radius 0, so any
    ``r_max <= 0.59`` gives the same bound as 0.3."""
    workspace: str = "annulus"
    """``"annulus"`` (annulus intersected with the box) or ``"box"`` (the constrained box itself)."""
    box: str = "union"
    """Box half-widths: ``"union"`` = ``max_t |k_c_i(t)|`` (every point the constrained state may occupy
    at some time: what a bound valid along the loop needs) or ``"intersection"`` = ``min_t |k_c_i(t)|``."""
    lemma3_exponent: str = "applied"
    """``"applied"``: ``n_1, n_2`` of Lemma 3 at ``2 q_c - 1`` (how (s3_25) uses it); ``"printed"``: at ``q_c``."""
    rtol: float = 1e-6
    """Relative gap between the certified upper bound and the attained value at which branch and bound stops."""
    simulate: bool = True
    """Compare with the closed-loop runs of :mod:`fxtsym.sim` in the report."""

    def __post_init__(self):
        eb = np.atleast_1d(np.asarray(self.eps_bar, dtype=float)).reshape(-1)
        object.__setattr__(self, "eps_bar", tuple(float(x) for x in eb))

    def problems(self, n: int | None = None) -> list:
        """Every violated condition, naming the ``[bounds]`` key."""
        out = []
        if not (math.isfinite(self.W_bar) and self.W_bar >= 0):
            out.append(f"bounds W_bar must be finite and >= 0 (|w_ij| <= W_bar, s3_28), got {self.W_bar}")
        if any(not (math.isfinite(e) and e >= 0) for e in self.eps_bar):
            out.append(f"bounds eps_bar must be finite and >= 0 (Assumption 1), got {list(self.eps_bar)}")
        if n is not None and len(self.eps_bar) not in (1, n):
            out.append(f"bounds eps_bar has {len(self.eps_bar)} entries, need 1 or n = {n}")
        if self.v is not None and not (math.isfinite(self.v) and 0 < self.v <= 1):
            out.append(f"v must be in (0, 1] (Lemma 1), got {self.v}")
        if self.residual_max is not None and not (math.isfinite(self.residual_max) and self.residual_max > 0):
            out.append(f"bounds residual_max must be > 0, got {self.residual_max}")
        if not (math.isfinite(self.r_min) and self.r_min >= 0):
            out.append(f"bounds r_min must be >= 0, got {self.r_min}")
        if not (math.isfinite(self.r_max) and self.r_max > self.r_min):
            out.append(f"bounds r_max must be finite and > r_min = {self.r_min}, got {self.r_max}")
        if self.workspace not in ("annulus", "box"):
            out.append(f"bounds workspace must be 'annulus' or 'box', got {self.workspace!r}")
        if self.box not in ("union", "intersection"):
            out.append(f"bounds box must be 'union' or 'intersection', got {self.box!r}")
        if self.lemma3_exponent not in ("applied", "printed"):
            out.append(f"bounds lemma3_exponent must be 'applied' or 'printed', got {self.lemma3_exponent!r}")
        if not (1e-12 <= self.rtol <= 0.1):
            out.append(f"bounds rtol must be in [1e-12, 0.1], got {self.rtol}")
        return out

    def eps_vector(self, n: int) -> np.ndarray:
        e = np.asarray(self.eps_bar, dtype=float)
        return np.repeat(e, n) if e.size == 1 else e


_KINDS = {"W_bar": "number", "eps_bar": "numbers", "v": "number", "residual_max": "number", "r_min": "number",
          "r_max": "number", "workspace": "str", "box": "str", "lemma3_exponent": "str", "rtol": "number",
          "simulate": "bool"}
_KIND_TEXT = {"number": "number", "numbers": "number or a list of numbers", "str": "string", "bool": "boolean"}


def _settings_from_table(tbl: dict, problems: list) -> BoundsSettings:
    unknown = sorted(set(tbl) - set(_KINDS))
    if unknown:
        problems.append(f"[bounds] has unknown keys {unknown}; known: {sorted(_KINDS)}")
    kw = {}
    for k, v in tbl.items():
        kind = _KINDS.get(k)
        if kind is None:
            continue
        try:
            v = cfg.parse_number(v)
        except (ValueError, ZeroDivisionError):
            problems.append(f"[bounds] {k}: cannot read {v!r} as a number")
            continue
        isnum = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool)  # noqa: E731
        ok = {"number": isnum(v), "numbers": isnum(v) or (isinstance(v, list) and v and all(map(isnum, v))),
              "str": isinstance(v, str), "bool": isinstance(v, bool)}[kind]
        if not ok:
            problems.append(f"[bounds] {k} must be a {_KIND_TEXT[kind]}, got {v!r}")
            continue
        kw[k] = float(v) if kind == "number" else v
    return BoundsSettings(**kw)


def _raw_matrix_problems(data: dict) -> list:
    """``k_1, k_2, k_3`` given as matrices: :mod:`fxtsym.config` keeps only the diagonal, so check them here."""
    g = data.get("gains", {})
    out = []
    if not isinstance(g, dict):
        return out
    for name in ("k1", "k2", "k3"):
        try:
            a = np.asarray(g.get(name, []), dtype=float)
        except (TypeError, ValueError):
            continue
        if a.ndim != 2:
            continue
        if a.shape[0] != a.shape[1] or not np.allclose(a, a.T):
            out.append(f"{name} must be a symmetric square matrix, got {a.tolist()}")
            continue
        shift = 0.5 if name == "k1" else 0.0
        ev = np.linalg.eigvalsh(a - shift * np.eye(a.shape[0]))
        if ev.min() <= 0:
            what = "k1 - I/2 must be positive definite (s3_36)" if name == "k1" else f"{name} must be positive definite"
            out.append(f"{what}, got {name} = {a.tolist()} (eigenvalues of {name}{' - I/2' if shift else ''}: "
                       f"{[round(float(e), 6) for e in ev]})")
        if np.any(np.abs(a - np.diag(np.diag(a))) > 0):
            out.append(f"{name} has off-diagonal entries {a.tolist()}: (s3_14) is implemented with diagonal gains "
                       "(fxtsym.config keeps only the diagonal), give the diagonal")
    return out


def _raw_exponent_problems(data: dict) -> list:
    """Lemma conditions on ``p_c, q_c`` read from the raw TOML (used when Gains itself was rejected)."""
    g = data.get("gains", {}) if isinstance(data.get("gains", {}), dict) else {}
    out = []
    try:
        q = float(cfg.parse_number(g.get("q_c", Gains.q_c)))
        if 0 < q < 1 and cfg.odd_ratio(q) is None:
            out.append(f"q_c must be a ratio of odd integers (Lemmas 3, 6), got {q}")
        out += _exponent_problems(float(cfg.parse_number(g.get("p_c", Gains.p_c))), q)
    except (TypeError, ValueError, ZeroDivisionError):
        pass
    return out


def _exponent_problems(p: float, q: float) -> list:
    """Conditions beyond :meth:`Gains.problems` that the proof of Theorem 2 uses."""
    out = []
    if 0 < q < 1 and not q > 0.5:
        out.append(f"q_c must be > 1/2: (s3_25) applies Lemma 3 at 2 q_c - 1 in (0, 1) and Lemma 6 needs "
                   f"1 > q_c > 1/2, got {q}")
    if math.isfinite(p) and p > 1:
        e = 2 * p - 1
        if abs(e - round(e)) > 1e-12 or round(e) % 2 == 0:
            out.append(f"2 p_c - 1 must be an odd integer (Lemma 5 in s3_26), got p_c = {p}")
    return out


def load_bounds_config(path: str | Path | None) -> tuple:
    """``(Scenario, BoundsSettings, problems)`` from a TOML file (``None``: Table I and the defaults).

    Problems of the scenario (from :func:`fxtsym.config.from_dict`) and of ``[bounds]`` are collected,
    not raised, so that :func:`validate` can list every violation at once.
    """
    problems: list = []
    if path is None:
        return cfg.paper_scenario(), BoundsSettings(), problems
    data = cfg.read_toml(path)
    tbl = data.pop("bounds", {})
    if not isinstance(tbl, dict):
        problems.append("[bounds] must be a table")
        tbl = {}
    settings = _settings_from_table(tbl, problems)
    problems += _raw_matrix_problems(data)
    try:
        scenario = cfg.from_dict(data)
    except ConfigError as exc:
        problems += exc.problems
        problems += _raw_exponent_problems(data)
        scenario = None
    return scenario, settings, problems


def validate(scenario: Scenario | None, settings: BoundsSettings, v: float | None = None,
             problems: list | None = None) -> None:
    """Raise :class:`ConfigError` listing every violated condition (before any long work)."""
    out = list(problems or [])
    s = dataclasses.replace(settings, v=v) if v is not None else settings
    if scenario is not None:
        g = scenario.gains
        out += g.problems(require_odd_ratio=True)
        out += _exponent_problems(g.p_c, g.q_c)
        n = g.n
        if len(scenario.masses) != 2 or n != 2:
            out.append(f"tmax needs the 2-link arm of Section IV (n = 2 task axes), got {len(scenario.masses)} "
                       f"links and {n} gain axes")
        if len(scenario.constraints.offset) < n:
            out.append(f"constraints have {len(scenario.constraints.offset)} axes, gains have {n}")
        out += s.problems(n)
        if not out:
            hw = _box_half_widths(scenario, s.box)
            if any(h <= 0 for h in hw):
                out.append(f"the {s.box} box |x_i| < k_c_i is empty (half-widths {list(hw)})")
            else:
                lo, hi, _ = radius_range(scenario.lengths, hw, s, task_origin(scenario))
                if lo > hi:
                    out.append(f"workspace empty: annulus [{s.r_min}, {s.r_max}] m does not meet the box "
                               f"(corner radius {math.hypot(*hw):.4g} m) and the reach "
                               f"[{abs(scenario.lengths[0] - scenario.lengths[1])}, {sum(scenario.lengths)}] m")
    else:
        out += s.problems(None)
    seen, uniq = set(), []
    for m in out:
        if m not in seen:
            seen.add(m)
            uniq.append(m)
    if uniq:
        raise ConfigError(uniq)


# ----------------------------------------------------------------------------- constants of the proofs

def lemma3_constants(q: float) -> tuple:
    """``(n_1, n_2)`` of Lemma 3 for the exponent ``q`` (0 < q < 1)."""
    n1 = (1 / (1 + q)) * (1 - 2 ** (q - 1) + q / (1 + q) + 2 ** q * (1 - q * q) / (1 + q))
    n2 = (2 ** q - 1) / (1 + q) * (1 - 2 ** (q * (q - 1)))
    return n1, n2


def _lemma3_exponent(q: float, reading: str) -> float:
    return 2 * q - 1 if reading == "applied" else q


def lambdas(gains: Gains, nodes: int, lam_max_mx: float, *, lemma3_exponent: str = "applied") -> dict:
    """``lambda_1..lambda_6`` of (s3_1111), (s3_17), (s3_31); keys ``"1".."6"``.

    ``lam_max_mx = inf`` (unbounded ``M_x``) gives ``lambda_3 = lambda_4 = 0``.
    """
    p, q, n, l = gains.p_c, gains.q_c, gains.n, nodes
    _, n2 = lemma3_constants(_lemma3_exponent(q, lemma3_exponent))
    unb = not math.isfinite(lam_max_mx)
    return {
        "1": min(gains.theta1) * n ** (1 - p),
        "2": min(gains.theta2),
        "3": 0.0 if unb else min(gains.k2) * n ** (1 - p) / lam_max_mx ** p,
        "4": 0.0 if unb else min(gains.k3) / lam_max_mx ** q,
        "5": 2 ** p * gains.k4 * l ** (1 - p) * n ** (1 - p),
        "6": 2 ** q * gains.k5 * n2,
    }


def alpha_beta(lam: dict, p: float) -> tuple:
    """``(alpha, beta)`` of (s3_38)."""
    return 3 ** (1 - p) * min(lam["1"], lam["3"], lam["5"]), min(lam["2"], lam["4"], lam["6"])


def model_based_v(lam: dict, p: float) -> tuple:
    """``(v_1, v_2)`` of (s3_19) (Theorem 1, no NN)."""
    return 2 ** (1 - p) * min(lam["1"], lam["3"]), min(lam["2"], lam["4"])


def sigma_bound(gains: Gains, nodes: int, W_bar: float, eps_bar, *, lemma3_exponent: str = "applied") -> tuple:
    """``(sigma, sigma_total)``: (s3_28) with ``|w_ij| = W_bar`` (its worst case) and ``sigma + 1/2 ||eps_bar||^2``."""
    p, q, n = gains.p_c, gains.q_c, gains.n
    n1, _ = lemma3_constants(_lemma3_exponent(q, lemma3_exponent))
    sig = n * nodes * (gains.k4 * W_bar ** (2 * p) + gains.k5 * n1 * W_bar ** (2 * q))
    e = np.asarray(eps_bar, dtype=float)
    return sig, sig + 0.5 * float(e @ e)


def tmax_classical(alpha: float, beta: float, p: float, q: float, v: float = 1.0) -> float:
    """(Lemma1): ``1/(alpha v (p - 1)) + 1/(beta v (1 - q))`` (``inf`` if ``alpha`` or ``beta`` is 0)."""
    if alpha <= 0 or beta <= 0:
        return math.inf
    return 1 / (alpha * v * (p - 1)) + 1 / (beta * v * (1 - q))


def tmax_tight(alpha: float, beta: float, p: float, q: float) -> float:
    """Least upper bound of the settling time of ``dV/dt = -alpha V^p - beta V^q`` over all ``V(0)``.

    ``Gamma(m) Gamma(1 - m) / ((p - q) alpha^m beta^(1 - m))`` with ``m = (1 - q)/(p - q)``; it is the
    settling time from ``V(0) = inf`` and, by comparison, bounds every ``V`` with ``dV/dt <= ...``.
    """
    if alpha <= 0 or beta <= 0:
        return math.inf
    m = (1 - q) / (p - q)
    return math.gamma(m) * math.gamma(1 - m) / ((p - q) * alpha ** m * beta ** (1 - m))


def residual_set(alpha: float, beta: float, p: float, q: float, sigma: float, v: float) -> float:
    """Level ``V <= Omega`` of Lemma 1's residual set (0 if ``sigma = 0``; ``inf`` if ``v = 1`` and ``sigma > 0``)."""
    if sigma <= 0:
        return 0.0
    if v >= 1 or alpha <= 0 or beta <= 0:
        return math.inf
    return min((sigma / (alpha * (1 - v))) ** (1 / p), (sigma / (beta * (1 - v))) ** (1 / q))


def v_for_residual(alpha: float, beta: float, p: float, q: float, sigma: float, level: float) -> float:
    """Largest ``v`` (hence smallest ``T_max``) whose residual set is ``V <= level``.

    ``Omega(v) <= level`` iff ``1 - v >= min(sigma/(alpha level^p), sigma/(beta level^q))``.
    """
    if sigma <= 0:
        return 1.0
    v = 1 - sigma / max(alpha * level ** p, beta * level ** q)
    if not v > 0:
        raise ConfigError([f"bounds residual_max = {level} is unreachable: it needs v = {v:.4g} <= 0 "
                           f"(sigma = {sigma:.4g}, alpha = {alpha:.4g}, beta = {beta:.4g})"])
    return v


# ----------------------------------------------------------------------------- lambda_max(M_x)

@dataclass(frozen=True)
class MatrixBound:
    """Upper bound of a largest eigenvalue over a workspace, and how it was obtained."""

    value: float | None
    """Certified upper bound (``None`` if unbounded)."""
    lower: float | None
    """An attained value (certified lower bound of the supremum)."""
    method: str
    unbounded: bool = False
    reason: str = ""
    r_range: tuple | None = None
    c2_range: tuple | None = None
    evaluations: int = 0

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@lru_cache(maxsize=1)
def _mass_matrices_in_c2() -> dict:
    """``M`` and ``M_x`` of the 2-link arm at ``q_1 = 0`` as functions of ``c = cos q_2`` (``sin^2 = 1 - c^2``).

    ``J(q) = R(q_1) J(0, q_2)`` (planar rotation), so ``M_x(q) = R M_x(0, q_2) R^T`` has the eigenvalues
    of ``M_x(0, q_2)``; its entries contain ``sin q_2`` only as ``sin^2 q_2`` in ``M_x11`` and ``M_x12^2``.
    """
    s = planar_arm_sympy(2)
    q1, q2 = s["q"]
    c, sn = sp.Symbol("c", real=True), sp.Symbol("s", positive=True)
    rep = {sp.cos(q2): c, sp.sin(q2): sn}
    M = s["M"].subs(q1, 0).subs(rep)
    J = s["J"].subs(q1, 0).subs(rep)
    Ji = J.inv()
    Mx = (Ji.T * M * Ji).applyfunc(sp.simplify)
    one_minus = 1 - c**2

    def in_c(e):
        e = sp.simplify(sp.expand(e).subs(sn**2, one_minus))
        if e.has(sn):
            raise RuntimeError(f"M_x entry not a function of cos q2 alone: {e}")
        return e

    entries = {"Mx": (in_c(Mx[0, 0]), in_c(Mx[1, 1]), in_c(Mx[0, 1] ** 2)),
               "M": (M[0, 0], M[1, 1], M[0, 1] ** 2)}
    lam = {}
    for k, (a, d, b2) in entries.items():
        lam[k] = (a + d) / 2 + sp.sqrt(((a - d) / 2) ** 2 + b2)
    return dict(c=c, m=s["m"], l=s["l"], entries=entries, lam_max=lam)


@lru_cache(maxsize=1)
def lambda_max_mx_closed_form() -> sp.Expr:
    """``lambda_max(M_x)`` in ``c = cos q_2`` simplified by SymPy (checked: ``m_2 + m_1/(1 - c^2)``)."""
    d = _mass_matrices_in_c2()
    c, (m1, m2) = d["c"], d["m"]
    a, dd, b2 = d["entries"]["Mx"]
    disc = sp.factor(sp.simplify(((a - dd) / 2) ** 2 + b2))
    half = m1 / (2 * (1 - c**2))
    if sp.simplify(disc - half**2) != 0:
        raise RuntimeError(f"unexpected discriminant of M_x: {disc}")
    closed = sp.simplify((a + dd) / 2 + half)
    if sp.simplify(closed - (m2 + m1 / (1 - c**2))) != 0:
        raise RuntimeError(f"unexpected lambda_max(M_x): {closed}")
    return m2 + m1 / (1 - c**2)


def _iv_eval(expr, env):
    """Evaluate a SymPy expression (Add/Mul/Pow/Symbol/Number) in :mod:`mpmath.iv` interval arithmetic."""
    from mpmath import iv

    if expr.is_Symbol:
        return env[expr]
    if expr.is_Integer:
        return iv.mpf(int(expr))
    if expr.is_Rational:
        return iv.mpf(int(expr.p)) / iv.mpf(int(expr.q))
    if expr.is_Float:
        return iv.mpf(str(expr))
    if expr.is_Add:
        out = iv.mpf(0)
        for a in expr.args:
            out = out + _iv_eval(a, env)
        return out
    if expr.is_Mul:
        out = iv.mpf(1)
        for a in expr.args:
            out = out * _iv_eval(a, env)
        return out
    if expr.is_Pow:
        base, ex = expr.args
        b = _iv_eval(base, env)
        if ex.is_Integer:
            k = int(ex)
            # iv's x**k is the exact range (x**2 of [-1, 2] is [0, 4]); negative k via the reciprocal
            return b ** k if k >= 0 else iv.mpf(1) / (b ** (-k))
        if ex == sp.Rational(1, 2):
            return iv.sqrt(b)
        return iv.exp(_iv_eval(ex, env) * iv.log(b))
    raise TypeError(f"interval evaluation does not support {type(expr).__name__}: {expr}")


def task_origin(scenario: Scenario) -> tuple:
    """Base-frame position of the task-space origin: ``fk(q0)`` under reading ``x0="origin_at_q0"``, else 0.

    ``lambda(M_x)`` depends on the base-frame radius ``|x + origin|`` (through ``q2``), not on ``|x|``.
    """
    if getattr(scenario.readings, "x0", "from_q0") != "origin_at_q0":
        return (0.0, 0.0)
    q0 = scenario.sim.q0
    l1, l2 = scenario.lengths
    return (l1 * math.cos(q0[0]) + l2 * math.cos(q0[0] + q0[1]), l1 * math.sin(q0[0]) + l2 * math.sin(q0[0] + q0[1]))


def _box_half_widths(scenario: Scenario, box: str) -> tuple:
    """``min_t`` or ``max_t`` of ``|k_c_i(t)|`` for (kc) = ``offset + amp cos(freq t + phase)``."""
    c = scenario.constraints
    out = []
    for i in range(scenario.gains.n):
        o, a, f, ph = c.offset[i], abs(c.amp[i]), c.freq[i], c.phase[i]
        if f == 0:
            val = abs(o + a * math.cos(ph))
            out.append(val)
        elif box == "union":
            out.append(abs(o) + a)
        else:
            out.append(max(abs(o) - a, 0.0))
    return tuple(out)


def radius_range(lengths, half_widths, settings: BoundsSettings, center=(0.0, 0.0)) -> tuple:
    """``(r_lo, r_hi, singular_reason)``: the base-frame radii of the workspace and why ``J`` is singular on it.

    The box (centred at ``center``, the task origin in the base frame) is convex, so the radii it
    meets form the interval from its distance to the base to its farthest corner; the arm reaches
    ``|l_1 - l_2| <= r <= l_1 + l_2``; ``det J = l_1 l_2 sin q_2`` vanishes exactly at both reach radii.
    """
    l1, l2 = lengths
    r_in, r_out = abs(l1 - l2), l1 + l2
    near = math.hypot(*(max(0.0, abs(c) - h) for c, h in zip(center, half_widths)))
    corner = math.hypot(*(abs(c) + h for c, h in zip(center, half_widths)))
    if settings.workspace == "box":
        lo, hi = max(r_in, near), min(corner, r_out)
    else:
        lo, hi = max(settings.r_min, r_in, near), min(settings.r_max, corner, r_out)
    reasons = []
    if lo <= r_in <= hi:
        reasons.append(f"|x| = |l1 - l2| = {r_in:g} m (q2 = pi, det J = l1 l2 sin q2 = 0"
                       + (", i.e. x = 0" if r_in == 0 else "") + ") lies in the workspace")
    if lo <= r_out <= hi:
        reasons.append(f"|x| = l1 + l2 = {r_out:g} m (q2 = 0, det J = 0) is in the closure of the workspace")
    return lo, hi, "; ".join(reasons)


def _c2_interval(r, l1, l2):
    from mpmath import iv

    L1, L2 = iv.mpf(repr(l1)), iv.mpf(repr(l2))
    return (r * r - L1 * L1 - L2 * L2) / (2 * L1 * L2)


def _certified_max(lam_expr, env_fixed: dict, c_sym, lengths, r_lo: float, r_hi: float, rtol: float,
                   *, cells: int = 16, max_evals: int = 20000) -> tuple:
    """Branch and bound: certified ``sup`` of ``lam(c(r))`` over ``r in [r_lo, r_hi]``.

    Upper bounds from interval evaluation on cells, lower bounds from (interval) point evaluations;
    the cell with the largest upper bound is bisected until ``U - L <= rtol L``.
    Returns ``(upper, lower, evaluations)``.
    """
    from mpmath import iv

    l1, l2 = lengths

    def upper(a, b):
        env = dict(env_fixed)
        env[c_sym] = _c2_interval(iv.mpf([a, b]), l1, l2)
        val = _iv_eval(lam_expr, env)
        return math.nextafter(float(val.b), math.inf)  # float() rounds to nearest: step outward

    def point(r):
        env = dict(env_fixed)
        env[c_sym] = _c2_interval(iv.mpf(r), l1, l2)
        return math.nextafter(float(_iv_eval(lam_expr, env).a), -math.inf)

    # 113-bit intervals: near a singular radius 1 - cos^2 q2 cancels catastrophically in double precision
    old_prec, iv.prec = iv.prec, 113
    try:
        edges = np.linspace(r_lo, r_hi, cells + 1) if r_hi > r_lo else np.array([r_lo, r_lo])
        heap, lower, evals = [], -math.inf, 0
        for a, b in zip(edges[:-1], edges[1:]):
            u = upper(float(a), float(b))
            lower = max(lower, point(float(a)), point(float(b)), point(0.5 * (a + b)))
            evals += 4
            heapq.heappush(heap, (-u, float(a), float(b)))
        while True:
            negu, a, b = heapq.heappop(heap)
            u = -negu
            if u - lower <= rtol * abs(lower) or b - a <= 1e-15 * max(1.0, abs(b)):
                heapq.heappush(heap, (negu, a, b))
                break
            if evals > max_evals:
                raise RuntimeError(f"certified bound did not converge in {max_evals} evaluations "
                                   f"(gap {u - lower:.3g}); the matrix may be unbounded near r = {a:.6g}")
            m = 0.5 * (a + b)
            lower = max(lower, point(m))
            for lo_, hi_ in ((a, m), (m, b)):
                heapq.heappush(heap, (-upper(lo_, hi_), lo_, hi_))
            evals += 3
    finally:
        iv.prec = old_prec
    top = -heap[0][0]
    return top, lower, evals


def _env(scenario: Scenario):
    from mpmath import iv

    d = _mass_matrices_in_c2()
    env = {}
    for sym, val in zip(d["m"], scenario.masses):
        env[sym] = iv.mpf(repr(float(val)))
    for sym, val in zip(d["l"], scenario.lengths):
        env[sym] = iv.mpf(repr(float(val)))
    return d, env


def lambda_max_cartesian(scenario: Scenario, settings: BoundsSettings) -> MatrixBound:
    """Certified upper bound of ``lambda_max(M_x)`` (eq4) over the workspace of ``settings``.

    ``lambda(M_x)`` depends on ``q_2`` only and ``|x|^2 = l_1^2 + l_2^2 + 2 l_1 l_2 cos q_2``, so the
    workspace reduces to its range of radii; both elbow branches share ``sin^2 q_2``.
    """
    hw = _box_half_widths(scenario, settings.box)
    lo, hi, reason = radius_range(scenario.lengths, hw, settings, task_origin(scenario))
    l1, l2 = scenario.lengths
    c_rng = tuple(min(1.0, max(-1.0, (r**2 - l1**2 - l2**2) / (2 * l1 * l2))) for r in (lo, hi))
    where = (f"{settings.workspace}: box |x_i| < {settings.box} of |k_c_i(t)| = {[round(h, 6) for h in hw]}"
             + ("" if settings.workspace == "box" else f" intersected with {settings.r_min} <= |x| <= {settings.r_max}"))
    if reason:
        return MatrixBound(None, None, f"unbounded on {where}", True, reason, (lo, hi), c_rng)
    d, env = _env(scenario)
    up, low, ev = _certified_max(d["lam_max"]["Mx"], env, d["c"], scenario.lengths, lo, hi, settings.rtol)
    method = (f"interval arithmetic (mpmath.iv, outward rounding) with branch and bound over "
              f"|x| in [{lo:.6g}, {hi:.6g}] m (cos q2 in [{c_rng[0]:.6g}, {c_rng[1]:.6g}]), rel. gap <= "
              f"{settings.rtol:g}, {ev} interval evaluations; lambda(M_x) depends on q2 only "
              f"(J = R(q1) J(0, q2)) and q2 on |x| only; workspace = {where}")
    return MatrixBound(up, low, method, False, "", (lo, hi), c_rng, ev)


def lambda_max_joint(scenario: Scenario, settings: BoundsSettings | None = None) -> MatrixBound:
    """Certified ``lambda_max(M)`` of the joint-space mass matrix: over all ``q`` (``settings=None``) or the workspace."""
    d, env = _env(scenario)
    l1, l2 = scenario.lengths
    if settings is None:
        lo, hi, where = abs(l1 - l2), l1 + l2, "all q"
    else:
        lo, hi, _ = radius_range(scenario.lengths, _box_half_widths(scenario, settings.box), settings,
                                 task_origin(scenario))
        where = f"the {settings.workspace} workspace"
    rtol = settings.rtol if settings is not None else 1e-6
    up, low, ev = _certified_max(d["lam_max"]["M"], env, d["c"], scenario.lengths, lo, hi, rtol)
    return MatrixBound(up, low, f"interval arithmetic with branch and bound over {where} "
                                f"(|x| in [{lo:.6g}, {hi:.6g}] m)", False, "", (lo, hi), None, ev)


# ----------------------------------------------------------------------------- sensitivity (SymPy)

def _branch_tables(gains: Gains, nodes: int, lemma3_exponent: str):
    """Symbols and the smooth branches of every ``min`` in ``alpha, beta, v_1, v_2``."""
    n = gains.n
    S = {}
    for name in ("theta1", "theta2", "k2", "k3"):
        for i in range(n):
            S[f"{name}[{i + 1}]"] = sp.Symbol(f"{name}_{i + 1}", positive=True)
    for name in ("k4", "k5"):
        S[name] = sp.Symbol(name, positive=True)
    S["lambda_max_Mx"] = sp.Symbol("Lambda", positive=True)
    S["p_c"], S["q_c"] = sp.Symbol("p", positive=True), sp.Symbol("q", positive=True)
    p, q, Lam = S["p_c"], S["q_c"], S["lambda_max_Mx"]
    qq = 2 * q - 1 if lemma3_exponent == "applied" else q
    n2 = (2**qq - 1) / (1 + qq) * (1 - 2 ** (qq * (qq - 1)))
    br = {
        "1": {f"theta1[{i + 1}]": S[f"theta1[{i + 1}]"] * n ** (1 - p) for i in range(n)},
        "2": {f"theta2[{i + 1}]": S[f"theta2[{i + 1}]"] for i in range(n)},
        "3": {f"k2[{i + 1}]": S[f"k2[{i + 1}]"] * n ** (1 - p) / Lam**p for i in range(n)},
        "4": {f"k3[{i + 1}]": S[f"k3[{i + 1}]"] / Lam**q for i in range(n)},
        "5": {"k4": 2**p * S["k4"] * sp.Integer(nodes) ** (1 - p) * n ** (1 - p)},
        "6": {"k5": 2**q * S["k5"] * n2},
    }
    vals = {S["p_c"]: gains.p_c, S["q_c"]: gains.q_c, S["k4"]: gains.k4, S["k5"]: gains.k5}
    for name in ("theta1", "theta2", "k2", "k3"):
        for i, x in enumerate(getattr(gains, name)):
            vals[S[f"{name}[{i + 1}]"]] = x
    return S, br, vals


_GAIN_VECTORS = ("theta1", "theta2", "k2", "k3", "kappa1", "k1")


def sensitivity(gains: Gains, nodes: int, lam_max_mx: float, v: float, *,
                lemma3_exponent: str = "applied") -> dict:
    """``dT_max/d log g`` for raising each gain ``g`` (right derivative through the active ``min`` branches).

    ``T = A/a + B/b`` with ``a = c min_j f_j``, ``b = min_k h_k`` (smooth branches ``f_j, h_k``): for a
    direction ``d``, ``D_d T = max over active (j, k) of D_d T_jk`` (``T`` decreases in ``a``, ``b``, and the
    right derivative of a ``min`` is the min over the active branches). Ties (e.g. equal
    ``theta2`` on both axes) make raising one component alone ineffective (0), so whole gain vectors
    are reported too. ``p_c``, ``q_c`` rows are ``dT/d value`` (formal: they must stay admissible).

    Returns ``{"model_free": rows, "model_based": rows}``; each row has ``gain, value, dT, kind, active``.
    """
    if not math.isfinite(lam_max_mx):
        return {"model_free": [], "model_based": [], "note": "T_max is infinite (lambda_max(M_x) unbounded)"}
    S, br, vals = _branch_tables(gains, nodes, lemma3_exponent)
    vals = dict(vals)
    vals[S["lambda_max_Mx"]] = lam_max_mx
    p, q = S["p_c"], S["q_c"]
    vv = sp.Float(v)

    def active(groups):
        items = [(lbl, name, e) for lbl in groups for name, e in br[lbl].items()]
        num = [(lbl, name, e, float(e.subs(vals))) for lbl, name, e in items]
        mn = min(x[3] for x in num)
        return [x for x in num if x[3] <= mn * (1 + 1e-12)]

    def rows_for(kind):
        if kind == "model_free":
            A = active(("1", "3", "5"))
            B = active(("2", "4", "6"))
            ca_, vuse = 3 ** (1 - p), vv
        else:
            A = active(("1", "3"))
            B = active(("2", "4"))
            ca_, vuse = 2 ** (1 - p), sp.Integer(1)
        combos = [(a, b, 1 / (ca_ * a[2] * vuse * (p - 1)) + 1 / (b[2] * vuse * (1 - q))) for a in A for b in B]
        T0 = float(combos[0][2].subs(vals))

        def dir_deriv(direction):  # {symbol: weight}: sum_s w_s dT/ds
            out = []
            for _, _, T in combos:
                out.append(float(sum(w * sp.diff(T, s_) for s_, w in direction.items()).subs(vals)))
            return max(out)

        rows = []
        labels = {"1": "lambda1", "2": "lambda2", "3": "lambda3", "4": "lambda4", "5": "lambda5", "6": "lambda6"}
        act = "alpha/v1 <- " + ", ".join(f"{labels[a[0]]}({a[1]})" for a in A) + "; beta/v2 <- " + \
              ", ".join(f"{labels[b[0]]}({b[1]})" for b in B)
        for vec in ("theta1", "theta2", "k2", "k3"):
            comp = [k for k in S if k.startswith(vec + "[")]
            for k in comp:
                rows.append(dict(gain=k, value=vals[S[k]], dT=dir_deriv({S[k]: S[k]}), kind="log"))
            rows.append(dict(gain=vec, value=[vals[S[k]] for k in comp],
                             dT=dir_deriv({S[k]: S[k] for k in comp}), kind="log (whole vector)"))
        for k in ("k4", "k5"):
            rows.append(dict(gain=k, value=vals[S[k]], dT=dir_deriv({S[k]: S[k]}), kind="log"))
        for k in ("kappa1", "k1"):
            rows.append(dict(gain=k, value=list(getattr(gains, k)), dT=0.0,
                             kind="log (does not enter lambda_1..lambda_6)"))
        rows.append(dict(gain="lambda_max_Mx", value=lam_max_mx,
                         dT=dir_deriv({S["lambda_max_Mx"]: S["lambda_max_Mx"]}), kind="log (not a gain)"))
        rows.append(dict(gain="p_c", value=gains.p_c, dT=dir_deriv({p: 1}), kind="d/d value (exponent)"))
        rows.append(dict(gain="q_c", value=gains.q_c, dT=dir_deriv({q: 1}), kind="d/d value (exponent)"))
        for r in rows:
            r["active"] = act
        return rows, T0

    mf, T_mf = rows_for("model_free")
    mb, T_mb = rows_for("model_based")
    return {"model_free": mf, "model_based": mb, "T_model_free": T_mf, "T_model_based": T_mb}


def _most_sensitive(rows: list) -> str | None:
    """Gain (scalar or whole vector) whose increase cuts ``T_max`` fastest per e-fold."""
    cand = [r for r in rows if r["kind"] in ("log", "log (whole vector)") and r["dT"] < 0]
    if not cand:
        return None
    return min(cand, key=lambda r: r["dT"])["gain"]


# ----------------------------------------------------------------------------- result

@dataclass
class TmaxResult:
    """Every number of ``fxtsym tmax`` (see :meth:`to_json`)."""

    source: str
    settings: BoundsSettings
    p: float
    q: float
    n: int
    nodes: int
    lam: dict
    lam_printed_M: dict
    n1: float
    n2: float
    lemma3: dict
    alpha: float
    beta: float
    sigma: float
    sigma_total: float
    v: float
    v_choice: str
    T_max: float
    T_tight: float
    residual_V: float
    residual_V_printed_sigma: float
    model_based: dict
    lam_max_Mx: MatrixBound
    lam_max_Mx_box: MatrixBound
    lam_max_M: MatrixBound
    limiting: dict
    sens: dict
    v_curve: list
    envelope: dict
    closed_form_value: float | None = None
    notes: list = field(default_factory=list)
    simulation: dict | None = None

    def to_json(self) -> dict:
        def num(x):
            if isinstance(x, float) and not math.isfinite(x):
                return None
            return x

        return {
            "source": self.source,
            "assumptions": {k: v for k, v in dataclasses.asdict(self.settings).items()},
            "readings": {"theta": "per axis; lambda_1 = n^(1-p) min_i theta1_i, lambda_2 = min_i theta2_i",
                         "mass_matrix": "lambda_max(M_x) (V_2 = 1/2 z2^T M_x z2); paper prints lambda_max(M)",
                         "lemma3_exponent": self.settings.lemma3_exponent,
                         "sigma": "sigma of (s3_28); sigma_total = sigma + 1/2 ||eps_bar||^2 is used in the residual set"},
            "p_c": self.p, "q_c": self.q, "n": self.n, "l": self.nodes,
            "lambda": {k: num(v) for k, v in self.lam.items()},
            "lambda_with_joint_space_M": {k: num(v) for k, v in self.lam_printed_M.items()},
            "n1": self.n1, "n2": self.n2, "lemma3": self.lemma3,
            "alpha": self.alpha, "beta": self.beta,
            "sigma": self.sigma, "sigma_total": self.sigma_total,
            "v": self.v, "v_choice": self.v_choice,
            "T_max": num(self.T_max), "T_tight": num(self.T_tight),
            "T_tight_same_v": num(self.T_tight / self.v) if math.isfinite(self.T_tight) else None,
            "conservatism_T_max_over_T_tight_same_v": (num(self.T_max * self.v / self.T_tight)
                                                       if math.isfinite(self.T_tight) else None),
            "residual_set": {"V_le": num(self.residual_V),
                             "z1_inf_le": num(math.sqrt(2 * self.residual_V)) if math.isfinite(self.residual_V) else None,
                             "V_le_with_printed_sigma": num(self.residual_V_printed_sigma)},
            "model_based": {k: num(v) if isinstance(v, float) else v for k, v in self.model_based.items()},
            "lambda_max_Mx": {"value": self.lam_max_Mx.value, "method": self.lam_max_Mx.method,
                              "attained": self.lam_max_Mx.lower, "unbounded": self.lam_max_Mx.unbounded,
                              "reason": self.lam_max_Mx.reason, "r_range": self.lam_max_Mx.r_range,
                              "closed_form": "m2 + m1 / sin(q2)^2 (SymPy, 2-link point-mass arm)",
                              "closed_form_value": self.closed_form_value,
                              "box": self.lam_max_Mx_box.as_dict()},
            "lambda_max_M": self.lam_max_M.as_dict(),
            "limiting": self.limiting,
            "sensitivity": self.sens,
            "v_curve": [{k: num(v) for k, v in row.items()} for row in self.v_curve],
            "x_r_envelope": self.envelope,
            "notes": self.notes,
            "simulation": self.simulation,
        }


def _argmin_label(d: dict, keys) -> list:
    mn = min(d[k] for k in keys)
    return [f"lambda{k}" for k in keys if d[k] <= mn * (1 + 1e-12)]


def reference_envelope(scenario: Scenario) -> dict:
    """Range of ``|x_r(t)|`` of (eq10) over the run and ``|x(0)|`` (justifies the default annulus)."""
    out = {}
    try:
        adm = importlib.import_module("fxtsym.admittance")
        t, xr, _ = adm.reference_trajectory(scenario, scenario.sim.t_final, 0.01)
        o = task_origin(scenario)
        r = np.hypot(xr[:, 0] + o[0], xr[:, 1] + o[1])
        out.update(r_min=float(r.min()), r_max=float(r.max()), method="fxtsym.admittance.reference_trajectory, dt 0.01")
    except (ImportError, AttributeError, TypeError, ValueError) as exc:
        out.update(r_min=None, r_max=None, method=f"not available ({exc})")
    q0 = scenario.sim.q0
    l1, l2 = scenario.lengths
    x0 = (l1 * math.cos(q0[0]) + l2 * math.cos(q0[0] + q0[1]), l1 * math.sin(q0[0]) + l2 * math.sin(q0[0] + q0[1]))
    out["x0"] = x0
    out["r_x0"] = math.hypot(*x0)
    return out


def compute(scenario: Scenario | None = None, settings: BoundsSettings | None = None, *, v: float | None = None,
            source: str = "paper (Table I)", problems: list | None = None, simulate: bool = False,
            envelope: bool = True) -> TmaxResult:
    """All bounds for ``scenario`` (Table I by default); validates everything first (:func:`validate`)."""
    settings = settings or BoundsSettings()
    if scenario is None and not problems:
        scenario = cfg.paper_scenario()
    validate(scenario, settings, v, problems)
    if v is not None:
        settings = dataclasses.replace(settings, v=v)
    g = scenario.gains
    p, q, n, l = g.p_c, g.q_c, g.n, scenario.nn.nodes
    notes = []

    box_settings = dataclasses.replace(settings, workspace="box")
    lm_box = lambda_max_cartesian(scenario, box_settings)
    lm = lm_box if settings.workspace == "box" else lambda_max_cartesian(scenario, settings)
    lm_joint = lambda_max_joint(scenario)
    Lam = lm.value if lm.value is not None else math.inf
    closed_value = None
    if not lm.unbounded:
        # cross-check of the certified bound: the closed form is largest at the end of the c range with max |c|
        cf = lambda_max_mx_closed_form()
        d = _mass_matrices_in_c2()
        cf = cf.subs(dict(zip(d["m"], scenario.masses)))
        closed_value = max(float(cf.subs(d["c"], cc)) for cc in lm.c2_range)
        if not (lm.lower * (1 - 1e-9) <= closed_value <= lm.value * (1 + 1e-12)):
            raise RuntimeError(f"certified lambda_max(M_x) [{lm.lower}, {lm.value}] disagrees with the closed form "
                               f"{closed_value}")

    lam = lambdas(g, l, Lam, lemma3_exponent=settings.lemma3_exponent)
    lam_M = lambdas(g, l, lm_joint.value, lemma3_exponent=settings.lemma3_exponent)
    qq = _lemma3_exponent(q, settings.lemma3_exponent)
    n1, n2 = lemma3_constants(qq)
    lemma3 = {"exponent_used": qq,
              "printed": dict(zip(("n1", "n2"), lemma3_constants(q)), exponent=q),
              "applied": dict(zip(("n1", "n2"), lemma3_constants(2 * q - 1)), exponent=2 * q - 1)}
    alpha, beta = alpha_beta(lam, p)
    sig, sig_tot = sigma_bound(g, l, settings.W_bar, settings.eps_vector(n), lemma3_exponent=settings.lemma3_exponent)

    if settings.v is not None:
        vv, choice = settings.v, "given (--v or [bounds] v)"
    elif settings.residual_max is not None and alpha > 0 and beta > 0:
        vv = v_for_residual(alpha, beta, p, q, sig_tot, settings.residual_max)
        choice = f"largest v with residual set V <= [bounds] residual_max = {settings.residual_max:g}"
    else:
        # T_max decreases in v while the residual set grows without bound as v -> 1: no v minimises both
        vv, choice = (_V_DEFAULT, "default 0.5 (no v minimises both T_max and the residual set)") \
            if sig_tot > 0 else (1.0, "sigma = 0: v = 1")
    T = tmax_classical(alpha, beta, p, q, vv)
    Tt = tmax_tight(alpha, beta, p, q)
    om = residual_set(alpha, beta, p, q, sig_tot, vv)
    om_printed = residual_set(alpha, beta, p, q, sig, vv)
    if sig_tot > 0 and vv >= 1:
        notes.append("v = 1 with sigma > 0: Lemma 1 gives no residual set (Omega_x is the whole space)")

    v1, v2 = model_based_v(lam, p)
    mb = {"v1": v1, "v2": v2, "sigma": 0.0, "v": 1.0, "T_max": tmax_classical(v1, v2, p, q, 1.0),
          "T_tight": tmax_tight(v1, v2, p, q), "residual_V": 0.0,
          "note": "(s3_14) with F_x in u (Theorem 1); with F unknown (reading model_based_known='all_but_F') "
                  "-z2^T F_x adds a residual that this bound does not cover"}

    sens = sensitivity(g, l, Lam, vv, lemma3_exponent=settings.lemma3_exponent)
    limiting = {}
    if math.isfinite(T):
        term_a, term_b = 1 / (alpha * vv * (p - 1)), 1 / (beta * vv * (1 - q))
        limiting = {"alpha": _argmin_label(lam, ("1", "3", "5")), "beta": _argmin_label(lam, ("2", "4", "6")),
                    "v1": _argmin_label(lam, ("1", "3")), "v2": _argmin_label(lam, ("2", "4")),
                    "T_max_terms": {"1/(alpha v (p-1))": term_a, "1/(beta v (1-q))": term_b},
                    "dominant_term": "alpha" if term_a >= term_b else "beta",
                    "most_sensitive_gain": _most_sensitive(sens["model_free"]),
                    "most_sensitive_gain_model_based": _most_sensitive(sens["model_based"])}
    else:
        limiting = {"alpha": ["lambda3"], "beta": ["lambda4"],
                    "reason": "lambda_max(M_x) unbounded on the workspace: lambda3 = lambda4 = 0, T_max = inf"}

    vs = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99, 1.0]
    curve = [{"v": x, "T_max": tmax_classical(alpha, beta, p, q, x),
              "residual_V": residual_set(alpha, beta, p, q, sig_tot, x)} for x in vs]

    hw_max = max(_box_half_widths(scenario, "union"))
    if math.isfinite(om) and math.sqrt(2 * om) > 2 * hw_max:
        notes.append(f"the residual set V <= {om:.4g} allows |z1_i| up to {math.sqrt(2 * om):.3g} m, more than the "
                     f"width {2 * hw_max:.3g} m of the constrained box: with these gains Lemma 1 says nothing "
                     f"about the final tracking error (the barrier keeps x in the box anyway)")
    if scenario.readings.kc_sign == "literal":
        notes.append("kc_sign = 'literal': the printed set |x2| <= k_c2 < 0 is empty; the workspace uses |k_c|")
    if lm.unbounded:
        notes.append(f"lambda_max(M_x) unbounded: {lm.reason}; set [bounds] workspace = 'annulus'")
    env = reference_envelope(scenario) if envelope else {}
    if env.get("r_min") is not None and settings.workspace == "annulus":
        inside = settings.r_min <= env["r_min"] and env["r_max"] <= settings.r_max
        inside0 = settings.r_min <= env["r_x0"] <= settings.r_max
        env["inside_annulus"] = bool(inside and inside0)
        if not env["inside_annulus"]:
            notes.append(f"the reference envelope |x_r| in [{env['r_min']:.4g}, {env['r_max']:.4g}] m or |x(0)| = "
                         f"{env['r_x0']:.4g} m leaves the annulus [{settings.r_min}, {settings.r_max}] m")
    res = TmaxResult(source, settings, p, q, n, l, lam, lam_M, n1, n2, lemma3, alpha, beta, sig, sig_tot, vv,
                     choice, T, Tt, om, om_printed, mb, lm, lm_box, lm_joint, limiting, sens, curve, env,
                     closed_value, notes)
    if simulate:
        res.simulation = compare_with_simulation(scenario, res)
    return res


# ----------------------------------------------------------------------------- simulation comparison

def _sim_controller_names(sim) -> list:
    """The fixed-time controllers of :mod:`fxtsym.sim` (model-based and with NN)."""
    names = getattr(sim, "CONTROLLERS", None)
    if names is None or callable(names):
        return ["fxt", "fxt-nn"]

    def key(s):
        return "".join(ch for ch in str(s).lower() if ch.isalnum())

    return [s for s in names if key(s) in ("fxt", "fxtnn", "fxttviblf", "fxttviblfnn")] or list(names)


def _entry_times(t, V, level):
    inside = V <= level
    first = float(t[np.argmax(inside)]) if inside.any() else None
    stay = None
    if inside.any() and inside[-1]:
        last_out = np.where(~inside)[0]
        stay = float(t[last_out[-1] + 1]) if last_out.size else float(t[0])
    return first, stay


def _visited_bounds(scenario: Scenario, res: TmaxResult, r_lo: float, r_hi: float, nn: bool) -> dict:
    """Certified ``lambda_max(M_x)`` and the resulting ``T_max`` over the radii a run actually visited."""
    st_ = dataclasses.replace(res.settings, workspace="annulus", r_min=r_lo, r_max=max(r_hi, r_lo * (1 + 1e-9)))
    mb = lambda_max_cartesian(scenario, st_)
    if mb.unbounded:
        return {"lambda_max_Mx_visited": None, "T_max_visited": math.inf, "visited_reason": mb.reason}
    g = scenario.gains
    lam = lambdas(g, scenario.nn.nodes, mb.value, lemma3_exponent=res.settings.lemma3_exponent)
    if nn:
        a, b = alpha_beta(lam, g.p_c)
        T = tmax_classical(a, b, g.p_c, g.q_c, res.v)
    else:
        a, b = model_based_v(lam, g.p_c)
        T = tmax_classical(a, b, g.p_c, g.q_c, 1.0)
    return {"lambda_max_Mx_visited": mb.value, "T_max_visited": T}


def _run(sim, scenario: Scenario, name: str, fallback: bool) -> tuple:
    """``(SimResult | None, mode, error)``: the simulation issue's default run, else continuous CVODES."""
    try:
        return sim.simulate(scenario, name), "default (fxtsym.sim defaults)", None
    except Exception as exc:  # noqa: BLE001 - a failing run is reported, not fatal for the bounds
        err = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    if not fallback:
        return None, "default", err
    # the residual set is entered before the human force starts at t_on; CVODES on the continuous loop
    t_end = min(scenario.sim.t_final, scenario.admittance.t_on)
    try:
        r = sim.simulate(scenario, name, control="continuous", integrator="cvodes", t_final=t_end)
    except Exception as exc:  # noqa: BLE001
        return None, "default and continuous CVODES fallback", err + f"; fallback: {type(exc).__name__}: {exc}"
    return r, f"continuous CVODES on [0, {t_end:g}] s (the default run failed: {err[:160]})", None


def compare_with_simulation(scenario: Scenario, res: TmaxResult, *, fallback: bool = True) -> dict:
    """Times at which the closed loop's ``V`` enters the residual set, beside ``T_max`` (lazy :mod:`fxtsym.sim`).

    Also the radii ``|x(t)|`` the run visits and the certified ``lambda_max(M_x)`` and ``T_max`` over them:
    the bound only covers a run that stays in the workspace it was computed for.
    """
    try:
        sim = importlib.import_module("fxtsym.sim")
    except ModuleNotFoundError as exc:
        if exc.name not in ("fxtsym.sim",):
            return {"available": False, "reason": f"simulation not available ({exc})"}
        return {"available": False, "reason": "simulation not available (fxtsym.sim is not installed yet)"}
    if not hasattr(sim, "simulate"):
        return {"available": False, "reason": "simulation not available (fxtsym.sim has no simulate())"}
    runs = []
    for name in _sim_controller_names(sim):
        r, mode, err = _run(sim, scenario, name, fallback)
        if r is None:
            runs.append({"controller": str(name), "mode": mode, "error": err})
            continue
        t = np.asarray(r.t, dtype=float).ravel()
        V = np.asarray(r.V1, dtype=float).ravel() + np.asarray(r.V2, dtype=float).ravel()
        nn = "nn" in str(name).lower()
        level = res.residual_V if nn else res.model_based["residual_V"]
        T_bound = res.T_max if nn else res.model_based["T_max"]
        row = {"controller": str(name), "mode": mode, "t_final": float(t[-1]), "V": "V1 + V2", "V0": float(V[0]),
               "V_end": float(V[-1]), "V_min": float(np.min(V)), "residual_V": level, "T_max": T_bound}
        row["t_enter"], row["t_enter_and_stay"] = _entry_times(t, V, level)
        V3 = getattr(r, "V3", None)
        if nn and V3 is not None:
            V3 = np.asarray(V3, dtype=float).ravel()
            if V3.size == V.size and np.all(np.isfinite(V3)):
                # fxtsym.sim's V3 takes the ideal weights as 0 (not the W_bar of sigma)
                row["t_enter_V1_V2_V3"], row["t_enter_and_stay_V1_V2_V3"] = _entry_times(t, V + V3, level)
        z1 = getattr(r, "z1", None)
        if z1 is not None and math.isfinite(level):
            z1 = np.asarray(z1, dtype=float)
            z1 = z1 if z1.ndim == 2 and z1.shape[0] == t.size else z1.T
            # sigma = 0 (model-based): Omega = {0}; 1 mm stands in for "converged"
            zlev = math.sqrt(2 * level) if level > 0 else 1e-3
            row["z1_level"] = zlev
            row["t_z1_enter"], row["t_z1_enter_and_stay"] = _entry_times(t, np.max(np.abs(z1), axis=1), zlev)
        for frac in (1e-2, 1e-4):
            row[f"t_V_below_{frac:g}_V0"] = _entry_times(t, V, frac * V[0])[0]
        x = getattr(r, "x", None)
        if x is not None:
            x = np.asarray(x, dtype=float)
            x = x if x.shape[-1] == 2 else x.T
            o = task_origin(scenario)
            rad = np.hypot(x[:, 0] + o[0], x[:, 1] + o[1])
            row["radius_range"] = (float(rad.min()), float(rad.max()))
            if res.settings.workspace == "annulus":
                row["inside_annulus"] = bool(res.settings.r_min <= rad.min() and rad.max() <= res.settings.r_max)
            row.update(_visited_bounds(scenario, res, float(rad.min()), float(rad.max()), nn))
        runs.append(row)
    return {"available": True, "runs": runs}


# ----------------------------------------------------------------------------- report

def _f(x, d=4) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        if not math.isfinite(x):
            return "∞"
        if x == 0:
            return "0"
        return f"{x:.{d}g}"
    return str(x)


def table_rows(res: TmaxResult) -> list:
    """``(quantity, where, value)`` rows of the summary table."""
    L = res.lam
    rows = [("lambda_1", "s3_1111: n^(1-p) min theta1_i", L["1"]),
            ("lambda_2", "s3_1111: min theta2_i", L["2"]),
            ("lambda_3", "s3_17: min k2_i n^(1-p) / lambda_max(M_x)^p", L["3"]),
            ("lambda_4", "s3_17: min k3_i / lambda_max(M_x)^q", L["4"]),
            ("lambda_5", "s3_31: 2^p k4 l^(1-p) n^(1-p)", L["5"]),
            ("lambda_6", "s3_31: 2^q k5 n2", L["6"]),
            ("n_1", f"Lemma 3 at exponent {res.lemma3['exponent_used']:.6g}", res.n1),
            ("n_2", f"Lemma 3 at exponent {res.lemma3['exponent_used']:.6g}", res.n2),
            ("alpha", "s3_38: 3^(1-p) min(l1, l3, l5)", res.alpha),
            ("beta", "s3_38: min(l2, l4, l6)", res.beta),
            ("sigma", f"s3_28, |w_ij| <= {res.settings.W_bar:g}", res.sigma),
            ("sigma_total", f"sigma + 1/2 ||eps_bar||^2, eps_bar = {list(res.settings.eps_bar)}", res.sigma_total),
            ("v", res.v_choice, res.v),
            ("T_max [s]", "Lemma1: 1/(alpha v (p-1)) + 1/(beta v (1-q))", res.T_max),
            ("T_tight [s]", "Gamma(m)Gamma(1-m)/((p-q) alpha^m beta^(1-m))", res.T_tight),
            ("residual set", "V <= min{(s/(a(1-v)))^(1/p), (s/(b(1-v)))^(1/q)}, s = sigma_total", res.residual_V),
            ("lambda_max(M_x)", "certified upper bound" if not res.lam_max_Mx.unbounded else "unbounded",
             res.lam_max_Mx.value if res.lam_max_Mx.value is not None else math.inf),
            ("v_1 (model-based)", "s3_19: 2^(1-p) min(l1, l3)", res.model_based["v1"]),
            ("v_2 (model-based)", "s3_19: min(l2, l4)", res.model_based["v2"]),
            ("T_max model-based [s]", "Lemma1 with v1, v2, sigma = 0, v = 1", res.model_based["T_max"]),
            ("T_tight model-based [s]", "", res.model_based["T_tight"])]
    return rows


def format_table(res: TmaxResult) -> str:
    rows = table_rows(res)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = [f"{'quantity':<{w0}}  {'formula / reading':<{w1}}  value", "-" * (w0 + w1 + 16)]
    lines += [f"{a:<{w0}}  {b:<{w1}}  {_f(c, 6)}" for a, b, c in rows]
    if res.limiting.get("most_sensitive_gain"):
        lines.append(f"alpha limited by {res.limiting['alpha']}, beta by {res.limiting['beta']}; "
                     f"raise {res.limiting['most_sensitive_gain']} to cut T_max most "
                     f"(model-based: {res.limiting['most_sensitive_gain_model_based']})")
    for nt in res.notes:
        lines.append("note: " + nt)
    return "\n".join(lines)


def _plot_sensitivity(res: TmaxResult, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, title in ((axes[0], "model_free", f"FxTTVIBLF+NN (Theorem 2), v = {res.v:g}"),
                           (axes[1], "model_based", "FxTTVIBLF model-based (Theorem 1), v = 1")):
        rows = [r for r in res.sens.get(key, []) if r["kind"] in ("log", "log (whole vector)",
                                                                   "log (does not enter lambda_1..lambda_6)")]
        names = [r["gain"] for r in rows]
        gain = [-r["dT"] for r in rows]
        y = np.arange(len(rows))
        pos = [max(gv, 0.0) for gv in gain]
        floor = min([gv for gv in pos if gv > 0], default=1.0) * 1e-2
        ax.barh(y, [gv if gv > 0 else floor for gv in pos],
                color=["tab:blue" if gv > 0 else "lightgray" for gv in pos])
        for yi, gv in zip(y, gain):
            ax.text(floor, yi, " 0" if gv <= 0 else "", va="center", fontsize=7)
        ax.set_xscale("log")
        ax.set_yticks(y)
        ax.set_yticklabels(names, fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("-dT_max / d log(gain)  [s per e-fold increase]")
        ax.set_title(title, fontsize=9)
        ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.suptitle("Sensitivity of Lemma 1's T_max to the gains (right derivative, active branch of each min)",
                 fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_report(res: TmaxResult, path: Path) -> Path:
    """``reports/tmax.md`` with the table, the sensitivity plot (``tmax_sensitivity.png``) and the simulation."""
    path = Path(path)
    png = path.with_name("tmax_sensitivity.png")
    finite = math.isfinite(res.T_max)
    if finite:
        _plot_sensitivity(res, png)
    L = []
    a = L.append
    a("# Fixed-time bounds from the gains (`fxtsym tmax`)\n")
    a(f"Source: {res.source}. p_c = {res.p:g}, q_c = {res.q:.6g}, n = {res.n} axes, l = {res.nodes} nodes per axis. "
      "Written by `fxtsym tmax`; do not edit.\n")
    a("| quantity | formula / reading | value |\n|---|---|---|")
    for q_, w, v in table_rows(res):
        a(f"| {q_} | {w.replace('|', chr(92) + '|')} | {_f(v, 6)} |")
    a("")
    a("## lambda_max(M_x) and the workspace\n")
    box = res.lam_max_Mx_box
    a(f"* Constrained box ({res.settings.box} of |k_c_i(t)|): **{'unbounded' if box.unbounded else _f(box.value)}**"
      + (f" — {box.reason}. There lambda_3 = lambda_4 = 0 and T_max = ∞." if box.unbounded else "."))
    lm = res.lam_max_Mx
    if lm.unbounded:
        a(f"* Chosen workspace: unbounded — {lm.reason}.")
    else:
        a(f"* Chosen workspace: lambda_max(M_x) <= **{lm.value:.8g}** (attained value {lm.lower:.8g}). "
          f"Method: {lm.method}.")
    a("* Closed form (SymPy, checked at run time): the eigenvalues of M_x are m2 and "
      "m2 + m1 / sin²(q2), sin²q2 = 1 − c², c = (|x|² − l1² − l2²)/(2 l1 l2); unbounded exactly at det J = 0"
      + (f"; its maximum on the workspace, {res.closed_form_value:.10g}, lies between the attained value and the "
         "certified bound." if res.closed_form_value is not None else "."))
    jm = res.lam_max_M
    a(f"* The paper prints the joint-space lambda_max(M) in (s3_16)/(s3_17): over all q it is {jm.value:.6g} "
      f"(kg m²); with it lambda_3 = {_f(res.lam_printed_M['3'])}, lambda_4 = {_f(res.lam_printed_M['4'])} — "
      "not the constants of V_2 = ½ z2ᵀ M_x z2 (different units, Lemma 8 must use M_x).")
    env = res.envelope
    if env.get("r_min") is not None:
        a(f"* Default annulus justification: |x_r(t)| ∈ [{env['r_min']:.4g}, {env['r_max']:.4g}] m over the run "
          f"({env['method']}), |x(0)| = {env['r_x0']:.4g} m; annulus [{res.settings.r_min}, {res.settings.r_max}] m"
          f" {'contains both' if env.get('inside_annulus') else 'does NOT contain both'}.")
    a("")
    a("## Lemma 3 constants, sigma and the residual set\n")
    l3 = res.lemma3
    a(f"* Printed (at q_c = {l3['printed']['exponent']:.6g}): n1 = {l3['printed']['n1']:.6g}, "
      f"n2 = {l3['printed']['n2']:.6g}. As (s3_25) applies it (at 2q_c − 1 = {l3['applied']['exponent']:.6g}): "
      f"n1 = {l3['applied']['n1']:.6g}, n2 = {l3['applied']['n2']:.6g}. Used: {res.settings.lemma3_exponent}.")
    a(f"* sigma (s3_28) = n l (k4 W̄^(2p) + k5 n1 W̄^(2q)) = {res.sigma:.6g} with the assumed W̄ = "
      f"{res.settings.W_bar:g}; (s3_37) needs sigma + ½||ε̄||² = {res.sigma_total:.6g} (the paper drops ½||ε̄||²).")
    a(f"* Residual set at v = {res.v:g}: V <= {_f(res.residual_V, 6)} (with the printed sigma alone: "
      f"{_f(res.residual_V_printed_sigma, 6)}); since V >= V_1 >= ½ z1_i², |z1_i| <= "
      f"{_f(math.sqrt(2 * res.residual_V) if math.isfinite(res.residual_V) else math.inf, 6)} m.")
    a("")
    a("## T_max as a function of v\n")
    a("T_max falls like 1/v while the residual set grows like (1 − v)^(−1/p) or (1 − v)^(−1/q): with sigma > 0 "
      "the v that minimises "
      "T_max is v → 1 with an unbounded residual set, so v is a choice (`--v`, or `[bounds] residual_max`).\n")
    a("| v | T_max [s] | residual set (V <=) |\n|---|---|---|")
    for row in res.v_curve:
        a(f"| {row['v']:g} | {_f(row['T_max'], 6)} | {_f(row['residual_V'], 6)} |")
    a("")
    a("## Classical vs tight settling time\n")
    if finite:
        a(f"Lemma 1 (v = 1): {tmax_classical(res.alpha, res.beta, res.p, res.q, 1.0):.6g} s; least upper bound "
          f"T* = {res.T_tight:.6g} s (ratio {tmax_classical(res.alpha, res.beta, res.p, res.q, 1.0) / res.T_tight:.4g}). "
          f"At v = {res.v:g} the same argument gives T*/v = {res.T_tight / res.v:.6g} s vs T_max = {res.T_max:.6g} s. "
          f"Model-based: T_max = {_f(res.model_based['T_max'], 6)} s, T* = {_f(res.model_based['T_tight'], 6)} s.\n")
    else:
        a("T_max = T* = ∞ (alpha = 0).\n")
    a("## What limits alpha and beta, and which gain to raise\n")
    lim = res.limiting
    if finite:
        a(f"alpha is limited by {', '.join(lim['alpha'])}, beta by {', '.join(lim['beta'])} "
          f"(model-based v1 by {', '.join(lim['v1'])}, v2 by {', '.join(lim['v2'])}); the dominant term of "
          f"T_max is the {lim['dominant_term']} one. Raise **{lim['most_sensitive_gain']}** to cut T_max most "
          f"(model-based: **{lim['most_sensitive_gain_model_based']}**).\n")
        a("![sensitivity](tmax_sensitivity.png)\n")
        for key, title in (("model_free", "Model-free (alpha, beta)"), ("model_based", "Model-based (v1, v2)")):
            a(f"**{title}** — active branches: {res.sens[key][0]['active']}\n")
            a("| gain | value | dT_max/d(log g or value) [s] | kind |\n|---|---|---|---|")
            for r in res.sens[key]:
                a(f"| {r['gain']} | {r['value'] if not isinstance(r['value'], float) else _f(r['value'], 6)} | "
                  f"{_f(float(r['dT']), 5)} | {r['kind']} |")
            a("")
        a("Ties (equal per-axis values, e.g. theta2 = (0.01, 0.01)) make raising one component alone ineffective "
          "(right derivative 0); the whole-vector rows show the effect of raising all components together.\n")
    else:
        a(lim.get("reason", "") + "\n")
    a("## Comparison with the closed loop\n")
    sim = res.simulation
    if sim is None:
        a("Not run (`--no-sim` or `[bounds] simulate = false`).\n")
    elif not sim.get("available"):
        a(f"{sim['reason']}.\n")
    else:
        a("| controller | V(0) | residual set | V1+V2 enters | enters and stays | V1+V2+V3(W=0) enters and stays "
          "| max abs z1 <= | enters and stays | V < 1e-4 V(0) at | T_max | abs x range | lambda_max(M_x) there "
          "| T_max there |")
        a("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        modes = []
        for r in sim["runs"]:
            modes.append(f"{r['controller']}: {r['mode']}")
            if "error" in r:
                err = " ".join(r["error"].split())[:240].replace("|", "/")
                a(f"| {r['controller']} | run failed: {err} | | | | | | | | | | | |")
                continue
            rr = r.get("radius_range")
            a(f"| {r['controller']} | {_f(r['V0'])} | V <= {_f(r['residual_V'])} | {_f(r['t_enter'])} | "
              f"{_f(r['t_enter_and_stay'])} | {_f(r.get('t_enter_and_stay_V1_V2_V3'))} | "
              f"{_f(r.get('z1_level'))} m | {_f(r.get('t_z1_enter_and_stay'))} | {_f(r['t_V_below_0.0001_V0'])} | "
              f"{_f(r['T_max'])} | {'—' if rr is None else f'{rr[0]:.3g}–{rr[1]:.3g} m'} | "
              f"{_f(r.get('lambda_max_Mx_visited'))} | {_f(r.get('T_max_visited'))} |")
        a("")
        for m_ in modes:
            a(f"* {m_.replace('|', '/')}")
        out_ = [r for r in sim["runs"] if r.get("inside_annulus") is False]
        if out_:
            a("\n**The closed loop leaves the annulus** the bound was computed for ("
              + ", ".join(f"{r['controller']}: min |x| = {r['radius_range'][0]:.3g} m" for r in out_)
              + "): lambda_3, lambda_4 above do not cover these runs; the last two columns are the certified "
                "lambda_max(M_x) and T_max over the radii actually visited.")
        a("\nTimes in s. The model-based residual set is {0} (sigma = 0), which a floating-point run never enters; "
          "its z1 column uses 1 mm instead. fxtsym.sim's V3 takes the ideal weights as 0, unlike the W̄ of sigma. "
          "The bound needs lambda_max(M_x) on the visited set: the abs x range column shows whether the run "
          "stayed in the annulus.\n")
    if res.notes:
        a("## Notes\n")
        for nt in res.notes:
            a(f"* {nt}")
        a("")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(L) + "\n")
    return path


# ----------------------------------------------------------------------------- CLI

def _cmd_tmax(args) -> int:
    scenario, settings, problems = load_bounds_config(args.config)
    res = compute(scenario, settings, v=args.v, source=args.config or "paper (Table I)", problems=problems,
                  simulate=settings.simulate and not args.no_sim)
    print(format_table(res))
    out = write_report(res, Path(args.report))
    if args.json:
        jp = Path(args.json)
        jp.parent.mkdir(parents=True, exist_ok=True)
        jp.write_text(json.dumps(res.to_json(), indent=2, default=_json_default) + "\n")
    print(f"-> {out}" + (f", {args.json}" if args.json else ""))
    return 0


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def register_cli(subparsers) -> None:
    """Add ``fxtsym tmax [--config FILE] [--v V] [--json PATH]``."""
    t = subparsers.add_parser("tmax", help="fixed-time constants lambda1..6, alpha, beta, sigma, T_max from the gains")
    t.add_argument("--config", metavar="FILE", help="scenario TOML (+ optional [bounds] table); default Table I")
    t.add_argument("--v", type=float, default=None, help="Lemma 1's v in (0, 1] (default 0.5, or [bounds])")
    t.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    t.add_argument("--report", default="reports/tmax.md", help="Markdown report path (plot beside it)")
    t.add_argument("--no-sim", action="store_true", help="skip the comparison with fxtsym.sim runs")
    t.set_defaults(func=_cmd_tmax)
