"""The planning pipeline on the continuum bench: waypoints, limits, refusals, commands, CLI."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

from miura.cli.main import main
from miura.model.design import Design, load_design
from miura.model.kinematics import fk
from miura.planning.paths import arc, arc_through, line
from miura.planning.plan import Limits, PlanError, beta_commands, plan_path
from miura.planning.waypoints import PathUnreachable, solve_path

RTOL = 1e-7


@pytest.fixture(scope="module")
def bench() -> Design:
    return load_design(None, kind="continuum")


def rates(q: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v = np.diff(q, axis=0) / tau[:, None]
    vv = np.vstack([np.zeros((1, q.shape[1])), v, np.zeros((1, q.shape[1]))])
    tt = np.concatenate([[0.0], tau, [0.0]])
    return v, np.diff(vv, axis=0) / (0.5 * (tt[:-1] + tt[1:]))[:, None]


PATHS = {
    "line": line((0.0, 150.0), (60.0, 110.0), 60),
    "arc": arc((0.0, 120.0), 40.0, 0.0, 180.0, 80),
    "through": arc_through((-50.0, 100.0), (0.0, 170.0), (50.0, 100.0), 40),
}


@pytest.mark.parametrize("name", sorted(PATHS))
def test_fk_of_every_waypoint_is_its_path_point(bench: Design, name: str) -> None:
    path = PATHS[name]
    plan = plan_path(bench, path)
    tip = fk(bench, plan.beta1, plan.beta2)
    assert np.max(np.hypot(tip.x - path.x, tip.y - path.y)) < 1e-9


@pytest.mark.parametrize("name", sorted(PATHS))
def test_folding_angle_limits_hold_at_every_step(bench: Design, name: str) -> None:
    lim = Limits(vmax_deg_s=30.0, amax_deg_s2=50.0)
    plan = plan_path(bench, PATHS[name], lim)
    q = np.degrees(np.column_stack([plan.beta1, plan.beta2]))
    v, acc = rates(q, plan.tau)
    assert np.abs(v).max() <= 30.0 * (1 + RTOL)
    assert np.abs(acc).max() <= 50.0 * (1 + RTOL)
    # and they bind: the plan is not just slow
    assert np.abs(v).max() > 0.95 * 30.0 or np.abs(acc).max() > 0.95 * 50.0
    assert np.all(np.diff(plan.t) > 0.0) and plan.t[0] == 0.0


def test_finer_sampling_converges_instead_of_slowing_down(bench: Design) -> None:
    # The discrete limits tend to the continuous ones as the samples get finer, so the duration
    # must settle (a continuous phase-plane solution of this arc gives 2.0827 s), not drift up.
    durations = [plan_path(bench, arc((0.0, 120.0), 40.0, 0.0, 180.0, n)).duration for n in (40, 200, 1000)]
    assert max(durations) - min(durations) < 0.005 * min(durations)


def test_tendon_limits_hold_as_well(bench: Design) -> None:
    lim = Limits(vmax_deg_s=90.0, amax_deg_s2=400.0, tendon_vmax_mm_s=20.0, tendon_amax_mm_s2=40.0)
    plan = plan_path(bench, PATHS["arc"], lim)
    lengths = np.column_stack([2.0 * bench.mh * np.sin(plan.beta1 / 2.0), 2.0 * bench.mh * np.sin(plan.beta2 / 2.0)])
    v, acc = rates(lengths, plan.tau)
    assert np.abs(v).max() <= 20.0 * (1 + RTOL) and np.abs(acc).max() <= 40.0 * (1 + RTOL)
    assert np.abs(v).max() > 0.95 * 20.0  # the tendons, not the folding angles, set the pace here
    slower = plan_path(bench, PATHS["arc"], Limits(vmax_deg_s=90.0, amax_deg_s2=400.0))
    assert plan.duration > slower.duration


def test_path_leaving_the_workspace_is_refused_where_it_leaves(bench: Design) -> None:
    # Straight up the axis: the tube's full length is 2 m h sin(60 deg) = 207.8 mm.
    path = line((0.0, 150.0), (0.0, 250.0), 100)
    with pytest.raises(PathUnreachable) as info:
        plan_path(bench, path)
    exc = info.value
    full = 2.0 * bench.mh * math.sin(bench.beta_max / 2.0)
    # 1 mm samples, each stretch checked at 1/8 mm: the exit lies between samples 57 and 58,
    # and the point reported is the first check point past the tube's full length.
    assert exc.index == math.floor(full - 150.0) and exc.between
    assert exc.x == 0.0 and full < exc.y <= full + 1.0 / 8.0
    assert exc.limit == "beta1_above_max"
    assert f"between samples {exc.index} and {exc.index + 1}" in str(exc) and "beta1_above_max" in str(exc)
    # With samples on the check grid the first failing sample itself is named.
    coarse = line((0.0, 150.0), (0.0, 250.0), 50)
    with pytest.raises(PathUnreachable) as info2:
        plan_path(bench, coarse)
    assert info2.value.index == 29 and not info2.value.between and info2.value.y == 208.0


def test_gap_between_coarse_samples_is_found(bench: Design) -> None:
    # Both ends inside, the middle through the notch between the side lobe and the axis
    # (at y = 40 mm, -70 <= x <= -20 is out of reach).
    path = line((-75.0, 40.0), (0.0, 40.0), 1)
    for x in (-75.0, 0.0):
        assert len(solve_path(bench, line((x, 40.0), (x, 40.0), 1)).beta1) == 1  # the ends are fine
    with pytest.raises(PathUnreachable) as info:
        plan_path(bench, path)
    assert info.value.between and info.value.index == 0
    assert -75.0 < info.value.x < 0.0 and info.value.y == 40.0


def test_zero_length_path_is_one_waypoint_and_no_command(bench: Design) -> None:
    plan = plan_path(bench, line((20.0, 150.0), (20.0, 150.0), 50))
    assert len(plan.beta1) == 1 and plan.duration == 0.0
    assert beta_commands(plan) == []
    start = beta_commands(plan, include_start=True)
    assert len(start) == 1 and start[0].ms is None and "ms" not in start[0].request()


def test_commands_play_the_waypoints(bench: Design) -> None:
    plan = plan_path(bench, PATHS["line"])
    cmds = beta_commands(plan, seg=0)
    assert len(cmds) == len(plan.beta1) - 1
    assert np.allclose([c.beta1_deg for c in cmds], np.degrees(plan.beta1[1:]))
    assert np.allclose([c.beta2_deg for c in cmds], np.degrees(plan.beta2[1:]))
    ms = np.array([c.ms for c in cmds])
    assert np.all(ms >= plan.tau * 1000.0 - 1e-6) and np.all(ms < plan.tau * 1000.0 + 1.0)
    req = cmds[0].request()
    assert req["cmd"] == "beta" and req["seg"] == 0 and len(req["beta"]) == 2 and isinstance(req["ms"], int)


def test_commands_validate_against_the_protocol_schema(bench: Design) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    schema_file = Path(__file__).resolve().parents[2] / "protocol" / "schema" / "beta.request.json"
    schema = json.loads(schema_file.read_text(encoding="utf-8"))
    plan = plan_path(bench, PATHS["through"])
    cmds = beta_commands(plan, seg=0, include_start=True)
    for c in cmds:
        jsonschema.validate(c.request(), schema)
    bad = dict(cmds[1].request(), ms=-1)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


def test_gripper_and_bad_segment_are_refused(bench: Design) -> None:
    with pytest.raises(PlanError, match="one degree"):
        plan_path(load_design(), PATHS["line"])
    with pytest.raises(PlanError, match="positive"):
        Limits(vmax_deg_s=0.0)


def test_cli_json_csv_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str], bench: Design) -> None:
    png = tmp_path / "plan.png"
    code = main(["plan", "line", "--from=-20,140", "--to", "40,120", "--steps", "20", "--json", "--plot", str(png)])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["ok"] and len(out["waypoints"]) == 21 and len(out["commands"]) == 20
    w = out["waypoints"][7]
    tip = fk(bench, math.radians(w["beta1_deg"]), math.radians(w["beta2_deg"]))
    assert math.isclose(tip.x, w["x_mm"], abs_tol=1e-6) and math.isclose(tip.y, w["y_mm"], abs_tol=1e-6)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    assert main(["plan", "arc", "--center", "0,120", "--radius", "30", "--start", "0", "--end", "90", "--csv"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert len(rows) == 51
    r = np.hypot(np.array([float(x["x_mm"]) for x in rows]), np.array([float(x["y_mm"]) for x in rows]) - 120.0)
    assert np.allclose(r, 30.0, atol=1e-6)
    assert np.all(np.diff([float(x["t_s"]) for x in rows]) > 0.0)


def test_cli_refusal_exits_2_and_names_the_limit(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--json", "plan", "line", "--from", "0,150", "--to", "0,250"]) == 2
    cap = capsys.readouterr()
    err = json.loads(cap.out)
    assert err["ok"] is False and err["limit"] == "beta1_above_max" and err["index"] == 29
    assert "beta1_above_max" in cap.err
    assert main(["--design", "gripper", "plan", "line", "--from", "0,150", "--to", "0,160"]) == 2
    assert "one degree of freedom" in capsys.readouterr().err


def test_cli_arc_through_three_points(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "arc", "--from=-50,100", "--through", "0,170", "--to", "50,100", "--steps", "30", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    w = out["waypoints"]
    assert (w[0]["x_mm"], w[0]["y_mm"]) == pytest.approx((-50.0, 100.0)) and (w[-1]["x_mm"], w[-1]["y_mm"]) == pytest.approx((50.0, 100.0))
    assert max(p["y_mm"] for p in w) == pytest.approx(170.0, abs=0.5)  # passes over the via point
    assert main(["plan", "arc", "--through", "0,170", "--to", "50,100"]) == 2  # --from missing
