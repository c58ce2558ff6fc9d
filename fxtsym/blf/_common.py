"""What the checks of both barrier forms share (the integrand of (s3_2) and V itself): the error type, the
outcome record, the positive parametrisation of the constraint set, its seeded sample and the sign test of g.

Its own module so that :mod:`._checks` (integrands) and :mod:`._vform` (V) both build on it without
importing each other.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from fxtsym.blf._asymmetric import K_L, K_U
from fxtsym.blf._derive import DELTA, K_C, X_R

__all__ = ["BarrierError", "BarrierCheck", "SAMPLES"]

#: points of the seeded sample used where SymPy cannot decide the sign of g
SAMPLES = 4000
_KEY = "[barrier] integrand"
_P, _Q, _R, _S, _W = sp.symbols("p q r s w", positive=True)
_L = sp.Symbol("L", real=True)
_EPS = sp.Symbol("epsilon", positive=True)


class BarrierError(ValueError):
    """A user barrier failed the core's checks.

    Parameters
    ----------
    problems : iterable of str
        One message per failed check, each starting ``[barrier] integrand``.
    """

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


@dataclass(frozen=True)
class BarrierCheck:
    """Outcome of :func:`check_barrier`.

    Attributes
    ----------
    text : str
        The integrand's text.
    asymmetric : bool
        Whether it was read in the asymmetric symbols.
    integrand : sympy.Expr or None
        The parsed integrand (``None`` if it did not parse).
    problems : tuple of str
        One message per failed check (empty: a barrier).
    notes : tuple of str
        How each passed condition was established (symbolically, or on a seeded sample).
    """

    text: str
    asymmetric: bool
    integrand: object
    problems: tuple
    notes: tuple


def _domain(asymmetric: bool):
    """Positive parametrisation of the domain, its text, the bounds' ends and a numeric sampler."""
    if asymmetric:
        sub = {K_L: _L, K_U: _L + _W}
        eta, xr = _L + _W * _P / (_P + _Q), _L + _W * _R / (_R + _S)
        ends = (("k_u", K_U - X_R - _EPS), ("k_l", K_L - X_R + _EPS))
        return sub, eta, xr, "k_l < x_r, eta1 < k_u", ends
    eta, xr = K_C * (_P - _Q) / (_P + _Q), K_C * (_R - _S) / (_R + _S)
    return {}, eta, xr, "|x_r|, |eta1| < k_c", (("k_c", K_C - X_R - _EPS), ("-k_c", -K_C - X_R + _EPS))


def _sample(asymmetric: bool, n: int, seed: int = 11) -> dict:
    rng = np.random.default_rng(seed)

    def unit(size):  # fractions of the domain in (0, 1), half of them within 1e-6..1e-1 of an end
        u = rng.uniform(0, 1, size)
        edge = 10.0 ** rng.uniform(-6, -1, size)
        pick = rng.uniform(0, 1, size) < 0.5
        return np.where(pick, np.where(rng.uniform(0, 1, size) < 0.5, edge, 1 - edge), u)

    a, b = unit(n), unit(n)
    if asymmetric:
        lo = rng.uniform(-3, 3, n)
        w = 10.0 ** rng.uniform(-1.3, 0.7, n)
        xr, eta = lo + w * a, lo + w * b
        return {DELTA: eta - xr, X_R: xr, K_L: lo, K_U: lo + w}
    k = 10.0 ** rng.uniform(-1.3, 0.7, n)
    xr, eta = k * (2 * a - 1), k * (2 * b - 1)
    return {DELTA: eta - xr, X_R: xr, K_C: k}


def _positive(g: sp.Expr, asymmetric: bool, key: str = _KEY, what: str = "g = f/delta") -> tuple:
    """``(problem or None, note)`` for ``g > 0`` on the domain (``g`` in ``delta``; ``key`` names the TOML key)."""
    sub, eta, xr, dom, _ = _domain(asymmetric)
    try:
        gp = sp.factor(sp.cancel(sp.together(g.subs(sub).subs(DELTA, eta - xr).subs(X_R, xr))))
        if gp.is_positive:
            return None, "g > 0 on the domain: symbolically"
    except Exception:  # noqa: BLE001 -- SymPy's simplifiers may fail on exotic input: fall back to sampling
        pass
    pts = _sample(asymmetric, SAMPLES)
    syms = list(pts)
    with np.errstate(all="ignore"):
        val = np.broadcast_to(np.asarray(sp.lambdify(syms, g, "numpy")(*pts.values()), dtype=complex),
                              (SAMPLES,))
    bad = ~(np.isfinite(val) & (np.abs(val.imag) <= 1e-12 * np.abs(val)) & (val.real > 0))
    if bad.any():
        i = int(np.argmax(bad))
        at = ", ".join(f"{s}={pts[s][i]:.6g}" for s in syms)
        v = val[i].real if abs(val[i].imag) <= 1e-12 * abs(val[i]) else val[i]
        return (f"{key} is not positive definite: {what} must be > 0 on the domain {dom}, but g = {v:.6g} "
                f"at {at} (found on {SAMPLES} seeded samples)"), ""
    return None, f"g > 0 on the domain: on {SAMPLES} seeded samples (SymPy could not decide the sign)"
