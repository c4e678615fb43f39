"""Forward/inverse kinematics of one segment (model.md sections 3 and 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.constants import BOUNDARY_TOL_RAD
from miura.model.design import Design, load_design
from miura.model.kinematics import (
    FK_SCRATCH_ROWS,
    IkStatus,
    Unreachable,
    check_betas,
    fk,
    fk_xy_into,
    ik,
    ik_array,
    theta_limit,
)

TOL = BOUNDARY_TOL_RAD


@pytest.fixture(scope="module")
def d() -> Design:
    return load_design()


@pytest.fixture(scope="module")
def box(d: Design) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    b = rng.uniform(d.beta_min, d.beta_max, (2, 200_000))
    return b[0], b[1]


def test_fk_matches_the_kappa_forms(d: Design, box: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = box
    tip = fk(d, b1, b2)
    s1, s2 = np.sin(b1 / 2), np.sin(b2 / 2)
    s = d.mh * (s1 + s2)
    theta = d.mh * (s2 - s1) / d.r_d
    kappa = theta / s
    np.testing.assert_allclose(tip.s, s, rtol=1e-14)
    np.testing.assert_allclose(tip.theta, theta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(tip.kappa, kappa, rtol=1e-12, atol=1e-15)
    far = np.abs(theta) > 1e-3  # where the printed forms are well-conditioned
    np.testing.assert_allclose(tip.x[far], ((1 - np.cos(theta)) / kappa)[far], rtol=1e-10)
    np.testing.assert_allclose(tip.y[far], (np.sin(theta) / kappa)[far], rtol=1e-10)


def test_fk_ik_round_trip_over_the_workspace(d: Design, box: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = box
    tip = fk(d, b1, b2)
    r1, r2, status = ik_array(d, tip.x, tip.y)
    assert np.all(status == IkStatus.ok)
    np.testing.assert_allclose(r1, b1, atol=1e-11)
    np.testing.assert_allclose(r2, b2, atol=1e-11)
    back = fk(d, r1, r2)
    np.testing.assert_allclose(back.x, tip.x, atol=1e-9)
    np.testing.assert_allclose(back.y, tip.y, atol=1e-9)


def test_round_trip_on_a_plane_grid(d: Design) -> None:
    # Targets laid over the plane, not sampled from FK: every reachable one comes back.
    x, y = np.meshgrid(np.linspace(-220, 220, 401), np.linspace(-120, 230, 351))
    b1, b2, status = ik_array(d, x, y)
    ok = status == IkStatus.ok
    assert 0.05 < ok.mean() < 0.6
    assert np.all(np.isnan(b1[~ok])) and np.all(np.isfinite(b1[ok]))
    assert np.all((b1[ok] >= d.beta_min) & (b1[ok] <= d.beta_max))
    back = fk(d, b1[ok], b2[ok])
    np.testing.assert_allclose(back.x, x[ok], atol=1e-9)
    np.testing.assert_allclose(back.y, y[ok], atol=1e-9)
    # Every refusal carries a real limit code, and the grid meets most of them.
    codes = set(np.unique(status[~ok]).tolist())
    assert codes <= {int(c) for c in IkStatus if c}
    assert {IkStatus.theta_max, IkStatus.s1_above_1, IkStatus.beta1_below_min} <= codes


def test_straight_tube_is_exact(d: Design) -> None:
    b = np.linspace(d.beta_min, d.beta_max, 1001)
    tip = fk(d, b, b)
    assert np.all(tip.x == 0.0) and np.all(tip.theta == 0.0) and np.all(tip.kappa == 0.0)
    np.testing.assert_array_equal(tip.y, tip.s)
    np.testing.assert_allclose(tip.s, d.tube_length(b), rtol=1e-15)
    r1, r2, status = ik_array(d, np.zeros_like(b), tip.y)
    assert np.all(status == 0)
    np.testing.assert_array_equal(r1, r2)
    np.testing.assert_allclose(r1, b, atol=1e-12)


def test_continuity_near_theta_zero(d: Design) -> None:
    b = 1.0
    # Offsets down to an ulp of beta: the smallest non-zero Theta that folding angles can give.
    delta = np.concatenate([-np.logspace(-16, -3, 400), [0.0], np.logspace(-16, -3, 400)])
    b2 = b + delta
    tip = fk(d, np.full_like(delta, b), b2)
    assert np.all(np.isfinite(tip.x)) and np.all(np.isfinite(tip.y))
    # Series of x = s sin^2(u)/u and y = s sin(2u)/(2u) in u = Theta/2: no 0/0 anywhere.
    u = tip.theta / 2
    x_series = tip.s * (u - u**3 / 3 + 2 * u**5 / 45)
    y_series = tip.s * (1 - (2 * u) ** 2 / 6 + (2 * u) ** 4 / 120)
    np.testing.assert_allclose(tip.x, x_series, rtol=1e-12, atol=0)
    np.testing.assert_allclose(tip.y, y_series, rtol=1e-14)
    assert np.all(np.sign(tip.x) == np.sign(b2 - b))
    # And back: tiny lateral offsets give tiny, signed beta differences.
    x = np.concatenate([-np.logspace(-300, -6, 50), np.logspace(-300, -6, 50)])
    r1, r2, status = ik_array(d, x, np.full_like(x, 150.0))
    assert np.all(status == 0)
    # Below an ulp of beta the difference rounds to 0, but never to the wrong side.
    assert np.all(np.sign(r2 - r1) * np.sign(x) >= 0)
    assert np.sign(r2 - r1)[-1] == 1
    np.testing.assert_allclose(fk(d, r1, r2).x, x, atol=1e-12)


def test_mirror_symmetry_is_exact(d: Design, box: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = box
    a, m = fk(d, b1, b2), fk(d, b2, b1)
    np.testing.assert_array_equal(m.x, -a.x)
    np.testing.assert_array_equal(m.y, a.y)
    r1, r2, _ = ik_array(d, a.x, a.y)
    q1, q2, _ = ik_array(d, -a.x, a.y)
    np.testing.assert_array_equal(q1, r2)
    np.testing.assert_array_equal(q2, r1)


def test_sign_convention(d: Design, box: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = box
    tip = fk(d, b1, b2)
    assert np.array_equal(tip.x > 0, b2 > b1)
    assert np.array_equal(tip.theta > 0, b2 > b1)


def test_scalar_and_array_forms_agree(d: Design) -> None:
    f = fk(d, 0.4, 1.3)
    assert isinstance(f.x, float) and isinstance(f.kappa, float)
    arr = fk(d, np.array([0.4]), np.array([1.3]))
    assert arr.x.shape == (1,)
    assert (f.x, f.y, f.theta, f.s) == (arr.x[0], arr.y[0], arr.theta[0], arr.s[0])
    assert ik(d, f.x, f.y) == pytest.approx((0.4, 1.3), abs=1e-12)
    b = fk(d, np.array([[0.3], [0.9]]), np.array([0.5, 1.0, 1.5]))  # broadcasting
    assert b.x.shape == (2, 3)
    assert b.x[1, 2] == fk(d, 0.9, 1.5).x


def test_fk_xy_into_writes_the_buffers(d: Design, box: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = box[0][:4096], box[1][:4096]
    x, y = np.full(4096, np.nan), np.full(4096, np.nan)
    scratch = np.empty((FK_SCRATCH_ROWS, 4096))
    fk_xy_into(d, b1, b2, x, y, scratch)
    ref = fk(d, b1, b2)
    np.testing.assert_array_equal(x, ref.x)
    np.testing.assert_array_equal(y, ref.y)
    x2, y2 = np.empty(4096), np.empty(4096)
    fk_xy_into(d, b1, b2, x2, y2)
    np.testing.assert_array_equal(x2, x)
    np.testing.assert_array_equal(y2, y)


def _target(d: Design, b1_deg: float, b2_deg: float) -> tuple[float, float]:
    f = fk(d, math.radians(b1_deg), math.radians(b2_deg))
    return f.x, f.y


def _limit_targets(d: Design) -> dict[str, tuple[float, float]]:
    u = math.radians(45.0)  # Theta = 90 deg with a chord too short for it: S1 < 0
    short = 30.0
    u2 = math.radians(30.0)  # Theta = 60 deg with s = 220 mm: S2 > 1, S1 < 1
    c2 = 220.0 * math.sin(u2) / u2
    return {
        "origin": (0.0, 0.0),
        "behind_base": (0.0, -5.0),
        "theta_max": (-100.0, -10.0),
        "s1_below_0": (short * math.sin(u), short * math.cos(u)),
        "s1_above_1": (0.0, 300.0),
        "s2_below_0": (-short * math.sin(u), short * math.cos(u)),
        "s2_above_1": (c2 * math.sin(u2), c2 * math.cos(u2)),
        "beta1_below_min": _target(d, 3.0, 30.0),
        "beta1_above_max": (0.0, 230.0),
        "beta2_below_min": _target(d, 30.0, 3.0),
        "beta2_above_max": _target(d, 60.0, 130.0),
    }


def test_status_names_and_codes_are_the_firmware_enum() -> None:
    names = [
        "ok", "origin", "behind_base", "theta_max", "s1_below_0", "s1_above_1", "s2_below_0",
        "s2_above_1", "beta1_below_min", "beta1_above_max", "beta2_below_min", "beta2_above_max",
    ]  # fmt: skip
    assert [s.name for s in IkStatus] == names
    assert [int(s) for s in IkStatus] == list(range(12))


@pytest.mark.parametrize("limit", [s.name for s in IkStatus if s])
def test_each_limit_is_reported(d: Design, limit: str) -> None:
    x, y = _limit_targets(d)[limit]
    with pytest.raises(Unreachable) as err:
        ik(d, x, y)
    assert err.value.limit == limit
    assert limit in str(err.value)
    _, _, status = ik_array(d, np.array([x]), np.array([y]))
    assert status[0] == IkStatus[limit]


def test_messages_say_by_how_much(d: Design) -> None:
    with pytest.raises(Unreachable, match=r"beta1 = 3 deg, 2 deg below beta_min = 5 deg"):
        ik(d, *_target(d, 3.0, 30.0))
    # m h = 119.99991 mm (the design as the controller holds it): S1 = 300 / (2 m h) = 1.2500009.
    with pytest.raises(Unreachable, match=r"S1 = 1.25, 0.250001 above 1"):
        ik(d, 0.0, 300.0)


def test_theta_max_is_checked_first(d: Design) -> None:
    # Far beyond Theta_max the S and beta checks would fail too; theta_max must win.
    for ang in np.radians([140.0, 170.0, 179.0, -150.0]):
        with pytest.raises(Unreachable) as err:
            ik(d, 100 * math.sin(ang / 2), 100 * math.cos(ang / 2))
        assert err.value.limit == "theta_max"
    assert theta_limit(d) > d.theta_max


@pytest.mark.parametrize("side", [1, 2])
@pytest.mark.parametrize("which", ["min", "max"])
def test_tolerance_at_the_folding_limits(d: Design, side: int, which: str) -> None:
    limit = d.beta_min if which == "min" else d.beta_max
    outward = -1.0 if which == "min" else 1.0
    other = math.radians(60.0)
    for k, ok in ((-0.5, True), (0.0, True), (0.5, True), (2.0, False)):
        beta = limit + outward * k * TOL
        b1, b2 = (beta, other) if side == 1 else (other, beta)
        f = fk(d, b1, b2)
        if ok:
            got = ik(d, f.x, f.y)[side - 1]
            if k >= 0:  # on the limit or within tol outside: clamped exactly onto it
                assert got == limit or abs(got - limit) < 1e-12
                assert d.beta_min <= got <= d.beta_max
            else:
                assert got == pytest.approx(beta, abs=1e-12)
            assert check_betas(d, b1, b2)[side - 1] == pytest.approx(min(max(beta, d.beta_min), d.beta_max), abs=0)
        else:
            with pytest.raises(Unreachable) as err:
                ik(d, f.x, f.y)
            assert err.value.limit == f"beta{side}_{'below_min' if which == 'min' else 'above_max'}"
            with pytest.raises(Unreachable):
                check_betas(d, b1, b2)


def test_widest_pose_within_tolerance_is_clamped(d: Design) -> None:
    f = fk(d, d.beta_min - 0.5 * TOL, d.beta_max + 0.5 * TOL)
    assert abs(f.theta) > d.theta_max
    assert ik(d, f.x, f.y) == (d.beta_min, d.beta_max)
    f = fk(d, d.beta_min - 2 * TOL, d.beta_max + 2 * TOL)
    with pytest.raises(Unreachable) as err:
        ik(d, f.x, f.y)
    assert err.value.limit == "theta_max"


def test_nan_targets_are_refused(d: Design) -> None:
    _, _, status = ik_array(d, np.array([np.nan, 10.0]), np.array([100.0, np.nan]))
    assert np.all(status != 0)


def test_theta_max_is_the_extreme_pose(d: Design) -> None:
    assert fk(d, d.beta_min, d.beta_max).theta == pytest.approx(d.theta_max, rel=1e-14)
    assert fk(d, d.beta_max, d.beta_min).theta == pytest.approx(-d.theta_max, rel=1e-14)
    assert theta_limit(d) == pytest.approx(fk(d, d.beta_min - TOL, d.beta_max + TOL).theta, rel=1e-14)
