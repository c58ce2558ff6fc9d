"""``fxtsym export-c``: the command line of the C export."""
from __future__ import annotations

from pathlib import Path

from fxtsym.codegen._build import build_example, find_compiler
from fxtsym.codegen._errors import CompileError, ExportError
from fxtsym.codegen._export import check_out_dir, default_out_dir, export_c, planned_files
from fxtsym.codegen._functions import check_name

__all__ = ["register_cli"]


def _cmd_export(args) -> int:
    from fxtsym import config

    check_name(args.controller)
    scenario = config.load(args.config)
    out_dir = Path(args.out) if args.out else default_out_dir(args.controller)
    check_out_dir(out_dir, planned_files(args.controller, bench=args.bench), args.force)
    if args.build:
        find_compiler(args.cc)
    res = export_c(args.controller, scenario, out_dir, force=args.force, bench=args.bench)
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
    from fxtsym.registry import CONTROLLERS

    p = subparsers.add_parser("export-c", help="generate a standalone C99 library of a controller")
    p.add_argument("--controller", required=True, metavar="NAME",
                   help=f"controller to export: {', '.join(CONTROLLERS)}")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (default: the paper's Section IV)")
    p.add_argument("--out", metavar="DIR", help="output directory (default ./codegen/build/NAME)")
    p.add_argument("--force", action="store_true", help="overwrite existing files in the output directory")
    p.add_argument("--build", action="store_true", help="also run the shipped Makefile (needs a C compiler)")
    p.add_argument("--bench", action="store_true", help="also write the plant and the C benchmark harnesses")
    p.add_argument("--cc", metavar="CC", help="C compiler for --build (default $CC, gcc, clang, cc)")
    p.set_defaults(func=_cmd_export)
