"""``lambda_max(M_x)`` (or ``lambda_max(M)``) over the workspace of an ``n``-link arm by branch and bound.

``M_x`` is the task Function's output ``"Mx"`` (:func:`fxtsym.models.task.task_model`): ``J^-T M J^-1`` for a
square task (n = 2, 3), the dynamically consistent ``(J M^-1 J^T)^-1`` for ``n > 3``; both satisfy
``M_x J M^-1 J^T = I``, which is checked on samples before anything is certified. Its largest eigenvalue
is the largest generalised eigenvalue of the pencil ``(M, J^T J)`` (square) or ``(I, J M^-1 J^T)``, and
``lambda_max(M)`` that of ``(M, I)``; so ``lambda <= s`` on a set iff ``s N(q) - P(q)`` is positive definite
there, with no matrix inverse in the square case.

Branch and bound in joint space ``q in [-pi, pi]^n`` over the ``q`` whose task pose lies in the workspace:
the task Function's SX instructions are evaluated in ball arithmetic (:mod:`fxtsym.bounds._interval`,
python-flint ``arb``) on each cell; a cell whose enclosure of ``x`` misses the workspace is dropped; on
the others an LDL^T factorisation in ``arb`` proves ``s N - P > 0`` for a searched ``s``. The cell with
the largest bound is bisected until the gap to the attained value is ``<= rtol`` or ``[bounds] max_cells``
cells are spent. A finite top bound is certified; otherwise only the sampled maximum is reported, with
``certified = False`` (it is not a bound).

The orientation ``phi = q_1 + ... + q_n`` is compared with its box modulo ``2 pi``. ``M``, ``J^T J``, the
eigenvalues of ``M_x`` and the base-frame radius of a planar arm do not depend on ``q_1`` (a rotation of
the whole arm); this is checked on samples and then used to evaluate them at ``q_1 = 0``.
"""
from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import time

import casadi as ca
import numpy as np

from fxtsym.bounds._interval import IntervalProgram, box_status, centred_parts, pencil_bound
from fxtsym.bounds._workspace import MatrixBound, describe_box, task_function, workspace_box
from fxtsym.config import BoundsSettings, Scenario
from fxtsym.models.task import task_origin

__all__ = ["lambda_max_nd", "lambda_min_nd"]

_TWO_PI = 2 * math.pi


class _Problem:
    """The workspace and the evaluations (balls on a cell, floats at points) of one scenario."""

    def __init__(self, scenario: Scenario, settings: BoundsSettings, which: str, everywhere: bool):
        self.n, self.m, self.which = scenario.n, scenario.m, which
        q = ca.SX.sym("q", self.n)
        o = task_function(scenario)(q=q, dq=ca.DM.zeros(self.n))
        A = ca.inv(o["M"]) if which == "Minv" else o[which]  # lambda_max(M^-1) = 1 / lambda_min(M)
        self.f_point = ca.Function("pt", [q], [o["x"], A], ["q"], ["x", which])
        self.f_check = ca.Function("chk", [q], [o["M"], o["J"], o["Mx"]], ["q"], ["M", "J", "Mx"])
        self.lo, self.hi = workspace_box(scenario, settings.box)
        self.origin = task_origin(scenario)
        self.joint = bool(scenario.plant.urdf)  # x = q: the workspace is a box of q itself
        self.annulus = None if settings.workspace == "box" or self.joint else (settings.r_min, settings.r_max)
        self.wrap = 2 if self.m == 3 and not self.joint else -1  # the pose task's phi, compared modulo 2 pi
        if self.joint:
            lim = scenario.plant.joint_limits()
            self.q_box = ((np.array([a if math.isfinite(a) else -math.pi for a in lim[0]]),
                           np.array([b if math.isfinite(b) else math.pi for b in lim[1]])) if everywhere
                          else (np.array(self.lo, float), np.array(self.hi, float)))
        else:
            self.q_box = (np.full(self.n, -math.pi), np.full(self.n, math.pi))
        self.everywhere = everywhere or self.joint  # every q of the joint box is in the workspace
        self.rotation_free = False
        self._maps = {}
        M, J = o["M"], o["J"]
        if which == "M":
            pencil, self.kind = {"P": M}, "s I - M > 0"
        elif which == "Minv":
            pencil, self.kind = {"N": M}, "s M - I > 0"
        elif self.m == self.n:
            pencil, self.kind = {"P": M, "N": J.T @ J}, "s J^T J - M > 0"
        else:
            L = J @ ca.solve(M, J.T)
            pencil, self.kind = {"N": 0.5 * (L + L.T)}, "s J M^-1 J^T - I > 0"
        self.names = tuple(pencil)
        self.size = self.n if which in ("M", "Minv") or self.m == self.n else self.m
        try:
            import flint
        except ImportError:  # sampling still works; certification needs the library
            self.missing = "python-flint is not installed (pip install python-flint): no certificate"
            return
        self.missing, self.arb = "", flint.arb
        self.prog_x = IntervalProgram(ca.Function("x", [q], [o["x"], o["J"]], ["q"], ["x", "J"]))
        outs, labels = [], []
        for name, X in pencil.items():
            outs += [X, ca.jacobian(ca.vec(X), q)]
            labels += [name, "d" + name]
        self.prog = IntervalProgram(ca.Function("pencil", [q], outs, ["q"], labels))

    def points(self, Q: np.ndarray) -> tuple:
        """``(in the workspace, largest eigenvalue)`` at the columns of ``Q`` (n x N); ``-inf`` where singular."""
        N = Q.shape[1]
        if N not in self._maps:
            self._maps[N] = self.f_point.map(N)
        x, A = (np.asarray(v) for v in self._maps[N](Q))
        k = A.shape[0]
        A = np.transpose(A.reshape(k, N, k), (1, 0, 2))  # [A_1 A_2 ...] side by side
        good = np.all(np.isfinite(A), axis=(1, 2))
        lam = np.full(N, -np.inf)
        lam[good] = np.linalg.eigvalsh(A[good])[:, -1]
        return (np.ones(N, bool) if self.everywhere else self._inside(x.reshape(self.m, N))), lam

    def _inside(self, x) -> np.ndarray:
        ok = np.ones(x.shape[1], bool)
        for i in range(self.m):
            xi = x[i] if i != self.wrap else self.lo[i] + np.mod(x[i] - self.lo[i], _TWO_PI)
            ok &= (xi >= self.lo[i]) & (xi <= self.hi[i])
        if self.annulus is not None:
            r = np.hypot(x[0] + self.origin[0], x[1] + self.origin[1])
            ok &= (r >= self.annulus[0]) & (r <= self.annulus[1])
        return ok

    def check_identity(self, rng) -> str:
        """Empty if ``M_x J M^-1 J^T = I`` on samples (and sets ``rotation_free``), else why not."""
        Q = rng.uniform(-math.pi, math.pi, (self.n, 64))
        Q0 = Q.copy()
        Q0[0] = 0.0
        l1, l0, r1, r0 = [], [], [], []
        o = np.asarray(self.origin)
        for k in range(Q.shape[1]):
            M, J, Mx = (np.asarray(v) for v in self.f_check(Q[:, k]))
            Lam = J @ np.linalg.solve(M, J.T)
            if np.linalg.cond(Lam) < 1e8 and not np.allclose(Mx @ Lam, np.eye(self.m), atol=1e-8):
                return "the task Function's M_x is not (J M^-1 J^T)^-1 at q = " + np.array2string(Q[:, k], precision=4)
            for q, ls, rs in ((Q[:, k], l1, r1), (Q0[:, k], l0, r0)):
                x, A = (np.asarray(v) for v in self.f_point(q))
                ls.append(np.linalg.eigvalsh(A) if np.all(np.isfinite(A)) else np.zeros(A.shape[0]))
                rs.append(0.0 if self.joint else np.hypot(x[0, 0] + o[0], x[1, 0] + o[1]))  # no radius in q
        self.rotation_free = bool(np.allclose(l1, l0, rtol=1e-8, atol=1e-12)
                                  and (self.joint or np.allclose(r1, r0, atol=1e-12)))  # no radius in joint space
        return ""

    def cell(self, lo: np.ndarray, hi: np.ndarray, s_lo: float, known: float | None = None) -> tuple:
        """``(status, box status, upper bound on the cell)``.

        Status 0: the cell misses the workspace, 1: meets it, 2: lies inside it; the box status is that of
        the box alone. The bound is ``inf`` where none is proven; ``known`` is the bound of a cell with the
        same ``q_2 .. q_n`` ranges (a split of ``q_1`` when the bound ignores ``q_1``).
        """
        arb = self.arb
        balls = [arb(float(a)).union(arb(float(b))) for a, b in zip(lo, hi)]
        status = box = 2
        if not self.everywhere:
            x = self._x_enclosure(balls)
            for i in range(self.m):
                iv = (float(x[i].lower()), float(x[i].upper()))
                box = min(box, box_status(iv, self.lo[i], self.hi[i], _TWO_PI if i == self.wrap else 0.0))
            status = box
            if self.annulus is not None and status:
                if self.rotation_free:
                    x = self._x_enclosure([arb(0)] + balls[1:])
                r2 = (x[0] + self.origin[0]) ** 2 + (x[1] + self.origin[1]) ** 2
                iv = (float(r2.lower()), float(r2.upper()))
                status = min(status, box_status(iv, self.annulus[0] ** 2, self.annulus[1] ** 2, 0.0))
            if not status:
                return 0, 0, -math.inf
        if known is not None:
            return status, box, known
        if self.rotation_free:
            balls[0] = arb(0)
        try:
            parts, dev = centred_parts(self.prog, balls, self.names)
            return status, box, pencil_bound(parts.get("N"), parts.get("P"), dev, s_lo, self.size)
        except (ZeroDivisionError, ValueError):
            return status, box, math.inf

    def _x_enclosure(self, balls) -> list:
        """Task pose over the cell: ``x(c) + J(cell) (q - c)`` (mean value form) intersected with ``x(cell)``."""
        centre = [self.arb(b.mid()) for b in balls]
        xc, full = self.prog_x(centre)["x"], self.prog_x(balls)
        out = []
        for i in range(self.m):
            e = xc[i][0]
            for b, c, g in zip(balls, centre, full["J"][i]):
                e = e + g * (b - c)
            naive = full["x"][i][0]
            out.append(e.intersection(naive) if e.overlaps(naive) else e)
        return out


def lambda_max_nd(scenario: Scenario, settings: BoundsSettings, which: str = "Mx", *, everywhere: bool = False,
                  seed: int = 0) -> MatrixBound:
    """Largest eigenvalue of the task Function's ``which`` over the workspace, by branch and bound.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
        An arm of any ``n >= 2`` links.
    settings : fxtsym.config.BoundsSettings
        ``box``, ``workspace``, ``r_min``, ``r_max``, ``rtol``, ``max_cells``, ``samples``.
    which : {"Mx", "M"}
        ``M_x`` of (eq4) or the joint-space ``M``.
    everywhere : bool
        Over all ``q`` instead of the workspace.
    seed : int
        Of the sampled configurations.

    Returns
    -------
    MatrixBound
        ``certified=True`` with ``value`` a rigorous upper bound where branch and bound closed (every
        remaining cell bounded), else ``certified=False``, ``value=None`` and the ``sampled`` maximum.
    """
    # the bound depends on the arm, the constraint set and the settings, not on the gains: design's NLP and its
    # report (tmax of the designed gains) ask for the same one; a search takes tens of seconds on a 6-DoF arm
    from fxtsym.config._urdf import robot_key

    key = (scenario.plant, scenario.constraints, scenario.sim, scenario.readings, robot_key(scenario.plant), settings,
           which, everywhere, seed)
    if key not in _MEMO:
        if len(_MEMO) >= 16:
            _MEMO.pop(next(iter(_MEMO)))
        _MEMO[key] = _lambda_max_nd(scenario, settings, which, everywhere, seed)
    return _MEMO[key]


#: lambda_max_nd's results in this process (see the comment there)
_MEMO: dict = {}


def _lambda_max_nd(scenario, settings, which, everywhere, seed) -> MatrixBound:
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    P = _Problem(scenario, settings, which, everywhere)
    why = P.check_identity(rng) or P.missing
    n, budget = P.n, settings.max_cells
    k = (4 if n <= 3 else 2) + 1
    grids = [np.linspace(a, b, k) for a, b in zip(*P.q_box)]
    cells = [(np.array(c[0]), np.array(c[1])) for c in _grid_cells(grids)]
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=n))).T  # n x 2^n
    heap, live, evals, best, tiebreak = [], [], 0, -math.inf, itertools.count()

    def push(lo, hi, known=None):
        nonlocal evals, best
        Q = np.concatenate([lo[:, None] + corners * (hi - lo)[:, None], 0.5 * (lo + hi)[:, None]], axis=1)
        feas, lam = P.points(Q)
        status, box, u = P.cell(lo, hi, float(lam[-1]), known)
        evals += known is None
        if status:
            if feas.any():
                best = max(best, float(lam[feas].max()))
            heapq.heappush(heap, (-u, next(tiebreak), box, lo, hi))

    if not why:
        for lo, hi in cells:
            push(lo, hi)
        while heap and evals < budget:
            negu, _, box, lo, hi = heap[0]
            if math.isfinite(best) and -negu - best <= settings.rtol * abs(best):
                break
            heapq.heappop(heap)
            w = hi - lo
            if P.rotation_free and box == 2:
                w = np.where(np.arange(n) == 0, 0.0, w)  # the bound ignores q1 and the box test is settled
            d = int(np.argmax(w))
            mid = 0.5 * (lo[d] + hi[d])
            for a, b in ((lo[d], mid), (mid, hi[d])):
                clo, chi = lo.copy(), hi.copy()
                clo[d], chi[d] = a, b
                push(clo, chi, -negu if d == 0 and P.rotation_free else None)
        live = [(c[3], c[4]) for c in heap]
    top = -heap[0][0] if heap else -math.inf
    sampled, n_in = _sample(P, live or cells, settings.samples, rng)
    best = max(best, sampled)
    where = "all q" if everywhere else describe_box(scenario, settings)
    wall = time.perf_counter() - t0
    if not math.isfinite(best):
        return MatrixBound(None, None, f"no sampled configuration lies in the workspace ({where})", False,
                           "empty or too small to sample", evaluations=evals, certified=False)
    label = {"Mx": "lambda_max(M_x)", "M": "lambda_max(M)", "Minv": "lambda_max(M^-1) = 1/lambda_min(M)"}[which]
    qdom = (f"q in the {describe_box(scenario, settings) if not everywhere else 'box of the URDF limits'}"
            if P.joint else f"q in [-pi, pi]^{n}")
    base = (f"branch and bound in joint space {qdom}, python-flint arb ball arithmetic on the task "
            f"Function's instructions, LDL^T certificate of {P.kind} with centred forms; {evals} cells in "
            f"{wall:.1f} s" + (", evaluated at q1 = 0 (invariant, checked)" if P.rotation_free else "")
            + f"; {n_in} of {settings.samples} sampled configurations in the workspace; workspace = {where}")
    if not why and math.isfinite(top):
        gap = (top - best) / abs(best)
        note = "" if gap <= settings.rtol else f" (rtol {settings.rtol:g} not reached within max_cells = {budget})"
        return MatrixBound(top, best, f"certified upper bound of {label}, rel. gap {gap:.3g} to the attained "
                           f"value{note}; {base}", evaluations=evals, certified=True, sampled=sampled)
    reason = why or (f"branch and bound did not close within [bounds] max_cells = {budget}: some cells of the "
                     f"workspace have no finite enclosure of {label} (a singular J in or near the workspace, "
                     "or too few cells)")
    return MatrixBound(None, best, f"sampled, not certified: largest {label} over the sampled workspace; {base}",
                       False, reason, evaluations=evals, certified=False, sampled=best)


def lambda_min_nd(scenario: Scenario, settings: BoundsSettings, *, everywhere: bool = False) -> MatrixBound:
    """Lower bound of ``lambda_min(M)`` (Property 1: ``M`` positive definite) over the workspace.

    ``lambda_min(M) >= 1/s`` iff ``s M - I`` is positive definite: the branch and bound of :func:`lambda_max_nd`
    on the pencil ``(I, M)``, whose largest generalised eigenvalue is ``1/lambda_min(M)``, with no inverse in
    the certificate.

    Parameters
    ----------
    scenario : fxtsym.config.Scenario
    settings : fxtsym.config.BoundsSettings
    everywhere : bool
        Over the URDF's joint limits (or all ``q`` of a planar arm) instead of the workspace.

    Returns
    -------
    MatrixBound
        ``value`` and ``lower`` and ``sampled`` are of ``lambda_min(M)``: ``value`` the certified lower bound
        (``None`` where not certified), ``lower``/``sampled`` the smallest value found (an upper bound of the
        infimum).
    """
    b = lambda_max_nd(scenario, settings, "Minv", everywhere=everywhere)
    inv = (lambda v: None if v is None or not v > 0 else 1.0 / v)
    return dataclasses.replace(b, value=inv(b.value), lower=inv(b.lower), sampled=inv(b.sampled),
                               method=b.method.replace("certified upper bound of lambda_max(M^-1) = 1/lambda_min(M)",
                                                       "certified lower bound of lambda_min(M) (1 / the upper bound of "
                                                       "lambda_max(M^-1))"))


def _grid_cells(grids):
    for combo in itertools.product(*[list(zip(g[:-1], g[1:])) for g in grids]):
        yield [c[0] for c in combo], [c[1] for c in combo]


def _sample(P: _Problem, cells, count: int, rng) -> tuple:
    """Largest eigenvalue at ``count`` uniform samples in the live cells (by volume), and how many lie inside."""
    cells = list(cells)
    vol = np.array([float(np.prod(hi - lo)) for lo, hi in cells])
    pick = rng.choice(len(cells), size=count, p=vol / vol.sum())
    lo = np.stack([cells[i][0] for i in pick], axis=1)
    hi = np.stack([cells[i][1] for i in pick], axis=1)
    Q = lo + rng.uniform(size=lo.shape) * (hi - lo)
    best, n_in = -math.inf, 0
    for k in range(0, count, 5000):
        ok, lam = P.points(Q[:, k:k + 5000])
        n_in += int(ok.sum())
        if ok.any():
            best = max(best, float(lam[ok].max()))
    return best, n_in
