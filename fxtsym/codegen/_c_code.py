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

from fxtsym.codegen._functions import GAIN_LIMIT, PLANT_SUBSTEPS, TAU_LIMIT, UPDATE_SCHEME, ZOH_ORDER
from fxtsym.codegen._render import render_template

__all__ = ["STATUS", "C_TEMPLATES", "BENCH_TEMPLATES", "generate_casadi", "mark_unused_parameters",
           "template_values", "c_sources", "cdef_header", "stack_bound", "LIBM_STACK_MARGIN"]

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
    "E_GAINS": 8,
    "E_DT": 9,
    "E_W_LIMIT": 10,
    "E_TAU_LIMIT": 11,
    "SATURATED": 12,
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
    "e": ("admittance error [x_r - x_d; dx_r - dx_d] (eq10)", "m; m/s"),
    "W": ("NN weights W_hat, axis i's l weights contiguous (s3_21)", "N"),
    "tau": ("control torque tau_c = J^T u (eq3)", "N m"),
    "u": ("task-space control force f_c (s3_14)/(s3_32)", "N"),
    "dxa": ("rate of xa: [dx_r; ddx_r] (eq10)", "m/s; m/s^2"),
    "dW": ("rate of W (s3_22) / sigma-modification", "N/s"),
    "z1": ("tracking error eta1 - x_r (s3_1)", "m"),
    "z2": ("velocity error eta2 - alpha (s3_1)", "m/s"),
    "alpha": ("stabilising function (s3_9)", "m/s"),
    "dalpha": ("time derivative of alpha", "m/s^2"),
    "x": ("task position eta1 = fk(q) - origin (frame above; pose tasks: x, y [m], phi [rad])", "m"),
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
    return r if ("e" in r or "." in r or "inf" in r or "nan" in r) else r + ".0"


def _c_list(values) -> str:
    return "{" + ", ".join(_c_double(v) for v in values) + "}"


def _tagged(code) -> tuple:
    """``(tag, Functions)``: the work arrays of one tag serve each of its Functions (the fast path and the full)."""
    def fast(*fs):
        return [f for f in fs if f is not None]

    near = lambda nm: getattr(code, nm, None)  # noqa: E731 -- a ControllerCode of an older pickle has none
    out = [("TAU", fast(code.tau, code.tau_fast, code.branch, near("tau_near"))),
           ("BOTH", fast(code.both, code.both_fast, code.branch, near("both_near"))),
           ("EVAL", [code.eval_fn])]
    if code.sched is not None:
        out.append(("SCHED", [code.sched]))
    out += [("DESIRED", [code.desired]), ("FORCE", [code.human_force])]
    return tuple(out)


#: stack allowance [bytes] for the libm calls (pow, exp, log, sin, cos) below the generated functions
LIBM_STACK_MARGIN = 1024

_LOCALS = re.compile(r"^\s*casadi_real\s+([^;]*);", re.M)


def _generated_frames(casadi_c: str) -> dict:
    """Doubles declared as locals by each generated body (``casadi_real a0, a1, ...;``) per static function."""
    frames, name = {}, None
    for line in casadi_c.splitlines():
        m = _DEFINITION.match(line)
        if m is not None:
            name = re.findall(r"\w+", m.group("head"))[-1]
            frames[name] = 0
            continue
        if name is not None:
            d = _LOCALS.match(line)
            if d is not None:
                frames[name] += 1 + d.group(1).count(",")
    return frames


def stack_bound(code, casadi_c: str) -> int:
    """Upper bound [bytes] on the stack of one call of the public API.

    The deepest chain is ``_eval -> _step -> <prefix>_tau -> casadi_f*`` (or ``_eval -> <prefix>_eval_fn
    -> casadi_f*``; ``_update -> _step_update -> <prefix>_both -> casadi_f*``). A wrapper frame holds the
    work arrays of its Function (``8 (sz_arg + sz_res + sz_iw + sz_w)``) and at most 1024 bytes of its
    own; a generated body one 8-byte slot per ``casadi_real`` local it declares (CasADi's one-operation
    statements need no other temporaries) plus 512 bytes; an entry point 256 bytes;
    :data:`LIBM_STACK_MARGIN` covers libm. Checked against ``-fstack-usage`` by the tests.

    Parameters
    ----------
    code : ControllerCode
    casadi_c : str
        The generated ``<prefix>_casadi.c``.

    Returns
    -------
    int
        Bytes.
    """
    body = 8 * max(_generated_frames(casadi_c).values(), default=0) + 512

    def work(f):
        return 8 * (max(1, f.sz_arg()) + max(1, f.sz_res()) + max(1, f.sz_iw()) + max(1, f.sz_w())) + 1024

    leaf = 256 + body
    step = max(work(f) for f in _tagged(code)[0][1]) + leaf
    update = 1024 + max(work(f) for f in _tagged(code)[1][1]) + leaf
    evaluate = work(code.eval_fn) + max(step, leaf)
    return int(max(step, update, evaluate) + LIBM_STACK_MARGIN)


def _sizes(code) -> str:
    """Work-array macros (CasADi's sz_* of each Function, at least 1)."""
    lines = []
    for tag, fs in _tagged(code):
        sz = {"ARG": max(1, *(f.sz_arg() for f in fs)), "RES": max(1, *(f.sz_res() for f in fs)),
              "IW": max(1, *(f.sz_iw() for f in fs)), "W": max(1, *(f.sz_w() for f in fs))}
        for k, v in sz.items():
            lines.append(f"#define {code.prefix.upper()}_{tag}_SZ_{k} {v}")
    return "\n".join(lines)


def _size_asserts(code) -> str:
    out = []
    for tag, fs in _tagged(code):
        for f in fs:
            sub = f.name()[len(code.prefix) + 1:]
            for k in ("ARG", "RES", "IW", "W"):
                out.append(f"FXT_ASSERT({tag.lower()}_{sub}_{k.lower()}, {code.prefix.upper()}_{tag}_SZ_{k} >= "
                           f"{f.name()}_SZ_{k});")
    return "\n".join(out)


#: what changes for a URDF plant's joint-space task (x = q, J = I): angles, rates and torques per joint
_JOINT_DOCS = {
    "fe": ("measured interaction torque tau_e per joint (a tip force f enters as J(q)^T f)", "N m"),
    "xa": ("admittance state [x_r; dx_r] (eq10), joint space", "rad; rad/s"),
    "e": ("admittance error [x_r - x_d; dx_r - dx_d] (eq10)", "rad; rad/s"),
    "W": ("NN weights W_hat, joint i's l weights contiguous (s3_21)", "N m"),
    "tau": ("control torque tau = u (joint space: J = I)", "N m"),
    "u": ("joint control torque (s3_14)/(s3_32)", "N m"),
    "dxa": ("rate of xa: [dx_r; ddx_r] (eq10)", "rad/s; rad/s^2"),
    "dW": ("rate of W (s3_22) / sigma-modification", "N m/s"),
    "z1": ("tracking error q - x_r (s3_1)", "rad"),
    "z2": ("velocity error dq - alpha (s3_1)", "rad/s"),
    "alpha": ("stabilising function (s3_9)", "rad/s"),
    "dalpha": ("time derivative of alpha", "rad/s^2"),
    "x": ("task coordinates eta1 = q (joint space)", "rad"),
    "dx": ("eta2 = dq", "rad/s"),
    "x_r": ("reference x_r (eq10)", "rad"),
    "dx_r": ("reference velocity", "rad/s"),
    "ddx_r": ("reference acceleration from (eq10)", "rad/s^2"),
    "x_d": ("desired joint trajectory [trajectory] x_d", "rad"),
    "k_c": ("bound used by the law (kc) (IBLF: constant; asymmetric: half-width)", "rad"),
    "dk_c": ("its time derivative", "rad/s"),
    "bound": ("time-varying bound (kc) of the scenario", "rad"),
    "lower": ("lower edge of the safety set lower_i < q_i < upper_i (-|k_c| for (kc))", "rad"),
    "upper": ("upper edge of the safety set lower_i < q_i < upper_i (|k_c| for (kc))", "rad"),
    "V1": ("TVIBLF V1 (s3_2)", "rad^2"),
    "V3": ("V3 = 1/2 |W_hat|^2 (s3_23, ideal W = 0)", "N^2 m^2"),
}


def _doc_text(name: str, joint: bool = False) -> str:
    what, unit = (_JOINT_DOCS.get(name) if joint else None) or _DOCS.get(name, ("see fxtsym.laws.controllers", "-"))
    return f"{what} [{unit}]"


def _doc_line(name: str, size: int, joint: bool = False) -> str:
    return f" *   {name:<7} [{size:>2}]  {_doc_text(name, joint)}"


def _robot_block(code) -> str:
    """The header's robot and frame section: the planar arm's geometry, or the URDF robot's joints."""
    p = code.scenario.plant
    if p.urdf:
        lo, hi = p.joint_limits()
        fixed = ", ".join(f"{k} = {v:g}" for k, v in p.fixed) or "none (all others at 0)"
        return (f" * Robot: URDF {p.description().path.name} ({p.urdf}), n = {code.n} joints, controlled in joint space.\n"
                " * Units: SI throughout (s, rad, N m).\n *\n"
                " * ---------------------------------------------------------------------------\n"
                " * Joints and frame\n"
                " * ---------------------------------------------------------------------------\n"
                f" * q_i, in this order: {', '.join(p.joints)}\n"
                f" * (the URDF's own zero and sign). URDF limits [rad]: lower {[round(v, 6) for v in lo]},\n"
                f" * upper {[round(v, 6) for v in hi]}. Moving joints held still: {fixed}.\n"
                " * The task coordinates are the joints themselves: x = q, J = I, m = n; x_d, the\n"
                " * bounds and x_r are joint angles. The origin fields (NORIGIN, _set_origin) exist for\n"
                " * the common API and are not used by a joint-space law.\n")
    robot = (f"n = {code.n} joints = {code.m} task axes (non-redundant, (eq3))" if code.n == code.m
             else f"n = {code.n} joints, m = {code.m} task axes (redundant; tau has n entries)")
    ox, oy = code.origin
    r = code.scenario.readings
    origin_note = (f"({ox:.17g}, {oy:.17g}) m: " + ("fk(q0) of the scenario's q0 (reading x0=origin_at_q0, so "
                                                     "that x(0) = 0)" if r.x0 == "origin_at_q0" else "the base"))
    pose = (" * Pose task: x_3 = phi = q_1 + ... + q_n [rad] (not shifted by the origin).\n" if code.m == 3 else "")
    return (f" * Robot: planar arm, {robot}.\n"
            " * Units: SI throughout (s, m, rad, N, N m).\n *\n"
            " * ---------------------------------------------------------------------------\n"
            " * Frame and joint conventions\n"
            " * ---------------------------------------------------------------------------\n"
            " * Base frame: x to the right, y up, gravity along -y.  Joint i rotates link i;\n"
            " * q_1 is measured from the base +x axis, q_i (i >= 2) relative to link i-1\n"
            " * (q_i = 0: link i continues along link i-1); counter-clockwise positive.\n"
            f" * Forward kinematics (link lengths l = {list(code.scenario.lengths)} m):\n"
            " *     fk(q) = sum_i l_i [cos(q_1 + ... + q_i); sin(q_1 + ... + q_i)]\n"
            " * The task position the law controls is\n"
            f" *     x = fk(q) - origin            (origin: state field, {code.prefix}_set_origin)\n"
            f" * default origin {origin_note}.\n"
            f"{pose} * x_d, the bounds and x_r are in this task frame.  J = dx/dq (m x n).\n")


def _scenario_note(scenario) -> str:
    r = scenario.readings
    bounds = "asymmetric lower/upper" if scenario.constraints.asymmetric else "(kc)"
    arm = (f"URDF {scenario.plant.urdf}, g = {scenario.plant.gravity:g}" if scenario.plant.urdf
           else f"masses {list(scenario.masses)} kg, lengths {list(scenario.lengths)} m")
    return (f"{arm}; bounds {bounds}; readings "
            f"kc_sign={r.kc_sign}, theta={r.theta}, alpha_exponent={r.alpha_exponent}, omega={r.omega}, "
            f"x0={r.x0}, model_based_known={r.model_based_known}; barrier "
            f"{scenario.barrier.describe()}")  # issue 18: any [barrier] form


def _title(name: str) -> tuple:
    from fxtsym.laws.registry import REGISTRY

    s = REGISTRY.get(name)
    return (s.title, s.description) if s is not None else (name, "")


_IN_DOCS = {
    "x_d": "desired trajectory (xd) [m] (pose: phi_d [rad])", "dx_d": "its rate [m/s]",
    "ddx_d": "its acceleration [m/s^2] (enters (eq10) and dalpha)",
    "k_c": "bound (kc): the safety set is |x_i| < k_c_i [m]", "dk_c": "its rate [m/s] (enters alpha)",
    "ddk_c": "its second rate [m/s^2] (enters dalpha)",
    "k_l": "lower bound: k_l_i < x_i [m]", "dk_l": "its rate [m/s]", "ddk_l": "its second rate [m/s^2]",
    "k_u": "upper bound: x_i < k_u_i [m]", "dk_u": "its rate [m/s]", "ddk_u": "its second rate [m/s^2]",
}
_GAIN_DOCS = {
    "kappa1": "kappa_1 of (s3_9), > 0", "theta1": "theta_1 of (s3_9), > 0", "theta2": "theta_2 of (s3_9), > 0",
    "k1": "diag k_1 of (s3_14), > 1/2 (s3_36)", "k2": "diag k_2 of (s3_14), > 0", "k3": "diag k_3 of (s3_14), > 0",
    "k4": "k_4 of (s3_22), 0 < k4 <= GAIN_LIMIT", "k5": "k_5 of (s3_22), 0 < k5 <= GAIN_LIMIT",
}


def _declarations(code, numeric: bool) -> tuple:
    """``(types, prototypes)`` text of the public API; ``numeric`` substitutes every size (cdef)."""
    P, p = code.prefix.upper(), code.prefix
    names = {"N": code.n, "M": code.m, "NXA": code.n_xa, "NW_ALLOC": max(1, code.n_W)}

    def sz(k):
        return str(names[k]) if numeric else f"{P}_{k}"

    api = "" if numeric else f"{P}_API "
    com = (lambda text: "") if numeric else (lambda text: text)
    t = []
    t.append(com(f"/* runtime inputs of one sample ({'fields: ' + ', '.join(code.input_names) if code.input_names else 'none: in may be NULL'}) */\n"))
    t.append("typedef struct {\n")
    if code.input_names:
        for k in code.input_names:
            t.append(f"  double {k}[{sz('M')}];" + com(f"  /* {_IN_DOCS[k]} */") + "\n")
    else:
        t.append("  double unused;" + com("  /* C99 needs a member; nothing is read */") + "\n")
    t.append(f"}} {p}_inputs;\n\n")
    if code.gain_names:
        t.append(com("/* --gains runtime: validated by _set_gains and at every call (E_GAINS) */\n"))
        t.append("typedef struct {\n")
        for k in code.gain_names:
            dim = "" if k in ("k4", "k5") else f"[{sz('M')}]"
            t.append(f"  double {k}{dim};" + com(f"  /* {_GAIN_DOCS[k]} */") + "\n")
        t.append(f"}} {p}_gains;\n\n")
    t.append(com("/* controller state */\n"))
    t.append("typedef struct {\n")
    t.append(f"  double e[{sz('NXA')}];" + com("  /* [x_r - x_d (M) [m]; dx_r - dx_d (M) [m/s]]: (eq10) error */") + "\n")
    t.append(f"  double W[{sz('NW_ALLOC')}];" + com("  /* W_hat [N], axis i's l weights at [i*l, (i+1)*l) */") + "\n")
    t.append("  double origin[2];" + com("  /* task origin [m] in the base frame: x = fk(q) - origin */") + "\n")
    if code.gain_names:
        t.append(f"  {p}_gains gains;" + com("  /* the law's gains (_set_gains) */") + "\n")
    t.append(f"}} {p}_state;\n\n")
    t.append(com("/* every output of the law (see _eval) */\n"))
    t.append("typedef struct {\n")
    law = code.eval_fn
    for i in range(law.n_out()):
        t.append(f"  double {law.name_out(i)}[{max(1, law.numel_out(i))}];\n")
    t.append(f"}} {p}_outputs;")
    N, M = sz("N"), sz("M")
    meas = f"double t, const double q[{N}], const double dq[{N}], const double fe[{M}], const {p}_inputs *in"
    pr = [
        (f"{api}int {p}_init({p}_state *s);",
         "e = 0 (x_r = x_d), W = 0, origin = the default" + (", gains = the defaults." if code.gain_names else ".")),
        (f"{api}int {p}_set_origin({p}_state *s, const double origin[2]);",
         "Task origin (finite, base frame [m]): x = fk(q) - origin."),
    ]
    if code.gain_names:
        pr += [(f"{api}int {p}_default_gains({p}_gains *g);", "The scenario's gains."),
               (f"{api}int {p}_set_gains({p}_state *s, const {p}_gains *g);",
                "Validated (E_NONFINITE_INPUT, E_GAINS: the state keeps its gains) and copied.")]
    pr += [
        (f"{api}int {p}_scenario_inputs(double t, {p}_inputs *in);",
         "The scenario's schedules of every field of in at time t (the paper's loop)."),
        (f"{api}int {p}_scenario_force(double t, double fe[{M}]);",
         "The scenario's human force f_e(t) [N] (simulation clients)."),
        (f"{api}int {p}_step({meas}, const {p}_state *s, double tau[{N}]);",
         "Control torque tau_c = J^T u [N m] at t (the state is not modified)."),
        (f"{api}int {p}_update(double t, double dt, const double q[{N}], const double dq[{N}], "
         f"const double fe[{M}], const {p}_inputs *in, {p}_state *s);", "Advance s from t to t + dt (scheme above)."),
        (f"{api}int {p}_step_update(double t, double dt, const double q[{N}], const double dq[{N}], "
         f"const double fe[{M}], const {p}_inputs *in, {p}_state *s, double tau[{N}]);",
         "_step then _update in one evaluation (shared subexpressions): the fast path of a loop."),
        (f"{api}int {p}_eval({meas}, const {p}_state *s, {p}_outputs *out);",
         "Every output of the law (diagnostics z1, z2, alpha, V1, ...); status = _step's."),
        (f"{api}const char *{p}_status_string(int status);", "Static description of a status code."),
    ]
    protos = "\n\n".join((f"/* {doc} */\n" if not numeric else "") + sig for sig, doc in pr)
    return "".join(t), protos


def cdef_header(code) -> str:
    """The API for ``cffi``'s ``cdef``: no preprocessor line, every size substituted, status codes an enum.

    Parameters
    ----------
    code : ControllerCode

    Returns
    -------
    str
        Text of ``<prefix>_cdef.h``.
    """
    types, protos = _declarations(code, numeric=True)
    P = code.prefix.upper()
    enum = ",\n".join(f"  {P}_{k} = {v}" for k, v in STATUS.items())
    return (f"/* {code.prefix}_cdef.h -- the API of {code.prefix}.h for cffi (ffi.cdef): generated by fxtsym export-c.\n"
            f"   Sizes: N = {code.n}, M = {code.m}, NXA = {code.n_xa}, NW = {code.n_W}, NW_ALLOC = {max(1, code.n_W)}"
            f" (also in fxtsym_export.json). */\n"
            f"enum {{\n{enum}\n}};\n\n{types}\n\n{protos}\n")


def _options_note(code) -> str:
    o = code.options
    tm = "none" if o.tau_max is None else ",".join(f"{v:g}" for v in o.tau_max)
    return (f"--reference {o.reference} --bounds {o.bounds} --gains {o.gains} --tau-max {tm} "
            f"--dt-min {o.dt_min:g} --dt-max {o.dt_max:g}")


def _snippets(code) -> dict:
    """The option-dependent pieces of controller.c.in."""
    P, p = code.prefix.upper(), code.prefix
    law_args, k = [], 7
    for nm in code.input_names:
        law_args.append(f"  arg[{k}] = in->{nm};")
        k += 1
    for nm in code.gain_names:
        amp = "&" if nm in ("k4", "k5") else ""
        law_args.append(f"  arg[{k}] = {amp}s->gains.{nm};")
        k += 1
    in_finite = "".join(f"\n        | any_nonfinite(in->{nm}, {P}_M)" for nm in code.input_names)
    in_null = " || in == NULL" if code.input_names else ""
    if code.gain_names:
        vec = [nm for nm in code.gain_names if nm not in ("k4", "k5")]
        finite = " && ".join([f"all_finite(g->{nm}, {P}_M)" for nm in vec] + ["isfinite(g->k4)", "isfinite(g->k5)"])
        check = [f"static int check_gains(const {p}_gains *g)", "{", "  int i;",
                 f"  if (!({finite})) return {P}_E_NONFINITE_INPUT;",
                 f"  for (i = 0; i < {P}_M; ++i) {{"]
        conds = [f"g->{nm}[i] > 0.0" for nm in vec] + ["g->k1[i] - 0.5 > 0.0"]
        check += [f"    if (!({' && '.join(conds)})) return {P}_E_GAINS;", "  }",
                  f"  if (!(g->k4 > 0.0 && g->k4 <= {P}_GAIN_LIMIT && g->k5 > 0.0 && g->k5 <= {P}_GAIN_LIMIT)) "
                  f"return {P}_E_GAINS;", f"  return {P}_OK;", "}"]
        gd = code.default_gains
        defaults = [f"static const {p}_gains gains_default = {{"]
        defaults.append("  " + ", ".join(_c_list(gd[nm]) if nm not in ("k4", "k5") else _c_double(gd[nm])
                                         for nm in code.gain_names))
        defaults.append("};")
        gains_default = "\n".join(defaults) + "\n\n" + "\n".join(check)
        gains_check = "  return check_gains(&s->gains);"
        gains_init = "  s->gains = gains_default;"
        gains_functions = (f"\nint {p}_default_gains({p}_gains *g)\n{{\n  if (g == NULL) return {P}_E_NULL;\n"
                           f"  *g = gains_default;\n  return {P}_OK;\n}}\n\n"
                           f"int {p}_set_gains({p}_state *s, const {p}_gains *g)\n{{\n  int st;\n"
                           f"  if (s == NULL || g == NULL) return {P}_E_NULL;\n  st = check_gains(g);\n"
                           f"  if (st != {P}_OK) return st;\n  s->gains = *g;\n  return {P}_OK;\n}}\n")
    else:
        gains_default, gains_check, gains_init, gains_functions = "", f"  (void)s;\n  return {P}_OK;", "", ""
    if code.sched is not None:
        sched = [f"  const casadi_real *arg[{P}_SCHED_SZ_ARG];", f"  casadi_real *res[{P}_SCHED_SZ_RES];",
                 f"  casadi_int iw[{P}_SCHED_SZ_IW];", f"  casadi_real w[{P}_SCHED_SZ_W];",
                 f"  if (in == NULL) return {P}_E_NULL;", "  memset(in, 0, sizeof *in);",
                 f"  if (!isfinite(t)) return {P}_E_NONFINITE_INPUT;", "  arg[0] = &t;"]
        sched += [f"  res[{i}] = in->{nm};" for i, nm in enumerate(code.input_names)]
        sched += [f"  if ({p}_sched(arg, res, iw, w, 0)) {{", "    memset(in, 0, sizeof *in);",
                  f"    return {P}_E_EVAL;", "  }"]
        fin = " && ".join(f"all_finite(in->{nm}, {P}_M)" for nm in code.input_names)
        sched += [f"  if (!({fin})) {{", "    memset(in, 0, sizeof *in);", f"    return {P}_E_NONFINITE_OUTPUT;",
                  "  }", f"  return {P}_OK;"]
    else:
        sched = ["  if (in != NULL) in->unused = 0.0;", f"  return isfinite(t) ? {P}_OK : {P}_E_NONFINITE_INPUT;"]
    law = code.eval_fn
    eval_res = "\n".join(f"  res[{i}] = out->{law.name_out(i)};" for i in range(law.n_out()))
    eval_clamp = "\n".join(f"  clamp(out->{law.name_out(i)}, {law.numel_out(i)});" for i in range(law.n_out())
                           if law.numel_out(i) > 0)
    if code.branch is not None:
        tn, bn = getattr(code, "tau_near", None), getattr(code, "both_near", None)
        # a failed _branch call (it cannot fail: no allocation) takes the full law
        fast = {"branch_call": f"  if ({code.branch.name()}(arg, &pbranch, iw, w, 0)) branch = 2.0;",
                "tau_fast": code.tau_fast.name(), "both_fast": code.both_fast.name(),
                "tau_near": (tn or code.tau).name(), "both_near": (bn or code.both).name()}
    else:
        fast = {"branch_call": "  (void)pbranch;", "tau_fast": code.tau.name(), "both_fast": code.both.name(),
                "tau_near": code.tau.name(), "both_near": code.both.name()}
    return {**fast, "law_args": "\n".join(law_args), "n_law_in": k, "in_finite": in_finite, "in_null": in_null,
            "gains_default": gains_default, "gains_check": gains_check, "gains_init": gains_init,
            "gains_functions": gains_functions, "sched_body": "\n".join(sched), "eval_res": eval_res,
            "eval_clamp": eval_clamp}


def _cmake_version() -> str:
    """fxtsym's version as CMake accepts it: its leading digits as ``major.minor.patch`` (``0.0.0`` if none)."""
    from fxtsym import __version__

    parts = (re.match(r"\d+(\.\d+){0,2}", __version__) or re.match("", "")).group(0).split(".")
    return ".".join((parts + ["0", "0", "0"])[:3]) if parts != [""] else "0.0.0"


def template_values(code, casadi_c: str | None = None) -> dict:
    """Placeholder values of every C template for one export.

    Parameters
    ----------
    code : ControllerCode
        The Functions of the export.
    casadi_c : str, optional
        The generated ``<prefix>_casadi.c`` (for :func:`stack_bound`); generated when omitted.

    Returns
    -------
    dict
        ``{placeholder: value}`` (title and description from :mod:`fxtsym.laws.registry`).
    """
    if casadi_c is None:
        casadi_c = generate_casadi(code.functions(), code.prefix + "_casadi")[code.prefix + "_casadi.c"].decode()
    P = code.prefix.upper()
    law = code.eval_fn
    joint = bool(code.scenario.plant.urdf)
    outputs_doc = "\n".join(_doc_line(law.name_out(i), law.numel_out(i), joint) for i in range(law.n_out()))
    singular = (f"|det J(q)| <= {P}_DET_TOL: the law inverts J ((eq4))." if code.check_jacobian
                else "never returned by this law (it does not invert J).")
    upd = "\n".join(" *   " + line for line in UPDATE_SCHEME.splitlines())
    title, description = _title(code.name)
    o = code.options
    uses_t = o.reference == "scenario" or o.bounds == "scenario"
    t_note = ("the scenario clock of the compiled " + " and ".join(
        w for w, c in (("x_d(t)", o.reference == "scenario"), ("k_c(t)", o.bounds == "scenario")) if c)
        if uses_t else "not used by the law (every schedule is a runtime input); checked finite")
    asym = code.scenario.constraints.asymmetric
    if o.bounds == "runtime":
        guard_note = "the runtime k_l < x < k_u" if asym else "the runtime -k_c < x < k_c"
    else:
        guard_note = "the scenario's lower/upper(t)" if asym else "the scenario's -|k_c(t)| < x < |k_c(t)|"
    from fxtsym.laws.registry import REGISTRY

    sp_ = REGISTRY.get(code.name)
    if sp_ is not None and not sp_.time_varying:
        guard_note += ", intersected with the law's constant IBLF bound"
    gains_doc = ("the gains in the state violate [gains]: every entry > 0 and finite, k1 > 1/2 (s3_36), "
                 f"k4, k5 <= {P}_GAIN_LIMIT" if code.gain_names else "never returned (gains compiled).")
    if o.tau_max is None:
        tau_limit_doc = (f"some |tau_j| > {P}_TAU_LIMIT (a sanity limit, not a rating: near the bound the law "
                         "grows without limit); tau = 0.")
        saturated_doc = "never returned (no --tau-max)."
    else:
        tau_limit_doc = "never returned (--tau-max clips instead)."
        saturated_doc = (f"some tau_j was clipped to +-tau_max_j = {list(o.tau_max)} N m (--tau-max); tau valid, "
                         "the state is updated as for OK.")
    in_note = ("fields " + ", ".join(code.input_names) + ", m entries each") if code.input_names else \
        "no runtime input: in is not read and may be NULL"
    stack_note = ("an upper bound computed at export from the generated code, checked by fxtsym's tests "
                  "against gcc/clang -fstack-usage at -O0 and -O2, libm included with a 1024-byte margin")
    vals = {
        "prefix": code.prefix, "PREFIX": P, "name": code.name, "title": title,
        "description": description or title, "robot_block": _robot_block(code),
        "fe_doc": _doc_text("fe", joint), "options_note": _options_note(code),
        "scenario_note": _scenario_note(code.scenario), "n": code.n, "m": code.m, "nxa": code.n_xa,
        "nw": code.n_W, "nw_alloc": max(1, code.n_W), "dt": repr(code.dt), "dt_c": _c_double(code.dt),
        "dt_min_c": _c_double(o.dt_min), "dt_max_c": _c_double(o.dt_max),
        "rate_hz": f"{1.0 / code.dt:g}", "check_jacobian": int(code.check_jacobian),
        "det_tol_c": _c_double(code.det_tol), "outputs_doc": outputs_doc, "update_doc": upd,
        "singular_doc": singular, "sizes": _sizes(code), "stack_bytes": stack_bound(code, casadi_c),
        "size_asserts": _size_asserts(code), "t_note": t_note, "in_note": in_note, "guard_note": guard_note,
        "gains_doc": gains_doc, "tau_limit_doc": tau_limit_doc, "saturated_doc": saturated_doc,
        "null_note": "" if code.input_names else " (in may be NULL: nothing is runtime)",
        "gains_init_note": ", default gains" if code.gain_names else "", "stack_note": stack_note,
        "has_tau_max": int(o.tau_max is not None), "tau_limit_c": _c_double(TAU_LIMIT),
        "w_limit_c": _c_double(code.w_limit), "gain_limit_c": _c_double(GAIN_LIMIT),
        "reference_runtime": int(o.reference == "runtime"), "bounds_runtime": int(o.bounds == "runtime"),
        "gains_runtime": int(bool(code.gain_names)),
        "zoh_a": "{ " + ", ".join(_c_list(a[1]) for a in code.A) + " }", "zoh_b": _c_list(code.B[:, 1]),
        "zoh_norm": _c_list([max(1.0, abs(a[1, 0]) + abs(a[1, 1]) + abs(b[1])) for a, b in zip(code.A, code.B)]),
        "zoh_ad": "{ " + ", ".join(_c_list(a.ravel()) for a in code.Ad) + " }",
        "zoh_bd": "{ " + ", ".join(_c_list(b) for b in code.Bd) + " }", "zoh_order": ZOH_ORDER,
        "tau_max": _c_list(o.tau_max or (0.0,) * code.n), "origin": _c_list(code.origin),
        "q0": _c_list(code.q0), "dq0": _c_list(code.dq0), "plant_substeps": PLANT_SUBSTEPS,
        "version": _cmake_version(),
    }
    vals["types"], vals["prototypes"] = _declarations(code, numeric=False)
    vals.update(_snippets(code))
    return vals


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
    p = code.prefix
    files = generate_casadi(code.functions(), p + "_casadi")
    values = template_values(code, files[p + "_casadi.c"].decode())
    templates = dict(C_TEMPLATES, **(BENCH_TEMPLATES if bench else {}))
    for tpl, out_name in templates.items():
        files[out_name.replace("PREFIX", p)] = render_template(tpl, values).encode()
    files[p + "_cdef.h"] = cdef_header(code).encode()
    if bench:
        files.update(generate_casadi([code.plant_step], p + "_plant_casadi"))
    return files
