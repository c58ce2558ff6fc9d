"""Export the controllers as standalone C99 (``fxtsym export-c``), build C, and run the generated C.

One module per concern, over one shared generator (the layout of pydy's ``codegen``):

=====================  ===================================================================
module                 what
=====================  ===================================================================
``_functions``         the shared generator: the ``casadi.Function`` s of one controller
                       (torque + guards, exact-ZOH update, fused step/update, init)
``_c_code``            the C99 target: CasADi ``CodeGenerator`` output and the rendered
                       templates (``<prefix>.c/.h``, ``main.c``, Makefile, CMakeLists.txt)
``_render``            :func:`render_template`: ``{{name}}`` templates shipped as package
                       data in ``fxtsym/codegen/templates``, read with ``importlib.resources``
``_build``             the one compiler driver: :func:`find_compiler`, strict builds,
                       :func:`jit` (compiled, cached ``casadi.Function`` s for :mod:`fxtsym.sim`)
``_twins``             Python reference twins of the C wrapper (``reference_*``)
``_export``            :func:`export_c`: checks first, then atomic writes and a manifest
``_external``          :func:`external_controller`, :func:`simulate_c` (the C in the loop)
``_cli``               ``fxtsym export-c``
=====================  ===================================================================

A new code target is a sibling of ``_c_code`` consuming :class:`ControllerCode`.
Generated code is a build artifact: without ``--out`` it goes to
``./codegen/build/<name>`` relative to the current directory. ``<prefix>`` is
``fxtsym_<controller>`` with ``-`` replaced by ``_`` (e.g. ``fxtsym_fxt_nn``).

Every file, the CasADi-generated one included, compiles with
``-std=c99 -Wall -Wextra -Werror -pedantic`` (:data:`STRICT_CFLAGS`) and no
warning switched off (see :func:`mark_unused_parameters`). The wrapper returns
``E_BOUND`` for an empty safety set and ``E_OUTSIDE`` unless
``lower_i < x_i < upper_i`` and ``lower_i < x_r_i < upper_i`` on every axis.
"""
from fxtsym.codegen._build import (CANDIDATES, STRICT_CFLAGS, build_example, cache_dir, compile_objects,
                                   compile_shared, compiler_available, find_compiler, jit)
from fxtsym.codegen._c_code import (BENCH_TEMPLATES, C_TEMPLATES, STATUS, c_sources, generate_casadi,
                                    mark_unused_parameters, template_values)
from fxtsym.codegen._cli import register_cli
from fxtsym.codegen._errors import CompileError, CompilerNotFoundError, ExportError
from fxtsym.codegen._export import (DEFAULT_OUT, ExportResult, check_out_dir, default_out_dir, export_c, planned_files,
                                    sx_op_counts)
from fxtsym.codegen._external import external_controller, simulate_c
from fxtsym.codegen._functions import (PLANT_SUBSTEPS, UPDATE_SCHEME, ControllerCode, check_name, controller_code,
                                       plant_rk4, prefix_of)
from fxtsym.codegen._render import TEMPLATE_PACKAGE, render, render_template, template_names, template_text
from fxtsym.codegen._twins import (format_rows, guard_status, measured_rows, reference_init, reference_loop,
                                   reference_step, reference_step_update, reference_update)

__all__ = [
    # errors
    "ExportError", "CompilerNotFoundError", "CompileError",
    # the shared generator
    "ControllerCode", "controller_code", "prefix_of", "check_name", "plant_rk4", "sx_op_counts", "UPDATE_SCHEME",
    "PLANT_SUBSTEPS",
    # the C99 target and its templates
    "STATUS", "C_TEMPLATES", "BENCH_TEMPLATES", "c_sources", "generate_casadi", "mark_unused_parameters",
    "template_values", "TEMPLATE_PACKAGE", "template_names", "template_text", "render", "render_template",
    # building
    "STRICT_CFLAGS", "CANDIDATES", "find_compiler", "compiler_available", "compile_objects", "compile_shared",
    "build_example", "cache_dir", "jit",
    # export, twins, the C in the loop, CLI
    "ExportResult", "export_c", "planned_files", "check_out_dir", "default_out_dir", "DEFAULT_OUT",
    "reference_init", "reference_step", "reference_update", "reference_step_update", "reference_loop",
    "guard_status", "measured_rows", "format_rows", "external_controller", "simulate_c", "register_cli",
]
