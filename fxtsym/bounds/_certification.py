"""Certified ``lambda_max(M_x)`` of (eq4) over the workspace, which ``lambda_3, lambda_4`` (s3_17) need.

Two links: ``M_x(q) = R(q_1) M_x(0, q_2) R(q_1)^T``, so its eigenvalues depend on ``q_2`` alone and ``q_2``
on the base-frame radius ``|x|`` alone; SymPy gives the closed form ``m_2 + m_1 / sin^2 q_2`` and
interval arithmetic (:mod:`mpmath.iv`, outward rounding) with branch and bound over the radii certifies
its maximum. ``n >= 3`` links: branch and bound in joint space (:mod:`fxtsym.bounds._joint_space`).
"""
from __future__ import annotations

import heapq
import math
from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym.bounds._workspace import MatrixBound, base_radius_range, describe_box
from fxtsym.config import BoundsSettings, Scenario
from fxtsym.models.plant import planar_arm_sympy

__all__ = ["MatrixBound", "lambda_max_cartesian", "lambda_max_joint", "lambda_max_mx_closed_form", "describe_box"]


@lru_cache(maxsize=1)
def _mass_matrices_in_c2() -> dict:
    """``M`` and ``M_x`` of the 2-link arm at ``q_1 = 0`` as functions of ``c = cos q_2`` (``sin^2 = 1 - c^2``).

    ``J(q) = R(q_1) J(0, q_2)`` (planar rotation), so ``M_x(q) = R M_x(0, q_2) R^T`` has the eigenvalues
    of ``M_x(0, q_2)``; its entries contain ``sin q_2`` only as ``sin^2 q_2`` in ``M_x11`` and ``M_x12^2``.
    """
    s = planar_arm_sympy(2)
    q1, q2 = s["q"]
    c, sn = sp.Symbol("c", real=True), sp.Symbol("s", positive=True)
    rep = {sp.cos(q2): c, sp.sin(q2): sn}
    M = s["M"].subs(q1, 0).subs(rep)
    J = s["J"].subs(q1, 0).subs(rep)
    Ji = J.inv()
    Mx = (Ji.T * M * Ji).applyfunc(sp.simplify)
    one_minus = 1 - c**2

    def in_c(e):
        e = sp.simplify(sp.expand(e).subs(sn**2, one_minus))
        if e.has(sn):
            raise RuntimeError(f"M_x entry not a function of cos q2 alone: {e}")
        return e

    entries = {"Mx": (in_c(Mx[0, 0]), in_c(Mx[1, 1]), in_c(Mx[0, 1] ** 2)),
               "M": (M[0, 0], M[1, 1], M[0, 1] ** 2)}
    lam = {k: (a + d) / 2 + sp.sqrt(((a - d) / 2) ** 2 + b2) for k, (a, d, b2) in entries.items()}
    return dict(c=c, m=s["m"], l=s["l"], entries=entries, lam_max=lam)


@lru_cache(maxsize=1)
def lambda_max_mx_closed_form() -> sp.Expr:
    """``lambda_max(M_x)`` of the 2-link point-mass arm in ``c = cos q_2``, derived and checked by SymPy.

    Returns
    -------
    sympy.Expr
        ``m2 + m1 / (1 - c^2)`` in the symbols ``c``, ``m1``, ``m2``.

    Raises
    ------
    RuntimeError
        If SymPy's eigenvalue of ``M_x`` is not this form (the model changed).
    """
    d = _mass_matrices_in_c2()
    c, (m1, m2) = d["c"], d["m"]
    a, dd, b2 = d["entries"]["Mx"]
    disc = sp.factor(sp.simplify(((a - dd) / 2) ** 2 + b2))
    half = m1 / (2 * (1 - c**2))
    if sp.simplify(disc - half**2) != 0:
        raise RuntimeError(f"unexpected discriminant of M_x: {disc}")
    closed = sp.simplify((a + dd) / 2 + half)
    if sp.simplify(closed - (m2 + m1 / (1 - c**2))) != 0:
        raise RuntimeError(f"unexpected lambda_max(M_x): {closed}")
    return m2 + m1 / (1 - c**2)


def _iv_eval(expr, env):
    """Evaluate a SymPy expression (Add/Mul/Pow/Symbol/Number) in :mod:`mpmath.iv` interval arithmetic."""
    from mpmath import iv

    if expr.is_Symbol:
        return env[expr]
    if expr.is_Integer:
        return iv.mpf(int(expr))
    if expr.is_Rational:
        return iv.mpf(int(expr.p)) / iv.mpf(int(expr.q))
    if expr.is_Float:
        return iv.mpf(str(expr))
    if expr.is_Add:
        out = iv.mpf(0)
        for a in expr.args:
            out = out + _iv_eval(a, env)
        return out
    if expr.is_Mul:
        out = iv.mpf(1)
        for a in expr.args:
            out = out * _iv_eval(a, env)
        return out
    if expr.is_Pow:
        base, ex = expr.args
        b = _iv_eval(base, env)
        if ex.is_Integer:
            k = int(ex)
            # iv's x**k is the exact range (x**2 of [-1, 2] is [0, 4]); negative k via the reciprocal
            return b ** k if k >= 0 else iv.mpf(1) / (b ** (-k))
        if ex == sp.Rational(1, 2):
            return iv.sqrt(b)
        return iv.exp(_iv_eval(ex, env) * iv.log(b))
    raise TypeError(f"interval evaluation does not support {type(expr).__name__}: {expr}")


def _c2_interval(r, l1, l2):
    from mpmath import iv

    L1, L2 = iv.mpf(repr(l1)), iv.mpf(repr(l2))
    return (r * r - L1 * L1 - L2 * L2) / (2 * L1 * L2)


def _certified_max(lam_expr, env_fixed: dict, c_sym, lengths, r_lo: float, r_hi: float, rtol: float,
                   *, cells: int = 16, max_evals: int = 20000) -> tuple:
    """Branch and bound: certified ``sup`` of ``lam(c(r))`` over ``r in [r_lo, r_hi]``.

    Upper bounds from interval evaluation on cells, lower bounds from (interval) point evaluations;
    the cell with the largest upper bound is bisected until ``U - L <= rtol L``.
    Returns ``(upper, lower, evaluations)``.
    """
    from mpmath import iv

    l1, l2 = lengths

    def upper(a, b):
        env = dict(env_fixed)
        env[c_sym] = _c2_interval(iv.mpf([a, b]), l1, l2)
        return math.nextafter(float(_iv_eval(lam_expr, env).b), math.inf)  # float() rounds to nearest

    def point(r):
        env = dict(env_fixed)
        env[c_sym] = _c2_interval(iv.mpf(r), l1, l2)
        return math.nextafter(float(_iv_eval(lam_expr, env).a), -math.inf)

    # 113-bit intervals: near a singular radius 1 - cos^2 q2 cancels catastrophically in double precision
    old_prec, iv.prec = iv.prec, 113
    try:
        edges = np.linspace(r_lo, r_hi, cells + 1) if r_hi > r_lo else np.array([r_lo, r_lo])
        heap, lower, evals = [], -math.inf, 0
        for a, b in zip(edges[:-1], edges[1:]):
            u = upper(float(a), float(b))
            lower = max(lower, point(float(a)), point(float(b)), point(0.5 * (a + b)))
            evals += 4
            heapq.heappush(heap, (-u, float(a), float(b)))
        while True:
            negu, a, b = heapq.heappop(heap)
            u = -negu
            if u - lower <= rtol * abs(lower) or b - a <= 1e-15 * max(1.0, abs(b)):
                heapq.heappush(heap, (negu, a, b))
                break
            if evals > max_evals:
                raise RuntimeError(f"certified bound did not converge in {max_evals} evaluations "
                                   f"(gap {u - lower:.3g}); the matrix may be unbounded near r = {a:.6g}")
            m = 0.5 * (a + b)
            lower = max(lower, point(m))
            for lo_, hi_ in ((a, m), (m, b)):
                heapq.heappush(heap, (-upper(lo_, hi_), lo_, hi_))
            evals += 3
    finally:
        iv.prec = old_prec
    return -heap[0][0], lower, evals


def _env(scenario: Scenario):
    from mpmath import iv

    d = _mass_matrices_in_c2()
    env = {}
    for sym, val in zip(d["m"], scenario.masses):
        env[sym] = iv.mpf(repr(float(val)))
    for sym, val in zip(d["l"], scenario.lengths):
        env[sym] = iv.mpf(repr(float(val)))
    return d, env


def lambda_max_cartesian(scenario: Scenario, settings: BoundsSettings | None = None) -> MatrixBound:
    """Upper bound of ``lambda_max(M_x)`` (eq4) over the workspace of ``settings``.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The arm, constraints and task origin.
    settings : fxtsym.config.BoundsSettings, optional
        Default ``scenario.bounds``.

    Returns
    -------
    MatrixBound
        Two links: certified by the closed form over the radii (``unbounded`` where ``det J = 0`` lies in
        the workspace). ``n >= 3``: :func:`fxtsym.bounds._joint_space.lambda_max_nd` (certified where
        branch and bound closes, else ``certified=False`` with a sampled maximum).
    """
    settings = settings or scenario.bounds
    if scenario.n != 2:
        from fxtsym.bounds._joint_space import lambda_max_nd

        return lambda_max_nd(scenario, settings, "Mx")
    lo, hi, reason = base_radius_range(scenario, settings)
    l1, l2 = scenario.lengths
    c_rng = tuple(min(1.0, max(-1.0, (r**2 - l1**2 - l2**2) / (2 * l1 * l2))) for r in (lo, hi))
    where = describe_box(scenario, settings)
    if reason:
        return MatrixBound(None, None, f"unbounded on {where}", True, reason, (lo, hi), c_rng)
    d, env = _env(scenario)
    up, low, ev = _certified_max(d["lam_max"]["Mx"], env, d["c"], scenario.lengths, lo, hi, settings.rtol)
    method = (f"interval arithmetic (mpmath.iv, outward rounding) with branch and bound over "
              f"|x| in [{lo:.6g}, {hi:.6g}] m (cos q2 in [{c_rng[0]:.6g}, {c_rng[1]:.6g}]), rel. gap <= "
              f"{settings.rtol:g}, {ev} interval evaluations; lambda(M_x) depends on q2 only "
              f"(J = R(q1) J(0, q2)) and q2 on |x| only; workspace = {where}")
    return MatrixBound(up, low, method, False, "", (lo, hi), c_rng, ev)


def lambda_max_joint(scenario: Scenario, settings: BoundsSettings | None = None) -> MatrixBound:
    """Upper bound of ``lambda_max(M)`` of the joint-space mass matrix (what the paper prints in (s3_17)).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    settings : fxtsym.config.BoundsSettings, optional
        ``None``: over all ``q``; else over the workspace.

    Returns
    -------
    MatrixBound
    """
    if scenario.n != 2:
        from fxtsym.bounds._joint_space import lambda_max_nd

        return lambda_max_nd(scenario, settings or scenario.bounds, "M", everywhere=settings is None)
    d, env = _env(scenario)
    l1, l2 = scenario.lengths
    if settings is None:
        lo, hi, where = abs(l1 - l2), l1 + l2, "all q"
    else:
        lo, hi, _ = base_radius_range(scenario, settings)
        where = f"the {settings.workspace} workspace"
    rtol = settings.rtol if settings is not None else 1e-6
    up, low, ev = _certified_max(d["lam_max"]["M"], env, d["c"], scenario.lengths, lo, hi, rtol)
    return MatrixBound(up, low, f"interval arithmetic with branch and bound over {where} "
                                f"(|x| in [{lo:.6g}, {hi:.6g}] m)", False, "", (lo, hi), None, ev)
