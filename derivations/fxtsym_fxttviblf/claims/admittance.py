"""Claims of Section II-B: the admittance model (eq10) that gives the reference ``x_r``.

(eq10) is integrated twice (SciPy) against the closed-form response of the
mass-spring-damper to the piecewise human force (fe) of Section IV.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import claim
from fxtsym.verify import Context, Result, compare, result_from_compare
from fxtsym_fxttviblf.claims._helpers import not_applicable


KM, KB, KK, FE = sp.symbols("k_m k_b k_k f_e", real=True)
XR_, DXR_, DDXR_, XD_, DXD_, DDXD_ = sp.symbols("x_r dx_r ddx_r x_d dx_d ddx_d", real=True)


def fe_pieces(a: float, t_on=20.0, t_full=21.0, t_release=30.0, t_off=31.0):
    """(fe) as a list of ``(t0, t1, c, lam)``: ``f = sum c exp(lam t)`` on ``[t0, t1)``.

    Parameters
    ----------
    a : float
        Amplitude ``a_i`` of (fe).
    t_on : float, optional
        Start of the rise [s].
    t_full : float, optional
        End of the rise [s].
    t_release : float, optional
        Start of the fall [s].
    t_off : float, optional
        End of the fall [s].

    Returns
    -------
    list of tuple
        ``(t0, t1, c, lam)`` per piece.
    """
    ipi = 1j * np.pi
    return [(t_on, t_full, a, 0.0), (t_on, t_full, -a / 2, ipi), (t_on, t_full, -a / 2, -ipi),
            (t_full, t_release, 2 * a, 0.0),
            (t_release, t_off, a, 0.0), (t_release, t_off, a / 2, ipi), (t_release, t_off, a / 2, -ipi)]


def fe_value(t, a: float):
    """(fe) evaluated directly from its printed cases.

    Parameters
    ----------
    t : array_like
        Times [s].
    a : float
        Amplitude ``a_i``.

    Returns
    -------
    numpy.ndarray
        ``f_e(t)``.
    """
    t = np.asarray(t, float)
    return np.select([(t >= 20) & (t < 21), (t >= 21) & (t < 30), (t >= 30) & (t < 31)],
                     [a * (1 - np.cos(np.pi * t)), 2 * a + 0 * t, a * (1 + np.cos(np.pi * t))], 0.0)


def admittance_error(t, a: float, km: float = 20.0, kb: float = 20.0, kk: float = 100.0):
    """Closed-form ``e = x_r - x_d`` and ``de/dt`` of (eq10) with zero initial error under (fe).

    Duhamel's integral ``e(t) = int_0^t h(t - s) f_e(s) ds`` with the impulse response
    ``h = (exp(mu+ t) - exp(mu- t)) / (k_m (mu+ - mu-))`` of ``k_m e'' + k_b e' + k_k e``,
    evaluated exactly per exponential piece of (fe) (requires distinct roots).

    Parameters
    ----------
    t : array_like
        Times [s].
    a : float
        Amplitude of (fe).
    km : float, optional
        Mass coefficient ``k_m``.
    kb : float, optional
        Damping coefficient ``k_b``.
    kk : float, optional
        Spring coefficient ``k_k``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(e, de/dt)``.
    """
    t = np.asarray(t, float)
    disc = complex(kb * kb - 4 * km * kk)
    mus = [(-kb + np.sqrt(disc)) / (2 * km), (-kb - np.sqrt(disc)) / (2 * km)]
    if abs(mus[0] - mus[1]) < 1e-12:
        raise ValueError("admittance_error needs distinct characteristic roots (k_b^2 != 4 k_m k_k)")
    den = km * (mus[0] - mus[1])
    e = np.zeros(t.shape, complex)
    de = np.zeros(t.shape, complex)
    for t0, t1, c, lam in fe_pieces(a):
        act = t > t0
        se = np.minimum(t, t1)
        for sgn, mu in ((1, mus[0]), (-1, mus[1])):
            # int_{t0}^{se} exp(mu (t - s)) c exp(lam s) ds, written to avoid overflow
            val = c * (np.exp(mu * (t - se) + lam * se) - np.exp(mu * (t - t0) + lam * t0)) / (lam - mu)
            val = np.where(act, val, 0)
            e += sgn * val / den
            de += sgn * mu * val / den
    return e.real, de.real


def xd_paper(t):
    """(xd): ``x_d = 0.18 [cos 0.5t, sin 0.5t]`` and its first two derivatives (rows: axes).

    Parameters
    ----------
    t : array_like
        Times [s].

    Returns
    -------
    numpy.ndarray
        Shape ``(3, 2, len(t))``: ``x_d``, its first and second derivative, per axis.
    """
    t = np.asarray(t, float)
    w, r = 0.5, 0.18
    x = np.stack([r * np.cos(w * t), r * np.sin(w * t)])
    dx = np.stack([-r * w * np.sin(w * t), r * w * np.cos(w * t)])
    ddx = -w * w * x
    return x, dx, ddx


def printed_eq10():
    """(eq10) as ``lhs - rhs``.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return KM * (DDXR_ - DDXD_) + KB * (DXR_ - DXD_) + KK * (XR_ - XD_) - FE


def integrate_eq10(printed, a: float, t_eval, km=20.0, kb=20.0, kk=100.0, axis: int = 0):
    """``x_r`` by integrating the printed (eq10), solved for ``ddx_r``, twice (SciPy DOP853).

    Integrated piecewise between the breakpoints of (fe) (20, 21, 30, 31 s), with
    ``x_r(0) = x_d(0)``, ``dx_r(0) = dx_d(0)``.

    Parameters
    ----------
    printed : sympy.Expr
        (eq10) as ``lhs - rhs`` (printed or mutated).
    a : float
        Amplitude of (fe).
    t_eval : numpy.ndarray
        Output times [s].
    km : float, optional
        Mass coefficient.
    kb : float, optional
        Damping coefficient.
    kk : float, optional
        Spring coefficient.
    axis : int, optional
        Axis of (xd).

    Returns
    -------
    numpy.ndarray
        Shape ``(2, len(t_eval))``: ``x_r`` and ``dx_r``.

    Raises
    ------
    ValueError
        If ``printed`` does not determine ``ddx_r`` uniquely.
    RuntimeError
        If the ODE solver fails.
    """
    from scipy.integrate import solve_ivp

    sol = sp.solve(sp.sympify(printed), DDXR_)
    if len(sol) != 1:
        raise ValueError(f"(eq10) as given does not determine ddx_r uniquely: {sol}")
    acc = sp.lambdify((XR_, DXR_, XD_, DXD_, DDXD_, FE, KM, KB, KK), sol[0], "numpy")

    import math

    trig = (math.cos, math.sin)[axis]
    dtrig = (lambda u: -math.sin(u), math.cos)[axis]

    def rhs(t, y):
        # scalar (xd) and (fe) inline: the solver calls this ~1e4 times
        x, dx = 0.18 * trig(0.5 * t), 0.09 * dtrig(0.5 * t)
        fe = (0.0 if t < 20 or t >= 31 else a * (1 - math.cos(math.pi * t)) if t < 21 else 2 * a if t < 30
              else a * (1 + math.cos(math.pi * t)))
        return [y[1], acc(y[0], y[1], x, dx, -0.25 * x, fe, km, kb, kk)]

    t_eval = np.asarray(t_eval, float)
    x0, dx0, _ = xd_paper(0.0)
    y = np.array([x0[axis], dx0[axis]], float)
    out = np.empty((2, t_eval.size))
    edges = [0.0, 20.0, 21.0, 30.0, 31.0, max(60.0, float(t_eval.max()))]
    for t0, t1 in zip(edges[:-1], edges[1:]):
        r = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-10, atol=1e-13, dense_output=True)
        if not r.success:
            raise RuntimeError(f"(eq10) integration failed on [{t0}, {t1}]: {r.message}")
        m = (t_eval >= t0) & (t_eval <= t1)
        if m.any():  # a coarse grid (verify --samples 10) may have no time in a segment
            out[:, m] = r.sol(t_eval[m])
        y = r.y[:, -1]
    return out


@claim("eq10", section="II-B", summary="x_r by integrating (eq10) twice",
       printed=printed_eq10,
       latex=(r"k_{m_i}\left( \ddot{x}_{r_i}-\ddot{x}_{d_i} \right) +k_{b_i}\left( \dot{x}_{r_i}-\dot{x}_{d_i} \right) +k_{k_i}\left( x_{r_i}-x_{d_i} \right) =f_{e_i}", r"$x_{r_i}$ can be derived by integrating (\ref{eq10}) twice."))
def check_eq10(printed, ctx: Context) -> Result:
    """(eq10): ``x_r`` obtained by integrating the printed admittance twice equals the closed form.

    Section IV data (``k_m = k_b = 20``, ``k_k = 100``, (fe) with ``a = (1, 2)``, (xd)),
    dense grid of ``ctx.samples`` times on [0, 60] s per axis.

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
    t = np.sort(np.concatenate([np.linspace(0, 60, ctx.samples), ctx.rng.uniform(0, 60, 16)]))
    worst = None
    for axis, a in enumerate((1.0, 2.0)):
        num = integrate_eq10(printed, a, t, axis=axis)
        e, de = admittance_error(t, a)
        x, dx, _ = xd_paper(t)
        c = compare(num[0], x[axis] + e, {"t": t}, scale=0.18)
        cd = compare(num[1], dx[axis] + de, {"t": t}, scale=0.09)
        for cc in (c, cd):
            if worst is None or cc.max_rel > worst.max_rel:
                worst = cc
    note = (f"characteristic roots -k_b/(2k_m) +- i sqrt(k_k/k_m - (k_b/2k_m)^2) = -{20 / 40:g} +- "
            f"{np.sqrt(100 / 20 - 0.25):.4g}i: stable for k_m, k_b, k_k > 0; steady offset during the plateau "
            "2a_i/k_k = (0.02, 0.04) m")
    r = result_from_compare(worst, f"SciPy DOP853 (rtol 1e-10) of the printed (eq10) vs Duhamel closed form; "
                                   f"{t.size} times x 2 axes (x_r and dx_r)", rtol=1e-7, note=note)
    return r


@claim("eq10.names", section="II-B", summary="names of the admittance coefficients",
       printed=printed_eq10,
       latex=r"Here $k_{m_i}$, $k_{b_i}$ and $k_{k_i}$ are the mass, spring and damping coefficients for each dimension")
def check_eq10_names(printed, ctx: Context) -> Result:
    """Text after (eq10): "k_m, k_b and k_k are the mass, spring and damping coefficients".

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
    p = sp.expand(printed)
    coeff_pos = sp.diff(p, XR_)
    coeff_vel = sp.diff(p, DXR_)
    coeff_acc = sp.diff(p, DDXR_)
    named = {"mass": KM, "spring": KB, "damping": KK}  # as the text names them
    actual = {"mass": coeff_acc, "spring": coeff_pos, "damping": coeff_vel}
    wrong = [k for k in named if sp.simplify(named[k] - actual[k]) != 0]
    if not wrong:
        return Result("pass", "symbolic coefficient extraction")
    return Result("fail", "symbolic coefficient extraction of (eq10)",
                  counterexample={k: f"text: {named[k]}, (eq10): {actual[k]}" for k in wrong},
                  corrected="k_b multiplies the velocity error (damping), k_k the position error (spring/stiffness)",
                  note="naming only; the model itself is a standard mass-spring-damper")


not_applicable('an ODE of the admittance model (integrated by DOP853) and the names of its coefficients: no inequality or identity over a box of real variables',
               'eq10', 'eq10.names')
