"""The symbolic TVIBLF core (fxtsym.blf): derivation, limits, stable CasADi evaluation."""
import casadi as ca
import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from fxtsym import blf

OUT = ["V", "dV_dz1", "dV_dxr", "dV_dkc", "gain", "rho", "omega"]


def mp_reference(z, xr, k, dps=50):
    """Independent closed forms by hand (mpmath) of V and its partials (s3_2)-(s3_7).

    ``dps`` digits beyond those that the logarithms lose to cancellation at small ``|z1|``.
    """
    if z != 0:
        dps += int(max(0.0, -np.log10(abs(z))))
    with mp.workdps(dps):
        z, xr, k = mp.mpf(z), mp.mpf(xr), mp.mpf(k)
        eta = z + xr
        L = mp.log((k + eta) * (k - xr) / ((k - eta) * (k + xr)))
        V = k**2 / 2 * mp.log((k**2 - xr**2) / (k**2 - eta**2)) - xr * k / 2 * L
        g = k**2 / (k**2 - eta**2)
        dxr = z * g - k / 2 * L
        dk = k * mp.log((k**2 - xr**2) / (k**2 - eta**2)) - xr / 2 * L - k * eta * z / (k**2 - eta**2)
        if z == 0:
            rho, om = k**2 / (k**2 - xr**2), mp.mpf(0)
        else:
            rho, om = g - dxr / z, dk / z + z * g / k
        return dict(V=V, dV_dz1=z * g, dV_dxr=dxr, dV_dkc=dk, gain=g, rho=rho, omega=om)


@pytest.fixture(scope="module")
def F():
    return blf.tviblf_function()


def test_s3_2_closed_form_matches_mpmath_quadrature():
    d = blf.derive_paper()
    f = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), blf.paper_integrand(), "mpmath")
    V = sp.lambdify((blf.Z1, blf.X_R, blf.K_C), d.V, modules=[{"log1p": mp.log1p}, "mpmath"])
    for z, xr, k in [(0.3, 0.1, 0.5), (-0.45, 0.2, 0.7), (0.01, -0.4, 0.45), (1.2, -0.5, 1.0)]:
        with mp.workdps(30):
            q = mp.quad(lambda s: f(s, mp.mpf(xr), mp.mpf(k)), [0, z])
            assert abs(V(mp.mpf(z), mp.mpf(xr), mp.mpf(k)) - q) < 1e-25 * abs(q)


@pytest.mark.parametrize("sign", [1, -1])
def test_s3_5_s3_7_core_accurate_from_1e12_to_kc_against_mpmath(F, sign):
    """Every output of the CasADi core within 1e-10 (relative, or of its natural scale) of 50-digit values."""
    rng = np.random.default_rng(3 if sign > 0 else 4)
    worst = dict.fromkeys(OUT, 0.0)
    for e in np.linspace(-12, 0, 121):
        k = rng.uniform(0.2, 2.0)
        xr = rng.uniform(-0.9, 0.9) * k
        z = sign * 10.0**e * k
        if abs(z + xr) >= k * (1 - 1e-6):
            z = sign * (k * (1 - 1e-6) - sign * xr) * 0.999
        got = dict(zip(OUT, (float(v) for v in F(z, xr, k))))
        ref = mp_reference(z, xr, k)
        # dV/dk_c and omega can vanish inside the domain (x_r -> 0): their scale is V/k_c, |z1| g/k_c
        scale = dict(dV_dkc=abs(ref["V"]) / k, omega=abs(z) * ref["gain"] / k)
        for n in OUT:
            den = max(abs(float(ref[n])), float(scale.get(n, 0.0)))
            err = abs(got[n] - float(ref[n])) / den if den > 0 else abs(got[n])
            worst[n] = max(worst[n], err)
    assert max(worst.values()) < 1e-10, worst


def test_s3_111_limits_at_z1_zero_exactly(F):
    for xr, k in [(0.0, 0.5), (0.3, 0.5), (-0.2, 0.38), (0.57, 0.58)]:
        out = dict(zip(OUT, (float(v) for v in F(0.0, xr, k))))
        assert out["V"] == 0 and out["dV_dz1"] == 0 and out["dV_dxr"] == 0 and out["dV_dkc"] == 0
        assert out["rho"] == pytest.approx(k**2 / (k**2 - xr**2), rel=1e-15)
        assert out["omega"] == 0.0  # the true limit; (s3_111) prints (x_r^2 - 3 x_r k_c)/(k_c^2 - x_r^2)


def test_s3_111_lhopital_limits_equal_sympy_limit():
    d = blf.derive_paper()
    assert sp.simplify(d.rho_limit - sp.limit(d.rho, blf.Z1, 0)) == 0
    assert sp.simplify(d.omega_limit - sp.limit(d.omega, blf.Z1, 0)) == 0


def test_derivatives_through_zero_are_finite_and_match_central_differences(F):
    """Jacobians by CasADi AD at and near z1 = 0 (through both if_else branches) vs central differences."""
    z, xr, k = ca.SX.sym("z"), ca.SX.sym("xr"), ca.SX.sym("k")
    out = blf.tviblf_sx(z, xr, k)
    y = ca.vertcat(*[out[n] for n in OUT])
    J = ca.Function("J", [z, xr, k], [ca.jacobian(y, ca.vertcat(z, xr, k))])
    f = ca.Function("f", [z, xr, k], [y])
    for z0 in [0.0, 1e-9, -3e-6, 0.004, 0.02, -0.1]:
        x0 = np.array([z0, 0.2, 0.5])
        Jad = np.array(J(*x0))
        assert np.all(np.isfinite(Jad))
        h = 1e-6
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            fd = (np.array(f(*(x0 + e))) - np.array(f(*(x0 - e)))).ravel() / (2 * h)
            assert np.allclose(Jad[:, j], fd, rtol=1e-6, atol=1e-7), (z0, j)


def test_no_jump_at_branch_switch(F):
    """Across |z1| = tau (k_c - |x_r|) both branches agree to rounding (no if_else jump)."""
    for xr, k in [(0.1, 0.5), (-0.3, 0.4), (0.0, 1.0)]:
        r = 0.05 * (k - abs(xr))
        for s in (1, -1):
            lo = np.array([float(v) for v in F(s * r * (1 - 1e-12), xr, k)])
            hi = np.array([float(v) for v in F(s * r * (1 + 1e-12), xr, k)])
            assert np.all(np.abs(lo - hi) <= 1e-11 * np.maximum(np.abs(hi), 1e-300) + 1e-18), (xr, k, lo - hi)


@settings(max_examples=300, deadline=None)
@given(k=st.floats(0.05, 5.0), a=st.floats(-0.999, 0.999), b=st.floats(-0.999999, 0.999999),
       zero=st.booleans())
def test_property_core_finite_positive_and_consistent(F, k, a, b, zero):
    """Random valid (z1, x_r, k_c), including z1 = 0 exactly: finite, V >= 0, dV/dz1 = z1 g, rho > 0."""
    xr = a * k
    z = 0.0 if zero else b * k - xr
    out = dict(zip(OUT, (float(v) for v in F(z, xr, k))))
    cond = k / (k - abs(z + xr))  # eta1 = z1 + x_r is rounded: relative error eps * cond near the bound
    assert all(np.isfinite(v) for v in out.values())
    assert out["V"] >= 0
    assert out["dV_dz1"] == pytest.approx(z * out["gain"], rel=1e-14 * cond, abs=1e-300)
    assert out["rho"] > 0  # rho = (k/z) artanh(...) has the sign of z/z
    if z == 0:
        assert out["rho"] == pytest.approx(k**2 / (k**2 - xr**2), rel=1e-14)
    else:
        ref = mp_reference(z, xr, k)
        assert out["rho"] == pytest.approx(float(ref["rho"]), rel=max(1e-11, 1e-13 * cond))
        assert out["V"] == pytest.approx(float(ref["V"]), rel=max(1e-11, 1e-13 * cond))


def test_user_supplied_integrand_squared_barrier():
    """A different barrier, delta k^4/(k^2-(delta+x_r)^2)^2, goes through the same derivation."""
    f = blf.DELTA * blf.K_C**4 / (blf.K_C**2 - (blf.DELTA + blf.X_R) ** 2) ** 2
    d = blf.derive(f)
    assert sp.simplify(d.rho_limit - blf.K_C**4 / (blf.K_C**2 - blf.X_R**2) ** 2) == 0
    assert sp.simplify(d.omega_limit) == 0
    Fu = blf.tviblf_function(d)
    fm = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), f, "mpmath")
    dfx = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), sp.diff(f, blf.X_R), "mpmath")
    for z, xr, k in [(0.2, 0.1, 0.5), (1e-7, -0.2, 0.5), (-0.3, 0.05, 0.4)]:
        out = dict(zip(OUT, (float(v) for v in Fu(z, xr, k))))
        with mp.workdps(30):
            V = mp.quad(lambda s: fm(s, xr, k), [0, z])
            dV = mp.quad(lambda s: dfx(s, xr, k), [0, z])
        assert out["V"] == pytest.approx(float(V), rel=1e-10)
        assert out["dV_dxr"] == pytest.approx(float(dV), rel=1e-9)


def test_unintegrable_integrand_raises_naming_it():
    f = blf.DELTA * sp.exp(sp.sin(blf.DELTA + blf.X_R))
    with pytest.raises(blf.BLFIntegrationError, match=r"delta\*exp\(sin\(delta \+ x_r\)\)"):
        blf.derive(f, limits=False)


def test_integrand_with_foreign_symbols_raises():
    with pytest.raises(blf.BLFIntegrationError, match="besides delta"):
        blf.derive(blf.DELTA * sp.Symbol("c") / (blf.K_C**2 - blf.DELTA**2))


@pytest.mark.parametrize("xr,k,z,match", [(0.1, 0.0, None, "k_c"), (0.1, -1.0, None, "k_c"),
                                          (0.5, 0.5, None, r"\|x_r\| < k_c"), (0.1, 0.5, 0.45, "eta1")])
def test_domain_errors_name_the_parameter(xr, k, z, match):
    with pytest.raises(blf.BLFDomainError, match=match):
        blf.check_domain(xr, k, z)


# --- asymmetric bounds k_l < eta1 < k_u (beyond the paper) -------------------------------------------------

ASYM = ["V", "dV_dz1", "dV_dxr", "dV_dkl", "dV_dku", "gain", "rho", "omega_l", "omega_u"]


@pytest.fixture(scope="module")
def Fa():
    return blf.tviblf_asym_function()


def test_asymmetric_integrand_is_the_paper_s_at_symmetric_bounds():
    f = blf.asymmetric_integrand().subs({blf.K_L: -blf.K_C, blf.K_U: blf.K_C})
    assert sp.simplify(f - blf.paper_integrand()) == 0


def _asym_vs_sym_points(rng, n):
    """(z1, x_r, k) with z1 from 1e-14 (k - |x_r|) to the bound (k - |eta1| >= 1e-3 k) and exactly 0."""
    for i in range(n):
        k = rng.uniform(0.05, 3.0)
        xr = rng.uniform(-0.99, 0.99) * k
        if i % 3 == 0:
            z = 10.0 ** rng.uniform(-14, -1) * (k - abs(xr)) * rng.choice([-1, 1])
        elif i % 3 == 1:
            z = rng.choice([-1, 1]) * k * (1 - 10.0 ** rng.uniform(-3, -1)) - xr
        else:
            z = rng.uniform(-0.999, 0.999) * k - xr
        yield (0.0 if i % 50 == 0 else z), xr, k


def test_asymmetric_core_at_symmetric_bounds_equals_symmetric_core(F, Fa):
    """k_l = -k, k_u = k: V, g, rho, dV/dx_r as the paper's; dV/dk_u - dV/dk_l = dV/dk_c and
    omega_u - omega_l = omega - z1 g/k (the chain rule k_l = -k_c, k_u = k_c), to 1e-12 relative
    (dV/dk_c and omega relative to their natural scales V/k, |z1| g/k, since both vanish as x_r -> 0)."""
    worst = {}
    for z, xr, k in _asym_vs_sym_points(np.random.default_rng(21), 1500):
        s = dict(zip(OUT, (float(v) for v in F(z, xr, k))))
        a = dict(zip(ASYM, (float(v) for v in Fa(z, xr, -k, k))))
        pairs = {"V": (a["V"], s["V"], 0), "gain": (a["gain"], s["gain"], 0), "rho": (a["rho"], s["rho"], 0),
                 "dV_dz1": (a["dV_dz1"], s["dV_dz1"], 0), "dV_dxr": (a["dV_dxr"], s["dV_dxr"], 0),
                 "dV_dkc": (a["dV_dku"] - a["dV_dkl"], s["dV_dkc"], abs(s["V"]) / k),
                 "omega": (a["omega_u"] - a["omega_l"], s["omega"] - z * s["gain"] / k, abs(z) * s["gain"] / k)}
        for n, (x, y, scale) in pairs.items():
            den = max(abs(y), scale)
            err = abs(x - y) / den if den > 0 else abs(x - y)
            worst[n] = max(worst.get(n, 0.0), err)
    assert max(worst.values()) < 1e-12, worst


def mp_asym(z, xr, kl, ku, dps=40):
    """V and its partials by mpmath quadrature of the default asymmetric integrand and its partials."""
    f = blf.asymmetric_integrand()
    syms = (blf.DELTA, blf.X_R, blf.K_L, blf.K_U)
    fs = {n: sp.lambdify(syms, e, "mpmath") for n, e in
          [("V", f), ("dV_dxr", sp.diff(f, blf.X_R)), ("dV_dkl", sp.diff(f, blf.K_L)), ("dV_dku", sp.diff(f, blf.K_U))]}
    with mp.workdps(dps):
        return {n: mp.quad(lambda s: fn(s, mp.mpf(xr), mp.mpf(kl), mp.mpf(ku)), [0, mp.mpf(z)]) for n, fn in fs.items()}


@pytest.mark.parametrize("z,xr,kl,ku", [(0.3, 0.1, -0.2, 0.5), (-0.25, 0.05, -0.21, 0.9), (1e-7, 0.4, 0.3, 0.45),
                                       (0.6, -1.0, -1.2, -0.3), (-0.003, 0.0, -0.004, 2.0)])
def test_asymmetric_core_matches_quadrature(Fa, z, xr, kl, ku):
    """V, V_xr, V_kl, V_ku of the CasADi core against 40-digit quadrature of the integrand's partials
    (Leibniz), including a bound 1e-3 away and a very narrow, off-centre safe set."""
    out = dict(zip(ASYM, (float(v) for v in Fa(z, xr, kl, ku))))
    ref = mp_asym(z, xr, kl, ku)
    for n, v in ref.items():
        assert out[n] == pytest.approx(float(v), rel=1e-11), n
    assert out["omega_l"] == pytest.approx(float(ref["dV_dkl"]) / z, rel=1e-11)
    assert out["rho"] == pytest.approx(out["gain"] - float(ref["dV_dxr"]) / z, rel=1e-11)


def test_asymmetric_limits_at_z1_zero_exactly_are_finite(Fa):
    """z1 = 0 exactly: V = V_x = 0, rho = g(0) = c^2/((k_u - x_r)(x_r - k_l)), omega_l = omega_u = 0,
    and CasADi's Jacobian there (through both if_else branches) is finite."""
    for xr, kl, ku in [(0.0, -0.5, 0.5), (0.3, 0.2, 1.0), (-0.99, -1.0, 3.0), (0.1, -0.38, 0.58)]:
        out = dict(zip(ASYM, (float(v) for v in Fa(0.0, xr, kl, ku))))
        assert out["V"] == 0 and out["dV_dxr"] == 0 and out["dV_dkl"] == 0 and out["dV_dku"] == 0
        assert out["omega_l"] == 0 and out["omega_u"] == 0
        assert out["rho"] == pytest.approx(((ku - kl) / 2) ** 2 / ((ku - xr) * (xr - kl)), rel=1e-15)
    z, x, lo, up = (ca.SX.sym(s) for s in ("z", "x", "lo", "up"))
    out = blf.tviblf_asym_sx(z, x, lo, up)
    J = ca.Function("J", [z, x, lo, up], [ca.jacobian(ca.vertcat(*[out[n] for n in ASYM]), ca.vertcat(z, x, lo, up))])
    assert np.all(np.isfinite(np.array(J(0.0, 0.1, -0.3, 0.7))))


def test_asymmetric_lhopital_limits_equal_sympy_limit():
    d = blf.derive_asymmetric_default()
    for mine, expr in [(d.rho_limit, d.rho), (d.omega_l_limit, d.omega_l), (d.omega_u_limit, d.omega_u)]:
        assert sp.simplify(mine - sp.limit(expr, blf.Z1, 0)) == 0
    c2 = ((blf.K_U - blf.K_L) / 2) ** 2
    assert sp.simplify(d.rho_limit - c2 / ((blf.K_U - blf.X_R) * (blf.X_R - blf.K_L))) == 0


@pytest.mark.parametrize("xr,kl,ku,z,match", [(0.1, 0.5, 0.5, None, "k_l"), (0.6, 0.0, 0.5, None, "k_l < x_r < k_u"),
                                              (0.1, -0.2, 0.5, 0.45, "eta1")])
def test_asymmetric_domain_errors_name_the_parameter(xr, kl, ku, z, match):
    with pytest.raises(blf.BLFDomainError, match=match):
        blf.check_asymmetric_domain(xr, kl, ku, z)
