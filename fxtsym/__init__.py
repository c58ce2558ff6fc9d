"""fxtsym: design and verification workbench for barrier-Lyapunov fixed-time robot controllers.

The public API (diffrax style: explicit names over private modules):

* settings -- :class:`Scenario` and one frozen dataclass per TOML table (:mod:`fxtsym.config`),
  :func:`load`, :func:`paper_scenario`, :class:`ConfigError`;
* controllers -- the live registry (:func:`controller_names`, :class:`ControllerSpec`) and
  :func:`build_controller`;
* simulation -- :func:`simulate`, :class:`SimResult`, :class:`SimulationError`;
* fixed-time bounds -- :func:`tmax` (:func:`fxtsym.bounds.compute`); gain design -- :func:`design_gains`;
* C export -- :func:`export_c`.

The extension API (README, "Extending fxtsym"), the same for the paper's plugin and a user's:

* a law -- :func:`law` (or :func:`register` with a :class:`ControllerSpec`), written from
  :class:`LawBlocks`, returning :class:`LawTerms`;
* a claim -- :func:`claim`, :func:`certificate`, :func:`claim_modules`, with :class:`Context`,
  :class:`Result`, :func:`compare`, :func:`inequality`, :func:`result_from_compare`, :func:`lambdify` and the
  certificate's :class:`Problem`, :class:`Domain`, :func:`coord`, :class:`NotApplicable`;
* a barrier -- :func:`register_barrier`;
* loading -- :func:`load_plugin` (also ``--plugin``, ``[plugins] modules``, the entry-point group
  ``fxtsym.plugins``), :class:`PluginError`.

The claim modules are imported only by the verifier (``fxtsym verify``); :mod:`fxtsym.claims` is the plugins'
light registry.
"""
from importlib.metadata import PackageNotFoundError, version

from fxtsym.config import (Admittance, Barrier, BoundsSettings, ConfigError, Constraints, ControllerSettings,
                           Gains, NNConfig, Plant, Readings, Scenario, SimSettings, Trajectory, load,
                           paper_scenario)
from fxtsym.laws.controllers import Controller, LawBlocks, LawTerms, build_controller
from fxtsym.plugins import PluginError
from fxtsym.plugins import load as load_plugin
from fxtsym.laws.registry import REGISTRY, ControllerSpec, law, register
from fxtsym.laws.registry import names as controller_names
from fxtsym.sim import SimResult, SimulationError, simulate

try:
    __version__ = version("fxtsym")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"


def tmax(scenario=None, **kw):
    """Fixed-time constants and settling-time bounds of a scenario (``fxtsym tmax``).

    Parameters
    ----------
    scenario : Scenario, optional
        Default: :func:`paper_scenario`; its ``[bounds]`` table holds the assumptions.
    **kw
        Passed to :func:`fxtsym.bounds.compute`.

    Returns
    -------
    fxtsym.bounds.TmaxResult
    """
    from fxtsym import bounds

    return bounds.compute(scenario, **kw)


def design_gains(t_max, scenario=None, **kw):
    """Gains for a settling-time target, checked in the loop (``fxtsym design``).

    Parameters
    ----------
    t_max : float
        The settling-time bound to certify [s].
    scenario : Scenario, optional
        Default: :func:`paper_scenario`.
    **kw
        Fields of :class:`fxtsym.tuning.DesignTargets` (``residual_error``, ``u_max``, ``bound``,
        ``controller``, ``pareto``).

    Returns
    -------
    fxtsym.tuning.DesignResult
    """
    from fxtsym import tuning

    return tuning.design(scenario or paper_scenario(), tuning.DesignTargets(t_max=t_max, **kw))


def export_c(name, scenario=None, out_dir=None, **kw):
    """Export controller ``name`` as a standalone C99 library (``fxtsym export-c``).

    Parameters
    ----------
    name : str
        A key of :data:`REGISTRY`.
    scenario : Scenario, optional
        Default: :func:`paper_scenario`.
    out_dir : str or pathlib.Path, optional
        Output directory.
    **kw
        Passed to :func:`fxtsym.codegen.export_c`.

    Returns
    -------
    fxtsym.codegen.ExportResult
    """
    from fxtsym import codegen

    return codegen.export_c(name, scenario, out_dir, **kw)


__all__ = ["__version__", "Scenario", "Plant", "Gains", "Admittance", "NNConfig", "Constraints", "Trajectory",
           "Readings", "SimSettings", "ControllerSettings", "BoundsSettings", "Barrier", "ConfigError", "load",
           "paper_scenario", "REGISTRY", "ControllerSpec", "register", "law", "LawBlocks", "LawTerms",
           "controller_names", "load_plugin", "PluginError", "Controller",
           "build_controller", "simulate", "SimResult", "SimulationError", "tmax", "design_gains", "export_c"]


# ----------------------------------------------------------------------------------------------------------
# The claims API of plugins (issue 18), resolved lazily by the module-level __getattr__ below, so that
# `import fxtsym` (and `fxtsym simulate`) never imports the verifier or the interval arithmetic; the
# registering names come from fxtsym.claims, which is light itself.
#   fxtsym.claim(id, section=..., latex=..., printed=..., summary=...)   a check function
#   fxtsym.certificate(id)                                               its certificate domain
#   fxtsym.claim_modules(*names)                                         claim modules imported by the verifier
#   Context, Result, compare, inequality, result_from_compare, lambdify  (fxtsym.verify)
#   Problem, Domain, coord, NotApplicable                                (fxtsym.certify)
#   register_barrier, barriers                                           (fxtsym.blf, a barrier of a plugin)
_LAZY = {
    "claim": "fxtsym.claims", "certificate": "fxtsym.claims", "claim_modules": "fxtsym.claims",
    "Context": "fxtsym.verify", "Result": "fxtsym.verify", "compare": "fxtsym.verify",
    "inequality": "fxtsym.verify", "result_from_compare": "fxtsym.verify", "lambdify": "fxtsym.verify",
    "Problem": "fxtsym.certify", "Domain": "fxtsym.certify", "coord": "fxtsym.certify",
    "NotApplicable": "fxtsym.certify",
    "register_barrier": "fxtsym.blf", "barriers": "fxtsym.blf",
}


def __getattr__(name):
    """``fxtsym.claim``, ``fxtsym.Context``, ...: imported on first access (see :data:`_LAZY`)."""
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'fxtsym' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value  # later accesses do not come here
    return value


def __dir__():
    """The module's names with the lazy ones of :data:`_LAZY` (for completion)."""
    return sorted(set(globals()) | set(_LAZY))


__all__ += list(_LAZY)
# ------------------------------------------------------------------------------- end of the claims API
