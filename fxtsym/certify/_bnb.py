"""Branch and bound: prove a :class:`~fxtsym.certify.Problem` box by box, or find a point that refutes it.

A box is *proven* when the arb enclosure of the residual lies inside the claim (``<= 0``, ``< 0``, or
within the tolerance), *refutes* the claim when the residual at a point of it (the midpoint, or one of a
few seeded probes) violates the claim in ball arithmetic, and is split along its widest side otherwise.
The enclosure is the intersection of the natural interval extension, the mean-value form
``G(m) + grad G(B) (B - m)`` (SymPy gradient) and, near a removable singularity, the Taylor branch
(:mod:`._taylor`). Boxes are processed largest first; a budget (seconds, boxes, depth) that runs out
leaves the rest unproven: the outcome is then ``partial``, never an exception.
"""
from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from flint import arb

from fxtsym.certify._arb import Unsupported, compile_arb, compile_arb_many, ival
from fxtsym.certify._box import Box
from fxtsym.certify._domains import Problem
from fxtsym.certify._taylor import NotRemovable, TaylorBranch

__all__ = ["Outcome", "prove", "Compiled"]

#: at most this many unproven boxes are listed in an outcome
_LIST = 8


@dataclass
class Outcome:
    """Result of branch and bound on one problem.

    Attributes
    ----------
    status : str
        ``certified``, ``refuted`` or ``partial``.
    boxes : int
        Boxes examined.
    max_depth : int
        Deepest bisection reached.
    proven_fraction : float
        Proven share of the domain's volume.
    counterexample : dict or None
        A point (in the claim's symbols and the coordinates) where the claim is violated in arb.
    unproven : list of dict
        Up to a few of the largest unproven boxes.
    seconds : float
        Wall time.
    note : str
        Why unproven boxes remain (budget, depth) or which enclosures were unavailable.
    """

    status: str
    boxes: int = 0
    max_depth: int = 0
    proven_fraction: float = 0.0
    counterexample: dict | None = None
    unproven: list = field(default_factory=list)
    seconds: float = 0.0
    note: str = ""


class Compiled:
    """A problem compiled for arb: natural, mean-value and Taylor enclosures and point values.

    Parameters
    ----------
    problem : Problem
        The problem.

    Raises
    ------
    fxtsym.certify.Unsupported
        If the residual cannot be evaluated in arb.
    """

    def __init__(self, problem: Problem):
        self.problem = problem
        d = problem.domain
        self.coords = d.symbols
        self.root = d.root()
        r = d.substitute(problem.residual)
        extra = r.free_symbols - set(self.coords)
        if extra:
            raise Unsupported(f"residual has symbols outside the domain: {', '.join(sorted(map(str, extra)))}")
        self.f = compile_arb(r, self.coords)
        self.scale = compile_arb(d.substitute(problem.scale), self.coords)
        self.notes = []
        try:
            self.grad = True
            # d sign(b) = 2 DiracDelta(b) only multiplies |b|^r (r > 0) in the odd-ratio power sign(b)|b|^r,
            # which is C^1 with derivative r |b|^(r-1): the delta term is 0
            grads = [sp.diff(r, c).replace(sp.DiracDelta, lambda *a: sp.Integer(0)) for c in self.coords]
            self.fg = compile_arb_many([r, *grads], self.coords)
        except Unsupported as exc:
            self.grad = None
            self.notes.append(f"no mean-value form ({exc})")
        self.touch = []
        for pt in problem.touch:
            self._add_touch(r, pt)
        self.taylor = None
        if problem.singular is not None:
            try:
                self.taylor = TaylorBranch(problem.residual, problem.singular, d)
            except (Unsupported, NotRemovable, ValueError, NotImplementedError) as exc:
                self.notes.append(f"no Taylor branch ({exc})")

    def _add_touch(self, r, pt: dict) -> None:
        """Register an equality point after checking, exactly, that the residual is 0 there; record which
        gradient components vanish there (the others must be handled by monotonicity, see
        :meth:`touch_proves`)."""
        vals = {c: sp.nsimplify(pt[c]) if c in pt else None for c in self.coords}
        if any(v is None for v in vals.values()):
            self.notes.append(f"touch point {pt} does not give every coordinate")
            return
        grads = [sp.diff(r, c).replace(sp.DiracDelta, lambda *a: sp.Integer(0)) for c in self.coords]
        if sp.simplify(r.xreplace(vals)) != 0:
            self.notes.append(f"touch point {pt}: residual not 0 there (symbolically)")
            return
        zero = tuple(sp.simplify(g.xreplace(vals)) == 0 for g in grads)
        n = len(self.coords)
        hess = [sp.diff(grads[i], self.coords[j]) for i in range(n) for j in range(n)]
        try:
            self.touch.append((tuple(float(vals[c]) for c in self.coords), zero,
                               compile_arb_many(grads + hess, self.coords)))
        except Unsupported as exc:
            self.notes.append(f"touch point {pt}: no Hessian ({exc})")

    def touch_proves(self, box: Box) -> bool:
        """Whether ``box`` contains an equality point ``p`` around which the residual is <= 0.

        Along a coordinate whose gradient has one sign over the box and whose side ends at ``p`` on the
        side of the maximum, the box collapses to ``p``'s face (monotonicity); on the other coordinates
        the gradient must vanish at ``p`` (symbolically) and the Hessian over the collapsed box be
        negative semidefinite (Gershgorin): then ``f(x) = 1/2 (x-p)^T H(xi) (x-p) <= 0``.

        Parameters
        ----------
        box : Box

        Returns
        -------
        bool
        """
        if self.problem.kind != "le":
            return False
        n = len(self.coords)
        for pt, zero, gh in self.touch:
            if not all(a <= x <= b for a, x, b in zip(box.lo, pt, box.hi)):
                continue
            vals = gh(self.balls(box))
            lo, hi = list(box.lo), list(box.hi)
            free = []
            for i in range(n):
                g = vals[i]
                if lo[i] == hi[i]:
                    continue
                if g.is_finite() and ((g >= 0 and pt[i] == hi[i]) or (g <= 0 and pt[i] == lo[i])):
                    lo[i] = hi[i] = pt[i]
                elif zero[i]:
                    free.append(i)
                else:
                    break
            else:
                if not free:
                    return True
                H = gh(self.balls(Box(box.names, tuple(lo), tuple(hi))))[n:]
                ok = True
                for i in free:
                    row = H[i * n + i].upper()
                    for j in free:
                        if j != i:
                            row = row + abs(H[i * n + j]).upper()
                    if not (row.is_finite() and row <= 0):
                        ok = False
                        break
                if ok:
                    return True
        return False

    def balls(self, box: Box) -> list:
        """The box's sides as arb balls.

        Parameters
        ----------
        box : Box

        Returns
        -------
        list of flint.arb
        """
        return [ival(a, b) if a != b else arb(a) for a, b in zip(box.lo, box.hi)]

    def enclose(self, box: Box, enough=None) -> tuple:
        """Lower and upper bounds of the residual over ``box`` (NaN if no enclosure is finite).

        Parameters
        ----------
        box : Box
        enough : callable, optional
            ``enough((lower, upper)) -> bool``: stop at the first enclosure for which it is true (the
            cheaper enclosures are tried first).

        Returns
        -------
        tuple of flint.arb
            ``(lower, upper)``: balls whose every point bounds the residual's range from below / above
            (the best of the natural, mean-value, monotone-face and Taylor enclosures tried).
        """
        b = self.balls(box)
        best = [arb("nan"), arb("nan")]

        def add(lo_b, hi_b):
            if not (lo_b.is_finite() and hi_b.is_finite()):
                return False
            if not best[0].is_finite() or lo_b > best[0]:
                best[0] = lo_b
            if not best[1].is_finite() or hi_b < best[1]:
                best[1] = hi_b
            return enough is not None and enough(tuple(best))

        if self.grad is not None:
            nat, *gs = self.fg(b)
        else:
            nat = self.f(b)
        if nat.is_finite() and add(nat.lower(), nat.upper()):
            return tuple(best)
        if self.taylor is not None:
            t = self.taylor.enclose(b)
            if t is not None and add(t.lower(), t.upper()):
                return tuple(best)
        if self.grad is not None:
            m = [arb(x) for x in box.mid()]
            fm = self.f(m)
            if not fm.is_finite() and self.taylor is not None:
                fm = self.taylor.enclose(m) or fm
            gs = [g if bi.rad() != 0 else arb(0) for g, bi in zip(gs, b)]
            ok = all(gi.is_finite() for gi in gs)
            if fm.is_finite() and ok:
                mv = fm
                for gi, bi, mi in zip(gs, b, m):
                    if bi.rad() != 0:
                        mv = mv + gi * (bi - mi)
                if add(mv.lower(), mv.upper()):
                    return tuple(best)
            mono = self._monotone(box, gs)
            if mono is not None:
                add(*mono)
        return tuple(best)

    def _monotone(self, box: Box, gs) -> tuple | None:
        """Bounds of the residual from the faces where it is largest / smallest, for the coordinates along
        which the gradient has one sign over the box (equality on the domain's boundary, e.g. b = a)."""
        up_lo, up_hi, dn_lo, dn_hi = list(box.lo), list(box.hi), list(box.lo), list(box.hi)
        hit = False
        for i, gi in enumerate(gs):
            if box.lo[i] == box.hi[i] or not gi.is_finite():
                continue
            if gi >= 0:
                up_lo[i], dn_hi[i] = box.hi[i], box.lo[i]
                hit = True
            elif gi <= 0:
                up_hi[i], dn_lo[i] = box.lo[i], box.hi[i]
                hit = True
        if not hit:
            return None
        up = self._natural(Box(box.names, tuple(up_lo), tuple(up_hi)))
        dn = self._natural(Box(box.names, tuple(dn_lo), tuple(dn_hi)))
        if not (up.is_finite() and dn.is_finite()):
            return None
        return dn.lower(), up.upper()

    def _natural(self, box: Box) -> arb:
        b = self.balls(box)
        v = self.f(b)
        if not v.is_finite() and self.taylor is not None:
            v = self.taylor.enclose(b) or v
        return v

    def value(self, point) -> arb:
        """The residual at a point (a ball of rounding width), Taylor branch where the closed form is 0/0.

        Parameters
        ----------
        point : sequence of float

        Returns
        -------
        flint.arb
        """
        m = [arb(x) for x in point]
        v = self.f(m)
        if not v.is_finite() and self.taylor is not None:
            v = self.taylor.enclose(m) or v
        return v

    def holds(self, enc: tuple, scale: arb) -> bool:
        """Whether an enclosure proves the claim.

        Parameters
        ----------
        enc : tuple of flint.arb
            Lower and upper bounds of the residual (:meth:`enclose`).
        scale : flint.arb
            Enclosure of the tolerance's scale.

        Returns
        -------
        bool
        """
        k = self.problem.kind
        lo_b, hi_b = enc
        if not (lo_b.is_finite() and hi_b.is_finite()):
            return False
        if k == "le":
            return bool(hi_b <= 0)
        if k == "lt":
            return bool(hi_b < 0)
        t = arb(self.problem.tol) * scale
        return bool(t.is_finite() and hi_b <= t.lower() and -lo_b <= t.lower())

    def violated(self, val: arb, scale: arb) -> bool:
        """Whether a point value certainly violates the claim.

        Parameters
        ----------
        val : flint.arb
            Residual at a point.
        scale : flint.arb
            Scale at that point.

        Returns
        -------
        bool
        """
        k = self.problem.kind
        if not val.is_finite():
            return False
        if k == "le":
            return bool(val > 0)
        if k == "lt":
            return bool(val >= 0)
        t = arb(self.problem.tol) * scale
        return bool(t.is_finite() and abs(val) > t.upper())

    def point_dict(self, point) -> dict:
        """A point in coordinates and in the claim's symbols (floats).

        Parameters
        ----------
        point : sequence of float

        Returns
        -------
        dict
        """
        d = self.problem.domain
        out = {str(s): float(v) for s, v in zip(self.coords, point)}
        vals = dict(zip(self.coords, point))
        for s, e in d.subs.items():
            out[str(s)] = float(sp.sympify(e).xreplace(vals))
        for s, v in d.fixed.items():
            out[str(s)] = str(v)
        return out


def _refute_at(c: Compiled, point) -> dict | None:
    v = c.value(point)
    s = c.scale([arb(x) for x in point])
    if c.violated(v, s):
        p = c.point_dict(point)
        p["residual"] = float(v.mid())
        p["residual_ball"] = str(v)
        return p
    return None


def prove(problem: Problem, *, seconds: float = 10.0, max_boxes: int = 200_000, max_depth: int | None = None,
          probes: int = 64, seed: int = 0) -> Outcome:
    """Branch and bound on one problem within a budget.

    Parameters
    ----------
    problem : Problem
        What to prove and where.
    seconds : float, optional
        Wall-time budget.
    max_boxes : int, optional
        Budget of boxes examined.
    max_depth : int, optional
        Deepest bisection; deeper boxes stay unproven (default ``16 + 8 d`` for ``d`` coordinates:
        below that the rounding of the residual, not its sign, decides).
    probes : int, optional
        Seeded random points tried for a counterexample before the search.
    seed : int, optional
        Seed of the probes.

    Returns
    -------
    Outcome

    Raises
    ------
    fxtsym.certify.Unsupported
        If the residual cannot be evaluated in arb (before any search).
    """
    t0 = time.perf_counter()
    c = Compiled(problem)
    root = c.root
    if max_depth is None:
        max_depth = 16 + 8 * len(root.names)
    rng = np.random.default_rng(seed)
    lo, hi = np.array(root.lo), np.array(root.hi)
    for _ in range(probes):
        cx = _refute_at(c, lo + (hi - lo) * rng.uniform(size=lo.size))
        if cx:
            return Outcome("refuted", 0, 0, 0.0, cx, seconds=time.perf_counter() - t0,
                           note="counterexample from a seeded probe")
    heap = [(-1.0, 0, root)]
    counter = 1
    proven = 0.0
    boxes = depth = 0
    unproven: list = []
    reason = ""
    while heap:
        if time.perf_counter() - t0 > seconds or boxes >= max_boxes:
            reason = f"budget ({seconds:.0f} s / {max_boxes} boxes) ran out"
            break
        negv, _, box = heapq.heappop(heap)
        boxes += 1
        depth = max(depth, box.depth)
        sc = c.scale(c.balls(box))
        enc = c.enclose(box, lambda e: c.holds(e, sc))
        if c.holds(enc, sc) or (c.touch and c.touch_proves(box)):
            proven += -negv
            continue
        cx = _refute_at(c, box.mid())
        if cx:
            return Outcome("refuted", boxes, depth, proven, cx, seconds=time.perf_counter() - t0,
                           note="counterexample at a box midpoint")
        if box.depth >= max_depth:
            unproven.append((-negv, box))
            reason = f"boxes at the depth limit {max_depth}"
            continue
        for h in box.split(root):
            heapq.heappush(heap, (-h.volume(root), counter, h))
            counter += 1
    rest = [(-nv, b) for nv, _, b in heap] + unproven
    rest.sort(key=lambda x: -x[0])
    status = "certified" if not rest else "partial"
    frac = 1.0 if not rest else min(proven, 1.0)
    note = "; ".join(c.notes + ([f"{len(rest)} unproven boxes: {reason}"] if rest else []))
    return Outcome(status, boxes, depth, frac, None, [b.as_dict() for _, b in rest[:_LIST]],
                   time.perf_counter() - t0, note)
