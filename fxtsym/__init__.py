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
from __future__ import annotations

# Every public name is resolved on first access (PEP 562, :func:`__getattr__` and :data:`_LAZY` below):
# `import fxtsym` then costs a few ms and imports neither SymPy, NumPy, CasADi nor matplotlib, and
# `fxtsym --version`, `fxtsym --help` and a warm-cache `fxtsym simulate` pay only for what they use
# (issue 20). `from fxtsym import simulate` works as before: Python falls back to __getattr__.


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
    from fxtsym.config import paper_scenario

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


#: where each public name lives (module, attribute), imported on first access
_LAZY = {
    # settings (fxtsym.config)
    **{n: ("fxtsym.config", n) for n in ("Scenario", "Plant", "Gains", "Admittance", "NNConfig", "Constraints",
                                         "Trajectory", "Readings", "SimSettings", "ControllerSettings",
                                         "BoundsSettings", "Barrier", "ConfigError", "load", "paper_scenario")},
    # controllers: the live registry and the CasADi laws
    "REGISTRY": ("fxtsym.laws.registry", "REGISTRY"), "ControllerSpec": ("fxtsym.laws.registry", "ControllerSpec"),
    "register": ("fxtsym.laws.registry", "register"), "law": ("fxtsym.laws.registry", "law"),
    "controller_names": ("fxtsym.laws.registry", "names"),
    **{n: ("fxtsym.laws.controllers", n) for n in ("LawBlocks", "LawTerms", "Controller", "build_controller")},
    "load_plugin": ("fxtsym.plugins", "load"), "PluginError": ("fxtsym.plugins", "PluginError"),
    # simulation
    **{n: ("fxtsym.sim", n) for n in ("simulate", "SimResult", "SimulationError")},
    # the claims API of plugins (issue 18); the registering names come from fxtsym.claims, which is light
    # itself, so that a plugin's import never imports the verifier or the interval arithmetic:
    #   fxtsym.claim(id, section=..., latex=..., printed=..., summary=...)   a check function
    #   fxtsym.certificate(id)                                               its certificate domain
    #   fxtsym.claim_modules(*names)                                         claim modules imported by the verifier
    #   Context, Result, compare, inequality, result_from_compare, lambdify  (fxtsym.verify)
    #   Problem, Domain, coord, NotApplicable                                (fxtsym.certify)
    #   register_barrier, barriers                                           (fxtsym.blf, a barrier of a plugin)
    **{n: ("fxtsym.claims", n) for n in ("claim", "certificate", "claim_modules")},
    **{n: ("fxtsym.verify", n) for n in ("Context", "Result", "compare", "inequality", "result_from_compare",
                                         "lambdify")},
    **{n: ("fxtsym.certify", n) for n in ("Problem", "Domain", "coord", "NotApplicable")},
    **{n: ("fxtsym.blf", n) for n in ("register_barrier", "barriers")},
}

__all__ = ["__version__", *_LAZY, "tmax", "design_gains", "export_c"]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("fxtsym")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0+unknown"


from fxtsym._lazy import attach  # noqa: E402

__getattr__, __dir__ = attach(__name__, _LAZY, {"__version__": _version})
