"""Run-folder locks: a file ``lock`` holding the pid of the process that runs the job, so that two
sweeps on one ``out`` folder never run a job twice, and a lock left by a dead process is taken over."""

from __future__ import annotations

import os
import time
from pathlib import Path

_LOCK_WRITE_GRACE_S = 10.0


def lock_is_held(lock: Path) -> bool:
    """Whether ``lock`` exists and names a live process (one of another user counts as live).

    A lock without a valid process id is held while it is younger than ``_LOCK_WRITE_GRACE_S``:
    its creator is between creating and writing it; after that it is stale (a crash in between).
    """
    try:
        text = lock.read_text().strip()
        pid = int(text) if text.isdigit() else 0
        if pid <= 0:
            return time.time() - lock.stat().st_mtime < _LOCK_WRITE_GRACE_S
        os.kill(pid, 0)
    except (ProcessLookupError, FileNotFoundError):
        return False
    except PermissionError:
        return True
    return True


def take_lock(lock: Path) -> bool:
    """Create ``lock`` holding this process id, atomically; a lock left by a dead process is taken over.
    ``False`` if a live process holds it (two sweeps on one ``out`` folder never run a job twice)."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            if lock_is_held(lock):
                return False
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(str(os.getpid()))
        return True
    return False
