"""The Transport base's framing and timeouts, the same cases on every link backend (pty, TCP)."""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from miura.transport import TransportError, open_transport
from miura.transport.base import Transport

from peers import PtyPeer, TcpPeer


def echo_split(line: bytes) -> bytes:
    # Answers in awkward pieces: a blank line, \r\n endings, two lines in one write.
    if line == b"twice":
        return b"one\r\n\r\n   \ntwo\n"
    if line == b"silent":
        return b""
    return line + b"\n"


@pytest.fixture(params=["tcp", "pty"])
def link(request: pytest.FixtureRequest) -> Iterator[Transport]:
    peer = TcpPeer(echo_split) if request.param == "tcp" else PtyPeer(echo_split)
    t = open_transport(peer.url)
    yield t
    t.close()
    peer.close()


def test_line_round_trip(link: Transport) -> None:
    link.send_line('{"cmd":"hello"}')
    assert link.recv_line(2.0) == '{"cmd":"hello"}'


def test_crlf_and_empty_lines_are_framed_away(link: Transport) -> None:
    link.send_line("twice")
    assert link.recv_line(2.0) == "one"
    assert link.recv_line(2.0) == "two"


def test_timeout_returns_none_in_time(link: Transport) -> None:
    link.send_line("silent")
    t0 = time.monotonic()
    assert link.recv_line(0.15) is None
    assert 0.1 <= time.monotonic() - t0 < 1.0


def test_newline_inside_a_line_is_refused(link: Transport) -> None:
    with pytest.raises(ValueError):
        link.send_line("a\nb")


def test_closed_transport_raises(link: Transport) -> None:
    link.close()
    with pytest.raises(TransportError):
        link.send_line("x")


def test_unopenable_url_is_a_transport_error() -> None:
    with pytest.raises(TransportError):
        open_transport("/dev/does-not-exist-miura")


def test_can_spec_needs_interface_and_channel() -> None:
    with pytest.raises(TransportError):
        open_transport("can:slcan")


def test_sim_spec_opens_the_in_process_controller() -> None:
    with open_transport("sim:continuum") as t:
        assert t.simulated_time
        t.send_line('{"id":1,"cmd":"hello"}')
        line = t.recv_line(1.0)
        assert line is not None and '"segments":1' in line
