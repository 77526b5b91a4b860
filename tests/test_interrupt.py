"""Ctrl-C (SIGINT) and SIGTERM stop a real ``rtw sweep`` and ``rtw train`` at once, in one line, each
interrupted run with a last checkpoint it resumes from; nothing trains on (rtw.runs.interrupt)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from rtw.runs.checkpoints import load_checkpoint
from rtw.sweep.jobs import job_state
from rtw.sweep.profiles import Job, load_profile
from rtw.sweep.runner import sweep
from rtw.train.loop import train

REPO = Path(__file__).resolve().parent.parent
TIME_COLUMNS = ["wall_s", "rollout_s", "cpu_s"]
GONE_WITHIN_S = 15.0

# three nav runs of 80 short iterations (seconds each): two in flight on two workers, one queued
PROFILE = """extends = "smoke"
[sweep]
tasks = ["nav"]
methods = ["er"]
seeds = [0, 1, 2]
[nav]
total_timesteps = 10240
[nav.eval]
every_iterations = 40
"""


def rtw_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "rtw", *args]


def start(cmd: list[str]) -> subprocess.Popen:
    """``cmd`` with this checkout's rtw (cwd and PYTHONPATH: the pool's workers inherit them)."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (psutil if installed, else /proc)."""
    try:
        import psutil

        return {p.pid for p in psutil.Process(pid).children(recursive=True)}
    except ImportError:
        pass
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, ppid in parents.items() if ppid in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped, does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    except OSError:  # no /proc (macOS): ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True
    return state not in ("Z", "X")


def wait_for(condition, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"exited early ({proc.returncode}): {proc.stderr.read()[-3000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("timed out waiting for the runs to start")
        time.sleep(0.05)


def rows(folder: Path) -> int:
    try:
        return len(pd.read_csv(folder / "progress.csv"))
    except (FileNotFoundError, pd.errors.EmptyDataError):
        return 0


def messages(stderr: str) -> list[str]:
    """The lines of ``stderr`` that are not the progress bar's."""
    lines = [part.strip() for line in stderr.splitlines() for part in line.split("\r")]
    return [line for line in lines if line and not re.match(r"^sweep \S+:\s+\d+%\|", line)]


def stop_sweep(tmp_path: Path, signum: int, backend: str = "local") -> tuple[subprocess.Popen, str, list[Path], float]:
    """A real ``rtw sweep`` of PROFILE on two workers, signalled once both runs have started: its process,
    stderr, the folders of the three runs and how long it and every process under it took to go."""
    profile = tmp_path / "stopme.toml"
    profile.write_text(PROFILE)
    out = tmp_path / "out"
    cmd = ["sweep", "--profile", str(profile), "--out", str(out), "--workers", "2", "--data", str(tmp_path / "data")]
    proc = start(rtw_command(*cmd, "--backend", backend, "--progress-every", "0"))
    folders = [Job("nav", "er", s).folder(out, "stopme") for s in range(3)]
    wait_for(lambda: rows(folders[0]) >= 1 and rows(folders[1]) >= 1, proc)
    family = descendants(proc.pid)  # two workers and multiprocessing's resource tracker (Ray: its cluster)
    assert len(family) >= 2, family
    t0 = time.monotonic()
    os.kill(proc.pid, signum)
    stdout, stderr = proc.communicate(timeout=GONE_WITHIN_S)
    assert stdout.startswith(f"sweep stopme: 3 runs to do, backend={backend}, workers=2\n"), stdout
    while any(alive(p) for p in family) and time.monotonic() - t0 < GONE_WITHIN_S:
        time.sleep(0.05)
    took = time.monotonic() - t0
    assert not [p for p in family if alive(p)], f"left running: {family}"
    return proc, stderr, folders, took


def test_ctrl_c_stops_a_sweep_and_its_workers_and_the_rerun_finishes_their_runs(tmp_path):
    proc, stderr, folders, took = stop_sweep(tmp_path, signal.SIGINT)
    assert took < GONE_WITHIN_S and proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    lines = messages(stderr)
    assert len(lines) == 1, lines
    line = lines[0]  # the one line: what stopped, how to resume
    assert re.fullmatch(
        r"sweep stopme: stopped by SIGINT; 2 runs in flight saved a checkpoint \(nav/er/seed\d at iteration "
        r"\d+/80, nav/er/seed\d at iteration \d+/80\); 1 run not started; rerun the same command to resume",
        line,
    ), line
    for folder in folders[:2]:  # each in flight saved where it was; the progress agrees
        saved = len(load_checkpoint(folder / "checkpoint.pt")["rows"])
        assert f"{folder.name} at iteration {saved}/80" in line
        assert 1 <= saved < 80 and rows(folder) == saved and not (folder / "eval.json").exists()
        assert not (folder / "lock").exists()
    assert not folders[2].exists()  # the queued run never started
    assert "stopped by SIGINT" in (tmp_path / "out" / "stopme" / "sweep.log").read_text()
    # rerunning the same sweep finishes them, every run to its configured number of steps
    profile = load_profile(tmp_path / "stopme.toml")
    results = sweep(tmp_path / "stopme.toml", tmp_path / "out", workers=1, echo=lambda _: None, data=None)
    assert len(results) == 3 and all("error" not in r for r in results), results
    total = profile.run_config("nav", "er", 0).total_timesteps
    for seed, folder in enumerate(folders):
        assert job_state(Job("nav", "er", seed), tmp_path / "out", "stopme") == "done"
        progress = pd.read_csv(folder / "progress.csv")
        assert progress["iteration"].tolist() == list(range(80)) and progress["timesteps"].iloc[-1] == total
        assert json.loads((folder / "eval.json").read_text())["timesteps"] == total


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_sigterm_stops_a_sweep_and_its_workers_and_sigkill_leaves_no_orphan(tmp_path, signum):
    """``kill -TERM <sweep>`` stops it as Ctrl-C does (143); after ``kill -9 <sweep>`` the workers notice
    that their parent is gone, save their runs and leave too: nothing trains on under PID 1."""
    proc, stderr, folders, took = stop_sweep(tmp_path, signum)
    assert took < GONE_WITHIN_S
    if signum == signal.SIGTERM:
        assert proc.returncode == 143 and "Traceback" not in stderr
        assert messages(stderr)[-1].startswith("sweep stopme: stopped by SIGTERM; 2 runs in flight saved")
    else:
        assert proc.returncode == -signal.SIGKILL
    for folder in folders[:2]:
        saved = len(load_checkpoint(folder / "checkpoint.pt")["rows"])
        assert saved >= 1 and rows(folder) == saved and not (folder / "eval.json").exists()
    assert not folders[2].exists()


def test_ctrl_c_stops_rtw_train_in_one_line_and_the_run_resumes_to_the_uninterrupted_one(tmp_path):
    profile = tmp_path / "stopme.toml"
    profile.write_text(PROFILE)
    cfg = load_profile(profile).run_config("nav", "er", 0)
    folder = Job("nav", "er", 0).folder(tmp_path / "out", "stopme")
    proc = start(rtw_command("train", "--task", "nav", "--method", "er", "--profile", str(profile), "--out",
                             str(tmp_path / "out"), "--no-progress"))  # fmt: skip
    wait_for(lambda: rows(folder) >= 3, proc)
    os.kill(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=GONE_WITHIN_S)
    assert proc.returncode == 130 and stdout == ""
    saved = len(load_checkpoint(folder / "checkpoint.pt")["rows"])
    assert stderr == (
        f"rtw train: stopped by SIGINT: nav/er/seed0 at iteration {saved}/80, checkpoint {folder / 'checkpoint.pt'}; "
        "rerun the same command to resume\n"
    )
    assert 3 <= saved < 80 and rows(folder) == saved and not (folder / "lock").exists()
    resumed = train(cfg, folder)
    full = train(cfg, tmp_path / "full")
    pd.testing.assert_frame_equal(
        pd.read_csv(full.dir / "progress.csv").drop(columns=TIME_COLUMNS),
        pd.read_csv(resumed.dir / "progress.csv").drop(columns=TIME_COLUMNS),
    )
    ef = json.loads((full.dir / "eval.json").read_text())["summary"]
    assert json.loads((resumed.dir / "eval.json").read_text())["summary"] == ef


def test_a_second_signal_exits_at_once_in_one_line(tmp_path):
    """The first signal asks for a clean stop; a second one, before that is done, exits at once."""
    code = (
        "import os, signal, time\n"
        "from rtw.runs import interrupt\n"
        "with interrupt.graceful('rtw sweep'):\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    time.sleep(0.2)\n"
        "    assert interrupt.requested() == signal.SIGINT\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    time.sleep(30)\n"
    )
    proc = start([sys.executable, "-c", code])
    _, stderr = proc.communicate(timeout=GONE_WITHIN_S)
    assert proc.returncode == 130
    assert stderr.strip() == "rtw sweep: SIGINT again: exiting now; runs resume from their last checkpoint"


def test_ctrl_c_stops_a_sweep_on_a_local_ray_cluster_and_the_cluster(tmp_path):
    """On Ray the stop cancels the tasks: the queued one never starts, the running ones stop as from a
    Ctrl-C (a last checkpoint each); the local cluster the sweep started is shut down with it."""
    pytest.importorskip("ray")
    proc, stderr, folders, took = stop_sweep(tmp_path, signal.SIGINT, "ray")
    assert took < GONE_WITHIN_S and proc.returncode == 130 and "Traceback" not in stderr, stderr
    assert re.search(r"stopped by SIGINT; 2 runs in flight saved a checkpoint .*; 1 run not started", stderr)
    for folder in folders[:2]:
        saved = len(load_checkpoint(folder / "checkpoint.pt")["rows"])
        assert saved >= 1 and rows(folder) == saved and not (folder / "eval.json").exists()
    assert not folders[2].exists()
