"""Benchmark of simulate() and of campaigns: warm and cold simulation, runs per second, pool and Dask scaling.

Run from the repository root: ``python -m bench.bench_campaign [--json PATH] [--md PATH]`` (default
``reports/bench_campaign.json`` and ``.md``). Measured side by side in one run, each a median over
``--repeats``:

* ``simulate()`` warm (the loop built and in memory) of the paper's scenario, 60 s at 1 kHz;
* the whole ``fxtsym simulate`` process, cold (an empty ``FXTSYM_CACHE_DIR``) and on a cache hit;
* a campaign of 60-s, 1 kHz runs (one structure, the gains varying as inputs): runs per second in
  one process after the first build, a process pool of 1 and of 2 workers, and a Dask
  ``LocalCluster`` of 2 single-threaded workers (steady state: each worker has built before the clock
  starts), with the ratios the issue's targets are stated in.

Targets (issue 10): simulate() warm <= 0.3 s; the process <= 1.5 s cold, <= 1 s on a cache hit; >= 5 runs
per second per core; 2 workers >= 1.8 x one; Dask within 15 % of the 2-process pool.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"simulate_warm_s": ("<=", 0.3), "process_cold_s": ("<=", 1.5), "process_cache_hit_s": ("<=", 1.0),
           "runs_per_s_per_core": (">=", 5.0), "pool2_over_pool1": (">=", 1.8), "dask2_over_pool2": (">=", 0.85)}


def _spec(n: int, t_final: float, controller: str):
    from fxtsym.campaign import spec_from_dict

    return spec_from_dict({"campaign": {"name": "bench", "controllers": [controller]},
                           "run": {"t_final": t_final, "lyapunov": False},
                           "axes": {"gains.k1[0]": {"linspace": [5.0, 9.0, n]}}})


def _tasks(n, t_final, controller, workers, offset=0.0):
    from fxtsym.campaign import build_runs
    from fxtsym.campaign._runner import make_tasks

    spec = _spec(n, t_final, controller)
    runs = build_runs(spec)
    if offset:  # other values than the warm-up's (no result is reused)
        from dataclasses import replace

        runs = [replace(r, scenario=replace(r.scenario, gains=replace(
            r.scenario.gains, k1=(r.scenario.gains.k1[0] + offset, r.scenario.gains.k1[1])))) for r in runs]
    tasks, _ = make_tasks(runs, spec, workers)  # the campaign's own task sizes
    return tasks


def _throughput(backend, tasks) -> float:
    """Runs per second of ``backend`` on ``tasks`` (all must finish ok)."""
    from fxtsym.campaign._runner import _Stop

    stop = _Stop()
    t0 = time.perf_counter()
    n = 0
    for _, outs, err in backend.run(tasks, stop):
        if err or any(o["status"] != "ok" for _, o in outs):
            raise RuntimeError(f"bench run failed: {err or [o['message'] for _, o in outs]}")
        n += len(outs)
    return n / (time.perf_counter() - t0)


def _process(args: list, env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "fxtsym.cli", *args], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default="reports/bench_campaign.json", help="output JSON")
    ap.add_argument("--md", default="reports/bench_campaign.md", help="output Markdown")
    ap.add_argument("--t-final", type=float, default=60.0, help="duration of each run [s]")
    ap.add_argument("--runs", type=int, default=24, help="runs per campaign measurement")
    ap.add_argument("--repeats", type=int, default=3, help="repeats of each measurement (medians)")
    ap.add_argument("--controller", default="fxt")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask measurement")
    ap.add_argument("--no-process", action="store_true", help="skip the fxtsym simulate process measurements")
    args = ap.parse_args(argv)

    import fxtsym
    from fxtsym.campaign._runner import _Dask, _Local, _Pool

    sc = fxtsym.paper_scenario()
    r = {"t_final": args.t_final, "runs": args.runs, "repeats": args.repeats, "controller": args.controller,
         "cpu_count": os.cpu_count(), "fxtsym": fxtsym.__version__}

    fxtsym.simulate(sc, args.controller, t_final=args.t_final)
    warm = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        fxtsym.simulate(sc, args.controller, t_final=args.t_final)
        warm.append(time.perf_counter() - t0)
    r["simulate_warm_s"] = statistics.median(warm)

    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-") as tmp:
        if args.no_process:
            r["process_cold_s"] = r["process_cache_hit_s"] = None
        cmd = ["simulate", "--controller", args.controller, "--t-final", str(args.t_final), "--out", tmp + "/o"]
        cold, hit = [], []
        for i in range(0 if args.no_process else args.repeats):
            env = {**os.environ, "FXTSYM_CACHE_DIR": f"{tmp}/cache{i}"}
            cold.append(_process(cmd, env))
            hit.append(_process(cmd, env))
        if cold:
            r["process_cold_s"], r["process_cache_hit_s"] = statistics.median(cold), statistics.median(hit)

    local = _Local()
    _throughput(local, _tasks(1, args.t_final, args.controller, 1))  # the first build
    per_core = [_throughput(local, _tasks(args.runs, args.t_final, args.controller, 1, offset=0.01 * (k + 1)))
                for k in range(args.repeats)]
    r["runs_per_s_per_core"] = statistics.median(per_core)

    backends = {"pool1": lambda: _Pool(1, "forkserver"), "pool2": lambda: _Pool(2, "forkserver")}
    cluster = None
    if not args.no_dask:
        from distributed import LocalCluster

        cluster = LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                               dashboard_address=None)
        backends["dask2"] = lambda: _Dask(cluster.scheduler_address)
    rates = {k: [] for k in backends}
    try:
        open_ = {k: f() for k, f in backends.items()}
        for k, b in open_.items():  # every worker builds (or loads) its simulator before the clock starts
            _throughput(b, _tasks(4 * 2, args.t_final, args.controller, 2))
        for rep in range(args.repeats):  # interleaved, so that the machine's load hits all alike
            for k, b in open_.items():
                rates[k].append(_throughput(b, _tasks(args.runs, args.t_final, args.controller, 2,
                                                      offset=0.01 * (rep + 1))))
        for b in open_.values():
            b.close()
    finally:
        if cluster is not None:
            cluster.close()
    for k, v in rates.items():
        r[f"{k}_runs_per_s"] = statistics.median(v)
    r["pool2_over_pool1"] = r["pool2_runs_per_s"] / r["pool1_runs_per_s"]
    if "dask2" in rates:
        r["dask2_over_pool2"] = r["dask2_runs_per_s"] / r["pool2_runs_per_s"]
    r["targets"] = {k: {"op": op, "target": v, "value": r.get(k),
                        "met": None if r.get(k) is None else (r[k] <= v if op == "<=" else r[k] >= v)}
                    for k, (op, v) in TARGETS.items()}

    from fxtsym._io import write_json, write_text

    write_json(Path(args.json), r)
    lines = ["# Benchmark: simulate() and campaigns", "",
             f"`python -m bench.bench_campaign --t-final {args.t_final:g} --runs {args.runs} --repeats {args.repeats}`"
             f" ({os.cpu_count()} cores, controller {args.controller}, fxtsym {fxtsym.__version__}); medians.", "",
             "| measurement | value | target | met |", "|---|---:|---:|---|"]
    for k, t in r["targets"].items():
        v = "-" if t["value"] is None else f"{t['value']:.3g}"
        lines.append(f"| {k} | {v} | {t['op']} {t['target']:g} | {'-' if t['met'] is None else t['met']} |")
    lines += ["", "Runs per second: " + ", ".join(f"{k} {r[f'{k}_runs_per_s']:.3g}" for k in rates) + "."]
    write_text(Path(args.md), "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(json.dumps({k: r[k] for k in r if k != "targets"}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
