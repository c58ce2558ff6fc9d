"""Gain design (``fxtsym design``, :mod:`fxtsym.tuning`).

The designed gains are checked by an independent evaluation: the float path of ``fxtsym tmax``
(:func:`fxtsym.bounds.compute`) on the written TOML, a literal re-computation of (s3_19)/(Lemma1) here, and
a fresh simulation of the written scenario. Optimality is checked by perturbation (the settling-bound
constraint must be active, and a feasible neighbour must cost more), infeasible targets by the reported
binding constraint against a hand-computed gain-independent bound.
"""
from __future__ import annotations

import dataclasses
import json
import math

import casadi as ca
import numpy as np
import pytest

from fxtsym import bounds, cli, tuning
from fxtsym.bounds import _formulas
from fxtsym.config import load, odd_ratio
from fxtsym.tuning import DesignTargets

_FAST = '[sim]\nt_final = 8.0\n'  # the loop settles long before; the human force starts at 20 s


@pytest.fixture(scope="module")
def fxt_design(tmp_path_factory):
    d = tmp_path_factory.mktemp("fxt")
    cfg = d / "in.toml"
    cfg.write_text(_FAST + '[readings]\nmodel_based_known = "all"\n')
    out = d / "out"
    rc = cli.main(["design", "--config", str(cfg), "--t-max", "10", "--controller", "fxt", "--pareto", "0",
                   "--out", str(out), "--quiet"])
    return rc, out, cfg


def test_formulas_one_source_against_hand_and_ad():
    f = _formulas.bound_functions(2, 8, "applied")
    a, b, p, q, v = 0.7, 0.3, 3.0, 7 / 9, 0.4
    assert float(f["tmax"](a, b, p, q, v)) == pytest.approx(1 / (a * v * 2) + 1 / (b * v * (1 - q)), rel=1e-15)
    m = (1 - q) / (p - q)
    hand = math.gamma(m) * math.gamma(1 - m) / ((p - q) * a ** m * b ** (1 - m))
    assert float(f["tight"](a, b, p, q)) == pytest.approx(hand, rel=1e-13)  # pi/sin(pi m) = Gamma(m)Gamma(1-m)
    # AD through the same expression: dT/dalpha = -1/(alpha^2 v (p-1))
    x = ca.SX.sym("a")
    d = ca.Function("d", [x], [ca.jacobian(_formulas.tmax_classical_expr(x, b, p, q, v), x)])
    assert float(d(a)) == pytest.approx(-1 / (a * a * v * 2), rel=1e-14)
    # the min of tmax is exact: a planted tie-breaker (lambda_5 smallest) must move alpha
    lam = [1.0, 2.0, 3.0, 4.0, 0.5, 6.0]
    assert float(f["alpha_beta"](lam, 3.0)[0]) == pytest.approx(0.5 / 9, rel=1e-15)


def test_design_fxt_meets_every_target_by_independent_evaluation(fxt_design):
    rc, out, _ = fxt_design
    assert rc == tuning.EXIT_FEASIBLE
    rep = json.loads((out / "design.json").read_text())
    assert rep["verdict"] == "feasible"
    sc = load(out / tuning.DESIGNED_TOML)
    g = sc.gains
    assert g.problems(require_odd_ratio=True) == [] and bounds.tmax_problems(sc) == []
    assert all(k - 0.5 > 0 for k in g.k1)  # (s3_36)
    # literal (s3_17)/(s3_19)/(Lemma1) with the certified lambda_max(M_x)
    Lam = bounds.lambda_max_cartesian(sc, sc.bounds).value
    mm, p, q = 2, g.p_c, g.q_c
    l1, l2 = min(g.theta1) * mm ** (1 - p), min(g.theta2)
    l3, l4 = min(g.k2) * mm ** (1 - p) / Lam ** p, min(g.k3) / Lam ** q
    v1, v2 = 2 ** (1 - p) * min(l1, l3), min(l2, l4)
    T_hand = 1 / (v1 * (p - 1)) + 1 / (v2 * (1 - q))
    assert T_hand <= 10.0
    res = bounds.compute(sc, envelope=False)
    assert res.model_based["T_max"] == pytest.approx(T_hand, rel=1e-12)
    assert res.model_based["T_max"] == pytest.approx(rep["certified"]["T_bound"], rel=1e-14)
    # the loop, simulated again from the written file
    from fxtsym.sim import simulate

    s = simulate(sc, "fxt").summary()
    assert s["max_abs_u"] <= rep["targets"]["u_max"] and s["min_margin"] > 0
    assert s["max_abs_u"] == pytest.approx(rep["loop"]["max_abs_u"], rel=1e-9)
    assert rep["loop"]["t_settle_1mm"] is not None and rep["loop"]["t_settle_1mm"] <= T_hand


def test_design_is_optimal_the_bound_constraint_is_active(fxt_design):
    _, out, _ = fxt_design
    rep = json.loads((out / "design.json").read_text())
    assert rep["certified"]["T_bound"] == pytest.approx(10.0, rel=1e-5)
    assert "T_bound <= T" in rep["analysis"]["active"] and rep["analysis"]["multipliers"]["T_bound <= T"] > 0
    sc = load(out / tuning.DESIGNED_TOML)
    g = sc.gains
    Lam = bounds.lambda_max_cartesian(sc, sc.bounds).value
    kw = dict(nodes=8, lam_max_mx=Lam, settings=sc.bounds, nn=False)
    # 1 % smaller T-gains break the target (so the constraint is tight) ...
    smaller = dataclasses.replace(g, **{k: tuple(x * 0.99 for x in getattr(g, k)) for k in ("theta1", "theta2", "k2", "k3")})
    assert tuning.certify(smaller, 1.0, **kw)["T_max"] > 10.0
    # ... and a feasible neighbour with larger gains costs more effort
    s0 = tuning.initial_state(sc, "fxt")
    larger = dataclasses.replace(g, **{k: tuple(x * 1.05 for x in getattr(g, k)) for k in ("theta1", "theta2", "k2", "k3")})
    assert tuning.certify(larger, 1.0, **kw)["T_max"] < 10.0
    cost = lambda gg: float(np.sum(tuning.proxy_values(s0, gg, gg.p_c, gg.q_c) ** 2))  # noqa: E731
    assert cost(larger) > cost(g)


def test_round_trip_design_toml_tmax_prints_the_reported_bound(fxt_design, tmp_path, capsys):
    _, out, _ = fxt_design
    rep = json.loads((out / "design.json").read_text())
    js = tmp_path / "t.json"
    assert cli.main(["tmax", "--config", str(out / tuning.DESIGNED_TOML), "--no-sim", "--json", str(js),
                     "--report", str(tmp_path / "t.md")]) == 0
    printed = capsys.readouterr().out
    t = json.loads(js.read_text())
    assert t["model_based"]["T_max"] == pytest.approx(rep["certified"]["T_bound"], rel=1e-14)
    row = next(ln for ln in printed.splitlines() if ln.startswith("T_max model-based"))
    assert float(row.split()[-1]) == pytest.approx(rep["certified"]["T_bound"], rel=1e-5)


def test_infeasible_residual_set_reports_the_gain_independent_bound(tmp_path, capsys):
    cfg = tmp_path / "in.toml"
    cfg.write_text(_FAST)
    rc = cli.main(["design", "--config", str(cfg), "--t-max", "10", "--pareto", "0", "--out", str(tmp_path / "o"),
                   "--quiet"])
    assert rc == tuning.EXIT_INFEASIBLE
    rep = json.loads((tmp_path / "o" / "design.json").read_text())
    assert rep["verdict"] == "infeasible" and rep["binding"][0].startswith("residual set")
    # hand: p = 2, m = 2, l = 8, W = 1: C_A = m l W^4 / (3^-1 * 2^2 * l^-1 * m^-1) = 16 * 3 * 16 / 4 = 192
    lb = tuning.residual_lower_bound(2.0, 3 / 5, 2, 8, load(cfg).bounds)
    assert lb["C_A"] == pytest.approx(192.0, rel=1e-14)
    best = rep["analysis"]["residual_lower_bound"]["best"]
    assert best["z1_lb"] > rep["E"]
    # no design beats the lower bound: the written (relaxed) design's residual set is wider
    assert rep["certified"]["z1_bound"] >= best["z1_lb"]
    # and the bound scales like W_bar: at the W_bar the report names the best (p, q) just fits E
    w = float(rep["binding"][0].split("W_bar <= ")[1].rstrip("."))
    lb_w = tuning.residual_lower_bound(best["p_c"], float(_q(best["q_c"])), 2, 8,
                                       dataclasses.replace(load(cfg).bounds, W_bar=w))
    assert lb_w["z1_lb"] == pytest.approx(rep["E"], rel=2e-3)


def _q(text):
    a, b = text.split("/")
    return int(a) / int(b)


def test_infeasible_actuator_limit_iterates_and_reports_best_T(tmp_path):
    sc = dataclasses.replace(load(None), readings=dataclasses.replace(load(None).readings, model_based_known="all"),
                             sim=dataclasses.replace(load(None).sim, t_final=8.0))
    res = tuning.design(sc, DesignTargets(t_max=10.0, u_max=60.0, controller="fxt", pareto=0, outer=3))
    assert res.verdict == "infeasible"
    assert any(b.startswith("actuator limit") for b in res.binding)
    its = res.iterations
    assert len(its) >= 2 and its[0]["proxy_bound"] is None and its[1]["proxy_bound"] is not None
    # the proxy bound is the measured ratio applied to the proxy of the previous iteration
    r0 = its[0]
    want = [pu * min(1.0, 60.0 / mu) * (0.97 if mu > 60.0 else 1.0)
            for pu, mu in zip(r0["proxy_u"], r0["sim_max_abs_u_per_axis"])]
    assert its[1]["proxy_bound"] == pytest.approx(want, rel=1e-12)
    assert "best_T_under_U" in res.analysis and res.analysis["best_T_under_U"] > 10.0


@pytest.mark.parametrize("args, option", [
    (["--t-max", "0"], "--t-max"), (["--t-max", "-3"], "--t-max"), (["--t-max", "nan"], "--t-max"),
    (["--t-max", "10", "--residual-error", "0"], "--residual-error"),
    (["--t-max", "10", "--residual-error", "0.5"], "--residual-error"),  # > min_t k_c = 0.38 m
    (["--t-max", "10", "--u-max", "0"], "--u-max"), (["--t-max", "10", "--controller", "pid"], "--controller"),
    (["--t-max", "10", "--bound", "loose"], "--bound"), (["--t-max", "10", "--pareto", "-1"], "--pareto"),
])
def test_bad_input_exit_2_naming_the_option(args, option, tmp_path, capsys):
    out = tmp_path / "never"
    assert cli.main(["design", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert option in err and "fxtsym: error" in err
    assert not out.exists()  # refused before any work


def test_unwritable_out_refused_before_work(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert cli.main(["design", "--t-max", "10", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err


@pytest.mark.parametrize("example", ["three_link_asymmetric.toml", "user_barrier.toml", None])
def test_scenario_toml_reads_back_to_the_same_scenario(example, tmp_path):
    from pathlib import Path

    src = None if example is None else Path(__file__).parent.parent / "examples" / example
    sc = load(src)
    sc = dataclasses.replace(sc, gains=dataclasses.replace(sc.gains, k4=0.1 + 1e-13),
                             bounds=dataclasses.replace(sc.bounds, v=0.7))
    p = tmp_path / "s.toml"
    p.write_text(tuning.scenario_toml(sc, "test"))
    assert load(p) == sc
    assert odd_ratio(load(p).gains.q_c) is not None


def test_q_candidates_are_admissible():
    qs = tuning.q_candidates(99 / 101)
    assert qs and all(0.5 < q < 1 and q.numerator % 2 and q.denominator % 2 for q in qs)
    assert any(abs(float(q) - 99 / 101) < 1e-15 for q in qs)
