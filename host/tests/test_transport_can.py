"""The CAN backend over python-can's virtual bus, against a peer that answers in the CAN mapping:
requests become frames, multi-frame replies are reassembled, ids are restored, events pass."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import can
import pytest

from miura.client import Client, ControllerError
from miura.protocol import can_codec as cc
from miura.protocol import generated as G
from miura.transport.can_backend import CanTransport

NODE = 3
CHANNEL = "miura-test-can"


def reply(cmd: str, values: dict[str, object]) -> list[tuple[int, bytes]]:
    body = bytes([0]) + cc.encode_fields(G.COMMANDS[cmd]["reply"], values)
    return cc.frames_of(cc.reply_type(cmd), NODE, body)


class Peer:
    """A controller node on the virtual bus: answers hello and ik; refuses move as unreachable."""

    def __init__(self) -> None:
        self.bus = can.Bus(interface="virtual", channel=CHANNEL)
        self.requests: list[tuple[int, bytes]] = []
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _send(self, frames: list[tuple[int, bytes]]) -> None:
        for cid, data in frames:
            self.bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))

    def _run(self) -> None:
        by_type = {c["can"]: name for name, c in G.COMMANDS.items()}
        while not self._stop.is_set():
            m = self.bus.recv(0.05)
            if m is None:
                continue
            t, node = cc.split_id(m.arbitration_id)
            if node != NODE or t not in by_type:
                continue
            self.requests.append((m.arbitration_id, bytes(m.data)))
            cmd = by_type[t]
            if cmd == "hello":
                self._send(reply("hello", {"proto": G.PROTO_MAJOR, "minor": 0, "segments": 1, "max_line": 256, "kind": "continuum"}))
            elif cmd == "ik":
                evt = G.EVENTS["grasp"]
                self._send(cc.frames_of(evt["can"], NODE, cc.encode_fields(evt["fields"], {"phase": "acquire"})))
                self._send(reply("ik", {"beta": [61.25, 72.5]}))
            elif cmd == "move":
                self._send(cc.frames_of(cc.reply_type("move"), NODE, bytes([G.ERRORS["unreachable"], 0])))

    def close(self) -> None:
        self._stop.set()
        self._t.join(timeout=2)
        self.bus.shutdown()


@pytest.fixture
def client() -> Iterator[tuple[Client, Peer]]:
    peer = Peer()
    t = CanTransport("virtual", CHANNEL, node=NODE)
    c = Client(t, timeout=1.0)
    yield c, peer
    t.close()
    peer.close()


def test_hello_over_can(client: tuple[Client, Peer]) -> None:
    c, peer = client
    h = c.connect()
    assert h.proto == G.PROTO_MAJOR and h.segments == 1
    cid, data = peer.requests[0]
    assert cid == cc.can_id(G.COMMANDS["hello"]["can"], NODE) and data == b""


def test_request_frame_and_reply_values(client: tuple[Client, Peer]) -> None:
    c, peer = client
    phases: list[str] = []
    c.on_event("grasp", lambda e: phases.append(str(e["phase"])))
    b1, b2 = c.ik(0, 10.0, 120.0)
    assert (b1, b2) == pytest.approx((61.25, 72.5), abs=1e-3)
    assert peer.requests[-1] == cc.encode_request(NODE, "ik", {"seg": 0, "x": 10.0, "y": 120.0})
    assert phases == ["acquire"]


def test_error_reply_over_can(client: tuple[Client, Peer]) -> None:
    c, _ = client
    with pytest.raises(ControllerError) as e:
        c.move(0, 500.0, 10.0)
    assert e.value.code == "unreachable"


def test_what_can_does_not_carry_is_refused_locally(client: tuple[Client, Peer]) -> None:
    c, peer = client
    with pytest.raises(ControllerError) as e:
        c.request("teleport")
    assert e.value.code == "bad_arg" and not peer.requests
