"""Template rendering: the hand-written C templates ship inside the package (``fxtsym/codegen/templates``).

Templates are found with :mod:`importlib.resources` (so an installed wheel or a
zip import works, not only the source tree) and listed as package data
(``codegen/templates/*.in``). A placeholder is ``{{name}}``; rendering refuses
a placeholder without a value and a value without a placeholder use is
allowed (one value dictionary serves every template).
"""
from __future__ import annotations

import re
from importlib import resources

from fxtsym.codegen._errors import ExportError

__all__ = ["TEMPLATE_PACKAGE", "template_names", "template_text", "render", "render_template"]

#: the package whose ``templates/`` folder holds the ``*.in`` files
TEMPLATE_PACKAGE = "fxtsym.codegen"

_PLACEHOLDER = re.compile(r"\{\{([A-Za-z_][A-Za-z0-9_]*)\}\}")


def _folder():
    return resources.files(TEMPLATE_PACKAGE).joinpath("templates")


def template_names() -> list:
    """Names of the shipped templates.

    Returns
    -------
    list of str
        Sorted file names ending in ``.in`` (e.g. ``"controller.c.in"``).
    """
    return sorted(p.name for p in _folder().iterdir() if p.name.endswith(".in"))


def template_text(name: str) -> str:
    """Text of one shipped template, read through :mod:`importlib.resources`.

    Parameters
    ----------
    name : str
        File name in ``fxtsym/codegen/templates`` (e.g. ``"controller.c.in"``).

    Returns
    -------
    str
        The template as UTF-8 text.

    Raises
    ------
    ExportError
        If no such template is shipped (names the ones that are).
    """
    res = _folder().joinpath(name)
    if not res.is_file():
        raise ExportError(f"C template {name!r} not found in package data {TEMPLATE_PACKAGE}/templates "
                          f"(shipped: {', '.join(template_names()) or 'none'}); reinstall fxtsym")
    return res.read_text(encoding="utf-8")


def render(text: str, values: dict) -> str:
    """Replace every ``{{key}}`` of ``text`` by ``str(values[key])``.

    Parameters
    ----------
    text : str
        Template text.
    values : dict
        Placeholder values.

    Returns
    -------
    str
        The rendered text.

    Raises
    ------
    KeyError
        A placeholder has no value.
    ValueError
        A ``{{`` that is not a well-formed placeholder is left.
    """
    def sub(m):
        key = m.group(1)
        if key not in values:
            raise KeyError(f"template placeholder {{{{{key}}}}} has no value")
        return str(values[key])

    out = _PLACEHOLDER.sub(sub, text)
    if "{{" in out:
        raise ValueError("malformed placeholder left in template (expected {{identifier}})")
    return out


def render_template(name: str, values: dict) -> str:
    """Render the shipped template ``name`` with ``values`` (acados_template's ``render_template`` shape).

    Parameters
    ----------
    name : str
        Template file name (see :func:`template_names`).
    values : dict
        Placeholder values.

    Returns
    -------
    str
        The rendered file.

    Raises
    ------
    ExportError
        Unknown template.
    KeyError
        A placeholder of the template has no value.
    """
    return render(template_text(name), values)
