"""Atomic file output: a reader never sees a half-written file, an interrupted run leaves none.

A multi-file report is committed as a set (:func:`report_set`): its files are staged in a hidden
directory inside the output directory, renamed into place together, and a manifest
``<kind>.manifest.json`` (files, sizes, sha256, command, time, version) is written last; a lock per
output directory (:func:`dir_lock`) keeps a second writer out while the first one runs.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

__all__ = ["cache_dir", "atomic_path", "write_text", "write_json", "finite_json", "writable_dir", "writable_file",
           "report_set", "ReportSet", "dir_lock", "LockError", "check_manifest", "recover", "current_path",
           "committing", "LOCK_NAME", "SCHEMAS", "schema", "schema_problems", "captured_output", "Captured"]

#: the lock file of an output directory (held with ``fcntl.flock`` while a writer runs)
LOCK_NAME = ".fxtsym.lock"
_STAGE = ".staging-"   # prefix of a report set's staging directory inside the output directory
_COMMIT = "COMMIT.json"  # inside a staging directory: the set is being renamed into place (roll forward)
_ACTIVE: list = []     # report sets open in this process, innermost last
_HELD: dict = {}       # output directory -> [lock file descriptor, depth] held by this process
_COMMITTING = [0]      # commits in progress in this process (a hard exit on Ctrl-C waits for them)


def cache_dir() -> Path:
    """The user cache of fxtsym: compiled libraries (``*.so``, :func:`fxtsym.codegen.jit`), built simulators
    (``sim/``), the C backend's exports, derivations and the entry-point index of the installed plugins.

    Created on demand; removing it (``rm -rf ~/.cache/fxtsym``) is always safe, everything is rebuilt.

    Returns
    -------
    pathlib.Path
        ``$FXTSYM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/fxtsym``, else ``~/.cache/fxtsym`` (per user:
        the libraries are loaded into the process, another user's must not be).
    """
    d = os.environ.get("FXTSYM_CACHE_DIR")
    if d:
        return Path(d)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "fxtsym"


def disk_memo(kind: str, key: str, compute, *, valid=lambda v: True):
    """``compute()`` kept as a pickle in the user cache (``cache_dir()/<kind>/<key>.pickle``): a derivation that
    takes seconds (SymPy's) is done once per machine. A damaged or unreadable copy is computed again; a cache
    that cannot be written is skipped (the value is returned either way). ``key`` must cover everything the
    value depends on (the caller hashes its sources and library versions into it).

    Parameters
    ----------
    kind : str
        Sub-folder of the cache.
    key : str
        File stem.
    compute : callable
        ``() -> value`` (picklable).
    valid : callable
        ``value -> bool``: whether a loaded copy is usable.

    Returns
    -------
    object
    """
    import pickle

    path = cache_dir() / kind / f"{key}.pickle"
    if path.is_file():
        try:
            with open(path, "rb") as f:
                out = pickle.load(f)
            if valid(out):
                return out
        except Exception:  # noqa: BLE001 -- a damaged copy: compute again
            pass
    out = compute()
    part = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(4).hex()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(part, "wb") as f:
            pickle.dump(out, f)
        os.replace(part, path)
    except (OSError, pickle.PicklingError):  # not kept (a full disk, an unusable cache): computed next time
        try:
            part.unlink()
        except OSError:
            pass
    return out


def source_key(*files, extra: str = "") -> str:
    """SHA-256 (24 hex digits) of the files' bytes and ``extra``: the key of a :func:`disk_memo` entry.

    Parameters
    ----------
    *files : path-like
    extra : str
        Versions and arguments the value depends on.

    Returns
    -------
    str
    """
    h = hashlib.sha256(extra.encode())
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()[:24]


class Captured:
    """What :func:`captured_output` caught: :attr:`text` (set when the block ends)."""

    def __init__(self):
        self.text = ""

    @property
    def lines(self) -> list:
        """The caught text's non-empty lines.

        Returns
        -------
        list of str
        """
        return [ln for ln in self.text.splitlines() if ln.strip()]


def _flush_all() -> None:
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except (AttributeError, ValueError, OSError):
            pass
    try:  # C stdio buffers (CasADi's std::cout is synchronised with them), e.g. printf of SUNDIALS
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):
        pass


@contextmanager
def captured_output():
    """Everything written to file descriptors 1 and 2 inside the block, C libraries included.

    CasADi and SUNDIALS print from C (``Function F (0x...)``, ``Input 0 (x0): [...]``, ``mxstep steps taken
    before reaching tout``): a ``sys.stdout`` swap does not catch that, a ``dup2`` of the descriptors does.
    Python's own writes to ``sys.stdout``/``sys.stderr`` inside the block are caught too when those are the
    process's descriptors 1 and 2; Python warnings (:mod:`warnings`) are not: they go to the terminal. When
    the block raises an ``Exception``, what it caught is written to the terminal too (the report that would
    have held it is not written); a ``KeyboardInterrupt`` drops it. Not thread-safe: the descriptors are the
    process's.

    Yields
    ------
    Captured
        ``.text`` holds the caught output once the block has ended (also on an exception).
    """
    import warnings

    box = Captured()
    _flush_all()
    saved = [os.dup(1), os.dup(2)]
    shown = warnings.showwarning
    # a Python warning is for the person at the terminal (it names what to change), not for the solver log
    console = os.fdopen(os.dup(saved[1]), "w", buffering=1, errors="replace")

    def to_console(message, category, filename, lineno, file=None, line=None):
        console.write(warnings.formatwarning(message, category, filename, lineno, line))

    failed = False
    try:
        with tempfile.TemporaryFile() as f:
            os.dup2(f.fileno(), 1)
            os.dup2(f.fileno(), 2)
            warnings.showwarning = to_console
            try:
                yield box
            except Exception:
                failed = True
                raise
            finally:
                warnings.showwarning = shown
                _flush_all()
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
                f.seek(0)
                box.text = f.read().decode("utf-8", errors="replace")
                if failed and box.text:  # the block's own report is lost with it: what was printed is shown
                    console.write(box.text if box.text.endswith("\n") else box.text + "\n")
    finally:
        console.close()
        os.close(saved[0])
        os.close(saved[1])


def committing() -> bool:
    """Whether this process is renaming a report set into place (see :func:`report_set`).

    Returns
    -------
    bool
    """
    return _COMMITTING[0] > 0


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path, suffix: str | None = None):
    """A temporary path beside ``path`` that replaces ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or pathlib.Path
        The final file.
    suffix : str, optional
        Suffix of the temporary file (default: that of ``path``, so that writers that dispatch
        on the extension, e.g. ``savefig``, keep working).

    Yields
    ------
    pathlib.Path
        Write here; on an exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    rs = _owning_set(path)
    if rs is not None:  # inside report_set(): write into its staging directory, renamed into place at commit
        with rs._staged(path, suffix) as tmp:
            yield tmp
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix if suffix is None else suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would hide reports from the user's group
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
    text : str

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def finite_json(x):
    """``x`` with every non-finite float replaced by ``None`` (JSON has no NaN or Infinity).

    Parameters
    ----------
    x : object
        Nested dicts, lists, tuples, numbers, NumPy scalars and arrays.

    Returns
    -------
    object
        The same structure, JSON-serialisable without ``allow_nan``.
    """
    import numpy as np

    if isinstance(x, dict):
        return {str(k): finite_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite_json(v) for v in x]
    if isinstance(x, np.ndarray):
        return finite_json(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def write_json(path, data) -> Path:
    """Write ``data`` as strict JSON (non-finite numbers as ``null``) to ``path`` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
    data : object
        See :func:`finite_json`; other objects are written with ``str``.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_text(path, json.dumps(finite_json(data), indent=2, default=str, allow_nan=False) + "\n")


def writable_dir(path, option: str = "--out") -> Path:
    """``path`` as a directory that exists and is writable, checked before any long work.

    Parameters
    ----------
    path : str or pathlib.Path
    option : str
        The command-line option or setting that named it (for the message).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        Naming ``option`` if ``path`` is a file, cannot be created or is not writable.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{option} {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option} {out} cannot be created: {exc.strerror}") from None
    if not os.access(out, os.W_OK):
        raise ValueError(f"{option} {out} is not writable")
    return out


def writable_file(path, option: str) -> Path:
    """``path`` as a file that can be written (its directory created), checked before any long work.

    Parameters
    ----------
    path : str or pathlib.Path
    option : str
        The command-line option that named it (for the message).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        Naming ``option`` if ``path`` is a directory or its directory cannot be created or written.
    """
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{option} {p} is a directory, not a file")
    writable_dir(p.parent if str(p.parent) else ".", option=f"{option} {p}: directory")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{option} {p} is not writable")
    return p


class LockError(ValueError):
    """The output directory is held by another running writer (exit code 2; names its pid and command)."""


_CMD = [None]  # the command line fxtsym.cli.main runs (recorded in locks and manifests)


def _command() -> str:
    if _CMD[0]:
        return _CMD[0]
    return " ".join([Path(sys.argv[0]).name] + sys.argv[1:]) if sys.argv and sys.argv[0] else "python"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def dir_lock(out_dir, command: str | None = None):
    """Hold the lock of an output directory (``fcntl.flock`` on ``.fxtsym.lock``) for the block.

    The kernel drops a ``flock`` when its process dies, so the lock of a killed writer is taken over
    by the next one; the lock file only records who holds it (pid, command, start time) for the
    message. Re-entrant within a process.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        An existing directory.
    command : str, optional
        What the holder runs (default: this process's command line).

    Yields
    ------
    pathlib.Path
        The lock file.

    Raises
    ------
    LockError
        If another process holds the lock: naming its pid, command and start time.
    """
    import fcntl

    out = Path(out_dir).resolve()
    lock = out / LOCK_NAME
    if out in _HELD:
        _HELD[out][1] += 1
        try:
            yield lock
        finally:
            _HELD[out][1] -= 1
        return
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = json.loads(os.pread(fd, 65536, 0) or b"{}")
            except ValueError:
                holder = {}
            pid = holder.get("pid", "?")
            alive = "" if not isinstance(pid, int) or _pid_alive(pid) else " (not running any more: retry)"
            raise LockError(f"output directory {out} is in use by another fxtsym run: pid {pid}{alive}, "
                            f"command {holder.get('command', '?')!r}, started {holder.get('started', '?')}; "
                            f"wait for it or choose another output directory") from None
        info = json.dumps({"pid": os.getpid(), "command": command or _command(),
                           "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}).encode()
        os.ftruncate(fd, 0)
        os.pwrite(fd, info, 0)
        _HELD[out] = [fd, 1]
        try:
            recover(out)  # a writer killed mid-commit left its set half renamed: finish it
            yield lock
        finally:
            del _HELD[out]
            try:
                os.ftruncate(fd, 0)
            except OSError:
                pass
    finally:
        os.close(fd)  # releases the flock


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _owning_set(path: Path):
    if not _ACTIVE:
        return None
    p = Path(os.path.realpath(path))
    for rs in reversed(_ACTIVE):
        if rs._open and (p == rs.out or rs.out in p.parents) and p.name != f"{rs.kind}.manifest.json":
            return rs
    return None


class ReportSet:
    """The files of one report being written; committed together by :func:`report_set`.

    Parameters
    ----------
    out : pathlib.Path
        The output directory (absolute).
    kind : str
        The report's name (``"tmax"``): the manifest is ``<kind>.manifest.json``.
    stage : pathlib.Path
        The staging directory inside ``out``.
    command : str
        Recorded in the manifest.
    """

    def __init__(self, out: Path, kind: str, stage: Path, command: str):
        self.out, self.kind, self.stage, self.command = out, kind, stage, command
        self.files: list = []  # paths relative to out, in the order written
        self._open = True

    def path(self, name) -> Path:
        """Where to write the report's file ``name`` (relative to the output directory, or absolute inside it).

        For writers that do not go through :func:`atomic_path` (which redirects by itself).

        Parameters
        ----------
        name : str or pathlib.Path

        Returns
        -------
        pathlib.Path
            A path in the staging directory, renamed to ``out/name`` at commit.
        """
        rel = self._rel(Path(name) if Path(name).is_absolute() else self.out / name)
        dest = self.stage / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        if rel not in self.files:
            self.files.append(rel)
        return dest

    def _rel(self, p: Path) -> str:
        p = Path(os.path.realpath(p))
        if not (self.out in p.parents):
            raise ValueError(f"{p} is not inside the report's directory {self.out}")
        rel = p.relative_to(self.out).as_posix()
        if rel.startswith(_STAGE) or rel == LOCK_NAME:
            raise ValueError(f"{p}: reserved name in {self.out}")
        return rel

    @contextmanager
    def _staged(self, path: Path, suffix):
        dest = self.path(Path(os.path.realpath(path)))
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=dest.suffix if suffix is None else suffix,
                                   dir=dest.parent)
        os.close(fd)
        try:
            yield Path(tmp)
            os.replace(tmp, dest)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def _manifest(self) -> dict:
        from fxtsym import __version__

        files = []
        for rel in self.files:
            f = self.stage / rel
            if f.is_file():  # a file registered but never written (the writer failed) is no part of the set
                files.append({"name": rel, "bytes": f.stat().st_size, "sha256": _sha256(f)})
        return {"kind": self.kind, "fxtsym_version": __version__, "command": self.command,
                "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "pid": os.getpid(), "files": files}

    def _commit(self) -> dict:
        manifest = self._manifest()
        mode = 0o666 & ~_umask()
        for f in manifest["files"]:
            os.chmod(self.stage / f["name"], mode)
        # the point of no return: once COMMIT.json exists the set is rolled forward, even after a SIGKILL
        tmp = self.stage / (_COMMIT + ".tmp")
        tmp.write_text(json.dumps(manifest, indent=2) + "\n")
        os.chmod(tmp, mode)
        os.replace(tmp, self.stage / _COMMIT)
        _roll_forward(self.out, self.stage)
        return manifest


def _roll_forward(out: Path, stage: Path) -> None:
    """Rename a committed staging directory's files into place, the manifest last."""
    manifest = json.loads((stage / _COMMIT).read_text())
    final = out / f"{manifest['kind']}.manifest.json"
    old = None
    if final.is_file():
        try:
            old = json.loads(final.read_text())
        except ValueError:
            old = None
        final.unlink()  # from here until the new manifest, a reader that checks it sees "no complete set"
    names = {f["name"] for f in manifest["files"]}
    for f in manifest["files"]:
        src = stage / f["name"]
        if src.exists():  # absent: renamed already by the run that was killed
            (out / f["name"]).parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, out / f["name"])
    for f in (old or {}).get("files", []):  # files of the previous set this one no longer has
        name = f.get("name") if isinstance(f, dict) else None
        if isinstance(name, str) and name not in names and not Path(name).is_absolute() \
                and ".." not in Path(name).parts:
            try:
                (out / name).unlink()
            except OSError:
                pass
    os.replace(stage / _COMMIT, final)
    shutil.rmtree(stage, ignore_errors=True)


def recover(out_dir) -> list:
    """Finish or discard the report sets a killed writer left in ``out_dir`` (call with its lock held).

    A staging directory with a commit record is rolled forward (its remaining files renamed into
    place, then its manifest); one without is an interrupted run's scratch and is removed.

    Parameters
    ----------
    out_dir : str or pathlib.Path

    Returns
    -------
    list of str
        The kinds rolled forward.
    """
    out, done = Path(out_dir).resolve(), []
    for stage in sorted(out.glob(_STAGE + "*")):
        if any(rs.stage == stage for rs in _ACTIVE):
            continue
        if (stage / _COMMIT).is_file():
            try:
                _roll_forward(out, stage)
                done.append(stage.name)
                continue
            except (OSError, ValueError, KeyError):
                pass
        shutil.rmtree(stage, ignore_errors=True)
    return done


@contextmanager
def report_set(out_dir, kind: str, *, command: str | None = None, option: str = "--out"):
    """Write a multi-file report as one set: staged, renamed into place, manifest last, under the directory's lock.

    Inside the block every :func:`atomic_path`/:func:`write_text`/:func:`write_json` (and so
    ``savefig`` through ``fxtsym.reproduction.plots``) to a path inside ``out_dir`` goes to the staging directory;
    on success the files are renamed into place and ``<kind>.manifest.json`` is written last; on an
    exception or Ctrl-C the staging directory is removed and the previous report is untouched.
    Enter it before the long work: it checks the directory (:func:`writable_dir`) and takes the lock.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The output directory (created).
    kind : str
        The report's name (``"tmax"``, ``"design"``, ``"simulate-fxt"``).
    command : str, optional
        Recorded in the lock and the manifest (default: this process's command line).
    option : str
        The option that named ``out_dir`` (for error messages).

    Yields
    ------
    ReportSet
        ``.path(name)`` for writers that do not use :func:`atomic_path`; ``.files`` the names written.

    Raises
    ------
    LockError
        If another process is writing into ``out_dir``.
    ValueError
        If ``out_dir`` cannot be created or written.
    """
    out = writable_dir(out_dir, option).resolve()
    command = command or _command()
    with dir_lock(out, command):
        stage = Path(tempfile.mkdtemp(prefix=f"{_STAGE}{kind}.", dir=out))
        rs = ReportSet(out, kind, stage, command)
        _ACTIVE.append(rs)
        try:
            yield rs
            rs._open = False
            _ACTIVE.remove(rs)
            old = _defer_sigint()
            _COMMITTING[0] += 1
            try:
                rs.manifest = rs._commit()
            finally:
                _COMMITTING[0] -= 1
                _restore_sigint(old)
        finally:
            rs._open = False
            if rs in _ACTIVE:
                _ACTIVE.remove(rs)
            if not (stage / _COMMIT).exists():
                shutil.rmtree(stage, ignore_errors=True)


def _defer_sigint():
    """Hold Ctrl-C during the renames of a commit (a few milliseconds): it is delivered right after."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    pending = []
    old = signal.signal(signal.SIGINT, lambda s, f: pending.append(s))
    return old, pending


def _restore_sigint(state) -> None:
    import signal

    if state is None:
        return
    old, pending = state
    signal.signal(signal.SIGINT, old)
    if pending:
        raise KeyboardInterrupt


def current_path(path) -> Path:
    """Where the file ``path`` is now: its staged copy inside an open :func:`report_set`, else ``path``.

    For a writer that reads back a file it has just written (``fxtsym design`` loads its TOML).

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    pathlib.Path
    """
    rs = _owning_set(Path(path))
    if rs is not None:
        staged = rs.stage / rs._rel(Path(path))
        if staged.exists():
            return staged
    return Path(path)


def check_manifest(out_dir, kind: str) -> list:
    """Whether ``out_dir`` holds a complete ``kind`` report: every file of its manifest, same size and sha256.

    Parameters
    ----------
    out_dir : str or pathlib.Path
    kind : str

    Returns
    -------
    list of str
        Problems (empty: the set is complete and from one run).
    """
    final = Path(out_dir) / f"{kind}.manifest.json"
    if not final.is_file():
        return [f"{final} is missing (no complete {kind} report, or one being written)"]
    try:
        manifest = json.loads(final.read_text())
    except ValueError as exc:
        return [f"{final} is not JSON: {exc}"]
    out = []
    for f in manifest.get("files", []):
        p = Path(out_dir) / f["name"]
        if not p.is_file():
            out.append(f"{p} is missing")
        elif p.stat().st_size != f["bytes"] or _sha256(p) != f["sha256"]:
            out.append(f"{p} differs from the manifest (another run's file, or modified)")
    return out


#: output kinds with a JSON Schema in ``fxtsym/data/schemas/<kind>.schema.json``
SCHEMAS = ("simulate", "tmax", "design", "verify", "reproduce", "export", "manifest", "campaign", "campaign-record")


def schema(kind: str) -> dict:
    """The JSON Schema (draft 2020-12) of an output kind, shipped with the package.

    Parameters
    ----------
    kind : str
        One of :data:`SCHEMAS`.

    Returns
    -------
    dict
    """
    from importlib.resources import files

    if kind not in SCHEMAS:
        raise ValueError(f"no schema for {kind!r}; known: {', '.join(SCHEMAS)}")
    return json.loads(files("fxtsym").joinpath("data", "schemas", f"{kind}.schema.json").read_text())


def schema_problems(kind: str, data) -> list:
    """Where ``data`` breaks the schema of ``kind`` (needs the ``jsonschema`` package, a test extra).

    Parameters
    ----------
    kind : str
        One of :data:`SCHEMAS`.
    data : object
        A parsed JSON document.

    Returns
    -------
    list of str
        ``path: message`` per violation (empty: valid).
    """
    import jsonschema
    from referencing import Registry, Resource

    registry = Registry().with_resources((f"{k}.schema.json", Resource.from_contents(schema(k))) for k in SCHEMAS)
    validator = jsonschema.Draft202012Validator(schema(kind), registry=registry)
    return [f"{'/'.join(map(str, e.absolute_path)) or '<root>'}: {e.message}"
            for e in sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))]
