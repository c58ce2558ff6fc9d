"""``fxtsym tmax``: the fixed-time constants and ``T_max`` of a scenario file."""
from __future__ import annotations

__all__ = ["register_cli"]


def _cmd_tmax(args) -> int:
    from fxtsym._io import report_set, writable_file
    from fxtsym._preflight import check_work, number_problem, reach_problems, work_estimate
    from fxtsym.bounds._report import format_table, write_report, write_result_json
    from fxtsym.bounds._result import compute
    from fxtsym.bounds._workspace import tmax_problems
    from fxtsym.config import ConfigError, load

    bad = [m for m in (number_problem("--max-work", args.max_work, low=0),
                       number_problem("--max-memory", args.max_memory, low=0, unit="GB")) if m]
    if bad:
        raise ConfigError(bad)
    report = writable_file(args.report, "--report")
    json_path = writable_file(args.json, "--json") if args.json is not None else None
    scenario = load(args.config)
    problems = tmax_problems(scenario, args.v) + [f"{args.config}: {p}" if args.config else p
                                                  for p in reach_problems(scenario)]
    if problems:
        raise ConfigError(problems)
    simulate = scenario.bounds.simulate and not args.no_sim
    if simulate:  # the comparison runs the fixed-time controllers over [sim] t_final, one after the other
        from fxtsym.bounds._simulation import fixed_time_controllers

        check_work(work_estimate(scenario, "fxt-nn", scenario.sim.t_final, scenario.sim.dt,
                                 runs=len(fixed_time_controllers())), args.max_work, args.max_memory)
    # the report, its plot and (if beside them) the JSON are one set: a reader never mixes two runs
    with report_set(report.parent, report.stem, option="--report") as rs:
        json_in_set = json_path is not None and json_path.resolve().parent == rs.out
        res = compute(scenario, v=args.v, source=args.config or "paper (Table I)",
                      simulate=simulate)
        print(format_table(res))
        out = write_report(res, report)
        if json_in_set:
            write_result_json(res, json_path)
    if json_path is not None and not json_in_set:
        write_result_json(res, json_path)
    print(f"-> {out}" + (f", {args.json}" if args.json else ""))
    return 0


def register_cli(subparsers) -> None:
    """Add ``fxtsym tmax [--config FILE] [--v V] [--json PATH] [--report PATH] [--no-sim]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    from fxtsym._preflight import add_work_options

    t = subparsers.add_parser("tmax", help="fixed-time constants lambda1..6, alpha, beta, sigma, T_max from the gains")
    t.add_argument("--config", metavar="FILE", help="scenario TOML (its [bounds] table: the assumptions); "
                                                    "default: the paper's fxtsym/data/paper.toml")
    t.add_argument("--v", type=float, default=None, help="Lemma 1's v in (0, 1] (default 0.5, or [bounds] v)")
    t.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    t.add_argument("--report", default="reports/tmax.md", help="Markdown report path (plot beside it)")
    t.add_argument("--no-sim", action="store_true", help="skip the comparison with fxtsym.sim runs")
    add_work_options(t)
    t.set_defaults(func=_cmd_tmax)
