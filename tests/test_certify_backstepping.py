"""Certificates of the backstepping claims (s3_9)-(s3_19): the printed errors refuted with a point confirmed
in arb, the correct claims certified, planted errors refuted (each claim family)."""
from __future__ import annotations

import pytest
import sympy as sp
from flint import arb

from fxtsym.certify import certify_claim, compile_arb, prove
from fxtsym.claims import all_claims, certificate_specs
from fxtsym_fxttviblf.claims._symbols import DEN, ETA, K, L2, LK2, LMAX, N, NZ2, P, Q, TH1, TH2, V1I, Z
from fxtsym_fxttviblf.claims.backstepping_v1 import corrected_s3_9, printed_s3_112, s3_10_condition
from fxtsym_fxttviblf.claims.backstepping_v2_bound import printed_s3_15


def _claims() -> dict:
    """The live catalogue by id (read afresh on each call: no import-time copy of the registry)."""
    return {c.id: c for c in all_claims()}


def cert(cid, printed=None, seconds=4.0):
    return certify_claim(_claims()[cid], None, certificate_specs()[cid], seconds=seconds, printed=printed)


def _violated_at(problem, cx):
    """Independent re-evaluation of a counterexample: the residual in arb at the reported coordinates."""
    d = problem.domain
    f = compile_arb(d.substitute(problem.residual), d.symbols)
    v = f([arb(cx[str(s)]) for s in d.symbols])
    return bool(v > 0) if problem.kind == "le" else bool(abs(v) > arb(problem.tol) * 2)


def test_printed_s3_9_is_refuted_and_its_correction_certified_symbolically():
    r = cert("s3_9")
    assert r["status"] == "refuted"
    cx = r["counterexample"]
    # independent: the theta1 terms of (s3_8) with the printed alpha vs (s3_10) at the reported point
    z, k, eta = cx["z1"], cx["k_c"], cx["z1"] + cx["x_r"]
    den = k**2 - eta**2
    X = z**2 * k**2 / den
    assert abs(X**3 / den**2 - X**3) > 1e-6
    ok = cert("s3_9", printed=corrected_s3_9())
    assert ok["status"] == "certified" and ok["method"] == "symbolic"


def test_s3_10_holds_iff_k2_minus_eta2_at_most_1():
    inside, outside = s3_10_condition()
    for p in inside:
        assert prove(p, seconds=3).status == "certified", p.name
    for p in outside:
        o = prove(p, seconds=3)
        assert o.status == "refuted" and _violated_at(p, o.counterexample)
        c = o.counterexample
        assert c["k_c"] ** 2 - (c["z1"] + c["x_r"]) ** 2 > 1
    assert cert("s3_10")["status"] == "refuted"
    # the sign factor is the condition itself: a planted condition k^2 - eta^2 >= 1/sqrt(2) is refuted inside
    planted = [p for p in inside if p.residual == 1 - (K**2 * (1 - (ETA / K) ** 2)) ** -2]
    assert planted
    bad = type(planted[0])(planted[0].name, planted[0].domain, 1 - (K**2 * (1 - (ETA / K) ** 2)) ** -2 / 2)
    assert prove(bad, seconds=2).status == "refuted"


def test_s3_112_coefficients_and_a_planted_error():
    probs = certificate_specs()["s3_112"](printed_s3_112())
    names = [p.name for p in probs]
    assert any(n.startswith("Lemma 2") for n in names) and any("kappa1" in n for n in names)
    kap = next(p for p in probs if "kappa1" in p.name)
    assert prove(kap, seconds=2).status == "certified"
    assert cert("s3_112", seconds=1)["status"] in ("certified", "partial")
    # V1_i doubled: (2 V1_i)^p > X^p wherever V1_i > X/2 (all of the slice but z1 = 0)
    bad = printed_s3_112().xreplace({V1I: 2 * V1I})
    assert cert("s3_112", printed=bad)["status"] == "refuted"


@pytest.mark.parametrize("cid", ["s3_11", "s3_1111.lambda1", "s3_1111.lambda2", "s3_15", "s3_16",
                                 "s3_17.lambda3", "s3_17.lambda4", "s3_18.line2", "s3_19.v1", "s3_19.v2"])
def test_correct_claims_are_certified(cid):
    r = cert(cid)
    assert r["status"] == "certified", r["note"]
    assert r["proven_fraction"] == 1.0


@pytest.mark.parametrize("cid, planted", [
    ("s3_1111.lambda1", 2 * TH1 * N ** (1 - P)),        # too large: Lemma 4's equal-V1_i case breaks
    ("s3_1111.lambda2", 2 * TH2),                       # too large: the single-V1_i case breaks
    ("s3_15", printed_s3_15().xreplace({N ** (1 - P): N ** (2 - P)})),
    ("s3_17.lambda3", LK2 / LMAX ** (P - 1) * N ** (1 - P)),
    ("s3_19.v2", sp.Max(L2, sp.Symbol("lambda4", positive=True))),
])
def test_planted_errors_are_refuted(cid, planted):
    r = cert(cid, printed=planted)
    assert r["status"] == "refuted", r
    assert r["counterexample"] is not None


def test_s3_15_planted_error_is_in_the_expression():
    # the planted substitution must change the bound (else the test above proves nothing)
    assert sp.simplify(printed_s3_15().xreplace({N ** (1 - P): N ** (2 - P)}) - printed_s3_15()) != 0
    assert printed_s3_15().has(NZ2) and DEN.has(Z) and Q.is_positive


@pytest.mark.slow
def test_property_2_identity_symbolic_and_a_planted_error_refuted():
    from fxtsym_fxttviblf.claims._symbols import CZ, MZD, Z2

    ok = cert("s3_13.skew")
    assert ok["status"] == "certified" and ok["method"] == "symbolic"
    bad = cert("s3_13.skew", printed=Z2 * (MZD + 2 * CZ), seconds=3)   # 2 C_x: Property 2 broken
    assert bad["status"] == "refuted" and bad["counterexample"] is not None
