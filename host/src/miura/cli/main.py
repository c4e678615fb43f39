"""The ``miura`` command (also ``python -m miura``).

Subcommands are discovered, not listed: every module ``miura/cli/*_cmd.py`` that defines
``register(subparsers) -> None`` is imported, and its ``register`` adds its parsers, each of which
sets ``func=handler`` with ``handler(args) -> int`` (the exit code). So a new command is one new
file and no edit here. Global options (before the subcommand): --design FILE, --json, --port URL,
--can INTERFACE:CHANNEL, --baud N, --bitrate N, --node N, --record FILE.mcap (the link's traffic),
-v/-vv (stdlib logging on stderr: info, then debug with every line on the link).

Exit codes (miura.cli.common): 0 success; 1 refused by the controller in its state (disabled,
busy, fault, storage) or a failed check; 2 invalid input, found here or by the controller
(argparse's usage errors too); 3 the link failed; 130 Ctrl-C. The message goes to stderr; under
--json every outcome is also one JSON object on stdout, {"ok": false, "error": CODE, "msg": ...}
for a failure.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

import miura
import miura.cli
from miura.cli.common import EXIT_INTERRUPTED, EXIT_INVALID, ArgumentsError, Parser, UsageError, fail
from miura.cli.diagnostics import setup_logging
from miura.cli.link import add_link_options
from miura.model.design import DesignError
from miura.model.kinematics import Unreachable
from miura.model.tendon import TendonError

# The model's refusals of bad input and their error codes; anything else escaping a handler is a
# bug and keeps its traceback.
INVALID_INPUT: dict[type[Exception], str] = {
    UsageError: "usage", DesignError: "design", Unreachable: "unreachable", TendonError: "tendon",
}


def command_modules() -> list[str]:
    """Names of the discovered command modules, sorted so that help lists them stably."""
    return sorted(
        f"miura.cli.{info.name}"
        for info in pkgutil.iter_modules(miura.cli.__path__)
        if info.name.endswith("_cmd")
    )


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="miura", description="Miura-ori origami continuum gripper: model, tools, controller client.",
                    epilog="example: miura --port sim:gripper --json status    (miura COMMAND --help for each command)")
    parser.add_argument("--version", action="version", version=f"miura {miura.__version__}")
    parser.add_argument("--design", metavar="FILE", help="design TOML (default: the packaged gripper; 'continuum' for the bench)")
    parser.add_argument("--json", action="store_true", default=False, help="machine-readable output: one JSON object")
    add_link_options(parser)
    parser.add_argument("--record", metavar="FILE.mcap", help="record the controller link's traffic as MCAP")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="log output: -v info, -vv debug with every line on the link (default warnings)")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in command_modules():
        try:
            module = importlib.import_module(name)
        except Exception as exc:  # one broken command must not take the others down
            sys.stderr.write(f"miura: warning: command module {name} failed to load: {exc!r}\n")
            continue
        register = getattr(module, "register", None)
        if callable(register):
            register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        setup_logging(args.verbose)
        if not callable(getattr(args, "func", None)):
            parser.error(f"command {args.command!r} needs a subcommand (see miura {args.command} --help)")
    except ArgumentsError as exc:
        sys.stderr.write(exc.usage)
        return fail("--json" in argv, "usage", str(exc), EXIT_INVALID)
    try:
        code = args.func(args)
    except tuple(INVALID_INPUT) as exc:
        code_name = next(name for kind, name in INVALID_INPUT.items() if isinstance(exc, kind))
        extra = {"limit": exc.limit} if isinstance(exc, Unreachable) else {}
        return fail(args, code_name, str(exc), EXIT_INVALID, **extra)
    except KeyboardInterrupt:
        return fail(args, "interrupted", "interrupted", EXIT_INTERRUPTED)
    except BrokenPipeError:
        # `miura ... | head`: the reader left; nothing to report.
        return 0
    return int(code)


if __name__ == "__main__":
    sys.exit(main())
