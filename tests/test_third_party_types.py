"""A third-party FMU with Integer, Boolean and String variables runs in `dipc` as in fmpy, exactly.

The FMU (`pyfmu_types.py`, built here with pythonfmu) has Integer, Boolean and String inputs,
parameters and outputs. A plan sets its parameters and the held values of its inputs, drives them
with typed `set`/`add` events (one due at t_0, during initialization) and the Real input with a
ramp. Every output at every logged point must equal, bit for bit:

- fmpy's `simulate_fmu` (CoSimulation, same step) for the non-String outputs: fmpy's recorder
  leaves String outputs out, and its input table cannot carry a String, so it holds `word` at its
  first value (no non-String output depends on it);
- `fmpy_master.PlanMaster`, which reads every output type, Strings included, for every run of the
  plan (one with typed overrides);
- the closed form of the model (docstring of pyfmu_types.py), from the inputs worked out here.

As for the Gain FMU (test_third_party.py), `dipc` gets libpython through LD_PRELOAD.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy_master import PlanMaster, event_points
from mcap_log import read_run

from conftest import base_plan, build_pythonfmu, preload_env, ref, write_plan
from helpers import piecewise_input, run_files

NUMERIC = ["steps", "total", "flag_out", "y"]
STRINGS = ["echo", "status"]
SUFFIX = "/dipc ✓"  # multi-byte UTF-8 in a parameter, an input and the outputs


@pytest.fixture(scope="session")
def types_fmu(tmp_path_factory) -> Path:
    return build_pythonfmu(tmp_path_factory, "pyfmu_types.py", "Types")


def types_plan(fmu: Path) -> dict:
    plan = base_plan("third_party_types", [("ty", fmu)], stop=2.0, step=0.1)
    at = lambda *ts: {"at": list(ts)}  # noqa: E731
    plan["parameters"] = [
        {"target": ref("ty", "offset"), "value": {"integer": 3}},
        {"target": ref("ty", "negate"), "value": {"boolean": True}},
        {"target": ref("ty", "suffix"), "value": {"string": SUFFIX}},
        # held values of inputs, before any event
        {"target": ref("ty", "n"), "value": {"integer": -7}},
        {"target": ref("ty", "word"), "value": {"string": "héllo"}},
    ]
    plan["events"] = [
        {"target": ref("ty", "n"), "action": "set", "value": {"integer": 5}, "when": at(0.3)},
        {"target": ref("ty", "n"), "action": "add", "value": {"integer": -2},
         "when": {"every": {"first": 0.5, "period": 0.4}}},
        # `flag` keeps its start (false) until this event of t_0, applied during initialization
        {"target": ref("ty", "flag"), "action": "set", "value": {"boolean": True}, "when": at(0.0)},
        {"target": ref("ty", "flag"), "action": "set", "value": {"boolean": False},
         "when": at(0.4)},
        {"target": ref("ty", "flag"), "action": "set", "value": {"boolean": True},
         "when": at(1.1)},
        {"target": ref("ty", "word"), "action": "set", "value": {"string": ""}, "when": at(0.6)},
        {"target": ref("ty", "word"), "action": "set", "value": {"string": "wörld"},
         "when": at(1.2)},
    ]
    plan["stimuli"] = [{"target": ref("ty", "x"), "mode": "set",
                        "signal": {"kind": "ramp", "start": 0.2, "slope": 1.5}}]
    plan["runs"].append({"name": "other", "seed_offset": 0, "labels": {}, "overrides": [
        {"target": ref("ty", "offset"), "value": {"integer": -4}},
        {"target": ref("ty", "suffix"), "value": {"string": ""}},
        {"target": ref("ty", "n"), "value": {"integer": 100}},
    ]})
    return plan


def assigned(plan: dict, run: str) -> dict:
    """Variable → its last assigned value (parameters, then the run's overrides), untagged."""
    overrides = next(r for r in plan["runs"] if r["name"] == run)["overrides"]
    return {a["target"]["variable"]: next(iter(a["value"].values()))
            for a in plan["parameters"] + overrides}


def held_inputs(plan: dict, run: str, name: str, start) -> list:
    """u_k of an event-driven input for k = 0..n (the n-th repeats the last applied value): its
    last assignment, else `start`, then each event due at k, in plan order."""
    sim = plan["simulation"]
    n = round((sim["stop"] - sim["start"]) / sim["step"])
    held = assigned(plan, run).get(name, start)
    due: dict[int, list] = {}
    for e in (e for e in plan["events"] if e["target"] == ref("ty", name)):
        for k in event_points(e, sim["start"], sim["step"], n):
            due.setdefault(k, []).append(e)
    vals = []
    for k in range(n):
        for e in due.get(k, []):
            (v,) = e["value"].values()
            held = v if e["action"] == "set" else held + v
        vals.append(held)
    return vals + vals[-1:]


def closed_form(plan: dict, run: str) -> tuple[np.ndarray, dict, dict]:
    """(t, inputs u_k, outputs at every point) of the model as its docstring defines it."""
    sim = plan["simulation"]
    n = round((sim["stop"] - sim["start"]) / sim["step"])
    t = sim["start"] + np.arange(n + 1) * sim["step"]  # t_k = start + k*h, as the master does
    values = assigned(plan, run)
    offset, negate, suffix = values["offset"], values["negate"], values["suffix"]
    u = {"n": held_inputs(plan, run, "n", 0), "flag": held_inputs(plan, run, "flag", False),
         "word": held_inputs(plan, run, "word", "start"),
         "x": [0.0 if tk <= 0.2 else 1.5 * (tk - 0.2) for tk in t]}
    u["x"][n] = u["x"][n - 1]  # nothing is applied at t_n
    out = {name: [] for name in NUMERIC + STRINGS}
    total = 0
    for j in range(n + 1):
        k = max(j - 1, 0)  # row j shows the step from t_{j-1}; row 0, the inputs of t_0
        if j > 0:
            total += u["n"][k] + offset
        flag_out = u["flag"][k] != negate
        out["steps"].append(j)
        out["total"].append(total)
        out["flag_out"].append(float(flag_out))
        out["echo"].append(u["word"][k] + suffix)
        out["status"].append(f"{j}:{total}:{'T' if flag_out else 'F'}")
        out["y"].append(u["x"][k] * (u["n"][k] + offset) if u["flag"][k] else -u["x"][k])
    return t, u, out


@pytest.fixture(scope="module")
def typed_runs(types_fmu, dipc, tmp_path_factory):
    """The plan and, per MCAP encoding, the `RunLog` of each of its runs: one `dipc run` each."""
    d = tmp_path_factory.mktemp("types_runs")
    plan = types_plan(types_fmu)
    logs = {}
    for enc in ["ros1", "json"]:
        out = d / enc
        dipc.call("run", write_plan(d / f"{enc}.json", plan), "--out", out,
                  "--mcap-encoding", enc, env=preload_env())
        logs[enc] = {r["name"]: read_run(run_files(out, plan, r["name"])[0]) for r in plan["runs"]}
    return plan, logs


def assert_bits_equal(ours, theirs, what: str):
    """Equal as IEEE-754 bit patterns: stricter than ==, which takes -0.0 for 0.0 (`y` = -x is
    -0.0 while x = 0)."""
    ours, theirs = np.asarray(ours, dtype=np.float64), np.asarray(theirs, dtype=np.float64)
    assert ours.shape == theirs.shape, f"{what}: {ours.shape} vs {theirs.shape}"
    np.testing.assert_array_equal(ours.view(np.int64), theirs.view(np.int64),
                                  err_msg=f"{what}: {ours} vs {theirs}")


def assert_same_outputs(series, expect: dict, what: str):
    for name in NUMERIC:
        assert_bits_equal(series[name], expect[name], f"{what}: {name}")
    for name in STRINGS:
        assert list(series[name]) == list(expect[name]), f"{what}: {name}"


def test_typed_pythonfmu_fmu_matches_fmpy_and_its_closed_form(typed_runs):
    plan, logs = typed_runs
    series = logs["ros1"]["main"].fmu["ty"]
    assert set(series.columns) == set(NUMERIC + STRINGS), "every output (Strings too) is logged"
    t, u, expect = closed_form(plan, "main")
    np.testing.assert_array_equal(series.t, t)
    assert_same_outputs(series, expect, "dipc vs the closed form")

    inputs = piecewise_input(t, {name: np.asarray(u[name], dtype=float)
                                 for name in ["n", "flag", "x"]})
    res = simulate_fmu(str(plan["instances"][0]["fmu"]), fmi_type="CoSimulation",
                       start_time=0.0, stop_time=2.0, output_interval=0.1, input=inputs,
                       start_values={"offset": 3, "negate": True, "suffix": SUFFIX,
                                     "word": u["word"][0]},
                       output=NUMERIC)
    np.testing.assert_array_equal(series.t, res["time"], err_msg="communication points")
    for name in NUMERIC:
        assert_bits_equal(series[name], res[name], f"fmpy vs dipc: {name}")


@pytest.mark.parametrize("run", ["main", "other"])
def test_typed_pythonfmu_fmu_matches_the_python_master(typed_runs, run):
    plan, logs = typed_runs
    ref_res = PlanMaster(plan, run).run_all()
    for enc, runs in logs.items():
        series = runs[run].fmu["ty"]
        np.testing.assert_array_equal(series.t, ref_res.t)
        assert set(series.columns) == set(NUMERIC + STRINGS)
        assert_same_outputs(series, {name: ref_res.values[("ty", name)]
                                     for name in NUMERIC + STRINGS},
                            f"{run}, {enc}: PlanMaster vs dipc")
        assert_same_outputs(series, closed_form(plan, run)[2], f"{run}, {enc}: closed form")


def test_typed_outputs_change_during_the_run(typed_runs):
    """The comparisons above are not vacuous: every typed output takes several values, the
    String ones pass through the empty string and non-ASCII text, Booleans both values."""
    series = typed_runs[1]["ros1"]["main"].fmu["ty"]
    echo = list(series["echo"])
    assert echo[0] == "héllo" + SUFFIX and SUFFIX in echo and echo[-1] == "wörld" + SUFFIX
    assert len(set(series["status"])) == len(series.t), "status changes at every point"
    assert set(series["flag_out"]) == {0.0, 1.0}
    # flag is set true by the event at t_0: row 0 already shows NOT flag = false
    assert series["flag_out"][0] == 0.0
    np.testing.assert_array_equal(series["steps"], np.arange(len(series.t)))
    assert len(set(series["total"])) > 10 and min(series["total"]) < 0 < max(series["total"])
    assert len(set(series["y"])) > 10
    other = typed_runs[1]["ros1"]["other"].fmu["ty"]
    assert list(other["echo"][:3]) == ["héllo"] * 3, "the run's override of suffix"
    assert not np.array_equal(other["total"], series["total"])


@pytest.mark.parametrize("where", ["event", "held"])
def test_a_string_longer_than_the_masters_buffer_is_refused_not_cut(where, types_fmu, dipc,
                                                                     tmp_path):
    """An event-driven String input lives in a buffer of 4096 bytes (the loop does not
    allocate): a longer value known before the run is refused with the reason, instead of
    reaching the FMU cut (as it did)."""
    plan = types_plan(types_fmu)
    long = "é" * 3000  # 6000 bytes
    if where == "event":
        plan["events"][-1]["value"] = {"string": long}
    else:
        plan["parameters"] = [p for p in plan["parameters"] if p["target"] != ref("ty", "word")]
        plan["parameters"].append({"target": ref("ty", "word"), "value": {"string": long}})
    proc = dipc.call("run", write_plan(tmp_path / "p.json", plan), "--out", tmp_path / "out",
                     check=False, env=preload_env())
    assert proc.returncode == 2, proc.stderr
    assert "ty.word" in proc.stderr and "6000 bytes" in proc.stderr, proc.stderr
    assert "4096" in proc.stderr, proc.stderr
