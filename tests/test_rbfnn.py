"""RBF network (RBFNN1), (s3_20) layout, adaptive laws (s3_22)/Remark 3 and the signed power."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from fxtsym.laws import rbfnn
from fxtsym.config import paper_scenario


def test_rbfnn1_features_match_numpy():
    nn = paper_scenario().nn
    Z = ca.SX.sym("Z", 8)
    f = ca.Function("S", [Z], [rbfnn.rbf_features(Z, nn.centers, nn.width)])
    rng = np.random.default_rng(0)
    for _ in range(5):
        z = rng.normal(size=8) * 10
        ref = np.exp(-np.sum((z[None, :] - np.array(nn.centers)[:, None]) ** 2, axis=1) / nn.width**2)
        np.testing.assert_allclose(np.asarray(f(z)).ravel(), ref, rtol=1e-14)


def test_s3_20_nn_output_is_row_major_per_axis():
    W, S = ca.SX.sym("W", 6), ca.SX.sym("S", 3)
    f = ca.Function("y", [W, S], [rbfnn.nn_output(W, S, 2)])
    w, s = np.arange(6.0), np.array([1.0, 10.0, 100.0])
    np.testing.assert_allclose(np.asarray(f(w, s)).ravel(), [w[:3] @ s, w[3:] @ s])


def test_signed_power_is_odd_and_matches_definition():
    z = ca.SX.sym("z")
    for r in (5.0, 97 / 101, 0.5):
        f = ca.Function("f", [z], [rbfnn.signed_power(z, r)])
        for v in (-2.0, -0.3, 0.0, 0.7, 3.0):
            assert float(f(v)) == pytest.approx(np.sign(v) * abs(v) ** r, rel=1e-14, abs=0)


def test_signed_power_regularisation_bound_and_slope():
    r, eps = 97 / 101, 1e-4
    z = ca.SX.sym("z")
    f = ca.Function("f", [z], [rbfnn.signed_power(z, r, eps), ca.jacobian(rbfnn.signed_power(z, r, eps), z)])
    for v in (-1e-2, -1e-3, 3e-4, 1e-2, 0.3):
        val = float(f(v)[0])
        exact = np.sign(v) * abs(v) ** r
        # documented bound |rel change| <= |r - 1|/2 eps^2/z^2
        assert abs(val / exact - 1) <= abs(r - 1) / 2 * eps**2 / v**2 * (1 + 1e-9)
    assert float(f(0.0)[1]) == pytest.approx(eps ** (r - 1), rel=1e-12)
    # the unregularised derivative is singular at 0 (the reason for the regularisation)
    g = ca.Function("g", [z], [ca.jacobian(rbfnn.signed_power(z, r), z)])
    assert not np.isfinite(float(g(0.0)))


def test_s3_22_nn_law_sign_preserving():
    """With no drive (z2 = 0) Remark 3's law decays every weight monotonically without changing sign.

    The literal ``W^(2 q_c - 1)`` of (s3_22) is not real for negative weights (NaN), which is
    why Remark 3 replaces it with ``sign(W)|W|^(2 q_c - 1)``.
    """
    g = paper_scenario().gains
    l, n = 3, 2
    W, S, z2 = ca.SX.sym("W", n * l), ca.SX.sym("S", l), ca.SX.sym("z2", n)
    law = rbfnn.adaptive_law(W, S, z2, law="fixed_time", k4=5.0, k5=5.0, p_c=g.p_c, q_c=g.q_c)
    ode = ca.Function("dW", [W, S, z2], [law])(W, np.ones(l), np.zeros(n))
    grid = list(np.linspace(0.01, 1.0, 100))
    F = ca.integrator("F", "cvodes", {"x": W, "ode": ode}, 0.0, grid, {"abstol": 1e-14, "reltol": 1e-10})
    w0 = np.array([1.5, -0.8, 1e-3, -2e-3, 0.4, -1.2])
    traj = np.hstack([w0[:, None], np.asarray(F(x0=w0)["xf"])])
    assert np.all(np.sign(traj) == np.sign(w0)[:, None])
    assert np.all(np.diff(np.abs(traj), axis=1) < 0)
    assert np.all(np.abs(traj[:, -1]) < 0.5 * np.abs(w0))
    literal = ca.Function("lit", [W], [ca.power(W, 2 * g.q_c - 1)])
    assert not np.all(np.isfinite(np.asarray(literal(np.array([1.5, -0.8, 1, 1, 1, 1])))))


def test_s3_22_drive_term_and_sigma_law():
    W, S, z2 = ca.SX.sym("W", 4), ca.SX.sym("S", 2), ca.SX.sym("z2", 2)
    f = ca.Function("dW", [W, S, z2], [rbfnn.adaptive_law(W, S, z2, law="sigma", k4=0.1, k5=0.0, p_c=3,
                                                          q_c=0.5)])
    w, s, z = np.array([1.0, 2.0, 3.0, 4.0]), np.array([0.5, 0.25]), np.array([2.0, -4.0])
    np.testing.assert_allclose(np.asarray(f(w, s, z)).ravel(), np.concatenate([s * z[0], s * z[1]]) - 0.1 * w)
    with pytest.raises(ValueError, match="law"):
        rbfnn.adaptive_law(W, S, z2, law="fixed", k4=1, k5=1, p_c=3, q_c=0.5)


def test_rbfnn_bad_shapes_and_width_are_refused():
    W, S = ca.SX.sym("W", 5), ca.SX.sym("S", 3)
    with pytest.raises(ValueError, match="expected n\\*l = 2\\*3"):
        rbfnn.nn_output(W, S, 2)
    with pytest.raises(ValueError, match="width must be finite and > 0"):
        rbfnn.rbf_features(ca.SX.sym("Z", 2), [0.0, 1.0], 0.0)
    with pytest.raises(ValueError, match="at least one node"):
        rbfnn.rbf_features(ca.SX.sym("Z", 2), [], 1.0)
    with pytest.raises(ValueError, match="exponent r must be > 0"):
        rbfnn.signed_power(ca.SX.sym("z"), 0.0)
