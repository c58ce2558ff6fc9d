"""Start-up (issue 20, item 2): what ``import fxtsym``, ``fxtsym --help``/``--version`` and a warm-cache
``fxtsym simulate`` import, checked as properties of fresh processes (the timings are bench/bench_cli.py's);
the static help table of the command line against every subcommand's own; the lazy public names."""
from __future__ import annotations

import contextlib
import importlib
import io
import json
import subprocess
import sys
import textwrap

import pytest

from fxtsym import cli

#: what the light paths must not import (seconds of start-up between them)
HEAVY = ("sympy", "matplotlib", "numpy", "casadi", "scipy", "mpmath")


def _modules_after(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; the heavy and the fxtsym modules it left in ``sys.modules``."""
    report = (f"\nimport json as _j, sys as _s\nprint('\\n@@' + _j.dumps({{'heavy': [m for m in {HEAVY!r} if m in "
              "_s.modules], 'fxtsym': sorted(m for m in _s.modules if m.startswith('fxtsym'))}))\n")
    r = subprocess.run([sys.executable, "-c", textwrap.dedent(code) + report], capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stderr
    text, _, tail = r.stdout.rpartition("\n@@")
    return {**json.loads(tail), "stdout": text}


def test_import_fxtsym_loads_neither_sympy_nor_matplotlib_nor_numpy():
    """``import fxtsym`` resolves its public names lazily: no SymPy, matplotlib, NumPy, CasADi, no submodule but
    the lazy-name helper itself."""
    got = _modules_after("import fxtsym")
    assert got["heavy"] == [] and got["fxtsym"] == ["fxtsym", "fxtsym._lazy"], got


def _main_exits(argv) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 0, argv
    return buf.getvalue()


@pytest.mark.parametrize("flag", ["--help", "--version"])
def test_help_and_version_import_no_subcommand_module(flag):
    """``fxtsym --help`` lists every command with its one-line help, ``--version`` prints the version, and
    neither imports a subcommand's module, SymPy, NumPy or CasADi (the laws epilog loads the light registry)."""
    got = _modules_after(f"from fxtsym.cli import main\ntry:\n    main([{flag!r}])\nexcept SystemExit:\n    pass")
    assert got["heavy"] == [], got["heavy"]
    assert not set(got["fxtsym"]) & set(cli.COMMANDS.values()), got["fxtsym"]
    assert not any(m.startswith(("fxtsym.sim", "fxtsym.config", "fxtsym.verify")) for m in got["fxtsym"]), got
    if flag == "--version":
        import fxtsym

        assert got["stdout"].strip() == f"fxtsym {fxtsym.__version__}"
    else:
        text = " ".join(got["stdout"].split())  # argparse wraps the helps
        for name, line in cli.HELP.items():
            assert f"{name} {' '.join(line.split())}" in text, name
        assert "fxt-nn" in text  # the laws epilog


def _full_parser_actions():
    parser = cli.build_parser()  # every subcommand's module and its register_cli
    sub = next(a for a in parser._actions if a.dest == "command")
    return parser, sub


def test_help_table_matches_every_commands_register_cli():
    """:data:`fxtsym.cli.HELP` is each subcommand's own one-line help, for every command, in the order of
    :data:`fxtsym.cli.COMMANDS` and :data:`fxtsym.cli.SUBCOMMANDS`; the overview parser lists the same."""
    _, sub = _full_parser_actions()
    real = [(a.dest, a.help) for a in sub._choices_actions]
    assert real == list(cli.HELP.items())
    assert list(cli.COMMANDS) == list(cli.HELP) == list(sub.choices)
    assert [cli.COMMANDS[n] for n in cli.COMMANDS] == list(cli.SUBCOMMANDS)
    over = next(a for a in cli.overview_parser(epilog=False)._actions if a.dest == "command")
    assert [(a.dest, a.help) for a in over._choices_actions] == real


def test_each_command_help_shows_every_option_of_its_command():
    """``fxtsym COMMAND --help`` (its module alone) is the help of that command in the full parser."""
    _, sub = _full_parser_actions()
    for name, p in sub.choices.items():
        assert _main_exits([name, "--help"]) == p.format_help(), name


def test_plugin_before_the_command_is_loaded_and_its_law_offered(tmp_path):
    """``fxtsym --plugin FILE simulate ...``: the command is found behind the top-level option, the plugin is
    loaded first, and ``--controller`` offers its law (it would be refused as an invalid choice otherwise)."""
    f = tmp_path / "startup_law.py"
    f.write_text(textwrap.dedent('''
        import fxtsym

        @fxtsym.law("startup-law", title="start-up test", kind="model")
        def law(b):
            return fxtsym.LawTerms(u=b.model_compensation() + b.feedback())
    '''))
    assert cli._command(["--plugin", str(f), "simulate", "--help"]) == "simulate"
    assert cli._command(["--plugin=x.py", "tmax"]) == "tmax"
    assert cli._command(["--plugin", "simulate", "--help"]) is None  # the plugin's value, not a command
    assert cli._command(["--help"]) is None and cli._command(["bogus"]) is None
    assert cli._command(["--help", "simulate"]) is None  # the overview, as argparse acts on --help first
    assert cli._command(["simulate", "--help"]) == "simulate"
    got = _modules_after(f"""
        from fxtsym.cli import main
        try:
            main(["--plugin", {str(f)!r}, "simulate", "--controller", "startup-law", "--help"])
        except SystemExit as e:
            assert e.code == 0, e.code
    """)
    assert "startup-law" in got["stdout"] and "--controller" in got["stdout"]


def test_warm_cache_simulate_imports_no_sympy(tmp_path):
    """With the loop on disk, ``fxtsym simulate`` reads the paper's scenario, validates it and runs without
    SymPy, matplotlib or mpmath (the first call fills the cache if no other test has)."""
    cmd = ["simulate", "--controller", "fxt-nn", "--t-final", "0.05", "--out", str(tmp_path / "o")]
    r = subprocess.run([sys.executable, "-m", "fxtsym.cli", *cmd], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    got = _modules_after(f"from fxtsym.cli import main\nassert main({cmd!r}) == 0")
    assert not {"sympy", "matplotlib", "mpmath"} & set(got["heavy"]), got["heavy"]
    assert "fxtsym.blf._derive" not in got["fxtsym"] and "fxtsym.verify" not in got["fxtsym"]


@pytest.mark.parametrize("package", ["fxtsym", "fxtsym.sim", "fxtsym.blf"])
def test_lazy_public_names_resolve_to_their_modules_objects(package):
    """Every name of ``__all__`` resolves, is the object of its home module and is listed by ``dir()``;
    ``from ... import`` works; an unknown name is an AttributeError."""
    mod = importlib.import_module(package)
    table = mod._LAZY
    assert set(mod.__all__) - {"__version__", "tmax", "design_gains", "export_c"} == set(table)
    for name in mod.__all__:
        value = getattr(mod, name)
        if name in table:
            home, attr = table[name] if isinstance(table[name], tuple) else (table[name], name)
            assert value is getattr(importlib.import_module(home), attr), name
        assert name in dir(mod), name
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        getattr(mod, "not_a_name")
    ns = {}
    exec(f"from {package} import {mod.__all__[1]}", ns)
    assert ns[mod.__all__[1]] is getattr(mod, mod.__all__[1])


def test_time_symbol_is_one_symbol_for_every_formula():
    """``fxtsym.config.T`` (made on first use) is the symbol the parsers put in a formula."""
    import sympy as sp

    from fxtsym import config

    assert config.T == sp.Symbol("t", real=True) and "T" in dir(config)  # == : SymPy's cache may be cleared
    assert config.parse_time_expression("0.3 + 0.1*cos(t)").free_symbols == {config.T}
    from fxtsym.config._signals import parse_signal

    assert parse_signal("Heaviside(t - 1)").free_symbols == {config.T}


def test_the_subpackages_are_attributes_after_import_fxtsym_as_the_readme_uses_them():
    """``import fxtsym; fxtsym.sim.clear_cache()`` (README): a lazy package still reaches its subpackages, and an
    unknown name is still an AttributeError."""
    got = _modules_after("""
        import fxtsym
        assert callable(fxtsym.sim.clear_cache) and callable(fxtsym.config.get_path)
        assert callable(fxtsym.blf.register_barrier) and callable(fxtsym.sim.sampling_check)
        try:
            fxtsym.no_such_thing
        except AttributeError:
            pass
        else:
            raise SystemExit("an unknown name resolved")
    """)
    assert "fxtsym.sim" in got["fxtsym"] and "fxtsym.blf" in got["fxtsym"]
