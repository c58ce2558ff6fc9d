"""Certificates of the arm model (eq4), Properties 1-2, (eq5), (RBFNN1) and the printed two-link model:
correct forms certified, planted errors and the paper's errors (sec4.C, sec4.prop2) refuted with a
counterexample that an independent float evaluation confirms."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from fxtsym.models import plant
from fxtsym.certify import certify_claim
from fxtsym.claims import all_claims, certificate_specs
from fxtsym.verify import mutations
from fxtsym_fxttviblf.claims.arm_model import GG, JG, cartesian_printed
from fxtsym_fxttviblf.claims.two_link_arm import christoffel_C


def _claims() -> dict:
    """The live catalogue by id (read afresh on each call: no import-time copy of the registry)."""
    return {c.id: c for c in all_claims()}


ARM = plant.planar_arm_sympy(2)
TABLE1 = {"m1": 1.5, "m2": 1.0, "l1": 0.3, "l2": 0.3}


def cert(cid, printed=None, seconds=5.0):
    return certify_claim(_claims()[cid], None, certificate_specs()[cid], seconds=seconds, printed=printed)


def _num(point, key):
    v = point.get(key, TABLE1.get(key))
    return float(sp.Rational(v)) if isinstance(v, str) else float(v)


def test_sec4_C_is_refuted_and_the_counterexample_violates_C_qdot_eq_tau_vel():
    r = cert("sec4.C")
    assert r["status"] == "refuted"
    cx = r["counterexample"]
    # independent: the printed entries by hand at the point, vs tau(qdd = 0, g = 0) of the printed tau
    q2, dq1, dq2 = (_num(cx, k) if k in cx else 0.0 for k in ("q2", "dq1", "dq2"))
    h = TABLE1["m2"] * TABLE1["l1"] * TABLE1["l2"]
    c_qdot = -2 * h * np.sin(q2) * dq2 * dq1 - h * np.sin(q2) * dq2
    tau_vel = -2 * h * np.sin(q2) * dq1 * dq2 - h * np.sin(q2) * dq2**2
    assert abs(c_qdot - tau_vel) > 1e-3
    assert abs((c_qdot - tau_vel) - cx["residual"]) < 1e-9 * (1 + abs(cx["residual"]))


def test_sec4_C_christoffel_form_is_certified():
    assert cert("sec4.C", printed=christoffel_C())["status"] == "certified"


def test_sec4_prop2_is_refuted_and_the_joint_counterexample_is_not_skew():
    r = cert("sec4.prop2")
    assert r["status"] == "refuted"
    cx = r["counterexample"]
    q2, dq1, dq2 = (_num(cx, k) if k in cx else 0.0 for k in ("q2", "dq1", "dq2"))
    h = TABLE1["m2"] * TABLE1["l1"] * TABLE1["l2"]
    Md = np.array([[-2 * h * np.sin(q2) * dq2, -h * np.sin(q2) * dq2], [-h * np.sin(q2) * dq2, 0.0]])
    C = np.array([[-2 * h * np.sin(q2) * dq2, -h * np.sin(q2)], [h * np.sin(q2) * dq1, 0.0]])
    N = Md - 2 * C
    assert np.abs(N + N.T).max() > 1e-3
    assert np.isclose(cx["residual"], (N + N.T)[0, 0], rtol=1e-9, atol=1e-12)


def test_sec4_prop1_is_certified_over_both_sides_of_the_singular_arm():
    r = cert("sec4.prop1")
    assert r["status"] == "certified" and r["proven_fraction"] == 1.0
    assert "q2 < 0" in r["domain"] and "q2 > 0" in r["domain"]


def test_prop1_certified_and_negated_Mx_refuted():
    r = cert("prop1")
    assert r["status"] == "certified" and r["proven_fraction"] == 1.0
    assert cert("prop1", printed=-cartesian_printed()["Mx"])["status"] == "refuted"


@pytest.mark.parametrize("cid", ["eq4.Mx", "eq4.Gx", "eq4.Fx"])
def test_cartesian_transforms_certified_symbolically(cid):
    r = cert(cid)
    assert r["status"] == "certified" and r["method"] == "symbolic"


def test_planted_transpose_in_eq4_is_refuted():
    Ji = JG.inv()
    assert cert("eq4.Gx", printed=Ji * GG)["status"] == "refuted"  # J^-1 G in place of J^-T G


def test_prop2_certified_symbolically():
    # its planted error is the paper's own: sec4.prop2 (printed C) is refuted above
    r = cert("prop2", seconds=20)
    assert r["status"] == "certified" and r["method"] == "symbolic"


def test_eq5_certified_and_mutations_refuted():
    c = _claims()["eq5"]
    assert cert("eq5")["status"] == "certified"
    bad = sp.Matrix(c.printed).copy()
    bad[0] = -bad[0]
    assert cert("eq5", printed=bad)["status"] == "refuted"
    assert cert("eq5", printed=2 * sp.Matrix(c.printed))["status"] == "refuted"


def test_rbf_certified_and_its_mutations_refuted():
    r = cert("RBFNN1")
    assert r["status"] == "certified"
    muts = mutations(_claims()["RBFNN1"].printed)
    assert muts
    for name, m in muts.items():
        assert cert("RBFNN1", printed=m)["status"] == "refuted", name
