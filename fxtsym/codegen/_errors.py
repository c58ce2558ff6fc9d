"""Errors of the C export: bad requests are ``ValueError`` s (the CLI prints them, exit code 2)."""
from __future__ import annotations

__all__ = ["ExportError", "CompilerNotFoundError", "CompileError"]


class ExportError(ValueError):
    """Bad export request (unknown controller, unwritable or occupied output directory, ...)."""


class CompilerNotFoundError(ExportError):
    """No C compiler on this machine (or the one named by ``--cc`` / ``$CC`` is missing)."""


class CompileError(RuntimeError):
    """The C compiler rejected the generated code (message holds the command and its output)."""
