"""The link of every controller command: its global options, connecting, and how outcomes print.

    miura --port /dev/ttyUSB0 --baud 57600 status
    miura --can socketcan:can0 --bitrate 250000 --node 3 status
    miura --port sim:gripper:zp:none status     # in-process simulator: RIG[:SERVO[:OBJECT]]

A command body gets a connected Client and returns (result, text); `run` prints the result (one
JSON object under --json, with "ok": true) or the text, and turns every failure into one outcome
with its exit code (miura.cli.common): a refusal by the controller prints its reply as the
failure object (its error code and msg, without the request id), exit 2 for invalid requests and
1 for refusals in the controller's state; a link failure is error "link", "timeout" or "version",
exit 3.
"""

from __future__ import annotations

import argparse
import time
from typing import Any, Callable

from miura.cli.common import EXIT_INTERRUPTED, EXIT_INVALID, EXIT_LINK, EXIT_REFUSED, UsageError, emit, fail
from miura.client import Client, ClientError, ControllerError, RequestTimeout, VersionMismatch
from miura.transport import TransportError, open_transport

# Controller error codes that mean the request itself was invalid (exit 2); the others (disabled,
# busy, fault, storage, internal) refuse it in the controller's state (exit 1).
INVALID_CODES = frozenset({"bad_arg", "unreachable", "parse_error", "unknown_cmd", "line_too_long"})
LINK_ERRORS = (TransportError, ClientError, OSError)

Body = Callable[[Client], tuple[dict[str, Any], str]]


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {value}")
    return value


def _node(text: str) -> int:
    from miura.transport.can_backend import NODE_MAX

    value = _positive_int(text)
    if value > NODE_MAX:
        raise argparse.ArgumentTypeError(f"a controller's node is 1..{NODE_MAX}, got {value}")
    return value


def add_link_options(parser: argparse.ArgumentParser) -> None:
    """--port/--can and the link's settings, on the top-level parser (before the command)."""
    parser.add_argument("--port", metavar="URL",
                        help="controller link: a serial device, socket://HOST:PORT, lockstep:URL (miura sim "
                             "--time lockstep), or sim[:RIG[:SERVO[:OBJECT]]] for the in-process simulator, "
                             "e.g. --port sim:gripper:sts:none")
    parser.add_argument("--can", metavar="INTERFACE:CHANNEL",
                        help="controller over CAN through python-can, e.g. socketcan:can0 or slcan:/dev/ttyACM0")
    parser.add_argument("--baud", type=_positive_int, metavar="N",
                        help="baud rate of a serial --port (default 115200, the firmware's)")
    parser.add_argument("--bitrate", type=_positive_int, metavar="N",
                        help="CAN bit rate for adapters that set it, e.g. slcan (default 500000)")
    parser.add_argument("--node", type=_node, metavar="N", help="the controller's CAN node id, 1..15 (default 1)")


def has_link(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "port", None) or getattr(args, "can", None))


def link_name(args: argparse.Namespace) -> str:
    port = getattr(args, "port", None)
    return f"controller at {port}" if port else f"controller on CAN {getattr(args, 'can', None)}"


def open_client(args: argparse.Namespace) -> Client:
    """A connected client (hello done) to the controller of --port/--can; UsageError without one."""
    port, can = getattr(args, "port", None), getattr(args, "can", None)
    if port and can:
        raise UsageError("give --port or --can, not both")
    if not port and not can:
        raise UsageError("this command talks to a controller: give --port URL (or 'sim') or --can INTERFACE:CHANNEL")
    if port and (getattr(args, "bitrate", None) is not None or getattr(args, "node", None) is not None):
        raise UsageError("--bitrate and --node are for --can links")
    if can and getattr(args, "baud", None) is not None:
        raise UsageError("--baud is for serial --port links")
    spec = port if port else f"can:{can}"
    transport = open_transport(spec, baud=getattr(args, "baud", None), bitrate=getattr(args, "bitrate", None),
                               node=getattr(args, "node", None))
    client = Client(transport, timeout=getattr(args, "timeout", 1.0))
    if getattr(args, "record", None):
        from miura.traffic import attach

        attach(client.t, args.record)  # closes with the transport
    try:
        client.connect()
    except BaseException:
        client.t.close()
        raise
    return client


def without_id(reply: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in reply.items() if k != "id"}


def refused(args: argparse.Namespace, exc: ControllerError) -> int:
    """The controller's refusal as the outcome: its reply (no id) is the failure object."""
    extra = {k: v for k, v in without_id(exc.reply).items() if k not in ("ok", "error", "msg")}
    code = EXIT_INVALID if exc.code in INVALID_CODES else EXIT_REFUSED
    return fail(args, exc.code, exc.msg, code, text=f"controller refused: {exc.code}: {exc.msg}", **extra)


def link_failed(args: argparse.Namespace, exc: BaseException, reaching: bool = False) -> int:
    error = "timeout" if isinstance(exc, RequestTimeout) else "version" if isinstance(exc, VersionMismatch) else "link"
    prefix = "cannot reach the controller: " if reaching else ""
    return fail(args, error, f"{prefix}{exc}", EXIT_LINK)


def run(args: argparse.Namespace, body: Body) -> int:
    """Connect, run body, print its outcome; the exit code."""
    try:
        client = open_client(args)
    except LINK_ERRORS as exc:
        return link_failed(args, exc, reaching=True)
    try:
        return finish(args, client, body)
    finally:
        client.t.close()


def finish(args: argparse.Namespace, client: Client, body: Body) -> int:
    """Run body on an open client and print its outcome (the console's path too)."""
    try:
        result, text = body(client)
    except ControllerError as exc:
        return refused(args, exc)
    except LINK_ERRORS as exc:
        return link_failed(args, exc)
    except KeyboardInterrupt:
        # Ctrl-C while a command waits on a motion: the motion stops too.
        try:
            client.stop()
        except LINK_ERRORS:
            pass
        return fail(args, "interrupted", "interrupted; stop sent to the controller", EXIT_INTERRUPTED)
    emit(args, without_id(result), text)
    return 0


class Pacer:
    """Lets time pass with the wall clock for the live commands (telemetry, console, play's
    watchdog), taking in events meanwhile: on a real link time passes by itself; a simulated
    controller's clock is advanced by the wall time that went by."""

    def __init__(self, client: Client) -> None:
        self.client = client
        self.last = time.monotonic()

    def tick(self, seconds: float) -> None:
        t = self.client.t
        if not t.simulated_time:
            self.client.poll_events(seconds)
            return
        time.sleep(max(0.0, seconds))
        now = time.monotonic()
        t.wait(now - self.last)
        self.last = now
        self.client.poll_events(0.0)


def serves(p: argparse.ArgumentParser, make_body: Callable[[argparse.Namespace], Body]) -> None:
    """Make `p` a controller command: `make_body(args)` builds its body (checking the arguments),
    run from the command line over --port/--can, or by `miura console` on its open session."""
    p.set_defaults(func=lambda args: run(args, make_body(args)), body=make_body)
