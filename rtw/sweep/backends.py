"""Where a sweep's jobs run, and how they stop: in this process, in a local process pool, or on Ray.

Each function runs ``job(profile, job, out)`` (:func:`rtw.sweep.jobs._run_job_safely`, which returns a
result dict) for every ``(profile, job)`` pair and hands ``collect(profile, result)`` each result as it
comes. Once a stop is requested (:mod:`rtw.runs.interrupt`; ``collect`` requests one for an interrupted
result) no further job starts, the running ones are stopped (each writes its last checkpoint) and
their results collected too; the caller then raises :class:`rtw.runs.interrupt.Interrupted`.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from rtw.runs import interrupt


def in_process(job: Callable, pairs: list[tuple[str, Any]], out: str, workers: int, collect: Callable) -> None:
    """One job after the other in this process (``workers`` is ignored)."""
    try:
        for name, j in pairs:
            if interrupt.requested() is not None:
                break
            collect(name, job(name, j, out))
    except KeyboardInterrupt:  # between jobs (no signal handler: a library call)
        interrupt.request(signal.SIGINT)


def in_pool(job: Callable, pairs: list[tuple[str, Any]], out: str, workers: int, collect: Callable) -> None:
    """The local backend: a pool of ``workers`` processes (:func:`rtw.runs.interrupt.worker_init`: they stop
    when the sweep sets their stop flag, on SIGTERM, or when the sweep is gone)."""
    ctx = get_context("spawn")
    stop = ctx.RawValue("b", 0)  # set to 1: stop (read lock-free by the workers)
    with interrupt.children_ignore_signals():  # Ctrl-C reaches the workers through the sweep only
        pool = ProcessPoolExecutor(
            max_workers=workers, mp_context=ctx, initializer=interrupt.worker_init, initargs=(os.getpid(), stop)
        )
        futures = {pool.submit(job, n, j, out): n for n, j in pairs}
    pending = set(futures)
    with interrupt.children(list(getattr(pool, "_processes", {}))):  # a second signal kills them
        try:
            while pending and interrupt.requested() is None:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                for fut in done:
                    collect(futures[fut], fut.result())
        except KeyboardInterrupt:  # no signal handler (a library call): a Ctrl-C stops as a signal does
            interrupt.request(signal.SIGINT)
        if pending:
            stop.value = 1  # the running jobs stop, each writing its last checkpoint; the queued ones do not start
        pool.shutdown(wait=True, cancel_futures=True)
    for fut in pending:
        if not fut.cancelled():
            collect(futures[fut], fut.result())


def on_ray(job: Callable, pairs: list[tuple[str, Any]], out: str, workers: int, collect: Callable) -> None:
    """The Ray backend: one task of 1 CPU per job. A stop cancels every task: the queued ones never start,
    the running ones stop as from a Ctrl-C (:func:`_ray_task`) and write their last checkpoint; a second
    signal meanwhile kills them (``force``). A local cluster started here is then shut down."""
    import ray

    started_here = not ray.is_initialized()
    if started_here:  # a caller's ray.init(address=...) is kept
        if os.environ.get("RAY_ADDRESS"):  # an existing cluster: its nodes and CPUs
            ray.init()
            started_here = False
        else:  # a local cluster of `workers` CPUs
            ray.init(num_cpus=workers, include_dashboard=False)
    # workers may run elsewhere (another node, another working directory): absolute paths only;
    # on a multi-node cluster, `out` must be on a file system that every node shares
    out = str(Path(out).resolve())
    remote = ray.remote(num_cpus=1)(_ray_task)
    refs = {remote.remote(job, str(Path(n).resolve()) if n.endswith(".toml") else n, j, out): n for n, j in pairs}
    pending = list(refs)
    try:
        while pending and interrupt.requested() is None:  # in the order they finish, as the local pool reports them
            ready, pending = ray.wait(pending, num_returns=1, timeout=0.2)
            for ref in ready:
                collect(refs[ref], ray.get(ref))
    except KeyboardInterrupt:
        interrupt.request(signal.SIGINT)
    if not pending:
        return
    with interrupt.second_deferred():
        for ref in pending:
            ray.cancel(ref)
        deadline = time.monotonic() + 120
        while pending and time.monotonic() < deadline and interrupt.second_requested() is None:
            ready, pending = ray.wait(pending, num_returns=len(pending), timeout=0.2)
            for ref in ready:
                try:
                    collect(refs[ref], ray.get(ref))
                except ray.exceptions.TaskCancelledError:  # cancelled before it started
                    pass
        for ref in pending:  # a second signal, or a task deaf to the first: killed
            ray.cancel(ref, force=True)
        if started_here:
            with interrupt.deferred():  # no exit halfway through: nothing of the cluster is left running
                ray.shutdown()
    if interrupt.second_requested() is not None:
        interrupt.exit_now(interrupt.second_requested())


def _ray_task(job: Callable, name: str, j: Any, out: str) -> dict[str, Any]:
    """``job(name, j, out)`` in a Ray worker, where a cancel (``ray.cancel``: a simulated SIGINT in the
    main thread) requests a stop (:func:`rtw.runs.interrupt.request`) rather than raising a
    ``KeyboardInterrupt`` wherever the task happens to be; the worker process is reused: the request is
    forgotten after the task."""
    on_main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, lambda signum, frame: interrupt.request(signum)) if on_main else None
    try:
        return job(name, j, out)
    finally:
        if on_main:
            signal.signal(signal.SIGINT, old)
        interrupt.clear()
