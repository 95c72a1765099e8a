"""Read a `dipc run` MCAP file with the `mcap` package (an independent reader of our writer).

Layout (docs/runner.md): topic `/fmu/<instance>` carries `t` and every logged variable per logged
point; `/stimulus/<instance>` carries, at every communication point, `t` and per stimulated or noisy
input of the instance its `value` and `applied` (a nested `dipc/StimulusSample` in ROS 1, an object
`{"value", "applied"}` in JSON); both are ROS 1 binary messages (`ros1msg` schema: packed
little-endian fields, FMI names in the channel metadata `fmi_variables`) or, with
`dipc run --mcap-encoding json`, JSON objects. `RunLog.stimulus` splits each instance's messages
into one `Series` per input, keyed (instance, variable). `/log`
carries JSON foxglove.Log. `log_time` is the simulation time in ns.

The ROS 1 messages are decoded here with numpy from the schema text (fast, whole columns at once);
a topic with `string` fields (FMI String outputs: a u32 byte count, then UTF-8) has messages of
varying size and is decoded message by message. String columns are numpy object arrays of `str`,
the others float arrays. `test_mcap.py` checks this decoder against `mcap_ros1`'s genpy-based one.
"""

from __future__ import annotations

import json
import struct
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


def _column(values: list) -> np.ndarray:
    """JSON values of one key: strings stay `str` (object array), the rest become floats."""
    if any(isinstance(v, str) for v in values):
        return np.array(values, dtype=object)
    return np.array([float(v) if v is not None else np.nan for v in values])


def _series(rows: list[tuple[int, dict]], rename: dict[str, str]) -> Series:
    keys: list[str] = []
    for _, msg in rows:
        for k in msg:
            if k != "t" and k not in keys:
                keys.append(k)
    cols = {rename.get(k, k): _column([m.get(k) for _, m in rows]) for k in keys}
    return Series(
        t=np.array([float(m["t"]) for _, m in rows]),
        log_time=np.array([lt for lt, _ in rows], dtype=np.int64),
        columns=cols,
    )


_ROS1_TYPES = {"float64": "<f8", "int32": "<i4", "bool": "u1", "string": None}


def ros1_fields(schema_text: str) -> list[tuple[str, str]]:
    """(field name, ROS type) of a `ros1msg` schema of float64/int32/bool/string fields, names as
    in the schema (legal and unique; the FMI names are in the channel metadata)."""
    fields = []
    for line in schema_text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        ty, name = line.split()
        if ty not in _ROS1_TYPES:
            raise ValueError(f"unsupported ros1 field type {ty!r}")
        fields.append((name, ty))
    return fields


def ros1_dtype(schema_text: str) -> np.dtype:
    """The packed numpy dtype of a `ros1msg` schema of float64/int32/bool fields (a schema with
    `string` fields has none: its messages vary in size)."""
    fields = ros1_fields(schema_text)
    if any(ty == "string" for _, ty in fields):
        raise ValueError("a schema with string fields has no fixed dtype")
    return np.dtype([(n, _ROS1_TYPES[ty]) for n, ty in fields])  # packed: no padding


def _ros1_decode(fields: list[tuple[str, str]], data: bytes) -> list:
    """One message of a schema with `string` fields: its values in field order."""
    out, off = [], 0
    for _, ty in fields:
        if ty == "string":
            (n,) = struct.unpack_from("<I", data, off)
            out.append(data[off + 4:off + 4 + n].decode("utf-8"))
            off += 4 + n
        else:
            dt = np.dtype(_ROS1_TYPES[ty])
            out.append(float(np.frombuffer(data, dtype=dt, count=1, offset=off)[0]))
            off += dt.itemsize
    if off != len(data):
        raise ValueError(f"a message is {len(data)} bytes long, its fields {off}")
    return out


def _ros1_string_series(fields: list[tuple[str, str]], rename: dict[str, str],
                        rows: list[tuple[int, bytes]]) -> Series:
    decoded = [_ros1_decode(fields, data) for _, data in rows]
    cols = {}
    for i, (name, ty) in enumerate(fields[1:], start=1):
        values = [m[i] for m in decoded]
        cols[rename.get(name, name)] = (np.array(values, dtype=object) if ty == "string"
                                        else np.array(values, dtype=float))
    return Series(t=np.array([m[0] for m in decoded], dtype=float),
                  log_time=np.array([lt for lt, _ in rows], dtype=np.int64), columns=cols)


def _fmi_names(channel) -> tuple[list[str], list[str]] | None:
    """(fields, FMI names) of an `/fmu/*` or `/stimulus/*` channel from its metadata, if it has
    them."""
    names, fields = channel.metadata.get("fmi_variables"), channel.metadata.get("fields")
    if names is None or fields is None:
        return None
    names, fields = json.loads(names), json.loads(fields)
    if len(names) != len(fields):
        raise ValueError(f"{channel.topic}: {len(names)} FMI names for {len(fields)} fields")
    return fields, names


def _is_stimulus(topic: str) -> bool:
    parts = topic.strip("/").split("/")
    return parts[0] == "stimulus" and len(parts) == 2


def _ros1_series(dtype: np.dtype, rename: dict[str, str], rows: list[tuple[int, bytes]]) -> Series:
    if any(len(data) != dtype.itemsize for _, data in rows):
        raise ValueError(f"a message is not {dtype.itemsize} bytes long")
    arr = np.frombuffer(b"".join(data for _, data in rows), dtype=dtype)
    time, *fields = dtype.names
    return Series(
        t=arr[time].astype(float),
        log_time=np.array([lt for lt, _ in rows], dtype=np.int64),
        columns={rename.get(f, f): arr[f].astype(float) for f in fields},
    )


def read_run(path: str | Path, validate_crcs: bool = True) -> RunLog:
    """Parse every message of the file; raises if the file is not a readable MCAP."""
    raw: dict[str, list[tuple[int, dict]]] = {}
    raw_ros1: dict[str, tuple[str, list[tuple[int, bytes]]]] = {}
    renames: dict[str, dict[str, str]] = {}  # per topic: field/key -> FMI name
    stim_fields: dict[str, tuple[list[str], list[str]]] = {}  # /stimulus/*: (fields, FMI names)
    out = RunLog()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=validate_crcs)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            out.topics.add(channel.topic)
            if channel.topic not in renames:
                mapping = _fmi_names(channel)
                renames[channel.topic] = dict(zip(*mapping)) if mapping else {}
                if _is_stimulus(channel.topic):
                    if mapping is None:
                        raise ValueError(f"{channel.topic}: no fmi_variables/fields metadata")
                    stim_fields[channel.topic] = mapping
            if channel.message_encoding == "ros1":
                if channel.topic not in raw_ros1:
                    raw_ros1[channel.topic] = (schema.data.decode(), [])
                raw_ros1[channel.topic][1].append((message.log_time, message.data))
                continue
            if channel.message_encoding != "json":
                continue
            msg = json.loads(message.data)
            if channel.topic == "/log":
                out.log.append(msg)
            else:
                raw.setdefault(channel.topic, []).append((message.log_time, msg))
        for md in reader.iter_metadata():
            out.metadata[md.name] = dict(md.metadata)
    for topic in [t for t in list(raw) + list(raw_ros1) if _is_stimulus(t)]:
        fields, names = stim_fields[topic]
        inst = topic.strip("/").split("/")[1]
        if topic in raw:
            rows = raw.pop(topic)
            t = np.array([float(m["t"]) for _, m in rows])
            lt = np.array([lt for lt, _ in rows], dtype=np.int64)
            for f, name in zip(fields, names):
                out.stimulus[(inst, name)] = Series(t=t, log_time=lt, columns={
                    c: _column([m[f][c] for _, m in rows]) for c in ("value", "applied")})
        else:
            _, rows = raw_ros1.pop(topic)
            dtype = np.dtype([("t", "<f8")] + [(f"{f}.{c}", "<f8") for f in fields
                                                 for c in ("value", "applied")])
            ser = _ros1_series(dtype, {}, rows)
            for f, name in zip(fields, names):
                out.stimulus[(inst, name)] = Series(t=ser.t, log_time=ser.log_time, columns={
                    c: ser[f"{f}.{c}"] for c in ("value", "applied")})
    series = {topic: _series(rows, renames[topic]) for topic, rows in raw.items()}
    for topic, (schema_text, rows) in raw_ros1.items():
        fields = ros1_fields(schema_text)
        if any(ty == "string" for _, ty in fields):
            series[topic] = _ros1_string_series(fields, renames[topic], rows)
        else:
            series[topic] = _ros1_series(ros1_dtype(schema_text), renames[topic], rows)
    for topic, ser in series.items():
        parts = topic.strip("/").split("/")
        if parts[0] == "fmu" and len(parts) == 2:
            out.fmu[parts[1]] = ser
    return out
