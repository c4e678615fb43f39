"""The controller commands (remote_cmd), `miura sim` and `miura demo` from the command line."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from miura.cli.main import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_status_json_on_the_in_process_sim(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "status")
    assert code == 0
    st = json.loads(out)
    assert st["state"] == "disabled" and len(st["segs"]) == 3


def test_motion_refused_while_disabled_is_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "--port", "sim:continuum", "--json", "move", "0", "10", "150")
    assert code == 1 and json.loads(out)["error"] == "disabled" and "disabled" in err


def test_hello_text(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "--port", "sim:continuum", "hello")
    assert code == 0 and "protocol 1" in out and "1 segment" in out


def test_no_link_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "status")
    assert code == 2 and "--port" in err


def test_unreachable_port_is_exit_3(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "--port", "/dev/no-such-miura-port", "status")
    assert code == 3 and "cannot reach" in err


def test_config_set_needs_key_value(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "--port", "sim:continuum", "config", "set", "watchdog_ms")
    assert code == 2 and "KEY=VALUE" in err


def test_miura_sim_lockstep_and_remote_move(tmp_path: Path) -> None:
    """`miura sim --time lockstep` prints its port first; remote commands drive it."""
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-m", "miura", "sim", "--rig", "continuum", "--time", "lockstep"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout is not None
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        first = proc.stdout.readline().strip() if ready else ""
        assert first.startswith("port: "), first
        port = "lockstep:" + first[len("port: "):]
        cli = [sys.executable, "-m", "miura", "--port", port, "--json"]
        assert subprocess.run([*cli, "enable"], capture_output=True, timeout=30).returncode == 0
        r = subprocess.run([*cli, "move", "0", "25", "150", "--ms", "500", "--wait"], capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        st = json.loads(r.stdout)["status"]
        assert st["state"] == "idle"
        assert abs(st["segs"][0]["x"] - 25.0) < 0.5 and abs(st["segs"][0]["y"] - 150.0) < 0.5
        bad = subprocess.run([*cli, "move", "0", "500", "10"], capture_output=True, text=True, timeout=30)
        assert bad.returncode == 2 and json.loads(bad.stdout)["error"] == "unreachable"
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    assert proc.returncode == 0


def test_demo_writes_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "demo", "--out", str(tmp_path), "--json")
    assert code == 0
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["line"]["max_dev_mm"] < 1.0
    for name in ("grasp_sequence.png", "line_tracking.png", "demo.json"):
        assert (tmp_path / name).stat().st_size > 1000 or name == "demo.json"
    assert (tmp_path / "grasp_sequence.png").read_bytes()[:4] == b"\x89PNG"


def test_grasp_speed_and_threshold_reach_the_controller(capsys: pytest.CaptureFixture[str]) -> None:
    """`miura --port URL grasp close --speed 20 --threshold 3` sends the ZP threshold as contact_err."""
    import threading

    from peers import TcpPeer

    sent: list[dict[str, object]] = []
    lock = threading.Lock()

    def handler(line: bytes) -> bytes:
        req = json.loads(line)
        with lock:
            sent.append(req)
        body: dict[str, object] = {"id": req["id"], "ok": True}
        if req["cmd"] == "hello":
            body.update(proto=1, minor=1, fw="peer", segments=3, max_line=256, kind="gripper")
        if req["cmd"] == "config_get":
            body.update(bus="zp", vel_max=60)
        return json.dumps(body).encode() + b"\n"

    peer = TcpPeer(handler)
    try:
        code, out, err = run(capsys, "--port", peer.url, "--json", "grasp", "close", "--speed", "20", "--threshold", "3")
    finally:
        peer.close()
    assert code == 0, err
    grasp = [r for r in sent if r["cmd"] == "grasp"]
    assert len(grasp) == 1
    assert {k: v for k, v in grasp[0].items() if k != "id"} == {"cmd": "grasp", "action": "close", "speed": 20.0,
                                                                "contact_err": 3.0}
    assert json.loads(out) == {"ok": True}


def test_grasp_speed_above_the_limit_is_exit_2_on_the_sim(capsys: pytest.CaptureFixture[str]) -> None:
    # Argument checks come before the state: a disabled controller still names the bad speed.
    code, out, err = run(capsys, "--port", "sim:gripper", "--json", "grasp", "close", "--speed", "100")
    assert code == 2
    reply = json.loads(out)
    assert reply["error"] == "bad_arg" and "vel_max" in reply["msg"] and "60" in reply["msg"]
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "grasp", "close", "--contact-load", "300")
    assert code == 2 and "contact_err" in json.loads(out)["msg"]  # a ZP bus senses position error
    code, out, _ = run(capsys, "--port", "sim:gripper", "--json", "grasp", "close", "--speed", "20", "--threshold", "3")
    assert code == 1 and json.loads(out)["error"] == "disabled"  # well-formed: refused only for the state


def test_grasp_load_threshold_must_be_an_integer(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:  # argparse refuses it before anything is sent
        run(capsys, "--port", "sim:gripper", "grasp", "close", "--contact-load", "2.5")
    assert e.value.code == 2 and "--contact-load" in capsys.readouterr().err
