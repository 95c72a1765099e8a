"""Each FMU alone: `fmpy.simulate_fmu` and `dipc run` on the same single-FMU experiment agree.

The experiment is written here as a plan JSON (plan/src/lib.rs) with deterministic stimuli; the
same input values, computed in Python from the signal definitions, are fed to fmpy as a
piecewise-constant table (see helpers.piecewise_input), and every output must agree to 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy_master import event_points, signal_value
from mcap_log import read_run

from conftest import ATOL, base_plan, ref, write_plan
from helpers import assert_close_signals, piecewise_input, run_files

PLANT_OUT = ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]
CTRL_OUT = ["u", "fuzzy_e", "fuzzy_ec"] + [f"xhat_{s}" for s in PLANT_OUT]


def inputs_per_point(plan: dict, instance: str, names: list[str]) -> tuple[np.ndarray, dict]:
    """u_k of each named input for k = 0..n (n-th repeated), from the plan's stimuli and events."""
    sim = plan["simulation"]
    n = round((sim["stop"] - sim["start"]) / sim["step"])
    t = sim["start"] + np.arange(n + 1) * sim["step"]
    cols = {}
    for name in names:
        held = 0.0
        for a in plan["parameters"]:
            if a["target"] == ref(instance, name):
                held = a["value"]["real"]
        evs = [e for e in plan["events"] if e["target"] == ref(instance, name)]
        due = {}
        for e in evs:
            for k in event_points(e, sim["start"], sim["step"], n):
                due.setdefault(k, []).append(e)
        vals = np.zeros(n + 1)
        for k in range(n + 1):
            for e in due.get(k, []) if k < n else []:
                held = e["value"] if e["action"] == "set" else held + e["value"]
            stims = [s for s in plan["stimuli"] if s["target"] == ref(instance, name)]
            sets = [s for s in stims if s.get("mode", "set") == "set"]
            base = signal_value(sets[0]["signal"], t[k]) if sets else held
            for s in stims:
                if s.get("mode", "set") == "add":
                    base = base + signal_value(s["signal"], t[k])
            vals[k] = base
        vals[n] = vals[n - 1]  # nothing is applied at t_n; fmpy needs a value to hold
        cols[name] = vals
    return t, cols


def run_both(dipc, tmp_path, plan, instance, fmu, inputs, start_values, outputs):
    path = write_plan(tmp_path / f"{plan['name']}.json", plan)
    out = tmp_path / "out"
    dipc.run(path, out)
    mcap, _ = run_files(out, plan, "main")
    log = read_run(mcap)
    series = log.fmu[instance]

    t, cols = inputs_per_point(plan, instance, inputs)
    # The runner applied exactly what the plan says (checked on its own MCAP channel).
    for name in inputs:
        key = (instance, name)
        if key in log.stimulus:
            applied = log.stimulus[key]["applied"]
            np.testing.assert_allclose(applied, cols[name][: len(applied)], rtol=0, atol=1e-12,
                                       err_msg=f"runner applied other values to {name}")
    res = simulate_fmu(str(fmu), start_time=plan["simulation"]["start"],
                       stop_time=plan["simulation"]["stop"],
                       output_interval=plan["simulation"]["step"],
                       input=piecewise_input(t, cols), start_values=start_values, output=outputs)
    np.testing.assert_allclose(res["time"], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(series.t, t, rtol=0, atol=1e-12)
    worst = assert_close_signals({v: res[v] for v in outputs}, {v: series[v] for v in outputs},
                                 ATOL, f"{fmu.name}: fmpy vs dipc")
    return res, series, worst


def plant_plan(plant_fmu, stop=1.5):
    plan = base_plan("plant_alone", [("plant", plant_fmu)], stop=stop)
    plan["parameters"] = [
        {"target": ref("plant", "theta1_start"), "value": {"real": 0.05}},
        {"target": ref("plant", "theta2_start"), "value": {"real": -0.03}},
    ]
    plan["stimuli"] = [
        {"target": ref("plant", "u"), "mode": "set",
         "signal": {"kind": "sine", "amplitude": 2.0, "freq_hz": 1.3, "phase": 0.2, "offset": 0.0}},
        {"target": ref("plant", "u"), "mode": "add",
         "signal": {"kind": "pulse_train", "amplitude": 1.5, "period": 0.4, "width": 0.1,
                    "start": 0.25}},
        {"target": ref("plant", "F_dist"), "mode": "set",
         "signal": {"kind": "step", "time": 0.7, "before": 0.0, "after": -0.8}},
    ]
    plan["events"] = [
        {"target": ref("plant", "shift_theta0"), "action": "add", "value": 0.1,
         "when": {"at": [x for x in (0.25, 0.5, 1.0) if x < stop]}},
    ]
    return plan


def test_plant_alone_matches_fmpy_simulate_fmu(plant_fmu, dipc, tmp_path):
    plan = plant_plan(plant_fmu)
    res, series, _ = run_both(dipc, tmp_path, plan, "plant", plant_fmu,
                              ["u", "F_dist", "shift_theta0"],
                              {"theta1_start": 0.05, "theta2_start": -0.03}, PLANT_OUT)
    # The experiment exercised the plant: the pendulum moved and the shift event moved the cart.
    assert np.max(np.abs(series["theta1"])) > 0.1
    k = round(0.5 / plan["simulation"]["step"])
    assert series["theta0"][k + 1] - series["theta0"][k] == pytest.approx(0.1, abs=0.01)


def test_plant_comparison_detects_a_1e6_change_of_g(plant_fmu, dipc, tmp_path):
    """The referee is sharp: g = 9.8 + 1e-6 on the fmpy side only is visible above 1e-9."""
    plan = plant_plan(plant_fmu)
    with pytest.raises(AssertionError, match="differ by more than"):
        run_both(dipc, tmp_path, plan, "plant", plant_fmu, ["u", "F_dist", "shift_theta0"],
                 {"theta1_start": 0.05, "theta2_start": -0.03, "g": 9.8 + 1e-6}, PLANT_OUT)


def controller_plan(controller_fmu, law, estimator, stop=1.0):
    plan = base_plan(f"ctrl_alone_{law}_{estimator}", [("ctrl", controller_fmu)], stop=stop)
    plan["parameters"] = [
        {"target": ref("ctrl", "law"), "value": {"integer": law}},
        {"target": ref("ctrl", "estimator"), "value": {"integer": estimator}},
    ]
    freqs = {"theta0": 0.5, "theta1": 1.1, "theta2": 1.7, "dtheta0": 0.9, "dtheta1": 2.3,
             "dtheta2": 0.3}
    amps = {"theta0": 0.2, "theta1": 0.3, "theta2": 0.25, "dtheta0": 0.5, "dtheta1": 1.0,
            "dtheta2": 0.8}
    for s in PLANT_OUT:
        plan["stimuli"].append({
            "target": ref("ctrl", f"y_{s}"), "mode": "set",
            "signal": {"kind": "sine", "amplitude": amps[s], "freq_hz": freqs[s], "phase": 0.4,
                       "offset": 0.0}})
    plan["stimuli"].append({"target": ref("ctrl", "ref_theta0"), "mode": "set",
                            "signal": {"kind": "step", "time": 0.6, "before": 0.0, "after": 0.3}})
    return plan


@pytest.mark.parametrize("law", [1, 2], ids=["LQR", "FLQR"])
@pytest.mark.parametrize("estimator", [1, 2, 3, 4], ids=["none", "kalman", "hgo", "hgo_kalman"])
def test_controller_alone_matches_fmpy_simulate_fmu(controller_fmu, dipc, tmp_path, law,
                                                    estimator):
    plan = controller_plan(controller_fmu, law, estimator)
    inputs = [f"y_{s}" for s in PLANT_OUT] + ["ref_theta0"]
    _, series, _ = run_both(dipc, tmp_path, plan, "ctrl", controller_fmu, inputs,
                            {"law": law, "estimator": estimator}, CTRL_OUT)
    assert np.max(np.abs(series["u"])) > 1e-3, "the controller produced no command at all"
