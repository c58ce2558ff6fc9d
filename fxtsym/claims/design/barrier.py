"""Design claims on the scenario's barrier: the derivation the laws use, checked independently.

The subject is the derivation of the scenario's barrier -- an integrand ``f = delta g(delta + x_r)``
(the paper's (s3_2), a user ``[barrier] integrand``, or the asymmetric core's), or V itself (``[barrier]
V`` or a registered ``name``; its integrand is ``dV/dz1``) -- exactly as the laws get it
(:func:`fxtsym.claims.design._common.barrier_of`). Independent references: Gauss-Legendre quadrature of
the integrand (and, by the Leibniz rule with fixed limits, of its SymPy partials), mpmath at 50 digits
near ``z1 = 0`` and at the bounds, CasADi AD of V (the derivative identities of g, rho, omega).

Two claims check the inequalities ``fxtsym tmax`` and ``fxtsym design`` take from the barrier
(:mod:`fxtsym.bounds._barrier`): ``V1 <= c_up z1^2 g`` (Lemma 2 type) and ``V1 >= c_low z1^2``, with the
constants computed for the scenario's barrier: the sampled check, and arb branch and bound on the
TVIBLF domain's bounded part (symmetric bounds; a short budget: ``fxtsym verify`` reports its status).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.claims.design._common import (
    MAX_MP,
    MAX_QUAD,
    Subject,
    barrier_of,
    barrier_samples,
    bound_names,
    design_claim,
    float_safe_near_zero,
    is_asymmetric,
    mp_values,
    param_symbols,
    quadrature,
    resolve,
    scenario_of,
)
from fxtsym.verify import Context, Result, compare, evaluate, result_from_compare

__all__ = ["BARRIER", "CONSTANTS", "check_posdef", "check_quadrature", "check_partials", "check_limits",
           "check_unbounded", "check_identities", "check_lemma2_upper", "check_quadratic_lower", "constants_of"]

#: the scenario's barrier derivation, as the laws use it
BARRIER = Subject("the scenario's barrier derivation", barrier_of)
#: relative tolerance of closed form against quadrature (float64 rounding near a bound is ~1e-10)
RTOL_QUAD = 1e-8
#: relative tolerance of the z1 -> 0 limits and of the laws' Taylor branch against mpmath
RTOL_LIMIT = 1e-9
_SECTION = "design: barrier"
_V = r"V_1=\int_0^{z_1} f(\delta;x_r,k)\,d\delta"


def _width(s: dict) -> np.ndarray:
    return s["k_u"] - s["k_l"] if "k_u" in s else 2 * s["k_c"]


def _samples(d, ctx: Context, **kw) -> dict:
    if not float_safe_near_zero(d):  # V_z1/z1 uncancelled (a barrier given as V): float64 references away from 0
        kw["z0"] = (1e-3, 1e-2)
    return barrier_samples(ctx, is_asymmetric(d), min(ctx.samples, MAX_QUAD), **kw)


def _closed(expr, d, s: dict, near_zero: np.ndarray) -> np.ndarray:
    """A closed form on samples: float64, and mpmath (40 digits) where ``near_zero`` (cancelling logs)."""
    return evaluate(expr, param_symbols(d), s, precise=near_zero)


def _near_zero(s: dict) -> tuple:
    """Mask of ``|z1| < 1e-3`` width (mpmath there) and the mask of samples kept (at most MAX_MP mpmath points)."""
    near = np.abs(s["z1"]) < 1e-3 * _width(s)
    idx = np.flatnonzero(near)
    keep = np.ones_like(near)
    keep[idx[MAX_MP:]] = False
    return near & keep, keep


def _subset(s: dict, keep: np.ndarray) -> dict:
    return {k: v[keep] for k, v in s.items()}


def _refine(expr, d, s: dict, a: np.ndarray, suspect: np.ndarray) -> tuple:
    """Re-evaluate ``expr`` with mpmath (50 digits) where float64 looks wrong (at most MAX_MP points).

    The closed forms cancel in float64 in corners of the domain (e.g. ``dV/dk_c`` where ``z1`` and
    ``x_r`` are both small against ``k_c``); what is checked is the formula, so a suspect float64
    value is recomputed accurately before it is judged. Points beyond the cap keep their float value.
    """
    import mpmath

    idx = np.flatnonzero(suspect)[:MAX_MP]
    if idx.size:
        syms = param_symbols(d)
        with mpmath.workdps(50):
            pts = [tuple(mpmath.mpf(float(s[str(p)][i])) for p in syms) for i in idx]
        a = a.copy()
        a[idx] = mp_values(expr, syms, pts)
    return a, int(idx.size)


def _refined_compare(expr, d, s: dict, near: np.ndarray, ref: np.ndarray, scale=None) -> tuple:
    """:func:`compare` of the closed form with ``ref``, float64 suspects re-evaluated by :func:`_refine`."""
    a = _closed(expr, d, s, near)
    with np.errstate(all="ignore"):
        den = np.abs(ref) if scale is None else np.maximum(np.abs(ref), np.abs(scale))
        err = np.abs(a - ref) / den
    # refined well below the tolerance, so that the reported error is the formula's, not float64's
    a, redone = _refine(expr, d, s, a, ~(err <= 1e-2 * RTOL_QUAD) & ~near)
    return compare(a, ref, s, scale=scale), redone


@design_claim("design.barrier.posdef", section=_SECTION, printed=BARRIER,
              summary="V1 > 0 for z1 != 0 and V1(0) = 0 on the domain",
              latex=(_V, r"V_1>0\ \text{for}\ z_1\neq 0,\ V_1(0)=0"))
def check_posdef(subject, ctx: Context) -> Result:
    """The closed-form ``V`` is positive definite on the barrier's domain (sampled, mpmath near 0).

    Parameters
    ----------
    subject : Subject or derivation
        The scenario's barrier derivation, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    d = resolve(subject, ctx)
    s = _samples(d, ctx, gap=(1e-9, 1e-1))
    near, keep = _near_zero(s)
    s, near = _subset(s, keep), near[keep]
    V = _closed(d.V, d, s, near)
    V, redone = _refine(d.V, d, s, V, ~(V > 0) & ~near)
    V0 = evaluate(d.V, param_symbols(d), {**s, "z1": np.zeros_like(s["z1"])})
    bad = ~(np.isfinite(V) & (V > 0) & (s["z1"] != 0))
    bad0 = ~(np.isfinite(V0) & (np.abs(V0) <= 1e-14 * _width(s) ** 2))
    method = (f"closed form on {V.size} samples ({int(near.sum())} near z1 = 0 and {redone} where float64 "
              "gave V <= 0 with mpmath), and at z1 = 0")
    if bad.any() or bad0.any():
        i = int(np.argmax(bad)) if bad.any() else int(np.argmax(bad0))
        cx = {k: float(v[i]) for k, v in s.items()}
        cx.update(V=float(V[i]), V_at_0=float(V0[i]))
        what = "V <= 0 (or not finite) at z1 != 0" if bad.any() else "V(0) != 0"
        return Result("fail", method, counterexample=cx, note=f"{what} on {int(bad.sum() + bad0.sum())} samples")
    return Result("pass", method, 0.0, 0.0, note=f"min V = {V.min():.3g} (at the smallest |z1|)")


@design_claim("design.barrier.quadrature", section=_SECTION, printed=BARRIER,
              summary="closed-form V1 equals Gauss-Legendre quadrature of the integrand",
              latex=_V)
def check_quadrature(subject, ctx: Context) -> Result:
    """The closed-form ``V`` equals graded Gauss-Legendre quadrature of the integrand.

    Parameters
    ----------
    subject : Subject or derivation
        The scenario's barrier derivation, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    d = resolve(subject, ctx)
    s = _samples(d, ctx)
    near, keep = _near_zero(s)
    s, near = _subset(s, keep), near[keep]
    b = quadrature(d.integrand, d, s)
    c, redone = _refined_compare(d.V, d, s, near, b)
    return result_from_compare(c, f"graded Gauss-Legendre quadrature; {b.size} samples, eta1 down to 1e-6 "
                                  f"of the width from a bound (mpmath on {int(near.sum())} near z1 = 0 and "
                                  f"{redone} where float64 disagreed)", rtol=RTOL_QUAD)


@design_claim("design.barrier.partials", section=_SECTION, printed=BARRIER,
              summary="dV1/dx_r, dV1/dk (dk_l, dk_u) equal the Leibniz-rule quadrature",
              latex=(r"\frac{\partial V_1}{\partial p}=\int_0^{z_1}\frac{\partial f}{\partial p}\,d\delta,"
                     r"\quad p\in\{x_r,k_c\}\ \text{or}\ \{x_r,k_l,k_u\}"))
def check_partials(subject, ctx: Context) -> Result:
    """Each closed-form partial ``dV/dp`` equals the quadrature of ``df/dp`` (Leibniz, fixed limits).

    ``df/dp`` by SymPy; the relative error is taken against the quadrature of ``|df/dp|`` (the
    scale of the cancelling contributions).

    Parameters
    ----------
    subject : Subject or derivation
        The scenario's barrier derivation, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    d = resolve(subject, ctx)
    s = _samples(d, ctx)
    near, keep = _near_zero(s)
    s, near = _subset(s, keep), near[keep]
    parts = {"x_r": d.dV_dxr}
    parts.update({b: getattr(d, f"dV_d{b.replace('_', '')}") for b in bound_names(d)})
    symbols = dict(zip(("x_r", *bound_names(d)), param_symbols(d)[1:]))
    worst, notes, redone = None, [], 0
    for name, expr in parts.items():
        df = sp.factor(sp.diff(d.integrand, symbols[name]))  # factored: no cancellation in float64
        b = quadrature(df, d, s)
        # the scale of the cancelling contributions; a barrier given as V whose integrand dV/dz1 SymPy cannot
        # cancel keeps a difference of O(1) terms: its float64 rounding is relative to their magnitudes
        mags = df if float_safe_near_zero(d) else sp.Add(*[sp.Abs(t) for t in sp.Add.make_args(sp.expand(df))])
        scale = quadrature(sp.Abs(mags), d, s)
        c, r = _refined_compare(expr, d, s, near, b, scale)
        redone += r
        c.worst["partial"] = f"dV/d{name}"
        notes.append(f"dV/d{name}: {c.max_rel:.2g}")
        if worst is None or not c.finite or c.max_rel > worst.max_rel:
            worst = c
    return result_from_compare(worst, f"quadrature of the SymPy partials of f; {s['z1'].size} samples "
                                      f"(mpmath on {int(near.sum())} near z1 = 0 and {redone} where float64 "
                                      "disagreed)",
                               rtol=RTOL_QUAD, note="max rel err " + ", ".join(notes))


def _law_core(d, tau: float):
    """The laws' CasADi evaluation of the core (Taylor branch near 0) as a function of ``z1, x_r, bounds``."""
    import casadi as ca

    z1, xr = ca.SX.sym("z1"), ca.SX.sym("x_r")
    if is_asymmetric(d):
        kl, ku = ca.SX.sym("k_l"), ca.SX.sym("k_u")
        out = blf.tviblf_asym_sx(z1, xr, kl, ku, d, tau=tau)
        names = ("rho", "omega_l", "omega_u")
        return ca.Function("core", [z1, xr, kl, ku], [out[n] for n in names]), names
    k = ca.SX.sym("k_c")
    out = blf.tviblf_sx(z1, xr, k, d, tau=tau)
    return ca.Function("core", [z1, xr, k], [out["rho"], out["omega"]]), ("rho", "omega")


@design_claim("design.barrier.limits", section=_SECTION, printed=BARRIER,
              summary="z1 -> 0 limits of rho, omega finite and equal to the closed forms near 0; "
                      "so does the laws' Taylor branch",
              latex=(r"\lim_{z_1\to0}\rho,\ \lim_{z_1\to0}\omega\ (\omega_l,\omega_u)",
                     (r"\rho=g-\frac{1}{z_1}\frac{\partial V_1}{\partial x_r},\ "
                      r"\omega=\frac{1}{z_1}\frac{\partial V_1}{\partial k_c}+\frac{z_1 g}{k_c}")))
def check_limits(subject, ctx: Context) -> Result:
    """The derivation's ``z1 -> 0`` limits, and the laws' CasADi core near 0, against mpmath closed forms.

    (a) ``rho_limit``, ``omega_limit`` (or ``omega_l_limit``, ``omega_u_limit``) are finite and
    equal the closed forms at ``z1 = +-1e-12`` width (mpmath, 50 digits); (b) the core the laws
    evaluate (:func:`fxtsym.blf.tviblf_sx` / :func:`fxtsym.blf.tviblf_asym_sx` with the scenario's
    ``blf_tau``) equals its limit at ``z1 = 0`` exactly and the mpmath closed forms at ``|z1|``
    log-uniform inside its Taylor branch. Errors are relative to ``g(x_r)``.

    Parameters
    ----------
    subject : Subject or derivation
        The scenario's barrier derivation, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    import mpmath

    d = resolve(subject, ctx)
    tau = float(scenario_of(ctx).controller.blf_tau)
    asym = is_asymmetric(d)
    bnames = bound_names(d)
    closed = {"rho": d.rho, **({"omega_l": d.omega_l, "omega_u": d.omega_u} if asym else {"omega": d.omega})}
    limits = {"rho": d.rho_limit,
              **({"omega_l": d.omega_l_limit, "omega_u": d.omega_u_limit} if asym else {"omega": d.omega_limit})}
    syms = param_symbols(d)
    n = min(ctx.samples, 100)
    s = barrier_samples(ctx, asym, n)
    w = _width(s)
    lo = s["k_l"] if asym else -s["k_c"]
    hi = s["k_u"] if asym else s["k_c"]
    dist = np.minimum(hi - s["x_r"], s["x_r"] - lo)
    zt = 10.0 ** ctx.rng.uniform(-8, np.log10(0.9), n) * tau * dist * np.sign(ctx.rng.uniform(-1, 1, n))
    core, names = _law_core(d, tau)
    pars = [s["x_r"]] + [s[b] for b in bnames]
    at0 = np.asarray(core.map(n)(np.zeros(n), *pars)).reshape(len(names), n)
    att = np.asarray(core.map(n)(zt, *pars)).reshape(len(names), n)
    # g(x_r) = g_0 (the closed form of g may be 0/0 at z1 = 0 for a barrier given as V)
    g0 = evaluate(d.gain if float_safe_near_zero(d) else d.taylor_gain[0], syms, {**s, "z1": np.zeros(n)})
    rows = []  # (rel error, quantity, where, value, reference, index)
    with mpmath.workdps(50):
        pts = {h: [(mpmath.mpf(float(sg * 1e-12 * wi)), *(mpmath.mpf(float(p[i])) for p in pars))
                   for i, wi in enumerate(w)] for h, sg in (("+h", 1), ("-h", -1))}
        ptt = [(mpmath.mpf(float(zt[i])), *(mpmath.mpf(float(p[i])) for p in pars)) for i in range(n)]
    for j, q in enumerate(names):
        lim = evaluate(limits[q], syms, {**s, "z1": np.zeros(n)})
        refs = {h: mp_values(closed[q], syms, pts[h]) for h in pts}
        reft = mp_values(closed[q], syms, ptt)
        cands = [(lim, refs["+h"], "limit vs closed form at z1 = +1e-12 w"),
                 (lim, refs["-h"], "limit vs closed form at z1 = -1e-12 w"),
                 (at0[j], lim, "laws' core at z1 = 0 vs limit"),
                 (att[j], reft, "laws' core in its Taylor branch vs closed form")]
        for a, b, where in cands:
            with np.errstate(all="ignore"):
                err = np.abs(a - b) / np.abs(g0)
            err = np.where(np.isfinite(err), err, np.inf)
            i = int(np.argmax(err))
            rows.append((float(err[i]), q, where, float(a[i]), float(b[i]), i))
    rel, q, where, a, b, i = max(rows, key=lambda r: r[0])
    method = (f"mpmath (50 digits) closed forms; {n} points (x_r, bounds), the laws' core with "
              f"blf_tau = {tau:g}, order {d.order}")
    if rel <= RTOL_LIMIT:
        return Result("pass", method, None, rel, note="relative to g(x_r)")
    cx = {k: float(v[i]) for k, v in s.items() if k != "z1"}
    cx.update(quantity=q, check=where, value=a, reference=b)
    if "Taylor" in where:
        cx["z1"] = float(zt[i])
    return Result("fail", method, abs(a - b), rel, cx, note=f"{q}: {where}")


@design_claim("design.barrier.unbounded", section=_SECTION, printed=BARRIER,
              summary="V1 -> +oo as eta1 -> each bound",
              latex=(_V, r"V_1\to+\infty\ \text{as}\ \eta_1\to k_u\ (k_c),\ \eta_1\to k_l\ (-k_c)"))
def check_unbounded(subject, ctx: Context) -> Result:
    """``V -> +oo`` at each bound: along ``eta1 = bound -+ 10^-j`` width, ``j = 2..12`` (mpmath).

    Criterion (numeric, so stated): ``V`` strictly increasing along the sequence and its increase
    per decade not decaying (the last decade's at least 0.1 of the first's). A logarithmic barrier
    (the paper's) has constant increments, a power-law one growing increments; a bounded ``V``
    approaching its limit like a power of the distance has increments decaying geometrically.

    Parameters
    ----------
    subject : Subject or derivation
        The scenario's barrier derivation, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    import mpmath

    d = resolve(subject, ctx)
    asym = is_asymmetric(d)
    n = min(ctx.samples, 40)
    s = barrier_samples(ctx, asym, n)
    syms = param_symbols(d)
    decades = np.arange(2, 13)
    worst = None  # (ratio, i, side, V sequence)
    with mpmath.workdps(50):
        for i in range(n):
            xr = mpmath.mpf(float(s["x_r"][i]))
            bounds = ([mpmath.mpf(float(s["k_l"][i])), mpmath.mpf(float(s["k_u"][i]))] if asym
                      else [mpmath.mpf(float(s["k_c"][i]))])
            lo, hi = (bounds[0], bounds[1]) if asym else (-bounds[0], bounds[0])
            for side, end, sign in (("upper", hi, -1), ("lower", lo, 1)):
                pts = [(end + sign * (hi - lo) * mpmath.mpf(10) ** (-int(j)) - xr, xr, *bounds) for j in decades]
                V = mp_values(d.V, syms, pts)
                inc = np.diff(V)
                ok = np.all(np.isfinite(V)) and np.all(inc > 0)
                ratio = float(inc[-1] / inc[0]) if ok else -np.inf
                if worst is None or ratio < worst[0]:
                    worst = (ratio, i, side, V)
    ratio, i, side, V = worst
    method = f"mpmath (50 digits) along eta1 -> bound by decades 1e-2..1e-12 of the width; {n} points, both bounds"
    if ratio >= 0.1:
        return Result("pass", method, note=f"smallest last/first increment per decade {ratio:.3g}")
    cx = {k: float(v[i]) for k, v in s.items() if k not in ("z1", "eta1")}
    cx.update(bound=side, V_at_1e_2=float(V[0]), V_at_1e_12=float(V[-1]))
    why = ("V not increasing towards the bound" if not np.isfinite(ratio)
           else f"V's increase per decade decays (last/first = {ratio:.3g}): V stays bounded")
    return Result("fail", method, counterexample=cx, note=why)


@design_claim("design.barrier.identities", section=_SECTION, printed=BARRIER,
              summary="g, rho, omega and the partials the laws use equal their definitions from V "
                      "(CasADi AD of V; symbolic where SymPy closes it)",
              latex=(r"g=\frac{1}{z_1}\frac{\partial V_1}{\partial z_1},\ "
                     r"\rho=g-\frac{1}{z_1}\frac{\partial V_1}{\partial x_r},\ "
                     r"\omega=\frac{1}{z_1}\frac{\partial V_1}{\partial k_c}+\frac{z_1 g}{k_c}"))
def check_identities(subject, ctx: Context) -> Result:
    """The derivation's ``dV/dz1, dV/dx_r, dV/dk``, ``g``, ``rho``, ``omega`` against CasADi AD of its ``V``.

    The identities that make the stabilising function (s3_9) turn (s3_8) into (s3_10) for any barrier:
    ``V_z1 = z1 g``, ``V_xr = z1 (g - rho)``, ``V_kc = z1 (omega - z1 g/k_c)`` (asymmetric: ``V_kl = z1
    omega_l``, ``V_ku = z1 omega_u``). Symbolically where ``sympy.cancel`` closes the difference (rational
    forms); otherwise on samples with ``|z1| >= 1e-3`` of the width (the ``z1 -> 0`` branch is
    ``design.barrier.limits``), the derivation's closed forms in float64 (mpmath where float64 disagrees)
    against the gradient of ``V`` by CasADi AD. Errors are relative to the sum of the magnitudes.

    Parameters
    ----------
    subject : Subject or derivation
        The scenario's barrier derivation, or a planted one.
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    import casadi as ca

    d = resolve(subject, ctx)
    asym = is_asymmetric(d)
    syms = param_symbols(d)
    z = syms[0]
    bn = bound_names(d)
    parts = {"x_r": d.dV_dxr, **{b: getattr(d, f"dV_d{b.replace('_', '')}") for b in bn}}
    # each identity as (name, derivation's side, the definition's partial of V, its multiplier)
    ids = [("dV/dz1 = z1 g", z * d.gain, 0), ("dV/dz1 (stored)", d.dV_dz1, 0),
           ("dV/dx_r = z1 (g - rho)", z * (d.gain - d.rho), 1), ("dV/dx_r (stored)", parts["x_r"], 1)]
    if asym:
        ids += [("dV/dk_l = z1 omega_l", z * d.omega_l, 2), ("dV/dk_u = z1 omega_u", z * d.omega_u, 3),
                ("dV/dk_l (stored)", parts["k_l"], 2), ("dV/dk_u (stored)", parts["k_u"], 3)]
    else:
        ids += [("dV/dk_c = z1 (omega - z1 g/k_c)", z * (d.omega - z * d.gain / syms[2]), 2),
                ("dV/dk_c (stored)", parts["k_c"], 2)]
    symbolic = []
    for name, expr, j in ids:
        diff = expr - sp.diff(d.V, syms[j])
        try:
            if diff.is_rational_function(*syms) and sp.cancel(sp.together(diff)) == 0:
                symbolic.append(name)
        except (sp.PolynomialError, NotImplementedError, TypeError, ValueError):
            pass
    s = _samples(d, ctx)
    w = _width(s)
    keep = np.abs(s["z1"]) >= 1e-3 * w
    s = {k: v[keep] for k, v in s.items()}
    X = [ca.SX.sym(str(x)) for x in syms]
    sub = dict(zip(syms, X))
    terms = [blf.sympy_to_casadi(t, sub) for t in sp.Add.make_args(d.V)]
    Vx = sum(terms[1:], terms[0])
    # float64 rounds AD's gradient relative to the magnitudes of V's additive terms' gradients
    xs = ca.vertcat(*X)
    mag = sum((ca.fabs(ca.gradient(t, xs)) for t in terms[1:]), ca.fabs(ca.gradient(terms[0], xs)))
    grad = ca.Function("grad", X, [ca.gradient(Vx, ca.vertcat(*X)), mag])
    n = s["z1"].size
    G, M = (np.asarray(v).reshape(len(syms), n) for v in grad.map(n)(*[s[str(x)] for x in syms]))
    worst, notes = None, []
    for name, expr, j in ids:  # sampled against AD for every identity (symbolic ones included: AD is independent)
        near = np.zeros(n, dtype=bool)
        a = _closed(expr, d, s, near)
        with np.errstate(all="ignore"):
            err = np.abs(a - G[j]) / np.maximum(np.abs(G[j]), 1e-300)
        a, _ = _refine(expr, d, s, a, ~(err <= 1e-2 * RTOL_QUAD))
        c = compare(a, G[j], s, scale=M[j] + np.abs(a))
        c.worst["identity"] = name
        notes.append(f"{name}: {c.max_rel:.2g}")
        if worst is None or not c.finite or c.max_rel > worst.max_rel:
            worst = c
    method = (f"CasADi AD of V on {n} samples with |z1| >= 1e-3 width (mpmath where float64 disagreed); "
              f"symbolic (sympy.cancel) for {len(symbolic)} of {len(ids)}")
    return result_from_compare(worst, method, rtol=RTOL_QUAD, note="max rel err " + ", ".join(notes),
                               fail_note="the laws' design terms are not the derivatives of V")


def constants_of(scenario):
    """The barrier's constants for ``fxtsym tmax`` (:func:`fxtsym.bounds._barrier.barrier_constants`).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    fxtsym.bounds._barrier.BarrierConstants
    """
    from fxtsym.bounds._barrier import barrier_constants

    return barrier_constants(scenario, certify=0.0)


#: the inequalities fxtsym tmax takes from the scenario's barrier, with their computed constants
CONSTANTS = Subject("the scenario's barrier constants (fxtsym tmax)", constants_of)
#: seconds of arb branch and bound per inequality inside ``fxtsym verify``
CERT_SECONDS = 4.0


def _bound_claim(subject, ctx: Context, which: str) -> Result:
    from fxtsym.bounds import _barrier as B

    bc = resolve(subject, ctx)
    q = bc.upper if which == "upper" else bc.lower
    sc = scenario_of(ctx)
    head = f"{q.statement}; constant computed on {bc.domain}: {q.how}"
    if q.constant is None:
        cx = q.check.get("worst_point") or q.where
        return Result("fail", head, counterexample={k: v for k, v in cx.items() if not isinstance(v, dict)},
                      note=f"broken: {q.reason}; tmax prints no bound resting on it ({q.used_for})")
    cert = None
    if not sc.constraints.asymmetric and CERT_SECONDS > 0:
        d = barrier_of(sc)
        cert = B._certificate(d, False, dict(B.constraint_set(sc)), q.constant, which, CERT_SECONDS)
    note = (f"c = {q.constant:g} (the paper's barrier: {q.paper_constant:g}); sampled check {q.check['status']} on "
            f"{q.check['samples']} independent samples (worst margin {q.check['worst_margin']:.3g})")
    if cert is not None:
        note += (f"; arb branch and bound on {cert.get('domain', 'the TVIBLF box')}: {cert['status']}"
                 + (f", proven fraction {cert['proven_fraction']:.3g}" if cert.get("proven_fraction") is not None
                    else "") + (f" ({cert['note'][:120]})" if cert.get("note") else ""))
    if q.check["status"] != "pass" or (cert is not None and cert["status"] == "refuted"):
        cx = (cert or {}).get("counterexample") or q.check.get("worst_point")
        return Result("fail", head, counterexample=cx, note=note)
    return Result("pass", head, 0.0, 0.0, note=note)


@design_claim("design.barrier.lemma2_upper", section=_SECTION, printed=CONSTANTS,
              summary="V1 <= c_up z1^2 g on the constraint set (Lemma 2 type; lambda_1, lambda_2 of fxtsym tmax)",
              latex=r"V_1\le c_{up}\,z_1^2\,g\quad(\text{Lemma 2: } c_{up}=1)")
def check_lemma2_upper(subject, ctx: Context) -> Result:
    """The Lemma-2-type bound ``V1 <= c_up z1^2 g`` with the constant ``fxtsym tmax`` uses for this barrier.

    Parameters
    ----------
    subject : Subject or BarrierConstants
        The scenario's barrier constants, or a planted one.
    ctx : fxtsym.verify.Context
        Scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    return _bound_claim(subject, ctx, "upper")


@design_claim("design.barrier.quadratic_lower", section=_SECTION, printed=CONSTANTS,
              summary="V1 >= c_low z1^2 on the constraint set (the residual set's |z1| <= sqrt(Omega/c_low))",
              latex=r"V_1\ge c_{low}\,z_1^2\quad(\text{paper: } c_{low}=1/2,\ |z_1|\le\sqrt{2\Omega})")
def check_quadratic_lower(subject, ctx: Context) -> Result:
    """The quadratic lower bound ``V1 >= c_low z1^2`` with the constant ``fxtsym tmax`` uses for this barrier.

    Parameters
    ----------
    subject : Subject or BarrierConstants
        The scenario's barrier constants, or a planted one.
    ctx : fxtsym.verify.Context
        Scenario.

    Returns
    -------
    fxtsym.verify.Result
    """
    return _bound_claim(subject, ctx, "lower")
