"""Settings of a scenario: gains, admittance, NN, constraints, trajectory, readings.

Frozen dataclasses (do-mpc style) with a docstring per field citing the
paper's symbol, validated up front: every violated condition is collected
and reported at once in a :class:`ConfigError` naming the parameter.
Section IV / Table I of the paper is the default (:func:`paper_scenario`);
:func:`load` reads a TOML file whose tables mirror the dataclasses and
overrides the defaults.

Where Table I is ambiguous the choice is a named *reading* (see
:class:`Readings`); the defaults are defended in ``reports/reproduction.md``.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ConfigError", "READINGS", "Gains", "Admittance", "NNConfig", "Constraints", "Trajectory", "Readings",
           "SimSettings", "Scenario", "paper_scenario", "load", "read_toml", "from_dict", "parse_number",
           "odd_ratio"]


class ConfigError(ValueError):
    """One or more parameters break the paper's conditions (all listed)."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("invalid configuration:\n  - " + "\n  - ".join(self.problems))


def odd_ratio(x: float, max_den: int = 1001) -> Fraction | None:
    """``x`` as ``a/b`` with ``a, b`` odd integers (Lemmas 3 and 6), or ``None``."""
    f = Fraction(x).limit_denominator(max_den)
    if abs(float(f) - x) > 1e-12 or f.numerator % 2 == 0 or f.denominator % 2 == 0:
        return None
    return f


def _vec(x, n: int | None = None) -> tuple:
    a = np.atleast_1d(np.asarray(x, dtype=float)).reshape(-1)
    if n is not None and a.size == 1:
        a = np.repeat(a, n)
    return tuple(float(v) for v in a)


def _diag(x) -> tuple:
    """Diagonal of a gain given as a vector or a (diagonal) matrix."""
    a = np.asarray(x, dtype=float)
    return _vec(np.diag(a) if a.ndim == 2 else a)


@dataclass(frozen=True)
class Gains:
    """Controller gains of (s3_9), (s3_14), (s3_22) (Table I "Controller").

    All vector gains are per task-space axis ``i`` (diagonal matrices store their diagonal).
    """

    p_c: float = 3.0
    """Fixed-time exponent ``p_c > 1`` (Lemma 1)."""
    q_c: float = 99 / 101
    """Fixed-time exponent ``0 < q_c < 1``; a ratio of odd integers for Lemmas 3 and 6 (Table I: 99/101)."""
    theta1: tuple = (10.0, 20.0)
    """``theta_1`` of (s3_9) per axis (reading ``theta='pairs_per_axis'`` of Table I's pairs)."""
    theta2: tuple = (0.01, 0.01)
    """``theta_2`` of (s3_9) per axis."""
    kappa1: tuple = (5.0, 22.0)
    """``kappa_1`` of (s3_9) per axis (Table I: [5, 22])."""
    k1: tuple = (5.0, 22.0)
    """Diagonal of ``k_1`` in (s3_14); ``k_1 - I/2`` must be positive definite (s3_36)."""
    k2: tuple = (100.0, 2000.0)
    """Diagonal of ``k_2`` in (s3_14) (fixed-time, exponent ``2 p_c - 1``)."""
    k3: tuple = (200.0, 3000.0)
    """Diagonal of ``k_3`` in (s3_14) (fixed-time, exponent ``2 q_c - 1``)."""
    k4: float = 0.001
    """``k_4`` of the NN law (s3_22)."""
    k5: float = 0.001
    """``k_5`` of the NN law (s3_22)."""

    def __post_init__(self):
        for f in ("theta1", "theta2", "kappa1"):
            object.__setattr__(self, f, _vec(getattr(self, f)))
        offdiag = []
        for f in ("k1", "k2", "k3"):
            a = np.asarray(getattr(self, f), dtype=float)
            if a.ndim == 2 and (a.shape[0] != a.shape[1] or np.any(a != np.diag(np.diag(a)))):
                offdiag.append(f"{f} must be a diagonal matrix (the laws act per axis), got {a.tolist()}")
            object.__setattr__(self, f, _diag(a))
        problems = offdiag + self.problems()
        if problems:
            raise ConfigError(problems)

    @property
    def n(self) -> int:
        """Task-space dimension implied by the per-axis gains."""
        return len(self.kappa1)

    def problems(self, *, require_odd_ratio: bool = False) -> list:
        """Every violated condition, as messages naming the parameter."""
        out = []
        if not (math.isfinite(self.p_c) and self.p_c > 1):
            out.append(f"p_c must be > 1 (Lemma 1), got {self.p_c}")
        if not (0 < self.q_c < 1):
            out.append(f"q_c must be in (0, 1) (Lemma 1), got {self.q_c}")
        elif require_odd_ratio and odd_ratio(self.q_c) is None:
            out.append(f"q_c must be a ratio of odd integers (Lemmas 3, 6), got {self.q_c}")
        n = len(self.kappa1)
        for name in ("theta1", "theta2", "kappa1", "k1", "k2", "k3"):
            v = getattr(self, name)
            if len(v) != n:
                out.append(f"{name} has {len(v)} entries, kappa1 has {n} (one per axis)")
            bad = [x for x in v if not (math.isfinite(x) and x > 0)]
            if bad:
                out.append(f"{name} must be positive (definite), got {list(v)}")
        if any(x - 0.5 <= 0 for x in self.k1):
            out.append(f"k1 - I/2 must be positive definite (s3_36), got k1 = diag{list(self.k1)}")
        for name in ("k4", "k5"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                out.append(f"{name} must be > 0, got {v}")
        return out


@dataclass(frozen=True)
class Admittance:
    """Admittance model (eq10) and the human force profile (fe)."""

    km: tuple = (20.0, 20.0)
    """Virtual mass ``k_m_i`` (Table I: 20)."""
    kb: tuple = (20.0, 20.0)
    """Coefficient ``k_b_i`` of the velocity error (a damping, though the text calls it spring)."""
    kk: tuple = (100.0, 100.0)
    """Coefficient ``k_k_i`` of the position error (a stiffness, though the text calls it damping)."""
    a: tuple = (1.0, 2.0)
    """Force scaling ``a_i`` of (fe) [N] (Table I: a1 = 1, a2 = 2)."""
    t_on: float = 20.0
    """Start of the ramp-up of (fe) [s]."""
    t_full: float = 21.0
    """End of the ramp-up [s]."""
    t_release: float = 30.0
    """Start of the ramp-down [s]."""
    t_off: float = 31.0
    """Force removed [s]."""

    def __post_init__(self):
        for f in ("km", "kb", "kk", "a"):
            object.__setattr__(self, f, _vec(getattr(self, f)))
        out = []
        for f in ("km", "kb", "kk"):
            if any(not x > 0 for x in getattr(self, f)):
                out.append(f"admittance {f} must be > 0, got {list(getattr(self, f))}")
        if not (self.t_on <= self.t_full <= self.t_release <= self.t_off):
            out.append("force profile times must satisfy t_on <= t_full <= t_release <= t_off")
        if out:
            raise ConfigError(out)


@dataclass(frozen=True)
class NNConfig:
    """RBF network of (RBFNN1), (s3_20)-(s3_22) (Table I "NNs")."""

    nodes: int = 8
    """Hidden nodes ``l`` per axis."""
    centers: tuple = (-25.0, -15.0, -5.0, -1.0, 1.0, 5.0, 15.0, 25.0)
    """Centre ``c_j`` of node ``j``, the same in every input component (Table I ``C``)."""
    width: float = 40.0
    """Width ``B`` of every node (Table I)."""

    def __post_init__(self):
        object.__setattr__(self, "centers", _vec(self.centers))
        out = []
        if not (isinstance(self.nodes, int) and self.nodes >= 1):
            out.append(f"nn nodes must be a positive integer, got {self.nodes!r}")
        elif len(self.centers) != self.nodes:
            out.append(f"nn centers has {len(self.centers)} entries, nodes = {self.nodes}")
        if not self.width > 0:
            out.append(f"nn width B must be > 0, got {self.width}")
        if out:
            raise ConfigError(out)


@dataclass(frozen=True)
class Constraints:
    """Time-varying bounds (kc): ``k_c_i(t) = offset_i + amp_i * cos(freq_i t + phase_i)``.

    (kc) as printed: ``k_c1 = 0.48 + 0.1 cos(0.2 t - pi/3)``,
    ``k_c2 = -0.48 + 0.1 sin(0.2 t) = -0.48 + 0.1 cos(0.2 t - pi/2)``.
    """

    offset: tuple = (0.48, -0.48)
    """``offset_i`` [m] as printed (k_c2's is negative; see :class:`Readings`)."""
    amp: tuple = (0.1, 0.1)
    """``amp_i`` [m]."""
    freq: tuple = (0.2, 0.2)
    """``freq_i`` [rad/s]."""
    phase: tuple = (-math.pi / 3, -math.pi / 2)
    """``phase_i`` [rad]."""

    def __post_init__(self):
        for f in ("offset", "amp", "freq", "phase"):
            object.__setattr__(self, f, _vec(getattr(self, f)))


@dataclass(frozen=True)
class Trajectory:
    """Desired trajectory (xd): ``x_d = center + radius * [cos(w t), sin(w t)]``."""

    radius: float = 0.18
    """Radius [m] (0.18)."""
    omega: float = 0.5
    """Angular rate ``w`` [rad/s] (0.5)."""
    center: tuple = (0.0, 0.0)
    """Centre [m] (the printed (xd) is centred at the base)."""

    def __post_init__(self):
        object.__setattr__(self, "center", _vec(self.center))


#: allowed values of each :class:`Readings` field (first = default)
READINGS = {
    "kc_sign": ("abs", "literal"),
    "theta": ("pairs_per_axis", "per_axis"),
    "alpha_exponent": ("consistent", "printed"),
    "omega": ("derived", "printed"),
    "x0": ("origin_at_q0", "from_q0", "printed"),
    "model_based_known": ("all_but_F", "all"),
}


@dataclass(frozen=True)
class Readings:
    """Named readings of what the paper leaves ambiguous or infeasible as printed."""

    kc_sign: str = "abs"
    """``"literal"``: (kc) as printed, k_c2 < 0 (|x2| <= k_c2 is then empty, though every formula
    of the design depends on k_c only through k_c^2 and k_c dk_c, so the law is the same);
    ``"abs"`` (default): ``|k_c_i(t)|``, the only reading with a non-empty constraint set."""
    theta: str = "pairs_per_axis"
    """How Table I's pairs ``theta_1 = [10, 0.01]``, ``theta_2 = [20, 0.01]`` are read:
    ``"pairs_per_axis"``: the pair printed after theta_i is (theta_1, theta_2) of axis i, so
    theta1 = (10, 20), theta2 = (0.01, 0.01); ``"per_axis"``: theta1 = (10, 0.01), theta2 = (20, 0.01)."""
    alpha_exponent: str = "consistent"
    """Denominator exponent of the fixed-time terms of (s3_9): ``"printed"`` uses
    ``(k_c^2 - eta1^2)^(p_c + 1)``; ``"consistent"`` uses ``p_c - 1`` (and ``q_c - 1``), the
    exponent for which substituting (s3_9) into (s3_8) gives (s3_10)."""
    omega: str = "derived"
    """``"derived"``: omega from the symbolic core (what (s3_6) requires); ``"printed"``: (s3_7) as printed."""
    x0: str = "origin_at_q0"
    """Where the task-space origin is. ``"origin_at_q0"`` (default): x is measured from fk(q(0)), so
    Table I's q(0) AND its x(0) = [0, 0] both hold -- the only reading consistent with both printed
    values, and the one under which the fixed-time laws run at 1 kHz; ``"from_q0"``: origin at the
    base, x(0) = fk(q(0)) = [0, 0.3] (then z1(0) = [-0.18, 0.3], u(0) ~ 3e6 N and FxT diverges
    under 1 kHz ZOH); ``"printed"``: x(0) = [0, 0] with the origin at the base, which contradicts q(0)
    and is the singular configuration q2 = pi (refused)."""
    model_based_known: str = "all_but_F"
    """What the model-based law (s3_14) knows: ``"all_but_F"`` (M, C, G known; F unknown, as Section IV-A
    says) or ``"all"`` (F known too)."""

    def __post_init__(self):
        bad = [f"readings.{k} must be one of {list(v)}, got {getattr(self, k)!r}"
               for k, v in READINGS.items() if getattr(self, k) not in v]
        if bad:
            raise ConfigError(bad)


@dataclass(frozen=True)
class SimSettings:
    """Simulation settings."""

    t_final: float = 60.0
    """Duration [s]."""
    dt: float = 1e-3
    """Control sample time [s] (1 kHz)."""
    q0: tuple = (0.5236, 2.0944)
    """Initial joint angles [rad] (Table I)."""
    dq0: tuple = (0.0, 0.0)
    """Initial joint rates [rad/s]."""

    def __post_init__(self):
        object.__setattr__(self, "q0", _vec(self.q0))
        object.__setattr__(self, "dq0", _vec(self.dq0))
        out = []
        if not self.t_final > 0:
            out.append(f"sim t_final must be > 0, got {self.t_final}")
        if not (0 < self.dt <= self.t_final):
            out.append(f"sim dt must be in (0, t_final], got {self.dt}")
        if out:
            raise ConfigError(out)


@dataclass(frozen=True)
class Scenario:
    """A whole scenario: the arm, gains, admittance, NN, bounds, trajectory, readings, simulation."""

    masses: tuple = (1.5, 1.0)
    """Link masses [kg] (Table I)."""
    lengths: tuple = (0.3, 0.3)
    """Link lengths [m] (Table I)."""
    gains: Gains = field(default_factory=Gains)
    admittance: Admittance = field(default_factory=Admittance)
    nn: NNConfig = field(default_factory=NNConfig)
    constraints: Constraints = field(default_factory=Constraints)
    trajectory: Trajectory = field(default_factory=Trajectory)
    readings: Readings = field(default_factory=Readings)
    sim: SimSettings = field(default_factory=SimSettings)


def paper_scenario() -> Scenario:
    """Section IV / Table I with the default readings."""
    return Scenario()


_SECTIONS = {"gains": Gains, "admittance": Admittance, "nn": NNConfig, "constraints": Constraints,
             "trajectory": Trajectory, "readings": Readings, "sim": SimSettings}


def parse_number(v: Any) -> Any:
    """TOML value with ``"a/b"`` strings read as fractions (``q_c = \"99/101\"``), recursively in lists."""
    if isinstance(v, str) and "/" in v:
        num, den = v.split("/")
        return float(Fraction(int(num), int(den)))
    if isinstance(v, list):
        return [parse_number(x) for x in v]
    return v


def from_dict(data: dict, base: Scenario | None = None) -> Scenario:
    """Scenario from a nested dict (TOML layout), overriding ``base`` (the paper's by default)."""
    base = base or paper_scenario()
    problems, kw = [], {}
    for key, val in data.items():
        if key in ("masses", "lengths"):
            kw[key] = tuple(float(x) for x in val)
        elif key in _SECTIONS:
            cls = _SECTIONS[key]
            names = {f.name for f in fields(cls)}
            unknown = sorted(set(val) - names)
            if unknown:
                problems.append(f"[{key}] has unknown keys {unknown}; known: {sorted(names)}")
                continue
            try:
                kw[key] = replace(getattr(base, key), **{k: parse_number(v) for k, v in val.items()})
            except ConfigError as exc:
                problems += exc.problems
            except (TypeError, ValueError) as exc:
                problems.append(f"[{key}]: {exc}")
        else:
            problems.append(f"unknown top-level key {key!r}; known: masses, lengths, {', '.join(_SECTIONS)}")
    if problems:
        raise ConfigError(problems)
    return replace(base, **kw)


def read_toml(path: str | Path) -> dict:
    """The tables of a TOML file; :class:`ConfigError` naming the file if it is missing or invalid."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError([f"config file {str(p)!r} does not exist"])
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"config file {str(p)!r} is not valid TOML: {exc}"]) from None


def load(path: str | Path | None) -> Scenario:
    """Read a TOML scenario (``None``: the paper's)."""
    if path is None:
        return paper_scenario()
    return from_dict(read_toml(path))


def as_dict(s: Scenario) -> dict:
    """Plain-dict view (for JSON summaries)."""
    return dataclasses.asdict(s)
