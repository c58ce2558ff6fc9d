"""The models a law is designed on: the arm (eq1) (:mod:`.plant`), its task map and (eq4)
(:mod:`.task`), the admittance model (eq10) and the human force (:mod:`.admittance`)."""
