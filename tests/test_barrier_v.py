"""Barriers given as V itself ([barrier] V), named barriers, and the bounds that know their barrier (issue 18).

Named after what they verify: the checks of V (V(0) = 0, C^2, positive definite, a BLF) refuse planted bad
V with the right message; the derivative identities g = V_z1/z1, rho, omega and (s3_10) hold for the
shipped log- and tan-BLF and fail for a planted error; the Lemma-2-type constant c_up (V1 <= c_up z1^2 g)
and the quadratic lower bound c_low (V1 >= c_low z1^2) are computed per barrier and equal an independent
NumPy/mpmath recomputation from the formulas typed here; tmax prints no number resting on a broken one;
the paper's tmax numbers are unchanged.
"""
from __future__ import annotations

import json
import math
import uuid
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fxtsym import blf
from fxtsym.config import Barrier, ConfigError, load, paper_scenario

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples" / "barriers"
LOG_V = "log((k_c**2 - x_r**2)/(k_c**2 - eta1**2))/2 - x_r*z1/(k_c**2 - x_r**2)"
#: the paper's (kc): |k_c_i(t)| = |+-0.48 + 0.1 cos(0.2 t)|, so k_c ranges over [0.38, 0.58]
K_MAX = 0.58


@pytest.fixture(scope="module")
def scenarios():
    return {"paper": paper_scenario(), "log": load(EX / "log_blf.toml"), "tan": load(EX / "tan_blf.toml"),
            "user": load(ROOT / "examples" / "user_barrier.toml")}


@pytest.fixture(scope="module")
def constants(scenarios):
    from fxtsym.bounds._barrier import barrier_constants

    return {k: barrier_constants(s) for k, s in scenarios.items()}


# --- the checks of a V, before any work -------------------------------------------------------------------

@pytest.mark.parametrize("text, condition", [
    (LOG_V + " + 1", "does not vanish at z1 = 0"),
    (LOG_V + " + Abs(z1)**1.5", "is not C^2 on the open set"),  # second derivative infinite at z1 = 0
    (LOG_V + " + sign(z1)*z1**2/k_c**2", "jumps across z1 = 0"),  # C^1, second derivative jumps
    ("z1**2/(2*k_c**2)", "is not a barrier"),  # positive definite, bounded at the bounds
    (f"({LOG_V})*(1 - 2*x_r**2/k_c**2)", "is not positive definite"),  # negative for |x_r| > k_c/sqrt(2)
    ("k_c**2/pi*tan(pi*z1**2/(2*k_c**2))", "is not positive definite"),  # error form: a pole inside the set
    ("delta", "has names ['delta']"),
])
def test_planted_bad_V_is_refused_naming_key_and_condition(text, condition):
    problems = blf.barrier_problems(blf.V_PREFIX + text, asymmetric=False)
    assert problems and all(p.startswith("[barrier] V") for p in problems)
    assert any(condition in p for p in problems), problems


def test_bad_V_in_a_file_exits_2_naming_file_key_and_condition(tmp_path, capsys):
    from fxtsym.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text('[barrier]\nV = "z1**2/(2*k_c**2)"\n')
    with pytest.raises(ConfigError) as exc:
        load(bad)
    assert any(str(bad) in p and "[barrier] V is not a barrier" in p for p in exc.value.problems)
    for argv in (["tmax", "--config", str(bad), "--no-sim", "--report", str(tmp_path / "t.md")],
                 ["simulate", "--controller", "fxt", "--config", str(bad), "--out", str(tmp_path / "s")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert str(bad) in err and "[barrier] V is not a barrier" in err and "Traceback" not in err
    assert not (tmp_path / "t.md").exists() and not (tmp_path / "s").exists()


def test_exactly_one_barrier_key():
    with pytest.raises(ConfigError, match="exactly one of integrand, V, name"):
        Barrier(integrand="delta*k_c**2/(k_c**2 - (delta + x_r)**2)", V=LOG_V)
    assert Barrier().is_paper and not Barrier(V=LOG_V).is_paper
    assert Barrier(V=LOG_V).spec == blf.V_PREFIX + LOG_V


# --- the registry of named barriers (public extension API) ------------------------------------------------

def test_register_barrier_live_registry_and_scenario_name():
    name = f"log-blf-{uuid.uuid4().hex[:8]}"
    assert name not in blf.barriers()
    entry = blf.register_barrier(name, V=LOG_V, description="classic log-BLF in the state")
    assert blf.barriers()[name] is entry and entry.form == "V" and not entry.asymmetric
    with pytest.raises(ValueError, match=f"barrier '{name}' is already registered"):
        blf.register_barrier(name, V=LOG_V)
    # registered after import: a scenario selects it by name (the registry is read when the scenario is checked)
    sc = replace(paper_scenario(), barrier=Barrier(name=name))
    assert sc.barrier.spec == blf.V_PREFIX + LOG_V
    with pytest.raises(ConfigError, match=r"\[barrier\] name 'no-such' is not a registered barrier; known: .*" + name):
        replace(paper_scenario(), barrier=Barrier(name="no-such"))


@pytest.mark.parametrize("kw, condition", [
    ({"V": "z1**2/(2*k_c**2)"}, "is not a barrier"),
    ({"V": LOG_V, "integrand": "delta"}, "exactly one of V= and integrand="),
    ({}, "exactly one of V= and integrand="),
    ({"integrand": "delta*(k_c**2 - (delta + x_r)**2)"}, "is not a barrier"),
])
def test_register_barrier_validates_naming_barrier_and_condition(kw, condition):
    name = f"bad-{uuid.uuid4().hex[:8]}"
    with pytest.raises(ValueError) as exc:
        blf.register_barrier(name, **kw)
    assert f"barrier '{name}'" in str(exc.value) and condition in str(exc.value)
    assert name not in blf.barriers()


# --- derivative identities of V ----------------------------------------------------------------------------

def _run(cid, scenario, printed=None, samples=600):
    from fxtsym.claims.design import design_claims
    from fxtsym.verify import Context

    claim = next(c for c in design_claims() if c.id == cid)
    ctx = Context(samples=samples, seed=3, scenario=scenario)
    return claim.check(claim.printed if printed is None else printed, ctx)


@pytest.mark.parametrize("which", ["log", "tan"])
def test_V_derivative_identities_and_s3_10_hold_for_shipped_barriers(which, scenarios):
    sc = scenarios[which]
    for cid in ("design.barrier.identities", "design.alpha.s3_10", "design.barrier.limits",
                "design.barrier.partials"):
        r = _run(cid, sc)
        assert r.status == "pass", (cid, r.note, r.counterexample)


def test_planted_error_in_a_V_derivation_fails_the_identities(scenarios):
    from fxtsym.claims.design._common import barrier_of

    d = barrier_of(scenarios["tan"])
    assert d.source == "V" and not d.gain_regular  # tan: V_z1/z1 does not cancel, the core's Taylor branch
    bad = replace(d, rho=d.rho * 1.01)
    r = _run("design.barrier.identities", scenarios["tan"], printed=bad)
    assert r.status == "fail"
    # the stabilising function of the paper's barrier is not the tan-BLF's: (s3_10) fails for it
    from fxtsym.claims.design.stabilising_function import design_of

    r = _run("design.alpha.s3_10", scenarios["tan"], printed=design_of(scenarios["paper"]), samples=300)
    assert r.status == "fail"


def test_tan_core_g_has_its_removable_singularity_handled_at_z1_0(scenarios):
    """g = V_z1/z1 at z1 = 0 and across the Taylor switch equals 50-digit mpmath of the text's V."""
    import mpmath

    from fxtsym.claims.design._common import barrier_of

    d = barrier_of(scenarios["tan"])
    f = blf.tviblf_function(d, tau=0.01)

    def g_ref(z, x, k):  # V'(z)/z for phi(eta) = tan(pi eta^2/(2 k^2))/pi, typed here
        with mpmath.workdps(50):
            z, x, k = (mpmath.mpf(v) for v in (z, x, k))
            dphi = lambda s: s / (k * k * mpmath.cos(mpmath.pi * s * s / (2 * k * k)) ** 2)  # noqa: E731
            return float((dphi(x + z) - dphi(x)) / z) if z else float(mpmath.diff(dphi, x))

    for z in (0.0, 1e-12, 1e-6, 0.9 * 0.01 * 0.4, 1.1 * 0.01 * 0.4, 0.2):
        got = float(f(z, 0.1, 0.5)[4])
        assert got == pytest.approx(g_ref(z, 0.1, 0.5), rel=1e-12), z


# --- the bounds that know their barrier --------------------------------------------------------------------

def _grid_ratios(V, g, kmax, n=400):
    """Independent: inf V/z1^2 and sup V/(z1^2 g) on a dense grid, by the formulas typed here (NumPy)."""
    u = np.linspace(-1, 1, n + 2)[1:-1]
    A, E = np.meshgrid(u, u, indexing="ij")
    k = kmax
    x, eta = A.ravel() * k, E.ravel() * k
    z = eta - x
    keep = np.abs(z) > 1e-3 * k
    x, eta, z = x[keep], eta[keep], z[keep]
    Vv, gv = V(z, x, k), g(z, x, k)
    return float(np.min(Vv / z**2)), float(np.max(Vv / (z**2 * gv)))


def _log_V(z, x, k):
    e = z + x
    return 0.5 * np.log((k * k - x * x) / (k * k - e * e)) - x * z / (k * k - x * x)


def _log_g(z, x, k):  # (phi'(eta) - phi'(x))/z, cancelled by hand
    e = z + x
    return (k * k + e * x) / ((k * k - e * e) * (k * k - x * x))


def _tan_V(z, x, k):
    e = z + x
    return (np.tan(np.pi * e * e / (2 * k * k)) - np.tan(np.pi * x * x / (2 * k * k))) / np.pi \
        - x * z / (k * k * np.cos(np.pi * x * x / (2 * k * k)) ** 2)


def _tan_g(z, x, k):
    e = z + x
    dphi = lambda s: s / (k * k * np.cos(np.pi * s * s / (2 * k * k)) ** 2)  # noqa: E731
    return (dphi(e) - dphi(x)) / z


def test_paper_barrier_constants_are_lemma2_and_one_half(constants):
    bc = constants["paper"]
    assert (bc.c_up, bc.c_low) == (1.0, 0.5)
    assert bc.upper.check["status"] == bc.lower.check["status"] == "pass"


@pytest.mark.parametrize("which, V, g", [("log", _log_V, _log_g), ("tan", _tan_V, _tan_g)])
def test_quadratic_lower_bound_c_low_differs_from_paper_and_equals_recomputation(which, V, g, constants):
    bc = constants[which]
    # closed form by hand: V1/z1^2 -> phi''(x_r)/2 >= phi''(0)/2 = 1/(2 k_c^2), smallest at k_c = max |k_c(t)|
    closed = 1 / (2 * K_MAX**2)
    grid_inf, grid_sup = _grid_ratios(V, g, K_MAX)
    assert bc.c_low != 0.5
    assert bc.c_low <= closed <= bc.c_low * (1 + 1e-3)  # rounded down to 4 digits
    assert bc.c_low <= grid_inf  # the grid infimum (z1 bounded away from 0) is above the limit
    # Lemma-2-type constant: the ratio is a weighted mean of phi'' against the plain mean (< 1), -> 1 at the bound
    assert bc.c_up == 1.0 and 0.9 < grid_sup < 1.0


def test_tmax_uses_the_barrier_constant_for_the_residual_z1_bound(scenarios, constants):
    from fxtsym.bounds import compute

    p, lg = compute(scenarios["paper"], envelope=False), compute(scenarios["log"], envelope=False)
    assert lg.T_max == p.T_max and lg.residual_V == p.residual_V  # c_up = 1 for both: same lambda_1..6
    assert p.z1_bound == math.sqrt(2 * p.residual_V)
    assert lg.z1_bound == pytest.approx(math.sqrt(p.residual_V / constants["log"].c_low), rel=1e-15)
    assert lg.to_json()["residual_set"]["c_low"] == constants["log"].c_low


def test_user_barrier_breaks_lemma2_and_tmax_prints_no_bound_resting_on_it(scenarios, constants, tmp_path):
    """examples/user_barrier.toml: V1/(z1^2 g) grows without bound as x_r -> k_c (independent: mpmath)."""
    import mpmath

    bc = constants["user"]
    assert bc.c_up is None and "grows without bound" in bc.upper.reason
    # independent: V = int_0^z1 of the file's integrand f = delta k^4/(k^2 - (delta + x_r)^2)^2 by mpmath
    # quadrature (split towards the near-pole at delta = 0), at x_r = k (1 - t), eta1 = 0 where g = 1
    vals = []
    with mpmath.workdps(40):
        for t in (mpmath.mpf(10) ** -4, mpmath.mpf(10) ** -8):
            x, k = 1 - t, mpmath.mpf(1)
            z = -x
            cuts = [0] + [-t * 10**j for j in range(9) if t * 10**j < x / 2] + [z / 2, z]
            V = mpmath.quad(lambda d: d * k**4 / (k * k - (d + x) ** 2) ** 2, cuts)
            vals.append(float(V / (z * z * 1)))  # g(z1) at eta1 = 0 is k^4/k^4 = 1
    assert vals[1] > 1.8 * vals[0] > 2  # grows like log(1/t): no finite constant (Lemma 2 says <= 1)
    from fxtsym.cli import main

    out = tmp_path / "u.json"
    assert main(["tmax", "--config", str(ROOT / "examples" / "user_barrier.toml"), "--no-sim", "--json", str(out),
                 "--report", str(tmp_path / "u.md")]) == 0
    doc = json.loads(out.read_text())
    assert doc["T_max"] is None and doc["alpha"] is None and doc["lambda"]["1"] is None
    assert doc["lambda"]["3"] is not None  # lambda_3..6 do not rest on the barrier
    assert doc["barrier"]["lemma2_upper"]["holds"] is False and doc["barrier"]["lemma2_upper"]["reason"]
    assert any("no lambda_1, lambda_2" in n for n in doc["notes"])


def test_broken_quadratic_lower_bound_voids_only_the_z1_bound(tmp_path):
    """V = (1 - x_r^2/k_c^2)^3 V_log: a barrier, but V1/z1^2 -> 0 as x_r -> k_c (no c_low > 0)."""
    from fxtsym.bounds import compute

    sc = replace(paper_scenario(), barrier=Barrier(V=f"(1 - x_r**2/k_c**2)**3*({LOG_V})"))
    res = compute(sc, envelope=False)
    assert res.barrier.c_low is None and res.barrier.c_up == 1.0
    doc = res.to_json()
    assert doc["residual_set"]["z1_inf_le"] is None and "V1 >= c_low z1^2" in doc["residual_set"]["z1_reason"]
    assert doc["T_max"] == compute(paper_scenario(), envelope=False).T_max  # c_up = 1: T_max is the paper's


def test_paper_tmax_numbers_unchanged_against_committed_report():
    from fxtsym.bounds import compute

    ref = json.loads((ROOT / "reports" / "tmax.json").read_text())
    doc = compute(paper_scenario(), envelope=False).to_json()
    for key in ("lambda", "lambda_with_joint_space_M", "alpha", "beta", "sigma", "sigma_total", "v", "T_max",
                "T_tight", "model_based", "v_curve", "sensitivity", "limiting"):
        assert doc[key] == ref[key], key
    for key in ("V_le", "z1_inf_le", "V_le_with_printed_sigma"):
        assert doc["residual_set"][key] == ref["residual_set"][key], key


# --- the shipped examples through every command ------------------------------------------------------------

@pytest.mark.parametrize("name", ["log_blf.toml", "tan_blf.toml"])
def test_barrier_examples_run_verify_simulate_tmax_export(name, tmp_path, capsys):
    from fxtsym.cli import main

    cfg = str(EX / name)
    assert main(["verify", "--config", cfg, "--only", "design", "--samples", "300", "--quiet",
                 "--report", str(tmp_path / "v.md"), "--json", str(tmp_path / "v.json")]) == 0
    doc = json.loads((tmp_path / "v.json").read_text())
    assert all(r["status"] == "pass" for r in doc["design"]), [(r["id"], r["note"]) for r in doc["design"]
                                                              if r["status"] != "pass"]
    for ctl in ("fxt", "fxt-nn"):
        assert main(["simulate", "--controller", ctl, "--config", cfg, "--t-final", "0.2",
                     "--out", str(tmp_path / "sim")]) == 0
    assert main(["tmax", "--config", cfg, "--no-sim", "--json", str(tmp_path / "t.json"),
                 "--report", str(tmp_path / "t.md")]) == 0
    assert json.loads((tmp_path / "t.json").read_text())["barrier"]["c_low"] == pytest.approx(1.486)
    import shutil

    if shutil.which("cc") or shutil.which("gcc"):
        assert main(["export-c", "--controller", "fxt", "--config", cfg, "--out", str(tmp_path / "c"),
                     "--build"]) == 0


def test_asymmetric_V_identities_s3_10_and_constants():
    """[barrier] V in k_l, k_u: the log-BLF of the state for asymmetric bounds, (s3_10) holds with its g."""
    from fxtsym.bounds._barrier import barrier_constants

    V = ("log((k_u - x_r)*(x_r - k_l)/((k_u - eta1)*(eta1 - k_l)))/2 "
         "- z1*(1/(k_u - x_r) - 1/(x_r - k_l))/2")
    base = load(ROOT / "examples" / "three_link_asymmetric.toml")
    sc = replace(base, barrier=Barrier(V=V))
    for cid in ("design.barrier.identities", "design.barrier.limits", "design.alpha.s3_10"):
        r = _run(cid, sc, samples=300)
        assert r.status == "pass", (cid, r.note, r.counterexample)
    bc = barrier_constants(sc)
    # g(0) = phi''(x_r) = (1/(k_u - x_r)^2 + 1/(x_r - k_l)^2)/2 >= 4/(k_u - k_l)^2 (at the centre): c_low = 2/w_max^2
    assert bc.c_up == 1.0 and bc.c_low is not None and bc.c_low != 0.5
    with pytest.raises(ConfigError, match=r"\[barrier\] V has names \['k_c'\]"):
        replace(base, barrier=Barrier(V=LOG_V))  # k_c with asymmetric [constraints]
