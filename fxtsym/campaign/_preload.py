"""What the fork server of a campaign's pool does once, before it forks the workers (issue 20).

Imported by the fork server (:class:`fxtsym.campaign._runner._Pool`), never by the engine: it imports what a
worker needs to run a task (no SymPy: the parent ships the Lyapunov bound's gain-free constants), loads the
installed plugins, and hashes the sources that key the built loops *now*. A worker forked later runs the code
imported here, so it must look up the loops built from this code: hashing the files at its first run instead
would label what it builds from this code with the hash of files edited meanwhile.
"""
from __future__ import annotations

import casadi
import numpy

from fxtsym.bounds import _rate_constants
from fxtsym.campaign import _execute
from fxtsym.sim import _parametric, diagnostics
from fxtsym.sim._cache import _source_hash

#: what a worker's tasks import (kept here so that the fork server holds them)
WORKER_MODULES = (numpy, casadi, _execute, _parametric, diagnostics, _rate_constants)

try:
    from fxtsym.plugins import load_entry_points

    load_entry_points()
except Exception:  # noqa: BLE001 -- a broken plugin: each worker meets it and reports it, as without this
    pass
_source_hash()
