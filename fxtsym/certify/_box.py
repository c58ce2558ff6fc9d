"""Boxes of a certification domain: products of closed intervals, split along their widest side."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Box"]


@dataclass(frozen=True)
class Box:
    """A product of closed intervals ``[lo_i, hi_i]`` over the named coordinates.

    Attributes
    ----------
    names : tuple of str
        The coordinates, in order.
    lo, hi : tuple of float
        The bounds, ``lo_i <= hi_i``.
    depth : int
        Number of bisections from the domain's root box.
    """

    names: tuple
    lo: tuple
    hi: tuple
    depth: int = 0

    def __post_init__(self):
        if not (len(self.names) == len(self.lo) == len(self.hi)):
            raise ValueError("a box needs one (lo, hi) pair per coordinate")
        bad = [n for n, a, b in zip(self.names, self.lo, self.hi) if not a <= b]
        if bad:
            raise ValueError(f"box bounds must satisfy lo <= hi; broken for {', '.join(bad)}")

    def volume(self, root: "Box") -> float:
        """Volume relative to ``root`` (the domain's box): a fraction in [0, 1].

        Parameters
        ----------
        root : Box
            The domain's box.

        Returns
        -------
        float
        """
        v = 1.0
        for a, b, ra, rb in zip(self.lo, self.hi, root.lo, root.hi):
            if rb > ra:
                v *= (b - a) / (rb - ra)
        return v

    def mid(self) -> tuple:
        """The midpoint.

        Returns
        -------
        tuple of float
        """
        return tuple(0.5 * (a + b) for a, b in zip(self.lo, self.hi))

    def split(self, root: "Box") -> tuple:
        """Bisect along the widest side, width measured relative to ``root``.

        Parameters
        ----------
        root : Box
            The domain's box (sets the scale of each coordinate).

        Returns
        -------
        tuple of Box
            The two halves (one box, unchanged but deeper, if every side has zero width).
        """
        rel = [(b - a) / (rb - ra) if rb > ra else 0.0
               for a, b, ra, rb in zip(self.lo, self.hi, root.lo, root.hi)]
        i = max(range(len(rel)), key=rel.__getitem__) if rel else 0
        if not rel or rel[i] == 0.0:
            return (Box(self.names, self.lo, self.hi, self.depth + 1),)
        m = 0.5 * (self.lo[i] + self.hi[i])
        left = Box(self.names, self.lo, self.hi[:i] + (m,) + self.hi[i + 1:], self.depth + 1)
        right = Box(self.names, self.lo[:i] + (m,) + self.lo[i + 1:], self.hi, self.depth + 1)
        return left, right

    def as_dict(self) -> dict:
        """``{name: [lo, hi]}`` (for reports).

        Returns
        -------
        dict
        """
        return {n: [a, b] for n, a, b in zip(self.names, self.lo, self.hi)}
