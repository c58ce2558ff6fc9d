"""Closed-loop simulation: integrators, ZOH vs continuous, bad input, NaN handling, 3 links, I/O, CLI."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from fxtsym import sim
from fxtsym.cli import main
from fxtsym.config import ConfigError, from_dict, load, paper_scenario

#: the example scenario files (run by the tests: each must be accepted by every command)
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _scenario(**readings):
    sc = paper_scenario()
    return dataclasses.replace(sc, readings=dataclasses.replace(sc.readings, **readings)) if readings else sc


@pytest.mark.parametrize("name,readings", [("tviblf", {}), ("fxt-nn", {"x0": "origin_at_q0"})])
def test_integrators_agree_on_paper_scenario(name, readings):
    """ZOH at 1 kHz, 2 s: CasADi's fixed-step rk (RK4, 1 step/sample) vs cvodes (reltol 1e-11).

    Measured: max |q_rk - q_cv| = 2.7e-8 rad, max |dq_rk - dq_cv| = 8.4e-7 rad/s (max |dq| = 31 rad/s)
    for tviblf; 6e-7 for fxt-nn. The difference falls with the cvodes tolerance (1.5e-7 at 1e-12),
    i.e. it is cvodes' error, not RK4's.
    """
    sc = _scenario(**readings)
    a = sim.simulate(sc, name, t_final=2.0, compile=False)
    b = sim.simulate(sc, name, t_final=2.0, integrator="cvodes", abstol=1e-12, reltol=1e-11)
    assert np.abs(a.q - b.q).max() < 3e-7
    assert np.abs(a.dq - b.dq).max() < 5e-6
    assert np.abs(a.x_r - b.x_r).max() < 1e-9
    if a.W.size:
        assert np.abs(a.W - b.W).max() < 1e-6


def test_compiled_loop_matches_virtual_machine():
    sc = _scenario(x0="origin_at_q0")
    a = sim.simulate(sc, "fxt", t_final=0.5, compile=False)
    b = sim.simulate(sc, "fxt", t_final=0.5, compile="auto")
    if not b.meta["compiled"]:
        pytest.skip("no C compiler")
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-11)
    np.testing.assert_allclose(b.u, a.u, rtol=1e-9, atol=1e-9)


def test_zoh_converges_to_continuous_as_rate_increases():
    """ZOH error vs continuous control (cvodes) at t = 0.5, 1 s falls like dt^1 (measured order 0.97-0.997)."""
    sc = paper_scenario()
    ref = sim.simulate(sc, "tviblf", t_final=1.0, integrator="cvodes", control="continuous", abstol=1e-12,
                       reltol=1e-11)
    errs = []
    for dt in (2e-3, 1e-3, 5e-4):
        r = sim.simulate(sc, "tviblf", t_final=1.0, dt=dt, compile=False)
        k, kr = [int(round(t / dt)) for t in (0.5, 1.0)], [500, 1000]
        errs.append(np.abs(np.hstack([r.q[k] - ref.q[kr], r.dq[k] - ref.dq[kr]])).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 0.85) & (orders < 1.15)), orders


def test_rk_continuous_agrees_with_cvodes_continuous():
    sc = paper_scenario()
    a = sim.simulate(sc, "tviblf", t_final=0.5, control="continuous", n_sub=4, compile=False)
    b = sim.simulate(sc, "tviblf", t_final=0.5, control="continuous", integrator="cvodes", abstol=1e-12,
                     reltol=1e-11)
    assert np.abs(a.q - b.q).max() < 1e-7


def test_simulate_rejects_initial_state_outside_constraints():
    # tip at (0.08, 0.58) with the origin at the base: |x2| > k_c2(0) = 0.48
    sc = from_dict({"sim": {"q0": [1.3, 0.6]}, "readings": {"x0": "from_q0"}})
    with pytest.raises(ConfigError, match=r"\[sim\] q0: initial state outside the constraint set: x2\(0\) = 0.573 must be in \(-0.48, 0.48\)"):
        sim.simulate(sc, "fxt", t_final=1.0)


def test_simulate_rejects_bound_crossing_reference_and_nonpositive_bound():
    sc = from_dict({"trajectory": {"radius": 0.45}})
    with pytest.raises(ConfigError, match="the bound crosses the reference"):
        sim.simulate(sc, "tviblf", t_final=20.0)
    with pytest.raises(ConfigError, match=r"bound k_c2\(t=0\) = -0.48 must be > 0"):
        sim.simulate(_scenario(kc_sign="literal"), "tviblf", t_final=1.0)
    with pytest.raises(ConfigError, match="singular configuration"):
        sim.simulate(_scenario(x0="printed"), "tviblf", t_final=1.0)
    with pytest.raises(ConfigError, match="integrator must be one of"):
        sim.simulate(paper_scenario(), "tviblf", t_final=1.0, integrator="euler")


def test_literal_bound_runs_as_the_abs_law_and_is_flagged():
    a = sim.simulate(paper_scenario(), "tviblf", t_final=1.0, compile=False)
    b = sim.simulate(_scenario(kc_sign="literal"), "tviblf", t_final=1.0, compile=False, allow_infeasible=True)
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-12)
    s = b.summary()
    # margin k_c2 - |x2| with k_c2 <= -0.38: below -0.38 whatever x is
    assert s["left_constraints"] and s["min_margin"] < -0.38
    assert any("empty as printed" in f for f in b.meta["flags"])


def test_nan_stops_with_time_and_state():
    """The paper's literal start (x(0) = fk(q0) = (0, 0.3)) makes FxTTVIBLF's k2 z2^5 term ~3e6 N:
    1 kHz ZOH diverges; the run stops at the first non-finite sample with its time and state."""
    with pytest.raises(sim.SimulationError) as ei:
        sim.simulate(_scenario(x0="from_q0"), "fxt", t_final=1.0, compile=False)
    e = ei.value
    assert e.t == pytest.approx(0.002)
    assert e.state.shape == (8,) and np.all(np.isfinite(e.state))
    assert "t = 0.002 s" in str(e) and "state X" in str(e)
    assert len(e.partial) == 2 and np.all(np.isfinite(e.partial.u))
    assert np.abs(e.partial.u).max() > 1e6


def test_three_link_arm_runs_and_stays_inside():
    sc = load(EXAMPLES / "three_link.toml")
    for name in ("fxt", "tviblf-nn"):
        r = sim.simulate(sc, name, t_final=4.0)
        assert r.x.shape == (4001, 3) and r.W.shape[1] == (24 if name.endswith("nn") else 0)
        s = r.summary(t0=2.0)
        assert s["min_margin"] > 0 and not s["left_constraints"]
        if name == "fxt":
            e = np.abs(r.error())
            assert e[-500:].max() < 0.05 * e[0].max()


def test_result_roundtrip_and_summary(tmp_path):
    r = sim.simulate(_scenario(x0="origin_at_q0"), "fxt-nn", t_final=0.5, compile=False)
    p = r.save_npz(tmp_path / "r.npz")
    back = sim.SimResult.load_npz(p)
    for a in sim.SimResult.ARRAYS:
        np.testing.assert_array_equal(getattr(back, a), getattr(r, a))
    c = r.save_csv(tmp_path / "r.csv")
    head = c.read_text().splitlines()
    assert head[0].split(",")[:3] == ["t", "q1", "q2"] and len(head) == 502
    assert "W16" in head[0].split(",")
    s = r.summary(t0=0.25)
    e = r.x - r.x_r
    np.testing.assert_allclose(s["rmse"], np.sqrt(np.mean(e**2, axis=0)))
    assert s["min_margin"] == pytest.approx(np.min(r.k_c - np.abs(r.x)))  # symmetric (kc): k_c - |x|
    np.testing.assert_array_equal(r.lower, -r.upper)
    assert s["max_abs_u"] == pytest.approx(np.abs(r.u).max())
    assert "x - x_r" in s["rmse_error"]


def test_cli_simulate_writes_trajectory_and_summary(tmp_path, capsys):
    rc = main(["simulate", "--controller", "tviblf", "--t-final", "0.5", "--out", str(tmp_path), "--no-compile",
               "--csv"])
    assert rc == 0
    s = json.loads((tmp_path / "tviblf.json").read_text())
    for k in ("controller", "rmse", "rmse_after", "min_margin", "max_abs_u", "settling_time", "wall_s"):
        assert k in s
    assert (tmp_path / "tviblf.npz").exists() and (tmp_path / "tviblf.csv").exists()
    cfg = tmp_path / "base.toml"
    cfg.write_text('[readings]\nx0 = "from_q0"\n')
    rc = main(["simulate", "--controller", "fxt", "--t-final", "0.5", "--out", str(tmp_path), "--no-compile",
               "--config", str(cfg)])
    assert rc == 1 and json.loads((tmp_path / "fxt.json").read_text())["t_error"] == pytest.approx(0.002)
    rc = main(["simulate", "--controller", "tviblf", "--rate", "-5", "--out", str(tmp_path)])
    assert rc == 2 and "--rate" in capsys.readouterr().err


@pytest.mark.slow
def test_paper_scenario_60s_at_1khz():
    """The full 60-s, 1-kHz run of the six controllers under reading x0="origin_at_q0" (the one where
    FxTTVIBLF runs at 1 kHz): no NaN for the model-based three and FxT+NN, margin > 0, FxT beats TVIBLF."""
    sc = _scenario(x0="origin_at_q0")
    res = {n: sim.simulate(sc, n) for n in ("tviblf", "fxt", "fxt-nn")}
    for r in res.values():
        assert r.summary()["min_margin"] > 0
    assert np.all(np.array(res["fxt"].summary()["rmse"]) < np.array(res["tviblf"].summary()["rmse"]))
