"""``[constraints]``: the time-varying workspace bounds, symmetric (kc) or asymmetric per axis.

Symmetric (the paper's (kc)): ``|x_i| < k_c_i(t)``, ``k_c_i(t) = offset_i + amp_i cos(freq_i t + phase_i)``.
Asymmetric (beyond the paper): ``k_l,i(t) < x_i < k_u,i(t)`` with ``lower``/``upper`` given as SymPy
expressions in ``t`` (e.g. ``"-0.3 + 0.05*sin(0.2*t)"``); then ``offset, amp, freq, phase`` are unused.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

from fxtsym._lazy import attach
from fxtsym.config._base import parse_formula, raise_if, type_problems, vec, with_field_docs

__all__ = ["Constraints", "T", "parse_time_expression"]

if TYPE_CHECKING:
    import sympy as sp

    T: sp.Symbol  # the time symbol ``t`` of ``lower``/``upper`` expressions: :func:`time_symbol`


@lru_cache(maxsize=None)
def time_symbol():
    """:data:`T`, the time symbol ``t`` of the formulas of a scenario (made on first use: SymPy is imported
    only where a formula is parsed, so a scenario without formulas is read without it).

    Returns
    -------
    sympy.Symbol
        ``Symbol("t", real=True)``.
    """
    import sympy as sp

    return sp.Symbol("t", real=True)


# ``T``: :func:`time_symbol` (PEP 562; ``from fxtsym.config._constraints import T`` imports SymPy then)
__getattr__, _ = attach(__name__, {}, {"T": time_symbol})


@lru_cache(maxsize=256)
def parse_time_expression(text: str, *, heaviside: bool = False) -> sp.Expr:
    """A bound ``k(t)`` (or a signal ``fe``, ``x_d``) from its text, with ``t`` the only free symbol.

    Parameters
    ----------
    text : str
        A SymPy expression in ``t`` (``pi``, ``sin``, ``cos``, ``exp``, ... as in SymPy).
    heaviside : bool
        Also allow ``Heaviside`` (the signals ``[admittance] fe`` and ``[trajectory] x_d``; a bound
        that jumps would leave the barrier's derivation).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ValueError
        If the text does not parse, or has a free symbol other than ``t``.
    """
    import sympy as sp

    T = time_symbol()
    what = "a formula of fe or x_d" if heaviside else "a bound"
    names = {"t": T, "Heaviside": sp.Heaviside} if heaviside else {"t": T}
    try:
        expr = parse_formula(text, names)
    except ValueError as exc:
        if "has names" in str(exc):
            raise ValueError(f"{text!r} has symbols {str(exc).split('has names ')[1].split(';')[0]}; "
                             f"{what} may depend on t only") from None
        raise
    extra = sorted(str(s) for s in expr.free_symbols - {T})
    if extra:
        raise ValueError(f"{text!r} has symbols {extra}; {what} may depend on t only")
    return expr


@with_field_docs
@dataclass(frozen=True)
class Constraints:
    """Time-varying bounds of the task-space state, one per axis."""

    offset: tuple = (0.48, -0.48)
    """Symmetric (kc): ``offset_i`` [m] as printed (k_c2's is negative; see ``[readings] kc_sign``)."""
    amp: tuple = (0.1, 0.1)
    """Symmetric (kc): ``amp_i`` [m]."""
    freq: tuple = (0.2, 0.2)
    """Symmetric (kc): ``freq_i`` [rad/s]."""
    phase: tuple = (-math.pi / 3, -math.pi / 2)
    """Symmetric (kc): ``phase_i`` [rad] (``sin(0.2 t) = cos(0.2 t - pi/2)``)."""
    lower: tuple = ()
    """Asymmetric: lower bound ``k_l,i(t)`` per axis as SymPy expressions in ``t`` [m]; empty = symmetric."""
    upper: tuple = ()
    """Asymmetric: upper bound ``k_u,i(t)`` per axis as SymPy expressions in ``t`` [m]; ``k_l,i < k_u,i``
    at every time of the run (checked on the control grid by :func:`fxtsym.config.check`)."""

    def __post_init__(self):
        raise_if(type_problems("constraints", self))
        for f in ("offset", "amp", "freq", "phase"):
            object.__setattr__(self, f, vec(getattr(self, f)))
        for f in ("lower", "upper"):
            v = getattr(self, f)
            object.__setattr__(self, f, (v,) if isinstance(v, str) else tuple(v))
        raise_if(self.problems())

    @property
    def asymmetric(self) -> bool:
        """Whether the bounds are ``lower < x < upper`` (else the symmetric (kc))."""
        return bool(self.lower or self.upper)

    @property
    def n(self) -> int:
        """Number of bounded axes."""
        return len(self.upper) if self.asymmetric else len(self.offset)

    def expressions(self) -> tuple:
        """``(lower, upper)`` as tuples of SymPy expressions in :data:`T` (asymmetric bounds only).

        Returns
        -------
        tuple of (tuple of sympy.Expr, tuple of sympy.Expr)
        """
        return (tuple(parse_time_expression(e) for e in self.lower),
                tuple(parse_time_expression(e) for e in self.upper))

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[constraints]`` and the key.
        """
        out = []
        n = len(self.offset)
        for f in ("amp", "freq", "phase"):
            if len(getattr(self, f)) != n:
                out.append(f"[constraints] {f} has {len(getattr(self, f))} entries, offset has {n}")
        for f in ("offset", "amp", "freq", "phase"):
            if any(not math.isfinite(x) for x in getattr(self, f)):
                out.append(f"[constraints] {f} must be finite, got {list(getattr(self, f))}")
        if self.asymmetric:
            if len(self.lower) != len(self.upper):
                out.append(f"[constraints] lower has {len(self.lower)} entries, upper has {len(self.upper)} "
                           "(one pair per axis)")
            for f in ("lower", "upper"):
                for i, e in enumerate(getattr(self, f)):
                    if not isinstance(e, str):
                        out.append(f"[constraints] {f}[{i}] must be a string (a SymPy expression in t), got {e!r}")
                        continue
                    try:
                        parse_time_expression(e)
                    except ValueError as exc:
                        out.append(f"[constraints] {f}[{i}]: {exc}")
        return out
