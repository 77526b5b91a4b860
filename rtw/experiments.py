"""Profiles and sweeps: every method on every task and seed, resumable, on one machine or on Ray.

A *profile* is a TOML file (``rtw/profiles/{smoke,quick,paper}.toml`` or any path) with a
``[sweep]`` table (tasks, methods, seeds) and one table per task whose fields are those of
:class:`rtw.training.RunConfig` (``[nav]``, ``[nav.student]``, ``[nav.teacher]``, ``[nav.eval]``,
``[nav.env]``). Run folders live at ``<out>/<profile>/<task>/<method>/seed<k>/``.
"""

from __future__ import annotations

import json
import os
import time
import tomllib
import traceback
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, fields
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from rtw.training import METHODS, RunConfig, train, write_json

PROFILE_DIR = Path(__file__).parent / "profiles"
PROFILES = tuple(sorted(p.stem for p in PROFILE_DIR.glob("*.toml")))


@dataclass(frozen=True)
class Job:
    """One training run (or one planner evaluation when ``method == "mppi"``) of a sweep."""

    task: str
    method: str
    seed: int

    def folder(self, out: Path, profile: str) -> Path:
        return Path(out) / profile / self.task / self.method / f"seed{self.seed}"


class Profile:
    """A parsed, validated profile.

    :param data: the TOML content.
    :param name: the profile's name (the file stem).
    """

    def __init__(self, data: dict[str, Any], name: str) -> None:
        self.name = name
        self.data = data
        sweep = data.get("sweep")
        if not isinstance(sweep, dict):
            raise ValueError(f"profile {name!r} has no [sweep] table")
        unknown = set(sweep) - {"tasks", "methods", "seeds", "mppi", "description"}
        if unknown:
            raise ValueError(f"profile {name!r}: unknown [sweep] keys {sorted(unknown)}")
        self.tasks: list[str] = list(sweep.get("tasks", []))
        self.methods: list[str] = list(sweep.get("methods", []))
        self.seeds: list[int] = [int(s) for s in sweep.get("seeds", [])]
        self.mppi: bool = bool(sweep.get("mppi", False))
        bad = [m for m in self.methods if m not in METHODS]
        if bad:
            raise ValueError(f"profile {name!r}: unknown methods {bad}; known methods are {METHODS}")
        if not self.seeds:
            raise ValueError(f"profile {name!r}: [sweep] seeds is empty")
        for task in self.tasks:
            self.run_config(task, self.methods[0] if self.methods else "er", self.seeds[0])

    def run_config(self, task: str, method: str, seed: int) -> RunConfig:
        """The resolved :class:`RunConfig` of one run; bad keys or values raise ``ValueError``."""
        section = self.data.get(task)
        if not isinstance(section, dict):
            raise ValueError(f"profile {self.name!r} has no [{task}] table")
        allowed = {f.name for f in fields(RunConfig)} - {"task", "method", "seed"}
        unknown = set(section) - allowed
        if unknown:
            raise ValueError(f"profile {self.name!r}: unknown keys in [{task}]: {sorted(unknown)}")
        for sub in ("student", "teacher", "eval"):
            cls = {f.name: f for f in fields(RunConfig)}[sub].default_factory  # type: ignore[misc]
            known = {f.name for f in fields(cls())}
            unknown = set(section.get(sub, {})) - known
            if unknown:
                raise ValueError(f"profile {self.name!r}: unknown keys in [{task}.{sub}]: {sorted(unknown)}")
        try:
            return RunConfig(task=task, method=method, seed=seed, **section)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"profile {self.name!r}, [{task}]: {exc}") from exc

    def jobs(self) -> list[Job]:
        """Every run of the sweep, seeds innermost-last so that early results cover all methods."""
        out = [Job(t, m, s) for s in self.seeds for t in self.tasks for m in self.methods]
        if self.mppi:
            out += [Job(t, "mppi", 0) for t in self.tasks if t != "tiny"]
        return out


def load_profile(name_or_path: str | Path) -> Profile:
    """Load a built-in profile by name (``smoke``, ``quick``, ``paper``) or a TOML file by path."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        if str(name_or_path) not in PROFILES:
            raise ValueError(f"unknown profile {str(name_or_path)!r}; built-in profiles are {PROFILES}")
        path = PROFILE_DIR / f"{name_or_path}.toml"
    if not path.exists():
        raise ValueError(f"profile file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"profile file {path} is not valid TOML: {exc}") from exc
    return Profile(data, path.stem)


# --- running ------------------------------------------------------------------------------------
def job_state(job: Job, out: Path, profile: str) -> str:
    """``done`` (eval.json), ``running`` (a live process holds the lock), ``partial`` or ``missing``."""
    folder = job.folder(out, profile)
    if (folder / "eval.json").exists():
        return "done"
    lock = folder / "lock"
    if lock.exists():
        try:
            os.kill(int(lock.read_text().strip() or "0"), 0)
            return "running"
        except (ValueError, ProcessLookupError, PermissionError):
            pass
    if (folder / "checkpoint.pt").exists() or (folder / "progress.csv").exists():
        return "partial"
    return "missing"


def run_job(profile_name: str, job: Job, out: str | Path, progress_bar: bool = False) -> dict[str, Any]:
    """Run one job to completion (resuming a partial one); return its one-line summary."""
    profile = load_profile(profile_name)
    folder = job.folder(Path(out), profile.name)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "lock").write_text(str(os.getpid()))
    t0 = time.perf_counter()
    try:
        if job.method == "mppi":
            result = evaluate_mppi_job(profile, job, folder)
        else:
            cfg = profile.run_config(job.task, job.method, job.seed)
            run = train(cfg, folder, resume=True, progress_bar=progress_bar)
            result = json.loads((run.dir / "eval.json").read_text())
    finally:
        (folder / "lock").unlink(missing_ok=True)
    s = result["summary"]
    return {
        "task": job.task,
        "method": job.method,
        "seed": job.seed,
        "success_rate": s["success_rate"],
        "time_s": s.get("time_s"),
        "wall_s": time.perf_counter() - t0,
    }


def evaluate_mppi_job(profile: Profile, job: Job, folder: Path) -> dict[str, Any]:
    """Evaluate the MPPI planner on the task's full held-out set (written as ``eval.json``)."""
    from rtw.evaluate import evaluate_controller, summarize
    from rtw.mppi import make_controller

    cfg = profile.run_config(job.task, "er", job.seed)
    mppi_cfg = dict(profile.data.get(job.task, {}).get("mppi", {}))
    controller = make_controller(job.task, seed=job.seed, **mppi_cfg)
    # dummy (in-process) envs: planner views carry whole maps/terrains
    episodes = evaluate_controller(job.task, controller, range(cfg.eval.final_instances), cfg.env, max_envs=4)
    result = {
        "task": job.task,
        "method": "mppi",
        "seed": job.seed,
        "timesteps": 0,
        "summary": summarize(job.task, episodes),
        "episodes": episodes,
        "mppi": mppi_cfg,
    }
    write_json(folder / "eval.json", result)
    return result


def _run_job_safely(profile_name: str, job: Job, out: str) -> dict[str, Any]:
    try:
        return run_job(profile_name, job, out)
    except Exception:  # report, keep the sweep going
        return {"task": job.task, "method": job.method, "seed": job.seed, "error": traceback.format_exc()}


def sweep(
    profile_name: str,
    out: str | Path = "runs",
    workers: int = 2,
    backend: str = "local",
    only: Iterable[Job] | None = None,
    echo: Any = print,
) -> list[dict[str, Any]]:
    """Run every unfinished job of a profile; finished jobs are skipped, partial ones resumed.

    :param workers: parallel processes for the local backend (one run per core).
    :param backend: ``"local"`` (a process pool) or ``"ray"`` (a Ray cluster, or Ray's local mode).
    :param only: restrict to these jobs (default: the whole profile).
    :param echo: receives one line per finished run.
    """
    profile = load_profile(profile_name)
    out = Path(out)
    todo = [
        j for j in (list(only) if only is not None else profile.jobs()) if job_state(j, out, profile.name) != "done"
    ]
    results: list[dict[str, Any]] = []
    if not todo:
        echo(f"sweep {profile.name}: nothing to do, every run is done")
        return results
    echo(f"sweep {profile.name}: {len(todo)} runs to do, backend={backend}, workers={workers}")
    if backend == "ray":
        import ray

        if not ray.is_initialized():
            ray.init(num_cpus=workers, include_dashboard=False, ignore_reinit_error=True)
        remote = ray.remote(num_cpus=1)(_run_job_safely)
        refs = [remote.remote(str(profile_name), j, str(out)) for j in todo]
        for ref in refs:
            results.append(_echo_result(ray.get(ref), echo))
        return results
    if backend != "local":
        raise ValueError(f"unknown backend {backend!r}; use 'local' or 'ray'")
    if workers <= 1:
        for job in todo:
            results.append(_echo_result(_run_job_safely(str(profile_name), job, str(out)), echo))
        return results
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_run_job_safely, str(profile_name), j, str(out)) for j in todo]
        for fut in as_completed(futures):
            results.append(_echo_result(fut.result(), echo))
    return results


def _echo_result(r: dict[str, Any], echo: Any) -> dict[str, Any]:
    if "error" in r:
        echo(f"FAILED {r['task']}/{r['method']}/seed{r['seed']}:\n{r['error']}")
    else:
        t = r["time_s"]
        t_txt = f"{t:.2f} s" if t is not None and t == t else "n/a"
        echo(
            f"done {r['task']}/{r['method']}/seed{r['seed']}: success {100 * r['success_rate']:.1f} %, "
            f"time {t_txt}, wall {r['wall_s']:.0f} s"
        )
    return r


def status(profile_name: str, out: str | Path = "runs") -> list[tuple[Job, str]]:
    """The state of every job of a profile (see :func:`job_state`)."""
    profile = load_profile(profile_name)
    return [(j, job_state(j, Path(out), profile.name)) for j in profile.jobs()]
