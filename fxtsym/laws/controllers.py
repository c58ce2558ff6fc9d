"""The controllers of the registry (:mod:`fxtsym.laws.registry`) as CasADi Functions.

The engine's part of every law: the building blocks (:class:`LawBlocks`: admittance, bounds, stabilising
function, task model, the paper's terms) that a registered law function (:func:`fxtsym.laws.registry.law`)
turns into ``u`` and ``dW`` (:class:`LawTerms`), and the step around it. The paper's six (IBLF, TVIBLF,
FxTTVIBLF, each with and without NN) come from its plugin, written the same way.

Every controller is one ``casadi.Function`` :attr:`Controller.step` with named
inputs ``t, q, dq, fe, xa, W`` and named outputs (``tau, u, dxa, dW, z1, z2,
alpha, dalpha, x, dx, x_r, dx_r, ddx_r, x_d, k_c, dk_c, bound, V1, V2, V3, lower, upper``),
so that a C export computes the joint torque ``tau`` and the rates ``dxa``
(admittance state ``xa = [x_r; dx_r]``, (eq10)) and ``dW`` (NN weights) from
the measurements alone.

Design, per task axis ``i`` (conventions of the team notes):

* ``eta1 = x = fk(q)``, ``eta2 = J dq``; ``z1 = eta1 - x_r``, ``z2 = eta2 - alpha`` (s3_1).
* ``alpha`` (s3_9) with ``rho``, ``omega`` from the symbolic core
  :func:`fxtsym.blf.tviblf_sx` (reading ``omega="derived"``) and the
  fixed-time terms ``theta1 sig(z1)^(2p-1) k^(2p-2)/D^e1 + theta2 sig(z1)^(2q-1) k^(2q-2)/D^e2``,
  ``D = k^2 - eta1^2``, with ``e1, e2 = p-1, q-1`` (reading ``alpha_exponent="consistent"``,
  the exponents for which (s3_9) in (s3_8) gives (s3_10)) or ``p+1, q+1`` ("printed").
* ``dalpha`` = total time derivative of ``alpha`` by CasADi forward AD
  (:func:`casadi.jtimes`) through *every* argument: ``eta1`` (direction ``eta2``),
  ``x_r`` (``dx_r``), ``dx_r`` (``ddx_r`` from (eq10)), ``k_c`` (``dk_c``), ``dk_c`` (``ddk_c``).
* model-based ``u`` (s3_14): ``Gx + Mx dalpha + Cx alpha - f_e - g z1 - k1 z2
  - 2^-p k2 sig(z2)^(2p-1) - 2^-q k3 sig(z2)^(2q-1)`` with ``g = k^2/(k^2 - eta1^2)``;
  ``F_x`` is added only for reading ``model_based_known="all"``; ``tau = J^T u`` (eq3).
* NN ``u`` (s3_32): ``-W^T S(Z) - f_e - g z1 - k1 z2 [- fixed-time terms]``,
  ``Z = [q, dq, alpha, dalpha]``; weights by (s3_22)+Remark 3 with the adaptation gain ``[nn] gamma``
  (on the drive term or the whole law: ``[readings] nn_gain``) (FxT) or the sigma-modification
  ``Gamma_s (S z2 - sigma_s W)`` (``[nn] sigma_gamma``, ``[nn] sigma``, default ``1 (S z2 - k4 W)``;
  traditional, IBLF+NN and TVIBLF+NN).
* TVIBLF = FxTTVIBLF without fixed-time terms (Remark 4): ``theta1 = theta2 = 0``, ``k2 = k3 = 0``.
* IBLF = TVIBLF with a constant bound ``k_c_i = min_t |k_c_i(t)| = |offset_i| - amp_i``
  (0.38 m on both axes for (kc); ``[controller] iblf_bound``), ``dk_c = ddk_c = 0``.

Powers ``sig(z)^r = sign(z)|z|^r``; where ``r = 2 q_c - 1 < 1`` is differentiated
(the ``theta2`` term of ``alpha``, inside ``dalpha``) the regularised
``z (z^2 + eps^2)^((r-1)/2)`` is used (``[controller] eps``, default 1e-4 m;
``eps = 0`` is the unregularised law). ``reg_scope="all"`` also regularises the
``2 q_c - 1`` powers of ``u`` and (s3_22), which are not differentiated.

Model-based controllers take ``W`` of size 0 (``n_W = 0``) and return ``dW`` of size 0.
``V3 = 1/2 sum_i |W_hat_i|^2`` is (s3_23) with the unknown ideal weights set to 0.
Output ``k_c`` is the bound the law uses (constant for IBLF), ``bound`` the
scenario's (kc) under reading ``kc_sign`` (the safety constraint); ``lower``, ``upper`` the safety
set ``lower_i < x_i < upper_i`` (``-|k_c|, |k_c|`` for (kc)).

Asymmetric bounds ``k_l,i(t) < x_i < k_u,i(t)`` (``[constraints] lower/upper``, beyond the paper) run
the same laws over the asymmetric core (:mod:`fxtsym.blf`, :func:`fxtsym.laws.stabilising.design_function`);
``k_c``/``bound`` are then the half-widths ``(k_u - k_l)/2``, and IBLF takes the tightest constant box.
A user barrier (``[barrier] integrand``) replaces the paper's integrand in the core; ``g`` above is
then its ``f(delta)/delta`` at ``delta = z1``.

Readings (``fxtsym.config.Readings``): ``kc_sign="literal"``
feeds the printed, negative ``k_c2`` into the law; since every term is even in
``(k_c, dk_c, ddk_c)`` (omega odd, multiplied by ``dk_c``) the law equals the
``"abs"`` law (tested) and only the (empty) constraint set differs.
``theta="per_axis"`` transposes Table I's theta pairs (:func:`effective_theta`).
``x0="origin_at_q0"`` measures the task position from ``fk(q0)`` so that both
Table I's ``x(0) = [0, 0]`` and ``q(0)`` hold (a reading added here).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from fxtsym.models.admittance import admittance_accel, desired_sx, human_force_sx
from fxtsym.config import ConfigError, ControllerSettings, Scenario
from fxtsym.laws.stabilising import design_function
from fxtsym.laws.rbfnn import adaptive_law, nn_output, rbf_features, signed_power
from fxtsym.laws.registry import ControllerSpec, names, spec
from fxtsym.models.task import TaskModel, task_model

__all__ = ["Controller", "build_controller", "stabilising_function", "validate", "bound_sx", "bounds_sx", "design_bound",
           "effective_theta", "law_function", "runtime_input_names", "STEP_INPUTS", "STEP_OUTPUTS", "RUNTIME_GAINS",
           "REFERENCE_INPUTS", "RUNTIME_NN_GAINS", "runtime_law", "runtime_values", "LawBlocks", "LawTerms"]


STEP_INPUTS = ("t", "q", "dq", "fe", "xa", "W")
#: the reference inputs of :func:`law_function` with ``reference="runtime"``
REFERENCE_INPUTS = ("x_d", "dx_d", "ddx_d")
#: the gains that :func:`law_function` takes as inputs with ``gains="runtime"`` (``p_c``, ``q_c`` stay compiled)
RUNTIME_GAINS = ("kappa1", "theta1", "theta2", "k1", "k2", "k3", "k4", "k5")
#: the NN gains that :func:`runtime_law` takes as inputs besides :data:`RUNTIME_GAINS` (scalars)
RUNTIME_NN_GAINS = ("gamma", "sigma_gamma", "sigma")
STEP_OUTPUTS = ("tau", "u", "dxa", "dW", "z1", "z2", "alpha", "dalpha", "x", "dx", "x_r", "dx_r", "ddx_r",
                "x_d", "k_c", "dk_c", "bound", "V1", "V2", "V3", "lower", "upper")


def effective_theta(scenario: Scenario) -> tuple:
    """``(theta1, theta2)`` per axis under ``readings.theta``.

    ``Gains`` stores the ``"pairs_per_axis"`` view ``theta1 = (10, 20)``,
    ``theta2 = (0.01, 0.01)`` (axis ``i`` takes Table I's ``i``-th printed pair);
    ``"per_axis"`` reads the printed ``theta_1 = [10, 0.01]``, ``theta_2 = [20, 0.01]``
    as per-axis vectors, i.e. the transpose of the stored 2 x 2 table.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    tuple of (tuple of float, tuple of float)
        ``theta1`` and ``theta2``, one entry per task axis.
    """
    g = scenario.gains
    if scenario.readings.theta == "per_axis":
        return (g.theta1[0], g.theta2[0]), (g.theta1[1], g.theta2[1])
    return g.theta1, g.theta2


def _with_rates(k, t) -> tuple:
    dk = ca.jacobian(k, t)
    return k, dk, ca.jacobian(dk, t)


def bounds_sx(t, scenario: Scenario) -> dict:
    """The scenario's bounds at time ``t`` as SX columns (time derivatives by CasADi AD).

    Parameters
    ----------
    t : casadi.SX
        Scalar time symbol.
    scenario : fxtsym.config.Scenario

    Returns
    -------
    dict of casadi.SX
        ``lower``, ``upper``: the safety set ``lower_i < x_i < upper_i``. Symmetric (kc):
        ``k_c, dk_c, ddk_c`` under ``readings.kc_sign`` (``lower = -k_c``, ``upper = k_c``; signed for
        ``"literal"``). Asymmetric: ``k_l, dk_l, ddk_l, k_u, dk_u, ddk_u``.
    """
    c = scenario.constraints
    if c.asymmetric:
        from fxtsym.blf import sympy_to_casadi
        from fxtsym.config import T

        lo, hi = c.expressions()
        kl = ca.vertcat(*[sympy_to_casadi(e, {T: t}) + 0 * t for e in lo])
        ku = ca.vertcat(*[sympy_to_casadi(e, {T: t}) + 0 * t for e in hi])
        out = dict(zip(("k_l", "dk_l", "ddk_l"), _with_rates(kl, t)))
        out.update(zip(("k_u", "dk_u", "ddk_u"), _with_rates(ku, t)))
        out.update(lower=kl, upper=ku)
        return out
    k, dk, ddk = bound_sx(t, scenario)
    return dict(k_c=k, dk_c=dk, ddk_c=ddk, lower=-k, upper=k)


def bound_sx(t, scenario: Scenario) -> tuple:
    """``(k_c, dk_c, ddk_c)`` of the symmetric (kc) under ``readings.kc_sign``.

    ``"abs"``: ``|offset_i + amp_i cos(freq_i t + phase_i)|`` written as
    ``sign(offset_i) (...)`` (smooth; the config ensures no sign change);
    ``"literal"``: as printed (``k_c2 < 0``).

    Parameters
    ----------
    t : casadi.SX
        Scalar time symbol.
    scenario : fxtsym.config.Scenario
        With symmetric ``[constraints]``.

    Returns
    -------
    tuple of casadi.SX
        The bound and its first two time derivatives, one entry per axis.
    """
    c = scenario.constraints
    raw = ca.vertcat(*[o + a * ca.cos(w * t + p) for o, a, w, p in zip(c.offset, c.amp, c.freq, c.phase)])
    if scenario.readings.kc_sign == "abs":
        raw = ca.vertcat(*[(1.0 if o >= 0 else -1.0) * raw[i] for i, o in enumerate(c.offset)])
    return _with_rates(raw, t)


def _run_grid(scenario: Scenario) -> np.ndarray:
    s = scenario.sim
    return np.arange(int(round(s.t_final / s.dt)) + 1) * s.dt


def design_bound(scenario: Scenario, options: ControllerSettings | None = None) -> tuple:
    """IBLF's constant bound per axis (``[controller] iblf_bound``).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    options : fxtsym.config.ControllerSettings, optional
        Default: ``scenario.controller``.

    Returns
    -------
    tuple
        Symmetric bounds: ``k_c`` per axis (``"min"``: ``min_t |k_c_i(t)| = |offset_i| - amp_i``).
        Asymmetric bounds: ``(k_l, k_u)``, the tightest constant box ``max_t k_l``, ``min_t k_u`` over
        the control grid of ``[sim]``.
    """
    options = options or scenario.controller
    c = scenario.constraints
    if c.asymmetric:
        import sympy as sp

        from fxtsym.config import T

        lo, hi = c.expressions()
        grid = _run_grid(scenario)
        ev = [np.broadcast_to(np.asarray(sp.lambdify(T, e, "numpy")(grid), dtype=float), grid.shape)
              for e in (*lo, *hi)]
        m = len(lo)
        return tuple(float(v.max()) for v in ev[:m]), tuple(float(v.min()) for v in ev[m:])
    if options.iblf_bound == "min":
        s = [1.0 if (o >= 0 or scenario.readings.kc_sign == "abs") else -1.0 for o in c.offset]
        return tuple(si * (abs(o) - abs(a)) for si, o, a in zip(s, c.offset, c.amp))
    return tuple(float(v) for v in options.iblf_bound)


def validate(name: str, scenario: Scenario, options: ControllerSettings | None = None) -> list:
    """What a valid scenario can still get wrong for controller ``name``.

    The scenario validated itself (:func:`fxtsym.config.check`); left are the controller's name and
    options that override ``scenario.controller``.

    Parameters
    ----------
    name : str
        A key of :data:`fxtsym.laws.registry.REGISTRY`.
    scenario : fxtsym.config.Scenario
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.

    Returns
    -------
    list of str
        Messages naming the parameter and the broken condition.
    """
    if not isinstance(scenario, Scenario):
        return [f"scenario must be a fxtsym.config.Scenario (fxtsym.load(path) or fxtsym.paper_scenario()), "
                f"got {scenario!r} ({type(scenario).__name__})"]
    if options is not None and not isinstance(options, ControllerSettings):
        return [f"options must be a fxtsym.config.ControllerSettings or None, got {type(options).__name__}"]
    from fxtsym.plugins import PluginError

    try:
        scenario.plugins.load()  # a law of the scenario's own plugins (idempotent; workers load them here)
    except PluginError as exc:
        return [str(exc)]
    out = []
    known = names()
    if name not in known:
        out.append(f"controller must be one of {', '.join(known)}, got {name!r}")
    if options is not None and options is not scenario.controller:
        from dataclasses import replace

        try:
            replace(scenario, controller=options)
        except ConfigError as exc:
            out += exc.problems
    return out


@dataclass(frozen=True)
class Controller:
    """A built controller. :attr:`step` is the ``casadi.Function`` (see the module docstring).

    Attributes
    ----------
    name : str
        A registered name (:func:`fxtsym.laws.registry.names`).
    spec : fxtsym.laws.registry.ControllerSpec
        Its registry entry.
    n : int
        Joints.
    m : int
        Task axes (``n`` for n <= 3, 3 for n > 3).
    l : int
        RBF nodes per axis (0 for model-based controllers).
    n_W : int
        Size of the ``W`` input (``m l``; 0 for model-based).
    n_xa : int
        Size of the admittance state ``xa`` (``2 m``).
    nn_law : str or None
        ``"fixed_time"`` (s3_22), ``"sigma"`` or ``None``.
    design : casadi.Function
        ``design(eta1, eta2, x_r, dx_r, ddx_r, k_c, dk_c, ddk_c) -> alpha, dalpha, gain, V1``
        (per axis; asymmetric bounds: ``k_l, dk_l, ddk_l, k_u, dk_u, ddk_u`` for the ``k_c`` inputs),
        the stabilising function (s3_9) and its AD derivative.
    bound : casadi.Function
        ``bound(t) -> lower, upper``: the safety set of the scenario.
    k_c_design : tuple or None
        IBLF's constant bound (``(k_l, k_u)`` for asymmetric bounds), ``None`` for TVIBLF.
    scenario : fxtsym.config.Scenario
        What it was built for.
    options : fxtsym.config.ControllerSettings
        The ``[controller]`` settings used.
    task : fxtsym.models.task.TaskModel
        The arm's task model.
    step : casadi.Function
        ``step(t, q, dq, fe, xa, W) -> tau, u, dxa, dW, ...`` (:data:`STEP_OUTPUTS`).
    plant : casadi.Function
        ``plant(q, dq, tau, fe) -> ddq`` of (eq1).
    human_force : casadi.Function
        ``human_force(t) -> fe`` of (fe).
    theta : tuple
        ``(theta1, theta2)`` under ``readings.theta``.
    """

    name: str
    spec: ControllerSpec
    scenario: Scenario
    options: ControllerSettings
    task: TaskModel
    step: ca.Function
    design: ca.Function
    plant: ca.Function
    human_force: ca.Function
    bound: ca.Function
    n: int
    m: int
    l: int
    n_W: int
    n_xa: int
    nn_law: str | None
    theta: tuple
    k_c_design: tuple | None

    @property
    def fixed_time(self) -> bool:
        """Fixed-time terms in the law (registry)."""
        return self.spec.fixed_time

    @property
    def time_varying(self) -> bool:
        """Time-varying bound in the law (registry)."""
        return self.spec.time_varying

    @property
    def nn(self) -> bool:
        """RBF network in the law (registry)."""
        return self.spec.nn

    def initial_admittance(self) -> np.ndarray:
        """``xa(0) = [x_d(0); dx_d(0)]``.

        Returns
        -------
        numpy.ndarray
            Shape ``(2 m,)``.
        """
        t = ca.SX.sym("t")
        xd, dxd, _ = desired_sx(t, self.scenario.trajectory, self.m)
        return np.asarray(ca.Function("xa0", [t], [ca.vertcat(xd, dxd)])(0.0)).ravel()

    def initial_state(self) -> np.ndarray:
        """Closed-loop state ``X(0) = [q0, dq0, x_r(0), dx_r(0), W(0) = 0]``.

        Returns
        -------
        numpy.ndarray
            Shape ``(2 n + 2 m + n_W,)``.
        """
        s = self.scenario.sim
        return np.concatenate([s.q0, s.dq0, self.initial_admittance(), np.zeros(self.n_W)])


def stabilising_function(scenario: Scenario, *, fixed_time: bool,
                         options: ControllerSettings | None = None) -> ca.Function:
    """The stabilising function (s3_9) of the scenario's laws, as the controllers build it.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Gains, readings, barrier and bounds (symmetric or asymmetric).
    fixed_time : bool
        With the fixed-time terms (FxTTVIBLF) or without (IBLF, TVIBLF).
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.

    Returns
    -------
    casadi.Function
        :func:`fxtsym.laws.stabilising.design_function` ``-> alpha, dalpha, gain, V1`` (cached).
    """
    options = options or scenario.controller
    g, rd = scenario.gains, scenario.readings
    theta1, theta2 = effective_theta(scenario)
    return design_function(scenario.m, tuple(theta1), tuple(theta2), tuple(g.kappa1), g.p_c, g.q_c,
                           rd.alpha_exponent, rd.omega, float(options.eps), fixed_time, options.blf_order,
                           options.blf_tau, barrier=scenario.barrier.spec,  # issue 18: V, name or integrand
                           asymmetric=scenario.constraints.asymmetric)


def _compiled_gains(g) -> dict:
    """The ``[gains]`` entering the law after (s3_9), as the constants the step has always used."""
    return dict(k1=ca.DM(list(g.k1)), k2=ca.DM(list(g.k2)), k3=ca.DM(list(g.k3)), k4=g.k4, k5=g.k5)


@dataclass(frozen=True)
class LawTerms:
    """What a law function returns (:attr:`fxtsym.laws.registry.ControllerSpec.build`).

    Attributes
    ----------
    u : casadi.SX
        The task-space force ``u`` (``m`` entries); the joint torque is ``tau = J^T u`` (eq3) (or the
        redundant arm's null-space split).
    dW : casadi.SX, optional
        The rate of the law's state ``W`` (:meth:`fxtsym.laws.registry.ControllerSpec.state_size` entries);
        default: none (a law without state).
    """

    u: object
    dW: object = None


class LawBlocks:
    """The shared building blocks a law is written from (what :func:`build_controller` gives a law function).

    Symbols of one sample of the step (CasADi SX, per task axis unless said otherwise):

    * measurements and state: ``t``, ``q``, ``dq`` (joints), ``fe`` (human force), ``W`` (the law's state);
    * task and reference: ``x = eta1`` (task position), ``dx = eta2 = J dq``, ``x_r``, ``dx_r``, ``ddx_r``
      (admittance model (eq10)), ``x_d`` (the desired reference);
    * backstepping (s3_1), (s3_9): ``z1 = x - x_r``, ``z2 = dx - alpha``, ``alpha``, ``dalpha`` (its total
      time derivative by AD), ``gain`` (the barrier's ``g = V_z1/z1`` at ``z1``, ``k^2/(k^2 - eta1^2)`` for
      the paper's), ``k``, ``dk`` (the bound the law uses, half-widths for asymmetric bounds);
    * the task model :attr:`task` (``Mx``, ``Cx``, ``Gx``, ``Fx``, ``J`` of (eq4)), the scenario, the
      ``[controller]`` options and :attr:`gains` (``k1 .. k5``, possibly runtime symbols in an export);
    * ``spec``: the law's registry entry (its ``fixed_time``, ``time_varying``).

    And the paper's terms as functions, so a law is a few lines: :meth:`feedback`,
    :meth:`model_compensation`, :meth:`rbf_features`, :meth:`nn_output`, :meth:`adaptive_law`,
    :meth:`signed_power`, :meth:`smooth_sign`.

    Parameters
    ----------
    **kw
        The blocks above by name (the engine builds them; a law only reads them).
    """

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def signed_power(self, z, r: float, eps: float | None = None):
        """``sig(z)^r = sign(z)|z|^r`` (regularised by ``eps``; default the law's for undifferentiated powers).

        Parameters
        ----------
        z : casadi.SX
        r : float
        eps : float, optional

        Returns
        -------
        casadi.SX
        """
        return signed_power(z, r, self.eps_rest if eps is None else eps)

    def smooth_sign(self, z, width: float = 1e-2):
        """``z/sqrt(z^2 + width^2)``: a C-infinity stand-in for ``sign(z)`` (sliding-mode terms), slope ``1/width`` at 0.

        Parameters
        ----------
        z : casadi.SX
        width : float
            Boundary-layer width (same unit as ``z``).

        Returns
        -------
        casadi.SX
        """
        return z / (ca.sqrt(z * z + width * width))

    def feedback(self, fixed_time: bool | None = None):
        """``-f_e - g z1 - k1 z2 [- 2^-p k2 sig(z2)^(2p-1) - 2^-q k3 sig(z2)^(2q-1)]`` of (s3_14)/(s3_32).

        Parameters
        ----------
        fixed_time : bool, optional
            With the fixed-time terms (default: the law's ``spec.fixed_time``).

        Returns
        -------
        casadi.SX
        """
        g = self.scenario.gains
        fb = -self.fe - self.gain * self.z1 - self.gains["k1"] * self.z2
        if self.spec.fixed_time if fixed_time is None else fixed_time:
            fb = (fb - 2.0 ** (-g.p_c) * self.gains["k2"] * signed_power(self.z2, 2 * g.p_c - 1)
                  - 2.0 ** (-g.q_c) * self.gains["k3"] * signed_power(self.z2, 2 * g.q_c - 1, self.eps_rest))
        return fb

    def model_compensation(self, known: str | None = None):
        """``G_x + M_x dalpha + C_x alpha [+ F_x]``: the model terms of (s3_14).

        Parameters
        ----------
        known : {"all_but_F", "all"}, optional
            Whether ``F_x`` is compensated (default ``[readings] model_based_known``).

        Returns
        -------
        casadi.SX
        """
        task = self.task
        u = task.Gx + task.Mx @ self.dalpha + task.coriolis(self.alpha)
        if (known or self.scenario.readings.model_based_known) == "all":
            u = u + task.Fx
        return u

    def rbf_features(self):
        """``S(Z)``, ``Z = [q, dq, alpha, dalpha]``: the RBF hidden layer (s3_20) of ``[nn]``.

        Returns
        -------
        casadi.SX
            ``l`` entries.
        """
        Z = ca.vertcat(self.q, self.dq, self.alpha, self.dalpha)
        return rbf_features(Z, self.scenario.nn.centers, self.scenario.nn.width)

    def nn_output(self, S):
        """``W^T S`` per axis (``W`` row-major, ``l`` weights per axis).

        Parameters
        ----------
        S : casadi.SX

        Returns
        -------
        casadi.SX
        """
        return nn_output(self.W, S, self.m)

    def adaptive_law(self, S, law: str | None = None):
        """The weight rate: (s3_22) (``law="fixed_time"``) or the sigma-modification (``"sigma"``).

        Parameters
        ----------
        S : casadi.SX
            :meth:`rbf_features`.
        law : {"fixed_time", "sigma"}, optional
            Default :attr:`nn_law` (``[controller] nn_law``, ``auto``: by the law's ``fixed_time``).

        Returns
        -------
        casadi.SX
        """
        g, nn, G = self.scenario.gains, self.scenario.nn, self.gains
        return adaptive_law(self.W, S, self.z2, law=law or self.nn_law, k4=G["k4"], k5=G["k5"], p_c=g.p_c,
                            q_c=g.q_c, eps=self.eps_rest, gamma=G.get("gamma", nn.gamma),
                            gain_on=self.scenario.readings.nn_gain, sigma_gamma=G.get("sigma_gamma", nn.sigma_gamma),
                            sigma=G.get("sigma", nn.sigma))


def _call_law(sp_, blocks: LawBlocks, n_W: int):
    """``sp_.build(blocks)``, its result checked: a plugin's error names the law's function, never a traceback."""
    from fxtsym.plugins import PluginError, _where

    where = f"law {sp_.name!r} ({sp_.source})"
    try:
        out = sp_.build(blocks)
    except PluginError:
        raise
    except Exception as exc:  # noqa: BLE001 -- the user's code: one line naming it, at its own line (not CasADi's)
        at = _where(exc, (str(Path(sp_.source.rsplit(":", 1)[0]).resolve()),))
        msg = " ".join(str(exc).split())  # CasADi's messages span lines: one line, as every plugin error
        raise PluginError(f"{where} raised at {at}: {type(exc).__name__}: {msg}") from None
    if not isinstance(out, LawTerms):
        raise PluginError(f"{where} must return fxtsym.LawTerms(u=..., dW=...), got {type(out).__name__}")
    m = blocks.m
    try:
        u = ca.SX(out.u) if not isinstance(out.u, ca.SX) else out.u
        dW = ca.SX.zeros(0, 1) if out.dW is None else (ca.SX(out.dW) if not isinstance(out.dW, ca.SX) else out.dW)
    except Exception as exc:  # noqa: BLE001
        raise PluginError(f"{where}: u and dW must be CasADi SX expressions of the blocks, got "
                          f"{type(out.u).__name__}, {type(out.dW).__name__} ({exc})") from None
    if u.shape != (m, 1):
        raise PluginError(f"{where}: u must have shape ({m}, 1) (one entry per task axis), got {u.shape}")
    if dW.shape != (n_W, 1) and not (n_W == 0 and dW.numel() == 0):
        raise PluginError(f"{where}: dW must have shape ({n_W}, 1) (the law's state size), got {dW.shape}")
    free = set(ca.symvar(ca.vertcat(u, dW))) if (u.numel() + dW.numel()) else set()
    allowed = {blocks.t, *ca.symvar(blocks.q), *ca.symvar(blocks.dq), *ca.symvar(blocks.fe), *ca.symvar(blocks.xa),
               *ca.symvar(blocks.W), *blocks.inputs}
    stray = sorted(str(v) for v in free if not any(ca.is_equal(v, a) for a in allowed))
    if stray:
        raise PluginError(f"{where}: u or dW depends on symbols that are not inputs of the step: {', '.join(stray)} "
                          f"(build the law from the blocks' symbols only)")
    return u, (dW if dW.numel() else ca.SX.zeros(0, 1))


def _law(sp_, scenario, options, task, design, fe, xa, W, x, ref, b, gains, alpha_fn=None, t=None,
         inputs=()) -> tuple:
    """The law of one controller over given reference ``ref = (x_d, dx_d, ddx_d)`` and bounds ``b``.

    ``b`` has the keys of :func:`bounds_sx` (symbols for runtime bounds, the scenario's schedule for the
    step); ``gains`` the ``k1 .. k5`` of (s3_14), (s3_22). ``alpha_fn`` replaces ``design`` (runtime
    ``kappa1``, ``theta``). The law itself is the registered function ``sp_.build`` over :class:`LawBlocks`;
    ``inputs`` are the further symbols it may depend on (runtime reference, bounds, gains, origin).
    Returns ``(k_design, outputs, nn_law)``.
    """
    c = scenario.constraints
    m = task.m
    q, dq = task.q, task.dq
    eps_rest = float(options.eps) if options.reg_scope == "all" else 0.0
    dx = task.J @ dq
    x_d, dx_d, ddx_d = ref
    dxa, ddxr = admittance_accel(xa, fe, x_d, dx_d, ddx_d, scenario.admittance)
    xr, dxr = xa[:m], xa[m:]
    zeros = ca.DM.zeros(m)
    k_design = None
    if c.asymmetric:
        if sp_.time_varying:
            kin = {k: b[k] for k in ("k_l", "dk_l", "ddk_l", "k_u", "dk_u", "ddk_u")}
        else:
            k_design = design_bound(scenario, options)
            kin = dict(k_l=ca.DM(list(k_design[0])), dk_l=zeros, ddk_l=zeros,
                       k_u=ca.DM(list(k_design[1])), dk_u=zeros, ddk_u=zeros)
        k, dk = 0.5 * (kin["k_u"] - kin["k_l"]), 0.5 * (kin["dk_u"] - kin["dk_l"])
        bound_out = 0.5 * (b["upper"] - b["lower"])
    else:
        if sp_.time_varying:
            kin = dict(k_c=b["k_c"], dk_c=b["dk_c"], ddk_c=b["ddk_c"])
        else:
            k_design = design_bound(scenario, options)
            kin = dict(k_c=ca.DM(list(k_design)), dk_c=zeros, ddk_c=zeros)
        k, dk, bound_out = kin["k_c"], kin["dk_c"], b["k_c"]
    d = (alpha_fn or design)(eta1=x, eta2=dx, x_r=xr, dx_r=dxr, ddx_r=ddxr, **kin)
    alpha, dalpha, gain, V1i = d["alpha"], d["dalpha"], d["gain"], d["V1"]
    z1 = x - xr
    z2 = dx - alpha
    nn_law = None
    if sp_.nn:
        nn_law = options.nn_law if options.nn_law != "auto" else ("fixed_time" if sp_.fixed_time else "sigma")
    blocks = LawBlocks(spec=sp_, scenario=scenario, options=options, task=task, m=m, t=t, q=q, dq=dq, fe=fe, xa=xa,
                       W=W, x=x, dx=dx, x_r=xr, dx_r=dxr, ddx_r=ddxr, x_d=x_d, dx_d=dx_d, ddx_d=ddx_d, k=k, dk=dk,
                       z1=z1, z2=z2, alpha=alpha, dalpha=dalpha, gain=gain, gains=gains, eps_rest=eps_rest,
                       nn_law=nn_law, inputs=tuple(v for s_ in inputs for v in ca.symvar(s_)))
    u, dW = _call_law(sp_, blocks, W.numel())
    tau = task.torque(u)
    V2 = 0.5 * ca.dot(z2, task.Mx @ z2)
    V3 = 0.5 * ca.sumsqr(W) if W.numel() else ca.SX(0)
    outs = dict(tau=tau, u=u, dxa=dxa, dW=dW, z1=z1, z2=z2, alpha=alpha, dalpha=dalpha, x=x, dx=dx,
                x_r=xr, dx_r=dxr, ddx_r=ddxr, x_d=x_d, k_c=k * ca.SX.ones(m), dk_c=dk * ca.SX.ones(m),
                bound=bound_out, V1=ca.sum1(V1i), V2=V2, V3=V3, lower=b["lower"], upper=b["upper"])
    return k_design, outs, nn_law


def build_controller(name: str, scenario: Scenario, options: ControllerSettings | None = None) -> Controller:
    """Build controller ``name`` for ``scenario``.

    Parameters
    ----------
    name : str
        A key of :data:`fxtsym.laws.registry.REGISTRY`.
    scenario : fxtsym.config.Scenario
        A valid scenario (any arm, barrier and bounds the config accepts).
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.

    Returns
    -------
    Controller

    Raises
    ------
    ConfigError
        Listing every problem (unknown name, bad option).
    """
    problems = validate(name, scenario, options)
    if problems:
        raise ConfigError(problems)
    options = options or scenario.controller
    sp_ = spec(name)
    g = scenario.gains
    task = task_model(scenario)
    n, m = task.n, task.m
    theta1, theta2 = effective_theta(scenario)
    design = stabilising_function(scenario, fixed_time=sp_.fixed_time, options=options)

    t = ca.SX.sym("t")
    q, dq = task.q, task.dq
    fe = ca.SX.sym("fe", m)
    xa = ca.SX.sym("xa", 2 * m)
    l = scenario.nn.nodes if sp_.nn else 0
    n_W = _state_size(sp_, scenario, m)
    W = ca.SX.sym("W", n_W)
    ref = desired_sx(t, scenario.trajectory, m)
    b = bounds_sx(t, scenario)
    k_design, outs, nn_law = _law(sp_, scenario, options, task, design, fe, xa, W, task.x, ref, b,
                                  _compiled_gains(g), t=t, inputs=(t, q, dq, fe, xa, W))
    step = ca.Function(f"ctrl_{name.replace('-', '_')}", [t, q, dq, fe, xa, W],
                       ca.cse([outs[o] for o in STEP_OUTPUTS]), list(STEP_INPUTS), list(STEP_OUTPUTS))
    bt = ca.SX.sym("t")
    bb = bounds_sx(bt, scenario)
    bound = ca.Function("bound", [bt], [bb["lower"] + 0 * bt, bb["upper"] + 0 * bt], ["t"], ["lower", "upper"])
    hf = ca.Function("human_force", [bt], [human_force_sx(bt, scenario.admittance)], ["t"], ["fe"])
    return Controller(name, sp_, scenario, options, task, step, design, task.forward_dynamics(), hf, bound,
                      n, m, l, n_W, 2 * m, nn_law, (tuple(theta1), tuple(theta2)), k_design)


def _state_size(sp_, scenario, m: int) -> int:
    """The law's state size, a plugin's ``state`` function checked (a non-negative integer)."""
    from fxtsym.plugins import PluginError

    try:
        n_W = sp_.state_size(scenario, m)
    except Exception as exc:  # noqa: BLE001 -- the user's code
        raise PluginError(f"law {sp_.name!r} ({sp_.source}): state(scenario, m) raised {type(exc).__name__}: "
                          f"{exc}") from None
    if not (isinstance(n_W, int) and 0 <= n_W <= 100_000):
        raise PluginError(f"law {sp_.name!r} ({sp_.source}): state(scenario, m) must be an integer in "
                          f"[0, 100000], got {n_W!r}")
    return n_W


def runtime_input_names(scenario: Scenario, *, reference: str = "runtime", bounds: str = "runtime") -> tuple:
    """Names of the runtime reference and bound inputs of :func:`law_function`, in order.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        Symmetric (kc) or asymmetric bounds.
    reference, bounds : {"runtime", "scenario"}
        Which schedules become inputs.

    Returns
    -------
    tuple of str
        ``x_d, dx_d, ddx_d`` (reference), then ``k_c, dk_c, ddk_c`` (symmetric) or
        ``k_l, dk_l, ddk_l, k_u, dk_u, ddk_u`` (asymmetric); each has ``m`` entries.
    """
    out = REFERENCE_INPUTS if reference == "runtime" else ()
    if bounds == "runtime":
        asym = scenario.constraints.asymmetric
        out += ("k_l", "dk_l", "ddk_l", "k_u", "dk_u", "ddk_u") if asym else ("k_c", "dk_c", "ddk_c")
    return out


def _runtime_alpha(ctl: Controller, G: dict):
    """(s3_9) with runtime ``kappa1``, ``theta1``, ``theta2``: the law is linear in each of them.

    ``kappa1`` enters as ``-kappa1 z1`` (total derivative ``-kappa1 (eta2 - dx_r)``); each theta term is
    the difference of the design with that theta set to 1 and the design without fixed-time terms.
    """
    from fxtsym.laws.stabilising import design_function

    sc, o = ctl.scenario, ctl.options
    g, rd = sc.gains, sc.readings
    m = ctl.m
    zero, one = (0.0,) * m, (1.0,) * m

    def build(t1, t2, fixed):
        return design_function(m, t1, t2, zero, g.p_c, g.q_c, rd.alpha_exponent, rd.omega, float(o.eps), fixed,
                               o.blf_order, o.blf_tau, barrier=sc.barrier.spec,  # issue 18: V, name or integrand
                               asymmetric=sc.constraints.asymmetric)

    base = build(zero, zero, False)
    terms = [(G["theta1"], build(one, zero, True)), (G["theta2"], build(zero, one, True))] if ctl.fixed_time else []

    def alpha_fn(**kw):
        d0 = base(**kw)
        z1 = kw["eta1"] - kw["x_r"]
        alpha = d0["alpha"] - G["kappa1"] * z1
        dalpha = d0["dalpha"] - G["kappa1"] * (kw["eta2"] - kw["dx_r"])
        for th, f in terms:
            d1 = f(**kw)
            alpha = alpha + th * (d1["alpha"] - d0["alpha"])
            dalpha = dalpha + th * (d1["dalpha"] - d0["dalpha"])
        return dict(alpha=alpha, dalpha=dalpha, gain=d0["gain"], V1=d0["V1"])

    return alpha_fn


def law_function(ctl: Controller, *, reference: str = "runtime", bounds: str = "runtime",
                 gains: str = "compiled") -> ca.Function:
    """The controller's law with the reference, the bounds, the gains and the task origin as inputs.

    What :mod:`fxtsym.codegen` exports for a robot: the admittance state is the error
    ``e = [x_r - x_d; dx_r - dx_d]`` of (eq10) (``x_r = x_d + e``), the task position is
    ``x = fk(q) - origin`` (pose tasks: ``phi = q_1 + ... + q_n`` besides), and every schedule chosen
    ``"runtime"`` is an input instead of a function of ``t``. With the scenario's schedules, the scenario's
    origin and ``e = xa - [x_d; dx_d]`` it is :attr:`Controller.step` (up to rounding).

    For IBLF (constant bound) runtime bounds are the *safety set* only (outputs ``lower``, ``upper``,
    ``bound``); the law keeps its constant bound ``k_c_design``.

    Parameters
    ----------
    ctl : Controller
        A built controller.
    reference, bounds : {"runtime", "scenario"}
        ``"runtime"``: ``x_d, dx_d, ddx_d`` (resp. the bound and its first two rates,
        :func:`runtime_input_names`) are inputs.
    gains : {"compiled", "runtime"}
        ``"runtime"``: :data:`RUNTIME_GAINS` are inputs (``m`` entries each, ``k4``, ``k5`` scalars).

    Returns
    -------
    casadi.Function
        Inputs ``t, q, dq, fe, e, W, origin``, then ``in_<name>`` for each of :func:`runtime_input_names`,
        then ``g_<name>`` for each of :data:`RUNTIME_GAINS`; outputs :data:`STEP_OUTPUTS`.

    Raises
    ------
    ValueError
        An option outside its choices.
    """
    for opt, val, ok in (("reference", reference, ("runtime", "scenario")), ("bounds", bounds, ("runtime", "scenario")),
                         ("gains", gains, ("compiled", "runtime"))):
        if val not in ok:
            raise ValueError(f"{opt} must be one of {', '.join(ok)}, got {val!r}")
    from fxtsym.models.task import coordinates

    sc, task, m = ctl.scenario, ctl.task, ctl.m
    t = ca.SX.sym("t")
    fe, e, W = ca.SX.sym("fe", m), ca.SX.sym("e", 2 * m), ca.SX.sym("W", ctl.n_W)
    origin = ca.SX.sym("origin", 2)
    x = coordinates(task, task.q, origin)
    names = runtime_input_names(sc, reference=reference, bounds=bounds)
    syms = {nm: ca.SX.sym(nm, m) for nm in names}
    ref = tuple(syms[k] for k in REFERENCE_INPUTS) if reference == "runtime" else desired_sx(t, sc.trajectory, m)
    if bounds == "runtime":
        if sc.constraints.asymmetric:
            b = {k: syms[k] for k in names if k.endswith(("k_l", "k_u"))}
            b.update(lower=syms["k_l"], upper=syms["k_u"])
        else:
            b = dict(k_c=syms["k_c"], dk_c=syms["dk_c"], ddk_c=syms["ddk_c"], lower=-syms["k_c"], upper=syms["k_c"])
    else:
        b = bounds_sx(t, sc)
    xa = ca.vertcat(ref[0] + e[:m], ref[1] + e[m:])
    g = sc.gains
    alpha_fn = None
    if gains == "runtime":
        G = {k: ca.SX.sym(k, 1 if k in ("k4", "k5") else m) for k in RUNTIME_GAINS}
        alpha_fn = _runtime_alpha(ctl, G)
        gain_in = [G[k] for k in RUNTIME_GAINS]
    else:
        G, gain_in = _compiled_gains(g), []
    ins = [t, task.q, task.dq, fe, e, W, origin, *(syms[k] for k in names), *gain_in]
    _, outs, _ = _law(ctl.spec, sc, ctl.options, task, ctl.design, fe, xa, W, x, ref, b, G, alpha_fn, t=t, inputs=ins)
    in_names = ["t", "q", "dq", "fe", "e", "W", "origin", *("in_" + k for k in names),
                *("g_" + k for k in (RUNTIME_GAINS if gains == "runtime" else ()))]
    return ca.Function(f"law_{ctl.name.replace('-', '_')}", ins, ca.cse([outs[o] for o in STEP_OUTPUTS]), in_names,
                       list(STEP_OUTPUTS))


def runtime_values(scenario: Scenario) -> dict:
    """The values of the inputs ``g_<name>`` of :func:`runtime_law` for ``scenario``.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario

    Returns
    -------
    dict of str to numpy.ndarray
        :data:`RUNTIME_GAINS` (``theta`` under ``readings.theta``) and :data:`RUNTIME_NN_GAINS`
        (``sigma`` resolved: ``[nn] sigma`` or ``k4``).
    """
    g, nn = scenario.gains, scenario.nn
    th1, th2 = effective_theta(scenario)
    vals = dict(kappa1=g.kappa1, theta1=th1, theta2=th2, k1=g.k1, k2=g.k2, k3=g.k3, k4=g.k4, k5=g.k5,
                gamma=nn.gamma, sigma_gamma=nn.sigma_gamma, sigma=nn.sigma_of(g.k4))
    return {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in vals.items()}


def runtime_law(ctl: Controller, runtime=None) -> ca.Function:
    """:attr:`Controller.step` with the gains and the task origin as inputs (one build for many gains).

    The law of :func:`build_controller` over the scenario's reference and bounds, with
    :data:`RUNTIME_GAINS` (``kappa1``, ``theta`` through the linear form of :func:`law_function`) and
    :data:`RUNTIME_NN_GAINS` as inputs, and ``x = fk(q) - origin``. With :func:`runtime_values` and
    :func:`fxtsym.models.task.task_origin` of the controller's scenario it equals :attr:`Controller.step` to
    rounding.

    Parameters
    ----------
    ctl : Controller
        A built controller (its scenario fixes everything else).
    runtime : iterable of str, optional
        The gains that are inputs (default all); the others are the scenario's constants, as in
        :attr:`Controller.step` (their inputs are then unused), so a law that varies no ``kappa1`` or
        ``theta`` keeps the compiled (s3_9).

    Returns
    -------
    casadi.Function
        Inputs ``t, q, dq, fe, xa, W, origin``, then ``g_<name>`` for each of :data:`RUNTIME_GAINS` and
        :data:`RUNTIME_NN_GAINS` (``m`` entries each, ``k4, k5`` and the NN gains scalars); outputs
        :data:`STEP_OUTPUTS`.
    """
    from fxtsym.models.task import coordinates

    sc, task, m = ctl.scenario, ctl.task, ctl.m
    names = RUNTIME_GAINS + RUNTIME_NN_GAINS
    runtime = set(names if runtime is None else runtime)
    t = ca.SX.sym("t")
    fe, xa, W = ca.SX.sym("fe", m), ca.SX.sym("xa", 2 * m), ca.SX.sym("W", ctl.n_W)
    origin = ca.SX.sym("origin", 2)
    x = coordinates(task, task.q, origin)
    syms = {k: ca.SX.sym(k, 1 if k in ("k4", "k5") + RUNTIME_NN_GAINS else m) for k in names}
    G = dict(_compiled_gains(sc.gains))
    th1, th2 = effective_theta(sc)
    G.update(kappa1=ca.DM(list(sc.gains.kappa1)), theta1=ca.DM(list(th1)), theta2=ca.DM(list(th2)),
             gamma=sc.nn.gamma, sigma_gamma=sc.nn.sigma_gamma, sigma=sc.nn.sigma)
    G.update({k: syms[k] for k in runtime})
    alpha_fn = _runtime_alpha(ctl, G) if runtime & {"kappa1", "theta1", "theta2"} else None
    ref = desired_sx(t, sc.trajectory, m)
    b = bounds_sx(t, sc)
    ins = [t, task.q, task.dq, fe, xa, W, origin, *(syms[k] for k in names)]
    _, outs, _ = _law(ctl.spec, sc, ctl.options, task, ctl.design, fe, xa, W, x, ref, b, G, alpha_fn, t=t, inputs=ins)
    return ca.Function(f"rlaw_{ctl.name.replace('-', '_')}", ins, ca.cse([outs[o] for o in STEP_OUTPUTS]),
                       ["t", "q", "dq", "fe", "xa", "W", "origin", *("g_" + k for k in names)], list(STEP_OUTPUTS))
