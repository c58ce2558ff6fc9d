"""Section IV / Tables I-II claims: statuses against independent facts, planted errors, seeds, verbatim LaTeX."""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from fxtsym.models import plant
from fxtsym.claims import SEP
from fxtsym_fxttviblf.claims import _symbols, admittance, constraints, human_force, table1, two_link_arm
from fxtsym.verify import Context, mutations
from conftest import PAPER, section_claims, entry_mutations, norm

SMALL = 2000


@pytest.fixture(scope="module")
def claims():
    return {c.id: c for c in section_claims("IV").values()}


def run(claims, cid, printed=None, *, samples=SMALL, seed=0):
    return claims[cid].run(Context(samples, seed), printed)






@pytest.mark.skipif(not PAPER.is_file(), reason="paper source not available")
def test_sec4_latex_is_verbatim_from_the_tex(claims):
    tex = norm(PAPER.read_text())
    missing = [(c.id, frag[:60]) for c in claims.values() for frag in c.latex.split(SEP)
               if norm(frag) not in tex]
    assert not missing


def test_printed_model_matches_the_tex_source():
    # the printed C12 has no qdot factor, the printed tau_1 has -m2 l1 l2 s2 qdot2^2: both as in the .tex
    P = plant.paper_two_link_printed()
    q2, dq2 = two_link_arm.Q[1], two_link_arm.DQ[1]
    m2, l1, l2 = two_link_arm.MS[1], two_link_arm.LS[0], two_link_arm.LS[1]
    assert sp.simplify(P["C"][0, 1] + m2 * l1 * l2 * sp.sin(q2)) == 0
    assert sp.expand(P["tau"][0]).coeff(dq2**2) == -m2 * l1 * l2 * sp.sin(q2)


EXPECTED = {
    "sec4.tau": "pass", "sec4.M": "pass", "sec4.C": "fail", "sec4.G": "pass", "sec4.F": "unchecked",
    "sec4.J": "pass", "sec4.prop1": "pass", "sec4.prop2": "fail", "sec4.singular": "conditional",
    "table1.q0": "pass", "table1.x0": "fail", "table1.theta": "unchecked", "table1.conditions": "pass",
    "table1.nn": "pass", "kc.feasible": "fail", "xd.inside": "conditional", "kc.even": "conditional",
    "fe.continuity": "pass", "eq10.coincide": "conditional", "table2.typo": "unchecked", "table2.text": "pass",
}


def test_sec4_every_claim_has_an_expected_status(claims):
    assert set(claims) == set(EXPECTED)


@pytest.mark.parametrize("cid", sorted(EXPECTED))
def test_sec4_claim_status(claims, cid):
    r = run(claims, cid)
    assert r.status == EXPECTED[cid], (cid, r)
    if r.status == "conditional":
        assert r.condition
    if r.status == "fail":
        assert r.corrected


PASS_SAMPLED = ["sec4.prop1", "fe.continuity", "table1.q0"]


@pytest.mark.parametrize("seed", range(1, 5))
def test_sec4_correct_claims_keep_their_status_over_seeds(claims, seed):
    got = {cid: run(claims, cid, seed=seed, samples=500).status for cid in
           PASS_SAMPLED + ["kc.even", "xd.inside", "sec4.singular"]}
    assert got == {cid: EXPECTED[cid] for cid in got}


# ------------------------------------------------------------------------------------------ independent facts

def test_sec4_C_mismatch_is_the_missing_qdot2_factor(claims):
    # C qdot - tau_vel = (m2 l1 l2 s2 qdot2 (qdot2 - 1), 0): evaluate at the reported counterexample
    r = run(claims, "sec4.C")
    cx = r.counterexample
    expected = 1.0 * 0.3 * 0.3 * abs(math.sin(cx["q2"]) * cx["dq2"] * (cx["dq2"] - 1))
    assert cx["residual"] == pytest.approx(expected, rel=1e-9)


def test_sec4_C_corrected_forms_reproduce_tau(claims):
    assert run(claims, "sec4.C", two_link_arm.christoffel_C()).status == "pass"
    alt = sp.Matrix(claims["sec4.C"].printed).copy()
    alt[0, 1] *= two_link_arm.DQ[1]
    assert run(claims, "sec4.C", alt).status == "pass"


def test_sec4_prop2_holds_for_christoffel_only(claims):
    assert run(claims, "sec4.prop2", two_link_arm.christoffel_C(), samples=500).status == "pass"
    alt = sp.Matrix(claims["sec4.C"].printed).copy()
    alt[0, 1] *= two_link_arm.DQ[1]
    assert run(claims, "sec4.prop2", alt, samples=500).status == "fail"


def test_christoffel_C_matches_the_plant_model():
    s = plant.planar_arm_sympy(2)
    assert sp.simplify(two_link_arm.christoffel_C() - s["C"]) == sp.zeros(2, 2)


def test_table1_x0_is_the_forward_kinematics(claims):
    r = run(claims, "table1.x0")
    q1, q2 = table1.Q0_PRINTED
    fk = [0.3 * math.cos(q1) + 0.3 * math.cos(q1 + q2), 0.3 * math.sin(q1) + 0.3 * math.sin(q1 + q2)]
    assert r.counterexample["FK_q0"] == pytest.approx(fk, abs=1e-12)
    assert fk == pytest.approx([0.0, 0.3], abs=1e-5)
    assert run(claims, "table1.x0", tuple(fk)).status == "pass"


def test_table1_q0_catches_a_wrong_rounding(claims):
    assert run(claims, "table1.q0", (0.5237, 2.0944)).status == "fail"


def test_kc_feasible_passes_with_the_absolute_value(claims):
    k1, k2 = claims["kc.feasible"].printed
    assert run(claims, "kc.feasible", (k1, sp.Abs(k2))).status == "pass"
    r = run(claims, "kc.feasible")
    assert r.counterexample["k_c2"] == pytest.approx(-0.38, abs=1e-6)  # -0.48 + 0.1 at sin = 1


def test_xd_inside_fails_with_tight_bounds(claims):
    t = _symbols.T
    assert run(claims, "xd.inside", (0.15 + 0 * t, 0.48 + 0 * t)).status == "fail"  # |x_d1| reaches 0.18


def test_kc_even_catches_an_odd_power_of_k(claims):
    p = claims["kc.even"].printed
    bad = p.xreplace({constraints.KR**2: constraints.KR**3}) if p.has(constraints.KR**2) else None
    assert bad is not None and bad != p
    assert run(claims, "kc.even", bad, samples=500).status == "fail"
    # verify.mutations' factor-2 error (2 * expr) keeps the parity: still the |k| law
    assert run(claims, "kc.even", 2 * p, samples=500).status == "conditional"


def test_literal_law_omega_is_odd_in_k():
    rng = np.random.default_rng(3)
    k = rng.uniform(0.3, 1, 50)
    xr = rng.uniform(-0.5, 0.5, 50) * k
    z = rng.uniform(-0.3, 0.3, 50) * k
    V1, r1, o1 = constraints.blf_by_definition(z, xr, k)
    V2, r2, o2 = constraints.blf_by_definition(z, xr, -k)
    assert np.allclose(V1, V2, rtol=1e-12) and np.allclose(r1, r2, rtol=1e-12) and np.allclose(o1, -o2, rtol=1e-10)


def test_fe_continuity_catches_a_flipped_piece(claims):
    p = claims["fe.continuity"].printed
    args = list(p.args)
    args[1] = (human_force.A_FE * (1 + sp.cos(sp.pi * _symbols.T)), args[1][1])
    assert run(claims, "fe.continuity", sp.Piecewise(*args)).status == "fail"
    assert run(claims, "fe.continuity", mutations(p)["factor2"]).status == "pass"  # scaling keeps continuity


def test_eq10_coincide_values_match_an_independent_integration():
    from scipy.integrate import solve_ivp

    # e = x_r - x_d: 20 e'' + 20 e' + 100 e = f_e, e(0) = e'(0) = 0 (axis 2, a = 2), LSODA
    def rhs(t, y):
        return [y[1], (admittance.fe_value(t, 2.0) - 20 * y[1] - 100 * y[0]) / 20]

    r = solve_ivp(rhs, (0, 40), [0, 0], method="LSODA", rtol=1e-10, atol=1e-13, t_eval=[35, 40],
                  max_step=0.01)
    e, _ = admittance.admittance_error(np.array([35.0, 40.0]), 2.0)
    assert np.allclose(r.y[0], e, atol=1e-9)
    assert abs(e[0]) > 1e-3  # not coincident 4 s after the force is removed


def test_table2_text_catches_a_contradicting_entry(claims):
    t = dict(claims["table2.text"].printed)
    t["FxTTVIBLF+NN"] = (5e-2, 7.71e-4)
    assert run(claims, "table2.text", t).status == "fail"


def test_table1_conditions_catch_violations(claims):
    g = dict(claims["table1.conditions"].printed)
    assert run(claims, "table1.conditions", {**g, "q_c": 0.98}).status == "fail"
    assert run(claims, "table1.conditions", {**g, "k1": (0.4, 22)}).status == "fail"
    assert run(claims, "table1.conditions", {**g, "p_c": 2.5}).status == "fail"  # 2 p_c - 1 = 4 not odd


def test_table1_nn_catches_a_wrong_dimension(claims):
    g = dict(claims["table1.nn"].printed)
    assert run(claims, "table1.nn", {**g, "Z": g["Z"][:7]}).status == "fail"


def test_singular_reports_the_origin(claims):
    r = run(claims, "sec4.singular")
    assert "printed x(0) = 0: 0" in r.note


# ------------------------------------------------------------------------------------------ planted errors

MATRIX_MUTATED = {"sec4.tau": [(1, 0)], "sec4.M": [(0, 1)], "sec4.G": [(0, 0)], "sec4.J": [(1, 0)],
                  "sec4.prop1": [(0, 1)]}


@pytest.mark.parametrize("cid", sorted(MATRIX_MUTATED))
def test_sec4_matrix_claims_catch_planted_errors(claims, cid):
    muts = entry_mutations(claims[cid].printed, MATRIX_MUTATED[cid])
    assert muts
    status = {k: run(claims, cid, m, samples=500).status for k, m in muts.items()}
    assert all(v == "fail" for v in status.values()), status
