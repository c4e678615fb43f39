"""One controller session shared by the prompt and a keeper thread.

The keeper asks for status every KEEP_S seconds while the session is open: that feeds the
watchdog (any well-formed request does), keeps the state shown in the prompt current and takes in
events, which go to `on_event` as they arrive. A simulated controller's clock advances with the
wall clock meanwhile (miura.cli.link.Pacer). Every use of the client holds `lock`, so the
keeper waits while a typed command runs (a command that waits polls status itself).
"""

from __future__ import annotations

import threading
import time
from typing import Any, Callable, TypeVar

from miura.cli.link import LINK_ERRORS, Pacer
from miura.client import Client, Event

KEEP_S = 0.25  # a quarter of the default 1 s watchdog
T = TypeVar("T")


class Session:
    def __init__(self, client: Client, on_event: Callable[[Event], None],
                 on_error: Callable[[str], None] | None = None) -> None:
        self.client = client
        self.lock = threading.RLock()
        self.state = "?"
        self.fault = "none"
        self.status: dict[str, Any] | None = None
        self._on_error = on_error
        self._stop = threading.Event()
        self._pacer = Pacer(client)
        client.on_event("*", on_event)
        self._thread = threading.Thread(target=self._keep, name="miura-console-keeper", daemon=True)

    def start(self) -> None:
        self.refresh()
        self._thread.start()

    def refresh(self) -> None:
        """Ask for status now (feeds the watchdog) and note the state."""
        with self.lock:
            st = self.client.status()
        self.note(st)

    def run(self, work: Callable[[Client], T]) -> T:
        """Run a typed command's work on the client, the keeper waiting meanwhile."""
        with self.lock:
            try:
                return work(self.client)
            finally:
                self._pacer.last = time.monotonic()  # the work let its own time pass

    def note(self, st: dict[str, Any]) -> None:
        self.status = st
        self.state = str(st.get("state", "?"))
        self.fault = str(st.get("fault", "none"))

    def prompt_state(self) -> str:
        return self.state if self.fault in ("none", "") else f"{self.state}:{self.fault}"

    def _keep(self) -> None:
        while not self._stop.wait(KEEP_S):
            with self.lock:
                try:
                    self._pacer.tick(0.0)
                    st = self.client.status()
                except LINK_ERRORS as exc:
                    if self._on_error is not None:
                        self._on_error(f"link: {exc}")
                    continue
            self.note(st)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.client.t.close()
