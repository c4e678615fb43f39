"""In-process backend: the controller core as a shared library (ctypes), in lockstep.

Reading waits in simulated time: `recv_line(timeout)` steps the simulation until a line comes or
`timeout` simulated seconds pass, and `wait` advances it, so tests run deterministically and far
faster than real time. The simulation (`sim`, with its `world`) stays reachable for tests that
inject faults or look at the plant.
"""

from __future__ import annotations

from miura.sim.lockstep import LockstepSim
from miura.sim.world import WorldConfig
from miura.transport.base import Transport


class InprocTransport(Transport):
    simulated_time = True

    def __init__(self, sim: LockstepSim | None = None, cfg: WorldConfig | None = None, own: bool = True) -> None:
        super().__init__()
        self.sim = sim or LockstepSim(cfg)
        self._own = own if sim is not None else True

    def now(self) -> float:
        return self.sim.now

    def wait(self, seconds: float) -> None:
        if seconds > 0:
            self.sim.advance(seconds)
            self._buf += self.sim.read_link()

    def _write(self, data: bytes) -> None:
        self.sim.feed_link(data)

    def _read(self, timeout: float) -> bytes:
        if timeout <= 0:
            return self.sim.read_link()
        return self.sim.advance_until_output(timeout)

    def __enter__(self) -> InprocTransport:
        return self

    def _close(self) -> None:
        if self._own:
            self.sim.close()
