"""C benchmark of the exported controllers (``fxtsym export-c``); writes ``reports/bench_c.md``.

For each of the six controllers:

* per-call time of ``<prefix>_step`` (the torque), ``_update`` and the fused
  ``_step_update`` in C (``fxtsym/codegen/templates/bench_step.c.in``: CLOCK_MONOTONIC
  read once per batch of 100 calls, median over the batches, >= 1e6 calls,
  1000 valid states visited cyclically), compiled with ``-O2`` and the
  strict flags (no warning switched off);
* the same ``casadi.Function`` (``<prefix>_tau``, and the controller's full
  ``step``) called from Python, median per call, and the ratio;
* SX instruction counts and flops per call (:func:`fxtsym.codegen.sx_op_counts`);
* the whole 60-s, 1 kHz scenario in C (``bench_scenario.c.in``: generated plant
  RK4 + ``_step_update`` + human force), median and best wall time of 10 runs
  and the real-time factors; where the sampled loop itself leaves the valid set
  (a status != OK), the first such time is reported.

Run from the repository root::

    /tmp/venv/bin/python -m bench.bench_c [--calls 1000000] [--controllers fxt-nn ...]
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

from fxtsym import codegen, config, registry

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "codegen" / "build" / "bench"
REPORT = ROOT / "reports" / "bench_c.md"
GOAL_STEP_NS = 300.0
GOAL_RT = 2000.0


def _states(code, n_states: int = 1000, seed: int = 0) -> np.ndarray:
    """Valid states (status OK) along the scenario: arm near x_d(t), x_r near x_d, random W."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 59.9, n_states)
    rows = codegen.measured_rows(code, t)
    out = []
    for r in rows:
        xa = np.asarray(code.init(r[0])[0]).ravel() + rng.normal(0, 0.005, code.n_xa)
        W = rng.normal(0, 0.5, code.n_W)
        n, m = code.n, code.m
        st, _ = codegen.reference_step(code, r[0], r[1:1 + n], r[1 + n:1 + 2 * n], r[1 + 2 * n:1 + 2 * n + m], xa, W)
        if st == codegen.STATUS["OK"]:
            out.append(np.concatenate([r, xa, W]))
    return np.array(out)


def _run(cmd, cwd) -> str:
    return subprocess.run([str(c) for c in cmd], cwd=cwd, check=True, capture_output=True, text=True,
                          timeout=1800).stdout


def _parse(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        k, _, v = line.partition(" ")
        out[k] = v.strip()
    return out


def _python_ns(f, states: np.ndarray, n: int, m: int, n_xa: int, calls: int = 20000, batch: int = 100) -> float:
    """Median per-call time [ns] of ``f(t, q, dq, fe, xa, W)`` called from Python with NumPy rows."""
    args = []
    a = 1 + 2 * n + m  # start of xa in a row t, q (n), dq (n), fe (m), xa, W
    for r in states[:200]:
        args.append((float(r[0]), r[1:1 + n], r[1 + n:1 + 2 * n], r[1 + 2 * n:a], r[a:a + n_xa], r[a + n_xa:]))
    per = []
    j = 0
    for _ in range(calls // batch):
        t0 = time.perf_counter_ns()
        for _ in range(batch):
            f(*args[j])
            j = (j + 1) % len(args)
        per.append((time.perf_counter_ns() - t0) / batch)
    return float(np.median(per))


def bench_one(name: str, calls: int, repeats: int) -> dict:
    d = BUILD / name
    res = codegen.export_c(name, config.paper_scenario(), d, force=True, bench=True)
    code, p = res.code, res.prefix
    objs = codegen.compile_objects(d, [f"{p}_casadi.c", f"{p}.c", f"{p}_plant_casadi.c", "bench_step.c",
                                       "bench_scenario.c"], opt="-O2", pic=False)
    o = {Path(x).stem: Path(x).name for x in objs}
    cc = codegen.find_compiler()
    _run([*cc, "-o", "bench_step", o["bench_step"], o[p], o[f"{p}_casadi"], "-lm"], d)
    _run([*cc, "-o", "bench_scenario", o["bench_scenario"], o[p], o[f"{p}_casadi"], o[f"{p}_plant_casadi"], "-lm"], d)
    states = _states(code)
    np.savetxt(d / "states.txt", states, fmt="%.17g")  # bench_step reads bare numbers
    c_ns = {}
    for mode in ("step", "update", "step_update"):
        r = _parse(_run([d / "bench_step", mode, "states.txt", calls, 100], d))
        assert int(r["nonok"]) == 0, (name, mode, r)
        c_ns[mode] = float(r["median_ns"])
    py_tau = _python_ns(code.tau, states, code.n, code.m, code.n_xa)
    py_step = _python_ns(code.step, states, code.n, code.m, code.n_xa)
    scen = _parse(_run([d / "bench_scenario", 60, repeats, "traj.txt"], d))
    traj = np.loadtxt(d / "traj.txt")
    bad = np.flatnonzero(traj[:, 1] != 0)
    sim_diff = None
    if not bad.size:  # the C loop against fxtsym.sim's rk/zoh run (which integrates f_e(t) inside the sample)
        from fxtsym import sim

        ref = sim.simulate(None, name)
        dq_ = np.max(np.abs(traj[:, 2:2 + code.n] - ref.q[:-1]), axis=1)
        before = traj[:, 0] < config.paper_scenario().admittance.t_on
        sim_diff = (float(np.max(dq_[before])), float(np.max(dq_)))
    counts = {}
    for key, f in (("tau", code.tau), ("update", code.update), ("both", code.both), ("step", code.step)):
        counts[key] = {"instructions": int(f.n_instructions()), **codegen.sx_op_counts(f)}
    return {"name": name, "prefix": p, "c_ns": c_ns, "py_tau_ns": py_tau, "py_step_ns": py_step,
            "counts": counts, "rt": float(scen["realtime_factor"]), "wall": float(scen["median_wall_s"]),
            "wall_min": float(scen["min_wall_s"]),
            "nonok": int(scen["nonok"]), "first_bad": float(traj[bad[0], 0]) if bad.size else None,
            "first_bad_status": int(traj[bad[0], 1]) if bad.size else None, "states": len(states),
            "sim_diff": sim_diff}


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


def write_report(rows: list, calls: int, machine: str, wall: float, path: Path = REPORT, repeats: int = 5) -> Path:
    flags = " ".join(codegen.STRICT_CFLAGS) + " -O2"
    L = ["# C export benchmark (`python -m bench.bench_c`)", "",
         f"Machine: {machine}.", "",
         f"Compiled with `{flags}`, every file including the CasADi-generated one (no warning switched off).",
         f"C timings: median over batches of 100 calls, {calls:,} calls per entry, "
         f"{rows[0]['states']} valid states visited cyclically. Python: the same `casadi.Function` called with "
         "NumPy arguments (`f(t, q, dq, fe, xa, W)`), median over batches of 100, 20,000 calls.", "",
         "## Per-call cost", "",
         "| controller | C step [ns] | C update [ns] | C step_update [ns] | Python `_tau` [ns] | ratio | "
         "Python full `step` [ns] | SX instr. (tau) | flops (tau) | transc. / pow (tau) | flops (step_update) | "
         "pow (step_update) |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r["counts"]
        L.append(f"| {r['name']} | {r['c_ns']['step']:.0f} | {r['c_ns']['update']:.0f} | "
                 f"{r['c_ns']['step_update']:.0f} | {r['py_tau_ns']:.0f} | {r['py_tau_ns'] / r['c_ns']['step']:.0f}x | "
                 f"{r['py_step_ns']:.0f} | {c['tau']['instructions']} | {c['tau']['flops']} | "
                 f"{c['tau']['transcendental']} / {c['tau']['pow']} | {c['both']['flops']} | {c['both']['pow']} |")
    fx = next((r for r in rows if r["name"] == "fxt-nn"), None)
    if fx is not None:
        ok = fx["c_ns"]["step"] <= GOAL_STEP_NS
        L += ["", f"Goal: FxTTVIBLF+NN step <= {GOAL_STEP_NS:.0f} ns at -O2: "
                  f"**{'met' if ok else 'not met'}** ({fx['c_ns']['step']:.0f} ns)."]
    L += ["", "flops = SX operations other than input/output/constant loads; transc. = those calling libm "
              "(exp, log1p, sin, cos, pow); pow = real powers x^c (each a libm `pow` call in the C, "
              "typically the dominant cost of the fixed-time terms).", "",
          "## Whole scenario in C (60 s at 1 kHz)", "",
          "Generated plant step (eq1) (classical RK4 over each 1 ms sample, tau and f_e held) + "
          f"`_step_update` + the human force (fe); {repeats} timed runs (median and best: the best is the "
          "estimate least disturbed by other load on the machine).", "",
          "| controller | median wall [ms] | real-time factor (median) | best wall [ms] | real-time factor (best) | "
          "samples with status != OK | first at t [s] (status) | max abs q diff vs `fxtsym.sim` [rad]: t < 20 s / all |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fb = "-" if r["first_bad"] is None else f"{r['first_bad']:.3f} ({r['first_bad_status']})"
        sd = "-" if r["sim_diff"] is None else f"{r['sim_diff'][0]:.1e} / {r['sim_diff'][1]:.1e}"
        L.append(f"| {r['name']} | {1e3 * r['wall']:.1f} | {r['rt']:.0f}x | {1e3 * r['wall_min']:.1f} | "
                 f"{60.0 / r['wall_min']:.0f}x | {r['nonok']} | {fb} | {sd} |")
    L += ["", f"Goal: >= {GOAL_RT:.0f}x real time. A run whose sampled loop leaves the valid set (a status "
              "!= OK: the law itself diverges at 1 kHz ZOH, as in `fxtsym.sim`'s rk/zoh run) is not a "
              "meaningful real-time factor: after the first failure the step returns early with tau = 0. "
              "The q difference to `fxtsym.sim` (rk, zoh, same grid) is rounding while f_e = 0 (t < 20 s); "
              "after that it comes from the discretisation: the C loop holds f_e over each sample (exact ZOH "
              "of (eq10), tau_e = J^T f_e held in the plant), the simulator evaluates f_e(t) inside the RK4 "
              "stages.", "",
          f"Total benchmark wall time {wall:.0f} s."]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(L) + "\n")
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1_000_000, help="C calls per timing (>= 1e6 for the report)")
    ap.add_argument("--repeats", type=int, default=10, help="timed runs of the 60-s scenario")
    ap.add_argument("--controllers", nargs="+", default=list(registry.CONTROLLERS), metavar="NAME")
    ap.add_argument("--report", default=str(REPORT))
    args = ap.parse_args(argv)
    bad = [c for c in args.controllers if c not in registry.CONTROLLERS]
    if bad:
        ap.error(f"--controllers must be among {', '.join(registry.CONTROLLERS)}, got {bad}")
    if args.calls < 100 or args.repeats < 1:
        ap.error("--calls must be >= 100 and --repeats >= 1")
    codegen.find_compiler()
    machine = _machine()
    t0 = time.perf_counter()
    rows = []
    for nm in args.controllers:
        r = bench_one(nm, args.calls, args.repeats)
        print(f"{nm:>10}: C step {r['c_ns']['step']:.0f} ns, update {r['c_ns']['update']:.0f} ns, "
              f"fused {r['c_ns']['step_update']:.0f} ns; Python {r['py_tau_ns']:.0f} ns; scenario {r['rt']:.0f}x "
              f"(non-OK {r['nonok']})", flush=True)
        rows.append(r)
    out = write_report(rows, args.calls, machine, time.perf_counter() - t0, Path(args.report), args.repeats)
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
