"""The Mega 2560 in the loop: the offline Mega image on an ATmega2560 simulated by simavr, this
process as its servo bus.

tools/avr_sim (a small C program on Debian's libsimavr) boots the board at its stk500v2
bootloader, with flash and EEPROM kept in a board file; UART0 is a pty (the link, the port that
avrdude and `miura flash` use), UART1 a TCP connection to the bus server here, which runs the
same simulated servos and plant as the other targets (RealtimeSim.serve). The 1200 baud touch on
the pty resets the board into its bootloader (a pty has no DTR). See tools/avr_sim/avr_sim.c.

simavr may run slower than the board would (a fraction of 16 MHz on a busy machine), so the
world here runs on the board's own simulated time, which the harness publishes in a clock file:
`now` (the servos and plant) and `clock` (for a client's deadlines and waits,
miura.transport.serial_backend.ClockedSerialTransport) stay in step with the firmware's millis().
"""

from __future__ import annotations

import mmap
import os
import re
import select
import signal
import socket
import struct
import subprocess
import tempfile
import time
from pathlib import Path

from miura.sim.native import repo_root
from miura.sim.realtime import START_TIMEOUT_S, RealtimeSim, SimStartError
from miura.sim.world import WorldConfig

BOOTLOADER = Path("/usr/share/arduino/hardware/arduino/avr/bootloaders/stk500v2/stk500boot_v2_mega2560.hex")
HARNESS = "miura_avr_sim"
# The bootloader waits for a programmer before it starts the application.
BOOT_TIMEOUT_S = 20.0
STATS = re.compile(r"avr_sim: (?P<why>[^:]+): peak_stack (?P<peak_stack>\d+) B, untouched_ram (?P<untouched_ram>\d+) "
                   r"of (?P<ram>\d+) B, static_ram (?P<static_ram>\d+) B, resets (?P<resets>\d+), bus_dir_errors (?P<bus_dir_errors>\d+), "
                   r"bus_rx_while_tx (?P<bus_rx_while_tx>\d+)")


def harness() -> Path:
    """tools/avr_sim's program, built (by its Makefile) when stale."""
    src = repo_root() / "tools" / "avr_sim"
    out = repo_root() / "build" / "avr_sim"
    r = subprocess.run(["make", "-s", "-C", str(src), f"OUT={out}"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SimStartError(f"cannot build {src} (apt: simavr libsimavr-dev): {(r.stdout + r.stderr).strip()}")
    return out / HARNESS


class AvrSim(RealtimeSim):
    """RealtimeSim with the simulated Mega 2560 in place of the miura_sil program. `image` is
    programmed into a board file that holds no application yet (as a factory would); a board
    file that holds one boots what is in it."""

    def __init__(self, cfg: WorldConfig | None = None, board_file: Path | None = None, image: Path | None = None) -> None:
        super().__init__(cfg, link="pty")
        self.board_file = board_file
        self.image = image
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self._log: Path | None = None
        self._last_log = ""
        self._clock: mmap.mmap | None = None
        self._clock_last = 0.0
        self._wall_at_stop: float | None = None

    @property
    def now(self) -> float:
        return self.clock()

    def clock(self) -> float:
        """Seconds of simulated time since the board started. Once the harness has gone, it runs
        on with the wall clock from there, so that a deadline on it still passes."""
        if self._clock is not None and (self.proc is None or self.proc.poll() is None):
            while True:  # the harness writes it whole (one aligned store); read it whole too
                a = struct.unpack_from("=q", self._clock, 0)[0]
                if struct.unpack_from("=q", self._clock, 0)[0] == a:
                    break
            self._clock_last = max(self._clock_last, a / 1e9)
            self._wall_at_stop = None
            return self._clock_last
        if self._wall_at_stop is None:
            self._wall_at_stop = time.monotonic()
        return self._clock_last + (time.monotonic() - self._wall_at_stop)

    def start(self) -> str:
        if not BOOTLOADER.is_file():
            raise SimStartError(f"{BOOTLOADER} is missing (apt: arduino-core-avr)")
        exe = harness()
        self._tmp = tempfile.TemporaryDirectory(prefix="miura-avr-")
        board = self.board_file or Path(self._tmp.name) / "board.bin"
        self._log = Path(self._tmp.name) / "avr_sim.log"
        clock_file = Path(self._tmp.name) / "clock"
        image = self.image
        if image is None:
            from miura.flash import avr
            from miura.flash.errors import FlashError

            try:
                image = avr.build().image
            except FlashError as exc:
                raise SimStartError(f"{exc}\n{exc.output}") from exc
        server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        server.settimeout(START_TIMEOUT_S)
        cmd = [str(exe), "--board-file", str(board), "--bootloader", str(BOOTLOADER), "--image", str(image),
               "--bus", f"127.0.0.1:{server.getsockname()[1]}", "--clock", str(clock_file)]
        with open(self._log, "wb") as log:
            self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=log)
        try:
            self._bus, _ = server.accept()
        except socket.timeout:
            self.stop()
            raise SimStartError(f"{exe} did not connect to the servo bus: {self.log_text()}") from None
        finally:
            server.close()
        self._bus.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._bus.setblocking(False)
        # The harness maps the file before it connects the bus.
        with open(clock_file, "rb") as f:
            self._clock = mmap.mmap(f.fileno(), 8, access=mmap.ACCESS_READ)
        first = self._line(START_TIMEOUT_S)
        if not first.startswith("port: "):
            self.stop()
            raise SimStartError(f"{exe} printed {first!r} instead of its port: {self.log_text()}")
        self.port_url = first[len("port: "):]
        # Nothing may be sent before the application runs: a byte keeps the bootloader waiting.
        second = self._line(BOOT_TIMEOUT_S)
        if second != "app: running":
            self.stop()
            raise SimStartError(f"the simulated Mega did not start its application ({second!r}): {self.log_text()}")
        self._t0 = time.monotonic()
        return self.port_url

    def _line(self, timeout: float) -> str:
        assert self.proc is not None and self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        return self.proc.stdout.readline().decode().strip() if ready else ""

    def log_text(self) -> str:
        """What the harness wrote to stderr (its reports, its statistics lines)."""
        try:
            return self._log.read_text().strip() if self._log else self._last_log
        except OSError:
            return self._last_log

    def stats(self, timeout: float = 2.0) -> dict[str, int]:
        """The board's statistics since its last reset: peak_stack, untouched_ram, static_ram and
        ram (bytes), resets, bus_dir_errors, bus_rx_while_tx (bytes from the servos that arrived
        while the transceiver was sending; held until it receives). From a running board (SIGUSR1) or, once
        stopped, its last line."""
        before = len(STATS.findall(self.log_text()))
        if self.proc is not None and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGUSR1)
            deadline = time.monotonic() + timeout
            while len(STATS.findall(self.log_text())) == before and time.monotonic() < deadline:
                time.sleep(0.02)
        found = list(STATS.finditer(self.log_text()))
        if not found:
            raise SimStartError("the simulated Mega reported no statistics")
        return {k: int(v) for k, v in found[-1].groupdict().items() if k != "why"}

    def stop(self) -> None:
        """SIGTERM: the harness writes the board file and its last statistics (kept for stats());
        then the temporary folder goes (its log, and the board file when none was given)."""
        self.clock()  # the last simulated time, from which the clock runs on with the wall
        super().stop()
        if self._clock is not None:
            self._clock.close()
            self._clock = None
        if self._tmp is not None:
            self._last_log = self.log_text()
            self._tmp.cleanup()
            self._tmp = None
            self._log = None

    close = stop
