"""``fxtsym validate --plant mujoco``: the exported C controller on MuJoCo, against ``fxtsym simulate``.

Writes ``OUT/c/`` (the export and its build, as ``fxtsym export-c --build``), ``OUT/validate-<controller>.json``
(:attr:`fxtsym.validate.Validation.report`), ``OUT/validate-<controller>.md`` and
``OUT/validate-<controller>.npz`` (both runs on the samples: ``t``, ``q_mujoco``, ``q_fxtsym``, ``dq_*``,
``tau_mujoco``, ``tau_fxtsym``, ``x_r_*``, ``dx_r_*``, ``x_d``, ``lower``, ``upper``, ``fe``, ``status``), one
report set (``OUT/validate-<controller>.manifest.json`` last). Bad input (a scenario that is not a URDF robot, MuJoCo or
adam not installed, ``--t-final`` not a positive multiple of ``dt``, an unwritable ``--out``, no C compiler or
no ``make``) is refused before any long work with exit code 2 and one line. Exit code 1: the loop stopped (a
status of the library other than OK/SATURATED, or a non-finite MuJoCo state); the report is written.
"""
from __future__ import annotations

import sys

__all__ = ["register_cli"]


def _cmd_validate(args) -> int:
    from pathlib import Path

    from fxtsym import config
    from fxtsym._io import report_set, writable_dir
    from fxtsym._preflight import check_work, number_problem, work_estimate
    from fxtsym.codegen import check_name, check_options, find_compiler, ExportOptions
    from fxtsym.validate._mujoco import check_request

    problems = [p for p in (number_problem("--t-final", args.t_final, low=0, unit="s"),
                            number_problem("--max-work", args.max_work, low=0),
                            number_problem("--max-memory", args.max_memory, low=0, unit="GB")) if p]
    for opt, v in (("--n-sub", args.n_sub), ("--substeps", args.substeps)):
        if v is not None and v < 1:
            problems.append(f"{opt} must be an integer >= 1, got {v}")
    if problems:
        raise ValueError("; ".join(problems))
    check_name(args.controller)
    scenario = config.load(args.config)
    where = f"{args.config}: " if args.config else ""
    problems = check_request(scenario, args.controller, t_final=args.t_final, n_sub=args.n_sub,
                             substeps=args.substeps)
    if problems:
        raise ValueError(where + "; ".join(problems))
    check_options(ExportOptions(), scenario, args.controller)
    find_compiler(args.cc)
    import shutil

    if shutil.which("make") is None:
        raise ValueError("'make' not found: validate builds the C library with the shipped Makefile; install make")
    t_final = scenario.sim.t_final if args.t_final is None else args.t_final
    substeps = args.n_sub if args.substeps is None else args.substeps
    check_work(work_estimate(scenario, args.controller, t_final, scenario.sim.dt, args.n_sub + substeps),
               args.max_work, args.max_memory)
    out = Path(args.out)
    writable_dir(out, "--out")
    with report_set(out, f"validate-{args.controller}", option="--out"):  # checked and locked before the work
        return _run(args, scenario, out, t_final, substeps)


def _run(args, scenario, out, t_final, substeps) -> int:
    """The validation and its outputs, inside the output directory's report set."""
    import time

    import numpy as np

    from fxtsym import config
    from fxtsym._io import atomic_path, write_json, write_text
    from fxtsym.sim._sampling import warning_lines
    from fxtsym.validate._mujoco import report_markdown, validate_mujoco

    t0 = time.perf_counter()
    try:
        with warning_lines():
            v = validate_mujoco(scenario, args.controller, out / "c", t_final=t_final, n_sub=args.n_sub,
                                substeps=substeps, cc=args.cc, compile=not args.no_compile and "auto")
    except config.ConfigError as exc:  # fxtsym simulate's own refusals (initial state, bounds along the run)
        if args.config:
            raise config.ConfigError([f"{args.config}: {p}" for p in exc.problems]) from None
        raise
    rep = v.report
    rep["config"] = str(args.config) if args.config else None
    rep["wall_s"]["total"] = time.perf_counter() - t0
    stem = f"validate-{args.controller}"
    run, res = v.run, v.reference
    K = min(len(run), len(res.t))
    arrays = {"t": run.t[:K], "q_mujoco": run.q[:K], "q_fxtsym": res.q[:K], "dq_mujoco": run.dq[:K],
              "dq_fxtsym": res.dq[:K], "tau_mujoco": run.tau[:K], "tau_fxtsym": res.tau[:K],
              "x_r_mujoco": run.x_r[:K], "x_r_fxtsym": res.x_r[:K], "dx_r_mujoco": run.dx_r[:K],
              "dx_r_fxtsym": res.dx_r[:K], "x_d": run.x_d[:K], "lower": res.lower[:K],
              "upper": res.upper[:K], "fe": run.fe[:K], "status": run.status[:K]}
    with atomic_path(out / f"{stem}.npz") as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
    write_json(out / f"{stem}.json", rep)
    write_text(out / f"{stem}.md", report_markdown(rep))
    c, a, d = rep["comparison"], rep["model_agreement"], rep["one_sample_defect"]
    j = int(np.argmax(c["q_diff_max"]))
    held = "held" if c["constraints"]["held_mujoco"] else "LEFT"
    print(f"{args.controller} on MuJoCo {rep['mujoco_version']}: max|q_mujoco - q_fxtsym| "
          f"{c['q_diff_max_all']:.3g} rad "
          f"({c['joints'][j]}; {c['q_diff_max_before_part']:.3g} until the references part"
          + (f" at t = {c['references_part_t']:g} s" if c["references_part_t"] is not None else "")
          + f"), model |dM| {a['max_abs_M_diff']:.2g} |dbias| {a['max_abs_bias_diff']:.2g} N m, one-sample "
          f"{d['max_abs_q'] if d['max_abs_q'] is not None else float('nan'):.2g} rad, constraints {held} "
          f"(min margin {c['constraints']['min_margin_mujoco']:.3g} rad), max|tau| "
          f"{max(c['max_abs_tau']['mujoco']):.4g} N m, wall {rep['wall_s']['total']:.1f} s -> {out}")
    if not c["constraints"]["held_mujoco"]:
        print(f"fxtsym: FINDING: MuJoCo's arm left the constraint set at t = {c['constraints']['first_violation_t']} s",
              file=sys.stderr)
    if rep["status"]["first_failure"] is not None:
        print(f"fxtsym: the loop stopped: {rep['status']['first_failure']['message']}", file=sys.stderr)
        return 1
    return 0


def register_cli(subparsers) -> None:
    """Add ``validate`` to the ``fxtsym`` command line.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    from fxtsym._preflight import add_work_options
    from fxtsym.laws.registry import names

    p = subparsers.add_parser("validate", help="run the exported C controller on an independent plant (MuJoCo) "
                                                "and compare with fxtsym simulate")
    p.add_argument("--plant", required=True, choices=("mujoco",), help="the independent plant")
    p.add_argument("--controller", required=True, choices=names(), metavar="NAME",
                   help=f"controller: {', '.join(names())}")
    p.add_argument("--config", metavar="FILE", help="scenario TOML with a URDF [plant]")
    p.add_argument("--out", metavar="DIR", default="reports/validate",
                   help="output directory (the C library goes to DIR/c)")
    p.add_argument("--t-final", type=float, default=None, help="duration [s], a multiple of dt (default: config)")
    p.add_argument("--n-sub", type=int, default=1,
                   help="RK4 steps per sample of fxtsym simulate (default 1, its ZOH default) and of MuJoCo")
    p.add_argument("--substeps", type=int, default=None,
                   help="MuJoCo RK4 steps per sample, timestep dt/substeps (default: --n-sub, the same scheme)")
    p.add_argument("--cc", metavar="CC", help="C compiler for the build (default $CC, gcc, clang, cc)")
    p.add_argument("--no-compile", action="store_true", help="do not compile fxtsym simulate's loop")
    add_work_options(p)
    p.set_defaults(func=_cmd_validate)
