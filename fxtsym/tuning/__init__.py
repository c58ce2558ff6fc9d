"""Gain design: implements ``fxtsym design`` (from targets to gains whose certified bound means something).

Given a settling-time target ``T``, a residual tracking-error bound ``E`` and an actuator limit ``U``,
:func:`design` solves, for every admissible pair of exponents (``p_c`` with ``2 p_c - 1`` odd, ``q_c`` a ratio
of odd integers in ``(1/2, 1)``), a CasADi/IPOPT NLP over the log-gains ``theta1, theta2, kappa1, k1 .. k5``
and ``v`` (:class:`GainNLP`): minimise an effort proxy (:mod:`fxtsym.tuning._proxy`) subject to the certified
bound ``<= T`` (Lemma 1's ``T_max`` or the tight ``T*/v``), the residual set's ``|z1_i|`` bound ``<= E``, the
paper's conditions and the certified ``lambda_max(M_x)``. The bound formulas are those ``fxtsym tmax``
evaluates (:mod:`fxtsym.bounds._formulas`), differentiated by AD. The chosen design is simulated
(:func:`check_in_loop`); a simulated ``max |u| > U`` tightens the proxy's bound by the measured ratio in
a few outer iterations. Infeasible targets give the binding constraint and the best achievable bound, never
an exception. :func:`write_outputs` writes the designed scenario TOML, ``design.md``, ``design.json`` and a
Pareto plot of the certified bound against the simulated ``max |u|`` over a sweep of ``T``.
"""
from fxtsym.tuning._cli import register_cli
from fxtsym.tuning._design import DesignResult, certify, design, residual_lower_bound
from fxtsym.tuning._loop import check_in_loop
from fxtsym.tuning._nlp import GainNLP, NLPSolution
from fxtsym.tuning._proxy import InitialState, effort_proxy, initial_state, proxy_values
from fxtsym.tuning._report import DESIGNED_TOML, scenario_toml, write_outputs
from fxtsym.tuning._targets import (BOUND_KINDS, EXIT_FEASIBLE, EXIT_INFEASIBLE, DesignTargets,
                                    design_controllers,
                                    q_candidates, residual_box)

__all__ = ["design", "DesignResult", "DesignTargets", "certify", "residual_lower_bound", "check_in_loop", "GainNLP",
           "NLPSolution", "InitialState", "initial_state", "effort_proxy", "proxy_values", "scenario_toml",
           "write_outputs", "DESIGNED_TOML", "BOUND_KINDS", "design_controllers", "EXIT_FEASIBLE", "EXIT_INFEASIBLE",
           "q_candidates", "residual_box", "register_cli"]
