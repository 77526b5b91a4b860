"""One job of a sweep: run it to completion (train, resume, or evaluate a baseline), its state in a run
folder, the config it was trained with against the profile's, and its one-line summary."""

from __future__ import annotations

import signal
import sys
import time
import traceback
from pathlib import Path
from typing import Any

from rtw.evaluation.baselines import evaluate_baseline, evaluate_proxy
from rtw.runs import interrupt
from rtw.runs.files import config_diff, defined, read_json
from rtw.sweep.locks import lock_is_held, take_lock
from rtw.sweep.profiles import Job, Profile, load_profile, validate_job
from rtw.train.loop import train


def config_change(profile: Profile, job: Job, out: str | Path) -> str | None:
    """How the config saved in a training job's run folder differs from the profile's (``"a.b 1 -> 2,
    ..."``), or ``None`` when it does not (or there is no saved config, or the job trains nothing)."""
    path = job.folder(Path(out), profile.result_set) / "config.json"
    if job.kind != "train" or not path.exists():
        return None
    differing = config_diff(read_json(path), profile.saved_config(job.task, job.method, job.seed))
    return ", ".join(f"{k} {old!r} -> {new!r}" for k, old, new in differing) or None


def _refuse_changed(folder: Path, change: str) -> ValueError:
    return ValueError(
        f"run folder {folder} was trained with another config ({change}). To train it further after raising "
        "total_timesteps, pass --extend (rtw train ... --extend); to train the new config from scratch, use "
        "another --out folder or delete that one"
    )


def finished(job: Job, out: Path, profile: str) -> bool:
    """Whether ``job``'s run folder holds its result (``eval.json``). A proxy's result counts only if it
    drove its student as ``out`` now has it finished (the same ``timesteps``): after ``--extend`` it is
    stale and runs again."""
    result = job.folder(out, profile) / "eval.json"
    if not result.exists():
        return False
    if job.kind != "proxy":
        return True
    student = job.student.folder(out, profile) / "eval.json"
    return not student.exists() or read_json(result).get("timesteps") == read_json(student).get("timesteps")


def job_state(job: Job, out: Path, profile: str) -> str:
    """``done`` (:func:`finished`), ``running`` (a live process holds the lock), ``stale`` (a proxy's result
    from before its student was extended: it runs again), ``partial`` or ``missing``."""
    folder = job.folder(out, profile)
    if finished(job, out, profile):
        return "done"
    if lock_is_held(folder / "lock"):
        return "running"
    if (folder / "eval.json").exists():
        return "stale"
    if (folder / "checkpoint.pt").exists() or (folder / "progress.csv").exists():
        return "partial"
    return "missing"


def run_job(
    profile_name: str, job: Job, out: str | Path, progress_bar: bool = False, extend: bool = False
) -> dict[str, Any]:
    """Run one job to completion (resuming a partial one); return its one-line summary.

    :param extend: train a finished run further when the profile's ``total_timesteps`` grew
        (:func:`rtw.train.loop.extend_run`).
    """
    profile = load_profile(profile_name)
    validate_job(job)  # bad names, bad configs, a proxy without its student: refused before any folder is made
    if job.kind != "proxy":
        profile.run_config(job.task, job.method if job.kind == "train" else "er", job.seed)
    profile.check_env(job.task)
    folder = job.folder(Path(out), profile.result_set)
    if extend and job.kind != "train":
        raise ValueError(f"only training runs can be extended, not {job.task}/{job.method}")
    if not extend and (done := _finished_summary(profile, job, Path(out))):  # e.g. by another sweep since
        return done
    if job.kind == "proxy":  # refused before its folder is made if its student is missing
        _proxy_student(profile, job, Path(out))
    folder.mkdir(parents=True, exist_ok=True)
    if not take_lock(folder / "lock"):
        return {
            "task": job.task,
            "method": job.method,
            "seed": job.seed,
            "skipped": "another live process is running it",
        }
    t0 = time.perf_counter()
    try:
        if not extend and (done := _finished_summary(profile, job, Path(out))):  # before the lock was taken
            return done
        if job.kind == "proxy":
            student = _proxy_student(profile, job, Path(out))
            result = evaluate_proxy(job.task, job.method, job.seed, student, profile.proxy_config(seed=0), folder)
        elif job.kind == "baseline":
            cfg = profile.run_config(job.task, "er", job.seed)
            result = evaluate_baseline(job.task, job.method, job.seed, cfg, folder)
        else:
            cfg = profile.run_config(job.task, job.method, job.seed)
            run = train(cfg, folder, resume=True, progress_bar=progress_bar, extend=extend)
            result = read_json(run.dir / "eval.json")
            if job.task == "offroad" and job.proxy in profile.jobs():
                _proxy_now(profile_name, job, Path(out))
    finally:
        (folder / "lock").unlink(missing_ok=True)
    return _job_summary(job, result, time.perf_counter() - t0)


def _finished_summary(profile: Profile, job: Job, out: Path) -> dict[str, Any] | None:
    """The summary of ``job`` if ``out`` holds it :func:`finished` (``ValueError`` if it was trained with
    another config than the profile's), else ``None``."""
    folder = job.folder(out, profile.result_set)
    if not finished(job, out, profile.result_set):
        return None
    change = config_change(profile, job, out)
    if change:
        raise _refuse_changed(folder, change)
    return _job_summary(job, read_json(folder / "eval.json"), 0.0)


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


def _proxy_now(profile_name: str, job: Job, out: Path) -> None:
    """The Table III proxy of off-road student ``job``, just trained, while its checkpoint is on this machine
    (finished runs keep only small files in data/): the proxy's own :func:`run_job`, which the sweep's proxy
    job then finds done. A failure is printed, not raised: the training result stands and the proxy job
    runs it again."""
    if interrupt.stop_pending():
        return
    try:
        run_job(profile_name, job.proxy, out)
    except Exception as exc:  # the proxy job retries it; the finished training is not to be reported failed
        print(
            f"proxy of offroad/{job.method}/seed{job.seed} not run now ({exc!r}); its own job runs it", file=sys.stderr
        )


SHIPPED = "_shipped"
"""``<out>/_shipped/<result set>/offroad/<method>/seed<k>/``: committed students' shipped policies copied for
their proxies (:func:`rtw.sweep.plan.bring_shipped_students`), outside the run tree: never a run."""


def _proxy_student(profile: Profile, job: Job, out: Path) -> Path:
    """What proxy ``job`` drives: its off-road student's ``checkpoint.pt`` if ``out`` has the run finished,
    else a shipped copy of it in ``<out>/_shipped/``; ``ValueError`` if neither."""
    source = job.student
    checkpoint = source.folder(out, profile.result_set) / "checkpoint.pt"
    if job_state(source, out, profile.result_set) == "done" and checkpoint.exists():
        return checkpoint
    shipped = source.folder(out / SHIPPED, profile.result_set)
    if (shipped / "policy.zip").exists():
        return shipped
    raise ValueError(f"the proxy needs the finished run offroad/{job.method}/seed{job.seed} first")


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
