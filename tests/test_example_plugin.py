"""The example plugin ``examples/plugins/fxt_smc.py`` (issue 18, item 8), as a researcher uses it: through
``verify --certify``, ``simulate``, ``export-c --build`` (the generated C holds its sliding-mode term), a
2-worker campaign and a Dask campaign, each naming it by ``--plugin`` only."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fxtsym import codegen
from fxtsym.cli import main

PLUGIN = Path(__file__).resolve().parents[1] / "examples" / "plugins" / "fxt_smc.py"
CAMPAIGN = ('[campaign]\nname = "smc"\ncontrollers = ["fxt-smc"]\n[run]\nt_final = 0.3\nlyapunov = false\n'
            '[axes]\n"gains.k1[0]" = [5.0, 9.0]\n')


@pytest.fixture(scope="module")
def plugin(isolated_registries):
    import fxtsym

    return fxtsym.load_plugin(str(PLUGIN))


def test_the_example_registers_one_law_one_claim_and_one_barrier(plugin):
    kinds = sorted({r.split(":")[0] for r in plugin.registered})
    assert {"law", "claim", "barrier"} <= set(kinds)
    assert "law:fxt-smc" in plugin.registered and "claim:fxt_smc.dissipation" in plugin.registered


def test_verify_certify_proves_the_example_claim(tmp_path, plugin):
    """(dissipation) ``z2 sat(z2) >= 0``: sampled pass and certified on its box."""
    out = tmp_path / "d.json"
    assert main(["verify", "--plugin", str(PLUGIN), "--only", "fxt_smc.dissipation", "--certify", "--samples", "2000",
                 "--report", str(tmp_path / "d.md"), "--json", str(out), "--quiet"]) == 0
    doc = json.loads(out.read_text())
    (row,) = [c for c in doc["claims"] if c["id"] == "fxt_smc.dissipation"]
    assert row["status"] == "pass"
    assert row["certificate"]["status"] == "certified"


def test_verify_refutes_a_planted_error_in_the_example_claim(plugin):
    """The check can fail: ``-z2 sat(z2)`` in place of the printed form is a fail with a counterexample."""
    import sympy as sp

    from fxtsym.claims import all_claims
    from fxtsym.verify import Context

    (c,) = [c for c in all_claims() if c.id == "fxt_smc.dissipation"]
    z = sp.Symbol("z2", real=True)
    r = c.check(-z * z / sp.sqrt(z**2 + sp.Rational(1, 400)), Context(samples=200, seed=1))
    assert r.status == "fail" and r.counterexample


def test_simulate_export_and_the_c_holds_the_term(tmp_path, plugin):
    """The exported C equals the plugin law's step, which differs from the paper's fxt by ``-K_S sat(z2)``."""
    import fxtsym

    assert main(["simulate", "--plugin", str(PLUGIN), "--controller", "fxt-smc", "--t-final", "0.5",
                 "--out", str(tmp_path / "sim")]) == 0
    if not codegen.compiler_available():
        pytest.skip("no C compiler")
    assert main(["export-c", "--plugin", str(PLUGIN), "--controller", "fxt-smc", "--out", str(tmp_path / "exp"),
                 "--build"]) == 0
    assert (tmp_path / "exp" / "libfxtsym_fxt_smc.a").is_file()
    sc = fxtsym.paper_scenario()
    smc, fxt = fxtsym.build_controller("fxt-smc", sc), fxtsym.build_controller("fxt", sc)
    ext = codegen.external_controller("fxt-smc", sc, tmp_path / "ext", controller=smc)
    mod = __import__(plugin.name)
    rng = np.random.default_rng(2)
    for _ in range(10):
        args = dict(t=rng.uniform(0, 5), q=np.array([0.3, 1.9]) + rng.normal(0, 0.03, 2), dq=rng.normal(0, 0.3, 2),
                    fe=rng.normal(0, 1, 2), xa=rng.normal(0, 0.01, 4), W=np.zeros(0))
        a, b, c = ext(**args), smc.step(**args), fxt.step(**args)
        assert np.allclose(np.asarray(a["tau"]).ravel(), np.asarray(b["tau"]).ravel(), rtol=1e-12, atol=1e-10)
        z2 = np.asarray(c["z2"]).ravel()
        du = -mod.K_S * z2 / np.sqrt(z2**2 + mod.W_S**2)
        assert np.allclose(np.asarray(b["u"]).ravel() - np.asarray(c["u"]).ravel(), du, rtol=1e-12, atol=1e-12)


def test_pool_and_dask_campaigns_load_the_plugin_in_their_workers(tmp_path, plugin):
    distributed = pytest.importorskip("distributed")
    (tmp_path / "c.toml").write_text(CAMPAIGN)
    assert main(["campaign", str(tmp_path / "c.toml"), "--plugin", str(PLUGIN), "--workers", "2",
                 "--out", str(tmp_path / "pool"), "--quiet", "--no-figures"]) == 0
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert main(["campaign", str(tmp_path / "c.toml"), "--plugin", str(PLUGIN), "--scheduler",
                     cluster.scheduler_address, "--out", str(tmp_path / "dask"), "--quiet", "--no-figures"]) == 0

    def recs(d):
        return [{k: v for k, v in json.loads(x).items() if k != "wall_s"}
                for x in (tmp_path / d / "runs.jsonl").read_text().splitlines()]

    pool, dask = recs("pool"), recs("dask")
    assert [r["status"] for r in pool] == ["ok", "ok"] and pool == dask


def test_design_applies_to_the_example_law_and_not_to_a_law_without_a_bound(plugin):
    """``design`` where its bound applies: the example declares Theorem 1's bound (its claim shows the term is
    dissipative); a law registered with ``bound=False`` is refused by name."""
    import fxtsym
    from fxtsym.tuning import DesignTargets, design_controllers

    assert "fxt-smc" in design_controllers()
    assert not DesignTargets(t_max=10.0, controller="fxt-smc").problems()  # constructing it validates too

    @fxtsym.law("smc-unbounded", bound=False)
    def unbounded(b):
        return fxtsym.LawTerms(u=b.feedback())

    assert "smc-unbounded" not in design_controllers()
    with pytest.raises(fxtsym.ConfigError, match=r"--controller must be one of .*got 'smc-unbounded'"):
        DesignTargets(t_max=10.0, controller="smc-unbounded")


def test_reproduce_runs_the_plugin_law_beside_the_paper_s(tmp_path, plugin):
    """``reproduce`` runs every registered law: the plugin's row has no published value ("—")."""
    assert main(["reproduce", "--plugin", str(PLUGIN), "--no-variants", "--t-final", "0.1", "--quiet",
                 "--out", str(tmp_path)]) == 0
    runs = json.loads((tmp_path / "reproduce.json").read_text())["runs"]
    assert "fxt-smc" in runs and "fxt" in runs
    row = [ln for ln in (tmp_path / "table2.md").read_text().splitlines() if ln.startswith("| FxTTVIBLF+SMC | 1 |")]
    assert row and "| — | — |" in row[0]
