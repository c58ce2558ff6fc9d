"""The gain design: enumerate ``(p_c, q_c)``, solve :class:`~fxtsym.tuning._nlp.GainNLP`, check in the loop,
feed the simulated ``max |u|`` back, sweep ``T`` for the Pareto front, and say what binds when nothing fits."""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from fxtsym.bounds import _constants as C
from fxtsym.bounds._certification import lambda_max_cartesian
from fxtsym.bounds._formulas import (alpha_factor, lambda_branches, lemma3_constants, lemma3_exponent_of,
                                     z1_bound_expr)
from fxtsym.config import ConfigError, Gains, Scenario
from fxtsym.tuning._loop import check_in_loop
from fxtsym.tuning._nlp import GAIN_RANGE, GainNLP
from fxtsym.tuning._proxy import initial_state
from fxtsym.tuning._targets import P_CANDIDATES, DesignTargets, q_candidates

__all__ = ["DesignResult", "design", "certify", "residual_lower_bound"]

_T_SAFETY = 1 - 1e-7  # the NLP aims this far below T so that rounding never breaks T_bound <= T
_U_SAFETY = 0.97  # a tightened proxy bound aims this far below U



def _fmt(x) -> str:
    """4 significant digits, or ``n/a``."""
    return "n/a" if x is None else f"{x:.4g}"

@dataclass
class DesignResult:
    """Everything ``fxtsym design`` reports (see :meth:`to_json`)."""

    verdict: str
    """``"feasible"`` (every target met) or ``"infeasible"``."""
    binding: list
    """What prevents the targets (empty when feasible), each an explanation in words with numbers."""
    targets: DesignTargets
    """The targets."""
    E: float
    """The ``|z1_i|`` bound used [m]."""
    scenario: Scenario
    """The designed scenario (the input with the designed ``[gains]`` and ``[bounds] v``)."""
    certified: dict
    """The float path of :mod:`fxtsym.bounds` on the designed gains (:func:`certify`)."""
    loop: dict
    """:func:`fxtsym.tuning._loop.check_in_loop` of the designed gains."""
    iterations: list
    """Every outer iteration: NLP, certified bound, proxy, simulated ``max |u|``."""
    pareto: list
    """The sweep of ``T``: certified bound against simulated ``max |u|``."""
    analysis: dict
    """Residual lower bounds, the best achievable ``T`` under ``U``, the active constraints."""
    lam_max_mx: float
    """The certified ``lambda_max(M_x)`` the constants use."""
    source: str = ""
    """Where the input scenario came from."""
    wall_s: float = 0.0
    """Wall time of the design [s]."""
    notes: list = field(default_factory=list)
    """Caveats in words."""
    u_limits: tuple = ()
    """``U_i`` per axis [N or N m] (:meth:`DesignTargets.limits`)."""

    def to_json(self) -> dict:
        """A JSON-ready dict (strict JSON through :func:`fxtsym._io.write_json`).

        Returns
        -------
        dict
        """
        g = self.scenario.gains
        return {"verdict": self.verdict, "binding": self.binding, "source": self.source,
                "targets": dataclasses.asdict(self.targets), "u_limits": list(self.u_limits), "E": self.E,
                "gains": dataclasses.asdict(g), "v": self.certified.get("v"),
                "certified": self.certified, "loop": self.loop, "iterations": self.iterations,
                "pareto": self.pareto, "analysis": self.analysis, "lambda_max_Mx": self.lam_max_mx,
                "wall_s": self.wall_s, "notes": self.notes}


def certify(gains: Gains, v: float, *, nodes: int, lam_max_mx: float, settings, nn: bool, c_up: float = 1.0,
            c_low: float = 0.5) -> dict:
    """The bounds of the gains by the float path of ``fxtsym tmax`` (:mod:`fxtsym.bounds._constants`).

    Parameters
    ----------
    gains : fxtsym.config.Gains
    v : float
        Lemma 1's ``v`` (ignored for the model-based law, whose ``v`` is 1).
    nodes : int
        RBF nodes per axis.
    lam_max_mx : float
        The certified ``lambda_max(M_x)``.
    settings : fxtsym.config.BoundsSettings
        ``W_bar``, ``eps_bar``, ``lemma3_exponent``.
    nn : bool
        NN law (``alpha, beta, sigma, v``) or model-based (``v_1, v_2``, ``sigma = 0``, ``v = 1``).
    c_up, c_low : float, optional
        The scenario's barrier's constants (:func:`fxtsym.bounds._barrier.barrier_constants`): ``V1 <= c_up
        z1^2 g`` (``lambda_1, lambda_2``) and ``V1 >= c_low z1^2`` (``|z1| <= sqrt(Omega/c_low)``); the
        paper's barrier's 1 and 1/2.

    Returns
    -------
    dict
        ``T_max`` (classical), ``T_tight`` (``T*``), ``T_tight_v`` (``T*/v``), ``alpha``/``beta`` (or
        ``v1``/``v2``), ``sigma_total``, ``residual_V``, ``z1_bound``, ``lambda``, ``v``.
    """
    p, q = gains.p_c, gains.q_c
    lam = C.lambdas(gains, nodes, lam_max_mx, lemma3_exponent=settings.lemma3_exponent, c_up=c_up)
    if nn:
        a, b = C.alpha_beta(lam, p)
        _, sig = C.sigma_bound(gains, nodes, settings.W_bar, settings.eps_vector(gains.n),
                               lemma3_exponent=settings.lemma3_exponent)
    else:
        (a, b), sig, v = C.model_based_v(lam, p), 0.0, 1.0
    om = C.residual_set(a, b, p, q, sig, v)
    Tt = C.tmax_tight(a, b, p, q)
    return {"T_max": C.tmax_classical(a, b, p, q, v), "T_tight": Tt, "T_tight_v": Tt / v, "alpha": a, "beta": b,
            "sigma_total": sig, "residual_V": om,
            "z1_bound": float(z1_bound_expr(om, c_low)) if math.isfinite(om) else math.inf,
            "lambda": lam, "v": v, "rates": "alpha, beta (s3_38)" if nn else "v1, v2 (s3_19)"}


def residual_lower_bound(p: float, q: float, m: int, nodes: int, settings, c_low: float = 0.5) -> dict:
    """A lower bound of the residual set's ``|z1_i|`` bound over *all* gains and ``v``, for fixed ``(p, q)``.

    ``alpha <= 3^(1-p) lambda_5`` and ``sigma >= m l k_4 W^(2p)`` give ``sigma/alpha >= C_A`` independent of
    ``k_4`` (both are proportional to it); ``beta <= lambda_6`` and ``sigma >= m l k_5 n_1 W^(2q)`` give
    ``sigma/beta >= C_B``. With ``1/(1-v) > 1``: ``Omega >= min(C_A^(1/p), C_B^(1/q))`` and
    ``|z1| <= sqrt(2 Omega)`` can be no smaller than ``sqrt(2 min(C_A^(1/p), C_B^(1/q)))``. The constants come
    from the same expressions as the bounds (:mod:`fxtsym.bounds._formulas` at ``k_4 = k_5 = 1``).

    Parameters
    ----------
    p, q : float
        The exponents.
    m, nodes : int
        Task axes and RBF nodes per axis.
    settings : fxtsym.config.BoundsSettings
        ``W_bar``, ``lemma3_exponent``.
    c_low : float, optional
        The barrier's ``V1 >= c_low z1^2`` (the paper's 1/2: ``sqrt(2 Omega)``); ``lambda_5, lambda_6`` and
        ``sigma`` do not involve the barrier.

    Returns
    -------
    dict
        ``C_A``, ``C_B``, ``Omega_lb``, ``z1_lb`` [m].
    """
    W = settings.W_bar
    br = lambda_branches([1.0] * m, [1.0] * m, [1.0] * m, [1.0] * m, 1.0, 1.0, p, q, m, nodes, 1.0,
                         settings.lemma3_exponent)
    n1, _ = lemma3_constants(lemma3_exponent_of(q, settings.lemma3_exponent))
    CA = m * nodes * W ** (2 * p) / (alpha_factor(p) * br["5"][0])
    CB = m * nodes * n1 * W ** (2 * q) / br["6"][0]
    om = min(CA ** (1 / p), CB ** (1 / q))
    return {"C_A": CA, "C_B": CB, "Omega_lb": om, "z1_lb": float(z1_bound_expr(om, c_low))}


class _Ctx:
    """One design's fixed data: the NLP, the exponents, the certified ``lambda_max(M_x)``."""

    def __init__(self, scenario: Scenario, targets: DesignTargets):
        self.sc, self.t = scenario, targets
        from fxtsym.laws.registry import spec

        self.nn = spec(targets.controller).nn  # Theorem 2's bound for an NN law, Theorem 1's otherwise
        st = scenario.bounds
        lm = lambda_max_cartesian(scenario, st)
        if lm.unbounded or lm.value is None:
            raise ConfigError([f"[bounds] workspace: lambda_max(M_x) is {'unbounded' if lm.unbounded else 'not certified'}"
                               f" on the workspace ({lm.reason}); no gains give a finite certified T_max"])
        self.lam = lm.value
        self.m, self.l = scenario.m, scenario.nn.nodes
        self.s0 = initial_state(scenario, targets.controller)
        g = scenario.gains
        ref = {k: getattr(g, k) for k in ("theta1", "theta2", "kappa1", "k1", "k2", "k3", "k4", "k5")}
        ref["v"] = st.v if st.v is not None else 0.5
        e = st.eps_vector(self.m)
        # the inequalities the bound takes from the barrier, with this barrier's constants (paper: 1, 1/2)
        from fxtsym.bounds._barrier import barrier_constants

        bc = barrier_constants(scenario)
        broken = [q for q in ((bc.upper,) + ((bc.lower,) if self.nn else ())) if q.constant is None or not q.holds]
        if broken:
            raise ConfigError([f"[barrier]: {q.statement} does not hold for this barrier ({q.reason}); no gains "
                               f"give a certified bound resting on it ({q.used_for})" for q in broken])
        self.c_up, self.c_low = bc.c_up, bc.c_low if bc.c_low is not None else 0.5
        self.nlp = GainNLP(self.m, self.l, self.lam, self.s0, self.nn, targets.bound, st.W_bar, float(e @ e),
                           st.lemma3_exponent, ref, c_up=self.c_up)
        self.exps = [(p, float(q), q) for p in P_CANDIDATES for q in q_candidates(g.q_c)]
        self.E = targets.error_bound(scenario)
        self.solves = 0

    def gains_of(self, sol) -> Gains:
        return Gains(p_c=sol.p, q_c=sol.q, **sol.gains)

    def cert(self, gains: Gains, v: float) -> dict:
        return certify(gains, v, nodes=self.l, lam_max_mx=self.lam, settings=self.sc.bounds, nn=self.nn,
                       c_up=self.c_up, c_low=self.c_low)

    def bound_of(self, c: dict) -> float:
        return c["T_max"] if self.t.bound == "classical" else c["T_tight_v"]

    def solve_all(self, *, T, residual: bool, objective: str = "effort", effort_bounds=None) -> list:
        """Every ``(p, q)`` (and residual branch): the solutions whose float-path bounds meet the constraints."""
        out = []
        branches = (1, 2) if (self.nn and (residual or objective == "residual")) else (0,)
        level = self.c_low * (self.E * _T_SAFETY) ** 2 if residual else None  # |z1| <= sqrt(level/c_low) <= E
        for p, qf, qfrac in self.exps:
            for br in branches:
                sol = self.nlp.solve(p, qf, T=None if T is None else T * _T_SAFETY, level=level, branch=br,
                                     effort_bounds=effort_bounds, objective=objective)
                self.solves += 1
                if not sol.success:
                    continue
                g = self.gains_of(sol)
                c = self.cert(g, sol.v)
                if T is not None and not self.bound_of(c) <= T:
                    continue
                if residual and not c["z1_bound"] <= self.E:
                    continue
                out.append((sol, g, c, qfrac))
        key = {"effort": lambda x: x[0].objective, "tmax": lambda x: self.bound_of(x[2]),
               "residual": lambda x: x[2]["z1_bound"]}[objective]
        return sorted(out, key=key)


def _designed(ctx: _Ctx, gains: Gains, v: float) -> Scenario:
    b = ctx.sc.bounds
    bounds = dataclasses.replace(b, v=float(v) if ctx.nn else b.v, residual_max=None if ctx.nn else b.residual_max)
    return dataclasses.replace(ctx.sc, gains=gains, bounds=bounds)


def _row(it: int, kind: str, sol, g: Gains, c: dict, loop: dict, bounds_u, ctx: _Ctx) -> dict:
    return {"iteration": it, "nlp": kind, "p_c": g.p_c, "q_c": g.q_c, "q_c_ratio": None, "ipopt": sol.status,
            "T_bound": ctx.bound_of(c), "T_max": c["T_max"], "T_tight_v": c["T_tight_v"], "z1_bound": c["z1_bound"],
            "proxy_u": list(sol.proxy), "proxy_bound": None if bounds_u is None else list(bounds_u),
            "sim_max_abs_u": loop.get("max_abs_u"), "sim_max_abs_u_per_axis": loop.get("max_abs_u_per_axis"),
            "sim_ok": loop.get("ok"), "min_margin": loop.get("min_margin"), "t_settle_1mm": loop.get("t_settle_1mm"),
            "active": sol.active}


def design(scenario: Scenario, targets: DesignTargets, *, source: str = "paper (Table I)", progress=None,
           simulate=None) -> DesignResult:
    """Design gains for ``targets`` on ``scenario`` (``fxtsym design``).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        The plant, constraints and assumptions; its gains are the start point and the regulariser's reference.
    targets : DesignTargets
    source : str
        Where the scenario came from (for the report).
    progress : callable, optional
        ``progress(str)`` for one line per stage.
    simulate : callable, optional
        Passed to :func:`fxtsym.tuning._loop.check_in_loop`.

    Returns
    -------
    DesignResult
        Never raises for an infeasible target: the verdict says so and ``binding`` says why.

    Raises
    ------
    ConfigError
        Bad targets or a scenario without a certified ``lambda_max(M_x)`` (before any long work).
    """
    t0 = time.perf_counter()
    say = progress or (lambda s: None)
    problems = targets.problems(scenario)
    if problems:
        raise ConfigError(problems)
    ctx = _Ctx(scenario, targets)
    T, E = targets.t_max, ctx.E
    U, U_txt = targets.limits(scenario), targets.u_text(scenario)  # per axis (a URDF's efforts differ by joint)
    binding, notes, analysis = [], [], {"exponents": len(ctx.exps)}
    residual = ctx.nn
    cands = ctx.solve_all(T=T, residual=residual)
    say(f"NLP over {len(ctx.exps)} (p_c, q_c) pairs: {len(cands)} feasible for T_bound <= {T:g} s"
        + (f", |z1| bound <= {E:.4g} m" if residual else ""))
    if ctx.nn:
        lbs = [dict(p_c=p, q_c=str(qq), **residual_lower_bound(p, qf, ctx.m, ctx.l, scenario.bounds, ctx.c_low))
               for p, qf, qq in ctx.exps]
        best_lb = min(lbs, key=lambda d: d["z1_lb"])
        analysis["residual_lower_bound"] = {"best": best_lb, "all": lbs}
        if not cands:
            W_star = scenario.bounds.W_bar * E / best_lb["z1_lb"]
            if best_lb["z1_lb"] > E:
                binding.append(
                    f"residual set: for every admissible (p_c, q_c) and all gains and v, |z1| <= "
                    f"{'sqrt(2 Omega)' if ctx.c_low == 0.5 else f'sqrt(Omega/c_low), c_low = {ctx.c_low:g},'} is at "
                    f"least {best_lb['z1_lb']:.4g} m (p_c = {best_lb['p_c']:g}, q_c = {best_lb['q_c']}) > E = {E:.4g} m. "
                    f"sigma/alpha >= C_A and sigma/beta >= C_B do not depend on the gains (k4 and k5 scale both "
                    f"sides), only on W_bar = {scenario.bounds.W_bar:g}, l = {ctx.l}, m = {ctx.m}; the bound scales "
                    f"like W_bar, so it needs [bounds] W_bar <= {W_star:.3g}.")
            else:
                bestT = ctx.solve_all(T=None, residual=True, objective="tmax")
                analysis["best_T_with_residual"] = ctx.bound_of(bestT[0][2]) if bestT else None
                binding.append(f"T_max target together with the residual set: the smallest certified bound with "
                               f"|z1| <= {E:.4g} m is {analysis['best_T_with_residual']!s} s > T = {T:g} s")
            notes.append("residual constraint dropped for the design written out (T_max and U only): its residual "
                         "set does not fit in the constraint set, so Lemma 1 bounds the time to reach a set that "
                         "says nothing about the tracking error")
            residual = False
            cands = ctx.solve_all(T=T, residual=False)
    if not cands:
        bestT = ctx.solve_all(T=None, residual=residual, objective="tmax")
        analysis["best_T"] = ctx.bound_of(bestT[0][2]) if bestT else None
        binding.append(f"T_max target: no gains in the box {list(GAIN_RANGE)} "
                       f"reach T_bound <= {T:g} s; the smallest is {analysis['best_T']!s} s")
        cands = bestT
    if not cands:
        raise RuntimeError("the design NLP failed for every (p_c, q_c) (IPOPT); see the solver statuses")

    iterations, bounds_u, kind = [], None, "min effort s.t. T_bound <= T"
    sol, g, c, qq = cands[0]
    loop = {}
    for it in range(targets.outer):
        sc_it = _designed(ctx, g, sol.v)
        say(f"iteration {it}: p_c = {g.p_c:g}, q_c = {qq}, T_bound = {ctx.bound_of(c):.4g} s, proxy u = "
            f"{[round(x, 1) for x in sol.proxy]} N; simulating {targets.controller}")
        loop = check_in_loop(sc_it, targets.controller, residual_V=c["residual_V"], E=E, simulate=simulate)
        row = _row(it, kind, sol, g, c, loop, bounds_u, ctx)
        row["q_c_ratio"] = str(qq)
        iterations.append(row)
        if not loop["ok"]:
            binding.append(f"closed loop: the simulation of the designed gains failed ({loop['error'][:200]})")
            break
        if np.all(np.asarray(loop["max_abs_u_per_axis"], dtype=float) <= U):
            break
        # the proxy missed the loop's max |u|: tighten its bound by the measured ratio, per axis
        meas = np.asarray(loop["max_abs_u_per_axis"], dtype=float)
        new = np.asarray(sol.proxy) * np.minimum(1.0, U / meas) * np.where(meas > U, _U_SAFETY, 1.0)
        bounds_u = [float(x) for x in (new if bounds_u is None else np.minimum(bounds_u, new))]
        nxt = ctx.solve_all(T=T, residual=residual, effort_bounds=bounds_u)
        kind = "min effort s.t. T_bound <= T, proxy <= tightened bound"
        if not nxt:
            nxt = ctx.solve_all(T=None, residual=residual, objective="tmax", effort_bounds=bounds_u)
            kind = "min T_bound s.t. proxy <= tightened bound (T unreachable under U)"
        if not nxt:
            binding.append("actuator limit: no gains meet the tightened effort bound")
            break
        sol, g, c, qq = nxt[0]
    over = loop.get("ok") and bool(np.any(np.asarray(loop["max_abs_u_per_axis"], dtype=float) > U))
    if over:
        binding.append(f"actuator limit: after {len(iterations)} outer iterations the simulated max |u_i| = "
                       f"{[round(float(x), 4) for x in loop['max_abs_u_per_axis']]} exceeds U = {U_txt}")
    if loop.get("ok") and "T unreachable" in iterations[-1]["nlp"]:
        binding.append(f"actuator limit with T_max: under U = {U_txt} the best certified bound found is "
                       f"{ctx.bound_of(c):.4g} s > T = {T:g} s (the last iteration's Pareto point)")
        analysis["best_T_under_U"] = ctx.bound_of(c)
    if loop.get("ok") and not loop["min_margin"] > 0:
        binding.append(f"constraint set: the simulated loop leaves it (min margin {loop['min_margin']:.4g} m)")
    if loop.get("ok") and loop.get("t_settle_1mm") is None and not ctx.nn:
        notes.append("the simulated loop does not settle to 1 mm: the model-based bound (Theorem 1) does not "
                     "cover the run" + (" — reading model_based_known='all_but_F' leaves -z2^T F_x uncompensated"
                                        if scenario.readings.model_based_known != "all" else ""))
    analysis["active"] = sol.active
    analysis["multipliers"] = sol.multipliers
    analysis["nlp_solves"] = ctx.solves
    designed = _designed(ctx, g, sol.v)
    cert = dict(c, p_c=g.p_c, q_c=str(qq), T_bound=ctx.bound_of(c), bound=targets.bound)
    pareto = _pareto(ctx, residual, simulate, say) if targets.pareto else []
    verdict = "feasible" if not binding else "infeasible"
    if not ctx.nn and scenario.readings.model_based_known != "all":
        notes.append("fxt: the certified bound is Theorem 1's with F_x known; under reading "
                     f"model_based_known={scenario.readings.model_based_known!r} the law omits F_x, which the "
                     "bound does not cover")
    return DesignResult(verdict, binding, targets, E, designed, cert, loop, iterations, pareto, analysis, ctx.lam,
                        source, time.perf_counter() - t0, notes, tuple(float(x) for x in U))


def _pareto(ctx: _Ctx, residual: bool, simulate, say) -> list:
    """Min-effort designs over a sweep of ``T`` (``T/4 .. 4 T``), each simulated."""
    out = []
    for Tk in np.geomspace(ctx.t.t_max / 4, ctx.t.t_max * 4, ctx.t.pareto):
        cands = ctx.solve_all(T=float(Tk), residual=residual)
        if not cands:
            out.append({"T_target": float(Tk), "feasible": False})
            continue
        sol, g, c, qq = cands[0]
        loop = check_in_loop(_designed(ctx, g, sol.v), ctx.t.controller, residual_V=c["residual_V"], E=ctx.E,
                             simulate=simulate)
        out.append({"T_target": float(Tk), "feasible": True, "T_bound": ctx.bound_of(c), "p_c": g.p_c,
                    "q_c": str(qq), "proxy_u": list(sol.proxy), "sim_max_abs_u": loop.get("max_abs_u"),
                    "sim_ok": loop.get("ok"), "t_settle_1mm": loop.get("t_settle_1mm")})
        say(f"pareto: T = {Tk:.3g} s -> T_bound {ctx.bound_of(c):.4g} s, max |u| = {_fmt(loop.get('max_abs_u'))} N")
    return out
