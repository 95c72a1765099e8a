"""Coupled experiments: our Python master on fmpy's FMU2Slave reproduces `dipc run` to 1e-9.

For every example (every script under `examples/`, subfolders included) and for small closed
loops written here, the runner's
resolved plan (`dipc plan EXP --json`, stop time shortened to keep the suite quick) is run by both
masters. Nothing is replayed: the noise is regenerated from the reference implementation in
docs/stimuli.md (appendix) and every sample must equal what the runner applied to a few ulps, so a
wrong std, order of draws, source key or seed offset fails here.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from fmpy_master import PlanMaster
from mcap_log import read_run

from conftest import ATOL, ROOT, base_plan, ref, write_plan
from helpers import assert_close_signals, run_files

STATES = ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]
SHORT_STOP = 6.0


def shorten(plan: dict, stop: float, max_runs: int | None = None) -> dict:
    """The same experiment over [start, start + stop]: events, metrics and expectations that do
    not fit are dropped (the runner refuses them), so is every run after `max_runs`."""
    plan = copy.deepcopy(plan)
    sim = plan["simulation"]
    end = sim["start"] + stop
    if sim["stop"] > end:
        sim["stop"] = end
        events = []
        for ev in plan.get("events", []):
            when = ev["when"]
            if "at" in when:
                when["at"] = [t for t in when["at"] if t <= end]
                if when["at"]:
                    events.append(ev)
            elif when["every"]["first"] <= end:
                events.append(ev)
        plan["events"] = events
        plan["metrics"] = [m for m in plan.get("metrics", [])
                           if m.get("window") is None or m["window"]["to"] <= end]
    plan["expectations"] = []
    # The referee compares logged trajectories: a metrics-only plan (`log none`) is logged here.
    plan["logging"]["output"] = "mcap"
    if max_runs is not None:
        plan["runs"] = plan["runs"][:max_runs]
    return plan


# Regenerated noise and stimulus samples against the runner's: this many ulps of the largest
# |sample| of the channel (Python's math is the platform libm, the runner's the `libm` crate).
SAMPLE_ULPS = 16


def assert_samples_match(res, log, what: str) -> int:
    """Every `/stimulus/...` value the runner logged equals our regenerated sample; returns how
    many samples were compared."""
    assert set(log.stimulus) == set(res.samples), \
        f"{what}: stimulated targets differ: {sorted(log.stimulus)} vs {sorted(res.samples)}"
    count = 0
    for key, s in log.stimulus.items():
        theirs = np.asarray(s["value"], float)
        ours = res.samples[key][: len(theirs)]
        assert len(theirs) == len(res.samples[key]), f"{what}: {key}: {len(theirs)} samples"
        tol = SAMPLE_ULPS * np.finfo(float).eps * max(float(np.max(np.abs(theirs))), 1e-300)
        worst = float(np.max(np.abs(ours - theirs)))
        assert worst <= tol, f"{what}: {key}: regenerated samples differ by {worst} (> {tol})"
        count += len(theirs)
    return count


def first_fall(*logs: dict[str, np.ndarray]) -> int | None:
    """The first logged index at which a link has fallen (|theta1| or |theta2| > pi/2) on any
    side, or None. Past it a falling pendulum amplifies the few-ulp differences of the
    regenerated noise (Python's libm against the `libm` crate) without bound, so trajectories
    are compared up to there; the noise samples, which do not depend on the trajectory, are
    compared whole."""
    falls = []
    for log in logs:
        links = [np.abs(np.asarray(log[k])) for k in ("plant.theta1", "plant.theta2") if k in log]
        if links:
            fallen = np.flatnonzero(np.maximum.reduce(links) > math.pi / 2)
            if fallen.size:
                falls.append(int(fallen[0]))
    return min(falls, default=None)


def compare_plan(dipc, tmp_path, plan: dict, stop: float | None = SHORT_STOP,
                 max_runs: int | None = None):
    """Run `plan` (every run of it) with dipc and with PlanMaster; assert every logged signal,
    up to the first fall of either side (`first_fall`)."""
    plan = shorten(plan, stop if stop is not None else math.inf, max_runs)
    path = write_plan(tmp_path / f"{plan['name']}.plan.json", plan)
    out = tmp_path / "out"
    dipc.run(path, out)
    sim = plan["simulation"]
    n = round((sim["stop"] - sim["start"]) / sim["step"])
    dec = plan["logging"].get("decimation", 1)
    logged_k = np.array([k for k in range(n + 1) if k % dec == 0])
    report = {}
    for run in plan["runs"]:
        mcap, _ = run_files(out, plan, run["name"])
        log = read_run(mcap)
        res = PlanMaster(plan, run["name"]).run_all()
        assert_samples_match(res, log, f"{plan['name']}/{run['name']}")
        ours, theirs = {}, {}
        for inst, series in log.fmu.items():
            np.testing.assert_allclose(series.t, res.t[logged_k], rtol=0, atol=1e-12,
                                       err_msg=f"{run['name']}: logged times differ")
            for var, col in series.columns.items():
                assert (inst, var) in res.values, f"{inst}.{var} logged but not read by our master"
                ours[f"{inst}.{var}"] = res.values[(inst, var)][logged_k]
                theirs[f"{inst}.{var}"] = col
        for key, s in log.stimulus.items():
            if "applied" in s.columns:
                ours[f"applied {key}"] = res.applied[key][: len(s.t)]
                theirs[f"applied {key}"] = s["applied"]
        fall = first_fall(ours, theirs)
        if fall is not None:
            # At least the 0.1 s before the fall, else the comparison would say nothing.
            assert fall >= 10, f"{plan['name']}/{run['name']}: fallen at logged point {fall}"
            ours = {k: v[:fall] for k, v in ours.items()}
            theirs = {k: v[:fall] for k, v in theirs.items()}
        report[run["name"]] = assert_close_signals(ours, theirs, ATOL,
                                                   f"{plan['name']}/{run['name']}")
    return report


def closed_loop_plan(plant_fmu, controller_fmu, *, noise: bool, algorithm: str) -> dict:
    plan = base_plan(f"loop_{algorithm}_{'noisy' if noise else 'ideal'}",
                     [("plant", plant_fmu), ("ctrl", controller_fmu)], stop=3.0)
    plan["simulation"]["algorithm"] = algorithm
    plan["parameters"] = [
        {"target": ref("plant", "theta1_start"), "value": {"real": 0.15}},
        {"target": ref("plant", "theta2_start"), "value": {"real": 0.1}},
        {"target": ref("ctrl", "law"), "value": {"integer": 2}},
        {"target": ref("ctrl", "estimator"), "value": {"integer": 4 if noise else 1}},
    ]
    for i, s in enumerate(STATES):
        c = {"from": ref("plant", s), "to": ref("ctrl", f"y_{s}"), "gain": 1.0, "offset": 0.0}
        if noise and i < 3:
            c["noise"] = {"level": {"std": 1e-3}, "seed": 11 + i}
        plan["connections"].append(c)
    plan["connections"].append({"from": ref("ctrl", "u"), "to": ref("plant", "u"),
                                "gain": 1.0, "offset": 0.0})
    plan["stimuli"] = [{"target": ref("plant", "F_dist"), "mode": "set",
                        "signal": {"kind": "pulse_train", "amplitude": 2.0, "period": 1.0,
                                   "width": 0.05, "start": 0.5}}]
    plan["events"] = [{"target": ref("plant", "shift_theta0"), "action": "add", "value": 0.2,
                       "when": {"every": {"first": 1.0, "period": 1.0}}}]
    plan["runs"] = [{"name": "a", "overrides": [], "seed_offset": 0, "labels": {}},
                    {"name": "b", "overrides": [{"target": ref("ctrl", "law"),
                                                 "value": {"integer": 1}}],
                     "seed_offset": 5, "labels": {}}]
    return plan


@pytest.mark.parametrize("algorithm", ["gauss_seidel", "jacobi"])
@pytest.mark.parametrize("noise", [False, True], ids=["ideal", "noisy"])
def test_closed_loop_matches_python_master(plant_fmu, controller_fmu, dipc, tmp_path, algorithm,
                                           noise):
    plan = closed_loop_plan(plant_fmu, controller_fmu, noise=noise, algorithm=algorithm)
    report = compare_plan(dipc, tmp_path, plan, stop=None)
    worst = max(d for run in report.values() for d in run.values())
    if noise:
        # only the last bits of the regenerated samples (platform libm) differ
        assert worst < 1e-11, worst  # measured 1.1e-12
    else:
        assert worst == 0.0, f"the ideal loop is not bit for bit: max difference {worst}"


def test_python_master_detects_a_changed_plant_constant(plant_fmu, controller_fmu, dipc, tmp_path):
    """The coupled comparison is sharp: g + 1e-6 on the Python side only makes it fail."""
    plan = closed_loop_plan(plant_fmu, controller_fmu, noise=True, algorithm="gauss_seidel")
    plan["runs"] = plan["runs"][:1]
    path = write_plan(tmp_path / "p.json", plan)
    out = tmp_path / "out"
    dipc.run(path, out)
    log = read_run(run_files(out, plan, "a")[0])
    tampered = copy.deepcopy(plan)
    tampered["parameters"].append({"target": ref("plant", "g"), "value": {"real": 9.8 + 1e-6}})
    res = PlanMaster(tampered, "a").run_all()
    assert_samples_match(res, log, "tampered g")  # the noise itself is unchanged
    diff = np.max(np.abs(res.values[("plant", "theta1")] - log.fmu["plant"]["theta1"]))
    assert diff > ATOL, f"a 1e-6 change of g went unnoticed (max diff {diff})"


@pytest.mark.parametrize("change", ["seed_offset", "seed", "std", "target"])
def test_regenerated_noise_detects_a_wrong_stream_or_level(plant_fmu, controller_fmu, dipc,
                                                            tmp_path, change):
    """The sample comparison is sharp: regenerating with another repetition (offset 5 read as 6),
    seed, std (x 1.001) or source (the noise keyed as a stimulus) fails it."""
    plan = closed_loop_plan(plant_fmu, controller_fmu, noise=True, algorithm="gauss_seidel")
    plan["runs"] = plan["runs"][1:]  # run b, seed_offset 5
    path = write_plan(tmp_path / "p.json", plan)
    out = tmp_path / "out"
    dipc.run(path, out)
    log = read_run(run_files(out, plan, "b")[0])
    assert_samples_match(PlanMaster(plan, "b").run_all(), log, "unchanged")
    tampered = copy.deepcopy(plan)
    conn = tampered["connections"][1]
    if change == "seed_offset":
        tampered["runs"][0]["seed_offset"] += 1
    elif change == "seed":
        conn["noise"]["seed"] += 1
    elif change == "std":
        conn["noise"]["level"]["std"] *= 1.001
    else:
        # the same samples keyed as a noise stimulus on that input: another stream
        tampered["connections"][1] = {k: v for k, v in conn.items() if k != "noise"}
        tampered["stimuli"].append({"target": conn["to"], "mode": "add",
                                    "signal": {"kind": "noise", **conn["noise"]}})
    res = PlanMaster(tampered, "b").run_all()
    with pytest.raises(AssertionError, match="regenerated samples differ"):
        assert_samples_match(res, log, change)


def paper_examples():
    return sorted((ROOT / "examples").glob("paper_*.dipc"))


def all_examples():
    """Every runnable script under examples/, in every subfolder (the paper's experiments, the
    robustness study and its noise scripts, the feature tour, the cluster's Monte Carlo); not
    examples/common/, which holds the fragments the others `include`."""
    return sorted(p for p in (ROOT / "examples").rglob("*.dipc")
                  if "common" not in p.relative_to(ROOT / "examples").parts)


def test_the_examples_refereed_include_every_subfolder():
    got = {p.relative_to(ROOT / "examples").as_posix() for p in all_examples()}
    for want in ("paper_ideal.dipc", "robustness_roa_noisy.dipc", "cluster/mc40.dipc",
                 "features/05_events.dipc", "robustness_noise/robustness_noise_snr10.dipc"):
        assert want in got, (want, sorted(got))
    assert not any(g.startswith("common/") for g in got)


def test_paper_examples_exist():
    assert paper_examples(), "no examples/paper_*.dipc to validate"


def example_stop(plan: dict) -> float:
    """Short, but long enough to reach the example's first event (+2 s) so events are exercised."""
    firsts = []
    for ev in plan.get("events", []):
        when = ev["when"]
        firsts += list(when["at"]) if "at" in when else [when["every"]["first"]]
    first = min(firsts, default=0.0) - plan["simulation"]["start"]
    return max(SHORT_STOP, min(first + 2.0, 45.0))


@pytest.mark.slow
@pytest.mark.parametrize("example", all_examples(),
                         ids=lambda p: p.relative_to(ROOT / "examples").with_suffix("").as_posix())
def test_example_matches_python_master(example, dipc, tmp_path):
    plan = dipc.plan(example)
    report = compare_plan(dipc, tmp_path, plan, stop=example_stop(plan), max_runs=3)
    (tmp_path / "report.json").write_text(json.dumps(report, indent=1))


def peak_force_and_fall(dipc, tmp_path, example: str, stop: float) -> dict:
    """Per run of `example` over [0, stop]: the largest |u| and whether a link passed ±π/2."""
    plan = shorten(dipc.plan(ROOT / "examples" / f"{example}.dipc"), stop)
    out = tmp_path / example
    dipc.run(write_plan(tmp_path / f"{example}.json", plan), out)
    got = {}
    for run in plan["runs"]:
        log = read_run(run_files(out, plan, run["name"])[0])
        links = np.maximum(np.abs(log.fmu["plant"]["theta1"]), np.abs(log.fmu["plant"]["theta2"]))
        got[run["name"]] = {"u": float(np.max(np.abs(log.fmu["ctrl"]["u"]))),
                            "fell": bool(np.any(links > math.pi / 2)),
                            "theta1_end": float(log.fmu["plant"]["theta1"][-1])}
    return got


def test_the_printed_constants_fall_and_a_28_4_n_ceiling_is_not_why(dipc, tmp_path):
    """docs/reproduction.md, ERRATA 10, pinned: with the paper's printed K the pendulum falls from
    π/6 with the plain law and with the paper's fuzzy scalings (K_E = 3, K_EC = 0.3, K_U = 32),
    and recovers from 5°. The fuzzy law's force saturates at K_U · max FLC = 32 · 8/9 = 28.44 N
    (max FLC from scikit-fuzzy); our own designs recover from π/6 with peaks on either side of
    that value, so the ceiling alone does not explain the fall."""
    from fuzzy_ref import SkfuzzyFlc

    ceiling = 32.0 * SkfuzzyFlc()(1.0, 1.0)
    assert ceiling == pytest.approx(28.444, abs=1e-3)
    printed = peak_force_and_fall(dipc, tmp_path, "paper_constants", 20.0)
    assert printed["paper_K_LQR"]["fell"] and printed["paper_K_FLQR"]["fell"], printed
    assert printed["paper_K_FLQR"]["u"] == pytest.approx(ceiling, rel=1e-6), printed
    five = printed["paper_K_LQR_5deg"]
    assert not five["fell"] and abs(five["theta1_end"]) < 1e-2, printed
    ours = peak_force_and_fall(dipc, tmp_path, "paper_ideal", 3.0)
    assert not ours["LQR"]["fell"] and not ours["FLQR"]["fell"], ours
    assert ours["FLQR"]["u"] < ceiling < ours["LQR"]["u"] < 30.0, ours
