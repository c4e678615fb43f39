"""The build id (tools/build_id.py): a function of the sources, flags, version and board
environment, and of nothing else; the builds write it beside their images, the firmware reports
it in hello."""

from __future__ import annotations

import shutil
from pathlib import Path

from miura.client import Client
from miura.flash.artifact import build_id_tool, read_build
from miura.sim.native import locate, repo_root
from miura.transport.inproc import InprocTransport


def _tree(tmp: Path) -> Path:
    """A copy of the firmware sources the id covers."""
    for part in ("lib", "src"):
        shutil.copytree(repo_root() / "firmware" / part, tmp / "firmware" / part)
    return tmp


def test_id_depends_on_sources_flags_version_and_env_only(tmp_path: Path) -> None:
    tool = build_id_tool()
    root = _tree(tmp_path)
    base = tool.build_id("-O2 -DX=1", "1.0", "qemu_m3", root)
    assert len(base) == 12 and int(base, 16) >= 0
    # The same inputs give the same id, whatever the time or the flags' spacing...
    (root / "firmware" / "src" / "qemu" / "main.cpp").touch()
    assert tool.build_id(" -O2   -DX=1 ", "1.0", "qemu_m3", root) == base
    assert tool.build_id("-O2 -DX=1", "1.0", "qemu_m3", repo_root()) == base  # ...or the checkout's place
    # ...and each input changes it.
    others = {tool.build_id("-Os -DX=1", "1.0", "qemu_m3", root), tool.build_id("-O2 -DX=1", "1.1", "qemu_m3", root),
              tool.build_id("-O2 -DX=1", "1.0", "sil", root)}
    src = root / "firmware" / "lib" / "miura_core" / "src"
    victim = sorted(src.glob("*.cpp"))[0]
    victim.write_text(victim.read_text() + "\n// one more line\n")
    others.add(tool.build_id("-O2 -DX=1", "1.0", "qemu_m3", root))
    assert base not in others and len(others) == 4


def test_simulated_controller_reports_its_builds_id() -> None:
    built = read_build(locate("library"))
    assert built.env == "sil_so"
    c = Client(InprocTransport())
    try:
        h = c.connect()
    finally:
        c.t.close()
    assert h.raw["minor"] >= 2
    assert (h.build, h.fw) == (built.build, built.version)
