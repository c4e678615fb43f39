"""The fault channel: how a test injects the servo simulator's faults into a running `miura sim`
(any target: lockstep, native real time, QEMU) through a TCP port of its own, beside the
controller's link, which it never touches.

One JSON object a line each way, one reply per request:

| request | effect |
|---|---|
| `{"fault": "no_reply", "servo": 3}` | servo 3 ignores every frame (also `garbled`, `stall`, `reset`) |
| `{"fault": "none", "servo": 3}` | servo 3 is healthy again (a reset ends by itself) |
| `{"fault": "junk", "bytes": 16}` | 16 random bytes reach the controller on the servo bus |
| `{"fault": "link_loss", "ms": 500}` | the servo bus wire is cut for 500 ms (0 mends it) |
| `{"fault": "state"}` | no change: reports what is injected |

Every reply is `{"ok": true, "now_ms": T, "servos": {"3": "no_reply", ...}, "cut_ms": M}` (the
simulation's clock, each servo's fault, the milliseconds of cut left), or `{"ok": false,
"msg": "..."}` for a request it refuses, which changes nothing. The loss of the command link
itself needs no channel: the host falls silent (hil_tests/test_faults.py).

A target that runs a `World` attaches it with `FaultChannel(world, lock)`, where `lock` is the
lock its bus thread holds while the world changes (RealtimeSim.lock, LinkServer.lock).
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
import select
import socket
import threading
from typing import Any

from miura.sim.servo import Fault
from miura.sim.world import World

JUNK_MAX = 4096
CUT_MAX_MS = 600_000
LINE_MAX = 1024


class FaultError(ValueError):
    """A request the channel refuses (the world is unchanged)."""


def _int(msg: dict[str, Any], key: str, lo: int, hi: int) -> int:
    v = msg.get(key)
    if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
        raise FaultError(f"{key} must be an integer {lo}..{hi}")
    return v


def state(world: World) -> dict[str, Any]:
    bus = world.bus
    return {"ok": True, "now_ms": int(round(world.now * 1000)),
            "servos": {str(sid): s.fault.value for sid, s in sorted(bus.servos.items())},
            "cut_ms": max(0, int(round((bus.cut_until - world.now) * 1000)))}


def apply(world: World, msg: object) -> dict[str, Any]:
    """Applies one request to the world; the reply. FaultError when refused."""
    if not isinstance(msg, dict):
        raise FaultError("expected a JSON object")
    kind = msg.get("fault")
    allowed = {"fault"}
    if kind == "junk":
        allowed.add("bytes")
        n = _int(msg, "bytes", 1, JUNK_MAX)
    elif kind == "link_loss":
        allowed.add("ms")
        ms = _int(msg, "ms", 0, CUT_MAX_MS)
    elif kind != "state":
        try:
            fault = Fault(kind)
        except ValueError:
            known = ", ".join([f.value for f in Fault] + ["junk", "link_loss", "state"])
            raise FaultError(f"fault must be one of {known}") from None
        allowed.add("servo")
        sid = _int(msg, "servo", 0, 254)
        if sid not in world.bus.servos:
            raise FaultError(f"no servo {sid} on this bus; there are {sorted(world.bus.servos)}")
    extra = set(msg) - allowed
    if extra:
        raise FaultError(f"unexpected keys {sorted(extra)}")
    if kind == "junk":
        world.bus.inject_junk(n, world.now)
    elif kind == "link_loss":
        world.bus.cut(ms / 1000.0, world.now)
    elif kind != "state":
        world.inject(sid, fault)
    return state(world)


class FaultChannel:
    """Serves the channel on 127.0.0.1:PORT (0 = any free port) for one world, in a thread."""

    def __init__(self, world: World, lock: threading.Lock, port: int = 0) -> None:
        self.world = world
        self.lock = lock
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._listener.bind(("127.0.0.1", port))
        self._listener.listen(4)
        self.url = f"socket://127.0.0.1:{self._listener.getsockname()[1]}"
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="miura-sim-faults", daemon=True)

    def start(self) -> str:
        self._thread.start()
        return self.url

    def handle_line(self, line: bytes) -> bytes:
        try:
            msg = json.loads(line)
            with self.lock:
                reply = apply(self.world, msg)
        except (ValueError, RecursionError) as exc:  # FaultError and bad JSON alike
            reply = {"ok": False, "msg": str(exc) if isinstance(exc, FaultError) else "expected one JSON object"}
        return json.dumps(reply, separators=(",", ":")).encode() + b"\n"

    def _serve(self) -> None:
        conns: dict[socket.socket, bytearray] = {}
        while not self._stop.is_set():
            ready, _, _ = select.select([self._listener, *conns], [], [], 0.1)
            for r in ready:
                if r is self._listener:
                    try:
                        c, _ = self._listener.accept()
                    except OSError:
                        return
                    conns[c] = bytearray()
                    continue
                try:
                    data = r.recv(4096)
                except OSError:
                    data = b""
                if not data:
                    del conns[r]
                    r.close()
                    continue
                buf = conns[r]
                buf += data
                while (i := buf.find(b"\n")) >= 0:
                    line = bytes(buf[:i])
                    del buf[: i + 1]
                    if line.strip():
                        try:
                            r.sendall(self.handle_line(line))
                        except OSError:
                            break
                if len(buf) > LINE_MAX:
                    buf.clear()
                    try:
                        r.sendall(b'{"ok":false,"msg":"line too long"}\n')
                    except OSError:
                        pass
        for c in conns:
            c.close()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2)
        self._listener.close()


class Faults(ABC):
    """A test's handle on the faults of one simulated rig: `request` is the channel's request."""

    @abstractmethod
    def request(self, **msg: Any) -> dict[str, Any]:
        """One request of the table above; its reply. FaultError when refused."""

    def inject(self, sid: int, fault: Fault | str) -> dict[str, Any]:
        return self.request(fault=Fault(fault).value, servo=sid)

    def junk(self, n: int) -> dict[str, Any]:
        return self.request(fault="junk", bytes=n)

    def link_loss(self, ms: int) -> dict[str, Any]:
        return self.request(fault="link_loss", ms=ms)

    def heal(self) -> dict[str, Any]:
        """Every servo healthy, the wire whole."""
        st = self.request(fault="state")
        for sid, f in st["servos"].items():
            if f != Fault.NONE.value:
                self.inject(int(sid), Fault.NONE)
        return self.link_loss(0)

    def close(self) -> None:
        pass


class LocalFaults(Faults):
    """The same requests on a world in this process (lockstep), through the same `apply`."""

    def __init__(self, world: World) -> None:
        self.world = world

    def request(self, **msg: Any) -> dict[str, Any]:
        return apply(self.world, msg)


class FaultClient(Faults):
    """The test's end of a fault channel (`socket://HOST:PORT`)."""

    def __init__(self, url: str, timeout: float = 5.0) -> None:
        host, _, port = url.removeprefix("socket://").rpartition(":")
        if not host or not port.isdigit():
            raise ValueError(f"a fault channel is socket://HOST:PORT, not {url!r}")
        self._sock = socket.create_connection((host, int(port)), timeout=timeout)
        self._buf = bytearray()

    def request(self, **msg: Any) -> dict[str, Any]:
        self._sock.sendall(json.dumps(msg).encode() + b"\n")
        while (i := self._buf.find(b"\n")) < 0:
            data = self._sock.recv(4096)
            if not data:
                raise ConnectionError("the fault channel closed")
            self._buf += data
        reply: dict[str, Any] = json.loads(bytes(self._buf[:i]))
        del self._buf[: i + 1]
        if not reply.get("ok"):
            raise FaultError(str(reply.get("msg")))
        return reply

    def close(self) -> None:
        self._sock.close()
