"""Cases in this process or on a local spawn process pool whose workers die with the sweep."""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from softwet.sweep.engine import Case, Tracker, describe, failure, run_case


def run_inline(todo: list[Case], out: str, tracker: Tracker,
                allowed: tuple[str, ...]) -> None:
    """In this process: for debugging and small sweeps; same files as a pool."""
    tracker.running = 1
    tracker.show()
    for i, case in enumerate(todo):
        tracker.start(case)
        tracker.running = 1 if i + 1 < len(todo) else 0
        tracker.finish(run_case(case, out, allowed))


def _init_worker(parent: int, threads: int) -> None:
    """In a worker: share the cores with the other workers (MKL PARDISO's threads, read when
    MKL loads, i.e. with the first neo-Hookean case; the user's own setting wins), and die with
    the parent: on Linux the kernel sends SIGKILL when the parent dies (PR_SET_PDEATHSIG);
    elsewhere, and as a fallback, a thread polls the parent's pid."""
    os.environ.setdefault("MKL_NUM_THREADS", str(threads))
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except OSError:
            pass
    if os.getppid() != parent:  # the parent died before the watch was set
        os._exit(1)

    def poll() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=poll, daemon=True, name="softwet-parent-watch").start()


def _end_pool(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel what waits, end the workers (their cases stay pending)."""
    processes = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout=5)
        if p.is_alive():
            p.kill()


class LocalPool:
    """A spawn process pool of ``workers`` that outlives one sweep: a caller that runs many
    small sweeps (softwet.sweep.Evaluator) keeps its workers, and what they imported (NGSolve),
    from one to the next. ``end`` stops it; a pool broken by a dying worker is replaced."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None

    def get(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker,
                initargs=(os.getpid(), max(1, (os.cpu_count() or 1) // self.workers)))
        return self._pool

    def replace(self) -> ProcessPoolExecutor:
        self.end()
        return self.get()

    def end(self) -> None:
        if self._pool is not None:
            _end_pool(self._pool)
            self._pool = None


def run_pool(todo: list[Case], out: str, workers: int, tracker: Tracker,
              allowed: tuple[str, ...], keep: LocalPool | None = None) -> None:
    """A spawn process pool (NGSolve and forked BLAS threads do not mix): ``keep``, which stays
    open afterwards, or one of min(workers, cases) for this sweep.

    At most ``workers`` cases are submitted at a time, so the ones in flight are the ones
    running: if a worker process dies, only they are failed and the pool is replaced. The
    workers die with this process (_init_worker), and an interrupt ends them (_end_pool).
    """
    queue = deque(todo)
    local = keep or LocalPool(min(workers, len(todo)))
    n = local.workers
    pool = local.get()
    running: dict[Future, Case] = {}
    try:
        while queue or running:
            while queue and len(running) < n:
                case = queue.popleft()
                tracker.start(case)
                running[pool.submit(run_case, case, out, allowed)] = case
            tracker.running = len(running)
            tracker.show()
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = False
            for fut in finished:
                case = running.pop(fut)
                try:
                    res = fut.result()
                except BrokenProcessPool as err:
                    broken = True
                    res = failure(case, f"{describe(err)}: a worker process died running this "
                                         "case or one beside it")
                except Exception as err:  # noqa: BLE001 - e.g. an unpicklable result
                    res = failure(case, describe(err))
                tracker.running = len(running)
                tracker.finish(res)
            if broken:
                for case in running.values():
                    tracker.finish(failure(case, "BrokenProcessPool: a worker process died "
                                                  "running this case or one beside it"))
                running.clear()
                pool = local.replace()
    except BaseException:
        local.end()
        raise
    else:
        if keep is None:
            pool.shutdown(wait=True, cancel_futures=True)
