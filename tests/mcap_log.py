"""Read a `dipc run` MCAP file with the `mcap` package (an independent reader of our writer).

Layout (docs/runner.md): topic `/fmu/<instance>` carries JSON `{"t": s, "<var>": value, ...}` per
logged point; `/stimulus/<instance>/<variable>` carries `{"t": t, "value": v, "applied": u}` at every
communication point; `/log` carries foxglove.Log. `log_time` is the simulation time in ns.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader


@dataclass
class Series:
    """One topic's messages as columns: `t` (s), `log_time` (ns) and one array per JSON key."""

    t: np.ndarray
    log_time: np.ndarray
    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]


@dataclass
class RunLog:
    fmu: dict[str, Series] = field(default_factory=dict)
    stimulus: dict[tuple[str, str], Series] = field(default_factory=dict)
    log: list[dict] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    topics: set[str] = field(default_factory=set)


def _series(rows: list[tuple[int, dict]]) -> Series:
    keys: list[str] = []
    for _, msg in rows:
        for k in msg:
            if k != "t" and k not in keys:
                keys.append(k)
    cols = {
        k: np.array([float(m[k]) if m.get(k) is not None else np.nan for _, m in rows])
        for k in keys
    }
    return Series(
        t=np.array([float(m["t"]) for _, m in rows]),
        log_time=np.array([lt for lt, _ in rows], dtype=np.int64),
        columns=cols,
    )


def read_run(path: str | Path, validate_crcs: bool = True) -> RunLog:
    """Parse every message of the file; raises if the file is not a readable MCAP."""
    raw: dict[str, list[tuple[int, dict]]] = {}
    out = RunLog()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=validate_crcs)
        for _schema, channel, message in reader.iter_messages(log_time_order=True):
            out.topics.add(channel.topic)
            if channel.message_encoding != "json":
                continue
            msg = json.loads(message.data)
            if channel.topic == "/log":
                out.log.append(msg)
            else:
                raw.setdefault(channel.topic, []).append((message.log_time, msg))
        for md in reader.iter_metadata():
            out.metadata[md.name] = dict(md.metadata)
    for topic, rows in raw.items():
        parts = topic.strip("/").split("/")
        if parts[0] == "fmu" and len(parts) == 2:
            out.fmu[parts[1]] = _series(rows)
        elif parts[0] == "stimulus" and len(parts) == 3:
            out.stimulus[(parts[1], parts[2])] = _series(rows)
    return out
