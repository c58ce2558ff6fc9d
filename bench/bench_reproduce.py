"""Benchmark of ``fxtsym reproduce`` on the paper: wall time, peak memory of the process tree, stderr lines.

Run from the repository root: ``python -m bench.bench_reproduce [--json PATH] [--md PATH]`` (default
``reports/bench_reproduce.json`` and ``.md``). Runs ``fxtsym reproduce --out <tmp>`` (every variant, the 60-s
horizon) as a subprocess, measured side by side in one run, in this order:

* cold, default ``--workers`` (all cores): an empty ``FXTSYM_CACHE_DIR`` (every loop compiled, every symbolic
  memo computed);
* warm, default ``--workers``: the same cache again (what a second ``reproduce`` costs);
* warm, ``--workers 1``;
* cold, ``--workers 1`` (another empty cache).

For each: the wall time; the peak of the summed ``VmRSS`` of the process and all its descendants (the pool's
workers; sampled from ``/proc`` every 20 ms: shared pages are counted in each process, so this is an upper
bound of the memory used); the lines on stderr that are not the progress bar (the warnings, and the one line
naming ``reproduce.log`` when the solvers printed); whether the six Table II runs equal the committed
``reports/reproduce.json`` to the bit (RMSE per axis and max abs u as floats).

Targets (issue 20): <= 60 s wall on 2 cores, cold and warm, default workers; peak memory <= 1 GB; stderr
without the solvers' dumps: no line besides the bar but the warnings (``fxtsym: warning: ...``) and the one
line naming ``reproduce.log``.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

TARGETS = {"wall_cold_s": ("<=", 60.0), "wall_warm_s": ("<=", 60.0), "peak_rss_gb": ("<=", 1.0),
           "stderr_unexpected_lines": ("<=", 0), "table2_bit_identical": ("==", True)}
#: what stderr may hold besides the progress bar: warnings, and the one line naming reproduce.log
EXPECTED = ("fxtsym: warning: ", "fxtsym: CasADi/SUNDIALS printed ")
GB = 1024 ** 3


def _children() -> dict:
    """``{pid: parent pid}`` of every process (``/proc/<pid>/stat``)."""
    out = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = Path(f"/proc/{d}/stat").read_text()
            except OSError:
                continue
            out[int(d)] = int(stat.rsplit(")", 1)[1].split()[1])
    return out


def _rss(pid: int) -> int:
    try:
        for ln in Path(f"/proc/{pid}/status").read_text().splitlines():
            if ln.startswith("VmRSS:"):
                return int(ln.split()[1]) * 1024
    except OSError:
        pass
    return 0


def tree_rss(root: int) -> tuple:
    """Summed ``VmRSS`` [bytes] of ``root`` and its descendants, and how many processes that is."""
    parent = _children()
    tree, todo = {root}, [root]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parent.items() if pp == p and c not in tree]
        tree.update(kids)
        todo += kids
    return sum(_rss(p) for p in tree), len(tree)


def run(out: Path, cache: Path, workers: int | None) -> dict:
    """One ``fxtsym reproduce`` subprocess: wall, peak tree memory, stderr."""
    env = dict(os.environ, FXTSYM_CACHE_DIR=str(cache))
    cmd = [sys.executable, "-m", "fxtsym.cli", "reproduce", "--out", str(out)]
    if workers is not None:
        cmd += ["--workers", str(workers)]
    t0, ru0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    peak = [0, 0]

    def sample():
        while p.poll() is None:
            r, n = tree_rss(p.pid)
            if r > peak[0]:
                peak[:] = [r, n]
            time.sleep(0.02)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    stdout, stderr = p.communicate()
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)  # the process tree: each process reaped by its parent
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    th.join()
    err = stderr.decode(errors="replace")
    frames = [s for s in re.split(r"[\r\n]", err) if s.strip()]
    other = [s for s in frames if not s.startswith("reproduce:")]
    unexpected = [s for s in other if not s.startswith(EXPECTED)]
    return {"workers": workers, "rc": p.returncode, "wall_s": wall, "cpu_s": cpu, "peak_rss_bytes": peak[0],
            "peak_processes": peak[1], "stderr_lines": err.count("\n"), "stderr_other_lines": len(other),
            "stderr_unexpected_lines": len(unexpected),
            "stderr_other": other, "stdout": stdout.decode(errors="replace").strip()}


def table2_identical(out: Path, committed: Path) -> tuple:
    """Whether the six default runs' RMSE and max abs u equal the committed ones as floats, and the differences."""
    a = json.loads((out / "reproduce.json").read_text())["runs"]
    b = json.loads(committed.read_text())["runs"]
    diff = [f"{n}: {k} {a[n][k]!r} vs {b[n][k]!r}" for n in b for k in ("rmse", "max_abs_u") if a[n][k] != b[n][k]]
    return not diff and set(a) == set(b), diff


def source_hash() -> str:
    """The hash of the sources the simulator cache is keyed by, read now: an edit of them during the bench
    turns a warm cache cold (the case is flagged)."""
    from fxtsym.sim import _cache

    _cache._SOURCE_HASH.clear()
    return _cache._source_hash()


def _met(v, op, target) -> bool:
    return {"<=": v <= target, ">=": v >= target, "==": v == target}[op]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default="reports/bench_reproduce.json", help="output JSON")
    ap.add_argument("--md", default="reports/bench_reproduce.md", help="output Markdown")
    ap.add_argument("--committed", default="reports/reproduce.json", help="the Table II runs to compare with")
    ap.add_argument("--skip-serial-cold", action="store_true", help="leave out the cold --workers 1 run")
    args = ap.parse_args(argv)
    committed = Path(args.committed)
    load0 = os.getloadavg()
    cases, filled = {}, {}
    with tempfile.TemporaryDirectory(prefix="bench_reproduce.") as tmp:
        tmp = Path(tmp)
        plan = [("cold", None, tmp / "cache"), ("warm", None, tmp / "cache"), ("warm", 1, tmp / "cache")]
        if not args.skip_serial_cold:
            plan.append(("cold", 1, tmp / "cache1"))
        for k, (cache, workers, cdir) in enumerate(plan):
            out = tmp / f"out{k}"
            h0 = source_hash()
            r = run(out, cdir, workers)
            h1 = source_hash()
            r["cache"] = cache
            # a warm case whose sources differ from those the cache was filled with ran on a cold cache
            r["sources_edited_during_the_run"] = h1 != h0 or (cache == "warm" and h0 != filled.get(cdir))
            filled[cdir] = h1
            if r["rc"] == 0:
                r["table2_bit_identical"], r["table2_differences"] = table2_identical(out, committed)
                text = (out / "reproduction.md").read_text()
                m = re.search(r"all runs took ([0-9.]+) s wall \(([^)]*)\)", text)
                r["runs_wall_s"], r["processes"] = (float(m.group(1)), m.group(2)) if m else (None, None)
            key = f"{cache}_{'default' if workers is None else f'workers{workers}'}"
            cases[key] = r
            print(f"{key}: {r['wall_s']:.1f} s (CPU {r['cpu_s']:.1f} s), peak {r['peak_rss_bytes'] / GB:.2f} GB over {r['peak_processes']} "
                  f"processes, stderr {r['stderr_other_lines']} lines besides the bar, rc {r['rc']}", flush=True)
    load1 = os.getloadavg()
    d, w = cases["cold_default"], cases["warm_default"]
    figures = {"wall_cold_s": d["wall_s"], "wall_warm_s": w["wall_s"],
               "peak_rss_gb": max(c["peak_rss_bytes"] for c in cases.values()) / GB,
               "stderr_unexpected_lines": max(c["stderr_unexpected_lines"] for c in cases.values()),
               "table2_bit_identical": all(c.get("table2_bit_identical") for c in cases.values())}
    goals = {k: {"value": figures[k], "op": op, "target": t, "met": _met(figures[k], op, t)}
             for k, (op, t) in TARGETS.items()}
    cores = len(os.sched_getaffinity(0))
    r = {"command": "python -m bench.bench_reproduce" + "".join(f" {a}" for a in (argv or sys.argv[1:])),
         "cores": cores, "load_average_start": load0, "load_average_end": load1, "goals": goals, "cases": cases}
    from fxtsym._io import write_json, write_text

    write_json(Path(args.json), r)
    lines = ["# Benchmark: `fxtsym reproduce` on the paper", "",
             f"`{r['command']}` ({cores} cores): each case one `fxtsym reproduce --out <tmp>` subprocess (every "
             "variant, 60 s), measured side by side in one run; cold = an empty `FXTSYM_CACHE_DIR`, warm = the cache "
             "the cold run left. Peak memory: the summed VmRSS of the process and its descendants (sampled every "
             "20 ms; shared pages counted in each process). CPU: user + system time of the process tree; with other "
             "processes on the machine, wall time exceeds CPU time / cores.", "",
             "| goal | value | target | met |", "|---|---:|---:|---|"]
    for k, g in goals.items():
        v = g["value"]
        lines.append(f"| {k} | {v:.3g} | {g['op']} {g['target']} | {g['met']} |" if isinstance(v, float) else
                     f"| {k} | {v} | {g['op']} {g['target']} | {g['met']} |")
    lines += ["", "| case | wall [s] | CPU [s] (the tree) | runs [s] (reproduction.md) | processes | peak memory [GB] | "
              "processes at the peak | stderr lines besides the bar | Table II bit-identical | sources edited "
              "(cache not warm) |", "|---|---:|---:|---:|---|---:|---:|---:|---|---|"]
    for k, c in cases.items():
        lines.append(f"| {k} | {c['wall_s']:.1f} | {c['cpu_s']:.1f} | {c.get('runs_wall_s')} | {c.get('processes')} | "
                     f"{c['peak_rss_bytes'] / GB:.2f} | {c['peak_processes']} | {c['stderr_other_lines']} | "
                     f"{c.get('table2_bit_identical')} | {c['sources_edited_during_the_run']} |")
    lines += ["", "stderr besides the progress bar (default workers, cold):", ""]
    lines += [f"    {s}" for s in d["stderr_other"]] or ["    (nothing)"]
    lines += ["", f"Load average (1, 5, 15 min) at the start {', '.join(f'{x:.1f}' for x in load0)}, at the end "
              f"{', '.join(f'{x:.1f}' for x in load1)} on {cores} cores"
              + (": above the core count, other processes took part of the cores." if max(load0[0], load1[0]) > cores
                 else ".")]
    write_text(Path(args.md), "\n".join(lines) + "\n")
    print(f"wrote {args.json} and {args.md}")
    return 0 if all(g["met"] for g in goals.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
