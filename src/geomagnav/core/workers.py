"""Worker processes, one helper for every layer: the executor's runs, the survey legs, training.

`process_pool` gives `Workers`, a `multiprocessing.Pool` whose workers compute on one thread each
(the pool supplies the parallelism) and ignore Ctrl-C, so that the parent alone sees it. Leaving
the pool by an exception (Ctrl-C included) terminates the workers at once, so nothing is left
running; a worker that dies (killed, out of memory) is an error, never a silent hang.
`sigint_deferred` holds a Ctrl-C that arrives while workers are being started and delivers it
afterwards, so it is never lost.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from multiprocessing import resource_tracker
from multiprocessing.pool import AsyncResult, Pool
from typing import Any

__all__ = ["THREAD_VARIABLES", "WorkerDied", "Workers", "default_workers", "init_worker", "process_pool",
           "sigint_deferred"]

POLL_SECONDS = 0.2  # how often a wait checks that every worker is alive

THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")


def default_workers(requested: int | None = None) -> int:
    """``requested``, or one worker per CPU."""
    return requested or max(1, os.cpu_count() or 1)


def init_worker(setup: Callable[..., None] | None = None, setup_args: tuple = ()) -> None:
    """Worker start-up: Ctrl-C ignored, one compute thread, then ``setup(*setup_args)``.

    tqdm's lock becomes a thread lock: a multiprocessing lock made in a worker would be
    reported as a leaked semaphore when the worker is terminated.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for var in THREAD_VARIABLES:
        os.environ[var] = "1"  # read by torch, BLAS and numba when they are first imported
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)
    from tqdm import tqdm

    tqdm.set_lock(threading.RLock())
    if setup is not None:
        setup(*setup_args)


@contextmanager
def sigint_deferred() -> Iterator[None]:
    """Hold Ctrl-C for the block; one that arrived is acted on (as before the block) when it ends.

    SIGINT is blocked in this thread, so processes started inside the block inherit it blocked
    until `init_worker` ignores it (a Ctrl-C cannot kill a half-started worker), and its Python
    handler only records, so a signal another thread receives is not lost either.
    """
    main = threading.current_thread() is threading.main_thread()
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum)) if main else None
    posix = hasattr(signal, "pthread_sigmask")
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if posix else None
    try:
        yield
    finally:
        if posix:
            # a Ctrl-C still pending for this thread is taken here (a poll: another thread may
            # have been handed it meanwhile, and its handler recorded it), and acted on below
            if hasattr(signal, "sigtimedwait") and signal.sigtimedwait({signal.SIGINT}, 0) is not None:
                received.append(signal.SIGINT)
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if main:
            signal.signal(signal.SIGINT, previous)
            if received and callable(previous):
                previous(signal.SIGINT, None)  # Python's default handler raises KeyboardInterrupt
            elif received and previous == signal.SIG_DFL:
                os.kill(os.getpid(), signal.SIGINT)


def _apply_chunk(job: tuple[Callable, list]) -> list:
    fn, items = job
    return [fn(item) for item in items]


class WorkerDied(RuntimeError):
    """A worker process ended without being asked to (killed, or out of memory)."""


class Workers:
    """A started pool: ``imap``, ``imap_unordered`` and ``apply_async`` + ``wait``, each of which
    raises `WorkerDied` instead of waiting for the result of a worker that died."""

    def __init__(self, pool: Pool):
        self.pool = pool
        self._pids = self._current()

    def _current(self) -> set[int]:
        return {proc.pid for proc in self.pool._pool}  # a dead worker is replaced: the set changes

    def check(self) -> None:
        """`WorkerDied` if any worker has ended since the pool started."""
        if self._current() != self._pids:
            raise WorkerDied("a worker process died (killed, or out of memory); finished results are kept")

    def _follow(self, it) -> Iterator[Any]:
        while True:
            try:
                yield it.next(timeout=POLL_SECONDS)
            except mp.TimeoutError:
                self.check()
            except StopIteration:
                return

    def imap(self, fn: Callable, items: Iterable, chunksize: int = 1) -> Iterator[Any]:
        """``fn`` of each item, in order; ``chunksize`` items go to a worker at a time."""
        items = list(items)
        chunks = [(fn, items[i:i + chunksize]) for i in range(0, len(items), chunksize)]
        for results in self._follow(self.pool.imap(_apply_chunk, chunks)):
            yield from results

    def imap_unordered(self, fn: Callable, items: Iterable) -> Iterator[Any]:
        """``fn`` of each item, as each finishes."""
        return self._follow(self.pool.imap_unordered(fn, items))

    def apply_async(self, fn: Callable, args: tuple = ()) -> AsyncResult:
        return self.pool.apply_async(fn, args)

    def wait(self, results: Iterable[AsyncResult], timeout: float = POLL_SECONDS) -> list[AsyncResult]:
        """Those of ``results`` that are ready, waiting up to ``timeout`` s for the first of them."""
        results = list(results)
        if results and not any(r.ready() for r in results):
            results[0].wait(timeout)
        self.check()
        return [r for r in results if r.ready()]


@contextmanager
def process_pool(workers: int, start: str = "spawn", *, setup: Callable[..., None] | None = None,
                 setup_args: tuple = ()) -> Iterator[Workers]:
    """A pool of ``workers`` processes started by ``start`` (``"spawn"``; ``"fork"`` for workers
    that inherit large read-only data through ``setup_args``), each set up by `init_worker`.

    The workers start inside `sigint_deferred`. Leaving the block normally closes the pool and
    waits for the workers; leaving it by an exception terminates them.
    """
    pool = None
    if hasattr(signal, "pthread_sigmask"):
        # multiprocessing starts its resource tracker with the first spawned process, and unblocks
        # SIGINT after it: started inside `sigint_deferred`, it would unblock Ctrl-C for the workers
        resource_tracker.ensure_running()
    try:
        with sigint_deferred():  # a Ctrl-C while the workers start is raised here, once they exist
            pool = mp.get_context(start).Pool(workers, init_worker, (setup, setup_args))
        yield Workers(pool)
    except BaseException:
        if pool is not None:
            pool.terminate()
            pool.join()
        raise
    pool.close()
    pool.join()
