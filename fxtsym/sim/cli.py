"""``fxtsym simulate``: run one controller on a scenario and write the trajectory and a summary.

Writes ``OUT/<controller>.npz`` (every array, uncompressed: writing is then ~0.1 s), ``OUT/<controller>.json``
and, with ``--csv``, ``OUT/<controller>.csv`` (one row per sample: 45 MB and ~10 s for a 60-s 1-kHz run,
which is why it is asked for)::

    {"controller", "rmse": [per axis], "rmse_error": "task-space ... x - x_r ...",
     "rmse_after": {"t0", "values"}, "min_margin", "left_constraints", "max_abs_u",
     "settling_time", "wall_s", ...}

Bad input (unknown controller, invalid config, initial state outside the
constraint set, ...) is refused before the run (exit 2). A run that produces
NaN/inf writes the partial trajectory and a summary with ``"error"``, ``"t_error"``
and exits 1. The three files are one report set (``OUT/simulate-<controller>.manifest.json``
written last, :func:`fxtsym._io.report_set`); a run above ``--max-work`` steps or ``--max-memory``
GB is refused before it starts.
"""
from __future__ import annotations

import sys

__all__ = ["register_cli"]


def _option_problems(args) -> list:
    """Every unusable number among the options, before the scenario is read."""
    from fxtsym._preflight import number_problem

    checks = [number_problem("--rate", args.rate, low=0, unit="Hz"),
              number_problem("--t-final", args.t_final, low=0, unit="s"),
              number_problem("--eps", args.eps, low=0, strict=False),
              number_problem("--rmse-t0", args.rmse_t0, low=0, strict=False, unit="s"),
              number_problem("--settle-tol", args.settle_tol, low=0, unit="m"),
              number_problem("--max-work", args.max_work, low=0),
              number_problem("--max-memory", args.max_memory, low=0, unit="GB")]
    if args.n_sub is not None and args.n_sub < 1:
        checks.append(f"--n-sub must be an integer >= 1, got {args.n_sub}")
    return [c for c in checks if c]


def _cmd_simulate(args) -> int:
    from dataclasses import replace

    from pathlib import Path

    from fxtsym import config
    from fxtsym._io import report_set
    from fxtsym._preflight import check_work, reach_problems, work_estimate

    problems = _option_problems(args)
    if problems:
        raise config.ConfigError(problems)
    scenario = config.load(args.config)
    far = reach_problems(scenario)
    if far:
        raise config.ConfigError([f"{args.config}: {p}" if args.config else p for p in far])
    kw = {k: v for k, v in (("eps", args.eps), ("reg_scope", args.reg_scope)) if v is not None}
    if kw:
        scenario = replace(scenario, controller=replace(scenario.controller, **kw))
    options = scenario.controller
    dt = None if args.rate is None else 1.0 / args.rate
    if args.backend == "c" and args.allow_infeasible:
        raise ValueError("--backend c: the generated C refuses an empty constraint set (status E_BOUND); "
                         "drop --allow-infeasible")
    n_sub = args.n_sub if args.n_sub is not None else (1 if args.control == "zoh" else 4)
    check_work(work_estimate(scenario, args.controller, scenario.sim.t_final if args.t_final is None else args.t_final,
                             scenario.sim.dt if dt is None else dt, n_sub), args.max_work, args.max_memory)
    stem = args.controller
    with report_set(args.out, f"simulate-{stem}", option="--out"):  # checked and locked before the run
        return _run(args, scenario, options, dt, Path(args.out), stem)


def _run(args, scenario, options, dt, out, stem) -> int:
    """The run and its outputs, inside the output directory's report set."""
    from fxtsym import config
    from fxtsym._io import write_json
    from fxtsym.sim import SimulationError, simulate
    from fxtsym.sim._sampling import warning_lines

    try:
        with warning_lines():  # issue 18: a rate too low for the fast modes, one line before the run
            if args.backend == "c":  # the export, library and loop cached (never in the working directory)
                from fxtsym.sim import simulate_c

                res = simulate_c(scenario, args.controller, integrator=args.integrator, control=args.control,
                                 options=options, t_final=args.t_final, dt=dt, n_sub=args.n_sub, check_sampling=True)
            else:
                res = simulate(scenario, args.controller, integrator=args.integrator, control=args.control,
                               options=options, t_final=args.t_final, dt=dt, n_sub=args.n_sub,
                               compile=not args.no_compile and "auto", allow_infeasible=args.allow_infeasible)
        summary, code = res.summary(t0=args.rmse_t0, settle_tol=args.settle_tol), 0
    except config.ConfigError as exc:  # the run's own checks (initial state, bounds along the run)
        if args.config:
            raise config.ConfigError([f"{args.config}: {p}" for p in exc.problems]) from None
        raise
    except SimulationError as exc:
        res = exc.partial
        summary = res.summary(t0=args.rmse_t0, settle_tol=args.settle_tol) if res is not None and len(res) > 1 \
            else {"controller": args.controller}
        summary.update(error=str(exc), t_error=exc.t, left_constraints_t=exc.left_at)
        code = 1
    if res is not None and len(res) > 0:
        res.save_npz(out / f"{stem}.npz", compressed=args.compress)
        if args.csv:
            res.save_csv(out / f"{stem}.csv")
    summary["backend"] = args.backend  # the symbolic casadi.Function or the generated C
    write_json(out / f"{stem}.json", summary)
    rm = ", ".join(f"{v:.3g}" for v in summary.get("rmse", []))
    joint = bool(scenario.plant.urdf)  # joint space: angles and torques
    unit = "rad" if joint else "m" if len(summary.get("rmse", [])) != 3 else "m, m, rad"  # pose tasks: x, y, phi
    msg = (f"{args.controller}: rmse [{rm}] {unit}, min margin {summary.get('min_margin', float('nan')):.3g}"
           f"{' rad' if joint else ''}, max|u| {summary.get('max_abs_u', float('nan')):.3g} {'N m' if joint else 'N'}, wall {summary.get('wall_s', 0):.3f} s -> {out}")
    print(msg)
    if summary.get("left_constraints"):
        print(f"fxtsym: FINDING: left the constraint set at t = {summary['left_constraints_t']} s", file=sys.stderr)
    if code:
        print(f"fxtsym: simulation stopped: {summary['error']}", file=sys.stderr)
    return code


def register_cli(subparsers) -> None:
    """Add ``simulate`` to the ``fxtsym`` command line.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    from fxtsym._preflight import add_work_options
    from fxtsym.laws.registry import names

    CONTROLLERS = names()
    from fxtsym.sim import CONTROL_MODES, INTEGRATORS

    p = subparsers.add_parser("simulate", help="closed-loop simulation of one controller (NPZ + JSON, CSV with --csv)")
    p.add_argument("--controller", required=True, choices=CONTROLLERS)
    p.add_argument("--config", metavar="FILE", help="scenario TOML (default: Section IV / Table I)")
    p.add_argument("--out", metavar="DIR", default="reports/simulate", help="output directory")
    p.add_argument("--integrator", choices=INTEGRATORS, default="rk")
    p.add_argument("--backend", choices=("casadi", "c"), default="casadi",
                   help="controller as the symbolic casadi.Function, or as its generated C (fxtsym export-c) "
                        "loaded with casadi.external")
    p.add_argument("--control", choices=CONTROL_MODES, default=None,
                   help="override [sim] control (default: the scenario's, zoh)")
    p.add_argument("--csv", action="store_true", help="also write the trajectory as CSV (large and slow to write)")
    p.add_argument("--compress", action="store_true", help="compress the NPZ (about 3x smaller, seconds slower)")
    p.add_argument("--t-final", type=float, default=None, help="duration [s] (default: config, 60)")
    p.add_argument("--rate", type=float, default=None, help="control rate [Hz] (default: config, 1000)")
    p.add_argument("--n-sub", type=int, default=None, help="RK4 steps per sample (default 1 zoh, 4 continuous)")
    p.add_argument("--eps", type=float, default=None, help="override [controller] eps, the regularisation of sig(z)^(2q-1) (0 = off)")
    p.add_argument("--reg-scope", choices=("alpha", "all"), default=None, help="override [controller] reg_scope")
    p.add_argument("--rmse-t0", type=float, default=10.0, help="start of rmse_after [s]")
    p.add_argument("--settle-tol", type=float, default=5e-3, help="settling tolerance on max|x - x_r| [m]")
    p.add_argument("--allow-infeasible", action="store_true",
                   help="run even if a bound is <= 0 (readings.kc_sign = 'literal')")
    p.add_argument("--no-compile", action="store_true", help="do not code-generate/compile the loop")
    add_work_options(p)
    p.set_defaults(func=_cmd_simulate)
