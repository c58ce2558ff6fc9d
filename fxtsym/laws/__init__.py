"""The control laws: the live registry (:mod:`.registry`), the stabilising function (s3_9)
(:mod:`.stabilising`), the RBF network (:mod:`.rbfnn`), the building blocks and the built controllers
(:mod:`.controllers`), the printed forms that readings run (:mod:`.printed`)."""
