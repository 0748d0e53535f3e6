"""rehab.log: reading the MCAP run logs into NumPy arrays.

Two sources: the Rust logger itself (the ``write_log`` example of
rehab-hal, whose values are closed-form functions of the tick) and files
written here with the Python ``mcap`` writer (layout, flattening,
truncation).
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from rehab.log import LOG_TIME, read_events, read_log, read_metadata

REPO = Path(__file__).resolve().parents[2]
TICKS = 1500


def _write_log_with_rust(out: Path, ticks: int) -> None:
    exe = os.environ.get("REHAB_WRITE_LOG")
    if exe:
        cmd = [exe, str(out), "--ticks", str(ticks)]
    elif shutil.which("cargo"):
        cmd = ["cargo", "run", "-q", "-p", "rehab-hal", "--example", "write_log", "--",
               str(out), "--ticks", str(ticks)]
    else:
        pytest.skip("needs cargo or REHAB_WRITE_LOG=<path to the write_log example>")
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def rust_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("log") / "run.mcap"
    _write_log_with_rust(out, TICKS)
    return out


def test_rust_log_telemetry_matches_the_closed_form(rust_log):
    log = read_log(rust_log)
    assert set(log) == {"/telemetry", "/joint_state", "/events"}
    tel = log["/telemetry"]
    k = np.arange(TICKS)
    t = k * 1e-3
    np.testing.assert_array_equal(tel["tick"], k)
    assert tel["tick"].dtype == np.int64
    np.testing.assert_array_equal(tel["time_ns"], k * 1_000_000)
    np.testing.assert_array_equal(tel[LOG_TIME], k * 1_000_000)
    assert tel["com_m"].shape == (TICKS, 3)
    np.testing.assert_allclose(tel["com_m"][:, 0], 0.1 * t, rtol=0, atol=1e-15)
    np.testing.assert_allclose(tel["com_m"][:, 1], 0.02 * np.sin(2 * np.pi * t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tel["com_m"][:, 2], 0.9)
    np.testing.assert_allclose(tel["dcm_m"][:, 1], 0.02 * np.cos(2 * np.pi * t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(tel["x_star"], np.outer(t, [1, 2, 3, 4]), rtol=0, atol=1e-15)
    assert tel["fallback"].dtype == bool
    np.testing.assert_array_equal(tel["fallback"], k % 1000 == 999)
    expected_phase = np.where((k // 500) % 2 == 0, "double_support", "single_support")
    np.testing.assert_array_equal(tel["phase"], expected_phase)


def test_rust_log_joint_state(rust_log):
    js = read_log(rust_log)["/joint_state"]
    t = np.arange(TICKS)[:, None] * 1e-3
    i = np.arange(12)[None, :]
    assert js["q_rad"].shape == (TICKS, 12)
    np.testing.assert_allclose(js["q_rad"], 0.1 * np.sin(t + i), rtol=0, atol=1e-12)
    np.testing.assert_allclose(js["dq_rad_s"], 0.1 * np.cos(t + i), rtol=0, atol=1e-12)
    np.testing.assert_allclose(js["q_cmd_rad"], 0.1 * np.sin(t + i + 0.01), rtol=0, atol=1e-12)
    np.testing.assert_allclose(js["tau_cmd_nm"], 10.0 * i - t, rtol=0, atol=1e-12)


def test_rust_log_events_and_metadata(rust_log):
    events = read_events(rust_log)
    assert [e["time_ns"] for e in events] == [0, 500_000_000, 1_000_000_000]
    assert all(e["kind"] == "phase_change" for e in events)
    assert events[1]["message"] == "double_support -> single_support"
    assert events[1][LOG_TIME] == 500_000_000
    meta = read_metadata(rust_log)
    assert meta["parameters"]["ticks"] == str(TICKS)
    assert meta["parameters"]["dt_s"] == "0.001"
    assert "rehab_hal" in meta["software"]
    assert meta["log_summary"]["/telemetry.written"] == str(TICKS)
    assert meta["log_summary"]["/telemetry.dropped"] == "0"


def _write_fixture(path: Path, n: int, chunk_size: int = 1024) -> None:
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        w.start(profile="", library="test")
        schema = w.register_schema("test.Foot", "jsonschema", b'{"type":"object"}')
        foot = w.register_channel("/foot", "json", schema)
        w.add_metadata("parameters", {"mass_kg": "70"})
        for k in range(n):
            msg = {"time_ns": k, "pos": {"x": 0.5 * k, "y": -1.0}, "grid": [[k, 1], [2, 3]],
                   "side": "left" if k % 2 else "right", "contact": k % 3 == 0}
            w.add_message(foot, log_time=10 * k, data=json.dumps(msg).encode(), publish_time=10 * k)
        w.finish()


def test_nested_objects_flatten_and_arrays_keep_their_shape(tmp_path):
    path = tmp_path / "fixture.mcap"
    _write_fixture(path, 40)
    foot = read_log(path)["/foot"]
    assert set(foot) == {"time_ns", "pos.x", "pos.y", "grid", "side", "contact", LOG_TIME}
    np.testing.assert_array_equal(foot["pos.x"], 0.5 * np.arange(40))
    assert foot["pos.y"].dtype == np.float64
    assert foot["grid"].shape == (40, 2, 2)
    np.testing.assert_array_equal(foot["grid"][:, 0, 0], np.arange(40))
    assert foot["side"][1] == "left" and foot["side"][2] == "right"
    np.testing.assert_array_equal(foot["contact"], np.arange(40) % 3 == 0)
    np.testing.assert_array_equal(foot[LOG_TIME], 10 * np.arange(40))
    assert read_metadata(path) == {"parameters": {"mass_kg": "70"}}
    assert read_events(path) == []


def test_truncated_file_reads_up_to_its_last_chunk(tmp_path):
    path = tmp_path / "full.mcap"
    _write_fixture(path, 400, chunk_size=2048)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    foot = read_log(cut)["/foot"]
    n = len(foot["time_ns"])
    assert 0 < n < 400
    np.testing.assert_array_equal(foot["time_ns"], np.arange(n))
    with pytest.raises(Exception):
        read_log(cut, strict=True)


def test_rust_log_index_is_readable_by_the_python_reader(rust_log):
    from mcap.reader import make_reader

    with open(rust_log, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == 2 * TICKS + 3
        encodings = {s.name: s.encoding for s in summary.schemas.values()}
        assert encodings["rehab.Event"] == "jsonschema"
        assert {c.topic: c.message_encoding for c in summary.channels.values()} == {
            "/telemetry": "json", "/joint_state": "json", "/events": "json"}
        count = sum(1 for _ in reader.iter_messages(topics=["/telemetry"]))
        assert count == TICKS
