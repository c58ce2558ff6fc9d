"""``fxtsym export-c``: the command line of the C export."""
from __future__ import annotations

from pathlib import Path

from fxtsym._io import report_set
from fxtsym.codegen._build import build_example, find_compiler
from fxtsym.codegen._errors import CompileError, ExportError
from fxtsym.codegen._export import check_out_dir, default_out_dir, export_c, planned_files
from fxtsym.codegen._functions import ExportOptions, check_name, check_options

__all__ = ["register_cli"]


def _tau_max(text):
    if text is None:
        return None
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ExportError(f"--tau-max must be comma-separated numbers (one per joint, N m), got {text!r}") from None


def _cmd_export(args) -> int:
    from fxtsym import config

    check_name(args.controller)
    scenario = config.load(args.config)
    opts = ExportOptions(args.reference, args.bounds, args.gains, _tau_max(args.tau_max), args.dt_min, args.dt_max)
    resolved = check_options(opts, scenario, args.controller)
    out_dir = Path(args.out) if args.out else default_out_dir(args.controller)
    check_out_dir(out_dir, planned_files(args.controller, bench=args.bench), args.force)
    if args.build:
        find_compiler(args.cc)
    # the sources are one set (export.manifest.json last), written under the directory's lock; the
    # Makefile runs on the committed set
    with report_set(out_dir, "export", option="--out"):
        res = export_c(args.controller, scenario, out_dir, force=args.force, bench=args.bench,
                       reference=args.reference, bounds=resolved.bounds, gains=args.gains, tau_max=opts.tau_max,
                       dt_min=args.dt_min, dt_max=args.dt_max)
    print(f"{res.prefix}: {len(res.files)} files -> {res.out_dir}")
    if args.build:
        try:
            main = build_example(res.out_dir, cc=args.cc)
        except CompileError as exc:
            raise ExportError(f"the shipped Makefile failed in {str(res.out_dir)!r}: {exc}") from None
        print(f"built {main} and lib{res.prefix}.a/.so with the shipped Makefile")
    return 0


def register_cli(subparsers) -> None:
    """Add ``export-c`` to the ``fxtsym`` command line.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``add_subparsers()`` object of the ``fxtsym`` parser.
    """
    from fxtsym.laws.registry import names

    CONTROLLERS = names()

    p = subparsers.add_parser("export-c", help="generate a standalone C99 library of a controller")
    p.add_argument("--controller", required=True, metavar="NAME",
                   help=f"controller to export: {', '.join(CONTROLLERS)}")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (default: the paper's Section IV)")
    p.add_argument("--out", metavar="DIR", help="output directory (default ./codegen/build/NAME)")
    p.add_argument("--force", action="store_true", help="overwrite existing files in the output directory")
    p.add_argument("--build", action="store_true", help="also run the shipped Makefile (needs a C compiler)")
    p.add_argument("--bench", action="store_true", help="also write the plant and the C benchmark harnesses")
    p.add_argument("--cc", metavar="CC", help="C compiler for --build (default $CC, gcc, clang, cc)")
    p.add_argument("--reference", choices=("runtime", "scenario"), default="runtime",
                   help="x_d, dx_d, ddx_d as step inputs (runtime, default) or the scenario's compiled (xd)")
    p.add_argument("--bounds", choices=("auto", "runtime", "scenario"), default="auto",
                   help="the bound k_c and its two rates as step inputs (runtime) or the scenario's (kc); auto "
                        "(default): runtime, except scenario for IBLF whose constant bound is taken from the "
                        "scenario (iblf_bound = min), which contradicts runtime bounds")
    p.add_argument("--gains", choices=("compiled", "runtime"), default="compiled",
                   help="gains compiled in (default) or a validated struct in the state (_set_gains)")
    p.add_argument("--tau-max", metavar="T1,T2,...",
                   help="per-joint torque limits [N m]: tau clipped, status SATURATED (default: no clipping; "
                        "|tau| above the header's TAU_LIMIT is status E_TAU_LIMIT)")
    p.add_argument("--dt-min", type=float, metavar="S", help="smallest dt of the update [s] (default DT/1000)")
    p.add_argument("--dt-max", type=float, metavar="S", help="largest dt of the update [s] (default 10 DT)")
    p.set_defaults(func=_cmd_export)
