"""Claims of Section III: the TVIBLF backstepping design (s3_2)-(s3_38) and its fixed-time bound.

The BLF claims compare the printed formulas with the SymPy derivation of
:mod:`fxtsym.blf` (closed form from ``sympy.integrate``) and, independently,
with Gauss-Legendre quadrature of the integral definitions and central finite
differences of the quadrature. The Lyapunov claims (s3_8)-(s3_38) are checked
by substitution (SymPy, where the identity closes) and by seeded, vectorised
sampling; the ones that involve the robot ((s3_13)-(s3_17)) use the two-link
model of :mod:`fxtsym.plant` (Christoffel ``C``, Cartesian terms of (eq4)),
with time derivatives by CasADi AD.

Conventions of the transcriptions (``printed``)
-----------------------------------------------
* A sum over the axes ``i`` (and weights ``j``) of identical summands is
  transcribed as one summand where every term of the claim sums over the same
  index set ((s3_8)-(s3_112), (s3_13), (s3_14), (s3_24)-(s3_28)); where a claim
  couples the axes (norms, Lemma 4, ``lambda_max``) the aggregates are symbols
  (``cross`` = sum_i z1 z2 k^2/(k^2-eta^2), ``z2tz2`` = ||z2||^2,
  ``V1`` = sum_i V1_i, ...) that the samplers build from per-axis samples.
* Odd-ratio powers (z^{2p_c-1}, z^{2q_c-1}, W^{2p_c-1}) are ``sign(x)|x|^r``
  (:func:`sig`): the real value of an odd-ratio power, and the reading the paper
  prescribes (Remark 3, "similar to the controller u"); even-ratio powers
  (z^{2q_c}, W^{2p_c}) are ``|x|^r``.
* ``k_1, k_2, k_3`` are diagonal gain matrices (one entry per axis);
  ``lambda_min`` is the smallest entry.
* An inequality claim passes when it holds on every sample
  (:func:`fxtsym.verify.inequality`) *and* is attained (relative slack
  < :data:`TIGHT`) on extremal samples where the cited lemma is an equality, or
  coincides with the lemma's right-hand side where the lemma is never attained.
  A bound that holds but is looser than what the cited step gives is reported as
  ``fail`` ("not the bound the step gives"): a planted error such as a flipped
  sign usually weakens a bound, and must still be caught.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from fxtsym import blf
from fxtsym.printed import printed_omega  # noqa: F401  (the laws' transcription of (s3_7))
from fxtsym.verify import (Claim, Context, Result, compare, evaluate, ill_conditioned, inequality,
                           result_from_compare, sample_blf, symbolic_zero)

Z, XR, K = blf.Z1, blf.X_R, blf.K_C
ETA = Z + XR
ARGS = (Z, XR, K)

#: relative tolerance of sampled equality claims; planted errors are O(1)
RTOL = 1e-7


def _deriv():
    return blf.derive_paper()


def _evaluate(expr, args, samples, *, precise=None):
    """:func:`fxtsym.verify.evaluate`; where mpmath returns a complex value (a log of a negative number,
    e.g. in a planted error) the point is NaN instead of a TypeError."""
    try:
        return evaluate(expr, args, samples, precise=precise)
    except TypeError:
        import mpmath

        out = evaluate(expr, args, samples)
        f = sp.lambdify(list(args), expr, modules=[{"log1p": mpmath.log1p}, "mpmath"])
        vals = [np.asarray(samples[str(a)], float) for a in args]
        with mpmath.workdps(40):
            for i in np.flatnonzero(precise):
                try:
                    r = f(*[mpmath.mpf(float(v[i])) for v in vals])
                    out[i] = float(r) if mpmath.im(r) == 0 else np.nan
                except (ZeroDivisionError, ValueError):
                    out[i] = np.nan
        return out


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
    a = _evaluate(printed, ARGS, s, precise=mask)
    b = _evaluate(reference, ARGS, s, precise=mask)
    sc = None if scale is None else _evaluate(scale, ARGS, s, precise=mask)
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
        # the closed forms cancel to O(z1^2) for small |z1|: mpmath there (wider than the default mask)
        ref = _evaluate(d.dV_dxr if which == "x_r" else d.dV_dkc, ARGS, s, precise=ill_conditioned(s, z_rel=0.05))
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


# ============================================================================= (s3_8)-(s3_38)

#: relative slack allowed on the extremal samples of an inequality claim (where the cited lemma is an equality)
TIGHT = 1e-6
#: relative violation of an inequality tolerated as rounding
INEQ_RTOL = 1e-9
#: Section IV's exponents (Table I): p_c = 3, q_c = 99/101
P_PAPER, Q_PAPER = 3.0, 99.0 / 101.0


def _sym(name, **kw):
    """Real SymPy symbol."""
    return sp.Symbol(name, real=True, **kw)


# per-axis quantities
Z2, ALPHA, DXR, DKC = _sym("z2"), _sym("alpha"), _sym("dx_r"), _sym("dk_c")
RHO, OMEGA = _sym("rho"), _sym("omega")
P, Q = sp.Symbol("p", positive=True), sp.Symbol("q", positive=True)
TH1, TH2, KAP1 = (sp.Symbol(n, positive=True) for n in ("theta1", "theta2", "kappa1"))
V1I = sp.Symbol("V1i", nonnegative=True)
GX, FX, MDA, CA, FE, U = (_sym(n) for n in ("Gx", "Fx", "Mx_dalpha", "Cx_alpha", "f_e", "u"))
MZD, CZ = _sym("Mx_dz2"), _sym("Cx_z2")
K1, K2, K3 = (sp.Symbol(n, positive=True) for n in ("k1", "k2", "k3"))
WHS, WS, EPS = _sym("What_S"), _sym("W_S"), _sym("eps")
ZB = _sym("z")  # the undefined ``z`` of (s3_32)
W, WH, S = _sym("w"), _sym("w_hat"), sp.Symbol("s", positive=True)
WT = W - WH  # (s3_22): W~ = W - W^
K4, K5 = sp.Symbol("k4", positive=True), sp.Symbol("k5", positive=True)
N1, N2 = sp.Symbol("n1", positive=True), sp.Symbol("n2", positive=True)
# aggregates over the axes (see the module docstring)
CROSS = _sym("cross")            # sum_i z1_i z2_i k_i^2/(k_i^2-eta_i^2)
V1, V2, V3, V = (sp.Symbol(n, nonnegative=True) for n in ("V1", "V2", "V3", "V"))
N = sp.Symbol("n", positive=True)
L1, L2, L3, L4, L5, L6 = (sp.Symbol(f"lambda{i}", positive=True) for i in range(1, 7))
NU1, NU2 = sp.Symbol("v1", positive=True), sp.Symbol("v2", positive=True)
LK2, LK3 = sp.Symbol("lmin_k2", positive=True), sp.Symbol("lmin_k3", positive=True)
NZ2 = sp.Symbol("z2tz2", nonnegative=True)       # ||z2||^2
LMAX = sp.Symbol("lmax_M", positive=True)        # lambda_max(M)
QM = sp.Symbol("z2tMz2", nonnegative=True)       # z2^T M z2
ZWS = _sym("z2tWtS")                             # z2^T W~^T S = sum_i W~_i^T S_i z2_i
ZE = _sym("z2teps")                              # z2^T eps
QK1 = sp.Symbol("z2tk1z2", nonnegative=True)     # z2^T k1 z2
EBAR2 = sp.Symbol("ebar2", nonnegative=True)     # ||eps_bar||^2
SIGMA = sp.Symbol("sigma", nonnegative=True)
LL = sp.Symbol("l", positive=True)               # nodes per NN
HW = sp.Symbol("half_wtw", nonnegative=True)     # 1/2 sum_i W~_i^T W~_i
AL_C, BE_C = sp.Symbol("alpha_c", positive=True), sp.Symbol("beta_c", positive=True)  # (s3_38)
VV = sp.Symbol("v", positive=True)               # Lemma 1's 0 < v <= 1

DEN = K**2 - ETA**2
GAIN = K**2 / DEN
#: the i-th term of ``cross`` (evaluated by the same expression as the claims' own terms: near the
#: boundary k^2 - eta^2 cancels catastrophically, and both sides must round alike)
CROSS_I = Z * Z2 * K**2 / DEN


def sig(x, r):
    """``sign(x)|x|^r``: the real value of the odd-ratio power ``x^r`` (Remark 3)."""
    return sp.sign(x) * sp.Abs(x) ** r


def lemma3_n1(q):
    """``n_1`` of Lemma 3 as printed (SymPy or NumPy argument)."""
    return (1 / (1 + q)) * (1 - 2 ** (q - 1) + q / (1 + q) + 2 ** q * (1 - q**2) / (1 + q))


def lemma3_n2(q):
    """``n_2`` of Lemma 3 as printed."""
    return (2 ** q - 1) / (1 + q) * (1 - 2 ** (q * (q - 1)))


# ----------------------------------------------------------------------------- printed (s3_8)-(s3_38)

def printed_s3_8():
    """(s3_8), the i-th summand, rho_i/omega_i as symbols."""
    return (Z * Z2 * K**2 / DEN + ALPHA * Z * K**2 / DEN + (-Z**2 * K * DKC) / DEN
            - Z * RHO * DXR * DEN / DEN + Z * OMEGA * DKC * DEN / DEN)


def printed_s3_9(p_exp=P + 1, q_exp=Q + 1):
    """(s3_9) alpha_i as printed (denominator exponents p_c+1, q_c+1); other exponents give its corrections."""
    return (DEN * DXR * RHO / K**2 - DEN * DKC * OMEGA / K**2 + Z * DKC / K
            - TH1 * sig(Z, 2 * P - 1) * K ** (2 * P - 2) / DEN**p_exp
            - TH2 * sig(Z, 2 * Q - 1) * K ** (2 * Q - 2) / DEN**q_exp - KAP1 * Z)


def corrected_s3_9():
    """(s3_9) with the exponents p_c-1, q_c-1 that make (s3_10) hold exactly."""
    return printed_s3_9(P - 1, Q - 1)


def printed_s3_10():
    """(s3_10), the i-th summand."""
    X = Z**2 * K**2 / DEN
    return Z * Z2 * K**2 / DEN - KAP1 * Z**2 * K**2 / DEN - TH1 * X**P - TH2 * X**Q


def corrected_s3_10():
    """What (s3_9) *as printed* gives in (s3_8): the theta terms carry an extra 1/(k^2-eta^2)^2."""
    X = Z**2 * K**2 / DEN
    return Z * Z2 * K**2 / DEN - KAP1 * Z**2 * K**2 / DEN - (TH1 * X**P + TH2 * X**Q) / DEN**2


def printed_s3_112():
    """(s3_112), the i-th summand (V1_i as the symbol ``V1i``)."""
    return Z * Z2 * K**2 / DEN - TH1 * V1I**P - TH2 * V1I**Q


def printed_s3_11():
    """(s3_11) right-hand side (``cross`` = the sum of z1 z2 k^2/(k^2-eta^2) over the axes)."""
    return CROSS - L1 * V1**P - L2 * V1**Q


PRINTED_S3_1111 = {"lambda1": TH1 * N ** (1 - P), "lambda2": TH2}


def printed_s3_14():
    """(s3_14), the i-th component of u (diagonal gains)."""
    return (GX + FX + MDA + CA - FE - K**2 * Z / DEN - K1 * Z2
            - K2 * sig(Z2, 2 * P - 1) / 2**P - K3 * sig(Z2, 2 * Q - 1) / 2**Q)


def printed_s3_13_skew():
    """(s3_13) middle form z2^T(M_x z2dot + C_x z2), the i-th summand."""
    return Z2 * (MZD + CZ)


def printed_s3_13():
    """(s3_13) final form z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha), the i-th summand."""
    return Z2 * (U + FE - GX - FX - MDA - CA)


def printed_s3_15_line1():
    """(s3_15) first line, the i-th summand."""
    return Z2 * (-K**2 * Z / DEN - K1 * Z2 - K2 * sig(Z2, 2 * P - 1) / 2**P - K3 * sig(Z2, 2 * Q - 1) / 2**Q)


def printed_s3_15():
    """(s3_15) bound (second and third lines)."""
    return -CROSS - LK2 * N ** (1 - P) * (NZ2 / 2) ** P - LK3 * (NZ2 / 2) ** Q


def printed_s3_16():
    """(s3_16) first two lines (the bound in 1/2 z2^T M z2)."""
    return (-CROSS - LK2 / LMAX**P * N ** (1 - P) * (QM / 2) ** P - LK3 / LMAX**Q * (QM / 2) ** Q)


def printed_s3_16_final():
    """(s3_16) last line."""
    return -CROSS - L3 * V2**P - L4 * V2**Q


PRINTED_S3_17 = {"lambda3": LK2 / LMAX**P * N ** (1 - P), "lambda4": LK3 / LMAX**Q}


def printed_s3_18_line1():
    """(s3_18) first bound."""
    return -L1 * V1**P - L2 * V1**Q - L3 * V2**P - L4 * V2**Q


def printed_s3_18_line2():
    """(s3_18) second bound, ``V = V1 + V2``."""
    return -NU1 * V**P - NU2 * V**Q


PRINTED_S3_19 = {"v1": 2 ** (1 - P) * sp.Min(L1, L3), "v2": sp.Min(L2, L4)}


def printed_s3_20():
    """(s3_20), D_i (the i-th component)."""
    return -GX - FX - MDA - CA


def printed_s3_21(l: int = 3):
    """(s3_21) D_i = W_i^T S_i + eps_i for ``l`` nodes."""
    w = sp.symbols(f"w_1:{l + 1}", real=True)
    s = sp.symbols(f"s_1:{l + 1}", positive=True)
    return sum(wi * si for wi, si in zip(w, s)) + EPS


def printed_s3_22():
    """(s3_22) dW^_ij/dt (Remark 3's sign-preserving powers)."""
    return S * Z2 - K4 * sig(WH, 2 * P - 1) - K5 * sig(WH, 2 * Q - 1)


def printed_s3_24():
    """(s3_24) third line, the (i, j) summand."""
    return -WT * S * Z2 + K4 * WT * sig(WH, 2 * P - 1) + K5 * WT * sig(WH, 2 * Q - 1)


def printed_s3_24_lines():
    """(s3_24) first and second lines, the (i, j) summand."""
    return (-WT * printed_s3_22(), WT * (-S * Z2 + K4 * sig(WH, 2 * P - 1) + K5 * sig(WH, 2 * Q - 1)))


def printed_s3_25():
    """Right-hand side of (s3_25); its left-hand side is W~ W^^{2q_c-1}."""
    return N1 * sp.Abs(W) ** (2 * Q) - N2 * sp.Abs(WT) ** (2 * Q)


def printed_s3_26():
    """Right-hand side of (s3_26); its left-hand side is W~ W^^{2p_c-1} = W~ (W - W~)^{2p_c-1}."""
    return sp.Abs(W) ** (2 * P) - sp.Abs(WT) ** (2 * P)


def printed_s3_27_line1():
    """(s3_27) first line, (i, j) summand."""
    return (-WT * S * Z2 + K4 * (sp.Abs(W) ** (2 * P) - sp.Abs(WT) ** (2 * P))
            + K5 * (N1 * sp.Abs(W) ** (2 * Q) - N2 * sp.Abs(WT) ** (2 * Q)))


def printed_s3_27():
    """(s3_27) second line, (i, j) summand (sigma: its (i, j) share, symbol)."""
    return -WT * S * Z2 - K4 * sp.Abs(WT) ** (2 * P) - K5 * N2 * sp.Abs(WT) ** (2 * Q) + SIGMA


def printed_s3_28():
    """(s3_28) sigma, (i, j) summand."""
    return K4 * sp.Abs(W) ** (2 * P) + K5 * N1 * sp.Abs(W) ** (2 * Q)


SP_, SQ_ = sp.Symbol("sum_i_wtw_p", nonnegative=True), sp.Symbol("sum_i_wtw_q", nonnegative=True)


def printed_s3_29_lines():
    """(s3_29) lines 1 and 2 (``2^p_c`` read as ``2^{p_c}``); SP_/SQ_ = sum_i (W~_i^T W~_i)^{p_c / q_c}."""
    line1 = -ZWS - K4 * LL ** (1 - P) * SP_ - K5 * N2 * SQ_ + SIGMA
    line2 = (-ZWS - 2**P * K4 * LL ** (1 - P) * (1 / 2**P) * SP_
             - 2**Q * K5 * N2 * (1 / 2**Q) * SQ_ + SIGMA)
    return line1, line2


def printed_s3_29():
    """(s3_29) last line."""
    return -ZWS - L5 * HW**P - L6 * HW**Q + SIGMA


def printed_s3_30():
    """(s3_30) right-hand side."""
    return -ZWS - L5 * V3**P - L6 * V3**Q + SIGMA


PRINTED_S3_31 = {"lambda5": 2**P * K4 * LL ** (1 - P) * N ** (1 - P), "lambda6": 2**Q * K5 * N2}


def printed_s3_32(z=ZB):
    """(s3_32), i-th component; ``z`` is printed (undefined), ``z=Z2`` is the correction."""
    return (-WHS - FE - K**2 * Z / DEN - K1 * Z2
            - K2 * sig(z, 2 * P - 1) / 2**P - K3 * sig(z, 2 * Q - 1) / 2**Q)


def printed_s3_33(sign=-1):
    """(s3_33); ``sign=+1`` is the corrected ``+ z2^T eps``."""
    return ZWS - CROSS - L3 * V2**P - L4 * V2**Q + sign * ZE


def printed_s3_35():
    """Right-hand side of (s3_35); its left-hand side is -z2^T eps."""
    return NZ2 / 2 + EBAR2 / 2


def printed_s3_36():
    """(s3_36) right-hand side (``z2tk1z2 - z2tz2/2`` = z2^T (k1 - I/2) z2)."""
    return ZWS - CROSS - (QK1 - NZ2 / 2) - L3 * V2**P - L4 * V2**Q + EBAR2 / 2


def printed_s3_37_line1():
    """(s3_37) first line."""
    return -L1 * V1**P - L2 * V1**Q - L3 * V2**P - L4 * V2**Q - L5 * V3**P - L6 * V3**Q


def printed_s3_37_line2(extra=0):
    """(s3_37) second line (``extra`` is added to sigma: the correction)."""
    return -AL_C * V**P - BE_C * V**Q + SIGMA + extra


PRINTED_S3_38 = {"alpha": 3 ** (1 - P) * sp.Min(L1, L3, L5), "beta": sp.Min(L2, L4, L6)}


def printed_tmax():
    """Section III's closing T_max (Lemma 1 with (s3_38)'s alpha, beta)."""
    return 1 / (AL_C * VV * (P - 1)) + 1 / (BE_C * VV * (1 - Q))


def lemma1_tmax():
    """Lemma 1's (Lemma1) T_max, retyped from Section II (the statement Section III invokes)."""
    return 1 / (AL_C * VV * (P - 1)) + 1 / (BE_C * VV * (1 - Q))


# ----------------------------------------------------------------------------- numerics

def _ev(expr, s: dict) -> np.ndarray:
    """Float64 value of ``expr`` on the flat sample dict ``s`` (keys = symbol names)."""
    expr = sp.sympify(expr)
    size = np.asarray(next(iter(s.values()))).size
    args = sorted(expr.free_symbols, key=lambda x: x.name)
    missing = [a.name for a in args if a.name not in s]
    if missing:
        raise KeyError(f"no samples for symbol(s) {missing} of {expr}")
    if not args:
        return np.full(size, float(expr))
    with np.errstate(all="ignore"):
        out = evaluate(expr, args, s)
    return np.broadcast_to(np.asarray(out, float), (size,)).copy()


def _terms_scale(expr, s: dict) -> np.ndarray:
    """Sum of the absolute values of the terms of ``expr``: the scale of its rounding error."""
    return sum(np.abs(_ev(t, s)) for t in sp.Add.make_args(sp.expand(expr)))


def _sym_zero(expr) -> bool:
    """``True`` if ``expr`` expands / cancels to 0 (no full ``simplify``: mutated inputs must stay fast)."""
    e = sp.expand(expr)
    if e == 0:
        return True
    try:
        return sp.cancel(sp.together(e)) == 0
    except (sp.PolynomialError, TypeError):  # pragma: no cover - exotic inputs
        return False


def _loguni(rng, lo, hi, n):
    """``10**U(lo, hi)``."""
    return 10.0 ** rng.uniform(lo, hi, n)


def _signed(rng, lo, hi, n):
    """Random sign times ``10**U(lo, hi)``."""
    return rng.choice([-1.0, 1.0], n) * _loguni(rng, lo, hi, n)


def _exponents(rng, n, q_range=(0.05, 0.95), p_range=(1.05, 4.0)):
    """p_c, q_c per sample; a fifth at the paper's (3, 99/101)."""
    p = rng.uniform(*p_range, n)
    q = rng.uniform(*q_range, n)
    paper = rng.random(n) < 0.2
    return np.where(paper, P_PAPER, p), np.where(paper & (Q_PAPER > q_range[0]) & (Q_PAPER < q_range[1]),
                                                   Q_PAPER, q)


def _axis_samples(ctx: Context, n: int | None = None, *, q_range=(0.05, 0.95)) -> dict:
    """Per-axis samples: the BLF domain of :func:`sample_blf` (pushed to the boundary and to z1 = 0),
    z2, alpha, arbitrary rho/omega values, exponents and gains."""
    s = sample_blf(ctx, n)
    m = s["z1"].size
    rng = ctx.rng
    s["z2"] = _signed(rng, -4, 1, m)
    s["alpha"] = _signed(rng, -2, 2, m)
    s["rho"], s["omega"] = _signed(rng, -2, 2, m), _signed(rng, -2, 2, m)
    s["p"], s["q"] = _exponents(rng, m, q_range)
    for g in ("theta1", "theta2", "kappa1"):
        s[g] = _loguni(rng, -2, 2, m)
    return s


def _blf_axes(ctx: Context, n: int, m: int) -> dict:
    """``m`` independent BLF axes for each of ``n`` samples: arrays of shape ``(m, n)``."""
    need = n * m
    parts, got = [], 0
    while got < need:
        s = sample_blf(ctx, max(need - got, 40))
        parts.append(s)
        got += s["z1"].size
    out = {k: np.concatenate([p[k] for p in parts])[:need] for k in ("z1", "x_r", "k_c", "eta1")}
    perm = ctx.rng.permutation(need)  # spread the boundary / z1->0 points over the axes
    return {k: v[perm].reshape(m, n) for k, v in out.items()}


def _concat(groups: list) -> dict:
    """Concatenate per-group sample dicts (common keys)."""
    keys = set(groups[0])
    for g in groups[1:]:
        keys &= set(g)
    return {k: np.concatenate([np.asarray(g[k], float).reshape(-1) for g in groups]) for k in sorted(keys)}


# ----------------------------------------------------------------------------- results

def _equal_result(a, b, s, *, method, scale=None, rtol=RTOL, corrected=None, note="", fail_note="") -> Result:
    """:func:`compare` then :func:`result_from_compare`."""
    c = compare(a, b, s, scale=scale)
    return result_from_compare(c, method, rtol=rtol, corrected=corrected, note=note, fail_note=fail_note)


def _ineq_result(lhs, rhs, s, *, method, tight=None, tight_desc="", corrected=None, note="",
                 rtol=INEQ_RTOL) -> Result:
    """``lhs <= rhs`` on all samples, and attained (relative slack <= TIGHT) on the ``tight`` ones."""
    lhs, rhs = np.asarray(lhs, float), np.asarray(rhs, float)
    c = inequality(lhs, rhs, s, rtol=rtol)
    method = f"{method}; {lhs.size} samples"
    if not c.finite or c.max_rel > rtol:
        return Result("fail", method, c.max_abs, c.max_rel, c.worst, corrected=corrected,
                      note=("violated" if c.finite else "non-finite values") + (f"; {note}" if note else ""))
    if tight is not None and np.any(tight):
        idx = np.flatnonzero(tight)
        with np.errstate(all="ignore"):
            slack = (rhs[idx] - lhs[idx]) / (np.abs(lhs[idx]) + np.abs(rhs[idx]) + 1e-300)
        j = int(np.argmax(slack))
        if not slack[j] <= TIGHT:
            worst = {k: float(np.asarray(v).reshape(-1)[idx[j]]) for k, v in s.items()}
            worst.update({"lhs": float(lhs[idx[j]]), "rhs": float(rhs[idx[j]])})
            return Result("fail", method, float(rhs[idx[j]] - lhs[idx[j]]), float(slack[j]), worst,
                          corrected=corrected,
                          note=(f"holds, but is not the bound the step gives: relative slack {slack[j]:.3g} "
                                f"on the extremal samples ({tight_desc})") + (f"; {note}" if note else ""))
        note = (f"attained on {idx.size} extremal samples ({tight_desc}; max relative slack {slack[j]:.2g})"
                + (f"; {note}" if note else ""))
    return Result("pass", method, c.max_abs, c.max_rel, note=note)


def _first_failure(results: list, *, method: str, note: str = "") -> Result:
    """The first non-pass result of a multi-part check, else a combined pass."""
    for r in results:
        if r.status != "pass":
            return r
    worst_abs = max((r.max_abs_error or 0.0) for r in results)
    worst_rel = max((r.max_rel_error or 0.0) for r in results)
    notes = "; ".join(r.note for r in results if r.note)
    return Result("pass", method, worst_abs, worst_rel, note="; ".join(x for x in (note, notes) if x))


def _conditional(under: Result, without: Result, *, condition: str, note: str = "") -> Result:
    """``conditional`` when the claim passes under ``condition`` and fails without it."""
    if under.status != "pass":
        under.note = f"fails even under the condition ({condition}); " + under.note
        return under
    if without.status == "pass":
        return Result("pass", under.method, under.max_abs_error, under.max_rel_error,
                      note=f"holds without the condition ({condition}) too; " + note)
    return Result("conditional", under.method + " | without the condition: " + without.method,
                  without.max_abs_error, without.max_rel_error, without.counterexample,
                  condition=condition + " (checked: pass under it; counterexample without it)",
                  corrected=without.corrected,
                  note="; ".join(x for x in (note, under.note and "under the condition: " + under.note,
                                             without.note and "without it: " + without.note) if x))


#: LaTeX of the Section III equations, copied from the paper source (lines stripped and joined by a space)
_TEX = {
    "s3_8": r"\dot{V}_1=&\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^2}}+\sum_{i=1}^n{\frac{\alpha _iz_{1_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta_{1_i}}^2}}+\sum_{i=1}^n{\frac{-z_{1_i}^{2}k_{c_i}\dot{k}_{c_i}}{k_{c_i}^{2}-\eta _{1_i}^2}}\\ &-\sum_{i=1}^n{\frac{z_{1_i}\rho _i\dot{x}_{r_i}\left( k_{c_i}^{2}-\eta _{1_i}^2 \right)}{k_{c_i}^{2}-\eta _{1_i}^2}}+\sum_{i=1}^n{\frac{z_{1_i}\omega _i\dot{k}_{c_i}\left( k_{c_i}^{2}-\eta _{1_i}^2 \right)}{k_{c_i}^{2}-\eta _{1_i}^2}}",
    "s3_9": r"\alpha _i=&\frac{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) \dot{x}_{r_i}\rho _i}{k_{c_i}^{2}}-\frac{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) \dot{k}_{c_i}\omega _i}{k_{c_i}^{2}}+\frac{z_{1_i}\dot{k}_{c_i}}{k_{c_i}}\\ &-\theta _1\frac{z_{1_i}^{2p_c-1}k_{c_i}^{2p_c-2}}{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) ^{p_c+1}}-\theta _2\frac{z_{1_i}^{2q_c-1}k_{c_i}^{2q_c-2}}{\left( k_{c_i}^{2}-\eta _{1_i}^2 \right) ^{{q_c}+1}}-\kappa_{1_i}z_{1_i}",
    "s3_10": r"\dot{V}_1=&\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\sum_{i=1}^n{\frac{\kappa_{1_i}z_{1_i}^{2}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}\\ &-\theta_1\sum_{i=1}^n{\left( \frac{z_{1_i}^{2}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2} \right) ^{p_c}} -\theta_2\sum_{i=1}^n{\left( \frac{z_{1_i}^{2}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2} \right) ^{q_c}}",
    "s3_112": r"\dot{V}_1\le \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\theta _1\sum_{i=1}^n{\left( V_{1_i} \right) ^{p_c}}-\theta _2\sum_{i=1}^n{\left( V_{1_i} \right) ^{q_c}}",
    "s3_11": r"\dot{V}_1\le \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}^2}}}-\lambda _1V_{1}^{p_c}-\lambda _2V_{1}^{{q_c}}",
    "s3_1111": r"\lambda _1&=\theta _1n^{1-p_c} \\ \lambda _2&=\theta _2",
    "s3_14": r"u=& G_x+F_x+M_x\dot{\alpha}+C_x\alpha -f_e -\frac{k_{c}^{2}z_1}{k_{c}^{2}-\eta _{1}^{2}}\\ &-k_1z_2-\frac{1}{2^{p_c}}k_2{z_2}^{2p_c-1}-\frac{1}{2^{q_c}}k_3{z_2}^{2q_c-1}",
    "s3_12": r"V_2=\frac{1}{2}z_{2}^{T}M_xz_2",
    "s3_13": r"\dot{V}_2&=z_{2}^{T}M_x\dot{z}_2+\frac{1}{2}z_{2}^{T}\dot{M}_xz_2=z_{2}^{T}\left( M_x\dot{z}_2+C_xz_2 \right)\\ &=z_{2}^{T}\left( u+f_e-G_x-F_x-M_x\dot{\alpha}-C_x\alpha \right)",
    "s3_15": r"\dot{V}_2&=z_{2}^{T}\left( -\frac{k_{c}^{2}z_1}{k_{c}^{2}-\eta _{1}^{2}}-k_1z_2-\frac{1}{2^{p_c}}k_2{z_2}^{2p_c-1}-\frac{1}{2^{q_c}}k_3{z_2}^{2q_c-1} \right) \\ &\le -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-\lambda _{\min}\left( k_2 \right) n^{1-p_c}\left( \frac{1}{2}\left\| z_2 \right\| ^2 \right) ^{p_c}\\ &\ \ \    -\lambda _{\min}\left( k_3 \right) \left( \frac{1}{2}\left\| z_2 \right\| ^2 \right) ^{q_c}",
    "s3_16": r"\dot{V}_2\le &- \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\frac{\lambda _{\min}\left( k_2 \right)}{\lambda _{\max}\left( M \right) ^{p_c}} n^{1-p_c}\left( \frac{1}{2}z_{2}^{T}Mz_2 \right) ^{p_c}\\ &-\frac{\lambda _{\min}\left( k_3 \right)}{\lambda _{\max}\left( M \right) ^{q_c}}\left( \frac{1}{2}z_{2}^{T}Mz_2 \right) ^{q_c}\\ =&- \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\lambda _3V_2  ^{p_c}-\lambda _4V_2 ^{q_c}",
    "s3_17": r"&\lambda _3=\frac{\lambda _{\min}\left( k_2 \right)}{\lambda _{\max}\left( M \right) ^{p_c}} n^{1-{p_c}} \\ &\lambda _4=\frac{\lambda _{\min}\left( k_3 \right)}{\lambda _{\max}\left( M \right) ^{q_c}}",
    "s3_18": r"\dot{V}=\dot{V}_1+\dot{V}_2&\le-\lambda _1V_{1}^{p_c}-\lambda _2V_{1}^{{q_c}}-\lambda _3V_{2}^{p_c}-\lambda _4V_{2}^{{q_c}}\\ &\le -v_1V^{p_c}-v_2V^{q_c}",
    "s3_19": r"&v_1=2^{1-{p_c}}\min \left( \lambda _1,\lambda _3 \right) \\ &v_2=\min \left( \lambda _2,\lambda _4 \right)",
    "s3_20": r"D\left( Z \right) =-G_x-F_x-M_x\dot{\alpha}-C_x\alpha={W}^TS\left( Z \right) +\epsilon",
    "s3_21": r"D_i\left( Z_i \right) ={W_i}^TS_i\left( Z_i \right) +\epsilon _i",
    "s3_22": r"\dot{\hat{W_i}}=S_i\left( Z_i \right) z_{2_i}-k_4\hat{W_i}^{2p_c-1}-k_5\hat{W_i}^{2q_c-1}",
    "s3_32": r"u=&-\hat{W}^TS\left( Z \right) -f_e-\frac{k_{c}^{2}z_1}{k_{c}^{2}-\eta _{1}^{2}}-k_1z_2\\ &-\frac{1}{2^{p_c}}k_2z^{2p_c-1}-\frac{1}{2^{q_c}}k_3z^{2q_c-1}",
    "s3_23": r"V_3=\frac{1}{2}\sum_{i=1}^n{{\tilde{W}_i}^T\tilde{W}_i}",
    "s3_24": r"\dot{V}_3&=-\sum_{i=1}^n{{\tilde{W}_i}^T\dot{\hat{W}}_{i}} \\ &=\sum_{i=1}^n{{\tilde{W}_{i}}^T\left(- S_{i}\left( Z \right) z_{2_i}+k_4{\hat{W}_{i}}^{2p_c-1}+k_5{\hat{W}_{i}}^{2q_c-1} \right)} \\ &=\sum_{i=1}^n{-{\tilde{W}_{i}}^TS_{i}\left( Z \right) z_{2_i}+}k_4\sum_{i=1}^n{{\tilde{W}_{i}}^T{\hat{W}_{i}}^{2p_c-1}+k_5\sum_{i=1}^n{{\tilde{W}_{i}}^T{\hat{W}_{i}}^{2q_c-1}}}",
    "s3_25": r"{\tilde{W}_{i}}{\hat{W}_{i}}^{2q_c-1}\le n_1W_{i}^{2q_c}-n_2\tilde{W}_{i}^{2q_c}",
    "s3_26": r"\tilde{W}_{i}{\hat{W}_{i}}^{2p_c-1}&=\tilde{W}_{i}\left( W_i-\tilde{W}_{i} \right) ^{2p_c-1} \\ &\le W_i^{2p_c}-\tilde{W_i}^{2p_c}",
    "s3_27": r"\dot{V}_3\le& -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}+}k_4\sum_{i=1}^n{\sum_{j=1}^l{\left( {w_{ij}}^{2p_c}-{\tilde{w}_{ij}}^{2p_c} \right)}}\\ &+k_5\sum_{i=1}^n{\sum_{j=1}^l{\left( n_1{w_{ij}}^{2q_c}-n_2{\tilde{w}_{ij}}^{2q_c} \right)}} \\ =&-\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-k_4\sum_{i=1}^n{\sum_{j=1}^l{{\tilde{w}_{ij}}^{2p_c}}}\\ &-k_5n_2\sum_{i=1}^n{\sum_{j=1}^l{{\tilde{w}_{ij}}^{2q_c}}}+\sigma",
    "s3_28": r"\sigma =k_4\sum_{i=1}^n{\sum_{j=1}^l{{w_{ij}}^{2p_c}}}+k_5n_1\sum_{i=1}^n{\sum_{j=1}^l{{w_{ij}}^{2q_c}}}",
    "s3_29": r"\dot{V}_3\le& -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-k_4l^{1-{p_c}}\sum_{i=1}^n{\left( \sum_{j=1}^l{{\tilde{w}_{ij}}^2} \right) ^{p_c}}\\ &-k_5n_2\sum_{i=1}^n{\left( \sum_{j=1}^l{{\tilde{w}_{ij}}^2} \right) ^{q_c}}+\sigma \\ =&-\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-2^p_c k_4l^{1-{p_c}}\frac{1}{2^{p_c}}\sum_{i=1}^n{\left( {\tilde{W}_i}^T\tilde{W}_i \right) ^{p_c}}\\ &-2^q_c k_5n_2\frac{1}{2^{q_c}}\sum_{i=1}^n{\left( {\tilde{W}_i}^T\tilde{W}_i \right) ^{q_c}}+\sigma \\ \le& -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-\lambda _5\left( \frac{1}{2}\sum_{i=1}^n{{\tilde{W}_i}^T\tilde{W}_i} \right) ^{p_c}\\ &-\lambda _6\left( \frac{1}{2}\sum_{i=1}^n{{\tilde{W}_i}^T\tilde{W}_i} \right) ^{q_c}+\sigma",
    "s3_30": r"\dot{V}_3\le -\sum_{i=1}^n{{\tilde{W}_i}^TS_i\left( Z_i \right) z_{2_i}}-\lambda _5 V_3  ^{p_c}-\lambda _6V_3  ^{q_c}+\sigma",
    "s3_31": r"&\lambda _5=2^{p_c}k_4l^{1-{p_c}}n^{1-{p_c}} \\ &\lambda _6=2^{q_c}k_5n_2",
    "s3_33": r"\dot{V}_2\le z_{2}^{T}\tilde{W}^TS\left( Z \right) -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-\lambda _3 V_2  ^{p_c}-\lambda _4 V_2  ^{q_c}-z_{2}^{T}\epsilon",
    "s3_35": r"-z_{2}^{T}\epsilon \le \frac{1}{2}z_{2}^{T}z_2+\frac{1}{2}\left\| \overline{\epsilon } \right\| ^2",
    "s3_36": r"\dot{V}_2\le& z_{2}^{T}\tilde{W}^TS\left( Z \right) -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-z_{2}^{T}\left( k_1-\frac{1}{2}I \right) z_2\\ &-\lambda _3 V_2  ^{p_c}-\lambda _4 V_2  ^{q_c}+\frac{1}{2}\left\| \bar{\epsilon} \right\| ^2",
    "s3_37": r"\dot{V}&\le -\lambda _1V_{1}^{p_c}-\lambda _2V_{1}^{{q_c}}-\lambda _3{V_2}^{p_c}-\lambda _4{V_2}^{q_c}-\lambda _5V_{3}^{{p_c}}-\lambda _6V_{3}^{{q_c}} \\ &\le -\alpha V^{p_c}-\beta V^{q_c} + \sigma",
    "s3_38": r"&\alpha =3^{1-{p_c}}\min \left( \lambda _1,\lambda _3,\lambda _5 \right) \\ &\beta =\min \left( \lambda _2,\lambda _4,\lambda _6 \right)",
    "sec3.Tmax": r"T\le T_{\max}:=\frac{1}{\alpha v \left( {p_c}-1 \right)}+\frac{1}{\beta v \left( 1-{q_c} \right)}",
}


def _random_values(symbols, ctx: Context, size: int) -> dict:
    """Generic samples for ``symbols`` (fallback of symbolic identities)."""
    rng = ctx.rng
    out = {}
    for x in sorted(symbols, key=lambda y: y.name):
        if x.name == "p":
            out["p"] = rng.uniform(1.05, 4.0, size)
        elif x.name == "q":
            out["q"] = rng.uniform(0.05, 0.95, size)
        elif x.name in ("n", "l"):
            out[x.name] = rng.integers(1, 7, size).astype(float)
        elif x.name == "k_c":
            out["k_c"] = rng.uniform(0.05, 2.0, size)
        elif x.name in ("x_r", "z1"):
            out[x.name] = rng.uniform(-0.45, 0.45, size)  # scaled below so that |eta| < k_c
        elif x.is_nonnegative:
            out[x.name] = _loguni(rng, -2, 2, size)
        else:
            out[x.name] = _signed(rng, -2, 2, size)
    if "k_c" in out:
        for k in ("x_r", "z1"):
            if k in out:
                out[k] = out[k] * out["k_c"]
    return out


def _identity(a, b, ctx: Context, *, method: str, corrected=None, note="", fail_note="", sampler=None) -> Result:
    """``a == b``: symbolic if it expands/cancels to 0, else sampled (generic or ``sampler`` values)."""
    if _sym_zero(a - b):
        return Result("pass", f"symbolic: {method}", 0.0, 0.0, note=note)
    n = min(ctx.samples, 20000)
    s = sampler(ctx, n) if sampler else {}
    missing = {x for x in sp.sympify(a).free_symbols | sp.sympify(b).free_symbols if x.name not in s}
    s.update(_random_values(missing, ctx, n))
    va, vb = _ev(a, s), _ev(b, s)
    scale = _terms_scale(b, s) + _terms_scale(a, s)
    return _equal_result(va, vb, s, method=f"sampled ({n}; identity did not close symbolically): {method}",
                         scale=scale, corrected=corrected, note=note, fail_note=fail_note)


# ----------------------------------------------------------------------------- (s3_8)-(s3_112)

def _v1dot(alpha):
    """(s3_3) with z1dot = z2 + alpha - x_rdot and the decompositions (s3_4), (s3_6) (rho, omega as there defined)."""
    return GAIN * Z * (Z2 + alpha - DXR) + Z * (GAIN - RHO) * DXR + Z * (-Z * K / DEN + OMEGA) * DKC


def _blf_numeric(s: dict) -> dict:
    """Float64 closed forms (SymPy-derived) of rho, omega, dV/dx_r, dV/dk_c, V on well-conditioned samples."""
    d = _deriv()
    return {name: evaluate(getattr(d, name), ARGS, s) for name in ("rho", "omega", "dV_dxr", "dV_dkc", "V")}


def check_s3_8(printed, ctx: Context) -> Result:
    """(s3_8) against the chain rule of (s3_3) with the SymPy-derived dV/dx_r and dV/dk_c."""
    d = _deriv()
    ref = GAIN * Z * (Z2 + ALPHA - DXR) + d.dV_dxr * DXR + d.dV_dkc * DKC
    method = ("(s3_3) with z1dot = z2 + alpha - x_rdot and SymPy dV/dx_r, dV/dk_c; "
              "rho, omega as defined by (s3_4), (s3_6)")
    note = "holds with omega as defined by (s3_6), not with the printed (s3_7) (see s3_7)"
    if _sym_zero(printed.subs({RHO: d.rho, OMEGA: d.omega}) - ref):
        return Result("pass", f"symbolic: {method}", 0.0, 0.0, note=note)
    s = _axis_samples(ctx)
    keep = ~ill_conditioned(s, limit=10**9)  # float64 closed forms are the error source there, not the formula
    s = {k: v[keep] for k, v in s.items()}
    bn = _blf_numeric(s)
    a = _ev(printed, dict(s, rho=bn["rho"], omega=bn["omega"]))
    t1 = _ev(GAIN * Z * (Z2 + ALPHA - DXR), s)
    b = t1 + bn["dV_dxr"] * s["dx_r"] + bn["dV_dkc"] * s["dk_c"]
    scale = np.abs(t1) + np.abs(bn["dV_dxr"] * s["dx_r"]) + np.abs(bn["dV_dkc"] * s["dk_c"])
    return _equal_result(a, b, s, method=f"sampled (symbolic identity did not close): {method}; "
                                         f"{a.size} well-conditioned samples", scale=scale, note=note)


def check_s3_9(printed, ctx: Context) -> Result:
    """(s3_9) substituted into (s3_8) must give (s3_10)."""
    s = _axis_samples(ctx)
    target = _ev(printed_s3_10(), s)
    method = "(s3_9) into (s3_8) [rho, omega arbitrary: their terms cancel] vs printed (s3_10)"

    def run(alpha):
        e = _v1dot(alpha)
        return _equal_result(_ev(e, s), target, s, method=f"{method}; {target.size} samples",
                             scale=_terms_scale(e, s))

    res = run(printed)
    if res.status == "fail":
        ok = run(corrected_s3_9())
        res.corrected = (r"\alpha_i=\dots-\theta_1\frac{z_{1_i}^{2p_c-1}k_{c_i}^{2p_c-2}}{(k_{c_i}^2-\eta_{1_i}^2)^{p_c-1}}"
                         r"-\theta_2\frac{z_{1_i}^{2q_c-1}k_{c_i}^{2q_c-2}}{(k_{c_i}^2-\eta_{1_i}^2)^{q_c-1}}-\kappa_{1_i}z_{1_i}")
        res.note = (f"with (s3_9) as printed, (s3_8) gets -theta1 z1^{{2p}} k^{{2p}}/(k^2-eta^2)^{{p+2}}: "
                    f"(s3_10)'s terms "
                    f"divided by (k^2-eta^2)^2; exponents p_c-1, q_c-1 re-checked: {ok.status} "
                    f"(max rel err {ok.max_rel_error:.2g})")
    return res


def check_s3_10(printed, ctx: Context) -> Result:
    """(s3_10) against (s3_8) with the printed (s3_9); the inequality reading is checked separately."""
    s = _axis_samples(ctx)
    ref_e = _v1dot(printed_s3_9())
    ref, scale = _ev(ref_e, s), _terms_scale(ref_e, s)
    method = f"(s3_8) with the printed (s3_9) (rho, omega cancel) vs (s3_10); {ref.size} samples"
    a = _ev(printed, s)
    res = _equal_result(a, ref, s, method=method, scale=scale)
    if res.status != "fail":
        return res
    corr = _equal_result(_ev(corrected_s3_10(), s), ref, s, method=method, scale=scale)
    alt_e = _v1dot(corrected_s3_9())
    alt = _equal_result(a, _ev(alt_e, s), s, method=method, scale=_terms_scale(alt_e, s))
    small = (s["k_c"] ** 2 - s["eta1"] ** 2) <= 1.0
    sub = {k: v[small] for k, v in s.items()}
    in_small = _ineq_result(ref[small], a[small], sub, method="")
    sup = {k: v[~small] for k, v in s.items()}
    in_large = _ineq_result(ref[~small], a[~small], sup, method="")
    res.corrected = (r"\dot V_1=\dots-\theta_1\sum_i\frac{1}{(k_{c_i}^2-\eta_{1_i}^2)^2}"
                     r"\Big(\frac{z_{1_i}^2k_{c_i}^2}{k_{c_i}^2-\eta_{1_i}^2}\Big)^{p_c}-\theta_2\sum_i\frac{1}{(k_{c_i}^2-\eta_{1_i}^2)^2}"
                     r"\Big(\frac{z_{1_i}^2k_{c_i}^2}{k_{c_i}^2-\eta_{1_i}^2}\Big)^{q_c}"
                     r" (with (s3_9) as printed); or keep (s3_10) and use exponents p_c-1, q_c-1 in (s3_9)")
    res.note = (f"corrected form re-checked: {corr.status} (max rel err {corr.max_rel_error:.2g}); printed (s3_10) "
                f"with (s3_9)'s exponents p_c-1, q_c-1: {alt.status} (max rel err {alt.max_rel_error:.2g}); "
                f"read as an inequality V1dot <= (s3_10) it holds iff k_c^2-eta1^2 <= 1: "
                f"{in_small.status} on the {int(small.sum())} samples with k^2-eta^2 <= 1, "
                f"{in_large.status} on the {int((~small).sum())} with k^2-eta^2 > 1 "
                f"(worst violation {in_large.max_rel_error:.2g} relative); Section IV's bounds k_c <= 0.58 satisfy it")
    return res


def check_s3_112(printed, ctx: Context) -> Result:
    """(s3_112) from (s3_10) by Lemma 2 (V1_i <= k^2 z1^2/(k^2-eta^2)) and dropping the kappa1 term."""
    s = _axis_samples(ctx)
    V = np.maximum(evaluate(_deriv().V, ARGS, s), 0.0)
    X = s["z1"] ** 2 * s["k_c"] ** 2 / (s["k_c"] ** 2 - s["eta1"] ** 2)
    lhs = _ev(printed_s3_10(), s)  # V1dot with (s3_9) corrected so that (s3_10) is exact
    valid = _ineq_result(lhs, _ev(printed, dict(s, V1i=V)), dict(s, V1i=V),
                         method="(s3_10) <= (s3_112) with V1_i from the closed form of (s3_2)")
    # the step's bound: Lemma 2 taken as an equality and kappa1 -> 0 must reproduce (s3_10)
    s_eq = dict(s, V1i=X, kappa1=np.zeros_like(X))
    same = _equal_result(_ev(printed, s_eq), _ev(printed_s3_10(), s_eq), s_eq,
                         scale=_terms_scale(printed_s3_10(), s_eq),
                         method="(s3_112) with V1_i := k^2 z1^2/(k^2-eta^2), kappa1 = 0 equals (s3_10)")
    lemma2 = inequality(V, X, s)
    printed_alpha = _ev(corrected_s3_10(), s)  # V1dot with (s3_9) as printed
    rhs = _ev(printed, dict(s, V1i=V))
    viol = printed_alpha - rhs > 1e-9 * (np.abs(printed_alpha) + np.abs(rhs))
    big = (s["k_c"] ** 2 - s["eta1"] ** 2) > 1
    note = (f"Lemma 2 holds on all samples (max V/bound {np.max(V / np.where(X > 0, X, np.inf)):.3g}; "
            f"worst rel violation {lemma2.max_rel:.1g}); with (s3_9) as printed V1dot <= (s3_112) is violated on "
            f"{int(viol.sum())} samples, all with k^2-eta^2 > 1: {bool(np.all(big[viol]))}")
    return _first_failure([valid, same], method=valid.method, note=note)


# ----------------------------------------------------------------------------- Lemma 4 steps

def _lemma4_groups(ctx: Context, parts: int | None, total: int, *, axes=range(1, 7)) -> list:
    """Samples of ``sum_i a_i V_i^p + b_i V_i^q`` problems with extremal rows.

    kind 0: general; kind 1 (Lemma 4's p-equality): equal V_i, equal a_i, b_i ~ 1e-14 a;
    kind 2 (q-equality): one V_j > 0, b_j = min b, a ~ 1e-14 b. ``parts`` fixes the number of
    terms (else one group per count in ``axes``).
    """
    counts = [parts] if parts else list(axes)
    per = -(-total // len(counts))
    rng = ctx.rng
    out = []
    for m in counts:
        Vi = _loguni(rng, -8, 6, (m, per))
        Vi[rng.random((m, per)) < 0.1] = 0.0
        a = _loguni(rng, -3, 3, (m, per))
        b = _loguni(rng, -3, 3, (m, per))
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = np.flatnonzero(kind == 1), np.flatnonzero(kind == 2)
        Vi[:, A] = _loguni(rng, 0, 3, A.size)
        a[:, A] = _loguni(rng, -3, 3, A.size)
        b[:, A] = a[:, A] * 1e-14
        Vi[:, B] = 0.0
        j = rng.integers(0, m, B.size)
        Vi[j, B] = _loguni(rng, -3, 0, B.size)
        bmin = _loguni(rng, -3, 3, B.size)
        b[:, B] = bmin * (1 + _loguni(rng, -3, 1, (m, B.size)))
        b[j, B] = bmin
        a[:, B] = bmin * 1e-14
        out.append({"m": m, "V": Vi, "a": a, "b": b, "p": p, "q": q, "kind": kind})
    return out


def _check_s3_11_with(s11, lam1, lam2, ctx: Context) -> Result:
    """(s3_11) with the given lambdas."""
    groups = []
    for g in _lemma4_groups(ctx, None, ctx.samples):
        m, Vi = g["m"], g["V"]
        th1, th2 = g["a"][0], g["b"][0]  # theta is one constant for all axes
        per = Vi.shape[1]
        cross = np.where(g["kind"] == 0, _signed(ctx.rng, -3, 3, per), 0.0)
        lhs = cross - th1 * (Vi ** g["p"]).sum(0) - th2 * (Vi ** g["q"]).sum(0)  # (s3_112) summed over i
        groups.append({"cross": cross, "V1": Vi.sum(0), "n": np.full(per, float(m)), "theta1": th1,
                       "theta2": th2, "p": g["p"], "q": g["q"], "_lhs": lhs, "_tight": g["kind"] > 0})
    s = _concat(groups)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    rhs = _ev(s11.subs({L1: lam1, L2: lam2}), s)
    return _ineq_result(lhs, rhs, s, method="(s3_112) summed over n = 1..6 axes <= (s3_11) with (s3_1111)",
                        tight=tight, tight_desc="Lemma 4's equality cases: equal V1_i (p_c), one V1_i (q_c)")


def check_s3_11(printed, ctx: Context) -> Result:
    """(s3_112) summed over the axes <= (s3_11) with (s3_1111)'s lambdas: valid and sharp (Lemma 4)."""
    return _check_s3_11_with(printed, PRINTED_S3_1111["lambda1"], PRINTED_S3_1111["lambda2"], ctx)


def check_s3_1111(which: str):
    """(s3_1111): (s3_11) with this lambda holds and is attained where Lemma 4 is an equality."""
    def check(printed, ctx: Context) -> Result:
        lam = dict(PRINTED_S3_1111, **{which: printed})
        return _check_s3_11_with(printed_s3_11(), lam["lambda1"], lam["lambda2"], ctx)
    return check


def _combo_samples(ctx: Context, m: int, names) -> tuple:
    """Samples for ``-sum_k lp_k V_k^p - sum_k lq_k V_k^q <= -a V^p - b V^q`` (V = sum V_k), see _lemma4_groups."""
    (g,) = _lemma4_groups(ctx, m, ctx.samples)
    s = {"p": g["p"], "q": g["q"], "V": g["V"].sum(0), "sigma": np.zeros(g["p"].size)}
    for k, (vn, lp, lq) in enumerate(names):
        s[vn], s[lp], s[lq] = g["V"][k], g["a"][k], g["b"][k]
    return s, g["kind"] > 0


_PARTS2 = (("V1", "lambda1", "lambda2"), ("V2", "lambda3", "lambda4"))
_PARTS3 = _PARTS2 + (("V3", "lambda5", "lambda6"),)


def _combo_check(lhs_expr, rhs_expr, ctx: Context, parts, *, method: str) -> Result:
    """``lhs <= rhs`` on :func:`_combo_samples`, sharp on Lemma 4's equality cases."""
    s, tight = _combo_samples(ctx, len(parts), parts)
    return _ineq_result(_ev(lhs_expr, s), _ev(rhs_expr, s), s, method=method, tight=tight,
                        tight_desc="Lemma 4's equality cases: equal V_k and lambdas (p_c), "
                                   "one V_k with the min lambda (q_c)")


def check_s3_18_line1(printed, ctx: Context) -> Result:
    """(s3_18) first line = (s3_11) + (s3_16) (the cross terms cancel)."""
    return _identity(printed_s3_11() + printed_s3_16_final(), printed, ctx,
                     method="(s3_11) + (s3_16): the cross terms cancel")


def check_s3_18_line2(printed, ctx: Context) -> Result:
    """(s3_18) second line from the first by Lemma 4 (n = 2) with (s3_19)'s v1, v2."""
    rhs = printed.subs({NU1: PRINTED_S3_19["v1"], NU2: PRINTED_S3_19["v2"]})
    return _combo_check(printed_s3_18_line1(), rhs, ctx, _PARTS2,
                        method="first line of (s3_18) <= second, V = V1 + V2, v1, v2 of (s3_19)")


def check_s3_19(which: str):
    """(s3_19): (s3_18)'s second bound with this constant holds and is sharp."""
    def check(printed, ctx: Context) -> Result:
        v = dict(PRINTED_S3_19, **{which: printed})
        rhs = printed_s3_18_line2().subs({NU1: v["v1"], NU2: v["v2"]})
        return _combo_check(printed_s3_18_line1(), rhs, ctx, _PARTS2,
                            method=f"(s3_18) second inequality with {which} as printed")
    return check


def check_s3_38(which: str):
    """(s3_38): the Lemma 4 step of (s3_37) (n = 3) with this constant holds and is sharp."""
    def check(printed, ctx: Context) -> Result:
        c = dict(PRINTED_S3_38, **{which: printed})
        rhs = printed_s3_37_line2().subs({AL_C: c["alpha"], BE_C: c["beta"], SIGMA: 0})
        return _combo_check(printed_s3_37_line1(), rhs, ctx, _PARTS3,
                            method=f"(s3_37) Lemma 4 step (n = 3) with {which} as printed, V = V1 + V2 + V3")
    return check


# ----------------------------------------------------------------------------- (s3_13)-(s3_17): the robot

@lru_cache(maxsize=1)
def _plant_functions() -> dict:
    """CasADi functions of Section IV's arm (Christoffel C): Cartesian terms of (eq4) and the true V2dot.

    ``V2dot`` is d/dt (1/2 z2^T M_x(q) z2) by AD (``jtimes``) along the joint-space dynamics (eq1) with
    ``tau = J^T (u + f_e)`` -- independent of (eq3)/(eq4), so it also checks the Cartesian transform.
    """
    import casadi as ca

    from fxtsym import plant

    m = plant.export_plant_model(plant.paper_arm())
    cart = m.cartesian()
    q, dq = m.q, m.dq
    z2, da, u, fe = (ca.SX.sym(n, 2) for n in ("z2", "dalpha", "u", "f_e"))
    Mx, Cx, Gx, Fx = cart["Mx"], cart["Cx"], cart["Gx"], cart["Fx"]
    alpha = m.J @ dq - z2                                          # (s3_1), (eq2)
    ddq = ca.solve(m.M, m.J.T @ (u + fe) - m.C @ dq - m.G - m.F)    # (eq1)
    dz2 = m.J @ ddq + m.Jdot @ dq - da
    V2 = 0.5 * ca.dot(z2, Mx @ z2)                                 # (s3_12)
    V2dot = ca.jtimes(V2, ca.vertcat(q, z2), ca.vertcat(dq, dz2))
    dMx = ca.jtimes(Mx, q, dq)
    # Section IV's C as printed, for the Property 2 note
    pr = plant.paper_two_link_printed()
    sym = plant.planar_arm_sympy(2)
    arm = m.arm
    sub = {sym["g"]: arm.gravity}
    sub.update({sym["q"][i]: q[i] for i in range(2)})
    sub.update({sym["dq"][i]: dq[i] for i in range(2)})
    sub.update({sym["m"][i]: arm.masses[i] for i in range(2)})
    sub.update({sym["l"][i]: arm.lengths[i] for i in range(2)})
    Cp = ca.vertcat(*[ca.horzcat(*[blf.sympy_to_casadi(pr["C"][i, j], sub) for j in range(2)]) for i in range(2)])
    Ji = ca.inv(m.J)
    Cxp = Ji.T @ (Cp - m.M @ Ji @ m.Jdot) @ Ji
    f = {
        "terms": ca.Function("terms", [q, dq, z2, da], [Gx, Fx, Mx @ da, Cx @ alpha, ca.reshape(Mx, 4, 1),
                                                         ca.reshape(m.M, 4, 1)]),
        "vdot": ca.Function("vdot", [q, dq, z2, da, u, fe], [V2dot, Mx @ dz2, Cx @ z2]),
        "skew": ca.Function("skew", [q, dq, z2], [ca.dot(z2, (dMx - 2 * Cx) @ z2), ca.dot(z2, (dMx - 2 * Cxp) @ z2),
                                                  ca.dot(z2, dMx @ z2)]),
        "mx_at": ca.Function("mx_at", [q], [ca.reshape(ca.substitute(Mx, dq, ca.DM.zeros(2)), 4, 1), m.fk]),
    }
    return f


def _call(fn, *args) -> list:
    """Evaluate a CasADi function column-wise over samples (``map``)."""
    n = args[0].shape[1]
    return [np.asarray(o, float) for o in fn.map(n)(*args)]


def _joint_samples(ctx: Context, n: int) -> dict:
    """q with |sin q2| log-uniform down to 1e-3 (towards the singular J, where M_x blows up), dq, z2, ..."""
    rng = ctx.rng
    d = _loguni(rng, -3, np.log10(np.pi / 2), n)
    q2 = rng.choice([-1.0, 1.0], n) * np.where(rng.random(n) < 0.5, d, np.pi - d)
    return {"q": np.vstack([rng.uniform(-np.pi, np.pi, n), q2]), "dq": _signed(rng, -1, 1, (2, n)),
            "z2": _signed(rng, -3, 1, (2, n)), "dalpha": _signed(rng, -2, 2, (2, n)),
            "u": _signed(rng, -2, 2, (2, n)), "f_e": _signed(rng, -2, 2, (2, n))}


def _axis_dict(b: dict, i: int, extra: dict) -> dict:
    """Axis ``i`` of per-axis arrays as a flat sample dict."""
    out = {k: b[k][i] for k in ("z1", "x_r", "k_c")}
    out.update({k: (v[i] if np.ndim(v) == 2 else v) for k, v in extra.items()})
    return out


def _plant_v2dot_check(printed_terms, ctx: Context, *, closed_loop: bool, method: str, note="") -> Result:
    """Sum over the two axes of a per-axis summand vs the true V2dot of the arm."""
    f = _plant_functions()
    n = ctx.samples
    j = _joint_samples(ctx, n)
    b = _blf_axes(ctx, n, 2)
    rng = ctx.rng
    gains = {"k1": _loguni(rng, -2, 2, (2, n)), "k2": _loguni(rng, -2, 3, (2, n)), "k3": _loguni(rng, -2, 3, (2, n))}
    p, q = _exponents(rng, n)
    Gx, Fx, MDA_, CA_, _, _ = _call(f["terms"], j["q"], j["dq"], j["z2"], j["dalpha"])
    axes = [_axis_dict(b, i, dict(gains, z2=j["z2"], f_e=j["f_e"], Gx=Gx, Fx=Fx, Mx_dalpha=MDA_, Cx_alpha=CA_,
                                  p=p, q=q)) for i in range(2)]
    u = np.vstack([_ev(printed_s3_14(), a) for a in axes]) if closed_loop else j["u"]
    V2dot, MZD_, CZ_ = _call(f["vdot"], j["q"], j["dq"], j["z2"], j["dalpha"], u, j["f_e"])
    for i, a in enumerate(axes):
        a.update(u=u[i], Mx_dz2=MZD_[i], Cx_z2=CZ_[i])
    a_val = sum(_ev(printed_terms, a) for a in axes)
    ref = V2dot.reshape(-1)
    scale = sum(np.abs(j["z2"][i]) * (np.abs(u[i]) + np.abs(j["f_e"][i]) + np.abs(Gx[i]) + np.abs(Fx[i])
                                      + np.abs(MDA_[i]) + np.abs(CA_[i]) + np.abs(MZD_[i]) + np.abs(CZ_[i]))
                for i in range(2))
    s = {"q1": j["q"][0], "q2": j["q"][1], "dq1": j["dq"][0], "dq2": j["dq"][1], "z2_1": j["z2"][0],
         "z2_2": j["z2"][1]}
    return _equal_result(a_val, ref, s, method=f"{method}; {n} samples of the Section IV arm", scale=scale,
                         note=note)


def check_s3_13_skew(printed, ctx: Context) -> Result:
    """(s3_13) middle form against the AD derivative of V2 (needs Property 2, Christoffel C)."""
    f = _plant_functions()
    j = _joint_samples(ctx, min(ctx.samples, 5000))
    sk, skp, ref = (o.reshape(-1) for o in _call(f["skew"], j["q"], j["dq"], j["z2"]))
    rel = np.abs(sk) / np.maximum(np.abs(ref), 1e-300)
    relp = np.abs(skp) / np.maximum(np.abs(ref), 1e-300)
    note = (f"Property 2 with the Christoffel C: max |z2^T(dMx/dt - 2Cx)z2| / |z2^T dMx/dt z2| = {rel.max():.2g}; "
            f"with Section IV's printed C it is {relp.max():.3g} (median {np.median(relp):.3g}): "
            "Property 2, hence this step, fails for the printed C")
    return _plant_v2dot_check(printed, ctx, closed_loop=False, note=note,
                              method="z2^T(M_x z2dot + C_x z2) vs d/dt(1/2 z2^T M_x z2) by AD along (eq1)")


def check_s3_13(printed, ctx: Context) -> Result:
    """(s3_13) final form against the AD derivative of V2 along the joint-space dynamics (eq1)."""
    return _plant_v2dot_check(printed, ctx, closed_loop=False,
                              method="z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha) vs d/dt(1/2 z2^T M_x z2) "
                                     "by AD along (eq1) with tau = J^T(u + f_e), arbitrary u")


def check_s3_15_line1(printed, ctx: Context) -> Result:
    """(s3_15) first line against the arm's V2dot under the controller (s3_14)."""
    return _plant_v2dot_check(printed, ctx, closed_loop=True,
                              method="true V2dot of the arm under u of (s3_14) vs first line of (s3_15)")


def _half_q_note() -> str:
    """For q_c < 1/2 the fixed-time terms z^{2q_c-1} are unbounded at 0 (the paper only asks 0 < q_c < 1)."""
    z = np.array([1e-3, 1e-6, 1e-9])
    val = np.abs(z) ** (2 * 0.3 - 1)
    return ("for q_c < 1/2 the term z2^{2q_c-1} of (s3_14)/(s3_32) (and z1^{2q_c-1} of (s3_9)) is unbounded at 0: "
            f"q_c = 0.3 gives |z|^(-0.4) = {val[0]:.3g}, {val[1]:.3g}, {val[2]:.3g} at |z| = 1e-3, 1e-6, 1e-9 "
            "(the paper only requires 0 < q_c < 1; Lemma 6, used for (s3_22), requires q_c > 1/2)")


def check_s3_14(printed, ctx: Context) -> Result:
    """(s3_14) substituted into (s3_13) must give the first line of (s3_15) (symbolic)."""
    return _identity(printed_s3_13().subs(U, printed), printed_s3_15_line1(), ctx, note=_half_q_note(),
                     method="(s3_14) into (s3_13) gives the first line of (s3_15)",
                     sampler=lambda c, n: dict(_axis_samples(c, n), **{k: _signed(c.rng, -2, 2, n) for k in
                                                                      ("Gx", "Fx", "Mx_dalpha", "Cx_alpha", "f_e")},
                                               **{k: _loguni(c.rng, -2, 2, n) for k in ("k1", "k2", "k3")}))


def _s3_15_groups(ctx: Context) -> dict:
    """Per-axis samples for (s3_15), n = 1..4 axes, aggregated; kinds 1, 2 are Lemma 4's equality cases."""
    rng = ctx.rng
    counts = (1, 2, 3, 4)
    per = -(-ctx.samples // len(counts))
    groups = []
    line1 = printed_s3_15_line1()
    for m in counts:
        b = _blf_axes(ctx, per, m)
        z2 = _signed(rng, -3, 2, (m, per))
        k1, k2, k3 = _loguni(rng, -8, 2, (m, per)), _loguni(rng, -2, 3, (m, per)), _loguni(rng, -2, 3, (m, per))
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = np.flatnonzero(kind == 1), np.flatnonzero(kind == 2)
        b["z1"][:, kind > 0] = 0.0
        z2[:, A] = rng.choice([-1.0, 1.0], (m, A.size)) * _loguni(rng, 0, 2, A.size)
        k2[:, A] = _loguni(rng, -2, 3, A.size)
        k3[:, A] = k2[:, A] * 1e-14
        k1[:, A] = k2[:, A] * 1e-14
        z2[:, B] = 1e-200  # not 0: z2^{2q_c-1} is unbounded at 0 for q_c < 1/2 (see s3_14)
        jj = rng.integers(0, m, B.size)
        z2[jj, B] = _signed(rng, -3, 0, B.size)
        k3[:, B] = _loguni(rng, -2, 3, B.size)
        k2[:, B] = k3[:, B] * 1e-14
        k1[:, B] = k3[:, B] * 1e-14
        lhs = sum(_ev(line1, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i], "k1": k1[i],
                              "k2": k2[i], "k3": k3[i], "p": p, "q": q}) for i in range(m))
        cross = sum(_ev(CROSS_I, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i]})
                    for i in range(m))
        groups.append({"cross": cross, "z2tz2": (z2**2).sum(0), "lmin_k2": k2.min(0), "lmin_k3": k3.min(0),
                       "n": np.full(per, float(m)), "p": p, "q": q, "_lhs": lhs, "_tight": kind > 0})
    return _concat(groups)


def check_s3_15(printed, ctx: Context) -> Result:
    """(s3_15): first line <= bound (Lemmas 4, 8), sharp where Lemma 4 is an equality and k1 -> 0."""
    s = _s3_15_groups(ctx)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    return _ineq_result(lhs, _ev(printed, s), s, method="first line of (s3_15) <= its bound, n = 1..4 axes, "
                        "diagonal gains", tight=tight,
                        tight_desc="k1 -> 0, z1 = 0 and Lemma 4's equality cases (equal |z2_i|, one z2_i)")


def _s3_16_samples(ctx: Context) -> dict:
    """Arm samples for (s3_16)/(s3_17): M(q), M_x(q), their top eigenvectors; kinds 1/2: z2 along them."""
    f = _plant_functions()
    rng = ctx.rng
    n = ctx.samples
    j = _joint_samples(ctx, n)
    _, _, _, _, mx, mj = _call(f["terms"], j["q"], j["dq"], j["z2"], j["dalpha"])
    Mx = mx.T.reshape(n, 2, 2)
    Mj = mj.T.reshape(n, 2, 2)
    Mx = 0.5 * (Mx + Mx.transpose(0, 2, 1))
    ex, vx = np.linalg.eigh(Mx)
    ej, vj = np.linalg.eigh(Mj)
    z2 = j["z2"].T.copy()
    kind = rng.choice(3, n, p=[0.6, 0.2, 0.2])
    c = _signed(rng, -3, 1, n)
    z2[kind == 1] = (vx[:, :, 1] * c[:, None])[kind == 1]
    z2[kind == 2] = (vj[:, :, 1] * c[:, None])[kind == 2]
    b = _blf_axes(ctx, n, 2)
    b["z1"][:, kind > 0] = 0.0
    cross = sum(_ev(CROSS_I, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[:, i]})
                for i in range(2))
    k2, k3 = _loguni(rng, -2, 3, (2, n)), _loguni(rng, -2, 3, (2, n))
    p, q = _exponents(rng, n)
    return {"cross": cross, "z2tz2": (z2**2).sum(1), "lmin_k2": k2.min(0), "lmin_k3": k3.min(0),
            "n": np.full(n, 2.0), "p": p, "q": q, "V2": 0.5 * np.einsum("ni,nij,nj->n", z2, Mx, z2),
            "lmax_Mx": ex[:, 1], "lmax_Mj": ej[:, 1], "qf_Mx": np.einsum("ni,nij,nj->n", z2, Mx, z2),
            "qf_Mj": np.einsum("ni,nij,nj->n", z2, Mj, z2), "q1": j["q"][0], "q2": j["q"][1], "kind": kind}


_READINGS = {"Mx": ("lmax_Mx", "qf_Mx", 1), "joint": ("lmax_Mj", "qf_Mj", 2)}
_COND_MX = ("M in (s3_16)/(s3_17) read as the Cartesian inertia M_x of V2 = 1/2 z2^T M_x z2 (s3_12), "
            "lambda_max(M_x) at the current state (joint-space M(q), the paper's M elsewhere, fails)")


def _lmax_note() -> str:
    """lambda_max(M_x) near the singular configuration inside Section IV's constraint box."""
    f = _plant_functions()
    c = 1.0 / 600.0  # |x| = 0.6 |cos(q2/2)| = 1e-3 for l1 = l2 = 0.3
    qq = np.array([[0.0], [2 * np.arccos(c)]])
    mx, fk = (np.asarray(o, float) for o in f["mx_at"](qq))
    lm = np.linalg.eigvalsh(mx.reshape(2, 2).T).max()
    return (f"lambda_max(M_x) = {lm:.3g} at |x| = {np.linalg.norm(fk):.1g} (q2 -> pi, singular J); the Section IV box "
            "|x_i| <= k_c_i contains x = 0, so a constant lambda_3, lambda_4 over it is 0")


def check_s3_16(printed, ctx: Context) -> Result:
    """(s3_16) with M := M_x and M := joint-space M(q) (Lemma 8, and the '=' with V2 of (s3_12))."""
    s = _s3_16_samples(ctx)
    lhs = _ev(printed_s3_15(), s)
    final = printed_s3_16_final().subs({L3: PRINTED_S3_17["lambda3"], L4: PRINTED_S3_17["lambda4"]})
    out = {}
    for name, (lm, qf, k) in _READINGS.items():
        r = dict(s, lmax_M=s[lm], z2tMz2=s[qf])
        rhs1, rhs2 = _ev(printed, r), _ev(final, r)
        lemma8 = _ineq_result(lhs, rhs1, r, method=f"(s3_15) <= (s3_16) lines 1-2, M := {name}",
                              tight=s["kind"] == k, tight_desc=f"z2 along the top eigenvector of {name}")
        final_ok = _ineq_result(lhs, rhs2, r, method=f"(s3_15) <= (s3_16) last line, M := {name}",
                                tight=s["kind"] == 1, tight_desc="z2 along the top eigenvector of M_x")
        same = _equal_result(rhs1, rhs2, r, method=f"(s3_16) '=' with V2 of (s3_12), M := {name}",
                             scale=np.abs(rhs1) + np.abs(rhs2))
        out[name] = _first_failure([lemma8, final_ok, same], method=lemma8.method)
    return _conditional(out["Mx"], out["joint"], condition=_COND_MX, note=_lmax_note())


def check_s3_17(which: str):
    """(s3_17): (s3_16)'s final bound with this lambda, for both readings of M."""
    def check(printed, ctx: Context) -> Result:
        s = _s3_16_samples(ctx)
        lhs = _ev(printed_s3_15(), s)
        lam = dict(PRINTED_S3_17, **{which: printed})
        final = printed_s3_16_final().subs({L3: lam["lambda3"], L4: lam["lambda4"]})
        out = {}
        for name, (lm, qf, _k) in _READINGS.items():
            r = dict(s, lmax_M=s[lm], z2tMz2=s[qf])
            out[name] = _ineq_result(lhs, _ev(final, r), r, tight=s["kind"] == 1,
                                     method=f"(s3_15) <= -cross - lambda3 V2^p - lambda4 V2^q, M := {name}",
                                     tight_desc="z2 along the top eigenvector of M_x")
        return _conditional(out["Mx"], out["joint"], condition=_COND_MX)
    return check


# ----------------------------------------------------------------------------- (s3_18)-(s3_21): NN approximation

def check_s3_20(printed, ctx: Context) -> Result:
    """D of (s3_20): (s3_32) with ideal weights (W^ = W, W^T S = D - eps) must be (s3_14)'s u plus eps."""
    u32 = printed_s3_32(Z2).subs(WHS, printed - EPS)
    return _identity(u32, printed_s3_14() + EPS, ctx,
                     method="(s3_32) with z := z2, W^ = W and W^T S = D - eps vs (s3_14) + eps",
                     note="the NN law with ideal weights is the model-based law plus the approximation error eps; "
                          "hence V2dot gets + z2^T eps (see s3_33)")


def check_s3_21(printed, ctx: Context) -> Result:
    """(s3_21) as the rows of (s3_20)'s W^T S, with W as defined in the text vs W = blockdiag(W_i)."""
    rng = ctx.rng
    nn, l = 2, 3
    size = min(ctx.samples, 20000)
    Wi, Si, eps = _signed(rng, -2, 2, (size, nn, l)), rng.uniform(0, 1, (size, nn, l)), _signed(rng, -3, 0, (size, nn))
    S = Si.reshape(size, nn * l)
    rows = np.zeros((size, nn, nn * l))  # W = diag[W_1^T, ..., W_n^T] in R^{n x nl}, as printed
    cols = np.zeros((size, nn * l, nn))  # W = blockdiag(W_1, ..., W_n) in R^{nl x n}
    for i in range(nn):
        rows[:, i, i * l:(i + 1) * l] = Wi[:, i]
        cols[:, i * l:(i + 1) * l, i] = Wi[:, i]
    per_axis = np.stack([_ev(printed, {**{f"w_{j + 1}": Wi[:, i, j] for j in range(l)},
                                       **{f"s_{j + 1}": Si[:, i, j] for j in range(l)}, "eps": eps[:, i]})
                         for i in range(nn)], axis=1)
    s = {"sample": np.arange(size, dtype=float)}
    compact = np.einsum("nki,nk->ni", cols, S) + eps
    under = _equal_result(per_axis.reshape(-1), compact.reshape(-1), {"entry": np.arange(2 * size, dtype=float)},
                          method=f"(s3_21) vs rows of W^T S + eps, W = blockdiag(W_i) in R^(nl x n); {size} samples")
    try:
        np.matmul(rows.transpose(0, 2, 1), S[:, :, None])
        without = _equal_result(per_axis.reshape(-1), np.full(2 * size, np.nan), s, method="as printed")
    except ValueError as exc:
        without = Result("fail", "W^T S with W = diag[W_1^T, ..., W_n^T] in R^(n x nl) as printed", None, None,
                         {"n": nn, "l": l}, note=f"W^T S is undefined: ({nn * l} x {nn})(({nn * l}) x 1): {exc}; "
                                                 "W S would be the vector of W_i^T S_i")
    del s
    return _conditional(under, without, condition="W read as blockdiag(W_1, ..., W_n) in R^(nl x n) "
                                                  "(as printed, W in R^(n x nl) and W^T S does not exist)")


def _nn_samples(ctx: Context) -> dict:
    """Samples of the NN closed loop for (s3_33)/(s3_36): n = 1..3 axes, random SPD M_x, |eps_i| <= eps_bar_i.

    kind 1 (n = 1): z1 = 0, W^ = W, eps = z2, eps_bar = |z2| (Young's and Lemma 4's/8's equality cases);
    kind 2 (n = 1): z1 = 0, W^ = W, eps = 0, k1 -> 0.
    """
    rng = ctx.rng
    counts = (1, 2, 3)
    per = -(-ctx.samples // len(counts))
    # (s3_13) with u of (s3_32) (z := z2) and -G_x - F_x - M_x alphadot - C_x alpha = D = W^T S + eps (s3_20)
    true_e = printed_s3_13().subs(U, printed_s3_32(Z2)).subs(GX, -(WS + EPS) - FX - MDA - CA)
    groups = []
    for m in counts:
        b = _blf_axes(ctx, per, m)
        z2 = _signed(rng, -3, 1, (m, per))
        k1, k2, k3 = _loguni(rng, -2, 2, (m, per)), _loguni(rng, -2, 3, (m, per)), _loguni(rng, -2, 3, (m, per))
        ws, whs = _signed(rng, -2, 2, (m, per)), _signed(rng, -2, 2, (m, per))
        ebar = _loguni(rng, -3, 1, (m, per))
        eps = ebar * np.where(rng.random((m, per)) < 0.2, rng.choice([-1.0, 1.0], (m, per)),
                              rng.uniform(-1, 1, (m, per)))
        p, q = _exponents(rng, per)
        lam = _loguni(rng, -2, 3, (per, m))
        Qm, _ = np.linalg.qr(rng.standard_normal((per, m, m)))
        Mx = np.einsum("nij,nj,nkj->nik", Qm, lam, Qm)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2]) if m == 1 else np.zeros(per, int)
        t = kind > 0
        b["z1"][:, t] = 0.0
        whs[:, t] = ws[:, t]
        k1_ = kind == 1
        eps[:, k1_] = z2[:, k1_]
        ebar[:, k1_] = np.abs(z2[:, k1_])
        k2_ = kind == 2
        eps[:, k2_] = 0.0
        k1[:, k2_] = 1e-14 * np.minimum(k2[:, k2_], k3[:, k2_])
        axes = [{"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i], "k1": k1[i], "k2": k2[i],
                 "k3": k3[i], "W_S": ws[i], "What_S": whs[i], "eps": eps[i], "p": p, "q": q} for i in range(m)]
        groups.append({
            "_lhs": sum(_ev(true_e, a) for a in axes), "kind": kind.astype(float),
            "cross": sum(_ev(CROSS_I, a) for a in axes),
            "z2tWtS": (z2 * (ws - whs)).sum(0), "z2teps": (z2 * eps).sum(0),
            "V2": 0.5 * np.einsum("in,nij,jn->n", z2, Mx, z2), "lmax_M": lam.max(1), "lmin_k2": k2.min(0),
            "lmin_k3": k3.min(0), "n": np.full(per, float(m)), "z2tz2": (z2**2).sum(0),
            "z2tk1z2": (k1 * z2**2).sum(0), "ebar2": (ebar**2).sum(0), "p": p, "q": q})
    return _concat(groups)


_LAM34 = {L3: PRINTED_S3_17["lambda3"], L4: PRINTED_S3_17["lambda4"]}


def check_s3_33(printed, ctx: Context) -> Result:
    """(s3_33) against V2dot of the NN loop ((s3_13), (s3_32) with z := z2, (s3_20))."""
    s = _nn_samples(ctx)
    lhs, kind = s.pop("_lhs"), s.pop("kind")
    method = ("V2dot of the NN loop ((s3_13) with (s3_32), z := z2, and D = W^T S + eps) <= (s3_33), "
              "lambda3/4 with M := M_x")
    res = _ineq_result(lhs, _ev(printed.subs(_LAM34), s), s, method=method, tight=kind == 2,
                       tight_desc="n = 1, z1 = 0, W^ = W, eps = 0, k1 -> 0")
    if res.status == "fail":
        ok = _ineq_result(lhs, _ev(printed_s3_33(+1).subs(_LAM34), s), s, method=method, tight=kind == 2,
                          tight_desc="n = 1, z1 = 0, W^ = W, eps = 0, k1 -> 0")
        res.corrected = (r"\dot V_2\le z_2^T\tilde W^TS-\sum_i\frac{z_{1_i}z_{2_i}k_{c_i}^2}{k_{c_i}^2-\eta_{1_i}^2}"
                         r"-\lambda_3V_2^{p_c}-\lambda_4V_2^{q_c}+z_2^T\epsilon")
        res.note = (f"with D = W^T S + eps the loop has + z2^T eps; corrected form re-checked: {ok.status}; "
                    "harmless after (s3_35), which bounds +z2^T eps as well; the dropped -z2^T k1 z2 is "
                    "needed again in (s3_36)")
    return res


def check_s3_35(printed, ctx: Context) -> Result:
    """(s3_35): Young's inequality (Lemma 7, a = b = 2) under Assumption 1."""
    rng = ctx.rng
    groups = []
    for m in (1, 2, 3, 4):
        per = -(-ctx.samples // 4)
        z2 = _signed(rng, -3, 2, (m, per))
        ebar = _loguni(rng, -3, 2, (m, per))
        eps = ebar * np.where(rng.random((m, per)) < 0.2, rng.choice([-1.0, 1.0], (m, per)),
                              rng.uniform(-1, 1, (m, per)))
        tight = rng.random(per) < 0.2
        eps[:, tight] = -z2[:, tight]
        ebar[:, tight] = np.abs(z2[:, tight])
        groups.append({"_lhs": -(z2 * eps).sum(0), "_plus": (z2 * eps).sum(0), "_tight": tight.astype(float),
                       "z2tz2": (z2**2).sum(0), "ebar2": (ebar**2).sum(0), "n": np.full(per, float(m))})
    s = _concat(groups)
    lhs, plus, tight = s.pop("_lhs"), s.pop("_plus"), s.pop("_tight") > 0
    rhs = _ev(printed, s)
    res = _ineq_result(lhs, rhs, s, method="-z2^T eps <= (s3_35), |eps_i| <= eps_bar_i (Assumption 1)", tight=tight,
                       tight_desc="eps = -z2, |eps_i| = eps_bar_i (Young's equality case)")
    both = inequality(plus, rhs, s)
    res.note += f"; the same bound holds for +z2^T eps (worst rel violation {both.max_rel:.1g})"
    return res


def check_s3_36(printed, ctx: Context) -> Result:
    """(s3_36) against V2dot of the NN loop, sharp at Young's and Lemma 4/8's equality cases."""
    s = _nn_samples(ctx)
    lhs, kind = s.pop("_lhs"), s.pop("kind")
    return _ineq_result(lhs, _ev(printed.subs(_LAM34), s), s, tight=kind == 1,
                        method="V2dot of the NN loop (s3_13)+(s3_32) (z := z2, D = W^T S + eps) <= (s3_36), "
                               "lambda3/4 with M := M_x",
                        tight_desc="n = 1, z1 = 0, W^ = W, eps = z2, eps_bar = |z2|",
                        note="holds directly from V2dot; it does not follow from (s3_33) as printed "
                             "(which dropped -z2^T k1 z2 and has -z2^T eps)")


# ----------------------------------------------------------------------------- (s3_22)-(s3_31): V3

def _w_samples(ctx: Context, n: int, *, q_range=(0.05, 0.95)) -> dict:
    """(i, j)-component samples: W, W^ real (log-uniform magnitudes, both signs), S in (0, 1], gains, exponents."""
    rng = ctx.rng
    w, wh = _signed(rng, -3, 2, n), _signed(rng, -3, 2, n)
    near = rng.random(n) < 0.25
    wh[near] = w[near] * rng.uniform(-2, 2, near.sum())
    p, q = _exponents(rng, n, q_range)
    integer = rng.random(n) < 0.3
    p = np.where(integer, rng.integers(2, 5, n).astype(float), p)  # 2p-1 odd integers (Lemma 5's hypothesis)
    return {"w": w, "w_hat": wh, "s": rng.uniform(1e-6, 1.0, n), "z2": _signed(rng, -3, 1, n),
            "k4": _loguni(rng, -3, 1, n), "k5": _loguni(rng, -3, 1, n), "p": p, "q": q}


def _w_samples_n12(ctx: Context, n: int) -> dict:
    """:func:`_w_samples` with arbitrary Lemma 3 constants n1, n2 (for identities in them)."""
    return dict(_w_samples(ctx, n), n1=_loguni(ctx.rng, -2, 0, n), n2=_loguni(ctx.rng, -3, 0, n))


def check_s3_24(printed, ctx: Context) -> Result:
    """(s3_24), all three lines, against SymPy's d/dt (1/2 W~^2) along (s3_22) with W constant."""
    ref = sp.diff((W - WH) ** 2 / 2, WH) * printed_s3_22()  # W constant: dV3/dt = dV3/dW^ * dW^/dt
    l1, l2 = printed_s3_24_lines()
    parts = [_identity(x, ref, ctx, method=f"(s3_24) line {k} vs SymPy d/dt(1/2 W~^2) along (s3_22)",
                       sampler=lambda c, n: _w_samples(c, n)) for k, x in ((1, l1), (2, l2), (3, printed))]
    return _first_failure(parts, method=parts[-1].method,
                          note="W^^{2p-1} etc. as sign(W^)|W^|^r (Remark 3) = the real odd-ratio power")


@lru_cache(maxsize=1)
def lemma3_threshold() -> float:
    """Smallest q_c in (1/2, 1) from which (s3_25) with n1, n2 of q_c (as printed) holds for all W, W^.

    Both sides are homogeneous of degree 2q_c in (W, W^) and odd-symmetric, so W = 1 and a scan of t = W^
    suffice; bisection on q_c of max_t (lhs - rhs).
    """
    from scipy.optimize import brentq

    t = np.concatenate([-np.logspace(-12, 4, 30000)[::-1], [0.0], np.logspace(-12, 4, 30000)])

    def worst(q):
        lhs = (1 - t) * np.sign(t) * np.abs(t) ** (2 * q - 1)
        rhs = lemma3_n1(q) - lemma3_n2(q) * np.abs(1 - t) ** (2 * q)
        return float((lhs - rhs).max())

    return float(brentq(worst, 0.5 + 1e-9, 0.75, xtol=1e-10))


def check_s3_25(printed, ctx: Context) -> Result:
    """(s3_25) with n1, n2 of q_c (as printed) and of 2q_c-1; conditional on q_c >= threshold."""
    s = _w_samples(ctx, ctx.samples, q_range=(0.5, 1.0))
    rng = ctx.rng
    qs = lemma3_threshold()
    near = rng.random(s["q"].size) < 0.2  # around the worst ratio W^/W ~ 0.02-0.05 for q_c near 1/2
    s["q"][near] = rng.uniform(0.5, qs, near.sum())
    s["w_hat"][near] = s["w"][near] * rng.uniform(0.001, 0.08, near.sum())
    lhs = (s["w"] - s["w_hat"]) * np.sign(s["w_hat"]) * np.abs(s["w_hat"]) ** (2 * s["q"] - 1)
    res = {}
    for name, arg in (("q_c", s["q"]), ("2q_c-1", 2 * s["q"] - 1)):
        ss = dict(s, n1=lemma3_n1(arg), n2=lemma3_n2(arg))
        res[name] = (_ev(printed, ss), ss)
    rhs, ss = res["q_c"]
    ok = s["q"] >= qs
    sub = lambda m: {k: v[m] for k, v in ss.items()}  # noqa: E731
    under = _ineq_result(lhs[ok], rhs[ok], sub(ok), method="(s3_25), n1, n2 of q_c (Lemma 3 as printed)")
    without = _ineq_result(lhs[~ok], rhs[~ok], sub(~ok), method="(s3_25), n1, n2 of q_c, q_c < threshold",
                           corrected="n_1, n_2 evaluated at 2q_c-1 (Lemma 3 applied with exponent 2q_c-1)")
    rhs_b, sb = res["2q_c-1"]
    alt = _ineq_result(lhs, rhs_b, sb, method="")
    return _conditional(under, without,
                        condition=f"q_c >= {qs:.5f} (threshold by bisection; the paper's q_c = 99/101 satisfies it)",
                        note=(f"with n1, n2 evaluated at 2q_c-1 (Lemma 3 applied with its own exponent) it holds "
                              f"for all 1/2 < q_c < 1: {alt.status} on {lhs.size} samples; not sharp (Lemma 3 is not)"))


def check_s3_26(printed, ctx: Context) -> Result:
    """(s3_26) (Lemma 5 with exponent 2p_c-1): conditional on W > 0, W^ >= 0."""
    s = _w_samples(ctx, ctx.samples)
    rng = ctx.rng
    tight = rng.random(s["w"].size) < 0.15  # W -> 0+ with W^ > 0: Lemma 5's equality limit
    s["w_hat"][tight] = _loguni(rng, -2, 2, tight.sum())
    s["w"][tight] = s["w_hat"][tight] * 1e-12
    wt = s["w"] - s["w_hat"]
    lhs = wt * np.sign(s["w"] - wt) * np.abs(s["w"] - wt) ** (2 * s["p"] - 1)  # W~ (W - W~)^{2p-1}
    rhs = _ev(printed, s)
    cond = (s["w"] > 0) & (s["w_hat"] >= 0)
    sub = lambda m: {k: v[m] for k, v in s.items()}  # noqa: E731
    under = _ineq_result(lhs[cond], rhs[cond], sub(cond), tight=tight[cond], tight_desc="W -> 0+, W^ > 0",
                         method="(s3_26), W > 0 and W^ >= 0")
    without = _ineq_result(lhs[~cond], rhs[~cond], sub(~cond), method="(s3_26), W <= 0 or W^ < 0")
    same_sign = (s["w"] * s["w_hat"] >= 0) & ~cond
    also = inequality(lhs[same_sign], rhs[same_sign], sub(same_sign))
    return _conditional(under, without, condition="W_i > 0 and W^_i >= 0 elementwise (Lemma 5: a = W > 0, b = W~ < W)",
                        note=(f"by odd symmetry it also holds for W < 0, W^ <= 0 (worst rel violation "
                              f"{also.max_rel:.1g}); the paper gets W^ >= 0 from Lemma 6, but Lemma 6 needs a "
                              "positive forcing and (s3_22)'s forcing S z2 is negative whenever z2 < 0: "
                              "from W^ = 0, dW^/dt = S z2 < 0 leaves [0, inf)"))


def _w_condition(s: dict) -> np.ndarray:
    """W > 0, W^ >= 0 and q_c above the (s3_25) threshold."""
    return (s["w"] > 0) & (s["w_hat"] >= 0) & (s["q"] >= lemma3_threshold())


def check_s3_27(printed, ctx: Context) -> Result:
    """(s3_27): first line = second (with (s3_28)); the bound of (s3_24) under (s3_25)/(s3_26)'s conditions."""
    ident = _identity(printed_s3_27_line1(), printed.subs(SIGMA, printed_s3_28()), ctx,
                      method="(s3_27) first line = second line with sigma of (s3_28)",
                      sampler=_w_samples_n12)
    if ident.status != "pass":
        return ident
    s = _w_samples(ctx, ctx.samples, q_range=(0.5, 1.0))
    s.update(n1=lemma3_n1(s["q"]), n2=lemma3_n2(s["q"]))
    lhs, rhs = _ev(printed_s3_24(), s), _ev(printed.subs(SIGMA, printed_s3_28()), s)
    cond = _w_condition(s)
    sub = lambda m: {k: v[m] for k, v in s.items()}  # noqa: E731
    under = _ineq_result(lhs[cond], rhs[cond], sub(cond), method="(s3_24) <= (s3_27), (i, j) summands, W > 0, W^ >= 0")
    without = _ineq_result(lhs[~cond], rhs[~cond], sub(~cond), method="(s3_24) <= (s3_27) otherwise")
    return _conditional(under, without, condition="the conditions of (s3_25) and (s3_26): W > 0, W^ >= 0, "
                        f"q_c >= {lemma3_threshold():.5f}", note="first line = second line: " + ident.method)


def check_s3_28(printed, ctx: Context) -> Result:
    """(s3_28): with this sigma, (s3_27)'s first line equals its second."""
    return _identity(printed_s3_27_line1(), printed_s3_27().subs(SIGMA, printed), ctx,
                     method="(s3_27) first line = second line with this sigma",
                     sampler=_w_samples_n12)


def _wt_groups(ctx: Context) -> dict:
    """Aggregated W~ samples for (s3_29): n = 1..3 axes, l in (1, 2, 4, 8); kinds 1/2 = Lemma 4's equality cases."""
    rng = ctx.rng
    shapes = [(n, l) for n in (1, 2, 3) for l in (1, 2, 4, 8)]
    per = -(-ctx.samples // len(shapes))
    groups = []
    for n, l in shapes:
        wt = _signed(rng, -3, 2, (n, l, per))
        k4, k5 = _loguni(rng, -3, 1, per), _loguni(rng, -3, 1, per)
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = kind == 1, kind == 2
        wt[:, :, A] = rng.choice([-1.0, 1.0], (n, l, A.sum())) * _loguni(rng, 0, 1.5, A.sum())
        k5[A] = k4[A] * 1e-14
        wt[:, :, B] = 0.0
        jj = rng.integers(0, n * l, B.sum())
        flat = wt.reshape(n * l, per)
        flat[jj, np.flatnonzero(B)] = _signed(rng, -3, 0, B.sum())
        k4[B] = k5[B] * 1e-14
        n2 = lemma3_n2(q)
        zws = np.where(kind > 0, 0.0, _signed(rng, -3, 3, per))
        sigma = np.where(kind > 0, 0.0, _loguni(rng, -4, 2, per))
        a = np.abs(wt)
        lhs = -zws - k4 * (a ** (2 * p)).sum((0, 1)) - k5 * n2 * (a ** (2 * q)).sum((0, 1)) + sigma  # (s3_27)
        row = (wt**2).sum(1)  # W~_i^T W~_i
        groups.append({"_lhs": lhs, "_tight": (kind > 0).astype(float), "z2tWtS": zws, "sigma": sigma,
                       "half_wtw": 0.5 * row.sum(0), "sum_i_wtw_p": (row**p).sum(0), "sum_i_wtw_q": (row**q).sum(0),
                       "k4": k4, "k5": k5, "n2": n2, "n": np.full(per, float(n)), "l": np.full(per, float(l)),
                       "p": p, "q": q})
    return _concat(groups)


def _check_s3_29_with(s29, lam5, lam6, ctx: Context) -> Result:
    """(s3_29) with the given lambdas."""
    l1, l2 = printed_s3_29_lines()
    mid = _identity(l1, l2, ctx, method="(s3_29) lines 1 and 2, 2^p_c read as 2^{p_c}")
    s = _wt_groups(ctx)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    chain = _ineq_result(lhs, _ev(s29.subs({L5: lam5, L6: lam6}), s), s,
                         method="(s3_27) second line <= (s3_29) last line, lambda5/6 of (s3_31)", tight=tight,
                         tight_desc="Lemma 4's equality cases: all |w~_ij| equal (p_c), one w~_ij (q_c)")
    return _first_failure([mid, chain], method=chain.method)


def check_s3_29(printed, ctx: Context) -> Result:
    """(s3_29): (s3_27) <= last line with (s3_31)'s lambdas (Lemma 4 twice), sharp; middle line identity."""
    return _check_s3_29_with(printed, PRINTED_S3_31["lambda5"], PRINTED_S3_31["lambda6"], ctx)


def check_s3_31(which: str):
    """(s3_31): (s3_29) with this lambda holds and is sharp."""
    def check(printed, ctx: Context) -> Result:
        lam = dict(PRINTED_S3_31, **{which: printed})
        return _check_s3_29_with(printed_s3_29(), lam["lambda5"], lam["lambda6"], ctx)
    return check


def check_s3_30(printed, ctx: Context) -> Result:
    """(s3_30) = (s3_29) with V3 of (s3_23); and V3dot of (s3_24) <= it under the conditions."""
    ident = _identity(printed_s3_29().subs(HW, V3), printed, ctx,
                      method="(s3_29) with V3 = 1/2 sum W~_i^T W~_i (s3_23)")
    if ident.status != "pass":
        return ident
    # the whole V3 chain against the true V3dot, aggregated over (i, j) per sample
    rng = ctx.rng
    groups = []
    for n, l in ((1, 1), (1, 3), (2, 2), (3, 4)):
        per = -(-ctx.samples // 4)
        ws = [_w_samples(ctx, per, q_range=(0.5, 1.0)) for _ in range(n * l)]
        positive = rng.random(per) < 0.4  # rows where every weight satisfies W > 0, W^ >= 0
        for w in ws:
            w["w"][positive], w["w_hat"][positive] = np.abs(w["w"][positive]), np.abs(w["w_hat"][positive])
        p, q, k4, k5 = ws[0]["p"], ws[0]["q"], ws[0]["k4"], ws[0]["k5"]
        comp = [dict(w, p=p, q=q, k4=k4, k5=k5, n1=lemma3_n1(q), n2=lemma3_n2(q)) for w in ws]
        z2 = [_signed(rng, -3, 1, per) for _ in range(n)]
        for c_, w in enumerate(comp):
            w["z2"] = z2[c_ // l]
        groups.append({
            "_lhs": sum(_ev(printed_s3_24(), w) for w in comp),
            "_cond": np.all([_w_condition(w) for w in comp], axis=0).astype(float),
            "z2tWtS": sum((w["w"] - w["w_hat"]) * w["s"] * w["z2"] for w in comp),
            "V3": sum(0.5 * (w["w"] - w["w_hat"]) ** 2 for w in comp),
            "sigma": sum(_ev(printed_s3_28(), w) for w in comp), "k4": k4, "k5": k5, "n2": lemma3_n2(q),
            "n": np.full(per, float(n)), "l": np.full(per, float(l)), "p": p, "q": q})
    s = _concat(groups)
    lhs, cond = s.pop("_lhs"), s.pop("_cond") > 0
    rhs = _ev(printed.subs({L5: PRINTED_S3_31["lambda5"], L6: PRINTED_S3_31["lambda6"]}), s)
    sub = lambda m: {k: v[m] for k, v in s.items()}  # noqa: E731
    under = _ineq_result(lhs[cond], rhs[cond], sub(cond), method="V3dot of (s3_24) <= (s3_30), W > 0, W^ >= 0")
    without = _ineq_result(lhs[~cond], rhs[~cond], sub(~cond), method="V3dot of (s3_24) <= (s3_30) otherwise")
    return _conditional(under, without, condition="the conditions of (s3_25), (s3_26): W > 0, W^ >= 0, "
                        f"q_c >= {lemma3_threshold():.5f}", note=ident.method)


def check_s3_32(printed, ctx: Context) -> Result:
    """(s3_32) with ideal weights against (s3_14) + eps; the printed ``z`` is undefined."""
    def run(u):
        return _identity(u.subs(WHS, printed_s3_20() - EPS), printed_s3_14() + EPS, ctx,
                         method="(s3_32) with W^ = W, W^T S = D - eps of (s3_20) vs (s3_14) + eps",
                         sampler=lambda c, n: dict(_axis_samples(c, n), z=_signed(c.rng, -3, 1, n),
                                                   **{k: _signed(c.rng, -2, 2, n) for k in
                                                      ("Gx", "Fx", "Mx_dalpha", "Cx_alpha", "f_e", "eps")},
                                                   **{k: _loguni(c.rng, -2, 2, n) for k in ("k1", "k2", "k3")}))

    res = run(printed)
    if res.status == "fail" and printed.has(ZB):
        ok = run(printed.subs(ZB, Z2))
        res.corrected = r"\dots-\frac{1}{2^{p_c}}k_2z_2^{2p_c-1}-\frac{1}{2^{q_c}}k_3z_2^{2q_c-1}"
        res.note = (f"the printed z (undefined; z drawn independently here) must be z2 (typo); "
                    f"with z := z2: {ok.status}")
    return res


# ----------------------------------------------------------------------------- (s3_37), (s3_38), T_max

def _s3_37_samples(ctx: Context) -> tuple:
    """Aggregated samples for (s3_37): the three partial bounds and their sum ``lhs``."""
    s, tight = _combo_samples(ctx, 3, _PARTS3)
    rng = ctx.rng
    n = tight.size
    s["sigma"] = _loguni(rng, -6, 2, n)
    s["ebar2"] = _loguni(rng, -6, 2, n)
    s["z2tz2"] = _loguni(rng, -4, 2, n)
    half = tight | (rng.random(n) < 0.1)  # k1 = 1/2 I: the dropped -z2^T(k1 - I/2)z2 is 0
    s["z2tk1z2"] = s["z2tz2"] * np.where(half, 0.5, 0.5 + _loguni(rng, -3, 2, n))
    s["cross"], s["z2tWtS"] = _signed(rng, -3, 3, n), _signed(rng, -3, 3, n)
    s["cross"][half] = 0.0
    s["z2tWtS"][half] = 0.0
    lhs = _ev(printed_s3_11() + printed_s3_36() + printed_s3_30(), s)  # V1dot + V2dot + V3dot bounds
    return s, lhs, half, tight


def check_s3_37_line1(printed, ctx: Context) -> Result:
    """(s3_37) first line against (s3_11) + (s3_36) + (s3_30)."""
    s, lhs, half, _ = _s3_37_samples(ctx)
    method = "(s3_11) + (s3_36) + (s3_30) <= (s3_37) first line"
    res = _ineq_result(lhs, _ev(printed, s), s, method=method, tight=half, tight_desc="k1 = I/2")
    if res.status == "fail":
        corr = printed + SIGMA + EBAR2 / 2
        ok = _ineq_result(lhs, _ev(corr, s), s, method=method, tight=half, tight_desc="k1 = I/2")
        res.corrected = r"\dot V\le-\lambda_1V_1^{p_c}-\dots-\lambda_6V_3^{q_c}+\sigma+\frac{1}{2}\|\bar\epsilon\|^2"
        res.note = (f"the first line drops sigma of (s3_30) and 1/2||eps_bar||^2 of (s3_36); corrected re-checked: "
                    f"{ok.status}")
    return res


def check_s3_37_line2(printed, ctx: Context) -> Result:
    """(s3_37) second line (alpha, beta of (s3_38)) against (s3_11) + (s3_36) + (s3_30)."""
    s, lhs, half, tight = _s3_37_samples(ctx)
    sub = {AL_C: PRINTED_S3_38["alpha"], BE_C: PRINTED_S3_38["beta"]}
    method = "(s3_11) + (s3_36) + (s3_30) <= (s3_37) second line, alpha, beta of (s3_38)"
    res = _ineq_result(lhs, _ev(printed.subs(sub), s), s, method=method, tight=tight,
                       tight_desc="k1 = I/2 and Lemma 4's equality cases")
    if res.status == "fail":
        ok = _ineq_result(lhs, _ev((printed + EBAR2 / 2).subs(sub), s), s, method=method, tight=tight,
                          tight_desc="k1 = I/2 and Lemma 4's equality cases")
        l1 = _ev(printed_s3_37_line1(), s)
        lines = inequality(l1, _ev(printed.subs(sub), s), s)
        res.corrected = r"\dot V\le-\alpha V^{p_c}-\beta V^{q_c}+\sigma' ,\ \sigma'=\sigma+\frac{1}{2}\|\bar\epsilon\|^2"
        res.note = (f"sigma must include 1/2||eps_bar||^2 of (s3_36); corrected re-checked: {ok.status}; "
                    f"(printed first line) <= (printed second line) holds (worst rel violation {lines.max_rel:.1g})")
    return res


def _graded_from(f, c, length, direction, *, w0: float, panels: int, nodes: int, chunk: int = 8192):
    """``int`` of ``f(s, idx)`` over ``[c, c + length]`` (``direction=+1``) or ``[c - length, c]`` by
    Gauss-Legendre on panels whose width doubles away from ``c`` (resolves a feature at ``c`` and long
    smooth tails); ``idx`` are the sample indices of the rows of ``s``. Chunked for cache locality."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    k = np.arange(panels)
    a0, b0 = w0 * (2.0**k - 1.0), w0 * (2.0 ** (k + 1) - 1.0)
    out = np.zeros(c.size)
    for start in range(0, c.size, chunk):
        sl = slice(start, start + chunk)
        L = length[sl, None]
        a_, b_ = np.minimum(a0[None], L), np.minimum(b0[None], L)
        u = a_[..., None] + (b_ - a_)[..., None] * (0.5 * (x + 1.0))
        s = c[sl, None, None] + direction * u
        out[sl] = (f(s, sl) * ((b_ - a_)[..., None] * (0.5 * w))).sum((1, 2))
    return out


def reach_time(a, b, p, q, sigma, v, *, w0: float = 0.05, nodes: int = 5):
    """Time for ``Vdot = -a V^p - b V^q + sigma`` to reach Lemma 1's residual set from ``V0 = inf``.

    ``t = int_{V_res}^{inf} dV / (a V^p + b V^q - sigma) = int ds / (a e^{(p-1)s} + b e^{(q-1)s} - sigma e^{-s})``
    (``s = ln V``), by Gauss-Legendre on panels graded away from the knee ``V_k = (b/a)^{1/(p-q)}`` and from
    ``V_res``, up to where the remaining tails, bounded analytically by ``1e-13`` of the sigma = 0 settling
    time, are added. Vectorised. Returns ``(t, V_res)``.
    """
    a, b, p, q, sigma, v = (np.asarray(x, float).reshape(-1) for x in np.broadcast_arrays(a, b, p, q, sigma, v))
    pos = sigma > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        vres = np.where(pos, np.minimum((sigma / (a * (1 - v))) ** (1 / p), (sigma / (b * (1 - v))) ** (1 / q)), 0.0)
        sr = np.where(pos, np.log(vres), -np.inf)
    scale = 1e-13 * tmax_gamma(a, b, p, q)
    sk = np.log(b / a) / (p - q)
    # V0 = e^hi: tail int_{V0}^inf <= V0^{1-p}/(a(p-1)) / (1 - sigma/(a V0^p)) <= 2 scale
    hi = np.maximum(np.maximum(sk, sr), -np.log(scale * a * (p - 1)) / (p - 1))
    with np.errstate(divide="ignore"):
        hi = np.maximum(hi, np.log(np.where(pos, 2 * sigma / a, 1e-300)) / p)
    # sigma = 0: below e^lo the rest is <= e^{(1-q) lo}/(b(1-q)) = scale
    lo = np.log(scale * b * (1 - q)) / (1 - q)

    def f(s, idx):
        A_, B_, P_, Q_, S_ = (x[idx, None, None] for x in (a, b, p, q, sigma))
        with np.errstate(over="ignore", invalid="ignore"):
            den = A_ * np.exp((P_ - 1) * s) + B_ * np.exp((Q_ - 1) * s)
            return 1.0 / (den - np.where(S_ > 0, S_ * np.exp(-s), 0.0))

    def piece(mask, c, length, direction):
        out = np.zeros(a.size)
        idx = np.flatnonzero(mask)
        if idx.size:
            # enough doubling panels to cover the longest piece
            panels = int(np.ceil(np.log2(np.max(length[idx]) / w0 + 1.0))) + 1
            out[idx] = _graded_from(lambda s, sl: f(s, idx[sl]), c[idx], length[idx], direction,
                                    w0=w0, panels=panels, nodes=nodes)
        return out

    start = np.maximum(sk, np.where(pos, sr, -np.inf))
    t = piece(np.ones(a.size, bool), start, hi - start, 1.0)       # [max(V_k, V_res), V0]
    below = ~pos | (sr < sk)
    bottom = np.where(pos, sr, lo)  # sigma > 0: from V_res itself (no analytic head there)
    mid = np.where(pos, 0.5 * (bottom + sk), bottom)
    t += piece(below, sk, sk - mid, -1.0)                          # [mid, V_k] graded from the knee
    t += piece(below & pos, bottom, mid - bottom, 1.0)             # [V_res, mid] graded from V_res
    tail = np.exp((1 - p) * hi) / (a * (p - 1)) / (1 - sigma * np.exp(-p * hi) / a)
    head = np.where(below & ~pos, np.exp((1 - q) * lo) / (b * (1 - q)), 0.0)
    return t + tail + head, vres


def tmax_gamma(a, b, p, q):
    """Exact settling time of ``Vdot = -a V^p - b V^q`` from ``V0 = inf`` (sigma = 0)."""
    from scipy.special import gamma

    m = (1 - q) / (p - q)
    return gamma(m) * gamma(1 - m) / ((p - q) * a**m * b ** (1 - m))


def _tmax_samples(ctx: Context) -> dict:
    """Sampled gains -> lambda1..6 ((s3_1111), (s3_17) with lambda_max(M_x), (s3_31)) -> alpha, beta (s3_38)."""
    rng = ctx.rng
    n = ctx.samples
    p, q = _exponents(rng, n, (0.05, 0.95), (1.1, 4.0))
    nn, ll = rng.integers(1, 5, n).astype(float), rng.integers(1, 17, n).astype(float)
    g = {k: _loguni(rng, -3, 3, n) for k in ("theta1", "theta2", "lmin_k2", "lmin_k3", "k4", "k5")}
    g.update(lmax_M=_loguni(rng, -2, 3, n), n=nn, l=ll, p=p, q=q, n2=lemma3_n2(q))
    lam = {"lambda1": PRINTED_S3_1111["lambda1"], "lambda2": PRINTED_S3_1111["lambda2"], **PRINTED_S3_17,
           **PRINTED_S3_31}
    s = dict(g, **{k: _ev(v, g) for k, v in lam.items()})
    s["alpha_c"], s["beta_c"] = _ev(PRINTED_S3_38["alpha"], s), _ev(PRINTED_S3_38["beta"], s)
    s["sigma"] = np.where(rng.random(n) < 0.2, 0.0, _loguni(rng, -6, 1, n))
    s["v"] = np.where(rng.random(n) < 0.2, 1.0 - _loguni(rng, -6, -2, n), rng.uniform(0.02, 0.98, n))
    s["v"] = np.where(s["sigma"] == 0, np.where(rng.random(n) < 0.5, 1.0, s["v"]), s["v"])
    return s


def check_tmax(printed, ctx: Context) -> Result:
    """Section III's T_max: identical to Lemma 1's, and bounds the reach time of the comparison ODE."""
    s = _tmax_samples(ctx)
    T = _ev(printed, s)
    same = _equal_result(T, _ev(lemma1_tmax(), s), s, method="identical to Lemma 1's T_max with (s3_38)'s alpha, beta")
    t, vres = reach_time(s["alpha_c"], s["beta_c"], s["p"], s["q"], s["sigma"], s["v"])
    valid = _ineq_result(t, T, s, method=("reach time of the residual set of Vdot = -alpha V^p - beta V^q + sigma "
                                          "from V0 = inf (quadrature of dt/dV) <= T_max"))
    ratio = t / T
    zero = s["sigma"] == 0
    g = tmax_gamma(s["alpha_c"][zero], s["beta_c"][zero], s["p"][zero], s["q"][zero])
    gerr = float(np.max(np.abs(t[zero] - g) / g)) if zero.any() else float("nan")
    note = (f"reach time / T_max <= {ratio.max():.3g} (median {np.median(ratio):.3g}); quadrature vs the exact "
            f"Gamma-function settling time at sigma = 0: max rel err {gerr:.2g}")
    return _first_failure([same, valid], method=valid.method, note=note)


def _tex(label: str, *lines: int) -> str:
    """The printed LaTeX of ``label`` (all lines, or the ``\\\\``-separated lines given), verbatim."""
    parts = _TEX[label].split("\\\\")
    if not lines:
        return _TEX[label]
    return "\\\\".join(parts[i] for i in lines).strip()


def claims() -> list:
    """Claims of Section III, in the paper's order."""
    d_tex = r"\frac{\delta k_{c_i}^{2}}{k_{c_i}^{2}-\left( \delta +x_{r_i} \right) ^2}"
    v_tex = r"{V_{1_i}}_{\left( z_{1_i},x_{r_i},k_{c_i} \right)}&=\int\limits_0^{z_{1_i}}{" + d_tex + r"d\delta}"
    C = Claim
    return [
        C("s3_2.posdef", "III", v_tex, blf.paper_integrand(), check_s3_2_posdef, "V1 is positive definite"),
        C("s3_2.closed_form", "III", v_tex, blf.paper_integrand(), check_s3_2_closed_form,
          "the integral closes; closed form = quadrature"),
        C("s3_3", "III", r"\frac{z_{1_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}\dot{z}_{1_i}",
          Z * K**2 / (K**2 - ETA**2), check_s3_3, "dV1_i/dz1_i = z1 k^2/(k^2 - eta^2)"),
        C("s3_4", "III", r"\dot{x}_{r_i}z_{1_i}\left( \frac{k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}-\rho _i \right)",
          Z * (K**2 / (K**2 - ETA**2) - printed_rho()), check_s3_4, "dV1_i/dx_r_i"),
        C("s3_4.leibniz", "III", r"\int\limits_0^{z_{1_i}}{\frac{\partial}{\partial x_{r_i}}" + d_tex + r"d\delta}",
          blf.paper_integrand(), check_leibniz("x_r"), "d/dx_r passes under the integral"),
        C("s3_5", "III", r"\rho _i=\frac{k_{c_i}}{2z_{1_i}}\ln \left( \frac{\left( k_{c_i}+\eta _{1_i} \right) \left( k_{c_i}-x_{r_i} \right)}{\left( k_{c_i}-\eta _{1_i} \right) \left( k_{c_i}+x_{r_i} \right)} \right)",
          printed_rho(), check_s3_5, "rho of (s3_4)"),
        C("s3_6.leibniz", "III", r"\int\limits_0^{z_{1_i}}{\frac{\partial}{\partial k_{c_i}}" + d_tex + r"d\delta}",
          blf.paper_integrand(), check_leibniz("k_c"), "d/dk_c passes under the integral"),
        C("s3_7", "III", r"\omega _i=&-\frac{x_{r_i}k_{c_i}}{k_{c_i}^{2}-\eta _{1_i}^2}+\frac{k_{c_i}}{z_{1_i}}\ln \left( \frac{k_{c_i}^{2}-\eta _{1_i}^2}{k_{c_i}^{2}-x_{r_i}^2} \right)\\ &+\frac{x_{r_i}}{2z_{1_i}}\ln \left( \frac{k_{c_i}^{2}-x_{r_i}^2}{k_{c_i}^{2}-\eta _{1_i}^2} \right)",
          printed_omega(), check_s3_7, "omega of (s3_6)"),
        C("s3_8", "III", _tex("s3_8"), printed_s3_8(), check_s3_8, "V1dot after substituting (s3_4)-(s3_7)"),
        C("s3_9", "III", _tex("s3_9"), printed_s3_9(), check_s3_9, "alpha: with (s3_8) it gives (s3_10)"),
        C("s3_10", "III", _tex("s3_10"), printed_s3_10(), check_s3_10, "V1dot with alpha of (s3_9)"),
        C("s3_112", "III", _tex("s3_112"), printed_s3_112(), check_s3_112, "Lemma 2 applied to (s3_10)"),
        C("s3_11", "III", _tex("s3_11"), printed_s3_11(), check_s3_11, "Lemma 4 over the n axes"),
        C("s3_1111.lambda1", "III", _tex("s3_1111", 0), PRINTED_S3_1111["lambda1"], check_s3_1111("lambda1"),
          "lambda1 of (s3_11)"),
        C("s3_1111.lambda2", "III", _tex("s3_1111", 1), PRINTED_S3_1111["lambda2"], check_s3_1111("lambda2"),
          "lambda2 of (s3_11)"),
        C("s3_111.rho", "III (Remark 1)", r"\lim_{z_{1_i}\rightarrow 0} \rho _i&=\frac{k_{c_i}^{2}}{k_{c_i}^{2}-x_{r_i}^{2}}",
          K**2 / (K**2 - XR**2), check_s3_111_rho, "limit of rho"),
        C("s3_111.omega", "III (Remark 1)", r"\lim_{z_{1_i}\rightarrow 0} \omega _i&=\frac{x_{r_i}^{2}-3x_{r_i}k_{c_i}}{k_{c_i}^{2}-x_{r_i}^{2}}",
          (XR**2 - 3 * XR * K) / (K**2 - XR**2), check_s3_111_omega, "limit of omega"),
        C("s3_14", "III", _tex("s3_14"), printed_s3_14(), check_s3_14,
          "u: in (s3_13) it gives the first line of (s3_15)"),
        C("s3_13.skew", "III", _tex("s3_13", 0), printed_s3_13_skew(), check_s3_13_skew,
          "V2dot = z2^T(M_x z2dot + C_x z2) (Property 2)"),
        C("s3_13", "III", _tex("s3_13", 1), printed_s3_13(), check_s3_13,
          "V2dot = z2^T(u + f_e - G_x - F_x - M_x alphadot - C_x alpha)"),
        C("s3_15.line1", "III", _tex("s3_15", 0), printed_s3_15_line1(), check_s3_15_line1,
          "V2dot under (s3_14)"),
        C("s3_15", "III", _tex("s3_15", 1, 2), printed_s3_15(), check_s3_15, "bound of V2dot (Lemmas 4, 8)"),
        C("s3_16", "III", _tex("s3_16"), printed_s3_16(), check_s3_16, "V2dot <= -cross - lambda3 V2^p - lambda4 V2^q"),
        C("s3_17.lambda3", "III", _tex("s3_17", 0), PRINTED_S3_17["lambda3"], check_s3_17("lambda3"), "lambda3"),
        C("s3_17.lambda4", "III", _tex("s3_17", 1), PRINTED_S3_17["lambda4"], check_s3_17("lambda4"), "lambda4"),
        C("s3_18.line1", "III", _tex("s3_18", 0), printed_s3_18_line1(), check_s3_18_line1,
          "V1dot + V2dot from (s3_11) and (s3_16)"),
        C("s3_18.line2", "III", _tex("s3_18", 1), printed_s3_18_line2(), check_s3_18_line2, "Lemma 4 with n = 2"),
        C("s3_19.v1", "III", _tex("s3_19", 0), PRINTED_S3_19["v1"], check_s3_19("v1"), "v1"),
        C("s3_19.v2", "III", _tex("s3_19", 1), PRINTED_S3_19["v2"], check_s3_19("v2"), "v2"),
        C("s3_20", "III", _tex("s3_20"), printed_s3_20(), check_s3_20, "D collects the model terms of (s3_14)"),
        C("s3_21", "III", _tex("s3_21"), printed_s3_21(), check_s3_21, "rows of (s3_20)"),
        C("s3_24", "III", _tex("s3_24"), printed_s3_24(), check_s3_24, "V3dot along (s3_22), W constant"),
        C("s3_25", "III", _tex("s3_25"), printed_s3_25(), check_s3_25, "Lemma 3 with exponent 2q_c - 1"),
        C("s3_26", "III", _tex("s3_26"), printed_s3_26(), check_s3_26, "Lemma 5 with exponent 2p_c - 1"),
        C("s3_27", "III", _tex("s3_27"), printed_s3_27(), check_s3_27, "V3dot bound from (s3_25), (s3_26)"),
        C("s3_28", "III", _tex("s3_28"), printed_s3_28(), check_s3_28, "sigma"),
        C("s3_29", "III", _tex("s3_29"), printed_s3_29(), check_s3_29, "Lemma 4 over j, then over i"),
        C("s3_30", "III", _tex("s3_30"), printed_s3_30(), check_s3_30,
          "V3dot <= ... - lambda5 V3^p - lambda6 V3^q + sigma"),
        C("s3_31.lambda5", "III", _tex("s3_31", 0), PRINTED_S3_31["lambda5"], check_s3_31("lambda5"), "lambda5"),
        C("s3_31.lambda6", "III", _tex("s3_31", 1), PRINTED_S3_31["lambda6"], check_s3_31("lambda6"), "lambda6"),
        C("s3_32", "III", _tex("s3_32"), printed_s3_32(), check_s3_32, "NN controller"),
        C("s3_33", "III", _tex("s3_33"), printed_s3_33(), check_s3_33, "V2dot under (s3_32)"),
        C("s3_35", "III", _tex("s3_35"), printed_s3_35(), check_s3_35, "Young's inequality"),
        C("s3_36", "III", _tex("s3_36"), printed_s3_36(), check_s3_36, "V2dot bound with Young"),
        C("s3_37.line1", "III", _tex("s3_37", 0), printed_s3_37_line1(), check_s3_37_line1, "V = V1 + V2 + V3"),
        C("s3_37.line2", "III", _tex("s3_37", 1), printed_s3_37_line2(), check_s3_37_line2,
          "Vdot <= -alpha V^p - beta V^q + sigma"),
        C("s3_38.alpha", "III", _tex("s3_38", 0), PRINTED_S3_38["alpha"], check_s3_38("alpha"), "alpha"),
        C("s3_38.beta", "III", _tex("s3_38", 1), PRINTED_S3_38["beta"], check_s3_38("beta"), "beta"),
        C("sec3.Tmax", "III (Theorem 2)", _TEX["sec3.Tmax"], printed_tmax(), check_tmax,
          "fixed-time bound of Theorem 2 (Lemma 1 with (s3_38))"),
    ]
