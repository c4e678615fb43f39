"""Handshake and version: hello, the protocol major, and the simulated controller as a program."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys

import pytest

import miura.client
from miura.client import Client, VersionMismatch
from miura.constants import PROTO_MAJOR
from miura.transport import open_transport

from rig import Session


def test_hello_reports_the_rig(any_rig: Session, target: str) -> None:
    h = any_rig.client.hello_info
    assert h is not None
    assert h.proto == PROTO_MAJOR
    assert h.segments == any_rig.design.segments
    assert h.max_line >= 256
    assert h.raw.get("kind") == any_rig.rig.kind
    assert h.fw or target.startswith("can:")  # the version string is not sent on CAN


def test_gripper_has_three_fingers(gripper: Session) -> None:
    assert gripper.client.hello_info is not None and gripper.client.hello_info.segments == 3


def test_client_refuses_another_major(any_rig: Session, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(miura.client, "PROTO_MAJOR", PROTO_MAJOR + 1)
    with pytest.raises(VersionMismatch):
        any_rig.client.connect()


def test_requests_without_id_get_replies_without_id(any_rig: Session) -> None:
    r = any_rig.client.exchange('{"cmd":"hello"}')
    assert r["ok"] is True and "id" not in r


def test_miura_sim_program_serves_a_pty(target: str) -> None:
    """`miura sim` (real time, the native program) prints its port first and answers on it."""
    if target != "sil":
        pytest.skip(f"starts the native simulator program; the target is {target}")
    proc = subprocess.Popen([sys.executable, "-m", "miura", "sim", "--rig", "continuum"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready, "miura sim printed nothing"
        first = proc.stdout.readline().strip()
        assert first.startswith("port: "), first
        url = first[len("port: "):]
        client = Client(open_transport(url), timeout=1.0)
        try:
            h = client.connect()
            assert h.proto == PROTO_MAJOR and h.segments == 1
            st = client.status()
            assert st["state"] in ("idle", "disabled")
        finally:
            client.t.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0


@pytest.mark.parametrize("kind", ["continuum", "gripper"])
def test_servo_scan_finds_the_rig(open_rig: object, kind: str) -> None:
    """scan replies at once; the ids come as events, then scan_done with their count."""
    s: Session = open_rig(kind)  # type: ignore[operator]
    found: list[int] = []
    done: list[int] = []
    s.client.on_event("scan_result", lambda e: found.append(int(e["servo"])))
    s.client.on_event("scan_done", lambda e: done.append(int(e["count"])))
    t0 = s.client.t.now()
    s.client.request("scan")
    assert s.client.t.now() - t0 < 0.1  # the reply does not wait for the scan
    while not done and s.client.t.now() - t0 < 30.0:  # a ZP bus scans 255 ids at its reply timeout each
        s.client.poll_events(0.2)
    assert done == [len(s.design.servos)]
    assert sorted(found) == sorted(sv.id for sv in s.design.servos)
