"""A URDF robot's (eq1) as CasADi SX, from adam (``adam-robotics[casadi]``, the ``robots`` extra).

adam reads the URDF and writes the rigid-body algorithms (CRBA, RNEA) as CasADi SX of the joint positions
and rates; it models a floating base, so the fixed-base arm is the joint block ``[6:, 6:]`` of its mass
matrix and ``[6:]`` of its gravity term at the identity base pose and zero base velocity. What the laws
need beyond adam:

* ``C(q, dq)`` as a *matrix* (the laws apply ``C_x`` to ``alpha``, not to ``dq``): the Christoffel
  symbols of ``M``, ``C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_k / 2``, by CasADi AD of
  adam's ``M``. It is the choice that makes ``dM/dt - 2C`` skew symmetric (Property 2); ``C dq`` is the
  Coriolis and centrifugal torque that adam's ``coriolis_term`` and pinocchio's RNEA give (the tests
  compare them).
* The moving joints that are not controlled are frozen at their ``[plant] fixed`` values (0 by default): the
  URDF text given to adam has them as fixed joints with the motion folded into their ``<origin>`` (their
  links and inertia stay; :func:`_freeze` says why adam needs it).
* A perturbed true arm (``[perturbation] mass_scale``, one scale per controlled joint): each joint's link
  group (its child link and everything rigidly attached until the next controlled joint) has its mass and
  its inertia tensor scaled (a denser link, same shape). ``M``, ``C`` and ``G`` are linear in the link
  inertial parameters, so the scaled arm is ``sum_j s_j (M_j, C_j dq + G_j)`` of one adam model per group,
  with the scales as symbols: one build serves every Monte Carlo sample. Link lengths cannot be scaled
  (a URDF's geometry is its joints' origins): ``length_scale`` is refused.

The task of a URDF plant is its joint space: ``x = q`` (:func:`fxtsym.models.task.task_model`).
"""
from __future__ import annotations

import contextlib
import io
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from fxtsym.config import ConfigError
from fxtsym.config._urdf import MOVING, read_urdf, resolve_urdf

__all__ = ["UrdfArm", "UrdfModel", "export_urdf_model", "urdf_true_arm_function", "missing_extra", "EXTRA"]

#: the extra that brings adam (and, for the tests and ``validate``, pinocchio, MuJoCo, example-robot-data)
EXTRA = "pip install 'fxtsym[robots]'"


def missing_extra() -> str:
    """Empty if adam (with CasADi) imports, else what to install.

    Returns
    -------
    str
    """
    try:
        import adam.casadi  # noqa: F401
    except ImportError as exc:
        return f"a URDF plant needs adam-robotics ({exc.name or exc}): {EXTRA}"
    return ""


@dataclass(frozen=True)
class UrdfArm:
    """A fixed-base serial arm of a URDF file: the controlled joints, the tip, the held joints, ``g``.

    Build it from a scenario's ``[plant]`` with :meth:`from_plant` (already validated there).
    """

    path: str
    """The URDF file (absolute)."""
    joints: tuple
    """The controlled joints, base to tip."""
    tip: str
    """The link the human holds."""
    fixed: tuple = ()
    """``(joint, value)`` of the moving joints held still (the others at 0)."""
    gravity: float = 9.81
    """``g`` [m/s^2] along the base's ``-z``."""
    disturbance: str = "none"
    """A URDF has no unmodelled ``F``: always ``"none"``."""
    digest: str = ""
    """SHA-256 of the file: the in-process caches of the dynamics are keyed on the content, not the path."""

    @classmethod
    def from_plant(cls, plant) -> "UrdfArm":
        """The arm of a validated URDF ``[plant]`` table.

        Parameters
        ----------
        plant : fxtsym.config.Plant

        Returns
        -------
        UrdfArm
        """
        path = resolve_urdf(plant.urdf)
        return cls(str(path), tuple(plant.joints), plant.tip, tuple(plant.fixed), float(plant.gravity), "none",
                   read_urdf(path).digest)

    @property
    def n(self) -> int:
        """Controlled joints."""
        return len(self.joints)

    def groups(self) -> list:
        """Per controlled joint, the links whose inertia it carries alone (see the module docstring).

        Returns
        -------
        list of tuple of str
        """
        d = read_urdf(Path(self.path))
        kids = {}
        for j in d.joints.values():
            kids.setdefault(j.parent, []).append(j)
        out = []
        for jn in self.joints:
            group, todo = [], [d.joints[jn].child]
            while todo:
                link = todo.pop()
                group.append(link)
                todo += [j.child for j in kids.get(link, []) if j.name not in self.joints]
            out.append(tuple(group))
        return out


@dataclass(frozen=True)
class UrdfModel:
    """(eq1) of a :class:`UrdfArm` as SX in ``q``, ``dq`` (the controlled joints).

    Attributes
    ----------
    arm : UrdfArm
    q, dq : casadi.SX
    M, C, G, F : casadi.SX
        Inertia, Coriolis (Christoffel), gravity, disturbance (zero: a URDF has no unmodelled torque).
    fk : casadi.SX
        The tip's position in the base frame (3).
    J, Jdot : casadi.SX
        Its position Jacobian (3 x n) and the time derivative (CasADi AD).
    R : casadi.SX
        The tip's rotation matrix (3 x 3).
    bias : casadi.SX
        ``C dq + G`` by adam's RNEA (what the simulated plant needs; equal to ``C @ dq + G`` to rounding).
    coriolis_rnea : casadi.Function
        ``h(q, w) = C(q, w) w`` by adam's RNEA: ``C(q, dq) v = (h(q, dq + v) - h(q, dq - v)) / 4`` exactly, since
        the Christoffel symbols are symmetric in their last two indices (the law's ``C alpha`` in 1510 SX
        instructions on the UR5, against 7697 for the matrix product).
    functions : dict
        ``dynamics`` and ``kinematics`` as ``casadi.Function``.
    """

    arm: UrdfArm
    q: ca.SX
    dq: ca.SX
    M: ca.SX
    C: ca.SX
    G: ca.SX
    F: ca.SX
    fk: ca.SX
    J: ca.SX
    Jdot: ca.SX
    R: ca.SX
    bias: ca.SX
    coriolis_rnea: ca.Function
    functions: dict = field(default_factory=dict, repr=False)


def christoffel(M: ca.SX, q: ca.SX, dq: ca.SX) -> ca.SX:
    """``C(q, dq)`` of the Christoffel symbols of ``M(q)`` (CasADi AD): ``dM/dt - 2C`` is skew symmetric.

    Parameters
    ----------
    M : casadi.SX
        ``n x n`` inertia in ``q``.
    q, dq : casadi.SX
        Joint positions and rates (n).

    Returns
    -------
    casadi.SX
        ``n x n``.
    """
    n = q.shape[0]
    dM = [ca.jacobian(M[:, k], q) for k in range(n)]  # dM[k][i, j] = dM_ik / dq_j
    C = ca.SX.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = 0.5 * sum((dM[j][i, k] + dM[k][i, j] - dM[j][k, i]) * dq[k] for k in range(n))
    return C


def _rpy_matrix(r, p, y) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))  # URDF: Rz(yaw) Ry(pitch) Rx(roll)


def _matrix_rpy(R) -> tuple:
    c = math.hypot(R[0, 0], R[1, 0])
    p = math.atan2(-R[2, 0], c)
    if c < 1e-12:  # gimbal lock: roll and yaw share one axis
        return math.atan2(-R[1, 2], R[1, 1]), p, 0.0
    return math.atan2(R[2, 1], R[2, 2]), p, math.atan2(R[1, 0], R[0, 0])


def _rotation(axis, angle) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _freeze(joint, value: float) -> None:
    """Make a moving ``<joint>`` fixed at ``value``: the motion is folded into its ``<origin>``.

    adam 0.5.0 builds the motion subspace of every joint of the tree, listed or not, and that of a prismatic
    joint comes out 12 x 1 (``adam/model/std_factories/std_joint.py``, the prismatic branch of
    ``motion_subspace``), so a URDF with any prismatic joint (the Panda's fingers) fails in ``crba``. A fixed
    joint keeps its child links, and their inertia, in the tree: no mass is lost.
    """
    o = joint.find("origin")
    if o is None:
        o = ET.SubElement(joint, "origin")
    xyz = np.array([float(v) for v in o.get("xyz", "0 0 0").split()])
    rpy = [float(v) for v in o.get("rpy", "0 0 0").split()]
    ax = joint.find("axis")
    axis = np.array([float(v) for v in ax.get("xyz", "1 0 0").split()]) if ax is not None else np.array([1.0, 0, 0])
    R = _rpy_matrix(*rpy)
    if joint.get("type") == "prismatic":
        xyz = xyz + R @ (axis * value)
    else:
        rpy = _matrix_rpy(R @ _rotation(axis, value))
    o.set("xyz", " ".join(repr(float(v)) for v in xyz))
    o.set("rpy", " ".join(repr(float(v)) for v in rpy))
    joint.set("type", "fixed")
    for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration"):
        for e in joint.findall(tag):
            joint.remove(e)


def _spec_defaults(joint, moving: bool) -> None:
    """The URDF spec's defaults written out (adam reads them as present): ``<origin>`` zero, and a moving joint's
    ``<axis>`` ``1 0 0``, normalised (adam does not normalise an axis; pinocchio and MuJoCo do)."""
    o = joint.find("origin")
    if o is None:
        o = ET.SubElement(joint, "origin")
    o.set("xyz", o.get("xyz", "0 0 0"))
    o.set("rpy", o.get("rpy", "0 0 0"))
    if moving:
        ax = joint.find("axis")
        if ax is None:
            ax = ET.SubElement(joint, "axis")
        a = np.array([float(v) for v in ax.get("xyz", "1 0 0").split()])
        ax.set("xyz", " ".join(repr(float(v)) for v in a / np.linalg.norm(a)))  # read_urdf refused a zero axis


def _urdf_text(arm: UrdfArm, keep=None) -> str:
    """The URDF for adam: every moving joint that is not controlled frozen at its ``fixed`` value (0 by default);
    with ``keep``, every link outside it massless (one link group's share of the dynamics)."""
    root = ET.fromstring(Path(arm.path).read_text())
    d = read_urdf(Path(arm.path))
    if arm.digest and d.digest != arm.digest:
        raise ConfigError([f"[plant] urdf: {arm.path} changed since the arm was read (its content hash differs)"])
    frozen = d.frozen_values(arm.joints, dict(arm.fixed))  # a mimic follows its master
    for j in root.findall("joint"):
        _spec_defaults(j, j.get("type") in MOVING)
        if j.get("name") in frozen:
            _freeze(j, frozen[j.get("name")])
    for inertial in root.iter("inertial"):
        if inertial.find("origin") is None:
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        if inertial.find("inertia") is None:  # a point mass
            ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    for link in root.findall("link") if keep is not None else ():
        inertial = link.find("inertial")
        if link.get("name") in keep or inertial is None:
            continue
        for el, keys in ((inertial.find("mass"), ("value",)),
                         (inertial.find("inertia"), ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))):
            for k in keys if el is not None else ():
                if el.get(k) is not None:
                    el.set(k, "0")
    return ET.tostring(root, encoding="unicode")


def _adam_terms(text: str, arm: UrdfArm, q: ca.SX, *rates: ca.SX):
    """``M, G, H_tip`` and, for each of ``rates``, the bias ``C(q, w) w + G`` of adam for the controlled joints, at
    the identity base pose and zero base velocity (one adam model for all of them)."""
    import tempfile

    from adam.casadi import KinDynComputations

    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)  # adam reads a path or an MjModel
        tmp = f.name
    try:  # urdf_parser_py prints a line per attribute it does not know (the Panda's <dynamics D=...>)
        with contextlib.redirect_stderr(io.StringIO()):
            kd = KinDynComputations(tmp, list(arm.joints), gravity=np.array([0.0, 0.0, -arm.gravity, 0.0, 0.0, 0.0]))
            H = ca.SX.eye(4)
            M = kd.mass_matrix(H, q)[6:, 6:]
            G = kd.gravity_term(H, q)[6:]
            Ht = kd.forward_kinematics(arm.tip, H, q)
            # RNEA's C(q, w) w + G: a fraction of the Christoffel matrix's cost, where only the torque is needed
            b = [ca.SX(kd.bias_force(H, q, ca.SX.zeros(6), w)[6:]) for w in rates]
    except Exception as exc:  # noqa: BLE001 -- whatever adam trips on in a file the checks let through
        raise ConfigError([f"[plant] urdf: {arm.path}: adam {_adam_version()} could not build the dynamics "
                           f"({type(exc).__name__}: {' '.join(str(exc).split())[:300]})"]) from None
    finally:
        Path(tmp).unlink(missing_ok=True)
    return (ca.SX(M), ca.SX(G), ca.SX(Ht), *b)


def _adam_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("adam-robotics")
    except metadata.PackageNotFoundError:
        return "?"


@lru_cache(maxsize=8)
def export_urdf_model(arm: UrdfArm) -> UrdfModel:
    """Build the CasADi model of ``arm`` (cached per arm: adam and the Christoffel AD take a fraction of a second).

    Parameters
    ----------
    arm : UrdfArm

    Returns
    -------
    UrdfModel
        Whose ``functions`` hold ``dynamics`` (q, dq -> M, C, G, F) and ``kinematics``
        (q, dq -> x, dx, J, Jdot) of the tip position.

    Raises
    ------
    ImportError
        If adam is missing (:func:`missing_extra` says what to install).
    fxtsym.config.ConfigError
        If adam cannot build the file (naming it), or the file changed since ``arm`` was read.
    """
    n = arm.n
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    w = ca.SX.sym("w", n)
    M, G, Ht, bias, bias_w = _adam_terms(_urdf_text(arm), arm, q, dq, w)
    h = ca.Function("coriolis_rnea", [q, w], [bias_w - G])  # C(q, w) w
    M = 0.5 * (M + M.T)  # CRBA fills both triangles from the same sums; keep it exactly symmetric
    C = christoffel(M, q, dq)
    fk, R = Ht[:3, 3], Ht[:3, :3]
    J = ca.jacobian(fk, q)
    Jdot = ca.jtimes(J, q, dq)
    F = ca.SX.zeros(n, 1)
    fns = {"dynamics": ca.Function("dynamics", [q, dq], [M, C, G, F], ["q", "dq"], ["M", "C", "G", "F"]),
           "kinematics": ca.Function("kinematics", [q, dq], [fk, J @ dq, J, Jdot], ["q", "dq"],
                                     ["x", "dx", "J", "Jdot"])}
    return UrdfModel(arm, q, dq, M, C, G, F, fk, J, Jdot, R, bias, h, fns)


@lru_cache(maxsize=4)
def _group_terms(arm: UrdfArm):
    """``(q, dq, [(M_j, b_j)])``: the inertia and the RNEA bias ``C_j dq + G_j`` each controlled joint's link
    group carries alone."""
    q, dq = ca.SX.sym("q", arm.n), ca.SX.sym("dq", arm.n)
    out = []
    for group in arm.groups():
        M, _, _, b = _adam_terms(_urdf_text(arm, keep=set(group)), arm, q, dq)
        out.append((0.5 * (M + M.T), b))
    return q, dq, out


def urdf_true_arm_function(arm: UrdfArm) -> ca.Function:
    """The simulated URDF arm with its link groups' masses and inertias scaled by inputs (``[perturbation]``).

    ``ddq = M(s)^-1 (tau + tau_e - C(s) dq - G(s))``, ``M(s) = sum_j s_j M_j`` (the module docstring); the bias
    ``C(s) dq + G(s) = sum_j s_j b_j`` comes from adam's RNEA per group (the plant needs the torque, not the
    matrix: the UR5's scaled arm is 4433 SX instructions this way, 15609 with the Christoffel matrices).
    The signature is :func:`fxtsym.models.plant.true_arm_function`'s; ``length_scale`` must be ones (a
    URDF's lengths are not scaled: ``[perturbation]`` refuses other values) and is not used.

    Parameters
    ----------
    arm : UrdfArm

    Returns
    -------
    casadi.Function
        ``true_arm(q, dq, tau, fe, mass_scale, length_scale) -> ddq, pos``.
    """
    n = arm.n
    q, dq, terms = _group_terms(arm)
    ms, ls = ca.SX.sym("mass_scale", n), ca.SX.sym("length_scale", n)
    M = sum((ms[j] * t[0] for j, t in enumerate(terms)), ca.SX.zeros(n, n))
    bias = sum((ms[j] * t[1] for j, t in enumerate(terms)), ca.SX.zeros(n, 1))  # C(s) dq + G(s), by RNEA
    tau, fe = ca.SX.sym("tau", n), ca.SX.sym("fe", n)
    ddq = ca.solve(M, tau + fe - bias)
    model = export_urdf_model(arm)
    pos = ca.substitute(model.fk, model.q, q)
    return ca.Function("true_arm", [q, dq, tau, fe, ms, ls], [ddq, pos],
                       ["q", "dq", "tau", "fe", "mass_scale", "length_scale"], ["ddq", "pos"])


def link_masses(arm: UrdfArm) -> tuple:
    """The mass [kg] each controlled joint's link group carries (what ``mass_scale`` scales).

    Parameters
    ----------
    arm : UrdfArm

    Returns
    -------
    tuple of float
    """
    d = read_urdf(Path(arm.path))
    return tuple(float(sum(d.masses.get(ln, 0.0) for ln in g if math.isfinite(d.masses.get(ln, 0.0))))
                 for g in arm.groups())
