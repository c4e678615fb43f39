"""The Transport base class: line framing, timeouts and time, done once for every backend.

Like python-can's BusABC, the public methods (`send_line`, `recv_line`, `wait`) do the shared
work and call two small backend hooks, `_write` and `_read`. A backend also says what time is:
wall-clock time for real links, the simulation's clock for the in-process lockstep backend, so
that a client waiting for a motion to finish waits in simulated time there.
"""

from __future__ import annotations

import logging
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from types import TracebackType

MAX_LINE = 4096  # longest reply or event line accepted; the protocol's limit is 1280
log = logging.getLogger("miura.link")

#: An observer of every line: tap(direction, line) with direction "tx" (sent) or "rx" (received),
#: and tap("close", "") once when the transport closes.
Tap = Callable[[str, str], None]


class TransportError(OSError):
    """The link failed (closed, unplugged, garbage beyond repair)."""


class Transport(ABC):
    """A line-oriented link to one controller."""

    #: True when `now`/`wait` run on simulated time (the client then never sleeps).
    simulated_time: bool = False

    def __init__(self) -> None:
        self._buf = bytearray()
        self._closed = False
        self.lines_sent = 0
        self.lines_received = 0
        self.taps: list[Tap] = []  # e.g. miura.traffic.Recorder.tap: sees every line both ways

    # -- backend hooks ---------------------------------------------------------------------------
    @abstractmethod
    def _write(self, data: bytes) -> None:
        """Send all of data."""

    @abstractmethod
    def _read(self, timeout: float) -> bytes:
        """Whatever bytes arrive within timeout seconds (b"" when none)."""

    def _close(self) -> None:
        """Release the backend's resources."""

    # -- shared work -----------------------------------------------------------------------------
    def now(self) -> float:
        """Seconds on this transport's clock (monotonic)."""
        return time.monotonic()

    def reply_clock(self) -> float:
        """Seconds on the clock that every reply timeout runs on: `recv_line`'s and the client's
        request deadlines alike. The link's clock, which may differ from `now` (lockstep: `now` is
        simulated time, which stands still while a reply is awaited)."""
        return self.now()

    def wait(self, seconds: float) -> None:
        """Let `seconds` pass on this transport's clock."""
        if seconds > 0:
            time.sleep(seconds)

    def send_line(self, line: str) -> None:
        if self._closed:
            raise TransportError("transport is closed")
        if "\n" in line:
            raise ValueError("a line must not contain a newline")
        self._write(line.encode("utf-8") + b"\n")
        self.lines_sent += 1
        self._observe("tx", line)

    def send_raw(self, data: bytes) -> None:
        """Bytes exactly as given (tests of the controller's framing)."""
        if self._closed:
            raise TransportError("transport is closed")
        self._write(data)

    def recv_line(self, timeout: float) -> str | None:
        """The next non-empty line without its newline, or None when `timeout` passes first."""
        deadline = self.reply_clock() + timeout
        while True:
            line = self._pop_line()
            if line is not None:
                return line
            remaining = deadline - self.reply_clock()
            if remaining <= 0:
                return None
            if self._closed:
                raise TransportError("transport is closed")
            self._buf += self._read(remaining)
            if len(self._buf) > MAX_LINE and b"\n" not in self._buf:
                self._buf.clear()
                raise TransportError(f"received more than {MAX_LINE} bytes without a newline")

    def _pop_line(self) -> str | None:
        while True:
            i = self._buf.find(b"\n")
            if i < 0:
                return None
            raw = bytes(self._buf[:i]).rstrip(b"\r")
            del self._buf[: i + 1]
            if raw.strip():
                self.lines_received += 1
                line = raw.decode("utf-8", errors="replace")
                self._observe("rx", line)
                return line

    def _observe(self, direction: str, line: str) -> None:
        if log.isEnabledFor(logging.DEBUG):
            log.debug("%s %s", ">" if direction == "tx" else "<", line)
        for tap in self.taps:
            tap(direction, line)

    def drain(self) -> None:
        """Drop anything already received (after a reconnect or a garbled exchange)."""
        self._buf.clear()
        while self._read(0.0):
            pass

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._close()
            for tap in self.taps:
                tap("close", "")

    def __enter__(self) -> Transport:
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> None:
        self.close()
