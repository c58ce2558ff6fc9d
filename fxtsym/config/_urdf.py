"""A URDF robot's description, read without any dynamics library: its joints, limits and frames.

This is what ``[plant] urdf`` is checked against before any long work (the file, the joints, the tip
frame, the limits, the tree): the XML alone, through the standard library, so that a scenario naming a
robot is refused with the file, the element and the reason even where the ``robots`` extra (adam,
which builds the dynamics in :mod:`fxtsym.models.urdf`) is not installed.

A robot is named by a path (relative to the scenario file) or by the name of a robot shipped by the
``example-robot-data`` package (:data:`ROBOTS`, or ``"example-robot-data:<relative path>"``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from fxtsym.config._base import is_number

__all__ = ["ROBOTS", "UrdfJoint", "UrdfDescription", "resolve_urdf", "read_urdf", "robot_key", "ERD_PREFIX"]

#: short names of the arms that ``example-robot-data`` ships -> their URDF below its ``robots/`` folder
ROBOTS = {
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "z1": "z1_description/urdf/z1.urdf",
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
}
#: prefix of a path inside ``example-robot-data``'s ``robots/`` folder
ERD_PREFIX = "example-robot-data:"
#: joint types that move (one degree of freedom each)
MOVING = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>``: its type, the links it joins and its ``<limit>`` (``nan`` where absent)."""

    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    effort: float
    velocity: float
    mimic: bool
    mimic_of: str = ""
    multiplier: float = 1.0
    offset: float = 0.0

    @property
    def bounded(self) -> bool:
        """Whether it has finite position limits (a ``continuous`` joint never has)."""
        return self.type != "continuous" and math.isfinite(self.lower) and math.isfinite(self.upper)


@dataclass(frozen=True)
class UrdfDescription:
    """The tree of a URDF file."""

    path: Path
    name: str
    joints: dict
    links: tuple
    root: str
    masses: dict
    digest: str = ""
    """SHA-256 of the file's bytes: what every cache of the robot's dynamics is keyed on (not the path)."""

    def problems(self, joints: tuple, tip: str, fixed: dict, where: str = "[plant]") -> list:
        """Every reason why ``joints`` / ``tip`` / ``fixed`` do not describe a fixed-base serial arm of this file.

        Parameters
        ----------
        joints : tuple of str
            The controlled joints, in order.
        tip : str
            The frame (link) the human holds.
        fixed : dict
            Values [rad or m] of the moving joints that are not controlled (default 0).
        where : str
            Prefix of the messages.

        Returns
        -------
        list of str
            Messages naming the file, the element and the reason.
        """
        f, out = self.path, []
        if not joints:
            out.append(f"{where} joints: name the controlled joints of {f} (its moving joints: "
                       f"{[j.name for j in self.joints.values() if j.type in MOVING]})")
        for jn in joints:
            j = self.joints.get(jn)
            if j is not None and j.type == "revolute" and not j.bounded:
                out.append(f"{where} joints: {f}: revolute joint {jn!r} has no <limit lower=... upper=...> (the URDF "
                           "spec requires one; a joint without limits is 'continuous')")
            elif j is not None and j.bounded and not j.lower < j.upper:
                out.append(f"{where} joints: {f}: joint {jn!r} has <limit lower={j.lower:g} upper={j.upper:g}>: "
                           "lower < upper must hold")
            if j is None:
                out.append(f"{where} joints: {f} has no joint {jn!r}; its moving joints: "
                           f"{[j.name for j in self.joints.values() if j.type in MOVING]}")
            elif j.type not in MOVING:
                out.append(f"{where} joints: {f}: joint {jn!r} is of type {j.type!r}; only revolute and continuous "
                           "joints can be controlled")
            elif j.type == "prismatic":
                out.append(f"{where} joints: {f}: joint {jn!r} is prismatic; adam 0.5.0 builds a prismatic joint's "
                           "motion subspace 12 x 1 (std_joint.py), so only revolute and continuous joints can be "
                           "controlled (a prismatic joint left out is frozen, which works)")
            elif j.mimic:
                out.append(f"{where} joints: {f}: joint {jn!r} is a <mimic> joint (it follows another); "
                           "it cannot be controlled on its own")
        if len(set(joints)) != len(joints):
            out.append(f"{where} joints: a joint is listed twice: {list(joints)}")
        for j in self.joints.values():
            if j.mimic and j.name not in joints and j.mimic_of in joints:
                out.append(f"{where} joints: {f}: joint {j.name!r} mimics the controlled joint {j.mimic_of!r}; a "
                           "frozen copy cannot follow it (control neither or model the coupling yourself)")
            elif (j.mimic and j.name in fixed and _finite(fixed[j.name]) and _finite(fixed.get(j.mimic_of, 0.0))
                  and abs(fixed[j.name] - (j.multiplier * fixed.get(j.mimic_of, 0.0) + j.offset)) > 1e-12):
                out.append(f"{where} fixed: {f}: joint {j.name!r} is a <mimic> of {j.mimic_of!r}: it follows that "
                           f"joint (multiplier {j.multiplier:g}, offset {j.offset:g}), so {j.name} = "
                           f"{j.multiplier * fixed.get(j.mimic_of, 0.0) + j.offset:g}, not {fixed[j.name]:g}")
        for jn, v in fixed.items():
            j = self.joints.get(jn)
            if j is None or j.type not in MOVING:
                out.append(f"{where} fixed: {f} has no moving joint {jn!r}")
            elif jn in joints:
                out.append(f"{where} fixed: joint {jn!r} is both controlled and fixed")
            elif not _finite(v):
                out.append(f"{where} fixed: {jn} must be a finite number, got {v!r}")
            elif j.bounded and not j.lower <= v <= j.upper:
                out.append(f"{where} fixed: {jn} = {v} is outside its URDF limits [{j.lower}, {j.upper}]")
        if tip and tip not in self.links:
            out.append(f"{where} tip: {f} has no link {tip!r} (the frame the human holds)")
        for j in self.joints.values():
            if j.type in ("floating", "planar"):
                out.append(f"{where} urdf: {f}: joint {j.name!r} is {j.type!r}: a floating base is not a fixed-base arm")
        parents = {}
        for j in self.joints.values():
            if j.child in parents:
                out.append(f"{where} urdf: {f}: link {j.child!r} has two parent joints ({parents[j.child]!r}, "
                           f"{j.name!r}): a closed loop")
            parents[j.child] = j.name
        if out or not joints or not tip:
            return out
        chain = self.chain(tip)
        for jn in joints:
            if jn not in chain:
                out.append(f"{where} joints: joint {jn!r} does not move the tip {tip!r} (it is not on the chain "
                           f"from {self.root!r} to {tip!r}: {[c for c in chain if self.joints[c].type in MOVING]})")
        order = [c for c in chain if c in joints]
        if not out and order != list(joints):
            out.append(f"{where} joints: list them from the base to the tip: {order}")
        return out

    def frozen_values(self, joints: tuple, fixed: dict) -> dict:
        """The value of every moving joint that is not controlled: ``fixed``, 0, or its mimic's rule."""
        out = {}
        for j in self.joints.values():
            if j.type in MOVING and j.name not in joints:
                out[j.name] = float(fixed.get(j.name, 0.0))
        for j in self.joints.values():  # a mimic follows its (frozen) master: q = multiplier q_master + offset
            if j.mimic and j.name in out and j.mimic_of in out:
                out[j.name] = j.multiplier * out[j.mimic_of] + j.offset
        return out

    def chain(self, link: str) -> list:
        """The joints from the root to ``link``, base first."""
        by_child = {j.child: j for j in self.joints.values()}
        out, seen = [], set()
        while link in by_child and link not in seen:
            seen.add(link)
            j = by_child[link]
            out.append(j.name)
            link = j.parent
        return out[::-1]


def robot_key(plant) -> str:
    """What a URDF plant's dynamics are made of beyond its scenario text: the file's SHA-256 and adam's version
    ("" for the planar arm). Every cache of a built loop or a bound keys on it: an edited URDF is a new arm.

    Parameters
    ----------
    plant : fxtsym.config.Plant

    Returns
    -------
    str
    """
    if not plant.urdf:
        return ""
    from importlib import metadata

    try:
        adam_v = metadata.version("adam-robotics")
    except metadata.PackageNotFoundError:
        adam_v = "none"
    return read_urdf(resolve_urdf(plant.urdf)).digest[:16] + "|adam " + adam_v


def _finite(v) -> bool:
    """A finite real number (:func:`fxtsym.config._base.is_number`, and finite)."""
    return is_number(v) and math.isfinite(v)


def resolve_urdf(ref: str, base: Path | None = None) -> Path:
    """The file of ``[plant] urdf``: a path, a name of :data:`ROBOTS` or ``example-robot-data:<path>``.

    Parameters
    ----------
    ref : str
    base : pathlib.Path, optional
        Directory of a relative path (default: the working directory).

    Returns
    -------
    pathlib.Path
        Absolute.

    Raises
    ------
    ValueError
        If the file does not exist, or the robot name needs ``example-robot-data`` and it is missing.
    """
    rel = ROBOTS.get(ref) or (ref[len(ERD_PREFIX):] if ref.startswith(ERD_PREFIX) else None)
    if rel is not None:
        root = _erd_root()
        if root is None:
            raise ValueError(f"[plant] urdf = {ref!r} is a robot of the example-robot-data package, which is not "
                             "installed: pip install 'fxtsym[robots]'")
        path = root / rel
    else:
        path = Path(ref).expanduser()
        if not path.is_absolute():
            path = (base or Path.cwd()) / path
    path = path.resolve()
    if not path.is_file():
        known = "" if rel is not None else f" (or name a robot of example-robot-data: {sorted(ROBOTS)})"
        raise ValueError(f"[plant] urdf: {path} does not exist or is not a file{known}")
    return path


@lru_cache(maxsize=1)
def _erd_root() -> Path | None:
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    root = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    return root if root.is_dir() else None


def _num(el, key: str) -> float:
    v = el.get(key) if el is not None else None
    try:
        return float(v) if v is not None else math.nan
    except ValueError:
        return math.nan


def read_urdf(path: Path) -> UrdfDescription:
    """Parse ``path`` (cached per path, size and modification time: an edited file is read again).

    Parameters
    ----------
    path : pathlib.Path

    Returns
    -------
    UrdfDescription

    Raises
    ------
    ValueError
        Naming the file and the element: not XML, not a ``<robot>``, a joint without parent or child, an
        origin, axis, mass or inertia that is not numbers of the right count, a zero joint axis.
    """
    try:
        st = Path(path).stat()
    except OSError as exc:
        raise ValueError(f"[plant] urdf: {path} is not a readable URDF file ({exc})") from None
    return _read_urdf(Path(path), st.st_mtime_ns, st.st_size)


def _vector(el, key: str, size: int, where: str, default: str | None = None) -> tuple:
    """Attribute ``key`` of ``el`` as ``size`` finite floats (``default`` where absent), else ValueError naming it."""
    text = el.get(key, default) if el is not None else default
    if text is None:
        raise ValueError(f"{where} has no {key}=")
    try:
        vals = tuple(float(v) for v in text.split())
    except ValueError:
        vals = ()
    if len(vals) != size or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{where} {key}={text!r} must be {size} finite numbers separated by spaces")
    return vals


def _check_numbers(root, path: Path) -> None:
    """Every number adam and MuJoCo will read, checked here so that a bad one is named before any build."""
    for el in root.findall("joint"):
        name, kind = el.get("name"), el.get("type", "")
        o = el.find("origin")
        for k in ("xyz", "rpy"):
            _vector(o, k, 3, f"[plant] urdf: {path}: joint {name!r} <origin>", "0 0 0")
        if kind in MOVING:
            axis = _vector(el.find("axis"), "xyz", 3, f"[plant] urdf: {path}: joint {name!r} <axis>", "1 0 0")
            if not math.hypot(*axis) > 0:
                raise ValueError(f"[plant] urdf: {path}: joint {name!r} <axis xyz=...> is the zero vector")
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        where = f"[plant] urdf: {path}: link {link.get('name')!r} <inertial>"
        for k in ("xyz", "rpy"):
            _vector(inertial.find("origin"), k, 3, where + " <origin>", "0 0 0")
        it = inertial.find("inertia")
        for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            _vector(it, k, 1, where + " <inertia>", "0")


@lru_cache(maxsize=16)
def _read_urdf(path: Path, mtime_ns: int, size: int) -> UrdfDescription:
    import hashlib
    import xml.etree.ElementTree as ET  # only a URDF plant reads XML

    try:
        data = path.read_bytes()
        root = ET.fromstring(data)
    except (ET.ParseError, OSError) as exc:
        raise ValueError(f"[plant] urdf: {path} is not a readable URDF file ({exc})") from None
    if root.tag != "robot":
        raise ValueError(f"[plant] urdf: {path}: the root element is <{root.tag}>, not <robot>")
    links = tuple(el.get("name") for el in root.findall("link"))
    if len(set(links)) != len(links):
        dup = sorted({ln for ln in links if links.count(ln) > 1})
        raise ValueError(f"[plant] urdf: {path}: link names {dup} appear more than once")
    masses = {}
    for el in root.findall("link"):
        m = el.find("inertial/mass")
        masses[el.get("name")] = _num(m, "value") if m is not None else 0.0
        if not (math.isfinite(masses[el.get("name")]) and masses[el.get("name")] >= 0):
            raise ValueError(f"[plant] urdf: {path}: link {el.get('name')!r} has <mass value={m.get('value')!r}>: "
                             "a mass is a number >= 0")
    joints = {}
    for el in root.findall("joint"):
        p, c, lim = el.find("parent"), el.find("child"), el.find("limit")
        name = el.get("name")
        if name in joints:
            raise ValueError(f"[plant] urdf: {path}: joint name {name!r} appears more than once")
        if p is None or c is None or not p.get("link") or not c.get("link"):
            raise ValueError(f"[plant] urdf: {path}: joint {name!r} needs <parent link=...> and <child link=...>")
        for ln in (p.get("link"), c.get("link")):
            if ln not in links:
                raise ValueError(f"[plant] urdf: {path}: joint {name!r} names link {ln!r}, which is not in the file")
        # the URDF spec: a <limit> without lower or upper means 0 there; no <limit> at all: no limits
        lo, hi = (math.nan, math.nan) if lim is None else (_num(lim, "lower") if lim.get("lower") is not None else 0.0,
                                                          _num(lim, "upper") if lim.get("upper") is not None else 0.0)
        mim = el.find("mimic")
        joints[name] = UrdfJoint(name, el.get("type", ""), p.get("link"), c.get("link"), lo, hi,
                                 _num(lim, "effort"), _num(lim, "velocity"), mim is not None,
                                 mim.get("joint", "") if mim is not None else "",
                                 _num(mim, "multiplier") if mim is not None and mim.get("multiplier") else 1.0,
                                 _num(mim, "offset") if mim is not None and mim.get("offset") else 0.0)
    children = {j.child for j in joints.values()}
    roots = [ln for ln in links if ln not in children]
    if len(roots) != 1:
        raise ValueError(f"[plant] urdf: {path}: a robot has one root link, found {roots}")
    _check_numbers(root, path)
    return UrdfDescription(path, root.get("name", ""), joints, links, roots[0], masses,
                           hashlib.sha256(data).hexdigest())
