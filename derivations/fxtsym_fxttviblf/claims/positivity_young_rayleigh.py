"""Claims of Lemmas 6-8: x >= 0 under a positive forcing sigma (Lemma 6), Young's inequality
(Lemma 7) and the Rayleigh-quotient bounds (Lemma 8).

Each is checked by seeded dense sampling pushed towards its boundary / equality cases.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, inequality, lambdify
from fxtsym_fxttviblf.claims._helpers import lambdify_real, not_applicable


X6, C61, C62, MU6, V6, S6 = sp.symbols("x c_1 c_2 mu v sigma", real=True)


def _lemma6_params(rng, n):
    mus = [Fraction(a, b) for a, b in ((3, 1), (5, 3), (7, 5), (9, 7), (5, 1), (7, 3), (11, 9), (3, 1))]
    vs = [Fraction(a, b) for a, b in ((3, 5), (5, 7), (7, 9), (99, 101), (9, 11), (11, 13), (5, 9), (13, 15))]
    im, iv = rng.integers(0, len(mus), n), rng.integers(0, len(vs), n)
    mu = np.array([float(mus[i]) for i in im])
    v = np.array([float(vs[i]) for i in iv])
    den = np.array([mus[i].denominator * vs[j].denominator for i, j in zip(im, iv)], float)
    return mu, v, den


X7, Y7, E7, A7, B7 = sp.symbols("x y varepsilon a b", real=True)
X8 = sp.Matrix(sp.symbols("x1:4", real=True))
M8 = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"M{i + 1}{j + 1}", real=True))
LMIN, LMAX = sp.symbols("lambda_min lambda_max", real=True)


def _lemma8_eval(printed, M, x):
    lo, mid, up = printed
    lam = np.linalg.eigvals(M)
    lam_r = np.where(np.abs(lam.imag) < 1e-12 * (1 + np.abs(lam.real)), lam.real, np.nan)
    vals = {"lambda_min": np.nanmin(lam_r, axis=1), "lambda_max": np.nanmax(lam_r, axis=1)}
    vals.update({f"x{i + 1}": x[:, i] for i in range(3)})
    vals.update({f"M{i + 1}{j + 1}": M[:, i, j] for i in range(3) for j in range(3)})
    args = [LMIN, LMAX, *X8, *M8]
    av = [vals[str(a)] for a in args]
    with np.errstate(all="ignore"):
        return [lambdify(args, e)(*av) for e in (lo, mid, up)], vals


def printed_lemma6():
    """(Lemma6) right-hand side.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -C61 * X6 ** (2 * MU6 - 1) - C62 * X6 ** (2 * V6 - 1) + S6


@claim("Lemma6", section="II-D (Lemma 6)", summary="positivity of x",
       printed=printed_lemma6,
       latex=(r"\dot{x}\left( t \right) =-c _1x^{2\mu -1}\left( t \right) -c _2x^{2v-1}\left( t \right) +\sigma \left( t \right)", r"If $x\left(t_0\right)\ge0$, $x\left(t\right)\ge0$ holds for $\forall t\ge t_0$."))
def check_lemma6(printed, ctx: Context) -> Result:
    """(Lemma6): at ``x = 0`` the field is ``sigma(t) > 0`` (sampled), and simulated trajectories stay ``>= 0``.

    Odd-ratio exponents ``2 mu - 1``, ``2 v - 1`` make ``x^r`` real and sign preserving.
    Field at 0: ``ctx.samples`` draws of ``mu`` (3, 5/3, 7/5, 9/7, 5, 7/3, 11/9), ``v``
    (3/5, 5/7, 7/9, 99/101, 9/11, 11/13, 5/9, 13/15), ``c_i`` in [0.1, 5], ``sigma`` in [1e-3, 10].
    Simulation: 2000 trajectories, classical RK4 (h = 1e-3, 3 s) from ``x0 in {0, 1e-9, U(0, 1.5)}``
    with ``sigma(t) = s0 (1 + 0.9 sin(w t + phi))``, ``v >= 7/9`` so that the step resolves the
    (non-Lipschitz) field near 0.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    n, rng = ctx.samples, ctx.rng
    f = lambdify_real([X6, C61, C62, MU6, V6, S6], printed)
    mu, v, den = _lemma6_params(rng, n)
    c1, c2 = 10 ** rng.uniform(-1, 0.7, n), 10 ** rng.uniform(-1, 0.7, n)
    sig = 10 ** rng.uniform(-3, 1, n)
    f0 = f(np.zeros(n), c1, c2, mu, v, sig, den=den)
    bad0 = ~(f0 > 0)
    m = 2000
    keep = np.flatnonzero(v >= 7 / 9 - 1e-12)[:m]
    m = keep.size
    mu_m, v_m, den_m, c1m, c2m = mu[keep], v[keep], den[keep], c1[keep], c2[keep]
    s0 = 10 ** rng.uniform(-1, 0.3, m)
    w, ph = rng.uniform(0.5, 5, m), rng.uniform(0, 2 * np.pi, m)
    x = np.where(np.arange(m) % 3 == 0, 0.0, np.where(np.arange(m) % 3 == 1, 1e-9, rng.uniform(0, 1.5, m)))

    def rhs(t, y):
        return f(y, c1m, c2m, mu_m, v_m, s0 * (1 + 0.9 * np.sin(w * t + ph)), den=den_m)

    h, xmin = 1e-3, np.inf
    for k in range(3000):
        t = k * h
        k1 = rhs(t, x)
        k2 = rhs(t + h / 2, x + h / 2 * k1)
        k3 = rhs(t + h / 2, x + h / 2 * k2)
        k4 = rhs(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        xmin = min(xmin, float(np.min(x)))  # over t > 0 (x0 = 0 for a third of them)
    method = f"field at x = 0 on {n} samples + {m} RK4 trajectories (h = 1e-3) on [0, 3]"
    note = ("the lemma's proof is the sign of the field at 0 (x^(2mu-1), x^(2v-1) vanish there since 2v - 1 > 0); "
            "(s3_22)'s forcing S z2 is not positive, so Lemma 6 does not cover the NN weights")
    if bad0.any():
        i = int(np.argmax(bad0))
        return Result("fail", method, float(-f0[i]), None, {"mu": mu[i], "v": v[i], "c_1": c1[i], "c_2": c2[i],
                                                            "sigma": sig[i], "field_at_0": float(f0[i])}, note=note)
    if not np.isfinite(xmin) or xmin < 0:
        return Result("fail", method, -xmin, None, {"min_x": xmin}, note=note)
    return Result("pass", method, 0.0, 0.0, note=note + f"; min x(t) over t in (0, 3] = {xmin:.3g}")


def printed_lemma7():
    """(Lemma7): ``(lhs, rhs)``.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    return (X7 * Y7, E7**A7 / A7 * sp.Abs(X7) ** A7 + 1 / (B7 * E7**B7) * sp.Abs(Y7) ** B7)


@claim("Lemma7", section="II-D (Lemma 7)", summary="Young's inequality",
       printed=printed_lemma7,
       latex=r"xy\le \frac{\varepsilon ^a}{a}\left| x \right|^a+\frac{1}{b\varepsilon ^b}\left| y \right|^b")
def check_lemma7(printed, ctx: Context) -> Result:
    """(Lemma7): Young's inequality with ``b`` from ``(a-1)(b-1) = 1``; equality cases pushed.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    lhs, rhs = printed
    n, rng = ctx.samples, ctx.rng
    # a in [1.05, 21] keeps |y|^b, eps^b finite in float64 (b <= 21)
    a = np.concatenate([rng.uniform(1.05, 10, n - n // 10), 10 ** rng.uniform(1, np.log10(21), n // 10)])
    b = 1 + 1 / (a - 1)
    eps = 10 ** rng.uniform(-1.5, 1.5, n)
    x = rng.choice([-1, 1], n) * 10 ** rng.uniform(-3, 3, n)
    y = rng.choice([-1, 1], n) * 10 ** rng.uniform(-3, 3, n)
    k = n // 5  # equality: (eps |x|)^a = (|y|/eps)^b, sign(y) = sign(x)
    y[:k] = np.sign(x[:k]) * eps[:k] * (eps[:k] * np.abs(x[:k])) ** (a[:k] / b[:k])
    args = [X7, Y7, E7, A7, B7]
    with np.errstate(all="ignore"):
        L = lambdify(args, lhs)(x, y, eps, a, b)
        R = lambdify(args, rhs)(x, y, eps, a, b)
    s = {"x": x, "y": y, "varepsilon": eps, "a": a, "b": b}
    c = inequality(L, R, s, rtol=1e-8)
    cond = sp.simplify(sp.solve(sp.Eq((A7 - 1) * (B7 - 1), 1), B7)[0] - A7 / (A7 - 1)) == 0
    ok = c.max_rel <= 1e-8 and c.finite and cond
    return Result("pass" if ok else "fail", f"sampled {n} points ({k} at equality)", None if ok else c.max_abs,
                  c.max_rel,
                  None if ok else c.worst,
                  note="(a-1)(b-1) = 1 <=> 1/a + 1/b = 1 (symbolic: " + ("yes" if cond else "no") + ")")


def printed_lemma8():
    """(Lemma8) for ``n = 3``: ``(lower, x^T M x, upper)``.

    Returns
    -------
    tuple
        The formula as printed (uncorrected).
    """
    nx = (X8.T * X8)[0, 0]
    return (LMIN * nx, (X8.T * M8 * X8)[0, 0], LMAX * nx)


@claim("Lemma8", section="II-D (Lemma 8)", summary="Rayleigh quotient bounds",
       printed=printed_lemma8,
       latex=(r"For $\forall x\in R$, the following inequality holds:", r"\lambda _{\min}\left( M \right) \left\| x \right\| ^2\le x^TMx\le \lambda _{\max}\left( M \right) \left\| x \right\| ^2"))
def check_lemma8(printed, ctx: Context) -> Result:
    """(Lemma8) (Rayleigh): holds for symmetric ``M`` and ``x in R^n`` (printed "x in R");
    a non-symmetric ``M`` with real eigenvalues breaks it.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    n, rng = ctx.samples, ctx.rng
    A = rng.normal(size=(n, 3, 3)) * 10 ** rng.uniform(-2, 2, (n, 1, 1))
    M = 0.5 * (A + np.swapaxes(A, 1, 2))
    x = rng.normal(size=(n, 3)) * 10 ** rng.uniform(-2, 2, (n, 1))
    k = n // 5  # equality: x along an extreme eigenvector
    w, U = np.linalg.eigh(M[:k])
    pick = rng.integers(0, 2, k) * 2
    x[:k] = U[np.arange(k), :, pick] * 10 ** rng.uniform(-2, 2, (k, 1))
    (lo, mid, up), vals = _lemma8_eval(printed, M, x)
    s = {"lambda_min": vals["lambda_min"], "lambda_max": vals["lambda_max"]}
    c1 = inequality(lo, mid, s, rtol=1e-9)
    c2 = inequality(mid, up, s, rtol=1e-9)
    holds = c1.max_rel <= 1e-9 and c2.max_rel <= 1e-9 and c1.finite and c2.finite
    # necessity of symmetry: upper-triangular M (real eigenvalues = diagonal), x = (1, 1, 1)
    T = np.triu(rng.normal(size=(2000, 3, 3)))
    xt = rng.normal(size=(2000, 3))
    (lo2, mid2, up2), v2 = _lemma8_eval(printed, T, xt)
    viol = np.maximum(mid2 - up2, lo2 - mid2) / (np.abs(mid2) + np.abs(up2) + np.abs(lo2))
    j = int(np.nanargmax(viol))
    cx = {"M": np.round(T[j], 3).tolist(), "x": np.round(xt[j], 3).tolist(), "xTMx": float(mid2[j]),
          "bounds": [float(lo2[j]), float(up2[j])]}
    method = f"sampled {n} symmetric 3x3 M ({k} with x on an extreme eigenvector) + 2000 upper-triangular M"
    if not holds:
        w_ = c1 if c1.max_rel > c2.max_rel else c2
        return Result("fail", method, w_.max_abs, w_.max_rel, w_.worst)
    return Result("conditional", method, None, max(c1.max_rel, c2.max_rel),
                  counterexample=cx if viol[j] > 0 else None,
                  condition="M real symmetric and x in R^n (printed: x in R, M unrestricted); both hold where the "
                            "paper uses it (M_x, Property 1)",
                  note=f"non-symmetric M with real eigenvalues violates it (worst rel {viol[j]:.3g})")

not_applicable('invariance of x >= 0 along ODE trajectories: no pointwise inequality',
               'Lemma6')


@certificate("Lemma7")
def certify_lemma7(printed):
    """(Lemma7) at ``a = 2, 3`` (``b = a/(a-1)``) and ``varepsilon = 1/2, 1, 2`` on ``|x|, |y| <= 2`` (equality
    holds on a curve inside: partial at best).

    Parameters
    ----------
    printed : object
        ``(lhs, rhs)``, or a planted error in their place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    lhs, rhs = printed
    u, v = coord("x"), coord("y")
    out = []
    for a in (sp.Integer(2), sp.Integer(3)):
        for e in (sp.Rational(1, 2), sp.Integer(1), sp.Integer(2)):
            dom = Domain(f"x, y real, a = {a}, b = a/(a-1), varepsilon = {e}; bounded part |x|, |y| <= 2",
                         ((u, -2.0, 2.0), (v, -2.0, 2.0)), subs={X7: u, Y7: v},
                         fixed={A7: a, B7: a / (a - 1), E7: e})
            out.append(Problem(f"a = {a}, varepsilon = {e}", dom, lhs - rhs))
    return out


@certificate("Lemma8")
def certify_lemma8(printed):
    """(Lemma8) under its condition (``M`` real symmetric, ``x in R^3``): by the spectral theorem ``M = Q D Q^T``
    with ``Q`` orthogonal, and ``x^T M x = y^T D y``, ``||x|| = ||y||`` for ``y = Q^T x``; so the claim is
    certified for ``M = D = diag(l, l + d1, l + d1 + d2)`` (``d_i >= 0``, ``lambda_min = l``,
    ``lambda_max = l + d1 + d2``) and all ``y``: both bounds on a box (homogeneous in ``y``: the box covers
    every ray).

    Parameters
    ----------
    printed : object
        ``(lower, x^T M x, upper)``, or a planted error in their place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    lo, mid, up = printed
    l_, d1, d2 = coord("l"), sp.Symbol("d1", nonnegative=True), sp.Symbol("d2", nonnegative=True)
    ys = [coord(f"y{i + 1}") for i in range(3)]
    diag = [l_, l_ + d1, l_ + d1 + d2]
    subs = {**{M8[i, j]: (diag[i] if i == j else sp.Integer(0)) for i in range(3) for j in range(3)},
            **dict(zip(list(X8), ys)), LMIN: l_, LMAX: l_ + d1 + d2}
    dom = Domain("M real symmetric (eigenbasis: M = diag(l, l + d1, l + d1 + d2), d_i >= 0), x = y in R^3; "
                 "bounded part l in [-1, 1], d_i in [0, 1], |y_i| <= 1",
                 ((l_, -1.0, 1.0), (d1, 0.0, 1.0), (d2, 0.0, 1.0), *((y, -1.0, 1.0) for y in ys)), subs=subs)
    out = []
    for name, r in (("lambda_min ||x||^2 <= x^T M x", lo - mid), ("x^T M x <= lambda_max ||x||^2", mid - up)):
        rr = sp.expand(dom.substitute(r))
        parts = _gain_parts_lin(rr, (d1, d2))
        if parts is None:  # not linear in the gaps (a planted error): the whole box
            out.append(Problem(name, dom, r))
            continue
        for g, part in parts.items():
            ps = sorted(part.free_symbols, key=str)
            if not ps:
                part = part + 0 * ys[0]
                ps = [ys[0]]
            # each part is a quadratic form in y, 0 at y = 0 (second-order form there)
            out.append(Problem(f"{name}, part of {g}", Domain(dom.text + f"; residual = d1 A + d2 B (symbolic, l "
                                                               f"cancels), part of {g}", tuple((y, -1.0, 1.0) for y in ps)),
                               part, touch=({y: 0 for y in ps},)))
    return out


def _gain_parts_lin(r, gains):
    """``{g: part}`` with ``r = sum g part``, the parts free of the gains (symbolic), else ``None``."""
    parts = {g: sp.diff(r, g) for g in gains}
    if any(p.free_symbols & set(gains) for p in parts.values()):
        return None
    return parts if sp.expand(r - sum(g * p for g, p in parts.items())) == 0 else None
