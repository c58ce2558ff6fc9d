"""Claims of Theorem 1 (model-based controller): V = V1 + V2 (s3_18) and its rates v1, v2 (s3_19)."""
from __future__ import annotations

import sympy as sp

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _PARTS2, _combo_check, _identity
from fxtsym_fxttviblf.claims._symbols import L1, L2, L3, L4, NU1, NU2, P, Q, V, V1, V2
from fxtsym_fxttviblf.claims.backstepping_v1 import printed_s3_11
from fxtsym_fxttviblf.claims.backstepping_v2_bound import printed_s3_16_final


PRINTED_S3_19 = {"v1": 2 ** (1 - P) * sp.Min(L1, L3), "v2": sp.Min(L2, L4)}


def check_s3_19(which: str):
    """(s3_19): (s3_18)'s second bound with this constant holds and is sharp.

    Parameters
    ----------
    which : str
        ``'v1'`` or ``'v2'``.

    Returns
    -------
    callable
        The check ``(printed, ctx) -> Result`` of that constant.
    """
    def check(printed, ctx: Context) -> Result:
        v = dict(PRINTED_S3_19, **{which: printed})
        rhs = printed_s3_18_line2().subs({NU1: v["v1"], NU2: v["v2"]})
        return _combo_check(printed_s3_18_line1(), rhs, ctx, _PARTS2,
                            method=f"(s3_18) second inequality with {which} as printed")
    return check


def printed_s3_18_line1():
    """(s3_18) first bound.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -L1 * V1**P - L2 * V1**Q - L3 * V2**P - L4 * V2**Q


@claim("s3_18.line1", section="III", summary="V1dot + V2dot from (s3_11) and (s3_16)",
       printed=printed_s3_18_line1,
       latex=r"\dot{V}=\dot{V}_1+\dot{V}_2&\le-\lambda _1V_{1}^{p_c}-\lambda _2V_{1}^{{q_c}}-\lambda _3V_{2}^{p_c}-\lambda _4V_{2}^{{q_c}}")
def check_s3_18_line1(printed, ctx: Context) -> Result:
    """(s3_18) first line = (s3_11) + (s3_16) (the cross terms cancel).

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
    return _identity(printed_s3_11() + printed_s3_16_final(), printed, ctx,
                     method="(s3_11) + (s3_16): the cross terms cancel")


def printed_s3_18_line2():
    """(s3_18) second bound, ``V = V1 + V2``.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -NU1 * V**P - NU2 * V**Q


@claim("s3_18.line2", section="III", summary="Lemma 4 with n = 2",
       printed=printed_s3_18_line2,
       latex=r"&\le -v_1V^{p_c}-v_2V^{q_c}")
def check_s3_18_line2(printed, ctx: Context) -> Result:
    """(s3_18) second line from the first by Lemma 4 (n = 2) with (s3_19)'s v1, v2.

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
    rhs = printed.subs({NU1: PRINTED_S3_19["v1"], NU2: PRINTED_S3_19["v2"]})
    return _combo_check(printed_s3_18_line1(), rhs, ctx, _PARTS2,
                        method="first line of (s3_18) <= second, V = V1 + V2, v1, v2 of (s3_19)")


@claim("s3_19.v1", section="III", summary="v1",
       printed=PRINTED_S3_19["v1"],
       latex=r"&v_1=2^{1-{p_c}}\min \left( \lambda _1,\lambda _3 \right)")
def check_s3_19_v1(printed, ctx: Context) -> Result:
    """Check (s3_19.v1): v1.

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
    return check_s3_19("v1")(printed, ctx)


@claim("s3_19.v2", section="III", summary="v2",
       printed=PRINTED_S3_19["v2"],
       latex=r"&v_2=\min \left( \lambda _2,\lambda _4 \right)")
def check_s3_19_v2(printed, ctx: Context) -> Result:
    """Check (s3_19.v2): v2.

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
    return check_s3_19("v2")(printed, ctx)


# ----------------------------------------------------------------------------- certificates
from fxtsym import certificate  # noqa: E402
from fxtsym_fxttviblf.claims.backstepping_v1 import PAPER_PQ  # noqa: E402
from fxtsym_fxttviblf.claims.backstepping_v2_bound import _coefficient_problems  # noqa: E402

_VS = sp.symbols("V1c V2c", nonnegative=True)  # V1, V2 >= 0
_D1, _D2 = sp.Symbol("delta1", positive=True), sp.Symbol("delta2", positive=True)


def _s3_18_problems(line2, v1, v2):
    """(s3_18) first line <= ``line2`` with these ``v1, v2``, ``V = V1 + V2``: the ``min`` by cases (the larger
    lambda of each pair = the smaller + delta, delta > 0), then linear in the lambdas and deltas."""
    out = []
    cases = [({L3: L1 + _D1}, "lambda1 <= lambda3"), ({L1: L3 + _D1}, "lambda3 < lambda1")]
    cases2 = [({L4: L2 + _D2}, "lambda2 <= lambda4"), ({L2: L4 + _D2}, "lambda4 < lambda2")]
    for s1, t1 in cases:
        for s2, t2 in cases2:
            sub = {**s1, **s2}
            rhs = sp.sympify(line2).xreplace({NU1: sp.sympify(v1).xreplace(sub), NU2: sp.sympify(v2).xreplace(sub)})
            r = (printed_s3_18_line1().xreplace(sub) - rhs).xreplace({V: V1 + V2}).xreplace(
                {V1: _VS[0], V2: _VS[1], **PAPER_PQ})
            gains = tuple(sorted(r.free_symbols & {L1, L2, L3, L4, _D1, _D2}, key=str))
            if r.has(sp.Min):
                raise ValueError(f"min(...) not resolved in case {t1}, {t2}")
            for p in _coefficient_problems(r, gains, _VS, f"(s3_18), V1, V2 >= 0, {t1}, {t2}, p_c = 3, q_c = 99/101",
                                           _pq_root):
                if not any(p.residual == o.residual for o in out):
                    out.append(p)
    return out


def _pq_root(a):
    """Reparametrise a coefficient with only ``q_c`` powers (infinite slope at 0)."""
    q, p = PAPER_PQ[Q], PAPER_PQ[P]
    return q if a.has(q) and not a.has(p) else None


@certificate("s3_18.line2")
def certify_s3_18_line2(printed):
    """(s3_18) second line from the first with (s3_19)'s ``v1, v2`` (Lemma 4, n = 2), every ordering of the
    lambdas, on the slice ``max(V1, V2) = 1``.

    Parameters
    ----------
    printed : object
        The printed second line, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_18_problems(printed, PRINTED_S3_19["v1"], PRINTED_S3_19["v2"])


@certificate("s3_19.v1")
def certify_s3_19_v1(printed):
    """(s3_18) second line with this ``v1`` (as :func:`certify_s3_18_line2`).

    Parameters
    ----------
    printed : object
        The printed ``v1``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_18_problems(printed_s3_18_line2(), printed, PRINTED_S3_19["v2"])


@certificate("s3_19.v2")
def certify_s3_19_v2(printed):
    """(s3_18) second line with this ``v2`` (as :func:`certify_s3_18_line2`).

    Parameters
    ----------
    printed : object
        The printed ``v2``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    return _s3_18_problems(printed_s3_18_line2(), PRINTED_S3_19["v1"], printed)
