"""Serial planar manipulators: joint-space dynamics (eq1) and the Cartesian transform (eq3)/(eq4).

The model is derived symbolically (SymPy Euler-Lagrange) for ``n`` revolute
links with point masses at the link tips -- the model behind Section IV's
printed ``M`` and ``G`` -- and exported as CasADi SX expressions
(acados-style :func:`export_plant_model`). The Coriolis matrix is built from
Christoffel symbols, which is the choice that makes ``dM/dt - 2C`` skew
symmetric (Property 2); the matrix *as printed* in Section IV is available as
:func:`paper_two_link_printed` for the verifier. Beyond three links ``M`` is written in its
reduced closed form instead of being simplified (:func:`planar_arm_sympy`), which keeps the
derivation at about a second. The task maps (position, pose, the redundant arm's dynamically
consistent (eq4)) are :mod:`fxtsym.models.task`'s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

from typing import TYPE_CHECKING

import casadi as ca

# SymPy (and the core's sympy_to_casadi) is imported by the functions that derive: a loop taken from the
# disk cache never imports it (issue 20)
if TYPE_CHECKING:
    import sympy as sp

__all__ = ["true_arm_function", "PlanarArm", "paper_arm", "cartesian_coefficients", "planar_arm_sympy", "paper_two_link_printed",
           "PlantModel", "export_plant_model", "paper_disturbance_sympy", "GRAVITY"]

#: gravitational acceleration [m/s^2]; the paper does not print g, 9.81 is assumed
GRAVITY = 9.81


@dataclass(frozen=True)
class PlanarArm:
    """Parameters of an ``n``-link planar arm with point masses at the link tips.

    The programmatic twin of :class:`fxtsym.config.Plant` (the user-facing ``[plant]`` table):
    the same rules on every field, except that ``n = 1`` is allowed here, because the
    verifier's claims also evaluate one-link models; :class:`~fxtsym.config.Plant` asks
    ``n >= 2`` since a task space needs two axes. Build one from a scenario with
    :meth:`from_plant`.

    Parameters
    ----------
    masses : tuple of float
        Link masses ``m_i`` [kg], each finite and > 0 (Table I: ``m1 = 1.5, m2 = 1.0``).
    lengths : tuple of float
        Link lengths ``l_i`` [m], one per mass, each finite and > 0 (Table I: ``l1 = l2 = 0.3``).
    gravity : float
        ``g`` [m/s^2] along ``-x_2``, finite and >= 0 (the plane is vertical, as in Section IV's ``G``).
    disturbance : str
        ``"paper"`` for Section IV's ``F(q, qdot)`` (2 links only), ``"none"`` for ``F = 0``,
        ``"auto"`` for the paper's with 2 links and none otherwise (stored resolved).

    Raises
    ------
    ValueError
        Listing every violated condition, each naming the field.
    """

    masses: tuple = (1.5, 1.0)
    lengths: tuple = (0.3, 0.3)
    gravity: float = GRAVITY
    disturbance: str = "auto"

    def __post_init__(self):
        object.__setattr__(self, "masses", tuple(float(m) for m in self.masses))
        object.__setattr__(self, "lengths", tuple(float(x) for x in self.lengths))
        object.__setattr__(self, "gravity", float(self.gravity))
        if self.disturbance == "auto":
            object.__setattr__(self, "disturbance", "paper" if len(self.masses) == 2 else "none")
        problems = []
        if len(self.masses) < 1:
            problems.append("masses must have at least 1 entry (one per link)")
        if len(self.lengths) != len(self.masses):
            problems.append(f"lengths has {len(self.lengths)} entries, masses has {len(self.masses)} "
                            "(one per link)")
        problems += [f"masses[{i}] must be finite and > 0, got {m}"
                     for i, m in enumerate(self.masses) if not (math.isfinite(m) and m > 0)]
        problems += [f"lengths[{i}] must be finite and > 0, got {x}"
                     for i, x in enumerate(self.lengths) if not (math.isfinite(x) and x > 0)]
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            problems.append(f"gravity must be finite and >= 0, got {self.gravity}")
        if self.disturbance not in ("paper", "none"):
            problems.append(f"disturbance must be 'auto', 'paper' or 'none', got {self.disturbance!r}")
        elif self.disturbance == "paper" and len(self.masses) != 2:
            problems.append("disturbance='paper' is Section IV's F of the 2-link arm; use 'none' or 'auto' "
                            f"for n = {len(self.masses)}")
        if problems:
            raise ValueError("invalid PlanarArm: " + "; ".join(problems))

    @classmethod
    def from_plant(cls, plant) -> "PlanarArm":
        """The arm of a validated ``[plant]`` table.

        Parameters
        ----------
        plant : fxtsym.config.Plant
            Masses, lengths, gravity and the resolved ``arm_disturbance``.

        Returns
        -------
        PlanarArm
        """
        return cls(plant.masses, plant.lengths, plant.gravity, plant.arm_disturbance)

    @property
    def n(self) -> int:
        """Number of links (= DOF = task-space dimension only for n = 2)."""
        return len(self.masses)

    @property
    def reach(self) -> float:
        """Maximal reach ``sum l_i`` [m]."""
        return sum(self.lengths)


def paper_arm() -> PlanarArm:
    """The two-link arm of Section IV / Table I.

    Returns
    -------
    PlanarArm
        ``m = (1.5, 1.0)`` kg, ``l = (0.3, 0.3)`` m, ``g = 9.81``, Section IV's ``F``.
    """
    return PlanarArm()


def paper_disturbance_sympy(q) -> sp.Matrix:
    """Section IV's ``F(q, qdot) = [4 c1 s2 + 6 c1^2 - 2, -4 c1 s2 - 6 c1^2 + 2]``.

    Parameters
    ----------
    q : sequence of sympy.Expr
        Joint angles ``(q1, q2, ...)``; only ``q1, q2`` enter.

    Returns
    -------
    sympy.Matrix
        The 2 x 1 disturbance torque.
    """
    import sympy as sp

    c1, s2 = sp.cos(q[0]), sp.sin(q[1])
    f = 4 * c1 * s2 + 6 * c1**2 - 2
    return sp.Matrix([f, -f])


@lru_cache(maxsize=8)
def planar_arm_sympy(n: int, closed_form: bool | None = None) -> dict:
    """Symbolic Euler-Lagrange model of an ``n``-link point-mass planar arm (see :func:`_planar_arm_sympy`).

    The simplification takes seconds, so the result is also kept on disk (:func:`fxtsym._io.disk_memo`, keyed
    by this module's source and SymPy's version; a damaged file is derived again).

    Parameters
    ----------
    n : int
        Number of links (>= 1).
    closed_form : bool, optional
        See :func:`_planar_arm_sympy`.

    Returns
    -------
    dict
        As :func:`_planar_arm_sympy`.

    Raises
    ------
    ValueError
        If ``n < 1``.
    """
    import sympy as sp

    from fxtsym._io import disk_memo, source_key

    if n < 1:
        raise ValueError(f"n must be >= 1 links, got {n}")
    closed_form = n > 3 if closed_form is None else bool(closed_form)
    key = source_key(__file__, extra=f"|{sp.__version__}|{n}|{closed_form}")
    return disk_memo("sympy", f"planar_arm_{n}_{key}", lambda: _planar_arm_sympy(n, closed_form),
                     valid=lambda out: isinstance(out, dict) and "tau" in out)


def _planar_arm_sympy(n: int, closed_form: bool | None = None) -> dict:
    """Symbolic Euler-Lagrange model of an ``n``-link point-mass planar arm.

    ``M = sum_k m_k J_k^T J_k`` (``J_k`` the Jacobian of the tip of link ``k``), ``G = dP/dq``
    of the potential ``P = g sum_k m_k y_k``, ``C`` from the Christoffel symbols of ``M``.

    Parameters
    ----------
    n : int
        Number of links (>= 1).
    closed_form : bool, optional
        ``False``: ``M`` and ``G`` expanded from the chain and reduced by ``sympy.simplify``
        (minutes beyond 3 links); ``True``: ``M`` written directly in its reduced form
        ``M_ij = sum_{k >= max(i, j)} m_k sum_{a=i..k} sum_{b=j..k} l_a l_b cos(theta_a - theta_b)``
        (``sin sin + cos cos = cos(difference)``, ``theta_a = q_1 + ... + q_a``), no simplify.
        Default ``n > 3``, so the 2- and 3-link expressions (and every number computed from
        them) stay those of the simplify path.

    Returns
    -------
    dict
        ``q, dq, ddq, m, l, g`` symbols and ``M, C, G, fk, J, tau`` where ``fk`` is
        the tip position ``[x1, x2]`` and ``tau = M ddq + C dq + G``.

    Raises
    ------
    ValueError
        If ``n < 1``.
    """
    import sympy as sp

    if n < 1:
        raise ValueError(f"n must be >= 1 links, got {n}")
    closed_form = n > 3 if closed_form is None else closed_form
    simplify = (lambda e: e) if closed_form else sp.simplify
    q = sp.Matrix(sp.symbols(f"q1:{n + 1}", real=True))
    dq = sp.Matrix(sp.symbols(f"dq1:{n + 1}", real=True))
    ddq = sp.Matrix(sp.symbols(f"ddq1:{n + 1}", real=True))
    m = sp.symbols(f"m1:{n + 1}", positive=True)
    l = sp.symbols(f"l1:{n + 1}", positive=True)
    g = sp.Symbol("g", nonnegative=True)
    theta = [sum(q[:i + 1]) for i in range(n)]
    pos = []
    px, py = 0, 0
    for i in range(n):
        px, py = px + l[i] * sp.cos(theta[i]), py + l[i] * sp.sin(theta[i])
        pos.append(sp.Matrix([px, py]))
    if closed_form:
        M = sp.Matrix(n, n, lambda i, j: sum(
            m[k] * sum(l[a] * l[b] * sp.cos(theta[a] - theta[b]) for a in range(i, k + 1) for b in range(j, k + 1))
            for k in range(max(i, j), n)))
    else:
        M = sp.zeros(n, n)
        for i in range(n):
            Ji = pos[i].jacobian(q)
            M += m[i] * Ji.T * Ji
        M = M.applyfunc(lambda e: sp.simplify(sp.trigsimp(e)))
    P = sum(m[i] * g * pos[i][1] for i in range(n))
    G = sp.Matrix([sp.diff(P, qi) for qi in q]).applyfunc(simplify)
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = simplify(sum(sp.Rational(1, 2) * (sp.diff(M[i, j], q[k]) + sp.diff(M[i, k], q[j])
                                                         - sp.diff(M[j, k], q[i])) * dq[k] for k in range(n)))
    fk = pos[-1]
    J = fk.jacobian(q).applyfunc(simplify)
    tau = (M * ddq + C * dq + G).applyfunc(sp.expand)
    return dict(q=q, dq=dq, ddq=ddq, m=m, l=l, g=g, M=M, C=C, G=G, fk=fk, J=J, tau=tau)


def paper_two_link_printed() -> dict:
    """Section IV's two-link model transcribed *as printed* (not corrected).

    Returns
    -------
    dict
        The printed ``tau`` equations, ``M``, ``C``, ``G``, ``F`` and ``J`` in the symbols
        of :func:`planar_arm_sympy` ``(2)``.
    """
    import sympy as sp

    s = planar_arm_sympy(2)
    q1, q2 = s["q"]
    dq1, dq2 = s["dq"]
    ddq1, ddq2 = s["ddq"]
    m1, m2 = s["m"]
    l1, l2 = s["l"]
    g = s["g"]
    c1, c2, c12 = sp.cos(q1), sp.cos(q2), sp.cos(q1 + q2)
    s1, s2, s12 = sp.sin(q1), sp.sin(q2), sp.sin(q1 + q2)
    tau1 = (m2 * l2**2 * (ddq1 + ddq2) + m2 * l1 * l2 * c2 * (2 * ddq1 + ddq2) + (m1 + m2) * l1**2 * ddq1
            - m2 * l1 * l2 * s2 * dq2**2 - 2 * m2 * l1 * l2 * s2 * dq1 * dq2 + m2 * l2 * g * c12
            + (m1 + m2) * l1 * g * c1)
    tau2 = m2 * l1 * l2 * c2 * ddq1 + m2 * l1 * l2 * s2 * dq1**2 + m2 * l2 * g * c12 + m2 * l2**2 * (ddq1 + ddq2)
    M = sp.Matrix([[m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + (m1 + m2) * l1**2, m2 * l2**2 + m2 * l1 * l2 * c2],
                   [m2 * l2**2 + m2 * l1 * l2 * c2, m2 * l2**2]])
    C = sp.Matrix([[-2 * m2 * l1 * l2 * s2 * dq2, -m2 * l1 * l2 * s2],
                   [m2 * l1 * l2 * s2 * dq1, 0]])
    G = sp.Matrix([m2 * l2 * g * c12 + (m1 + m2) * l1 * g * c1, m2 * l2 * g * c12])
    J = sp.Matrix([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    F = paper_disturbance_sympy(s["q"])
    return dict(tau=sp.Matrix([tau1, tau2]), M=M, C=C, G=G, J=J, F=F)


@dataclass(frozen=True)
class PlantModel:
    """CasADi SX container of a planar arm (cf. ``acados_template``'s ``export_*_model``).

    All entries are SX expressions of ``q`` and ``dq`` (n x 1 symbols); build it with
    :func:`export_plant_model`. The Cartesian coefficients of (eq4) (:meth:`cartesian`) exist
    only for n = 2, the non-redundant case the paper assumes; other task maps are
    :mod:`fxtsym.models.task`'s.

    Attributes
    ----------
    arm : PlanarArm
    q, dq : casadi.SX
        Joint angles and rates (n x 1).
    M, C, G, F : casadi.SX
        (eq1): inertia, Coriolis (Christoffel), gravity and disturbance.
    fk : casadi.SX
        Tip position ``[x1, x2]``.
    J, Jdot : casadi.SX
        ``d fk / dq`` and its time derivative (CasADi AD).
    functions : dict
        ``casadi.Function`` s, see :func:`export_plant_model`.
    """

    arm: PlanarArm
    q: ca.SX
    dq: ca.SX
    M: ca.SX
    C: ca.SX
    G: ca.SX
    F: ca.SX
    fk: ca.SX
    J: ca.SX
    Jdot: ca.SX
    functions: dict = field(default_factory=dict, repr=False)

    def cartesian(self) -> dict:
        """``Mx, Cx, Gx, Fx`` of (eq4) of the tip position.

        Returns
        -------
        dict
            ``Mx, Cx, Gx, Fx`` as SX.

        Raises
        ------
        ValueError
            If the arm is not a 2-link one (the position Jacobian is not square).
        """
        if self.J.shape[0] != self.J.shape[1]:
            raise ValueError(f"(eq4) needs a non-redundant arm (m = n); this arm has n = {self.arm.n}, m = 2")
        return cartesian_coefficients(self.M, self.C, self.G, self.F, self.J, self.Jdot)


def cartesian_coefficients(M, C, G, F, J, Jdot) -> dict:
    """(eq4) for a square task Jacobian.

    ``Mx = J^-T M J^-1``, ``Cx = J^-T (C - M J^-1 Jdot) J^-1``, ``Gx = J^-T G``, ``Fx = J^-T F``.
    For a redundant arm (more joints than task axes) see
    :func:`fxtsym.models.task.dynamically_consistent_coefficients`.

    Parameters
    ----------
    M, C : casadi.SX
        Joint inertia and Coriolis matrices (n x n).
    G, F : casadi.SX
        Gravity and disturbance torques (n x 1).
    J, Jdot : casadi.SX
        Square, non-singular task Jacobian (n x n) and its time derivative.

    Returns
    -------
    dict
        ``Mx, Cx`` (n x n) and ``Gx, Fx`` (n x 1) as CasADi expressions.
    """
    Ji = ca.inv(J)
    JiT = Ji.T
    return {"Mx": JiT @ M @ Ji, "Cx": JiT @ (C - M @ Ji @ Jdot) @ Ji, "Gx": JiT @ G, "Fx": JiT @ F}


#: evaluate every sin/cos of an integer combination of joint angles (``sin(q1 + q2)``, the
#: ``cos(theta_a - theta_b)`` of the reduced ``M``) by angle addition from ``sin q_i, cos q_i``:
#: two libm calls per joint instead of two per distinct angle (the plant step of the C scenario
#: and every model-based step); ``False`` keeps one call per angle (for the equivalence tests)
_ANGLE_ADDITION = True


def _angle_coefficients(arg, qs) -> tuple | None:
    """Integer coefficients of ``arg`` in the joint angles ``qs``, or ``None`` if it is not such a sum."""
    import sympy as sp

    coeffs = {}
    for term in sp.Add.make_args(arg):
        c, v = term.as_coeff_Mul()
        if v not in qs or not c.is_Integer:
            return None
        coeffs[v] = coeffs.get(v, 0) + int(c)
    return tuple(coeffs.get(qi, 0) for qi in qs)


def _angle_table(qs, q):
    """``coefficients -> (sin, cos)`` of ``sum_i c_i q_i`` in CasADi, memoised, by angle addition."""
    memo = {}

    def sc(c):
        if c in memo:
            return memo[c]
        nz = [i for i, ci in enumerate(c) if ci]
        if not nz:
            out = (0.0, 1.0)
        elif len(nz) == 1 and abs(c[nz[0]]) == 1:
            out = (c[nz[0]] * ca.sin(q[nz[0]]), ca.cos(q[nz[0]]))
        else:  # split off one unit of the last joint: the cumulative angles theta_k share the chain
            i = nz[-1]
            unit = tuple((1 if c[i] > 0 else -1) if j == i else 0 for j in range(len(c)))
            (sa, ca_), (sb, cb) = sc(tuple(x - u for x, u in zip(c, unit))), sc(unit)
            out = (sa * cb + ca_ * sb, ca_ * cb - sa * sb)
        memo[c] = out
        return out

    return sc


def _trig_substitutions(exprs, qs, q) -> tuple:
    """``(xreplace map atom -> dummy, dummy -> CasADi value)`` for each ``sin``/``cos`` of an angle sum in ``exprs``."""
    import sympy as sp

    table, rep, vals = _angle_table(qs, q), {}, {}
    for e in exprs:
        for atom in e.atoms(sp.sin, sp.cos):
            if atom in rep:
                continue
            c = _angle_coefficients(atom.args[0], qs)
            if c is None:
                continue
            d = sp.Dummy(f"{atom.func.__name__}_{'_'.join(map(str, c))}")
            rep[atom] = d
            vals[d] = table(c)[0 if atom.func is sp.sin else 1]
    return rep, vals


def export_plant_model(arm: PlanarArm | None = None, *, angle_addition: bool | None = None,
                       scales: tuple | None = None) -> PlantModel:
    """Build the CasADi model of ``arm``.

    Parameters
    ----------
    arm : PlanarArm, optional
        The arm (default: Section IV's, :func:`paper_arm`).
    angle_addition : bool, optional
        Evaluate ``sin``/``cos`` of joint-angle sums by angle addition (fewer libm calls; default
        :data:`_ANGLE_ADDITION`). ``False`` for interval arithmetic: one ``sin`` per angle encloses
        tighter than ``s1 c2 + c1 s2``, whose factors vary independently in a box.
    scales : tuple of casadi.SX, optional
        ``(mass_scale, length_scale)``, ``n`` entries each: the masses and lengths of the model are
        ``arm.masses[i] * mass_scale[i]``, ``arm.lengths[i] * length_scale[i]`` (a perturbed true arm
        whose scales are inputs; see :func:`true_arm_function`).

    Returns
    -------
    PlantModel
        Whose ``functions`` hold ``casadi.Function`` s ``dynamics`` (q, dq -> M, C, G, F),
        ``kinematics`` (q, dq -> x, dx, J, Jdot) and, for two links, ``cartesian``
        (q, dq -> Mx, Cx, Gx, Fx).
    """
    from fxtsym.blf import sympy_to_casadi

    arm = arm if arm is not None else paper_arm()
    s = planar_arm_sympy(arm.n)
    q, dq = ca.SX.sym("q", arm.n), ca.SX.sym("dq", arm.n)
    sub = {s["g"]: arm.gravity}
    sub.update({s["q"][i]: q[i] for i in range(arm.n)})
    sub.update({s["dq"][i]: dq[i] for i in range(arm.n)})
    if scales is None:
        sub.update({s["m"][i]: arm.masses[i] for i in range(arm.n)})
        sub.update({s["l"][i]: arm.lengths[i] for i in range(arm.n)})
    else:
        sub.update({s["m"][i]: arm.masses[i] * scales[0][i] for i in range(arm.n)})
        sub.update({s["l"][i]: arm.lengths[i] * scales[1][i] for i in range(arm.n)})

    Fs = paper_disturbance_sympy(s["q"]) if arm.disturbance == "paper" else None
    rep = {}
    if _ANGLE_ADDITION if angle_addition is None else angle_addition:
        mats = [s["M"], s["C"], s["G"], s["fk"], s["J"]] + ([] if Fs is None else [Fs])
        rep, vals = _trig_substitutions(mats, list(s["q"]), q)
        sub.update(vals)

    def conv(mat):
        mat = mat.xreplace(rep) if rep else mat
        rows = [[sympy_to_casadi(mat[i, j], sub) for j in range(mat.shape[1])] for i in range(mat.shape[0])]
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])

    M, C, G = conv(s["M"]), conv(s["C"]), conv(s["G"])
    F = conv(Fs) if Fs is not None else ca.SX.zeros(arm.n, 1)
    fk, J = conv(s["fk"]), conv(s["J"])
    Jdot = ca.jtimes(J, q, dq)
    if scales is not None:  # the scales are free symbols: the caller builds its own Functions
        return PlantModel(arm, q, dq, M, C, G, F, fk, J, Jdot, {})
    fns = {
        "dynamics": ca.Function("dynamics", [q, dq], [M, C, G, F], ["q", "dq"], ["M", "C", "G", "F"]),
        "kinematics": ca.Function("kinematics", [q, dq], [fk, J @ dq, J, Jdot], ["q", "dq"],
                                  ["x", "dx", "J", "Jdot"]),
    }
    model = PlantModel(arm, q, dq, M, C, G, F, fk, J, Jdot, fns)
    if arm.n == 2:
        cart = model.cartesian()
        fns["cartesian"] = ca.Function("cartesian", [q, dq], [cart[k] for k in ("Mx", "Cx", "Gx", "Fx")],
                                       ["q", "dq"], ["Mx", "Cx", "Gx", "Fx"])
    return model


def true_arm_function(arm: PlanarArm, kind: str = "position") -> ca.Function:
    """The simulated arm of (eq1) with its masses and lengths scaled by inputs (``[perturbation]``).

    ``ddq = M^-1 (tau + J^T f_e - C dq - G - F)`` of the arm with masses ``m_i s_m,i`` and lengths
    ``l_i s_l,i``, where ``J`` is the Jacobian of the task coordinates (``fk`` for ``"position"``,
    ``[fk; q_1 + ... + q_n]`` for ``"pose"``): the human force acts at the true tip.

    Parameters
    ----------
    arm : PlanarArm
        The nominal arm (the controller's model).
    kind : {"position", "pose"}
        The task of :func:`fxtsym.models.task.task_model`.

    Returns
    -------
    casadi.Function
        ``true_arm(q, dq, tau, fe, mass_scale, length_scale) -> ddq, pos`` (``pos`` the true tip position).
    """
    n = arm.n
    ms, ls = ca.SX.sym("mass_scale", n), ca.SX.sym("length_scale", n)
    pm = export_plant_model(arm, scales=(ms, ls))
    q, dq = pm.q, pm.dq
    x = pm.fk if kind == "position" else ca.vertcat(pm.fk, ca.sum1(q))
    J = ca.jacobian(x, q)
    tau, fe = ca.SX.sym("tau", n), ca.SX.sym("fe", x.shape[0])
    ddq = ca.solve(pm.M, tau + J.T @ fe - pm.C @ dq - pm.G - pm.F)
    return ca.Function("true_arm", [q, dq, tau, fe, ms, ls], [ddq, pm.fk],
                       ["q", "dq", "tau", "fe", "mass_scale", "length_scale"], ["ddq", "pos"])
