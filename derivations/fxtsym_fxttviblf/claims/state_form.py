"""Claim of Section II-D: the state form (eq5) of the Cartesian dynamics (eq3)."""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.models import plant
from fxtsym.certify import Domain, Problem, coord
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _arm_functions, arm_samples, eval_matrix, residual_result, transpose
from fxtsym_fxttviblf.claims.arm_model import CXG, ETA2G, FEG, FXG, GXG, ID_TOL, MXG, UG


@claim("eq5", section="II-D", summary="state form of (eq3)",
       printed=lambda: MXG.inv() * (-CXG * ETA2G - GXG - FXG + FEG + UG),
       latex=r"\dot{\eta}_2={M_x}^{-1}\left( -C_x\eta_2-G_x-F_x+f_e+u \right)")
def check_eq5(printed, ctx: Context) -> Result:
    """(eq5): ``eta2dot = Mx^-1(-Cx eta2 - Gx - Fx + fe + u)`` equals the true Cartesian acceleration.

    Truth: ``qdd`` from (eq1) with random ``tau_c, tau_e``, then ``xdd = d^2/dt^2 fk(q(t))``;
    ``u = J^-T tau_c``, ``fe = J^-T tau_e``, ``eta2 = J qd``; ``Mx .. Fx`` from (eq4) by NumPy.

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
    s = arm_samples(ctx)
    n = s["q1"].size
    tc = ctx.rng.uniform(-20, 20, (n, 2, 1))
    te = ctx.rng.uniform(-20, 20, (n, 2, 1))
    M, C, G, F, J, Jd = (s[k] for k in ("_M", "_C", "_G", "_F", "_J", "_Jd"))
    qd = s["_qd"]
    qdd = np.linalg.solve(M, tc + te - C @ qd - G - F)
    fns = _arm_functions()
    vals = (s["q1"], s["q2"], s["dq1"], s["dq2"], qdd[:, 0, 0], qdd[:, 1, 0], s["m1"], s["m2"], s["l1"], s["l2"],
            np.full(n, plant.GRAVITY))
    xdd = fns["xdd"](*vals)
    Ji = np.linalg.inv(J)
    JiT = transpose(Ji)
    Mx = JiT @ M @ Ji
    Cx = JiT @ (C - M @ Ji @ Jd) @ Ji
    v = {}
    for name, arr in (("Mx", Mx), ("Cx", Cx)):
        for i in range(2):
            for j in range(2):
                v[f"{name}{i + 1}{j + 1}"] = arr[:, i, j]
    for name, arr in (("Gx", JiT @ G), ("Fx", JiT @ F), ("fe", JiT @ te), ("u", JiT @ tc), ("eta2", J @ qd)):
        for i in range(2):
            v[f"{name}{i + 1}"] = arr[:, i, 0]
    acc = eval_matrix(printed, v)
    # rounding scale of Mx^-1 (sum of terms): |Mx^-1| (|Cx||eta2| + |Gx| + |Fx| + |fe| + |u|)
    terms = (np.abs(Cx) @ np.abs(J @ qd) + np.abs(JiT @ G) + np.abs(JiT @ F) + np.abs(JiT @ te)
             + np.abs(JiT @ tc))
    scale = np.abs(np.linalg.inv(Mx)) @ terms + np.abs(xdd)
    return residual_result(acc - xdd, scale, s, f"eta2dot vs d^2/dt^2 fk(q(t)) with qdd from (eq1); {n} samples",
                            note="eta1dot = eta2 holds by definition (eta1 = x, eta2 = xdot)")


@certificate("eq5")
def certify_eq5(printed):
    """(eq5) solves (eq3) for ``eta2dot``: ``Mx eta2dot + Cx eta2 + Gx + Fx - fe - u = 0`` with
    ``eta1 = x``, ``eta2 = xdot`` (a rational identity in the generic entries, ``det Mx != 0``; (eq3) and
    (eq4) are certified on the arm by their own claims).

    The box (for a planted error) keeps ``Mx`` diagonally dominant, hence invertible.

    Parameters
    ----------
    printed : object
        ``eta2dot`` in generic entries, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    res = list(MXG * sp.Matrix(printed) + CXG * ETA2G + GXG + FXG - FEG - UG)
    used = set().union(*(sp.sympify(r).free_symbols for r in res))
    ranges = {**{str(MXG[i, i]): (1.0, 3.0) for i in range(2)}, str(MXG[0, 1]): (-0.5, 0.5),
              str(MXG[1, 0]): (-0.5, 0.5)}
    coords = tuple((coord(str(x)), *ranges.get(str(x), (-5.0, 5.0)))
                   for x in (*MXG, *CXG, *GXG, *FXG, *FEG, *UG, *ETA2G) if x in used)
    dom = Domain("(eq3) in the state eta1 = x, eta2 = xdot: symbolic, a rational identity in the generic entries "
                 "of Mx, Cx, Gx, Fx, fe, u, eta2 (every det Mx != 0); box searched otherwise: Mx_ii in [1, 3], "
                 "Mx_ij in [-0.5, 0.5], the other entries in [-5, 5]", coords)
    return [Problem(f"(Mx eta2dot + Cx eta2 + Gx + Fx - fe - u)[{i}] = 0", dom, r, kind="eq", tol=ID_TOL)
            for i, r in enumerate(res)]
