"""The inequalities ``fxtsym tmax`` and ``fxtsym design`` take from the barrier, as claims of the scenario's barrier.

The paper's proof uses two properties of *its* barrier (s3_2), each with a constant:

* **Lemma-2-type upper bound** ``V1 <= c_up z1^2 g`` (Lemma 2: ``c_up = 1``): (s3_10) -> (s3_112) turns
  ``-theta1 (z1^2 g)^p`` into ``-theta1 (V1/c_up)^p``, so ``lambda_1 = theta1 m^(1-p) c_up^(-p)`` and
  ``lambda_2 = theta2 c_up^(-q)`` (s3_1111); ``alpha``, ``beta``, ``v_1``, ``v_2``, ``T_max``, ``T*`` and the
  residual set rest on it;
* **quadratic lower bound** ``V1 >= c_low z1^2`` (the paper's ``g >= 1`` gives ``c_low = 1/2``): inside
  the residual set ``V <= Omega``, ``|z1_i| <= sqrt(Omega/c_low)`` (the paper's ``sqrt(2 Omega)``).

(``lambda_3 .. lambda_6`` and ``sigma`` do not involve the barrier; (s3_112) also drops
``kappa1 z1^2 g >= 0``, which needs ``g > 0``: a condition every barrier is checked for.)

For the scenario's barrier each constant is *computed* on the constraint set -- ``k`` over the bound
values of the run (``|k_c_i(t)|``, or the ``(k_l, k_u)`` pairs), ``x_r`` and ``eta1`` anywhere inside
the bounds -- as the infimum of ``V1/z1^2`` and the supremum of ``V1/(z1^2 g)`` on a dense grid in
``(x_r, eta1)`` clustered towards the bounds (down to ``1e-10`` of the width), with the exact ``z1 -> 0``
limits ``g(0)/2`` and ``1/2``; rounded outward to 4 significant digits. A supremum approached only at
the boundary (as the paper's: ``V1/(z1^2 g) -> 1`` as ``x_r`` and ``eta1`` tend to the same bound) is
not attained on any grid: the constant is then the next value of :data:`LADDER`. Each constant is then
checked on an independent seeded sample (a pass/fail with the worst point) and certified by interval
branch and bound in arb (:mod:`fxtsym.certify`) on the stated bounded part of the set, where it
closes. A barrier without a finite positive constant breaks the inequality: the constant is ``None``
with the reason, and every number resting on it is ``None`` (never a wrong number).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import sympy as sp

__all__ = ["LADDER", "BarrierInequality", "BarrierConstants", "barrier_constants", "constraint_set"]

#: candidate constants for a supremum approached only at the boundary of the set
LADDER = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)
#: the paper's constants: Lemma 2 (``V1 <= z1^2 g``) and ``V1 >= z1^2/2`` (from ``g >= 1``)
PAPER_C_UP, PAPER_C_LOW = 1.0, 0.5
#: a constant beyond this (or a non-finite one) is "no finite constant": the inequality is broken
_LIMIT = 1e6
#: seconds of branch and bound per inequality in ``fxtsym tmax`` (0: the sampled check only; ``fxtsym verify
#: --certify`` certifies the same inequalities as the design claims ``design.barrier.lemma2_upper`` and
#: ``design.barrier.quadratic_lower``)
CERTIFY_SECONDS = 0.0


@dataclass(frozen=True)
class BarrierInequality:
    """One inequality of the proof, as a claim of the scenario's barrier."""

    id: str
    """``"lemma2_upper"`` or ``"quadratic_lower"``."""
    statement: str
    """The inequality, e.g. ``V1 <= c_up z1^2 g``."""
    used_for: str
    """What ``fxtsym tmax`` / ``fxtsym design`` derive from it."""
    paper_constant: float
    """The constant the paper's barrier gives (Lemma 2's 1, or 1/2)."""
    constant: float | None
    """The constant computed for the scenario's barrier; ``None``: no finite positive constant (broken)."""
    extreme: float | None
    """The infimum / supremum found on the grid (before rounding outward)."""
    where: dict
    """The grid point of the extreme (``x_r``, ``eta1``, bounds), or the limit it was taken as."""
    how: str
    """How the constant was obtained (attained, limit at z1 -> 0, approached at the boundary: ladder)."""
    check: dict
    """The sampled check of ``constant`` on an independent seeded sample: ``status``, ``samples``, worst point."""
    certificate: dict | None = None
    """The arb branch-and-bound certificate (status, method, domain, proven fraction, seconds, note)."""
    reason: str = ""
    """Why the inequality is broken (``constant is None``)."""

    @property
    def holds(self) -> bool:
        """Whether a constant exists and passed the sampled check."""
        return self.constant is not None and self.check.get("status") == "pass"

    def to_json(self) -> dict:
        """JSON-ready dict.

        Returns
        -------
        dict
        """
        return {"statement": self.statement, "used_for": self.used_for, "paper_constant": self.paper_constant,
                "constant": self.constant, "holds": self.holds, "extreme": self.extreme, "where": self.where,
                "how": self.how, "check": self.check, "certificate": self.certificate,
                "reason": self.reason or None}


@dataclass(frozen=True)
class BarrierConstants:
    """The barrier's constants for ``fxtsym tmax`` and ``fxtsym design`` (module docstring)."""

    barrier: str
    """The barrier in words."""
    domain: str
    """The constraint set the constants hold on."""
    upper: BarrierInequality
    """``V1 <= c_up z1^2 g`` (Lemma 2 type)."""
    lower: BarrierInequality
    """``V1 >= c_low z1^2``."""
    notes: tuple = field(default_factory=tuple)
    """Findings in words."""

    @property
    def c_up(self) -> float | None:
        """``c_up`` if the upper bound holds, else ``None``."""
        return self.upper.constant if self.upper.holds else None

    @property
    def c_low(self) -> float | None:
        """``c_low`` if the lower bound holds, else ``None``."""
        return self.lower.constant if self.lower.holds else None

    def to_json(self) -> dict:
        """JSON-ready dict.

        Returns
        -------
        dict
        """
        return {"barrier": self.barrier, "domain": self.domain, "c_up": self.c_up, "c_low": self.c_low,
                "lemma2_upper": self.upper.to_json(), "quadratic_lower": self.lower.to_json(),
                "notes": list(self.notes)}


def constraint_set(scenario) -> dict:
    """The bound values of the run: ``{"k_c": (k_min, k_max)}`` or ``{"pairs": ((k_l, k_u), ...)}``.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    dict
        Symmetric: the range of ``|k_c_i(t)|`` over all t and axes; asymmetric: up to 48 ``(k_l, k_u)``
        pairs from the control grid of every axis, the extreme ones included.
    """
    from fxtsym.bounds._workspace import workspace_box

    c = scenario.constraints
    if not c.asymmetric:
        lo, hi = workspace_box(scenario, "intersection")[1], workspace_box(scenario, "union")[1]
        return {"k_c": (max(min(lo), 1e-9 * max(hi)), max(hi))}
    from fxtsym.config import T, parse_time_expression

    grid = np.arange(int(round(scenario.sim.t_final / scenario.sim.dt)) + 1) * scenario.sim.dt
    pairs = set()
    for el, eu in zip(c.lower[:scenario.m], c.upper[:scenario.m]):
        f = sp.lambdify(T, [parse_time_expression(el), parse_time_expression(eu)], "numpy")
        kl, ku = (np.broadcast_to(np.asarray(v, dtype=float), grid.shape) for v in f(grid))
        idx = set(np.linspace(0, grid.size - 1, 12).astype(int)) | {int(np.argmin(ku - kl)), int(np.argmax(ku - kl))}
        pairs |= {(round(float(kl[i]), 12), round(float(ku[i]), 12)) for i in idx}
    return {"pairs": tuple(sorted(pairs))[:48]}


def _grid1(n_inner: int = 81, edges: int = 7) -> np.ndarray:
    """Fractions of the width in (0, 1), clustered towards both ends (down to 10^-edges: float64 keeps
    the ratios to ~1e-9 there; deeper, :func:`_boundary_probe` works in mpmath)."""
    e = 10.0 ** -np.arange(1, edges + 1)
    return np.unique(np.concatenate([np.linspace(0.005, 0.995, n_inner), e, 1 - e, [0.5]]))


def _points(bset: dict, asymmetric: bool, grid: np.ndarray) -> tuple:
    """``(z1, x_r, bounds..., width)`` on the product grid of ``(x_r, eta1)`` for every bound value."""
    if asymmetric:
        ends = [(float(a), float(b)) for a, b in bset["pairs"]]
    else:
        kmin, kmax = bset["k_c"]
        ends = [(-k, k) for k in np.unique(np.concatenate([np.geomspace(kmin, kmax, 6), [kmin, kmax]]))]
    A, E = np.meshgrid(grid, grid, indexing="ij")
    A, E = A.ravel(), E.ravel()
    cols = {"z1": [], "x_r": [], "w": [], **({"k_l": [], "k_u": []} if asymmetric else {"k_c": []})}
    for lo, hi in ends:
        w = hi - lo
        xr, eta = lo + w * A, lo + w * E
        cols["z1"].append(eta - xr)
        cols["x_r"].append(xr)
        cols["w"].append(np.full(A.size, w))
        if asymmetric:
            cols["k_l"].append(np.full(A.size, lo))
            cols["k_u"].append(np.full(A.size, hi))
        else:
            cols["k_c"].append(np.full(A.size, hi))
    return {k: np.concatenate(v) for k, v in cols.items()}


def _syms(asymmetric: bool) -> tuple:
    from fxtsym import blf

    return (blf.Z1, blf.X_R, blf.K_L, blf.K_U) if asymmetric else (blf.Z1, blf.X_R, blf.K_C)


def _eval(expr, asymmetric: bool, pts: dict) -> np.ndarray:
    syms = _syms(asymmetric)
    with np.errstate(all="ignore"):
        out = sp.lambdify(syms, expr, "numpy")(*[pts[str(s)] for s in syms])
    return np.broadcast_to(np.asarray(out, dtype=float), pts["z1"].shape)


def _round(x: float, up: bool) -> float:
    """``x`` rounded outward to 4 significant digits, after a 1e-9 relative allowance for float64."""
    if x == 0 or not math.isfinite(x):
        return x
    d = 10.0 ** (math.floor(math.log10(abs(x))) - 3)
    return (math.ceil(x * (1 - 1e-9) / d) if up else math.floor(x * (1 + 1e-9) / d)) * d


def _where(pts: dict, i: int) -> dict:
    return {k: float(v[i]) for k, v in pts.items() if k != "w"} | {"eta1": float(pts["z1"][i] + pts["x_r"][i])}


def _ratios(d, asymmetric: bool, pts: dict) -> tuple:
    """``V/z1^2`` and ``V/(z1^2 g)`` on the points (float64; ``|z1|`` at least 1e-3 of the width)."""
    V = _eval(d.V, asymmetric, pts)
    g = _eval(d.gain, asymmetric, pts)
    z2 = pts["z1"] ** 2
    with np.errstate(all="ignore"):
        return V / z2, V / (z2 * g)


def _extremes(d, asymmetric: bool, bset: dict) -> dict:
    """The grid infimum of ``V/z1^2``, supremum of ``V/(z1^2 g)``, where, and whether at the boundary."""
    grid = _grid1()
    pts = _points(bset, asymmetric, grid)
    keep = np.abs(pts["z1"]) >= 1e-3 * pts["w"]  # float64 cancels in V below; the z1 -> 0 limits cover it
    pts = {k: v[keep] for k, v in pts.items()}
    low, up = _ratios(d, asymmetric, pts)
    # z1 -> 0: V/z1^2 -> g(0)/2, V/(z1^2 g) -> 1/2, at every x_r of the grid
    zero = _points(bset, asymmetric, grid[(grid > 1e-3) & (grid < 1 - 1e-3)])
    same = np.abs(zero["z1"]) == 0
    zero = {k: v[same] for k, v in zero.items()}
    g0 = _eval(d.taylor_gain[0], asymmetric, zero)
    out = {}
    bad = ~np.isfinite(low) | ~np.isfinite(up)
    if bad.any():
        i = int(np.argmax(bad))
        out["nonfinite"] = _where(pts, i)
    lw = np.where(np.isfinite(low), low, np.inf)
    i = int(np.argmin(lw))
    j = int(np.argmin(g0)) if g0.size else None
    if j is not None and g0[j] / 2 <= lw[i]:
        out["low"] = (float(g0[j] / 2), _where(zero, j), "limit g(0)/2 at z1 -> 0")
    else:
        out["low"] = (float(lw[i]), _where(pts, i), "attained on the grid")
    uw = np.where(np.isfinite(up), up, -np.inf)
    k = int(np.argmax(uw))
    out["up_frac"] = None
    frac = lambda p: (p["x_r"] - (p["k_l"] if asymmetric else -p["k_c"])) / p["w"]  # noqa: E731
    fx, fe = frac(pts)[k], (frac(pts)[k] + pts["z1"][k] / pts["w"][k])
    edge = min(fx, 1 - fx, fe, 1 - fe) < 2e-7
    sup = max(float(uw[k]), 0.5)
    out["up_frac"] = (float(fx), float(fe), _where(pts, k))
    out["up"] = (sup, _where(pts, k) if uw[k] >= 0.5 else {"z1": 0.0},
                 "approached at the boundary of the set" if edge else
                 ("attained on the grid" if uw[k] >= 0.5 else "limit 1/2 at z1 -> 0"))
    low_edge = min(frac(pts)[i], 1 - frac(pts)[i]) < 2e-7 and out["low"][2] == "attained on the grid"
    out["low_edge"] = low_edge
    return out


def _boundary_probe(d, asymmetric: bool, frac: tuple) -> dict:
    """``sup V1/(z1^2 g)`` towards the boundary the grid's supremum sits at, in mpmath (150 digits).

    The coordinate at the edge (``x_r`` or ``eta1``, as a fraction of the width) is taken ``10^-7``,
    ``10^-14``, ``10^-28``, ``10^-56`` from its bound; at each depth the other coordinate maximises the
    ratio over 64 fractions clustered towards both ends and at ``t^(1/2)``, ``t^(1/4)`` from each. A
    supremum that converges has increments per doubling of ``log(1/distance)`` that shrink (ratio
    ``r <= 0.6``); its limit is estimated as ``v_4 + Delta_4 r/(1 - r)``. Increments that do not shrink:
    the ratio grows without bound (e.g. like ``log(1/distance)``).
    """
    import mpmath
    from sympy.codegen.cfunctions import log1p

    fx, fe, where = frac
    syms = _syms(asymmetric)
    rep = lambda e: e.replace(log1p, lambda a: sp.log(1 + a))  # noqa: E731 -- mpmath has no log1p printer
    fV = sp.lambdify(syms, rep(d.V), "mpmath")
    fg = sp.lambdify(syms, rep(d.gain), "mpmath")
    lo, hi = ((where["k_l"], where["k_u"]) if asymmetric else (-where["k_c"], where["k_c"]))
    pars = (where["k_l"], where["k_u"]) if asymmetric else (where["k_c"],)
    edge_x = min(fx, 1 - fx) <= min(fe, 1 - fe)  # which coordinate sits at the edge
    side = (fx if edge_x else fe) > 0.5
    others = np.unique(np.concatenate([np.linspace(0.01, 0.99, 50), 10.0 ** -np.arange(2, 9),
                                       1 - 10.0 ** -np.arange(2, 9)]))
    vals = []
    with mpmath.workdps(150):  # distances down to 1e-56 of the width, ratios of cancelling terms
        L, H = mpmath.mpf(lo), mpmath.mpf(hi)
        W = H - L
        P = [mpmath.mpf(p) for p in pars]
        for j in (7, 14, 28, 56):
            t = mpmath.mpf(10) ** -j
            at = (1 - t) if side else t
            best = -mpmath.inf
            # the supremum may sit in a corner: the other coordinate also at t^(1/2), t^(1/4) from an end
            corner = [t ** mpmath.mpf(0.5), t ** mpmath.mpf(0.25)]
            for o in [mpmath.mpf(o) for o in others] + corner + [1 - c for c in corner]:
                a, e = (at, o) if edge_x else (o, at)
                xr, z = L + W * a, W * (e - a)
                if abs(z) < W * mpmath.mpf(10) ** -3:
                    continue
                try:
                    r = fV(z, xr, *P) / (z * z * fg(z, xr, *P))
                except (ZeroDivisionError, ValueError, TypeError):
                    continue
                r = mpmath.re(r) if isinstance(r, mpmath.mpc) and r.imag == 0 else r
                if isinstance(r, mpmath.mpf) and r > best:
                    best = r
            vals.append(float(best))
    inc = np.diff(vals)
    out = {"coordinate": "x_r" if edge_x else "eta1", "bound": "upper" if side else "lower",
           "depths": [1e-7, 1e-14, 1e-28, 1e-56], "sup_at_depth": vals}
    if not np.all(np.isfinite(vals)):
        return out | {"converges": False, "limit": None}
    if inc[-1] <= 1e-12 * abs(vals[-1]):
        return out | {"converges": True, "limit": float(vals[-1])}
    r = inc[-1] / inc[-2] if inc[-2] > 0 else np.inf
    if not r <= 0.6:
        return out | {"converges": False, "limit": None, "increment_ratio": float(r)}
    return out | {"converges": True, "limit": float(vals[-1] + inc[-1] * r / (1 - r)), "increment_ratio": float(r)}


def _mp_margin(d, asymmetric: bool, pts: dict, idx, c: float, kind: str) -> np.ndarray:
    """The margin of :func:`_sampled_check` at the points ``idx``, in mpmath (50 digits)."""
    import mpmath
    from sympy.codegen.cfunctions import log1p

    syms = _syms(asymmetric)
    rep = lambda e: e.replace(log1p, lambda a: sp.log(1 + a))  # noqa: E731
    fV, fg = (sp.lambdify(syms, rep(e), "mpmath") for e in (d.V, d.gain))
    out = np.full(len(idx), np.nan)
    with mpmath.workdps(50):
        for n, i in enumerate(idx):
            args = [mpmath.mpf(float(pts[str(s)][i])) for s in syms]
            try:
                V, z2 = fV(*args), args[0] ** 2
                r = V / (z2 * fg(*args)) if kind == "upper" else V / z2
                m = (c - r) if kind == "upper" else (r - c)
                out[n] = float(mpmath.re(m)) if not isinstance(m, mpmath.mpc) or m.imag == 0 else np.nan
            except (ZeroDivisionError, ValueError, TypeError):
                pass
    return out


def _sampled_check(d, asymmetric: bool, bset: dict, c: float, kind: str) -> dict:
    """``c`` against an independent seeded sample of the set (uniform and near the bounds)."""
    rng = np.random.default_rng(20250601)
    n = 20000
    u = rng.uniform(0, 1, (2, n))
    edge = 10.0 ** rng.uniform(-9, -1, (2, n))
    pick = rng.uniform(0, 1, (2, n)) < 0.3
    u = np.where(pick, np.where(rng.uniform(0, 1, (2, n)) < 0.5, edge, 1 - edge), u)
    if asymmetric:
        pairs = np.asarray(bset["pairs"], float)
        sel = pairs[rng.integers(0, len(pairs), n)]
        lo, hi = sel[:, 0], sel[:, 1]
    else:
        kmin, kmax = bset["k_c"]
        hi = 10.0 ** rng.uniform(np.log10(kmin), np.log10(kmax), n)
        lo = -hi
    w = hi - lo
    pts = {"z1": w * (u[1] - u[0]), "x_r": lo + w * u[0], "w": w}
    pts.update({"k_l": lo, "k_u": hi} if asymmetric else {"k_c": hi})
    keep = np.abs(pts["z1"]) >= 1e-3 * w
    pts = {k: v[keep] for k, v in pts.items()}
    low, up = _ratios(d, asymmetric, pts)
    if kind == "upper":
        margin = c - up  # >= 0 where V1 <= c z1^2 g
    else:
        margin = low - c
    with np.errstate(invalid="ignore"):
        bad = ~(margin >= -1e-9 * c)
    if bad.any():  # float64 loses digits within 1e-9 of a bound: what is checked is V, so judge those in mpmath
        margin = margin.copy()
        margin[bad] = _mp_margin(d, asymmetric, pts, np.flatnonzero(bad)[:300], c, kind)
        with np.errstate(invalid="ignore"):
            bad = ~(margin >= -1e-9 * c)
    i = int(np.argmin(np.where(np.isfinite(margin), margin, -np.inf)))
    return {"status": "fail" if bad.any() else "pass", "samples": int(margin.size),
            "violations": int(bad.sum()), "worst_margin": float(margin[i]) if np.isfinite(margin[i]) else None,
            "worst_point": _where(pts, i)}


def _numerically_homogeneous(expr, syms) -> bool:
    """A cheap necessary test of homogeneity (same ``log2`` scaling ratio at three points) before the symbolic
    one of :func:`fxtsym.certify.homogeneity_degree`, whose simplification can explode on a residual that
    is not homogeneous."""
    f = sp.lambdify(syms, expr, "mpmath")
    import mpmath

    degs = []
    with mpmath.workdps(30):
        for pt in ((0.1, 0.2, 0.7), (-0.15, 0.3, 0.9), (0.05, -0.4, 0.6)):
            try:
                a = f(*[mpmath.mpf(v) for v in pt])
                b = f(*[2 * mpmath.mpf(v) for v in pt])
            except (ZeroDivisionError, ValueError, TypeError):
                return False
            if not (isinstance(a, mpmath.mpf) and isinstance(b, mpmath.mpf)) or a == 0 or (a > 0) != (b > 0):
                return False
            degs.append(float(mpmath.log(b / a, 2)))
    return max(degs) - min(degs) < 1e-9


def _certificate(d, asymmetric: bool, bset: dict, c: float, kind: str, seconds: float) -> dict:
    """Arb branch and bound of ``V1/z1^2 - c g <= 0`` (upper, Taylor branch at ``z1 = 0``) or of the sufficient
    condition ``2 c - g <= 0`` of ``V1 >= c z1^2`` (lower; ``V1 = int_0^{z1} delta g``)."""
    from fxtsym import blf
    from fxtsym.certify import Domain, Problem, Singular, Unsupported, blf_domain, coord, homogeneity_degree, prove

    if asymmetric:  # the certify package's TVIBLF domain is the symmetric one
        return {"status": "no-domain", "note": "asymmetric bounds: no certification domain (sampled only)"}
    kmin, kmax = bset["k_c"]
    z, x, k = blf.Z1, blf.X_R, blf.K_C
    cc = sp.nsimplify(c)
    dom = blf_domain(z, x, k, k_range=(kmin, kmax))
    if kind == "lower":
        # V1 = int_0^z1 delta g >= (inf g) z1^2/2: the sufficient condition 2 c_low - g <= 0 has no 0/0 at z1 = 0
        if not getattr(d, "gain_regular", True):
            return {"status": "unsupported", "domain": dom.text,
                    "note": "g = V_z1/z1 has a 0/0 at z1 = 0 in closed form (sampled only)"}
        name, res, sing = f"2 c_low - g <= 0 (so V1 >= {c} z1^2)", 2 * cc - d.gain, None
    else:
        if getattr(d, "source", "integrand") != "integrand":
            return {"status": "unsupported", "domain": dom.text,
                    "note": "V given directly: the Taylor branch of V1/z1^2 at z1 = 0 is built for integrand "
                            "barriers only (sampled only)"}
        part = d.V / z**2
        name, res = f"V1/z1^2 - {c} g <= 0", part - cc * d.gain
        sing = Singular(z, 2, k - sp.Abs(x), terms=10, part=part)
    try:
        cone = ()
        if _numerically_homogeneous(res, (z, x, k)) and homogeneity_degree(res, (z, x, k)) is not None:
            # homogeneous in (z1, x_r, k_c) (a scale-free barrier): the slice k_c = 1 covers the cone, so the
            # search is 2-D (as the paper's TVIBLF certificates)
            a_, e_ = coord("a"), coord("e")
            dom = Domain(f"{dom.text}; homogeneous in (z1, x_r, k_c): certified on the slice k_c = 1",
                         ((a_, -0.98, 0.98), (e_, -0.999, 0.999)), subs={k: sp.Integer(1), x: a_, z: e_ - a_})
            cone = (z, x, k)
        prob = Problem(name, dom, res, "le", singular=sing, cone=cone)
        out = prove(prob, seconds=seconds, max_boxes=20000)
    except (Unsupported, ValueError, TypeError, ArithmeticError, NotImplementedError) as exc:
        return {"status": "unsupported", "domain": dom.text, "note": f"{type(exc).__name__}: {str(exc)[:160]}"}
    return {"status": out.status, "method": "arb interval branch and bound, Taylor branch at z1 = 0",
            "domain": dom.text, "proven_fraction": out.proven_fraction, "boxes": out.boxes,
            "seconds": round(out.seconds, 3), "counterexample": out.counterexample, "note": out.note}


def _inequality(d, asym: bool, bset: dict, kind: str, ext: dict, certify: float) -> BarrierInequality:
    if kind == "upper":
        ident, st = "lemma2_upper", "V1 <= c_up z1^2 g (Lemma 2 type; the paper's Lemma 2: c_up = 1)"
        used = "lambda_1 = theta1 m^(1-p) c_up^(-p), lambda_2 = theta2 c_up^(-q) (s3_112): alpha, beta, v_1, v_2, " \
               "T_max, T*, the residual set"
        paper = PAPER_C_UP
        val, where, how = ext["up"]
    else:
        ident, st = "quadratic_lower", "V1 >= c_low z1^2 (the paper's g >= 1: c_low = 1/2)"
        used = "the residual set's |z1_i| <= sqrt(Omega/c_low) (the paper's sqrt(2 Omega))"
        paper = PAPER_C_LOW
        val, where, how = ext["low"]
    reason = ""
    if "nonfinite" in ext:
        reason = f"V1/z1^2 or V1/(z1^2 g) not finite at {ext['nonfinite']}"
    elif kind == "upper" and not val < _LIMIT:
        reason = f"V1/(z1^2 g) reaches {val:.3g} on the set: no finite constant"
    elif kind == "lower" and not val > 1 / _LIMIT:
        reason = (f"inf V1/z1^2 = {val:.3g} on the set ({how}{', at the boundary' if ext['low_edge'] else ''}): "
                  "no positive constant")
    elif kind == "lower" and ext["low_edge"]:
        reason = (f"V1/z1^2 decreases towards the boundary of the set (smallest {val:.3g} at {where}): the "
                  "infimum is not attained, no positive constant is established")
    if reason:
        return BarrierInequality(ident, st, used, paper, None, val if math.isfinite(val) else None, where, how,
                                 {"status": "not run"}, None, reason)
    if kind == "upper" and how.startswith("approached"):
        probe = _boundary_probe(d, asym, ext["up_frac"])
        where = dict(where, boundary_probe=probe)
        if not probe["converges"]:
            return BarrierInequality(ident, st, used, paper, None, val, where, how, {"status": "not run"}, None,
                                     f"V1/(z1^2 g) grows without bound as {probe['coordinate']} -> its "
                                     f"{probe['bound']} bound (sup {probe['sup_at_depth']} at distances "
                                     f"{probe['depths']} of the width): no finite constant")
        top = max(val, probe["sup_at_depth"][-1], probe["limit"] * (1 - 1e-3))
        const = next((c for c in LADDER if c >= top * (1 - 1e-7)), None)
        how = (f"supremum approached at the boundary of the set ({probe['coordinate']} -> its {probe['bound']} "
               f"bound; {val:.6g} on the float64 grid, {probe['sup_at_depth'][-1]:.6g} at 1e-56 of the width in "
               f"mpmath, limit estimated {probe['limit']:.6g}): the smallest value of the ladder above it")
        if const is None:
            return BarrierInequality(ident, st, used, paper, None, val, where, how, {"status": "not run"}, None,
                                     f"V1/(z1^2 g) tends to {probe['limit']:.3g} at the boundary: beyond the "
                                     f"largest constant {LADDER[-1]}")
    else:
        const = _round(val, up=kind == "upper")
        how = f"{'supremum' if kind == 'upper' else 'infimum'} {val:.10g}, {how}; rounded outward to 4 digits"
    chk = _sampled_check(d, asym, bset, const, kind)
    cert = _certificate(d, asym, bset, const, kind, certify) if certify > 0 else None
    if chk["status"] != "pass":
        reason = (f"the computed constant {const} fails on {chk['violations']} of {chk['samples']} independent "
                  f"samples (worst at {chk['worst_point']})")
    elif cert is not None and cert.get("status") == "refuted":
        reason = f"the computed constant {const} is refuted in arb at {cert.get('counterexample')}"
        chk = dict(chk, status="fail")
    return BarrierInequality(ident, st, used, paper, None if reason else const, val, where, how, chk, cert, reason)


@lru_cache(maxsize=16)
def _constants(spec: str, asym: bool, bkey: tuple, order: int, certify: float, what: str) -> BarrierConstants:
    from fxtsym import blf

    bset = dict(bkey)
    d = blf.barrier_derivation(spec, asymmetric=asym, order=max(order, 2), limits=False)
    ext = _extremes(d, asym, bset)
    up = _inequality(d, asym, bset, "upper", ext, certify)
    low = _inequality(d, asym, bset, "lower", ext, certify)
    if asym:
        dom = (f"k_l < x_r, eta1 < k_u at {len(bset['pairs'])} (k_l, k_u) pairs of the run (control grid); "
               "x_r and eta1 anywhere inside")
    else:
        kmin, kmax = bset["k_c"]
        dom = f"|x_r|, |eta1| < k_c, k_c in [{kmin:.6g}, {kmax:.6g}] (|k_c_i(t)| over the run, all axes)"
    notes = []
    for q in (up, low):
        if q.constant is not None and q.constant != q.paper_constant:
            notes.append(f"{q.id}: this barrier's constant is {q.constant:g}, the paper's barrier's "
                         f"{q.paper_constant:g}")
        if q.constant is None:
            notes.append(f"{q.id} broken: {q.reason}")
    return BarrierConstants(what, dom, up, low, tuple(notes))


def barrier_constants(scenario, *, certify: float = CERTIFY_SECONDS) -> BarrierConstants:
    """The constants of the barrier-dependent inequalities (module docstring) for a scenario, cached.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Its ``[barrier]``, ``[constraints]`` (and ``[sim]`` for asymmetric bounds).
    certify : float, optional
        Seconds of arb branch and bound per inequality (0: sampled check only).

    Returns
    -------
    BarrierConstants
    """
    bkey = tuple(constraint_set(scenario).items())
    return _constants(scenario.barrier.spec, scenario.constraints.asymmetric, bkey,
                      int(scenario.controller.blf_order), float(certify), scenario.barrier.describe())
