"""Large FK / IK batches run in chunks on threads (miura.workspace.engine.map_chunks) and must give
exactly the bits of one whole-array evaluation of the same formulas."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from miura.model import kinematics as kin
from miura.model.design import Design, load_design
from miura.workspace.engine import map_chunks


@pytest.fixture(scope="module")
def d() -> Design:
    return load_design()


def _poses(d: Design, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo, span = d.beta_min - 0.01, d.beta_max - d.beta_min + 0.02  # a few beyond the range too
    return lo + span * rng.random(n), lo + span * rng.random(n)


def test_chunked_fk_is_bit_identical_to_one_evaluation(d: Design) -> None:
    n = kin.PARALLEL_MIN + 12_345  # chunks of unequal size, a short last one
    b1, b2 = _poses(d, n, 1)
    got = kin.fk(d, b1, b2)
    x, y = np.empty(n), np.empty(n)
    kin.fk_xy_into(d, b1, b2, x, y)
    s, theta = kin.arc(d, b1, b2)
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = theta / s
    for name, want in (("x", x), ("y", y), ("theta", theta), ("s", s), ("kappa", kappa)):
        assert np.array_equal(getattr(got, name), want, equal_nan=True), name


def test_chunked_fk_keeps_shape_and_broadcasts(d: Design) -> None:
    b1, _ = _poses(d, kin.PARALLEL_MIN * 2, 2)
    grid = b1.reshape(512, -1)
    got = kin.fk(d, grid, d.beta_max)  # broadcast scalar: the flat view must be of the broadcast
    small = kin.fk(d, grid[:3], d.beta_max)
    assert got.x.shape == grid.shape
    assert np.array_equal(got.x[:3], small.x) and np.array_equal(got.kappa[:3], small.kappa)


def test_chunked_ik_is_bit_identical_to_one_evaluation(d: Design) -> None:
    n = kin.PARALLEL_MIN + 777
    b1, b2 = _poses(d, n, 3)
    tip = kin.fk(d, b1, b2)
    # Unreachable targets among them: beyond the range, the origin, behind the base, a NaN.
    x, y = tip.x.copy(), tip.y.copy()
    x[:4], y[:4] = [0.0, 0.0, np.nan, 500.0], [0.0, -5.0, 1.0, 10.0]
    r1, r2, st = kin.ik_array(d, x, y)
    sol = kin.ik_solve(d, x, y)
    assert np.array_equal(st, sol.status)
    assert [int(v) for v in st[:4]] == [kin.IkStatus.origin, kin.IkStatus.behind_base, kin.IkStatus.origin,
                                       kin.IkStatus.theta_max]
    ok = sol.status == 0
    assert np.array_equal(r1[ok], np.clip(sol.beta1, d.beta_min, d.beta_max)[ok])
    assert np.array_equal(r2[ok], np.clip(sol.beta2, d.beta_min, d.beta_max)[ok])
    assert np.all(np.isnan(r1[~ok])) and np.all(np.isnan(r2[~ok]))
    assert np.count_nonzero(~ok) > 4  # the out-of-range poses were refused too


def test_round_trip_of_a_large_batch(d: Design) -> None:
    b1, b2 = _poses(d, kin.PARALLEL_MIN, 4)
    b1, b2 = np.clip(b1, d.beta_min, d.beta_max), np.clip(b2, d.beta_min, d.beta_max)
    tip = kin.fk(d, b1, b2)
    r1, r2, st = kin.ik_array(d, tip.x, tip.y)
    assert not np.any(st)
    assert np.degrees(max(np.max(np.abs(r1 - b1)), np.max(np.abs(r2 - b2)))) <= 1e-9


def test_map_chunks_covers_each_index_once_on_several_threads() -> None:
    n, seen, lock = 1_000_003, np.zeros(1_000_003, dtype=np.int64), threading.Lock()
    # Thread objects, not idents: the ident of a thread that has finished may be reused by the next.
    runners: set[threading.Thread] = set()

    def body(lo: int, hi: int) -> None:
        assert hi - lo <= 4096
        seen[lo:hi] += 1
        with lock:
            runners.add(threading.current_thread())

    map_chunks(n, body, threads=3, chunk=4096)
    assert np.all(seen == 1)
    assert len(runners) == 3
    map_chunks(0, body)  # nothing to do


def test_map_chunks_reraises_a_failing_chunk() -> None:
    def body(lo: int, hi: int) -> None:
        if lo <= 500_000 < hi:
            raise ZeroDivisionError("chunk failed")

    with pytest.raises(ZeroDivisionError, match="chunk failed"):
        map_chunks(1_000_000, body, threads=2, chunk=1000)
