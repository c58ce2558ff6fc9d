"""RBF network of (RBFNN1)/(RBFNN2) and the adaptive laws (s3_22) / sigma-modification.

Layout: one network per task axis ``i`` (s3_21) with ``l`` Gaussian nodes;
all axes share the input ``Z = [q, dq, alpha, dalpha]`` (4 n entries,
Section IV) and the same hidden layer ``S(Z)`` (Table I gives one centre set
``C`` and one width ``B``). The weights are stored as one vector ``W`` of
``n l`` entries, row-major: axis ``i``'s ``l`` weights are contiguous
(``W[i*l:(i+1)*l] = W_i``), so ``W_hat^T S`` of (s3_20) is
``[W_1^T S, ..., W_n^T S]``.

Fractional powers are the signed powers of Remark 3,
``sig(z)^r = sign(z) |z|^r`` (:func:`signed_power`), with an optional
regularisation for ``r < 1`` whose derivative is singular at 0.
"""
from __future__ import annotations

import math
from fractions import Fraction

import casadi as ca

__all__ = ["signed_power", "rbf_features", "nn_output", "adaptive_law", "LAWS", "GAIN_ON"]

#: adaptive laws: "fixed_time" = (s3_22) with Remark 3; "sigma" = traditional Gamma_s (S z2 - sigma_s W) ([RN103])
LAWS = ("fixed_time", "sigma")
#: where the adaptation gain of (s3_22) acts (``[readings] nn_gain``)
GAIN_ON = ("drive", "whole")


#: write the powers of :func:`signed_power` called with ``differentiated=False`` as ``exp(r log b)`` (one
#: ``exp`` and one ``log`` cost less than glibc's ``pow``: issue 9); ``False`` keeps ``pow`` everywhere (the
#: unmodified formulation, kept for the equivalence tests)
_FAST_POWERS = True


def signed_power(z, r: float, eps: float = 0.0, *, differentiated: bool = True):
    """``sig(z)^r = sign(z)|z|^r`` elementwise (Remark 3; the odd-ratio powers of (s3_9), (s3_14), (s3_22)).

    For an odd integer ``r`` this is ``z^r`` (a polynomial; CasADi writes it as multiplications). For
    ``r < 1`` and ``eps > 0`` the regularised ``z (z^2 + eps^2)^((r - 1)/2)`` is returned:
    smooth, odd, equal to ``sig(z)^r (1 + eps^2/z^2)^((r-1)/2)`` (relative
    change ``<= |r - 1|/2 * eps^2/z^2``) and with finite slope
    ``eps^(r-1)`` at 0 instead of the ``|z|^(r-1) -> inf`` of the exact power.
    ``eps = 0`` is the unregularised law (its derivative is NaN at exactly ``z = 0``).

    Parameters
    ----------
    z : casadi.SX or casadi.MX
        Argument (any shape; the power is elementwise).
    r : float
        Exponent > 0.
    eps : float
        Regularisation length (same unit as ``z``); used only when ``r < 1``.
    differentiated : bool
        Whether the caller differentiates the result by AD (the stabilising function (s3_9) is). ``False``
        (the weight law (s3_22), integrated only) writes a non-integer power ``b^c`` as
        ``exp(c log b)``: the same value (relative change ``<= 2^-52 (|c log b| + 1)``, ``< 2e-13`` for
        every normal result) for less work, and ``exp(c log 0) = exp(-inf) = 0`` exactly, so
        ``z = 0`` still gives 0.

    Returns
    -------
    casadi.SX or casadi.MX
        ``sig(z)^r`` (regularised if ``r < 1`` and ``eps > 0``), the shape of ``z``.

    Raises
    ------
    ValueError
        If ``r`` is not > 0.
    """
    if not r > 0:
        raise ValueError(f"signed_power exponent r must be > 0, got {r}")
    fr = Fraction(r).limit_denominator(1000)
    if fr.denominator == 1 and abs(float(fr) - r) < 1e-14 and fr.numerator % 2 == 1:
        return ca.constpow(z, int(fr.numerator))
    # exp(c log b) is kept out of differentiated expressions: their derivatives stay those of pow
    power = ca.power if differentiated or not _FAST_POWERS else (lambda b, c: ca.exp(c * ca.log(b)))
    if r < 1 and eps > 0:
        return z * power(z * z + eps * eps, (r - 1) / 2)
    return ca.sign(z) * power(ca.fabs(z), r)


def rbf_features(Z, centers, width: float):
    """Hidden layer ``S(Z)`` of (RBFNN1): ``S_j = exp(-|Z - c_j 1|^2 / B^2)``, ``j = 1..l``.

    Node ``j``'s centre is ``c_j`` in every input component (Table I's ``C``
    lists one scalar per node).

    Parameters
    ----------
    Z : casadi.SX or casadi.MX
        Network input column (``[q, dq, alpha, dalpha]`` in Section IV).
    centers : sequence of float
        One scalar centre ``c_j`` per node (``l`` entries).
    width : float
        Width ``B`` of every node, > 0.

    Returns
    -------
    casadi.SX or casadi.MX
        ``S(Z)``, a column of ``l`` entries.

    Raises
    ------
    ValueError
        If ``width`` is not finite and > 0 or ``centers`` is empty.
    """
    if not (math.isfinite(float(width)) and float(width) > 0):
        raise ValueError(f"rbf_features width must be finite and > 0, got {width}")
    if len(centers) == 0:
        raise ValueError("rbf_features centers must list at least one node centre")
    B2 = float(width) ** 2
    return ca.vertcat(*[ca.exp(-ca.sumsqr(Z - float(c)) / B2) for c in centers])


def nn_output(W, S, n: int):
    """Network output ``W_hat^T S`` of (s3_20): ``[W_i^T S]_i``.

    Parameters
    ----------
    W : casadi.SX or casadi.MX
        Weights, row-major per axis (``n l`` entries, ``W[i*l:(i+1)*l] = W_i``).
    S : casadi.SX or casadi.MX
        Shared hidden layer ``S(Z)`` (``l`` entries), e.g. from :func:`rbf_features`.
    n : int
        Number of axes (networks).

    Returns
    -------
    casadi.SX or casadi.MX
        Column of ``n`` entries ``W_i^T S``.

    Raises
    ------
    ValueError
        If ``W`` does not have ``n l`` entries.
    """
    l = S.shape[0]
    if W.shape[0] != n * l:
        raise ValueError(f"nn_output: W has {W.shape[0]} entries, expected n*l = {n}*{l}")
    return ca.vertcat(*[ca.dot(W[i * l:(i + 1) * l], S) for i in range(n)])


def _is_one(v) -> bool:
    """A plain number equal to 1 (its product is skipped, so the default laws keep their exact expressions)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and float(v) == 1.0


def adaptive_law(W, S, z2, *, law: str, k4: float, k5: float, p_c: float, q_c: float, eps: float = 0.0,
                 gamma=1.0, gain_on: str = "drive", sigma_gamma=1.0, sigma=None):
    """Weight rate ``dW_hat`` for every axis.

    ``law="fixed_time"``: (s3_22) with Remark 3 and the adaptation gain ``Gamma`` (the paper prints
    none; ``gamma = 1`` is the printed law), ``gain_on="drive"``:
    ``dW_i = Gamma S z2_i - k4 sig(W_i)^(2p_c-1) - k5 sig(W_i)^(2q_c-1)``, ``gain_on="whole"``:
    ``dW_i = Gamma (S z2_i - k4 sig(W_i)^(2p_c-1) - k5 sig(W_i)^(2q_c-1))``;
    ``law="sigma"``: the traditional law (sigma-modification, [RN103])
    ``dW_i = Gamma_s (S z2_i - sigma_s W_i)`` (``sigma_s = k4`` when ``sigma`` is ``None``).
    ``eps`` regularises the ``2 q_c - 1 < 1`` power (see :func:`signed_power`). Gains may be numbers or
    CasADi symbols (runtime gains); a number equal to 1 multiplies nothing.

    Parameters
    ----------
    W : casadi.SX or casadi.MX
        Weight estimate ``W_hat``, row-major per axis (``n l`` entries).
    S : casadi.SX or casadi.MX
        Shared hidden layer ``S(Z)`` (``l`` entries).
    z2 : casadi.SX or casadi.MX
        Velocity-level error ``z_2`` (``n`` entries) that drives the law.
    law : {"fixed_time", "sigma"}
        Which adaptive law (:data:`LAWS`).
    k4 : float
        Gain ``k_4`` of (s3_22) (the sigma-modification gain for ``law="sigma"``).
    k5 : float
        Gain ``k_5`` of (s3_22); unused for ``law="sigma"``.
    p_c : float
        Exponent ``p_c`` of (s3_22) (power ``2 p_c - 1``).
    q_c : float
        Exponent ``q_c`` of (s3_22) (power ``2 q_c - 1``).
    eps : float
        Regularisation of the ``2 q_c - 1`` power (:func:`signed_power`); 0 = exact.
    gamma : float or casadi.SX
        ``Gamma`` of (s3_22) (``[nn] gamma``).
    gain_on : {"drive", "whole"}
        Where ``Gamma`` acts (``[readings] nn_gain``).
    sigma_gamma : float or casadi.SX
        ``Gamma_s`` of the sigma-modification (``[nn] sigma_gamma``).
    sigma : float or casadi.SX, optional
        ``sigma_s`` of the sigma-modification (``[nn] sigma``); ``None``: ``k4``.

    Returns
    -------
    casadi.SX or casadi.MX
        ``dW_hat``, the shape of ``W``.

    Raises
    ------
    ValueError
        If ``law`` or ``gain_on`` is unknown or ``W`` does not have ``n l`` entries.
    """
    if law not in LAWS:
        raise ValueError(f"NN law must be one of {LAWS}, got {law!r}")
    if gain_on not in GAIN_ON:
        raise ValueError(f"gain_on must be one of {GAIN_ON}, got {gain_on!r}")
    n = z2.shape[0]
    if W.shape[0] != n * S.shape[0]:
        raise ValueError(f"W has {W.shape[0]} entries, expected n*l = {n}*{S.shape[0]}")
    drive = ca.vertcat(*[S * z2[i] for i in range(n)])
    if law == "sigma":
        rate = drive - (k4 if sigma is None else sigma) * W
        return rate if _is_one(sigma_gamma) else sigma_gamma * rate
    if gain_on == "drive" and not _is_one(gamma):
        drive = gamma * drive
    # dW_hat is integrated, never differentiated
    rate = (drive - k4 * signed_power(W, 2 * p_c - 1, differentiated=False)
            - k5 * signed_power(W, 2 * q_c - 1, eps, differentiated=False))
    return gamma * rate if gain_on == "whole" and not _is_one(gamma) else rate
