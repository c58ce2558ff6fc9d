"""Bad scenario files are refused by every command before any work: exit 2, the file, the TOML path
and the broken condition named, no output written (issue 8, "Bad input")."""
from __future__ import annotations

import pytest

from fxtsym.cli import main

PLANT3 = '[plant]\nmasses = [1.0, 1.0, 1.0]\nlengths = [0.3, 0.3, 0.2]\n'
#: (file text, what the message must say)
BAD = {
    "not_a_barrier": ('[barrier]\nintegrand = "delta"\n', "[barrier] integrand"),
    "not_positive_definite": ('[barrier]\nintegrand = "-delta*k_c**2/(k_c**2 - (delta + x_r)**2)"\n',
                              "[barrier] integrand"),
    "lower_above_upper": ('[constraints]\nlower = ["-0.3", "t/100"]\nupper = ["0.5", "0.3"]\n',
                          "[constraints] lower[1]"),
    "one_link": ('[plant]\nmasses = [1.0]\nlengths = [0.3]\n', "[plant] masses has 1 links; an arm needs n >= 2"),
    "zero_length": ('[plant]\nmasses = [1.0, 1.0]\nlengths = [0.3, 0.0]\n', "[plant] lengths[1] must be finite and > 0"),
    "masses_vs_lengths": ('[plant]\nmasses = [1.0, 1.0, 1.0]\nlengths = [0.3, 0.3]\n',
                          "[plant] lengths has 2 entries, masses has 3"),
    "gains_vs_arm": (PLANT3, "[gains] kappa1 has 2 entries, the task space has m = 3 axes"),
    # found by a hostile-input review: each was a hang, a traceback or a silent acceptance before
    "power_tower": ('[constraints]\nlower = ["-0.3", "-0.3"]\nupper = ["0.3", "9**9**9**9"]\n',
                    "raises to a constant power"),
    "complex_bound": ('[constraints]\nlower = ["-0.3", "-0.3"]\nupper = ["0.3", "sqrt(-1) + 0.3"]\n',
                      "are not real"),
    "bounded_barrier": ('[barrier]\nintegrand = "delta/sqrt(k_c**2 - (delta + x_r)**2)"\n', "[barrier] integrand"),
    "huge_taylor_order": ("[controller]\nblf_order = 100000\n", "[controller] blf_order must be an integer in [2, 32]"),
    "huge_integer": ("[gains]\np_c = " + "1" + "0" * 400 + "\n", "[gains] p_c is too large for a float"),
    "q_c_half": ("[gains]\nq_c = 0.5\n", "[gains] q_c must be > 1/2"),
    "bool_gravity": ("[plant]\ngravity = true\n", "[plant] gravity must be a number"),
    "string_mass": ('[plant]\nmasses = ["1.5", 1.0]\n', "[plant] masses must be a list of numbers"),
    "nested_lengths": ("[plant]\nlengths = [[0.3, 0.3]]\n", "[plant] lengths must be a list of numbers"),
    "iblf_bound_string": ('[controller]\niblf_bound = "12"\n', "[controller] iblf_bound must be"),
    "deep_nesting": ("[plant]\nmasses = " + "[" * 5000 + "1" + "]" * 5000 + "\n", "nests tables or arrays too deeply"),
    "too_many_samples": ("[sim]\ndt = 1e-12\n", "[sim] t_final / dt"),
}
COMMANDS = {
    "simulate": ["simulate", "--controller", "fxt"],
    "export-c": ["export-c", "--controller", "fxt"],
    "reproduce": ["reproduce", "--t-final", "0.1", "--no-variants", "--quiet"],
    "tmax": ["tmax"],
    "verify": ["verify", "--only", "design", "--samples", "100"],
}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", BAD)
def test_bad_scenario_refused_before_any_work(case, command, tmp_path, capsys):
    text, want = BAD[case]
    cfg = tmp_path / f"{case}.toml"
    cfg.write_text(text)
    out = tmp_path / "out"
    args = [*COMMANDS[command], "--config", str(cfg)]
    args += ["--json", str(out / "t.json"), "--report", str(out / "t.md")] if command == "tmax" else \
        ["--report", str(out / "d.md")] if command == "verify" else ["--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert want in err and str(cfg) in err, err
    assert "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())  # nothing written, not even a partial file
