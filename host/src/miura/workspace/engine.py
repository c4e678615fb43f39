"""Threaded chunked driver for the Monte Carlo kernels.

Fresh full-size temporaries (80 MB for 10 million float64) cost more than the math itself, so
each thread owns a worker with preallocated buffers of CHUNK samples and its own occupancy grid,
and loops over cache-sized chunks. numpy ufuncs and Generator.random(out=...) release the GIL,
so threads over chunks use every core without copying data between processes. Each thread draws
from its own stream, spawned from one SeedSequence: a run is reproducible for a given seed and
thread count.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

# 65536 float64 = 512 KiB per buffer: two or three buffers are live at a time, so a ufunc streams
# through L2; smaller chunks lose more to the per-call overhead and to the threads meeting at the
# GIL between ufuncs (measured: 16 Ki ~ 30, 64 Ki ~ 45-50 M samples/s on two cores).
CHUNK = 65536


class Worker(Protocol):
    """One thread's state: draws ``count`` samples and bins them into ``occ``."""

    occ: NDArray[np.uint8]

    def step(self, count: int) -> None: ...


def default_threads() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def spawn_generators(seed: int | None, n: int) -> list[np.random.Generator]:
    """``n`` independent generators from one seed (None: fresh entropy)."""
    return [np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(n)]


def want_progress(disable: bool) -> bool:
    """Progress bars go to stderr, and only when someone is watching it."""
    return not disable and sys.stderr.isatty()


def shares(total: int, k: int) -> list[int]:
    """``total`` split over ``k`` parts as evenly as possible, the larger parts first."""
    return [total // k + (1 if i < total % k else 0) for i in range(k)]


def run_threads(jobs: Sequence[Callable[[], None]]) -> None:
    """Runs each job on its own thread (the first on this one) and re-raises the first error."""
    errors: list[BaseException] = []

    def guarded(job: Callable[[], None]) -> None:
        try:
            job()
        except BaseException as exc:  # re-raised on the calling thread
            errors.append(exc)

    threads = [threading.Thread(target=guarded, args=(job,), daemon=True) for job in jobs[1:]]
    for t in threads:
        t.start()
    guarded(jobs[0])
    for t in threads:
        t.join()
    if errors:
        raise errors[0]


def map_chunks(n: int, body: Callable[[int, int], None], threads: int | None = None, chunk: int = CHUNK) -> None:
    """Calls ``body(start, stop)`` over [0, n) in cache-sized chunks, each thread on one contiguous
    share: the element-wise form of the Monte Carlo loop, for arrays that are already there
    (miura.model.kinematics routes large FK and IK batches through it). ``body`` must only touch
    its own slice; numpy releases the GIL inside each ufunc."""
    if n <= 0:
        return
    k = max(1, min(threads if threads is not None else default_threads(), -(-n // chunk)))
    starts = np.cumsum([0, *shares(n, k)]).tolist()

    def share(lo: int, hi: int) -> Callable[[], None]:
        def job() -> None:
            for a in range(lo, hi, chunk):
                body(a, min(a + chunk, hi))

        return job

    run_threads([share(starts[i], starts[i + 1]) for i in range(k)])


class Pool:
    """Runs workers on threads; ``run`` can be called repeatedly to extend the same sample."""

    def __init__(self, workers: Sequence[Worker], chunk: int = CHUNK) -> None:
        if not workers:
            raise ValueError("need at least one worker")
        self.workers = list(workers)
        self.chunk = chunk
        self.done = 0

    def run(self, samples: int, progress: Callable[[int], None] | None = None) -> None:
        """Draw ``samples`` more samples, split evenly over the workers."""
        if samples < 0:
            raise ValueError(f"samples must be >= 0, got {samples}")
        k = len(self.workers)
        parts = shares(samples, k)
        if k == 1:
            self._loop(self.workers[0], parts[0], progress, None)
        else:
            lock = threading.Lock()

            def job(w: Worker, n: int) -> Callable[[], None]:
                return lambda: self._loop(w, n, progress, lock)

            run_threads([job(w, n) for w, n in zip(self.workers, parts)])
        self.done += samples

    def _loop(
        self, worker: Worker, n: int, progress: Callable[[int], None] | None, lock: threading.Lock | None
    ) -> None:
        chunk = self.chunk
        pending = 0
        last = time.monotonic()
        while n > 0:
            c = chunk if n >= chunk else n
            worker.step(c)
            n -= c
            if progress is not None:
                pending += c
                now = time.monotonic()
                # Report a few times a second, not per chunk: the bar takes the GIL.
                if now - last > 0.2 or n == 0:
                    if lock is None:
                        progress(pending)
                    else:
                        with lock:
                            progress(pending)
                    pending = 0
                    last = now

    def union(self) -> NDArray[np.uint8]:
        """The occupancy of all workers together (a new array)."""
        out = self.workers[0].occ.copy()
        for w in self.workers[1:]:
            np.bitwise_or(out, w.occ, out=out)
        return out


def checkpoints(total: int, first: int = 10_000, ratio: float = 2.0) -> list[int]:
    """Cumulative sample counts first, first*ratio, ... ending exactly at ``total``."""
    if total < 1:
        raise ValueError(f"samples must be >= 1, got {total}")
    out: list[int] = []
    n = float(min(first, total))
    while int(n) < total:
        out.append(int(n))
        n *= ratio
    out.append(total)
    return out


def progress_bar(total: int, desc: str, enabled: bool) -> tqdm[None] | None:
    """A sample-counting bar on stderr, or None when disabled."""
    if not enabled:
        return None
    return tqdm(total=total, desc=desc, unit="sample", unit_scale=True, file=sys.stderr, leave=False)
