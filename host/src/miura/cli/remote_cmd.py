"""Commands to a controller over --port URL or --can INTERFACE:CHANNEL.

    miura --port /dev/pts/5 status
    miura --port socket://127.0.0.1:5000 --json move 0 20 150 --ms 800 --wait
    miura --can slcan:/dev/pts/7 grasp close --wait
    miura --port socket://127.0.0.1:5000 grasp close --speed 20 --threshold 3
    miura --port sim bend 1 30
    miura --port /dev/ttyUSB0 --design my.toml config push     # then `config save` to keep it

Exit codes: 0 done; 2 the controller refused the request as invalid (bad_arg, unreachable,
parse_error, unknown_cmd, line_too_long); 1 refused in its state (disabled, busy, fault, ...);
3 the link failed (cannot open, no reply, another protocol major).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any, Callable

from miura.cli.common import (EXIT_INVALID, UsageError, add_json_flag, angle_deg, beta_deg, design_from_args, emit,
                              length_mm)
from miura.client import Client, ClientError, ControllerError
from miura.config_sync import ConfigSyncError, push_design
from miura.traffic import attach
from miura.transport import TransportError, open_transport

EXIT_REFUSED = 1
EXIT_LINK = 3
INVALID_CODES = frozenset({"bad_arg", "unreachable", "parse_error", "unknown_cmd", "line_too_long"})


def connect(args: argparse.Namespace) -> Client:
    port, can = getattr(args, "port", None), getattr(args, "can", None)
    if port and can:
        raise UsageError("give --port or --can, not both")
    if not port and not can:
        raise UsageError("this command talks to a controller: give --port URL (or 'sim') or --can INTERFACE:CHANNEL")
    spec = port if port else f"can:{can}"
    client = Client(open_transport(spec), timeout=getattr(args, "timeout", 1.0))
    if getattr(args, "record", None):
        attach(client.t, args.record)  # closes with the transport
    try:
        client.connect()
    except BaseException:
        client.t.close()
        raise
    return client


def _fmt_status(st: dict[str, Any]) -> str:
    lines = [f"state {st.get('state')}" + (f" (fault: {st['fault']})" if st.get("fault") not in (None, "none") else "")
             + (f", grasp phase {st['phase']}" if st.get("phase") not in (None, "none") else "")]
    for i, s in enumerate(st.get("segs", [])):
        b = s.get("beta", [0, 0])
        lines.append(f"  seg {i}: tip ({s.get('x', 0):8.2f}, {s.get('y', 0):8.2f}) mm  beta [{b[0]:7.2f}, {b[1]:7.2f}] deg"
                     f"{'  contact' if s.get('contact') else ''}{'  moving' if s.get('moving') else ''}")
    for sv in st.get("servos", []):
        lines.append(f"  servo {sv.get('id')}: {sv.get('pos', 0):8.2f} deg  load {sv.get('load', 0)}"
                     f"{'' if sv.get('online', True) else '  offline'}"
                     f"{'' if sv.get('fault', 'none') == 'none' else '  fault ' + str(sv.get('fault'))}")
    return "\n".join(lines)


def _run(args: argparse.Namespace, body: Callable[[Client], tuple[dict[str, Any], str]]) -> int:
    try:
        client = connect(args)
    except (TransportError, ClientError, OSError) as exc:
        sys.stderr.write(f"miura: error: cannot reach the controller: {exc}\n")
        return EXIT_LINK
    try:
        result, text = body(client)
    except ControllerError as exc:
        if getattr(args, "json", False):
            sys.stdout.write(json.dumps(exc.reply) + "\n")
        sys.stderr.write(f"miura: controller refused: {exc}\n")
        return EXIT_INVALID if exc.code in INVALID_CODES else EXIT_REFUSED
    except (TransportError, ClientError, OSError) as exc:
        sys.stderr.write(f"miura: error: {exc}\n")
        return EXIT_LINK
    finally:
        client.t.close()
    emit(args, result, text)
    return 0


def _reply(r: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in r.items() if k != "id"}


def _motion(args: argparse.Namespace, c: Client, r: dict[str, Any], what: str) -> tuple[dict[str, Any], str]:
    text = f"{what}: planned {r.get('ms')} ms"
    if getattr(args, "wait", False):
        st = c.wait_idle(timeout=max(5.0, 2.0 + r.get("ms", 0) / 1000.0 * 2))
        r = {**r, "status": st}
        text += "\n" + _fmt_status(st)
    return _reply(r), text


def _simple(cmd: str, text: str) -> Callable[[argparse.Namespace], int]:
    def handler(args: argparse.Namespace) -> int:
        return _run(args, lambda c: (_reply(c.request(cmd)), text))
    return handler


def _status(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        st = c.status()
        return _reply(st), _fmt_status(st)
    return _run(args, body)


def _hello(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        assert c.hello_info is not None
        h = c.hello_info
        return _reply(h.raw), f"controller {h.fw}, protocol {h.proto}, {h.segments} segment(s), max line {h.max_line} B"
    return _run(args, body)


def _move(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("move", seg=args.seg, x=args.x, y=args.y, **({"ms": args.ms} if args.ms is not None else {}))
        return _motion(args, c, r, f"move seg {args.seg} to ({args.x}, {args.y}) mm")
    return _run(args, body)


def _beta(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("beta", seg=args.seg, beta=[args.beta1, args.beta2], **({"ms": args.ms} if args.ms is not None else {}))
        return _motion(args, c, r, f"beta seg {args.seg} to [{args.beta1}, {args.beta2}] deg")
    return _run(args, body)


def _bend(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("bend", seg=args.seg, theta=args.theta, **({"ms": args.ms} if args.ms is not None else {}))
        return _motion(args, c, r, f"bend finger {args.seg} to {args.theta} deg")
    return _run(args, body)


def _grasp(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        try:
            r = c.grasp(args.action, ms=args.ms, speed=args.speed, threshold=args.threshold,
                        contact_err=args.contact_err, contact_load=args.contact_load, preload=args.preload,
                        open_theta=args.open_deg, close_theta=args.close_deg, fingers=args.fingers)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        text = f"grasp {args.action}: accepted"
        if args.wait:
            st = c.wait_idle(timeout=60.0)
            r = {**r, "status": st}
            contacts = [s.get("contact") for s in st.get("segs", [])]
            text += f"\ncontact per finger: {contacts}\n" + _fmt_status(st)
        return _reply(r), text
    return _run(args, body)


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text  # an enum value such as sts or gripper


def _config(args: argparse.Namespace) -> int:
    design = None
    if args.op == "push":
        if getattr(args, "design", None) is None or args.fields:
            raise UsageError("config push takes the design from the global --design FILE (or gripper|continuum), "
                             "no KEY=VALUE")
        design = design_from_args(args)

    def body(c: Client) -> tuple[dict[str, Any], str]:
        if design is not None:
            try:
                held = push_design(c, design)
            except ConfigSyncError as exc:
                raise UsageError(f"the controller does not take design {design.name!r}: {exc}") from exc
            return _reply(held), f"config push: the controller holds design {design.name!r} (not saved: config save)"
        if args.op == "get":
            r = _reply(c.request("config_get"))
            return r, "\n".join(f"{k} = {json.dumps(v)}" for k, v in r.items() if k != "ok")
        if args.op == "set":
            fields: dict[str, Any] = {}
            for item in args.fields:
                key, sep, value = item.partition("=")
                if not sep:
                    raise UsageError(f"config set takes KEY=VALUE, got {item!r}")
                fields[key] = _parse_value(value)
            return _reply(c.request("config_set", **fields)), f"config set: {', '.join(fields)}"
        r = _reply(c.request(f"config_{args.op}"))
        return r, f"config {args.op}: done"
    return _run(args, body)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    def add(name: str, help_: str, func: Callable[[argparse.Namespace], int]) -> argparse.ArgumentParser:
        p = subparsers.add_parser(name, help=f"[controller] {help_}")
        add_json_flag(p)
        p.add_argument("--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)")
        p.set_defaults(func=func)
        return p

    add("hello", "identify the controller", _hello)
    add("status", "state, tips, servos", _status)
    add("enable", "torque on", _simple("enable", "enabled"))
    add("disable", "torque off (drops a held object)", _simple("disable", "disabled"))
    add("stop", "hold every segment where it is", _simple("stop", "stopped"))
    add("clear", "leave the fault state", _simple("clear", "cleared"))
    add("heartbeat", "feed the watchdog", _simple("heartbeat", "alive"))
    add("scan", "scan the servo bus (results come as events)", _simple("scan", "scan started"))

    p = add("move", "move a segment's tip to (x, y) mm", _move)
    p.add_argument("seg", type=int)
    p.add_argument("x", type=length_mm)
    p.add_argument("y", type=length_mm)
    p.add_argument("--ms", type=int)
    p.add_argument("--wait", action="store_true", help="wait until the motion is done")

    p = add("beta", "move a segment to folding angles (deg)", _beta)
    p.add_argument("seg", type=int)
    p.add_argument("beta1", type=beta_deg)
    p.add_argument("beta2", type=beta_deg)
    p.add_argument("--ms", type=int)
    p.add_argument("--wait", action="store_true")

    p = add("bend", "bend a one-servo finger to Theta (deg)", _bend)
    p.add_argument("seg", type=int)
    p.add_argument("theta", type=angle_deg)
    p.add_argument("--ms", type=int)
    p.add_argument("--wait", action="store_true")

    p = add("grasp", "grasp cycle: close, release, open", _grasp)
    p.add_argument("action", choices=("close", "open", "release"))
    p.add_argument("--ms", type=int, help="nominal duration of the whole cycle, ms (as config grasp_ms)")
    p.add_argument("--speed", type=angle_deg,
                   help="close: folding-angle speed of the closing sweep, deg/s (at most config vel_max)")
    p.add_argument("--threshold", type=angle_deg,
                   help="close: contact threshold of this grasp in the bus's unit: deg of position error (ZP), "
                        "load 1..1000 (STS/SCS)")
    p.add_argument("--contact-err", dest="contact_err", type=angle_deg,
                   help="close, ZP: position error meaning contact (deg)")
    p.add_argument("--contact-load", dest="contact_load", type=int,
                   help="close, STS/SCS: |load| meaning contact (1..1000)")
    p.add_argument("--preload", type=angle_deg, help="extra bend past contact (deg)")
    p.add_argument("--open", dest="open_deg", type=angle_deg, help="bend of the open pose (deg)")
    p.add_argument("--close", dest="close_deg", type=angle_deg, help="bend where a finger that met nothing stops")
    p.add_argument("--fingers", type=int, help="bit mask of the fingers taking part")
    p.add_argument("--wait", action="store_true", help="wait until the grasp phase is over")

    p = add("config", "read, change, save or reload the configuration; push: set it to --design FILE", _config)
    p.add_argument("op", choices=("get", "set", "save", "load", "push"))
    p.add_argument("fields", nargs="*", metavar="KEY=VALUE", help="for set: fields to change (servo=I selects a servo)")
