"""The run log: schema migrations, newer-schema refusal, samples, export round trips, two writers."""

from __future__ import annotations

import hashlib
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from miura.runlog import VERSION, RunLog, RunLogError, Sample, SchemaTooNew
from miura.runlog import export as rexport
from miura.runlog.schema import migrate


def _fill(log: RunLog, n: int = 3) -> int:
    rid = log.create_run("repeatability", {"runs": n}, link="sim:continuum", design_text="name = 'x'\n", seed=4,
                         tip_source="sim", note="hello")
    for i in range(n):
        log.add_sample(rid, i, {"x_mm": 1.0, "y_mm": 2.0, "mode": "xy"}, {"x_mm": 1.0 + i / 3, "y_mm": 2.0 - i * 0.1},
                       status={"state": "idle", "segs": [{"x": 1.5}]}, t_start=100.0 + i, t_end=100.5 + i)
    return rid


def test_new_file_is_wal_versioned_with_foreign_keys(tmp_path: Path) -> None:
    db = tmp_path / "runs.sqlite"
    with RunLog(db) as log:
        rid = _fill(log)
        run = log.run(rid)
        assert (run.status, run.samples, run.seed, run.note) == ("running", 3, 4, "hello")
        assert run.design_sha256 == hashlib.sha256(b"name = 'x'\n").hexdigest()
        log.finish(rid, "done")
        assert log.run(rid).status == "done" and log.run(rid).ended_at is not None
    conn = sqlite3.connect(db)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == VERSION
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    conn.execute("PRAGMA foreign_keys = ON")
    with pytest.raises(sqlite3.IntegrityError):
        conn.execute("INSERT INTO samples VALUES (999, 0, '{}', NULL, '{}', 0, 0)")


def test_duplicate_index_is_refused_and_changes_nothing(tmp_path: Path) -> None:
    with RunLog(tmp_path / "r.sqlite") as log:
        rid = _fill(log)
        before = log.samples(rid)
        with pytest.raises(RunLogError, match="sample 1"):
            log.add_sample(rid, 1, {}, {"x_mm": 0.0, "y_mm": 0.0})
        assert log.samples(rid) == before
        with pytest.raises(RunLogError):
            log.run(rid + 1)
        with pytest.raises(RunLogError):
            log.finish(rid, "running")


def test_forward_migration_keeps_data(tmp_path: Path) -> None:
    db = tmp_path / "old.sqlite"
    conn = sqlite3.connect(db, isolation_level=None)
    assert migrate(conn, str(db), upto=1) == 1  # a file written by a host of schema 1
    conn.execute("INSERT INTO runs (kind, params, status, started_at, host_version) "
                 "VALUES ('repeatability', '{}', 'running', 1.0, '0.0.1')")
    rid = int(conn.execute("SELECT id FROM runs").fetchone()[0])
    for i in range(3):
        conn.execute("INSERT INTO samples VALUES (?, ?, '{}', NULL, '{\"x_mm\": 1.0}', 1.0, 2.0)", (rid, i))
    assert conn.execute("PRAGMA user_version").fetchone()[0] == 1
    assert "resumes" not in {r[0] for r in conn.execute("SELECT name FROM sqlite_master")}
    conn.close()
    with RunLog(db) as log:
        assert log.run(rid).samples == 3 and log.run(rid).record_path is None
        log.finish(rid, "aborted")
        assert log.reopen(rid, link="sim", hello=None) == 3
        assert [r.from_index for r in log.resumes(rid)] == [3]
    assert sqlite3.connect(db).execute("PRAGMA user_version").fetchone()[0] == VERSION


def test_newer_schema_is_refused_untouched(tmp_path: Path) -> None:
    db = tmp_path / "future.sqlite"
    with RunLog(db) as log:
        _fill(log)
    conn = sqlite3.connect(db)
    conn.execute(f"PRAGMA user_version = {VERSION + 1}")
    conn.execute("PRAGMA journal_mode = DELETE")  # fold the WAL in, so the file alone is the database
    conn.close()
    before = db.read_bytes()
    with pytest.raises(SchemaTooNew, match=f"version {VERSION + 1} is newer"):
        RunLog(db)
    assert db.read_bytes() == before
    assert not (tmp_path / "future.sqlite-wal").exists()


def test_resume_rules(tmp_path: Path) -> None:
    with RunLog(tmp_path / "r.sqlite") as log:
        rid = _fill(log, 2)
        assert log.reopen(rid, link="a", hello=None) == 2  # running, owned by this (live) process
        log.finish(rid, "done")
        with pytest.raises(RunLogError, match="done"):
            log.reopen(rid, link="a", hello=None)
        other = _fill(log, 1)
        log._conn.execute("UPDATE runs SET pid = 1 WHERE id = ?", (other,))  # pid 1 is alive
        with pytest.raises(RunLogError, match="still running"):
            log.reopen(other, link="a", hello=None)


def test_csv_and_json_export_round_trip_exactly(tmp_path: Path) -> None:
    with RunLog(tmp_path / "r.sqlite") as log:
        rid = _fill(log, 5)
        log.add_sample(rid, 5, {"mass_g": 115.8}, {"held": True, "mass_g": 115.8, "label": "a,b \"c\""},
                       t_start=0.1, t_end=0.30000000000000004)
        samples, run = log.samples(rid), log.run(rid)
    cols = rexport.write_csv(samples, tmp_path / "s.csv")
    assert cols[:5] == ["index", "t_start", "t_end", "x_mm", "y_mm"] and "held" in cols and "mass_g" in cols
    assert rexport.read_csv(tmp_path / "s.csv") == samples
    rexport.write_json(run, samples, tmp_path / "s.json")
    row, back = rexport.read_json(tmp_path / "s.json")
    assert back == samples and row["id"] == rid and row["kind"] == "repeatability"


WRITER = textwrap.dedent("""
    import sys
    from miura.runlog import RunLog
    with RunLog(sys.argv[1]) as log:
        rid = log.create_run("load", {"writer": sys.argv[2]})
        for i in range(int(sys.argv[3])):
            log.add_sample(rid, i, {"mass_g": 1.0}, {"mass_g": 1.0, "held": True})
        log.finish(rid, "done")
        print(rid)
""")


def test_two_processes_write_one_database_at_once(tmp_path: Path) -> None:
    db = tmp_path / "shared.sqlite"
    n = 300
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(db), w, str(n)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for w in ("a", "b")]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    ids = [int(o[0]) for o in outs]
    with RunLog(db) as log:
        assert sorted(r.params["writer"] for r in log.runs()) == ["a", "b"]
        for rid in ids:
            assert [s.index for s in log.samples(rid)] == list(range(n))
        assert log.integrity() == "ok"


def test_sample_dataclass_is_what_samples_returns(tmp_path: Path) -> None:
    with RunLog(tmp_path / "r.sqlite") as log:
        rid = _fill(log, 1)
        s = log.samples(rid)[0]
    assert s == Sample(0, {"x_mm": 1.0, "y_mm": 2.0, "mode": "xy"}, {"state": "idle", "segs": [{"x": 1.5}]},
                       {"x_mm": 1.0, "y_mm": 2.0}, 100.0, 100.5)
