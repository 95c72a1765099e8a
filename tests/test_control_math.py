"""The control math against independent references: the paper's equations in numpy, scipy's Riccati
solvers, scikit-fuzzy. The references (reference_dipc.py, fuzzy_ref.py) are written from the paper
and its ERRATA, not from our Rust code."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import scipy.linalg
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.simulation import apply_start_values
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


# --- the controller FMU's design and per-sample math ----------------------------------------

CTRL_IN = [f"y_{s}" for s in STATES]
DESIGN = ["m0", "m1", "m2", "L1", "L2", "J1", "J2", "g"]


def controller_design(fmu, start_values: dict) -> dict[str, float]:
    """Every Real variable of the controller after ExitInitializationMode (calculated parameters
    included), read through fmpy's FMU2Slave."""
    md = read_model_description(str(fmu))
    unzip = extract(str(fmu))
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="design")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        left = apply_start_values(slave, md, dict(start_values))
        assert not left, f"could not set {left}"
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        reals = [v for v in md.modelVariables if v.type == "Real"]
        values = slave.getReal([v.valueReference for v in reals])
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(unzip, ignore_errors=True)
    return {v.name: x for v, x in zip(reals, values)}


def design_model(values: dict) -> ref_model.Params:
    return ref_model.Params(**{k: values[f"design_{k}"] for k in DESIGN})


@pytest.mark.parametrize("start", [
    {},
    {"Q1": 5.0, "Q2": 20.0, "Q3": 3.0, "Q4": 1.0, "Q5": 0.5, "Q6": 0.02, "R": 0.3,
     "design_m0": 1.0, "design_L2": 0.3, "design_g": 9.81},
], ids=["defaults", "changed"])
def test_lqr_gain_matches_scipy_care(controller_fmu, start):
    v = controller_design(controller_fmu, start)
    A, B = ref_model.linearize(design_model(v))
    Q = np.diag([v[f"Q{i}"] for i in range(1, 7)])
    R = np.array([[v["R"]]])
    K = ref_model.lqr(A, B, Q, R).ravel()
    got = np.array([v[f"K_used{i}"] for i in range(1, 7)])
    np.testing.assert_allclose(got, K, rtol=1e-8, atol=0)
    if start:  # the design really used the parameters: the gain moved away from the default's
        v0 = controller_design(controller_fmu, {})
        assert np.max(np.abs(got / [v0[f"K_used{i}"] for i in range(1, 7)] - 1)) > 1e-2


def test_explicit_gain_is_used_as_given(controller_fmu):
    # a gain of our own, unlike the default K1..K6 (the paper's) and unlike the LQR design
    k = [1.25, -100.5, 120.75, 2.5, -3.125, 10.0625]
    given = {f"K{i}": x for i, x in enumerate(k, 1)}
    v = controller_design(controller_fmu, {"use_explicit_gain": True, **given})
    np.testing.assert_array_equal([v[f"K_used{i}"] for i in range(1, 7)], k)
    # without the switch the same K1..K6 are ignored: the LQR design is used
    lqr = controller_design(controller_fmu, {})
    v = controller_design(controller_fmu, {"use_explicit_gain": False, **given})
    np.testing.assert_array_equal([v[f"K_used{i}"] for i in range(1, 7)],
                                  [lqr[f"K_used{i}"] for i in range(1, 7)])
    assert np.max(np.abs(np.array([lqr[f"K_used{i}"] for i in range(1, 7)]) - k)) > 1.0


def sine_measurements(n: int, h: float, amp: float = 1.0) -> tuple[np.ndarray, dict]:
    t = np.arange(n + 1) * h
    cols = {}
    for i, name in enumerate(CTRL_IN):
        a = amp * (0.3 if i < 3 else 1.2)
        cols[name] = a * np.sin(2 * np.pi * (0.4 + 0.37 * i) * t + 0.3 * i)
    cols["ref_theta0"] = np.where(t >= 0.5, 0.2, 0.0)
    return t, cols


def run_controller(fmu, start: dict, t, cols) -> dict:
    out = ["u", "fuzzy_e", "fuzzy_ec"] + [f"xhat_{s}" for s in STATES]
    res = simulate_fmu(str(fmu), start_time=0.0, stop_time=float(t[-1]),
                       output_interval=float(t[1] - t[0]), input=piecewise_input(t, cols),
                       start_values=start, output=out)
    return {k: np.asarray(res[k]) for k in out}


def test_lqr_law_is_minus_k_times_the_set_point_error(controller_fmu):
    t, cols = sine_measurements(500, 1e-3)
    v = controller_design(controller_fmu, {})
    K = np.array([v[f"K_used{i}"] for i in range(1, 7)])
    res = run_controller(controller_fmu, {"law": 1, "estimator": 1}, t, cols)
    # u at point k is computed in the step from t_{k-1} from the inputs set before it
    y = np.stack([cols[c] for c in CTRL_IN], axis=1)
    err = y.copy()
    err[:, 0] -= cols["ref_theta0"]
    want = -err @ K
    np.testing.assert_allclose(res["u"][1:], want[:-1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res["u"][0], want[0], rtol=1e-12, atol=1e-12)


def zoh(A, B, Ts):
    M = np.zeros((7, 7))
    M[:6, :6], M[:6, 6:] = A, B
    E = scipy.linalg.expm(M * Ts)
    return E[:6, :6], E[:6, 6:]


def van_loan(A, Qc, Ts):
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n], M[:n, n:], M[n:, n:] = -A, Qc, A.T
    E = scipy.linalg.expm(M * Ts)
    Ad = E[n:, n:].T
    return Ad @ E[:n, n:]


@pytest.mark.parametrize("start", [{}, {"kf_q_force": 4.0, "kf_r2": 1e-4, "kf_q_state5": 1.0,
                                        "Ts": 0.002}], ids=["defaults", "changed"])
def test_kalman_filter_matches_a_scipy_dare_design(controller_fmu, start):
    """estimator = kalman, law = LQR: the FMU's x̂ follows the current-estimate filter whose gain
    is L = P (P + Rd)^-1, P from scipy's DARE on the ZOH / Van Loan discretization."""
    v = controller_design(controller_fmu, start)
    Ts = v["Ts"]
    A, B = ref_model.linearize(design_model(v))
    Ad, Bd = zoh(A, B, Ts)
    Qc = v["kf_q_force"] * (B @ B.T) + np.diag([v[f"kf_q_state{i}"] for i in range(1, 7)])
    Qd = van_loan(A, Qc, Ts)
    Rd = np.diag([v[f"kf_r{i}"] for i in range(1, 7)])
    P = scipy.linalg.solve_discrete_are(Ad.T, np.eye(6), Qd, Rd)
    L = P @ np.linalg.inv(P + Rd)

    t, cols = sine_measurements(400, Ts)
    res = run_controller(controller_fmu, {"law": 1, "estimator": 2} | start, t, cols)
    y = np.stack([cols[c] for c in CTRL_IN], axis=1)
    xhat = np.stack([res[f"xhat_{s}"] for s in STATES], axis=1)
    u = res["u"]
    pred = xhat[:-1] @ Ad.T + np.outer(u[:-1], Bd[:, 0])  # from the FMU's own x̂_k-1, u_k-1
    want = pred + (y[:-1] - pred) @ L.T
    np.testing.assert_allclose(xhat[1:], want, rtol=0, atol=1e-9)
    assert np.max(np.abs(xhat[:, 3:] - y[:, 3:])) > 1e-3  # the filter did filter


def test_flqr_command_matches_scikit_fuzzy(controller_fmu):
    """law = FLQR with the paper's scalings: fuzzy_e/ec follow Eq. (14) and
    u = -K_U · FLC(K_E e, K_EC ec) with FLC = scikit-fuzzy's Mamdani/centroid, over a trajectory
    that sweeps the whole universe (including saturation)."""
    from fuzzy_ref import SkfuzzyFlc

    start = {"law": 2, "estimator": 1, "fuzzy_auto_scale": False, "K_E": 3.0, "K_EC": 0.3,
             "K_U": 32.0}
    v = controller_design(controller_fmu, start)
    K = np.array([v[f"K_used{i}"] for i in range(1, 7)])
    assert (v["K_E_used"], v["K_EC_used"], v["K_U_used"]) == (3.0, 0.3, 32.0)
    t, cols = sine_measurements(600, 1e-3, amp=1.5)
    res = run_controller(controller_fmu, start, t, cols)
    y = np.stack([cols[c] for c in CTRL_IN], axis=1)
    err = y.copy()
    err[:, 0] -= cols["ref_theta0"]
    e = (err[:, :3] @ K[:3]) / K[2]
    ec = (err[:, 3:] @ K[3:]) / K[5]
    np.testing.assert_allclose(res["fuzzy_e"][1:], e[:-1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res["fuzzy_ec"][1:], ec[:-1], rtol=1e-12, atol=1e-12)
    flc = SkfuzzyFlc(universe=v["fuzzy_universe"], width=v["fuzzy_width"])
    ks = np.arange(1, len(t), 4)
    ref_surface = np.array([flc(3.0 * e[k - 1], 0.3 * ec[k - 1]) for k in ks])
    got = -res["u"][ks] / 32.0
    assert np.max(np.abs(got - ref_surface)) <= 1e-6, np.max(np.abs(got - ref_surface))
    # the trajectory covered the universe: saturated and small inputs both occurred
    assert np.max(np.abs(3.0 * e)) > 1.0 and np.min(np.abs(3.0 * e)) < 0.1


def test_fuzzy_auto_scaling_follows_the_documented_rule(controller_fmu):
    """K_EC = K_E·K6/K3 and K_U = K3/(g0·K_E), g0 the FLC's slope at the origin (scikit-fuzzy)."""
    from fuzzy_ref import SkfuzzyFlc

    v = controller_design(controller_fmu, {"law": 2, "K_E": 0.5})
    K = [v[f"K_used{i}"] for i in range(1, 7)]
    flc = SkfuzzyFlc()
    # the slope is FLC(d, 0)/d = g0 - c·d + O(d²): one Richardson step removes the O(d) term
    d = 0.002
    g0 = 2 * flc(d / 2, 0.0) / (d / 2) - flc(d, 0.0) / d
    assert g0 == pytest.approx(1.5, rel=1e-4)  # docs/controller.md: g0 = 1.5
    assert v["K_E_used"] == 0.5
    assert v["K_EC_used"] == pytest.approx(0.5 * K[5] / K[2], rel=1e-12)
    # Against the closed form g0 = 3/2 (scikit-fuzzy confirms it to 1e-4 above). The FMU takes g0
    # from a Richardson extrapolation of FLC(d)/d over d = 5e-5·U .. 4e-4·U (`Flc::origin_slope`),
    # measured 5e-12 off the closed form: pinned at 1e-10 (a plain quotient is 4e-7 off).
    assert v["K_U_used"] == pytest.approx(K[2] / (1.5 * 0.5), rel=1e-10)


@pytest.mark.parametrize("start", [{}, {"alpha1": 5.0, "alpha2": 3.0, "eps": 0.02, "Ts": 0.002}],
                         ids=["paper", "changed"])
def test_hgo_matches_its_exact_first_order_hold_discretization(controller_fmu, start):
    """estimator = hgo: per position ż1 = z2 + (α2/ε)(y − z1), ż2 = (α1/ε²)(y − z1) with y linear
    between the previous and the current sample (docs/controller.md), integrated exactly with
    scipy's expm of the system augmented by [y, ẏ]; it starts at the measured positions, at rest."""
    v = controller_design(controller_fmu, start)
    a1, a2, eps, Ts = v["alpha1"], v["alpha2"], v["eps"], v["Ts"]
    M = np.zeros((4, 4))
    M[0, :3] = [-a2 / eps, 1.0, a2 / eps]
    M[1, :3] = [-a1 / eps**2, 0.0, a1 / eps**2]
    M[2, 3] = 1.0
    E = scipy.linalg.expm(M * Ts)

    t, cols = sine_measurements(300, Ts)
    res = run_controller(controller_fmu, {"law": 1, "estimator": 3} | start, t, cols)
    for i, s in enumerate(STATES[:3]):
        y = cols[f"y_{s}"]
        z = np.array([y[0], 0.0])
        got = np.stack([res[f"xhat_{s}"], res[f"xhat_d{s}"]], axis=1)
        np.testing.assert_allclose(got[0], z, atol=1e-15)
        want = [z]
        for k in range(len(t) - 1):
            y_prev, y_new = y[max(k - 1, 0)], y[k]
            aug = E @ np.array([z[0], z[1], y_prev, (y_new - y_prev) / Ts])
            z = aug[:2]
            want.append(z)
        np.testing.assert_allclose(got, np.array(want), rtol=0, atol=1e-9,
                                   err_msg=f"HGO on {s}")
    # it is a real observer: after the transient the velocity estimate follows the sine's rate
    # (amplitude 1.45 rad/s) up to the documented lag α2·ε·ÿ/α1 and two samples of delay
    true_rate = np.gradient(cols["y_theta1"], Ts)
    assert np.max(np.abs(res["xhat_dtheta1"][100:] - true_rate[100:])) < 0.2


@pytest.mark.parametrize("universe,width", [(1.0, 1.0), (2.0, 1.5)])
def test_fuzzy_surface_on_a_grid_matches_scikit_fuzzy(controller_fmu, universe, width):
    """Fig. 3 as data, through the FMU: with K = K_used, estimator = none, K_E = K_EC = K_U = 1 and
    only y_theta2 and y_dtheta2 non-zero, Eq. (14) gives e = y_theta2, ec = y_dtheta2, so each
    communication step evaluates u = -FLC(e, ec) at one grid point (the law is memoryless)."""
    from fuzzy_ref import SkfuzzyFlc

    start = {"law": 2, "estimator": 1, "fuzzy_auto_scale": False, "K_E": 1.0, "K_EC": 1.0,
             "K_U": 1.0, "fuzzy_universe": universe, "fuzzy_width": width}
    grid = np.linspace(-1.2 * universe, 1.2 * universe, 15)  # beyond ±U: saturation
    E, EC = np.meshgrid(grid, grid)
    pts = np.stack([E.ravel(), EC.ravel()], axis=1)
    n = len(pts)
    t = np.arange(n + 1) * 1e-3
    cols = {c: np.zeros(n + 1) for c in CTRL_IN + ["ref_theta0"]}
    cols["y_theta2"][:n], cols["y_dtheta2"][:n] = pts[:, 0], pts[:, 1]
    cols["y_theta2"][n], cols["y_dtheta2"][n] = pts[-1]
    res = run_controller(controller_fmu, start, t, cols)
    np.testing.assert_allclose(res["fuzzy_e"][1:], pts[:, 0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(res["fuzzy_ec"][1:], pts[:, 1], rtol=0, atol=1e-14)
    flc = SkfuzzyFlc(universe=universe, width=width)
    want = np.array([flc(e, ec) for e, ec in pts])
    got = -res["u"][1:]
    worst = np.max(np.abs(got - want))
    assert worst <= 1e-6 * universe, f"surface differs by {worst}"
    # a real surface: odd, saturating at ±(8/9)U in the corners for width 1
    assert np.max(np.abs(want)) > 0.5 * universe
