"""The paper's silences as parameters: the NN adaptation gains, the sigma-modification, the sampling, the readings."""
import casadi as ca
import numpy as np
import pytest

from fxtsym import sim
from fxtsym.laws import rbfnn
from fxtsym.config import ConfigError, get_path, paper_scenario, with_paths
from fxtsym.laws.controllers import build_controller

RNG = np.random.default_rng(5)
W0, S0, Z0 = RNG.normal(size=6), RNG.uniform(0.1, 1, size=3), RNG.normal(size=2)


def _law(**kw):
    W, S, z2 = ca.SX.sym("W", 6), ca.SX.sym("S", 3), ca.SX.sym("z2", 2)
    f = ca.Function("f", [W, S, z2], [rbfnn.adaptive_law(W, S, z2, k4=0.3, k5=0.2, p_c=3.0, q_c=99 / 101, **kw)])
    return np.asarray(f(W0, S0, Z0)).ravel()


def _sig(w, r):
    return np.sign(w) * np.abs(w) ** r


def test_gamma_on_drive_or_whole_law_against_numpy():
    drive = np.concatenate([S0 * z for z in Z0])
    leak = 0.3 * _sig(W0, 5.0) + 0.2 * _sig(W0, 2 * 99 / 101 - 1)
    np.testing.assert_allclose(_law(law="fixed_time", gamma=4.0, gain_on="drive"), 4.0 * drive - leak, rtol=1e-12)
    np.testing.assert_allclose(_law(law="fixed_time", gamma=4.0, gain_on="whole"), 4.0 * (drive - leak), rtol=1e-12)
    # Gamma = 1: both readings are the printed law, exactly
    assert np.array_equal(_law(law="fixed_time", gamma=1.0, gain_on="whole"), _law(law="fixed_time"))
    np.testing.assert_allclose(_law(law="sigma", sigma_gamma=2.5, sigma=0.7), 2.5 * (drive - 0.7 * W0), rtol=1e-12)
    np.testing.assert_allclose(_law(law="sigma"), drive - 0.3 * W0, rtol=1e-12)  # sigma_s = k4 by default
    with pytest.raises(ValueError, match="gain_on"):
        _law(law="fixed_time", gain_on="half")


def test_controllers_take_the_gains():
    c1 = build_controller("fxt-nn", with_paths(paper_scenario(), {"nn.gamma": 2.5, "readings.nn_gain": "whole"}))
    c0 = build_controller("fxt-nn", paper_scenario())
    args = dict(t=3.0, q=[0.6, 2.0], dq=[0.1, -0.2], fe=[0.0, 0.0], xa=[0.01, 0.0, 0.0, 0.0], W=np.linspace(-1, 1, 16))
    np.testing.assert_allclose(np.asarray(c1.step(**args)["dW"]), 2.5 * np.asarray(c0.step(**args)["dW"]), rtol=1e-12)
    s0 = build_controller("tviblf-nn", paper_scenario())
    s1 = build_controller("tviblf-nn", with_paths(paper_scenario(), {"nn.sigma_gamma": 3.0}))
    s2 = build_controller("tviblf-nn", with_paths(paper_scenario(), {"nn.sigma": 0.0}))
    d0, d1, d2 = (np.asarray(c.step(**args)["dW"]).ravel() for c in (s0, s1, s2))
    np.testing.assert_allclose(d1, 3.0 * d0, rtol=1e-12)
    np.testing.assert_allclose(d2 - d0, 1e-3 * args["W"], rtol=1e-9)  # sigma_s = k4 = 1e-3 by default


def test_validation_names_the_path():
    for vals, part in (({"nn.gamma": 0.0}, "[nn] gamma must be finite and > 0"),
                       ({"nn.sigma_gamma": -1.0}, "[nn] sigma_gamma"), ({"nn.sigma": -0.1}, "[nn] sigma must be"),
                       ({"readings.nn_gain": "both"}, "[readings] nn_gain must be one of"),
                       ({"sim.control": "foh"}, "[sim] control must be one of")):
        with pytest.raises(ConfigError) as ei:
            with_paths(paper_scenario(), vals)
        assert part in str(ei.value)
    s = paper_scenario()
    assert get_path(s, "readings.theta") == "pairs_per_axis" and get_path(s, "controller.iblf_bound") == "min"
    assert get_path(s, "nn.gamma") == 1.0 and get_path(s, "nn.sigma") is None and get_path(s, "sim.control") == "zoh"
    with pytest.raises(ConfigError, match="no key"):
        get_path(s, "nn.Gamma")


def test_control_sampling_is_a_scenario_parameter():
    s = with_paths(paper_scenario(), {"sim.control": "continuous", "sim.t_final": 0.2})
    a = sim.simulate(s, "tviblf", compile=False)
    b = sim.simulate(s, "tviblf", compile=False, control="zoh")
    c = sim.simulate(with_paths(s, {"sim.control": "zoh"}), "tviblf", compile=False)
    assert a.meta["control"] == "continuous" and b.meta["control"] == "zoh"
    assert np.array_equal(b.q, c.q) and np.abs(a.q - b.q).max() > 0
