"""`miura sim --bus-log FILE`: every byte on the simulated servo bus, timed and directed."""

from __future__ import annotations

import re
from pathlib import Path

from miura.sim.bus_log import format_line, parse_line
from miura.sim.lockstep import LockstepSim
from miura.sim.world import WorldConfig


def test_line_format_round_trips() -> None:
    line = format_line(1.5, "rx", b"#001P1500!\r\n")
    assert line == "1.500000 rx 23 30 30 31 50 31 35 30 30 21 0d 0a |#001P1500!..|\n"
    assert parse_line(line) == (1.5, "rx", b"#001P1500!\r\n")
    assert parse_line("# a comment\n") is None


def test_the_simulated_controller_bus_is_logged_both_ways(tmp_path: Path) -> None:
    log = tmp_path / "bus.log"
    with LockstepSim(WorldConfig(rig="gripper", servo="zp", bus_log=str(log))) as sim:
        sim.advance(0.2)
    lines = log.read_text().splitlines()
    assert lines[0].startswith("# miura servo bus log: zp")
    parsed = [p for p in (parse_line(x) for x in lines) if p is not None]
    tx = b"".join(d for _, way, d in parsed if way == "tx")
    rx = b"".join(d for _, way, d in parsed if way == "rx")
    # The controller's queries out, the servos' answers (with the logged firmware's CR LF) back.
    assert b"#001PMOD!" in tx and b"#001PRAD!" in tx
    assert re.search(rb"#001P\d{4}!\r\n", rx)
    times = [t for t, _, _ in parsed]
    assert times == sorted(times) and 0.0 < times[0] < times[-1] <= 0.45
