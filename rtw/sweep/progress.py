"""Progress of the runs in flight during a sweep: one line per running job, on the terminal and in a log.

A sweep's workers may be other processes or other machines (Ray), so progress is read where every
run already writes it: the lock file of a running job and the ``progress.csv`` it appends to after
every iteration (:mod:`rtw.train.loop`). :class:`SweepMonitor` polls them from a thread of the sweep's
own process and writes, every ``interval_s``, a line per run in flight::

    [00:41:07] in flight walker/er/seed0: 410k/1.00M steps (41 %), success 0.00, held-out 1.00 (primary return 812.3),
    9.9 min, ~14.2 min left  (one line)

to the terminal (through the sweep's ``echo``) and, with a time stamp, to ``<out>/[<group>/]<profile>/sweep.log``,
which also receives every finished-run line.
"""

from __future__ import annotations

import csv
import json
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

LOG_NAME = "sweep.log"


@dataclass(frozen=True)
class InFlight:
    """What a running job has done so far."""

    name: str
    """``task/method/seedN``."""
    elapsed_s: float
    """Wall time since the job took its lock (s)."""
    timesteps: int | None = None
    """Environment steps trained so far (``None`` for evaluation jobs, which write no progress)."""
    total_timesteps: int | None = None
    """Steps the run trains for."""
    success: float | None = None
    """Success rate of the training episodes of the last iteration (0-1)."""
    held_out: float | None = None
    """Success rate of the last periodic held-out evaluation (0-1)."""
    train_wall_s: float | None = None
    """The run's training wall time so far, over every session of a resumed run (s; ``progress.csv``)."""
    held_out_return: float | None = None
    """Mean primary-term return per episode of that evaluation (the task's reward units): on a Gymnasium
    task, whose success is only "did not fall", the figure that tells how a run is doing."""

    def line(self) -> str:
        text = f"in flight {self.name}: "
        if self.timesteps is None or not self.total_timesteps:
            return text + f"evaluating, {self.elapsed_s / 60:.1f} min"
        frac = self.timesteps / self.total_timesteps
        text += f"{format_steps(self.timesteps)}/{format_steps(self.total_timesteps)} steps ({100 * frac:.0f} %)"
        if self.success is not None:
            text += f", success {self.success:.2f}"
        if self.held_out is not None:
            text += f", held-out {self.held_out:.2f}"
            if self.held_out_return is not None:
                text += f" (primary return {self.held_out_return:.1f})"
        text += f", {self.elapsed_s / 60:.1f} min"
        spent = self.train_wall_s if self.train_wall_s else self.elapsed_s  # a resumed run: its whole time
        if 0 < frac < 1:
            text += f", ~{spent * (1 - frac) / frac / 60:.1f} min left"
        return text


def format_steps(n: int) -> str:
    """``1.23M`` or ``456k`` environment steps."""
    return f"{n / 1e6:.2f}M" if n >= 1e6 else f"{n / 1e3:.0f}k"


def finite_number(text: str | None) -> float | None:
    """A ``progress.csv`` cell as a finite float, or ``None`` if it is empty, not a number, NaN or infinite."""
    try:
        x = float(text) if text not in (None, "") else None
    except ValueError:
        return None
    return x if x is not None and math.isfinite(x) else None


def read_in_flight(
    folder: Path, name: str, now: float | None = None, is_running: Callable[[Path], bool] | None = None
) -> InFlight | None:
    """The progress of the job running in ``folder``, or ``None`` if no job holds its lock.

    :param is_running: whether the lock file names a live process (default: the lock's existence).
    """
    lock = folder / "lock"
    if is_running is not None and not is_running(lock):
        return None
    try:
        started = lock.stat().st_mtime
    except FileNotFoundError:
        return None
    elapsed = (time.time() if now is None else now) - started
    progress = folder / "progress.csv"
    if not progress.exists():
        return InFlight(name, elapsed)
    with open(progress, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        return InFlight(name, elapsed)
    total = None
    if (folder / "config.json").exists():
        total = int(json.loads((folder / "config.json").read_text())["total_timesteps"])
    evaluated = next((r for r in reversed(rows) if finite_number(r.get("eval_success_rate")) is not None), {})
    held_out, held_out_return = (finite_number(evaluated.get(k)) for k in ("eval_success_rate", "eval_primary_return"))
    last = rows[-1]
    steps = finite_number(last.get("timesteps"))
    success, wall = finite_number(last.get("success_rate")), finite_number(last.get("wall_s"))
    steps = None if steps is None else int(steps)
    return InFlight(name, elapsed, steps, total, success, held_out, wall, held_out_return)


class SweepMonitor:
    """Every ``interval_s``, the runs in flight among ``jobs`` (``(name, folder)`` pairs) to ``echo`` and
    to the log; :meth:`log` appends any other line (finished runs) to the log.

    Use as a context manager around the sweep; ``interval_s <= 0`` logs finished runs only.
    ``is_running`` tells a live job's lock from one a killed process left (:func:`read_in_flight`).
    """

    def __init__(
        self,
        jobs: Sequence[tuple[str, Path]],
        log_path: Path,
        echo: Callable[[str], Any] = print,
        interval_s: float = 60.0,
        is_running: Callable[[Path], bool] | None = None,
    ) -> None:
        self.jobs, self.log_path, self.echo, self.interval_s = list(jobs), Path(log_path), echo, interval_s
        self.is_running = is_running
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._write = threading.Lock()

    def log(self, line: str) -> None:
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        with self._write:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.log_path, "a") as fh:
                fh.write("".join(f"[{stamp}] {part}\n" for part in line.splitlines() or [""]))

    def poll(self) -> list[InFlight]:
        """The runs in flight now, each shown on the terminal and logged."""
        now = time.time()
        found = [
            p for name, folder in self.jobs if (p := read_in_flight(folder, name, now, self.is_running)) is not None
        ]
        for p in found:
            line = p.line()
            self.echo(f"[{time.strftime('%H:%M:%S')}] {line}")
            self.log(line)
        return found

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            self.poll()

    def __enter__(self) -> SweepMonitor:
        if self.interval_s > 0:
            self._thread = threading.Thread(target=self._loop, name="sweep-progress", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
