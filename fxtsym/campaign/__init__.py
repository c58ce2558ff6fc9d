"""Campaigns: a base scenario swept over axes, controllers and Monte Carlo seeds (work in progress)."""
from __future__ import annotations

__all__ = ["register_cli"]


def register_cli(sub) -> None:
    """Add ``campaign`` to the ``fxtsym`` command line (filled in by the campaign runner).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
