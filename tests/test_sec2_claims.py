"""Section II claims: statuses against independent facts, planted errors, seed stability, verbatim LaTeX."""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from fxtsym.models import plant
from fxtsym.claims import SEP
from fxtsym_fxttviblf.claims import (_helpers, admittance, arm_model, fixed_time_lemma, inequality_lemmas,
                                     positivity_young_rayleigh)
from fxtsym.verify import Context, mutations
from conftest import PAPER, section_claims, entry_mutations, norm

SMALL = 2000


@pytest.fixture(scope="module")
def claims():
    return {c.id: c for c in section_claims("II").values()}


def run(claims, cid, printed=None, *, samples=SMALL, seed=0):
    return claims[cid].run(Context(samples, seed), printed)






# ------------------------------------------------------------------------------------------ LaTeX

@pytest.mark.skipif(not PAPER.is_file(), reason="paper source not available")
def test_sec2_latex_is_verbatim_from_the_tex(claims):
    tex = norm(PAPER.read_text())
    missing = [(c.id, frag[:60]) for c in claims.values() for frag in c.latex.split(SEP)
               if norm(frag) not in tex]
    assert not missing


@pytest.mark.skipif(not PAPER.is_file(), reason="paper source not available")
def test_sec2_ids_are_paper_labels_or_documented(claims):
    tex = PAPER.read_text()
    documented = {"prop1", "prop2"}
    for cid in claims:
        base = cid.split(".")[0]
        assert base in documented or f"\\label{{{base}}}" in tex, cid


# ------------------------------------------------------------------------------------------ statuses

EXPECTED = {
    "eq1": "pass", "eq2": "pass", "eq3": "pass", "eq4.Mx": "pass", "eq4.Cx": "pass", "eq4.Gx": "pass",
    "eq4.Fx": "pass", "prop1": "pass", "prop2": "pass", "prop2.joint": "pass", "prop2.equiv": "pass",
    "eq10": "pass", "eq10.names": "fail", "RBFNN1": "pass", "eq5": "pass", "Lemma1": "pass", "Lemma1.set": "pass",
    "Lemma2": "pass", "Lemma3": "pass", "Lemma4.p": "pass", "Lemma4.q": "pass", "Lemma5": "pass",
    "Lemma6": "pass", "Lemma7": "pass", "Lemma8": "conditional",
}


def test_sec2_every_claim_has_an_expected_status(claims):
    assert set(claims) == set(EXPECTED)


@pytest.mark.parametrize("cid", sorted(EXPECTED))
def test_sec2_claim_status(claims, cid):
    r = run(claims, cid)
    assert r.status == EXPECTED[cid], (cid, r)
    if r.status == "conditional":
        assert r.condition
    if r.status == "fail":
        assert r.corrected or r.counterexample


CHEAP_PASS = [c for c, s in EXPECTED.items() if s == "pass" and c not in ("eq10", "Lemma3", "Lemma6", "eq1")]


@pytest.mark.parametrize("seed", range(1, 5))
def test_sec2_correct_claims_pass_over_seeds(claims, seed):
    bad = {cid: run(claims, cid, seed=seed, samples=500).status for cid in CHEAP_PASS}
    assert all(v == "pass" for v in bad.values()), bad


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(1, 5))
def test_sec2_expensive_claims_pass_over_seeds(claims, seed):
    for cid in ("Lemma3", "Lemma6"):
        assert run(claims, cid, seed=seed, samples=500).status == "pass", cid


# ------------------------------------------------------------------------------------------ independent facts

def test_eq10_names_swap_spring_and_damping(claims):
    r = run(claims, "eq10.names")
    assert set(r.counterexample) == {"spring", "damping"}


def test_eq10_closed_form_solves_the_ode_independently():
    # residual of k_m e'' + k_b e' + k_k e = f_e with e'' from a centred difference of the closed-form e'
    t = np.linspace(0.5, 59.5, 4001)
    t = t[np.min(np.abs(t[:, None] - np.array([20, 21, 30, 31])[None, :]), axis=1) > 1e-3]
    h = 1e-5
    e, de = admittance.admittance_error(t, 2.0)
    dd = (admittance.admittance_error(t + h, 2.0)[1] - admittance.admittance_error(t - h, 2.0)[1]) / (2 * h)
    res = 20 * dd + 20 * de + 100 * e - admittance.fe_value(t, 2.0)
    assert np.max(np.abs(res)) < 1e-5
    # plateau offset 2a/k_k reached before the release
    assert abs(admittance.admittance_error(np.array([29.9]), 2.0)[0][0] - 0.04) < 1e-4


def test_lemma1_entry_time_matches_the_sigma_zero_closed_form():
    # sigma -> 0: T(V0 = inf -> 0) = Gamma(m) Gamma(1-m) / ((p - q) a^m b^(1-m)), m = (1-q)/(p-q)
    a, b, p, q = 2.0, 0.5, 3.0, 0.5
    s = {"alpha": np.array([a]), "beta": np.array([b]), "p_c": np.array([p]), "q_c": np.array([q]),
         "sigma": np.array([1e-300]), "v": np.array([0.5])}
    T = fixed_time_lemma.entry_time(np.array([1e-200]), s)[0]
    m = (1 - q) / (p - q)
    ref = math.gamma(m) * math.gamma(1 - m) / ((p - q) * a**m * b ** (1 - m))
    assert T == pytest.approx(ref, rel=1e-6)


def test_lemma3_is_tight_as_q_tends_to_one():
    # n1 -> 1/4, n2 -> 0 as q -> 1, and max_r (1 - r) r = 1/4: the inequality becomes an equality
    n1, n2 = inequality_lemmas.lemma3_n(1 - 1e-9)
    assert n1 == pytest.approx(0.25, abs=1e-8) and n2 == pytest.approx(0, abs=1e-8)


def test_lemma5_fails_for_exponent_below_one():
    # a = 1, b = 1 - eps, p = 1/2: b eps^p vs (p+1) eps
    a, eps, p = 1.0, 1e-4, 0.5
    b = a - eps
    assert b * (a - b) ** p > a ** (p + 1) - b ** (p + 1)
    r = inequality_lemmas.check_lemma5(inequality_lemmas.printed_lemma5(), Context(SMALL, 0))
    assert "(0, 1), b >= 0: violated" in r.note


def test_lemma8_counterexample_is_a_real_violation(claims):
    r = run(claims, "Lemma8")
    M, x = np.array(r.counterexample["M"]), np.array(r.counterexample["x"])
    lam = np.linalg.eigvals(M).real
    xtmx = x @ M @ x
    assert xtmx > lam.max() * (x @ x) + 1e-9 or xtmx < lam.min() * (x @ x) - 1e-9


def test_rpow_is_the_real_odd_root():
    assert _helpers.rpow(-8.0, 1 / 3, 3) == pytest.approx(-2.0)
    assert _helpers.rpow(-8.0, 2 / 3, 3) == pytest.approx(4.0)
    assert _helpers.rpow(-2.0, 200 / 101, 101) == pytest.approx(2.0 ** (200 / 101))


def test_prop2_fails_for_a_non_christoffel_factorisation(claims):
    # C12 = -h qdot2 (h = m2 l1 l2 s2) reproduces C qdot but breaks skewness in both spaces
    s = plant.planar_arm_sympy(2)
    q2, dq1, dq2 = s["q"][1], s["dq"][0], s["dq"][1]
    h = s["m"][1] * s["l"][0] * s["l"][1] * sp.sin(q2)
    C_alt = sp.Matrix([[-2 * h * dq2, -h * dq2], [h * dq1, 0]])
    assert sp.simplify(C_alt * s["dq"] - s["C"] * s["dq"]) == sp.zeros(2, 1)
    assert run(claims, "prop2.joint", C_alt).status == "fail"
    # Cartesian: Cx from (eq4) with the generic C replaced by C_alt's numbers
    ctx = Context(SMALL, 0)
    smp = _helpers.arm_samples(ctx)
    args = [*s["q"], *s["dq"], *s["m"], *s["l"]]
    Ca = _helpers.eval_matrix_args(C_alt, args, [smp[k] for k in ("q1", "q2", "dq1", "dq2", "m1", "m2", "l1", "l2")])
    for i in range(2):
        for j in range(2):
            smp[f"C{i + 1}{j + 1}"] = Ca[:, i, j]
    cp = arm_model.cartesian_printed()
    S = _helpers.eval_matrix(cp["Mxdot"], smp) - 2 * _helpers.eval_matrix(cp["Cx"], smp)
    assert np.max(np.abs(_helpers.skew_residual(S))) > 1e-2


# ------------------------------------------------------------------------------------------ planted errors

MATRIX_MUTATED = {  # claim -> entries whose single-entry mutations must be caught
    "eq1": [(0, 0)], "eq2": [(1, 0)], "eq3": [(1, 0)], "eq4.Mx": [(0, 1)], "eq4.Cx": [(1, 0)],
    "eq4.Gx": [(0, 0)], "eq4.Fx": [(1, 0)], "prop1": [(0, 1)], "prop2": [(0, 1)], "prop2.joint": [(0, 1)],
    "eq5": [(0, 0)],
}


@pytest.mark.parametrize("cid", sorted(MATRIX_MUTATED))
def test_sec2_matrix_claims_catch_planted_errors(claims, cid):
    muts = entry_mutations(claims[cid].printed, MATRIX_MUTATED[cid])
    assert muts
    status = {k: run(claims, cid, m, samples=500).status for k, m in muts.items()}
    assert all(v == "fail" for v in status.values()), status


@pytest.mark.slow
def test_prop2_equiv_catches_a_planted_error(claims):
    m = entry_mutations(claims["prop2.equiv"].printed, [(1, 1)])
    assert run(claims, "prop2.equiv", m["factor2@11"]).status == "fail"


def test_rbfnn1_catches_planted_errors(claims):
    muts = mutations(claims["RBFNN1"].printed)
    assert {run(claims, "RBFNN1", m).status for m in muts.values()} == {"fail"}


def test_eq10_catches_planted_errors_and_keeps_equivalent_equations(claims):
    p = claims["eq10"].printed
    assert run(claims, "eq10", mutations(p)["sign"], samples=500).status == "fail"
    assert run(claims, "eq10", p.xreplace({admittance.KK: 2 * admittance.KK}), samples=500).status == "fail"
    # 2 * (eq10) = 0 is the same equation
    assert run(claims, "eq10", mutations(p)["factor2"], samples=500).status == "pass"


def _side(printed, k, expr):
    out = list(printed)
    out[k] = expr
    return tuple(out)


# claim -> list of (side index, mutated side builder, expected status); "pass" marks a weaker, still true, form
INEQ_MUTATIONS = {
    "Lemma2": [(1, lambda e: -e, "fail"), (1, lambda e: e / 2, "fail"), (0, lambda e: 2 * e, "fail"),
               (1, lambda e: 2 * e, "pass")],
    "Lemma3": [(0, lambda e: -e, "fail"), (1, lambda e: e / 2, "fail"), (1, lambda e: 2 * e, "pass")],
    "Lemma4.p": [(0, lambda e: 2 * e, "fail"), (1, lambda e: -e, "fail"), (1, lambda e: 2 * e, "pass")],
    "Lemma4.q": [(0, lambda e: 2 * e, "fail"), (1, lambda e: -e, "fail"), (1, lambda e: 2 * e, "pass")],
    "Lemma5": [(0, lambda e: -e, "fail"), (1, lambda e: 2 * e, "fail")],
    "Lemma7": [(1, lambda e: -e, "fail"), (1, lambda e: e / 2, "fail"), (1, lambda e: 2 * e, "pass")],
}


@pytest.mark.parametrize("cid", sorted(INEQ_MUTATIONS))
def test_sec2_inequalities_catch_tightened_forms(claims, cid):
    p = claims[cid].printed
    got = [run(claims, cid, _side(p, k, f(p[k])), samples=1000).status for k, f, _ in INEQ_MUTATIONS[cid]]
    assert got == [e for _, _, e in INEQ_MUTATIONS[cid]]


def test_lemma8_catches_tightened_bounds(claims):
    lo, mid, up = claims["Lemma8"].printed
    assert run(claims, "Lemma8", (2 * lo, mid, up)).status == "fail"
    assert run(claims, "Lemma8", (lo, mid, up / 2)).status == "fail"


def test_lemma1_catches_planted_errors(claims):
    p = claims["Lemma1"].printed
    assert run(claims, "Lemma1", mutations(p)["sign"]).status == "fail"
    assert run(claims, "Lemma1", p / 2).status == "fail"
    assert run(claims, "Lemma1", 2 * p).status == "pass"  # a weaker bound is still true
    ps = claims["Lemma1.set"].printed
    assert run(claims, "Lemma1.set", -ps).status == "fail"
    assert run(claims, "Lemma1.set", ps / 100).status == "fail"  # below the equilibrium: never reached


def test_lemma6_catches_negative_forcing(claims):
    p = claims["Lemma6"].printed
    s6 = positivity_young_rayleigh.S6
    assert run(claims, "Lemma6", p.xreplace({s6: -s6}), samples=500).status == "fail"
    assert run(claims, "Lemma6", 2 * p, samples=500).status == "pass"  # a time rescaling keeps x >= 0
