"""The paper's claims: every checkable formula, one module per topic, each registered by ``@fxtsym.claim``
(and its certificate domain by ``@fxtsym.certificate``) beside its check, like any plugin's.

Ids are the paper's ``\\label`` names (``s3_7``), ``label.part`` where a label holds several formulas
(``s3_111.rho``), or documented ids (``sec4.M``, ``table1.x0``) for unlabelled formulas. Importing this
package imports the topic modules in the paper's order (:data:`TOPICS`), which is the catalogue's order:

* Section II: :mod:`.arm_model` (eq1)-(eq4), Properties 1-2; :mod:`.admittance` (eq10);
  :mod:`.rbf` (RBFNN1); :mod:`.state_form` (eq5); :mod:`.fixed_time_lemma` (Lemma 1);
  :mod:`.barrier_lemma` (Lemma 2); :mod:`.inequality_lemmas` (Lemmas 3-5);
  :mod:`.positivity_young_rayleigh` (Lemmas 6-8).
* Section III: :mod:`.tviblf` (s3_2)-(s3_7); :mod:`.backstepping_v1` (s3_8)-(s3_11) and
  Remark 1; :mod:`.backstepping_v2` (s3_13)-(s3_14) and (s3_15)'s first line;
  :mod:`.backstepping_v2_bound` (s3_15)-(s3_17); :mod:`.model_based_theorem` (s3_18), (s3_19);
  :mod:`.nn_approximation` (s3_20), (s3_21); :mod:`.nn_adaptation` (s3_22)-(s3_28);
  :mod:`.nn_v3_bound` (s3_29)-(s3_31); :mod:`.nn_theorem` (s3_32)-(s3_38);
  :mod:`.tmax` (Theorem 2's T_max).
* Section IV and the tables: :mod:`.two_link_arm`; :mod:`.table1`; :mod:`.constraints` (kc);
  :mod:`.human_force` (fe); :mod:`.table2`.

Shared by the topics only: :mod:`._symbols` (notation), :mod:`._helpers` (samplers, comparisons,
the arm, :func:`~._helpers.not_applicable`) and :mod:`._nn_law` (the NN law (s3_32), which (s3_20) and
Theorem 2 both use). The plugin's ``__init__`` declares this package with :func:`fxtsym.claim_modules`, so
it is imported when the verifier builds its catalogue and never by the other commands.
"""
from __future__ import annotations

import importlib

__all__ = ["TOPICS"]

#: the topic modules in the paper's order (registration order within each is definition order)
TOPICS = ("arm_model", "admittance", "rbf", "state_form", "fixed_time_lemma", "barrier_lemma",
          "inequality_lemmas", "positivity_young_rayleigh", "tviblf", "backstepping_v1", "backstepping_v2",
          "backstepping_v2_bound", "model_based_theorem", "nn_approximation", "nn_adaptation", "nn_v3_bound",
          "nn_theorem", "tmax", "two_link_arm", "table1", "constraints", "human_force", "table2")

for _topic in TOPICS:
    importlib.import_module(f"{__name__}.{_topic}")
