"""Lyapunov diagnostics (s3_37) along a run, and the two safety margins of the IBLF family."""
import numpy as np
import pytest

import fxtsym
from fxtsym.sim import diagnostics
from fxtsym.config import paper_scenario
from fxtsym.laws.controllers import design_bound


@pytest.fixture(scope="module")
def continuous_fxt():
    # continuous control at 10 kHz: V is smooth, so a central difference of the samples is an independent check
    return fxtsym.simulate(None, "fxt", control="continuous", dt=1e-4, t_final=0.3)


def test_s3_37_rate_by_AD_matches_a_central_difference_of_V(continuous_fxt):
    r = continuous_fxt
    ctrl = fxtsym.build_controller("fxt", paper_scenario())
    fn = diagnostics.vdot_function(ctrl)
    X = np.hstack([r.q, r.dq, r.x_r, r.dx_r, r.W])
    k = np.arange(100, r.t.size - 100, 97)
    V, dV = (np.asarray(a).ravel() for a in fn.map(k.size)(r.t[k].reshape(1, -1), X[k].T, r.tau[k].T))
    Vlog = r.V1 + r.V2 + r.V3
    np.testing.assert_allclose(V, Vlog[k], rtol=1e-12)  # the same V as the controller logs
    fd = (Vlog[k + 1] - Vlog[k - 1]) / (r.t[k + 1] - r.t[k - 1])
    scale = np.abs(dV).max()
    assert scale > 1e-3  # V does move: the comparison is not 0 = 0
    np.testing.assert_allclose(dV, fd, atol=2e-3 * scale)


def test_rate_violations_count_samples_above_the_bound(continuous_fxt, monkeypatch):
    r = continuous_fxt
    base = diagnostics.lyapunov(r, rate=True)
    assert base["rate_samples"] == r.t.size
    # a planted bound: sigma above every measured rate gives no violation, below every rate gives all
    for sigma, expect in ((1e6, 0), (-1e6, r.t.size)):
        monkeypatch.setattr(diagnostics, "bound_constants", lambda s, c, sg=sigma: {
            "which": "planted", "alpha": 0.0, "beta": 0.0, "p": 3.0, "q": 0.98, "sigma": sg, "residual_V": 0.0,
            "T_max": 1.0})
        d = diagnostics.lyapunov(r, rate=True)
        assert d["rate_violations"] == expect


def test_residual_entry_time_is_the_last_exit_plus_one():
    r = fxtsym.simulate(None, "fxt-nn", t_final=2.0)
    d = diagnostics.lyapunov(r)
    V = r.V1 + r.V2 + r.V3
    lvl = d["residual_level"]
    assert d["residual_V"] == pytest.approx(fxtsym.bounds.compute(paper_scenario(), envelope=False).residual_V)
    k = int(np.searchsorted(r.t, d["t_enter_residual"]))
    assert (V[k:] <= lvl).all() and (k == 0 or V[k - 1] > lvl)
    assert d["min_W"] == pytest.approx(r.W.min())
    assert d["W_nonnegative"] == bool(r.W.min() >= 0)


def test_non_fixed_time_controllers_have_no_s3_37_bound():
    r = fxtsym.simulate(None, "tviblf", t_final=0.5)
    d = diagnostics.lyapunov(r)
    assert d["bound"] is None and d["t_enter_residual"] is None and d["min_W"] is None


def test_iblf_law_margin_is_against_its_constant_bound():
    sc = paper_scenario()
    r = fxtsym.simulate(sc, "iblf", t_final=2.0)
    kd = np.asarray(design_bound(sc))
    np.testing.assert_allclose(r.law_margin(), kd - np.abs(r.x), rtol=0, atol=0)
    s = r.summary()
    assert s["min_margin_law"] == pytest.approx((kd - np.abs(r.x)).min())
    assert s["min_margin_law"] < s["min_margin"]  # the constant bound min_t k_c(t) is the tighter one


def test_time_varying_law_margin_equals_the_scenario_margin():
    r = fxtsym.simulate(None, "tviblf", t_final=1.0)
    np.testing.assert_array_equal(r.law_margin(), r.margin())
