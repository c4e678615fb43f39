"""The controller commands of issue 12 against the in-process simulator: one target syntax, ik/fk
from the controller, scan, telemetry, watchdog, play, the link options, and one JSON outcome with
its exit code for every failure."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from miura.cli.main import build_parser, main
from miura.model.design import load_design
from miura.model.kinematics import fk, ik

from sim_program import start_sim


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_json(out: str) -> dict[str, Any]:
    lines = out.strip().splitlines()
    assert len(lines) == 1, out
    obj = json.loads(lines[0])
    assert isinstance(obj, dict)
    return obj


# -- one target syntax ---------------------------------------------------------------------------

def test_ik_positional_and_flag_spellings_agree(capsys: pytest.CaptureFixture[str]) -> None:
    _, a, _ = run(capsys, "--json", "ik", "0", "30", "150")
    _, b, _ = run(capsys, "--json", "ik", "--x", "30", "--y", "150")
    assert one_json(a) == one_json(b)
    b1, b2 = ik(load_design(), 30.0, 150.0)
    assert one_json(a)["beta1_deg"] == math.degrees(b1) and one_json(a)["source"] == "model"


@pytest.mark.parametrize(("argv", "needle"), [
    (["ik", "0", "30"], "SEG X Y"),
    (["ik", "0", "30", "150", "--x", "3"], "not both"),
    (["fk", "0", "30"], "SEG BETA1 BETA2"),
    (["finger", "--seg", "1"], "--theta"),
    (["--port", "sim:continuum", "move", "0", "30"], "SEG X Y"),
    (["--port", "sim:gripper", "bend", "--seg", "1"], "--theta"),
])
def test_incomplete_targets_are_usage_errors(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "--json", *argv)
    assert code == 2 and needle in err
    r = one_json(out)
    assert r["ok"] is False and r["error"] == "usage" and needle in r["msg"]


def test_move_beta_bend_take_the_same_syntax(capsys: pytest.CaptureFixture[str]) -> None:
    # Refused only because the fresh simulator is disabled: the request was well-formed and sent.
    for argv in (["--port", "sim:continuum", "move", "0", "30", "150"],
                 ["--port", "sim:continuum", "move", "--x", "30", "--y", "150"],
                 ["--port", "sim:continuum", "beta", "0", "40", "70", "--ms", "300"],
                 ["--port", "sim:gripper", "bend", "1", "20"]):
        code, out, _ = run(capsys, "--json", *argv)
        assert code == 1 and one_json(out)["error"] == "disabled", argv


def test_ik_and_fk_ask_the_controller_with_a_port(capsys: pytest.CaptureFixture[str]) -> None:
    design = load_design(None, kind="continuum")
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "ik", "0", "30", "150")
    r = one_json(out)
    assert code == 0 and r["ok"] is True and r["source"] == "controller"
    b1, b2 = ik(design, 30.0, 150.0)
    assert abs(r["beta1_deg"] - math.degrees(b1)) < 1e-3 and abs(r["beta2_deg"] - math.degrees(b2)) < 1e-3
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "fk", "0", "40", "70")
    r = one_json(out)
    tip = fk(design, math.radians(40.0), math.radians(70.0))
    assert code == 0 and r["source"] == "controller"
    assert abs(r["x_mm"] - tip.x) < 1e-3 and abs(r["y_mm"] - tip.y) < 1e-3
    code, text, _ = run(capsys, "--port", "sim:continuum", "ik", "0", "30", "150")
    assert "answered by the controller at sim:continuum" in text
    code, text, _ = run(capsys, "ik", "0", "30", "150")
    assert "answered by the host model" in text


def test_controller_ik_refusal_is_its_reply_without_id(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "--port", "sim:continuum", "--json", "ik", "0", "500", "10")
    r = one_json(out)
    assert code == 2 and r["ok"] is False and r["error"] == "unreachable" and "limit" in r and "id" not in r
    assert "controller refused" in err


# -- scan, telemetry, watchdog -------------------------------------------------------------------

def test_scan_collects_the_servos_until_scan_done(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "scan")
    r = one_json(out)
    assert code == 0 and [sv["servo"] for sv in r["servos"]] == [1, 2, 3]
    assert r["count"] == 3 and r["done"] is True and all("mode" in sv and "version" in sv for sv in r["servos"])
    code, text, _ = run(capsys, "--port", "sim:continuum", "scan")
    rows = text.splitlines()[2:]
    assert code == 0 and [row.split()[0] for row in rows[:2]] == ["1", "2"] and rows[2] == "2 servo(s) found"


def test_telemetry_streams_json_lines_and_restores_the_period(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "telemetry", "--rate", "20", "--for", "0.6")
    lines = [json.loads(line) for line in out.strip().splitlines()]
    events, outcome = lines[:-1], lines[-1]
    assert code == 0 and outcome["ok"] is True and outcome["period_ms"] == 50 and outcome["restored_ms"] == 0
    assert outcome["events"] == len(events) and 8 <= len(events) <= 16  # 0.6 s at 20 Hz
    assert all(e["evt"] == "status" and len(e["segs"]) == 3 for e in events)
    ups = [e["uptime_ms"] for e in events]
    assert all(b - a == 50 for a, b in zip(ups, ups[1:]))


def test_telemetry_text_lines_and_a_bad_rate(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:continuum", "telemetry", "--rate", "10", "--for", "0.35")
    rows = out.strip().splitlines()
    assert code == 0 and 3 <= len(rows) - 1 <= 5 and "disabled" in rows[0] and "seg0" in rows[0]
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "telemetry", "--rate", "0")
    assert code == 2 and one_json(out)["error"] == "usage"


def test_watchdog_reads_and_sets(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "watchdog")
    assert code == 0 and one_json(out) == {"ok": True, "ms": 1000}
    code, out, _ = run(capsys, "--port", "sim:gripper", "watchdog", "2500")
    assert code == 0 and "2500 ms (set)" in out
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "watchdog", "60001")
    assert code == 2 and one_json(out)["error"] == "usage"


# -- play ----------------------------------------------------------------------------------------

def plan_file(tmp_path: Path, capsys: pytest.CaptureFixture[str], *extra: str) -> Path:
    code, out, _ = run(capsys, "plan", "line", "--from=-40,150", "--to", "40,150", "--json", *extra)
    assert code == 0
    path = tmp_path / "plan.json"
    path.write_text(out)
    return path


def test_play_runs_the_plan_to_its_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = plan_file(tmp_path, capsys, "--steps", "10")
    plan = json.loads(path.read_text())
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path), "--enable")
    r = one_json(out)
    assert code == 0 and r["ok"] is True and r["done"] == r["commands"] == len(plan["commands"]) == 10
    assert r["planned_ms"] == plan["commands_ms_total"]
    assert r["elapsed_s"] >= r["planned_ms"] / 1000.0  # never faster than the plan
    seg = r["status"]["segs"][0]
    assert r["status"]["state"] == "idle" and abs(seg["x"] - 40.0) < 0.5 and abs(seg["y"] - 150.0) < 0.5


def test_play_feeds_the_watchdog_through_long_steps(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = plan_file(tmp_path, capsys, "--steps", "2", "--vmax", "5", "--amax", "5")
    steps = [c["ms"] for c in json.loads(path.read_text())["commands"]]
    assert max(steps) > 2000  # each step outlasts the 1 s watchdog twice over
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path), "--enable")
    r = one_json(out)
    assert code == 0 and r["status"]["fault"] == "none" and r["status"]["state"] == "idle"


def test_plan_play_and_its_failures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "plan", "line", "--from=-20,150", "--to",
                       "20,150", "--steps", "5", "--play", "--enable")
    r = one_json(out)
    assert code == 0 and r["done"] == 5
    path = plan_file(tmp_path, capsys, "--steps", "5")
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path))
    assert code == 1 and one_json(out)["error"] == "disabled"  # not enabled: the start pose is refused
    bad = tmp_path / "bad.json"
    bad.write_text('{"commands": [{"cmd": "grasp"}]}')
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(bad))
    assert code == 2 and "command 0" in one_json(out)["msg"]
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(tmp_path / "none.json"))
    assert code == 2 and one_json(out)["error"] == "usage" and "cannot read" in one_json(out)["msg"]


def test_ctrl_c_stops_the_controller(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from miura.playback import player

    real = player.play

    def interrupted_at_3(client: Any, plan: Any, on_step: Any = None, measure: Any = None) -> player.PlayReport:
        def step(i: int) -> None:
            if i == 2:
                raise KeyboardInterrupt
        return real(client, plan, on_step=step, measure=measure)

    monkeypatch.setattr(player, "play", interrupted_at_3)
    path = plan_file(tmp_path, capsys, "--steps", "10")
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path), "--enable")
    r = one_json(out)
    assert code == 130 and r["ok"] is False and r["error"] == "interrupted" and r["done"] == 3
    assert r["status"]["state"] in ("idle", "moving") and r["status"]["fault"] == "none"
    # stop holds the current setpoint: the final target is not the plan's end (40, 150)
    target = r["status"]["segs"][0]["target"]
    end = json.loads(path.read_text())["waypoints"][-1]
    assert abs(target[0] - end["beta1_deg"]) > 1.0 or abs(target[1] - end["beta2_deg"]) > 1.0


# -- link options and failures -------------------------------------------------------------------

def test_link_options_reach_the_transports() -> None:
    import can

    from miura.transport import TransportError, open_transport
    from miura.transport.can_backend import CanTransport

    with open_transport("loop://", baud=57600) as t:
        assert t._port.baudrate == 57600  # type: ignore[attr-defined]
    t2 = open_transport("can:virtual:miura-test-node", node=5, bitrate=250000)
    try:
        assert isinstance(t2, CanTransport) and t2.node == 5
        other = can.Bus(interface="virtual", channel="miura-test-node")
        t2.send_line('{"id": 1, "cmd": "hello"}')
        frame = other.recv(timeout=1.0)
        assert frame is not None and frame.arbitration_id & 0xF == 5  # the request goes to node 5
        other.shutdown()
    finally:
        t2.close()
    with pytest.raises(TransportError, match="node 0"):
        open_transport("can:virtual:x", node=0)


@pytest.mark.parametrize(("argv", "needle"), [
    (["--port", "sim", "--node", "3", "status"], "--bitrate and --node are for --can"),
    (["--can", "virtual:x", "--baud", "9600", "status"], "--baud is for serial"),
    (["--node", "16", "status"], "1..15"),
    (["--baud", "0", "status"], "--baud"),
    (["status"], "--port"),
    (["nosuchcommand"], "invalid choice"),
])
def test_usage_errors_are_one_json_object(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "--json", *argv)
    r = one_json(out)
    assert code == 2 and r["ok"] is False and r["error"] == "usage" and needle in r["msg"] and needle in err


def test_link_failure_is_exit_3_with_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "--port", "/dev/no-such-miura-port", "--baud", "9600", "--json", "status")
    r = one_json(out)
    assert code == 3 and r["error"] == "link" and "cannot reach" in err


def test_every_controller_command_has_help_and_an_example() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert sub.choices is not None
    controller = ("hello", "status", "enable", "disable", "stop", "clear", "heartbeat", "watchdog", "scan",
                  "telemetry", "move", "beta", "bend", "grasp", "config", "play", "console", "ik", "fk")
    for name in controller:
        p = sub.choices[name]  # type: ignore[index]
        text = p.format_help()
        assert "example" in text and f"miura " in text, name
        for action in p._actions:
            assert action.help, f"{name}: {action.dest} has no help"


# -- miura sim --object none ---------------------------------------------------------------------

def sim_args(*argv: str) -> Any:
    return build_parser().parse_args(["sim", *argv])


def test_sim_object_none_is_an_empty_gripper() -> None:
    from miura.cli.sim_cmd import world_config
    from miura.sim.world import World

    empty = world_config(sim_args("--rig", "gripper", "--object", "none"))
    assert empty.obj == "none" and World(empty).obj is None
    default = world_config(sim_args("--rig", "gripper"))
    assert default.obj == "sphere" and World(default).obj is not None


def test_a_closing_on_nothing_meets_nothing() -> None:
    from miura.client import Client
    from miura.transport import open_transport

    contacts = {}
    for spec in ("sim:gripper:zp:none", "sim:gripper:zp:sphere"):
        with open_transport(spec) as t:
            c = Client(t)
            c.connect()
            c.enable()
            c.grasp("close")
            st = c.wait_idle(timeout=30.0)
            contacts[spec] = [s["contact"] for s in st["segs"]]
            assert st["phase"] == "hold", st
    assert contacts["sim:gripper:zp:none"] == [False, False, False]
    assert contacts["sim:gripper:zp:sphere"] == [True, True, True]


def test_sim_refuses_an_unknown_object(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "--json", "sim", "--object", "teapot")
    assert code == 2 and "none" in one_json(out)["msg"]


def test_every_argument_of_every_command_has_help() -> None:
    import argparse

    missing: list[str] = []

    def walk(p: argparse.ArgumentParser, path: str) -> None:
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sp in a.choices.items():
                    walk(sp, f"{path} {name}")
            elif not a.help:
                missing.append(f"{path}: {a.dest}")
    walk(build_parser(), "miura")
    assert missing == []


def test_ctrl_c_while_waiting_stops_the_motion(capsys: pytest.CaptureFixture[str],
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    from miura.client import Client

    stops: list[str] = []
    real_stop = Client.stop

    def interrupt(self: Client, timeout: float = 10.0, poll: float = 0.02) -> dict[str, Any]:
        raise KeyboardInterrupt

    def stop(self: Client) -> None:
        stops.append(str(self.status()["state"]))  # the state the stop found
        real_stop(self)

    monkeypatch.setattr(Client, "wait_idle", interrupt)
    monkeypatch.setattr(Client, "stop", stop)
    monkeypatch.setattr(Client, "request", _enabled_request(Client.request))
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "grasp", "close", "--wait")
    assert code == 130 and one_json(out)["error"] == "interrupted" and stops == ["grasping"]
    assert "stop sent" in one_json(out)["msg"]


def _enabled_request(real: Any) -> Any:
    """Client.request that enables the controller right after hello (each CLI run is a fresh sim)."""
    def request(self: Any, cmd: str, timeout: float | None = None, **args: Any) -> Any:
        reply = real(self, cmd, timeout, **args)
        if cmd == "hello":
            real(self, "enable")
        return reply
    return request


def test_miura_sim_object_none_end_to_end() -> None:
    """`miura sim --rig gripper --object none`, driven by the CLI: the closing meets nothing."""
    import signal
    import subprocess
    import sys

    proc, port = start_sim("sim", "--rig", "gripper", "--object", "none", "--time", "lockstep")
    try:
        cli = [sys.executable, "-m", "miura", "--port", "lockstep:" + port, "--json"]
        assert subprocess.run([*cli, "enable"], capture_output=True, timeout=60).returncode == 0
        r = subprocess.run([*cli, "grasp", "close", "--wait"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        st = json.loads(r.stdout)["status"]
        assert st["phase"] == "hold" and [s["contact"] for s in st["segs"]] == [False, False, False]
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0 and "object none" in err


def test_play_reports_the_tracking_error_with_a_tip_source(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = plan_file(tmp_path, capsys, "--steps", "10")
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path), "--enable", "--tip", "sim")
    r = one_json(out)
    track = r["tracking"]
    assert code == 0 and r["tip"] == "sim" and track["samples"] == 10
    # the simulated tip lags the plan a little at each step's end, never by much on this line
    assert 0.0 < track["mean_mm"] <= track["rms_mm"] <= track["max_mm"] < 5.0
    code, text, _ = run(capsys, "--port", "sim:continuum", "play", str(path), "--enable", "--tip", "status")
    assert code == 0 and "tracking error (status, 10 samples): max" in text


def test_play_tip_source_failures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = plan_file(tmp_path, capsys, "--steps", "3")
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path), "--enable", "--tip", "laser")
    assert code == 2 and "unknown tip source" in one_json(out)["msg"]
    code, out, _ = run(capsys, "--port", "sim:continuum", "--json", "play", str(path), "--enable", "--tip",
                       "cmd:/bin/false")
    assert code == 2 and "tip source" in one_json(out)["msg"]
