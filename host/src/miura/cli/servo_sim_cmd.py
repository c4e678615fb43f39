"""`miura servo-sim`: the simulated servos alone on a pseudo-terminal, for the vendors' tools.

The first stdout line is `port: /dev/pts/N`; then it serves until SIGINT or SIGTERM.

    miura servo-sim --servo sts --ids 1,2,3
    python -c "import scservo_sdk ..."             # Feetech's SDK on /dev/pts/N at 1 Mbps
    miura servo-sim --servo zp --ids 0 --quirks ack=1,crlf=0
    picocom -b 115200 /dev/pts/N                    # then type #000PRAD!

Quirks: see miura.sim.servo_port.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from types import FrameType

from miura.cli.common import UsageError
from miura.sim.bus_log import BusLog
from miura.sim.servo_port import QuirkError, ServoPort, apply_quirks, make_bus


def _ids(text: str) -> list[int]:
    try:
        ids = [int(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of ids: {text!r}") from None
    if not ids or len(set(ids)) != len(ids) or not all(0 <= i <= 253 for i in ids):
        raise argparse.ArgumentTypeError(f"ids must be distinct, 0..253: {text!r}")
    return ids


def _serve(args: argparse.Namespace) -> int:
    try:
        bus = make_bus(args.servo, args.ids)
        apply_quirks(bus, args.quirks or "")
    except QuirkError as exc:
        raise UsageError(str(exc)) from exc
    log = BusLog(args.bus_log, args.servo) if args.bus_log else None
    sp = ServoPort(bus, log)
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    worker = threading.Thread(target=sp.serve, daemon=True)
    worker.start()
    sys.stdout.write(f"port: {sp.port}\n")
    sys.stdout.flush()
    sys.stderr.write(f"miura servo-sim: {args.servo} servos {','.join(map(str, args.ids))}; serving on {sp.port} until interrupted\n")
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    while not stop.is_set() and worker.is_alive():
        stop.wait(0.2)
    sp.stop()
    worker.join(timeout=2)
    sp.close()
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("servo-sim", help="simulated servos alone on a pty, for vendor tools (prints 'port: PATH' first)")
    p.add_argument("--servo", choices=("zp", "sts"), required=True, help="servo family")
    p.add_argument("--ids", type=_ids, required=True, help="bus ids, comma separated (e.g. 1,2,3)")
    p.add_argument("--quirks", default="", help="key=value[,ID:key=value...]: see miura.sim.servo_port")
    p.add_argument("--bus-log", metavar="FILE", help="write every byte on the bus to FILE (format: miura.sim.bus_log)")
    p.set_defaults(func=_serve)
