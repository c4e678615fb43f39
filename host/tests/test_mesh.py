"""The folded tube mesh, read back from STL and OBJ files: size, radii, rotation, closure."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from miura.cli.main import main
from miura.fabrication.folded_mesh import TriMesh, folded_tube
from miura.fabrication.mesh_io import MeshFormatError, read_obj, read_stl, write_obj, write_stl
from miura.fabrication.mesh_topology import boundary_edges, consistently_oriented, signed_volume, undirected_edges, weld
from miura.model.design import Design, load_design
from miura.model.kinematics import Unreachable

TOL = 1e-4  # float32 STL corners at ~100 mm


@pytest.fixture(scope="module")
def design() -> Design:
    return load_design()


def read_back(mesh: TriMesh, tmp_path: Path, fmt: str) -> tuple[np.ndarray, np.ndarray]:
    out = tmp_path / f"tube.{fmt.split('-')[0]}"
    if fmt == "obj":
        write_obj(mesh, out)
        m = read_obj(out)
        return m.vertices, m.faces
    write_stl(mesh, out, ascii=fmt == "stl-ascii")
    return weld(read_stl(out))


FORMATS = ["stl-binary", "stl-ascii", "obj"]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("beta_deg", [5.0, 60.0, 120.0])
def test_file_has_the_tube_height_radii_and_rotation(design: Design, tmp_path: Path, fmt: str, beta_deg: float) -> None:
    beta = math.radians(beta_deg)
    v, f = read_back(folded_tube(design, beta), tmp_path, fmt)
    n, m, h = design.crease.n, design.crease.m, design.h
    assert len(v) == (m + 1) * n + m * n and len(f) == 4 * m * n
    height = v[:, 2].max() - v[:, 2].min()
    assert math.isclose(height, 2.0 * m * h * math.sin(beta / 2.0), abs_tol=TOL)
    r = np.hypot(v[:, 0], v[:, 1])
    outer, inner = np.abs(r - design.r_d) < TOL, np.abs(r - design.r1) < TOL
    assert outer.sum() == (m + 1) * n and inner.sum() == m * n
    dz = height / m
    assert np.allclose(np.sort(np.unique(np.round(v[outer, 2], 3))), np.round(np.arange(m + 1) * dz, 3))
    assert np.allclose(np.sort(np.unique(np.round(v[inner, 2], 3))), np.round((np.arange(m) + 0.5) * dz, 3))
    # Inner vertices turned by theta(beta) = 2 pi cos(beta/2)/n against the outer ones (mod 2 pi/n).
    theta0 = 2.0 * math.pi / n

    def off_grid(angle: np.ndarray) -> np.ndarray:
        """Distance (rad) from the nearest multiple of theta0."""
        k = angle / theta0
        return np.asarray(np.abs(k - np.round(k)) * theta0)

    turn = 2.0 * math.pi * math.cos(beta / 2.0) / n
    assert np.all(off_grid(np.arctan2(v[inner, 1], v[inner, 0]) - turn) < 1e-5)
    assert np.all(off_grid(np.arctan2(v[outer, 1], v[outer, 0])) < 1e-5)
    # Polygon edges: outer e_out = a0 - b0, inner e_in = a1 - b1 (edges within one ring).
    e, _ = undirected_edges(f)
    same_z = np.abs(v[e[:, 0], 2] - v[e[:, 1], 2]) < TOL
    ring_len = np.linalg.norm(v[e[same_z, 0]] - v[e[same_z, 1]], axis=1)
    on_outer = outer[e[same_z, 0]]
    assert np.allclose(ring_len[on_outer], design.crease.a0 - design.crease.b0, atol=TOL)
    assert np.allclose(ring_len[~on_outer], design.crease.a1 - design.crease.b1, atol=TOL)
    assert on_outer.sum() == (m + 1) * n and (~on_outer).sum() == m * n


@pytest.mark.parametrize("fmt", FORMATS)
def test_tube_closes_around_its_circumference(design: Design, tmp_path: Path, fmt: str) -> None:
    beta = math.radians(75.0)
    v, f = read_back(folded_tube(design, beta), tmp_path, fmt)
    n = design.crease.n
    edges, counts = undirected_edges(f)
    assert set(counts.tolist()) == {1, 2}  # no edge in three faces, none dangling inside
    open_e = boundary_edges(f)
    assert len(open_e) == 2 * n  # only the two end polygons are open
    z = v[open_e, 2]
    top = design.tube_length(beta)
    assert np.all((np.abs(z) < TOL) | (np.abs(z - top) < TOL))
    assert np.allclose(np.hypot(v[open_e, 0], v[open_e, 1]), design.r_d, atol=TOL)
    # Each end is one closed loop: every boundary vertex has two boundary edges, and walking them
    # from a vertex comes back to it after n steps (the last facet meets the first).
    for at_top in (False, True):
        loop = open_e[(np.abs(z[:, 0] - top) < TOL) == at_top]
        assert len(loop) == n
        ids, deg = np.unique(loop, return_counts=True)
        assert len(ids) == n and np.all(deg == 2)
        start = prev = int(loop[0, 0])
        cur = int(loop[0, 1])
        for _ in range(n - 1):
            nxt = [int(b) if int(a) == cur else int(a) for a, b in loop if cur in (int(a), int(b)) and prev not in (int(a), int(b))]
            prev, cur = cur, nxt[0]
        assert cur == start
    assert consistently_oriented(f)


def test_capped_tube_is_watertight_with_outward_normals(design: Design, tmp_path: Path) -> None:
    beta = math.radians(90.0)
    v, f = read_back(folded_tube(design, beta, caps=True), tmp_path, "stl-binary")
    assert len(boundary_edges(f)) == 0 and consistently_oriented(f)
    vol = signed_volume(v, f)
    n, length = design.crease.n, design.tube_length(beta)
    inner_prism = 0.5 * n * design.r1**2 * math.sin(2.0 * math.pi / n) * length
    outer_prism = 0.5 * n * design.r_d**2 * math.sin(2.0 * math.pi / n) * length
    assert inner_prism < vol < outer_prism
    side = np.abs(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])[:, 2]) < 1e-9
    tri = v[f[side]]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    radial = tri.mean(axis=1) * np.array([1.0, 1.0, 0.0])
    assert np.all(np.einsum("ij,ij->i", normal, radial) > 0.0)


def test_stl_header_and_size_are_binary_stl(design: Design, tmp_path: Path) -> None:
    out = tmp_path / "t.stl"
    mesh = folded_tube(design, math.radians(40.0))
    write_stl(mesh, out)
    data = out.read_bytes()
    count = int.from_bytes(data[80:84], "little")
    assert count == len(mesh.faces) and len(data) == 84 + 50 * count
    (tmp_path / "bad.stl").write_bytes(b"\x00" * 90)
    with pytest.raises(MeshFormatError):
        read_stl(tmp_path / "bad.stl")


def test_beta_outside_the_folding_range_is_refused(design: Design) -> None:
    with pytest.raises(Unreachable) as info:
        folded_tube(design, math.radians(150.0))
    assert info.value.limit == "beta_above_max"


def test_cli_writes_stl_and_obj(tmp_path: Path, design: Design) -> None:
    stl, obj = tmp_path / "a.stl", tmp_path / "a.obj"
    assert main(["mesh", "--beta", "100", "--out", str(stl), "--ascii"]) == 0
    assert main(["mesh", "--beta", "100", "--out", str(obj), "--caps"]) == 0
    v, _ = weld(read_stl(stl))
    assert math.isclose(v[:, 2].max(), design.tube_length(math.radians(100.0)), abs_tol=TOL)
    assert len(boundary_edges(read_obj(obj).faces)) == 0
    assert main(["mesh", "--beta", "130", "--out", str(stl)]) == 2
    assert main(["mesh", "--beta", "60", "--out", str(tmp_path / "a.ply")]) == 2
