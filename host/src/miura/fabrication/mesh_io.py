"""STL (binary or ASCII) and OBJ: writing a TriMesh, and reading files back (for tests and tools).

Binary STL: 80-byte header, uint32 triangle count, then per triangle 12 little-endian float32
(normal, three corners) and a uint16 attribute count of 0. Normals are written from the winding
(outward for the folded tube). OBJ keeps the shared vertices: v lines, then 1-based f lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from miura.fabrication.folded_mesh import TriMesh

FloatArray = npt.NDArray[np.float64]

STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attr", "<u2")])
STL_HEADER_BYTES = 80


class MeshFormatError(ValueError):
    """A file that is not a well-formed STL or OBJ."""


def face_normals(triangles: FloatArray) -> FloatArray:
    n = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    return np.asarray(np.divide(n, norm, out=np.zeros_like(n), where=norm > 0.0), dtype=np.float64)


def write_stl(mesh: TriMesh, out: str | Path, ascii: bool = False, name: str = "miura_tube") -> None:
    tris = mesh.triangles
    normals = face_normals(tris)
    if ascii:
        lines = [f"solid {name}"]
        for nrm, tri in zip(normals.tolist(), tris.tolist()):
            lines.append(f"  facet normal {nrm[0]:.7e} {nrm[1]:.7e} {nrm[2]:.7e}")
            lines.append("    outer loop")
            lines += [f"      vertex {x:.7e} {y:.7e} {z:.7e}" for x, y, z in tri]
            lines.append("    endloop")
            lines.append("  endfacet")
        lines.append(f"endsolid {name}")
        Path(out).write_text("\n".join(lines) + "\n", encoding="ascii")
        return
    rec = np.zeros(len(tris), dtype=STL_RECORD)
    rec["normal"] = normals
    rec["corners"] = tris
    header = f"{name} binary STL, mm".encode("ascii")[:STL_HEADER_BYTES].ljust(STL_HEADER_BYTES, b" ")
    with open(out, "wb") as fh:
        fh.write(header)
        fh.write(np.uint32(len(tris)).tobytes())
        fh.write(rec.tobytes())


def read_stl(path: str | Path) -> FloatArray:
    """The triangles (F, 3, 3) of a binary or ASCII STL."""
    data = Path(path).read_bytes()
    if len(data) >= STL_HEADER_BYTES + 4:
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=STL_HEADER_BYTES)[0])
        if len(data) == STL_HEADER_BYTES + 4 + count * STL_RECORD.itemsize:
            rec = np.frombuffer(data, dtype=STL_RECORD, count=count, offset=STL_HEADER_BYTES + 4)
            return rec["corners"].astype(np.float64)
    # Not a binary STL of consistent size: read it as ASCII.
    if not data.lstrip().startswith(b"solid"):
        raise MeshFormatError(f"{path}: neither a binary STL of consistent size nor an ASCII STL")
    verts = [line.split()[1:4] for line in data.decode("ascii").splitlines() if line.strip().startswith("vertex")]
    if len(verts) % 3:
        raise MeshFormatError(f"{path}: {len(verts)} vertex lines is not a whole number of triangles")
    return np.asarray(verts, dtype=np.float64).reshape(-1, 3, 3)


def write_obj(mesh: TriMesh, out: str | Path, name: str = "miura_tube") -> None:
    lines = [f"# {name}: folded Miura-ori tube, mm", f"o {name}"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.faces.tolist()]
    Path(out).write_text("\n".join(lines) + "\n", encoding="ascii")


def read_obj(path: str | Path) -> TriMesh:
    """Vertices and triangular faces of an OBJ (texture and normal indices are ignored)."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for lineno, line in enumerate(Path(path).read_text(encoding="ascii").splitlines(), 1):
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        if parts[0] == "v":
            verts.append([float(v) for v in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(p.split("/")[0]) for p in parts[1:]]
            if len(idx) != 3:
                raise MeshFormatError(f"{path}:{lineno}: only triangles are read, got {len(idx)} corners")
            faces.append([i - 1 if i > 0 else len(verts) + i for i in idx])
    return TriMesh(np.asarray(verts, dtype=np.float64).reshape(-1, 3), np.asarray(faces, dtype=np.int64).reshape(-1, 3))
