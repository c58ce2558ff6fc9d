"""Claims of the paper (in progress)."""
from __future__ import annotations


def claims() -> list:
    return []
