"""`miura scan`: waits for the scan and lists each servo with the mode and version it gave."""

from __future__ import annotations

import json

import pytest

from miura.cli.main import main


@pytest.mark.parametrize(("servo", "mode", "version"), [("zp", 1, "@ ZL-ZServo_AD_CBM V2.1.16STG"), ("sts", 0, "3.6")])
def test_scan_lists_servos_with_mode_and_version(capsys: pytest.CaptureFixture[str], servo: str, mode: int,
                                                 version: str) -> None:
    assert main(["--port", f"sim:gripper:{servo}", "--json", "scan"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["count"] == 3
    assert out["servos"] == [{"servo": i, "mode": mode, "version": version} for i in (1, 2, 3)]
