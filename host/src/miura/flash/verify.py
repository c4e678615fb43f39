"""After an upload: wait for the board on its port, then ask it which build it runs."""

from __future__ import annotations

import sys
import time
from typing import Any

from tqdm import tqdm

from miura.client import Client, ClientError
from miura.constants import PROTO_MAJOR
from miura.flash.boards import Board
from miura.flash.errors import BoardGone, ProtoMismatch
from miura.transport import Transport, TransportError, open_transport

HELLO_TIMEOUT_S = 1.0
REOPEN_S = 0.2


def wait_hello(board: Board, port: str, deadline_s: float, progress: bool) -> dict[str, Any]:
    """The first `hello` reply from the board within deadline_s (BoardGone without one),
    ProtoMismatch when it speaks another protocol major. One connection stays open while it
    waits: opening a real Mega's port resets it through DTR."""
    t0 = time.monotonic()
    bar = tqdm(total=round(deadline_s), desc=f"waiting for {board.env} on {port}", unit="s", file=sys.stderr,
               leave=False, disable=not progress, bar_format="{desc}: {n_fmt}/{total_fmt} s")
    transport: Transport | None = None
    last = ""
    try:
        next_try = t0 + board.settle_s
        while True:
            now = time.monotonic()
            bar.n = min(round(now - t0), bar.total)
            bar.refresh()
            if now - t0 > deadline_s:
                raise BoardGone(f"{board.env} did not answer hello on {port} within {deadline_s:.0f} s"
                                + (f" ({last})" if last else ""))
            if transport is None:
                try:
                    transport = open_transport(port)
                except (TransportError, OSError) as exc:
                    last = str(exc)
                    time.sleep(REOPEN_S)
                    continue
            if now < next_try:
                time.sleep(min(0.1, next_try - now))
                continue
            try:
                reply = Client(transport, timeout=HELLO_TIMEOUT_S, retries=0).request("hello")
            except (ClientError, TransportError, OSError) as exc:
                last = str(exc) or type(exc).__name__
                next_try = time.monotonic() + board.retry_s
                if isinstance(exc, (TransportError, OSError)):
                    transport.close()
                    transport = None
                continue
            if reply.get("proto") != PROTO_MAJOR:
                raise ProtoMismatch(f"the board speaks protocol {reply.get('proto')!r}, this host speaks {PROTO_MAJOR}")
            return reply
    finally:
        bar.close()
        if transport is not None:
            transport.close()
