"""The crease pattern as SVG, in millimetres (width="...mm", viewBox in mm), with a legend.

One group per line kind, id MOUNTAIN, VALLEY and CUT, each carrying its stroke style, so that a
plotter driver or a test can pick a kind by id; every line carries its role (a0, b0, a1, b1,
inclined, unit_edge, seam, outline, tab) as data-role. Colours and dashes follow the usual
origami convention: mountain red dash-dot, valley blue dashed, cut black solid.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from miura.fabrication.crease_pattern import CreasePattern, LineKind
from miura.model.design import Design

MARGIN_MM = 10.0
LEGEND_MM = 26.0
LEGEND_ENTRY_MM = 80.0  # four entries side by side: the three line kinds and the glue tab
STROKE_MM = 0.35

STYLES: dict[LineKind, dict[str, str]] = {
    LineKind.MOUNTAIN: {"stroke": "#d62728", "stroke-dasharray": "6 1.5 1 1.5"},
    LineKind.VALLEY: {"stroke": "#1f77b4", "stroke-dasharray": "3 1.5"},
    LineKind.CUT: {"stroke": "#000000"},
}
LABELS = {
    LineKind.MOUNTAIN: "mountain (fold away from you)",
    LineKind.VALLEY: "valley (fold toward you)",
    LineKind.CUT: "cut",
}
GLUE_FILL = "#d9d9d9"


def _f(v: float) -> str:
    return f"{v:.4f}"


def _line(parent: ET.Element, x1: float, y1: float, x2: float, y2: float, role: str | None = None) -> None:
    attrs = {"x1": _f(x1), "y1": _f(y1), "x2": _f(x2), "y2": _f(y2)}
    if role is not None:
        attrs["data-role"] = role
    ET.SubElement(parent, "line", attrs)


def _text(parent: ET.Element, x: float, y: float, text: str, size: float = 3.5) -> None:
    el = ET.SubElement(parent, "text", {"x": _f(x), "y": _f(y), "font-size": _f(size), "font-family": "sans-serif"})
    el.text = text


def pattern_svg(design: Design, cp: CreasePattern) -> ET.ElementTree:
    ox = oy = MARGIN_MM
    total_w = max(cp.width + cp.tab, 4.0 * LEGEND_ENTRY_MM) + 2.0 * MARGIN_MM
    total_h = cp.height + 2.0 * MARGIN_MM + LEGEND_MM
    svg = ET.Element(
        "svg",
        {
            "xmlns": "http://www.w3.org/2000/svg",
            "width": f"{_f(total_w)}mm",
            "height": f"{_f(total_h)}mm",
            "viewBox": f"0 0 {_f(total_w)} {_f(total_h)}",
        },
    )
    c = design.crease
    title = (
        f"{design.name}: Miura-ori crease pattern, n = {c.n} x m = {c.m} units, "
        f"sheet {cp.width:.2f} x {cp.height:.2f} mm (+ {cp.tab:.2f} mm glue tabs)"
    )
    ET.SubElement(svg, "title").text = title

    # Glue areas first, so that the lines are drawn over them.
    glue = ET.SubElement(svg, "g", {"id": "GLUE", "fill": GLUE_FILL, "stroke": "none"})
    tp, tq = cp.select(role="tab")
    for k in range(0, len(tp), 3):  # each tab is three consecutive cut lines
        pts = [tp[k], tq[k], tq[k + 1], tq[k + 2]]
        ET.SubElement(glue, "polygon", {"points": " ".join(f"{_f(x + ox)},{_f(y + oy)}" for x, y in pts)})

    for kind in LineKind:
        style = {"fill": "none", "stroke-width": _f(STROKE_MM), "stroke-linecap": "round", **STYLES[kind]}
        group = ET.SubElement(svg, "g", {"id": kind.name, **style})
        mask = cp.kind == int(kind)
        for (x1, y1), (x2, y2), role in zip(cp.p[mask], cp.q[mask], [r for r, k in zip(cp.role, mask) if k]):
            _line(group, x1 + ox, y1 + oy, x2 + ox, y2 + oy, role)

    legend = ET.SubElement(svg, "g", {"id": "legend"})
    ly = oy + cp.height + 8.0
    for i, kind in enumerate(LineKind):
        x = ox + i * LEGEND_ENTRY_MM
        style = {"fill": "none", "stroke-width": _f(STROKE_MM), **STYLES[kind]}
        sample = ET.SubElement(legend, "g", style)
        _line(sample, x, ly, x + 14.0, ly)
        _text(legend, x + 17.0, ly + 1.2, LABELS[kind])
    swatch_x = ox + 3 * LEGEND_ENTRY_MM
    ET.SubElement(
        legend,
        "rect",
        {"x": _f(swatch_x), "y": _f(ly - 2.0), "width": "14", "height": "4", "fill": GLUE_FILL},
    )
    _text(legend, swatch_x + 17.0, ly + 1.2, "glue tab: under unit 1")
    _text(legend, ox, ly + 9.0, title, 3.0)
    _text(legend, ox, ly + 14.0, "Seen from the printed side, which is the outside of the tube.", 3.0)
    return ET.ElementTree(svg)


def write_pattern_svg(design: Design, cp: CreasePattern, out: str | Path) -> None:
    tree = pattern_svg(design, cp)
    ET.indent(tree)
    tree.write(out, encoding="utf-8", xml_declaration=True)
