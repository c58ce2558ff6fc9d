"""Table II search (issue 10 item 3) and the robustness report: the analysis of campaign records."""
import json
import math

import pytest

from fxtsym.reproduction import robustness
from fxtsym.reproduction import table2_search
from fxtsym.laws.registry import names, specs

CONTROLLERS = names()
REGISTRY = specs()


def _rec(c, params, scale, status="ok", **kw):
    p = REGISTRY[c].paper_rmse
    return {"controller": c, "params": params, "status": status,
            "rmse": [v * s for v, s in zip(p, scale)] if status == "ok" else None, **kw}


def _records(planted):
    """Three settings; ``planted`` matches Table II exactly for every controller except one axis of fxt."""
    recs = []
    for g in (1.0, 10.0, 100.0):
        for c in CONTROLLERS:
            scale = (1.0, 1.0) if g == planted else (3.0, 0.5)
            if c == "fxt":
                scale = (2.0, 1.0) if g == planted else (4.0, 1.0)  # axis 1 never reaches the paper
            recs.append(_rec(c, {"nn.gamma": g, "readings.model_based_known": "all_but_F"}, scale))
    return recs


def test_the_planted_setting_is_the_best_common_one():
    a = table2_search.analyse(_records(planted=10.0))
    assert a["best"]["params"]["nn.gamma"] == 10.0
    # distance of the planted setting: only fxt's axis 1 is off, by log 2, over 2 axes and 6 controllers
    assert a["best"]["distance"] == pytest.approx(math.log(2.0) / 2 / len(CONTROLLERS))
    assert all(b["params"]["nn.gamma"] == 10.0 for b in a["best_per_controller"].values())


def test_a_run_that_stops_is_never_the_best():
    recs = _records(planted=10.0)
    for r in recs:
        if r["params"]["nn.gamma"] == 10.0 and r["controller"] == "iblf-nn":
            r.update(status="diverged", rmse=None)
    a = table2_search.analyse(recs)
    assert a["best_per_controller"]["iblf-nn"]["params"]["nn.gamma"] != 10.0
    assert a["best"]["rmse"]["iblf-nn"] is not None or a["best"]["params"]["nn.gamma"] != 10.0


def test_unreachable_numbers_are_listed_with_the_known_dynamics_bound():
    recs = _records(planted=10.0)
    recs.append(_rec("fxt", {"nn.gamma": 1.0, "readings.model_based_known": "all"}, (1.5, 0.2)))
    a = table2_search.analyse(recs)
    un = [(u["controller"], u["axis"]) for u in a["unreachable"]]
    assert ("fxt", 1) in un and ("fxt", 2) not in un
    u = next(u for u in a["unreachable"] if u["controller"] == "fxt")
    assert u["best_searched"] == pytest.approx(1.5 * REGISTRY["fxt"].paper_rmse[0])
    assert u["lower_bound"] == pytest.approx(1.5 * REGISTRY["fxt"].paper_rmse[0])
    # fxt-nn's bound is its model-based law's: the same known-dynamics run
    assert all(u["controller"] != "fxt-nn" for u in a["unreachable"])


def test_claims_follow_the_rmse():
    rm = {c: list(REGISTRY[c].paper_rmse) for c in CONTROLLERS}
    got = table2_search.claims_of(rm)
    assert got["fxt_best_without_nn"] and got["fxt_nn_best_with_nn"] and got["iblf_similar_to_tviblf"]
    assert got["nn_improves_fxt"] and got["nn_improves_iblf"]
    rm["fxt-nn"] = None  # a run that stopped
    got = table2_search.claims_of(rm)
    assert not got["fxt_nn_best_with_nn"] and not got["nn_improves_fxt"]


def test_incomplete_records_are_refused_with_a_reason():
    with pytest.raises(ValueError, match="no setting with a run of every controller"):
        table2_search.analyse([_rec("fxt", {"nn.gamma": 1.0}, (1, 1))])


def test_reports_are_strict_json(tmp_path):
    a = table2_search.analyse(_records(planted=10.0))
    md, js = table2_search.write_reports(tmp_path, a)
    doc = json.loads(js.read_text(), parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert set(doc) >= {"best", "ordering", "unreachable"}
    assert set(doc["best"]["rmse"]) == set(CONTROLLERS)
    assert "Best common setting" in md.read_text()


def test_robustness_report_counts_violations_and_stops():
    recs = []
    for s in range(10):
        recs.append({"controller": "fxt", "status": "ok", "rmse": [0.01 * (s + 1), 0.001], "left_constraints": s < 3,
                     "min_margin_law": 0.1 if s >= 2 else -0.01})
        recs.append({"controller": "iblf", "status": "diverged" if s < 4 else "ok",
                     "rmse": [0.1, 0.1], "left_constraints": False, "min_margin_law": 0.2})
    md = robustness.report(recs)
    row = next(ln for ln in md.splitlines() if ln.startswith("| FxTTVIBLF |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:7] == ["10", "10", "0", "0", "3", "2"]
    # median of 0.01..0.10 is 0.055
    assert cells[7].split(" / ")[1] == "0.055"
    row = next(ln for ln in md.splitlines() if ln.startswith("| IBLF |"))
    assert [c.strip() for c in row.strip("|").split("|")][1:4] == ["10", "6", "4"]


@pytest.mark.slow
def test_reproduce_search_and_robustness_at_a_limit(tmp_path):
    """The shipped campaigns through `fxtsym reproduce` (60-s runs, the first 6 runs = each controller once)."""
    from fxtsym.cli import main

    assert main(["reproduce", "--search", "--robustness", "--no-defaults", "--limit", "6", "--out", str(tmp_path),
                 "--quiet", "--workers", "0"]) == 0
    doc = json.loads((tmp_path / "table2_search.json").read_text())
    recs = [json.loads(ln) for ln in (tmp_path / "campaigns" / "table2_search" / "runs.jsonl").read_text().splitlines()]
    assert len(recs) == 6 and {r["controller"] for r in recs} == set(CONTROLLERS)
    # one complete setting: it is the best common one, and its RMSE is the records'
    assert doc["best"]["params"] == recs[0]["params"]
    for r in recs:
        assert doc["best"]["rmse"][r["controller"]] == (r["rmse"] if r["status"] == "ok" else None)
    assert "lyapunov" in recs[0]
    md = (tmp_path / "robustness.md").read_text()
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in md.splitlines() if ln.startswith("| ")][1:]
    assert len(rows) == 6 and all(r[1] == "1" for r in rows)  # one run per controller


def test_robustness_report_separates_the_draws_of_stopped_runs():
    recs = [{"controller": "fxt", "status": "diverged" if x > 0.5 else "ok", "t_stop": 5.0 if x > 0.5 else None,
             "rmse": None if x > 0.5 else [0.01, 0.001], "params": {"perturbation.mass_scale": [1.0, x],
                                                                  "perturbation.seed": 7}}
            for x in (0.1, 0.2, 0.6, 0.9)]
    md = robustness.report(recs)
    assert "FxTTVIBLF: 2 of 4 runs stopped (at t = 5 to 5 s)" in md
    assert "| `mass_scale[2]` | 0.6 – 0.9 | 0.1 – 0.2 |" in md and "seed" not in md.split("###")[1]
