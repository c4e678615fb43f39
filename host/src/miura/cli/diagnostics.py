"""The host's diagnostics through stdlib logging, as -v/--verbose asks (the ``miura`` loggers:
miura.link logs every line on the link at debug, miura.trials.* the samples at info)."""

from __future__ import annotations

import logging
import sys


class _Stderr(logging.StreamHandler):  # type: ignore[type-arg]
    """Writes to whatever sys.stderr is at the time (tests swap it)."""

    @property
    def stream(self) -> object:
        return sys.stderr

    @stream.setter
    def stream(self, _value: object) -> None:
        pass


def setup_logging(verbose: int) -> None:
    """The host's diagnostics (the ``miura`` loggers) on stderr: warnings, -v info, -vv debug."""
    logger = logging.getLogger("miura")
    logger.setLevel(logging.WARNING if verbose <= 0 else logging.INFO if verbose == 1 else logging.DEBUG)
    if not any(isinstance(h, _Stderr) for h in logger.handlers):
        handler = _Stderr()
        handler.setFormatter(logging.Formatter("miura: %(levelname)s: %(name)s: %(message)s"))
        logger.addHandler(handler)
