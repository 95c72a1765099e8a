"""`dipc recover` (docs/cluster.md): an MCAP file cut short, or left by a SIGKILLed run, becomes a
valid indexed file that the independent `mcap` package reads through its summary, holding exactly
the messages of the complete chunks (a prefix of what the whole run wrote on each channel)."""

from __future__ import annotations

import signal
import subprocess
import time

from mcap.reader import make_reader

from conftest import base_plan, ref, write_plan


def _plan(plant_fmu, stop):
    plan = base_plan("recover", [("plant", plant_fmu)], stop=stop)
    plan["parameters"] = [{"target": ref("plant", "theta1_start"), "value": {"real": 0.05}}]
    plan["stimuli"] = [{"target": ref("plant", "u"), "mode": "set",
                        "signal": {"kind": "sine", "amplitude": 2.0, "freq_hz": 1.3,
                                   "phase": 0.2, "offset": 0.0}}]
    return plan


def _indexed(path):
    """Messages per topic read through the summary's chunk indexes, and the summary."""
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None, f"{path} has no summary: not an indexed file"
        per_topic: dict[str, list] = {}
        for _, channel, message in reader.iter_messages():
            per_topic.setdefault(channel.topic, []).append((message.log_time, bytes(message.data)))
    n = sum(len(v) for v in per_topic.values())
    assert summary.statistics.message_count == n
    return per_topic, summary


def test_recover_makes_cut_files_indexed_with_a_prefix_of_every_channel(plant_fmu, dipc, tmp_path):
    plan = _plan(plant_fmu, stop=20.0)
    out = tmp_path / "out"
    dipc.run(write_plan(tmp_path / "p.json", plan), out)
    whole = (out / "main.mcap").read_bytes()
    full, _ = _indexed(out / "main.mcap")
    counts = []
    for frac in (0.3, 0.6, 0.95):
        cut = tmp_path / f"cut{frac}.mcap"
        cut.write_bytes(whole[: int(len(whole) * frac)])
        proc = dipc.call("recover", cut)
        assert "lost:" in proc.stdout, proc.stdout
        kept, summary = _indexed(cut)
        assert any(m.name == "dipc.recovered" for m in summary.metadata_indexes)
        for topic, msgs in kept.items():
            assert msgs == full[topic][: len(msgs)], f"{topic}: not a prefix of the whole run"
        counts.append(sum(len(v) for v in kept.values()))
    # A cut near the end may fall in the indexes and summary only: then nothing is lost.
    total = sum(len(v) for v in full.values())
    assert counts == sorted(counts) and counts[0] < total and counts[-1] <= total
    assert counts[0] > 0


def test_recover_reads_back_a_sigkilled_run(plant_fmu, dipc, tmp_path):
    plan = _plan(plant_fmu, stop=2000.0)
    out = tmp_path / "out"
    exp = write_plan(tmp_path / "p.json", plan)
    proc = subprocess.Popen([str(dipc.exe), "run", str(exp), "--out", str(out), "--quiet"],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    mcap = out / "main.mcap"
    try:
        deadline = time.monotonic() + 120
        while not (mcap.exists() and mcap.stat().st_size > 3_000_000):
            assert proc.poll() is None, "the run ended before it could be killed"
            assert time.monotonic() < deadline, "the run did not write 3 MB in time"
            time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    with open(mcap, "rb") as f:
        try:
            summary = make_reader(f).get_summary()
        except Exception:  # noqa: BLE001 - the mcap package refuses the file: what we expect
            summary = None
        assert summary is None, "a killed run leaves no summary"
    fixed = tmp_path / "fixed.mcap"
    dipc.call("recover", mcap, "--out", fixed)
    kept, _ = _indexed(fixed)
    assert len(kept.get("/fmu/plant", [])) > 10_000
