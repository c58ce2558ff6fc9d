"""Campaign runs: outcomes (blow-up, infeasible), metrics against simulate(), resume after a kill, shipped specs."""
from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import fxtsym
from fxtsym.campaign import build_runs, load_spec, read_records, run_campaign, spec_from_dict
from fxtsym.config import read_toml


def _strip(recs):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in sorted(recs, key=lambda r: r["index"])]


def _check_schemas(meta, records):
    """The records and campaign.json against the shipped JSON Schemas (where both exist)."""
    from fxtsym import _io

    if importlib.util.find_spec("jsonschema") is None or "campaign-record" not in getattr(_io, "SCHEMAS", ()):
        return
    assert _io.schema_problems("campaign", meta) == []
    for r in records:
        assert _io.schema_problems("campaign-record", r) == [], r


def test_grid_with_a_blow_up_and_an_infeasible_point_records_every_outcome(tmp_path):
    # dt = 10 ms steps the fixed-time law over the barrier (NaN at t ~ 0.04 s); radius 0.5 puts the
    # reference outside IBLF's constant bound 0.38 (refused by the run's feasibility check)
    spec = spec_from_dict({"campaign": {"name": "g", "controllers": ["fxt", "iblf"]},
                           "run": {"t_final": 0.5, "rmse_t0": 0.2, "lyapunov": False},
                           "axes": {"sim.dt": [0.001, 0.01], "trajectory.radius": [0.18, 0.5]}})
    res = run_campaign(spec, tmp_path, workers=0, quiet=True)
    st = {(r["controller"], r["params"]["sim.dt"], r["params"]["trajectory.radius"]): r for r in res.records}
    assert st["fxt", 0.01, 0.18]["status"] == "diverged" and "non-finite" in st["fxt", 0.01, 0.18]["message"]
    assert 0 < st["fxt", 0.01, 0.18]["t_stop"] < 0.5
    assert st["iblf", 0.001, 0.5]["status"] == "infeasible" and "IBLF bound" in st["iblf", 0.001, 0.5]["message"]
    assert st["fxt", 0.001, 0.18]["status"] == st["iblf", 0.001, 0.18]["status"] == "ok"
    assert res.counts["error"] == 0 and len(res.records) == 8
    text = (tmp_path / "runs.jsonl").read_text()
    assert "NaN" not in text and [json.loads(x)["index"] for x in text.splitlines()] == list(range(8))
    summary = (tmp_path / "summary.md").read_text()
    assert "| fxt | 2 | 2 | 0 | 0 |" in summary and "| iblf | 2 | 0 | 2 | 0 |" in summary and "**diverged**" in summary
    for f in ("distributions.png", "margins.png", "heatmap.png", "campaign.json"):
        assert (tmp_path / f).stat().st_size > 0
    meta = json.loads((tmp_path / "campaign.json").read_text())
    assert meta["hash"] == spec.hash and meta["counts"]["diverged"] == 2 and meta["complete"]
    _check_schemas(meta, res.records)

    # the metrics against an independent run of fxtsym.simulate on the same scenario
    runs = {r.index: r for r in build_runs(spec)}
    for key in (("fxt", 0.001, 0.18), ("iblf", 0.001, 0.18)):
        rec = st[key]
        sim = fxtsym.simulate(runs[rec["index"]].scenario, key[0])
        e = sim.x - sim.x_r
        np.testing.assert_allclose(rec["rmse"], np.sqrt(np.mean(e**2, axis=0)), rtol=1e-9)
        np.testing.assert_allclose(rec["rmse_after"], np.sqrt(np.mean(e[sim.t >= 0.2] ** 2, axis=0)), rtol=1e-9)
        scen = np.minimum(sim.x - sim.lower, sim.upper - sim.x).min()
        np.testing.assert_allclose(rec["min_margin_scenario"], scen, rtol=1e-9)
        np.testing.assert_allclose(rec["max_abs_u"], np.abs(sim.u).max(), rtol=1e-9)
    iblf = st["iblf", 0.001, 0.18]
    # IBLF runs on its constant bound min_t |k_c(t)| = 0.48 - 0.1: its own margin is the tighter one
    sim = fxtsym.simulate(runs[iblf["index"]].scenario, "iblf")
    np.testing.assert_allclose(iblf["min_margin_law"], (0.38 - np.abs(sim.x)).min(), rtol=1e-9)
    assert iblf["min_margin_law"] < iblf["min_margin_scenario"] - 0.05
    fxt = st["fxt", 0.001, 0.18]
    assert fxt["min_margin_law"] == pytest.approx(fxt["min_margin_scenario"])  # TVIBLF bound = the scenario's


def test_a_failing_run_is_an_error_record_and_exit_1(tmp_path, monkeypatch, capsys):
    from fxtsym.campaign import _execute
    from fxtsym.cli import main

    real = _execute.simulate_run

    def planted(scenario, controller, vary):
        if scenario.gains.k1[0] == 6.0:
            raise RuntimeError("planted failure")
        return real(scenario, controller, vary)

    monkeypatch.setattr(_execute, "simulate_run", planted)
    f = tmp_path / "c.toml"
    f.write_text('[campaign]\ncontrollers = ["fxt"]\n[run]\nt_final = 0.2\n'
                 '[axes]\n"gains.k1[0]" = [5.0, 6.0, 7.0]\n')
    assert main(["campaign", str(f), "--workers", "0", "--out", str(tmp_path / "o"), "--quiet", "--no-figures"]) == 1
    recs, _ = read_records(tmp_path / "o" / "runs.jsonl")
    assert [r["status"] for r in recs] == ["ok", "error", "ok"]
    assert recs[1]["message"] == "RuntimeError: planted failure" and "rmse" not in recs[1]
    assert "error 1" in capsys.readouterr().out
    # [run] lyapunov = true by default
    assert all(isinstance(r.get("lyapunov"), dict) for r in recs if r["status"] == "ok")


def test_runs_that_differ_only_at_inert_paths_are_copies_with_the_same_result(tmp_path):
    spec = spec_from_dict({"campaign": {"name": "c", "controllers": ["fxt", "fxt-nn"]},
                           "run": {"t_final": 0.5, "rmse_t0": 0.2, "lyapunov": False},
                           "axes": {"nn.gamma": [1.0, 50.0]}})
    res = run_campaign(spec, tmp_path, workers=0, quiet=True, figures=False)
    fxt = [r for r in res.records if r["controller"] == "fxt"]
    nn = [r for r in res.records if r["controller"] == "fxt-nn"]
    assert fxt[1]["same_as"] == fxt[0]["index"] and "same_as" not in fxt[0]
    assert fxt[1]["params"] == {"nn.gamma": 50.0} and fxt[1]["rmse"] == fxt[0]["rmse"]
    assert nn[0]["rmse"] != nn[1]["rmse"]  # the NN law does depend on Gamma
    runs = build_runs(spec)
    direct = fxtsym.simulate(runs[fxt[1]["index"]].scenario, "fxt")  # the copied run, really run
    e = direct.x - direct.x_r
    np.testing.assert_allclose(fxt[1]["rmse"], np.sqrt(np.mean(e**2, axis=0)), rtol=1e-9)


SLOW_SPEC = """
[campaign]
name = "resume"
controllers = ["fxt"]
[run]
t_final = 10.0
rmse_t0 = 5.0
lyapunov = false
[axes]
"gains.k1[0]" = { linspace = [5.0, 8.15, 64] }
"""


def _cli(spec, out, *extra):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "fxtsym.cli", "campaign", str(spec), "--out", str(out),
                             "--workers", "1", "--quiet", "--no-figures", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)


def _wait_for_records(proc, runs, more_than, timeout=120.0):
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        if runs.exists() and runs.read_bytes().count(b"\n") > more_than:
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.01)
    return False


def test_interrupt_and_kill_then_resume_gives_the_uninterrupted_records(tmp_path):
    spec = tmp_path / "resume.toml"
    spec.write_text(SLOW_SPEC)
    out = tmp_path / "out"
    runs = out / "runs.jsonl"

    p = _cli(spec, out)  # 1. Ctrl-C: stop submitting, keep the finished records, exit 130
    assert _wait_for_records(p, runs, 0), p.communicate()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "interrupted" in err and "--resume" in err
    n1 = len(read_records(runs)[0])
    assert 0 < n1 < 64  # 8 tasks of 8 runs: at most 3 were started

    p = _cli(spec, out)  # the same spec again without --resume: refused, nothing lost
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and "pass --resume" in err
    assert len(read_records(runs)[0]) == n1

    p = _cli(spec, out, "--resume")  # 2. a hard kill, then a line cut in the middle
    assert _wait_for_records(p, runs, n1), p.communicate()
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    n2 = len(read_records(runs)[0])
    with open(runs, "ab") as fh:
        fh.write(b'{"index": 63, "params": {"gains.k1')

    p = _cli(spec, out, "--resume")  # 3. to the end
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    recs, _ = read_records(runs)
    idx = [r["index"] for r in recs]
    assert idx == list(range(64)) and n2 < 64  # no duplicate, none missing, in run order

    ref = run_campaign(load_spec(spec), tmp_path / "ref", workers=0, quiet=True, figures=False)
    assert _strip(recs) == _strip(ref.records)


def _shipped(name, t_final):
    path = resources.files("fxtsym").joinpath("data", "campaigns", f"{name}.toml")
    data = read_toml(Path(str(path)))
    data["run"]["t_final"] = t_final  # a smoke run: the specs' 60-s runs are for the reports
    data["run"]["lyapunov"] = False
    return spec_from_dict(data, name=name, source=str(path))


@pytest.mark.parametrize("name", ["table2_search", "robustness"])
def test_shipped_campaigns_run_at_limit(tmp_path, name):
    spec = _shipped(name, 0.5)
    assert spec.controllers == fxtsym.controller_names()
    res = run_campaign(spec, tmp_path, workers=0, quiet=True, limit=6, figures=False)
    assert [r["controller"] for r in res.records] == list(fxtsym.controller_names())  # limit 6 = each controller once
    assert res.counts["error"] == 0, [r["message"] for r in res.records if r["status"] == "error"]
    assert all(r["status"] in ("ok", "diverged") for r in res.records)
    if name == "robustness":
        draws = {json.dumps(r["params"], sort_keys=True) for r in res.records}
        assert len(draws) == 1  # the same perturbation for every controller of seed 0
        assert 0.7 <= res.records[0]["params"]["perturbation.mass_scale"][0] <= 1.3
