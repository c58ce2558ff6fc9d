"""A 6-DoF URDF arm through every command (issue 19, item 5): ``examples/ur5_joint_space.toml``.

The UR5 of example-robot-data, read by adam, controlled in joint space inside time-varying bounds that stay
0.1 rad inside its URDF limits: ``verify --only design``, ``simulate`` for fxt and fxt-nn, ``tmax`` (a certified,
finite ``T_max``), ``design`` to the URDF's effort limits, ``export-c --build`` (the C library against the
``casadi.Function``) and a Monte Carlo campaign over the link masses (+-20 %). The runs are short (the
commands are the same as for the full horizon; what is asserted is what can fail: the constraints, the
certification, the C library's agreement, the perturbed arm being really perturbed).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fxtsym import codegen, config
from fxtsym.cli import main

ROOT = Path(__file__).resolve().parents[1]
UR5 = ROOT / "examples" / "ur5_joint_space.toml"


def _short(tmp_path: Path, t_final: float) -> Path:
    """The example with a shorter ``[sim] t_final`` and a tenth of the bound's cells (400: looser, still certified;
    its URDF is a robot name: the copy needs no neighbours)."""
    text = UR5.read_text().replace("t_final = 10.0", f"t_final = {t_final}")
    text = text.replace('workspace = "box"', 'workspace = "box"\nmax_cells = 400')
    assert f"t_final = {t_final}" in text and "max_cells = 400" in text
    out = tmp_path / "ur5.toml"
    out.write_text(text)
    return out


def test_ur5_example_is_a_six_joint_urdf_plant_in_joint_space():
    sc = config.load(UR5)
    assert sc.plant.kind == "urdf" and sc.n == sc.m == 6 and sc.constraints.asymmetric
    lo, hi = sc.plant.joint_limits()
    assert lo[2] == pytest.approx(-math.pi) and hi[0] == pytest.approx(2 * math.pi)  # the URDF's, read
    assert sc.plant.efforts() == (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)


def test_verify_design_claims_pass_for_the_ur5(tmp_path):
    js = tmp_path / "d.json"
    assert main(["verify", "--config", str(UR5), "--only", "design", "--samples", "400", "--quiet",
                 "--report", str(tmp_path / "d.md"), "--json", str(js)]) == 0
    rows = json.loads(js.read_text())["design"]
    assert len(rows) == 12 and all(r["status"] == "pass" for r in rows), [(r["id"], r["status"]) for r in rows]


@pytest.mark.parametrize("ctrl", ["fxt", "fxt-nn"])
def test_simulate_keeps_every_joint_inside_its_bounds(ctrl, tmp_path):
    assert main(["simulate", "--controller", ctrl, "--config", str(UR5), "--t-final", "1",
                 "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / f"{ctrl}.json").read_text())
    assert len(s["rmse"]) == 6 and s["min_margin"] > 0 and not s["left_constraints"]
    # the reference moves every joint by 0.2 rad: a loop that tracks it has an error far below that
    assert max(s["rmse"]) < 0.05, s["rmse"]


def test_tmax_certifies_a_finite_bound_for_the_ur5(tmp_path):
    """With a tenth of the example's cells (400 instead of 4000: the bound is looser, still certified)."""
    cfg = _short(tmp_path, 10.0)
    assert main(["tmax", "--config", str(cfg), "--json", str(tmp_path / "t.json"),
                 "--report", str(tmp_path / "t.md")]) == 0
    d = json.loads((tmp_path / "t.json").read_text())
    lm = d["lambda_max_Mx"]
    assert d["certified"] and lm["status"] == "certified"
    # the certified bound is above every sampled lambda_max(M) (M_x = M in joint space) and finite
    assert math.isfinite(lm["value"]) and lm["value"] >= lm["sampled"] > 0
    assert math.isfinite(_find(d, "T_max"))


def _find(d, key):
    if isinstance(d, dict):
        if key in d and isinstance(d[key], (int, float)):
            return d[key]
        for v in d.values():
            r = _find(v, key)
            if r is not None:
                return r
    return None


def test_design_meets_the_urdf_effort_limits(tmp_path):
    out = tmp_path / "design"
    rc = main(["design", "--t-max", "10", "--u-max", "urdf", "--controller", "fxt", "--pareto", "0", "--quiet",
               "--config", str(_short(tmp_path, 2.0)), "--out", str(out)])
    d = json.loads((out / "design.json").read_text())
    assert d["u_limits"] == [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    per_axis = d["loop"]["max_abs_u_per_axis"]
    assert rc == 0 and d["verdict"] == "feasible", d["binding"]
    assert all(u <= U for u, U in zip(per_axis, d["u_limits"]))
    assert config.load(out / "designed.toml").plant == config.load(UR5).plant  # the robot is written back


def test_export_c_equals_the_casadi_function(tmp_path):
    if not codegen.compiler_available():
        pytest.skip("no C compiler")
    from fxtsym.laws.controllers import build_controller

    sc = config.load(UR5)
    assert main(["export-c", "--controller", "fxt", "--config", str(UR5), "--out", str(tmp_path / "exp"),
                 "--build"]) == 0
    assert (tmp_path / "exp" / "libfxtsym_fxt.so").is_file()
    ctrl = build_controller("fxt", sc)
    ext = codegen.external_controller("fxt", sc, tmp_path / "ext", controller=ctrl)
    rng = np.random.default_rng(19)
    x0 = ctrl.initial_state()
    for _ in range(10):
        args = dict(t=rng.uniform(0, 5), q=x0[:6] + rng.normal(0, 0.02, 6), dq=rng.normal(0, 0.2, 6),
                    fe=rng.normal(0, 1, 6), xa=x0[12:24] + rng.normal(0, 0.01, 12), W=np.zeros(ctrl.n_W))
        a, b = ctrl.step(**args), ext(**args)
        for k in ("tau", "dxa", "lower", "upper"):
            va, vb = np.asarray(a[k]).ravel(), np.asarray(b[k]).ravel()
            assert np.all(np.isfinite(va)) and np.allclose(va, vb, rtol=1e-12, atol=1e-12 * (1 + np.abs(va).max()))


def test_campaign_over_link_masses_perturbs_the_arm(tmp_path):
    """+-20 % link masses: every run stays inside the bounds, and the runs differ (the scales reach the plant)."""
    spec = tmp_path / "mc.toml"
    spec.write_text(f'''[campaign]
name = "ur5_mc"
base = "{UR5}"
controllers = ["fxt"]
seed = 19
seeds = 3

[run]
t_final = 1.0
rmse_t0 = 0.5
lyapunov = false

[montecarlo]
"perturbation.mass_scale" = {{ uniform = [0.8, 1.2], size = 6 }}
''')
    assert main(["campaign", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    runs = [json.loads(ln) for ln in (tmp_path / "out" / "runs.jsonl").read_text().splitlines()]
    assert len(runs) == 3 and all(r["status"] == "ok" and r["min_margin"] > 0 for r in runs)
    scales = [r["params"]["perturbation.mass_scale"] for r in runs]
    assert all(len(s) == 6 and all(0.8 <= v <= 1.2 for v in s) for s in scales)
    assert len({round(r["max_abs_u"], 9) for r in runs}) == 3  # a different true arm, a different torque
