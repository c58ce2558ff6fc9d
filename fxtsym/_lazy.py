"""Lazy public names (PEP 562) for the packages whose submodules are heavy (SymPy, CasADi, matplotlib).

``import fxtsym`` and ``fxtsym --help`` import none of them; a name is imported from its module on first
access and then kept in the package's namespace, so later accesses are plain lookups (issue 20).
"""
from __future__ import annotations

import importlib
import importlib.util
import sys

__all__ = ["attach"]


def attach(package: str, table: dict, computed: dict | None = None) -> tuple:
    """The ``__getattr__`` and ``__dir__`` of ``package`` for the names of ``table``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : dict
        Public name -> the module that defines it, or ``(module, attribute)`` where the attribute is named
        otherwise there.
    computed : dict, optional
        Public name -> a function of no arguments that gives its value (e.g. ``__version__``).

    Returns
    -------
    tuple
        ``(__getattr__, __dir__)``, to be bound at the package's top level.
    """
    computed = dict(computed or {})

    def __getattr__(name):
        """A public name of the package, imported (or computed) on its first access.

        Parameters
        ----------
        name : str

        Returns
        -------
        object

        Raises
        ------
        AttributeError
            ``name`` is neither a public name nor a submodule of the package.
        """
        if name in computed:
            value = computed[name]()
        elif name in table:
            where = table[name]
            mod, attr = where if isinstance(where, tuple) else (where, name)
            value = getattr(importlib.import_module(mod), attr)
        elif not name.startswith("__") and importlib.util.find_spec(f"{package}.{name}") is not None:
            # a subpackage or module (``fxtsym.sim`` after ``import fxtsym``): an eager ``__init__`` made them
            # attributes as a side effect, and scripts rely on it
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        vars(sys.modules[package])[name] = value  # later accesses do not come here
        return value

    def __dir__():
        """The package's names with the lazy ones (for completion).

        Returns
        -------
        list of str
        """
        return sorted(set(vars(sys.modules[package])) | set(table) | set(computed))

    return __getattr__, __dir__
