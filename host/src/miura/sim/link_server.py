"""Lockstep behind a real link: the in-process simulation served on a pty or a TCP port.

Simulated time belongs to the client. While the server waits for the client it stands still;
each request line is handed to the controller and time runs (in steps, as fast as the machine
allows) until that request has its reply, at most REPLY_LIMIT_S of simulated time. To let time
pass otherwise (a motion to finish, a watchdog to expire) the client sends the out-of-band line

    {"sim": "advance", "ms": N}

which never reaches the controller and is answered {"sim": "advanced", "now_ms": T} once N
simulated milliseconds have passed. The same requests give the same replies on every run.
"""

from __future__ import annotations

import json
import os
import select
import socket
import threading
import tty

from miura.sim.lockstep import LockstepSim
from miura.sim.world import WorldConfig

REPLY_LIMIT_S = 2.0
ADVANCE_MAX_MS = 600_000


class LinkServer:
    def __init__(self, cfg: WorldConfig | None = None, link: str = "pty") -> None:
        self.sim = LockstepSim(cfg)
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._pending = bytearray()
        self._listener: socket.socket | None = None
        self._conn: socket.socket | None = None
        self._master: int | None = None
        self._slave: int | None = None
        if link == "pty":
            self._master, self._slave = os.openpty()
            tty.setraw(self._slave)
            os.set_blocking(self._master, False)  # a full pty with no reader drops, never blocks
            self.url = os.ttyname(self._slave)
        else:
            port = int(link.partition(":")[2] or 0)
            self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._listener.bind(("127.0.0.1", port))
            self._listener.listen(1)
            self.url = f"socket://127.0.0.1:{self._listener.getsockname()[1]}"

    def _send(self, data: bytes) -> None:
        try:
            if self._master is not None:
                os.write(self._master, data)
            elif self._conn is not None:
                self._conn.sendall(data)
        except OSError:
            pass  # nobody listens: the bytes are lost, as on a UART

    def _handle_line(self, line: bytes) -> bytes:
        text = line.strip()
        if text.startswith(b'{"sim"') or text.startswith(b'{ "sim"'):
            try:
                msg = json.loads(text)
                ms = int(msg.get("ms", 0))
                if msg.get("sim") != "advance" or not 0 <= ms <= ADVANCE_MAX_MS:
                    raise ValueError
            except (ValueError, TypeError, AttributeError):
                return b'{"sim":"error","msg":"expected {\\"sim\\":\\"advance\\",\\"ms\\":0..600000}"}\n'
            self.sim.advance(ms / 1000.0)
            said = self.sim.read_link()
            return said + b'{"sim":"advanced","now_ms":%d}\n' % int(self.sim.now * 1000)
        self.sim.feed_link(line)
        if not text:
            return b""
        out = bytearray()
        steps = int(REPLY_LIMIT_S * 1e6 / self.sim.step_us)
        for _ in range(steps):
            self.sim.step()
            out += self.sim.read_link()
            if any(b'"evt"' not in ln for ln in out.split(b"\n")[:-1]):
                break
        return bytes(out)

    def _feed(self, data: bytes) -> None:
        self._pending += data
        while True:
            i = self._pending.find(b"\n")
            if i < 0:
                if len(self._pending) > 65536:  # a never-ending line: let the controller discard it
                    self.sim.feed_link(bytes(self._pending))
                    self._pending.clear()
                return
            line = bytes(self._pending[: i + 1])
            del self._pending[: i + 1]
            with self.lock:
                reply = self._handle_line(line)
            if reply:
                self._send(reply)

    def serve(self) -> None:
        while not self._stop.is_set():
            fds: list[int | socket.socket] = []
            if self._master is not None:
                fds.append(self._master)
            elif self._conn is not None:
                fds.append(self._conn)
            elif self._listener is not None:
                fds.append(self._listener)
            ready, _, _ = select.select(fds, [], [], 0.1)
            if not ready:
                continue
            r = ready[0]
            if r is self._listener:
                self._conn, _ = self._listener.accept()
                self._conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                continue
            try:
                data = os.read(r, 4096) if isinstance(r, int) else r.recv(4096)
            except OSError:
                data = b""
            if not data:
                if self._conn is not None:
                    self._conn.close()
                    self._conn = None
                continue
            self._feed(data)

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self.stop()
        for fd in (self._master, self._slave):
            if fd is not None:
                os.close(fd)
        self._master = self._slave = None
        for s in (self._conn, self._listener):
            if s is not None:
                s.close()
        self.sim.close()
