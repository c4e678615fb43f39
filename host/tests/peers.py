"""Scripted link peers for transport and client tests: a TCP server and a pty, each running a
handler that maps every received line to the bytes to answer (b"" = say nothing)."""

from __future__ import annotations

import os
import select
import socket
import threading
import tty
from typing import Callable

Handler = Callable[[bytes], bytes]


class _Peer:
    url: str

    def __init__(self, handler: Handler) -> None:
        self.handler = handler
        self.received: list[bytes] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _serve_lines(self, read: Callable[[], bytes], write: Callable[[bytes], None], ready: Callable[[], bool]) -> None:
        buf = b""
        while not self._stop.is_set():
            if not ready():
                continue
            data = read()
            if not data:
                return
            buf += data
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                self.received.append(line)
                out = self.handler(line)
                if out:
                    write(out)

    def _run(self) -> None:
        raise NotImplementedError

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)


class TcpPeer(_Peer):
    def __init__(self, handler: Handler) -> None:
        super().__init__(handler)
        self._srv = socket.socket()
        self._srv.bind(("127.0.0.1", 0))
        self._srv.listen(1)
        self.url = f"socket://127.0.0.1:{self._srv.getsockname()[1]}"
        self._thread.start()

    def _run(self) -> None:
        self._srv.settimeout(5)
        try:
            conn, _ = self._srv.accept()
        except OSError:
            return
        with conn:
            self._serve_lines(
                lambda: conn.recv(4096),
                conn.sendall,
                lambda: bool(select.select([conn], [], [], 0.05)[0]),
            )

    def close(self) -> None:
        super().close()
        self._srv.close()


class PtyPeer(_Peer):
    def __init__(self, handler: Handler) -> None:
        super().__init__(handler)
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.url = os.ttyname(self._slave)
        self._thread.start()

    def _run(self) -> None:
        m = self._master
        self._serve_lines(
            lambda: os.read(m, 4096),
            lambda b: None if os.write(m, b) else None,
            lambda: bool(select.select([m], [], [], 0.05)[0]),
        )

    def close(self) -> None:
        super().close()
        os.close(self._master)
        os.close(self._slave)
