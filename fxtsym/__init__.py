"""fxtsym: design and verification workbench for barrier-Lyapunov fixed-time robot controllers.

The public API (diffrax style: explicit names over private modules):

* settings -- :class:`Scenario` and one frozen dataclass per TOML table (:mod:`fxtsym.config`),
  :func:`load`, :func:`paper_scenario`, :class:`ConfigError`;
* controllers -- the registry (:data:`REGISTRY`, :class:`ControllerSpec`, :func:`register`) and
  :func:`build_controller`;
* simulation -- :func:`simulate`, :class:`SimResult`, :class:`SimulationError`;
* fixed-time bounds -- :func:`tmax` (:func:`fxtsym.bounds.compute`);
* C export -- :func:`export_c`.

The claim catalogue (:mod:`fxtsym.claims`) is imported only by the verifier (``fxtsym verify``).
"""
from importlib.metadata import PackageNotFoundError, version

from fxtsym.config import (Admittance, Barrier, BoundsSettings, ConfigError, Constraints, ControllerSettings,
                           Gains, NNConfig, Plant, Readings, Scenario, SimSettings, Trajectory, load,
                           paper_scenario)
from fxtsym.controllers import Controller, build_controller
from fxtsym.registry import CONTROLLERS, REGISTRY, ControllerSpec, register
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
           "paper_scenario", "REGISTRY", "CONTROLLERS", "ControllerSpec", "register", "Controller",
           "build_controller", "simulate", "SimResult", "SimulationError", "tmax", "design_gains", "export_c"]
