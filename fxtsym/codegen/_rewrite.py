"""Exact-algebra rewrites of the exported SX Functions, replayed instruction by instruction (issue 20).

The simulator's laws (:mod:`fxtsym.laws`) are left as they are; only what ``export-c`` writes is
rewritten, so the Python numbers (Table II) do not move. :func:`rewrite` replays the algorithm of an
SX Function (one CasADi instruction at a time, :meth:`casadi.SX.unary` / :meth:`casadi.SX.binary`) and
changes two patterns:

* **one reciprocal per distinct denominator** (:data:`RECIPROCALS`): ``x_1/d, x_2/d, ...`` with the same
  non-constant ``d`` become ``r = 1/d; x_1 r, x_2 r, ...``. A divide costs several multiplies (throughput and
  latency) and the compiler may not make this change itself (``-freciprocal-math`` is not IEEE). Each
  quotient moves by at most about one rounding (``x r`` rounds twice). CasADi folds ``x * (1/d)`` back into
  ``x/d``, so ``r`` is written ``copysign(1/d, 1/d)``: the same value and NaN, which the C compiler folds
  back to ``1/d`` (an exact identity) after CasADi no longer sees an inverse.
* **RBF layers on a lattice of centres** (:data:`RBF_FACTORISED`): the Gaussian nodes
  ``S_j = exp(-sum_i (Z_i - c_j)^2 / B^2)`` of one input ``Z`` (``d`` entries) whose centres are
  ``c_j = c_ref + m_j h`` (integers ``m_j``, exact in floating point) are, with ``u = Z - c_ref``,
  ``P = sum u_i^2`` and ``s = sum u_i``,

      S_j = exp(-P/B^2) * rho^m_j * K_j,   rho = exp(2 h s / B^2),   K_j = exp(-d m_j^2 h^2 / B^2)

  (expand ``(u_i - m_j h)^2``): two ``exp`` for the whole layer and a few multiplications per node
  instead of one ``exp`` per node. ``K_j`` is a constant; ``rho^m`` is built by repeated squaring
  (negative ``m`` through ``1/rho``). The relative error is ``<= 2^-52 (|P/B^2| + |m| (|2 h s/B^2| + 2) + 4)``
  against ``2^-52 (|arg_j| + 1)`` of the per-node ``exp``: both ~1e-15 for the arguments of a run. ``s`` is
  clamped at ``+-s_max`` beyond which every node (per-node form) and ``exp(-P/B^2)`` (``P >= s^2/d``)
  underflow to exactly 0, so ``0 * rho^m`` never meets an overflowed ``rho^m`` (NaN): there both forms
  give 0. Where ``exp(-P/B^2)`` is subnormal (``|Z - c_ref| > 1064`` for the paper's ``B = 40``) every
  node is below ~1e-260 and the product keeps fewer digits: absolute error below 1e-300 there.

:func:`libm_calls` lists the calls to libm of an SX Function with their arguments and the calls each
depends on (the dependency shape); ``bench/bench_c.py`` generates the floor microbenchmark from it.
"""
from __future__ import annotations

import math
from fractions import Fraction

import casadi as ca

__all__ = ["RECIPROCALS", "RBF_FACTORISED", "CHEAP_OPS", "rewrite", "libm_calls"]

#: one reciprocal per distinct non-constant denominator (``False``: the unmodified divides)
RECIPROCALS = True
#: the RBF layers on a lattice of centres from two ``exp`` (``False``: one ``exp`` per node)
RBF_FACTORISED = True

#: SX operations that compile to a few instructions (no libm call); the rest (exp, log, log1p, sin, cos,
#: pow, ...) call libm. ``sqrt`` is one instruction under ``-fno-math-errno``.
CHEAP_OPS = frozenset({ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_FABS,
                       ca.OP_SIGN, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR,
                       ca.OP_IF_ELSE_ZERO, ca.OP_FMIN, ca.OP_FMAX, ca.OP_INV, ca.OP_ASSIGN, ca.OP_SQRT,
                       ca.OP_COPYSIGN, ca.OP_FLOOR, ca.OP_CEIL})
_IO = frozenset({ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER})
#: largest |m_j| of a factorised RBF layer (longer chains of products lose digits for nothing)
_RBF_MAX_STEPS = 64
#: exp(x) is exactly 0 in double below this
_EXP_ZERO = 745.2


def _program(f: ca.Function) -> list:
    """``(op, inputs, outputs, constant)`` of every instruction of the SX Function ``f``."""
    out = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        out.append((op, list(f.instruction_input(k)), list(f.instruction_output(k)),
                    f.instruction_constant(k) if op == ca.OP_CONST else None))
    return out


def _versions(prog: list) -> list:
    """For every instruction the versions (defining instruction) of its inputs; work slots are reused."""
    ver, args = {}, []
    for k, (op, i, o, _) in enumerate(prog):
        if op == ca.OP_INPUT:
            args.append(())
        else:
            args.append(tuple(ver[w] for w in i))
        if op != ca.OP_OUTPUT:
            ver[o[0]] = k
    return args


def _rbf_layers(prog: list, args: list) -> dict:
    """RBF exponentials on a lattice, ``{exp instruction: (layer key, m_j, K_j)}`` and the layers.

    Recognises ``exp(-(sum_i sq(x_i - c)) / B2)`` (CasADi's ``exp(-sumsqr(Z - c)/B2)``) and groups the nodes
    by their inputs ``x_i`` and ``B2``.
    """
    desc = {}
    cand = []
    const = {k: p[3] for k, p in enumerate(prog) if p[0] == ca.OP_CONST}
    for k, (op, _, _, _) in enumerate(prog):
        a = args[k]
        if op == ca.OP_SUB and a[1] in const:
            desc[k] = ("d", (a[0],), const[a[1]])
        elif op == ca.OP_ADD and a[1] in const:
            desc[k] = ("d", (a[0],), -const[a[1]])
        elif op == ca.OP_SQ:
            d = desc.get(a[0])
            desc[k] = ("s", d[1], d[2]) if d is not None and d[0] == "d" else ("s", (a[0],), 0.0)
        elif op == ca.OP_ADD:
            d0, d1 = desc.get(a[0]), desc.get(a[1])
            if d0 and d1 and d0[0] == d1[0] == "s" and d0[2] == d1[2] and not set(d0[1]) & set(d1[1]):
                desc[k] = ("s", d0[1] + d1[1], d0[2])
        elif op == ca.OP_DIV and a[1] in const:
            d = desc.get(a[0])
            if d is not None and d[0] == "s" and const[a[1]] > 0:
                desc[k] = ("v", d[1], d[2], const[a[1]])
        elif op == ca.OP_NEG:
            d = desc.get(a[0])
            if d is not None and d[0] == "v":
                desc[k] = ("n",) + d[1:]
        elif op == ca.OP_EXP:
            d = desc.get(a[0])
            if d is not None and d[0] == "n" and len(d[1]) >= 2:
                cand.append((k, d[1], d[2], d[3]))
    groups = {}
    for k, xs, c, b2 in cand:
        groups.setdefault((tuple(sorted(xs)), b2), []).append((k, c))
    found = {}
    for (xs, b2), nodes in groups.items():
        cs = sorted({Fraction(c) for _, c in nodes})
        if len(nodes) < 3 or len(cs) != len(nodes):
            continue
        h = Fraction(0)
        for c in cs[1:]:
            h = Fraction(math.gcd((c - cs[0]).numerator * h.denominator, h.numerator * (c - cs[0]).denominator),
                         (c - cs[0]).denominator * h.denominator) if h else c - cs[0]
        mid = cs[0] + round((cs[-1] - cs[0]) / 2 / h) * h
        ms = {c: int((c - mid) / h) for c in cs}
        if (max(abs(m) for m in ms.values()) > _RBF_MAX_STEPS or float(h) != h or float(mid) != mid
                or any(mid + ms[c] * h != c for c in cs)):
            continue
        d, hf = len(xs), float(h)
        layer = (xs, b2, float(mid), hf)
        for k, c in nodes:
            m = ms[Fraction(c)]
            found[k] = (layer, m, math.exp(-d * (m * hf) ** 2 / b2))
    return found


def _power(cache: dict, rho, m: int):
    """``rho^m`` (``m >= 1``) by repeated squaring, every partial power shared through ``cache``."""
    if m == 1:
        return rho
    if m in cache:
        return cache[m]
    half = _power(cache, rho, m // 2)
    out = half * half if m % 2 == 0 else half * half * rho
    cache[m] = out
    return out


def _layer(w_of, layer):
    """``exp(-P/B2)``, ``rho`` and ``1/rho`` of one lattice layer (see the module docstring)."""
    xs, b2, c_ref, h = layer
    u = [w_of(x) - c_ref for x in xs]
    P = u[0] * u[0]
    s = u[0]
    for v in u[1:]:
        P = P + v * v
        s = s + v
    d = len(xs)
    m_max = _RBF_MAX_STEPS
    s_max = 1.1 * (math.sqrt(_EXP_ZERO * d * b2) + d * m_max * h)
    sc = ca.fmin(ca.fmax(s, -s_max), s_max)
    e0 = ca.exp(-P / b2)
    rho = ca.exp(2.0 * h * sc / b2)
    return e0, rho, {}, {}


def rewrite(f: ca.Function, *, reciprocals: bool | None = None, rbf: bool | None = None,
            branch: bool = False, name: str | None = None, assume: float = 0.0) -> ca.Function:
    """``f`` rebuilt with the exact-algebra rewrites of the module docstring.

    Parameters
    ----------
    f : casadi.Function
        An SX Function (any other is returned unchanged).
    reciprocals : bool, optional
        One reciprocal per distinct denominator; default :data:`RECIPROCALS`.
    rbf : bool, optional
        RBF layers on a lattice from two ``exp``; default :data:`RBF_FACTORISED`.
    branch : bool
        The fast path: every comparison ``a < b``, ``a <= b`` (CasADi's ``if_else`` conditions) replaced by
        ``assume``, so the branch it does not select is not computed (an SX ``if_else`` computes both).
        Where every comparison equals ``assume`` the outputs equal ``f``'s (``if_else(c, x, y)`` is
        ``(c ? x : 0) + (!c ? y : 0)``, here ``y`` itself: the same up to the sign of a zero).
    name : str, optional
        Name of the result (default ``f``'s).
    assume : float
        The value the comparisons are given with ``branch`` (0: false).

    Returns
    -------
    casadi.Function or tuple
        Same inputs and outputs, ``cse`` on. With ``branch``: ``(fast, conditions, count)``, ``conditions``
        the Function ``<name>_branch`` of the same inputs whose output is 0 when no comparison holds, 1 when
        every one holds and 2 otherwise (it computes only what the comparisons need), ``count`` the number of
        comparisons. ``assume=0`` gives the Function for code 0, ``assume=1`` the one for code 1.
    """
    if not f.is_a("SXFunction"):
        return f
    reciprocals = RECIPROCALS if reciprocals is None else reciprocals
    rbf = RBF_FACTORISED if rbf is None else rbf
    prog = _program(f)
    args = _versions(prog)
    const = {k for k, p in enumerate(prog) if p[0] == ca.OP_CONST}
    uses = {}
    if reciprocals:
        for k, (op, _, _, _) in enumerate(prog):
            if op == ca.OP_DIV and args[k][1] not in const:
                uses[args[k][1]] = uses.get(args[k][1], 0) + 1
            elif op == ca.OP_INV:
                uses[args[k][0]] = uses.get(args[k][0], 0) + 1
    layers = _rbf_layers(prog, args) if rbf else {}
    ins = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    outs = [[None] * f.nnz_out(i) for i in range(f.n_out())]
    val, inv, built, conds = {}, {}, {}, []

    def reciprocal(v):
        if v not in inv:
            r = 1 / val[v]
            inv[v] = ca.SX.binary(ca.OP_COPYSIGN, r, r)  # CasADi would fold x * (1/d) back into x/d
        return inv[v]

    for k, (op, i, o, c) in enumerate(prog):
        a = args[k]
        if op == ca.OP_INPUT:
            val[k] = ins[i[0]].nz[i[1]]
        elif op == ca.OP_OUTPUT:
            outs[o[0]][o[1]] = val[a[0]]
        elif op == ca.OP_CONST:
            val[k] = ca.SX(c)
        elif op == ca.OP_DIV and uses.get(a[1], 0) >= 2:
            num = prog[a[0]]
            val[k] = reciprocal(a[1]) if (num[0] == ca.OP_CONST and num[3] == 1.0) else val[a[0]] * reciprocal(a[1])
        elif op == ca.OP_INV and uses.get(a[0], 0) >= 2:
            val[k] = reciprocal(a[0])
        elif k in layers:
            layer, m, K = layers[k]
            if layer not in built:
                built[layer] = _layer(lambda x: val[x], layer)
            e0, rho, pos, neg = built[layer]
            if m == 0:
                p = 1
            elif m > 0:
                p = _power(pos, rho, m)
            else:
                if "r" not in neg:
                    neg["r"] = 1 / rho
                p = _power(neg, neg["r"], -m)
            val[k] = e0 * p * K if m else e0
        elif branch and op in (ca.OP_LT, ca.OP_LE):
            conds.append(ca.SX.binary(op, val[a[0]], val[a[1]]))
            val[k] = ca.SX(assume)
        elif len(a) == 1:
            val[k] = ca.SX.unary(op, val[a[0]])
        else:
            val[k] = ca.SX.binary(op, val[a[0]], val[a[1]])
    res = []
    for j in range(f.n_out()):
        e = ca.SX(f.sparsity_out(j))
        for nz, v in enumerate(outs[j]):
            e.nz[nz] = v
        res.append(e)
    if not branch:
        return ca.Function(name or f.name(), ins, res, list(f.name_in()), list(f.name_out()), {"cse": True})
    any_, all_ = ca.SX(0), ca.SX(1)
    for c in conds:
        any_, all_ = ca.logic_or(any_, c), ca.logic_and(all_, c)
    flag = any_ * (2 - all_)  # 0: none holds, 1: every one holds, 2: some do
    fast = ca.Function(name or f.name(), ins, res, list(f.name_in()), list(f.name_out()), {"cse": True})
    return fast, ca.Function((name or f.name()) + "_branch", ins, [flag], list(f.name_in()), ["branch"],
                             {"cse": True}), len(conds)


def libm_calls(f: ca.Function) -> tuple:
    """The libm calls of the SX Function ``f`` and how they depend on one another.

    Parameters
    ----------
    f : casadi.Function
        An SX Function.

    Returns
    -------
    calls : list of dict
        In evaluation order: ``op`` (CasADi operation code), ``name`` (its C function: ``exp``, ``log``,
        ``log1p``, ``sin``, ``cos``, ``pow``, ...), ``arg`` (index into ``args`` of each argument),
        ``deps`` (indices of the earlier calls whose results reach it through cheap operations only,
        transitively reduced: the dependency shape).
    args : casadi.Function
        ``f``'s inputs -> one scalar output per distinct argument of a call (for its values on states).
    """
    prog = _program(f)
    vargs = _versions(prog)
    ins = [ca.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(f.n_in())]
    val, front, calls, arg_nodes, arg_of, anc = {}, {}, [], [], {}, []
    for k, (op, i, o, c) in enumerate(prog):
        a = vargs[k]
        if op == ca.OP_INPUT:
            val[k], front[k] = ins[i[0]].nz[i[1]], frozenset()
            continue
        if op == ca.OP_OUTPUT:
            continue
        if op == ca.OP_CONST:
            val[k], front[k] = ca.SX(c), frozenset()
            continue
        val[k] = ca.SX.unary(op, val[a[0]]) if len(a) == 1 else ca.SX.binary(op, val[a[0]], val[a[1]])
        deps = frozenset().union(*(front[x] for x in a))
        if op in CHEAP_OPS:
            front[k] = deps
            continue
        idx = []
        for x in a:
            if x not in arg_of:
                arg_of[x] = len(arg_nodes)
                arg_nodes.append(val[x])
            idx.append(arg_of[x])
        reach = frozenset().union(*(anc[j] for j in deps)) if deps else frozenset()
        direct = sorted(deps - reach)
        anc.append(reach | deps)
        calls.append({"op": op, "name": _C_NAME.get(op, "op%d" % op), "arg": idx, "deps": direct})
        front[k] = frozenset({len(calls) - 1})
    fa = ca.Function(f.name() + "_libm_args", ins, [ca.vertcat(*arg_nodes)] if arg_nodes else [ca.SX(0, 1)],
                     list(f.name_in()), ["args"], {"cse": True})
    return calls, fa


_C_NAME = {ca.OP_EXP: "exp", ca.OP_LOG: "log", ca.OP_LOG1P: "log1p", ca.OP_EXPM1: "expm1", ca.OP_SIN: "sin",
           ca.OP_COS: "cos", ca.OP_TAN: "tan", ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_ATAN2: "atan2",
           ca.OP_ASIN: "asin", ca.OP_ACOS: "acos", ca.OP_ATAN: "atan", ca.OP_SINH: "sinh", ca.OP_COSH: "cosh",
           ca.OP_TANH: "tanh", ca.OP_ERF: "erf", ca.OP_HYPOT: "hypot"}
