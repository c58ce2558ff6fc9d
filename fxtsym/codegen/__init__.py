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
``_external``          :func:`external_controller` (the C back in CasADi; the loop on it: :func:`fxtsym.sim.simulate_c`)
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
``lower_i < x_i < upper_i`` and ``lower_i < x_r_i < upper_i`` on every axis; every status code
(:data:`STATUS`) is the same from ``_step``, ``_step_update``, ``_update`` and ``_eval`` for the same
inputs. The reference, the bounds and the gains are runtime inputs or compiled as chosen at export
(:class:`ExportOptions`); the header states the frame ``x = fk(q) - origin``.
"""
from fxtsym.codegen import _build
from fxtsym.codegen._build import (CANDIDATES, STRICT_CFLAGS, build_example, cache_dir, compile_objects,
                                   compile_shared, compiler_available, find_compiler, jit)
from fxtsym.codegen._c_code import (BENCH_TEMPLATES, C_TEMPLATES, LIBM_STACK_MARGIN, STATUS, c_sources, cdef_header,
                                    generate_casadi, mark_unused_parameters, stack_bound, template_values)
from fxtsym.codegen._cli import register_cli
from fxtsym.codegen._errors import CompileError, CompilerNotFoundError, ExportError
from fxtsym.codegen._export import (DEFAULT_OUT, ExportResult, check_out_dir, default_out_dir, export_c, planned_files,
                                    sx_op_counts)
from fxtsym.codegen._external import external_controller
from fxtsym.codegen._functions import (GAIN_LIMIT, PLANT_SUBSTEPS, TAU_LIMIT, UPDATE_SCHEME, W_LIMIT_MAX, ZOH_ORDER,
                                       ControllerCode, ExportOptions, check_name, check_options, controller_code,
                                       plant_rk4, prefix_of, zoh_series_remainder)
from fxtsym.codegen._render import TEMPLATE_PACKAGE, render, render_template, template_names, template_text
from fxtsym.codegen._twins import (format_rows, guard_status, law_arguments, measured_rows, reference_init,
                                   reference_inputs, reference_loop, reference_step, reference_step_update,
                                   reference_update, torque_status, zoh_matrices)

#: flags added to the CasADi-generated files only (see :mod:`fxtsym.codegen._build`), when defined there
GENERATED_CFLAGS = tuple(getattr(_build, "GENERATED_CFLAGS", ()))

__all__ = [
    # errors
    "ExportError", "CompilerNotFoundError", "CompileError",
    # the shared generator
    "ControllerCode", "controller_code", "prefix_of", "check_name", "plant_rk4", "sx_op_counts", "UPDATE_SCHEME",
    "PLANT_SUBSTEPS", "ExportOptions", "check_options", "TAU_LIMIT", "W_LIMIT_MAX", "GAIN_LIMIT", "ZOH_ORDER",
    "zoh_series_remainder",
    # the C99 target and its templates
    "STATUS", "C_TEMPLATES", "BENCH_TEMPLATES", "c_sources", "generate_casadi", "mark_unused_parameters",
    "template_values", "cdef_header", "stack_bound", "LIBM_STACK_MARGIN", "TEMPLATE_PACKAGE", "template_names", "template_text", "render", "render_template",
    # building
    "STRICT_CFLAGS", "GENERATED_CFLAGS", "CANDIDATES", "find_compiler", "compiler_available", "compile_objects", "compile_shared",
    "build_example", "cache_dir", "jit",
    # export, twins, the C in the loop, CLI
    "ExportResult", "export_c", "planned_files", "check_out_dir", "default_out_dir", "DEFAULT_OUT",
    "reference_init", "reference_inputs", "reference_step", "reference_update", "reference_step_update",
    "reference_loop", "law_arguments", "torque_status", "zoh_matrices", "guard_status", "measured_rows", "format_rows", "external_controller", "register_cli",
]
