"""Certificates of the NN-controller claims (s3_25-s3_38), Lemma 1's set and Lemma 8: the printed forms that
hold come out certified (or partial with >= 99 % proven), the paper's errors and planted ones refuted."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from fxtsym.certify import certify_claim
from fxtsym.claims import all_claims, certificate_specs
from fxtsym_fxttviblf.claims._helpers import lemma3_n1, lemma3_n2
from fxtsym_fxttviblf.claims._symbols import EBAR2, L1, L3, L5, N1, P, W, WH, WT
from fxtsym_fxttviblf.claims.fixed_time_lemma import SG
from fxtsym_fxttviblf.claims.nn_adaptation import lemma3_threshold, lemma3_threshold_bracket
from fxtsym_fxttviblf.claims.positivity_young_rayleigh import LMAX, LMIN


def _claims() -> dict:
    """The live catalogue by id (read afresh on each call: no import-time copy of the registry)."""
    return {c.id: c for c in all_claims()}


def cert(cid, printed=None, seconds=8.0):
    return certify_claim(_claims()[cid], None, certificate_specs()[cid], seconds=seconds, printed=printed)


@pytest.mark.parametrize("cid", ["s3_25", "s3_26", "s3_27", "s3_36", "Lemma8"])
def test_true_claims_certified(cid):
    c = cert(cid)
    assert c["status"] == "certified", c["note"]
    assert c["proven_fraction"] == 1.0


def test_lemma4_step_partial_not_refuted():
    c = cert("s3_38.beta")
    assert c["status"] in ("certified", "partial")
    assert c["proven_fraction"] >= 0.99


@pytest.mark.parametrize("cid", ["s3_32", "s3_33", "s3_37.line1"])
def test_paper_errors_refuted(cid):
    c = cert(cid)
    assert c["status"] == "refuted"
    assert c["counterexample"]["residual"] != 0


def test_s3_21_not_applicable():
    assert cert("s3_21")["status"] == "not-applicable"


def _planted():
    p25 = _claims()["s3_25"].printed
    m = _claims()["Lemma8"].printed
    return [("s3_25", p25.xreplace({N1: N1 / 2})),                        # factor 2 in n1
            ("s3_26", sp.Abs(W) ** (2 * P) - 2 * sp.Abs(WT) ** (2 * P)),    # factor 2
            ("s3_36", _claims()["s3_36"].printed.xreplace({EBAR2: EBAR2 / 4})),  # factor 2 in Young's
            ("s3_38.alpha", _claims()["s3_38.alpha"].printed.xreplace({P: P - 1})),  # exponent
            ("Lemma8", (m[0].xreplace({LMIN: LMAX}), m[1], m[2])),          # swapped eigenvalue
            ("Lemma1.set", sp.Min(*[a * 2 for a in _claims()["Lemma1.set"].printed.args]).xreplace({SG: SG / 4}))]


@pytest.mark.parametrize("cid,bad", _planted(), ids=[c for c, _ in _planted()])
def test_planted_errors_refuted(cid, bad):
    c = cert(cid, printed=bad)
    assert c["status"] == "refuted", c["note"]


def test_s3_25_threshold_bracket_independent():
    """The bracket encloses the threshold, checked by an independent dense scan in float64 (both sides)."""
    q_lo, q_hi, t0 = lemma3_threshold_bracket()
    assert float(q_lo) < lemma3_threshold() < float(q_hi)
    assert float(q_hi - q_lo) <= 3e-4
    t = np.concatenate([np.linspace(-3, 0, 3001), np.logspace(-6, 1, 20001)])

    def worst(q):
        lhs = (1 - t) * np.sign(t) * np.abs(t) ** (2 * q - 1)
        return float(np.max(lhs - lemma3_n1(q) + lemma3_n2(q) * np.abs(1 - t) ** (2 * q)))
    assert worst(float(q_lo)) > 0 > worst(float(q_hi))


def test_s3_38_alpha_min_unused_gain_planted():
    """alpha with the min over lambda1, lambda3 only (lambda5 dropped) is refuted: V3 carries lambda5 alone."""
    bad = _claims()["s3_38.alpha"].printed.xreplace({sp.Min(L1, L3, L5): sp.Min(L1, L3)})
    assert cert("s3_38.alpha", printed=bad)["status"] == "refuted"


def test_homogeneity_of_s3_25_residual():
    from fxtsym_fxttviblf.claims.nn_adaptation import _homogeneous, _s3_25_residual
    q = sp.Symbol("q", positive=True)
    assert _homogeneous(_s3_25_residual(_claims()["s3_25"].printed, q), (W, WH), 2 * q)
    assert not _homogeneous(_s3_25_residual(_claims()["s3_25"].printed + W, q), (W, WH), 2 * q)
