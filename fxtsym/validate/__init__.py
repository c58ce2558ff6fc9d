"""Validation of the exported C controller on an independent plant (``fxtsym validate --plant mujoco``).

:func:`validate_mujoco` exports and builds the C library of a controller for a URDF scenario, runs it as a
robot's real-time loop would with MuJoCo as the robot, and compares the run with ``fxtsym simulate``'s;
:func:`model_agreement` compares MuJoCo's mass matrix and bias force with fxtsym's model before the loop.
MuJoCo comes with the ``robots`` extra. The module :mod:`fxtsym.validate._mujoco` says what is compared and
why the two runs agree as far as they do; ``_cli`` is the command line.
"""
from fxtsym.validate._mujoco import (SPLIT_TOL, STRIPPED, CController, LoopRun, MujocoPlant, Validation,
                                     check_request, compare, missing_mujoco, model_agreement, mujoco_plant,
                                     mujoco_urdf, one_sample_defect, report_markdown, run_loop, validate_mujoco)

__all__ = ["validate_mujoco", "check_request", "Validation", "mujoco_plant", "MujocoPlant", "mujoco_urdf",
           "model_agreement", "CController", "run_loop", "LoopRun", "one_sample_defect", "compare",
           "report_markdown", "missing_mujoco", "SPLIT_TOL", "STRIPPED"]
