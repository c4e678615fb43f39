"""Lockstep: the controller core (libmiura_sil.so, through ctypes) and the simulated rig, on one
simulated clock that only the caller advances.

Each step of `step_us` runs, in this order: the servos' replies that are due reach the
controller's bus, the controller runs one main-loop pass, and what it has put on the bus by
then reaches the servos. The run is deterministic: the same requests at the same simulated
times give the same bytes, whatever the machine's load.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from miura.sim.native import locate
from miura.sim.world import World, WorldConfig

SIL_ABI_VERSION = 3
_BUF = 8192


class _SilConfig(ctypes.Structure):
    _fields_ = [("rig", ctypes.c_int32), ("bus", ctypes.c_int32), ("bus_baud", ctypes.c_uint32),
                ("start_us", ctypes.c_uint32), ("reply_timeout_us", ctypes.c_uint32)]


_LIBS: dict[Path, ctypes.CDLL] = {}


def load_library(path: Path | None = None) -> ctypes.CDLL:
    p = path or locate("library")
    if p in _LIBS:
        return _LIBS[p]
    lib = ctypes.CDLL(str(p))
    u8p, sz = ctypes.POINTER(ctypes.c_uint8), ctypes.c_size_t
    lib.sil_abi_version.restype = ctypes.c_uint32
    lib.sil_create.argtypes = [ctypes.POINTER(_SilConfig)]
    lib.sil_create.restype = ctypes.c_void_p
    lib.sil_destroy.argtypes = [ctypes.c_void_p]
    lib.sil_destroy.restype = None
    for name in ("sil_feed_link", "sil_read_link", "sil_read_bus", "sil_feed_bus"):
        fn = getattr(lib, name)
        fn.argtypes = [ctypes.c_void_p, u8p, sz]
        fn.restype = sz
    lib.sil_storage_load.argtypes = [ctypes.c_void_p, u8p, sz]
    lib.sil_storage_load.restype = ctypes.c_int32
    lib.sil_storage_save.argtypes = [ctypes.c_void_p, u8p, sz]
    lib.sil_storage_save.restype = ctypes.c_int32
    lib.sil_advance.argtypes = [ctypes.c_void_p, ctypes.c_uint32]
    lib.sil_advance.restype = None
    lib.sil_now_us.argtypes = [ctypes.c_void_p]
    lib.sil_now_us.restype = ctypes.c_uint64
    if lib.sil_abi_version() != SIL_ABI_VERSION:
        raise RuntimeError(f"{p}: SIL ABI {lib.sil_abi_version()}, this host expects {SIL_ABI_VERSION}")
    _LIBS[p] = lib
    return lib


class LockstepSim:
    """One simulated controller with its rig; `advance` is the only way time passes."""

    def __init__(self, cfg: WorldConfig | None = None, step_us: int = 1000, lib: ctypes.CDLL | None = None,
                 boot_s: float = 0.25) -> None:
        self.cfg = cfg or WorldConfig()
        self.world = World(self.cfg)
        self.lib = lib or load_library()
        self.step_us = step_us
        c = _SilConfig(0 if self.cfg.rig == "continuum" else 1, 0 if self.cfg.servo == "zp" else 1, 0, 0, 0)
        h = self.lib.sil_create(ctypes.byref(c))
        if not h:
            raise RuntimeError("sil_create refused (all instance slots in use, or a bad configuration)")
        self._h: int | None = h
        self._buf = (ctypes.c_uint8 * _BUF)()
        self.link_out = bytearray()
        self.bus_log: list[tuple[float, str, bytes]] | None = None  # (t, "tx"/"rx", bytes) when enabled
        # A board has been powered for a moment before a host connects: its servos are online.
        if boot_s > 0:
            self.advance(boot_s)
            self.link_out.clear()

    @property
    def handle(self) -> int:
        if self._h is None:
            raise RuntimeError("simulation closed")
        return self._h

    @property
    def now(self) -> float:
        """Simulated seconds since start."""
        return int(self.lib.sil_now_us(self.handle)) / 1e6

    def feed_link(self, data: bytes) -> None:
        view = (ctypes.c_uint8 * len(data)).from_buffer_copy(data)
        done = 0
        while done < len(data):
            n = int(self.lib.sil_feed_link(self.handle, ctypes.cast(ctypes.byref(view, done), ctypes.POINTER(ctypes.c_uint8)), len(data) - done))
            done += n
            if n == 0:
                self.advance(self.step_us / 1e6)  # the controller's receive queue is full: let it read

    def read_link(self) -> bytes:
        out = bytes(self.link_out)
        self.link_out.clear()
        return out

    def _pump_link(self) -> None:
        while True:
            n = int(self.lib.sil_read_link(self.handle, self._buf, _BUF))
            if n == 0:
                return
            self.link_out += bytes(self._buf[:n])

    def step(self) -> None:
        h, lib, w = self.handle, self.lib, self.world
        now = self.now
        rx = w.bus_take(now)
        if rx:
            if self.bus_log is not None:
                self.bus_log.append((now, "rx", rx))
            arr = (ctypes.c_uint8 * len(rx)).from_buffer_copy(rx)
            lib.sil_feed_bus(h, arr, len(rx))
        lib.sil_advance(h, self.step_us)
        now = self.now
        n = int(lib.sil_read_bus(h, self._buf, _BUF))
        if n:
            tx = bytes(self._buf[:n])
            if self.bus_log is not None:
                self.bus_log.append((now, "tx", tx))
            w.bus_feed(tx, now)
        else:
            w.step(now)
        self._pump_link()

    def advance(self, seconds: float) -> None:
        steps = max(1, int(round(seconds * 1e6 / self.step_us)))
        for _ in range(steps):
            self.step()

    def advance_until_output(self, seconds: float) -> bytes:
        """Step until the controller says something on the link, or `seconds` pass."""
        steps = max(1, int(round(seconds * 1e6 / self.step_us)))
        for _ in range(steps):
            if self.link_out:
                break
            self.step()
        return self.read_link()

    def storage_image(self) -> bytes:
        buf = (ctypes.c_uint8 * 4096)()
        n = int(self.lib.sil_storage_save(self.handle, buf, 4096))
        return bytes(buf[: max(0, n)])

    def load_storage(self, image: bytes) -> None:
        arr = (ctypes.c_uint8 * len(image)).from_buffer_copy(image)
        if self.lib.sil_storage_load(self.handle, arr, len(image)) < 0:
            raise ValueError("storage image too large")

    def close(self) -> None:
        if self._h is not None:
            self.lib.sil_destroy(self._h)
            self._h = None
        self.world.close()

    def __enter__(self) -> LockstepSim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
