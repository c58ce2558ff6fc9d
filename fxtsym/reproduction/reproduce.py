"""`fxtsym reproduce`: Section IV end to end -- six controllers, Table II, Figs. 5-9, the readings.

Writes into ``--out`` (default ``reports/``):

* ``table2.md`` -- our RMSE of the task-space error ``x - x_r`` per axis beside the paper's
  Table II (whose rows say "Joint"), with the ratio;
* ``fig5_model_based.png`` ... ``fig9_control_effort.png``, ``fig_forces.png``, ``fig_xr_xd.png``;
* ``reproduction.md`` -- the readings chosen, the alternative readings run (and whether they
  run at all), the safety margin of every run, and whether the paper's qualitative claims hold.
"""
from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

from tqdm import tqdm

from fxtsym import config
from fxtsym.reproduction import plots
from fxtsym._io import report_set, write_json, write_text
from fxtsym.reproduction._report import chattering, reproduction_md, table2_md
from fxtsym.laws.registry import names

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


def _run(scenario, name, label=None, **kw):
    from fxtsym import sim
    from fxtsym.sim._sampling import warning_lines

    try:
        with warning_lines(_SAMPLING_SHOWN, name, "" if label in (None, name) else label, tqdm.write):
            return sim.simulate(scenario, name, **kw), None
    except sim.SimulationError as exc:
        return exc.partial, exc
    except config.ConfigError as exc:
        return None, exc


def _jobs(variants: bool) -> list:
    jobs = [(n, n, {}, {}, "", {}, {}) for n in names()]
    if variants:
        jobs += [tuple(v) + ({},) * (7 - len(v)) for v in VARIANTS]
    return jobs


def reproduce(out: Path, scenario: config.Scenario | None = None, *, t_final: float | None = None,
              variants: bool = True, progress: bool = True, source: str | None = None,
              search: dict | None = None) -> dict:
    """Run every registered controller (and the alternative readings) and write the reports.

    The reports are written as one set (:func:`fxtsym._io.report_set`): a reader of ``out`` never sees
    files of two runs, and an interrupted run leaves the previous set as it was.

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
        A Table II search's findings (:func:`fxtsym.reproduction.table2_search.analyse`): its best common setting is
        run beside the defaults and shown in ``table2.md``.

    Returns
    -------
    dict
        Summary of each controller's run (:meth:`fxtsym.sim.SimResult.summary`).

    Raises
    ------
    ValueError
        If ``out`` is not a writable directory or another run writes into it.
    """
    from fxtsym.sim.diagnostics import lyapunov

    scenario = scenario or config.paper_scenario()
    out = Path(out)
    _SAMPLING_SHOWN.clear()  # issue 18: each reproduce names a too-low rate once per controller
    best_sc = config.with_paths(scenario, search["best"]["params"]) if search else None
    _preflight(scenario, t_final)
    jobs = _jobs(variants)
    if best_sc is not None:
        jobs += [(f"search best ({n})", n, {}, {}, "", {}, {}) for n in names()]
    with report_set(out, "reproduce"):
        bar = tqdm(jobs, desc="reproduce", unit="run", disable=not progress)
        main, alt, failed, best, alt_lyap = {}, {}, {}, {}, {}
        t0 = time.perf_counter()
        for job in bar:
            label, name, rd, opt, why, kw, nn = job
            bar.set_postfix_str(label)
            try:
                sc = best_sc if label.startswith("search best") else dataclasses.replace(
                    scenario, readings=dataclasses.replace(scenario.readings, **rd),
                    controller=dataclasses.replace(scenario.controller, **opt),
                    nn=dataclasses.replace(scenario.nn, **nn))
            except config.ConfigError as exc:  # a reading this scenario does not admit
                alt[f"{label} ({name})"] = (name, why, None, exc)
                continue
            kw = dict(kw, allow_infeasible=True) if rd.get("kc_sign") == "literal" else dict(kw)
            res, err = _run(sc, name, label, t_final=t_final, **kw)
            if label in names():
                if isinstance(err, config.ConfigError):  # refused before its run: bad input, exit 2
                    raise err
                if res is None or len(res) < 2:
                    raise RuntimeError(f"the default reading of {name} did not run: {err}")
                main[name] = res
                if err is not None:  # a finding, reported, not hidden
                    failed[name] = err
            elif label.startswith("search best"):
                best[name] = (res, err)
            else:
                alt[f"{label} ({name})"] = (name, why, res, err)
                if label in LYAPUNOV_VARIANTS and res is not None and len(res) > 1:
                    alt_lyap[f"{label} ({name})"] = lyapunov(res, sc, rate=True)
        wall = time.perf_counter() - t0
        figs = {
            "fig5_model_based.png": plots.trajectories([main[n] for n in ("iblf", "tviblf", "fxt")],
                                                       out / "fig5_model_based.png",
                                                       "Fig. 5: model-based controllers (without NNs)"),
            "fig6_nn.png": plots.trajectories([main[n] for n in ("iblf-nn", "tviblf-nn", "fxt-nn")],
                                              out / "fig6_nn.png", "Fig. 6: controllers with NNs"),
            "fig7_tracking_errors.png": plots.tracking_errors(list(main.values()), out / "fig7_tracking_errors.png"),
            "fig8_nn_weights.png": plots.nn_weights(main["fxt-nn"], out / "fig8_nn_weights.png"),
            "fig9_control_effort.png": plots.control_effort(list(main.values()), out / "fig9_control_effort.png"),
            "fig_forces.png": plots.forces(main["fxt"], out / "fig_forces.png"),
            "fig_xr_xd.png": plots.reference_vs_desired(main["fxt"], out / "fig_xr_xd.png"),
        }
        summaries = {n: r.summary() for n, r in main.items()}
        for n, e in failed.items():
            summaries[n]["stopped"] = {"t": float(e.t), "why": str(e).split(";")[0]}
        for n, r in main.items():
            summaries[n]["lyapunov"] = lyapunov(r, scenario, rate=True)
        best_s = {n: _stopped_summary(r, e) for n, (r, e) in best.items()}
        write_text(out / "table2.md", table2_md(main, failed, source, best_s, search))
        write_text(out / "reproduction.md", reproduction_md(scenario, main, alt, summaries, figs, wall, source,
                                                             alt_lyap))
        write_json(out / "reproduce.json", {"scenario": source or "paper", "runs": summaries, "variants": {
            k: {"controller": v[0], "error": str(v[3]) if v[3] else None,
                "summary": v[2].summary() if v[2] is not None and len(v[2]) > 1 else None}
            for k, v in alt.items()},
            "search_best": None if not search else {"params": search["best"]["params"], "runs": best_s}})
    return summaries


def _preflight(scenario, t_final) -> None:
    """Every default run's input checked before the output directory is touched (all problems at once)."""
    from fxtsym.laws.controllers import build_controller
    from fxtsym.sim import check_feasible

    t_final = scenario.sim.t_final if t_final is None else t_final
    problems = []
    for n in names():
        problems += [f"{n}: {p}" for p in check_feasible(build_controller(n, scenario), t_final, scenario.sim.dt)]
    if problems:
        raise config.ConfigError(problems)


def _stopped_summary(res, err) -> dict | None:
    if res is None or len(res) < 2:
        return None
    s = res.summary()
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

    t_final = sc.sim.t_final if args.t_final is None else args.t_final
    # every run's trajectory is held until the figures are drawn: the estimate counts them at once
    check_work(work_estimate(sc, "fxt-nn", t_final, sc.sim.dt, n_sub=4,
                             runs=len(_jobs(not args.no_variants)) + len(names()), concurrent=True),
               args.max_work, args.max_memory)
    out = writable_dir(args.out)  # before any work: a directory that cannot be written is refused now
    search = None
    if args.search:
        from fxtsym.reproduction import table2_search

        search = table2_search.run_search(out, workers=args.workers, limit=args.limit, quiet=args.quiet)
        table2_search.write_reports(out, search)
        print(f"wrote {out / 'table2_search.md'} and {out / 'table2_search.json'}")
    elif args.config is None and (out / "table2_search.json").is_file():
        try:  # a search of an earlier `reproduce --search` into the same directory: shown beside the defaults
            search = json.loads((out / "table2_search.json").read_text())
            search["best"]["params"]
        except (ValueError, KeyError, TypeError):
            print(f"fxtsym: warning: {out / 'table2_search.json'} is not a Table II search; ignored", file=sys.stderr)
            search = None
    if args.robustness:
        from fxtsym.reproduction import robustness

        path = robustness.run_robustness(out, workers=args.workers, limit=args.limit, quiet=args.quiet)
        print(f"wrote {path}")
    if args.no_defaults and (args.search or args.robustness):
        return 0
    reproduce(out, sc, t_final=args.t_final, variants=not args.no_variants, progress=not args.quiet,
              source=args.config, search=search)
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
    p.add_argument("--no-defaults", action="store_true",
                   help="with --search/--robustness: only the campaigns, not the default runs")
    p.add_argument("--workers", type=int, default=None, help="campaign processes (default: the core count)")
    p.add_argument("--limit", type=int, default=None, help="campaigns: only the first N runs (a smoke run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_work_options(p)
    p.set_defaults(func=_cmd)
