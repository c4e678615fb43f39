"""MCAP recordings (--record) and miura log traffic; -v/-vv logging."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader

from miura.runlog import RunLog
from miura.traffic import CHANNELS, summarize_file


def miura(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "miura", *args], capture_output=True, text=True, timeout=120)


def test_trial_records_beside_the_database(tmp_path: Path) -> None:
    db = tmp_path / "runs.sqlite"
    p = miura("--port", "sim:continuum", "trial", "repeatability", "--runs", "3", "--db", str(db), "--telemetry-ms", "50")
    assert p.returncode == 0, p.stderr
    rec = tmp_path / "runs-run1.mcap"
    with RunLog(db) as log:
        assert log.run(1).record_path == str(rec)
    with rec.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None  # finished: Foxglove can seek it
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert {c.topic for c in summary.channels.values()} == set(CHANNELS)
        assert all(c.message_encoding == "json" for c in summary.channels.values())
        msgs = [(c.topic, json.loads(m.data), m.log_time) for _s, c, m in reader.iter_messages()]
    topics = {t for t, _, _ in msgs}
    assert {"/link/request", "/link/reply", "/telemetry"} <= topics
    assert all(b["evt"] == "status" for t, b, _ in msgs if t == "/telemetry")
    assert any(b.get("cmd") == "beta" for t, b, _ in msgs if t == "/link/request")
    assert msgs[0][1].get("proto") == 1  # the handshake's reply leads the recording
    out = json.loads(miura("log", "traffic", str(rec), "--json").stdout)
    counts = {c["topic"]: c["count"] for c in out["channels"]}
    assert out["messages"] == len(msgs) and counts["/telemetry"] == sum(t == "/telemetry" for t, _, _ in msgs)
    assert out["span_s"] > 0 and out["errors"] == 0


def test_errors_are_counted_and_global_record_on_commands(tmp_path: Path) -> None:
    rec = tmp_path / "cmd.mcap"
    p = miura("--port", "sim:continuum", "--record", str(rec), "beta", "0", "170", "30")
    assert p.returncode != 0
    s = summarize_file(rec)
    assert s["errors"] == 1 and s["error_codes"] == ["unreachable: 1"]
    text = miura("log", "traffic", str(rec)).stdout
    assert "errors: 1" in text and "/link/request" in text


def test_verbosity_levels() -> None:
    quiet = miura("--port", "sim:continuum", "hello")
    assert quiet.returncode == 0 and "DEBUG" not in quiet.stderr
    loud = miura("-vv", "--port", "sim:continuum", "hello")
    assert loud.returncode == 0
    assert 'miura: DEBUG: miura.link: > {"id":1,"cmd":"hello"}' in loud.stderr
    assert "miura: DEBUG: miura.link: < " in loud.stderr
