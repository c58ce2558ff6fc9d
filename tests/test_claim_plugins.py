"""Claims from a user's plugin (issue 18): a plugin file written outside the repository registers claims with
``fxtsym.claim`` / ``fxtsym.certificate`` (the public API only); ``fxtsym verify --plugin FILE`` checks and
certifies them beside the paper's, and says which plugin each comes from; a duplicate id or a plugin that does
not import exits 2 naming the file; the paper's claim modules are declared lazily, so the commands that check no
claim never import them; without the installed plugins (``FXTSYM_ENTRY_POINTS=0``) ``verify`` runs the design
claims alone."""
from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import fxtsym
from fxtsym import plugins
from fxtsym.claims import _registry, all_claims
from fxtsym.cli import main

#: a user's claims: one true inequality with a certificate domain, one expansion with a planted error
MYLAB = textwrap.dedent('''
    """A user's claims, outside the repository, through the public API only."""
    import numpy as np

    import fxtsym

    X, Y = fxtsym.coord("x"), fxtsym.coord("y")
    BOX = ((X, -3.0, 3.0), (Y, -3.0, 3.0))


    def printed_margin():
        return X**2 + Y**2 + 1, 2 * X * Y


    @fxtsym.claim("mylab.margin", section="1", summary="x^2 + y^2 + 1 > 2 x y", latex=r"x^2+y^2+1>2xy",
                  printed=printed_margin)
    def check_margin(printed, ctx):
        lhs, rhs = printed
        x, y = ctx.rng.uniform(-3, 3, ctx.samples), ctx.rng.uniform(-3, 3, ctx.samples)
        gap = fxtsym.lambdify([X, Y], lhs - rhs)(x, y)
        i = int(np.argmin(gap))
        if gap[i] > 0:
            return fxtsym.Result("pass", f"sampled {ctx.samples}")
        return fxtsym.Result("fail", f"sampled {ctx.samples}", float(-gap[i]), None, {"x": x[i], "y": y[i]})


    @fxtsym.certificate("mylab.margin")
    def certify_margin(printed):
        lhs, rhs = printed
        return fxtsym.Problem("x^2 + y^2 + 1 > 2 x y", fxtsym.Domain("|x|, |y| <= 3", BOX), rhs - lhs, kind="lt")


    def printed_square():
        return X**2 + X * Y + Y**2  # planted error: (x + y)^2 without the factor 2 of x y


    @fxtsym.claim("mylab.square", section="1", summary="(x + y)^2 expanded", latex=r"(x+y)^2=x^2+2xy+y^2",
                  printed=printed_square)
    def check_square(printed, ctx):
        s = {"x": ctx.rng.uniform(-3, 3, ctx.samples), "y": ctx.rng.uniform(-3, 3, ctx.samples)}
        got = fxtsym.lambdify([X, Y], printed)(s["x"], s["y"])
        return fxtsym.result_from_compare(fxtsym.compare(got, (s["x"] + s["y"]) ** 2, s, scale=1.0),
                                          f"sampled {ctx.samples}", corrected="x^2 + 2 x y + y^2")


    @fxtsym.certificate("mylab.square")
    def certify_square(printed):
        return fxtsym.Problem("(x + y)^2 as printed", fxtsym.Domain("|x|, |y| <= 3", BOX), printed - (X + Y) ** 2,
                              kind="eq", tol=1e-9)
''')

#: a plugin re-registering one of the paper's ids
DUPLICATE = textwrap.dedent('''
    import fxtsym


    @fxtsym.claim("s3_7", section="III", latex="omega", printed=0)
    def my_s3_7(printed, ctx):
        return fxtsym.Result("pass", "mine")
''')


@pytest.fixture
def isolated():
    """Restore the claim registry and the loaded plugins after the test: a plugin loaded in this process
    (``main([...])`` in-process) must not leave its claims in the catalogue of the next test."""
    # the paper's claim modules imported before the snapshot: restored, its claims stay registered (a module
    # is imported once per process), and a duplicate of one of its ids is refused when the plugin loads
    all_claims()
    reg = _registry.REGISTRY
    saved = (dict(reg._entries), dict(reg._specs), [dataclasses.replace(p) for p in _registry._PENDING],
             dict(plugins._LOADED), set(sys.modules))
    yield
    reg._entries.clear()
    reg._entries.update(saved[0])
    reg._specs.clear()
    reg._specs.update(saved[1])
    _registry._PENDING[:] = saved[2]
    plugins._LOADED.clear()
    plugins._LOADED.update(saved[3])
    for name in set(sys.modules) - saved[4]:
        if name.startswith(("fxtsym_plugin_", "fxtsym_claims_")):
            del sys.modules[name]


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _console() -> list:
    exe = Path(sys.executable).with_name("fxtsym")
    if not exe.is_file():
        pytest.skip("the fxtsym console script is not installed beside this Python")
    return [str(exe)]


def _run(cmd, cwd, **env):
    return subprocess.run(cmd, cwd=cwd, env=dict(os.environ, **env), capture_output=True, text=True, timeout=300)


def test_a_plugins_claims_are_checked_certified_and_attributed_in_process(tmp_path, isolated, capsys):
    plugin = _write(tmp_path, "mylab.py", MYLAB)
    js, md = tmp_path / "v.json", tmp_path / "d.md"
    rc = main(["verify", "--plugin", str(plugin), "--only", "mylab", "eq1", "--samples", "500", "--certify",
               "--budget", "20", "--quiet", "--json", str(js), "--report", str(md)])
    assert rc == 0, capsys.readouterr().err
    rows = {r["id"]: r for r in json.loads(js.read_text())["claims"]}
    name = plugins.load(str(plugin)).name  # already loaded: the same plugin
    assert [(i, r["plugin"]) for i, r in rows.items()] == [("eq1", "fxtsym_fxttviblf"), ("mylab.margin", name),
                                                           ("mylab.square", name)]
    assert rows["mylab.margin"]["status"] == "pass" and rows["mylab.margin"]["certificate"]["status"] == "certified"
    bad = rows["mylab.square"]
    assert bad["status"] == "fail" and bad["corrected"] == "x^2 + 2 x y + y^2"
    assert set(bad["counterexample"]) >= {"x", "y"} and bad["max_rel_error"] > 0.1
    assert bad["certificate"]["status"] == "refuted" and bad["certificate"]["counterexample"]
    text = md.read_text()
    assert text.startswith("# Claims of the plugins, checked")
    assert f"--plugin {plugin}" in text and f"(by plugin: `fxtsym_fxttviblf` 1, `{name}` 2)" in text
    assert "| id | plugin | section |" in text and f"| `mylab.square` | `{name}` | 1 |" in text
    assert {"claim:mylab.margin", "certificate:mylab.margin", "claim:mylab.square"} <= set(
        plugins.load(str(plugin)).registered)


def test_a_plugins_planted_error_fails_through_the_console_script(tmp_path):
    plugin = _write(tmp_path, "mylab.py", MYLAB)
    out = _run(_console() + ["verify", "--plugin", "mylab.py", "--only", "mylab.square", "--samples", "500",
                             "--json", "v.json", "--report", "d.md"], tmp_path)
    assert out.returncode == 0, out.stderr
    doc = json.loads((tmp_path / "v.json").read_text())
    (row,) = doc["claims"]
    assert row["id"] == "mylab.square" and row["status"] == "fail" and row["counterexample"]["x"] is not None
    assert "plugin" not in row  # one plugin: the report of a single plugin, no plugin column
    assert (tmp_path / "d.md").read_text().startswith("# Claims of plugin `fxtsym_plugin_mylab_")
    assert "Traceback" not in out.stderr


def test_a_duplicate_of_a_paper_id_exits_2_naming_the_plugin_file_and_the_id(tmp_path, isolated, capsys):
    plugin = _write(tmp_path, "dup.py", DUPLICATE)
    rc = main(["verify", "--plugin", str(plugin), "--only", "s3_7", "--samples", "100", "--report",
               str(tmp_path / "d.md")])
    err = capsys.readouterr().err
    assert rc == 2
    assert "'s3_7' is registered twice" in err and f"{plugin}:5" in err and "tviblf.py" in err
    assert "Traceback" not in err and not (tmp_path / "d.md").exists()
    assert [c.id for c in all_claims()].count("s3_7") == 1  # refused: the paper's s3_7 is the one left


def test_a_duplicate_registered_before_the_paper_loads_its_claims_is_refused_too(tmp_path):
    """In a fresh process the user's plugin registers first and the paper's claim modules are imported when the
    catalogue is built: the duplicate is found there, before any check, and names both files."""
    _write(tmp_path, "dup.py", DUPLICATE)
    out = _run(_console() + ["verify", "--plugin", "dup.py", "--only", "s3_7", "--samples", "100", "--report",
                             "d.md"], tmp_path)
    assert out.returncode == 2
    assert "'s3_7' is registered twice" in out.stderr and f"{tmp_path / 'dup.py'}:5" in out.stderr
    assert "tviblf.py" in out.stderr and "Traceback" not in out.stderr
    assert not (tmp_path / "d.md").exists()


def test_a_plugin_that_fails_to_import_exits_2_naming_file_and_line(tmp_path, isolated, capsys):
    plugin = _write(tmp_path, "broken.py", "import fxtsym\n\nX = 1\nraise RuntimeError('broken on purpose')\n")
    rc = main(["verify", "--plugin", str(plugin), "--samples", "100", "--report", str(tmp_path / "d.md")])
    err = capsys.readouterr().err
    assert rc == 2 and f"{plugin}:4" in err and "RuntimeError: broken on purpose" in err
    assert "Traceback" not in err and not (tmp_path / "d.md").exists()


def test_a_lazy_claim_module_that_fails_exits_2_naming_file_and_line(tmp_path, isolated, capsys):
    _write(tmp_path, "bad_claims.py", "import fxtsym\n\n\n1 / 0\n")
    plugin = _write(tmp_path, "lazy.py", 'import fxtsym\n\nfxtsym.claim_modules("bad_claims.py")\n')
    rc = main(["verify", "--plugin", str(plugin), "--samples", "100", "--report", str(tmp_path / "d.md")])
    err = capsys.readouterr().err
    assert rc == 2 and f"{tmp_path / 'bad_claims.py'}:4" in err and "ZeroDivisionError" in err
    assert f"declared at {plugin}:3" in err and "Traceback" not in err


def test_claim_modules_are_imported_when_the_catalogue_is_built_and_attributed_to_their_plugin(tmp_path, isolated):
    _write(tmp_path, "lazy_claims.py", textwrap.dedent('''
        import fxtsym


        @fxtsym.claim("mylab.lazy", section="1", latex="1 = 1", printed=1)
        def check_lazy(printed, ctx):
            return fxtsym.Result("pass" if printed == 1 else "fail", "exact")
    '''))
    p = fxtsym.load_plugin(str(_write(tmp_path, "lazy.py", 'import fxtsym\n\nfxtsym.claim_modules("lazy_claims.py")\n')))
    assert "mylab.lazy" not in _registry.REGISTRY._entries  # declared, not imported
    (c,) = [c for c in all_claims() if c.id == "mylab.lazy"]
    assert c.plugin == p.name and "claim:mylab.lazy" in p.registered
    assert c.run(fxtsym.Context(10)).status == "pass" and c.run(fxtsym.Context(10), 2).status == "fail"


def test_claim_modules_refuses_a_missing_file(tmp_path, isolated):
    with pytest.raises(ValueError, match="nope.py"):
        fxtsym.claim_modules(str(tmp_path / "nope.py"))


def test_simulates_import_path_never_imports_the_claim_modules():
    """Measured first: SymPy (fxtsym.blf) and python-flint are imported by the simulator's path already, so
    only what the lazy declaration saves is asserted."""
    code = ("import json, sys, fxtsym; fxtsym.controller_names(); from fxtsym.claims import _registry; "
            "print(json.dumps([sorted(m for m in sys.modules if m.startswith(('fxtsym_fxttviblf.claims', "
            "'fxtsym.verify', 'fxtsym.certify', 'fxtsym.claims.design'))), 'fxtsym_fxttviblf' in sys.modules, "
            "[p.ref for p in _registry._PENDING]]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [[], True, ["fxtsym_fxttviblf.claims"]]


def test_a_bare_engine_verifies_the_design_claims_alone(tmp_path):
    out = _run([sys.executable, "-m", "fxtsym.cli", "verify", "--samples", "200", "--quiet", "--json", "v.json",
                "--report", "d.md"], tmp_path, FXTSYM_ENTRY_POINTS="0")
    assert out.returncode == 0, out.stderr
    assert "no loaded plugin registers claims" in out.stderr and "design claims only" in out.stderr
    doc = json.loads((tmp_path / "v.json").read_text())
    assert doc["claims"] == [] and len(doc["design"]) >= 9
    assert all(r["id"].startswith("design.") for r in doc["design"])
    assert (tmp_path / "d.md").read_text().startswith("# Design claims of the scenario, checked")
    gone = _run([sys.executable, "-m", "fxtsym.cli", "verify", "--only", "s3_7", "--samples", "100", "--report",
                 "d2.md"], tmp_path, FXTSYM_ENTRY_POINTS="0")
    assert gone.returncode == 2 and "unknown claim id(s): s3_7" in gone.stderr


def test_a_scenarios_plugins_table_brings_its_claims_and_only_knows_registered_ids(tmp_path, isolated, capsys):
    _write(tmp_path, "mylab.py", MYLAB)
    scen = _write(tmp_path, "scen.toml", '[plugins]\nmodules = ["mylab.py"]\n')
    js = tmp_path / "v.json"
    rc = main(["verify", "--config", str(scen), "--only", "mylab", "--samples", "200", "--quiet", "--json", str(js),
               "--report", str(tmp_path / "d.md")])
    assert rc == 0, capsys.readouterr().err
    assert [(r["id"], r["status"]) for r in json.loads(js.read_text())["claims"]] == [("mylab.margin", "pass"),
                                                                                        ("mylab.square", "fail")]
    rc = main(["verify", "--config", str(scen), "--only", "mylab.nope", "--samples", "200", "--report",
               str(tmp_path / "d2.md")])
    err = capsys.readouterr().err
    assert rc == 2 and "unknown claim id(s): mylab.nope" in err and "mylab.margin" in err and "s3_7" in err
