"""The claim registry: ``@claim(...)`` on a check function registers one claim of the paper.

A claim is one decorated function::

    @claim("s3_5", section="III", summary="rho of (s3_4)",
           latex=r"\\rho _i=...", printed=printed_rho)
    def check_s3_5(printed, ctx):
        ...

Registration order is definition order; :func:`fxtsym.claims.all_claims` imports the
topic modules in the paper's order, so the catalogue is in the paper's order.
``printed`` is the transcription itself, or a function of no arguments that returns
it (called each time the catalogue is built, so import stays cheap and a caller that
mutates a claim's object cannot leak it into the next catalogue).
"""
from __future__ import annotations

import functools
import types
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from fxtsym.verify import Claim

__all__ = ["SEP", "DuplicateClaimError", "Registry", "claim", "REGISTRY", "certificate", "not_applicable"]

#: separates verbatim fragments of the .tex in ``Claim.latex``
SEP = " ... "


class DuplicateClaimError(ValueError):
    """A claim id registered twice (ids must be unique: reports and ``--only`` key on them)."""


@dataclass(frozen=True)
class _Entry:
    id: str
    section: str
    latex: str
    printed: Any
    check: Callable
    summary: str

    def build(self) -> Claim:
        lazy = isinstance(self.printed, (types.FunctionType, functools.partial))
        return Claim(self.id, self.section, self.latex, self.printed() if lazy else self.printed,
                     self.check, self.summary)


class Registry:
    """An ordered set of claims, filled by the :meth:`claim` decorator."""

    def __init__(self):
        self._entries: dict[str, _Entry] = {}
        self._specs: dict[str, Callable] = {}

    def certificate(self, claim_id: str) -> Callable:
        """Decorator registering the certification spec of claim ``claim_id`` (beside its check).

        The decorated function takes the printed object (or a planted error in its place) and returns
        the :class:`fxtsym.certify.Problem` (or a list of them) stating the claim on its domain, or a
        :class:`fxtsym.certify.NotApplicable` saying why branch and bound does not apply.

        Parameters
        ----------
        claim_id : str
            The claim's id (registered before or after: specs are looked up when certifying).

        Returns
        -------
        callable
            A decorator returning its argument unchanged.

        Raises
        ------
        DuplicateClaimError
            If ``claim_id`` already has a spec.
        """
        if claim_id in self._specs:
            raise DuplicateClaimError(f"claim id {claim_id!r} has two certification specs")

        def register(spec: Callable) -> Callable:
            if not callable(spec):
                raise TypeError(f"claim {claim_id!r}: @certificate decorates a spec function, got {spec!r}")
            self._specs[claim_id] = spec
            return spec

        return register

    def specs(self) -> dict:
        """The certification specs, ``id -> spec(printed)``.

        Returns
        -------
        dict
        """
        return dict(self._specs)

    def claim(self, claim_id: str, *, section: str, latex: str | Sequence[str], printed: Any,
              summary: str = "") -> Callable:
        """Decorator registering the decorated check function as claim ``claim_id``.

        Parameters
        ----------
        claim_id : str
            The paper's ``\\label`` (``s3_7``), ``label.part`` (``s3_111.rho``) or a
            documented id (``sec4.M``); unique.
        section : str
            Where the formula is printed (``II-A``, ``III``, ``Table I``).
        latex : str or sequence of str
            The formula as printed, verbatim from the .tex; several fragments (the
            formula and the text that states it) are joined with :data:`SEP`.
        printed : object or callable
            The transcription (SymPy expression, matrix, tuple, number), uncorrected;
            or a function of no arguments returning it.
        summary : str, optional
            One line saying what is claimed.

        Returns
        -------
        callable
            A decorator that registers its argument ``check(printed, ctx) -> Result``
            and returns it unchanged.

        Raises
        ------
        DuplicateClaimError
            If ``claim_id`` is already registered.
        TypeError
            If ``claim_id``, ``section`` or ``latex`` is not a non-empty string (sequence),
            or the decorated object is not callable.
        """
        if not (isinstance(claim_id, str) and claim_id):
            raise TypeError(f"claim id must be a non-empty string, got {claim_id!r}")
        if not (isinstance(section, str) and section):
            raise TypeError(f"claim {claim_id!r}: section must be a non-empty string, got {section!r}")
        fragments = [latex] if isinstance(latex, str) else list(latex)
        if not fragments or not all(isinstance(f, str) and f.strip() for f in fragments):
            raise TypeError(f"claim {claim_id!r}: latex must be a non-empty string or strings, got {latex!r}")
        if claim_id in self._entries:
            raise DuplicateClaimError(f"claim id {claim_id!r} is registered twice "
                                      f"(first by {self._entries[claim_id].check.__qualname__})")

        def register(check: Callable) -> Callable:
            if not callable(check):
                raise TypeError(f"claim {claim_id!r}: @claim decorates a check function, got {check!r}")
            if claim_id in self._entries:  # a second decorator with the same id on one function
                raise DuplicateClaimError(f"claim id {claim_id!r} is registered twice")
            self._entries[claim_id] = _Entry(claim_id, section, SEP.join(fragments), printed, check, summary)
            return check

        return register

    def ids(self) -> list:
        """Registered ids in registration order.

        Returns
        -------
        list of str
        """
        return list(self._entries)

    def claims(self) -> list:
        """Build the catalogue.

        Returns
        -------
        list of fxtsym.verify.Claim
            One per registered id, in registration order, each with its printed object
            freshly built.
        """
        return [e.build() for e in self._entries.values()]


#: the paper's claims (filled on import of the topic modules of :mod:`fxtsym.claims`)
REGISTRY = Registry()
#: ``@claim(id, section=..., latex=..., printed=..., summary=...)`` on :data:`REGISTRY`
claim = REGISTRY.claim
#: ``@certificate(id)`` on :data:`REGISTRY`: the claim's certification spec
certificate = REGISTRY.certificate


def not_applicable(reason: str, *claim_ids: str) -> None:
    """Register claims on which interval branch and bound does not apply, with the reason.

    Parameters
    ----------
    reason : str
        Why (a transcription, an ODE or quadrature statement, a simulation, ...).
    *claim_ids : str
        The claims.
    """
    from fxtsym.certify import NotApplicable

    for cid in claim_ids:
        certificate(cid)(lambda printed, _r=reason: NotApplicable(_r))
