"""Design claims (fxtsym.claims.design): pass on the shipped designs, and catch planted errors.

Each planted error is one a user's design (or a slip in the core) could make: a wrong partial of V,
a V that is not positive definite, a barrier whose V stays bounded (slipped past the config's checks
by building the scenario without validation), wrong z1 -> 0 limits or Taylor coefficients, a
stabilising function whose exponent or gain disagrees with (s3_10), a non-SPD M_x from a negative
mass, a wrong C_x. Few samples keep the file fast.
"""
from __future__ import annotations

import json
from dataclasses import fields, replace
from pathlib import Path

import casadi as ca
import pytest
import sympy as sp

from fxtsym import blf, verify
from fxtsym.claims import design_claims
from fxtsym.claims.design import Subject
from fxtsym.claims.design.arm import task_of
from fxtsym.claims.design.stabilising_function import design_of
from fxtsym.cli import main
from fxtsym.config import Barrier, ConfigError, Scenario, load, paper_scenario
from fxtsym.models.plant import PlanarArm, cartesian_coefficients, export_plant_model

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("user_barrier", "three_link", "three_link_asymmetric")
SAMPLES = 200


def _claims() -> dict:
    """The design claims by id (read afresh on each call: no import-time copy of the registry)."""
    return {c.id: c for c in design_claims()}


def ctx(scenario=None, samples=SAMPLES, seed=3):
    return verify.Context(samples, seed, scenario)


def run(claim_id, scenario=None, printed=None, samples=SAMPLES):
    return _claims()[claim_id].run(ctx(scenario, samples), printed=printed)


@pytest.fixture(scope="module")
def scenarios():
    out = {"paper": paper_scenario()}
    out.update({name: load(ROOT / "examples" / f"{name}.toml") for name in EXAMPLES})
    return out


def unvalidated(base: Scenario, **tables) -> Scenario:
    """A Scenario built without its cross-table checks (how a bad barrier could slip past config)."""
    s = object.__new__(Scenario)
    for f in fields(Scenario):
        object.__setattr__(s, f.name, tables.get(f.name, getattr(base, f.name)))
    return s


# ---------------------------------------------------------------------------------------- catalogue
def test_design_claim_ids_are_namespaced_and_unique():
    ids = [c.id for c in design_claims()]
    assert len(ids) == len(set(ids)) and all(i.startswith(verify.DESIGN_PREFIX) for i in ids)
    assert {"design.barrier.posdef", "design.barrier.quadrature", "design.barrier.partials",
            "design.barrier.limits", "design.barrier.unbounded", "design.alpha.s3_10", "design.arm.Mx_spd",
            "design.arm.prop2", "design.arm.eq4",
            # issue 18: V's derivative identities and the inequalities fxtsym tmax takes from the barrier
            "design.barrier.identities", "design.barrier.lemma2_upper", "design.barrier.quadratic_lower"} == set(ids)


def test_only_design_prefix_selects_the_design_claims_only():
    from fxtsym.claims import all_claims

    cat = all_claims()[:3] + design_claims()
    got = [c.id for c, _, _ in verify.run(cat, samples=50, only=["design.arm"], scenario=paper_scenario())]
    assert got == ["design.arm.Mx_spd", "design.arm.prop2", "design.arm.eq4"]


# ---------------------------------------------------------------------------------------- shipped designs
@pytest.mark.parametrize("name", ("paper",) + EXAMPLES)
def test_every_design_claim_passes_on_the_shipped_scenarios(name, scenarios):
    res = verify.run(design_claims(), samples=SAMPLES, seed=1, scenario=scenarios[name])
    bad = [(c.id, r.status, r.note, r.counterexample) for c, r, _ in res if r.status != "pass"]
    # issue 18: examples/user_barrier.toml breaks the Lemma-2-type bound (V1/(z1^2 g) unbounded as x_r -> k_c):
    # a finding, the one expected failure (tests/test_barrier_v.py checks it independently)
    expected = [b for b in bad if name == "user_barrier" and b[0] == "design.barrier.lemma2_upper"
                and "grows without bound" in b[2]]
    assert bad == expected and (name != "user_barrier" or expected)


# ---------------------------------------------------------------------------------------- barrier
def test_wrong_partial_dV_dkc_is_caught():
    d = blf.derive_paper(8, False)
    r = run("design.barrier.partials", printed=replace(d, dV_dkc=-d.dV_dkc))
    assert r.status == "fail" and r.counterexample["partial"] == "dV/dk_c" and r.max_rel_error > 1e-3


def test_partial_dV_dxr_missing_its_log_terms_is_caught():
    d = blf.derive_paper(8, False)
    rational = d.dV_dxr.replace(lambda e: e.func.__name__ == "log1p", lambda e: sp.Integer(0))
    assert rational != d.dV_dxr
    r = run("design.barrier.partials", printed=replace(d, dV_dxr=rational))
    assert r.status == "fail" and r.counterexample["partial"] == "dV/dx_r"


def test_wrong_asymmetric_partial_dV_dku_is_caught(scenarios):
    d = blf.derive_asymmetric_default(8, False)
    assert run("design.barrier.partials", scenarios["three_link_asymmetric"]).status == "pass"
    r = run("design.barrier.partials", scenarios["three_link_asymmetric"],
            printed=replace(d, dV_dku=d.dV_dku * (1 + blf.K_U * 1e-3)))
    assert r.status == "fail" and r.counterexample["partial"] == "dV/dk_u"


def test_V_that_is_not_positive_definite_is_caught():
    d = blf.derive_paper(8, False)
    bad = replace(d, V=d.V - blf.Z1**2)  # ~ (g(x_r)/2 - 1) z1^2 < 0 near z1 = 0 where g(x_r) < 2
    r = run("design.barrier.posdef", printed=bad)
    assert r.status == "fail" and r.counterexample["V"] <= 0
    assert run("design.barrier.quadrature", printed=bad).status == "fail"


def test_bounded_barrier_slipped_past_config_is_caught():
    text = "delta*k_c**2/(k_c**2 + (delta + x_r)**2)"  # positive definite, but V stays bounded
    assert blf.barrier_problems(text, asymmetric=False)  # the config refuses it ...
    with pytest.raises(ConfigError):
        replace(paper_scenario(), barrier=Barrier(text))
    s = unvalidated(paper_scenario(), barrier=Barrier(text))  # ... so it is slipped past it
    r = run("design.barrier.unbounded", s)
    assert r.status == "fail" and "bounded" in r.note and r.counterexample["V_at_1e_12"] < 10
    # the other barrier claims hold for it: the check that fails is the one that must
    assert run("design.barrier.posdef", s).status == "pass"
    assert run("design.barrier.quadrature", s).status == "pass"


def test_wrong_z1_to_0_limit_is_caught():
    d = blf.derive_paper(8, False)
    r = run("design.barrier.limits", printed=replace(d, rho_limit=d.rho_limit * sp.Rational(101, 100)))
    assert r.status == "fail" and r.counterexample["quantity"] == "rho"


def test_wrong_taylor_coefficient_of_the_laws_core_is_caught():
    d = blf.derive_paper(8, False)
    t = list(d.taylor_dkc)
    t[1] = 2 * t[1]
    r = run("design.barrier.limits", printed=replace(d, taylor_dkc=tuple(t)))
    assert r.status == "fail" and "Taylor" in r.counterexample["check"]


# ---------------------------------------------------------------------------------------- stabilising function
def test_printed_exponent_of_s3_9_does_not_give_s3_10():
    s = paper_scenario()
    wrong = replace(s, readings=replace(s.readings, alpha_exponent="printed"))
    r = run("design.alpha.s3_10", s, printed=design_of(wrong))
    assert r.status == "fail" and r.counterexample is not None


def test_stabilising_function_with_other_kappa1_is_caught(scenarios):
    s = scenarios["user_barrier"]
    wrong = replace(s, gains=replace(s.gains, kappa1=tuple(2 * k for k in s.gains.kappa1)))
    assert run("design.alpha.s3_10", s).status == "pass"
    r = run("design.alpha.s3_10", s, printed=design_of(wrong))
    assert r.status == "fail" and r.max_rel_error > 1e-3


# ---------------------------------------------------------------------------------------- arm
def _negative_mass(tm):
    """The task model with link 1's mass -1.5 kg (PlanarArm refuses it, so its checks are bypassed)."""
    arm = object.__new__(PlanarArm)
    fields_ = {"masses": (-1.5,) + tm.arm.masses[1:], "lengths": tm.arm.lengths, "gravity": tm.arm.gravity,
               "disturbance": tm.arm.disturbance}
    for k, v in fields_.items():
        object.__setattr__(arm, k, v)
    pm = export_plant_model(arm)

    def sub(e):
        return ca.substitute(e, ca.vertcat(pm.q, pm.dq), ca.vertcat(tm.q, tm.dq))

    M, C, G, F = (sub(e) for e in (pm.M, pm.C, pm.G, pm.F))
    c = cartesian_coefficients(M, C, G, F, tm.J, tm.Jdot)
    return replace(tm, M=M, C=C, G=G, F=F, Mx=c["Mx"], Cx=c["Cx"], Gx=c["Gx"], Fx=c["Fx"])


def test_negative_mass_gives_non_spd_Mx_and_is_caught():
    bad = _negative_mass(task_of(paper_scenario()))
    r = run("design.arm.Mx_spd", printed=bad)
    assert r.status == "fail" and r.counterexample["lambda_min"] < 0
    # a negative mass keeps the algebra of (eq4) and Property 2: only Property 1 fails
    assert run("design.arm.eq4", printed=bad).status == "pass"
    assert run("design.arm.prop2", printed=bad).status == "pass"


def test_wrong_Cx_breaks_property2_and_eq4(scenarios):
    tm = task_of(scenarios["three_link"])
    bad = replace(tm, Cx=2 * tm.Cx)
    assert run("design.arm.prop2", scenarios["three_link"], printed=bad).status == "fail"
    assert run("design.arm.eq4", scenarios["three_link"], printed=bad).status == "fail"


def test_arm_refused_by_task_model_is_unchecked_with_the_reason():
    def refuse(scenario):
        raise ConfigError(["[plant] masses has 5 links; not implemented here"])

    r = run("design.arm.Mx_spd", printed=Subject("a refused arm", refuse))
    assert r.status == "unchecked" and "5 links" in r.note


# ---------------------------------------------------------------------------------------- CLI
def test_cli_verify_config_design_only_from_an_empty_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = ROOT / "examples" / "user_barrier.toml"
    rc = main(["verify", "--config", str(cfg), "--only", "design.barrier", "--samples", "100", "--json",
               "v.json", "--report", "d.md", "--quiet"])
    assert rc == 0
    doc = json.loads((tmp_path / "v.json").read_text())
    assert doc["claims"] == [] and doc["scenario"] == str(cfg)
    assert [r["id"] for r in doc["design"]] == [i for i in _claims() if i.startswith("design.barrier")]
    # issue 18: the user barrier breaks V1 <= c_up z1^2 g (a finding, not a crash: exit 0)
    assert all(r["status"] == "pass" for r in doc["design"] if r["id"] != "design.barrier.lemma2_upper")
    assert next(r for r in doc["design"] if r["id"] == "design.barrier.lemma2_upper")["status"] == "fail"
    text = (tmp_path / "d.md").read_text()
    assert f"## Design claims of `{cfg}`" in text and "| `design.barrier.unbounded` |" in text


def test_cli_verify_refuses_a_bad_config_before_any_work(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[barrier]\nintegrand = "delta*k_c**2/(k_c**2 + (delta + x_r)**2)"\n')
    rc = main(["verify", "--config", str(bad), "--report", str(tmp_path / "d.md")])
    assert rc == 2 and "[barrier] integrand" in capsys.readouterr().err
    assert not (tmp_path / "d.md").exists()
