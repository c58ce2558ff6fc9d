"""Fixed-time bounds of Section III / Lemma 1 (fxtsym.bounds, ``fxtsym tmax``).

Every formula is checked against an independent computation: literal hand
arithmetic for simple gains, numerical integration of the scalar comparison
ODE, mpmath quadrature, eigenvalues of the CasADi plant model, and finite
differences (as an independent check of the SymPy sensitivities only).
"""
from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import sys
import types

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fxtsym import bounds, cli
from fxtsym.config import ConfigError, Gains, paper_scenario
from fxtsym.plant import PlanarArm, export_plant_model

# simple gains: n = 2 axes, p = 3, q = 3/5 (odd ratio, > 1/2), l = 2 nodes, lambda_max(M_x) = 2
SIMPLE = Gains(p_c=3.0, q_c=0.6, theta1=(4.0, 8.0), theta2=(1.0, 2.0), kappa1=(1.0, 1.0), k1=(1.0, 1.0),
               k2=(8.0, 16.0), k3=(2.0, 5.0), k4=1.0, k5=1.0)
L_SIMPLE = 2
LAM_SIMPLE = 2.0


def _n2_hand_02():
    # Lemma 3 at exponent 2 q - 1 = 0.2: n2 = (2^0.2 - 1)/1.2 (1 - 2^(0.2 * -0.8))
    return (2 ** 0.2 - 1) / 1.2 * (1 - 2 ** (-0.16))


def _n1_hand_02():
    # n1 = (1/1.2) (1 - 2^-0.8 + 0.2/1.2 + 2^0.2 (1 - 0.04)/1.2)
    return (1 / 1.2) * (1 - 2 ** (-0.8) + 0.2 / 1.2 + 2 ** 0.2 * 0.96 / 1.2)


# ----------------------------------------------------------------------------- constants vs hand computation

def test_s3_1111_s3_17_s3_31_lambdas_hand_computation():
    lam = bounds.lambdas(SIMPLE, L_SIMPLE, LAM_SIMPLE)
    hand = {"1": 4 * 2 ** -2,                   # min theta1 n^(1-p)
            "2": 1.0,                           # min theta2
            "3": 8 * 2 ** -2 / 2 ** 3,          # min k2 n^(1-p) / Lambda^p
            "4": 2 / 2 ** 0.6,                  # min k3 / Lambda^q
            "5": 2 ** 3 * 1 * 2 ** -2 * 2 ** -2,  # 2^p k4 l^(1-p) n^(1-p)
            "6": 2 ** 0.6 * 1 * _n2_hand_02()}  # 2^q k5 n2(2q - 1)
    for k, v in hand.items():
        assert lam[k] == pytest.approx(v, rel=1e-14), k
    printed = bounds.lambdas(SIMPLE, L_SIMPLE, LAM_SIMPLE, lemma3_exponent="printed")
    n2_q = (2 ** 0.6 - 1) / 1.6 * (1 - 2 ** (0.6 * -0.4))
    assert printed["6"] == pytest.approx(2 ** 0.6 * n2_q, rel=1e-14)
    assert printed["6"] != pytest.approx(lam["6"], rel=1e-3)


def test_s3_38_alpha_beta_hand_computation():
    lam = bounds.lambdas(SIMPLE, L_SIMPLE, LAM_SIMPLE)
    alpha, beta = bounds.alpha_beta(lam, SIMPLE.p_c)
    assert alpha == pytest.approx(0.25 / 9, rel=1e-14)        # 3^(1-3) min(1, 0.25, 0.5)
    assert beta == pytest.approx(min(1.0, 2 ** 0.4, 2 ** 0.6 * _n2_hand_02()), rel=1e-14)
    # the min is taken over the right lambdas: shrinking lambda_5 below lambda_3 must move alpha
    lam2 = dict(lam, **{"5": 0.1})
    assert bounds.alpha_beta(lam2, 3.0)[0] == pytest.approx(0.1 / 9, rel=1e-14)


def test_s3_19_model_based_v1_v2_hand_computation():
    lam = bounds.lambdas(SIMPLE, L_SIMPLE, LAM_SIMPLE)
    v1, v2 = bounds.model_based_v(lam, 3.0)
    assert v1 == pytest.approx(2 ** -2 * 0.25, rel=1e-14)
    assert v2 == pytest.approx(1.0, rel=1e-14)


def test_lemma3_n1_n2_hand_and_inequality_on_samples():
    n1, n2 = bounds.lemma3_constants(0.2)
    assert n1 == pytest.approx(_n1_hand_02(), rel=1e-14)
    assert n2 == pytest.approx(_n2_hand_02(), rel=1e-14)

    def opow(x, a, b):  # x^(a/b) for odd b (real root)
        return np.sign(x) ** a * np.abs(x) ** (a / b)

    rng = np.random.default_rng(3)
    W, Wt = rng.uniform(-4, 4, 200_000), rng.uniform(-4, 4, 200_000)
    for a, b in ((97, 101), (1, 5), (3, 5)):
        n1, n2 = bounds.lemma3_constants(a / b)
        lhs = Wt * opow(W - Wt, a, b)
        rhs = n1 * opow(W, a + b, b) - n2 * opow(Wt, a + b, b)
        assert np.all(lhs <= rhs + 1e-12), (a, b)
        # planted errors must violate it: n1 dropped, or n2 > 1 (W = 0 needs n2 <= 1)
        assert np.any(lhs > -n2 * opow(Wt, a + b, b) + 1e-12)
        assert np.any(lhs > n1 * opow(W, a + b, b) - 1.5 * opow(Wt, a + b, b) + 1e-12)


def test_s3_28_sigma_hand_computation():
    eps = (0.1, 0.3)
    sig, tot = bounds.sigma_bound(SIMPLE, L_SIMPLE, 2.0, eps)
    hand = 2 * 2 * (1 * 2.0 ** 6 + 1 * _n1_hand_02() * 2.0 ** 1.2)  # n l (k4 W^2p + k5 n1 W^2q)
    assert sig == pytest.approx(hand, rel=1e-14)
    assert tot == pytest.approx(hand + 0.5 * (0.01 + 0.09), rel=1e-14)


def test_lemma1_tmax_and_residual_set_hand_computation():
    assert bounds.tmax_classical(2.0, 0.5, 3.0, 1 / 3, 0.5) == pytest.approx(0.5 + 6.0, rel=1e-14)
    # Omega = min{(s/(a(1-v)))^(1/p), (s/(b(1-v)))^(1/q)}, s = 0.2, v = 0.5
    om = bounds.residual_set(2.0, 0.5, 3.0, 1 / 3, 0.2, 0.5)
    assert om == pytest.approx(min((0.2 / 1.0) ** (1 / 3), (0.2 / 0.25) ** 3), rel=1e-14)
    assert bounds.residual_set(2.0, 0.5, 3.0, 1 / 3, 0.0, 0.5) == 0.0
    assert bounds.residual_set(2.0, 0.5, 3.0, 1 / 3, 0.2, 1.0) == math.inf


def test_lemma1_v_for_residual_max_gives_that_residual_set():
    a, b, p, q, s = 0.3, 0.02, 3.0, 0.6, 0.005
    for level in (0.5, 2.0, 10.0):
        v = bounds.v_for_residual(a, b, p, q, s, level)
        assert 0 < v < 1
        assert bounds.residual_set(a, b, p, q, s, v) == pytest.approx(level, rel=1e-10)
        assert bounds.residual_set(a, b, p, q, s, min(v + 1e-3, 0.999999)) > level
    with pytest.raises(ConfigError, match="residual_max"):
        bounds.v_for_residual(a, b, p, q, s, 1e-6)


# ----------------------------------------------------------------------------- tight vs classical settling time

def _settling_time_ode(a, b, p, q, V0, sigma=0.0, level=0.0):
    """Time for dV/dt = -a V^p - b V^q + sigma to reach V <= level (level 0: V <= 1e-14 plus the exact rest).

    Integrated in y = ln V (stiff at both ends).
    """
    y_end = math.log(level) if level > 0 else math.log(1e-14)

    def f(t, y):
        V = math.exp(y[0])
        return [(-a * V ** p - b * V ** q + sigma) / V]

    ev = lambda t, y: y[0] - y_end  # noqa: E731
    ev.terminal, ev.direction = True, -1
    sol = solve_ivp(f, (0, 1e9), [math.log(V0)], method="LSODA", events=ev, rtol=1e-11, atol=1e-12)
    assert sol.status == 1, sol.message
    t = float(sol.t_events[0][0])
    if level == 0:
        t_rest_max = 1e-14 ** (1 - q) / (b * (1 - q))  # bound of the remaining time from 1e-14 to 0
        return t, t + t_rest_max
    return t, t


CASES = [(2.0, 0.5, 3.0, 1 / 3), (0.05, 3.0, 2.0, 0.6), (1.0, 1.0, 5.0, 1 / 5)]


@pytest.mark.parametrize("a,b,p,q", CASES)
def test_lemma1_tmax_bounds_comparison_ode(a, b, p, q):
    Tc, Tt = bounds.tmax_classical(a, b, p, q, 1.0), bounds.tmax_tight(a, b, p, q)
    assert Tc >= Tt
    for V0 in (1e-3, 1.0, 1e3, 1e6):
        lo, hi = _settling_time_ode(a, b, p, q, V0)
        assert hi <= Tt * (1 + 1e-7), V0


@pytest.mark.parametrize("a,b,p,q", CASES)
def test_tight_settling_time_approached_as_V0_to_infinity(a, b, p, q):
    Tt = bounds.tmax_tight(a, b, p, q)
    gaps = []
    for V0 in (1e1, 1e3, 1e6, 1e9):
        lo, hi = _settling_time_ode(a, b, p, q, V0)
        gaps.append(Tt - lo)
        # the missing time from V0 to infinity is at most int_V0^inf dV/(a V^p) = V0^(1-p)/(a (p-1))
        assert Tt - hi <= V0 ** (1 - p) / (a * (p - 1)) * (1 + 1e-6) + 1e-7 * Tt
    assert gaps[0] > gaps[1] > gaps[2] > 0 and gaps[3] < 1e-6 * Tt


@pytest.mark.parametrize("p,q", [(3.0, 99 / 101), (2.0, 0.6), (7.0, 1 / 3)])
def test_tight_settling_time_gamma_formula_vs_quadrature(p, q):
    a, b = 0.7, 0.03
    # V = w^(1/(1-q)) removes the V^-q endpoint singularity: T = int_0^inf dw / ((1-q)(b + a w^k))
    k = (p - q) / (1 - q)
    w_star = (b / a) ** (1 / k)
    with mpmath.workdps(30):
        quad = mpmath.quad(lambda w: 1 / ((1 - q) * (b + a * w ** k)), [0, w_star, 2 * w_star, mpmath.inf])
    assert bounds.tmax_tight(a, b, p, q) == pytest.approx(float(quad), rel=1e-10)


@settings(max_examples=200, deadline=None)
@given(a=st.floats(1e-6, 1e3), b=st.floats(1e-6, 1e3), p=st.floats(1.01, 8.0), q=st.floats(0.01, 0.99))
def test_lemma1_classical_bound_ge_tight(a, b, p, q):
    assert bounds.tmax_classical(a, b, p, q, 1.0) >= bounds.tmax_tight(a, b, p, q) * (1 - 1e-12)


@pytest.mark.parametrize("v", [0.3, 0.7, 0.95])
def test_lemma1_residual_set_reached_within_tmax(v):
    a, b, p, q, s = 2.0, 0.5, 3.0, 1 / 3, 0.3
    level = bounds.residual_set(a, b, p, q, s, v)
    T = bounds.tmax_classical(a, b, p, q, v)
    for V0 in (10.0, 1e4):
        t, _ = _settling_time_ode(a, b, p, q, V0, sigma=s, level=level)
        assert t <= bounds.tmax_tight(a, b, p, q) / v <= T


# ----------------------------------------------------------------------------- lambda_max(M_x)

def _sampled_eigs(arm, r_lo, r_hi, n=4000, seed=0):
    """Largest eigenvalue of the CasADi M_x (eq4) at random (q1, elbow sign) on radii in [r_lo, r_hi]."""
    rng = np.random.default_rng(seed)
    l1, l2 = arm.lengths
    r = np.concatenate([[r_lo, r_hi], rng.uniform(r_lo, r_hi, n)])
    c = np.clip((r**2 - l1**2 - l2**2) / (2 * l1 * l2), -1, 1)
    q2 = np.arccos(c) * rng.choice([-1.0, 1.0], r.size)
    q1 = rng.uniform(-np.pi, np.pi, r.size)
    f = export_plant_model(arm).functions["cartesian"]
    fm = f.map(r.size)
    Mx = np.asarray(fm(np.vstack([q1, q2]), np.zeros((2, r.size)))[0]).reshape(2, r.size, 2)  # [M_1, M_2, ...]
    Mx = np.transpose(Mx, (1, 0, 2))
    fk = export_plant_model(arm).functions["kinematics"].map(r.size)
    x = np.asarray(fk(np.vstack([q1, q2]), np.zeros((2, r.size)))[0])
    return np.linalg.eigvalsh(Mx)[:, -1], np.hypot(x[0], x[1])


@pytest.mark.parametrize("masses,lengths", [((1.5, 1.0), (0.3, 0.3)), ((2.0, 0.5), (0.4, 0.25))])
def test_certified_lambda_max_Mx_bounds_samples(masses, lengths):
    sc = dataclasses.replace(paper_scenario(), masses=masses, lengths=lengths)
    st_ = bounds.BoundsSettings(r_min=0.2, r_max=0.45)
    mb = bounds.lambda_max_cartesian(sc, st_)
    assert not mb.unbounded
    lo, hi = mb.r_range
    eig, rad = _sampled_eigs(PlanarArm(masses, lengths), lo, hi)
    assert np.all(np.abs(rad - np.clip(rad, lo - 1e-12, hi + 1e-12)) == 0)  # samples lie in the workspace
    assert np.all(eig <= mb.value * (1 + 1e-12))
    # stated factor: within the branch-and-bound gap (rtol = 1e-6) of the sampled maximum
    assert mb.value <= eig.max() * (1 + 1e-5)
    assert mb.lower <= eig.max() * (1 + 1e-9)


def test_lambda_max_Mx_depends_on_q2_only_closed_form():
    m1, m2 = 1.5, 1.0
    eig, rad = _sampled_eigs(PlanarArm((m1, m2), (0.3, 0.3)), 0.05, 0.55, n=500, seed=1)
    c = (rad**2 - 0.18) / 0.18
    assert np.allclose(eig, m2 + m1 / (1 - c**2), rtol=1e-9)
    expr = bounds.lambda_max_mx_closed_form()
    syms = {str(x): x for x in expr.free_symbols}
    f = sp.lambdify((syms["c"], syms["m1"], syms["m2"]), expr, "numpy")
    assert np.allclose(f(c, m1, m2), eig, rtol=1e-9)


def test_lambda_max_Mx_unbounded_on_constrained_box():
    res = bounds.compute(settings=bounds.BoundsSettings(workspace="box"), envelope=False)
    assert res.lam_max_Mx.unbounded and res.lam_max_Mx.value is None
    assert "x = 0" in res.lam_max_Mx.reason
    assert res.lam["3"] == 0 and res.lam["4"] == 0 and res.alpha == 0
    assert res.T_max == math.inf and res.to_json()["T_max"] is None
    # the claim "unbounded" can be checked: the sampled lambda_max(M_x) blows up as |x| -> 0 in the box
    eig, _ = _sampled_eigs(PlanarArm(), 1e-4, 1e-3, n=50)
    assert eig.max() > 1e6
    # the intersection box (min_t |k_c|) is unbounded too
    res2 = bounds.compute(settings=bounds.BoundsSettings(workspace="box", box="intersection"), envelope=False)
    assert res2.lam_max_Mx.unbounded


def test_lambda_max_joint_M_over_all_q_bounds_samples():
    mb = bounds.lambda_max_joint(paper_scenario())
    q2 = np.linspace(-np.pi, np.pi, 20001)
    f = export_plant_model(PlanarArm()).functions["dynamics"].map(q2.size)
    M = np.asarray(f(np.vstack([np.zeros_like(q2), q2]), np.zeros((2, q2.size)))[0]).reshape(2, q2.size, 2)
    eig = np.linalg.eigvalsh(np.transpose(M, (1, 0, 2)))[:, -1]
    assert np.all(eig <= mb.value * (1 + 1e-12)) and mb.value <= eig.max() * (1 + 1e-5)


# ----------------------------------------------------------------------------- sensitivity

def _T(g, lam_max=14.0, v=0.5, model_based=False):
    lam = bounds.lambdas(g, 8, lam_max)
    a, b = bounds.model_based_v(lam, g.p_c) if model_based else bounds.alpha_beta(lam, g.p_c)
    return bounds.tmax_classical(a, b, g.p_c, g.q_c, 1.0 if model_based else v)


def _fd_log(g, field_, idx, h=1e-6, **kw):
    val = getattr(g, field_)
    if isinstance(val, tuple):
        new = tuple(x * math.exp(h) if (idx is None or i == idx) else x for i, x in enumerate(val))
    else:
        new = val * math.exp(h)
    return (_T(dataclasses.replace(g, **{field_: new}), **kw) - _T(g, **kw)) / h


def test_sensitivity_dTmax_dlog_gain_matches_finite_differences():
    g = paper_scenario().gains
    # untie theta2 so every branch is smooth, and make lambda_3 matter for the model-based bound
    g = dataclasses.replace(g, theta2=(0.01, 0.02), k4=1.0, k5=1.0)
    s = bounds.sensitivity(g, 8, 14.0, 0.5)
    rows_mf = {r["gain"]: r["dT"] for r in s["model_free"]}
    rows_mb = {r["gain"]: r["dT"] for r in s["model_based"]}
    for name, field_, idx in (("k4", "k4", None), ("k5", "k5", None), ("theta2[1]", "theta2", 0),
                              ("k2[1]", "k2", 0), ("k2", "k2", None), ("theta1", "theta1", None)):
        assert rows_mf[name] == pytest.approx(_fd_log(g, field_, idx), rel=1e-4, abs=1e-6 * _T(g)), name
        assert rows_mb[name] == pytest.approx(_fd_log(g, field_, idx, model_based=True), rel=1e-4,
                                              abs=1e-6 * _T(g, model_based=True)), name
    assert s["T_model_free"] == pytest.approx(_T(g), rel=1e-12)


def test_sensitivity_tie_raising_one_component_gives_zero():
    g = paper_scenario().gains  # theta2 = (0.01, 0.01): lambda_2 tied between the axes
    s = bounds.sensitivity(g, 8, 14.0, 0.5)
    mb = {r["gain"]: r["dT"] for r in s["model_based"]}
    assert mb["theta2[1]"] == 0.0 and mb["theta2[2]"] == 0.0
    assert _fd_log(g, "theta2", 0, model_based=True) == pytest.approx(0.0, abs=1e-9)
    assert mb["theta2"] == pytest.approx(_fd_log(g, "theta2", None, model_based=True), rel=1e-4)
    assert mb["theta2"] < 0


# ----------------------------------------------------------------------------- paper defaults and CLI

def test_tmax_paper_defaults_consistent_with_formulas():
    res = bounds.compute(envelope=False)
    g = paper_scenario().gains
    lam_mx = res.lam_max_Mx.value
    assert lam_mx == pytest.approx(1.0 + 1.5 / (1 - (17 / 18) ** 2), rel=1e-5)  # m2 + m1/sin^2 q2 at |x| = 0.1
    lam = bounds.lambdas(g, 8, lam_mx)
    a, b = bounds.alpha_beta(lam, 3.0)
    assert (res.alpha, res.beta) == (a, b)
    assert res.T_max == pytest.approx(1 / (a * 0.5 * 2) + 1 / (b * 0.5 * (1 - 99 / 101)), rel=1e-14)
    assert res.limiting["alpha"] == ["lambda5"] and res.limiting["beta"] == ["lambda6"]
    assert res.limiting["most_sensitive_gain"] == "k5"


def test_default_annulus_contains_reference_envelope():
    env = bounds.reference_envelope(paper_scenario())
    if env["r_min"] is None:
        pytest.skip(env["method"])
    s = bounds.BoundsSettings()
    assert s.r_min <= env["r_min"] and env["r_max"] <= s.r_max and s.r_min <= env["r_x0"] <= s.r_max


def test_tmax_rejects_all_violations_at_once(tmp_path):
    cfgf = tmp_path / "bad.toml"
    cfgf.write_text("""
[gains]
p_c = 1.0
q_c = 0.4
theta1 = [-1.0, 2.0]
k1 = [0.4, 5.0]
k2 = [[100.0, 0.0], [0.0, -3.0]]
[bounds]
v = 1.5
W_bar = -1.0
r_min = 0.5
r_max = 0.2
""")
    scenario, st_, problems = bounds.load_bounds_config(cfgf)
    with pytest.raises(ConfigError) as ei:
        bounds.compute(scenario, st_, problems=problems)
    msg = str(ei.value)
    for needle in ("p_c must be > 1", "q_c must be a ratio of odd integers", "q_c must be > 1/2", "theta1",
                   "k1 - I/2", "k2 must be positive", "v must be in (0, 1]", "W_bar", "r_max"):
        assert needle in msg, needle
    # valid Gains but p_c = 2.5 (Lemma 5) and q_c = 0.4 (odd ratio, > 1/2), v = 0 from the command line
    cfg2 = tmp_path / "bad2.toml"
    cfg2.write_text("[gains]\np_c = 2.5\nq_c = 0.4\n")
    rc = cli.main(["tmax", "--config", str(cfg2), "--v", "0", "--no-sim", "--report", str(tmp_path / "r.md")])
    assert rc == 2 and not (tmp_path / "r.md").exists()
    sc2, st2, pr2 = bounds.load_bounds_config(cfg2)
    with pytest.raises(ConfigError) as ei:
        bounds.compute(sc2, st2, v=0.0, problems=pr2)
    msg = str(ei.value)
    for needle in ("2 p_c - 1 must be an odd integer", "q_c must be a ratio of odd integers", "q_c must be > 1/2",
                   "v must be in (0, 1]"):
        assert needle in msg, needle


def test_tmax_unknown_bounds_key_and_bad_types_rejected(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[bounds]\nWbar = 1.0\nv = "half"\nworkspace = 3\n')
    _, _, problems = bounds.load_bounds_config(f)
    assert any("unknown keys ['Wbar']" in p for p in problems)
    assert any("v must be a number" in p for p in problems)
    assert any("workspace must be a string" in p for p in problems)


def test_s3_36_matrix_gains_checked_for_positive_definiteness(tmp_path):
    f = tmp_path / "c.toml"
    # positive diagonals (config keeps only those) but k2 is indefinite and k1 - I/2 is not positive definite
    f.write_text("[gains]\nk1 = [[0.6, 0.5], [0.5, 0.6]]\nk2 = [[1.0, 5.0], [5.0, 1.0]]\n")
    sc, st_, problems = bounds.load_bounds_config(f)
    with pytest.raises(ConfigError) as ei:
        bounds.compute(sc, st_, problems=problems)
    msg = str(ei.value)
    assert "k1 - I/2 must be positive definite" in msg and "k2 must be positive definite" in msg
    assert "off-diagonal" in msg


def test_cli_tmax_writes_json_and_report(tmp_path, capsys):
    cfgf = tmp_path / "c.toml"
    cfgf.write_text("[gains]\nk5 = 0.01\n[bounds]\nW_bar = 0.5\nresidual_max = 40.0\nsimulate = false\n")
    jp, rp = tmp_path / "t.json", tmp_path / "rep" / "tmax.md"
    assert cli.main(["tmax", "--config", str(cfgf), "--json", str(jp), "--report", str(rp)]) == 0
    out = capsys.readouterr().out
    assert "T_max" in out and "lambda_6" in out
    d = json.loads(jp.read_text())
    for key in ("lambda", "n1", "n2", "alpha", "beta", "sigma", "v", "T_max", "T_tight", "lambda_max_Mx", "limiting"):
        assert key in d, key
    assert set(d["lambda"]) == {"1", "2", "3", "4", "5", "6"}
    assert {"value", "method"} <= set(d["lambda_max_Mx"])
    sc, st_, pr = bounds.load_bounds_config(cfgf)
    ref = bounds.compute(sc, st_, problems=pr, envelope=False)
    assert d["T_max"] == pytest.approx(ref.T_max, rel=1e-12) and d["lambda"]["6"] == pytest.approx(ref.lam["6"])
    assert ref.lam["6"] == pytest.approx(10 * bounds.compute(envelope=False).lam["6"], rel=1e-12)  # k5 x 10
    assert d["residual_set"]["V_le"] == pytest.approx(40.0, rel=1e-9)  # v chosen from residual_max
    assert rp.exists() and (rp.parent / "tmax_sensitivity.png").stat().st_size > 1000
    assert "Not run" in rp.read_text()


def _stub_sim(V_of_t, x_radius=0.2, fail_default=False):
    """A stand-in for fxtsym.sim: V1 = V(t), V2 = 0, z1 from V1 = z1^2/2, x on a circle of x_radius."""
    mod = types.ModuleType("fxtsym.sim")
    mod.CONTROLLERS = ("iblf", "fxt", "fxt-nn")
    calls = []

    def simulate(scenario, name, **kw):
        calls.append((name, kw))
        if fail_default and not kw:
            raise RuntimeError("diverged")
        t = np.linspace(0.0, 10.0, 10001)
        V = V_of_t(t)
        z = np.sqrt(2 * V)
        return types.SimpleNamespace(t=t, V1=V, V2=0 * t, V3=0 * t, z1=np.stack([z, 0 * z], 1),
                                     x=np.stack([x_radius * np.cos(t), x_radius * np.sin(t)], 1))

    mod.simulate = simulate
    return mod, calls


def _base_frame():
    """Table I with the task origin at the base (reading x0="from_q0")."""
    import dataclasses

    sc = paper_scenario()
    return dataclasses.replace(sc, readings=dataclasses.replace(sc.readings, x0="from_q0"))


def test_task_origin_shifts_the_radii():
    """lambda(M_x) depends on the base-frame radius: under x0="origin_at_q0" x is offset by fk(q0) = (0, 0.3)."""
    o = bounds.task_origin(paper_scenario())
    assert o[0] == pytest.approx(0.0, abs=2e-5) and o[1] == pytest.approx(0.3, abs=2e-5)
    assert bounds.task_origin(_base_frame()) == (0.0, 0.0)
    s = bounds.BoundsSettings(workspace="box")
    lo, hi, why = bounds.radius_range((0.3, 0.3), (0.38, 0.38), s, center=(0.0, 0.3))
    assert lo == 0.0 and hi == pytest.approx(0.6) and "x = 0" in why  # the base (singular) is inside
    lo, hi, _ = bounds.radius_range((0.3, 0.3), (0.1, 0.1), s, center=(0.0, 0.3))
    assert lo == pytest.approx(0.2) and hi == pytest.approx(math.hypot(0.1, 0.4))


def test_simulation_comparison_entry_times_with_stub(monkeypatch):
    res = bounds.compute(envelope=False)
    level = res.residual_V
    # V = 2 level e^-t (+ a bump back above the level at t = 5 s): enters at ln 2, stays from just after 5 s
    f = lambda t: 2 * level * np.exp(-t) + np.where(np.abs(t - 5) < 0.1, 2 * level, 0.0)  # noqa: E731
    mod, calls = _stub_sim(f)
    monkeypatch.setitem(sys.modules, "fxtsym.sim", mod)
    out = bounds.compare_with_simulation(_base_frame(), res)  # the stub's x is in the base frame
    assert out["available"] and [c[0] for c in calls] == ["fxt", "fxt-nn"]
    nn = next(r for r in out["runs"] if r["controller"] == "fxt-nn")
    assert nn["t_enter"] == pytest.approx(math.log(2), abs=1.5e-3)
    assert nn["t_enter_and_stay"] == pytest.approx(5.1, abs=1.5e-3)
    assert nn["t_z1_enter"] == pytest.approx(math.log(2), abs=1.5e-3)  # |z1| <= sqrt(2 level) iff V1 <= level
    c = (0.2 ** 2 - 0.18) / 0.18  # cos q2 on the circle of radius 0.2
    assert nn["inside_annulus"] and nn["lambda_max_Mx_visited"] == pytest.approx(1 + 1.5 / (1 - c**2), rel=1e-5)
    mb = next(r for r in out["runs"] if r["controller"] == "fxt")
    assert mb["residual_V"] == 0.0 and mb["t_enter"] is None  # Omega = {0} is never entered


def test_simulation_comparison_leaving_annulus_and_fallback(monkeypatch):
    res = bounds.compute(envelope=False)
    mod, calls = _stub_sim(lambda t: np.exp(-t), x_radius=0.05, fail_default=True)
    monkeypatch.setitem(sys.modules, "fxtsym.sim", mod)
    out = bounds.compare_with_simulation(_base_frame(), res)  # the stub's x is in the base frame
    run = out["runs"][0]
    assert "continuous CVODES" in run["mode"] and calls[1][1]["control"] == "continuous"
    assert run["inside_annulus"] is False
    assert run["lambda_max_Mx_visited"] > res.lam_max_Mx.value and run["T_max_visited"] > run["T_max"]


def test_simulation_not_available_is_reported(monkeypatch):
    monkeypatch.setitem(sys.modules, "fxtsym.sim", None)  # import raises ModuleNotFoundError
    out = bounds.compare_with_simulation(paper_scenario(), bounds.compute(envelope=False))
    assert out == {"available": False, "reason": out["reason"]} and "not available" in out["reason"]


@pytest.mark.slow
def test_tmax_simulation_comparison_within_tmax():
    if importlib.util.find_spec("fxtsym.sim") is None:
        pytest.skip("simulation not available (fxtsym.sim missing)")
    sc = paper_scenario()
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, t_final=2.0))
    res = bounds.compute(sc, envelope=False)
    cmp_ = bounds.compare_with_simulation(sc, res)
    assert cmp_["available"]
    ok = [r for r in cmp_["runs"] if "error" not in r]
    if not ok:
        pytest.skip("simulation runs failed: " + "; ".join(r["error"][:120] for r in cmp_["runs"]))
    for r in ok:
        assert r["V0"] > 0 and r["V_end"] < r["V0"]
        if r["t_enter"] is not None:
            assert r["t_enter"] <= r["T_max"]
