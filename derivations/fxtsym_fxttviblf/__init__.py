"""The paper *Fixed-time Adaptive Neural Control for Physical Human-Robot Collaboration with Time-Varying
Workspace Constraints* (FxTTVIBLF) as an fxtsym plugin: its six controllers (:mod:`.laws`, Table II) and
its claims (:mod:`.claims`, Sections II-IV, Tables I-II).

Loaded like any user's plugin: fxtsym's distribution declares it under the entry-point group
``fxtsym.plugins``, so every command sees it; the engine never imports it by name. The import name carries
the distribution's prefix (``fxtsym_``) and the paper's acronym, so it cannot clash with another
distribution's top-level package (a generic ``derivations`` or ``paper`` could).
"""
import fxtsym
from fxtsym_fxttviblf import laws  # noqa: F401 -- registers the six laws

# the claims are declared, not imported: the verifier imports them when it builds its catalogue, so the
# other commands never pay for the SymPy-heavy claim modules
fxtsym.claim_modules("fxtsym_fxttviblf.claims")

__all__ = ["laws"]
