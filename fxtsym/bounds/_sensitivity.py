"""Sensitivity of ``T_max`` to the gains: ``dT_max/d log g`` through the active branch of each ``min``.

``alpha, beta, v_1, v_2`` are minima of smooth branches (SymPy expressions of the gains); the right
derivative of a ``min`` is the min over its active branches, so ``T = A/a + B/b`` has the right directional
derivative ``max`` over the active pairs. ``m`` task axes, per-axis gains.
"""
from __future__ import annotations

import math

import sympy as sp

from fxtsym.config import Gains

__all__ = ["sensitivity", "most_sensitive"]


def _branch_tables(gains: Gains, nodes: int, lemma3_exponent: str):
    """Symbols and the smooth branches of every ``min`` in ``alpha, beta, v_1, v_2``."""
    n = gains.n
    S = {}
    for name in ("theta1", "theta2", "k2", "k3"):
        for i in range(n):
            S[f"{name}[{i + 1}]"] = sp.Symbol(f"{name}_{i + 1}", positive=True)
    for name in ("k4", "k5"):
        S[name] = sp.Symbol(name, positive=True)
    S["lambda_max_Mx"] = sp.Symbol("Lambda", positive=True)
    S["p_c"], S["q_c"] = sp.Symbol("p", positive=True), sp.Symbol("q", positive=True)
    p, q, Lam = S["p_c"], S["q_c"], S["lambda_max_Mx"]
    qq = 2 * q - 1 if lemma3_exponent == "applied" else q
    n2 = (2**qq - 1) / (1 + qq) * (1 - 2 ** (qq * (qq - 1)))
    br = {
        "1": {f"theta1[{i + 1}]": S[f"theta1[{i + 1}]"] * n ** (1 - p) for i in range(n)},
        "2": {f"theta2[{i + 1}]": S[f"theta2[{i + 1}]"] for i in range(n)},
        "3": {f"k2[{i + 1}]": S[f"k2[{i + 1}]"] * n ** (1 - p) / Lam**p for i in range(n)},
        "4": {f"k3[{i + 1}]": S[f"k3[{i + 1}]"] / Lam**q for i in range(n)},
        "5": {"k4": 2**p * S["k4"] * sp.Integer(nodes) ** (1 - p) * n ** (1 - p)},
        "6": {"k5": 2**q * S["k5"] * n2},
    }
    vals = {S["p_c"]: gains.p_c, S["q_c"]: gains.q_c, S["k4"]: gains.k4, S["k5"]: gains.k5}
    for name in ("theta1", "theta2", "k2", "k3"):
        for i, x in enumerate(getattr(gains, name)):
            vals[S[f"{name}[{i + 1}]"]] = x
    return S, br, vals


_GAIN_VECTORS = ("theta1", "theta2", "k2", "k3", "kappa1", "k1")


def sensitivity(gains: Gains, nodes: int, lam_max_mx: float, v: float, *,
                lemma3_exponent: str = "applied") -> dict:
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

    Returns
    -------
    dict
        ``{"model_free": rows, "model_based": rows, "T_model_free": T, "T_model_based": T}``; each row has
        ``gain, value, dT, kind, active``. Empty rows and a ``note`` if ``lam_max_mx`` is infinite.
    """
    if not math.isfinite(lam_max_mx):
        return {"model_free": [], "model_based": [], "note": "T_max is infinite (lambda_max(M_x) unbounded)"}
    S, br, vals = _branch_tables(gains, nodes, lemma3_exponent)
    vals = dict(vals)
    vals[S["lambda_max_Mx"]] = lam_max_mx
    p, q = S["p_c"], S["q_c"]
    vv = sp.Float(v)

    def active(groups):
        items = [(lbl, name, e) for lbl in groups for name, e in br[lbl].items()]
        num = [(lbl, name, e, float(e.subs(vals))) for lbl, name, e in items]
        mn = min(x[3] for x in num)
        return [x for x in num if x[3] <= mn * (1 + 1e-12)]

    def rows_for(kind):
        if kind == "model_free":
            A = active(("1", "3", "5"))
            B = active(("2", "4", "6"))
            ca_, vuse = 3 ** (1 - p), vv
        else:
            A = active(("1", "3"))
            B = active(("2", "4"))
            ca_, vuse = 2 ** (1 - p), sp.Integer(1)
        combos = [(a, b, 1 / (ca_ * a[2] * vuse * (p - 1)) + 1 / (b[2] * vuse * (1 - q))) for a in A for b in B]
        T0 = float(combos[0][2].subs(vals))

        def dir_deriv(direction):  # {symbol: weight}: sum_s w_s dT/ds
            out = []
            for _, _, T in combos:
                out.append(float(sum(w * sp.diff(T, s_) for s_, w in direction.items()).subs(vals)))
            return max(out)

        rows = []
        labels = {"1": "lambda1", "2": "lambda2", "3": "lambda3", "4": "lambda4", "5": "lambda5", "6": "lambda6"}
        act = "alpha/v1 <- " + ", ".join(f"{labels[a[0]]}({a[1]})" for a in A) + "; beta/v2 <- " + \
              ", ".join(f"{labels[b[0]]}({b[1]})" for b in B)
        for vec in ("theta1", "theta2", "k2", "k3"):
            comp = [k for k in S if k.startswith(vec + "[")]
            for k in comp:
                rows.append(dict(gain=k, value=vals[S[k]], dT=dir_deriv({S[k]: S[k]}), kind="log"))
            rows.append(dict(gain=vec, value=[vals[S[k]] for k in comp],
                             dT=dir_deriv({S[k]: S[k] for k in comp}), kind="log (whole vector)"))
        for k in ("k4", "k5"):
            rows.append(dict(gain=k, value=vals[S[k]], dT=dir_deriv({S[k]: S[k]}), kind="log"))
        for k in ("kappa1", "k1"):
            rows.append(dict(gain=k, value=list(getattr(gains, k)), dT=0.0,
                             kind="log (does not enter lambda_1..lambda_6)"))
        rows.append(dict(gain="lambda_max_Mx", value=lam_max_mx,
                         dT=dir_deriv({S["lambda_max_Mx"]: S["lambda_max_Mx"]}), kind="log (not a gain)"))
        rows.append(dict(gain="p_c", value=gains.p_c, dT=dir_deriv({p: 1}), kind="d/d value (exponent)"))
        rows.append(dict(gain="q_c", value=gains.q_c, dT=dir_deriv({q: 1}), kind="d/d value (exponent)"))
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
