"""What ``fxtsym design`` is asked for: :class:`DesignTargets`, checked before any work."""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from fxtsym.config import ConfigError, Scenario

__all__ = ["DesignTargets", "design_controllers", "BOUND_KINDS", "P_CANDIDATES", "q_candidates", "residual_box",
           "EXIT_FEASIBLE", "EXIT_INFEASIBLE"]

def design_controllers() -> tuple:
    """The registered laws a design applies to: fixed-time, time-varying, and declaring that the bound of their
    kind holds (Theorem 1 for a model-based law, Theorem 2 for an NN law: :attr:`ControllerSpec.bound`).

    Returns
    -------
    tuple of str
    """
    from fxtsym.laws.registry import bounded

    return bounded()


#: which settling-time bound the design constrains
BOUND_KINDS = ("classical", "tight")
#: ``p_c`` with ``2 p_c - 1`` an odd integer (Lemma 5 in (s3_26)), ``p_c > 1``
P_CANDIDATES = (2.0, 3.0, 4.0)
#: exit code of ``fxtsym design``: every target met
EXIT_FEASIBLE = 0
#: exit code of ``fxtsym design``: the report is written with an "infeasible" verdict
EXIT_INFEASIBLE = 3


def q_candidates(scenario_q: float | None = None, max_den: int = 15) -> tuple:
    """``q_c`` candidates: every ratio ``a/b`` of odd integers in ``(1/2, 1)`` with ``b <= max_den``, and the
    scenario's own ``q_c`` if it is admissible (Lemmas 3 and 6, (s3_25)).

    Parameters
    ----------
    scenario_q : float, optional
        The scenario's ``q_c``.
    max_den : int
        Largest denominator.

    Returns
    -------
    tuple of fractions.Fraction
        Sorted, without duplicates.
    """
    from fxtsym.config import odd_ratio

    out = {Fraction(a, b) for b in range(3, max_den + 1, 2) for a in range(1, b, 2) if 2 * a > b}
    out = {f for f in out if f.numerator % 2 and f.denominator % 2}  # 9/15 = 3/5 stays odd/odd
    if scenario_q is not None:
        f = odd_ratio(scenario_q)
        if f is not None and 0.5 < f < 1:
            out.add(f)
    return tuple(sorted(out))


def residual_box(scenario: Scenario) -> float:
    """``min_t min_i k_c_i(t)``: the half-width of the constraint set every residual bound must fit in.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    float
        Symmetric (kc): ``min_t |k_c_i(t)|`` over the axes; asymmetric: half the narrowest width of the
        intersection box ``[max_t k_l, min_t k_u]`` [m].
    """
    from fxtsym.bounds import workspace_box

    lo, hi = workspace_box(scenario, "intersection")
    return float(min(0.5 * (b - a) for a, b in zip(lo[:2], hi[:2])))


@dataclass(frozen=True)
class DesignTargets:
    """The targets and choices of one gain design (``fxtsym design``)."""

    t_max: float
    """``--t-max``: the settling-time bound the gains must certify [s], ``> 0``."""
    residual_error: float | None = None
    """``--residual-error``: ``E`` [m], the residual set's implied ``|z1_i|`` bound must be ``<= E``;
    ``None``: the constraint set's half-width :func:`residual_box`."""
    u_max: float | tuple | str = 500.0
    """``--u-max``: the largest simulated ``|u_i(t)|`` allowed [N, or N m in joint space], ``> 0``: one number for
    every axis, one per axis, or ``"urdf"`` for a URDF plant's effort limits (:meth:`limits`)."""
    bound: str = "classical"
    """``--bound``: ``"classical"`` (Lemma 1's ``T_max``) or ``"tight"`` (``T*/v``, the Gamma-function bound)."""
    controller: str = "fxt-nn"
    """``--controller``: ``"fxt-nn"`` (Theorem 2, the NN law) or ``"fxt"`` (Theorem 1, model-based)."""
    pareto: int = 4
    """``--pareto``: points of the sweep of ``T`` for the Pareto plot (0: none)."""
    outer: int = 4
    """Outer iterations that feed the simulated ``max |u|`` back into the NLP."""

    def __post_init__(self):
        problems = self.problems()
        if problems:
            raise ConfigError(problems)

    def problems(self, scenario: Scenario | None = None) -> list:
        """Every violated condition, naming the command-line option.

        Parameters
        ----------
        scenario : fxtsym.config.Scenario, optional
            Checks ``E <= min_t k_c_i`` (:func:`residual_box`).

        Returns
        -------
        list of str
        """
        out = []

        def num(x):
            return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)

        if not (num(self.t_max) and self.t_max > 0):
            out.append(f"--t-max must be a finite number > 0 [s], got {self.t_max!r}")
        if self.residual_error is not None and not (num(self.residual_error) and self.residual_error > 0):
            out.append(f"--residual-error must be a finite number > 0 [m], got {self.residual_error!r}")
        u = self.u_max
        if isinstance(u, (list, tuple)):
            if not u or not all(num(x) and x > 0 for x in u):
                out.append(f"--u-max must be finite numbers > 0 [N], got {list(u)!r}")
        elif u != "urdf" and not (num(u) and u > 0):
            out.append(f"--u-max must be a finite number > 0 [N], a list of them or 'urdf', got {u!r}")
        if self.bound not in BOUND_KINDS:
            out.append(f"--bound must be one of {', '.join(BOUND_KINDS)}, got {self.bound!r}")
        known = design_controllers()
        if self.controller not in known:
            out.append(f"--controller must be one of {', '.join(known)} (the fixed-time laws with a "
                       f"certified bound), got {self.controller!r}")
        if not (isinstance(self.pareto, int) and not isinstance(self.pareto, bool) and 0 <= self.pareto <= 50):
            out.append(f"--pareto must be an integer in [0, 50], got {self.pareto!r}")
        if not (isinstance(self.outer, int) and not isinstance(self.outer, bool) and 1 <= self.outer <= 20):
            out.append(f"outer iterations must be an integer in [1, 20], got {self.outer!r}")
        if scenario is not None and not out:
            try:
                self.limits(scenario)
            except ValueError as exc:
                out.append(str(exc))
        if scenario is not None and not out and self.residual_error is not None:
            box = residual_box(scenario)
            if self.residual_error > box:
                out.append(f"--residual-error {self.residual_error:g} m is larger than the constraint set allows: "
                           f"E <= min_t k_c_i = {box:.6g} m (the residual set must lie inside the constraint set)")
        return out

    def limits(self, scenario: Scenario):
        """``U_i`` per task axis [N or N m].

        Parameters
        ----------
        scenario : fxtsym.config.Scenario

        Returns
        -------
        numpy.ndarray
            ``m`` entries.

        Raises
        ------
        ValueError
            ``"urdf"`` for a planar arm, a URDF joint without an effort limit, or a list of the wrong length.
        """
        import numpy as np

        m, u = scenario.m, self.u_max
        if u == "urdf":
            if not scenario.plant.urdf:
                raise ValueError("--u-max urdf takes the effort limits of a URDF plant; this scenario's is planar")
            eff = scenario.plant.efforts()
            bad = [j for j, e in zip(scenario.plant.joints, eff) if not (math.isfinite(e) and e > 0)]
            if bad:
                raise ValueError(f"--u-max urdf: {scenario.plant.urdf}: joints {bad} have no positive <limit effort=...>")
            return np.asarray(eff, dtype=float)
        if isinstance(u, (list, tuple)):
            if len(u) != m:
                raise ValueError(f"--u-max has {len(u)} entries, the task has m = {m} axes")
            return np.asarray(u, dtype=float)
        return np.full(m, float(u))

    def u_text(self, scenario: Scenario | None = None) -> str:
        """``U`` for the messages: one number, or the list.

        Parameters
        ----------
        scenario : fxtsym.config.Scenario, optional
            Resolves ``"urdf"`` and lists.

        Returns
        -------
        str
        """
        unit = "N m" if scenario is not None and scenario.plant.urdf else "N"
        if scenario is None or not isinstance(self.u_max, (list, tuple, str)):
            return (f"{self.u_max:g} {unit}" if not isinstance(self.u_max, (list, tuple, str))
                    else f"{self.u_max} {unit}")
        lim = self.limits(scenario)
        return (f"{lim[0]:g} {unit}" if len(set(lim.tolist())) == 1
                else "[" + ", ".join(f"{x:g}" for x in lim) + f"] {unit}")

    def error_bound(self, scenario: Scenario) -> float:
        """``E`` [m]: ``residual_error`` or :func:`residual_box`.

        Parameters
        ----------
        scenario : fxtsym.config.Scenario

        Returns
        -------
        float
        """
        return self.residual_error if self.residual_error is not None else residual_box(scenario)
