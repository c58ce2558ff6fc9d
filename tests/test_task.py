"""The task model of an n-link planar arm: (eq4) for n = 2, 3 and its dynamically consistent form for n > 3.

Every check measures a property against theory with an independent computation (NumPy linear
algebra on the model's numbers, an energy balance along a simulated motion); every derivative is
CasADi AD.
"""
from __future__ import annotations

import inspect
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from numpydoc.docscrape import FunctionDoc

from fxtsym.models import plant as plant_mod
from fxtsym.models import task as task_mod
from fxtsym.config import ConfigError, Plant, from_dict, load
from fxtsym.models.plant import PlanarArm, cartesian_coefficients, planar_arm_sympy
from fxtsym.models.task import dynamically_consistent_coefficients, null_space_torque, task_model

#: the 4-link example of the report: tip 0.32 m from the base, phi(0) = 0
Q0_FOUR = (math.pi / 4, 5 * math.pi / 6, -5 * math.pi / 12, -2 * math.pi / 3)


def _scenario(masses, lengths, q0, **plant):
    """A valid scenario of any n (gains etc. with one entry per task axis)."""
    n = len(masses)
    m = 2 if n == 2 else 3
    v = [1.0] * m
    return from_dict({"plant": {"masses": list(masses), "lengths": list(lengths), **plant},
                      "gains": {k: v for k in ("theta1", "theta2", "kappa1", "k1", "k2", "k3")},
                      "admittance": {k: v for k in ("km", "kb", "kk", "a")},
                      "constraints": {"offset": [0.5] * m, "amp": [0.1] * m, "freq": [0.2] * m, "phase": [0.0] * m},
                      "bounds": {"eps_bar": [0.1]}, "sim": {"q0": list(q0), "dq0": [0.0] * n}})


def _random_arm(rng, n):
    return tuple(rng.uniform(0.3, 2.0, n)), tuple(rng.uniform(0.1, 0.4, n))


def _random_state(rng, n):
    """Joint state away from the singular stretched/folded configurations (``|sin q_i| > 0.3``)."""
    q = rng.uniform(0.3, math.pi - 0.3, n) * rng.choice([-1, 1], n)
    return q, rng.normal(size=n)


def _eval(tm, q, dq):
    return {k: np.asarray(v) for k, v in tm.function()(q=q, dq=dq).items()}


def _numpy_planar(masses, lengths, q):
    """Independent NumPy model of the point-mass arm: ``M = sum m_k J_k^T J_k`` and the pose Jacobian."""
    n = len(q)
    th = np.cumsum(q)
    l = np.asarray(lengths)
    M = np.zeros((n, n))
    for k in range(n):
        Jk = np.zeros((2, n))
        for i in range(k + 1):
            Jk[0, i] = -np.sum(l[i:k + 1] * np.sin(th[i:k + 1]))
            Jk[1, i] = np.sum(l[i:k + 1] * np.cos(th[i:k + 1]))
        M += masses[k] * Jk.T @ Jk
    Jp = np.vstack([[-np.sum(l[i:] * np.sin(th[i:])) for i in range(n)],
                    [np.sum(l[i:] * np.cos(th[i:])) for i in range(n)]])
    return M, (Jp if n == 2 else np.vstack([Jp, np.ones(n)]))


# (a) ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [4, 5])
def test_task_inertia_Mx_is_J_Minv_JT_inverse_symmetric_positive_definite(n):
    rng = np.random.default_rng(10 + n)
    masses, lengths = _random_arm(rng, n)
    tm = task_model(_scenario(masses, lengths, np.zeros(n)))
    assert (tm.n, tm.m, tm.kind, tm.redundancy) == (n, 3, "pose", "pinv_damping")
    for _ in range(5):
        q, dq = _random_state(rng, n)
        r = _eval(tm, q, dq)
        M, J = _numpy_planar(masses, lengths, q)
        np.testing.assert_allclose(r["M"], M, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(r["J"], J, rtol=1e-12, atol=1e-14)
        Mx = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        np.testing.assert_allclose(r["Mx"], Mx, rtol=1e-9, atol=1e-12 * np.abs(Mx).max())
        np.testing.assert_array_equal(r["Mx"], r["Mx"].T)
        assert np.linalg.eigvalsh(r["Mx"]).min() > 0


# (b) ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_eq4_dynamic_consistency_task_acceleration_under_torque_u(n):
    """``tau = torque(u)`` in (eq1): ``M_x ddx + C_x dx + G_x + F_x = u + f_e`` for any state and ``f_e``."""
    rng = np.random.default_rng(20 + n)
    masses, lengths = _random_arm(rng, n)
    tm = task_model(_scenario(masses, lengths, np.zeros(n), k_null=rng.uniform(0.5, 3.0)))
    plant, torque = tm.forward_dynamics(), tm.torque_function()
    assert plant.size1_in(3) == tm.m and torque.size1_in(2) == tm.m
    for _ in range(5):
        q, dq = _random_state(rng, n)
        u, fe = rng.normal(size=tm.m) * 5, rng.normal(size=tm.m) * 5
        r = _eval(tm, q, dq)
        tau = np.asarray(torque(q, dq, u)).ravel()
        ddq = np.asarray(plant(q, dq, tau, fe)).ravel()
        ddx = r["J"] @ ddq + r["Jdot"] @ dq
        terms = [r["Mx"] @ ddx, r["Cx"] @ r["dx"].ravel(), r["Gx"].ravel(), r["Fx"].ravel()]
        scale = max(np.abs(t).max() for t in terms + [u + fe])
        np.testing.assert_allclose(sum(terms), u + fe, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("n", [4, 5])
def test_property2_task_space_dMx_minus_2Cx_skew_symmetric(n):
    """The chosen ``C_x = J^#T (C - M J^# Jdot) J^#`` keeps Property 2 (``dM_x/dt`` by AD)."""
    rng = np.random.default_rng(30 + n)
    masses, lengths = _random_arm(rng, n)
    tm = task_model(_scenario(masses, lengths, np.zeros(n)))
    S = ca.Function("S", [tm.q, tm.dq], [ca.jtimes(tm.Mx, tm.q, tm.dq) - 2 * tm.Cx])
    for _ in range(5):
        q, dq = _random_state(rng, n)
        s = np.asarray(S(q, dq))
        np.testing.assert_allclose(s + s.T, 0, atol=1e-9 * np.abs(s).max())


def test_self_motion_coupling_mu_N_is_what_Cx_dx_misses():
    """``C_x dx + mu_N = (J^#T C - M_x Jdot) dq``, and ``mu_N = 0`` when ``dq`` has no self-motion."""
    rng = np.random.default_rng(33)
    masses, lengths = _random_arm(rng, 4)
    pm = plant_mod.export_plant_model(PlanarArm(masses, lengths))
    x = ca.vertcat(pm.fk, ca.sum1(pm.q))
    J = ca.jacobian(x, pm.q)
    c = dynamically_consistent_coefficients(pm.M, pm.C, pm.G, pm.F, J, ca.jtimes(J, pm.q, pm.dq), pm.dq)
    f = ca.Function("f", [pm.q, pm.dq], [c["Cx"] @ (J @ pm.dq) + c["mu_N"], c["mu_N"], c["Jsharp"], pm.M, pm.C,
                                         J, ca.jtimes(J, pm.q, pm.dq)])
    q, dq = _random_state(rng, 4)
    lhs, _, Js, M, C, Jn, Jd = (np.asarray(v) for v in f(q, dq))
    Mx = np.linalg.inv(Jn @ np.linalg.solve(M, Jn.T))
    np.testing.assert_allclose(lhs.ravel(), (Js.T @ C - Mx @ Jd) @ dq, rtol=1e-9, atol=1e-12)
    dq_range = Js @ (Jn @ dq)  # no self-motion component
    mu = np.asarray(f(q, dq_range)[1]).ravel()
    assert np.abs(mu).max() < 1e-12 * np.abs(lhs).max()


# (c) ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [4, 5])
def test_null_space_torque_gives_no_task_acceleration(n):
    """``J M^-1 (I - J^T J^#T) tau_0 = 0`` for the damping torque and for any ``tau_0``."""
    rng = np.random.default_rng(40 + n)
    masses, lengths = _random_arm(rng, n)
    tm = task_model(_scenario(masses, lengths, np.zeros(n), k_null=2.0))
    tau0 = ca.SX.sym("tau0", n)
    f = ca.Function("f", [tm.q, tm.dq, tau0], [ca.solve(tm.M, tm.tau_null),
                                               ca.solve(tm.M, null_space_torque(tm.J, tm.Jsharp, tau0)), tm.J])
    for _ in range(5):
        q, dq = _random_state(rng, n)
        t0 = rng.normal(size=n)
        a_damp, a_any, J = (np.asarray(v) for v in f(q, dq, t0))
        assert np.abs(a_damp).max() > 1e-3  # the torque is not zero, it is only invisible to the task
        np.testing.assert_allclose(J @ a_damp, 0, atol=1e-11 * np.abs(a_damp).max())
        np.testing.assert_allclose(J @ a_any, 0, atol=1e-11 * np.abs(a_any).max())


def test_null_space_damping_power_on_pure_self_motion():
    """With the task at rest (``J dq = 0``) the null-space torque's power is ``-k_null |dq|^2``."""
    rng = np.random.default_rng(45)
    tm = task_model(_scenario((1.5, 1.0, 0.8, 0.5), (0.3, 0.25, 0.2, 0.15), Q0_FOUR, k_null=1.7))
    f = ca.Function("f", [tm.q, tm.dq], [tm.tau_null, tm.J])
    for _ in range(5):
        q, _ = _random_state(rng, 4)
        J = np.asarray(f(q, np.zeros(4))[1])
        dq = np.linalg.svd(J)[2][-1] * rng.uniform(0.5, 2)  # the null direction of J
        tau_n = np.asarray(f(q, dq)[0]).ravel()
        assert float(dq @ tau_n) == pytest.approx(-1.7 * float(dq @ dq), rel=1e-10)


def _self_motion_run(k_null, t_final=8.0):
    """Task held at rest by computed torque; self-motion started at 1 rad/s. Energy balance on the run."""
    masses, lengths = (1.5, 1.0, 0.8, 0.5), (0.3, 0.25, 0.2, 0.15)
    tm = task_model(_scenario(masses, lengths, Q0_FOUR, k_null=k_null))
    q, dq = tm.q, tm.dq
    dx = tm.J @ dq
    u = tm.Mx @ (-100 * tm.x - 20 * dx) + tm.Cx @ dx + tm.Gx + tm.Fx
    ddq = tm.forward_dynamics()(q, dq, tm.torque(u), ca.DM.zeros(tm.m))
    th = ca.cumsum(q)
    P = sum(masses[k] * 9.81 * sum(lengths[a] * ca.sin(th[a]) for a in range(k + 1)) for k in range(4))
    E = 0.5 * ca.dot(dq, tm.M @ dq) + P
    grid = np.linspace(0, t_final, 81)
    F = ca.integrator("F", "cvodes", {"x": ca.vertcat(q, dq), "ode": ca.vertcat(dq, ddq),
                                      "quad": ca.sumsqr(dq)}, 0, grid, {"abstol": 1e-11, "reltol": 1e-11})
    J0 = np.asarray(ca.Function("J", [q], [tm.J])(Q0_FOUR))
    dq0 = np.linalg.svd(J0)[2][-1]
    out = F(x0=np.r_[Q0_FOUR, dq0])
    X, D = np.asarray(out["xf"]), np.asarray(out["qf"]).ravel()
    Ef = np.asarray(ca.Function("E", [q, dq], [E, tm.x]).map(grid.size)(X[:4], X[4:])[0]).ravel()
    xs = np.asarray(ca.Function("x", [q], [tm.x]).map(grid.size)(X[:4]))
    E0 = float(ca.Function("E", [q, dq], [E])(Q0_FOUR, dq0))
    return E0, Ef, D, np.linalg.norm(X[4:], axis=0), xs


def test_null_space_damping_drains_self_motion_energy_while_task_holds():
    """``E(t) - E(0) = -k_null int |dq|^2`` (the task force does no work at rest) and the self-motion settles;
    with ``k_null = 0`` (planted: no damping) the same run keeps its energy and keeps moving."""
    E0, E, D, speed, xs = _self_motion_run(1.0)
    assert np.abs(xs).max() < 1e-6  # the task never moved: x(0) = 0, dx(0) = J dq0 = 0
    np.testing.assert_allclose(E - E0, -1.0 * D, atol=1e-6 * abs(E0))
    assert speed[-1] < 1e-3 * speed.max()
    E0, E, _, speed, _ = _self_motion_run(0.0)
    np.testing.assert_allclose(E, E0, atol=1e-6 * abs(E0))
    assert speed[-20:].max() > 0.1 * speed.max()


# (d) ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [2, 3])
def test_eq4_square_task_functions_equal_Jinv_T_M_Jinv(n):
    """n = 2, 3: ``M_x = J^-T M J^-1``, ``C_x = J^-T (C - M J^-1 Jdot) J^-1``, ``G_x = J^-T G``, ``F_x = J^-T F``,
    ``tau = J^T u`` exactly, on the model's own M, C, G, F, J, Jdot (NumPy inverse)."""
    rng = np.random.default_rng(50 + n)
    masses, lengths = (1.5, 1.0, 1.0)[:n], (0.3, 0.3, 0.2)[:n]
    tm = task_model(_scenario(masses, lengths, np.full(n, 0.5)))
    assert (tm.m, tm.redundancy, tm.kind) == (n, None, "position" if n == 2 else "pose")
    torque = tm.torque_function()
    for _ in range(5):
        q, dq = _random_state(rng, n)
        r = _eval(tm, q, dq)
        M, J = _numpy_planar(masses, lengths, q)
        np.testing.assert_allclose(r["M"], M, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(r["J"], J, rtol=1e-12, atol=1e-14)
        Ji = np.linalg.inv(r["J"])
        want = {"Mx": Ji.T @ r["M"] @ Ji, "Cx": Ji.T @ (r["C"] - r["M"] @ Ji @ r["Jdot"]) @ Ji,
                "Gx": Ji.T @ r["G"], "Fx": Ji.T @ r["F"]}
        for k, w in want.items():
            np.testing.assert_allclose(r[k], w, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(w).max()), err_msg=k)
        u = rng.normal(size=n)
        # to rounding, not bitwise: the angle-addition form of J (fxtsym.models.plant) is evaluated in a different
        # order inside the torque Function than in this one
        want_tau = np.asarray(ca.Function("t", [tm.q], [tm.J.T @ u])(q)).ravel()
        np.testing.assert_allclose(np.asarray(torque(q, dq, u)).ravel(), want_tau, rtol=1e-14,
                                   atol=1e-15 * np.abs(want_tau).max())
    if n == 2:  # Section IV's F, and the plant module's own (eq4)
        pm = plant_mod.export_plant_model()
        r = _eval(tm, q, dq)
        for k, v in zip(("Mx", "Cx", "Gx", "Fx"), pm.functions["cartesian"](q, dq)):
            np.testing.assert_array_equal(r[k], np.asarray(v))


def test_dynamically_consistent_form_reduces_to_eq4_for_square_J():
    """The n > 3 formulas applied to the 3-link pose task give (eq4) (``J^# = J^-1``, ``mu_N = 0``)."""
    pm = plant_mod.export_plant_model(PlanarArm((1.5, 1.0, 1.0), (0.3, 0.3, 0.2)))
    J = ca.jacobian(ca.vertcat(pm.fk, ca.sum1(pm.q)), pm.q)
    Jd = ca.jtimes(J, pm.q, pm.dq)
    a = dynamically_consistent_coefficients(pm.M, pm.C, pm.G, pm.F, J, Jd, pm.dq)
    b = cartesian_coefficients(pm.M, pm.C, pm.G, pm.F, J, Jd)
    keys = ("Mx", "Cx", "Gx", "Fx")
    f = ca.Function("f", [pm.q, pm.dq], [a[k] for k in keys] + [b[k] for k in keys])
    rng = np.random.default_rng(55)
    for _ in range(5):
        out = [np.asarray(v) for v in f(*_random_state(rng, 3))]
        for k, x, y in zip(keys, out[:4], out[4:]):
            np.testing.assert_allclose(x, y, rtol=1e-9, atol=1e-11 * max(1.0, np.abs(y).max()), err_msg=k)


def test_closed_form_mass_matrix_equals_simplified_euler_lagrange():
    """The n > 3 path of :func:`planar_arm_sympy` (reduced ``M`` written directly) is the same model."""
    a, b = planar_arm_sympy(2, closed_form=True), planar_arm_sympy(2, closed_form=False)
    for k in ("M", "C", "G", "J"):
        assert (a[k] - b[k]).applyfunc(sp.simplify) == sp.zeros(*a[k].shape), k
    a, b = planar_arm_sympy(3, closed_form=True), planar_arm_sympy(3)
    syms = list(a["q"]) + list(a["dq"]) + list(a["m"]) + list(a["l"]) + [a["g"]]
    rng = np.random.default_rng(56)
    for k in ("M", "C", "G"):
        fa, fb = sp.lambdify(syms, a[k], "numpy"), sp.lambdify(syms, b[k], "numpy")
        for _ in range(5):
            v = np.r_[rng.normal(size=6), rng.uniform(0.5, 2, 6), 9.81]
            np.testing.assert_allclose(fa(*v), fb(*v), rtol=1e-12, atol=1e-12, err_msg=k)


# (e) ------------------------------------------------------------------------------------------------
def test_task_model_refuses_one_link_plant_before_work(monkeypatch):
    sc = _scenario((1.5, 1.0), (0.3, 0.3), (0.5, 1.5))
    bad = object.__new__(Plant)  # a [plant] that skipped its validation (n = 1)
    for f, v in vars(sc.plant).items():
        object.__setattr__(bad, f, v)
    object.__setattr__(bad, "masses", (1.5,))
    object.__setattr__(bad, "lengths", (0.3,))
    object.__setattr__(sc, "plant", bad)

    def no_work(*a, **k):
        raise AssertionError("symbolic work started before the [plant] check")

    monkeypatch.setattr(task_mod, "export_plant_model", no_work)
    with pytest.raises(ConfigError, match=r"\[plant\] masses"):
        task_model(sc)
    with pytest.raises(ConfigError, match=r"\[plant\] masses"):  # the user-facing path says the same
        _scenario((1.5,), (0.3,), (0.5,))


# PlanarArm vs [plant] ----------------------------------------------------------------------------
@pytest.mark.parametrize("kw", [
    dict(masses=(1.0, -1.0), lengths=(0.3, 0.3)), dict(masses=(1.0, math.inf), lengths=(0.3, 0.3)),
    dict(masses=(1.0, 1.0), lengths=(0.3, math.nan)), dict(masses=(1.0, 1.0), lengths=(0.3,)),
    dict(masses=(1.0, 1.0), lengths=(0.3, 0.3), gravity=-1.0),
    dict(masses=(1.0, 1.0), lengths=(0.3, 0.3), gravity=math.inf),
    dict(masses=(1.0, 1.0, 1.0), lengths=(0.3, 0.3, 0.3), disturbance="paper"),
    dict(masses=(1.0, 1.0), lengths=(0.3, 0.3), disturbance="wind"),
])
def test_planar_arm_refuses_what_plant_table_refuses(kw):
    with pytest.raises(ConfigError):
        Plant(**kw)
    with pytest.raises(ValueError, match="invalid PlanarArm"):
        PlanarArm(**kw)


@pytest.mark.parametrize("n, dist", [(2, "auto"), (2, "paper"), (2, "none"), (3, "auto"), (4, "none"), (5, "auto")])
def test_planar_arm_accepts_what_plant_table_accepts(n, dist):
    p = Plant(masses=(1.0,) * n, lengths=(0.2,) * n, gravity=0.0, disturbance=dist)
    arm = PlanarArm.from_plant(p)
    assert (arm.n, arm.disturbance, arm.gravity) == (n, p.arm_disturbance, 0.0)
    assert PlanarArm((1.0,) * n, (0.2,) * n, disturbance=dist).disturbance == p.arm_disturbance


def test_planar_arm_keeps_one_link_models():
    assert PlanarArm((1.0,), (0.5,)).disturbance == "none"
    with pytest.raises(ConfigError, match=r"\[plant\] masses"):
        Plant(masses=(1.0,), lengths=(0.5,))


# the 4-link example ----------------------------------------------------------------------------
def test_four_link_example_scenario_and_its_task_model(tmp_path):
    text = """
[plant]
masses = [1.5, 1.0, 0.8, 0.5]
lengths = [0.3, 0.25, 0.2, 0.15]
k_null = 1.0
[gains]
theta1 = [10.0, 20.0, 1.0]
theta2 = [0.01, 0.01, 0.01]
kappa1 = [5.0, 22.0, 5.0]
k1 = [5.0, 22.0, 0.6]
k2 = [100.0, 2000.0, 0.6]
k3 = [200.0, 3000.0, 1.2]
[admittance]
km = [20.0, 20.0, 20.0]
kb = [20.0, 20.0, 20.0]
kk = [100.0, 100.0, 100.0]
a = [1.0, 2.0, 0.2]
[constraints]
offset = [0.48, -0.48, 0.5]
amp = [0.1, 0.1, 0.1]
freq = [0.2, 0.2, 0.2]
phase = [-1.0471975511965976, -1.5707963267948966, 0.0]
[trajectory]
phi_amp = 0.1
phi_freq = 0.5
[sim]
q0 = [%s]
dq0 = [0.0, 0.0, 0.0, 0.0]
[bounds]
eps_bar = [0.1, 0.1, 0.1]
""" % ", ".join(repr(v) for v in Q0_FOUR)
    p = tmp_path / "four.toml"
    p.write_text(text)
    sc = load(p)
    assert (sc.n, sc.m) == (4, 3)
    tm = task_model(sc)
    r = _eval(tm, np.array(sc.sim.q0), np.zeros(4))
    M, J = _numpy_planar(sc.masses, sc.lengths, np.array(sc.sim.q0))
    tip = np.array([np.sum(np.array(sc.lengths) * f(np.cumsum(sc.sim.q0))) for f in (np.cos, np.sin)])
    assert 0.2 < np.linalg.norm(tip) < 0.4
    np.testing.assert_allclose(r["x"].ravel(), 0, atol=1e-12)  # origin_at_q0 and phi(0) = 0
    assert np.linalg.svd(J, compute_uv=False).min() > 0.2  # well conditioned start
    np.testing.assert_allclose(r["Mx"], np.linalg.inv(J @ np.linalg.solve(M, J.T)), rtol=1e-9)
    # the orientation gains follow its inertia: k3 / M_x33 as in the 3-link scenario (k3 = 2 there)
    M3, J3 = _numpy_planar((1.5, 1.0, 1.0), (0.3, 0.3, 0.2), np.array([math.pi / 6, 2 * math.pi / 3, -5 * math.pi / 6]))
    Mx3 = np.linalg.inv(J3 @ np.linalg.solve(M3, J3.T))
    assert sc.gains.k3[2] / r["Mx"][2, 2] == pytest.approx(2.0 / Mx3[2, 2], rel=0.05)


# numpydoc ---------------------------------------------------------------------------------------------
def _public_callables():
    for mod in (task_mod, plant_mod):
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isclass(obj):
                yield f"{mod.__name__}.{name}", obj
                for attr, member in vars(obj).items():
                    if not attr.startswith("_") and (inspect.isfunction(member) or isinstance(member, classmethod)):
                        yield f"{mod.__name__}.{name}.{attr}", getattr(obj, attr)
            elif callable(obj):
                yield f"{mod.__name__}.{name}", obj


@pytest.mark.parametrize("name, obj", list(_public_callables()), ids=lambda v: v if isinstance(v, str) else "")
def test_numpydoc_sections_of_public_callables(name, obj):
    doc = inspect.getdoc(obj)
    assert doc, f"{name} has no docstring"
    if inspect.isclass(obj):
        return
    sig = inspect.signature(obj)
    params = [p for p in sig.parameters if p not in ("self", "cls")]
    parsed = FunctionDoc(obj)
    if params:
        assert parsed["Parameters"], f"{name} takes {params} but has no Parameters section"
        documented = {n.strip() for p in parsed["Parameters"] for n in p.name.split(",")}
        assert set(params) <= documented, f"{name}: undocumented parameters {set(params) - documented}"
    if sig.return_annotation not in (inspect.Signature.empty, None, "None"):
        assert parsed["Returns"], f"{name} returns something but has no Returns section"


def test_table_i_x0_is_exactly_zero_under_origin_at_q0():
    """Table I's x(0) = [0, 0] at its q(0), exactly (not an ulp): the unregularised sig(z1)^(2 q_c - 1) of
    (s3_9) is singular exactly at z1 = 0, so the eps = 0 reading of reproduce depends on it."""
    from fxtsym.config import paper_scenario

    sc = paper_scenario()
    tm = task_model(sc)
    x = np.asarray(ca.Function("x", [tm.q], [tm.x])(np.asarray(sc.sim.q0))).ravel()
    assert np.array_equal(x, np.zeros(2))
