"""Sweeps on the serial, processes and Dask backends: bitwise-identical result files, a SIGKILLed
sweep resumed to the bytes of an uninterrupted one, and an existing Dask scheduler on loopback.
"""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from geomagnav.core import fileio
from geomagnav.experiments.sweep import parse_sweep, run_sweep

from helpers.sweep_fake import BASE, files


def test_serial_processes_and_dask_write_bitwise_identical_results(tmp_path, fake_runner):
    """The real runner (gradient-2d on paper-clean with sensor noise) and the fake one."""
    real = parse_sweep({"missions": ["paper-clean"], "methods": ["gradient-2d"],
                        "seeds": [0, 1, 2], "grid": {"sensors.heading_noise_deg": [0.5, 3.0]}})
    outs = {}
    for backend in ("serial", "processes", "dask"):
        run_sweep(real, tmp_path / backend, backend=backend, workers=2, progress=False)
        run_sweep(parse_sweep(BASE), tmp_path / f"fake-{backend}", backend=backend, workers=2,
                  runner=fake_runner, progress=False)
        outs[backend] = (files(tmp_path / backend), files(tmp_path / f"fake-{backend}"),
                         (tmp_path / backend / "aggregate.json").read_bytes())
    assert len(outs["serial"][0]) == 6 and len(outs["serial"][1]) == 16
    assert outs["serial"] == outs["processes"] == outs["dask"]
    records = [json.loads(b) for b in outs["serial"][0].values()]
    assert all(r["result"]["method"] == "gradient-2d" and r["result"]["steps"] > 0 for r in records)
    assert len({r["result"]["distance_km"] for r in records}) == 6  # seeds and noise matter


KILL_SCRIPT = """
import sys
from geomagnav.experiments.sweep import parse_sweep, run_sweep
if __name__ == "__main__":  # spawn-safe: worker processes re-import this file
    cfg = parse_sweep({"missions": ["paper-clean"], "methods": ["m"], "seeds": {"count": 40},
                       "set": {"sleep": 0.05}})
    run_sweep(cfg, sys.argv[1], backend=sys.argv[2], workers=2, runner=sys.argv[3],
              progress=False)
"""


@pytest.mark.parametrize("backend", ["serial", pytest.param("processes", marks=pytest.mark.slow)])  # 10 s
def test_kill_and_resume_equals_uninterrupted(tmp_path, backend, fake_runner):
    env = dict(os.environ)  # with PYTHONPATH from fake_runner
    script = tmp_path / "sweep.py"
    script.write_text(KILL_SCRIPT)
    killed, full = tmp_path / "killed", tmp_path / "full"
    proc = subprocess.Popen([sys.executable, str(script), str(killed), backend, fake_runner], env=env,
                            start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        runs = killed / "runs"
        if runs.is_dir() and sum(1 for p in runs.iterdir() if p.suffix == ".json") >= 8:
            break
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker processes
    proc.wait()
    partial = files(killed)
    complete = {n: b for n, b in partial.items() if not n.startswith(fileio.TMP_PREFIX)}
    assert 8 <= len(complete) < 40
    for b in complete.values():  # what a kill leaves under a final name is a whole record
        rec = json.loads(b)
        body = {k: rec[k] for k in ("key", "task", "result")}
        assert rec["checksum"] == fileio.config_hash(body)
    subprocess.run([sys.executable, str(script), str(killed), backend, fake_runner], env=env, check=True)
    subprocess.run([sys.executable, str(script), str(full), "serial", fake_runner], env=env, check=True)
    resumed = files(killed)
    assert resumed == files(full) and len(resumed) == 40
    assert all(resumed[n] == b for n, b in partial.items() if not n.startswith(fileio.TMP_PREFIX))


def test_dask_scheduler_address_on_loopback(tmp_path, fake_runner):
    """--scheduler: an existing cluster (here a LocalCluster on 127.0.0.1) runs the sweep."""
    from dask.distributed import LocalCluster

    cfg = parse_sweep({**BASE, "grid": {}})
    run_sweep(cfg, tmp_path / "serial", backend="serial", runner=fake_runner, progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        out = run_sweep(cfg, tmp_path / "remote", backend="dask", runner=fake_runner, progress=False,
                        scheduler=cluster.scheduler_address.removeprefix("tcp://"))
    assert out.ran == 8 and files(tmp_path / "remote") == files(tmp_path / "serial")
