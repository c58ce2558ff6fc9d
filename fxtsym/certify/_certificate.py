"""A claim's certificate: its spec's problems proven by branch and bound (or its symbolic proof kept),
sampler failures re-evaluated in arb, and the JSON-ready record the verifier reports.

Statuses (:data:`CERT_STATUSES`): ``certified`` (every problem proven on its whole stated domain, or a
symbolic proof), ``refuted`` (a counterexample confirmed in ball arithmetic), ``partial`` (the proven
share of the volume and the unproven boxes), ``not-applicable`` (the claim is no inequality or identity
over a domain, with the reason) and ``no-domain`` (the claim states no certification domain: named, and
counted).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import sympy as sp
from flint import arb

from fxtsym.certify._arb import Unsupported, compile_arb
from fxtsym.certify._bnb import Outcome, prove
from fxtsym.certify._domains import Problem

__all__ = ["CERT_STATUSES", "NotApplicable", "certify_claim", "confirm_point", "homogeneity_degree",
           "symbolic_zero_on"]

CERT_STATUSES = ("certified", "refuted", "partial", "not-applicable", "no-domain")


@dataclass(frozen=True)
class NotApplicable:
    """A claim on which interval branch and bound does not apply.

    Parameters
    ----------
    reason : str
        Why (shown in the report).
    """

    reason: str
    """Why branch and bound does not apply."""


def homogeneity_degree(expr, syms: Sequence[sp.Symbol]):
    """The degree ``d`` with ``expr(l x) = l^d expr(x)`` for ``l > 0``, proven symbolically, or ``None``.

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    syms : sequence of sympy.Symbol
        The scaled variables.

    Returns
    -------
    sympy.Rational or None
    """
    lam = sp.Symbol("lambda_h", positive=True)
    e = sp.sympify(expr)
    scaled = e.xreplace({s: lam * s for s in syms})
    pts = [{s: sp.Rational(3 + i, 7 + 2 * i) for i, s in enumerate(sorted(e.free_symbols, key=str))},
           {s: sp.Rational(5 + 2 * i, 3 + i) for i, s in enumerate(sorted(e.free_symbols, key=str))}]
    d = None
    for p in pts:
        try:
            a = complex(sp.N(e.xreplace(p), 30))
            b = complex(sp.N(scaled.xreplace({**p, lam: 2}), 30))
        except (TypeError, ValueError):
            return None
        if a == 0 or b == 0 or a.imag or b.imag or (a.real > 0) != (b.real > 0):
            continue
        d = sp.nsimplify(math.log2(b.real / a.real), rational=True, tolerance=1e-9)
        break
    if d is None:
        return None
    from sympy.codegen.cfunctions import log1p

    scaled = scaled.replace(lambda x: isinstance(x, (sp.log, log1p)), lambda x: x.func(sp.cancel(x.args[0])))
    diff = sp.expand(sp.powsimp(sp.expand_power_base(scaled - lam**d * e, force=True), force=True))
    if diff == 0 or sp.simplify(diff) == 0:
        return d
    return None


def symbolic_zero_on(problem: Problem) -> bool:
    """Whether an identity's residual is identically zero on its domain, symbolically: logarithms split
    into logs of factors certified positive on the domain (arb), rational parts cancelled.

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    bool
    """
    from sympy.codegen.cfunctions import log1p

    from fxtsym.certify._taylor import _split_log

    r = _fixed(problem).replace(log1p, lambda u: sp.log(1 + u))
    try:
        r = sp.expand(r.replace(sp.log, lambda a: _split_log(a, problem.domain)))
        if r == 0:
            return True
        logs = sorted(r.atoms(sp.log), key=sp.default_sort_key)
        if not logs:
            return sp.cancel(r) == 0
        # coefficient of each log and the rest, each cancelled exactly
        poly = sp.Poly(r, *logs)
        return all(sp.cancel(c) == 0 for c in poly.coeffs())
    except (sp.PolynomialError, ValueError, TypeError):
        return False


def _fixed(problem: Problem):
    r = sp.sympify(problem.residual)
    if problem.domain.fixed:
        r = r.xreplace({k: sp.nsimplify(v) if isinstance(v, float) else sp.sympify(v)
                        for k, v in problem.domain.fixed.items()})
    return r


def confirm_point(problem: Problem, point: dict) -> dict | None:
    """Re-evaluate a problem's residual in arb at a sampler's point (claim symbols by name).

    Parameters
    ----------
    problem : Problem
        The problem (its fixed values are applied, its substitutions not: the point is in the
        claim's own symbols).
    point : dict
        ``name -> float``.

    Returns
    -------
    dict or None
        ``{"residual", "violated"}``, or ``None`` if the point does not name every symbol.
    """
    r = _fixed(problem)
    syms = sorted(r.free_symbols, key=str)
    if not all(str(s) in point and isinstance(point[str(s)], (int, float)) for s in syms):
        return None
    try:
        v = compile_arb(r, syms)([arb(float(point[str(s)])) for s in syms])
        sc = compile_arb(problem.scale, syms)([arb(float(point[str(s)])) for s in syms]) \
            if problem.scale.free_symbols <= set(syms) else arb(1)
    except Unsupported:
        return None
    if not v.is_finite():
        return {"residual": str(v), "violated": False}
    k = problem.kind
    bad = bool(v > 0) if k == "le" else bool(v >= 0) if k == "lt" else bool(abs(v) > arb(problem.tol) * sc)
    return {"residual": str(v), "violated": bad}


def _record(status, method, domain, *, boxes=0, depth=0, frac=None, cx=None, seconds=0.0, note="",
            unproven=None) -> dict:
    return {"status": status, "method": method, "domain": domain, "boxes": int(boxes), "max_depth": int(depth),
            "proven_fraction": None if frac is None else float(frac), "counterexample": cx,
            "seconds": round(float(seconds), 3), "note": note, "unproven": unproven or []}


def certify_claim(claim, result, spec: Callable | None, *, seconds: float = 10.0, printed=None) -> dict:
    """The certificate of one claim.

    Parameters
    ----------
    claim : fxtsym.verify.Claim
        The claim.
    result : fxtsym.verify.Result or None
        Its sampler result (``None``: not sampled); a symbolic ``pass`` is kept as the certificate, a
        ``fail`` has its counterexample re-evaluated in arb.
    spec : callable or None
        ``spec(printed) -> Problem | list of Problem | NotApplicable`` (``None``: no stated domain).
    seconds : float, optional
        Budget of branch and bound for this claim.
    printed : object, optional
        Certify this in place of the claim's printed object (a planted error).

    Returns
    -------
    dict
        ``{"status", "method", "domain", "boxes", "max_depth", "proven_fraction", "counterexample",
        "seconds", "note", "unproven"}`` (strict JSON: no NaN or infinity).
    """
    t0 = time.perf_counter()
    symbolic = (result is not None and printed is None and result.status == "pass"
                and result.method.startswith("symbolic"))
    if spec is None:
        if symbolic:
            return _record("certified", "symbolic", "symbolic identity (all values)", frac=1.0,
                           note=f"kept from the check: {result.method}")
        return _record("no-domain", "none", None,
                       note=f"claim {claim.id} states no certification domain (no @certificate spec)")
    try:
        got = spec(claim.printed if printed is None else printed)
    except Exception as exc:  # a spec that cannot be built is reported with the claim, never raised
        return _record("not-applicable", "none", None, note=f"spec raised {type(exc).__name__}: {exc}",
                       seconds=time.perf_counter() - t0)
    if isinstance(got, NotApplicable):
        if symbolic:
            return _record("certified", "symbolic", "symbolic identity (all values)", frac=1.0,
                           note=f"kept from the check: {result.method}")
        return _record("not-applicable", "none", None, note=got.reason)
    problems = [got] if isinstance(got, Problem) else list(got)
    outs, notes = [], []
    sampler = []
    if result is not None and result.status == "fail" and result.counterexample and printed is None:
        for p in problems:
            c = confirm_point(p, result.counterexample)
            if c is not None:
                sampler.append(c)
    budget = seconds
    for i, p in enumerate(problems):
        left = budget - (time.perf_counter() - t0)
        share = max(left / (len(problems) - i), 0.5)
        if p.kind == "eq" and symbolic_zero_on(p):
            outs.append(Outcome("certified", proven_fraction=1.0, note="symbolic"))
            notes.append(f"{p.name}: identically zero (logs split into factors positive on the domain, "
                         "rational parts cancelled)")
            continue
        try:
            o = prove(p, seconds=share)
        except Unsupported as exc:
            notes.append(f"{p.name}: cannot evaluate in arb ({exc})")
            outs.append(None)
            continue
        if p.cone and o.status != "refuted":
            d = homogeneity_degree(_fixed(p), p.cone)
            if d is None:
                o.status = "partial" if o.status == "certified" else o.status
                o.note = (o.note + "; " if o.note else "") + "homogeneity not proven: only the slice is certified"
            else:
                o.note = (o.note + "; " if o.note else "") + (f"homogeneous of degree {d} in "
                                                              f"{', '.join(map(str, p.cone))}: the slice extends "
                                                              "along rays")
        outs.append(o)
        if o.note and o.note != "symbolic":
            notes.append(f"{p.name}: {o.note}")
        if o.status == "refuted":
            break
    domain = "; ".join(f"{p.name}: {p.domain.text}" for p in problems)
    done = [o for o in outs if o is not None]
    boxes = sum(o.boxes for o in done)
    depth = max((o.max_depth for o in done), default=0)
    method = "branch-and-bound in arb (natural, mean-value and Taylor enclosures)"
    if done and all(o.note == "symbolic" for o in done) and len(done) == len(problems):
        method = "symbolic"
    if sampler:
        conf = sum(1 for c in sampler if c["violated"])
        notes.append(f"sampler's counterexample re-evaluated in arb: {'violated' if conf else 'NOT violated'} "
                     f"({sampler[0]['residual']})")
    ref = [o for o in done if o.status == "refuted"]
    if ref:
        return _record("refuted", method, domain, boxes=boxes, depth=depth, frac=None, cx=ref[0].counterexample,
                       seconds=time.perf_counter() - t0, note="; ".join(notes))
    if any(o is None for o in outs):
        frac = sum(o.proven_fraction for o in done) / len(problems)
        return _record("partial", method, domain, boxes=boxes, depth=depth, frac=frac,
                       seconds=time.perf_counter() - t0, note="; ".join(notes))
    frac = sum(o.proven_fraction for o in done) / len(problems)
    status = "certified" if all(o.status == "certified" for o in done) else "partial"
    unproven = [b for o in done for b in o.unproven][:8]
    return _record(status, method, domain, boxes=boxes, depth=depth, frac=frac, seconds=time.perf_counter() - t0,
                   note="; ".join(notes), unproven=unproven)
