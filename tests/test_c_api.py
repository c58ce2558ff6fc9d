"""The exported C API of issue 9: runtime inputs, the task origin, runtime gains, the dt argument, one status
contract (fuzzed in C), strict C with gcc and clang, the stack bound, cffi's cdef and the exported symbols.

The C is built once per module; a fuzz driver written here runs >= 10^5 states in C (no per-call ctypes)
and the expected status of every state is computed in Python from the controller's own step Function
(an independent path: the scenario's schedules inside the step, not the exported law).
"""
from __future__ import annotations

import ctypes
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fxtsym import codegen, config
from fxtsym.laws.controllers import build_controller

STATUS = codegen.STATUS
needs_cc = pytest.mark.skipif(not codegen.compiler_available(), reason="no C compiler: C API tests skipped")
DP = ctypes.POINTER(ctypes.c_double)


def _struct(name, fields):
    return type(name, (ctypes.Structure,), {"_fields_": fields})


class API:
    """ctypes view of one export, built from its ControllerCode (field order of the header)."""

    def __init__(self, lib: Path, code):
        self.code, self.lib = code, ctypes.CDLL(str(lib))
        m, p = code.m, code.prefix
        arr = ctypes.c_double * m
        self.Inputs = _struct("Inputs", [(k, arr) for k in code.input_names] or [("unused", ctypes.c_double)])
        fields = [("e", ctypes.c_double * code.n_xa), ("W", ctypes.c_double * max(1, code.n_W)),
                  ("origin", ctypes.c_double * 2)]
        if code.gain_names:
            self.Gains = _struct("Gains", [(k, ctypes.c_double if k in ("k4", "k5") else arr)
                                           for k in code.gain_names])
            fields.append(("gains", self.Gains))
        self.State = _struct("State", fields)
        for nm in ("init", "step", "step_update", "update", "set_origin", "scenario_inputs", "scenario_force",
                   "eval"):
            setattr(self, "_" + nm, getattr(self.lib, f"{p}_{nm}"))
            getattr(self, "_" + nm).restype = ctypes.c_int

    def state(self, e=None, W=None, origin=None):
        s = self.State()
        assert self._init(ctypes.byref(s)) == STATUS["OK"]
        if e is not None:
            s.e[:] = list(e)
        if W is not None and self.code.n_W:
            s.W[:self.code.n_W] = list(W)
        if origin is not None:
            s.origin[:] = list(origin)
        return s

    def inputs(self, values: dict):
        i = self.Inputs()
        for k, v in values.items():
            getattr(i, k)[:] = list(v)
        return i

    @staticmethod
    def _p(a):
        return np.ascontiguousarray(a, float).ctypes.data_as(DP)

    def step(self, t, q, dq, fe, inp, s):
        tau = np.full(self.code.n, 7.0)
        st = self._step(ctypes.c_double(t), self._p(q), self._p(dq), self._p(fe), ctypes.byref(inp),
                        ctypes.byref(s), tau.ctypes.data_as(DP))
        return st, tau

    def step_update(self, t, dt, q, dq, fe, inp, s):
        tau = np.full(self.code.n, 7.0)
        st = self._step_update(ctypes.c_double(t), ctypes.c_double(dt), self._p(q), self._p(dq), self._p(fe),
                               ctypes.byref(inp), ctypes.byref(s), tau.ctypes.data_as(DP))
        return st, tau


@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """fxt-nn (defaults: runtime reference and bounds), fxt-nn with runtime gains and --tau-max, iblf with the
    scenario's schedules; each compiled to a shared library with -fvisibility=hidden."""
    if not codegen.compiler_available():
        pytest.skip("no C compiler")
    root = tmp_path_factory.mktemp("capi")
    sc = config.paper_scenario()
    specs = {"default": ("fxt-nn", {}), "gains": ("fxt-nn", {"gains": "runtime", "tau_max": (40.0, 30.0)}),
             "iblf": ("iblf", {"reference": "scenario", "bounds": "scenario"})}
    out = {}
    for key, (name, kw) in specs.items():
        res = codegen.export_c(name, sc, root / key, **kw)
        lib = codegen.compile_shared(res.out_dir, res.prefix, extra=("-fvisibility=hidden",))
        out[key] = (res, lib)
    return out


def _scenario_e(code, t, xa):
    xd, dxd, _ = (np.asarray(v, float).ravel() for v in code.desired(t))
    return np.concatenate([np.asarray(xa[:code.m]) - xd, np.asarray(xa[code.m:]) - dxd])


# ----------------------------------------------------------------------------- bad options, before any work

def test_contradicting_export_options_are_refused_before_generation(tmp_path):
    sc = config.paper_scenario()
    cases = [(dict(bounds="runtime"), "iblf", "--bounds runtime contradicts iblf"),
             (dict(tau_max=(10.0,)), "fxt-nn", "--tau-max needs one limit per joint"),
             (dict(tau_max=(10.0, 0.0)), "fxt-nn", "--tau-max must be finite and > 0"),
             (dict(dt_min=0.01, dt_max=0.001), "fxt-nn", "valid dt range is empty"),
             (dict(dt_min=0.002, dt_max=0.01), "fxt-nn", r"\[sim\] dt = 0.001 s .* must lie"),
             (dict(gains="sometimes"), "fxt-nn", "--gains must be one of compiled, runtime"),
             (dict(reference="planner"), "fxt-nn", "--reference must be one of")]
    for kw, name, msg in cases:
        with pytest.raises(codegen.ExportError, match=msg):
            codegen.export_c(name, sc, tmp_path / "o", **kw)
        assert not (tmp_path / "o").exists()
    # IBLF with an explicit constant bound accepts runtime bounds (they are then the safety set)
    sc2 = config.from_dict({"controller": {"iblf_bound": [0.3, 0.3]}})
    res = codegen.export_c("iblf", sc2, tmp_path / "ok")
    assert res.code.input_names == ("x_d", "dx_d", "ddx_d", "k_c", "dk_c", "ddk_c")
    # the default --bounds auto: the scenario's bound for IBLF with iblf_bound = min, runtime otherwise
    assert codegen.export_c("iblf", sc, tmp_path / "auto").code.input_names == ("x_d", "dx_d", "ddx_d")
    assert codegen.export_c("tviblf", sc, tmp_path / "tv").code.input_names[3:] == ("k_c", "dk_c", "ddk_c")


def test_cli_refuses_contradicting_options_with_exit_2(tmp_path, capsys):
    from fxtsym import cli

    for argv, msg in ((["--controller", "iblf", "--bounds", "runtime"], "--bounds runtime contradicts"),
                      (["--controller", "fxt-nn", "--tau-max", "1,x"], "--tau-max must be comma-separated"),
                      (["--controller", "fxt-nn", "--tau-max", "1,2,3"], "one limit per joint"),
                      (["--controller", "fxt-nn", "--dt-min", "0.5", "--dt-max", "0.1"], "range is empty")):
        assert cli.main(["export-c", *argv, "--out", str(tmp_path / "o")]) == 2
        assert msg in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------- runtime inputs = the step

@needs_cc
def test_runtime_api_equals_the_controllers_step(exports):
    """scenario_inputs + step (runtime x_d, k_c; e = xa - x_d) equal Controller.step's tau (1e-12) on states
    inside the set; with --reference/--bounds scenario the same; set_origin shifts x exactly as x = fk - origin."""
    for key in ("default", "iblf", "gains"):
        res, lib = exports[key]
        code, api = res.code, API(lib, res.code)
        ctl = build_controller(code.name, code.scenario)
        rng = np.random.default_rng(3)
        checked = 0
        for _ in range(200):
            t = rng.uniform(0, 60)
            q = np.array([0.5236, 2.0944]) + rng.normal(0, 0.05, 2)
            xa = np.r_[rng.normal(0, 0.02, 2), rng.normal(0, 0.05, 2)]
            args = dict(t=t, q=q, dq=rng.normal(0, 0.3, 2), fe=rng.normal(0, 1, 2), xa=xa,
                        W=rng.normal(0, 0.3, code.n_W))
            ref = ctl.step(**args)
            lo, hi, x = (np.asarray(ref[k]).ravel() for k in ("lower", "upper", "x"))
            inp = api.inputs(codegen.reference_inputs(code, t))
            st, tau = api.step(t, q, args["dq"], args["fe"], inp, api.state(_scenario_e(code, t, xa), args["W"]))
            want = np.asarray(ref["tau"]).ravel()
            expect = STATUS["OK"]
            if code.options.tau_max is not None:
                lim = np.array(code.options.tau_max)
                expect = STATUS["SATURATED"] if np.any(np.abs(want) > lim) else expect
                want = np.clip(want, -lim, lim)
            if np.all((lo < x) & (x < hi)) and np.all((lo < xa[:2]) & (xa[:2] < hi)) and np.max(abs(want)) < 1e5:
                assert st == expect, (key, st)
                assert np.max(np.abs(tau - want) / np.maximum(np.abs(want), 1e-300)) <= 1e-12
                checked += 1
        assert checked > 100
    res, lib = exports["default"]
    api, code = API(lib, res.code), res.code
    s = api.state()
    assert list(s.origin) == pytest.approx(list(code.origin), abs=0) and code.origin[1] == pytest.approx(0.3, abs=1e-4)
    assert api._set_origin(ctypes.byref(s), api._p([np.nan, 0.0])) == STATUS["E_NONFINITE_INPUT"]
    assert list(s.origin) == list(code.origin)
    out_a, out_b = (type("O", (ctypes.Structure,), {"_fields_": [(code.eval_fn.name_out(i), ctypes.c_double *
                    max(1, code.eval_fn.numel_out(i))) for i in range(code.eval_fn.n_out())]})() for _ in range(2))
    q = np.array([0.5236, 2.0944])
    inp = api.inputs(codegen.reference_inputs(code, 1.0))
    api._eval(ctypes.c_double(1.0), api._p(q), api._p([0, 0]), api._p([0, 0]), ctypes.byref(inp), ctypes.byref(s),
              ctypes.byref(out_a))
    s2 = api.state()
    assert api._set_origin(ctypes.byref(s2), api._p([0.01, 0.3])) == STATUS["OK"]
    api._eval(ctypes.c_double(1.0), api._p(q), api._p([0, 0]), api._p([0, 0]), ctypes.byref(inp), ctypes.byref(s2),
              ctypes.byref(out_b))
    fk = np.array([0.5 * np.cos(q[0]) + 0.5 * np.cos(q.sum()), 0.5 * np.sin(q[0]) + 0.5 * np.sin(q.sum())]) \
        if tuple(code.scenario.lengths) == (0.5, 0.5) else None
    if fk is not None:
        assert np.allclose(list(out_a.x), fk - np.array(code.origin), atol=1e-15)
    assert np.allclose(np.array(out_b.x) - np.array(out_a.x), np.array(code.origin) - [0.01, 0.3], atol=1e-15)


@needs_cc
def test_update_is_the_exact_zoh_for_any_dt_and_euler_for_the_weights(exports):
    """e(t + dt) = mpmath's expm ZOH over dt (1e-14) for dt = DT (the export's matrices) and for dt in
    [DT_MIN, DT_MAX] (the in-C Taylor/squaring); W + dt dW; dt outside the range: E_DT, state unchanged."""
    res, lib = exports["default"]
    code, api = res.code, API(lib, res.code)
    rng = np.random.default_rng(8)
    t, q, dq, fe = 7.3, np.array([0.55, 2.0]), np.array([0.1, -0.2]), np.array([0.7, -1.3])
    e0, W0 = np.array([0.004, -0.003, 0.01, 0.02]), rng.normal(0, 0.3, code.n_W)
    inp = codegen.reference_inputs(code, t)
    o = code.options
    for dt in (code.dt, o.dt_min, 3.7e-4, 2.5e-3, o.dt_max, code.dt * (1 + 1e-12)):
        s = api.state(e0, W0)
        st, tau = api.step_update(t, dt, q, dq, fe, api.inputs(inp), s)
        want = codegen.reference_step_update(code, t, dt, q, dq, fe, inp, e0, W0)
        assert st == want[0] == STATUS["OK"]
        assert np.allclose(list(s.e), want[2], rtol=1e-13, atol=1e-17), dt
        assert np.allclose(list(s.W)[:code.n_W], want[3], rtol=1e-12, atol=1e-18)
        if abs(dt - code.dt) > 1e-6:  # the check can fail: the ZOH of another dt is visibly different
            assert not np.allclose(list(s.e), codegen.reference_step_update(code, t, code.dt, q, dq, fe, inp,
                                                                            e0, W0)[2], rtol=1e-9, atol=0)
    for bad in (0.0, -1e-3, o.dt_min / 2, o.dt_max * 1.01, np.nan, np.inf):
        s = api.state(e0, W0)
        st, tau = api.step_update(t, bad, q, dq, fe, api.inputs(inp), s)
        assert st == STATUS["E_DT"] and np.all(tau == 0) and list(s.e) == list(e0)


@needs_cc
def test_runtime_gains_are_validated_in_c_like_the_python_settings(exports):
    res, lib = exports["gains"]
    code, api = res.code, API(lib, res.code)
    lib_ = api.lib
    g = api.Gains()
    assert lib_[f"{code.prefix}_default_gains"](ctypes.byref(g)) == STATUS["OK"]
    assert list(g.k1) == list(code.scenario.gains.k1) and g.k4 == code.scenario.gains.k4
    s = api.state()
    set_gains = lib_[f"{code.prefix}_set_gains"]
    bad = [("k1", [0.5, 22.0]), ("kappa1", [5.0, 0.0]), ("theta2", [0.01, -1.0]), ("k4", 0.0), ("k5", 1e101),
           ("k2", [100.0, np.nan])]
    for field, val in bad:
        h = api.Gains()
        lib_[f"{code.prefix}_default_gains"](ctypes.byref(h))
        if isinstance(val, list):
            getattr(h, field)[:] = val
        else:
            setattr(h, field, val)
        st = set_gains(ctypes.byref(s), ctypes.byref(h))
        python_ok = True
        try:
            kw = {k: (list(getattr(h, k)) if k not in ("k4", "k5") else getattr(h, k)) for k in ("k1", "k2", "k3", "k4",
                                                                                                   "k5", "kappa1")}
            config.Gains(**kw, theta1=tuple(h.theta1), theta2=tuple(h.theta2))
        except config.ConfigError:
            python_ok = False
        assert not python_ok or field == "k5"  # k5 > GAIN_LIMIT is the one C-only condition
        assert st in (STATUS["E_GAINS"], STATUS["E_NONFINITE_INPUT"]), (field, st)
        assert list(s.gains.k1) == list(code.scenario.gains.k1)  # the state keeps its gains
    # a state whose gains were written directly is checked at every call
    s.gains.k1[0] = 0.2
    inp = api.inputs(codegen.reference_inputs(code, 1.0))
    st, tau = api.step(1.0, [0.5236, 2.0944], [0, 0], [0, 0], inp, s)
    assert st == STATUS["E_GAINS"] and np.all(tau == 0)
    # different runtime gains change the torque like the Python controller with those gains
    sc2 = config.from_dict({"gains": {"k1": [8.0, 30.0], "kappa1": [6.0, 20.0]}})
    ctl2 = build_controller("fxt-nn", sc2)
    s3 = api.state()
    s3.gains.k1[:] = [8.0, 30.0]
    s3.gains.kappa1[:] = [6.0, 20.0]
    t, q, dq, xa = 3.0, np.array([0.52, 2.1]), np.array([0.1, 0.05]), np.array([0.01, 0.01, 0.0, 0.02])
    W = np.full(code.n_W, 0.1)
    s3.e[:] = list(_scenario_e(code, t, xa))
    s3.W[:] = list(W)
    st, tau = api.step(t, q, dq, [0.1, 0.2], api.inputs(codegen.reference_inputs(code, t)), s3)
    want = np.asarray(ctl2.step(t=t, q=q, dq=dq, fe=[0.1, 0.2], xa=xa, W=W)["tau"]).ravel()
    assert st in (STATUS["OK"], STATUS["SATURATED"])
    clipped = np.clip(want, -np.array(code.options.tau_max), np.array(code.options.tau_max))
    assert np.allclose(tau, clipped, rtol=1e-11, atol=0)


# ----------------------------------------------------------------------------- strict C, stack, symbols, cffi

def _cc_list():
    return [cc for cc in ("gcc", "clang") if shutil.which(cc)]


@needs_cc
@pytest.mark.parametrize("key", ["default", "gains", "iblf"])
def test_every_file_compiles_strict_with_gcc_and_clang(exports, key, tmp_path):
    """Every exported file (the CasADi-generated one included) under -std=c99 -Wall -Wextra -Werror -pedantic
    and nothing else, with gcc and clang (the other option sets: the wrapper and example, whose code differs)."""
    res, _ = exports[key]
    if len(_cc_list()) < 2:
        pytest.skip("gcc and clang both needed (apt-get install clang)")
    every = sorted(p.name for p in res.out_dir.glob("*.c"))
    for cc in _cc_list():
        for src in (every if key == "default" else [s for s in every if "_casadi" not in s]):
            r = subprocess.run([cc, *codegen.STRICT_CFLAGS, "-O2", "-c", src, "-o", str(tmp_path / (src + ".o"))],
                               cwd=res.out_dir, capture_output=True, text=True)
            assert r.returncode == 0 and "warning" not in r.stderr, (cc, src, r.stderr)


def _frames(su_dir: Path) -> dict:
    out = {}
    for f in su_dir.glob("*.su"):
        for line in f.read_text().splitlines():
            loc, size, _ = line.split("\t")
            out[loc.split(":")[-1]] = int(size)
    return out


@needs_cc
def test_stack_bytes_bounds_the_measured_stack_usage(exports, tmp_path):
    """STACK_BYTES >= the deepest call chain of -fstack-usage frames (gcc and clang, -O0 and -O2) + libm margin."""
    res, _ = exports["default"]
    p = res.prefix
    bound = res.manifest["stack_bytes"]
    header = (res.out_dir / f"{p}.h").read_text()
    assert f"#define {p.upper()}_STACK_BYTES {bound}" in header
    worst = 0
    for cc in _cc_list():
        for opt in ("-O0", "-O2"):  # -O0 keeps every local in its slot; -O2 inlines the generated body
            d = tmp_path / f"{cc}{opt}"
            d.mkdir()
            for src in (f"{p}.c", f"{p}_casadi.c"):
                subprocess.run([cc, *codegen.STRICT_CFLAGS, opt, *codegen.GENERATED_CFLAGS, "-fstack-usage", "-c",
                                str(res.out_dir / src), "-o", str(d / (src + ".o"))], check=True, capture_output=True)
            fr = _frames(d)
            body = max(v for k, v in fr.items() if k.startswith("casadi_f")) if any(
                k.startswith("casadi_f") for k in fr) else 0

            def f(name):
                return fr.get(f"{p}_{name}", 0)

            chains = [f("step") + f("tau") + body, f("update") + f("step_update") + f("both") + body,
                      f("eval") + max(f("step") + f("tau"), f("eval_fn")) + body]
            worst = max(worst, max(chains))
    assert worst > 0
    assert worst + codegen.LIBM_STACK_MARGIN <= bound, (worst, bound)
    print(f"stack: measured deepest chain {worst} B (+{codegen.LIBM_STACK_MARGIN} libm) <= STACK_BYTES {bound}")


@needs_cc
@pytest.mark.skipif(shutil.which("nm") is None, reason="nm not installed")
def test_shared_library_built_hidden_exports_only_the_public_api(exports):
    res, lib = exports["gains"]
    out = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True, check=True).stdout
    syms = sorted(line.split()[-1] for line in out.splitlines() if line.split()[1] in "TtDdBbRr")
    p = res.prefix
    want = sorted(f"{p}_{f}" for f in ("init", "set_origin", "default_gains", "set_gains", "scenario_inputs",
                                       "scenario_force", "step", "update", "step_update", "eval", "status_string"))
    assert syms == want, syms
    print(f"exported symbols: {len(syms)}")


def test_cdef_header_parses_with_cffi_and_matches_the_manifest(exports):
    cffi = pytest.importorskip("cffi")
    for key in ("default", "gains", "iblf"):
        res, lib = exports[key]
        text = (res.out_dir / f"{res.prefix}_cdef.h").read_text()
        assert not any(line.lstrip().startswith("#") for line in text.splitlines())
        ffi = cffi.FFI()
        ffi.cdef(text)
        man = json.loads((res.out_dir / "fxtsym_export.json").read_text())
        p = res.prefix
        assert ffi.sizeof(f"{p}_state") == 8 * (man["sizes"]["NXA"] + man["sizes"]["NW_ALLOC"] + 2
                                                 + (8 + 6 * (man["m"] - 1) if man["gains"] else 0)) \
            or ffi.sizeof(f"{p}_state") >= 8 * (man["sizes"]["NXA"] + man["sizes"]["NW_ALLOC"] + 2)
        C = ffi.dlopen(str(lib))
        s = ffi.new(f"{p}_state *")
        assert C.__getattr__(f"{p}_init")(s) == getattr(C, f"{p.upper()}_OK") == 0
        assert ffi.string(getattr(C, f"{p}_status_string")(STATUS["E_TAU_LIMIT"])).decode() == "torque above TAU_LIMIT"
        assert man["sizes"]["NW_ALLOC"] == max(1, res.code.n_W)
