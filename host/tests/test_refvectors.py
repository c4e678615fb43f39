"""The reference-vector file for the firmware: format, coverage, and agreement with the model."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from miura import refvectors
from miura.constants import BOUNDARY_TOL_DEG
from miura.model.design import Design, load_design
from miura.model.kinematics import IkStatus, fk, ik_array


@pytest.fixture(scope="module")
def d() -> Design:
    return load_design()


@pytest.fixture(scope="module")
def rows(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, str]]:
    out = tmp_path_factory.mktemp("rv") / "ref.csv"
    assert refvectors.main(["--out", str(out), "--count", "300", "--seed", "5"]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "case,x_mm,y_mm,beta1_deg,beta2_deg,theta_deg,s_mm,status,tag"
    return list(csv.DictReader(lines))


def _col(rows: list[dict[str, str]], name: str) -> np.ndarray:
    return np.array([float(r[name]) for r in rows])


def test_values_have_17_digits(rows: list[dict[str, str]]) -> None:
    for r in rows[:500]:
        for k in ("x_mm", "y_mm", "beta1_deg", "beta2_deg", "s_mm"):
            v = r[k]
            if v != "nan":
                assert format(float(v), ".17g") == v


def test_coverage(d: Design, rows: list[dict[str, str]]) -> None:
    tags = {r["tag"] for r in rows}
    assert tags == {"grid", "random", "diagonal", "near_diagonal", "limit", "corner", "plane", "special"}
    assert sum(r["tag"] == "random" and r["case"] == "fk" for r in rows) == 300
    fk_rows = [r for r in rows if r["case"] == "fk"]
    b1, b2 = _col(fk_rows, "beta1_deg"), _col(fk_rows, "beta2_deg")
    assert np.sum(b1 == b2) >= 100
    near = np.abs(b1 - b2)
    assert np.any((near > 0) & (near < math.degrees(2e-9)))
    lo, hi = math.degrees(d.beta_min), math.degrees(d.beta_max)
    for limit in (lo, hi):
        for k in (0.0, 0.5, 2.0):
            for sgn in (-1.0, 1.0):
                assert np.any(b1 == limit + sgn * k * BOUNDARY_TOL_DEG)
                assert np.any(b2 == limit + sgn * k * BOUNDARY_TOL_DEG)
    ik_codes = {int(r["status"]) for r in rows if r["case"] == "ik"}
    assert ik_codes == {int(s) for s in IkStatus}


def test_fk_cases_agree_with_the_model(d: Design, rows: list[dict[str, str]]) -> None:
    fk_rows = [r for r in rows if r["case"] == "fk" and r["status"] == "0"]
    b1 = np.clip(np.radians(_col(fk_rows, "beta1_deg")), d.beta_min, d.beta_max)
    b2 = np.clip(np.radians(_col(fk_rows, "beta2_deg")), d.beta_min, d.beta_max)
    tip = fk(d, b1, b2)
    np.testing.assert_array_equal(_col(fk_rows, "x_mm"), tip.x)
    np.testing.assert_array_equal(_col(fk_rows, "y_mm"), tip.y)
    np.testing.assert_allclose(_col(fk_rows, "theta_deg"), np.degrees(tip.theta), rtol=1e-15, atol=1e-13)
    bad = [r for r in rows if r["case"] == "fk" and r["status"] != "0"]
    assert bad and all(int(r["status"]) >= IkStatus.beta1_below_min for r in bad)
    # Limit cases: 0.5 tolerance outside is accepted, 2 tolerances outside refused.
    lim = [r for r in rows if r["case"] == "fk" and r["tag"] == "limit"]
    outside = np.maximum(
        np.maximum(math.degrees(d.beta_min) - _col(lim, "beta1_deg"), _col(lim, "beta1_deg") - math.degrees(d.beta_max)),
        np.maximum(math.degrees(d.beta_min) - _col(lim, "beta2_deg"), _col(lim, "beta2_deg") - math.degrees(d.beta_max)),
    )
    status = np.array([int(r["status"]) for r in lim])
    assert np.all((status == 0) == (outside < BOUNDARY_TOL_DEG))


def test_ik_cases_agree_with_the_model(d: Design, rows: list[dict[str, str]]) -> None:
    ik_rows = [r for r in rows if r["case"] == "ik"]
    x, y = _col(ik_rows, "x_mm"), _col(ik_rows, "y_mm")
    b1, b2, status = ik_array(d, x, y)
    np.testing.assert_array_equal(np.array([int(r["status"]) for r in ik_rows]), status)
    ok = status == 0
    np.testing.assert_array_equal(_col(ik_rows, "beta1_deg")[ok], np.degrees(b1[ok]))
    assert np.all(np.isnan(_col(ik_rows, "beta1_deg")[~ok]))
    # FK(IK(p)) = p for every accepted case.
    back = fk(d, np.radians(_col(ik_rows, "beta1_deg")[ok]), np.radians(_col(ik_rows, "beta2_deg")[ok]))
    assert np.max(np.hypot(back.x - x[ok], back.y - y[ok])) < 1e-3


def test_deterministic(d: Design) -> None:
    a = refvectors.generate(d, 50, 1)
    assert a == refvectors.generate(d, 50, 1)
    assert a != refvectors.generate(d, 50, 2)


def test_bad_design_exits_2(tmp_path: Path) -> None:
    assert refvectors.main(["--out", str(tmp_path / "x.csv"), "--design", str(tmp_path / "missing.toml")]) == 2


def test_firmware_sample_is_current() -> None:
    """firmware/test/test_kinematics/refvectors_sample.h is what the generator writes today."""
    assert refvectors.main(["--firmware-sample", "--check"]) == 0, (
        "stale firmware sample: run python -m miura.refvectors --firmware-sample"
    )
    lines = refvectors.sample_csv((refvectors.repo_root() / refvectors.FIRMWARE_SAMPLE_REL).read_text())
    assert refvectors.csv_drift(lines, refvectors.generate(load_design(), **refvectors.FIRMWARE_SAMPLE)) == []
    tags = {ln.rsplit(",", 1)[1] for ln in lines[1:]}
    assert {"limit", "corner", "plane", "special"} <= tags
    assert {int(ln.split(",")[7]) for ln in lines[1:] if ln.startswith("ik,")} == {int(s) for s in IkStatus}


def test_sample_drift_allows_last_bits_only() -> None:
    head = refvectors.HEADER
    row = "ik,39.925782101069537,140.5847050464277,91.249999960154696,62.499999996099739,nan,148.02603205252001,0,grid"
    last_bits = row.replace("91.249999960154696", "91.249999960154682")  # 1 ulp: another machine's tan
    assert refvectors.csv_drift([head, row], [head, last_bits]) == []
    for changed in (row.replace("91.249999960154696", "91.24999996015"),  # a model change
                    row.replace(",0,grid", ",9,grid"), row.replace(",grid", ",random"),
                    row.replace("nan", "0"), row.replace("ik,", "fk,")):
        assert refvectors.csv_drift([head, row], [head, changed]) != [], changed
    assert refvectors.csv_drift([head, row], [head]) != []


def test_firmware_sample_check_detects_drift(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(refvectors.FIRMWARE_SAMPLE, "count", refvectors.FIRMWARE_SAMPLE["count"] + 1)
    assert refvectors.main(["--firmware-sample", "--check"]) == 1
