"""The control math against independent references: the paper's equations in numpy, scipy's Riccati
solvers, scikit-fuzzy. The references (reference_dipc.py, fuzzy_ref.py) are written from the paper
and its ERRATA, not from our Rust code."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from scipy.integrate import solve_ivp

import reference_dipc as ref_model
from helpers import piecewise_input

STATES = ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]


def test_reference_linearization_is_the_jacobian_of_the_reference_plant():
    p = ref_model.Params()
    A, B = ref_model.linearize(p)
    An, Bn = ref_model.numerical_jacobian(p)
    np.testing.assert_allclose(A, An, atol=1e-7)
    np.testing.assert_allclose(B, Bn, atol=1e-7)
    # unstable upright equilibrium: a pair of real poles per pendulum plus the cart's double integrator
    poles = np.sort(np.linalg.eigvals(A).real)
    assert poles[-1] > 1.0 and poles[0] < -1.0


def test_reference_plant_conserves_energy_without_input():
    """ERRATA 4: with the corrected C the unforced plant conserves energy (a wrong sign gains ~J)."""
    p = ref_model.Params()
    x0 = np.array([0, np.pi / 6, np.pi / 6, 0, 0, 0.0])
    sol = solve_ivp(lambda t, x: ref_model.f(p, x, 0.0), (0, 10), x0, method="DOP853",
                    rtol=1e-11, atol=1e-12)
    drift = abs(ref_model.energy(p, sol.y[:, -1]) - ref_model.energy(p, x0))
    assert drift < 1e-7
    assert np.max(np.abs(sol.y[1])) > 0.5  # it really swung


@pytest.mark.parametrize("params", [{}, {"m0": 1.1, "L2": 0.3, "g": 9.81, "J1": 0.02}],
                         ids=["defaults", "changed"])
def test_plant_fmu_matches_scipy_on_the_paper_equations(plant_fmu, params):
    """The plant FMU's trajectory (fmpy, 1 ms steps, piecewise-constant force) equals a tight
    DOP853 integration of Eq. (9) with the corrected C, to the accuracy of its integrator."""
    h, stop = 1e-3, 1.0
    n = round(stop / h)
    t = np.arange(n + 1) * h
    force = np.where((np.arange(n + 1) // 100) % 2 == 0, 1.5, -2.0)  # switches every 0.1 s
    x0 = np.array([0.0, 0.1, -0.05, 0.0, 0.2, 0.0])
    start = {f"{s}_start": float(v) for s, v in zip(STATES, x0)} | params
    res = simulate_fmu(str(plant_fmu), start_time=0.0, stop_time=stop, output_interval=h,
                       input=piecewise_input(t, {"u": force}), start_values=start, output=STATES)
    p = ref_model.Params(**params)
    x = x0.copy()
    traj = [x]
    for seg in range(n // 100):
        ts = t[seg * 100: seg * 100 + 101]
        sol = solve_ivp(lambda _t, y, F=force[seg * 100]: ref_model.f(p, y, F), (ts[0], ts[-1]), x,
                        method="DOP853", rtol=1e-12, atol=1e-13, t_eval=ts)
        traj.extend(sol.y.T[1:])
        x = sol.y[:, -1]
    traj = np.array(traj)
    ours = np.stack([res[s] for s in STATES], axis=1)
    err = np.max(np.abs(ours - traj), axis=0)
    assert np.all(err < 1e-8), dict(zip(STATES, err))
    assert np.max(np.abs(traj[:, 1])) > 0.1  # the pendulum moved
