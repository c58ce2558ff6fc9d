"""Command line of fxtsym: verify, simulate, reproduce, tmax, export-c.

Every subcommand is registered in :data:`SUBCOMMANDS` (one place); each validates its arguments
and the scenario before any long work and exits with a message naming the bad parameter
(exit code 2) instead of a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

#: modules that add a subcommand with ``register_cli(subparsers)``, in the order of ``fxtsym --help``
SUBCOMMANDS = ("fxtsym.verify._cli", "fxtsym.sim_cli", "fxtsym.reproduce", "fxtsym.bounds", "fxtsym.tuning", "fxtsym.codegen",
               "fxtsym.campaign")


class UsageError(ValueError):
    """Bad input: printed as ``fxtsym: error: ...`` with exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    """The ``fxtsym`` argument parser with every subcommand of :data:`SUBCOMMANDS`.

    Returns
    -------
    argparse.ArgumentParser
    """
    from fxtsym import __version__

    p = argparse.ArgumentParser(prog="fxtsym", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"fxtsym {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for mod in SUBCOMMANDS:
        importlib.import_module(mod).register_cli(sub)
    return p


def main(argv=None) -> int:
    """Run the ``fxtsym`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code: 0 success, 1 a run or check failed, 2 bad input.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:  # ConfigError, UsageError and the libraries' argument checks
        print(f"fxtsym: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
