"""An fxtsym plugin to copy: one law, one claim with its certificate domain, one barrier.

Load it with ``--plugin examples/plugins/fxt_smc.py`` on any command, or name it in a scenario or campaign
file (``[plugins] modules = ["fxt_smc.py"]``, relative to that file). Everything here uses the public API
only (``fxtsym.*``); the paper's own plugin (``fxtsym_fxttviblf``) is written the same way.

* **law** ``fxt-smc``: the model-based fixed-time law (s3_14) plus a smoothed sliding-mode term
  ``-K_S z2/sqrt(z2^2 + W_S^2)`` on the velocity error, which adds robustness to the unmodelled ``F_x``.
* **claim** ``fxt_smc.dissipation``: the term only removes energy, ``z2 * z2/sqrt(z2^2 + W_S^2) >= 0``
  (so the added term enters dV2/dt as ``-K_S z2^T sat(z2) <= 0`` and Theorem 1's inequality (s3_18) keeps
  holding: the law may keep the paper's fixed-time bound); sampled, and certified by arb on a box.
* **barrier** ``smc-log``: the log-BLF written in the state, as a Bregman divergence so that it vanishes at
  the moving reference (``examples/barriers/log_blf.toml`` explains the form), selected in a scenario by
  ``[barrier] name = "smc-log"``.
"""
import numpy as np
import sympy as sp

import fxtsym

#: sliding-mode gain [N] and boundary-layer width [m/s]: constants of the law (change one, the caches see it)
K_S = 2.0
W_S = 0.05


# bound=True: Theorem 1's bound still holds with the extra term, which the claim below shows is dissipative
@fxtsym.law("fxt-smc", title="FxTTVIBLF+SMC", kind="model", fixed_time=True, time_varying=True, bound=True,
            description="model-based fixed-time TVIBLF (s3_14) plus a smoothed sliding-mode term on z2")
def fxt_smc(b: fxtsym.LawBlocks) -> fxtsym.LawTerms:
    """(s3_14) plus ``-K_S sat(z2)``.

    Parameters
    ----------
    b : fxtsym.LawBlocks

    Returns
    -------
    fxtsym.LawTerms
    """
    return fxtsym.LawTerms(u=b.model_compensation() + b.feedback() - K_S * b.smooth_sign(b.z2, W_S))


Z2 = sp.Symbol("z2", real=True)


def printed_dissipation():
    """``z2 sat(z2)``: the power the sliding-mode term takes out (per ``K_S``).

    Returns
    -------
    sympy.Expr
    """
    return Z2 * Z2 / sp.sqrt(Z2**2 + sp.Float(W_S) ** 2)


@fxtsym.claim("fxt_smc.dissipation", section="plugin fxt_smc", summary="the sliding-mode term is dissipative",
              printed=printed_dissipation, latex=r"z_2^\top \frac{z_2}{\sqrt{z_2^2 + w^2}} \ge 0")
def check_dissipation(printed, ctx: fxtsym.Context) -> fxtsym.Result:
    """``z2 sat(z2) >= 0`` on samples spanning eight decades, and 0 at ``z2 = 0``.

    Parameters
    ----------
    printed : sympy.Expr
        The claim's expression (or a planted error in its place).
    ctx : fxtsym.Context

    Returns
    -------
    fxtsym.Result
    """
    z = np.concatenate([[0.0], ctx.rng.choice([-1, 1], ctx.samples) * 10 ** ctx.rng.uniform(-6, 2, ctx.samples)])
    f = fxtsym.lambdify([Z2], printed)
    val = np.asarray(f(z), dtype=float) * np.ones_like(z)
    c = fxtsym.inequality(-val, np.zeros_like(z), {"z2": z})
    return fxtsym.result_from_compare(c, f"sampled {z.size} (|z2| in 1e-6..1e2)", rtol=1e-12)


@fxtsym.certificate("fxt_smc.dissipation")
def certify_dissipation(printed):
    """``-z2 sat(z2) <= 0`` on ``|z2| <= 10`` m/s.

    Parameters
    ----------
    printed : sympy.Expr

    Returns
    -------
    fxtsym.Problem
    """
    z = fxtsym.coord("z2")
    dom = fxtsym.Domain("|z2| <= 10 m/s", ((z, -10.0, 10.0),), subs={Z2: z})
    return fxtsym.Problem("z2 sat(z2) >= 0", dom, -printed, touch=({z: 0},))


fxtsym.register_barrier(
    "smc-log", V="log((k_c**2 - x_r**2)/(k_c**2 - eta1**2))/2 - x_r*z1/(k_c**2 - x_r**2)",
    description="log-BLF in the state, minus its value and slope at x_r (V1(0) = 0, V1 -> inf at |eta1| = k_c)")
