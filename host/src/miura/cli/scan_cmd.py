"""``miura scan``: scan the servo bus and print the servos that answered.

The controller replies at once and reports each servo as a scan_result event, then scan_done
with the count; this command collects those events until scan_done (or --wait seconds) and
prints the table. Under --json: {"ok": true, "servos": [{"servo", "mode", "version"}...],
"count": N, "done": true} (mode and version as each servo reported them at the scan).
A scan that does not finish in time is error "timeout" (exit 3), with the servos seen so far.
"""

from __future__ import annotations

import argparse
from typing import Any

from miura.cli.common import finite_number
from miura.cli.link import Body
from miura.cli.remote_cmd import add_command
from miura.client import Client, Event, RequestTimeout


def _seconds(text: str) -> float:
    value = finite_number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return value


SCAN_FIELDS = ("servo", "mode", "version")


def scan(client: Client, wait_s: float) -> tuple[list[dict[str, Any]], int]:
    """Start a scan and collect it: (servos in the order they answered, the count scan_done gave)."""
    found: list[dict[str, Any]] = []
    done: list[Event] = []
    client.on_event("scan_result", lambda e: found.append({k: e[k] for k in SCAN_FIELDS if k in e}))
    client.on_event("scan_done", done.append)
    client.request("scan")
    deadline = client.t.now() + wait_s
    while not done:
        left = deadline - client.t.now()
        if left <= 0:
            raise RequestTimeout(f"the scan did not finish within {wait_s:g} s; servos seen so far: {found}")
        client.poll_events(min(0.05, left))
    return found, int(done[0].get("count", len(found)))


def _scan(args: argparse.Namespace) -> Body:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        servos, count = scan(c, args.wait)
        rows = [f"{'servo id':>8}  {'mode':>4}  version", f"{'-' * 8}  {'-' * 4}  {'-' * 7}"]
        rows += [f"{sv['servo']:8d}  {sv.get('mode', '?')!s:>4}  {sv.get('version', '')}" for sv in servos]
        text = "\n".join(rows) + f"\n{count} servo(s) found"
        return {"servos": servos, "count": count, "done": True}, text
    return body


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = add_command(subparsers, "scan", "scan the servo bus; prints the table of servos that answered", _scan,
                    "miura --port sim:gripper scan", "miura --port /dev/ttyUSB0 --json scan --wait 10")
    p.add_argument("--wait", type=_seconds, default=15.0, metavar="S",
                   help="seconds to wait for scan_done (default 15: 255 ZP ids with their mode and version reads)")
