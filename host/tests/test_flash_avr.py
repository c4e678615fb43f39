"""`miura flash` against the Mega 2560 in simavr (miura.sim.avr, tools/avr_sim): the offline build,
Debian's avrdude through the board's real stk500v2 bootloader, and hello's build id afterwards.
About 1.5 minutes: two full uploads (97 KB each way at the bootloader's 115200 baud) and two builds."""

from __future__ import annotations

import json
import shutil
import subprocess
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from miura.cli.main import main
from miura.client import Client
from miura.flash import avr
from miura.flash.boards import BOARDS
from miura.flash.errors import EXIT_UPLOAD, UploadFailed
from miura.flash.verify import wait_hello
from miura.sim.avr import BOOTLOADER, AvrSim
from miura.sim.world import WorldConfig
from miura.transport import open_transport

MISSING = [t for t in ("avrdude", "avr-g++", "make", "cc") if shutil.which(t) is None]
pytestmark = pytest.mark.skipif(bool(MISSING) or not BOOTLOADER.is_file(),
                                reason=f"missing {MISSING or BOOTLOADER} (tools/apt-packages.txt)")
MEGA = BOARDS["megaatmega2560"]
VERSION_B = "0.0.0-flash-test-b"


@pytest.fixture(scope="module")
def board_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("mega") / "board.bin"


@pytest.fixture(scope="module")
def mega(board_file: Path) -> Iterator[AvrSim]:
    """A new board: the current build programmed into it, as from the factory."""
    sim = AvrSim(WorldConfig(), board_file=board_file)
    sim.start()
    worker = threading.Thread(target=sim.serve, daemon=True)
    worker.start()
    try:
        yield sim
    finally:
        sim.close()
        worker.join(timeout=5)


def _flash(capsys: pytest.CaptureFixture[str], port: str, *extra: str) -> tuple[int, dict[str, object]]:
    code = main(["--json", "flash", "--board", "megaatmega2560", "--port", port, *extra])
    return code, json.loads(capsys.readouterr().out)


def _running_build(port: str) -> str:
    return str(wait_hello(MEGA, port, 30.0, progress=False)["build"])


@pytest.mark.timeout(400)
def test_flash_b_then_a_and_hello_reports_each(mega: AvrSim, capsys: pytest.CaptureFixture[str],
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MIURA_FW_VERSION", raising=False)
    a = avr.build()
    assert _running_build(mega.port_url) == a.build  # the factory image

    monkeypatch.setenv("MIURA_FW_VERSION", VERSION_B)
    code, b = _flash(capsys, mega.port_url)
    assert code == 0, json.dumps(b)[-4000:]
    assert b["verified"] is True and b["reported_build"] == b["build"] != a.build
    assert b["version"] == b["fw"] == VERSION_B and b["image_bytes"] == avr.hex_bytes(Path(str(b["image"])))

    monkeypatch.delenv("MIURA_FW_VERSION")
    code, back = _flash(capsys, mega.port_url)
    assert code == 0, json.dumps(back)[-4000:]
    assert back["build"] == back["reported_build"] == a.build and back["verified"] is True
    st = mega.stats()
    assert st["bus_dir_errors"] == 0  # never sent on the servo bus with the transceiver receiving
    # The RAM measure of the simulated board agrees with the linker's: .data + .bss of the image.
    size = subprocess.run(["avr-size", "-A", str(a.image.with_suffix(".elf"))], capture_output=True, text=True,
                          check=True).stdout
    sections = {p[0]: int(p[1]) for p in (ln.split() for ln in size.splitlines()) if len(p) >= 2 and p[1].isdigit()}
    assert st["static_ram"] == sections[".data"] + sections[".bss"]
    assert 0 < st["peak_stack"] <= st["ram"] - st["static_ram"]


@pytest.mark.timeout(200)
@pytest.mark.parametrize("cut", ["mid-record", "no-end-record"])
def test_truncated_image_fails_with_avrdudes_message_and_the_old_image_runs(
        mega: AvrSim, cut: str, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MIURA_FW_VERSION", raising=False)
    good = avr.build()
    before = _running_build(mega.port_url)
    out = tmp_path / "build"
    shutil.copytree(good.image.parent, out)
    lines = good.image.read_text().splitlines(keepends=True)
    half = "".join(lines[: len(lines) // 2])
    (out / good.image.name).write_text(half + lines[len(lines) // 2][:7] if cut == "mid-record" else half)
    monkeypatch.setattr(avr, "default_out", lambda: out)
    code, res = _flash(capsys, mega.port_url, "--no-build")
    assert code == EXIT_UPLOAD and res["verified"] is False
    if cut == "mid-record":  # avrdude's own refusal, with its output
        assert "avrdude error: invalid record" in str(res["output"]) and "avrdude failed" in str(res["error"])
    else:  # avrdude would write it as if whole: refused before it runs
        assert "without its end-of-file record" in str(res["error"])
    with pytest.raises(UploadFailed):
        avr.upload(mega.port_url, out / good.image.name)
    assert _running_build(mega.port_url) == before


@pytest.mark.timeout(200)
def test_saved_settings_stay_in_the_board_file(mega: AvrSim, board_file: Path) -> None:
    c = Client(open_transport(mega.port_url), timeout=2.0)
    try:
        c.connect()
        c.request("config_set", watchdog_ms=2345)
        c.request("config_save", timeout=5.0)
    finally:
        c.t.close()
    mega.stop()
    again = AvrSim(WorldConfig(), board_file=board_file)
    again.start_background()
    try:
        c = Client(open_transport(again.port_url), timeout=2.0)
        try:
            c.connect()
            assert c.status()["config_defaulted"] is False
            assert c.request("config_get")["watchdog_ms"] == 2345
        finally:
            c.t.close()
    finally:
        again.close()
