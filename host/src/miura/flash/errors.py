"""Why a flash failed, each with its exit code (miura flash documents them)."""

from __future__ import annotations

from typing import Any

EXIT_BUILD = 3
EXIT_UPLOAD = 4
EXIT_NO_BOARD = 5
EXIT_WRONG_BUILD = 6
EXIT_PROTO = 7
EXIT_CONFIG = 8


class FlashError(RuntimeError):
    """A failed step: `code` is the exit code, `output` what the failing tool printed."""

    code = 1

    def __init__(self, msg: str, output: str = "", result: dict[str, Any] | None = None) -> None:
        super().__init__(msg)
        self.output = output
        self.result = result or {}  # what is known at the failure (board, build, verified...)


class BuildFailed(FlashError):
    code = EXIT_BUILD


class UploadFailed(FlashError):
    code = EXIT_UPLOAD


class BoardGone(FlashError):
    code = EXIT_NO_BOARD


class WrongBuild(FlashError):
    code = EXIT_WRONG_BUILD


class ProtoMismatch(FlashError):
    code = EXIT_PROTO


class ConfigFailed(FlashError):
    code = EXIT_CONFIG
