"""The gain-design NLP: CasADi ``nlpsol("ipopt")`` over the log-gains for fixed exponents ``(p_c, q_c)``.

Variables (log-parametrised, so every gain stays positive): ``log theta1_i, log theta2_i, log kappa1_i,
log(k1_i - 1/2)`` (so ``k1 - I/2`` is positive definite, (s3_36)), ``log k2_i, log k3_i`` per axis; for the
NN law also ``log k4, log k5`` and ``log v`` (Lemma 1's ``v`` in ``(0, 1)``); and two epigraph variables
``log a <= log lambda_k`` for every branch of ``alpha``'s (or ``v_1``'s) minimum and ``log b`` for ``beta``'s
(``v_2``'s): the exact ``min`` is not differentiable where branches tie, its epigraph is smooth and the
optimum sits on it because ``T_max`` decreases in ``a`` and ``b``.

Constraints, all from the expressions of :mod:`fxtsym.bounds._formulas` (the ones ``fxtsym tmax``
evaluates), differentiated by CasADi AD:

* ``log T_bound <= log T`` (classical Lemma 1 or the tight ``T*/v``; model-based ``fxt``: ``v_1, v_2``, ``v = 1``);
* the epigraph rows ``log a - log lambda_k <= 0``;
* the residual set (NN law): one branch of ``Omega = min(A, B)`` at a time, ``log A <= log(E^2/2)`` (the
  union of the two branches is not convex, so the caller enumerates them);
* the effort bounds ``log u_i <= log U_i`` of the outer iterations (:mod:`fxtsym.tuning._proxy`).

Objective ``w_eff log sum_i u_i^2 + w_T log T_bound + w_res log Omega_branch + rho |y - y_ref|^2`` (``rho``
small: it only picks one design among equals, the closest in log-gains to the scenario's own gains). Every
branch is a monomial and ``T``, ``sigma`` and the proxy are generalised posynomials of the gains, so for
fixed ``(p_c, q_c)`` the problem is convex in the log-variables: IPOPT's local optimum is the global one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from fxtsym.bounds._formulas import (ALPHA_OF, BETA_OF, V1_OF, V2_OF, alpha_factor, lambda_branches, sigma_expr,
                                     tmax_classical_expr, tmax_tight_expr, v1_factor)
from fxtsym.tuning._proxy import InitialState, effort_proxy

__all__ = ["GainNLP", "NLPSolution", "GAIN_RANGE", "V_RANGE", "K1_MARGIN"]

#: box of every gain (and of ``k1_i - 1/2``) in the NLP
GAIN_RANGE = (1e-3, 1e7)
#: box of Lemma 1's ``v`` (NN law)
V_RANGE = (1e-3, 1 - 1e-4)
#: ``k1_i >= 1/2 + K1_MARGIN``: (s3_36) needs ``k1 - I/2`` positive definite, strictly
K1_MARGIN = 1e-3
_RHO = 1e-5
_OFF = 1e3  # a log-bound that never binds


@dataclass
class NLPSolution:
    """One IPOPT solve of :class:`GainNLP`."""

    p: float
    """``p_c``."""
    q: float
    """``q_c``."""
    success: bool
    """IPOPT converged to a point that satisfies every constraint (checked again by the caller)."""
    status: str
    """IPOPT's return status."""
    gains: dict
    """``theta1, theta2, kappa1, k1, k2, k3`` (tuples), ``k4, k5`` (floats)."""
    v: float
    """Lemma 1's ``v`` (1 for the model-based law)."""
    T_bound: float
    """The bound the NLP constrained (classical or tight) [s]."""
    proxy: tuple
    """Effort proxy per axis [N]."""
    active: list = field(default_factory=list)
    """Names of the constraints and variable bounds with a non-zero multiplier."""
    multipliers: dict = field(default_factory=dict)
    """Multiplier of each named constraint (``>= 0`` for an upper bound)."""
    objective: float = math.nan
    """The objective value."""
    iterations: int = 0
    """IPOPT iterations."""


class GainNLP:
    """The design NLP of one scenario, controller and bound kind, built once and solved for many parameters.

    Parameters
    ----------
    m : int
        Task axes.
    nodes : int
        RBF nodes per axis.
    lam_max_mx : float
        The certified ``lambda_max(M_x)`` (the value ``fxtsym tmax`` uses).
    s0 : InitialState
        The gain-independent loop data of the effort proxy.
    nn : bool
        The NN law (``fxt-nn``: ``alpha, beta, sigma, v``) or the model-based law (``fxt``: ``v_1, v_2``).
    bound : {"classical", "tight"}
        Lemma 1's ``T_max`` or the least upper bound ``T*/v``.
    W_bar, eps_sq : float
        ``[bounds] W_bar`` and ``||eps_bar||^2``.
    lemma3_exponent : str
        ``[bounds] lemma3_exponent``.
    ref : dict
        The scenario's own gains (the regulariser's reference and the start point).
    c_up : float, optional
        The barrier's Lemma-2-type constant ``V1 <= c_up z1^2 g`` in ``lambda_1, lambda_2``
        (:func:`fxtsym.bounds._barrier.barrier_constants`; the paper's Lemma 2: 1).
    """

    def __init__(self, m: int, nodes: int, lam_max_mx: float, s0: InitialState, nn: bool, bound: str, W_bar: float,
                 eps_sq: float, lemma3_exponent: str, ref: dict, c_up: float = 1.0):
        self.m, self.nn, self.bound = m, nn, bound
        names, lo, hi = [], [], []

        def var(name, rng, count=1):
            for i in range(count):
                names.append(f"{name}[{i + 1}]" if count > 1 or name in _PER_AXIS else name)
                lo.append(math.log(rng[0]))
                hi.append(math.log(rng[1]))

        for g in _PER_AXIS:
            var(g, GAIN_RANGE if g != "k1" else (K1_MARGIN, GAIN_RANGE[1]), m)
        if nn:
            var("k4", GAIN_RANGE)
            var("k5", GAIN_RANGE)
            var("v", V_RANGE)
        var("log_a", (1e-20, 1e20))  # a, b are rates; a finite box keeps exp() finite at every iterate
        var("log_b", (1e-20, 1e20))
        self.names = names
        y = ca.SX.sym("y", len(names))
        Y = {nm: y[i] for i, nm in enumerate(names)}
        G = {g: [ca.exp(Y[f"{g}[{i + 1}]"]) for i in range(m)] for g in _PER_AXIS}
        G["k1"] = [0.5 + x for x in G["k1"]]
        P = ca.SX.sym("P", 9 + m)
        p, q, logT, sA, sB, logL, w_eff, w_T, w_res = (P[i] for i in range(9))
        logU = P[9:]
        k4 = ca.exp(Y["k4"]) if nn else ref["k4"]
        k5 = ca.exp(Y["k5"]) if nn else ref["k5"]
        v = ca.exp(Y["v"]) if nn else 1.0
        br = lambda_branches(G["theta1"], G["theta2"], G["k2"], G["k3"], k4, k5, p, q, m, nodes, lam_max_mx,
                             lemma3_exponent, c_up)  # c_up: the barrier's Lemma-2-type constant (1: the paper's)
        A, B = ca.exp(Y["log_a"]), ca.exp(Y["log_b"])
        a_of, b_of = (ALPHA_OF, BETA_OF) if nn else (V1_OF, V2_OF)
        alpha = (alpha_factor(p) if nn else v1_factor(p)) * A
        if bound == "classical":
            T = tmax_classical_expr(alpha, B, p, q, v)
        else:
            T = tmax_tight_expr(alpha, B, p, q) / v
        g_rows, g_names = [ca.log(T) - logT], ["T_bound <= T"]
        for keyset, var_name in ((a_of, "log_a"), (b_of, "log_b")):
            for k in keyset:
                for j, e in enumerate(br[k]):
                    g_rows.append(Y[var_name] - ca.log(e))
                    who = "alpha" if var_name == "log_a" else "beta"
                    who = who if nn else ("v1" if who == "alpha" else "v2")
                    g_names.append(f"{who} <= lambda{k}" + (f"[axis {j + 1}]" if len(br[k]) > 1 else ""))
        res_log = ca.SX(0)
        if nn:
            sig, sig_tot = sigma_expr(k4, k5, p, q, m, nodes, W_bar, eps_sq, lemma3_exponent)
            lA = (ca.log(sig_tot) - ca.log(alpha) - ca.log(1 - v)) / p  # log of Omega's branch A
            lB = (ca.log(sig_tot) - ca.log(B) - ca.log(1 - v)) / q
            res_log = sA * lA + sB * lB
            g_rows.append(res_log - logL)
            g_names.append("residual set: |z1| bound <= E")
        u = effort_proxy(s0, G["theta1"], G["theta2"], G["kappa1"], G["k1"], G["k2"], G["k3"], p, q)
        for i in range(m):
            g_rows.append(ca.log(u[i]) - logU[i])
            g_names.append(f"effort proxy u[{i + 1}] <= U_eff[{i + 1}]")
        yref = np.array([_ref_log(ref, nm) for nm in names])
        gains_only = np.array([0.0 if nm.startswith("log_") else 1.0 for nm in names])
        reg = ca.sumsqr(gains_only * (y - yref))
        f = w_eff * ca.log(ca.sumsqr(ca.vertcat(*u))) + w_T * ca.log(T) + w_res * res_log + _RHO * reg
        self.g_names = g_names
        self.lbx, self.ubx, self.yref = np.array(lo), np.array(hi), yref
        nlp = {"x": y, "p": P, "f": f, "g": ca.vertcat(*g_rows)}
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
                "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 3000, "ipopt.mu_strategy": "adaptive"}
        self.solver = ca.nlpsol("gain_design", "ipopt", nlp, opts)
        self.evaluate = ca.Function("evaluate", [y, P], [T, ca.vertcat(*u), res_log])
        self._ref = ref

    def start(self, p: float, q: float) -> np.ndarray:
        """A start point: the scenario's gains, with the epigraph variables on their minima.

        Parameters
        ----------
        p, q : float
            ``p_c``, ``q_c``.

        Returns
        -------
        numpy.ndarray
        """
        y0 = np.clip(self.yref.copy(), self.lbx, self.ubx)
        y0[self.names.index("log_a")] = -30.0
        y0[self.names.index("log_b")] = -30.0
        return y0

    def solve(self, p: float, q: float, *, T: float | None, level: float | None = None, branch: int = 0,
              effort_bounds=None, objective: str = "effort", y0=None) -> NLPSolution:
        """Solve for fixed exponents.

        Parameters
        ----------
        p, q : float
            ``p_c`` (``2 p_c - 1`` odd) and ``q_c`` (a ratio of odd integers in ``(1/2, 1)``).
        T : float or None
            ``T_bound <= T`` [s]; ``None``: no such constraint.
        level : float or None
            The residual level ``E^2/2`` (NN law); ``None``: no residual constraint.
        branch : {0, 1, 2}
            Which branch of ``Omega = min(A, B)`` the residual constraint (or objective) uses: 1 the
            ``alpha`` branch, 2 the ``beta`` branch, 0 none.
        effort_bounds : sequence of float, optional
            ``u_i <= effort_bounds[i]`` on the proxy [N].
        objective : {"effort", "tmax", "residual"}
            Minimise the effort proxy, the bound itself, or the residual branch.
        y0 : numpy.ndarray, optional
            Start point (default :meth:`start`).

        Returns
        -------
        NLPSolution
        """
        m = self.m
        w = {"effort": (1.0, 0.0, 0.0), "tmax": (0.0, 1.0, 0.0), "residual": (0.0, 0.0, 1.0)}[objective]
        sA, sB = (1.0, 0.0) if branch == 1 else (0.0, 1.0) if branch == 2 else (0.0, 0.0)
        logU = [_OFF] * m if effort_bounds is None else [math.log(b) if math.isfinite(b) else _OFF
                                                          for b in effort_bounds]
        P = [p, q, math.log(T) if T is not None else _OFF, sA, sB,
             math.log(level) if level is not None else _OFF, *w, *logU]
        sol = self.solver(x0=self.start(p, q) if y0 is None else y0, p=P, lbx=self.lbx, ubx=self.ubx,
                          lbg=-np.inf, ubg=0.0)
        st = self.solver.stats()
        y = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        lam_g = np.asarray(sol["lam_g"]).ravel()
        lam_x = np.asarray(sol["lam_x"]).ravel()
        Tb, u, _ = self.evaluate(y, P)
        ok = bool(st["success"]) and bool(np.all(g <= 1e-8))
        active, mult = [], {}
        for nm, gi, li in zip(self.g_names, g, lam_g):
            mult[nm] = float(li)
            if li > 1e-7 and gi > -1e-6:
                active.append(nm)
        for nm, li, yi, lo, hi in zip(self.names, lam_x, y, self.lbx, self.ubx):
            if nm.startswith("log_"):
                continue
            if abs(li) > 1e-7 and (yi - lo < 1e-6 or hi - yi < 1e-6):
                active.append(f"{nm} at its {'lower' if yi - lo < 1e-6 else 'upper'} bound")
        Y = dict(zip(self.names, y))
        gains = {gname: tuple(float(math.exp(Y[f"{gname}[{i + 1}]"])) for i in range(m)) for gname in _PER_AXIS}
        gains["k1"] = tuple(0.5 + x for x in gains["k1"])
        gains["k4"] = float(math.exp(Y["k4"])) if self.nn else self._ref["k4"]
        gains["k5"] = float(math.exp(Y["k5"])) if self.nn else self._ref["k5"]
        return NLPSolution(p, q, ok, str(st["return_status"]), gains,
                           float(math.exp(Y["v"])) if self.nn else 1.0, float(Tb),
                           tuple(float(x) for x in np.asarray(u).ravel()), active, mult, float(sol["f"]),
                           int(st.get("iter_count", 0)))


_PER_AXIS = ("theta1", "theta2", "kappa1", "k1", "k2", "k3")


def _ref_log(ref: dict, name: str) -> float:
    """Log of the reference value of a variable (``k1``: of ``k1 - 1/2``)."""
    if name.startswith("log_"):
        return 0.0
    if "[" in name:
        g, i = name.split("[")
        x = ref[g][int(i[:-1]) - 1]
        x = x - 0.5 if g == "k1" else x
    else:
        x = ref[name]
    lo, hi = (V_RANGE if name == "v" else GAIN_RANGE)
    return math.log(min(max(x, lo), hi))
