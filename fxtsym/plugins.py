"""Plugins: the way a design (the paper's, or a researcher's own) enters fxtsym.

A plugin is a Python module, package or file that, when imported, registers what it brings through the
public API: control laws (:func:`fxtsym.law`), claims with their certificate domains (:func:`fxtsym.claim`,
:func:`fxtsym.certificate`) and barriers (:func:`fxtsym.register_barrier`). Nothing else is special about
it; the paper itself is such a plugin (the distribution's entry point ``fxtsym.plugins``).

Three ways in, all through :func:`load`:

* ``--plugin MODULE_OR_FILE`` on every command (repeatable);
* ``[plugins] modules = [...]`` in a scenario or campaign file (paths relative to that file);
* the entry-point group ``fxtsym.plugins`` of installed distributions, loaded once, on the first use of a
  registry (:func:`load_entry_points`; ``FXTSYM_ENTRY_POINTS=0`` turns it off).

Loading is idempotent (one plugin named twice is imported once) and every failure is a
:class:`PluginError` (a ``ValueError``: exit 2 on the command line) that names the plugin, its file and
what broke, never the plugin's traceback. Each loaded plugin keeps the hash of the files it consists of
(its own and the local modules it imported), which the simulator and C caches key on
(:func:`fingerprint`), and :func:`refs` says what a worker process must load to see the same registries.
"""
from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import os
import sys
import traceback
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Plugin", "PluginError", "load", "load_all", "load_entry_points", "loaded", "refs", "fingerprint",
           "current", "absolute_refs", "track", "ENTRY_POINT_GROUP"]

#: the entry-point group of installed plugins
ENTRY_POINT_GROUP = "fxtsym.plugins"


class PluginError(ValueError):
    """A plugin that cannot be loaded or registers something invalid (names the plugin and its file)."""


@dataclass
class Plugin:
    """One loaded plugin.

    Attributes
    ----------
    name : str
        The import name (file plugins: ``fxtsym_plugin_<stem>_<hash>``).
    ref : str
        What was asked for: a module name or an absolute file path.
    origin : str
        Where it was named (``--plugin``, ``[plugins] modules`` of a file, an entry point).
    files : tuple of str
        Its source files: the module or package, and the local modules it imported (not the
        standard library, not installed distributions, not fxtsym).
    digest : str
        SHA-256 over :attr:`files` (path and content).
    registered : list of str
        What it registered (``law:fxt-smc``, ``claim:s3_7``, ``barrier:log``), in order.
    """

    name: str
    ref: str
    origin: str
    files: tuple = ()
    digest: str = ""
    registered: list = field(default_factory=list)

    @property
    def label(self) -> str:
        """``ref`` as a user wrote it, with its file where that differs."""
        f = self.files[0] if self.files else ""
        return self.ref if (not f or f == self.ref) else f"{self.ref} ({f})"


_LOADED: dict[str, Plugin] = {}  # by ref
_STACK: list[Plugin] = []  # plugins being imported (registrations are attributed to the innermost)
_EP = {"state": "new"}  # entry points: new -> loading -> done


def current() -> Plugin | None:
    """The plugin whose import is running (registrations are attributed to it), or ``None``.

    Returns
    -------
    Plugin or None
    """
    return _STACK[-1] if _STACK else None


def note(kind: str, name: str) -> None:
    """Record that the running plugin registered ``kind:name`` (called by the registries).

    Parameters
    ----------
    kind : str
        ``"law"``, ``"claim"``, ``"certificate"`` or ``"barrier"``.
    name : str
    """
    p = current()
    if p is not None:
        p.registered.append(f"{kind}:{name}")


def _site_roots() -> tuple:
    import sysconfig

    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix}
    for k in ("stdlib", "platstdlib", "purelib", "platlib"):
        with contextlib.suppress(KeyError):
            roots.add(sysconfig.get_paths()[k])
    roots.add(str(Path(__file__).resolve().parent))  # fxtsym itself: its sources are keyed separately
    return tuple(str(Path(r).resolve()) for r in roots if r)


def _local_files(before: set, main: list, own=()) -> tuple:
    """``main`` and the source files of the modules imported since ``before`` that are the user's own, or that
    lie in the plugin's own package directories ``own`` (an installed plugin is in site-packages)."""
    roots = _site_roots()
    own = tuple(str(Path(o).resolve()) + os.sep for o in own)
    out = list(main)
    for name in sorted(set(sys.modules) - before):
        f = getattr(sys.modules.get(name), "__file__", None)
        if not f or not f.endswith(".py"):
            continue
        f = str(Path(f).resolve())
        if f not in out and (f.startswith(own) or not any(f.startswith(r + os.sep) for r in roots)):
            out.append(f)
    return tuple(out)


def _digest(files) -> str:
    h = hashlib.sha256()
    for f in files:
        h.update(f.encode())
        with contextlib.suppress(OSError):
            h.update(Path(f).read_bytes())
    return h.hexdigest()


def _is_path(ref: str) -> bool:
    return ref.endswith(".py") or os.sep in ref or "/" in ref or Path(ref).is_dir()


def _where(exc: BaseException, files) -> str:
    """``file:line`` of the innermost frame of ``exc`` inside ``files`` (else the innermost); a SyntaxError's own."""
    if isinstance(exc, SyntaxError) and exc.filename:
        return f"{exc.filename}:{exc.lineno}"
    frames = traceback.extract_tb(exc.__traceback__)
    inside = [f for f in frames if str(Path(f.filename).resolve()) in set(files)] or frames[-1:]
    return f"{inside[-1].filename}:{inside[-1].lineno}" if inside else ""


def load(ref: str, *, origin: str = "--plugin", base: str | os.PathLike | None = None) -> Plugin:
    """Import plugin ``ref`` once (a module name, a ``.py`` file or a package directory).

    Parameters
    ----------
    ref : str
        An importable module name (``my_lab.laws``) or a path (``laws.py``, ``plugins/my_pkg``).
    origin : str
        Where it was named, for messages (``--plugin``, ``[plugins] modules in FILE``, ``entry point X``).
    base : path-like, optional
        Directory relative paths are taken from (the directory of the file that names them).

    Returns
    -------
    Plugin

    Raises
    ------
    PluginError
        ``ref`` is not a string, the file or module does not exist, or importing it raised (the message
        names the plugin, the file and line, and the exception).
    """
    if not isinstance(ref, str) or not ref.strip():
        raise PluginError(f"{origin}: a plugin must be a module name or a .py file, got {ref!r}")
    ref = ref.strip()
    load_entry_points()  # the installed plugins first: a name clash is then blamed on the newcomer
    if _is_path(ref):
        path = Path(ref).expanduser()
        if not path.is_absolute():
            path = Path(base or ".") / path
        path = path.resolve()
        key = str(path)
        if key in _LOADED:
            return _LOADED[key]
        target = path / "__init__.py" if path.is_dir() else path
        if not target.is_file():
            raise PluginError(f"{origin}: plugin file {ref!r} not found ({target})")
        if target.suffix != ".py":
            raise PluginError(f"{origin}: plugin {ref!r} must be a .py file or a package directory")
        name = f"fxtsym_plugin_{path.stem if path.suffix else path.name}_{hashlib.sha256(key.encode()).hexdigest()[:8]}"
        name = "".join(c if c.isalnum() or c == "_" else "_" for c in name)
        spec = importlib.util.spec_from_file_location(
            name, target, submodule_search_locations=[str(path)] if path.is_dir() else None)
        plugin = Plugin(name, key, origin, (str(target),))
        return _run(plugin, lambda: _exec_spec(spec, name), own=(str(path),) if path.is_dir() else (),
                    path_dir=str(path.parent))
    if ref in _LOADED:
        return _LOADED[ref]
    try:
        spec = importlib.util.find_spec(ref)  # imports the parent packages of a dotted name: their code runs
    except (ImportError, ValueError) as exc:
        raise PluginError(f"{origin}: plugin module {ref!r} cannot be found: {exc}") from None
    except Exception as exc:  # noqa: BLE001 -- a parent package of the plugin raised
        where = _where(exc, ())
        raise PluginError(f"{origin}: plugin module {ref!r}: importing its package failed"
                          f"{' at ' + where if where else ''}: {type(exc).__name__}: {exc}") from None
    if spec is None:
        raise PluginError(f"{origin}: plugin module {ref!r} is not importable (no such module on sys.path; "
                          f"a file needs its path, e.g. ./{ref.replace('.', '/')}.py)")
    main = [str(Path(spec.origin).resolve())] if spec.origin and spec.origin.endswith(".py") else []
    # a package: the modules of it that its import loads are its source (claim modules declared lazily are
    # not: they do not build a law)
    plugin = Plugin(ref, ref, origin, tuple(main))
    return _run(plugin, lambda: importlib.import_module(ref), own=tuple(spec.submodule_search_locations or ()))


def _exec_spec(spec, name):
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return module


def _run(plugin: Plugin, importer, own=(), path_dir=None) -> Plugin:
    before = set(sys.modules)
    marks = _marks()
    _STACK.append(plugin)
    # a file plugin imports the modules beside it as a script would (its directory first on the path)
    added = path_dir is not None and path_dir not in sys.path
    if added:
        sys.path.insert(0, path_dir)
    # a plugin's folder is the user's: no __pycache__ written beside their files by importing them
    dont_write, sys.dont_write_bytecode = sys.dont_write_bytecode, True
    try:
        importer()
    except PluginError as exc:  # a nested plugin's own error: keep its words, say who named it
        _rollback(marks, before)
        raise PluginError(f"plugin {plugin.label} (named by {plugin.origin}): {exc}") from None
    except (Exception, SystemExit) as exc:  # noqa: BLE001 -- a plugin's error is the user's, shown in one line
        _rollback(marks, before)
        where = _where(exc, plugin.files)
        raise PluginError(f"plugin {plugin.label} (named by {plugin.origin}) failed to load"
                          f"{' at ' + where if where else ''}: {type(exc).__name__}: {exc}") from None
    finally:
        _STACK.pop()
        sys.dont_write_bytecode = dont_write
        if added and path_dir in sys.path:
            sys.path.remove(path_dir)
    plugin.files = _local_files(before, list(plugin.files), own)
    plugin.digest = _digest(plugin.files)
    _LOADED[plugin.ref] = plugin
    return plugin


def absolute_refs(refs, here) -> list:
    """``refs`` with every relative path made absolute against directory ``here`` (module names kept).

    A scenario's ``[plugins] modules`` are relative to its file; stored absolute, a copy of the scenario
    (a campaign run, a worker, a designed scenario) finds the same files.

    Parameters
    ----------
    refs : list
        As read from the file (non-strings are kept for the validation to report).
    here : path-like

    Returns
    -------
    list
    """
    here = Path(here).resolve()
    return [str((here / r).expanduser().resolve()) if isinstance(r, str) and r.strip() and _is_path(r.strip())
            and not Path(r.strip()).expanduser().is_absolute() else r for r in refs]


_TRACKED: list = []  # the registries' dicts (laws, claims, certificates, barriers), each registered by its module


def track(registry: dict) -> dict:
    """Let a failed plugin's rollback see ``registry`` (a registry module calls this on its own dict, so that
    this module imports none of them).

    Parameters
    ----------
    registry : dict
        Keys are what plugins register.

    Returns
    -------
    dict
        ``registry`` itself.
    """
    if not any(r is registry for r in _TRACKED):
        _TRACKED.append(registry)
    return registry


def _marks() -> list:
    """How full the tracked registries are (what a failed plugin's rollback returns to)."""
    return [(r, set(r)) for r in _TRACKED]


def _rollback(marks: list, modules: set) -> None:
    """Remove what a plugin registered before its import failed, and the modules it imported: fixed and
    loaded again in the same process, it is not 'registered twice'."""
    for live, old in marks:
        for k in set(live) - old:
            del live[k]
    roots = _site_roots()
    for name in set(sys.modules) - modules:
        # only the user's own modules: an engine or library module imported on the way stays (imported
        # twice, it would hold a second copy of its registry)
        f = getattr(sys.modules[name], "__file__", None) or ""
        if name.startswith("fxtsym_plugin_") or (f and not str(Path(f).resolve()).startswith(
                tuple(r + os.sep for r in roots))):
            del sys.modules[name]


def load_all(refs, *, origin: str = "--plugin", base=None) -> list:
    """:func:`load` each of ``refs`` in order.

    Parameters
    ----------
    refs : iterable of str
    origin : str
    base : path-like, optional

    Returns
    -------
    list of Plugin

    Raises
    ------
    PluginError
    """
    if isinstance(refs, str):
        refs = [refs]
    return [load(r, origin=origin, base=base) for r in refs]


def load_entry_points() -> list:
    """Load every plugin of the entry-point group :data:`ENTRY_POINT_GROUP`, once per process.

    Called by the registries on their first use, so an installed plugin (the paper's) is there for every
    command and every worker without being named. ``FXTSYM_ENTRY_POINTS=0`` skips them (a bare engine).

    Returns
    -------
    list of Plugin
        The plugins loaded by this call (empty after the first).

    Raises
    ------
    PluginError
        An entry point that does not load (naming the distribution and the entry point).
    """
    if _EP["state"] != "new" or os.environ.get("FXTSYM_ENTRY_POINTS", "1") == "0":
        return []
    _EP["state"] = "loading"
    out = []
    try:
        for name, value, dist in _entry_point_index():
            out.append(load(value.split(":")[0], origin=f"entry point {name!r} of distribution {dist!r}"))
    finally:
        _EP["state"] = "done"
    return out


def _entry_point_index() -> list:
    """``(name, value, distribution)`` of every entry point of :data:`ENTRY_POINT_GROUP`, sorted by name.

    ``importlib.metadata`` reads the metadata of every installed distribution to find them (80 ms in a
    venv with the robot extras, on every command), so the answer is kept in the user cache under the
    modification times of the ``sys.path`` directories and of their distributions' ``entry_points.txt``:
    installing, removing or editing a distribution changes the stamp, and the next call scans again (a
    ``stat`` per distribution, 1-2 ms, against the scan's 80). Any cache trouble falls back to the scan.
    """
    import json

    from fxtsym._io import cache_dir

    stamp = []
    for p in sys.path:
        try:
            st = os.stat(p or ".")
        except OSError:
            continue
        # and each distribution's entry_points.txt: an in-place edit of one (``setup.py develop``, by hand)
        # leaves its directory's time as it was
        eps = []
        if os.path.isdir(p or "."):
            with contextlib.suppress(OSError), os.scandir(p or ".") as it:
                for d in it:
                    if d.name.endswith((".dist-info", ".egg-info")):
                        with contextlib.suppress(OSError):
                            eps.append([d.name, os.stat(os.path.join(d.path, "entry_points.txt")).st_mtime_ns])
        stamp.append([p, st.st_mtime_ns, st.st_ino, sorted(eps)])
    # one file per interpreter and path list (not per stamp: a changing working directory on the path
    # rewrites its file instead of adding one)
    key = hashlib.sha256(json.dumps([ENTRY_POINT_GROUP, sys.executable, sys.version, [s[0] for s in stamp]])
                         .encode()).hexdigest()[:32]
    path = cache_dir() / "entry-points" / f"{key}.json"
    try:
        data = json.loads(path.read_text())
        rows = data["rows"]
        if data["stamp"] == stamp and isinstance(rows, list) and all(
                isinstance(r, list) and len(r) == 3 and all(isinstance(x, str) for x in r) for r in rows):
            return [tuple(r) for r in rows]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    from importlib.metadata import entry_points

    rows = sorted(((ep.name, ep.value, getattr(getattr(ep, "dist", None), "name", "?"))
                   for ep in entry_points(group=ENTRY_POINT_GROUP)), key=lambda r: r[0])
    from fxtsym._io import write_text

    with contextlib.suppress(OSError):  # atomic (a reader sees a whole index or none); an unusable cache keeps none
        write_text(path, json.dumps({"stamp": stamp, "rows": [list(r) for r in rows]}))
    return rows


def loaded() -> tuple:
    """The loaded plugins, in load order.

    Returns
    -------
    tuple of Plugin
    """
    return tuple(_LOADED.values())


def refs() -> tuple:
    """What a worker process must :func:`load_all` to have this process's registries (entry points load
    by themselves there).

    Returns
    -------
    tuple of str
        Module names and absolute file paths, in load order, without the entry-point plugins.
    """
    return tuple(p.ref for p in _LOADED.values() if not p.origin.startswith("entry point"))


def fingerprint(names=None) -> str:
    """SHA-256 over the files of the loaded plugins (``names``: only those import names).

    Parameters
    ----------
    names : iterable of str, optional
        :attr:`Plugin.name` values; default every loaded plugin.

    Returns
    -------
    str
    """
    keep = None if names is None else set(names)
    h = hashlib.sha256()
    for p in _LOADED.values():
        if keep is None or p.name in keep:
            h.update(p.name.encode())
            h.update(p.digest.encode())
    return h.hexdigest()
