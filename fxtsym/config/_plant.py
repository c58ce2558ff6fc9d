"""``[plant]``: the n-link planar arm of (eq1) (Section IV: two links)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, vec, with_field_docs

__all__ = ["Plant", "DISTURBANCES", "REDUNDANCY"]

#: allowed ``[plant] disturbance`` values
DISTURBANCES = ("auto", "paper", "none")
#: allowed ``[plant] redundancy`` values (n > 3)
REDUNDANCY = ("pinv_damping",)


@with_field_docs
@dataclass(frozen=True)
class Plant:
    """An ``n``-link planar arm with point masses at the link tips (Section IV, Table I "Robot")."""

    masses: tuple = (1.5, 1.0)
    """Link masses ``m_i`` [kg], one per link (Table I: ``m1 = 1.5, m2 = 1.0``); ``n = len(masses) >= 2``."""
    lengths: tuple = (0.3, 0.3)
    """Link lengths ``l_i`` [m], one per link, each > 0 (Table I: ``l1 = l2 = 0.3``)."""
    gravity: float = 9.81
    """``g`` [m/s^2] along ``-x_2`` (the plane is vertical, as Section IV's ``G`` says)."""
    disturbance: str = "auto"
    """``F(q, dq)`` of (eq1): ``"paper"`` Section IV's (2 links only), ``"none"`` ``F = 0``,
    ``"auto"`` (default) the paper's for 2 links and none otherwise."""
    redundancy: str = "pinv_damping"
    """Redundancy resolution for ``n > 3`` (task ``x, y, phi``, 3 axes): ``"pinv_damping"`` adds the
    null-space torque ``(I - J^T J^+T)(-k_null dq)`` to ``tau = J^T u`` and uses the dynamically
    consistent ``M_x = (J M^-1 J^T)^-1`` (see :mod:`fxtsym.models.task`). Unused for ``n <= 3``."""
    k_null: float = 1.0
    """Joint damping ``k_null`` [N m s/rad] of the null-space torque (``n > 3`` only)."""

    def __post_init__(self):
        raise_if(type_problems("plant", self))
        object.__setattr__(self, "masses", vec(self.masses))
        object.__setattr__(self, "lengths", vec(self.lengths))
        raise_if(self.problems())

    @property
    def n(self) -> int:
        """Number of links (= joints)."""
        return len(self.masses)

    @property
    def m(self) -> int:
        """Task-space axes: 2 (position) for ``n = 2``, 3 (pose ``x, y, phi``) for ``n >= 3``."""
        return 2 if self.n == 2 else 3

    @property
    def arm_disturbance(self) -> str:
        """The ``disturbance`` with ``"auto"`` resolved (``"paper"`` or ``"none"``)."""
        if self.disturbance == "auto":
            return "paper" if self.n == 2 else "none"
        return self.disturbance

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[plant]`` and the key.
        """
        out = []
        if self.n < 2:
            out.append(f"[plant] masses has {self.n} links; an arm needs n >= 2")
        if len(self.lengths) != self.n:
            out.append(f"[plant] lengths has {len(self.lengths)} entries, masses has {self.n} (one per link)")
        out += [f"[plant] masses[{i}] must be finite and > 0, got {m}"
                for i, m in enumerate(self.masses) if not (math.isfinite(m) and m > 0)]
        out += [f"[plant] lengths[{i}] must be finite and > 0, got {x}"
                for i, x in enumerate(self.lengths) if not (math.isfinite(x) and x > 0)]
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            out.append(f"[plant] gravity must be finite and >= 0, got {self.gravity}")
        if self.disturbance not in DISTURBANCES:
            out.append(f"[plant] disturbance must be one of {list(DISTURBANCES)}, got {self.disturbance!r}")
        elif self.disturbance == "paper" and self.n != 2:
            out.append("[plant] disturbance='paper' is Section IV's F of the 2-link arm; use 'none' or 'auto' "
                       f"for n = {self.n}")
        if self.redundancy not in REDUNDANCY:
            out.append(f"[plant] redundancy must be one of {list(REDUNDANCY)}, got {self.redundancy!r}")
        if not (math.isfinite(self.k_null) and self.k_null >= 0):
            out.append(f"[plant] k_null must be finite and >= 0, got {self.k_null}")
        return out
