"""The shipped example scenarios: every command accepts every one of them (issue 8, "bring your own design").

``examples/three_link.toml`` (pose task), ``three_link_asymmetric.toml`` (asymmetric time-varying bounds),
``user_barrier.toml`` (a user integrand in (s3_2)) and ``four_link.toml`` (redundant arm) are each run
through ``simulate``, ``export-c`` (the C library against its ``casadi.Function``), ``reproduce``,
``tmax`` and the design claims of ``verify``.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fxtsym import codegen, config
from fxtsym.cli import main
from fxtsym.laws.controllers import build_controller

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: the planar arms; the URDF robots (each build takes seconds of adam and gcc) have their own file,
#: tests/test_ur5_example.py, which runs every command once on shared builds
FILES = sorted(p.name for p in EXAMPLES.glob("*.toml") if "urdf" not in config.read_toml(p).get("plant", {}))


def test_every_example_is_a_valid_scenario_and_the_set_covers_the_issue():
    scs = {f: config.load(EXAMPLES / f) for f in FILES}
    assert any(s.n == 3 and s.constraints.asymmetric for s in scs.values())  # 3-link, asymmetric bounds
    assert any(not s.barrier.is_paper for s in scs.values())  # a user barrier
    assert any(s.n > 3 for s in scs.values())  # a redundant arm


@pytest.mark.parametrize("name", FILES)
def test_simulate_keeps_the_state_inside_the_bounds(name, tmp_path):
    sc = config.load(EXAMPLES / name)
    t_final = f"{200 * sc.sim.dt:g}"
    for ctrl in ("fxt", "tviblf-nn"):
        assert main(["simulate", "--controller", ctrl, "--config", str(EXAMPLES / name), "--t-final", t_final,
                     "--out", str(tmp_path)]) == 0
        s = json.loads((tmp_path / f"{ctrl}.json").read_text())
        assert s["min_margin"] > 0 and not s["left_constraints"]
        assert len(s["rmse"]) == sc.m


@pytest.mark.parametrize("name", FILES)
def test_export_c_equals_the_casadi_function(name, tmp_path):
    """The exported C (built with the strict flags) against the symbolic step at random states."""
    if not codegen.compiler_available():
        pytest.skip("no C compiler")
    sc = config.load(EXAMPLES / name)
    assert main(["export-c", "--controller", "fxt-nn", "--config", str(EXAMPLES / name), "--out",
                 str(tmp_path / "exp"), "--build"]) == 0
    ctrl = build_controller("fxt-nn", sc)
    ext = codegen.external_controller("fxt-nn", sc, tmp_path / "ext", controller=ctrl)
    rng = np.random.default_rng(5)
    x0 = ctrl.initial_state()
    n, m = ctrl.n, ctrl.m
    for _ in range(20):
        q = x0[:n] + rng.normal(0, 0.02, n)
        dq = rng.normal(0, 0.2, n)
        xa = x0[2 * n:2 * n + 2 * m] + rng.normal(0, 0.01, 2 * m)
        W = rng.normal(0, 0.1, ctrl.n_W)
        args = dict(t=rng.uniform(0, 5), q=q, dq=dq, fe=rng.normal(0, 1, m), xa=xa, W=W)
        a, b = ctrl.step(**args), ext(**args)
        for k in ("tau", "dxa", "dW", "lower", "upper"):
            va, vb = np.asarray(a[k]).ravel(), np.asarray(b[k]).ravel()
            assert np.all(np.isfinite(va)) and np.allclose(va, vb, rtol=1e-12, atol=1e-12 * (1 + np.abs(va).max()))


@pytest.mark.parametrize("name", FILES)
def test_reproduce_runs_every_registered_controller(name, tmp_path):
    sc = config.load(EXAMPLES / name)
    assert main(["reproduce", "--config", str(EXAMPLES / name), "--t-final", f"{100 * sc.sim.dt:g}",
                 "--no-variants", "--quiet", "--out", str(tmp_path)]) == 0
    runs = json.loads((tmp_path / "reproduce.json").read_text())["runs"]
    from fxtsym.laws.registry import names

    CONTROLLERS = names()

    assert set(runs) == set(CONTROLLERS)
    assert all(len(r["rmse"]) == sc.m for r in runs.values())


@pytest.mark.parametrize("name", FILES)
def test_tmax_reports_whether_lambda_max_is_certified(name, tmp_path):
    assert main(["tmax", "--config", str(EXAMPLES / name), "--json", str(tmp_path / "t.json"),
                 "--report", str(tmp_path / "t.md")]) == 0
    assert f"Source: {EXAMPLES / name}" in (tmp_path / "t.md").read_text()
    d = json.loads((tmp_path / "t.json").read_text())
    status = d["lambda_max_Mx"]["status"]
    assert status in ("certified", "sampled, not certified", "unbounded")
    assert d["certified"] == (status == "certified")
    if not d["certified"]:  # a sampled maximum is never presented as a bound
        assert "NOT CERTIFIED" in (tmp_path / "t.md").read_text()


@pytest.mark.parametrize("name", FILES)
def test_verify_design_claims_pass_for_the_example(name, tmp_path):
    """``fxtsym verify --config`` on the example: its barrier, stabilising function and arm (design claims)."""
    js = tmp_path / "d.json"
    assert main(["verify", "--config", str(EXAMPLES / name), "--only", "design", "--samples", "400", "--quiet",
                 "--report", str(tmp_path / "d.md"), "--json", str(js)]) == 0
    rows = json.loads(js.read_text())["design"]
    # the user barrier breaks the Lemma-2-type bound V1 <= c z1^2 g for every finite c (a finding, see tmax)
    fails = {"design.barrier.lemma2_upper"} if name == "user_barrier.toml" else set()
    assert len(rows) == 12 and {r["id"] for r in rows if r["status"] != "pass"} == fails, \
        [(r["id"], r["status"]) for r in rows]
