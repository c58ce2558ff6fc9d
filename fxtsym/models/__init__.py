"""The models a law is designed on: the arm (eq1) -- the planar point-mass arm (:mod:`.plant`) or a URDF robot
through adam (:mod:`.urdf`) --, its task map and (eq4) (:mod:`.task`), the admittance model (eq10) and the human
force (:mod:`.admittance`)."""
