"""What is certified where: a :class:`Domain` (a box of coordinates and how the claim's symbols depend
on them), a :class:`Problem` (a residual, the sense of the claim and its domain) and the paper's
domains used by several claims (the TVIBLF domain in normalised coordinates).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import sympy as sp

from fxtsym.certify._box import Box

__all__ = ["Domain", "Singular", "Problem", "KINDS", "blf_domain", "coord"]

#: senses of a claim: residual <= 0, residual < 0, |residual| <= tol * scale
KINDS = ("le", "lt", "eq")


def coord(name: str) -> sp.Symbol:
    """A real coordinate symbol of a certification domain.

    Parameters
    ----------
    name : str

    Returns
    -------
    sympy.Symbol
    """
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class Domain:
    """A bounded box of coordinates on which a claim is certified, and how its symbols depend on them.

    Parameters
    ----------
    text : str
        The domain as the report states it (what the paper assumes, and the bounded part certified).
    coords : tuple of (sympy.Symbol, float, float)
        The coordinates and their ranges (the root box).
    subs : mapping, optional
        ``claim symbol -> expression in the coordinates`` (e.g. ``x_r = a k_c``); a claim symbol that
        is itself a coordinate needs no entry.
    fixed : mapping, optional
        ``claim symbol -> exact number`` (e.g. the paper's ``p_c = 3``).

    Raises
    ------
    ValueError
        If a range is empty or not finite, or no text is given.
    """

    text: str
    """The domain as stated in the report."""
    coords: tuple
    """``(symbol, lo, hi)`` per coordinate."""
    subs: Mapping = field(default_factory=dict)
    """Claim symbols as expressions of the coordinates."""
    fixed: Mapping = field(default_factory=dict)
    """Claim symbols fixed to exact numbers."""

    def __post_init__(self):
        if not (isinstance(self.text, str) and self.text.strip()):
            raise ValueError("Domain.text must state the domain")
        for s, a, b in self.coords:
            if not (float("-inf") < a <= b < float("inf")):
                raise ValueError(f"domain coordinate {s}: range [{a}, {b}] must be finite and non-empty")

    @property
    def symbols(self) -> tuple:
        """The coordinate symbols, in order."""
        return tuple(s for s, _, _ in self.coords)

    def root(self) -> Box:
        """The root box.

        Returns
        -------
        Box
        """
        return Box(tuple(str(s) for s in self.symbols), tuple(float(a) for _, a, _ in self.coords),
                   tuple(float(b) for _, _, b in self.coords))

    def substitute(self, expr) -> sp.Expr:
        """``expr`` in the coordinates (fixed values and substitutions applied).

        Parameters
        ----------
        expr : sympy.Expr

        Returns
        -------
        sympy.Expr
        """
        e = sp.sympify(expr)
        if self.fixed:
            e = e.xreplace({k: sp.nsimplify(v) if isinstance(v, float) else sp.sympify(v)
                            for k, v in self.fixed.items()})
        if self.subs:
            e = e.xreplace(dict(self.subs))
        return e

    def describe(self) -> dict:
        """JSON-ready description (text, coordinate ranges, substitutions, fixed values).

        Returns
        -------
        dict
        """
        return {"text": self.text, "coords": {str(s): [float(a), float(b)] for s, a, b in self.coords},
                "subs": {str(k): str(v) for k, v in self.subs.items()},
                "fixed": {str(k): str(v) for k, v in self.fixed.items()}}


@dataclass(frozen=True)
class Singular:
    """A removable singularity of the residual at ``var = 0`` of order ``order``.

    Near it the residual ``G`` is enclosed by the Taylor branch of ``F = var**order * G`` (analytic)
    with a Cauchy bound of the remainder (:mod:`fxtsym.certify._taylor`).

    Parameters
    ----------
    var : sympy.Symbol
        The claim symbol (e.g. ``z1``).
    order : int
        ``m`` with ``F = var**m * G`` analytic at 0 (``F``'s first ``m`` coefficients must vanish).
    radius : sympy.Expr
        A lower bound (in the claim's symbols) of ``F``'s radius of analyticity in ``var``.
    terms : int, optional
        Taylor terms of ``F`` kept.
    part : sympy.Expr, optional
        The singular part of the residual (default: all of it); the rest is enclosed directly.
    """

    var: sp.Symbol
    """The singular claim symbol."""
    order: int
    """Order of the removable singularity."""
    radius: sp.Expr
    """Lower bound of the radius of analyticity."""
    terms: int = 12
    """Taylor terms of ``F`` kept."""
    part: sp.Expr | None = None
    """The singular part of the residual (``None``: all of it)."""


@dataclass(frozen=True)
class Problem:
    """One statement to certify: ``residual <= 0`` (``le``), ``< 0`` (``lt``) or ``|residual| <= tol scale``.

    Parameters
    ----------
    name : str
        What this part states (e.g. ``q_c = 99/101``).
    domain : Domain
        Where.
    residual : sympy.Expr
        In the claim's symbols.
    kind : str, optional
        One of :data:`KINDS`.
    tol : float, optional
        Tolerance of an identity (``eq``).
    scale : sympy.Expr, optional
        Scale of the tolerance (positive on the domain).
    singular : Singular, optional
        Removable singularity of the residual.
    cone : tuple of sympy.Symbol, optional
        Claim symbols scaled together: the domain is a slice of a cone, and the claim extends to the
        whole cone when the residual is homogeneous in them (proven symbolically when certifying).
    touch : tuple of dict, optional
        Points (``coordinate -> exact number``) where the claim holds with equality: a box containing one
        is proven by the second-order form (residual and gradient zero there, symbolically; Hessian
        negative semidefinite over the box, by Gershgorin).

    Raises
    ------
    ValueError
        If ``kind`` is unknown or an identity has no positive tolerance.
    """

    name: str
    """What this part states."""
    domain: Domain
    """Where it is certified."""
    residual: sp.Expr
    """The residual, in the claim's symbols."""
    kind: str = "le"
    """``le``, ``lt`` or ``eq``."""
    tol: float = 0.0
    """Tolerance of an identity."""
    scale: sp.Expr = sp.Integer(1)
    """Scale of the tolerance."""
    singular: Singular | None = None
    """Removable singularity, if any."""
    cone: tuple = ()
    """Symbols along whose common scaling the slice extends (homogeneity)."""
    touch: tuple = ()
    """Equality points (coordinates -> exact numbers)."""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"Problem.kind must be one of {KINDS}, got {self.kind!r}")
        if self.kind == "eq" and not self.tol > 0:
            raise ValueError(f"Problem {self.name!r}: an identity needs tol > 0, got {self.tol!r}")


#: normalised TVIBLF coordinates: x_r = a k_c, eta1 = e k_c
K_, A_, E_ = coord("k"), coord("a"), coord("e")


def blf_domain(z, x_r, k_c, *, k_range=(0.05, 2.0), a_max=0.98, e_max=0.999) -> Domain:
    """The TVIBLF domain ``k_c > 0, |x_r| < k_c, |z1 + x_r| < k_c`` on its stated bounded part.

    Coordinates ``k in k_range``, ``a = x_r/k_c in [-a_max, a_max]``, ``e = eta1/k_c in [-e_max, e_max]``
    (so ``z1 = k (e - a)``): every box lies inside the domain, and ``z1 = 0`` is the diagonal ``e = a``.

    Parameters
    ----------
    z, x_r, k_c : sympy.Symbol
        The claim's symbols of ``z1``, ``x_r``, ``k_c``.
    k_range : tuple of float, optional
        Range of ``k_c``.
    a_max : float, optional
        Largest ``|x_r|/k_c``.
    e_max : float, optional
        Largest ``|eta1|/k_c``.

    Returns
    -------
    Domain
    """
    text = (f"k_c > 0, |x_r| < k_c, |z1 + x_r| < k_c (the BLF's); certified part: k_c in [{k_range[0]}, "
            f"{k_range[1]}], |x_r| <= {a_max} k_c, |eta1| <= {e_max} k_c")
    return Domain(text, ((K_, float(k_range[0]), float(k_range[1])), (A_, -a_max, a_max), (E_, -e_max, e_max)),
                  subs={k_c: K_, x_r: A_ * K_, z: K_ * (E_ - A_)})
