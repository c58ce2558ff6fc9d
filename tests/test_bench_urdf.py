"""``bench/bench_urdf.py`` (issue 19 item 7): the dynamics-alone Function it times is the model's dynamics, and a
one-round run writes a complete report with positive, finite timings."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fxtsym import codegen, config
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


@pytest.mark.skipif(not codegen.compiler_available(), reason="no C compiler")
def test_smoke_run_writes_the_report(bench, tmp_path):
    """One round, few calls, one controller (the compile of each 6-DoF export dominates the time)."""
    js, md = tmp_path / "bench_urdf.json", tmp_path / "bench_urdf.md"
    assert bench.main(["--calls", "2000", "--rounds", "1", "--controllers", "fxt-nn", "--json", str(js),
                       "--report", str(md), "--build", str(tmp_path / "build")]) == 0
    doc = json.loads(js.read_text())
    for key in ("machine", "config", "n", "rounds", "calls", "opt", "strict_cflags", "generated_cflags", "goal_ratio",
                "reference", "controllers", "dynamics", "terms", "checks", "pinocchio", "wall_s"):
        assert key in doc, key
    assert doc["n"] == 6 and doc["opt"] == "-O2" and doc["generated_cflags"] == list(codegen.GENERATED_CFLAGS)

    def positive(st):
        assert set(st) == {"median", "min", "max"}
        assert all(math.isfinite(v) and v > 0 for v in st.values()), st
        assert st["min"] <= st["median"] <= st["max"]

    (row,) = doc["controllers"]
    assert row["controller"] == "fxt-nn"
    for key in ("step_ns", "update_ns", "step_update_ns", "step_over_dynamics", "step_update_over_dynamics",
                "step_over_model_dynamics", "step_over_christoffel_dynamics"):
        positive(row[key])
    assert isinstance(row["goal_met"], bool)
    assert row["goal_met"] == (row["step_over_dynamics"]["median"] <= doc["goal_ratio"])
    assert row["counts"]["tau"]["instructions"] > 0 and row["counts"]["design"]["instructions"] > 0
    funs = doc["dynamics"]["functions"]
    assert set(funs) == {"urdf_dyn", "urdf_dyn_model", "urdf_dyn_rnea"}
    for f in funs.values():
        positive(f["ns"])
        assert f["counts"]["instructions"] > 0
    assert funs["urdf_dyn"]["outputs"] == ["M", "Cdq", "G", "J"]
    # the compiled dynamics give what Python gives; the timed Function is the model's
    assert all(v <= 1e-12 for v in doc["checks"]["c_vs_python"].values())
    assert doc["checks"]["dyn_vs_model"] <= 1e-12
    assert doc["terms"]["polarised_rnea_max_abs_err"] <= 1e-10
    if doc["pinocchio"] is not None:
        positive(doc["pinocchio"]["rnea_ns"])
        positive(doc["pinocchio"]["crba_ns"])
    text = md.read_text()
    assert "Goal (issue 19)" in text and "fxt-nn" in text and "urdf_dyn" in text
