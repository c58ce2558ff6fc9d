"""Claims of the unknown dynamics and its network: D(Z) (s3_20) collects the model terms of (s3_14), and
its rows (s3_21) are W_i^T S_i + eps_i.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import _conditional, _equal_result, _ev, _identity, _signed, not_applicable
from fxtsym_fxttviblf.claims._nn_law import printed_s3_32
from fxtsym_fxttviblf.claims._symbols import CA, EPS, FX, GX, MDA, WHS, Z2
from fxtsym_fxttviblf.claims.backstepping_v2 import printed_s3_14


def printed_s3_20():
    """(s3_20), D_i (the i-th component).

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    return -GX - FX - MDA - CA


@claim("s3_20", section="III", summary="D collects the model terms of (s3_14)",
       printed=printed_s3_20,
       latex=r"D\left( Z \right) =-G_x-F_x-M_x\dot{\alpha}-C_x\alpha={W}^TS\left( Z \right) +\epsilon")
def check_s3_20(printed, ctx: Context) -> Result:
    """D of (s3_20): (s3_32) with ideal weights (W^ = W, W^T S = D - eps) must be (s3_14)'s u plus eps.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    u32 = printed_s3_32(Z2).subs(WHS, printed - EPS)
    return _identity(u32, printed_s3_14() + EPS, ctx,
                     method="(s3_32) with z := z2, W^ = W and W^T S = D - eps vs (s3_14) + eps",
                     note="the NN law with ideal weights is the model-based law plus the approximation error eps; "
                          "hence V2dot gets + z2^T eps (see s3_33)")


def printed_s3_21(l: int = 3):
    """(s3_21) D_i = W_i^T S_i + eps_i for ``l`` nodes.

    Parameters
    ----------
    l : int, optional
        Nodes of the network.

    Returns
    -------
    sympy.Expr
        ``D_i``.
    """
    w = sp.symbols(f"w_1:{l + 1}", real=True)
    s = sp.symbols(f"s_1:{l + 1}", positive=True)
    return sum(wi * si for wi, si in zip(w, s)) + EPS


@claim("s3_21", section="III", summary="rows of (s3_20)",
       printed=printed_s3_21,
       latex=r"D_i\left( Z_i \right) ={W_i}^TS_i\left( Z_i \right) +\epsilon _i")
def check_s3_21(printed, ctx: Context) -> Result:
    """(s3_21) as the rows of (s3_20)'s W^T S, with W as defined in the text vs W = blockdiag(W_i).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    rng = ctx.rng
    nn, l = 2, 3
    size = min(ctx.samples, 20000)
    Wi, Si, eps = _signed(rng, -2, 2, (size, nn, l)), rng.uniform(0, 1, (size, nn, l)), _signed(rng, -3, 0, (size, nn))
    S = Si.reshape(size, nn * l)
    rows = np.zeros((size, nn, nn * l))  # W = diag[W_1^T, ..., W_n^T] in R^{n x nl}, as printed
    cols = np.zeros((size, nn * l, nn))  # W = blockdiag(W_1, ..., W_n) in R^{nl x n}
    for i in range(nn):
        rows[:, i, i * l:(i + 1) * l] = Wi[:, i]
        cols[:, i * l:(i + 1) * l, i] = Wi[:, i]
    per_axis = np.stack([_ev(printed, {**{f"w_{j + 1}": Wi[:, i, j] for j in range(l)},
                                       **{f"s_{j + 1}": Si[:, i, j] for j in range(l)}, "eps": eps[:, i]})
                         for i in range(nn)], axis=1)
    s = {"sample": np.arange(size, dtype=float)}
    compact = np.einsum("nki,nk->ni", cols, S) + eps
    under = _equal_result(per_axis.reshape(-1), compact.reshape(-1), {"entry": np.arange(2 * size, dtype=float)},
                          method=f"(s3_21) vs rows of W^T S + eps, W = blockdiag(W_i) in R^(nl x n); {size} samples")
    try:
        np.matmul(rows.transpose(0, 2, 1), S[:, :, None])
        without = _equal_result(per_axis.reshape(-1), np.full(2 * size, np.nan), s, method="as printed")
    except ValueError as exc:
        without = Result("fail", "W^T S with W = diag[W_1^T, ..., W_n^T] in R^(n x nl) as printed", None, None,
                         {"n": nn, "l": l}, note=f"W^T S is undefined: ({nn * l} x {nn})(({nn * l}) x 1): {exc}; "
                                                 "W S would be the vector of W_i^T S_i")
    del s
    return _conditional(under, without, condition="W read as blockdiag(W_1, ..., W_n) in R^(nl x n) "
                                                  "(as printed, W in R^(n x nl) and W^T S does not exist)")


not_applicable("a definition (the rows of (s3_20)); its condition is a matrix-shape question (W^T S exists for "
               "W = blockdiag(W_i) in R^(nl x n), not for W in R^(n x nl) as printed): no inequality or identity "
               "over a box", "s3_21")
