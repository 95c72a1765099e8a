"""`dipc ssp`: the paper_ideal LQR run as an SSP 1.0 archive, read by tools that are not ours
(issue 13, item 5).

The archive's SystemStructure.ssd must validate against the SSP 1.0 schema files fmpy ships, its
warning must name what SSP cannot hold (the cart events, the metrics), and the system must run in
fmpy (`simulate_ssp`) and in OSP libcosim (`CosimExecution.from_ssp_file`), both recovering and
agreeing with `dipc run` of the same plan under Jacobi at the same step.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmpy
from conftest import write_plan
from helpers import run_files
from mcap_log import read_run

# Pinned in tests/requirements.txt (like libcosimpy): missing means a broken venv, a failure.
import xmlschema  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCHEMA = Path(fmpy.__file__).parent / "ssp" / "schema"
H = 1e-3
SECONDS = 10.0
STATES = ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]


@pytest.fixture(scope="module")
def exported(dipc, tmp_path_factory):
    d = tmp_path_factory.mktemp("ssp")
    out = d / "paper_ideal_LQR.ssp"
    exp = ROOT / "examples" / "paper_ideal.dipc"
    proc = dipc.call("ssp", exp, "--out", out, "--run", "LQR", *dipc._search(exp))
    return out, proc.stderr


def ssd_text(ssp: Path) -> str:
    with zipfile.ZipFile(ssp) as z:
        return z.read("SystemStructure.ssd").decode()


def test_the_archive_holds_the_ssd_and_both_fmus(exported):
    ssp, _ = exported
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
    assert names == {"SystemStructure.ssd", "resources/DipcPlant.fmu",
                     "resources/FlqgController.fmu"}


def test_the_ssd_is_valid_ssp_1_0(exported):
    ssp, _ = exported
    text = ssd_text(ssp)
    xmlschema.XMLSchema(str(SCHEMA / "SystemStructureDescription.xsd")).validate(text)
    # The inline parameter sets are `xs:any` to the SSD schema: check them against their own.
    values = xmlschema.XMLSchema(str(SCHEMA / "SystemStructureParameterValues.xsd"))
    from lxml import etree
    root = etree.fromstring(text.encode())
    sets = root.findall(".//{http://ssp-standard.org/SSP1/SystemStructureParameterValues}ParameterSet")
    assert len(sets) == 2
    for s in sets:
        values.validate(etree.tostring(s).decode())


def test_what_ssp_cannot_express_is_named_in_the_warning_and_the_ssd(exported):
    ssp, stderr = exported
    text = ssd_text(ssp)
    for part in ("the event plant.shift_theta0 += 0.5", "the metrics ts_theta0",
                 "the communication step 0.001 s", "Gauss-Seidel"):
        assert part in stderr, f"the warning does not name {part!r}:\n{stderr}"
        assert part in text.replace("&apos;", "'"), f"the SSD annotation does not name {part!r}"


def test_the_code_pairs_are_written_as_integer_codes(exported):
    text = ssd_text(exported[0])
    assert '<ssv:Parameter name="law_code"><ssv:Integer value="1"/>' in text
    assert '<ssv:Parameter name="estimator_code"><ssv:Integer value="1"/>' in text
    assert 'name="law"' not in text and 'name="estimator"' not in text


# --- the three masters ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dipc_jacobi(dipc, tmp_path_factory):
    """`dipc run` of paper_ideal's LQR run, 10 s, with Jacobi (the events at 40 s and 80 s and
    the metrics over 0-40 s lie outside these 10 s and are dropped from the plan)."""
    d = tmp_path_factory.mktemp("ssp_dipc")
    plan = dipc.plan(ROOT / "examples" / "paper_ideal.dipc")
    plan["simulation"].update(stop=SECONDS, algorithm="jacobi")
    plan["runs"] = [r for r in plan["runs"] if r["name"] == "LQR"]
    plan["events"], plan["metrics"], plan["expectations"] = [], [], []
    path = write_plan(d / "ideal_jacobi.plan.json", plan)
    dipc.run(path, d / "out")
    return read_run(run_files(d / "out", plan, "LQR")[0])


@pytest.fixture(scope="module")
def fmpy_result(exported):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssp, _ = exported
    # fmpy's simulate_ssp applies only the parameter_set it is given (named component.variable),
    # not the SSD's bindings: hand it the bindings read from the SSD itself.
    ssd = read_ssd(str(ssp))
    params = []
    for comp in ssd.system.elements:
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    params.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type,
                                            value=p.value))
    assert len(params) > 10
    return simulate_ssp(str(ssp), stop_time=SECONDS, step_size=H,
                        parameter_set=ParameterSet(parameters=params))


@pytest.fixture(scope="module")
def libcosim_result(exported):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ssp, _ = exported
    # SSP 1.0 has no step size: libcosim takes it as an argument (nanoseconds).
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=round(H * 1e9))
    assert ex.num_slaves() == 2
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(idx["plant"])}
    n = round(SECONDS / H)
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    assert ex.add_observer(obs)
    for s in STATES[:3]:
        obs.start_time_series(idx["plant"], pv[s], CosimVariableType.REAL)
    assert ex.step(n)
    out = {}
    for s in STATES[:3]:
        times, _, values = obs.time_series_real_samples(idx["plant"], pv[s], from_step=0,
                                                        sample_count=n + 1)
        out["t"] = np.asarray(times, dtype=np.int64) / 1e9
        out[s] = np.asarray(values, dtype=float)
    return out


def _recovered(theta1, theta2, t):
    tail = t >= SECONDS - 1.0
    return max(np.abs(theta1[tail]).max(), np.abs(theta2[tail]).max())


def test_fmpy_runs_the_exported_system_and_it_recovers(fmpy_result):
    r = fmpy_result
    assert _recovered(r["plant.theta1"], r["plant.theta2"], r["time"]) < 0.01


def test_libcosim_runs_the_exported_system_and_it_recovers(libcosim_result):
    r = libcosim_result
    assert r["theta1"][0] == pytest.approx(math.pi / 6), "the SSD's theta1_start was not applied"
    assert _recovered(r["theta1"], r["theta2"], r["t"]) < 0.01


def test_libcosim_from_the_ssp_equals_dipc_run_with_jacobi(libcosim_result, dipc_jacobi):
    r, plant = libcosim_result, dipc_jacobi.fmu["plant"]
    k = len(r["t"])
    np.testing.assert_allclose(r["t"], plant.t[:k], rtol=0, atol=1e-12)
    for s in STATES[:3]:
        d = np.abs(r[s] - plant[s][:k]).max()
        # The bound of tests/test_libcosim.py (libcosim's integer-nanosecond time).
        assert d <= 1e-10, f"plant.{s}: libcosim (SSP) and dipc (Jacobi) differ by {d:.3g}"


# fmpy's simulate_ssp starts every connector at 0.0 and sets inputs only before each doStep: in
# its first step the controller sees y = 0 and the plant u = 0, where dipc (setting inputs during
# initialization) gives u(t0) = -K x0 = -9.80 N. That one step makes them differ by up to
# 6.2e-3 m / 3.9e-3 rad (fmpy 0.3.32, decaying with the loop), so instead of a tolerance that
# large, the difference is shown to be exactly that cause: one small loop on fmpy's FMU2Slave
# (`_jacobi_on_fmpy`, independent of our code) reproduces simulate_ssp when its first inputs are
# 0 and `dipc run` when they are the initial outputs; nothing else changes between the two.
# Measured: the zero-start loop equals simulate_ssp bit for bit; the initial-start loop is within
# 1.7e-14 m of dipc (not from the time points: passing k*h instead of the running sum changes
# nothing; not isolated further), so 1e-12 leaves room for the platform's libm and no more.
DIPC_ATOL = 1e-12


def _ssd_parameters(ssp: Path) -> dict:
    """{component: {variable: value}} from the SSD's inline parameter bindings."""
    from fmpy.ssp.ssd import read_ssd
    out = {}
    for comp in read_ssd(str(ssp)).system.elements:
        out[comp.name] = {p.name: (p.type, p.value) for b in comp.parameterBindings
                          for pset in b.parameterValues for p in pset.parameters}
    return out


def _jacobi_on_fmpy(ssp: Path, connections: list, first_inputs: str) -> dict:
    """The SSP's two FMUs on fmpy's FMU2Slave under Jacobi, stepping like simulate_ssp (time
    accumulated by adding h); the inputs of the first step are 0 (`"zero"`, simulate_ssp's
    convention) or the outputs after initialization, set in initialization mode (`"initial"`,
    dipc's). Returns the plant's states after every step."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    unzip = extract(str(ssp))
    params = _ssd_parameters(ssp)
    fmus, names = {}, {}
    for comp, source in (("plant", "DipcPlant.fmu"), ("ctrl", "FlqgController.fmu")):
        path = str(Path(unzip) / "resources" / source)
        md = read_model_description(path)
        names[comp] = {v.name: v for v in md.modelVariables}
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=comp,
                        modelIdentifier=md.coSimulation.modelIdentifier)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        for name, (kind, value) in params.get(comp, {}).items():
            vr = [names[comp][name].valueReference]
            if kind == "Real":
                fmu.setReal(vr, [float(value)])
            else:
                fmu.setInteger(vr, [int(value)])
        fmu.enterInitializationMode()
        fmus[comp] = fmu

    def get(ref):
        return fmus[ref["instance"]].getReal([names[ref["instance"]][ref["variable"]].valueReference])[0]

    def put(ref, value):
        fmus[ref["instance"]].setReal([names[ref["instance"]][ref["variable"]].valueReference], [value])

    if first_inputs == "initial":
        # plant's outputs first (they do not depend on u), then the controller's u from them
        for c in sorted(connections, key=lambda c: c["from"]["instance"] != "plant"):
            put(c["to"], get(c["from"]))
    for fmu in fmus.values():
        fmu.exitInitializationMode()
    values = {c["to"]["instance"] + "." + c["to"]["variable"]:
              (get(c["from"]) if first_inputs == "initial" else 0.0) for c in connections}
    out = {s: [] for s in STATES[:3]}
    time = 0.0
    while time < SECONDS:
        for c in connections:
            put(c["to"], values[c["to"]["instance"] + "." + c["to"]["variable"]])
        for fmu in fmus.values():
            fmu.doStep(currentCommunicationPoint=time, communicationStepSize=H)
        for c in connections:
            values[c["to"]["instance"] + "." + c["to"]["variable"]] = get(c["from"])
        for s in STATES[:3]:
            out[s].append(get({"instance": "plant", "variable": s}))
        time += H
    for fmu in fmus.values():
        fmu.terminate()
        fmu.freeInstance()
    return {s: np.asarray(v) for s, v in out.items()}


@pytest.fixture(scope="module")
def connections(dipc):
    return dipc.plan(ROOT / "examples" / "paper_ideal.dipc")["connections"]


def test_fmpy_from_the_ssp_is_jacobi_with_zero_first_inputs(fmpy_result, exported, connections):
    r = fmpy_result
    mine = _jacobi_on_fmpy(exported[0], connections, "zero")
    n = len(mine["theta0"])
    assert len(r) == n
    for s in STATES[:3]:
        d = np.abs(r[f"plant.{s}"] - mine[s]).max()
        assert d == 0.0, f"plant.{s}: simulate_ssp and the zero-start loop differ by {d:.3g}"


def test_dipc_run_with_jacobi_is_the_same_loop_with_initial_first_inputs(
        exported, connections, dipc_jacobi, fmpy_result):
    plant = dipc_jacobi.fmu["plant"]
    mine = _jacobi_on_fmpy(exported[0], connections, "initial")
    n = round(SECONDS / H)
    # fmpy's row i holds the time *before* step i and the outputs *after* it (t_i + h).
    np.testing.assert_allclose(fmpy_result["time"][:n] + H, plant.t[1:n + 1], rtol=0, atol=1e-9)
    for s in STATES[:3]:
        d = np.abs(mine[s][:n] - plant[s][1:n + 1]).max()
        assert d <= DIPC_ATOL, f"plant.{s}: dipc (Jacobi) and the initial-start loop differ by {d:.3g}"
    # ... and the first inputs are the whole difference between fmpy and dipc: it is there.
    zero = np.abs(fmpy_result["plant.theta0"][:n] - plant["theta0"][1:n + 1]).max()
    assert zero > 1e-3, f"the zero-start convention changed nothing ({zero:.3g})"
