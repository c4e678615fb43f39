"""The crease pattern as DXF (R2010, mm): one layer per line kind, MOUNTAIN, VALLEY and CUT.

DXF's y axis points up, so sheet y (down) becomes H - y: the drawing looks like the SVG.
Layer colours are ACI red (mountain), blue (valley) and white/black (cut), with dash-dot and
dashed linetypes, so that the kinds stay apart on a monochrome plot too.
"""

from __future__ import annotations

from pathlib import Path

from ezdxf import units
from ezdxf.document import Drawing
from ezdxf.filemanagement import new

from miura.fabrication.crease_pattern import CreasePattern, LineKind
from miura.model.design import Design

LAYERS: dict[LineKind, tuple[int, str]] = {
    LineKind.MOUNTAIN: (1, "DASHDOT"),
    LineKind.VALLEY: (5, "DASHED"),
    LineKind.CUT: (7, "CONTINUOUS"),
}
# ezdxf's standard linetypes are drawn in inches; this stretches their dashes to a few mm.
LTSCALE = 2.5


def pattern_dxf(design: Design, cp: CreasePattern) -> Drawing:
    doc = new("R2010", setup=True)
    doc.units = units.MM
    doc.header["$MEASUREMENT"] = 1
    doc.header["$LTSCALE"] = LTSCALE
    for kind, (color, linetype) in LAYERS.items():
        doc.layers.add(kind.name, color=color, linetype=linetype)
    msp = doc.modelspace()
    for (x1, y1), (x2, y2), kind in zip(cp.p.tolist(), cp.q.tolist(), cp.kind.tolist()):
        layer = LineKind(kind).name
        msp.add_line((x1, cp.height - y1), (x2, cp.height - y2), dxfattribs={"layer": layer})
    return doc


def write_pattern_dxf(design: Design, cp: CreasePattern, out: str | Path) -> None:
    pattern_dxf(design, cp).saveas(out)
