"""``[perturbation]``: what separates the simulated arm from the controller's model (robustness runs).

Every default is "no perturbation", so a scenario without this table runs as before. The controller
is always built from ``[plant]`` and ``[sim] q0``; the perturbation acts on the simulated arm, its
sensors and the force it feels:

* the true arm has masses ``mass_scale_i m_i`` and lengths ``length_scale_i l_i``;
* the controller measures ``q + n_q``, ``dq + n_dq`` with Gaussian noise drawn from ``seed``
  (``numpy.random.default_rng(seed).standard_normal((N + 1, 2 n))`` times the stds, one row per sample,
  held over the sample; the controller only sees it);
* force spikes ``amp`` over ``[start, start + duration)`` are added to the human force ``f_e`` acting
  on the arm and on the admittance model (eq10); the controller's measured ``f_e`` includes them (it is
  a measurement);
* the arm starts at ``q0 + q0_offset``, ``dq0 + dq0_offset`` (the task origin of reading
  ``x0 = "origin_at_q0"`` stays ``fk(q0)``: the nominal start).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import _number_problem, ConfigError, is_number, raise_if, with_field_docs

__all__ = ["Perturbation", "ForceSpike"]


@with_field_docs
@dataclass(frozen=True)
class ForceSpike:
    """One rectangular force pulse added to the human force ``f_e`` (one entry of ``[perturbation] spikes``)."""

    amp: tuple = (0.0, 0.0)
    """Force [N] per task axis (``m`` entries), added to ``f_e`` while the spike lasts."""
    start: float = 0.0
    """Start time [s], >= 0."""
    duration: float = 0.0
    """Duration [s], > 0: the spike acts on ``start <= t < start + duration``."""

    def problems(self, where: str) -> list:
        """Every violated condition of this spike.

        Parameters
        ----------
        where : str
            The TOML path of the spike (``[perturbation] spikes[0]``).

        Returns
        -------
        list of str
        """
        out = []
        if not all(is_number(a) and math.isfinite(a) for a in self.amp) or not self.amp:
            out.append(f"{where} amp must be a non-empty list of finite numbers (one per task axis), got "
                       f"{list(self.amp)}")
        if not (is_number(self.start) and math.isfinite(self.start) and self.start >= 0):
            out.append(f"{where} start must be finite and >= 0 [s], got {self.start!r}")
        if not (is_number(self.duration) and math.isfinite(self.duration) and self.duration > 0):
            out.append(f"{where} duration must be finite and > 0 [s], got {self.duration!r}")
        return out


def _spike(v, where: str, out: list):
    if isinstance(v, ForceSpike):
        return v
    if not isinstance(v, dict):
        out.append(f"{where} must be a table {{amp = [...], start = ..., duration = ...}}, got {v!r}")
        return None
    unknown = sorted(set(v) - {"amp", "start", "duration"})
    if unknown:
        out.append(f"{where} has unknown keys {unknown}; known: ['amp', 'duration', 'start']")
        return None
    missing = sorted({"amp", "start", "duration"} - set(v))
    if missing:
        out.append(f"{where} misses {missing}")
        return None
    amp = v["amp"]
    amp = tuple(amp) if isinstance(amp, (list, tuple)) else (amp,)
    huge = [(k, e) for k, vals in (("amp", amp), ("start", (v["start"],)), ("duration", (v["duration"],)))
            for e in vals if is_number(e) and _number_problem(e)]
    if huge:
        out.append(f"{where}.{huge[0][0]} {_number_problem(huge[0][1])}")
        return None
    sp = ForceSpike(amp=tuple(float(a) if is_number(a) else a for a in amp),
                    start=float(v["start"]) if is_number(v["start"]) else v["start"],
                    duration=float(v["duration"]) if is_number(v["duration"]) else v["duration"])
    return sp


_PER_JOINT = ("mass_scale", "length_scale", "q_noise", "dq_noise", "q0_offset", "dq0_offset")


@with_field_docs
@dataclass(frozen=True)
class Perturbation:
    """The simulated arm against the controller's model (see the module docstring); defaults: none."""

    mass_scale: tuple = (1.0,)
    """True link mass ``m_i`` = ``mass_scale_i`` times ``[plant] masses[i]``: one factor per link, or one
    for every link; each finite and > 0."""
    length_scale: tuple = (1.0,)
    """True link length = ``length_scale_i`` times ``[plant] lengths[i]`` (per link, or one for all)."""
    q_noise: tuple = (0.0,)
    """Std [rad] of the Gaussian noise on the measured ``q`` (per joint, or one for all), >= 0."""
    dq_noise: tuple = (0.0,)
    """Std [rad/s] of the Gaussian noise on the measured ``dq`` (per joint, or one for all), >= 0."""
    spikes: tuple = ()
    """Force spikes: a list of tables ``{amp = [per axis, N], start = s, duration = s}`` added to ``f_e``
    on the arm, on the admittance model and in the controller's measurement."""
    q0_offset: tuple = (0.0,)
    """Added to ``[sim] q0`` for the true initial joint angles [rad] (per joint, or one for all), ``|.| <= 2 pi``."""
    dq0_offset: tuple = (0.0,)
    """Added to ``[sim] dq0`` for the true initial joint rates [rad/s] (per joint, or one for all), ``|.| <= 100``."""
    seed: int = 0
    """Seed of the sensor noise (``numpy.random.default_rng``), an integer >= 0."""

    def __post_init__(self):
        out = []
        for k in _PER_JOINT:
            v = getattr(self, k)
            rows = list(v) if isinstance(v, (list, tuple)) else [v]
            if not rows or not all(is_number(e) for e in rows):
                out.append(f"[perturbation] {k} must be a number or a non-empty list of numbers, got {v!r}")
                continue
            huge = [e for e in rows if _number_problem(e)]
            if huge:
                out.append(f"[perturbation] {k} {_number_problem(huge[0])}")
                continue
            object.__setattr__(self, k, tuple(float(e) for e in rows))
        sp = self.spikes
        if isinstance(sp, dict):
            sp = [sp]
        if not isinstance(sp, (list, tuple)):
            out.append(f"[perturbation] spikes must be a list of tables, got {sp!r}")
            sp = ()
        spikes = tuple(_spike(v, f"[perturbation] spikes[{i}]", out) for i, v in enumerate(sp))
        object.__setattr__(self, "spikes", spikes)
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            out.append(f"[perturbation] seed must be an integer >= 0, got {self.seed!r}")
        raise_if(out)
        raise_if(self.problems())

    def problems(self) -> list:
        """Every violated condition of this table (counts per joint/axis are checked with ``[plant]``).

        Returns
        -------
        list of str
            Messages naming ``[perturbation]`` and the key.
        """
        out = []
        for k, lo, strict in (("mass_scale", 0, True), ("length_scale", 0, True), ("q_noise", 0, False),
                              ("dq_noise", 0, False)):
            v = getattr(self, k)
            if any(not (math.isfinite(e) and (e > lo if strict else e >= lo)) for e in v):
                out.append(f"[perturbation] {k} must be finite and {'>' if strict else '>='} {lo}, got {list(v)}")
        # an offset beyond a turn (or a rate beyond 100 rad/s) is no perturbation of Table I's start but another run
        for k, lim, unit in (("q0_offset", 2 * math.pi, "rad (one turn)"), ("dq0_offset", 100.0, "rad/s")):
            v = getattr(self, k)
            if any(not (math.isfinite(e) and abs(e) <= lim) for e in v):
                out.append(f"[perturbation] {k} must be finite with |{k}| <= {lim:.4g} {unit}, got {list(v)}")
        for i, s in enumerate(self.spikes):
            out += s.problems(f"[perturbation] spikes[{i}]")
        return out

    def count_problems(self, n: int, m: int) -> list:
        """Entries per joint (1 or ``n``) and per axis (``m`` per spike amplitude).

        Parameters
        ----------
        n, m : int
            Joints and task axes of the scenario.

        Returns
        -------
        list of str
        """
        out = [f"[perturbation] {k} has {len(getattr(self, k))} entries, need 1 or n = {n} (one per joint)"
               for k in _PER_JOINT if len(getattr(self, k)) not in (1, n)]
        out += [f"[perturbation] spikes[{i}] amp has {len(s.amp)} entries, need m = {m} (one per task axis)"
                for i, s in enumerate(self.spikes) if len(s.amp) != m]
        return out

    def per_joint(self, name: str, n: int) -> tuple:
        """Field ``name`` with ``n`` entries (a single value broadcast).

        Parameters
        ----------
        name : str
            One of ``mass_scale, length_scale, q_noise, dq_noise, q0_offset, dq0_offset``.
        n : int
            Joints.

        Returns
        -------
        tuple of float

        Raises
        ------
        ConfigError
            If the field has neither 1 nor ``n`` entries.
        """
        v = getattr(self, name)
        if len(v) == 1:
            return v * n
        if len(v) != n:
            raise ConfigError([f"[perturbation] {name} has {len(v)} entries, need 1 or n = {n}"])
        return v

    @property
    def plant_mismatch(self) -> bool:
        """Whether the true arm differs from the model (a scale other than 1)."""
        return any(v != 1.0 for v in self.mass_scale + self.length_scale)

    @property
    def noisy(self) -> bool:
        """Whether the measurements carry noise."""
        return any(v != 0.0 for v in self.q_noise + self.dq_noise)

    @property
    def active(self) -> bool:
        """Whether anything is perturbed (the default table is not)."""
        return (self.plant_mismatch or self.noisy or bool(self.spikes)
                or any(v != 0.0 for v in self.q0_offset + self.dq0_offset))
