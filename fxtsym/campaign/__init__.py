"""Campaigns: a base scenario swept over axes, controllers and Monte Carlo seeds, in parallel.

A campaign spec (TOML; layout in :mod:`fxtsym.campaign._spec`) gives a base scenario, axes over any
scenario parameter by dotted path (``gains.k1``, ``gains.k1[1]``, ``readings.theta``, ``sim.dt``),
each a grid, a random or Latin-hypercube sample or a list of explicit points, the controllers,
and Monte Carlo seeds with perturbation distributions. :func:`run_campaign` validates every
generated scenario before any run, runs them on a local process pool or a Dask cluster, appends
one JSON record per run to ``runs.jsonl`` and writes ``campaign.json``, ``summary.md`` and figures.

The command line imports nothing heavy until the command runs.
"""
from __future__ import annotations

__all__ = ["register_cli", "load_spec", "spec_from_dict", "CampaignSpec", "build_runs", "design_points",
           "run_campaign", "run_or_resume", "CampaignResult", "read_records", "valid_paths"]


def register_cli(sub) -> None:
    """Add ``campaign`` to the ``fxtsym`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``fxtsym`` parser's subcommands.
    """
    from fxtsym.campaign._cli import register_cli as reg

    reg(sub)


def __getattr__(name):
    # lazy: `fxtsym --help` must not import the runner, NumPy or SciPy
    if name in ("load_spec", "spec_from_dict", "CampaignSpec", "valid_paths"):
        from fxtsym.campaign import _spec

        return getattr(_spec, name)
    if name in ("build_runs", "design_points"):
        from fxtsym.campaign import _design

        return getattr(_design, name)
    if name in ("run_campaign", "run_or_resume", "CampaignResult"):
        from fxtsym.campaign import _runner

        return getattr(_runner, name)
    if name == "read_records":
        from fxtsym.campaign._records import read_records

        return read_records
    raise AttributeError(f"module 'fxtsym.campaign' has no attribute {name!r}")
