"""Feetech STS bus servos (STS3215 and kin), byte for byte, at 1 Mbps.

Instruction packet `FF FF ID LEN INSTR PARAMS CHK`, status packet `FF FF ID LEN ERR PARAMS CHK`,
LEN = number of params + 2, CHK = ~(ID + LEN + INSTR/ERR + PARAMS) & 0xFF. Instructions: ping 0x01,
read 0x02 (addr, count), write 0x03 (addr, data...), reg write 0x04, action 0x05, reset 0x06,
sync write 0x83 (addr, len, then id + data per servo; no reply). 16-bit registers are
little-endian; position, speed and load carry their sign in a sign bit (bit 15, bit 15, bit 10),
not in two's complement. Broadcast id 0xFE never answers.

4096 steps a turn, 2048 = centre = 0 degrees. Status bits (the ERR byte and register 65), per
the published memory table: input voltage 0x01, magnetic encoder 0x02, overheat 0x04,
overcurrent 0x08, overload 0x20. A jammed servo (Fault.STALL) reports overload; a shaft held by
an object in a grasp does not (its overload protection, registers 35-36, is not modelled).
Present load is the motor drive duty, 0..1000 = 0..100 % of the supply voltage.

As the memory table has them, and unlike an idealised servo:
- goal speed 0 means "as fast as it can" only with bit 3 of the phase register (18) set; with
  it clear (the simulator's default, `phase=0`) a goal written with speed 0 is not moved to.
- replies leave after the return delay, register 7 in 2 us units: 250 (500 us) from the factory.
Per servo, `status_bits` forces status bits (a test's overheat or encoder error).
"""

from __future__ import annotations

from miura.sim.bus import ServoBus
from miura.sim.servo import Fault, SimServo

BROADCAST = 0xFE
PING, READ, WRITE, REG_WRITE, ACTION, RESET, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x82, 0x83
STEPS_PER_TURN = 4096
CENTRE = 2048
ERR_VOLTAGE = 0x01
ERR_ENCODER = 0x02
ERR_OVERHEAT = 0x04
ERR_OVERCURRENT = 0x08
ERR_OVERLOAD = 0x20
PHASE_SPEED0_MAX = 0x08  # phase register bit 3: goal speed 0 = maximum (else: stop)
FACTORY_RETURN_DELAY = 250  # 2 us units: 500 us

# Register addresses (STS memory table).
REG_FW_MAJOR, REG_FW_MINOR = 0, 1
REG_MODEL = 3
REG_ID = 5
REG_RETURN_DELAY = 7
REG_MIN_ANGLE, REG_MAX_ANGLE = 9, 11
REG_PHASE = 18
REG_MODE = 33
REG_TORQUE_ENABLE = 40
REG_ACCEL = 41
REG_GOAL_POS = 42
REG_GOAL_TIME = 44
REG_GOAL_SPEED = 46
REG_LOCK = 55
REG_PRESENT_POS = 56
REG_PRESENT_SPEED = 58
REG_PRESENT_LOAD = 60
REG_VOLTAGE = 62
REG_TEMPERATURE = 63
REG_STATUS = 65
REG_MOVING = 66
REG_CURRENT = 69
N_REGS = 71

DEG_PER_STEP = 360.0 / STEPS_PER_TURN


def checksum(body: bytes) -> int:
    return (~sum(body)) & 0xFF


def packet(sid: int, code: int, params: bytes = b"") -> bytes:
    """An instruction (or status) packet with its header, length and checksum."""
    body = bytes([sid, len(params) + 2, code]) + params
    return b"\xff\xff" + body + bytes([checksum(body)])


def encode_signed(value: int, sign_bit: int) -> int:
    mag = min(abs(value), (1 << sign_bit) - 1)
    return mag | (1 << sign_bit) if value < 0 else mag


def decode_signed(raw: int, sign_bit: int) -> int:
    mag = raw & ((1 << sign_bit) - 1)
    return -mag if raw & (1 << sign_bit) else mag


def steps_to_deg(steps: float) -> float:
    return (steps - CENTRE) * DEG_PER_STEP


def deg_to_steps(deg: float) -> int:
    return int(round(CENTRE + deg / DEG_PER_STEP))


class StsBus(ServoBus):
    byte_time_s = 10 / 1_000_000

    def __init__(self, servos: list[SimServo], latency_s: float | None = None, seed: int = 0,
                 phase: int = 0) -> None:
        # latency_s overrides every servo's return delay (register 7) when given.
        super().__init__(servos, 0.0 if latency_s is None else latency_s, seed)
        self.fixed_latency = latency_s is not None
        self.phase = phase
        self.status_bits: dict[int, int] = {}
        self.regs: dict[int, bytearray] = {s.sid: self._power_on_regs(s) for s in servos}
        self._registered: dict[int, tuple[int, bytes]] = {}
        self._seen_resets: dict[int, int] = {s.sid: 0 for s in servos}

    def _power_on_regs(self, s: SimServo) -> bytearray:
        r = bytearray(N_REGS)
        r[REG_FW_MAJOR], r[REG_FW_MINOR] = 3, 6
        r[REG_MODEL], r[REG_MODEL + 1] = 9, 3  # servo version (the model the SDK's ping reads); any nonzero
        r[REG_ID] = s.sid
        r[REG_RETURN_DELAY] = FACTORY_RETURN_DELAY
        r[REG_PHASE] = self.phase
        r[REG_MIN_ANGLE : REG_MIN_ANGLE + 2] = max(0, deg_to_steps(s.min_deg)).to_bytes(2, "little")
        r[REG_MAX_ANGLE : REG_MAX_ANGLE + 2] = min(4095, deg_to_steps(s.max_deg)).to_bytes(2, "little")
        r[REG_VOLTAGE], r[REG_TEMPERATURE] = 120, 30
        return r

    def _consume(self, buf: bytearray, now: float) -> None:
        while True:
            start = buf.find(b"\xff\xff")
            if start < 0:
                keep = buf.endswith(b"\xff")  # maybe the first half of a header
                if len(buf) > int(keep):
                    self.frames_bad += 1
                del buf[: len(buf) - int(keep)]
                return
            if start:
                self.frames_bad += 1
                del buf[:start]
            while len(buf) > 2 and buf[2] == 0xFF:  # FF FF FF ...: the header is the last two
                del buf[0]
            if len(buf) < 4:
                return
            n = buf[3]
            if n < 2:
                self.frames_bad += 1
                del buf[:2]
                continue
            if len(buf) < 4 + n:
                return
            frame = bytes(buf[: 4 + n])
            body = frame[2:-1]
            if checksum(body) != frame[-1]:
                self.frames_bad += 1
                del buf[:2]
                continue
            del buf[: 4 + n]
            self.frames_seen += 1
            self._instruction(body[0], body[2], body[3:], now)

    def _reply(self, servo: SimServo, data: bytes, now: float) -> None:
        if not self.fixed_latency:
            self.latency_s = self.regs[servo.sid][REG_RETURN_DELAY] * 2e-6
        super()._reply(servo, data, now)

    def _instruction(self, sid: int, instr: int, params: bytes, now: float) -> None:
        if instr == SYNC_WRITE:
            self._sync_write(params, now)
            return
        if instr == SYNC_READ and len(params) >= 2:
            # Each listed servo answers in turn, as if read on its own.
            for each in params[2:]:
                listed = self.target(each, now)
                if listed is not None:
                    self._refresh(listed)
                    answer = self._execute(listed, READ, params[:2], now)
                    if answer is not None:
                        self._reply(listed, packet(listed.sid, self._error(listed), answer), now)
            return
        targets = [s for s in self.servos.values() if s.responsive(now)] if sid == BROADCAST else []
        if sid != BROADCAST:
            one = self.target(sid, now)
            targets = [one] if one else []
        for s in targets:
            self._refresh(s)
            reply = self._execute(s, instr, params, now)
            if reply is not None and sid != BROADCAST:
                self._reply(s, packet(s.sid, self._error(s), reply), now)

    def _execute(self, s: SimServo, instr: int, params: bytes, now: float) -> bytes | None:
        """Run one instruction; the status params to answer with, or None for no answer."""
        if instr == PING:
            return b""
        if instr == READ and len(params) == 2:
            addr, count = params
            if addr + count > N_REGS:
                return None
            return bytes(self.regs[s.sid][addr : addr + count])
        if instr == WRITE and len(params) >= 2:
            self._write(s, params[0], params[1:], now)
            return b""
        if instr == REG_WRITE and len(params) >= 2:
            self._registered[s.sid] = (params[0], params[1:])
            return b""
        if instr == ACTION:
            if s.sid in self._registered:
                addr, data = self._registered.pop(s.sid)
                self._write(s, addr, data, now)
            return None
        if instr == RESET:
            self.regs[s.sid] = self._power_on_regs(s)
            s.set_torque(False)
            return b""
        return None

    def _sync_write(self, params: bytes, now: float) -> None:
        if len(params) < 2:
            self.frames_bad += 1
            return
        addr, n = params[0], params[1]
        data = params[2:]
        if n == 0 or len(data) % (n + 1):
            self.frames_bad += 1
            return
        for i in range(0, len(data), n + 1):
            s = self.target(data[i], now)
            if s is not None:
                self._refresh(s)
                self._write(s, addr, data[i + 1 : i + 1 + n], now)

    def _write(self, s: SimServo, addr: int, data: bytes, now: float) -> None:
        if addr + len(data) > N_REGS:
            return
        r = self.regs[s.sid]
        r[addr : addr + len(data)] = data
        span = range(addr, addr + len(data))
        if REG_TORQUE_ENABLE in span:
            s.set_torque(r[REG_TORQUE_ENABLE] != 0)
        if REG_GOAL_POS in span or REG_GOAL_POS + 1 in span:
            goal = decode_signed(int.from_bytes(r[REG_GOAL_POS : REG_GOAL_POS + 2], "little"), 15)
            lo = int.from_bytes(r[REG_MIN_ANGLE : REG_MIN_ANGLE + 2], "little")
            hi = int.from_bytes(r[REG_MAX_ANGLE : REG_MAX_ANGLE + 2], "little")
            goal = min(hi, max(lo, goal)) if hi > lo else goal
            speed = decode_signed(int.from_bytes(r[REG_GOAL_SPEED : REG_GOAL_SPEED + 2], "little"), 15)
            ms = int.from_bytes(r[REG_GOAL_TIME : REG_GOAL_TIME + 2], "little")
            if ms:
                s.command_move(steps_to_deg(goal), ms, now)
            elif speed or r[REG_PHASE] & PHASE_SPEED0_MAX:
                s.command_speed_move(steps_to_deg(goal), abs(speed) * DEG_PER_STEP, now)
            else:
                s.stop()  # speed 0 with phase bit 3 clear: the shaft stays where it is
            r[REG_TORQUE_ENABLE] = 1

    def _refresh(self, s: SimServo) -> None:
        """Bring the read-only registers up to date with the shaft."""
        if s.reset_count != self._seen_resets.get(s.sid, 0):
            self._seen_resets[s.sid] = s.reset_count
            self.regs[s.sid] = self._power_on_regs(s)
        r = self.regs[s.sid]
        pos = encode_signed(deg_to_steps(s.angle), 15)
        r[REG_PRESENT_POS : REG_PRESENT_POS + 2] = pos.to_bytes(2, "little")
        speed = 0 if not s.moving else int(s.max_speed_dps / DEG_PER_STEP)
        if s.moving and s.goal < s.angle:
            speed = -speed
        r[REG_PRESENT_SPEED : REG_PRESENT_SPEED + 2] = encode_signed(speed, 15).to_bytes(2, "little")
        load = int(round(s.load * 1000))
        r[REG_PRESENT_LOAD : REG_PRESENT_LOAD + 2] = encode_signed(load, 10).to_bytes(2, "little")
        r[REG_MOVING] = 1 if s.moving else 0
        r[REG_TORQUE_ENABLE] = 1 if s.torque else 0
        r[REG_STATUS] = self._error(s)
        current = int(abs(s.load) * 500)
        r[REG_CURRENT : REG_CURRENT + 2] = current.to_bytes(2, "little")

    def _error(self, s: SimServo) -> int:
        jammed = ERR_OVERLOAD if s.stalled and s.fault is Fault.STALL else 0
        return jammed | self.status_bits.get(s.sid, 0)
