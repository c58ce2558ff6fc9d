"""Fixed-time bounds from the gains: lambda_1..lambda_6, alpha, beta, sigma, the residual set and T_max.

The constants of the stability proofs of Section III and Lemma 1 for an ``n``-link arm with ``m`` task
axes (``m = 2`` for two links, ``3`` (x, y, phi) for ``n >= 3``), from the scenario's gains and its
``[bounds]`` table (:class:`fxtsym.config.BoundsSettings`, the assumptions the paper does not fix):

* ``lambda_1, lambda_2`` (s3_1111), ``lambda_3, lambda_4`` (s3_17), ``lambda_5, lambda_6`` (s3_31),
  ``n_1, n_2`` (Lemma 3), ``v_1, v_2`` (s3_19, model-based), ``alpha, beta`` (s3_38), ``sigma`` (s3_28)
  from a stated ``|w_ij| <= W_bar`` and ``|eps_i| <= eps_bar_i`` (Assumption 1), the residual set and
  ``T_max`` of (Lemma1), and the least upper bound ``T*`` of the settling time (:func:`tmax_tight`).
* ``lambda_max(M_x)`` over the workspace, which ``lambda_3, lambda_4`` need: certified by interval
  arithmetic (closed form for two links; joint-space branch and bound with python-flint for ``n >= 3``),
  or, where no bound is proven, a sampled maximum labelled ``certified = False`` (never a bound).
* The inequalities taken from the barrier (:func:`barrier_constants`): ``V1 <= c_up z1^2 g`` (Lemma 2 type,
  in ``lambda_1, lambda_2``) and ``V1 >= c_low z1^2`` (the residual set's ``|z1|`` bound), with constants
  computed for the scenario's barrier; a broken one voids every number resting on it.
* Which ``lambda`` limits ``alpha`` and ``beta``, and ``dT_max/d log g`` for every gain (:func:`sensitivity`).

Readings (the paper treats the gains as scalars; Table I gives them per axis): ``theta_1, theta_2, k_2,
k_3`` per axis (``lambda_1 = m^(1-p) min_i theta1_i``, ...); ``lambda_3, lambda_4`` use ``lambda_max(M_x)``
since ``V_2 = 1/2 z_2^T M_x z_2`` (s3_12) (the paper prints the joint-space ``lambda_max(M)``; both are
reported); (s3_25) applies Lemma 3 at ``2 q_c - 1`` (``[bounds] lemma3_exponent``); (s3_37) needs
``sigma + 1/2 ||eps_bar||^2`` (``sigma_total``). The constrained box contains ``x = 0`` where the 2-link
``J`` is singular, so the default workspace is the annulus ``r_min <= |x| <= r_max`` within the box.
"""
from __future__ import annotations

# Every public name is imported on first access (PEP 562): a campaign's worker needs the float path of the
# Lyapunov diagnostics (:mod:`fxtsym.bounds._rate_constants`), not SymPy, which the barrier's and the mass
# matrix's certification import (0.5 s, issue 20).
#: where each public name lives
_LAZY = {
    **{n: "fxtsym.bounds._barrier" for n in ("BarrierConstants", "BarrierInequality", "barrier_constants")},
    **{n: "fxtsym.bounds._certification" for n in ("MatrixBound", "describe_box", "lambda_max_cartesian",
                                                    "lambda_max_joint", "lambda_max_mx_closed_form")},
    "register_cli": "fxtsym.bounds._cli",
    **{n: "fxtsym.bounds._constants" for n in ("alpha_beta", "lambdas", "lemma3_constants", "lemma3_exponent_of",
                                                "model_based_v", "residual_set", "sigma_bound", "tmax_classical",
                                                "tmax_tight", "v_for_residual")},
    "lambda_max_nd": "fxtsym.bounds._joint_space",
    **{n: "fxtsym.bounds._report" for n in ("format_table", "table_rows", "write_report", "write_result_json")},
    "TmaxResult": "fxtsym.bounds._result", "compute": "fxtsym.bounds._result",
    "most_sensitive": "fxtsym.bounds._sensitivity", "sensitivity": "fxtsym.bounds._sensitivity",
    "compare_with_simulation": "fxtsym.bounds._simulation", "fixed_time_controllers": "fxtsym.bounds._simulation",
    **{n: "fxtsym.bounds._workspace" for n in ("base_radius_range", "radius_range", "reach", "reference_envelope",
                                                "tmax_problems", "workspace_box")},
    "BoundsSettings": "fxtsym.config", "task_origin": "fxtsym.models.task",
}

__all__ = ["BarrierConstants", "BarrierInequality", "barrier_constants", "BoundsSettings", "MatrixBound", "TmaxResult", "tmax_problems", "lemma3_constants", "lemma3_exponent_of",
           "lambdas", "alpha_beta", "model_based_v", "sigma_bound", "tmax_classical", "tmax_tight", "residual_set",
           "v_for_residual", "workspace_box", "radius_range", "base_radius_range", "reach", "task_origin",
           "lambda_max_cartesian", "lambda_max_joint", "lambda_max_mx_closed_form", "lambda_max_nd", "describe_box",
           "sensitivity", "most_sensitive", "compute", "compare_with_simulation", "fixed_time_controllers",
           "reference_envelope", "table_rows", "format_table", "write_report", "write_result_json", "register_cli"]


from fxtsym._lazy import attach  # noqa: E402

__getattr__, __dir__ = attach(__name__, _LAZY)
