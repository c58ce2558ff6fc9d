"""C benchmark of the exported controllers (``fxtsym export-c``); writes ``reports/bench_c.md`` (and ``--json``).

For each of the six controllers, measured in ``--rounds`` interleaved rounds (every round visits every
controller and every measurement once, so a load change on the machine hits all alike); each figure is
the median over the rounds, with min and max:

* per-call time of ``<prefix>_step`` (the torque), ``_update`` and the fused ``_step_update`` in C
  (``fxtsym/codegen/templates/bench_step.c.in``: CLOCK_MONOTONIC read once per batch of 100 calls, median
  over the batches of a round, 1000 valid states visited cyclically), compiled with ``-O2`` and the strict
  flags, the CasADi-generated files also with ``GENERATED_CFLAGS`` (``fxtsym/codegen/_build.py``);
* the same ``casadi.Function`` (``<prefix>_tau``) called from Python with NumPy arguments, median per call,
  and the ratio to the C step;
* SX instruction counts and flops per call (:func:`fxtsym.codegen.sx_op_counts`);
* the whole 60-s, 1 kHz scenario in C (``bench_scenario.c.in``: scenario inputs and force + ``_step_update``
  + generated plant RK4), its real-time factor; where the sampled loop itself leaves the valid set (a status
  other than OK/SATURATED), the first such time is reported.

Run from the repository root::

    python -m bench.bench_c [--json reports/bench_c.json] [--rounds 5] [--calls 1000000] [--controllers fxt-nn ...]
"""
from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from fxtsym import codegen, config
from fxtsym.laws import registry
from fxtsym._io import write_json, write_text
from fxtsym.codegen._build import GENERATED_CFLAGS
from fxtsym.codegen._twins import law_arguments, reference_inputs

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "codegen" / "build" / "bench"
REPORT = ROOT / "reports" / "bench_c.md"
GOAL_STEP_NS = 300.0
GOAL_IBLF_NS = 120.0
GOAL_RT = 2000.0
GOAL_RATIO = 100.0
#: the IBLF laws keep a constant bound taken from the scenario: their runtime bounds would be refused
SCENARIO_BOUNDS = ("iblf", "iblf-nn")


def _states(code, n_states: int = 1000, seed: int = 0) -> tuple:
    """Valid states (status OK) along the scenario: arm near x_d(t), x_r near x_d, random W.

    Returns the rows ``t q dq fe xa W`` of ``bench_step`` (``xa = [x_d; dx_d] + e``) and, per row, the
    positional arguments of ``code.tau`` (for the Python call).
    """
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 59.9, n_states)
    rows, calls = [], []
    n, m = code.n, code.m
    for r in codegen.measured_rows(code, t):
        tt, q, dq, fe = r[0], r[1:1 + n], r[1 + n:1 + 2 * n], r[1 + 2 * n:1 + 2 * n + m]
        e = rng.normal(0, 0.005, code.n_xa)
        W = rng.normal(0, 0.5, code.n_W)
        inp = reference_inputs(code, tt)
        st, _ = codegen.reference_step(code, tt, q, dq, fe, inp, e, W)
        if st != codegen.STATUS["OK"]:
            continue
        xd, dxd = (np.asarray(v, float).ravel() for v in code.desired(tt)[:2])
        rows.append(np.concatenate([r[:1 + 2 * n + m], np.concatenate([xd, dxd]) + e, W]))
        args = law_arguments(code, tt, q, dq, fe, inp, e, W)
        calls.append([args[nm] for nm in code.tau.name_in()])
    return np.array(rows), calls


def _run(cmd, cwd) -> str:
    return subprocess.run([str(c) for c in cmd], cwd=cwd, check=True, capture_output=True, text=True,
                          timeout=1800).stdout


def _parse(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        k, _, v = line.partition(" ")
        out[k] = v.strip()
    return out


def _python_ns(f, calls_args: list, calls: int = 20000, batch: int = 100) -> float:
    """Median per-call time [ns] of ``f(*args)`` (``code.tau``) called from Python with NumPy arguments."""
    args = calls_args[:200]
    per = []
    j = 0
    for _ in range(calls // batch):
        t0 = time.perf_counter_ns()
        for _ in range(batch):
            f(*args[j])
            j = (j + 1) % len(args)
        per.append((time.perf_counter_ns() - t0) / batch)
    return float(np.median(per))


def _stats(values) -> dict:
    v = [float(x) for x in values]
    return {"median": float(np.median(v)), "min": min(v), "max": max(v)}


def build_one(name: str) -> dict:
    """Export ``name`` with the benchmark harnesses, compile them, write the states; no timing."""
    d = BUILD / name
    bounds = "scenario" if name in SCENARIO_BOUNDS else "runtime"
    res = codegen.export_c(name, config.paper_scenario(), d, force=True, bench=True, bounds=bounds)
    code, p = res.code, res.prefix
    srcs = sorted(x.name for x in d.glob("*.c") if x.name not in ("main.c",))
    objs = codegen.compile_objects(d, srcs, opt="-O2", pic=False)
    o = {Path(x).stem: Path(x).name for x in objs}
    lib = [o[k] for k in o if k not in ("bench_step", "bench_scenario")]
    ctl_lib = [x for x in lib if "_plant_" not in x]
    cc = codegen.find_compiler()
    _run([*cc, "-o", "bench_step", o["bench_step"], *ctl_lib, "-lm"], d)
    _run([*cc, "-o", "bench_scenario", o["bench_scenario"], *lib, "-lm"], d)
    states, calls = _states(code)
    np.savetxt(d / "states.txt", states, fmt="%.17g")  # bench_step reads bare numbers
    counts = {}
    for key, f in (("tau", code.tau), ("both", code.both)):
        counts[key] = {"instructions": int(f.n_instructions()), **codegen.sx_op_counts(f)}
    return {"name": name, "prefix": p, "dir": d, "code": code, "calls": calls, "states": len(states),
            "counts": counts, "bounds": bounds, "c_ns": {"step": [], "update": [], "step_update": []},
            "py_ns": [], "rt": [], "nonok": 0, "first_bad": None, "first_bad_status": None}


def measure_round(r: dict, calls: int) -> None:
    """One round of every measurement of one controller (appended to ``r``)."""
    d = r["dir"]
    for mode in ("step", "update", "step_update"):
        out = _parse(_run([d / "bench_step", mode, "states.txt", calls, 100], d))
        if int(out["nonok"]) != 0:
            raise RuntimeError(f"{r['name']} {mode}: {out['nonok']} benchmark states not OK")
        r["c_ns"][mode].append(float(out["median_ns"]))
    r["py_ns"].append(_python_ns(r["code"].tau, r["calls"]))
    scen = _parse(_run([d / "bench_scenario", 60, 1], d))
    r["rt"].append(float(scen["realtime_factor"]))
    r["nonok"] = int(scen["nonok"])


def finish(r: dict) -> dict:
    """Medians with min and max over the rounds; the first non-OK sample of the loop (untimed run)."""
    d = r["dir"]
    _run([d / "bench_scenario", 60, 1, "traj.txt"], d)
    traj = np.loadtxt(d / "traj.txt")
    bad = np.flatnonzero((traj[:, 1] != 0) & (traj[:, 1] != codegen.STATUS.get("SATURATED", -1)))
    if bad.size:
        r["first_bad"], r["first_bad_status"] = float(traj[bad[0], 0]), int(traj[bad[0], 1])
    c = {m: _stats(v) for m, v in r["c_ns"].items()}
    py = _stats(r["py_ns"])
    ratio = [p / s for p, s in zip(r["py_ns"], r["c_ns"]["step"])]
    return {"controller": r["name"], "step_ns": c["step"], "step_update_ns": c["step_update"],
            "update_ns": c["update"], "python_call_ns": py, "python_over_c_step": _stats(ratio),
            "scenario_realtime_factor": _stats(r["rt"]), "scenario_nonok_samples": r["nonok"],
            "scenario_first_bad": None if r["first_bad"] is None else
            {"t": r["first_bad"], "status": r["first_bad_status"]},
            "bounds": r["bounds"], "states": r["states"], "counts": r["counts"]}


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = codegen.find_compiler()
    ver = subprocess.run([*cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"{cpu}, {os.cpu_count()} CPUs, load avg {load:.2f} at start; {ver}"


def _f(st: dict, fmt: str = "{:.0f}") -> str:
    return f"{fmt.format(st['median'])} ({fmt.format(st['min'])}-{fmt.format(st['max'])})"


def write_report(rows: list, calls: int, machine: str, wall: float, path: Path = REPORT, rounds: int = 5) -> Path:
    """The markdown report of :func:`main`'s rows (as written to ``--json``)."""
    flags = " ".join(codegen.STRICT_CFLAGS) + " -O2"
    gen = " ".join(GENERATED_CFLAGS)
    L = ["# C export benchmark (`python -m bench.bench_c`)", "",
         f"Machine: {machine}.", "",
         f"Compiled with `{flags}`, every file including the CasADi-generated ones (no warning switched off); "
         f"the CasADi-generated files (`*_casadi.c`) also with `{gen}`, the wrapper and harnesses without.",
         f"{rounds} interleaved rounds (each round runs every controller's every measurement once); every "
         "figure is the median over the rounds, with (min-max). C timings: per round the median over batches "
         f"of 100 calls, {calls:,} calls, {rows[0]['states']} valid states visited cyclically. Python: the same "
         "`casadi.Function` (`<prefix>_tau`) called with NumPy arguments, median over batches of 100, 20,000 "
         "calls per round. Runtime reference and bounds (the export default; IBLF laws: `--bounds scenario`).", "",
         "## Per-call cost", "",
         "| controller | C step [ns] | C step_update [ns] | C update [ns] | Python `_tau` [ns] | Python / C step | "
         "SX instr. (tau) | flops (tau) | transc. / pow (tau) | flops (step_update) | pow (step_update) |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r["counts"]
        L.append(f"| {r['controller']} | {_f(r['step_ns'])} | {_f(r['step_update_ns'])} | {_f(r['update_ns'])} | "
                 f"{_f(r['python_call_ns'])} | {_f(r['python_over_c_step'])}x | {c['tau']['instructions']} | "
                 f"{c['tau']['flops']} | {c['tau']['transcendental']} / {c['tau']['pow']} | {c['both']['flops']} | "
                 f"{c['both']['pow']} |")
    L += ["", "Goals (issue 9):"]
    for r in rows:
        goal = {"fxt-nn": GOAL_STEP_NS, "iblf": GOAL_IBLF_NS}.get(r["controller"])
        if goal is not None:
            v = r["step_ns"]["median"]
            L.append(f"- {r['controller']} step <= {goal:.0f} ns: **{'met' if v <= goal else 'not met'}** "
                     f"({v:.0f} ns{'' if v <= goal else f', {v / goal:.2f}x the goal'}).")
    worst = min(rows, key=lambda r: r["python_over_c_step"]["median"])
    L.append(f"- C step >= {GOAL_RATIO:.0f}x faster than the Python call: "
             f"**{'met' if worst['python_over_c_step']['median'] >= GOAL_RATIO else 'not met'}** "
             f"(lowest: {worst['controller']}, {worst['python_over_c_step']['median']:.0f}x).")
    worst = min(rows, key=lambda r: r["scenario_realtime_factor"]["median"])
    L.append(f"- whole scenario >= {GOAL_RT:.0f}x real time for every controller: "
             f"**{'met' if worst['scenario_realtime_factor']['median'] >= GOAL_RT else 'not met'}** "
             f"(lowest: {worst['controller']}, {worst['scenario_realtime_factor']['median']:.0f}x).")
    L += ["", "flops = SX operations other than input/output/constant loads; transc. = those calling libm "
              "(exp, log, log1p, sin, cos, pow); pow = real powers x^c (each a libm `pow` call in the C).", "",
          "## Whole scenario in C (60 s at 1 kHz)", "",
          "Per sample: `_scenario_inputs(t)` and `_scenario_force(t)` + `_step_update(t, DT, ...)` + the generated "
          "plant step (eq1) (classical RK4 over the 1 ms sample, tau and f_e held); one timed run per round.", "",
          "| controller | real-time factor | samples with status != OK | first at t [s] (status) |",
          "|---|---|---|---|"]
    for r in rows:
        fb = r["scenario_first_bad"]
        fb = "-" if fb is None else f"{fb['t']:.3f} ({fb['status']})"
        L.append(f"| {r['controller']} | {_f(r['scenario_realtime_factor'])}x | {r['scenario_nonok_samples']} | {fb} |")
    L += ["", "A run whose sampled loop leaves the valid set (the law itself diverges at 1 kHz ZOH, as in "
              "`fxtsym.sim`'s rk/zoh run) is not a meaningful real-time factor: after the first failure the step "
              "returns early with tau = 0.", "", f"Total benchmark wall time {wall:.0f} s."]
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, "\n".join(L) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1_000_000, help="C calls per measurement and round")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (medians with min and max)")
    ap.add_argument("--controllers", nargs="+", default=list(registry.names()), metavar="NAME")
    ap.add_argument("--report", default=str(REPORT), help="markdown report")
    ap.add_argument("--json", default=None, metavar="PATH", help="also write the rows as JSON")
    args = ap.parse_args(argv)
    bad = [c for c in args.controllers if c not in registry.names()]
    if bad:
        ap.error(f"--controllers must be among {', '.join(registry.names())}, got {bad}")
    if args.calls < 100 or args.rounds < 1:
        ap.error("--calls must be >= 100 and --rounds >= 1")
    codegen.find_compiler()
    machine = _machine()
    t0 = time.perf_counter()
    built = [build_one(nm) for nm in args.controllers]
    for k in range(args.rounds):
        for r in built:
            measure_round(r, args.calls)
        print(f"round {k + 1}/{args.rounds} done", flush=True)
    rows = [finish(r) for r in built]
    for r in rows:
        print(f"{r['controller']:>10}: C step {r['step_ns']['median']:.0f} ns, step_update "
              f"{r['step_update_ns']['median']:.0f} ns; Python {r['python_call_ns']['median']:.0f} ns "
              f"({r['python_over_c_step']['median']:.0f}x); scenario {r['scenario_realtime_factor']['median']:.0f}x "
              f"(non-OK {r['scenario_nonok_samples']})", flush=True)
    wall = time.perf_counter() - t0
    out = write_report(rows, args.calls, machine, wall, Path(args.report), args.rounds)
    print(f"-> {out}")
    if args.json:
        doc = {"machine": machine, "rounds": args.rounds, "calls": args.calls, "wall_s": wall,
               "generated_cflags": list(GENERATED_CFLAGS), "controllers": rows}
        print(f"-> {write_json(Path(args.json), doc)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
