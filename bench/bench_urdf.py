"""C benchmark of the 6-DoF URDF controllers against the dynamics alone; writes ``reports/bench_urdf.md``.

Issue 19 item 7: is the exported controller of a URDF arm (UR5, ``examples/ur5_joint_space.toml``, joint space
``x = q``) within 3x of the cost of the dynamics terms it needs? Measured side by side in ``--rounds``
interleaved rounds (every round visits every controller's every mode and every dynamics function once, so a
load change on the machine hits all alike); each figure is the median over the rounds, with min and max:

* per-call time of ``<prefix>_step``, ``_update`` and the fused ``_step_update`` of ``fxt`` and ``fxt-nn``,
  exactly as :mod:`bench.bench_c` measures them (the exported ``bench_step.c`` harness, 1000 valid states of
  :func:`bench.bench_c._states` visited cyclically, CLOCK_MONOTONIC once per batch of 100 calls, the median
  over the batches of a round);
* the dynamics alone: ``urdf_dyn(q, dq) -> M, C dq, G, J`` of :func:`fxtsym.models.urdf.export_urdf_model`
  (``C`` its Christoffel matrix, ``J`` the tip's position Jacobian), generated to C by CasADi
  (:func:`fxtsym.codegen.generate_casadi`, the export's generator) and timed by a harness of the same style
  (``bench_dyn.c``, written here) over the same ``q, dq``; besides, for the explanation, the model's
  ``dynamics`` outputs ``M, C, G, F`` (the matrix ``C`` the model-based law applies to ``alpha``) and
  ``M, C dq, G, J`` with ``C dq`` from adam's RNEA (``coriolis_term``) instead of the Christoffel matrix;
* the ratio step / dynamics alone per round (goal of issue 19: <= 3x), and where the cost is: SX
  instruction and libm-call counts (:func:`fxtsym.codegen.sx_op_counts`) of the law, its stabilising design
  ``alpha, dalpha``, and each dynamics term;
* optional, for scale: pinocchio's ``rnea`` and ``crba`` called from Python on the same ``q`` (per call,
  Python overhead included).

Every CasADi-generated file is compiled like the export's: ``-O2`` and :data:`fxtsym.codegen.STRICT_CFLAGS`,
plus :data:`fxtsym.codegen._build.GENERATED_CFLAGS`; the wrapper and the harnesses with the strict flags only.
Every dynamics Function is passed through ``ca.cse``, as the controller's step is (``build_controller``).

Run from the repository root::

    python -m bench.bench_urdf [--json reports/bench_urdf.json] [--rounds 5] [--calls 1000000]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca
import numpy as np

from bench.bench_c import _f, _machine, _parse, _python_ns, _run, _states, _stats
from fxtsym import codegen, config
from fxtsym._io import write_json, write_text
from fxtsym.codegen._build import GENERATED_CFLAGS
from fxtsym.models.urdf import UrdfArm, _urdf_text, export_urdf_model

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "codegen" / "build" / "bench_urdf"
REPORT = ROOT / "reports" / "bench_urdf.md"
CONFIG = ROOT / "examples" / "ur5_joint_space.toml"
CONTROLLERS = ("fxt", "fxt-nn")
MODES = ("step", "update", "step_update")
#: issue 19: the step within this factor of the dynamics alone
GOAL_RATIO = 3.0
#: the C file of the dynamics functions (the suffix gets GENERATED_CFLAGS in ``compile_objects``)
DYN_BASE = "fxtsym_urdf_dyn_casadi"
#: the reference of the goal; the other dynamics functions explain the cost
REFERENCE = "urdf_dyn"
#: libm calls named in the report (CasADi operations that are neither arithmetic nor comparisons)
LIBM = ("EXP", "LOG", "POW", "CONSTPOW", "SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "ATAN2", "SINH", "COSH",
        "TANH", "ERF", "LOG1P", "EXPM1", "HYPOT")


# --------------------------------------------------------------------------------------------- the functions

def _adam_coriolis(arm: UrdfArm, q: ca.SX, dq: ca.SX) -> ca.SX:
    """``C(q, dq) dq`` of adam's RNEA (``coriolis_term``) on the same URDF text as the model (identity base)."""
    from adam.casadi import KinDynComputations

    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(_urdf_text(arm))  # as fxtsym.models.urdf._adam_terms: adam reads a path
        tmp = f.name
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            kd = KinDynComputations(tmp, list(arm.joints), gravity=np.array([0.0, 0.0, -arm.gravity, 0, 0, 0]))
    finally:
        Path(tmp).unlink(missing_ok=True)
    return ca.SX(kd.coriolis_term(ca.SX.eye(4), q, ca.SX.zeros(6), dq))[6:]


def dynamics_functions(model) -> dict:
    """The dynamics Functions timed in C, all of ``(q, dq)`` and passed through ``ca.cse``.

    Parameters
    ----------
    model : fxtsym.models.urdf.UrdfModel

    Returns
    -------
    dict
        ``urdf_dyn``: ``M, C dq, G, J`` (the goal's reference; ``C`` the model's Christoffel matrix, ``J`` the
        tip's position Jacobian); ``urdf_dyn_model``: ``M, C, G, F`` (the model's ``dynamics``, ``C`` a
        matrix, as the model-based law uses it); ``urdf_dyn_rnea``: ``M, C dq, G, J`` with ``C dq`` of adam's
        RNEA.
    """
    q, dq = model.q, model.dq
    rnea = _adam_coriolis(model.arm, q, dq)
    specs = {REFERENCE: ([model.M, model.C @ dq, model.G, model.J], ["M", "Cdq", "G", "J"]),
             "urdf_dyn_model": ([model.M, model.C, model.G, model.F], ["M", "C", "G", "F"]),
             "urdf_dyn_rnea": ([model.M, rnea, model.G, model.J], ["M", "Cdq", "G", "J"])}
    return {nm: ca.Function(nm, [q, dq], ca.cse(outs), ["q", "dq"], names) for nm, (outs, names) in specs.items()}


def _op_names() -> dict:
    return {getattr(ca, "OP_" + nm): nm.lower() for nm in LIBM if hasattr(ca, "OP_" + nm)}


def counts(f: ca.Function) -> dict:
    """SX instructions, :func:`fxtsym.codegen.sx_op_counts` and the libm calls by name (``sin``, ``exp``, ...)."""
    names = _op_names()
    libm = {}
    for k in range(f.n_instructions()):
        nm = names.get(f.instruction_id(k))
        if nm is not None:
            libm[nm] = libm.get(nm, 0) + 1
    return {"instructions": int(f.n_instructions()), **codegen.sx_op_counts(f), "libm": dict(sorted(libm.items()))}


def term_counts(model) -> dict:
    """Counts of each dynamics term alone, as built (``raw``) and after ``ca.cse`` (``cse``).

    ``C v`` (v free) is what the model-based law needs (``C alpha``); ``C v (RNEA x2)`` is the same by
    polarisation of adam's RNEA ``h(q, w) = C(q, w) w``: ``C(q, dq) v = (h(dq + v) - h(dq - v)) / 4`` (the
    Christoffel symbols are symmetric), checked here against the matrix product.
    """
    q, dq = model.q, model.dq
    v = ca.SX.sym("v", model.arm.n)
    h = ca.Function("h", [q, dq], [_adam_coriolis(model.arm, q, dq)])
    cv_rnea = (h(q, dq + v) - h(q, dq - v)) / 4
    terms = {"M": ([q], [model.M]), "G": ([q], [model.G]), "J (tip, 3x6)": ([q], [model.J]),
             "C (Christoffel matrix)": ([q, dq], [model.C]), "C dq (Christoffel)": ([q, dq], [model.C @ dq]),
             "C v (Christoffel)": ([q, dq, v], [model.C @ v]),
             "C dq (adam RNEA)": ([q, dq], [_adam_coriolis(model.arm, q, dq)]),
             "C v (RNEA x2, polarised)": ([q, dq, v], [cv_rnea]),
             "M, C dq, G, J (urdf_dyn)": ([q, dq], [model.M, model.C @ dq, model.G, model.J]),
             "M, C, G (model dynamics)": ([q, dq], [model.M, model.C, model.G])}
    out = {}
    for nm, (ins, outs) in terms.items():
        out[nm] = {"raw": counts(ca.Function("f", ins, outs)), "cse": counts(ca.Function("f", ins, ca.cse(outs)))}
    rng = np.random.default_rng(1)
    a = [rng.normal(size=model.arm.n) for _ in range(3)]
    err = float(np.max(np.abs(np.asarray(ca.Function("a", [q, dq, v], [model.C @ v])(*a))
                              - np.asarray(ca.Function("b", [q, dq, v], [cv_rnea])(*a)))))
    return {"terms": out, "polarised_rnea_max_abs_err": err}


def law_counts(code) -> dict:
    """Counts of the exported ``_tau`` and ``_both``, and of the law's stabilising design ``alpha, dalpha``
    alone (:attr:`ControllerCode.law`, the exported law with its runtime inputs, with those outputs, ``ca.cse``)."""
    sx = code.law.sx_in()
    out = code.law.call(sx)
    names = list(code.law.name_out())
    design = ca.Function("design", sx, ca.cse([out[names.index(k)] for k in ("alpha", "dalpha")]))
    return {"tau": counts(code.tau), "both": counts(code.both), "design": counts(design)}


# ------------------------------------------------------------------------------------------------ the harness

_HARNESS = r"""/* bench_dyn.c -- per-call timing of the dynamics terms alone ({{funs}}).
 * Hand-written harness (bench/bench_urdf.py) in the style of fxtsym/codegen/templates/bench_step.c.in.
 *
 * Usage: ./bench_dyn FUNCTION STATES CALLS BATCH
 *        ./bench_dyn FUNCTION STATES dump       (the outputs at the first state, %.17g, one output a line)
 *   STATES  file, one state per line: q[N] dq[N]
 * The states are visited cyclically; the clock (CLOCK_MONOTONIC) is read once per batch and the
 * per-call time of a batch is its time / BATCH. Prints median, mean and minimum over the batches [ns per call].
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "{{base}}.h"

#define N {{n}}
#define MAXS 4096
#define MAXOUT {{maxout}}
#define SZ_ARG {{sz_arg}}
#define SZ_RES {{sz_res}}
#define SZ_IW {{sz_iw}}
#define SZ_W {{sz_w}}

typedef int (*eval_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef struct {
  const char *name;
  eval_t f;
  int n_out;
  int nnz[MAXOUT];
} entry;

static const entry table[] = {
{{table}}
};

static double qs[MAXS][N], dqs[MAXS][N];
static casadi_real out[{{nres}}], w[SZ_W + 1];
static casadi_int iw[SZ_IW + 1];

static int cmp(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double now_ns(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static int read_states(const char *path)
{
  FILE *f = fopen(path, "r");
  int ns = 0, i;
  double v[2 * N];
  if (f == NULL) return -1;
  while (ns < MAXS) {
    for (i = 0; i < 2 * N; ++i) {
      if (fscanf(f, "%lf", &v[i]) != 1) break;
    }
    if (i < 2 * N) break;
    memcpy(qs[ns], v, sizeof(double) * N);
    memcpy(dqs[ns], v + N, sizeof(double) * N);
    ++ns;
  }
  fclose(f);
  return ns;
}

int main(int argc, char **argv)
{
  const entry *e = NULL;
  const casadi_real *arg[SZ_ARG + 1];
  casadi_real *res[SZ_RES + 1];
  long calls, batch, nb, b, k, j = 0, bad = 0;
  int ns, i, off = 0, last = 0;
  double *per_call, sum = 0.0, checksum = 0.0;
  if (argc != 4 && argc != 5) {
    fprintf(stderr, "usage: %s FUNCTION STATES CALLS BATCH | FUNCTION STATES dump\n", argv[0]);
    return 1;
  }
  for (i = 0; i < (int)(sizeof table / sizeof table[0]); ++i) {
    if (strcmp(argv[1], table[i].name) == 0) e = &table[i];
  }
  ns = read_states(argv[2]);
  if (e == NULL || ns <= 0) {
    fprintf(stderr, "%s: unknown function or empty state file\n", argv[0]);
    return 1;
  }
  for (i = 0; i < e->n_out; ++i) {
    res[i] = out + off;
    off += e->nnz[i];
  }
  last = off - 1;
  if (argc == 4) {
    if (strcmp(argv[3], "dump") != 0) return 1;
    arg[0] = qs[0];
    arg[1] = dqs[0];
    if (e->f(arg, res, iw, w, 0) != 0) return 1;
    for (i = 0, off = 0; i < e->n_out; ++i) {
      for (k = 0; k < e->nnz[i]; ++k) printf("%s%.17g", k ? " " : "", out[off + k]);
      printf("\n");
      off += e->nnz[i];
    }
    return 0;
  }
  calls = atol(argv[3]);
  batch = atol(argv[4]);
  if (calls <= 0 || batch <= 0) {
    fprintf(stderr, "%s: bad arguments\n", argv[0]);
    return 1;
  }
  nb = calls / batch;
  per_call = (double *)malloc(sizeof(double) * (size_t)nb);
  if (per_call == NULL) return 1;
  for (b = 0; b < nb; ++b) {
    double t0 = now_ns(), t1;
    for (k = 0; k < batch; ++k) {
      arg[0] = qs[j];
      arg[1] = dqs[j];
      bad += e->f(arg, res, iw, w, 0) != 0;
      checksum += out[0] + out[last];
      if (++j == ns) j = 0;
    }
    t1 = now_ns();
    per_call[b] = (t1 - t0) / (double)batch;
    sum += per_call[b];
  }
  qsort(per_call, (size_t)nb, sizeof(double), cmp);
  printf("function %s\n", e->name);
  printf("calls %ld\n", nb * batch);
  printf("states %d\n", ns);
  printf("median_ns %.4f\n", per_call[nb / 2]);
  printf("mean_ns %.4f\n", sum / (double)nb);
  printf("min_ns %.4f\n", per_call[0]);
  printf("nonok %ld\n", bad);
  printf("checksum %.17g\n", checksum);
  free(per_call);
  return 0;
}
"""


def harness_source(funs: dict, n: int) -> str:
    """``bench_dyn.c`` for the Functions ``funs`` (generated into ``DYN_BASE.c``), ``n`` joints."""
    maxout = max(f.n_out() for f in funs.values())
    table = ",\n".join("  {\"%s\", %s, %d, {%s}}" % (nm, nm, f.n_out(),
                                                      ", ".join(str(f.nnz_out(i)) for i in range(f.n_out())))
                       for nm, f in funs.items())
    vals = {"funs": ", ".join(funs), "base": DYN_BASE, "n": str(n), "maxout": str(maxout), "table": table,
            "sz_arg": str(max(f.sz_arg() for f in funs.values())),
            "sz_res": str(max(f.sz_res() for f in funs.values())),
            "sz_iw": str(max(f.sz_iw() for f in funs.values())), "sz_w": str(max(f.sz_w() for f in funs.values())),
            "nres": str(max(sum(f.nnz_out(i) for i in range(f.n_out())) for f in funs.values()))}
    text = _HARNESS
    for k, v in vals.items():
        text = text.replace("{{" + k + "}}", v)
    return text


# ---------------------------------------------------------------------------------------------------- build

def _compile_controller(d: Path, prefix: str) -> None:
    srcs = [f"{prefix}_casadi.c", f"{prefix}.c", "bench_step.c"]  # the plant and the scenario harness: not timed
    objs = codegen.compile_objects(d, srcs, opt="-O2", pic=False)
    _run([*codegen.find_compiler(), "-o", "bench_step", *[o.name for o in objs], "-lm"], d)


def _compile_dynamics(d: Path) -> None:
    objs = codegen.compile_objects(d, [DYN_BASE + ".c", "bench_dyn.c"], opt="-O2", pic=False)
    _run([*codegen.find_compiler(), "-o", "bench_dyn", *[o.name for o in objs], "-lm"], d)


def build_controller(name: str, scenario, d: Path, pool: ThreadPoolExecutor) -> dict:
    """Export ``name`` for ``scenario`` with the harnesses (as :func:`bench.bench_c.build_one` for the paper's
    scenario), write its valid states, and submit its compilation to ``pool``; no timing."""
    res = codegen.export_c(name, scenario, d, force=True, bench=True, bounds="runtime")
    code, p = res.code, res.prefix
    job = pool.submit(_compile_controller, d, p)
    states, _ = _states(code)
    np.savetxt(d / "states.txt", states, fmt="%.17g")  # bench_step reads bare numbers
    return {"name": name, "prefix": p, "dir": d, "code": code, "states": states, "job": job,
            "counts": law_counts(code), "c_ns": {m: [] for m in MODES}}


def build_dynamics(model, d: Path, pool: ThreadPoolExecutor) -> dict:
    """Generate the dynamics Functions to C with the harness and submit their compilation to ``pool``."""
    d.mkdir(parents=True, exist_ok=True)
    funs = dynamics_functions(model)
    for fname, data in codegen.generate_casadi(list(funs.values()), DYN_BASE).items():
        (d / fname).write_bytes(data)
    (d / "bench_dyn.c").write_text(harness_source(funs, model.arm.n))
    job = pool.submit(_compile_dynamics, d)
    return {"dir": d, "funs": funs, "job": job, "counts": {nm: counts(f) for nm, f in funs.items()},
            "ns": {nm: [] for nm in funs}}


def check_dynamics_c(dyn: dict, q0: np.ndarray, dq0: np.ndarray) -> dict:
    """Max abs difference of each compiled dynamics function (``dump`` at the first state) to its Python eval."""
    d, out = dyn["dir"], {}
    for nm, f in dyn["funs"].items():
        lines = _run([d / "bench_dyn", nm, "states.txt", "dump"], d).splitlines()
        ref = f(q0, dq0)
        err = 0.0
        for i in range(f.n_out()):
            c = np.array([float(x) for x in lines[i].split()]) if f.nnz_out(i) else np.zeros(0)
            py = np.array(ca.DM(ref[i]).nonzeros(), dtype=float)
            err = max(err, float(np.max(np.abs(c - py))) if c.size else 0.0)
        out[nm] = err
    return out


# ------------------------------------------------------------------------------------------------ pinocchio

def pinocchio_setup(arm: UrdfArm, model, qs: np.ndarray, dqs: np.ndarray):
    """pinocchio's model of the same URDF and its agreement with the model (``None`` without pinocchio)."""
    try:
        import pinocchio as pin
    except ImportError:
        return None
    pm = pin.buildModelFromUrdf(arm.path)
    if [pm.names[i] for i in range(1, pm.njoints)] != list(arm.joints):
        return None  # a URDF with other moving joints: not the same arm
    pm.gravity.linear = np.array([0.0, 0.0, -arm.gravity])
    data = pm.createData()
    zero = np.zeros(pm.nv)
    fd = model.functions["dynamics"]
    em = eb = 0.0
    for q, dq in zip(qs[:20], dqs[:20]):
        M, C, G, _ = (np.asarray(v, float) for v in fd(q, dq))
        Mp = pin.crba(pm, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T  # crba fills the upper triangle
        em = max(em, float(np.max(np.abs(Mp - M))))
        eb = max(eb, float(np.max(np.abs(pin.rnea(pm, data, q, dq, zero) - (C @ dq + G.ravel())))))
    args = {"rnea": [(pm, data, q, dq, zero) for q, dq in zip(qs[:200], dqs[:200])],
            "crba": [(pm, data, q) for q in qs[:200]]}
    return {"pin": pin, "args": args, "version": pin.__version__, "M_max_abs_err": em,
            "rnea_max_abs_err": eb, "ns": {"rnea": [], "crba": []}}


# ------------------------------------------------------------------------------------------------ measuring

def measure_round(ctls: list, dyn: dict, pin, calls: int) -> None:
    """One round of every measurement (appended): each controller's three modes, each dynamics function,
    pinocchio."""
    for r in ctls:
        d = r["dir"]
        for mode in MODES:
            out = _parse(_run([d / "bench_step", mode, "states.txt", calls, 100], d))
            if int(out["nonok"]) != 0:
                raise RuntimeError(f"{r['name']} {mode}: {out['nonok']} benchmark states not OK")
            r["c_ns"][mode].append(float(out["median_ns"]))
    d = dyn["dir"]
    for nm in dyn["funs"]:
        out = _parse(_run([d / "bench_dyn", nm, "states.txt", calls, 100], d))
        if int(out["nonok"]) != 0:
            raise RuntimeError(f"{nm}: {out['nonok']} calls returned non-zero")
        dyn["ns"][nm].append(float(out["median_ns"]))
    if pin is not None:
        for key, f in (("rnea", pin["pin"].rnea), ("crba", pin["pin"].crba)):
            pin["ns"][key].append(_python_ns(f, pin["args"][key]))


def finish(r: dict, dyn: dict) -> dict:
    """A controller's row: medians with min and max, the per-round ratios to the reference."""
    ref = dyn["ns"][REFERENCE]
    c = {m: _stats(v) for m, v in r["c_ns"].items()}
    ratio = {m: _stats([s / x for s, x in zip(r["c_ns"][m], ref)]) for m in ("step", "step_update")}
    ratio_model = _stats([s / x for s, x in zip(r["c_ns"]["step"], dyn["ns"]["urdf_dyn_model"])])
    ratio_rnea = _stats([s / x for s, x in zip(r["c_ns"]["step"], dyn["ns"]["urdf_dyn_rnea"])])
    return {"controller": r["name"], "prefix": r["prefix"], "step_ns": c["step"], "update_ns": c["update"],
            "step_update_ns": c["step_update"], "step_over_dynamics": ratio["step"],
            "step_update_over_dynamics": ratio["step_update"], "step_over_model_dynamics": ratio_model,
            "step_over_rnea_dynamics": ratio_rnea, "goal_met": bool(ratio["step"]["median"] <= GOAL_RATIO),
            "instructions_over_dynamics": r["counts"]["tau"]["instructions"]
            / dyn["counts"][REFERENCE]["instructions"],
            "states": int(len(r["states"])), "m": int(r["code"].m), "counts": r["counts"]}


# --------------------------------------------------------------------------------------------------- report

def _libm(c: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in c["libm"].items()) or "-"


_DYN_LABEL = {REFERENCE: "`urdf_dyn`: M, C dq, G, J (Christoffel C; the goal's reference)",
              "urdf_dyn_model": "`urdf_dyn_model`: M, C (matrix), G, F (the model's `dynamics`)",
              "urdf_dyn_rnea": "`urdf_dyn_rnea`: M, C dq (adam RNEA), G, J"}


def write_report(doc: dict, path: Path = REPORT) -> Path:
    """The markdown report of :func:`main`'s document (as written to ``--json``)."""
    rows, dyn, terms = doc["controllers"], doc["dynamics"], doc["terms"]
    flags = " ".join(codegen.STRICT_CFLAGS) + " -O2"
    gen = " ".join(GENERATED_CFLAGS)
    ref = dyn["functions"][REFERENCE]
    L = ["# URDF (UR5, 6-DoF) controller vs dynamics benchmark (`python -m bench.bench_urdf`)", "",
         f"Machine: {doc['machine']}.", "",
         f"Scenario `{doc['config']}` (n = {doc['n']} joints, joint space x = q). Compiled with `{flags}`, the "
         f"CasADi-generated files (the controllers' `*_casadi.c` and the dynamics' `{DYN_BASE}.c`) also with "
         f"`{gen}`, the wrappers and harnesses without (as `bench/bench_c.py`).",
         f"{doc['rounds']} interleaved rounds (each round runs every controller's three modes and every dynamics "
         "function once); every figure is the median over the rounds, with (min-max). Per round: the median over "
         f"batches of 100 calls, {doc['calls']:,} calls, {rows[0]['states']} valid states (of `bench.bench_c._states`) "
         "visited cyclically; the dynamics functions on the same q, dq (`bench_dyn.c`, same harness style). Every "
         "dynamics Function went through `ca.cse`, as the controller's step does.", "",
         "## Per-call cost", "",
         "| controller | C step [ns] | C update [ns] | C step_update [ns] | step / dynamics | step_update / dynamics "
         "| SX instr. (tau) | flops (tau) | libm calls (tau) |",
         "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r["counts"]["tau"]
        L.append(f"| {r['controller']} | {_f(r['step_ns'])} | {_f(r['update_ns'])} | {_f(r['step_update_ns'])} | "
                 f"{_f(r['step_over_dynamics'], '{:.2f}')}x | {_f(r['step_update_over_dynamics'], '{:.2f}')}x | "
                 f"{c['instructions']} | {c['flops']} | {_libm(c)} |")
    L += ["", "| dynamics alone (q, dq ->) | C call [ns] | SX instr. | flops | libm calls |", "|---|---|---|---|---|"]
    for nm, f in dyn["functions"].items():
        L.append(f"| {_DYN_LABEL.get(nm, nm)} | {_f(f['ns'])} | {f['counts']['instructions']} | "
                 f"{f['counts']['flops']} | {_libm(f['counts'])} |")
    L += ["", f"## Goal (issue 19): step <= {GOAL_RATIO:.0f}x the dynamics alone (`urdf_dyn`)", ""]
    for r in rows:
        v = r["step_over_dynamics"]["median"]
        L.append(f"- {r['controller']}: **{'met' if r['goal_met'] else 'not met'}** "
                 f"(step {r['step_ns']['median']:.0f} ns / dynamics {ref['ns']['median']:.0f} ns = {v:.2f}x; "
                 f"fused step_update {r['step_update_over_dynamics']['median']:.2f}x; SX instructions "
                 f"{r['instructions_over_dynamics']:.2f}x).")
    L += ["", "Against the other two references (step / reference, median of the per-round ratios):", "",
          "| controller | / `urdf_dyn` | / `urdf_dyn_model` (C matrix) | / `urdf_dyn_rnea` (RNEA C dq) |",
          "|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['controller']} | {r['step_over_dynamics']['median']:.2f}x | "
                 f"{r['step_over_model_dynamics']['median']:.2f}x | {r['step_over_rnea_dynamics']['median']:.2f}x |")
    rn = dyn["functions"]["urdf_dyn_rnea"]
    L += ["", "The goal's reference computes C dq from the model's Christoffel matrix (CasADi AD of adam's M), as "
              "the model provides it; an RNEA C dq makes the same four terms "
              f"{ref['ns']['median'] / rn['ns']['median']:.1f}x cheaper ({rn['ns']['median']:.0f} ns), and against "
              "that reference the ratio is the last column.", "",
          "## Where the cost is (SX counts, per call)", "",
          "Each dynamics term alone, as built and after `ca.cse`:", "",
          "| term | instr. (raw) | instr. (cse) | flops (cse) | libm calls (cse) |", "|---|---|---|---|---|"]
    for nm, t in terms["terms"].items():
        L.append(f"| {nm} | {t['raw']['instructions']} | {t['cse']['instructions']} | {t['cse']['flops']} | "
                 f"{_libm(t['cse'])} |")
    L += ["", f"`C v (RNEA x2, polarised)` = (h(q, dq + v) - h(q, dq - v)) / 4 with h the RNEA C(q, w) w; it agrees "
              f"with the Christoffel C v to {terms['polarised_rnea_max_abs_err']:.1e} at a random state.", "",
          "The law, its stabilising design alone (`alpha, dalpha`, the TVIBLF/fixed-time terms of every axis, "
          "no model), and the dynamics it evaluates:", "",
          "| controller | tau instr. | design (alpha, dalpha) instr. | model terms in tau | tau libm calls | "
          "design libm calls | step_update instr. |",
          "|---|---|---|---|---|---|---|"]
    mcg = terms["terms"]["M, C, G (model dynamics)"]["cse"]["instructions"]
    for r in rows:
        c = r["counts"]
        model = f"M, C, G ({mcg} instr.)" if "sin" in c["tau"]["libm"] else "none (no sin/cos)"
        L.append(f"| {r['controller']} | {c['tau']['instructions']} | {c['design']['instructions']} | {model} | "
                 f"{_libm(c['tau'])} | {_libm(c['design'])} | {c['both']['instructions']} |")
    L += ["", "Parts share subexpressions after `ca.cse`, so they need not add up to the total.", ""]
    L += doc.get("findings", [])
    pin = doc.get("pinocchio")
    L += ["", "## For scale: pinocchio from Python (optional; includes the Python call overhead)", ""]
    if pin is None:
        L.append("pinocchio not available (or its model of the URDF has other joints): not measured.")
    else:
        L += [f"pinocchio {pin['version']}, `pin.rnea(model, data, q, dq, 0)` and `pin.crba(model, data, q)` on the "
              "same q, dq (200 states cyclically), median over batches of 100, 20,000 calls per round (the harness "
              "of bench_c's Python call):", "",
              "| call | per call [ns] |", "|---|---|",
              f"| rnea (C dq + G) | {_f(pin['rnea_ns'])} |", f"| crba (M) | {_f(pin['crba_ns'])} |", "",
              f"Agreement with the model: M {pin['M_max_abs_err']:.1e}, C dq + G {pin['rnea_max_abs_err']:.1e} "
              "(max abs, 20 states)."]
    chk = doc["checks"]
    L += ["", "## Checks", "",
          "Max abs difference of each compiled dynamics function (its outputs at the first state) to the same "
          "Function evaluated in Python: " + ", ".join(f"`{k}` {v:.1e}" for k, v in chk["c_vs_python"].items()) + ".",
          f"`urdf_dyn` against the model's `functions[\"dynamics\"]` (C dq = C @ dq) and `[\"kinematics\"]` (J) at "
          f"a random state: {chk['dyn_vs_model']:.1e}.", "", f"Total benchmark wall time {doc['wall_s']:.0f} s."]
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, "\n".join(L) + "\n")


def dyn_vs_model(model, fun: ca.Function, seed: int = 7) -> float:
    """Max abs difference of ``urdf_dyn`` to the model's ``dynamics`` (``C dq = C @ dq``) and ``kinematics``
    (``J``) at a random state."""
    rng = np.random.default_rng(seed)
    q, dq = rng.uniform(-np.pi, np.pi, model.arm.n), rng.normal(0, 1, model.arm.n)
    M, Cdq, G, J = (np.asarray(v, float) for v in fun(q, dq))
    M0, C0, G0, _ = (np.asarray(v, float) for v in model.functions["dynamics"](q, dq))
    J0 = np.asarray(model.functions["kinematics"](q, dq)[2], float)
    return float(max(np.max(np.abs(M - M0)), np.max(np.abs(Cdq.ravel() - C0 @ dq)),
                     np.max(np.abs(G - G0)), np.max(np.abs(J - J0))))


def _findings(rows: list, dyn: dict, terms: dict) -> list:
    """What the numbers say (each sentence a number of this run)."""
    t = terms["terms"]
    ref = dyn["functions"][REFERENCE]
    c_share = t["C dq (Christoffel)"]["cse"]["instructions"] / t["M, C dq, G, J (urdf_dyn)"]["cse"]["instructions"]
    L = ["Findings of this run:", "",
         f"- The Christoffel C dominates the dynamics: C dq from the C matrix is "
         f"{t['C dq (Christoffel)']['cse']['instructions']} of `urdf_dyn`'s "
         f"{t['M, C dq, G, J (urdf_dyn)']['cse']['instructions']} instructions ({100 * c_share:.0f}%), against "
         f"{t['C dq (adam RNEA)']['cse']['instructions']} for the RNEA C dq and "
         f"{t['C v (RNEA x2, polarised)']['cse']['instructions']} for C v by two RNEA passes "
         f"(the law needs C alpha, not C dq). C dq costs as much as the whole matrix: SX keeps the n^2 entries "
         "and the product adds n^2 multiply-adds."]
    mcg = t["M, C, G (model dynamics)"]["cse"]["instructions"]
    for r in rows:
        c = r["counts"]
        tau, des, m = c["tau"]["instructions"], c["design"]["instructions"], r["m"]
        model = "sin" in c["tau"]["libm"]  # the runtime-input law has no sin/cos but the arm's
        parts = f"design {des} + model terms M, C, G {mcg} = {des + mcg}" if model else f"design {des}"
        L.append(f"- {r['controller']}: {parts} of tau's {tau} instructions "
                 f"({100 * (des + (mcg if model else 0)) / tau:.0f}%); beyond the dynamics the law's cost is its "
                 f"stabilising design, {des / m:.0f} instructions per axis with per axis "
                 + ", ".join(f"{v / m:g} {k}" for k, v in c["design"]["libm"].items())
                 + (", and the fixed-time feedback's " + f"{c['tau']['libm'].get('constpow', 0) / m:g} pow per axis"
                    if c["tau"]["libm"].get("constpow") else "")
                 + ("" if model else "; this law evaluates no dynamics at all (model-free RBF network instead)") + ".")
        L.append(f"- {r['controller']}: step {r['step_ns']['median']:.0f} ns = "
                 f"{r['step_over_dynamics']['median']:.2f}x `urdf_dyn` ({ref['ns']['median']:.0f} ns); tau has "
                 f"{c['tau']['instructions']} instructions ({r['instructions_over_dynamics']:.2f}x `urdf_dyn`'s), of "
                 f"which the stabilising design alone (alpha, dalpha of the {r['m']} axes) is "
                 f"{c['design']['instructions']}; libm calls in tau: {_libm(c['tau'])} (against "
                 f"{_libm(ref['counts'])} in `urdf_dyn`).")
    return L


# ----------------------------------------------------------------------------------------------------- main

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1_000_000, help="C calls per measurement and round")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (medians with min and max)")
    ap.add_argument("--config", default=str(CONFIG), help="URDF scenario TOML (default: the UR5 example)")
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), metavar="NAME")
    ap.add_argument("--report", default=str(REPORT), help="markdown report")
    ap.add_argument("--json", default=None, metavar="PATH", help="also write the results as JSON")
    ap.add_argument("--build", default=str(BUILD), metavar="DIR", help="build directory (exports, harnesses)")
    ap.add_argument("--no-pinocchio", action="store_true", help="skip the optional pinocchio timing")
    args = ap.parse_args(argv)
    if args.calls < 100 or args.rounds < 1:
        ap.error("--calls must be >= 100 and --rounds >= 1")
    codegen.find_compiler()
    machine = _machine()
    t0 = time.perf_counter()
    sc = config.load(args.config)
    if not sc.plant.urdf:
        ap.error(f"{args.config}: not a URDF plant ([plant] urdf)")
    arm = UrdfArm.from_plant(sc.plant)
    model = export_urdf_model(arm)
    build = Path(args.build)
    with ThreadPoolExecutor(max_workers=2) as pool:  # the compilers run while Python exports the next one
        dyn = build_dynamics(model, build / "dynamics", pool)
        ctls = [build_controller(nm, sc, build / nm, pool) for nm in args.controllers]
        terms = term_counts(model)
        for x in (dyn, *ctls):
            x["job"].result()
    n = arm.n
    states = ctls[0]["states"]
    qs, dqs = states[:, 1:1 + n], states[:, 1 + n:1 + 2 * n]
    np.savetxt(dyn["dir"] / "states.txt", np.hstack([qs, dqs]), fmt="%.17g")
    checks = {"c_vs_python": check_dynamics_c(dyn, qs[0], dqs[0]),
              "dyn_vs_model": dyn_vs_model(model, dyn["funs"][REFERENCE])}
    bad = {k: v for k, v in checks["c_vs_python"].items() if not v <= 1e-9}
    if bad or not checks["dyn_vs_model"] <= 1e-12:
        raise RuntimeError(f"the timed dynamics functions disagree with the model: {checks}")
    pin = None if args.no_pinocchio else pinocchio_setup(arm, model, qs, dqs)
    for k in range(args.rounds):
        measure_round(ctls, dyn, pin, args.calls)
        print(f"round {k + 1}/{args.rounds} done", flush=True)
    rows = [finish(r, dyn) for r in ctls]
    dfun = {nm: {"outputs": list(f.name_out()), "ns": _stats(dyn["ns"][nm]), "counts": dyn["counts"][nm]}
            for nm, f in dyn["funs"].items()}
    for r in rows:
        print(f"{r['controller']:>8}: C step {r['step_ns']['median']:.0f} ns, "
              f"update {r['update_ns']['median']:.0f} ns, "
              f"step_update {r['step_update_ns']['median']:.0f} ns; step / dynamics "
              f"{r['step_over_dynamics']['median']:.2f}x (goal <= {GOAL_RATIO:.0f}x: "
              f"{'met' if r['goal_met'] else 'not met'})", flush=True)
    for nm, f in dfun.items():
        print(f"{nm:>16}: {f['ns']['median']:.0f} ns", flush=True)
    doc = {"machine": machine, "config": str(Path(args.config).resolve().relative_to(ROOT))
           if Path(args.config).resolve().is_relative_to(ROOT) else str(args.config),
           "n": n, "rounds": args.rounds, "calls": args.calls, "wall_s": None,
           "opt": "-O2", "strict_cflags": list(codegen.STRICT_CFLAGS), "generated_cflags": list(GENERATED_CFLAGS),
           "goal_ratio": GOAL_RATIO, "reference": REFERENCE, "controllers": rows,
           "dynamics": {"functions": dfun}, "terms": terms, "checks": checks, "pinocchio": None}
    if pin is not None:
        doc["pinocchio"] = {"version": pin["version"], "rnea_ns": _stats(pin["ns"]["rnea"]),
                            "crba_ns": _stats(pin["ns"]["crba"]), "M_max_abs_err": pin["M_max_abs_err"],
                            "rnea_max_abs_err": pin["rnea_max_abs_err"], "includes_python_overhead": True}
    doc["findings"] = _findings(rows, doc["dynamics"], terms)
    doc["wall_s"] = time.perf_counter() - t0
    out = write_report(doc, Path(args.report))
    print(f"-> {out}")
    if args.json:
        print(f"-> {write_json(Path(args.json), doc)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
