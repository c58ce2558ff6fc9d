"""``[gains]``: the controller gains of (s3_9), (s3_14), (s3_22) (Table I "Controller")."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fxtsym.config._base import diag, odd_ratio, raise_if, type_problems, vec, with_field_docs

__all__ = ["Gains", "P_C_MAX", "Q_C_MAX_DEN"]

#: largest ``p_c`` accepted: beyond it the laws' powers overflow doubles at moderate errors
P_C_MAX = 100.0
#: largest denominator of ``q_c = a/b`` tried (``9999/10001`` is accepted)
Q_C_MAX_DEN = 100001


@with_field_docs
@dataclass(frozen=True)
class Gains:
    """Controller gains; vector gains are per task-space axis ``i`` (diagonal matrices store their diagonal)."""

    p_c: float = 3.0
    """Fixed-time exponent ``p_c > 1`` (Lemma 1)."""
    q_c: float = 99 / 101
    """Fixed-time exponent ``1/2 < q_c < 1``, a ratio of odd integers ``a/b`` (Table I: 99/101; Lemmas 3 and 6,
    and the laws' powers ``z^(2 q_c - 1)`` read as the real odd root); TOML may write it ``"99/101"``."""
    theta1: tuple = (10.0, 20.0)
    """``theta_1`` of (s3_9) per axis (reading ``theta='pairs_per_axis'`` of Table I's pairs)."""
    theta2: tuple = (0.01, 0.01)
    """``theta_2`` of (s3_9) per axis."""
    kappa1: tuple = (5.0, 22.0)
    """``kappa_1`` of (s3_9) per axis (Table I: [5, 22])."""
    k1: tuple = (5.0, 22.0)
    """Diagonal of ``k_1`` in (s3_14); ``k_1 - I/2`` must be positive definite (s3_36)."""
    k2: tuple = (100.0, 2000.0)
    """Diagonal of ``k_2`` in (s3_14) (fixed-time, exponent ``2 p_c - 1``)."""
    k3: tuple = (200.0, 3000.0)
    """Diagonal of ``k_3`` in (s3_14) (fixed-time, exponent ``2 q_c - 1``)."""
    k4: float = 0.001
    """``k_4`` of the NN law (s3_22)."""
    k5: float = 0.001
    """``k_5`` of the NN law (s3_22)."""

    def __post_init__(self):
        raise_if(type_problems("gains", self, matrices=('k1', 'k2', 'k3')))
        for f in ("theta1", "theta2", "kappa1"):
            object.__setattr__(self, f, vec(getattr(self, f)))
        matrix = []
        for f in ("k1", "k2", "k3"):
            a = np.asarray(getattr(self, f), dtype=float)
            if a.ndim == 2:
                matrix += _matrix_problems(f, a)
            object.__setattr__(self, f, diag(a) if a.ndim == 2 and a.shape[0] == a.shape[1] else vec(a))
        raise_if(matrix + self.problems())

    @property
    def n(self) -> int:
        """Task-space dimension implied by the per-axis gains."""
        return len(self.kappa1)

    def problems(self, *, require_odd_ratio: bool = True) -> list:
        """Every violated condition of this table.

        Parameters
        ----------
        require_odd_ratio : bool
            Require ``q_c`` to be a ratio of odd integers (Lemmas 3 and 6, and the laws' signed powers;
            default). ``False`` only for a diagnosis of a ``q_c`` that no law runs with.

        Returns
        -------
        list of str
            Messages naming ``[gains]`` and the key.
        """
        out = []
        if not (math.isfinite(self.p_c) and self.p_c > 1):
            out.append(f"[gains] p_c must be > 1 (Lemma 1), got {self.p_c}")
        elif self.p_c > P_C_MAX:
            out.append(f"[gains] p_c must be <= {P_C_MAX:g}: the laws' |z|^(2 p_c - 1) overflows a double above "
                       f"|z| = {2 ** (1024 / (2 * P_C_MAX - 1)):.3g} already, got {self.p_c:g}")
        if not (0 < self.q_c < 1):
            out.append(f"[gains] q_c must be in (0, 1) (Lemma 1), got {self.q_c}")
        elif not self.q_c > 0.5:
            out.append(f"[gains] q_c must be > 1/2: the laws use sig(z)^(2 q_c - 1) with 2 q_c - 1 > 0 "
                       f"((s3_9), (s3_14)), got {self.q_c}")
        elif require_odd_ratio and odd_ratio(self.q_c, max_den=Q_C_MAX_DEN) is None:
            out.append(f"[gains] q_c must be a ratio of odd integers a/b with b <= {Q_C_MAX_DEN} (Lemmas 3, 6; "
                       f"the laws' z^(2 q_c - 1) as a real odd root), got {self.q_c!r}; e.g. \"99/101\"")
        n = len(self.kappa1)
        for name in ("theta1", "theta2", "kappa1", "k1", "k2", "k3"):
            v = getattr(self, name)
            if len(v) != n:
                out.append(f"[gains] {name} has {len(v)} entries, kappa1 has {n} (one per axis)")
            if any(not (math.isfinite(x) and x > 0) for x in v):
                out.append(f"[gains] {name} must be positive (definite), got {list(v)}")
        if any(not x - 0.5 > 0 for x in self.k1):
            out.append(f"[gains] k1 - I/2 must be positive definite (s3_36), got k1 = diag{list(self.k1)}")
        for name in ("k4", "k5"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                out.append(f"[gains] {name} must be > 0, got {v}")
        return out


def _matrix_problems(name: str, a: np.ndarray) -> list:
    """A gain given as a matrix: square, symmetric, diagonal (the laws act per axis), definite."""
    if a.shape[0] != a.shape[1]:
        return [f"[gains] {name} must be a square matrix, got shape {list(a.shape)}"]
    out = []
    if np.any(a != np.diag(np.diag(a))):
        out.append(f"[gains] {name} must be a diagonal matrix (the laws (s3_14), (s3_32) act per axis), "
                   f"got {a.tolist()}")
    if np.allclose(a, a.T):
        shift = 0.5 if name == "k1" else 0.0
        ev = np.linalg.eigvalsh(a - shift * np.eye(a.shape[0]))
        if ev.min() <= 0:
            what = "k1 - I/2 must be positive definite (s3_36)" if shift else f"{name} must be positive definite"
            out.append(f"[gains] {what}, got {name} = {a.tolist()} (eigenvalues: {[round(float(e), 6) for e in ev]})")
    return out
