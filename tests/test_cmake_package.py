"""The exported fxt-nn library as a CMake package, and two clients of it (issue 9, items 4 and 5).

One export of fxt-nn is configured, built and installed with its generated ``CMakeLists.txt`` into a
tmp prefix (module fixture). Checked against independent evidence:

* the install tree and the package files (``find_package`` by version, the namespaced targets, static
  by default and shared on request), the build options (example and install rules off under
  ``add_subdirectory``, Release by default, ``-Werror`` only behind the developer option, the safe
  math flags on the CasADi-generated file only), and the Makefile's flags;
* the shared library's dynamic symbol table against the ``<PREFIX>_API`` declarations of the header;
* ``codegen/examples/cpp_loop`` (C++17, its own arm model from Section IV) built against the installed
  package: its 60-s run reproduces ``fxtsym simulate --backend c`` to 1e-6 relative (RMSE, final
  state, a trajectory sample);
* ``codegen/examples/python_ctypes/run.py`` (ctypes, the struct layouts read from the installed header,
  checked against the C compiler's ``sizeof``/``offsetof``) agrees with the C++ client.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fxtsym import codegen

ROOT = Path(__file__).resolve().parents[1]
NAME, PREFIX, TARGET = "fxt-nn", "fxtsym_fxt_nn", "fxtsym::fxt_nn"
P = PREFIX.upper()
CPP_LOOP = ROOT / "codegen" / "examples" / "cpp_loop"
RUN_PY = ROOT / "codegen" / "examples" / "python_ctypes" / "run.py"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed: CMake package tests skipped"),
    pytest.mark.skipif(not codegen.compiler_available(), reason="no C compiler found: CMake package tests skipped"),
]
needs_cxx = pytest.mark.skipif(not (shutil.which("c++") or shutil.which("g++") or shutil.which("clang++")),
                               reason="no C++ compiler (c++/g++/clang++): the C++ client is skipped")


def _run(cmd, cwd=None, timeout=600, check=True) -> subprocess.CompletedProcess:
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=timeout)
    if check:
        assert r.returncode == 0, f"{cmd}\n{r.stdout[-4000:]}\n{r.stderr[-4000:]}"
    return r


def _public_functions(header: str) -> set:
    """Names of the functions the header declares with ``<PREFIX>_API`` (comments removed)."""
    code = re.sub(r"/\*.*?\*/", " ", header, flags=re.S)
    return set(re.findall(rf"\b{P}_API\b[^;(]*?\b({PREFIX}_\w+)\s*\(", code))


def _dynamic_symbols(lib: Path) -> set:
    """Defined dynamic symbols of ``lib`` (``nm -D``), without the toolchain's ``_init``, ``_end``, ..."""
    rows = [ln.split() for ln in _run(["nm", "-D", "--defined-only", lib]).stdout.splitlines()]
    return {r[-1] for r in rows if len(r) == 3 and not r[-1].startswith("_")}


def _parse(stdout: str) -> dict:
    out = {}
    for line in stdout.splitlines():
        key, *vals = line.split()
        if key in ("rmse", "final_t", "final_q", "final_dq", "final_e", "not_ok"):
            out[key] = np.array([float(v) for v in vals])
    return out


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    """``(export dir, build dir, install prefix)`` of fxt-nn, built with the generated CMakeLists.txt."""
    tmp = tmp_path_factory.mktemp("cmake")
    src, build, prefix = tmp / "src", tmp / "build", tmp / "prefix"
    codegen.export_c(NAME, None, src)
    _run(["cmake", "-S", src, "-B", build, "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"])
    _run(["cmake", "--build", build, "-j", "2"])
    _run(["cmake", "--install", build, "--prefix", prefix])
    return src, build, prefix


def test_install_tree_holds_header_libraries_and_package_files(package):
    src, build, prefix = package
    cm = prefix / "lib" / "cmake" / PREFIX
    for f in (prefix / "include" / f"{PREFIX}.h", prefix / "lib" / f"lib{PREFIX}.a",
              prefix / "lib" / f"lib{PREFIX}.so", cm / f"{PREFIX}Config.cmake",
              cm / f"{PREFIX}ConfigVersion.cmake", cm / f"{PREFIX}Targets.cmake"):
        assert f.is_file(), f
    # the CasADi header is private: a consumer sees the one public header
    assert not (prefix / "include" / f"{PREFIX}_casadi.h").exists()
    assert (prefix / "include" / f"{PREFIX}.h").read_bytes() == (src / f"{PREFIX}.h").read_bytes()
    manifest = json.loads((prefix / "share" / PREFIX / "fxtsym_export.json").read_text())
    assert manifest["prefix"] == PREFIX


@pytest.mark.skipif(shutil.which("nm") is None, reason="nm not installed: symbol table not checked")
def test_shared_library_exports_exactly_the_public_api(package):
    """The dynamic symbol table is the header's <PREFIX>_API functions; the CasADi entry points
    (present in the static archive, so the check can fail) are hidden."""
    _, _, prefix = package
    header = (prefix / "include" / f"{PREFIX}.h").read_text()
    api = _public_functions(header)
    assert {f"{PREFIX}_init", f"{PREFIX}_step", f"{PREFIX}_step_update", f"{PREFIX}_status_string"} <= api
    exported = _dynamic_symbols(prefix / "lib" / f"lib{PREFIX}.so")
    assert exported == api, sorted(exported ^ api)
    static = _run(["nm", "--defined-only", prefix / "lib" / f"lib{PREFIX}.a"]).stdout
    assert re.search(rf"\bT {PREFIX}_ctrl\b", static), "the CasADi Functions should be in the archive"
    print(f"\n{len(exported)} symbols exported by lib{PREFIX}.so: {', '.join(sorted(exported))}")


def test_build_flags_release_visibility_and_safe_math_on_the_casadi_file_only(package):
    src, build, _ = package
    cache = (build / "CMakeCache.txt").read_text()
    assert re.search(r"^CMAKE_BUILD_TYPE:STRING=Release$", cache, flags=re.M)
    cmds = {Path(c["file"]).name: c["command"] for c in json.loads((build / "compile_commands.json").read_text())}
    casadi, wrapper = cmds[f"{PREFIX}_casadi.c"], cmds[f"{PREFIX}.c"]
    for flags in (casadi, wrapper):
        assert "-fvisibility=hidden" in flags and "-O3" in flags and "-ffast-math" not in flags
        assert "-Werror" not in flags  # a developer option, off by default
    assert "-fno-math-errno" in casadi and "-ffp-contract=off" in casadi
    assert "-fno-math-errno" not in wrapper and "-ffp-contract" not in wrapper
    # the developer option turns -Werror on (configure only)
    dev = build.parent / "build-dev"
    _run(["cmake", "-S", src, "-B", dev, f"-D{P}_WERROR=ON", "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON"])
    dev_cmds = json.loads((dev / "compile_commands.json").read_text())
    assert all("-Werror" in c["command"] for c in dev_cmds)


def test_makefile_has_the_same_flags_and_werror_only_on_request(package):
    src, _, _ = package
    if shutil.which("make") is None:
        pytest.skip("make not installed")
    lines = _run(["make", "-n", "-B"], cwd=src).stdout.splitlines()
    casadi = next(ln for ln in lines if f"-c {PREFIX}_casadi.c" in ln)
    wrapper = next(ln for ln in lines if f"-c {PREFIX}.c" in ln)
    for flags in (casadi, wrapper):
        assert "-fvisibility=hidden" in flags and "-Werror" not in flags and "-ffast-math" not in flags
    assert "-fno-math-errno" in casadi and "-ffp-contract=off" in casadi and "-fno-math-errno" not in wrapper
    dev = _run(["make", "-n", "-B", "WERROR=-Werror"], cwd=src).stdout
    assert all("-Werror" in ln for ln in dev.splitlines() if " -c " in ln)


def _consumer(tmp: Path, body: str, *args, check=True) -> subprocess.CompletedProcess:
    """Configure a C-less CMake project whose CMakeLists.txt is ``body`` (fast: no compiler checks)."""
    d = tmp / f"consumer{len(list(tmp.glob('consumer*')))}"
    d.mkdir()
    (d / "CMakeLists.txt").write_text("cmake_minimum_required(VERSION 3.14)\nproject(consumer NONE)\n" + body)
    return _run(["cmake", "-S", d, "-B", d / "b", *args], check=check)


def test_find_package_by_version_and_the_namespaced_targets(package, tmp_path):
    _, _, prefix = package
    version = re.search(r"VERSION ([0-9.]+) LANGUAGES C", (package[0] / "CMakeLists.txt").read_text()).group(1)
    body = f"""find_package({PREFIX} ${{WANT}} REQUIRED CONFIG)
get_target_property(link {TARGET} INTERFACE_LINK_LIBRARIES)
message(STATUS "fxt-link=${{link}} version=${{{PREFIX}_VERSION}}")
foreach(t {TARGET}_static {TARGET}_shared)
  if(NOT TARGET ${{t}})
    message(FATAL_ERROR "missing ${{t}}")
  endif()
endforeach()
"""
    pp = f"-DCMAKE_PREFIX_PATH={prefix}"
    r = _consumer(tmp_path, body, pp, f"-DWANT={version}")
    assert f"fxt-link={TARGET}_static version={version}" in r.stdout
    r = _consumer(tmp_path, body, pp, f"-DWANT={version}", f"-D{P}_USE_SHARED=ON")
    assert f"fxt-link={TARGET}_shared" in r.stdout
    major = int(version.split(".")[0])
    r = _consumer(tmp_path, body, pp, f"-DWANT={major + 1}.0", check=False)
    assert r.returncode != 0 and "version" in (r.stdout + r.stderr).lower()


def test_add_subdirectory_builds_no_example_installs_nothing_and_keeps_the_build_type(package, tmp_path):
    src, _, _ = package
    body = f"""add_subdirectory("{src.as_posix()}" fxt)
if(TARGET {PREFIX}_main)
  message(FATAL_ERROR "the example is built under add_subdirectory")
endif()
if(NOT TARGET {TARGET})
  message(FATAL_ERROR "no {TARGET} under add_subdirectory")
endif()
message(STATUS "build-type=[${{CMAKE_BUILD_TYPE}}]")
"""
    d = tmp_path / "parent"
    d.mkdir()
    (d / "CMakeLists.txt").write_text("cmake_minimum_required(VERSION 3.14)\nproject(parent C)\n" + body)
    r = _run(["cmake", "-S", d, "-B", d / "b"])
    assert "build-type=[]" in r.stdout  # the subproject does not force Release on its parent
    install_script = (d / "b" / "fxt" / "cmake_install.cmake").read_text()
    assert f"lib{PREFIX}" not in install_script and f"{PREFIX}Config.cmake" not in install_script


# ----------------------------------------------------------------------------- the C++ client

def _simulate_c(tmp: Path, t_final: float):
    """`fxtsym simulate --backend c` (the CLI, in-process) on the paper's scenario: its npz and json."""
    from fxtsym.cli import main

    cwd = os.getcwd()
    os.chdir(tmp)
    try:
        rc = main(["simulate", "--controller", NAME, "--backend", "c", "--t-final", str(t_final), "--out", "sim"])
    finally:
        os.chdir(cwd)
    assert rc == 0
    return np.load(tmp / "sim" / f"{NAME}.npz"), json.loads((tmp / "sim" / f"{NAME}.json").read_text())


@pytest.fixture(scope="module")
def cpp_loop(package, tmp_path_factory):
    """The C++ client configured and built against the installed package only."""
    if not (shutil.which("c++") or shutil.which("g++") or shutil.which("clang++")):
        pytest.skip("no C++ compiler (c++/g++/clang++): the C++ client is skipped")
    _, _, prefix = package
    b = tmp_path_factory.mktemp("cpp_loop")
    _run(["cmake", "-S", CPP_LOOP, "-B", b, f"-DCMAKE_PREFIX_PATH={prefix}"])
    _run(["cmake", "--build", b])
    exe = b / "cpp_loop"
    assert exe.is_file()
    return exe


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@needs_cxx
def test_cpp_client_reproduces_simulate_backend_c_over_60_s(cpp_loop, tmp_path):
    """The client (own arm model, RK4 with tau held and f_e at the stage times, rk4 admittance) and
    `fxtsym simulate --backend c` (the symbolic plant of fxtsym.models.plant, CasADi's RK4) agree to 1e-10."""
    traj = tmp_path / "traj.txt"
    r = _run([cpp_loop, "--t-final", "60", "--admittance", "rk4", "--trajectory", traj, "--every", "100"])
    got = _parse(r.stdout)
    assert got["not_ok"][0] == 0
    npz, summary = _simulate_c(tmp_path, 60.0)
    rmse_rel = np.abs(got["rmse"] - summary["rmse"]) / np.abs(summary["rmse"])
    state_rel = max(_rel(got["final_q"], npz["q"][-1]), _rel(got["final_dq"], npz["dq"][-1]))
    rows = np.loadtxt(traj)
    k = np.round(rows[:, 0] / 1e-3).astype(int)
    traj_rel = max(_rel(rows[:, 1:3], npz["q"][k]), _rel(rows[:, 7:9], npz["x_r"][k]),
                   _rel(rows[:, 9:11], npz["tau"][k]), _rel(rows[:, 5:7], npz["x"][k]))
    print(f"\ncpp_loop rk4 vs simulate --backend c: rmse {got['rmse']} vs {summary['rmse']}, rel "
          f"{rmse_rel.max():.2e}; final state rel {state_rel:.2e}; trajectory (q, x, x_r, tau) rel {traj_rel:.2e}")
    # the issue asks 1e-6; measured ~1e-14 (the same scheme): 1e-10 catches a model that drifts
    assert rmse_rel.max() <= 1e-10 and state_rel <= 1e-10 and traj_rel <= 1e-10
    # the deployment loop (the library's exact ZOH of (eq10), f_e held over the sample) differs from the
    # simulator's RK4 of (eq10) by the force's variation within a sample only
    lib = _parse(_run([cpp_loop, "--t-final", "60"]).stdout)
    lib_rel = np.abs(lib["rmse"] - summary["rmse"]) / np.abs(summary["rmse"])
    print(f"cpp_loop library admittance vs simulate: rmse {lib['rmse']}, rel {lib_rel.max():.2e}, final q rel "
          f"{_rel(lib['final_q'], npz['q'][-1]):.2e}")
    assert lib["not_ok"][0] == 0 and lib_rel.max() <= 1e-5  # measured 2.2e-6


@needs_cxx
def test_cpp_client_links_the_shared_library_on_request(package, cpp_loop, tmp_path):
    """With FXTSYM_FXT_NN_USE_SHARED the same client links lib<prefix>.so (only the API exported, so a
    missing export would fail the link) and computes the same numbers as the static build."""
    _, _, prefix = package
    b = tmp_path / "shared"
    _run(["cmake", "-S", CPP_LOOP, "-B", b, f"-DCMAKE_PREFIX_PATH={prefix}", f"-D{P}_USE_SHARED=ON"])
    _run(["cmake", "--build", b])
    if shutil.which("readelf"):
        needed = _run(["readelf", "-d", b / "cpp_loop"]).stdout
        assert f"lib{PREFIX}.so" in needed
    shared = _parse(_run([b / "cpp_loop", "--t-final", "1"]).stdout)
    static = _parse(_run([cpp_loop, "--t-final", "1"]).stdout)
    for key in ("rmse", "final_q", "final_dq", "final_e"):
        assert _rel(shared[key], static[key]) <= 1e-12, key


def test_cpp_client_refuses_bad_options(cpp_loop):
    for args in (["--t-final", "-1"], ["--admittance", "euler"], ["--every", "0"], ["--bogus", "1"]):
        r = _run([cpp_loop, *args], check=False)
        assert r.returncode == 2 and args[0] in r.stderr, (args, r.stderr)


# ----------------------------------------------------------------------------- the ctypes client

def _load_run_py():
    import importlib.util

    spec = importlib.util.spec_from_file_location("fxtsym_ctypes_example", RUN_PY)
    mod = importlib.util.module_from_spec(spec)
    keep, sys.dont_write_bytecode = sys.dont_write_bytecode, True  # no __pycache__ in the repository
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.dont_write_bytecode = keep
    return mod


def test_ctypes_layout_read_from_the_header_matches_the_c_compiler(package, tmp_path):
    """The struct layouts run.py derives from the installed header equal sizeof/offsetof of the C
    compiler (a mismatch would silently corrupt the state)."""
    import ctypes

    _, _, prefix = package
    mod = _load_run_py()
    consts, structs = mod.header_layout((prefix / "include" / f"{PREFIX}_cdef.h").read_text(), PREFIX)
    types = mod.ctypes_structs(structs)
    probe = ["#include <stddef.h>", "#include <stdio.h>", f'#include "{PREFIX}.h"', "int main(void) {"]
    want = []
    for tname, fields in structs.items():
        probe.append(f'  printf("%zu\\n", sizeof({tname}));')
        want.append(ctypes.sizeof(types[tname]))
        for fname, _, _ in fields:
            probe.append(f'  printf("%zu\\n", offsetof({tname}, {fname}));')
            want.append(getattr(types[tname], fname).offset)
    probe += ["  return 0;", "}"]
    (tmp_path / "probe.c").write_text("\n".join(probe) + "\n")
    cc = codegen.find_compiler()
    _run([*cc, "-std=c99", "-I", prefix / "include", "probe.c", "-o", "probe"], cwd=tmp_path)
    got = [int(v) for v in _run([tmp_path / "probe"]).stdout.split()]
    assert got == want
    assert {f"{PREFIX}_state", f"{PREFIX}_inputs"} <= set(structs) and consts[f"{P}_OK"] == 0


def test_cdef_header_is_plain_c_declaring_the_public_api(package, tmp_path):
    """<prefix>_cdef.h: no preprocessor line, valid C99 on its own, the same functions as the
    header's <PREFIX>_API declarations; parsed by pycparser and loaded by cffi where installed."""
    _, _, prefix = package
    cdef = (prefix / "include" / f"{PREFIX}_cdef.h").read_text()
    assert not [ln for ln in cdef.splitlines() if ln.lstrip().startswith("#")]
    cc = codegen.find_compiler()
    _run([*cc, "-std=c99", "-pedantic", "-Wall", "-Werror", "-fsyntax-only", "-x", "c",
          prefix / "include" / f"{PREFIX}_cdef.h"], cwd=tmp_path)
    code = re.sub(r"/\*.*?\*/", " ", cdef, flags=re.S)
    declared = set(re.findall(rf"\b({PREFIX}_\w+)\s*\(", code))
    assert declared == _public_functions((prefix / "include" / f"{PREFIX}.h").read_text())
    try:
        import pycparser
    except ImportError:
        pycparser = None
    if pycparser is not None:
        ast = pycparser.CParser().parse(code)
        names = {getattr(ext, "name", None) for ext in ast.ext}
        assert declared <= names and f"{PREFIX}_state" in names
    try:
        import cffi
    except ImportError:
        return
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    lib = ffi.dlopen(str(prefix / "lib" / f"lib{PREFIX}.so"))
    s = ffi.new(f"{PREFIX}_state *")
    assert getattr(lib, f"{PREFIX}_init")(s) == 0 and s.e[0] == 0.0


def test_ctypes_example_refuses_a_missing_library(tmp_path):
    r = _run([sys.executable, RUN_PY, "--prefix", tmp_path / "nowhere"], check=False)
    assert r.returncode == 2 and "--lib" in r.stderr and "does not exist" in r.stderr


@needs_cxx
def test_ctypes_example_agrees_with_the_cpp_client(package, cpp_loop):
    _, _, prefix = package
    r = _run([sys.executable, RUN_PY, "--prefix", prefix, "--t-final", "1"], timeout=300)
    py = _parse(r.stdout)
    cpp = _parse(_run([cpp_loop, "--t-final", "1"]).stdout)
    assert py["not_ok"][0] == 0 and py["final_t"][0] == cpp["final_t"][0] == 1.0
    for key in ("rmse", "final_q", "final_dq", "final_e"):
        assert _rel(py[key], cpp[key]) <= 1e-9, (key, py[key], cpp[key])
