"""Serial planar manipulators: joint-space dynamics (eq1) and the Cartesian transform (eq3)/(eq4).

The model is derived symbolically (SymPy Euler-Lagrange) for ``n`` revolute
links with point masses at the link tips -- the model behind Section IV's
printed ``M`` and ``G`` -- and exported as CasADi SX expressions
(acados-style :func:`export_plant_model`). The Coriolis matrix is built from
Christoffel symbols, which is the choice that makes ``dM/dt - 2C`` skew
symmetric (Property 2); the matrix *as printed* in Section IV is available as
:func:`paper_two_link_printed` for the verifier.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import sympy as sp

from fxtsym.blf import sympy_to_casadi

__all__ = ["PlanarArm", "paper_arm", "cartesian_coefficients", "planar_arm_sympy", "paper_two_link_printed",
           "PlantModel", "export_plant_model", "paper_disturbance_sympy", "GRAVITY"]

#: gravitational acceleration [m/s^2]; the paper does not print g, 9.81 is assumed
GRAVITY = 9.81


@dataclass(frozen=True)
class PlanarArm:
    """Parameters of an ``n``-link planar arm with point masses at the link tips.

    Attributes
    ----------
    masses : tuple of float
        Link masses ``m_i`` [kg] (Table I: ``m1 = 1.5, m2 = 1.0``).
    lengths : tuple of float
        Link lengths ``l_i`` [m] (Table I: ``l1 = l2 = 0.3``).
    gravity : float
        ``g`` [m/s^2] along ``-x_2`` (the plane is vertical, as in Section IV's ``G``).
    disturbance : str
        ``"paper"`` for Section IV's ``F(q, qdot)`` (2 links only), ``"none"`` for ``F = 0``.
    """

    masses: tuple = (1.5, 1.0)
    lengths: tuple = (0.3, 0.3)
    gravity: float = GRAVITY
    disturbance: str = "paper"

    def __post_init__(self):
        object.__setattr__(self, "masses", tuple(float(m) for m in self.masses))
        object.__setattr__(self, "lengths", tuple(float(x) for x in self.lengths))
        problems = []
        if len(self.masses) != len(self.lengths) or len(self.masses) < 1:
            problems.append(f"masses ({len(self.masses)}) and lengths ({len(self.lengths)}) "
                            "must have the same length >= 1")
        problems += [f"masses[{i}] must be > 0, got {m}" for i, m in enumerate(self.masses) if not m > 0]
        problems += [f"lengths[{i}] must be > 0, got {x}" for i, x in enumerate(self.lengths) if not x > 0]
        if not self.gravity >= 0:
            problems.append(f"gravity must be >= 0, got {self.gravity}")
        if self.disturbance not in ("paper", "none"):
            problems.append(f"disturbance must be 'paper' or 'none', got {self.disturbance!r}")
        elif self.disturbance == "paper" and len(self.masses) != 2:
            problems.append("disturbance='paper' is Section IV's F for 2 links; use 'none' for n != 2")
        if problems:
            raise ValueError("invalid PlanarArm: " + "; ".join(problems))

    @property
    def n(self) -> int:
        """Number of links (= DOF = task-space dimension only for n = 2)."""
        return len(self.masses)

    @property
    def reach(self) -> float:
        """Maximal reach ``sum l_i`` [m]."""
        return sum(self.lengths)


def paper_arm() -> PlanarArm:
    """The two-link arm of Section IV / Table I."""
    return PlanarArm()


def paper_disturbance_sympy(q) -> sp.Matrix:
    """Section IV's ``F(q, qdot) = [4 c1 s2 + 6 c1^2 - 2, -4 c1 s2 - 6 c1^2 + 2]``."""
    c1, s2 = sp.cos(q[0]), sp.sin(q[1])
    f = 4 * c1 * s2 + 6 * c1**2 - 2
    return sp.Matrix([f, -f])


@lru_cache(maxsize=8)
def planar_arm_sympy(n: int) -> dict:
    """Symbolic Euler-Lagrange model of an ``n``-link point-mass planar arm.

    Returns
    -------
    dict
        ``q, dq, ddq, m, l, g`` symbols and ``M, C, G, fk, J, tau`` where ``fk`` is
        the tip position ``[x1, x2]`` and ``tau = M ddq + C dq + G``.
    """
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
    M = sp.zeros(n, n)
    for i in range(n):
        Ji = pos[i].jacobian(q)
        M += m[i] * Ji.T * Ji
    M = M.applyfunc(lambda e: sp.simplify(sp.trigsimp(e)))
    P = sum(m[i] * g * pos[i][1] for i in range(n))
    G = sp.Matrix([sp.diff(P, qi) for qi in q]).applyfunc(sp.simplify)
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = sp.simplify(sum(sp.Rational(1, 2) * (sp.diff(M[i, j], q[k]) + sp.diff(M[i, k], q[j])
                                                            - sp.diff(M[j, k], q[i])) * dq[k] for k in range(n)))
    fk = pos[-1]
    J = fk.jacobian(q).applyfunc(sp.simplify)
    tau = (M * ddq + C * dq + G).applyfunc(sp.expand)
    return dict(q=q, dq=dq, ddq=ddq, m=m, l=l, g=g, M=M, C=C, G=G, fk=fk, J=J, tau=tau)


def paper_two_link_printed() -> dict:
    """Section IV's two-link model transcribed *as printed* (not corrected).

    Returns the printed ``tau`` equations, ``M``, ``C``, ``G``, ``F`` and ``J``
    in the symbols of :func:`planar_arm_sympy` ``(2)``.
    """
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

    All entries are SX expressions of ``q`` and ``dq`` (n x 1 symbols).
    ``Mx, Cx, Gx, Fx`` are the Cartesian coefficients of (eq4) (only for n = 2,
    the non-redundant case the paper assumes); ``Jdot = dJ/dt``.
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
        """``Mx, Cx, Gx, Fx`` of (eq4) as SX (requires a square, non-singular ``J``)."""
        if self.J.shape[0] != self.J.shape[1]:
            raise ValueError(f"(eq4) needs a non-redundant arm (m = n); this arm has n = {self.arm.n}, m = 2")
        return cartesian_coefficients(self.M, self.C, self.G, self.F, self.J, self.Jdot)


def cartesian_coefficients(M, C, G, F, J, Jdot) -> dict:
    """(eq4) for any square task Jacobian ``J``: ``Mx = J^-T M J^-1``, ``Cx = J^-T (C - M J^-1 Jdot) J^-1``,
    ``Gx = J^-T G``, ``Fx = J^-T F`` (CasADi expressions)."""
    Ji = ca.inv(J)
    JiT = Ji.T
    return {"Mx": JiT @ M @ Ji, "Cx": JiT @ (C - M @ Ji @ Jdot) @ Ji, "Gx": JiT @ G, "Fx": JiT @ F}


def export_plant_model(arm: PlanarArm | None = None) -> PlantModel:
    """Build the CasADi model of ``arm`` (default: Section IV's arm).

    The container's ``functions`` hold ``casadi.Function`` s ``dynamics`` (q, dq ->
    M, C, G, F), ``kinematics`` (q, dq -> x, dx, J, Jdot) and, for two links,
    ``cartesian`` (q, dq -> Mx, Cx, Gx, Fx).
    """
    arm = arm if arm is not None else paper_arm()
    s = planar_arm_sympy(arm.n)
    q, dq = ca.SX.sym("q", arm.n), ca.SX.sym("dq", arm.n)
    sub = {s["g"]: arm.gravity}
    sub.update({s["q"][i]: q[i] for i in range(arm.n)})
    sub.update({s["dq"][i]: dq[i] for i in range(arm.n)})
    sub.update({s["m"][i]: arm.masses[i] for i in range(arm.n)})
    sub.update({s["l"][i]: arm.lengths[i] for i in range(arm.n)})

    def conv(mat):
        rows = [[sympy_to_casadi(mat[i, j], sub) for j in range(mat.shape[1])] for i in range(mat.shape[0])]
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])

    M, C, G = conv(s["M"]), conv(s["C"]), conv(s["G"])
    F = conv(paper_disturbance_sympy(s["q"])) if arm.disturbance == "paper" else ca.SX.zeros(arm.n, 1)
    fk, J = conv(s["fk"]), conv(s["J"])
    Jdot = ca.jtimes(J, q, dq)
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
