"""Issue 18 item 5: the human force ``[admittance] fe`` and the reference ``[trajectory] x_d`` as formulas in t.

Every test names the property it checks: the formula and SymPy's derivatives of it are what the built
controller, the simulator, a campaign and the exported C run; the paper's trapezoid written as a formula
reproduces the default run; bad formulas are refused before any work, naming the key (exit 2).
"""
from __future__ import annotations

import ctypes
import json
import time

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from fxtsym.models import admittance as adm
from fxtsym import codegen, config
from fxtsym.cli import main

FE = ("3*sin(2*t) + 2*(Heaviside(t - 0.2) - Heaviside(t - 0.4))", "Max(0, Min(1, t - 0.1, 0.5 - t))")
XD = ("0.18*cos(0.5*t)", "0.18*sin(0.5*t) + 0.02*sin(3*t)")
#: (fe) of Table I as printed, for a1 = {a}, written with Heaviside (the trapezoid is continuous: H(0) = 1/2 is exact)
TRAPEZOID = ("{a}*(1 - cos(pi*(t - 20)))*(Heaviside(t - 20) - Heaviside(t - 21)) + {b}*(Heaviside(t - 21) - "
             "Heaviside(t - 30)) + {a}*(1 + cos(pi*(t - 30)))*(Heaviside(t - 30) - Heaviside(t - 31))")
TIMES = (0.0, 0.15, 0.2, 0.3, 0.45, 0.9, 2.7)
t_ = sp.Symbol("t", real=True)


def _formula_scenario(**sim):
    return config.from_dict({"admittance": {"fe": list(FE)}, "trajectory": {"x_d": list(XD)},
                             "sim": {"t_final": 1.0, **sim}})


def _sympy(texts, order=0):
    """The formulas (or their ``order``-th derivatives) by SymPy's own parser and lambdify: an independent path."""
    es = [sp.diff(sp.sympify(s, locals={"t": t_}), t_, order) for s in texts]
    f = sp.lambdify(t_, es, modules=[{"Heaviside": lambda x, h0=0.5: np.heaviside(x, h0)}, "numpy"])
    return lambda t: np.array(f(t), dtype=float)


def test_eq10_reference_in_the_built_controller_is_the_formula_and_its_sympy_derivatives():
    """The controller's human_force = fe(t); its step at e = 0 gives x_d(t) and ddx_r = ddx_d + fe / k_m (eq10)."""
    from fxtsym.laws.controllers import build_controller

    sc = _formula_scenario()
    ctrl = build_controller("fxt", sc)
    xd, dxd, ddxd, fe = _sympy(XD), _sympy(XD, 1), _sympy(XD, 2), _sympy(FE)
    q0, km = np.asarray(sc.sim.q0), np.asarray(sc.admittance.km)
    for t in TIMES:
        np.testing.assert_allclose(np.asarray(ctrl.human_force(t)).ravel(), fe(t), rtol=0, atol=1e-14)
        out = ctrl.step(t=t, q=q0, dq=np.zeros(2), fe=fe(t), xa=np.concatenate([xd(t), dxd(t)]), W=np.zeros(0))
        np.testing.assert_allclose(np.asarray(out["x_d"]).ravel(), xd(t), rtol=0, atol=1e-15)
        np.testing.assert_allclose(np.asarray(out["ddx_r"]).ravel(), ddxd(t) + fe(t) / km, rtol=0, atol=1e-13)
    # the NumPy twins are the same translation on a grid
    g = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(adm.human_force(g, sc.admittance), fe(g).T, rtol=0, atol=1e-14)
    np.testing.assert_allclose(adm.desired(g, sc.trajectory), xd(g).T, rtol=0, atol=1e-15)


def test_pose_task_x_d_takes_phi_d_from_the_phi_keys_with_two_entries_and_from_the_formula_with_three():
    base = config.load(config_path("three_link.toml"))
    ts = ca.SX.sym("t")
    two = config.with_paths(base, {"trajectory.x_d": list(XD)})
    three = config.with_paths(base, {"trajectory.x_d": [*XD, "0.05*sin(t)"]})
    f2 = ca.Function("f", [ts], list(adm.desired_sx(ts, two.trajectory, 3)))
    f3 = ca.Function("f", [ts], list(adm.desired_sx(ts, three.trajectory, 3)))
    o = base.trajectory.orientation
    for t in (0.0, 0.7, 3.1):
        x2, dx2, ddx2 = (np.asarray(v).ravel() for v in f2(t))
        x3, dx3, _ = (np.asarray(v).ravel() for v in f3(t))
        np.testing.assert_allclose(x2[:2], _sympy(XD)(t), atol=1e-15)
        assert x2[2] == pytest.approx(o.offset + o.amp * np.sin(o.freq * t), abs=1e-15)
        assert ddx2[2] == pytest.approx(-o.amp * o.freq ** 2 * np.sin(o.freq * t), abs=1e-15)
        assert (x3[2], dx3[2]) == pytest.approx((0.05 * np.sin(t), 0.05 * np.cos(t)), abs=1e-15)


def config_path(name):
    from pathlib import Path

    return Path(__file__).resolve().parents[1] / "examples" / name


def test_trapezoid_written_as_a_formula_reproduces_the_default_run():
    """(fe) of Table I and (xd) as formulas: the same closed loop as the built-in trapezoid and circle."""
    from fxtsym import simulate

    paper = config.from_dict({"sim": {"t_final": 32.0}})
    formula = config.from_dict({"sim": {"t_final": 32.0}, "admittance": {"fe": [TRAPEZOID.format(a=1, b=2),
                                                                                  TRAPEZOID.format(a=2, b=4)]},
                                "trajectory": {"x_d": ["0.18*cos(0.5*t)", "0.18*sin(0.5*t)"]}})
    a, b = simulate(paper, "fxt"), simulate(formula, "fxt")
    assert np.abs(b.f_e).max() == pytest.approx(4.0)  # the force did act
    for k in ("q", "dq", "x_r", "x_d", "f_e", "tau"):
        np.testing.assert_allclose(getattr(b, k), getattr(a, k), rtol=0, atol=1e-12, err_msg=k)


def test_simulator_cache_structure_keys_the_formulas():
    from fxtsym.sim._cache import _structure

    a, b = _formula_scenario(), config.from_dict({"admittance": {"fe": ["0", "1"]}, "sim": {"t_final": 1.0}})
    sa, sb = _structure(a), _structure(b)
    hash(sa)
    assert ("admittance.fe", repr(FE)) in sa and sa != sb


BAD = [
    ({"admittance": {"fe": ["t", "x"]}}, "[admittance] fe[1]: 'x' has symbols ['x']"),
    ({"admittance": {"fe": ["t"]}}, "[admittance] fe has 1 entries, the task space has m = 2 axes"),
    ({"admittance": {"fe": ["1/(t - 0.5)", "0"]}}, "[admittance] fe[0] = '1/(t - 0.5)' is not finite at t = 0.5 s"),
    ({"admittance": {"fe": ["__import__('os')", "0"]}}, "[admittance] fe[0]"),
    ({"admittance": {"fe": [1.0, "0"]}}, "[admittance] fe must be a list of strings"),
    ({"trajectory": {"x_d": ["9**9**9", "0"]}}, "[trajectory] x_d[0]: '9**9**9' raises to a constant power"),
    ({"trajectory": {"x_d": ["sqrt(t - 0.5)", "0"]}}, "[trajectory] x_d[0] = 'sqrt(t - 0.5)' is not finite at t = 0 s"),
    ({"trajectory": {"x_d": ["0.1*sqrt(t)", "0"]}}, "(its velocity dx_d) is not finite at t = 0 s"),
    ({"trajectory": {"x_d": ["0.01*Heaviside(t - 0.5)", "0"]}}, "[trajectory] x_d[0] = '0.01*Heaviside(t - 0.5)' "
                                                                 "jumps at t = 0.5 s"),
    ({"trajectory": {"x_d": ["0.01*Abs(t - 0.5)", "0"]}}, "has a kink (its velocity jumps) at t = 0.5 s"),
    ({"trajectory": {"x_d": ["10*t", "0"]}}, "[trajectory] x_d: |(x_d[0], x_d[1])| = 10 m at t = 1 s: the reference "
                                             "leaves every point the arm reaches"),
    ({"trajectory": {"x_d": ["0.1", "0", "0"]}}, "[trajectory] x_d has 3 entries, the task space has m = 2 axes"),
]


@pytest.mark.parametrize("table, msg", BAD, ids=[m[:40] for _, m in BAD])
def test_bad_formula_is_refused_with_exit_2_naming_the_file_and_key_before_any_work(table, msg, tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(_toml({**table, "sim": {"t_final": 1.0}}))
    t0 = time.perf_counter()
    assert main(["simulate", "--controller", "fxt", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert msg in err and str(cfg) in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 10 and not (tmp_path / "o").exists()


def test_smooth_formula_with_a_vanishing_impulse_is_accepted():
    """``Max(0, t - 0.5)**2`` is C^1: SymPy's DiracDelta in ddx_d has weight 0 at its root, so it is dropped."""
    sc = config.from_dict({"trajectory": {"x_d": ["0.1*Max(0, t - 0.5)**2", "0"]}, "sim": {"t_final": 1.0}})
    ts = ca.SX.sym("t")
    f = ca.Function("f", [ts], list(adm.desired_sx(ts, sc.trajectory)))
    assert float(f(0.75)[2][0]) == pytest.approx(0.2) and float(f(0.25)[2][0]) == 0.0


def _toml(data: dict, prefix: str = "") -> str:
    """Tables of scalars and lists as TOML (JSON strings and arrays are TOML's), nested tables as [a.b]."""
    flat = {k: v for k, v in data.items() if not isinstance(v, dict)}
    out = [f"[{prefix}]"] if prefix and flat else []
    out += [f"{json.dumps(k)} = {json.dumps(v)}" for k, v in flat.items()]
    for k, v in data.items():
        if isinstance(v, dict):
            out.append(_toml(v, f"{prefix}.{k}" if prefix else k))
    return "\n".join(out) + "\n"


def test_campaign_of_two_runs_runs_the_formula_scenario(tmp_path):
    from fxtsym import simulate
    from fxtsym.campaign import load_spec, run_campaign

    spec = tmp_path / "spec.toml"
    spec.write_text(_toml({"campaign": {"name": "formulas", "base": "paper", "controllers": ["fxt"]},
                           "run": {"t_final": 0.5, "lyapunov": False},
                           "scenario": {"admittance": {"fe": list(FE)}, "trajectory": {"x_d": list(XD)}},
                           "axes": {"gains.k1[0]": [5.0, 6.0]}}))
    res = run_campaign(load_spec(spec), tmp_path / "out", workers=0, quiet=True, figures=False)
    recs = sorted(res.records, key=lambda r: r["index"])
    assert [r["status"] for r in recs] == ["ok", "ok"]
    direct = simulate(config.with_paths(_formula_scenario(t_final=0.5), {"gains.k1": [6.0, 22.0]}), "fxt")
    np.testing.assert_allclose(recs[1]["rmse"], direct.summary()["rmse"], rtol=1e-12)


def test_export_c_reference_scenario_compiles_the_formulas(tmp_path):
    """``--reference scenario``: the exported schedule and the built C return x_d(t) and fe(t) of the formulas."""
    sc = _formula_scenario()
    res = codegen.export_c("fxt", sc, tmp_path / "exp", reference="scenario")
    code = res.code
    assert "x_d" not in code.input_names
    xd, dxd, ddxd, fe = _sympy(XD), _sympy(XD, 1), _sympy(XD, 2), _sympy(FE)
    for t in TIMES:
        got = [np.asarray(v).ravel() for v in code.desired(t)]
        for g, want in zip(got, (xd(t), dxd(t), ddxd(t))):
            np.testing.assert_allclose(g, want, rtol=0, atol=1e-14)
        np.testing.assert_allclose(np.asarray(code.human_force(t)).ravel(), fe(t), rtol=0, atol=1e-14)
    if not codegen.compiler_available():
        pytest.skip("no C compiler: the C library is not built")
    lib = ctypes.CDLL(str(codegen.compile_shared(res.out_dir, res.prefix)))
    p, m, n = res.prefix, code.m, code.n
    arr = ctypes.c_double * m
    Inputs = type("Inputs", (ctypes.Structure,), {"_fields_": [(k, arr) for k in code.input_names]})
    State = type("State", (ctypes.Structure,), {"_fields_": [("e", ctypes.c_double * code.n_xa),
                                                             ("W", ctypes.c_double * max(1, code.n_W)),
                                                             ("origin", ctypes.c_double * 2)]})
    Outputs = type("Outputs", (ctypes.Structure,), {"_fields_": [
        (code.eval_fn.name_out(i), ctypes.c_double * max(1, code.eval_fn.numel_out(i)))  # an empty output is [1]
        for i in range(code.eval_fn.n_out())]})
    s, inp, out, f = State(), Inputs(), Outputs(), (ctypes.c_double * m)()
    assert getattr(lib, f"{p}_init")(ctypes.byref(s)) == 0
    q0 = (ctypes.c_double * n)(*sc.sim.q0)
    dq0 = (ctypes.c_double * n)()
    for t in TIMES:
        assert getattr(lib, f"{p}_scenario_force")(ctypes.c_double(t), f) == 0
        np.testing.assert_allclose(list(f), fe(t), rtol=0, atol=1e-14)
        assert getattr(lib, f"{p}_scenario_inputs")(ctypes.c_double(t), ctypes.byref(inp)) == 0
        st = getattr(lib, f"{p}_eval")(ctypes.c_double(t), q0, dq0, f, ctypes.byref(inp), ctypes.byref(s),
                                       ctypes.byref(out))
        assert st in (0, 12)
        np.testing.assert_allclose(list(out.x_d), xd(t), rtol=0, atol=1e-14)  # e = 0: x_r = x_d(t)
        np.testing.assert_allclose(list(out.x_r), xd(t), rtol=0, atol=1e-14)
        np.testing.assert_allclose(list(out.ddx_r), ddxd(t) + fe(t) / np.asarray(sc.admittance.km), atol=1e-12)


def test_reproduce_config_runs_the_formulas(tmp_path):
    """``fxtsym reproduce --config``: the scenario's formulas reach the runs (fe logged, x_d in the figures' data)."""
    import fxtsym.reproduction.reproduce as rp
    from fxtsym import sim

    sc = _formula_scenario()
    seen = {}
    real = sim.simulate

    def spy(scenario, name, **kw):
        r = real(scenario, name, **kw)
        seen[name] = r
        return r

    sim.simulate = spy
    try:
        rp.reproduce(tmp_path / "rep", sc, t_final=0.2, variants=False, progress=False)
    finally:
        sim.simulate = real
    assert set(seen) >= {"fxt", "fxt-nn"}
    for r in seen.values():
        np.testing.assert_allclose(r.f_e, _sympy(FE)(r.t).T, atol=1e-14)
        np.testing.assert_allclose(r.x_d, _sympy(XD)(r.t).T, atol=1e-15)
    assert json.loads((tmp_path / "rep" / "reproduce.json").read_text())["runs"]["fxt"]["rmse"]


def test_perturbation_spikes_add_on_top_of_the_formula_force():
    from fxtsym import simulate

    sc = config.with_paths(_formula_scenario(t_final=0.5),
                           {"perturbation.spikes": [{"amp": [5.0, -1.0], "start": 0.25, "duration": 0.05}]})
    r = simulate(sc, "fxt", compile=False)
    want = _sympy(FE)(r.t).T + np.where(((r.t >= 0.25) & (r.t < 0.3))[:, None], [5.0, -1.0], 0.0)
    np.testing.assert_allclose(r.f_e, want, rtol=0, atol=1e-14)
