"""The controller registry: one :class:`ControllerSpec` per controller of Section IV.

A new controller is one entry of :data:`REGISTRY` (and its law in
:func:`fxtsym.controllers.build_controller`): code generation, plots,
``fxtsym reproduce`` and the campaign runner read names, titles, flags and the
paper's Table II row from here.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ControllerSpec", "REGISTRY", "CONTROLLERS", "spec", "register", "inert_paths"]


@dataclass(frozen=True)
class ControllerSpec:
    """What the rest of fxtsym needs to know about one controller."""

    name: str
    """Identifier on the command line and in files (``"fxt-nn"``)."""
    title: str
    """Label in tables and figures, as the paper writes it (``"FxTTVIBLF+NN"``)."""
    law: str
    """Control law: ``"model"`` (s3_14, M, C, G known) or ``"nn"`` (s3_32, RBF network (s3_20))."""
    fixed_time: bool
    """Fixed-time terms of (s3_9), (s3_14) and (s3_22) (``theta_1, theta_2, k_2, k_3``)."""
    time_varying: bool
    """Time-varying bound ``k_c(t)`` (TVIBLF); ``False``: IBLF with the constant bound of
    ``[controller] iblf_bound``."""
    paper_rmse: tuple | None = None
    """Table II of the paper: RMSE of ``x - x_r`` per axis [m] for the two-link arm, or ``None``."""
    description: str = ""
    """One line on the design (shown in the generated C header)."""

    @property
    def nn(self) -> bool:
        """Whether the law carries the RBF network and its weights ``W``."""
        return self.law == "nn"


#: every controller by name, in the paper's order (Table II's rows)
REGISTRY: dict[str, ControllerSpec] = {}


def register(s: ControllerSpec) -> ControllerSpec:
    """Add ``s`` to :data:`REGISTRY`.

    Parameters
    ----------
    s : ControllerSpec
        The new controller; its name must be new.

    Returns
    -------
    ControllerSpec
        ``s`` itself.

    Raises
    ------
    ValueError
        If a controller of that name is registered already.
    """
    if s.name in REGISTRY:
        raise ValueError(f"controller {s.name!r} is registered already")
    if s.law not in ("model", "nn"):
        raise ValueError(f"ControllerSpec.law must be 'model' or 'nn', got {s.law!r}")
    REGISTRY[s.name] = s
    return s


# Table II; the printed "2.73.59e-2" is read as 2.73e-2
for _spec in (
    ControllerSpec("iblf", "IBLF", "model", False, False, (3.74e-2, 4.68e-2),
                   "model-based IBLF backstepping (s3_14) with a constant bound"),
    ControllerSpec("tviblf", "TVIBLF", "model", False, True, (3.73e-2, 4.69e-2),
                   "model-based TVIBLF backstepping (s3_14), Remark 4"),
    ControllerSpec("fxt", "FxTTVIBLF", "model", True, True, (3.2e-3, 8.63e-4),
                   "model-based fixed-time TVIBLF (s3_9), (s3_14)"),
    ControllerSpec("iblf-nn", "IBLF+NN", "nn", False, False, (2.56e-2, 2.73e-2),
                   "IBLF with the RBF network (s3_32) and the traditional law S z2 - k4 W"),
    ControllerSpec("tviblf-nn", "TVIBLF+NN", "nn", False, True, (2.56e-2, 2.74e-2),
                   "TVIBLF with the RBF network (s3_32) and the traditional law S z2 - k4 W"),
    ControllerSpec("fxt-nn", "FxTTVIBLF+NN", "nn", True, True, (6.10e-4, 7.71e-4),
                   "fixed-time TVIBLF with the RBF network (s3_32) and the fixed-time law (s3_22)"),
):
    register(_spec)

#: the registered names, in order
CONTROLLERS = tuple(REGISTRY)


def spec(name: str) -> ControllerSpec:
    """The registered controller ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`REGISTRY`.

    Returns
    -------
    ControllerSpec

    Raises
    ------
    KeyError
        Naming the known controllers.
    """
    try:
        return REGISTRY[name]
    except KeyError:
        raise KeyError(f"controller must be one of {', '.join(REGISTRY)}, got {name!r}") from None


def inert_paths(name: str, scenario=None) -> tuple:
    """Scenario paths that cannot change the runs of controller ``name`` (a campaign runs them once).

    Read from the laws in :func:`fxtsym.controllers.build_controller`: a model-based law has no network
    (``nn.*``, ``readings.nn_gain``); an NN law never uses ``readings.model_based_known`` (it adds no
    ``F_x``); the traditional law ignores ``nn.gamma`` and ``readings.nn_gain``, the fixed-time law of
    (s3_22) ignores ``nn.sigma_gamma`` and ``nn.sigma``; a time-varying law ignores
    ``controller.iblf_bound``. ``tests/test_registry.py`` checks each against a run.

    Parameters
    ----------
    name : str
        A key of :data:`REGISTRY`.
    scenario : fxtsym.config.Scenario, optional
        Gives ``[controller] nn_law`` (default ``"auto"``).

    Returns
    -------
    tuple of str
        Dotted ``table.key`` paths.
    """
    s = spec(name)
    law = "auto" if scenario is None else scenario.controller.nn_law
    out = []
    if not s.nn:
        out += ["nn.nodes", "nn.centers", "nn.width", "nn.gamma", "nn.sigma_gamma", "nn.sigma", "readings.nn_gain"]
    else:
        out.append("readings.model_based_known")
        law = law if law != "auto" else ("fixed_time" if s.fixed_time else "sigma")
        out += ["nn.gamma", "readings.nn_gain"] if law == "sigma" else ["nn.sigma_gamma", "nn.sigma"]
    if s.time_varying:
        out.append("controller.iblf_bound")
    return tuple(out)
