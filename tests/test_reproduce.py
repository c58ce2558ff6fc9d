"""`fxtsym reproduce`: Table II rows against independent runs, the chattering measure, the report files."""
import json
import types

import numpy as np
import pytest

from fxtsym import sim
from fxtsym.reproduction import reproduce
from fxtsym.cli import main


def test_chattering_measure_on_a_known_signal():
    """Total variation per second: a square wave of amplitude 1 at 10 Hz inside the windows only."""
    t = np.arange(0, 40, 1e-3)
    u = np.zeros((t.size, 1))
    on = ((t >= 19.5) & (t <= 21.5)) | ((t >= 29.5) & (t <= 31.5))
    u[on, 0] = np.sign(np.sin(2 * np.pi * 10 * t[on]))
    u[:, 0] += 0.01 * np.sin(t)  # calm: TV rate ~ 0.01 * 2/pi per second
    r = reproduce.chattering(types.SimpleNamespace(t=t, u=u))
    assert r["switch_tv_rate"] == pytest.approx(40.0, rel=0.06)  # 20 sign changes of size 2 per second
    assert r["calm_tv_rate"] == pytest.approx(0.01 * 2 / np.pi, rel=0.2)
    assert r["ratio"] > 1000


@pytest.mark.slow
def test_reproduce_short_horizon_matches_independent_runs(tmp_path):
    rc = main(["reproduce", "--out", str(tmp_path), "--t-final", "2", "--no-variants", "--quiet"])
    assert rc == 0
    for f in ("table2.md", "reproduction.md", "reproduce.json", "fig5_model_based.png", "fig9_control_effort.png"):
        assert (tmp_path / f).stat().st_size > 0
    runs = json.loads((tmp_path / "reproduce.json").read_text())["runs"]
    assert set(runs) == {"iblf", "tviblf", "fxt", "iblf-nn", "tviblf-nn", "fxt-nn"}
    ref = sim.simulate(None, "fxt", t_final=2.0).summary()
    np.testing.assert_allclose(runs["fxt"]["rmse"], ref["rmse"], rtol=1e-12)
    table = (tmp_path / "table2.md").read_text()
    assert table.count("| FxTTVIBLF |") == 2 and f"{ref['rmse'][1]:.3g}" in table
    text = (tmp_path / "reproduction.md").read_text()
    assert "x0` | `origin_at_q0`" in text and "## The paper's qualitative claims" in text
    # both margins, each against an independent run; the law's is the IBLF's own constant bound
    r_iblf = sim.simulate(None, "iblf", t_final=2.0)
    assert runs["iblf"]["min_margin_law"] == pytest.approx(float(r_iblf.law_margin().min()), rel=1e-12)
    assert runs["iblf"]["min_margin_law"] < runs["iblf"]["min_margin"]
    # the Lyapunov diagnostics of each run, against the diagnostics of an independent run
    from fxtsym.sim.diagnostics import lyapunov

    d = lyapunov(sim.simulate(None, "fxt", t_final=2.0), rate=True)
    assert runs["fxt"]["lyapunov"]["rate_violations"] == d["rate_violations"]
    row = next(ln for ln in text.splitlines() if ln.startswith("| FxTTVIBLF | ") and "of 2001" in ln)
    assert f"{d['rate_violations']} of 2001" in row
    assert (tmp_path / "reproduce.manifest.json").is_file()  # the set is committed with its manifest


def test_reproduce_rejects_a_bad_config(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[gains]\np_c = 0.5\n")
    assert main(["reproduce", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "p_c must be > 1" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_reproduce_refuses_an_infeasible_scenario_before_the_runs(tmp_path, capsys):
    """A scenario whose bound crosses the reference is refused (exit 2, the condition named), not a traceback."""
    cfg = tmp_path / "narrow.toml"
    cfg.write_text("[constraints]\noffset = [0.1, -0.1]\namp = [0.01, 0.01]\n")
    assert main(["reproduce", "--config", str(cfg), "--out", str(tmp_path / "o"), "--no-variants", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "the bound crosses the reference" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())  # nothing written
    assert main(["reproduce", "--t-final", "-1", "--out", str(tmp_path / "o")]) == 2
    assert "--t-final must be > 0" in capsys.readouterr().err
