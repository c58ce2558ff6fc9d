"""The runs of ``fxtsym reproduce``: each in this process or in a pool of worker processes, digested to what the
reports use.

A run returns an :class:`Outcome`: the numbers the reports print of it (:class:`Digest`), its trajectory only
where a figure or a Lyapunov diagnostic needs it (the default runs, :data:`LYAPUNOV_VARIANTS`), its stop or
refusal (:class:`Stop`), the sampling warnings it raised (printed by the parent, once per controller, in run
order) and what the C libraries printed meanwhile (caught at the file descriptors, for ``reproduce.log``).
Each run is deterministic and the outcomes are used in run order, so a pool writes the reports a serial run
writes (up to wall times).
"""
from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field

import numpy as np

from fxtsym import config
from fxtsym._io import captured_output

__all__ = ["Job", "Stop", "Digest", "Outcome", "run_job", "run_jobs", "pool_size", "release_memory",
           "POOL_MIN_SAMPLES"]

#: below this many samples over all runs, a pool's start-up (an interpreter and the builds per worker) costs more
#: than it saves: the runs go in this process
POOL_MIN_SAMPLES = 100_000


@dataclass(frozen=True)
class Job:
    """One run of ``fxtsym reproduce``."""

    index: int
    """Its place in the reports (the order of :func:`fxtsym.reproduction.reproduce._jobs`)."""
    label: str
    """The variant's label (the controller's name for a default run)."""
    name: str
    """The controller."""
    scenario: config.Scenario
    """The scenario the readings/options/nn overrides apply to."""
    readings: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    why: str = ""
    kwargs: dict = field(default_factory=dict)
    """Keyword arguments of :func:`fxtsym.sim.simulate`."""
    nn: dict = field(default_factory=dict)
    kind: str = "variant"
    """``"main"`` (a default run), ``"variant"`` or ``"best"`` (the Table II search's best setting)."""
    keep: bool = False
    """Return the trajectory (a figure or a Lyapunov diagnostic needs it)."""

    def run_scenario(self) -> config.Scenario:
        """The scenario of this run.

        Returns
        -------
        fxtsym.config.Scenario

        Raises
        ------
        fxtsym.config.ConfigError
            If the scenario does not admit the reading.
        """
        sc = self.scenario
        if not (self.readings or self.options or self.nn):
            return sc
        return dataclasses.replace(sc, readings=dataclasses.replace(sc.readings, **self.readings),
                                   controller=dataclasses.replace(sc.controller, **self.options),
                                   nn=dataclasses.replace(sc.nn, **self.nn))

    def cost(self) -> float:
        """The run's expected cost in 1-kHz ZOH runs (a pool starts the long ones first, the short ones fill the end).

        Returns
        -------
        float
            Samples relative to the scenario's rate, times 4 for the RK4 stages of continuous control; 8 for
            CVODES (its right-hand side compiled, then about a second of solving).
        """
        kw = self.kwargs
        if kw.get("integrator") == "cvodes":
            return 8.0
        return self.scenario.sim.dt / kw.get("dt", self.scenario.sim.dt) * (4 if kw.get("control") == "continuous" else 1)


@dataclass
class Stop:
    """Why a run stopped (a :class:`fxtsym.sim.SimulationError`) or was refused (a ConfigError), as text.

    The reports use ``str()`` and :attr:`t` of it; unlike the exception it pickles without the partial trajectory.
    """

    text: str
    t: float | None = None
    """The stop time [s] (``None``: refused)."""
    problems: list | None = None
    """A refusal's problems (:class:`fxtsym.config.ConfigError`)."""

    def __str__(self) -> str:
        return self.text


@dataclass
class Digest:
    """What the reports print of a run (computed where the run is)."""

    n: int
    """Samples."""
    summary: dict | None
    """:meth:`fxtsym.sim.SimResult.summary` (``None`` for fewer than 2 samples)."""
    W_min: float | None
    """Smallest NN weight (``None``: no weights)."""
    law_margin_min: float | None
    """Smallest distance to the bound the law runs on (``None``: no sample)."""
    u_rms: float | None
    """RMS of the control ``u`` over the run."""

    @classmethod
    def of(cls, res) -> "Digest":
        """The digest of a run.

        Parameters
        ----------
        res : fxtsym.sim.SimResult

        Returns
        -------
        Digest
        """
        n = len(res)
        return cls(n, res.summary() if n > 1 else None, float(res.W.min()) if res.W.size else None,
                   float(res.law_margin().min()) if n else None,
                   float(np.sqrt(np.mean(res.u ** 2))) if n else None)


@dataclass
class Outcome:
    """One run's outcome (see the module docstring)."""

    index: int
    digest: Digest | None
    result: object = None
    """The :class:`fxtsym.sim.SimResult` where the job keeps it."""
    error: Stop | None = None
    warnings: list = field(default_factory=list)
    """``fxtsym: warning: ...`` lines of the sampling check (all; the parent prints one per controller)."""
    output: str = ""
    """What was written to the file descriptors 1 and 2 during the run (CasADi, SUNDIALS)."""
    wall_s: float = 0.0
    """The run's wall time, its build included [s]."""
    pid: int = 0
    """The process that ran it."""
    started: float = 0.0
    """When it started (``time.time()``)."""
    cpu_s: float = 0.0
    """The CPU time it took in its process [s]."""


def run_job(job: Job, t_final: float | None) -> Outcome:
    """Run one job, catching what the C libraries print.

    Parameters
    ----------
    job : Job
    t_final : float or None
        Override ``[sim] t_final``.

    Returns
    -------
    Outcome
    """
    from fxtsym import sim
    from fxtsym.sim._sampling import warning_lines

    t0, started, cpu0 = time.perf_counter(), time.time(), time.process_time()
    warns, res, err = [], None, None
    with captured_output() as cap:
        try:
            sc = job.run_scenario()
        except config.ConfigError as exc:  # a reading this scenario does not admit
            sc, err = None, Stop(str(exc), problems=exc.problems)
        if sc is not None:
            kw = dict(job.kwargs, allow_infeasible=True) if job.readings.get("kc_sign") == "literal" \
                else dict(job.kwargs)
            label = "" if job.label == job.name else job.label
            try:
                with warning_lines(None, job.name, label, warns.append):
                    res = sim.simulate(sc, job.name, t_final=t_final, **kw)
            except sim.SimulationError as exc:
                res, err = exc.partial, Stop(str(exc), float(exc.t))
            except config.ConfigError as exc:
                err = Stop(str(exc), problems=exc.problems)
        digest = Digest.of(res) if res is not None else None
    if not job.keep:
        res = None
    release_memory()
    return Outcome(job.index, digest, res, err, warns, cap.text, time.perf_counter() - t0,
                   os.getpid(), started, time.process_time() - cpu0)


def release_memory() -> None:
    """Give the heap's free pages back to the system (glibc keeps them after a run's arrays and a build's
    graphs are freed: the resident size would stay at its peak); a millisecond."""
    try:
        import ctypes

        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):  # not glibc
        pass


def pool_size(workers: int | None, jobs: list, t_final: float | None) -> int:
    """The processes the runs get: ``workers`` (default the cores this process may use), 1 for short work.

    Parameters
    ----------
    workers : int or None
        ``--workers`` (0 or 1: in this process).
    jobs : list of Job
    t_final : float or None
        The horizon override.

    Returns
    -------
    int
        1 means: in this process.
    """
    if workers is None:
        samples = sum(round((j.scenario.sim.t_final if t_final is None else t_final)
                            / j.kwargs.get("dt", j.scenario.sim.dt)) + 1 for j in jobs)
        if samples < POOL_MIN_SAMPLES:
            return 1
        try:
            workers = len(os.sched_getaffinity(0))
        except AttributeError:
            workers = os.cpu_count() or 1
    return max(1, min(workers, len(jobs)))


def _init_worker(refs) -> None:
    """Pool initializer: Ctrl-C is the parent's (it stops the pool); the parent's plugins loaded."""
    import signal

    from fxtsym import plugins

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    plugins.load_all(refs, origin="reproduce's plugins")


def run_jobs(jobs: list, t_final: float | None, workers: int, idle=None):
    """The outcomes of ``jobs``, as they complete.

    Parameters
    ----------
    jobs : list of Job
    t_final : float or None
    workers : int
        The processes that run: 1 is this one, one job after the other; ``N > 1`` adds a pool of ``N - 1``
        (``spawn``: CasADi's state is never forked; no forkserver holds another copy of the modules). The pool
        takes the default runs and then the longest first, this process its own work (``idle``) and, when it
        has none, the shortest runs left, so both stay busy and the pool's long runs end together with them.
    idle : callable, optional
        ``idle() -> bool``: one piece of this process's own work (``False``: none now); with ``workers == 1``
        not called.

    Yields
    ------
    Outcome

    Raises
    ------
    RuntimeError
        If a worker process died.
    """
    idle = idle or (lambda: False)
    if workers <= 1:
        for job in jobs:
            yield run_job(job, t_final)
        return
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    from fxtsym import plugins

    order = sorted(jobs, key=lambda j: (j.kind != "main", -j.cost(), j.index))
    ex = ProcessPoolExecutor(max_workers=workers - 1, mp_context=mp.get_context("spawn"),
                             initializer=_init_worker, initargs=(list(plugins.refs()),))
    pending, clean = set(), False
    try:
        while order or pending:
            while order and len(pending) < 2 * (workers - 1):  # each worker: one running, the next queued
                pending.add(ex.submit(run_job, order.pop(0), t_final))
            done = {f for f in pending if f.done()}
            pending -= done
            for f in done:
                try:
                    yield f.result()
                except BrokenProcessPool as exc:
                    raise RuntimeError(f"a worker process of fxtsym reproduce died ({exc}); with workers=1 the "
                                       "runs go in this process (a script that starts a pool needs "
                                       "`if __name__ == '__main__':`)") from None
            if done or idle():
                continue
            if order:
                yield run_job(order.pop(), t_final)  # the shortest left, here
            elif pending:
                wait(pending, return_when=FIRST_COMPLETED)
        clean = True
    finally:
        if not clean:  # Ctrl-C or a failed run: the running workers are stopped, not waited for
            for p in list((getattr(ex, "_processes", None) or {}).values()):
                p.terminate()
        ex.shutdown(wait=clean, cancel_futures=True)
