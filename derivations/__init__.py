"""The paper's claims, one module per section, each exposing ``claims() -> list[Claim]``.

Ids are the paper's ``\\label`` names (``s3_7``), ``label.part`` where a label
holds several formulas (``s3_111.rho``), or documented ids (``sec4.M``,
``table1.x0``) for unlabelled formulas.
"""
from __future__ import annotations

from derivations import sec2, sec3, sec4

__all__ = ["all_claims", "get"]


def all_claims() -> list:
    """Every claim, in the paper's order."""
    claims = [*sec2.claims(), *sec3.claims(), *sec4.claims()]
    ids = [c.id for c in claims]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise RuntimeError(f"duplicate claim ids: {dup}")
    return claims


def get(claim_id: str):
    """The claim with id ``claim_id``."""
    for c in all_claims():
        if c.id == claim_id:
            return c
    raise KeyError(f"unknown claim id {claim_id!r}")
