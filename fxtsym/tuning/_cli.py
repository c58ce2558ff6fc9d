"""``fxtsym design``: gains from targets (settling bound, residual set, actuator limit), checked in the loop."""
from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["register_cli"]



def _num(x, unit: str) -> str:
    """``x`` with 4 significant digits and its unit, or ``n/a`` (a loop that did not run)."""
    return "n/a" if x is None else f"{x:.4g} {unit}"

def _u_max(text: str):
    """``--u-max``: a number, comma-separated numbers (one per axis) or ``urdf``."""
    import argparse

    if text.strip() == "urdf":
        return "urdf"
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, comma-separated numbers or 'urdf', got {text!r}") from None
    return vals[0] if len(vals) == 1 else tuple(vals)


def _cmd_design(args) -> int:
    from fxtsym._io import report_set
    from fxtsym._preflight import check_work, work_estimate
    from fxtsym.config import ConfigError, load
    from fxtsym.tuning._design import design
    from fxtsym.tuning._report import write_outputs
    from fxtsym.tuning._targets import EXIT_FEASIBLE, EXIT_INFEASIBLE, DesignTargets

    try:  # every option is checked before the scenario is read or any work starts
        targets = DesignTargets(t_max=args.t_max, residual_error=args.residual_error, u_max=args.u_max,
                                bound=args.bound, controller=args.controller, pareto=args.pareto)
    except ConfigError as exc:
        raise ValueError("; ".join(exc.problems)) from None
    scenario = load(args.config)
    problems = targets.problems(scenario)
    if problems:
        raise ValueError("; ".join(problems))
    # each checking run of the loop is one [sim] horizon: its size is bounded like simulate's
    check_work(work_estimate(scenario, targets.controller, scenario.sim.t_final, scenario.sim.dt),
               args.max_work, args.max_memory)
    # checked, created and locked before the design; its four files are committed as one set
    with report_set(args.out, "design", option="--out"):
        res = design(scenario, targets, source=args.config or "paper (Table I)",
                     progress=None if args.quiet else (lambda s: print("  " + s, file=sys.stderr)))
        paths = write_outputs(res, Path(args.out))
    c, lp = res.certified, res.loop
    ux, uu = ("rad", "N m") if scenario.plant.urdf else ("m", "N")  # joint space: angles and torques
    print(f"{res.verdict}: {targets.bound} bound {c['T_bound']:.6g} s (T_max {c['T_max']:.6g} s, T_tight "
          f"{c['T_tight']:.6g} s), |z1| bound {c['z1_bound']:.4g} {ux} (E = {res.E:.4g} {ux}), simulated max |u| "
          f"{_num(lp.get('max_abs_u'), uu)} (U = {targets.u_text(scenario)}), settles to 1 mm "
          f"{'at ' + _num(lp.get('t_settle_1mm'), 's') if lp.get('t_settle_1mm') is not None else 'never'}; "
          f"{res.wall_s:.1f} s")
    for b in res.binding:
        print("binding: " + b)
    print(f"-> {paths['toml']}, {paths['md']}, {paths['json']}" + (f", {paths['png']}" if paths["png"] else ""))
    return EXIT_FEASIBLE if res.verdict == "feasible" else EXIT_INFEASIBLE


def register_cli(subparsers) -> None:
    """Add ``fxtsym design --t-max T [--config FILE] [--residual-error E] [--u-max U] [--bound B]
    [--controller C] [--pareto N] [--out DIR]``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    d = subparsers.add_parser("design", help="gains from targets: certified settling bound, residual set inside "
                                             "the constraint set, simulated actuator limit (IPOPT, checked in the loop)")
    d.add_argument("--config", metavar="FILE", help="scenario TOML: plant, constraints, [bounds] assumptions; its "
                                                    "gains are the start point (default: the paper's)")
    d.add_argument("--t-max", type=float, required=True, metavar="T", help="settling-time bound to certify [s]")
    d.add_argument("--residual-error", type=float, default=None, metavar="E",
                   help="bound on |z1_i| implied by the residual set [m] (default and maximum: min_t k_c_i)")
    d.add_argument("--u-max", type=_u_max, default=500.0, metavar="U",
                   help="simulated max |u_i| allowed [N; N m in joint space]: a number, one per axis (comma-separated), "
                        "or 'urdf' for a URDF plant's effort limits (default 500)")
    d.add_argument("--bound", default="classical", help="classical (Lemma 1's T_max) or tight (T*/v)")
    d.add_argument("--controller", default="fxt-nn", help="fxt-nn (Theorem 2, default) or fxt (Theorem 1)")
    d.add_argument("--pareto", type=int, default=4, metavar="N",
                   help="designs in the sweep T/4 .. 4T for the Pareto plot (default 4, 0: none)")
    d.add_argument("--out", default="reports/design", metavar="DIR",
                   help="output directory: designed.toml, design.md, design.json, pareto.png")
    d.add_argument("--quiet", action="store_true", help="no progress lines")
    from fxtsym._preflight import add_work_options

    add_work_options(d)
    d.set_defaults(func=_cmd_design)
