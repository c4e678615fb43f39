"""Monte Carlo workspaces (miura.workspace.montecarlo) against exact and independent figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.model.design import Design, load_design
from miura.model.gripper import finger_azimuths
from miura.workspace import montecarlo
from miura.workspace.boundary import outline


@pytest.fixture(scope="module")
def design() -> Design:
    return load_design(None)


@pytest.fixture(scope="module")
def planar_run(design: Design) -> montecarlo.Run:
    return montecarlo.planar(design, 8_000_000, 0.5, seed=1, convergence=True)


def _swept_surface(design: Design) -> float:
    """Lateral surface of the spatial workspace: Pappus on the outline's x >= 0 edges."""
    x, y = outline(design)
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    keep = (x >= 0) & (xn >= 0)
    return float((2 * math.pi * 0.5 * (x + xn) * np.hypot(xn - x, yn - y))[keep].sum())


def test_planar_area_matches_the_outline(design: Design, planar_run: montecarlo.Run) -> None:
    # A converged occupancy estimate is off by a fraction of a cell band along the boundary.
    band = planar_run.outline.perimeter * planar_run.grid.cell
    assert abs(planar_run.value - planar_run.reference) < 0.15 * band
    # The raw occupancy carries about half a cell band more: the correction is doing work.
    assert planar_run.steps[-1].raw - planar_run.reference > 0.3 * band


def test_planar_area_converges(planar_run: montecarlo.Run) -> None:
    rows = planar_run.table()
    changes = [r["rel_change"] for r in rows[1:]]
    # The relative change shrinks as the sample doubles: early rows change by tens of per cent,
    # the last by well under one.
    assert changes[0] > 0.3
    assert changes[-1] < 3e-3
    assert max(changes[-3:]) < min(changes[:3])
    raw = [r["raw"] for r in rows]
    assert all(b >= a for a, b in zip(raw, raw[1:]))  # the occupied set only grows


def test_planar_occupancy_is_mirror_symmetric(planar_run: montecarlo.Run) -> None:
    img = planar_run.occ.reshape(planar_run.grid.shape).astype(bool)
    mirrored = img[:, ::-1]
    assert planar_run.grid.lo[0] == pytest.approx(-(planar_run.grid.lo[0] + img.shape[1] * planar_run.grid.cell))
    differ = np.count_nonzero(img ^ mirrored)
    assert differ < 0.01 * np.count_nonzero(img)


def test_runs_are_reproducible_per_seed_and_differ_between_seeds(design: Design) -> None:
    a = montecarlo.planar(design, 300_000, 1.0, seed=5, threads=2)
    b = montecarlo.planar(design, 300_000, 1.0, seed=5, threads=2)
    c = montecarlo.planar(design, 300_000, 1.0, seed=6, threads=2)
    assert np.array_equal(a.occ, b.occ)
    assert not np.array_equal(a.occ, c.occ)


def test_one_and_two_threads_agree(design: Design) -> None:
    one = montecarlo.planar(design, 3_000_000, 1.0, seed=2, threads=1)
    two = montecarlo.planar(design, 3_000_000, 1.0, seed=2, threads=2)
    assert one.samples == two.samples == 3_000_000
    assert one.value == pytest.approx(two.value, rel=2e-3)


def test_spatial_volume_matches_pappus(design: Design) -> None:
    run = montecarlo.spatial(design, 12_000_000, 3.0, seed=3)
    band = _swept_surface(design) * run.grid.cell
    assert run.reference == pytest.approx(run.outline.pappus_volume)
    assert abs(run.value - run.reference) < 0.25 * band
    assert abs(run.rel_error) < 0.03


def test_spatial_occupancy_is_symmetric_about_the_axis(design: Design) -> None:
    run = montecarlo.spatial(design, 6_000_000, 4.0, seed=4)
    vox = run.occ.reshape(run.grid.shape).astype(bool)
    # Half a turn about the base axis maps (X, Y) to (-X, -Y): the grid is symmetric in both.
    turned = vox[:, ::-1, ::-1]
    assert np.count_nonzero(vox ^ turned) < 0.03 * np.count_nonzero(vox)


def test_revolved_planar_occupancy_matches_pappus(design: Design, planar_run: montecarlo.Run) -> None:
    v = montecarlo.revolved_volume(planar_run.occ, planar_run.grid)
    assert v == pytest.approx(planar_run.outline.pappus_volume, rel=3e-3)


def test_gripper_fingers_see_the_planar_workspace(design: Design) -> None:
    run = montecarlo.gripper(design, 2_000_000, 1.0, seed=8, threads=1)
    plane = montecarlo.planar(design, 2_000_000, 1.0, seed=8, threads=1)
    areas = run.extra["finger_areas"]
    assert isinstance(areas, list) and len(areas) == design.segments
    # Same seed, same poses: every finger's cells are the planar cells mirrored (rho = bR - x).
    n = run.grid.size
    planar_img = plane.occ.reshape(plane.grid.shape)[:, ::-1]
    for j in range(design.segments):
        img = run.occ[j * n : (j + 1) * n].reshape(run.grid.shape)
        assert img.shape == planar_img.shape
        assert np.count_nonzero(img != planar_img) <= 4
        assert areas[j] == pytest.approx(plane.value, rel=1e-3)
    assert run.value == pytest.approx(sum(areas))


def test_each_fingers_tips_lie_in_its_radial_plane(design: Design) -> None:
    tips = montecarlo.gripper_tips(design, 5000, seed=9)
    for j, psi in enumerate(finger_azimuths(design)):
        normal = np.array([-math.sin(psi), math.cos(psi), 0.0])
        assert np.abs(tips[j] @ normal).max() < 1e-9
        # Distinct fingers are distinct planes: finger j's tips leave finger j+1's plane.
        other = finger_azimuths(design)[(j + 1) % design.segments]
        assert np.abs(tips[j] @ np.array([-math.sin(other), math.cos(other), 0.0])).max() > 10.0


@pytest.mark.parametrize("samples, cell", [(0, 1.0), (10, 0.0), (10, -2.0)])
def test_bad_arguments_are_refused(design: Design, samples: int, cell: float) -> None:
    with pytest.raises(ValueError):
        montecarlo.planar(design, samples, cell)


def test_progress_bar_counts_samples_on_stderr(design: Design, capsys: pytest.CaptureFixture[str]) -> None:
    montecarlo.planar(design, 400_000, 2.0, progress=True, chunk=8192)
    err = capsys.readouterr().err
    assert "planar" in err and "sample" in err
    montecarlo.planar(design, 400_000, 2.0, progress=False)
    assert capsys.readouterr().err == ""
