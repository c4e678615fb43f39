"""Rig files: every shipped one loads; the trials' tip and judge keys are validated like the rest."""

from __future__ import annotations

from pathlib import Path

import pytest

from rig import RIG_DIR, load_rig

GOOD = (RIG_DIR / "sil_gripper.toml").read_text()


@pytest.mark.parametrize("path", sorted(RIG_DIR.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_rig_files_load(path: Path) -> None:
    rig = load_rig(path)
    assert rig.tip and rig.judge


@pytest.mark.parametrize("old, new, message", [
    ('tip = "sim"', 'tip = "camera"', "tip = 'camera'"),
    ('judge = "sim"', 'judge = "cmd:"', "judge = 'cmd:'"),
    ('measures_tip = true ', 'measures_tip = false ', "needs the simulator"),
    ('tip = "sim"', '', "missing keys ['tip']"),
])
def test_bad_tip_or_judge_is_refused(tmp_path: Path, old: str, new: str, message: str) -> None:
    assert old in GOOD
    bad = tmp_path / "bad.toml"
    bad.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_rig(bad)


def test_cmd_tip_is_accepted(tmp_path: Path) -> None:
    ok = tmp_path / "tracker.toml"
    ok.write_text(GOOD.replace('tip = "sim"', 'tip = "cmd:./read_tracker --mm"', 1))
    assert load_rig(ok).tip == "cmd:./read_tracker --mm"
