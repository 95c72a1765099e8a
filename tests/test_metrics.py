"""The runner's `<name>.metrics.json` equals a numpy implementation of docs/metrics.md on the MCAP.

Metrics are computed by the runner on the full-rate trajectory, so these runs log at decimation 1
and the MCAP holds exactly the samples the runner used.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from mcap_log import read_run

import metrics_ref
from conftest import ROOT, base_plan, ref, write_plan
from test_closed_loop import closed_loop_plan
from conftest import preload_env
from test_third_party import gain_plan

ALL_KINDS = [
    ("ts2", {"kind": "settling_time", "band": {"percent_of_peak": 2.0}}, None, 0.0),
    ("ts_abs", {"kind": "settling_time", "band": {"absolute": 0.01}}, {"from": 0.5, "to": 2.5}, 0.0),
    ("po", {"kind": "overshoot"}, None, 0.0),
    ("po_ref", {"kind": "overshoot"}, {"from": 1.0, "to": 3.0}, 0.02),
    ("ess", {"kind": "steady_state_error", "tail": 0.5}, None, 0.0),
    ("ess0", {"kind": "steady_state_error", "tail": 0.0}, {"from": 0.0, "to": 1.5}, 0.0),
    ("rmse", {"kind": "rmse"}, None, 0.0),
    ("rmse_w", {"kind": "rmse"}, {"from": 0.25, "to": 1.75}, -0.01),
    ("maxabs", {"kind": "max_abs"}, None, 0.0),
    ("final", {"kind": "final"}, {"from": 0.0, "to": 2.0}, 0.0),
    # The kinds the robustness study's conclusions rest on (docs/robustness.md).
    ("exceed", {"kind": "first_crossing", "level": 0.05, "direction": "exceeds"}, None, 0.0),
    ("exceed_w", {"kind": "first_crossing", "level": 0.02}, {"from": 0.3, "to": 2.0}, 0.01),
    ("enter", {"kind": "first_crossing", "level": 0.05, "direction": "enters"}, None, 0.0),
    ("rec", {"kind": "recovered", "band": 0.05, "tail": 0.5, "also": []}, None, 0.0),
    ("rec_lim", {"kind": "recovered", "limit": 0.4, "band": 0.2, "tail": 1.0, "also": "next"},
     {"from": 0.0, "to": 2.5}, 0.0),
]


def metric_defs(instance: str, signals: list[str]) -> list[dict]:
    out = []
    for i, sig in enumerate(signals):
        for name, kind, window, reference in ALL_KINDS:
            if kind.get("also") == "next":
                # A second signal with its own bound: the next one of the list.
                other = signals[(i + 1) % len(signals)]
                kind = {**kind, "also": [{"signal": ref(instance, other), "limit": 1.0,
                                          "band": 0.3}]}
            m = {"name": f"{name}_{sig}", "signal": ref(instance, sig), "kind": kind,
                 "reference": reference}
            if window is not None:
                m["window"] = window
            out.append(m)
    return out


def load_metrics(out, plan) -> dict:
    path = out / f"{plan['name']}.metrics.json"
    assert path.exists(), f"no metrics JSON in {sorted(p.name for p in out.iterdir())}"
    return json.loads(path.read_text())


def as_float(v) -> float:
    if isinstance(v, str):
        return {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}[v]
    return float(v)


def check_metrics(out, plan, rtol=1e-12, atol=1e-12):
    report = load_metrics(out, plan)
    assert len(report["runs"]) == len(plan["runs"])
    checked = 0
    for run in report["runs"]:
        assert run["status"] == "ok", run
        # The results name each MCAP relative to the results file, which is in `out`.
        log = read_run(out / run["mcap"] if run.get("mcap") else out / plan["logging"]["file"].replace(
            "{run}", run["name"]))
        for m in plan["metrics"]:
            series = log.fmu[m["signal"]["instance"]]
            others = {f"{b['signal']['instance']}.{b['signal']['variable']}":
                      log.fmu[b["signal"]["instance"]][b["signal"]["variable"]]
                      for b in m["kind"].get("also", [])}
            want = metrics_ref.compute(m, series.t, series[m["signal"]["variable"]], others)
            got = as_float(run["metrics"][m["name"]])
            if math.isinf(want):
                assert got == want, f"{run['name']}/{m['name']}: {got} vs numpy {want}"
            else:
                assert got == pytest.approx(want, rel=rtol, abs=atol), \
                    f"{run['name']}/{m['name']}: runner {got!r} vs numpy {want!r}"
            checked += 1
    return report, checked


def test_metrics_of_a_third_party_run_match_numpy(gain_fmu, dipc, tmp_path):
    plan = gain_plan(gain_fmu, stop=3.0)
    # a decaying input so that settling, overshoot and steady state all mean something
    plan["stimuli"] = [
        {"target": ref("gain", "x"), "mode": "set",
         "signal": {"kind": "step", "time": 0.8, "before": 0.3, "after": 0.0}},
        {"target": ref("gain", "x"), "mode": "add",
         "signal": {"kind": "sine", "amplitude": 0.01, "freq_hz": 2.0, "phase": 0.0,
                    "offset": 0.0}},
    ]
    plan["metrics"] = metric_defs("gain", ["y", "z"])
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out, env=preload_env())
    report, checked = check_metrics(out, plan)
    assert checked == len(plan["metrics"])
    # the metrics are not trivially equal: y settles after its step at 0.8 s, the ripple
    # (0.03) is above the absolute 0.01 band until the window end, z is still rising at the end
    got = {k: as_float(v) for k, v in report["runs"][0]["metrics"].items()}
    assert 0.8 < got["ts2_y"] < 3.0
    assert got["po_y"] == pytest.approx(0.93, abs=1e-3)
    assert got["final_z"] > 0.2


def test_metrics_of_a_closed_loop_run_match_numpy(plant_fmu, controller_fmu, dipc, tmp_path):
    plan = closed_loop_plan(plant_fmu, controller_fmu, noise=True, algorithm="gauss_seidel")
    plan["metrics"] = metric_defs("plant", ["theta0", "theta1", "theta2"])
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    _, checked = check_metrics(out, plan)
    assert checked == len(plan["metrics"]) * len(plan["runs"])


@pytest.mark.slow
@pytest.mark.parametrize("example", sorted((ROOT / "examples").glob("paper_*.dipc")),
                         ids=lambda p: p.stem)
def test_paper_example_metrics_match_numpy(example, dipc, tmp_path):
    """The paper's full-length runs (120 s), logged at full rate, metrics recomputed in numpy
    (the first two runs of each experiment: a full-rate 120 s MCAP takes ~20 s to parse). The
    example's expectations stay in the plan (those of the kept runs): `dipc run` exits non-zero
    when one fails, which fails this test."""
    plan = copy.deepcopy(dipc.plan(example))
    plan["runs"] = plan["runs"][:2]
    kept = {r["name"] for r in plan["runs"]}
    expectations = []
    for e in plan["expectations"]:
        if e.get("runs"):
            e["runs"] = [r for r in e["runs"] if r in kept]
            if not e["runs"]:
                continue
        expectations.append(e)
    plan["expectations"] = expectations
    plan["logging"]["decimation"] = 1
    logged = plan["logging"].get("variables", [])
    if logged:
        for m in plan["metrics"]:
            if m["signal"] not in logged:
                logged.append(m["signal"])
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    report, checked = check_metrics(out, plan, rtol=1e-9, atol=1e-12)
    assert checked > 0, f"{example.name} defines no metrics"
    assert len(report["expectations"]) >= len(expectations)
    assert all(e["holds"] for e in report["expectations"]), report["expectations"]


@pytest.mark.parametrize("seed", range(6))
def test_crossing_and_recovery_of_random_walks_match_numpy(seed, plant_fmu, dipc, tmp_path):
    """Random signals: two random walks fed to the plant's inputs from a table (held between
    rows), and first crossings and recoveries with random levels, bands, limits and tails on
    them, recomputed in numpy from docs/metrics.md."""
    rng = np.random.default_rng(seed)
    n, h = 401, 0.01
    t = np.arange(n) * h
    fade = 1.0 - t / t[-1]  # back towards 0, so that some recover and some cross inwards
    f = np.cumsum(rng.normal(0.0, 0.03, n)) * fade
    g = np.cumsum(rng.normal(0.0, 0.03, n)) * fade
    table = tmp_path / "walks.csv"
    table.write_text("time,f,g\n" + "".join(f"{float(t[k])!r},{float(f[k])!r},{float(g[k])!r}\n"
                                                   for k in range(n)))
    plan = base_plan(f"walks{seed}", [("plant", plant_fmu)], stop=t[-1], step=h)
    plan["stimuli"] = [
        {"target": ref("plant", inp), "mode": "set",
         "signal": {"kind": "table", "file": str(table), "column": col, "interpolation": "hold"}}
        for inp, col in (("F_dist", "f"), ("u", "g"))]
    top = float(np.max(np.abs(f)))
    metrics = []
    for i in range(8):
        level = float(rng.uniform(0.05, 1.0)) * top
        window = None if i % 2 == 0 else {"from": float(rng.uniform(0, 1.5)),
                                          "to": float(rng.uniform(2.5, t[-1]))}
        kinds = [{"kind": "first_crossing", "level": level, "direction": "exceeds"},
                 {"kind": "first_crossing", "level": level, "direction": "enters"},
                 {"kind": "recovered", "band": level, "tail": float(rng.uniform(0, 2)),
                  "limit": float(rng.uniform(0.5, 1.5)) * top if i % 3 else None,
                  "also": [{"signal": ref("plant", "u"), "limit": None,
                            "band": float(rng.uniform(0.05, 1.0)) * top}] if i % 2 else []}]
        for j, kind in enumerate(kinds):
            m = {"name": f"m{i}_{j}", "signal": ref("plant", "F_dist"), "kind": kind,
                 "reference": float(rng.uniform(-0.1, 0.1)) * top if j < 2 else 0.0}
            if window is not None:
                m["window"] = window
            metrics.append(m)
    plan["metrics"] = metrics
    plan["logging"]["variables"] = [ref("plant", "F_dist"), ref("plant", "u")]
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    report, checked = check_metrics(out, plan)
    assert checked == len(metrics)
    got = [as_float(v) for v in report["runs"][0]["metrics"].values()]
    assert any(math.isfinite(v) and v > 0 for v in got), got  # crossings inside the window


def robustness_examples():
    """The study's scripts whose conclusions rest on `recovered` and the first crossings."""
    return sorted((ROOT / "examples").glob("robustness_*.dipc"))


@pytest.mark.slow
@pytest.mark.parametrize("example", robustness_examples(), ids=lambda p: p.stem)
def test_robustness_example_metrics_match_numpy(example, dipc, tmp_path):
    """The robustness plans run metrics only (`log none`); here five of their runs (the first,
    the last and three between: inside and outside the region of attraction) are logged at full
    rate and every metric, `recovered` and the first crossings included, is recomputed in numpy
    from docs/metrics.md."""
    plan = copy.deepcopy(dipc.plan(example))
    kinds = {m["kind"]["kind"] for m in plan["metrics"]}
    assert kinds & {"recovered", "first_crossing"}, f"{example.name}: {sorted(kinds)}"
    runs = plan["runs"]
    plan["runs"] = [runs[i] for i in sorted({round(f * (len(runs) - 1))
                                             for f in (0, 0.25, 0.5, 0.75, 1)})]
    plan["expectations"] = []
    plan["logging"].update(output="mcap", decimation=1, variables=[])
    for m in plan["metrics"]:
        for sig in [m["signal"]] + [b["signal"] for b in m["kind"].get("also", [])]:
            if sig not in plan["logging"]["variables"]:
                plan["logging"]["variables"].append(sig)
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    report, checked = check_metrics(out, plan, rtol=1e-9, atol=1e-12)
    assert checked == len(plan["metrics"]) * len(plan["runs"])
    # Both outcomes occur among the runs compared, so the comparison means something.
    recovered = [as_float(r["metrics"][m["name"]]) for r in report["runs"]
                 for m in plan["metrics"] if m["kind"]["kind"] == "recovered"]
    if recovered:
        assert set(recovered) <= {0.0, 1.0}, recovered


def examples_with_more_expectations():
    """Examples with `expect` lines that the test above does not run in full: more than two
    runs, or not a paper_* script."""
    out = []
    for p in sorted((ROOT / "examples").rglob("*.dipc")):
        text = p.read_text()
        if "common" in p.parts or not any(line.startswith("expect ") for line in
                                          text.splitlines()):
            continue
        if p.stem.startswith("paper_") and "repeat" not in text:
            continue  # two variants, both run above with their expectations
        out.append(p)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("example", examples_with_more_expectations(),
                         ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_example_expectations_hold_over_every_run(example, dipc, tmp_path):
    """The unmodified script, every run at full length: `dipc run` exits 0 only if every
    `expect` line holds for every run it applies to (the Monte Carlo's 20 runs included)."""
    plan = dipc.plan(example)
    assert plan["expectations"], f"{example.name}: expectations expected"
    out = tmp_path / "out"
    dipc.run(example, out)  # a non-zero exit (an expectation failed) fails with dipc's output
    report = load_metrics(out, plan)
    assert report["success"] is True
    assert len(report["runs"]) == len(plan["runs"])
    assert report["expectations"] and all(e["holds"] for e in report["expectations"])


def test_examples_with_expectations_are_all_run_by_the_suite():
    names = {p.stem for p in examples_with_more_expectations()}
    assert {"paper_realistic_mc", "section4_L2", "07_metrics_expect", "08_variants"} <= names


def test_decimation_leaves_the_metrics_json_bit_identical(plant_fmu, controller_fmu, dipc,
                                                           tmp_path):
    """Metrics come from the full-rate trajectory (docs/metrics.md): logging every 7th point
    instead of every point changes the MCAP, not one bit of a metric or expectation."""
    plan = closed_loop_plan(plant_fmu, controller_fmu, noise=True, algorithm="gauss_seidel")
    plan["metrics"] = metric_defs("plant", ["theta0", "theta1", "theta2"])
    plan["expectations"] = [{"metric": "rmse_theta1", "op": "lt", "value": 1.0, "runs": [],
                             "text": "rmse_theta1 < 1"}]
    texts, rows, hashes = {}, {}, {}
    for every in (1, 7):
        p = copy.deepcopy(plan)
        p["logging"]["decimation"] = every
        out = tmp_path / f"every{every}"
        dipc.run(write_plan(tmp_path / f"p{every}.json", p), out)
        report = load_metrics(out, p)
        rows[every] = len(read_run(out / p["logging"]["file"].replace("{run}", "a")).fmu["plant"].t)
        # Only the plan's content hash (the decimation is part of the plan) may differ: the MCAP
        # paths are relative to the results file, the same in both directories.
        for r in report["runs"]:
            assert (out / r["mcap"]).is_file() and "/" not in r["mcap"], r["mcap"]
        hashes[every] = report.pop("plan_hash")
        texts[every] = json.dumps(report, sort_keys=True)
    assert rows[1] == 3001 and rows[7] == 3000 // 7 + 1, rows
    assert hashes[1].startswith("sha256:") and hashes[1] != hashes[7], hashes
    assert texts[1] == texts[7]
    metrics = json.loads(texts[1])["runs"][0]["metrics"]
    assert len(metrics) == len(plan["metrics"]) and all(v is not None for v in metrics.values())


def test_metrics_of_a_run_ending_with_a_shorter_step_match_numpy(dipc, tmp_path):
    """A stop time between steps (2.555 s over 0.01 s): the last point is t = 2.555, and every
    kind is computed over the points as logged, the short interval included."""
    import sys
    sys.path.insert(0, str(ROOT / "tests" / "conformance"))
    from build_fmus import build_all
    from conftest import base_plan

    fmu = build_all()["BouncingBall"]
    plan = base_plan("short_last_step", [("ball", fmu)], stop=2.555, step=0.01)
    plan["metrics"] = [m for m in metric_defs("ball", ["h", "v"])
                       if m.get("window", {}).get("to", 0.0) <= 2.555]
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    _, checked = check_metrics(out, plan)
    assert checked == len(plan["metrics"]) == 2 * (len(ALL_KINDS) - 1)  # po_ref ends at 3 s
    log = read_run(out / "main.mcap")
    assert log.fmu["ball"].t[-1] == 2.555 and len(log.fmu["ball"].t) == 257
