"""``[bounds]``: the assumptions of the fixed-time bounds (``fxtsym tmax``) that the paper does not fix."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fxtsym.config._base import raise_if, vec

__all__ = ["BoundsSettings"]


@dataclass(frozen=True)
class BoundsSettings:
    """Assumptions of the fixed-time bounds that the paper does not fix (``fxtsym tmax``)."""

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
        object.__setattr__(self, "eps_bar", vec(self.eps_bar))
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
        """
        out = []
        if not (math.isfinite(self.W_bar) and self.W_bar >= 0):
            out.append(f"bounds W_bar must be finite and >= 0 (|w_ij| <= W_bar, s3_28), got {self.W_bar}")
        if any(not (math.isfinite(e) and e >= 0) for e in self.eps_bar):
            out.append(f"bounds eps_bar must be finite and >= 0 (Assumption 1), got {list(self.eps_bar)}")
        if n is not None and len(self.eps_bar) not in (1, n):
            out.append(f"bounds eps_bar has {len(self.eps_bar)} entries, need 1 or n = {n}")
        if self.v is not None and not (math.isfinite(self.v) and 0 < self.v <= 1):
            out.append(f"bounds v must be in (0, 1] (Lemma 1), got {self.v}")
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
        """``eps_bar`` with one entry per axis.

        Parameters
        ----------
        n : int
            Task-space axes.

        Returns
        -------
        numpy.ndarray
        """
        e = np.asarray(self.eps_bar, dtype=float)
        return np.repeat(e, n) if e.size == 1 else e
