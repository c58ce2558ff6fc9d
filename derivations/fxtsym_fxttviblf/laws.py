"""The paper's six controllers (Section IV, Table II), registered as laws.

Two law functions over the engine's building blocks (:class:`fxtsym.LawBlocks`), each registered three
times with the flags that make IBLF, TVIBLF and FxTTVIBLF (Remark 4: TVIBLF is FxTTVIBLF without the
fixed-time terms; IBLF is TVIBLF with the constant bound ``min_t |k_c(t)|``):

* model-based (s3_14): ``u = G_x + M_x dalpha + C_x alpha - f_e - g z1 - k1 z2 [- fixed-time terms]``,
  ``F_x`` added only for reading ``model_based_known = "all"``;
* NN (s3_32): ``u = -W^T S(Z) - f_e - g z1 - k1 z2 [- fixed-time terms]``, weights by (s3_22) + Remark 3
  (fixed-time) or the sigma-modification ``Gamma_s (S z2 - sigma_s W)`` (the traditional law).

Table II's RMSE per axis is each law's published value; the printed ``2.73.59e-2`` is read as 2.73e-2.
"""
from __future__ import annotations

import fxtsym

#: the scenario paths a model-based law never reads (it has no network, so neither its gains k4, k5)
MODEL_INERT = ("nn.nodes", "nn.centers", "nn.width", "nn.gamma", "nn.sigma_gamma", "nn.sigma", "readings.nn_gain",
               "gains.k4", "gains.k5")
#: what a law without the fixed-time terms never reads (Remark 4: theta_1 = theta_2 = k_2 = k_3 = 0)
FIXED_TIME_GAINS = ("gains.theta1", "gains.theta2", "gains.k2", "gains.k3")


def model_based(b: fxtsym.LawBlocks) -> fxtsym.LawTerms:
    """(s3_14) with the model terms the scenario's reading knows.

    Parameters
    ----------
    b : fxtsym.LawBlocks

    Returns
    -------
    fxtsym.LawTerms
    """
    u = b.model_compensation(known="all_but_F") + b.feedback()
    if b.scenario.readings.model_based_known == "all":
        u = u + b.task.Fx
    return fxtsym.LawTerms(u=u)


def neural(b: fxtsym.LawBlocks) -> fxtsym.LawTerms:
    """(s3_32) with the RBF network (s3_20) and its adaptive law ((s3_22) or the sigma-modification).

    Parameters
    ----------
    b : fxtsym.LawBlocks

    Returns
    -------
    fxtsym.LawTerms
    """
    S = b.rbf_features()
    return fxtsym.LawTerms(u=-b.nn_output(S) + b.feedback(), dW=b.adaptive_law(S))


def _nn_inert(fixed_time: bool):
    def inert(scenario):
        return nn_inert_for(scenario, fixed_time=fixed_time)

    return inert


def nn_inert_for(scenario, *, fixed_time: bool) -> tuple:
    """What an NN law never reads: ``model_based_known`` (it adds no ``F_x``) and the other adaptive law's gains
    (``[controller] nn_law``; ``auto``: the fixed-time law (s3_22) for a fixed-time law, else the traditional one).

    Parameters
    ----------
    scenario : fxtsym.Scenario or None
    fixed_time : bool

    Returns
    -------
    tuple of str
    """
    law = "auto" if scenario is None else scenario.controller.nn_law
    law = law if law != "auto" else ("fixed_time" if fixed_time else "sigma")
    return (("readings.model_based_known",) + (("nn.gamma", "readings.nn_gain", "gains.k5") if law == "sigma"
                                                else ("nn.sigma_gamma", "nn.sigma"))
            + (() if fixed_time else FIXED_TIME_GAINS))


for _name, _title, _kind, _fxt, _tv, _rmse, _desc in (
    ("iblf", "IBLF", "model", False, False, (3.74e-2, 4.68e-2),
     "model-based IBLF backstepping (s3_14) with a constant bound"),
    ("tviblf", "TVIBLF", "model", False, True, (3.73e-2, 4.69e-2),
     "model-based TVIBLF backstepping (s3_14), Remark 4"),
    ("fxt", "FxTTVIBLF", "model", True, True, (3.2e-3, 8.63e-4),
     "model-based fixed-time TVIBLF (s3_9), (s3_14)"),
    ("iblf-nn", "IBLF+NN", "nn", False, False, (2.56e-2, 2.73e-2),
     "IBLF with the RBF network (s3_32) and the traditional law S z2 - k4 W"),
    ("tviblf-nn", "TVIBLF+NN", "nn", False, True, (2.56e-2, 2.74e-2),
     "TVIBLF with the RBF network (s3_32) and the traditional law S z2 - k4 W"),
    ("fxt-nn", "FxTTVIBLF+NN", "nn", True, True, (6.10e-4, 7.71e-4),
     "fixed-time TVIBLF with the RBF network (s3_32) and the fixed-time law (s3_22)"),
):
    fxtsym.law(_name, title=_title, kind=_kind, fixed_time=_fxt, time_varying=_tv, published_rmse=_rmse,
               description=_desc, bound=True,
               inert=(MODEL_INERT + (() if _fxt else FIXED_TIME_GAINS)) if _kind == "model" else _nn_inert(_fxt))(
        model_based if _kind == "model" else neural)
