"""Benchmark of `fxtsym verify --certify` on one core: certificate counts and wall time.

Targets (issue 11): >= 80 % of the inequality/identity claims that pass sampling certified over their
whole stated domain (Lemmas 2-5 at the paper's exponents and rho, omega, V of the core among them),
every other one partial with >= 99 % of its volume proven, the whole run <= 10 min on one core.

Run from the repository root: ``python -m bench.bench_certify [--budget SECONDS] [--samples N]``;
writes ``reports/bench_certify.md`` and ``reports/bench_certify.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fxtsym._io import write_json, write_text

#: the claims the issue names as certification targets
TARGETS = ("Lemma2", "Lemma3", "Lemma4.p", "Lemma4.q", "Lemma5", "s3_2.posdef", "s3_2.closed_form", "s3_5", "s3_7",
           "s3_111.rho", "s3_111.omega")


def summarise(doc: dict) -> dict:
    """Counts by certificate status, and the share of sampled-pass claims with a domain that are certified.

    Parameters
    ----------
    doc : dict
        The JSON of ``fxtsym verify --certify``.

    Returns
    -------
    dict
    """
    rows = doc["claims"]
    certs = {r["id"]: r["certificate"] for r in rows}
    counts = {}
    for c in certs.values():
        counts[c["status"]] = counts.get(c["status"], 0) + 1
    # inequality/identity claims: those with a branch-and-bound spec (a domain), excluding symbolic checks
    bnb = [r for r in rows if r["certificate"]["domain"] not in (None, "symbolic identity (all values)")]
    passing = [r for r in bnb if r["status"] in ("pass", "unchecked") and r["certificate"]["status"] != "refuted"]
    cert = [r for r in passing if r["certificate"]["status"] == "certified"]
    partial = [r for r in passing if r["certificate"]["status"] == "partial"]
    return {"counts": counts, "with_domain_not_refuted": len(passing), "certified": len(cert),
            "certified_share": len(cert) / len(passing) if passing else None,
            "partial_min_fraction": min((r["certificate"]["proven_fraction"] for r in partial), default=None),
            "targets": {t: certs.get(t, {}).get("status") for t in TARGETS},
            "no_domain": [i for i, c in certs.items() if c["status"] == "no-domain"]}


def main(argv=None) -> int:
    """Run the benchmark.

    Parameters
    ----------
    argv : list of str, optional
        Command line (``--budget``, ``--samples``, ``--out``).

    Returns
    -------
    int
        Exit code of the verifier run.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=480.0)
    ap.add_argument("--samples", type=int, default=0)
    ap.add_argument("--out", default="reports/bench_certify")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp())
    cmd = [sys.executable, "-m", "fxtsym.cli", "verify", "--certify", "--budget", str(args.budget),
           "--samples", str(args.samples), "--quiet", "--json", str(tmp / "c.json"), "--report", str(tmp / "c.md")]
    pin = ["taskset", "-c", "0"] if shutil.which("taskset") else []
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run(pin + cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        print(proc.stderr, file=sys.stderr)
        return proc.returncode
    doc = json.loads((tmp / "c.json").read_text())
    s = summarise(doc)
    s.update({"wall_s": round(wall, 1), "budget_s": args.budget, "samples": args.samples,
              "python": platform.python_version(), "machine": platform.machine()})
    rows = [f"| `{r['id']}` | {r['status']} | {r['certificate']['status']} | {r['certificate']['method']} | "
            f"{'' if r['certificate']['proven_fraction'] is None else format(r['certificate']['proven_fraction'], '.6g')} | "
            f"{r['certificate']['boxes']} | {r['certificate']['seconds']} |" for r in doc["claims"]]
    md = ["# `fxtsym verify --certify` benchmark", "",
          f"One core, budget {args.budget:.0f} s, samples {args.samples}: wall {wall:.1f} s.", "",
          "Counts: " + ", ".join(f"{n} {k}" for k, n in sorted(s["counts"].items())) + ".",
          f"Claims with a domain not refuted: {s['with_domain_not_refuted']}, certified {s['certified']} "
          f"({100 * (s['certified_share'] or 0):.0f} %); smallest proven fraction of a partial one: "
          f"{s['partial_min_fraction']}.", "",
          "Targets: " + ", ".join(f"`{k}` {v}" for k, v in s["targets"].items()) + ".", "",
          "No stated domain: " + (", ".join(f"`{i}`" for i in s["no_domain"]) or "none") + ".", "",
          "| id | sampler | certificate | method | proven fraction | boxes | s |", "|---|---|---|---|---|---|---|",
          *rows]
    write_text(Path(args.out + ".md"), "\n".join(md) + "\n")
    write_json(Path(args.out + ".json"), s)
    print(f"certify: {s['counts']} in {wall:.1f} s -> {args.out}.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
