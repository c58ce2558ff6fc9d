"""Interrupted and concurrent runs: SIGINT/SIGKILL ``fxtsym simulate --out`` at 20 random moments,
``fxtsym tmax`` at 10 and ``fxtsym reproduce --t-final 0.3 --no-variants`` at 4 (slow); two writers into one
directory.

After every kill the directory holds the previous report set byte for byte, or the new complete set
(after the next writer rolls a commit that a SIGKILL cut short forward), never a mix and never a
truncated file; a reader that checks the manifest never sees a mix, even before that.
"""
from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from fxtsym._io import LOCK_NAME, check_manifest, dir_lock

#: kills per subject (SIGINT and SIGKILL alternate); tmax's work is the longer one
TRIALS = {"simulate": 20, "tmax": 10, "reproduce": 4}
PARALLEL = 2

# A trial forks a process that has imported fxtsym already (the child runs fxtsym.cli.main like the console
# script), so that the 20 kills cost the commands' work, not 20 interpreter start-ups.
_FORKER = r"""
import json, os, sys
from fxtsym import cli
for line in sys.stdin:
    job = json.loads(line)
    pid = os.fork()
    if pid == 0:
        fd = os.open(job["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        os.dup2(fd, 2)
        os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
        code = 1
        try:
            code = cli.main(job["argv"])
        finally:
            sys.stderr.flush()
            os._exit(code)
    print(json.dumps({"pid": pid}), flush=True)
    _, status = os.waitpid(pid, 0)
    print(json.dumps({"rc": os.waitstatus_to_exitcode(status)}), flush=True)
"""


class Forker:
    """A Python process with fxtsym imported that runs ``fxtsym.cli.main(argv)`` in a forked child per job."""

    def __init__(self):
        self.p = subprocess.Popen([sys.executable, "-c", _FORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  text=True)

    def start(self, argv: list, err: Path) -> int:
        self.p.stdin.write(json.dumps({"argv": argv, "err": str(err)}) + "\n")
        self.p.stdin.flush()
        return json.loads(self.p.stdout.readline())["pid"]

    def wait(self) -> int:
        return json.loads(self.p.stdout.readline())["rc"]

    def close(self):
        self.p.stdin.close()
        self.p.wait(timeout=60)


@pytest.fixture(scope="module")
def forkers():
    fs = [Forker() for _ in range(PARALLEL)]
    yield fs
    for f in fs:
        f.close()


def _simulate(d: Path, t_final: str) -> list:
    return ["simulate", "--controller", "fxt", "--t-final", t_final,
            "--no-compile", "--csv", "--out", str(d)]


def _tmax(d: Path, v: str) -> list:
    return ["tmax", "--no-sim", "--v", v, "--report", str(d / "tmax.md"),
            "--json", str(d / "tmax.json")]


def _reproduce(d: Path, t_final: str) -> list:
    return ["reproduce", "--t-final", t_final, "--no-variants", "--quiet", "--out", str(d)]


# name: (argv builder, old value, new value, report kind, files of the set: None = those of the first run)
SUBJECTS = {
    "simulate": (_simulate, "0.2", "0.3", "simulate-fxt", {"fxt.npz", "fxt.csv", "fxt.json"}),
    "tmax": (_tmax, "0.5", "0.6", "tmax", {"tmax.md", "tmax.json", "tmax_sensitivity.png"}),
    "reproduce": (_reproduce, "0.2", "0.3", "reproduce", None),
}


def _files(d: Path) -> dict:
    return {p.name: p.read_bytes() for p in d.iterdir() if p.is_file() and p.name != LOCK_NAME}


def _cli(argv: list) -> list:
    return [sys.executable, "-m", "fxtsym.cli", *argv]


@pytest.fixture(scope="module", params=["simulate", "tmax",
                                        pytest.param("reproduce", marks=pytest.mark.slow)])
def baseline(request, tmp_path_factory, forkers):
    """A complete previous set of the subject and the wall time of one run (after its report set opened)."""
    name = request.param
    argv, old, new, kind, names = SUBJECTS[name]
    d = tmp_path_factory.mktemp(f"{name}-old")
    pid = forkers[0].start(argv(d, old), d.parent / f"{name}-old.err")
    started = _wait_for_staging(d, pid)
    assert forkers[0].wait() == 0
    return name, d, time.monotonic() - started


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # the forker reaps its child at once: a finished one is gone
    except ProcessLookupError:
        return False
    return True


def _wait_for_staging(d: Path, pid: int, timeout: float = 300) -> float:
    """When the command entered its report set (or finished, or the timeout passed)."""
    t0 = time.monotonic()
    while not list(d.glob(".staging-*")) and _alive(pid) and time.monotonic() - t0 < timeout:
        time.sleep(0.005)
    return time.monotonic()


def _trial(forker: Forker, name: str, old_dir: Path, wall: float, d: Path, how: str, rng: random.Random) -> dict:
    argv, old, new, kind, names = SUBJECTS[name]
    shutil.copytree(old_dir, d)
    err = d.parent / f"{d.name}.err"
    pid = forker.start(argv(d, new), err)
    _wait_for_staging(d, pid, timeout=60)  # a moment in the run's work, its commit, or just after it
    time.sleep(rng.uniform(0.0, 1.15) * wall)
    sent = time.monotonic()
    try:
        os.kill(pid, signal.SIGINT if how == "SIGINT" else signal.SIGKILL)
    except ProcessLookupError:  # finished already (the forker reaps it)
        pass
    rc = forker.wait()
    return {"rc": rc, "err": err.read_text(), "latency": time.monotonic() - sent, "dir": d, "how": how}


def _check_dir(name: str, old_dir: Path, d: Path) -> str:
    argv, old, new, kind, names = SUBJECTS[name]
    manifest = d / f"{kind}.manifest.json"
    if names is None:
        names = {f["name"] for f in json.loads((old_dir / manifest.name).read_text())["files"]}
    before = check_manifest(d, kind)
    if manifest.exists():
        assert before == [], before  # a reader trusting the manifest never sees a mix
    with dir_lock(d):  # the next writer: finishes a commit a SIGKILL interrupted, drops dead staging dirs
        pass
    assert check_manifest(d, kind) == [], check_manifest(d, kind)
    assert not list(d.glob(".staging-*"))
    m = json.loads(manifest.read_text())
    assert {f["name"] for f in m["files"]} == names
    assert set(_files(d)) == names | {manifest.name}
    if _files(d) == _files(old_dir):
        return "previous"
    assert f" {new}" in m["command"] and all(_files(d)[n] != _files(old_dir)[n] for n in names if n.endswith(".json"))
    return "new"


def test_killed_at_random_moments_leaves_the_previous_set_or_the_new_complete_set(baseline, forkers, tmp_path):
    name, old_dir, wall = baseline
    rng = random.Random(f"issue13-{name}")
    trials = TRIALS[name]
    hows = ["SIGINT" if k % 2 == 0 else "SIGKILL" for k in range(trials)]
    seeds = [rng.random() for _ in range(trials)]

    def lane(j):  # one forker runs its trials one after the other
        return [_trial(forkers[j], name, old_dir, wall, tmp_path / f"t{k}", hows[k], random.Random(seeds[k]))
                for k in range(j, trials, PARALLEL)]

    with ThreadPoolExecutor(PARALLEL) as ex:
        results = [r for rs in ex.map(lane, range(PARALLEL)) for r in rs]
    outcomes = {"previous": 0, "new": 0}
    for r in results:
        outcomes[_check_dir(name, old_dir, r["dir"])] += 1
        if r["how"] == "SIGINT":
            assert r["rc"] in (0, 130), (r["rc"], r["err"])
            assert "Traceback" not in r["err"]
            if r["rc"] == 130:
                assert r["err"].strip().splitlines()[-1].startswith("fxtsym: interrupted")
        else:
            assert r["rc"] in (0, -signal.SIGKILL)
    print(f"{name}: {outcomes} over {trials} kills; SIGINT exits "
          f"{sorted(r['rc'] for r in results if r['how'] == 'SIGINT')}; SIGINT to exit "
          f"max {max(r['latency'] for r in results if r['how'] == 'SIGINT'):.2f} s")
    assert sum(outcomes.values()) == trials
    assert any(r["rc"] == 130 for r in results)  # the interrupts did land inside runs


def test_two_writers_into_one_directory_one_gets_the_lock_error_the_other_completes(tmp_path, forkers):
    d = tmp_path / "out"
    first = subprocess.Popen(_cli(_simulate(d, "10.0")), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while first.poll() is None and not list(d.glob(".staging-*")) and time.monotonic() - t0 < 300:
        time.sleep(0.01)
    forkers[0].start(_simulate(d, "0.2"), tmp_path / "second.err")  # started while the first one runs
    second_rc, second_err = forkers[0].wait(), (tmp_path / "second.err").read_text()
    out, err = first.communicate(timeout=600)
    assert first.returncode == 0, err
    assert second_rc == 2, second_err
    assert f"is in use by another fxtsym run: pid {first.pid}" in second_err
    assert "fxtsym simulate --controller fxt --t-final 10.0" in second_err and "Traceback" not in second_err
    assert check_manifest(d, "simulate-fxt") == []
    summary = json.loads((d / "fxt.json").read_text())
    assert summary["t_final"] == pytest.approx(10.0)  # the first writer's run, complete
    assert os.path.getsize(d / "fxt.csv") > 0
