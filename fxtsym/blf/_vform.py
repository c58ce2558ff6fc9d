"""A barrier given as V itself (``[barrier] V``): parsed, checked and derived by SymPy, no integration.

The integrand form (:mod:`fxtsym.blf._checks`) needs SymPy to close ``int_0^{z1} f``; a barrier given
as ``V(z1, x_r, k)`` needs no integral: every quantity of the design is a derivative of ``V``. With
``z1, x_r`` and the bounds independent (``eta1 = z1 + x_r``)::

    g = V_z1 / z1,    rho = g - V_xr / z1,    omega = V_kc / z1 + z1 g / k_c   (symmetric)
                                              omega_l = V_kl / z1, omega_u = V_ku / z1  (asymmetric)

which are the definitions (s3_4)/(s3_6) the integral form satisfies too (there ``V_z1 = f(z1) = z1 g``),
so the stabilising function (:mod:`fxtsym.laws.stabilising`) is the same. Each has a removable singularity at
``z1 = 0`` (``V(0) = 0`` and ``V_z1(0) = 0`` for every ``x_r``, ``k``); the laws' core evaluates its
Taylor branch there, whose coefficients come from SymPy's series of ``V`` in ``z1``:
``V = sum_j g_j z1^(j+2)/(j+2)``, the core's convention (:func:`fxtsym.blf.tviblf_sx`). ``g`` itself
has the singularity unless SymPy cancels ``z1`` from ``V_z1/z1`` (then :attr:`gain_regular`).

Symbols of the text: the error ``z1`` or the state ``eta1`` (alias ``x``; ``eta1 = z1 + x_r``), the
reference ``x_r``, and the bound ``k_c`` (symmetric) or ``k_l``, ``k_u`` (asymmetric bounds).

Checks before any use (:func:`check_v`), each failure naming ``[barrier] V`` and the condition:
``V(0) = 0``; C^2 on the open set (no non-smooth function, else its second partials sampled for a
jump at ``z1 = 0``; value, gradient and Hessian finite and real on a seeded sample); ``g > 0`` and
``g(0) > 0`` (so ``V > 0`` for ``z1 != 0``, sampled too); ``V -> +oo`` at each bound (a BLF).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym.blf._asymmetric import K_L, K_U, AsymmetricDerivation
from fxtsym.blf._derive import DELTA, K_C, X_R, Z1, BLFDerivation, _taylor

__all__ = ["V_KEY", "V_PREFIX", "parse_v", "check_v", "derive_v", "v_symbols"]

#: the TOML key named by every problem of a barrier given as V
V_KEY = "[barrier] V"
#: prefix of the barrier key string (:func:`fxtsym.blf.barrier_derivation`) of a barrier given as V
V_PREFIX = "V="
#: functions whose derivatives are not continuous where their argument vanishes
_NON_SMOOTH = (sp.Abs, sp.sign, sp.Min, sp.Max, sp.Heaviside, sp.floor, sp.ceiling, sp.Piecewise)
_SAMPLES = 4000


def v_symbols(asymmetric: bool) -> dict:
    """The names a V text may use, and what each stands for.

    Parameters
    ----------
    asymmetric : bool
        Bounds ``k_l, k_u`` instead of ``k_c``.

    Returns
    -------
    dict of str to sympy.Expr
        ``z1``, ``eta1`` and ``x`` (both ``z1 + x_r``), ``x_r`` and the bound symbols.
    """
    out = {"z1": Z1, "eta1": Z1 + X_R, "x": Z1 + X_R, "x_r": X_R}
    out.update({"k_l": K_L, "k_u": K_U} if asymmetric else {"k_c": K_C})
    return out


def parse_v(text: str, *, asymmetric: bool, key: str = V_KEY) -> sp.Expr:
    """``V(z1, x_r, bounds)`` from its text, by the project's restricted formula parser.

    Parameters
    ----------
    text : str
        SymPy text in :func:`v_symbols`.
    asymmetric : bool
        Which bound symbols are allowed.
    key : str, optional
        What the messages name.

    Returns
    -------
    sympy.Expr
        In :data:`Z1`, :data:`X_R` and :data:`K_C` (or :data:`K_L`, :data:`K_U`).

    Raises
    ------
    fxtsym.blf.BarrierError
        If the text does not parse, has other names, or is empty.
    """
    from fxtsym.blf._common import BarrierError
    from fxtsym.config._base import parse_formula  # the parser alone: config itself checks barriers with blf

    syms = v_symbols(asymmetric)
    names = ", ".join(syms)
    if not isinstance(text, str) or not text.strip():
        raise BarrierError([f"{key} must be a non-empty SymPy expression in {names}"])
    try:
        expr = parse_formula(text, dict(syms))
    except ValueError as exc:
        msg = str(exc)
        other = " (asymmetric [constraints]: k_l, k_u)" if asymmetric else " (symmetric [constraints]: k_c)"
        if "has names" in msg:
            extra = msg.split("has names ")[1].split(";")[0]
            raise BarrierError([f"{key} has names {extra} besides {names}{other}"]) from None
        raise BarrierError([f"{key} {text!r} is not a SymPy expression in {names}: {msg}"]) from None
    extra = sorted(str(s) for s in expr.free_symbols - {Z1, X_R, K_C, K_L, K_U})
    if extra:
        raise BarrierError([f"{key} has symbols {extra} besides {names}"])
    if not expr.has(Z1):
        raise BarrierError([f"{key} does not depend on the error z1 (or eta1): it cannot be a barrier"])
    return expr


def _bounds(asymmetric: bool) -> tuple:
    return (K_L, K_U) if asymmetric else (K_C,)


def _sample(asymmetric: bool, n: int, seed: int = 13) -> dict:
    """Seeded points of the open set (half near an end, some with tiny or zero ``z1``), as float arrays."""
    from fxtsym.blf._common import _sample as integrand_sample

    pts = integrand_sample(asymmetric, n, seed)
    z = np.asarray(pts.pop(DELTA), float)
    rng = np.random.default_rng(seed + 1)
    lo, hi = (pts[K_L], pts[K_U]) if asymmetric else (-pts[K_C], pts[K_C])
    w = hi - lo
    q = n // 8  # tiny errors: a jump of the second derivative at z1 = 0 shows there
    xr = np.asarray(pts[X_R], float)
    sg = np.sign(rng.uniform(-1, 1, q))
    room = np.where(sg > 0, hi[:q] - xr[:q], xr[:q] - lo[:q])  # keep eta1 inside the set
    z[:q] = sg * np.minimum(10.0 ** rng.uniform(-7, -3, q) * w[:q], 0.5 * room)
    z[q:q + 8] = 0.0
    out = {Z1: z, X_R: xr}
    out.update({b: np.asarray(pts[b], float) for b in _bounds(asymmetric)})
    return out


def _values(expr, pts: dict) -> np.ndarray:
    syms = list(pts)
    # DiracDelta terms (derivatives of Abs/sign) vanish off their point: the jump test of _c2 sees the kink
    expr = expr.subs({a: 0 for a in expr.atoms(sp.DiracDelta)}) if expr.has(sp.DiracDelta) else expr
    with np.errstate(all="ignore"):
        val = sp.lambdify(syms, expr, "numpy")(*pts.values())
    return np.broadcast_to(np.asarray(val, dtype=complex), next(iter(pts.values())).shape)


def _real_finite(val: np.ndarray) -> np.ndarray:
    return np.isfinite(val) & (np.abs(val.imag) <= 1e-12 * np.maximum(np.abs(val), 1e-300))


def _at(pts: dict, i: int) -> str:
    return ", ".join(f"{s}={pts[s][i]:.6g}" for s in pts)


def _dom(asymmetric: bool) -> str:
    return "k_l < x_r, eta1 < k_u" if asymmetric else "|x_r|, |eta1| < k_c"


def _vanishes(V: sp.Expr, asymmetric: bool, key: str) -> tuple:
    v0 = V.subs(Z1, 0)
    try:
        if sp.simplify(v0) == 0:
            return None, "V(0) = 0: symbolically"
    except Exception:  # noqa: BLE001 -- SymPy's simplifier may fail on exotic input: sample instead
        pass
    pts = _sample(asymmetric, 400)
    val = _values(v0, {s: a for s, a in pts.items() if s != Z1} | {Z1: np.zeros_like(pts[Z1])})
    bad = ~(_real_finite(val) & (np.abs(val) <= 1e-12 * (1 + np.abs(val))))
    if bad.any():
        i = int(np.argmax(bad))
        return (f"{key} does not vanish at z1 = 0 (eta1 = x_r): V(0) = {sp.sstr(v0)[:80]} = {val[i].real:.6g} at "
                f"{_at({s: a for s, a in pts.items() if s != Z1}, i)} (a Lyapunov function needs V(0) = 0)"), ""
    return None, "V(0) = 0: on 400 seeded samples (SymPy could not simplify it to 0)"


def _c2(V: sp.Expr, asymmetric: bool, key: str) -> tuple:
    """``(problem or None, note)`` for V being C^2 on the open set."""
    xs = (Z1, X_R, *_bounds(asymmetric))
    grad = [sp.diff(V, s) for s in xs]
    hess = [sp.diff(gr, s) for i, gr in enumerate(grad) for s in xs[i:]]
    pts = _sample(asymmetric, _SAMPLES)
    rough = sorted({type(f).__name__ for f in V.atoms(*_NON_SMOOTH)} if V.has(*_NON_SMOOTH) else set())
    for what, exprs in (("V", [V]), ("its gradient", grad), ("its second partial derivatives", hess)):
        for e in exprs:
            val = _values(e, pts)
            bad = ~_real_finite(val)
            if bad.any():
                i = int(np.argmax(bad))
                return (f"{key} is not C^2 on the open set {_dom(asymmetric)}: {what} not finite and real "
                        f"({sp.sstr(e)[:80]} = {val[i]:.6g}) at {_at(pts, i)}"), ""
    if rough:  # a kink or jump of a second partial at z1 = 0 (e.g. sign(z1) z1^2): compare the sides
        base = {s: a[:200] for s, a in pts.items()}
        w = (base[K_U] - base[K_L]) if asymmetric else 2 * base[K_C]
        for e in hess:
            sides = [_values(e, base | {Z1: sg * 1e-6 * w}).real for sg in (-1.0, 1.0)]
            scale = np.maximum(np.abs(sides[0]) + np.abs(sides[1]), 1e-300)
            jump = np.abs(sides[1] - sides[0]) / scale
            if np.nanmax(jump) > 1e-3:
                i = int(np.nanargmax(jump))
                return (f"{key} is not C^2 on the open set {_dom(asymmetric)}: its second partial "
                        f"{sp.sstr(e)[:80]} jumps across z1 = 0 ({sides[0][i]:.6g} vs {sides[1][i]:.6g} at "
                        f"z1 = -+1e-6 of the width, {_at({s: a for s, a in base.items() if s != Z1}, i)})"), ""
        return None, (f"C^2: has {', '.join(rough)}; second partials finite on {_SAMPLES} seeded samples and "
                      "continuous across z1 = 0 (sampled)")
    return None, (f"C^2: composed of smooth functions; value, gradient and second partials finite and real on "
                  f"{_SAMPLES} seeded samples")


def _gain_zero(V: sp.Expr, asymmetric: bool, key: str) -> tuple:
    """``g(0) = V_z1z1(0) > 0`` (``alpha`` divides by ``g``)."""
    g0 = sp.diff(V, Z1, 2).subs(Z1, 0)
    pts = _sample(asymmetric, 400)
    rest = {s: a for s, a in pts.items() if s != Z1}
    val = _values(g0, rest | {Z1: np.zeros_like(pts[Z1])})
    bad = ~(_real_finite(val) & (val.real > 0))
    if bad.any():
        i = int(np.argmax(bad))
        return (f"{key} is not positive definite at z1 = 0: g(0) = d^2V/dz1^2 at z1 = 0 must be > 0, but it is "
                f"{val[i].real:.6g} at {_at(rest, i)}"), ""
    return None, "g(0) = V_z1z1(0) > 0 on 400 seeded samples"


def _v_positive(V: sp.Expr, asymmetric: bool, key: str) -> tuple:
    pts = _sample(asymmetric, _SAMPLES)
    keep = pts[Z1] != 0
    pts = {s: a[keep] for s, a in pts.items()}
    w = (pts[K_U] - pts[K_L]) if asymmetric else 2 * pts[K_C]
    big = np.abs(pts[Z1]) > 1e-4 * w  # float64 cancels in V itself below that; g > 0 covers it
    pts = {s: a[big] for s, a in pts.items()}
    val = _values(V, pts)
    bad = ~(_real_finite(val) & (val.real > 0))
    if bad.any():
        i = int(np.argmax(bad))
        return (f"{key} is not positive definite: V must be > 0 for z1 != 0 on {_dom(asymmetric)}, but "
                f"V = {val[i].real:.6g} at {_at(pts, i)}"), ""
    return None, f"V > 0 for z1 != 0 on {int(big.sum())} seeded samples"


def _unbounded(V: sp.Expr, asymmetric: bool, key: str) -> tuple:
    """``V -> +oo`` at each bound, numerically: along ``eta1 = bound -+ 10^-j`` width, ``j = 2..12`` (mpmath).

    ``V`` must increase along the sequence and its increase per decade must not decay (last >= 0.1 of the
    first): constant for a logarithmic barrier, growing for a power or tan one, decaying geometrically for
    a bounded ``V``. (SymPy's one-sided limits of the integrand form take seconds on logarithms of V.)
    """
    import mpmath

    rng = np.random.default_rng(17)
    syms = (Z1, X_R, *_bounds(asymmetric))
    f = sp.lambdify(syms, V, "mpmath")
    worst = None
    with mpmath.workdps(30):
        for _ in range(12):
            if asymmetric:
                lo = mpmath.mpf(rng.uniform(-2, 1))
                w = mpmath.mpf(10.0 ** rng.uniform(-1, 0.5))
                pars, hi = (lo, lo + w), lo + w
            else:
                k = mpmath.mpf(10.0 ** rng.uniform(-1.3, 0.5))
                lo, hi, w, pars = -k, k, 2 * k, (k,)
            xr = lo + w * mpmath.mpf(rng.uniform(0.05, 0.95))
            for side, end, sg in (("the upper bound", hi, -1), ("the lower bound", lo, 1)):
                try:
                    vals = [f(end + sg * w * mpmath.mpf(10) ** -j - xr, xr, *pars) for j in range(2, 13)]
                    vals = [float(v) if not isinstance(v, mpmath.mpc) or v.imag == 0 else float("nan")
                            for v in (mpmath.re(v) if isinstance(v, mpmath.mpc) and v.imag == 0 else v for v in vals)]
                except (ZeroDivisionError, ValueError, TypeError):
                    vals = [float("nan")]
                inc = np.diff(vals)
                ok = len(vals) > 1 and np.all(np.isfinite(vals)) and np.all(inc > 0)
                ratio = float(inc[-1] / inc[0]) if ok else -np.inf
                if worst is None or ratio < worst[0]:
                    worst = (ratio, side, float(xr), [float(p) for p in pars], vals[-1] if vals else None)
    ratio, side, xr, pars, last = worst
    if ratio >= 0.1:
        return None, ("V -> +oo at both bounds: along eta1 -> bound by decades 1e-2..1e-12 of the width, mpmath, "
                      "12 seeded points (sampled)")
    at = f"x_r={xr:.6g}, " + ", ".join(f"{b}={v:.6g}" for b, v in zip(map(str, _bounds(asymmetric)), pars))
    why = ("V is not increasing (or not finite and real) towards it" if not np.isfinite(ratio)
           else f"V's increase per decade decays (last/first = {ratio:.3g}, V -> {last:.6g}): V stays bounded")
    return f"{key} is not a barrier: V must -> +oo as eta1 -> each bound, but at {side} ({at}) {why}", ""


def check_v(text: str, *, asymmetric: bool, key: str = V_KEY):
    """Every condition a barrier given as V must meet (module docstring), each failure naming ``key``.

    Parameters
    ----------
    text : str
        ``[barrier] V``.
    asymmetric : bool
        Bounds ``k_l < eta1 < k_u`` instead of ``|eta1| < k_c``.
    key : str, optional
        What the messages name (``[barrier] V``, or a registered barrier's name).

    Returns
    -------
    fxtsym.blf.BarrierCheck
        ``integrand`` holds the parsed ``V``; one problem per failed condition, a note per passed one.
    """
    from fxtsym.blf._common import BarrierCheck, BarrierError

    try:
        V = parse_v(text, asymmetric=asymmetric, key=key)
    except BarrierError as exc:
        return BarrierCheck(text, asymmetric, None, tuple(exc.problems), ())
    try:
        return _check_v(text, V, asymmetric, key)
    except Exception as exc:  # noqa: BLE001 -- a user's text NumPy/SymPy cannot evaluate: refuse it, never crash
        return BarrierCheck(text, asymmetric, V, (f"{key} could not be checked ({type(exc).__name__}: "
                                                  f"{str(exc)[:160]}); use the functions of the formula parser",), ())


def _check_v(text: str, V: sp.Expr, asymmetric: bool, key: str):
    from fxtsym.blf._common import BarrierCheck, _positive

    problems, notes = [], []
    for step in (_vanishes, _c2):
        problem, note = step(V, asymmetric, key)
        if problem:  # the later conditions are meaningless for a V that is not 0 at 0 or not C^2
            return BarrierCheck(text, asymmetric, V, (problem,), tuple(notes))
        notes.append(note)
    for step in (_gain_zero, _v_positive):
        problem, note = step(V, asymmetric, key)
        problems.append(problem) if problem else notes.append(note)
    g = sp.diff(V, Z1) / Z1
    problem, note = _positive(g.subs(Z1, DELTA), asymmetric, key, "g = (dV/dz1)/z1")
    problems.append(problem) if problem else notes.append(note)
    problem, note = _unbounded(V, asymmetric, key)
    problems.append(problem) if problem else notes.append(note)
    return BarrierCheck(text, asymmetric, V, tuple(problems), tuple(notes))


def _poles(gain: sp.Expr):
    """The partial-fraction form of a rational ``g`` in ``z1`` with exact slopes (``(const, ((A, c, s, p), ...))``),
    or ``None``."""
    from fxtsym.blf._casadi import _pole_form

    form = _pole_form(gain)
    if form is None:
        return None
    const, poles = form
    # _pole_form keeps float slopes (CasADi's); SymPy's coefficients take them exact
    return const, tuple((A, c, sp.nsimplify(sl), pw) for A, c, sl, pw in poles)


def _cancelled(expr: sp.Expr) -> sp.Expr:
    """``expr`` with ``z1`` cancelled where it is rational in ``z1`` (then no 0/0 at ``z1 = 0``)."""
    try:
        if expr.is_rational_function(Z1):
            return sp.factor(sp.cancel(sp.together(expr)))
    except (sp.PolynomialError, NotImplementedError, TypeError, ValueError):
        pass
    return expr


def _regular_at_zero(expr: sp.Expr) -> bool:
    try:
        v = expr.subs(Z1, 0)
    except (ZeroDivisionError, TypeError, ValueError):
        return False
    return not v.has(sp.nan, sp.zoo, sp.oo, -sp.oo)


@lru_cache(maxsize=32)
def derive_v(V: sp.Expr, *, asymmetric: bool, order: int = 16, limits=True):
    """The derivation the laws use, from ``V`` itself (module docstring): partials, g, rho, omega, Taylor.

    Parameters
    ----------
    V : sympy.Expr
        ``V(z1, x_r, bounds)`` (from :func:`parse_v`; checked by :func:`check_v`).
    asymmetric : bool
        Bounds ``k_l, k_u`` (an :class:`~fxtsym.blf.AsymmetricDerivation`) or ``k_c``.
    order : int
        Taylor terms of ``g`` for the core's near-zero branch (>= 2).
    limits : bool
        ``True``: the ``z1 -> 0`` limits by L'Hopital on the closed forms; ``False``: from the
        Taylor coefficients (``g_0`` and 0).

    Returns
    -------
    fxtsym.blf.BLFDerivation or fxtsym.blf.AsymmetricDerivation
        With ``source = "V"``; ``integrand`` is ``dV/dz1`` at ``z1 = delta`` (``V = int_0^{z1}`` of it,
        since ``V(0) = 0``), ``gain_regular`` whether ``g`` is free of the 0/0 at ``z1 = 0``.

    Raises
    ------
    ValueError
        If ``order < 2``.
    """
    if not order >= 2:
        raise ValueError(f"order must be >= 2, got {order}")
    bounds = _bounds(asymmetric)
    V_z = sp.diff(V, Z1)
    gain = _cancelled(V_z / Z1)
    regular = _regular_at_zero(gain)
    dV = {s: sp.diff(V, s) for s in (X_R, *bounds)}
    rho = _cancelled(gain - dV[X_R] / Z1)
    if asymmetric:
        omegas = (_cancelled(dV[K_L] / Z1), _cancelled(dV[K_U] / Z1))
    else:
        omegas = (_cancelled(dV[K_C] / Z1 + Z1 * gain / K_C),)
    # V = sum_j g_j z1^(j+2)/(j+2) (the core's convention; V's z1^0, z1^1 terms vanish, checked), so
    # g_j = V^(j+2)(0)/(j+1)!: successive derivatives (sympy.series is far slower on logarithms)
    form = _poles(gain) if regular else None
    if form is not None:
        # g = A_0 + sum_i A_i (c_i + s_i z1)^(-p_i) (partial fractions in z1): each coefficient a short sum of
        # products, well conditioned up to the bounds (the expanded numerators of the integrand core's
        # recurrence cancel catastrophically in float64 near a bound for V-derived gains)
        const, poles = form
        taylor = tuple((const if j == 0 else 0) + sum(A * (-sl) ** j * sp.binomial(pw + j - 1, j) * c ** (-pw - j)
                                                      for A, c, sl, pw in poles) for j in range(order))
        dtaylor = tuple(tuple(sp.diff(t, s) for t in taylor) for s in (X_R, *bounds))
    elif regular and gain.is_rational_function(Z1):  # the integrand core's exact recurrence
        taylor, *dtaylor = _taylor(gain.subs(Z1, DELTA), order, (X_R, *bounds))
    else:
        taylor, D = [], sp.diff(V_z, Z1)
        for j in range(order):
            c = D.subs(Z1, 0) / sp.factorial(j + 1)
            taylor.append(sp.factor(sp.cancel(c)) if c.is_rational_function() else c)
            D = sp.diff(D, Z1)
        taylor = tuple(taylor)
        dtaylor = tuple(tuple(sp.diff(c, s) for c in taylor) for s in (X_R, *bounds))
    g0 = taylor[0]
    if limits:
        V_zz0 = sp.diff(V, Z1, 2).subs(Z1, 0)
        lims = (sp.simplify(V_zz0 - sp.diff(dV[X_R], Z1).subs(Z1, 0)),
                *(sp.simplify(sp.diff(dV[b], Z1).subs(Z1, 0)) for b in bounds))
    else:
        lims = (g0, *(sp.Integer(0) for _ in bounds))
    # the integrand form of the same V (V = int_0^{z1} of it, since V(0) = 0): delta g with g cancelled
    # where SymPy cancels it (no 0/0 in float64), else dV/dz1 itself
    integrand = (Z1 * gain if regular else V_z).subs(Z1, DELTA)
    if asymmetric:
        return AsymmetricDerivation(integrand, V, V_z, dV[X_R], dV[K_L], dV[K_U], gain, rho, *omegas, *lims,
                                    taylor, *dtaylor, gain_regular=regular, source="V")
    return BLFDerivation(integrand, V, V_z, dV[X_R], dV[K_C], gain, rho, omegas[0], *lims, taylor, *dtaylor,
                         gain_regular=regular, source="V")
