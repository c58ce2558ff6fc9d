"""``bench/bench_urdf.py`` (issue 19 item 7): the dynamics-alone Functions it times are the model's dynamics (the
benchmark itself runs by hand: ``python -m bench.bench_urdf --json reports/bench_urdf.json``)."""
from __future__ import annotations

import numpy as np
import pytest

from fxtsym import config
from fxtsym.models.urdf import missing_extra

pytestmark = pytest.mark.skipif(bool(missing_extra()), reason=missing_extra() or "adam present")


@pytest.fixture(scope="module")
def bench():
    import bench.bench_urdf as B

    return B


@pytest.fixture(scope="module")
def model(bench):
    from fxtsym.models.urdf import UrdfArm, export_urdf_model

    return export_urdf_model(UrdfArm.from_plant(config.load(str(bench.CONFIG)).plant))


def test_dynamics_alone_is_the_models_dynamics(bench, model):
    """``urdf_dyn(q, dq) = M, C dq, G, J`` against ``functions["dynamics"]`` (C dq = C @ dq) and the tip's
    ``functions["kinematics"]`` J at a random state, to 1e-12; the two explanatory references too."""
    funs = bench.dynamics_functions(model)
    rng = np.random.default_rng(20240619)
    q, dq = rng.uniform(-np.pi, np.pi, 6), rng.normal(0.0, 1.5, 6)
    M0, C0, G0, F0 = (np.asarray(v, float) for v in model.functions["dynamics"](q, dq))
    J0 = np.asarray(model.functions["kinematics"](q, dq)[2], float)
    assert J0.shape == (3, 6) and np.linalg.norm(C0) > 1e-3  # a moving state: C dq is not trivially zero
    want = {"urdf_dyn": (M0, C0 @ dq, G0.ravel(), J0), "urdf_dyn_model": (M0, C0, G0.ravel(), F0.ravel()),
            "urdf_dyn_rnea": (M0, C0 @ dq, G0.ravel(), J0)}
    assert set(funs) == set(want)
    for name, ref in want.items():
        got = [np.asarray(v, float) for v in funs[name](q, dq)]
        for g, r in zip(got, ref):
            np.testing.assert_allclose(g.reshape(r.shape), r, rtol=0, atol=1e-12, err_msg=name)
