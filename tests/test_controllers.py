"""The six controllers: (s3_9) and its AD derivative, (s3_10), (s3_14)/(s3_15), (s3_32), readings, bad input."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from fxtsym import blf
from fxtsym.config import ConfigError, from_dict, paper_scenario
from fxtsym.config import ControllerSettings
from fxtsym.laws.controllers import build_controller, design_bound, validate
from fxtsym.laws.registry import names

CONTROLLERS = names()
from fxtsym.models.task import task_model
from fxtsym.models.plant import export_plant_model

DESIGN_IN = ("eta1", "eta2", "x_r", "dx_r", "ddx_r", "k_c", "dk_c", "ddk_c")


def _scenario(**readings):
    sc = paper_scenario()
    return dataclasses.replace(sc, readings=dataclasses.replace(sc.readings, **readings)) if readings else sc


def _design_points(rng, n_pts=6, tiny=False):
    pts = []
    for j in range(n_pts):
        k = rng.uniform(0.35, 0.6, 2)
        xr = rng.uniform(-0.7, 0.7, 2) * k
        eta = rng.uniform(-0.9, 0.9, 2) * k
        if tiny and j == 0:  # inside the core's Taylor branch
            eta = xr + 1e-5 * (k - np.abs(xr))
        pts.append(dict(eta1=eta, eta2=rng.normal(size=2) * 0.2, x_r=xr, dx_r=rng.normal(size=2) * 0.1,
                        ddx_r=rng.normal(size=2) * 0.5, k_c=k, dk_c=rng.normal(size=2) * 0.05,
                        ddk_c=rng.normal(size=2) * 0.5))
    return pts


def _alpha_fd(design, p, h=1e-6):
    """Central difference of alpha along the curve whose velocity is (eta2, dx_r, ddx_r, dk_c, ddk_c)."""
    def at(s):
        a = dict(p)
        a["eta1"] = p["eta1"] + s * p["eta2"]
        a["x_r"] = p["x_r"] + s * p["dx_r"]
        a["dx_r"] = p["dx_r"] + s * p["ddx_r"]
        a["k_c"] = p["k_c"] + s * p["dk_c"]
        a["dk_c"] = p["dk_c"] + s * p["ddk_c"]
        return np.asarray(design(**a)["alpha"]).ravel()
    return (at(h) - at(-h)) / (2 * h)


@pytest.mark.parametrize("name,readings,eps", [
    ("fxt", {}, 1e-4), ("fxt", {}, 0.0), ("fxt", {"alpha_exponent": "printed"}, 1e-4),
    ("fxt", {"omega": "printed"}, 1e-4), ("tviblf", {}, 1e-4), ("fxt-nn", {"theta": "per_axis"}, 1e-4)])
def test_s3_9_alpha_dot_matches_central_differences(name, readings, eps):
    c = build_controller(name, _scenario(**readings), ControllerSettings(eps=eps))
    rng = np.random.default_rng(11)
    for p in _design_points(rng, tiny=True):
        ad = np.asarray(c.design(**p)["dalpha"]).ravel()
        fd = _alpha_fd(c.design, p)
        np.testing.assert_allclose(ad, fd, rtol=2e-6, atol=1e-7 * (1 + np.abs(fd).max()))


def test_s3_9_alpha_dot_dropping_a_term_is_caught():
    """Dropping the ddk_c (or ddx_r) chain-rule term changes dalpha by far more than the FD tolerance."""
    c = build_controller("fxt", paper_scenario())
    p = _design_points(np.random.default_rng(5), 1)[0]
    fd = _alpha_fd(c.design, p)
    for drop in ("ddk_c", "ddx_r"):
        q = dict(p)
        q[drop] = np.zeros(2)
        ad = np.asarray(c.design(**q)["dalpha"]).ravel()
        assert np.max(np.abs(ad - fd)) > 1e3 * 1e-7 * (1 + np.abs(fd).max())


def _v1dot_and_s3_10(exponent):
    """V1dot by AD of the core's V along eta1' = z2 + alpha, and (s3_10)'s right-hand side."""
    sc = _scenario(alpha_exponent=exponent)
    c = build_controller("fxt", sc, ControllerSettings(eps=0.0))
    s = {k: ca.SX.sym(k, 2) for k in DESIGN_IN}
    z2 = ca.SX.sym("z2", 2)
    alpha = c.design(*[s[k] for k in DESIGN_IN])[0]
    V = ca.sum1(blf.tviblf_sx(s["eta1"] - s["x_r"], s["x_r"], s["k_c"])["V"])
    Vdot = ca.jtimes(V, ca.vertcat(s["eta1"], s["x_r"], s["k_c"]), ca.vertcat(z2 + alpha, s["dx_r"], s["dk_c"]))
    f = ca.Function("v", [*[s[k] for k in DESIGN_IN], z2], [Vdot])
    g = sc.gains
    th1, th2 = c.theta
    out = []
    for p in _design_points(np.random.default_rng(2), 8):
        zz = np.asarray(p["eta1"]) - p["x_r"]
        w = rng_z2 = np.random.default_rng(int(1e6 * abs(zz[0]))).normal(size=2) * 0.1
        G = p["k_c"] ** 2 / (p["k_c"] ** 2 - p["eta1"] ** 2)
        rhs = (np.sum(zz * w * G) - np.sum(np.array(g.kappa1) * zz**2 * G)
               - np.sum(np.array(th1) * (zz**2 * G) ** g.p_c) - np.sum(np.array(th2) * (zz**2 * G) ** g.q_c))
        out.append((float(f(*[p[k] for k in DESIGN_IN], rng_z2)), rhs))
    return np.array(out)


def test_s3_10_closed_loop_V1dot():
    """With the consistent exponent (p_c - 1, q_c - 1), V1dot along the loop equals (s3_10) exactly."""
    v = _v1dot_and_s3_10("consistent")
    np.testing.assert_allclose(v[:, 0], v[:, 1], rtol=1e-9, atol=1e-12)


def test_s3_10_fails_with_the_printed_exponent():
    """The printed (s3_9) exponent p_c + 1 does not give (s3_10) (the verifier's finding)."""
    v = _v1dot_and_s3_10("printed")
    assert np.max(np.abs(v[:, 0] - v[:, 1]) / (1 + np.abs(v[:, 1]))) > 1e-3


def _step_point(c, rng, t=7.3):
    q = np.array([0.4, 2.4]) + rng.normal(size=2) * 0.05
    return dict(t=t, q=q, dq=rng.normal(size=2) * 0.3, fe=rng.normal(size=2),
                xa=np.array([0.1, 0.15, -0.05, 0.07]) + rng.normal(size=4) * 0.01,
                W=rng.normal(size=c.n_W) * 0.5)


@pytest.mark.parametrize("name", ["fxt", "tviblf", "iblf"])
def test_s3_15_closed_loop_V2dot_with_known_model(name):
    """(s3_13)-(s3_15) with F known: V2dot along the plant equals z2^T(-g z1 - k1 z2 - fixed-time terms).

    Checks (eq1), (eq4), Property 2 of the Cartesian model and the assembly of (s3_14) together.
    """
    sc = _scenario(model_based_known="all")
    c = build_controller(name, sc, ControllerSettings(eps=0.0))
    st = c.step
    sy = {k: ca.SX.sym(k, st.size1_in(k)) for k in st.name_in()}
    o = st(**sy)
    ddq = c.plant(sy["q"], sy["dq"], o["tau"], sy["fe"])
    V2dot = ca.jtimes(o["V2"], ca.vertcat(sy["t"], sy["q"], sy["dq"], sy["xa"]),  # (1 x 1)
                      ca.vertcat(1, sy["dq"], ddq, o["dxa"]))
    f = ca.Function("f", [sy[k] for k in st.name_in()], [V2dot, o["z1"], o["z2"], o["x"], o["k_c"]],
                    st.name_in(), ["V2dot", "z1", "z2", "x", "k"])
    g = sc.gains
    rng = np.random.default_rng(4)
    for _ in range(5):
        p = _step_point(c, rng)
        r = {k: np.asarray(v).ravel() for k, v in f(**p).items()}
        G = r["k"] ** 2 / (r["k"] ** 2 - r["x"] ** 2)
        z1, z2 = r["z1"], r["z2"]
        rhs = -G * z1 - np.array(g.k1) * z2
        if name == "fxt":
            rhs = rhs - 2.0 ** -g.p_c * np.array(g.k2) * z2**5 \
                - 2.0 ** -g.q_c * np.array(g.k3) * np.sign(z2) * np.abs(z2) ** (2 * g.q_c - 1)
        assert r["V2dot"][0] == pytest.approx(float(z2 @ rhs), rel=1e-8, abs=1e-9)


def test_s3_14_and_s3_32_assembly_matches_numpy():
    sc = paper_scenario()
    tm = task_model(sc).function()
    g = sc.gains
    rng = np.random.default_rng(8)
    for name in CONTROLLERS:
        c = build_controller(name, sc, ControllerSettings(eps=0.0))
        p = _step_point(c, rng)
        o = {k: np.asarray(v).ravel() for k, v in c.step(**p).items()}
        T = {k: np.asarray(v) for k, v in tm(q=p["q"], dq=p["dq"]).items()}
        G = o["k_c"] ** 2 / (o["k_c"] ** 2 - o["x"] ** 2)
        fb = -p["fe"] - G * o["z1"] - np.array(g.k1) * o["z2"]
        if c.fixed_time:
            z2 = o["z2"]
            fb -= 2.0 ** -g.p_c * np.array(g.k2) * z2**5 + 2.0 ** -g.q_c * np.array(g.k3) * np.sign(z2) * np.abs(
                z2) ** (2 * g.q_c - 1)
        if c.nn:
            Z = np.concatenate([p["q"], p["dq"], o["alpha"], o["dalpha"]])
            S = np.exp(-np.sum((Z[None, :] - np.array(sc.nn.centers)[:, None]) ** 2, axis=1) / sc.nn.width**2)
            u = -p["W"].reshape(2, -1) @ S + fb
        else:
            u = T["Gx"].ravel() + T["Mx"] @ o["dalpha"] + T["Cx"] @ o["alpha"] + fb
        np.testing.assert_allclose(o["u"], u, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(o["tau"], T["J"].T @ u, rtol=1e-10, atol=1e-10)
        assert o["x"] == pytest.approx(T["x"].ravel())


def test_remark4_tviblf_is_fxt_without_fixed_time_terms():
    sc = paper_scenario()
    fxt = build_controller("fxt", sc, ControllerSettings(eps=0.0))
    tv = build_controller("tviblf", sc)
    g = sc.gains
    th1, th2 = fxt.theta
    for p in _design_points(np.random.default_rng(9), 4):
        a_f = np.asarray(fxt.design(**p)["alpha"]).ravel()
        a_t = np.asarray(tv.design(**p)["alpha"]).ravel()
        z, k = p["eta1"] - p["x_r"], p["k_c"]
        D = k**2 - p["eta1"] ** 2
        ft = (np.array(th1) * z**5 * k**4 / D**2
              + np.array(th2) * np.sign(z) * np.abs(z) ** (2 * g.q_c - 1) * k ** (2 * g.q_c - 2) / D ** (g.q_c - 1))
        np.testing.assert_allclose(a_t - a_f, ft, rtol=1e-9, atol=1e-12)


def test_kc_literal_law_equals_abs_law():
    """Every formula depends on k_c through k_c^2, k_c dk_c or ratios: the literal k_c2 < 0 gives the same tau."""
    # independent of the controller's parity shortcut: the core's closed form at -k_c
    z, x, k = ca.SX.sym("z"), ca.SX.sym("x"), ca.SX.sym("k")
    core = blf.tviblf_sx(z, x, k)
    f = ca.Function("c", [z, x, k], [core["V"], core["rho"], core["omega"], core["gain"]])
    for zz, xx, kk in ((0.1, 0.05, 0.4), (-0.2, 0.1, 0.5), (0.05, -0.2, 0.45)):
        a, b = [np.array([float(v) for v in f(zz, xx, s * kk)]) for s in (1, -1)]
        np.testing.assert_allclose(b, a * np.array([1, 1, -1, 1]), rtol=1e-10)
    lit = build_controller("fxt", _scenario(kc_sign="literal"))
    ab = build_controller("fxt", paper_scenario())
    rng = np.random.default_rng(1)
    for _ in range(3):
        p = _step_point(ab, rng, t=rng.uniform(0, 60))
        o_l, o_a = lit.step(**p), ab.step(**p)
        assert float(o_l["bound"][1]) < 0 < float(o_a["bound"][1])
        np.testing.assert_allclose(np.asarray(o_l["tau"]), np.asarray(o_a["tau"]), rtol=1e-11)


def test_iblf_bound_is_min_of_kc():
    sc = paper_scenario()
    kb = design_bound(sc)
    np.testing.assert_allclose(kb, (0.38, 0.38), atol=1e-15)
    c = build_controller("tviblf", sc)
    t = np.linspace(0, 60, 60001)
    k = np.asarray(c.bound.map(t.size)(t.reshape(1, -1))[0])
    np.testing.assert_allclose(np.min(np.abs(k), axis=1), kb, atol=1e-7)
    iblf = build_controller("iblf", sc)
    o = iblf.step(**_step_point(iblf, np.random.default_rng(0)))
    np.testing.assert_allclose(np.asarray(o["k_c"]).ravel(), kb)
    assert np.all(np.asarray(o["dk_c"]) == 0)


def test_eq4_cartesian_matches_plant_module_and_property2():
    sc = paper_scenario()
    tm = task_model(sc)
    pm = export_plant_model()
    cart = pm.functions["cartesian"]
    mine = ca.Function("m", [tm.q, tm.dq], [tm.Mx, tm.Cx, tm.Gx, tm.Fx])
    dMx = ca.jtimes(tm.Mx, tm.q, tm.dq)
    skew = ca.Function("s", [tm.q, tm.dq], [dMx - 2 * tm.Cx])
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, dq = np.array([0.3, 2.2]) + rng.normal(size=2) * 0.3, rng.normal(size=2)
        for a, b in zip(mine(q, dq), cart(q, dq)):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=1e-12)
        S = np.asarray(skew(q, dq))
        np.testing.assert_allclose(S, -S.T, atol=1e-9 * np.abs(S).max())


def test_weights_input_sizes():
    sc = paper_scenario()
    for name in CONTROLLERS:
        c = build_controller(name, sc)
        assert c.n_W == (16 if name.endswith("-nn") else 0) == c.step.size1_in("W") == c.step.size1_out("dW")
        assert c.nn_law == ({"fxt-nn": "fixed_time"}.get(name, "sigma") if c.nn else None)


def test_blf_order8_core_matches_default_core():
    """The controllers' cheaper core (order 8, tau 0.01) equals blf's default (16, 0.05) to ~1e-12."""
    rng = np.random.default_rng(0)
    N = 4000
    k = rng.uniform(0.2, 1, N)
    xr = rng.uniform(-0.9, 0.9, N) * k
    z = rng.uniform(-0.95, 0.95, N) * k - xr
    z[:400] = rng.normal(0, 1e-3, 400) * k[:400]
    zs, xs, ks = ca.SX.sym("z"), ca.SX.sym("x"), ca.SX.sym("k")

    def fn(order, tau):
        o = blf.tviblf_sx(zs, xs, ks, blf.derive_paper(order=order, limits=False), tau=tau)
        v = ca.vertcat(o["V"], o["rho"], o["omega"])
        return ca.Function("f", [zs, xs, ks], [v, ca.jacobian(v, ca.vertcat(zs, xs, ks))]).map(N)

    opts = ControllerSettings()
    a = [np.asarray(v) for v in fn(opts.blf_order, opts.blf_tau)(z, xr, k)]
    b = [np.asarray(v) for v in fn(16, 0.05)(z, xr, k)]
    for x, y in zip(a, b):
        assert np.max(np.abs(x - y) / (1 + np.abs(y))) < 1e-11


def test_bad_input_is_refused_with_the_parameter_named():
    sc = paper_scenario()
    with pytest.raises(ConfigError, match="controller must be one of"):
        build_controller("fxt-tv", sc)
    with pytest.raises(ConfigError, match=r"\[readings\] alpha_exponent"):
        build_controller("fxt", _scenario(alpha_exponent="p+1"))
    with pytest.raises(ConfigError, match=r"\[controller\] eps"):
        build_controller("fxt", sc, ControllerSettings(eps=-1.0))
    with pytest.raises(ConfigError, match=r"\[controller\] reg_scope"):
        build_controller("fxt", sc, ControllerSettings(reg_scope="u"))
    with pytest.raises(ConfigError, match=r"\[controller\] iblf_bound has 3 entries"):
        build_controller("iblf", sc, ControllerSettings(iblf_bound=(0.3, 0.3, 0.3)))
    with pytest.raises(ConfigError, match=r"k1 - I/2"):
        from_dict({"gains": {"k1": [0.4, 22.0]}})
    with pytest.raises(ConfigError, match="p_c must be > 1"):
        from_dict({"gains": {"p_c": 1.0}})
    with pytest.raises(ConfigError, match="q_c must be in"):
        from_dict({"gains": {"q_c": 1.2}})
    with pytest.raises(ConfigError, match=r"\[admittance\] km has 3 entries"):
        from_dict({"admittance": {"km": [20.0, 20.0, 20.0]}})
    with pytest.raises(ConfigError, match=r"\|offset\[1\]\|"):
        from_dict({"constraints": {"amp": [0.1, 0.6]}})
    assert validate("fxt", sc) == [] and validate("nope", sc) != []


@pytest.mark.parametrize("name", CONTROLLERS)
def test_asymmetric_law_at_symmetric_bounds_is_the_paper_law(name):
    """(kc) written as asymmetric bounds k_l = -|k_c(t)|, k_u = |k_c(t)| runs the asymmetric core and design;
    every output of the law equals the symmetric (paper) law to 1e-12 relative."""
    import dataclasses
    import math

    from fxtsym.config import Constraints

    sc = paper_scenario()
    c = sc.constraints
    ks = [f"({abs(o)} + {math.copysign(1, o) * a}*cos({w}*t + {p!r}))"
          for o, a, w, p in zip(c.offset, c.amp, c.freq, c.phase)]
    asym = dataclasses.replace(sc, constraints=Constraints(lower=tuple(f"-{k}" for k in ks), upper=tuple(ks)))
    a, b = build_controller(name, sc), build_controller(name, asym)
    assert b.design.name_in()[5:] == ["k_l", "dk_l", "ddk_l", "k_u", "dk_u", "ddk_u"]  # the asymmetric design ran
    rng = np.random.default_rng(3)
    for _ in range(25):
        p = _step_point(a, rng, t=rng.uniform(0, 60))
        oa, ob = a.step(**p), b.step(**p)
        for k in ("tau", "u", "alpha", "dalpha", "dW", "V1", "lower", "upper"):
            va, vb = np.asarray(oa[k]).ravel(), np.asarray(ob[k]).ravel()
            assert va.shape == vb.shape, k
            if va.size:
                np.testing.assert_allclose(vb, va, rtol=1e-12, atol=1e-12 * (1 + np.abs(va).max()), err_msg=k)
