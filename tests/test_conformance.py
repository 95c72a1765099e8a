"""Conformance: the project's own FMI 2.0 test FMUs run under `dipc` exactly as under fmpy.

The FMUs are ours, written in C from the FMI 2.0 standard (tests/conformance/: one FMI layer,
`fmi2_cosim.c`, and one small `model.c` + `modelDescription.xml` per model), built here with the
stock `cc` (tests/conformance/build_fmus.py). A build failure fails the suite; nothing is skipped.

Each model runs under `dipc` with its DefaultExperiment (no stepSize: fmpy's default output
interval (stop − start) / 500 for both; no DefaultExperiment: times chosen here), and every
output at every communication point must equal what fmpy's `simulate_fmu` (CoSimulation, same
step) records, exactly: both masters drive the same binary with the same arguments, so any
difference is a master's doing. fmpy's recorder leaves String outputs out; those are checked
against fmpy's `FMU2Slave` driven by the Python master of tests/ (`fmpy_master.PlanMaster`).
The failing model checks the three ways a step can end a run; connected pairs and typed events
are checked against the Python master.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi1 import FMICallException
from fmpy import extract
from fmpy.validation import validate_fmu
from mcap_log import read_run

from conftest import TESTS, base_plan, ref, write_plan
from fmpy_master import PlanMaster
from helpers import piecewise_input, run_files
from test_single_fmu import inputs_per_point

sys.path.insert(0, str(TESTS / "conformance"))
from build_fmus import MODELS, BuildError, build_all  # noqa: E402

# What each model exercises (docs/validation.md lists the same).
EXPECTED_MODELS = ["AllTypes", "BouncingBall", "Counter", "Failing", "OddNames",
                   "ResourceTable", "StiffDecay", "VanDerPol"]

# AllTypes has no DefaultExperiment: its times, start values of every type, and a sine on its
# continuous Real input (set at every communication point by both masters).
ALLTYPES_STOP, ALLTYPES_STEP = 1.0, 0.1
ALLTYPES_START = {"real_discrete_in": ("real", 0.25), "int_in": ("integer", -3),
                  "enum_in": ("integer", 2), "bool_in": ("boolean", True),
                  "string_in": ("string", "grüße, 世界")}
SINE = {"kind": "sine", "amplitude": 1.5, "freq_hz": 0.8, "phase": 0.3, "offset": -0.2}


@pytest.fixture(scope="session")
def conformance_fmus() -> dict[str, Path]:
    try:
        return build_all()
    except BuildError as e:
        pytest.fail(f"cannot build the conformance FMUs: {e}")


def test_the_set_is_the_documented_one(conformance_fmus):
    assert sorted(conformance_fmus) == EXPECTED_MODELS == sorted(MODELS)


@pytest.mark.parametrize("model", EXPECTED_MODELS)
def test_fmpy_validates_the_model_description(model, conformance_fmus):
    assert validate_fmu(str(conformance_fmus[model])) == []


@pytest.mark.parametrize("model", EXPECTED_MODELS)
def test_dipc_validate_accepts_it(model, conformance_fmus, dipc):
    proc = dipc.call("validate", conformance_fmus[model])
    assert "valid" in proc.stdout, proc.stdout


def experiment(fmu: Path) -> tuple[float, float, float]:
    de = read_model_description(str(fmu)).defaultExperiment
    if de is None:
        return 0.0, ALLTYPES_STOP, ALLTYPES_STEP
    start = float(de.startTime or 0.0)
    stop = float(de.stopTime)
    step = float(de.stepSize) if de.stepSize else (stop - start) / 500  # fmpy's auto_interval
    return start, stop, step


def outputs(fmu: Path) -> dict[str, str]:
    """Output name → base type, in modelDescription order."""
    md = read_model_description(str(fmu))
    return {v.name: v.type for v in md.modelVariables if v.causality == "output"}


def typed(kind: str, value) -> dict:
    return {kind: value}


def single_plan(model: str, fmu: Path, start_values: dict | None = None) -> dict:
    """The plan `dipc` runs: the model's experiment, `start_values` name → (kind, value)."""
    start, stop, step = experiment(fmu)
    plan = base_plan(f"conf_{model}", [("m", fmu)], stop=stop, step=step)
    plan["simulation"]["start"] = start
    values = dict(start_values or {})
    if model == "AllTypes":
        values = {**ALLTYPES_START, **values}
        plan["stimuli"] = [{"target": ref("m", "real_continuous_in"), "mode": "set",
                            "signal": SINE}]
    plan["parameters"] = [{"target": ref("m", n), "value": typed(k, v)}
                          for n, (k, v) in values.items()]
    return plan


def fmpy_run(model: str, fmu: Path, plan: dict, **kw):
    """fmpy's simulate_fmu with the plan's times, start values and (AllTypes) input."""
    sim = plan["simulation"]
    start_values = {p["target"]["variable"]: next(iter(p["value"].values()))
                    for p in plan["parameters"]}
    extra = {}
    if plan["stimuli"]:
        names = [s["target"]["variable"] for s in plan["stimuli"]]
        t, cols = inputs_per_point(plan, "m", names)
        extra["input"] = piecewise_input(t, cols)
    return simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=sim["start"],
                        stop_time=sim["stop"], output_interval=sim["step"],
                        start_values=start_values, **extra, **kw)


def run_dipc(dipc, plan: dict, out: Path, encoding: str = "ros1"):
    exp = write_plan(out.parent / f"{plan['name']}_{out.name}.json", plan)
    proc = dipc.call("run", exp, "--out", out, "--mcap-encoding", encoding, check=False)
    mcap, metrics = run_files(out, plan, "main")
    assert mcap.exists(), f"no MCAP in {out}:\n{proc.stderr}"
    assert metrics is not None, f"no metrics JSON in {out}:\n{proc.stderr}"
    return proc, read_run(mcap), json.loads(metrics.read_text())


def assert_same_numeric_outputs(series, res, names, what: str):
    """Every point and every numeric output identical, time included."""
    assert len(series.t) == len(res), f"{what}: {len(series.t)} points in dipc, {len(res)} in fmpy"
    np.testing.assert_array_equal(series.t, res["time"], err_msg=f"{what}: communication points")
    assert names, f"{what}: no numeric output to compare"
    for name in names:
        np.testing.assert_array_equal(series[name], res[name].astype(float),
                                      err_msg=f"{what}.{name}: dipc vs fmpy simulate_fmu")


@pytest.mark.parametrize("model", EXPECTED_MODELS)
def test_conformance_fmu_matches_fmpy_exactly_at_every_point(model, conformance_fmus, dipc,
                                                            tmp_path):
    fmu = conformance_fmus[model]
    plan = single_plan(model, fmu)
    start, stop, step = experiment(fmu)
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, f"dipc run failed:\n{proc.stdout}\n{proc.stderr}"
    series = log.fmu["m"]
    outs = outputs(fmu)
    assert set(series.columns) == set(outs), "every output (String too) is logged"

    res = fmpy_run(model, fmu, plan)
    numeric = [n for n, ty in outs.items() if ty != "String"]
    assert_same_numeric_outputs(series, res, numeric, model)
    # Not a run of constants: something moved (the table, the ball, the counter, ...).
    assert any(np.ptp(series[n].astype(float)) > 0 for n in numeric), f"{model}: nothing moved"

    strings = [n for n, ty in outs.items() if ty == "String"]
    if strings:
        ref_res = PlanMaster(plan).run_all()
        for name in strings:
            assert list(series[name]) == list(ref_res.values[("m", name)]), f"{model}.{name}"

    status = metrics["runs"][0]["status"]
    if model == "Failing":
        # Mode 1 (the default): fmi2Discard + fmi2Terminated in the step that reaches
        # fail_time = 0.5 s; fmpy ends there, and `dipc` ends there too, cleanly.
        assert status == "terminated", metrics["runs"][0]
        assert series.t[-1] == pytest.approx(0.5, abs=1e-9) and series.t[-1] < stop
        assert metrics["success"] is True
        assert any(m["name"] == "dipc" and "run terminated" in m["message"] for m in log.log)
    else:
        assert status == "ok", metrics["runs"][0]
        assert series.t[-1] == pytest.approx(stop, abs=1e-9)


def test_a_one_ulp_difference_is_caught(conformance_fmus, dipc, tmp_path):
    """The comparison above is exact: mu one ulp above fmpy's makes it fail."""
    fmu = conformance_fmus["VanDerPol"]
    theirs = single_plan("VanDerPol", fmu)
    ours = single_plan("VanDerPol", fmu, {"mu": ("real", math.nextafter(1.0, 2.0))})
    proc, log, _ = run_dipc(dipc, ours, tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    res = fmpy_run("VanDerPol", fmu, theirs)
    with pytest.raises(AssertionError, match="dipc vs fmpy"):
        assert_same_numeric_outputs(log.fmu["m"], res, ["x0", "x1"], "VanDerPol")


class _Recording:
    """fmpy's step_finished callback: keeps the recorder, so that the points fmpy recorded
    before an exception can be read; with `stop_on_retry`, ends fmpy's run when a step did not
    advance the time (after fmi2Discard without fmi2Terminated fmpy would retry it forever)."""

    def __init__(self, stop_on_retry: bool):
        self.recorder = None
        self.last = None
        self.stop_on_retry = stop_on_retry
        self.retried = False

    def __call__(self, time, recorder):
        self.recorder = recorder
        if self.stop_on_retry and time == self.last:
            self.retried = True
            return False
        self.last = time
        return True


@pytest.mark.parametrize("mode,fmi_status", [(2, "fmi2Discard"), (3, "fmi2Error")])
def test_a_step_that_fails_ends_the_run_with_the_points_fmpy_has(mode, fmi_status,
                                                                 conformance_fmus, dipc,
                                                                 tmp_path):
    fmu = conformance_fmus["Failing"]
    plan = single_plan("Failing", fmu, {"mode": ("integer", mode)})
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 1, f"a failed step fails the run:\n{proc.stderr}"
    run = metrics["runs"][0]
    assert run["status"] == "failed", run
    assert metrics["success"] is False
    text = proc.stderr + json.dumps(run) + json.dumps(log.log)
    assert fmi_status in text and "fmi2DoStep" in text, text
    # The FMU's own message reaches the user.
    assert "would reach fail_time" in text, text
    if mode == 2:
        assert "fmi2Terminated" in text, text

    recording = _Recording(stop_on_retry=mode == 2)
    if mode == 3:
        with pytest.raises(FMICallException):
            fmpy_run("Failing", fmu, plan, step_finished=recording)
    else:
        fmpy_run("Failing", fmu, plan, step_finished=recording)
        assert recording.retried, "fmpy retried the discarded step"
    res = recording.recorder.result()
    if mode == 2:
        # fmpy samples again after the discarded step, at the time it did not leave: one row
        # repeated, which is no point of the trajectory.
        assert res["time"][-1] == res["time"][-2], res
        res = res[:-1]
    series = log.fmu["m"]
    # Points 0 .. 0.4 s: the step from 0.4 s is the one that reaches fail_time = 0.5 s.
    assert len(series.t) == 5, series.t
    assert_same_numeric_outputs(series, res, ["y", "steps"], f"Failing mode {mode}")


def test_feedthrough_string_output_is_in_the_mcap_in_both_encodings(conformance_fmus, dipc,
                                                                    tmp_path):
    fmu = conformance_fmus["AllTypes"]
    plan = single_plan("AllTypes", fmu, {"string_in": ("string", "ünïcode, 世界")})
    got = {}
    for encoding in ["ros1", "json"]:
        proc, log, _ = run_dipc(dipc, plan, tmp_path / encoding, encoding)
        assert proc.returncode == 0, proc.stderr
        got[encoding] = list(log.fmu["m"]["string_out"])
    assert got["ros1"] == got["json"] == ["ünïcode, 世界"] * 11


def test_every_output_type_decodes_the_same_with_mcap_ros1_support(conformance_fmus, dipc,
                                                                   tmp_path):
    """The ROS 1 channel with int32, bool and string fields, read by the genpy-based decoder of
    mcap-ros1-support, gives what tests/mcap_log.py gives."""
    from mcap.reader import make_reader
    from mcap_ros1.decoder import DecoderFactory

    fmu = conformance_fmus["AllTypes"]
    plan = single_plan("AllTypes", fmu, {"string_in": ("string", "abc"),
                                         "int_in": ("integer", -7),
                                         "bool_in": ("boolean", True),
                                         "enum_in": ("integer", 3)})
    proc, ours, _ = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    mcap, _ = run_files(tmp_path / "out", plan, "main")
    msgs = []
    with open(mcap, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, _channel, _message, msg in reader.iter_decoded_messages(topics=["/fmu/m"]):
            msgs.append(msg)
    series = ours.fmu["m"]
    assert len(msgs) == len(series.t) == 11
    assert [m.string_out for m in msgs] == list(series["string_out"]) == ["abc"] * 11
    assert [m.int_out for m in msgs] == [-7] * 11
    assert [m.bool_out for m in msgs] == [True] * 11
    assert [m.enum_out for m in msgs] == [3] * 11
    for name in ["real_continuous_out", "real_discrete_out", "int_out", "bool_out", "enum_out"]:
        np.testing.assert_array_equal([float(getattr(m, name)) for m in msgs], series[name])


CONNECTED = {
    # source model, its output, AllTypes' input, the run's status
    "counter": ("Counter", "count", "int_in", "ok"),
    "vdp": ("VanDerPol", "x0", "real_continuous_in", "ok"),
    "failing": ("Failing", "steps", "int_in", "terminated"),
}


def connected_plan(fmus: dict[str, Path], pair: str) -> dict:
    src, out_var, in_var, _ = CONNECTED[pair]
    start, stop, step = experiment(fmus[src])
    plan = base_plan(f"conf_{pair}_alltypes", [("src", fmus[src]), ("ft", fmus["AllTypes"])],
                     stop=stop, step=step)
    plan["simulation"]["start"] = start
    plan["connections"] = [{"from": ref("src", out_var), "to": ref("ft", in_var),
                            "gain": 1.0, "offset": 0.0}]
    return plan


def assert_equal_to_python_master(log, ref_res, instances):
    for inst in instances:
        series = log.fmu[inst]
        assert len(series.t) == len(ref_res.t), f"{inst}: points"
        np.testing.assert_array_equal(series.t, ref_res.t)
        for name, col in series.columns.items():
            expect = ref_res.values[(inst, name)]
            if col.dtype == object:
                assert list(col) == list(expect), f"{inst}.{name}"
            else:
                np.testing.assert_array_equal(col, expect.astype(float), err_msg=f"{inst}.{name}")


@pytest.mark.parametrize("pair", list(CONNECTED))
@pytest.mark.parametrize("algorithm", ["gauss_seidel", "jacobi"])
def test_connected_conformance_fmus_match_the_python_master(pair, algorithm, conformance_fmus,
                                                            dipc, tmp_path):
    plan = connected_plan(conformance_fmus, pair)
    plan["simulation"]["algorithm"] = algorithm
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    ref_res = PlanMaster(plan).run_all()
    assert metrics["runs"][0]["status"] == CONNECTED[pair][3]
    assert_equal_to_python_master(log, ref_res, ["src", "ft"])
    # The connection carried something: the input's echo follows the source.
    _, src_var, in_var, _ = CONNECTED[pair]
    out_var = in_var.replace("_in", "_out")
    echo, source = log.fmu["ft"][out_var], log.fmu["src"][src_var]
    assert np.ptp(source) > 0
    # AllTypes passes its input on at once: Gauss–Seidel gives it the source's value at t_k+1,
    # Jacobi the one at t_k (both: the initialization propagates t_0).
    assert echo[0] == source[0]
    if algorithm == "gauss_seidel":
        np.testing.assert_array_equal(echo, source)
    else:
        np.testing.assert_array_equal(echo[1:], source[:-1])


@pytest.mark.parametrize("algorithm", ["gauss_seidel", "jacobi"])
def test_typed_events_on_alltypes_match_the_python_master(algorithm, conformance_fmus, dipc,
                                                          tmp_path):
    """`at`/`every` events set Integer, Boolean, Enumeration and String inputs (and add to an
    Integer); the Real one is written as a plain number, as plans before typed events were."""
    fmu = conformance_fmus["AllTypes"]
    plan = base_plan("conf_typed_events", [("ft", fmu)], stop=1.0, step=0.1)
    plan["simulation"]["algorithm"] = algorithm
    at = lambda *ts: {"at": list(ts)}  # noqa: E731
    plan["events"] = [
        {"target": ref("ft", "int_in"), "action": "set", "value": {"integer": 7},
         "when": at(0.3)},
        {"target": ref("ft", "int_in"), "action": "add", "value": {"integer": -2},
         "when": {"every": {"first": 0.4, "period": 0.2}}},
        {"target": ref("ft", "bool_in"), "action": "set", "value": {"boolean": True},
         "when": at(0.2)},
        {"target": ref("ft", "bool_in"), "action": "set", "value": {"boolean": False},
         "when": at(0.7)},
        {"target": ref("ft", "string_in"), "action": "set", "value": {"string": "héllo"},
         "when": at(0.5)},
        {"target": ref("ft", "enum_in"), "action": "set", "value": {"integer": 2},
         "when": at(0.0)},
        {"target": ref("ft", "real_discrete_in"), "action": "set", "value": 2.5,
         "when": at(0.3)},
    ]
    proc, log, metrics = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    assert_equal_to_python_master(log, PlanMaster(plan).run_all(), ["ft"])
    series = log.fmu["ft"]
    # What the events did, as AllTypes echoes an input at the end of the step from t_k.
    np.testing.assert_array_equal(series["int_out"], [0, 0, 0, 0, 7, 5, 5, 3, 3, 1, 1])
    np.testing.assert_array_equal(series["bool_out"], [0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0])
    assert list(series["string_out"]) == ["initial text"] * 6 + ["héllo"] * 5
    np.testing.assert_array_equal(series["enum_out"][1:], 2)
    np.testing.assert_array_equal(series["real_discrete_out"][:4], 0.0)
    np.testing.assert_array_equal(series["real_discrete_out"][4:], 2.5)


# --- the FMUs keep the promises of their modelDescription (driven by fmpy alone) ------------

def _slave(fmu: Path, tmp_path: Path) -> FMU2Slave:
    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="probe")
    slave.instantiate()
    return slave


def _initialized(fmu: Path, tmp_path: Path) -> FMU2Slave:
    slave = _slave(fmu, tmp_path)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave


def test_a_fixed_step_fmu_refuses_another_step_size(conformance_fmus, tmp_path):
    slave = _initialized(conformance_fmus["Counter"], tmp_path)
    slave.doStep(0.0, 0.1)
    slave.doStep(0.1, 0.1)
    with pytest.raises(FMICallException):
        slave.doStep(0.2, 0.05)
    slave.freeInstance()


def test_fmu_states_are_refused_where_not_declared_and_restore_where_declared(conformance_fmus,
                                                                              tmp_path):
    vdp = _initialized(conformance_fmus["VanDerPol"], tmp_path / "vdp")
    with pytest.raises(FMICallException):
        vdp.getFMUState()
    vdp.freeInstance()
    ball = _initialized(conformance_fmus["BouncingBall"], tmp_path / "ball")
    for k in range(30):
        ball.doStep(k * 0.01, 0.01)
    saved = ball.getFMUState()
    h_saved = ball.getReal([0])[0]
    for k in range(30, 80):
        ball.doStep(k * 0.01, 0.01)
    assert ball.getReal([0])[0] != h_saved
    ball.setFMUState(saved)
    assert ball.getReal([0])[0] == h_saved
    ball.doStep(0.30, 0.01)  # goes on from the restored time
    ball.freeFMUState(saved)
    ball.freeInstance()


def test_calls_out_of_sequence_and_bad_values_are_refused(conformance_fmus, tmp_path):
    slave = _slave(conformance_fmus["AllTypes"], tmp_path)
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 0.1)  # before initialization
    with pytest.raises(FMICallException):
        slave.setReal([2], [1.0])  # an output
    with pytest.raises(FMICallException):
        slave.getReal([99])  # no such value reference (and not readable yet)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        slave.setReal([0], [float("nan")])
    slave.exitInitializationMode()
    with pytest.raises(FMICallException):
        slave.doStep(0.0, -0.1)
    with pytest.raises(FMICallException):
        slave.doStep(0.5, 0.1)  # not where the last step ended
    slave.doStep(0.0, 0.1)
    slave.terminate()
    slave.freeInstance()


def test_the_plans_tolerance_reaches_fmi2setupexperiment(conformance_fmus, dipc, tmp_path):
    fmu = conformance_fmus["StiffDecay"]
    plan = single_plan("StiffDecay", fmu)
    plan["simulation"]["tolerance"] = 1e-7
    proc, log, _ = run_dipc(dipc, plan, tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    series = log.fmu["m"]
    np.testing.assert_array_equal(series["tolerance"], 1e-7)
    res = fmpy_run("StiffDecay", fmu, plan, relative_tolerance=1e-7)
    assert_same_numeric_outputs(series, res, ["x1", "x2", "tolerance"], "StiffDecay, tolerance")
    # Without one, the FMU is told none is defined (it then shows 0).
    del plan["simulation"]["tolerance"]
    proc, log, _ = run_dipc(dipc, plan, tmp_path / "none")
    np.testing.assert_array_equal(log.fmu["m"]["tolerance"], 0.0)


@pytest.mark.parametrize("stop,step", [(1.02, 0.1), (0.05, 0.1)])
def test_an_event_at_a_stop_between_steps_is_on_the_last_point(stop, step, conformance_fmus,
                                                                 dipc, tmp_path):
    """Review: with a final step shorter than half a step (or a run shorter than one step) an
    event at the stop time was refused as off the grid, by `dipc check` and the runner."""
    script = tmp_path / "s.dipc"
    script.write_text(f'fmu m = "{conformance_fmus["AllTypes"]}"\n'
                      f"simulate to {stop} s step {step} s\n"
                      f"at {stop} s: m.int_in = 3\nat 0 s: m.int_in = 2\nlog m.int_out\n")
    dipc.call("check", script)
    dipc.call("run", script, "--out", tmp_path / "out")
    series = read_run(next((tmp_path / "out").rglob("*.mcap"))).fmu["m"]
    assert series.t[-1] == stop
    np.testing.assert_array_equal(series["int_out"], 2)  # an event at the stop has no step after
