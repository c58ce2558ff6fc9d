"""The bound formulas as CasADi expressions, in one place: ``fxtsym tmax`` evaluates them, ``fxtsym design``
differentiates them (:mod:`fxtsym.tuning`).

Each builder takes CasADi symbols (``SX``/``MX``) or floats and returns the expression of the paper's
formula: ``n_1, n_2`` (Lemma 3), the smooth branches of ``lambda_1 .. lambda_6`` (s3_1111), (s3_17),
(s3_31) (one per axis: the paper's scalar gain is the smallest diagonal entry), ``alpha, beta`` (s3_38)
and ``v_1, v_2`` (s3_19) from the minima of those branches, ``sigma`` (s3_28), ``T_max`` of (Lemma1), the
least upper bound ``T*`` (with ``Gamma(m) Gamma(1 - m) = pi / sin(pi m)``, which CasADi can differentiate),
the two branches of the residual level and the implied ``|z1_i|`` bound. :func:`bound_functions` composes
them with the exact ``min`` (``fmin``) into the ``casadi.Function`` objects the float path of
:mod:`fxtsym.bounds._constants` calls; an optimiser composes the same branches with epigraph variables
instead (a ``min`` is not differentiable where two branches tie).
"""
from __future__ import annotations

import math
from functools import lru_cache, reduce

import casadi as ca

__all__ = ["lemma3_constants", "lemma3_exponent_of", "lambda_branches", "ALPHA_OF", "BETA_OF", "V1_OF", "V2_OF",
           "alpha_factor", "v1_factor", "sigma_expr", "tmax_classical_expr", "tmax_tight_expr", "residual_branches",
           "z1_bound_expr", "v_for_residual_expr", "smallest", "bound_functions"]

#: the lambdas whose minimum gives alpha, beta (s3_38) and v_1, v_2 (s3_19)
ALPHA_OF, BETA_OF, V1_OF, V2_OF = ("1", "3", "5"), ("2", "4", "6"), ("1", "3"), ("2", "4")


def lemma3_constants(q):
    """``(n_1, n_2)`` of Lemma 3 at the exponent ``q`` (float or CasADi symbol).

    Parameters
    ----------
    q : float or casadi.SX or casadi.MX
        The exponent, ``0 < q < 1``.

    Returns
    -------
    tuple
        ``(n_1, n_2)``.
    """
    n1 = (1 / (1 + q)) * (1 - 2 ** (q - 1) + q / (1 + q) + 2 ** q * (1 - q * q) / (1 + q))
    n2 = (2 ** q - 1) / (1 + q) * (1 - 2 ** (q * (q - 1)))
    return n1, n2


def lemma3_exponent_of(q, reading: str):
    """The exponent at which Lemma 3 is applied: ``2 q_c - 1`` (``"applied"``, as (s3_25) uses it) or ``q_c``.

    Parameters
    ----------
    q : float or casadi.SX or casadi.MX
        ``q_c``.
    reading : {"applied", "printed"}
        ``[bounds] lemma3_exponent``.

    Returns
    -------
    float or casadi expression
    """
    return 2 * q - 1 if reading == "applied" else q


def lambda_branches(theta1, theta2, k2, k3, k4, k5, p, q, m: int, nodes: int, lam_max_mx,
                    lemma3_exponent: str = "applied", c_up=1.0) -> dict:
    """The smooth branches of ``lambda_1 .. lambda_6``: ``lambda_k`` is the minimum of ``branches[k]``.

    Parameters
    ----------
    theta1, theta2, k2, k3 : sequence
        Per-axis gains (floats or CasADi scalars), ``m`` entries each.
    k4, k5 : float or casadi expression
        The NN law's gains (s3_22).
    p, q : float or casadi expression
        ``p_c``, ``q_c``.
    m : int
        Task axes.
    nodes : int
        RBF nodes ``l`` per axis.
    lam_max_mx : float or casadi expression
        Upper bound of ``lambda_max(M_x)`` on the workspace (``V_2 = 1/2 z_2^T M_x z_2``, (s3_12)).
    lemma3_exponent : {"applied", "printed"}
        See :func:`lemma3_exponent_of`.
    c_up : float or casadi expression, optional
        The barrier's Lemma-2-type constant, ``V1 <= c_up z1^2 g`` (:mod:`fxtsym.bounds._barrier`; the
        paper's Lemma 2: 1): (s3_112) gives ``theta1 (V1/c_up)^p``, so ``lambda_1``, ``lambda_2`` carry
        ``c_up^(-p)``, ``c_up^(-q)``.

    Returns
    -------
    dict
        ``"1" .. "6"`` -> list of expressions: ``theta1_i m^(1-p)`` (s3_1111), ``theta2_i``,
        ``k2_i m^(1-p) / Lambda^p`` (s3_17), ``k3_i / Lambda^q``, ``2^p k4 l^(1-p) m^(1-p)`` (s3_31),
        ``2^q k5 n_2``.
    """
    _, n2 = lemma3_constants(lemma3_exponent_of(q, lemma3_exponent))
    paper = isinstance(c_up, (int, float)) and c_up == 1  # Lemma 2 itself: the paper's expressions, bit for bit
    return {"1": [t * m ** (1 - p) if paper else t * m ** (1 - p) * c_up ** (-p) for t in theta1],
            "2": list(theta2) if paper else [t * c_up ** (-q) for t in theta2],
            "3": [k * m ** (1 - p) / lam_max_mx ** p for k in k2],
            "4": [k / lam_max_mx ** q for k in k3],
            "5": [2 ** p * k4 * nodes ** (1 - p) * m ** (1 - p)],
            "6": [2 ** q * k5 * n2]}


def alpha_factor(p):
    """``3^(1-p)``: ``alpha = 3^(1-p) min(lambda_1, lambda_3, lambda_5)`` (s3_38).

    Parameters
    ----------
    p : float or casadi expression
        ``p_c``.

    Returns
    -------
    float or casadi expression
    """
    return 3 ** (1 - p)


def v1_factor(p):
    """``2^(1-p)``: ``v_1 = 2^(1-p) min(lambda_1, lambda_3)`` (s3_19, model-based).

    Parameters
    ----------
    p : float or casadi expression
        ``p_c``.

    Returns
    -------
    float or casadi expression
    """
    return 2 ** (1 - p)


def sigma_expr(k4, k5, p, q, m: int, nodes: int, W_bar, eps_sq, lemma3_exponent: str = "applied") -> tuple:
    """``sigma`` of (s3_28) at its worst case ``|w_ij| = W_bar``, and ``sigma + 1/2 ||eps_bar||^2``.

    Parameters
    ----------
    k4, k5, p, q : float or casadi expression
        Gains and exponents.
    m, nodes : int
        Task axes and RBF nodes per axis.
    W_bar : float or casadi expression
        Assumed bound of the ideal weights.
    eps_sq : float or casadi expression
        ``||eps_bar||^2`` (Assumption 1).
    lemma3_exponent : {"applied", "printed"}
        See :func:`lemma3_exponent_of`.

    Returns
    -------
    tuple
        ``(sigma, sigma_total)``.
    """
    n1, _ = lemma3_constants(lemma3_exponent_of(q, lemma3_exponent))
    sig = m * nodes * (k4 * W_bar ** (2 * p) + k5 * n1 * W_bar ** (2 * q))
    return sig, sig + 0.5 * eps_sq


def tmax_classical_expr(alpha, beta, p, q, v):
    """``T_max = 1/(alpha v (p - 1)) + 1/(beta v (1 - q))`` of (Lemma1).

    Parameters
    ----------
    alpha, beta, p, q, v : float or casadi expression
        The rates of ``dV/dt <= -alpha V^p - beta V^q + sigma``, the exponents and Lemma 1's ``v``.

    Returns
    -------
    float or casadi expression
    """
    return 1 / (alpha * v * (p - 1)) + 1 / (beta * v * (1 - q))


def tmax_tight_expr(alpha, beta, p, q):
    """Least upper bound ``T* = pi / (sin(pi m) (p - q) alpha^m beta^(1-m))``, ``m = (1 - q)/(p - q)``.

    The settling time of ``dV/dt = -alpha V^p - beta V^q`` from ``V(0) = inf``
    (``Gamma(m) Gamma(1 - m) = pi / sin(pi m)``, Euler's reflection formula).

    Parameters
    ----------
    alpha, beta, p, q : float or casadi expression
        The rates and exponents (``p > 1 > q > 0``).

    Returns
    -------
    float or casadi expression
    """
    mm = (1 - q) / (p - q)
    sin = ca.sin if isinstance(mm, (ca.SX, ca.MX, ca.DM)) else math.sin
    return math.pi / sin(math.pi * mm) / ((p - q) * alpha ** mm * beta ** (1 - mm))


def residual_branches(alpha, beta, p, q, sigma, v) -> tuple:
    """The two branches of Lemma 1's residual level: ``Omega = min(A, B)``.

    Parameters
    ----------
    alpha, beta, p, q : float or casadi expression
        As in :func:`tmax_classical_expr`.
    sigma : float or casadi expression
        The constant of ``dV/dt <= ... + sigma`` (``> 0``).
    v : float or casadi expression
        Lemma 1's ``v`` in ``(0, 1)``.

    Returns
    -------
    tuple
        ``(A, B) = ((sigma/(alpha (1-v)))^(1/p), (sigma/(beta (1-v)))^(1/q))``.
    """
    return (sigma / (alpha * (1 - v))) ** (1 / p), (sigma / (beta * (1 - v))) ** (1 / q)


def z1_bound_expr(level, c_low=0.5):
    """``|z1_i| <= sqrt(Omega/c_low)`` inside the residual set ``V <= Omega`` (``V >= V_1 >= c_low z1_i^2``).

    The paper's barrier has ``c_low = 1/2`` (``g >= 1``): ``sqrt(2 Omega)``; another barrier's constant is
    computed by :mod:`fxtsym.bounds._barrier`.

    Parameters
    ----------
    level : float or casadi expression
        ``Omega``.
    c_low : float, optional
        The barrier's quadratic lower bound constant.

    Returns
    -------
    float or casadi expression
    """
    sym = isinstance(level, (ca.SX, ca.MX, ca.DM))
    if c_low == 0.5:  # the paper's step, written as before (bit for bit)
        return ca.sqrt(2 * level) if sym else math.sqrt(2 * level)
    return ca.sqrt(level / c_low) if sym else math.sqrt(level / c_low)


def v_for_residual_expr(alpha, beta, p, q, sigma, level):
    """Largest ``v`` whose residual set is ``V <= level``: ``1 - sigma / max(alpha level^p, beta level^q)``.

    Parameters
    ----------
    alpha, beta, p, q, sigma : float or casadi expression
        As in :func:`residual_branches`.
    level : float or casadi expression
        The wanted level.

    Returns
    -------
    float or casadi expression
    """
    big = alpha * level ** p, beta * level ** q
    mx = ca.fmax(*big) if isinstance(big[0], (ca.SX, ca.MX, ca.DM)) else max(big)
    return 1 - sigma / mx


def smallest(xs):
    """Exact ``min`` of CasADi expressions (``fmin`` chain, left to right as Python's ``min``).

    Parameters
    ----------
    xs : sequence of casadi expression

    Returns
    -------
    casadi expression
    """
    return reduce(ca.fmin, xs)


@lru_cache(maxsize=32)
def bound_functions(m: int, nodes: int, lemma3_exponent: str = "applied", c_up: float = 1.0,
                    c_low: float = 0.5) -> dict:
    """The formulas composed with the exact ``min``, as ``casadi.Function`` objects (the float path).

    Parameters
    ----------
    m : int
        Task axes.
    nodes : int
        RBF nodes per axis.
    lemma3_exponent : {"applied", "printed"}
        See :func:`lemma3_exponent_of`.
    c_up, c_low : float, optional
        The barrier's constants (:func:`lambda_branches`, :func:`z1_bound_expr`); the paper's 1 and 1/2.

    Returns
    -------
    dict
        ``"lemma3": q -> n1, n2``; ``"lambdas": theta1, theta2, k2, k3 (m each), k4, k5, p, q, Lambda ->
        lam (6)``; ``"alpha_beta": lam, p -> alpha, beta``; ``"model_based_v": lam, p -> v1, v2``;
        ``"sigma": k4, k5, p, q, W_bar, ||eps_bar||^2 -> sigma, sigma_total``; ``"tmax": alpha, beta, p, q, v ->
        T_max``; ``"tight": alpha, beta, p, q -> T_tight``; ``"residual": alpha, beta, p, q, sigma, v ->
        Omega``; ``"v_for_residual": alpha, beta, p, q, sigma, level -> v``; ``"z1": Omega -> |z1| bound``.
    """
    S = ca.SX.sym
    th1, th2, k2, k3 = S("theta1", m), S("theta2", m), S("k2", m), S("k3", m)
    k4, k5, p, q, lam_mx = S("k4"), S("k5"), S("p"), S("q"), S("Lambda")
    a, b, v, sig, lev, W, eps_sq = S("alpha"), S("beta"), S("v"), S("sigma"), S("level"), S("W_bar"), S("eps_sq")
    lam = S("lam", 6)
    br = lambda_branches([th1[i] for i in range(m)], [th2[i] for i in range(m)], [k2[i] for i in range(m)],
                         [k3[i] for i in range(m)], k4, k5, p, q, m, nodes, lam_mx, lemma3_exponent, c_up)
    lam_out = ca.vertcat(*[smallest(br[k]) for k in ("1", "2", "3", "4", "5", "6")])
    L = {str(i + 1): lam[i] for i in range(6)}
    A, B = residual_branches(a, b, p, q, sig, v)
    F = ca.Function
    return {
        "lemma3": F("lemma3", [q], list(lemma3_constants(q)), ["q"], ["n1", "n2"]),
        "lambdas": F("lambdas", [th1, th2, k2, k3, k4, k5, p, q, lam_mx], [lam_out],
                     ["theta1", "theta2", "k2", "k3", "k4", "k5", "p", "q", "Lambda"], ["lam"]),
        "alpha_beta": F("alpha_beta", [lam, p], [alpha_factor(p) * smallest([L[k] for k in ALPHA_OF]),
                                                 smallest([L[k] for k in BETA_OF])], ["lam", "p"], ["alpha", "beta"]),
        "model_based_v": F("model_based_v", [lam, p], [v1_factor(p) * smallest([L[k] for k in V1_OF]),
                                                       smallest([L[k] for k in V2_OF])], ["lam", "p"], ["v1", "v2"]),
        "sigma": F("sigma", [k4, k5, p, q, W, eps_sq],
                   list(sigma_expr(k4, k5, p, q, m, nodes, W, eps_sq, lemma3_exponent)),
                   ["k4", "k5", "p", "q", "W_bar", "eps_sq"], ["sigma", "sigma_total"]),
        "tmax": F("tmax", [a, b, p, q, v], [tmax_classical_expr(a, b, p, q, v)]),
        "tight": F("tight", [a, b, p, q], [tmax_tight_expr(a, b, p, q)]),
        "residual": F("residual", [a, b, p, q, sig, v], [ca.fmin(A, B)]),
        "v_for_residual": F("v_for_residual", [a, b, p, q, sig, lev], [v_for_residual_expr(a, b, p, q, sig, lev)]),
        "z1": F("z1", [lev], [z1_bound_expr(lev, c_low)]),
    }
