"""The process helper: Ctrl-C is never lost while workers start, and no worker outlives a pool."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from geomagnav.core import workers
from geomagnav.core.workers import WorkerDied, process_pool, sigint_deferred


@pytest.fixture(autouse=True)
def _ctrl_c_raises():
    """Ctrl-C raises KeyboardInterrupt here even where the suite runs as a shell's background job,
    which starts with Ctrl-C ignored (and then rightly ignores it)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _square(x: int) -> int:
    return x * x


def _die(_: int) -> int:
    os._exit(9)


def test_a_ctrl_c_inside_the_deferred_block_is_raised_when_it_ends():
    reached_end = False
    with pytest.raises(KeyboardInterrupt):
        with sigint_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            reached_end = True  # not interrupted here
    assert reached_end


def test_a_ctrl_c_while_the_workers_start_stops_the_pool_and_its_workers(monkeypatch):
    real = mp.get_context
    started = []

    class Context:
        def __init__(self, method):
            self.ctx = real(method)

        def Pool(self, *args, **kwargs):  # noqa: N802 (multiprocessing's name)
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C exactly while the workers are being started
            pool = self.ctx.Pool(*args, **kwargs)
            started.extend(pool._pool)
            return pool

    monkeypatch.setattr(workers.mp, "get_context", Context)
    with pytest.raises(KeyboardInterrupt):
        with process_pool(2, "spawn") as pool:
            list(pool.imap(_square, range(4)))
    assert len(started) == 2 and not any(p.is_alive() for p in started)


def test_results_come_back_in_order_and_workers_ignore_ctrl_c():
    with process_pool(2, "spawn") as pool:
        assert list(pool.imap(_square, range(10), chunksize=3)) == [x * x for x in range(10)]
        for proc in pool.pool._pool:
            os.kill(proc.pid, signal.SIGINT)  # ignored by the workers: the parent decides
        assert sorted(pool.imap_unordered(_square, range(5))) == [0, 1, 4, 9, 16]


def test_a_worker_that_dies_is_an_error_not_a_hang():
    with pytest.raises(WorkerDied):
        with process_pool(1, "spawn") as pool:
            list(pool.imap(_die, range(2)))


_WORKER_MASKS = """
from pathlib import Path
from geomagnav.core.workers import process_pool
with process_pool(2, "spawn") as pool:
    status = [pool.apply_async(Path.read_text, (Path("/proc/self/status"),)) for _ in range(4)]
    for s in status:
        print(s.get().split("SigBlk:")[1].split()[0])
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
def test_spawned_workers_start_with_ctrl_c_blocked_in_a_fresh_process():
    """multiprocessing's resource tracker, started with the first spawned worker, unblocks
    SIGINT in its parent; the pool's workers must still inherit it blocked (a fresh interpreter:
    in this one the tracker already runs)."""
    out = subprocess.run([sys.executable, "-c", _WORKER_MASKS], capture_output=True, text=True, timeout=120,
                         check=True).stdout.split()
    assert len(out) == 4
    assert all(int(mask, 16) & (1 << (signal.SIGINT - 1)) for mask in out), out
