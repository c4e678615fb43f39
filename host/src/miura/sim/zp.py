"""Zhongling ZP bus servos (ZP20D and kin), byte for byte: ASCII frames `#IIIcmd!` at 115200 8N1.

Frames the simulator understands (III = id 000-254, 255 = every servo, which never answers):

| frame | effect | reply |
|---|---|---|
| `#000P1500T1000!` | move to pulse 1500 us in 1000 ms (T optional, T0000 = full speed) | none |
| `{#000P1500T1000!#001P1600T1000!}` | several moves started together | none |
| `#000PRAD!` | read position | `#000P1500!` |
| `#000PVER!` | firmware version | `#000@ ZL-ZServo_AD_CBM V2.1.16STG!` (per servo: `ZpQuirks.version`) |
| `#000PID!` | presence / read id (also with 255 on a one-servo bus) | `#000P!` |
| `#000PID001!` | change id | none |
| `#000PULK!` / `#000PULR!` | torque off (limp) / torque on, holding | none |
| `#000PDST!` `#000PDPT!` `#000PDCT!` | stop / pause / continue the move | none |
| `#000PMOD1!` .. `#000PMOD8!`, `#000PMOD!` | set / read the mode | none, `#000PMOD1!` |
| `#000PBD1!` .. `#000PBD8!` | set baud rate (no effect here) | none |
| `#000PRTV!` | supply voltage and temperature | `#000P12.0V30T!` |
| `#000PSCK!` | take the present position as the new centre (1500) | none |
| `#000PCLE!` | factory reset: centre offset 0, mode 1 | none |

Pulse 500-2500 us spans 270 degrees, 1500 = centre = 0 degrees. The protocol has no checksum
and no load feedback; only queries are answered, and a frame the servo does not recognise gets
no answer either.

What real servos do differently, per servo (`ZpQuirks`; the defaults are those of the published
bench log of a ZP10D-class servo, firmware CBM V2.1.16STG, on a CH340 adapter):
- `dead_after_move_s`: a query that comes within this time after a move or torque command is
  not answered (the log: a read right after a position command timed out; 20 ms later it was
  answered). Default 15 ms.
- `crlf`: replies end with CR LF. Default on.
- `ack`: torque and setting commands answer `#OK!`, as the command sheet says; the logged
  firmware says nothing. Default off.
- `version`: the text between the id and `!` of the PVER reply.
The mode (`mode`, PMOD) is per servo too; 1 is the factory mode.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from miura.sim.bus import ServoBus
from miura.sim.servo import SimServo

BROADCAST = 255
PULSE_MIN, PULSE_MAX, PULSE_CENTRE = 500, 2500, 1500
DEG_PER_US = 270.0 / 2000.0
MAX_FRAME = 40  # longer than any valid frame: junk is dropped rather than buffered forever
BANNER = "@ ZL-ZServo_AD_CBM V2.1.16STG"


@dataclass
class ZpQuirks:
    """How one simulated ZP servo differs from the command sheet (see the module doc)."""

    dead_after_move_s: float = 0.015
    crlf: bool = True
    ack: bool = False
    version: str = BANNER

_MOVE = re.compile(rb"P(\d{4})(?:T(\d{4}))?")
_QUERIES = (b"PRAD", b"PVER", b"PID", b"PMOD", b"PRTV")
_CMD = re.compile(rb"(\d{3})(.*)", re.S)


def pulse_to_deg(pulse: float) -> float:
    return (pulse - PULSE_CENTRE) * DEG_PER_US


def deg_to_pulse(deg: float) -> int:
    return int(round(PULSE_CENTRE + deg / DEG_PER_US))


class ZpBus(ServoBus):
    byte_time_s = 10 / 115200

    def __init__(self, servos: list[SimServo], latency_s: float = 0.003, seed: int = 0) -> None:
        super().__init__(servos, latency_s, seed)
        self.mode: dict[int, int] = {s.sid: 1 for s in servos}
        self.centre_offset: dict[int, float] = {s.sid: 0.0 for s in servos}
        self.quirks: dict[int, ZpQuirks] = {s.sid: ZpQuirks() for s in servos}
        self._commanded: dict[int, float] = {}  # servo id -> time of its last move or torque command
        self.missed = 0  # queries that fell into a dead window

    def _consume(self, buf: bytearray, now: float) -> None:
        while True:
            start = buf.find(b"#")
            if start < 0:
                junk = buf.strip(b"{} \r\n")
                if junk:
                    self.frames_bad += 1
                buf.clear()
                return
            if buf[:start].strip(b"{} \r\n"):
                self.frames_bad += 1
            del buf[:start]
            end = buf.find(b"!")
            nxt = buf.find(b"#", 1)
            if 0 <= nxt < end or (end < 0 and nxt > 0):
                self.frames_bad += 1  # a frame cut off by the next one
                del buf[:nxt]
                continue
            if end < 0:
                if len(buf) > MAX_FRAME:
                    self.frames_bad += 1
                    buf.clear()
                return
            frame = bytes(buf[1:end])
            del buf[: end + 1]
            self.frames_seen += 1
            self._frame(frame, now)

    def _frame(self, frame: bytes, now: float) -> None:
        m = _CMD.fullmatch(frame)
        if not m:
            self.frames_bad += 1
            return
        sid, body = int(m.group(1)), m.group(2)
        if sid == BROADCAST:
            for s in list(self.servos.values()):
                if s.responsive(now):
                    self._execute(s, body, now, answer=body == b"PID" and len(self.servos) == 1)
            return
        servo = self.target(sid, now)
        if servo is not None:
            self._execute(servo, body, now, answer=True)

    def _execute(self, s: SimServo, body: bytes, now: float, answer: bool) -> None:
        q = self.quirks.setdefault(s.sid, ZpQuirks())
        query = body in _QUERIES
        if query and now - self._commanded.get(s.sid, -1.0) < q.dead_after_move_s:
            self.missed += 1
            return
        reply = self._apply(s, body, now)
        if reply is None:
            self.frames_bad += 1
            return
        if _MOVE.fullmatch(body) or body in (b"PULK", b"PULR"):
            self._commanded[s.sid] = now
        if not reply and not query and q.ack and not _MOVE.fullmatch(body):
            reply = b"#OK!"
        if answer and reply:
            self._reply(s, reply + (b"\r\n" if q.crlf else b""), now)

    def _apply(self, s: SimServo, body: bytes, now: float) -> bytes | None:
        """Act on one command; the reply (b"" = none) or None when the command is unknown."""
        ack = b""  # settings and motion commands are not queries: the servo says nothing
        mv = _MOVE.fullmatch(body)
        if mv:
            pulse = min(PULSE_MAX, max(PULSE_MIN, int(mv.group(1))))
            ms = int(mv.group(2)) if mv.group(2) else 0
            s.command_move(pulse_to_deg(pulse) + self.centre_offset[s.sid], ms, now)
            return b""
        if body == b"PRAD":
            pulse = deg_to_pulse(s.angle - self.centre_offset[s.sid])
            return b"#%03dP%04d!" % (s.sid, min(9999, max(0, pulse)))
        if body == b"PVER":
            return b"#%03d%s!" % (s.sid, self.quirks[s.sid].version.encode())
        if body == b"PID":
            return b"#%03dP!" % s.sid
        if re.fullmatch(rb"PID\d{3}", body):
            new = int(body[3:])
            if new >= BROADCAST:
                return None
            del self.servos[s.sid]
            self.mode[new] = self.mode.pop(s.sid)
            self.centre_offset[new] = self.centre_offset.pop(s.sid)
            self.quirks[new] = self.quirks.pop(s.sid, ZpQuirks())
            s.sid = new
            self.servos[new] = s
            return ack
        if body == b"PULK":
            s.set_torque(False)
            return ack
        if body == b"PULR":
            s.set_torque(True)
            return ack
        if body == b"PDST":
            s.stop()
            return ack
        if body == b"PDPT":
            s.paused = True
            return ack
        if body == b"PDCT":
            s.paused = False
            return ack
        if body == b"PMOD":
            return b"#%03dPMOD%d!" % (s.sid, self.mode[s.sid])
        if re.fullmatch(rb"PMOD[1-8]", body):
            self.mode[s.sid] = int(body[4:])
            return ack
        if re.fullmatch(rb"PBD[1-8]", body):
            return ack
        if body == b"PRTV":
            return b"#%03dP12.0V30T!" % s.sid
        if body == b"PSCK":
            self.centre_offset[s.sid] = s.angle
            return ack
        if body == b"PCLE":
            self.centre_offset[s.sid] = 0.0
            self.mode[s.sid] = 1
            return ack
        return None
