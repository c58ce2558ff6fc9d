"""fxtsym._io report sets and locks, in this process: staging, commit, roll-forward after a crash, stale locks."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from fxtsym import _io
from fxtsym._io import LockError, check_manifest, dir_lock, report_set, write_json, write_text


def _snapshot(d):
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in d.rglob("*") if p.is_file()
            and p.name != _io.LOCK_NAME}


def test_a_set_is_staged_then_committed_with_its_manifest_last(tmp_path):
    d = tmp_path / "out"
    with report_set(d, "demo") as rs:
        write_text(d / "a.md", "first")
        write_json(d / "sub" / "b.json", {"x": float("nan"), "y": [1.0, float("inf")]})
        rs.path("c.bin").write_bytes(b"\0\1")
        assert not (d / "a.md").exists() and not (d / "demo.manifest.json").exists()  # nothing in place yet
        assert _io.current_path(d / "a.md").read_text() == "first"
    assert check_manifest(d, "demo") == []
    m = json.loads((d / "demo.manifest.json").read_text())
    assert [f["name"] for f in m["files"]] == ["a.md", "sub/b.json", "c.bin"]
    assert json.loads((d / "sub" / "b.json").read_text()) == {"x": None, "y": [1.0, None]}
    assert _io.schema_problems("manifest", m) == []
    assert not list(d.glob(".staging-*"))


def test_an_exception_inside_the_set_leaves_the_previous_set_byte_identical(tmp_path):
    d = tmp_path / "out"
    with report_set(d, "demo"):
        write_text(d / "a.md", "old")
        write_text(d / "b.md", "old b")
    before = _snapshot(d)
    for exc in (KeyboardInterrupt, RuntimeError, OSError):
        with pytest.raises(exc):
            with report_set(d, "demo"):
                write_text(d / "a.md", "new")
                raise exc("planted")
        assert _snapshot(d) == before and check_manifest(d, "demo") == []
        assert not list(d.glob(".staging-*"))


def test_files_the_new_set_no_longer_has_are_removed_others_kinds_untouched(tmp_path):
    d = tmp_path / "out"
    with report_set(d, "demo"):
        write_text(d / "a.md", "1")
        write_text(d / "plot.png", "1")
    write_text(d / "unrelated.txt", "keep")
    with report_set(d, "other"):
        write_text(d / "o.md", "other kind")
    with report_set(d, "demo"):
        write_text(d / "a.md", "2")
    assert not (d / "plot.png").exists() and (d / "unrelated.txt").read_text() == "keep"
    assert check_manifest(d, "demo") == [] and check_manifest(d, "other") == []


def test_a_writer_killed_mid_commit_is_rolled_forward_by_the_next_writer(tmp_path, monkeypatch):
    d = tmp_path / "out"
    with report_set(d, "demo"):
        for k in "abc":
            write_text(d / f"{k}.md", f"old {k}")
    real, calls = os.replace, []

    def dying_replace(src, dst):  # the second rename of the commit is where the process "dies"
        calls.append(dst)
        if len(calls) == 6:  # 3 staged writes + COMMIT.json + first rename, then death
            raise SystemExit("killed")
        return real(src, dst)

    monkeypatch.setattr(_io.os, "replace", dying_replace)
    with pytest.raises(SystemExit):
        with report_set(d, "demo"):
            for k in "abc":
                write_text(d / f"{k}.md", f"new {k}")
    monkeypatch.setattr(_io.os, "replace", real)
    # a reader that checks the manifest sees no complete set, never a mix
    assert check_manifest(d, "demo") and "missing" in check_manifest(d, "demo")[0]
    assert list(d.glob(".staging-*"))
    with dir_lock(d):  # the next writer (or anyone holding the lock) finishes the commit
        pass
    assert check_manifest(d, "demo") == []
    assert [(d / f"{k}.md").read_text() for k in "abc"] == ["new a", "new b", "new c"]
    assert not list(d.glob(".staging-*"))


def test_an_uncommitted_staging_dir_of_a_dead_writer_is_discarded(tmp_path):
    d = tmp_path / "out"
    with report_set(d, "demo"):
        write_text(d / "a.md", "old")
    (d / ".staging-demo.dead").mkdir()
    (d / ".staging-demo.dead" / "a.md").write_text("half")
    with dir_lock(d):
        pass
    assert (d / "a.md").read_text() == "old" and not list(d.glob(".staging-*"))


def test_a_second_process_gets_a_lock_error_naming_the_holder(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom fxtsym._io import dir_lock\n"
                               f"with dir_lock({str(d)!r}, 'fxtsym holder --planted'):\n"
                               "    print('held', flush=True); time.sleep(30)"], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LockError) as ei:
            with report_set(d, "demo"):
                pytest.fail("entered a locked directory")
        msg = str(ei.value)
        assert f"pid {holder.pid}" in msg and "fxtsym holder --planted" in msg and str(d) in msg
        assert isinstance(ei.value, ValueError)  # the CLI maps it to exit 2
    finally:
        holder.kill()
        holder.wait()
    # the holder died without releasing anything: the kernel dropped its flock, the lock is taken over
    with report_set(d, "demo"):
        write_text(d / "a.md", "after")
    assert check_manifest(d, "demo") == []


def test_a_stale_lock_file_of_a_dead_process_is_taken_over(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    (d / _io.LOCK_NAME).write_text(json.dumps({"pid": 2 ** 22 + 12345, "command": "fxtsym dead", "started": "x"}))
    with report_set(d, "demo"):
        info = json.loads((d / _io.LOCK_NAME).read_text())
        assert info["pid"] == os.getpid()
        write_text(d / "a.md", "x")
    assert check_manifest(d, "demo") == []


def test_the_lock_is_reentrant_in_one_process_and_nested_sets_commit_separately(tmp_path):
    d = tmp_path / "out"
    with report_set(d, "outer"):
        write_text(d / "o.md", "o")
        with report_set(d, "inner"):
            write_text(d / "i.md", "i")
        assert check_manifest(d, "inner") == [] and not (d / "o.md").exists()
    assert check_manifest(d, "outer") == []
    assert [f["name"] for f in json.loads((d / "outer.manifest.json").read_text())["files"]] == ["o.md"]


def test_a_detected_modification_or_missing_file_is_reported(tmp_path):
    d = tmp_path / "out"
    with report_set(d, "demo"):
        write_text(d / "a.md", "aaaa")
        write_text(d / "b.md", "bbbb")
    (d / "a.md").write_text("aaab")  # same size, other bytes
    (d / "b.md").unlink()
    probs = check_manifest(d, "demo")
    assert len(probs) == 2 and "differs" in probs[0] and "missing" in probs[1]


def test_sigint_during_the_renames_is_delivered_after_the_commit(tmp_path, monkeypatch):
    import signal

    d = tmp_path / "out"
    real = _io._roll_forward

    def roll(out, stage):
        os.kill(os.getpid(), signal.SIGINT)  # arrives in the middle of the commit
        time.sleep(0.05)
        real(out, stage)

    monkeypatch.setattr(_io, "_roll_forward", roll)
    with pytest.raises(KeyboardInterrupt):
        with report_set(d, "demo"):
            write_text(d / "a.md", "complete")
    assert check_manifest(d, "demo") == [] and (d / "a.md").read_text() == "complete"
