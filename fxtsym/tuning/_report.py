"""What ``fxtsym design`` writes: the designed scenario TOML, ``design.md``, ``design.json``, the Pareto plot."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from fxtsym._io import atomic_path, current_path, write_json, write_text
from fxtsym.config import TABLES, Scenario, odd_ratio

__all__ = ["scenario_toml", "write_outputs", "DESIGNED_TOML"]

#: file name of the designed scenario in ``--out``
DESIGNED_TOML = "designed.toml"


def _value(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            raise ValueError(f"cannot write the non-finite number {x} to a scenario file")
        return repr(x)
    if isinstance(x, str):
        return json.dumps(x)  # a JSON string is a TOML basic string
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in x) + "]"
    raise TypeError(f"cannot write {type(x).__name__} to a scenario file")


def scenario_toml(scenario: Scenario, header: str = "") -> str:
    """Every table of ``scenario`` as TOML text that :func:`fxtsym.config.load` reads back to the same scenario.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    header : str
        Comment lines at the top.

    Returns
    -------
    str
    """
    lines = [f"# {ln}" for ln in header.splitlines()] + [""]
    for name in TABLES:
        table = getattr(scenario, name)
        lines.append(f"[{name}]")
        for f in dataclasses.fields(table):
            val = getattr(table, f.name)
            if val is None:
                continue  # absent = the default None
            if name == "gains" and f.name == "q_c" and odd_ratio(val) is not None:
                fr = odd_ratio(val)
                lines.append(f'q_c = "{fr.numerator}/{fr.denominator}"')
                continue
            if name == "plant" and not table.urdf and f.name in ("urdf", "joints", "tip", "fixed", "limit_margin"):
                continue  # a planar arm's file stays as it was (the URDF keys at their defaults)
            if name == "plant" and f.name == "fixed":  # (joint, value) pairs: an inline table
                lines.append("fixed = {" + ", ".join(f"{json.dumps(k)} = {_value(v)}" for k, v in val) + "}")
                continue
            lines.append(f"{f.name} = {_value(val)}")
        lines.append("")
    return "\n".join(lines)


def _f(x, d=4) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        return "∞" if not math.isfinite(x) else f"{x:.{d}g}"
    return str(x)


def _plot(res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    pts = [p for p in res.pareto if p.get("feasible") and p.get("sim_ok")]
    if pts:
        ax.plot([p["T_bound"] for p in pts], [p["sim_max_abs_u"] for p in pts], "o-", label="min-effort design per T")
    its = [r for r in res.iterations if r.get("sim_ok")]
    if its:
        ax.plot([r["T_bound"] for r in its], [r["sim_max_abs_u"] for r in its], "s", mfc="none",
                label="outer iterations")
    u = res.targets.u_max
    ax.axhline(min(u) if isinstance(u, (list, tuple)) else (min(res.u_limits) if u == "urdf" else u),
               color="tab:red", ls="--", lw=1, label=f"U = {res.targets.u_text(res.scenario) if u != 'urdf' else 'urdf (smallest)'}")
    ax.axvline(res.targets.t_max, color="tab:gray", ls=":", lw=1, label=f"T = {res.targets.t_max:g} s")
    ax.set_xscale("log")
    ax.set_yscale("log")
    from matplotlib.ticker import FormatStrFormatter, NullFormatter

    # a sweep spans about a decade: the swept bounds as the x ticks, plain numbers, no crowded minor labels
    if pts:
        ax.set_xticks(sorted({p["T_bound"] for p in pts} | {res.targets.t_max}))
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FormatStrFormatter("%.3g"))
        axis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(f"certified {res.targets.bound} bound [s]")
    ax.set_ylabel("simulated max |u| [N]")
    ax.set_title(f"{res.targets.controller}: certified settling bound vs simulated effort", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def _markdown(res, tmax, toml_name: str, png: str | None) -> str:
    t, c, lp = res.targets, res.certified, res.loop
    L = []
    a = L.append
    a("# Gain design (`fxtsym design`)\n")
    a(f"Source: {res.source}. Controller {t.controller}, bound {t.bound}. Written by `fxtsym design`; do not edit.\n")
    a(f"**Verdict: {res.verdict}**" + ("" if not res.binding else " — what binds:") + "\n")
    for b in res.binding:
        a(f"* {b}")
    a("")
    a("## Targets and what the designed gains certify\n")
    a("| quantity | target | designed |\n|---|---|---|")
    a(f"| settling bound ({t.bound}) [s] | <= {t.t_max:g} | {_f(c['T_bound'], 6)} |")
    a(f"| T_max (Lemma 1, classical) [s] | | {_f(c['T_max'], 6)} |")
    a(f"| T_tight = T* [s] (T*/v = {_f(c['T_tight_v'], 6)}) | | {_f(c['T_tight'], 6)} |")
    a(f"| residual set V <= | | {_f(c['residual_V'], 6)} |")
    a(f"| implied abs z1_i bound [m] | <= E = {res.E:.4g} | {_f(c['z1_bound'], 6)} |")
    a(f"| simulated max abs u [N] | <= {t.u_text(res.scenario)} | {_f(lp.get('max_abs_u'), 5)} (per axis {lp.get('max_abs_u_per_axis')}) |")
    a(f"| simulated min margin [m] | > 0 | {_f(lp.get('min_margin'), 4)} |")
    a(f"| abs z1 <= E from t = [s] | | {_f(lp.get('t_settle_E'))} |")
    a(f"| abs z1 <= 1 mm from t = [s] | | {_f(lp.get('t_settle_1mm'))} |")
    a(f"| V1 + V2 in the residual set from t = [s] | | {_f(lp.get('t_V_residual'))} |")
    a(f"| final abs z1 [m] | | {_f(lp.get('z1_end'))} |")
    a("")
    a(f"`fxtsym tmax --config {toml_name}` on the written scenario: T_max = {_f(tmax['T_max'], 6)} s, "
      f"T_tight = {_f(tmax['T_tight'], 6)} s, residual V <= {_f(tmax['residual_V'], 6)}, model-based T_max = "
      f"{_f(tmax['model_based_T_max'], 6)} s ({'the row this design constrains' if t.controller == 'fxt' else 'not this law'}); "
      f"lambda_max(M_x) <= {res.lam_max_mx:.8g} (certified).\n")
    a(f"Exponents p_c = {c['p_c']:g}, q_c = {c['q_c']} (enumerated); v = {c['v']:.10g}. Gains: "
      + ", ".join(f"{k} = {v}" for k, v in dataclasses.asdict(res.scenario.gains).items()) + "\n")
    a("## Outer iterations (simulated max |u| fed back into the NLP)\n")
    a("| it | NLP | p_c | q_c | bound [s] | proxy u [N] | proxy bound [N] | sim max abs u [N] | margin [m] | 1 mm at [s] |")
    a("|---|---|---|---|---|---|---|---|---|---|")
    for r in res.iterations:
        pb = "—" if r["proxy_bound"] is None else str([round(x, 2) for x in r["proxy_bound"]])
        a(f"| {r['iteration']} | {r['nlp']} | {r['p_c']:g} | {r['q_c_ratio']} | {_f(r['T_bound'], 6)} | "
          f"{[round(x, 2) for x in r['proxy_u']]} | {pb} | {_f(r['sim_max_abs_u'], 5)} | {_f(r['min_margin'])} | "
          f"{_f(r['t_settle_1mm'])} |")
    a("")
    a("Active constraints at the optimum (non-zero IPOPT multipliers): " + ", ".join(res.analysis.get("active", []))
      + f". {res.analysis.get('nlp_solves')} NLP solves.\n")
    rl = res.analysis.get("residual_lower_bound")
    if rl:
        b = rl["best"]
        a("## Residual set: a lower bound over all gains\n")
        a("alpha <= 3^(1-p) lambda_5 and sigma >= m l k4 W_bar^(2p) give sigma/alpha >= C_A; beta <= lambda_6 and "
          "sigma >= m l k5 n1 W_bar^(2q) give sigma/beta >= C_B; neither depends on a gain, and 1/(1-v) > 1, so "
          "Omega >= min(C_A^(1/p), C_B^(1/q)).\n")
        a(f"Smallest over the {len(rl['all'])} admissible (p_c, q_c): |z1| bound >= {b['z1_lb']:.4g} m at p_c = "
          f"{b['p_c']:g}, q_c = {b['q_c']} (C_A = {b['C_A']:.4g}, C_B = {b['C_B']:.4g}); target E = {res.E:.4g} m.\n")
    if res.pareto:
        a("## Pareto sweep\n")
        a("| T target [s] | certified bound [s] | p_c | q_c | sim max abs u [N] | 1 mm at [s] |\n|---|---|---|---|---|---|")
        for p in res.pareto:
            if not p.get("feasible"):
                a(f"| {p['T_target']:.4g} | infeasible | | | | |")
                continue
            a(f"| {p['T_target']:.4g} | {_f(p['T_bound'], 6)} | {p['p_c']:g} | {p['q_c']} | "
              f"{_f(p['sim_max_abs_u'], 5)} | {_f(p['t_settle_1mm'])} |")
        a("")
        if png:
            a(f"![pareto]({png})\n")
    if res.notes:
        a("## Notes\n")
        for nt in res.notes:
            a(f"* {nt}")
        a("")
    a("## Method\n")
    a("Cost: the effort proxy log sum_i u_i(0)^2 (the law's feedback at the initial state, fxtsym.tuning._proxy) "
      "plus 1e-5 |log g - log g_ref|^2 towards the input gains. Constraints: the settling bound <= T, epigraph "
      "rows for every min of (s3_38)/(s3_19), k1 - I/2 > 0 by k1 = 1/2 + exp(y), the residual branch (NN law), "
      "the tightened proxy bounds of the outer iterations. IPOPT per (p_c, q_c); the float path of fxtsym.bounds "
      f"re-checks each solution. Wall time {res.wall_s:.1f} s.\n")
    return "\n".join(L) + "\n"


def write_outputs(res, out: Path) -> dict:
    """Write the designed TOML, ``design.md``, ``design.json`` and ``pareto.png`` into ``out``, atomically.

    The ``fxtsym tmax`` numbers in the report are those of :func:`fxtsym.bounds.compute` on the scenario read
    back from the written TOML.

    Parameters
    ----------
    res : DesignResult
    out : pathlib.Path
        An existing writable directory.

    Returns
    -------
    dict
        Paths by kind, and ``tmax``: the numbers ``fxtsym tmax`` prints for the written scenario.
    """
    from fxtsym.bounds import compute
    from fxtsym.config import load

    out = Path(out)
    toml = out / DESIGNED_TOML
    write_text(toml, scenario_toml(res.scenario, f"Designed by fxtsym design from {res.source}: verdict "
                                                 f"{res.verdict}.\nEvery table is written out; [gains] and "
                                                 "[bounds] v are the design."))
    back = load(current_path(toml))  # inside fxtsym design's report set the TOML is still staged
    if back != res.scenario:
        raise RuntimeError(f"{toml} does not read back to the designed scenario")
    r = compute(back, source=str(toml), envelope=False)
    tmax = {"T_max": r.T_max, "T_tight": r.T_tight, "residual_V": r.residual_V,
            "model_based_T_max": r.model_based["T_max"], "model_based_T_tight": r.model_based["T_tight"],
            "v": r.v, "certified": r.certified}
    png = None
    if res.pareto or res.iterations:
        png = out / "pareto.png"
        _plot(res, png)
    md = write_text(out / "design.md", _markdown(res, tmax, str(toml), png.name if png else None))
    js = write_json(out / "design.json", dict(res.to_json(), tmax_of_written_toml=tmax, toml=str(toml)))
    return {"toml": toml, "md": md, "json": js, "png": png, "tmax": tmax}
