"""Ball arithmetic (python-flint ``arb``) for the joint-space certification: CasADi SX Functions evaluated
instruction by instruction, positive definiteness of ball matrices, and the pencil certificate.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

__all__ = ["IntervalProgram", "ldl_positive", "box_status", "pencil_bound"]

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


def ldl_positive(A) -> bool:
    """Whether every symmetric matrix in the balls ``A`` is positive definite.

    Parameters
    ----------
    A : list of list of flint.arb
        Balls of a symmetric matrix (the lower triangle is read).

    Returns
    -------
    bool
        ``True`` if the LDL^T factorisation in ball arithmetic has every pivot ball ``> 0``: then every
        matrix in the balls is positive definite. ``False`` proves nothing.
    """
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


def box_status(x, lo, hi, period, tol=1e-12) -> int:
    """Where the interval ``x`` lies with respect to ``[lo, hi]`` (or ``[lo, hi] + period Z``).

    Parameters
    ----------
    x : tuple of float
        ``(a, b)``, an enclosure.
    lo, hi : float
        The allowed interval.
    period : float
        0, or the period of the allowed set (``2 pi`` for an orientation).
    tol : float
        Absolute margin that covers the rounding of the enclosure to floats.

    Returns
    -------
    int
        0: misses it, 2: lies inside it, 1: partly.
    """
    a, b = x
    if period:
        k_lo, k_hi = math.ceil((a - hi - tol) / period), math.floor((b - lo + tol) / period)
        if k_lo > k_hi:
            return 0
        return 2 if k_lo == k_hi and a >= lo + k_lo * period + tol and b <= hi + k_lo * period - tol else 1
    if a > hi + tol or b < lo - tol:
        return 0
    return 2 if a >= lo + tol and b <= hi - tol else 1



def centred_parts(prog: IntervalProgram, balls: list, names) -> tuple:
    """Mean-value (centred) data of matrix outputs on a cell.

    Parameters
    ----------
    prog : IntervalProgram
        Outputs ``X`` and ``dX`` (``jacobian(vec(X), q)``) for every name ``X``.
    balls : list of flint.arb
        The cell, one ball per joint.
    names : sequence of str
        The matrix outputs wanted.

    Returns
    -------
    tuple
        ``(parts, dev)``: ``parts[X] = (X(c), [dX/dq_i(cell)], X(cell))`` as ``flint.arb_mat`` with ``c`` the
        cell centre, and ``dev = [q_i - c_i]`` as balls.
    """
    import flint

    centre = [flint.arb(b.mid()) for b in balls]
    at_c, full = prog(centre), prog(balls)
    parts = {}
    for name in names:
        k = len(at_c[name])
        d = full["d" + name]  # rows: vec(X), column-major
        D = [flint.arb_mat([[d[j * k + i][col] for j in range(k)] for i in range(k)]) for col in range(len(balls))]
        parts[name] = (flint.arb_mat(at_c[name]), D, flint.arb_mat(full[name]))
    return parts, [b - c for b, c in zip(balls, centre)]


def _combine(s, Np, Pp, k):
    """``(B(c), [dB/dq_i], B(cell))`` of ``B = s N - P`` (``None`` is the identity)."""
    import flint

    eye = flint.arb_mat([[1 if i == j else 0 for j in range(k)] for i in range(k)])
    sb = flint.arb(s)

    def part(p, idx):
        if p is None:
            return eye if idx != 1 else None
        return p[idx]

    Nc, Pc = part(Np, 0), part(Pp, 0)
    Bc = Nc * sb - Pc
    nd = Np[1] if Np is not None else None
    pd = Pp[1] if Pp is not None else None
    count = len(nd if nd is not None else pd)
    D = []
    for i in range(count):
        a = nd[i] * sb if nd is not None else None
        b = pd[i] if pd is not None else None
        D.append(a - b if a is not None and b is not None else (a if a is not None else -b))
    Bn = part(Np, 2) * sb - part(Pp, 2)
    return Bc, D, Bn


def _positive(Bc, D, dev, Bn) -> bool:
    """``B(q) > 0`` on the cell: centred form in the eigenbasis ``V`` of ``B(c)`` (smallest eigenvalue last, so
    LDL^T pivots on the others first), intersected with the naive enclosure; congruence keeps the inertia."""
    import flint

    k = Bc.nrows()
    mid = np.array([[float(Bc[i, j].mid()) for j in range(k)] for i in range(k)])
    if not np.all(np.isfinite(mid)):
        return False
    ev, V = np.linalg.eigh(mid)
    if ev[0] <= 0:
        return False
    Vb = flint.arb_mat(np.ascontiguousarray(V[:, ::-1]).tolist())
    Vt = Vb.transpose()
    C = Vt * Bc * Vb
    for Di, di in zip(D, dev):
        if not di.is_zero():
            C = C + (Vt * Di * Vb) * di
    Cn = Vt * Bn * Vb
    rows = [[C[i, j].intersection(Cn[i, j]) if C[i, j].overlaps(Cn[i, j]) else C[i, j] for j in range(k)]
            for i in range(k)]
    return ldl_positive(rows)


def pencil_bound(Np, Pp, dev, s_lo: float, k: int, *, rtol: float = 1e-9) -> float:
    """Smallest ``s`` found with ``s N(q) - P(q)`` positive definite on a cell: an upper bound of the largest
    generalised eigenvalue of ``(P, N)`` there.

    Parameters
    ----------
    Np, Pp : tuple or None
        :func:`centred_parts` of ``N`` and ``P``; ``None`` is the identity.
    dev : list of flint.arb
        ``q_i - c_i`` on the cell.
    s_lo : float
        The generalised eigenvalue at the cell centre (> 0): the bound is searched above it.
    k : int
        Size of the matrices.
    rtol : float
        Relative resolution of the search.

    Returns
    -------
    float
        The bound, ``inf`` if none up to ``1e4 s_lo`` is proven.
    """
    if not (math.isfinite(s_lo) and s_lo > 0):
        return math.inf

    def proves(s):
        Bc, D, Bn = _combine(s, Np, Pp, k)
        return _positive(Bc, D, dev, Bn)

    delta, fail = 1e-9, 0.0
    while not proves(s_lo * (1 + delta)):
        fail = delta
        delta *= 8
        if delta > 1e4:
            return math.inf
    good = delta
    while fail and good - fail > rtol * (1 + good):  # bisect (in log scale once the bracket is wide)
        trial = math.sqrt(fail * good) if good > 8 * fail else 0.5 * (fail + good)
        if proves(s_lo * (1 + trial)):
            good = trial
        else:
            fail = trial
        if good - fail <= max(rtol, 0.01 * good):
            break
    return s_lo * (1 + good)
