"""[perturbation]: the true arm against the model, sensor noise, force spikes, initial offsets."""
import numpy as np
import pytest

from fxtsym import sim
from fxtsym.config import ConfigError, Perturbation, paper_scenario, with_paths
from fxtsym.models.plant import PlanarArm, true_arm_function
from fxtsym.models.task import task_model

T = 0.6


def _s(**kw):
    return with_paths(paper_scenario(), {"sim.t_final": T, **kw})


def test_defaults_are_no_perturbation_and_bad_values_are_named():
    assert not Perturbation().active and not paper_scenario().perturbation.active
    for vals, part in (({"perturbation.mass_scale": 0.0}, "[perturbation] mass_scale must be finite and > 0"),
                       ({"perturbation.q_noise": [-1.0, 0.0]}, "[perturbation] q_noise must be finite and >= 0"),
                       ({"perturbation.length_scale": [1.0, 1.0, 1.0]}, "length_scale has 3 entries, need 1 or n = 2"),
                       ({"perturbation.spikes": [{"amp": [1.0], "start": 1.0, "duration": 0.1}]},
                        "spikes[0] amp has 1 entries, need m = 2"),
                       ({"perturbation.spikes": [{"amp": [1.0, 0.0], "start": 1.0}]}, "misses ['duration']"),
                       ({"perturbation.seed": -2}, "[perturbation] seed must be an integer >= 0")):
        with pytest.raises(ConfigError) as ei:
            with_paths(paper_scenario(), vals)
        assert part in str(ei.value), str(ei.value)


def test_true_arm_is_the_scaled_model():
    f = true_arm_function(PlanarArm())
    scaled = with_paths(paper_scenario(), {"plant.masses": [1.5 * 1.3, 1.0 * 0.7], "plant.lengths": [0.3 * 1.1, 0.3]})
    g = task_model(scaled).forward_dynamics()
    args = [np.array([0.4, 1.7]), np.array([0.3, -0.5]), np.array([2.0, -1.0]), np.array([1.0, 0.5])]
    np.testing.assert_allclose(np.asarray(f(*args, [1.3, 0.7], [1.1, 1.0])[0]), np.asarray(g(*args)), rtol=1e-12)


def test_mass_mismatch_and_offsets_change_the_true_arm_only():
    a = sim.simulate(_s(), "tviblf", compile=False)
    b = sim.simulate(_s(**{"perturbation.mass_scale": 1.3, "perturbation.q0_offset": [0.01, 0.0]}), "tviblf",
                     compile=False)
    np.testing.assert_allclose(b.q[0], np.array(paper_scenario().sim.q0) + [0.01, 0.0], rtol=0, atol=1e-15)
    assert np.abs(a.q - b.q).max() > 1e-3
    assert b.meta["perturbation"]["mass_scale"] == (1.3,)


def test_spike_acts_from_its_start_and_is_logged():
    sp = {"perturbation.spikes": [{"amp": [5.0, -3.0], "start": 0.3, "duration": 0.1}]}
    a = sim.simulate(_s(), "fxt", compile=False)
    b = sim.simulate(_s(**sp), "fxt", compile=False)
    k = 300  # t = 0.3 s: identical up to and including the sample at which the spike starts
    assert np.array_equal(a.q[:k + 1], b.q[:k + 1]) and np.abs(a.q[k + 5:] - b.q[k + 5:]).max() > 1e-6
    np.testing.assert_allclose(b.f_e[310] - a.f_e[310], [5.0, -3.0])
    np.testing.assert_allclose(b.f_e[450] - a.f_e[450], [0.0, 0.0])
    # the controller measures it: u changes at the spike's first sample already
    assert np.abs(b.u[k] - a.u[k]).max() > 1.0


def test_noise_is_seen_by_the_controller_and_reproducible():
    kw = {"perturbation.q_noise": 1e-4, "perturbation.dq_noise": 1e-3}
    a = sim.simulate(_s(**kw, **{"perturbation.seed": 1}), "tviblf", compile=False)
    b = sim.simulate(_s(**kw, **{"perturbation.seed": 1}), "tviblf", compile=False)
    c = sim.simulate(_s(**kw, **{"perturbation.seed": 2}), "tviblf", compile=False)
    clean = sim.simulate(_s(), "tviblf", compile=False)
    assert np.array_equal(a.q, b.q) and np.abs(a.q - c.q).max() > 0
    assert np.array_equal(a.q[0], clean.q[0]) and np.abs(a.u[0] - clean.u[0]).max() > 0  # u(0) sees the noise
    # the logged x is the true tip's, not the measured one: at t = 0 it equals the clean run's
    np.testing.assert_allclose(a.x[0], clean.x[0], atol=1e-15)


def test_cvodes_and_continuous_take_the_perturbation_too():
    s = _s(**{"sim.t_final": 0.05, "perturbation.q_noise": 1e-4, "perturbation.mass_scale": 1.2,
              "perturbation.spikes": [{"amp": [3.0, 0.0], "start": 0.01, "duration": 0.02}]})
    rk = sim.simulate(s, "tviblf", compile=False, n_sub=8)
    cv = sim.simulate(s, "tviblf", integrator="cvodes", abstol=1e-12, reltol=1e-11)
    clean = sim.simulate(_s(**{"sim.t_final": 0.05}), "tviblf", compile=False, n_sub=8)
    # the integrators agree far better than the perturbation changes the run
    assert np.abs(rk.q - cv.q).max() < 0.01 * np.abs(rk.q - clean.q).max()
    co = sim.simulate(s, "tviblf", compile=False, control="continuous")
    assert np.isfinite(co.q).all() and np.abs(co.q - rk.q).max() > 0
