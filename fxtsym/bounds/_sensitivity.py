"""Sensitivity of ``T_max`` to the gains: ``dT_max/d log g`` through the active branch of each ``min``.

``alpha, beta, v_1, v_2`` are minima of smooth branches (the CasADi expressions of
:mod:`fxtsym.bounds._formulas`, differentiated by CasADi AD); the right derivative of a ``min`` is the min
over its active branches, so ``T = A/a + B/b`` has the right directional derivative ``max`` over the active
pairs. ``m`` task axes, per-axis gains.
"""
from __future__ import annotations

import math

import casadi as ca

from fxtsym.bounds._formulas import alpha_factor, lambda_branches, tmax_classical_expr, v1_factor
from fxtsym.config import Gains

__all__ = ["sensitivity", "most_sensitive"]


def _branch_tables(gains: Gains, nodes: int, lemma3_exponent: str, c_up: float = 1.0):
    """Symbols, the smooth branches of every ``min`` in ``alpha, beta, v_1, v_2`` (named by their gain), values."""
    n = gains.n
    S = {}
    for name in ("theta1", "theta2", "k2", "k3"):
        for i in range(n):
            S[f"{name}[{i + 1}]"] = ca.SX.sym(f"{name}_{i + 1}")
    for name in ("k4", "k5", "lambda_max_Mx", "p_c", "q_c"):
        S[name] = ca.SX.sym(name)
    vec = {name: [S[f"{name}[{i + 1}]"] for i in range(n)] for name in ("theta1", "theta2", "k2", "k3")}
    br = lambda_branches(vec["theta1"], vec["theta2"], vec["k2"], vec["k3"], S["k4"], S["k5"], S["p_c"], S["q_c"],
                         n, nodes, S["lambda_max_Mx"], lemma3_exponent, c_up)
    names = {"1": [f"theta1[{i + 1}]" for i in range(n)], "2": [f"theta2[{i + 1}]" for i in range(n)],
             "3": [f"k2[{i + 1}]" for i in range(n)], "4": [f"k3[{i + 1}]" for i in range(n)],
             "5": ["k4"], "6": ["k5"]}
    br = {k: dict(zip(names[k], br[k])) for k in br}
    vals = {"p_c": gains.p_c, "q_c": gains.q_c, "k4": gains.k4, "k5": gains.k5}
    for name in ("theta1", "theta2", "k2", "k3"):
        for i, x in enumerate(getattr(gains, name)):
            vals[f"{name}[{i + 1}]"] = x
    return S, br, vals


_GAIN_VECTORS = ("theta1", "theta2", "k2", "k3", "kappa1", "k1")


def sensitivity(gains: Gains, nodes: int, lam_max_mx: float, v: float, *,
                lemma3_exponent: str = "applied", c_up: float = 1.0) -> dict:
    """``dT_max/d log g`` for raising each gain ``g`` (right derivative through the active ``min`` branches).

    ``T = A/a + B/b`` with ``a = c min_j f_j``, ``b = min_k h_k`` (smooth branches ``f_j, h_k``): for a
    direction ``d``, ``D_d T = max over active (j, k) of D_d T_jk`` (``T`` decreases in ``a``, ``b``, and the
    right derivative of a ``min`` is the min over the active branches). Ties (e.g. equal ``theta2`` on
    every axis) make raising one component alone ineffective (0), so whole gain vectors are reported too.
    ``p_c``, ``q_c`` rows are ``dT/d value`` (formal: they must stay admissible).

    Parameters
    ----------
    gains : fxtsym.config.Gains
        Per-axis gains (``m = gains.n`` axes).
    nodes : int
        RBF nodes per axis.
    lam_max_mx : float
        The ``lambda_max(M_x)`` the constants use.
    v : float
        Lemma 1's ``v`` (model-free bound).
    lemma3_exponent : {"applied", "printed"}
        Where Lemma 3 is applied.
    c_up : float, optional
        The barrier's Lemma-2-type constant (:func:`fxtsym.bounds._formulas.lambda_branches`).

    Returns
    -------
    dict
        ``{"model_free": rows, "model_based": rows, "T_model_free": T, "T_model_based": T}``; each row has
        ``gain, value, dT, kind, active``. Empty rows and a ``note`` if ``lam_max_mx`` is infinite.
    """
    if not math.isfinite(lam_max_mx):
        return {"model_free": [], "model_based": [], "note": "T_max is infinite (lambda_max(M_x) unbounded)"}
    S, br, vals = _branch_tables(gains, nodes, lemma3_exponent, c_up)
    vals = dict(vals)
    vals["lambda_max_Mx"] = lam_max_mx
    keys = list(S)
    x_all = ca.vertcat(*[S[k] for k in keys])
    x_val = [vals[k] for k in keys]
    p, q = S["p_c"], S["q_c"]

    def value(e) -> float:
        return float(ca.Function("e", [x_all], [e])(x_val))

    def active(groups):
        items = [(lbl, name, e) for lbl in groups for name, e in br[lbl].items()]
        num = [(lbl, name, e, value(e)) for lbl, name, e in items]
        mn = min(x[3] for x in num)
        return [x for x in num if x[3] <= mn * (1 + 1e-12)]

    def rows_for(kind):
        if kind == "model_free":
            A = active(("1", "3", "5"))
            B = active(("2", "4", "6"))
            fac, vuse = alpha_factor(p), v
        else:
            A = active(("1", "3"))
            B = active(("2", "4"))
            fac, vuse = v1_factor(p), 1.0
        combos = [tmax_classical_expr(fac * a[2], b[2], p, q, vuse) for a in A for b in B]
        T0 = value(combos[0])
        grads = ca.Function("g", [x_all], [ca.jacobian(ca.vertcat(*combos), x_all)])(x_val).full()

        def dir_deriv(direction):  # {gain name: weight}: sum_s w_s dT/ds, max over the active pairs
            return float(max(sum(w * row[keys.index(k)] for k, w in direction.items()) for row in grads))

        rows = []
        labels = {"1": "lambda1", "2": "lambda2", "3": "lambda3", "4": "lambda4", "5": "lambda5", "6": "lambda6"}
        act = "alpha/v1 <- " + ", ".join(f"{labels[a[0]]}({a[1]})" for a in A) + "; beta/v2 <- " + \
              ", ".join(f"{labels[b[0]]}({b[1]})" for b in B)
        for vec in ("theta1", "theta2", "k2", "k3"):
            comp = [k for k in S if k.startswith(vec + "[")]
            for k in comp:
                rows.append(dict(gain=k, value=vals[k], dT=dir_deriv({k: vals[k]}), kind="log"))
            rows.append(dict(gain=vec, value=[vals[k] for k in comp],
                             dT=dir_deriv({k: vals[k] for k in comp}), kind="log (whole vector)"))
        for k in ("k4", "k5"):
            rows.append(dict(gain=k, value=vals[k], dT=dir_deriv({k: vals[k]}), kind="log"))
        for k in ("kappa1", "k1"):
            rows.append(dict(gain=k, value=list(getattr(gains, k)), dT=0.0,
                             kind="log (does not enter lambda_1..lambda_6)"))
        rows.append(dict(gain="lambda_max_Mx", value=lam_max_mx,
                         dT=dir_deriv({"lambda_max_Mx": lam_max_mx}), kind="log (not a gain)"))
        rows.append(dict(gain="p_c", value=gains.p_c, dT=dir_deriv({"p_c": 1.0}), kind="d/d value (exponent)"))
        rows.append(dict(gain="q_c", value=gains.q_c, dT=dir_deriv({"q_c": 1.0}), kind="d/d value (exponent)"))
        for r in rows:
            r["active"] = act
        return rows, T0

    mf, T_mf = rows_for("model_free")
    mb, T_mb = rows_for("model_based")
    return {"model_free": mf, "model_based": mb, "T_model_free": T_mf, "T_model_based": T_mb}


def most_sensitive(rows: list) -> str | None:
    """Gain (scalar or whole vector) whose increase cuts ``T_max`` fastest per e-fold.

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`sensitivity`.

    Returns
    -------
    str or None
        The gain's name, ``None`` if no increase cuts ``T_max``.
    """
    cand = [r for r in rows if r["kind"] in ("log", "log (whole vector)") and r["dT"] < 0]
    if not cand:
        return None
    return min(cand, key=lambda r: r["dT"])["gain"]
