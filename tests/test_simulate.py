"""`dipc simulate FMU` equals fmpy's `simulate_fmu` given the same options, bit for bit.

The FMUs are the project's conformance set (tests/conformance/, test_conformance.py builds
them). `dipc simulate` writes a Cross-Check `_out.csv` (time and the variables' own names, Reals
as the shortest decimal that reads back to the same double), which is read back here and
compared with fmpy's result at every point: the defaults, a stop time that is not a whole number
of steps (a shorter final step), start values, a tolerance, every variable including `der(x)`,
and an input file of Real, Integer, Enumeration and Boolean columns with a jump. Each failure
of the issue that `dipc` could not run is reproduced with one of these FMUs and now runs.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import TESTS

sys.path.insert(0, str(TESTS / "conformance"))
from build_fmus import BuildError, build_all  # noqa: E402


@pytest.fixture(scope="module")
def fmus() -> dict[str, Path]:
    try:
        return build_all()
    except BuildError as e:
        pytest.fail(f"cannot build the conformance FMUs: {e}")


def simulate(dipc, fmu: Path, out: Path, *options, check=True):
    """`dipc simulate FMU --output-file OUT options…`; returns the process and the CSV rows."""
    proc = dipc.call("simulate", fmu, "--output-file", out, *options, check=False)
    if check:
        assert proc.returncode == 0, f"dipc simulate failed:\n{proc.stdout}\n{proc.stderr}"
    return proc, (read_out(out) if proc.returncode == 0 else None)


def read_out(path: Path) -> dict[str, list[str]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: [r[j] for r in rows[1:]] for j, name in enumerate(rows[0])}


def assert_equal_to_fmpy(table: dict[str, list[str]], res, names: list[str], what: str):
    """Every named column equal to fmpy's, bit for bit (a Real's text reads back exactly)."""
    assert len(table["time"]) == len(res), f"{what}: {len(table['time'])} rows, fmpy {len(res)}"
    np.testing.assert_array_equal(np.array(table["time"], float), res["time"],
                                  err_msg=f"{what}: time")
    assert names, what
    for name in names:
        ours = np.array(table[name], float)
        theirs = res[name].astype(float)
        np.testing.assert_array_equal(ours.view(np.int64), theirs.view(np.int64),
                                      err_msg=f"{what}.{name}: dipc simulate vs fmpy")


def outputs(fmu: Path) -> list[str]:
    md = read_model_description(str(fmu))
    return [v.name for v in md.modelVariables if v.causality == "output" and v.type != "String"]


def default_step(fmu: Path) -> float | None:
    de = read_model_description(str(fmu)).defaultExperiment
    return float(de.stepSize) if de is not None and de.stepSize else None


@pytest.mark.parametrize("model", ["AllTypes", "BouncingBall", "Counter", "Failing", "OddNames",
                                   "ResourceTable", "StiffDecay", "VanDerPol"])
def test_the_defaults_are_fmpys(model, fmus, dipc, tmp_path):
    fmu = fmus[model]
    _, table = simulate(dipc, fmu, tmp_path / "out.csv")
    # fmpy doubles a DefaultExperiment step until at most 1000 points; dipc keeps the FMU's
    # step (docs/simulate.md), so that one is passed to fmpy. Without one, both choose it.
    step = default_step(fmu)
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=step)
    assert_equal_to_fmpy(table, res, outputs(fmu), model)
    md = read_model_description(str(fmu))
    assert list(table) == ["time"] + [v.name for v in md.modelVariables
                                      if v.causality == "output"], "the outputs, in order"


def test_the_default_file_is_named_after_the_model(fmus, dipc, tmp_path):
    proc = subprocess.run([str(dipc.exe), "simulate", str(fmus["BouncingBall"])], cwd=tmp_path,
                          capture_output=True, text=True, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert read_out(tmp_path / "BouncingBall_out.csv")["h"][0] == "1.0"


@pytest.mark.parametrize("model,stop,step", [("VanDerPol", 12.5663706143592, 0.1),
                                             ("BouncingBall", 2.555, 0.01)])
def test_a_stop_time_between_steps_ends_with_a_shorter_step(model, stop, step, fmus, dipc,
                                                            tmp_path):
    """20-sim's stop time 4π over a 0.1 s step: refused before, now a shorter last step."""
    fmu = fmus[model]
    _, table = simulate(dipc, fmu, tmp_path / "out.csv", "--stop-time", stop, "--step-size", step)
    assert float(table["time"][-1]) == stop
    assert float(table["time"][-1]) - float(table["time"][-2]) < step
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop, output_interval=step)
    assert_equal_to_fmpy(table, res, outputs(fmu), model)


def test_a_fixed_step_fmu_refuses_a_shorter_last_step_naming_the_capability(fmus, dipc,
                                                                            tmp_path):
    proc, _ = simulate(dipc, fmus["Counter"], tmp_path / "out.csv", "--stop-time", 2.55,
                       check=False)
    assert proc.returncode == 2, proc.stderr
    assert "canHandleVariableCommunicationStepSize" in proc.stderr, proc.stderr
    assert "stop = 2.5 or 2.6" in proc.stderr, proc.stderr


def test_start_values_and_tolerance_reach_the_fmu(fmus, dipc, tmp_path):
    fmu = fmus["BouncingBall"]
    _, table = simulate(dipc, fmu, tmp_path / "b.csv", "--start", "e=0.5",
                        "--start-values", "h", "2", "v_min", "0.2")
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=default_step(fmu),
                       start_values={"e": 0.5, "h": 2.0, "v_min": 0.2})
    assert_equal_to_fmpy(table, res, outputs(fmu), "BouncingBall, start values")
    assert table["h"][0] == "2.0"

    fmu = fmus["StiffDecay"]
    _, table = simulate(dipc, fmu, tmp_path / "s.csv", "--relative-tolerance", 1e-7)
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", relative_tolerance=1e-7)
    assert_equal_to_fmpy(table, res, outputs(fmu), "StiffDecay, tolerance")
    assert set(table["tolerance"]) == {"1e-7"}


def test_every_variable_and_names_such_as_der_x(fmus, dipc, tmp_path):
    """OpenModelica's `der(h)` could not be named; patterns took only inputs and outputs."""
    fmu = fmus["OddNames"]
    names = [v.name for v in read_model_description(str(fmu)).modelVariables]
    _, table = simulate(dipc, fmu, tmp_path / "all.csv", "--output-variables", "**",
                        "--start", "gain k=1.5")
    assert set(table) == {"time", *names}
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", output_interval=default_step(fmu),
                       output=names, start_values={"gain k": 1.5})
    assert_equal_to_fmpy(table, res, names, "OddNames, every variable")
    _, table = simulate(dipc, fmu, tmp_path / "der.csv", "--output-variables", "der(*)",
                        "y.out[2]")
    assert list(table) == ["time", "der(x)", "y.out[2]"]


INPUTS = """time,real_continuous_in,real_discrete_in,int_in,enum_in,bool_in
0,0,0.5,1,1,0
0.3,1.5,0.5,-4,2,1
0.5,-2,0.5,-4,2,1
0.5,3,2.5,7,3,0
1,0.25,2.5,9,1,1
"""


@pytest.mark.parametrize("booleans", ["0/1", "true/false"])
def test_an_input_file_of_every_type_with_a_jump(booleans, fmus, dipc, tmp_path):
    """MapleSim's input jump (a repeated time row) was refused, and Boolean or Integer columns
    could not drive inputs: now the file maps onto the inputs by column name."""
    fmu = fmus["AllTypes"]
    text = INPUTS
    if booleans == "true/false":
        lines = text.splitlines()
        text = "\n".join([lines[0]] + [",".join(r.split(",")[:-1] + [
            {"0": "false", "1": "TRUE"}[r.split(",")[-1]]]) for r in lines[1:]]) + "\n"
    (tmp_path / "in.csv").write_text(text)
    (tmp_path / "in01.csv").write_text(INPUTS)
    _, table = simulate(dipc, fmu, tmp_path / "out.csv", "--input-file", tmp_path / "in.csv",
                        "--stop-time", 1.2, "--step-size", 0.05)
    from fmpy.util import read_csv
    signals = read_csv(str(tmp_path / "in01.csv"))
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.2, output_interval=0.05,
                       input=signals)
    numeric = ["real_continuous_out", "real_discrete_out", "int_out", "enum_out", "bool_out"]
    assert_equal_to_fmpy(table, res, numeric, "AllTypes, input file")
    # The jump at 0.5 s: the step from 0.5 s sees the second row (as fmpy applies it).
    t = [float(x) for x in table["time"]]
    k = t.index(0.55)  # the output at t_k+1 echoes the input set at t_k = 0.5
    assert table["int_out"][k] == "7" and table["real_continuous_out"][k] == "3.0"
    assert len(set(table["bool_out"])) == 2 and len(set(table["int_out"])) >= 4


def test_a_bad_input_cell_is_named_by_file_line_and_column(fmus, dipc, tmp_path):
    (tmp_path / "in.csv").write_text("time,int_in\n0,1\n0.5,2.5\n")
    proc, _ = simulate(dipc, fmus["AllTypes"], tmp_path / "out.csv", "--input-file",
                       tmp_path / "in.csv", check=False)
    assert proc.returncode == 2, proc.stderr
    assert "in.csv:3:2" in proc.stderr and "not an integer" in proc.stderr, proc.stderr


def test_the_printed_script_is_what_runs(fmus, dipc, tmp_path):
    fmu = fmus["OddNames"]
    proc = dipc.call("simulate", fmu, "--print-script", "--output-variables", "der(*)",
                     "--stop-time", 1, "--tolerance", 1e-6)
    script = tmp_path / "sim.dipc"
    script.write_text(proc.stdout)
    # The pattern is expanded against the FMU (fmpy's output variables are of any causality).
    assert 'log model."der(x)"\n' in proc.stdout, proc.stdout
    assert "tolerance 1e-6" in proc.stdout, proc.stdout
    dipc.call("check", script)
    dipc.call("run", script, "--out", tmp_path / "run", "--csv")
    _, table = simulate(dipc, fmu, tmp_path / "out.csv", "--output-variables", "der(*)",
                        "--stop-time", 1, "--tolerance", 1e-6, "--mcap", tmp_path / "s.mcap")
    run_csv = read_out(next((tmp_path / "run").rglob("*.csv")))
    assert run_csv["model.der(x)"] == table["der(x)"] and run_csv["time"] == table["time"]
    from mcap_log import read_run
    assert len(read_run(tmp_path / "s.mcap").fmu["model"].t) == len(table["time"])


def test_unknown_names_get_a_suggestion(fmus, dipc, tmp_path):
    proc, _ = simulate(dipc, fmus["BouncingBall"], tmp_path / "o.csv", "--start", "ee=1",
                       check=False)
    assert proc.returncode == 2 and "did you mean `e`" in proc.stderr, proc.stderr


def test_plot_draws_the_logged_variables(fmus, dipc, tmp_path):
    png = tmp_path / "ball.png"
    proc, _ = simulate(dipc, fmus["BouncingBall"], tmp_path / "o.csv", "--plot", png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", proc.stderr
    assert png.stat().st_size > 10_000, "four panels of curves, not an empty canvas"
    assert (tmp_path / "ball.svg").exists()


def test_csv_of_a_run_that_logs_nothing_is_a_note_not_a_failure(fmus, dipc, tmp_path):
    """`dipc run --csv` on a run that logs nothing exited 2."""
    script = tmp_path / "none.dipc"
    script.write_text(f'fmu m = "{fmus["BouncingBall"]}"\nsimulate to 1 s step 0.01 s\n'
                      "metric hmax = max_abs(m.h)\nlog none\n")
    proc = dipc.call("run", script, "--out", tmp_path / "out", "--csv", check=False)
    assert proc.returncode == 0, proc.stderr
    assert "note: --csv" in proc.stderr and "log none" in proc.stderr, proc.stderr
    assert not list((tmp_path / "out").rglob("*.csv"))


def test_isolate_runs_the_fmu_in_a_child_with_the_same_results(fmus, dipc, tmp_path):
    fmu = fmus["VanDerPol"]
    _, alone = simulate(dipc, fmu, tmp_path / "a.csv")
    _, isolated = simulate(dipc, fmu, tmp_path / "i.csv", "--isolate")
    assert alone == isolated and len(alone["time"]) == 2001


def test_what_differs_from_fmpy_is_said_in_a_note(fmus, dipc, tmp_path):
    """Review: a last point the output interval skips, and input rows between communication
    points (fmpy inserts a point there), were silent."""
    fmu = fmus["AllTypes"]
    proc, table = simulate(dipc, fmu, tmp_path / "o.csv", "--stop-time", 1.05, "--step-size", 0.05,
                           "--output-interval", 0.1)
    assert "its last point, t = 1.05 s, is not logged" in proc.stderr, proc.stderr
    assert table["time"][-1] == "1.0"
    (tmp_path / "in.csv").write_text("time,int_in\n0,1\n0.33,5\n")
    proc, _ = simulate(dipc, fmu, tmp_path / "o2.csv", "--input-file", tmp_path / "in.csv",
                       "--step-size", 0.05)
    assert "row at t = 0.33 s, between communication points" in proc.stderr, proc.stderr
    proc, _ = simulate(dipc, fmu, tmp_path / "o3.csv", "--input-file", tmp_path / "in.csv",
                       "--step-size", 0.01)
    assert "note:" not in proc.stderr, proc.stderr
