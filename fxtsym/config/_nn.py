"""``[nn]``: the RBF network of (RBFNN1), (s3_20)-(s3_22) (Table I "NNs")."""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, vec, with_field_docs

__all__ = ["NNConfig"]


@with_field_docs
@dataclass(frozen=True)
class NNConfig:
    """RBF network per task axis with input ``Z = [q, dq, alpha, dalpha]``."""

    nodes: int = 8
    """Hidden nodes ``l`` per axis."""
    centers: tuple = (-25.0, -15.0, -5.0, -1.0, 1.0, 5.0, 15.0, 25.0)
    """Centre ``c_j`` of node ``j``, the same in every input component (Table I ``C``)."""
    width: float = 40.0
    """Width ``B`` of every node (Table I)."""

    def __post_init__(self):
        raise_if(type_problems("nn", self))
        object.__setattr__(self, "centers", vec(self.centers))
        raise_if(self.problems())

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[nn]`` and the key.
        """
        out = []
        if not (isinstance(self.nodes, int) and not isinstance(self.nodes, bool) and self.nodes >= 1):
            out.append(f"[nn] nodes must be a positive integer, got {self.nodes!r}")
        elif len(self.centers) != self.nodes:
            out.append(f"[nn] centers has {len(self.centers)} entries, nodes = {self.nodes}")
        if any(not math.isfinite(c) for c in self.centers):
            out.append(f"[nn] centers must be finite, got {list(self.centers)}")
        if not (math.isfinite(self.width) and self.width > 0):
            out.append(f"[nn] width B must be finite and > 0, got {self.width}")
        return out
