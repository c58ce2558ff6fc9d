"""``[barrier]``: the integrand of the integral barrier Lyapunov function (s3_2).

``integrand`` is a SymPy expression in the paper's symbols ``delta`` (the integration variable),
``x_r`` and ``k_c`` (symmetric bounds) or ``k_l``, ``k_u`` (asymmetric bounds); empty means the
paper's ``delta k_c^2/(k_c^2 - (delta + x_r)^2)`` (or its asymmetric generalisation
:func:`fxtsym.blf.asymmetric_integrand`, ``delta ((k_u - k_l)/2)^2/((k_u - eta)(eta - k_l))``). Which
symbols are allowed depends on ``[constraints]``, so whether the text is a barrier (parses in them,
vanishes like delta, positive definite, closes, unbounded at the bounds) is checked across tables
by :func:`fxtsym.config.check` through :func:`fxtsym.blf.barrier_problems`, before any use.
"""
from __future__ import annotations

from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, with_field_docs

__all__ = ["Barrier"]


@with_field_docs
@dataclass(frozen=True)
class Barrier:
    """The IBLF integrand ``f(delta; x_r, k_c) = delta g(delta + x_r)`` of (s3_2)."""

    integrand: str = ""
    """SymPy text in ``delta, x_r, k_c`` (or ``delta, x_r, k_l, k_u``); ``""`` = the paper's integrand."""

    def __post_init__(self):
        raise_if(type_problems("barrier", self))
        raise_if(self.problems())

    @property
    def is_paper(self) -> bool:
        """Whether this is the paper's integrand (the default)."""
        return not self.integrand.strip()

    def problems(self) -> list:
        """Type problems of ``integrand`` (parsing and whether it is a barrier: :func:`fxtsym.blf.barrier_problems`).

        Returns
        -------
        list of str
            Messages naming ``[barrier] integrand``.
        """
        if not isinstance(self.integrand, str):
            return [f"[barrier] integrand must be a string (a SymPy expression), got {self.integrand!r}"]
        return []
