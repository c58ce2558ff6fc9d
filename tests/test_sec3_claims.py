"""Section III claims catalogue (fxtsym_fxttviblf.claims, Section III topics): expected statuses against independent facts,
planted errors that must be caught, and stability over seeds.

Independent facts are computed here without the catalogue's own reference path: Gauss-Legendre
quadrature and central finite differences of the BLF, finite differences in time along the arm's
dynamics (RK4 on eq1), direct NumPy evaluation of lemmas, SciPy ODE integration.
"""
from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp

from fxtsym import blf, verify
from fxtsym.models import plant
from fxtsym.laws.printed import printed_omega
from fxtsym_fxttviblf.claims import (_helpers, _symbols, backstepping_v1, backstepping_v2, nn_adaptation,
                                     nn_theorem, nn_v3_bound, tmax, tviblf)
from conftest import PAPER, section_claims

SMALL = 4000


def _claims() -> dict:
    """The Section III claims by id (read afresh on each call: no import-time copy of the registry)."""
    return section_claims("III")


#: printed is the BLF integrand itself (a definition): any mutation is another valid BLF integrand
DEFINITIONS = {"s3_2.posdef", "s3_2.closed_form", "s3_4.leibniz", "s3_6.leibniz"}
#: Lemma 3's bound is never attained, so a weakened (s3_25) stays valid: mutations cannot be caught
NOT_SHARP = {"s3_25"}

EXPECTED = {
    "pass": ["s3_2.posdef", "s3_2.closed_form", "s3_3", "s3_4", "s3_4.leibniz", "s3_5", "s3_6.leibniz", "s3_8",
             "s3_112", "s3_11", "s3_1111.lambda1", "s3_1111.lambda2", "s3_111.rho", "s3_14", "s3_13.skew", "s3_13",
             "s3_15.line1", "s3_15", "s3_18.line1", "s3_18.line2", "s3_19.v1", "s3_19.v2", "s3_20", "s3_24",
             "s3_28", "s3_29", "s3_31.lambda5", "s3_31.lambda6", "s3_35", "s3_36", "s3_38.alpha", "s3_38.beta",
             "sec3.Tmax"],
    "fail": ["s3_7", "s3_9", "s3_10", "s3_111.omega", "s3_32", "s3_33", "s3_37.line1", "s3_37.line2"],
    "conditional": ["s3_16", "s3_17.lambda3", "s3_17.lambda4", "s3_21", "s3_25", "s3_26", "s3_27", "s3_30"],
}
STATUS_OF = {cid: st for st, ids in EXPECTED.items() for cid in ids}
_CACHE: dict = {}


def result(cid: str, n: int = SMALL, seed: int = 0):
    key = (cid, n, seed)
    if key not in _CACHE:
        _CACHE[key] = _claims()[cid].run(verify.Context(n, seed))
    return _CACHE[key]


# ----------------------------------------------------------------------------- catalogue shape

def test_sec3_catalogue_covers_the_expected_ids():
    assert set(_claims()) == set(STATUS_OF)


@pytest.mark.skipif(not PAPER.exists(), reason="paper source not available")
def test_sec3_ids_are_paper_labels_and_latex_is_verbatim():
    tex = PAPER.read_text()
    labels = set(re.findall(r"\\label\{([^}]*)\}", tex))
    flat = " ".join(tex.split())
    for c in _claims().values():
        assert c.id == "sec3.Tmax" or c.id.split(".")[0] in labels, c.id
        assert " ".join(c.latex.split()) in flat, c.id


@pytest.mark.parametrize("cid", sorted(STATUS_OF))
def test_sec3_claim_status(cid):
    r = result(cid)
    assert r.status == STATUS_OF[cid], (r.status, r.note, r.counterexample)
    if r.status == "fail":
        assert r.counterexample or r.note
    if r.status == "conditional":
        assert r.condition and r.counterexample


# ----------------------------------------------------------------------------- planted errors

def _mutation_cases():
    out = []
    for cid, st in sorted(STATUS_OF.items()):
        if st == "fail" or cid in DEFINITIONS | NOT_SHARP:
            continue
        for name, expr in verify.mutations(_claims()[cid].printed).items():
            out.append(pytest.param(cid, name, expr, id=f"{cid}-{name}"))
    return out


@pytest.mark.parametrize("cid, name, mutated", _mutation_cases())
def test_sec3_planted_error_is_caught(cid, name, mutated):
    r = _claims()[cid].run(verify.Context(SMALL, 0), mutated)
    assert r.status == "fail", (cid, name, r.status, r.note)


def test_s3_2_posdef_catches_a_sign_flipped_integrand():
    r = _claims()["s3_2.posdef"].run(verify.Context(SMALL, 0), -blf.paper_integrand())
    assert r.status == "fail"


def test_mutations_of_failing_claims_do_not_crash():
    # e.g. s3_7's exponent mutation puts a negative number under a log: mpmath goes complex there
    for cid in ("s3_7", "s3_33"):
        for expr in verify.mutations(_claims()[cid].printed).values():
            assert _claims()[cid].run(verify.Context(200, 1), expr).status == "fail"


@pytest.mark.slow
@pytest.mark.parametrize("cid", sorted(c for c, s in STATUS_OF.items() if s == "pass"))
def test_sec3_correct_formulas_pass_over_seeds(cid):
    for seed in range(1, 6):
        r = result(cid, 2000, seed)
        assert r.status == "pass", (seed, r.note, r.counterexample)


# ----------------------------------------------------------------------------- BLF: (s3_5)-(s3_112)

def _quad_blf(n=300, seed=3):
    s = tviblf._quad_samples(verify.Context(n * 3, seed), n)
    f = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), blf.paper_integrand(), "numpy")
    return s, f


def test_s3_5_rho_passes_over_several_seeds():
    for seed in range(3):
        assert _claims()["s3_5"].run(verify.Context(3000, seed)).status == "pass"


def test_s3_7_omega_fails_and_corrected_matches_quadrature():
    assert result("s3_7").status == "fail"
    s, _ = _quad_blf()
    dfk = sp.lambdify((blf.DELTA, blf.X_R, blf.K_C), sp.diff(blf.paper_integrand(), blf.K_C), "numpy")
    z, xr, k = s["z1"], s["x_r"], s["k_c"]
    dV_dk = _helpers.gauss_legendre_integral(dfk, z, xr, k)                       # Leibniz, by quadrature
    omega_q = dV_dk / z + z * k / (k**2 - (z + xr) ** 2)                      # (s3_6) solved for omega
    corr = verify.evaluate(tviblf.corrected_omega(), _symbols.ARGS, s)
    printed = verify.evaluate(printed_omega(), _symbols.ARGS, s)
    big = np.abs(z) > 1e-2 * k
    assert np.max(np.abs(corr - omega_q)[big] / (1 + np.abs(omega_q[big]))) < 1e-8
    assert np.max(np.abs(printed - omega_q)[big]) > 1e-2


def test_s3_8_matches_finite_difference_of_quadrature_in_time():
    s, f = _quad_blf(200)
    rng = np.random.default_rng(5)
    z2, al, dxr, dk = (rng.uniform(-1, 1, s["z1"].size) for _ in range(4))
    h = 1e-6

    def V(t):  # V1 along z1dot = z2 + alpha - x_rdot, x_r(t), k_c(t)
        return _helpers.gauss_legendre_integral(f, s["z1"] + t * (z2 + al - dxr), s["x_r"] + t * dxr, s["k_c"] + t * dk)

    fd = (V(h) - V(-h)) / (2 * h)
    d = blf.derive_paper()
    vals = dict(s, z2=z2, alpha=al, dx_r=dxr, dk_c=dk)
    vals["rho"] = verify.evaluate(d.rho, _symbols.ARGS, s)
    vals["omega"] = verify.evaluate(d.omega, _symbols.ARGS, s)
    printed = _helpers._ev(backstepping_v1.printed_s3_8(), vals)
    assert result("s3_8").status == "pass"
    np.testing.assert_allclose(printed, fd, rtol=1e-5, atol=1e-7)


def test_s3_9_printed_exponent_fails_and_p_minus_1_passes():
    ctx = verify.Context(SMALL, 0)
    assert backstepping_v1.check_s3_9(backstepping_v1.printed_s3_9(), ctx).status == "fail"
    assert backstepping_v1.check_s3_9(backstepping_v1.corrected_s3_9(), verify.Context(SMALL, 0)).status == "pass"
    # independent: the theta1 term of (s3_9) times z1 k^2/(k^2-eta^2) vs (s3_10)'s, in NumPy
    z, k, eta, p = 0.3, 0.9, 0.5, 3.0
    D = k**2 - eta**2
    got = z * k**2 / D * z ** (2 * p - 1) * k ** (2 * p - 2) / D ** (p + 1)
    want = (z**2 * k**2 / D) ** p
    assert got / want == pytest.approx(D**-2)


def test_s3_10_fails_and_holds_as_inequality_iff_bound_gap_below_one():
    r = result("s3_10")
    assert r.status == "fail" and "iff k_c^2-eta1^2 <= 1: pass" in r.note and "fail on the" in r.note
    for k, eta, holds in ((0.9, 0.5, True), (1.9, 0.2, False)):
        s = {"z1": np.array([0.3]), "x_r": np.array([eta - 0.3]), "k_c": np.array([k]), "z2": np.array([0.0]),
             "alpha": np.array([0.0]), "dx_r": np.array([0.0]), "dk_c": np.array([0.0]), "rho": np.array([1.0]),
             "omega": np.array([1.0]), "p": np.array([3.0]), "q": np.array([0.5]), "theta1": np.array([1.0]),
             "theta2": np.array([1.0]), "kappa1": np.array([1.0])}
        true = _helpers._ev(backstepping_v1._v1dot(backstepping_v1.printed_s3_9()), s)[0]
        assert (true <= _helpers._ev(backstepping_v1.printed_s3_10(), s)[0]) == holds


def test_s3_112_lemma2_bound_holds_by_quadrature():
    s, f = _quad_blf(2000)
    V = _helpers.gauss_legendre_integral(f, s["z1"], s["x_r"], s["k_c"])
    X = s["z1"] ** 2 * s["k_c"] ** 2 / (s["k_c"] ** 2 - s["eta1"] ** 2)
    assert np.all(V <= X)
    assert result("s3_112").status == "pass"


def test_s3_11_lambda1_is_lemma4_sharp_constant():
    from scipy.optimize import minimize

    for n, p in ((2, 3.0), (4, 1.7)):
        res = minimize(lambda x: np.sum(np.abs(x) ** p) / np.sum(np.abs(x)) ** p, np.linspace(1, 3, n))
        assert res.fun == pytest.approx(n ** (1 - p), rel=1e-6)
    lam1 = backstepping_v1.PRINTED_S3_1111["lambda1"]
    check = backstepping_v1.check_s3_1111("lambda1")
    assert check(lam1 * 1.001, verify.Context(SMALL, 0)).status == "fail"        # above the constant: violated
    weaker = check(lam1 * 0.999, verify.Context(SMALL, 0))
    assert weaker.status == "fail" and "not the bound" in weaker.note          # below: valid but not sharp


# ----------------------------------------------------------------------------- the arm: (s3_13)-(s3_17)

def _arm_step_functions():
    import casadi as ca

    m = plant.export_plant_model(plant.paper_arm())
    u, fe = ca.SX.sym("u", 2), ca.SX.sym("fe", 2)
    ddq = ca.solve(m.M, m.J.T @ (u + fe) - m.C @ m.dq - m.G - m.F)
    cart = m.cartesian()
    acc = ca.Function("acc", [m.q, m.dq, u, fe], [ddq])
    kin = ca.Function("kin", [m.q, m.dq], [m.J @ m.dq, cart["Mx"]])
    return acc, kin


def test_s3_13_v2dot_matches_finite_difference_along_the_arm():
    acc, kin = _arm_step_functions()
    rng = np.random.default_rng(11)
    for _ in range(5):
        q0 = np.array([rng.uniform(-3, 3), rng.uniform(0.3, 2.8)])
        dq0, z20, da, u, fe = (rng.uniform(-1, 1, 2) for _ in range(5))
        alpha0 = np.asarray(kin(q0, dq0)[0]).ravel() - z20

        def V2(t, steps=20):  # RK4 of (eq1) with constant u, f_e; alpha(t) = alpha0 + t alphadot
            q, dq = q0.copy(), dq0.copy()
            hh = t / steps
            for _ in range(steps):
                def rhs(q_, dq_):
                    return dq_, np.asarray(acc(q_, dq_, u, fe)).ravel()
                k1 = rhs(q, dq)
                k2 = rhs(q + hh / 2 * k1[0], dq + hh / 2 * k1[1])
                k3 = rhs(q + hh / 2 * k2[0], dq + hh / 2 * k2[1])
                k4 = rhs(q + hh * k3[0], dq + hh * k3[1])
                q = q + hh / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
                dq = dq + hh / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            eta2, Mx = kin(q, dq)
            z2 = np.asarray(eta2).ravel() - (alpha0 + t * da)
            return 0.5 * z2 @ np.asarray(Mx) @ z2

        h = 1e-5
        fd = (V2(h, 4) - V2(-h, 4)) / (2 * h)
        f = backstepping_v2._plant_functions()
        Q, DQ, Z2, DA = (x.reshape(2, 1) for x in (q0, dq0, z20, da))
        Gx, Fx, MDA, CA, _, _ = backstepping_v2._call(f["terms"], Q, DQ, Z2, DA)
        vals = [{"z2": z20[i], "u": u[i], "f_e": fe[i], "Gx": Gx[i, 0], "Fx": Fx[i, 0], "Mx_dalpha": MDA[i, 0],
                 "Cx_alpha": CA[i, 0]} for i in range(2)]
        printed = sum(float(backstepping_v2.printed_s3_13().subs({sp.Symbol(k, real=True): v for k, v in a.items()}))
                      for a in vals)
        assert printed == pytest.approx(fd, rel=1e-6, abs=1e-7)


def test_s3_13_skew_needs_christoffel_c_printed_c_breaks_property2():
    s = plant.planar_arm_sympy(2)
    pr = plant.paper_two_link_printed()
    sub = {s["m"][0]: 1.5, s["m"][1]: 1.0, s["l"][0]: 0.3, s["l"][1]: 0.3, s["q"][0]: 0.4, s["q"][1]: 1.1,
           s["dq"][0]: 0.7, s["dq"][1]: -1.3}
    Mdot = sum((sp.diff(s["M"], qi) * dqi for qi, dqi in zip(s["q"], s["dq"])), sp.zeros(2, 2))
    x = sp.Matrix([0.6, -0.8])
    good = (x.T * (Mdot - 2 * s["C"]) * x)[0].subs(sub)
    bad = (x.T * (Mdot - 2 * pr["C"]) * x)[0].subs(sub)
    assert abs(float(good)) < 1e-12 and abs(float(bad)) > 1e-3
    assert result("s3_13.skew").status == "pass" and "fails for the printed C" in result("s3_13.skew").note


def test_s3_14_mutated_controller_breaks_s3_15_line1():
    no_F = backstepping_v2.printed_s3_14() - _symbols.FX
    assert backstepping_v2.check_s3_14(no_F, verify.Context(SMALL, 0)).status == "fail"


def test_s3_16_conditional_joint_mass_matrix_counterexample():
    r = result("s3_16")
    assert r.status == "conditional" and "M_x" in r.condition
    # independently at the counterexample's q: some z2 has z2^T Mx z2 > lambda_max(M(q)) |z2|^2
    q = np.array([[r.counterexample["q1"]], [r.counterexample["q2"]]])
    f = backstepping_v2._plant_functions()
    _, _, _, _, mx, mj = backstepping_v2._call(f["terms"], q, np.zeros((2, 1)), np.ones((2, 1)), np.zeros((2, 1)))
    assert np.linalg.eigvalsh(mx.reshape(2, 2)).max() > np.linalg.eigvalsh(mj.reshape(2, 2)).max()
    for cid in ("s3_17.lambda3", "s3_17.lambda4"):
        assert result(cid).status == "conditional"


# ----------------------------------------------------------------------------- NN: (s3_20)-(s3_38)

def test_s3_21_printed_w_shape_makes_wts_undefined():
    n, l = 2, 3
    W = np.zeros((n, n * l))  # diag[W_1^T, W_2^T] in R^{n x nl}, as printed
    with pytest.raises(ValueError):
        W.T @ np.ones(n * l)
    assert result("s3_21").status == "conditional"


def test_s3_24_v3dot_matches_finite_difference():
    rng = np.random.default_rng(2)
    for _ in range(5):
        w, wh, s_, z2, k4, k5, p, q = (*rng.uniform(-2, 2, 2), rng.uniform(0, 1), rng.uniform(-1, 1),
                                       rng.uniform(0.01, 1), rng.uniform(0.01, 1), 3.0, 99 / 101)
        wh_dot = s_ * z2 - k4 * np.sign(wh) * abs(wh) ** (2 * p - 1) - k5 * np.sign(wh) * abs(wh) ** (2 * q - 1)
        h = 1e-6
        fd = (0.5 * (w - wh - h * wh_dot) ** 2 - 0.5 * (w - wh + h * wh_dot) ** 2) / (2 * h)
        vals = {"w": w, "w_hat": wh, "s": s_, "z2": z2, "k4": k4, "k5": k5, "p": p, "q": q}
        got = _helpers._ev(nn_adaptation.printed_s3_24(), {k: np.array([v]) for k, v in vals.items()})[0]
        assert got == pytest.approx(fd, rel=1e-7, abs=1e-9)


def test_s3_25_holds_above_threshold_only_with_n1_n2_of_q():
    qs = nn_adaptation.lemma3_threshold()
    assert 0.52 < qs < 0.53 and _symbols.Q_PAPER > qs
    W, t = 1.0, np.linspace(1e-4, 0.2, 4001)

    def worst(q, arg):
        lhs = (W - t) * t ** (2 * q - 1)
        rhs = _helpers.lemma3_n1(arg) * W ** (2 * q) - _helpers.lemma3_n2(arg) * np.abs(W - t) ** (2 * q)
        return np.max(lhs - rhs)

    assert worst(0.51, 0.51) > 0          # as printed (n1, n2 of q_c), below the threshold: violated
    assert worst(0.51, 2 * 0.51 - 1) < 0  # n1, n2 of 2q_c - 1: holds
    r = result("s3_25")
    assert r.status == "conditional" and r.counterexample["q"] < qs


def test_s3_26_needs_same_sign_and_lemma6_does_not_give_it():
    from scipy.integrate import solve_ivp

    W, Wh, p = 1.0, -1.0, 3
    Wt = W - Wh
    assert Wt * Wh ** (2 * p - 1) > W ** (2 * p) - Wt ** (2 * p)  # -2 > -63: violated
    sol = solve_ivp(lambda t, x: [0.5 * -1.0 - 1e-3 * x[0] ** 5 - 1e-3 * np.cbrt(x[0])], (0, 1), [0.0])
    assert sol.y[0, -1] < 0  # (s3_22) with S z2 < 0 leaves W^ >= 0
    r = result("s3_26")
    assert r.status == "conditional"
    assert not (r.counterexample["w"] > 0 and r.counterexample["w_hat"] >= 0)


def test_s3_32_undefined_z_fails_and_z2_passes():
    assert result("s3_32").status == "fail"
    assert nn_theorem.check_s3_32(nn_theorem.printed_s3_32(_symbols.Z2), verify.Context(SMALL, 0)).status == "pass"


def test_s3_33_sign_of_eps_fails_and_plus_passes():
    r = result("s3_33")
    assert r.status == "fail" and r.counterexample["z2teps"] > 0
    assert nn_theorem.check_s3_33(nn_theorem.printed_s3_33(+1), verify.Context(SMALL, 0)).status == "pass"


def test_s3_37_drops_sigma_and_eps_bar():
    r1, r2 = result("s3_37.line1"), result("s3_37.line2")
    assert r1.status == "fail" and "corrected re-checked: pass" in r1.note
    assert r2.status == "fail" and "corrected re-checked: pass" in r2.note
    # at V = 0 the sum of (s3_11), (s3_36), (s3_30) with k1 = I/2 is sigma + |eps_bar|^2/2 > 0 = printed line 1
    s = {k: np.array([0.0]) for k in ("V1", "V2", "V3", "cross", "z2tWtS", "z2tz2", "z2tk1z2")}
    s.update({f"lambda{i}": np.array([1.0]) for i in range(1, 7)}, p=np.array([3.0]), q=np.array([0.5]),
             sigma=np.array([0.2]), ebar2=np.array([0.4]))
    lhs = _helpers._ev(backstepping_v1.printed_s3_11() + nn_theorem.printed_s3_36() + nn_v3_bound.printed_s3_30(), s)[0]
    assert lhs == pytest.approx(0.4) and _helpers._ev(nn_theorem.printed_s3_37_line1(), s)[0] == 0


def test_sec3_tmax_reach_time_matches_gamma_and_ode_integration():
    from scipy.integrate import solve_ivp

    a, b, p, q = np.array([0.7, 2.0]), np.array([1.5, 0.05]), np.array([3.0, 1.5]), np.array([99 / 101, 0.4])
    t, _ = tmax.reach_time(a, b, p, q, np.zeros(2), np.ones(2))
    np.testing.assert_allclose(t, tmax.tmax_gamma(a, b, p, q), rtol=1e-6)
    # with sigma > 0: integrate the comparison ODE in time from a large V0 to the residual level
    a1, b1, p1, q1, sig, v = 0.5, 0.8, 2.5, 0.6, 0.3, 0.5
    t_q, vres = tmax.reach_time(a1, b1, p1, q1, sig, v)
    V0 = 1e8
    hit = lambda _t, y: y[0] - vres[0]  # noqa: E731
    hit.terminal = True
    sol = solve_ivp(lambda _t, y: [-a1 * y[0] ** p1 - b1 * y[0] ** q1 + sig], (0, 100), [V0], method="LSODA",
                    events=hit, rtol=1e-10, atol=1e-12)
    t_ode = sol.t_events[0][0]
    tail = V0 ** (1 - p1) / (a1 * (p1 - 1))  # time from V = inf to V0 is below this
    assert t_ode * (1 - 1e-6) <= t_q[0] <= (t_ode + tail) * (1 + 1e-6)
    Tmax = 1 / (a1 * v * (p1 - 1)) + 1 / (b1 * v * (1 - q1))
    assert t_q[0] < Tmax
    assert result("sec3.Tmax").status == "pass"
