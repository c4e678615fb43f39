"""Commands to a controller over --port URL or --can INTERFACE:CHANNEL (miura.cli.link).

    miura --port /dev/pts/5 status
    miura --port socket://127.0.0.1:5000 --json move 0 20 150 --ms 800 --wait
    miura --can slcan:/dev/pts/7 grasp close --wait
    miura --port socket://127.0.0.1:5000 grasp close --speed 20 --threshold 3
    miura --port sim bend 1 30
    miura --port /dev/ttyUSB0 watchdog 2000
    miura --port /dev/ttyUSB0 --design my.toml config push     # then `config save` to keep it

Targets take one syntax (miura.cli.targets): SEG X Y, SEG BETA1 BETA2, SEG THETA. Exit codes: 0
done; 2 the controller refused the request as invalid (bad_arg, unreachable, parse_error,
unknown_cmd, line_too_long); 1 refused in its state (disabled, busy, fault, ...); 3 the link
failed (cannot open, no reply, another protocol major). Under --json the outcome is one object:
the reply without its id, {"ok": false, "error": ..., "msg": ...} when refused.
"""

from __future__ import annotations

import argparse
import json
from typing import Any, Callable

from miura.cli.common import UsageError, add_json_flag, angle_deg, design_from_args
from miura.cli.link import Body, serves, without_id
from miura.cli.targets import add_target, target_of
from miura.client import Client
from miura.config_sync import ConfigSyncError, push_design

MsArg = Callable[[str], int]


def fmt_status(st: dict[str, Any]) -> str:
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


def ms_arg(limit: int) -> MsArg:
    """A duration in whole ms within 0..limit (the protocol's range of the argument)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number of ms: {text!r}") from None
        if not 0 <= value <= limit:
            raise argparse.ArgumentTypeError(f"{value} ms is outside 0..{limit}")
        return value
    return parse


def _motion(args: argparse.Namespace, c: Client, r: dict[str, Any], what: str) -> tuple[dict[str, Any], str]:
    text = f"{what}: planned {r.get('ms')} ms"
    if getattr(args, "wait", False):
        # Settled, not just idle: ZP feedback lags the end of the trajectory by the bus gap.
        st = c.wait_settled(timeout=max(5.0, 2.0 + r.get("ms", 0) / 1000.0 * 2))
        r = {**r, "status": without_id(st)}
        text += "\n" + fmt_status(st)
    return r, text


def _simple(cmd: str, text: str) -> Callable[[argparse.Namespace], Body]:
    def make(args: argparse.Namespace) -> Body:
        return lambda c: (c.request(cmd), text)
    return make


def _status(args: argparse.Namespace) -> Body:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        st = c.status()
        return st, fmt_status(st)
    return body


def _hello(args: argparse.Namespace) -> Body:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        assert c.hello_info is not None
        h = c.hello_info
        return h.raw, f"controller {h.fw}, protocol {h.proto}, {h.segments} segment(s), max line {h.max_line} B"
    return body


def _ms(args: argparse.Namespace) -> dict[str, int]:
    return {"ms": args.ms} if args.ms is not None else {}


def _move(args: argparse.Namespace) -> Body:
    t = target_of(args)
    x, y = t.values

    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("move", seg=t.seg, x=x, y=y, **_ms(args))
        return _motion(args, c, r, f"move seg {t.seg} to ({x:g}, {y:g}) mm")
    return body


def _beta(args: argparse.Namespace) -> Body:
    t = target_of(args)
    b1, b2 = t.values

    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("beta", seg=t.seg, beta=[b1, b2], **_ms(args))
        return _motion(args, c, r, f"beta seg {t.seg} to [{b1:g}, {b2:g}] deg")
    return body


def _bend(args: argparse.Namespace) -> Body:
    t = target_of(args)
    theta = t.values[0]

    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("bend", seg=t.seg, theta=theta, **_ms(args))
        return _motion(args, c, r, f"bend finger {t.seg} to {theta:g} deg")
    return body


def _grasp(args: argparse.Namespace) -> Body:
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
            r = {**r, "status": without_id(st)}
            contacts = [s.get("contact") for s in st.get("segs", [])]
            text += f"\ncontact per finger: {contacts}\n" + fmt_status(st)
        return r, text
    return body


def _watchdog(args: argparse.Namespace) -> Body:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("watchdog", **_ms(args))
        ms = r.get("ms")
        return r, f"watchdog: {'off' if ms == 0 else f'{ms} ms'}" + (" (set)" if args.ms is not None else "")
    return body


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text  # an enum value such as sts or gripper


def _config(args: argparse.Namespace) -> Body:
    design = None
    if args.op == "push":
        if getattr(args, "design", None) is None or args.fields:
            raise UsageError("config push takes the design from the global --design FILE (or gripper|continuum), "
                             "no KEY=VALUE")
        design = design_from_args(args)
    fields: dict[str, Any] = {}
    if args.op == "set":
        for item in args.fields:
            key, sep, value = item.partition("=")
            if not sep:
                raise UsageError(f"config set takes KEY=VALUE, got {item!r}")
            fields[key] = _parse_value(value)
    elif args.fields and args.op != "push":
        raise UsageError(f"config {args.op} takes no KEY=VALUE")

    def body(c: Client) -> tuple[dict[str, Any], str]:
        if design is not None:
            try:
                held = push_design(c, design)
            except ConfigSyncError as exc:
                raise UsageError(f"the controller does not take design {design.name!r}: {exc}") from exc
            return held, f"config push: the controller holds design {design.name!r} (not saved: config save)"
        if args.op == "get":
            r = without_id(c.request("config_get"))
            return r, "\n".join(f"{k} = {json.dumps(v)}" for k, v in r.items() if k != "ok")
        if args.op == "set":
            return c.request("config_set", **fields), f"config set: {', '.join(fields)}"
        return c.request(f"config_{args.op}"), f"config {args.op}: done"
    return body


def add_command(subparsers: argparse._SubParsersAction[argparse.ArgumentParser], name: str, help_: str,
                make_body: Callable[[argparse.Namespace], Body], *examples: str) -> argparse.ArgumentParser:
    """A controller command's parser, with --json, --timeout and its examples in the help."""
    p = subparsers.add_parser(name, help=f"[controller] {help_}", description=help_,
                              formatter_class=argparse.RawDescriptionHelpFormatter,
                              epilog="examples:\n" + "\n".join(f"  {e}" for e in examples))
    add_json_flag(p)
    p.add_argument("--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)")
    serves(p, make_body)
    return p


def _add_timing(p: argparse.ArgumentParser) -> None:
    from miura.protocol.generated import PROTO_MS_MAX

    p.add_argument("--ms", type=ms_arg(PROTO_MS_MAX), metavar="MS",
                   help="requested duration in ms; absent: as fast as the controller's limits allow (the reply "
                        "gives the duration planned, stretched when too short)")
    p.add_argument("--wait", action="store_true", help="poll status until the motion is done and print it")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    add = add_command
    add(subparsers, "hello", "identify the controller", _hello, "miura --port sim:gripper hello")
    add(subparsers, "status", "state, tips, servos", _status,
        "miura --port sim:gripper status", "miura --port /dev/ttyUSB0 --json status")
    add(subparsers, "enable", "torque on", _simple("enable", "enabled"), "miura --port /dev/ttyUSB0 enable")
    add(subparsers, "disable", "torque off (drops a held object)", _simple("disable", "disabled"),
        "miura --port /dev/ttyUSB0 disable")
    add(subparsers, "stop", "hold every segment where it is", _simple("stop", "stopped"),
        "miura --port /dev/ttyUSB0 stop")
    add(subparsers, "clear", "leave the fault state", _simple("clear", "cleared"), "miura --port /dev/ttyUSB0 clear")
    add(subparsers, "heartbeat", "feed the watchdog", _simple("heartbeat", "alive"),
        "miura --port sim:gripper heartbeat")

    p = add(subparsers, "watchdog", "read the watchdog time, or set it (0 = off)", _watchdog,
            "miura --port sim:gripper watchdog          # read", "miura --port /dev/ttyUSB0 watchdog 2000     # set 2 s")
    p.add_argument("ms", nargs="?", type=ms_arg(60000), metavar="MS",
                   help="the new watchdog time in ms, 0..60000 (0 = off); absent: report the one in force")

    p = add(subparsers, "move", "move a segment's tip to (x, y) mm", _move,
            "miura --port /dev/ttyUSB0 move 0 30 150 --ms 800 --wait", "miura --port /dev/ttyUSB0 move 0 -20 140")
    add_target(p, "point")
    _add_timing(p)

    p = add(subparsers, "beta", "move a segment to folding angles (deg)", _beta,
            "miura --port /dev/ttyUSB0 beta 0 40 70 --ms 500 --wait")
    add_target(p, "betas")
    _add_timing(p)

    p = add(subparsers, "bend", "bend a one-servo finger to Theta (deg)", _bend,
            "miura --port /dev/ttyUSB0 bend 1 30 --wait")
    add_target(p, "bend", seg_help="finger, counted from 0")
    _add_timing(p)

    p = add(subparsers, "grasp", "grasp cycle: close, release, open", _grasp,
            "miura --port /dev/ttyUSB0 grasp close --wait", "miura --port /dev/ttyUSB0 grasp close --speed 20 --threshold 3",
            "miura --port /dev/ttyUSB0 grasp open")
    p.add_argument("action", choices=("close", "open", "release"),
                   help="close: the grasp cycle; release: back off from the object; open: return to the open pose")
    p.add_argument("--ms", type=ms_arg(60000), metavar="MS",
                   help="nominal duration of the whole cycle, ms (as config grasp_ms)")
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

    p = add(subparsers, "config", "read, change, save or reload the configuration; push: set it to --design FILE",
            _config, "miura --port sim:gripper config get", "miura --port /dev/ttyUSB0 config set watchdog_ms=2000",
            "miura --port /dev/ttyUSB0 config set servo=0 q0=12.5", "miura --port /dev/ttyUSB0 config save",
            "miura --port /dev/ttyUSB0 --design my.toml config push")
    p.add_argument("op", choices=("get", "set", "save", "load", "push"),
                   help="get: print it; set: change fields; save: store it; load: reload the stored one; "
                        "push: configure the controller as --design FILE")
    p.add_argument("fields", nargs="*", metavar="KEY=VALUE", help="for set: fields to change (servo=I selects a servo)")
