"""Servo simulators, byte for byte: ZP ASCII frames and Feetech STS packets."""

from __future__ import annotations

import pytest

from miura.sim import sts, zp
from miura.sim.servo import Fault, SimServo


def zp_bus(*ids: int) -> zp.ZpBus:
    """Servos as the command sheet describes them, without the logged firmware's quirks."""
    bus = zp.ZpBus([SimServo(sid=i) for i in ids], latency_s=0.003)
    for i in ids:
        bus.quirks[i] = zp.ZpQuirks(dead_after_move_s=0.0, crlf=False, version="PV1.10")
    return bus


def run(bus: zp.ZpBus | sts.StsBus, t_end: float, dt: float = 0.001) -> None:
    t = bus.now
    while t < t_end:
        t += dt
        bus.step(t)


def test_zp_read_position_reply_is_exact_and_late() -> None:
    bus = zp_bus(0)
    bus.feed(b"#000PRAD!", 0.0)
    assert bus.take(0.002) == b""  # the servo needs its reply latency
    assert bus.take(0.010) == b"#000P1500!"


def test_zp_move_time_and_final_pulse() -> None:
    bus = zp_bus(0)
    bus.feed(b"#000P2000T1000!", 0.0)
    run(bus, 0.5)
    mid = bus.servos[0].angle
    assert 25.0 < mid < 42.0  # halfway of 67.5 deg, the move is linear in time
    run(bus, 1.1)
    bus.feed(b"#000PRAD!", 1.1)
    assert bus.take(1.2) == b"#000P2000!"


def test_zp_multi_servo_frame_starts_all() -> None:
    bus = zp_bus(0, 1, 2)
    bus.feed(b"{#000P1600T0100!#001P1400T0100!#002P2500T0100!}", 0.0)
    run(bus, 1.0)
    angles = [round(bus.servos[i].angle, 2) for i in range(3)]
    assert angles == [13.5, -13.5, 135.0]


def test_zp_queries_answer_and_commands_do_not() -> None:
    bus = zp_bus(7)
    bus.feed(b"#007PVER!#007PULK!#007PID!#007PMOD!", 0.0)
    assert bus.take(1.0) == b"#007PV1.10!#007P!#007PMOD1!"
    assert not bus.servos[7].torque
    bus.feed(b"#007PULR!", 1.0)
    assert bus.servos[7].torque and bus.take(2.0) == b""


def test_zp_ignores_other_ids_broadcast_and_junk() -> None:
    bus = zp_bus(1, 2)
    bus.feed(b"#003PRAD!", 0.0)
    bus.feed(b"xx#001PR", 0.0)  # a frame cut in two arrives in two pieces
    bus.feed(b"AD!", 0.0)
    bus.feed(b"#255P1000T0000!", 0.0)  # broadcast: everybody moves, nobody answers
    run(bus, 1.0)
    assert bus.take(2.0) == b"#001P1500!"
    assert bus.servos[1].angle == bus.servos[2].angle == pytest.approx(-67.5)
    assert bus.frames_bad >= 1


def test_zp_stop_pause_continue() -> None:
    bus = zp_bus(0)
    bus.feed(b"#000P2500T1000!", 0.0)
    run(bus, 0.2)
    bus.feed(b"#000PDPT!", 0.2)
    paused = bus.servos[0].angle
    run(bus, 0.6)
    assert bus.servos[0].angle == pytest.approx(paused)
    bus.feed(b"#000PDCT!", 0.6)
    run(bus, 0.8)
    bus.feed(b"#000PDST!", 0.8)
    held = bus.servos[0].angle
    run(bus, 2.0)
    assert paused < held < 135.0 and bus.servos[0].angle == pytest.approx(held)


def test_zp_faults() -> None:
    bus = zp_bus(0, 1, 2)
    bus.servos[0].inject(Fault.NO_REPLY, 0.0)
    bus.servos[1].inject(Fault.GARBLED, 0.0)
    bus.feed(b"#000PRAD!#001PRAD!", 0.0)
    got = bus.take(1.0)
    assert got and got != b"#001P1500!"
    bus.servos[2].inject(Fault.STALL, 0.0)
    bus.feed(b"#002P2500T0100!", 0.0)
    run(bus, 1.0)
    assert bus.servos[2].angle == 0.0 and bus.servos[2].stalled


def test_zp_reset_is_silent_then_limp() -> None:
    bus = zp_bus(0)
    bus.feed(b"#000P1800T0000!", 0.0)
    run(bus, 0.5)
    bus.servos[0].inject(Fault.RESET, 0.5)
    bus.feed(b"#000PRAD!", 0.51)
    assert bus.take(0.6) == b""
    bus.feed(b"#000PRAD!", 0.9)
    assert bus.take(1.0).startswith(b"#000P")
    assert not bus.servos[0].torque


def sts_bus(*ids: int) -> sts.StsBus:
    """Servos whose phase register makes goal speed 0 the maximum (these frames write none)."""
    return sts.StsBus([SimServo(sid=i) for i in ids], latency_s=0.001, phase=sts.PHASE_SPEED0_MAX)


def test_sts_checksum_and_packet() -> None:
    # Ping of id 1: FF FF 01 02 01 FB (the datasheet's example).
    assert sts.packet(1, sts.PING) == bytes.fromhex("ffff010201fb")


def test_sts_sign_bits() -> None:
    assert sts.encode_signed(-5, 15) == 0x8005
    assert sts.decode_signed(0x8005, 15) == -5
    assert sts.encode_signed(-300, 10) == 0x400 | 300
    assert sts.decode_signed(0x400 | 300, 10) == -300


def test_sts_write_goal_then_read_position_speed_load() -> None:
    bus = sts_bus(3)
    goal = 2048 + 512  # +45 deg
    bus.feed(sts.packet(3, sts.WRITE, bytes([sts.REG_GOAL_POS]) + goal.to_bytes(2, "little")), 0.0)
    assert bus.take(0.01) == sts.packet(3, 0)  # the write's status packet, no error
    run(bus, 1.0)
    bus.feed(sts.packet(3, sts.READ, bytes([sts.REG_PRESENT_POS, 6])), 1.0)
    reply = bus.take(1.01)
    assert reply[:5] == bytes([0xFF, 0xFF, 3, 8, 0])
    assert int.from_bytes(reply[5:7], "little") == goal
    assert reply[-1] == sts.checksum(reply[2:-1])


def test_sts_sync_write_moves_all_without_reply() -> None:
    bus = sts_bus(1, 2)
    params = bytes([sts.REG_GOAL_POS, 2, 1]) + (1024).to_bytes(2, "little") + bytes([2]) + (3072).to_bytes(2, "little")
    bus.feed(sts.packet(sts.BROADCAST, sts.SYNC_WRITE, params), 0.0)
    run(bus, 2.0)
    assert bus.take(3.0) == b""
    assert bus.servos[1].angle == pytest.approx(-90.0) and bus.servos[2].angle == pytest.approx(90.0)


def test_sts_bad_checksum_ignored_and_stall_reports_overload() -> None:
    bus = sts_bus(1)
    bad = bytearray(sts.packet(1, sts.PING))
    bad[-1] ^= 0xFF
    bus.feed(bytes(bad), 0.0)
    assert bus.take(1.0) == b"" and bus.frames_bad >= 1
    bus.servos[1].inject(Fault.STALL, 0.0)
    bus.feed(sts.packet(1, sts.WRITE, bytes([sts.REG_GOAL_POS]) + (3000).to_bytes(2, "little")), 0.0)
    run(bus, 0.5)
    bus.feed(sts.packet(1, sts.READ, bytes([sts.REG_PRESENT_LOAD, 2])), 0.5)
    reply = bus.take(1.0)[-8:]  # after the write's status packet: FF FF 01 04 ERR LOAD_L LOAD_H CHK
    err, load = reply[4], sts.decode_signed(int.from_bytes(reply[5:7], "little"), 10)
    assert err & sts.ERR_OVERLOAD and load == 1000


def test_sts_torque_off_register() -> None:
    bus = sts_bus(4)
    bus.feed(sts.packet(4, sts.WRITE, bytes([sts.REG_TORQUE_ENABLE, 0])), 0.0)
    assert not bus.servos[4].torque
    bus.feed(sts.packet(4, sts.READ, bytes([sts.REG_TORQUE_ENABLE, 1])), 0.0)
    assert bus.take(1.0)[-2] == 0
