"""Shared test helpers: the paper's LaTeX source, the claims of one section, matrix-entry planted errors."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

# built simulators and compiled libraries go to one cache under the temp dir that the xdist workers share,
# never to the user's ~/.cache/fxtsym (set before fxtsym is imported; a test may point it elsewhere)
os.environ.setdefault("FXTSYM_CACHE_DIR", str(Path(tempfile.gettempdir()) / f"fxtsym-test-cache-{os.getuid()}"))

import pytest  # noqa: E402
import sympy as sp  # noqa: E402

from fxtsym.claims import all_claims  # noqa: E402
from fxtsym.verify import mutations  # noqa: E402

#: the claim modules of each section of the paper (``fxtsym_fxttviblf.claims.<topic>``)
SECTION_TOPICS = {
    "II": ("arm_model", "admittance", "rbf", "state_form", "fixed_time_lemma", "barrier_lemma", "inequality_lemmas",
           "positivity_young_rayleigh"),
    "III": ("tviblf", "backstepping_v1", "backstepping_v2", "backstepping_v2_bound", "model_based_theorem",
            "nn_approximation", "nn_adaptation", "nn_v3_bound", "nn_theorem", "tmax"),
    "IV": ("two_link_arm", "table1", "constraints", "human_force", "table2"),
}


def _find_paper() -> Path:
    """The paper's .tex: $FXTSYM_PAPER, else ``shared/paper/`` beside the checkout (as laid out for CI)."""
    env = os.environ.get("FXTSYM_PAPER")
    if env:
        return Path(env)
    root = Path(__file__).resolve().parents[1]
    for base in (root.parent / "shared", root / "shared", Path("/work/shared")):
        p = base / "paper" / "fxttviblf-paper.tex"
        if p.is_file():
            return p
    return root.parent / "shared" / "paper" / "fxttviblf-paper.tex"


#: path of the paper's LaTeX source (tests that need it skip when it is absent)
PAPER = _find_paper()


def norm(s: str) -> str:
    """Whitespace-normalised text, for verbatim comparison with the .tex."""
    return " ".join(s.split())


def entry_mutations(mat, entries) -> dict:
    """Planted errors in single entries of a matrix (``verify.mutations`` of one entry at a time)."""
    out = {}
    for i, j in entries:
        for kind, e in mutations(sp.Matrix(mat)[i, j]).items():
            m = sp.Matrix(mat).copy()
            m[i, j] = e
            out[f"{kind}@{i}{j}"] = m
    return out


def section_claims(section: str) -> dict:
    """``id -> Claim`` of the claims whose check lives in a topic module of ``section`` (II, III, IV)."""
    mods = {f"fxtsym_fxttviblf.claims.{m}" for m in SECTION_TOPICS[section]}
    return {c.id: c for c in all_claims() if c.check.__module__ in mods}


def _registries_snapshot():
    """Every registry a plugin fills (laws, claims, barriers, loaded plugins) and the imported modules."""
    import dataclasses
    import sys

    from fxtsym import plugins
    from fxtsym.blf import _registry as barriers
    from fxtsym.claims import _registry as claims
    from fxtsym.laws import registry as laws

    all_claims()  # the paper's lazy claim modules first: they stay (a module is imported once per process)
    return (dict(laws.REGISTRY), dict(claims.REGISTRY._entries), dict(claims.REGISTRY._specs),
            [dataclasses.replace(p) for p in claims._PENDING], dict(barriers._REGISTRY), dict(plugins._LOADED),
            set(sys.modules))


def _registries_restore(saved):
    import sys

    from fxtsym import plugins
    from fxtsym.blf import _registry as barriers
    from fxtsym.claims import _registry as claims
    from fxtsym.laws import registry as laws

    for live, old in ((laws.REGISTRY, saved[0]), (claims.REGISTRY._entries, saved[1]),
                      (claims.REGISTRY._specs, saved[2]), (barriers._REGISTRY, saved[4]), (plugins._LOADED, saved[5])):
        live.clear()
        live.update(old)
    claims._PENDING[:] = saved[3]
    for name in set(sys.modules) - saved[6]:
        if name.startswith(("fxtsym_plugin_", "fxtsym_claims_")):
            del sys.modules[name]


@pytest.fixture(scope="module")
def isolated_registries():
    """A test module that loads plugins in this process leaves no law, claim or barrier of theirs behind
    (xdist runs several test files in one process: the next file sees the paper's registries only)."""
    saved = _registries_snapshot()
    yield
    _registries_restore(saved)
