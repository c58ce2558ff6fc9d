"""``[readings]``: named readings of what the paper leaves ambiguous or infeasible as printed."""
from __future__ import annotations

from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, with_field_docs

__all__ = ["Readings", "READINGS"]

#: allowed values of each :class:`Readings` field (first = default)
READINGS = {
    "kc_sign": ("abs", "literal"),
    "theta": ("pairs_per_axis", "per_axis"),
    "alpha_exponent": ("consistent", "printed"),
    "omega": ("derived", "printed"),
    "x0": ("origin_at_q0", "from_q0", "printed"),
    "model_based_known": ("all_but_F", "all"),
    "nn_gain": ("drive", "whole"),
}


@with_field_docs
@dataclass(frozen=True)
class Readings:
    """Each field names one reading; ``reports/reproduction.md`` defends the defaults."""

    kc_sign: str = "abs"
    """``"literal"``: (kc) as printed, k_c2 < 0 (|x2| <= k_c2 is then empty, though every formula
    of the design depends on k_c only through k_c^2 and k_c dk_c, so the law is the same);
    ``"abs"`` (default): ``|k_c_i(t)|``, the only reading with a non-empty constraint set."""
    theta: str = "pairs_per_axis"
    """How Table I's pairs ``theta_1 = [10, 0.01]``, ``theta_2 = [20, 0.01]`` are read:
    ``"pairs_per_axis"``: the pair printed after theta_i is (theta_1, theta_2) of axis i, so
    theta1 = (10, 20), theta2 = (0.01, 0.01); ``"per_axis"``: theta1 = (10, 0.01), theta2 = (20, 0.01)."""
    alpha_exponent: str = "consistent"
    """Denominator exponent of the fixed-time terms of (s3_9): ``"printed"`` uses
    ``(k_c^2 - eta1^2)^(p_c + 1)``; ``"consistent"`` uses ``p_c - 1`` (and ``q_c - 1``), the
    exponent for which substituting (s3_9) into (s3_8) gives (s3_10)."""
    omega: str = "derived"
    """``"derived"``: omega from the symbolic core (what (s3_6) requires); ``"printed"``: (s3_7) as printed."""
    x0: str = "origin_at_q0"
    """Where the task-space origin is. ``"origin_at_q0"`` (default): x is measured from fk(q(0)), so
    Table I's q(0) AND its x(0) = [0, 0] both hold -- the only reading consistent with both printed
    values, and the one under which the fixed-time laws run at 1 kHz; ``"from_q0"``: origin at the
    base, x(0) = fk(q(0)) = [0, 0.3] (then z1(0) = [-0.18, 0.3], u(0) ~ 3e6 N and FxT diverges
    under 1 kHz ZOH); ``"printed"``: x(0) = [0, 0] with the origin at the base, which contradicts q(0)
    and is the singular configuration q2 = pi (refused by the simulator)."""
    model_based_known: str = "all_but_F"
    """What the model-based law (s3_14) knows: ``"all_but_F"`` (M, C, G known; F unknown, as Section IV-A
    says) or ``"all"`` (F known too)."""
    nn_gain: str = "drive"
    """Where the adaptation gain ``[nn] gamma`` of (s3_22) acts (the paper prints no gain, so with
    ``gamma = 1`` both readings are the printed law): ``"drive"`` (default) on the drive term ``S z2``
    only, ``"whole"`` on the whole right-hand side of (s3_22). The traditional law of IBLF+NN /
    TVIBLF+NN is always ``Gamma_s (S z2 - sigma_s W)`` (``[nn] sigma_gamma``, ``[nn] sigma``)."""

    def __post_init__(self):
        raise_if(type_problems("readings", self))
        raise_if(self.problems())

    def problems(self) -> list:
        """Every field whose value is not one of :data:`READINGS`.

        Returns
        -------
        list of str
            Messages naming ``[readings]`` and the key.
        """
        return [f"[readings] {k} must be one of {list(v)}, got {getattr(self, k)!r}"
                for k, v in READINGS.items() if getattr(self, k) not in v]
