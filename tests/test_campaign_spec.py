"""Campaign specs without simulation: parsing, designs, Monte Carlo draws, bad input, records, out dirs."""
from __future__ import annotations

import json
import time

import numpy as np
import pytest

from fxtsym.campaign import build_runs, design_points, read_records, run_campaign, spec_from_dict
from fxtsym.campaign._records import RecordWriter, open_out
from fxtsym.cli import main
from fxtsym.config import ConfigError


def _spec(**tables):
    base = {"campaign": {"name": "t", "controllers": ["fxt", "iblf"]}, "run": {"t_final": 0.5}}
    base.update(tables)
    return spec_from_dict(base)


def test_shipped_and_example_specs_parse_and_validate():
    from importlib import resources
    from pathlib import Path

    from fxtsym.campaign import load_spec
    from fxtsym.campaign._design import run_count

    root = Path(__file__).resolve().parents[1]
    files = sorted((root / "examples" / "campaigns").glob("*.toml"))
    files += [Path(str(p)) for p in resources.files("fxtsym").joinpath("data", "campaigns").iterdir()
              if p.name.endswith(".toml")]
    assert {"table2_search.toml", "robustness.toml", "small_grid.toml"} <= {f.name for f in files}
    for f in files:
        spec = load_spec(f)
        assert len(build_runs(spec)) == run_count(spec) > 0, f


def test_unknown_paths_are_named_with_the_valid_ones_nearby():
    with pytest.raises(ConfigError) as e:
        _spec(axes={"gains.kk1": [1.0], "gainz.k1": [1.0], "nn.gamma": [1.0]},
              montecarlo={"perturbation.mass_scal": {"uniform": [0.7, 1.3]}})
    text = str(e.value)
    assert "'gains.kk1': [gains] has no key 'kk1' (did you mean gains.k1" in text
    assert "valid: gains.p_c, gains.q_c" in text
    assert "'gainz.k1': no table [gainz] (did you mean gains?)" in text
    assert "perturbation.mass_scale" in text  # the suggestion for the Monte Carlo typo
    assert "nn.gamma" not in text.replace("'gains.kk1'", "")  # a valid path is not reported


def test_empty_axes_and_bad_tables_are_all_listed():
    with pytest.raises(ConfigError) as e:
        _spec(axes={"gains.k4": [], "gains.k5": {"linspace": [0.1, 1.0, 0]}, "nn.gamma": {"lhs": [2.0, 1.0]}},
              montecarlo={"perturbation.q_noise": {"choice": []}}, extra={})
    p = e.value.problems
    assert any("'gains.k4' is empty" in m for m in p)
    assert any("'gains.k5' is empty: linspace num = 0" in m for m in p)
    assert any("'nn.gamma': lhs must be [low, high] with finite low < high" in m for m in p)
    assert any("'perturbation.q_noise' is empty" in m for m in p)
    assert any("unknown table [extra]" in m for m in p)


def test_a_path_set_twice_is_refused():
    with pytest.raises(ConfigError, match="already set by"):
        _spec(axes={"gains.k4": [0.1]}, points=[{"gains.k4": 0.2}])


def test_invalid_generated_scenarios_are_listed_with_their_run_indices(tmp_path):
    # k1 - I/2 must be positive definite (s3_36): 0.2 and -1 break it; two controllers per point
    spec = _spec(axes={"gains.k1[0]": [5.0, 0.2, -1.0], "gains.k4": [0.01, -0.5]})
    with pytest.raises(ConfigError) as e:
        run_campaign(spec, tmp_path / "out", workers=0, quiet=True)
    text = str(e.value)
    # point = (k1 index) * 2 + (k4 index); runs = 2 per point
    assert "runs 4-7 (first: gains.k1[0]=0.2" in text and "runs 8-11 (first: gains.k1[0]=-1.0" in text
    assert "[gains] k4 must be > 0, got -0.5 -- runs 2-3, 6-7, 10-11" in text
    assert "(10 of 12 runs)" in text
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_cli_bad_spec_exits_2_with_the_message(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('[campaign]\ncontrollers = ["fxt", "nope"]\n[axes]\n"gains.k9" = [1.0]\n')
    assert main(["campaign", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "controllers: unknown ['nope']" in err and "'gains.k9'" in err and str(f) in err
    assert "Traceback" not in err


def test_grid_product_order_and_index_paths():
    spec = _spec(axes={"gains.k1[1]": [22.0, 30.0], "readings.theta": ["pairs_per_axis", "per_axis"]},
                 campaign={"name": "t", "controllers": ["fxt", "iblf"], "seeds": 2})
    runs = build_runs(spec)
    assert len(runs) == 2 * 2 * 2 * 2
    assert [r.index for r in runs] == list(range(16))
    assert [r.controller for r in runs[:4]] == ["fxt", "iblf", "fxt", "iblf"]  # controllers innermost
    assert [(r.point, r.seed) for r in runs[:4]] == [(0, 0), (0, 0), (0, 1), (0, 1)]
    last = runs[-1]
    assert {k: v for k, v in last.params.items() if k != "perturbation.seed"} == \
        {"gains.k1[1]": 30.0, "readings.theta": "per_axis"}
    assert last.params["perturbation.seed"] != runs[-3].params["perturbation.seed"]  # seed 1 vs seed 0
    assert last.scenario.gains.k1 == (5.0, 30.0)  # only entry 1 changed
    assert last.scenario.readings.theta == "per_axis"
    assert last.scenario.sim.t_final == 0.5  # [run] t_final


def test_latin_hypercube_is_stratified_and_seeded():
    tabs = {"axes": {"gains.k4": {"lhs": [0.0, 1.0]}, "nn.gamma": {"lhs": [1e-2, 1e2], "log": True},
                     "gains.k5": {"random": [1e-3, 2e-3]}}}
    spec = _spec(campaign={"name": "t", "controllers": ["fxt"], "samples": 10, "seed": 7}, **tabs)
    pts = design_points(spec)
    assert len(pts) == 10
    k4 = np.array([p["gains.k4"] for p in pts])
    g = np.log10([p["nn.gamma"] for p in pts])
    # one sample in each tenth of each range: the Latin-hypercube property
    assert sorted(np.floor(k4 * 10).astype(int)) == list(range(10))
    assert sorted(np.floor((g + 2) / 4 * 10).astype(int)) == list(range(10))
    assert all(1e-3 <= p["gains.k5"] <= 2e-3 for p in pts)
    again = design_points(_spec(campaign={"name": "t", "controllers": ["fxt"], "samples": 10, "seed": 7}, **tabs))
    other = design_points(_spec(campaign={"name": "t", "controllers": ["fxt"], "samples": 10, "seed": 8}, **tabs))
    assert pts == again and pts != other


def test_monte_carlo_draws_are_common_to_points_and_controllers():
    spec = _spec(campaign={"name": "t", "controllers": ["fxt", "iblf"], "seeds": 3, "seed": 1},
                 axes={"gains.k4": [0.01, 0.02]},
                 montecarlo={"perturbation.mass_scale": {"uniform": [0.7, 1.3], "size": 2},
                             "perturbation.q_noise": {"choice": [0.0, 1e-4]}})
    runs = build_runs(spec)
    by = {}
    for r in runs:
        draw = (tuple(r.params["perturbation.mass_scale"]), r.params["perturbation.q_noise"])
        by.setdefault(r.seed, set()).add(draw)
        assert all(0.7 <= v <= 1.3 for v in draw[0])
        assert r.scenario.perturbation.mass_scale == draw[0]
        assert "perturbation.seed" in r.params
    assert all(len(v) == 1 for v in by.values())  # one draw per seed, whatever the point and controller
    assert len({next(iter(v)) for v in by.values()}) == 3  # and different seeds draw differently


def test_records_append_and_a_cut_last_line_is_dropped_on_resume(tmp_path):
    w = RecordWriter(tmp_path / "runs.jsonl")
    w.append({"index": 0, "rmse": [float("nan"), 1.0]})
    w.append({"index": 1, "rmse": [float("inf")]})
    w.close()
    text = (tmp_path / "runs.jsonl").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text.splitlines()[0])["rmse"] == [None, 1.0]
    good = len(text.encode())
    with open(tmp_path / "runs.jsonl", "ab") as fh:
        fh.write(b'{"index": 2, "rm')  # the line a kill cut
    recs, n = read_records(tmp_path / "runs.jsonl")
    assert [r["index"] for r in recs] == [0, 1] and n == good
    (tmp_path / "campaign.json").write_text(json.dumps({"name": "t", "hash": "abc"}))
    d, recs = open_out(tmp_path, "abc", "t", resume=True)
    assert len(recs) == 2 and (tmp_path / "runs.jsonl").stat().st_size == good


def test_out_dir_of_another_campaign_is_refused_and_untouched(tmp_path):
    spec = _spec()
    out = tmp_path / "out"
    out.mkdir()
    (out / "campaign.json").write_text(json.dumps({"name": "other", "hash": "0" * 64}))
    (out / "runs.jsonl").write_text('{"index": 0}\n')
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    for resume in (False, True):
        with pytest.raises(ValueError, match=r"holds the results of another campaign \('other'"):
            run_campaign(spec, out, workers=0, quiet=True, resume=resume)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "runs.jsonl").write_text('{"index": 0}\n')
    with pytest.raises(ValueError, match="without a campaign.json"):
        run_campaign(spec, foreign, workers=0, quiet=True)
    same = tmp_path / "same"
    same.mkdir()
    (same / "campaign.json").write_text(json.dumps({"name": "t", "hash": spec.hash}))
    (same / "runs.jsonl").write_text('{"index": 0, "status": "ok"}\n')
    with pytest.raises(ValueError, match="pass --resume"):
        run_campaign(spec, same, workers=0, quiet=True)


def test_unreachable_scheduler_is_a_clear_error_within_10_s(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text('[campaign]\ncontrollers = ["fxt"]\n[run]\nt_final = 0.5\n')
    t = time.monotonic()
    rc = main(["campaign", str(f), "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "o"), "--quiet"])
    assert time.monotonic() - t < 10.0  # the bound on the wait, not a speed measurement
    err = capsys.readouterr().err
    assert rc == 2 and "--scheduler tcp://127.0.0.1:9: cannot reach a Dask scheduler" in err
    assert not (tmp_path / "o" / "runs.jsonl").exists()


def test_base_file_and_inline_tables_and_the_hash_covers_the_base(tmp_path):
    from fxtsym.campaign import load_spec

    (tmp_path / "scn.toml").write_text("[gains]\nk4 = 0.005\nk5 = 0.004\n")
    f = tmp_path / "c.toml"
    f.write_text('[campaign]\nbase = "scn.toml"\ncontrollers = ["fxt"]\n[scenario.gains]\nk5 = 0.003\n')
    spec = load_spec(f)
    (run,) = build_runs(spec)
    assert (run.scenario.gains.k4, run.scenario.gains.k5) == (0.005, 0.003)  # inline over the file
    assert run.scenario.gains.k1 == (5.0, 22.0)  # the paper's under the file
    h = spec.hash
    (tmp_path / "scn.toml").write_text("[gains]\nk4 = 0.006\n")
    assert load_spec(f).hash != h  # another base is another campaign (no --resume across it)
