"""Seeded samplers of the paper's domains (log-uniform magnitudes, exponents, BLF axes, Lemma 4's
equality cases, time grids) and the result builders every check ends with (equality, inequality,
conditional, first failure, symbolic identity).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym.verify import Context, Result, compare, inequality, result_from_compare, sample_blf
from fxtsym_fxttviblf.claims._helpers._numerics import INEQ_RTOL, RTOL_DESIGN, TIGHT, _ev, _sym_zero, _terms_scale
from fxtsym_fxttviblf.claims._symbols import P_PAPER, Q_PAPER


def _loguni(rng, lo, hi, n):
    """``10**U(lo, hi)``."""
    return 10.0 ** rng.uniform(lo, hi, n)


def _signed(rng, lo, hi, n):
    """Random sign times ``10**U(lo, hi)``."""
    return rng.choice([-1.0, 1.0], n) * _loguni(rng, lo, hi, n)


def _exponents(rng, n, q_range=(0.05, 0.95), p_range=(1.05, 4.0)):
    """p_c, q_c per sample; a fifth at the paper's (3, 99/101)."""
    p = rng.uniform(*p_range, n)
    q = rng.uniform(*q_range, n)
    paper = rng.random(n) < 0.2
    return np.where(paper, P_PAPER, p), np.where(paper & (Q_PAPER > q_range[0]) & (Q_PAPER < q_range[1]),
                                                   Q_PAPER, q)


def _axis_samples(ctx: Context, n: int | None = None, *, q_range=(0.05, 0.95)) -> dict:
    """Per-axis samples: the BLF domain of :func:`sample_blf` (pushed to the boundary and to z1 = 0),
    z2, alpha, arbitrary rho/omega values, exponents and gains."""
    s = sample_blf(ctx, n)
    m = s["z1"].size
    rng = ctx.rng
    s["z2"] = _signed(rng, -4, 1, m)
    s["alpha"] = _signed(rng, -2, 2, m)
    s["rho"], s["omega"] = _signed(rng, -2, 2, m), _signed(rng, -2, 2, m)
    s["p"], s["q"] = _exponents(rng, m, q_range)
    for g in ("theta1", "theta2", "kappa1"):
        s[g] = _loguni(rng, -2, 2, m)
    return s


def _blf_axes(ctx: Context, n: int, m: int) -> dict:
    """``m`` independent BLF axes for each of ``n`` samples: arrays of shape ``(m, n)``."""
    need = n * m
    parts, got = [], 0
    while got < need:
        s = sample_blf(ctx, max(need - got, 40))
        parts.append(s)
        got += s["z1"].size
    out = {k: np.concatenate([p[k] for p in parts])[:need] for k in ("z1", "x_r", "k_c", "eta1")}
    perm = ctx.rng.permutation(need)  # spread the boundary / z1->0 points over the axes
    return {k: v[perm].reshape(m, n) for k, v in out.items()}


def _concat(groups: list) -> dict:
    """Concatenate per-group sample dicts (common keys)."""
    keys = set(groups[0])
    for g in groups[1:]:
        keys &= set(g)
    return {k: np.concatenate([np.asarray(g[k], float).reshape(-1) for g in groups]) for k in sorted(keys)}


def _equal_result(a, b, s, *, method, scale=None, rtol=RTOL_DESIGN, corrected=None, note="", fail_note="") -> Result:
    """:func:`compare` then :func:`result_from_compare`."""
    c = compare(a, b, s, scale=scale)
    return result_from_compare(c, method, rtol=rtol, corrected=corrected, note=note, fail_note=fail_note)


def _ineq_result(lhs, rhs, s, *, method, tight=None, tight_desc="", corrected=None, note="",
                 rtol=INEQ_RTOL) -> Result:
    """``lhs <= rhs`` on all samples, and attained (relative slack <= TIGHT) on the ``tight`` ones."""
    lhs, rhs = np.asarray(lhs, float), np.asarray(rhs, float)
    c = inequality(lhs, rhs, s, rtol=rtol)
    method = f"{method}; {lhs.size} samples"
    if not c.finite or c.max_rel > rtol:
        return Result("fail", method, c.max_abs, c.max_rel, c.worst, corrected=corrected,
                      note=("violated" if c.finite else "non-finite values") + (f"; {note}" if note else ""))
    if tight is not None and np.any(tight):
        idx = np.flatnonzero(tight)
        with np.errstate(all="ignore"):
            slack = (rhs[idx] - lhs[idx]) / (np.abs(lhs[idx]) + np.abs(rhs[idx]) + 1e-300)
        j = int(np.argmax(slack))
        if not slack[j] <= TIGHT:
            worst = {k: float(np.asarray(v).reshape(-1)[idx[j]]) for k, v in s.items()}
            worst.update({"lhs": float(lhs[idx[j]]), "rhs": float(rhs[idx[j]])})
            return Result("fail", method, float(rhs[idx[j]] - lhs[idx[j]]), float(slack[j]), worst,
                          corrected=corrected,
                          note=(f"holds, but is not the bound the step gives: relative slack {slack[j]:.3g} "
                                f"on the extremal samples ({tight_desc})") + (f"; {note}" if note else ""))
        note = (f"attained on {idx.size} extremal samples ({tight_desc}; max relative slack {slack[j]:.2g})"
                + (f"; {note}" if note else ""))
    return Result("pass", method, c.max_abs, c.max_rel, note=note)


def _first_failure(results: list, *, method: str, note: str = "") -> Result:
    """The first non-pass result of a multi-part check, else a combined pass."""
    for r in results:
        if r.status != "pass":
            return r
    worst_abs = max((r.max_abs_error or 0.0) for r in results)
    worst_rel = max((r.max_rel_error or 0.0) for r in results)
    notes = "; ".join(r.note for r in results if r.note)
    return Result("pass", method, worst_abs, worst_rel, note="; ".join(x for x in (note, notes) if x))


def _conditional(under: Result, without: Result, *, condition: str, note: str = "") -> Result:
    """``conditional`` when the claim passes under ``condition`` and fails without it."""
    if under.status != "pass":
        under.note = f"fails even under the condition ({condition}); " + under.note
        return under
    if without.status == "pass":
        return Result("pass", under.method, under.max_abs_error, under.max_rel_error,
                      note=f"holds without the condition ({condition}) too; " + note)
    return Result("conditional", under.method + " | without the condition: " + without.method,
                  without.max_abs_error, without.max_rel_error, without.counterexample,
                  condition=condition + " (checked: pass under it; counterexample without it)",
                  corrected=without.corrected,
                  note="; ".join(x for x in (note, under.note and "under the condition: " + under.note,
                                             without.note and "without it: " + without.note) if x))


def _random_values(symbols, ctx: Context, size: int) -> dict:
    """Generic samples for ``symbols`` (fallback of symbolic identities)."""
    rng = ctx.rng
    out = {}
    for x in sorted(symbols, key=lambda y: y.name):
        if x.name == "p":
            out["p"] = rng.uniform(1.05, 4.0, size)
        elif x.name == "q":
            out["q"] = rng.uniform(0.05, 0.95, size)
        elif x.name in ("n", "l"):
            out[x.name] = rng.integers(1, 7, size).astype(float)
        elif x.name == "k_c":
            out["k_c"] = rng.uniform(0.05, 2.0, size)
        elif x.name in ("x_r", "z1"):
            out[x.name] = rng.uniform(-0.45, 0.45, size)  # scaled below so that |eta| < k_c
        elif x.is_nonnegative:
            out[x.name] = _loguni(rng, -2, 2, size)
        else:
            out[x.name] = _signed(rng, -2, 2, size)
    if "k_c" in out:
        for k in ("x_r", "z1"):
            if k in out:
                out[k] = out[k] * out["k_c"]
    return out


def _identity(a, b, ctx: Context, *, method: str, corrected=None, note="", fail_note="", sampler=None) -> Result:
    """``a == b``: symbolic if it expands/cancels to 0, else sampled (generic or ``sampler`` values)."""
    if _sym_zero(a - b):
        return Result("pass", f"symbolic: {method}", 0.0, 0.0, note=note)
    n = min(ctx.samples, 20000)
    s = sampler(ctx, n) if sampler else {}
    missing = {x for x in sp.sympify(a).free_symbols | sp.sympify(b).free_symbols if x.name not in s}
    s.update(_random_values(missing, ctx, n))
    va, vb = _ev(a, s), _ev(b, s)
    scale = _terms_scale(b, s) + _terms_scale(a, s)
    return _equal_result(va, vb, s, method=f"sampled ({n}; identity did not close symbolically): {method}",
                         scale=scale, corrected=corrected, note=note, fail_note=fail_note)


def _lemma4_groups(ctx: Context, parts: int | None, total: int, *, axes=range(1, 7)) -> list:
    """Samples of ``sum_i a_i V_i^p + b_i V_i^q`` problems with extremal rows.

    kind 0: general; kind 1 (Lemma 4's p-equality): equal V_i, equal a_i, b_i ~ 1e-14 a;
    kind 2 (q-equality): one V_j > 0, b_j = min b, a ~ 1e-14 b. ``parts`` fixes the number of
    terms (else one group per count in ``axes``).
    """
    counts = [parts] if parts else list(axes)
    per = -(-total // len(counts))
    rng = ctx.rng
    out = []
    for m in counts:
        Vi = _loguni(rng, -8, 6, (m, per))
        Vi[rng.random((m, per)) < 0.1] = 0.0
        a = _loguni(rng, -3, 3, (m, per))
        b = _loguni(rng, -3, 3, (m, per))
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = np.flatnonzero(kind == 1), np.flatnonzero(kind == 2)
        Vi[:, A] = _loguni(rng, 0, 3, A.size)
        a[:, A] = _loguni(rng, -3, 3, A.size)
        b[:, A] = a[:, A] * 1e-14
        Vi[:, B] = 0.0
        j = rng.integers(0, m, B.size)
        Vi[j, B] = _loguni(rng, -3, 0, B.size)
        bmin = _loguni(rng, -3, 3, B.size)
        b[:, B] = bmin * (1 + _loguni(rng, -3, 1, (m, B.size)))
        b[j, B] = bmin
        a[:, B] = bmin * 1e-14
        out.append({"m": m, "V": Vi, "a": a, "b": b, "p": p, "q": q, "kind": kind})
    return out


def _combo_samples(ctx: Context, m: int, names) -> tuple:
    """Samples for ``-sum_k lp_k V_k^p - sum_k lq_k V_k^q <= -a V^p - b V^q`` (V = sum V_k), see _lemma4_groups."""
    (g,) = _lemma4_groups(ctx, m, ctx.samples)
    s = {"p": g["p"], "q": g["q"], "V": g["V"].sum(0), "sigma": np.zeros(g["p"].size)}
    for k, (vn, lp, lq) in enumerate(names):
        s[vn], s[lp], s[lq] = g["V"][k], g["a"][k], g["b"][k]
    return s, g["kind"] > 0


_PARTS2 = (("V1", "lambda1", "lambda2"), ("V2", "lambda3", "lambda4"))
_PARTS3 = _PARTS2 + (("V3", "lambda5", "lambda6"),)


def _combo_check(lhs_expr, rhs_expr, ctx: Context, parts, *, method: str) -> Result:
    """``lhs <= rhs`` on :func:`_combo_samples`, sharp on Lemma 4's equality cases."""
    s, tight = _combo_samples(ctx, len(parts), parts)
    return _ineq_result(_ev(lhs_expr, s), _ev(rhs_expr, s), s, method=method, tight=tight,
                        tight_desc="Lemma 4's equality cases: equal V_k and lambdas (p_c), "
                                   "one V_k with the min lambda (q_c)")


def _t_grid(ctx: Context, t_end=60.0):
    return np.sort(np.concatenate([np.linspace(0, t_end, ctx.samples), ctx.rng.uniform(0, t_end, 16)]))
