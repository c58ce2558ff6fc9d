"""Generated C of the registered controllers (``fxtsym export-c``) against the in-memory CasADi Functions.

The C is compiled once per session (module fixture) with the strict flags and
no warning switched off; every test needing a compiler skips with a clear
message without one. The templates ship inside the package and are read with
``importlib.resources`` (checked from a zip import, where no source tree exists).
"""
from __future__ import annotations

import concurrent.futures
import ctypes
import os
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from fxtsym import codegen, config, sim
from fxtsym.laws import registry

NAMES = registry.names()
ROOT = Path(__file__).resolve().parents[1]
STATUS = codegen.STATUS
DP = ctypes.POINTER(ctypes.c_double)


def _have_cc() -> bool:
    return codegen.compiler_available()


needs_cc = pytest.mark.skipif(not _have_cc(), reason="no C compiler found (cc/gcc/clang, $CC): C tests skipped")


def scen_args(code, t, q, dq, fe, xa, W) -> tuple:
    """Old-style ``(t, q, dq, fe, xa, W)`` as the new API's arguments with the scenario's schedules:
    ``in`` = scenario_inputs(t), ``e = xa - [x_d(t); dx_d(t)]`` (the values of Controller.step)."""
    xd, dxd, _ = (np.asarray(v, float).ravel() for v in code.desired(t)) if np.isfinite(t) else (
        np.zeros(code.m),) * 3
    xa = np.asarray(xa, float)
    e = np.concatenate([xa[:code.m] - xd, xa[code.m:] - dxd])
    inp = codegen.reference_inputs(code, t if np.isfinite(t) else 0.0)
    return t, q, dq, fe, inp, e, W


def exact_args(code, t, q, dq, fe, xa, W) -> tuple:
    """The same with x_d := x_r, dx_d := dx_r, e = 0: x_r is exactly ``xa[:m]`` (edge tests)."""
    t, q, dq, fe, inp, e, W = scen_args(code, t, q, dq, fe, xa, W)
    xa = np.asarray(xa, float)
    if "x_d" in inp:
        inp = dict(inp, x_d=xa[:code.m].copy(), dx_d=xa[code.m:].copy())
        e = np.zeros(code.n_xa)
    return t, q, dq, fe, inp, e, W


def ref_step(code, *old, exact=True):
    return codegen.reference_step(code, *(exact_args if exact else scen_args)(code, *old))


def ref_update(code, *old, exact=True):
    t, q, dq, fe, inp, e, W = (exact_args if exact else scen_args)(code, *old)
    return codegen.reference_update(code, t, code.dt, q, dq, fe, inp, e, W)


def ref_step_update(code, *old, exact=True):
    t, q, dq, fe, inp, e, W = (exact_args if exact else scen_args)(code, *old)
    return codegen.reference_step_update(code, t, code.dt, q, dq, fe, inp, e, W)


class CLib:
    """ctypes view of one exported wrapper, called with old-style ``(t, q, dq, fe, xa, W)``
    (converted by :func:`exact_args`, or :func:`scen_args` with ``exact=False``)."""

    def __init__(self, path: Path, code: codegen.ControllerCode):
        from test_c_api import API

        self.code = code
        self.api = API(path, code)

    def _prep(self, old, exact):
        t, q, dq, fe, inp, e, W = (exact_args if exact else scen_args)(self.code, *old)
        return t, q, dq, fe, self.api.inputs(inp), self.api.state(e, W)

    def step(self, t, q, dq, fe, xa, W, *, null=None, exact=True):
        t, q, dq, fe, inp, s = self._prep((t, q, dq, fe, xa, W), exact)
        tau = np.full(self.code.n, 7.0)
        ptr = {"q": self.api._p(q), "dq": self.api._p(dq), "fe": self.api._p(fe), "s": ctypes.byref(s)}
        if null:
            ptr[null] = None
        st = self.api._step(ctypes.c_double(t), ptr["q"], ptr["dq"], ptr["fe"], ctypes.byref(inp), ptr["s"],
                            tau.ctypes.data_as(DP))
        return st, tau

    def step_update(self, t, q, dq, fe, xa, W, *, exact=True):
        t, q, dq, fe, inp, s = self._prep((t, q, dq, fe, xa, W), exact)
        st, tau = self.api.step_update(t, self.code.dt, q, dq, fe, inp, s)
        return st, tau, np.array(list(s.e)), np.array(list(s.W)[:self.code.n_W])

    def update(self, t, q, dq, fe, xa, W, *, exact=True):
        st, _, e, w = self.step_update(t, q, dq, fe, xa, W, exact=exact)
        return st, e, w


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """All six controllers exported (with the benchmark files) and compiled to shared libraries."""
    if not _have_cc():
        pytest.skip("no C compiler found (cc/gcc/clang, $CC): C tests skipped")
    root = tmp_path_factory.mktemp("cexport")
    sc = config.paper_scenario()
    # IBLF's constant bound comes from the scenario: its runtime bounds are refused (scenario schedules)
    res = {nm: codegen.export_c(nm, sc, root / nm, bench=True,
                                **({"bounds": "scenario"} if nm.startswith("iblf") else {})) for nm in NAMES}

    def comp(nm):
        return nm, codegen.compile_shared(res[nm].out_dir, res[nm].prefix)

    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        libs = dict(ex.map(comp, NAMES))
    return {nm: (res[nm], libs[nm]) for nm in NAMES}


def valid_states(code: codegen.ControllerCode, N: int, seed: int, margin: float = 0.97) -> dict:
    """``N`` random states strictly inside the guard set ``lower < x, x_r < upper`` (shrunk by ``margin``
    about its middle; for (kc): ``|x_i|, |x_r_i| < margin k_c_i(t)``)."""
    rng = np.random.default_rng(seed)
    M = 4 * N
    t = rng.uniform(0, 60, M)
    q = np.vstack([rng.uniform(-np.pi, np.pi, M), rng.choice([-1, 1], M) * rng.uniform(0.15, np.pi - 0.15, M)])
    zeros = lambda k: np.zeros((k, M))  # noqa: E731
    out = code.step.map(M).call({"t": t[None, :], "q": q, "dq": zeros(code.n), "fe": zeros(code.m),
                                 "xa": zeros(code.n_xa), "W": zeros(code.n_W)})
    x = np.asarray(out["x"])
    lo = np.maximum(np.asarray(out["lower"]), -np.asarray(out["k_c"]))
    hi = np.minimum(np.asarray(out["upper"]), np.asarray(out["k_c"]))
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    ok = np.all(np.abs(x - mid) < margin * half, axis=0)
    idx = np.flatnonzero(ok)[:N]
    assert idx.size == N, "sampler found too few valid states"
    t, q, mid, half = t[idx], q[:, idx], mid[:, idx], half[:, idx]
    xr = mid + rng.uniform(-margin, margin, (code.m, N)) * half
    xa = np.vstack([xr, rng.normal(0, 0.2, (code.m, N))])
    return {"t": t[None, :], "q": q, "dq": rng.normal(0, 0.5, (code.n, N)), "fe": rng.normal(0, 2, (code.m, N)),
            "xa": xa, "W": rng.normal(0, 0.5, (code.n_W, N))}


def _guard_set(code: codegen.ControllerCode, t: float, q) -> tuple:
    """``(lower, upper)`` the C checks at ``(t, q)`` (the guard outputs of ``<prefix>_tau``)."""
    out = code.step(t=t, q=q, dq=np.zeros(code.n), fe=np.zeros(code.m), xa=np.zeros(code.n_xa), W=np.zeros(code.n_W))
    k = np.asarray(out["k_c"]).ravel()
    return (np.maximum(np.asarray(out["lower"]).ravel(), -k), np.minimum(np.asarray(out["upper"]).ravel(), k))


def special_states(code: codegen.ControllerCode) -> dict:
    """z1 = 0 exactly, z2 ~ 0 (dq = J^-1 alpha), W = 0, and x approaching the bound (1 - 10^-k) lower."""
    f = code.step
    cols = []
    base_t, base_q = 7.3, np.array([0.9, 2.2])
    x = np.asarray(f(t=base_t, q=base_q, dq=np.zeros(code.n), fe=np.zeros(code.n), xa=np.zeros(code.n_xa),
                     W=np.zeros(code.n_W))["x"]).ravel()
    for dxr in (0.0, 0.05):
        xa = np.concatenate([x, [dxr, -dxr]])  # x_r = x exactly: z1 = 0
        o = f(t=base_t, q=base_q, dq=np.zeros(code.n), fe=np.zeros(code.n), xa=xa, W=np.zeros(code.n_W))
        assert np.all(np.asarray(o["z1"]) == 0.0)
        J = np.asarray(code.kinematics(base_q)[1])
        dq_z2 = np.linalg.solve(J, np.asarray(o["alpha"]).ravel())  # z2 = J dq - alpha ~ 0
        for dq in (np.zeros(code.n), dq_z2):
            cols.append((base_t, base_q, dq, np.zeros(code.n), xa, np.zeros(code.n_W)))
    # approaching the lower edge of the guard set on axis 2 (x2 -> lower_2; the upper edge lies beyond the
    # reach of the paper's arm from the task origin fk(q0)) with x_r at the origin
    lo = _guard_set(code, base_t, base_q)[0]
    for k in range(2, 9):
        target = np.array([0.02, (1 - 10.0 ** -k) * lo[1]])
        q = np.array([1.2, 1.0])
        for _ in range(60):
            xq, J = (np.asarray(v) for v in code.kinematics(q))
            q = q + np.linalg.solve(J, target - xq.ravel())
        assert np.allclose(np.asarray(code.kinematics(q)[0]).ravel(), target, rtol=0, atol=1e-15)
        cols.append((base_t, q, np.array([0.1, -0.2]), np.array([0.5, -1.0]),
                     np.array([0.0, 0.0, 0.01, 0.0]), np.full(code.n_W, 0.1)))
    names = ("t", "q", "dq", "fe", "xa", "W")
    return {nm: np.column_stack([np.atleast_1d(np.asarray(c[i], float)) for c in cols]) for i, nm in enumerate(names)}


def max_rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), np.finfo(float).tiny)))


# ----------------------------------------------------------------------------- export, compile, hygiene

def test_export_c_writes_planned_files_and_is_deterministic(tmp_path):
    """Same input -> same bytes; exactly the planned files; the header documents every argument."""
    sc = config.paper_scenario()
    a = codegen.export_c("iblf-nn", sc, tmp_path / "a", bounds="scenario")
    b = codegen.export_c("iblf-nn", sc, tmp_path / "b", bounds="scenario")
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == codegen.planned_files("iblf-nn")
    for nm in names:
        assert (tmp_path / "a" / nm).read_bytes() == (tmp_path / "b" / nm).read_bytes(), nm
    header = (tmp_path / "a" / f"{a.prefix}.h").read_text()
    for arg in ["t", "q", "dq", "fe", "in", "s", "dt"] + list(a.code.eval_fn.name_out()):
        assert f" {arg} " in header, f"{arg} undocumented"
    assert "E_OUTSIDE" in header and "tau = 0" in header and "expm(A dt)" in header
    assert "x = fk(q) - origin" in header and "counter-clockwise" in header
    # a different scenario gives different code (the gains are constants in the C)
    sc2 = config.from_dict({"gains": {"k1": [6, 22]}})
    codegen.export_c("iblf-nn", sc2, tmp_path / "c", bounds="scenario")
    gen = f"{a.prefix}_casadi.c"
    assert (tmp_path / "c" / gen).read_bytes() != (tmp_path / "a" / gen).read_bytes()
    assert b.manifest["files"] == a.manifest["files"]


@pytest.mark.slow
def test_export_c_deterministic_across_processes_and_hash_seeds(tmp_path):
    """Regenerating in fresh interpreters with different PYTHONHASHSEED gives identical bytes."""
    outs = []
    for seed in ("0", "4242"):
        out = tmp_path / f"s{seed}"
        env = dict(os.environ, PYTHONHASHSEED=seed)
        subprocess.run([sys.executable, "-m", "fxtsym.cli", "export-c", "--controller", "fxt-nn", "--out", str(out)],
                       check=True, env=env, capture_output=True, timeout=300)
        outs.append(out)
    for p in outs[0].iterdir():
        if p.name in (".fxtsym.lock", "export.manifest.json"):  # who wrote it and when (fxtsym._io.report_set)
            continue
        assert p.read_bytes() == (outs[1] / p.name).read_bytes(), p.name


def _strict_compile(cc: list, src: str, cwd: Path, out: Path, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([*cc, *codegen.STRICT_CFLAGS, "-O2", *extra, "-c", src, "-o", str(out)], cwd=cwd,
                          capture_output=True, text=True)


def test_strict_flags_switch_no_warning_off():
    """The one set of flags is the strict one; neither the driver nor the shipped build files turn a
    warning off (no -Wno-*, no -w, no diagnostic pragma in the templates)."""
    assert codegen.STRICT_CFLAGS == ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
    for name in codegen.template_names():
        text = codegen.template_text(name)
        assert "-Wno-" not in text and "diagnostic ignored" not in text, name
        assert not any(tok == "-w" for tok in text.split()), name


@needs_cc
def test_generated_c_compiles_with_strict_flags_and_no_suppression(built, tmp_path):
    """Every file of an export (CasADi's generated code included) builds with
    -std=c99 -Wall -Wextra -Werror -pedantic and nothing else; the check can fail: CasADi's raw output,
    without the (void) marks of mark_unused_parameters, is rejected for -Wunused-parameter."""
    res, lib = built["fxt-nn"]
    assert lib.is_file()
    d = res.out_dir
    sources = sorted(p.name for p in d.glob("*.c"))
    assert f"{res.prefix}_casadi.c" in sources and f"{res.prefix}_plant_casadi.c" in sources
    cc = codegen.find_compiler()
    for src in sources:
        r = _strict_compile(cc, src, d, tmp_path / (src + ".o"))
        assert r.returncode == 0 and "warning" not in r.stderr, (src, r.stderr)
    raw = tmp_path / "raw"
    raw.mkdir()
    gen = ca.CodeGenerator("raw_casadi.c", {"with_header": True, "casadi_real": "double",
                                            "casadi_int": "long long int"})
    for f in res.code.functions():
        gen.add(f)
    gen.generate(str(raw) + os.sep)
    r = _strict_compile(cc, "raw_casadi.c", raw, raw / "raw.o")
    assert r.returncode != 0 and "unused-parameter" in r.stderr
    marked = codegen.mark_unused_parameters((raw / "raw_casadi.c").read_text())
    (raw / "marked_casadi.c").write_text(marked)
    r = _strict_compile(cc, "marked_casadi.c", raw, raw / "marked.o")
    assert r.returncode == 0, r.stderr


def test_mark_unused_parameters_touches_only_definitions():
    src = ("static int f(const double** arg, double* w, int mem) {\n  return 0;\n}\n"
           "int g(void) {\n  return 1;\n}\n"
           "int h(int a);\n"
           "  if (x) {\n"
           "static const long long s0[3] = {1, 2, 3};\n")
    out = codegen.mark_unused_parameters(src).splitlines()
    assert out[1] == "  (void)arg; (void)w; (void)mem;"
    assert out[2:] == src.splitlines()[1:]  # g(void), the prototype, statements and data untouched


@pytest.mark.skipif(shutil.which("clang") is None, reason="clang not installed: clang build skipped")
def test_generated_c_compiles_with_strict_clang_flags(built):
    res, _ = built["fxt-nn"]
    codegen.compile_objects(res.out_dir, sorted(p.name for p in res.out_dir.glob("*.c")), cc="clang")


@needs_cc
@pytest.mark.skipif(shutil.which("nm") is None, reason="nm (binutils) not installed")
def test_generated_c_has_no_mutable_static_data_and_no_heap(built):
    """Thread safety / no allocation: no .data/.bss symbols, no malloc/free in the library objects."""
    for nm in NAMES:
        res, _ = built[nm]
        for obj in (f"{res.prefix}_casadi.o", f"{res.prefix}.o"):
            out = subprocess.run(["nm", obj], cwd=res.out_dir, capture_output=True, text=True, check=True).stdout
            syms = [line.split() for line in out.splitlines() if line.strip()]
            mutable = [s for s in syms if len(s) == 3 and s[1] in "bBdDcCgGsS"]
            assert not mutable, (nm, obj, mutable)
            undefined = {s[-1] for s in syms if s[-2] == "U"}
            assert not undefined & {"malloc", "calloc", "realloc", "free"}, (nm, obj, undefined)


# ----------------------------------------------------------------------------- templates, registry, JIT

def _package_dir() -> Path:
    return Path(codegen.__file__).resolve().parents[1]


def test_templates_are_found_through_importlib_resources_from_a_zip(tmp_path):
    """The templates are package data read with importlib.resources: importing fxtsym from a zip file
    (no source tree, no file paths) still lists and renders every template, byte-identical."""
    import zipfile

    pkg = _package_dir()
    zpath = tmp_path / "fxtsym_only.zip"
    with zipfile.ZipFile(zpath, "w") as z:
        for f in sorted(pkg.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts:
                z.write(f, Path("fxtsym") / f.relative_to(pkg))
    script = (
        "import sys, json, re\n"
        "sys.meta_path = [f for f in sys.meta_path if '__editable__' not in repr(f)]\n"
        f"sys.path.insert(0, {str(zpath)!r})\n"
        "from fxtsym.codegen import _render as r\n"
        f"assert r.__file__.startswith({str(zpath)!r}), r.__file__\n"
        "out = {}\n"
        "for nm in r.template_names():\n"
        "    text = r.template_text(nm)\n"
        "    keys = set(re.findall(r'{{([A-Za-z_][A-Za-z0-9_]*)}}', text))\n"
        "    out[nm] = r.render_template(nm, {k: '<' + k + '>' for k in keys})\n"
        "print(json.dumps(out))\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    import json
    import re

    got = json.loads(r.stdout.splitlines()[-1])
    on_disk = sorted(p.name for p in (pkg / "codegen" / "templates").glob("*.in"))
    assert sorted(got) == on_disk == codegen.template_names()
    for nm, text in got.items():
        src = (pkg / "codegen" / "templates" / nm).read_text()
        keys = set(re.findall(r"{{([A-Za-z_][A-Za-z0-9_]*)}}", src))
        assert text == codegen.render(src, {k: f"<{k}>" for k in keys}), nm


def test_every_template_is_listed_as_package_data():
    """Each template the C target renders is shipped: it matches the package-data globs of pyproject.toml."""
    import tomllib

    pyproject = ROOT / "pyproject.toml"
    if not pyproject.is_file():
        pytest.skip("pyproject.toml not beside the tests (installed test run)")
    globs = tomllib.loads(pyproject.read_text())["tool"]["setuptools"]["package-data"]["fxtsym"]
    pkg = _package_dir()
    shipped = {p.relative_to(pkg).as_posix() for g in globs for p in pkg.glob(g)}
    used = set(codegen.C_TEMPLATES) | set(codegen.BENCH_TEMPLATES)
    assert used <= set(codegen.template_names())
    missing = sorted(nm for nm in codegen.template_names() if f"codegen/templates/{nm}" not in shipped)
    assert not missing, f"templates not matched by package-data globs {globs}: {missing}"


def test_render_template_refuses_missing_values_and_unknown_templates():
    with pytest.raises(KeyError, match="placeholder {{prefix}} has no value"):
        codegen.render_template("Makefile.in", {"title": "T", "name": "n"})
    with pytest.raises(codegen.ExportError, match="not found in package data"):
        codegen.render_template("nope.c.in", {})


@pytest.mark.parametrize("name", NAMES)
def test_header_title_and_description_come_from_the_registry(name):
    """No second list of titles: the C header's title and description are the registry entry's."""
    s = registry.spec(name)
    from fxtsym.codegen import _c_code

    assert _c_code._title(name) == (s.title, s.description)
    assert _c_code._title("not-registered") == ("not-registered", "")


def test_header_names_registry_title(tmp_path):
    res = codegen.export_c("iblf-nn", None, tmp_path / "h", bounds="scenario")
    header = (tmp_path / "h" / f"{res.prefix}.h").read_text()
    s = registry.spec("iblf-nn")
    assert f"exported {s.title} controller (iblf-nn)" in header and s.description in header


@needs_cc
def test_jit_compiles_once_per_source_and_flags_and_equals_function(tmp_path, monkeypatch):
    """The one compiler driver's JIT: the loaded library equals the Function; a second call reuses the
    cached library (same file, not rewritten); other flags give another library; no compiler -> None."""
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(tmp_path / "cache"))
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y")
    f = ca.Function("fxtsym_jit_probe", [x, y], [ca.sin(x) * y + ca.exp(-x ** 2), ca.sumsqr(x) / y],
                    ["x", "y"], ["a", "b"])
    j = codegen.jit(f)
    assert j is not None and list(j.name_out()) == ["a", "b"]
    rng = np.random.default_rng(4)
    for _ in range(5):
        xv, yv = rng.normal(size=3), rng.uniform(0.5, 2)
        for got, want in zip(j(xv, yv), f(xv, yv)):
            assert max_rel(got, want) <= 1e-15
    libs = sorted((tmp_path / "cache").glob("*.so"))
    assert len(libs) == 1
    stamp = libs[0].stat().st_mtime_ns
    assert codegen.jit(f) is not None
    assert sorted((tmp_path / "cache").glob("*.so")) == libs and libs[0].stat().st_mtime_ns == stamp
    assert codegen.jit(f, flags=("-O1",)) is not None
    assert len(list((tmp_path / "cache").glob("*.so"))) == 2
    assert not list((tmp_path / "cache").glob(".*.tmp"))
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.delenv("CC", raising=False)
    assert not codegen.compiler_available()
    assert codegen.jit(f, flags=("-O3",)) is None


def test_export_default_out_dir_is_relative_to_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = codegen.export_c("iblf", None, bounds="scenario")
    assert res.out_dir == Path("codegen") / "build" / "iblf"
    assert sorted(p.name for p in (tmp_path / "codegen" / "build" / "iblf").iterdir()) == \
        codegen.planned_files("iblf")


def test_export_write_failure_leaves_no_partial_file(tmp_path, monkeypatch):
    """Files are replaced atomically: a write that fails mid-export leaves the old file intact and no
    temporary file behind, and is reported as ExportError."""
    from fxtsym.codegen import _export

    out = tmp_path / "o"
    codegen.export_c("iblf", None, out, bounds="scenario")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / "main.c").write_text("mine\n")
    real = _export.atomic_path

    def failing(path, *a, **k):
        if Path(path).name == "main.c":
            raise OSError(28, "No space left on device")
        return real(path, *a, **k)

    monkeypatch.setattr(_export, "atomic_path", failing)
    with pytest.raises(codegen.ExportError, match="cannot write.*No space left"):
        codegen.export_c("iblf", None, out, force=True, bounds="scenario")
    assert (out / "main.c").read_text() == "mine\n"
    assert sorted(p.name for p in out.iterdir()) == sorted(before)  # no .tmp left


@needs_cc
def test_guard_uses_lower_and_upper_separately(tmp_path):
    """k_l < x_r < k_u with distinct edges (asymmetric runtime bounds): raising only the lower edge makes a
    state with x_r between -k_u and k_l E_OUTSIDE in C and in the twin; a check of |x_r| < k_u would accept it."""
    from test_c_api import API

    sc = config.from_dict({"constraints": {"lower": ["-0.4", "-0.4"], "upper": ["0.4", "0.4"]}})
    res = codegen.export_c("tviblf", sc, tmp_path / "asym")
    code = res.code
    assert code.input_names[3:] == ("k_l", "dk_l", "ddk_l", "k_u", "dk_u", "ddk_u")
    api = API(codegen.compile_shared(res.out_dir, res.prefix, opt="-O0"), code)
    t, q, dq, fe = 7.3, np.array([0.5, 2.0]), np.array([0.1, -0.3]), np.array([0.5, 1.0])
    x = np.asarray(code.kinematics(q)[0]).ravel()
    inp = codegen.reference_inputs(code, t)
    inp["x_d"] = x - 0.01
    inp["k_l"] = np.array([-0.4, -0.28])
    e = np.zeros(4)
    st, _ = api.step(t, q, dq, fe, api.inputs(inp), api.state(e))
    assert st == codegen.reference_step(code, t, q, dq, fe, inp, e, np.zeros(0))[0] == STATUS["OK"]
    inp["x_d"] = np.array([x[0] - 0.01, -0.33])  # inside (-k_u, k_u), below the raised lower edge
    st, _ = api.step(t, q, dq, fe, api.inputs(inp), api.state(e))
    assert st == codegen.reference_step(code, t, q, dq, fe, inp, e, np.zeros(0))[0] == STATUS["E_OUTSIDE"]


# ----------------------------------------------------------------------------- outputs equal the Function

@needs_cc
@pytest.mark.parametrize("name", NAMES)
def test_c_controller_equals_function_on_1e4_valid_states_and_limits(built, name):
    """Every output of the generated step equals the in-memory Function (1e4 random states in the safe set,
    z1 = 0, z2 ~ 0, W = 0, x -> k_c); both are finite there (the finite limits of Remark 1)."""
    res, lib = built[name]
    code = res.code
    ext = ca.external(code.prefix + "_ctrl", str(lib))
    assert list(ext.name_in()) == list(code.step.name_in()) and list(ext.name_out()) == list(code.step.name_out())
    N = 10_000
    states = valid_states(code, N, seed=11)
    spec = special_states(code)
    allx = {k: np.hstack([states[k], spec[k]]) for k in states}
    M = N + spec["t"].shape[1]
    want = code.step.map(M)(**allx)
    got = ext.map(M)(**allx)
    worst = 0.0
    for k in code.step.name_out():
        a, b = np.asarray(got[k]), np.asarray(want[k])
        assert np.all(np.isfinite(b)), f"{name}: Function output {k} not finite in the safe set"
        assert np.all(np.isfinite(a)), f"{name}: C output {k} not finite"
        worst = max(worst, max_rel(a, b))
    assert worst <= 1e-12, f"{name}: max rel error C vs Function {worst:.3g}"


@needs_cc
@pytest.mark.parametrize("name", ["tviblf", "fxt-nn"])
def test_c_step_and_update_match_python_reference(built, name):
    """The status-checked wrapper (_step/_update through ctypes) equals the Python twin on valid states."""
    res, lib = built[name]
    code = res.code
    c = CLib(lib, code)
    st = valid_states(code, 500, seed=5)
    spec = special_states(code)
    for j in range(500 + spec["t"].shape[1]):
        S = st if j < 500 else spec
        jj = j if j < 500 else j - 500
        args = [S["t"][0, jj]] + [S[k][:, jj] for k in ("q", "dq", "fe", "xa", "W")]
        s_c, tau_c = c.step(*args, exact=False)
        s_p, tau_p = ref_step(code, *args, exact=False)
        assert s_c == s_p
        if s_c == STATUS["E_TAU_LIMIT"]:  # x -> bound: the law is above the sanity limit (tau = 0)
            assert np.max(np.abs(np.asarray(code.step(*args)[0]))) > codegen.TAU_LIMIT and np.all(tau_c == 0)
            continue
        assert s_c == STATUS["OK"]
        assert max_rel(tau_c, tau_p) <= 1e-12
        full_tau = np.asarray(code.step(*args)[0]).ravel()
        # the exported law (runtime x_d, k_c; e; rewritten, fxtsym.codegen._rewrite) is the step's tau: 1e-11
        # relative, and 1e-13 N m where tau itself is rounding noise (z1 = 0, z2 ~ 0, W = 0: tau ~ 1e-14)
        assert np.all(np.abs(tau_c - full_tau) <= 1e-11 * np.abs(full_tau) + 1e-13), (tau_c, full_tau)
        u_c, xa_c, w_c = c.update(*args, exact=False)
        u_p, xa_p, w_p = ref_update(code, *args, exact=False)
        assert u_c == u_p == STATUS["OK"]
        assert max_rel(xa_c, xa_p) <= 1e-12 and max_rel(w_c, w_p) <= 1e-12
        b_c = c.step_update(*args, exact=False)
        b_p = ref_step_update(code, *args, exact=False)
        assert b_c[0] == b_p[0] == STATUS["OK"]
        for got, ref, alone in zip(b_c[1:], b_p[1:], (tau_c, xa_c, w_c)):
            assert max_rel(got, ref) <= 1e-12 and max_rel(got, alone) <= 1e-12


# ----------------------------------------------------------------------------- status codes

def _nominal(code):
    t, q = 7.3, np.array([0.9, 2.2])
    x = np.asarray(code.kinematics(q)[0]).ravel()
    xa = np.concatenate([x - 0.01, [0.02, -0.01]])
    return [t, q, np.array([0.1, -0.3]), np.array([0.5, 1.0]), xa, np.full(code.n_W, 0.2)]


@needs_cc
@pytest.mark.parametrize("name", ["tviblf", "fxt-nn"])
def test_c_step_status_codes_and_defined_outputs(built, name):
    """Non-finite input, outside the safe set, singular J, overflow, NULL: documented status, tau = 0."""
    res, lib = built[name]
    code = res.code
    c = CLib(lib, code)
    nom = _nominal(code)
    st, tau = c.step(*nom)
    assert st == STATUS["OK"] and np.all(np.isfinite(tau)) and np.any(tau != 0)

    def expect(args, status):
        s_c, tau_c = c.step(*args)
        s_p, _ = ref_step(code, *args)
        assert s_c == s_p == status, (s_c, s_p, status)
        b_c, b_tau, b_xa, b_w = c.step_update(*args)
        b_p = ref_step_update(code, *args)
        assert b_c == b_p[0] == status
        for got, ref in zip((b_tau, b_xa, b_w), b_p[1:]):
            assert np.allclose(got, ref, rtol=1e-13, atol=0, equal_nan=True)
        if status != STATUS["OK"]:
            assert np.all(tau_c == 0.0) and np.all(b_tau == 0.0)
            assert np.array_equal(b_w, np.asarray(args[5], float), equal_nan=True)  # weights held
        return tau_c

    for i in range(6):  # every input, NaN and inf
        if i == 5 and code.n_W == 0:
            continue
        for bad in (np.nan, np.inf, -np.inf):
            args = [a.copy() if isinstance(a, np.ndarray) else a for a in nom]
            if i == 0:
                args[0] = bad
            else:
                args[i][-1] = bad
            expect(args, STATUS["E_NONFINITE_INPUT"])
    # outside the safe set: x beyond k_c (q2 = 0.3: |x| ~ 0.59 > k_c), then x_r beyond k_c
    out_q = list(nom)
    out_q[1] = np.array([0.0, 0.3])
    out_q[4] = np.array([0.0, 0.0, 0.0, 0.0])
    expect(out_q, STATUS["E_OUTSIDE"])
    out_r = [a.copy() if isinstance(a, np.ndarray) else a for a in nom]
    out_r[4][0] = 0.7
    expect(out_r, STATUS["E_OUTSIDE"])
    # x_r exactly on either edge is outside (lower < x_r < upper is required)
    lo, hi = _guard_set(code, nom[0], nom[1])
    assert np.array_equal(lo, -hi)  # the paper's symmetric (kc): lower = -|k_c|, upper = |k_c|
    for edge in (lo[1], hi[1]):
        at = [a.copy() if isinstance(a, np.ndarray) else a for a in nom]
        at[4][1] = edge
        expect(at, STATUS["E_OUTSIDE"])
    inside = [a.copy() if isinstance(a, np.ndarray) else a for a in nom]
    inside[4][1] = np.nextafter(hi[1], 0.0)  # one ulp inside passes the guard (the law may then overflow)
    s_in, _ = c.step(*inside)
    assert s_in == ref_step(code, *inside)[0] and s_in != STATUS["E_OUTSIDE"]
    # singular Jacobian: q2 = pi puts the tip at the origin (inside the set), det J = l1 l2 sin(pi) ~ 1e-17
    sing = list(nom)
    sing[1] = np.array([0.4, np.pi])
    sing[4] = np.array([0.01, -0.01, 0.0, 0.0])
    if code.check_jacobian:
        expect(sing, STATUS["E_SINGULAR"])
    else:
        expect(sing, STATUS["OK"])
        tau_s = c.step(*sing, exact=False)[1]
        assert max_rel(tau_s, np.asarray(code.step(*sing)[0]).ravel()) <= 1e-11
    # overflow of the law: huge joint rates
    big = list(nom)
    big[2] = np.array([1e308, 1e308])  # finite, but J dq and the law overflow
    expect(big, STATUS["E_NONFINITE_OUTPUT"])
    # NULL pointers
    for which in ("q", "dq", "fe", "s"):
        s_c, tau_c = c.step(*nom, null=which)
        assert s_c == STATUS["E_NULL"] and np.all(tau_c == 0.0)


@needs_cc
@pytest.mark.parametrize("name", ["tviblf", "fxt-nn"])
def test_c_update_on_failure_holds_weights_and_advances_admittance(built, name):
    res, lib = built[name]
    code = res.code
    c = CLib(lib, code)
    nom = _nominal(code)
    st, xa_ok, _ = c.update(*nom)
    assert st == STATUS["OK"]
    bad_q = list(nom)
    bad_q[1] = np.array([np.nan, 1.0])
    st, xa1, w1 = c.update(*bad_q)
    assert st == STATUS["E_NONFINITE_INPUT"]
    assert np.array_equal(xa1, xa_ok)  # (eq10) does not need q
    assert np.array_equal(w1, nom[5])
    out = list(nom)
    out[1] = np.array([0.0, 0.3])
    st, xa2, w2 = c.update(*out)
    assert st == STATUS["E_OUTSIDE"] and np.array_equal(w2, nom[5]) and np.all(np.isfinite(xa2))
    bad_fe = list(nom)
    bad_fe[3] = np.array([np.inf, 0.0])
    st, xa3, w3 = c.update(*bad_fe)
    assert st == STATUS["E_NONFINITE_INPUT"] and np.array_equal(xa3, exact_args(code, *nom)[5])  # e held
    assert np.array_equal(w3, nom[5])
    for args in (bad_q, out, bad_fe):
        s_p, xa_p, w_p = ref_update(code, *args)
        s_c, xa_c, w_c = c.update(*args)
        assert s_p == s_c and np.array_equal(xa_p, xa_c) and np.array_equal(w_p, w_c)


@needs_cc
@pytest.mark.slow
def test_c_step_refuses_the_literal_negative_bound(tmp_path):
    """Reading kc_sign='literal' (k_c2 < 0, empty constraint set as printed): status E_BOUND, tau = 0."""
    sc = config.from_dict({"readings": {"kc_sign": "literal"}})
    res = codegen.export_c("iblf", sc, tmp_path / "lit", reference="scenario", bounds="scenario")
    lib = codegen.compile_shared(res.out_dir, res.prefix)
    c = CLib(lib, res.code)
    st, tau = c.step(*_nominal(res.code))
    assert st == STATUS["E_BOUND"] and np.all(tau == 0.0)


# ----------------------------------------------------------------------------- discrete update scheme

@needs_cc
@pytest.mark.parametrize("name", ["tviblf", "fxt-nn"])
def test_update_is_exact_zoh_of_eq10_and_euler_of_weight_law(built, name):
    """The C's x_r(t + DT) = x_d(t + DT) + e_next equals a fine RK4 integration of the step's own dxa (eq10)
    with f_e held (1e-12); W_next = W + DT dW. The check can fail: holding f_e(t + DT) instead is caught."""
    res, lib = built[name]
    code = res.code
    c = CLib(lib, code)
    rng = np.random.default_rng(2)
    f = code.step
    for t in (3.1, 20.4, 30.7):  # outside and on the ramps of (fe)
        q, dq = np.array([0.9, 2.2]), rng.normal(0, 0.3, 2)
        fe = rng.normal(0, 2, 2)
        xa0 = np.concatenate([np.asarray(code.kinematics(q)[0]).ravel() - 0.01, [0.02, -0.01]])
        W = rng.normal(0, 0.5, code.n_W)
        st, e_next, W_next = c.update(t, q, dq, fe, xa0, W, exact=False)
        assert st == STATUS["OK"]
        xd1, dxd1, _ = (np.asarray(v, float).ravel() for v in code.desired(t + code.dt))
        xa_next = np.concatenate([xd1 + e_next[:code.m], dxd1 + e_next[code.m:]])

        def rhs(s, y, fe_=fe):
            return np.asarray(f(t=s, q=q, dq=dq, fe=fe_, xa=y, W=W)["dxa"]).ravel()

        def rk4(fe_):
            y, m = xa0.copy(), 400
            h = code.dt / m
            for k in range(m):
                s = t + k * h
                k1 = rhs(s, y, fe_)
                k2 = rhs(s + h / 2, y + h / 2 * k1, fe_)
                k3 = rhs(s + h / 2, y + h / 2 * k2, fe_)
                k4 = rhs(s + h, y + h * k3, fe_)
                y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            return y

        ref = rk4(fe)
        assert np.max(np.abs(xa_next - ref)) <= 1e-12 * max(1.0, np.max(np.abs(ref)))
        wrong = rk4(fe + 0.5)  # a different held force must be visibly different
        assert np.max(np.abs(wrong - ref)) > 1e-9
        dW = np.asarray(f(t=t, q=q, dq=dq, fe=fe, xa=xa0, W=W)["dW"]).ravel()
        assert np.allclose(W_next, W + code.dt * dW, rtol=1e-13, atol=1e-300)


# ----------------------------------------------------------------------------- example, build systems

def _loop_input(code):
    """Rows across the (fe) ramp at 20 s, plus a NaN row and a row outside the safe set."""
    t = 19.95 + np.arange(120) * code.dt
    rows = codegen.measured_rows(code, t)
    rows[60, 2] = np.nan
    rows[80, 1:3] = [0.0, 0.3]
    return rows


@needs_cc
@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed: Makefile build skipped")
@pytest.mark.parametrize("name", ["iblf", "fxt-nn"])
def test_example_main_builds_with_makefile_and_matches_python(built, name, tmp_path):
    res, _ = built[name]
    d = tmp_path / name
    shutil.copytree(res.out_dir, d, ignore=shutil.ignore_patterns("*.o", "*.so", "*.a"))
    main = codegen.build_example(d)
    code = res.code
    for rows in (np.loadtxt(d / "example_input.txt"), _loop_input(code)):
        (d / "in.txt").write_text(codegen.format_rows(rows, "test input"))
        subprocess.run([str(main), "in.txt", "out.txt"], cwd=d, check=True, timeout=60)
        got = np.loadtxt(d / "out.txt")
        want = codegen.reference_loop(code, rows)
        assert got.shape == want.shape
        assert np.array_equal(got[:, 1:3], want[:, 1:3])  # statuses
        assert max_rel(got, want) <= 1e-12
    st = got[:, 1]
    assert st[60] == STATUS["E_NONFINITE_INPUT"] and st[80] == STATUS["E_OUTSIDE"] and np.sum(st == 0) == len(st) - 2


@pytest.mark.slow
@needs_cc
@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed: CMake build skipped")
def test_example_builds_with_cmake(built, tmp_path):
    res, _ = built["tviblf-nn"]
    src = tmp_path / "src"
    shutil.copytree(res.out_dir, src, ignore=shutil.ignore_patterns("*.o", "*.so", "*.a", "main"))
    b = tmp_path / "b"
    subprocess.run(["cmake", "-S", str(src), "-B", str(b)], check=True, capture_output=True, timeout=120)
    subprocess.run(["cmake", "--build", str(b)], check=True, capture_output=True, timeout=300)
    exe = b / f"{res.prefix}_main"
    subprocess.run([str(exe), "example_input.txt", str(tmp_path / "o.txt")], cwd=src, check=True, timeout=60)
    got = np.loadtxt(tmp_path / "o.txt")
    want = codegen.reference_loop(res.code, np.loadtxt(src / "example_input.txt"))
    assert max_rel(got, want) <= 1e-12


@needs_cc
def test_c_step_is_reentrant_across_threads(built):
    """Concurrent calls on different states (ctypes releases the GIL) give the sequential results."""
    res, lib = built["fxt-nn"]
    c = CLib(lib, res.code)
    st = valid_states(res.code, 64, seed=9)
    cases = [[st["t"][0, j]] + [st[k][:, j] for k in ("q", "dq", "fe", "xa", "W")] for j in range(64)]
    seq = [c.step(*a)[1] for a in cases]

    def work(offset):
        out = []
        for r in range(40):
            j = (offset + r) % 64
            out.append((j, c.step(*cases[j])[1]))
        return out

    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as ex:
        results = list(ex.map(work, range(0, 64, 4)))
    for chunk in results:
        for j, tau in chunk:
            assert np.array_equal(tau, seq[j])


# ----------------------------------------------------------------------------- simulate the generated C

def _sim_pair(name, build_dir, t_final):
    from fxtsym import sim

    def run(fn):
        try:
            return fn(), None
        except sim.SimulationError as exc:
            return exc.partial, exc.t

    sym, t_sym = run(lambda: sim.simulate(None, name, t_final=t_final, compile=False))
    cres, t_c = run(lambda: sim.simulate_c(None, name, build_dir=build_dir, t_final=t_final))
    return sym, t_sym, cres, t_c


@needs_cc
@pytest.mark.parametrize("name", NAMES)
def test_simulate_with_generated_c_equals_symbolic_function(built, name):
    """casadi.external of the exported library in the closed loop = the symbolic simulation (1e-9 rel),
    first 2 s of the paper scenario (an early blow-up of the law itself must happen at the same sample)."""
    res, _ = built[name]
    sym, t_sym, cres, t_c = _sim_pair(name, res.out_dir, 2.0)
    assert t_sym == t_c
    assert len(sym) == len(cres) > 0
    for a in ("q", "dq", "x_r", "W", "tau", "u"):
        assert max_rel(getattr(cres, a), getattr(sym, a)) <= 1e-9, a


@pytest.mark.slow
@needs_cc
@pytest.mark.parametrize("name", NAMES)
def test_simulate_with_generated_c_equals_symbolic_function_60s(built, name):
    res, _ = built[name]
    sym, t_sym, cres, t_c = _sim_pair(name, res.out_dir, None)
    assert t_sym == t_c and len(sym) == len(cres)
    for a in ("q", "dq", "x_r", "W", "tau", "u"):
        assert max_rel(getattr(cres, a), getattr(sym, a)) <= 1e-9, a


# ----------------------------------------------------------------------------- bad input

def test_export_c_bad_input_is_refused_before_work(tmp_path, monkeypatch):
    with pytest.raises(codegen.ExportError, match="--controller must be one of"):
        codegen.export_c("fxtt", None, tmp_path / "x")
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(codegen.ExportError, match="not a directory"):
        codegen.export_c("iblf", None, f, bounds="scenario")
    with pytest.raises(codegen.ExportError, match="not writable"):
        codegen.export_c("iblf", None, f / "sub", bounds="scenario")
    occupied = tmp_path / "occ"
    occupied.mkdir()
    (occupied / "Makefile").write_text("mine")
    with pytest.raises(codegen.ExportError, match="Makefile.*--force"):
        codegen.export_c("iblf", None, occupied, bounds="scenario")
    assert (occupied / "Makefile").read_text() == "mine"
    codegen.export_c("iblf", None, occupied, force=True, bounds="scenario")
    assert (occupied / "Makefile").read_text() != "mine"
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(codegen.CompilerNotFoundError, match="no C compiler found"):
        codegen.find_compiler()
    with pytest.raises(codegen.CompilerNotFoundError):
        codegen.external_controller("iblf", None, tmp_path / "ext")
    monkeypatch.setenv("CC", "no-such-cc")
    with pytest.raises(codegen.CompilerNotFoundError, match="no-such-cc.*CC"):
        codegen.find_compiler()


def test_export_c_cli_reports_errors_with_exit_code_2(tmp_path, capsys):
    from fxtsym import cli

    assert cli.main(["export-c", "--controller", "nope", "--out", str(tmp_path / "o")]) == 2
    assert "--controller must be one of" in capsys.readouterr().err
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "main.c").write_text("int main(void){return 0;}\n")
    assert cli.main(["export-c", "--controller", "iblf", "--bounds", "scenario", "--out", str(tmp_path / "o")]) == 2
    assert "main.c" in capsys.readouterr().err
    assert cli.main(["export-c", "--controller", "iblf", "--bounds", "scenario", "--out", str(tmp_path / "o"), "--force"]) == 0
    assert cli.main(["export-c", "--controller", "iblf", "--bounds", "scenario", "--config", str(tmp_path / "none.toml"),
                     "--out", str(tmp_path / "p")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert cli.main(["export-c", "--controller", "iblf", "--bounds", "scenario", "--out", str(tmp_path / "q"), "--build",
                     "--cc", "no-such-cc"]) == 2
    assert "no-such-cc" in capsys.readouterr().err and not (tmp_path / "q").exists()


@needs_cc
def test_cli_simulate_backend_c_equals_casadi_backend_and_writes_only_out_and_cache(tmp_path, monkeypatch):
    """`fxtsym simulate --backend c` (generated C via casadi.external) reproduces the symbolic run exactly, writes
    nothing in the working directory, records its backend, and a second run loads the cached export, library and
    loop (build_s 0) with the same result."""
    import json

    from fxtsym.cli import main

    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(tmp_path / "cache"))  # a cold cache: the first run builds
    for backend in ("c", "casadi", "c"):
        out = tmp_path / backend
        rc = main(["simulate", "--controller", "fxt-nn", "--t-final", "0.5", "--backend", backend, "--out", str(out)])
        assert rc == 0
        summary = json.loads((out / "fxt-nn.json").read_text())
        assert summary["backend"] == backend
        if backend == "c":
            (tmp_path / f"c{summary['build_s'] == 0.0}.npz").write_bytes((out / "fxt-nn.npz").read_bytes())
            shutil.rmtree(out)
    assert sorted(os.listdir(cwd)) == []  # no ./codegen/build/...
    assert sorted(p.name for p in tmp_path.glob("c*.npz")) == ["cFalse.npz", "cTrue.npz"]  # built, then a hit
    a, hit, b = (np.load(tmp_path / f) for f in ("cFalse.npz", "cTrue.npz", "casadi/fxt-nn.npz"))
    for k in ("q", "dq", "W", "tau"):
        np.testing.assert_allclose(a[k], b[k], rtol=1e-9, atol=1e-12)
        assert np.array_equal(a[k], hit[k])


@needs_cc
def test_cli_simulate_backend_c_compiler_failure_is_a_clear_error(tmp_path, monkeypatch, capsys):
    """A compiler that fails on the export (here `false`) is exit 2 naming the compiler step, not an internal error,
    and leaves no entry in the cache."""
    from fxtsym.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("FXTSYM_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "false")
    rc = main(["simulate", "--controller", "iblf", "--t-final", "0.1", "--backend", "c", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "the C compiler failed" in err and "internal error" not in err, err
    assert list((tmp_path / "cache" / "c-backend").iterdir()) == []  # no entry, no temporary directory
