"""The runner's MCAP is readable by the independent `mcap` package and follows the documented layout."""

from __future__ import annotations

import numpy as np
from mcap.reader import make_reader
from mcap_log import read_run

from conftest import write_plan
from helpers import run_files
from test_single_fmu import plant_plan


def test_mcap_layout_times_and_decimation(plant_fmu, dipc, tmp_path):
    plan = plant_plan(plant_fmu, stop=0.5)
    plan["logging"]["decimation"] = 7
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    mcap, _ = run_files(out, plan, "main")
    with open(mcap, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None, "a finished run has a summary section (indexed file)"
        topics = {c.topic for c in summary.channels.values()}
    assert "/fmu/plant" in topics
    assert "/stimulus/plant/u" in topics
    log = read_run(mcap)
    plant = log.fmu["plant"]
    n = 500
    # initial point and every 7th point (t_n only if n % 7 == 0)
    ks = np.array([k for k in range(n + 1) if k % 7 == 0])
    np.testing.assert_allclose(plant.t, ks * 1e-3, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(plant.log_time, np.round(plant.t * 1e9).astype(np.int64))
    for v in ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]:
        assert v in plant.columns
    # stimuli are logged at full rate, k = 0 .. n-1
    u = log.stimulus[("plant", "u")]
    assert len(u.t) == n
    assert {"value", "applied"} <= set(u.columns)
