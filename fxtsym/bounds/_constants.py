"""Constants of the stability proofs of Section III and Lemma 1, for ``m`` task-space axes.

``lambda_1 .. lambda_6`` (s3_1111), (s3_17), (s3_31); ``n_1, n_2`` (Lemma 3); ``v_1, v_2`` (s3_19);
``alpha, beta`` (s3_38); ``sigma`` (s3_28); the residual set and ``T_max`` of (Lemma1); the least upper
bound ``T*`` of the settling time of ``dV/dt <= -alpha V^p - beta V^q``.

The paper treats the gains as scalars; Table I gives them per axis, so ``lambda_1 = m^(1-p) min_i theta1_i``,
``lambda_min(k_2) = min_i k2_i`` (diagonal gains) and so on, with ``m = gains.n`` axes.

The float path: every formula is the CasADi expression of :mod:`fxtsym.bounds._formulas` (the one source,
which ``fxtsym design`` differentiates), evaluated by its ``casadi.Function``; this module adds only the
domain cases (an unbounded ``lambda_max(M_x)``, a zero rate, ``sigma = 0``, ``v = 1``).
"""
from __future__ import annotations

import math

import numpy as np

from fxtsym.bounds import _formulas
from fxtsym.config import ConfigError, Gains

__all__ = ["lemma3_constants", "lemma3_exponent_of", "lambdas", "alpha_beta", "model_based_v", "sigma_bound",
           "tmax_classical", "tmax_tight", "residual_set", "v_for_residual"]


def lemma3_constants(q: float) -> tuple:
    """``(n_1, n_2)`` of Lemma 3 for the exponent ``q``.

    Parameters
    ----------
    q : float
        The exponent, ``0 < q < 1`` (a ratio of odd integers in the lemma).

    Returns
    -------
    tuple of float
        ``(n_1, n_2)``.

    Raises
    ------
    ConfigError
        If ``q`` is not a number in ``(0, 1)`` (outside it the constants are negative or undefined).
    """
    if not (isinstance(q, (int, float)) and not isinstance(q, bool) and 0 < q < 1):
        raise ConfigError([f"lemma3_constants: q must be a number in (0, 1) (Lemma 3), got {q!r}"])
    n1, n2 = _fn(2, 1, "applied")["lemma3"](q)
    return float(n1), float(n2)


def lemma3_exponent_of(q: float, reading: str) -> float:
    """The exponent at which Lemma 3 is applied.

    Parameters
    ----------
    q : float
        ``q_c``.
    reading : {"applied", "printed"}
        ``"applied"``: ``2 q_c - 1``, how (s3_25) uses the lemma; ``"printed"``: ``q_c``.

    Returns
    -------
    float
    """
    return _formulas.lemma3_exponent_of(q, reading)


def _fn(m: int, nodes: int, reading: str, c_up: float = 1.0) -> dict:
    return _formulas.bound_functions(int(m), int(nodes), reading, float(c_up))


def lambdas(gains: Gains, nodes: int, lam_max_mx: float, *, lemma3_exponent: str = "applied",
            c_up: float = 1.0) -> dict:
    """``lambda_1..lambda_6`` of (s3_1111), (s3_17), (s3_31) for ``m = gains.n`` axes.

    Parameters
    ----------
    gains : fxtsym.config.Gains
        Per-axis gains (diagonal matrices as their diagonals).
    nodes : int
        RBF nodes ``l`` per axis.
    lam_max_mx : float
        Upper bound of ``lambda_max(M_x)`` on the workspace; ``inf`` (unbounded) gives
        ``lambda_3 = lambda_4 = 0``.
    lemma3_exponent : {"applied", "printed"}
        See :func:`lemma3_exponent_of`.
    c_up : float, optional
        The barrier's Lemma-2-type constant ``V1 <= c_up z1^2 g`` (:mod:`fxtsym.bounds._barrier`); 1 for
        the paper's barrier (Lemma 2).

    Returns
    -------
    dict
        Keys ``"1" .. "6"``.
    """
    g = gains
    unb = not math.isfinite(lam_max_mx)
    lam = _fn(g.n, nodes, lemma3_exponent, c_up)["lambdas"](g.theta1, g.theta2, g.k2, g.k3, g.k4, g.k5, g.p_c, g.q_c,
                                                      1.0 if unb else lam_max_mx)
    out = {str(i + 1): float(x) for i, x in enumerate(np.asarray(lam).ravel())}
    if unb:  # an unbounded lambda_max(M_x) leaves no rate in (s3_17)
        out["3"] = out["4"] = 0.0
    return out


def _lam_vector(lam: dict) -> list:
    return [lam[str(i + 1)] for i in range(6)]


def alpha_beta(lam: dict, p: float) -> tuple:
    """``(alpha, beta)`` of (s3_38).

    Parameters
    ----------
    lam : dict
        :func:`lambdas`.
    p : float
        ``p_c``.

    Returns
    -------
    tuple of float
        ``(3^(1-p) min(l1, l3, l5), min(l2, l4, l6))``.
    """
    a, b = _fn(2, 1, "applied")["alpha_beta"](_lam_vector(lam), p)
    return float(a), float(b)


def model_based_v(lam: dict, p: float) -> tuple:
    """``(v_1, v_2)`` of (s3_19) (Theorem 1, no NN).

    Parameters
    ----------
    lam : dict
        :func:`lambdas`.
    p : float
        ``p_c``.

    Returns
    -------
    tuple of float
        ``(2^(1-p) min(l1, l3), min(l2, l4))``.
    """
    v1, v2 = _fn(2, 1, "applied")["model_based_v"](_lam_vector(lam), p)
    return float(v1), float(v2)


def sigma_bound(gains: Gains, nodes: int, W_bar: float, eps_bar, *, lemma3_exponent: str = "applied") -> tuple:
    """``sigma`` of (s3_28) at its worst case ``|w_ij| = W_bar``, and ``sigma + 1/2 ||eps_bar||^2``.

    Parameters
    ----------
    gains : fxtsym.config.Gains
    nodes : int
        RBF nodes ``l`` per axis.
    W_bar : float
        Assumed bound of the ideal weights.
    eps_bar : sequence of float
        Assumption 1's bounds, one per axis.
    lemma3_exponent : {"applied", "printed"}
        See :func:`lemma3_exponent_of`.

    Returns
    -------
    tuple of float
        ``(sigma, sigma_total)``; (s3_37) needs ``sigma_total``, the paper drops ``1/2 ||eps_bar||^2``.
    """
    e = np.asarray(eps_bar, dtype=float).ravel()
    sig, tot = _fn(gains.n, nodes, lemma3_exponent)["sigma"](gains.k4, gains.k5, gains.p_c, gains.q_c, W_bar,
                                                             float(e @ e))
    return float(sig), float(tot)


def tmax_classical(alpha: float, beta: float, p: float, q: float, v: float = 1.0) -> float:
    """Settling-time bound of (Lemma1).

    Parameters
    ----------
    alpha, beta : float
        The rates of ``dV/dt <= -alpha V^p - beta V^q + sigma``.
    p, q : float
        ``p > 1 > q > 0``.
    v : float
        Lemma 1's ``v`` in ``(0, 1]``.

    Returns
    -------
    float
        ``1/(alpha v (p - 1)) + 1/(beta v (1 - q))``; ``inf`` if ``alpha`` or ``beta`` is 0.
    """
    if alpha <= 0 or beta <= 0:
        return math.inf
    return float(_fn(2, 1, "applied")["tmax"](alpha, beta, p, q, v))


def tmax_tight(alpha: float, beta: float, p: float, q: float) -> float:
    """Least upper bound of the settling time of ``dV/dt = -alpha V^p - beta V^q`` over all ``V(0)``.

    Substituting ``V = (beta/alpha)^(1/(p-q)) u`` in ``int_0^inf dV/(alpha V^p + beta V^q)`` and using
    ``int_0^inf u^(s-1)/(1 + u^k) du = Gamma(s/k) Gamma(1 - s/k)/k`` gives the settling time from
    ``V(0) = inf``, which by comparison bounds every ``V`` with ``dV/dt <= ...``.

    Parameters
    ----------
    alpha, beta : float
        The rates.
    p, q : float
        ``p > 1 > q > 0``.

    Returns
    -------
    float
        ``Gamma(m) Gamma(1 - m) / ((p - q) alpha^m beta^(1 - m))``, ``m = (1 - q)/(p - q)``, evaluated as
        ``pi / sin(pi m)`` (Euler's reflection formula); ``inf`` if a rate is 0.
    """
    if alpha <= 0 or beta <= 0:
        return math.inf
    return float(_fn(2, 1, "applied")["tight"](alpha, beta, p, q))


def residual_set(alpha: float, beta: float, p: float, q: float, sigma: float, v: float) -> float:
    """Level ``Omega`` of Lemma 1's residual set ``V <= Omega``.

    Parameters
    ----------
    alpha, beta, p, q : float
        As in :func:`tmax_classical`.
    sigma : float
        The constant of ``dV/dt <= ... + sigma``.
    v : float
        Lemma 1's ``v``.

    Returns
    -------
    float
        ``min{(sigma/(alpha (1-v)))^(1/p), (sigma/(beta (1-v)))^(1/q)}``; 0 if ``sigma = 0``; ``inf`` if
        ``v = 1`` and ``sigma > 0``.
    """
    if sigma <= 0:
        return 0.0
    if v >= 1 or alpha <= 0 or beta <= 0:
        return math.inf
    return float(_fn(2, 1, "applied")["residual"](alpha, beta, p, q, sigma, v))


def v_for_residual(alpha: float, beta: float, p: float, q: float, sigma: float, level: float) -> float:
    """Largest ``v`` (hence smallest ``T_max``) whose residual set is ``V <= level``.

    ``Omega(v) <= level`` iff ``1 - v >= min(sigma/(alpha level^p), sigma/(beta level^q))``.

    Parameters
    ----------
    alpha, beta, p, q, sigma : float
        As in :func:`residual_set`.
    level : float
        The wanted level (``[bounds] residual_max``).

    Returns
    -------
    float
        ``v`` in ``(0, 1]``.

    Raises
    ------
    ConfigError
        If the level needs ``v <= 0``.
    """
    if sigma <= 0:
        return 1.0
    v = float(_fn(2, 1, "applied")["v_for_residual"](alpha, beta, p, q, sigma, level))
    if not v > 0:
        raise ConfigError([f"[bounds] residual_max = {level} is unreachable: it needs v = {v:.4g} <= 0 "
                           f"(sigma = {sigma:.4g}, alpha = {alpha:.4g}, beta = {beta:.4g})"])
    return v
