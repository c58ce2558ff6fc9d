#!/usr/bin/env python3
"""The paper's 1 kHz loop from Python: the installed fxt-nn shared library through ``ctypes``.

Standard library only. The struct layouts and the status codes are read from the installed
``<prefix>_cdef.h`` (the API without preprocessor lines; a hand-copied ``ctypes.Structure`` would
silently corrupt the state after a re-export that changed a size), the sample time ``DT`` from
``<prefix>.h``. The loop is ``codegen/examples/cpp_loop``'s: per sample ``t_k = k DT`` the library's
scenario inputs (x_d, k_c) and human force f_e, ``<prefix>_step_update``, then one classical RK4
step of this script's own two-link arm (Section IV of the paper: M, the Christoffel C, G, the
disturbance F, the human torque J^T f_e) with tau held and f_e at the stage times.
``--admittance rk4`` integrates (eq10) by the same RK4 step and writes it into the state's ``e``
(the scheme of ``fxtsym simulate``); the default ``library`` keeps the controller's own update.

    python run.py --prefix /opt/fxtsym [--t-final 60] [--admittance library|rk4]

prints ``key value...`` lines (``rmse`` of x - x_r per axis, ``final_t``, ``final_q``, ``final_dq``,
``final_x``, ``final_e``, ``not_ok``) in the format of ``cpp_loop``. Exit code 0: every status OK;
1: some status was an error; 2: bad option or missing library/header.
"""
from __future__ import annotations

import argparse
import ctypes
import math
import os
import re
import sys
from pathlib import Path

PREFIX = "fxtsym_fxt_nn"

#: C types a field of the API structs may have
_CTYPES = {"double": ctypes.c_double, "float": ctypes.c_float, "int": ctypes.c_int, "long": ctypes.c_long,
           "unsigned int": ctypes.c_uint, "size_t": ctypes.c_size_t}


class UsageError(Exception):
    """A bad command-line option or a missing input file (exit code 2)."""


# ----------------------------------------------------------------------------- the header

def _strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", " ", re.sub(r"/\*.*?\*/", " ", text, flags=re.DOTALL))


def header_layout(text: str, prefix: str = PREFIX) -> tuple:
    """Constants and struct layouts declared in ``<prefix>_cdef.h``.

    Parameters
    ----------
    text : str
        The text of the cdef header (``enum { NAME = value, ... };`` and
        ``typedef struct { type name[count]; ... } name;``, sizes already numbers).
    prefix : str
        The export prefix: ``<prefix>_state`` and ``<prefix>_inputs`` must be declared.

    Returns
    -------
    tuple
        ``(consts, structs)``: ``consts`` maps each enum constant to its int; ``structs`` maps each
        struct name to its fields in declaration order, ``(name, C type, count)`` with ``count``
        ``None`` for a scalar.

    Raises
    ------
    ValueError
        A field of an unsupported type, or a required struct missing.
    """
    code = _strip_comments(text)
    consts = {}
    for body in re.findall(r"\benum\s*\w*\s*\{(.*?)\}", code, flags=re.DOTALL):
        for name, value in re.findall(r"\b(\w+)\s*=\s*(-?\d+)", body):
            consts[name] = int(value)
    structs = {}
    for body, tname in re.findall(r"\btypedef\s+struct\s*\w*\s*\{(.*?)\}\s*(\w+)\s*;", code, flags=re.DOTALL):
        fields = []
        for decl in filter(None, (d.strip() for d in body.split(";"))):
            m = re.fullmatch(r"((?:\w+\s+)*?\w+)\s+(\w+)\s*(?:\[\s*(\d+)\s*\])?", decl)
            ctype = " ".join(m.group(1).split()) if m else None
            if ctype not in _CTYPES:
                raise ValueError(f"{tname}: field '{decl}' is not 'type name[count]' with type one of "
                                 f"{sorted(_CTYPES)}")
            fields.append((m.group(2), ctype, int(m.group(3)) if m.group(3) else None))
        structs[tname] = fields
    missing = [s for s in (f"{prefix}_state", f"{prefix}_inputs") if s not in structs]
    if missing:
        raise ValueError(f"the header declares no {', '.join(missing)} (is it {prefix}_cdef.h?)")
    return consts, structs


def header_defines(text: str) -> dict:
    """Numeric ``#define NAME value`` lines of ``<prefix>.h``.

    Parameters
    ----------
    text : str
        The public header.

    Returns
    -------
    dict
        ``NAME -> float`` for each macro whose value is one number.
    """
    out = {}
    for name, value in re.findall(r"^\s*#\s*define\s+(\w+)\s+([-+0-9.eE]+)\b", text, flags=re.MULTILINE):
        try:
            out[name] = float(value)
        except ValueError:
            pass
    return out


def ctypes_structs(structs: dict) -> dict:
    """``ctypes.Structure`` classes of the layouts of :func:`header_layout`.

    Parameters
    ----------
    structs : dict
        ``name -> [(field, C type, count or None), ...]``.

    Returns
    -------
    dict
        ``name -> ctypes.Structure`` subclass (natural C alignment, as the C compiler lays it out).
    """
    out = {}
    for tname, fields in structs.items():
        spec = [(f, _CTYPES[c] * n if n is not None else _CTYPES[c]) for f, c, n in fields]
        out[tname] = type(tname, (ctypes.Structure,), {"_fields_": spec})
    return out


def load_library(lib: Path, types: dict, prefix: str = PREFIX) -> ctypes.CDLL:
    """Open the shared library and declare the prototypes of the functions this loop calls.

    Parameters
    ----------
    lib : pathlib.Path
        ``lib<prefix>.so`` (or ``.dylib``/``.dll``).
    types : dict
        The structs of :func:`ctypes_structs`.
    prefix : str
        The export prefix.

    Returns
    -------
    ctypes.CDLL
    """
    so = ctypes.CDLL(str(lib))
    d, i = ctypes.POINTER(ctypes.c_double), ctypes.c_int
    st, inp = ctypes.POINTER(types[f"{prefix}_state"]), ctypes.POINTER(types[f"{prefix}_inputs"])
    protos = {"init": (i, [st]), "scenario_inputs": (i, [ctypes.c_double, inp]),
              "scenario_force": (i, [ctypes.c_double, d]),
              "step": (i, [ctypes.c_double, d, d, d, inp, st, d]),
              "step_update": (i, [ctypes.c_double, ctypes.c_double, d, d, d, inp, st, d]),
              "status_string": (ctypes.c_char_p, [i])}
    for name, (res, args) in protos.items():
        fn = getattr(so, f"{prefix}_{name}")
        fn.restype, fn.argtypes = res, args
    return so


# ----------------------------------------------------------------------------- the arm (Section IV)

#: Table I; g is not printed in the paper (9.81 m/s^2 assumed, as fxtsym does)
M1, M2, L1, L2, GRAV = 1.5, 1.0, 0.3, 0.3, 9.81
Q0 = (0.5236, 2.0944)  # q(0) [rad], dq(0) = 0
KM, KB, KK = 20.0, 20.0, 100.0  # (eq10) per axis: k_m e'' + k_b e' + k_k e = f_e


def forward_kinematics(q) -> tuple:
    """Tip position ``fk(q)`` [m] in the base frame.

    Parameters
    ----------
    q : sequence of float
        Joint angles [rad].

    Returns
    -------
    tuple of float
    """
    return (L1 * math.cos(q[0]) + L2 * math.cos(q[0] + q[1]), L1 * math.sin(q[0]) + L2 * math.sin(q[0] + q[1]))


def joint_acceleration(q, dq, tau, fe) -> tuple:
    """``ddq`` of (eq1), ``M ddq + C dq + G + F = tau + J^T f_e``, with C from the Christoffel symbols.

    Parameters
    ----------
    q, dq, tau, fe : sequence of float
        Joint angles [rad] and rates [rad/s], torque [N m], human force [N].

    Returns
    -------
    tuple of float
    """
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    c12, s12 = math.cos(q[0] + q[1]), math.sin(q[0] + q[1])
    a = M2 * L1 * L2
    Mq = ((M1 + M2) * L1 * L1 + M2 * L2 * L2 + 2 * a * c2, M2 * L2 * L2 + a * c2), (M2 * L2 * L2 + a * c2, M2 * L2 * L2)
    dM = (((0, 0), (0, 0)), ((-2 * a * s2, -a * s2), (-a * s2, 0)))  # dM[k][i][j] = dM_ij / dq_k
    C = [[0.0, 0.0], [0.0, 0.0]]
    for i in range(2):
        for j in range(2):
            for k in range(2):
                C[i][j] += 0.5 * (dM[k][i][j] + dM[j][i][k] - dM[i][j][k]) * dq[k]
    G = ((M1 + M2) * L1 * GRAV * c1 + M2 * L2 * GRAV * c12, M2 * L2 * GRAV * c12)
    f = 4 * c1 * s2 + 6 * c1 * c1 - 2
    F = (f, -f)
    J = ((-L1 * s1 - L2 * s12, -L2 * s12), (L1 * c1 + L2 * c12, L2 * c12))
    rhs = [tau[i] + J[0][i] * fe[0] + J[1][i] * fe[1] - C[i][0] * dq[0] - C[i][1] * dq[1] - G[i] - F[i]
           for i in range(2)]
    det = Mq[0][0] * Mq[1][1] - Mq[0][1] * Mq[1][0]
    return ((Mq[1][1] * rhs[0] - Mq[0][1] * rhs[1]) / det, (Mq[0][0] * rhs[1] - Mq[1][0] * rhs[0]) / det)


def _rate(y, tau, fe):
    ddq = joint_acceleration(y[0:2], y[2:4], tau, fe)
    return [y[2], y[3], ddq[0], ddq[1], y[6], y[7],
            (fe[0] - KB * y[6] - KK * y[4]) / KM, (fe[1] - KB * y[7] - KK * y[5]) / KM]


def rk4_step(t: float, h: float, y: list, tau, force) -> list:
    """One classical RK4 step of ``y = [q, dq, e, de]`` over ``[t, t + h]``, ``tau`` held.

    Parameters
    ----------
    t, h : float
        Start and length of the sample [s].
    y : list of float
        The arm and the admittance error (eq10).
    tau : sequence of float
        Torque held over the sample [N m].
    force : callable
        ``force(t) -> f_e`` [N], evaluated at the stage times ``t, t + h/2, t + h``.

    Returns
    -------
    list of float
    """
    f0, fh, f1 = force(t), force(t + h / 2), force(t + h)
    k1 = _rate(y, tau, f0)
    k2 = _rate([a + h / 2 * b for a, b in zip(y, k1)], tau, fh)
    k3 = _rate([a + h / 2 * b for a, b in zip(y, k2)], tau, fh)
    k4 = _rate([a + h * b for a, b in zip(y, k3)], tau, f1)
    return [a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]


# ----------------------------------------------------------------------------- the loop

def run(so, types: dict, consts: dict, dt: float, t_final: float, rk4: bool, prefix: str = PREFIX) -> dict:
    """The loop of ``cpp_loop`` over ``[0, t_final]``.

    Parameters
    ----------
    so : ctypes.CDLL
        From :func:`load_library`.
    types, consts : dict
        From :func:`ctypes_structs` and :func:`header_layout`.
    dt, t_final : float
        Sample time and duration [s] (``t_final`` a multiple of ``dt``).
    rk4 : bool
        Integrate (eq10) by the arm's RK4 step instead of the controller's update.
    prefix : str
        The export prefix.

    Returns
    -------
    dict
        ``rmse`` (x - x_r per axis), ``final_t``, ``final_q``, ``final_dq``, ``final_x``, ``final_e``,
        ``not_ok`` (samples whose status was an error) and ``first_error`` (message or None).
    """
    fn = {k: getattr(so, f"{prefix}_{k}") for k in ("init", "scenario_inputs", "scenario_force", "step",
                                                     "step_update", "status_string")}
    ok = (consts[f"{prefix.upper()}_OK"], consts[f"{prefix.upper()}_SATURATED"])
    s, inp = types[f"{prefix}_state"](), types[f"{prefix}_inputs"]()
    Arr = ctypes.c_double * 2
    q, dq, fe, tau, fe_buf = Arr(), Arr(), Arr(), Arr(), Arr()
    fn["init"](ctypes.byref(s))

    def force(t):
        fn["scenario_force"](t, fe_buf)
        return (fe_buf[0], fe_buf[1])

    y = [Q0[0], Q0[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    n = round(t_final / dt)
    sq, x, not_ok, first, t = [0.0, 0.0], [0.0, 0.0], 0, None, 0.0
    for k in range(n + 1):
        t = k * dt
        q[0], q[1], dq[0], dq[1] = y[0], y[1], y[2], y[3]
        fn["scenario_inputs"](t, ctypes.byref(inp))
        fn["scenario_force"](t, fe)
        p = forward_kinematics(y)
        for i in range(2):
            x[i] = p[i] - s.origin[i]
            sq[i] += (x[i] - (inp.x_d[i] + s.e[i])) ** 2
        if k < n:
            y[4:8] = list(s.e)
            st = fn["step_update"](t, dt, q, dq, fe, ctypes.byref(inp), ctypes.byref(s), tau)
        else:
            st = fn["step"](t, q, dq, fe, ctypes.byref(inp), ctypes.byref(s), tau)
        if st not in ok:
            not_ok += 1
            if first is None:
                first = f"t = {t!r} s: status {st} ({fn['status_string'](st).decode()}); tau = 0 applied"
        if k == n:
            break
        y = rk4_step(t, dt, y, (tau[0], tau[1]), force)
        if rk4:
            for i in range(4):
                s.e[i] = y[4 + i]
    return {"rmse": [math.sqrt(v / (n + 1)) for v in sq], "final_t": [t], "final_q": y[0:2], "final_dq": y[2:4],
            "final_x": list(x), "final_e": list(s.e), "not_ok": [not_ok], "first_error": first}


def _library_name(prefix: str) -> str:
    if sys.platform == "darwin":
        return f"lib{prefix}.dylib"
    return f"{prefix}.dll" if os.name == "nt" else f"lib{prefix}.so"


def _options(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--prefix", type=Path, default=Path("/opt/fxtsym"),
                    help="install prefix of `cmake --install` (default /opt/fxtsym)")
    ap.add_argument("--lib", type=Path, help="the shared library (default PREFIX/lib/lib<name>.so)")
    ap.add_argument("--include", type=Path, help="directory of <name>.h and <name>_cdef.h (default PREFIX/include)")
    ap.add_argument("--name", default=PREFIX, help=f"export prefix (default {PREFIX})")
    ap.add_argument("--t-final", type=float, default=60.0, help="duration [s], a positive multiple of DT")
    ap.add_argument("--admittance", choices=("library", "rk4"), default="library",
                    help="library: the controller's update of e; rk4: (eq10) by the arm's RK4 step")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    """Command line (see the module docstring).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code.
    """
    a = _options(argv)
    try:
        if not re.fullmatch(r"[A-Za-z_]\w*", a.name):
            raise UsageError(f"--name must be a C identifier, got {a.name!r}")
        lib = a.lib if a.lib is not None else a.prefix / ("bin" if os.name == "nt" else "lib") / _library_name(a.name)
        if not lib.is_file():
            raise UsageError(f"--lib {lib} does not exist (the shared library installed by `cmake --install "
                             "BUILD --prefix PREFIX`: give --prefix PREFIX or --lib FILE)")
        inc = a.include if a.include is not None else a.prefix / "include"
        cdef, header = inc / f"{a.name}_cdef.h", inc / f"{a.name}.h"
        for f in (cdef, header):
            if not f.is_file():
                raise UsageError(f"--include: {f} does not exist (give --prefix PREFIX or --include DIR)")
        consts, structs = header_layout(cdef.read_text(), a.name)
        dt = header_defines(header.read_text()).get(f"{a.name.upper()}_DT")
        if dt is None:
            raise UsageError(f"{header} defines no {a.name.upper()}_DT")
        n = round(a.t_final / dt) if math.isfinite(a.t_final) else 0
        if not (math.isfinite(a.t_final) and a.t_final > 0 and abs(n * dt - a.t_final) <= 1e-9 * a.t_final):
            raise UsageError(f"--t-final must be a positive multiple of DT = {dt:g} s, got {a.t_final}")
    except (UsageError, ValueError) as exc:
        print(f"run.py: {exc}", file=sys.stderr)
        return 2
    types = ctypes_structs(structs)
    so = load_library(lib, types, a.name)
    out = run(so, types, consts, dt, a.t_final, a.admittance == "rk4", a.name)
    print(f"# {a.name} (admittance {a.admittance}) through ctypes ({lib}), {n + 1} samples of DT = {dt:g} s")
    print(f"admittance {a.admittance}")
    for key in ("rmse", "final_t", "final_q", "final_dq", "final_x", "final_e", "not_ok"):
        print(key, " ".join(f"{v:.17g}" for v in out[key]))
    if out["first_error"] is not None:
        print(f"run.py: {out['first_error']}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
