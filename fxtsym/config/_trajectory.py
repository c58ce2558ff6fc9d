"""``[trajectory]``: the desired trajectory (xd) and, for pose tasks, the orientation reference.

The reference is the paper's circle (xd) (``radius``, ``omega``, ``center``) unless ``x_d`` gives it as
formulas in ``t`` (:mod:`fxtsym.config._signals`); then ``x_d`` wins and the circle keys are unused.
For a pose task (n >= 3, axes x, y, phi) ``x_d`` has 3 entries (``phi_d`` too: the ``phi_*`` keys are
unused) or 2 (x, y; ``phi_d`` from ``phi_offset, phi_amp, phi_freq``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, vec, with_field_docs
from fxtsym.config._signals import signal_parse_problems

__all__ = ["Trajectory", "OrientationRef"]


@with_field_docs
@dataclass(frozen=True)
class OrientationRef:
    """Orientation reference of a pose task (n >= 3): ``phi_d = offset + amp sin(freq t)`` [rad]."""

    offset: float = 0.0
    """Mean end-effector angle [rad]."""
    amp: float = 0.0
    """Amplitude [rad]."""
    freq: float = 0.0
    """Angular rate [rad/s]."""


@with_field_docs
@dataclass(frozen=True)
class Trajectory:
    """Desired trajectory (xd): ``x_d = center + radius [cos(w t), sin(w t)]`` (and ``phi_d`` for a pose task)."""

    radius: float = 0.18
    """Radius [m] (0.18)."""
    omega: float = 0.5
    """Angular rate ``w`` [rad/s] (0.5)."""
    center: tuple = (0.0, 0.0)
    """Centre [m] (the printed (xd) is centred at the base)."""
    phi_offset: float = 0.0
    """Pose tasks only: mean of ``phi_d(t) = phi_offset + phi_amp sin(phi_freq t)`` [rad]."""
    phi_amp: float = 0.0
    """Pose tasks only: amplitude of ``phi_d`` [rad]."""
    phi_freq: float = 0.0
    """Pose tasks only: angular rate of ``phi_d`` [rad/s]."""
    x_d: tuple = ()
    """The reference ``x_d(t)`` of (xd) per task axis as formulas in ``t`` [s] ([m], and [rad] for phi), e.g.
    ``["0.18*cos(0.5*t)", "0.18*sin(0.5*t) + 0.02*sin(3*t)"]``; ``dx_d``, ``ddx_d`` are SymPy's derivatives. When
    given it replaces the circle (``radius``, ``omega``, ``center`` unused); a pose task takes 3 entries (x, y,
    phi; the ``phi_*`` keys unused) or 2 (x, y, with ``phi_d`` from ``phi_*``). Empty = the circle."""

    def __post_init__(self):
        raise_if(type_problems("trajectory", self))
        object.__setattr__(self, "center", vec(self.center))
        object.__setattr__(self, "x_d", (self.x_d,) if isinstance(self.x_d, str) else tuple(self.x_d))
        raise_if(self.problems())

    @property
    def orientation(self) -> OrientationRef:
        """``phi_d(t)`` of a pose task as an :class:`OrientationRef`."""
        return OrientationRef(self.phi_offset, self.phi_amp, self.phi_freq)

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[trajectory]`` and the key.
        """
        out = []
        if len(self.center) != 2:
            out.append(f"[trajectory] center must have 2 entries (x, y), got {list(self.center)}")
        for f in ("radius", "omega", "phi_offset", "phi_amp", "phi_freq"):
            if not math.isfinite(getattr(self, f)):
                out.append(f"[trajectory] {f} must be finite, got {getattr(self, f)}")
        if any(not math.isfinite(c) for c in self.center):
            out.append(f"[trajectory] center must be finite, got {list(self.center)}")
        if not self.radius >= 0:
            out.append(f"[trajectory] radius must be >= 0, got {self.radius}")
        out += signal_parse_problems("trajectory", "x_d", self.x_d)
        return out
