"""Stopping ``rtw train`` and ``rtw sweep`` on Ctrl-C (SIGINT) or SIGTERM, at a clean point.

The first signal only *requests* a stop (:func:`request`): the training loop notices it at its next
environment step (:func:`check`, also called by every evaluation loop) and writes, as the run's last
checkpoint, the state of the last iteration boundary, which it keeps serialised (an iteration shorter
than a second runs to its end first: :class:`rtw.train.loop.Run`); the resumed run is then the
uninterrupted one. No new job starts; the command prints one line (what stopped, how to resume) and
exits with ``128 + signal`` (130, 143). A second signal exits at once (:func:`graceful`), killing a
sweep's workers first.

A sweep's pool workers (:func:`worker_init`) ignore SIGINT, which a terminal sends to the whole process
group (so a Ctrl-C reaches them once, through the sweep, and never counts twice), and stop on SIGTERM,
on the sweep's stop flag, or as soon as their parent is gone: none trains on as an orphan.
"""

from __future__ import annotations

import atexit
import os
import signal
import sys
import threading
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)
WATCH_EVERY_S = 0.2
"""How often a pool worker looks at its sweep's stop flag and at its parent (s)."""
ORPHAN_GRACE_S = 30.0
"""A worker whose parent is gone has this long to write its last checkpoint before it exits anyway (s)."""

_requested: int | None = None
_orphaned = False
_busy = False
_stop_flag: Any = None
_children: set[int] = set()
_command = "rtw"
_defer_second = 0
_held = False
_second: int | None = None


class Interrupted(BaseException):
    """Raised at a clean point once a stop was requested (:func:`check`).

    A ``BaseException``, as ``KeyboardInterrupt`` is, so that no ``except Exception`` takes it for an
    error. ``checkpoint`` says what the interrupted run saved (:class:`rtw.train.loop.Run` sets it);
    ``results``, for a sweep, every job's result so far.
    """

    def __init__(self, signum: int, message: str = "") -> None:
        super().__init__(message or f"stopped by {signal_name(signum)}")
        self.signum = signum
        self.checkpoint: dict[str, Any] | None = None
        self.results: list[dict[str, Any]] = []

    @property
    def message(self) -> str:
        return str(self.args[0])

    @property
    def exit_code(self) -> int:
        """``128 + signal``: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def request(signum: int = signal.SIGTERM) -> None:
    """Ask the running job to stop at its next clean point (the first request's signal is kept)."""
    global _requested
    if _requested is None:
        _requested = signum


def requested() -> int | None:
    """The signal of the pending stop request, or ``None``."""
    return _requested


def stop_pending() -> bool:
    """Whether a stop was requested here, or (in a pool worker) by the sweep: a job about to start must not."""
    return _requested is not None or (_stop_flag is not None and bool(_stop_flag.value))


def clear() -> None:
    """Forget a stop request (a new command may run in this process)."""
    global _requested, _second
    _requested = _second = None


def check() -> None:
    """Raise :class:`Interrupted` if a stop was requested and is not held back (:func:`hold`); called at
    every step of training and evaluation."""
    if _requested is not None and not _held:
        raise Interrupted(_requested)


def hold(on: bool) -> None:
    """While on, :func:`check` does not raise: the training loop runs on to a point where it can stop
    cleanly (:class:`rtw.train.loop.Run`: the end of an iteration it has no snapshot of)."""
    global _held
    _held = on


@contextmanager
def children(pids: Iterable[int]) -> Iterator[None]:
    """While inside, a second signal kills these child processes too (:func:`graceful`)."""
    pids = list(pids)
    _children.update(pids)
    try:
        yield
    finally:
        _children.difference_update(pids)


def _kill_children() -> None:
    for pid in list(_children):
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _release_semaphores() -> None:
    """Unlink this process's ``multiprocessing`` semaphores (a pool's queues) before an
    ``os._exit``, as their finalizers would: the resource tracker then has no leak to warn about."""
    try:
        from multiprocessing import synchronize, util

        for finalizer in list(util._finalizer_registry.values()):
            if getattr(finalizer, "_callback", None) is synchronize.SemLock._cleanup:
                finalizer()
    except Exception:  # best effort: at worst the tracker unlinks them and says so
        pass


def exit_now(signum: int) -> None:
    """A second signal's exit: kill the processes of :func:`children`, say so in one line, and leave
    with ``128 + signal``, skipping every cleanup (the checkpoints on disk are complete: atomic writes)."""
    _kill_children()
    _release_semaphores()
    line = f"\n{_command}: {signal_name(signum)} again: exiting now; runs resume from their last checkpoint\n"
    try:
        os.write(2, line.encode())  # not sys.stderr: the handler may have interrupted a write to it
    except OSError:
        pass
    os._exit(128 + signum)


@contextmanager
def second_deferred() -> Iterator[None]:
    """While inside, a second signal does not exit from its handler: it is recorded
    (:func:`second_requested`) for the code inside, which cleans up fast (a Ray cluster) and calls
    :func:`exit_now`."""
    global _defer_second
    _defer_second += 1
    try:
        yield
    finally:
        _defer_second -= 1


def second_requested() -> int | None:
    """The signal of a second request made inside :func:`second_deferred`, or ``None``."""
    return _second


@contextmanager
def graceful(command: str = "rtw") -> Iterator[None]:
    """SIGINT and SIGTERM request a stop (:func:`request`) while inside; a second one of them kills the
    processes registered with :func:`children`, prints one line and exits at once (:func:`exit_now`).

    Outside the main thread (where no signal handler can be set) it does nothing.
    """
    global _command
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _command = command

    def handler(signum: int, frame: Any) -> None:
        global _second
        if _requested is None:
            request(signum)
        elif _defer_second and _second is None:
            _second = signum
        else:
            exit_now(signum)

    old = {s: signal.signal(s, handler) for s in SIGNALS}
    try:
        yield
    finally:
        if _requested is None:  # after a stop, the handler stays: another signal while exiting exits at once
            for s, h in old.items():
                signal.signal(s, h)


@contextmanager
def deferred() -> Iterator[None]:
    """SIGINT and SIGTERM are held back (blocked) in this thread while inside, and handled on leaving."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


@contextmanager
def children_ignore_signals() -> Iterator[None]:
    """Processes started inside (by ``spawn``/``fork``/``forkserver``) inherit SIGINT and SIGTERM ignored.

    A signal that arrives meanwhile is held back (blocked) and delivered to this process's own handler on
    leaving, not lost. The children install their own handlers (:func:`worker_init`).
    """
    on_main = threading.current_thread() is threading.main_thread()
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    old = {s: signal.signal(s, signal.SIG_IGN) for s in SIGNALS} if on_main else {}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


# --- in a sweep's pool workers -------------------------------------------------------------------
def worker_init(parent_pid: int, stop: Any) -> None:
    """Initializer of a sweep's pool worker: SIGINT ignored, SIGTERM requests a stop, and a thread
    requests one when ``stop`` (a shared ``multiprocessing.RawValue``, lock-free, that the sweep sets
    to 1) is set or the parent is gone."""
    global _stop_flag
    _stop_flag = stop
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda signum, frame: request(signum))
    threading.Thread(target=_watch, args=(parent_pid, stop), name="rtw-stop-watch", daemon=True).start()
    atexit.register(_leave_at_once)


def _leave_at_once() -> None:
    """A stopped worker's job has written its checkpoint and its result: it skips the interpreter's
    teardown (seconds with torch loaded), so that the sweep ends in well under a second."""
    if stop_pending():
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(0)


def _watch(parent_pid: int, stop: Any) -> None:
    global _orphaned
    while True:
        time.sleep(WATCH_EVERY_S)
        if stop.value:
            request(signal.SIGTERM)
        if os.getppid() != parent_pid:  # the sweep is gone (killed): stop, then leave
            _orphaned = True
            request(signal.SIGTERM)
            deadline = time.monotonic() + ORPHAN_GRACE_S
            while _busy and time.monotonic() < deadline:
                time.sleep(WATCH_EVERY_S)
            os._exit(128 + signal.SIGTERM)


@contextmanager
def job() -> Iterator[None]:
    """Marks a pool worker's job as running; an orphaned worker exits as soon as the job returns."""
    global _busy
    _busy = True
    try:
        yield
    finally:
        _busy = False
        if _orphaned:
            os._exit(128 + signal.SIGTERM)
