"""``[barrier]``: the barrier Lyapunov function V1 of the first step (s3_2), in one of three forms.

Exactly one of the keys (or none: the paper's barrier):

* ``integrand``: a SymPy expression in the paper's symbols ``delta`` (the integration variable),
  ``x_r`` and ``k_c`` (symmetric bounds) or ``k_l``, ``k_u`` (asymmetric bounds), the integrand of the
  integral form ``V1 = int_0^{z1} f d delta`` (s3_2); SymPy closes the integral;
* ``V``: V1 itself, a C^2 SymPy expression in the error ``z1`` or the state ``eta1`` (alias ``x``;
  ``eta1 = z1 + x_r``), the reference ``x_r`` and ``k_c`` (or ``k_l``, ``k_u``); ``g = V_z1/z1``,
  ``rho`` and ``omega`` of (s3_4)/(s3_6) are its derivatives (:mod:`fxtsym.blf._vform`), no integral;
* ``name``: a barrier registered by a plugin with :func:`fxtsym.blf.register_barrier` (looked up when
  the scenario is checked, so a registration after import counts).

Empty means the paper's ``delta k_c^2/(k_c^2 - (delta + x_r)^2)`` (or its asymmetric generalisation
:func:`fxtsym.blf.asymmetric_integrand`). Which symbols are allowed depends on ``[constraints]``, so
whether the text is a barrier (parses in them; V(0) = 0, C^2, positive definite, V -> +oo at the
bounds) is checked across tables by :func:`fxtsym.config.check` through
:func:`fxtsym.blf.barrier_problems`, before any use.
"""
from __future__ import annotations

from dataclasses import dataclass

from fxtsym.config._base import raise_if, type_problems, with_field_docs

__all__ = ["Barrier"]

_KEYS = ("integrand", "V", "name")


@with_field_docs
@dataclass(frozen=True)
class Barrier:
    """The barrier V1 of (s3_2): an integrand ``f = delta g(delta + x_r)``, V itself, or a registered name."""

    integrand: str = ""
    """SymPy text in ``delta, x_r, k_c`` (or ``delta, x_r, k_l, k_u``): the integrand of (s3_2); ``""`` = unset."""
    V: str = ""
    """SymPy text of V1 itself in ``z1`` or ``eta1``/``x``, ``x_r``, ``k_c`` (or ``k_l, k_u``); ``""`` = unset."""
    name: str = ""
    """A barrier registered with :func:`fxtsym.blf.register_barrier`; ``""`` = unset."""

    def __post_init__(self):
        raise_if(type_problems("barrier", self))
        raise_if(self.problems())

    @property
    def is_paper(self) -> bool:
        """Whether this is the paper's barrier (the default: no key set)."""
        return not any(isinstance(v, str) and v.strip() for v in (self.integrand, self.V, self.name))

    @property
    def key(self) -> str:
        """The TOML key in use (``"integrand"``, ``"V"``, ``"name"``), ``""`` for the paper's."""
        return next((k for k in _KEYS if getattr(self, k).strip()), "")

    @property
    def spec(self) -> str:
        """The barrier's key string for :func:`fxtsym.blf.barrier_derivation` and the laws.

        ``""`` (the paper's), the integrand's text, or ``"V=" + V``; a name is resolved in the live
        registry (``""`` if it is not registered: :func:`fxtsym.config.check` reports that).
        """
        if self.name.strip():
            from fxtsym.blf._registry import lookup_barrier

            entry = lookup_barrier(self.name.strip())
            return entry.spec if entry is not None else ""
        if self.V.strip():
            from fxtsym.blf._vform import V_PREFIX  # a SymPy module: only for a barrier given as V

            return V_PREFIX + self.V
        return self.integrand

    def describe(self) -> str:
        """The barrier in words for reports and generated code (``"the paper's"`` by default).

        Returns
        -------
        str
        """
        if self.name.strip():
            return f"registered barrier {self.name.strip()!r} ({self.spec or 'not registered'})"
        if self.V.strip():
            return f"V = {self.V}"
        return self.integrand or "the paper's"

    def problems(self) -> list:
        """Type problems of the keys and whether exactly one is set (the barrier itself:
        :func:`fxtsym.blf.barrier_problems`, across tables).

        Returns
        -------
        list of str
            Messages naming ``[barrier] integrand``, ``V`` or ``name``.
        """
        out = [f"[barrier] {k} must be a string (a SymPy expression{'' if k != 'name' else ' or a name'}), "
               f"got {getattr(self, k)!r}" for k in _KEYS if not isinstance(getattr(self, k), str)]
        if out:
            return out
        given = [k for k in _KEYS if getattr(self, k).strip()]
        if len(given) > 1:
            out.append(f"[barrier] has {', '.join(given)}: give exactly one of integrand, V, name (or none for "
                       "the paper's barrier)")
        return out
