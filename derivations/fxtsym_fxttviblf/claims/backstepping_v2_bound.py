"""Claims of V2dot's fixed-time bound: (s3_15) by Lemmas 4 and 8, (s3_16) in V2, and its constants
lambda3, lambda4 (s3_17), for both readings of M (Cartesian M_x and joint-space M).
"""
from __future__ import annotations

import numpy as np

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _blf_axes, _concat, _conditional, _equal_result, _ev, _exponents, _first_failure, _ineq_result, _loguni, _signed
from fxtsym_fxttviblf.claims._symbols import CROSS, CROSS_I, L3, L4, LK2, LK3, LMAX, N, NZ2, P, Q, QM, V2
from fxtsym_fxttviblf.claims.backstepping_v2 import _call, _joint_samples, _plant_functions, printed_s3_15_line1


def printed_s3_16_final():
    """(s3_16) last line.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -CROSS - L3 * V2**P - L4 * V2**Q


PRINTED_S3_17 = {"lambda3": LK2 / LMAX**P * N ** (1 - P), "lambda4": LK3 / LMAX**Q}


def _s3_15_groups(ctx: Context) -> dict:
    """Per-axis samples for (s3_15), n = 1..4 axes, aggregated; kinds 1, 2 are Lemma 4's equality cases."""
    rng = ctx.rng
    counts = (1, 2, 3, 4)
    per = -(-ctx.samples // len(counts))
    groups = []
    line1 = printed_s3_15_line1()
    for m in counts:
        b = _blf_axes(ctx, per, m)
        z2 = _signed(rng, -3, 2, (m, per))
        k1, k2, k3 = _loguni(rng, -8, 2, (m, per)), _loguni(rng, -2, 3, (m, per)), _loguni(rng, -2, 3, (m, per))
        p, q = _exponents(rng, per)
        kind = rng.choice(3, per, p=[0.6, 0.2, 0.2])
        A, B = np.flatnonzero(kind == 1), np.flatnonzero(kind == 2)
        b["z1"][:, kind > 0] = 0.0
        z2[:, A] = rng.choice([-1.0, 1.0], (m, A.size)) * _loguni(rng, 0, 2, A.size)
        k2[:, A] = _loguni(rng, -2, 3, A.size)
        k3[:, A] = k2[:, A] * 1e-14
        k1[:, A] = k2[:, A] * 1e-14
        z2[:, B] = 1e-200  # not 0: z2^{2q_c-1} is unbounded at 0 for q_c < 1/2 (see s3_14)
        jj = rng.integers(0, m, B.size)
        z2[jj, B] = _signed(rng, -3, 0, B.size)
        k3[:, B] = _loguni(rng, -2, 3, B.size)
        k2[:, B] = k3[:, B] * 1e-14
        k1[:, B] = k3[:, B] * 1e-14
        lhs = sum(_ev(line1, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i], "k1": k1[i],
                              "k2": k2[i], "k3": k3[i], "p": p, "q": q}) for i in range(m))
        cross = sum(_ev(CROSS_I, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[i]})
                    for i in range(m))
        groups.append({"cross": cross, "z2tz2": (z2**2).sum(0), "lmin_k2": k2.min(0), "lmin_k3": k3.min(0),
                       "n": np.full(per, float(m)), "p": p, "q": q, "_lhs": lhs, "_tight": kind > 0})
    return _concat(groups)


def _s3_16_samples(ctx: Context) -> dict:
    """Arm samples for (s3_16)/(s3_17): M(q), M_x(q), their top eigenvectors; kinds 1/2: z2 along them."""
    f = _plant_functions()
    rng = ctx.rng
    n = ctx.samples
    j = _joint_samples(ctx, n)
    _, _, _, _, mx, mj = _call(f["terms"], j["q"], j["dq"], j["z2"], j["dalpha"])
    Mx = mx.T.reshape(n, 2, 2)
    Mj = mj.T.reshape(n, 2, 2)
    Mx = 0.5 * (Mx + Mx.transpose(0, 2, 1))
    ex, vx = np.linalg.eigh(Mx)
    ej, vj = np.linalg.eigh(Mj)
    z2 = j["z2"].T.copy()
    kind = rng.choice(3, n, p=[0.6, 0.2, 0.2])
    c = _signed(rng, -3, 1, n)
    z2[kind == 1] = (vx[:, :, 1] * c[:, None])[kind == 1]
    z2[kind == 2] = (vj[:, :, 1] * c[:, None])[kind == 2]
    b = _blf_axes(ctx, n, 2)
    b["z1"][:, kind > 0] = 0.0
    cross = sum(_ev(CROSS_I, {"z1": b["z1"][i], "x_r": b["x_r"][i], "k_c": b["k_c"][i], "z2": z2[:, i]})
                for i in range(2))
    k2, k3 = _loguni(rng, -2, 3, (2, n)), _loguni(rng, -2, 3, (2, n))
    p, q = _exponents(rng, n)
    return {"cross": cross, "z2tz2": (z2**2).sum(1), "lmin_k2": k2.min(0), "lmin_k3": k3.min(0),
            "n": np.full(n, 2.0), "p": p, "q": q, "V2": 0.5 * np.einsum("ni,nij,nj->n", z2, Mx, z2),
            "lmax_Mx": ex[:, 1], "lmax_Mj": ej[:, 1], "qf_Mx": np.einsum("ni,nij,nj->n", z2, Mx, z2),
            "qf_Mj": np.einsum("ni,nij,nj->n", z2, Mj, z2), "q1": j["q"][0], "q2": j["q"][1], "kind": kind}


_READINGS = {"Mx": ("lmax_Mx", "qf_Mx", 1), "joint": ("lmax_Mj", "qf_Mj", 2)}
_COND_MX = ("M in (s3_16)/(s3_17) read as the Cartesian inertia M_x of V2 = 1/2 z2^T M_x z2 (s3_12), "
            "lambda_max(M_x) at the current state (joint-space M(q), the paper's M elsewhere, fails)")


def _lmax_note() -> str:
    """lambda_max(M_x) near the singular configuration inside Section IV's constraint box."""
    f = _plant_functions()
    c = 1.0 / 600.0  # |x| = 0.6 |cos(q2/2)| = 1e-3 for l1 = l2 = 0.3
    qq = np.array([[0.0], [2 * np.arccos(c)]])
    mx, fk = (np.asarray(o, float) for o in f["mx_at"](qq))
    lm = np.linalg.eigvalsh(mx.reshape(2, 2).T).max()
    return (f"lambda_max(M_x) = {lm:.3g} at |x| = {np.linalg.norm(fk):.1g} (q2 -> pi, singular J); the Section IV box "
            "|x_i| <= k_c_i contains x = 0, so a constant lambda_3, lambda_4 over it is 0")


def check_s3_17(which: str):
    """(s3_17): (s3_16)'s final bound with this lambda, for both readings of M.

    Parameters
    ----------
    which : str
        ``'lambda3'`` or ``'lambda4'``.

    Returns
    -------
    callable
        The check ``(printed, ctx) -> Result`` of that constant.
    """
    def check(printed, ctx: Context) -> Result:
        s = _s3_16_samples(ctx)
        lhs = _ev(printed_s3_15(), s)
        lam = dict(PRINTED_S3_17, **{which: printed})
        final = printed_s3_16_final().subs({L3: lam["lambda3"], L4: lam["lambda4"]})
        out = {}
        for name, (lm, qf, _k) in _READINGS.items():
            r = dict(s, lmax_M=s[lm], z2tMz2=s[qf])
            out[name] = _ineq_result(lhs, _ev(final, r), r, tight=s["kind"] == 1,
                                     method=f"(s3_15) <= -cross - lambda3 V2^p - lambda4 V2^q, M := {name}",
                                     tight_desc="z2 along the top eigenvector of M_x")
        return _conditional(out["Mx"], out["joint"], condition=_COND_MX)
    return check


def printed_s3_15():
    """(s3_15) bound (second and third lines).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -CROSS - LK2 * N ** (1 - P) * (NZ2 / 2) ** P - LK3 * (NZ2 / 2) ** Q


@claim("s3_15", section="III", summary="bound of V2dot (Lemmas 4, 8)",
       printed=printed_s3_15,
       latex=r"&\le -\sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-\eta _{1_i}^{2}}}-\lambda _{\min}\left( k_2 \right) n^{1-p_c}\left( \frac{1}{2}\left\| z_2 \right\| ^2 \right) ^{p_c}\\ &\ \ \    -\lambda _{\min}\left( k_3 \right) \left( \frac{1}{2}\left\| z_2 \right\| ^2 \right) ^{q_c}")
def check_s3_15(printed, ctx: Context) -> Result:
    """(s3_15): first line <= bound (Lemmas 4, 8), sharp where Lemma 4 is an equality and k1 -> 0.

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
    s = _s3_15_groups(ctx)
    lhs, tight = s.pop("_lhs"), s.pop("_tight") > 0
    return _ineq_result(lhs, _ev(printed, s), s, method="first line of (s3_15) <= its bound, n = 1..4 axes, "
                        "diagonal gains", tight=tight,
                        tight_desc="k1 -> 0, z1 = 0 and Lemma 4's equality cases (equal |z2_i|, one z2_i)")


def printed_s3_16():
    """(s3_16) first two lines (the bound in 1/2 z2^T M z2).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return (-CROSS - LK2 / LMAX**P * N ** (1 - P) * (QM / 2) ** P - LK3 / LMAX**Q * (QM / 2) ** Q)


@claim("s3_16", section="III", summary="V2dot <= -cross - lambda3 V2^p - lambda4 V2^q",
       printed=printed_s3_16,
       latex=r"\dot{V}_2\le &- \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\frac{\lambda _{\min}\left( k_2 \right)}{\lambda _{\max}\left( M \right) ^{p_c}} n^{1-p_c}\left( \frac{1}{2}z_{2}^{T}Mz_2 \right) ^{p_c}\\ &-\frac{\lambda _{\min}\left( k_3 \right)}{\lambda _{\max}\left( M \right) ^{q_c}}\left( \frac{1}{2}z_{2}^{T}Mz_2 \right) ^{q_c}\\ =&- \sum_{i=1}^n{\frac{z_{1_i}z_{2_i}k_{c_i}^{2}}{k_{c_i}^{2}-{\eta _{1_i}}^2}}-\lambda _3V_2  ^{p_c}-\lambda _4V_2 ^{q_c}")
def check_s3_16(printed, ctx: Context) -> Result:
    """(s3_16) with M := M_x and M := joint-space M(q) (Lemma 8, and the '=' with V2 of (s3_12)).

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
    s = _s3_16_samples(ctx)
    lhs = _ev(printed_s3_15(), s)
    final = printed_s3_16_final().subs({L3: PRINTED_S3_17["lambda3"], L4: PRINTED_S3_17["lambda4"]})
    out = {}
    for name, (lm, qf, k) in _READINGS.items():
        r = dict(s, lmax_M=s[lm], z2tMz2=s[qf])
        rhs1, rhs2 = _ev(printed, r), _ev(final, r)
        lemma8 = _ineq_result(lhs, rhs1, r, method=f"(s3_15) <= (s3_16) lines 1-2, M := {name}",
                              tight=s["kind"] == k, tight_desc=f"z2 along the top eigenvector of {name}")
        final_ok = _ineq_result(lhs, rhs2, r, method=f"(s3_15) <= (s3_16) last line, M := {name}",
                                tight=s["kind"] == 1, tight_desc="z2 along the top eigenvector of M_x")
        same = _equal_result(rhs1, rhs2, r, method=f"(s3_16) '=' with V2 of (s3_12), M := {name}",
                             scale=np.abs(rhs1) + np.abs(rhs2))
        out[name] = _first_failure([lemma8, final_ok, same], method=lemma8.method)
    return _conditional(out["Mx"], out["joint"], condition=_COND_MX, note=_lmax_note())


@claim("s3_17.lambda3", section="III", summary="lambda3",
       printed=PRINTED_S3_17["lambda3"],
       latex=r"&\lambda _3=\frac{\lambda _{\min}\left( k_2 \right)}{\lambda _{\max}\left( M \right) ^{p_c}} n^{1-{p_c}}")
def check_s3_17_lambda3(printed, ctx: Context) -> Result:
    """Check (s3_17.lambda3): lambda3.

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
    return check_s3_17("lambda3")(printed, ctx)


@claim("s3_17.lambda4", section="III", summary="lambda4",
       printed=PRINTED_S3_17["lambda4"],
       latex=r"&\lambda _4=\frac{\lambda _{\min}\left( k_3 \right)}{\lambda _{\max}\left( M \right) ^{q_c}}")
def check_s3_17_lambda4(printed, ctx: Context) -> Result:
    """Check (s3_17.lambda4): lambda4.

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
    return check_s3_17("lambda4")(printed, ctx)


# ----------------------------------------------------------------------------- certificates
# As in :mod:`.backstepping_v1`: linear in the positive gains, so each gain's coefficient is certified on
# its own (homogeneous slices, the paper's p_c = 3, q_c = 99/101).

import sympy as sp  # noqa: E402

from fxtsym.certify import Domain, Problem  # noqa: E402
from fxtsym import certificate  # noqa: E402
from fxtsym_fxttviblf.claims._symbols import K, K1, K2, K3, XR, Z, Z2  # noqa: E402
from fxtsym_fxttviblf.claims.backstepping_v1 import PAPER_PQ, _linear_parts, _slice_problems  # noqa: E402

_U = sp.symbols("u1:4", nonnegative=True)  # |z2_i|
_T = sp.Symbol("t", positive=True)          # z2^T M z2 / (lambda_max(M) ||z2||^2), in (0, 1] (Lemma 8)


def _coefficient_problems(r, gains, xs, text, root_of):
    """Slice problems of each gain's coefficient of ``r`` (``r`` linear in ``gains``), deduplicated."""
    lp = _linear_parts(r, gains)
    if lp is None:
        raise ValueError("the residual is not linear in the gains")
    out, seen = [], []
    for c, a in [(None, lp[0]), *lp[1].items()]:
        if a == 0 or sp.simplify(a) == 0 or any(sp.simplify(a - b) == 0 for b in seen):
            continue
        seen.append(a)
        used = [x for x in xs if x in a.free_symbols]
        if not used:
            out.append(Problem(f"coefficient of {c or 1}", Domain(text + " (no free variable)",
                                                                   ((sp.Symbol("c0", real=True), 0.0, 0.0),)), a))
            continue
        if len(used) == 1:  # homogeneous in one variable: its sign at 1 (proven homogeneous when certifying)
            dom = Domain(f"{text}; {used[0]} = 1 (homogeneous)", ((sp.Symbol("c0", real=True), 0.0, 0.0),),
                         subs={used[0]: sp.Integer(1)})
            out.append(Problem(f"coefficient of {c or 1}", dom, a, cone=tuple(used)))
            continue
        out += _slice_problems(f"coefficient of {c or 1}", a, used, text, root_of(a))
    return out


def _q_root(a):
    """The reparametrisation exponent of a coefficient with a ``q_c`` power and no ``p_c`` power."""
    q, p = PAPER_PQ[Q], PAPER_PQ[P]
    return q if a.has(q) and not a.has(p) and not a.has(2 * p) else None


def s3_15_problems(printed, n: int):
    """(s3_15) over ``n`` axes: its first line summed (per-axis gains ``k1_i``, ``k2_i = lambda_min(k2) +
    d2_i``, ``k3_i = lambda_min(k3) + d3_i``, ``d_1 = 0``) minus the bound ``printed``; per-axis TVIBLF
    values fixed (their cross terms cancel exactly; ``cross`` is their sum).

    Parameters
    ----------
    printed : sympy.Expr
        The bound (lines 2-3 of (s3_15)), or a planted error in its place.
    n : int
        Axis count.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    line1 = printed_s3_15_line1()
    k1 = sp.symbols(f"k1_1:{n + 1}", positive=True)
    d2 = [sp.Integer(0), *sp.symbols(f"d2_2:{n + 1}", positive=True)]
    d3 = [sp.Integer(0), *sp.symbols(f"d3_2:{n + 1}", positive=True)]
    blf = {Z: sp.Rational(1, 4), XR: sp.Integer(0), K: sp.Integer(1)}
    lhs = sum(line1.xreplace({**blf, Z2: _U[i], K1: k1[i], K2: LK2 + d2[i], K3: LK3 + d3[i]}) for i in range(n))
    cross = sum(CROSS_I.xreplace({**blf, Z2: _U[i]}) for i in range(n))
    rhs = sp.sympify(printed).xreplace({CROSS: cross, NZ2: sum(u**2 for u in _U[:n]), N: n})
    # sign(u) |u|^r = |u|^r for u >= 0, r > 0 (both 0 at u = 0): no sign left to differentiate
    r = (lhs - rhs).xreplace(PAPER_PQ).replace(lambda e: isinstance(e, sp.sign) and e.args[0].is_nonnegative,
                                               lambda e: sp.Integer(1))
    gains = (*k1, LK2, LK3, *d2[1:], *d3[1:])
    return _coefficient_problems(r, gains, _U[:n], f"(s3_15), n = {n}, u_i = |z2_i| >= 0 (the residual is even in "
                                 "each z2_i), p_c = 3, q_c = 99/101; the k2, k3 coefficients are separate, so each "
                                 "minimum is axis 1's without loss of generality", _q_root)


@certificate("s3_15")
def certify_s3_15(printed):
    """(s3_15): first line <= bound, linear in the gains; each coefficient on slices of ``|z2|``, n = 2, 3.

    Parameters
    ----------
    printed : object
        The printed bound, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return [p for n in (2, 3) for p in s3_15_problems(printed, n)]


def _lemma8_problems(bound, what, n=2):
    """(s3_15)'s bound <= ``bound`` with ``z2^T M z2 = t lambda_max(M) ||z2||^2``, ``t in (0, 1]`` (Lemma 8),
    linear in ``lambda_min(k2), lambda_min(k3)``; ``||z2||^2`` scaled to 1 (homogeneous)."""
    r = (printed_s3_15() - sp.sympify(bound).xreplace({QM: _T * LMAX * NZ2})).xreplace({N: n, **PAPER_PQ})
    text = (f"{what}: z2^T M z2 = t lambda_max(M) ||z2||^2, t in (0, 1] (Lemma 8, M := M_x: the condition), "
            f"n = {n}, p_c = 3, q_c = 99/101")
    out = []
    lp = _linear_parts(r, (LK2, LK3))
    if lp is None:
        raise ValueError("the residual is not linear in lambda_min(k2), lambda_min(k3)")
    tc = sp.Symbol("t_c", nonnegative=True)
    for c, a in [(None, lp[0]), *lp[1].items()]:
        a = sp.powsimp(sp.expand_power_base(a))
        if a == 0 or sp.simplify(a) == 0:
            continue
        extra = sorted(a.free_symbols - {_T, NZ2, LMAX}, key=str)
        coords = [(tc, 0.0, 1.0)] + ([(sp.Symbol("lm", positive=True), 0.01, 100.0)] if LMAX in a.free_symbols else [])
        subs = {_T: tc, NZ2: sp.Integer(1)}
        if LMAX in a.free_symbols:
            subs[LMAX] = coords[1][0]
        if extra:
            raise ValueError(f"unexpected symbols {extra}")
        # equality at t = 1 (z2 along the top eigenvector of M): a touch point where the residual is 0 there
        at1 = a.xreplace({_T: 1, NZ2: 1}).xreplace({LMAX: 1})
        touch = ({tc: 1, **({coords[1][0]: 1} if len(coords) > 1 else {})},) if sp.simplify(at1) == 0 else ()
        out.append(Problem(f"coefficient of {c or 1}", Domain(text + "; ||z2||^2 = 1 (homogeneous)", tuple(coords),
                                                              subs=subs), a, cone=(NZ2,), touch=touch))
    return out


def _final_with(l3, l4):
    """(s3_16)'s last line with these lambdas and ``V2 = 1/2 z2^T M z2`` (M := M_x, (s3_12))."""
    return printed_s3_16_final().xreplace({L3: l3, L4: l4, V2: QM / 2})


@certificate("s3_16")
def certify_s3_16(printed):
    """(s3_16) under its condition ``M := M_x``: (s3_15) <= lines 1-2 (Lemma 8) and the '=' with ``V2`` of
    (s3_12) and (s3_17)'s lambdas (symbolic).

    Parameters
    ----------
    printed : object
        The printed lines 1-2 of (s3_16), or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    eq = sp.simplify(sp.sympify(printed) - _final_with(PRINTED_S3_17["lambda3"], PRINTED_S3_17["lambda4"]))
    ident = Problem("'=' with V2 = 1/2 z2^T M_x z2 and (s3_17)", Domain(
        "every value (symbolic; lambda_max(M) > 0, z2^T M z2 >= 0)", ((sp.Symbol("c0", real=True), 0.0, 0.0),)),
        eq, "eq", 1e-12)
    return _lemma8_problems(printed, "(s3_15) <= (s3_16) lines 1-2") + [ident]


@certificate("s3_17.lambda3")
def certify_s3_17_lambda3(printed):
    """(s3_15) <= (s3_16)'s last line with this ``lambda3`` (M := M_x, Lemma 8).

    Parameters
    ----------
    printed : object
        The printed ``lambda3``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _lemma8_problems(_final_with(printed, PRINTED_S3_17["lambda4"]), "(s3_15) <= (s3_16) last line")


@certificate("s3_17.lambda4")
def certify_s3_17_lambda4(printed):
    """(s3_15) <= (s3_16)'s last line with this ``lambda4`` (M := M_x, Lemma 8).

    Parameters
    ----------
    printed : object
        The printed ``lambda4``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _lemma8_problems(_final_with(PRINTED_S3_17["lambda3"], printed), "(s3_15) <= (s3_16) last line")
