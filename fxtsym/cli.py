"""Command line of fxtsym: verify, simulate, reproduce, tmax, design, export-c, campaign, validate.

Every subcommand is registered in :data:`SUBCOMMANDS` (one place); each validates its arguments
and the scenario before any long work and exits with a message naming the bad parameter
(exit code 2) instead of a traceback. A command line imports the module of its own subcommand only;
``fxtsym --help`` and ``fxtsym --version`` import none (their one-line helps are :data:`HELP`).
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

__all__ = ["main", "console", "build_parser", "overview_parser", "preload_plugins", "SUBCOMMANDS", "COMMANDS",
           "HELP"]

#: modules that add a subcommand with ``register_cli(subparsers)``, in the order of ``fxtsym --help``
SUBCOMMANDS = ("fxtsym.verify._cli", "fxtsym.sim.cli", "fxtsym.reproduction.reproduce", "fxtsym.bounds", "fxtsym.tuning", "fxtsym.codegen",
               "fxtsym.campaign", "fxtsym.validate._cli")
#: the module of each subcommand: ``fxtsym simulate ...`` imports only its own (not matplotlib, not the claims)
COMMANDS = {"verify": "fxtsym.verify._cli", "simulate": "fxtsym.sim.cli", "reproduce": "fxtsym.reproduction.reproduce",
            "tmax": "fxtsym.bounds", "design": "fxtsym.tuning", "export-c": "fxtsym.codegen", "campaign": "fxtsym.campaign",
            "validate": "fxtsym.validate._cli"}
#: the one-line help of each subcommand, as its ``register_cli`` gives it: ``fxtsym --help`` lists the commands
#: without importing their modules (seconds of SymPy, CasADi, matplotlib; issue 20). tests/test_startup.py
#: checks this table against every module's own help, so the two cannot drift apart.
HELP = {
    "verify": "check every claim of the loaded plugins (the paper's formulas; --plugin adds yours), and the design "
              "claims of a scenario, against an independent computation",
    "simulate": "closed-loop simulation of one controller (NPZ + JSON, CSV with --csv)",
    "reproduce": "run every registered controller, write Table II, Figs. 5-9, reproduction.md",
    "tmax": "fixed-time constants lambda1..6, alpha, beta, sigma, T_max from the gains",
    "design": "gains from targets: certified settling bound, residual set inside the constraint set, simulated "
              "actuator limit (IPOPT, checked in the loop)",
    "export-c": "generate a standalone C99 library of a controller",
    "campaign": "sweep a scenario over axes, controllers and Monte Carlo seeds, in parallel",
    "validate": "run the exported C controller on an independent plant (MuJoCo) and compare with fxtsym simulate",
}


class UsageError(ValueError):
    """Bad input: printed as ``fxtsym: error: ...`` with exit code 2."""


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``fxtsym`` argument parser with every subcommand of :data:`SUBCOMMANDS`.

    Parameters
    ----------
    only : str, optional
        A key of :data:`COMMANDS`: register that subcommand alone (what ``main`` does when the command
        line names one, so that a command imports its own module only).

    Returns
    -------
    argparse.ArgumentParser
    """
    p, sub = _top_parser(_laws_epilog(only))
    for mod in ((COMMANDS[only],) if only in COMMANDS else SUBCOMMANDS):
        importlib.import_module(mod).register_cli(sub)
    for cmd in sub.choices.values():
        cmd.allow_abbrev = False  # plugins are loaded from the exact spellings, before argparse runs
        cmd.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE",
                         help="a plugin to load first (its laws, barriers and claims): a module name or a .py file; "
                              "repeatable (see README, Extending fxtsym)")
    return p


def overview_parser(epilog: bool = True) -> argparse.ArgumentParser:
    """The ``fxtsym`` parser of a command line that names no subcommand (``--help``, ``--version``, a typo).

    Every subcommand of :data:`COMMANDS` is listed with its one-line help of :data:`HELP`, and none of their
    modules is imported: such a command line only prints (help, version, or a usage error).

    Parameters
    ----------
    epilog : bool
        Add the registered laws (:func:`_laws_epilog`: loads the installed plugins); only ``--help`` shows it.

    Returns
    -------
    argparse.ArgumentParser
    """
    p, sub = _top_parser(_laws_epilog(None) if epilog else None)
    for name in COMMANDS:
        sub.add_parser(name, help=HELP[name], add_help=False)
    return p


class _VersionAction(argparse.Action):
    """``--version``: the installed version, read (``importlib.metadata``) only when it is asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show program's version number and exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from fxtsym import __version__

        print(f"fxtsym {__version__}")
        parser.exit()


def _top_parser(epilog):
    p = argparse.ArgumentParser(prog="fxtsym", description=__doc__.splitlines()[0], epilog=epilog,
                                formatter_class=argparse.RawDescriptionHelpFormatter, allow_abbrev=False)
    p.add_argument("--version", action=_VersionAction)
    p.add_argument("--plugin", action="append", default=[], metavar="MODULE_OR_FILE", dest="plugin_before_command",
                   help="a plugin to load first (also accepted after the command)")
    return p, p.add_subparsers(dest="command", required=True)


def _command(argv) -> str | None:
    """The subcommand a command line names: its first word that is neither an option nor the value of a
    top-level ``--plugin``; ``None`` for no command or an unknown one, and when ``--help`` or ``--version``
    comes first (argparse acts on them before it reads the command: ``fxtsym --help simulate`` is the overview)."""
    skip = False
    for a in argv:
        if skip:
            skip = False
        elif a == "--plugin":
            skip = True
        elif a in ("-h", "--help", "--version"):
            return None
        elif not a.startswith("-"):
            return a if a in COMMANDS else None
    return None


def _laws_epilog(only) -> str | None:
    """The registered laws (with the plugin each comes from) for ``fxtsym --help``."""
    if only in COMMANDS:
        return None
    from fxtsym.laws.registry import specs

    from fxtsym import plugins

    label = {p.name: (p.ref if p.ref.endswith(".py") or "/" in p.ref else p.name) for p in plugins.loaded()}
    rows = [f"  {n:<12} {s.title:<16} {label.get(s.plugin, s.plugin) or '(registered in code)'}"
            for n, s in specs().items()]
    return "controllers (--controller NAME; plugins add more):\n" + "\n".join(rows) if rows else None


def _option_values(argv, option: str) -> list:
    """The values of ``option`` in ``argv`` (``--opt V`` and ``--opt=V``), before argparse sees them."""
    out = []
    for i, a in enumerate(argv):
        if a == option and i + 1 < len(argv):
            out.append(argv[i + 1])
        elif a.startswith(option + "="):
            out.append(a.split("=", 1)[1])
    return out


def preload_plugins(argv) -> list:
    """Load the plugins a command line names, before its parser is built (so ``--controller`` knows their laws).

    ``--plugin`` values, then the ``[plugins] modules`` of the ``--config`` file and of a campaign's spec
    file. A file that does not parse is left to the command, which reports it with its own words.

    Parameters
    ----------
    argv : list of str

    Returns
    -------
    list of fxtsym.plugins.Plugin

    Raises
    ------
    fxtsym.plugins.PluginError
        A plugin that does not load.
    """
    from pathlib import Path

    from fxtsym import plugins

    out = plugins.load_all(_option_values(argv, "--plugin"), origin="--plugin")
    files = _option_values(argv, "--config")
    if argv and argv[0] == "campaign":
        files += [a for a in argv[1:2] if not a.startswith("-")]
    for f in files:
        try:
            import tomllib

            data = tomllib.loads(Path(f).read_text())
        except (OSError, ValueError, UnicodeDecodeError, RecursionError):
            continue  # the command reports the file in its own words
        if "plugins" not in data:
            continue
        from fxtsym.config import ConfigError, Plugins

        try:  # said now: the command's own check would come after argparse refused the plugin's law
            table = Plugins(modules=data["plugins"].get("modules", ()) if isinstance(data["plugins"], dict) else None)
        except ConfigError as exc:
            raise plugins.PluginError(f"{f}: {'; '.join(exc.problems)}") from None
        out += plugins.load_all(table.modules, origin=f"[plugins] modules of {f}", base=Path(f).parent)
    return out


def main(argv=None, *, exit_quietly: bool = False) -> int:
    """Run the ``fxtsym`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).
    exit_quietly : bool
        The process ends after this call (the console script): leave Ctrl-C ignored on return.

    Returns
    -------
    int
        Exit code: 0 success, 1 a run or check failed (or an internal error), 2 bad input (including
        an unwritable output and an output directory locked by another run), 130 interrupted
        (Ctrl-C, SIGTERM: outputs of earlier runs are left as they were).
    """
    import shlex

    from fxtsym import _io

    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    try:
        preload_plugins(argv)
        # a command line that names a subcommand gets its parser alone; `fxtsym --help`, `--version` and typos
        # get the overview, which imports no subcommand
        command = _command(argv)
        parser = (build_parser(command) if command is not None
                  else overview_parser(epilog=any(a in ("-h", "--help") for a in argv)))
    except ValueError as exc:  # PluginError (also of an installed plugin): named, one line, before any work
        print(f"fxtsym: error: {exc}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    _io._CMD[0] = "fxtsym " + shlex.join(argv)  # what locks and manifests name as the writer
    run = {"done": False, "armed": False}
    previous = _install_interrupts(run)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(INTERRUPTED, file=sys.stderr)
        return 130
    except ValueError as exc:  # ConfigError, UsageError, LockError and the libraries' argument checks
        print(f"fxtsym: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path refused by the system after the preflight (disk full, permissions)
        where = f" {exc.filename}" if exc.filename else ""
        print(f"fxtsym: error: cannot read or write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print("fxtsym: error: out of memory; lower --t-final/--rate or the sizes of the scenario",
              file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: one line, the traceback on request
        if os.environ.get("FXTSYM_TRACEBACK"):
            raise
        print(f"fxtsym: internal error: {type(exc).__name__}: {exc} (FXTSYM_TRACEBACK=1 shows the traceback; "
              f"please report it)", file=sys.stderr)
        return 1
    finally:
        run["done"] = True
        _io._CMD[0] = None
        if not exit_quietly and "hook" in run:
            sys.unraisablehook = run["hook"]
        for sig, old in previous.items():
            # the console command is done: a Ctrl-C while the interpreter shuts down would only print a
            # traceback of the shutdown
            signal.signal(sig, signal.SIG_IGN if exit_quietly and sig == signal.SIGINT else old)


def console() -> None:
    """The ``fxtsym`` console script: :func:`main`, exiting with its code (Ctrl-C ignored after it returns)."""
    sys.exit(main(exit_quietly=True))


#: the one line printed on Ctrl-C or SIGTERM (exit code 130)
INTERRUPTED = "fxtsym: interrupted; earlier outputs intact (a report set is committed whole or not at all)"
#: seconds from an interrupt to the hard exit if the run has not unwound by then
GRACE_S = 1.0


def _install_interrupts(run: dict) -> dict:
    """Ctrl-C and SIGTERM raise ``KeyboardInterrupt`` (staged outputs removed, locks released) and arm a
    watchdog: some library calls catch the exception and go on (CasADi turns it into a caught error),
    so a run still alive :data:`GRACE_S` later exits with 130 itself. Nothing is lost by that exit: a
    report set not committed leaves the previous outputs in place (its staging directory is removed
    by the next writer), and a commit in progress is waited for."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}

    def watchdog():
        import time

        from fxtsym import _io

        time.sleep(GRACE_S)
        while _io.committing() and not run["done"]:
            time.sleep(0.01)
        if not run["done"]:
            print(INTERRUPTED, file=sys.stderr, flush=True)
            os._exit(130)

    def handler(signum, frame):
        if run["armed"]:
            return  # a second Ctrl-C while unwinding: the watchdog ends the run anyway
        run["armed"] = True
        threading.Thread(target=watchdog, name="fxtsym-interrupt", daemon=True).start()
        raise KeyboardInterrupt

    # an interrupt that lands in a finalizer (a weakref callback) is "ignored" by Python with a printed
    # traceback, and the run goes on: the watchdog ends it, so the traceback says nothing; keep it off stderr
    default_hook = sys.unraisablehook

    def unraisable(u):
        if not (run["armed"] and isinstance(u.exc_value, KeyboardInterrupt)):
            default_hook(u)

    sys.unraisablehook, run["hook"] = unraisable, default_hook
    return {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}


if __name__ == "__main__":
    console()
