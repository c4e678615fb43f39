"""``miura workspace`` and ``miura sensitivity``: JSON keys, plots, exit codes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from miura.cli.main import main

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    assert main(argv) == 0
    out = capsys.readouterr().out
    doc = json.loads(out)  # one strict JSON object: no NaN
    assert isinstance(doc, dict)
    return doc


def test_planar_json(capsys: pytest.CaptureFixture[str]) -> None:
    doc = _json(capsys, ["--json", "workspace", "planar", "--samples", "400000", "--grid", "1"])
    for key in ("kind", "design", "samples", "grid_mm", "threads", "seconds", "area_mm2", "area_raw_mm2",
                "area_reference_mm2", "rel_error", "extent_mm", "reach_mm", "plot"):
        assert key in doc
    assert doc["kind"] == "planar" and doc["samples"] == 400_000 and doc["grid_mm"] == 1.0
    assert doc["area_mm2"] == pytest.approx(doc["area_reference_mm2"], rel=0.05)
    assert "convergence" not in doc


def test_convergence_table_in_json(capsys: pytest.CaptureFixture[str]) -> None:
    doc = _json(capsys, ["workspace", "planar", "--samples", "200000", "--grid", "1", "--convergence", "--json"])
    rows = doc["convergence"]
    assert [r["samples"] for r in rows] == [10_000, 20_000, 40_000, 80_000, 160_000, 200_000]
    assert rows[0]["rel_change"] is None and rows[1]["rel_change"] > 0
    assert set(rows[0]) == {"samples", "value", "raw", "rel_change", "rel_error", "seconds"}


def test_spatial_json_against_pappus(capsys: pytest.CaptureFixture[str]) -> None:
    doc = _json(capsys, ["--json", "workspace", "spatial", "--samples", "3000000", "--grid", "4"])
    assert doc["reference"] == "pappus"
    assert doc["volume_mm3"] == pytest.approx(doc["volume_reference_mm3"], rel=0.08)


def test_gripper_json_and_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "g.png"
    doc = _json(capsys, ["--json", "workspace", "gripper", "--samples", "300000", "--grid", "1", "--plot", str(png)])
    assert len(doc["finger_areas_mm2"]) == 3
    assert set(doc["enclosure"]) == {"cage", "cage_tube", "tips", "tips_tube"}
    cage = doc["enclosure"]["cage"]
    for key in ("radius", "centre_z", "beta1_deg", "beta2_deg", "half_width", "limited_by", "mode", "poses"):
        assert key in cage
    assert doc["enclosure"]["cage_tube"]["radius"] < cage["radius"]
    assert len(doc["axis_reach_z_mm"]) == 2 and doc["closest_to_axis_mm"] == 0.0
    assert png.read_bytes()[:8] == PNG_MAGIC and doc["plot"] == str(png)


def test_gripper_on_a_continuum_design_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--design", "continuum", "workspace", "gripper", "--samples", "1000"]) == 2
    assert "not a gripper" in capsys.readouterr().err


def test_text_output_and_planar_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "p.png"
    assert main(["workspace", "planar", "--samples", "100000", "--grid", "2", "--convergence", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "area" in out and "rel change" in out
    assert png.read_bytes()[:8] == PNG_MAGIC


def test_sensitivity_json_and_plot(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    png = tmp_path / "s.png"
    doc = _json(capsys, ["--json", "sensitivity", "--param", "bR", "--values", "50", "70",
                         "--samples", "100000", "--grid", "2", "--plot", str(png)])
    assert doc["param"] == "bR" and doc["baseline"] == 60.0 and len(doc["points"]) == 2
    for key in ("value", "area", "volume", "reach", "finger_length", "cage_radius", "cage_radius_tube",
                "tips_radius", "pinch_z_low", "pinch_z_high"):
        assert key in doc["points"][0]
    assert doc["points"][1]["cage_radius"] > doc["points"][0]["cage_radius"]
    assert png.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize(
    "argv",
    [
        ["workspace", "planar", "--samples", "0"],
        ["workspace", "planar", "--grid", "-1"],
        ["workspace", "planar", "--grid", "nan"],
        ["workspace", "planar", "--grid", "0.001"],  # billions of cells: refused, not allocated
        ["workspace", "cubic"],
        ["workspace", "planar", "--samples", "1000", "--plot", "/no/such/dir/p.png"],
        ["workspace", "planar", "--samples", "1000", "--plot", "p.pdf"],
        ["sensitivity", "--param", "fL", "--values", "1000", "2000", "--samples", "1000"],
        ["sensitivity", "--param", "fn", "--values", "8"],
        ["sensitivity", "--param", "colour"],
    ],
)
def test_invalid_input_exits_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = int(exc.code or 0)
    assert code == 2
    assert capsys.readouterr().err
