"""Registration shorthand of the paper's claims, over the public API (:func:`fxtsym.certificate`,
:class:`fxtsym.NotApplicable`) like any plugin's."""
from __future__ import annotations

import fxtsym

__all__ = ["not_applicable"]


def not_applicable(reason: str, *claim_ids: str) -> None:
    """Register claims on which interval branch and bound does not apply, with the reason.

    Parameters
    ----------
    reason : str
        Why (a transcription, an ODE or quadrature statement, a simulation, ...).
    *claim_ids : str
        The claims.
    """
    for cid in claim_ids:
        fxtsym.certificate(cid)(lambda printed, _r=reason: fxtsym.NotApplicable(_r))
