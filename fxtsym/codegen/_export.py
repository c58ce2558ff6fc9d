"""``export_c``: write one controller's C99 library, header, build files and example, atomically.

The output directory, the file list and the controller name are checked before
any work; every file is written to a temporary name in the output directory and
moved into place with ``os.replace``, so a failed export never leaves a
half-written file. The same controller and scenario give the same bytes.
"""
from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from fxtsym._io import atomic_path
from fxtsym.codegen._c_code import STATUS, c_sources, template_values
from fxtsym.codegen._errors import ExportError
from fxtsym.codegen._functions import (GAIN_LIMIT, TAU_LIMIT, UPDATE_SCHEME, ExportOptions, check_name,
                                       check_options, controller_code, prefix_of)
from fxtsym.codegen._twins import format_rows, measured_rows

__all__ = ["DEFAULT_OUT", "ExportResult", "default_out_dir", "planned_files", "check_out_dir", "sx_op_counts",
           "export_c"]

#: default output folder, relative to the current directory (``<DEFAULT_OUT>/<name>``)
DEFAULT_OUT = Path("codegen") / "build"


def default_out_dir(name: str) -> Path:
    """Where ``export-c`` writes without ``--out``.

    Parameters
    ----------
    name : str
        Controller name.

    Returns
    -------
    pathlib.Path
        ``./codegen/build/<name>`` relative to the current working directory.
    """
    return DEFAULT_OUT / name


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    out_dir : pathlib.Path
    prefix : str
    files : tuple of pathlib.Path
        Every file written (sorted).
    code : ControllerCode
    manifest : dict
        Sizes, instruction counts and the SHA-256 of every file (also in ``fxtsym_export.json``).
    """

    out_dir: Path
    prefix: str
    files: tuple
    code: object = field(repr=False)
    manifest: dict = field(repr=False)


def planned_files(name: str, *, bench: bool = False) -> list:
    """Names of the files :func:`export_c` writes for ``name`` (known before any work).

    Parameters
    ----------
    name : str
        Controller name.
    bench : bool
        Include the benchmark files.

    Returns
    -------
    list of str
        Sorted file names.
    """
    p = prefix_of(name)
    files = [f"{p}_casadi.c", f"{p}_casadi.h", f"{p}.h", f"{p}_cdef.h", f"{p}.c", "main.c", "Makefile", "CMakeLists.txt",
             "example_input.txt", "fxtsym_export.json"]
    if bench:
        files += [f"{p}_plant_casadi.c", f"{p}_plant_casadi.h", "bench_step.c", "bench_scenario.c"]
    return sorted(files)


def check_out_dir(out_dir, names: list, force: bool) -> None:
    """Refuse an unusable output directory, or files that would be overwritten without ``force``.

    Parameters
    ----------
    out_dir : path
        Output directory (need not exist; its nearest existing parent must be writable).
    names : list of str
        Files that will be written.
    force : bool
        Allow overwriting.

    Raises
    ------
    ExportError
        ``out_dir`` is a file, is not writable, or holds one of ``names`` without ``force``.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ExportError(f"--out {str(out_dir)!r} exists and is not a directory")
    probe = out_dir
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise ExportError(f"--out {str(out_dir)!r} is not writable (no write permission on {str(probe)!r})")
    if out_dir.is_dir() and not force:
        existing = [nm for nm in names if (out_dir / nm).exists()]
        if existing:
            raise ExportError(f"--out {str(out_dir)!r} already has {', '.join(existing)}; "
                              "pass --force to overwrite")


def _write(path: Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def export_c(name: str, scenario=None, out_dir=None, *, force: bool = False, bench: bool = False,
             controller=None, step: ca.Function | None = None, reference: str = "runtime",
             bounds: str = "auto", gains: str = "compiled", tau_max=None, dt_min: float | None = None,
             dt_max: float | None = None, example_seconds: float = 0.2) -> ExportResult:
    """Generate the C99 library, header, Makefile, CMakeLists.txt and example of controller ``name``.

    Parameters
    ----------
    name : str
        Controller (:func:`fxtsym.laws.registry.names`).
    scenario : fxtsym.config.Scenario, optional
        Default: :func:`fxtsym.config.paper_scenario`.
    out_dir : path, optional
        Default :func:`default_out_dir` (``./codegen/build/<name>``).
    force : bool
        Overwrite existing files of the same names.
    bench : bool
        Also write the plant step (eq1) and the C benchmark harnesses (``bench_step.c``,
        ``bench_scenario.c``).
    controller, step
        See :func:`fxtsym.codegen.controller_code`.
    reference, bounds : {"runtime", "scenario"}, bounds also "auto"
        ``"runtime"``: the desired trajectory (the bound) and its rates are fields of ``<prefix>_inputs``
        (:class:`fxtsym.codegen.ExportOptions`); ``"scenario"``: compiled schedules of ``t``; ``bounds="auto"``
        (default): runtime, except scenario for an IBLF law whose constant bound is taken from the scenario.
    gains : {"compiled", "runtime"}
        ``"runtime"``: the gains are a validated struct in the state (``<prefix>_set_gains``).
    tau_max : sequence of float, optional
        Per-joint torque limits [N m]: tau clipped, status ``SATURATED``.
    dt_min, dt_max : float, optional
        Valid dt range of the update [s] (default ``DT/1000``, ``10 DT``).
    example_seconds : float
        Length of ``example_input.txt`` [s].

    Returns
    -------
    ExportResult

    Raises
    ------
    ExportError
        Unknown controller, contradicting options (:func:`fxtsym.codegen.check_options`), unusable
        output directory, files present without ``force`` (all checked before the controller is
        built), or a failed write.
    """
    from fxtsym import config

    if controller is None:
        check_name(name)
    if not (isinstance(example_seconds, (int, float)) and example_seconds > 0):
        raise ExportError(f"example_seconds must be > 0, got {example_seconds!r}")
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir(name)
    names = planned_files(name, bench=bench)
    check_out_dir(out_dir, names, force)
    scenario = scenario if scenario is not None else config.paper_scenario()
    opts = check_options(ExportOptions(reference, bounds, gains, tau_max, dt_min, dt_max), scenario, name, controller)
    code = controller_code(name, scenario, controller=controller, step=step, options=opts)
    contents = c_sources(code, bench=bench)
    values = template_values(code, contents[f"{code.prefix}_casadi.c"].decode())
    rate = values["rate_hz"]
    header = (f"t q[{code.n}] dq[{code.n}] fe[{code.m}]: {example_seconds:g} s at {rate} Hz, "
              f"arm on x_d(t) + 0.02 [cos 3t, sin 2t] {'rad' if scenario.plant.urdf else 'm'}")
    t = np.arange(int(round(example_seconds / code.dt))) * code.dt
    contents["example_input.txt"] = format_rows(measured_rows(code, t), header).encode()
    o = code.options
    manifest = {
        "controller": name, "prefix": code.prefix, "casadi": ca.__version__, "dt": code.dt, "n": code.n,
        "m": code.m, "n_xa": code.n_xa, "n_W": code.n_W, "check_jacobian": code.check_jacobian,
        "sizes": {"N": code.n, "M": code.m, "NXA": code.n_xa, "NW": code.n_W, "NW_ALLOC": max(1, code.n_W),
                  "NORIGIN": 2},
        "options": {"reference": o.reference, "bounds": o.bounds, "gains": o.gains,
                    "tau_max": None if o.tau_max is None else list(o.tau_max)},
        "dt_min": o.dt_min, "dt_max": o.dt_max, "tau_limit": TAU_LIMIT, "w_limit": code.w_limit,
        "gain_limit": GAIN_LIMIT, "stack_bytes": values["stack_bytes"], "inputs": list(code.input_names),
        "gains": list(code.gain_names), "origin": list(code.origin),
        "det_tol": code.det_tol, "update_scheme": UPDATE_SCHEME, "status": STATUS,
        "functions": {f.name(): {"n_instructions": int(f.n_instructions()), "sz_w": int(f.sz_w()),
                                 **sx_op_counts(f)} for f in code.functions()},
        "files": {k: hashlib.sha256(v).hexdigest() for k, v in sorted(contents.items())},
    }
    contents["fxtsym_export.json"] = (json.dumps(manifest, indent=2, sort_keys=True) + "\n").encode()
    if sorted(contents) != names:
        raise AssertionError(f"planned files {names} != generated {sorted(contents)}")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        for k in names:
            _write(out_dir / k, contents[k])
    except OSError as exc:
        raise ExportError(f"cannot write to --out {str(out_dir)!r}: {exc}") from None
    return ExportResult(out_dir, code.prefix, tuple(out_dir / k for k in names), code, manifest)


def sx_op_counts(f: ca.Function) -> dict:
    """Instruction statistics of an SX Function per call.

    Parameters
    ----------
    f : casadi.Function
        Any Function (only SX Functions are counted).

    Returns
    -------
    dict
        ``flops``: operations other than loads/stores of inputs, outputs and constants;
        ``transcendental``: those calling libm (exp, log1p, sin, cos, pow, ...);
        ``pow``: real powers ``pow(x, c)`` (OP_POW and OP_CONSTPOW, each a libm ``pow`` call in the C).
        All ``None`` for a non-SX Function.
    """
    if not f.is_a("SXFunction"):
        return {"flops": None, "transcendental": None, "pow": None}
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}
    cheap = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_FABS,
             ca.OP_SIGN, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR,
             ca.OP_IF_ELSE_ZERO, ca.OP_FMIN, ca.OP_FMAX, ca.OP_INV, ca.OP_ASSIGN, ca.OP_SQRT,
             ca.OP_COPYSIGN, ca.OP_FLOOR, ca.OP_CEIL}
    flops = trans = pw = 0
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in skip:
            continue
        flops += 1
        trans += op not in cheap
        pw += op in (ca.OP_POW, ca.OP_CONSTPOW)
    return {"flops": flops, "transcendental": trans, "pow": pw}
