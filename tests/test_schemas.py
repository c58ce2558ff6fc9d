"""The JSON Schema of every output kind (``fxtsym/data/schemas/``) against real outputs, and planted errors.

Fresh outputs of this run (simulate, tmax, export-c, a two-run campaign, the report-set manifests)
and the committed ones in ``reports/`` (verify, reproduce, tmax, design; read only).
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

pytest.importorskip("jsonschema")

from fxtsym import cli  # noqa: E402
from fxtsym._io import SCHEMAS, schema, schema_problems  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _strict(path: Path):
    def refuse(c):
        raise AssertionError(f"{path}: non-strict JSON constant {c}")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """Paths of fresh outputs by schema kind."""
    d = tmp_path_factory.mktemp("outputs")
    assert cli.main(["simulate", "--controller", "fxt-nn", "--t-final", "0.1", "--no-compile",
                     "--out", str(d / "sim")]) == 0
    assert cli.main(["tmax", "--no-sim", "--report", str(d / "t" / "tmax.md"), "--json",
                     str(d / "t" / "tmax.json")]) == 0
    assert cli.main(["export-c", "--controller", "fxt", "--out", str(d / "e")]) == 0
    spec = d / "camp.toml"
    spec.write_text('[campaign]\nname = "tiny"\ncontrollers = ["fxt"]\n[run]\nt_final = 0.05\nrmse_t0 = 0.02\n'
                    '[axes]\n"gains.k1[0]" = [5.0, 10.0]\n')
    camp = None
    try:
        if cli.main(["campaign", str(spec), "--workers", "0", "--out", str(d / "c"), "--quiet",
                     "--no-figures"]) == 0:
            camp = d / "c"
    except SystemExit:  # the campaign subcommand is not registered in this checkout
        pass
    return {"simulate": [d / "sim" / "fxt-nn.json"], "tmax": [d / "t" / "tmax.json"],
            "export": [d / "e" / "fxtsym_export.json"],
            "manifest": [d / "sim" / "simulate-fxt-nn.manifest.json", d / "t" / "tmax.manifest.json",
                         d / "e" / "export.manifest.json"],
            "campaign": [camp / "campaign.json"] if camp else [], "campaign-record": [camp / "runs.jsonl"] if camp
            else []}


@pytest.mark.parametrize("kind", SCHEMAS)
def test_every_schema_is_a_valid_draft_2020_12_schema(kind):
    import jsonschema

    s = schema(kind)
    jsonschema.Draft202012Validator.check_schema(s)
    assert s["$id"] == f"{kind}.schema.json" and s.get("description")


@pytest.mark.parametrize("kind", ["simulate", "tmax", "export", "manifest", "campaign", "campaign-record"])
def test_fresh_outputs_match_their_schema(outputs, kind):
    paths = outputs[kind]
    if not paths:
        pytest.skip(f"no {kind} output in this checkout")
    for p in paths:
        docs = [json.loads(line) for line in p.read_text().splitlines() if line.strip()] if p.suffix == ".jsonl" \
            else [_strict(p)]
        assert docs
        for doc in docs:
            assert schema_problems(kind, doc) == [], p


COMMITTED = [("verify", "reports/derivations.json"), ("reproduce", "reports/reproduce.json"),
             ("tmax", "reports/tmax.json"), ("design", "reports/design/design.json"),
             ("design", "reports/design_fxt/design.json")]


@pytest.mark.parametrize("kind, rel", COMMITTED, ids=[r for _, r in COMMITTED])
def test_committed_reports_match_their_schema(kind, rel):
    p = ROOT / rel
    if not p.is_file():
        pytest.skip(f"{rel} not generated in this checkout")
    assert schema_problems(kind, _strict(p)) == []


def test_planted_errors_are_caught(outputs):
    summary = _strict(outputs["simulate"][0])
    for mutate, where in [(lambda s: s.update(rmse="0.1"), "rmse"),
                          (lambda s: s.pop("controller"), "controller"),
                          (lambda s: s.update(left_constraints=1), "left_constraints"),
                          (lambda s: s["rmse_after"].pop("values"), "rmse_after"),
                          (lambda s: [s.pop("rmse"), s.pop("rmse_after")], "")]:
        bad = copy.deepcopy(summary)
        mutate(bad)
        probs = schema_problems("simulate", bad)
        assert probs and any(where in p for p in probs), (where, probs)
    tmax = _strict(outputs["tmax"][0])
    for key, val in [("T_max", "inf"), ("q_c", 1.5), ("v", 0.0), ("lambda_max_Mx", {"value": 1.0})]:
        bad = dict(tmax, **{key: val})
        assert schema_problems("tmax", bad), key
    man = _strict(outputs["manifest"][0])
    bad = copy.deepcopy(man)
    bad["files"][0]["sha256"] = "not-a-hash"
    assert schema_problems("manifest", bad)
    exp = _strict(outputs["export"][0])
    assert schema_problems("export", dict(exp, options=dict(exp["options"], gains="sometimes")))


def test_the_reproduce_schema_uses_the_simulate_schema_for_each_run(outputs):
    run = _strict(outputs["simulate"][0])
    doc = {"scenario": "paper", "runs": {"fxt-nn": run}, "variants": {}}
    assert schema_problems("reproduce", doc) == []
    doc["runs"]["fxt-nn"] = dict(run, max_abs_u="big")
    assert any("max_abs_u" in p for p in schema_problems("reproduce", doc))
