"""Claims on Section IV's human force (fe) and the admittance reference: (fe) continuous and C^1,
x_r = x_d while f_e = 0 (eq10).
"""
from __future__ import annotations

import math

import numpy as np
import sympy as sp

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _t_grid, not_applicable
from fxtsym_fxttviblf.claims._symbols import T
from fxtsym_fxttviblf.claims.admittance import admittance_error, integrate_eq10, printed_eq10, xd_paper


A_FE = sp.Symbol("a", positive=True)


def printed_fe():
    """(fe) as printed (``a`` for ``a_i``).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return sp.Piecewise((0, T < 20), (A_FE * (1 - sp.cos(sp.pi * T)), T < 21), (2 * A_FE, T < 30),
                        (A_FE * (1 + sp.cos(sp.pi * T)), T < 31), (0, True))


@claim("fe.continuity", section="IV", summary="(fe) continuous and C^1",
       printed=printed_fe,
       latex=r"f_{e_i}\left( t \right) =\left\{ \begin{array}{l} 0\ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ t<20\ or\ t\ge 31\\ a_i\left( 1-\cos \pi t \right) \ \ \ \ \ \ 20\le t<21\\ 2a_i\ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ \ 21\le t<30\\ a_i\left( 1+\cos \pi t \right) \ \ \ \ \ \ 30\le t<31 \end{array} \right.")
def check_fe_continuity(printed, ctx: Context) -> Result:
    """(fe) is continuous and ``C^1`` at 20, 21, 30, 31 s (one-sided values of each piece, symbolic).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    printed = sp.piecewise_fold(sp.sympify(printed))
    pieces = list(printed.args) if isinstance(printed, sp.Piecewise) else []
    if len(pieces) < 2:
        return Result("unchecked", "symbolic", note="not a Piecewise")
    jumps = {}
    for (e0, c0), (e1, _) in zip(pieces[:-1], pieces[1:]):
        tb = c0.rhs if isinstance(c0, sp.StrictLessThan) else None
        if tb is None:
            return Result("unchecked", "symbolic", note=f"condition {c0} is not t < const")
        for order in (0, 1, 2):
            dl = sp.simplify(sp.diff(e0, T, order).subs(T, tb) - sp.diff(e1, T, order).subs(T, tb))
            jumps[(float(tb), order)] = dl
    c0_ok = all(v == 0 for (tb, o), v in jumps.items() if o == 0)
    c1_ok = all(v == 0 for (tb, o), v in jumps.items() if o == 1)
    j2 = {tb: v for (tb, o), v in jumps.items() if o == 2 and v != 0}
    note = ("f'' jumps by " + ", ".join(f"{sp.sstr(v)} at {tb:g} s" for tb, v in j2.items())
            + " (f_e is C^1, not C^2: x_r is C^3); the text says the force is 'applied at 20s and removed at 31s' "
              "(consistent) but later 'applied and removed (at 20s and 30s)' (30 s is where the ramp-down starts); "
              "f_e_i indexes Cartesian axes (eq10), though the text says 'applied to each link'")
    bad = {f"t={tb:g}, d^{o}": sp.sstr(v) for (tb, o), v in jumps.items() if o < 2 and v != 0}
    if c0_ok and c1_ok:
        return Result("pass", "symbolic one-sided values of f and f' at the breakpoints", 0.0, 0.0, note=note)
    return Result("fail", "symbolic one-sided values of f and f' at the breakpoints", None, None, bad, note=note)


@claim("eq10.coincide", section="IV", summary="x_r = x_d when f_e = 0",
       printed=printed_eq10,
       latex=r"The $x_d$ and $x_r$ coincide when $f_e=0$.")
def check_eq10_coincide(printed, ctx: Context) -> Result:
    """"x_d and x_r coincide when f_e = 0": exact for t <= 20 s, only asymptotic after the force (t >= 31 s).

    ``x_r`` by integrating the printed (eq10) (SciPy) and by the closed form; the envelope
    ``|e| <= E exp(-k_b/(2k_m) (t - 31))`` of the free damped oscillation after 31 s is checked too.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    t = _t_grid(ctx)
    out = {}
    worst_before, env_ok = 0.0, True
    for axis, a in enumerate((1.0, 2.0)):
        num = integrate_eq10(printed, a, t, axis=axis)
        xd, _, _ = xd_paper(t)
        e, de = admittance_error(t, a)
        en = num[0] - xd[axis]
        before = t <= 20
        worst_before = max(worst_before, float(np.abs(en[before]).max()), float(np.abs(e[before]).max()))
        z, wd = 0.5, math.sqrt(100 / 20 - 0.25)
        e31, de31 = (float(v[0]) for v in admittance_error(np.array([31.0]), a))
        E = math.hypot(e31, (de31 + z * e31) / wd)
        after = t >= 31
        env_ok &= bool(np.all(np.abs(en[after]) <= E * np.exp(-z * (t[after] - 31)) * (1 + 1e-6) + 1e-12))
        out[axis + 1] = {tt: float(abs(admittance_error(np.array([tt]), a)[0][0])) for tt in (31, 35, 40, 60)}
    method = f"SciPy DOP853 of the printed (eq10) + closed form; {t.size} times x 2 axes"
    note = ("|x_r - x_d| after the force: " + "; ".join(
        f"axis {ax}: " + ", ".join(f"{v:.2g} m at {tt} s" for tt, v in d.items()) for ax, d in out.items()))
    if worst_before > 1e-9 or not env_ok:
        return Result("fail", method, worst_before, None, note=note + f"; max |x_r - x_d| on [0, 20] = {worst_before:.2g}")
    return Result("conditional", method, worst_before, None,
                  condition="exactly (x_r = x_d) for t <= 20 s (zero initial error, f_e = 0); for t >= 31 s only "
                            "asymptotically, |x_r - x_d| <= E exp(-(t - 31)/2) (checked on the grid)",
                  note=note + f"; max |x_r - x_d| on [0, 20] s = {worst_before:.2g} m (numerical)")


not_applicable('statements about a piecewise time signal and ODE trajectories (one-sided values, coincidence along t): no inequality over a box of real variables',
               'fe.continuity', 'eq10.coincide')
