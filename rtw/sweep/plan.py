"""What a sweep runs: the jobs of one or more profiles, checked before any folder is touched, parked runs
copied back in, committed ones left out on request; and the state of every job (``rtw status``)."""

from __future__ import annotations

import csv
import os
import shutil
import statistics
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rtw.sweep.jobs import SHIPPED, _refuse_changed, config_change, job_state
from rtw.sweep.locks import lock_is_held
from rtw.sweep.parking import INFLIGHT, parked, unpark
from rtw.sweep.profiles import Job, Profile, load_profile, profile_names, validate_job
from rtw.sweep.progress import finite_number
from rtw.sweep.wrong_expert import check_declared


def _running(folder: Path) -> bool:
    """Whether a live process holds the run folder's lock."""
    return lock_is_held(folder / "lock")


def shipped_student(profile: Profile, job: Job, data: Path) -> Path | None:
    """The committed folder of proxy ``job``'s off-road student if it was finished and shipped as an SB3
    policy (``policy.zip``, :data:`rtw.sweep.collect.SHIPPED_SEEDS`) under the profile's config, else ``None``."""
    src = job.student
    folder = src.folder(data, profile.result_set)
    if not ((folder / "eval.json").exists() and (folder / "policy.zip").exists()):
        return None
    return None if config_change(profile, src, data) else folder


def bring_shipped_students(profile: Profile, jobs: list[Job], out: Path, data: Path) -> list[Path]:
    """Copy to ``<out>/_shipped/`` the shipped students that ``jobs``' proxies drive and that ``out`` has no
    finished run of nor ``jobs`` trains, so that a proxy runs on a machine that never trained its student
    (:func:`rtw.sweep.jobs._proxy_student`); returns the folders written."""
    written = []
    for job in jobs:
        if job.kind != "proxy" or job.student in jobs or job_state(job.student, out, profile.result_set) == "done":
            continue
        src = job.student
        shipped = shipped_student(profile, job, data)
        dest = src.folder(out / SHIPPED, profile.result_set)
        if shipped is None or (dest / "policy.zip").exists():
            continue
        dest.mkdir(parents=True, exist_ok=True)
        for name in ("vecnormalize.pkl", "config.json", "policy.zip"):  # policy.zip last: it marks the copy whole
            if (shipped / name).exists():
                shutil.copy2(shipped / name, dest / f"{name}.tmp")
                os.replace(dest / f"{name}.tmp", dest / name)
        written.append(dest)
    return written


def without_committed(profile: Profile, jobs: list[Job], out: Path, data: Path, echo: Any = print) -> list[Job]:
    """``jobs`` without those whose results ``data`` holds, nor the proxies of students committed without
    their checkpoints or a shipped policy (a proxy drives its student from ``out``); says what it left out."""
    committed = [j for j in jobs if (j.folder(data, profile.result_set) / "eval.json").exists()]
    if committed:
        echo(f"sweep {profile.name}: leaving out {len(committed)} runs committed in {data}/")
    jobs = [j for j in jobs if j not in committed]
    orphans = [
        j
        for j in jobs
        if j.kind == "proxy"
        and (src := j.student) not in jobs
        and job_state(src, out, profile.result_set) != "done"
        and shipped_student(profile, j, data) is None
    ]
    lost = [j for j in orphans if (j.student.folder(data, profile.result_set) / "eval.json").exists()]
    if lost:
        echo(
            f"sweep {profile.name}: leaving out {len(lost)} proxy runs whose students are committed without "
            "their checkpoints or a shipped policy (retrain them to run it: drop --skip-committed)"
        )
    if len(orphans) > len(lost):
        echo(
            f"sweep {profile.name}: leaving out {len(orphans) - len(lost)} proxy runs whose students are not "
            "trained yet (a student's proxy runs when it finishes)"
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
    """What :func:`rtw.sweep.runner.sweep` would run, one :class:`SweepPlan` per profile; the parameters are its own.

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
        if data is not None:
            check_declared(data, profile)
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
            picked, stale = unpark(out, profile.result_set, data, profile.saved_config, _running)
            if picked:
                echo(f"sweep {profile.name}: resuming {len(picked)} runs parked in {Path(data) / INFLIGHT}")
            for folder in stale:
                echo(f"sweep {profile.name}: not resuming {folder}: parked with another config (delete it to retrain)")
            if brought := bring_shipped_students(profile, jobs, out, Path(data)):
                echo(f"sweep {profile.name}: {len(brought)} proxy students taken from their shipped policies in {data}")
        todo = [j for j in jobs if job_state(j, out, profile.result_set) != "done"]
        if data is not None and not skip_committed:
            again = [j for j in todo if (j.folder(Path(data), profile.result_set) / "eval.json").exists()]
            if again:
                runs = "run" if len(again) == 1 else "runs"
                echo(
                    f"sweep {profile.name}: {len(again)} {runs} that {data}/ holds finished will be trained again "
                    f"into {out}/ (a reproduction of them); to train only what {data}/ lacks, press Ctrl-C and "
                    "rerun with --skip-committed"
                )
        changed = [(j, c) for j in jobs if j not in todo and (c := config_change(profile, j, out))]
        if changed:  # finished under another config: skipping them would pass old results off as the new config's
            job, change = changed[0]
            more = f" (and {len(changed) - 1} more runs)" if len(changed) > 1 else ""
            raise _refuse_changed(job.folder(out, profile.result_set), change + more)
        plans.append(SweepPlan(name, profile, jobs, todo))
    return plans


def status(profile_name: str, out: str | Path = "runs", data: str | Path | None = "data") -> list[tuple[Job, str]]:
    """The state of every job of a profile (see :func:`job_state`); with ``data``, a job that ``out`` does
    not have is ``parked`` if it waits in ``<data>/_inflight`` uncollected (:mod:`rtw.sweep.parking`;
    ``parked-stale``: with another config, so a sweep will not resume it), else ``committed`` if its
    result is in ``<data>/[<group>/]<profile>/`` (a sweep into ``out`` trains it again)."""
    profile = load_profile(profile_name)
    waiting = parked(profile.result_set, data, profile.saved_config) if data is not None else {}
    rows = []
    for j in profile.jobs():
        state = job_state(j, Path(out), profile.result_set)
        if state == "missing" and data is not None:
            if (j.task, j.method, j.seed) in waiting:
                state = "parked" if waiting[(j.task, j.method, j.seed)] else "parked-stale"
            elif (j.folder(Path(data), profile.result_set) / "eval.json").exists():
                state = "committed"
        rows.append((j, state))
    return rows


@dataclass(frozen=True)
class JobProgress:
    """How far a training job of :func:`status` is: ``done_steps`` of ``total_steps`` environment steps
    (``progress.csv``'s last row, in ``out`` or, if parked, in ``<data>/_inflight``; a ``parked-stale`` run
    counts 0, since no sweep resumes it), and ``rate_key``: the jobs whose finished runs time it."""

    done_steps: int
    total_steps: int
    rate_key: str


def rate_key(task: str, cfg: Any) -> str:
    """Jobs that cost the same CPU time per step: the task, the student and the env config (the teacher's
    own cost is negligible, docs/benchmarks.md), whichever profile they come from."""
    return repr((task, cfg.student, sorted(cfg.env.items())))


def _last_row(folder: Path) -> dict[str, str]:
    path = folder / "progress.csv"
    if not path.exists():
        return {}
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return rows[-1] if rows else {}


def job_progress(
    profile_name: str, rows: list[tuple[Job, str]], out: str | Path = "runs", data: str | Path | None = "data"
) -> dict[Job, JobProgress]:
    """:class:`JobProgress` of every training job of ``rows`` (:func:`status`'s) that is not finished."""
    profile = load_profile(profile_name)
    result = {}
    for job, state in rows:
        if job.kind != "train" or state in ("done", "committed"):
            continue
        cfg = profile.run_config(job.task, job.method, job.seed)
        folder = job.folder(Path(out), profile.result_set)
        if state == "parked" and data is not None:
            folder = job.folder(Path(data) / INFLIGHT, profile.result_set)
        steps = finite_number(_last_row(folder).get("timesteps")) if state != "parked-stale" else None
        done = int(steps) if steps is not None else 0
        result[job] = JobProgress(done, cfg.total_timesteps, rate_key(job.task, cfg))
    return result


def cpu_rates(
    profile_name: str, rows: list[tuple[Job, str]], out: str | Path, data: str | Path | None
) -> dict[str, list[float]]:
    """CPU seconds per environment step of ``rows``' finished training runs (``cpu_s`` over ``timesteps`` of
    their last ``progress.csv`` row, in ``out`` or committed in ``data``), grouped by :func:`rate_key`."""
    profile = load_profile(profile_name)
    rates: dict[str, list[float]] = {}
    for job, state in rows:
        if job.kind != "train" or state not in ("done", "committed"):
            continue
        root = Path(out) if state == "done" else Path(data or "data")
        last = _last_row(job.folder(root, profile.result_set))
        cpu, steps = finite_number(last.get("cpu_s")), finite_number(last.get("timesteps"))
        if cpu is not None and steps is not None and steps > 0:
            key = rate_key(job.task, profile.run_config(job.task, job.method, job.seed))
            rates.setdefault(key, []).append(cpu / steps)
    return rates


def cpu_hours_left(progress: dict[Job, JobProgress], rates: dict[str, list[float]]) -> tuple[float, int]:
    """CPU hours the unfinished training jobs still need at the median of ``rates`` of their
    :func:`rate_key` (CPU-s per step), and how many of them have no measured rate (not counted)."""
    hours, unknown = 0.0, 0
    for p in progress.values():
        if p.rate_key in rates:
            hours += statistics.median(rates[p.rate_key]) * max(p.total_steps - p.done_steps, 0) / 3600
        else:
            unknown += 1
    return hours, unknown
