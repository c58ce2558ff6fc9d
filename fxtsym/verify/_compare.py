"""What checks compare with: seeded samplers of the paper's domains, evaluation of SymPy expressions
on samples (float64, mpmath where ill-conditioned), equality and inequality comparisons with their
worst point, symbolic zero tests, and the planted errors (mutations) a check must catch.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from fxtsym.verify._claim import Context, Result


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
