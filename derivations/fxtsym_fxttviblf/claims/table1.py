"""Claims on Section IV's simulation data (Table I): q(0), x(0), the gains, the NN, and J non-singular
along the run.
"""
from __future__ import annotations

from fractions import Fraction
import math

import numpy as np
import sympy as sp

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _t_grid, not_applicable
from fxtsym_fxttviblf.claims.admittance import admittance_error, xd_paper
from fxtsym_fxttviblf.claims.two_link_arm import LS, Q, _printed


Q0_PRINTED = (0.5236, 2.0944)
X0_PRINTED = (0.0, 0.0)


def _fk_num(q1, q2, l1=0.3, l2=0.3):
    return np.array([l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l1 * np.sin(q1) + l2 * np.sin(q1 + q2)])


THETA_PRINTED = {"theta_1": (10, 0.01), "theta_2": (20, 0.01)}
TABLE1_GAINS = {"p_c": 3.0, "q_c": 99 / 101, "theta": ((10, 0.01), (20, 0.01)), "kappa1": (5, 22), "k1": (5, 22),
                "k2": (100, 2000), "k3": (200, 3000), "k4": 0.001, "k5": 0.001, "km": 20, "kb": 20, "kk": 100}
TABLE1_NN = {"l": 8, "Z": ("q1", "q2", "dq1", "dq2", "alpha1", "alpha2", "dalpha1", "dalpha2"),
             "C": (-25, -15, -5, -1, 1, 5, 15, 25), "B": 40}


@claim("sec4.singular", section="II-A / IV", summary="J non-singular on Section IV's data",
       printed=lambda: _printed()["J"],
       latex=(r"we assume the Jacobian is known and non-singular in this paper.", r"J\left( q \right) =\left[ \begin{matrix} -l_1s_1-l_2s_{12}& -l_2s_{12}\\ l_1c_1+l_2c_{12}& l_2c_{12}\\ \end{matrix} \right]"))
def check_singular(printed, ctx: Context) -> Result:
    """Section II's assumption "J non-singular" on Section IV's data: ``det J = l1 l2 sin q2``.

    Singular iff ``|x| in {0, l1 + l2}`` (``l1 = l2``). Checked along ``x_d``, ``x_r`` (closed form of (eq10))
    and at ``x(0)`` (printed and FK).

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
    det = sp.simplify(sp.Matrix(printed).det())
    l1, l2 = 0.3, 0.3

    def abs_det(x):
        r2 = (x**2).sum(axis=0)
        c2 = np.clip((r2 - l1**2 - l2**2) / (2 * l1 * l2), -1, 1)
        return l1 * l2 * np.sqrt(1 - c2**2)

    t = _t_grid(ctx)
    xd, _, _ = xd_paper(t)
    xr = np.stack([xd[i] + admittance_error(t, a)[0] for i, a in enumerate((1.0, 2.0))])
    d_xd, d_xr = abs_det(xd).min(), abs_det(xr).min()
    d_x0p = float(abs_det(np.array(X0_PRINTED)[:, None])[0])
    d_x0 = float(abs_det(_fk_num(*Q0_PRINTED)[:, None])[0])
    method = f"det J = {det} (symbolic); |det J| along x_d, x_r on {t.size} times"
    note = (f"min |det J|: along x_d {d_xd:.4g}, along x_r {d_xr:.4g}, at FK(q0) {d_x0:.4g}, at printed x(0) = 0: "
            f"{d_x0p:.2g}; the origin (singular) lies inside the constraint box |x_i| <= |k_c_i|, so the BLF does "
            "not keep the arm away from the singularity, and lambda_max(M_x) is unbounded there")
    if det != sp.simplify(LS[0] * LS[1] * sp.sin(Q[1])):
        return Result("fail", method, note="det J is not l1 l2 sin q2: " + note)
    if d_xd > 0 and d_xr > 0 and d_x0 > 0:
        return Result("conditional", method, condition="0 < |x| < l1 + l2 (away from the origin and the workspace "
                      "boundary): holds along x_d, x_r and at FK(q0); violated at the printed x(0) = [0, 0]",
                      note=note)
    return Result("fail", method, note=note)


@claim("table1.q0", section="Table I", summary="q(0) = (pi/6, 2pi/3) rounded",
       printed=Q0_PRINTED,
       latex=r"$q\left(0\right)=\left[0.5236,2.0944\right]^T$")
def check_q0(printed, ctx: Context) -> Result:
    """Table I ``q(0) = [0.5236, 2.0944]`` as 4-decimal roundings of ``[pi/6, 2 pi/3]``.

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
    ref = np.array([math.pi / 6, 2 * math.pi / 3])
    err = np.abs(np.asarray(printed, float) - ref)
    ok = bool(np.all(err <= 5e-5))
    x_r = _fk_num(*printed)
    x_e = _fk_num(*ref)
    return Result("pass" if ok else "fail", "exact comparison with pi/6, 2pi/3", float(err.max()),
                  float((err / ref).max()), None if ok else {"printed": list(printed), "pi/6, 2pi/3": ref.tolist()},
                  note=f"|q0 - (pi/6, 2pi/3)| = ({err[0]:.2g}, {err[1]:.2g}) rad; FK(printed q0) - FK(exact) = "
                       f"({x_r[0] - x_e[0]:.2g}, {x_r[1] - x_e[1]:.2g}) m")


@claim("table1.x0", section="Table I", summary="x(0) = FK(q(0))",
       printed=X0_PRINTED,
       latex=(r"$q\left(0\right)=\left[0.5236,2.0944\right]^T$", r"$x\left(0\right)=\left[0,0\right]^T$"))
def check_x0(printed, ctx: Context) -> Result:
    """Table I ``x(0) = [0, 0]`` against the forward kinematics of Table I's ``q(0)``.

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
    fk = _fk_num(*Q0_PRINTED)
    err = np.abs(np.asarray(printed, float) - fk)
    ok = bool(np.all(err <= 1e-3))
    s2 = math.sin(Q0_PRINTED[1])
    note = (f"FK(q0) = ({fk[0]:.3g}, {fk[1]:.6g}) m; det J(q0) = l1 l2 sin q2 = {0.09 * s2:.4g}; x = [0, 0] "
            "would need q2 = pi (det J = 0, singular; see sec4.singular)")
    if ok:
        return Result("pass", "forward kinematics of q(0) (l1 = l2 = 0.3)", float(err.max()), None, note=note)
    return Result("fail", "forward kinematics of q(0) (l1 = l2 = 0.3)", float(err.max()), float(err.max() / 0.3),
                  {"printed_x0": list(printed), "FK_q0": fk.tolist()}, corrected="x(0) = [0, 0.3]^T", note=note)


@claim("table1.theta", section="Table I", summary="theta gains as pairs",
       printed=THETA_PRINTED,
       latex=r"$\theta_1=\left[10,0.01\right]$, $\theta_2=\left[20,0.01\right]$")
def check_theta(printed, ctx: Context) -> Result:
    """Table I's ``theta_1 = [10, 0.01]``, ``theta_2 = [20, 0.01]``: pairs for scalar gains of (s3_9).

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
    return Result("unchecked", "ambiguous notation",
                  note="(s3_9) has scalar theta_1, theta_2 (no axis index), Table I prints pairs. Readings: "
                       "(a) 'pairs_per_axis' (default): the pair after theta_i is (theta_1, theta_2) of axis i, "
                       "theta_1 = (10, 20), theta_2 = (0.01, 0.01); (b) 'per_axis': theta_1 = (10, 0.01), "
                       "theta_2 = (20, 0.01). Both are positive, so Theorem 1's conditions hold either way")


@claim("table1.conditions", section="Table I", summary="gains satisfy the design's conditions",
       printed=TABLE1_GAINS,
       latex=(r"${p_c}=3$, ${q_c}=\frac{99}{101}$", r"$k_1=diag\left[5,22\right]$, $k_2=diag\left[100,2000\right]$"))
def check_table1_conditions(printed, ctx: Context) -> Result:
    """Table I against the conditions the design needs (Lemma 1, 3, 5, 6, (s3_36), (eq10)).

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
    g = printed
    q = Fraction(g["q_c"]).limit_denominator(1001)
    checks = {
        "p_c > 1": g["p_c"] > 1,
        "0 < q_c < 1": 0 < g["q_c"] < 1,
        "q_c ratio of odd integers (Lemmas 3, 6)": q.numerator % 2 == 1 and q.denominator % 2 == 1,
        "2p_c - 1 odd integer (Lemma 5 in (s3_26))": float(2 * g["p_c"] - 1).is_integer() and int(2 * g["p_c"] - 1) % 2 == 1,
        "2q_c - 1 = odd/odd (real sign-preserving z^(2q_c-1))": (2 * q - 1).numerator % 2 == 1,
        "1/2 < q_c < 1 (Lemma 6 with v = q_c)": 0.5 < g["q_c"] < 1,
        "k_1 - I/2 > 0 (s3_36)": all(k - 0.5 > 0 for k in g["k1"]),
        "k_2, k_3, kappa_1, k_4, k_5 > 0": all(x > 0 for x in (*g["k2"], *g["k3"], *g["kappa1"], g["k4"], g["k5"])),
        "theta > 0 (both readings)": all(x > 0 for pair in g["theta"] for x in pair),
        "k_m, k_b, k_k > 0 (stable admittance)": all(x > 0 for x in (g["km"], g["kb"], g["kk"])),
    }
    bad = [k for k, v in checks.items() if not v]
    return Result("pass" if not bad else "fail", "exact checks of the printed values",
                  counterexample={"violated": bad} if bad else None,
                  note=f"q_c = {q}, 2q_c - 1 = {2 * q - 1}; " + "; ".join(f"{k}: {v}" for k, v in checks.items()))


@claim("table1.nn", section="Table I", summary="NN dimensions",
       printed=TABLE1_NN,
       latex=(r"$l=8$, $Z=\left[q_1,q_2,\dot{q}_1,\dot{q}_2,\alpha_1,\alpha_2,\dot{\alpha_1},\dot{\alpha_2}\right]^T$", r"$C=\left[-25,-15,-5,-1,1,5,15,25\right]$, $B=40$"))
def check_table1_nn(printed, ctx: Context) -> Result:
    """Table I "NNs": ``Z`` has ``4n = 8`` entries as (s3_21)'s ``Z_i``, and ``l = 8`` centres.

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
    zs, l_, c = printed["Z"], printed["l"], printed["C"]
    ok = len(zs) == 4 * 2 and len(c) == l_ and len(set(zs)) == len(zs)
    return Result("pass" if ok else "fail", "count", note=f"dim Z = {len(zs)}, l = {l_}, |C| = {len(c)}; each "
                  "centre is c_j * (1, ..., 1) in R^8 (one scalar per node), width B = 40 for all nodes")


not_applicable('values printed in Table I (exact checks, counts, notation)',
               'table1.q0', 'table1.x0', 'table1.theta', 'table1.conditions', 'table1.nn')
not_applicable('det J along the simulated reference trajectories x_d(t), x_r(t) (an ODE): no box domain',
               'sec4.singular')
