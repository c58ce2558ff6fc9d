"""The registry's inert paths: a path declared inert for a controller must not change its run."""
import dataclasses

import numpy as np
import pytest

import fxtsym
from fxtsym.config import paper_scenario
from fxtsym.laws.registry import inert_paths, names

CONTROLLERS = names()

#: a value for each path that differs from the paper's and is valid
CHANGED = {"nn.nodes": None, "nn.centers": None, "nn.width": 20.0, "nn.gamma": 50.0, "nn.sigma_gamma": 30.0,
           "nn.sigma": 0.2, "readings.nn_gain": "whole", "readings.model_based_known": "all",
           "controller.iblf_bound": (0.45, 0.45)}
#: paths whose change would alter some other controller's run (so the test can fail)
LIVE_SOMEWHERE = {p for p in CHANGED if CHANGED[p] is not None}
#: where a path matters only beside another setting: both readings of nn_gain are the law as printed at gamma = 1
BESIDE = {"readings.nn_gain": ("nn.gamma", 50.0)}


def _set(sc, path, value):
    table, key = path.split(".")
    return dataclasses.replace(sc, **{table: dataclasses.replace(getattr(sc, table), **{key: value})})


def _pair(path):
    """(reference, changed) scenarios that differ at ``path`` only."""
    sc = paper_scenario()
    if path in BESIDE:
        sc = _set(sc, *BESIDE[path])
    return sc, _set(sc, path, CHANGED[path])


@pytest.mark.parametrize("name", CONTROLLERS)
def test_declared_inert_paths_do_not_change_the_run(name):
    for path in inert_paths(name, paper_scenario()):
        if CHANGED.get(path) is None:
            continue
        a, b = _pair(path)
        ref, r = fxtsym.simulate(a, name, t_final=0.3), fxtsym.simulate(b, name, t_final=0.3)
        np.testing.assert_array_equal(r.x, ref.x, err_msg=f"{path} is declared inert for {name}")
        np.testing.assert_array_equal(r.tau, ref.tau, err_msg=f"{path} is declared inert for {name}")


def test_every_changed_path_is_live_for_some_controller():
    """The planted changes do move some run, so the test above could fail."""
    sc = paper_scenario()
    for path in LIVE_SOMEWHERE:
        live = [c for c in CONTROLLERS if path not in inert_paths(c, sc)]
        assert live, f"{path} inert everywhere"
        c = live[0]
        sa, sb = _pair(path)
        a, b = fxtsym.simulate(sa, c, t_final=0.3), fxtsym.simulate(sb, c, t_final=0.3)
        assert not np.array_equal(a.tau, b.tau), f"changing {path} does not change {c}"
