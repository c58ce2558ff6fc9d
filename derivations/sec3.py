"""Claims of Section III: the TVIBLF backstepping design (s3_2)-(s3_38).

The BLF claims compare the printed formulas with the SymPy derivation of
:mod:`fxtsym.blf` (closed form from ``sympy.integrate``) and, independently,
with Gauss-Legendre quadrature of the integral definitions and central finite
differences of the quadrature.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.verify import (Claim, Context, Result, compare, evaluate, ill_conditioned, inequality,
                           result_from_compare, sample_blf, symbolic_zero)

Z, XR, K = blf.Z1, blf.X_R, blf.K_C
ETA = Z + XR
ARGS = (Z, XR, K)

#: relative tolerance of sampled equality claims; planted errors are O(1)
RTOL = 1e-7


def _deriv():
    return blf.derive_paper()


# ----------------------------------------------------------------------------- helpers

def gauss_legendre_integral(f, z1, x_r, k_c, nodes: int = 200):
    """``int_0^{z1} f(delta, x_r, k_c) d delta`` by Gauss-Legendre, vectorised over samples."""
    t, w = np.polynomial.legendre.leggauss(nodes)
    s = 0.5 * (t + 1.0)
    delta = z1[:, None] * s[None, :]
    vals = f(delta, x_r[:, None], k_c[:, None])
    return 0.5 * z1 * (vals * w[None, :]).sum(axis=1)


def _quad_samples(ctx: Context, n: int = 4000) -> dict:
    """BLF samples away from the boundary (``k_c - |eta1| >= 1e-2 k_c``), where 200-node quadrature converges."""
    s = sample_blf(ctx, max(n * 2, 100))
    ok = (s["k_c"] - np.abs(s["eta1"])) > 1e-2 * s["k_c"]
    return {k: v[ok][:n] for k, v in s.items()}


def _sampled_equal(printed, reference, ctx: Context, *, method: str, corrected=None, note="", scale=None,
                   fail_note="") -> Result:
    s = sample_blf(ctx)
    mask = ill_conditioned(s)
    a = evaluate(printed, ARGS, s, precise=mask)
    b = evaluate(reference, ARGS, s, precise=mask)
    sc = None if scale is None else evaluate(scale, ARGS, s, precise=mask)
    c = compare(a, b, s, scale=sc)
    return result_from_compare(c, f"{method}; {s['z1'].size} samples (mpmath on {int(mask.sum())})",
                               rtol=RTOL, corrected=corrected, note=note, fail_note=fail_note)


def _symbolic_or_sampled(printed, reference, ctx, *, method, corrected=None, note="", fail_note=""):
    if symbolic_zero(sp.simplify(printed - reference)):
        return Result("pass", f"symbolic ({method})", 0.0, 0.0, note=note)
    return _sampled_equal(printed, reference, ctx, method=method, corrected=corrected, note=note,
                          fail_note=fail_note)


# ----------------------------------------------------------------------------- printed formulas

def printed_rho():
    """(s3_5) as printed."""
    return K / (2 * Z) * sp.log((K + ETA) * (K - XR) / ((K - ETA) * (K + XR)))


def printed_omega():
    """(s3_7) as printed."""
    return (-XR * K / (K**2 - ETA**2) + K / Z * sp.log((K**2 - ETA**2) / (K**2 - XR**2))
            + XR / (2 * Z) * sp.log((K**2 - XR**2) / (K**2 - ETA**2)))


def corrected_omega():
    """(s3_7) re-derived from (s3_6): both logarithms change (sign of the k_c term, form of the x_r term)."""
    return (-XR * K / (K**2 - ETA**2) + K / Z * sp.log((K**2 - XR**2) / (K**2 - ETA**2))
            - XR / (2 * Z) * sp.log((K + ETA) * (K - XR) / ((K - ETA) * (K + XR))))


CORRECTED_OMEGA_TEX = (r"\omega_i=-\frac{x_{r_i}k_{c_i}}{k_{c_i}^2-\eta_{1_i}^2}"
                       r"+\frac{k_{c_i}}{z_{1_i}}\ln\frac{k_{c_i}^2-x_{r_i}^2}{k_{c_i}^2-\eta_{1_i}^2}"
                       r"-\frac{x_{r_i}}{2z_{1_i}}\ln\frac{(k_{c_i}+\eta_{1_i})(k_{c_i}-x_{r_i})}"
                       r"{(k_{c_i}-\eta_{1_i})(k_{c_i}+x_{r_i})}")


# ----------------------------------------------------------------------------- checks

def check_s3_2_posdef(integrand, ctx: Context) -> Result:
    """V1_i > 0 for z1 != 0 (positive definite), by quadrature of the printed integrand."""
    f = sp.lambdify((blf.DELTA, XR, K), integrand, "numpy")
    s = _quad_samples(ctx)
    V = gauss_legendre_integral(f, s["z1"], s["x_r"], s["k_c"])
    c = inequality(-V, np.zeros_like(V), s, rtol=0.0, atol=0.0)
    bad = np.flatnonzero(~(V > 0) & (s["z1"] != 0))
    method = f"Gauss-Legendre quadrature (200 nodes); {V.size} samples"
    if bad.size:
        return Result("fail", method, c.max_abs, None, c.worst, note="V1_i <= 0 at z1 != 0")
    return Result("pass", method, note=f"min V1_i = {V.min():.3g} > 0 (and V1_i(0) = 0 by definition)")


def check_s3_2_closed_form(integrand, ctx: Context) -> Result:
    """The SymPy closed form of (s3_2) against quadrature of the printed integrand."""
    d = blf.derive(integrand, limits=False)
    f = sp.lambdify((blf.DELTA, XR, K), integrand, "numpy")
    s = _quad_samples(ctx)
    q = gauss_legendre_integral(f, s["z1"], s["x_r"], s["k_c"])
    V = evaluate(d.V, ARGS, s, precise=ill_conditioned(s))
    c = compare(V, q, s)
    return result_from_compare(c, f"sympy.integrate vs Gauss-Legendre quadrature; {q.size} samples", rtol=1e-9,
                               note="closed form: " + sp.sstr(sp.simplify(d.V)))


def check_s3_3(printed, ctx: Context) -> Result:
    """dV1_i/dz1_i printed against central differences of the quadrature of (s3_2)."""
    f = sp.lambdify((blf.DELTA, XR, K), blf.paper_integrand(), "numpy")
    s = _quad_samples(ctx)
    h = 1e-5 * s["k_c"]
    ok = (s["k_c"] - np.abs(s["eta1"])) > 1e-2 * s["k_c"]
    s = {k: v[ok] for k, v in s.items()}
    h = h[ok]
    fd = (gauss_legendre_integral(f, s["z1"] + h, s["x_r"], s["k_c"])
          - gauss_legendre_integral(f, s["z1"] - h, s["x_r"], s["k_c"])) / (2 * h)
    a = evaluate(printed, ARGS, s)
    c = compare(a, fd, s, scale=1.0)
    return result_from_compare(c, f"central differences (h=1e-5 k_c) of quadrature; {fd.size} samples",
                               rtol=1e-6)


def check_s3_4(printed, ctx: Context) -> Result:
    """dV1_i/dx_r_i = z1 (k^2/(k^2-eta^2) - rho) with rho of (s3_5), against the SymPy derivative."""
    return _sampled_equal(printed, _deriv().dV_dxr, ctx, method="SymPy d/dx_r of closed form",
                          note="Leibniz form also checked by quadrature in s3_4.leibniz")


def check_leibniz(which: str):
    def check(integrand, ctx: Context) -> Result:
        sym = {"x_r": XR, "k_c": K}[which]
        dfi = sp.lambdify((blf.DELTA, XR, K), sp.diff(integrand, sym), "numpy")
        d = blf.derive(integrand, limits=False)
        s = _quad_samples(ctx)
        q = gauss_legendre_integral(dfi, s["z1"], s["x_r"], s["k_c"])
        ref = evaluate(d.dV_dxr if which == "x_r" else d.dV_dkc, ARGS, s, precise=ill_conditioned(s))
        c = compare(ref, q, s, scale=1e-12)
        return result_from_compare(c, f"quadrature of d/d{which} under the integral vs SymPy; {q.size} samples",
                                   rtol=1e-8)
    return check


def check_s3_5(printed, ctx: Context) -> Result:
    return _symbolic_or_sampled(printed, _deriv().rho, ctx, method="rho := g - (1/z1) dV/dx_r from SymPy")


def check_s3_7(printed, ctx: Context) -> Result:
    d = _deriv()
    res = _sampled_equal(printed, d.omega, ctx, method="omega := (1/z1) dV/dk_c + z1 g/k_c from SymPy",
                         corrected=CORRECTED_OMEGA_TEX)
    if res.status == "fail":
        ok = _sampled_equal(corrected_omega(), d.omega, ctx, method="corrected")
        res.note = (f"corrected form re-checked against SymPy: {ok.status} (max rel err {ok.max_rel_error:.2g}); "
                    "with the printed omega, (s3_9)'s omega term does not cancel dV/dk_c in (s3_8)")
    return res


def check_s3_111_rho(printed, ctx: Context) -> Result:
    lim = _deriv().rho_limit
    if symbolic_zero(sp.simplify(printed - lim)):
        return Result("pass", "symbolic: sympy.limit(rho, z1 -> 0) of the derived rho", 0.0, 0.0)
    return _sampled_equal(printed + 0 * Z, lim + 0 * Z, ctx, method="sympy.limit vs printed",
                          corrected=sp.latex(lim))


def check_s3_111_omega(printed, ctx: Context) -> Result:
    lim = _deriv().omega_limit
    of_printed = sp.simplify(sp.limit(printed_omega(), Z, 0))
    note = ("equals the limit of the printed (s3_7) omega" if symbolic_zero(printed - of_printed)
            else f"the printed (s3_7) omega tends to {of_printed}")
    if symbolic_zero(sp.simplify(printed - lim)):
        return Result("pass", "symbolic: sympy.limit(omega, z1 -> 0)", 0.0, 0.0, note=note)
    s = sample_blf(ctx, 2000)
    a = evaluate(printed, ARGS, s)
    b = evaluate(lim + 0 * Z, ARGS, s)
    c = compare(a, b, s, scale=1.0)
    return Result("fail", "symbolic: sympy.limit(omega, z1 -> 0) of the omega defined by (s3_6); sampled mismatch",
                  c.max_abs, c.max_rel, c.worst, corrected=f"lim omega_i = {sp.latex(lim)}",
                  note=note + "; the true omega is O(z1)")


def claims() -> list:
    """Claims of Section III."""
    d_tex = r"\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}"
    return [
        Claim("s3_2.posdef", "III", r"V_{1_i}=\int_0^{z_{1_i}}" + d_tex + r"d\delta \ \text{positive definite}",
              blf.paper_integrand(), check_s3_2_posdef, "V1 is positive definite"),
        Claim("s3_2.closed_form", "III", r"V_{1_i}=\int_0^{z_{1_i}}" + d_tex + r"d\delta",
              blf.paper_integrand(), check_s3_2_closed_form, "the integral closes; closed form = quadrature"),
        Claim("s3_3", "III", r"\frac{z_{1_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}\dot{z}_{1_i}",
              Z * K**2 / (K**2 - ETA**2), check_s3_3, "dV1_i/dz1_i = z1 k^2/(k^2 - eta^2)"),
        Claim("s3_4", "III", r"\dot{x}_{r_i}z_{1_i}\left( \frac{k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}-\rho _i \right)",
              Z * (K**2 / (K**2 - ETA**2) - printed_rho()), check_s3_4, "dV1_i/dx_r_i"),
        Claim("s3_4.leibniz", "III", r"\int\limits_0^{z_{1_i}}{\frac{\partial}{\partial x_{r_i}}\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}d\delta}",
              blf.paper_integrand(), check_leibniz("x_r"), "d/dx_r passes under the integral"),
        Claim("s3_5", "III", r"\rho _i=\frac{k_{c_i}}{2z_{1_i}}\ln \left( \frac{\left( k_{c_i}+\eta _{1_i} \right) \left( k_{c_i}-x_{r_i} \right)}{\left( k_{c_i}-\eta _{1_i} \right) \left( k_{c_i}+x_{r_i} \right)} \right)",
              printed_rho(), check_s3_5, "rho of (s3_4)"),
        Claim("s3_6.leibniz", "III", r"\int\limits_0^{z_{1_i}}{\frac{\partial}{\partial k_{c_i}}\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}d\delta}",
              blf.paper_integrand(), check_leibniz("k_c"), "d/dk_c passes under the integral"),
        Claim("s3_7", "III", r"\omega _i=-\frac{x_{r_i}k_{c_i}}{k_{c_i}^{2}-\eta _{1_i}^2}+\frac{k_{c_i}}{z_{1_i}}\ln \left( \frac{k_{c_i}^{2}-\eta _{1_i}^2}{k_{c_i}^{2}-x_{r_i}^2} \right) +\frac{x_{r_i}}{2z_{1_i}}\ln \left( \frac{k_{c_i}^{2}-x_{r_i}^2}{k_{c_i}^{2}-\eta _{1_i}^2} \right)",
              printed_omega(), check_s3_7, "omega of (s3_6)"),
        Claim("s3_111.rho", "III (Remark 1)", r"\lim_{z_{1_i}\rightarrow 0} \rho _i=\frac{k_{c_i}^{2}}{k_{c_i}^{2}-x_{r_i}^{2}}",
              K**2 / (K**2 - XR**2), check_s3_111_rho, "limit of rho"),
        Claim("s3_111.omega", "III (Remark 1)", r"\lim_{z_{1_i}\rightarrow 0} \omega _i=\frac{x_{r_i}^{2}-3x_{r_i}k_{c_i}}{k_{c_i}^{2}-x_{r_i}^{2}}",
              (XR**2 - 3 * XR * K) / (K**2 - XR**2), check_s3_111_omega, "limit of omega"),
    ]
