"""``[plugins]``: the plugins a scenario needs (its own laws, barriers, claims; :mod:`fxtsym.plugins`).

A scenario that names a law or a barrier of a plugin says so here, so that every command and every
worker that reads the scenario loads the same code. Paths are relative to the file that names them;
:func:`fxtsym.config.load` stores them absolute.
"""
from __future__ import annotations

from dataclasses import dataclass

from fxtsym.config._base import raise_if, with_field_docs

__all__ = ["Plugins"]


@with_field_docs
@dataclass(frozen=True)
class Plugins:
    """The scenario's plugins (none by default; the installed ones, the paper's among them, always load)."""

    modules: tuple = ()
    """Module names or ``.py`` files (relative to the scenario file) imported before the scenario is read."""

    def __post_init__(self):
        mods = self.modules
        if isinstance(mods, (list, tuple)) and all(isinstance(m, str) and m.strip() for m in mods):
            object.__setattr__(self, "modules", tuple(m.strip() for m in mods))
        raise_if(self.problems())

    def problems(self) -> list:
        """Type problems of ``modules``.

        Returns
        -------
        list of str
            Messages naming ``[plugins] modules``.
        """
        m = self.modules
        if not isinstance(m, tuple) or not all(isinstance(x, str) and x for x in m):
            return [f"[plugins] modules must be a list of module names or .py files, got {m!r}"]
        if len(m) > 64:
            return [f"[plugins] modules: at most 64 plugins, got {len(m)}"]
        return []

    def load(self, base=None) -> list:
        """Load every module (idempotent: :func:`fxtsym.plugins.load`).

        Parameters
        ----------
        base : path-like, optional
            Directory of relative paths (default: the working directory; stored paths are absolute).

        Returns
        -------
        list of fxtsym.plugins.Plugin

        Raises
        ------
        fxtsym.plugins.PluginError
        """
        from fxtsym import plugins

        return plugins.load_all(self.modules, origin="[plugins] modules", base=base)
