"""Signals in ``t`` written as formulas: the human force ``[admittance] fe`` and the reference ``[trajectory] x_d``.

Each entry is a restricted SymPy formula in ``t`` [s], read by the parser of the asymmetric bounds
(:func:`fxtsym.config.parse_time_expression`: no ``eval``, only numbers, ``t``, arithmetic and the
functions of :data:`fxtsym.config._base.FORMULA_FUNCTIONS`, the guard against huge powers), with
``Heaviside`` besides (``Heaviside(0) = 1/2``), so that a force can switch on and off:
``"2*(Heaviside(t - 20) - Heaviside(t - 30))"``.

The reference's derivatives ``dx_d``, ``ddx_d`` are SymPy's (exact, not finite differences). A
``DiracDelta`` in them marks a jump of ``x_d`` (in ``dx_d``) or of its velocity (in ``ddx_d``: a kink).
Where its weight at the roots of its argument inside the run is not zero, the reference is refused: the
admittance model (eq10) is driven by ``ddx_d`` and would never see the impulse, so ``x_r`` would no longer
follow ``x_d``. Elsewhere it is dropped: ``Max(0, t - 5)**2`` is continuously differentiable and accepted,
``Abs(t - 5)`` (a kink at 5 s) is refused.

The checks here evaluate the SymPy expressions with :func:`sympy.lambdify` (NumPy); the loop, the export
and the NumPy twins of :mod:`fxtsym.models.admittance` use their CasADi translation (:func:`fxtsym.blf.sympy_to_casadi`),
which is not imported here: the settings model stays below the engine (no import circle through ``blf``).
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from fxtsym.config._constraints import parse_time_expression, time_symbol

# SymPy is imported inside the functions that parse or derive a formula: a scenario without formulas
# (the paper's) is read without it (issue 20: a warm-cache `fxtsym simulate` never imports it)
if TYPE_CHECKING:
    import sympy as sp

__all__ = ["parse_signal", "signal_parse_problems", "reference_derivatives", "numeric", "signal_problems",
           "reach_problems", "MAX_GRID"]

#: the most samples a signal is checked on (a longer run's grid is sampled uniformly at this many points)
MAX_GRID = 1_000_000

_ACCEL = "the admittance model (eq10) takes its acceleration ddx_d, so x_d must be continuously differentiable"


def parse_signal(text: str) -> sp.Expr:
    """A signal ``s(t)`` of ``fe`` or ``x_d`` from its text (the bounds' parser, with ``Heaviside``).

    Parameters
    ----------
    text : str
        A formula in ``t`` [s].

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ValueError
        If the text is not an allowed formula in ``t`` alone, or is not real.
    """
    import sympy as sp

    expr = parse_time_expression(text, heaviside=True)
    if expr.has(sp.I):
        raise ValueError(f"{text!r} is not real (it has the imaginary unit)")
    return expr


def signal_parse_problems(table: str, key: str, texts: tuple) -> list:
    """Each entry of ``fe`` / ``x_d`` a string that parses (the table's own check; the grid needs ``[sim]``).

    Parameters
    ----------
    table, key : str
        ``"admittance", "fe"`` or ``"trajectory", "x_d"``, for the messages.
    texts : tuple
        The entries.

    Returns
    -------
    list of str
        Messages naming ``[table] key[i]``.
    """
    out = []
    for i, e in enumerate(texts):
        if not isinstance(e, str):
            out.append(f"[{table}] {key}[{i}] must be a string (a formula in t), got {e!r}")
            continue
        try:
            parse_signal(e)
        except ValueError as exc:
            out.append(f"[{table}] {key}[{i}]: {exc}")
    return out


def _strip(expr: sp.Expr):
    """``expr`` without its ``DiracDelta`` terms, and those terms as ``(weight, argument)`` pairs."""
    import sympy as sp

    deltas = sorted(expr.atoms(sp.DiracDelta), key=str)
    out = []
    for d in deltas:
        D = sp.Dummy("D")
        w = sp.diff(expr.xreplace({d: D}), D).xreplace({D: 0})
        out.append((w, d.args[0], len(d.args) > 1 and d.args[1] != 0))
    return (expr.xreplace({d: 0 for d in deltas}) if deltas else expr), tuple(out)


@lru_cache(maxsize=256)
def reference_derivatives(text: str) -> tuple:
    """``x_d``, ``dx_d``, ``ddx_d`` of one entry of ``[trajectory] x_d`` by SymPy, and where it is not smooth.

    Parameters
    ----------
    text : str
        The formula in ``t``.

    Returns
    -------
    tuple
        ``(x, dx, ddx, impulses)``: SymPy expressions (``dx``, ``ddx`` without ``DiracDelta`` terms, the
        derivatives almost everywhere) and ``impulses``, one ``(order, weight, argument, higher)`` per
        ``DiracDelta(argument)`` term removed: order 1 = a jump of ``x_d``, 2 = a jump of its velocity;
        ``higher`` = a derivative of the delta (always a jump).

    Raises
    ------
    ValueError
        As :func:`parse_signal`.
    """
    import sympy as sp

    T = time_symbol()
    x = parse_signal(text)
    dx, imp1 = _strip(sp.diff(x, T))
    ddx, imp2 = _strip(sp.diff(dx, T))
    return x, dx, ddx, tuple((1, *i) for i in imp1) + tuple((2, *i) for i in imp2)


def numeric(expr: sp.Expr):
    """``expr`` (in :data:`fxtsym.config.T`) as a NumPy function of an array of times (``sympy.lambdify``).

    Parameters
    ----------
    expr : sympy.Expr

    Returns
    -------
    callable
        ``f(t) -> numpy.ndarray`` of the shape of ``t`` (constants broadcast; NaN where it is not real).
    """
    import sympy as sp

    f = sp.lambdify(time_symbol(), expr, modules=[{"Heaviside": lambda x, h0=0.5: np.heaviside(x, float(h0))}, "numpy"])

    def ev(ts):
        ts = np.asarray(ts, dtype=float)
        with np.errstate(all="ignore"):
            v = np.asarray(f(ts))
        if np.iscomplexobj(v):  # not real there: as CasADi's NaN
            v = np.where(np.abs(v.imag) > 0, np.nan, v.real)
        return np.broadcast_to(np.asarray(v, dtype=float), ts.shape)

    return ev


def _grid(t_final: float, dt: float) -> np.ndarray:
    n = int(round(t_final / dt)) if dt > 0 and math.isfinite(t_final / dt) else 0
    if n + 1 > MAX_GRID:
        return np.linspace(0.0, n * dt, MAX_GRID)
    return np.arange(n + 1) * dt


def _roots(f, grid: np.ndarray) -> list:
    """Roots of ``f`` on the span of ``grid``: zeros and sign changes on it, refined by bisection."""
    with np.errstate(all="ignore"):
        g = f(grid)
    out = [float(x) for x in grid[g == 0]]
    k = np.flatnonzero(np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (np.sign(g[:-1]) * np.sign(g[1:]) < 0))
    for i in k[:100]:  # a signal with more jumps than this is reported at its first ones
        lo, hi, glo = float(grid[i]), float(grid[i + 1]), float(g[i])
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            gm = float(f(np.array([mid]))[0])
            if gm == 0:
                lo = hi = mid
                break
            lo, hi, glo = (mid, hi, gm) if np.sign(gm) == np.sign(glo) else (lo, mid, glo)
        out.append(0.5 * (lo + hi))
    return sorted(out)


def _impulse_problems(where: str, text: str, impulses, grid) -> list:
    """A jump of ``x_d`` or of its velocity inside the run (a ``DiracDelta`` of nonzero weight)."""
    import sympy as sp

    T = time_symbol()
    out = []
    for order, weight, arg, higher in impulses:
        what = "jumps" if order == 1 else "has a kink (its velocity jumps)"
        g, w = numeric(arg), numeric(weight)
        dg = numeric(sp.diff(arg, T))
        for r in _roots(g, grid):
            with np.errstate(all="ignore"):
                wr, slope = float(w(np.array([r]))[0]), float(dg(np.array([r]))[0])
            size = wr / abs(slope) if slope else wr
            if higher or not (abs(size) <= 1e-9):
                out.append(f"{where} = {text!r} {what} at t = {r:.6g} s (by {size:.3g}): {_ACCEL}")
                break
    return out


@lru_cache(maxsize=64)
def _grid_problems(table: str, key: str, texts: tuple, t_final: float, dt: float, reference: bool) -> tuple:
    out = []
    for i, s in enumerate(texts):
        where = f"[{table}] {key}[{i}]"
        try:
            if reference:
                x, dx, ddx, imp = reference_derivatives(s)
                exprs = (("", x), (" (its velocity dx_d)", dx), (" (its acceleration ddx_d)", ddx))
            else:
                exprs, imp = (("", parse_signal(s)),), ()
            grid = _grid(t_final, dt)
            for what, e in exprs:
                with np.errstate(all="ignore"):
                    v = numeric(e)(grid)
                bad = np.flatnonzero(~np.isfinite(v))
                if bad.size:
                    out.append(f"{where} = {s!r}{what} is not finite at t = {grid[bad[0]]:g} s (checked on the run's "
                               f"time grid, 0 .. {grid[-1]:g} s)")
                    break
            else:
                out += _impulse_problems(where, s, imp, grid)
        except ValueError as exc:
            out.append(f"{where}: {exc}")
        except (NotImplementedError, KeyError, TypeError, RecursionError) as exc:
            out.append(f"{where} = {s!r} cannot be evaluated ({exc})")
    return tuple(out)


def signal_problems(scenario) -> list:
    """Every problem of ``[admittance] fe`` and ``[trajectory] x_d`` that needs the rest of the scenario.

    * one ``fe`` entry per task axis (m), one ``x_d`` entry per axis (or, for a pose task, 2 entries:
      x, y, with ``phi_d`` from ``phi_offset, phi_amp, phi_freq``);
    * finite values (and, for ``x_d``, finite velocity and acceleration) at every time of the run's grid;
    * ``x_d`` continuous with a continuous velocity inside the run.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    list of str
        Messages naming ``[admittance] fe`` / ``[trajectory] x_d`` and the broken condition.
    """
    out = []
    m, n, s = scenario.plant.m, scenario.plant.n, scenario.sim
    axes = scenario.plant.axes_text()
    fe, xd = scenario.admittance.fe, scenario.trajectory.x_d
    if fe and len(fe) != m:
        out.append(f"[admittance] fe has {len(fe)} entries, {axes}: one force [N] per axis")
    pose = m == 3 and not scenario.plant.urdf
    if xd and len(xd) != m and not (pose and len(xd) == 2):
        out.append(f"[trajectory] x_d has {len(xd)} entries, {axes}: one per axis"
                   + (" (or 2: x, y, with phi_d from phi_offset, phi_amp, phi_freq)" if pose else ""))
    if not (math.isfinite(s.t_final) and math.isfinite(s.dt) and s.dt > 0 and s.t_final >= 0):
        return out  # [sim] reported it; there is no grid to check on
    if fe:
        out += _grid_problems("admittance", "fe", tuple(fe), float(s.t_final), float(s.dt), False)
    if xd:
        out += _grid_problems("trajectory", "x_d", tuple(xd), float(s.t_final), float(s.dt), True)
    return out


def reach_problems(scenario) -> list:
    """A reference ``x_d`` that leaves every point an arm of these links reaches, on the run's grid.

    The task origin is a reachable point, so every reachable position is within twice the sum of the
    link lengths of it (as for the circle, :func:`fxtsym._preflight.reach_problems`).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    list of str
        Naming ``[trajectory] x_d`` (empty if the reference may be reachable or is not finite: that is
        reported by :func:`signal_problems`).
    """
    xd, s = scenario.trajectory.x_d, scenario.sim
    if len(xd) < 2 or not (math.isfinite(s.t_final) and math.isfinite(s.dt) and s.dt > 0):
        return []
    try:
        grid = _grid(float(s.t_final), float(s.dt))
        r = np.hypot(*(numeric(parse_signal(e))(grid) for e in xd[:2]))
    except (ValueError, NotImplementedError, KeyError, TypeError, RecursionError):
        return []
    if not np.isfinite(r).all():
        return []
    reach = sum(scenario.plant.lengths)
    k = int(np.argmax(r))
    if not r[k] <= 2 * reach:
        return [f"[trajectory] x_d: |(x_d[0], x_d[1])| = {r[k]:.4g} m at t = {grid[k]:g} s: the reference leaves every "
                f"point the arm reaches (links sum to {reach:.4g} m, so |x_d| <= {2 * reach:.4g} m from the task "
                "origin)"]
    return []
