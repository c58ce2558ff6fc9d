"""The barrier core and the stabilising function of the export, written from the symbolic core (issue 20).

The simulator's law (:func:`fxtsym.laws.stabilising.design_function`) evaluates the paper's barrier core
:func:`fxtsym.blf.tviblf_sx` and takes ``dalpha`` by CasADi forward AD through all of it. Near ``z1 = 0`` that
core sums the Taylor series of ``g``, whose ``order`` coefficients are each a rational function of ``x_r``
and ``k_c``, and AD through them was most of the exported step's arithmetic. What ``export-c`` writes
instead (the simulator is left as it is, so its numbers do not move):

* **the near branch in two universal series.** Every logarithm of the derivation's ``V``, ``rho`` and
  ``omega`` is ``log1p(w_i)`` with ``w_i`` proportional to ``z1`` (``w_0 = -z1/a``, ``w_1 = z1/b`` for (s3_2),
  ``a = k_c - x_r``, ``b = k_c + x_r``). SymPy substitutes the exact identity ``log1p(w) = w + w^2 m(w)``
  and cancels: ``V``, ``rho``, ``omega`` become rational functions of ``z1, a, b`` linear in
  ``m_i = m(w_i)``, with no ``z1`` left in a denominator (checked), e.g.
  ``rho = (a + b)^2/(4ab) - z1 (a + b)/(4a^2) m_0 + z1 (a + b)/(4b^2) m_1``. ``m`` is one fixed series,
  ``m(w) = sum_j (-1)^(j+1) w^j / (j+2)``, summed to :func:`series_terms` terms on ``|w| <= tau`` (the
  near region ``|z1| < tau (k_c - |x_r|)`` gives ``|w_i| <= tau``): a Horner chain of constants instead
  of ``3 order`` coefficient functions of ``x_r, k_c``.
* **alpha's rate from the core's rates.** The core returns ``rho``, ``omega`` and their time derivatives
  along ``dz1, dx_r, dk_c``; ``dalpha`` is the chain rule over ``alpha(eta1, x_r, dx_r, k_c, dk_c, rho,
  omega)``, whose own arithmetic (a few products and the fixed-time powers) is differentiated by
  :func:`casadi.jtimes` with ``rho``, ``omega`` as independent symbols. The near branch's rates are forward AD
  through SymPy's short near forms (:data:`NEAR_RATES`; SymPy's own derivatives of them, the independent
  check, measured 330 instructions per axis against 284); the far branch's are forward AD through the
  derivation's closed forms, as in the simulator (SymPy's partials of the closed forms, expanded by
  ``_tidy``, measured 662 instructions for the design against 512: they do not share the logarithms).
  Measured on fxt-nn's design (both axes): 1675 -> 1081 instructions in full, 1394 -> 793 with every axis
  on the near branch, 516 -> 512 with none.

Truncation: with ``N`` terms the series of ``m`` and of ``m'`` leave at most
``tau^N/((N+2)(1-tau))`` and ``tau^(N-1)/(1-tau)`` (geometric tails), relative to ``|m| >= 1/2 - tau/(3(1-tau))``
and ``|m'| >= 1/3 - tau/(1-tau)``; :func:`series_terms` takes the smallest ``N`` with both below ``2^-53``
(``N = 10`` for the paper's ``blf_tau = 0.01``). The closed forms (far branch) are the derivation's, as in the
simulator's core.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca

__all__ = ["EXPORT_CORE", "series_terms", "series_bounds", "core_function", "export_design"]

#: the export's stabilising function from the symbolic core (``False``: the simulator's design Function, AD)
EXPORT_CORE = True

#: outputs of :func:`core_function`, in order
CORE_OUTPUTS = ("rho", "omega", "gain", "V", "drho", "domega")

_EPS = 2.0 ** -53
#: the near branch's rates: "ad" (forward AD through SymPy's near forms, 284 instructions per axis for the
#: paper's core) or "sympy" (SymPy's derivatives of the near forms, 330; kept as the independent check)
NEAR_RATES = "ad"


def series_bounds(terms: int, tau: float) -> tuple:
    """Relative truncation bounds of ``m`` and ``m'`` summed to ``terms`` terms on ``|w| <= tau``.

    Parameters
    ----------
    terms : int
        Terms ``j < terms`` of ``m(w) = sum_j (-1)^(j+1) w^j/(j+2)`` (and their derivatives for ``m'``).
    tau : float
        Largest ``|w|`` (``0 < tau < 1/4``).

    Returns
    -------
    tuple of float
        ``(bound for m, bound for m')``: the geometric tail over the smallest ``|m|`` (``|m'|``) on the disc.
    """
    t = float(tau)
    m_min = 0.5 - t / (3 * (1 - t))
    dm_min = 1.0 / 3 - t / (1 - t)
    return (t ** terms / ((terms + 2) * (1 - t)) / m_min, t ** (terms - 1) / (1 - t) / dm_min)


def series_terms(tau: float, rel: float = _EPS) -> int:
    """Smallest number of terms with both :func:`series_bounds` at most ``rel``.

    Parameters
    ----------
    tau : float
        Largest ``|w|`` of the near branch (the core's ``blf_tau``), ``0 < tau < 1/4``.
    rel : float
        Relative truncation allowed (default ``2^-53``).

    Returns
    -------
    int

    Raises
    ------
    ValueError
        ``tau`` outside ``(0, 1/4)`` (beyond it the bounds do not hold).
    """
    if not 0 < tau < 0.25:
        raise ValueError(f"blf_tau must lie in (0, 0.25) for the export's near series, got {tau!r}")
    n = 2
    while max(series_bounds(n, tau)) > rel:
        n += 1
    return n


def _horner(coeffs, x):
    out = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        out = out * x + c
    return out


def _linear_parts(expr, M):
    """``(e0, [e_i])`` with ``expr = e0 + sum_i M_i e_i`` (``expr`` linear in the symbols ``M``)."""
    import sympy as sp

    parts = [sp.diff(expr, Mi) for Mi in M]
    if any(p.has(*M) for p in parts):
        raise ValueError("the near form is not linear in the series values m_i")
    return expr.subs({Mi: 0 for Mi in M}), parts


def _clean(expr):
    import sympy as sp

    return sp.factor(sp.cancel(sp.together(expr)))


@lru_cache(maxsize=8)
def _sympy_core():
    """SymPy near forms of the paper's core and their time derivatives (see the module docstring).

    In the distances ``a = k_c - x_r``, ``b = k_c + x_r`` to the poles (``x_r = (b - a)/2``,
    ``k_c = (a + b)/2``, exact), where the near forms are shortest. Returns ``(syms, w, M, Mp, near)``:
    ``syms = (z1, a, b, dz1, da, db)``, the ``log1p`` arguments ``w_i`` in them, the symbols ``m_i``,
    ``m'_i``, and ``near[name]`` for ``rho, omega, V`` (``e0 + sum_i m_i e_i``) and ``drho, domega`` (the
    total time derivatives ``sum_s de/ds ds/dt + sum_i de/dm_i m'_i dw_i/dt``, with ``dz1, da, db`` the rates
    of ``z1, a, b``), each as ``(e0, {symbol: coefficient})``, every coefficient factored.
    """
    import sympy as sp
    from sympy.codegen.cfunctions import log1p

    from fxtsym import blf

    d = blf.derive_paper(order=2, limits=False)
    z, xr, k = blf.Z1, blf.X_R, blf.K_C
    a, b = sp.symbols("a b", positive=True)
    dz, da, db = sp.symbols("dz1 da db", real=True)
    ab = {xr: (b - a) / 2, k: (a + b) / 2}
    logs = sorted({x for nm in ("V", "rho", "omega") for x in getattr(d, nm).atoms(log1p)},
                  key=sp.default_sort_key)
    w = [sp.cancel(L.args[0].subs(ab)) for L in logs]
    if any(wi.subs(z, 0) != 0 for wi in w):
        raise ValueError("a log1p argument of the core does not vanish at z1 = 0")
    M = sp.symbols(f"m0:{len(w)}")
    Mp = sp.symbols(f"dm0:{len(w)}")
    sub = {L: L.args[0] + L.args[0] ** 2 * Mi for L, Mi in zip(logs, M)}
    near = {}
    for nm in ("rho", "omega", "V"):
        e = sp.expand(getattr(d, nm).subs(sub)).subs(ab)
        e0, parts = _linear_parts(e, M)
        e0, parts = _clean(e0), [_clean(p) for p in parts]
        for piece in (e0, *parts):
            if sp.fraction(sp.together(piece))[1].subs(z, 0) == 0:
                raise ValueError(f"the near form of {nm} keeps z1 in a denominator")
        near[nm] = (e0, dict(zip(M, parts)))
    for nm in ("rho", "omega"):
        e0, parts = near[nm]
        rate = lambda e: sum(sp.diff(e, s) * r for s, r in ((z, dz), (a, da), (b, db)))  # noqa: E731
        coeff = {Mi: rate(p) for Mi, p in parts.items()}
        coeff.update({Mpi: parts[Mi] * rate(wi) for Mi, Mpi, wi in zip(M, Mp, w)})
        near["d" + nm] = (rate(e0), coeff)
    return (z, a, b, dz, da, db), tuple(w), M, Mp, near


@lru_cache(maxsize=16)
def core_function(tau: float, rates: str = "ad") -> ca.Function:
    """Scalar ``(z1, x_r, k_c, dz1, dx_r, dk_c) -> CORE_OUTPUTS`` of the paper's core (module docstring).

    Near ``z1 = 0`` (``|z1| < tau (k_c - |x_r|)``) the near forms of :func:`_sympy_core` over
    :func:`series_terms` terms of ``m``; elsewhere the derivation's closed forms at ``z1`` (replaced by a
    safe value inside the near region, as the simulator's core does) and their rates by forward AD, which
    shares the closed form's logarithms (SymPy's partials of the closed forms, measured, cost more).

    Parameters
    ----------
    tau : float
        Near-branch radius as a fraction of ``k_c - |x_r|`` (the scenario's ``blf_tau``).
    rates : {"ad", "sympy"}
        The near branch's ``drho``, ``domega``: forward AD through SymPy's near forms, or SymPy's own
        derivatives of them (:data:`NEAR_RATES`).

    Returns
    -------
    casadi.Function
        Outputs :data:`CORE_OUTPUTS`: ``rho, omega, gain = g(z1), V`` and the time derivatives ``drho``,
        ``domega`` along the rates ``dz1, dx_r, dk_c``.
    """
    from fxtsym import blf

    (z, a, b, dz, da, db), w, M, Mp, near = _sympy_core()
    z1, xr, kc, dz1, dxr, dkc = (ca.SX.sym(nm) for nm in ("z1", "x_r", "k_c", "dz1", "dx_r", "dk_c"))
    radius = tau * (kc - ca.fabs(xr))
    is_near = ca.fabs(z1) < radius
    z_far = ca.if_else(is_near, radius, z1)
    n = series_terms(tau)
    cm = [(-1.0) ** (j + 1) / (j + 2) for j in range(n)]
    cdm = [j * cm[j] for j in range(1, n)]
    sub = {z: z1, a: kc - xr, b: kc + xr, dz: dz1, da: dkc - dxr, db: dkc + dxr}
    wv = [blf.sympy_to_casadi(wi, sub) for wi in w]
    sub.update({Mi: _horner(cm, wi) for Mi, wi in zip(M, wv)})
    sub.update({Mpi: _horner(cdm, wi) for Mpi, wi in zip(Mp, wv)})
    d = blf.derive_paper(order=2, limits=False)
    far_sub = {blf.Z1: z_far, blf.X_R: xr, blf.K_C: kc}
    far = {nm: blf.sympy_to_casadi(getattr(d, nm), far_sub) for nm in ("rho", "omega", "V")}
    x, r = ca.vertcat(z1, xr, kc), ca.vertcat(dz1, dxr, dkc)
    far["drho"], far["domega"] = ca.jtimes(far["rho"], x, r), ca.jtimes(far["omega"], x, r)
    nearv = {}
    for nm in ("rho", "omega", "V", "drho", "domega"):
        e0, coeff = near[nm]
        nv = blf.sympy_to_casadi(e0, sub)
        for sym, c in coeff.items():
            nv = nv + sub[sym] * blf.sympy_to_casadi(c, sub)
        nearv[nm] = nv
    if rates == "ad":
        nearv["drho"], nearv["domega"] = ca.jtimes(nearv["rho"], x, r), ca.jtimes(nearv["omega"], x, r)
    out = []
    for nm in CORE_OUTPUTS:
        if nm == "gain":
            out.append(blf.sympy_to_casadi(d.gain, {blf.Z1: z1, blf.X_R: xr, blf.K_C: kc}))
            continue
        out.append(ca.if_else(is_near, nearv[nm], far[nm]))
    return ca.Function("export_core", [z1, xr, kc, dz1, dxr, dkc], ca.cse(out),
                       ["z1", "x_r", "k_c", "dz1", "dx_r", "dk_c"], list(CORE_OUTPUTS), {"cse": True})


def _eligible(ctl) -> bool:
    sc = ctl.scenario
    return (not sc.barrier.spec.strip() and not sc.constraints.asymmetric and sc.readings.omega == "derived"
            and 0 < float(ctl.options.blf_tau) < 0.25)


@lru_cache(maxsize=32)
def _design(m: int, theta1: tuple, theta2: tuple, kappa1: tuple, p_c: float, q_c: float, exponent: str,
            eps: float, fixed_time: bool, tau: float, rates: str) -> ca.Function:
    """The paper branch of :func:`fxtsym.laws.stabilising.design_function` over :func:`core_function`."""
    from fxtsym.laws.stabilising import OUTPUTS, SYMMETRIC_INPUTS, _fixed_term

    syms = {nm: ca.SX.sym(nm, m) for nm in SYMMETRIC_INPUTS}
    eta1, eta2, xr, dxr, ddxr, k, dk, ddk = (syms[nm] for nm in SYMMETRIC_INPUTS)
    z1 = eta1 - xr
    sk = ca.sign(k)  # the core at |k_c|, as the simulator's law (literal negative k_c2)
    core = core_function(float(tau), rates)
    dz, dka = eta2 - dxr, sk * dk  # rates of z1 and of the core's |k_c|
    cols = [core(z1[i], xr[i], sk[i] * k[i], dz[i], dxr[i], dka[i]) for i in range(m)]
    val = {nm: ca.vertcat(*[c[j] for c in cols]) for j, nm in enumerate(CORE_OUTPUTS)}
    R, O = ca.SX.sym("rho", m), ca.SX.sym("omega", m)
    om = sk * O
    # D = k^2 - eta1^2 as a product: near the pole (k - |eta1| = b << k) the difference of squares loses
    # k/b ulps (alpha off by 9e-5, dalpha by 3e-3 at b/k = 1e-12 against 120-digit mpmath), each factor is exact
    D = (k - eta1) * (k + eta1)
    k2 = k * k
    alpha = D * dxr * R / k2 - D * dk * om / k2 + z1 * dk / k - ca.DM(list(kappa1)) * z1
    if fixed_time:
        e1, e2 = (p_c - 1, q_c - 1) if exponent == "consistent" else (p_c + 1, q_c + 1)
        alpha = (alpha - _fixed_term(theta1, z1, 2 * p_c - 1, 0.0, k2, p_c - 1, D, e1)
                 - _fixed_term(theta2, z1, 2 * q_c - 1, eps, k2, q_c - 1, D, e2))
    drho, domega = val["drho"], val["domega"]
    args = ca.vertcat(eta1, xr, dxr, k, dk, R, O)
    rates = ca.vertcat(eta2, dxr, ddxr, dk, ddk, drho, domega)
    dalpha = ca.jtimes(alpha, args, rates)
    alpha, dalpha = ca.substitute([alpha, dalpha], [R, O], [val["rho"], val["omega"]])
    names = list(SYMMETRIC_INPUTS)
    return ca.Function("design", [syms[nm] for nm in names],
                       ca.cse([alpha, dalpha, val["gain"], val["V"]]), names, list(OUTPUTS))


def export_design(ctl):
    """The export's stabilising function of controller ``ctl``, or ``None`` where the simulator's is kept.

    The paper's symmetric barrier with the derived omega (every registered law on the paper's scenario):
    the design Function over :func:`core_function`, same inputs and outputs as ``ctl.design``. A user
    barrier, asymmetric bounds, the printed omega or :data:`EXPORT_CORE` off keep ``ctl.design``.

    Parameters
    ----------
    ctl : fxtsym.laws.controllers.Controller
        A built controller.

    Returns
    -------
    casadi.Function or None
    """
    if not EXPORT_CORE or not _eligible(ctl):
        return None
    from fxtsym.laws.controllers import effective_theta

    sc, o = ctl.scenario, ctl.options
    g = sc.gains
    th1, th2 = effective_theta(sc)
    return _design(ctl.m, tuple(th1), tuple(th2), tuple(g.kappa1), g.p_c, g.q_c, sc.readings.alpha_exponent,
                   float(o.eps), bool(ctl.fixed_time), float(o.blf_tau), NEAR_RATES)
