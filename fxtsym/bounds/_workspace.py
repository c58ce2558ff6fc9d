"""The workspace the bounds hold on, and the conditions ``tmax`` needs beyond the scenario's validity.

The constrained set is a box per task axis: the symmetric (kc) ``|x_i| < |k_c_i(t)|`` or the asymmetric
``k_l,i(t) < x_i < k_u,i(t)``, taken over the run as its union or intersection
(:attr:`BoundsSettings.box <fxtsym.config.BoundsSettings.box>`). Task positions are measured from
:func:`fxtsym.models.task.task_origin`; ``lambda(M_x)`` of a planar arm depends on the base-frame geometry, so
radii are base-frame radii ``|x + origin|``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import math
from functools import lru_cache

import numpy as np

from fxtsym.config import BoundsSettings, Scenario, odd_ratio
from fxtsym.models.task import task_origin

__all__ = ["MatrixBound", "describe_box", "workspace_box", "radius_range", "base_radius_range", "reach", "tmax_problems", "gain_problems",
           "workspace_problems", "reference_envelope",
           "task_function"]


@lru_cache(maxsize=8)
def task_function(scenario: Scenario):
    """The task Function of :func:`fxtsym.models.task.task_model` (cached per scenario).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    casadi.Function
        ``task(q, dq) -> x, dx, J, Jdot, M, C, G, F, Mx, Cx, Gx, Fx``.
    """
    from fxtsym.models.task import task_model

    # no angle addition: the branch and bound evaluates this Function in ball arithmetic, where
    # sin(q1 + q2) encloses far tighter than s1 c2 + c1 s2 (the 3-link certification fails with it)
    return task_model(scenario, angle_addition=False).function()


@lru_cache(maxsize=32)
def _asymmetric_box(lower: tuple, upper: tuple, t_final: float, dt: float, box: str) -> tuple:
    import sympy as sp

    from fxtsym.config import T, parse_time_expression

    grid = np.arange(int(round(t_final / dt)) + 1) * dt
    lo, hi = [], []
    for el, eu in zip(lower, upper):
        f = sp.lambdify(T, [parse_time_expression(el), parse_time_expression(eu)], "numpy")
        kl, ku = (np.broadcast_to(np.asarray(v, dtype=float), grid.shape) for v in f(grid))
        if box == "union":
            lo.append(float(kl.min()))
            hi.append(float(ku.max()))
        else:
            lo.append(float(kl.max()))
            hi.append(float(ku.min()))
    return tuple(lo), tuple(hi)


def workspace_box(scenario: Scenario, box: str) -> tuple:
    """The constrained box ``[lo_i, hi_i]`` per task axis (task frame).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``[constraints]`` (and, for asymmetric bounds, the control grid of ``[sim]``).
    box : {"union", "intersection"}
        Symmetric (kc): ``max_t`` or ``min_t`` of ``|k_c_i(t)| = |offset_i + amp_i cos(freq_i t + phase_i)|``
        over all t (in closed form: ``|offset_i| +- |amp_i|``). Asymmetric: ``[min_t k_l,i, max_t k_u,i]`` or
        ``[max_t k_l,i, min_t k_u,i]`` on the control grid ``k dt``, ``k = 0 .. t_final/dt``.

    Returns
    -------
    tuple of (tuple of float, tuple of float)
        ``(lo, hi)``, one entry per task axis; empty on an axis where ``lo >= hi``.
    """
    c, m = scenario.constraints, scenario.m
    if c.asymmetric:
        return _asymmetric_box(tuple(c.lower[:m]), tuple(c.upper[:m]), scenario.sim.t_final, scenario.sim.dt, box)
    hw = []
    for i in range(m):
        o, a, f, ph = c.offset[i], abs(c.amp[i]), c.freq[i], c.phase[i]
        if f == 0:
            hw.append(abs(o + a * math.cos(ph)))
        elif box == "union":
            hw.append(abs(o) + a)
        else:
            hw.append(max(abs(o) - a, 0.0))
    return tuple(-h for h in hw), tuple(hw)


def reach(lengths) -> tuple:
    """Radii ``[r_in, r_out]`` the end effector of a planar arm reaches from its base.

    Parameters
    ----------
    lengths : sequence of float
        Link lengths.

    Returns
    -------
    tuple of float
        ``(max(0, 2 max l - sum l), sum l)``; ``(|l1 - l2|, l1 + l2)`` for two links.
    """
    s = float(sum(lengths))
    return max(0.0, 2 * max(lengths) - s), s


def _radius_range_box(lengths, lo, hi, settings: BoundsSettings) -> tuple:
    """Base-frame radii met by the box ``[lo, hi]`` (base frame), the annulus and the reach."""
    r_in, r_out = reach(lengths)
    near = math.hypot(*(max(0.0, a, -b) for a, b in zip(lo, hi)))
    corner = math.hypot(*(max(abs(a), abs(b)) for a, b in zip(lo, hi)))
    if settings.workspace == "box":
        r_lo, r_hi = max(r_in, near), min(corner, r_out)
    else:
        r_lo, r_hi = max(settings.r_min, r_in, near), min(settings.r_max, corner, r_out)
    reasons = []
    if len(lengths) == 2:  # det J = l1 l2 sin q2 vanishes exactly at both reach radii
        if r_lo <= r_in <= r_hi:
            reasons.append(f"|x| = |l1 - l2| = {r_in:g} m (q2 = pi, det J = l1 l2 sin q2 = 0"
                           + (", i.e. x = 0" if r_in == 0 else "") + ") lies in the workspace")
        if r_lo <= r_out <= r_hi:
            reasons.append(f"|x| = l1 + l2 = {r_out:g} m (q2 = 0, det J = 0) is in the closure of the workspace")
    return r_lo, r_hi, "; ".join(reasons)


def radius_range(lengths, half_widths, settings: BoundsSettings, center=(0.0, 0.0)) -> tuple:
    """Base-frame radii of the workspace and, for two links, why ``J`` is singular on it.

    The box is convex, so the radii it meets form the interval from its distance to the base to its
    farthest corner; the arm reaches :func:`reach`; for two links ``det J = l_1 l_2 sin q_2`` vanishes
    exactly at both reach radii.

    Parameters
    ----------
    lengths : sequence of float
        Link lengths.
    half_widths : sequence of float
        Half-widths of the box of the position axes (task frame, centred at the task origin).
    settings : fxtsym.config.BoundsSettings
        ``workspace``, ``r_min``, ``r_max``.
    center : sequence of float
        Base-frame position of the task origin (:func:`fxtsym.models.task.task_origin`).

    Returns
    -------
    tuple
        ``(r_lo, r_hi, singular_reason)``; ``r_lo > r_hi`` means an empty workspace, ``singular_reason`` is
        ``""`` where ``J`` is regular on it.
    """
    lo = [c - h for c, h in zip(center, half_widths)]
    hi = [c + h for c, h in zip(center, half_widths)]
    return _radius_range_box(lengths, lo, hi, settings)


def base_radius_range(scenario: Scenario, settings: BoundsSettings) -> tuple:
    """:func:`radius_range` of the scenario's box (any box, symmetric or not).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    settings : fxtsym.config.BoundsSettings

    Returns
    -------
    tuple
        ``(r_lo, r_hi, singular_reason)``.
    """
    lo, hi = workspace_box(scenario, settings.box)
    o = task_origin(scenario)
    return _radius_range_box(scenario.lengths, [lo[i] + o[i] for i in range(2)], [hi[i] + o[i] for i in range(2)],
                             settings)


def tmax_problems(scenario: Scenario, v: float | None = None) -> list:
    """What ``tmax`` needs beyond the scenario's own validity, each message naming the parameter.

    The lemmas of the proof of Theorem 2: ``q_c`` a ratio of odd integers (Lemmas 3, 6), ``q_c > 1/2``
    ((s3_25) applies Lemma 3 at ``2 q_c - 1``, Lemma 6), ``2 p_c - 1`` an odd integer (Lemma 5 in (s3_26));
    Lemma 1's ``v`` in ``(0, 1]``; a non-empty workspace.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        A valid scenario (:func:`fxtsym.config.load`).
    v : float, optional
        Lemma 1's ``v`` from the command line (``--v``), overriding ``[bounds] v``.

    Returns
    -------
    list of str
        Empty if ``tmax`` can run.
    """
    return gain_problems(scenario, v) + workspace_problems(scenario)


def gain_problems(scenario: Scenario, v: float | None = None) -> list:
    """The part of :func:`tmax_problems` about the gains' exponents and ``v`` (what differs between a campaign's runs).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    v : float, optional
        As for :func:`tmax_problems`.

    Returns
    -------
    list of str
    """
    g = scenario.gains
    out = []
    if odd_ratio(g.q_c) is None:
        out.append(f"[gains] q_c must be a ratio of odd integers (Lemmas 3, 6), got {g.q_c}")
    if not g.q_c > 0.5:
        out.append(f"[gains] q_c must be > 1/2: (s3_25) applies Lemma 3 at 2 q_c - 1 in (0, 1) and Lemma 6 needs "
                   f"1 > q_c > 1/2, got {g.q_c}")
    e = 2 * g.p_c - 1
    if abs(e - round(e)) > 1e-12 or round(e) % 2 == 0:
        out.append(f"[gains] p_c: 2 p_c - 1 must be an odd integer (Lemma 5 in s3_26), got p_c = {g.p_c}")
    if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= 1):
        out.append(f"--v must be in (0, 1] (Lemma 1), got {v}")
    return out


def workspace_problems(scenario: Scenario) -> list:
    """The part of :func:`tmax_problems` about the workspace (the arm, the constraints, ``[bounds]``: not the gains).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    list of str
    """
    s = scenario.bounds
    out = []
    lo, hi = workspace_box(scenario, s.box)
    empty = [i for i in range(len(lo)) if not hi[i] > lo[i]]
    for i in empty:
        out.append(f"[bounds] box = {s.box!r}: the constrained box is empty on axis {i + 1} "
                   f"([{lo[i]:.6g}, {hi[i]:.6g}])")
    if not empty and not scenario.plant.urdf:  # a joint box has no base-frame radius
        r_lo, r_hi, _ = base_radius_range(scenario, s)
        if r_lo > r_hi:
            o = task_origin(scenario)
            blo, bhi = [lo[i] + o[i] for i in range(2)], [hi[i] + o[i] for i in range(2)]
            near = math.hypot(*(max(0.0, a, -b) for a, b in zip(blo, bhi)))
            far = math.hypot(*(max(abs(a), abs(b)) for a, b in zip(blo, bhi)))
            r_in, r_out = reach(scenario.lengths)
            annulus = "" if s.workspace == "box" else f", the annulus [{s.r_min:g}, {s.r_max:g}] m"
            out.append(f"[bounds] workspace = {s.workspace!r} is empty: the base-frame radii of the box "
                       f"[{near:.4g}, {far:.4g}] m{annulus} and the reach [{r_in:g}, {r_out:g}] m have no common point")
    return out


def reference_envelope(scenario: Scenario) -> dict:
    """Base-frame radii of the reference ``x_r`` of (eq10) over the run and of ``x(0)``.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    dict
        ``r_min, r_max`` of ``|x_r(t) + origin|`` (``None`` if the reference cannot be computed),
        ``method``, ``x0`` (base-frame ``fk(q0)``) and ``r_x0``.
    """
    out = {}
    if scenario.plant.urdf:  # joint space: no base-frame radius to speak of
        q0 = tuple(float(v) for v in scenario.sim.q0)
        return dict(r_min=None, r_max=None, method="joint space (x = q): no base-frame radius", x0=q0, r_x0=None)
    o = task_origin(scenario)
    try:
        from fxtsym.models import admittance

        _, xr, _ = admittance.reference_trajectory(scenario, scenario.sim.t_final, 0.01, m=scenario.m)
        r = np.hypot(xr[:, 0] + o[0], xr[:, 1] + o[1])
        out.update(r_min=float(r.min()), r_max=float(r.max()),
                   method="fxtsym.models.admittance.reference_trajectory, dt 0.01")
    except (ImportError, AttributeError, TypeError, ValueError) as exc:
        out.update(r_min=None, r_max=None, method=f"not available ({exc})")
    x = np.asarray(task_function(scenario)(scenario.sim.q0, scenario.sim.dq0)[0]).ravel()
    out["x0"] = (float(x[0] + o[0]), float(x[1] + o[1]))
    out["r_x0"] = math.hypot(*out["x0"])
    return out


@dataclass(frozen=True)
class MatrixBound:
    """Upper bound of a largest eigenvalue over a workspace, and how it was obtained."""

    value: float | None
    """Certified upper bound (``None`` if unbounded or not certified)."""
    lower: float | None
    """An attained value at a point of the workspace (a lower bound of the supremum)."""
    method: str
    """How the bound was obtained (library, domain, gap, evaluations)."""
    unbounded: bool = False
    """The matrix is unbounded on the workspace (a singular configuration lies in it)."""
    reason: str = ""
    """Why it is unbounded, or why no bound was certified."""
    r_range: tuple | None = None
    """Base-frame radii of the workspace (two links)."""
    c2_range: tuple | None = None
    """``cos q_2`` over the workspace (two links)."""
    evaluations: int = 0
    """Interval evaluations spent."""
    certified: bool = True
    """``value`` is a rigorous upper bound; ``False``: only ``sampled`` is known (not a bound)."""
    sampled: float | None = None
    """Largest value found by sampling the workspace (never a bound)."""

    def as_dict(self) -> dict:
        """The fields as a dict.

        Returns
        -------
        dict
        """
        return dataclasses.asdict(self)

    @property
    def estimate(self) -> float:
        """The value the constants use: the certified bound, else the sampled maximum, else ``inf``."""
        if self.value is not None:
            return self.value
        if self.sampled is not None and not self.unbounded:
            return self.sampled
        return math.inf


def describe_box(scenario: Scenario, settings: BoundsSettings) -> str:
    """The workspace in words (for reports).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    settings : fxtsym.config.BoundsSettings

    Returns
    -------
    str
    """
    lo, hi = workspace_box(scenario, settings.box)
    if scenario.constraints.asymmetric:
        box = (f"box k_l < x < k_u, {settings.box} over the control grid = "
               + " x ".join(f"[{a:.6g}, {b:.6g}]" for a, b in zip(lo, hi)))
    else:
        box = f"box |x_i| < {settings.box} of |k_c_i(t)| = {[round(h, 6) for h in hi]}"
    if settings.workspace == "annulus" and not scenario.plant.urdf:  # joint space: the box of q is the workspace
        box += f" intersected with {settings.r_min} <= |p| <= {settings.r_max} (base frame)"
    return f"{settings.workspace}: {box}"
