#!/usr/bin/env python3
"""The firmware build id: one formula for every build path (PlatformIO's extra script
firmware/build_id_script.py, the offline Mega build tools/avr_build.sh, and the host's tests).

    build id = first 12 hex digits of SHA-256 over
               every source file under firmware/lib and firmware/src (path and bytes, sorted),
               the build flags, the version string and the board environment

Nothing time-dependent goes in: the same sources, flags, version and environment give the same
id on every machine and every run. The artifact next to the image is `build_id.json`:
{"build": ID, "version": VERSION, "env": ENV}; the host reads it there, never from a board.

    tools/build_id.py --env ENV [--version V] --flags="..." [--write DIR]   prints the id
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path

ID_DIGITS = 12
SOURCE_SUFFIXES = (".c", ".cpp", ".h", ".hpp", ".S", ".ld", ".inc")
ARTIFACT = "build_id.json"
# The version when neither MIURA_FW_VERSION nor --version names one.
VERSION_FILE = "firmware/VERSION"


def repo_root() -> Path:
    return Path(__file__).resolve().parent.parent


def default_version(root: Path | None = None) -> str:
    env = os.environ.get("MIURA_FW_VERSION", "").strip()
    if env:
        return env
    return ((root or repo_root()) / VERSION_FILE).read_text().strip()


def source_files(root: Path) -> list[Path]:
    fw = root / "firmware"
    out: list[Path] = []
    for top in (fw / "lib", fw / "src"):
        for dirpath, dirnames, filenames in os.walk(top):
            dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
            out += [Path(dirpath) / f for f in filenames if f.endswith(SOURCE_SUFFIXES)]
    return sorted(out, key=lambda p: p.relative_to(root).as_posix())


def build_id(flags: str, version: str, env: str, root: Path | None = None) -> str:
    root = root or repo_root()
    h = hashlib.sha256()
    for p in source_files(root):
        rel = p.relative_to(root).as_posix().encode()
        data = p.read_bytes()
        h.update(b"%d:%s%d:" % (len(rel), rel, len(data)))
        h.update(data)
    for part in (" ".join(flags.split()), version, env):
        raw = part.encode()
        h.update(b"%d:" % len(raw) + raw)
    return h.hexdigest()[:ID_DIGITS]


def write_artifact(out_dir: Path, bid: str, version: str, env: str) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / ARTIFACT
    text = json.dumps({"build": bid, "version": version, "env": env}) + "\n"
    if not path.is_file() or path.read_text() != text:  # an unchanged artifact keeps its mtime
        path.write_text(text)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, help="board environment (PlatformIO env name)")
    ap.add_argument("--version", default=None, help="version string (default: $MIURA_FW_VERSION, else firmware/VERSION)")
    ap.add_argument("--flags", default="", help="the build flags, as one string")
    ap.add_argument("--write", metavar="DIR", help=f"also write DIR/{ARTIFACT}")
    a = ap.parse_args(argv)
    version = a.version or default_version()
    bid = build_id(a.flags, version, a.env)
    if a.write:
        write_artifact(Path(a.write), bid, version, a.env)
    print(bid)
    return 0


if __name__ == "__main__":
    sys.exit(main())
