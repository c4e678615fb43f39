"""A capture of every byte on a simulated servo bus, in a plain text format that lines up with
what a logic analyser or a USB adapter records on a real bus.

One line per burst of bytes, as it crossed the wire in one direction:

    <seconds> <dir> <hex bytes> |<printable text>|

seconds: since the simulation started, 6 decimals; dir: `tx` (controller to servos) or `rx`
(servos to controller); hex: two digits per byte, space separated; the text between bars is
the same bytes with anything outside printable ASCII as `.` (ZP frames read as they are).
Lines starting with `#` are comments (the first names the bus).
"""

from __future__ import annotations

from pathlib import Path
from typing import TextIO


def format_line(t: float, direction: str, data: bytes) -> str:
    text = "".join(chr(b) if 0x20 <= b < 0x7F else "." for b in data)
    return f"{t:.6f} {direction} {data.hex(' ')} |{text}|\n"


def parse_line(line: str) -> tuple[float, str, bytes] | None:
    """The (seconds, direction, bytes) of one line; None for a comment or a blank line."""
    if not line.strip() or line.startswith("#"):
        return None
    head, _, _ = line.partition(" |")
    t, direction, *hexes = head.split()
    if direction not in ("tx", "rx"):
        raise ValueError(f"bus log: direction {direction!r} is neither tx nor rx")
    return float(t), direction, bytes.fromhex("".join(hexes))


class BusLog:
    """Appends each burst to a text file as it happens (flushed, so a crash keeps what was seen)."""

    def __init__(self, path: str | Path, bus: str) -> None:
        self._f: TextIO = open(path, "w", encoding="ascii")
        self._f.write(f"# miura servo bus log: {bus}; seconds dir hex |text| (miura.sim.bus_log)\n")

    def record(self, t: float, direction: str, data: bytes) -> None:
        if data:
            self._f.write(format_line(t, direction, data))
            self._f.flush()

    def close(self) -> None:
        self._f.close()
