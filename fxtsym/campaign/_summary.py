"""``summary.md`` and the figures of a campaign, from its records.

The score that ranks runs is the sum of the per-axis RMSE of ``x - x_r`` over the whole run
(``rmse_after`` is beside it in the tables); only ``ok`` runs are ranked or enter the quantiles.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fxtsym._io import atomic_path, write_text

__all__ = ["write_summary", "score", "QUANTILES"]

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def score(rec: dict) -> float:
    """Sum of the per-axis RMSE of a record (``nan`` if it has none).

    Parameters
    ----------
    rec : dict

    Returns
    -------
    float
    """
    r = rec.get("rmse")
    if not r or any(v is None for v in r):
        return math.nan
    return float(sum(r))


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _metric_rows(recs: list) -> list:
    """(name, values) of the scalar metrics of ``recs`` (per-axis RMSEs split into their axes)."""
    m = max((len(r.get("rmse") or []) for r in recs), default=0)
    rows = [("score (sum rmse)", [score(r) for r in recs])]
    for key in ("rmse", "rmse_after"):
        for i in range(m):
            rows.append((f"{key}[{i + 1}]", [(r.get(key) or [None] * m)[i] for r in recs]))
    for key in ("min_margin_law", "min_margin_scenario", "max_abs_u", "settling_time", "min_W"):
        rows.append((key, [r.get(key) for r in recs]))
    return rows


def _finite(vals) -> np.ndarray:
    a = np.array([v for v in vals if v is not None], dtype=float)
    return a[np.isfinite(a)]


def summary_text(spec, records: list) -> str:
    """The Markdown of ``summary.md``.

    Parameters
    ----------
    spec : CampaignSpec
    records : list of dict

    Returns
    -------
    str
    """
    from fxtsym import __version__
    from fxtsym.campaign._design import run_count
    from fxtsym.campaign._execute import STATUSES

    lines = [f"# Campaign `{spec.name}`", "",
             f"Spec `{spec.source or '(inline)'}`, hash `{spec.hash[:16]}`, fxtsym {__version__}: "
             f"{len(records)} of {run_count(spec)} runs recorded. "
             f"Axes: {', '.join(a.path for a in spec.axes) or 'none'}; "
             f"Monte Carlo: {spec.seeds} seed(s){' of ' + ', '.join(d.path for d in spec.draws) if spec.draws else ''}.",
             "", "## Outcomes", "",
             "| controller | " + " | ".join(STATUSES) + " | left the constraint set |",
             "|---|" + "---:|" * (len(STATUSES) + 1)]
    for c in spec.controllers:
        rc = [r for r in records if r["controller"] == c]
        if not rc:
            continue
        cnt = [sum(r["status"] == s for r in rc) for s in STATUSES]
        left = sum(bool(r.get("left_constraints")) for r in rc)
        lines.append(f"| {c} | " + " | ".join(map(str, cnt)) + f" | {left} |")
    lines += ["", "## Metrics of the `ok` runs", "",
              "| controller | metric | n | min | " + " | ".join(f"q{int(q * 100):02d}" for q in QUANTILES)
              + " | max |", "|---|---|---:|" + "---:|" * (len(QUANTILES) + 2)]
    for c in spec.controllers:
        ok = [r for r in records if r["controller"] == c and r["status"] == "ok"]
        for name, vals in _metric_rows(ok):
            a = _finite(vals)
            if a.size:
                qs = np.quantile(a, QUANTILES)
                lines.append(f"| {c} | {name} | {a.size} | {_fmt(float(a.min()))} | "
                             + " | ".join(_fmt(float(q)) for q in qs) + f" | {_fmt(float(a.max()))} |")
    lines += ["", "## Best runs (smallest score per controller)", "",
              "| controller | run | score | rmse | rmse_after | min_margin_law | params |", "|---|---:|---:|---|---|---:|---|"]
    for c in spec.controllers:
        ok = sorted((r for r in records if r["controller"] == c and r["status"] == "ok"
                     and math.isfinite(score(r))), key=score)
        for r in ok[:3]:
            params = ", ".join(f"{k}={_fmt(v)}" for k, v in r["params"].items()) or "(base)"
            lines.append(f"| {c} | {r['index']} | {_fmt(score(r))} | {_fmt(r['rmse'])} | {_fmt(r['rmse_after'])} | "
                         f"{_fmt(r.get('min_margin_law'))} | {params} |")
    bad = [r for r in records if r["status"] != "ok"]
    if bad:
        lines += ["", "## Runs that did not finish (first 10)", ""]
        for r in bad[:10]:
            lines.append(f"- run {r['index']} ({r['controller']}, seed {r['seed']}): **{r['status']}**: "
                         f"{(r.get('message') or '').splitlines()[0][:300] if r.get('message') else ''}")
    return "\n".join(lines) + "\n"


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    return path


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def write_figures(d: Path, spec, records: list) -> list:
    """Metric distributions, margin histograms, parameter-metric scatter, a heat map for 2-D grids.

    Parameters
    ----------
    d : pathlib.Path
    spec : CampaignSpec
    records : list of dict

    Returns
    -------
    list of pathlib.Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = []
    ctrls = [c for c in spec.controllers if any(r["controller"] == c for r in records)]
    ok = {c: [r for r in records if r["controller"] == c and r["status"] == "ok"] for c in ctrls}
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, (key, f) in zip(axs, (("score = sum of per-axis RMSE [m]", score),
                                  ("max |u|", lambda r: r.get("max_abs_u")))):
        data = [_finite([f(r) for r in ok[c]]) for c in ctrls]
        keep = [(c, a) for c, a in zip(ctrls, data) if a.size]
        if keep:
            ax.boxplot([a for _, a in keep], tick_labels=[c for c, _ in keep])
        ax.set_title(key)
        ax.tick_params(axis="x", rotation=30)
    fig.suptitle(f"{spec.name}: metric distributions of the ok runs")
    out.append(_save(fig, d / "distributions.png"))
    plt.close(fig)

    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, key in zip(axs, ("min_margin_law", "min_margin_scenario")):
        for c in ctrls:
            a = _finite([r.get(key) for r in records if r["controller"] == c])
            if a.size:
                ax.hist(a, bins=min(30, max(5, a.size // 3)), alpha=0.5, label=c)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_title(f"{key} [m] (all runs)")
        ax.legend(fontsize=7)
    out.append(_save(fig, d / "margins.png"))
    plt.close(fig)

    flat = [_flat(r["params"]) for r in records]
    paths = [p for p in dict.fromkeys(k for f in flat for k in f)
             if not p.endswith(".seed") and all(_numeric(f.get(p)) for f in flat if p in f)][:6]
    if paths:
        nc = min(3, len(paths))
        nr = -(-len(paths) // nc)
        fig, axs = plt.subplots(nr, nc, figsize=(3.8 * nc, 3.2 * nr), squeeze=False)
        for ax in axs.flat[len(paths):]:
            ax.set_visible(False)
        for ax, p in zip(axs.flat, paths):
            for c in ctrls:
                pts = [(f[p], score(r)) for r, f in zip(records, flat)
                       if r["controller"] == c and r["status"] == "ok" and p in f]
                if pts:
                    x, y = zip(*pts)
                    ax.scatter(x, y, s=10, label=c)
            ax.set_xlabel(p)
            ax.set_ylabel("score [m]")
        axs[0][0].legend(fontsize=7)
        fig.tight_layout()
        out.append(_save(fig, d / "scatter.png"))
        plt.close(fig)

    grid = spec.grid_axes
    if len(grid) == 2:
        (a, b) = grid
        va, vb = [repr(v) for v in a.values], [repr(v) for v in b.values]
        fig, axs = plt.subplots(1, len(ctrls), figsize=(4.2 * len(ctrls), 3.6), squeeze=False)
        for ax, c in zip(axs[0], ctrls):
            z = np.full((len(vb), len(va)), np.nan)
            for i, x in enumerate(va):
                for j, y in enumerate(vb):
                    s = _finite([score(r) for r in ok[c] if repr(_tuple(r["params"].get(a.path))) == x
                                 and repr(_tuple(r["params"].get(b.path))) == y])
                    if s.size:
                        z[j, i] = np.median(s)
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
            ax.set_xticks(range(len(va)), [_fmt(_untuple(v)) for v in a.values], rotation=45, fontsize=7)
            ax.set_yticks(range(len(vb)), [_fmt(_untuple(v)) for v in b.values], fontsize=7)
            ax.set_xlabel(a.path)
            ax.set_ylabel(b.path)
            ax.set_title(f"{c}: median score")
            fig.colorbar(im, ax=ax)
        fig.tight_layout()
        out.append(_save(fig, d / "heatmap.png"))
        plt.close(fig)
    return out


def _flat(params: dict) -> dict:
    """``params`` with each vector of numbers split into its entries (``path[i]``), for the scatter plots."""
    out = {}
    for k, v in params.items():
        if isinstance(v, list) and v and all(_numeric(x) for x in v):
            out.update({f"{k}[{i}]": x for i, x in enumerate(v)} if len(v) > 1 else {k: v[0]})
        else:
            out[k] = v
    return out


def _tuple(v):
    return tuple(_tuple(e) for e in v) if isinstance(v, list) else v


def _untuple(v):
    return list(v) if isinstance(v, tuple) else v


def write_summary(d, spec, records: list, figures: bool = True) -> list:
    """Write ``summary.md`` (and the figures) into ``d``.

    Parameters
    ----------
    d : str or pathlib.Path
    spec : CampaignSpec
    records : list of dict
    figures : bool

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    d = Path(d)
    out = [write_text(d / "summary.md", summary_text(spec, records))]
    if figures and records:
        out += write_figures(d, spec, records)
    return out
