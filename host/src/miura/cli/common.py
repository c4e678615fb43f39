"""What every command shares: argument types with the protocol's ranges, design loading, output.

Commands raise ``UsageError`` (or the model's DesignError, Unreachable, TendonError) for invalid
input; ``miura.cli.main`` turns those into a message on stderr, exit code 2 and, under --json,
one failure object on stdout (``fail``).

Every outcome under --json is one JSON object on stdout: ``{"ok": true, ...results}`` or
``{"ok": false, "error": CODE, "msg": TEXT, ...}``. CODE is the controller's error code when the
controller refused, else one of LOCAL_ERRORS.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, NoReturn

from miura.constants import BETA_ARG_RANGE_DEG, LENGTH_LIMIT_MM
from miura.model.design import KINDS, Design, load_design

EXIT_OK = 0
EXIT_REFUSED = 1  # the controller refused in its state (disabled, busy, fault, storage); a failed check
EXIT_INVALID = 2  # invalid input, found here or by the controller; argparse's usage errors too
EXIT_LINK = 3  # the link failed: cannot open, no reply, another protocol major
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT, as a shell reports it)

# Error codes of failures found on this side of the link (the controller's come from protocol/).
LOCAL_ERRORS = {
    "usage": "invalid arguments or options",
    "design": "the design file is invalid",
    "unreachable": "the model finds the target outside the workspace (with limit)",
    "tendon": "a tendon or servo map is out of its range",
    "link": "the controller cannot be reached, or the link failed",
    "timeout": "the controller did not reply in time",
    "version": "the controller speaks another protocol major",
    "interrupted": "stopped by Ctrl-C",
}


class UsageError(ValueError):
    """Invalid input that argparse could not catch by itself (exit code 2)."""


class ArgumentsError(Exception):
    """argparse refused the command line (raised instead of exiting, so --json can report it)."""

    def __init__(self, usage: str, message: str) -> None:
        super().__init__(message)
        self.usage = usage


class Parser(argparse.ArgumentParser):
    """argparse, with usage errors raised to the caller (subparsers are of this class as well)."""

    def error(self, message: str) -> NoReturn:
        raise ArgumentsError(self.format_usage(), message)


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """``--json`` after the subcommand too; SUPPRESS keeps the global flag's value otherwise."""
    parser.add_argument("--json", action="store_true", default=argparse.SUPPRESS, help="print one JSON object")


def finite_number(text: str) -> float:
    """Any finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not finite: {text!r}")
    return value


def length_mm(text: str) -> float:
    """A length within the protocol's +-LENGTH_LIMIT_MM."""
    value = finite_number(text)
    if abs(value) > LENGTH_LIMIT_MM:
        raise argparse.ArgumentTypeError(f"{value!r} mm is beyond +-{LENGTH_LIMIT_MM} mm")
    return value


def beta_deg(text: str) -> float:
    """A folding angle in degrees within the protocol's BETA_ARG_RANGE_DEG."""
    value = finite_number(text)
    lo, hi = BETA_ARG_RANGE_DEG
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"{value!r} deg is outside [{lo}, {hi}] deg")
    return value


def angle_deg(text: str) -> float:
    """Any finite angle in degrees (for example a bend Theta)."""
    return finite_number(text)


def design_from_args(args: argparse.Namespace) -> Design:
    """The design of ``--design FILE``; a bare kind name (gripper, continuum) loads the packaged one."""
    path = getattr(args, "design", None)
    if path is None:
        return load_design()
    if path in KINDS and not Path(path).exists():
        return load_design(None, kind=path)
    try:
        return load_design(path)
    except OSError as exc:
        raise UsageError(f"cannot read design file {path!r}: {exc.strerror or exc}") from exc


def check_seg(design: Design, seg: int) -> int:
    if not 0 <= seg < design.segments:
        raise UsageError(f"seg {seg} is out of range: design {design.name!r} has segments 0..{design.segments - 1}")
    return seg


def wants_json(args: argparse.Namespace) -> bool:
    return bool(getattr(args, "json", False))


def emit(args: argparse.Namespace, result: dict[str, Any], text: str) -> None:
    """Print ``result`` (ok: true unless it says otherwise) as one JSON line with --json, else
    the human-readable ``text``."""
    if wants_json(args):
        sys.stdout.write(json.dumps({"ok": True, **result}) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


def fail(args: argparse.Namespace | bool, error: str, msg: str, exit_code: int, text: str | None = None,
         **extra: Any) -> int:
    """Report a failure: ``text`` (default: msg) on stderr, and under --json the failure object on
    stdout. ``args`` may be the parsed arguments or, before parsing finished, whether --json was given."""
    as_json = args if isinstance(args, bool) else wants_json(args)
    sys.stderr.write(f"miura: {text or 'error: ' + msg}\n")
    if as_json:
        sys.stdout.write(json.dumps({"ok": False, "error": error, "msg": msg, **extra}) + "\n")
    return exit_code
