"""Named barriers: the public extension API for plugins (``[barrier] name = "..."`` selects one).

A plugin calls :func:`register_barrier` with the barrier's text in the scenario file's symbols (``V`` in
:func:`fxtsym.blf.v_symbols`, or an ``integrand`` in ``delta, x_r, k_c`` / ``delta, x_r, k_l, k_u``); it
is checked at registration by the same conditions as a scenario's ``[barrier] V`` or ``integrand``.
The registry is live: :func:`barriers` and the scenario check read it when called, so a barrier
registered after ``import fxtsym`` is seen by every later scenario (nothing keeps a snapshot of it).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from types import MappingProxyType

from fxtsym import plugins

__all__ = ["BarrierEntry", "register_barrier", "barriers", "lookup_barrier"]

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.\-]*")
_REGISTRY: dict = plugins.track({})


@dataclass(frozen=True)
class BarrierEntry:
    """One registered barrier.

    Attributes
    ----------
    name : str
        Its name (``[barrier] name``).
    form : str
        ``"V"`` (given as V itself) or ``"integrand"`` (the integrand of (s3_2)).
    text : str
        The SymPy text, in the symbols of the scenario file.
    asymmetric : bool
        Whether it is written in the asymmetric bounds ``k_l, k_u`` (else ``k_c``).
    description : str
        What it is, in words.
    """

    name: str
    form: str
    text: str
    asymmetric: bool
    description: str = ""

    @property
    def spec(self) -> str:
        """The barrier's key string for :func:`fxtsym.blf.barrier_derivation` (``"V=..."`` or the integrand)."""
        from fxtsym.blf._vform import V_PREFIX

        return V_PREFIX + self.text if self.form == "V" else self.text


def _uses_asymmetric(text: str) -> bool:
    words = set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", text))
    return bool(words & {"k_l", "k_u"}) and "k_c" not in words


def register_barrier(name: str, *, V: str | None = None, integrand: str | None = None,
                     description: str = "") -> BarrierEntry:
    """Register a named barrier, checked now by the conditions of a scenario's ``[barrier]``.

    Parameters
    ----------
    name : str
        A new name: a letter, then letters, digits, ``_``, ``.`` or ``-``.
    V : str, optional
        ``V`` itself in ``z1`` (or ``eta1``/``x``), ``x_r`` and ``k_c`` (or ``k_l, k_u``).
    integrand : str, optional
        The integrand of (s3_2) in ``delta, x_r, k_c`` (or ``delta, x_r, k_l, k_u``). Exactly one of
        ``V`` and ``integrand`` is given.
    description : str, optional
        What it is.

    Returns
    -------
    BarrierEntry

    Raises
    ------
    ValueError
        Naming the barrier and the broken condition: a bad or taken name, not exactly one of ``V`` and
        ``integrand``, text that fails a check (not C^2, not positive definite, not a barrier, ...).
    """
    from fxtsym.blf._checks import barrier_problems
    from fxtsym.blf._vform import V_PREFIX

    plugins.load_entry_points()  # installed plugins first: a clash is then the newcomer's

    where = f"barrier {name!r}"
    if not (isinstance(name, str) and _NAME.fullmatch(name)):
        raise ValueError(f"{where}: a barrier name is a letter followed by letters, digits, '_', '.' or '-'")
    if name in _REGISTRY:
        raise ValueError(f"{where} is already registered ({_REGISTRY[name].form} {_REGISTRY[name].text!r}); "
                         "a name is registered once")
    given = [(k, v) for k, v in (("V", V), ("integrand", integrand)) if v is not None]
    if len(given) != 1:
        raise ValueError(f"{where}: give exactly one of V= and integrand= (got {[k for k, _ in given] or 'none'})")
    form, text = given[0]
    if not (isinstance(text, str) and text.strip()):
        raise ValueError(f"{where}: {form} must be a non-empty string (SymPy text), got {text!r}")
    if not isinstance(description, str):
        raise ValueError(f"{where}: description must be a string, got {description!r}")
    asym = _uses_asymmetric(text)
    problems = barrier_problems(V_PREFIX + text if form == "V" else text, asymmetric=asym)
    if problems:
        raise ValueError(f"{where}: " + "; ".join(problems))
    entry = BarrierEntry(name, form, text, asym, description)
    _REGISTRY[name] = entry
    plugins.note("barrier", name)  # attributed to the plugin being imported (the caches key on its source)
    return entry


def barriers() -> MappingProxyType:
    """The registered barriers, live (a read-only view: later registrations show in it).

    Returns
    -------
    mapping of str to BarrierEntry
    """
    plugins.load_entry_points()  # an installed plugin's barriers are there without naming it
    return MappingProxyType(_REGISTRY)


def lookup_barrier(name: str) -> BarrierEntry | None:
    """The registered barrier of that name, or ``None``.

    Parameters
    ----------
    name : str

    Returns
    -------
    BarrierEntry or None
    """
    plugins.load_entry_points()
    return _REGISTRY.get(name)
