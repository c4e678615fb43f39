"""The emulated Cortex-M3's upload path: the image through the running board's gdb stub
(miura.sim.probe_load), found by the probe file the board keeps beside its link's URL."""

from __future__ import annotations

from pathlib import Path

from miura.flash.errors import UploadFailed
from miura.sim.emulated import read_probe
from miura.sim.probe_load import ProbeLoadFailed
from miura.sim.probe_load import load as probe_load


def load(port: str, image: Path) -> str:
    """Loads `image` (an ELF) into the emulated board behind `port`; returns gdb's output."""
    probe = read_probe(port)
    if probe is None:
        raise UploadFailed(f"no gdb stub is known for {port}: is it a running `miura sim --target qemu` board?")
    try:
        return probe_load(probe, image)
    except ProbeLoadFailed as exc:
        raise UploadFailed(str(exc), exc.output) from exc
