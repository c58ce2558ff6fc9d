"""The stabilising function (s3_9) for the paper's, a user and the asymmetric barrier (fxtsym.laws.stabilising)."""
import casadi as ca
import numpy as np
import pytest

from fxtsym import blf
from fxtsym.laws.stabilising import ASYMMETRIC_INPUTS, OUTPUTS, SYMMETRIC_INPUTS, design_function

M = 2
KAPPA1, THETA1, THETA2, P_C, Q_C = (5.0, 3.0), (10.0, 20.0), (0.01, 0.02), 1.5, 0.6
SQUARED = "delta*k_c**4/(k_c**2-(delta+x_r)**2)**2"


def design(exponent="consistent", eps=1e-4, fixed_time=True, barrier="", asymmetric=False, omega="derived"):
    return design_function(M, THETA1, THETA2, KAPPA1, P_C, Q_C, exponent, omega, eps, fixed_time, 8, 0.01,
                           barrier=barrier, asymmetric=asymmetric)


def _points(rng, n):
    """Per-axis (eta1, x_r, k): near z1 = 0 (down to 1e-12 (k - |x_r|)), near the bound, anywhere."""
    for i in range(n):
        k = rng.uniform(0.2, 1.0, M)
        xr = rng.uniform(-0.9, 0.9, M) * k
        if i % 3 == 0:
            eta = xr + 10.0 ** rng.uniform(-12, -2, M) * (k - np.abs(xr)) * rng.choice([-1, 1], M)
        elif i % 3 == 1:
            eta = rng.choice([-1, 1], M) * k * (1 - 10.0 ** rng.uniform(-3, -1, M))
        else:
            eta = rng.uniform(-0.999, 0.999, M) * k
        yield eta, xr, k, [rng.normal(size=M) for _ in range(5)]


def _rel(a, b):
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-14)))


def test_function_signatures():
    assert design().name_in() == list(SYMMETRIC_INPUTS) and design().name_out() == list(OUTPUTS)
    Fa = design(asymmetric=True)
    assert Fa.name_in() == ["eta1", "eta2", "x_r", "dx_r", "ddx_r", "k_l", "dk_l", "ddk_l", "k_u", "dk_u", "ddk_u"]
    assert Fa.name_in() == list(ASYMMETRIC_INPUTS) and Fa.name_out() == ["alpha", "dalpha", "gain", "V1"]
    assert all(Fa.size1_in(i) == M for i in range(Fa.n_in()))


def _dalpha_scale(F):
    """``sum_j |d alpha/d arg_j| |rate_j|`` per axis: the natural scale of ``dalpha``, which can cancel to ~0."""
    s = {nm: ca.SX.sym(nm, M) for nm in SYMMETRIC_INPUTS}
    alpha = F.call([s[nm] for nm in SYMMETRIC_INPUTS])[0]
    pairs = [("eta1", "eta2"), ("x_r", "dx_r"), ("dx_r", "ddx_r"), ("k_c", "dk_c"), ("dk_c", "ddk_c")]
    scale = sum(ca.fabs(ca.jtimes(alpha, s[a], s[r])) for a, r in pairs)
    return ca.Function("scale", [s[nm] for nm in SYMMETRIC_INPUTS], [scale])


@pytest.mark.parametrize("exponent", ["consistent", "printed"])
def test_asymmetric_design_at_symmetric_bounds_equals_s3_9(exponent):
    """k_l = -k, k_u = k (rates -dk, -ddk and dk, ddk): alpha, dalpha, g, V1 equal the paper's (s3_9)
    law to 1e-12 relative (dalpha relative to the sum of its terms' magnitudes, since it can cancel),
    at and near z1 = 0 and up to 1e-3 k from the bound."""
    Fs, Fa = design(exponent), design(exponent, asymmetric=True)
    scale = _dalpha_scale(Fs)
    worst = np.zeros(4)
    for eta, xr, k, (e2, dxr, ddxr, dk, ddk) in _points(np.random.default_rng(8), 600):
        args = (eta, e2, xr, dxr, ddxr, k, dk, ddk)
        s = [np.array(v).ravel() for v in Fs(*args)]
        a = [np.array(v).ravel() for v in Fa(eta, e2, xr, dxr, ddxr, -k, -dk, -ddk, k, dk, ddk)]
        den = [np.abs(s[0]), np.maximum(np.abs(s[1]), np.array(scale(*args)).ravel()), np.abs(s[2]), np.abs(s[3])]
        worst = np.maximum(worst, [np.max(np.abs(x - y) / np.maximum(d, 1e-300)) for x, y, d in zip(a, s, den)])
    assert worst.max() < 1e-12, dict(zip(OUTPUTS, worst))


def test_asymmetric_design_finite_at_z1_zero():
    Fa = design(asymmetric=True)
    out = Fa([0.1, -0.2], [0.3, 0.1], [0.1, -0.2], [0.2, -0.1], [0.5, 0.4], [-0.3, -0.5], [0.1, 0.0],
             [0.0, 0.2], [0.6, 0.1], [-0.1, 0.3], [0.2, 0.0])
    assert all(np.all(np.isfinite(np.array(o))) for o in out)
    assert np.array(out[3]).ravel().tolist() == [0.0, 0.0]


def test_paper_integrand_as_user_text_equals_the_paper_law():
    """The user-barrier path, fed the paper's integrand as text, is the paper's (s3_9) (also for k_c < 0)."""
    Fp, Fu = design(), design(barrier="delta*k_c**2/(k_c**2-(delta+x_r)**2)")
    worst = 0.0
    for eta, xr, k, (e2, dxr, ddxr, dk, ddk) in _points(np.random.default_rng(9), 300):
        k = k * np.array([1.0, -1.0])  # reading kc_sign="literal": the law at a negative k_c2
        for x, y in zip(Fu(eta, e2, xr, dxr, ddxr, k, dk, ddk), Fp(eta, e2, xr, dxr, ddxr, k, dk, ddk)):
            worst = max(worst, _rel(x, y))
    assert worst < 1e-12


def _vdot_identity(F, asymmetric, gain_np, D_np, exponent, rng, n=200):
    """Max relative gap (per axis) between dV1/dt by CasADi AD of V1 along eta1' = alpha + z2 and
    z1 g z2 - kappa1 z1^2 g - (theta1 (z1^2 g)^p + theta2 (z1^2 g)^q) [/ D^2 if printed] (s3_10)."""
    syms = {nm: ca.SX.sym(nm, M) for nm in F.name_in()}
    out = dict(zip(F.name_out(), F.call([syms[nm] for nm in F.name_in()])))
    z2 = ca.SX.sym("z2", M)
    bounds = ("k_l", "k_u") if asymmetric else ("k_c",)
    x = ca.vertcat(syms["eta1"], syms["x_r"], *[syms[b] for b in bounds])
    v = ca.vertcat(out["alpha"] + z2, syms["dx_r"], *[syms["d" + b] for b in bounds])
    vdot = ca.Function("vdot", [z2] + [syms[nm] for nm in F.name_in()], [ca.jtimes(out["V1"], x, v)])
    worst = 0.0
    for _ in range(n):
        if asymmetric:
            kl = rng.uniform(-1.0, 0.5, M)
            ku = kl + rng.uniform(0.1, 1.5, M)
            xr, eta = (kl + (ku - kl) * rng.uniform(0.01, 0.99, M) for _ in range(2))
            bvals = [kl, rng.normal(size=M), rng.normal(size=M), ku, rng.normal(size=M), rng.normal(size=M)]
            g, D = gain_np(eta, kl, ku), D_np(eta, kl, ku)
        else:
            k = rng.uniform(0.2, 1.0, M)
            xr, eta = (k * rng.uniform(-0.99, 0.99, M) for _ in range(2))
            bvals = [k, rng.normal(size=M), rng.normal(size=M)]
            g, D = gain_np(eta, k), D_np(eta, k)
        z1, z2v = eta - xr, rng.normal(size=M)
        vals = [eta, rng.normal(size=M), xr, rng.normal(size=M), rng.normal(size=M)] + bvals
        got = np.array(vdot(z2v, *vals)).ravel()
        s = z1**2 * g
        fxt = THETA1 * s**P_C + np.array(THETA2) * s**Q_C
        fxt = fxt / D**2 if exponent == "printed" else fxt
        terms = np.array([z1 * g * z2v, -np.array(KAPPA1) * s, -fxt])  # per axis (columns)
        want = terms.sum(axis=0)
        worst = max(worst, float(np.max(np.abs(got - want) / np.abs(terms).sum(axis=0))))
    return worst


@pytest.mark.parametrize("exponent", ["consistent", "printed"])
def test_s3_10_asymmetric_alpha_turns_dV1dt_into_the_fixed_time_form(exponent):
    """(s3_8) -> (s3_10) generalised: with the asymmetric alpha, dV1/dt (CasADi AD of V1 through
    eta1, x_r, k_l, k_u) = z1 g z2 - kappa1 z1^2 g - theta1 (z1^2 g)^p - theta2 (z1^2 g)^q."""
    F = design(exponent, eps=0.0, asymmetric=True)
    worst = _vdot_identity(F, True, lambda e, lo, up: ((up - lo) / 2) ** 2 / ((up - e) * (e - lo)),
                           lambda e, lo, up: (up - e) * (e - lo), exponent, np.random.default_rng(10))
    assert worst < 1e-11


def test_s3_10_user_barrier_alpha_turns_dV1dt_into_the_fixed_time_form():
    """The same identity for the user barrier delta k^4/(k^2 - eta^2)^2 (g = k^4/(k^2 - eta^2)^2)."""
    F = design(eps=0.0, barrier=SQUARED)
    worst = _vdot_identity(F, False, lambda e, k: k**4 / (k**2 - e**2) ** 2, lambda e, k: k**2 - e**2,
                           "consistent", np.random.default_rng(11))
    assert worst < 1e-11


def test_bad_readings_and_barriers_are_refused_before_building():
    with pytest.raises(ValueError, match="omega='printed' is a reading of the paper's symmetric barrier"):
        design(omega="printed", asymmetric=True)
    with pytest.raises(ValueError, match="omega='printed'"):
        design(omega="printed", barrier=SQUARED)
    with pytest.raises(ValueError, match="exponent must be 'consistent' or 'printed'"):
        design(exponent="cons")
    with pytest.raises(blf.BarrierError, match=r"\[barrier\] integrand is not a barrier"):
        design(barrier="delta")
