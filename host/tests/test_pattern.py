"""The flat crease pattern: geometry of its lines, foldability of its vertices, SVG and DXF files."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

from ezdxf.filemanagement import readfile
import numpy as np
import pytest

from miura.cli.main import main
from miura.fabrication.crease_pattern import CreasePattern, LineKind, crease_pattern
from miura.fabrication.dxf_writer import write_pattern_dxf
from miura.fabrication.svg_writer import write_pattern_svg
from miura.model.design import Design, load_design

TOL = 1e-6
FILE_TOL = 1e-3  # the files carry 4 decimals of a mm
SVG = "{http://www.w3.org/2000/svg}"


def designs() -> list[Design]:
    base = load_design()
    # Other polygons with the same unit lengths: h and alpha follow from n.
    return [base] + [base.replace(n=n, servos=()) for n in (4, 8)]


@pytest.fixture(params=designs(), ids=lambda d: f"n{d.crease.n}")
def design(request: pytest.FixtureRequest) -> Design:
    d: Design = request.param
    return d


def expected_lengths(d: Design) -> dict[str, float]:
    c = d.crease
    return {"a0": c.a0, "b0": c.b0, "a1": c.a1, "b1": c.b1, "inclined": math.hypot(c.a0 - c.a1, d.h), "unit_edge": d.h, "seam": d.h}


def lengths(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.asarray(np.hypot(*(q - p).T))


def check_lines(d: Design, mountain: tuple[np.ndarray, np.ndarray], valley: tuple[np.ndarray, np.ndarray], tol: float) -> None:
    """What a file must show whatever its labels: lengths by kind, inclined angle, sheet size."""
    c, e = d.crease, expected_lengths(d)
    cases = ((mountain, {"a0": (c.m - 1) * c.n, "b1": c.m * c.n, "unit_edge": 2 * c.m * c.n}),
             (valley, {"b0": (c.m - 1) * c.n, "a1": c.m * c.n, "inclined": 2 * c.m * c.n}))
    for (p, q), want in cases:
        got = lengths(p, q)
        assert len(got) == sum(want.values())
        for role, count in want.items():
            assert np.sum(np.abs(got - e[role]) < tol) == count, role
    vp, vq = valley
    dv = vq - vp
    slanted = np.abs(dv[:, 1]) > tol  # the valleys that are not horizontal
    angle = np.degrees(np.arctan2(np.abs(dv[slanted, 1]), np.abs(dv[slanted, 0])))
    assert slanted.sum() == 2 * c.m * c.n
    assert np.allclose(angle, math.degrees(d.alpha), atol=1e-3)
    pts = np.vstack([*mountain, *valley])
    size = pts.max(axis=0) - pts.min(axis=0)
    assert np.allclose(size, [c.n * (c.a0 + c.b0), c.m * 2.0 * d.h], atol=tol)


def test_lines_have_the_unit_lengths_and_the_inclined_angle(design: Design) -> None:
    cp = crease_pattern(design)
    for role, length in expected_lengths(design).items():
        assert np.allclose(lengths(*cp.select(role=role)), length, atol=TOL), role
    check_lines(design, cp.select(kind=LineKind.MOUNTAIN), cp.select(kind=LineKind.VALLEY), TOL)
    assert (cp.width, cp.height) == pytest.approx((design.crease.n * 60.0, 2 * design.crease.m * design.h))


def test_cut_outline_and_glue_tabs(design: Design) -> None:
    cp = crease_pattern(design)
    p, q = cp.select(role="outline")
    assert sorted(np.round(lengths(p, q), 6)) == sorted(np.round([cp.width, cp.height, cp.width], 6))
    tp, tq = cp.select(role="tab")
    assert len(tp) == 3 * 2 * design.crease.m  # one three-sided tab per half-row
    assert np.allclose(tp[:, 0].min(), cp.width) and np.allclose(tq[:, 0].max(), cp.width + cp.tab)
    # Each tab starts and ends on the seam and spans exactly one half-row.
    starts, ends = tp[0::3], tq[2::3]
    assert np.allclose(starts[:, 0], cp.width) and np.allclose(ends[:, 0], cp.width)
    assert np.allclose(ends[:, 1] - starts[:, 1], design.h)
    seam_p, seam_q = cp.select(role="seam")
    assert np.allclose(seam_p[:, 0], cp.width) and np.isclose(lengths(seam_p, seam_q).sum(), cp.height)


def vertex_table(cp: CreasePattern) -> dict[tuple[int, int], list[tuple[float, int]]]:
    """Crease directions and kinds at each vertex, with the seam wrapped onto x = 0 as in the tube."""
    table: dict[tuple[int, int], list[tuple[float, int]]] = defaultdict(list)
    folds = cp.kind != int(LineKind.CUT)
    for a, b, k in zip(cp.p[folds], cp.q[folds], cp.kind[folds]):
        for u, v in ((a, b), (b, a)):
            key = (round(float(u[0]) % cp.width / 1e-6), round(float(u[1]) / 1e-6))
            table[key].append((math.atan2(v[1] - u[1], v[0] - u[0]), int(k)))
    return table


def test_every_interior_vertex_folds_flat_maekawa_and_kawasaki(design: Design) -> None:
    cp = crease_pattern(design)
    ends = {0, round(cp.height / 1e-6)}
    inner = {k: v for k, v in vertex_table(cp).items() if k[1] not in ends}
    # rows of outer-edge and centre-line vertices: 2 per unit on each of 2m - 1 interior lines
    assert len(inner) == 2 * design.crease.n * (2 * design.crease.m - 1)
    for key, creases in inner.items():
        assert len(creases) == 4, key
        mountains = sum(k == int(LineKind.MOUNTAIN) for _, k in creases)
        assert abs(mountains - (4 - mountains)) == 2, key  # Maekawa: M - V = +-2
        creases.sort()
        angles = [a for a, _ in creases]
        sectors = np.diff(angles + [angles[0] + 2.0 * math.pi])
        assert math.isclose(sectors[0] + sectors[2], math.pi, abs_tol=1e-9), key  # Kawasaki
        kinds = [k for _, k in creases]
        odd = next(i for i, k in enumerate(kinds) if kinds.count(k) == 1)
        if not np.allclose(sectors, math.pi / 2.0):
            # Miura vertex (alpha, alpha, pi - alpha, pi - alpha): in the mode where the two inclined
            # creases fold alike, the odd crease is the one between the two acute sectors (a rigid-
            # folding solve of the vertex loop closure gives the same).
            between = (sectors[odd - 1], sectors[odd])
            assert np.allclose(between, sectors.min()) and sectors.min() < math.pi / 2.0, key
        else:
            # Straight crossing at a unit edge: only the line that changes kind may be the
            # horizontal one, so the unit edge keeps one kind through the vertex.
            assert abs(math.sin(angles[odd])) < 1e-9, key


def test_b_part_is_a_pleat_between_inclined_and_unit_edge(design: Design) -> None:
    cp = crease_pattern(design)
    kind_of = {role: set(cp.kind[np.asarray(cp.role) == role].tolist()) for role in ("inclined", "unit_edge", "seam")}
    assert all(len(k) == 1 for k in kind_of.values())  # each role has one kind throughout
    assert kind_of["inclined"] != kind_of["unit_edge"] == kind_of["seam"]


def test_svg_file_geometry(tmp_path: Path, design: Design) -> None:
    out = tmp_path / "p.svg"
    cp = crease_pattern(design)
    write_pattern_svg(design, cp, out)
    root = ET.parse(out).getroot()
    view = [float(v) for v in root.attrib["viewBox"].split()]
    assert root.attrib["width"] == f"{view[2]:.4f}mm" and root.attrib["height"] == f"{view[3]:.4f}mm"
    assert view[2] > cp.width + cp.tab and view[3] > cp.height  # the sheet fits, with margins

    def group(name: str) -> tuple[ET.Element, tuple[np.ndarray, np.ndarray]]:
        g = root.find(f"{SVG}g[@id='{name}']")
        assert g is not None, name
        xy = np.array([[float(el.attrib[k]) for k in ("x1", "y1", "x2", "y2")] for el in g.iter(f"{SVG}line")])
        return g, (xy[:, :2], xy[:, 2:])

    (gm, mountain), (gv, valley), (gc, cut) = group("MOUNTAIN"), group("VALLEY"), group("CUT")
    check_lines(design, mountain, valley, FILE_TOL)
    strokes = {g.attrib["stroke"] for g in (gm, gv, gc)}
    assert len(strokes) == 3 and gm.attrib["stroke-dasharray"] != gv.attrib["stroke-dasharray"]
    assert "stroke-dasharray" not in gc.attrib
    cut_len = np.sort(lengths(*cut))
    assert np.isclose(cut_len[-1], cp.width, atol=FILE_TOL) and len(cut_len) == 3 + 6 * design.crease.m
    legend = " ".join(t.text or "" for t in root.iter(f"{SVG}text"))
    assert all(word in legend for word in ("mountain", "valley", "cut", "glue"))


def test_dxf_file_geometry(tmp_path: Path, design: Design) -> None:
    out = tmp_path / "p.dxf"
    cp = crease_pattern(design)
    write_pattern_dxf(design, cp, out)
    doc = readfile(out)
    assert doc.header["$INSUNITS"] == 4  # millimetres
    colors = {name: doc.layers.get(name).color for name in ("MOUNTAIN", "VALLEY", "CUT")}
    assert colors == {"MOUNTAIN": 1, "VALLEY": 5, "CUT": 7}

    def layer(name: str) -> tuple[np.ndarray, np.ndarray]:
        xy = np.array([[e.dxf.start.x, e.dxf.start.y, e.dxf.end.x, e.dxf.end.y] for e in doc.modelspace().query(f'LINE[layer=="{name}"]')])
        return xy[:, :2], xy[:, 2:]

    check_lines(design, layer("MOUNTAIN"), layer("VALLEY"), FILE_TOL)
    cp_, cq_ = layer("CUT")
    assert len(cp_) == len(cp.select(kind=LineKind.CUT)[0])
    assert len(doc.modelspace()) == len(cp.kind)  # nothing outside the three layers


def test_cli_writes_both_formats(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    svg, dxf = tmp_path / "a.svg", tmp_path / "a.dxf"
    assert main(["pattern", "--svg", str(svg), "--dxf", str(dxf), "--json"]) == 0
    assert '"MOUNTAIN"' in capsys.readouterr().out
    d = load_design()
    root = ET.parse(svg).getroot()
    g = root.find(f"{SVG}g[@id='VALLEY']")
    assert g is not None and len(list(g)) == len(crease_pattern(d).select(kind=LineKind.VALLEY)[0])
    assert len(readfile(dxf).modelspace()) == len(crease_pattern(d).kind)
    assert main(["pattern"]) == 2
    assert main(["pattern", "--svg", str(svg), "--tab", "100"]) == 2
