"""``miura scan``: scan the servo bus and print the servos that answered.

The controller replies at once and reports each servo as a scan_result event, then scan_done
with the count; this command collects those events until scan_done (or --wait seconds) and
prints the table. Under --json: {"ok": true, "servos": [ids], "count": N, "done": true}.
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


def scan(client: Client, wait_s: float) -> tuple[list[int], int]:
    """Start a scan and collect it: (ids in the order they answered, the count scan_done gave)."""
    found: list[int] = []
    done: list[Event] = []
    client.on_event("scan_result", lambda e: found.append(int(e.get("servo", -1))))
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
        ids, count = scan(c, args.wait)
        rows = ["servo id", "--------"] + [f"{sid:8d}" for sid in ids]
        text = "\n".join(rows) + f"\n{count} servo(s) found"
        return {"servos": ids, "count": count, "done": True}, text
    return body


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = add_command(subparsers, "scan", "scan the servo bus; prints the table of servos that answered", _scan,
                    "miura --port sim:gripper scan", "miura --port /dev/ttyUSB0 --json scan --wait 10")
    p.add_argument("--wait", type=_seconds, default=5.0, metavar="S",
                   help="seconds to wait for scan_done (default 5)")
