"""``[admittance]``: the admittance model (eq10) and the human force profile (fe).

The force is the paper's trapezoid (fe) (``a``, ``t_on`` .. ``t_off``) unless ``fe`` gives one formula in
``t`` per task axis (:mod:`fxtsym.config._signals`); then ``fe`` wins and the trapezoid keys are unused.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, vec, with_field_docs
from fxtsym.config._signals import signal_parse_problems

__all__ = ["Admittance"]


@with_field_docs
@dataclass(frozen=True)
class Admittance:
    """Admittance model (eq10) per task axis and the human force (fe) of Section IV."""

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
    fe: tuple = ()
    """The human force ``f_e_i(t)`` [N] per task axis as formulas in ``t`` [s] (the bounds' parser, with
    ``Heaviside``), e.g. ``["2*(Heaviside(t - 20) - Heaviside(t - 30))", "0"]``; when given it replaces the
    trapezoid (fe) (``a``, ``t_on`` .. ``t_off`` are then unused); ``[perturbation] spikes`` still add on top.
    Empty = the trapezoid."""

    def __post_init__(self):
        raise_if(type_problems("admittance", self))
        for f in ("km", "kb", "kk", "a"):
            object.__setattr__(self, f, vec(getattr(self, f)))
        object.__setattr__(self, "fe", (self.fe,) if isinstance(self.fe, str) else tuple(self.fe))
        raise_if(self.problems())

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[admittance]`` and the key.
        """
        out = []
        for f in ("km", "kb", "kk"):
            if any(not (math.isfinite(x) and x > 0) for x in getattr(self, f)):
                out.append(f"[admittance] {f} must be finite and > 0, got {list(getattr(self, f))}")
        if any(not math.isfinite(x) for x in self.a):
            out.append(f"[admittance] a must be finite, got {list(self.a)}")
        times = (self.t_on, self.t_full, self.t_release, self.t_off)
        if not all(math.isfinite(x) for x in times) or not (self.t_on <= self.t_full <= self.t_release
                                                             <= self.t_off):
            out.append("[admittance] force profile times must satisfy t_on <= t_full <= t_release <= t_off, "
                       f"got {list(times)}")
        out += signal_parse_problems("admittance", "fe", self.fe)
        return out
