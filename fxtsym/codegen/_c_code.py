"""The C99 code target: ``<prefix>_casadi.c/.h`` (CasADi), ``<prefix>.c/.h``, ``main.c``, Makefile, CMakeLists.

The CasADi ``CodeGenerator`` writes the Functions of
:class:`fxtsym.codegen.ControllerCode` into one C file; the hand-written
templates of ``fxtsym/codegen/templates`` (rendered by
:func:`fxtsym.codegen.render_template`) give the status-checked,
allocation-free, reentrant API ``<prefix>_init / _step / _update /
_step_update / _eval`` documented in the generated header (layout, units,
status codes, defined outputs).

Every file, the generated one included, compiles with
``-std=c99 -Wall -Wextra -Werror -pedantic`` and no warning switched off:
CasADi's entry points take ``(iw, w, mem)`` work pointers that a Function
without work vectors never reads, so :func:`generate_casadi` adds
``(void)name;`` for each parameter at the top of every generated function
body (the C idiom for "intentionally unused"; the operations are untouched).
A new target (another language, another API) is a sibling module that
consumes the same :class:`ControllerCode`.
"""
from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

import casadi as ca

from fxtsym.codegen._functions import PLANT_SUBSTEPS, UPDATE_SCHEME
from fxtsym.codegen._render import render_template

__all__ = ["STATUS", "C_TEMPLATES", "BENCH_TEMPLATES", "generate_casadi", "mark_unused_parameters",
           "template_values", "c_sources"]

#: status codes of the C API (same numbers as the ``<PREFIX>_*`` macros of the header)
STATUS = {
    "OK": 0,
    "E_NONFINITE_INPUT": 1,
    "E_BOUND": 2,
    "E_OUTSIDE": 3,
    "E_SINGULAR": 4,
    "E_NONFINITE_OUTPUT": 5,
    "E_NULL": 6,
    "E_EVAL": 7,
}

#: template -> output file (``PREFIX`` stands for the controller's prefix)
C_TEMPLATES = {"controller.h.in": "PREFIX.h", "controller.c.in": "PREFIX.c", "main.c.in": "main.c",
               "Makefile.in": "Makefile", "CMakeLists.txt.in": "CMakeLists.txt"}
#: the benchmark harnesses written with ``bench=True``
BENCH_TEMPLATES = {"bench_step.c.in": "bench_step.c", "bench_scenario.c.in": "bench_scenario.c"}

#: layout notes and SI units of the step Function's inputs/outputs for the header
_DOCS = {
    "t": ("time", "s"),
    "q": ("joint angles", "rad"),
    "dq": ("joint rates", "rad/s"),
    "fe": ("measured human force f_e at the end effector, task frame (eq3)", "N"),
    "xa": ("admittance state [x_r; dx_r] (eq10)", "m; m/s"),
    "W": ("NN weights W_hat, axis i's l weights contiguous (s3_21)", "N"),
    "tau": ("control torque tau_c = J^T u (eq3)", "N m"),
    "u": ("task-space control force f_c (s3_14)/(s3_32)", "N"),
    "dxa": ("rate of xa: [dx_r; ddx_r] (eq10)", "m/s; m/s^2"),
    "dW": ("rate of W (s3_22) / sigma-modification", "N/s"),
    "z1": ("tracking error eta1 - x_r (s3_1)", "m"),
    "z2": ("velocity error eta2 - alpha (s3_1)", "m/s"),
    "alpha": ("stabilising function (s3_9)", "m/s"),
    "dalpha": ("time derivative of alpha", "m/s^2"),
    "x": ("task position eta1 = fk(q) - origin (see the Scenario line: x0, origin; pose tasks: x, y [m], "
          "phi [rad])", "m"),
    "dx": ("end-effector velocity eta2 = J dq (eq2)", "m/s"),
    "x_r": ("reference x_r (eq10)", "m"),
    "dx_r": ("reference velocity", "m/s"),
    "ddx_r": ("reference acceleration from (eq10)", "m/s^2"),
    "x_d": ("desired trajectory (xd)", "m"),
    "k_c": ("bound used by the law (kc) (IBLF: constant; asymmetric: half-width)", "m"),
    "dk_c": ("its time derivative", "m/s"),
    "bound": ("time-varying bound (kc) of the scenario", "m"),
    "lower": ("lower edge of the safety set lower_i < x_i < upper_i (-|k_c| for (kc))", "m"),
    "upper": ("upper edge of the safety set lower_i < x_i < upper_i (|k_c| for (kc))", "m"),
    "V1": ("TVIBLF V1 (s3_2)", "m^2"),
    "V2": ("V2 = 1/2 z2^T Mx z2 (s3_12)", "J"),
    "V3": ("V3 = 1/2 |W_hat|^2 (s3_23, ideal W = 0)", "N^2"),
}

# a function definition of the generated file: return type, name, parameters, opening brace at the end
_DEFINITION = re.compile(r"^(?!\s)(?P<head>[^;{}()#]*?\b\w+\s*)\((?P<params>[^()]*)\)\s*\{\s*$")


def mark_unused_parameters(source: str) -> str:
    """Add ``(void)p;`` for every parameter ``p`` at the top of each function definition of ``source``.

    Parameters
    ----------
    source : str
        C source as CasADi's ``CodeGenerator`` writes it (one definition per line,
        ``{`` at its end).

    Returns
    -------
    str
        The same source with the casts inserted after each definition line; prototypes,
        declarations and statements are untouched.
    """
    out = []
    for line in source.splitlines(keepends=True):
        out.append(line)
        m = _DEFINITION.match(line)
        if m is None:
            continue
        names = []
        for p in m.group("params").split(","):
            p = p.strip()
            if not p or p == "void":
                continue
            names.append(re.findall(r"[A-Za-z_]\w*", p)[-1])
        if names:
            out.append("  " + " ".join(f"(void){nm};" for nm in names) + "\n")
    return "".join(out)


def generate_casadi(functions: list, basename: str) -> dict:
    """CasADi ``CodeGenerator`` output for ``functions`` in one C file and its header.

    Parameters
    ----------
    functions : list of casadi.Function
        Functions to generate (C names = Function names).
    basename : str
        File stem (``<basename>.c``, ``<basename>.h``).

    Returns
    -------
    dict
        ``{file name: bytes}``; the ``.c`` file passed through :func:`mark_unused_parameters`.
    """
    opts = {"with_header": True, "casadi_real": "double", "casadi_int": "long long int", "verbose": False}
    cg = ca.CodeGenerator(basename + ".c", opts)
    for f in functions:
        cg.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + os.sep)
        files = {p.name: p.read_bytes() for p in sorted(Path(tmp).iterdir())}
    c = basename + ".c"
    note = ("/* fxtsym: '(void)p;' marks each parameter used at the top of every function body, so that\n"
            "   -Wextra's -Wunused-parameter holds without a suppression flag. */\n")
    files[c] = (note + mark_unused_parameters(files[c].decode())).encode()
    return files


def _c_double(x: float) -> str:
    r = repr(float(x))
    return r if ("e" in r or "." in r) else r + ".0"


def _tagged(code) -> tuple:
    return (("CTRL", code.ctrl), ("TAU", code.tau), ("UPDATE", code.update), ("BOTH", code.both),
            ("INIT", code.init))


def _sizes(code) -> tuple:
    """Work-array macros (CasADi's sz_* of each Function, at least 1) and the stack bound in bytes."""
    lines, stack = [], 0
    for tag, f in _tagged(code):
        sz = {"ARG": max(1, f.sz_arg()), "RES": max(1, f.sz_res()), "IW": max(1, f.sz_iw()),
              "W": max(1, f.sz_w())}
        for k, v in sz.items():
            lines.append(f"#define {code.prefix.upper()}_{tag}_SZ_{k} {v}")
        stack = max(stack, 8 * (sz["ARG"] + sz["RES"] + sz["IW"] + sz["W"]))
    # + the wrapper's own locals (guards, next state, eval's tau)
    stack += 8 * (2 * code.n + 4 * code.m + code.n_xa + max(1, code.n_W) + 4)
    return "\n".join(lines), stack


def _size_asserts(code) -> str:
    out = []
    for tag, f in _tagged(code):
        for k in ("ARG", "RES", "IW", "W"):
            out.append(f"FXT_ASSERT({tag.lower()}_{k.lower()}, {code.prefix.upper()}_{tag}_SZ_{k} >= "
                       f"{f.name()}_SZ_{k});")
    return "\n".join(out)


def _doc_line(name: str, size: int) -> str:
    what, unit = _DOCS.get(name, ("see fxtsym.controllers", "-"))
    return f" *   {name:<7} [{size:>2}]  {what} [{unit}]"


def _scenario_note(scenario) -> str:
    from fxtsym.task import task_origin

    r = scenario.readings
    ox, oy = task_origin(scenario)
    bounds = "asymmetric lower/upper" if scenario.constraints.asymmetric else "(kc)"
    return (f"masses {list(scenario.masses)} kg, lengths {list(scenario.lengths)} m; task origin "
            f"({ox:.17g}, {oy:.17g}) m in the base frame (reading x0={r.x0}); bounds {bounds}; readings "
            f"kc_sign={r.kc_sign}, theta={r.theta}, alpha_exponent={r.alpha_exponent}, omega={r.omega}, "
            f"model_based_known={r.model_based_known}; barrier "
            f"{scenario.barrier.integrand or 'the paper'}")


def _title(name: str) -> tuple:
    from fxtsym.registry import REGISTRY

    s = REGISTRY.get(name)
    return (s.title, s.description) if s is not None else (name, "")


def template_values(code) -> dict:
    """Placeholder values of every C template for one export.

    Parameters
    ----------
    code : ControllerCode
        The Functions of the export.

    Returns
    -------
    dict
        ``{placeholder: value}`` (title and description from :mod:`fxtsym.registry`).
    """
    step = code.step
    P = code.prefix.upper()
    args_doc = [" * Inputs of _step/_update/_eval (CasADi step Function inputs t, q, dq, fe, xa, W):"]
    for i in range(step.n_in()):
        args_doc.append(_doc_line(step.name_in(i), step.numel_in(i)))
    args_doc.append(" *   (xa and W are passed in the state struct; W has NW = m*l entries, 0 for the")
    args_doc.append(" *    model-based laws, whose struct keeps one unused slot for C99.)")
    args_doc.append(" * Outputs of _eval (struct fields, in this order):")
    for i in range(step.n_out()):
        args_doc.append(_doc_line(step.name_out(i), step.numel_out(i)))
    fields = [f"  double {step.name_out(i)}[{max(1, step.numel_out(i))}];" for i in range(step.n_out())]
    eval_res = [f"  res[{i}] = out->{step.name_out(i)};" for i in range(step.n_out())]
    eval_finite = " && ".join(f"all_finite(out->{step.name_out(i)}, {step.numel_out(i)})"
                              for i in range(step.n_out()))
    sizes, stack = _sizes(code)
    singular = (f"|det J(q)| <= {P}_DET_TOL: the law inverts J ((eq4))." if code.check_jacobian
                else "never returned by this law (it does not invert J).")
    upd = "\n".join(" *   " + line for line in UPDATE_SCHEME.splitlines())
    title, description = _title(code.name)
    robot = (f"n = {code.n} joints = {code.m} task axes (non-redundant, (eq3))" if code.n == code.m
             else f"n = {code.n} joints, m = {code.m} task axes (redundant; tau has n entries)")
    return {
        "prefix": code.prefix, "PREFIX": P, "name": code.name, "title": title,
        "description": description or title, "robot": robot,
        "scenario_note": _scenario_note(code.scenario), "n": code.n, "m": code.m, "nxa": code.n_xa,
        "nw": code.n_W, "nw_alloc": max(1, code.n_W), "dt": repr(code.dt), "dt_c": _c_double(code.dt),
        "rate_hz": f"{1.0 / code.dt:g}", "check_jacobian": int(code.check_jacobian),
        "det_tol_c": _c_double(code.det_tol), "args_doc": "\n".join(args_doc), "update_doc": upd,
        "singular_doc": singular, "sizes": sizes, "stack_bytes": stack, "outputs_struct": "\n".join(fields),
        "size_asserts": _size_asserts(code), "eval_res": "\n".join(eval_res), "eval_finite": eval_finite,
        "q0": "{" + ", ".join(_c_double(v) for v in code.q0) + "}",
        "dq0": "{" + ", ".join(_c_double(v) for v in code.dq0) + "}",
        "plant_substeps": PLANT_SUBSTEPS,
    }


def c_sources(code, *, bench: bool = False) -> dict:
    """Every C99 file of one export (without the example input and the manifest).

    Parameters
    ----------
    code : ControllerCode
        The Functions of the export.
    bench : bool
        Also the plant step (eq1) and the benchmark harnesses.

    Returns
    -------
    dict
        ``{file name: bytes}``.
    """
    values = template_values(code)
    p = code.prefix
    files = generate_casadi(code.functions(), p + "_casadi")
    templates = dict(C_TEMPLATES, **(BENCH_TEMPLATES if bench else {}))
    for tpl, out_name in templates.items():
        files[out_name.replace("PREFIX", p)] = render_template(tpl, values).encode()
    if bench:
        files.update(generate_casadi([code.plant_step, code.human_force], p + "_plant_casadi"))
    return files
