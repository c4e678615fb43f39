"""PlatformIO's own build and upload (`pio run -e ENV [-t upload --upload-port PORT]`)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from miura.flash.artifact import ArtifactError, Build, read_build
from miura.flash.errors import BuildFailed, UploadFailed
from miura.sim.native import repo_root

# What the build leaves in .pio/build/ENV, by preference: our offline platforms name it
# program.elf, PlatformIO's registry platforms firmware.*.
IMAGES = ("firmware.bin", "firmware.hex", "firmware.elf", "program.elf")
TIMEOUT_S = 900.0


def pio() -> str:
    """The pio of this interpreter's environment (make setup installs it there), else PATH's."""
    here = Path(sys.executable).parent / "pio"
    return str(here) if here.is_file() else (shutil.which("pio") or "pio")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    # The worktree's own core (the Makefile sets it too): tools/pio_setup.sh prepared it offline.
    env.setdefault("PLATFORMIO_CORE_DIR", str(repo_root() / ".pio-core"))
    env.setdefault("PLATFORMIO_DISABLE_UPGRADE_CHECK", "true")
    return env


def _run(args: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([pio(), "run", *args], cwd=repo_root() / "firmware", capture_output=True, text=True,
                          env=_env(), timeout=TIMEOUT_S)


def build_dir(env: str) -> Path:
    """Where `pio run -e ENV` leaves its image (PLATFORMIO_BUILD_DIR moves it, as for pio)."""
    top = os.environ.get("PLATFORMIO_BUILD_DIR")
    return (Path(top) if top else repo_root() / "firmware" / ".pio" / "build") / env


def build(env: str) -> Build:
    """`pio run -e ENV` (SCons rebuilds only what is stale); the image and its build id."""
    r = _run(["-e", env])
    if r.returncode != 0:
        raise BuildFailed(f"pio run -e {env} failed (exit {r.returncode})", r.stdout + r.stderr)
    return existing(env)


def existing(env: str) -> Build:
    """The image `pio run -e ENV` left last, without building."""
    for name in IMAGES:
        if (build_dir(env) / name).is_file():
            try:
                return read_build(build_dir(env) / name)
            except ArtifactError as exc:
                raise BuildFailed(str(exc)) from exc
    raise BuildFailed(f"no image of {env} in {build_dir(env)} (run without --no-build)")


def upload(env: str, port: str) -> str:
    """`pio run -e ENV -t upload --upload-port PORT` (esptool, stlink... as the platform says)."""
    r = _run(["-e", env, "-t", "upload", "--upload-port", port])
    output = r.stdout + r.stderr
    if r.returncode != 0:
        raise UploadFailed(f"pio run -e {env} -t upload failed (exit {r.returncode})", output)
    return output
