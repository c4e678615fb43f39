"""Calibration end to end on the simulated controller: sweep trial -> fit -> push -> validation, and the CLI."""

from __future__ import annotations

import json
import math
import signal
from pathlib import Path

import numpy as np
import pytest

from miura.calibration import design_file, sim_proof
from miura.cli.main import main
from miura.model.design import load_design
from miura.runlog import RunLog

from sim_program import start_sim


@pytest.fixture(scope="module")
def proof(tmp_path_factory: pytest.TempPathFactory) -> sim_proof.Proof:
    db = tmp_path_factory.mktemp("cal") / "runs.sqlite"
    return sim_proof.run(db, seed=2, sweep_poses=30, validation_poses=16)


def test_calibration_halves_the_tip_error_and_finds_the_plant(proof: sim_proof.Proof) -> None:
    assert proof.before.rms > 1.0  # the seeded rig is visibly off its design
    assert proof.ratio <= 0.5, (proof.before.rms, proof.after.rms)
    assert len(proof.before.target) == len(proof.after.target) == 16
    # The same fresh poses: the targets move only as much as the calibrated model moves them.
    assert np.abs(proof.after.target - proof.before.target).max() < 10.0
    assert np.all(np.abs(proof.z) < 3.0), dict(zip(proof.fit.names, proof.z))
    # The controller now holds the fitted values: r_d in its crease, the zeros, one pulley radius.
    assert proof.calibrated.r_d == pytest.approx(float(proof.fit.rig.r_d), abs=1e-4)
    assert [s.zero_deg for s in proof.calibrated.servos] == pytest.approx(list(proof.fit.rig.zero_deg), abs=1e-6)
    assert proof.fit.after["rms_mm"] < proof.fit.before["rms_mm"] / 3


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_fit_cli_writes_a_design_that_config_push_puts_on_a_controller(
        proof: sim_proof.Proof, tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]) -> None:
    db = next(p for p in tmp_path_factory.getbasetemp().glob("cal*/runs.sqlite"))
    out = tmp_path_factory.mktemp("out") / "cal.toml"
    run = str(proof.sweep_run)
    # The stretch is fitted but no controller holds it: refused by name unless recorded.
    code, _, err = _run(capsys, "calibrate", "fit", run, "--db", str(db), "--params", sim_proof.PARAMS,
                        "--out", str(out))
    assert code == 2 and "stretch" in err and "--record stretch" in err and not out.exists()
    code, text, _ = _run(capsys, "--json", "calibrate", "fit", run, "--db", str(db), "--params", sim_proof.PARAMS,
                         "--record", "stretch", "--out", str(out))
    assert code == 0
    body = json.loads(text)
    assert body["params"]["r_d"]["value"] == pytest.approx(float(proof.fit.value[0]))
    assert body["after"]["rms_mm"] < body["before"]["rms_mm"]
    assert {c["a"] for c in body["correlation"]} <= set(body["params"])
    cal = load_design(out)
    assert cal == proof.calibrated
    table = design_file.read_calibration(out)
    assert table is not None and table["runs"] == [run] and table["recorded"][0] == "stretch"
    code, text, err = _run(capsys, "--port", "sim:continuum", "--design", str(out), "--json", "config", "push")
    assert code == 0, err
    held = json.loads(text)
    assert [s["q0"] for s in held["servos"]] == pytest.approx([s.zero_deg for s in cal.servos], abs=1e-6)
    assert held["a0"] == pytest.approx(cal.crease.a0, abs=1e-6)


def test_fit_cli_refuses_what_the_samples_cannot_determine(
        proof: sim_proof.Proof, tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str]) -> None:
    db = next(p for p in tmp_path_factory.getbasetemp().glob("cal*/runs.sqlite"))
    code, _, err = _run(capsys, "calibrate", "fit", str(proof.sweep_run), "--db", str(db), "--params", "mh,zero")
    assert code == 2 and "mh" in err and "not determined" in err
    code, _, err = _run(capsys, "calibrate", "fit", "999", "--db", str(db))
    assert code == 2 and "999" in err
    with RunLog(db) as log:
        assert log.run(proof.sweep_run).kind == "calibration-sweep"


def test_sweep_trial_from_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "runs.sqlite"
    code, text, err = _run(capsys, "--port", "sim:continuum", "--json", "trial", "calibration-sweep", "--poses", "9",
                           "--method", "grid", "--ms", "200", "--settle-s", "0", "--db", str(db))
    assert code == 0, err
    summary = json.loads(text)
    assert summary["samples"] == 9 and summary["rms_error_mm"] > 0
    with RunLog(db) as log:
        samples = log.samples(summary["run"])
    betas = np.array([s.target["beta_deg"] for s in samples])
    assert len(np.unique(betas[:, 0].round(6))) == 3 and len(np.unique(betas[:, 1].round(6))) == 3
    code, _, err = _run(capsys, "--port", "sim:gripper", "trial", "calibration-sweep", "--poses", "0",
                        "--db", str(db))
    assert code == 2 and "--poses" in err
    code, _, err = _run(capsys, "--port", "sim:gripper", "trial", "calibration-sweep", "--via", "move",
                        "--db", str(db))
    assert code == 2 and "bend" in err


def test_calibrate_zeros_takes_the_held_pose_as_rest(capsys: pytest.CaptureFixture[str]) -> None:
    proc, port = start_sim("sim", "--rig", "continuum", "--time", "lockstep")
    try:
        cli = ["--port", "lockstep:" + port, "--json"]
        assert _run(capsys, *cli, "enable")[0] == 0
        code, out, err = _run(capsys, *cli, "beta", "0", "64", "62", "--ms", "300", "--wait")
        assert code == 0, err
        pos = {s["id"]: s["pos"] for s in json.loads(out)["status"]["servos"]}
        assert all(abs(p) > 3 for p in pos.values())  # away from the design's zeros (0 deg)
        code, out, err = _run(capsys, *cli, "calibrate", "zeros", "--seg", "0")
        assert code == 0, err
        zeros = {z["servo_id"]: z["q0"] for z in json.loads(out)["zeros"]}
        assert zeros.keys() == pos.keys()
        for sid, q in pos.items():
            assert math.isclose(zeros[sid], q, abs_tol=0.2), (zeros, pos)
        code, out, _ = _run(capsys, *cli, "status")
        assert json.loads(out)["segs"][0]["beta"] == pytest.approx([60.0, 60.0], abs=0.01)  # now the rest pose
        assert _run(capsys, *cli, "calibrate", "zeros", "--seg", "5")[0] == 2
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
