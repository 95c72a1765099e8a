"""The runner's MCAP is readable by the independent `mcap` package and follows the documented layout."""

from __future__ import annotations

import numpy as np
from mcap.reader import make_reader
from mcap_log import read_run

from conftest import write_plan
from helpers import run_files
from test_single_fmu import plant_plan


def test_mcap_layout_times_and_decimation(plant_fmu, dipc, tmp_path):
    plan = plant_plan(plant_fmu, stop=0.5)
    plan["logging"]["decimation"] = 7
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    mcap, _ = run_files(out, plan, "main")
    with open(mcap, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None, "a finished run has a summary section (indexed file)"
        topics = {c.topic for c in summary.channels.values()}
    assert "/fmu/plant" in topics
    assert "/stimulus/plant" in topics
    log = read_run(mcap)
    plant = log.fmu["plant"]
    n = 500
    # initial point and every 7th point (t_n only if n % 7 == 0)
    ks = np.array([k for k in range(n + 1) if k % 7 == 0])
    np.testing.assert_allclose(plant.t, ks * 1e-3, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(plant.log_time, np.round(plant.t * 1e9).astype(np.int64))
    for v in ["theta0", "theta1", "theta2", "dtheta0", "dtheta1", "dtheta2"]:
        assert v in plant.columns
    # stimuli are logged at full rate, k = 0 .. n-1
    u = log.stimulus[("plant", "u")]
    assert len(u.t) == n
    assert {"value", "applied"} <= set(u.columns)


def _run_plant(dipc, plant_fmu, tmp_path, name, *extra):
    plan = plant_plan(plant_fmu, stop=0.3)
    out = tmp_path / name
    dipc.call("run", write_plan(tmp_path / f"{name}.json", plan), "--out", out, *extra)
    mcap, _ = run_files(out, plan, "main")
    return mcap


def test_ros1_messages_decode_the_same_with_mcap_ros1_support(plant_fmu, dipc, tmp_path):
    """The default binary encoding, read by the independent genpy-based decoder Foxglove's
    Python tooling ships (mcap-ros1-support), gives exactly what our numpy decoder gives."""
    from mcap_ros1.decoder import DecoderFactory

    mcap = _run_plant(dipc, plant_fmu, tmp_path, "ros1")
    ours = read_run(mcap)
    decoded: dict[str, list] = {}
    names: dict[str, list[str]] = {}
    with open(mcap, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _message, msg in reader.iter_decoded_messages():
            if channel.topic == "/log":
                continue
            assert channel.message_encoding == "ros1" and schema.encoding == "ros1msg"
            decoded.setdefault(channel.topic, []).append(msg)
            names.setdefault(channel.topic, msg.__slots__)
    assert {"/fmu/plant", "/stimulus/plant"} <= set(decoded)
    assert set(decoded) - {"/fmu/plant"} == {f"/stimulus/{i}" for i, _ in ours.stimulus}
    plant, fields = decoded["/fmu/plant"], names["/fmu/plant"]
    assert fields[0] == "t" and len(plant) == len(ours.fmu["plant"].t) == 301
    np.testing.assert_array_equal([m.t for m in plant], ours.fmu["plant"].t)
    # Our FMUs' names are legal ROS field names, so field i is FMI variable i.
    fmi = list(ours.fmu["plant"].columns)
    assert fields[1:] == fmi
    for name in fmi:
        np.testing.assert_array_equal([getattr(m, name) for m in plant], ours.fmu["plant"][name])
    # One message per point per instance; each input is a nested dipc/StimulusSample.
    for (inst, var), ser in ours.stimulus.items():
        msgs = decoded[f"/stimulus/{inst}"]
        np.testing.assert_array_equal([m.t for m in msgs], ser.t)
        np.testing.assert_array_equal([getattr(m, var).value for m in msgs], ser["value"])
        np.testing.assert_array_equal([getattr(m, var).applied for m in msgs], ser["applied"])


def test_json_encoding_carries_bit_identical_values(plant_fmu, dipc, tmp_path):
    binary = read_run(_run_plant(dipc, plant_fmu, tmp_path, "ros1"))
    text = read_run(_run_plant(dipc, plant_fmu, tmp_path, "json", "--mcap-encoding", "json"))
    assert set(text.fmu["plant"].columns) == set(binary.fmu["plant"].columns)
    np.testing.assert_array_equal(text.fmu["plant"].t, binary.fmu["plant"].t)
    for name, col in binary.fmu["plant"].columns.items():
        np.testing.assert_array_equal(text.fmu["plant"][name], col, err_msg=name)
    assert set(text.stimulus) == set(binary.stimulus) != set()
    for key, ser in binary.stimulus.items():
        for name, col in ser.columns.items():
            np.testing.assert_array_equal(text.stimulus[key][name], col, err_msg=f"{key} {name}")


def test_two_runs_of_one_plan_write_byte_identical_files(plant_fmu, dipc, tmp_path):
    """The file is a function of the plan: message order and chunk boundaries do not depend on
    the writer thread's timing (docs/runner.md, "MCAP layout")."""
    plan = plant_plan(plant_fmu, stop=2.0)
    path = write_plan(tmp_path / "p.json", plan)
    files = []
    for name in ("a", "b"):
        dipc.call("run", path, "--out", tmp_path / name)
        mcap, _ = run_files(tmp_path / name, plan, "main")
        files.append(mcap.read_bytes())
    assert len(files[0]) > 10_000
    assert files[0] == files[1]


def test_a_sharded_run_writes_the_same_file_as_the_unsharded_run(plant_fmu, dipc, tmp_path):
    """docs/cluster.md: a shard runs its runs exactly as the whole plan would, down to the bytes
    of their MCAP files."""
    plan = plant_plan(plant_fmu, stop=1.0)
    plan["runs"] = [{"name": n, "overrides": [], "seed_offset": i, "labels": {}}
                    for i, n in enumerate(("first", "second"))]
    path = write_plan(tmp_path / "p.json", plan)
    dipc.call("run", path, "--out", tmp_path / "all")
    dipc.call("run", path, "--shard", "1/2", "--out", tmp_path / "shard")
    whole, _ = run_files(tmp_path / "all", plan, "second")
    shard, _ = run_files(tmp_path / "shard", plan, "second")
    assert whole.read_bytes() == shard.read_bytes()
