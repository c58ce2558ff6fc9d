"""``lambda_max(M_x)`` (or ``lambda_max(M)``) over the workspace of an ``n``-link arm, ``n >= 3``.

``M_x`` is the task Function's output ``"Mx"`` (:func:`fxtsym.task.task_model`): ``J^-T M J^-1`` for the
square pose task (n = 3), the dynamically consistent ``(J M^-1 J^T)^-1`` for ``n > 3``. Both are
``Lambda^-1`` with ``Lambda = J M^-1 J^T``, so ``lambda_max(M_x) = 1 / lambda_min(Lambda)`` (checked on
samples before it is used).

Certification: branch and bound in joint space ``q in [-pi, pi]^n`` over the set of ``q`` whose task pose
lies in the workspace. The task Function's SX instructions (``M``, ``J``, ``x``) are evaluated in ball
arithmetic (python-flint ``arb``, rigorous rounding) on each cell; a cell whose enclosure of ``x`` misses
the workspace is dropped; on the others ``Lambda - s I`` is shown positive definite by an LDL^T
factorisation in ``arb`` (every pivot ball > 0), so ``1/s`` bounds ``lambda_max(M_x)`` on the cell. The
cell with the largest bound is bisected until the gap to the attained value is ``<= rtol`` or
``[bounds] max_cells`` cells are spent. A finite top bound is certified; otherwise only the sampled
maximum is reported, with ``certified = False`` (it is not a bound).

Orientation ``phi = q_1 + ... + q_n`` is compared with its box modulo ``2 pi`` (``q`` and ``q + 2 pi e_i``
are the same configuration). The eigenvalues of ``M_x`` do not depend on ``q_1`` (a planar rotation of
the whole arm), which is checked on samples and then used to evaluate the bound at ``q_1 = 0``.
"""
from __future__ import annotations

import heapq
import itertools
import math
import time

import casadi as ca
import numpy as np

from fxtsym.bounds._certification import MatrixBound, describe_box
from fxtsym.bounds._workspace import task_function, workspace_box
from fxtsym.config import BoundsSettings, Scenario
from fxtsym.task import task_origin

__all__ = ["lambda_max_nd", "IntervalProgram"]

_TWO_PI = 2 * math.pi


class IntervalProgram:
    """A CasADi SX Function evaluated in python-flint ``arb`` ball arithmetic, instruction by instruction.

    Parameters
    ----------
    fn : casadi.Function
        An SX Function of one input whose instructions use ``+ - * /``, negation, squares, ``sqrt``,
        ``sin``, ``cos``, ``exp``, ``log``, powers and constants.

    Raises
    ------
    NotImplementedError
        If the Function uses another operation.
    """

    def __init__(self, fn: ca.Function):
        import flint

        self._arb = flint.arb
        un = {ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a * a, ca.OP_TWICE: lambda a: 2 * a,
              ca.OP_SQRT: lambda a: a.sqrt(), ca.OP_SIN: lambda a: a.sin(), ca.OP_COS: lambda a: a.cos(),
              ca.OP_EXP: lambda a: a.exp(), ca.OP_LOG: lambda a: a.log(), ca.OP_INV: lambda a: 1 / a,
              ca.OP_ASSIGN: lambda a: a, ca.OP_FABS: lambda a: abs(a)}
        bi = {ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b, ca.OP_MUL: lambda a, b: a * b,
              ca.OP_DIV: lambda a, b: a / b, ca.OP_POW: lambda a, b: a ** b, ca.OP_CONSTPOW: lambda a, b: a ** b}
        self.n_in = fn.nnz_in(0)
        self.shapes = [fn.sparsity_out(i) for i in range(fn.n_out())]
        self.names = fn.name_out()
        prog = []
        for k in range(fn.n_instructions()):
            op, ins, outs = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
            if op == ca.OP_CONST:
                prog.append((0, outs[0], flint.arb(fn.instruction_constant(k)), None))
            elif op == ca.OP_INPUT:
                prog.append((1, outs[0], ins[1], None))
            elif op == ca.OP_OUTPUT:
                prog.append((2, ins[0], outs[0], outs[1]))
            elif op in un:
                prog.append((3, outs[0], un[op], ins[0]))
            elif op in bi:
                prog.append((4, outs[0], bi[op], (ins[0], ins[1])))
            else:
                raise NotImplementedError(f"interval evaluation of CasADi operation {op} is not implemented")
        self._prog, self._nw = prog, fn.sz_w()

    def __call__(self, x) -> dict:
        """Enclosures of every output over the box ``x``.

        Parameters
        ----------
        x : sequence of flint.arb
            One ball per input entry.

        Returns
        -------
        dict
            Output name -> list of rows of ``flint.arb`` (dense, structural zeros exact).
        """
        w = [None] * self._nw
        res = [[None] * s.nnz() for s in self.shapes]
        for kind, o, a, b in self._prog:
            if kind == 4:
                w[o] = a(w[b[0]], w[b[1]])
            elif kind == 3:
                w[o] = a(w[b])
            elif kind == 0:
                w[o] = a
            elif kind == 1:
                w[o] = x[a]
            else:
                res[a][b] = w[o]
        out = {}
        zero = self._arb(0)
        for name, s, vals in zip(self.names, self.shapes, res):
            rows = [[zero] * s.size2() for _ in range(s.size1())]
            for r, c, v in zip(*s.get_triplet(), vals):
                rows[r][c] = v
            out[name] = rows
        return out


def _ldl_positive(A) -> bool:
    """Whether every symmetric matrix in the balls ``A`` is positive definite (LDL^T in ``arb``: pivots > 0)."""
    m = len(A)
    d, L = [], [[None] * m for _ in range(m)]
    for k in range(m):
        dk = A[k][k]
        for j in range(k):
            dk = dk - L[k][j] * L[k][j] * d[j]
        if not dk > 0:
            return False
        d.append(dk)
        for i in range(k + 1, m):
            e = A[i][k]
            for j in range(k):
                e = e - L[i][j] * L[k][j] * d[j]
            L[i][k] = e / dk
    return True


def _box_status(x, lo, hi, period, tol=1e-12) -> int:
    """0: the interval ``x`` misses ``[lo, hi]`` (or ``[lo, hi] + period Z``); 2: lies inside it; 1: partly."""
    a, b = x
    if period:
        k_lo, k_hi = math.ceil((a - hi - tol) / period), math.floor((b - lo + tol) / period)
        if k_lo > k_hi:
            return 0
        return 2 if k_lo == k_hi and a >= lo + k_lo * period + tol and b <= hi + k_lo * period - tol else 1
    if a > hi + tol or b < lo - tol:
        return 0
    return 2 if a >= lo + tol and b <= hi - tol else 1


class _Problem:
    """The workspace and the two evaluations (balls on a cell, floats at points) of one scenario."""

    def __init__(self, scenario: Scenario, settings: BoundsSettings, which: str, everywhere: bool):
        import flint

        self.arb, self.n, self.m, self.which = flint.arb, scenario.n, scenario.m, which
        f = task_function(scenario)
        q = ca.SX.sym("q", self.n)
        o = f(q=q, dq=ca.DM.zeros(self.n))
        self.f_point = ca.Function("pt", [q], [o["x"], o[which]], ["q"], ["x", which])
        self.f_check = ca.Function("chk", [q], [o["M"], o["J"], o["Mx"]], ["q"], ["M", "J", "Mx"])
        self.prog = IntervalProgram(ca.Function("iv", [q], [o["M"], o["J"], o["x"]], ["q"], ["M", "J", "x"]))
        # the matrix whose extreme eigenvalue is bounded, and its derivative (CasADi AD) for the centred form
        A = o["M"] if which == "M" else o["J"] @ ca.solve(o["M"], o["J"].T)
        A = 0.5 * (A + A.T)
        self.prog_a = IntervalProgram(ca.Function("a", [q], [A, ca.jacobian(ca.vec(A), q)], ["q"], ["A", "dA"]))
        self.lo, self.hi = workspace_box(scenario, settings.box)
        self.origin = task_origin(scenario)
        self.annulus = None if settings.workspace == "box" else (settings.r_min, settings.r_max)
        self.everywhere = everywhere
        self.rotation_free = False

    # --------------------------------------------------------------- points
    def points(self, Q: np.ndarray) -> tuple:
        """``(feasible mask, largest eigenvalue)`` at the columns of ``Q`` (n x N)."""
        N = Q.shape[1]
        x, A = (np.asarray(v) for v in self.f_point.map(N)(Q))
        k = A.shape[0]
        A = np.transpose(A.reshape(k, N, k), (1, 0, 2))  # [A_1 A_2 ...] side by side
        good = np.all(np.isfinite(A), axis=(1, 2))  # exactly singular J: no value (not a bound either)
        lam = np.full(N, -np.inf)
        lam[good] = np.linalg.eigvalsh(A[good])[:, -1]
        return (np.ones(N, bool) if self.everywhere else self._feasible_points(x.reshape(self.m, N))), lam

    def _feasible_points(self, x) -> np.ndarray:
        ok = np.ones(x.shape[1], bool)
        for i in range(self.m):
            xi = x[i]
            if i == 2:  # orientation, modulo 2 pi
                xi = self.lo[i] + np.mod(xi - self.lo[i], _TWO_PI)
            ok &= (xi >= self.lo[i]) & (xi <= self.hi[i])
        if self.annulus is not None:
            r = np.hypot(x[0] + self.origin[0], x[1] + self.origin[1])
            ok &= (r >= self.annulus[0]) & (r <= self.annulus[1])
        return ok

    def check_identity(self, rng) -> str:
        """Empty if ``M_x = (J M^-1 J^T)^-1`` and its eigenvalues ignore ``q_1`` on samples, else why not."""
        Q = rng.uniform(-math.pi, math.pi, (self.n, 64))
        bad = []
        for k in range(Q.shape[1]):
            M, J, Mx = (np.asarray(v) for v in self.f_check(Q[:, k]))
            Lam = J @ np.linalg.solve(M, J.T)
            if np.linalg.cond(Lam) > 1e8:
                continue
            if not np.allclose(Mx @ Lam, np.eye(self.m), atol=1e-8 * np.linalg.norm(Mx)):
                bad.append("M_x is not (J M^-1 J^T)^-1 at q = " + np.array2string(Q[:, k], precision=4))
                break
        if bad:
            return bad[0]
        q0 = Q.copy()
        q0[0] = 0.0
        l1 = np.linalg.eigvalsh(np.stack([np.asarray(self.f_check(Q[:, k])[2]) for k in range(Q.shape[1])]))
        l0 = np.linalg.eigvalsh(np.stack([np.asarray(self.f_check(q0[:, k])[2]) for k in range(Q.shape[1])]))
        self.rotation_free = bool(np.allclose(l1, l0, rtol=1e-9, atol=0))
        return ""

    # --------------------------------------------------------------- cells
    def cell(self, lo: np.ndarray, hi: np.ndarray) -> tuple:
        """``(status, upper bound on the cell)``: status 0 misses the workspace, 1 meets it, 2 lies inside it.

        The bound is ``inf`` where no finite one is shown.
        """
        arb = self.arb
        balls = [arb(float(a)).union(arb(float(b))) for a, b in zip(lo, hi)]
        status = 2
        if not self.everywhere:
            x = self.prog(balls)["x"]
            iv = [(float(r[0].lower()), float(r[0].upper())) for r in x]
            for i in range(self.m):
                status = min(status, _box_status(iv[i], self.lo[i], self.hi[i], _TWO_PI if i == 2 else 0.0))
            if self.annulus is not None and status:
                r2 = (x[0][0] + self.origin[0]) ** 2 + (x[1][0] + self.origin[1]) ** 2
                r2 = (float(r2.lower()), float(r2.upper()))
                status = min(status, _box_status(r2, self.annulus[0] ** 2, self.annulus[1] ** 2, 0.0))
            if not status:
                return 0, -math.inf
        if self.rotation_free:
            balls[0] = arb(0)
        try:
            return status, self._bound(self._enclosure(balls))
        except (ZeroDivisionError, ValueError):
            return status, math.inf

    def _enclosure(self, balls) -> tuple:
        """``(A(c), [dA/dq_i over the cell], [q_i - c_i], naive A over the cell)`` as ``arb`` matrices."""
        import flint

        centre = [self.arb(b.mid()) for b in balls]
        Ac = flint.arb_mat(self.prog_a(centre)["A"])
        full = self.prog_a(balls)
        k = Ac.nrows()
        dA = full["dA"]  # rows: vec(A), column-major
        D = [flint.arb_mat([[dA[j * k + i][col] for j in range(k)] for i in range(k)]) for col in range(len(balls))]
        return Ac, D, [b - c for b, c in zip(balls, centre)], flint.arb_mat(full["A"])

    def _bound(self, enc) -> float:
        """Upper bound of ``lambda_max(M)``, or of ``lambda_max(M_x) = 1/lambda_min(Lambda)``, on the cell.

        With ``V`` the (floating-point) eigenvectors of ``A`` at the cell centre ``c``,
        ``C(q) = V^T A(q) V`` lies in the centred (mean-value) form
        ``V^T A(c) V + sum_i V^T dA/dq_i(cell) V (q_i - c_i)`` (excess width second order in the cell
        width) and in ``V^T A(cell) V``; it is nearly diagonal. Sylvester's law of inertia makes
        ``A - s I > 0`` equivalent to ``C - s V^T V > 0``, which an LDL^T in ``arb`` proves (pivoting on the other
        eigenvalues first) for a second-order estimate ``s``, else for the ``s`` found by bisection.
        """
        import flint

        Ac, D, dev, naive = enc
        k = Ac.nrows()
        mid = np.array([[float(Ac[i, j].mid()) for j in range(k)] for i in range(k)])
        if not np.all(np.isfinite(mid)):
            return math.inf
        ev, V = np.linalg.eigh(mid)
        if self.which == "Mx":  # the eigenvalue bounded last: LDL^T pivots on the others first
            ev, V = ev[::-1], V[:, ::-1]
        Vb = flint.arb_mat(np.ascontiguousarray(V).tolist())
        Vt = Vb.transpose()
        Cm = Vt * Ac * Vb
        for Di, di in zip(D, dev):
            if not di.is_zero():
                Cm = Cm + (Vt * Di * Vb) * di
        Cn = Vt * naive * Vb
        C = [[Cm[i, j].intersection(Cn[i, j]) if Cm[i, j].overlaps(Cn[i, j]) else Cm[i, j] for j in range(k)]
             for i in range(k)]
        Gm = Vt * Vb
        G = [[Gm[i, j] for j in range(k)] for i in range(k)]
        sign = 1.0 if self.which == "Mx" else -1.0
        # B(s) = sign (C - s V^T V) > 0  <=>  sign (A - s I) > 0: lambda_min(Lambda) >= s, resp. lambda_max(M) <= s

        def proves(s):
            sb = self.arb(s)
            return _ldl_positive([[(C[i][j] - sb * G[i][j]) * sign for j in range(k)] for i in range(k)])

        t = k - 1
        try:  # second-order estimate: the last diagonal entry less its coupling to the others
            cpl = sum(float(abs(C[t][j]).upper()) ** 2 / abs(float(C[j][j].mid()) - float(C[t][t].mid()))
                      for j in range(t))
        except ZeroDivisionError:
            return math.inf
        edge = float(C[t][t].lower()) if sign > 0 else float(C[t][t].upper())
        s0 = edge - sign * cpl
        if not math.isfinite(s0):
            return math.inf
        if not proves(s0):  # bisect between a value that proves (the safe side) and s0
            good = 0.0 if sign > 0 else s0 + 2 * abs(s0) + 1.0
            if not proves(good):
                return math.inf
            bad = s0
            for _ in range(30):
                trial = 0.5 * (good + bad)
                good, bad = (trial, bad) if proves(trial) else (good, trial)
                if abs(bad - good) <= 1e-9 * abs(good):
                    break
            s0 = good
        if sign < 0:
            return s0
        if not s0 > 0:
            return math.inf
        return math.nextafter(float((1 / self.arb(s0)).upper()), math.inf)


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
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    P = _Problem(scenario, settings, which, everywhere)
    why = P.check_identity(rng) if which == "Mx" else ""
    if which == "M":
        P.rotation_free = True  # M depends on q_2 .. q_n only (the base joint is cyclic)
    n, budget = P.n, settings.max_cells
    k0 = 4 if n <= 3 else 2
    grid = np.linspace(-math.pi, math.pi, k0 + 1)
    heap, live, evals, best = [], [], 0, -math.inf
    cells = [(np.array(c[0]), np.array(c[1])) for c in _grid_cells(grid, n)]
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=n))).T  # n x 2^n

    def push(lo, hi):
        nonlocal evals, best
        status, u = P.cell(lo, hi)
        evals += 1
        if status:
            Q = np.concatenate([lo[:, None] + corners * (hi - lo)[:, None], 0.5 * (lo + hi)[:, None]], axis=1)
            feas, lam = P.points(Q)
            if feas.any():
                best = max(best, float(lam[feas].max()))
            heapq.heappush(heap, (-u, evals, status, lo, hi))

    if not why:
        for lo, hi in cells:
            push(lo, hi)
        while heap and evals < budget:
            negu, _, status, lo, hi = heap[0]
            if math.isfinite(best) and -negu - best <= settings.rtol * abs(best):
                break
            heapq.heappop(heap)
            w = hi - lo
            if P.rotation_free and (status == 2 or negu == -math.inf):
                w = np.where(np.arange(n) == 0, 0.0, w)  # the bound ignores q1; it matters for the workspace only
            d = int(np.argmax(w))
            mid = 0.5 * (lo[d] + hi[d])
            for a, b in ((lo[d], mid), (mid, hi[d])):
                clo, chi = lo.copy(), hi.copy()
                clo[d], chi[d] = a, b
                push(clo, chi)
        live = [(c[3], c[4]) for c in heap]
    top = -heap[0][0] if heap else -math.inf
    sampled, n_feasible = _sample(P, live or cells, settings.samples, rng)
    best = max(best, sampled)
    where = "all q" if everywhere else describe_box(scenario, settings)
    wall = time.perf_counter() - t0
    if not math.isfinite(best):
        return MatrixBound(None, None, f"no sampled configuration lies in the workspace ({where})", False,
                           "empty or too small to sample", evaluations=evals, certified=False)
    certified = not why and math.isfinite(top)
    gap = (top - best) / abs(best) if certified else math.inf
    label = "lambda_max(M_x)" if which == "Mx" else "lambda_max(M)"
    base = (f"branch and bound in joint space q in [-pi, pi]^{n} with python-flint arb ball arithmetic on the task "
            f"Function's instructions (M, J, x), {evals} cells in {wall:.1f} s; LDL^T certificate of "
            + ("J M^-1 J^T - s I > 0" if which == "Mx" else "s I - M > 0")
            + (", evaluated at q1 = 0 (eigenvalues independent of q1, checked)" if P.rotation_free else "")
            + f"; {n_feasible} of {settings.samples} sampled configurations in the workspace; workspace = {where}")
    if certified:
        return MatrixBound(top, best, f"certified upper bound, rel. gap {gap:.3g} to the attained value"
                           + ("" if gap <= settings.rtol else f" (rtol {settings.rtol:g} not reached within "
                                                             f"max_cells = {budget})") + "; " + base,
                           evaluations=evals, certified=True, sampled=sampled)
    reason = why or (f"branch and bound did not close within [bounds] max_cells = {budget}: some cells of the "
                     f"workspace have no finite enclosure of {label} (a singular J in or near the workspace, "
                     "or too few cells)")
    return MatrixBound(None, best, f"sampled, not certified: maximum over the sampled workspace; {base}", False,
                       reason, evaluations=evals, certified=False, sampled=best)


def _grid_cells(edges, n):
    pairs = list(zip(edges[:-1], edges[1:]))
    for combo in itertools.product(pairs, repeat=n):
        yield [c[0] for c in combo], [c[1] for c in combo]


def _sample(P: _Problem, cells, count: int, rng) -> tuple:
    """Largest eigenvalue at ``count`` uniform samples in the live cells (by volume), and how many are feasible."""
    cells = list(cells)
    vol = np.array([float(np.prod(hi - lo)) for lo, hi in cells])
    pick = rng.choice(len(cells), size=count, p=vol / vol.sum())
    lo = np.stack([cells[i][0] for i in pick], axis=1)
    hi = np.stack([cells[i][1] for i in pick], axis=1)
    Q = lo + rng.uniform(size=lo.shape) * (hi - lo)
    best, n_ok = -math.inf, 0
    for k in range(0, count, 5000):
        ok, lam = P.points(Q[:, k:k + 5000])
        n_ok += int(ok.sum())
        if ok.any():
            best = max(best, float(lam[ok].max()))
    return best, n_ok
