"""The export rewrites of issue 20 (``fxtsym.codegen._rewrite``) against the unmodified law Functions.

Each rewrite is exact algebra: one reciprocal per distinct denominator, the RBF layer from two ``exp``
(centres on a lattice), the fast and near paths (without the Taylor branches, with only them), the constant-box
guard of the IBLF, the export's barrier core (``fxtsym.codegen._core``: SymPy's near forms over one series, a
truncation with a stated bound).
Compared with the unmodified Functions on 10^4 states inside the safety set, to 1e-12; a planted error must
show. No compiler needed (the C of these Functions is checked against them in test_codegen.py).
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from fxtsym import codegen, config
from fxtsym.codegen import _core, _functions, _rewrite
from fxtsym.laws.controllers import build_controller, effective_theta

from test_codegen import valid_states

N = 10_000
RTOL = 1e-12


@pytest.fixture(scope="module")
def pair():
    """fxt-nn's exported Functions, rewritten and unmodified (every switch off: the simulator's design)."""
    sc = config.paper_scenario()
    new = codegen.controller_code("fxt-nn", sc)
    old_sw = _rewrite.RECIPROCALS, _rewrite.RBF_FACTORISED, _core.EXPORT_CORE
    _rewrite.RECIPROCALS = _rewrite.RBF_FACTORISED = _core.EXPORT_CORE = False
    try:
        old = codegen.controller_code("fxt-nn", sc)
    finally:
        _rewrite.RECIPROCALS, _rewrite.RBF_FACTORISED, _core.EXPORT_CORE = old_sw
    return new, old


def law_inputs(code, S: dict) -> list:
    """The law Functions' inputs for step states ``S`` (``valid_states``): runtime schedules of the scenario."""
    t = S["t"]
    M = t.shape[1]
    xd, dxd, _ = (np.asarray(v) for v in code.desired.map(M)(t))
    e = S["xa"] - np.vstack([xd, dxd])
    sched = [np.asarray(v) for v in code.sched.map(M)(t)] if code.sched is not None else []
    origin = np.tile(np.asarray(code.origin)[:, None], (1, M))
    return [t, S["q"], S["dq"], S["fe"], e, S["W"], origin, *sched]


def _rel(a, b) -> float:
    """Worst error relative to each row's largest entry (a torque row, a weight-rate row)."""
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(np.max(np.abs(b), axis=0, keepdims=True), np.finfo(float).tiny)
    return float(np.max(np.abs(a - b) / scale))


def _taylor_states(code, S: dict, seed: int) -> dict:
    """``S`` with ``x_r`` moved to within ``10^-12 .. 10^-4`` of ``x`` (or onto it) on axis 0 for a third of the
    states and on both axes for another third: the core's Taylor branch (|z1| < tau (k - |x_r|)), one axis
    and every axis."""
    S = {k: v.copy() for k, v in S.items()}
    rng = np.random.default_rng(seed)
    M = S["t"].shape[1]
    x = np.asarray(code.step.map(M).call(S)["x"])
    dz = rng.choice([-1, 1], x.shape) * 10.0 ** rng.uniform(-12, -4, x.shape) * (rng.uniform(size=x.shape) > 0.05)
    third = np.arange(M) % 3
    for ax, rows in ((0, third >= 1), (1, third == 2)):
        S["xa"][ax, rows] = x[ax, rows] - dz[ax, rows]
    return S


def test_export_rewrites_leave_tau_and_dw_unchanged_on_and_off_the_taylor_branch(pair):
    """tau and dW of fxt-nn's step_update (s3_14), (s3_22) with one reciprocal per denominator, the RBF layer
    (s3_20) from two exp and the export's barrier core (SymPy's near forms, alpha's rate from its partials)
    against the unmodified Function (the simulator's design, AD through its Taylor coefficients): within 1e-12
    of each state's largest entry on 10^4 states, two thirds of them on the Taylor branch (one axis or both);
    the rewritten one has fewer divides and exps."""
    new, old = pair
    S = _taylor_states(new, valid_states(new, N, seed=21), seed=29)
    args = law_inputs(new, S)
    br = np.asarray(new.branch.map(N)(*args)).ravel()
    assert min(np.mean(br == c) for c in (0, 1, 2)) > 0.25  # far, every axis near, one axis near
    a, b = new.both.map(N)(*args), old.both.map(N)(*args)
    for k in ("tau", "dW"):
        i = list(new.both.name_out()).index(k)
        assert np.all(np.isfinite(np.asarray(a[i])))
        assert _rel(a[i], b[i]) <= RTOL, (k, _rel(a[i], b[i]))
    assert new.both.n_instructions() < 0.8 * old.both.n_instructions()
    ops = [{op: sum(f.instruction_id(j) == op for j in range(f.n_instructions())) for op in (ca.OP_DIV, ca.OP_EXP)}
           for f in (new.both, old.both)]
    assert ops[0][ca.OP_DIV] < ops[1][ca.OP_DIV] / 4 and ops[0][ca.OP_EXP] == ops[1][ca.OP_EXP] - 6


def test_rbf_lattice_matches_each_node_to_1e_12_relative():
    """S_j = exp(-|Z - c_j|^2/B^2) for the paper's centres (odd integers, a lattice of step 2) from two exp:
    each node to 1e-12 of itself for |Z_i| up to 60, and a planted error (K_j off by 1e-9) is seen."""
    from fxtsym.laws.rbfnn import rbf_features

    sc = config.paper_scenario()
    Z = ca.SX.sym("Z", 8)
    f = ca.Function("S", [Z], [rbf_features(Z, sc.nn.centers, sc.nn.width)])
    g = _rewrite.rewrite(f, reciprocals=False, rbf=True)
    assert sum(g.instruction_id(j) == ca.OP_EXP for j in range(g.n_instructions())) == 2
    z = np.random.default_rng(22).uniform(-60, 60, (8, N)) * np.random.default_rng(23).uniform(0, 1, (1, N))
    ref, got = np.asarray(f.map(N)(z)), np.asarray(g.map(N)(z))
    keep = ref > 1e-250  # below, the factorised form keeps fewer digits (module docstring)
    assert keep.mean() > 0.9
    assert np.max(np.abs(got - ref)[keep] / ref[keep]) <= RTOL
    assert np.max(np.abs(got - ref)[~keep], initial=0.0) <= 1e-250
    far = np.asarray(g(np.full(8, 5e4))).ravel()
    assert np.all(far == 0.0)  # clamped: 0, not 0 * inf

    orig = _rewrite._rbf_layers

    def planted(prog, args):
        out = dict(orig(prog, args))
        k = max(out, key=lambda j: abs(out[j][1]))  # a node off the reference centre
        layer, m, K = out[k]
        out[k] = (layer, m, K * (1 + 1e-9))
        return out

    _rewrite._rbf_layers = planted
    try:
        bad = _rewrite.rewrite(f, reciprocals=False, rbf=True)
    finally:
        _rewrite._rbf_layers = orig
    err = np.asarray(bad.map(N)(z))
    assert np.max(np.abs(err - ref)[keep] / ref[keep]) > 1e3 * RTOL


def _near_states(code, S: dict) -> dict:
    """The same states with x_r := x on axis 1 (z1 = 0 there: the core's Taylor branch)."""
    S = {k: v.copy() for k, v in S.items()}
    out = code.step.map(S["t"].shape[1]).call(S)
    S["xa"][0] = np.asarray(out["x"])[0]
    return S


def test_fast_path_equals_the_full_law_wherever_no_branch_is_taken(pair):
    """<prefix>_branch is nonzero exactly where the full law takes a Taylor branch (|z1| < tau (k - |x_r|)
    on some axis, here forced by z1 = 0 on axis 0: code 2, the axes disagree); elsewhere <prefix>_tau_fast /
    _both_fast equal <prefix>_tau / _both to 1e-12 (every output), and need under 70 % of their operations."""
    new, _ = pair
    S = valid_states(new, 2000, seed=24)
    for states, want in ((S, None), (_near_states(new, S), 2.0)):
        args = law_inputs(new, states)
        br = np.asarray(new.branch.map(2000)(*args)).ravel()
        if want is not None:
            assert np.mean(br == want) > 0.9 and np.all(br > 0)
            continue
        assert 0 < np.mean(br == 0)
        far = br == 0
        for fast, full in ((new.tau_fast, new.tau), (new.both_fast, new.both)):
            a, b = fast.map(2000)(*args), full.map(2000)(*args)
            for u, v in zip(a, b):
                u, v = np.asarray(u)[:, far], np.asarray(v)[:, far]
                assert np.allclose(u, v, rtol=RTOL, atol=0), fast.name()
            assert fast.n_instructions() < 0.7 * full.n_instructions()


def test_near_path_equals_the_full_law_where_every_axis_takes_the_taylor_branch(pair):
    """With z1 = 0 on every axis <prefix>_branch is 1 and <prefix>_tau_near / _both_near equal <prefix>_tau /
    _both to 1e-12 (every output) with fewer operations; on states far from z1 = 0 (code 0) they differ."""
    new, _ = pair
    S = valid_states(new, 2000, seed=30)
    x = np.asarray(new.step.map(2000).call(S)["x"])
    near = {k: v.copy() for k, v in S.items()}
    near["xa"][:new.m] = x
    for states, code in ((near, 1.0), (S, 0.0)):
        args = law_inputs(new, states)
        br = np.asarray(new.branch.map(2000)(*args)).ravel()
        sel = br == code
        assert np.mean(sel) > 0.5
        for fast, full in ((new.tau_near, new.tau), (new.both_near, new.both)):
            a, b = fast.map(2000)(*args), full.map(2000)(*args)
            err = max(_rel(np.asarray(u)[:, sel], np.asarray(v)[:, sel]) for u, v in zip(a, b) if np.asarray(v).size)
            assert (err <= RTOL) if code == 1.0 else (err > 1e3 * RTOL), (fast.name(), err)
            assert fast.n_instructions() < 0.85 * full.n_instructions()


def test_near_series_truncation_is_below_its_stated_bound():
    """m(w) = (log1p(w) - w)/w^2 and m'(w) summed to series_terms(0.01) = 10 terms, against mpmath (40 digits) at
    |w| <= 0.01: every relative error within the stated bound plus rounding (4 eps), the bound <= 2^-53; two terms
    fewer, the error is seen above 2^-53 (the bound is not vacuous)."""
    import mpmath

    tau = 0.01
    n = _core.series_terms(tau)
    assert n == 10 and max(_core.series_bounds(n, tau)) <= 2.0 ** -53
    ws = np.concatenate([np.linspace(-tau, tau, 41), [-tau, tau, 1e-9]])
    with mpmath.workdps(40):
        ref = [(mpmath.log1p(mpmath.mpf(w)) - w) / mpmath.mpf(w) ** 2 if w else mpmath.mpf(-0.5) for w in ws]
        dref = [mpmath.diff(lambda v: (mpmath.log1p(v) - v) / v ** 2, mpmath.mpf(w)) if w else mpmath.mpf(1) / 3
                for w in ws]

    def series(k, w, deriv=False):
        c = [(-1.0) ** (j + 1) / (j + 2) for j in range(k)]
        c = [j * c[j] for j in range(1, k)] if deriv else c
        return sum(cj * w ** j for j, cj in enumerate(c))

    for k, ok in ((n, True), (n - 2, False)):
        em = max(abs(series(k, w) - float(r)) / abs(float(r)) for w, r in zip(ws, ref))
        ed = max(abs(series(k, w, True) - float(r)) / abs(float(r)) for w, r in zip(ws, dref))
        bm, bd = _core.series_bounds(k, tau)
        assert em <= bm + 4 * 2.0 ** -52 and ed <= bd + 4 * 2.0 ** -52
        assert (max(em, ed) <= 2 * 2.0 ** -52) if ok else (max(em, ed) > 2.0 ** -53)


def test_export_core_rates_by_sympy_equal_forward_ad_and_a_planted_series_error_shows():
    """The near branch's drho, domega: SymPy's derivatives of the near forms equal forward AD through them to
    1e-12 of the sample's largest (two independent derivatives) on 4000 points of the Taylor branch, z1 = 0
    included; a series cut to 3 terms (planted) moves alpha, dalpha of the design by more than 1e-9 there."""
    rng = np.random.default_rng(31)
    M = 4000
    k = rng.uniform(0.2, 1.5, M)
    xr = rng.uniform(-0.9, 0.9, M) * k
    z = rng.uniform(-1, 1, M) * 10.0 ** rng.uniform(-12, np.log10(0.0099), M) * (k - np.abs(xr))
    z[:20] = 0.0
    rates = [rng.normal(0, 0.3, M) for _ in range(3)]
    a = _core.core_function(0.01, "ad").map(M)(z, xr, k, *rates)
    b = _core.core_function(0.01, "sympy").map(M)(z, xr, k, *rates)
    for i, nm in enumerate(_core.CORE_OUTPUTS):
        u, v = np.asarray(a[i]).ravel(), np.asarray(b[i]).ravel()
        assert np.all(np.isfinite(u)) and np.max(np.abs(u - v)) <= RTOL * np.max(np.abs(u)), nm

    sc = config.paper_scenario()
    from fxtsym.laws.controllers import build_controller

    ctl = build_controller("fxt", sc)
    ref = ctl.design
    pts = dict(eta1=np.vstack([xr + z, xr[::-1] + z[::-1]]), x_r=np.vstack([xr, xr[::-1]]),
               k_c=np.vstack([k, k[::-1]]), **{nm: rng.normal(0, 0.3, (2, M)) for nm in
                                                ("eta2", "dx_r", "ddx_r", "dk_c", "ddk_c")})
    want = ref.map(M)(**pts)
    good = _core.export_design(ctl).map(M)(**pts)
    orig = _core.series_terms
    _core.series_terms = lambda tau, rel=2.0 ** -53: 3
    _core.core_function.cache_clear()
    _core._design.cache_clear()
    try:
        bad = _core.export_design(ctl).map(M)(**pts)
    finally:
        _core.series_terms = orig
        _core.core_function.cache_clear()
        _core._design.cache_clear()
    for nm in ("alpha", "dalpha"):
        w = np.asarray(want[nm])
        assert _rel(good[nm], w) <= RTOL, nm
        assert _rel(bad[nm], w) > 1e-9, nm


def test_fast_path_on_a_planted_wrong_condition_differs():
    """The comparison of the fast path with the full law can fail: assuming the Taylor branch taken where it
    is not (assume = 1) gives another alpha than the closed form, seen on states far from z1 = 0."""
    sc = config.paper_scenario()
    code = codegen.controller_code("fxt", sc)
    S = valid_states(code, 500, seed=25)
    args = law_inputs(code, S)
    wrong, _, _ = _rewrite.rewrite(code.tau, branch=True, assume=1.0)
    br = np.asarray(code.branch.map(500)(*args)).ravel() == 0
    a, b = np.asarray(wrong.map(500)(*args)[0])[:, br], np.asarray(code.tau.map(500)(*args)[0])[:, br]
    assert _rel(a, b) > 1e3 * RTOL


def test_constant_iblf_guard_equals_the_intersection_and_evaluates_no_bound():
    """IBLF with iblf_bound = "min" (constant box |x| < |o| - |a|) and --bounds scenario: the guard outputs
    lower/upper equal max/min of the scenario's k_c(t) with that box exactly on 10^4 times in [0, 600] s,
    without the two cos of k_c(t) (only the kinematics' sin/cos remain)."""
    sc = config.paper_scenario()
    opts = codegen.ExportOptions(bounds="scenario")
    new = codegen.controller_code("iblf", sc, options=opts)
    _functions.CONSTANT_IBLF_GUARD = False
    try:
        old = codegen.controller_code("iblf", sc, options=opts)
    finally:
        _functions.CONSTANT_IBLF_GUARD = True
    S = valid_states(new, 200, seed=26)
    t = np.random.default_rng(27).uniform(0, 600, (1, N))
    idx = np.arange(N) % 200
    args = law_inputs(new, {k: (t if k == "t" else v[:, idx]) for k, v in S.items()})
    names = list(new.tau.name_out())
    a, b = new.tau.map(N)(*args), old.tau.map(N)(*args)
    for k in ("lower", "upper"):
        i = names.index(k)
        assert np.array_equal(np.asarray(a[i]), np.asarray(b[i])), k
    cos = [sum(f.instruction_id(j) == ca.OP_COS for j in range(f.n_instructions())) for f in (new.tau, old.tau)]
    assert cos == [2, 4]


def test_libm_calls_lists_every_call_with_its_dependencies(pair):
    """The floor's list of libm calls (bench/bench_c.py) has as many calls as the SX graph's transcendental
    operations (counted independently by sx_op_counts), each argument evaluated as the law evaluates it, and
    dependencies only on earlier calls."""
    new, _ = pair
    for f in (new.tau, new.both):
        calls, fa = _rewrite.libm_calls(f)
        assert len(calls) == codegen.sx_op_counts(f)["transcendental"]
        assert all(d < i for i, c in enumerate(calls) for d in c["deps"])
        assert any(c["deps"] for c in calls)
    # the argument of the first exp of the weight law (s3_22): log|W_1|, as evaluated from the inputs
    args = law_inputs(new, valid_states(new, 3, seed=28))
    calls, fa = _rewrite.libm_calls(new.both)
    vals = np.asarray(fa.map(3)(*args))
    logs = [c for c in calls if c["name"] == "log" and not c["deps"]]
    W = args[5]
    got = {round(float(v), 12) for v in vals[[c["arg"][0] for c in logs], 0]}
    assert {round(float(v), 12) for v in np.abs(W[:, 0])} <= got


# ----------------------------------------------------------------------------- near the pole of the bound
def _alpha_mp(eta1, xr, dxr, k, dk, G, mp):
    """(s3_9) at high precision, from V of (s3_2) integrated by hand (independent of fxtsym.blf and of the export):
    V = -(k^2/2) ln(D/Dr) - (x_r k/2) L, rho = g - V_xr/z1, omega = V_k/z1 + z1 k/D (consistent exponents,
    eps-regularised sig^(2q-1), as the paper scenario's readings)."""
    z1 = eta1 - xr
    D, Dr = k * k - eta1 * eta1, k * k - xr * xr  # exact here: the working precision is 3x the doubles'
    L = mp.log((k + eta1) * (k - xr) / ((k - eta1) * (k + xr)))
    rho = k / (2 * z1) * L
    Vk = -k * mp.log(D / Dr) - k ** 3 * (1 / D - 1 / Dr) - xr / 2 * L + xr * k * (eta1 / D - xr / Dr)
    omega = Vk / z1 + z1 * k / D
    k2, p, q, eps = k * k, G["p"], G["q"], G["eps"]
    a = D * dxr * rho / k2 - D * dk * omega / k2 + z1 * dk / k - G["kappa"] * z1
    a -= G["th1"] * z1 ** (2 * p - 1) * k2 ** (p - 1) / D ** (p - 1)
    return a - G["th2"] * z1 * (z1 * z1 + eps * eps) ** (q - 1) * k2 ** (q - 1) / D ** (q - 1)


def test_the_exports_alpha_and_dalpha_hold_near_the_pole_of_the_bound_against_mpmath():
    """x_r within b = 1e-12 .. 1e-3 of k_c (the near branch, |z1| < tau b): the export's alpha and dalpha agree
    with a 60-digit computation to 1e-13 / 1e-11 relative. The simulator's design, which forms D = k^2 - eta1^2
    as a difference of squares (k/b ulps lost), is the planted error: it is off by more than 1e-9 in dalpha
    at b/k <= 1e-8 (measured: up to 3e-3 at 1e-12), so the check can fail."""
    import mpmath as mp

    sc = config.paper_scenario()
    ctl = build_controller("fxt", sc)
    exp_d = _core.export_design(ctl)
    g, (th1, th2) = sc.gains, effective_theta(sc)
    rng = np.random.default_rng(3)
    bks = np.array([1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-3])
    n = bks.size
    k = rng.uniform(0.38, 0.58, (2, n))
    xr = rng.choice([-1.0, 1.0], (2, n)) * k * (1 - bks)
    eta1 = xr + rng.choice([-1.0, 1.0], (2, n)) * rng.uniform(0.1, 0.9, (2, n)) * float(ctl.options.blf_tau) * bks * k
    pts = dict(eta1=eta1, x_r=xr, k_c=k, **{nm: rng.normal(0, 0.3, (2, n))
                                            for nm in ("eta2", "dx_r", "ddx_r", "dk_c", "ddk_c")})
    got = {w: {o: np.asarray(v) for o, v in f.map(n)(**pts).items()} for w, f in (("export", exp_d), ("sim", ctl.design))}
    worst = {w: {"alpha": 0.0, "dalpha": 0.0, "dalpha_far": 0.0} for w in got}
    with mp.workdps(60):
        for i in range(2):
            G = {"kappa": mp.mpf(g.kappa1[i]), "p": mp.mpf(g.p_c), "q": mp.mpf(g.q_c),
                 "eps": mp.mpf(float(ctl.options.eps)), "th1": mp.mpf(th1[i]), "th2": mp.mpf(th2[i])}
            for j in range(n):
                s = {nm: mp.mpf(float(v[i, j])) for nm, v in pts.items()}
                with mp.workdps(180):  # dalpha: the exact time derivative by a complex step (h = 1e-30)
                    h = mp.mpf(10) ** -30
                    c = lambda x, r: mp.mpc(x, h * r)  # noqa: E731
                    a = _alpha_mp(s["eta1"], s["x_r"], s["dx_r"], s["k_c"], s["dk_c"], G, mp)
                    da = _alpha_mp(c(s["eta1"], s["eta2"]), c(s["x_r"], s["dx_r"]), c(s["dx_r"], s["ddx_r"]),
                                   c(s["k_c"], s["dk_c"]), c(s["dk_c"], s["ddk_c"]), G, mp).imag / h
                for w, o in got.items():
                    ea = float(abs(mp.mpf(float(o["alpha"][i, j])) - a) / abs(a))
                    ed = float(abs(mp.mpf(float(o["dalpha"][i, j])) - da) / abs(da))
                    worst[w]["alpha"] = max(worst[w]["alpha"], ea)
                    worst[w]["dalpha"] = max(worst[w]["dalpha"], ed)
                    if bks[j] <= 1e-8:
                        worst[w]["dalpha_far"] = max(worst[w]["dalpha_far"], ed)
    assert worst["export"]["alpha"] <= 1e-13 and worst["export"]["dalpha"] <= 1e-11, worst
    assert worst["sim"]["dalpha_far"] > 1e-9, worst  # the difference of squares is caught
