"""numpy implementation of docs/metrics.md, written from that page, to referee the runner's metrics."""

from __future__ import annotations

import numpy as np

TOL = 1e-9


def compute(metric: dict, t: np.ndarray, y: np.ndarray) -> float:
    """One plan `Metric` (JSON dict) on the full-rate trajectory (t, y)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    r = metric.get("reference", 0.0)
    win = metric.get("window")
    lo, hi = (t[0], t[-1]) if win is None else (win["from"], win["to"])
    idx = np.flatnonzero((t >= lo - TOL) & (t <= hi + TOL))
    if idx.size == 0:
        raise ValueError("empty window")
    tw, yw = t[idx], y[idx]
    e = yw - r
    kind = metric["kind"]
    name = kind["kind"]
    if name == "overshoot":
        return float(np.max(np.abs(e)))
    if name == "rmse":
        return float(np.sqrt(np.mean(e**2)))
    if name == "max_abs":
        return float(np.max(np.abs(yw)))
    if name == "final":
        return float(yw[-1])
    if name == "steady_state_error":
        tail = kind["tail"]
        sel = tw >= hi - tail - TOL
        sel[-1] = True
        return float(np.mean(np.abs(e[sel])))
    if name == "settling_time":
        band = kind["band"]
        if "absolute" in band:
            b = band["absolute"]
        else:
            b = band["percent_of_peak"] / 100.0 * np.max(np.abs(e))
        outside = np.flatnonzero(np.abs(e) > b)
        if outside.size == 0:
            return 0.0
        j = outside[-1]
        if j == len(e) - 1:
            return float("inf")
        beta = np.sign(e[j]) * b
        s = (e[j] - beta) / (e[j] - e[j + 1])
        ts = tw[j] + s * (tw[j + 1] - tw[j])
        return float(max(ts - lo, 0.0))
    raise ValueError(f"unknown metric kind {name!r}")
