"""(eq1) of a URDF arm (adam through :mod:`fxtsym.models.urdf`) against pinocchio, an independent oracle (issue 19).

For the UR5 (six revolute joints, tip ``tool0``) and the 7-DoF Panda (``panda_joint1..7``, tip ``panda_hand``,
the two prismatic fingers frozen through ``[plant] fixed``), at random configurations inside the URDF's joint
limits and random rates, fxtsym's ``M``, ``C dq``, ``G``, the tip's position Jacobian, ``Jdot dq`` and its
forward kinematics (position and rotation) agree with pinocchio to 1e-10. Pinocchio reads the original URDF
itself (urdfdom, its own CRBA / RNEA / ABA); the Panda's fingers are removed with ``buildReducedModel`` at
the same values, which merges the finger links into ``panda_joint7``'s body like fxtsym's ``_freeze`` keeps
them in the tree.

Also: Property 1 (``M`` symmetric positive definite), Property 2 (``dM/dt - 2C`` skew symmetric, ``dM/dt``
from CasADi AD and, independently, from pinocchio's ``C_p + C_p^T``), ``[plant] gravity`` and ``[plant]
fixed`` really reach the model (planted-error checks: the default value would miss the tolerance), and the
mass-scaled true arm of ``[perturbation] mass_scale`` equals pinocchio's ABA on a model whose bodies'
inertias were scaled per link group (ones: the nominal model).

Every arm is built through a scenario file and :func:`fxtsym.config.load`, so the values tested are the
ones a user's TOML produces.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
pytest.importorskip("adam.casadi")

from fxtsym.config import load  # noqa: E402
from fxtsym.config._urdf import _erd_root, resolve_urdf  # noqa: E402
from fxtsym.models.urdf import UrdfArm, export_urdf_model, urdf_true_arm_function  # noqa: E402

if _erd_root() is None:
    pytest.skip("example-robot-data (the UR5 and Panda URDFs) is not installed", allow_module_level=True)

#: tolerance of every quantity against pinocchio (issue 19 item 4)
TOL = 1e-10
#: random configurations per robot
N_POINTS = 25
UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
              "wrist_3_joint")
PANDA_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGERS = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
#: robot -> (controlled joints, tip, fixed)
ROBOTS = {"ur5": (UR5_JOINTS, "tool0", {}), "panda": (PANDA_JOINTS, "panda_hand", FINGERS)}


def scenario_toml(robot: str, joints, tip: str, fixed: dict, gravity: float, limits) -> str:
    """A valid joint-space scenario of ``robot``: constraints mid +- 0.3 rad, the reference and q0 inside."""
    n = len(joints)
    mid = [float(0.5 * (a + b)) for a, b in zip(*limits)]
    ones = ", ".join(["1.0"] * n)

    def strs(fmt):
        return "[" + ", ".join(f'"{fmt.format(m)}"' for m in mid) + "]"

    fx = "{" + ", ".join(f"{k} = {v!r}" for k, v in fixed.items()) + "}"
    return f"""[plant]
urdf = "{robot}"
joints = [{", ".join(f'"{j}"' for j in joints)}]
tip = "{tip}"
fixed = {fx}
gravity = {gravity!r}
limit_margin = 0.1

[gains]
theta1 = [{ones}]
theta2 = [{ones}]
kappa1 = [{ones}]
k1 = [{ones}]
k2 = [{ones}]
k3 = [{ones}]

[admittance]
km = [{ones}]
kb = [{ones}]
kk = [{ones}]
fe = [{", ".join(['"0"'] * n)}]

[constraints]
lower = {strs("{:.6f} - 0.3")}
upper = {strs("{:.6f} + 0.3")}

[trajectory]
x_d = {strs("{:.6f} + 0.1*sin(t)")}

[sim]
t_final = 1.0
dt = 0.001
q0 = [{", ".join(repr(m) for m in mid)}]
dq0 = [{", ".join(["0.0"] * n)}]

[bounds]
eps_bar = [{", ".join(["0.1"] * n)}]
workspace = "box"
"""


def _urdf_limits(robot: str, joints) -> tuple:
    """The joint limits read by pinocchio (not fxtsym) from the URDF."""
    model = pin.buildModelFromUrdf(str(resolve_urdf(robot)))
    ids = [model.idx_qs[model.getJointId(j)] for j in joints]
    return tuple(model.lowerPositionLimit[ids]), tuple(model.upperPositionLimit[ids])


def arm_of(robot: str, tmp_path_factory, gravity: float = 9.81, fixed: dict | None = None) -> UrdfArm:
    """The arm that ``fxtsym.config.load`` of a scenario file makes of ``robot``."""
    joints, tip, fx = ROBOTS[robot]
    fx = fx if fixed is None else fixed
    path = tmp_path_factory.mktemp(robot) / f"{robot}.toml"
    path.write_text(scenario_toml(robot, joints, tip, fx, gravity, _urdf_limits(robot, joints)))
    arm = UrdfArm.from_plant(load(path).plant)
    assert arm.joints == joints and arm.tip == tip and dict(arm.fixed) == fx and arm.gravity == gravity
    return arm


class Oracle:
    """Pinocchio's model of the same arm: the original URDF, the uncontrolled joints locked at their values."""

    def __init__(self, arm: UrdfArm, gravity: float = 9.81, lock_values: dict | None = None):
        full = pin.buildModelFromUrdf(arm.path)
        lock_values = dict(arm.fixed) if lock_values is None else lock_values
        q_full = pin.neutral(full)
        lock = []
        for i in range(1, full.njoints):
            name = full.names[i]
            if name not in arm.joints:
                lock.append(i)
                q_full[full.idx_qs[i]] = lock_values.get(name, 0.0)
        self.model = pin.buildReducedModel(full, lock, q_full) if lock else full
        self.model.gravity.linear = np.array([0.0, 0.0, -gravity])
        assert self.model.nv == arm.n
        self.joints = arm.joints
        self.idx = [self.model.idx_vs[self.model.getJointId(j)] for j in arm.joints]  # fxtsym order
        self.fid = self.model.getFrameId(arm.tip)
        assert self.fid < self.model.nframes
        self.data = self.model.createData()

    def to_pin(self, v):
        out = np.zeros(self.model.nv)
        out[self.idx] = v
        return out

    def terms(self, q, dq) -> dict:
        """M, C dq, G, J (position rows), Jdot dq, tip position and rotation, dM/dt, in fxtsym's joint order."""
        m, d, ix = self.model, self.data, np.ix_(self.idx, self.idx)
        qp, dqp = self.to_pin(q), self.to_pin(dq)
        M = pin.crba(m, d, qp)
        M = (np.triu(M) + np.triu(M, 1).T)[ix]  # crba fills the upper triangle only
        G = pin.computeGeneralizedGravity(m, d, qp)[self.idx]
        Cdq = pin.nonLinearEffects(m, d, qp, dqp)[self.idx] - G
        Cp = pin.computeCoriolisMatrix(m, d, qp, dqp)[ix]  # pinocchio's C: dM/dt = C_p + C_p^T
        J = pin.computeFrameJacobian(m, d, qp, self.fid, pin.LOCAL_WORLD_ALIGNED)[:3][:, self.idx]
        pin.forwardKinematics(m, d, qp, dqp, np.zeros(m.nv))  # ddq = 0: the tip's acceleration is Jdot dq
        pin.updateFramePlacements(m, d)
        Jdot_dq = pin.getFrameClassicalAcceleration(m, d, self.fid, pin.LOCAL_WORLD_ALIGNED).linear
        pin.framesForwardKinematics(m, d, qp)
        o = d.oMf[self.fid]
        return {"M": M, "Cdq": Cdq, "G": G, "J": J, "Jdot_dq": np.array(Jdot_dq), "fk": np.array(o.translation),
                "R": np.array(o.rotation), "dM": Cp + Cp.T}

    def aba(self, q, dq, tau, scale=None) -> np.ndarray:
        """``ddq`` of pinocchio's ABA, each controlled joint's body (its merged link group) scaled by ``scale``."""
        m = self.model.copy()
        for j, name in enumerate(self.joints if scale is not None else ()):
            jid = m.getJointId(name)
            inertia = m.inertias[jid]  # mass, centre of mass, rotational inertia about the centre of mass
            m.inertias[jid] = pin.Inertia(inertia.mass * scale[j], inertia.lever, inertia.inertia * scale[j])
        return pin.aba(m, m.createData(), self.to_pin(q), self.to_pin(dq), self.to_pin(tau))[self.idx]


class Fx:
    """fxtsym's numbers of an arm: its model's SX evaluated by CasADi."""

    def __init__(self, arm: UrdfArm):
        self.arm, self.model = arm, export_urdf_model(arm)
        mo = self.model
        self.f = ca.Function("fx", [mo.q, mo.dq],
                             [mo.M, mo.C, mo.C @ mo.dq, mo.G, mo.J, mo.Jdot @ mo.dq, mo.fk, mo.R,
                              ca.jtimes(mo.M, mo.q, mo.dq)])

    def terms(self, q, dq) -> dict:
        keys = ("M", "C", "Cdq", "G", "J", "Jdot_dq", "fk", "R", "dM")
        out = {k: np.array(v) for k, v in zip(keys, self.f(q, dq))}
        for k in ("Cdq", "G", "Jdot_dq", "fk"):
            out[k] = out[k].ravel()
        return out


def samples(arm: UrdfArm, seed: int, n: int = N_POINTS):
    """``n`` configurations uniform inside the URDF limits (fxtsym's reading of them) and rates in (-2, 2)."""
    from fxtsym.config import Plant

    lo, hi = Plant(urdf=arm.path, joints=arm.joints, tip=arm.tip, fixed=dict(arm.fixed)).joint_limits()
    lo, hi = np.array(lo), np.array(hi)
    assert np.isfinite(lo).all() and np.isfinite(hi).all()
    rng = np.random.default_rng(seed)
    return [(rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, arm.n)) for _ in range(n)]


#: the largest error of each quantity per robot, printed at the end of the module (pytest -s shows it)
MEASURED: dict = {}


def _record(robot, key, err):
    MEASURED.setdefault(robot, {})
    MEASURED[robot][key] = max(MEASURED[robot].get(key, 0.0), float(err))


@pytest.fixture(scope="module", autouse=True)
def _report_errors():
    yield
    for robot, errs in MEASURED.items():
        print(f"\n{robot}: " + ", ".join(f"{k} {v:.2e}" for k, v in sorted(errs.items())))


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot(request, tmp_path_factory):
    """``(name, arm, fxtsym's numbers, pinocchio's)`` of the nominal arm (``g = 9.81``)."""
    arm = arm_of(request.param, tmp_path_factory)
    return request.param, arm, Fx(arm), Oracle(arm)


@pytest.fixture(scope="module")
def evaluated(robot):
    """Both sides' terms at the random points."""
    name, arm, fx, oracle = robot
    return [(q, dq, fx.terms(q, dq), oracle.terms(q, dq)) for q, dq in samples(arm, seed=19)]


def _max_err(evaluated, key):
    return max(np.abs(f[key] - p[key]).max() for _, _, f, p in evaluated)


def _scale(evaluated, key):
    return max(np.abs(p[key]).max() for _, _, _, p in evaluated)


def _check(robot, evaluated, key):
    err = _max_err(evaluated, key)
    _record(robot[0], key, err)
    assert _scale(evaluated, key) > 1e-3, f"{key} of pinocchio vanishes at every point: the check says nothing"
    assert err < TOL, f"{robot[0]}: {key} differs from pinocchio by {err:.3e}"


def test_eq1_mass_matrix_matches_pinocchio_crba(robot, evaluated):
    _check(robot, evaluated, "M")


def test_eq1_coriolis_times_rates_matches_pinocchio_rnea(robot, evaluated):
    """``C(q, dq) dq`` (Christoffel ``C``) equals pinocchio's ``nle(q, dq) - g(q)``."""
    _check(robot, evaluated, "Cdq")


def test_eq1_gravity_matches_pinocchio(robot, evaluated):
    _check(robot, evaluated, "G")


def test_tip_position_jacobian_matches_pinocchio_local_world_aligned(robot, evaluated):
    _check(robot, evaluated, "J")


def test_tip_jacobian_rate_times_rates_matches_pinocchio_classical_acceleration(robot, evaluated):
    """``Jdot dq`` (CasADi AD of ``J``) is the tip's classical acceleration at ``ddq = 0`` in pinocchio."""
    _check(robot, evaluated, "Jdot_dq")


def test_tip_forward_kinematics_position_matches_pinocchio_omf(robot, evaluated):
    _check(robot, evaluated, "fk")


def test_tip_forward_kinematics_rotation_matches_pinocchio_omf(robot, evaluated):
    _check(robot, evaluated, "R")
    for _, _, f, _ in evaluated:  # and it is a rotation
        assert np.abs(f["R"] @ f["R"].T - np.eye(3)).max() < 1e-12 and abs(np.linalg.det(f["R"]) - 1) < 1e-12


def test_property1_mass_matrix_symmetric_positive_definite(robot, evaluated):
    for _, _, f, _ in evaluated:
        M = f["M"]
        assert np.abs(M - M.T).max() <= 1e-14 * np.abs(M).max()
        lam = np.linalg.eigvalsh(M)
        assert lam[0] > 1e-6 * lam[-1], f"{robot[0]}: M is not positive definite: eigenvalues {lam}"
    _record(robot[0], "M asymmetry", max(np.abs(f["M"] - f["M"].T).max() for _, _, f, _ in evaluated))


def test_property2_dM_dt_minus_2C_is_skew_symmetric(robot, evaluated):
    """``N = dM/dt - 2C`` with ``dM/dt = jtimes(M, q, dq)``: ``N + N^T = 0`` and ``dq^T N dq = 0``."""
    worst = 0.0
    for _, dq, f, _ in evaluated:
        N = f["dM"] - 2 * f["C"]
        scale = max(1.0, np.abs(f["dM"]).max())
        worst = max(worst, np.abs(N + N.T).max() / scale, abs(dq @ N @ dq) / scale)
    _record(robot[0], "N + N^T (rel)", worst)
    assert worst < TOL


def test_property2_dM_dt_of_casadi_ad_matches_pinocchio_coriolis_matrix(robot, evaluated):
    """The ``dM/dt`` of the skew-symmetry test is pinocchio's ``C_p + C_p^T`` (independent of CasADi's AD)."""
    _check(robot, evaluated, "dM")


def test_gravity_constant_of_the_scenario_reaches_the_model(robot, tmp_path_factory):
    """``[plant] gravity = 9.80665``: ``G`` is pinocchio's with ``g = 9.80665``, not with the default 9.81."""
    name, _, _, _ = robot
    arm = arm_of(name, tmp_path_factory, gravity=9.80665)
    fx, right, default = Fx(arm), Oracle(arm, gravity=9.80665), Oracle(arm, gravity=9.81)
    err = miss = 0.0
    for q, dq in samples(arm, seed=7, n=5):
        G = fx.terms(q, dq)["G"]
        err = max(err, np.abs(G - right.terms(q, dq)["G"]).max())
        miss = max(miss, np.abs(G - default.terms(q, dq)["G"]).max())
    _record(name, "G (g = 9.80665)", err)
    assert err < TOL
    assert miss > 1e3 * TOL, f"the default g = 9.81 also matches ({miss:.2e}): the check cannot see the constant"


def test_fixed_joint_values_reach_the_model(tmp_path_factory):
    """The Panda's fingers held at 0.02 m: ``M`` is pinocchio's with the fingers locked at 0.02, not at 0."""
    arm = arm_of("panda", tmp_path_factory)
    fx, zero = Fx(arm), Oracle(arm, lock_values={})
    miss = max(np.abs(fx.terms(q, dq)["M"] - zero.terms(q, dq)["M"]).max() for q, dq in samples(arm, seed=3, n=5))
    assert miss > 1e3 * TOL, f"fingers at 0 also match ({miss:.2e}): the check cannot see [plant] fixed"


def test_mimic_finger_follows_its_fixed_master(tmp_path_factory):
    """``fixed = {panda_finger_joint1 = 0.02}`` alone: the mimic finger 2 follows (multiplier 1, offset 0)."""
    arm = arm_of("panda", tmp_path_factory, fixed={"panda_finger_joint1": 0.02})
    fx, oracle = Fx(arm), Oracle(arm, lock_values=FINGERS)
    err = max(np.abs(fx.terms(q, dq)["M"] - oracle.terms(q, dq)["M"]).max() for q, dq in samples(arm, seed=5, n=3))
    assert err < TOL, f"M differs by {err:.2e} from the arm whose mimic finger follows finger 1"


@pytest.fixture(scope="module")
def true_arm(robot):
    return urdf_true_arm_function(robot[1])


def _ddq_tol(ref):
    return TOL * max(1.0, np.abs(ref).max())


def test_true_arm_at_unit_mass_scale_is_the_nominal_model(robot, true_arm):
    """``mass_scale = 1``: ``ddq = M^-1 (tau + fe - C dq - G)`` of the nominal model, ``pos`` its ``fk``,
    and both equal pinocchio's ABA."""
    name, arm, fx, oracle = robot
    rng = np.random.default_rng(11)
    worst_nominal = worst_pin = 0.0
    for q, dq in samples(arm, seed=11, n=10):
        tau, fe = rng.uniform(-5, 5, arm.n), rng.uniform(-1, 1, arm.n)
        ddq, pos = (np.array(v).ravel() for v in true_arm(q, dq, tau, fe, np.ones(arm.n), np.ones(arm.n)))
        t = fx.terms(q, dq)
        nominal = np.linalg.solve(t["M"], tau + fe - t["Cdq"] - t["G"])
        ref = oracle.aba(q, dq, tau + fe)
        worst_nominal = max(worst_nominal, np.abs(ddq - nominal).max() / max(1.0, np.abs(nominal).max()))
        worst_pin = max(worst_pin, np.abs(ddq - ref).max() / max(1.0, np.abs(ref).max()))
        assert np.abs(pos - t["fk"]).max() < 1e-14
    _record(name, "true arm ddq s=1 vs nominal (rel)", worst_nominal)
    _record(name, "true arm ddq s=1 vs aba (rel)", worst_pin)
    assert worst_nominal < TOL and worst_pin < TOL


def test_true_arm_mass_scale_matches_pinocchio_aba_with_scaled_link_groups(robot, true_arm):
    """``mass_scale = s``: ``ddq`` is pinocchio's ABA with each controlled joint's body inertia (mass, and
    rotational inertia about the centre of mass) times ``s_j``; pinocchio's body of joint ``j`` is the child
    link with every link fixed to it, which is fxtsym's group of ``j`` (``UrdfArm.groups``)."""
    name, arm, fx, oracle = robot
    # the groups are what pinocchio merged: the group masses are the bodies' masses
    from fxtsym.models.urdf import link_masses

    body = [oracle.model.inertias[oracle.model.getJointId(j)].mass for j in arm.joints]
    assert np.allclose(link_masses(arm), body, rtol=1e-12, atol=1e-12), (link_masses(arm), body)
    rng = np.random.default_rng(13)
    worst = worst_unscaled = 0.0
    for q, dq in samples(arm, seed=13, n=10):
        s = rng.uniform(0.5, 2.0, arm.n)
        tau, fe = rng.uniform(-5, 5, arm.n), rng.uniform(-1, 1, arm.n)
        ddq = np.array(true_arm(q, dq, tau, fe, s, np.ones(arm.n))[0]).ravel()
        ref = oracle.aba(q, dq, tau + fe, scale=s)
        worst = max(worst, np.abs(ddq - ref).max() / max(1.0, np.abs(ref).max()))
        unscaled = oracle.aba(q, dq, tau + fe)
        worst_unscaled = max(worst_unscaled, np.abs(ddq - unscaled).max() / max(1.0, np.abs(ref).max()))
    _record(name, "true arm ddq s!=1 vs scaled aba (rel)", worst)
    assert worst < TOL
    assert worst_unscaled > 1e3 * TOL, "the unscaled model also matches: the scale does not reach ddq"


def test_true_arm_single_group_scale_changes_only_that_groups_inertia(robot, true_arm):
    """Scaling one group at a time (``s = 1 + e_j``) matches pinocchio with that one body doubled."""
    name, arm, fx, oracle = robot
    q, dq = samples(arm, seed=17, n=1)[0]
    tau = np.linspace(-2, 2, arm.n)
    worst = 0.0
    for j in range(arm.n):
        s = np.ones(arm.n)
        s[j] = 2.0
        ddq = np.array(true_arm(q, dq, tau, np.zeros(arm.n), s, np.ones(arm.n))[0]).ravel()
        ref = oracle.aba(q, dq, tau, scale=s)
        worst = max(worst, np.abs(ddq - ref).max() / max(1.0, np.abs(ref).max()))
    _record(name, "true arm ddq one group x2 vs aba (rel)", worst)
    assert worst < TOL


def test_oracle_sees_a_wrong_link_mass(robot, evaluated):
    """Planted error: pinocchio with one body 1 % heavier misses fxtsym's M by far more than the tolerance."""
    name, arm, fx, oracle = robot
    q, dq, f, _ = evaluated[0]
    wrong = Oracle(arm)
    jid = wrong.model.getJointId(arm.joints[1])
    inertia = wrong.model.inertias[jid]
    wrong.model.inertias[jid] = pin.Inertia(inertia.mass * 1.01, inertia.lever, inertia.inertia * 1.01)
    wrong.data = wrong.model.createData()
    assert np.abs(f["M"] - wrong.terms(q, dq)["M"]).max() > 1e3 * TOL
    assert math.isfinite(np.abs(f["M"]).max())
