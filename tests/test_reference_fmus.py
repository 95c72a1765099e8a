"""Conformance: the Modelica Association's FMI 2.0 Reference FMUs run under `dipc` as under fmpy.

The FMUs are built here from their C sources with plain `cc` (`build_reference_fmus.py`; the
sources come from the shared tree beside the clone (or its local origin), or `DIPC_REFERENCE_FMUS_SRC`; missing sources
fail the suite, they never skip it). Each model runs under `dipc` with its DefaultExperiment (a
missing stepSize: fmpy's default output interval, (stop − start) / 500, for both); every output at
every communication point must equal what fmpy's `simulate_fmu` (CoSimulation, same step) records,
exactly. fmpy's recorder leaves String outputs out; those are checked against fmpy's `FMU2Slave`
(`fmpy_master.PlanMaster`, which reads every output type). Stair asks to end the simulation at
t = 9 s (fmi2Discard + fmi2Terminated): fmpy ends cleanly there, and `dipc` must too (status
`terminated`, exit code 0). Two connected pairs are checked against the Python master of tests/.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from mcap_log import read_run

from build_reference_fmus import MODELS, BuildError, build_all
from conftest import base_plan, ref, write_plan
from fmpy_master import PlanMaster
from helpers import run_files


@pytest.fixture(scope="session")
def reference_fmus() -> dict[str, Path]:
    try:
        return build_all()
    except BuildError as e:
        pytest.fail(f"cannot build the Reference FMUs: {e}")


def default_experiment(fmu: Path) -> tuple[float, float, float]:
    de = read_model_description(str(fmu)).defaultExperiment
    start = float(de.startTime or 0.0)
    stop = float(de.stopTime)
    step = float(de.stepSize) if de.stepSize else (stop - start) / 500  # fmpy's auto_interval
    return start, stop, step


def outputs(fmu: Path) -> dict[str, str]:
    """Output name → base type, in modelDescription order."""
    md = read_model_description(str(fmu))
    return {v.name: v.type for v in md.modelVariables if v.causality == "output"}


def single_plan(model: str, fmu: Path) -> dict:
    start, stop, step = default_experiment(fmu)
    plan = base_plan(f"ref_{model}", [("m", fmu)], stop=stop, step=step)
    plan["simulation"]["start"] = start
    return plan


def run_dipc(dipc, plan: dict, out: Path, encoding: str = "ros1"):
    exp = write_plan(out.parent / f"{plan['name']}.json", plan)
    proc = dipc.call("run", exp, "--out", out, "--mcap-encoding", encoding, check=False)
    mcap, metrics = run_files(out, plan, "main")
    return proc, read_run(mcap), json.loads(metrics.read_text())


@pytest.mark.parametrize("model", MODELS)
def test_reference_fmu_matches_fmpy_exactly_at_every_point(model, reference_fmus, dipc, tmp_path):
    fmu = reference_fmus[model]
    plan = single_plan(model, fmu)
    start, stop, step = default_experiment(fmu)
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, f"dipc run failed:\n{proc.stdout}\n{proc.stderr}"
    series = log.fmu["m"]
    outs = outputs(fmu)
    assert set(series.columns) == set(outs), "every output (String too) is logged"

    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=start, stop_time=stop,
                       output_interval=step)
    assert len(series.t) == len(res), f"{len(series.t)} points in dipc, {len(res)} in fmpy"
    np.testing.assert_array_equal(series.t, res["time"], err_msg="communication points")
    numeric = [n for n, ty in outs.items() if ty != "String"]
    assert numeric, "fmpy records the numeric outputs"
    for name in numeric:
        np.testing.assert_array_equal(series[name], res[name].astype(float),
                                      err_msg=f"{model}.{name}: dipc vs fmpy simulate_fmu")

    strings = [n for n, ty in outs.items() if ty == "String"]
    if strings:
        ref_res = PlanMaster(plan).run_all()
        for name in strings:
            expect = list(ref_res.values[("m", name)])
            assert list(series[name]) == expect, f"{model}.{name}: dipc vs fmpy FMU2Slave"

    status = metrics["runs"][0]["status"]
    if model == "Stair":
        # fmi2Discard + fmi2Terminated in the step that reaches t = 9 s: the run ends there.
        assert status == "terminated", metrics["runs"][0]
        assert series.t[-1] == pytest.approx(9.0, abs=1e-9)
        assert series.t[-1] < stop
        assert metrics["success"] is True
        assert any(m["name"] == "dipc" and "run terminated" in m["message"] for m in log.log)
    else:
        assert status == "ok", metrics["runs"][0]
        assert series.t[-1] == pytest.approx(stop, abs=1e-9)


def test_feedthrough_string_output_is_in_the_mcap_in_both_encodings(reference_fmus, dipc, tmp_path):
    fmu = reference_fmus["Feedthrough"]
    md = read_model_description(str(fmu))
    start_of = {v.name: v.start for v in md.modelVariables}
    plan = single_plan("Feedthrough", fmu)
    plan["parameters"] = [{"target": ref("m", "String_input"), "value": {"string": "grüße, 世界"}}]
    got = {}
    for encoding in ["ros1", "json"]:
        proc, log, _ = run_dipc(dipc, plan, tmp_path / encoding, encoding)
        assert proc.returncode == 0, proc.stderr
        got[encoding] = list(log.fmu["m"]["String_output"])
    assert got["ros1"] == got["json"]
    assert set(got["ros1"]) == {"grüße, 世界"}, f"start was {start_of.get('String_input')!r}"
    assert len(got["ros1"]) == 501


def test_feedthrough_every_output_type_decodes_the_same_with_mcap_ros1_support(reference_fmus,
                                                                             dipc, tmp_path):
    """The ROS 1 channel with int32, bool and string fields, read by the genpy-based decoder of
    mcap-ros1-support, gives what tests/mcap_log.py gives."""
    from mcap.reader import make_reader
    from mcap_ros1.decoder import DecoderFactory

    fmu = reference_fmus["Feedthrough"]
    plan = single_plan("Feedthrough", fmu)
    plan["parameters"] = [{"target": ref("m", "String_input"), "value": {"string": "abc"}},
                          {"target": ref("m", "Int32_input"), "value": {"integer": -7}},
                          {"target": ref("m", "Boolean_input"), "value": {"boolean": True}}]
    proc, ours, _ = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    mcap, _ = run_files(tmp_path / "out", plan, "main")
    msgs = []
    with open(mcap, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, msg in reader.iter_decoded_messages(topics=["/fmu/m"]):
            msgs.append(msg)
    series = ours.fmu["m"]
    assert len(msgs) == len(series.t) == 501
    assert [m.String_output for m in msgs] == list(series["String_output"]) == ["abc"] * 501
    assert [m.Int32_output for m in msgs] == [-7] * 501
    assert [m.Boolean_output for m in msgs] == [True] * 501
    for name in ["Float64_continuous_output", "Int32_output", "Boolean_output",
                 "Enumeration_output"]:
        np.testing.assert_array_equal([float(getattr(m, name)) for m in msgs], series[name])


def connected_plan(fmus: dict[str, Path], pair: str) -> dict:
    """Stair.counter → Feedthrough.Int32_input, or VanDerPol.x0 → Feedthrough's Real input."""
    src = {"stair": "Stair", "vdp": "VanDerPol"}[pair]
    out_var, in_var = {"stair": ("counter", "Int32_input"),
                       "vdp": ("x0", "Float64_continuous_input")}[pair]
    start, stop, step = default_experiment(fmus[src])
    plan = base_plan(f"ref_{pair}_feedthrough", [("src", fmus[src]), ("ft", fmus["Feedthrough"])],
                     stop=stop, step=step)
    plan["simulation"]["start"] = start
    plan["connections"] = [{"from": ref("src", out_var), "to": ref("ft", in_var),
                            "gain": 1.0, "offset": 0.0}]
    return plan


@pytest.mark.parametrize("pair", ["stair", "vdp"])
@pytest.mark.parametrize("algorithm", ["gauss_seidel", "jacobi"])
def test_connected_reference_fmus_match_the_python_master(pair, algorithm, reference_fmus, dipc,
                                                          tmp_path):
    plan = connected_plan(reference_fmus, pair)
    plan["simulation"]["algorithm"] = algorithm
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    ref_res = PlanMaster(plan).run_all()
    assert metrics["runs"][0]["status"] == ("terminated" if pair == "stair" else "ok")
    for inst in ["src", "ft"]:
        series = log.fmu[inst]
        assert len(series.t) == len(ref_res.t), f"{inst}: points"
        np.testing.assert_array_equal(series.t, ref_res.t)
        for name, col in series.columns.items():
            expect = ref_res.values[(inst, name)]
            if col.dtype == object:
                assert list(col) == list(expect), f"{inst}.{name}"
            else:
                np.testing.assert_array_equal(col, expect.astype(float), err_msg=f"{inst}.{name}")
    # The connection carried something: the input's echo follows the source.
    out_var = "Int32_output" if pair == "stair" else "Float64_continuous_output"
    src_var = "counter" if pair == "stair" else "x0"
    echo, source = log.fmu["ft"][out_var], log.fmu["src"][src_var]
    assert np.ptp(source) > 0
    # Feedthrough passes its input on within the step: Gauss–Seidel gives it the source's value
    # at t_k+1, Jacobi the one at t_k (both: the initialization propagates t_0).
    assert echo[0] == source[0]
    if algorithm == "gauss_seidel":
        np.testing.assert_array_equal(echo, source)
    else:
        np.testing.assert_array_equal(echo[1:], source[:-1])


@pytest.mark.parametrize("algorithm", ["gauss_seidel", "jacobi"])
def test_typed_events_on_feedthrough_match_the_python_master(algorithm, reference_fmus, dipc,
                                                             tmp_path):
    """`at`/`every` events set Integer, Boolean, Enumeration and String inputs (and add to an
    Integer); the Real one is written as a plain number, as plans before typed events were."""
    fmu = reference_fmus["Feedthrough"]
    plan = base_plan("ref_typed_events", [("ft", fmu)], stop=1.0, step=0.1)
    plan["simulation"]["algorithm"] = algorithm
    at = lambda *ts: {"at": list(ts)}  # noqa: E731
    plan["events"] = [
        {"target": ref("ft", "Int32_input"), "action": "set", "value": {"integer": 7},
         "when": at(0.3)},
        {"target": ref("ft", "Int32_input"), "action": "add", "value": {"integer": -2},
         "when": {"every": {"first": 0.4, "period": 0.2}}},
        {"target": ref("ft", "Boolean_input"), "action": "set", "value": {"boolean": True},
         "when": at(0.2)},
        {"target": ref("ft", "Boolean_input"), "action": "set", "value": {"boolean": False},
         "when": at(0.7)},
        {"target": ref("ft", "String_input"), "action": "set", "value": {"string": "héllo"},
         "when": at(0.5)},
        {"target": ref("ft", "Enumeration_input"), "action": "set", "value": {"integer": 2},
         "when": at(0.0)},
        {"target": ref("ft", "Float64_continuous_input"), "action": "set", "value": 2.5,
         "when": at(0.3)},
    ]
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    ref_res = PlanMaster(plan).run_all()
    series = log.fmu["ft"]
    np.testing.assert_array_equal(series.t, ref_res.t)
    for name, col in series.columns.items():
        expect = ref_res.values[("ft", name)]
        if col.dtype == object:
            assert list(col) == list(expect), name
        else:
            np.testing.assert_array_equal(col, expect.astype(float), err_msg=name)
    # What the events did, as Feedthrough echoes an input at the end of the step from t_k.
    ints = [0, 0, 0, 0, 7, 5, 5, 3, 3, 1, 1]
    np.testing.assert_array_equal(series["Int32_output"], ints)
    np.testing.assert_array_equal(series["Boolean_output"], [0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0])
    assert list(series["String_output"]) == ["Set me!"] * 6 + ["héllo"] * 5
    np.testing.assert_array_equal(series["Enumeration_output"][1:], 2)
    np.testing.assert_array_equal(series["Float64_continuous_output"][4:], 2.5)
