"""``[sim]``: duration, sampling and the initial state of a closed-loop run."""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, vec, with_field_docs

__all__ = ["SimSettings", "MAX_SAMPLES", "CONTROL_MODES"]

#: allowed ``[sim] control`` values (first = default)
CONTROL_MODES = ("zoh", "continuous")

#: most samples of one run: 1e8 samples of a 2-link state are ~10 GB of trajectory
MAX_SAMPLES = 1e8


@with_field_docs
@dataclass(frozen=True)
class SimSettings:
    """Simulation settings (Table I "initial values")."""

    t_final: float = 60.0
    """Duration [s]."""
    dt: float = 1e-3
    """Control sample time [s] (1 kHz); the paper does not state it. The ZOH period under
    ``control = "zoh"``, the logging period under ``"continuous"``."""
    control: str = "zoh"
    """Control sampling, which the paper does not state: ``"zoh"`` (default) sampled data, the torque held
    over each ``dt`` and the weights advanced by ``dt dW_k``; ``"continuous"``: the law is part of the
    ODE (see :mod:`fxtsym.sim`). ``fxtsym.simulate(control=...)`` overrides it."""
    q0: tuple = (0.5236, 2.0944)
    """Initial joint angles [rad] (Table I), one per joint."""
    dq0: tuple = (0.0, 0.0)
    """Initial joint rates [rad/s], one per joint."""

    def __post_init__(self):
        raise_if(type_problems("sim", self))
        object.__setattr__(self, "q0", vec(self.q0))
        object.__setattr__(self, "dq0", vec(self.dq0))
        raise_if(self.problems())

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[sim]`` and the key.
        """
        out = []
        if not (math.isfinite(self.t_final) and self.t_final > 0):
            out.append(f"[sim] t_final must be finite and > 0, got {self.t_final}")
        if not (math.isfinite(self.dt) and 0 < self.dt <= self.t_final):
            out.append(f"[sim] dt must be in (0, t_final], got {self.dt}")
        elif math.isfinite(self.t_final) and self.t_final / self.dt > MAX_SAMPLES:
            out.append(f"[sim] t_final / dt = {self.t_final / self.dt:.3g} samples: more than {MAX_SAMPLES:.0e} "
                       "(a bound on the work and memory of one run)")
        if self.control not in CONTROL_MODES:
            out.append(f"[sim] control must be one of {list(CONTROL_MODES)}, got {self.control!r}")
        for f in ("q0", "dq0"):
            if any(not math.isfinite(x) for x in getattr(self, f)):
                out.append(f"[sim] {f} must be finite, got {list(getattr(self, f))}")
        return out
