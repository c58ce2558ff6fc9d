"""A user barrier ([barrier] integrand) through the core's checks: planted non-barriers are refused."""
import re

import mpmath as mp
import pytest
import sympy as sp

from fxtsym import blf

SQUARED = "delta*k_c**4/(k_c**2-(delta+x_r)**2)**2"
PAPER = "delta*k_c**2/(k_c**2-(delta+x_r)**2)"


@pytest.mark.parametrize("text,asym,match", [
    ("delta", False, r"^\[barrier\] integrand is not a barrier: V stays bounded \(V -> \(k_c - x_r\)\*\*2/2\) "
                     r"as eta1 -> k_c"),
    ("delta", True, r"^\[barrier\] integrand is not a barrier: V stays bounded .* as eta1 -> k_u"),
    ("-" + PAPER, False, r"^\[barrier\] integrand is not positive definite: g = f/delta must be > 0"),
    (PAPER + " + y", False, r"^\[barrier\] integrand has symbols \['y'\] besides delta, x_r, k_c"),
    (PAPER, True, r"^\[barrier\] integrand has symbols \['k_c'\] besides delta, x_r, k_l, k_u"),
    ("delta**2", False, r"^\[barrier\] integrand does not vanish like delta at delta = 0: f/delta -> 0"),
    ("k_c", False, r"^\[barrier\] integrand does not vanish like delta at delta = 0: f/delta -> zoo"),
    ("delta*exp(sin(delta + x_r))", False, r"^\[barrier\] integrand does not close: SymPy could not integrate"),
    ("delta/(k_u - delta - x_r)", True, r"not a barrier: V stays bounded .* as eta1 -> k_l$"),
    ("delta*(", False, r"^\[barrier\] integrand 'delta\*\(' is not a SymPy expression"),
])
def test_planted_non_barrier_is_refused_naming_the_condition(text, asym, match):
    problems = blf.barrier_problems(text, asymmetric=asym)
    assert any(re.search(match, p) for p in problems), problems
    assert all(p.startswith("[barrier] integrand") for p in problems)
    with pytest.raises(blf.BarrierError):
        blf.barrier_derivation(text, asymmetric=asym)


def test_negated_barrier_is_also_not_a_barrier_at_either_bound():
    (msg,) = [p for p in blf.barrier_problems("-" + PAPER, asymmetric=False) if "not a barrier" in p]
    assert "V -> -oo as eta1 -> k_c" in msg and "V -> -oo as eta1 -> -k_c" in msg


@pytest.mark.parametrize("text,asym", [(SQUARED, False), (PAPER, False),
                                       ("delta*((k_u-k_l)/2)**2/((k_u-delta-x_r)*(delta+x_r-k_l))", True),
                                       ("", False), ("", True)])
def test_valid_barriers_are_accepted(text, asym):
    chk = blf.check_barrier(text, asymmetric=asym)
    assert chk.problems == ()
    if text:
        assert "g > 0 on the domain: symbolically" in chk.notes


def test_positive_definiteness_falls_back_to_a_seeded_sample_and_says_so():
    """g = (1 + eta^2)/(k^2 - eta^2) is positive but SymPy cannot decide it on the parametrised domain."""
    chk = blf.check_barrier("delta*(1 + (delta + x_r)**2)/(k_c**2 - (delta + x_r)**2)", asymmetric=False)
    assert chk.problems == ()
    assert any(f"on {blf.SAMPLES} seeded samples" in n for n in chk.notes), chk.notes
    # a sign change SymPy cannot decide either, found on the sample
    bad = blf.barrier_problems("delta*(x_r + 1/2 + (delta + x_r)**2)/(k_c**2 - (delta + x_r)**2)",
                               asymmetric=False)
    assert any("not positive definite" in p and "seeded samples" in p for p in bad), bad


def test_check_is_cached_on_the_text():
    a = blf.check_barrier(SQUARED, asymmetric=False)
    assert blf.check_barrier(SQUARED, asymmetric=False) is a


def test_user_barrier_derivation_matches_quadrature():
    """The accepted squared barrier's derivation (as the laws get it) against 30-digit quadrature."""
    d = blf.barrier_derivation(SQUARED, asymmetric=False)
    f = blf.DELTA * blf.K_C**4 / (blf.K_C**2 - (blf.DELTA + blf.X_R) ** 2) ** 2
    assert sp.simplify(d.integrand - f) == 0
    assert sp.simplify(d.rho_limit - blf.K_C**4 / (blf.K_C**2 - blf.X_R**2) ** 2) == 0
    assert sp.simplify(d.omega_limit) == 0
    Fu = blf.tviblf_function(d)
    fm = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), f, "mpmath")
    dfx = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), sp.diff(f, blf.X_R), "mpmath")
    dfk = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), sp.diff(f, blf.K_C), "mpmath")
    for z, xr, k in [(0.2, 0.1, 0.5), (1e-7, -0.2, 0.5), (-0.3, 0.05, 0.4), (0.49, 0.0, 0.5)]:
        out = dict(zip(Fu.name_out(), (float(v) for v in Fu(z, xr, k))))
        with mp.workdps(30):
            V = mp.quad(lambda s: fm(s, xr, k), [0, z])
            dVx = mp.quad(lambda s: dfx(s, xr, k), [0, z])
            dVk = mp.quad(lambda s: dfk(s, xr, k), [0, z])
        assert out["V"] == pytest.approx(float(V), rel=1e-10)
        assert out["dV_dxr"] == pytest.approx(float(dVx), rel=1e-9)
        assert out["dV_dkc"] == pytest.approx(float(dVk), rel=1e-9, abs=1e-12 * abs(float(V)))


def test_default_text_is_the_paper_s_derivation():
    assert blf.barrier_derivation("", asymmetric=False, order=8) == blf.derive_paper(order=8)
    assert blf.barrier_derivation("", asymmetric=True, order=8) == blf.derive_asymmetric_default(order=8)
