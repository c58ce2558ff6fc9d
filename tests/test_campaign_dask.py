"""A campaign on a real Dask cluster (distributed.LocalCluster, no mock) gives the process pool's records."""
from __future__ import annotations

import pytest

from fxtsym.campaign import read_records, run_campaign, spec_from_dict

distributed = pytest.importorskip("distributed")

SPEC = {"campaign": {"name": "dask", "controllers": ["fxt", "tviblf-nn"], "seeds": 2, "seed": 3},
        "run": {"t_final": 1.0, "rmse_t0": 0.5, "lyapunov": False},
        "axes": {"gains.k1[0]": [5.0, 9.0], "trajectory.radius": [0.18, 0.2]},
        "scenario": {"perturbation": {"q_noise": [1e-4]}},
        "montecarlo": {"perturbation.mass_scale": {"uniform": [0.7, 1.3], "size": 2}}}


def _strip(recs):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in recs]


def test_local_cluster_and_process_pool_write_identical_records(tmp_path):
    spec = spec_from_dict(SPEC)
    pool = run_campaign(spec, tmp_path / "pool", workers=2, quiet=True, figures=False)
    assert len(pool.records) == 16 and pool.counts["error"] == 0
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        dask = run_campaign(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, quiet=True,
                            figures=False)
    assert _strip(dask.records) == _strip(pool.records)
    on_disk = [read_records(tmp_path / d / "runs.jsonl")[0] for d in ("pool", "dask")]
    assert _strip(on_disk[0]) == _strip(on_disk[1]) == _strip(pool.records)  # both files in run order
    # the noise and the mass draws reach the runs: seeds differ, and so do their results
    a, b = (r for r in pool.records if r["controller"] == "fxt" and r["params"]["gains.k1[0]"] == 5.0
            and r["params"]["trajectory.radius"] == 0.18)
    assert a["params"]["perturbation.mass_scale"] != b["params"]["perturbation.mass_scale"]
    assert a["rmse"] != b["rmse"]
