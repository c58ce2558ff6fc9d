"""Issue 18 item 6: the sampling check before a run (:func:`fxtsym.sim.sampling_check`).

The check linearises the loop's one-sample map at the initial state. Measured here: the map is the
simulator's step and its Jacobian the monodromy; a 3-link arm with shrinking asymmetric bounds (the issue's
scenario) diverges at 1 kHz, the check says so before the run, and the rate it suggests runs; the paper's
scenario at its 1 kHz does not warn, for every controller, and the check costs milliseconds.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import fxtsym
from fxtsym import config
from fxtsym.cli import main
from fxtsym.sim import SamplingWarning, SimulationError, sampling_check, simulate

#: the issue's case: 3 links, asymmetric bounds that shrink, Table I's gains on x and y with a stiffer y axis
#: (k3 = 6000 on the light wrist-dominated y axis: a fast mode of about 3300 /s)
SHRINKING = """
[plant]
masses = [1.5, 1.0, 1.0]
lengths = [0.3, 0.3, 0.2]

[gains]
theta1 = [10.0, 20.0, 1.0]
theta2 = [0.01, 0.01, 0.01]
kappa1 = [5.0, 22.0, 5.0]
k1 = [5.0, 22.0, 1.0]
k2 = [100.0, 2000.0, 1.0]
k3 = [200.0, 6000.0, 2.0]

[admittance]
km = [20.0, 20.0, 20.0]
kb = [20.0, 20.0, 20.0]
kk = [100.0, 100.0, 100.0]
a = [1.0, 2.0, 0.2]

[constraints]
lower = ["-0.30 + 0.10*(1 - exp(-0.1*t))", "-0.45 + 0.15*(1 - exp(-0.1*t))", "-0.3"]
upper = ["0.45 - 0.15*(1 - exp(-0.1*t))", "0.30 - 0.10*(1 - exp(-0.1*t))", "0.5"]

[trajectory]
phi_amp = 0.1
phi_freq = 0.5

[readings]
x0 = "origin_at_q0"

[sim]
t_final = 2.0
q0 = [0.5235987755982988, 2.0943951023931953, -2.6179938779914944]
dq0 = [0.0, 0.0, 0.0]

[bounds]
eps_bar = 0.1
"""


@pytest.fixture(scope="module")
def shrinking(tmp_path_factory):
    p = tmp_path_factory.mktemp("sampling") / "three_link_shrinking.toml"
    p.write_text(SHRINKING)
    return p


def test_zoh_sample_map_is_the_simulator_step_and_M_its_jacobian():
    """Phi(X0, 0; dt) = the simulator's first sample (to rounding); M = dPhi/dX (against central differences)."""
    from fxtsym.laws.controllers import build_controller
    from fxtsym.sim._sampling import sampling_function

    sc = config.paper_scenario()
    ctrl = build_controller("fxt", sc)
    X0 = ctrl.initial_state()
    for control, n_sub in (("zoh", 1), ("continuous", 4)):
        fn = sampling_function(ctrl, control=control, n_sub=n_sub)
        r = simulate(sc, "fxt", t_final=sc.sim.dt, control=control, check_sampling=False, compile=False)
        X1 = np.concatenate([r.q[1], r.dq[1], r.x_r[1], r.dx_r[1]])
        np.testing.assert_allclose(np.asarray(fn(X0, 0.0, sc.sim.dt)[0]).ravel(), X1, rtol=1e-13, atol=1e-14)
    fn = sampling_function(ctrl, control="zoh", n_sub=1)
    M = np.asarray(fn(X0, 0.0, 1e-3)[1])
    h, fd = 1e-6, np.empty_like(M)
    for j in range(X0.size):
        e = np.zeros_like(X0)
        e[j] = h
        fd[:, j] = (np.asarray(fn(X0 + e, 0.0, 1e-3)[0]) - np.asarray(fn(X0 - e, 0.0, 1e-3)[0])).ravel() / (2 * h)
    np.testing.assert_allclose(M, fd, rtol=1e-6, atol=1e-6)


def test_three_link_shrinking_bounds_warns_at_1khz_before_diverging_and_its_suggested_rate_runs(shrinking):
    sc = config.load(shrinking)
    chk = sampling_check(sc, "fxt")
    assert chk.too_slow and chk.spectral_radius > 1 and chk.rate == pytest.approx(1000.0)
    assert chk.critical_dt < 1e-3 and chk.suggested_rate >= 2 / chk.critical_dt
    assert "--rate" in chk.message and "--control continuous" in chk.message
    # the warning comes before the run, and the run at 1 kHz does diverge within milliseconds
    with pytest.warns(SamplingWarning, match=r"1 kHz is too low .* --rate \d+"), pytest.raises(SimulationError) as ei:
        simulate(sc, "fxt", t_final=0.05, compile=False)
    assert ei.value.t < 0.02
    # the suggested rate runs the whole scenario without a warning, inside the bounds
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        res = simulate(sc, "fxt", dt=1.0 / chk.suggested_rate, compile=False)
    s = res.summary()
    assert np.isfinite(res.q).all() and s["min_margin"] > 0 and not s["left_constraints"]
    assert not sampling_check(sc, "fxt", dt=1.0 / chk.suggested_rate).too_slow
    # the other remedy named: continuous control at 1 kHz (RK4, 4 steps per sample) is stable too
    assert chk.continuous_stable is True
    assert np.isfinite(simulate(sc, "fxt", control="continuous", t_final=0.5, compile=False).q).all()


def test_paper_scenario_at_1khz_does_not_warn_for_any_controller_and_costs_milliseconds():
    from fxtsym.laws.registry import names

    sc = config.paper_scenario()
    for name in names():
        chk = sampling_check(sc, name)
        assert not chk.too_slow, chk.message
        assert chk.applicable and chk.seconds < 0.25
        # IBLF/TVIBLF have a slowly growing mode of the continuous loop itself at X0 (rho slightly > 1):
        # the check measures the growth beyond it, not rho alone
        assert np.log(chk.spectral_radius) - 1e-3 * chk.continuous_growth < 1e-3
    assert sampling_check(sc, "fxt", control="continuous", integrator="cvodes").applicable is False


def test_cli_simulate_prints_one_warning_line_before_the_run_naming_the_remedies(shrinking, tmp_path, capsys):
    code = main(["simulate", "--controller", "fxt", "--config", str(shrinking), "--t-final", "0.05",
                 "--no-compile", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.splitlines()
    warn = [ln for ln in err if "warning" in ln]
    assert code == 1 and len(warn) == 1
    assert warn[0].startswith("fxtsym: warning: fxt: the control rate 1 kHz is too low")
    assert "--rate 4000" in warn[0] and "--control continuous" in warn[0]
    assert err.index(warn[0]) < next(i for i, ln in enumerate(err) if "simulation stopped" in ln)
    assert main(["simulate", "--controller", "fxt", "--config", str(shrinking), "--t-final", "0.05", "--rate", "4000",
                 "--no-compile", "--out", str(tmp_path / "o")]) == 0
    assert "warning" not in capsys.readouterr().err


def test_parametric_simulator_checks_once_per_built_loop_not_per_run(shrinking):
    sc = config.load(shrinking)
    with pytest.warns(SamplingWarning):
        ps = fxtsym.sim.ParametricSimulator(config.with_paths(sc, {"sim.t_final": 0.01}), "fxt", ("gains.k1",),
                                            compile=False)
    assert ps.sampling.too_slow
    with warnings.catch_warnings():
        warnings.simplefilter("error", SamplingWarning)
        for k1 in (5.0, 6.0):
            with pytest.raises(SimulationError):
                ps.run(config.with_paths(sc, {"sim.t_final": 0.01, "gains.k1": [k1, 22.0, 1.0]}))


def test_command_prints_a_sampling_warning_as_one_line_and_reproduce_once_per_controller():
    from fxtsym.sim._sampling import warning_lines

    lines, shown = [], set()
    for name, label in (("fxt", ""), ("fxt", "theta=per_axis"), ("tviblf", "x0=from_q0")):
        with warning_lines(shown, name, label, lines.append):
            warnings.warn(f"{name}: the control rate 1 kHz is too low", SamplingWarning)
    assert lines == ["fxtsym: warning: fxt: the control rate 1 kHz is too low",
                     "fxtsym: warning: [x0=from_q0] tviblf: the control rate 1 kHz is too low"]
    with warning_lines(write=lines.append), pytest.warns(UserWarning, match="other"):
        warnings.warn("other", UserWarning)  # not a SamplingWarning: the previous handler shows it
    assert len(lines) == 2



def test_a_warm_run_takes_the_sampling_verdict_from_the_cache_entry_without_loading_the_map():
    """The verdict is kept beside the feasibility results of the disk entry: a second process (here: the
    in-process cache emptied) warns the same, word for word, and leaves the 2 MB map on disk. The case:
    the paper's fxt with the task origin at the base (``x0 = "from_q0"``), too fast for 1 kHz."""
    import dataclasses

    from fxtsym.sim import _cache

    sc = config.paper_scenario()
    sc = dataclasses.replace(sc, readings=dataclasses.replace(sc.readings, x0="from_q0"))

    def warned():
        with pytest.warns(SamplingWarning) as rec:
            try:
                simulate(sc, "fxt", t_final=0.01)
            except SimulationError:
                pass
        return [str(w.message) for w in rec if w.category is SamplingWarning]

    first = warned()
    key = next(k for k, v in reversed(_cache._MEMORY.items()) if v.info.name == "fxt")
    if not (_cache.sim_cache_dir() / key / "meta.json").is_file():
        pytest.skip("no compiler: the loop is not on disk")
    _cache.clear_cache(disk=False)
    second = warned()
    assert second == first == [sampling_check(sc, "fxt").message]
    e = _cache._MEMORY[key]
    assert isinstance(e.samp_source, tuple)  # the map was not loaded
    assert e.samp.n_out() == 3 and not isinstance(e.samp_source, tuple)  # and loads when asked for
