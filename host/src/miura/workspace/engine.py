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
        shares = [samples // k + (1 if i < samples % k else 0) for i in range(k)]
        if k == 1:
            self._loop(self.workers[0], shares[0], progress, None)
        else:
            errors: list[BaseException] = []
            lock = threading.Lock()
            threads = [
                threading.Thread(target=self._guarded, args=(w, n, progress, lock, errors), daemon=True)
                for w, n in zip(self.workers, shares)
            ]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            if errors:
                raise errors[0]
        self.done += samples

    def _guarded(
        self,
        worker: Worker,
        n: int,
        progress: Callable[[int], None] | None,
        lock: threading.Lock,
        errors: list[BaseException],
    ) -> None:
        try:
            self._loop(worker, n, progress, lock)
        except BaseException as exc:  # re-raised on the calling thread
            errors.append(exc)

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
