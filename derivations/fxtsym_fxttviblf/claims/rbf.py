"""Claim of Section II-C: the Gaussian radial basis function (RBFNN1) of the neural networks."""
from __future__ import annotations

import numpy as np
import sympy as sp

from fxtsym import certificate, claim
from fxtsym.certify import Domain, Problem, coord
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


#: half-width of the certified slice: |X_j - c_j| <= RBF_REACH * B (Phi < exp(-100) beyond)
RBF_REACH = 10.0


@certificate("RBFNN1")
def certify_rbfnn1(printed):
    """(RBFNN1) for ``r = 8``: equal to the product of 1-D Gaussians (symbolic), ``Phi(C_i) = 1`` and
    ``Phi <= 1`` on the slice ``B = 1``, ``|X_j - c_j| <= RBF_REACH`` (homogeneous of degree 0 in
    ``X, C, B``: the slice covers ``|X_j - c_j| <= RBF_REACH B`` for every ``B > 0``; ``X = C + d``, so
    every centre). ``Phi > 0`` is the positivity of ``exp`` (SymPy's, no box statement): then ``Phi <= 1``
    is certified as ``log Phi <= 0``.

    Parameters
    ----------
    printed : object
        ``Phi(X)``, or a planted error in its place.

    Returns
    -------
    list of fxtsym.certify.Problem
    """
    e = sp.sympify(printed)
    d = [coord(f"d{j + 1}") for j in range(R_IN)]
    prod = sp.Mul(*[sp.exp(-(X_RBF[j] - C_RBF[j]) ** 2 / B_RBF**2) for j in range(R_IN)])
    box = tuple((dj, -RBF_REACH, RBF_REACH) for dj in d)
    # Phi(C + d) free of C: translation invariant (proven, not assumed), so the slice C = 0 is every centre
    invariant = not (e.xreplace({X_RBF[j]: C_RBF[j] + d[j] for j in range(R_IN)}).free_symbols & set(C_RBF))
    where = "every centre C_i (translation invariant)" if invariant else "centre C_i = 0 only"
    at0 = {**{X_RBF[j]: d[j] for j in range(R_IN)}, **{c: sp.Integer(0) for c in C_RBF}, B_RBF: sp.Integer(1)}
    ident = Domain("every X, C_i, B_i > 0 (symbolic); box searched otherwise: B = 1, C_i = 0, |X_j| <= "
                   f"{RBF_REACH:g}", box, subs=at0)
    slice_ = Domain(f"X, C_i real, B_i > 0; slice B_i = 1, |X_j - c_j| <= {RBF_REACH:g}, {where}", box, subs=at0)
    centre = Domain("X = C_i, every C_i, B_i > 0 (symbolic); box searched otherwise: B in [0.1, 10]",
                    ((coord("B"), 0.1, 10.0),), subs={B_RBF: coord("B")})
    cone = (*X_RBF, *C_RBF, B_RBF)
    return [Problem("Phi = prod_j exp(-(x_j - c_j)^2/B^2)", ident, e - prod, kind="eq", tol=1e-12),
            Problem("Phi(C_i) = 1", centre, e.xreplace({X_RBF[j]: C_RBF[j] for j in range(R_IN)}) - 1, kind="eq",
                    tol=1e-12),
            _at_most_one(e, slice_, cone, {dj: 0 for dj in d})]


def _at_most_one(e, dom: Domain, cone, centre) -> Problem:
    """``Phi <= 1``; where SymPy proves ``Phi > 0`` (``exp`` of a real number) as ``log Phi <= 0``, whose
    enclosure is tight (ball arithmetic widens ``exp`` of a wide ball below 0, so its sign is lost)."""
    if e.is_positive:
        lg = sp.expand_log(sp.log(e), force=False)
        if not lg.has(sp.log):
            return Problem("log Phi <= 0 (Phi > 0 by SymPy: exp of a real)", dom, lg, cone=cone, touch=(centre,))
    return Problem("Phi <= 1", dom, e - 1, cone=cone, touch=(centre,))
