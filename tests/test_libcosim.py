"""Both FMUs under OSP libcosim (libcosimpy), an importer without Enumerations (issue 13, item 4).

libcosim drops `law` and `estimator` ("FMI 2.0 Enumeration variable type not supported"), so the
configuration goes through the Integer codes `law_code` and `estimator_code`. Three settings
(LQR/none, FLQR/none, FLQR/hgo_kalman) must recover from theta1 = theta2 = pi/6 and differ from
each other (the codes took effect), and each must match `dipc run` of the same configuration with
the Jacobi algorithm at the same 1 ms step: libcosim's fixed-step algorithm steps every slave
over [t, t+h] with the inputs transferred at t, which is what `using jacobi` does.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import run_files
from mcap_log import read_run

# Pinned in tests/requirements.txt: a missing package is a broken venv, a failure, not a skip.
from libcosimpy import CosimConstants
from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

H = 1e-3
SECONDS = 10.0
STATES = ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]
# name: (law_code, estimator_code)
SETTINGS = {"lqr_none": (1, 1), "flqr_none": (2, 1), "flqr_hgo_kalman": (2, 4)}
# Same FMU binaries, same step, same inputs at the same times, yet not bit for bit: the values
# agree exactly at first and part in the last bits from about step 10 on (1e-14), growing to at
# most 6e-12 N in u over 10 s (measured, libcosimpy 0.0.6). libcosim keeps time as integer
# nanoseconds and hands the FMUs communication points converted from them, while dipc computes
# t0 + k h in floating point, so the plant's step sizes can differ by an ulp. The bound keeps a
# margin of ~20 over what was measured and is far below any control effect (a code change moves u
# by newtons).
ATOL = 1e-10


def libcosim_loop(plant_fmu, controller_fmu, law_code: int, estimator_code: int) -> dict:
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=round(H * 1e9))  # nanoseconds
    p = ex.add_local_slave(CosimLocalSlave(fmu_path=str(plant_fmu), instance_name="plant"))
    c = ex.add_local_slave(CosimLocalSlave(fmu_path=str(controller_fmu), instance_name="ctrl"))
    pv = {v.name.decode(): v.reference for v in ex.slave_variables(p)}
    cv = {v.name.decode(): v.reference for v in ex.slave_variables(c)}
    # What the issue reports: the Enumerations are gone, the Integer codes are there.
    assert "law" not in cv and "estimator" not in cv
    # connect_* return the C status (0 = success), unlike the other calls (a bool).
    for s in STATES:
        assert ex.connect_real_variables(p, pv[s], c, cv[f"y_{s}"]) == CosimConstants.success
    assert ex.connect_real_variables(c, cv["u"], p, pv["u"]) == CosimConstants.success
    assert ex.real_initial_value(p, pv["theta1_start"], math.pi / 6)
    assert ex.real_initial_value(p, pv["theta2_start"], math.pi / 6)
    assert ex.integer_initial_value(c, cv["law_code"], law_code)
    assert ex.integer_initial_value(c, cv["estimator_code"], estimator_code)
    n = round(SECONDS / H)
    # The buffer keeps the newest samples only: room for every step and t = 0.
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    assert ex.add_observer(obs)
    for s in ("theta0", "theta1", "theta2"):
        obs.start_time_series(p, pv[s], CosimVariableType.REAL)
    obs.start_time_series(c, cv["u"], CosimVariableType.REAL)
    assert ex.step(n)
    out = {}
    for key, (slave, vr) in {"theta0": (p, pv["theta0"]), "theta1": (p, pv["theta1"]),
                             "theta2": (p, pv["theta2"]), "u": (c, cv["u"])}.items():
        times, _steps, values = obs.time_series_real_samples(slave, vr, from_step=0,
                                                             sample_count=n + 1)
        out["t"] = np.asarray(times, dtype=np.int64) / 1e9
        out[key] = np.asarray(values, dtype=float)
    return out


@pytest.fixture(scope="module")
def loops(plant_fmu, controller_fmu):
    return {k: libcosim_loop(plant_fmu, controller_fmu, *v) for k, v in SETTINGS.items()}


SCRIPT = """
fmu plant = "{plant}"
fmu ctrl = "{ctrl}"
set plant.theta1_start = pi/6 rad
set plant.theta2_start = pi/6 rad
connect plant.theta* -> ctrl.y_theta*
connect plant.dtheta* -> ctrl.y_dtheta*
connect ctrl.u -> plant.u
variant lqr_none {{ set ctrl.law_code = 1
  set ctrl.estimator_code = 1 }}
variant flqr_none {{ set ctrl.law_code = 2
  set ctrl.estimator_code = 1 }}
variant flqr_hgo_kalman {{ set ctrl.law_code = 2
  set ctrl.estimator_code = 4 }}
simulate to {stop} s step 1 ms using jacobi
log to "{{run}}.mcap" plant.theta0 plant.theta1 plant.theta2 ctrl.u
"""


@pytest.fixture(scope="module")
def dipc_runs(dipc, plant_fmu, controller_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("libcosim_dipc")
    exp = d / "codes.dipc"
    exp.write_text(SCRIPT.format(plant=plant_fmu, ctrl=controller_fmu, stop=SECONDS))
    plan = dipc.plan(exp)
    dipc.run(exp, d / "out")
    return {name: read_run(run_files(d / "out", plan, name)[0]) for name in SETTINGS}


@pytest.mark.parametrize("setting", SETTINGS)
def test_libcosim_loop_configured_by_the_integer_codes_recovers(loops, setting):
    r = loops[setting]
    assert r["t"][0] == 0.0 and r["theta1"][0] == pytest.approx(math.pi / 6)
    last_second = r["t"] >= SECONDS - 1.0
    tail = max(np.abs(r["theta1"][last_second]).max(), np.abs(r["theta2"][last_second]).max())
    assert tail < 0.01, f"{setting}: |theta| {tail:.3g} rad in the last second, did not recover"


def test_the_three_codes_give_three_different_trajectories(loops):
    names = list(SETTINGS)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            d = np.abs(loops[a]["u"] - loops[b]["u"]).max()
            assert d > 1e-3, f"{a} and {b}: u differs by at most {d:.3g} N: a code had no effect"


@pytest.mark.parametrize("setting", SETTINGS)
def test_libcosim_equals_dipc_run_with_jacobi(loops, dipc_runs, setting):
    r, log = loops[setting], dipc_runs[setting]
    plant, ctrl = log.fmu["plant"], log.fmu["ctrl"]
    # Both masters sample at t = 0, h, 2h, ...: dipc up to T, libcosim as far as its observer
    # has (T - h: it samples before each step).
    k = len(r["t"])
    assert k >= round(SECONDS / H), f"libcosim returned {k} samples"
    np.testing.assert_allclose(r["t"], plant.t[:k], rtol=0, atol=1e-12)
    for var in ("theta0", "theta1", "theta2"):
        d = np.abs(r[var] - plant[var][:k]).max()
        assert d <= ATOL, f"{setting}: plant.{var} differs from dipc (Jacobi) by {d:.3g}"
    d = np.abs(r["u"] - ctrl["u"][:k]).max()
    assert d <= ATOL, f"{setting}: ctrl.u differs from dipc (Jacobi) by {d:.3g}"
