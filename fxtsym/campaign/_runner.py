"""Running a campaign: tasks grouped by structure, a process pool or a Dask cluster, progress, interrupt.

The records depend only on the spec: the scenarios (samples and Monte Carlo draws included) are
made in this process before any run, each run is deterministic, and ``runs.jsonl`` is put in
run order when the campaign completes; so the pool and Dask write the same records (up to
``wall_s``).
"""
from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field

from fxtsym.campaign._design import build_runs
from fxtsym.campaign._execute import _worker_init, accepted_paths, prebuild, run_task, runtime_paths
from fxtsym.campaign._records import RUNS, RecordWriter, open_out, read_records, write_campaign_json
from fxtsym.campaign._spec import CampaignSpec, split_path
from fxtsym.laws.registry import inert_paths

__all__ = ["run_campaign", "run_or_resume", "CampaignResult", "make_tasks", "SCHEDULER_TIMEOUT"]

#: seconds to reach a Dask scheduler before giving up
SCHEDULER_TIMEOUT = 5.0


@dataclass
class CampaignResult:
    """What :func:`run_campaign` did."""

    out: object
    """The output directory (:class:`pathlib.Path`)."""
    records: list
    """Every record in the directory, by run index."""
    total: int
    """Runs of the campaign (after ``limit``)."""
    new: int
    """Runs done by this call."""
    interrupted: bool = False
    """Stopped by Ctrl-C / SIGTERM before the end."""
    failure: str | None = None
    """Why the backend stopped (a worker process died), or ``None``."""
    wall_s: float = 0.0
    """Wall time of this call [s]."""
    counts: dict = field(default_factory=dict)
    """Runs by status."""
    builds: dict = field(default_factory=dict)
    """Simulators built: by this process before the workers started (``structures``, ``built``, ``build_s``,
    ``refused`` of :func:`fxtsym.campaign._execute.prebuild`) and by the workers (``worker_built``,
    ``worker_build_s``: 0 when they all loaded what this process built); the gain-free constants of the
    Lyapunov bounds likewise (``bound_structures``, ``bound_computed``, ``bound_s``, ``bound_left`` here;
    ``worker_bound_computed``, ``worker_bound_s``: 0 when the tasks carried them)."""


def _settings(spec: CampaignSpec) -> dict:
    from fxtsym import plugins

    # a worker imports fxtsym afresh (entry points load there by themselves): it must load what this
    # process loaded by --plugin or a [plugins] table, or it would not know their laws
    return {"control": spec.run.control, "rmse_t0": spec.run.rmse_t0, "settle_tol": spec.run.settle_tol,
            "lyapunov": spec.run.lyapunov, "plugins": list(plugins.refs())}


def _tk(path: str) -> str:
    table, key, _ = split_path(path)
    return f"{table}.{key}"


def make_tasks(runs: list, spec: CampaignSpec, workers: int, chunk: int | None = None) -> tuple:
    """Runs grouped by structure (what needs its own simulator), cut into tasks; inert repeats found.

    Paths the parametric simulator accepts are inputs (``vary``); the others define the structure.
    A run that differs from an earlier one only at paths inert for its controller
    (:func:`fxtsym.sim.runtime_paths`: the NN gains for a model-based law; :func:`fxtsym.laws.registry.inert_paths`:
    the structural ones, e.g. ``readings.nn_gain`` for a model-based law) has the same result: it is
    not run again but recorded as a copy (``same_as``).

    Parameters
    ----------
    runs : list of fxtsym.campaign.Run
    spec : CampaignSpec
    workers : int
        Used for the default task size (about two tasks per worker, at most 8 runs each: a task costs a
        round trip to the worker, 30-40 ms through a Dask scheduler, as much as four 2-s runs).
    chunk : int, optional
        Runs per task.

    Returns
    -------
    tuple
        ``(tasks, copies)``: tasks for :func:`fxtsym.campaign._execute.run_task` in the order of their
        first run; ``copies`` maps a run index to the index of the run whose result it repeats.
    """
    settings = _settings(spec)
    acc = set(accepted_paths())
    live, groups, first, copies = {}, {}, {}, {}
    inert = {}
    for r in runs:
        if r.controller not in live:
            live[r.controller] = set(runtime_paths(r.scenario, r.controller))
            inert[r.controller] = set(inert_paths(r.controller, r.scenario))
        tks = {p: _tk(p) for p in r.params}
        # an input of the compiled loop only where it reaches the law (an accepted path the law does not take
        # as an input may still be read from the scenario by a plugin's law: it stays structural, a rebuild)
        vary = tuple(sorted({tk for tk in tks.values() if tk in acc and tk in live[r.controller]}))
        fixed = tuple(sorted((p, repr(v)) for p, v in r.params.items() if tks[p] not in vary))
        # a path the law declares inert (e.g. readings.nn_gain for a model-based law) cannot change the run
        effective = tuple(sorted((p, repr(v)) for p, v in r.params.items() if tks[p] not in inert[r.controller]))
        src = first.setdefault((r.controller, effective), r.index)
        if src != r.index:
            copies[r.index] = src
            continue
        groups.setdefault((r.controller, vary, fixed), []).append((r.index, r.scenario, r.controller, vary))
    n = sum(len(g) for g in groups.values())
    size = chunk or max(1, min(8, math.ceil(n / (2 * max(workers, 1)))))
    tasks = [{"runs": g[a:a + size], "settings": settings} for g in groups.values() for a in range(0, len(g), size)]
    return sorted(tasks, key=lambda t: t["runs"][0][0]), copies


class _Stop:
    """Ctrl-C / SIGTERM while the runs go: the first stops submitting, the second drops the running ones."""

    def __init__(self):
        self.count = 0
        self.old = {}

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        self.count += 1
        if self.count == 1:
            print("\nfxtsym: interrupted: no new runs; finishing the running ones (Ctrl-C again to drop them)",
                  file=sys.stderr)
        else:
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        import signal

        for sig, h in self.old.items():
            signal.signal(sig, h)
        return False


class _Local:
    """``workers = 0``: every task in this process (debugging; the benchmark's reference)."""

    def run(self, tasks, stop):
        for t in tasks:
            if stop.count:
                return
            yield t, run_task(t), None

    def close(self, force=False):
        pass


#: what the fork server of a pool imports before it forks the workers (:mod:`fxtsym.campaign._preload`)
_PRELOAD = ("fxtsym.campaign._preload",)


def _start_forkserver() -> None:
    """Start the fork server (once per process) with :data:`_PRELOAD`: what a worker imports to run a task is
    imported once, there, while this process builds the simulators, and every worker it forks inherits it."""
    import multiprocessing as mp
    from multiprocessing import forkserver

    mp.get_context("forkserver").set_forkserver_preload(list(_PRELOAD))
    forkserver.ensure_running()


class _Pool:
    """A local process pool (spawn / forkserver: CasADi's state is never forked)."""

    def __init__(self, workers: int, context: str):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        ctx = mp.get_context(context)
        if context == "forkserver":
            _start_forkserver()
        self.ex = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init)

    def run(self, tasks, stop):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        futs = {self.ex.submit(run_task, t): t for t in tasks}
        pending, cancelled = set(futs), False
        while pending:
            if stop.count and not cancelled:
                for f in pending:
                    f.cancel()  # the queued ones; the running ones finish and are recorded
                cancelled = True
            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for f in sorted(done, key=lambda f: futs[f]["runs"][0][0]):
                if f.cancelled():
                    continue
                try:
                    yield futs[f], f.result(), None
                except BrokenProcessPool as exc:
                    raise RuntimeError(f"a worker process died ({exc}); finished runs are kept, continue "
                                       "with --resume") from None
                except Exception as exc:
                    yield futs[f], None, f"{type(exc).__name__}: {exc}"

    def close(self, force=False):
        if force:
            for p in list((getattr(self.ex, "_processes", None) or {}).values()):
                p.terminate()
        self.ex.shutdown(wait=not force, cancel_futures=True)


class _Dask:
    """A Dask distributed cluster at ``address``."""

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise ValueError("--scheduler needs Dask distributed: pip install 'fxtsym[dask]'") from None
        try:
            self.client = Client(address, timeout=SCHEDULER_TIMEOUT, set_as_default=False)
        except Exception as exc:  # OSError, TimeoutError, or a malformed address
            raise ValueError(f"--scheduler {address}: cannot reach a Dask scheduler within "
                             f"{SCHEDULER_TIMEOUT:g} s ({type(exc).__name__}: {exc})") from None

    def run(self, tasks, stop):
        import queue

        finished = queue.SimpleQueue()
        futs = {self.client.submit(run_task, t, pure=False): t for t in tasks}
        for f in futs:
            # the client's callback thread reports each finished future at once (distributed.wait and
            # as_completed need a default client, which this one must not become; polling the states
            # added up to a polling interval per task: a task of four 2-s runs takes 30 ms)
            f.add_done_callback(finished.put)
        pending, cancelled = set(futs), False
        while pending:
            if stop.count and not cancelled:
                self.client.cancel([f for f in pending if f.status == "pending"])
                cancelled = True
            try:
                done = {finished.get(timeout=0.2)}
            except queue.Empty:
                continue
            while True:
                try:
                    done.add(finished.get_nowait())
                except queue.Empty:
                    break
            done &= pending
            pending -= done
            ok = [f for f in done if f.status == "finished"]
            try:  # one round trip to the workers for the batch (f.result() makes one per future)
                got = dict(zip(ok, self.client.gather(ok))) if ok else {}
            except Exception:  # noqa: BLE001 -- a result lost meanwhile: each is asked for below
                got = {}
            for f in sorted(done, key=lambda f: futs[f]["runs"][0][0]):
                if f.status == "cancelled":
                    continue
                if f in got:
                    yield futs[f], got[f], None
                    continue
                try:
                    yield futs[f], f.result(), None
                except Exception as exc:  # KilledWorker and the like
                    yield futs[f], None, f"{type(exc).__name__}: {exc}"

    def close(self, force=False):
        self.client.close(timeout=5)


def _backend(workers: int, scheduler: str | None, context: str):
    if scheduler:
        return _Dask(scheduler)
    return _Local() if workers == 0 else _Pool(workers, context)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))  # the cores this process may use (containers, taskset)
    except AttributeError:
        return os.cpu_count() or 1


def _record(run, outcome: dict) -> dict:
    return {"index": run.index, "params": run.params, "controller": run.controller, "seed": run.seed,
            **outcome}


def _counts(records: list) -> dict:
    from fxtsym.campaign._execute import STATUSES

    c = {s: 0 for s in STATUSES}
    for r in records:
        c[r["status"]] = c.get(r["status"], 0) + 1
    return c


def run_campaign(spec: CampaignSpec, out, *, workers: int | None = None, scheduler: str | None = None,
                 limit: int | None = None, resume: bool = False, quiet: bool = False, chunk: int | None = None,
                 context: str | None = None, figures: bool = True) -> CampaignResult:
    """Run a campaign into ``out`` (see :mod:`fxtsym.campaign`).

    Every input is checked before any run: the spec, every generated scenario, the output
    directory (another campaign's results are refused), the scheduler.

    Parameters
    ----------
    spec : CampaignSpec
    out : str or pathlib.Path
        Output directory.
    workers : int, optional
        Pool processes (default: the core count); 0 runs in this process. Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:port``).
    limit : int, optional
        Only the first ``limit`` runs.
    resume : bool
        Continue the records in ``out`` of the same spec.
    quiet : bool
        No progress bar.
    chunk : int, optional
        Runs per task (see :func:`make_tasks`).
    context : {"forkserver", "spawn"}, optional
        Start method of the pool (default forkserver where it exists).
    figures : bool
        Write the figures besides ``summary.md``.

    Returns
    -------
    CampaignResult

    Raises
    ------
    ConfigError
        A bad spec or generated scenario (all listed, with run indices).
    ValueError
        A bad option, an output directory with other results, an unreachable scheduler.
    """
    import multiprocessing as mp

    from fxtsym.campaign._summary import write_summary

    t_start = time.perf_counter()
    if limit is not None and not (isinstance(limit, int) and limit >= 1):
        raise ValueError(f"--limit must be an integer >= 1, got {limit!r}")
    workers = _cores() if workers is None else workers
    if not (isinstance(workers, int) and workers >= 0):
        raise ValueError(f"--workers must be an integer >= 0, got {workers!r}")
    context = context or ("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn")
    if context not in ("forkserver", "spawn"):
        raise ValueError(f"context must be 'forkserver' or 'spawn' (CasADi is not fork-safe), got {context!r}")
    runs = build_runs(spec, limit)
    if not runs:
        raise ValueError(f"{spec.source or spec.name}: the campaign has no runs")
    d, done = open_out(out, spec.hash, spec.name, resume)
    by_index = {r.index: r for r in runs}
    finished = {r["index"]: r for r in done if r.get("index") in by_index}
    todo = [r for r in runs if r.index not in finished]
    backend = _backend(workers, scheduler, context) if todo else None
    info = {"backend": "dask" if scheduler else ("local" if workers == 0 else f"pool/{context}"),
            "workers": None if scheduler else workers, "limit": limit, "total": len(runs)}
    write_campaign_json(d, spec, {"total": len(runs), "done": len(finished), **_counts(finished.values())}, info)
    interrupted, failure, new = False, None, 0
    builds = {}
    if todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc=spec.name, unit="run", file=sys.stderr, dynamic_ncols=True,
                   disable=quiet or not sys.stderr.isatty())
        writer = RecordWriter(d / RUNS)
        tasks, copies = make_tasks(runs, spec, workers or 1, chunk)
        tasks = [t for t in ({**t, "runs": [x for x in t["runs"] if x[0] not in finished]} for t in tasks)
                 if t["runs"]]
        copies_of, tally = {}, {}
        for c, src in copies.items():
            if c not in finished:
                copies_of.setdefault(src, []).append(c)
        try:
            # each structure built once, here, before any worker starts: the workers load it from the disk
            # cache (two processes building the same loop at once take twice as long as one, each)
            builds = prebuild(tasks, progress=lambda i, n: bar.set_description_str(
                f"{spec.name} (building {i + 1}/{n})"))
        except BaseException:
            bar.close()
            backend.close(force=True)
            raise
        bar.set_description_str(spec.name)
        builds.update(worker_built=0, worker_build_s=0.0, worker_bound_computed=0, worker_bound_s=0.0)
        from fxtsym.codegen import cache_dir

        # the workers warn no more about the rate (this process did, once per structure) and look for the
        # simulators where this process put them
        settings = {**tasks[0]["settings"], "cache_dir": str(cache_dir()), "check_sampling": False} if tasks else {}
        tasks = [{**t, "settings": settings} for t in tasks]

        def put(i, outcome):
            nonlocal new
            if i in finished:
                return
            rec = _record(by_index[i], outcome)
            writer.append(rec, sync=False)  # synced once per task (take)
            finished[i] = rec
            new += 1
            tally[rec["status"]] = tally.get(rec["status"], 0) + 1
            bar.set_postfix(tally, refresh=False)
            bar.update(1)

        def put_copies(src):
            o = {k: v for k, v in finished[src].items() if k not in ("index", "params", "controller", "seed")}
            for c in copies_of.pop(src, []):
                put(c, {**o, "same_as": src, "wall_s": 0.0})

        def take(task, outs, err):
            got = dict(outs) if outs is not None else {}
            for o in got.values():
                b = o.pop("build_s", 0.0) or 0.0
                builds["worker_built"] += b > 0
                builds["worker_build_s"] = round(builds["worker_build_s"] + b, 3)
                b = o.pop("bound_setup_s", 0.0) or 0.0
                builds["worker_bound_computed"] += b > 0
                builds["worker_bound_s"] = round(builds["worker_bound_s"] + b, 3)
            for i, *_ in task["runs"]:
                put(i, got.get(i) or {"status": "error", "message": f"task failed: {err}", "wall_s": None})
                put_copies(i)
            writer.sync()

        force = False
        with _Stop() as stop:
            try:
                for src in [s for s in copies_of if s in finished]:  # resumed: the source ran before the kill
                    put_copies(src)
                writer.sync()
                for task, outs, err in backend.run(tasks, stop):
                    take(task, outs, err)
            except RuntimeError as exc:
                failure = str(exc)
            except KeyboardInterrupt:  # the second Ctrl-C: drop the running tasks
                force = True
            finally:
                interrupted = stop.count > 0 or force
                bar.close()
                writer.close()
                backend.close(force=force)
    records = sorted(finished.values(), key=lambda r: r["index"])
    complete = len(records) == len(runs) and not interrupted and failure is None
    if complete and new:
        import json

        from fxtsym._io import write_text

        # run order, so that the pool and Dask (any completion order) leave the same file
        on_disk, _ = read_records(d / RUNS)
        on_disk = sorted({r["index"]: r for r in on_disk}.values(), key=lambda r: r["index"])
        write_text(d / RUNS, "".join(json.dumps(r, allow_nan=False) + "\n" for r in on_disk))
    counts = _counts(records)
    write_campaign_json(d, spec, {"total": len(runs), "done": len(records), **counts},
                        {**info, "complete": complete, "interrupted": interrupted, "builds": builds})
    write_summary(d, spec, records, figures=figures)
    return CampaignResult(d, records, len(runs), new, interrupted, failure, time.perf_counter() - t_start, counts,
                          builds)


def run_or_resume(spec_path, out, **kw) -> CampaignResult:
    """Run the campaign of ``spec_path`` into ``out``, resuming the records already there.

    What ``fxtsym reproduce --search`` and ``--robustness`` do with their shipped specs: a second call
    continues (or, when complete, only re-reads) the first one's records.

    Parameters
    ----------
    spec_path : str or pathlib.Path
        A campaign spec.
    out : str or pathlib.Path
        Its output directory.
    **kw
        ``workers``, ``limit``, ``quiet`` ... of :func:`run_campaign`.

    Returns
    -------
    CampaignResult

    Raises
    ------
    KeyboardInterrupt
        If the campaign was interrupted (its finished records are kept).
    """
    from pathlib import Path

    from fxtsym.campaign._spec import load_spec

    res = run_campaign(load_spec(spec_path), out, resume=(Path(out) / "campaign.json").exists(), **kw)
    if res.interrupted:
        raise KeyboardInterrupt
    return res
