"""Killed, interrupted and torn training runs: never a half-written model, never a stray worker.

- ``geomagnav train`` killed (SIGKILL) part-way leaves a directory that either loads a whole
  model (weights matching its sidecar's SHA-256) or is refused with ModelFileError; rerunning
  the same command then gives the bytes an uninterrupted run gives (training is seeded and
  deterministic on the CPU, so "resume" is "redo" and lands on the same file).
- Ctrl-C (SIGINT to the process group, or to the command alone) during the survey or while the
  networks train side by side exits with status 130, no traceback, and no worker left running.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from geomagnav.core.errors import ModelFileError
from geomagnav.learning.io import default_model_dir, load_model, model_files

SCRIPT = Path(sys.executable).parent / "geomagnav"
TINY = "epochs = 2\ncalibration_legs = 2\n[data]\nn_missions = 12\nmax_steps = 60\n"


_STARTED: list[subprocess.Popen] = []  # the commands the running test started


@pytest.fixture(autouse=True)
def _no_command_outlives_its_test():
    """A test that fails part-way (a timeout) must not leave ``geomagnav train`` running, where it
    would slow every later test: what the test started and is still running is killed, with its
    process group when it has its own."""
    yield
    while _STARTED:
        proc = _STARTED.pop()
        if proc.poll() is None:
            try:
                if os.getpgid(proc.pid) == proc.pid:
                    os.killpg(proc.pid, signal.SIGKILL)
                else:
                    proc.kill()
            except ProcessLookupError:
                pass
            proc.wait()


def _default_sigint() -> None:
    """Ctrl-C's default action in the command, which a shell's background job (`make test &`)
    would otherwise start with Ctrl-C ignored, and so never stop on it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _popen(args: list[str], **popen) -> subprocess.Popen:
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_default_sigint,
                            **popen)
    _STARTED.append(proc)
    return proc


def _train(config: Path, out: Path, *options: str, **popen) -> subprocess.Popen:
    return _popen([str(SCRIPT), "train", "--config", str(config), "--out", str(out),
                   "--no-ablation", "--json", *options], **popen)


def _files(directory: Path) -> tuple[bytes, bytes]:
    weights, sidecar = model_files(directory)
    return weights.read_bytes(), sidecar.read_bytes()


@pytest.mark.slow  # four train commands, two of them killed: 16 s
def test_killed_training_is_never_read_as_complete_and_a_rerun_equals_an_uninterrupted_one(tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY)
    reference = _train(config, tmp_path / "reference")
    killed_dir = tmp_path / "killed"
    shutil.copytree(default_model_dir(), killed_dir)  # an older complete model is there
    victims = []
    for delay in (2.5, 4.5):
        proc = _train(config, killed_dir)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        victims.append(proc.returncode)
        try:
            model, meta = load_model(killed_dir)  # whole: the old model or the new one
            assert meta.window >= 2
        except ModelFileError:
            pass  # refused, never half-read
    assert reference.wait(timeout=300) == 0, reference.stderr.read().decode()
    assert -signal.SIGKILL in victims  # at least one run really died mid-way
    rerun = _train(config, killed_dir)
    assert rerun.wait(timeout=300) == 0, rerun.stderr.read().decode()
    assert _files(killed_dir) == _files(tmp_path / "reference")
    load_model(killed_dir)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("target", ["group", "parent"])
def test_ctrl_c_during_the_survey_stops_training_and_its_workers(tmp_path, target):
    """SIGINT to the process group (Ctrl-C in a terminal) or to the command alone (kill -INT)."""
    config = tmp_path / "many.toml"
    config.write_text("[data]\nn_missions = 3000\n")  # a survey of many seconds
    proc = _train(config, tmp_path / "m", "--workers", "2", start_new_session=True)
    time.sleep(2.0)
    if target == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err.decode()
    assert "Traceback" not in err.decode()
    assert not (tmp_path / "m").exists() or not any((tmp_path / "m").iterdir())
    deadline = time.monotonic() + 5.0  # a loaded machine may take a moment to end the workers
    while _live_processes(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _live_processes(proc.pid)  # no worker outlives the command (zombies awaiting init's reaping aside)


def _live_processes(group: int) -> list[int]:
    """Pids of the process group's members that still run (zombies, awaiting their reaper, do not)."""
    live = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            live.append(int(stat.parent.name))
    return live


def _spawned(pids: list[int]) -> list[int]:
    """Those of ``pids`` started by multiprocessing's spawn (the training workers; the survey's are forked)."""
    out = []
    for pid in pids:
        try:
            if b"spawn_main" in (Path("/proc") / str(pid) / "cmdline").read_bytes():
                out.append(pid)
        except OSError:
            continue
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize(("target", "wait"), [("group", 1.0), ("parent", 1.0), ("group", 0.0)],
                         ids=["group", "parent", "group-while-workers-import"])
def test_ctrl_c_while_the_networks_train_side_by_side_stops_every_worker(tmp_path, target, wait):
    """``wait`` s after both workers exist: into their first epochs, or at once (still importing,
    before they ignore Ctrl-C)."""
    config = tmp_path / "long.toml"
    config.write_text("epochs = 400\ncalibration_legs = 2\n[data]\nn_missions = 40\nmax_steps = 60\n")
    proc = _popen([str(SCRIPT), "train", "--config", str(config), "--out", str(tmp_path / "m"),
                   "--workers", "2"], start_new_session=True)
    deadline = time.monotonic() + 120.0  # the survey takes < 1 s; then two spawned workers train
    while len(_spawned(_live_processes(proc.pid))) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert len(_spawned(_live_processes(proc.pid))) == 2  # the two training workers are running
    time.sleep(wait)
    if target == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    text = err.decode()
    assert proc.returncode == 130, text
    assert "training 2 networks" in text  # interrupted while training, not in the survey
    assert "Traceback" not in text and "leaked" not in text
    deadline = time.monotonic() + 5.0
    while _live_processes(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _live_processes(proc.pid)  # no worker outlives the command
