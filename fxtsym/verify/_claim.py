"""The verifier's model: a :class:`Claim` (a formula as printed and its check), the :class:`Result` of
a check, the seeded :class:`Context` every check receives, and :func:`run`, which runs a catalogue.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Sequence

import numpy as np


STATUSES = ("pass", "fail", "conditional", "unchecked")

#: method of the Result recorded for a check that raised instead of completing
ERROR_METHOD = "error"


class UnknownClaimError(KeyError):
    """An id passed to ``--only`` names no claim."""

    def __str__(self):
        return self.args[0]


@dataclass
class Result:
    """Outcome of one claim's check (one row of ``reports/derivations.md``).

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    method : str
        How it was checked (``symbolic``, ``sampled N``, ``quadrature``, ...).
    max_abs_error, max_rel_error : float or None
        Worst mismatch between printed and independent computation.
    counterexample : dict or None
        The sample point of the worst mismatch / violation.
    condition : str or None
        For ``conditional``: the extra condition under which it holds (itself checked).
    corrected : str or None
        For ``fail``: the corrected formula where derived.
    note : str
        Anything else worth knowing.
    """

    status: str
    method: str
    max_abs_error: float | None = None
    max_rel_error: float | None = None
    counterexample: dict | None = None
    condition: str | None = None
    corrected: str | None = None
    note: str = ""

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")


@dataclass
class Context:
    """What a check may use: sample count, a seeded generator and the scenario.

    Parameters
    ----------
    samples : int, optional
        Samples per numeric check (at least 10).
    seed : int, optional
        Seed of :attr:`rng`.
    scenario : fxtsym.config.Scenario, optional
        The scenario the design claims (:mod:`fxtsym.claims.design`) check; ``None`` is the
        paper's (:func:`fxtsym.config.paper_scenario`). The plugins' claims of printed formulas ignore it.

    Raises
    ------
    ValueError
        If ``samples`` is not an integer >= 10.
    """

    samples: int = 100_000
    """Samples per numeric check."""
    seed: int = 0
    """Seed of the generator."""
    scenario: Any = None
    """The scenario of the design claims (``None``: the paper's)."""
    rng: np.random.Generator = field(init=False)
    """``numpy.random.default_rng(seed)``, fresh for each claim."""

    def __post_init__(self):
        if not (isinstance(self.samples, int) and self.samples >= 10):
            raise ValueError(f"samples must be an integer >= 10, got {self.samples!r}")
        self.rng = np.random.default_rng(self.seed)


@dataclass(frozen=True)
class Claim:
    """One checkable formula (of a plugin's paper, or of the scenario's design).

    Attributes
    ----------
    id : str
        The paper's ``\\label`` (``s3_7``), ``label.part`` for one of several
        formulas under a label (``s3_111.rho``), or a documented id (``sec4.M``).
    section : str
        Where it is printed (``II-A``, ``III``, ``IV``, ``Table I``).
    latex : str
        The formula as printed, copied from the LaTeX source.
    printed : object
        Its transcription (SymPy expression, matrix, tuple, number), uncorrected.
    check : callable
        ``check(printed, ctx) -> Result``.
    summary : str
        One line saying what is claimed.
    plugin : str
        The plugin that registered it (:attr:`fxtsym.plugins.Plugin.name`); ``""`` for the engine's
        design claims and for claims registered by code outside any plugin.
    """

    id: str
    section: str
    latex: str
    printed: Any
    check: Callable[[Any, Context], Result]
    summary: str = ""
    plugin: str = ""

    def run(self, ctx: Context, printed: Any = None) -> Result:
        """Run the check on the printed formula, or on ``printed`` (e.g. a mutation).

        Parameters
        ----------
        ctx : Context
            Sample count and seeded generator.
        printed : object, optional
            Checked in place of :attr:`printed` (a planted error, a corrected form).

        Returns
        -------
        Result
        """
        return self.check(self.printed if printed is None else printed, ctx)


def select(claims: Iterable[Claim], only: Sequence[str] | None = None) -> list:
    """The claims that ``only`` names: an id, a label (``s3_111`` selects ``s3_111.rho``, ...) or a prefix
    (``s3`` selects ``s3_*``); all of them if ``only`` is empty.

    Parameters
    ----------
    claims : iterable of Claim
        The catalogue.
    only : sequence of str, optional
        Ids, labels or prefixes.

    Returns
    -------
    list of Claim
        In catalogue order.

    Raises
    ------
    UnknownClaimError
        If an entry of ``only`` matches no claim.
    """
    claims = list(claims)
    if not only:
        return claims
    ids = [c.id for c in claims]

    def match(i, o):  # an id, a label's parts (s3_111 -> s3_111.rho) or a prefix (s3 -> s3_5)
        return i == o or i.startswith(o + ".") or i.startswith(o + "_")

    unknown = [o for o in only if not any(match(i, o) for i in ids)]
    if unknown:
        raise UnknownClaimError(f"unknown claim id(s): {', '.join(unknown)}; known ids: {', '.join(ids)}")
    return [c for c in claims if any(match(c.id, o) for o in only)]


def run(claims: Iterable[Claim], *, samples: int = 100_000, seed: int = 0,
        only: Sequence[str] | None = None, progress: Callable | None = None, scenario: Any = None) -> list:
    """Run claims, each with a fresh seeded :class:`Context`.

    A failing claim never raises; a check that raises is reported with status
    ``unchecked``, method ``"error"`` and the exception text in the note, and
    counted by :func:`fxtsym.verify.count_errors`.

    Parameters
    ----------
    claims : iterable of Claim
        The catalogue (e.g. :func:`fxtsym.claims.all_claims` + :func:`fxtsym.claims.design_claims`).
    samples : int, optional
        Samples per numeric check.
    seed : int, optional
        Seed of every claim's generator.
    only : sequence of str, optional
        Ids to run: an id, a label (``s3_111`` runs ``s3_111.rho``, ``s3_111.omega``) or a
        prefix (``s3`` runs ``s3_*``).
    progress : callable, optional
        Called as ``progress(claim, result)`` after each claim.
    scenario : fxtsym.config.Scenario, optional
        Handed to every :class:`Context` (the design claims check it); ``None``: the paper's.

    Returns
    -------
    list of tuple
        ``(claim, result, seconds)`` per claim run, in catalogue order.

    Raises
    ------
    UnknownClaimError
        If ``only`` names an id (or prefix) that matches no claim -- before running anything.
    ValueError
        If ``samples`` or ``seed`` is invalid (see :class:`Context`).
    """
    claims = list(claims)
    Context(samples, seed)  # validates the arguments before any work
    claims = select(claims, only)
    out = []
    for c in claims:
        ctx = Context(samples, seed, scenario)
        t0 = time.perf_counter()
        try:
            res = c.run(ctx)
        except Exception as exc:  # a check that cannot run is reported, not hidden
            res = Result("unchecked", ERROR_METHOD, note=f"check raised {type(exc).__name__}: {exc}")
        out.append((c, res, time.perf_counter() - t0))
        if progress:
            progress(c, res)
    return out
