"""Claim of Lemma 2: the upper bound of the integral barrier Lyapunov function."""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.verify import Context, Result, compare, inequality, lambdify
from fxtsym_fxttviblf.claims._helpers import ITOL, gauss_legendre_integral
from fxtsym_fxttviblf.claims._helpers._certify import blf_problem


ZL, XDL, KL, DL = sp.symbols("z1 x_d k_c delta", real=True)


def printed_lemma2():
    """(eq8_2) integrand and the (Lemma2) bound, with ``eta1 = z1 + x_d``.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    eta = ZL + XDL
    return (DL * KL**2 / (KL**2 - (DL + XDL) ** 2), KL**2 * ZL**2 / (KL**2 - eta**2))


@claim("Lemma2", section="II-D (Lemma 2)", summary="IBLF upper bound",
       printed=printed_lemma2,
       latex=(r"V_i=\int\limits_0^{z_{1_i}}{\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{d_i} \right) ^2}d\delta}", r"V_i\le \frac{k_{c_i}^{2}z_{1_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}"))
def check_lemma2(printed, ctx: Context) -> Result:
    """(Lemma2): ``V_i <= k^2 z^2/(k^2 - eta^2)`` for ``|eta| < k`` (and ``|x_d| < k``).

    ``V_i`` by 120-node Gauss-Legendre quadrature of the printed integrand where it converges
    (``k - |eta| > 1e-2 k``); nearer the barrier (samples down to ``1e-9 k`` away) by the
    closed form ``-(k^2/2)[log1p(-z/(k-x_d)) + log1p(z/(k+x_d))] + (k x_d/2)[...]`` -- used only
    when the printed integrand is (eq8_2)'s, and cross-checked against the quadrature.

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
    from fxtsym.verify import sample_blf

    integrand, bound = printed
    s = sample_blf(ctx)
    z, xd, k = s["z1"], s["x_r"], s["k_c"]
    f = lambdify([DL, XDL, KL], integrand)
    eta = z + xd
    far = (k - np.abs(eta)) > 1e-2 * k
    Vq = gauss_legendre_integral(lambda d, x, kk: f(d, x, kk), z[far], xd[far], k[far], nodes=120)
    is_paper = sp.simplify(integrand - printed_lemma2()[0]) == 0
    note = ""
    if is_paper:
        with np.errstate(all="ignore"):
            Vc = (-(k**2 / 2) * (np.log1p(-z / (k - xd)) + np.log1p(z / (k + xd)))
                  + (k * xd / 2) * (np.log1p(-z / (k - xd)) - np.log1p(z / (k + xd))))
        # the closed form cancels catastrophically as z1 -> 0; cross-check it where |z1| > 1e-3 k_c only
        wc = np.abs(z[far]) > 1e-3 * k[far]
        cf = compare(Vc[far][wc], Vq[wc], {kk: v[far][wc] for kk, v in s.items()}, scale=1e-300)
        if cf.max_rel > 1e-8:
            raise RuntimeError(f"Lemma 2 closed form disagrees with quadrature (rel {cf.max_rel:.2g})")
        V = Vc.copy()
        V[far] = Vq
        note = f"closed form vs quadrature max rel {cf.max_rel:.1g} on {int(wc.sum())} points; "
    else:
        s = {kk: v[far] for kk, v in s.items()}
        z, xd, k, V = z[far], xd[far], k[far], Vq
    rhs = lambdify([ZL, XDL, KL], bound)(z, xd, k)
    c = inequality(V, rhs, s, rtol=ITOL)
    with np.errstate(all="ignore"):
        ratio = np.max(V / np.where(rhs != 0, rhs, np.inf))
    note += (f"max V/bound = {ratio:.6g} (-> 1 as eta, x_d -> the same barrier); Lemma 2 uses x_d, (s3_2) x_r: "
             "the same function of (z1, reference, k_c)")
    method = (f"quadrature ({int(far.sum())} points) + log1p closed form nearer the barrier; {V.size} samples "
              "(|eta| -> k_c down to 1e-9 k_c, |z1| down to 1e-10 k_c)")
    ok = c.max_rel <= ITOL and c.finite
    return Result("pass" if ok else "fail", method, None if ok else c.max_abs, c.max_rel,
                  None if ok else c.worst, note=note)


@certificate("Lemma2")
def certify_lemma2(printed):
    """(Lemma2) on the TVIBLF slice: ``V_i/z1^2 - k^2/(k^2 - eta^2) <= 0``, ``V_i`` closed by SymPy from the
    printed integrand (proven equal to the integral: ``dV/dz1`` = integrand, ``V(0) = 0``), the Taylor
    branch at ``z1 = 0``.

    Parameters
    ----------
    printed : object
        ``(integrand, bound)``, or a planted error in their place.

    Returns
    -------
    fxtsym.certify.Problem
    """
    from fxtsym import blf

    integrand, bound = printed
    ren = {DL: blf.DELTA, XDL: blf.X_R, KL: blf.K_C, ZL: blf.Z1}
    f, b = sp.sympify(integrand).xreplace(ren), sp.sympify(bound).xreplace(ren)
    V = blf.derive(f, limits=False).V
    z, x, k = blf.Z1, blf.X_R, blf.K_C
    if sp.simplify(sp.diff(V, z) - f.xreplace({blf.DELTA: z})) != 0 or V.xreplace({z: 0}) != 0:
        raise ValueError("the closed form of V_i is not the integral of the printed integrand")
    return blf_problem("V_i <= k^2 z1^2/(k^2 - eta1^2)", V / z**2 - b / z**2, z, x, k, order=2, part=V / z**2)
