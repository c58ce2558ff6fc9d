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

    def planted(scenario, controller, vary, **kw):
        if scenario.gains.k1[0] == 6.0:
            raise RuntimeError("planted failure")
        return real(scenario, controller, vary, **kw)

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


BUILD_SPEC = {"campaign": {"name": "once", "controllers": ["tviblf"]},
              "run": {"t_final": 0.2, "rmse_t0": 0.1, "lyapunov": False},
              "axes": {"gains.k1[0]": [5.0, 6.0, 7.0, 8.0]}}


def test_workers_load_the_simulator_the_parent_built_and_a_damaged_entry_is_rebuilt(tmp_path, monkeypatch):
    """Issue 20: the parent builds each structure once before the workers start; the two pool workers load it
    from the disk cache (they build nothing); a damaged library in the entry is found (SHA-256) and rebuilt;
    without the parent's build the same counter sees the workers build (the check can fail). The pool runs as
    a user runs it, in a fresh ``fxtsym campaign`` process: this one has run other test files (their plugins and
    settings would key its loops otherwise than the fresh workers do)."""
    import shutil
    import subprocess
    import sys

    from fxtsym import sim
    from fxtsym.campaign import _runner

    cache = tmp_path / "cache"
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(cache))
    sim.clear_cache(disk=False)
    spec = spec_from_dict(BUILD_SPEC)
    (tmp_path / "once.toml").write_text('[campaign]\nname = "once"\ncontrollers = ["tviblf"]\n[run]\nt_final = 0.2\n'
                                        'rmse_t0 = 0.1\nlyapunov = false\n[axes]\n"gains.k1[0]" = [5.0, 6.0, 7.0, 8.0]\n')
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", "campaign", str(tmp_path / "once.toml"), "--workers", "2",
                        "--quiet", "--no-figures", "--out", str(tmp_path / "pool")], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    builds = json.loads((tmp_path / "pool" / "campaign.json").read_text())["builds"]
    pool_records = [json.loads(ln) for ln in (tmp_path / "pool" / "runs.jsonl").read_text().splitlines()]
    assert len(pool_records) == 4 and all(rec["status"] == "ok" for rec in pool_records)
    assert builds["structures"] == 1 and builds["built"] == 1 and builds["build_s"] > 0
    assert builds["worker_built"] == 0 and builds["worker_build_s"] == 0.0
    (entry,) = [p for p in (cache / "sim").iterdir() if not p.name.startswith(".")]
    (entry / "run.so").unlink()  # a new file, not the mapped one rewritten in place
    (entry / "run.so").write_bytes(b"not a library")  # damaged: rebuilt, never loaded
    sim.clear_cache(disk=False)
    again = run_campaign(spec, tmp_path / "again", workers=0, quiet=True, figures=False)
    assert again.builds["built"] == 1 and _strip(again.records) == _strip(pool_records)
    # the planted failure: no build in the parent, no entry on disk -> the worker (here in-process) builds
    shutil.rmtree(cache / "sim")
    sim.clear_cache(disk=False)
    monkeypatch.setattr(_runner, "prebuild", lambda tasks, progress=None: {"structures": 1, "built": 0})
    alone = run_campaign(spec, tmp_path / "alone", workers=0, quiet=True, figures=False)
    assert alone.builds["worker_built"] == 1 and alone.builds["worker_build_s"] > 0
    assert _strip(alone.records) == _strip(pool_records)


def test_two_writers_of_one_cache_entry_leave_one_complete_entry(tmp_path):
    """The entry is published by one rename: the second writer's copy is dropped, the first stays whole (a
    reader never meets a half-written or half-deleted entry)."""
    from fxtsym.sim._cache import _publish

    dest = tmp_path / "entry"
    for i in (1, 2):
        tmp = tmp_path / f".tmp{i}"
        tmp.mkdir()
        (tmp / "meta.json").write_text(str(i))
        (tmp / "run.so").write_text(str(i))
        _publish(tmp, dest)
        assert not tmp.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["entry"]
    assert (dest / "meta.json").read_text() == (dest / "run.so").read_text() == "1"


BOUND_SPEC = {"campaign": {"name": "bound", "controllers": ["fxt"]},
              "run": {"t_final": 0.2, "rmse_t0": 0.1},  # the Lyapunov diagnostics on, as shipped
              "axes": {"gains.k2[0]": [100.0, 50.0]}}


def test_workers_get_the_lyapunov_bound_constants_from_the_parent(tmp_path, monkeypatch):
    """Issue 20: the parent computes the gain-free constants of the Lyapunov bound once per structure and ships
    them; the pool worker computes none (its counter stays 0) and writes the bound of each gain point. The planted
    failure: without the shipping (and no cache entry) the same counter sees the worker compute them, with the
    same records."""
    from fxtsym.bounds import _rate_constants as R
    from fxtsym.campaign import _execute

    spec = spec_from_dict(BOUND_SPEC)
    pool = run_campaign(spec, tmp_path / "pool", workers=1, quiet=True, figures=False)
    assert pool.counts["ok"] == 2
    assert pool.builds["bound_structures"] == 1 and pool.builds["worker_bound_computed"] == 0
    assert pool.builds["worker_bound_s"] == 0.0
    bounds_ = [r["lyapunov"]["bound"] for r in pool.records]
    assert all(b["which"] == "model_based" and b["alpha"] > 0 for b in bounds_)
    assert bounds_[0]["alpha"] != bounds_[1]["alpha"]  # k2 / lambda_max(M_x) is lambda_3: per run
    real = R.structure_constants(build_runs(spec)[0].scenario)
    monkeypatch.setattr(_execute, "bound_structures", lambda tasks: {})
    monkeypatch.setattr(R, "_MEMORY", {})
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(tmp_path / "empty"))  # no bound on disk (the loops are in memory)
    monkeypatch.setattr(R, "_compute", lambda scenario: real)  # the SymPy work itself is not what is tested
    alone = run_campaign(spec, tmp_path / "alone", workers=0, quiet=True, figures=False)
    assert alone.builds["worker_bound_computed"] == 1  # once: then from the worker's memory
    assert _strip(alone.records) == _strip(pool.records)


def test_a_worker_of_a_warm_campaign_imports_no_sympy(tmp_path):
    """A fresh worker process runs a task the parent prepared (simulators built, bound constants shipped) without
    importing SymPy (0.6 s per worker, plus the seconds of the derivations it would start), to the same records
    as this process."""
    import pickle

    from fxtsym.campaign._execute import prebuild, run_task
    from fxtsym.campaign._runner import make_tasks

    spec = spec_from_dict(BOUND_SPEC)
    tasks, _ = make_tasks(build_runs(spec), spec, 1)
    prebuild(tasks)
    assert all(t["bounds"] for t in tasks)
    (tmp_path / "tasks.pkl").write_bytes(pickle.dumps(tasks))
    code = ("import json, pickle, sys\n"
            "from fxtsym.campaign._execute import run_task\n"
            f"tasks = pickle.loads(open({str(tmp_path / 'tasks.pkl')!r}, 'rb').read())\n"
            "out = [o for t in tasks for o in run_task(t)]\n"
            "print(json.dumps({'sympy': 'sympy' in sys.modules, 'out': out}))\n")
    got = json.loads(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                                    env=dict(os.environ)).stdout.splitlines()[-1])
    if any(o["build_s"] > 0 for _, o in got["out"]):  # not this code's doing: its sources changed meanwhile
        pytest.skip("the worker hashed other sources than this process did at its start: it rebuilt the loop")
    assert got["sympy"] is False
    here = [list(o) for t in tasks for o in run_task(t)]
    strip = lambda outs: [(i, {k: v for k, v in o.items() if k != "wall_s"}) for i, o in outs]  # noqa: E731
    assert strip(got["out"]) == strip(here)
    assert all(o["bound_setup_s"] == 0.0 and o["lyapunov"]["bound"] for _, o in got["out"])


def test_the_parent_computes_the_bound_of_a_shared_structure_and_leaves_a_lone_one_to_its_worker(tmp_path,
                                                                                               monkeypatch):
    """A structure of several runs is computed once, in the parent, and shipped to each of its runs; one of a single
    run (here: each arm of a masses axis) is left to the worker that runs it, in parallel with the others, unless
    the cache holds it."""
    from fxtsym.bounds import _rate_constants as R
    from fxtsym.campaign._execute import bound_structures
    from fxtsym.campaign._runner import make_tasks

    def tasks(axes):
        spec = spec_from_dict({"campaign": {"name": "b", "controllers": ["fxt", "tviblf"]}, "run": {"t_final": 0.2},
                               "axes": axes})
        return make_tasks(build_runs(spec), spec, 2)[0]

    lone = tasks({"plant.masses": [[1.5, 1.0], [1.6, 1.0]]})
    shared = tasks({"plant.masses": [[1.5, 1.0], [1.6, 1.0]], "gains.k2[0]": [100.0, 50.0]})
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(tmp_path))  # no bound on disk
    monkeypatch.setattr(R, "_MEMORY", {})
    made = []
    monkeypatch.setattr(R, "_compute", lambda scenario: made.append(scenario.plant.masses) or
                        R.StructureConstants((), 10.0 + len(made), 1.0))
    assert bound_structures(lone)["bound_left"] == 2 and made == [] and not any(t["bounds"] for t in lone)
    stats = bound_structures(shared)
    assert stats["bound_structures"] == 2 and stats["bound_computed"] == 2 and stats["bound_left"] == 0
    assert sorted(made) == [(1.5, 1.0), (1.6, 1.0)]
    got = {(r[1].plant.masses, r[1].gains.k2[0]): t["bounds"].get(r[0]) for t in shared for r in t["runs"]
           if r[2] == "fxt"}
    assert len(got) == 4 and all(v is not None for v in got.values())  # tviblf prints no bound: none shipped
    assert got[(1.5, 1.0), 100.0] is got[(1.5, 1.0), 50.0] and got[(1.5, 1.0), 100.0] != got[(1.6, 1.0), 100.0]
    assert not any(t["bounds"].get(r[0]) for t in shared for r in t["runs"] if r[2] == "tviblf")
    # the lone structures are on disk now: shipped from the cache without computing
    made.clear()
    assert bound_structures(lone)["bound_left"] == 0 and made == []
    assert all(t["bounds"].get(r[0]) for t in lone for r in t["runs"] if r[2] == "fxt")
