"""Transports to a controller: one base class (base.py) and small backends, chosen by URL.

| spec | backend |
|---|---|
| `sim`, `sim:RIG`, `sim:RIG:SERVO`, `sim:RIG:SERVO:OBJECT` (RIG continuum/gripper, SERVO zp/sts, OBJECT as `miura sim --object`, `none` = empty) | in-process lockstep (inproc.py) |
| `can:INTERFACE:CHANNEL`, e.g. `can:slcan:/dev/pts/3`, `can:slcan:socket://127.0.0.1:5000` | python-can (can_backend.py) |
| `lockstep:URL` (the port of `miura sim --time lockstep`) | pyserial, simulated time (serial_backend.py) |
| anything else: a device path, `socket://HOST:PORT`, `loop://`, any pyserial URL | pyserial (serial_backend.py) |
"""

from __future__ import annotations

from miura.transport.base import Transport, TransportError

__all__ = ["Transport", "TransportError", "open_transport"]


def open_transport(spec: str, *, obj: str | None = None, baud: int | None = None, bitrate: int | None = None,
                   node: int | None = None) -> Transport:
    """A connected transport for `spec` (see the table above).

    obj: the simulated gripper's object (`sim:` specs; "none" = empty); baud: a serial link's
    baud rate (default 115200); bitrate and node: the CAN bus's bit rate (default 500 kbit/s)
    and the controller's node id 1..15 (default 1)."""
    if spec == "sim" or spec.startswith("sim:"):
        from miura.sim.world import WorldConfig
        from miura.transport.inproc import InprocTransport

        parts = spec.split(":")[1:]
        cfg = WorldConfig(rig=parts[0] if parts else "gripper", servo=parts[1] if len(parts) > 1 else "zp")
        if len(parts) > 2:
            cfg.obj = ":".join(parts[2:])  # sphere:18 keeps its size
        if obj is not None:
            cfg.obj = obj
        try:
            return InprocTransport(cfg=cfg)
        except ValueError as exc:  # an unknown rig, servo family or object
            raise TransportError(f"{spec}: {exc}") from exc
    if spec.startswith("can:"):
        from miura.transport.can_backend import DEFAULT_BITRATE, DEFAULT_NODE, CanTransport

        interface, sep, channel = spec[4:].partition(":")
        if not sep or not interface or not channel:
            raise TransportError(f"CAN needs can:INTERFACE:CHANNEL, got {spec!r}")
        return CanTransport(interface, channel, node=DEFAULT_NODE if node is None else node,
                            bitrate=DEFAULT_BITRATE if bitrate is None else bitrate)
    from miura.transport.serial_backend import DEFAULT_BAUD, LockstepSerialTransport, SerialTransport

    rate = DEFAULT_BAUD if baud is None else baud
    if spec.startswith("lockstep:"):
        return LockstepSerialTransport(spec[len("lockstep:"):], rate)
    return SerialTransport(spec, rate)
