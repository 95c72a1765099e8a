"""Small helpers shared by the tests: fmpy inputs, finding a run's files, comparing trajectories."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def piecewise_input(t: np.ndarray, columns: dict[str, np.ndarray]) -> np.ndarray:
    """fmpy input that holds `columns[name][k]` on [t_k, t_k+1): the value set before step k.

    fmpy interpolates linearly between rows and treats two rows with the same time as a
    discontinuity whose right-hand value applies at that time (`Input.interpolate(after_event=True)`
    in simulateCS). So for every interior point we write (t_k, v_k-1) then (t_k, v_k): at t_k fmpy
    sets exactly v_k, and between points the interpolation of two equal values is that value.
    """
    names = list(columns)
    n = len(t) - 1
    rows = [(t[0], *[columns[c][0] for c in names])]
    for k in range(1, n + 1):
        prev = [columns[c][k - 1] for c in names]
        rows.append((t[k], *prev))
        if k < n:
            rows.append((t[k], *[columns[c][k] for c in names]))
    dtype = [("time", np.float64)] + [(c, np.float64) for c in names]
    return np.array(rows, dtype=dtype)


def run_files(out: Path, plan: dict, run: str) -> tuple[Path, Path | None]:
    """The MCAP of `run` and the experiment's metrics JSON in the output directory: the MCAP the
    results name (relative to the results file), else the plan's `log` pattern."""
    metrics = out / f"{plan['name']}.metrics.json"
    if metrics.exists():
        for r in json.loads(metrics.read_text())["runs"]:
            if r["name"] == run and r.get("mcap"):
                return metrics.parent / r["mcap"], metrics
    mcap = out / plan["logging"]["file"].replace("{plan}", plan["name"]).replace("{run}", run)
    if not mcap.exists():
        found = sorted(out.rglob(f"*{run}*.mcap")) or sorted(out.rglob("*.mcap"))
        if len(found) == 1:
            mcap = found[0]
    return mcap, metrics if metrics.exists() else None


def max_abs_diff(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, f"shapes differ: {a.shape} vs {b.shape}"
    assert not np.isnan(a).any() and not np.isnan(b).any(), "NaN in a compared signal"
    return float(np.max(np.abs(a - b))) if a.size else 0.0


def assert_close_signals(ours: dict[str, np.ndarray], theirs: dict[str, np.ndarray], atol: float,
                         what: str):
    """Every named signal equal within atol; the message lists the worst offenders."""
    assert ours, f"{what}: nothing to compare"
    worst = {name: max_abs_diff(ours[name], theirs[name]) for name in ours}
    bad = {k: v for k, v in worst.items() if not v <= atol}
    assert not bad, f"{what}: signals differ by more than {atol}: {json.dumps(bad, indent=1)}"
    return worst
