"""``[controller]``: options of the control laws that the paper does not fix."""
from __future__ import annotations

import math
from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, with_field_docs

__all__ = ["ControllerSettings", "NN_LAWS", "REG_SCOPES"]

#: allowed ``nn_law`` values (``"auto"`` first)
NN_LAWS = ("auto", "fixed_time", "sigma")
#: allowed ``reg_scope`` values
REG_SCOPES = ("alpha", "all")


@with_field_docs
@dataclass(frozen=True)
class ControllerSettings:
    """Numerical choices of the laws (s3_9), (s3_14), (s3_22), (s3_32), validated up front."""

    eps: float = 1e-4
    """Regularisation length of ``sig(z)^(2 q_c - 1)`` where it is differentiated [m]; 0 = exact law
    (the paper is silent; ``fxtsym reproduce`` measures the effect)."""
    reg_scope: str = "alpha"
    """``"alpha"``: regularise only inside ``alpha`` (the differentiated power);
    ``"all"``: also the ``2 q_c - 1`` powers of ``u`` (s3_14)/(s3_32) and of the NN law (s3_22)."""
    iblf_bound: object = "min"
    """IBLF constant bound: ``"min"`` = ``min_t |k_c_i(t)| = |offset_i| - amp_i``, or one value per axis [m]."""
    nn_law: str = "auto"
    """``"auto"``: (s3_22) fixed-time law for fxt-nn, the traditional sigma-modification
    ``Gamma_s (S z2 - sigma_s W)`` (``[nn] sigma_gamma``, ``[nn] sigma``) for iblf-nn/tviblf-nn;
    or force ``"fixed_time"`` / ``"sigma"`` for every NN controller."""
    blf_order: int = 8
    """Taylor terms of the TVIBLF core's near-zero branch (see :func:`fxtsym.blf.tviblf_sx`)."""
    blf_tau: float = 0.01
    """Taylor-branch radius of the TVIBLF core (fraction of ``k_c - |x_r|``). With ``blf_order = 8``
    V, rho, omega and their first partials agree with the core's default (order 16, tau 0.05) to
    ~1e-12 relative (measured in tests) at half the operation count."""

    def __post_init__(self):
        raise_if(type_problems("controller", self))
        if isinstance(self.iblf_bound, list):
            object.__setattr__(self, "iblf_bound", tuple(self.iblf_bound))
        raise_if(self.problems())

    def problems(self) -> list:
        """Every violated condition of this table.

        Returns
        -------
        list of str
            Messages naming ``[controller]`` and the key.
        """
        out = []
        if not (isinstance(self.eps, (int, float)) and math.isfinite(self.eps) and self.eps >= 0):
            out.append(f"[controller] eps must be >= 0 (0 = unregularised), got {self.eps}")
        if self.reg_scope not in REG_SCOPES:
            out.append(f"[controller] reg_scope must be 'alpha' or 'all', got {self.reg_scope!r}")
        if self.nn_law not in NN_LAWS:
            out.append(f"[controller] nn_law must be one of {list(NN_LAWS)}, got {self.nn_law!r}")
        if not (isinstance(self.blf_order, int) and not isinstance(self.blf_order, bool)
                and 2 <= self.blf_order <= 32):
            out.append(f"[controller] blf_order must be an integer in [2, 32] (Taylor terms of the core), "
                       f"got {self.blf_order!r}")
        if not (isinstance(self.blf_tau, (int, float)) and 0 < self.blf_tau <= 0.5):
            out.append(f"[controller] blf_tau must be in (0, 0.5], got {self.blf_tau}")
        if isinstance(self.iblf_bound, str) and self.iblf_bound != "min":
            out.append(f"[controller] iblf_bound must be 'min' or one positive bound per axis, got {self.iblf_bound!r}")
        elif self.iblf_bound != "min":
            try:
                kb = tuple(float(v) for v in self.iblf_bound)
            except (TypeError, ValueError):
                out.append(f"[controller] iblf_bound must be 'min' or one positive bound per axis, "
                           f"got {self.iblf_bound!r}")
            else:
                if any(not (math.isfinite(v) and v > 0) for v in kb):
                    out.append(f"[controller] iblf_bound must be 'min' or positive bounds, got {list(kb)}")
        return out
