"""Admittance reference (eq10), human force (fe) and desired trajectory (xd)."""
from __future__ import annotations

import dataclasses
import math
import types

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from fxtsym.models import admittance as adm
from fxtsym.config import Admittance, ConfigError, paper_scenario


def _printed_fe(t, a):
    """(fe) exactly as printed in Section IV."""
    t = np.asarray(t, dtype=float)
    return np.select([t < 20, t < 21, t < 30, t < 31],
                     [0 * t, a * (1 - np.cos(np.pi * t)), 2 * a + 0 * t, a * (1 + np.cos(np.pi * t))], 0 * t)


def test_fe_profile_matches_printed_formula():
    sc = paper_scenario()
    t = np.linspace(0, 40, 40001)
    f = adm.human_force(t, sc.admittance)
    for i, a in enumerate(sc.admittance.a):
        np.testing.assert_allclose(f[:, i], _printed_fe(t, a), rtol=0, atol=1e-12)
    ts = ca.SX.sym("t")
    fs = ca.Function("f", [ts], [adm.human_force_sx(ts, sc.admittance)])
    np.testing.assert_allclose(np.asarray(fs.map(t.size)(t.reshape(1, -1))).T, f, atol=1e-12)


def test_fe_generalised_ramp_is_continuous_for_other_times():
    # the printed a(1 - cos pi t) jumps when t_on is not an even integer; the generalised ramp does not
    a = dataclasses.replace(Admittance(), t_on=20.5, t_full=22.0, t_release=29.3, t_off=31.0)
    t = np.linspace(0, 40, 400001)
    f = adm.human_force(t, a)[:, 1]
    assert np.max(np.abs(np.diff(f))) < 1e-3
    assert f[np.searchsorted(t, 25.0)] == pytest.approx(2 * a.a[1])


def test_xd_derivatives_are_exact():
    sc = paper_scenario()
    ts = ca.SX.sym("t")
    f = ca.Function("xd", [ts], list(adm.desired_sx(ts, sc.trajectory)))
    for t in (0.0, 1.3, 17.0):
        xd, dxd, ddxd = (np.asarray(v).ravel() for v in f(t))
        w, r = 0.5, 0.18
        np.testing.assert_allclose(xd, [r * math.cos(w * t), r * math.sin(w * t)], atol=1e-15)
        np.testing.assert_allclose(dxd, [-r * w * math.sin(w * t), r * w * math.cos(w * t)], atol=1e-15)
        np.testing.assert_allclose(ddxd, [-r * w * w * math.cos(w * t), -r * w * w * math.sin(w * t)], atol=1e-15)


def _analytic_error(km, kb, kk, a, times):
    """e = x_r - x_d from SymPy's dsolve of km e'' + kb e' + kk e = f_e, piecewise, from rest."""
    t = sp.Symbol("t", real=True)
    e = sp.Function("e")
    segs = [(20, 21, a * (1 - sp.cos(sp.pi * t))), (21, 30, 2 * a), (30, 31, a * (1 + sp.cos(sp.pi * t))),
            (31, 1e9, 0)]
    e0, de0 = sp.Integer(0), sp.Integer(0)
    pieces = []
    for ta, tb, f in segs:
        sol = sp.dsolve(km * e(t).diff(t, 2) + kb * e(t).diff(t) + kk * e(t) - f, e(t),
                        ics={e(ta): e0, e(t).diff(t).subs(t, ta): de0}).rhs
        pieces.append((ta, tb, sp.lambdify(t, sol, "mpmath"), sp.lambdify(t, sp.diff(sol, t), "mpmath")))
        if tb < 1e8:
            e0, de0 = sp.N(sol.subs(t, tb), 30), sp.N(sp.diff(sol, t).subs(t, tb), 30)
    out, dout = [], []
    for tv in times:
        if tv < 20:
            out.append(0.0)
            dout.append(0.0)
            continue
        for ta, tb, f, df in pieces:
            if ta <= tv < tb:
                out.append(float(f(tv)))
                dout.append(float(df(tv)))
                break
    return np.array(out), np.array(dout)


def test_eq10_admittance_matches_analytic_solution():
    sc = paper_scenario()
    t, xr, dxr = adm.reference_trajectory(sc, 40.0, 1e-3)
    xd = adm.desired(t, sc.trajectory)
    pick = np.array([0, 5000, 19999, 20500, 21000, 25000, 29999, 30500, 31000, 33000, 40000])
    A = sc.admittance
    for i in range(2):
        e_ref, de_ref = _analytic_error(A.km[i], A.kb[i], A.kk[i], A.a[i], t[pick])
        np.testing.assert_allclose(xr[pick, i] - xd[pick, i], e_ref, rtol=0, atol=1e-10)
    # steady state on [21, 30): e -> 2 a / k_k (20 mm and 40 mm)
    e_ss = xr[29999] - xd[29999]
    np.testing.assert_allclose(e_ss, 2 * np.array(A.a) / np.array(A.kk), rtol=2e-3)
    # before the force, x_r coincides with x_d to rounding
    assert np.max(np.abs(xr[:20000] - xd[:20000])) < 1e-12


def test_eq10_admittance_acceleration_solves_the_model():
    sc = paper_scenario()
    f = adm.admittance_function(sc)
    rng = np.random.default_rng(3)
    for _ in range(5):
        t, xa, fe = rng.uniform(0, 60), rng.normal(size=4) * 0.1, rng.normal(size=2)
        dxa, xd, dxd, ddxd, ddxr = (np.asarray(v).ravel() for v in f(t, xa, fe))
        A = sc.admittance
        lhs = (np.array(A.km) * (ddxr - ddxd) + np.array(A.kb) * (xa[2:] - dxd)
               + np.array(A.kk) * (xa[:2] - xd))
        np.testing.assert_allclose(lhs, fe, atol=1e-12)
        np.testing.assert_allclose(dxa, np.concatenate([xa[2:], ddxr]))


def test_xd_pose_orientation_comes_from_trajectory_table():
    """m = 3: ``phi_d = phi_offset + phi_amp sin(phi_freq t)`` of ``[trajectory]`` unless overridden."""
    sc = paper_scenario()
    traj = dataclasses.replace(sc.trajectory, phi_offset=0.3, phi_amp=0.1, phi_freq=0.5)
    t = np.array([0.0, 1.0, 7.5])
    phi = adm.desired(t, traj, m=3)[:, 2]
    np.testing.assert_allclose(phi, 0.3 + 0.1 * np.sin(0.5 * t), rtol=0, atol=1e-15)
    ts = ca.SX.sym("t")
    f = ca.Function("xd", [ts], list(adm.desired_sx(ts, traj, 3)))
    _, dxd, ddxd = (np.asarray(v).ravel() for v in f(1.0))
    assert dxd[2] == pytest.approx(0.1 * 0.5 * math.cos(0.5), rel=1e-14)
    assert ddxd[2] == pytest.approx(-0.1 * 0.25 * math.sin(0.5), rel=1e-14)
    override = adm.OrientationRef(offset=-0.2, amp=0.0, freq=0.0)
    np.testing.assert_allclose(adm.desired(t, traj, m=3, orientation=override)[:, 2], -0.2, atol=0)
    # the same orientation flows through (eq10): x_r = x_d before the force starts
    with pytest.raises(ConfigError, match=r"\[admittance\] km has 2 entries, the task has m = 3"):
        adm.admittance_function(dataclasses.replace(sc, trajectory=traj), m=3)
    a3 = Admittance(km=(20.0,) * 3, kb=(20.0,) * 3, kk=(100.0,) * 3, a=(1.0, 2.0, 0.0))
    # (eq10) reads only these two tables; a full 3-link Scenario would also need [plant], [gains], ...
    sc3 = types.SimpleNamespace(trajectory=traj, admittance=a3)
    grid, xr, _ = adm.reference_trajectory(sc3, 2.0, 1e-2, m=3)
    np.testing.assert_allclose(xr[:, 2], 0.3 + 0.1 * np.sin(0.5 * grid), rtol=0, atol=1e-9)


def test_orientation_ref_is_the_config_class():
    from fxtsym import config

    assert adm.OrientationRef is config.OrientationRef


def test_bad_task_dimension_and_grid_are_refused():
    sc = paper_scenario()
    with pytest.raises(ConfigError, match="tip path of m = 2 .position. or 3 .pose. axes"):
        adm.desired(0.0, sc.trajectory, m=4)
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        adm.reference_trajectory(sc, 1.0, 0.0)
    with pytest.raises(ValueError, match="t_final must be finite and >= 0"):
        adm.reference_trajectory(sc, float("nan"), 0.01)
    with pytest.raises(ValueError, match="substeps must be an integer >= 1"):
        adm.reference_trajectory(sc, 1.0, 0.01, substeps=0)
    grid, xr, dxr = adm.reference_trajectory(sc, 0.0, 0.01)
    assert grid.shape == (1,) and xr.shape == dxr.shape == (1, 2)
    np.testing.assert_allclose(xr[0], adm.desired(0.0, sc.trajectory)[0], atol=0)
