"""Table II search: which setting of the paper's silences best reproduces Table II, and what no setting reaches.

The paper leaves unstated the NN adaptation gains, the traditional law's sigma-modification, the
control sampling, and what "dynamics known except F" means; it also prints an ambiguous theta table.
``fxtsym/data/campaigns/table2_search.toml`` makes each of these an axis of a campaign over the six
controllers; this module reads the campaign's records and reports

* the best setting per controller and the best *common* setting (one value of every axis for all six),
  ranked by the distance ``mean_i |log(rmse_i / paper_i)|`` to Table II (a run that stops is at infinity);
* under the common setting, whether each qualitative claim of Section IV holds;
* every Table II number that no searched setting reaches (our RMSE never as low as the paper's), with
  the lowest RMSE the searched space gives for the same law with the arm and F known exactly
  (``readings.model_based_known = "all"``), which a perfect NN approximation would at best match.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from fxtsym._io import write_json, write_text
from fxtsym.laws.registry import specs

__all__ = ["SPEC", "distance", "analyse", "write_reports", "run_search", "claims_of", "base_law"]

#: the shipped campaign spec
SPEC = Path(__file__).parent.parent / "data" / "campaigns" / "table2_search.toml"
#: IBLF and TVIBLF "perform similarly": relative RMSE difference at most this
SIMILAR = 0.1


def _published() -> tuple:
    """The registered controllers that have a published RMSE (the paper's Table II rows), in order."""
    return tuple(n for n, s in specs().items() if s.paper_rmse is not None)


def base_law(controller: str) -> str:
    """The model-based law of a controller (``"fxt-nn"`` -> ``"fxt"``).

    Parameters
    ----------
    controller : str

    Returns
    -------
    str
    """
    return controller[:-3] if controller.endswith("-nn") else controller


def distance(rec: dict) -> float:
    """``mean_i |log(rmse_i / paper_i)|`` of a run record (``inf`` for a run that did not finish).

    Parameters
    ----------
    rec : dict
        A ``runs.jsonl`` record.

    Returns
    -------
    float
    """
    paper = specs()[rec["controller"]].paper_rmse
    r = rec.get("rmse")
    if rec.get("status") != "ok" or not paper or not r or any(v is None or not v > 0 for v in r):
        return math.inf
    return sum(abs(math.log(v / p)) for v, p in zip(r, paper)) / len(paper)


def _key(params: dict) -> str:
    return json.dumps(params, sort_keys=True)


def claims_of(rmse: dict) -> dict:
    """The paper's qualitative claims of Section IV on one RMSE per controller and axis.

    Parameters
    ----------
    rmse : dict of str to list of float or None
        ``None`` (a run that stopped) counts as an infinite RMSE.

    Returns
    -------
    dict of str to bool
    """
    r = {c: [math.inf] * 2 if v is None else list(v) for c, v in rmse.items()}

    def lower(a, b):
        return all(x < y for x, y in zip(r[a], r[b]))

    out = {"fxt_best_without_nn": lower("fxt", "iblf") and lower("fxt", "tviblf"),
           "fxt_nn_best_with_nn": lower("fxt-nn", "iblf-nn") and lower("fxt-nn", "tviblf-nn")}
    for c in ("iblf", "tviblf", "fxt"):
        out[f"nn_improves_{c}"] = lower(c + "-nn", c)
    out["iblf_similar_to_tviblf"] = all(math.isfinite(x) and math.isfinite(y) and abs(x - y) <= SIMILAR * max(x, y)
                                        for x, y in zip(r["iblf"], r["tviblf"]))
    return out


def analyse(records: list) -> dict:
    """The search's findings from a campaign's records (see the module docstring).

    Parameters
    ----------
    records : list of dict
        The records of ``runs.jsonl`` (each with ``params``, ``controller``, ``status``, ``rmse``).

    Returns
    -------
    dict
        ``best`` (the common setting: ``params``, ``rmse`` per controller, ``distance``), ``best_per_controller``,
        ``ordering`` (claim -> bool under the common setting), ``unreachable``, ``settings`` (how many were
        searched), ``runs`` (by status).

    Raises
    ------
    ValueError
        If no setting has a record for every controller.
    """
    by = {}
    for rec in records:
        by.setdefault(_key(rec["params"]), {})[rec["controller"]] = rec
    complete = {k: v for k, v in by.items() if all(c in v for c in _published())}
    if not complete:
        raise ValueError("the records have no setting with a run of every controller "
                         f"({', '.join(_published())}): run the whole campaign (no --limit)")

    def total(recs):
        return sum(distance(recs[c]) for c in _published())

    kbest = min(complete, key=lambda k: (total(complete[k]), k))
    common = complete[kbest]
    rm = {c: (common[c]["rmse"] if common[c]["status"] == "ok" else None) for c in _published()}
    best_per = {}
    for c in _published():
        recs = [v[c] for v in by.values() if c in v]
        b = min(recs, key=lambda r: (distance(r), _key(r["params"])))
        best_per[c] = {"params": b["params"], "rmse": b.get("rmse") if b["status"] == "ok" else None,
                       "distance": _finite(distance(b)), "status": b["status"]}
    unreachable = []
    for c in _published():
        paper = specs()[c].paper_rmse
        ok = [r for r in records if r["controller"] == c and r["status"] == "ok" and r.get("rmse")]
        known = [r for r in records if r["controller"] == base_law(c) and r["status"] == "ok" and r.get("rmse")
                 and r["params"].get("readings.model_based_known") == "all"]
        for i, p in enumerate(paper):
            low = min((r["rmse"][i] for r in ok), default=None)
            if low is not None and low <= p:
                continue
            lb = min((r["rmse"][i] for r in known), default=None)
            how = ("the lowest RMSE of the model-based law " + base_law(c) + " with M, C, G and F known exactly "
                   "(readings.model_based_known = 'all'), Table I's q(0) and x(0) = [0, 0], over the searched "
                   "settings; a perfect NN approximation of the unknown dynamics would at best match it "
                   "(an estimate over the searched space, not a proof)") if lb is not None else \
                "no run of the law with the dynamics known exactly in the records: no bound computed"
            unreachable.append({"controller": c, "axis": i + 1, "paper": p, "best_searched": low,
                                "lower_bound": lb, "how": how})
    counts = {}
    for r in records:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return {"best": {"params": common[_published()[0]]["params"], "rmse": rm,
                     "distance": _finite(total(common) / len(_published()))},
            "best_per_controller": best_per, "ordering": claims_of(rm), "unreachable": unreachable,
            "settings": len(by), "runs": counts}


def _finite(x):
    return x if x is None or math.isfinite(x) else None


_CLAIM_TEXT = {
    "fxt_best_without_nn": "FxTTVIBLF has lower RMSE than IBLF and TVIBLF (model-based)",
    "fxt_nn_best_with_nn": "FxTTVIBLF+NN has lower RMSE than IBLF+NN and TVIBLF+NN",
    "nn_improves_iblf": "the NN improves IBLF",
    "nn_improves_tviblf": "the NN improves TVIBLF",
    "nn_improves_fxt": "the NN improves FxTTVIBLF",
    "iblf_similar_to_tviblf": f"IBLF and TVIBLF perform similarly (within {SIMILAR:.0%})",
}


def _md(a: dict, source: str) -> str:
    from fxtsym.reproduction import plots

    def cell(v):
        return "stopped" if v is None else ", ".join(f"{x:.3g}" for x in v)

    L = ["# Table II search", "", "Generated by `fxtsym reproduce --search`; do not edit by hand.", "",
         f"Campaign: `{source}` — {a['settings']} settings of the paper's silences × "
         f"{len(_published())} controllers; runs by outcome: "
         + ", ".join(f"{k} {v}" for k, v in sorted(a["runs"].items())) + ".", "",
         "Distance to Table II: mean over the axes of |log(ours / paper)| (0 = the paper's numbers; a run that "
         "stops is at infinity).", "", "## Best common setting", "",
         "| parameter | value |", "|---|---|"]
    L += [f"| `{k}` | `{v}` |" for k, v in a["best"]["params"].items()]
    if a["best"]["distance"] is not None:
        L += ["", f"Mean distance {a['best']['distance']:.3g}."]
    L += ["", "| controller | RMSE (ours) | Table II |", "|---|---|---|"]
    for c in _published():
        L.append(f"| {plots.label(c)} | {cell(a['best']['rmse'][c])} | {cell(specs()[c].paper_rmse)} |")
    L += ["", "### The paper's claims under the common setting", "", "| claim | holds? |", "|---|---|"]
    L += [f"| {_CLAIM_TEXT[k]} | {'yes' if v else '**no**'} |" for k, v in a["ordering"].items()]
    L += ["", "## Best setting per controller", "", "| controller | distance | RMSE | setting |", "|---|---|---|---|"]
    for c, b in a["best_per_controller"].items():
        d = "∞" if b["distance"] is None else f"{b['distance']:.3g}"
        L.append(f"| {plots.label(c)} | {d} | {cell(b['rmse'])} | "
                 + ", ".join(f"`{k}={v}`" for k, v in b["params"].items()) + " |")
    L += ["", "## Table II numbers no searched setting reaches", ""]
    if not a["unreachable"]:
        L.append("Every number of Table II is reached (our RMSE as low as the paper's) by some setting.")
    else:
        L += ["| controller | axis | paper | lowest searched | lower bound (†) |", "|---|---|---|---|---|"]
        for u in a["unreachable"]:
            lb = "—" if u["lower_bound"] is None else f"{u['lower_bound']:.3g} ({base_law(u['controller'])}, F known)"
            low = "—" if u["best_searched"] is None else f"{u['best_searched']:.3g}"
            L.append(f"| {plots.label(u['controller'])} | {u['axis']} | {u['paper']:.3g} | {low} | {lb} |")
        hows = sorted({u["how"].replace(base_law(u["controller"]), "<law>") for u in a["unreachable"]})
        L += [""] + [f"† {h}" for h in hows]
    return "\n".join(L) + "\n"


def write_reports(out, analysis: dict, source: str = "fxtsym/data/campaigns/table2_search.toml") -> tuple:
    """Write ``table2_search.md`` and ``table2_search.json`` into ``out``.

    Parameters
    ----------
    out : str or pathlib.Path
        Output directory.
    analysis : dict
        From :func:`analyse`.
    source : str
        The campaign spec, named in the report.

    Returns
    -------
    tuple of pathlib.Path
    """
    out = Path(out)
    return (write_text(out / "table2_search.md", _md(analysis, source)),
            write_json(out / "table2_search.json", analysis))


def run_search(out, *, workers: int | None = None, limit: int | None = None, quiet: bool = False,
               spec_path=None) -> dict:
    """Run (or resume) the Table II campaign into ``out/campaigns/table2_search`` and analyse it.

    Parameters
    ----------
    out : str or pathlib.Path
        The reports directory.
    workers : int, optional
        Pool processes (default the core count).
    limit : int, optional
        Only the first ``limit`` runs (a smoke run; the analysis then needs a complete setting).
    quiet : bool
        No progress bar.
    spec_path : str or pathlib.Path, optional
        Another spec (default :data:`SPEC`).

    Returns
    -------
    dict
        :func:`analyse` of the records.
    """
    from fxtsym.campaign import run_or_resume

    res = run_or_resume(spec_path or SPEC, Path(out) / "campaigns" / "table2_search", workers=workers, limit=limit,
                        quiet=quiet)
    return analyse(res.records)
