"""Design claims: what the *scenario's* own design must satisfy, checked on it.

The plugins' claims (the paper's: its plugin's ``claims`` package, on the registry of :mod:`fxtsym.claims`)
check printed formulas; these, the engine's own, check the design a scenario file describes -- the
paper's, or a user's n-link arm, ``[barrier] integrand`` and symmetric or asymmetric ``[constraints]`` --
against independent computations, each pass/fail with a counterexample like every claim. They are registered by ``@design_claim`` (a sibling of ``@claim``
on its own registry), have ids ``design.<topic>.<what>`` and take the scenario from
``ctx.scenario`` (:class:`fxtsym.verify.Context`; ``None`` = the paper's). Their ``printed`` object
is a :class:`~fxtsym.claims.design._common.Subject` built from the scenario when the claim runs;
a test hands in a planted object instead. Topics:

* :mod:`.barrier`: V positive definite; closed form = quadrature; partials = Leibniz-rule
  quadrature; ``z1 -> 0`` limits (and the laws' Taylor branch) = closed forms near 0; V unbounded at
  the bounds;
* :mod:`.stabilising_function`: alpha substituted in ``dV1/dt`` gives the (s3_10) form;
* :mod:`.arm`: M_x symmetric positive definite, Property 2, (eq4) against the joint-space model.
"""
from __future__ import annotations

import importlib

from fxtsym.claims.design._common import DESIGN, Subject, design_claim

__all__ = ["design_claims", "design_claim", "Subject", "TOPICS"]

#: the topic modules, in report order
TOPICS = ("barrier", "stabilising_function", "arm")

for _topic in TOPICS:
    importlib.import_module(f"{__name__}.{_topic}")


def design_claims() -> list:
    """Every design claim, in report order.

    Returns
    -------
    list of fxtsym.verify.Claim
        Whose checks take the scenario from ``ctx.scenario``.
    """
    return DESIGN.claims()
