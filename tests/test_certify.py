"""fxtsym.certify: arb enclosures, the Taylor branch, branch and bound, and certificates of the claims
(correct claims certified or partial, planted errors refuted), and ``fxtsym verify --certify``."""
from __future__ import annotations

import json

import mpmath
import numpy as np
import pytest
import sympy as sp
from flint import arb

from fxtsym import blf
from fxtsym.certify import (Box, Domain, Problem, Singular, TaylorBranch, certify_claim, compile_arb, coord,
                            homogeneity_degree, ival, prove)
from fxtsym.claims import all_claims, certificate_specs
from fxtsym.cli import main
from fxtsym.verify import mutations


def _claims() -> dict:
    """The live catalogue by id (read afresh on each call: no import-time copy of the registry)."""
    return {c.id: c for c in all_claims()}


X, Y = sp.symbols("x y", real=True)


def cert(cid, printed=None, seconds=5.0):
    return certify_claim(_claims()[cid], None, certificate_specs()[cid], seconds=seconds, printed=printed)


# ----------------------------------------------------------------------------- the engine

@pytest.mark.parametrize("expr", [
    X**3 - 2 * X * Y + sp.log(1 + Y**2),
    sp.sign(X) * sp.Abs(X) ** sp.Rational(99, 101) - Y**2,
    sp.Abs(Y) ** sp.Rational(200, 101) / (1 + X**2),
    (Y + 2) ** X,
])
def test_arb_enclosure_contains_the_values_at_random_points(expr):
    f = compile_arb(expr, [X, Y])
    g = sp.lambdify([X, Y], expr, "mpmath")
    rng = np.random.default_rng(3)
    for _ in range(20):
        lo = rng.uniform(-1.5, 1.0, 2)
        hi = lo + rng.uniform(0, 0.5, 2)
        enc = f([ival(lo[0], hi[0]), ival(lo[1], hi[1])])
        for _ in range(10):
            p = lo + (hi - lo) * rng.uniform(size=2)
            v = g(mpmath.mpf(p[0]), mpmath.mpf(p[1]))
            if isinstance(v, mpmath.mpc):  # the SymPy reading of a negative base's real power
                continue
            assert enc.lower() <= arb(float(v)) + arb(1e-12) and arb(float(v)) - arb(1e-12) <= enc.upper()


def test_undefined_values_are_never_proven():
    f = compile_arb(sp.log(X), [X])
    assert not f([ival(-1, 1)]).is_finite()
    d = Domain("x in [-1, 1]", ((X, -1.0, 1.0),))
    assert prove(Problem("log", d, sp.log(X) - 10), seconds=0.5).status != "certified"


def test_taylor_branch_encloses_V_over_z1_squared_across_z1_zero():
    d = blf.derive_paper()
    z, x, k = blf.Z1, blf.X_R, blf.K_C
    a, e = coord("a"), coord("e")
    dom = Domain("slice", ((a, 0.2, 0.21), (e, 0.19, 0.22)), subs={k: sp.Integer(1), x: a, z: e - a})
    tb = TaylorBranch(d.V / z**2, Singular(z, 2, k - sp.Abs(x)), dom)
    enc = tb.enclose([ival(0.2, 0.21), ival(0.19, 0.22)])
    assert enc is not None and enc.rad() < 0.05
    # independent: the integral by mpmath quadrature, at points with z1 != 0 and z1 = 0 (limit g(0)/2)
    rng = np.random.default_rng(0)
    for _ in range(8):
        av, ev = rng.uniform(0.2, 0.21), rng.uniform(0.19, 0.22)
        zv = ev - av
        ref = (mpmath.quad(lambda t: t / (1 - (t + av) ** 2), [0, zv]) / zv**2) if zv != 0 else 0.5 / (1 - av**2)
        assert enc.lower() <= arb(float(ref)) <= enc.upper()


def test_a_box_containing_z1_zero_is_proven():
    d = blf.derive_paper()
    z, x, k = blf.Z1, blf.X_R, blf.K_C
    a, e = coord("a"), coord("e")
    dom = Domain("small slice", ((a, 0.1, 0.3), (e, 0.1, 0.3)), subs={k: sp.Integer(1), x: a, z: e - a})
    o = prove(Problem("posdef", dom, -d.V / z**2, "lt", singular=Singular(z, 2, k - sp.Abs(x))), seconds=20)
    assert o.status == "certified"


def test_without_the_taylor_branch_z1_zero_stays_unproven():
    d = blf.derive_paper()
    z, x, k = blf.Z1, blf.X_R, blf.K_C
    a, e = coord("a"), coord("e")
    dom = Domain("small slice", ((a, 0.1, 0.3), (e, 0.1, 0.3)), subs={k: sp.Integer(1), x: a, z: e - a})
    o = prove(Problem("posdef", dom, -d.V / z**2, "lt"), seconds=2, max_depth=12)
    assert o.status == "partial" and 0 < o.proven_fraction < 1


def test_budget_that_runs_out_is_partial_not_an_exception():
    o = prove(certificate_specs()["Lemma2"](_claims()["Lemma2"].printed), seconds=0.2)
    assert o.status == "partial" and o.unproven and 0 <= o.proven_fraction < 1


def test_homogeneity_degree_is_proven_or_refused():
    a, b = sp.symbols("a b", real=True)
    assert homogeneity_degree(b * (a - b) ** 3 - a**4 + b**4, (a, b)) == 4
    assert homogeneity_degree(b * (a - b) ** 3 - a**4 + b**5, (a, b)) is None


def test_box_split_halves_the_widest_relative_side():
    root = Box(("u", "v"), (0.0, 0.0), (1.0, 100.0))
    left, right = Box(("u", "v"), (0.0, 0.0), (0.5, 100.0)).split(root)
    assert left.hi == (0.5, 50.0) and right.lo == (0.0, 50.0)
    assert left.volume(root) + right.volume(root) == pytest.approx(0.5)


# ----------------------------------------------------------------------------- claims: correct ones

@pytest.mark.parametrize("cid", ["Lemma5", "s3_3", "s3_4", "s3_5", "s3_2.closed_form"])
def test_correct_claims_are_certified(cid):
    c = cert(cid, seconds=10)
    assert c["status"] == "certified", c
    assert c["domain"] and c["proven_fraction"] == 1.0


def test_lemma4_at_the_paper_exponents_is_not_refuted():
    for cid in ("Lemma4.p", "Lemma4.q"):
        c = cert(cid, seconds=3)
        assert c["status"] in ("certified", "partial") and c["proven_fraction"] > 0.99, c


def test_printed_omega_is_refuted_and_the_corrected_certified():
    from fxtsym_fxttviblf.claims.tviblf import corrected_omega

    c = cert("s3_7")
    assert c["status"] == "refuted" and c["counterexample"]
    assert cert("s3_7", corrected_omega())["status"] == "certified"


# ----------------------------------------------------------------------------- planted errors

@pytest.mark.parametrize("cid", ["s3_3", "s3_4", "s3_5"])
def test_mutations_of_identities_are_refuted(cid):
    muts = mutations(_claims()[cid].printed)
    assert set(muts) == {"sign", "exponent", "factor2"}
    for name, m in muts.items():
        c = cert(cid, m)
        assert c["status"] == "refuted", (name, c)
        assert c["counterexample"]["residual"] != 0


# side, mutation, whether it is a planted error (True) or a weaker, still true, form (False)
SIDE_MUTATIONS = {
    "Lemma5": [(0, lambda e: -e, True), (1, lambda e: 2 * e, True)],
    "Lemma4.p": [(0, lambda e: 2 * e, True), (1, lambda e: -e, True), (1, lambda e: 2 * e, False)],
    "Lemma3": [(0, lambda e: -e, True), (1, lambda e: e / 2, True)],
    "Lemma2": [(1, lambda e: -e, True), (1, lambda e: e / 2, True), (0, lambda e: 2 * e, True)],
}


@pytest.mark.parametrize("cid", sorted(SIDE_MUTATIONS))
def test_planted_errors_in_inequalities_are_refuted(cid):
    p = _claims()[cid].printed
    for side, f, planted in SIDE_MUTATIONS[cid]:
        q = list(p)
        q[side] = f(q[side])
        c = cert(cid, tuple(q), seconds=2)
        if planted:
            assert c["status"] == "refuted", (cid, side, c["status"], c["note"])
        else:
            assert c["status"] in ("certified", "partial"), (cid, side, c)


def test_sign_flipped_integrand_refutes_positive_definiteness():
    assert cert("s3_2.posdef", -blf.paper_integrand(), seconds=3)["status"] == "refuted"


# ----------------------------------------------------------------------------- the command line

def test_cli_certify_alone_writes_strict_json_and_the_column(tmp_path, capsys):
    js, md = tmp_path / "d.json", tmp_path / "d.md"
    rc = main(["verify", "--certify", "--samples", "0", "--budget", "20", "--only", "Lemma5", "s3_7", "eq1",
               "design.arm.eq4", "s3_4.leibniz", "--json", str(js), "--report", str(md), "--quiet"])
    assert rc == 0
    doc = json.loads(js.read_text(), parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    rows = {r["id"]: r for r in doc["claims"] + doc["design"]}
    assert rows["Lemma5"]["certificate"]["status"] == "certified"
    assert rows["s3_7"]["certificate"]["status"] == "refuted"
    # eq1's own check proves it symbolically (kept, even without sampling); the design claims state no domain
    assert rows["eq1"]["certificate"]["status"] == "certified" and rows["eq1"]["certificate"]["method"] == "symbolic"
    assert rows["design.arm.eq4"]["certificate"]["status"] == "no-domain"
    assert rows["s3_4.leibniz"]["certificate"]["status"] == "not-applicable"
    for r in rows.values():
        assert set(r["certificate"]) >= {"status", "method", "domain", "boxes", "max_depth", "proven_fraction",
                                         "counterexample", "seconds"}
    text = md.read_text()
    assert "certificate |" in text and "**refuted**" in text
    err = capsys.readouterr().err
    assert "design.arm.eq4" in err and "no certification domain" in err


def test_cli_sampler_fail_is_re_evaluated_in_arb(tmp_path):
    js = tmp_path / "d.json"
    assert main(["verify", "--certify", "--samples", "2000", "--only", "s3_7", "--json", str(js),
                 "--report", str(tmp_path / "d.md"), "--quiet"]) == 0
    row = json.loads(js.read_text())["claims"][0]
    assert row["status"] == "fail" and row["certificate"]["status"] == "refuted"
    assert "re-evaluated in arb: violated" in row["certificate"]["note"]


@pytest.mark.parametrize("argv", [["--samples", "0"], ["--budget", "5"], ["--certify", "--budget", "0"],
                                  ["--certify", "--samples", "5"]])
def test_cli_bad_certify_options_exit_2(tmp_path, argv, capsys):
    rc = main(["verify", *argv, "--only", "Lemma5", "--report", str(tmp_path / "d.md"), "--quiet"])
    assert rc == 2
    assert not (tmp_path / "d.md").exists()


def test_equality_points_are_proven_by_the_second_order_form():
    # Young's inequality (s3_35) holds with equality at z2 = -eps = +-ebar, on the slices' corners
    c = cert("s3_35")
    assert c["status"] == "certified", c
    muts = mutations(_claims()["s3_35"].printed)
    assert cert("s3_35", muts["sign"])["status"] == "refuted"
    assert cert("s3_35", muts["factor2"])["status"] in ("certified", "partial")  # a weaker bound: still true
    # without the equality points the corners stay unproven
    probs = certificate_specs()["s3_35"](_claims()["s3_35"].printed)
    bare = Problem(probs[0].name, probs[0].domain, probs[0].residual)
    assert prove(bare, seconds=2).status == "partial"
