"""Claims on the time-varying constraints (kc) of Section IV: feasible, the reference inside them,
and the law's dependence on k_c only through even combinations.
"""
from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym import blf, claim
from fxtsym.verify import Context, Result, compare, lambdify, sample_blf
from fxtsym_fxttviblf.claims._helpers import _t_grid, lambdify_real, not_applicable
from fxtsym_fxttviblf.claims._symbols import T
from fxtsym_fxttviblf.claims.admittance import admittance_error, xd_paper
from fxtsym_fxttviblf.claims.table1 import Q0_PRINTED, X0_PRINTED, _fk_num


def printed_kc():
    """(kc) as printed: ``(k_c1(t), k_c2(t))``.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    return (sp.Rational(48, 100) + sp.Rational(1, 10) * sp.cos(sp.Rational(1, 5) * T - sp.pi / 3),
            -sp.Rational(48, 100) + sp.Rational(1, 10) * sp.sin(sp.Rational(1, 5) * T))


Z, XR, K = blf.Z1, blf.X_R, blf.K_C
KR = sp.Symbol("k", real=True)  # k_c without a sign assumption
DXR, DK, RHO, OMG = sp.symbols("dx_r dk_c rho omega", real=True)
TH1, TH2, KAP, PCS, QCS = sp.symbols("theta_1 theta_2 kappa_1 p_c q_c", positive=True)


def _alpha_numeric(printed, *, theta1=20.0, theta2=0.01, kappa=22.0, p=Fraction(3), q=Fraction(99, 101)):
    e = sp.sympify(printed).xreplace({TH1: theta1, TH2: theta2, KAP: kappa, PCS: sp.Rational(p.numerator, p.denominator),
                                      QCS: sp.Rational(q.numerator, q.denominator)})
    den = float(p.denominator * q.denominator)
    f = lambdify_real([Z, XR, KR, DXR, DK, RHO, OMG], e)
    return lambda *v: f(*v, den=den)


@lru_cache(maxsize=1)
def _blf_integrands():
    d, x, kk = sp.symbols("d x kk", real=True)
    f = d * kk**2 / (kk**2 - (d + x) ** 2)
    return sp.lambdify((d, x, kk), [f, sp.diff(f, x), sp.diff(f, kk)], "numpy", cse=True)


def blf_by_definition(z, xr, k, nodes: int = 64, chunk: int = 10000):
    """``V``, ``rho``, ``omega`` of (s3_2)-(s3_6) *by definition* at any real ``k`` (also negative).

    Gauss-Legendre quadrature of the integrand of (s3_2) and of its SymPy partial
    derivatives in ``x_r`` and ``k_c`` (Leibniz), then ``rho = g - (dV/dx_r)/z1`` and
    ``omega = (dV/dk_c)/z1 + z1 g/k_c`` as (s3_4), (s3_6) define them.
    64 nodes are exact to rounding for ``k_c - |eta1| >= 0.05 |k_c|``.

    Parameters
    ----------
    z : numpy.ndarray
        ``z1`` per sample.
    xr : numpy.ndarray
        ``x_r`` per sample.
    k : numpy.ndarray
        ``k_c`` per sample (any sign).
    nodes : int, optional
        Gauss-Legendre nodes.
    chunk : int, optional
        Samples per vectorised block.

    Returns
    -------
    tuple of numpy.ndarray
        ``(V, rho, omega)``.
    """
    F = _blf_integrands()
    t, w = np.polynomial.legendre.leggauss(nodes)
    u = 0.5 * (t + 1.0)
    out = [np.empty(z.size) for _ in range(3)]
    for c0 in range(0, z.size, chunk):
        sl = slice(c0, c0 + chunk)
        vals = F(z[sl, None] * u[None, :], xr[sl, None], k[sl, None])
        for i, v in enumerate(vals):
            out[i][sl] = 0.5 * z[sl] * (np.asarray(v) * w[None, :]).sum(axis=1)
    V, Vx, Vk = out
    g = k**2 / (k**2 - (z + xr) ** 2)
    return V, g - Vx / z, Vk / z + z * g / k


def _tviblf(z, xr, k):
    import casadi as ca

    zs, xs, ks = ca.SX.sym("z"), ca.SX.sym("x"), ca.SX.sym("k")
    out = blf.tviblf_sx(zs, xs, ks, blf.derive_paper(limits=False))
    F = ca.Function("f", [zs, xs, ks], [out["V"], out["rho"], out["omega"]]).map(z.size)
    V, rho, om = F(z[None, :], xr[None, :], k[None, :])
    return np.asarray(V).ravel(), np.asarray(rho).ravel(), np.asarray(om).ravel()


@claim("kc.feasible", section="IV", summary="the constraint set |x_i| <= k_c_i(t) is non-empty",
       printed=printed_kc,
       latex=(r"k_{c_1}&=0.48+0.1\cos \left( 0.2t-\frac{\pi}{3} \right) \\ k_{c_2}&=-0.48+0.1\sin \left( 0.2t \right)", r"to satisfy $\left|x_i\right|\le k_{c_i}\left(t\right)$"))
def check_kc_feasible(printed, ctx: Context) -> Result:
    """(kc) with ``|x_i| <= k_c_i(t)``: the constraint set must be non-empty, i.e. ``k_c_i(t) > 0`` on [0, 60] s.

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
    vals = [lambdify([T], k)(t) for k in printed]
    mins = [float(v.min()) for v in vals]
    maxs = [float(v.max()) for v in vals]
    bad = [i for i, v in enumerate(vals) if not np.all(v > 0)]
    method = f"dense grid of {t.size} times on [0, 60] s (and the extrema of a +- b sin/cos)"
    note = f"k_c1 in [{mins[0]:.3g}, {maxs[0]:.3g}], k_c2 in [{mins[1]:.3g}, {maxs[1]:.3g}]"
    if not bad:
        return Result("pass", method, note=note)
    i = bad[0]
    j = int(np.argmax(vals[i]))
    return Result("fail", method, float(-maxs[i]), None, {"axis": i + 1, "t": float(t[j]), f"k_c{i + 1}": maxs[i]},
                  corrected=r"k_{c_2}=\left|-0.48+0.1\sin(0.2t)\right|=0.48-0.1\sin(0.2t) (the reading kc_sign='abs')",
                  note=note + f"; max_t k_c{i + 1}(t) = {maxs[i]:.3g} < 0: |x_{i + 1}| <= k_c{i + 1} has no solution "
                              "for any t, and x(0) cannot satisfy it")


@claim("xd.inside", section="IV", summary="x(0), x_d, x_r strictly inside the bounds",
       printed=printed_kc,
       latex=(r"k_{c_1}&=0.48+0.1\cos \left( 0.2t-\frac{\pi}{3} \right) \\ k_{c_2}&=-0.48+0.1\sin \left( 0.2t \right)", r"x_{d_1}\left( t \right) &= 0.18\cos \left( 0.5t \right) \\ x_{d_2}\left( t \right) &=0.18\sin \left( 0.5t \right)"))
def check_xd_inside(printed, ctx: Context) -> Result:
    """With the ``|k_c|`` reading: ``x(0)`` (printed and FK), ``x_d(t)`` and ``x_r(t)`` strictly inside the bounds.

    ``x_r`` from the closed-form solution of (eq10) with the printed (fe), dense grid on [0, 60] s.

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
    kc = np.abs(np.stack([lambdify([T], k)(t) for k in printed]))
    xd, _, _ = xd_paper(t)
    xr = np.stack([xd[i] + admittance_error(t, a)[0] for i, a in enumerate((1.0, 2.0))])
    m_d = (kc - np.abs(xd)).min(axis=1)
    m_r = (kc - np.abs(xr)).min(axis=1)
    kc0 = np.abs([float(k.subs(T, 0)) for k in printed])
    x0s = {"printed x(0)": np.array(X0_PRINTED), "FK(q0)": _fk_num(*Q0_PRINTED)}
    m0 = {k: (kc0 - np.abs(v)).min() for k, v in x0s.items()}
    ok = bool(np.all(m_d > 0) and np.all(m_r > 0) and all(v > 0 for v in m0.values()))
    method = f"dense grid of {t.size} times on [0, 60] s; x_r = x_d + closed-form (eq10) error"
    note = (f"min margins |k_c| - |.|: x_d ({m_d[0]:.3g}, {m_d[1]:.3g}) m, x_r ({m_r[0]:.3g}, {m_r[1]:.3g}) m, "
            + ", ".join(f"{k} {v:.3g} m" for k, v in m0.items()) + f"; max |x_r - x_d| = "
            f"{np.abs(xr - xd).max():.3g} m")
    if not ok:
        return Result("fail", method, note=note)
    return Result("conditional", method, condition="k_c2 read as |k_c2(t)| = 0.48 - 0.1 sin(0.2t) (kc.feasible fails "
                  "as printed); checked: margins > 0", note=note)


def printed_alpha():
    """(s3_9) as printed (``rho``, ``omega`` as symbols), in ``z1, x_r, k, dx_r, dk_c``.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    eta = Z + XR
    g = KR**2 - eta**2
    return (g * DXR * RHO / KR**2 - g * DK * OMG / KR**2 + Z * DK / KR
            - TH1 * Z ** (2 * PCS - 1) * KR ** (2 * PCS - 2) / g ** (PCS + 1)
            - TH2 * Z ** (2 * QCS - 1) * KR ** (2 * QCS - 2) / g ** (QCS + 1) - KAP * Z)


@claim("kc.even", section="III / IV", summary="the law depends on k_c only through even combinations",
       printed=printed_alpha,
       latex=(r"k_{c_1}&=0.48+0.1\cos \left( 0.2t-\frac{\pi}{3} \right) \\ k_{c_2}&=-0.48+0.1\sin \left( 0.2t \right)", r"-\theta _1\frac{z_{1_i}^{2p_c-1}k_{c_i}^{2p_c-2}}{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) ^{p_c+1}}"))
def check_kc_even(printed, ctx: Context) -> Result:
    """The law depends on ``k_c`` only through even combinations: literal ``k_c2 < 0`` law = ``|k_c2|`` law.

    ``V, rho, omega`` by their definitions (quadrature, :func:`blf_by_definition`) at ``-|k|``
    with rate ``-dk`` (the literal bound) and at ``+|k|`` with ``dk``, put into the printed
    (s3_9) (axis-2 gains, ``p_c = 3``, ``q_c = 99/101``, real odd roots); the project's
    :func:`fxtsym.blf.tviblf_sx` at ``+|k|`` is compared with the definition on a subset.
    ``u``'s ``k^2 z1/(k^2 - eta^2)`` is even by inspection.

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
    from fxtsym.laws.printed import printed_omega

    s = sample_blf(ctx, int(ctx.samples * 1.2))
    ok = (s["k_c"] - np.abs(s["eta1"])) > 0.05 * s["k_c"]  # quadrature exact to rounding
    s = {key: v[ok][:ctx.samples] for key, v in s.items()}
    z, xr, k, dxr, dk = s["z1"], s["x_r"], s["k_c"], s["dx_r"], s["dk_c"]
    V_a, rho_a, om_a = blf_by_definition(z, xr, k)
    V_l, rho_l, om_l = blf_by_definition(z, xr, -k)
    al = _alpha_numeric(printed)
    a_abs = al(z, xr, k, dxr, dk, rho_a, om_a)
    a_lit = al(z, xr, -k, dxr, -dk, rho_l, om_l)
    scale = (np.abs(dxr * rho_a) + np.abs(dk * om_a) + np.abs(z * dk / k) + 22 * np.abs(z)
             + np.abs(a_abs) + 1e-300)
    c = compare(a_lit, a_abs, s, scale=scale)
    cV = compare(V_l, V_a, s, scale=np.abs(V_a) + 1e-300)
    cr = compare(rho_l, rho_a, s)
    co = compare(om_l, -om_a, s, scale=np.abs(om_a) + np.abs(z / k) + 1e-300)
    m = min(z.size, 10000)
    sub = {key: v[:m] for key, v in s.items()}
    Vt, rt, ot = _tviblf(z[:m], xr[:m], k[:m])
    ct = max((compare(Vt, V_a[:m], sub, scale=np.abs(V_a[:m]) + 1e-300), compare(rt, rho_a[:m], sub),
              compare(ot, om_a[:m], sub, scale=np.abs(om_a[:m]) + np.abs(z[:m] / k[:m]))),
             key=lambda x: x.max_rel)
    # the printed omega (s3_7) is not odd in k (its x_r log term is even)
    po = lambdify([Z, XR, K], printed_omega())
    with np.errstate(all="ignore"):
        pom = compare(po(z, xr, -k), -po(z, xr, k), s, scale=np.abs(po(z, xr, k)) + 1e-300)
        principal = np.power(-k, 2 * 99 / 101 - 2)
    method = (f"(s3_2)-(s3_6) by quadrature at -|k| (rate -dk) vs +|k| (rate dk) in the printed (s3_9); "
              f"{z.size} samples (k_c - |eta1| >= 0.05 k_c); blf.tviblf_sx vs the definition on {m}")
    note = (f"V even (rel {cV.max_rel:.1g}), rho even (rel {cr.max_rel:.1g}), omega odd (rel {co.max_rel:.1g}); "
            f"blf.tviblf_sx at +|k| = definition (rel {ct.max_rel:.1g}); the printed omega (s3_7) is not odd "
            f"(rel {pom.max_rel:.2g}: its x_r log term is even); with principal real powers (-|k|)^(2q_c-2) is NaN "
            f"on {int(np.isnan(principal).mean() * 100)} % of the points")
    worst = max((c, cV, cr, co, ct), key=lambda x: x.max_rel)
    if worst.max_rel <= 1e-8 and worst.finite:
        return Result("conditional", method, c.max_abs, c.max_rel,
                      condition="omega the derived one (odd in k_c, not (s3_7) as printed), dk_c the derivative of "
                                "the literal k_c, k_c^(2q_c-2) read as the real odd root |k_c|^(-4/101); "
                                "checked on the samples", note=note)
    return Result("fail", method, worst.max_abs, worst.max_rel, worst.worst, note=note)


not_applicable('the constraint k_c(t) against trajectories x_d(t), x_r(t) of the admittance ODE over time',
               'kc.feasible', 'xd.inside', 'kc.even')
