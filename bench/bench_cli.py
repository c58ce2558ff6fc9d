"""Start-up of the command line: ``import fxtsym``, ``fxtsym --version``, ``--help`` and a warm-cache simulate.

Run from the repository root: ``python -m bench.bench_cli [--rounds N] [--json PATH] [--md PATH]`` (default
``reports/bench_cli.json`` and ``.md``). Every figure is the wall time of a fresh process, measured side by
side in one run: the commands are interleaved over ``--rounds`` rounds (the order rotated each round, so
that a change of the machine's load hits all alike), each figure the median over the rounds, with its min
and max, its CPU time (user + sys of the child) and its ratio to ``python -c pass`` of the same rounds:

* ``python -c pass``: the interpreter alone, the floor every other figure stands on;
* ``python -c "import fxtsym"``;
* ``fxtsym --version`` and ``fxtsym --help`` (the console script);
* ``fxtsym simulate --controller fxt-nn --out DIR`` on a warm cache: the run's loop compiled and on disk
  (one cold run into a private ``FXTSYM_CACHE_DIR`` first, its time reported beside).

Goals (issue 20): import <= 0.15 s; ``--version`` and ``--help`` <= 0.3 s; the warm simulate <= 0.6 s.

The children run with their bytecode cached in a private ``PYTHONPYCACHEPREFIX`` (what an installed wheel
has: pip compiles at install; the warm-up run writes it). The same figures without any bytecode cache
(``PYTHONDONTWRITEBYTECODE=1``, every module compiled from source at each start, as in a checkout whose
environment sets it) are measured in the same rounds and reported beside, not against the goals.
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench._machine import cpu_model

#: goal of each figure [s wall] (issue 20); ``python -c pass`` has none
GOALS = {"import": 0.15, "version": 0.3, "help": 0.3, "simulate_warm": 0.6}
#: what each figure runs (``{python}``, ``{fxtsym}``, ``{out}`` filled in)
COMMANDS = {
    "pass": ["{python}", "-c", "pass"],
    "import": ["{python}", "-c", "import fxtsym"],
    "version": ["{fxtsym}", "--version"],
    "help": ["{fxtsym}", "--help"],
    "simulate_warm": ["{fxtsym}", "simulate", "--controller", "fxt-nn", "--out", "{out}"],
}
LABELS = {"pass": "`python -c pass`", "import": "`python -c \"import fxtsym\"`", "version": "`fxtsym --version`",
          "help": "`fxtsym --help`", "simulate_warm": "`fxtsym simulate --controller fxt-nn` (warm cache)"}


def _console() -> str:
    """The ``fxtsym`` console script of this interpreter's environment."""
    here = Path(sys.executable).parent / "fxtsym"
    found = str(here) if here.is_file() else shutil.which("fxtsym")
    if not found:
        raise SystemExit("bench_cli: the fxtsym console script is not installed (pip install -e .)")
    return found


def _timed(cmd: list, env: dict) -> tuple:
    """``(wall s, cpu s)`` of one child process (CPU: its user + sys from ``wait4``); a failure stops the bench."""
    with tempfile.TemporaryFile() as err:  # a file, not a pipe: a chatty child cannot block on it
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            err.seek(0)
            raise SystemExit(f"bench_cli: {' '.join(cmd)} exited with {p.returncode}:\n"
                             f"{err.read().decode(errors='replace')}")
    return wall, usage.ru_utime + usage.ru_stime


def _stats(v: list) -> dict:
    return {"median": statistics.median(v), "min": min(v), "max": max(v)}


def _machine() -> str:
    cpu = cpu_model()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu}, {os.cpu_count()} CPUs, load avg {load:.2f} at start; Python {platform.python_version()}")


def measure(rounds: int, tmp: Path) -> dict:
    """Every figure of the module docstring, interleaved over ``rounds`` rounds.

    Parameters
    ----------
    rounds : int
        Rounds (each runs every command once per bytecode mode).
    tmp : pathlib.Path
        A private directory: the cache, the bytecode and the simulate output go there.

    Returns
    -------
    dict
        ``figures`` (bytecode cached) and ``no_bytecode`` by figure name: ``wall``, ``cpu`` (median, min,
        max [s]) and ``ratio_to_pass`` (of the medians); ``cold_simulate_s``, the first run's wall time.
    """
    fill = {"python": sys.executable, "fxtsym": _console(), "out": str(tmp / "simulate")}
    cmds = {k: [a.format(**fill) for a in c] for k, c in COMMANDS.items()}
    base = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "PYTHONPYCACHEPREFIX")}
    base["FXTSYM_CACHE_DIR"] = str(tmp / "cache")
    modes = {"figures": {**base, "PYTHONPYCACHEPREFIX": str(tmp / "pycache")},
             "no_bytecode": {**base, "PYTHONDONTWRITEBYTECODE": "1"}}
    cold, _ = _timed(cmds["simulate_warm"], modes["figures"])  # builds the loop into the private cache
    for k in cmds:  # and writes the bytecode of everything each command imports
        _timed(cmds[k], modes["figures"])
    wall = {m: {k: [] for k in cmds} for m in modes}
    cpu = {m: {k: [] for k in cmds} for m in modes}
    names = list(cmds)
    for r in range(rounds):
        order = names[r % len(names):] + names[:r % len(names)]
        for k in order:
            for m, env in modes.items():
                w, c = _timed(cmds[k], env)
                wall[m][k].append(w)
                cpu[m][k].append(c)
    out = {"cold_simulate_s": cold}
    for m in modes:
        floor = statistics.median(wall[m]["pass"])
        out[m] = {k: {"wall": _stats(wall[m][k]), "cpu": _stats(cpu[m][k]),
                      "ratio_to_pass": statistics.median(wall[m][k]) / floor} for k in cmds}
    return out


def write_reports(doc: dict, json_path: Path, md_path: Path) -> None:
    """``reports/bench_cli.json`` and ``.md`` from :func:`measure`'s figures and the goals.

    Parameters
    ----------
    doc : dict
        With ``figures``, ``no_bytecode``, ``cold_simulate_s``, ``rounds``, ``machine``.
    json_path, md_path : pathlib.Path
    """
    from fxtsym._io import write_json, write_text

    for k, f in doc["figures"].items():
        goal = GOALS.get(k)
        f["goal_s"] = goal
        f["met"] = None if goal is None else f["wall"]["median"] <= goal
    write_json(json_path, doc)

    def row(k, f, goal=True):
        w, c = f["wall"], f["cpu"]
        g = "-" if not goal or GOALS.get(k) is None else f"<= {GOALS[k]:g}"
        met = "-" if not goal or f.get("met") is None else ("yes" if f["met"] else "**no**")
        return (f"| {LABELS[k]} | {w['median']:.3f} ({w['min']:.3f}-{w['max']:.3f}) | {c['median']:.3f} | "
                f"{f['ratio_to_pass']:.1f} | {g} | {met} |")

    L = ["# Start-up of the command line (`python -m bench.bench_cli`)", "",
         f"Generated by `python -m bench.bench_cli --rounds {doc['rounds']}`; do not edit by hand.", "",
         f"Machine: {doc['machine']}.", "",
         f"Wall time of a fresh process [s], median (min-max) over {doc['rounds']} interleaved rounds; CPU = user + "
         "sys of the child (median); ratio = median wall / that of `python -c pass` in the same rounds. Goals "
         "of issue 20. Bytecode cached (a private `PYTHONPYCACHEPREFIX`, as an installed wheel has it).", "",
         "| command | wall [s] | CPU [s] | ratio to `python -c pass` | goal [s] | met |",
         "|---|---:|---:|---:|---:|---|"]
    L += [row(k, f) for k, f in doc["figures"].items()]
    L += ["", f"The warm simulate's cache was filled by one cold run first: {doc['cold_simulate_s']:.2f} s wall "
          "(it builds and compiles the loop).", "",
          "Without a bytecode cache (`PYTHONDONTWRITEBYTECODE=1`: every imported module compiled from source at "
          "each start), same rounds, not held to the goals:", "",
          "| command | wall [s] | CPU [s] | ratio to `python -c pass` | goal [s] | met |",
          "|---|---:|---:|---:|---:|---|"]
    L += [row(k, f, goal=False) for k, f in doc["no_bytecode"].items()]
    write_text(md_path, "\n".join(L) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=9, help="interleaved rounds (medians over them)")
    ap.add_argument("--json", default="reports/bench_cli.json", help="output JSON")
    ap.add_argument("--md", default="reports/bench_cli.md", help="output Markdown")
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds must be >= 1, got {args.rounds}")
    machine = _machine()
    with tempfile.TemporaryDirectory(prefix="fxtsym-bench-cli-") as tmp:
        doc = {"machine": machine, "rounds": args.rounds, "goals_s": GOALS,
               "commands": {k: " ".join(c) for k, c in COMMANDS.items()}, **measure(args.rounds, Path(tmp))}
    write_reports(doc, Path(args.json), Path(args.md))
    for k, f in doc["figures"].items():
        goal = "" if f["goal_s"] is None else f" (goal {f['goal_s']:g} s: {'met' if f['met'] else 'NOT met'})"
        print(f"{k:>14}: {f['wall']['median']:.3f} s wall, {f['ratio_to_pass']:.1f} x python -c pass{goal}")
    print(f"-> {args.json}, {args.md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
