"""The `miura` command's contracts: discovery, JSON keys, exit codes."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from miura.cli import main as cli
from miura.model.design import default_design_text, load_design
from miura.model.kinematics import fk, ik


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "miura", *args], capture_output=True, text=True, timeout=60)


def test_ik_json_subprocess() -> None:
    r = run("ik", "--x", "20", "--y", "150", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {"beta1_deg", "beta2_deg", "theta_deg", "s_mm"} <= set(out)
    b1, b2 = ik(load_design(), 20.0, 150.0)
    assert (out["beta1_deg"], out["beta2_deg"]) == (math.degrees(b1), math.degrees(b2))


def test_unreachable_subprocess_exits_2() -> None:
    r = run("--json", "ik", "--x", "0", "--y", "-5")
    assert r.returncode == 2
    out = json.loads(r.stdout)
    assert out["ok"] is False and out["error"] == "unreachable" and out["limit"] == "behind_base"
    assert "behind_base" in out["msg"] and "behind_base" in r.stderr


def test_fk_json_in_process(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["fk", "--beta1", "30", "--beta2", "60", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"x_mm", "y_mm", "theta_deg", "s_mm", "kappa_per_mm"} <= set(out)
    ref = fk(load_design(), math.radians(30.0), math.radians(60.0))
    assert (out["x_mm"], out["y_mm"]) == (ref.x, ref.y)
    assert out["kappa_per_mm"] == ref.kappa


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["fk", "--beta1", "3", "--beta2", "60"], "beta1_below_min"),
        (["fk", "--beta1", "30", "--beta2", "181"], "--beta2"),
        (["ik", "--x", "nan", "--y", "100"], "--x"),
        (["ik", "--x", "10001", "--y", "100"], "--x"),
        (["ik", "--x", "0", "--y", "300"], "s1_above_1"),
        (["ik", "--x", "0", "--y", "100", "--seg", "3"], "seg 3"),
        (["--design", "/nonexistent.toml", "design", "show"], "nonexistent"),
        (["design"], "SUBCOMMAND"),
    ],
)
def test_invalid_input_exits_2(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = int(exc.code or 0)
    assert code == 2
    assert needle in capsys.readouterr().err


def test_invalid_design_names_the_parameter(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(default_design_text().replace("n = 6 ", "n = 2 ", 1))
    assert cli.main(["--design", str(p), "design", "show"]) == 2
    assert "'n'" in capsys.readouterr().err


def test_design_show(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["design", "show", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    keys = {"h_mm", "alpha_deg", "r1_mm", "r_d_mm", "e_in_mm", "e_out_mm", "theta0_deg", "stowage_ratio", "theta_max_deg"}
    assert keys <= set(out)
    d = load_design()
    assert out["theta_max_deg"] == math.degrees(d.theta_max)
    assert out["tube_length_mm"][0]["H_mm"] == d.tube_length(d.beta_min)
    assert out["tube_length_mm"][-1]["H_mm"] == d.tube_length(d.beta_max)
    assert cli.main(["--design", "continuum", "design", "show"]) == 0
    text = capsys.readouterr().out
    assert "prototype-continuum" in text and "Theta_max" in text


def test_commands_are_discovered() -> None:
    mods = cli.command_modules()
    assert {"miura.cli.kin_cmd", "miura.cli.design_cmd"} <= set(mods)
    assert all(m.endswith("_cmd") for m in mods)
    sub = next(a for a in cli.build_parser()._actions if a.dest == "command")
    assert {"ik", "fk", "design"} <= set(sub.choices)  # type: ignore[arg-type]


def test_global_options_parse() -> None:
    args = cli.build_parser().parse_args(["--port", "socket://localhost:5000", "--can", "socketcan:can0", "-vv", "design", "show"])
    assert (args.port, args.can, args.verbose, args.json) == ("socket://localhost:5000", "socketcan:can0", 2, False)


def test_finger_and_servo_outputs(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["finger", "--theta", "40", "--seg", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    d = load_design()
    ref = fk(d, math.radians(out["beta1_deg"]), math.radians(out["beta2_deg"]))
    assert math.degrees(ref.theta) == pytest.approx(40.0, abs=1e-9)
    assert out["tip_gripper_mm"][2] == pytest.approx(ref.y, rel=1e-12)
    assert math.hypot(*out["tip_gripper_mm"][:2]) == pytest.approx(d.base_radius - ref.x, rel=1e-12)
    assert cli.main(["--design", "continuum", "fk", "--beta1", "60", "--beta2", "60", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # At the rest pose both servos sit at their zero angles (beta_rest is held to 2^-28 rad, so
    # 60 deg is 3.8e-8 deg from it: 8e-8 deg of servo angle).
    assert out["servo_deg"] == pytest.approx([0.0, 0.0], abs=1e-6)
    assert cli.main(["finger", "--theta", "140"]) == 2
    assert "beta2_above_max" in capsys.readouterr().err
