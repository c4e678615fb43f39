"""A simulated servo bus alone on a pseudo-terminal, in real time, so that the tools people use
on real buses (Feetech's SDK and feetech-cli, a terminal for ZP's ASCII commands) can talk to
the simulated servos exactly as miura's controller does.

Quirks (`--quirks`, comma separated, each optionally for one servo as `ID:key=value`):
  ZP:   dead_ms=15 (no answer this long after a move or torque command), crlf=1, ack=0 (#OK! to
        torque and setting commands), version=TEXT, mode=1..8
  STS:  phase=8 (bit 3: goal speed 0 is the maximum), status=BITS (forced status bits),
        return_delay=250 (register 7, 2 us units)
  both: ignore_goals=1, speed_scale=0.5, stop_at_deg=DEG (servos that do not follow)
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty

from miura.sim.bus import ServoBus
from miura.sim.bus_log import BusLog
from miura.sim.servo import SimServo
from miura.sim.sts import REG_PHASE, REG_RETURN_DELAY, StsBus
from miura.sim.zp import ZpBus

SERVO_KEYS = {"ignore_goals": bool, "speed_scale": float, "stop_at_deg": float}
ZP_KEYS = {"dead_ms": float, "crlf": bool, "ack": bool, "version": str, "mode": int}
STS_KEYS = {"phase": int, "status": int, "return_delay": int}


class QuirkError(ValueError):
    pass


def _value(kind: type, text: str) -> object:
    if kind is bool:
        if text not in ("0", "1", "true", "false"):
            raise QuirkError(f"not 0/1: {text!r}")
        return text in ("1", "true")
    try:
        return kind(text)
    except ValueError:
        raise QuirkError(f"not a {kind.__name__}: {text!r}") from None


def apply_quirks(bus: ServoBus, spec: str) -> None:
    """Sets `spec` ("key=value,ID:key=value,...") on the servos of `bus` (QuirkError if bad)."""
    family = ZP_KEYS if isinstance(bus, ZpBus) else STS_KEYS
    for item in filter(None, (p.strip() for p in spec.split(","))):
        who, _, kv = item.rpartition(":") if ":" in item.partition("=")[0] else ("", "", item)
        key, eq, text = kv.partition("=")
        if not eq:
            raise QuirkError(f"{item!r}: expected key=value")
        ids = list(bus.servos) if not who else [int(who)] if who.isdigit() else []
        if not ids or any(i not in bus.servos for i in ids):
            raise QuirkError(f"{item!r}: no servo {who!r} on this bus")
        if key in SERVO_KEYS:
            for i in ids:
                setattr(bus.servos[i], key, _value(SERVO_KEYS[key], text))
        elif key in family:
            v = _value(family[key], text)
            for i in ids:
                _set_family(bus, i, key, v)
        else:
            known = ", ".join([*SERVO_KEYS, *family])
            raise QuirkError(f"{item!r}: unknown quirk {key!r} for this family; known: {known}")


def _set_family(bus: ServoBus, sid: int, key: str, v: object) -> None:
    if isinstance(bus, ZpBus):
        q = bus.quirks[sid]
        if key == "dead_ms":
            q.dead_after_move_s = float(v) / 1000.0  # type: ignore[arg-type]
        elif key == "mode":
            bus.mode[sid] = int(v)  # type: ignore[call-overload]
        else:
            setattr(q, key, v)
    elif isinstance(bus, StsBus):
        if key == "status":
            bus.status_bits[sid] = int(v)  # type: ignore[call-overload]
        else:
            bus.regs[sid][REG_PHASE if key == "phase" else REG_RETURN_DELAY] = int(v) & 0xFF  # type: ignore[call-overload]


def make_bus(family: str, ids: list[int]) -> ServoBus:
    servos = [SimServo(sid=i, torque=False) for i in ids]
    if family == "zp":
        return ZpBus(servos)
    if family == "sts":
        return StsBus(servos)
    raise QuirkError(f"unknown servo family {family!r}; known: zp, sts")


class ServoPort:
    """`bus` served on a new pty until stop(); `port` is the path a client opens."""

    def __init__(self, bus: ServoBus, log: BusLog | None = None) -> None:
        self.bus = bus
        self.log = log
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # bytes pass unchanged, whatever the client sets
        self.port = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._t0 = time.monotonic()

    def now(self) -> float:
        return time.monotonic() - self._t0

    def serve(self) -> None:
        while not self._stop.is_set():
            due = self.bus.next_due()
            wait = 0.05 if due is None else min(0.05, max(0.0, due - self.now()))
            ready, _, _ = select.select([self._master], [], [], wait)
            now = self.now()
            if ready:
                try:
                    data = os.read(self._master, 4096)
                except OSError:  # no client has the port open
                    data = b""
                    time.sleep(0.01)
                if data:
                    if self.log is not None:
                        self.log.record(now, "tx", data)
                    self.bus.feed(data, now)
            self.bus.step(now)
            out = self.bus.take(now)
            if out:
                if self.log is not None:
                    self.log.record(now, "rx", out)
                os.write(self._master, out)

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self.stop()
        for fd in (self._master, self._slave):
            os.close(fd)
        if self.log is not None:
            self.log.close()
