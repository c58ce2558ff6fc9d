"""The claim registry: ``@fxtsym.claim(...)`` on a check function registers one claim of a plugin.

A claim is one decorated function::

    @fxtsym.claim("s3_5", section="III", summary="rho of (s3_4)",
                  latex=r"\\rho _i=...", printed=printed_rho)
    def check_s3_5(printed, ctx):
        ...

Every plugin (the paper's, a user's) registers on the one live :data:`REGISTRY`, and each claim is
attributed to the plugin being imported when it registers (:func:`fxtsym.plugins.current`), or to the
plugin that declared its module lazily (:func:`claim_modules`). Within a plugin, catalogue order is
registration order (the paper's package imports its topic modules in the paper's order); across plugins,
the installed (entry-point) plugins come first, then the others in load order, then claims registered by
code outside any plugin. ``printed`` is the transcription itself, or a function of no arguments that
returns it (called each time the catalogue is built, so import stays cheap and a caller that mutates a
claim's object cannot leak it into the next catalogue).

This module is light on purpose (no NumPy, SymPy or :mod:`fxtsym.verify` at import): a plugin's
``__init__`` calls :func:`claim_modules` on every command, ``fxtsym simulate`` included, and the claim
modules themselves are imported only when the verifier builds its catalogue (:func:`load_claim_modules`).
"""
from __future__ import annotations

import functools
import importlib
import importlib.util
import os
import sys
import traceback
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

__all__ = ["SEP", "DuplicateClaimError", "Registry", "claim", "certificate", "claim_modules", "load_claim_modules",
           "REGISTRY", "RESERVED_PREFIX"]

#: separates verbatim fragments of the .tex in ``Claim.latex``
SEP = " ... "

#: id prefix of the engine's design claims (:mod:`fxtsym.claims.design`); a plugin's claim may not use it
RESERVED_PREFIX = "design."


class DuplicateClaimError(ValueError):
    """A claim id registered twice (ids must be unique: reports and ``--only`` key on them)."""


def _where(fn) -> str:
    """``file:line`` of a function's definition (what a duplicate's message names)."""
    code = getattr(fn, "__code__", None) or getattr(getattr(fn, "func", None), "__code__", None)
    name = getattr(fn, "__qualname__", None) or repr(fn)
    return f"{name} at {code.co_filename}:{code.co_firstlineno}" if code is not None else name


#: plugins whose lazily declared claim modules are being imported (innermost last)
_OWNERS: list = []


def _owner():
    """The plugin a registration happening now belongs to (``None``: code outside any plugin)."""
    if _OWNERS:
        return _OWNERS[-1]
    from fxtsym import plugins

    return plugins.current()


def _note(owner, kind: str, name: str) -> None:
    """Record the registration on its plugin (:attr:`fxtsym.plugins.Plugin.registered`)."""
    from fxtsym import plugins

    if owner is None:
        return
    if owner is plugins.current():
        plugins.note(kind, name)
    else:  # a lazily imported claim module: its plugin is no longer being imported
        owner.registered.append(f"{kind}:{name}")


def _label(owner) -> str:
    return f"plugin {owner.name}" if owner is not None else "code outside any plugin"


def _plugin_of_module(module: str):
    """The loaded plugin whose package holds ``module`` (the longest matching name), or ``None``.

    A claim registered while no plugin was being imported (a plugin's claim module imported directly, as a
    test does, before the installed plugins load) is still its plugin's.
    """
    from fxtsym import plugins

    best = None
    for p in plugins.loaded():
        if (module == p.name or module.startswith(p.name + ".")) and (best is None or len(p.name) > len(best.name)):
            best = p
    return best


@dataclass(frozen=True)
class _Entry:
    id: str
    section: str
    latex: str
    printed: Any
    check: Callable
    summary: str
    owner: Any = None  # the fxtsym.plugins.Plugin that registered it, or None
    attributed: bool = False  # on a registry of plugins' claims (else the engine's own: no plugin)

    def plugin(self):
        """The plugin it belongs to: the one registering it, else the loaded one whose package holds its check."""
        if self.owner is not None or not self.attributed:
            return self.owner
        return _plugin_of_module(getattr(self.check, "__module__", None) or "")

    def build(self):
        from fxtsym.verify import Claim  # here, not at import: registering stays light

        lazy = isinstance(self.printed, (types.FunctionType, functools.partial))
        p = self.plugin()
        return Claim(self.id, self.section, self.latex, self.printed() if lazy else self.printed,
                     self.check, self.summary, p.name if p is not None else "")

    def describe(self) -> str:
        return f"{_label(self.plugin())} ({_where(self.check)})"


class Registry:
    """An ordered set of claims, filled by the :meth:`claim` decorator.

    Parameters
    ----------
    reserved : str, optional
        An id prefix this registry refuses (the plugins' registry refuses :data:`RESERVED_PREFIX`,
        which the report and ``--only design`` take for the engine's design claims).
    attributed : bool, optional
        Attribute each claim to the plugin registering it (the plugins' registry); the engine's own
        registries (the design claims) are not.
    """

    def __init__(self, *, reserved: str | None = None, attributed: bool = False):
        self._entries: dict[str, _Entry] = {}
        self._specs: dict[str, tuple] = {}  # id -> (spec, owner)
        self._reserved = reserved
        self._attributed = attributed

    def certificate(self, claim_id: str) -> Callable:
        """Decorator registering the certification spec of claim ``claim_id`` (beside its check).

        The decorated function takes the printed object (or a planted error in its place) and returns
        the :class:`fxtsym.certify.Problem` (or a list of them) stating the claim on its domain, or a
        :class:`fxtsym.certify.NotApplicable` saying why branch and bound does not apply.

        Parameters
        ----------
        claim_id : str
            The claim's id (registered before or after: specs are looked up when certifying).

        Returns
        -------
        callable
            A decorator returning its argument unchanged.

        Raises
        ------
        DuplicateClaimError
            If ``claim_id`` already has a spec (the message names both).
        TypeError
            If ``claim_id`` is not a non-empty string, or the decorated object is not callable.
        """
        if not (isinstance(claim_id, str) and claim_id):
            raise TypeError(f"@certificate needs a claim id (a non-empty string), got {claim_id!r}")

        def register(spec: Callable) -> Callable:
            if not callable(spec):
                raise TypeError(f"claim {claim_id!r}: @certificate decorates a spec function, got {spec!r}")
            owner = _owner() if self._attributed else None
            if claim_id in self._specs:
                old, old_owner = self._specs[claim_id]
                if old_owner is None and self._attributed:
                    old_owner = _plugin_of_module(getattr(old, "__module__", None) or "")
                raise DuplicateClaimError(
                    f"claim id {claim_id!r} has two certification specs: by {_label(old_owner)} ({_where(old)}) "
                    f"and by {_label(owner)} ({_where(spec)})")
            self._specs[claim_id] = (spec, owner)
            _note(owner, "certificate", claim_id)
            return spec

        return register

    def specs(self) -> dict:
        """The certification specs, ``id -> spec(printed)``.

        Returns
        -------
        dict
        """
        return {k: spec for k, (spec, _) in self._specs.items()}

    def claim(self, claim_id: str, *, section: str, latex: str | Sequence[str], printed: Any,
              summary: str = "") -> Callable:
        """Decorator registering the decorated check function as claim ``claim_id``.

        Parameters
        ----------
        claim_id : str
            The paper's ``\\label`` (``s3_7``), ``label.part`` (``s3_111.rho``) or a
            documented id (``sec4.M``); unique.
        section : str
            Where the formula is printed (``II-A``, ``III``, ``Table I``).
        latex : str or sequence of str
            The formula as printed, verbatim from the .tex; several fragments (the
            formula and the text that states it) are joined with :data:`SEP`.
        printed : object or callable
            The transcription (SymPy expression, matrix, tuple, number), uncorrected;
            or a function of no arguments returning it.
        summary : str, optional
            One line saying what is claimed.

        Returns
        -------
        callable
            A decorator that registers its argument ``check(printed, ctx) -> Result``
            and returns it unchanged.

        Raises
        ------
        DuplicateClaimError
            If ``claim_id`` is already registered (the message names both registrations: plugin,
            function, file and line).
        TypeError
            If ``claim_id``, ``section`` or ``latex`` is not a non-empty string (sequence),
            or the decorated object is not callable.
        ValueError
            If ``claim_id`` starts with the registry's reserved prefix.
        """
        if not (isinstance(claim_id, str) and claim_id):
            raise TypeError(f"claim id must be a non-empty string, got {claim_id!r}")
        if self._reserved and claim_id.startswith(self._reserved):
            raise ValueError(f"claim id {claim_id!r}: the prefix {self._reserved!r} is reserved for the engine's "
                             f"design claims")
        if not (isinstance(section, str) and section):
            raise TypeError(f"claim {claim_id!r}: section must be a non-empty string, got {section!r}")
        fragments = [latex] if isinstance(latex, str) else list(latex)
        if not fragments or not all(isinstance(f, str) and f.strip() for f in fragments):
            raise TypeError(f"claim {claim_id!r}: latex must be a non-empty string or strings, got {latex!r}")

        def register(check: Callable) -> Callable:
            if not callable(check):
                raise TypeError(f"claim {claim_id!r}: @claim decorates a check function, got {check!r}")
            owner = _owner() if self._attributed else None
            if claim_id in self._entries:  # checked here, with the new function in hand, to name both files
                raise DuplicateClaimError(f"claim id {claim_id!r} is registered twice: by "
                                          f"{self._entries[claim_id].describe()} and by {_label(owner)} "
                                          f"({_where(check)})")
            self._entries[claim_id] = _Entry(claim_id, section, SEP.join(fragments), printed, check, summary, owner,
                                             self._attributed)
            _note(owner, "claim", claim_id)
            return check

        return register

    def _ordered(self) -> list:
        """Entries grouped by plugin: entry-point plugins, then the others in load order, then code's."""
        from fxtsym import plugins

        loaded = list(plugins.loaded())
        rank = {id(p): (0 if p.origin.startswith("entry point") else 1, i) for i, p in enumerate(loaded)}
        far = (2, 0)
        entries = list(self._entries.values())
        pos = {e.id: i for i, e in enumerate(entries)}

        def key(e):
            p = e.plugin()
            return rank.get(id(p), far if p is None else (1, len(loaded))), pos[e.id]

        return sorted(entries, key=key)

    def ids(self) -> list:
        """Registered ids in catalogue order.

        Returns
        -------
        list of str
        """
        return [e.id for e in self._ordered()]

    def claims(self) -> list:
        """Build the catalogue.

        Returns
        -------
        list of fxtsym.verify.Claim
            One per registered id, in catalogue order (grouped by plugin, registration order within
            one), each with its printed object freshly built.
        """
        return [e.build() for e in self._ordered()]


#: the plugins' claims (the paper's and every user's), filled when their claim modules are imported
REGISTRY = Registry(reserved=RESERVED_PREFIX, attributed=True)


def _track(registry: Registry) -> None:
    """A failed plugin's claims are rolled back with its other registrations (:func:`fxtsym.plugins.track`)."""
    from fxtsym import plugins

    plugins.track(registry._entries)
    plugins.track(registry._specs)


_track(REGISTRY)
#: ``@claim(id, section=..., latex=..., printed=..., summary=...)`` on :data:`REGISTRY` (``fxtsym.claim``)
claim = REGISTRY.claim
#: ``@certificate(id)`` on :data:`REGISTRY`: the claim's certification spec (``fxtsym.certificate``)
certificate = REGISTRY.certificate


@dataclass
class _Pending:
    ref: str  # a module name or an absolute .py path
    owner: Any  # the plugin that declared it
    declared: str  # file:line of the claim_modules call
    state: str = "pending"  # pending -> loading -> done | failed
    error: Exception | None = None


#: claim modules declared by :func:`claim_modules`, in declaration order
_PENDING: list = []


def claim_modules(*modules: str) -> None:
    """Declare modules that register claims, imported only when the verifier builds its catalogue.

    A plugin's ``__init__`` calls this instead of importing its claim modules, so commands that check no
    claim (``fxtsym simulate``, ``reproduce``, ...) never pay for them. Each claim they register is
    attributed to the plugin that declared them.

    Parameters
    ----------
    *modules : str
        Module names (``my_lab.claims``; a leading ``.`` is relative to the calling module's package) or
        ``.py`` files (relative to the calling file's directory).

    Raises
    ------
    TypeError
        If a module is not a non-empty string.
    ValueError
        If a ``.py`` file does not exist, or a relative name has no package to be relative to.
    """
    frame = sys._getframe(1)
    g = frame.f_globals
    declared = f"{frame.f_code.co_filename}:{frame.f_lineno}"
    owner = _owner()
    for m in modules:
        if not (isinstance(m, str) and m.strip()):
            raise TypeError(f"claim_modules takes module names or .py files, got {m!r} ({declared})")
        m = m.strip()
        if m.endswith(".py") or os.sep in m or "/" in m:
            path = Path(m).expanduser()
            if not path.is_absolute():
                path = Path(g.get("__file__") or ".").resolve().parent / path
            if not path.is_file():
                raise ValueError(f"claim_modules: claim module file {m!r} not found ({path}; {declared})")
            ref = str(path.resolve())
        elif m.startswith("."):
            package = g.get("__package__") or ""
            if not package:
                raise ValueError(f"claim_modules: relative module {m!r} outside a package ({declared})")
            ref = importlib.util.resolve_name(m, package)
        else:
            ref = m
        if not any(p.ref == ref for p in _PENDING):
            _PENDING.append(_Pending(ref, owner, declared))


def _import_file(path: str):
    import hashlib

    name = "fxtsym_claims_" + "".join(c if c.isalnum() else "_" for c in Path(path).stem) + "_" + \
        hashlib.sha256(path.encode()).hexdigest()[:8]
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


def _failure(p: _Pending, exc: BaseException):
    """The :class:`fxtsym.plugins.PluginError` of a claim module that did not import."""
    from fxtsym.plugins import PluginError

    frames = traceback.extract_tb(exc.__traceback__)
    # the innermost frame outside the engine: where the plugin's code broke (a duplicate's decorator line)
    engine = str(Path(__file__).resolve().parents[1])
    inside = [f for f in frames if not str(Path(f.filename).resolve()).startswith(engine + os.sep)
              and "importlib" not in f.filename] or frames[-1:]
    where = f" at {inside[-1].filename}:{inside[-1].lineno}" if inside else ""
    who = f"plugin {p.owner.label}" if p.owner is not None else "code outside any plugin"
    return PluginError(f"{who}: claim module {p.ref!r} (declared at {p.declared}) failed to load{where}: "
                       f"{type(exc).__name__}: {exc}")


def load_claim_modules() -> None:
    """Import every claim module declared by :func:`claim_modules` and not imported yet (installed
    plugins loaded first).

    Raises
    ------
    fxtsym.plugins.PluginError
        A claim module that does not import or registers something invalid (a duplicate id: the message
        names the id and both registrations); raised again on every later call.
    """
    from fxtsym import plugins

    plugins.load_entry_points()
    for p in list(_PENDING):  # a claim module may declare more: they are appended and loaded in turn
        if p.state == "failed":
            raise p.error
        if p.state != "pending":
            continue
        p.state = "loading"
        _OWNERS.append(p.owner)
        try:
            if p.ref.endswith(".py") and os.path.isabs(p.ref):
                _import_file(p.ref)
            else:
                importlib.import_module(p.ref)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 -- a plugin's error is the user's, shown in one line
            p.state, p.error = "failed", _failure(p, exc)
            raise p.error from None
        finally:
            _OWNERS.pop()
        p.state = "done"
    if any(p.state == "pending" for p in _PENDING):  # declared while loading the others
        load_claim_modules()
