"""The plugin API (issue 18): a user's law written outside the repository, loaded by ``--plugin``, by a
scenario's ``[plugins]`` table, by a campaign (its pool workers load the same plugin) and by the entry-point
group of an installed distribution; the caches key on the plugin's source; bad plugins are refused by name."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import fxtsym
from fxtsym.cli import main

LAW = textwrap.dedent('''
    import fxtsym

    K = {K}

    @fxtsym.law("{name}", title="FxT+SMC test", kind="model")
    def law(b):
        return fxtsym.LawTerms(u=b.model_compensation() + b.feedback() - K * b.smooth_sign(b.z2, 0.05))
''')


def _plugin(path: Path, name: str, K: float = 2.0) -> Path:
    path.write_text(LAW.format(K=K, name=name))
    return path


def _cli(args, cwd, env=None):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "fxtsym.cli", *map(str, args)], cwd=cwd, env=e,
                          capture_output=True, text=True, timeout=600)


pytestmark = pytest.mark.usefixtures("isolated_registries")


def test_plugin_law_equals_the_paper_law_plus_its_term(tmp_path):
    """(s3_14) + ``-K sat(z2)``: the plugin's step differs from the paper's fxt by exactly ``J^T (-K sat(z2))``."""
    _plugin(tmp_path / "smc_eq.py", "smc-eq", K=3.0)
    fxtsym.load_plugin(str(tmp_path / "smc_eq.py"))
    assert "smc-eq" in fxtsym.controller_names()
    sc = fxtsym.paper_scenario()
    a, b = fxtsym.build_controller("fxt", sc), fxtsym.build_controller("smc-eq", sc)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = np.array([0.3, 1.9]) + rng.normal(0, 0.05, 2)
        args = dict(t=0.7, q=q, dq=rng.normal(0, 0.3, 2), fe=rng.normal(0, 1, 2), xa=rng.normal(0, 0.02, 4),
                    W=np.zeros(0))
        oa, ob = a.step(**args), b.step(**args)
        z2 = np.asarray(oa["z2"]).ravel()
        assert np.allclose(np.asarray(ob["z2"]).ravel(), z2, rtol=0, atol=1e-15)
        du = -3.0 * z2 / np.sqrt(z2**2 + 0.05**2)
        assert np.allclose(np.asarray(ob["u"]).ravel() - np.asarray(oa["u"]).ravel(), du, rtol=1e-12, atol=1e-12)


def test_plugin_law_runs_through_simulate_help_and_a_pool_campaign(tmp_path):
    """The registry is live: ``--help`` lists the law, ``simulate`` and a 2-worker campaign run it."""
    _plugin(tmp_path / "smc_cli.py", "smc-cli")
    r = _cli(["--plugin", "smc_cli.py", "--help"], tmp_path)
    assert r.returncode == 0 and "smc-cli" in r.stdout and "FxT+SMC test" in r.stdout
    r = _cli(["simulate", "--plugin", "smc_cli.py", "--controller", "smc-cli", "--t-final", "0.3", "--out", "o"],
             tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "o" / "smc-cli.json").read_text())["controller"] == "smc-cli"
    (tmp_path / "c.toml").write_text('[campaign]\nname = "p"\ncontrollers = ["smc-cli"]\n[run]\nt_final = 0.3\n'
                                     'lyapunov = false\n[axes]\n"gains.k1[0]" = [5.0, 9.0]\n')
    r = _cli(["campaign", "c.toml", "--plugin", "smc_cli.py", "--workers", "2", "--out", "camp", "--quiet",
              "--no-figures"], tmp_path)
    assert r.returncode == 0, r.stderr
    recs = [json.loads(x) for x in (tmp_path / "camp" / "runs.jsonl").read_text().splitlines()]
    assert [x["status"] for x in recs] == ["ok", "ok"] and {x["controller"] for x in recs} == {"smc-cli"}


def test_scenario_plugins_table_is_relative_to_its_file_and_reaches_campaign_workers(tmp_path):
    """``[plugins] modules`` of a base scenario in another directory: a campaign's workers find the plugin."""
    (tmp_path / "lib").mkdir()
    (tmp_path / "scn").mkdir()
    _plugin(tmp_path / "lib" / "smc_rel.py", "smc-rel")
    (tmp_path / "scn" / "s.toml").write_text('[plugins]\nmodules = ["../lib/smc_rel.py"]\n[sim]\nt_final = 0.3\n')
    (tmp_path / "c.toml").write_text('[campaign]\nname = "r"\nbase = "scn/s.toml"\ncontrollers = ["smc-rel", "fxt"]\n'
                                     '[run]\nlyapunov = false\n[axes]\n"gains.k4" = [1.0]\n')
    r = _cli(["campaign", "c.toml", "--workers", "2", "--out", "camp", "--quiet", "--no-figures"], tmp_path)
    assert r.returncode == 0, r.stderr
    recs = [json.loads(x) for x in (tmp_path / "camp" / "runs.jsonl").read_text().splitlines()]
    assert sorted(x["controller"] for x in recs) == ["fxt", "smc-rel"] and all(x["status"] == "ok" for x in recs)
    sc = fxtsym.load(tmp_path / "scn" / "s.toml")
    assert sc.plugins.modules == (str((tmp_path / "lib" / "smc_rel.py").resolve()),)


def test_simulator_cache_key_covers_the_plugin_source(tmp_path):
    """Issue 18's cache bug: change one constant of the plugin, the same run gives the new law's max|u|; restore
    it, the old value comes back (from the cache, whose entries now differ by the plugin's hash)."""
    env = {"FXTSYM_CACHE_DIR": str(tmp_path / "cache")}
    plug = tmp_path / "smc_cache.py"

    def max_u(K, out):
        _plugin(plug, "smc-cache", K=K)
        r = _cli(["simulate", "--plugin", plug, "--controller", "smc-cache", "--t-final", "0.3", "--out", out],
                 tmp_path, env)
        assert r.returncode == 0, r.stderr
        return json.loads((tmp_path / out / "smc-cache.json").read_text())["max_abs_u"]

    a, b, c = max_u(2.0, "a"), max_u(60.0, "b"), max_u(2.0, "c")
    assert a != b and a == c
    assert len(list((tmp_path / "cache" / "sim").iterdir())) >= 2  # one entry per plugin source


def test_entry_point_plugin_of_an_installed_distribution_is_loaded_without_naming_it(tmp_path):
    """The entry-point group ``fxtsym.plugins``: a distribution on the path brings its law to every command."""
    site = tmp_path / "site"
    (site / "labplug-0.1.dist-info").mkdir(parents=True)
    (site / "labplug-0.1.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: labplug\nVersion: 0.1\n")
    (site / "labplug-0.1.dist-info" / "entry_points.txt").write_text("[fxtsym.plugins]\nlab = labplug\n")
    _plugin(site / "labplug.py", "lab-smc")
    env = {"PYTHONPATH": str(site)}
    r = _cli(["--help"], tmp_path, env)
    assert r.returncode == 0 and "lab-smc" in r.stdout and "labplug" in r.stdout
    r = _cli(["simulate", "--controller", "lab-smc", "--t-final", "0.2", "--out", "o"], tmp_path, env)
    assert r.returncode == 0, r.stderr
    r = _cli(["--help"], tmp_path, dict(env, FXTSYM_ENTRY_POINTS="0"))
    assert "lab-smc" not in r.stdout and "fxt-nn" not in r.stdout  # a bare engine: no plugin at all



def test_entry_point_index_sees_a_distribution_installed_or_removed_after_it_was_cached(tmp_path):
    """The entry points are kept in the cache under the ``sys.path`` directories' times: a distribution
    installed after the index was written is found by the next command, one removed is not loaded."""
    site, env = tmp_path / "site", {"FXTSYM_CACHE_DIR": str(tmp_path / "cache")}
    env["PYTHONPATH"] = str(site)
    site.mkdir()
    r = _cli(["--help"], tmp_path, env)
    assert r.returncode == 0 and "lab-late" not in r.stdout
    assert list((tmp_path / "cache" / "entry-points").glob("*.json"))  # the index was written
    (site / "labplug-0.2.dist-info").mkdir()
    (site / "labplug-0.2.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: labplug\nVersion: 0.2\n")
    (site / "labplug-0.2.dist-info" / "entry_points.txt").write_text("[fxtsym.plugins]\nlate = labplug_late\n")
    _plugin(site / "labplug_late.py", "lab-late")
    r = _cli(["--help"], tmp_path, env)
    assert r.returncode == 0 and "lab-late" in r.stdout, r.stderr
    # an in-place edit of entry_points.txt (setup.py develop, by hand) leaves site/'s own time as it was
    _plugin(site / "labplug_edit.py", "lab-edited")
    before = os.stat(site).st_mtime_ns
    ep = site / "labplug-0.2.dist-info" / "entry_points.txt"
    ep.write_text("[fxtsym.plugins]\nlate = labplug_edit\n")
    os.utime(ep, ns=(ep.stat().st_atime_ns, ep.stat().st_mtime_ns + 10**9))
    os.utime(site, ns=(before, before))
    r = _cli(["--help"], tmp_path, env)
    assert r.returncode == 0 and "lab-edited" in r.stdout and "lab-late " not in r.stdout, r.stdout
    import shutil

    shutil.rmtree(site / "labplug-0.2.dist-info")
    r = _cli(["--help"], tmp_path, env)
    assert r.returncode == 0 and "lab-late" not in r.stdout, r.stderr


BAD = {
    "import": ("import fxtsym\nx = 1\nraise RuntimeError('lab setup missing')\n", "bad_import.py:3",
               "RuntimeError: lab setup missing"),
    "twice": ("import fxtsym\n@fxtsym.law('fxt')\ndef f(b):\n    return fxtsym.LawTerms(u=b.feedback())\n",
              "law 'fxt' is registered twice", "derivations/fxtsym_fxttviblf/laws.py"),
    "shape": ("import fxtsym\n@fxtsym.law('bad-shape')\ndef f(b):\n    return fxtsym.LawTerms(u=b.feedback()[0])\n",
              "u must have shape (2, 1)", "bad_shape.py:2"),
    "raises": ("import fxtsym\n@fxtsym.law('bad-raises')\ndef f(b):\n    return fxtsym.LawTerms(u=b.no_such)\n",
               "bad_raises.py:4", "AttributeError"),
    "returns": ("import fxtsym\n@fxtsym.law('bad-returns')\ndef f(b):\n    return b.feedback()\n",
                "must return fxtsym.LawTerms", "bad_returns.py:2"),
    "stray": ("import casadi as ca\nimport fxtsym\n@fxtsym.law('bad-stray')\ndef f(b):\n"
              "    return fxtsym.LawTerms(u=b.feedback() + ca.SX.sym('kx'))\n", "not inputs of the step: kx",
              "bad_stray.py:3"),
    "name": ("import fxtsym\n@fxtsym.law('9 lives')\ndef f(b):\n    return fxtsym.LawTerms(u=b.feedback())\n",
             "law name must start with a letter", "bad_name.py"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_plugin_is_refused_with_exit_2_naming_file_and_condition(tmp_path, case):
    text, *needles = BAD[case]
    f = tmp_path / f"bad_{case}.py"
    f.write_text(text)
    ctrl = {"shape": "bad-shape", "raises": "bad-raises", "returns": "bad-returns", "stray": "bad-stray"}.get(case, "fxt")
    r = _cli(["simulate", "--plugin", f.name, "--controller", ctrl, "--t-final", "0.2", "--out", "o"], tmp_path)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1
    for n in needles:
        assert n in r.stderr, r.stderr
    # nothing written (the output directory's lock file aside, issue 22)
    assert [p.name for p in (tmp_path / "o").glob("*") if p.name != ".fxtsym.lock"] == []


def test_missing_plugin_and_bad_plugins_table_are_named(tmp_path):
    """A plugin that does not exist (``--plugin``, a scenario's and a campaign's table) is named with its origin."""
    assert main(["tmax", "--plugin", str(tmp_path / "nope.py"), "--no-sim"]) == 2
    (tmp_path / "s.toml").write_text('[plugins]\nmodules = ["missing_lab_plugin_xyz"]\n')
    with pytest.raises(fxtsym.PluginError, match=r"s\.toml.*missing_lab_plugin_xyz.*not importable"):
        fxtsym.load(tmp_path / "s.toml")
    (tmp_path / "t.toml").write_text('[plugins]\nmodules = "one.py"\n')
    with pytest.raises(fxtsym.ConfigError, match=r"\[plugins\] modules must be a list"):
        fxtsym.load(tmp_path / "t.toml")


SCRIPT = textwrap.dedent('''
    import json, sys
    import fxtsym

    K = {K}

    @fxtsym.law("script-smc", kind="model")
    def law(b):
        return fxtsym.LawTerms(u=b.model_compensation() + b.feedback() - K * b.smooth_sign(b.z2, 0.05))

    r = fxtsym.simulate(fxtsym.paper_scenario(), "script-smc", t_final=0.3)
    print(json.dumps(r.summary()["max_abs_u"]))
''')


def test_cache_key_covers_a_law_registered_by_a_script_not_a_plugin(tmp_path):
    """A law registered in a user's script (no plugin at all): the disk cache keys on the file defining it."""
    env = dict(os.environ, FXTSYM_CACHE_DIR=str(tmp_path / "cache"))
    script = tmp_path / "run.py"

    def max_u(K):
        script.write_text(SCRIPT.format(K=K))
        r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=300)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout.strip().splitlines()[-1])

    a, b = max_u(2.0), max_u(60.0)
    assert a != b and b > a


GAIN_LAWS = textwrap.dedent('''
    import fxtsym

    @fxtsym.law("uses-k4", kind="model", fixed_time=False)
    def uses_k4(b):  # a model law that takes an NN gain of the blocks: k4 is live for it
        return fxtsym.LawTerms(u=b.model_compensation() + b.feedback() - b.gains["k4"] * b.z2)

    @fxtsym.law("reads-scenario", kind="model")
    def reads_scenario(b):  # k1 from the scenario, not from the blocks: a sweep of k1 must rebuild, not reuse
        return fxtsym.LawTerms(u=b.model_compensation() - b.fe - b.gain * b.z1
                               - float(b.scenario.gains.k1[0]) * b.z2)
''')


@pytest.fixture(scope="module")
def gain_laws(tmp_path_factory):
    f = tmp_path_factory.mktemp("gain_laws") / "gl.py"
    f.write_text(GAIN_LAWS)
    return fxtsym.load_plugin(str(f))


@pytest.mark.parametrize("law, path", [("uses-k4", "gains.k4"), ("reads-scenario", "gains.k1[0]")])
def test_campaign_sweep_of_a_gain_a_plugin_law_reads_gives_the_direct_runs(tmp_path, gain_laws, law, path):
    """A swept gain is an input of the compiled loop only where it reaches the law (CasADi dependency); else
    the runs are rebuilt per value. Either way every record equals the direct ``simulate`` of its scenario."""
    from dataclasses import replace

    from fxtsym.campaign import run_campaign, spec_from_dict

    values = [1.0, 40.0] if path == "gains.k4" else [5.0, 40.0]
    spec = spec_from_dict({"campaign": {"name": "g", "controllers": [law]}, "run": {"t_final": 0.3, "lyapunov": False},
                           "axes": {path: values}})
    res = run_campaign(spec, tmp_path / "out", workers=0, quiet=True, figures=False)
    got = [r["max_abs_u"] for r in res.records]
    sc = fxtsym.paper_scenario()
    want = []
    for v in values:
        g = replace(sc.gains, k4=v) if path == "gains.k4" else replace(sc.gains, k1=(v, sc.gains.k1[1]))
        want.append(fxtsym.simulate(replace(sc, gains=g), law, t_final=0.3).summary()["max_abs_u"])
    assert got[0] != got[1]
    assert np.allclose(got, want, rtol=1e-9)


def test_a_plugin_that_failed_to_load_leaves_nothing_registered_and_loads_once_fixed(tmp_path):
    f = tmp_path / "half.py"
    body = "import fxtsym\n@fxtsym.law('half-law')\ndef f(b):\n    return fxtsym.LawTerms(u=b.feedback())\n"
    f.write_text(body + "raise RuntimeError('not yet')\n")
    with pytest.raises(fxtsym.PluginError, match=r"half\.py:5: RuntimeError: not yet"):
        fxtsym.load_plugin(str(f))
    assert "half-law" not in fxtsym.controller_names()
    f.write_text(body)
    assert fxtsym.load_plugin(str(f)).registered == ["law:half-law"]
    assert "half-law" in fxtsym.controller_names()
