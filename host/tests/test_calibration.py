"""The calibration library on synthetic samples: the as-built model, the fit, its refusals, the design file."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from miura.calibration import design_file, params, poses, truth
from miura.calibration.fit import FitError, fit, residuals
from miura.calibration.samples import Samples, servo_angles
from miura.model import as_built, gripper, kinematics, tendon
from miura.model.as_built import AsBuilt
from miura.model.design import Design, load_design
from miura.sim.as_built import seeded

NOISE_MM = 0.1


def _samples(design: Design, rig: AsBuilt, n: int, seed: int, noise: float = NOISE_MM) -> Samples:
    rng = np.random.default_rng(seed)
    pts = poses.sweep(design, n, "lhs", seed=seed)
    seg = np.arange(n, dtype=np.int64) % design.segments
    if design.kind == "gripper":
        q = np.array([servo_angles(design, int(j), theta=float(p[0])) for j, p in zip(seg, pts)])
    else:
        q = np.array([servo_angles(design, int(j), beta=(float(p[0]), float(p[1]))) for j, p in zip(seg, pts)])
    tip = as_built.tips(design, rig, seg, q) + rng.normal(0.0, noise, (n, 2))
    return Samples(design, seg, q, tip)


@pytest.mark.parametrize("kind", ["continuum", "gripper"])
def test_nominal_rig_is_the_design_model(kind: str) -> None:
    d = load_design(kind=kind)
    rig = AsBuilt.nominal(d)
    pts = poses.sweep(d, 40, "lhs", seed=2)
    for k, p in enumerate(pts):
        j = k % d.segments
        if kind == "gripper":
            q = servo_angles(d, j, theta=float(p[0]))
            b1, b2 = gripper.finger_bend_pose(d, float(p[0]))
        else:
            q = servo_angles(d, j, beta=(float(p[0]), float(p[1])))
            b1, b2 = float(p[0]), float(p[1])
            sv = d.servo(j, 1)
            assert tendon.beta_from_servo_deg(d, sv, float(q[d.servos.index(sv)])) == pytest.approx(b1, abs=1e-12)
        want = kinematics.fk(d, b1, b2)
        got = as_built.tips(d, rig, np.array([j]), q[None, :])[0]
        assert got == pytest.approx((want.x, want.y), abs=1e-9)


def test_stretch_lengthens_the_arc_and_takes_bend_from_the_loaded_side() -> None:
    d = load_design(kind="continuum")
    q = servo_angles(d, 0, beta=(math.radians(40), math.radians(100)))[None, :]
    seg = np.array([0])
    b_free = as_built.segment_betas(d, AsBuilt.nominal(d), 0, q)
    b_str = as_built.segment_betas(d, dataclasses.replace(AsBuilt.nominal(d), stretch=2.0), 0, q)
    # Theta > 0: tendon 1 is the loaded one and gets longer (beta1 grows), tendon 2 is untouched
    # in length but the bend it sees is smaller.
    assert b_str[0][0] > b_free[0][0]
    fk_free = kinematics.fk(d, b_free[0], b_free[1])
    fk_str = kinematics.fk(d, b_str[0], b_str[1])
    assert abs(fk_str.theta[0]) < abs(fk_free.theta[0])
    assert fk_str.s[0] > fk_free.s[0]
    assert as_built.tips(d, AsBuilt.nominal(d), seg, q).shape == (1, 2)


def test_measuring_frame_round_trip() -> None:
    d = load_design(kind="continuum")
    rig = dataclasses.replace(AsBuilt.nominal(d), frame_x=3.0, frame_y=-2.0, frame_rot=math.radians(5))
    pts = np.array([[10.0, 100.0], [-30.0, 80.0]])
    assert as_built.from_measuring_frame(rig, as_built.to_measuring_frame(rig, pts)) == pytest.approx(pts)
    assert as_built.to_measuring_frame(rig, np.array([[0.0, 0.0]]))[0] == pytest.approx([3.0, -2.0])


@pytest.mark.parametrize("kind,plist,seed", [
    ("continuum", "r_d,zero,pulley,stretch,frame", 1),
    ("continuum", "r_d,zero,pulley,stretch,frame", 2),
    ("continuum", None, 3),
    ("gripper", "mh,r_d,zero,stretch,frame", 4),
])
def test_fit_finds_the_truth_within_three_standard_errors(kind: str, plist: str | None, seed: int) -> None:
    d = load_design(kind=kind)
    rig = seeded(d, seed=seed)
    if "frame" not in (plist or params.DEFAULTS[kind]):
        rig = dataclasses.replace(rig, frame_x=0.0, frame_y=0.0, frame_rot=0.0)
    s = _samples(d, rig, 60, seed)
    names = params.parse(d, plist)
    r = fit(s, names)
    want = truth.truth_values(d, rig, names)
    z = (r.value - want) / r.se
    assert np.all(np.abs(z) < 3.0), dict(zip(names, z))
    assert r.after["rms_mm"] < 2.0 * NOISE_MM < r.before["rms_mm"]
    assert r.after["rms_mm"] == pytest.approx(float(np.sqrt(np.mean(residuals(s, r.rig) ** 2))))
    assert r.corr.shape == (len(names), len(names))
    assert np.allclose(np.diag(r.corr), 1.0)
    assert all(-1.0 <= c <= 1.0 for _, _, c in r.pairs())


def test_mh_with_both_zeros_of_a_segment_is_refused_by_name() -> None:
    d = load_design(kind="continuum")
    s = _samples(d, seeded(d, seed=1), 40, 1)
    with pytest.raises(FitError) as e:
        fit(s, params.parse(d, "mh,r_d,zero"))
    assert e.value.param == "mh"
    assert "zero:1" in str(e.value) and "zero:2" in str(e.value)


def test_pulley_with_r_d_on_a_finger_is_refused_by_name() -> None:
    d = load_design(kind="gripper")
    s = _samples(d, seeded(d, seed=1), 30, 1)
    with pytest.raises(FitError) as e:
        fit(s, params.parse(d, "r_d,pulley,zero"))
    assert e.value.param in ("r_d", "pulley")
    assert ("pulley" if e.value.param == "r_d" else "r_d") in str(e.value)


def test_too_few_poses_and_unmeasured_segments_are_refused() -> None:
    d = load_design(kind="continuum")
    s = _samples(d, seeded(d, seed=1), 2, 1)
    with pytest.raises(FitError, match="too few"):
        fit(s, params.parse(d, "r_d,zero,pulley,stretch"))
    # The same pose many times is still one pose.
    one = Samples(d, np.zeros(10, dtype=np.int64), np.repeat(s.q_deg[:1], 10, axis=0), np.repeat(s.tip[:1], 10, axis=0))
    assert one.distinct_poses() == 1
    with pytest.raises(FitError, match="1 distinct pose"):
        fit(one, ("r_d", "stretch"))
    g = load_design(kind="gripper")
    gs = _samples(g, seeded(g, seed=1), 30, 1)
    only01 = Samples(g, gs.seg[gs.seg < 2], gs.q_deg[gs.seg < 2], gs.tip[gs.seg < 2])
    with pytest.raises(FitError) as e:
        fit(only01, params.parse(g, "mh,zero"))
    assert e.value.param == "zero:3"


def test_robust_loss_resists_outliers() -> None:
    d = load_design(kind="continuum")
    rig = dataclasses.replace(seeded(d, seed=5), frame_x=0.0, frame_y=0.0, frame_rot=0.0)
    s = _samples(d, rig, 60, 5)
    bad = s.tip.copy()
    bad[::10] += 15.0  # six gross mismeasurements
    s_bad = dataclasses.replace(s, tip=bad)
    names = params.parse(d, None)
    want = np.array(truth.truth_values(d, rig, names))
    plain = fit(s_bad, names)
    robust = fit(s_bad, names, loss="soft_l1", f_scale_mm=0.3)
    err_plain = np.abs((plain.value - want) / robust.se)
    err_robust = np.abs((robust.value - want) / robust.se)
    assert err_robust.max() < 4.0 < err_plain.max()


def test_parameter_lists() -> None:
    d = load_design(kind="continuum")
    assert params.parse(d, "zero,frame") == ("zero:1", "zero:2", "frame_x", "frame_y", "frame_rot")
    for bad, name in (("mh,mh", "mh"), ("zero:7", "zero:7"), ("wobble", "wobble"), ("pulley,scale:1", "pulley"), ("", "params")):
        with pytest.raises(params.ParamError) as e:
            params.parse(d, bad)
        assert e.value.param == name


def test_calibrated_design_round_trips_and_refuses_what_a_controller_cannot_hold(tmp_path: object) -> None:
    from pathlib import Path

    d = load_design(kind="continuum")
    rig = seeded(d, seed=1)
    s = _samples(d, rig, 50, 1)
    names = params.parse(d, "r_d,zero,pulley,stretch,frame")
    r = fit(s, names)
    with pytest.raises(params.ParamError) as e:
        design_file.calibrated_design(d, r)
    assert e.value.param == "stretch"
    cal = design_file.calibrated_design(d, r, frozenset({"stretch"}))
    assert cal.r_d == pytest.approx(r.rig.r_d, abs=1e-4)
    assert cal.mh == pytest.approx(d.mh, abs=1e-4)
    assert cal.pulley_radius == pytest.approx(d.pulley_radius * r.rig.scale[0], abs=1e-4)
    assert [sv.zero_deg for sv in cal.servos] == pytest.approx(list(r.rig.zero_deg), abs=1e-6)
    table = design_file.calibration_table(r, ("7",), d, frozenset({"stretch"}))
    path = Path(str(tmp_path)) / "cal.toml"
    path.write_text(design_file.design_toml(cal, table))
    assert load_design(path) == cal
    back = design_file.read_calibration(path)
    assert back is not None and back["runs"] == ["7"] and back["from_design"] == d.name
    assert back["fit"]["zero:1"]["se"] == pytest.approx(float(r.se[1]))
    assert "stretch" in back["recorded"] and "stretch" not in back["held"]
    assert back["rms_after_mm"] < back["rms_before_mm"]
    scaled = fit(s, params.parse(d, "r_d,zero,scale,stretch"))
    with pytest.raises(params.ParamError) as e:
        design_file.calibrated_design(d, scaled, frozenset({"stretch"}))
    assert e.value.param == "scale:1"


def test_mh_and_r_d_become_crease_lengths() -> None:
    g = load_design(kind="gripper")
    rig = seeded(g, seed=2)
    s = _samples(g, dataclasses.replace(rig, frame_x=0.0, frame_y=0.0, frame_rot=0.0), 40, 2)
    r = fit(s, params.parse(g, "mh,r_d,zero,stretch"))
    cal = design_file.calibrated_design(g, r, frozenset({"stretch"}))
    assert cal.mh == pytest.approx(r.rig.mh, abs=1e-3)
    assert cal.r_d == pytest.approx(r.rig.r_d, abs=1e-4)
    assert cal.crease.a0 + cal.crease.b0 == pytest.approx(g.crease.a0 + g.crease.b0, abs=1e-4)


@pytest.mark.parametrize("method", poses.METHODS)
def test_sweep_poses_cover_the_range(method: str) -> None:
    d = load_design(kind="continuum")
    p = poses.sweep(d, 25, method, seed=3)
    assert p.shape == (25, 2)
    lo, hi = d.beta_min, d.beta_max
    assert np.all(p > lo) and np.all(p < hi)
    # Every fifth of the range of each angle holds poses.
    for k in range(2):
        assert len(np.unique(np.floor((p[:, k] - lo) / (hi - lo) * 5))) == 5
    assert len({tuple(r) for r in p.tolist()}) == 25
    g = load_design(kind="gripper")
    assert poses.sweep(g, 7, method).shape == (7, 1)


def test_the_simulated_plant_runs_the_as_built_rig() -> None:
    from miura.sim.plant import Imperfections
    from miura.sim.world import World, WorldConfig

    d = load_design(kind="continuum")
    rig = seeded(d, seed=4)
    world = World(WorldConfig(rig="continuum", as_built=rig, imperfections=Imperfections(noise_mm=0.0)))
    q = servo_angles(d, 0, beta=(math.radians(45), math.radians(95)))
    for s, angle in zip(d.servos, q):
        world.bus.servos[s.id].angle = float(angle)
    world.plant.update()
    true_tip = as_built.tips(d, rig, np.array([0]), q[None, :], measured=False)[0]
    assert world.plant.tip(0) == pytest.approx(tuple(true_tip), abs=1e-9)
    assert world.plant.measure_tip(0) == pytest.approx(tuple(as_built.tips(d, rig, np.array([0]), q[None, :])[0]))
    # Not the design's own tip: the rig is off by millimetres.
    nominal = kinematics.fk(d, math.radians(45), math.radians(95))
    assert math.hypot(true_tip[0] - nominal.x, true_tip[1] - nominal.y) > 0.5


def test_a_calibration_entry_must_be_a_table(tmp_path: object) -> None:
    from pathlib import Path

    from miura.model.design import DesignError, default_design_text

    path = Path(str(tmp_path)) / "bad.toml"
    path.write_text("calibration = 3\n" + default_design_text("continuum"))
    with pytest.raises(DesignError) as e:
        load_design(path)
    assert e.value.param == "calibration"
