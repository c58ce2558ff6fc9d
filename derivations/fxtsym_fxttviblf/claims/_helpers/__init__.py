"""Helpers shared by the claim modules, imported from here: ``from fxtsym_fxttviblf.claims._helpers import ...``.

Private modules, by what they serve: :mod:`._numerics` (tolerances, evaluation of SymPy
expressions on samples), :mod:`._sampling` (seeded samplers of the paper's domains, the result
builders that every check ends with) and :mod:`._arm` (the planar arm shared by Sections II
and IV: samples, matrix evaluation, the Euler-Lagrange torque, residual results); :mod:`._registration`
(:func:`not_applicable`, over the public :func:`fxtsym.certificate`). :mod:`._certify` (the certification
domains' building blocks) is imported where a spec needs it.
"""
from __future__ import annotations

from fxtsym_fxttviblf.claims._helpers._arm import (  # noqa: F401
    RTOL_MODEL, _arm_functions, _compile_matrix, _public, _rel_residual, arm_samples, euler_lagrange_tau, eval_matrix, eval_matrix_args, mx_spd, residual_result, skew_residual, transpose)
from fxtsym_fxttviblf.claims._helpers._numerics import (  # noqa: F401
    INEQ_RTOL, ITOL, RPow, RTOL_DESIGN, TIGHT, _deriv, _ev, _evaluate, _numeric_nonzero, _sampled_equal, _sym_zero, _terms_scale, _to_rpow, _trig_zero_cached, gauss_legendre_integral, lambdify_real, lemma3_n1, lemma3_n2, rpow, sig, trig_zero)
from fxtsym_fxttviblf.claims._helpers._registration import not_applicable  # noqa: F401
from fxtsym_fxttviblf.claims._helpers._sampling import (  # noqa: F401
    _PARTS2, _PARTS3, _axis_samples, _blf_axes, _combo_check, _combo_samples, _concat, _conditional, _equal_result, _exponents, _first_failure, _identity, _ineq_result, _lemma4_groups, _loguni, _random_values, _signed, _t_grid)
