"""Printed forms of the paper that the control laws can also run (readings ``*="printed"``).

The single transcription of each such formula: the paper's claims (the ``claims`` package of its
plugin) check these expressions, the laws evaluate them, so the two cannot drift apart. Symbols are those of the symbolic core (:mod:`fxtsym.blf`).
"""
from __future__ import annotations

import sympy as sp

from fxtsym.blf import K_C as K
from fxtsym.blf import X_R as XR
from fxtsym.blf import Z1 as Z

__all__ = ["printed_omega"]


def printed_omega() -> sp.Expr:
    """(s3_7) as printed (it fails verification; see ``reports/derivations.md``).

    Returns
    -------
    sympy.Expr
        ``omega_i`` in ``z1``, ``x_r``, ``k_c`` with ``eta1 = z1 + x_r``.
    """
    eta = Z + XR
    return (-XR * K / (K**2 - eta**2) + K / Z * sp.log((K**2 - eta**2) / (K**2 - XR**2))
            + XR / (2 * Z) * sp.log((K**2 - XR**2) / (K**2 - eta**2)))
