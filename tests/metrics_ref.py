"""numpy implementation of docs/metrics.md, written from that page, to referee the runner's metrics."""

from __future__ import annotations

import math

import numpy as np

TOL = 1e-9


def compute(metric: dict, t: np.ndarray, y: np.ndarray,
            others: dict[str, np.ndarray] | None = None) -> float:
    """One plan `Metric` (JSON dict) on the full-rate trajectory (t, y); `others` maps
    "instance.variable" to the samples (at the same t) of the further signals a `recovered`
    metric reads (its `also`)."""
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
    if name == "first_crossing":
        return _first_crossing(tw, e, lo, kind["level"], kind.get("direction", "exceeds"))
    if name == "recovered":
        bounds = [(yw, kind.get("limit"), kind["band"])]
        for b in kind.get("also", []):
            key = f"{b['signal']['instance']}.{b['signal']['variable']}"
            bounds.append((np.asarray(others[key], float)[idx], b.get("limit"), b["band"]))
        return _recovered(tw, hi, kind["tail"], bounds)
    raise ValueError(f"unknown metric kind {name!r}")


def _first_crossing(tw: np.ndarray, e: np.ndarray, start: float, level: float,
                    direction: str) -> float:
    """docs/metrics.md "First crossing": the first window sample on the far side of the level,
    the crossing placed on the chord from the sample before it, where it meets the edge on the
    side of the sample beyond the level; seconds from the window start."""
    if direction == "exceeds":
        far = np.abs(e) > level
    elif direction == "enters":
        far = np.abs(e) <= level
    else:
        raise ValueError(f"unknown direction {direction!r}")
    hits = np.flatnonzero(far)
    if hits.size == 0:
        return float("inf")
    j = int(hits[0])
    if j == 0:
        return 0.0
    outer = e[j] if direction == "exceeds" else e[j - 1]
    edge = math.copysign(level, outer)
    s = (edge - e[j - 1]) / (e[j] - e[j - 1])
    return float(tw[j - 1] + s * (tw[j] - tw[j - 1]) - start)


def _recovered(tw: np.ndarray, end: float, tail: float, bounds) -> float:
    """docs/metrics.md "Recovered": 1 when every signal stays within its limit (if any) over the
    whole window and inside its band over the tail (at least the last sample), else 0; raw
    values, and a non-finite value is a fall (every comparison with NaN is false)."""
    in_tail = tw >= min(end - tail, tw[-1]) - 1e-9
    for y, limit, band in bounds:
        a = np.abs(y)
        within_limit = limit is None or bool(np.all(a <= limit))
        if not (within_limit and bool(np.all(a[in_tail] <= band))):
            return 0.0
    return 1.0
