"""Builders of the certification specs (``@certificate``) shared by the claim modules: the TVIBLF slice
``k_c = 1`` (every TVIBLF claim is homogeneous in ``(z1, x_r, k_c)``, proven when certifying), cone slices
of the lemmas, and the real reading of odd-ratio powers.
"""
from __future__ import annotations

import sympy as sp

from fxtsym.certify import Domain, Problem, Singular, coord

__all__ = ["A_", "E_", "blf_slice", "blf_problem", "odd_real", "BLF_TEXT"]

A_, E_ = coord("a"), coord("e")

#: what the paper assumes of the TVIBLF, and the slice certified
BLF_TEXT = ("k_c > 0, |x_r| < k_c, |eta1| < k_c; certified on the slice k_c = 1 (the claim is homogeneous in "
            "(z1, x_r, k_c)), |x_r| <= {a} k_c, |eta1| <= {e} k_c")


def blf_slice(z, x_r, k_c, *, a_max: float = 0.98, e_max: float = 0.999) -> Domain:
    """The TVIBLF domain's slice ``k_c = 1``: ``x_r = a``, ``z1 = e - a``.

    Parameters
    ----------
    z, x_r, k_c : sympy.Symbol
        The claim's symbols.
    a_max, e_max : float, optional
        Largest ``|x_r|/k_c`` and ``|eta1|/k_c``.

    Returns
    -------
    fxtsym.certify.Domain
    """
    return Domain(BLF_TEXT.format(a=a_max, e=e_max), ((A_, -a_max, a_max), (E_, -e_max, e_max)),
                  subs={k_c: sp.Integer(1), x_r: A_, z: E_ - A_})


def blf_problem(name: str, residual, z, x_r, k_c, *, kind: str = "le", order: int | None = None, part=None,
                tol: float = 0.0, scale=sp.Integer(1), **slice_kw) -> Problem:
    """A TVIBLF problem on :func:`blf_slice`, with the Taylor branch at ``z1 = 0`` if ``order`` is given.

    Parameters
    ----------
    name : str
        What it states.
    residual : sympy.Expr
        In the claim's symbols.
    z, x_r, k_c : sympy.Symbol
        The claim's symbols.
    kind : str, optional
        ``le``, ``lt`` or ``eq``.
    order : int, optional
        Order of the removable singularity at ``z1 = 0``.
    part : sympy.Expr, optional
        The singular part of the residual.
    tol : float, optional
        Tolerance of an identity.
    scale : sympy.Expr, optional
        Scale of the tolerance.
    **slice_kw
        Passed to :func:`blf_slice`.

    Returns
    -------
    fxtsym.certify.Problem
    """
    sing = None if order is None else Singular(z, order, k_c - sp.Abs(x_r), part=part)
    return Problem(name, blf_slice(z, x_r, k_c, **slice_kw), residual, kind, tol, scale, sing, cone=(z, x_r, k_c))


def odd_real(expr):
    """Real reading of rational powers (Remark 3): ``x^(a/b)``, ``b`` odd, is ``sign(x)|x|^(a/b)`` for odd
    ``a`` and ``|x|^(a/b)`` for even ``a``; other powers unchanged.

    Parameters
    ----------
    expr : sympy.Expr

    Returns
    -------
    sympy.Expr
    """
    def real(e):
        r = e.exp
        if r.is_Rational and not r.is_Integer and r.q % 2 == 1:
            mag = sp.Abs(e.base) ** r
            return sp.sign(e.base) * mag if r.p % 2 else mag
        return e
    return sp.sympify(expr).replace(lambda e: e.is_Pow and e.exp.is_Rational and not e.exp.is_Integer, real)
