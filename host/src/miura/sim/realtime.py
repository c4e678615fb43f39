"""Real time: the native miura_sil program as the controller, this process as its servo bus.

The program's command link is a pty (or a TCP port) that any client opens with pyserial; its
servo bus is a TCP connection to the bus server here, which runs the simulated servos and the
plant on the wall clock. Replies leave when they are due (latency plus wire time), checked every
millisecond or sooner.
"""

from __future__ import annotations

import select
import socket
import subprocess
import threading
import time
from pathlib import Path

from miura.sim.native import locate
from miura.sim.world import World, WorldConfig

START_TIMEOUT_S = 10.0


class SimStartError(RuntimeError):
    pass


class RealtimeSim:
    def __init__(self, cfg: WorldConfig | None = None, link: str = "pty", program: Path | None = None,
                 can: str | None = None, storage: Path | None = None) -> None:
        self.cfg = cfg or WorldConfig()
        self.storage = storage  # the board's EEPROM image, kept across runs (written on exit)
        self.can = can  # None, "pty" or "tcp[:PORT]": the controller's CAN port behind an slcan adapter
        self.can_url = ""
        self.world = World(self.cfg)
        self.link = link
        self.program = program
        self.port_url = ""
        self.proc: subprocess.Popen[bytes] | None = None
        self._bus: socket.socket | None = None
        self._t0 = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.lock = threading.Lock()  # held while the world changes; take it to inspect or inject

    @property
    def now(self) -> float:
        return time.monotonic() - self._t0

    def start(self) -> str:
        """Start the program and connect its bus; returns the link's pyserial URL."""
        program = self.program or locate("program")
        server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        server.settimeout(START_TIMEOUT_S)
        port = server.getsockname()[1]
        link = {"pty": "pty", "tcp": "tcp:0"}.get(self.link, self.link)
        if link != "pty" and not link.startswith("tcp:"):
            raise SimStartError(f"link must be pty or tcp[:PORT], not {self.link!r}")
        cmd = [str(program), "--rig", self.cfg.rig, "--bus", self.cfg.servo, "--link", link,
               "--servo-bus", f"127.0.0.1:{port}"]
        if self.storage is not None:
            cmd += ["--storage", str(self.storage)]
        if self.can:
            cmd += ["--can", {"pty": "pty", "tcp": "tcp:0"}.get(self.can, self.can)]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            self._bus, _ = server.accept()
        except socket.timeout:
            self.stop()
            err = self.proc.stderr.read().decode() if self.proc and self.proc.stderr else ""
            raise SimStartError(f"{program} did not connect to the servo bus: {err.strip()}") from None
        finally:
            server.close()
        self._bus.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._bus.setblocking(False)
        assert self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], START_TIMEOUT_S)
        first = self.proc.stdout.readline().decode().strip() if ready else ""
        if not first.startswith("port: "):
            self.stop()
            raise SimStartError(f"{program} printed {first!r} instead of its port")
        self.port_url = first[len("port: "):]
        if self.can:
            # Printed together with the first line (one flush): already in the pipe's buffer,
            # where select() cannot see it; EOF if the program died.
            second = self.proc.stdout.readline().decode().strip()
            if not second.startswith("can: "):
                self.stop()
                raise SimStartError(f"{program} printed {second!r} instead of its CAN port")
            self.can_url = second[len("can: "):]
        self._t0 = time.monotonic()
        return self.port_url

    def serve(self) -> None:
        """Run the bus until stop() (or the program exits)."""
        assert self._bus is not None
        bus = self._bus
        while not self._stop.is_set():
            with self.lock:
                due = self.world.bus.next_due()
            wait = 0.001 if due is None else min(0.001, max(0.0, due - self.now))
            ready, _, _ = select.select([bus], [], [], wait)
            with self.lock:
                now = self.now
                if ready:
                    try:
                        data: bytes | None = bus.recv(4096)
                    except BlockingIOError:
                        data = None
                    except OSError:
                        return
                    if data == b"":
                        return  # the program closed the bus: it has exited
                    if data:
                        self.world.bus_feed(data, now)
                out = self.world.bus_take(now)
            if out:
                try:
                    bus.sendall(out)
                except OSError:
                    return
            if self.proc is not None and self.proc.poll() is not None:
                return

    def start_background(self) -> str:
        url = self.start()
        self._thread = threading.Thread(target=self.serve, name="miura-sim-bus", daemon=True)
        self._thread.start()
        return url

    def stop(self) -> None:
        self._stop.set()
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2)
        if self._bus is not None:
            self._bus.close()
            self._bus = None
        for f in (self.proc.stdout, self.proc.stderr) if self.proc else ():
            if f is not None:
                f.close()
        self.world.close()

    def __enter__(self) -> RealtimeSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
