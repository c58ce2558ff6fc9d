"""The verifier's reports: ``reports/derivations.md`` (:func:`write_markdown`) and its JSON twin
(:func:`write_json`), both written atomically; the plugins' claims first (the paper's, when it is the only
plugin with claims: the report reads as before plugins existed; with claims from several plugins, each
row names its plugin), the design claims of the scenario (ids starting with :data:`DESIGN_PREFIX`) in their
own section.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

from fxtsym._io import write_text
from fxtsym.verify._claim import ERROR_METHOD, STATUSES


def count_errors(results) -> int:
    """Number of checks that raised instead of completing.

    Parameters
    ----------
    results : list of tuple
        Output of :func:`run`.

    Returns
    -------
    int
    """
    return sum(1 for _, r, _ in results if r.status == "unchecked" and r.method == ERROR_METHOD)


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        if math.isinf(x):
            return "inf"
        return f"{x:.3g}"
    if isinstance(x, dict):
        return ", ".join(f"{k}={_fmt(v)}" for k, v in x.items())
    return str(x)


def _cell(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


#: id prefix of the design claims (:mod:`fxtsym.claims.design`), reported in their own section
DESIGN_PREFIX = "design."


#: the plugin column's text for a claim registered by code outside any plugin
IN_CODE = "(registered in code)"


def _split(results) -> tuple:
    paper = [r for r in results if not r[0].id.startswith(DESIGN_PREFIX)]
    design = [r for r in results if r[0].id.startswith(DESIGN_PREFIX)]
    return paper, design


def _sources(results) -> list:
    """The plugins the claims come from, in catalogue order (``""``: registered by code)."""
    out = []
    for c, _, _ in results:
        p = getattr(c, "plugin", "")
        if p not in out:
            out.append(p)
    return out


def _counts(results) -> str:
    counts = {s: sum(1 for _, r, _ in results if r.status == s) for s in STATUSES}
    return f"{len(results)} claims: " + ", ".join(f"{counts[s]} {s}" for s in STATUSES)


def _cert_cell(cert) -> str:
    if cert is None:
        return ""
    parts = [f"**{cert['status']}** ({cert['method']}"]
    if cert.get("proven_fraction") is not None and cert["method"] != "symbolic":
        parts.append(f"; {cert['proven_fraction']:.6g} of the volume proven, {cert['boxes']} boxes, depth "
                     f"{cert['max_depth']}, {cert['seconds']:.1f} s")
    parts.append(")")
    if cert.get("counterexample"):
        parts.append(f" counterexample: {_fmt(cert['counterexample'])}")
    if cert.get("domain"):
        parts.append(f" domain: {cert['domain']}")
    if cert.get("note"):
        parts.append(f" — {cert['note']}")
    return "".join(parts)


def _table(results, certificates=None, *, plugin_column: bool = False) -> list:
    head = ("| id | section | printed | status | method | max abs err | max rel err | counterexample | "
            "condition / corrected | note |")
    rule = "|---|---|---|---|---|---|---|---|---|---|"
    if plugin_column:  # claims from several plugins: say where each comes from
        head, rule = "| id | plugin" + head[len("| id"):], rule + "---|"
    if certificates is not None:
        head, rule = head + " certificate |", rule + "---|"
    lines = [head, rule]
    for c, r, _ in results:
        cond = r.condition or ""
        if r.corrected:
            cond = (cond + "; " if cond else "") + "corrected: " + r.corrected
        cells = [f"`{c.id}`", c.section, f"`{' '.join(c.latex.split())}`", f"**{r.status}**", r.method,
                 _fmt(r.max_abs_error), _fmt(r.max_rel_error), _fmt(r.counterexample), cond, r.note]
        if plugin_column:
            cells.insert(1, f"`{c.plugin}`" if c.plugin else IN_CODE)
        if certificates is not None:
            cells.append(_cert_cell(certificates.get(c.id)))
        lines.append("| " + " | ".join(_cell(x) for x in cells) + " |")
    return lines


def _installed(name: str) -> bool:
    """Whether plugin ``name`` came in through an entry point (an installed plugin: the paper's)."""
    from fxtsym import plugins

    return any(p.name == name and p.origin.startswith("entry point") for p in plugins.loaded())


def _headline(paper) -> tuple:
    """``(title, summary, several)`` of the report on the plugins' claims ``paper``.

    One installed plugin (the paper alone): the paper's report, as before plugins existed; one plugin named
    on the command line or by a scenario: that plugin's; several: the plugins', counted per plugin (and
    ``several``: the table gets a plugin column); none: the design claims alone.
    """
    sources = _sources(paper)
    if len(sources) > 1:
        per = ", ".join(f"`{s}` {sum(1 for c, _, _ in paper if c.plugin == s)}" if s else
                        f"{IN_CODE} {sum(1 for c, _, _ in paper if not c.plugin)}" for s in sources)
        return "# Claims of the plugins, checked", f"The plugins' {_counts(paper)} (by plugin: {per})", True
    if sources and _installed(sources[0]):
        return "# Claims of the paper, checked", f"The paper's {_counts(paper)}", False
    if sources and sources[0]:
        return f"# Claims of plugin `{sources[0]}`, checked", f"Plugin `{sources[0]}`'s {_counts(paper)}", False
    if sources:
        return "# Claims registered in code, checked", f"Registered in code: {_counts(paper)}", False
    return ("# Design claims of the scenario, checked",
            "No loaded plugin registers claims (installed plugins are off with FXTSYM_ENTRY_POINTS=0; "
            "`--plugin` adds one)", False)


def write_markdown(results, path: Path, *, samples: int, seed: int, wall: float, scenario: str | None = None,
                   certificates: dict | None = None, plugins=()) -> None:
    """Write the Markdown report (``reports/derivations.md``): one row per claim.

    The plugins' claims come first; the design claims (ids starting with :data:`DESIGN_PREFIX`)
    follow in their own section, headed by the scenario they checked. When the plugins' claims come from
    more than one plugin, the header counts them per plugin and the table has a ``plugin`` column; from
    the installed plugin alone (the paper), the report is the paper's; from one other plugin, that
    plugin's; from none, it says so.

    Parameters
    ----------
    results : list of tuple
        Output of :func:`run`.
    path : path-like
        Where to write (atomically: a temporary file, then ``os.replace``).
    samples : int
        Samples per numeric check (printed in the header).
    seed : int
        Seed (printed in the header).
    wall : float
        Wall time of the run [s].
    scenario : str, optional
        The scenario file the design claims checked (``None``: the paper's scenario).
    certificates : dict, optional
        ``claim id -> certificate`` (``fxtsym verify --certify``): adds a ``certificate`` column.
    plugins : sequence of str, optional
        The ``--plugin`` values of the run, repeated in the report's command line.
    """
    paper, design = _split(results)
    config = "".join(f" --plugin {p}" for p in plugins) + (f" --config {scenario}" if scenario else "")
    if certificates is not None:
        config += " --certify"
    title, summary, several = _headline(paper)
    lines = [
        title,
        "",
        "Generated by `fxtsym verify "
        f"--samples {samples} --seed {seed}{config}`; do not edit by hand.",
        "",
        summary + (f"; the scenario's design {_counts(design)}" if design else "") + f". Wall time {wall:.1f} s.",
        "",
        "Statuses: **pass** — agrees with an independent computation; **fail** — disagrees "
        "(worst counterexample and mismatch shown, corrected form where derived); **conditional** — "
        "holds only under the stated, checked, condition; **unchecked** — with the reason.",
        "",
    ]
    if certificates is not None:
        from fxtsym.certify import CERT_STATUSES

        cc = {s: sum(1 for x in certificates.values() if x["status"] == s) for s in CERT_STATUSES}
        lines += [
            "Certificates (interval branch and bound in arb ball arithmetic on each claim's stated domain): "
            + ", ".join(f"{n} {s}" for s, n in cc.items()) + ". **certified** — proven on the whole stated "
            "domain (or symbolically); **refuted** — a counterexample confirmed in ball arithmetic; **partial** — "
            "the proven share of the domain's volume; **not-applicable** — no inequality or identity over a "
            "domain; **no-domain** — the claim states no certification domain.",
            "",
        ]
    if paper or not design:
        lines += _table(paper, certificates, plugin_column=several)
    if design:
        lines += [
            "",
            f"## Design claims of {'`' + scenario + '`' if scenario else 'the paper scenario'}",
            "",
            "What the scenario's own design must satisfy, checked on it (its barrier, symmetric or "
            "asymmetric; its stabilising function; its arm), independently of the paper's printed "
            "formulas above." if paper else
            "What the scenario's own design must satisfy, checked on it (its barrier, symmetric or "
            "asymmetric; its stabilising function; its arm).",
            "",
            *_table(design, certificates),
        ]
    write_text(path, "\n".join(lines) + "\n")


def _jsonable(x):
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


def write_json(results, path: Path, *, scenario: str | None = None, certificates: dict | None = None) -> None:
    """Write ``{"claims": [...], "design": [...], "scenario": ...}``, one row per claim.

    ``claims`` holds the plugins' claims, ``design`` the design claims (ids starting with
    :data:`DESIGN_PREFIX`); each row is ``{"id", "status", "method", "max_abs_error", ...}``, and, when the
    plugins' claims come from more than one plugin, ``"plugin"`` (its name, ``""`` for code outside any
    plugin).

    Parameters
    ----------
    results : list of tuple
        Output of :func:`run`.
    path : path-like
        Where to write (atomically: a temporary file, then ``os.replace``).
    scenario : str, optional
        The scenario file the design claims checked (``None``: the paper's scenario).
    certificates : dict, optional
        ``claim id -> certificate``: each row gets ``"certificate": {"status", "method", "domain",
        "boxes", "max_depth", "proven_fraction", "counterexample", "seconds", ...}``.
    """
    paper, design = _split(results)
    several = len(_sources(paper)) > 1

    def rows(part, with_plugin=False):
        out = []
        for c, r, dt in part:
            row = {"id": c.id, **({"plugin": c.plugin} if with_plugin else {}), **asdict(r), "seconds": round(dt, 4)}
            if certificates is not None:
                row["certificate"] = certificates.get(c.id)
            out.append(_jsonable(row))
        return out

    doc = {"claims": rows(paper, several), "design": rows(design), "scenario": scenario or "paper"}
    write_text(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")
