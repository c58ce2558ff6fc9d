"""Design claim on the scenario's stabilising function (s3_9): substituted, it gives the (s3_10) form.

For any barrier ``f = delta g`` (the paper's, a user's, or the asymmetric core's), with
``eta2 = z2 + alpha``, the stabilising function of :func:`fxtsym.laws.stabilising.design_function` must turn
the time derivative of ``V1`` into

    dV1/dt = z1 g z2 - kappa1 z1^2 g - theta1 (z1^2 g)^p - theta2 z1^2 g^q (z1^2 + eps^2)^(q-1),

``g = f(delta)/delta`` at ``delta = z1`` -- (s3_10), with the ``[controller] eps`` regularisation of
``sig(z1)^(2q-1)`` that the law runs (exactly (s3_10) for ``eps = 0``). The reference ``dV1/dt``
is CasADi forward AD of ``V1`` *by quadrature of the integrand* (graded Gauss-Legendre), along
``(deta1, dx_r, dk...) = (eta2, dx_r, dk...)``: independent of the core's closed forms and of its
Taylor branch, which the law uses. For a barrier given as V itself (``[barrier] V``) the reference is
V's own SymPy partials (mpmath near ``z1 = 0`` and the bounds).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.claims.design._common import (
    Subject,
    barrier_of,
    barrier_samples,
    bound_names,
    design_claim,
    graded_nodes,
    is_asymmetric,
    resolve,
    scenario_of,
)
from fxtsym.verify import Context, Result, compare, result_from_compare

__all__ = ["DESIGN_FUNCTION", "design_of", "check_s3_10_form"]

#: relative tolerance against the sum of the magnitudes of the terms of dV1/dt
RTOL = 1e-8
#: points per axis at most
MAX_POINTS = 2000


def design_of(scenario) -> ca.Function:
    """The stabilising function of the scenario's FxTTVIBLF law, with the arguments the controller uses.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Gains, readings, ``[controller]`` and barrier.

    Returns
    -------
    casadi.Function
        :func:`fxtsym.laws.controllers.stabilising_function` ``-> alpha, dalpha, gain, V1``.
    """
    from fxtsym.laws.controllers import stabilising_function

    return stabilising_function(scenario, fixed_time=True)


#: the scenario's stabilising function (FxTTVIBLF, fixed-time terms included)
DESIGN_FUNCTION = Subject("the scenario's stabilising function", design_of)


def _quadrature_rate(d):
    """``(eta1, x_r, bounds, eta2, dx_r, dbounds) -> dV1/dt, sum |terms|`` with V1 by quadrature, AD."""
    s, w = graded_nodes(12, 16)
    eta1, xr, eta2, dxr = (ca.SX.sym(n) for n in ("eta1", "x_r", "eta2", "dx_r"))
    bnames = bound_names(d)
    ks = [ca.SX.sym(b) for b in bnames]
    dks = [ca.SX.sym("d" + b) for b in bnames]
    z1 = eta1 - xr
    subs = {blf.DELTA: z1 * ca.DM(s), blf.X_R: xr}
    subs.update({getattr(blf, b.upper()): k for b, k in zip(bnames, ks)})
    V = z1 * ca.dot(ca.DM(w), blf.sympy_to_casadi(d.integrand, subs))
    x = ca.vertcat(eta1, xr, *ks)
    rates = ca.vertcat(eta2, dxr, *dks)
    terms = ca.jacobian(V, x).T * rates
    return ca.Function("dV1dt", [eta1, xr, *ks, eta2, dxr, *dks], [ca.sum1(terms), ca.sum1(ca.fabs(terms))])


def _v_rate(d, smp: dict, eta2, rates: dict) -> tuple:
    """``dV1/dt = V_z1 (eta2 - dx_r) + V_xr dx_r + sum_b V_kb dk_b`` from SymPy's partials of a V given itself.

    Independent of the derivation's stored partials, g, rho, omega and the core's Taylor branch; evaluated
    with mpmath (40 digits), since V's raw partials cancel in float64. Returns ``(dV1/dt, sum of |terms|)``.
    """
    from fxtsym.verify import evaluate

    syms = (blf.Z1, blf.X_R, *(getattr(blf, b.upper()) for b in bound_names(d)))
    pts = {"z1": smp["z1"], "x_r": smp["x_r"], **{b: smp[b] for b in bound_names(d)}}
    # V's raw partials cancel in float64 (near z1 = 0, near a bound, and between V's terms): all in mpmath
    precise = np.ones(smp["z1"].size, dtype=bool)
    mult = [eta2 - rates["dx_r"], rates["dx_r"], *[rates["d" + b] for b in bound_names(d)]]
    terms = [evaluate(sp.diff(d.V, s_), syms, pts, precise=precise) * k for s_, k in zip(syms, mult)]
    return sum(terms), sum(np.abs(t) for t in terms)


@design_claim("design.alpha.s3_10", section="design: stabilising function", printed=DESIGN_FUNCTION,
              summary="alpha substituted in dV1/dt gives (s3_10) for the scenario's barrier",
              latex=(r"\dot V_1=z_1 g z_2-\kappa_1 z_1^2 g-\theta_1 (z_1^2 g)^{p}-\theta_2 (z_1^2 g)^{q},"
                     r"\quad g=\frac{f(\delta)}{\delta}\Big|_{\delta=z_1}"))
def check_s3_10_form(subject, ctx: Context) -> Result:
    """``dV1/dt`` (AD of the quadrature ``V1``) at ``eta2 = z2 + alpha`` equals the (s3_10) form.

    Parameters
    ----------
    subject : Subject or casadi.Function
        The scenario's stabilising function, or a planted one (same inputs and outputs).
    ctx : fxtsym.verify.Context
        Samples, seeded generator and scenario (gains, readings, barrier).

    Returns
    -------
    fxtsym.verify.Result
    """
    from fxtsym.laws.controllers import effective_theta

    scenario = scenario_of(ctx)
    fn = resolve(subject, ctx)
    d = barrier_of(scenario)
    asym, m = is_asymmetric(d), scenario.m
    n = min(ctx.samples, MAX_POINTS)
    smp = barrier_samples(ctx, asym, n * m, gap=(1e-3, 1e-1), z0=(1e-8, 1e-3), special=n * m // 4)
    rng = ctx.rng
    w = smp["k_u"] - smp["k_l"] if asym else 2 * smp["k_c"]
    rates = {"dx_r": rng.uniform(-1, 1, n * m), "ddx_r": rng.uniform(-5, 5, n * m),
             "z2": rng.uniform(-1, 1, n * m) * w}
    for b in bound_names(d):
        rates["d" + b] = rng.uniform(-0.5, 0.5, n * m)
        rates["dd" + b] = rng.uniform(-2, 2, n * m)
    def grid(v):  # axis i is row i
        return np.asarray(v, float).reshape(m, n)

    kw = {"eta1": grid(smp["eta1"]), "eta2": np.zeros((m, n)), "x_r": grid(smp["x_r"]),
          "dx_r": grid(rates["dx_r"]), "ddx_r": grid(rates["ddx_r"])}
    for b in bound_names(d):
        kw.update({b: grid(smp[b]), "d" + b: grid(rates["d" + b]), "dd" + b: grid(rates["dd" + b])})
    out = fn.map(n)(**kw)
    alpha = np.asarray(out["alpha"]).ravel()
    eta2 = rates["z2"] + alpha
    if getattr(d, "source", "integrand") == "V":  # issue 18: V given itself -- its own partials are the reference
        lhs, scale = _v_rate(d, smp, eta2, rates)
    else:
        rate_fn = _quadrature_rate(d).map(n * m)
        args = [smp["eta1"], smp["x_r"], *[smp[b] for b in bound_names(d)], eta2, rates["dx_r"],
                *[rates["d" + b] for b in bound_names(d)]]
        lhs, scale = (np.asarray(v).ravel() for v in rate_fn(*args))
    g_of = sp.lambdify((blf.DELTA, *([blf.X_R, blf.K_L, blf.K_U] if asym else [blf.X_R, blf.K_C])),
                       sp.cancel(d.integrand / blf.DELTA), "numpy")
    z1 = smp["z1"]
    g = np.broadcast_to(g_of(z1, smp["x_r"], *[smp[b] for b in bound_names(d)]), z1.shape)
    if getattr(d, "source", "integrand") == "V":  # V_z1/z1 of a V given itself cancels in float64: mpmath
        from fxtsym.verify import evaluate

        syms = (blf.Z1, blf.X_R, *(getattr(blf, b.upper()) for b in bound_names(d)))
        g = evaluate(sp.diff(d.V, blf.Z1) / blf.Z1, syms, {"z1": z1, "x_r": smp["x_r"],
                                                          **{b: smp[b] for b in bound_names(d)}},
                     precise=np.ones(z1.size, dtype=bool))
    gains = scenario.gains
    th1, th2 = (np.repeat(np.asarray(t, float), n) for t in effective_theta(scenario))
    kap = np.repeat(np.asarray(gains.kappa1, float), n)
    p, q, eps = float(gains.p_c), float(gains.q_c), float(scenario.controller.eps)
    parts = [z1 * g * rates["z2"], -kap * z1**2 * g, -th1 * (z1**2 * g) ** p,
             -th2 * z1**2 * g**q * (z1**2 + eps**2) ** (q - 1)]
    rhs = sum(parts)
    scale = scale + sum(np.abs(t) for t in parts)
    samples = {"axis": np.repeat(np.arange(m), n).astype(float), **{k: v for k, v in smp.items()}, **rates,
               "alpha": alpha}
    c = compare(lhs, rhs, samples, scale=scale)
    rd = scenario.readings
    how = ("SymPy partials of the given V in mpmath" if getattr(d, "source", "integrand") == "V"
           else "CasADi AD of V1 by graded Gauss-Legendre quadrature")
    method = (f"{how}; {n} points x {m} axes "
              f"(alpha_exponent={rd.alpha_exponent!r}, omega={rd.omega!r}, eps={eps:g})")
    fail = ("the law does not give (s3_10)"
            + (": reading alpha_exponent='printed' (the paper's printed D^(p+1)) divides the fixed-time "
               "terms by D^2" if rd.alpha_exponent == "printed" else "")
            + ("; reading omega='printed' ((s3_7) as printed)" if rd.omega == "printed" else ""))
    return result_from_compare(c, method, rtol=RTOL, note="relative to the sum of |terms| of dV1/dt",
                               fail_note=fail)
