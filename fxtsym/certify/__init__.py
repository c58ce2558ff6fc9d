"""Certified claims: interval branch and bound in arb ball arithmetic (python-flint).

Where :mod:`fxtsym.verify` samples a claim (a ``pass`` means "no counterexample found"), this package
proves it on a stated bounded domain, or finds a counterexample confirmed in ball arithmetic:

* :mod:`._box`: boxes and their bisection;
* :mod:`._arb`: SymPy expressions evaluated rigorously on arb balls (and acb, for Cauchy bounds);
* :mod:`._domains`: :class:`Domain`, :class:`Problem` (what is certified where), the TVIBLF domain;
* :mod:`._taylor`: the Taylor branch of a removable singularity, remainder bounded;
* :mod:`._bnb`: branch and bound (:func:`prove`), natural, mean-value and Taylor enclosures;
* :mod:`._certificate`: a claim's certificate (:func:`certify_claim`), the statuses and their JSON.
"""
from __future__ import annotations

from fxtsym.certify._arb import Unsupported, compile_acb, compile_arb, ival
from fxtsym.certify._box import Box
from fxtsym.certify._domains import KINDS, Domain, Problem, Singular, blf_domain, coord
from fxtsym.certify._bnb import Outcome, prove
from fxtsym.certify._taylor import NotRemovable, TaylorBranch
from fxtsym.certify._certificate import (CERT_STATUSES, NotApplicable, certify_claim, confirm_point,
                                         homogeneity_degree, symbolic_zero_on)

__all__ = ["Unsupported", "compile_arb", "compile_acb", "ival", "Box", "KINDS", "Domain", "Problem",
           "Singular", "blf_domain", "coord", "Outcome", "prove", "NotRemovable", "TaylorBranch",
           "CERT_STATUSES", "NotApplicable", "certify_claim", "confirm_point", "homogeneity_degree",
           "symbolic_zero_on"]
