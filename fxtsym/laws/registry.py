"""The registry of control laws: one :class:`ControllerSpec` per registered law, live.

A law is one registered function (:func:`law`) that builds the CasADi law from the shared building
blocks of :class:`fxtsym.laws.controllers.LawBlocks` (stabilising function, barrier terms, task model, NN).
Plugins register laws when they are imported (:mod:`fxtsym.plugins`): the paper's six come from its
plugin, a researcher's from theirs, through the same call. Every reader goes through :func:`names`,
:func:`spec` or :func:`specs`, which load the installed plugins first; nothing keeps a copy, so a law
registered at any time is seen by every command.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Callable

from fxtsym import plugins

__all__ = ["ControllerSpec", "REGISTRY", "spec", "specs", "names", "register", "law", "inert_paths", "bounded", "KINDS"]

#: what a law's bound rests on: ``"model"`` (Theorem 1, M, C, G known), ``"nn"`` (Theorem 2, RBF network)
KINDS = ("model", "nn")


@dataclass(frozen=True)
class ControllerSpec:
    """What the rest of fxtsym needs to know about one controller."""

    name: str
    """Identifier on the command line and in files (``"fxt-nn"``)."""
    title: str
    """Label in tables and figures (``"FxTTVIBLF+NN"``)."""
    law: str
    """Kind of law (:data:`KINDS`): ``"model"`` (s3_14), or ``"nn"`` (s3_32): the RBF network (s3_20) and its
    weights ``W`` are the law's state, and Theorem 2's bound is the one that applies."""
    fixed_time: bool
    """Fixed-time terms of (s3_9) in the stabilising function (``theta_1, theta_2``) and of (s3_14),
    (s3_22) in the feedback (``k_2, k_3``)."""
    time_varying: bool
    """Time-varying bound ``k_c(t)`` (TVIBLF); ``False``: IBLF with the constant bound of
    ``[controller] iblf_bound``."""
    paper_rmse: tuple | None = None
    """The published RMSE of ``x - x_r`` per axis [m] (the paper's Table II for its laws), or ``None``."""
    description: str = ""
    """One line on the design (shown in the generated C header)."""
    build: Callable | None = None
    """The law: ``build(blocks: LawBlocks) -> LawTerms`` (:class:`fxtsym.laws.controllers.LawBlocks`)."""
    state: Callable | None = None
    """Size of the law's own state ``W`` (starts at 0, rate ``dW`` from the law) as ``state(scenario, m)``;
    ``None``: ``m l`` RBF weights for ``law = "nn"``, none otherwise."""
    bound: bool = False
    """Whether the fixed-time bounds of ``fxtsym tmax``/``design`` (Theorem 1 or 2, by :attr:`law`) apply to
    this law. Off unless the law says so (its claims should show it): then ``design`` refuses the law and no
    ``T_max`` is printed beside its runs."""
    inert: Callable | tuple = ()
    """Scenario paths (``table.key``) the law never reads, so a campaign runs their values once: a tuple, or
    ``inert(scenario) -> tuple``. ``controller.iblf_bound`` is added for a time-varying law."""
    plugin: str = ""
    """The plugin that registered it (:attr:`fxtsym.plugins.Plugin.name`), ``""`` for a direct call."""
    source: str = ""
    """``file:line`` of the law function (for messages)."""

    @property
    def nn(self) -> bool:
        """Whether the law carries the RBF network and its weights ``W``."""
        return self.law == "nn"

    def state_size(self, scenario, m: int) -> int:
        """Entries of the law's state ``W`` for ``scenario`` with ``m`` task axes.

        Parameters
        ----------
        scenario : fxtsym.config.Scenario
        m : int

        Returns
        -------
        int
        """
        if self.state is not None:
            return int(self.state(scenario, m))
        return m * scenario.nn.nodes if self.nn else 0


#: every registered controller by name, in registration order (read it through :func:`specs`)
REGISTRY: dict[str, ControllerSpec] = plugins.track({})


def _where(fn) -> str:
    try:
        return f"{inspect.getsourcefile(fn)}:{inspect.getsourcelines(fn)[1]}"
    except (TypeError, OSError):
        return getattr(fn, "__qualname__", repr(fn))


def register(s: ControllerSpec) -> ControllerSpec:
    """Add ``s`` to the registry.

    Parameters
    ----------
    s : ControllerSpec
        The new controller; its name must be new, its ``build`` callable.

    Returns
    -------
    ControllerSpec
        ``s`` as registered (with its plugin and source).

    Raises
    ------
    ValueError
        A name registered already (naming both sources), a bad name, kind or build function.
    """
    from dataclasses import replace

    if not isinstance(s, ControllerSpec):
        raise ValueError(f"register takes a ControllerSpec, got {type(s).__name__}")
    if not (isinstance(s.name, str) and s.name and all(c.isalnum() or c in "-_" for c in s.name)
            and s.name[0].isalpha()):
        raise ValueError(f"law name must start with a letter and hold letters, digits, '-' and '_' only "
                         f"(it names files and C symbols), got {s.name!r}")
    if s.law not in KINDS:
        raise ValueError(f"law {s.name!r}: kind must be one of {', '.join(KINDS)}, got {s.law!r}")
    if not callable(s.build):
        raise ValueError(f"law {s.name!r}: build must be a function build(blocks) -> LawTerms, got {s.build!r}")
    for what, text in (("title", s.title), ("description", s.description)):
        # they go into generated C comments, Makefiles and CMake files: one plain line
        if not isinstance(text, str) or len(text) > 200 or any(c in text for c in "\n\r\t\\\"`$") \
                or "*/" in text or "/*" in text or "{{" in text or "}}" in text or not text.isprintable():
            raise ValueError(f"law {s.name!r}: {what} must be one printable line of at most 200 characters "
                             f"without quotes, backslashes, '$', '/*', '*/', '{{{{' or '}}}}', got {text!r}")
    if s.paper_rmse is not None and not (len(s.paper_rmse) >= 1
                                         and all(isinstance(v, float) and v > 0 and v < float("inf")
                                                 for v in s.paper_rmse)):
        raise ValueError(f"law {s.name!r}: published_rmse must be finite positive numbers, one per task axis, "
                         f"got {s.paper_rmse!r}")
    if s.state is not None and not callable(s.state):
        raise ValueError(f"law {s.name!r}: state must be a function state(scenario, m) -> int or None")
    plugins.load_entry_points()  # installed plugins first: a clash is then the newcomer's
    p = plugins.current()
    s = replace(s, plugin=s.plugin or (p.name if p else ""), source=s.source or _where(s.build))
    old = REGISTRY.get(s.name)
    if old is not None:
        raise ValueError(f"law {s.name!r} is registered twice: by {s.source} and before by {old.source}")
    REGISTRY[s.name] = s
    plugins.note("law", s.name)
    return s


def law(name: str, *, title: str | None = None, kind: str = "model", fixed_time: bool = True,
        time_varying: bool = True, description: str = "", published_rmse=None, state=None, bound: bool = False,
        inert=()):
    """Decorator: register the decorated function as the control law ``name``.

    ::

        @fxtsym.law("fxt-smc", title="FxTTVIBLF+SMC", kind="model", bound=False)
        def fxt_smc(b: fxtsym.LawBlocks) -> fxtsym.LawTerms:
            return fxtsym.LawTerms(u=b.model_compensation() + b.feedback() - 2.0 * b.smooth_sign(b.z2))

    Parameters
    ----------
    name : str
        The law's name on the command line and in files.
    title : str, optional
        Label in tables and figures (default ``name``).
    kind : {"model", "nn"}
        :attr:`ControllerSpec.law`.
    fixed_time, time_varying : bool
        :attr:`ControllerSpec.fixed_time`, :attr:`ControllerSpec.time_varying`.
    description : str
        One line (the generated C header shows it).
    published_rmse : sequence of float, optional
        :attr:`ControllerSpec.paper_rmse`.
    state : callable, optional
        :attr:`ControllerSpec.state`.
    bound : bool
        :attr:`ControllerSpec.bound`.
    inert : tuple or callable
        :attr:`ControllerSpec.inert`.

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.
    """
    def deco(fn):
        register(ControllerSpec(name, title or name, kind, bool(fixed_time), bool(time_varying),
                                None if published_rmse is None else tuple(float(v) for v in published_rmse),
                                description, fn, state, bool(bound),
                                inert if callable(inert) else tuple(inert)))
        return fn

    return deco


def specs() -> dict:
    """Every registered controller, by name, in registration order (installed plugins loaded first).

    Returns
    -------
    dict of str to ControllerSpec
        A copy: registering later does not change it.
    """
    plugins.load_entry_points()
    return dict(REGISTRY)


def bounded() -> tuple:
    """The laws the fixed-time bounds of ``tmax`` and ``design`` apply to: fixed-time, time-varying, and declaring
    that the theorem of their kind holds (:attr:`ControllerSpec.bound`).

    Returns
    -------
    tuple of str
    """
    return tuple(n for n, s in specs().items() if s.fixed_time and s.time_varying and s.bound)


def names() -> tuple:
    """The registered controller names, in registration order.

    Returns
    -------
    tuple of str
    """
    return tuple(specs())


def spec(name: str) -> ControllerSpec:
    """The registered controller ``name``.

    Parameters
    ----------
    name : str
        A registered name (:func:`names`).

    Returns
    -------
    ControllerSpec

    Raises
    ------
    KeyError
        Naming the known controllers.
    """
    known = specs()
    try:
        return known[name]
    except (KeyError, TypeError):
        raise KeyError(f"controller must be one of {', '.join(known) or '(none registered)'}, got {name!r}") from None


def inert_paths(name: str, scenario=None) -> tuple:
    """Scenario paths that cannot change the runs of controller ``name`` (a campaign runs them once).

    What the law declares (:attr:`ControllerSpec.inert`), and ``controller.iblf_bound`` for a time-varying
    law (the engine reads it for IBLF only). ``tests/test_registry.py`` checks each against a run.

    Parameters
    ----------
    name : str
        A registered name.
    scenario : fxtsym.config.Scenario, optional
        Passed to a callable :attr:`ControllerSpec.inert`.

    Returns
    -------
    tuple of str
        Dotted ``table.key`` paths.
    """
    s = spec(name)
    out = list(s.inert(scenario) if callable(s.inert) else s.inert)
    if s.time_varying and "controller.iblf_bound" not in out:
        out.append("controller.iblf_bound")
    return tuple(out)
