"""The generated firmware header: never stale, values right."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from miura import codegen, constants
from miura.model.kinematics import IkStatus
from miura.model.design import load_design


def _defines(text: str) -> dict[str, str]:
    return dict(re.findall(r"^#define (\w+)\s+(\S+)", text, flags=re.M))


def test_committed_header_is_current() -> None:
    header = codegen.repo_root() / codegen.HEADER_REL
    assert header.exists(), f"{header} is missing: run python -m miura.codegen"
    assert codegen.main(["--check"]) == 0, "firmware header is stale: run python -m miura.codegen"


def test_check_detects_drift(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "h.h"
    assert codegen.main(["--check", "--out", str(out)]) == 1  # missing
    assert codegen.main(["--out", str(out)]) == 0
    assert codegen.main(["--check", "--out", str(out)]) == 0
    out.write_text(out.read_text().replace("MIURA_DEFAULT_M                          8", "MIURA_DEFAULT_M 9"))
    assert codegen.main(["--check", "--out", str(out)]) == 1
    assert "stale" in capsys.readouterr().err


def test_values() -> None:
    d = _defines(codegen.render())
    g = load_design()
    assert int(d["MIURA_BOUNDARY_TOL_QANG"]) == round(constants.BOUNDARY_TOL_DEG * math.pi / 180 * 2**28)
    assert int(d["MIURA_PROTO_MAJOR"]) == constants.PROTO_MAJOR
    assert int(d["MIURA_LENGTH_LIMIT_Q16"]) == round(constants.LENGTH_LIMIT_MM * 65536)
    assert int(d["MIURA_DEFAULT_N"]) == g.crease.n and int(d["MIURA_DEFAULT_M"]) == g.crease.m
    for f in ("a0", "b0", "a1", "b1"):
        assert int(d[f"MIURA_DEFAULT_{f.upper()}_Q16"]) == round(getattr(g.crease, f) * 65536)
    for f in ("beta_min", "beta_max", "beta_rest"):
        assert int(d[f"MIURA_DEFAULT_{f.upper()}_QANG"]) == round(getattr(g, f) * 2**28)
    assert int(d["MIURA_DEFAULT_PULLEY_Q16"]) == round(g.pulley_radius * 65536)
    assert int(d["MIURA_DEFAULT_BASE_RADIUS_Q16"]) == round(g.base_radius * 65536)
    assert d["MIURA_DEFAULT_RIG_KIND"] == "MIURA_RIG_KIND_GRIPPER"
    assert d["MIURA_CONTINUUM_RIG_KIND"] == "MIURA_RIG_KIND_CONTINUUM"


def test_servo_layouts_and_comments() -> None:
    text = codegen.render()
    for prefix, kind in codegen.DESIGN_PREFIXES:
        design = load_design(kind=kind)
        block = text.split(f"#define MIURA_{prefix}_SERVOS(X)")[1].split("/* end */")[0]
        rows = re.findall(r"X\(([^)]*)\)", block)
        assert len(rows) == len(design.servos)
        for row, s in zip(rows, design.servos, strict=True):
            seg, side, sid, zero, sign, lo, hi = (int(v) for v in row.split(","))
            assert (seg, side, sid, sign) == (s.seg, s.side, s.id, s.sign)
            assert (zero, lo, hi) == tuple(round(math.radians(v) * 2**28) for v in (s.zero_deg, s.min_deg, s.max_deg))
    # Every numeric define says what it means in decimal.
    for line in text.splitlines():
        if line.startswith("#define") and not line.rstrip().endswith("\\") and "_H" not in line.split()[1][-2:]:
            assert "/*" in line, line


def test_rounding_is_symmetric() -> None:
    assert codegen.q16(-1.5 / 65536) == -2 and codegen.q16(1.5 / 65536) == 2
    assert codegen.qang(-math.pi) == -codegen.qang(math.pi)
    with pytest.raises(ValueError):
        codegen.q16(40000.0)


def test_firmware_ik_status_enum_is_built_from_the_macro() -> None:
    """The firmware's enum class IkStatus holds nothing but the generated MIURA_IK_STATUSES."""
    header = codegen.repo_root() / "firmware/lib/miura_core/src/kinematics.h"
    m = re.search(r"enum class IkStatus[^{]*\{(.*?)\};", header.read_text(), flags=re.S)
    assert m, "enum class IkStatus not found in kinematics.h"
    body = [ln.strip() for ln in re.sub(r"//[^\n]*|/\*.*?\*/", "", m.group(1), flags=re.S).splitlines() if ln.strip()]
    assert len(body) == 3 and body[0].startswith("#define") and body[2].startswith("#undef"), body
    assert body[1].startswith("MIURA_IK_STATUSES(")
    rows = re.findall(r"X\((\w+), (\d+)\)", codegen.render())
    assert [(n, int(c)) for n, c in rows] == [(s.name, int(s)) for s in IkStatus]


def test_design_limits_are_generated() -> None:
    d = _defines(codegen.render())
    assert int(d["MIURA_RECT_TOL_Q16"]) == constants.RECTANGLE_TOL_Q16
    limit = int(d["MIURA_THETA_MAX_LIMIT_QANG"])
    assert limit == round(math.radians(constants.THETA_MAX_LIMIT_DEG) * 2**28)
    assert limit <= 4 * 2**28  # fixmath.h: the u/sin(u) polynomial holds for |u| <= 2 rad
    text = codegen.render()
    assert "#define MIURA_THETA_MAX_LIMIT_TEXT" in text and f'"{constants.THETA_MAX_LIMIT_TEXT}"' in text
    # The firmware uses them, not literals of its own.
    src = codegen.repo_root() / "firmware/lib/miura_core/src"
    assert "MIURA_THETA_MAX_LIMIT_QANG" in (src / "design.h").read_text()
    assert "MIURA_RECT_TOL_Q16" in (src / "design.h").read_text()
    # The refusal text lives wherever the core keeps its design messages; no source spells the number.
    sources = {p.name: p.read_text() for p in src.glob("*.cpp")}
    assert any("MIURA_THETA_MAX_LIMIT_TEXT" in t for t in sources.values())
    assert not [n for n, t in sources.items() if "229" in t]
