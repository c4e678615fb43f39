"""What every simulated servo bus shares: the servos on it, reply timing, injected faults of one
servo (garbling; the rest live in servo.py) and of the wire itself (junk bytes, a cut).

A protocol (zp.py, sts.py) subclasses `ServoBus` and implements `_consume`, which eats complete
frames from the receive buffer and calls `_reply` for each answer. Replies come out of `take` no
earlier than the servo's reply latency plus the time the bytes need on the wire, so a controller
that does not wait long enough for an answer sees it missing, as on a real bus.
"""

from __future__ import annotations

import random
from abc import ABC, abstractmethod
from collections import deque
from dataclasses import dataclass

from miura.sim.servo import Fault, SimServo


@dataclass
class _Pending:
    due: float
    data: bytes


class ServoBus(ABC):
    """A half-duplex bus of simulated servos, fed with the controller's bytes."""

    #: Seconds per byte on the wire (10 bits a byte at the bus's baud rate).
    byte_time_s: float = 10 / 115200

    def __init__(self, servos: list[SimServo], latency_s: float = 0.002, seed: int = 0) -> None:
        self.servos: dict[int, SimServo] = {s.sid: s for s in servos}
        self.latency_s = latency_s
        self._rx = bytearray()
        self._tx: deque[_Pending] = deque()
        self._rng = random.Random(seed)
        self.frames_seen = 0
        self.frames_bad = 0
        self.now = 0.0
        self.cut_until = 0.0  # the wire is cut until then: nothing passes either way
        self.junk_sent = 0

    # -- the controller's side -------------------------------------------------------------------
    def feed(self, data: bytes, now: float) -> None:
        """Bytes the controller sent, at simulated time `now` (seconds)."""
        self.now = now
        if now < self.cut_until:
            return  # into a cut wire
        self._rx += data
        self._consume(self._rx, now)
        if len(self._rx) > 4096:  # a controller spewing noise must not grow us without bound
            del self._rx[:-256]

    def take(self, now: float) -> bytes:
        """Reply bytes that have arrived at the controller by `now`."""
        out = bytearray()
        while self._tx and self._tx[0].due <= now:
            out += self._tx.popleft().data
        return b"" if now < self.cut_until else bytes(out)

    def next_due(self) -> float | None:
        return self._tx[0].due if self._tx else None

    # -- faults of the wire ------------------------------------------------------------------------
    def inject_junk(self, n: int, now: float) -> bytes:
        """n random bytes reach the controller now, between frames (noise, a servo babbling)."""
        data = bytes(self._rng.randrange(256) for _ in range(n))
        start = max(now, self._tx[-1].due) if self._tx else now
        self._tx.append(_Pending(start + n * self.byte_time_s, data))
        self.junk_sent += n
        return data

    def cut(self, seconds: float, now: float) -> None:
        """The wire is cut for `seconds` (0 mends it): frames and replies in flight are lost."""
        self.cut_until = now + seconds
        if seconds > 0:
            self._tx.clear()
            self._rx.clear()

    def step(self, now: float) -> None:
        self.now = now
        for s in self.servos.values():
            s.step(now)

    # -- for protocol subclasses -----------------------------------------------------------------
    @abstractmethod
    def _consume(self, buf: bytearray, now: float) -> None:
        """Parse and act on every complete frame at the start of `buf`, deleting what is used."""

    def _reply(self, servo: SimServo, data: bytes, now: float) -> None:
        if servo.fault is Fault.GARBLED:
            data = self._garble(data)
        start = max(now + self.latency_s, self._tx[-1].due if self._tx else 0.0)
        self._tx.append(_Pending(start + len(data) * self.byte_time_s, data))

    def _garble(self, data: bytes) -> bytes:
        b = bytearray(data)
        for _ in range(max(1, len(b) // 4)):
            i = self._rng.randrange(len(b))
            b[i] ^= 1 << self._rng.randrange(8)
        if len(b) > 2 and self._rng.random() < 0.5:
            del b[self._rng.randrange(len(b))]  # a lost byte as well as flipped bits
        return bytes(b)

    def target(self, sid: int, now: float) -> SimServo | None:
        """The servo that answers to `sid` now, or None (absent, dead or rebooting)."""
        s = self.servos.get(sid)
        if s is None or not s.responsive(now):
            return None
        return s
