"""The trials' statistics against values computed by hand on fixed sample sets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.runlog import Sample
from miura.trials import stats
from miura.trials.kind import kind
from miura.trials.load import parse_masses


def test_positioning_by_hand() -> None:
    # x 49, 50, 52 and y 101, 99, 103 against (50, 100): mean (50.333.., 101), deviations from the
    # mean (-4/3, -1/3, 5/3) and (0, -2, 2): sample variances 14/6 and 4; max |dev| from the
    # theoretical point 2 and 3 mm: relative errors 4 % and 3 %.
    s = stats.positioning(np.array([[49.0, 101.0], [50.0, 99.0], [52.0, 103.0]]), (50.0, 100.0))
    assert s["runs"] == 3
    assert s["mean_mm"] == pytest.approx([151 / 3, 101.0])
    assert s["std_mm"] == pytest.approx([math.sqrt(7 / 3), 2.0])
    assert s["max_abs_dev_mm"] == pytest.approx([2.0, 3.0])
    assert s["relative_error_pct"] == pytest.approx([4.0, 3.0])
    assert s["mean_offset_mm"] == pytest.approx([1 / 3, 1.0])
    assert s["theoretical_mm"] == [50.0, 100.0]


def test_positioning_edge_cases() -> None:
    one = stats.positioning(np.array([[1.0, 2.0]]), (0.0, 4.0))
    assert one["std_mm"] == [0.0, 0.0] and one["relative_error_pct"] == [None, 50.0]
    assert stats.positioning(np.zeros((0, 2)), (1.0, 1.0))["mean_mm"] is None


def test_paper_relative_error_definition() -> None:
    # The paper's bounds: 3 mm over x = 51.7449 mm is 5.8 %, 2 mm over 85.8737 mm is 2.3 %.
    s = stats.positioning(np.array([[51.7449 + 3.0, 85.8737 - 2.0]]), (51.7449, 85.8737))
    assert s["relative_error_pct"] == pytest.approx([5.7977, 2.3290], abs=1e-4)


def test_wilson_by_hand() -> None:
    lo, hi = stats.wilson(19, 20)  # the standard 95 % interval of 19/20
    assert (lo, hi) == pytest.approx((0.7639, 0.9911), abs=1e-4)  # as tabulated, 4 decimals
    assert stats.wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12) and stats.wilson(10, 10)[1] == pytest.approx(1.0)
    assert stats.wilson(0, 0) == (0.0, 1.0)
    s = stats.success(np.array([True] * 19 + [False]))
    assert (s["reps"], s["successes"], s["success_rate"]) == (20, 19, 0.95)


def test_ladder_by_hand() -> None:
    s = stats.ladder(np.array([200.0, 100.0, 100.0, 200.0, 300.0, 300.0]),
                     np.array([False, True, True, True, False, False]))
    assert [(lv["mass_g"], lv["reps"], lv["held"]) for lv in s["levels"]] == [(100.0, 2, 2), (200.0, 2, 1), (300.0, 2, 0)]
    assert (s["max_always_held_g"], s["first_slip_g"], s["failure_g"]) == (100.0, 200.0, 300.0)
    none_lost = stats.ladder(np.array([1.0, 2.0]), np.array([True, True]))
    assert (none_lost["max_always_held_g"], none_lost["first_slip_g"], none_lost["failure_g"]) == (2.0, None, None)


def test_tracking_by_hand() -> None:
    s = stats.tracking(np.array([[3.0, 4.0], [1.0, 1.0]]), np.array([[0.0, 0.0], [1.0, 2.0]]))
    assert s["error_mm"] == pytest.approx([5.0, 1.0])
    assert (s["max_error_mm"], s["mean_error_mm"]) == pytest.approx((5.0, 3.0))
    assert s["max_abs_dev_mm"] == pytest.approx([3.0, 4.0])


def test_kind_stats_read_the_stored_samples() -> None:
    samples = [Sample(i, {"x_mm": 50.0, "y_mm": 100.0}, None, {"x_mm": x, "y_mm": y}, 0.0, 0.0)
               for i, (x, y) in enumerate([(49.0, 101.0), (50.0, 99.0), (52.0, 103.0)])]
    s = kind("repeatability").stats({"theoretical_mm": [50.0, 100.0]}, samples)
    assert s["max_abs_dev_mm"] == pytest.approx([2.0, 3.0])
    load = [Sample(i, {}, None, {"mass_g": m, "held": h}, 0.0, 0.0)
            for i, (m, h) in enumerate([(115.8, True), (115.8, True), (165.8, False)])]
    assert kind("load").stats({}, load)["levels"][1] == {"mass_g": 165.8, "reps": 1, "held": 0, "success_rate": 0.0}


def test_mass_ladder_parsing() -> None:
    assert parse_masses("115.8:365.8:50") == [115.8, 165.8, 215.8, 265.8, 315.8, 365.8]
    assert parse_masses("100,250") == [100.0, 250.0]
    for bad in ("1:0:1", "a:b:c", "1:2:0", "0", "nan", "1:2"):
        with pytest.raises(ValueError):
            parse_masses(bad)
