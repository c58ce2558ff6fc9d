"""The verifier machinery (fxtsym.verify) and the `fxtsym verify` command."""
import json
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from fxtsym.claims import all_claims
from fxtsym_fxttviblf.claims import tviblf
from fxtsym import verify
from fxtsym.cli import main


def test_claim_ids_unique_and_statuses_valid():
    ids = [c.id for c in all_claims()]
    assert len(ids) == len(set(ids))
    for c in all_claims():
        assert c.latex.strip() and c.section


def test_s3_5_rho_passes_over_many_seeds():
    c = next(c for c in all_claims() if c.id == "s3_5")
    for seed in range(5):
        r = c.run(verify.Context(4000, seed))
        assert r.status == "pass", (seed, r)


@pytest.mark.parametrize("kind", ["sign", "exponent", "factor2"])
def test_s3_5_planted_errors_are_caught(kind):
    c = next(c for c in all_claims() if c.id == "s3_5")
    bad = verify.mutations(c.printed)[kind]
    r = c.run(verify.Context(4000, 1), printed=bad)
    assert r.status == "fail" and r.counterexample is not None and r.max_rel_error > 1e-3


def test_s3_7_omega_fails_and_corrected_form_passes():
    c = next(c for c in all_claims() if c.id == "s3_7")
    r = c.run(verify.Context(4000, 0))
    assert r.status == "fail" and r.corrected
    fixed = c.run(verify.Context(4000, 0), printed=tviblf.corrected_omega())
    assert fixed.status == "pass"


def test_mutations_change_the_formula():
    x = sp.Symbol("x")
    m = verify.mutations(x**2 + 3 * x)
    assert set(m) == {"sign", "exponent", "factor2"}
    for e in m.values():
        assert sp.simplify(e - (x**2 + 3 * x)) != 0


def test_compare_counts_nan_as_failure():
    s = {"z1": np.array([1.0, 2.0])}
    c = verify.compare(np.array([1.0, np.nan]), np.array([1.0, 2.0]), s)
    assert not c.finite and c.max_rel == np.inf
    assert verify.result_from_compare(c, "m").status == "fail"


def test_inequality_reports_worst_violation():
    s = {"x": np.array([0.0, 1.0, 2.0])}
    c = verify.inequality(np.array([0.0, 1.5, 1.0]), np.array([1.0, 1.0, 1.0]), s)
    assert c.max_abs == pytest.approx(0.5) and c.worst["x"] == 1.0


def test_unknown_claim_id_is_refused_before_any_check_runs():
    ran = []

    def check(printed, ctx):
        ran.append(1)
        return verify.Result("pass", "x")

    claims = [verify.Claim("a", "II", "a", None, check)]
    with pytest.raises(verify.UnknownClaimError, match="nope"):
        verify.run(claims, only=["nope"], samples=100)
    assert not ran


def test_a_check_that_raises_is_unchecked_and_counted():
    def check(printed, ctx):
        raise RuntimeError("boom")

    res = verify.run([verify.Claim("a", "II", "a", None, check)], samples=100)
    assert res[0][1].status == "unchecked" and "boom" in res[0][1].note
    assert verify.count_errors(res) == 1


def test_cli_verify_json_schema_and_report(tmp_path):
    js, md = tmp_path / "v.json", tmp_path / "d.md"
    rc = main(["verify", "--only", "s3_5", "s3_111", "--samples", "2000", "--json", str(js),
               "--report", str(md), "--quiet"])
    assert rc == 0
    rows = json.loads(js.read_text())["claims"]
    assert {r["id"] for r in rows} == {"s3_5", "s3_111.rho", "s3_111.omega"}
    for r in rows:
        assert {"id", "status", "method", "max_abs_error", "max_rel_error", "counterexample", "condition",
                "corrected", "note"} <= set(r)
    text = md.read_text()
    assert "| `s3_111.omega` |" in text and "**fail**" in text


@pytest.mark.parametrize("argv,msg", [(["verify", "--only", "s9_99"], "unknown claim id"),
                                      (["verify", "--samples", "3"], "--samples")])
def test_cli_bad_input_exits_2_with_message(argv, msg, capsys, tmp_path):
    rc = main(argv + ["--report", str(tmp_path / "d.md")])
    assert rc == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "d.md").exists()


def test_console_script_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "fxtsym.cli", "verify", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "--samples" in out.stdout


def test_only_accepts_label_prefixes():
    ids = [c.id for c, _, _ in verify.run(all_claims()[:0], samples=100)]
    assert ids == []
    claims = [verify.Claim(i, "III", i, None, lambda p, c: verify.Result("pass", "x"))
              for i in ("s3_1", "s3_11", "s3_111.rho", "eq4.Mx")]
    got = [c.id for c, _, _ in verify.run(claims, samples=100, only=["s3_111"])]
    assert got == ["s3_111.rho"]
    got = [c.id for c, _, _ in verify.run(claims, samples=100, only=["s3"])]
    assert got == ["s3_1", "s3_11", "s3_111.rho"]
    got = [c.id for c, _, _ in verify.run(claims, samples=100, only=["s3_1"])]
    assert got == ["s3_1"]


def test_evaluate_complex_mpmath_value_is_nan_not_an_exception():
    x = sp.Symbol("z1")
    s = {"z1": np.array([-2.0, 2.0])}
    out = verify.evaluate(sp.log(x), [x], s, precise=np.array([True, True]))
    assert np.isnan(out[0]) and out[1] == pytest.approx(np.log(2.0))
