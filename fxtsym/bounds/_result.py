"""Every number of ``fxtsym tmax`` for one scenario (:func:`compute`) and its JSON form."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from fxtsym.bounds._barrier import barrier_constants
from fxtsym.bounds._certification import (MatrixBound, _mass_matrices_in_c2, lambda_max_cartesian, lambda_max_joint,
                                          lambda_max_mx_closed_form)
from fxtsym.bounds._constants import (alpha_beta, lambdas, lemma3_constants, lemma3_exponent_of, model_based_v,
                                      residual_set, sigma_bound, tmax_classical, tmax_tight, v_for_residual)
from fxtsym.bounds._sensitivity import most_sensitive, sensitivity
from fxtsym.bounds._workspace import reference_envelope, tmax_problems, workspace_box
from fxtsym.config import BoundsSettings, ConfigError, Scenario, paper_scenario

__all__ = ["TmaxResult", "compute"]

_V_DEFAULT = 0.5


@dataclass
class TmaxResult:
    """Every number of ``fxtsym tmax`` (see :meth:`to_json`)."""

    source: str
    """Where the scenario came from (file name or ``"paper (Table I)"``)."""
    settings: BoundsSettings
    """The ``[bounds]`` assumptions used (``v`` resolved)."""
    p: float
    """``p_c`` (Lemma 1)."""
    q: float
    """``q_c`` (Lemma 1)."""
    n: int
    """Task-space axes ``m``."""
    nodes: int
    """RBF nodes ``l`` per axis."""
    lam: dict
    """``lambda_1 .. lambda_6`` of (s3_1111), (s3_17), (s3_31), with ``lambda_max(M_x)``."""
    lam_printed_M: dict
    """The same with the joint-space ``lambda_max(M)`` the paper prints."""
    n1: float
    """``n_1`` of Lemma 3."""
    n2: float
    """``n_2`` of Lemma 3."""
    lemma3: dict
    """Which exponent Lemma 3 is applied at (``lemma3_exponent``) and its constants."""
    alpha: float
    """``alpha`` of (s3_38)."""
    beta: float
    """``beta`` of (s3_38)."""
    sigma: float
    """``sigma`` of (s3_28)."""
    sigma_total: float
    """``sigma + 1/2 ||eps_bar||^2`` (what (s3_37) needs)."""
    v: float
    """Lemma 1's ``v`` in ``(0, 1]``."""
    v_choice: str
    """How ``v`` was chosen (``[bounds] v``, ``residual_max``, ``--v`` or the default)."""
    T_max: float
    """Lemma 1's settling-time bound [s]."""
    T_tight: float
    """The least upper bound ``Gamma(m) Gamma(1 - m)/((p - q) alpha^m beta^(1-m))`` [s]."""
    residual_V: float
    """Residual set of Lemma 1 in ``V`` (with ``sigma_total``)."""
    residual_V_printed_sigma: float
    """The same with the paper's ``sigma`` alone."""
    model_based: dict
    """``v_1, v_2`` (s3_19) and the model-based ``T_max``."""
    lam_max_Mx: MatrixBound
    """``lambda_max(M_x)`` over the workspace (certified, sampled or unbounded)."""
    lam_max_Mx_box: MatrixBound
    """``lambda_max(M_x)`` over the constrained box itself."""
    lam_max_M: MatrixBound
    """Joint-space ``lambda_max(M)``."""
    limiting: dict
    """Which ``lambda`` limits ``alpha`` and ``beta``."""
    sens: dict
    """Sensitivities ``dT_max / d log g`` per gain."""
    v_curve: list
    """``{v, T_max, residual_V}`` over a grid of ``v`` in ``(0, 1]``."""
    envelope: dict
    """Radii the reference visits (:func:`reference_envelope`)."""
    closed_form_value: float | None = None
    """The 2-link closed form of ``lambda_max(M_x)`` at its maximiser, if any."""
    notes: list = field(default_factory=list)
    """Findings and caveats, in words."""
    simulation: dict | None = None
    """Comparison with closed-loop runs, if made."""
    joints: int = 2
    """Joints of the arm (``n`` above is the number of task axes ``m``)."""
    barrier: object = None
    """The barrier's constants (:class:`fxtsym.bounds._barrier.BarrierConstants`): ``c_up`` of the
    Lemma-2-type bound behind ``lambda_1, lambda_2``, ``c_low`` of ``|z1| <= sqrt(Omega/c_low)``."""

    @property
    def z1_bound(self) -> float | None:
        """``|z1_i| <= sqrt(Omega/c_low)`` in the residual set (the paper's ``sqrt(2 Omega)``); ``None`` if the
        barrier breaks the quadratic lower bound or ``Omega`` is not finite."""
        c_low = 0.5 if self.barrier is None else self.barrier.c_low
        if c_low is None or not math.isfinite(self.residual_V):
            return None
        return math.sqrt(2 * self.residual_V) if c_low == 0.5 else math.sqrt(self.residual_V / c_low)

    @property
    def certified(self) -> bool:
        """Whether ``lambda_max(M_x)``, hence ``lambda_3, lambda_4, alpha, beta, T_max``, are bounds."""
        return self.lam_max_Mx.certified and not self.lam_max_Mx.unbounded

    def to_json(self) -> dict:
        """The numbers as a JSON-ready dict (non-finite numbers as ``None``).

        Returns
        -------
        dict
        """
        from fxtsym._io import finite_json

        lm = self.lam_max_Mx
        status = ("unbounded" if lm.unbounded else "certified" if lm.certified else "sampled, not certified")
        return finite_json({
            "source": self.source,
            "assumptions": dataclasses.asdict(self.settings),
            "readings": {"theta": "per axis; lambda_1 = m^(1-p) min_i theta1_i, lambda_2 = min_i theta2_i",
                         "mass_matrix": "lambda_max(M_x) (V_2 = 1/2 z2^T M_x z2); paper prints lambda_max(M)",
                         "lemma3_exponent": self.settings.lemma3_exponent,
                         "sigma": "sigma of (s3_28); sigma_total = sigma + 1/2 ||eps_bar||^2 is used in the residual set"},
            "p_c": self.p, "q_c": self.q, "n": self.n, "m": self.n, "joints": self.joints, "l": self.nodes,
            "certified": self.certified,
            "lambda": self.lam,
            "lambda_with_joint_space_M": self.lam_printed_M,
            "n1": self.n1, "n2": self.n2, "lemma3": self.lemma3,
            "alpha": self.alpha, "beta": self.beta,
            "sigma": self.sigma, "sigma_total": self.sigma_total,
            "v": self.v, "v_choice": self.v_choice,
            "T_max": self.T_max, "T_tight": self.T_tight,
            "T_tight_same_v": self.T_tight / self.v if math.isfinite(self.T_tight) else None,
            "conservatism_T_max_over_T_tight_same_v": (self.T_max * self.v / self.T_tight
                                                       if math.isfinite(self.T_tight) else None),
            "residual_set": {"V_le": self.residual_V,
                             "z1_inf_le": self.z1_bound,
                             "V_le_with_printed_sigma": self.residual_V_printed_sigma,
                             **({} if self.barrier is None else {
                                 "c_low": self.barrier.c_low,
                                 "z1_reason": (None if self.barrier.c_low is not None else
                                               f"no bound: the barrier breaks {self.barrier.lower.statement} "
                                               f"({self.barrier.lower.reason})")})},
            "model_based": self.model_based,
            "lambda_max_Mx": {"value": lm.value, "status": status, "certified": lm.certified,
                              "sampled": lm.sampled, "method": lm.method, "attained": lm.lower,
                              "unbounded": lm.unbounded, "reason": lm.reason, "r_range": lm.r_range,
                              "closed_form": ("m2 + m1 / sin(q2)^2 (SymPy, 2-link point-mass arm)"
                                              if self.joints == 2 else None),
                              "closed_form_value": self.closed_form_value,
                              "box": self.lam_max_Mx_box.as_dict()},
            "lambda_max_M": self.lam_max_M.as_dict(),
            "limiting": self.limiting,
            "sensitivity": self.sens,
            "v_curve": self.v_curve,
            "x_r_envelope": self.envelope,
            "notes": self.notes,
            "simulation": self.simulation,
            "barrier": None if self.barrier is None else self.barrier.to_json(),
        })


def _argmin_label(d: dict, keys) -> list:
    mn = min(d[k] for k in keys)
    return [f"lambda{k}" for k in keys if d[k] <= mn * (1 + 1e-12)]


def _mx_bounds(scenario: Scenario, settings: BoundsSettings) -> tuple:
    """``lambda_max(M_x)`` on the workspace and on the box, ``lambda_max(M)`` over all q, the closed form.

    Memoised per arm, constraint set and settings (not the gains): a campaign's Lyapunov diagnostics ask for
    every gain point, and the certified search takes half a second."""
    key = _mx_key(scenario, settings)
    if key not in _MX_MEMO:
        if len(_MX_MEMO) >= 16:
            _MX_MEMO.pop(next(iter(_MX_MEMO)))
        _MX_MEMO[key] = _mx_bounds_uncached(scenario, settings)
    return _MX_MEMO[key]


#: _mx_bounds's results in this process
_MX_MEMO: dict = {}


def _workspace_search(scenario: Scenario, settings: BoundsSettings) -> tuple:
    """The settings of the searches of :func:`_mx_bounds`: ``(box, workspace)``, ``workspace`` None where it is the
    box's (one search)."""
    small = dataclasses.replace(settings, max_cells=max(10, settings.max_cells // 4))
    if scenario.plant.urdf:  # joint space: the workspace is the box of q, one search with the whole budget
        return dataclasses.replace(settings, workspace="box"), None
    box = dataclasses.replace(settings if scenario.n == 2 else small, workspace="box")
    return box, (None if settings.workspace == "box" else settings)


def mx_workspace(scenario: Scenario, settings: BoundsSettings):
    """``lambda_max(M_x)`` on the workspace alone (the first entry of :func:`_mx_bounds`, the same search): what the
    Lyapunov diagnostics need, without the box's and the joint-space searches ``fxtsym tmax`` reports beside it
    (for ``n >= 3`` two thirds of the certification's cost).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    settings : fxtsym.config.BoundsSettings

    Returns
    -------
    MatrixBound
    """
    key = _mx_key(scenario, settings)
    if key in _MX_MEMO:
        return _MX_MEMO[key][0]
    box, ws = _workspace_search(scenario, settings)
    return lambda_max_cartesian(scenario, ws if ws is not None else box)


def _mx_key(scenario: Scenario, settings: BoundsSettings) -> tuple:
    from fxtsym.config._urdf import robot_key

    return (scenario.plant, scenario.constraints, scenario.sim, scenario.readings, scenario.bounds,
            robot_key(scenario.plant), settings)


def _mx_bounds_uncached(scenario: Scenario, settings: BoundsSettings) -> tuple:
    small = dataclasses.replace(settings, max_cells=max(10, settings.max_cells // 4))
    box, ws = _workspace_search(scenario, settings)
    lm_box = lambda_max_cartesian(scenario, box)
    lm = lm_box if ws is None else lambda_max_cartesian(scenario, ws)
    lm_joint = lambda_max_joint(scenario) if scenario.n == 2 else lambda_max_joint(
        dataclasses.replace(scenario, bounds=small))
    closed = None
    if scenario.n == 2 and not lm.unbounded:
        # the closed form is largest at the end of the c range with max |c|: it must lie in [attained, bound]
        d = _mass_matrices_in_c2()
        cf = lambda_max_mx_closed_form().subs(dict(zip(d["m"], scenario.masses)))
        closed = max(float(cf.subs(d["c"], cc)) for cc in lm.c2_range)
        if not (lm.lower * (1 - 1e-9) <= closed <= lm.value * (1 + 1e-12)):
            raise RuntimeError(f"certified lambda_max(M_x) [{lm.lower}, {lm.value}] disagrees with the closed form "
                               f"{closed}")
    return lm, lm_box, lm_joint, closed


def compute(scenario: Scenario | None = None, settings: BoundsSettings | None = None, *, v: float | None = None,
            source: str = "paper (Table I)", simulate: bool = False, envelope: bool = True) -> TmaxResult:
    """All bounds of ``fxtsym tmax`` for a scenario, after checking :func:`tmax_problems`.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario, optional
        Default :func:`fxtsym.config.paper_scenario`.
    settings : fxtsym.config.BoundsSettings, optional
        Replaces ``scenario.bounds``.
    v : float, optional
        Lemma 1's ``v`` (``--v``), overriding ``[bounds] v``.
    source : str
        Where the scenario came from (for the report).
    simulate : bool
        Also run :func:`fxtsym.bounds.compare_with_simulation`.
    envelope : bool
        Also compute :func:`fxtsym.bounds.reference_envelope`.

    Returns
    -------
    TmaxResult

    Raises
    ------
    ConfigError
        Listing every problem of :func:`tmax_problems`, before any long work.
    """
    scenario = scenario if scenario is not None else paper_scenario()
    if settings is not None:
        scenario = dataclasses.replace(scenario, bounds=settings)
    problems = tmax_problems(scenario, v)
    if problems:
        raise ConfigError(problems)
    settings = scenario.bounds if v is None else dataclasses.replace(scenario.bounds, v=v)
    g = scenario.gains
    p, q, m, l = g.p_c, g.q_c, g.n, scenario.nn.nodes
    notes = []
    lm, lm_box, lm_joint, closed_value = _mx_bounds(scenario, settings)
    Lam = lm.estimate
    # the inequalities taken from the barrier, with the scenario's barrier's constants (the paper's: 1, 1/2)
    bc = barrier_constants(scenario)
    c_up = bc.c_up if bc.c_up is not None else 1.0  # a placeholder only: every number resting on it is voided below
    lam = lambdas(g, l, Lam, lemma3_exponent=settings.lemma3_exponent, c_up=c_up)
    lam_M = lambdas(g, l, lm_joint.estimate, lemma3_exponent=settings.lemma3_exponent, c_up=c_up)
    qq = lemma3_exponent_of(q, settings.lemma3_exponent)
    n1, n2 = lemma3_constants(qq)
    lemma3 = {"exponent_used": qq,
              "printed": dict(zip(("n1", "n2"), lemma3_constants(q)), exponent=q),
              "applied": dict(zip(("n1", "n2"), lemma3_constants(2 * q - 1)), exponent=2 * q - 1)}
    alpha, beta = alpha_beta(lam, p)
    sig, sig_tot = sigma_bound(g, l, settings.W_bar, settings.eps_vector(m), lemma3_exponent=settings.lemma3_exponent)

    if settings.v is not None:
        vv, choice = settings.v, "given (--v or [bounds] v)"
    elif settings.residual_max is not None and alpha > 0 and beta > 0:
        vv = v_for_residual(alpha, beta, p, q, sig_tot, settings.residual_max)
        choice = f"largest v with residual set V <= [bounds] residual_max = {settings.residual_max:g}"
    else:
        # T_max decreases in v while the residual set grows without bound as v -> 1: no v minimises both
        vv, choice = (_V_DEFAULT, "default 0.5 (no v minimises both T_max and the residual set)") \
            if sig_tot > 0 else (1.0, "sigma = 0: v = 1")
    T = tmax_classical(alpha, beta, p, q, vv)
    Tt = tmax_tight(alpha, beta, p, q)
    om = residual_set(alpha, beta, p, q, sig_tot, vv)
    om_printed = residual_set(alpha, beta, p, q, sig, vv)
    if sig_tot > 0 and vv >= 1:
        notes.append("v = 1 with sigma > 0: Lemma 1 gives no residual set (Omega_x is the whole space)")

    v1, v2 = model_based_v(lam, p)
    mb = {"v1": v1, "v2": v2, "sigma": 0.0, "v": 1.0, "T_max": tmax_classical(v1, v2, p, q, 1.0),
          "T_tight": tmax_tight(v1, v2, p, q), "residual_V": 0.0,
          "note": "(s3_14) with F_x in u (Theorem 1); with F unknown (reading model_based_known='all_but_F') "
                  "-z2^T F_x adds a residual that this bound does not cover"}

    sens = sensitivity(g, l, Lam, vv, lemma3_exponent=settings.lemma3_exponent, c_up=c_up)
    if math.isfinite(T):
        term_a, term_b = 1 / (alpha * vv * (p - 1)), 1 / (beta * vv * (1 - q))
        limiting = {"alpha": _argmin_label(lam, ("1", "3", "5")), "beta": _argmin_label(lam, ("2", "4", "6")),
                    "v1": _argmin_label(lam, ("1", "3")), "v2": _argmin_label(lam, ("2", "4")),
                    "T_max_terms": {"1/(alpha v (p-1))": term_a, "1/(beta v (1-q))": term_b},
                    "dominant_term": "alpha" if term_a >= term_b else "beta",
                    "most_sensitive_gain": most_sensitive(sens["model_free"]),
                    "most_sensitive_gain_model_based": most_sensitive(sens["model_based"])}
    else:
        limiting = {"alpha": ["lambda3"], "beta": ["lambda4"],
                    "reason": "lambda_max(M_x) unbounded on the workspace: lambda3 = lambda4 = 0, T_max = inf"}

    vs = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99, 1.0]
    curve = [{"v": x, "T_max": tmax_classical(alpha, beta, p, q, x),
              "residual_V": residual_set(alpha, beta, p, q, sig_tot, x)} for x in vs]

    if bc.c_up is None:  # no Lemma-2-type constant: lambda_1, lambda_2 and all that rests on them are not bounds
        nan = math.nan
        for L_ in (lam, lam_M):
            L_["1"] = L_["2"] = nan
        alpha = beta = T = Tt = om = om_printed = nan
        mb.update(v1=nan, v2=nan, T_max=nan, T_tight=nan, residual_V=nan)
        curve = [{"v": c["v"], "T_max": nan, "residual_V": nan} for c in curve]
        why = f"the barrier breaks {bc.upper.statement}: {bc.upper.reason}"
        limiting = {"reason": f"no lambda_1, lambda_2: {why}"}
        sens = {"model_free": [], "model_based": [], "note": f"no T_max: {why}"}
        notes.append(f"no lambda_1, lambda_2, alpha, beta, v_1, v_2, T_max, T*, residual set: {why}")
    if bc.c_low is None:
        notes.append(f"no |z1| bound from the residual set: the barrier breaks {bc.lower.statement}: "
                     f"{bc.lower.reason}")
    notes += [f"barrier: {n_}" for n_ in bc.notes if "broken" not in n_]
    lo, hi = workspace_box(scenario, "union")
    width = max(b - a for a, b in zip(lo, hi))
    zb = (math.sqrt(2 * om) if bc.c_low == 0.5 else math.sqrt(om / bc.c_low)) \
        if bc.c_low is not None and math.isfinite(om) else None
    if zb is not None and zb > width:
        u = "rad" if scenario.plant.urdf else "m"  # a joint box is in rad
        notes.append(f"the residual set V <= {om:.4g} allows |z1_i| up to {zb:.3g} {u}, more than the "
                     f"width {width:.3g} {u} of the constrained box: with these gains Lemma 1 says nothing "
                     f"about the final tracking error (the barrier keeps x in the box anyway)")
    if not scenario.constraints.asymmetric and scenario.readings.kc_sign == "literal":
        notes.append("kc_sign = 'literal': the printed set |x2| <= k_c2 < 0 is empty; the workspace uses |k_c|")
    if lm.unbounded:
        notes.append(f"lambda_max(M_x) unbounded: {lm.reason}; set [bounds] workspace = 'annulus'")
    elif not lm.certified:
        notes.append(f"lambda_max(M_x) = {lm.sampled:.6g} is a SAMPLED maximum, not a bound ({lm.reason}): "
                     "lambda_3, lambda_4, alpha, beta, T_max and the residual set are not certified")
    env = reference_envelope(scenario) if envelope else {}
    if env.get("r_min") is not None and settings.workspace == "annulus":
        inside = settings.r_min <= env["r_min"] and env["r_max"] <= settings.r_max
        env["inside_annulus"] = bool(inside and settings.r_min <= env["r_x0"] <= settings.r_max)
        if not env["inside_annulus"]:
            notes.append(f"the reference envelope |x_r| in [{env['r_min']:.4g}, {env['r_max']:.4g}] m or |x(0)| = "
                         f"{env['r_x0']:.4g} m leaves the annulus [{settings.r_min}, {settings.r_max}] m")
    res = TmaxResult(source, settings, p, q, m, l, lam, lam_M, n1, n2, lemma3, alpha, beta, sig, sig_tot, vv,
                     choice, T, Tt, om, om_printed, mb, lm, lm_box, lm_joint, limiting, sens, curve, env,
                     closed_value, notes, joints=scenario.n, barrier=bc)
    if simulate:
        from fxtsym.bounds._simulation import compare_with_simulation

        res.simulation = compare_with_simulation(scenario, res)
    return res
