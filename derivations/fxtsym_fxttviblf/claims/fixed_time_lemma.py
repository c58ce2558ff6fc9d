"""Claims of Lemma 1 (practical fixed-time stability): the settling-time bound and the residual set.

Checked by integrating the comparison system ``Vdot = -alpha V^p - beta V^q + sigma`` from
seeded initial values (quadrature of the entry time, cross-checked by an ODE solver).
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result, inequality, lambdify
from fxtsym_fxttviblf.claims._helpers import not_applicable


AL, BE, PC, QC, SG, VV, VAR = sp.symbols("alpha beta p_c q_c sigma v V", positive=True)


def _lemma1_samples(ctx: Context, n=None):
    n = ctx.samples if n is None else n
    rng = ctx.rng
    return {"alpha": 10 ** rng.uniform(-1, 1, n), "beta": 10 ** rng.uniform(-1, 1, n),
            "p_c": rng.uniform(1.1, 5.0, n), "q_c": rng.uniform(0.05, 0.95, n),
            "sigma": 10 ** rng.uniform(-4, 1, n), "v": np.concatenate([rng.uniform(0.05, 0.99, n - n // 20),
                                                                       1 - 10 ** rng.uniform(-6, -2, n // 20)])}


def _hdot(V, s):
    """Right-hand side ``-alpha V^p - beta V^q + sigma`` of the comparison ODE (eq8)."""
    return -s["alpha"] * V ** s["p_c"] - s["beta"] * V ** s["q_c"] + s["sigma"]


def _equilibrium(s):
    """Root of ``alpha V^p + beta V^q = sigma`` (bisection in log V, vectorised)."""
    lo = np.full(s["alpha"].shape, -700.0)
    hi = np.full(s["alpha"].shape, 50.0)
    for _ in range(90):
        mid = 0.5 * (lo + hi)
        pos = _hdot(np.exp(mid), s) > 0
        lo, hi = np.where(pos, mid, lo), np.where(pos, hi, mid)
    return np.exp(hi)


def entry_time(vset, s, *, chunk: int = 8000, panels: int = 24, nodes: int = 8):
    """Time for ``dV/dt = -alpha V^p - beta V^q + sigma`` to fall from ``V0 = inf`` to ``vset``.

    ``T = int_{vset}^{inf} dV / (alpha V^p + beta V^q - sigma)`` in ``y = ln V`` by composite
    Gauss-Legendre on two cosine-graded meshes (below/above ``V_c = (beta/alpha)^(1/(p-q))``), each
    spanning 40 e-folds of the integrand; the skipped ends are bounded above (conservatively
    added). ``inf`` where ``vset`` is not above the equilibrium (the set is never reached).

    Parameters
    ----------
    vset : numpy.ndarray
        Target value of ``V`` per sample.
    s : dict
        ``alpha, beta, p, q, sigma`` per sample.
    chunk : int, optional
        Samples per vectorised block.
    panels : int, optional
        Graded quadrature panels.
    nodes : int, optional
        Gauss-Legendre nodes per panel.

    Returns
    -------
    numpy.ndarray
        The entry time per sample (``inf`` where ``vset`` is never reached).
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    xi = (np.arange(panels)[:, None] + 0.5 * (x[None, :] + 1)) / panels  # in (0, 1)
    wxi = np.broadcast_to(w[None, :] / (2 * panels), xi.shape)
    xi, wxi = xi.ravel(), wxi.ravel()
    g, dg = (1 - np.cos(np.pi * xi)) / 2, np.pi * np.sin(np.pi * xi) / 2  # fine at both ends of each mesh
    n = vset.size
    T = np.empty(n)
    veq = _equilibrium(s)
    for c0 in range(0, n, chunk):
        sl = slice(c0, min(n, c0 + chunk))
        a, b, p, q, sg, v = (s[k][sl] for k in ("alpha", "beta", "p_c", "q_c", "sigma", "v"))
        y0 = np.log(vset[sl])
        yc = np.log(b / a) / (p - q)
        ylo = np.maximum(y0, yc - 40 / (1 - q))
        ym = np.maximum(y0, yc)
        yhi = ym + 40 / (p - 1)
        tot = np.zeros(y0.size)
        for ya, yb in ((ylo, ym), (ym, yhi)):
            L = (yb - ya)[:, None]
            y = ya[:, None] + L * g[None, :]
            V = np.exp(y)
            with np.errstate(all="ignore"):
                h = a[:, None] * V ** p[:, None] + b[:, None] * V ** q[:, None] - sg[:, None]
                f = V / h
            tot += (f * L * dg[None, :] * wxi[None, :]).sum(axis=1)
        # skipped ends: below ylo the set is not yet reached only if ylo > y0; bounded by dV/(v beta V^q)
        skip_lo = np.where(ylo > y0, np.exp((1 - q) * ylo) / (v * b * (1 - q)), 0.0)
        tail = np.exp((1 - p) * yhi) / (v * a * (p - 1))
        T[sl] = tot + skip_lo + tail
    return np.where(vset > veq * (1 + 1e-12), T, np.inf)


def _eval_l1(expr, s):
    args = [AL, BE, PC, QC, SG, VV]
    return lambdify(args, expr)(*[s[str(a)] for a in args])


def _lemma1_ode_crosscheck(s, vset, k: int = 3) -> str:
    """Entry time by an ODE solver (LSODA, in ``y = ln V``) vs the quadrature, from ``V0 = 1e6 V_set``."""
    from scipy.integrate import solve_ivp

    errs = []
    idx = np.flatnonzero((vset > 1e-6) & (vset < 1e6))[:k]
    for i in idx:
        a, b, p, q, sg = (float(s[key][i]) for key in ("alpha", "beta", "p_c", "q_c", "sigma"))
        y_end = float(np.log(vset[i]))
        y0 = y_end + np.log(1e6)

        def rhs(t, y):
            return [-a * np.exp((p - 1) * y[0]) - b * np.exp((q - 1) * y[0]) + sg * np.exp(-y[0])]

        def hit(t, y):
            return y[0] - y_end
        hit.terminal = True
        r = solve_ivp(rhs, (0, 1e4), [y0], method="LSODA", rtol=1e-10, atol=1e-12, events=hit)
        if not (r.success and r.t_events[0].size):
            return "LSODA cross-check did not reach the set"
        sub = {kk: np.array([s[kk][i]]) for kk in s}
        t_q = float(entry_time(np.array([vset[i]]), sub)[0] - entry_time(np.exp([y0]), sub)[0])
        errs.append(abs(float(r.t_events[0][0]) - t_q) / t_q)
    if not errs:
        return "no sample with 1e-6 < V_set < 1e6 for the LSODA cross-check"
    return f"quadrature vs LSODA on {len(errs)} samples (V0 = 1e6 V_set): max rel diff {max(errs):.1g}"


def printed_lemma1_tmax():
    """(Lemma1) ``T_max``.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return 1 / (AL * VV * (PC - 1)) + 1 / (BE * VV * (1 - QC))


@claim("Lemma1", section="II-D (Lemma 1)", summary="practical fixed-time: settling-time bound",
       printed=printed_lemma1_tmax,
       latex=(r"\dot{V}\left( x \right) \le -\alpha V^{p_c}\left( x \right) -\beta V^{q_c}\left( x \right) + \sigma", r"T\le T_{\max}:=\frac{1}{\alpha v \left( p_c-1 \right)}+\frac{1}{\beta v\left( 1-{q_c} \right)}"))
def check_lemma1(printed, ctx: Context) -> Result:
    """(Lemma1): time to reach the residual set ``<= T_max`` from ``V(0) = inf`` (worst case),
    for the comparison ODE ``dV/dt = -alpha V^p - beta V^q + sigma``.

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
    s = _lemma1_samples(ctx)
    vset = _eval_l1(printed_lemma1_set(), s)
    T = entry_time(vset, s)
    tmax = _eval_l1(printed, s)
    c = inequality(T, tmax, s, rtol=0.0)
    ratio = T / tmax
    method = (f"Gauss-Legendre of dt = dV/(alpha V^p + beta V^q - sigma) from V0 = inf to the printed set; "
              f"{T.size} samples (alpha, beta in [0.1, 10], p in (1.1, 5), q in (0.05, 0.95), "
              "sigma in [1e-4, 10], v in (0.05, 1))")
    ok = bool(np.all(np.isfinite(T)) and np.all(T <= tmax * (1 + 1e-9)))
    note = f"max T/T_max = {np.nanmax(ratio):.4g} (the bound is not tight)"
    if not ok:
        i = int(np.argmax(np.where(np.isfinite(ratio), ratio, np.inf)))
        return Result("fail", method, c.max_abs, c.max_rel, {**{k: float(v[i]) for k, v in s.items()},
                      "T": float(T[i]), "T_max": float(tmax[i])}, note=note)
    # cross-check the quadrature on a few samples with an ODE solver (log variable, from V0 = 1e8)
    return Result("pass", method, 0.0, 0.0, note=note + "; " + _lemma1_ode_crosscheck(s, vset))


def printed_lemma1_set():
    """Radius of the residual set ``Omega_x`` of Lemma 1.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return sp.Min((SG / (AL * (1 - VV))) ** (1 / PC), (SG / (BE * (1 - VV))) ** (1 / QC))


@claim("Lemma1.set", section="II-D (Lemma 1)", summary="residual set reached and invariant",
       printed=printed_lemma1_set,
       latex=(r"\dot{V}\left( x \right) \le -\alpha V^{p_c}\left( x \right) -\beta V^{q_c}\left( x \right) + \sigma", r"\varOmega _x=\left\{ x|V\left( x \right) \le \min \left\{ \left[ \frac{\sigma}{\alpha \left( 1-v \right)} \right] ^{\frac{1}{p_c}},\left[ \frac{\sigma}{\beta \left( 1-v \right)} \right] ^{\frac{1}{{q_c}}} \right\} \right\}"))
def check_lemma1_set(printed, ctx: Context) -> Result:
    """Lemma 1's residual set: reached in finite time and invariant (``dV/dt < 0`` on and above its boundary).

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
    s = _lemma1_samples(ctx)
    vset = _eval_l1(printed, s)
    on = _hdot(vset, s)
    above = _hdot(vset * (1 + 10 ** ctx.rng.uniform(-9, 3, vset.size)), s)
    scale = s["alpha"] * vset ** s["p_c"] + s["beta"] * vset ** s["q_c"] + s["sigma"]
    viol = np.maximum(on, above) / scale
    viol = np.where(np.isfinite(viol) & (vset > 0), viol, np.inf)
    i = int(np.argmax(viol))
    method = f"sign of dV/dt on the boundary and at random V above it; {vset.size} samples"
    if viol[i] < 0:
        return Result("pass", method, 0.0, 0.0,
                      note=f"max (dV/dt)/scale on the boundary = {np.max(on / scale):.3g} < 0; v = 1 makes the set "
                           "all of V >= 0 (division by 1 - v = 0), the statement is then vacuous")
    return Result("fail", method, float(max(on[i], above[i])), float(viol[i]),
                  {**{k: float(v[i]) for k, v in s.items()}, "V_set": float(vset[i])},
                  note="dV/dt >= 0 at or above the printed boundary: not invariant / not reached")


not_applicable('a settling time of the comparison ODE (quadrature of the entry time): no pointwise inequality',
               'Lemma1')


@certificate("Lemma1.set")
def certify_lemma1_set(printed):
    """(Lemma1.set): ``dV/dt = -alpha V^p - beta V^q + sigma < 0`` on the printed boundary, at the paper's
    ``p_c = 3, q_c = 99/101`` (above it too: ``dV/dt`` decreases in ``V``, by SymPy's sign rules). The boundary
    ``min(A, B)`` is ``A`` or ``B``: each branch is certified over the whole box, so no case condition is
    needed. Homogeneous of degree 1 in ``(alpha, beta, sigma)``: slice ``sigma = 1``, ``alpha, beta in
    [1e-2, 1e2]`` (log coordinates), ``v in [0.01, 0.99]``.

    Parameters
    ----------
    printed : object
        The printed radius of the set, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    a, b = coord("log_alpha"), coord("log_beta")
    w = sp.Symbol("one_minus_v", positive=True)  # positive: SymPy then simplifies (c/(alpha (1 - v)))^(1/p)^p
    fixed = {PC: sp.Integer(3), QC: sp.Rational(99, 101)}
    hdot = (-AL * VAR**PC - BE * VAR**QC + SG).xreplace(fixed)
    if not (-sp.diff(hdot, VAR)).is_positive:
        raise ValueError("dV/dt is not decreasing in V")
    vset = sp.sympify(printed).xreplace(fixed)
    branches = list(vset.args) if isinstance(vset, sp.Min) else [vset]
    out = []
    for k, br in enumerate(branches):
        dom = Domain("alpha, beta, sigma > 0, 0 < v < 1, p_c = 3, q_c = 99/101, V = V_set (branch "
                     f"{k + 1} of the min); slice sigma = 1, alpha, beta in [1e-2, 1e2], v in [0.01, 0.99]",
                     ((a, -4.61, 4.61), (b, -4.61, 4.61), (w, 0.01, 0.99)),
                     subs={AL: sp.exp(a), BE: sp.exp(b), SG: sp.Integer(1)})
        out.append(Problem(f"dV/dt < 0 at V = branch {k + 1}", dom, hdot.xreplace({VAR: br}).xreplace({VV: 1 - w}), kind="lt",
                           cone=(AL, BE, SG)))
    return out
