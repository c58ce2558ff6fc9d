"""The claims verifier: every formula of the paper checked against an independent computation.

A :class:`Claim` holds a formula *as printed* (its LaTeX, verbatim, and a SymPy
transcription, not corrected) and a check that compares it with an
independent computation. Checks take the printed object as an argument, so a
test can hand in a mutated formula and watch the claim turn to ``fail``.

The claims themselves come from plugins (the paper's is the first: one module per topic, each claim
registered by ``@fxtsym.claim`` beside its check, on the registry of :mod:`fxtsym.claims`) and from
the engine's design claims (:mod:`fxtsym.claims.design`); this package provides the machinery, and
imports no claim. Three private modules, each small enough to
read at once, and every public name re-exported here (``fxtsym.verify.X``):

* :mod:`._claim`: statuses, :class:`Claim`, :class:`Result`, :class:`Context`, :func:`run`;
* :mod:`._compare`: seeded samplers of the paper's domains, evaluation on samples, the
  comparison helpers and the planted errors (:func:`mutations`);
* :mod:`._report`: the Markdown/JSON report (:func:`write_markdown`, :func:`write_json`);
* :mod:`._certify`: certificates of the claims by :mod:`fxtsym.certify` (:func:`certify_results`).
"""
from __future__ import annotations

# ERROR_METHOD and Comparison are not in __all__ (as before the split) but stay reachable as fxtsym.verify.X
from fxtsym.verify._claim import (ERROR_METHOD, STATUSES, Claim, Context, Result, UnknownClaimError,  # noqa: F401
                                  run, select)
from fxtsym.verify._certify import certify_results
from fxtsym.verify._compare import (Comparison,  # noqa: F401
                                    compare, evaluate, ill_conditioned, inequality, lambdify, mutations,
                                    result_from_compare, sample_blf, symbolic_zero)
from fxtsym.verify._report import DESIGN_PREFIX, count_errors, write_json, write_markdown

__all__ = [
    "STATUSES", "Claim", "Result", "Context", "UnknownClaimError",
    "lambdify", "sample_blf", "compare", "inequality", "symbolic_zero", "result_from_compare",
    "evaluate", "ill_conditioned", "run", "count_errors", "write_markdown", "write_json", "mutations",
    "DESIGN_PREFIX", "select", "certify_results",
]
