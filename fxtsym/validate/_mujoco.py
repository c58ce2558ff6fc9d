"""MuJoCo as the independent plant of the exported C controller (``fxtsym validate --plant mujoco``).

The loop a robot's real-time computer runs, with MuJoCo in place of the robot:

* the controller is the C library that ``fxtsym export-c --build`` writes (the project's codegen API, the
  shipped Makefile), loaded with :mod:`ctypes` from its own ``<prefix>_cdef.h`` (the struct layouts are
  read from it, not assumed); every sample ``t_k = k dt``: read ``q, dq`` from MuJoCo, the human torque
  ``tau_e(t_k)`` from the library's ``_scenario_force``, the reference and the bounds from
  ``_scenario_inputs``, call ``_step_update`` and hold its ``tau`` over ``[t_k, t_k + dt)`` (zero-order hold);
  ``_eval`` is called before it with the same arguments for the log (``x_r``, the bounds; it does not
  change the state);
* the plant is the scenario's URDF in MuJoCo: :func:`fxtsym.models.urdf._urdf_text` (the joints fxtsym
  does not control frozen exactly as fxtsym freezes them), with ``<visual>``, ``<collision>``,
  ``<gazebo>`` and ``<transmission>`` removed (mesh paths are ``package://``; without geoms there are no
  contacts and no inertia from geometry), ``<mujoco><compiler discardvisual="true" fusestatic="false"
  balanceinertia="false" inertiafromgeom="false"/></mujoco>`` added (the URDF's inertials are used as they
  are), joint damping, armature, friction loss and stiffness set to 0 (fxtsym's arm has none: the URDF's
  ``<dynamics>`` is not modelled), joint limits and the constraint solver off (no contact or limit force:
  fxtsym's arm has neither), gravity ``(0, 0, -g)`` with ``g = [plant] gravity``, integrator RK4 with
  timestep ``dt / substeps``. ``tau`` and ``tau_e`` go to ``qfrc_applied``: ``tau`` held over the sample,
  ``tau_e(t)`` evaluated at the time of every RK4 stage (MuJoCo's control callback, ``mjcb_control``,
  runs at each stage with ``MjData.time`` set to the stage's time): the human force acts in continuous
  time on the plant, as in :func:`fxtsym.sim.simulate` (the C controller measures it at the samples only).
  The stage's time is ``t_k`` plus its offset in the sample snapped to the RK4 grid (multiples of half a
  MuJoCo step), the way fxtsym's RK4 forms it: MuJoCo's time summed over several substeps can end an ulp
  before ``t_k+1``, which would put a force that switches exactly at a sample on the other side of its jump.

What is compared (:func:`compare`) with ``fxtsym simulate``'s run of the same scenario (same controller,
``dt``, ``t_final``, ZOH, RK4 with ``n_sub`` steps per sample): per joint the max and RMS of
``|q_mujoco - q_fxtsym|``, the tracking RMSE of each against its own ``x_r`` and against ``x_d``,
whether ``lower(t_k) < q < upper(t_k)`` held at every sample, ``max |tau|``. Before the loop,
:func:`model_agreement` compares MuJoCo's mass matrix (``mj_fullM``) and bias force (``qfrc_bias`` =
``C dq + G``) with fxtsym's model at a few configurations, and after it :func:`one_sample_defect` integrates
fxtsym's plant over one sample from each of MuJoCo's states with the torque MuJoCo got: the two numbers
that say how far the two plants agree, apart from the closed loop.

One difference is expected and is not the plant's: the C library advances the admittance reference
(eq10) with ``f_e(t_k)`` held over the sample (exact ZOH: a real controller measures the force at the
samples only), while ``fxtsym simulate`` integrates (eq10) with ``f_e(t)`` at its RK4 stage times. For a force
that is constant over each closed sample the two agree to rounding. A ``Heaviside`` switching exactly at a
sample ``t_k`` (``Heaviside(0) = 1/2``) enters fxtsym's RK4 as ``jump/2`` at the last stage of
``[t_k - dt, t_k]`` and at the first of ``[t_k, t_k + dt]`` and as ``jump`` after, the library's update as 0
over the first sample and ``jump/2`` over the second: the impulses differ by ``|jump| dt / 2`` and the rates
of ``x_r`` by ``|jump| dt / (2 k_m)``, which (eq10) turns into a position difference of at most
``|jump| dt / (2 k_m omega_d) exp(-zeta omega_n t*) sin(omega_d t*)`` (its impulse response's peak); the joints
track their own ``x_r`` and part by the same order. :func:`compare` therefore also reports ``x_r`` of both,
the first sample where they part (``> SPLIT_TOL``) and the joint difference up to there.
"""
from __future__ import annotations

import ctypes
import importlib
import math
import re
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["missing_mujoco", "mujoco_urdf", "MujocoPlant", "mujoco_plant", "model_agreement", "CController",
           "LoopRun", "run_loop", "one_sample_defect", "compare", "check_request", "Validation", "validate_mujoco",
           "report_markdown", "SPLIT_TOL", "STRIPPED"]

#: elements removed from the URDF before MuJoCo reads it (meshes are ``package://``; Gazebo/ROS tags)
STRIPPED = ("visual", "collision", "gazebo", "transmission")
#: the references of the C library and of ``fxtsym simulate`` "part" where x_r or dx_r differ by more than this
SPLIT_TOL = 1e-9


def missing_mujoco() -> str:
    """Empty if MuJoCo and adam import, else what to install (one line).

    Returns
    -------
    str
    """
    from fxtsym.models.urdf import EXTRA, missing_extra

    try:
        importlib.import_module("mujoco")
    except ImportError as exc:
        return f"validate --plant mujoco needs MuJoCo ({exc.name or exc}): {EXTRA}"
    return missing_extra()


def mujoco_urdf(arm) -> str:
    """The URDF text MuJoCo reads for ``arm``: fxtsym's frozen text without meshes, with the compiler options.

    Parameters
    ----------
    arm : fxtsym.models.urdf.UrdfArm

    Returns
    -------
    str
        ``<robot>`` with the joints that are not controlled fixed (:func:`fxtsym.models.urdf._urdf_text`),
        :data:`STRIPPED` removed and a ``<mujoco><compiler .../></mujoco>`` element first.
    """
    from fxtsym.models.urdf import _urdf_text

    root = ET.fromstring(_urdf_text(arm))
    for parent in [root, *root.iter()]:
        for tag in STRIPPED:
            for e in parent.findall(tag):
                parent.remove(e)
    for e in root.findall("mujoco"):
        root.remove(e)
    mj = ET.Element("mujoco")
    ET.SubElement(mj, "compiler", discardvisual="true", fusestatic="false", balanceinertia="false",
                  inertiafromgeom="false", angle="radian", autolimits="true")
    root.insert(0, mj)
    return ET.tostring(root, encoding="unicode")


@dataclass
class MujocoPlant:
    """A MuJoCo model of a scenario's URDF arm, its data, and where each controlled joint lives in it.

    Attributes
    ----------
    model : mujoco.MjModel
    data : mujoco.MjData
    joints : tuple of str
        The scenario's controlled joints, in its order.
    qadr, vadr : numpy.ndarray
        ``qpos`` and ``qvel``/``qfrc`` indices of each joint (scenario order).
    mujoco_joints : tuple of str
        MuJoCo's joints in its own order.
    substeps : int
        MuJoCo steps per control sample (``timestep = dt / substeps``).
    dt : float
        Control sample time [s].
    """

    model: object
    data: object
    joints: tuple
    qadr: np.ndarray
    vadr: np.ndarray
    mujoco_joints: tuple
    substeps: int
    dt: float

    @property
    def n(self) -> int:
        """Controlled joints."""
        return len(self.joints)

    @property
    def same_order(self) -> bool:
        """Whether MuJoCo's joint order is the scenario's."""
        return self.mujoco_joints == self.joints and list(self.vadr) == list(range(self.n))

    def set_state(self, q, dq, t: float = 0.0) -> None:
        """Set ``q, dq`` (scenario order) and the time, zero every applied force, and run ``mj_forward``.

        Parameters
        ----------
        q, dq : array_like
            Joint positions [rad] and rates [rad/s].
        t : float
            Time [s].
        """
        import mujoco

        d = self.data
        d.qpos[self.qadr] = np.asarray(q, dtype=float)
        d.qvel[self.vadr] = np.asarray(dq, dtype=float)
        d.qfrc_applied[:] = 0.0
        d.time = float(t)
        mujoco.mj_forward(self.model, d)

    def state(self) -> tuple:
        """``(q, dq)`` in the scenario's order (copies).

        Returns
        -------
        tuple of numpy.ndarray
        """
        return self.data.qpos[self.qadr].copy(), self.data.qvel[self.vadr].copy()


def mujoco_plant(scenario, *, substeps: int = 1, dt: float | None = None, edit_model=None) -> MujocoPlant:
    """Load the scenario's URDF robot into MuJoCo, configured as the module docstring says.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        A URDF scenario (``[plant] urdf``).
    substeps : int
        MuJoCo RK4 steps per control sample.
    dt : float, optional
        Control sample time [s] (default ``[sim] dt``).
    edit_model : callable, optional
        ``edit_model(model)`` changes the ``MjModel`` after the configuration (a planted error: a heavier
        link, added damping); ``mj_setConst`` runs after it.

    Returns
    -------
    MujocoPlant

    Raises
    ------
    ValueError
        MuJoCo does not read the URDF, or its joints are not the scenario's controlled joints (one hinge
        each, nothing else moving).
    """
    import mujoco

    from fxtsym.models.urdf import UrdfArm

    arm = UrdfArm.from_plant(scenario.plant)
    dt = float(scenario.sim.dt if dt is None else dt)
    try:
        model = mujoco.MjModel.from_xml_string(mujoco_urdf(arm))
    except ValueError as exc:
        raise ValueError(f"MuJoCo cannot read {arm.path} (visual and collision removed): "
                         f"{' '.join(str(exc).split())}") from None
    names = tuple(model.joint(i).name for i in range(model.njnt))
    missing = [j for j in arm.joints if j not in names]
    extra = [j for j in names if j not in arm.joints]
    if missing or extra or model.nv != arm.n:
        raise ValueError(f"MuJoCo's model of {arm.path} has joints {list(names)} (nv = {model.nv}); the scenario "
                         f"controls {list(arm.joints)} (missing {missing}, extra {extra})")
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in arm.joints]
    bad = [j for j, i in zip(arm.joints, ids) if model.jnt_type[i] != mujoco.mjtJoint.mjJNT_HINGE]
    if bad:
        raise ValueError(f"MuJoCo made {bad} of {arm.path} other than hinge joints")
    o = model.opt
    o.timestep = dt / substeps
    o.integrator = mujoco.mjtIntegrator.mjINT_RK4
    o.gravity[:] = (0.0, 0.0, -float(scenario.plant.gravity))
    o.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT) | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    o.wind[:] = 0.0
    o.magnetic[:] = 0.0
    o.density = 0.0
    o.viscosity = 0.0
    model.dof_damping[:] = 0.0
    model.dof_armature[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    model.jnt_stiffness[:] = 0.0
    model.jnt_limited[:] = 0
    model.body_gravcomp[:] = 0.0
    if edit_model is not None:
        edit_model(model)
    data = mujoco.MjData(model)
    mujoco.mj_setConst(model, data)
    qadr = np.array([model.jnt_qposadr[i] for i in ids], dtype=int)
    vadr = np.array([model.jnt_dofadr[i] for i in ids], dtype=int)
    plant = MujocoPlant(model, data, tuple(arm.joints), qadr, vadr, names, int(substeps), dt)
    plant.set_state(scenario.sim.q0, scenario.sim.dq0)
    return plant


def _full_mass(model, data) -> np.ndarray:
    """Dense ``M(q)`` of MuJoCo (``mj_fullM``: ``(m, d, dst)`` from 4.0, ``(m, dst, qM)`` before)."""
    import mujoco

    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)
    return M


def model_agreement(scenario, plant: MujocoPlant, *, configurations: int = 6, seed: int = 0) -> dict:
    """MuJoCo's ``M`` and ``C dq + G`` against fxtsym's model, at ``q0`` and random states inside the bounds.

    fxtsym's terms are :func:`fxtsym.models.urdf.export_urdf_model`'s ``dynamics`` Function (adam's CRBA and
    RNEA terms, the Christoffel ``C``); MuJoCo's are ``mj_fullM`` and ``qfrc_bias`` after ``mj_forward``.
    The random states: ``q`` uniform in the scenario's bounds at ``t = 0`` (``q0`` where a bound is not
    finite, with ``+-0.5`` rad), ``dq`` uniform in ``[-1, 1]`` rad/s.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    plant : MujocoPlant
        Its state is left at ``q0, dq0``.
    configurations : int
        States compared (the first is ``q0`` with ``dq = 0``: gravity alone).
    seed : int
        Of ``numpy.random.default_rng``.

    Returns
    -------
    dict
        ``max_abs_M_diff``, ``max_abs_bias_diff``, ``max_abs_gravity_diff`` (at ``dq = 0``), the scales
        ``max_abs_M``, ``max_abs_bias``, and ``relative_M_diff``, ``relative_bias_diff``, ``configurations``.
    """
    from fxtsym.models.urdf import UrdfArm, export_urdf_model

    dyn = export_urdf_model(UrdfArm.from_plant(scenario.plant)).functions["dynamics"]
    rng = np.random.default_rng(seed)
    n = plant.n
    q0 = np.asarray(scenario.sim.q0, dtype=float)
    lo, hi = _bounds_at(scenario, 0.0)
    lo = np.where(np.isfinite(lo), lo, q0 - 0.5)
    hi = np.where(np.isfinite(hi), hi, q0 + 0.5)
    dM = db = dg = sM = sb = 0.0
    for k in range(configurations):
        q, dq = (q0, np.zeros(n)) if k == 0 else (rng.uniform(lo, hi), rng.uniform(-1.0, 1.0, n))
        plant.set_state(q, dq)
        Mm = _full_mass(plant.model, plant.data)[np.ix_(plant.vadr, plant.vadr)]
        bm = plant.data.qfrc_bias[plant.vadr].copy()
        M, C, G, _ = (np.asarray(v, dtype=float) for v in dyn(q, dq))
        b = C @ dq + G.ravel()
        dM, db = max(dM, float(np.abs(Mm - M).max())), max(db, float(np.abs(bm - b).max()))
        if k == 0:
            dg = float(np.abs(bm - b).max())
        sM, sb = max(sM, float(np.abs(M).max())), max(sb, float(np.abs(b).max()))
    plant.set_state(scenario.sim.q0, scenario.sim.dq0)
    return {"configurations": configurations, "max_abs_M_diff": dM, "max_abs_bias_diff": db,
            "max_abs_gravity_diff": dg, "max_abs_M": sM, "max_abs_bias": sb,
            "relative_M_diff": dM / sM if sM else None, "relative_bias_diff": db / sb if sb else None}


def _bounds_at(scenario, t: float) -> tuple:
    """``(lower, upper)`` of the scenario's safety set at ``t`` (:func:`fxtsym.laws.controllers.bounds_sx`)."""
    import casadi as ca

    from fxtsym.laws.controllers import bounds_sx

    ts = ca.SX.sym("t")
    b = bounds_sx(ts, scenario)
    f = ca.Function("bounds", [ts], [b["lower"], b["upper"]])
    lo, hi = f(float(t))
    return np.asarray(lo, dtype=float).ravel(), np.asarray(hi, dtype=float).ravel()


# ----------------------------------------------------------------------------- the C library

_STRUCT = re.compile(r"typedef\s+struct\s*\{(.*?)\}\s*(\w+)\s*;", re.S)
_FIELD = re.compile(r"^\s*(\w+)\s+(\w+)\s*(?:\[\s*(\d+)\s*\])?\s*;", re.M)


def _structs(cdef: str) -> dict:
    """``name -> ctypes.Structure`` of every ``typedef struct`` of a cdef header (double fields, nested structs)."""
    out = {}
    for body, name in _STRUCT.findall(cdef):
        fields = []
        for typ, fname, dim in _FIELD.findall(body):
            base = ctypes.c_double if typ == "double" else out.get(typ)
            if base is None:
                raise ValueError(f"cannot map the field type {typ!r} of struct {name} in the cdef header")
            fields.append((fname, base * int(dim) if dim else base))
        out[name] = type(name, (ctypes.Structure,), {"_fields_": fields})
    return out


class CController:
    """The exported C controller, loaded with :mod:`ctypes` (layouts from its ``<prefix>_cdef.h``).

    Parameters
    ----------
    out_dir : path
        A built export directory (``fxtsym export-c --build``): ``lib<prefix>.so`` and ``<prefix>_cdef.h``.
    prefix : str
        The C prefix (``fxtsym_fxt``).

    Attributes
    ----------
    library : pathlib.Path
    n, m : int
        Joints and task axes (from the state and input layouts: ``len(tau)``, ``len(x_r)``).
    status_names : dict
        Status code -> name (``OK``, ``E_OUTSIDE``, ...).
    """

    def __init__(self, out_dir, prefix: str):
        out_dir = Path(out_dir)
        self.prefix, self.library = prefix, out_dir / f"lib{prefix}.so"
        cdef = (out_dir / f"{prefix}_cdef.h").read_text()
        for fn in ("init", "scenario_inputs", "scenario_force", "step_update", "eval", "status_string"):
            if f"{prefix}_{fn}(" not in cdef:
                raise ValueError(f"{out_dir / (prefix + '_cdef.h')} declares no {prefix}_{fn}")
        S = _structs(cdef)
        self.State, self.Inputs, self.Outputs = S[f"{prefix}_state"], S[f"{prefix}_inputs"], S[f"{prefix}_outputs"]
        self.status_names = {int(v): k[len(prefix) + 1:] for k, v in
                             re.findall(rf"({prefix.upper()}_\w+)\s*=\s*(\d+)", cdef)}
        lib = ctypes.CDLL(str(self.library.resolve()))
        P, D, I = ctypes.POINTER, ctypes.c_double, ctypes.c_int
        pd = P(D)
        sig = {"init": [P(self.State)], "scenario_inputs": [D, P(self.Inputs)], "scenario_force": [D, pd],
               "step_update": [D, D, pd, pd, pd, P(self.Inputs), P(self.State), pd],
               "eval": [D, pd, pd, pd, P(self.Inputs), P(self.State), P(self.Outputs)]}
        for name, args in sig.items():
            f = getattr(lib, f"{prefix}_{name}")
            f.argtypes, f.restype = args, I
            setattr(self, f"_{name}", f)
        self._status_string = getattr(lib, f"{prefix}_status_string")
        self._status_string.argtypes, self._status_string.restype = [I], ctypes.c_char_p
        self._lib = lib
        probe = self.Outputs()
        self.n, self.m = len(probe.tau), len(probe.x_r)

    def status_string(self, status: int) -> str:
        """The library's description of a status code.

        Parameters
        ----------
        status : int

        Returns
        -------
        str
        """
        return self._status_string(int(status)).decode()

    def status_name(self, status: int) -> str:
        """``OK``, ``E_OUTSIDE``, ... of a status code.

        Parameters
        ----------
        status : int

        Returns
        -------
        str
        """
        return self.status_names.get(int(status), str(status))

    @property
    def ok(self) -> tuple:
        """The codes whose ``tau`` is valid (``OK``, ``SATURATED``)."""
        return tuple(k for k, v in self.status_names.items() if v in ("OK", "SATURATED"))


# ----------------------------------------------------------------------------- the loop

@dataclass
class LoopRun:
    """The MuJoCo + C closed loop on the samples ``t_k`` (arrays of ``K + 1`` rows; ``K = N`` unless stopped).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s].
    q, dq : numpy.ndarray
        MuJoCo's joint positions and rates at ``t_k`` (scenario order).
    tau : numpy.ndarray
        ``_step_update``'s torque held over ``[t_k, t_k+1)`` (the last row: ``_eval``'s at ``t_K``) [N m].
    fe : numpy.ndarray
        The measured ``tau_e(t_k)`` (the library's ``_scenario_force``) [N m].
    x_r, dx_r, x_d, lower, upper : numpy.ndarray
        The library's reference and its rate, the desired trajectory and the safety set at ``t_k`` (``_eval``).
    status : numpy.ndarray
        ``_step_update``'s status per sample (the last: ``_eval``'s).
    failure : dict or None
        The first sample whose status is not OK/SATURATED or whose state is not finite (the loop stops there).
    wall_s : float
        Wall time of the loop [s].
    tau_eval_diff : float
        ``max |tau(_eval) - tau(_step_update)|`` over the samples (the header's one-contract claim).
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    fe: np.ndarray
    x_r: np.ndarray
    dx_r: np.ndarray
    x_d: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    status: np.ndarray
    failure: dict | None = None
    wall_s: float = 0.0
    tau_eval_diff: float = 0.0

    def __len__(self) -> int:
        return len(self.t)


def _force_function(scenario):
    """``t -> tau_e(t)`` of the scenario (fxtsym's translation of ``[admittance] fe``), as a CasADi Function."""
    import casadi as ca

    from fxtsym.models.admittance import human_force_sx

    t = ca.SX.sym("t")
    return ca.Function("tau_e", [t], [human_force_sx(t, scenario.admittance)[:scenario.m]])


def run_loop(scenario, ctl: CController, plant: MujocoPlant, *, t_final: float | None = None) -> LoopRun:
    """Run the C controller on the MuJoCo plant from ``[sim] q0, dq0`` (the module docstring's loop).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    ctl : CController
    plant : MujocoPlant
        Reset to ``q0, dq0`` first.
    t_final : float, optional
        Default ``[sim] t_final``; a multiple of ``plant.dt``.

    Returns
    -------
    LoopRun
    """
    import mujoco

    dt = plant.dt
    t_final = float(scenario.sim.t_final if t_final is None else t_final)
    N = int(round(t_final / dt))
    n, m = ctl.n, ctl.m
    model, data, vadr = plant.model, plant.data, plant.vadr
    force = _force_function(scenario)
    hold = np.zeros(n)
    t = np.arange(N + 1) * dt
    Q, DQ, TAU, FE = (np.full((N + 1, n), np.nan) for _ in range(4))
    XR, DXR, XD, LO, UP = (np.full((N + 1, m), np.nan) for _ in range(5))
    ST = np.full(N + 1, -1, dtype=int)
    s, inp, out = ctl.State(), ctl.Inputs(), ctl.Outputs()
    q, dq, fe, tau = (np.zeros(k) for k in (n, n, m, n))
    pq, pdq, pfe, ptau = (a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in (q, dq, fe, tau))
    ps, pin, pout = ctypes.byref(s), ctypes.byref(inp), ctypes.byref(out)
    o_tau, o_xr, o_dxr, o_xd, o_lo, o_up = (np.ctypeslib.as_array(getattr(out, k))
                                            for k in ("tau", "x_r", "dx_r", "x_d", "lower", "upper"))
    ok = ctl.ok

    clock, half = [0.0], plant.model.opt.timestep / 2

    def applied(model_, data_):  # every RK4 stage: the held torque and the human torque at the stage's time
        # the stage's offset in the sample snapped to the RK4 grid (multiples of h/2), added to t_k as fxtsym's
        # RK4 does: MuJoCo's time summed over the substeps can end an ulp before t_k+1, which puts a force
        # that switches exactly at t_k+1 on the other side of its jump
        tk = clock[0]
        ts = tk + round((data_.time - tk) / half) * half
        data_.qfrc_applied[vadr] = hold + np.asarray(force(ts), dtype=float).ravel()

    plant.set_state(scenario.sim.q0, scenario.sim.dq0)
    st = ctl._init(ps)
    failure = None if st in ok else {"k": 0, "t": 0.0, "status": int(st), "name": ctl.status_name(st),
                                     "message": f"_init: {ctl.status_string(st)}"}
    tau_diff, K = 0.0, N
    t0 = time.perf_counter()
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(applied)
    try:
        for k in range(N + 1):
            tk = float(t[k])
            q[:] = data.qpos[plant.qadr]
            dq[:] = data.qvel[vadr]
            Q[k], DQ[k] = q, dq
            if not (np.isfinite(q).all() and np.isfinite(dq).all()):
                failure = {"k": k, "t": tk, "status": None, "name": "NONFINITE_STATE",
                           "message": f"MuJoCo's state is not finite at t = {tk:g} s"}
                K = k
                break
            ctl._scenario_force(tk, pfe)
            ctl._scenario_inputs(tk, pin)
            se = ctl._eval(tk, pq, pdq, pfe, pin, ps, pout)
            FE[k], XR[k], DXR[k], XD[k], LO[k], UP[k] = fe, o_xr, o_dxr, o_xd, o_lo, o_up
            if k == N:
                TAU[k], ST[k] = o_tau, se
                break
            su = ctl._step_update(tk, dt, pq, pdq, pfe, pin, ps, ptau)
            TAU[k], ST[k] = tau, su
            if su not in ok:
                failure = {"k": k, "t": tk, "status": int(su), "name": ctl.status_name(su),
                           "message": f"_step_update at t = {tk:g} s: {ctl.status_string(su)}"}
                K = k
                break
            tau_diff = max(tau_diff, float(np.abs(o_tau - tau).max()))
            hold[:] = tau
            clock[0] = tk
            for _ in range(plant.substeps):
                mujoco.mj_step(model, data)
            data.time = float(t[k + 1])  # the sample clock, not the sum of the substeps
    finally:
        mujoco.set_mjcb_control(previous)
    wall = time.perf_counter() - t0
    sl = slice(0, K + 1)
    return LoopRun(t[sl], Q[sl], DQ[sl], TAU[sl], FE[sl], XR[sl], DXR[sl], XD[sl], LO[sl], UP[sl], ST[sl], failure,
                   wall, tau_diff)


def one_sample_defect(scenario, run: LoopRun, substeps: int) -> dict:
    """From each of MuJoCo's states, fxtsym's plant over one sample with the same torque: the plant's own error.

    fxtsym's plant is (eq1) of :func:`fxtsym.models.urdf.export_urdf_model` (``M ddq + C dq + G = tau +
    tau_e(t)``), integrated by classical RK4 with ``substeps`` steps over ``[t_k, t_k + dt)``, ``tau_k`` held,
    ``tau_e(t)`` at the stage times: the scheme MuJoCo ran. The difference to MuJoCo's state at ``t_k+1``
    is the two plants' disagreement over one sample, without the closed loop's growth.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    run : LoopRun
    substeps : int

    Returns
    -------
    dict
        ``max_abs_q`` [rad], ``max_abs_dq`` [rad/s], ``samples``.
    """
    import casadi as ca

    from fxtsym.models.admittance import human_force_sx
    from fxtsym.models.urdf import UrdfArm, export_urdf_model

    K = len(run) - 1
    if K < 1:
        return {"max_abs_q": None, "max_abs_dq": None, "samples": 0}
    dyn = export_urdf_model(UrdfArm.from_plant(scenario.plant)).functions["dynamics"]
    n, dt = run.q.shape[1], float(run.t[1] - run.t[0])
    Y, p, s = ca.SX.sym("Y", 2 * n), ca.SX.sym("p", n + 1), ca.SX.sym("s")
    M, C, G, _ = dyn(Y[:n], Y[n:])
    fe = human_force_sx(p[n] + s, scenario.admittance)[:n]
    ode = ca.vertcat(Y[n:], ca.solve(M, p[:n] + fe - C @ Y[n:] - G))
    F = ca.integrator("plant", "rk", {"x": Y, "p": p, "t": s, "ode": ode}, 0.0, dt,
                      {"number_of_finite_elements": int(substeps), "simplify": True}).expand()
    X0 = np.hstack([run.q[:K], run.dq[:K]]).T
    P = np.vstack([run.tau[:K].T, run.t[:K][None, :]])
    Xf = np.asarray(F.map(K)(x0=X0, p=P)["xf"])
    dq_ = np.abs(Xf[:n] - run.q[1:K + 1].T)
    ddq_ = np.abs(Xf[n:] - run.dq[1:K + 1].T)
    return {"max_abs_q": float(dq_.max()), "max_abs_dq": float(ddq_.max()), "samples": K}


def _rms(a, axis=0):
    return np.sqrt(np.mean(np.square(a), axis=axis))


def compare(run: LoopRun, res, joints=None) -> dict:
    """The MuJoCo + C loop against ``fxtsym simulate``'s run on the common samples.

    Parameters
    ----------
    run : LoopRun
    res : fxtsym.sim.SimResult
        The same scenario, controller, ``dt`` and ``t_final`` (``x = q`` in joint space).
    joints : sequence of str, optional
        Names for the per-joint table.

    Returns
    -------
    dict
        ``joints``, per joint (lists): ``q_diff_max``, ``q_diff_rms`` [rad], ``x_r_diff_max`` [rad],
        ``rmse_x_r`` and ``rmse_x_d`` of both runs (``{"mujoco": [...], "fxtsym": [...]}``),
        ``dx_r_diff_max`` [rad/s], ``max_abs_tau`` of both, ``tau_diff_max``; scalars ``q_diff_max_all``,
        ``references_part_t`` (first ``t_k`` where ``x_r`` or ``dx_r`` of the two differ by more than
        :data:`SPLIT_TOL`, ``None`` if never), ``q_diff_max_before_part`` (samples before it),
        ``tau_diff_max_before_part`` [N m];
        ``constraints`` (``held_mujoco``, ``min_margin_mujoco``, ``first_violation_t``, ``held_fxtsym``,
        ``min_margin_fxtsym``, ``bounds_diff_max``: the library's bounds against fxtsym's evaluation),
        ``samples``.
    """
    K = min(len(run), len(res.t))
    joints = list(joints) if joints is not None else [f"q{i + 1}" for i in range(run.q.shape[1])]
    qm, qf = run.q[:K], res.q[:K]
    dq = np.abs(qm - qf)
    dxr = np.abs(run.x_r[:K] - res.x_r[:K])
    ddxr = np.abs(run.dx_r[:K] - res.dx_r[:K])
    part = np.flatnonzero(np.maximum(dxr.max(axis=1), ddxr.max(axis=1)) > SPLIT_TOL)
    kp = int(part[0]) if part.size else K
    lo, hi = res.lower[:K], res.upper[:K]  # fxtsym's evaluation of the scenario's bounds on the grid
    marg_m = np.minimum(qm - lo, hi - qm)
    marg_f = np.minimum(qf - lo, hi - qf)
    bad = np.flatnonzero((marg_m <= 0).any(axis=1))
    bounds_diff = float(max(np.abs(run.lower[:K] - lo).max(), np.abs(run.upper[:K] - hi).max()))
    return {
        "samples": int(K), "joints": joints,
        "q_diff_max": dq.max(axis=0).tolist(), "q_diff_rms": _rms(qm - qf).tolist(),
        "q_diff_max_all": float(dq.max()),
        "x_r_diff_max": dxr.max(axis=0).tolist(), "dx_r_diff_max": ddxr.max(axis=0).tolist(),
        "references_part_t": float(run.t[kp]) if part.size else None,
        "q_diff_max_before_part": float(dq[:kp].max()) if kp else 0.0,
        "rmse_x_r": {"mujoco": _rms(qm - run.x_r[:K]).tolist(), "fxtsym": _rms(qf - res.x_r[:K]).tolist()},
        "rmse_x_d": {"mujoco": _rms(qm - run.x_d[:K]).tolist(), "fxtsym": _rms(qf - res.x_d[:K]).tolist()},
        "max_abs_tau": {"mujoco": np.abs(run.tau[:K]).max(axis=0).tolist(),
                        "fxtsym": np.abs(res.tau[:K]).max(axis=0).tolist()},
        "tau_diff_max": np.abs(run.tau[:K] - res.tau[:K]).max(axis=0).tolist(),
        "tau_diff_max_before_part": float(np.abs(run.tau[:kp] - res.tau[:kp]).max()) if kp else 0.0,
        "constraints": {"held_mujoco": bool(bad.size == 0), "min_margin_mujoco": float(marg_m.min()),
                        "first_violation_t": float(run.t[bad[0]]) if bad.size else None,
                        "held_fxtsym": bool((marg_f > 0).all()), "min_margin_fxtsym": float(marg_f.min()),
                        "bounds_diff_max": bounds_diff},
    }


# ----------------------------------------------------------------------------- the whole validation

def check_request(scenario, controller: str, *, t_final: float | None = None, n_sub: int = 1,
                  substeps: int | None = None) -> list:
    """Every reason why ``validate --plant mujoco`` cannot run this request (one line each), before any work.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    controller : str
    t_final : float, optional
        Default ``[sim] t_final``.
    n_sub : int
        RK4 steps per sample of ``fxtsym simulate``.
    substeps : int, optional
        MuJoCo steps per sample (default ``n_sub``).

    Returns
    -------
    list of str
    """
    out = []
    if not scenario.plant.urdf:
        return [f"validate --plant mujoco needs a URDF robot ([plant] urdf, joints, tip); this scenario is a "
                f"planar {scenario.plant.n}-link arm"]
    why = missing_mujoco()
    if why:
        out.append(why)
    dt = float(scenario.sim.dt)
    tf = float(scenario.sim.t_final if t_final is None else t_final)
    N = round(tf / dt) if math.isfinite(tf) else 0
    if not (math.isfinite(tf) and tf > 0 and N >= 1 and abs(N * dt - tf) <= 1e-9 * tf):
        out.append(f"--t-final must be a positive multiple of [sim] dt = {dt:g} s, got {tf:g}")
    for opt, v in (("--n-sub", n_sub), ("--substeps", substeps)):
        if v is not None and not (isinstance(v, int) and v >= 1):
            out.append(f"{opt} must be an integer >= 1, got {v!r}")
    if scenario.perturbation.active:
        out.append("[perturbation] is set: validate compares the nominal URDF arm in MuJoCo with fxtsym's; remove "
                   "the [perturbation] table")
    from fxtsym.laws.controllers import validate

    out += validate(controller, scenario, scenario.controller)
    return out


@dataclass
class Validation:
    """What :func:`validate_mujoco` computed.

    Attributes
    ----------
    report : dict
        Written as ``validate-<controller>.json`` (see :func:`validate_mujoco`).
    run : LoopRun
        The MuJoCo + C loop.
    reference : fxtsym.sim.SimResult
        ``fxtsym simulate``'s run.
    plant : MujocoPlant
    """

    report: dict
    run: LoopRun = field(repr=False)
    reference: object = field(repr=False)
    plant: MujocoPlant = field(repr=False)


def validate_mujoco(scenario, controller: str, c_dir, *, t_final: float | None = None, n_sub: int = 1,
                    substeps: int | None = None, cc: str | None = None, compile="auto", build: bool = True,
                    edit_model=None, reference=None, configurations: int = 6) -> Validation:
    """Export and build the C controller, run it on MuJoCo, and compare with ``fxtsym simulate`` (module docstring).

    Order: the checks (:func:`check_request`), ``fxtsym simulate``'s run (which refuses an infeasible
    initial state or reference before the long work), the export and the build into ``c_dir``, MuJoCo's
    model and :func:`model_agreement`, the loop (:func:`run_loop`), :func:`one_sample_defect`, :func:`compare`.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        A URDF scenario without ``[perturbation]``.
    controller : str
        Registry name.
    c_dir : path
        Where the C library is exported and built (``fxtsym export-c --build``; files overwritten).
    t_final : float, optional
        Default ``[sim] t_final``.
    n_sub : int
        RK4 steps per sample of ``fxtsym simulate`` (its ZOH default is 1).
    substeps : int, optional
        MuJoCo RK4 steps per sample (default ``n_sub``: the same scheme on both sides).
    cc : str, optional
        C compiler (see :func:`fxtsym.codegen.find_compiler`).
    compile : bool or "auto"
        Compile ``fxtsym simulate``'s loop (see :func:`fxtsym.sim.simulate`).
    build : bool
        ``False``: use the library already built in ``c_dir`` (no export, no build).
    edit_model : callable, optional
        See :func:`mujoco_plant` (a planted error).
    reference : fxtsym.sim.SimResult, optional
        ``fxtsym simulate``'s run, if already computed (same scenario, controller, ``dt``, ``t_final``, ``n_sub``).
    configurations : int
        States of :func:`model_agreement`.

    Returns
    -------
    Validation
        Its ``report`` holds ``controller``, ``plant``, ``mujoco_version``, ``robot``, ``joints``,
        ``mujoco_joints``, ``joint_order_matches``, ``dt``, ``t_final``, ``n_sub``, ``substeps``,
        ``library``, ``model_agreement``, ``force_diff_max`` (the library's ``tau_e(t_k)`` against
        fxtsym's), ``one_sample_defect``, ``comparison`` (:func:`compare`), ``status`` (samples, the first
        failure), ``tau_eval_diff``, ``wall_s`` (per stage) and ``notes``.

    Raises
    ------
    ValueError
        :func:`check_request`'s problems (one line, joined), MuJoCo's model not the scenario's arm, a failed
        build (:class:`fxtsym.codegen.ExportError`).
    fxtsym.config.ConfigError
        ``fxtsym simulate``'s own refusals (initial state outside the constraints, ...).
    """
    import mujoco

    from fxtsym._io import report_set
    from fxtsym.codegen import CompileError, ExportError, build_example, export_c, prefix_of
    from fxtsym.models.admittance import human_force
    from fxtsym.models.urdf import UrdfArm
    from fxtsym.sim import SimulationError, simulate

    substeps = n_sub if substeps is None else substeps
    problems = check_request(scenario, controller, t_final=t_final, n_sub=n_sub, substeps=substeps)
    if problems:
        raise ValueError("; ".join(problems))
    t_final = float(scenario.sim.t_final if t_final is None else t_final)
    wall, notes = {}, []
    if scenario.sim.control != "zoh":
        notes.append(f"[sim] control = {scenario.sim.control!r}: validated under ZOH (the C library is a sampled "
                     "controller)")
    t0 = time.perf_counter()
    if reference is None:
        try:
            reference = simulate(scenario, controller, control="zoh", t_final=t_final, n_sub=n_sub, compile=compile)
        except SimulationError as exc:
            if exc.partial is None:
                raise
            reference = exc.partial
            notes.append(f"fxtsym simulate stopped: {exc}")
    wall["simulate"] = time.perf_counter() - t0
    c_dir, prefix = Path(c_dir), prefix_of(controller)
    if build:
        t0 = time.perf_counter()
        with report_set(c_dir, "export", option="--out"):
            export_c(controller, scenario, c_dir, force=True)
        wall["export"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            build_example(c_dir, cc=cc)
        except CompileError as exc:
            raise ExportError(f"the shipped Makefile failed in {str(c_dir)!r}: {exc}") from None
        wall["build"] = time.perf_counter() - t0
    elif not (c_dir / f"lib{prefix}.so").is_file():
        raise ValueError(f"{c_dir} holds no built lib{prefix}.so (build=False)")
    ctl = CController(c_dir, prefix)
    plant = mujoco_plant(scenario, substeps=substeps, edit_model=edit_model)
    agreement = model_agreement(scenario, plant, configurations=configurations)
    run = run_loop(scenario, ctl, plant, t_final=t_final)
    wall["mujoco_loop"] = run.wall_s
    t0 = time.perf_counter()
    defect = one_sample_defect(scenario, run, substeps)
    wall["one_sample_defect"] = time.perf_counter() - t0
    cmp = compare(run, reference, plant.joints)
    fe_ref = human_force(run.t, scenario.admittance)[:, :scenario.m]
    report = {
        "controller": controller, "plant": "mujoco", "mujoco_version": mujoco.__version__,
        "robot": UrdfArm.from_plant(scenario.plant).path,
        "joints": list(plant.joints), "mujoco_joints": list(plant.mujoco_joints),
        "joint_order_matches": plant.same_order, "dt": plant.dt, "t_final": t_final, "n_sub": n_sub,
        "substeps": substeps, "mujoco_timestep": plant.model.opt.timestep,
        "library": str(ctl.library), "model_agreement": agreement,
        "force_diff_max": float(np.abs(run.fe - fe_ref).max()), "one_sample_defect": defect,
        "comparison": cmp,
        "status": {"samples": int(len(run) - 1), "completed": run.failure is None, "first_failure": run.failure},
        "tau_eval_diff": run.tau_eval_diff, "wall_s": wall, "notes": notes,
    }
    return Validation(report, run, reference, plant)


def _fmt(v, spec=".3g") -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return format(v, spec)


def report_markdown(report: dict) -> str:
    """``validate-<controller>.md``: the report of :func:`validate_mujoco` as Markdown.

    Parameters
    ----------
    report : dict
        :attr:`Validation.report`.

    Returns
    -------
    str
    """
    c, a, d = report["comparison"], report["model_agreement"], report["one_sample_defect"]
    k = c["constraints"]
    L = [f"# MuJoCo validation of the exported C controller `{report['controller']}`", "",
         f"MuJoCo {report['mujoco_version']} runs the scenario's URDF ({report['robot']}, joints "
         f"{', '.join(report['joints'])}) as the plant; the controller is the C library {report['library']} "
         f"(`fxtsym export-c --build`), called every dt = {report['dt']:g} s (init, then per sample: "
         f"`_scenario_force`, `_scenario_inputs`, `_step_update`; tau held over the sample). "
         f"MuJoCo: RK4, timestep {report['mujoco_timestep']:g} s ({report['substeps']} per sample), the human "
         f"torque at every RK4 stage's time. Compared with `fxtsym simulate` (ZOH, RK4 with {report['n_sub']} "
         f"step(s) per sample) over {report['t_final']:g} s.", "",
         "## The plants before the loop", "",
         f"* MuJoCo's joint order is the scenario's: {_fmt(report['joint_order_matches'])} "
         f"(MuJoCo: {', '.join(report['mujoco_joints'])}).",
         f"* Mass matrix (mj_fullM) against fxtsym's M(q), {a['configurations']} states: max |diff| "
         f"{_fmt(a['max_abs_M_diff'])} (max |M| {_fmt(a['max_abs_M'])}).",
         f"* Bias qfrc_bias against C(q, dq) dq + G(q): max |diff| {_fmt(a['max_abs_bias_diff'])} N m "
         f"(max |bias| {_fmt(a['max_abs_bias'])} N m; gravity alone at q0: {_fmt(a['max_abs_gravity_diff'])}).",
         f"* One sample of fxtsym's plant from each of MuJoCo's states with MuJoCo's torque: max |q diff| "
         f"{_fmt(d['max_abs_q'])} rad, max |dq diff| {_fmt(d['max_abs_dq'])} rad/s ({d['samples']} samples).",
         f"* The library's tau_e(t_k) against fxtsym's human_force: max |diff| {_fmt(report['force_diff_max'])}; "
         f"the library's bounds against fxtsym's: {_fmt(k['bounds_diff_max'])}.", "",
         "## The closed loops", "",
         f"Status: {report['status']['samples']} samples, "
         + ("every one OK." if report["status"]["completed"] else
            f"stopped: {report['status']['first_failure']['message']}."), "",
         "| joint | max abs q diff [rad] | RMS q diff [rad] | max abs x_r diff [rad] | RMSE vs x_r MuJoCo | "
         "RMSE vs x_r fxtsym | RMSE vs x_d MuJoCo | RMSE vs x_d fxtsym | max abs tau MuJoCo [N m] | "
         "max abs tau fxtsym [N m] |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for i, j in enumerate(c["joints"]):
        L.append(f"| {j} | {_fmt(c['q_diff_max'][i])} | {_fmt(c['q_diff_rms'][i])} | {_fmt(c['x_r_diff_max'][i])} | "
                 f"{_fmt(c['rmse_x_r']['mujoco'][i])} | {_fmt(c['rmse_x_r']['fxtsym'][i])} | "
                 f"{_fmt(c['rmse_x_d']['mujoco'][i])} | {_fmt(c['rmse_x_d']['fxtsym'][i])} | "
                 f"{_fmt(c['max_abs_tau']['mujoco'][i], '.4g')} | {_fmt(c['max_abs_tau']['fxtsym'][i], '.4g')} |")
    part = c["references_part_t"]
    L += ["",
          f"* max |q_mujoco - q_fxtsym| over every joint and sample: {_fmt(c['q_diff_max_all'])} rad; "
          f"max |tau_mujoco - tau_fxtsym| {_fmt(max(c['tau_diff_max']))} N m "
          f"({_fmt(c['tau_diff_max_before_part'])} N m until the references part).",
          ("* The two references x_r, dx_r (the library's, fxtsym simulate's) never differ by more than "
           f"{SPLIT_TOL:g} rad." if part is None else
           f"* The references part (x_r or dx_r > {SPLIT_TOL:g}) at t = {part:g} s; before it max |q diff| = "
           f"{_fmt(c['q_diff_max_before_part'])} rad. The library advances (eq10) with tau_e(t_k) held over the "
           "sample, fxtsym simulate with tau_e(t) at its RK4 stage times: where the force jumps (a Heaviside "
           "switching at a sample t_k, Heaviside(0) = 1/2) the impulses into x_r differ by |jump| dt / 2, and "
           "the joints follow their own x_r (fxtsym.validate._mujoco's docstring)."),
          f"* Constraints lower(t_k) < q < upper(t_k) at every sample in MuJoCo: {_fmt(k['held_mujoco'])} "
          f"(min margin {_fmt(k['min_margin_mujoco'])} rad"
          + (f", first violation at t = {k['first_violation_t']:g} s" if k["first_violation_t"] is not None else "")
          + f"); in fxtsym: {_fmt(k['held_fxtsym'])} (min margin {_fmt(k['min_margin_fxtsym'])} rad).",
          f"* _eval's tau against _step_update's: max |diff| {_fmt(report['tau_eval_diff'])}.",
          "", "Wall time [s]: " + ", ".join(f"{k_} {v:.2f}" for k_, v in report["wall_s"].items()) + "."]
    if report["notes"]:
        L += ["", "Notes:", ""] + [f"* {n_}" for n_ in report["notes"]]
    return "\n".join(L) + "\n"
