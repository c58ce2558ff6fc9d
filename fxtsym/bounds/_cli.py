"""``fxtsym tmax``: the fixed-time constants and ``T_max`` of a scenario file."""
from __future__ import annotations

from pathlib import Path

__all__ = ["register_cli"]


def _cmd_tmax(args) -> int:
    from fxtsym.bounds._report import format_table, write_report, write_result_json
    from fxtsym.bounds._result import compute
    from fxtsym.bounds._workspace import tmax_problems
    from fxtsym.config import ConfigError, load

    for opt, path in (("--report", args.report), ("--json", args.json)):
        if path is not None and Path(path).is_dir():
            raise ValueError(f"{opt} {path} is a directory, not a file")
    scenario = load(args.config)
    problems = tmax_problems(scenario, args.v)
    if problems:
        raise ConfigError(problems)
    res = compute(scenario, v=args.v, source=args.config or "paper (Table I)",
                  simulate=scenario.bounds.simulate and not args.no_sim)
    print(format_table(res))
    out = write_report(res, args.report)
    if args.json:
        write_result_json(res, args.json)
    print(f"-> {out}" + (f", {args.json}" if args.json else ""))
    return 0


def register_cli(subparsers) -> None:
    """Add ``fxtsym tmax [--config FILE] [--v V] [--json PATH] [--report PATH] [--no-sim]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    t = subparsers.add_parser("tmax", help="fixed-time constants lambda1..6, alpha, beta, sigma, T_max from the gains")
    t.add_argument("--config", metavar="FILE", help="scenario TOML (its [bounds] table: the assumptions); "
                                                    "default: the paper's fxtsym/data/paper.toml")
    t.add_argument("--v", type=float, default=None, help="Lemma 1's v in (0, 1] (default 0.5, or [bounds] v)")
    t.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    t.add_argument("--report", default="reports/tmax.md", help="Markdown report path (plot beside it)")
    t.add_argument("--no-sim", action="store_true", help="skip the comparison with fxtsym.sim runs")
    t.set_defaults(func=_cmd_tmax)
