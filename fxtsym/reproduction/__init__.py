"""Reproducing a paper's Section IV from its registered laws: ``fxtsym reproduce`` (:mod:`.reproduce`), its
report (:mod:`._report`) and figures (:mod:`.plots`), the Table II search (:mod:`.table2_search`) and the
robustness report (:mod:`.robustness`)."""
