"""``miura console``: an interactive session with a controller, for work by hand.

    miura --port /dev/ttyUSB0 console
    miura --port sim:gripper:zp:none console          # the in-process simulator, empty gripper

While it is open the watchdog is fed (status every 0.25 s, miura.console.session), events print
above the line being typed, and the prompt shows the controller's state (`miura idle> `). A line
is the CLI's short syntax (`grasp close`, `move 0 30 150 --ms 800 --wait`), a protocol command as
`NAME key=value` (`calibrate seg=0`) or raw JSON (`{"cmd": "status"}`); see miura.console.lines.
Tab completes command and argument names; history is kept in --history FILE (default
~/.miura_history). Ctrl-C stops a running command and sends stop; Ctrl-D or `exit` leaves.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from miura.cli import link
from miura.cli.common import ArgumentsError, Parser, UsageError
from miura.client import Client, ControllerError, Event
from miura.console import lines
from miura.console.session import Session

DEFAULT_HISTORY = "~/.miura_history"


def _print(text: str) -> None:
    sys.stdout.write(text.rstrip("\n") + "\n")
    sys.stdout.flush()


def _event_text(evt: Event) -> str:
    return "event " + json.dumps(evt, separators=(", ", ": "))


def _console(args: argparse.Namespace) -> int:
    from prompt_toolkit import PromptSession
    from prompt_toolkit.history import FileHistory
    from prompt_toolkit.patch_stdout import patch_stdout

    from miura.console.completion import ConsoleCompleter  # prompt_toolkit only when a console opens

    try:
        client = link.open_client(args)
    except link.LINK_ERRORS as exc:
        return link.link_failed(args, exc, reaching=True)
    parser, commands = lines.build_parser()
    defaults: dict[str, Any] = {"json": False, "design": getattr(args, "design", None), "port": None, "can": None}
    history = Path(args.history).expanduser()
    history.parent.mkdir(parents=True, exist_ok=True)
    prompt: PromptSession[str] = PromptSession(history=FileHistory(str(history)), completer=ConsoleCompleter(commands),
                                               complete_while_typing=False, refresh_interval=0.5)
    with patch_stdout(raw=True):
        session = Session(client, on_event=lambda e: _print(_event_text(e)),
                          on_error=lambda m: _print(f"miura: {m}"))
        try:
            session.start()
            h = client.hello_info
            _print(f"connected to {link.link_name(args)}"
                   + (f": firmware {h.fw}, protocol {h.proto}, {h.segments} segment(s)" if h else "")
                   + "; type help, Ctrl-D leaves")
            while True:
                try:
                    text = prompt.prompt(lambda: f"miura {session.prompt_state()}> ")
                except KeyboardInterrupt:
                    continue  # Ctrl-C at the prompt clears the line
                except EOFError:
                    break
                if not _one(text, session, parser, commands, defaults):
                    break
        finally:
            enabled = bool(session.status and session.status.get("enabled"))
            session.close()
            if enabled:
                _print("miura: the controller stays enabled; without a client its watchdog will stop it")
    return 0


def _one(text: str, session: Session, parser: Parser, commands: dict[str, argparse.ArgumentParser],
         defaults: dict[str, Any]) -> bool:
    """Run one typed line; False when the session should end."""
    try:
        line = lines.parse(text, parser, commands, defaults)
    except (lines.LineError, UsageError) as exc:
        _print(f"miura: {exc}")
        return True
    except ArgumentsError as exc:
        _print(f"miura: {exc}")
        return True
    except SystemExit:  # `move --help` printed its help
        return True
    if line.kind == "exit":
        return False
    if line.kind == "help":
        _print(lines.help_text(commands, line.cmd))
        return True
    if line.kind == "empty":
        return True
    try:
        session.run(lambda c: _execute(line, c))
    except KeyboardInterrupt:
        session.run(lambda c: c.stop())
        _print("interrupted: stop sent")
    except UsageError as exc:
        _print(f"miura: error: {exc}")
    except link.LINK_ERRORS as exc:
        _print(f"miura: link: {exc}")
    return True


def _execute(line: lines.Line, c: Client) -> None:
    if line.kind == "raw":
        reply = c.exchange(line.text, rid=line.rid)
        _print(json.dumps(reply))
    elif line.kind == "proto":
        try:
            reply = c.request(line.cmd, **line.fields)
        except ControllerError as exc:
            reply = exc.reply
        _print(json.dumps(link.without_id(reply)))
    elif line.args is not None:
        link.finish(line.args, c, line.args.body(line.args))


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "console", help="[controller] interactive session: watchdog fed, events shown, completion, history",
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  miura --port /dev/ttyUSB0 console\n  miura --port sim:gripper console --history /tmp/h")
    p.add_argument("--history", default=DEFAULT_HISTORY, metavar="FILE",
                   help=f"file of the typed lines, kept across sessions (default {DEFAULT_HISTORY})")
    p.add_argument("--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)")
    p.set_defaults(func=_console)
