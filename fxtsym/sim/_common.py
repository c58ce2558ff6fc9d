"""The simulator's shared constants: integrators, control modes, the chunk length, the logged signals, the runtime paths."""
from __future__ import annotations



from fxtsym.laws.controllers import (RUNTIME_GAINS, RUNTIME_NN_GAINS)


INTEGRATORS = ("rk", "cvodes")
CONTROL_MODES = ("zoh", "continuous")
#: samples per call of the compiled ``mapaccum`` (``"rk"``)
CHUNK = 1000

#: logged controller outputs (name -> per-axis?) in SimResult order
LOGGED = ("x", "dx", "x_r", "dx_r", "x_d", "bound", "k_c", "u", "tau", "z1", "z2", "alpha", "dalpha",
          "V1", "V2", "V3", "lower", "upper")

#: the Perturbation fields (every one is a runtime path of :class:`ParametricSimulator`)
_PERT_FIELDS = ("mass_scale", "length_scale", "q_noise", "dq_noise", "spikes", "q0_offset", "dq0_offset", "seed")
#: dotted scenario paths that :class:`ParametricSimulator` takes as inputs (no rebuild)
RUNTIME_PATHS = (tuple(f"gains.{k}" for k in RUNTIME_GAINS) + tuple(f"nn.{k}" for k in RUNTIME_NN_GAINS)
                 + ("sim.q0", "sim.dq0") + tuple(f"perturbation.{k}" for k in _PERT_FIELDS))


# ----------------------------------------------------------------------------- helpers
