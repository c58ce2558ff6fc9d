"""Issue 13's hostile-user battery: every case exits 2 naming the parameter, or runs, never a traceback or a NaN.

Each case runs ``fxtsym.cli.main`` in this process (an exception escaping ``main`` is the traceback
a user would see). Output paths that cannot be created are paths below a regular file: the tests may
run as root, for whom a read-only directory is writable.
"""
from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import pytest

from fxtsym import cli, config
from fxtsym._io import check_manifest, schema_problems
from fxtsym.config import ConfigError

PAPER = (Path(config.__file__).parent.parent / "data" / "paper.toml").read_text()
SIM = ["simulate", "--controller", "fxt", "--t-final", "0.05", "--no-compile"]
NAN = re.compile(r"(?<![\w.])[-+]?(nan|NaN|Infinity|inf)(?![\w])")


def _toml(tmp: Path, *subs) -> str:
    """The paper's scenario with ``(regex, replacement)`` substitutions (each must match)."""
    text = PAPER
    for pat, rep in subs:
        new = re.sub(pat, rep, text, count=1, flags=re.M)
        assert new != text, pat
        text = new
    p = tmp / "s.toml"
    p.write_text(text)
    return str(p)


def _run(argv, capsys):
    """``(exit code, stderr)`` of ``fxtsym argv``; a traceback would be an exception here."""
    rc = cli.main(argv)
    return rc, capsys.readouterr().err


def _nan_in(p: Path) -> bool:
    """A non-finite number in a JSON (a NaN/Infinity constant), CSV (a cell) or Markdown file (a token).

    Text fields may mention one (an error message quoting the state): they are not numbers.
    """
    text = p.read_text()
    if p.suffix == ".json":
        bad = []
        json.loads(text, parse_constant=bad.append)
        return bool(bad)
    if p.suffix == ".csv":
        return any(NAN.fullmatch(c.strip()) for line in text.splitlines()[1:] for c in line.split(","))
    return bool(NAN.search(text))


def _no_nan_files(root: Path) -> list:
    """Files under ``root`` with a non-finite number (JSON, CSV, Markdown)."""
    return [p.name for p in root.rglob("*") if p.suffix in (".json", ".csv", ".md") and _nan_in(p)]


# (id, argv builder(tmp) -> argv, the text the message must contain)
CLI_CASES = [
    ("rate-1e9-work-bound", lambda t: ["simulate", "--controller", "fxt", "--t-final", "0.1", "--rate", "1e9",
                                       "--no-compile", "--out", str(t / "o")], "--max-memory"),
    ("rate-0", lambda t: SIM + ["--rate", "0", "--out", str(t / "o")], "--rate must be > 0"),
    ("rate-nan", lambda t: SIM + ["--rate", "nan", "--out", str(t / "o")], "--rate must be a finite number"),
    ("rate-negative", lambda t: SIM + ["--rate", "-5", "--out", str(t / "o")], "--rate"),
    ("t-final-negative", lambda t: ["simulate", "--controller", "fxt", "--t-final", "-1", "--out", str(t / "o")],
     "--t-final"),
    ("t-final-nan", lambda t: ["simulate", "--controller", "fxt", "--t-final", "nan", "--out", str(t / "o")],
     "--t-final"),
    ("n-sub-0", lambda t: SIM + ["--n-sub", "0", "--out", str(t / "o")], "--n-sub"),
    ("eps-nan", lambda t: SIM + ["--eps", "nan", "--out", str(t / "o")], "--eps"),
    ("rmse-t0-nan", lambda t: SIM + ["--rmse-t0", "nan", "--out", str(t / "o")], "--rmse-t0"),
    ("settle-tol-negative", lambda t: SIM + ["--settle-tol", "-1", "--out", str(t / "o")], "--settle-tol"),
    ("max-work-exceeded", lambda t: SIM + ["--max-work", "10", "--out", str(t / "o")], "--max-work"),
    ("simulate-out-is-a-file", lambda t: SIM + ["--out", str(t / "f")], "--out"),
    ("simulate-out-below-a-file", lambda t: SIM + ["--out", str(t / "f" / "x")], "--out"),
    ("tmax-json-below-a-file", lambda t: ["tmax", "--no-sim", "--report", str(t / "r" / "t.md"),
                                          "--json", str(t / "f" / "x" / "t.json")], "--json"),
    ("tmax-report-below-a-file", lambda t: ["tmax", "--no-sim", "--report", str(t / "f" / "x" / "t.md")],
     "--report"),
    ("tmax-report-is-a-directory", lambda t: ["tmax", "--no-sim", "--report", str(t)], "--report"),
    ("tmax-v-0", lambda t: ["tmax", "--no-sim", "--v", "0", "--report", str(t / "r" / "t.md")], "--v"),
    ("tmax-v-nan", lambda t: ["tmax", "--no-sim", "--v", "nan", "--report", str(t / "r" / "t.md")], "--v"),
    ("design-out-below-a-file", lambda t: ["design", "--t-max", "5", "--out", str(t / "f" / "x")], "--out"),
    ("design-work-bound", lambda t: ["design", "--t-max", "5", "--max-memory", "1e-5", "--out", str(t / "d")],
     "--max-memory"),
    ("design-t-max-nan", lambda t: ["design", "--t-max", "nan", "--out", str(t / "d")], "--t-max"),
    ("export-out-below-a-file", lambda t: ["export-c", "--controller", "fxt", "--out", str(t / "f" / "x")], "--out"),
    ("export-tau-max-nan", lambda t: ["export-c", "--controller", "fxt", "--tau-max", "nan,1",
                                      "--out", str(t / "e")], "--tau-max"),
    ("export-dt-min-nan", lambda t: ["export-c", "--controller", "fxt", "--dt-min", "nan", "--out", str(t / "e")],
     "--dt-min"),
    ("reproduce-t-final-negative", lambda t: ["reproduce", "--t-final", "-1", "--out", str(t / "rp")], "--t-final"),
    ("reproduce-out-below-a-file", lambda t: ["reproduce", "--t-final", "0.05", "--out", str(t / "f" / "x")],
     "--out"),
    ("verify-samples-0", lambda t: ["verify", "--samples", "0", "--report", str(t / "v.md")], "--samples"),
]


@pytest.mark.parametrize("argv, needle", [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_bad_option_exits_2_naming_it_before_any_work(tmp_path, capsys, argv, needle):
    (tmp_path / "f").write_text("a regular file")
    rc, err = _run(argv(tmp_path), capsys)
    assert rc == 2, err
    assert needle in err and "Traceback" not in err
    assert err.startswith("fxtsym: error:")
    assert not [p for p in tmp_path.rglob("*") if p.suffix in (".md", ".json", ".csv", ".npz", ".png", ".c")]


# (id, substitutions into the paper's TOML, commands to try, the TOML path the message must name)
TOML_CASES = [
    ("q_c-2/3", [(r"^q_c = .*", 'q_c = "2/3"')], ("simulate", "tmax", "export-c"), "[gains] q_c"),
    ("q_c-99/0", [(r"^q_c = .*", 'q_c = "99/0"')], ("simulate", "tmax"), "[gains] q_c"),
    ("q_c-0.5", [(r"^q_c = .*", "q_c = 0.5")], ("simulate",), "[gains] q_c"),
    ("q_c-string", [(r"^q_c = .*", 'q_c = "abc"')], ("simulate",), "[gains] q_c"),
    ("p_c-1e308", [(r"^p_c = .*", "p_c = 1e308")], ("simulate", "tmax"), "[gains] p_c"),
    ("p_c-huge-integer", [(r"^p_c = .*", "p_c = 1" + "0" * 400)], ("simulate",), "[gains] p_c"),
    ("a-nan", [(r"^a = .*", "a = [nan, 2.0]")], ("simulate", "tmax"), "[admittance] a"),
    ("radius-1e308", [(r"^radius = .*", "radius = 1e308")], ("simulate", "tmax"), "radius"),
    ("km-inf", [(r"^km = .*", "km = [inf, 20.0]")], ("simulate",), "[admittance] km"),
    ("width-inf", [(r"^width = .*", "width = inf")], ("simulate",), "[nn] width"),
    ("k4-true", [(r"^k4 = .*", "k4 = true")], ("simulate", "export-c"), "[gains] k4"),
    ("masses-scalar", [(r"^masses = .*", "masses = 1.5")], ("simulate",), "[plant] masses"),
    ("center-length-3", [(r"^center = .*", "center = [0.0, 0.0, 0.0]")], ("simulate",), "[trajectory] center"),
    ("gains-a-string", [(r"\A", 'gains = "abc"\n'), (r"^\[gains\]\n", "[gains_old]\n")], ("simulate",),
     "[gains] must be a table"),
    ("dt-0", [(r"^dt = .*", "dt = 0.0")], ("simulate",), "[sim] dt"),
    ("q0-nan", [(r"^q0 = .*", "q0 = [nan, 2.0]")], ("simulate",), "[sim] q0"),
    ("theta1-length-3", [(r"^theta1 = .*", "theta1 = [1.0, 2.0, 3.0]")], ("simulate",), "[gains] theta1"),
    ("nodes-true", [(r"^nodes = .*", "nodes = true")], ("simulate",), "[nn] nodes"),
    ("nodes-0", [(r"^nodes = .*", "nodes = 0")], ("simulate",), "[nn] nodes"),
    ("offset-inf", [(r"^offset = .*", "offset = [inf, -0.48]")], ("simulate", "tmax"), "[constraints] offset"),
    ("omega-nan", [(r"^omega = 0.5", "omega = nan")], ("simulate",), "[trajectory] omega"),
    ("unknown-key", [(r"^k5 = .*", "k5 = 0.001\nk6 = 1")], ("simulate",), "k6"),
    ("k2-negative", [(r"^k2 = .*", "k2 = [-1.0, 2000.0]")], ("simulate", "tmax", "export-c"), "[gains] k2"),
]
_ARGV = {"simulate": lambda t, c: SIM + ["--config", c, "--out", str(t / "o")],
         "tmax": lambda t, c: ["tmax", "--no-sim", "--config", c, "--report", str(t / "r" / "t.md"),
                               "--json", str(t / "r" / "t.json")],
         "export-c": lambda t, c: ["export-c", "--controller", "fxt", "--config", c, "--out", str(t / "e")]}


@pytest.mark.parametrize("subs, commands, path", [c[1:] for c in TOML_CASES], ids=[c[0] for c in TOML_CASES])
def test_bad_scenario_value_exits_2_naming_the_toml_path(tmp_path, capsys, subs, commands, path):
    cfg = _toml(tmp_path, *subs)
    for cmd in commands:
        rc, err = _run(_ARGV[cmd](tmp_path, cfg), capsys)
        assert rc == 2, (cmd, err)
        assert path in err and "Traceback" not in err, (cmd, err)
        assert cfg in err, (cmd, err)  # names the file
    assert not _no_nan_files(tmp_path) and not (tmp_path / "o").exists() and not (tmp_path / "e").exists()


@pytest.mark.parametrize("kind", ["binary", "directory", "missing", "deeply-nested"])
def test_unreadable_config_named(tmp_path, capsys, kind):
    p = tmp_path / "c.toml"
    if kind == "binary":
        p.write_bytes(bytes(range(256)))
    elif kind == "directory":
        p.mkdir()
    elif kind == "deeply-nested":
        p.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    rc, err = _run(SIM + ["--config", str(p), "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and str(p) in err and "Traceback" not in err
    want = {"binary": "not valid TOML", "directory": "is a directory", "missing": "does not exist",
            "deeply-nested": "nests"}[kind]
    assert want in err, err


def _strict(path: Path):
    return json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{path.name} has {c}"))


def test_short_run_writes_strict_json_a_schema_valid_summary_and_a_complete_set(tmp_path, capsys):
    # t_final < rmse_t0: rmse_after has no samples (null, never a bare NaN)
    out = tmp_path / "o"
    rc, err = _run(SIM[:-2] + ["0.2", "--no-compile", "--csv", "--out", str(out)], capsys)
    assert rc == 0, err
    summary = _strict(out / "fxt.json")
    assert summary["rmse_after"]["values"] == [None, None]
    assert all(math.isfinite(v) for v in summary["rmse"])
    assert schema_problems("simulate", summary) == []
    assert not _no_nan_files(out)
    planted, quoted = tmp_path / "planted.json", tmp_path / "quoted.json"  # the detector itself
    planted.write_text('{"x": NaN}')
    quoted.write_text('{"why": "state X = [inf, nan]"}')
    assert _nan_in(planted) and not _nan_in(quoted)
    assert check_manifest(out, "simulate-fxt") == []
    assert schema_problems("manifest", _strict(out / "simulate-fxt.manifest.json")) == []
    assert {f["name"] for f in _strict(out / "simulate-fxt.manifest.json")["files"]} == {"fxt.npz", "fxt.csv",
                                                                                          "fxt.json"}


def test_tmax_writes_no_nan_and_its_set(tmp_path, capsys):
    rep = tmp_path / "r" / "tmax.md"
    rc, err = _run(["tmax", "--no-sim", "--report", str(rep), "--json", str(tmp_path / "r" / "tmax.json")], capsys)
    assert rc == 0, err
    assert not _no_nan_files(tmp_path / "r")
    assert check_manifest(rep.parent, "tmax") == []
    names = {f["name"] for f in _strict(rep.parent / "tmax.manifest.json")["files"]}
    assert names == {"tmax.md", "tmax.json", "tmax_sensitivity.png"}
    assert schema_problems("tmax", _strict(tmp_path / "r" / "tmax.json")) == []


# ---------------------------------------------------------------- the Python API: ConfigError, the same text

def _build_fxt_none():
    from fxtsym.laws.controllers import build_controller

    return build_controller("fxt", None)


def _lemma3():
    from fxtsym.bounds import lemma3_constants

    return lemma3_constants(1.5)


API_CASES = [
    pytest.param(lambda: config.Gains(p_c="3"), "[gains] p_c", id="Gains(p_c='3')"),
    pytest.param(lambda: config.from_dict({"gains": {"q_c": "1/0"}}), "[gains] q_c", id="from_dict-q_c-1/0"),
    pytest.param(lambda: config.Gains(q_c=2 / 3), "[gains] q_c must be a ratio of odd integers", id="Gains(q_c=2/3)"),
    pytest.param(lambda: config.Gains(k4=True), "[gains] k4", id="Gains(k4=True)"),
    pytest.param(lambda: config.Gains(p_c=1e308), "[gains] p_c", id="Gains(p_c=1e308)"),
    pytest.param(lambda: config.Trajectory(radius=-1), "[trajectory] radius", id="Trajectory(radius=-1)"),
    pytest.param(lambda: config.Trajectory(center=(0, 0, 0)), "[trajectory] center", id="Trajectory(center-3)"),
    pytest.param(_lemma3, "q must be a number in (0, 1)", id="lemma3_constants(1.5)"),
    pytest.param(_build_fxt_none, "scenario must be a fxtsym.config.Scenario", id="build_controller('fxt',None)"),
]


@pytest.mark.parametrize("call, needle", API_CASES)
def test_python_api_raises_config_error_naming_the_parameter(call, needle):
    with pytest.raises(ConfigError) as ei:
        call()
    assert needle in str(ei.value)
    assert isinstance(ei.value, ValueError)


def test_api_and_cli_give_the_same_text(tmp_path, capsys):
    with pytest.raises(ConfigError) as ei:
        config.from_dict({"gains": {"q_c": 2 / 3}})
    cfg = tmp_path / "c.toml"
    cfg.write_text(f"[gains]\nq_c = {2 / 3!r}\n")
    rc, err = _run(SIM + ["--config", str(cfg), "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and ei.value.problems[0] in err


def test_tviblf_outside_the_set_is_the_documented_nan_status():
    import numpy as np

    from fxtsym.blf import tviblf_function

    f = tviblf_function()
    assert "outside the set" in tviblf_function.__doc__
    inside = [float(v) for v in f(0.3, 0.0, 0.5)]
    outside = [float(v) for v in f(0.6, 0.0, 0.5)]
    assert all(np.isfinite(inside)) and np.isnan(outside[0])


def test_internal_error_is_one_line_not_a_traceback(tmp_path, capsys, monkeypatch):
    import fxtsym.sim.cli as sc

    def boom(*a, **k):
        raise RuntimeError("planted bug")

    monkeypatch.setattr(sc, "_run", boom)
    rc, err = _run(SIM + ["--out", str(tmp_path / "o")], capsys)
    assert rc == 1 and "internal error: RuntimeError: planted bug" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not list((tmp_path / "o").glob("fxt.*"))  # the set was not committed
    assert not list((tmp_path / "o").glob(".staging-*"))


# ---------------------------------------------------------------- fuzz: mutated scenario tables, never a traceback

def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if v != v else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def _dump_toml(data: dict) -> str:
    top = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    tables = [f"[{k}]\n" + "\n".join(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())
              for k, v in data.items() if isinstance(v, dict)]
    return "\n".join(top) + "\n\n" + "\n\n".join(tables) + "\n"


def _paper_tables() -> dict:
    import tomllib

    return tomllib.loads(PAPER)


_RUNS = {"left": 3}  # closed-loop runs of valid mutated scenarios (the rest is validated by loading only)


def _values():
    from hypothesis import strategies as st

    scalar = st.one_of(st.booleans(), st.integers(-3, 10 ** 6), st.integers(10 ** 300, 10 ** 400),
                       st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -1.0, 1e-300, 1e308]),
                       st.sampled_from(["", "abc", "1/0", "99/101", "2/3", "-1/3", "0.5*t", "9**9**9", "min",
                                        "__import__('os')", "sin(t)", "\x00"]))
    return st.one_of(scalar, st.lists(scalar, max_size=4), st.lists(st.lists(scalar, max_size=3), max_size=3),
                     st.dictionaries(st.sampled_from(["a", "k1", "x"]), scalar, max_size=2))


def test_fuzzed_scenario_tables_give_a_scenario_or_a_config_error_naming_a_parameter(tmp_path_factory):
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    base = _paper_tables()
    keys = [(t, k) for t in base for k in base[t]] + [(t, "bogus") for t in base] + [("bogus", "x")]

    @settings(max_examples=int(os.environ.get("FXTSYM_FUZZ_EXAMPLES", 150)), deadline=None, suppress_health_check=list(HealthCheck),
              derandomize=not os.environ.get("FXTSYM_FUZZ_RANDOM"))
    @given(st.lists(st.tuples(st.sampled_from(keys), _values(), st.sampled_from(["set", "delete", "table"])),
                    min_size=1, max_size=4))
    def prop(mutations):
        data = json.loads(json.dumps(base))
        touched = set()
        for (table, key), value, how in mutations:
            touched |= {table, key}
            if how == "table":
                data[table] = value  # the whole table replaced (a scalar, a list, another table)
            elif how == "delete":
                if isinstance(data.get(table), dict):
                    data[table].pop(key, None)
            else:
                if not isinstance(data.get(table), dict):
                    data[table] = {}
                data[table][key] = value
        try:
            scenario = config.from_dict(data)
        except ConfigError as exc:
            assert exc.problems and all(isinstance(p, str) and p for p in exc.problems)
            assert any(any(t in p for t in touched) for p in exc.problems), exc.problems
            return
        if _RUNS["left"] > 0:  # a valid mutated scenario: the command line runs it (or refuses it, exit 2)
            _RUNS["left"] -= 1
            d = tmp_path_factory.mktemp("fuzz")
            cfg = d / "s.toml"
            cfg.write_text(_dump_toml(data))
            assert config.load(cfg) == scenario
            rc = cli.main(["simulate", "--controller", "fxt", "--t-final", "0.02", "--no-compile", "--config",
                           str(cfg), "--out", str(d / "o")])
            assert rc in (0, 1, 2)
            assert not _no_nan_files(d / "o") if (d / "o").exists() else True

    prop()
    assert _RUNS["left"] < 3  # some mutated scenarios were valid and ran


@pytest.mark.parametrize("controller", ["fxt", "fxt-nn"])
def test_the_work_estimate_matches_the_arrays_of_a_real_run(controller):
    import numpy as np

    from fxtsym._preflight import _COPIES, work_estimate
    from fxtsym.sim import simulate

    sc = config.paper_scenario()
    res = simulate(sc, controller, t_final=0.02, compile=False)
    floats = sum(v.size for v in vars(res).values() if isinstance(v, np.ndarray))  # what the run stores
    est = work_estimate(sc, controller, 0.02, sc.sim.dt)
    assert est["samples"] == len(res)
    assert est["bytes"] == pytest.approx(floats * 8 * _COPIES, rel=0.25)
    assert work_estimate(sc, controller, 0.02, sc.sim.dt, n_sub=4, runs=3)["steps"] == 4 * 3 * len(res)


def test_tmax_comparison_runs_are_bounded_too(tmp_path, capsys):
    rc, err = _run(["tmax", "--max-work", "1000", "--report", str(tmp_path / "t.md")], capsys)
    assert rc == 2 and "--max-work" in err and not (tmp_path / "t.md").exists()


def test_perturbation_huge_integer_is_a_config_error():
    with pytest.raises(ConfigError, match=r"\[perturbation\] q0_offset"):
        config.from_dict({"perturbation": {"q0_offset": 10 ** 400}})
