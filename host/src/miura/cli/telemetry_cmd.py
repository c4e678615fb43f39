"""``miura telemetry --rate HZ [--for S]``: stream the controller's status events.

Sets the controller's telemetry period to 1/HZ, shows every {"evt": "status"} event until --for
seconds pass or Ctrl-C, then sets the period back to what it was. On a terminal the events are a
live table redrawn in place; piped, one line each; under --json one JSON line per event (the
event as the controller sent it), then the outcome object {"ok": true, "events": N, ...}. While
streaming it sends heartbeats, so an enabled controller's watchdog stays fed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any, TextIO

from miura.cli.common import finite_number, wants_json
from miura.cli.link import Body, Pacer
from miura.cli.remote_cmd import add_command, fmt_status
from miura.client import Client, Event

HEARTBEAT_S = 0.3  # well inside the default 1 s watchdog
TICK_S = 0.05


def _rate(text: str) -> float:
    value = finite_number(text)
    if not 1000.0 / 60000 <= value <= 1000.0:
        raise argparse.ArgumentTypeError(f"the rate is 0.0167..1000 Hz (a period of 1..60000 ms), got {text!r}")
    return value


def _seconds(text: str) -> float:
    value = finite_number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return value


def row(evt: Event) -> str:
    """One status event as one line: uptime, state, each segment's tip and each servo."""
    segs = "  ".join(f"seg{i} ({s.get('x', 0):7.2f},{s.get('y', 0):7.2f})" + ("*" if s.get("contact") else "")
                     for i, s in enumerate(evt.get("segs", [])))
    servos = " ".join(f"{sv.get('id')}:{sv.get('pos', 0):.1f}" for sv in evt.get("servos", []))
    fault = f"/{evt['fault']}" if evt.get("fault") not in (None, "none") else ""
    return f"{evt.get('uptime_ms', 0) / 1000.0:9.3f} s  {str(evt.get('state')) + fault:<10}  {segs}  servos {servos}"


class Live:
    """The latest status redrawn in place on a terminal, or one line per event elsewhere."""

    def __init__(self, out: TextIO, as_json: bool) -> None:
        self.out = out
        self.as_json = as_json
        self.tty = out.isatty() and not as_json
        self.count = 0
        self._drawn = 0

    def show(self, evt: Event) -> None:
        self.count += 1
        if self.as_json:
            self.out.write(json.dumps(evt) + "\n")
        elif self.tty:
            lines = [f"telemetry: event {self.count}, uptime {evt.get('uptime_ms', 0) / 1000.0:.3f} s"]
            lines += fmt_status(evt).splitlines()
            up = f"\x1b[{self._drawn}F" if self._drawn else ""
            self.out.write(up + "".join(f"\x1b[2K{line}\n" for line in lines))
            self._drawn = len(lines)
        else:
            self.out.write(row(evt) + "\n")
        self.out.flush()


def stream(c: Client, period_ms: int, seconds: float | None, show: Live) -> int:
    """Telemetry at period_ms until `seconds` pass (None: until Ctrl-C); the period is restored."""
    before = int(c.request("telemetry").get("ms", 0))
    c.on_event("status", show.show)
    c.request("telemetry", ms=period_ms)
    pacer = Pacer(c)
    start = last_beat = time.monotonic()
    try:
        while seconds is None or time.monotonic() - start < seconds:
            pacer.tick(TICK_S)
            if time.monotonic() - last_beat >= HEARTBEAT_S:
                c.heartbeat()
                last_beat = time.monotonic()
    except KeyboardInterrupt:
        pass  # the usual end of an open-ended stream
    finally:
        c.request("telemetry", ms=before)
    return before


def _telemetry(args: argparse.Namespace) -> Body:
    period_ms = max(1, round(1000.0 / args.rate))

    def body(c: Client) -> tuple[dict[str, Any], str]:
        live = Live(sys.stdout, wants_json(args))
        restored = stream(c, period_ms, args.for_s, live)
        result = {"events": live.count, "period_ms": period_ms, "restored_ms": restored}
        return result, f"{live.count} status event(s) every {period_ms} ms; telemetry period back to {restored} ms"
    return body


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = add_command(subparsers, "telemetry", "stream status events: a live table, or JSON lines under --json",
                    _telemetry, "miura --port sim:gripper telemetry --rate 10 --for 1",
                    "miura --port /dev/ttyUSB0 --json telemetry --rate 50 --for 10 > status.jsonl",
                    "miura --port /dev/ttyUSB0 telemetry --rate 5          # until Ctrl-C")
    p.add_argument("--rate", type=_rate, default=10.0, metavar="HZ", help="status events per second (default 10)")
    p.add_argument("--for", dest="for_s", type=_seconds, metavar="S",
                   help="stop after S seconds (default: stream until Ctrl-C)")
