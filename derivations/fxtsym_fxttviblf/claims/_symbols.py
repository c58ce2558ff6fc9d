"""Shared notation of the Section III claims (and the time ``t`` of Section IV).

Conventions of the transcriptions (``printed``)
-----------------------------------------------
* A sum over the axes ``i`` (and weights ``j``) of identical summands is
  transcribed as one summand where every term of the claim sums over the same
  index set ((s3_8)-(s3_112), (s3_13), (s3_14), (s3_24)-(s3_28)); where a claim
  couples the axes (norms, Lemma 4, ``lambda_max``) the aggregates are symbols
  (``cross`` = sum_i z1 z2 k^2/(k^2-eta^2), ``z2tz2`` = ||z2||^2,
  ``V1`` = sum_i V1_i, ...) that the samplers build from per-axis samples.
* Odd-ratio powers (z^{2p_c-1}, z^{2q_c-1}, W^{2p_c-1}) are ``sign(x)|x|^r``
  (:func:`fxtsym_fxttviblf.claims._helpers.sig`): the real value of an odd-ratio power, and the
  reading the paper prescribes (Remark 3, "similar to the controller u"); even-ratio
  powers (z^{2q_c}, W^{2p_c}) are ``|x|^r``.
* ``k_1, k_2, k_3`` are diagonal gain matrices (one entry per axis);
  ``lambda_min`` is the smallest entry.
"""
from __future__ import annotations

import sympy as sp

from fxtsym import blf


Z, XR, K = blf.Z1, blf.X_R, blf.K_C
ETA = Z + XR
ARGS = (Z, XR, K)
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
T = sp.Symbol("t", real=True)
