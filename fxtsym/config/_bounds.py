"""``[bounds]``: the assumptions of the fixed-time bounds (``fxtsym tmax``) that the paper does not fix."""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral

import numpy as np

from fxtsym.config._base import _number_problem, is_number, raise_if, with_field_docs

__all__ = ["BoundsSettings"]

_NUMBER = ("W_bar", "v", "residual_max", "r_min", "r_max", "rtol")
_CHOICES = {"workspace": ("annulus", "box"), "box": ("union", "intersection"),
            "lemma3_exponent": ("applied", "printed")}
_COUNTS = {"max_cells": 10, "samples": 100}


@with_field_docs
@dataclass(frozen=True)
class BoundsSettings:
    """Assumptions of the fixed-time bounds that the paper does not fix (``fxtsym tmax``)."""

    W_bar: float = 1.0
    """Assumed bound ``|w_ij| <= W_bar`` on every ideal NN weight (s3_28); an assumption, not a paper value."""
    eps_bar: tuple = (0.1, 0.1)
    """``eps_bar_i`` of Assumption 1 per axis (a scalar or a single entry is broadcast); an assumption."""
    v: float | None = None
    """Lemma 1's ``v`` in ``(0, 1]``; ``None``: from ``residual_max`` if given, else 0.5."""
    residual_max: float | None = None
    """If set (and ``v`` is not): the largest ``v`` whose residual set (in ``V``) is ``<= residual_max``."""
    r_min: float = 0.1
    """Inner radius [m] (base frame) of the annulus workspace. The reference of Section IV stays in
    ``0.124 <= |x_r| <= 0.226`` from the base under reading ``x0="from_q0"``, ``0.12 .. 0.52`` under
    ``"origin_at_q0"`` (circle of radius 0.18 moved by the admittance response to (fe); see
    :func:`fxtsym.bounds.reference_envelope`); 0.1 leaves a margin for the tracking error and stays clear
    of the singular ``x = 0``."""
    r_max: float = 0.55
    """Outer radius [m] (base frame); contains ``fk(q(0)) = (0, 0.3)`` and, under reading
    ``x0="origin_at_q0"``, the reference's radii up to 0.52. For the 2-link arm
    ``lambda_max(M_x) = m_2 + m_1/sin^2 q_2`` is largest next to the singular radius 0, so any
    ``r_max <= 0.59`` gives the same bound as 0.3."""
    workspace: str = "annulus"
    """``"annulus"`` (annulus ``r_min <= |p| <= r_max`` of the end-effector position intersected with the
    box) or ``"box"`` (the constrained box itself)."""
    box: str = "union"
    """Box of the constrained state per axis: ``"union"`` = every point it may occupy at some time of the
    run (symmetric: ``|x_i| <= max_t |k_c_i(t)|``; asymmetric: ``[min_t k_l,i, max_t k_u,i]``: what a bound
    valid along the loop needs) or ``"intersection"`` (``min_t |k_c_i|``; ``[max_t k_l,i, min_t k_u,i]``).
    Asymmetric bounds are evaluated on the control grid of ``[sim]``."""
    lemma3_exponent: str = "applied"
    """``"applied"``: ``n_1, n_2`` of Lemma 3 at ``2 q_c - 1`` (how (s3_25) uses it); ``"printed"``: at ``q_c``."""
    rtol: float = 1e-6
    """Relative gap between the certified upper bound of ``lambda_max(M_x)`` and the attained value at
    which branch and bound stops."""
    max_cells: int = 4000
    """Budget of interval cells of the joint-space branch and bound of ``lambda_max(M_x)`` for arms of
    ``n >= 3`` links (the 2-link arm has a closed form). When it runs out, the bound is still certified if
    every remaining cell has a finite enclosure (with the gap reached), otherwise only a sampled maximum,
    labelled as such, is reported."""
    samples: int = 20000
    """Joint configurations sampled in the workspace (``n >= 3``): the attained value of
    ``lambda_max(M_x)`` and, when no bound is certified, the reported sampled maximum (not a bound)."""
    simulate: bool = True
    """Compare with the closed-loop runs of :mod:`fxtsym.sim` in the report."""

    def __post_init__(self):
        # integers too large for a float are refused first: every later check would overflow on them
        huge = [f"[bounds] {k} {_number_problem(getattr(self, k))}" for k in _NUMBER
                if is_number(getattr(self, k)) and _number_problem(getattr(self, k))]
        rows = self.eps_bar if isinstance(self.eps_bar, (list, tuple)) else [self.eps_bar]
        huge += [f"[bounds] eps_bar has an entry that {_number_problem(e)}" for e in rows
                 if is_number(e) and _number_problem(e)][:1]
        raise_if(huge)
        eb = self.eps_bar
        if is_number(eb) or (isinstance(eb, (list, tuple)) and eb and all(is_number(e) for e in eb)):
            a = np.atleast_1d(np.asarray(eb, dtype=float)).reshape(-1)
            object.__setattr__(self, "eps_bar", tuple(float(x) for x in a))
        raise_if(self.problems())

    def problems(self, n: int | None = None) -> list:
        """Every violated condition, naming the ``[bounds]`` key.

        Parameters
        ----------
        n : int, optional
            Task-space axes (checks the length of ``eps_bar``).

        Returns
        -------
        list of str
            Messages ``[bounds] KEY must ...``.
        """
        out = []
        for k in _NUMBER:
            x = getattr(self, k)
            if x is None and k in ("v", "residual_max"):
                continue
            if not is_number(x):
                out.append(f"[bounds] {k} must be a number, got {x!r}")
        for k, allowed in _CHOICES.items():
            x = getattr(self, k)
            if not isinstance(x, str):
                out.append(f"[bounds] {k} must be a string (one of {list(allowed)}), got {x!r}")
            elif x not in allowed:
                out.append(f"[bounds] {k} must be " + " or ".join(repr(a) for a in allowed) + f", got {x!r}")
        for k, least in _COUNTS.items():
            x = getattr(self, k)
            if not (isinstance(x, Integral) and not isinstance(x, bool) and x >= least):
                out.append(f"[bounds] {k} must be an integer >= {least}, got {x!r}")
        if not isinstance(self.simulate, bool):
            out.append(f"[bounds] simulate must be a boolean, got {self.simulate!r}")
        eb = self.eps_bar
        if not (isinstance(eb, tuple) and eb and all(is_number(e) for e in eb)):
            out.append(f"[bounds] eps_bar must be a number or a list of numbers, got {eb!r}")
        elif any(not (math.isfinite(e) and e >= 0) for e in eb):
            out.append(f"[bounds] eps_bar must be finite and >= 0 (Assumption 1), got {list(eb)}")
        elif n is not None and len(eb) not in (1, n):
            out.append(f"[bounds] eps_bar has {len(eb)} entries, need 1 or m = {n}")
        if out:
            return out  # the conditions below compare numbers
        if not (math.isfinite(self.W_bar) and self.W_bar >= 0):
            out.append(f"[bounds] W_bar must be finite and >= 0 (|w_ij| <= W_bar, s3_28), got {self.W_bar}")
        if self.v is not None and not (math.isfinite(self.v) and 0 < self.v <= 1):
            out.append(f"[bounds] v must be in (0, 1] (Lemma 1), got {self.v}")
        if self.residual_max is not None and not (math.isfinite(self.residual_max) and self.residual_max > 0):
            out.append(f"[bounds] residual_max must be > 0, got {self.residual_max}")
        if not (math.isfinite(self.r_min) and self.r_min >= 0):
            out.append(f"[bounds] r_min must be finite and >= 0, got {self.r_min}")
        if not (math.isfinite(self.r_max) and self.r_max > self.r_min):
            out.append(f"[bounds] r_max must be finite and > r_min = {self.r_min}, got {self.r_max}")
        if not (1e-12 <= self.rtol <= 0.1):
            out.append(f"[bounds] rtol must be in [1e-12, 0.1], got {self.rtol}")
        return out

    def eps_vector(self, n: int) -> np.ndarray:
        """``eps_bar`` with one entry per axis.

        Parameters
        ----------
        n : int
            Task-space axes.

        Returns
        -------
        numpy.ndarray
            Shape ``(n,)``.
        """
        e = np.asarray(self.eps_bar, dtype=float)
        return np.repeat(e, n) if e.size == 1 else e
