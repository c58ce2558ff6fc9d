"""A user barrier (``[barrier] integrand``) from text, checked by the core before any use.

An IBLF integrand must (i) parse in the paper's symbols only (``delta, x_r, k_c``; asymmetric
``delta, x_r, k_l, k_u``); (ii) vanish like ``delta`` at 0: ``f = delta g`` with ``g(0)`` finite
and non-zero (``alpha`` divides by ``g``); (iii) be positive definite: ``g > 0`` on the domain
(then ``V > 0`` for ``z1 != 0``), decided by SymPy on a positive parametrisation of the domain, else
on a dense seeded sample, and the report says which; (iv) close: SymPy integrates it; (v) be a
barrier: ``V -> +oo`` as ``eta1`` tends to each bound (a symbolic one-sided limit, else limits at
seeded parameter values, again saying so).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp
from sympy.codegen.cfunctions import log1p

from fxtsym.blf._asymmetric import K_L, K_U, asymmetric_integrand, derive_asymmetric, derive_asymmetric_default
from fxtsym.blf._derive import DELTA, K_C, X_R, Z1, BLFIntegrationError, derive, derive_paper, paper_integrand
from fxtsym.blf._common import _EPS, _KEY, SAMPLES, BarrierCheck, BarrierError, _domain, _positive
from fxtsym.blf._vform import V_KEY, V_PREFIX, check_v, derive_v, parse_v

__all__ = ["BarrierError", "BarrierCheck", "parse_barrier", "check_barrier", "barrier_problems",
           "barrier_derivation", "SAMPLES"]

def _symbols(asymmetric: bool) -> dict:
    names = ("delta", "x_r", "k_l", "k_u") if asymmetric else ("delta", "x_r", "k_c")
    table = {"delta": DELTA, "x_r": X_R, "k_c": K_C, "k_l": K_L, "k_u": K_U}
    return {n: table[n] for n in names}


def parse_barrier(text: str, *, asymmetric: bool) -> sp.Expr:
    """The integrand from its text, in the core's symbols; ``""`` is the default integrand.

    Parameters
    ----------
    text : str
        SymPy expression in ``delta, x_r, k_c`` (or ``delta, x_r, k_l, k_u`` if ``asymmetric``);
        ``"V=" + text``: V itself in :func:`fxtsym.blf.v_symbols` (then V is returned).
    asymmetric : bool
        Which symbols are allowed.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    BarrierError
        If the text does not parse or has any other symbol.
    """
    if not text.strip():
        return asymmetric_integrand() if asymmetric else paper_integrand()
    if text.startswith(V_PREFIX):  # a barrier given as V itself: V(z1, x_r, bounds), not an integrand
        return parse_v(text[len(V_PREFIX):], asymmetric=asymmetric)
    from fxtsym.config._base import parse_formula  # the parser alone: config itself checks barriers with blf

    syms = _symbols(asymmetric)
    names = ", ".join(syms)
    try:
        expr = parse_formula(text, dict(syms))
    except ValueError as exc:
        msg = str(exc)
        if "has names" in msg:  # a symbol outside the paper's (the formula layer names it)
            extra = msg.split("has names ")[1].split(";")[0]
            raise BarrierError([f"{_KEY} has symbols {extra} besides {names} (the paper's symbols"
                                f"{'; asymmetric bounds' if asymmetric else ''})"]) from None
        raise BarrierError([f"{_KEY} {text!r} is not a SymPy expression in {names}: {msg}"]) from None
    extra = sorted(str(s) for s in expr.free_symbols - set(syms.values()))
    if extra:
        raise BarrierError([f"{_KEY} has symbols {extra} besides {names} (the paper's symbols"
                            f"{'; asymmetric bounds' if asymmetric else ''})"])
    return expr


def _unbounded(V: sp.Expr, asymmetric: bool, key: str = _KEY) -> tuple:
    """``(problem or None, note)`` for ``V -> +oo`` as eta1 -> each bound (``key`` names the TOML key)."""
    sub, _, xr, _, ends = _domain(asymmetric)
    Vl = V.replace(log1p, lambda a: sp.log(1 + a))
    bad, how = [], "symbolic one-sided limits"
    for name, z in ends:
        try:
            lim = sp.limit(Vl.subs(Z1, z).subs(sub).subs(X_R, xr), _EPS, 0, "+")
            decided = lim in (sp.oo, -sp.oo) or (lim.is_finite and not lim.has(sp.Limit))
        except Exception:  # noqa: BLE001 -- undecidable symbolically: fall back to sampled parameters
            decided = False
        if not decided:
            lim, how = _sampled_limit(Vl, z, asymmetric), "one-sided limits at seeded parameter values"
        if lim == sp.oo:
            continue
        if lim == -sp.oo:
            bad.append(f"V -> -oo as eta1 -> {name} (must -> +oo)")
            continue
        shown = lim
        try:
            shown = sp.factor(sp.simplify(Vl.subs(Z1, z.subs(_EPS, 0))))
        except Exception:  # noqa: BLE001 -- display only
            pass
        bad.append(f"V stays bounded (V -> {shown}) as eta1 -> {name}")
    if bad:
        return f"{key} is not a barrier: " + "; ".join(bad), ""
    return None, f"V -> +oo at both bounds: {how}"


def _sampled_limit(Vl: sp.Expr, z: sp.Expr, asymmetric: bool):
    """The limit at three seeded rational parameter points: +-oo if all agree, else the first finite value."""
    rng = np.random.default_rng(5)
    vals = []
    for _ in range(3):
        if asymmetric:
            lo = sp.Rational(int(rng.integers(-300, 300)), 100)
            w = sp.Rational(int(rng.integers(20, 300)), 100)
            pt = {K_L: lo, K_U: lo + w, X_R: lo + w * sp.Rational(int(rng.integers(5, 95)), 100)}
        else:
            k = sp.Rational(int(rng.integers(20, 300)), 100)
            pt = {K_C: k, X_R: k * sp.Rational(int(rng.integers(-95, 95)), 100)}
        vals.append(sp.limit(Vl.subs(Z1, z).subs(pt), _EPS, 0, "+"))
    for v in vals:
        if v not in (sp.oo, -sp.oo):
            # a finite limit SymPy leaves unevaluated (e.g. tan(1849 pi/20000)/pi): its value, shown rounded
            num = sp.N(v, 15)
            return sp.Float(num, 6) if num.is_Number else v
    return -sp.oo if -sp.oo in vals else sp.oo


@lru_cache(maxsize=64)
def check_barrier(text: str, *, asymmetric: bool) -> BarrierCheck:
    """Run the core's checks (module docstring) on an integrand given as text; cached on the text.

    Parameters
    ----------
    text : str
        ``[barrier] integrand``; ``""`` is the default (paper's, or :func:`asymmetric_integrand`),
        accepted without re-checking; ``"V=" + text``: a barrier given as V (:func:`fxtsym.blf.check_v`).
    asymmetric : bool
        Read in ``delta, x_r, k_l, k_u`` (bounds ``k_l < eta1 < k_u``) instead of ``delta, x_r, k_c``.

    Returns
    -------
    BarrierCheck
        With one message per failed check and a note per passed one.
    """
    if text.startswith(V_PREFIX):
        return check_v(text[len(V_PREFIX):], asymmetric=asymmetric)
    try:
        f = parse_barrier(text, asymmetric=asymmetric)
    except BarrierError as exc:
        return BarrierCheck(text, asymmetric, None, tuple(exc.problems), ())
    if not text.strip():
        return BarrierCheck(text, asymmetric, f, (), ("the default integrand",))
    problems, notes = [], []
    g = sp.cancel(f / DELTA)
    g0 = g.subs(DELTA, 0)
    if g0.has(sp.nan):
        g0 = sp.limit(g, DELTA, 0)
    g0 = sp.simplify(g0)
    if g0.has(sp.zoo, sp.oo, -sp.oo, sp.nan) or g0 == 0:
        problems.append(f"{_KEY} does not vanish like delta at delta = 0: f/delta -> {g0} "
                        "(need f = delta g with g(0) finite and > 0)")
        if g0 != 0:
            return BarrierCheck(text, asymmetric, f, tuple(problems), ())
    problem, note = _positive(g, asymmetric)
    problems.append(problem) if problem else notes.append(note)
    try:
        d = (derive_asymmetric if asymmetric else derive)(f, order=2, limits=False)
    except (BLFIntegrationError, NotImplementedError) as exc:
        problems.append(f"{_KEY} does not close: {exc}")
        return BarrierCheck(text, asymmetric, f, tuple(problems), tuple(notes))
    problem, note = _unbounded(d.V, asymmetric)
    problems.append(problem) if problem else notes.append(note)
    return BarrierCheck(text, asymmetric, f, tuple(problems), tuple(notes))


def barrier_problems(text: str, *, asymmetric: bool) -> list:
    """Every failed check of a user barrier (what :func:`fxtsym.config.check` reports).

    Parameters
    ----------
    text : str
        The barrier's key string: ``[barrier] integrand`` as SymPy text, or ``"V=" + [barrier] V`` for a
        barrier given as V itself (:mod:`fxtsym.blf._vform`); ``""`` = the default (no problems).
    asymmetric : bool
        Whether the scenario's bounds are asymmetric (symbols ``k_l, k_u`` instead of ``k_c``).

    Returns
    -------
    list of str
        One message per failed condition, each starting ``[barrier] integrand`` (or ``[barrier] V``).
    """
    key = V_KEY if text.startswith(V_PREFIX) else _KEY
    try:
        return list(check_barrier(text, asymmetric=asymmetric).problems)
    except (TypeError, ValueError, ArithmeticError, RecursionError, NotImplementedError) as exc:
        # SymPy/mpmath could not decide a check (e.g. a limit it cannot evaluate numerically): refuse
        # the barrier rather than use one nobody checked
        how = ("with real limits at the bounds" if key == V_KEY
               else "must close in SymPy with real limits at the bounds")
        return [f"{key} could not be checked ({type(exc).__name__}: {str(exc)[:200]}); a barrier {how}"]


@lru_cache(maxsize=32)
def barrier_derivation(text: str, *, asymmetric: bool, order: int = 16, limits=True):
    """The derivation the laws use for a barrier given as text (checked first).

    Parameters
    ----------
    text : str
        ``[barrier] integrand``, or ``"V=" + [barrier] V`` (a barrier given as V); ``""`` = the paper's
        (s3_2) or, for asymmetric bounds, :func:`fxtsym.blf.asymmetric_integrand`.
    asymmetric : bool
        Asymmetric bounds ``k_l < eta1 < k_u``.
    order : int
        Taylor terms of the near-zero branch.
    limits : bool or "sympy"
        How the ``z1 -> 0`` limits are taken (see :func:`fxtsym.blf.derive`).

    Returns
    -------
    BLFDerivation or AsymmetricDerivation

    Raises
    ------
    BarrierError
        If the text fails any check of :func:`check_barrier`.
    """
    if not text.strip():
        return derive_asymmetric_default(order, limits) if asymmetric else derive_paper(order, limits)
    chk = check_barrier(text, asymmetric=asymmetric)
    if chk.problems:
        raise BarrierError(chk.problems)
    if text.startswith(V_PREFIX):  # chk.integrand is V itself: derivatives only, no integral
        return derive_v(chk.integrand, asymmetric=asymmetric, order=order, limits=bool(limits))
    return (derive_asymmetric if asymmetric else derive)(chk.integrand, order=order, limits=limits)
