"""Durability: a trial killed with SIGKILL at a random instant loses at most the sample in flight,
leaves a sound database, and `resume` completes the run with every index once."""

from __future__ import annotations

import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from miura.runlog import RunLog
from miura.trials import session

from sim_program import start_sim

RUNS = 40


def _count(db: Path, run_id: int) -> int:
    conn = sqlite3.connect(db, timeout=10)
    try:
        return int(conn.execute("SELECT COUNT(*) FROM samples WHERE run_id = ?", (run_id,)).fetchone()[0])
    finally:
        conn.close()


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_sigkill_at_random_points_then_resume(tmp_path: Path, seed: int) -> None:
    db = tmp_path / "runs.sqlite"
    rng = random.Random(seed)
    child = subprocess.Popen([sys.executable, "-m", "miura", "--port", "sim:continuum", "trial", "repeatability",
                              "--runs", str(RUNS), "--settle-s", "0", "--db", str(db), "--seed", str(seed)],
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert child.stdout is not None
        first = child.stdout.readline()  # flushed before the first motion
        assert first.startswith("run: "), first
        run_id = int(first.split()[1])
        # A random sample count, then a random instant within the next sample's motion.
        want = rng.randint(1, RUNS - 10)
        deadline = time.monotonic() + 120
        while _count(db, run_id) < want and time.monotonic() < deadline:
            time.sleep(0.005)
        time.sleep(rng.uniform(0.0, 0.03))
        seen = _count(db, run_id)  # committed before the kill: must all survive it
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == -signal.SIGKILL
    with RunLog(db) as log:
        assert log.integrity() == "ok"
        run = log.run(run_id)
        kept = [s.index for s in log.samples(run_id)]
    assert run.status == "running" and run.pid == child.pid  # left running by a dead process
    assert kept == list(range(len(kept))) and len(kept) >= seen
    assert len(kept) < RUNS, "the kill came after the run had finished; the test proves nothing"

    result = session.resume(run_id, session.Setup(db=db, url="sim:continuum"))
    assert result.outcome.status == "done", result.text
    with RunLog(db) as log:
        assert [s.index for s in log.samples(run_id)] == list(range(RUNS))
        assert log.run(run_id).status == "done"
        assert [r.from_index for r in log.resumes(run_id)] == [len(kept)]
        assert log.integrity() == "ok"
    assert result.summary["runs"] == RUNS


def test_sigkill_of_a_real_time_trial_against_miura_sim(tmp_path: Path) -> None:
    """The same on the wall clock: the native controller program (`miura sim`, real time, over a
    pty), the trial in another process with the controller's own tip estimate."""
    runs = 8
    db = tmp_path / "rt.sqlite"
    sim, port = start_sim("sim", "--rig", "continuum", "--time", "real", stderr=subprocess.DEVNULL)
    try:
        child = subprocess.Popen([sys.executable, "-m", "miura", "--port", port, "trial", "repeatability", "--runs",
                                  str(runs), "--ms", "150", "--settle-s", "0", "--tip", "status", "--db", str(db)],
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            assert child.stdout is not None
            line = child.stdout.readline()
            assert line.startswith("run: "), line
            run_id = int(line.split()[1])
            deadline = time.monotonic() + 120
            while _count(db, run_id) < 3 and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(random.Random(7).uniform(0.0, 0.3))  # somewhere inside the next sample's motions
            seen = _count(db, run_id)
            os.kill(child.pid, signal.SIGKILL)
            child.wait(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        with RunLog(db) as log:
            assert log.integrity() == "ok"
            kept = [s.index for s in log.samples(run_id)]
        assert kept == list(range(len(kept))) and seen <= len(kept) < runs
        result = session.resume(run_id, session.Setup(db=db, url=port))
        assert result.outcome.status == "done", result.text
        with RunLog(db) as log:
            assert [s.index for s in log.samples(run_id)] == list(range(runs))
            assert log.resumes(run_id)[0].from_index == len(kept)
    finally:
        sim.send_signal(signal.SIGINT)
        try:
            sim.wait(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim.wait()
