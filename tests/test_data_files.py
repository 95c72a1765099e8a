"""Data in and out (docs/stimuli.md "Tables", docs/runner.md "CSV export"): a `table` stimulus
from a CSV file drives an input as the Python master computes it from the documented rule (linear
or hold between rows, end values held outside), a one-off pulse (no period) is one pulse, and
`dipc run --csv` writes exactly the values of the MCAP file (Reals bit for bit)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from mcap_log import read_run

from conftest import base_plan, ref, write_plan
from fmpy_master import PlanMaster
from helpers import run_files

ROWS = "time,F,other\n0.1,0.5,9\n0.25,-1.5,9\n0.3,2.0,9\n0.55,0.0,9\n"


def table_plan(plant_fmu, csv_path, interpolation: str) -> dict:
    plan = base_plan(f"table_{interpolation}", [("plant", plant_fmu)], stop=0.8, step=0.01)
    plan["stimuli"] = [
        {"target": ref("plant", "F_dist"), "mode": "set",
         "signal": {"kind": "table", "file": str(csv_path), "column": "F",
                    "interpolation": interpolation}},
        {"target": ref("plant", "u"), "mode": "set",
         "signal": {"kind": "pulse_train", "amplitude": 3.0, "width": 0.05, "start": 0.2}},
    ]
    return plan


@pytest.mark.parametrize("interpolation", ["linear", "hold"])
def test_a_table_stimulus_applies_the_documented_values(interpolation, plant_fmu, dipc, tmp_path):
    path = tmp_path / "wind.csv"
    path.write_text(ROWS)
    plan = table_plan(plant_fmu, path, interpolation)
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "plan.json", plan), out)
    log = read_run(run_files(out, plan, "main")[0])
    applied = np.asarray(log.stimulus[("plant", "F_dist")]["applied"], float)
    t = np.asarray(log.stimulus[("plant", "F_dist")].t, float)
    # Independent of the referee: the end values hold outside [0.1, 0.55] s, rows are hit exactly.
    assert np.all(applied[t < 0.1 - 1e-9] == 0.5) and np.all(applied[t > 0.55 + 1e-9] == 0.0)
    assert applied[np.argmin(abs(t - 0.25))] == -1.5
    between = applied[np.argmin(abs(t - 0.2))]
    assert between == (pytest.approx(-5 / 6) if interpolation == "linear" else 0.5)
    # The referee, from docs/stimuli.md, gives the same samples.
    ref_res = PlanMaster(plan).run_all()
    np.testing.assert_allclose(applied, ref_res.applied[("plant", "F_dist")][:len(applied)],
                               rtol=0, atol=1e-12)
    pulse = np.asarray(log.stimulus[("plant", "u")]["applied"], float)
    on = t[pulse == 3.0]
    assert len(on) == 5 and on[0] == pytest.approx(0.2) and np.all(pulse[t > 0.26] == 0.0)


def test_a_table_in_another_unit_is_mapped_to_the_inputs_unit(plant_fmu, dipc, tmp_path):
    # What `table(..., unit kN)` lowers to: each cell times 1000 on its way to F_dist (N).
    path = tmp_path / "wind.csv"
    path.write_text(ROWS)
    plan = table_plan(plant_fmu, path, "hold")
    plan["stimuli"][0]["signal"]["unit"] = {"name": "kN", "scale": 1000.0}
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "plan.json", plan), out)
    log = read_run(run_files(out, plan, "main")[0])
    applied = np.asarray(log.stimulus[("plant", "F_dist")]["applied"], float)
    t = np.asarray(log.stimulus[("plant", "F_dist")].t, float)
    assert np.all(applied[t < 0.1 - 1e-9] == 500.0) and applied[np.argmin(abs(t - 0.3))] == 2000.0
    ref_res = PlanMaster(plan).run_all()
    np.testing.assert_array_equal(applied, ref_res.applied[("plant", "F_dist")][:len(applied)])


def test_run_csv_equals_the_mcap_bit_for_bit(plant_fmu, dipc, tmp_path):
    path = tmp_path / "wind.csv"
    path.write_text(ROWS)
    plan = table_plan(plant_fmu, path, "linear")
    plan["parameters"] = [{"target": ref("plant", "theta1_start"), "value": {"real": 0.1}}]
    for encoding in ["ros1", "json"]:
        out = tmp_path / encoding
        dipc.call("run", write_plan(tmp_path / "plan.json", plan), "--out", out, "--quiet",
                  "--csv", "--mcap-encoding", encoding)
        mcap = run_files(out, plan, "main")[0]
        series = read_run(mcap).fmu["plant"]
        with open(mcap.with_suffix(".csv"), newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        assert header[0] == "time" and len(body) == len(series.t)
        assert [float(r[0]) for r in body] == list(series.t)
        names = [h for h in header[1:]]
        assert names == [f"plant.{k}" for k in series.columns], encoding
        for j, name in enumerate(series.columns, start=1):
            got = np.array([float(r[j]) for r in body])
            want = np.asarray(series[name], float)
            # Bit for bit: compare the IEEE-754 representations.
            assert np.array_equal(got.view(np.uint64), want.view(np.uint64)), f"{encoding} {name}"
        assert np.ptp(np.asarray(series["theta1"], float)) > 0.01
        assert not any(math.isnan(float(r[1])) for r in body)
