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
