"""Symbolic core of the (time-varying) integral barrier Lyapunov function (s3_2)-(s3_7), (s3_111).

From an integrand ``f = delta g(delta + x_r)`` of an integral BLF, SymPy *derives* (never
hand-typed) ``V = int_0^{z1} f d delta`` in closed form, its partials, the design terms of the
stabilising function (s3_9) and their ``z1 -> 0`` limits (Remark 1); CasADi SX evaluations of all
of them are finite, smooth and accurate for every ``z1`` in the domain, ``z1 = 0`` included.

* symmetric bounds ``|eta1| < k_c(t)`` (the paper): :func:`derive`, :func:`derive_paper`,
  :func:`tviblf_sx` (``rho``, ``omega`` of (s3_4)-(s3_7));
* asymmetric bounds ``k_l(t) < eta1 < k_u(t)`` (beyond the paper): :func:`derive_asymmetric`,
  :func:`derive_asymmetric_default`, :func:`tviblf_asym_sx` (``rho``, ``omega_l``, ``omega_u``);
  the symmetric law is its special case ``k_l = -k_c``, ``k_u = k_c``;
* a user barrier given as text (``[barrier] integrand``): :func:`barrier_problems` runs the
  core's checks (closes, vanishes like delta, positive definite, unbounded at the bounds) before
  any use, :func:`barrier_derivation` returns the derivation the laws use;
* a barrier given as V itself (``[barrier] V``, :mod:`fxtsym.blf._vform`): :func:`parse_v`,
  :func:`check_v`, :func:`derive_v` -- g, rho, omega and the Taylor branch by differentiating V;
* named barriers, the public extension API (``[barrier] name``): :func:`register_barrier`,
  :func:`barriers` (live).
"""
from __future__ import annotations

# Every name is imported on first access (PEP 562): the registry of named barriers is light, the
# derivations are SymPy's, so a plugin that registers a barrier (and `import fxtsym.blf` for a law
# whose loop is on disk) does not import SymPy (issue 20).
_MODULES = {
    "fxtsym.blf._asymmetric": ("K_L", "K_U", "AsymmetricDerivation", "asymmetric_integrand", "asymmetric_points",
                               "check_asymmetric_domain", "derive_asymmetric", "derive_asymmetric_default"),
    "fxtsym.blf._casadi": ("ASYM_OUTPUTS", "sympy_to_casadi", "tviblf_asym_function", "tviblf_asym_sx",
                           "tviblf_function", "tviblf_sx"),
    "fxtsym.blf._checks": ("SAMPLES", "BarrierCheck", "BarrierError", "barrier_derivation", "barrier_problems",
                           "check_barrier", "parse_barrier"),
    "fxtsym.blf._registry": ("BarrierEntry", "barriers", "lookup_barrier", "register_barrier"),
    "fxtsym.blf._vform": ("V_KEY", "V_PREFIX", "check_v", "derive_v", "parse_v", "v_symbols"),
    "fxtsym.blf._derive": ("DELTA", "ETA1", "K_C", "X_R", "Z1", "BLFDerivation", "BLFDomainError",
                           "BLFIntegrationError", "check_domain", "derive", "derive_paper", "paper_integrand"),
}
_LAZY = {name: mod for mod, names in _MODULES.items() for name in names}


from fxtsym._lazy import attach  # noqa: E402

__getattr__, __dir__ = attach(__name__, _LAZY)


__all__ = ["DELTA", "Z1", "X_R", "K_C", "K_L", "K_U", "ETA1",
           "BLFDerivation", "AsymmetricDerivation", "BLFIntegrationError", "BLFDomainError",
           "paper_integrand", "asymmetric_integrand", "derive", "derive_paper", "derive_asymmetric",
           "derive_asymmetric_default", "check_domain", "check_asymmetric_domain", "asymmetric_points",
           "sympy_to_casadi", "tviblf_sx", "tviblf_function", "tviblf_asym_sx", "tviblf_asym_function",
           "ASYM_OUTPUTS", "BarrierError", "BarrierCheck", "parse_barrier", "check_barrier", "barrier_problems",
           "barrier_derivation", "SAMPLES", "V_KEY", "V_PREFIX", "parse_v", "check_v", "derive_v", "v_symbols",
           "BarrierEntry", "register_barrier", "barriers", "lookup_barrier"]
