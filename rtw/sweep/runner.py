"""Running a sweep: every unfinished job of its plans in one pool of workers (local processes or Ray),
resumable, its progress shown and logged, stopped cleanly by Ctrl-C or SIGTERM.

Run folders live at ``<out>/[<group>/]<profile>/<task>/<method>/seed<k>/`` (``<group>/``: the folder of
``rtw/profiles/`` that holds the profile, if any: :attr:`rtw.sweep.profiles.Profile.result_set`).
"""

from __future__ import annotations

from collections.abc import Iterable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from rtw.runs import interrupt
from rtw.sweep import backends
from rtw.sweep.jobs import _run_job_safely, interrupted_line
from rtw.sweep.locks import lock_is_held
from rtw.sweep.plan import SweepPlan, plan_sweep
from rtw.sweep.profiles import Job
from rtw.sweep.progress import LOG_NAME, SweepMonitor


def sweep(
    profile_name: str | Path | Iterable[str | Path],
    out: str | Path = "runs",
    workers: int = 2,
    backend: str = "local",
    only: Iterable[Job] | None = None,
    echo: Any = print,
    progress_every_s: float = 60.0,
    data: str | Path | None = "data",
    skip_committed: bool = False,
) -> list[dict[str, Any]]:
    """Run every unfinished job of a profile, or of several; finished jobs are skipped, partial ones resumed.

    Several profiles (a list, or a folder of them: :func:`rtw.sweep.profiles.profile_names`) share one pool of
    workers, so that the cores stay busy across profiles; when there is more than one, each result carries its
    ``profile`` and each line names it.

    Every ``progress_every_s`` (0: never) each run in flight is shown through ``echo`` (task, method,
    seed, steps, success; :mod:`rtw.sweep.progress`); those lines and every finished-run line are
    appended to ``<out>/[<group>/]<profile>/sweep.log``.

    :param data: where runs parked by another machine wait (``<data>/_inflight``, :mod:`rtw.sweep.parking`):
        they are copied into ``out`` first and resumed; ``None`` skips that.

    :param workers: parallel processes for the local backend (one run per core).
    :param backend: ``"local"`` (a process pool) or ``"ray"``: one Ray task of 1 CPU per run, on the
        cluster of an earlier ``ray.init(address=...)``, else on the one ``RAY_ADDRESS`` names, else on a
        local cluster of ``workers`` CPUs started here.
    :param only: restrict to these jobs (default: the whole profile); with several profiles, to those
        of each profile's jobs that are in ``only``.
    :param echo: receives one line per finished run.
    :param skip_committed: leave out the jobs whose results ``data`` already holds
        (``<data>/[<group>/]<profile>/.../eval.json``): train only what the committed results lack.
    """
    plans = plan_sweep(profile_name, out, only, echo, data, skip_committed)
    return run_sweep(plans, out, workers, backend, echo, progress_every_s)


def run_sweep(
    plans: list[SweepPlan],
    out: str | Path = "runs",
    workers: int = 2,
    backend: str = "local",
    echo: Any = print,
    progress_every_s: float = 60.0,
) -> list[dict[str, Any]]:
    """Run the ``todo`` of each plan of :func:`plan_sweep` in one pool (the parameters are :func:`sweep`'s)."""
    out = Path(out)
    tag = len(plans) > 1

    def nothing_to_do(plan: SweepPlan) -> None:
        echo(f"sweep {plan.profile.name}: " + ("nothing to do, every run is done" if plan.jobs else "no run selected"))

    results: list[dict[str, Any]] = []
    if not any(plan.todo for plan in plans):
        for plan in plans:
            nothing_to_do(plan)
        return results
    with ExitStack() as stack:
        loggers: dict[str, Any] = {}
        monitors: dict[str, SweepMonitor] = {}
        for plan in plans:
            if not plan.todo:
                nothing_to_do(plan)
                continue
            where = f"{plan.profile.name}/" if tag else ""
            in_flight = [
                (f"{where}{j.task}/{j.method}/seed{j.seed}", j.folder(out, plan.profile.result_set)) for j in plan.todo
            ]
            monitor = stack.enter_context(
                SweepMonitor(in_flight, out / plan.profile.result_set / LOG_NAME, echo, progress_every_s, lock_is_held)
            )

            def echo_and_log(line: str, monitor: SweepMonitor = monitor) -> None:
                echo(line)
                monitor.log(line)

            loggers[plan.name] = echo_and_log
            monitors[plan.name] = monitor
            setup = f"backend={backend}, workers={workers}"
            echo_and_log(f"sweep {plan.profile.name}: {len(plan.todo)} runs to do, {setup}")
        # the Table III proxy drives trained off-road students: it runs after the training jobs
        try:
            for proxy_phase in (False, True):
                phase = [(p.name, j) for p in plans for j in p.todo if (j.kind == "proxy") == proxy_phase]
                if phase:
                    results += _execute(phase, str(out), workers, backend, loggers, tag)
        except interrupt.Interrupted as exc:
            raise _sweep_stopped(plans, results + exc.results, exc.signum, monitors) from None
    return results


def _sweep_stopped(
    plans: list[SweepPlan], results: list[dict[str, Any]], signum: int, monitors: dict[str, SweepMonitor]
) -> interrupt.Interrupted:
    """The one line of a stopped sweep (logged in each ``sweep.log``), as the
    :class:`rtw.runs.interrupt.Interrupted` to raise."""
    stopped = [r for r in results if "interrupted" in r]
    names = [interrupted_line(_run_name(r), r["checkpoint"]) for r in stopped]
    left = sum(len(p.todo) for p in plans) - len(results)
    what = plans[0].profile.name if len(plans) == 1 else f"of {len(plans)} profiles"
    line = f"sweep {what}: stopped by {interrupt.signal_name(signum)}; "
    if names:
        line += f"{_runs(len(names))} in flight saved a checkpoint ({', '.join(names)}); "
    line += f"{_runs(left)} not started; rerun the same command to resume"
    for monitor in monitors.values():
        monitor.log(line)
    exc = interrupt.Interrupted(signum, line)
    exc.results = results
    return exc


def _execute(
    pairs: list[tuple[str, Job]], out: str, workers: int, backend: str, echo: dict[str, Any], tag: bool
) -> list[dict]:
    """Run ``(profile, job)`` pairs; each result goes to its profile's ``echo`` (and, with ``tag``,
    carries ``profile``: the profile's name).

    A stop request (:mod:`rtw.runs.interrupt`: a signal, a ``KeyboardInterrupt``, a job interrupted in its
    worker) starts no further job and stops the running ones, each writing its last checkpoint; then
    :class:`rtw.runs.interrupt.Interrupted` is raised, its ``results`` the finished jobs' and the stopped ones'
    (``interrupted``)."""
    results: list[dict[str, Any]] = []
    stopped: list[dict[str, Any]] = []

    def collect(name: str, r: dict[str, Any]) -> None:
        r = {**r, "profile": Path(name).stem} if tag else r
        if "interrupted" in r:
            stopped.append(r)
            interrupt.request(r["interrupted"])
        elif "not_started" not in r:
            results.append(_echo_result(r, echo[name]))

    if backend not in ("local", "ray"):
        raise ValueError(f"unknown backend {backend!r}; use 'local' or 'ray'")
    execute = backends.on_ray if backend == "ray" else backends.in_pool if workers > 1 else backends.in_process
    execute(_run_job_safely, pairs, out, workers, collect)
    if interrupt.requested() is not None:
        exc = interrupt.Interrupted(interrupt.requested())
        exc.results = results + stopped
        raise exc
    return results


def _runs(n: int) -> str:
    return f"{n} run" if n == 1 else f"{n} runs"


def _run_name(r: dict[str, Any]) -> str:
    return f"{r['profile'] + '/' if 'profile' in r else ''}{r['task']}/{r['method']}/seed{r['seed']}"


def _echo_result(r: dict[str, Any], echo: Any) -> dict[str, Any]:
    run = _run_name(r)
    if "error" in r:
        echo(f"FAILED {run}:\n{r['error']}")
    elif "skipped" in r:
        echo(f"skipped {run}: {r['skipped']}")
    else:
        t = r["time_s"]
        t_txt = f"{t:.2f} s" if t is not None and t == t else "n/a"
        ret = f", primary return {r['primary_return']:.1f}" if r.get("primary_return") is not None else ""
        echo(f"done {run}: success {100 * r['success_rate']:.1f} %, time {t_txt}{ret}, wall {r['wall_s']:.0f} s")
    return r
