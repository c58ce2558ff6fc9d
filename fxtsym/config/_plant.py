"""``[plant]``: the arm of (eq1): the n-link planar arm of Section IV (two links), or a URDF robot.

Two kinds of plant. **Planar** (default): point masses at the link tips, task space the tip position
(n = 2) or pose (n >= 3). **URDF** (``urdf`` set): a fixed-base serial arm read from a URDF file, its
dynamics built by adam (:mod:`fxtsym.models.urdf`, the ``robots`` extra), controlled in **joint space**:
``x = q`` of the listed ``joints`` (m = n), the constraints on each joint inside its URDF position limits
(shrunk by ``limit_margin``), the human's interaction torque ``tau_e`` per joint. The file, the joints, the
tip frame and the limits are checked here, from the XML alone, before any long work. ``x = q`` has no
origin to choose: ``[readings] x0`` is unused.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import is_number, raise_if, type_problems, vec, with_field_docs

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
    urdf: str = ""
    """A URDF robot instead of the planar arm: a path (relative to the scenario file) or the name of a robot of
    ``example-robot-data`` (``"ur5"``, ``"panda"``, ...; see :data:`fxtsym.config._urdf.ROBOTS`). Needs the
    ``robots`` extra. ``masses``, ``lengths``, ``redundancy`` and ``k_null`` are then unused."""
    joints: tuple = ()
    """URDF only: the controlled joints, base to tip (n = their number; the task space is theirs, m = n)."""
    tip: str = ""
    """URDF only: the link the human holds (its forward kinematics and Jacobian are reported and exported)."""
    fixed: tuple = ()
    """URDF only: values [rad or m] of the moving joints that are not controlled (``{wrist_3_joint = 0.5}``);
    the others are held at 0."""
    limit_margin: float = 0.0
    """URDF only: the constraints must stay this far [rad or m] inside each joint's URDF position limits at
    every time of the run (``[constraints] lower/upper`` are checked against ``lower + margin``, ``upper - margin``)."""

    def __post_init__(self):
        raise_if(type_problems("plant", self))
        object.__setattr__(self, "masses", vec(self.masses))
        object.__setattr__(self, "lengths", vec(self.lengths))
        object.__setattr__(self, "joints", tuple(self.joints))
        fx = self.fixed
        object.__setattr__(self, "fixed", tuple(sorted(fx.items() if isinstance(fx, dict) else fx)))
        raise_if(self.problems())

    @property
    def kind(self) -> str:
        """``"urdf"`` (``urdf`` given) or ``"planar"``."""
        return "urdf" if self.urdf else "planar"

    @property
    def n(self) -> int:
        """Number of joints (the planar arm: links)."""
        return len(self.joints) if self.urdf else len(self.masses)

    @property
    def m(self) -> int:
        """Task-space axes: 2 (position) for ``n = 2``, 3 (pose ``x, y, phi``) for ``n >= 3``; URDF: ``n`` (joint space)."""
        if self.urdf:
            return self.n
        return 2 if self.n == 2 else 3

    @property
    def arm_disturbance(self) -> str:
        """The ``disturbance`` with ``"auto"`` resolved (``"paper"`` or ``"none"``)."""
        if self.disturbance == "auto":
            return "paper" if self.n == 2 and not self.urdf else "none"
        return self.disturbance

    def axes_text(self) -> str:
        """What the task axes are, for the messages that count entries per axis.

        Returns
        -------
        str
        """
        if self.urdf:
            return f"the task space is the joint space of the URDF plant: m = n = {self.n} joints {list(self.joints)}"
        kind = "position" if self.m == 2 else "pose x, y, phi"
        return f"the task space has m = {self.m} axes ({kind} of the {self.n}-link arm)"

    def description(self):
        """The URDF's tree (URDF plants only).

        Returns
        -------
        fxtsym.config._urdf.UrdfDescription

        Raises
        ------
        ValueError
            Naming the file: missing, unreadable, or not a robot.
        """
        from fxtsym.config._urdf import read_urdf, resolve_urdf

        return read_urdf(resolve_urdf(self.urdf))

    def joint_limits(self) -> tuple:
        """``(lower, upper)`` per controlled joint from the URDF (``-inf, inf`` for a continuous joint).

        Returns
        -------
        tuple of (tuple of float, tuple of float)
        """
        d = self.description()
        js = [d.joints[j] for j in self.joints]
        return (tuple(j.lower if j.bounded else -math.inf for j in js),
                tuple(j.upper if j.bounded else math.inf for j in js))

    def efforts(self) -> tuple:
        """The URDF's effort limit per controlled joint [N m] (``nan`` where the file gives none).

        Returns
        -------
        tuple of float
        """
        d = self.description()
        return tuple(d.joints[j].effort for j in self.joints)

    def _urdf_problems(self) -> list:
        out = [f"[plant] {k} is a URDF key; set [plant] urdf" for k in ("joints", "tip", "fixed")
               if getattr(self, k) and not self.urdf]
        if self.limit_margin != 0.0 and not self.urdf:
            out.append("[plant] limit_margin is a URDF key; set [plant] urdf")
        if not self.urdf:
            return out
        if not (math.isfinite(self.limit_margin) and self.limit_margin >= 0):
            out.append(f"[plant] limit_margin must be finite and >= 0, got {self.limit_margin}")
        bad = [v for _, v in self.fixed if not is_number(v)]
        if bad or not all(isinstance(k, str) for k, _ in self.fixed):
            return out + [f"[plant] fixed must map joint names to numbers, got {dict(self.fixed)!r}"]
        if self.disturbance == "paper":
            out.append("[plant] disturbance='paper' is Section IV's F of the planar 2-link arm; a URDF robot takes "
                       "'none' or 'auto'")
        try:
            d = self.description()
        except ValueError as exc:
            return out + [str(exc)]
        from importlib.util import find_spec

        if find_spec("adam") is None:  # the dynamics need it; found without importing it (seconds of CasADi)
            out.append(f"[plant] urdf = {self.urdf!r}: a URDF plant's dynamics come from adam-robotics, which is not "
                       "installed: pip install 'fxtsym[robots]'")
        if not self.tip:
            out.append(f"[plant] tip: name the link of {d.path} the human holds (a URDF plant needs it)")
        return out + d.problems(self.joints, self.tip, dict(self.fixed))

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[plant]`` and the key.
        """
        out = []  # what both kinds share, then each kind's own
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            out.append(f"[plant] gravity must be finite and >= 0, got {self.gravity}")
        if self.disturbance not in DISTURBANCES:
            out.append(f"[plant] disturbance must be one of {list(DISTURBANCES)}, got {self.disturbance!r}")
        out += self._urdf_problems()
        if self.urdf:
            return out
        if self.n < 2:
            out.append(f"[plant] masses has {self.n} links; an arm needs n >= 2")
        if len(self.lengths) != self.n:
            out.append(f"[plant] lengths has {len(self.lengths)} entries, masses has {self.n} (one per link)")
        out += [f"[plant] masses[{i}] must be finite and > 0, got {m}"
                for i, m in enumerate(self.masses) if not (math.isfinite(m) and m > 0)]
        out += [f"[plant] lengths[{i}] must be finite and > 0, got {x}"
                for i, x in enumerate(self.lengths) if not (math.isfinite(x) and x > 0)]
        if self.disturbance == "paper" and self.n != 2:
            out.append("[plant] disturbance='paper' is Section IV's F of the 2-link arm; use 'none' or 'auto' "
                       f"for n = {self.n}")
        if self.redundancy not in REDUNDANCY:
            out.append(f"[plant] redundancy must be one of {list(REDUNDANCY)}, got {self.redundancy!r}")
        if not (math.isfinite(self.k_null) and self.k_null >= 0):
            out.append(f"[plant] k_null must be finite and >= 0, got {self.k_null}")
        return out
