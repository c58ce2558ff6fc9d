"""``fxtsym verify``: the command line of the claims verifier."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from fxtsym.cli import UsageError

__all__ = ["register_cli"]


def _cmd_verify(args) -> int:
    from fxtsym import verify
    from fxtsym.claims import all_claims, certificate_specs, design_claims
    from fxtsym.config import load

    if args.samples < 10 and not (args.certify and args.samples == 0):
        raise UsageError(f"--samples must be >= 10 (or 0 with --certify: certification alone), got {args.samples}")
    if args.budget is not None and not args.certify:
        raise UsageError("--budget needs --certify")
    budget = 480.0 if args.budget is None else args.budget
    if not budget > 0:
        raise UsageError(f"--budget must be > 0 seconds, got {args.budget}")
    from fxtsym._io import writable_file

    for opt, path in (("--report", args.report), ("--json", args.json)):
        if path is not None:
            writable_file(path, opt)  # before the claims run: not a directory, its directory creatable and writable
    if args.config is not None and not Path(args.config).is_file():
        raise UsageError(f"--config {args.config}: no such file")
    scenario = load(args.config)  # ConfigError (a ValueError) names the table and key, before any work
    # the catalogue is whatever the loaded plugins register (installed ones, --plugin, [plugins] modules):
    # their declared claim modules are imported here, a broken one is a PluginError (exit 2) before any check
    plugin_claims = all_claims()
    specs = certificate_specs() if args.certify else None
    if not plugin_claims:  # a bare engine: not an error, the design claims still have something to check
        print("fxtsym: no loaded plugin registers claims (installed plugins are off with FXTSYM_ENTRY_POINTS=0; "
              "--plugin adds one)" + ("" if args.only else ": checking the scenario's design claims only"),
              file=sys.stderr)
    claims = plugin_claims + design_claims()
    t0 = time.perf_counter()

    def progress(c, r):
        if not args.quiet:
            print(f"  {c.id:<26} {r.status:<12} {r.method}", file=sys.stderr)

    try:
        if args.samples == 0:
            results = [(c, verify.Result("unchecked", "not sampled (--samples 0)"), 0.0)
                       for c in verify.select(claims, args.only)]
        else:
            results = verify.run(claims, samples=args.samples, seed=args.seed, only=args.only, progress=progress,
                                 scenario=scenario)
    except verify.UnknownClaimError as exc:
        raise UsageError(str(exc.args[0] if exc.args else exc)) from None
    certs = None
    if args.certify:
        def cprogress(c, cert):
            if not args.quiet:
                print(f"  {c.id:<26} {cert['status']:<15} {cert['method'][:40]} {cert['seconds']:.1f} s",
                      file=sys.stderr)

        sampled = None if args.samples == 0 else results
        certs = verify.certify_results(sampled or [(c, None, 0.0) for c, _, _ in results], specs,
                                       budget=budget, progress=cprogress)
    wall = time.perf_counter() - t0
    out = Path(args.report)
    plugins = getattr(args, "plugin", None) or []  # the --plugin values: the report's command line repeats them
    verify.write_markdown(results, out, samples=args.samples, seed=args.seed, wall=wall, scenario=args.config,
                          certificates=certs, plugins=plugins)
    if args.json:
        verify.write_json(results, Path(args.json), scenario=args.config, certificates=certs)
    counts = {s: sum(1 for _, r, _ in results if r.status == s) for s in verify.STATUSES}
    line = f"{len(results)} claims: " + ", ".join(f"{n} {s}" for s, n in counts.items())
    if certs is not None:
        from fxtsym.certify import CERT_STATUSES

        cc = {s: sum(1 for x in certs.values() if x["status"] == s) for s in CERT_STATUSES}
        line += "; certificates: " + ", ".join(f"{n} {s}" for s, n in cc.items())
        nodom = [i for i, x in certs.items() if x["status"] == "no-domain"]
        if nodom:
            print(f"fxtsym: {len(nodom)} claim(s) state no certification domain: {', '.join(nodom)}",
                  file=sys.stderr)
    print(line + f" in {wall:.1f} s -> {out}")
    errors = verify.count_errors(results)
    if errors:
        print(f"fxtsym: {errors} check(s) could not run (status unchecked, method 'error')", file=sys.stderr)
        return 1
    return 0


def register_cli(sub) -> None:
    """Add ``verify`` to the ``fxtsym`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    v = sub.add_parser("verify", help="check every claim of the loaded plugins (the paper's formulas; --plugin "
                                      "adds yours), and the design claims of a scenario, against an independent "
                                      "computation")
    v.add_argument("--samples", type=int, default=100_000, help="samples per numeric claim (default 1e5)")
    v.add_argument("--seed", type=int, default=0, help="seed of the samplers")
    v.add_argument("--config", metavar="FILE", default=None,
                   help="scenario TOML whose design (barrier, stabilising function, arm) the design.* claims "
                        "check (default: the paper's); the plugins' claims are checked as printed either way")
    v.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    v.add_argument("--only", nargs="+", metavar="ID",
                   help="claim ids (or label prefixes) to run, a plugin's as well; 'design' runs the design claims "
                        "only")
    v.add_argument("--report", default="reports/derivations.md", help="Markdown report path")
    v.add_argument("--quiet", action="store_true", help="no per-claim progress lines")
    v.add_argument("--certify", action="store_true",
                   help="also prove each inequality/identity claim on its stated domain by interval branch and "
                        "bound in arb (certified / refuted / partial / not-applicable / no-domain); "
                        "with --samples 0, certification alone")
    v.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                   help="wall-time budget of --certify for all claims together (default 480); "
                        "a claim whose share runs out is reported partial")
    v.set_defaults(func=_cmd_verify)
