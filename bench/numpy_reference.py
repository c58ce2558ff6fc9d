"""Independent NumPy/SciPy reference of the paper's closed loop (cross-check of ``fxtsym.sim``).

Everything here is re-derived by hand from Sections II-IV of the paper and the team's
"shared conventions for the closed loop"; nothing is imported from ``fxtsym.blf``,
``fxtsym.models.plant``, ``fxtsym.laws.controllers`` or ``fxtsym.sim`` (only the scenario numbers are
read from :func:`fxtsym.config.paper_scenario`). The point is independence: a second,
structurally different implementation of the same conventions.

Run from the repository root (``bench`` is a plain package of scripts, not installed)::

    /tmp/venv/bin/python -m bench.numpy_reference --controller fxt --t-final 60
    /tmp/venv/bin/python -m bench.numpy_reference --controller all --t-final 60 --start on-reference

(``--start on-reference``: ``q(0)`` = IK of ``x_d(0)``, see :func:`start_on_reference`; from
Table I's ``q(0)`` the fixed-time loops diverge at 1 kHz within 2 ms.)

Pieces
------
* two-link plant (eq1) with Section IV's ``M``, ``G``, ``F``, ``J`` and the Christoffel ``C``,
  Cartesian transform (eq4);
* the BLF terms ``rho`` (s3_5) and the *derived* ``omega`` (what (s3_6) requires; (s3_7) as
  printed is available as ``omega="printed"``), in a cancellation-free form built on
  ``atanhc(w) = atanh(w)/w`` (see :func:`rho`), so ``z1 -> 0`` needs no special case;
* the stabilising function ``alpha`` (s3_9), readings ``"consistent"`` / ``"printed"`` of its
  fixed-time exponents, and ``d alpha/dt`` by complex-step differentiation along the
  trajectory direction (exact chain rule to machine precision, no finite differences);
* the model-based law (s3_14), the NN law (s3_32) with the adaptation (s3_22) / sigma-modification,
  the admittance model (eq10), the force profile (fe), the trajectory (xd), the bounds (kc);
* simulation: fixed-step RK4 with zero-order-hold control (default 1 kHz) or
  :func:`scipy.integrate.solve_ivp` with the control evaluated continuously.

ZOH semantics (``mode="zoh"``): at each sample ``t_k`` the controller is evaluated on the sampled
state; ``tau_c = J(q_k)^T u_k`` (``hold="tau"``, default) or ``u_k`` (``hold="u"``, then
``tau_c = J(q)^T u_k`` at every RK4 stage) is held over the step, and so is the NN weight rate
``dW_k`` (``adapt="held"``, default; ``adapt="stage"`` re-evaluates the adaptation law at every
RK4 stage). The plant, the human force ``tau_e = J(q)^T f_e(t)`` and the admittance model
(eq10) are evaluated at the RK4 stage times; the controller uses ``f_e(t_k)``. The defaults are
the semantics of ``fxtsym.sim`` (``W_{k+1} = W_k + dt dW_k``, which is what RK4 does with a held
rate); ``tests/test_numpy_reference.py`` cross-checks the two sample by sample.
"""
from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["CONTROLLERS", "ControllerSpec", "RefParams", "reference_params", "controller_spec",
           "mass_matrix", "coriolis_matrix", "gravity_vector", "disturbance", "forward_kinematics",
           "jacobian", "jacobian_dot", "cartesian", "atanhc", "rho", "omega", "blf_gain", "sig",
           "alpha", "alpha_dalpha", "human_force", "desired", "admittance_accel", "bounds",
           "constraint_bound", "rbf", "control", "closed_loop_rhs", "rk4_zoh", "simulate_reference",
           "metrics", "ConstraintViolation", "start_on_reference", "first_divergence",
           "initial_state", "main"]

#: controller names (Section IV): model-based IBLF / TVIBLF (Remark 4) / FxTTVIBLF, and their NN versions
CONTROLLERS = ("iblf", "tviblf", "fxt", "iblf-nn", "tviblf-nn", "fxt-nn")

#: complex-step size: far below every scale, so the O(h^2) truncation is below round-off
_CS_STEP = 1e-30
#: below this |w| the Taylor series of atanh(w)/w (error ~ w^10/11 < 1e-21) replaces the quotient
_ATANHC_SERIES = 1e-2


class ConstraintViolation(RuntimeError):
    """The state left the BLF domain ``|x_i| < k_c_i``, ``|x_r_i| < k_c_i`` (the BLF terms are undefined)."""


@dataclass(frozen=True)
class ControllerSpec:
    """Which terms a controller of Section IV uses.

    Attributes
    ----------
    name : str
        One of :data:`CONTROLLERS`.
    fixed_time : bool
        ``theta`` terms in (s3_9), ``k2``/``k3`` terms in (s3_14)/(s3_32), fixed-time NN law (s3_22).
    time_varying : bool
        ``k_c(t)`` of (kc) (TVIBLF) or the constant ``min_t k_c(t)`` with ``dk = ddk = 0`` (IBLF).
    nn : bool
        NN law (s3_32) instead of the model-based (s3_14).
    """

    name: str
    fixed_time: bool
    time_varying: bool
    nn: bool


_SPECS = {
    "iblf": ControllerSpec("iblf", False, False, False),
    "tviblf": ControllerSpec("tviblf", False, True, False),
    "fxt": ControllerSpec("fxt", True, True, False),
    "iblf-nn": ControllerSpec("iblf-nn", False, False, True),
    "tviblf-nn": ControllerSpec("tviblf-nn", False, True, True),
    "fxt-nn": ControllerSpec("fxt-nn", True, True, True),
}


def controller_spec(name: str) -> ControllerSpec:
    """The :class:`ControllerSpec` of ``name`` (one of :data:`CONTROLLERS`)."""
    if name not in _SPECS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}; got {name!r}")
    return _SPECS[name]


@dataclass(frozen=True)
class RefParams:
    """Numbers of the scenario, as plain floats / arrays (per task axis ``i``)."""

    m1: float
    m2: float
    l1: float
    l2: float
    g: float
    """Gravity [m/s^2] along ``-x_2`` (not printed in the paper; 9.81)."""
    use_F: bool
    """Section IV's disturbance ``F(q)`` acts on the plant."""
    known_F: bool
    """``F_x`` is in the model-based law (reading ``model_based_known="all"``)."""
    p_c: float
    q_c: float
    theta1: np.ndarray
    theta2: np.ndarray
    kappa1: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: float
    k5: float
    km: np.ndarray
    kb: np.ndarray
    kk: np.ndarray
    a: np.ndarray
    t_on: float
    t_full: float
    t_release: float
    t_off: float
    centers: np.ndarray
    width: float
    kc_offset: np.ndarray
    kc_amp: np.ndarray
    kc_freq: np.ndarray
    kc_phase: np.ndarray
    kc_sign: str
    xd_radius: float
    xd_omega: float
    xd_center: np.ndarray
    alpha_exponent: str
    """``"consistent"``: ``(k^2-eta^2)^(p-1)``, ``^(q-1)`` in (s3_9); ``"printed"``: ``^(p+1)``, ``^(q+1)``."""
    omega_reading: str
    """``"derived"`` (correct) or ``"printed"`` (s3_7)."""
    sig_eps: float
    """``eps`` of ``sig_eps(z)^r = z (z^2+eps^2)^((r-1)/2)`` for exponents ``r < 1``."""
    sig_eps_scope: str
    """Where ``sig_eps`` is used: ``"alpha"`` (only inside (s3_9), where it is differentiated) or ``"all"``
    (also the ``k3`` term of (s3_14)/(s3_32) and the ``k5`` term of (s3_22))."""
    q0: np.ndarray
    dq0: np.ndarray
    x_origin: np.ndarray = field(default_factory=lambda: np.zeros(2))
    """Task-space origin in the base frame: 0 (reading ``x0="from_q0"``) or the tip at ``q0``
    (``"origin_at_q0"``, so that Table I's x(0) = [0, 0] holds)."""

    @property
    def n(self) -> int:
        """Task-space dimension (= number of joints, 2)."""
        return 2

    @property
    def l(self) -> int:
        """NN nodes per axis."""
        return len(self.centers)


def reference_params(scenario=None, **overrides) -> RefParams:
    """:class:`RefParams` from a :class:`fxtsym.config.Scenario` (Table I by default).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario, optional
        Scenario to read the numbers from (default :func:`fxtsym.config.paper_scenario`).
    **overrides
        Fields of :class:`RefParams` to replace (e.g. ``alpha_exponent="printed"``, ``sig_eps=0``,
        ``g=0``, ``use_F=False``).

    Raises
    ------
    ValueError
        A reading this reference does not implement, or bad ``sig_eps`` / ``sig_eps_scope``.
    """
    if scenario is None:
        from fxtsym.config import paper_scenario
        scenario = paper_scenario()
    s = scenario
    r = s.readings
    problems = []
    if len(s.masses) != 2 or len(s.lengths) != 2:
        problems.append(f"masses/lengths must have 2 entries (two-link arm of Section IV), got {s.masses}, {s.lengths}")
    if s.constraints.asymmetric or not s.barrier.is_paper or s.plant.arm_disturbance != "paper":
        problems.append("this reference implements Section IV only: symmetric (kc), the paper's barrier and F")
    if r.x0 not in ("from_q0", "origin_at_q0"):
        problems.append(f"readings.x0 = {r.x0!r} not supported (only 'from_q0', 'origin_at_q0')")
    if r.model_based_known not in ("all_but_F", "all"):
        problems.append(f"readings.model_based_known must be 'all_but_F' or 'all', got {r.model_based_known!r}")
    if problems:
        raise ValueError("; ".join(problems))
    arr = lambda v: np.asarray(v, dtype=float)  # noqa: E731
    p = RefParams(
        m1=s.masses[0], m2=s.masses[1], l1=s.lengths[0], l2=s.lengths[1], g=s.plant.gravity, use_F=True,
        known_F=(r.model_based_known == "all"),
        p_c=s.gains.p_c, q_c=s.gains.q_c, theta1=arr(s.gains.theta1), theta2=arr(s.gains.theta2),
        kappa1=arr(s.gains.kappa1), k1=arr(s.gains.k1), k2=arr(s.gains.k2), k3=arr(s.gains.k3),
        k4=s.gains.k4, k5=s.gains.k5,
        km=arr(s.admittance.km), kb=arr(s.admittance.kb), kk=arr(s.admittance.kk), a=arr(s.admittance.a),
        t_on=s.admittance.t_on, t_full=s.admittance.t_full, t_release=s.admittance.t_release,
        t_off=s.admittance.t_off,
        centers=arr(s.nn.centers), width=float(s.nn.width),
        kc_offset=arr(s.constraints.offset), kc_amp=arr(s.constraints.amp), kc_freq=arr(s.constraints.freq),
        kc_phase=arr(s.constraints.phase), kc_sign=r.kc_sign,
        xd_radius=s.trajectory.radius, xd_omega=s.trajectory.omega, xd_center=arr(s.trajectory.center),
        alpha_exponent=r.alpha_exponent, omega_reading=r.omega, sig_eps=1e-4, sig_eps_scope="alpha",
        q0=arr(s.sim.q0), dq0=arr(s.sim.dq0),
    )
    if r.x0 == "origin_at_q0" and "x_origin" not in overrides:
        p = replace(p, x_origin=forward_kinematics(p, p.q0))
    p = replace(p, **overrides)
    _validate(p)
    return p


def _validate(p: RefParams) -> None:
    problems = []
    if p.alpha_exponent not in ("consistent", "printed"):
        problems.append(f"alpha_exponent must be 'consistent' or 'printed', got {p.alpha_exponent!r}")
    if p.omega_reading not in ("derived", "printed"):
        problems.append(f"omega_reading must be 'derived' or 'printed', got {p.omega_reading!r}")
    if p.kc_sign not in ("abs", "literal"):
        problems.append(f"kc_sign must be 'abs' or 'literal', got {p.kc_sign!r}")
    if not (math.isfinite(p.sig_eps) and p.sig_eps >= 0):
        problems.append(f"sig_eps must be >= 0, got {p.sig_eps}")
    if p.sig_eps_scope not in ("alpha", "all"):
        problems.append(f"sig_eps_scope must be 'alpha' or 'all', got {p.sig_eps_scope!r}")
    for name in ("theta1", "theta2", "kappa1", "k1", "k2", "k3", "km", "kb", "kk", "a", "kc_offset",
                 "kc_amp", "kc_freq", "kc_phase", "xd_center", "q0", "dq0"):
        if np.shape(getattr(p, name)) != (2,):
            problems.append(f"{name} must have 2 entries (one per axis), got shape {np.shape(getattr(p, name))}")
    if np.shape(p.kc_offset) == (2,) and np.any(np.abs(p.kc_offset) <= np.abs(p.kc_amp)):
        problems.append(f"constraints: |offset| > |amp| is needed for k_c(t) != 0 at all t (kc), "
                        f"got offset {list(p.kc_offset)}, amp {list(p.kc_amp)}")
    if problems:
        raise ValueError("; ".join(problems))


# ----------------------------------------------------------------------------------------------
# Plant: Section IV two-link arm (point masses at the link tips), eq1, eq2, eq4
# ----------------------------------------------------------------------------------------------

def mass_matrix(p: RefParams, q) -> np.ndarray:
    """Section IV's ``M(q)``."""
    b = p.m2 * p.l1 * p.l2 * math.cos(q[1])
    a = p.m2 * p.l2 ** 2
    return np.array([[a + 2 * b + (p.m1 + p.m2) * p.l1 ** 2, a + b], [a + b, a]])


def coriolis_matrix(p: RefParams, q, dq) -> np.ndarray:
    """Christoffel ``C(q, dq)``: ``c_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) dq_k``.

    Only ``dM/dq2`` is non-zero (``dM11 = -2h``, ``dM12 = -h``, ``h = m2 l1 l2 sin q2``), giving
    ``[[-h dq2, -h (dq1 + dq2)], [h dq1, 0]]`` (the printed C's first column; its C12 differs).
    """
    h = p.m2 * p.l1 * p.l2 * math.sin(q[1])
    return np.array([[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])


def gravity_vector(p: RefParams, q) -> np.ndarray:
    """Section IV's ``G(q)`` (gravity along ``-x_2``)."""
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array([p.m2 * p.l2 * p.g * c12 + (p.m1 + p.m2) * p.l1 * p.g * c1, p.m2 * p.l2 * p.g * c12])


def disturbance(p: RefParams, q, dq=None) -> np.ndarray:
    """Section IV's ``F(q, dq) = [4 c1 s2 + 6 c1^2 - 2, -(4 c1 s2 + 6 c1^2 - 2)]`` (0 if ``use_F`` is off)."""
    if not p.use_F:
        return np.zeros(2)
    c1, s2 = math.cos(q[0]), math.sin(q[1])
    f = 4 * c1 * s2 + 6 * c1 ** 2 - 2
    return np.array([f, -f])


def forward_kinematics(p: RefParams, q) -> np.ndarray:
    """End-effector position ``x = [l1 c1 + l2 c12, l1 s1 + l2 s12] - x_origin``."""
    return np.array([p.l1 * math.cos(q[0]) + p.l2 * math.cos(q[0] + q[1]),
                     p.l1 * math.sin(q[0]) + p.l2 * math.sin(q[0] + q[1])]) - p.x_origin


def jacobian(p: RefParams, q) -> np.ndarray:
    """Section IV's ``J(q)`` (eq2)."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    return np.array([[-p.l1 * s1 - p.l2 * s12, -p.l2 * s12], [p.l1 * c1 + p.l2 * c12, p.l2 * c12]])


def jacobian_dot(p: RefParams, q, dq) -> np.ndarray:
    """``dJ/dt`` along ``dq``."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    w12 = dq[0] + dq[1]
    return np.array([[-p.l1 * c1 * dq[0] - p.l2 * c12 * w12, -p.l2 * c12 * w12],
                     [-p.l1 * s1 * dq[0] - p.l2 * s12 * w12, -p.l2 * s12 * w12]])


def _inv2(A: np.ndarray) -> np.ndarray:
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return np.array([[A[1, 1], -A[0, 1]], [-A[1, 0], A[0, 0]]]) / det


def cartesian(p: RefParams, q, dq) -> tuple:
    """(eq4): ``Mx, Cx, Gx, Fx`` and ``J``.

    ``Mx = J^-T M J^-1``, ``Cx = J^-T (C - M J^-1 Jdot) J^-1``, ``Gx = J^-T G``, ``Fx = J^-T F``.
    """
    J = jacobian(p, q)
    if abs(J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]) < 1e-12:
        raise ConstraintViolation(f"Jacobian singular at q = {list(q)} (q2 = 0 or pi); eq4 undefined")
    Ji = _inv2(J)
    JiT = Ji.T
    M = mass_matrix(p, q)
    C = coriolis_matrix(p, q, dq)
    Mx = JiT @ M @ Ji
    Cx = JiT @ (C - M @ Ji @ jacobian_dot(p, q, dq)) @ Ji
    return Mx, Cx, JiT @ gravity_vector(p, q), JiT @ disturbance(p, q, dq), J


# ----------------------------------------------------------------------------------------------
# BLF terms (s3_2)-(s3_7), written to accept complex arguments (complex-step differentiation)
# ----------------------------------------------------------------------------------------------

def atanhc(w):
    """``atanh(w)/w`` (1 at ``w = 0``), analytic, for real or complex ``w`` with ``|w| < 1``."""
    w = np.asarray(w)
    small = np.abs(np.real(w)) < _ATANHC_SERIES
    ws = np.where(small, 0.5, w)  # keeps the unused branch finite
    w2 = w * w
    series = 1 + w2 * (1 / 3 + w2 * (1 / 5 + w2 * (1 / 7 + w2 / 9)))
    return np.where(small, series, np.arctanh(ws) / ws)


def rho(z1, x_r, k):
    """(s3_5) ``rho = k/(2 z1) ln((k+eta)(k-x_r)/((k-eta)(k+x_r)))``, ``eta = z1 + x_r``.

    The log is ``2 (atanh(eta/k) - atanh(x_r/k)) = 2 atanh(w)``, ``w = k z1/(k^2 - eta x_r)``
    (addition theorem, ``|eta|, |x_r| < k``), so ``rho = k^2/(k^2 - eta x_r) atanhc(w)``: no
    cancellation and the Remark 1 limit ``k^2/(k^2 - x_r^2)`` at ``z1 = 0`` comes out directly.
    """
    eta = z1 + x_r
    d = k * k - eta * x_r
    return k * k / d * atanhc(k * z1 / d)


def _log_ratio_over_z(z1, x_r, k):
    """``(k/z1) ln((k^2 - x_r^2)/(k^2 - eta^2))`` as ``2k(eta+x_r)/(2k^2-x_r^2-eta^2) atanhc(w2)``.

    ``ln(A/B) = 2 atanh((A-B)/(A+B))`` with ``A - B = eta^2 - x_r^2 = z1 (eta + x_r)``.
    """
    eta = z1 + x_r
    s = 2 * k * k - x_r * x_r - eta * eta
    return 2 * k * (eta + x_r) / s * atanhc(z1 * (eta + x_r) / s)


def omega(z1, x_r, k, reading: str = "derived"):
    """``omega`` of (s3_6): ``dV/dk_c = z1 (-z1 k/(k^2 - eta^2) + omega)``.

    ``reading="derived"`` (by hand from ``dV/dk = -2k int_0^z1 delta (delta+x_r)^2/(k^2-(delta+x_r)^2)^2``)::

        omega = -x_r k/(k^2-eta^2) + (k/z1) ln((k^2-x_r^2)/(k^2-eta^2)) - (x_r/k) rho

    (limit 0 at ``z1 = 0``). ``reading="printed"`` is (s3_7) as printed (limit (s3_111)).
    """
    eta = z1 + x_r
    lead = -x_r * k / (k * k - eta * eta)
    T = _log_ratio_over_z(z1, x_r, k)
    if reading == "derived":
        return lead + T - x_r / k * rho(z1, x_r, k)
    if reading == "printed":
        return lead - T + x_r / (2 * k) * T
    raise ValueError(f"omega reading must be 'derived' or 'printed', got {reading!r}")


def blf_gain(eta, k):
    """``k^2/(k^2 - eta^2)``: the weight of ``z1`` in (s3_3), (s3_14)."""
    return k * k / (k * k - eta * eta)


def sig(z, r: float, eps: float = 0.0):
    """``sig(z)^r = sign(z)|z|^r``; for ``r < 1`` and ``eps > 0`` the regularised ``z (z^2+eps^2)^((r-1)/2)``.

    Written as ``z (z^2)^((r-1)/2)`` (``z^r`` for odd integer ``r``) so that it is analytic near
    the real axis and accepts complex-step arguments.
    """
    if r < 1 and eps > 0:
        return z * (z * z + eps * eps) ** ((r - 1) / 2)
    if float(r).is_integer() and int(r) % 2 == 1:
        return z ** int(r)
    z = np.asarray(z)
    at0 = np.real(z) == 0
    zz = np.where(at0, 1.0, z * z)
    out = np.where(at0, 0.0, z * zz ** ((r - 1) / 2))
    if r < 1 and np.iscomplexobj(z):
        # complex step at exactly z = 0: the derivative r|z|^(r-1) is infinite; say so (NaN), never a number
        out = np.where(at0 & (np.imag(z) != 0), np.nan, out)
    return out


def alpha(p: RefParams, spec: ControllerSpec, eta1, x_r, dx_r, k, dk):
    """Stabilising function (s3_9), per axis, complex-step capable.

    ``alpha = (k^2-eta^2) dx_r rho/k^2 - (k^2-eta^2) dk omega/k^2 + z1 dk/k - kappa1 z1``
    ``- theta1 sig(z1)^(2p-1) k^(2p-2)/(k^2-eta^2)^e_p - theta2 sig(z1)^(2q-1) k^(2q-2)/(k^2-eta^2)^e_q``
    with ``e = p-1, q-1`` (``"consistent"``) or ``p+1, q+1`` (``"printed"``); the theta terms only for
    fixed-time controllers. ``k^(2r-2)`` is taken as ``(k^2)^(r-1)`` (sign-free, so the literal
    negative ``k_c2`` of (kc) gives the same law).
    """
    z1 = eta1 - x_r
    k2 = k * k
    A = k2 - eta1 * eta1
    out = (A * dx_r * rho(z1, x_r, k) / k2 - A * dk * omega(z1, x_r, k, p.omega_reading) / k2
           + z1 * dk / k - p.kappa1 * z1)
    if spec.fixed_time:
        P, Q = p.p_c, p.q_c
        eP, eQ = (P - 1, Q - 1) if p.alpha_exponent == "consistent" else (P + 1, Q + 1)
        out = (out - p.theta1 * sig(z1, 2 * P - 1, p.sig_eps) * k2 ** (P - 1) / A ** eP
               - p.theta2 * sig(z1, 2 * Q - 1, p.sig_eps) * k2 ** (Q - 1) / A ** eQ)
    return out


def alpha_dalpha(p: RefParams, spec: ControllerSpec, eta1, eta2, x_r, dx_r, ddx_r, k, dk, ddk):
    """``alpha`` (s3_9) and its time derivative by one complex-step evaluation.

    ``dalpha = d alpha/d eta1 eta2 + d/dx_r dx_r + d/ddx_r ddx_r + d/dk dk + d/ddk ddk`` is the
    directional derivative along ``(eta2, dx_r, ddx_r, dk, ddk)``, i.e. ``Im alpha(v + i h d)/h``.
    """
    h = _CS_STEP
    ac = alpha(p, spec, eta1 + 1j * h * eta2, x_r + 1j * h * dx_r, dx_r + 1j * h * ddx_r,
               k + 1j * h * dk, dk + 1j * h * ddk)
    return np.real(ac), np.imag(ac) / h


# ----------------------------------------------------------------------------------------------
# Exogenous signals: (fe), (xd), (eq10), (kc)
# ----------------------------------------------------------------------------------------------

def human_force(p: RefParams, t: float) -> np.ndarray:
    """(fe): ``0``, ``a(1 - cos pi t)``, ``2a``, ``a(1 + cos pi t)`` on the four phases."""
    if t < p.t_on or t >= p.t_off:
        return np.zeros(2)
    if t < p.t_full:
        return p.a * (1 - math.cos(math.pi * t))
    if t < p.t_release:
        return 2 * p.a
    return p.a * (1 + math.cos(math.pi * t))


def desired(p: RefParams, t: float) -> tuple:
    """(xd) ``x_d = c + R [cos wt, sin wt]`` and its first two derivatives."""
    R, w = p.xd_radius, p.xd_omega
    c, s = math.cos(w * t), math.sin(w * t)
    return (p.xd_center + R * np.array([c, s]), R * w * np.array([-s, c]), -R * w * w * np.array([c, s]))


def admittance_accel(p: RefParams, t: float, x_r, dx_r) -> np.ndarray:
    """``ddx_r`` from (eq10): ``km (ddx_r - ddx_d) + kb (dx_r - dx_d) + kk (x_r - x_d) = f_e``."""
    xd, dxd, ddxd = desired(p, t)
    return ddxd + (human_force(p, t) - p.kb * (dx_r - dxd) - p.kk * (x_r - xd)) / p.km


def constraint_bound(p: RefParams, t: float) -> np.ndarray:
    """The safety bound of (kc) read as ``|k_c(t)|`` (what ``|x_i| <= k_c_i`` is checked against)."""
    return np.abs(p.kc_offset + p.kc_amp * np.cos(p.kc_freq * t + p.kc_phase))


def bounds(p: RefParams, spec: ControllerSpec, t: float) -> tuple:
    """Bound used by the controller and its derivatives ``(k, dk, ddk)``.

    TVIBLF: (kc) ``k = offset + amp cos(freq t + phase)``, times its (constant) sign for the
    ``"abs"`` reading. IBLF: ``min_t |k_c(t)| = |offset| - amp`` (0.38), ``dk = ddk = 0``.
    """
    if not spec.time_varying:
        return np.abs(p.kc_offset) - np.abs(p.kc_amp), np.zeros(2), np.zeros(2)
    arg = p.kc_freq * t + p.kc_phase
    raw = p.kc_offset + p.kc_amp * np.cos(arg)
    d = -p.kc_amp * p.kc_freq * np.sin(arg)
    dd = -p.kc_amp * p.kc_freq ** 2 * np.cos(arg)
    s = np.sign(p.kc_offset) if p.kc_sign == "abs" else np.ones(2)
    return s * raw, s * d, s * dd


# ----------------------------------------------------------------------------------------------
# Control laws (s3_14), (s3_32), (s3_22)
# ----------------------------------------------------------------------------------------------

def rbf(p: RefParams, Z) -> np.ndarray:
    """(RBFNN1) hidden layer ``S_j = exp(-|Z - c_j 1|^2/B^2)`` (same centres in every component)."""
    d = Z[None, :] - p.centers[:, None]
    return np.exp(-np.sum(d * d, axis=1) / p.width ** 2)


def _unpack(p: RefParams, X):
    return X[0:2], X[2:4], X[4:6], X[6:8], X[8:].reshape(2, p.l)


def control(p: RefParams, spec: ControllerSpec, t: float, X) -> dict:
    """Controller output on the state ``X = [q, dq, x_r, dx_r, W]`` at time ``t``.

    Returns
    -------
    dict
        ``u`` (Cartesian force ``f_c``), ``tau`` (``J^T u``), ``dW`` (NN weight rate, (n, l);
        zeros for model-based controllers) and the internals ``x, dx, alpha, dalpha, z1, z2, k,
        dk, f_e, ddx_r``.

    Raises
    ------
    ConstraintViolation
        ``|x_i| >= k_i`` or ``|x_r_i| >= k_i`` (outside the domain of (s3_2)).
    """
    q, dq, x_r, dx_r, W = _unpack(p, X)
    x = forward_kinematics(p, q)
    J = jacobian(p, q)
    dx = J @ dq
    fe = human_force(p, t)
    ddx_r = admittance_accel(p, t, x_r, dx_r)
    k, dk, ddk = bounds(p, spec, t)
    ka = np.abs(k)
    if np.any(np.abs(x) >= ka) or np.any(np.abs(x_r) >= ka) or not np.all(np.isfinite(X)):
        raise ConstraintViolation(f"{spec.name}: at t = {t:.6g} s, x = {x.round(6).tolist()}, x_r = {x_r.round(6).tolist()} "
                                  f"left |.| < k_c = {ka.round(6).tolist()} (or the state is not finite)")
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        c = _control_terms(p, spec, q, dq, W, x, dx, J, x_r, dx_r, ddx_r, k, dk, ddk, fe)
    if p.sig_eps == 0 and np.any(c["z1"] == 0) and not np.all(np.isfinite(c["dalpha"])):
        raise ConstraintViolation(f"{spec.name}: dalpha not finite at t = {t:.6g} s (z1 = {c['z1'].tolist()}); with "
                                  f"sig_eps = {p.sig_eps} the derivative of sig(z1)^(2q-1) is infinite at z1 = 0 "
                                  "(use sig_eps > 0)")
    if not (np.all(np.isfinite(c["u"])) and np.all(np.isfinite(c["dW"]))):
        raise ConstraintViolation(f"{spec.name}: control not finite at t = {t:.6g} s (u = {c['u'].tolist()}); "
                                  "the closed loop diverged")
    c.update(x=x, dx=dx, k=k, dk=dk, f_e=fe, ddx_r=ddx_r)
    return c


def _control_terms(p, spec, q, dq, W, x, dx, J, x_r, dx_r, ddx_r, k, dk, ddk, fe) -> dict:
    al, dal = alpha_dalpha(p, spec, x, dx, x_r, dx_r, ddx_r, k, dk, ddk)
    z1 = x - x_r
    z2 = dx - al
    eps_all = p.sig_eps if p.sig_eps_scope == "all" else 0.0
    common = -fe - blf_gain(x, k) * z1 - p.k1 * z2
    if spec.fixed_time:
        common = common - (p.k2 * sig(z2, 2 * p.p_c - 1, eps_all) / 2 ** p.p_c
                           + p.k3 * sig(z2, 2 * p.q_c - 1, eps_all) / 2 ** p.q_c)
    if spec.nn:
        S = rbf(p, np.concatenate([q, dq, al, dal]))
        u = -W @ S + common
        if spec.fixed_time:
            dW = (S[None, :] * z2[:, None] - p.k4 * sig(W, 2 * p.p_c - 1, eps_all)
                  - p.k5 * sig(W, 2 * p.q_c - 1, eps_all))
        else:
            dW = S[None, :] * z2[:, None] - p.k4 * W
    else:
        Mx, Cx, Gx, Fx, _ = cartesian(p, q, dq)
        u = Gx + Mx @ dal + Cx @ al + common + (Fx if p.known_F else 0.0)
        dW = np.zeros_like(W)
    return dict(u=u, tau=J.T @ u, dW=dW, alpha=al, dalpha=dal, z1=z1, z2=z2)


def closed_loop_rhs(p: RefParams, t: float, X, tau_c, dW) -> np.ndarray:
    """``dX/dt`` for given control torque ``tau_c`` and weight rate ``dW``.

    (eq1) ``M ddq = tau_c + J^T f_e(t) - C dq - G - F``; (eq10) for ``x_r``; ``dW`` as given.
    """
    q, dq, x_r, dx_r, _ = _unpack(p, X)
    M = mass_matrix(p, q)
    b = (tau_c + jacobian(p, q).T @ human_force(p, t) - coriolis_matrix(p, q, dq) @ dq
         - gravity_vector(p, q) - disturbance(p, q, dq))
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    ddq = np.array([M[1, 1] * b[0] - M[0, 1] * b[1], M[0, 0] * b[1] - M[1, 0] * b[0]]) / det
    return np.concatenate([dq, ddq, dx_r, admittance_accel(p, t, x_r, dx_r), np.ravel(dW)])


def initial_state(p: RefParams) -> np.ndarray:
    """``X(0)``: Table I's ``q(0)``, ``dq(0) = 0``, ``x_r(0) = x_d(0)``, ``dx_r(0) = dx_d(0)``, ``W(0) = 0``."""
    xd, dxd, _ = desired(p, 0.0)
    return np.concatenate([p.q0, p.dq0, xd, dxd, np.zeros(2 * p.l)])


def rk4_zoh(f, X0, t0: float, dt: float, n_steps: int, sample):
    """Classical RK4 with a zero-order hold: ``sample(t_k, X_k) -> (held, record)``; ``f(t, X, held)``.

    Returns the states ``(n_steps + 1, len(X0))`` and the list of ``record`` per sample
    (including one at the final time).
    """
    X = np.array(X0, dtype=float)
    out = np.empty((n_steps + 1, X.size))
    recs = []
    for i in range(n_steps):
        t = t0 + i * dt
        out[i] = X
        held, rec = sample(t, X)
        recs.append(rec)
        k1 = f(t, X, held)
        k2 = f(t + dt / 2, X + dt / 2 * k1, held)
        k3 = f(t + dt / 2, X + dt / 2 * k2, held)
        k4 = f(t + dt, X + dt * k3, held)
        X = X + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    out[n_steps] = X
    recs.append(sample(t0 + n_steps * dt, X)[1])
    return out, recs


_RECORD = ("u", "tau", "alpha", "dalpha", "z1", "z2", "k", "f_e", "x")


def simulate_reference(controller: str, t_final: float = 60.0, dt: float = 1e-3, mode: str = "zoh", *,
                       params: RefParams | None = None, scenario=None, hold: str = "tau",
                       adapt: str = "held", method: str = "LSODA", rtol: float = 1e-10,
                       atol: float = 1e-12) -> dict:
    """Closed-loop simulation of one controller of Section IV.

    Parameters
    ----------
    controller : str
        One of :data:`CONTROLLERS`.
    t_final, dt : float
        Horizon [s] and control sample time [s] (``t_final/dt`` must be an integer); in
        ``"continuous"`` mode ``dt`` is only the output grid.
    mode : {"zoh", "continuous"}
        Fixed-step RK4 with zero-order hold, or ``solve_ivp`` with the control evaluated at every
        right-hand-side call.
    params : RefParams, optional
        Numbers (default ``reference_params(scenario)``).
    hold : {"tau", "u"}
        ZOH of the joint torque ``tau_c`` or of the Cartesian force ``u`` (``tau_c = J(q)^T u``).
    adapt : {"held", "stage"}
        ZOH of the NN weight rate or re-evaluation of (s3_22) at every RK4 stage.
    method, rtol, atol
        ``solve_ivp`` settings (continuous mode).

    Returns
    -------
    dict of numpy arrays
        ``t`` (N+1,), ``q, dq, x, x_r, dx_r, x_d, k_c, k_c_constraint, u, tau, alpha, dalpha, z1,
        z2, f_e`` (N+1, 2), ``W`` (N+1, 2 l), ``wall_time`` [s].

    Raises
    ------
    ValueError
        Bad ``controller``, ``mode``, ``hold``, ``adapt``, ``dt``, ``t_final``, or an initial state
        outside the constraint set.
    ConstraintViolation
        The trajectory left the constraint set (the BLF terms are undefined there).
    """
    spec = controller_spec(controller)
    problems = []
    if mode not in ("zoh", "continuous"):
        problems.append(f"mode must be 'zoh' or 'continuous', got {mode!r}")
    if hold not in ("tau", "u"):
        problems.append(f"hold must be 'tau' or 'u', got {hold!r}")
    if adapt not in ("held", "stage"):
        problems.append(f"adapt must be 'held' or 'stage', got {adapt!r}")
    if not (math.isfinite(t_final) and t_final > 0):
        problems.append(f"t_final must be > 0, got {t_final}")
    if not (math.isfinite(dt) and 0 < dt <= (t_final if t_final > 0 else math.inf)):
        problems.append(f"dt must be in (0, t_final], got {dt}")
    n_steps = round(t_final / dt) if not problems else 0
    if not problems and abs(n_steps * dt - t_final) > 1e-9 * t_final:
        problems.append(f"t_final/dt must be an integer, got {t_final}/{dt}")
    if problems:
        raise ValueError("; ".join(problems))
    p = params if params is not None else reference_params(scenario)
    X0 = initial_state(p)
    k0 = np.abs(bounds(p, spec, 0.0)[0])
    x0 = forward_kinematics(p, p.q0)
    if np.any(np.abs(x0) >= k0) or np.any(np.abs(X0[4:6]) >= k0):
        raise ValueError(f"initial state outside the constraint set: x(0) = {list(x0)}, "
                         f"x_r(0) = {list(X0[4:6])}, k_c(0) = {list(k0)}")

    start = time.perf_counter()
    if mode == "zoh":
        def sample(t, X):
            c = control(p, spec, t, X)
            return (c["u"] if hold == "u" else c["tau"], c["dW"]), c

        def f(t, X, held):
            tau_or_u, dW = held
            tau = jacobian(p, X[0:2]).T @ tau_or_u if hold == "u" else tau_or_u
            if adapt == "stage" and spec.nn:
                dW = control(p, spec, t, X)["dW"]
            return closed_loop_rhs(p, t, X, tau, dW)

        states, recs = rk4_zoh(f, X0, 0.0, dt, n_steps, sample)
        t_grid = dt * np.arange(n_steps + 1)
    else:
        from scipy.integrate import solve_ivp

        def f_cont(t, X):
            c = control(p, spec, t, X)
            return closed_loop_rhs(p, t, X, c["tau"], c["dW"])

        t_grid = dt * np.arange(n_steps + 1)
        # integrate piecewise between the kinks of (fe) so the solver never steps across one
        cuts = sorted({0.0, t_final, *[c for c in (p.t_on, p.t_full, p.t_release, p.t_off) if 0 < c < t_final]})
        states = np.empty((n_steps + 1, X0.size))
        X = X0
        for a, b in zip(cuts[:-1], cuts[1:]):
            idx = np.nonzero((t_grid >= a - 1e-9 * t_final) & (t_grid <= b + 1e-9 * t_final))[0]
            sol = solve_ivp(f_cont, (a, b), X, method=method, rtol=rtol, atol=atol,
                            t_eval=np.clip(t_grid[idx], a, b))
            if sol.status != 0:
                raise ConstraintViolation(f"{controller}: solve_ivp failed on [{a}, {b}]: {sol.message}")
            states[idx] = sol.y.T
            X = sol.y[:, -1]  # the grid contains every cut (to rounding), so this is X(b)
        recs = [control(p, spec, t, X) for t, X in zip(t_grid, states)]
    wall = time.perf_counter() - start

    res = {"t": t_grid, "q": states[:, 0:2], "dq": states[:, 2:4], "x_r": states[:, 4:6],
           "dx_r": states[:, 6:8], "W": states[:, 8:], "wall_time": wall}
    for key in _RECORD:
        res[key] = np.array([r[key] for r in recs])
    res["k_c"] = res.pop("k")
    res["x_d"] = np.array([desired(p, t)[0] for t in t_grid])
    res["k_c_constraint"] = np.array([constraint_bound(p, t) for t in t_grid])
    return res


def metrics(res: dict) -> dict:
    """RMSE of ``x - x_r`` per axis, min margins ``k_c - |x|`` (constraint (kc) and the controller's
    bound), max ``|u|`` per axis."""
    e = res["x"] - res["x_r"]
    return {"rmse": np.sqrt(np.mean(e ** 2, axis=0)),
            "min_margin": np.min(res["k_c_constraint"] - np.abs(res["x"]), axis=0),
            "min_margin_design": np.min(np.abs(res["k_c"]) - np.abs(res["x"]), axis=0),
            "max_abs_u": np.max(np.abs(res["u"]), axis=0),
            "wall_time": res["wall_time"]}


def start_on_reference(scenario=None):
    """The scenario with ``q(0)`` = inverse kinematics of ``x_d(0)`` (Table I's elbow sign) and
    ``dq(0) = J^-1 dx_d(0)``, so ``z1(0) = 0``: a start from which every controller runs at 1 kHz.

    Uses reading ``x0="from_q0"`` (task origin at the base). Table I's ``q(0)`` then puts ``x(0) = [0, 0.3]``, ``z1(0) = [-0.18, 0.3]``, ``z2(0) ~ 6.7`` m/s and the
    ``k2 z2^(2p-1)`` term of the fixed-time laws at ``~3e6`` N: the 1 kHz ZOH loop diverges in 2 ms.
    """
    if scenario is None:
        from fxtsym.config import paper_scenario
        scenario = paper_scenario()
    # the inverse kinematics below places x_d(0) in the base frame
    scenario = replace(scenario, readings=replace(scenario.readings, x0="from_q0"))
    p = reference_params(scenario)
    xd, dxd, _ = desired(p, 0.0)
    c2 = (xd @ xd - p.l1 ** 2 - p.l2 ** 2) / (2 * p.l1 * p.l2)
    if not -1 < c2 < 1:
        raise ValueError(f"x_d(0) = {xd.tolist()} is not reachable without a singular Jacobian")
    q2 = math.copysign(math.acos(c2), p.q0[1])
    q1 = math.atan2(xd[1], xd[0]) - math.atan2(p.l2 * math.sin(q2), p.l1 + p.l2 * math.cos(q2))
    q0 = np.array([q1, q2])
    dq0 = np.linalg.solve(jacobian(p, q0), dxd)
    return replace(scenario, sim=replace(scenario.sim, q0=tuple(q0.tolist()), dq0=tuple(dq0.tolist())))


def first_divergence(a: dict, b: dict, keys=("q", "dq", "x_r", "dx_r", "W", "u", "tau"), rtol: float = 1e-7,
                     atol: float = 1e-9) -> dict:
    """Where two runs on the same grid first differ: per key ``(t, index, |a - b|, max |a - b|)``.

    ``|a - b| > atol + rtol * max|a|`` (scale: the run's own peak of that variable) marks a
    mismatch; ``None`` for keys that agree everywhere.
    """
    out = {}
    t = np.asarray(a["t"])
    for key in keys:
        A = np.asarray(a[key]).reshape(len(t), -1)
        B = np.asarray(b[key]).reshape(len(t), -1)
        if A.shape != B.shape:
            raise ValueError(f"{key}: shapes {A.shape} and {B.shape} differ")
        err = np.abs(A - B)
        tol = atol + rtol * np.max(np.abs(A))
        bad = np.nonzero(np.any(err > tol, axis=1))[0]
        out[key] = None if bad.size == 0 else dict(t=float(t[bad[0]]), index=int(np.argmax(err[bad[0]])),
                                                    err=float(np.max(err[bad[0]])), max_err=float(np.max(err)))
    return out


def main(argv=None) -> int:
    """``python -m bench.numpy_reference``: run controllers, print RMSE / margins / max|u| / wall time."""
    ap = argparse.ArgumentParser(prog="python -m bench.numpy_reference", description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="fxt", help=f"one of {', '.join(CONTROLLERS)}, or 'all'")
    ap.add_argument("--t-final", type=float, default=60.0, help="horizon [s] (default 60)")
    ap.add_argument("--dt", type=float, default=1e-3, help="control sample time [s] (default 1e-3)")
    ap.add_argument("--mode", default="zoh", choices=("zoh", "continuous"))
    ap.add_argument("--hold", default="tau", choices=("tau", "u"))
    ap.add_argument("--adapt", default="held", choices=("held", "stage"))
    ap.add_argument("--alpha-exponent", default=None, choices=("consistent", "printed"))
    ap.add_argument("--omega", default=None, choices=("derived", "printed"))
    ap.add_argument("--sig-eps", type=float, default=1e-4)
    ap.add_argument("--sig-eps-scope", default="alpha", choices=("alpha", "all"))
    ap.add_argument("--start", default="table1", choices=("table1", "on-reference"),
                    help="Table I's q(0) (default) or q(0) = IK(x_d(0)), dq(0) = J^-1 dx_d(0) (z1(0) = 0)")
    args = ap.parse_args(argv)
    names = CONTROLLERS if args.controller == "all" else (args.controller,)
    try:
        for name in names:
            controller_spec(name)
        over = {"sig_eps": args.sig_eps, "sig_eps_scope": args.sig_eps_scope}
        if args.alpha_exponent:
            over["alpha_exponent"] = args.alpha_exponent
        if args.omega:
            over["omega_reading"] = args.omega
        p = reference_params(start_on_reference() if args.start == "on-reference" else None, **over)
    except ValueError as exc:
        ap.error(str(exc))
    print(f"{'controller':>10} {'rmse_1':>10} {'rmse_2':>10} {'margin_1':>9} {'margin_2':>9} "
          f"{'max|u1|':>10} {'max|u2|':>10} {'wall[s]':>8}")
    status = 0
    for name in names:
        try:
            res = simulate_reference(name, args.t_final, args.dt, args.mode, params=p, hold=args.hold,
                                     adapt=args.adapt)
        except ValueError as exc:
            ap.error(str(exc))
        except ConstraintViolation as exc:
            print(f"{name:>10} FAILED: {exc}")
            status = 1
            continue
        m = metrics(res)
        print(f"{name:>10} {m['rmse'][0]:10.3e} {m['rmse'][1]:10.3e} {m['min_margin'][0]:9.4f} "
              f"{m['min_margin'][1]:9.4f} {m['max_abs_u'][0]:10.3e} {m['max_abs_u'][1]:10.3e} "
              f"{m['wall_time']:8.1f}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
