"""What a line typed at the console means.

- a raw JSON line (starts with "{"): sent as it is; the reply that belongs to it is printed;
- the CLI's short syntax of a controller command (`grasp close`, `move 0 30 150 --ms 800`,
  `scan`, `ik 0 30 150`, `play line.json`): parsed by the same parsers as `miura COMMAND`;
- any other protocol command as `NAME key=value ...` (`calibrate seg=0`, `telemetry ms=500`,
  `watchdog ms=2000`): values are JSON (`beta=[30,60]`), or bare strings for enum values;
- `help`, `help COMMAND`, `exit` / `quit`.
"""

from __future__ import annotations

import argparse
import json
import shlex
from dataclasses import dataclass, field
from typing import Any

from miura.cli.common import Parser
from miura.protocol.generated import COMMANDS

BUILTINS = ("help", "exit", "quit")
# CLI commands that stream to the terminal themselves: typed here they take the protocol form
# (`telemetry ms=200`), whose events print above the prompt.
NOT_IN_CONSOLE = frozenset({"telemetry"})


class LineError(ValueError):
    """A line that means nothing (its message says why)."""


def build_parser() -> tuple[Parser, dict[str, argparse.ArgumentParser]]:
    """The controller commands of the CLI, as `miura` registers them; those with a console body."""
    from miura.cli import kin_cmd, play_cmd, remote_cmd, scan_cmd

    parser = Parser(prog="", add_help=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in (remote_cmd, scan_cmd, kin_cmd, play_cmd):
        module.register(sub)
    commands: dict[str, argparse.ArgumentParser] = {name: p for name, p in sub.choices.items()
                if name not in NOT_IN_CONSOLE and callable(p.get_default("body"))}
    return parser, commands


@dataclass
class Line:
    kind: str  # "empty", "raw", "cli", "proto", "help", "exit"
    text: str = ""
    args: argparse.Namespace | None = None
    cmd: str = ""
    fields: dict[str, Any] = field(default_factory=dict)
    rid: int | None = None


def _value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def parse(text: str, parser: Parser, commands: dict[str, argparse.ArgumentParser],
          defaults: dict[str, Any]) -> Line:
    """The meaning of one typed line; LineError or the parsers' ArgumentsError when it has none."""
    line = text.strip()
    if not line:
        return Line("empty")
    if line.startswith("{"):
        try:
            msg = json.loads(line)
        except json.JSONDecodeError:
            msg = None  # sent anyway: the controller's parse_error is the answer
        rid = msg.get("id") if isinstance(msg, dict) and isinstance(msg.get("id"), int) else None
        return Line("raw", text=line, rid=rid)
    try:
        words = shlex.split(line)
    except ValueError as exc:
        raise LineError(str(exc)) from None
    head = words[0]
    if head in ("exit", "quit"):
        return Line("exit")
    if head == "help":
        return Line("help", cmd=words[1] if len(words) > 1 else "")
    if head in commands:
        ns = argparse.Namespace(**defaults)
        args = parser.parse_args(words, namespace=ns)
        return Line("cli", args=args, cmd=head)
    if head in COMMANDS:
        fields: dict[str, Any] = {}
        for w in words[1:]:
            key, sep, value = w.partition("=")
            if not sep or not key:
                raise LineError(f"{head} takes key=value arguments, got {w!r}")
            fields[key] = _value(value)
        return Line("proto", cmd=head, fields=fields)
    raise LineError(f"unknown command {head!r}: type help for the list, or a JSON line")


def help_text(commands: dict[str, argparse.ArgumentParser], name: str = "") -> str:
    if name in commands:
        return commands[name].format_help()
    if name in COMMANDS:
        args = COMMANDS[name].get("args", [])
        spelled = " ".join(f"{a['name']}={'[' if a.get('optional') else ''}{a['type']}{']' if a.get('optional') else ''}"
                           for a in args)
        return f"{name} {spelled}".rstrip()
    cli = " ".join(sorted(commands))
    proto = " ".join(sorted(set(COMMANDS) - set(commands)))
    return (f"commands (as miura COMMAND): {cli}\n"
            f"protocol commands (NAME key=value ...): {proto}\n"
            "a line starting with { is sent as raw JSON; help COMMAND for one; Ctrl-C stops a running command "
            "and the controller; Ctrl-D or exit leaves")
