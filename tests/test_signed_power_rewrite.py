"""The ``exp(c log b)`` form of the non-differentiated signed powers (issue 9) against ``pow``.

``fxtsym.laws.rbfnn.signed_power(..., differentiated=False)`` (the weight law (s3_22)) writes a non-integer power
as ``exp(c log b)``; ``fxtsym.laws.rbfnn._FAST_POWERS = False`` keeps the unmodified ``pow`` form. The two agree
to 1e-12 relative on 10^4 values (0, subnormal, tiny, huge, negative) and on the whole fxt-nn step over 10^4
states; the differentiated form (inside the stabilising function (s3_9) and its AD derivative) is untouched.
"""
import contextlib

import casadi as ca
import numpy as np
import pytest

from fxtsym import config
from fxtsym.laws import stabilising as design
from fxtsym.laws import rbfnn
from fxtsym.laws.controllers import STEP_OUTPUTS, build_controller

N = 10_000
RTOL = 1e-12
R_PAPER = 2 * (99 / 101) - 1  # 2 q_c - 1 of Table I: 97/101


@contextlib.contextmanager
def fast_powers(on):
    old = rbfnn._FAST_POWERS
    rbfnn._FAST_POWERS = on
    design.design_function.cache_clear()
    try:
        yield
    finally:
        rbfnn._FAST_POWERS = old
        design.design_function.cache_clear()


def _power_function(r, eps, fast, differentiated=False):
    z = ca.SX.sym("z")
    with fast_powers(fast):
        return ca.Function("f", [z], [rbfnn.signed_power(z, r, eps, differentiated=differentiated)])


def _ops(f):
    return {f.instruction_id(k) for k in range(f.n_instructions())}


def _values(rng, lo_exp):
    """10^4 values: exact zeros, subnormals, 10^U(lo_exp, 300) of both signs, and O(1) values."""
    v = np.concatenate([[0.0, -0.0, 5e-324, -5e-324, 1e-310, -2e-315],
                        rng.choice([-1.0, 1.0], N // 2) * 10.0 ** rng.uniform(lo_exp, 300, N // 2)])
    return np.concatenate([v, rng.normal(0, 2.0, N - len(v))])


@pytest.mark.parametrize("r, eps, lo_exp", [(R_PAPER, 0.0, -324), (R_PAPER, 1e-4, -324), (0.5, 0.0, -324),
                                            (1.5, 0.0, -200), (1.5, 1e-3, -200), (5.0, 0.0, -60)])
def test_signed_power_exp_log_equals_pow(r, eps, lo_exp):
    """Elementwise within 1e-12 relative (exactly equal where pow gives 0, inf or NaN); z = 0 gives 0."""
    v = _values(np.random.default_rng(0), lo_exp)
    fast, ref = (np.asarray(_power_function(r, eps, on)(v)).ravel() for on in (True, False))
    finite = np.isfinite(ref) & (ref != 0)
    assert np.all(np.abs(fast[finite] - ref[finite]) <= RTOL * np.abs(ref[finite]))
    np.testing.assert_array_equal(fast[~finite], ref[~finite])
    assert np.all(fast[:2] == 0) and not np.any(np.isnan(fast))
    assert np.array_equal(np.sign(fast), np.sign(ref))  # odd: sign(z)|z|^r keeps the sign


def test_signed_power_fast_form_has_no_pow_and_the_switch_restores_it():
    """The rewrite is in effect (no libm pow left), and _FAST_POWERS = False / differentiated=True keep pow:
    without this the equivalence test above would compare pow with itself."""
    pows = {ca.OP_POW, ca.OP_CONSTPOW}
    for eps in (0.0, 1e-4):
        assert not _ops(_power_function(R_PAPER, eps, True)) & pows
        assert _ops(_power_function(R_PAPER, eps, False)) & pows
        assert _ops(_power_function(R_PAPER, eps, True, differentiated=True)) & pows
    assert not _ops(_power_function(5.0, 0.0, True)) & (pows | {ca.OP_EXP, ca.OP_LOG})  # an odd integer: products


def test_signed_power_catches_a_planted_exponent_error():
    """The 1e-12 comparison sees a change of the exponent by 1e-11 (|log z| ~ 1 .. 690 on these values)."""
    v = _values(np.random.default_rng(1), -300)
    v = v[np.abs(v) > 1e-3]
    a = np.asarray(_power_function(R_PAPER + 1e-11, 0.0, True)(v)).ravel()
    b = np.asarray(_power_function(R_PAPER, 0.0, False)(v)).ravel()
    assert np.max(np.abs(a - b) / np.abs(b)) > 10 * RTOL


@pytest.mark.parametrize("eps", [0.0, 1e-4])
def test_differentiated_signed_power_keeps_its_ad_derivative(eps):
    """Default ``differentiated=True``: value and AD slope bitwise as with the switch off, and the slope is
    r |z|^(r-1) (times the regularisation's factor for eps > 0) computed independently in NumPy."""
    z = ca.SX.sym("z")
    v = _values(np.random.default_rng(2), -100)[6:]
    v = v[np.abs(v) < 1e100]
    out = {}
    for on in (True, False):
        with fast_powers(on):
            y = rbfnn.signed_power(z, R_PAPER, eps)
            out[on] = [np.asarray(o).ravel() for o in ca.Function("f", [z], [y, ca.jacobian(y, z)])(v)]
    for a, b in zip(out[True], out[False]):
        np.testing.assert_array_equal(a, b)
    c = (R_PAPER - 1) / 2
    slope = (np.abs(v) ** (R_PAPER - 1) * R_PAPER if eps == 0 else
             (v * v + eps * eps) ** c + 2 * c * v * v * (v * v + eps * eps) ** (c - 1))
    np.testing.assert_allclose(out[True][1], slope, rtol=1e-12, atol=0)


def test_s3_9_design_function_unchanged_by_the_switch():
    """The stabilising function (s3_9) and its AD derivative dalpha (eps = 0: the unregularised sig(z1)^r is
    differentiated) are bitwise the same with and without the rewrite on 10^4 inputs."""
    rng = np.random.default_rng(3)
    m = 2
    k = rng.uniform(0.05, 1.0, (N, m))
    xr = rng.uniform(-0.95, 0.95, (N, m)) * k
    eta = rng.uniform(-0.999, 0.999, (N, m)) * k
    args = [a.T for a in (eta, rng.normal(size=(N, m)), xr, rng.normal(size=(N, m)), rng.normal(size=(N, m)),
                          k, 0.1 * rng.normal(size=(N, m)), 0.1 * rng.normal(size=(N, m)))]
    out = {}
    for on in (True, False):
        with fast_powers(on):
            f = design.design_function(m, (10.0, 20.0), (0.01, 0.02), (5.0, 5.0), 3.0, 99 / 101, "consistent",
                                       "derived", 0.0, True, 8, 0.01)
            out[on] = [np.asarray(o) for o in f.map(N)(*args)]
    for a, b in zip(out[True], out[False]):
        assert np.all(np.isfinite(b))
        np.testing.assert_array_equal(a, b)


def _fk(q, lengths):
    ang = np.cumsum(q, axis=1)
    return np.stack([(lengths * np.cos(ang)).sum(1), (lengths * np.sin(ang)).sum(1)], 1)


def _states(ctl, rng):
    """Inputs inside the safety set (x, x_r within 0.98 of the bound); W random with exact zeros and tiny
    entries (the z = 0 and log-of-tiny cases of the weight law)."""
    sc = ctl.scenario
    q0 = np.array(sc.sim.q0)
    origin = _fk(q0[None], np.array(sc.lengths))[0]
    t = rng.uniform(0, sc.sim.t_final, 4 * N)
    q = q0 + rng.uniform(-0.3, 0.3, (4 * N, ctl.n))
    x = _fk(q, np.array(sc.lengths)) - origin
    lo, hi = (np.asarray(v).T for v in ctl.bound.map(4 * N)(t))
    k = np.minimum(-lo, hi)
    ok = np.all(np.abs(x) < 0.98 * k, axis=1)
    t, q, k = t[ok][:N], q[ok][:N], k[ok][:N]
    assert len(t) == N
    xr = rng.uniform(-0.98, 0.98, (N, ctl.m)) * k
    xa = np.concatenate([xr, rng.normal(0, 0.05, xr.shape)], 1)
    W = rng.normal(0, 0.5, (N, ctl.n_W))
    W[rng.random(W.shape) < 0.05] = 0.0
    tiny = rng.random(W.shape) < 0.05
    W[tiny] = rng.choice([-1.0, 1.0], tiny.sum()) * 10.0 ** rng.uniform(-300, -5, tiny.sum())
    dq, fe = rng.normal(0, 0.5, q.shape), rng.normal(0, 2.0, (N, ctl.m))
    return [a.T for a in (t[:, None], q, dq, fe, xa, W)]


def test_fxt_nn_step_and_weight_law_unchanged():
    """Every output of the fxt-nn step (tau, dW of (s3_22), ...) with the rewrite against the pow form on
    10^4 states: within 1e-12 of each output's max |.|, and each dW entry within 1e-12 of the size of its
    k5 sig(W)^(2q_c-1) term (the only term rewritten)."""
    sc = config.paper_scenario()
    ctls = {}
    for on in (True, False):
        with fast_powers(on):
            ctls[on] = build_controller("fxt-nn", sc)
    args = _states(ctls[True], np.random.default_rng(4))
    fast, ref = ([np.asarray(o) for o in ctls[on].step.map(N)(*args)] for on in (True, False))
    for name, a, b in zip(STEP_OUTPUTS, fast, ref):
        assert np.all(np.isfinite(a)) and np.all(np.isfinite(b)), name
        assert np.max(np.abs(a - b)) <= RTOL * max(np.max(np.abs(b)), 1e-300), name
    W = args[5]
    dW = STEP_OUTPUTS.index("dW")
    scale = sc.gains.k5 * np.abs(W) ** R_PAPER
    err = np.abs(fast[dW] - ref[dW])
    assert np.all(err <= RTOL * np.maximum(scale, np.abs(ref[dW]))), float(np.max(err))
    assert np.all(err[W == 0] == 0)
