"""One compiled loop for many runs (ParametricSimulator), the chunked loop, the caches and Ctrl-C."""
import threading
import _thread

import numpy as np
import pytest

from fxtsym import sim
from fxtsym.config import ConfigError, paper_scenario, with_paths
from fxtsym.codegen import compiler_available
from fxtsym.laws.controllers import build_controller

T = 0.4
VARY = ("gains.k1", "gains.theta1", "nn.gamma", "nn.sigma_gamma", "perturbation.mass_scale", "perturbation.q_noise",
        "perturbation.seed", "perturbation.spikes", "sim.q0")


def _base(**kw):
    return with_paths(paper_scenario(), {"sim.t_final": T, **kw})


@pytest.mark.parametrize("name", ["fxt", "tviblf-nn", "fxt-nn"])
def test_parametric_runs_equal_simulate(name):
    base = _base(**{"perturbation.spikes": [{"amp": [0.0, 0.0], "start": 0.0, "duration": 1.0}]})
    ps = sim.ParametricSimulator(base, name, VARY, compile=False)
    cases = [{}, {"gains.k1": [6.0, 20.0], "gains.theta1": [8.0, 25.0], "nn.gamma": 4.0, "nn.sigma_gamma": 3.0},
             {"perturbation.mass_scale": [1.2, 0.8], "perturbation.q_noise": 1e-5, "perturbation.seed": 3,
              "perturbation.spikes": [{"amp": [2.0, -1.0], "start": 0.2, "duration": 0.1}],
              "sim.q0": [0.55, 2.05]}]
    runs = []
    for vals in cases:
        s = with_paths(base, vals)
        a, b = ps.run(s), sim.simulate(s, name, compile=False)
        for k in ("q", "dq", "x", "u", "W", "f_e"):
            np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=1e-9, atol=1e-11, err_msg=f"{vals} {k}")
        runs.append(a)
    # the changes changed the run (the inputs are not ignored)
    assert np.abs(runs[1].u - runs[0].u).max() > 1e-3 and np.abs(runs[2].q - runs[0].q).max() > 1e-5


def test_parametric_refuses_other_paths_and_spike_counts():
    base = _base()
    with pytest.raises(ConfigError, match="gains.p_c"):
        sim.ParametricSimulator(base, "fxt", ("gains.p_c",), compile=False)
    ps = sim.ParametricSimulator(base, "fxt", ("gains.k1", "perturbation.spikes"), compile=False)
    with pytest.raises(ConfigError, match=r"gains\.k2: differs from the base"):
        ps.run(with_paths(base, {"gains.k2": [90.0, 1900.0]}))
    with pytest.raises(ConfigError, match="count is fixed"):
        ps.run(with_paths(base, {"perturbation.spikes": [{"amp": [1.0, 0.0], "start": 0.1, "duration": 0.1}]}))
    ps2 = sim.ParametricSimulator(base, "fxt", ("perturbation.q0_offset",), compile=False)
    with pytest.raises(ConfigError, match=r"\[perturbation\] q0_offset: initial state outside"):  # checked first
        ps2.run(with_paths(base, {"perturbation.q0_offset": [-2.5, 0.0]}))
    assert set(sim.runtime_paths(base, "fxt")) <= set(sim.RUNTIME_PATHS)
    assert "nn.gamma" in sim.runtime_paths(base, "fxt-nn") and "nn.gamma" not in sim.runtime_paths(base, "fxt")


def test_simulator_for_caches_by_the_scenario_without_vary():
    base = _base()
    a = sim.simulator_for(base, "tviblf", ("gains.k1",), compile=False)
    b = sim.simulator_for(with_paths(base, {"gains.k1": [7.0, 21.0]}), "tviblf", ("gains.k1",), compile=False)
    c = sim.simulator_for(with_paths(base, {"gains.kappa1": [6.0, 21.0]}), "tviblf", ("gains.k1",), compile=False)
    assert a is b and a is not c


def test_chunked_loop_equals_one_mapaccum_bitwise():
    ctrl = build_controller("fxt-nn", paper_scenario())
    N = 500
    ref = sim.build_simulator(ctrl, t_final=N * 1e-3, compile=False, chunk=N).simulate()
    for ch in (7, 128):
        got = sim.build_simulator(ctrl, t_final=N * 1e-3, compile=False, chunk=ch).simulate()
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])


def test_sensor_noise_is_the_documented_sequence():
    s = _base(**{"perturbation.q_noise": [1e-3, 2e-3], "perturbation.dq_noise": 0.01, "perturbation.seed": 11})
    nz = sim.sensor_noise(s, 100)
    want = np.random.default_rng(11).standard_normal((101, 4)) * np.array([1e-3, 2e-3, 0.01, 0.01])
    assert np.array_equal(nz, want)
    assert sim.sensor_noise(_base(), 100) is None


def test_disk_cache_hit_and_corrupt_entry(tmp_path, monkeypatch):
    if not compiler_available():
        pytest.skip("no C compiler")
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(tmp_path))
    sim.clear_cache(disk=False)
    s = _base(**{"sim.t_final": 0.3})
    a = sim.simulate(s, "tviblf")
    entries = list((tmp_path / "sim").iterdir())
    assert a.meta["compiled"] and len(entries) == 1 and (entries[0] / "meta.json").is_file()
    sim.clear_cache(disk=False)  # a new process: only the disk cache is left
    b = sim.simulate(s, "tviblf")
    assert b.meta["build_s"] == 0.0 and np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u)
    (entries[0] / "meta.json").write_text("{not json")
    sim.clear_cache(disk=False)
    c = sim.simulate(s, "tviblf")  # rebuilt, never fatal
    assert c.meta["build_s"] > 0 and np.array_equal(a.q, c.q)
    sim.clear_cache(disk=False)


def test_ctrl_c_interrupts_a_long_simulate():
    sim.simulate(paper_scenario(), "tviblf", t_final=0.1, compile=False)  # the loop (not its length) is built once
    timer = threading.Timer(1.0, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.simulate(paper_scenario(), "tviblf", t_final=3000.0, compile=False)
    finally:
        timer.cancel()
