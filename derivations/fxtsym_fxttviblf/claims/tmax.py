"""Claim of Theorem 2's settling-time bound T_max (Lemma 1 with (s3_38)).

The printed bound is compared with the exact reach time of the comparison system (graded
quadrature) and with the Gamma-function settling time at sigma = 0.
"""
from __future__ import annotations

import numpy as np

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _equal_result, _ev, _exponents, _first_failure, _ineq_result, _loguni, lemma3_n2, not_applicable
from fxtsym_fxttviblf.claims._symbols import AL_C, BE_C, P, Q, VV
from fxtsym_fxttviblf.claims.backstepping_v1 import PRINTED_S3_1111
from fxtsym_fxttviblf.claims.backstepping_v2_bound import PRINTED_S3_17
from fxtsym_fxttviblf.claims.nn_theorem import PRINTED_S3_38
from fxtsym_fxttviblf.claims.nn_v3_bound import PRINTED_S3_31


def lemma1_tmax():
    """Lemma 1's (Lemma1) T_max, retyped from Section II (the statement Section III invokes).

    Returns
    -------
    sympy.Expr
    """
    return 1 / (AL_C * VV * (P - 1)) + 1 / (BE_C * VV * (1 - Q))


def _graded_from(f, c, length, direction, *, w0: float, panels: int, nodes: int, chunk: int = 8192):
    """``int`` of ``f(s, idx)`` over ``[c, c + length]`` (``direction=+1``) or ``[c - length, c]`` by
    Gauss-Legendre on panels whose width doubles away from ``c`` (resolves a feature at ``c`` and long
    smooth tails); ``idx`` are the sample indices of the rows of ``s``. Chunked for cache locality."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    k = np.arange(panels)
    a0, b0 = w0 * (2.0**k - 1.0), w0 * (2.0 ** (k + 1) - 1.0)
    out = np.zeros(c.size)
    for start in range(0, c.size, chunk):
        sl = slice(start, start + chunk)
        L = length[sl, None]
        a_, b_ = np.minimum(a0[None], L), np.minimum(b0[None], L)
        u = a_[..., None] + (b_ - a_)[..., None] * (0.5 * (x + 1.0))
        s = c[sl, None, None] + direction * u
        out[sl] = (f(s, sl) * ((b_ - a_)[..., None] * (0.5 * w))).sum((1, 2))
    return out


def reach_time(a, b, p, q, sigma, v, *, w0: float = 0.05, nodes: int = 5):
    """Time for ``Vdot = -a V^p - b V^q + sigma`` to reach Lemma 1's residual set from ``V0 = inf``.

    ``t = int_{V_res}^{inf} dV / (a V^p + b V^q - sigma) = int ds / (a e^{(p-1)s} + b e^{(q-1)s} - sigma e^{-s})``
    (``s = ln V``), by Gauss-Legendre on panels graded away from the knee ``V_k = (b/a)^{1/(p-q)}`` and from
    ``V_res``, up to where the remaining tails, bounded analytically by ``1e-13`` of the sigma = 0 settling
    time, are added. Vectorised. Returns ``(t, V_res)``.

    Parameters
    ----------
    a : numpy.ndarray
        ``alpha`` per sample.
    b : numpy.ndarray
        ``beta`` per sample.
    p : numpy.ndarray
        ``p_c > 1``.
    q : numpy.ndarray
        ``0 < q_c < 1``.
    sigma : numpy.ndarray
        ``sigma >= 0``.
    v : numpy.ndarray
        Lemma 1's ``0 < v < 1``.
    w0 : float, optional
        Width of the first graded panel.
    nodes : int, optional
        Gauss-Legendre nodes per panel.

    Returns
    -------
    numpy.ndarray
        Reach time per sample.
    """
    a, b, p, q, sigma, v = (np.asarray(x, float).reshape(-1) for x in np.broadcast_arrays(a, b, p, q, sigma, v))
    pos = sigma > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        vres = np.where(pos, np.minimum((sigma / (a * (1 - v))) ** (1 / p), (sigma / (b * (1 - v))) ** (1 / q)), 0.0)
        sr = np.where(pos, np.log(vres), -np.inf)
    scale = 1e-13 * tmax_gamma(a, b, p, q)
    sk = np.log(b / a) / (p - q)
    # V0 = e^hi: tail int_{V0}^inf <= V0^{1-p}/(a(p-1)) / (1 - sigma/(a V0^p)) <= 2 scale
    hi = np.maximum(np.maximum(sk, sr), -np.log(scale * a * (p - 1)) / (p - 1))
    with np.errstate(divide="ignore"):
        hi = np.maximum(hi, np.log(np.where(pos, 2 * sigma / a, 1e-300)) / p)
    # sigma = 0: below e^lo the rest is <= e^{(1-q) lo}/(b(1-q)) = scale
    lo = np.log(scale * b * (1 - q)) / (1 - q)

    def f(s, idx):
        A_, B_, P_, Q_, S_ = (x[idx, None, None] for x in (a, b, p, q, sigma))
        with np.errstate(over="ignore", invalid="ignore"):
            den = A_ * np.exp((P_ - 1) * s) + B_ * np.exp((Q_ - 1) * s)
            return 1.0 / (den - np.where(S_ > 0, S_ * np.exp(-s), 0.0))

    def piece(mask, c, length, direction):
        out = np.zeros(a.size)
        idx = np.flatnonzero(mask)
        if idx.size:
            # enough doubling panels to cover the longest piece
            panels = int(np.ceil(np.log2(np.max(length[idx]) / w0 + 1.0))) + 1
            out[idx] = _graded_from(lambda s, sl: f(s, idx[sl]), c[idx], length[idx], direction,
                                    w0=w0, panels=panels, nodes=nodes)
        return out

    start = np.maximum(sk, np.where(pos, sr, -np.inf))
    t = piece(np.ones(a.size, bool), start, hi - start, 1.0)       # [max(V_k, V_res), V0]
    below = ~pos | (sr < sk)
    bottom = np.where(pos, sr, lo)  # sigma > 0: from V_res itself (no analytic head there)
    mid = np.where(pos, 0.5 * (bottom + sk), bottom)
    t += piece(below, sk, sk - mid, -1.0)                          # [mid, V_k] graded from the knee
    t += piece(below & pos, bottom, mid - bottom, 1.0)             # [V_res, mid] graded from V_res
    tail = np.exp((1 - p) * hi) / (a * (p - 1)) / (1 - sigma * np.exp(-p * hi) / a)
    head = np.where(below & ~pos, np.exp((1 - q) * lo) / (b * (1 - q)), 0.0)
    return t + tail + head, vres


def tmax_gamma(a, b, p, q):
    """Exact settling time of ``Vdot = -a V^p - b V^q`` from ``V0 = inf`` (sigma = 0).

    Parameters
    ----------
    a : array_like
        ``alpha``.
    b : array_like
        ``beta``.
    p : array_like
        ``p_c``.
    q : array_like
        ``q_c``.

    Returns
    -------
    numpy.ndarray
        The settling time.
    """
    from scipy.special import gamma

    m = (1 - q) / (p - q)
    return gamma(m) * gamma(1 - m) / ((p - q) * a**m * b ** (1 - m))


def _tmax_samples(ctx: Context) -> dict:
    """Sampled gains -> lambda1..6 ((s3_1111), (s3_17) with lambda_max(M_x), (s3_31)) -> alpha, beta (s3_38)."""
    rng = ctx.rng
    n = ctx.samples
    p, q = _exponents(rng, n, (0.05, 0.95), (1.1, 4.0))
    nn, ll = rng.integers(1, 5, n).astype(float), rng.integers(1, 17, n).astype(float)
    g = {k: _loguni(rng, -3, 3, n) for k in ("theta1", "theta2", "lmin_k2", "lmin_k3", "k4", "k5")}
    g.update(lmax_M=_loguni(rng, -2, 3, n), n=nn, l=ll, p=p, q=q, n2=lemma3_n2(q))
    lam = {"lambda1": PRINTED_S3_1111["lambda1"], "lambda2": PRINTED_S3_1111["lambda2"], **PRINTED_S3_17,
           **PRINTED_S3_31}
    s = dict(g, **{k: _ev(v, g) for k, v in lam.items()})
    s["alpha_c"], s["beta_c"] = _ev(PRINTED_S3_38["alpha"], s), _ev(PRINTED_S3_38["beta"], s)
    s["sigma"] = np.where(rng.random(n) < 0.2, 0.0, _loguni(rng, -6, 1, n))
    s["v"] = np.where(rng.random(n) < 0.2, 1.0 - _loguni(rng, -6, -2, n), rng.uniform(0.02, 0.98, n))
    s["v"] = np.where(s["sigma"] == 0, np.where(rng.random(n) < 0.5, 1.0, s["v"]), s["v"])
    return s


def printed_tmax():
    """Section III's closing T_max (Lemma 1 with (s3_38)'s alpha, beta).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return 1 / (AL_C * VV * (P - 1)) + 1 / (BE_C * VV * (1 - Q))


@claim("sec3.Tmax", section="III (Theorem 2)", summary="fixed-time bound of Theorem 2 (Lemma 1 with (s3_38))",
       printed=printed_tmax,
       latex=r"T\le T_{\max}:=\frac{1}{\alpha v \left( {p_c}-1 \right)}+\frac{1}{\beta v \left( 1-{q_c} \right)}")
def check_tmax(printed, ctx: Context) -> Result:
    """Section III's T_max: identical to Lemma 1's, and bounds the reach time of the comparison ODE.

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
    s = _tmax_samples(ctx)
    T = _ev(printed, s)
    same = _equal_result(T, _ev(lemma1_tmax(), s), s, method="identical to Lemma 1's T_max with (s3_38)'s alpha, beta")
    t, vres = reach_time(s["alpha_c"], s["beta_c"], s["p"], s["q"], s["sigma"], s["v"])
    valid = _ineq_result(t, T, s, method=("reach time of the residual set of Vdot = -alpha V^p - beta V^q + sigma "
                                          "from V0 = inf (quadrature of dt/dV) <= T_max"))
    ratio = t / T
    zero = s["sigma"] == 0
    g = tmax_gamma(s["alpha_c"][zero], s["beta_c"][zero], s["p"][zero], s["q"][zero])
    gerr = float(np.max(np.abs(t[zero] - g) / g)) if zero.any() else float("nan")
    note = (f"reach time / T_max <= {ratio.max():.3g} (median {np.median(ratio):.3g}); quadrature vs the exact "
            f"Gamma-function settling time at sigma = 0: max rel err {gerr:.2g}")
    return _first_failure([same, valid], method=valid.method, note=note)


not_applicable('a settling time of an ODE (reach time of the residual set): no pointwise inequality',
               'sec3.Tmax')
