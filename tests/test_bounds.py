"""Fixed-time bounds of Section III / Lemma 1 (fxtsym.bounds, ``fxtsym tmax``).

Every formula is checked against an independent computation: literal hand
arithmetic for simple gains, numerical integration of the scalar comparison
ODE, mpmath quadrature, eigenvalues of the CasADi plant and task models at
points found independently (inverse kinematics, NumPy), and finite
differences (as an independent check of the SymPy sensitivities only).
"""
from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import json
import math
import pkgutil
import types

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fxtsym import bounds, cli, config
from fxtsym.config import ConfigError, Gains, paper_scenario
from fxtsym.models.plant import PlanarArm, export_plant_model
from fxtsym.models.task import task_model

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
    sc = paper_scenario()
    sc = dataclasses.replace(sc, plant=dataclasses.replace(sc.plant, masses=masses, lengths=lengths))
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


def test_per_run_rate_constants_equal_compute_at_each_gain_point():
    """What a campaign's workers compute per run from the shipped gain-free constants (issue 20) is what
    ``compute`` gives, to the bit, at several gain points, both laws, and each way of choosing Lemma 1's v; a
    structure of another arm (planted: lambda_max(M_x) 1 % off) is not."""
    from fxtsym.bounds import _rate_constants as R

    sc = paper_scenario()
    g = sc.gains
    cases = [sc, dataclasses.replace(sc, gains=dataclasses.replace(g, k2=(50.0, 2000.0), theta1=(3.0, 20.0))),
             dataclasses.replace(sc, gains=dataclasses.replace(g, k4=0.01, k5=0.002)),
             dataclasses.replace(sc, bounds=dataclasses.replace(sc.bounds, residual_max=50.0)),
             dataclasses.replace(sc, bounds=dataclasses.replace(sc.bounds, v=0.7))]
    st = R.structure_constants(sc)
    assert st.problems == () and st.c_up == 1.0
    seen = set()
    for s in cases:
        r = bounds.compute(s, envelope=False)
        assert st.lam_max_mx == r.lam_max_Mx.estimate
        nn = R.rate_constants(s, True, R.structure_constants(s))
        mb = R.rate_constants(s, False, R.structure_constants(s))
        assert nn == {"which": "model_free_nn", "alpha": r.alpha, "beta": r.beta, "p": r.p, "q": r.q,
                      "sigma": r.sigma_total, "residual_V": r.residual_V, "T_max": r.T_max}
        assert mb == {"which": "model_based", "alpha": r.model_based["v1"], "beta": r.model_based["v2"], "p": r.p,
                      "q": r.q, "sigma": 0.0, "residual_V": 0.0, "T_max": r.model_based["T_max"]}
        seen.add((nn["T_max"], mb["T_max"]))
    assert len(seen) == len(cases)  # every case is another point: the equalities are not of one number
    off = R.StructureConstants((), st.lam_max_mx * 1.01, st.c_up)
    assert R.rate_constants(sc, False, off)["T_max"] != R.rate_constants(sc, False, st)["T_max"]
    # refused as compute refuses (the workspace part comes from the structure, the exponents from the gains)
    bad = dataclasses.replace(sc, gains=dataclasses.replace(g, p_c=2.5))
    with pytest.raises(ConfigError, match="2 p_c - 1 must be an odd integer"):
        R.rate_constants(bad, False, st)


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
    # the scenario's own conditions: every table, all at once, by the one settings model
    with pytest.raises(ConfigError) as ei:
        config.load(cfgf)
    msg = str(ei.value)
    for needle in ("[gains] p_c must be > 1", "[gains] theta1", "[gains] k1 - I/2", "[gains] k2 must be positive",
                   "[bounds] v must be in (0, 1]", "[bounds] W_bar", "[bounds] r_max"):
        assert needle in msg, needle
    rc = cli.main(["tmax", "--config", str(cfgf), "--no-sim", "--report", str(tmp_path / "r0.md")])
    assert rc == 2 and not (tmp_path / "r0.md").exists()
    # what tmax needs beyond: the lemma conditions (q_c = 0.75 = 3/4, p_c = 2.5) and --v, all at once
    # (q_c > 1/2 is a condition of the laws themselves, refused by config.load: see above)
    with pytest.raises(ConfigError, match=r"\[gains\] q_c must be > 1/2"):
        config.from_dict({"gains": {"q_c": 0.4}})
    cfg2 = tmp_path / "bad2.toml"
    with pytest.raises(ConfigError, match=r"\[gains\] q_c must be a ratio of odd integers"):
        config.from_dict({"gains": {"q_c": 0.75}})  # a condition of the settings since issue 13
    cfg2.write_text("[gains]\np_c = 2.5\n")
    rc = cli.main(["tmax", "--config", str(cfg2), "--v", "0", "--no-sim", "--report", str(tmp_path / "r.md")])
    assert rc == 2 and not (tmp_path / "r.md").exists()
    sc2 = config.load(cfg2)
    problems = bounds.tmax_problems(sc2, v=0.0)
    with pytest.raises(ConfigError) as ei:
        bounds.compute(sc2, v=0.0)
    msg = str(ei.value)
    assert ei.value.problems == problems
    for needle in ("[gains] p_c: 2 p_c - 1 must be an odd integer", "--v must be in (0, 1]"):
        assert needle in msg, needle
    # and the valid paper scenario has none
    assert bounds.tmax_problems(paper_scenario()) == []


def test_tmax_unknown_bounds_key_and_bad_types_rejected(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[bounds]\nWbar = 1.0\n')
    with pytest.raises(ConfigError) as ei:
        config.load(f)
    assert any("[bounds] has unknown keys ['Wbar']" in p for p in ei.value.problems)
    f.write_text('[bounds]\nv = "half"\nworkspace = 3\nmax_cells = 2.5\nsimulate = "yes"\n')
    with pytest.raises(ConfigError) as ei:
        config.load(f)
    problems = ei.value.problems
    for needle in ("[bounds] v must be a number", "[bounds] workspace must be a string",
                   "[bounds] max_cells must be an integer", "[bounds] simulate must be a boolean"):
        assert any(needle in p for p in problems), needle


def test_s3_36_matrix_gains_checked_for_positive_definiteness(tmp_path):
    f = tmp_path / "c.toml"
    # positive diagonals but k2 is indefinite and k1 - I/2 is not positive definite
    f.write_text("[gains]\nk1 = [[0.6, 0.5], [0.5, 0.6]]\nk2 = [[1.0, 5.0], [5.0, 1.0]]\n")
    with pytest.raises(ConfigError) as ei:
        config.load(f)
    msg = str(ei.value)
    assert "[gains] k1 - I/2 must be positive definite" in msg and "[gains] k2 must be positive definite" in msg
    assert "must be a diagonal matrix" in msg  # the off-diagonal entries are refused, not dropped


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
    ref = bounds.compute(config.load(cfgf), envelope=False)
    assert d["T_max"] == pytest.approx(ref.T_max, rel=1e-12) and d["lambda"]["6"] == pytest.approx(ref.lam["6"])
    assert ref.lam["6"] == pytest.approx(10 * bounds.compute(envelope=False).lam["6"], rel=1e-12)  # k5 x 10
    assert d["residual_set"]["V_le"] == pytest.approx(40.0, rel=1e-9)  # v chosen from residual_max
    assert rp.exists() and (rp.parent / "tmax_sensitivity.png").stat().st_size > 1000
    assert "Not run" in rp.read_text()
    assert d["certified"] is True and d["lambda_max_Mx"]["status"] == "certified"
    assert not list(tmp_path.glob("**/.*.tmp")) and not list(rp.parent.glob(".tmax*"))  # no temp files left


def _stub_sim(V_of_t, x_radius=0.2, fail_default=False):
    """A stand-in for fxtsym.sim.simulate: V1 = V(t), V2 = 0, z1 from V1 = z1^2/2, x on a circle of x_radius."""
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

    return simulate, calls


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


def test_simulation_comparison_entry_times_with_stub():
    res = bounds.compute(envelope=False)
    level = res.residual_V
    # V = 2 level e^-t (+ a bump back above the level at t = 5 s): enters at ln 2, stays from just after 5 s
    f = lambda t: 2 * level * np.exp(-t) + np.where(np.abs(t - 5) < 0.1, 2 * level, 0.0)  # noqa: E731
    stub, calls = _stub_sim(f)
    out = bounds.compare_with_simulation(_base_frame(), res, simulate=stub)  # the stub's x is in the base frame
    assert out["available"] and [c[0] for c in calls] == ["fxt", "fxt-nn"]  # the registry's fixed-time laws
    nn = next(r for r in out["runs"] if r["controller"] == "fxt-nn")
    assert nn["t_enter"] == pytest.approx(math.log(2), abs=1.5e-3)
    assert nn["t_enter_and_stay"] == pytest.approx(5.1, abs=1.5e-3)
    assert nn["t_z1_enter"] == pytest.approx(math.log(2), abs=1.5e-3)  # |z1| <= sqrt(2 level) iff V1 <= level
    c = (0.2 ** 2 - 0.18) / 0.18  # cos q2 on the circle of radius 0.2
    assert nn["inside_annulus"] and nn["lambda_max_Mx_visited"] == pytest.approx(1 + 1.5 / (1 - c**2), rel=1e-5)
    mb = next(r for r in out["runs"] if r["controller"] == "fxt")
    assert mb["residual_V"] == 0.0 and mb["t_enter"] is None  # Omega = {0} is never entered


def test_simulation_comparison_leaving_annulus_and_fallback():
    res = bounds.compute(envelope=False)
    stub, calls = _stub_sim(lambda t: np.exp(-t), x_radius=0.05, fail_default=True)
    out = bounds.compare_with_simulation(_base_frame(), res, simulate=stub)  # the stub's x is in the base frame
    run = out["runs"][0]
    assert "continuous CVODES" in run["mode"] and calls[1][1]["control"] == "continuous"
    assert run["inside_annulus"] is False
    assert run["lambda_max_Mx_visited"] > res.lam_max_Mx.value and run["T_max_visited"] > run["T_max"]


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


# ----------------------------------------------------------------------------- n links, asymmetric bounds

def test_joint_space_branch_and_bound_agrees_with_two_link_closed_form():
    """The n-link certification (arb, joint space) run on the 2-link arm brackets the closed form's maximum."""
    sc = paper_scenario()
    mb = bounds.lambda_max_nd(sc, dataclasses.replace(sc.bounds, max_cells=3000, samples=2000), "Mx")
    closed = 1.0 + 1.5 / (1 - (17 / 18) ** 2)  # m2 + m1/sin^2 q2 at the inner radius |x| = 0.1
    assert mb.certified and mb.lower <= closed * (1 + 1e-12) <= mb.value * (1 + 1e-15)
    assert mb.value <= closed * (1 + 1e-5)
    # planted error: a workspace that reaches the singular radius must not be certified
    bad = bounds.lambda_max_nd(sc, dataclasses.replace(sc.bounds, r_min=0.0, max_cells=300, samples=2000), "Mx")
    assert not bad.certified and bad.value is None and "not certified" in bad.method


def _three_link(**bounds_kw):
    """A 3-link pose task whose box (about a regular configuration, phi(0) = 0) keeps J regular."""
    return config.from_dict({
        "plant": {"masses": [1.5, 1.0, 0.5], "lengths": [0.3, 0.3, 0.15]},
        "gains": {"theta1": [10.0, 20.0, 10.0], "theta2": [0.01] * 3, "kappa1": [5.0, 22.0, 5.0],
                  "k1": [5.0, 22.0, 5.0], "k2": [100.0, 2000.0, 100.0], "k3": [200.0, 3000.0, 200.0]},
        "admittance": {"km": [20.0] * 3, "kb": [20.0] * 3, "kk": [100.0] * 3, "a": [1.0, 2.0, 0.0]},
        "constraints": {"offset": [0.05, 0.05, 0.2], "amp": [0.01, 0.01, 0.01], "freq": [0.2] * 3,
                        "phase": [0.0] * 3},
        "sim": {"q0": [math.pi / 6, 2 * math.pi / 3, -5 * math.pi / 6], "dq0": [0.0] * 3},
        "bounds": {"eps_bar": [0.1], "max_cells": 3000, "samples": 4000, **bounds_kw},
    })


def _three_link_workspace_samples(sc, count=3000, seed=5):
    """q in the workspace by inverse kinematics of random poses of the box, and lambda_max(M_x) there (NumPy)."""
    rng = np.random.default_rng(seed)
    (lo, hi), o = bounds.workspace_box(sc, sc.bounds.box), bounds.task_origin(sc)
    l1, l2, l3 = sc.lengths
    pose = rng.uniform(lo, hi, (count, 3))
    px, py, phi = pose[:, 0] + o[0], pose[:, 1] + o[1], pose[:, 2]
    wx, wy = px - l3 * np.cos(phi), py - l3 * np.sin(phi)
    c2 = (wx**2 + wy**2 - l1**2 - l2**2) / (2 * l1 * l2)
    ok = np.abs(c2) < 1
    r = np.hypot(px, py)
    ok &= (r >= sc.bounds.r_min) & (r <= sc.bounds.r_max)
    qs = []
    for k in np.flatnonzero(ok):
        for sgn in (1.0, -1.0):
            q2 = sgn * math.acos(c2[k])
            q1 = math.atan2(wy[k], wx[k]) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
            qs.append((q1, q2, phi[k] - q1 - q2))
    Q = np.array(qs).T
    f = task_model(sc).function().map(Q.shape[1])
    out = f(q=Q, dq=np.zeros_like(Q))
    x = np.asarray(out["x"])
    assert np.allclose(x, np.repeat(pose[ok], 2, axis=0).T, atol=1e-9)  # the IK is right: x(q) = the pose
    Mx = np.transpose(np.asarray(out["Mx"]).reshape(3, Q.shape[1], 3), (1, 0, 2))
    return np.linalg.eigvalsh(Mx)[:, -1]


@pytest.fixture(scope="module")
def three_link_result():
    sc = _three_link()
    return sc, bounds.compute(sc, envelope=False)


def test_tmax_three_link_lambda_max_Mx_bounds_workspace_samples(three_link_result, tmp_path):
    sc, res = three_link_result
    assert res.n == 3 and res.joints == 3 and set(res.lam) == {"1", "2", "3", "4", "5", "6"}
    eig = _three_link_workspace_samples(sc)
    lm = res.lam_max_Mx
    assert eig.size > 1000 and lm.certified and not lm.unbounded
    assert np.all(eig <= lm.value * (1 + 1e-12))  # a certified bound holds at every independent point
    assert lm.lower <= lm.value and lm.value <= 2 * eig.max()  # and is not vacuous
    # the constants use it: lambda_3 = m^(1-p) min k2 / Lambda^p with m = 3 axes
    assert res.lam["3"] == pytest.approx(3 ** -2 * 100.0 / lm.value ** 3, rel=1e-14)
    d = res.to_json()
    assert d["certified"] is True and d["lambda_max_Mx"]["status"] == "certified"
    md = bounds.write_report(res, tmp_path / "tmax.md").read_text()
    assert "(certified;" in md and "3-link arm" in md


def test_tmax_three_link_singular_workspace_is_sampled_not_certified(tmp_path):
    """A workspace with the wrist's det J = 0 inside: no bound; the sampled maximum is labelled so."""
    sc = _three_link(workspace="box", max_cells=200)
    sc = dataclasses.replace(sc, constraints=dataclasses.replace(sc.constraints, offset=(0.4, 0.4, 3.0)))
    res = bounds.compute(sc, envelope=False)
    lm = res.lam_max_Mx
    assert not lm.certified and lm.value is None and lm.sampled is not None and not res.certified
    d = json.loads(bounds.write_result_json(res, tmp_path / "t.json").read_text())
    assert d["certified"] is False and d["lambda_max_Mx"]["status"] == "sampled, not certified"
    assert d["lambda_max_Mx"]["value"] is None and d["lambda_max_Mx"]["sampled"] == pytest.approx(lm.sampled)
    md = bounds.write_report(res, tmp_path / "tmax.md").read_text()
    assert "sampled, not certified" in md and "NOT a bound" in md
    assert "NOT CERTIFIED" in bounds.format_table(res)


ASYM = {"lower": ["-0.30 + 0.05*sin(0.2*t)", "-0.45 + 0.05*cos(0.3*t)"],
        "upper": ["0.45 + 0.10*cos(0.2*t - pi/3)", "0.30 + 0.05*sin(0.2*t)"]}


def test_asymmetric_bounds_workspace_box_union_and_intersection():
    sc = config.from_dict({"constraints": ASYM, "sim": {"t_final": 20.0}})
    t = np.arange(int(round(20.0 / sc.sim.dt)) + 1) * sc.sim.dt  # the control grid
    kl = np.stack([-0.30 + 0.05 * np.sin(0.2 * t), -0.45 + 0.05 * np.cos(0.3 * t)])
    ku = np.stack([0.45 + 0.10 * np.cos(0.2 * t - np.pi / 3), 0.30 + 0.05 * np.sin(0.2 * t)])
    lo, hi = bounds.workspace_box(sc, "union")
    assert np.allclose(lo, kl.min(axis=1), rtol=0, atol=1e-15) and np.allclose(hi, ku.max(axis=1), rtol=0, atol=1e-15)
    lo, hi = bounds.workspace_box(sc, "intersection")
    assert np.allclose(lo, kl.max(axis=1), rtol=0, atol=1e-15) and np.allclose(hi, ku.min(axis=1), rtol=0, atol=1e-15)
    # the certified bound over an asymmetric box whose side y >= 0.3 - 0.17 (base frame) cuts the annulus
    near_side = {"lower": ["-0.30 + 0.05*sin(0.2*t)", "-0.12 + 0.05*cos(0.3*t)"], "upper": ASYM["upper"]}
    sc = config.from_dict({"constraints": near_side, "sim": {"t_final": 20.0}})
    r_lo, r_hi, why = bounds.base_radius_range(sc, sc.bounds)
    o = bounds.task_origin(sc)
    y_lo = o[1] + (-0.12 + 0.05 * np.cos(0.3 * t)).min()
    assert sc.bounds.r_min < y_lo and r_lo == pytest.approx(y_lo, rel=1e-12) and why == ""
    assert r_hi == sc.bounds.r_max
    res = bounds.compute(sc, envelope=False)
    assert res.lam_max_Mx.certified and res.lam_max_Mx.r_range == (r_lo, r_hi)
    eig, rad = _sampled_eigs(PlanarArm(), r_lo, r_hi)
    assert np.all(eig <= res.lam_max_Mx.value * (1 + 1e-12)) and res.lam_max_Mx.value <= eig.max() * (1 + 1e-5)
    # tighter than the symmetric paper box, whose annulus reaches r_min
    assert res.lam_max_Mx.value < bounds.compute(envelope=False).lam_max_Mx.value


def test_asymmetric_empty_intersection_is_refused_naming_the_axis():
    # k_l < k_u at every time (gap 0.2), but the box that holds at every time is empty on axis 2
    sc = config.from_dict({"constraints": {"lower": ["-0.3", "-0.1 + 0.15*sin(t)"], "upper": ["0.3", "0.1 + 0.15*sin(t)"]},
                           "sim": {"t_final": 10.0}, "bounds": {"box": "intersection"}})
    t = np.arange(10001) * 1e-3
    lo, hi = (-0.1 + 0.15 * np.sin(t)).max(), (0.1 + 0.15 * np.sin(t)).min()
    assert lo > hi
    assert bounds.tmax_problems(sc) == [f"[bounds] box = 'intersection': the constrained box is empty on axis 2 "
                                        f"([{lo:.6g}, {hi:.6g}])"]
    with pytest.raises(ConfigError, match="empty on axis 2"):
        bounds.compute(sc)
    assert bounds.tmax_problems(dataclasses.replace(sc, bounds=bounds.BoundsSettings(box="union"))) == []


def test_tmax_json_is_strict_without_nan_or_infinity(tmp_path):
    res = bounds.compute(settings=bounds.BoundsSettings(workspace="box"), envelope=False)  # T_max = inf
    text = bounds.write_result_json(res, tmp_path / "t.json").read_text()

    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    d = json.loads(text, parse_constant=refuse)
    assert d["T_max"] is None and d["alpha"] == 0 and d["lambda_max_Mx"]["status"] == "unbounded"


# ----------------------------------------------------------------------------- numpydoc

def _public_callables():
    pkg = importlib.import_module("fxtsym.bounds")
    for info in pkgutil.iter_modules(pkg.__path__):
        mod = importlib.import_module(f"fxtsym.bounds.{info.name}")
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isfunction(obj):
                yield f"{mod.__name__}.{name}", obj
            elif inspect.isclass(obj):
                for mname, meth in vars(obj).items():
                    if not mname.startswith("_") and inspect.isfunction(meth):
                        yield f"{mod.__name__}.{name}.{mname}", meth


def test_numpydoc_sections_on_every_public_function_of_bounds():
    from numpydoc.docscrape import FunctionDoc

    missing = []
    for qual, f in _public_callables():
        if not f.__doc__:
            missing.append(f"{qual}: no docstring")
            continue
        doc = FunctionDoc(f)
        sig = inspect.signature(f)
        params = [p for p in sig.parameters if p not in ("self", "cls")]
        if params and not doc["Parameters"]:
            missing.append(f"{qual}: no Parameters section")
        if sig.return_annotation not in (None, "None", inspect.Signature.empty) and not doc["Returns"]:
            missing.append(f"{qual}: no Returns section")
    assert not missing, missing


def test_tmax_refuses_an_annulus_beyond_the_reach():
    sc = config.from_dict({"bounds": {"r_min": 0.7, "r_max": 0.8}})  # l1 + l2 = 0.6 m
    problems = bounds.tmax_problems(sc)
    assert len(problems) == 1 and problems[0].startswith("[bounds] workspace = 'annulus' is empty")
    assert "the annulus [0.7, 0.8] m and the reach [0, 0.6] m" in problems[0]
    with pytest.raises(ConfigError, match="is empty"):
        bounds.compute(sc)
