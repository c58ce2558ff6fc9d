"""The one C compiler driver of fxtsym: export builds and the simulator's JIT.

:func:`find_compiler` picks the compiler (``--cc``, ``$CC``, then ``gcc``,
``clang``, ``cc`` on PATH); :func:`compile_objects` / :func:`compile_shared`
build an export directory with :data:`STRICT_CFLAGS` (the generated CasADi
file too: see :func:`fxtsym.codegen.generate_casadi`, no warning is switched
off; the generated files also get :data:`GENERATED_CFLAGS`);
:func:`jit` code-generates a ``casadi.Function``, compiles it once per
machine (cache keyed by the SHA-256 of the source, the flags and the compiler) and loads it
with ``casadi.external`` -- what :mod:`fxtsym.sim` uses for its compiled loop.
"""
from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from fxtsym._io import cache_dir
from fxtsym.codegen._errors import CompileError, CompilerNotFoundError

__all__ = ["STRICT_CFLAGS", "GENERATED_CFLAGS", "GENERATED_SUFFIX", "CANDIDATES", "find_compiler",
           "compiler_available", "compile_objects",
           "compile_shared", "build_example", "cache_dir", "jit", "compiler_id"]

#: flags every file of an export is compiled with, the CasADi-generated one included
STRICT_CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: added for CasADi-generated files only (``*_casadi.c`` and :func:`jit`): they read no ``errno`` and
#: check no floating-point state, so libm calls need not set ``errno`` (``sqrt`` inlined, pure calls
#: shared). Contraction is switched off explicitly (clang's default contracts within a statement): with
#: ``a*b + c`` fused, the torque of ``_step`` and of the fused ``_step_update`` could round differently and
#: a state at a threshold get two statuses; ``-ffp-contract=fast`` measured no gain on this machine
#: (``reports/bench_c.md``). Never on the wrapper, whose status checks must see every NaN/inf, and never
#: ``-ffast-math`` (it turns bad-input statuses into OK)
GENERATED_CFLAGS = ("-fno-math-errno", "-ffp-contract=off")
#: suffix of the CasADi-generated sources of an export (``<prefix>_casadi.c``, ``<prefix>_plant_casadi.c``)
GENERATED_SUFFIX = "_casadi.c"
#: compilers tried on PATH, in order, when neither ``cc`` nor ``$CC`` is given
CANDIDATES = ("gcc", "clang", "cc")


def find_compiler(cc: str | None = None) -> list:
    """The C compiler command as an argument list.

    Parameters
    ----------
    cc : str, optional
        Compiler command (e.g. from ``--cc``; may carry arguments, split like a shell).
        Without it ``$CC`` if set; either must exist (no silent fallback). Else the
        first of :data:`CANDIDATES` on PATH.

    Returns
    -------
    list of str
        ``argv`` prefix of the compiler.

    Raises
    ------
    CompilerNotFoundError
        Naming what was tried.
    """
    explicit = cc or os.environ.get("CC")
    if explicit:
        argv = shlex.split(explicit)
        if argv and shutil.which(argv[0]):
            return argv
        src = "--cc" if cc else "$CC"
        raise CompilerNotFoundError(f"C compiler {explicit!r} ({src}) not found on PATH")
    for cand in CANDIDATES:
        if shutil.which(cand):
            return [cand]
    raise CompilerNotFoundError(f"no C compiler found (tried {', '.join(CANDIDATES)} on PATH): "
                                "install gcc or set CC")


def compiler_available(cc: str | None = None) -> bool:
    """Whether :func:`find_compiler` finds a compiler.

    Parameters
    ----------
    cc : str, optional
        As for :func:`find_compiler`.

    Returns
    -------
    bool
    """
    try:
        find_compiler(cc)
    except CompilerNotFoundError:
        return False
    return True


def _run(cmd: list, cwd: Path) -> None:
    try:
        r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=600)
    except FileNotFoundError as exc:
        raise CompilerNotFoundError(f"cannot run {cmd[0]!r}: {exc}") from None
    if r.returncode != 0:
        raise CompileError(f"command failed ({r.returncode}): {shlex.join(map(str, cmd))}\n{r.stdout}{r.stderr}")


def compile_objects(out_dir, sources: list, *, cc: str | None = None, opt: str = "-O2", extra=(),
                    pic: bool = True) -> list:
    """Compile ``sources`` (file names in ``out_dir``) with :data:`STRICT_CFLAGS`.

    Sources named ``*``:data:`GENERATED_SUFFIX` (the CasADi-generated files) also get
    :data:`GENERATED_CFLAGS`; every other file (the wrapper, harnesses) gets only the strict flags.

    Parameters
    ----------
    out_dir : path
        Directory holding the sources; objects are written beside them.
    sources : list of str
        C file names.
    cc : str, optional
        Compiler (see :func:`find_compiler`).
    opt : str
        Optimisation flag.
    extra : sequence of str
        Further flags (appended).
    pic : bool
        Position-independent code (for a shared library).

    Returns
    -------
    list of pathlib.Path
        The object files, in the order of ``sources``.

    Raises
    ------
    CompilerNotFoundError
        No compiler.
    CompileError
        A warning or error (warnings are errors).
    """
    argv = find_compiler(cc)
    objs = []
    for src in sources:
        gen = GENERATED_CFLAGS if str(src).endswith(GENERATED_SUFFIX) else ()
        flags = [*STRICT_CFLAGS, opt, *gen, *extra] + (["-fPIC"] if pic else [])
        obj = Path(out_dir) / (Path(src).stem + ".o")
        _run([*argv, *flags, "-c", src, "-o", obj.name], Path(out_dir))
        objs.append(obj)
    return objs


def compile_shared(out_dir, prefix: str, *, cc: str | None = None, opt: str = "-O2", extra=()) -> Path:
    """Build ``lib<prefix>.so`` (generated functions + wrapper) in an export directory.

    Parameters
    ----------
    out_dir : path
        Directory written by :func:`fxtsym.codegen.export_c`.
    prefix : str
        C prefix of the export (:func:`fxtsym.codegen.prefix_of`).
    cc, opt, extra
        As for :func:`compile_objects`.

    Returns
    -------
    pathlib.Path
        The shared library.

    Raises
    ------
    CompilerNotFoundError, CompileError
        As :func:`compile_objects`.
    """
    out_dir = Path(out_dir)
    objs = compile_objects(out_dir, [f"{prefix}_casadi.c", f"{prefix}.c"], cc=cc, opt=opt, extra=extra)
    lib = out_dir / f"lib{prefix}.so"
    _run([*find_compiler(cc), "-shared", "-o", lib.name, *[o.name for o in objs], "-lm"], out_dir)
    return lib


def build_example(out_dir, *, cc: str | None = None) -> Path:
    """Run ``make`` with the shipped Makefile of an export directory.

    Parameters
    ----------
    out_dir : path
        Directory written by :func:`fxtsym.codegen.export_c`.
    cc : str, optional
        Compiler passed as ``CC=`` (see :func:`find_compiler`).

    Returns
    -------
    pathlib.Path
        The example program ``main``.

    Raises
    ------
    CompilerNotFoundError
        No compiler or no ``make``.
    CompileError
        The build failed.
    """
    out_dir = Path(out_dir)
    make = shutil.which("make")
    if make is None:
        raise CompilerNotFoundError("'make' not found: install make to build with the shipped Makefile")
    _run([make, "-s", "CC=" + shlex.join(find_compiler(cc))], out_dir)
    return out_dir / "main"


def _load(name: str, lib: Path):
    try:
        return ca.external(name, str(lib))
    except RuntimeError:  # a truncated or foreign file: rebuilt by the caller
        return None


def jit(fun: ca.Function, flags=("-O2", *GENERATED_CFLAGS), *, cc: str | None = None,
        with_path: bool = False, extra=()) -> ca.Function | None:
    """``fun`` code-generated to C, compiled to a shared library and loaded with ``casadi.external``.

    The library is cached in :func:`cache_dir` under the SHA-256 of the generated
    source, the flags and the compiler command, so each distinct Function is compiled once per machine;
    a library is moved into place with ``os.replace`` (concurrent processes never load a half-written
    file), and one that does not load (corrupt) is rebuilt.

    Parameters
    ----------
    fun : casadi.Function
        Any code-generatable Function.
    flags : sequence of str
        Compiler flags (besides ``-shared -fPIC``); part of the cache key. The default adds
        :data:`GENERATED_CFLAGS` (the file is CasADi-generated).
    cc : str, optional
        Compiler (see :func:`find_compiler`).
    with_path : bool
        Return ``(function, library path)``.
    extra : sequence of casadi.Function
        Compiled into the same library (e.g. ``fun.jacobian()``, which ``casadi.external`` finds there by its
        name ``jac_<name>``: the loaded Function then has derivatives).

    Returns
    -------
    casadi.Function or None
        The compiled Function (same name, inputs and outputs), or ``None`` when there
        is no compiler or the compilation failed (the caller keeps ``fun``); with ``with_path`` a
        pair (``(None, None)`` on failure).
    """
    fail = (None, None) if with_path else None
    try:
        argv = find_compiler(cc)
    except CompilerNotFoundError:
        return fail
    cache = cache_dir()
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError:
        return fail
    with tempfile.TemporaryDirectory() as tmp:
        cname = f"{fun.name()}.c"
        gen = ca.CodeGenerator(cname, {"with_header": False})
        for f in (fun, *extra):
            gen.add(f)
        gen.generate(tmp + os.sep)
        src = (Path(tmp) / cname).read_bytes()
        key = hashlib.sha256(src + " ".join([*flags, "|", *argv]).encode()).hexdigest()[:24]
        lib = cache / f"{fun.name()}_{key}.so"
        out = _load(fun.name(), lib) if lib.exists() else None
        if out is None:
            part = cache / f".{lib.name}.{os.getpid()}.tmp"
            cmd = [*argv, *flags, "-shared", "-fPIC", "-o", str(part), str(Path(tmp) / cname), "-lm"]
            try:
                proc = subprocess.run(cmd, capture_output=True, text=True)
            except OSError:
                return fail
            if proc.returncode != 0:
                part.unlink(missing_ok=True)
                return fail
            os.replace(part, lib)
            out = _load(fun.name(), lib)
    if out is None:
        return fail
    return (out, lib) if with_path else out


def compiler_id(cc: str | None = None) -> str:
    """The compiler command and its version (part of every cache key of compiled code).

    Parameters
    ----------
    cc : str, optional
        As for :func:`find_compiler`.

    Returns
    -------
    str
        ``"<argv> <version>"``, or ``"none"`` without a compiler.
    """
    try:
        argv = find_compiler(cc)
    except CompilerNotFoundError:
        return "none"
    key = " ".join(argv)
    if key not in _COMPILER_IDS:
        try:
            v = subprocess.run([*argv, "-dumpfullversion", "-dumpversion"], capture_output=True, text=True,
                               timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            v = "?"
        _COMPILER_IDS[key] = f"{shutil.which(argv[0])} {' '.join(argv[1:])} {v}"
    return _COMPILER_IDS[key]


_COMPILER_IDS: dict = {}
