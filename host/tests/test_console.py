"""`miura console` through a pseudo-terminal (pexpect) against the in-process simulator."""

from __future__ import annotations

import os
import re
import sys
import time
from pathlib import Path

import pytest

pexpect = pytest.importorskip("pexpect")

PROMPT = re.compile(r"miura (\w+(?::\w+)?)>")


def spawn(tmp_path: Path, port: str = "sim:gripper:zp:none") -> "pexpect.spawn[str]":
    env = {**os.environ, "TERM": "xterm", "PROMPT_TOOLKIT_NO_CPR": "1", "COLUMNS": "200", "LINES": "40"}
    child = pexpect.spawn(sys.executable, ["-m", "miura", "--port", port, "console", "--history", str(tmp_path / "hist")],
                          env=env, encoding="utf-8", timeout=30, dimensions=(40, 200))
    child.expect("connected to controller")
    child.expect(PROMPT)
    return child


def send(child: "pexpect.spawn[str]", line: str) -> None:
    child.send(line + "\r")


def state_of(child: "pexpect.spawn[str]") -> str:
    return str(child.match.group(1))


def uptime_ms(child: "pexpect.spawn[str]") -> int:
    send(child, '{"id": 5, "cmd": "heartbeat"}')
    child.expect(r'\{"id": 5, "ok": true, "uptime_ms": (\d+)\}')
    value = int(child.match.group(1))
    child.expect(PROMPT)
    return value


def test_console_keeps_the_watchdog_fed_and_prints_events(tmp_path: Path) -> None:
    child = spawn(tmp_path)
    try:
        assert state_of(child) == "disabled"
        send(child, "enable")
        child.expect("enabled")
        child.expect(PROMPT)
        # Three watchdog periods with nothing typed: the simulated clock runs with the wall clock
        # (uptime), the keeper's status requests hold the watchdog off, and the prompt shows the
        # state they report.
        before = uptime_ms(child)
        time.sleep(3.0)
        assert uptime_ms(child) - before >= 2500
        send(child, "status")
        child.expect(r"state (\w+)")
        assert child.match.group(1) == "idle"
        child.expect(PROMPT)
        assert state_of(child) == "idle"
        # The short syntax of the CLI; a closing on the empty gripper meets nothing, and its phase
        # events arrive while the prompt waits.
        send(child, "grasp close")
        child.expect("grasp close: accepted")
        child.expect(r'event \{"evt": "grasp", "phase": "acquire"\}')
        child.expect(r'event \{"evt": "grasp", "phase": "hold"\}', timeout=30)
        # Raw JSON: the reply that belongs to it, id and all.
        send(child, '{"id": 77, "cmd": "fk", "seg": 0, "beta": [60, 60]}')
        child.expect(r'\{"id": 77, "ok": true, "x": ')
        # The protocol form, and the CLI's form of the watchdog.
        send(child, "telemetry ms=0")
        child.expect(r'\{"ok": true, "ms": 0\}')
        send(child, "watchdog 1500")
        child.expect(r"watchdog: 1500 ms \(set\)")
        send(child, "move 0 10 150")
        child.expect('"error": "bad_arg"|bad_arg')
        send(child, "exit")
        child.expect(pexpect.EOF)
    finally:
        child.close(force=True)
    assert child.exitstatus == 0
    history = (tmp_path / "hist").read_text()
    assert "grasp close" in history and "watchdog 1500" in history


def test_console_completes_from_the_protocol_tables(tmp_path: Path) -> None:
    child = spawn(tmp_path)
    try:
        # "heartb" alone is no command: "alive" shows that Tab completed it to heartbeat.
        child.send("heartb\t")
        time.sleep(0.5)
        child.send("\r")
        child.expect("alive")
        child.expect(PROMPT)
        # One candidate: Tab inserts "seg=" (the screen shows only what changed, so the reply
        # proves it: without the completion the line would be "calibrate se0", refused here).
        child.send("calibrate se\t")
        time.sleep(0.5)
        child.send("0\r")
        child.expect(r'\{"ok": (true|false)')
        child.expect(PROMPT)
        send(child, "frobnicate")
        child.expect("unknown command 'frobnicate'")
        send(child, "move 0 10")
        child.expect("SEG X Y")
        # Ctrl-D once the next prompt reads the terminal raw: between prompts the tty is in
        # canonical mode, whose line discipline would swallow it.
        child.expect(PROMPT)
        time.sleep(0.5)
        child.sendcontrol("d")
        child.expect(pexpect.EOF)
    finally:
        child.close(force=True)
    assert child.exitstatus == 0


def test_telemetry_on_a_terminal_is_a_live_table() -> None:
    env = {**os.environ, "TERM": "xterm"}
    child = pexpect.spawn(sys.executable, ["-m", "miura", "--port", "sim:continuum", "telemetry", "--rate", "10",
                                           "--for", "0.5"], env=env, encoding="utf-8", timeout=30)
    out = child.read()
    child.close()
    assert child.exitstatus == 0
    # each event redraws the same block: cursor up over the previous one, lines cleared
    redraws = out.count("\x1b[2Ktelemetry: event")
    assert redraws >= 4 and out.count("\x1b[") > redraws and "\x1b[2K  seg 0: tip" in out
    assert re.search(r"\x1b\[\d+F\x1b\[2Ktelemetry: event 2,", out)
