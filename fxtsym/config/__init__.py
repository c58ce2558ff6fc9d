"""Settings of a scenario: one frozen, validated dataclass per table of the scenario TOML.

Each table is its own private module (do-mpc style) with a docstring per field citing the paper's
symbol; :func:`check` holds every condition that couples tables; :func:`load` reads a file and lists
every problem at once in a :class:`ConfigError` naming the TOML path. :func:`paper_scenario` is the
shipped ``fxtsym/data/paper.toml`` (Section IV / Table I).

=================  ==============================  ==========================================
table              class                           what
=================  ==============================  ==========================================
``[plant]``        :class:`Plant`                  n-link planar arm (eq1)
``[gains]``        :class:`Gains`                  (s3_9), (s3_14), (s3_22)
``[admittance]``   :class:`Admittance`             (eq10), (fe)
``[nn]``           :class:`NNConfig`               RBF network (s3_20)
``[constraints]``  :class:`Constraints`            (kc) or asymmetric bounds
``[trajectory]``   :class:`Trajectory`             (xd), ``phi_d`` of pose tasks
``[readings]``     :class:`Readings`               named readings of the paper
``[sim]``          :class:`SimSettings`            duration, sampling, initial state
``[controller]``   :class:`ControllerSettings`     numerical choices of the laws
``[bounds]``       :class:`BoundsSettings`         assumptions of ``fxtsym tmax``
``[barrier]``      :class:`Barrier`                the IBLF integrand (s3_2)
``[plugins]``      :class:`Plugins`                the plugins the scenario needs
=================  ==============================  ==========================================
"""
from fxtsym.config._admittance import Admittance
from fxtsym.config._barrier import Barrier
from fxtsym.config._base import ConfigError, field_docs, odd_ratio, parse_formula, parse_number, read_toml
from fxtsym.config._bounds import BoundsSettings
from fxtsym.config._constraints import Constraints, parse_time_expression
from fxtsym.config._controller import NN_LAWS, REG_SCOPES, ControllerSettings
from fxtsym.config._gains import Gains
from fxtsym.config._nn import NNConfig
from fxtsym.config._perturbation import ForceSpike, Perturbation
from fxtsym.config._plant import Plant
from fxtsym.config._plugins import Plugins
from fxtsym.config._readings import READINGS, Readings
from fxtsym.config._scenario import TABLES, Scenario, check, from_dict, get_path, load, paper_scenario, with_paths
from fxtsym.config._sim import CONTROL_MODES, SimSettings
from fxtsym.config._trajectory import OrientationRef, Trajectory

__all__ = ["ConfigError", "READINGS", "NN_LAWS", "REG_SCOPES", "TABLES", "Plant", "Gains", "Admittance", "NNConfig",
           "Constraints", "Trajectory", "OrientationRef", "Readings", "SimSettings", "ControllerSettings",
           "BoundsSettings", "Barrier", "Scenario", "check", "paper_scenario", "load", "read_toml", "from_dict",
           "parse_number", "odd_ratio", "parse_time_expression", "parse_formula", "field_docs", "T", "Perturbation",
           "ForceSpike", "Plugins", "get_path", "with_paths", "CONTROL_MODES"]


# ``T``, the time symbol of the formulas, is a SymPy symbol: made on first access, so that reading a scenario
# without formulas never imports SymPy (:func:`fxtsym.config._constraints.time_symbol`)
from fxtsym._lazy import attach  # noqa: E402
from fxtsym.config._constraints import time_symbol  # noqa: E402

__getattr__, __dir__ = attach(__name__, {}, {"T": time_symbol})
