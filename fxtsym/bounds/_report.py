"""The report of ``fxtsym tmax``: the summary table, Markdown, JSON and the sensitivity plot (atomic writes)."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from fxtsym._io import atomic_path, write_json, write_text
from fxtsym.bounds._constants import tmax_classical

__all__ = ["table_rows", "format_table", "write_report", "write_result_json"]


def _f(x, d=4) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        if math.isnan(x):  # a number voided because an inequality it rests on does not hold (see the notes)
            return "—"
        if not math.isfinite(x):
            return "∞"
        if x == 0:
            return "0"
        return f"{x:.{d}g}"
    return str(x)


def table_rows(res) -> list:
    """``(quantity, where, value)`` rows of the summary table.

    Parameters
    ----------
    res : TmaxResult
        :func:`fxtsym.bounds.compute`.

    Returns
    -------
    list of tuple
        ``(quantity, formula or reading, value)``; quantities that rest on a sampled (not certified)
        ``lambda_max(M_x)`` say so.
    """
    L = res.lam
    ns = "" if res.certified or res.lam_max_Mx.unbounded else " [NOT CERTIFIED: sampled lambda_max(M_x)]"
    bc = res.barrier
    cu = "" if bc is None or bc.c_up == 1.0 else (
        f" c_up^(-p), c_up = {bc.c_up:g}" if bc.c_up is not None else " [NO BOUND: barrier breaks Lemma 2 type]")
    cq = "" if not cu else cu.replace("^(-p)", "^(-q)")
    rows = [("lambda_1", "s3_1111: n^(1-p) min theta1_i" + cu, L["1"]),
            ("lambda_2", "s3_1111: min theta2_i" + cq, L["2"]),
            ("lambda_3", "s3_17: min k2_i n^(1-p) / lambda_max(M_x)^p" + ns, L["3"]),
            ("lambda_4", "s3_17: min k3_i / lambda_max(M_x)^q" + ns, L["4"]),
            ("lambda_5", "s3_31: 2^p k4 l^(1-p) n^(1-p)", L["5"]),
            ("lambda_6", "s3_31: 2^q k5 n2", L["6"]),
            ("n_1", f"Lemma 3 at exponent {res.lemma3['exponent_used']:.6g}", res.n1),
            ("n_2", f"Lemma 3 at exponent {res.lemma3['exponent_used']:.6g}", res.n2),
            ("alpha", "s3_38: 3^(1-p) min(l1, l3, l5)", res.alpha),
            ("beta", "s3_38: min(l2, l4, l6)", res.beta),
            ("sigma", f"s3_28, |w_ij| <= {res.settings.W_bar:g}", res.sigma),
            ("sigma_total", f"sigma + 1/2 ||eps_bar||^2, eps_bar = {list(res.settings.eps_bar)}", res.sigma_total),
            ("v", res.v_choice, res.v),
            ("T_max [s]", "Lemma1: 1/(alpha v (p-1)) + 1/(beta v (1-q))" + ns, res.T_max),
            ("T_tight [s]", "Gamma(m)Gamma(1-m)/((p-q) alpha^m beta^(1-m))", res.T_tight),
            ("residual set", "V <= min{(s/(a(1-v)))^(1/p), (s/(b(1-v)))^(1/q)}, s = sigma_total", res.residual_V),
            ("abs z1_i bound [m]", _z1_label(res), res.z1_bound if res.z1_bound is not None else math.nan),
            ("lambda_max(M_x)", _mx_label(res.lam_max_Mx), res.lam_max_Mx.estimate),
            ("v_1 (model-based)", "s3_19: 2^(1-p) min(l1, l3)", res.model_based["v1"]),
            ("v_2 (model-based)", "s3_19: min(l2, l4)", res.model_based["v2"]),
            ("T_max model-based [s]", "Lemma1 with v1, v2, sigma = 0, v = 1", res.model_based["T_max"]),
            ("T_tight model-based [s]", "", res.model_based["T_tight"])]
    return rows


def _z1_label(res) -> str:
    bc = res.barrier
    if bc is None or bc.c_low == 0.5:
        return "sqrt(2 Omega) (V >= V_1 >= 1/2 z1^2)"
    if bc.c_low is None:
        return "NO BOUND: the barrier breaks V1 >= c_low z1^2"
    return f"sqrt(Omega/c_low), V1 >= c_low z1^2, c_low = {bc.c_low:g}"


def _barrier_section(res, a) -> None:
    """The barrier's inequalities (:mod:`fxtsym.bounds._barrier`) as a report section."""
    bc = res.barrier
    if bc is None:
        return
    a("## The barrier's inequalities\n")
    a(f"Barrier: {bc.barrier}. Constraint set: {bc.domain}. Each inequality the proof takes from the paper's "
      "barrier is a claim of this barrier; its constant is computed for it (module `fxtsym.bounds._barrier`), "
      "checked on an independent seeded sample, and certified by `fxtsym verify --certify --only "
      "design.barrier.lemma2_upper design.barrier.quadratic_lower`.\n")
    a("| inequality | used for | paper's constant | this barrier's | check | how |\n|---|---|---|---|---|---|")
    for q in (bc.upper, bc.lower):
        val = f"**{q.constant:g}**" if q.constant is not None else f"**none**: {q.reason}"
        chk = q.check.get("status", "")
        if q.check.get("samples"):
            chk += f" ({q.check['samples']} samples)"
        a(f"| {q.statement} | {q.used_for} | {q.paper_constant:g} | {val.replace('|', '/')} | {chk} | "
          f"{q.how.replace('|', '/')} |")
    a("")


def _state(mb) -> str:
    if mb.unbounded:
        return "unbounded"
    if mb.certified:
        return f"<= {mb.value:.6g} (certified)"
    return f"{_f(mb.sampled, 6)} (sampled maximum, not certified)"


def _mx_label(mb) -> str:
    if mb.unbounded:
        return "unbounded"
    return "certified upper bound" if mb.certified else "SAMPLED maximum, not certified (not a bound)"


def format_table(res) -> str:
    """The summary table as plain text (what ``fxtsym tmax`` prints).

    Parameters
    ----------
    res : TmaxResult

    Returns
    -------
    str
    """
    rows = table_rows(res)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = [f"{'quantity':<{w0}}  {'formula / reading':<{w1}}  value", "-" * (w0 + w1 + 16)]
    lines += [f"{a:<{w0}}  {b:<{w1}}  {_f(c, 6)}" for a, b, c in rows]
    if res.limiting.get("most_sensitive_gain"):
        lines.append(f"alpha limited by {res.limiting['alpha']}, beta by {res.limiting['beta']}; "
                     f"raise {res.limiting['most_sensitive_gain']} to cut T_max most "
                     f"(model-based: {res.limiting['most_sensitive_gain_model_based']})")
    for nt in res.notes:
        lines.append("note: " + nt)
    return "\n".join(lines)


def _plot_sensitivity(res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, key, title in ((axes[0], "model_free", f"FxTTVIBLF+NN (Theorem 2), v = {res.v:g}"),
                           (axes[1], "model_based", "FxTTVIBLF model-based (Theorem 1), v = 1")):
        rows = [r for r in res.sens.get(key, []) if r["kind"] in ("log", "log (whole vector)",
                                                                   "log (does not enter lambda_1..lambda_6)")]
        names = [r["gain"] for r in rows]
        gain = [-r["dT"] for r in rows]
        y = np.arange(len(rows))
        pos = [max(gv, 0.0) for gv in gain]
        floor = min([gv for gv in pos if gv > 0], default=1.0) * 1e-2
        ax.barh(y, [gv if gv > 0 else floor for gv in pos],
                color=["tab:blue" if gv > 0 else "lightgray" for gv in pos])
        for yi, gv in zip(y, gain):
            ax.text(floor, yi, " 0" if gv <= 0 else "", va="center", fontsize=7)
        ax.set_xscale("log")
        ax.set_yticks(y)
        ax.set_yticklabels(names, fontsize=8)
        ax.invert_yaxis()
        ax.set_xlabel("-dT_max / d log(gain)  [s per e-fold increase]")
        ax.set_title(title, fontsize=9)
        ax.grid(True, axis="x", which="both", alpha=0.3)
    fig.suptitle("Sensitivity of Lemma 1's T_max to the gains (right derivative, active branch of each min)",
                 fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def write_report(res, path) -> Path:
    """``reports/tmax.md`` with the table, the sensitivity plot (``<stem>_sensitivity.png`` beside it) and the
    comparison with the closed loop, each written atomically.

    Parameters
    ----------
    res : TmaxResult
    path : str or pathlib.Path
        The Markdown file.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    png = path.with_name(f"{path.stem}_sensitivity.png")  # one plot per report: two reports never share it
    finite = math.isfinite(res.T_max)
    if finite:
        _plot_sensitivity(res, png)
    L = []
    a = L.append
    a("# Fixed-time bounds from the gains (`fxtsym tmax`)\n")
    a(f"Source: {res.source}. p_c = {res.p:g}, q_c = {res.q:.6g}, n = {res.n} axes ({res.joints}-link arm), "
      f"l = {res.nodes} nodes per axis. Written by `fxtsym tmax`; do not edit.\n")
    if not res.certified and not res.lam_max_Mx.unbounded:
        a("**lambda_max(M_x) is sampled, not certified: the values that depend on it are estimates, not bounds.**\n")
    a("| quantity | formula / reading | value |\n|---|---|---|")
    for q_, w, v in table_rows(res):
        a(f"| {q_} | {w.replace('|', chr(92) + '|')} | {_f(v, 6)} |")
    a("")
    a("## lambda_max(M_x) and the workspace\n")
    box, lm, jm = res.lam_max_Mx_box, res.lam_max_Mx, res.lam_max_M
    a(f"* Constrained box ({res.settings.box} over the run): **{_state(box)}**"
      + (f" — {box.reason}. There lambda_3 = lambda_4 = 0 and T_max = ∞." if box.unbounded else
         f" — {box.method}." if not box.certified else "."))
    if lm.unbounded:
        a(f"* Chosen workspace: unbounded — {lm.reason}.")
    elif lm.certified:
        a(f"* Chosen workspace: lambda_max(M_x) <= **{lm.value:.8g}** (certified; attained value {lm.lower:.8g}). "
          f"Method: {lm.method}.")
    else:
        a(f"* Chosen workspace: **sampled, not certified**: the largest lambda_max(M_x) found is {lm.sampled:.8g}; "
          f"it is NOT a bound ({lm.reason}), and neither are lambda_3, lambda_4, alpha, beta, T_max computed "
          f"from it. Method: {lm.method}.")
    if res.joints == 2:
        a("* Closed form (SymPy, checked at run time): the eigenvalues of M_x are m2 and "
          "m2 + m1 / sin²(q2), sin²q2 = 1 − c², c = (|x|² − l1² − l2²)/(2 l1 l2); unbounded exactly at det J = 0"
          + (f"; its maximum on the workspace, {res.closed_form_value:.10g}, lies between the attained value and "
             "the certified bound." if res.closed_form_value is not None else "."))
    a(f"* The paper prints the joint-space lambda_max(M) in (s3_16)/(s3_17): over all q it is {_state(jm)} "
      f"(kg m²); with it lambda_3 = {_f(res.lam_printed_M['3'])}, lambda_4 = {_f(res.lam_printed_M['4'])} — "
      "not the constants of V_2 = ½ z2ᵀ M_x z2 (different units, Lemma 8 must use M_x).")
    env = res.envelope
    if env.get("r_min") is not None:
        a(f"* Default annulus justification: |x_r(t)| ∈ [{env['r_min']:.4g}, {env['r_max']:.4g}] m over the run "
          f"({env['method']}), |x(0)| = {env['r_x0']:.4g} m; annulus [{res.settings.r_min}, {res.settings.r_max}] m"
          f" {'contains both' if env.get('inside_annulus') else 'does NOT contain both'}.")
    a("")
    a("## Lemma 3 constants, sigma and the residual set\n")
    l3 = res.lemma3
    a(f"* Printed (at q_c = {l3['printed']['exponent']:.6g}): n1 = {l3['printed']['n1']:.6g}, "
      f"n2 = {l3['printed']['n2']:.6g}. As (s3_25) applies it (at 2q_c − 1 = {l3['applied']['exponent']:.6g}): "
      f"n1 = {l3['applied']['n1']:.6g}, n2 = {l3['applied']['n2']:.6g}. Used: {res.settings.lemma3_exponent}.")
    a(f"* sigma (s3_28) = n l (k4 W̄^(2p) + k5 n1 W̄^(2q)) = {res.sigma:.6g} with the assumed W̄ = "
      f"{res.settings.W_bar:g}; (s3_37) needs sigma + ½||ε̄||² = {res.sigma_total:.6g} (the paper drops ½||ε̄||²).")
    bc = res.barrier
    if bc is None or bc.c_low == 0.5:
        z1_text = (f"since V >= V_1 >= ½ z1_i², |z1_i| <= "
                   f"{_f(res.z1_bound if res.z1_bound is not None else math.inf, 6)} m")
    elif bc.c_low is None:
        z1_text = f"no |z1_i| bound: the barrier breaks {bc.lower.statement} ({bc.lower.reason})"
    else:
        z1_text = (f"since V >= V_1 >= c_low z1_i² with this barrier's c_low = {bc.c_low:g}, |z1_i| <= "
                   f"{_f(res.z1_bound if res.z1_bound is not None else math.inf, 6)} m")
    a(f"* Residual set at v = {res.v:g}: V <= {_f(res.residual_V, 6)} (with the printed sigma alone: "
      f"{_f(res.residual_V_printed_sigma, 6)}); {z1_text}.")
    a("")
    _barrier_section(res, a)
    a("## T_max as a function of v\n")
    a("T_max falls like 1/v while the residual set grows like (1 − v)^(−1/p) or (1 − v)^(−1/q): with sigma > 0 "
      "the v that minimises "
      "T_max is v → 1 with an unbounded residual set, so v is a choice (`--v`, or `[bounds] residual_max`).\n")
    a("| v | T_max [s] | residual set (V <=) |\n|---|---|---|")
    for row in res.v_curve:
        a(f"| {row['v']:g} | {_f(row['T_max'], 6)} | {_f(row['residual_V'], 6)} |")
    a("")
    a("## Classical vs tight settling time\n")
    if finite:
        a(f"Lemma 1 (v = 1): {tmax_classical(res.alpha, res.beta, res.p, res.q, 1.0):.6g} s; least upper bound "
          f"T* = {res.T_tight:.6g} s (ratio {tmax_classical(res.alpha, res.beta, res.p, res.q, 1.0) / res.T_tight:.4g}). "
          f"At v = {res.v:g} the same argument gives T*/v = {res.T_tight / res.v:.6g} s vs T_max = {res.T_max:.6g} s. "
          f"Model-based: T_max = {_f(res.model_based['T_max'], 6)} s, T* = {_f(res.model_based['T_tight'], 6)} s.\n")
    elif math.isnan(res.T_max):
        a(f"No T_max, no T*: {res.limiting.get('reason', '')}.\n")
    else:
        a("T_max = T* = ∞ (alpha = 0).\n")
    a("## What limits alpha and beta, and which gain to raise\n")
    lim = res.limiting
    if finite:
        a(f"alpha is limited by {', '.join(lim['alpha'])}, beta by {', '.join(lim['beta'])} "
          f"(model-based v1 by {', '.join(lim['v1'])}, v2 by {', '.join(lim['v2'])}); the dominant term of "
          f"T_max is the {lim['dominant_term']} one. Raise **{lim['most_sensitive_gain']}** to cut T_max most "
          f"(model-based: **{lim['most_sensitive_gain_model_based']}**).\n")
        a(f"![sensitivity]({png.name})\n")
        for key, title in (("model_free", "Model-free (alpha, beta)"), ("model_based", "Model-based (v1, v2)")):
            a(f"**{title}** — active branches: {res.sens[key][0]['active']}\n")
            a("| gain | value | dT_max/d(log g or value) [s] | kind |\n|---|---|---|---|")
            for r in res.sens[key]:
                a(f"| {r['gain']} | {r['value'] if not isinstance(r['value'], float) else _f(r['value'], 6)} | "
                  f"{_f(float(r['dT']), 5)} | {r['kind']} |")
            a("")
        a("Ties (equal per-axis values, e.g. theta2 = (0.01, 0.01)) make raising one component alone ineffective "
          "(right derivative 0); the whole-vector rows show the effect of raising all components together.\n")
    else:
        a(lim.get("reason", "") + "\n")
    a("## Comparison with the closed loop\n")
    sim = res.simulation
    if sim is None:
        a("Not run (`--no-sim` or `[bounds] simulate = false`).\n")
    elif not sim.get("available"):
        a(f"{sim['reason']}.\n")
    else:
        a("| controller | V(0) | residual set | V1+V2 enters | enters and stays | V1+V2+V3(W=0) enters and stays "
          "| max abs z1 <= | enters and stays | V < 1e-4 V(0) at | T_max | abs x range | lambda_max(M_x) there "
          "| T_max there |")
        a("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        modes = []
        for r in sim["runs"]:
            modes.append(f"{r['controller']}: {r['mode']}")
            if "error" in r:
                err = " ".join(r["error"].split())[:240].replace("|", "/")
                a(f"| {r['controller']} | run failed: {err} | | | | | | | | | | | |")
                continue
            rr = r.get("radius_range")
            a(f"| {r['controller']} | {_f(r['V0'])} | V <= {_f(r['residual_V'])} | {_f(r['t_enter'])} | "
              f"{_f(r['t_enter_and_stay'])} | {_f(r.get('t_enter_and_stay_V1_V2_V3'))} | "
              f"{_f(r.get('z1_level'))} m | {_f(r.get('t_z1_enter_and_stay'))} | {_f(r['t_V_below_0.0001_V0'])} | "
              f"{_f(r['T_max'])} | {'—' if rr is None else f'{rr[0]:.3g}–{rr[1]:.3g} m'} | "
              f"{_f(r.get('lambda_max_Mx_visited'))} | {_f(r.get('T_max_visited'))} |")
        a("")
        for m_ in modes:
            a(f"* {m_.replace('|', '/')}")
        out_ = [r for r in sim["runs"] if r.get("inside_annulus") is False]
        if out_:
            a("\n**The closed loop leaves the annulus** the bound was computed for ("
              + ", ".join(f"{r['controller']}: min |x| = {r['radius_range'][0]:.3g} m" for r in out_)
              + "): lambda_3, lambda_4 above do not cover these runs; the last two columns are the certified "
                "lambda_max(M_x) and T_max over the radii actually visited.")
        a("\nTimes in s. The model-based residual set is {0} (sigma = 0), which a floating-point run never enters; "
          "its z1 column uses 1 mm instead. fxtsym.sim's V3 takes the ideal weights as 0, unlike the W̄ of sigma. "
          "The bound needs lambda_max(M_x) on the visited set: the abs x range column shows whether the run "
          "stayed in the annulus.\n")
    if res.notes:
        a("## Notes\n")
        for nt in res.notes:
            a(f"* {nt}")
        a("")
    # a number that is not finite reads "n/a", never "nan" (inf stays: an unbounded T_max is a result)
    return write_text(path, re.sub(r"(?<![\w.])[-+]?nan(?!\w)", "n/a", "\n".join(L) + "\n"))


def write_result_json(res, path) -> Path:
    """The numbers of :meth:`TmaxResult.to_json` as strict JSON (no NaN or Infinity), atomically.

    Parameters
    ----------
    res : TmaxResult
    path : str or pathlib.Path

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_json(path, res.to_json())
