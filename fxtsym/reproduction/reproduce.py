"""`fxtsym reproduce`: Section IV end to end -- six controllers, Table II, Figs. 5-9, the readings.

Writes into ``--out`` (default ``reports/``):

* ``table2.md`` -- our RMSE of the task-space error ``x - x_r`` per axis beside the paper's
  Table II (whose rows say "Joint"), with the ratio;
* ``fig5_model_based.png`` ... ``fig9_control_effort.png``, ``fig_forces.png``, ``fig_xr_xd.png``;
* ``reproduction.md`` -- the readings chosen, the alternative readings run (and whether they
  run at all), the safety margin of every run, and whether the paper's qualitative claims hold;
* ``reproduce.json`` -- the numbers of all of it;
* ``reproduce.log`` -- what CasADi and SUNDIALS printed during each run (caught at the file descriptors:
  stderr holds the progress bar, the warnings, and one line naming this file).

The runs go over ``--workers`` processes (:mod:`fxtsym.reproduction._runs`); each is deterministic and the
reports use them in run order, so a pool writes the reports a serial run writes (up to wall times).
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

from tqdm import tqdm

from fxtsym import config
from fxtsym._io import report_set, write_json, write_text
from fxtsym.laws.registry import names
from fxtsym.reproduction._report import TIGHT_TOLERANCE, chattering, reproduction_md, table2_md

__all__ = ["reproduce", "register_cli", "chattering", "VARIANTS"]

#: alternative readings run beside the defaults: (name, controller, readings overrides, options
#: overrides, why[, simulate() keyword arguments[, [nn] overrides]])
VARIANTS = (
    ("x0=from_q0", "fxt", {"x0": "from_q0"}, {},
     "task origin at the base: x(0) = fk(q0) = [0, 0.3], Table I's x(0) = [0, 0] violated"),
    ("x0=from_q0", "tviblf", {"x0": "from_q0"}, {}, "as above, for TVIBLF"),
    ("alpha_exponent=printed", "fxt", {"alpha_exponent": "printed"}, {},
     "(s3_9) as printed: (k_c^2 - eta1^2)^(p_c+1) in the fixed-time terms"),
    ("theta=per_axis", "fxt", {"theta": "per_axis"}, {},
     "Table I's pairs read as theta1 = (10, 0.01), theta2 = (20, 0.01)"),
    ("omega=printed", "fxt", {"omega": "printed"}, {}, "(s3_7) omega as printed (wrong, see verify)"),
    ("kc_sign=literal", "fxt", {"kc_sign": "literal"}, {},
     "(kc) as printed: k_c2 < 0, the constraint set |x2| <= k_c2 is empty"),
    ("model_based_known=all", "fxt", {"model_based_known": "all"}, {}, "F known to the model-based law too"),
    ("eps=0 (unregularised)", "fxt", {}, {"eps": 0.0}, "no regularisation of sig(z1)^(2q_c-1) in alpha"),
    ("eps=1e-3", "fxt", {}, {"eps": 1e-3}, "10x the default regularisation length"),
    ("iblf_bound=mean", "iblf", {}, {"iblf_bound": (0.48, 0.48)}, "IBLF with the mean bound 0.48 instead of the min"),
    # where the unregularised law runs at all (z1(0) != 0, variable-step BDF): its effect measured
    ("eps=0, cvodes continuous, x0=from_q0", "fxt", {"x0": "from_q0"}, {"eps": 0.0},
     "unregularised law, continuous control (CVODES); compare with the next row",
     {"integrator": "cvodes", "control": "continuous"}),
    ("eps=1e-4, cvodes continuous, x0=from_q0", "fxt", {"x0": "from_q0"}, {},
     "default regularisation, same setting as the row above", {"integrator": "cvodes", "control": "continuous"}),
    # the NN controllers that stop: does the sampling or the integrator decide when? (measured, see _nn_stops)
    *((*v[:2], {}, {}, v[2], v[3]) for c in ("iblf-nn", "tviblf-nn") for v in (
        ("10 kHz ZOH", c, "sampling at 10x the default rate", {"dt": 1e-4}),
        ("continuous, RK4 0.25 ms", c, "no sampling: the law in the ODE, 4 RK4 steps per ms", {"control": "continuous"}),
        ("continuous, CVODES", c, "no sampling, variable-step BDF (abstol 1e-10, reltol 1e-9)",
         {"control": "continuous", "integrator": "cvodes"}))),
    ("continuous, RK4 25 us", "iblf-nn", {}, {}, "no sampling, 4 RK4 steps per 0.1 ms",
     {"control": "continuous", "dt": 1e-4}),
    # the adaptation gains the paper does not print ([nn] gamma, sigma_gamma; Table II search: --search)
    ("nn.gamma=100", "fxt-nn", {}, {}, "adaptation gain 100 on S z2 of (s3_22)", {}, {"gamma": 100.0}),
    ("nn.sigma_gamma=100", "iblf-nn", {}, {}, "sigma-modification gain Gamma_s = 100", {}, {"sigma_gamma": 100.0}),
    ("nn.sigma_gamma=100", "tviblf-nn", {}, {}, "sigma-modification gain Gamma_s = 100", {}, {"sigma_gamma": 100.0}),
)

#: variants whose Lyapunov diagnostics are reported beside the defaults': F known tests whether the unknown
#: F is what breaks (s3_37) for the model-based law
LYAPUNOV_VARIANTS = ("model_based_known=all",)

# issue 18: controllers whose too-low rate was named in this reproduce (once per controller, not per variant)
_SAMPLING_SHOWN: set = set()

#: the figures, in the order of reproduction.md: (file, what they show)
FIGURES = ("fig5_model_based.png", "fig6_nn.png", "fig7_tracking_errors.png", "fig8_nn_weights.png",
           "fig9_control_effort.png", "fig_forces.png", "fig_xr_xd.png")
#: the log of what the solvers printed (a file of the report set)
LOG_NAME = "reproduce.log"


def _jobs(variants: bool) -> list:
    jobs = [(n, n, {}, {}, "", {}, {}) for n in names()]
    if variants:
        jobs += [tuple(v) + ({},) * (7 - len(v)) for v in VARIANTS]
    return jobs


def _job_list(scenario, variants: bool, best_sc) -> list:
    from fxtsym.reproduction._runs import Job

    mains = set(names())
    jobs = []
    for label, name, rd, opt, why, kw, nn in _jobs(variants):
        kind = "main" if label in mains else "variant"
        jobs.append(Job(len(jobs), label, name, scenario, rd, opt, why, kw, nn, kind,
                        keep=kind == "main" or label in LYAPUNOV_VARIANTS))
    # the CVODES rows once more at a 100x tighter tolerance: what their tolerance costs in accuracy, measured
    for j in [j for j in jobs if j.kwargs.get("integrator") == "cvodes"]:
        jobs.append(dataclasses.replace(j, index=len(jobs), kind="check", keep=False, kwargs=dict(
            j.kwargs, abstol=TIGHT_TOLERANCE[0], reltol=TIGHT_TOLERANCE[1])))
    if best_sc is not None:
        jobs += [Job(len(jobs) + i, f"search best ({n})", n, best_sc, kind="best") for i, n in enumerate(names())]
    return jobs


class _Console:
    """The progress bar and the warnings on this process's stderr while its descriptors 1 and 2 are caught."""

    def __init__(self, total: int, progress: bool):
        self.own = None
        try:
            if sys.stderr.fileno() == 2:  # a copy of descriptor 2: the catching redirects descriptor 2 itself
                self.own = os.fdopen(os.dup(2), "w", buffering=1)
        except (AttributeError, ValueError, OSError):  # a stream without a descriptor (e.g. under pytest)
            pass
        self.file = self.own or sys.stderr
        self.bar = tqdm(total=total, desc="reproduce", unit="run", disable=not progress, file=self.file)

    def write(self, line: str) -> None:
        """Print ``line`` above the bar.

        Parameters
        ----------
        line : str
        """
        tqdm.write(line, file=self.file)

    def close(self) -> None:
        """Close the bar (and the copy of stderr)."""
        self.bar.close()
        if self.own is not None:
            self.own.close()


def reproduce(out: Path, scenario: config.Scenario | None = None, *, t_final: float | None = None,
              variants: bool = True, progress: bool = True, source: str | None = None,
              search: dict | None = None, search_best: bool = False, workers: int | None = None) -> dict:
    """Run every registered controller (and the alternative readings) and write the reports.

    The reports are written as one set (:func:`fxtsym._io.report_set`): a reader of ``out`` never sees
    files of two runs, and an interrupted run leaves the previous set as it was. What CasADi and SUNDIALS print
    during the runs is caught at the file descriptors and written to ``reproduce.log`` of the set.

    Parameters
    ----------
    out : pathlib.Path
        Output directory (created).
    scenario : fxtsym.config.Scenario, optional
        Default: :func:`fxtsym.config.paper_scenario`.
    t_final : float, optional
        Override ``[sim] t_final``.
    variants : bool
        Also run :data:`VARIANTS` (the paper's two-link scenario only).
    progress : bool
        Show a progress bar.
    source : str, optional
        The scenario file, named in the reports (``None``: the paper's Section IV).
    search : dict, optional
        A Table II search's findings (:func:`fxtsym.reproduction.table2_search.analyse`, or its
        ``table2_search.json``): its best common setting is shown in ``table2.md`` -- the RMSE the search stored,
        labelled as such, or (``search_best``) the 6 runs of that setting made here.
    search_best : bool
        Run the search's best common setting beside the defaults (needs ``search``).
    workers : int, optional
        Processes for the runs (default: the cores this process may use; 0 or 1: in this process; work of
        fewer than :data:`fxtsym.reproduction._runs.POOL_MIN_SAMPLES` samples runs in this process).

    Returns
    -------
    dict
        Summary of each controller's run (:meth:`fxtsym.sim.SimResult.summary`).

    Raises
    ------
    ValueError
        If ``out`` is not a writable directory or another run writes into it, or ``search_best`` without
        ``search``.
    """
    from contextlib import closing

    from fxtsym._io import captured_output
    from fxtsym.reproduction._runs import pool_size, release_memory, run_jobs

    if search_best and not search:
        raise ValueError("search_best needs a Table II search (search=...)")
    scenario = scenario or config.paper_scenario()
    out = Path(out)
    _SAMPLING_SHOWN.clear()  # issue 18: each reproduce names a too-low rate once per controller
    best_sc = config.with_paths(scenario, search["best"]["params"]) if search and search_best else None
    jobs = _job_list(scenario, variants, best_sc)
    nproc = pool_size(workers, jobs, t_final)
    started = time.time()
    ctrls = _preflight(scenario, t_final)
    release_memory()
    with report_set(out, "reproduce"):
        con = _Console(len(jobs), progress)
        st = _State(jobs, scenario, out, con, ctrls)
        try:
            with captured_output() as parent:
                t0 = time.perf_counter()
                with closing(run_jobs(jobs, t_final, nproc, st.idle)) as outcomes:
                    for o in outcomes:
                        st.receive(o)
                wall = time.perf_counter() - t0
                while st.idle():  # what is left of the diagnostics and figures
                    pass
        finally:
            con.close()
        summaries = {n: r.summary() for n, r in st.main.items()}
        for n, e in st.failed.items():
            summaries[n]["stopped"] = {"t": float(e.t), "why": str(e).split(";")[0]}
        for n in st.main:
            summaries[n]["lyapunov"] = st.main_lyap[n]
        if search and search_best:
            best_s = {n: _stopped_summary(d, e) for n, (d, e) in st.best.items()}
        else:
            best_s = _stored_best(search)
        write_text(out / "table2.md", table2_md(st.main, st.failed, source, best_s, search, stored=not search_best))
        write_text(out / "reproduction.md", reproduction_md(scenario, st.main, st.alt, summaries, st.figs, wall,
                                                            source, st.alt_lyap, workers=nproc,
                                                            tolerance=st.tolerance))
        write_json(out / "reproduce.json", {"scenario": source or "paper", "runs": summaries, "variants": {
            k: {"controller": v[0], "error": str(v[3]) if v[3] else None,
                "summary": v[2].summary if v[2] is not None else None}
            for k, v in st.alt.items()},
            "search_best": None if not search else {
                "params": search["best"]["params"], "runs": best_s,
                "source": "run here (--search-best)" if search_best else "stored by the search (not run here)"}})
        caught = _write_log(out, jobs, st.outcomes, parent.text, nproc, started)
    if caught:
        n_lines, runs = caught
        print(f"fxtsym: CasADi/SUNDIALS printed {n_lines} line{'s' * (n_lines != 1)} during {runs} "
              f"run{'s' * (runs != 1)} (solver diagnostics, kept in full): {out / LOG_NAME}", file=sys.stderr)
    return summaries


class _State:
    """The outcomes in run order, and the work of this process (diagnostics, figures) once the defaults ran."""

    def __init__(self, jobs, scenario, out, con, ctrls):
        self.jobs, self.scenario, self.out, self.con, self.ctrls = jobs, scenario, out, con, ctrls
        self.outcomes = [None] * len(jobs)
        self.next = 0  # the first outcome not yet used
        self.main, self.failed, self.alt, self.best, self.alt_lyap, self.main_lyap = {}, {}, {}, {}, {}, {}
        self.tolerance = {}
        self.figs = dict.fromkeys(FIGURES)
        self.tasks = []
        self.n_main = sum(j.kind == "main" for j in jobs)

    def receive(self, o) -> None:
        self.outcomes[o.index] = o
        self.con.bar.update(1)
        while self.next < len(self.jobs) and self.outcomes[self.next] is not None:
            self._use(self.jobs[self.next], self.outcomes[self.next])
            self.next += 1

    def idle(self) -> bool:
        if not self.tasks:
            return False
        from fxtsym.reproduction._runs import release_memory

        self.tasks.pop(0)()
        release_memory()
        return True

    def _use(self, job, o) -> None:
        from fxtsym.sim.diagnostics import lyapunov

        self.con.bar.set_postfix_str(job.label)
        if o.warnings and job.name not in _SAMPLING_SHOWN:  # issue 18: once per controller, in run order
            _SAMPLING_SHOWN.add(job.name)
            self.con.write(o.warnings[0])
        name, err = job.name, o.error
        if job.kind == "main":
            if err is not None and err.t is None:  # refused before its run: bad input, exit 2
                raise config.ConfigError(err.problems or [str(err)])
            if o.result is None or len(o.result) < 2:
                raise RuntimeError(f"the default reading of {name} did not run: {err}")
            self.main[name] = o.result
            if err is not None:  # a finding, reported, not hidden
                self.failed[name] = err
            if len(self.main) == self.n_main:
                self._defaults_done()
        elif job.kind == "best":
            self.best[name] = (o.digest, err)
        elif job.kind == "check":
            self.tolerance[f"{job.label} ({name})"] = (o.digest, err)
        else:
            key = f"{job.label} ({name})"
            self.alt[key] = (name, job.why, o.digest, err)
            if job.label in LYAPUNOV_VARIANTS and o.result is not None and len(o.result) > 1:
                self.alt_lyap[key] = None  # its place in the report; filled by this process's work
                res, sc = o.result, job.run_scenario()
                self.tasks.append(lambda: self.alt_lyap.__setitem__(key, lyapunov(res, sc, rate=True)))
            o.result = None

    def _defaults_done(self) -> None:
        from fxtsym.sim.diagnostics import lyapunov

        main, out, sc = self.main, self.out, self.scenario
        for n in main:
            self.tasks.append(lambda n=n: self.main_lyap.__setitem__(
                n, lyapunov(main[n], sc, ctrl=self.ctrls.get(n), rate=True)))

        def fig(fname, draw):
            self.tasks.append(lambda: self.figs.__setitem__(fname, draw(out / fname)))

        from fxtsym.reproduction import plots

        fig("fig5_model_based.png", lambda p: plots.trajectories([main[n] for n in ("iblf", "tviblf", "fxt")], p,
                                                                 "Fig. 5: model-based controllers (without NNs)"))
        fig("fig6_nn.png", lambda p: plots.trajectories([main[n] for n in ("iblf-nn", "tviblf-nn", "fxt-nn")], p,
                                                        "Fig. 6: controllers with NNs"))
        fig("fig7_tracking_errors.png", lambda p: plots.tracking_errors(list(main.values()), p))
        fig("fig8_nn_weights.png", lambda p: plots.nn_weights(main["fxt-nn"], p))
        fig("fig9_control_effort.png", lambda p: plots.control_effort(list(main.values()), p))
        fig("fig_forces.png", lambda p: plots.forces(main["fxt"], p))
        fig("fig_xr_xd.png", lambda p: plots.reference_vs_desired(main["fxt"], p))


def _stored_best(search) -> dict:
    """The RMSE of the search's best common setting as the search stored them (no run here)."""
    if not search:
        return {}
    return {n: {"rmse": list(v)} for n, v in (search["best"].get("rmse") or {}).items()}


def _write_log(out: Path, jobs, outcomes, parent_text: str, nproc: int, started: float):
    """``reproduce.log``: per run what the C libraries printed; ``(lines, runs)`` caught, or ``None``."""
    L = ["# fxtsym reproduce: what CasADi and SUNDIALS printed (caught at the file descriptors), by run", "",
         f"runs: {len(jobs)}, in this process{'' if nproc <= 1 else f' and {nproc - 1} worker process'}"
         f"{'es' if nproc > 2 else ''}; each run's "
         "start (from the command's), wall and CPU time (its build included) and process", ""]
    n_lines, runs = 0, 0
    for job, o in zip(jobs, outcomes):
        lines = [ln for ln in o.output.splitlines() if ln.strip()]
        L.append(f"## [{job.index + 1}/{len(jobs)}] {job.label} ({job.name}): at +{o.started - started:.1f} s, "
                 f"{o.wall_s:.2f} s, CPU {o.cpu_s:.2f} s, pid {o.pid}, {len(lines)} lines")
        L += lines
        n_lines += len(lines)
        runs += bool(lines)
    lines = [ln for ln in parent_text.splitlines() if ln.strip()]
    L += [f"## this process (checks, diagnostics, figures, reports): CPU {time.process_time():.2f} s in all, "
          f"{len(lines)} lines", *lines]
    write_text(out / LOG_NAME, "\n".join(L) + "\n")
    return (n_lines + len(lines), runs + bool(lines)) if n_lines or lines else None


def _preflight(scenario, t_final) -> dict:
    """Every default run's input checked before the output directory is touched (all problems at once).

    Returns the controllers built for it (the Lyapunov diagnostics of the default runs use them).
    """
    from fxtsym.laws.controllers import build_controller
    from fxtsym.sim import check_feasible

    t_final = scenario.sim.t_final if t_final is None else t_final
    problems, ctrls = [], {}
    for n in names():
        ctrls[n] = build_controller(n, scenario)
        problems += [f"{n}: {p}" for p in check_feasible(ctrls[n], t_final, scenario.sim.dt)]
    if problems:
        raise config.ConfigError(problems)
    return ctrls


def _stopped_summary(digest, err) -> dict | None:
    if digest is None or digest.summary is None:
        return None
    s = dict(digest.summary)
    if err is not None:
        s["stopped"] = {"t": float(err.t), "why": str(err).split(";")[0]}
    return s


def _cmd(args) -> int:
    import json

    sc = config.load(args.config)
    if args.t_final is not None and not args.t_final > 0:
        raise ValueError(f"--t-final must be > 0 s, got {args.t_final}")
    for opt in ("workers", "limit"):
        v = getattr(args, opt)
        if v is not None and v < (0 if opt == "workers" else 1):
            raise ValueError(f"--{opt} must be >= {0 if opt == 'workers' else 1}, got {v}")
    if (args.search or args.robustness) and args.config is not None:
        raise ValueError("--search and --robustness run the paper's campaigns: they take no --config")
    from fxtsym._io import writable_dir
    from fxtsym._preflight import check_work, work_estimate

    if args.search_best and args.config is not None:
        raise ValueError("--search-best runs the paper's Table II search's best setting: it takes no --config")
    t_final = sc.sim.t_final if args.t_final is None else args.t_final
    runs = len(_jobs(not args.no_variants)) + len(names()) * args.search_best
    work = work_estimate(sc, "fxt-nn", t_final, sc.sim.dt, n_sub=4, runs=runs)
    # held at once: the default runs' trajectories (figures) and the Lyapunov variants', and one run per process
    held = len(names()) + len(LYAPUNOV_VARIANTS) + max(1, args.workers or os.cpu_count() or 1)
    work["bytes"] = work_estimate(sc, "fxt-nn", t_final, sc.sim.dt, n_sub=4, runs=held, concurrent=True)["bytes"]
    check_work(work, args.max_work, args.max_memory)
    out = writable_dir(args.out)  # before any work: a directory that cannot be written is refused now
    search = None
    if args.search:
        from fxtsym.reproduction import table2_search

        search = table2_search.run_search(out, workers=args.workers, limit=args.limit, quiet=args.quiet)
        table2_search.write_reports(out, search)
        print(f"wrote {out / 'table2_search.md'} and {out / 'table2_search.json'}")
    elif args.config is None and (out / "table2_search.json").is_file():
        # a search of an earlier `reproduce --search` into the same directory: its stored numbers are shown beside
        # the defaults (no run; --search-best runs its best setting)
        try:
            search = json.loads((out / "table2_search.json").read_text())
            search["best"]["params"]
        except (ValueError, KeyError, TypeError):
            print(f"fxtsym: warning: {out / 'table2_search.json'} is not a Table II search; ignored", file=sys.stderr)
            search = None
    if args.search_best and search is None:
        raise ValueError(f"--search-best needs a Table II search: --search, or {out / 'table2_search.json'} "
                         "of an earlier one (none there)")
    if args.robustness:
        from fxtsym.reproduction import robustness

        path = robustness.run_robustness(out, workers=args.workers, limit=args.limit, quiet=args.quiet)
        print(f"wrote {path}")
    if args.no_defaults and (args.search or args.robustness):
        return 0
    reproduce(out, sc, t_final=args.t_final, variants=not args.no_variants, progress=not args.quiet,
              source=args.config, search=search, search_best=args.search_best, workers=args.workers)
    print(f"wrote {out / 'table2.md'}, {out / 'reproduction.md'} and figures")
    return 0


def register_cli(sub) -> None:
    """Add ``reproduce`` to the ``fxtsym`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    from fxtsym._preflight import add_work_options

    p = sub.add_parser("reproduce", help="run every registered controller, write Table II, Figs. 5-9, reproduction.md")
    p.add_argument("--out", default="reports", help="output directory (default reports/)")
    p.add_argument("--config", metavar="FILE", help="scenario TOML (default: the paper's Section IV)")
    p.add_argument("--t-final", type=float, default=None, help="override the 60-s horizon")
    p.add_argument("--no-variants", action="store_true", help="skip the alternative readings")
    p.add_argument("--search", action="store_true",
                   help="first run the Table II search (fxtsym/data/campaigns/table2_search.toml, resumed if "
                        "OUT/campaigns/table2_search has it) and write table2_search.md/.json")
    p.add_argument("--robustness", action="store_true",
                   help="run the robustness campaign (fxtsym/data/campaigns/robustness.toml) and write robustness.md")
    p.add_argument("--search-best", action="store_true",
                   help="also run the Table II search's best common setting (from --search or OUT/table2_search.json; "
                        "6 runs); without it table2.md shows the RMSE the search stored, labelled as such")
    p.add_argument("--no-defaults", action="store_true",
                   help="with --search/--robustness: only the campaigns, not the default runs")
    p.add_argument("--workers", type=int, default=None,
                   help="processes for the runs and the campaigns (default: the core count; 0 or 1: the runs in "
                        "this process; runs of fewer than 100000 samples in all go in this process)")
    p.add_argument("--limit", type=int, default=None, help="campaigns: only the first N runs (a smoke run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_work_options(p)
    p.set_defaults(func=_cmd)
