"""Command line: ``fxtsym verify | simulate | reproduce | tmax | export-c``.

Each subcommand validates its arguments before any long work and exits with a
one-line message naming the bad parameter (exit code 2) instead of a traceback.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

__all__ = ["main"]


class UsageError(Exception):
    """Bad input: printed as ``fxtsym: error: ...`` with exit code 2."""


def _cmd_verify(args) -> int:
    from derivations import all_claims
    from fxtsym import verify

    if args.samples < 10:
        raise UsageError(f"--samples must be >= 10, got {args.samples}")
    claims = all_claims()
    t0 = time.perf_counter()

    def progress(c, r):
        if not args.quiet:
            print(f"  {c.id:<22} {r.status:<12} {r.method}", file=sys.stderr)

    try:
        results = verify.run(claims, samples=args.samples, seed=args.seed, only=args.only, progress=progress)
    except verify.UnknownClaimError as exc:
        raise UsageError(str(exc)) from None
    wall = time.perf_counter() - t0
    out = Path(args.report)
    verify.write_markdown(results, out, samples=args.samples, seed=args.seed, wall=wall)
    if args.json:
        verify.write_json(results, Path(args.json))
    counts = {s: sum(1 for _, r, _ in results if r.status == s) for s in verify.STATUSES}
    print(f"{len(results)} claims: " + ", ".join(f"{n} {s}" for s, n in counts.items())
          + f" in {wall:.1f} s -> {out}")
    errors = verify.count_errors(results)
    if errors:
        print(f"fxtsym: {errors} check(s) could not run (status unchecked, method 'error')", file=sys.stderr)
        return 1
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fxtsym", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    v = sub.add_parser("verify", help="check every formula of the paper against an independent computation")
    v.add_argument("--samples", type=int, default=100_000, help="samples per numeric claim (default 1e5)")
    v.add_argument("--seed", type=int, default=0, help="seed of the samplers")
    v.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    v.add_argument("--only", nargs="+", metavar="ID", help="claim ids (or label prefixes) to run")
    v.add_argument("--report", default="reports/derivations.md", help="Markdown report path")
    v.add_argument("--quiet", action="store_true", help="no per-claim progress lines")
    v.set_defaults(func=_cmd_verify)
    for register in _extensions():
        register(sub)
    return p


def _extensions():
    """Subcommands of other modules (each exposes ``register_cli(subparsers)``)."""
    import importlib

    regs = []
    for mod in ("fxtsym.sim_cli", "fxtsym.reproduce", "fxtsym.bounds", "fxtsym.codegen"):
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:
                raise
            continue
        if hasattr(m, "register_cli"):
            regs.append(m.register_cli)
    return regs


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (UsageError, ValueError) as exc:
        print(f"fxtsym: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
