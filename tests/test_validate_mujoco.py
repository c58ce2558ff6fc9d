"""``fxtsym validate --plant mujoco`` (issue 19 item 6): the exported C controller on MuJoCo vs ``fxtsym simulate``.

The UR5 example (``examples/ur5_joint_space.toml``, 6 joints, ``fxt``) for 5 s: the C library exported and built
once per module (about 17 s of gcc), the loop run through the CLI entry :func:`fxtsym.cli.main`. The two runs
integrate the same ODE, ``M(q) ddq + C(q, dq) dq + G(q) = tau + tau_e``, by the same classical RK4 (one step per
1 ms sample, ``--n-sub 1`` on both sides), with the same torque held over each sample; MuJoCo's terms and
fxtsym's (adam) agree to about 1e-15. What they may differ by, and the tolerances (each measured first, on
this machine, with gcc -O2 for the library and fxtsym's loop uncompiled, ``--no-compile``):

* the plants alone: ``mj_fullM`` vs fxtsym's ``M`` measured 2.4e-15, ``qfrc_bias`` vs ``C dq + G`` 1.4e-14 N m
  (max |M| 3.3, max |bias| 38 N m: both are rounding, a few ulps); one sample of fxtsym's plant from each of
  MuJoCo's 5000 states with MuJoCo's torque: 2.2e-16 rad, 8.7e-17 rad/s. Tolerances 1e-12 (M), 1e-11 N m
  (bias), 1e-12 rad and 1e-10 rad/s (one sample): 400 to 1000 times the measured values, still four orders
  below what the planted errors below produce.
* the closed loops until 3 s (the human torque is zero there): max |q_mujoco - q_fxtsym| measured 2.5e-14
  rad, rounding carried through 3000 samples of a stable loop, and max |tau_mujoco - tau_fxtsym| 1.3e-12 N m
  (|tau| up to 36 N m). Tolerances 1e-10 rad and 1e-8 N m (about 1000 times: another compiler's libm or
  fxtsym's compiled loop round differently; the planted errors below give 1e-3 rad and more).
* after 3 s the references part, and this is not the plant: the scenario's torque switches on by a Heaviside
  exactly at t = 3 s (Heaviside(0) = 1/2). fxtsym simulate's RK4 samples it at its stage times (1/2 of the
  jump at the last stage of [2.999, 3] and the first of [3, 3.001]); the C library advances (eq10) with the
  torque measured at the samples and held (0 over [2.999, 3), jump/2 over [3, 3.001)). The impulses into x_r
  differ by |jump| dt / 2, so x_r of the two part by the impulse response of (eq10): predicted from the gains
  alone (k_m = 2, k_b = 20, k_k = 100; jumps 2, -3, 1.5 N m on joints 1-3) 3.22e-5, 4.84e-5, 2.42e-5 rad,
  measured the same to 3 digits (asserted within 3 %), and 0 (< 1e-12) on the wrists, which the human does not
  push. The joints track their own x_r: max |q_mujoco - q_fxtsym| measured 3.5e-5 rad (shoulder lift; 4.5e-5
  after a later change of the law's model terms, 0.72 and 0.94 times the largest x_r gap). Tolerance: twice the
  largest predicted x_r gap, 9.7e-5 rad (a tracking loop passes its reference's difference on, it does not
  double it); the difference is the one the reference makes, not a plant error.

The planted errors prove that the comparison can fail: MuJoCo's upper arm 20 % heavier (mass and inertia)
gives max |dM| 0.18, a one-sample difference of 1.7e-3 rad/s and 8.9e-3 rad on the joints before 3 s; a joint
damping of 0.1 N m s/rad, which M and the bias do not see (both unchanged to 1e-14), gives 6.3e-4 rad/s in one
sample and 1e-3 rad on the joints. Bad input is refused with exit 2 and one line, before any file is written.
"""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("adam")

from fxtsym import config  # noqa: E402
from fxtsym.cli import main  # noqa: E402
from fxtsym.codegen import compiler_available  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
UR5 = ROOT / "examples" / "ur5_joint_space.toml"
T_FINAL = 5.0

needs_build = pytest.mark.skipif(not compiler_available() or shutil.which("make") is None,
                                 reason="no C compiler or no make: the C library cannot be built")


@pytest.fixture(scope="module")
def validated(tmp_path_factory):
    """One ``fxtsym validate`` run of the UR5 example (the C build included): ``(out dir, report, exit code)``."""
    if not compiler_available() or shutil.which("make") is None:
        pytest.skip("no C compiler or no make")
    out = tmp_path_factory.mktemp("validate")
    code = main(["validate", "--plant", "mujoco", "--controller", "fxt", "--config", str(UR5), "--out", str(out),
                 "--t-final", str(T_FINAL), "--no-compile"])
    report = json.loads((out / "validate-fxt.json").read_text()) if (out / "validate-fxt.json").is_file() else None
    return out, report, code


@needs_build
def test_the_command_writes_its_report_set(validated):
    out, rep, code = validated
    assert code == 0
    for f in ("validate-fxt.json", "validate-fxt.md", "validate-fxt.npz", "validate-fxt.manifest.json",
              "c/libfxtsym_fxt.so", "c/fxtsym_fxt.h", "c/export.manifest.json"):
        assert (out / f).is_file(), f
    from fxtsym._io import check_manifest

    assert check_manifest(out, "validate-fxt") == []
    assert rep["status"] == {"samples": 5000, "completed": True, "first_failure": None}
    assert rep["joint_order_matches"] and rep["joints"] == rep["mujoco_joints"]
    assert rep["mujoco_timestep"] == pytest.approx(1e-3) and rep["n_sub"] == rep["substeps"] == 1
    with np.load(out / "validate-fxt.npz") as z:
        assert z["q_mujoco"].shape == z["q_fxtsym"].shape == (5001, 6)
        assert (z["status"] == 0).all()
    assert "| shoulder_lift_joint |" in (out / "validate-fxt.md").read_text()


@needs_build
def test_the_plants_agree_before_the_loop(validated):
    """M (mj_fullM) and the bias (qfrc_bias) against fxtsym's model; one sample of each plant from MuJoCo's states."""
    _, rep, _ = validated
    a, d = rep["model_agreement"], rep["one_sample_defect"]
    assert a["configurations"] >= 5 and a["max_abs_M"] > 1 and a["max_abs_bias"] > 10  # not a trivial comparison
    assert a["max_abs_M_diff"] < 1e-12
    assert a["max_abs_bias_diff"] < 1e-11
    assert d["samples"] == 5000 and d["max_abs_q"] < 1e-12 and d["max_abs_dq"] < 1e-10
    assert rep["force_diff_max"] == 0.0  # the library's tau_e(t_k) is fxtsym's human_force
    assert rep["comparison"]["constraints"]["bounds_diff_max"] < 1e-14
    assert rep["tau_eval_diff"] == 0.0


def _predicted_reference_gap(scenario) -> tuple:
    """``(rate gap, peak |x_r - x_r'|)`` per joint from the Heaviside jump at 3 s: an impulse ``|jump| dt / 2``
    into (eq10), ``k_m de' + k_b de + k_k e = f``: the rate jumps by ``|jump| dt / (2 k_m)``, the position follows
    the impulse response (underdamped here: zeta = 0.71)."""
    from fxtsym.models.admittance import human_force

    dt, adm = scenario.sim.dt, scenario.admittance
    jump = np.abs(human_force([3.0 + dt], adm)[0] - human_force([3.0 - dt], adm)[0])[:scenario.m]
    km, kb, kk = (np.asarray(v, dtype=float)[:scenario.m] for v in (adm.km, adm.kb, adm.kk))
    wn, zeta = np.sqrt(kk / km), kb / (2 * np.sqrt(kk * km))
    wd = wn * np.sqrt(1 - zeta ** 2)
    ts = np.arctan(wd / (zeta * wn)) / wd
    dv = jump * dt / (2 * km)
    return dv, dv / wd * np.exp(-zeta * wn * ts) * np.sin(wd * ts)


@needs_build
def test_the_trajectories_agree_as_far_as_the_physics_allows(validated):
    """Rounding until the references part at the first sample after 3 s; after it the predicted reference gap."""
    _, rep, _ = validated
    c = rep["comparison"]
    assert c["references_part_t"] == 3.0  # dx_r first (fxtsym's last stage of [2.999, 3] sees the jump), x_r after
    assert c["q_diff_max_before_part"] < 1e-10
    rate, gap = _predicted_reference_gap(config.load(UR5))
    assert gap[:3] == pytest.approx([3.22e-5, 4.84e-5, 2.42e-5], rel=0.01)
    assert np.asarray(c["dx_r_diff_max"][:3]) == pytest.approx(rate[:3], rel=0.02)  # 5e-4, 7.5e-4, 3.75e-4 rad/s
    assert np.asarray(c["x_r_diff_max"][:3]) == pytest.approx(gap[:3], rel=0.03)
    assert max(c["x_r_diff_max"][3:]) < 1e-12
    assert c["q_diff_max_all"] < 2 * gap.max()  # measured 3.5e-5 and 4.5e-5 (two versions of the law) < 9.7e-5
    assert max(c["q_diff_rms"]) < 2e-5
    for key in ("rmse_x_r", "rmse_x_d"):
        assert np.asarray(c[key]["mujoco"]) == pytest.approx(c[key]["fxtsym"], abs=1e-5)
    assert c["tau_diff_max_before_part"] < 1e-8  # measured 1.3e-12 N m (|tau| up to 36 N m)
    # after the split the gains turn the x_r gap into torque: max |tau| measured 0.1 % and 0.3 % apart
    assert np.asarray(c["max_abs_tau"]["mujoco"]) == pytest.approx(c["max_abs_tau"]["fxtsym"], rel=1e-2)


@needs_build
def test_the_constraints_held_in_mujoco(validated):
    _, rep, _ = validated
    k = rep["comparison"]["constraints"]
    assert k["held_mujoco"] and k["first_violation_t"] is None and k["min_margin_mujoco"] > 0.1
    assert k["held_fxtsym"]


@needs_build
@pytest.mark.parametrize("error", ["heavier upper arm", "joint damping"])
def test_a_planted_plant_error_is_seen(validated, error):
    """The same built library on a wrong MuJoCo arm: the comparison must fail by orders of magnitude."""
    import mujoco

    from fxtsym.validate import validate_mujoco

    out, rep, _ = validated

    def heavier(m):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "upper_arm_link")
        m.body_mass[b] *= 1.2
        m.body_inertia[b] *= 1.2

    def damped(m):
        m.dof_damping[:] = 0.1

    v = validate_mujoco(config.load(UR5), "fxt", out / "c", t_final=T_FINAL, build=False, compile=False,
                        edit_model=heavier if error.startswith("heavier") else damped)
    r = v.report
    c, a, d = r["comparison"], r["model_agreement"], r["one_sample_defect"]
    assert d["max_abs_dq"] > 1e-4  # measured 1.7e-3 (heavier), 6.3e-4 (damping) against 8.7e-17
    assert c["q_diff_max_before_part"] > 1e-4  # measured 8.9e-3, 1.0e-3 against 2.5e-14
    assert c["q_diff_max_all"] > 10 * rep["comparison"]["q_diff_max_all"]
    if error.startswith("heavier"):
        assert a["max_abs_M_diff"] > 0.1 and a["max_abs_bias_diff"] > 1.0  # measured 0.18, 3.0
    else:  # damping is a passive force: neither M nor the bias shows it, the one-sample comparison does
        assert a["max_abs_M_diff"] < 1e-12 and a["max_abs_bias_diff"] < 1e-11


def test_a_planar_scenario_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["validate", "--plant", "mujoco", "--controller", "fxt", "--config",
                 str(ROOT / "examples" / "three_link.toml"), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "needs a URDF robot" in err and "planar 3-link arm" in err
    assert not out.exists()


@pytest.mark.parametrize("argv, words", [
    (["--t-final", "0.0015"], "positive multiple of [sim] dt"),
    (["--t-final", "-1"], "--t-final must be > 0"),
    (["--n-sub", "0"], "--n-sub must be an integer >= 1"),
])
def test_bad_numbers_are_refused(tmp_path, capsys, argv, words):
    out = tmp_path / "out"
    code = main(["validate", "--plant", "mujoco", "--controller", "fxt", "--config", str(UR5), "--out", str(out),
                 *argv])
    err = capsys.readouterr().err
    assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_an_unwritable_out_and_a_missing_compiler_are_refused(tmp_path, capsys, monkeypatch):
    f = tmp_path / "a_file"
    f.write_text("")
    assert main(["validate", "--plant", "mujoco", "--controller", "fxt", "--config", str(UR5), "--out", str(f),
                 "--t-final", "1"]) == 2
    assert "is not a directory" in capsys.readouterr().err
    monkeypatch.setenv("CC", "no-such-compiler-fxtsym")
    out = tmp_path / "out"
    assert main(["validate", "--plant", "mujoco", "--controller", "fxt", "--config", str(UR5), "--out", str(out),
                 "--t-final", "1"]) == 2
    assert "no-such-compiler-fxtsym" in capsys.readouterr().err and not out.exists()


def test_missing_mujoco_names_the_extra(monkeypatch):
    from fxtsym.validate import check_request

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    problems = check_request(config.load(UR5), "fxt", t_final=1.0)
    assert any("pip install 'fxtsym[robots]'" in p for p in problems)


def test_the_mujoco_urdf_has_no_meshes_and_the_compiler_options():
    import xml.etree.ElementTree as ET

    from fxtsym.models.urdf import UrdfArm
    from fxtsym.validate import STRIPPED, mujoco_urdf

    root = ET.fromstring(mujoco_urdf(UrdfArm.from_plant(config.load(UR5).plant)))
    assert not [e for e in root.iter() if e.tag in STRIPPED or e.tag == "mesh"]
    comp = root.find("mujoco/compiler")
    assert comp.get("balanceinertia") == "false" and comp.get("inertiafromgeom") == "false"
    assert comp.get("fusestatic") == "false"
    assert all(link.find("inertial") is not None for link in root.findall("link") if link.get("name") in
               ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_3_link"))  # inertials kept
