"""The Mega 2560: the offline build (tools/avr_compile_check.sh against Debian's Arduino core)
and the upload through its stk500v2 bootloader with Debian's avrdude.

The avrdude arguments are those PlatformIO's atmelavr platform uses for board megaatmega2560
(upload.protocol wiring, 115200 baud, -D: the bootloader erases each page as it writes it).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import serial

from miura.flash.artifact import ArtifactError, Build, read_build
from miura.flash.errors import BuildFailed, UploadFailed
from miura.sim.native import repo_root

ENV = "megaatmega2560"
IMAGE = "miura_mega2560.hex"
AVRDUDE = "avrdude"
AVRDUDE_ARGS = ("-p", "atmega2560", "-c", "wiring", "-b", "115200", "-D")
UPLOAD_TIMEOUT_S = 300.0
TOUCH_BAUD = 1200
TOUCH_HOLD_S = 0.1   # the simulated board looks at its port's speed about every millisecond
AFTER_TOUCH_S = 0.05  # the bootloader is up at once; avrdude's own retries cover the rest


def default_out() -> Path:
    """Where the offline build writes (the same folder the compile check of make test uses)."""
    return repo_root() / "build" / "avr-mega2560"


def expected_id() -> str:
    """The id a build of the current sources, flags and version would have (the script says)."""
    script = repo_root() / "tools" / "avr_compile_check.sh"
    r = subprocess.run([str(script)], capture_output=True, text=True, env={**os.environ, "AVR_PRINT_BUILD_ID": "1"})
    if r.returncode != 0:
        raise BuildFailed(f"{script.name} cannot compute the build id", r.stdout + r.stderr)
    return r.stdout.strip()


def stale(out: Path) -> bool:
    """Stale unless the image there has the id a build would give it now (time plays no part)."""
    try:
        return read_build(out / IMAGE).build != expected_id()
    except ArtifactError:
        return True


def build(out: Path | None = None, force: bool = False) -> Build:
    """The Mega image in `out` (default_out()), built when stale or when forced."""
    out = out or default_out()
    if force or stale(out):
        script = repo_root() / "tools" / "avr_compile_check.sh"
        r = subprocess.run([str(script), str(out)], capture_output=True, text=True)
        if r.returncode != 0:
            raise BuildFailed(f"the Mega build failed ({script.name}, exit {r.returncode})", r.stdout + r.stderr)
    return existing(out)


def existing(out: Path | None = None) -> Build:
    """The image already built in `out` (default_out()), without building."""
    try:
        return read_build((out or default_out()) / IMAGE)
    except ArtifactError as exc:
        raise BuildFailed(str(exc)) from exc


def touch_reset(port: str) -> None:
    """The 1200 baud touch: resets a board without DTR (the simulated Mega) into its bootloader.
    Back to 115200 before closing: avrdude restores the speed it found when it closes."""
    try:
        with serial.Serial(port, TOUCH_BAUD) as s:
            time.sleep(TOUCH_HOLD_S)
            s.baudrate = 115200
    except (serial.SerialException, OSError) as exc:
        raise UploadFailed(f"cannot open {port} to reset the board: {exc}") from exc
    time.sleep(AFTER_TOUCH_S)


def avrdude_command(port: str, image: Path) -> list[str]:
    return [shutil.which(AVRDUDE) or AVRDUDE, *AVRDUDE_ARGS, "-P", port, "-U", f"flash:w:{image}:i"]


def upload(port: str, image: Path) -> str:
    """Resets the board into its bootloader and writes and verifies `image`; returns avrdude's
    output, UploadFailed (with that output) when avrdude fails."""
    if shutil.which(AVRDUDE) is None:
        raise UploadFailed("avrdude is not installed (apt: avrdude)")
    check_hex(image)
    touch_reset(port)
    try:
        r = subprocess.run(avrdude_command(port, image), capture_output=True, text=True, timeout=UPLOAD_TIMEOUT_S)
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"").decode(errors="replace") if isinstance(exc.stdout, bytes) else str(exc.stdout or "")
        raise UploadFailed(f"avrdude did not finish in {UPLOAD_TIMEOUT_S:.0f} s", out) from exc
    output = r.stdout + r.stderr
    if r.returncode != 0:
        raise UploadFailed(f"avrdude failed (exit {r.returncode})", output)
    return output


def check_hex(image: Path) -> None:
    """UploadFailed when `image` ends on a whole record that is not its end record: avrdude
    writes such a file as if it were complete (-D leaves the rest of the flash as it was, so a
    half image would run). A cut inside a record avrdude reports itself, with its message."""
    try:
        lines = [ln.strip() for ln in image.read_text().splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as exc:
        raise UploadFailed(f"cannot read {image}: {exc}") from exc
    last = lines[-1] if lines else ""
    if last == ":00000001FF" or not _whole_record(last):
        return
    raise UploadFailed(f"{image} ends without its end-of-file record: truncated, not uploaded")


def _whole_record(line: str) -> bool:
    try:
        raw = bytes.fromhex(line[1:])
    except ValueError:
        return False
    return line.startswith(":") and len(raw) >= 5 and len(raw) == raw[0] + 5 and sum(raw) % 256 == 0


def hex_bytes(image: Path) -> int:
    """Data bytes of an Intel HEX image (what is written to the flash)."""
    n = 0
    for line in image.read_text().splitlines():
        if line.startswith(":") and len(line) >= 11 and line[7:9] == "00":
            n += int(line[1:3], 16)
    return n
