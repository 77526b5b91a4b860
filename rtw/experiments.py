"""Sweeps: every job of a profile (:mod:`rtw.profile`), resumable, on one machine or on Ray.

Run folders live at ``<out>/<profile>/<task>/<method>/seed<k>/``. The names of :mod:`rtw.profile`
(``load_profile``, ``Job``, ...) are importable from here too.
"""

from __future__ import annotations

import os
import signal
import time
import traceback
from collections.abc import Iterable
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rtw import backends, interrupt
from rtw.parking import INFLIGHT, parked, unpark
from rtw.profile import (
    CONTROLLER_METHODS,
    KNOWN_METHODS,
    PROFILE_DIR,
    PROFILES,
    PROXY_TASK,
    Job,
    Profile,
    known_tasks,
    load_profile,
    profile_names,
    validate_job,
)
from rtw.runconfig import METHODS
from rtw.runfiles import defined, read_json, write_json
from rtw.sweep_progress import LOG_NAME, SweepMonitor
from rtw.training import train

__all__ = [
    "CONTROLLER_METHODS",
    "KNOWN_METHODS",
    "PROFILES",
    "PROFILE_DIR",
    "PROXY_TASK",
    "Job",
    "Profile",
    "config_change",
    "interrupted_line",
    "job_state",
    "known_tasks",
    "load_profile",
    "profile_names",
    "SweepPlan",
    "plan_sweep",
    "run_job",
    "run_sweep",
    "status",
    "sweep",
    "validate_job",
    "without_committed",
]

HEURISTIC_SPEEDS_MPS = (1.0, 2.0, 3.0, 4.0)
"""Speeds (m/s) of the off-road straight-at-goal heuristic; its row is the best of them on the held-out
set (chosen on the evaluation terrains themselves: an optimistic floor for the learners)."""


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def config_change(profile: Profile, job: Job, out: str | Path) -> str | None:
    """How the config saved in a training job's run folder differs from the profile's (``"a.b 1 -> 2,
    ..."``), or ``None`` when it does not (or there is no saved config, or the job trains nothing)."""
    path = job.folder(Path(out), profile.name) / "config.json"
    if job.task == PROXY_TASK or job.method in CONTROLLER_METHODS or not path.exists():
        return None
    saved = _flat(read_json(path))
    new = _flat(profile.saved_config(job.task, job.method, job.seed))
    differing = sorted(k for k in set(saved) | set(new) if saved.get(k) != new.get(k))
    return ", ".join(f"{k} {saved.get(k)!r} -> {new.get(k)!r}" for k in differing) or None


def _refuse_changed(folder: Path, change: str) -> ValueError:
    return ValueError(
        f"run folder {folder} was trained with another config ({change}). To train it further after raising "
        "total_timesteps, pass --extend (rtw train ... --extend); to train the new config from scratch, use "
        "another --out folder or delete that one"
    )


# --- running ------------------------------------------------------------------------------------
def job_state(job: Job, out: Path, profile: str) -> str:
    """``done`` (eval.json), ``running`` (a live process holds the lock), ``partial`` or ``missing``."""
    folder = job.folder(out, profile)
    if (folder / "eval.json").exists():
        return "done"
    if _lock_is_held(folder / "lock"):
        return "running"
    if (folder / "checkpoint.pt").exists() or (folder / "progress.csv").exists():
        return "partial"
    return "missing"


def run_job(
    profile_name: str, job: Job, out: str | Path, progress_bar: bool = False, extend: bool = False
) -> dict[str, Any]:
    """Run one job to completion (resuming a partial one); return its one-line summary.

    :param extend: train a finished run further when the profile's ``total_timesteps`` grew
        (:func:`rtw.training.extend_run`).
    """
    profile = load_profile(profile_name)
    validate_job(job)  # bad names, bad configs, a proxy without its student: refused before any folder is made
    if job.task != PROXY_TASK:
        profile.run_config(job.task, job.method if job.method in METHODS else "er", job.seed)
    profile.check_env(job.task)
    folder = job.folder(Path(out), profile.name)
    if job.task == PROXY_TASK and not (folder / "eval.json").exists():
        _proxy_student(profile, job, Path(out))
    if extend and (job.method in CONTROLLER_METHODS or job.task == PROXY_TASK):
        raise ValueError(f"only training runs can be extended, not {job.task}/{job.method}")
    if (folder / "eval.json").exists() and not extend:  # finished (by another sweep since this one listed it)
        change = config_change(profile, job, out)
        if change:
            raise _refuse_changed(folder, change)
        return _job_summary(job, read_json(folder / "eval.json"), 0.0)
    folder.mkdir(parents=True, exist_ok=True)
    if not _take_lock(folder / "lock"):
        return {
            "task": job.task,
            "method": job.method,
            "seed": job.seed,
            "skipped": "another live process is running it",
        }
    t0 = time.perf_counter()
    try:
        if job.task == PROXY_TASK:
            result = evaluate_proxy_job(profile, job, Path(out), folder)
        elif job.method in CONTROLLER_METHODS:
            result = evaluate_controller_job(profile, job, folder)
        else:
            cfg = profile.run_config(job.task, job.method, job.seed)
            run = train(cfg, folder, resume=True, progress_bar=progress_bar, extend=extend)
            result = read_json(run.dir / "eval.json")
    finally:
        (folder / "lock").unlink(missing_ok=True)
    return _job_summary(job, result, time.perf_counter() - t0)


def _job_summary(job: Job, result: dict[str, Any], wall_s: float) -> dict[str, Any]:
    """The one-line summary of a finished job from its ``eval.json`` content (with a Gymnasium task's
    mean primary return, :mod:`rtw.envs.gym_tasks`)."""
    s = result["summary"]
    returns = {"primary_return": defined(s["primary_return"])} if "primary_return" in s else {}
    return {
        "task": job.task,
        "method": job.method,
        "seed": job.seed,
        "success_rate": s["success_rate"],
        "time_s": defined(s.get("time_s")),  # None (JSON null) when no episode succeeded
        **returns,
        "wall_s": wall_s,
    }


def evaluate_controller_job(profile: Profile, job: Job, folder: Path) -> dict[str, Any]:
    """Evaluate a controller that does not learn (``job.method`` in ``CONTROLLER_METHODS``) on the
    task's full held-out set of the profile (written as ``eval.json``)."""
    from rtw.controllers import StraightAtGoalController
    from rtw.envs.offroad import OffroadConfig
    from rtw.episodes import eval_record, evaluate_controller
    from rtw.mppi import make_controller

    cfg = profile.run_config(job.task, "er", job.seed)
    instances = range(cfg.eval.final_instances)
    # dummy (in-process) envs: planner views carry whole maps/terrains
    if job.method == "mppi":
        controller = make_controller(job.task, seed=job.seed)
        note: dict[str, Any] = {
            "privileged": "the whole map/terrain, exact pose, goal (nav: geodesic cost-to-go from the distance field)"
        }
        episodes = evaluate_controller(job.task, controller, instances, cfg.env, max_envs=4)
    elif job.method == "mppi_local":
        from rtw.mppi.local import NavLocalMPPIController

        controller = NavLocalMPPIController(seed=job.seed)
        note = {
            "privileged": None,
            "sees": "its own lidar scans (the last 10, as a local costmap), pose, goal; straight-line goal cost",
        }
        episodes = evaluate_controller(job.task, controller, instances, cfg.env, max_envs=4)
    elif job.method == "heuristic" and job.task == "offroad":
        task_cfg = OffroadConfig.from_overrides(**cfg.env)
        by_speed = {
            v: evaluate_controller(job.task, StraightAtGoalController(v, task_cfg), instances, cfg.env, max_envs=4)
            for v in HEURISTIC_SPEEDS_MPS
        }
        success = {v: sum(e["success"] for e in eps) / len(eps) for v, eps in by_speed.items()}
        best = max(success, key=lambda v: (success[v], -v))
        note = {
            "controller": f"steer at the goal, {best} m/s, the best of {list(HEURISTIC_SPEEDS_MPS)} (no learning)",
            "speed_mps": best,
            "success_by_speed": {str(v): s for v, s in success.items()},
        }
        episodes = by_speed[best]
    else:
        raise ValueError(f"no {job.method!r} controller for task {job.task!r}")
    result = eval_record(job.task, job.method, job.seed, 0, episodes, **note)
    write_json(folder / "eval.json", result)
    return result


def _proxy_student(profile: Profile, job: Job, out: Path) -> Path:
    """The run folder of the off-road student that proxy ``job`` drives; ``ValueError`` if it is not done."""
    source = Job("offroad", job.method, job.seed)
    if job_state(source, out, profile.name) != "done":
        raise ValueError(f"the proxy needs the finished run offroad/{job.method}/seed{job.seed} first")
    return source.folder(out, profile.name)


def evaluate_proxy_job(profile: Profile, job: Job, out: Path, folder: Path) -> dict[str, Any]:
    """Run the Table III proxy with the trained off-road student of ``job.method``/``job.seed``."""
    from rtw.checkpoints import load_policy
    from rtw.proxy import run_proxy

    controller = load_policy(_proxy_student(profile, job, out) / "checkpoint.pt")
    result = {
        "task": PROXY_TASK,
        "method": job.method,
        "seed": job.seed,
        "timesteps": int(controller.model.num_timesteps),
    }
    result.update(run_proxy(controller, profile.proxy_config(seed=0)))
    write_json(folder / "eval.json", result)
    return result


_LOCK_WRITE_GRACE_S = 10.0


def _lock_is_held(lock: Path) -> bool:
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


def _take_lock(lock: Path) -> bool:
    """Create ``lock`` holding this process id, atomically; a lock left by a dead process is taken over.
    ``False`` if a live process holds it (two sweeps on one ``out`` folder never run a job twice)."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            if _lock_is_held(lock):
                return False
            lock.unlink(missing_ok=True)  # stale: its process is gone
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(str(os.getpid()))
        return True
    return False


def _run_job_safely(profile_name: str, job: Job, out: str) -> dict[str, Any]:
    """:func:`run_job` in a sweep: an error is reported (the sweep goes on), a stop request too
    (``interrupted``: its signal and ``checkpoint``, what the run saved); after a stop request the job
    does not start (``not_started``)."""
    key = {"task": job.task, "method": job.method, "seed": job.seed}
    if interrupt.stop_pending():
        return {**key, "not_started": True}
    try:
        with interrupt.job():
            return run_job(profile_name, job, out)
    except (interrupt.Interrupted, KeyboardInterrupt) as exc:  # KeyboardInterrupt: a Ctrl-C with no handler
        signum = exc.signum if isinstance(exc, interrupt.Interrupted) else signal.SIGINT
        return {**key, "interrupted": int(signum), "checkpoint": getattr(exc, "checkpoint", None)}
    except Exception:  # report, keep the sweep going
        return {**key, "error": traceback.format_exc()}


def interrupted_line(run: str, checkpoint: dict[str, Any] | None) -> str:
    """What an interrupted job left: ``nav/rtw/seed0 at iteration 5/64`` (its last checkpoint)."""
    if checkpoint is None:
        return f"{run} (an evaluation: it restarts)"
    if checkpoint.get("evaluating"):
        return f"{run} (trained; its final evaluation restarts)"
    if checkpoint.get("iterations") is None:
        return f"{run} (before its first iteration: no new checkpoint)"
    return f"{run} at iteration {checkpoint['iterations']}/{checkpoint['n_iterations']}"


def without_committed(profile: Profile, jobs: list[Job], out: Path, data: Path, echo: Any = print) -> list[Job]:
    """``jobs`` without those whose results ``data`` holds, nor the proxies of students committed without
    their checkpoints (a proxy drives its student's checkpoint in ``out``); says what it left out."""
    committed = [j for j in jobs if (j.folder(data, profile.name) / "eval.json").exists()]
    if committed:
        echo(f"sweep {profile.name}: leaving out {len(committed)} runs committed in {data}/")
    jobs = [j for j in jobs if j not in committed]
    orphans = [
        j
        for j in jobs
        if j.task == PROXY_TASK
        and (src := Job("offroad", j.method, j.seed)) not in jobs
        and job_state(src, out, profile.name) != "done"
    ]
    if orphans:
        echo(
            f"sweep {profile.name}: leaving out {len(orphans)} proxy runs whose students are committed without "
            "their checkpoints (retrain them to run it: drop --skip-committed)"
        )
    return [j for j in jobs if j not in orphans]


@dataclass(frozen=True)
class SweepPlan:
    """One profile's share of a sweep (:func:`plan_sweep`).

    :param name: the profile as named (a built-in name or a ``.toml`` path): what a worker loads.
    :param jobs: the jobs selected from it; ``todo``: those of them not done in ``out`` yet.
    """

    name: str
    profile: Profile
    jobs: list[Job]
    todo: list[Job]


def plan_sweep(
    profile_name: str | Path | Iterable[str | Path],
    out: str | Path = "runs",
    only: Iterable[Job] | None = None,
    echo: Any = print,
    data: str | Path | None = "data",
    skip_committed: bool = False,
) -> list[SweepPlan]:
    """What :func:`sweep` would run, one :class:`SweepPlan` per profile; the parameters are its own.

    Every profile and job is checked before any folder is touched; then runs parked in
    ``<data>/_inflight`` are copied into ``out`` (to be resumed), and a job finished in ``out`` under
    another config is refused.
    """
    if skip_committed and data is None:
        raise ValueError("skip_committed needs the data folder of the committed results")
    names = profile_names(profile_name)
    out = Path(out)
    chosen = None if only is None else list(only)
    selected: list[tuple[str, Profile, list[Job]]] = []
    for name in names:
        profile = load_profile(name)
        if chosen is None:
            jobs = profile.jobs()
        elif len(names) == 1:
            jobs = chosen
        else:
            jobs = [j for j in profile.jobs() if j in chosen]
        selected.append((name, profile, jobs))
    for job in chosen if chosen is not None else [j for _, _, jobs in selected for j in jobs]:
        validate_job(job)
    for _, profile, jobs in selected:
        for task in dict.fromkeys(j.task for j in jobs):
            profile.check_env(task)
    if chosen is not None and len(names) > 1:  # before leaving out the committed: those are listed too
        listed = {j for _, _, jobs in selected for j in jobs}
        if stray := [j for j in chosen if j not in listed]:
            run = f"{stray[0].task}/{stray[0].method}/seed{stray[0].seed}"
            raise ValueError(f"run {run} is in none of the profiles {', '.join(p.name for _, p, _ in selected)}")
    if skip_committed:
        selected = [(n, p, without_committed(p, jobs, out, Path(data), echo)) for n, p, jobs in selected]
    plans: list[SweepPlan] = []
    for name, profile, jobs in selected:
        if data is not None:
            picked, stale = unpark(out, profile.name, data, profile.saved_config, lambda f: _lock_is_held(f / "lock"))
            if picked:
                echo(f"sweep {profile.name}: resuming {len(picked)} runs parked in {Path(data) / INFLIGHT}")
            for folder in stale:
                echo(f"sweep {profile.name}: not resuming {folder}: parked with another config (delete it to retrain)")
        todo = [j for j in jobs if job_state(j, out, profile.name) != "done"]
        changed = [(j, c) for j in jobs if j not in todo and (c := config_change(profile, j, out))]
        if changed:  # finished under another config: skipping them would pass old results off as the new config's
            job, change = changed[0]
            more = f" (and {len(changed) - 1} more runs)" if len(changed) > 1 else ""
            raise _refuse_changed(job.folder(out, profile.name), change + more)
        plans.append(SweepPlan(name, profile, jobs, todo))
    return plans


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

    Several profiles (a list, or a folder of them: :func:`profile_names`) share one pool of workers, so
    that the cores stay busy across profiles; when there is more than one, each result carries its
    ``profile`` and each line names it.

    Every ``progress_every_s`` (0: never) each run in flight is shown through ``echo`` (task, method,
    seed, steps, success; :mod:`rtw.sweep_progress`); those lines and every finished-run line are
    appended to ``<out>/<profile>/sweep.log``.

    :param data: where runs parked by another machine wait (``<data>/_inflight``, :mod:`rtw.parking`):
        they are copied into ``out`` first and resumed; ``None`` skips that.

    :param workers: parallel processes for the local backend (one run per core).
    :param backend: ``"local"`` (a process pool) or ``"ray"``: one Ray task of 1 CPU per run, on the
        cluster of an earlier ``ray.init(address=...)``, else on the one ``RAY_ADDRESS`` names, else on a
        local cluster of ``workers`` CPUs started here.
    :param only: restrict to these jobs (default: the whole profile); with several profiles, to those
        of each profile's jobs that are in ``only``.
    :param echo: receives one line per finished run.
    :param skip_committed: leave out the jobs whose results ``data`` already holds
        (``<data>/<profile>/.../eval.json``): train only what the committed results lack.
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
                (f"{where}{j.task}/{j.method}/seed{j.seed}", j.folder(out, plan.profile.name)) for j in plan.todo
            ]
            monitor = stack.enter_context(
                SweepMonitor(in_flight, out / plan.profile.name / LOG_NAME, echo, progress_every_s, _lock_is_held)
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
                phase = [(p.name, j) for p in plans for j in p.todo if (j.task == PROXY_TASK) == proxy_phase]
                if phase:
                    results += _execute(phase, str(out), workers, backend, loggers, tag)
        except interrupt.Interrupted as exc:
            raise _sweep_stopped(plans, results + exc.results, exc.signum, monitors) from None
    return results


def _sweep_stopped(
    plans: list[SweepPlan], results: list[dict[str, Any]], signum: int, monitors: dict[str, SweepMonitor]
) -> interrupt.Interrupted:
    """The one line of a stopped sweep (logged in each ``sweep.log``), as the :class:`Interrupted` to raise."""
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

    A stop request (:mod:`rtw.interrupt`: a signal, a ``KeyboardInterrupt``, a job interrupted in its
    worker) starts no further job and stops the running ones, each writing its last checkpoint; then
    :class:`rtw.interrupt.Interrupted` is raised, its ``results`` the finished jobs' and the stopped ones'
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


def status(profile_name: str, out: str | Path = "runs", data: str | Path | None = "data") -> list[tuple[Job, str]]:
    """The state of every job of a profile (see :func:`job_state`); with ``data``, a job that ``out`` does
    not have is ``parked`` if it waits in ``<data>/_inflight`` uncollected (:mod:`rtw.parking`;
    ``parked-stale``: with another config, so a sweep will not resume it), else ``committed`` if its
    result is in ``<data>/<profile>/`` (a sweep into ``out`` trains it again)."""
    profile = load_profile(profile_name)
    waiting = parked(profile.name, data, profile.saved_config) if data is not None else {}
    rows = []
    for j in profile.jobs():
        state = job_state(j, Path(out), profile.name)
        if state == "missing" and data is not None:
            if (j.task, j.method, j.seed) in waiting:
                state = "parked" if waiting[(j.task, j.method, j.seed)] else "parked-stale"
            elif (j.folder(Path(data), profile.name) / "eval.json").exists():
                state = "committed"
        rows.append((j, state))
    return rows
