"""An installed wheel exports and simulates from any directory (issue 9, item 1).

The wheel is built from a copy of the source tree (``pip wheel --no-deps``, nothing written into the
repository), installed into a fresh virtual environment in tmp (its dependencies resolved by pip
from its cache or the configured index), and the installed ``fxtsym`` script runs ``export-c --build``
and ``simulate --backend c`` in an empty directory. The check can fail: without the templates in
the wheel's package data (the bug of issue 9), export-c stops with "C templates not found".
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from fxtsym import codegen, sim

ROOT = Path(__file__).resolve().parents[1]
PREFIX = "fxtsym_fxt_nn"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not codegen.compiler_available(), reason="no C compiler found: wheel export test skipped"),
    pytest.mark.skipif(shutil.which("make") is None, reason="make not installed: export-c --build skipped"),
]


def _run(cmd, cwd, env=None, timeout=600) -> subprocess.CompletedProcess:
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{cmd}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def _public_functions(header: str) -> set:
    """Names of the functions the header declares with ``<PREFIX>_API`` (comments removed)."""
    import re

    code = re.sub(r"/\*.*?\*/", " ", header, flags=re.S)
    return set(re.findall(rf"\b{PREFIX.upper()}_API\b[^;(]*?\b({PREFIX}_\w+)\s*\(", code))


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv bin dir, seconds of wheel build, seconds of the venv install)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / f, src / f)
    for pkg in ("fxtsym", "derivations"):  # the engine and the paper's plugin
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    t0 = time.perf_counter()
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", tmp / "dist", src], tmp)
    t_wheel = time.perf_counter() - t0
    (whl,) = (tmp / "dist").glob("fxtsym-*.whl")
    names = zipfile.ZipFile(whl).namelist()
    for tpl in codegen.template_names():
        assert f"fxtsym/codegen/templates/{tpl}" in names, f"{tpl} missing from the wheel"
    assert "fxtsym_fxttviblf/laws.py" in names and "fxtsym_fxttviblf/claims/tviblf.py" in names  # the paper
    venv = tmp / "venv"
    t0 = time.perf_counter()
    _run([sys.executable, "-m", "venv", "--without-pip", venv], tmp)
    # pip of this interpreter installs into the fresh one (--python, pip >= 22.3): no pip bootstrap
    _run([sys.executable, "-m", "pip", "--python", venv / "bin" / "python", "install", "-q", "--no-compile",
          "--disable-pip-version-check", whl], tmp)
    t_install = time.perf_counter() - t0
    print(f"\nwheel built in {t_wheel:.1f} s, installed with its dependencies in {t_install:.1f} s")
    return venv / "bin", t_wheel, t_install


def _clean_env(tmp: Path) -> dict:
    # PYTHONDONTWRITEBYTECODE off: the first process writes the fresh venv's .pyc, the next ones start fast
    drop = ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME", "PYTHONDONTWRITEBYTECODE")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env["FXTSYM_CACHE_DIR"] = str(tmp / "jit-cache")
    env["MPLBACKEND"] = "Agg"
    return env


def test_installed_wheel_exports_builds_and_simulates_from_an_empty_directory(installed, tmp_path):
    bin_dir, _, _ = installed
    work = tmp_path / "empty"
    work.mkdir()
    env = _clean_env(tmp_path)
    where = _run([bin_dir / "python", "-c", "import fxtsym; print(fxtsym.__file__)"], work, env).stdout.strip()
    assert Path(where).resolve().is_relative_to(bin_dir.parent.resolve()), where  # the wheel, not the tree
    _run([bin_dir / "fxtsym", "export-c", "--controller", "fxt-nn", "--out", "./fxtnn", "--build"], work, env)
    out = work / "fxtnn"
    for f in (f"{PREFIX}.h", f"{PREFIX}.c", f"{PREFIX}_casadi.c", "CMakeLists.txt", "Makefile", "main",
              f"lib{PREFIX}.a", f"lib{PREFIX}.so"):
        assert (out / f).is_file(), f
    _run([out / "main", "example_input.txt", "example_output.txt"], out, env)
    assert len((out / "example_output.txt").read_text().splitlines()) > 10
    if shutil.which("nm"):  # the Makefile's shared library exports the public API only (-fvisibility=hidden)
        rows = [ln.split() for ln in _run(["nm", "-D", "--defined-only", out / f"lib{PREFIX}.so"], out,
                                          env).stdout.splitlines()]
        exported = {r[-1] for r in rows if len(r) == 3 and not r[-1].startswith("_")}
        assert exported == _public_functions((out / f"{PREFIX}.h").read_text()), exported
    _run([bin_dir / "fxtsym", "simulate", "--controller", "fxt-nn", "--backend", "c", "--t-final", "0.5",
          "--out", "./sim"], work, env)
    summary = json.loads((work / "sim" / "fxt-nn.json").read_text())
    want = sim.simulate(None, "fxt-nn", t_final=0.5, compile=False).summary()["rmse"]
    assert len(summary["rmse"]) == 2  # against the same run from the source tree, symbolic backend
    for got, ref in zip(summary["rmse"], want):
        assert abs(got - ref) <= 1e-9 * abs(ref), (summary["rmse"], want)
    assert (work / "sim" / "fxt-nn.npz").is_file()
    assert sorted(p.name for p in work.iterdir()) == ["fxtnn", "sim"]  # nothing else written (the C in the cache)


def test_installed_wheel_verifies_the_paper_and_runs_a_users_plugin(installed, tmp_path):
    """From the wheel, in an empty directory: ``verify`` checks the paper's claims by default (its plugin comes
    through the entry point), and a plugin file copied there is a law of ``simulate``."""
    bin_dir, _, _ = installed
    work = tmp_path / "empty"
    work.mkdir()
    env = _clean_env(tmp_path)
    _run([bin_dir / "fxtsym", "verify", "--only", "s3_7", "eq1", "--samples", "200", "--report", "v.md", "--json",
          "v.json", "--quiet"], work, env)
    rows = {r["id"]: r for r in json.loads((work / "v.json").read_text())["claims"]}
    assert rows["s3_7"]["status"] == "fail" and rows["eq1"]["status"] == "pass"  # as reports/derivations.md
    shutil.copy2(ROOT / "examples" / "plugins" / "fxt_smc.py", work / "my_law.py")
    _run([bin_dir / "fxtsym", "simulate", "--plugin", "my_law.py", "--controller", "fxt-smc", "--t-final", "0.2",
          "--out", "sim"], work, env)
    assert json.loads((work / "sim" / "fxt-smc.json").read_text())["controller"] == "fxt-smc"
    assert sorted(p.name for p in work.iterdir()) == ["my_law.py", "sim", "v.json", "v.md"]  # no __pycache__


def test_installed_wheel_without_the_robots_extra_refuses_a_urdf_scenario(installed, tmp_path):
    """The core install stays light: a URDF scenario says what to install, exit 2, one line, nothing written.

    By robot name, example-robot-data is what is missing; by path (the UR5's URDF copied beside the scenario),
    adam is: both name the extra."""
    from fxtsym.config._urdf import resolve_urdf

    bin_dir, _, _ = installed
    work = tmp_path / "empty"
    work.mkdir()
    env = _clean_env(tmp_path)
    text = (ROOT / "examples" / "ur5_joint_space.toml").read_text()
    (work / "by_name.toml").write_text(text)
    shutil.copy2(resolve_urdf("ur5"), work / "ur5_robot.urdf")
    (work / "by_path.toml").write_text(text.replace('urdf = "ur5"', 'urdf = "ur5_robot.urdf"'))
    for name in ("by_name.toml", "by_path.toml"):
        r = subprocess.run([str(bin_dir / "fxtsym"), "simulate", "--controller", "fxt", "--config", name,
                            "--out", "./sim"], cwd=work, env=env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, (name, r.stdout, r.stderr)
        assert "pip install 'fxtsym[robots]'" in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert name in r.stderr or "[plant] urdf" in r.stderr, r.stderr
    assert sorted(p.name for p in work.iterdir()) == ["by_name.toml", "by_path.toml", "ur5_robot.urdf"]
