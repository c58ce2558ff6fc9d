"""Claims of Section III on the TVIBLF itself: V1 (s3_2), its partial derivatives (s3_3)-(s3_7).

The printed formulas are compared with the SymPy derivation of :mod:`fxtsym.blf`
(closed form from ``sympy.integrate``) and, independently, with Gauss-Legendre
quadrature of the integral definitions and central finite differences of the
quadrature.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import blf, certificate, claim
from fxtsym.laws.printed import printed_omega
from fxtsym.verify import Context, Result, compare, evaluate, ill_conditioned, inequality, result_from_compare, sample_blf, symbolic_zero
from fxtsym_fxttviblf.claims._helpers import _deriv, _evaluate, _sampled_equal, gauss_legendre_integral, not_applicable
from fxtsym_fxttviblf.claims._helpers._certify import blf_problem
from fxtsym_fxttviblf.claims._symbols import ARGS, ETA, K, XR, Z


def _quad_samples(ctx: Context, n: int = 4000) -> dict:
    """BLF samples away from the boundary (``k_c - |eta1| >= 1e-2 k_c``), where 200-node quadrature converges."""
    s = sample_blf(ctx, max(n * 2, 100))
    ok = (s["k_c"] - np.abs(s["eta1"])) > 1e-2 * s["k_c"]
    return {k: v[ok][:n] for k, v in s.items()}


def _symbolic_or_sampled(printed, reference, ctx, *, method, corrected=None, note="", fail_note=""):
    if symbolic_zero(sp.simplify(printed - reference)):
        return Result("pass", f"symbolic ({method})", 0.0, 0.0, note=note)
    return _sampled_equal(printed, reference, ctx, method=method, corrected=corrected, note=note,
                          fail_note=fail_note)


def corrected_omega():
    """(s3_7) re-derived from (s3_6): both logarithms change (sign of the k_c term, form of the x_r term).

    Returns
    -------
    sympy.Expr
        The corrected form.
    """
    return (-XR * K / (K**2 - ETA**2) + K / Z * sp.log((K**2 - XR**2) / (K**2 - ETA**2))
            - XR / (2 * Z) * sp.log((K + ETA) * (K - XR) / ((K - ETA) * (K + XR))))


CORRECTED_OMEGA_TEX = (r"\omega_i=-\frac{x_{r_i}k_{c_i}}{k_{c_i}^2-\eta_{1_i}^2}"
                       r"+\frac{k_{c_i}}{z_{1_i}}\ln\frac{k_{c_i}^2-x_{r_i}^2}{k_{c_i}^2-\eta_{1_i}^2}"
                       r"-\frac{x_{r_i}}{2z_{1_i}}\ln\frac{(k_{c_i}+\eta_{1_i})(k_{c_i}-x_{r_i})}"
                       r"{(k_{c_i}-\eta_{1_i})(k_{c_i}+x_{r_i})}")


def check_leibniz(which: str):
    """Differentiation under the integral sign of V1 with respect to ``which``, checked against quadrature.

    Parameters
    ----------
    which : str
        ``'x_r'`` for (s3_4) or ``'k_c'`` for (s3_6).

    Returns
    -------
    callable
        The check ``(integrand, ctx) -> Result``.
    """
    def check(integrand, ctx: Context) -> Result:
        sym = {"x_r": XR, "k_c": K}[which]
        dfi = sp.lambdify((blf.DELTA, XR, K), sp.diff(integrand, sym), "numpy")
        d = blf.derive(integrand, limits=False)
        s = _quad_samples(ctx)
        q = gauss_legendre_integral(dfi, s["z1"], s["x_r"], s["k_c"])
        # the closed forms cancel to O(z1^2) for small |z1|: mpmath there (wider than the default mask)
        ref = _evaluate(d.dV_dxr if which == "x_r" else d.dV_dkc, ARGS, s, precise=ill_conditioned(s, z_rel=0.05))
        c = compare(ref, q, s, scale=1e-12)
        return result_from_compare(c, f"quadrature of d/d{which} under the integral vs SymPy; {q.size} samples",
                                   rtol=1e-8)
    return check


@claim("s3_2.posdef", section="III", summary="V1 is positive definite",
       printed=blf.paper_integrand,
       latex=r"{V_{1_i}}_{\left( z_{1_i},x_{r_i},k_{c_i} \right)}&=\int\limits_0^{z_{1_i}}{\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}d\delta}")
def check_s3_2_posdef(integrand, ctx: Context) -> Result:
    """V1_i > 0 for z1 != 0 (positive definite), by quadrature of the printed integrand.

    Parameters
    ----------
    integrand : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    f = sp.lambdify((blf.DELTA, XR, K), integrand, "numpy")
    s = _quad_samples(ctx)
    V = gauss_legendre_integral(f, s["z1"], s["x_r"], s["k_c"])
    c = inequality(-V, np.zeros_like(V), s, rtol=0.0, atol=0.0)
    bad = np.flatnonzero(~(V > 0) & (s["z1"] != 0))
    method = f"Gauss-Legendre quadrature (200 nodes); {V.size} samples"
    if bad.size:
        return Result("fail", method, c.max_abs, None, c.worst, note="V1_i <= 0 at z1 != 0")
    return Result("pass", method, note=f"min V1_i = {V.min():.3g} > 0 (and V1_i(0) = 0 by definition)")


@claim("s3_2.closed_form", section="III", summary="the integral closes; closed form = quadrature",
       printed=blf.paper_integrand,
       latex=r"{V_{1_i}}_{\left( z_{1_i},x_{r_i},k_{c_i} \right)}&=\int\limits_0^{z_{1_i}}{\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}d\delta}")
def check_s3_2_closed_form(integrand, ctx: Context) -> Result:
    """The SymPy closed form of (s3_2) against quadrature of the printed integrand.

    Parameters
    ----------
    integrand : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    d = blf.derive(integrand, limits=False)
    f = sp.lambdify((blf.DELTA, XR, K), integrand, "numpy")
    s = _quad_samples(ctx)
    q = gauss_legendre_integral(f, s["z1"], s["x_r"], s["k_c"])
    V = evaluate(d.V, ARGS, s, precise=ill_conditioned(s))
    c = compare(V, q, s)
    return result_from_compare(c, f"sympy.integrate vs Gauss-Legendre quadrature; {q.size} samples", rtol=1e-9,
                               note="closed form: " + sp.sstr(sp.simplify(d.V)))


@claim("s3_3", section="III", summary="dV1_i/dz1_i = z1 k^2/(k^2 - eta^2)",
       printed=Z * K**2 / (K**2 - ETA**2),
       latex=r"\frac{z_{1_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}\dot{z}_{1_i}")
def check_s3_3(printed, ctx: Context) -> Result:
    """dV1_i/dz1_i printed against central differences of the quadrature of (s3_2).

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


@claim("s3_4", section="III", summary="dV1_i/dx_r_i",
       printed=lambda: Z * (K**2 / (K**2 - ETA**2) - printed_rho()),
       latex=r"\dot{x}_{r_i}z_{1_i}\left( \frac{k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}-\rho _i \right)")
def check_s3_4(printed, ctx: Context) -> Result:
    """dV1_i/dx_r_i = z1 (k^2/(k^2-eta^2) - rho) with rho of (s3_5), against the SymPy derivative.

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
    return _sampled_equal(printed, _deriv().dV_dxr, ctx, method="SymPy d/dx_r of closed form",
                          note="Leibniz form also checked by quadrature in s3_4.leibniz")


@claim("s3_4.leibniz", section="III", summary="d/dx_r passes under the integral",
       printed=blf.paper_integrand,
       latex=r"\int\limits_0^{z_{1_i}}{\frac{\partial}{\partial x_{r_i}}\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}d\delta}")
def check_s3_4_leibniz(printed, ctx: Context) -> Result:
    """Check (s3_4.leibniz): d/dx_r passes under the integral.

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
    return check_leibniz("x_r")(printed, ctx)


def printed_rho():
    """(s3_5) as printed.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return K / (2 * Z) * sp.log((K + ETA) * (K - XR) / ((K - ETA) * (K + XR)))


@claim("s3_5", section="III", summary="rho of (s3_4)",
       printed=printed_rho,
       latex=r"\rho _i=\frac{k_{c_i}}{2z_{1_i}}\ln \left( \frac{\left( k_{c_i}+\eta _{1_i} \right) \left( k_{c_i}-x_{r_i} \right)}{\left( k_{c_i}-\eta _{1_i} \right) \left( k_{c_i}+x_{r_i} \right)} \right)")
def check_s3_5(printed, ctx: Context) -> Result:
    """None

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
    return _symbolic_or_sampled(printed, _deriv().rho, ctx, method="rho := g - (1/z1) dV/dx_r from SymPy")


@claim("s3_6.leibniz", section="III", summary="d/dk_c passes under the integral",
       printed=blf.paper_integrand,
       latex=r"\int\limits_0^{z_{1_i}}{\frac{\partial}{\partial k_{c_i}}\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}d\delta}")
def check_s3_6_leibniz(printed, ctx: Context) -> Result:
    """Check (s3_6.leibniz): d/dk_c passes under the integral.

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
    return check_leibniz("k_c")(printed, ctx)


@claim("s3_7", section="III", summary="omega of (s3_6)",
       printed=printed_omega,
       latex=r"\omega _i=&-\frac{x_{r_i}k_{c_i}}{k_{c_i}^{2}-\eta _{1_i}^2}+\frac{k_{c_i}}{z_{1_i}}\ln \left( \frac{k_{c_i}^{2}-\eta _{1_i}^2}{k_{c_i}^{2}-x_{r_i}^2} \right)\\ &+\frac{x_{r_i}}{2z_{1_i}}\ln \left( \frac{k_{c_i}^{2}-x_{r_i}^2}{k_{c_i}^{2}-\eta _{1_i}^2} \right)")
def check_s3_7(printed, ctx: Context) -> Result:
    """None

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
    d = _deriv()
    res = _sampled_equal(printed, d.omega, ctx, method="omega := (1/z1) dV/dk_c + z1 g/k_c from SymPy",
                         corrected=CORRECTED_OMEGA_TEX)
    if res.status == "fail":
        ok = _sampled_equal(corrected_omega(), d.omega, ctx, method="corrected")
        res.note = (f"corrected form re-checked against SymPy: {ok.status} (max rel err {ok.max_rel_error:.2g}); "
                    "with the printed omega, (s3_9)'s omega term does not cancel dV/dk_c in (s3_8)")
    return res


# ----------------------------------------------------------------------------- certification specs

#: tolerance of the TVIBLF identities (relative to 1 + |reference|) where no symbolic proof closes
ID_TOL = 1e-9


def _closed_V(integrand):
    """V1 closed by SymPy from ``integrand``, proven to be its integral (``dV/dz1 = f(z1)``, ``V(0) = 0``)."""
    V = blf.derive(integrand, limits=False).V
    if V.xreplace({Z: 0}) != 0 or sp.cancel(sp.diff(V, Z) - integrand.xreplace({blf.DELTA: Z})) != 0:
        raise ValueError("the closed form of V1 is not the integral of the printed integrand")
    return V


def _identity(name, printed, reference, *, order=None):
    return blf_problem(name, printed - reference, Z, XR, K, kind="eq", tol=ID_TOL, scale=1 + sp.Abs(reference),
                       order=order)


@certificate("s3_2.posdef")
def certify_s3_2_posdef(integrand):
    """(s3_2) positive definite: ``-V1/z1^2 < 0`` on the TVIBLF slice, Taylor branch at ``z1 = 0``.

    Parameters
    ----------
    integrand : object
        The printed integrand, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    V = _closed_V(integrand)
    return blf_problem("V1 > 0 for z1 != 0", -V / Z**2, Z, XR, K, kind="lt", order=2)


@certificate("s3_2.closed_form")
def certify_s3_2_closed_form(integrand):
    """(s3_2) closes: the SymPy closed form has ``dV/dz1`` = the integrand and ``V(0) = 0`` (identity).

    Parameters
    ----------
    integrand : object
        The printed integrand, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    V = blf.derive(integrand, limits=False).V
    if V.xreplace({Z: 0}) != 0:
        raise ValueError("V(0) != 0")
    return _identity("dV/dz1 = integrand(z1)", sp.diff(V, Z), integrand.xreplace({blf.DELTA: Z}))


@certificate("s3_3")
def certify_s3_3(printed):
    """(s3_3) against ``dV1/dz1`` of the closed form (identity on the TVIBLF slice).

    Parameters
    ----------
    printed : object
        The printed formula, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _identity("dV1/dz1", printed, sp.diff(_deriv().V, Z))


@certificate("s3_4")
def certify_s3_4(printed):
    """(s3_4) against ``dV1/dx_r`` of the closed form (identity on the TVIBLF slice).

    Parameters
    ----------
    printed : object
        The printed formula, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _identity("dV1/dx_r", printed, _deriv().dV_dxr)


@certificate("s3_5")
def certify_s3_5(printed):
    """(s3_5) rho against its definition ``g - (1/z1) dV1/dx_r`` (identity, Taylor branch at ``z1 = 0``).

    Parameters
    ----------
    printed : object
        The printed formula, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _identity("rho = g - (1/z1) dV1/dx_r", printed, _deriv().rho, order=1)


@certificate("s3_7")
def certify_s3_7(printed):
    """(s3_7) omega against its definition ``(1/z1) dV1/dk_c + z1 g/k_c`` (identity, Taylor branch).

    Parameters
    ----------
    printed : object
        The printed formula, or a planted error in its place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    return _identity("omega = (1/z1) dV1/dk_c + z1 g/k_c", printed, _deriv().omega, order=1)


not_applicable("differentiation under the integral sign (a theorem on the integral, checked by quadrature): "
               "no pointwise inequality or identity", "s3_4.leibniz", "s3_6.leibniz")
