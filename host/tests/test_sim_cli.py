"""The controller commands (remote_cmd), `miura sim` and `miura demo` from the command line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from miura.cli.main import main

from sim_program import start_sim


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
    proc, announced = start_sim("sim", "--rig", "continuum", "--time", "lockstep", env=env)
    try:
        port = "lockstep:" + announced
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
    # argparse refuses it before anything is sent: exit 2, and under --json one failure object
    code, out, err = run(capsys, "--port", "sim:gripper", "--json", "grasp", "close", "--contact-load", "2.5")
    assert code == 2 and "--contact-load" in err
    assert json.loads(out) == {"ok": False, "error": "usage", "msg": json.loads(out)["msg"]}
    assert "--contact-load" in json.loads(out)["msg"]


# -- miura sim --design FILE: the plant built from the file, the controller configured through the protocol --

CUSTOM_EDITS = {"m = 8": "m = 10", "beta_max_deg = 120.0": "beta_max_deg = 110.0", "id = 1\n": "id = 7\n",
                "id = 2\n": "id = 9\n", "pulley_radius_mm = 48.0": "pulley_radius_mm = 55.0",
                "beta_rest_deg = 60.0": "beta_rest_deg = 55.5", "prototype-continuum": "custom-bench"}


def custom_design_file(tmp_path: Path, **extra: str) -> Path:
    from miura.model.design import default_design_text

    text = default_design_text("continuum")
    for old, new in {**CUSTOM_EDITS, **extra}.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "custom.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_miura_sim_runs_a_custom_design_through_the_controller(tmp_path: Path) -> None:
    """`miura --design F sim --time lockstep`: the rig is the file's kind; the controller's ik is the
    host model's ik of that design (not of the packaged one), and the servos answer at their new ids."""
    import math

    import numpy as np

    from miura.client import Client
    from miura.config_sync import design_to_config
    from miura.model import kinematics
    from miura.model.design import load_design
    from miura.transport import open_transport

    path = custom_design_file(tmp_path)
    design, packaged = load_design(path), load_design(None, kind="continuum")
    proc, port = start_sim("--design", str(path), "sim", "--time", "lockstep")
    try:
        c = Client(open_transport("lockstep:" + port))
        try:
            c.connect()
            held = c.request("config_get")
            assert (held["m"], held["beta_max"], held["pulley_r"], held["beta_rest"]) == (10, 110, 55, 55.5)
            assert [s["servo_id"] for s in held["servos"]] == [7, 9]
            assert held["a1"] == pytest.approx(design_to_config(design)["a1"], abs=1e-6)
            xs, ys = np.meshgrid(np.linspace(-100.0, 100.0, 5), np.linspace(40.0, 200.0, 5))
            b1, b2, status = kinematics.ik_array(design, xs.ravel(), ys.ravel())
            compared = differs = 0
            for x, y, h1, h2, st in zip(xs.ravel(), ys.ravel(), b1, b2, status):
                if st != 0:
                    continue
                f1, f2 = c.ik(0, float(x), float(y))
                assert (f1, f2) == pytest.approx((math.degrees(h1), math.degrees(h2)), abs=2e-3), (x, y)
                compared += 1
                try:
                    p1, _ = kinematics.ik(packaged, float(x), float(y))
                    differs += abs(math.degrees(p1) - f1) > 0.1
                except kinematics.Unreachable:
                    differs += 1
            assert compared >= 5 and differs == compared  # m = 10 changes every pose
            st = c.status()
            assert sorted(s["id"] for s in st["servos"]) == [7, 9] and all(s["online"] for s in st["servos"]), st["servos"]
            c.enable()
            c.move(0, 20.0, 150.0, ms=400)
            st = c.wait_settled(timeout=10.0)  # ZP feedback lags the trajectory by a bus round
            assert st["state"] == "idle"
            assert (st["segs"][0]["x"], st["segs"][0]["y"]) == pytest.approx((20.0, 150.0), abs=0.5)
        finally:
            c.t.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    assert proc.returncode == 0


def test_miura_sim_refuses_an_invalid_design_naming_the_parameter(tmp_path: Path,
                                                                   capsys: pytest.CaptureFixture[str]) -> None:
    bad = custom_design_file(tmp_path, **{"beta_min_deg = 5.0": "beta_min_deg = 115.0"})
    code, out, err = run(capsys, "--design", str(bad), "sim", "--time", "lockstep")
    assert code == 2 and out == "" and "'beta_max'" in err and "folding range is empty" in err


def test_miura_sim_refuses_a_design_of_another_rig(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = custom_design_file(tmp_path)
    code, out, err = run(capsys, "--design", str(path), "sim", "--rig", "gripper", "--time", "lockstep")
    assert code == 2 and out == "" and "--rig gripper" in err and "continuum" in err
    code, _, err = run(capsys, "--design", str(path), "sim", "--servo", "sts", "--time", "lockstep")
    assert code == 2 and "zp servo bus" in err


def test_config_push_sets_and_checks_the_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = custom_design_file(tmp_path)
    code, out, err = run(capsys, "--port", "sim:continuum", "--design", str(path), "--json", "config", "push")
    assert code == 0, err
    held = json.loads(out)
    assert held["m"] == 10 and held["beta_max"] == 110 and [s["servo_id"] for s in held["servos"]] == [7, 9]


def test_config_push_names_the_field_the_controller_does_not_hold(tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A controller that acknowledges config_set but keeps m = 8: exit 2 naming m."""
    from miura.client import Client
    from miura.transport import open_transport
    from peers import TcpPeer

    held = Client(open_transport("sim:continuum"))
    held.connect()
    stock = {k: v for k, v in held.request("config_get").items() if k not in ("id", "ok")}
    held.t.close()

    def handler(line: bytes) -> bytes:
        req = json.loads(line)
        body: dict[str, object] = {"id": req["id"], "ok": True}
        if req["cmd"] == "hello":
            body.update(proto=1, minor=1, fw="peer", segments=1, max_line=256, kind="continuum")
        if req["cmd"] == "config_get":
            body.update(stock)
        return json.dumps(body).encode() + b"\n"

    peer = TcpPeer(handler)
    try:
        code, _, err = run(capsys, "--port", peer.url, "--design", str(custom_design_file(tmp_path)), "config", "push")
    finally:
        peer.close()
    assert code == 2 and "config field 'm'" in err and "holds 8" in err


def test_config_push_swaps_servo_ids(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """ids 1 <-> 2: each config_set alone would give two servos one id; the push goes through a free id."""
    path = custom_design_file(tmp_path, **{"id = 7\n": "id = 2\n", "id = 9\n": "id = 1\n"})
    code, out, err = run(capsys, "--port", "sim:continuum", "--design", str(path), "--json", "config", "push")
    assert code == 0, err
    assert [s["servo_id"] for s in json.loads(out)["servos"]] == [2, 1]


def test_config_push_a_custom_gripper(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Routing, beta_rest, base radius and servo zeros of a gripper reach the controller; its finger
    bend at rest follows the new beta_rest."""
    from miura.model.design import default_design_text

    text = default_design_text("gripper")
    for old, new in (("base_radius_mm = 60.0", "base_radius_mm = 45.5"), ("beta_rest_deg = 60.0", "beta_rest_deg = 70.25"),
                     ("id = 3\n", "id = 12\n"), ("zero_deg = 0.0", "zero_deg = 10.5")):
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "g.toml"
    path.write_text(text, encoding="utf-8")
    code, out, err = run(capsys, "--port", "sim:gripper", "--design", str(path), "--json", "config", "push")
    assert code == 0, err
    held = json.loads(out)
    assert (held["base_radius"], held["beta_rest"], held["routing"]) == (45.5, 70.25, "antagonistic")
    assert [s["servo_id"] for s in held["servos"]] == [1, 2, 12] and held["servos"][0]["q0"] == 10.5


def test_miura_sim_real_time_configures_the_native_program(tmp_path: Path) -> None:
    """--time real: the miura_sil program boots with the packaged defaults; `miura sim` configures
    it to the design over its pty before printing the port."""
    path = custom_design_file(tmp_path)
    proc, port = start_sim("--design", str(path), "sim", timeout=120)
    try:
        cli = [sys.executable, "-m", "miura", "--port", port, "--json"]
        r = subprocess.run([*cli, "config", "get"], capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        held = json.loads(r.stdout)
        assert (held["m"], held["beta_max"], [s["servo_id"] for s in held["servos"]]) == (10, 110, [7, 9])
        r = subprocess.run([*cli, "status"], capture_output=True, text=True, timeout=30)
        assert all(s["online"] for s in json.loads(r.stdout)["servos"])
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    assert proc.returncode == 0


@pytest.mark.parametrize("target", ["native", "qemu"])
def test_miura_sim_announces_its_port_once_enable_is_accepted(target: str) -> None:
    """The first request a user sends after `port:` may be `enable`: it must not be refused for
    a rig still starting (servos not yet heard from)."""
    from miura.client import Client
    from miura.sim.emulated import qemu_path
    from miura.transport import open_transport

    if target == "qemu" and qemu_path() is None:
        pytest.skip("qemu-system-arm is not installed (apt: qemu-system-arm)")
    proc, port = start_sim("sim", "--target", target, timeout=120)
    try:
        client = Client(open_transport(port), timeout=2.0)
        try:
            client.enable()  # at once: no connect, no status poll first
            assert client.status()["enabled"] is True
        finally:
            client.t.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    assert proc.returncode == 0
