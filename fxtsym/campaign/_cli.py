"""``fxtsym campaign SPEC.toml``: run a campaign and print where its records and summary are."""
from __future__ import annotations

import signal
import sys

__all__ = ["register_cli", "cmd_campaign"]


def _sigterm(signum, frame):
    raise KeyboardInterrupt  # `kill PID` stops like Ctrl-C: finished records kept, exit 130


def cmd_campaign(args) -> int:
    """Run ``fxtsym campaign`` (see :func:`register_cli`).

    Parameters
    ----------
    args : argparse.Namespace

    Returns
    -------
    int
        0 done, 1 a run failed with ``error`` or a worker died, 2 bad input, 130 interrupted.
    """
    from fxtsym.campaign._runner import run_campaign
    from fxtsym.campaign._spec import load_spec

    spec = load_spec(args.spec)
    out = args.out or f"reports/campaigns/{spec.name}"
    old = signal.signal(signal.SIGTERM, _sigterm)
    try:
        res = run_campaign(spec, out, workers=args.workers, scheduler=args.scheduler, limit=args.limit,
                           resume=args.resume, quiet=args.quiet, figures=not args.no_figures)
    except KeyboardInterrupt:  # before the runs started, or a third Ctrl-C while stopping
        print(f"fxtsym: interrupted; the finished runs (if any) are in {out}/runs.jsonl, continue with --resume",
              file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old)
    counts = ", ".join(f"{k} {v}" for k, v in res.counts.items() if v)
    print(f"{spec.name}: {len(res.records)} of {res.total} runs recorded ({counts}); {res.new} run now in "
          f"{res.wall_s:.1f} s -> {res.out}/runs.jsonl, summary.md")
    if res.interrupted:
        print(f"fxtsym: interrupted: {len(res.records)} finished runs kept; continue with --resume",
              file=sys.stderr)
        return 130
    if res.failure:
        print(f"fxtsym: {res.failure}", file=sys.stderr)
        return 1
    return 1 if res.counts.get("error") else 0


def register_cli(sub) -> None:
    """Add ``campaign`` to the ``fxtsym`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    p = sub.add_parser("campaign", help="sweep a scenario over axes, controllers and Monte Carlo seeds, in parallel",
                       description="Run a campaign spec (a base scenario, axes over dotted parameter paths, "
                                   "controllers, Monte Carlo seeds): one JSON record per run in OUT/runs.jsonl, "
                                   "OUT/summary.md and figures.")
    p.add_argument("spec", metavar="SPEC.toml", help="campaign spec (see fxtsym/data/campaigns/)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: the core count; 0 = in this process)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler, e.g. tcp://host:8786 (needs pip install 'fxtsym[dask]')")
    p.add_argument("--limit", type=int, default=None, metavar="N", help="run only the first N runs (smoke run)")
    p.add_argument("--resume", action="store_true", help="continue the finished runs in --out (same spec only)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: reports/campaigns/NAME)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="write summary.md but no figures")
    p.set_defaults(func=cmd_campaign)
