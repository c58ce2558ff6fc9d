"""URDF files as the spec allows them, and files that change: what adam reads is what pinocchio reads.

A joint axis that is not a unit vector, a joint or an inertial without ``<origin>``, a moving joint without
``<axis>``, an inertial without ``<inertia>``: the URDF spec gives each a meaning (normalised axis, zero
origin, axis ``1 0 0``, a point mass), pinocchio applies it, and fxtsym's model must agree with pinocchio's to
1e-10. A zero axis or a malformed number is refused naming the file and the element. A file edited within a
process is read again: the in-process caches, the simulator's and the campaign's keys follow the content.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

from fxtsym.config import ConfigError, load
from fxtsym.models.urdf import UrdfArm, export_urdf_model

from test_urdf_config import joint, link, robot, two_link, two_toml, write

pin = pytest.importorskip("pinocchio")


def _oracle(urdf_path, q, dq):
    model = pin.buildModelFromUrdf(str(urdf_path))
    data = model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    G = pin.computeGeneralizedGravity(model, data, q)
    return M, pin.rnea(model, data, q, dq, 0 * q) - G, G


def _compare(path):
    sc = load(path)
    fn = export_urdf_model(UrdfArm.from_plant(sc.plant)).functions["dynamics"]
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(10):
        q, dq = rng.uniform(-1, 1, 2), rng.normal(0, 1, 2)
        M, C, G, _ = (np.asarray(v) for v in fn(q, dq))
        Mp, Cp, Gp = _oracle(sc.plant.description().path, q, dq)
        worst = max(worst, abs(M - Mp).max(), abs(C @ dq - Cp).max(), abs(G.ravel() - Gp).max())
    return worst


@pytest.mark.parametrize("edit", ["non-unit axis", "oblique axis", "no origin", "no axis", "no inertial origin",
                                  "no inertia"])
def test_eq1_of_a_spec_default_urdf_matches_pinocchio(edit, tmp_path):
    text = two_link()
    if edit == "non-unit axis":
        text = text.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 2 0"/>')
    elif edit == "oblique axis":
        text = text.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 1 1"/>')
    elif edit == "no origin":
        text = text.replace('<origin xyz="0 0 0.3"/>', "")
    elif edit == "no axis":
        text = text.replace('<axis xyz="0 1 0"/>', "")
    elif edit == "no inertial origin":
        text = text.replace('<origin xyz="0 0 0.1"/>', "")
    else:
        text = re.sub(r'<inertia [^>]*/>', "", text)
    path = write(tmp_path, "s", two_toml(), {"two.urdf": text})
    assert _compare(path) <= 1e-10


def test_a_non_unit_axis_unnormalised_would_be_wrong(tmp_path):
    """The planted error: adam given the raw axis ``0 2 0`` differs from pinocchio (why fxtsym normalises)."""
    import casadi as ca
    from adam.casadi import KinDynComputations

    text = two_link().replace('<axis xyz="0 1 0"/>', '<axis xyz="0 2 0"/>')
    (tmp_path / "raw.urdf").write_text(text)
    kd = KinDynComputations(str(tmp_path / "raw.urdf"), ["j1", "j2"], gravity=np.array([0, 0, -9.81, 0, 0, 0]))
    q = np.array([0.3, -0.4])
    M = np.asarray(ca.DM(kd.mass_matrix(np.eye(4), q)))[6:, 6:]
    assert abs(M - _oracle(tmp_path / "raw.urdf", q, 0 * q)[0]).max() > 1e-2


@pytest.mark.parametrize("edit, element", [
    (('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), "<axis xyz=...> is the zero vector"),
    (('<origin xyz="0 0 0.3"/>', '<origin xyz="0 0"/>'), "<origin> xyz='0 0' must be 3 finite numbers"),
    (('<origin xyz="0 0 0.3"/>', '<origin xyz="0,0,0.3"/>'), "<origin> xyz='0,0,0.3' must be 3 finite numbers"),
    (('ixx="0.01"', 'ixx="abc"'), "<inertia> ixx='abc' must be 1 finite numbers"),
    (('<mass value="1.0"/>', '<mass value="inf"/>'), "a mass is a number >= 0"),
])
def test_malformed_numbers_are_refused_naming_the_file_and_element(edit, element, tmp_path):
    path = write(tmp_path, "s", two_toml(), {"two.urdf": two_link().replace(*edit)})
    with pytest.raises(ConfigError) as info:
        load(path)
    (msg,) = info.value.problems
    assert "two.urdf" in msg and element in msg, msg


@pytest.mark.parametrize("plant, what", [("gravity = nan", "gravity must be finite"),
                                         ("gravity = -9.81", "gravity must be finite and >= 0"),
                                         ('disturbance = "bogus"', "disturbance must be one of")])
def test_urdf_plant_gravity_and_disturbance_are_checked(plant, what, tmp_path):
    path = write(tmp_path, "s", two_toml(plant=plant), {"two.urdf": two_link()})
    with pytest.raises(ConfigError, match=what):
        load(path)


def test_an_edited_urdf_is_a_new_arm_in_the_same_process(tmp_path):
    """Mass of l2 from 1 to 3 kg: the model, the simulator's structure key and the campaign hash all change."""
    from fxtsym.campaign._spec import spec_from_dict
    from fxtsym.sim._cache import _structure

    path = write(tmp_path, "s", two_toml(), {"two.urdf": two_link()})
    spec = {"campaign": {"name": "c", "base": str(path), "controllers": ["fxt"]}, "run": {"t_final": 0.1}}
    before = load(path)
    M0 = np.asarray(export_urdf_model(UrdfArm.from_plant(before.plant)).functions["dynamics"]([0.2, 0.1], [0, 0])[0])
    s0, h0 = _structure(before), spec_from_dict(spec, root=tmp_path).hash
    urdf = tmp_path / "two.urdf"
    text = urdf.read_text()
    heavier = text.replace('<link name="l2"><inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>',
                           '<link name="l2"><inertial><origin xyz="0 0 0.1"/><mass value="3.0"/>')
    assert heavier != text
    urdf.write_text(heavier + "\n")  # a size change too: the cache key is content, size and time
    after = load(path)
    assert after == before  # the scenario names the same file...
    M1 = np.asarray(export_urdf_model(UrdfArm.from_plant(after.plant)).functions["dynamics"]([0.2, 0.1], [0, 0])[0])
    assert abs(M1 - M0).max() > 0.1  # ...but the arm is the new one
    assert _structure(after) != s0 and spec_from_dict(spec, root=tmp_path).hash != h0


ONE = robot(link("base"), '<link name="l1"><inertial><origin xyz="0.2 0 0"/><mass value="1.0"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>',
            joint("j1", "revolute", "base", "l1"))


def test_a_one_joint_arm_runs_and_its_inertia_is_the_certified_bound(tmp_path):
    """One revolute joint about y with a 1 kg link whose centre of mass is 0.2 m out: M = I_yy + m r^2 = 0.05
    kg m^2 for every q (parallel axes), which the certified lambda_max(M) must enclose within its rtol, and the
    loop runs inside the bounds."""
    from fxtsym import bounds, sim

    toml = (two_toml(joints='["j1"]', tip="l1", lower='["-1"]', upper='["1"]', x_d='["0.2*sin(t)"]', q0="[0.0]")
            .replace("[10.0, 10.0]", "[10.0]").replace("[0.01, 0.01]", "[0.01]").replace("[5.0, 5.0]", "[5.0]")
            .replace("[20.0, 20.0]", "[20.0]").replace("[40.0, 40.0]", "[40.0]").replace("[2.0, 2.0]", "[2.0]")
            .replace("[100.0, 100.0]", "[100.0]").replace('["0", "0"]', '["0"]').replace("[0.1, 0.1]", "[0.1]")
            .replace("dq0 = [0.0, 0.0]", "dq0 = [0.0]"))
    sc = load(write(tmp_path, "one", toml, {"two.urdf": ONE}))
    assert sc.n == sc.m == 1
    r = sim.simulate(sc, "fxt", compile=False)
    s = r.summary()
    assert s["min_margin"] > 0 and not s["left_constraints"] and s["rmse"][0] < 0.01
    lm = bounds.lambda_max_cartesian(sc)
    assert lm.certified and 0.05 <= lm.value <= 0.05 * (1 + 1e-5) and abs(lm.lower - 0.05) < 1e-12
