"""Serial backend: any pyserial URL (a real port, a pty path, socket://host:port, loop://)."""

from __future__ import annotations

import json
import select
import time
from collections.abc import Callable

import serial

from miura.transport.base import Transport, TransportError

DEFAULT_BAUD = 115200


class SerialTransport(Transport):
    def __init__(self, url: str, baudrate: int = DEFAULT_BAUD) -> None:
        super().__init__()
        self.url = url
        try:
            self._port = serial.serial_for_url(url, baudrate=baudrate, timeout=0, write_timeout=2.0)
        except (serial.SerialException, ValueError) as exc:
            raise TransportError(f"cannot open {url}: {exc}") from exc
        # select() on the descriptor where there is one: changing pyserial's timeout on every
        # read costs a tcsetattr each time, which halves the round-trip rate on a pty.
        self._fd: int | None = None
        sock = getattr(self._port, "_socket", None)
        if sock is not None:
            self._fd = sock.fileno()
        else:
            try:
                self._fd = self._port.fileno()
            except (AttributeError, serial.SerialException, OSError):
                self._fd = None

    def _write(self, data: bytes) -> None:
        try:
            self._port.write(data)
            self._port.flush()
        except serial.SerialException as exc:
            raise TransportError(f"{self.url}: write failed: {exc}") from exc

    def _read(self, timeout: float) -> bytes:
        try:
            if self._fd is not None:
                ready, _, _ = select.select([self._fd], [], [], max(0.0, timeout))
                if not ready:
                    return b""
                data: bytes = self._port.read(4096)  # timeout 0: what is there, at once
                return data
            self._port.timeout = max(0.0, timeout)
            first: bytes = self._port.read(1)
            if not first:
                return b""
            # Whatever else is already there, without waiting again.
            self._port.timeout = 0
            rest: bytes = self._port.read(4096)
            return first + rest
        except serial.SerialException as exc:
            raise TransportError(f"{self.url}: read failed: {exc}") from exc

    def _close(self) -> None:
        self._port.close()


class LockstepSerialTransport(SerialTransport):
    """A link to `miura sim --time lockstep` (spec `lockstep:URL`): time is the simulation's.

    `wait` asks the simulator to let simulated time pass ({"sim": "advance", "ms": N}) and `now`
    is the simulated time it reports; reply timeouts still run on the wall clock.
    """

    simulated_time = True

    def __init__(self, url: str, baudrate: int = DEFAULT_BAUD) -> None:
        super().__init__(url, baudrate)
        self._sim_now = 0.0
        self._pending_ms = 0.0

    def now(self) -> float:
        return self._sim_now + self._pending_ms / 1000.0

    def reply_clock(self) -> float:
        return time.monotonic()

    def wait(self, seconds: float) -> None:
        ms = int(round(seconds * 1000.0 + self._pending_ms))
        if ms <= 0:
            self._pending_ms += seconds * 1000.0
            return
        self._pending_ms = 0.0
        self._write(b'{"sim":"advance","ms":%d}\n' % ms)
        kept = bytearray()
        deadline = time.monotonic() + 5.0 + ms / 1000.0
        while time.monotonic() < deadline:
            self._buf += self._read(0.1)
            while b"\n" in self._buf:
                i = self._buf.index(b"\n")
                line = bytes(self._buf[: i + 1])
                del self._buf[: i + 1]
                if line.startswith(b'{"sim"'):
                    self._sim_now = float(json.loads(line).get("now_ms", 0)) / 1000.0
                    self._buf[:0] = kept
                    return
                kept += line
        self._buf[:0] = kept
        raise TransportError(f"{self.url}: the simulator did not confirm advancing {ms} ms")


class ClockedSerialTransport(SerialTransport):
    """A serial link to a simulated board whose time may run slower than the wall clock (the
    Mega 2560 in simavr, miura.sim.avr): `now`, reply deadlines and `wait` run on the board's
    clock (`clock()`, seconds), so that a client waits as long as it would beside a real board,
    however fast the simulation runs. Reads still block on the wall clock: a board second lasts
    at least a wall second, so they return early at worst, and recv_line reads on."""

    #: The longest wall-clock sleep of one wait step: the board's clock is polled this often.
    POLL_S = 0.002

    def __init__(self, url: str, clock: Callable[[], float], baudrate: int = DEFAULT_BAUD) -> None:
        super().__init__(url, baudrate)
        self._clock = clock

    def now(self) -> float:
        return self._clock()

    def wait(self, seconds: float) -> None:
        end = self._clock() + seconds
        while (left := end - self._clock()) > 0:
            time.sleep(min(left, self.POLL_S))
