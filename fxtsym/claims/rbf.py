"""Claim of Section II-C: the Gaussian radial basis function (RBFNN1) of the neural networks."""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym.claims._registry import claim
from fxtsym.verify import Context, Result, compare, lambdify, result_from_compare


R_IN = 8  # Section IV: Z has 4n = 8 entries
X_RBF = sp.Matrix(sp.symbols(f"X1:{R_IN + 1}", real=True))
C_RBF = sp.Matrix(sp.symbols(f"c1:{R_IN + 1}", real=True))
B_RBF = sp.Symbol("B", positive=True)


def printed_rbf():
    """(RBFNN1) for ``r = 8`` inputs.

    Returns
    -------
    sympy.Expr
        The formula as printed (uncorrected).
    """
    d = X_RBF - C_RBF
    return sp.exp(-(d.T * d)[0, 0] / B_RBF**2)


@claim("RBFNN1", section="II-C", summary="Gaussian RBF",
       printed=printed_rbf,
       latex=r"\varPhi_i\left( X \right) =\exp \left( \frac{-\left( X-C_i \right) ^T\left( X-C_i \right)}{B_{i}^{2}} \right) , i=1,2,...,l")
def check_rbfnn1(printed, ctx: Context) -> Result:
    """(RBFNN1) against the product of 1-D Gaussians, range ``(0, 1]`` and ``Phi(C) = 1``.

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
    n, rng = ctx.samples, ctx.rng
    X = rng.normal(0, 20, (R_IN, n))
    Cc = rng.choice([-25, -15, -5, -1, 1, 5, 15, 25], (1, n)) * np.ones((R_IN, 1)) + rng.normal(0, 1, (R_IN, n))
    B = 10 ** rng.uniform(0, 2, n)
    X[:, : n // 10] = Cc[:, : n // 10]  # at the centre
    f = lambdify([*X_RBF, *C_RBF, B_RBF], printed)
    a = f(*X, *Cc, B)
    ref = np.prod(np.exp(-((X - Cc) ** 2) / B**2), axis=0)
    c = compare(a, ref, {"B": B}, scale=1e-300)
    ok_range = bool(np.all((a > 0) | (ref == 0)) and np.all(a <= 1 + 1e-15))
    centre = float(np.max(np.abs(a[: n // 10] - 1)))
    r = result_from_compare(c, f"vs prod_j exp(-(x_j - c_j)^2/B^2); {n} samples (r = 8)", rtol=1e-12,
                            note=f"range (0, 1]: {ok_range}; |Phi(C_i) - 1| <= {centre:.1g}")
    if r.status == "pass" and (not ok_range or centre > 1e-15):
        r.status = "fail"
    return r
