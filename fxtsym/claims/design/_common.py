"""Shared machinery of the design claims: their registry, subjects, samplers and quadrature.

A design claim checks a property of the *scenario's* design (its barrier, its stabilising
function, its arm), not a printed formula. Its ``printed`` object is a :class:`Subject`: a
named builder ``scenario -> object under test`` that the check resolves against
``ctx.scenario`` (:func:`resolve`). A test hands in the object itself instead (a derivation with
a wrong partial, a task model with a negative mass) and watches the claim fail.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.claims._registry import Registry
from fxtsym.verify import Context

__all__ = ["DESIGN", "design_claim", "Subject", "resolve", "scenario_of", "barrier_of", "is_asymmetric",
           "float_safe_near_zero",
           "bound_names", "param_symbols", "barrier_samples", "graded_nodes", "quadrature", "mp_values",
           "MAX_QUAD", "MAX_MP"]

#: the design claims (filled on import of :mod:`fxtsym.claims.design`'s topic modules)
DESIGN = Registry()
#: ``@design_claim(id, section=..., latex=..., printed=Subject(...), summary=...)`` on :data:`DESIGN`
design_claim = DESIGN.claim

#: at most this many samples enter a quadrature check (the graded rule has ~700 nodes per sample)
MAX_QUAD = 20_000
#: at most this many points are evaluated with mpmath per check
MAX_MP = 300


@dataclass(frozen=True)
class Subject:
    """What a design claim checks, built from the scenario when the claim runs.

    Attributes
    ----------
    name : str
        What it is (shown in error messages), e.g. ``"the scenario's barrier derivation"``.
    build : callable
        ``build(scenario) -> object`` (a derivation, a ``casadi.Function``, a task model).
    """

    name: str
    build: Callable[[Any], Any]

    def __repr__(self):
        return f"<{self.name}>"


def scenario_of(ctx: Context):
    """The scenario a design claim checks.

    Parameters
    ----------
    ctx : fxtsym.verify.Context
        With ``scenario`` set, or ``None`` for the paper's.

    Returns
    -------
    fxtsym.config.Scenario
    """
    if ctx.scenario is not None:
        return ctx.scenario
    from fxtsym.config import paper_scenario

    return paper_scenario()


def resolve(subject, ctx: Context):
    """The object under test: ``subject.build(scenario)`` for a :class:`Subject`, else ``subject`` itself.

    Parameters
    ----------
    subject : Subject or object
        The claim's printed object, or a planted one handed to :meth:`fxtsym.verify.Claim.run`.
    ctx : fxtsym.verify.Context
        Gives the scenario.

    Returns
    -------
    object
    """
    return subject.build(scenario_of(ctx)) if isinstance(subject, Subject) else subject


def barrier_of(scenario):
    """The barrier derivation the scenario's laws use (same arguments, so the same cached object).

    A scenario whose barrier fails the core's checks can only come from bypassing
    :class:`fxtsym.config.Scenario`'s validation; it is derived anyway, so that the design claims
    say what is wrong with it instead of refusing to run.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``[barrier]`` (``integrand``, ``V`` or a registered ``name``), ``[constraints]`` (symmetric or
        asymmetric) and ``[controller] blf_order``.

    Returns
    -------
    fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation
    """
    text, asym = scenario.barrier.spec, scenario.constraints.asymmetric  # integrand, "V=...", or a name's
    order = scenario.controller.blf_order
    try:
        return blf.barrier_derivation(text, asymmetric=asym, order=order, limits=False)
    except blf.BarrierError:
        f = blf.parse_barrier(text, asymmetric=asym)
        if text.startswith(blf.V_PREFIX):  # a barrier given as V: f is V itself
            return blf.derive_v(f, asymmetric=asym, order=order, limits=False)
        return (blf.derive_asymmetric if asym else blf.derive)(f, order=order, limits=False)


def float_safe_near_zero(d) -> bool:
    """Whether the derivation's ``g`` and integrand are free of a 0/0 at ``z1 = 0`` in float64.

    A barrier given as V whose ``V_z1/z1`` SymPy does not cancel (e.g. a tan-BLF) cancels catastrophically
    in float64 for ``|z1|`` far below the width: float64 references (quadrature of the integrand) are then
    taken at ``|z1| >= 1e-3`` of the width, and the laws' Taylor branch there is checked against mpmath
    (``design.barrier.limits``).

    Parameters
    ----------
    d : fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation

    Returns
    -------
    bool
    """
    return bool(getattr(d, "gain_regular", True))


def is_asymmetric(d) -> bool:
    """Whether a derivation is of the asymmetric core.

    Parameters
    ----------
    d : fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation

    Returns
    -------
    bool
    """
    return isinstance(d, blf.AsymmetricDerivation)


def bound_names(d) -> tuple:
    """Names of the bound parameters of a derivation.

    Parameters
    ----------
    d : fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation

    Returns
    -------
    tuple of str
        ``("k_l", "k_u")`` or ``("k_c",)``.
    """
    return ("k_l", "k_u") if is_asymmetric(d) else ("k_c",)


def param_symbols(d) -> tuple:
    """``(z1, x_r, bounds...)`` symbols of a derivation (their names are the sample keys).

    Parameters
    ----------
    d : fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation

    Returns
    -------
    tuple of sympy.Symbol
    """
    return (blf.Z1, blf.X_R, blf.K_L, blf.K_U) if is_asymmetric(d) else (blf.Z1, blf.X_R, blf.K_C)


def _loguniform(rng, lo, hi, n):
    return 10.0 ** rng.uniform(math.log10(lo), math.log10(hi), n)


def barrier_samples(ctx: Context, asymmetric: bool, n: int, *, gap=(1e-6, 1e-1), z0=(1e-10, 1e-3),
                    margin: float = 0.02, special: int = 150) -> dict:
    """Seeded points of the barrier's domain ``lo < x_r, eta1 < hi``.

    Symmetric: ``k_c`` log-uniform in ``[0.05, 2]`` (``lo = -k_c``, ``hi = k_c``); asymmetric:
    ``k_l`` uniform in ``[-2, 1]``, width ``k_u - k_l`` log-uniform in ``[0.1, 3]``. ``x_r`` keeps
    ``margin`` (fraction of the width) from the bounds. ``special`` points have ``eta1`` at
    log-uniform distances ``gap`` (fractions of the width) from a bound, as many have ``|z1|``
    log-uniform in ``z0`` (fractions of the width); the rest is uniform, at least ``gap[0]`` from
    the bounds.

    Parameters
    ----------
    ctx : fxtsym.verify.Context
        Its seeded generator.
    asymmetric : bool
        Which domain.
    n : int
        Number of points.
    gap : tuple of float, optional
        Range of the distance of ``eta1`` from a bound, as a fraction of the width.
    z0 : tuple of float, optional
        Range of ``|z1|`` near 0, as a fraction of the width.
    margin : float, optional
        Distance of ``x_r`` from the bounds, as a fraction of the width.
    special : int, optional
        Points near a bound, and as many near ``z1 = 0`` (at most ``n/4`` each).

    Returns
    -------
    dict of numpy.ndarray
        ``z1, x_r, k_c`` (or ``z1, x_r, k_l, k_u``) and ``eta1``.
    """
    rng = ctx.rng
    if asymmetric:
        lo = rng.uniform(-2.0, 1.0, n)
        w = _loguniform(rng, 0.1, 3.0, n)
        hi = lo + w
    else:
        k = _loguniform(rng, 0.05, 2.0, n)
        lo, hi, w = -k, k, 2 * k
    xr = lo + w * rng.uniform(margin, 1 - margin, n)
    eta = lo + w * rng.uniform(gap[0], 1 - gap[0], n)
    q = min(n // 4, special)
    g = _loguniform(rng, *gap, q) * w[:q]
    eta[:q] = np.where(rng.uniform(0, 1, q) < 0.5, hi[:q] - g, lo[:q] + g)
    zz = _loguniform(rng, *z0, q) * np.sign(rng.uniform(-1, 1, q)) * w[q:2 * q]
    eta[q:2 * q] = xr[q:2 * q] + zz
    out = {"z1": eta - xr, "x_r": xr}
    out.update({"k_l": lo, "k_u": hi} if asymmetric else {"k_c": hi})
    out["eta1"] = eta
    return out


@lru_cache(maxsize=4)
def graded_nodes(levels: int = 22, per: int = 16) -> tuple:
    """Composite Gauss-Legendre rule on ``[0, 1]``, graded geometrically towards both ends.

    Breakpoints ``2^-j`` and ``1 - 2^-j`` (``j = 1..levels``): a pole of the integrand at a
    distance ``d`` beyond an end is always at least one segment width from the segment next to
    it, so each ``per``-point rule converges geometrically (ratio ~ 1/5.8 per node pair) for
    ``d`` down to ``2^-levels`` of the interval -- ``eta1`` within 1e-6 of a bound included.

    Parameters
    ----------
    levels : int, optional
        Grading levels per end.
    per : int, optional
        Gauss-Legendre points per segment.

    Returns
    -------
    tuple of numpy.ndarray
        Nodes ``s`` in ``(0, 1)`` and weights (summing to 1).
    """
    inner = [2.0 ** -j for j in range(levels, 0, -1)]
    bps = np.array([0.0, *inner, *[1 - b for b in reversed(inner[:-1])], 1.0])
    t, w = np.polynomial.legendre.leggauss(per)
    a, b = bps[:-1, None], bps[1:, None]
    s = (a + 0.5 * (t + 1) * (b - a)).ravel()
    ws = (0.5 * w * (b - a)).ravel()
    return s, ws


def quadrature(expr, d, samples: dict, *, chunk: int = 500) -> np.ndarray:
    """``int_0^{z1} expr(delta) d delta`` per sample, by the graded rule of :func:`graded_nodes`.

    Parameters
    ----------
    expr : sympy.Expr
        Integrand in ``delta`` and the derivation's parameters (``x_r``, bounds).
    d : fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation
        Gives the parameters.
    samples : dict
        Of :func:`barrier_samples`.
    chunk : int, optional
        Samples per vectorised block (bounds the memory).

    Returns
    -------
    numpy.ndarray
    """
    params = param_symbols(d)[1:]
    f = sp.lambdify((blf.DELTA, *params), expr, "numpy")
    s, w = graded_nodes()
    z1 = np.asarray(samples["z1"], float)
    out = np.empty_like(z1)
    for i in range(0, z1.size, chunk):
        sl = slice(i, i + chunk)
        args = [np.asarray(samples[str(p)], float)[sl, None] for p in params]
        with np.errstate(all="ignore"):
            vals = np.broadcast_to(f(z1[sl, None] * s[None, :], *args), (z1[sl].size, s.size))
        out[sl] = z1[sl] * (vals @ w)
    return out


def mp_values(expr, symbols, points, dps: int = 50) -> np.ndarray:
    """``expr`` at points given as mpmath numbers (computed at ``dps`` digits by the caller).

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    symbols : sequence of sympy.Symbol
        Its arguments.
    points : list of sequence
        One tuple of ``mpmath.mpf`` per point, in the order of ``symbols``.
    dps : int, optional
        Working digits.

    Returns
    -------
    numpy.ndarray
        Values (NaN where the expression is complex or undefined).
    """
    import mpmath
    from sympy.codegen.cfunctions import log1p

    # log1p is SymPy's codegen function: lambdify's mpmath printer needs it spelled out
    f = sp.lambdify(list(symbols), expr.replace(log1p, lambda a: sp.log(1 + a)), "mpmath")
    out = np.full(len(points), np.nan)
    with mpmath.workdps(dps):
        for i, p in enumerate(points):
            try:
                y = f(*p)
            except (ZeroDivisionError, ValueError, TypeError):
                continue
            if not isinstance(y, mpmath.mpc) or y.imag == 0:
                out[i] = float(mpmath.re(y))
    return out
