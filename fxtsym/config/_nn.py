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
    gamma: float = 1.0
    """Adaptation gain ``Gamma`` of the fixed-time weight law (s3_22) (FxTTVIBLF+NN). The paper prints
    none: 1.0 is the law as printed. Where it multiplies is the reading ``[readings] nn_gain``:
    ``"drive"`` ``dW_i = Gamma S z2_i - k4 sig(W_i)^(2p-1) - k5 sig(W_i)^(2q-1)``, ``"whole"``
    ``dW_i = Gamma (S z2_i - k4 ... - k5 ...)``."""
    sigma_gamma: float = 1.0
    """Adaptation gain ``Gamma_s`` of the traditional law of IBLF+NN / TVIBLF+NN, the standard
    sigma-modification ``dW_i = Gamma_s (S z2_i - sigma_s W_i)`` ([RN103]). The paper names the law
    but prints neither ``Gamma_s`` nor ``sigma_s``; 1.0 with ``sigma = k4`` is this project's earlier
    ``S z2 - k4 W``."""
    sigma: float | None = None
    """``sigma_s`` of the traditional law (above); unset (default): ``[gains] k4`` (what this project
    used before, reusing (s3_22)'s ``k4``; the paper prints no sigma for this law)."""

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
        for k in ("gamma", "sigma_gamma"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                out.append(f"[nn] {k} must be finite and > 0 (an adaptation gain), got {v}")
        if self.sigma is not None and not (math.isfinite(self.sigma) and self.sigma >= 0):
            out.append(f"[nn] sigma must be finite and >= 0 (the sigma-modification's leakage), got {self.sigma}")
        return out

    def sigma_of(self, k4: float) -> float:
        """``sigma_s`` of the traditional law: :attr:`sigma`, or ``k4`` where it is unset.

        Parameters
        ----------
        k4 : float
            ``[gains] k4``.

        Returns
        -------
        float
        """
        return float(k4) if self.sigma is None else float(self.sigma)
