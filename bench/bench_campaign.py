"""Benchmark of simulate() and of campaigns: warm and cold simulation, runs per second, pool and Dask scaling.

Run from the repository root: ``python -m bench.bench_campaign [--json PATH] [--md PATH]`` (default
``reports/bench_campaign.json`` and ``.md``). Measured side by side in one run, medians over ``--repeats``
rounds (``--rounds`` for the short steady-state ones), the rounds of what is compared interleaved:

* ``simulate()`` warm (the loop built and in memory) of the paper's scenario, 60 s at 1 kHz;
* the whole ``fxtsym simulate`` process, cold (an empty ``FXTSYM_CACHE_DIR``) and on a cache hit;
* the 32-run grid of issue 20 (``examples/campaigns/small_grid.toml``'s two gains at 4 x 4 points, its two
  controllers fxt and tviblf, 2-s runs, its Lyapunov diagnostics on as shipped):

  - a user's campaign: the whole ``fxtsym campaign`` process with 1 and with 2 pool workers and on a Dask
    ``LocalCluster`` of 2 single-threaded workers (started on 127.0.0.1 and stopped here), the cache holding
    the simulators and the Lyapunov bound's constants (what every campaign after the first costs), start-up
    of Python, of the pool and of its workers included; and once with 2 workers from an empty cache, with who
    built what (issue 20: the parent builds each structure and computes the bound's constants once, the
    workers load them);
  - runs per second in one process once built (the campaign's tasks, in this process);
  - steady state: a pool of 1 and of 2 workers and the Dask cluster, each worker holding its simulators
    before the clock starts (every round has other gain values, so no result is reused), with the CPU time
    the workers got (``/proc``): on a machine that other work loads, 2 workers get fewer than 2 cores.

Targets (issue 10): simulate() warm <= 0.3 s; the process <= 1.5 s cold, <= 1 s on a cache hit. Issue 20, on
the 32-run grid: >= 40 runs per second per core once built; 2 workers >= 1.8 x one, judged on the whole
campaign (a user's campaign: ``campaign_2_over_1``), the steady state beside it; Dask within 15 % of the
2-process pool, judged in steady state (a Dask cluster outlives a campaign: its workers keep their simulators
in memory, which a pool's fresh workers cannot); no simulator and no bound built by a worker.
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
           "runs_per_s_per_core": (">=", 40.0), "campaign_2_over_1": (">=", 1.8),
           "steady_pool2_over_pool1": (">=", 1.8), "steady_dask2_over_pool2": (">=", 0.85),
           "cold_worker_built": ("<=", 0), "cold_worker_bound_computed": ("<=", 0)}

#: the 32-run grid as a campaign file (``{offset}``: shifts the first gain's values)
GRID_TOML = """[campaign]
name = "grid32"
controllers = ["fxt", "tviblf"]

[run]
t_final = 2.0
rmse_t0 = 1.0

[axes]
"gains.k1[0]" = {{ linspace = [{lo}, {hi}, 4] }}
"gains.kappa1[1]" = {{ linspace = [15.0, 30.0, 4] }}
"""


def _grid(offset: float = 0.0, t_final: float = 2.0):
    """The 32-run grid: small_grid.toml's axes at 4 x 4 points (shifted by ``offset``), fxt and tviblf, 2-s runs."""
    from fxtsym.campaign import spec_from_dict

    return spec_from_dict({"campaign": {"name": "grid32", "controllers": ["fxt", "tviblf"]},
                           "run": {"t_final": t_final, "rmse_t0": 1.0},
                           "axes": {"gains.k1[0]": {"linspace": [5.0 + offset, 10.0 + offset, 4]},
                                    "gains.kappa1[1]": {"linspace": [15.0, 30.0, 4]}}})


def _tasks(workers, offset=0.0, t_final=2.0):
    from fxtsym.campaign import build_runs
    from fxtsym.campaign._execute import bound_structures
    from fxtsym.campaign._runner import make_tasks

    spec = _grid(offset, t_final)
    tasks, _ = make_tasks(build_runs(spec), spec, workers)  # the campaign's own task sizes
    bound_structures(tasks)  # as run_campaign ships them: the Lyapunov bound's gain-free constants
    return tasks


def _cpu_s(pids) -> float:
    """CPU seconds (user + system) the processes ``pids`` used so far (``/proc``; 0 where it is not there)."""
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    out = 0.0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            out += (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            pass
    return out


def _worker_pids(backend) -> list:
    """The worker processes of a pool or a Dask cluster (none for the in-process backend)."""
    if hasattr(backend, "client"):
        return list(backend.client.run(os.getpid).values())
    if hasattr(backend, "ex"):
        return list((getattr(backend.ex, "_processes", None) or {}).keys())
    return []


def _throughput(backend, tasks) -> tuple:
    """``(runs per second, cores the workers got)`` of ``backend`` on ``tasks`` (all must finish ok)."""
    from fxtsym.campaign._runner import _Stop

    pids = _worker_pids(backend)
    stop = _Stop()
    c0, t0 = _cpu_s(pids), time.perf_counter()
    n = 0
    for _, outs, err in backend.run(tasks, stop):
        if err or any(o["status"] != "ok" for _, o in outs):
            raise RuntimeError(f"bench run failed: {err or [o['message'] for _, o in outs]}")
        n += len(outs)
    el = time.perf_counter() - t0
    return n / el, (_cpu_s(pids) - c0) / el


def _process(args: list, env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "fxtsym.cli", *args], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def _campaign(spec_path: Path, out: Path, opts: list) -> dict:
    """A whole ``fxtsym campaign`` process: its wall time, the runs' own wall time, its ``builds``."""
    wall = _process(["campaign", str(spec_path), "--out", str(out), "--quiet", "--no-figures", *opts], dict(os.environ))
    meta = json.loads((out / "campaign.json").read_text())
    recs = [json.loads(x) for x in (out / "runs.jsonl").read_text().splitlines()]
    if meta["counts"]["ok"] != 32:
        raise RuntimeError(f"bench campaign failed: {meta['counts']}")
    return {"wall_s": wall, "runs_s": sum(r["wall_s"] or 0.0 for r in recs), "builds": meta.get("builds")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default="reports/bench_campaign.json", help="output JSON")
    ap.add_argument("--md", default="reports/bench_campaign.md", help="output Markdown")
    ap.add_argument("--t-final", type=float, default=60.0, help="duration of the simulate() runs [s]")
    ap.add_argument("--repeats", type=int, default=5, help="rounds of each measurement (medians)")
    ap.add_argument("--rounds", type=int, default=7, help="rounds of the steady-state measurements (medians)")
    ap.add_argument("--controller", default="fxt", help="controller of the simulate() measurements")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask measurements")
    ap.add_argument("--no-process", action="store_true", help="skip the fxtsym simulate process measurements")
    args = ap.parse_args(argv)

    import fxtsym
    from fxtsym.campaign._runner import _Dask, _Local, _Pool

    sc = fxtsym.paper_scenario()
    r = {"t_final": args.t_final, "grid_runs": 32, "grid_t_final": 2.0, "repeats": args.repeats,
         "rounds": args.rounds, "controller": args.controller, "cpu_count": os.cpu_count(),
         "fxtsym": fxtsym.__version__,
         "load_average_start": os.getloadavg()}  # other work on the machine takes cores from the workers

    fxtsym.simulate(sc, args.controller, t_final=args.t_final)
    warm = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        fxtsym.simulate(sc, args.controller, t_final=args.t_final)
        warm.append(time.perf_counter() - t0)
    r["simulate_warm_s"] = statistics.median(warm)

    cluster = None
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-") as tmp:
        tmp = Path(tmp)
        if args.no_process:
            r["process_cold_s"] = r["process_cache_hit_s"] = None
        cmd = ["simulate", "--controller", args.controller, "--t-final", str(args.t_final), "--out", str(tmp / "o")]
        cold, hit = [], []
        for i in range(0 if args.no_process else args.repeats):
            env = {**os.environ, "FXTSYM_CACHE_DIR": str(tmp / f"cache{i}")}
            cold.append(_process(cmd, env))
            hit.append(_process(cmd, env))
        if cold:
            r["process_cold_s"], r["process_cache_hit_s"] = statistics.median(cold), statistics.median(hit)

        spec_path = tmp / "grid32.toml"
        spec_path.write_text(GRID_TOML.format(lo=5.0, hi=10.0))
        # the whole campaign from an empty cache (2 workers): who built what
        os.environ["FXTSYM_CACHE_DIR"] = str(tmp / "campaign-cache")
        c = _campaign(spec_path, tmp / "cold", ["--workers", "2"])
        r["cold_campaign_2_workers_s"], r["cold_builds"] = c["wall_s"], c["builds"]
        r["cold_worker_built"] = (c["builds"] or {}).get("worker_built")
        r["cold_worker_bound_computed"] = (c["builds"] or {}).get("worker_bound_computed")
        try:
            if not args.no_dask:
                from distributed import LocalCluster

                # started after FXTSYM_CACHE_DIR is set: its workers look where the campaigns' parents build
                cluster = LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                                       dashboard_address=None)
            # a user's campaign, the cache holding its simulators and bounds: 1 and 2 workers and Dask, interleaved
            kinds = {"pool1": ["--workers", "1"], "pool2": ["--workers", "2"]}
            if cluster is not None:
                kinds["dask2"] = ["--scheduler", cluster.scheduler_address]
            whole = {k: [] for k in kinds}
            for rep in range(args.repeats):
                for k, opts in kinds.items():
                    whole[k].append(_campaign(spec_path, tmp / f"whole-{k}-{rep}", opts))
            for k, v in whole.items():
                r[f"campaign_{k}_s"] = statistics.median(x["wall_s"] for x in v)
                r[f"campaign_{k}_runs_s"] = statistics.median(x["runs_s"] for x in v)
                r[f"campaign_{k}_builds"] = v[-1]["builds"]
                r[f"campaign_{k}_rounds_s"] = [x["wall_s"] for x in v]
            r["campaign_2_over_1"] = r["campaign_pool1_s"] / r["campaign_pool2_s"]
            r["campaign_rounds_2_over_1"] = [a["wall_s"] / b["wall_s"] for a, b in zip(whole["pool1"], whole["pool2"])]
            # what binds: the part of the 1-worker campaign outside its runs does not shrink with a second
            # worker (Python, imports, the parent's checks and loads, the pool's start, each worker's loads)
            fixed = r["campaign_pool1_s"] - r["campaign_pool1_runs_s"]
            r["campaign_fixed_s"] = fixed
            r["campaign_2_over_1_bound"] = r["campaign_pool1_s"] / (fixed + r["campaign_pool1_runs_s"] / 2)
            if cluster is not None:
                r["campaign_dask2_over_pool2"] = r["campaign_pool2_s"] / r["campaign_dask2_s"]

            from fxtsym import sim

            sim.clear_cache(disk=False)
            local = _Local()
            _throughput(local, _tasks(1))  # loads the simulators into this process
            per_core = [_throughput(local, _tasks(1, offset=0.01 * (k + 1)))[0] for k in range(args.repeats)]
            r["runs_per_s_per_core"] = statistics.median(per_core)

            backends = {"pool1": lambda: _Pool(1, "forkserver"), "pool2": lambda: _Pool(2, "forkserver")}
            if cluster is not None:
                backends["dask2"] = lambda: _Dask(cluster.scheduler_address)
            rates, cores = {k: [] for k in backends}, {k: [] for k in backends}
            open_ = {k: f() for k, f in backends.items()}
            try:
                for k, b in open_.items():  # every worker loads its simulators before the clock starts
                    for w in range(3):
                        _throughput(b, _tasks(2, offset=-0.01 * (w + 1)))
                loads = []
                for rep in range(args.rounds):  # interleaved, so that the machine's load hits all alike
                    loads.append(os.getloadavg()[0])
                    for k, b in open_.items():
                        rate, core = _throughput(b, _tasks(2, offset=0.1 + 0.01 * (rep + 1)))
                        rates[k].append(rate)
                        cores[k].append(core)
            finally:
                for b in open_.values():
                    b.close()
        finally:
            if cluster is not None:
                cluster.close()
            os.environ.pop("FXTSYM_CACHE_DIR", None)
    for k in rates:
        r[f"{k}_runs_per_s"] = statistics.median(rates[k])
        r[f"{k}_worker_cores"] = statistics.median(cores[k])
        r[f"{k}_runs_per_worker_cpu_s"] = statistics.median(a / c for a, c in zip(rates[k], cores[k]) if c > 0)
        r[f"{k}_rounds_runs_per_s"] = rates[k]
    r["steady_load_average_1min"] = loads
    r["steady_pool2_over_pool1"] = r["pool2_runs_per_s"] / r["pool1_runs_per_s"]
    r["steady_rounds_pool2_over_pool1"] = [a / b for a, b in zip(rates["pool2"], rates["pool1"])]
    if "dask2" in rates:
        r["steady_dask2_over_pool2"] = r["dask2_runs_per_s"] / r["pool2_runs_per_s"]
        r["steady_rounds_dask2_over_pool2"] = [a / b for a, b in zip(rates["dask2"], rates["pool2"])]
    r["load_average_end"] = os.getloadavg()
    r["targets"] = {k: {"op": op, "target": v, "value": r.get(k),
                        "met": None if r.get(k) is None else (r[k] <= v if op == "<=" else r[k] >= v)}
                    for k, (op, v) in TARGETS.items()}

    from fxtsym._io import write_json, write_text

    write_json(Path(args.json), r)
    lines = ["# Benchmark: simulate() and campaigns", "",
             f"`python -m bench.bench_campaign --t-final {args.t_final:g} --repeats {args.repeats} --rounds "
             f"{args.rounds}` ({os.cpu_count()} cores, simulate() of {args.controller}, fxtsym {fxtsym.__version__}); "
             f"medians over {args.repeats} rounds ({args.rounds} for the steady state), the rounds of what is "
             "compared interleaved, measured side by side in one run. Campaign figures: the 32-run grid (fxt and "
             "tviblf on small_grid.toml's two gains at 4 x 4 points, 2-s runs, Lyapunov diagnostics on).", "",
             "| measurement | value | target | met |", "|---|---:|---:|---|"]
    for k, t in r["targets"].items():
        v = "-" if t["value"] is None else f"{t['value']:.3g}"
        lines.append(f"| {k} | {v} | {t['op']} {t['target']:g} | {'-' if t['met'] is None else t['met']} |")
    dask_whole = (f", on the Dask cluster {r['campaign_dask2_s']:.2f} s ({r['campaign_dask2_over_pool2']:.2f} x the "
                  "2-worker pool; its workers outlive a campaign and keep the simulators in memory)"
                  if "campaign_dask2_s" in r else "")
    lines += ["", "**A user's campaign** (the whole `fxtsym campaign` process, the cache holding the simulators and "
              f"the bound's constants): 1 worker {r['campaign_pool1_s']:.2f} s, 2 workers {r['campaign_pool2_s']:.2f} s "
              f"(`campaign_2_over_1` = {r['campaign_2_over_1']:.2f}, the goal's figure; per round "
              + ", ".join(f"{x:.2f}" for x in r["campaign_rounds_2_over_1"]) + f"){dask_whole}. What binds: "
              f"the 32 runs themselves take {r['campaign_pool1_runs_s']:.2f} s in the 1-worker campaign (their "
              "`wall_s`; the first run of each structure in a worker includes loading its simulator, which each "
              f"worker does again); the other {r['campaign_fixed_s']:.2f} s (Python and fxtsym imports, the "
              "specification and scenario checks, the parent's load of each simulator, the fork server's imports, "
              "the records and summary) does not shrink with a second worker, so, by Amdahl's law on these "
              f"medians, no number of workers can exceed about {r['campaign_pool1_s'] / r['campaign_fixed_s']:.2f} x "
              f"and 2 workers about {r['campaign_2_over_1_bound']:.2f} x (`campaign_2_over_1_bound`; the rounds "
              "scatter by some 0.1 x). 1.8 x needs about 8 x the fixed part in runs: longer runs or a larger "
              "grid.", "",
              "**Steady state** (every worker holding its simulators): runs per second "
              + ", ".join(f"{k} {r[f'{k}_runs_per_s']:.3g}" for k in rates)
              + "; the workers got " + ", ".join(f"{k} {r[f'{k}_worker_cores']:.2f}" for k in rates)
              + " cores (CPU seconds per second of the measurement), i.e. runs per worker CPU second "
              + ", ".join(f"{k} {r[f'{k}_runs_per_worker_cpu_s']:.3g}" for k in rates)
              + ". Per round: pool2/pool1 " + ", ".join(f"{x:.2f}" for x in r["steady_rounds_pool2_over_pool1"])
              + ("; dask2/pool2 " + ", ".join(f"{x:.2f}" for x in r["steady_rounds_dask2_over_pool2"])
                 if "dask2" in rates else "") + ".", "",
              f"From an empty cache with 2 workers {r['cold_campaign_2_workers_s']:.2f} s: the parent built "
              f"{r['cold_builds'].get('built')} of {r['cold_builds'].get('structures')} structures in "
              f"{r['cold_builds'].get('build_s')} s and computed {r['cold_builds'].get('bound_computed')} bound "
              f"structure(s) in {r['cold_builds'].get('bound_s')} s; the workers built "
              f"{r['cold_builds'].get('worker_built')} and computed {r['cold_builds'].get('worker_bound_computed')}.", "",
              f"Load average (1, 5, 15 min) at the start {', '.join(f'{v:.1f}' for v in r['load_average_start'])}, "
              f"at the end {', '.join(f'{v:.1f}' for v in r['load_average_end'])}, 1-min during the steady-state "
              f"rounds {', '.join(f'{v:.1f}' for v in r['steady_load_average_1min'])} on {os.cpu_count()} cores"
              + (" (the bench's own processes count in it)" if max(r["load_average_start"][0], r["load_average_end"][0],
                                                                 *r["steady_load_average_1min"]) <= os.cpu_count()
                 else ": above the core count, other processes took part of the cores") + "."]
    write_text(Path(args.md), "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(json.dumps({k: r[k] for k in r if k != "targets"}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
