"""The claims verifier: every formula of the paper checked against an independent computation.

A :class:`Claim` holds a formula *as printed* (its LaTeX, verbatim, and a SymPy
transcription, not corrected) and a check that compares it with an
independent computation. Checks take the printed object as an argument, so a
test can hand in a mutated formula and watch the claim turn to ``fail``.

The claims themselves live in :mod:`fxtsym.claims` (one module per topic,
each claim registered by ``@claim`` beside its check); this module provides
the machinery, and imports no claim: statuses,
results, seeded samplers of the paper's domains, the comparison helpers and
the Markdown/JSON report.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
import sympy as sp

from fxtsym._io import write_text

__all__ = [
    "STATUSES", "Claim", "Result", "Context", "UnknownClaimError",
    "lambdify", "sample_blf", "compare", "inequality", "symbolic_zero", "result_from_compare",
    "evaluate", "ill_conditioned", "run", "count_errors", "write_markdown", "write_json", "mutations",
    "DESIGN_PREFIX",
]

STATUSES = ("pass", "fail", "conditional", "unchecked")

#: method of the Result recorded for a check that raised instead of completing
ERROR_METHOD = "error"


class UnknownClaimError(KeyError):
    """An id passed to ``--only`` names no claim."""

    def __str__(self):
        return self.args[0]


@dataclass
class Result:
    """Outcome of one claim's check (one row of ``reports/derivations.md``).

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    method : str
        How it was checked (``symbolic``, ``sampled N``, ``quadrature``, ...).
    max_abs_error, max_rel_error : float or None
        Worst mismatch between printed and independent computation.
    counterexample : dict or None
        The sample point of the worst mismatch / violation.
    condition : str or None
        For ``conditional``: the extra condition under which it holds (itself checked).
    corrected : str or None
        For ``fail``: the corrected formula where derived.
    note : str
        Anything else worth knowing.
    """

    status: str
    method: str
    max_abs_error: float | None = None
    max_rel_error: float | None = None
    counterexample: dict | None = None
    condition: str | None = None
    corrected: str | None = None
    note: str = ""

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")


@dataclass
class Context:
    """What a check may use: sample count, a seeded generator and the scenario.

    Parameters
    ----------
    samples : int, optional
        Samples per numeric check (at least 10).
    seed : int, optional
        Seed of :attr:`rng`.
    scenario : fxtsym.config.Scenario, optional
        The scenario the design claims (:mod:`fxtsym.claims.design`) check; ``None`` is the
        paper's (:func:`fxtsym.config.paper_scenario`). The paper's claims ignore it.

    Raises
    ------
    ValueError
        If ``samples`` is not an integer >= 10.
    """

    samples: int = 100_000
    """Samples per numeric check."""
    seed: int = 0
    """Seed of the generator."""
    scenario: Any = None
    """The scenario of the design claims (``None``: the paper's)."""
    rng: np.random.Generator = field(init=False)
    """``numpy.random.default_rng(seed)``, fresh for each claim."""

    def __post_init__(self):
        if not (isinstance(self.samples, int) and self.samples >= 10):
            raise ValueError(f"samples must be an integer >= 10, got {self.samples!r}")
        self.rng = np.random.default_rng(self.seed)


@dataclass(frozen=True)
class Claim:
    """One checkable formula of the paper.

    Attributes
    ----------
    id : str
        The paper's ``\\label`` (``s3_7``), ``label.part`` for one of several
        formulas under a label (``s3_111.rho``), or a documented id (``sec4.M``).
    section : str
        Where it is printed (``II-A``, ``III``, ``IV``, ``Table I``).
    latex : str
        The formula as printed, copied from the LaTeX source.
    printed : object
        Its transcription (SymPy expression, matrix, tuple, number), uncorrected.
    check : callable
        ``check(printed, ctx) -> Result``.
    summary : str
        One line saying what is claimed.
    """

    id: str
    section: str
    latex: str
    printed: Any
    check: Callable[[Any, Context], Result]
    summary: str = ""

    def run(self, ctx: Context, printed: Any = None) -> Result:
        """Run the check on the printed formula, or on ``printed`` (e.g. a mutation).

        Parameters
        ----------
        ctx : Context
            Sample count and seeded generator.
        printed : object, optional
            Checked in place of :attr:`printed` (a planted error, a corrected form).

        Returns
        -------
        Result
        """
        return self.check(self.printed if printed is None else printed, ctx)


# --------------------------------------------------------------------------- numerics

def lambdify(args: Sequence[sp.Symbol], expr) -> Callable:
    """Vectorised NumPy function of a SymPy expression (broadcasts constants).

    Parameters
    ----------
    args : sequence of sympy.Symbol
        Arguments, in call order.
    expr : sympy.Expr
        The expression.

    Returns
    -------
    callable
        ``f(*arrays) -> numpy.ndarray`` of the broadcast shape of the arguments.
    """
    f = sp.lambdify(list(args), expr, modules=[{"log1p": np.log1p}, "numpy"])

    def wrapped(*vals):
        out = f(*vals)
        return np.broadcast_to(np.asarray(out, dtype=float), np.broadcast(*vals).shape) if vals else out

    return wrapped


def sample_blf(ctx: Context, n: int | None = None, *, k_range=(0.05, 2.0)) -> dict:
    """Seeded samples of the TVIBLF domain ``k_c > 0, |x_r| < k_c, |eta1| < k_c``.

    ``min(n/4, 1500)`` points are pushed towards the boundary (``|eta1| -> k_c``
    geometrically, down to ``1e-9 k_c`` away) and as many towards ``z1 = 0``
    (``|z1|`` log-uniform in ``[1e-10, 1e-2] k_c``); the rest is uniform.

    Parameters
    ----------
    ctx : Context
        Sample count and seeded generator.
    n : int, optional
        Number of draws (default ``ctx.samples``); points outside the domain are dropped.
    k_range : tuple of float, optional
        Range of ``k_c``.

    Returns
    -------
    dict
        Arrays ``z1, x_r, k_c, eta1`` and the rates ``dx_r, dk_c`` (uniform in ``[-1, 1]``).
    """
    n = ctx.samples if n is None else n
    rng = ctx.rng
    k = rng.uniform(*k_range, n)
    xr = rng.uniform(-0.98, 0.98, n) * k
    eta = rng.uniform(-1, 1, n) * k
    q = min(n // 4, 1500)
    gap = 10.0 ** rng.uniform(-9, -1, q)
    eta[:q] = np.sign(rng.uniform(-1, 1, q)) * k[:q] * (1 - gap)
    z = eta - xr
    zz = 10.0 ** rng.uniform(-10, -2, q) * np.sign(rng.uniform(-1, 1, q)) * k[q:2 * q]
    z[q:2 * q] = zz
    eta = z + xr
    ok = np.abs(eta) < k
    z, xr, k, eta = z[ok], xr[ok], k[ok], eta[ok]
    return {"z1": z, "x_r": xr, "k_c": k, "eta1": eta,
            "dx_r": rng.uniform(-1, 1, z.size), "dk_c": rng.uniform(-1, 1, z.size)}


def _point(samples: Mapping[str, np.ndarray], i: int) -> dict:
    return {k: float(np.asarray(v).reshape(-1)[i]) if np.asarray(v).size > 1 else float(np.asarray(v))
            for k, v in samples.items()}


@dataclass
class Comparison:
    """Worst mismatch of ``a`` against reference ``b`` over samples."""

    max_abs: float
    max_rel: float
    worst: dict
    finite: bool


def compare(a: np.ndarray, b: np.ndarray, samples: Mapping[str, np.ndarray], *, scale=None) -> Comparison:
    """Elementwise mismatch; relative error is ``|a - b| / max(|b|, scale)``.

    Non-finite values of ``a`` where ``b`` is finite count as infinite error.

    Parameters
    ----------
    a : array_like
        Printed values.
    b : array_like
        Reference values (non-finite entries are skipped).
    samples : mapping
        The sample arrays (the worst point is reported from them).
    scale : array_like, optional
        Floor of the denominator of the relative error.

    Returns
    -------
    Comparison
    """
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    err = np.abs(a - b)
    err = np.where(np.isfinite(b) & ~np.isfinite(a), np.inf, err)
    err = np.where(~np.isfinite(b), 0.0, err)
    denom = np.abs(b) if scale is None else np.maximum(np.abs(b), np.abs(scale))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(err == 0, 0.0, err / np.where(denom > 0, denom, np.inf))
    rel = np.where(np.isnan(rel), np.inf, rel)
    i = int(np.argmax(rel)) if rel.size else 0
    worst = _point(samples, i) if rel.size else {}
    if rel.size:
        worst.update({"printed": float(a.reshape(-1)[i]), "reference": float(b.reshape(-1)[i])})
    return Comparison(float(err.max()) if err.size else 0.0, float(rel.max()) if rel.size else 0.0,
                      worst, bool(np.all(np.isfinite(a[np.isfinite(b)]))))


def result_from_compare(c: Comparison, method: str, *, rtol: float = 1e-8, corrected: str | None = None,
                        note: str = "", fail_note: str = "") -> Result:
    """``pass`` if ``c.max_rel <= rtol``, else ``fail`` with the worst point as counterexample.

    Parameters
    ----------
    c : Comparison
        Outcome of :func:`compare` or :func:`inequality`.
    method : str
        How it was checked.
    rtol : float, optional
        Largest relative error that passes.
    corrected : str, optional
        Corrected formula, reported on failure.
    note : str, optional
        Note of the result.
    fail_note : str, optional
        Note on failure (default ``note``).

    Returns
    -------
    Result
    """
    ok = c.max_rel <= rtol and c.finite
    return Result("pass" if ok else "fail", method, c.max_abs, c.max_rel,
                  None if ok else c.worst, None, None if ok else corrected,
                  note if ok else (fail_note or note))


def inequality(lhs: np.ndarray, rhs: np.ndarray, samples: Mapping[str, np.ndarray], *,
               rtol: float = 1e-9, atol: float = 1e-12) -> Comparison:
    """Check ``lhs <= rhs`` (up to rounding); ``max_abs`` is the worst violation ``lhs - rhs``.

    ``max_rel`` is the worst violation relative to ``|lhs| + |rhs|``; it is
    ``<= rtol`` when the inequality holds up to rounding.

    Parameters
    ----------
    lhs, rhs : array_like
        The two sides, per sample.
    samples : mapping
        The sample arrays (the worst point is reported from them).
    rtol : float, optional
        Unused here; the caller compares ``max_rel`` with it (kept for a uniform signature).
    atol : float, optional
        Added to the scale ``|lhs| + |rhs|``.

    Returns
    -------
    Comparison
    """
    lhs, rhs = np.broadcast_arrays(np.asarray(lhs, float), np.asarray(rhs, float))
    viol = lhs - rhs
    scale = np.abs(lhs) + np.abs(rhs) + atol
    rel = np.where(np.isfinite(viol), viol / scale, np.inf)
    i = int(np.argmax(rel)) if rel.size else 0
    worst = _point(samples, i) if rel.size else {}
    if rel.size:
        worst.update({"lhs": float(lhs.reshape(-1)[i]), "rhs": float(rhs.reshape(-1)[i])})
    return Comparison(float(max(viol.max(), 0.0)) if viol.size else 0.0,
                      float(max(rel.max(), 0.0)) if rel.size else 0.0, worst, bool(np.all(np.isfinite(viol))))


def symbolic_zero(expr, *, simplify: bool = True) -> bool | None:
    """Whether ``expr`` is identically zero, by expansion and then ``sympy.simplify``.

    Parameters
    ----------
    expr : sympy.Expr or sympy.Matrix
        The expression.
    simplify : bool, optional
        Try ``sympy.simplify`` when expansion does not give 0.

    Returns
    -------
    bool or None
        ``True`` if it simplifies to 0, ``False`` if to a non-zero number, else ``None``.
    """
    e = sp.expand(sp.sympify(expr))
    if e == 0:
        return True
    if simplify:
        e = sp.simplify(e)
        if e == 0:
            return True
    if isinstance(e, sp.MatrixBase):
        return True if all(x == 0 for x in e) else None
    return False if e.is_number and e != 0 else None


# --------------------------------------------------------------------------- mutations

def mutations(expr: sp.Expr) -> dict:
    """Planted errors of a transcribed formula: a flipped sign, a changed exponent, a factor of 2.

    Parameters
    ----------
    expr : sympy.Expr
        The transcription.

    Returns
    -------
    dict
        ``name -> mutated expression`` (only mutations that change ``expr``).
    """
    expr = sp.sympify(expr)
    out = {}
    terms = sp.Add.make_args(expr)
    if len(terms) > 1:
        out["sign"] = expr - 2 * terms[-1]
    else:
        out["sign"] = -expr
    pows = sorted((p for p in expr.atoms(sp.Pow) if p.exp.is_number), key=sp.default_sort_key)
    if pows:
        p = pows[-1]
        out["exponent"] = expr.xreplace({p: sp.Pow(p.base, p.exp + 1)})
    out["factor2"] = 2 * expr
    return {k: v for k, v in out.items() if _differs(v, expr)}


def _differs(a, b, tries: int = 8) -> bool:
    """Cheap test that ``a != b`` as functions: evaluate at random points (``simplify`` takes seconds)."""
    syms = sorted((a - b).free_symbols, key=str)
    rng = np.random.default_rng(1234)
    for _ in range(tries):
        vals = {s: sp.Float(rng.uniform(0.1, 0.9)) for s in syms}
        try:
            d = complex(sp.N((a - b).subs(vals), 30))
        except (TypeError, ValueError, ZeroDivisionError):
            continue
        if np.isfinite(d) and abs(d) > 1e-20:
            return True
    return sp.simplify(a - b) != 0


# --------------------------------------------------------------------------- run + report

def run(claims: Iterable[Claim], *, samples: int = 100_000, seed: int = 0,
        only: Sequence[str] | None = None, progress: Callable | None = None, scenario: Any = None) -> list:
    """Run claims, each with a fresh seeded :class:`Context`.

    A failing claim never raises; a check that raises is reported with status
    ``unchecked``, method ``"error"`` and the exception text in the note, and
    counted by :func:`count_errors`.

    Parameters
    ----------
    claims : iterable of Claim
        The catalogue (e.g. :func:`fxtsym.claims.all_claims`).
    samples : int, optional
        Samples per numeric check.
    seed : int, optional
        Seed of every claim's generator.
    only : sequence of str, optional
        Ids to run: an id, a label (``s3_111`` runs ``s3_111.rho``, ``s3_111.omega``) or a
        prefix (``s3`` runs ``s3_*``).
    progress : callable, optional
        Called as ``progress(claim, result)`` after each claim.
    scenario : fxtsym.config.Scenario, optional
        Handed to every :class:`Context` (the design claims check it); ``None``: the paper's.

    Returns
    -------
    list of tuple
        ``(claim, result, seconds)`` per claim run, in catalogue order.

    Raises
    ------
    UnknownClaimError
        If ``only`` names an id (or prefix) that matches no claim -- before running anything.
    ValueError
        If ``samples`` or ``seed`` is invalid (see :class:`Context`).
    """
    claims = list(claims)
    Context(samples, seed)  # validates the arguments before any work
    if only:
        ids = [c.id for c in claims]
        def match(i, o):  # an id, a label's parts (s3_111 -> s3_111.rho) or a prefix (s3 -> s3_5)
            return i == o or i.startswith(o + ".") or i.startswith(o + "_")

        unknown = [o for o in only if not any(match(i, o) for i in ids)]
        if unknown:
            raise UnknownClaimError(f"unknown claim id(s): {', '.join(unknown)}; known ids: {', '.join(ids)}")
        claims = [c for c in claims if any(match(c.id, o) for o in only)]
    out = []
    for c in claims:
        ctx = Context(samples, seed, scenario)
        t0 = time.perf_counter()
        try:
            res = c.run(ctx)
        except Exception as exc:  # a check that cannot run is reported, not hidden
            res = Result("unchecked", ERROR_METHOD, note=f"check raised {type(exc).__name__}: {exc}")
        out.append((c, res, time.perf_counter() - t0))
        if progress:
            progress(c, res)
    return out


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


def _split(results) -> tuple:
    paper = [r for r in results if not r[0].id.startswith(DESIGN_PREFIX)]
    design = [r for r in results if r[0].id.startswith(DESIGN_PREFIX)]
    return paper, design


def _counts(results) -> str:
    counts = {s: sum(1 for _, r, _ in results if r.status == s) for s in STATUSES}
    return f"{len(results)} claims: " + ", ".join(f"{counts[s]} {s}" for s in STATUSES)


def _table(results) -> list:
    lines = [
        "| id | section | printed | status | method | max abs err | max rel err | counterexample | "
        "condition / corrected | note |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c, r, _ in results:
        cond = r.condition or ""
        if r.corrected:
            cond = (cond + "; " if cond else "") + "corrected: " + r.corrected
        lines.append("| " + " | ".join(_cell(x) for x in (
            f"`{c.id}`", c.section, f"`{' '.join(c.latex.split())}`", f"**{r.status}**", r.method,
            _fmt(r.max_abs_error), _fmt(r.max_rel_error), _fmt(r.counterexample), cond, r.note)) + " |")
    return lines


def write_markdown(results, path: Path, *, samples: int, seed: int, wall: float, scenario: str | None = None) -> None:
    """Write the Markdown report (``reports/derivations.md``): one row per claim.

    The paper's claims come first; the design claims (ids starting with :data:`DESIGN_PREFIX`)
    follow in their own section, headed by the scenario they checked.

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
    """
    paper, design = _split(results)
    config = f" --config {scenario}" if scenario else ""
    lines = [
        "# Claims of the paper, checked",
        "",
        "Generated by `fxtsym verify "
        f"--samples {samples} --seed {seed}{config}`; do not edit by hand.",
        "",
        f"The paper's {_counts(paper)}" + (f"; the scenario's design {_counts(design)}" if design else "")
        + f". Wall time {wall:.1f} s.",
        "",
        "Statuses: **pass** — agrees with an independent computation; **fail** — disagrees "
        "(worst counterexample and mismatch shown, corrected form where derived); **conditional** — "
        "holds only under the stated, checked, condition; **unchecked** — with the reason.",
        "",
    ]
    if paper or not design:
        lines += _table(paper)
    if design:
        lines += [
            "",
            f"## Design claims of {'`' + scenario + '`' if scenario else 'the paper scenario'}",
            "",
            "What the scenario's own design must satisfy, checked on it (its barrier, symmetric or "
            "asymmetric; its stabilising function; its arm), independently of the paper's printed "
            "formulas above.",
            "",
            *_table(design),
        ]
    write_text(path, "\n".join(lines) + "\n")


def _jsonable(x):
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    return x


def write_json(results, path: Path, *, scenario: str | None = None) -> None:
    """Write ``{"claims": [...], "design": [...], "scenario": ...}``, one row per claim.

    ``claims`` holds the paper's claims, ``design`` the design claims (ids starting with
    :data:`DESIGN_PREFIX`); each row is ``{"id", "status", "method", "max_abs_error", ...}``.

    Parameters
    ----------
    results : list of tuple
        Output of :func:`run`.
    path : path-like
        Where to write (atomically: a temporary file, then ``os.replace``).
    scenario : str, optional
        The scenario file the design claims checked (``None``: the paper's scenario).
    """
    def rows(part):
        return [_jsonable({"id": c.id, **asdict(r), "seconds": round(dt, 4)}) for c, r, dt in part]

    paper, design = _split(results)
    doc = {"claims": rows(paper), "design": rows(design), "scenario": scenario or "paper"}
    write_text(path, json.dumps(doc, indent=2) + "\n")


def evaluate(expr, args: Sequence[sp.Symbol], samples: Mapping[str, np.ndarray], *,
             precise=None, dps: int = 40) -> np.ndarray:
    """Evaluate a SymPy expression on samples: NumPy in float64, and with mpmath at
    ``dps`` digits on the points where ``precise`` (a boolean mask) is true --
    the ill-conditioned ones (near ``z1 = 0`` or the boundary), where a
    removable singularity or a cancelling logarithm would make float64 the
    error source instead of the formula.

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    args : sequence of sympy.Symbol
        Its arguments; their names are keys of ``samples``.
    samples : mapping
        Arrays of samples.
    precise : numpy.ndarray of bool, optional
        Points re-evaluated with mpmath.
    dps : int, optional
        mpmath digits.

    Returns
    -------
    numpy.ndarray
        Values per sample (NaN where mpmath gives a complex or no value).
    """
    import mpmath

    vals = [np.asarray(samples[str(a)], float) for a in args]
    with np.errstate(all="ignore"):
        out = np.array(lambdify(args, expr)(*vals), dtype=float, copy=True)
    if precise is not None and np.any(precise):
        f = sp.lambdify(list(args), expr, modules=[{"log1p": mpmath.log1p}, "mpmath"])
        idx = np.flatnonzero(np.broadcast_to(precise, out.shape))
        with mpmath.workdps(dps):
            for i in idx:
                try:
                    y = f(*[mpmath.mpf(float(v.flat[i] if v.size > 1 else v.reshape(-1)[0])) for v in vals])
                    # a complex value (log of a negative number in a planted error) is not a real result
                    out.flat[i] = float(y) if not isinstance(y, mpmath.mpc) or y.imag == 0 else np.nan
                except (ZeroDivisionError, ValueError, TypeError):
                    out.flat[i] = np.nan
    return out


def ill_conditioned(samples: Mapping[str, np.ndarray], *, z_rel: float = 1e-3, gap_rel: float = 1e-4,
                    limit: int = 8000) -> np.ndarray:
    """Mask of TVIBLF samples near ``z1 = 0`` or the boundary.

    Parameters
    ----------
    samples : mapping
        TVIBLF samples (:func:`sample_blf`).
    z_rel : float, optional
        ``|z1| < z_rel k_c`` counts as near ``z1 = 0``.
    gap_rel : float, optional
        ``k_c - |eta1| < gap_rel k_c`` counts as near the boundary.
    limit : int, optional
        At most this many points are marked (the rest is excluded by the caller).

    Returns
    -------
    numpy.ndarray of bool
    """
    z, k, eta = samples["z1"], samples["k_c"], samples["eta1"]
    m = (np.abs(z) < z_rel * k) | (k - np.abs(eta) < gap_rel * k)
    idx = np.flatnonzero(m)
    if idx.size > limit:
        m = np.zeros_like(m)
        m[idx[:limit]] = True
    return m
