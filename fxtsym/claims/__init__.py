"""The claims the verifier checks: the plugins' registry, and the engine's design claims.

A claim is one decorated check function beside its printed transcription, registered by a plugin
through the public API::

    @fxtsym.claim("s3_5", section="III", summary="rho of (s3_4)", printed=printed_rho,
                  latex=r"\\rho _i=\\frac{k_{c_i}}{2z_{1_i}}\\ln ...")
    def check_s3_5(printed, ctx):
        ...

    @fxtsym.certificate("s3_5")
    def certify_s3_5(printed):
        return fxtsym.Problem(...)            # the claim on its domain (fxtsym.Domain, fxtsym.coord)

Ids are the paper's ``\\label`` names (``s3_7``), ``label.part`` where a label holds several formulas
(``s3_111.rho``), or documented ids (``sec4.M``, ``table1.x0``) for unlabelled formulas; unique across
every loaded plugin (a second registration is an error naming both), and never ``design.*``.

The paper's claims are a plugin like any user's: the package ``fxtsym_fxttviblf.claims`` (the
repository's ``derivations/``), one module per topic in the paper's order, which the paper's plugin
declares lazily (:func:`claim_modules`); the engine never imports it by name. The catalogue
(:func:`all_claims`) is whatever the loaded plugins register: the installed ones (entry-point group
``fxtsym.plugins``), ``--plugin`` and a scenario's ``[plugins] modules``.

The design claims of a scenario (its barrier, stabilising function and arm, ids ``design.*``) are the
engine's own, in :mod:`.design`, on their own registry: :func:`design_claims`.

Nothing in :mod:`fxtsym` imports the claim modules except the verifier; registering is light
(:mod:`._registry`), so a plugin declaring its claims costs ``fxtsym simulate`` nothing. The printed forms
that the control laws also run live in :mod:`fxtsym.laws.printed`.
"""
from __future__ import annotations

from fxtsym.claims._registry import (REGISTRY, RESERVED_PREFIX, SEP, DuplicateClaimError, certificate, claim,
                                     claim_modules, load_claim_modules)

__all__ = ["all_claims", "design_claims", "certificate_specs", "claim", "certificate", "claim_modules",
           "load_claim_modules", "DuplicateClaimError", "SEP", "REGISTRY", "RESERVED_PREFIX"]


def all_claims() -> list:
    """Every claim the loaded plugins register, grouped by plugin (installed ones first), each plugin's in
    its registration order (the paper's: the paper's order).

    Loads the installed plugins and imports the claim modules they declared (:func:`claim_modules`)
    first; the registry is read afresh on each call.

    Returns
    -------
    list of fxtsym.verify.Claim
        A fresh catalogue (printed objects rebuilt on each call); empty when no plugin registers a claim
        (``FXTSYM_ENTRY_POINTS=0`` and no ``--plugin``).

    Raises
    ------
    fxtsym.plugins.PluginError
        A declared claim module that does not import (or registers a duplicate id).
    """
    load_claim_modules()
    return REGISTRY.claims()


def design_claims() -> list:
    """The engine's design claims of a scenario (ids ``design.*``), in report order.

    Returns
    -------
    list of fxtsym.verify.Claim
        Whose checks take the scenario from ``ctx.scenario``.
    """
    from fxtsym.claims.design import design_claims as _design

    return _design()


def certificate_specs() -> dict:
    """The certification specs of the plugins' claims (``@certificate`` beside each claim).

    Returns
    -------
    dict
        ``claim id -> spec(printed)`` returning the :class:`fxtsym.certify.Problem` (or list of them)
        stating the claim on its domain, or a :class:`fxtsym.certify.NotApplicable`.

    Raises
    ------
    fxtsym.plugins.PluginError
        As :func:`all_claims`.
    """
    load_claim_modules()
    return REGISTRY.specs()
