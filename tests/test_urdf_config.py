"""A URDF plant's bad input is refused before any long work, with one clear message (issue 19, "Bad input").

Each case is a scenario file written in ``tmp_path`` (the UR5 example's text, or a small 2-link revolute
arm written inline next to it) and read by :func:`fxtsym.config.load`: exactly one problem, naming the
scenario file, the element (the TOML key, the joint or link, and the URDF file where the problem is in
it) and the reason. A few cases also go through the command line in a subprocess: exit code 2, the
message on stderr, no traceback, no output written, back within seconds.
"""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from fxtsym.config import ConfigError, load
from fxtsym.config._urdf import _erd_root

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ur5_joint_space.toml"
UR5 = EXAMPLE.read_text()
#: the file ``urdf = "ur5"`` names (every UR5 message names it)
UR5_FILE = "ur5_robot.urdf"
#: seconds a refusal may take (it is the XML and the TOML only; a run takes several seconds more)
QUICK = 10.0

needs_erd = pytest.mark.skipif(_erd_root() is None, reason="example-robot-data (the UR5 URDF) is not installed")


# --- small URDFs, written inline --------------------------------------------------------------------

def link(name: str, mass: float = 1.0) -> str:
    return (f'<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')


def joint(name: str, typ: str, parent: str, child: str, limit: str | None = '<limit lower="-2" upper="2" '
          'effort="10" velocity="2"/>', extra: str = "") -> str:
    return (f'<joint name="{name}" type="{typ}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{limit or ""}{extra}</joint>')


def robot(*elements: str) -> str:
    return '<?xml version="1.0"?>\n<robot name="two">' + "".join(elements) + "</robot>\n"


def two_link(j2_type: str = "revolute", j2_limit="default", j2_extra: str = "", more: tuple = ()) -> str:
    """base -j1-> l1 -j2-> l2 -fixed-> tip: a 2-link revolute arm with inertials."""
    lim = {} if j2_limit == "default" else {"limit": j2_limit}
    return robot(link("base"), link("l1"), link("l2"), link("tip", 0.1), *more,
                 joint("j1", "revolute", "base", "l1"), joint("j2", j2_type, "l1", "l2", extra=j2_extra, **lim),
                 joint("jt", "fixed", "l2", "tip", limit=None))


TWO = two_link()


def two_toml(urdf: str = "two.urdf", joints: str = '["j1", "j2"]', tip: str = "tip", plant: str = "",
             lower: str = '["-1", "-1"]', upper: str = '["1", "1"]', x_d: str = '["0.2*sin(t)", "0.1"]',
             q0: str = "[0.0, 0.0]") -> str:
    """A valid joint-space scenario of :data:`TWO` (constraints +-1 rad inside the +-2 rad limits - 0.1)."""
    return textwrap.dedent(f"""\
        [plant]
        urdf = "{urdf}"
        joints = {joints}
        tip = "{tip}"
        limit_margin = 0.1
        {plant}

        [gains]
        theta1 = [10.0, 10.0]
        theta2 = [0.01, 0.01]
        kappa1 = [5.0, 5.0]
        k1 = [5.0, 5.0]
        k2 = [20.0, 20.0]
        k3 = [40.0, 40.0]

        [admittance]
        km = [2.0, 2.0]
        kb = [20.0, 20.0]
        kk = [100.0, 100.0]
        fe = ["0", "0"]

        [constraints]
        lower = {lower}
        upper = {upper}

        [trajectory]
        x_d = {x_d}

        [sim]
        t_final = 0.2
        dt = 0.001
        q0 = {q0}
        dq0 = [0.0, 0.0]

        [bounds]
        eps_bar = [0.1, 0.1]
        workspace = "box"
        """)


def ur5(old: str, new: str) -> str:
    """The UR5 example with one text replaced (which must be there)."""
    assert old in UR5, old
    return UR5.replace(old, new, 1)


def write(tmp_path: Path, name: str, toml: str, files: dict | None = None) -> Path:
    for fn, text in (files or {}).items():
        (tmp_path / fn).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / fn).write_text(text)
    path = tmp_path / f"{name}.toml"
    path.write_text(toml)
    return path


def refusal(path: Path) -> list:
    """The problems ``load(path)`` raises (it must raise, and quickly)."""
    t0 = time.perf_counter()
    with pytest.raises(ConfigError) as info:
        load(path)
    assert time.perf_counter() - t0 < QUICK
    return info.value.problems


# --- the cases: (scenario text, files beside it, what the one message must contain) -----------------
# "{dir}" in a wanted text is the scenario's directory (the absolute path the message names)

LOOP = robot(link("base"), link("l1"), link("l2"), link("tip", 0.1), joint("j1", "revolute", "base", "l1"),
             joint("j2", "revolute", "l1", "l2"), joint("j3", "revolute", "base", "l2"),
             joint("jt", "fixed", "l2", "tip", limit=None))
FLOATING = robot(link("world"), link("base"), link("l1"), link("l2"), link("tip", 0.1),
                 '<joint name="free" type="floating"><parent link="world"/><child link="base"/></joint>',
                 joint("j1", "revolute", "base", "l1"), joint("j2", "revolute", "l1", "l2"),
                 joint("jt", "fixed", "l2", "tip", limit=None))
THREE = robot(link("base"), link("l1"), link("l2"), link("l3"), link("tip", 0.1),
              joint("j1", "revolute", "base", "l1"), joint("j2", "revolute", "l1", "l2"),
              joint("j3", "revolute", "l2", "l3"), joint("jt", "fixed", "l3", "tip", limit=None))

CASES = {
    # the file
    "missing_urdf_file": (two_toml("nothere.urdf"), {},
                          ["[plant] urdf", "{dir}/nothere.urdf", "does not exist"]),
    "urdf_is_a_directory": (two_toml("."), {}, ["[plant] urdf", "{dir}", "is not a file"]),
    "urdf_not_xml": (two_toml("bad.urdf"), {"bad.urdf": "this is not <xml"},
                     ["[plant] urdf", "{dir}/bad.urdf", "not a readable URDF file"]),
    "urdf_root_not_robot": (two_toml("sdf.urdf"), {"sdf.urdf": '<?xml version="1.0"?><sdf><model/></sdf>'},
                            ["[plant] urdf", "{dir}/sdf.urdf", "<sdf>", "not <robot>"]),
    # the joints and the tip
    "joint_not_in_urdf": (ur5('"elbow_joint"', '"elbow_jointX"'), {},
                          ["[plant] joints", UR5_FILE, "'elbow_jointX'", "has no joint"]),
    "tip_not_in_urdf": (ur5('tip = "tool0"', 'tip = "tool9"'), {},
                        ["[plant] tip", UR5_FILE, "'tool9'", "has no link"]),
    "joint_not_moving_the_tip": (two_toml(tip="l1"), {"two.urdf": TWO},
                                 ["[plant] joints", "'j2'", "does not move the tip 'l1'"]),
    "no_joints": (two_toml(joints="[]"), {"two.urdf": TWO},
                  ["[plant] joints", "{dir}/two.urdf", "name the controlled joints", "'j1'"]),
    "joint_listed_twice": (two_toml(joints='["j1", "j1"]'), {"two.urdf": TWO},
                           ["[plant] joints", "'j1'", "listed twice"]),
    "joints_out_of_order": (two_toml(joints='["j2", "j1"]'), {"two.urdf": TWO},
                            ["[plant] joints", "from the base to the tip", "['j1', 'j2']"]),
    "ur5_joints_out_of_order": (ur5('"shoulder_pan_joint", "shoulder_lift_joint"',
                                    '"shoulder_lift_joint", "shoulder_pan_joint"'), {},
                                ["[plant] joints", "from the base to the tip", "['shoulder_pan_joint', "]),
    "mimic_joint_controlled": (two_toml("mimic.urdf"), {"mimic.urdf": two_link(j2_extra='<mimic joint="j1"/>')},
                               ["[plant] joints", "{dir}/mimic.urdf", "'j2'", "<mimic>"]),
    "prismatic_joint_controlled": (two_toml("pris.urdf"), {"pris.urdf": two_link("prismatic")},
                                   ["[plant] joints", "{dir}/pris.urdf", "'j2'", "prismatic"]),
    "fixed_joint_controlled": (two_toml("fx.urdf"), {"fx.urdf": two_link("fixed", j2_limit=None)},
                               ["[plant] joints", "{dir}/fx.urdf", "'j2'", "'fixed'"]),
    # the tree
    "floating_base": (two_toml("float.urdf"), {"float.urdf": FLOATING},
                      ["[plant] urdf", "{dir}/float.urdf", "'free'", "floating base"]),
    "closed_loop": (two_toml("loop.urdf"), {"loop.urdf": LOOP},
                    ["[plant] urdf", "{dir}/loop.urdf", "'l2'", "two parent joints", "closed loop"]),
    # [plant] fixed
    "fixed_unknown_joint": (ur5("limit_margin = 0.1", "limit_margin = 0.1\nfixed = {nojoint = 0.1}"), {},
                            ["[plant] fixed", UR5_FILE, "'nojoint'", "no moving joint"]),
    "fixed_names_a_fixed_joint": (two_toml(plant="fixed = {jt = 0.1}"), {"two.urdf": TWO},
                                  ["[plant] fixed", "{dir}/two.urdf", "'jt'", "no moving joint"]),
    "fixed_outside_limits": (two_toml("three.urdf", plant="fixed = {j3 = 2.5}"), {"three.urdf": THREE},
                             ["[plant] fixed", "j3 = 2.5", "outside its URDF limits [-2.0, 2.0]"]),
    "ur5_fixed_outside_limits": (ur5('"wrist_2_joint", "wrist_3_joint"]', '"wrist_2_joint"]')
                                 .replace("limit_margin = 0.1", "limit_margin = 0.1\nfixed = {wrist_3_joint = 7.0}"),
                                 {},
                                 ["[plant] fixed", "wrist_3_joint = 7.0", "outside its URDF limits"]),
    "fixed_not_a_number": (two_toml("three.urdf", plant='fixed = {j3 = "a"}'), {"three.urdf": THREE},
                           ["[plant] fixed", "must map joint names to numbers", "'j3'"]),
    "fixed_also_controlled": (two_toml(plant="fixed = {j1 = 0.1}"), {"two.urdf": TWO},
                              ["[plant] fixed", "'j1'", "both controlled and fixed"]),
    # limits that make the reference infeasible
    "reference_outside_constraints": (ur5('"1.5 + 0.2*sin(0.5*t)"', '"2.5 + 0.2*sin(0.5*t)"'), {},
                                      ["[trajectory] x_d[2]", "(elbow_joint)", "outside the constraints",
                                       "infeasible"]),
    "two_reference_outside_constraints": (two_toml(x_d='["0.2*sin(t)", "1.5"]'), {"two.urdf": TWO},
                                          ["[trajectory] x_d[1]", "(j2)", "outside the constraints (-1, 1)"]),
    "constraints_outside_urdf_limits": (ur5('"1.0 + 0.05*cos(0.2*t)"', '"-3.1 + 0.05*cos(0.2*t)"'), {},
                                        ["[constraints] axis 2", "(elbow_joint)", "lower bound",
                                         "below the URDF limit -3.14159", "limit_margin 0.1"]),
    "constraints_inside_limits_not_margin": (two_toml(upper='["1", "1.95"]'), {"two.urdf": TWO},
                                             ["[constraints] axis 1", "(j2)", "upper bound 1.95",
                                              "above the URDF limit 2 - [plant] limit_margin 0.1"]),
    "q0_outside_urdf_limits": (ur5("q0 = [0.0, -1.2, 1.5,", "q0 = [0.0, -1.2, 3.5,"), {},
                               ["[sim] q0[2]", "(elbow_joint)", "3.5", "outside the URDF limits"]),
    # URDF keys on a planar plant
    "joints_on_planar_plant": ('[plant]\nmasses = [1.0, 1.0]\nlengths = [0.3, 0.3]\njoints = ["j1", "j2"]\n', {},
                               ["[plant] joints is a URDF key", "set [plant] urdf"]),
    "tip_on_planar_plant": ('[plant]\ntip = "tool0"\n', {}, ["[plant] tip is a URDF key"]),
    "fixed_on_planar_plant": ('[plant]\nfixed = {j1 = 0.1}\n', {}, ["[plant] fixed is a URDF key"]),
}
UR5_CASES = {k for k, (text, _, _) in CASES.items() if 'urdf = "ur5"' in text}


def _params(cases):
    return [pytest.param(k, marks=needs_erd) if k in UR5_CASES else k for k in cases]


@pytest.mark.parametrize("case", _params(CASES))
def test_bad_urdf_scenario_refused_with_one_message_naming_file_element_reason(case, tmp_path):
    text, files, want = CASES[case]
    path = write(tmp_path, case, text, files)
    problems = refusal(path)
    assert len(problems) == 1, f"one mistake, one message; got {len(problems)}:\n" + "\n".join(problems)
    msg = problems[0]
    assert msg.startswith(f"{path}: "), msg  # the scenario file first
    for w in want:
        assert w.replace("{dir}", str(tmp_path)) in msg, f"{w!r} missing from: {msg}"
    assert "Traceback" not in msg


def test_the_example_and_the_two_link_arm_are_accepted(tmp_path):
    """The cases' starting points are valid: each refusal above is the one change."""
    if _erd_root() is not None:
        path = write(tmp_path, "ur5", UR5)
        assert load(path).plant.joints[2] == "elbow_joint"
    s = load(write(tmp_path, "two", two_toml(), {"two.urdf": TWO}))
    assert s.plant.joints == ("j1", "j2") and s.plant.joint_limits() == ((-2.0, -2.0), (2.0, 2.0))


# --- joints without a position limit ----------------------------------------------------------------

def test_continuous_joint_has_no_position_limit_and_only_the_constraints_bound_it(tmp_path):
    """A ``continuous`` joint: accepted, limits ``(-inf, inf)``, q0 anywhere; ``[constraints]`` still bound it
    (they are the bounds the laws need) and must contain the reference."""
    files = {"cont.urdf": two_link("continuous", j2_limit=None)}
    s = load(write(tmp_path, "cont", two_toml("cont.urdf", upper='["1", "5"]', q0="[0.0, 4.0]"), files))
    lo, hi = s.plant.joint_limits()
    assert (lo[1], hi[1]) == (-math.inf, math.inf) and (lo[0], hi[0]) == (-2.0, 2.0)
    problems = refusal(write(tmp_path, "cont_xd", two_toml("cont.urdf", x_d='["0", "1.5"]'), files))
    assert len(problems) == 1 and "[trajectory] x_d[1] (j2)" in problems[0] and "infeasible" in problems[0]


NO_LIMIT = {
    "revolute_without_limit": two_link(j2_limit=None),
    # URDF: lower and upper default to 0 when <limit> omits them (a joint that cannot move)
    "revolute_limit_without_lower_upper": two_link(j2_limit='<limit effort="10" velocity="2"/>'),
}


@pytest.mark.parametrize("case", NO_LIMIT)
def test_revolute_joint_without_position_limit_refused(case, tmp_path):
    path = write(tmp_path, case, two_toml("nolim.urdf"), {"nolim.urdf": NO_LIMIT[case]})
    problems = refusal(path)
    assert len(problems) == 1, problems
    msg = problems[0]
    for w in (str(path), "[plant] joints", str(tmp_path / "nolim.urdf"), "'j2'", "revolute", "limit"):
        assert w in msg, f"{w!r} missing from: {msg}"


def test_empty_tip_gets_one_message(tmp_path):
    problems = refusal(write(tmp_path, "no_tip", two_toml(tip=""), {"two.urdf": TWO}))
    assert len(problems) == 1, problems
    assert "[plant] tip" in problems[0] and "name the link" in problems[0]


# --- relative paths ----------------------------------------------------------------------------------

def test_relative_urdf_path_is_resolved_against_the_scenario_file(tmp_path, monkeypatch):
    """``urdf = "robots/two.urdf"`` is the scenario's neighbour, whatever the working directory; the same
    relative path under the working directory is not used."""
    scen, elsewhere = tmp_path / "scenario", tmp_path / "elsewhere"
    path = write(scen, "s", two_toml("robots/two.urdf"), {"robots/two.urdf": TWO})
    # a decoy under the working directory: a different (3-joint) robot at the same relative path
    write(elsewhere, "decoy", "", {"robots/two.urdf": THREE})
    monkeypatch.chdir(elsewhere)
    want = str((scen / "robots" / "two.urdf").resolve())
    for ref in (path, Path("../scenario/s.toml"), str(path)):
        s = load(ref)
        assert s.plant.urdf == want
        assert set(s.plant.description().joints) == {"j1", "j2", "jt"}
    # and a relative path that exists only under the working directory is refused, naming the neighbour
    (scen / "robots" / "two.urdf").unlink()
    problems = refusal(path)
    assert len(problems) == 1 and want in problems[0] and "does not exist" in problems[0], problems


def test_robot_name_is_not_taken_as_a_relative_path(tmp_path, monkeypatch):
    """``urdf = "ur5"`` names example-robot-data's robot even with a file ``ur5`` beside the scenario."""
    if _erd_root() is None:
        pytest.skip("example-robot-data is not installed")
    path = write(tmp_path, "s", UR5, {"ur5": THREE})
    monkeypatch.chdir(tmp_path)
    assert load(path).plant.urdf == "ur5"
    assert load(path).plant.description().path.name == UR5_FILE


# --- the command line ----------------------------------------------------------------------------------

CLI = [sys.executable, "-c", "import sys; from fxtsym.cli import main; sys.exit(main(sys.argv[1:]))"]
CLI_CASES = ["missing_urdf_file", "urdf_not_xml", "floating_base", "closed_loop", "prismatic_joint_controlled",
             pytest.param("tip_not_in_urdf", marks=needs_erd),
             pytest.param("reference_outside_constraints", marks=needs_erd)]


def _simulate(path: Path, out: Path, cwd: Path, config: str | None = None):
    t0 = time.perf_counter()
    r = subprocess.run([*CLI, "simulate", "--controller", "fxt", "--config", config or str(path), "--out", str(out)],
                       capture_output=True, text=True, timeout=120, cwd=cwd)
    return r, time.perf_counter() - t0


@pytest.mark.parametrize("case", CLI_CASES)
def test_cli_simulate_refuses_bad_urdf_scenario_quickly(case, tmp_path):
    text, files, want = CASES[case]
    path = write(tmp_path, case, text, files)
    out = tmp_path / "out"
    r, wall = _simulate(path, out, tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr
    assert str(path) in r.stderr, r.stderr
    for w in want:
        assert w.replace("{dir}", str(tmp_path)) in r.stderr, f"{w!r} missing from: {r.stderr}"
    assert r.stderr.count(f"{path}: ") == 1, r.stderr  # one message
    assert not out.exists(), "a refused scenario wrote output"
    assert wall < 30, f"the refusal took {wall:.1f} s"


def test_cli_relative_scenario_and_urdf_paths_from_another_directory(tmp_path):
    """``--config ../scenario/s.toml`` run from another directory: the URDF beside the scenario is the one read
    (the message names its absolute path)."""
    scen, elsewhere = tmp_path / "scenario", tmp_path / "elsewhere"
    elsewhere.mkdir()
    path = write(scen, "s", two_toml("robots/two.urdf", tip="nolink"), {"robots/two.urdf": TWO})
    r, wall = _simulate(path, elsewhere / "out", elsewhere, config="../scenario/s.toml")
    assert r.returncode == 2, r.stderr
    assert str((scen / "robots" / "two.urdf").resolve()) in r.stderr and "'nolink'" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and wall < 30


def test_refusal_comes_before_the_dynamics_library_is_imported(tmp_path):
    """The checks read the XML alone: a bad URDF scenario is refused without importing adam."""
    path = write(tmp_path, "loop", two_toml("loop.urdf"), {"loop.urdf": LOOP})
    code = ("import sys\nfrom fxtsym.config import ConfigError, load\n"
            f"try:\n    load({str(path)!r})\nexcept ConfigError:\n    print('refused', 'adam' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["refused", "False"], (r.stdout, r.stderr)
