"""Internal consistency of the independent NumPy reference (bench/numpy_reference.py) and its
cross-check against the CasADi closed loop ``fxtsym.sim``.

Every check compares the reference with a computation that does not share its code path:
finite differences / mpmath quadrature (allowed here as independent checks), energy
conservation, a second integrator, or Section IV's printed torque equations. Each also shows
that a planted error (printed C, printed omega, printed alpha exponent, a dropped chain-rule
term) is caught.
"""
from __future__ import annotations

import importlib
import importlib.util
import math
import sys
from dataclasses import replace
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest

from fxtsym import sim


def _load_reference():
    # bench/ is a directory of scripts run from the repo root (python -m bench.numpy_reference); it is
    # not installed, so under the bare pytest entry point (cwd not on sys.path) load it by file.
    try:
        return importlib.import_module("bench.numpy_reference")
    except ModuleNotFoundError:
        path = Path(__file__).resolve().parents[1] / "bench" / "numpy_reference.py"
        spec = importlib.util.spec_from_file_location("bench_numpy_reference", path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mod  # dataclasses resolve annotations through sys.modules
        spec.loader.exec_module(mod)
        return mod


R = _load_reference()
P = R.reference_params()
RNG_SEED = 20240611


def _rng():
    return np.random.default_rng(RNG_SEED)


def _printed_C(p, q, dq):
    """Section IV's C as printed (C12 = -m2 l1 l2 s2, no qdot factor)."""
    h = p.m2 * p.l1 * p.l2 * math.sin(q[1])
    return np.array([[-2 * h * dq[1], -h], [h * dq[0], 0.0]])


def _random_joint_states(n):
    rng = _rng()
    q = np.column_stack([rng.uniform(-np.pi, np.pi, n), rng.uniform(0.2, np.pi - 0.2, n)])
    dq = rng.uniform(-3, 3, (n, 2))
    return q, dq


# ----------------------------------------------------------------------------------------------
# plant
# ----------------------------------------------------------------------------------------------

def test_property2_reference_christoffel():
    """Property 1/2 for the hand-written M and Christoffel C; the printed C must fail Property 2."""
    h = 1e-6
    worst, worst_printed = 0.0, 0.0
    for q, dq in zip(*_random_joint_states(20)):
        M = R.mass_matrix(P, q)
        assert np.allclose(M, M.T, rtol=0, atol=0)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        Mdot = (R.mass_matrix(P, q + h * dq) - R.mass_matrix(P, q - h * dq)) / (2 * h)
        N = Mdot - 2 * R.coriolis_matrix(P, q, dq)
        worst = max(worst, np.max(np.abs(N + N.T)))
        Np = Mdot - 2 * _printed_C(P, q, dq)
        worst_printed = max(worst_printed, np.max(np.abs(Np + Np.T)))
    assert worst < 1e-8
    assert worst_printed > 1e-2


def test_eq1_reference_matches_printed_tau():
    """M ddq + C dq + G equals Section IV's printed tau_1, tau_2 (typed in independently)."""
    rng = _rng()
    m1, m2, l1, l2, g = P.m1, P.m2, P.l1, P.l2, P.g
    for q, dq in zip(*_random_joint_states(10)):
        ddq = rng.uniform(-5, 5, 2)
        c1, c2, s2, c12 = math.cos(q[0]), math.cos(q[1]), math.sin(q[1]), math.cos(q[0] + q[1])
        tau1 = (m2 * l2 ** 2 * (ddq[0] + ddq[1]) + m2 * l1 * l2 * c2 * (2 * ddq[0] + ddq[1])
                + (m1 + m2) * l1 ** 2 * ddq[0] - m2 * l1 * l2 * s2 * dq[1] ** 2
                - 2 * m2 * l1 * l2 * s2 * dq[0] * dq[1] + m2 * l2 * g * c12 + (m1 + m2) * l1 * g * c1)
        tau2 = (m2 * l1 * l2 * c2 * ddq[0] + m2 * l1 * l2 * s2 * dq[0] ** 2 + m2 * l2 * g * c12
                + m2 * l2 ** 2 * (ddq[0] + ddq[1]))
        ours = R.mass_matrix(P, q) @ ddq + R.coriolis_matrix(P, q, dq) @ dq + R.gravity_vector(P, q)
        np.testing.assert_allclose(ours, [tau1, tau2], rtol=1e-13, atol=1e-12)
        printed = R.mass_matrix(P, q) @ ddq + _printed_C(P, q, dq) @ dq + R.gravity_vector(P, q)
        assert abs(printed[0] - tau1) > 1e-6 or abs(dq[1] - 1) < 1e-3


def test_eq4_cartesian_property2_and_kinematics():
    """J = dfk/dq, Jdot = dJ/dt (central differences); Mx SPD and dMx/dt - 2 Cx skew (eq4)."""
    h = 1e-6
    for q, dq in zip(*_random_joint_states(10)):
        Jfd = np.column_stack([(R.forward_kinematics(P, q + h * e) - R.forward_kinematics(P, q - h * e)) / (2 * h)
                               for e in np.eye(2)])
        np.testing.assert_allclose(R.jacobian(P, q), Jfd, atol=1e-8)
        Jdfd = (R.jacobian(P, q + h * dq) - R.jacobian(P, q - h * dq)) / (2 * h)
        np.testing.assert_allclose(R.jacobian_dot(P, q, dq), Jdfd, atol=1e-7)
        Mx, Cx, _, _, _ = R.cartesian(P, q, dq)
        assert np.all(np.linalg.eigvalsh((Mx + Mx.T) / 2) > 0)
        Mxdot = (R.cartesian(P, q + h * dq, dq)[0] - R.cartesian(P, q - h * dq, dq)[0]) / (2 * h)
        N = Mxdot - 2 * Cx
        assert np.max(np.abs(N + N.T)) < 1e-6 * max(1.0, np.max(np.abs(Mxdot)))


# ----------------------------------------------------------------------------------------------
# BLF pieces against mpmath quadrature of (s3_2)
# ----------------------------------------------------------------------------------------------

def _V_mp(z, x, k):
    return mp.quad(lambda d: d * k ** 2 / (k ** 2 - (d + x) ** 2), [0, z])


def _blf_points():
    rng = _rng()
    pts = []
    for _ in range(8):
        k = rng.uniform(0.3, 0.6)
        x = rng.uniform(-0.9, 0.9) * k
        eta = rng.uniform(-0.95, 0.95) * k
        pts.append((eta - x, x, k))
    # small and tiny z1 exercise the series branch of atanhc and the Remark 1 limit region
    pts += [(1e-3, 0.2, 0.45), (-2e-6, -0.3, 0.4), (1e-9, 0.1, 0.38), (0.025, 0.35, 0.38)]
    return pts


@pytest.mark.parametrize("reading", ["derived", "printed"])
def test_s3_5_s3_6_rho_omega_match_quadrature(reading):
    """(s3_4)/(s3_6): dV/dx_r = z1 (g - rho), dV/dk_c = z1 (-z1 k/(k^2-eta^2) + omega), V by mpmath.

    rho must match; the derived omega must match; the printed (s3_7) omega must not.
    """
    mp.mp.dps = 40
    err_rho, err_om = 0.0, 0.0
    for z, x, k in _blf_points():
        zm, xm, km = mp.mpf(z), mp.mpf(x), mp.mpf(k)
        eta = zm + xm
        dVdx = mp.diff(lambda xx: _V_mp(zm, xx, km), xm)
        dVdk = mp.diff(lambda kk: _V_mp(zm, xm, kk), km)
        rho_ref = km ** 2 / (km ** 2 - eta ** 2) - dVdx / zm
        om_ref = dVdk / zm + zm * km / (km ** 2 - eta ** 2)
        r, o = float(R.rho(z, x, k)), float(R.omega(z, x, k, reading))
        assert math.isfinite(r) and math.isfinite(o), (z, x, k)
        err_rho = max(err_rho, abs(r - float(rho_ref)) / max(1.0, abs(float(rho_ref))))
        err_om = max(err_om, abs(o - float(om_ref)) / max(1.0, abs(float(om_ref))))
    assert err_rho < 1e-12
    if reading == "derived":
        assert err_om < 1e-12
    else:
        assert err_om > 1e-2


def test_s3_111_limits_at_z1_zero():
    """Remark 1: rho -> k^2/(k^2-x_r^2); derived omega -> 0; printed omega -> (x^2 - 3xk)/(k^2 - x^2)."""
    for x, k in [(0.2, 0.45), (-0.3, 0.4), (0.0, 0.5)]:
        assert float(R.rho(0.0, x, k)) == pytest.approx(k * k / (k * k - x * x), rel=1e-15)
        assert abs(float(R.omega(0.0, x, k))) < 1e-15
        assert float(R.omega(0.0, x, k, "printed")) == pytest.approx((x * x - 3 * x * k) / (k * k - x * x),
                                                                     rel=1e-14, abs=1e-15)
        # continuity: z1 = +-1e-7 is within O(z1) of the limit, far below the series switch
        assert float(R.rho(1e-7, x, k)) == pytest.approx(k * k / (k * k - x * x), rel=1e-5)


def test_atanhc_matches_mpmath_across_series_switch():
    mp.mp.dps = 30
    ws = np.array([0.0, 1e-8, 3e-3, 9.999e-3, 1.0001e-2, 0.3, -0.7, 0.99])
    ours = R.atanhc(ws)
    ref = np.array([1.0 if w == 0 else float(mp.atanh(mp.mpf(w)) / mp.mpf(w)) for w in ws])
    np.testing.assert_allclose(ours, ref, rtol=2e-16 * 4, atol=0)


# ----------------------------------------------------------------------------------------------
# alpha (s3_9) and its time derivative
# ----------------------------------------------------------------------------------------------

def _alpha_point(rng, spec):
    k = rng.uniform(0.35, 0.55, 2)
    dk = rng.uniform(-0.02, 0.02, 2) if spec.time_varying else np.zeros(2)
    ddk = rng.uniform(-0.004, 0.004, 2) if spec.time_varying else np.zeros(2)
    x_r = rng.uniform(-0.7, 0.7, 2) * k
    eta = rng.uniform(-0.9, 0.9, 2) * k
    return dict(eta1=eta, eta2=rng.uniform(-1, 1, 2), x_r=x_r, dx_r=rng.uniform(-0.3, 0.3, 2),
                ddx_r=rng.uniform(-1, 1, 2), k=k, dk=dk, ddk=ddk)


@pytest.mark.parametrize("exponent", ["consistent", "printed"])
@pytest.mark.parametrize("name", R.CONTROLLERS)
def test_s3_9_dalpha_complex_step_matches_central_difference(name, exponent):
    """Complex-step dalpha vs a central difference of alpha along (eta2, dx_r, ddx_r, dk, ddk).

    A planted error (the ddk chain-rule term dropped) must be caught for time-varying bounds.
    """
    spec = R.controller_spec(name)
    p = replace(P, alpha_exponent=exponent)
    rng = _rng()
    planted = 0.0
    for _ in range(10):
        v = _alpha_point(rng, spec)
        _, dal = R.alpha_dalpha(p, spec, v["eta1"], v["eta2"], v["x_r"], v["dx_r"], v["ddx_r"], v["k"],
                                v["dk"], v["ddk"])

        def a_at(s):
            return R.alpha(p, spec, v["eta1"] + s * v["eta2"], v["x_r"] + s * v["dx_r"],
                           v["dx_r"] + s * v["ddx_r"], v["k"] + s * v["dk"], v["dk"] + s * v["ddk"])
        h = 1e-5
        fd = (8 * (a_at(h) - a_at(-h)) - (a_at(2 * h) - a_at(-2 * h))) / (12 * h)
        np.testing.assert_allclose(dal, fd, rtol=1e-7, atol=1e-7)
        _, dal_bad = R.alpha_dalpha(p, spec, v["eta1"], v["eta2"], v["x_r"], v["dx_r"], v["ddx_r"],
                                    v["k"], v["dk"], 0 * v["ddk"])
        planted = max(planted, np.max(np.abs(dal_bad - fd)))
    if spec.time_varying:
        assert planted > 1e-5
    else:  # IBLF: dk = ddk = 0, the planted error is no error
        assert planted < 1e-7


@pytest.mark.parametrize("exponent", ["consistent", "printed"])
def test_s3_10_alpha_gives_vdot1(exponent):
    """dV1/dt along eta1' = alpha + z2 (V1 by mpmath quadrature, d/dt by mpmath.diff) equals (s3_10)
    for the 'consistent' exponent and differs from it for the 'printed' one."""
    mp.mp.dps = 30
    spec = R.controller_spec("fxt")
    p = replace(P, alpha_exponent=exponent, sig_eps=0.0)
    rng = _rng()
    worst = 0.0
    for _ in range(4):
        v = _alpha_point(rng, spec)
        i = 1  # axis 2: theta1 = 20
        al = R.alpha(p, spec, v["eta1"], v["x_r"], v["dx_r"], v["k"], v["dk"])[i]
        z2 = rng.uniform(-0.5, 0.5)
        eta, x, dx, k, dk = (v[key][i] for key in ("eta1", "x_r", "dx_r", "k", "dk"))
        deta = al + z2
        vdot = mp.diff(lambda s: _V_mp(mp.mpf(eta - x) + s * (deta - dx), mp.mpf(x) + s * dx,
                                       mp.mpf(k) + s * dk), 0)
        z = eta - x
        A = k * k - eta * eta
        s310 = (z * z2 * k * k / A - p.kappa1[i] * z * z * k * k / A
                - p.theta1[i] * (z * z * k * k / A) ** p.p_c - p.theta2[i] * (z * z * k * k / A) ** p.q_c)
        worst = max(worst, abs(float(vdot) - s310) / max(1e-3, abs(s310)))
    if exponent == "consistent":
        assert worst < 1e-10
    else:
        assert worst > 1e-3


def test_kc_literal_sign_gives_the_same_law():
    """(kc) literal k_c2 < 0 vs |k_c2|: alpha, dalpha, u agree (the law depends on k via k^2, k dk)."""
    spec = R.controller_spec("fxt")
    X = R.initial_state(replace(P, q0=np.array([-1.2, 2.4]), dq0=np.array([0.3, -0.2])))
    X[8:] = _rng().uniform(-1, 1, X.size - 8)
    lit = replace(P, kc_sign="literal")
    for t in (0.0, 3.7, 25.0):
        a = R.control(P, spec, t, X)
        b = R.control(lit, spec, t, X)
        assert b["k"][1] < 0 < a["k"][1]
        for key in ("alpha", "dalpha", "u"):
            np.testing.assert_allclose(b[key], a[key], rtol=1e-12, atol=1e-12)


def test_iblf_bound_is_min_of_kc():
    """IBLF's constant bound is min_t |k_c(t)| of (kc) over a period (dense grid), i.e. 0.38."""
    t = np.linspace(0, 2 * np.pi / 0.2, 200001)
    kmin = np.min(np.abs(P.kc_offset[:, None] + P.kc_amp[:, None] * np.cos(P.kc_freq[:, None] * t
                                                                            + P.kc_phase[:, None])), axis=1)
    k_iblf = R.bounds(P, R.controller_spec("iblf"), 12.3)[0]
    np.testing.assert_allclose(k_iblf, kmin, atol=1e-9)
    np.testing.assert_allclose(k_iblf, [0.38, 0.38], atol=1e-12)


# ----------------------------------------------------------------------------------------------
# exogenous signals
# ----------------------------------------------------------------------------------------------

def test_fe_profile_continuous_and_plateau():
    """(fe) is continuous at 20, 21, 30, 31 s, 0 outside, 2a on the plateau."""
    for tc in (20.0, 21.0, 30.0, 31.0):
        np.testing.assert_allclose(R.human_force(P, tc - 1e-9), R.human_force(P, tc), atol=1e-7)
    np.testing.assert_array_equal(R.human_force(P, 19.99), [0, 0])
    np.testing.assert_array_equal(R.human_force(P, 31.0), [0, 0])
    np.testing.assert_allclose(R.human_force(P, 25.0), 2 * P.a)
    np.testing.assert_allclose(R.human_force(P, 20.5), P.a * (1 - math.cos(20.5 * math.pi)))


def test_eq10_admittance_reference():
    """(eq10): x_r = x_d while f_e = 0 (matched initial state); under a held force the offset
    x_r - x_d tends to f_e/kk = 2a/kk."""
    p = replace(P, t_release=1e9, t_off=2e9)

    def f(t, Y, _):
        return np.concatenate([Y[2:4], R.admittance_accel(p, t, Y[0:2], Y[2:4])])
    xd, dxd, _ = R.desired(p, 0.0)
    Y, _ = R.rk4_zoh(f, np.concatenate([xd, dxd]), 0.0, 1e-2, 6000, lambda t, Y: (None, None))
    t = 1e-2 * np.arange(6001)
    before = t < 20
    xd_t = np.array([R.desired(p, tt)[0] for tt in t])
    assert np.max(np.abs(Y[before, 0:2] - xd_t[before])) < 1e-10
    np.testing.assert_allclose(Y[-1, 0:2] - xd_t[-1], 2 * p.a / p.kk, rtol=1e-5)


# ----------------------------------------------------------------------------------------------
# integrators
# ----------------------------------------------------------------------------------------------

def _free_rhs(p, C_fn):
    def f(t, X, _):
        q, dq = X[0:2], X[2:4]
        M = R.mass_matrix(p, q)
        ddq = np.linalg.solve(M, -C_fn(p, q, dq) @ dq)
        return np.concatenate([dq, ddq])
    return f


def _energy(p, X):
    return 0.5 * X[2:4] @ R.mass_matrix(p, X[0:2]) @ X[2:4]


def test_rk4_conserves_kinetic_energy_without_gravity_friction_control():
    """u = 0, F = 0, g = 0: 1/2 dq^T M dq is constant; RK4 drift is 4th order in dt.
    The printed C (no Property 2) visibly pumps energy."""
    p = replace(P, g=0.0, use_F=False)
    X0 = np.array([0.4, 1.9, 2.0, -3.0])
    E0 = _energy(p, X0)
    drift = {}
    for dt in (1e-2, 2e-2):
        n = round(2.0 / dt)
        Xs, _ = R.rk4_zoh(_free_rhs(p, R.coriolis_matrix), X0, 0.0, dt, n, lambda t, X: (None, None))
        drift[dt] = max(abs(_energy(p, X) - E0) for X in Xs) / E0
    assert drift[1e-2] < 1e-6
    assert 8 < drift[2e-2] / drift[1e-2] < 40
    # and the full closed-loop right-hand side agrees with the free one when tau = 0
    Xfull = np.concatenate([X0, R.initial_state(p)[4:]])
    np.testing.assert_allclose(R.closed_loop_rhs(p, 0.0, Xfull, np.zeros(2), np.zeros((2, p.l)))[0:4],
                               _free_rhs(p, R.coriolis_matrix)(0.0, X0, None), rtol=1e-13, atol=1e-13)
    Xs, _ = R.rk4_zoh(_free_rhs(p, _printed_C), X0, 0.0, 1e-2, 200, lambda t, X: (None, None))
    assert max(abs(_energy(p, X) - E0) for X in Xs) / E0 > 1e-2


@pytest.mark.slow
def test_zoh_rk4_converges_to_continuous():
    """ZOH error is first order in dt: halving dt halves the gap to solve_ivp (continuous control).

    fxt-nn from the on-reference start (all terms active: fixed-time alpha and u, NN, adaptation).
    """
    T = 0.25
    p = R.reference_params(R.start_on_reference())
    ref = R.simulate_reference("fxt-nn", T, 1e-3, "continuous", params=p, method="RK45", rtol=1e-11, atol=1e-12)
    gaps = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        r = R.simulate_reference("fxt-nn", T, dt, "zoh", params=p)
        stride = round(1e-3 / dt)
        gaps.append(max(np.max(np.abs(r[k][::stride] - ref[k])) for k in ("q", "W")))
        dq_gap = np.max(np.abs(r["dq"][::stride] - ref["dq"]))
    # dq's ratio approaches 2 from above (2.3, 2.1, ...: the stiff fixed-time transient), q and W are at 2
    assert gaps[2] < 2e-5 and dq_gap < 1e-3
    assert 1.8 < gaps[0] / gaps[1] < 2.2 and 1.8 < gaps[1] / gaps[2] < 2.2


def test_simulate_reference_rejects_bad_input():
    with pytest.raises(ValueError, match="controller"):
        R.simulate_reference("pid", 1.0)
    with pytest.raises(ValueError, match="dt"):
        R.simulate_reference("fxt", 1.0, dt=-1e-3)
    with pytest.raises(ValueError, match="mode"):
        R.simulate_reference("fxt", 1.0, mode="euler")
    with pytest.raises(ValueError, match="integer"):
        R.simulate_reference("fxt", 1.0, dt=0.3)
    with pytest.raises(ValueError, match="alpha_exponent"):
        R.reference_params(alpha_exponent="typo")


def test_fixed_time_zoh_from_table1_start_is_reported_not_nan():
    """Table I's q(0) with the task origin at the base (reading x0="from_q0"): z2(0) ~ 6.7 m/s,
    |u(0)| ~ 3e6 N; the 1 kHz loop diverges and says so. With the default reading
    x0="origin_at_q0" the same 0.05 s run stays finite."""
    from dataclasses import replace

    from fxtsym.config import paper_scenario
    sc = paper_scenario()
    base = replace(sc, readings=replace(sc.readings, x0="from_q0"))
    with pytest.raises(R.ConstraintViolation, match="fxt"):
        R.simulate_reference("fxt", 0.05, params=R.reference_params(base))
    r = R.simulate_reference("fxt", 0.05, params=R.reference_params(sc))
    assert np.all(np.isfinite(r["q"])) and np.all(np.isfinite(r["u"]))


# ----------------------------------------------------------------------------------------------
# cross-check against the CasADi closed loop
# ----------------------------------------------------------------------------------------------

_COMPARED = ("q", "dq", "x_r", "dx_r", "W", "u", "tau")


def _as_dict(res):
    return {k: np.asarray(res[k] if isinstance(res, dict) else getattr(res, k)) for k in ("t",) + _COMPARED}


def _keys(theirs):
    # model-based controllers carry no weights in fxtsym.sim (W has 0 columns)
    return tuple(k for k in _COMPARED if not (k == "W" and theirs["W"].reshape(len(theirs["t"]), -1).shape[1] == 0))


def _run_casadi(sim, sc, name):
    try:
        return _as_dict(sim.simulate(sc, name, integrator="rk", control="zoh"))
    except sim.SimulationError as exc:  # a diverging run still gives its samples before the failure
        return _as_dict(exc.partial)


#: both sides run fixed-step RK4 with ZOH on the same grid, so only round-off separates them
#: (~1e-15 per evaluation, different operation order in CasADi and NumPy); over 2000 steps of the
#: contracting loop that stays << 1e-8 of each variable's peak, while any convention mismatch
#: (hold semantics O(dt) = 1e-3, sig regularisation, exponent reading) is orders larger.
CROSS_RTOL = 1e-7


@pytest.mark.slow
@pytest.mark.parametrize("name", R.CONTROLLERS)
def test_cross_check_casadi_sim_on_reference_start(name):
    sc = R.start_on_reference()
    sc = replace(sc, sim=replace(sc.sim, t_final=2.0))
    theirs = _run_casadi(sim, sc, name)
    ours = R.simulate_reference(name, 2.0, sc.sim.dt, "zoh", params=R.reference_params(sc))
    assert len(theirs["t"]) == len(ours["t"]), f"{name}: fxtsym.sim stopped at t = {theirs['t'][-1]}"
    bad = {k: v for k, v in R.first_divergence(ours, theirs, _keys(theirs), rtol=CROSS_RTOL).items() if v}
    assert not bad, f"{name}: first mismatches {bad}"


@pytest.mark.parametrize("name", R.CONTROLLERS)
def test_cross_check_casadi_first_sample_table1_start(name):
    """u(0), tau(0) from Table I's q(0) (before any integration: pure law, no integrator)."""
    from fxtsym.config import paper_scenario
    sc = paper_scenario()
    sc = replace(sc, sim=replace(sc.sim, t_final=sc.sim.dt))
    theirs = _run_casadi(sim, sc, name)
    c = R.control(P, R.controller_spec(name), 0.0, R.initial_state(P))
    np.testing.assert_allclose(theirs["u"][0], c["u"], rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(theirs["tau"][0], c["tau"], rtol=1e-10, atol=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("name, readings, options", [
    ("fxt-nn", dict(alpha_exponent="printed", omega="printed"), dict(reg_scope="all")),
    ("fxt", dict(model_based_known="all"), dict(eps=3e-4)),
])
def test_cross_check_casadi_sim_readings_and_options(name, readings, options):
    """The non-default readings / regularisation options map to the same law on both sides."""
    sc = R.start_on_reference()
    sc = replace(sc, readings=replace(sc.readings, **readings), sim=replace(sc.sim, t_final=1.0))
    theirs = _as_dict(sim.simulate(replace(sc, controller=replace(sc.controller, **options)),
                                   name, integrator="rk", control="zoh"))
    over = {"sig_eps_scope": options.get("reg_scope", "alpha"), "sig_eps": options.get("eps", 1e-4)}
    ours = R.simulate_reference(name, 1.0, sc.sim.dt, "zoh", params=R.reference_params(sc, **over))
    bad = {k: v for k, v in R.first_divergence(ours, theirs, _keys(theirs), rtol=CROSS_RTOL).items() if v}
    assert not bad, f"{name} {readings} {options}: first mismatches {bad}"


def test_s3_9_unregularised_dalpha_at_z1_zero_is_an_error():
    """sig_eps = 0: d/dz1 sig(z1)^(2q-1) is infinite at z1 = 0 (on-reference start): a clear error, not a number."""
    p = R.reference_params(R.start_on_reference(), sig_eps=0.0)
    with pytest.raises(R.ConstraintViolation, match="sig_eps"):
        R.simulate_reference("fxt", 0.01, params=p)
    R.simulate_reference("tviblf", 0.01, params=p)  # no fractional power in alpha: fine


def test_cross_check_detects_a_planted_convention_change():
    """The cross-check's tolerance catches an O(dt) convention difference (ZOH of u instead of tau)."""
    sc = R.start_on_reference()
    sc = replace(sc, sim=replace(sc.sim, t_final=0.2))
    theirs = _as_dict(sim.simulate(sc, "fxt-nn", integrator="rk", control="zoh"))
    ours = R.simulate_reference("fxt-nn", 0.2, sc.sim.dt, "zoh", params=R.reference_params(sc), hold="u")
    bad = {k: v for k, v in R.first_divergence(ours, theirs, _keys(theirs), rtol=CROSS_RTOL).items() if v}
    assert {"dq", "u"} <= set(bad)
