"""The speed rewrites of issue 9 against the unmodified formulations, on 10^4 random states inside the set.

Each rewrite is exact algebra (or has a stated tolerance) and keeps its unmodified formulation behind a
private switch: ``fxtsym.laws.stabilising._FUSED_POWERS`` (the fixed-time powers of (s3_9) as one ``exp(e log B)``),
``fxtsym.blf._casadi._POLE_TAYLOR`` (the Taylor coefficients of the (s3_2) core from the partial fractions
of ``g``), ``fxtsym.models.plant._ANGLE_ADDITION`` (``sin``/``cos`` of joint-angle sums by angle addition, (eq1) and
the task map of Section IV); the ``blf_order`` default of the core is checked against order 16.
"""
import contextlib
import dataclasses

import casadi as ca
import numpy as np
import pytest

from fxtsym import codegen, config
from fxtsym.laws import stabilising as design
from fxtsym.models import plant
from fxtsym.blf import _casadi as core
from fxtsym.laws.controllers import build_controller
from fxtsym.models.plant import PlanarArm

N = 10_000
M = 2
RTOL = 1e-12


@contextlib.contextmanager
def unmodified(fused=False, poles=False, angles=False):
    """Build with the unmodified formulations (design's cache cleared on entry and exit)."""
    old = design._FUSED_POWERS, core._POLE_TAYLOR, plant._ANGLE_ADDITION
    design._FUSED_POWERS, core._POLE_TAYLOR, plant._ANGLE_ADDITION = fused, poles, angles
    design.design_function.cache_clear()
    try:
        yield
    finally:
        design._FUSED_POWERS, core._POLE_TAYLOR, plant._ANGLE_ADDITION = old
        design.design_function.cache_clear()


def _design(p_c, q_c, exponent, *, order=8, barrier="", asymmetric=False, eps=1e-4):
    return design.design_function(M, (10.0, 20.0), (0.01, 0.02), (5.0, 5.0), p_c, q_c, exponent, "derived", eps,
                                  True, order, 0.01, barrier=barrier, asymmetric=asymmetric)


def _design_args(rng, asymmetric, taylor=False):
    """Per-axis inputs inside the set: a third near z1 = 0, a third near the bound, a third anywhere."""
    k = rng.uniform(0.05, 1.0, (N, M))
    xr = rng.uniform(-0.95, 0.95, (N, M)) * k
    dist = k - np.abs(xr)
    sgn = rng.choice([-1.0, 1.0], (N, M))
    if taylor:  # inside the core's Taylor branch |z1| < blf_tau (k - |x_r|), down to 1e-14 of it
        eta = xr + sgn * 10.0 ** rng.uniform(-14, np.log10(0.0099), (N, M)) * dist
    else:
        eta = rng.uniform(-0.999, 0.999, (N, M)) * k
        eta[: N // 3] = (xr + sgn * 10.0 ** rng.uniform(-12, -2, (N, M)) * dist)[: N // 3]
        eta[N // 3: 2 * N // 3] = (sgn * k * (1 - 10.0 ** rng.uniform(-4, -1, (N, M))))[N // 3: 2 * N // 3]
    r = [rng.normal(size=(N, M)) for _ in range(8)]
    common = [eta, r[0], xr, r[1], r[2]]
    if asymmetric:  # k_l = -k (1 + a), k_u = k: x_r, eta1 inside (k_l, k_u)
        kl = -k * (1 + rng.uniform(0, 1, (N, M)))
        return [a.T for a in common + [kl, 0.1 * r[3], 0.1 * r[4], k, 0.1 * r[5], 0.1 * r[6]]]
    return [a.T for a in common + [k, 0.1 * r[3], 0.1 * r[4]]]


def _scale(F):
    """``sum_j |d alpha/d arg_j| |rate_j|``: the natural scale of ``dalpha`` (which can cancel to ~0)."""
    s = [ca.SX.sym(F.name_in(i), M) for i in range(F.n_in())]
    d = dict(zip(F.name_in(), s))
    alpha = F.call(s)[0]
    if F.n_in() == 8:
        pairs = [("eta1", "eta2"), ("x_r", "dx_r"), ("dx_r", "ddx_r"), ("k_c", "dk_c"), ("dk_c", "ddk_c")]
    else:
        pairs = [("eta1", "eta2"), ("x_r", "dx_r"), ("dx_r", "ddx_r"), ("k_l", "dk_l"), ("dk_l", "ddk_l"),
                 ("k_u", "dk_u"), ("dk_u", "ddk_u")]
    return ca.Function("scale", s, [sum(ca.fabs(ca.jtimes(alpha, d[a], d[r])) for a, r in pairs)])


def _errors(F, R, args):
    """Worst ``|alpha - ref| / |ref|`` and ``|dalpha - ref| / (|ref| + scale)`` over the states."""
    a = [np.asarray(v) for v in F.map(N)(*args)]
    b = [np.asarray(v) for v in R.map(N)(*args)]
    sc = np.asarray(_scale(R).map(N)(*args))
    assert all(np.all(np.isfinite(v)) for v in a + b)
    e_alpha = np.max(np.abs(a[0] - b[0]) / np.abs(b[0]))
    e_dalpha = np.max(np.abs(a[1] - b[1]) / (np.abs(b[1]) + sc))
    return float(e_alpha), float(e_dalpha), a, b


CASES = [("consistent", "", False), ("printed", "", False), ("consistent", "delta*k_c**4/(k_c**2-(delta+x_r)**2)**2",
                                                               False), ("consistent", "", True)]


@pytest.mark.parametrize("p_c, q_c", [(3.0, 99 / 101), (1.5, 0.6)])
@pytest.mark.parametrize("exponent, barrier, asymmetric", CASES)
def test_s3_9_fused_powers_equal_the_power_by_power_law(exponent, barrier, asymmetric, p_c, q_c):
    """(s3_9): theta1 sig(z1)^(2p-1) g^(p-1) + theta2 sig(z1)^(2q-1) g^(q-1) with the powers of each term
    fused into one exp(e log B) equals the law power by power (alpha to 1e-12 relative, dalpha to 1e-12 of
    its scale), and the fused law has no libm pow left."""
    with unmodified(poles=True):
        R = _design(p_c, q_c, exponent, barrier=barrier, asymmetric=asymmetric)
    F = _design(p_c, q_c, exponent, barrier=barrier, asymmetric=asymmetric)
    e_alpha, e_dalpha, a, b = _errors(F, R, _design_args(np.random.default_rng(1), asymmetric))
    assert e_alpha <= RTOL and e_dalpha <= RTOL, (e_alpha, e_dalpha)
    assert not np.array_equal(a[1], b[1])  # the two formulations are distinct (the switch works)
    assert codegen.sx_op_counts(F)["pow"] == 0 < codegen.sx_op_counts(R)["pow"]


def test_s3_9_fused_powers_catch_a_planted_exponent_error():
    """The comparison above can fail: a theta2 exponent off by 1e-9 (q_c - 1 -> q_c - 1 + 1e-9) is seen."""
    with unmodified(poles=True):
        R = _design(3.0, 99 / 101, "consistent")
    F = _design(3.0, 99 / 101 + 1e-9, "consistent")
    e_alpha, e_dalpha, _, _ = _errors(F, R, _design_args(np.random.default_rng(2), False))
    assert max(e_alpha, e_dalpha) > 1e3 * RTOL


def test_s3_9_fused_law_is_finite_and_odd_at_z1_zero():
    """At z1 = 0 exactly (eps > 0) the fused theta2 term vanishes and stays differentiable: alpha and dalpha
    equal the power-by-power law's to 1e-12."""
    with unmodified():
        R = _design(3.0, 99 / 101, "consistent")
    F = _design(3.0, 99 / 101, "consistent")
    x = np.array([0.05, -0.02])
    args = [x, [0.3, -0.1], x, [0.2, 0.1], [0.0, 1.0], [0.2, 0.15], [0.01, -0.02], [0.0, 0.1]]
    for u, v in zip(F(*args), R(*args)):
        u, v = np.asarray(u).ravel(), np.asarray(v).ravel()
        assert np.all(np.isfinite(u)) and np.allclose(u, v, rtol=RTOL, atol=1e-15)


@pytest.mark.parametrize("taylor", [True, False])
@pytest.mark.parametrize("exponent, barrier, asymmetric", CASES)
def test_s3_2_core_taylor_coefficients_from_partial_fractions_equal_the_derived_ones(exponent, barrier, asymmetric,
                                                                                    taylor):
    """(s3_2) core: the Taylor coefficients of its near-zero branch from the partial fractions of g (one chain of
    powers of 1/(pole) shared by every order and partial) against the derivation's coefficient expressions: (s3_9)
    alpha to 1e-12 relative and dalpha to 1e-12 of its scale, inside the branch and anywhere in the set; the
    fused law needs fewer operations."""
    with unmodified(fused=True):
        R = _design(3.0, 99 / 101, exponent, order=8, barrier=barrier, asymmetric=asymmetric)
    F = _design(3.0, 99 / 101, exponent, order=8, barrier=barrier, asymmetric=asymmetric)
    e_alpha, e_dalpha, _, _ = _errors(F, R, _design_args(np.random.default_rng(8), asymmetric, taylor=taylor))
    assert e_alpha <= RTOL and e_dalpha <= RTOL, (e_alpha, e_dalpha)
    assert codegen.sx_op_counts(F)["flops"] < codegen.sx_op_counts(R)["flops"]


def test_s3_2_core_keeps_a_planted_wrong_taylor_coefficient():
    """The partial-fraction form is used only where it reproduces the derivation's coefficients: the paper's
    (s3_2) gets it, a derivation with one coefficient doubled falls back to its own (wrong) expressions, so
    the verifier's check of the laws' Taylor branch still sees what the derivation says."""
    from fxtsym import blf

    d = blf.derive_paper(8, False)
    lists = (d.taylor_gain, d.taylor_dxr, d.taylor_dkc)
    pars = (blf.X_R, blf.K_C)
    assert core._checked_pole_coefficients(d.gain, tuple(map(tuple, lists)), pars) is not None
    bad = list(d.taylor_dkc)
    bad[1] = 2 * bad[1]
    assert core._checked_pole_coefficients(d.gain, (tuple(d.taylor_gain), tuple(d.taylor_dxr), tuple(bad)),
                                           pars) is None


def test_s3_2_core_default_order_matches_order_16_inside_the_taylor_branch():
    """(s3_2) core: the ``blf_order`` default against order 16 where it matters, inside the Taylor branch
    (|z1| < blf_tau (k_c - |x_r|)): alpha to 1e-12 relative, dalpha to 1e-12 of its scale; order 4 would not
    be (its truncation, ~1e-8 on alpha, is caught)."""
    order = config.ControllerSettings().blf_order
    args = _design_args(np.random.default_rng(3), False, taylor=True)
    hi = _design(3.0, 99 / 101, "consistent", order=16)
    e_alpha, e_dalpha, _, _ = _errors(_design(3.0, 99 / 101, "consistent", order=order), hi, args)
    assert e_alpha <= RTOL and e_dalpha <= RTOL, (order, e_alpha, e_dalpha)
    e4 = _errors(_design(3.0, 99 / 101, "consistent", order=4), hi, args)
    assert max(e4[:2]) > 1e3 * RTOL


def _fk(q, lengths):
    ang = np.cumsum(q, axis=1)
    return np.stack([(lengths * np.cos(ang)).sum(1), (lengths * np.sin(ang)).sum(1)], 1)


def _states(ctl, rng, taylor=False):
    """Controller inputs inside the safety set and the law's domain: x = fk(q) - origin, |x|, |x_r| < bound."""
    sc = ctl.scenario
    q0 = np.array(sc.sim.q0)
    origin = _fk(q0[None], np.array(sc.lengths))[0]
    t = rng.uniform(0, sc.sim.t_final, 4 * N)
    q = q0 + rng.uniform(-0.3, 0.3, (4 * N, ctl.n))
    x = _fk(q, np.array(sc.lengths)) - origin
    lo, hi = (np.asarray(v).T for v in ctl.bound.map(4 * N)(t))
    k = np.minimum(-lo, hi)  # the largest symmetric box inside the safety set (TVIBLF laws: the law's bound)
    ok = np.all(np.abs(x) < 0.98 * k, axis=1)
    t, q, x, k = t[ok][:N], q[ok][:N], x[ok][:N], k[ok][:N]
    assert len(t) == N
    if taylor:
        xr = x + rng.choice([-1, 1], x.shape) * 10.0 ** rng.uniform(-12, -2.1, x.shape) * (k - np.abs(x))
    else:
        xr = rng.uniform(-0.98, 0.98, x.shape) * k
    xa = np.concatenate([xr, rng.normal(0, 0.05, xr.shape)], 1)
    W = rng.normal(0, 0.5, (N, ctl.n_W))
    dq, fe = rng.normal(0, 0.5, q.shape), rng.normal(0, 2.0, (N, ctl.m))
    return [a.T for a in (t[:, None], q, dq, fe, xa, W)]


def _tau_error(ctl, ref, args):
    a = np.asarray(ctl.step.map(N)(*args)[0])
    b = np.asarray(ref.step.map(N)(*args)[0])
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b))), float(np.max(np.abs(a - b) / np.abs(b)))


@pytest.mark.parametrize("name", ["fxt-nn", "fxt"])
def test_s3_9_and_plant_rewrites_leave_tau_unchanged(name):
    """(s3_14)/(s3_32) torque of the whole step with every rewrite (fused (s3_9) powers, angle addition in
    (eq1)/the task map) against the unmodified step: within 1e-12 of max |tau| on 10^4 states."""
    sc = config.paper_scenario()
    ctl = build_controller(name, sc)
    with unmodified():
        ref = build_controller(name, sc)
    e_norm, _ = _tau_error(ctl, ref, _states(ctl, np.random.default_rng(4)))
    assert e_norm <= RTOL, e_norm


def test_s3_2_core_default_order_leaves_tau_unchanged_near_z1_zero():
    """tau of fxt-nn with the default ``blf_order`` against order 16, on states inside the core's Taylor branch
    (x_r within 10^-2.1 (k_c - |x|) of x): within 1e-12 of max |tau|."""
    sc = config.paper_scenario()
    ctl = build_controller("fxt-nn", sc)
    hi = build_controller("fxt-nn", dataclasses.replace(
        sc, controller=dataclasses.replace(sc.controller, blf_order=16)))
    e_norm, _ = _tau_error(ctl, hi, _states(ctl, np.random.default_rng(5), taylor=True))
    assert e_norm <= RTOL, e_norm


@pytest.mark.parametrize("n", [1, 2, 4])
def test_plant_eq1_angle_addition_equals_per_angle_trig(n):
    """(eq1) of Section IV's point-mass arm (M, C, G, F, fk, J, Jdot): sin/cos of joint-angle sums by angle
    addition equal one libm call per angle to 1e-12 of each matrix's max entry on 10^4 random (q, dq), with
    at most 2 n sin/cos calls left (fewer than before from two links on)."""
    arm = PlanarArm(tuple(1.0 + 0.5 * np.arange(n)), tuple(0.3 - 0.02 * np.arange(n)))
    with unmodified(fused=True):
        pm0 = plant.export_plant_model(arm)
    pm1 = plant.export_plant_model(arm)

    def fn(pm):
        f = ca.Function("f", [pm.q, pm.dq], ca.cse([pm.M, pm.C, pm.G, pm.F, pm.fk, pm.J, pm.Jdot]))
        return f, f.map(N)

    (f0, F0), (f1, F1) = fn(pm0), fn(pm1)
    rng = np.random.default_rng(6)
    q, dq = rng.uniform(-np.pi, np.pi, (n, N)), rng.normal(0, 2, (n, N))
    for a, b in zip(F1(q, dq), F0(q, dq)):
        a, b = np.asarray(a), np.asarray(b)
        assert np.max(np.abs(a - b)) <= RTOL * max(np.max(np.abs(b)), 1e-300)
    trig = {ca.OP_SIN, ca.OP_COS}
    count = [sum(f.instruction_id(k) in trig for k in range(f.n_instructions())) for f in (f0, f1)]
    assert count[1] <= 2 * n and (count[1] < count[0] if n > 1 else count[1] == count[0])
