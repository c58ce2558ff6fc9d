"""The NN law (s3_32) as printed, on its own: :mod:`.nn_approximation` ((s3_20) substitutes the ideal weights
into it) and :mod:`.nn_theorem` (which checks it and builds the closed loop on it) both need it, and
:mod:`.nn_theorem` also needs (s3_20); the transcription lives here so that neither imports the other
in a circle.
"""
from __future__ import annotations

from fxtsym_fxttviblf.claims._helpers import sig
from fxtsym_fxttviblf.claims._symbols import DEN, FE, K, K1, K2, K3, P, Q, WHS, Z, Z2, ZB

__all__ = ["printed_s3_32"]


def printed_s3_32(z=ZB):
    """(s3_32), i-th component; ``z`` is printed (undefined), ``z=Z2`` is the correction.

    Parameters
    ----------
    z : sympy.Symbol, optional
        What the printed ``z`` stands for (default: undefined ``z``).

    Returns
    -------
    sympy.Expr
        ``u_i``.
    """
    return (-WHS - FE - K**2 * Z / DEN - K1 * Z2
            - K2 * sig(z, 2 * P - 1) / 2**P - K3 * sig(z, 2 * Q - 1) / 2**Q)
