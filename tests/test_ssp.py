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
# initialization) gives u(t0) = -K x0 = -9.80 N. That one-step difference at t0 decays with the
# loop. Measured (fmpy 0.3.32): at most 6.2e-3 m, 3.9e-3 rad, 1.9e-3 rad for theta0..2 over
# 10 s; after 8 s at most 1.4e-4 m and 3e-6 rad.
FMPY_ATOL = {"theta0": 1e-2, "theta1": 1e-2, "theta2": 5e-3}
FMPY_TAIL_ATOL = 1e-3


def test_fmpy_from_the_ssp_agrees_with_dipc_run_with_jacobi(fmpy_result, dipc_jacobi):
    r, plant = fmpy_result, dipc_jacobi.fmu["plant"]
    # fmpy's row i holds the time *before* step i and the outputs *after* it (t_i + h). It adds
    # h to a float time until `time < stop` fails, so it may do one step more than T / h.
    assert len(r) >= round(SECONDS / H)
    n = round(SECONDS / H)
    r = r[:n]
    np.testing.assert_allclose(r["time"] + H, plant.t[1:n + 1], rtol=0, atol=1e-9)
    tail = plant.t[1:n + 1] >= 8.0
    for s, atol in FMPY_ATOL.items():
        diff = np.abs(r[f"plant.{s}"] - plant[s][1:n + 1])
        assert diff.max() <= atol, f"plant.{s}: fmpy and dipc differ by {diff.max():.3g}"
        assert diff[tail].max() <= FMPY_TAIL_ATOL, \
            f"plant.{s}: still {diff[tail].max():.3g} apart after 8 s"
