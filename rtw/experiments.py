"""Profiles and sweeps: every method on every task and seed, resumable, on one machine or on Ray.

A *profile* is a TOML file (``rtw/profiles/{smoke,quick,paper}.toml`` or any path) with a
``[sweep]`` table (tasks, methods, seeds) and one table per task whose fields are those of
:class:`rtw.training.RunConfig` (``[nav]``, ``[nav.student]``, ``[nav.teacher]``, ``[nav.eval]``,
``[nav.env]``). Run folders live at ``<out>/<profile>/<task>/<method>/seed<k>/``.
"""

from __future__ import annotations

import json
import math
import os
import time
import tomllib
import traceback
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from rtw.config import check_fields, check_names, field_names
from rtw.parking import INFLIGHT, parked, unpark
from rtw.runconfig import METHODS, EvalConfig, RunConfig, StudentConfig, TeacherConfig
from rtw.runfiles import config_as_saved, write_json
from rtw.sweep_progress import LOG_NAME, SweepMonitor
from rtw.training import train

PROFILE_DIR = Path(__file__).parent / "profiles"
PROFILES = tuple(sorted(p.stem for p in PROFILE_DIR.glob("*.toml")))
PROXY_TASK = "offroad_proxy"
"""Run folders of the Table III proxy: ``<out>/<profile>/offroad_proxy/<method>/seed<k>/eval.json``."""
SWEEP_KEYS = ("tasks", "methods", "seeds", "extra_seeds", "mppi", "heuristic", "proxy", "description")
PROXY_METHODS = ("er", "rr", "rtw")
PAPER_METHODS = ("er", "rr", "rtw")
CONTROLLER_METHODS = ("mppi", "mppi_local", "heuristic")
"""Methods evaluated without training: MPPI (privileged) and, off-road, the straight-at-goal heuristic."""
HEURISTIC_SPEEDS_MPS = (1.0, 2.0, 3.0, 4.0)
"""Speeds (m/s) of the straight-at-goal heuristic; its row is the best of them on the held-out set
(chosen on the evaluation terrains themselves: an optimistic floor for the learners)."""
"""Speed of the off-road straight-at-goal baseline: the best of 1, 2, 3 and 4 m/s on the held-out
terrains at difficulty 0.7 and 1.0 (``benchmarks/offroad_calibration.py``). Chosen on the evaluation
terrains, so the baseline is slightly optimistic."""


@dataclass(frozen=True)
class Job:
    """One training run (or one evaluation of a controller that does not learn, when ``method`` is one
    of ``CONTROLLER_METHODS``) of a sweep."""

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
        check_names(sweep, SWEEP_KEYS, "[sweep] keys", prefix=f"profile {name!r}: ", error=ValueError)
        self.tasks: list[str] = list(sweep.get("tasks", []))
        self.methods: list[str] = list(sweep.get("methods", []))
        self.seeds: list[int] = [int(s) for s in sweep.get("seeds", [])]
        self.mppi: bool = bool(sweep.get("mppi", False))
        self.heuristic: bool = bool(sweep.get("heuristic", False))
        self.proxy: bool = bool(sweep.get("proxy", False))
        self.proxy_config()  # validate
        bad = [m for m in self.methods if m not in METHODS]
        if bad:
            raise ValueError(f"profile {name!r}: unknown methods {bad}; known methods are {METHODS}")
        if not self.seeds:
            raise ValueError(f"profile {name!r}: [sweep] seeds is empty")
        self.extra_seeds: dict[tuple[str, str], list[int]] = self._extra_seeds(sweep.get("extra_seeds", {}))
        for task in self.tasks:
            self.run_config(task, self.methods[0] if self.methods else "er", self.seeds[0])

    def _extra_seeds(self, table: Any) -> dict[tuple[str, str], list[int]]:
        """``[sweep.extra_seeds]``: ``task = {method = [seeds]}``, more seeds for some runs only.

        Entries for a task or method the sweep does not run, and seeds it runs anyway, are left out; a
        profile that extends another and sets its own ``seeds`` does not inherit the table (see
        :func:`load_profile`); unknown names are an error."""
        from rtw.envs import TASKS

        where = f"profile {self.name!r}: [sweep.extra_seeds]"
        if not isinstance(table, dict):
            raise ValueError(f"{where} must be a table of task = {{method = [seeds]}}, got {table!r}")
        out = {}
        for task, methods in table.items():
            if task not in TASKS or not isinstance(methods, dict):
                raise ValueError(f"{where}: {task!r} must be a task {tuple(TASKS)} mapped to a table of methods")
            for method, seeds in methods.items():
                if method not in METHODS:
                    raise ValueError(f"{where}: unknown method {task}.{method}; known methods are {METHODS}")
                if not isinstance(seeds, list) or not all(type(x) is int and x >= 0 for x in seeds):
                    raise ValueError(f"{where}: {task}.{method} must be a list of seeds >= 0, got {seeds!r}")
                if task in self.tasks and method in self.methods:
                    out[(task, method)] = [x for x in dict.fromkeys(seeds) if x not in self.seeds]
        return out

    def run_config(self, task: str, method: str, seed: int) -> RunConfig:
        """The resolved :class:`RunConfig` of one run; bad keys or values raise ``ValueError``."""
        section = self.data.get(task)
        if not isinstance(section, dict):
            raise ValueError(f"profile {self.name!r} has no [{task}] table")
        where = f"profile {self.name!r}: "
        allowed = set(field_names(RunConfig)) - {"task", "method", "seed"}
        check_names(section, allowed, f"keys in [{task}]", prefix=where, error=ValueError)
        for sub, cls in (("student", StudentConfig), ("teacher", TeacherConfig), ("eval", EvalConfig)):
            check_fields(cls, section.get(sub, {}), what=f"keys in [{task}.{sub}]", prefix=where, error=ValueError)
        try:
            return RunConfig(task=task, method=method, seed=seed, **section)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"profile {self.name!r}, [{task}]: {exc}") from exc

    def saved_config(self, task: str, method: str, seed: int) -> dict[str, Any]:
        """:meth:`run_config` as its run folder's ``config.json`` holds it."""
        return config_as_saved(self.run_config(task, method, seed))

    def proxy_config(self, seed: int = 0):
        """The Table III proxy's :class:`rtw.proxy.ProxyConfig` from the profile's ``[proxy]`` table."""
        from rtw.proxy import ProxyConfig

        table = dict(self.data.get("proxy", {}))
        check_fields(ProxyConfig, table, what="keys in [proxy]", prefix=f"profile {self.name!r}: ", error=ValueError)
        env = dict(self.data.get("offroad", {}).get("env", {}))
        return ProxyConfig(**{"seed": seed, **table, "env": {**env, **table.get("env", {})}})

    def jobs(self) -> list[Job]:
        """Every run of the sweep, in the order a sweep runs them."""
        # the paper's methods first over every seed, then the extra baselines: an interrupted sweep has
        # the paper's comparison with the most seeds
        groups = ([m for m in self.methods if m in PAPER_METHODS], [m for m in self.methods if m not in PAPER_METHODS])
        out = [Job(t, m, s) for group in groups for s in self.seeds for t in self.tasks for m in group]
        out += [Job(t, m, s) for (t, m), seeds in self.extra_seeds.items() for s in seeds]
        if self.mppi:
            out += [Job(t, "mppi", 0) for t in self.tasks if t != "tiny"]
            out += [Job("nav", "mppi_local", 0)] if "nav" in self.tasks else []
        if self.heuristic and "offroad" in self.tasks:
            out.append(Job("offroad", "heuristic", 0))
        if self.proxy and "offroad" in self.tasks:
            out += [Job(PROXY_TASK, m, s) for s in self.seeds for m in PROXY_METHODS if m in self.methods]
        return out


def _profile_path(name_or_path: str | Path, relative_to: Path | None = None) -> Path:
    path = Path(name_or_path)
    if path.suffix != ".toml":
        if str(name_or_path) not in PROFILES:
            raise ValueError(f"unknown profile {str(name_or_path)!r}; built-in profiles are {PROFILES}")
        return PROFILE_DIR / f"{name_or_path}.toml"
    if relative_to is not None and not path.is_absolute():
        path = relative_to / path
    if not path.exists():
        raise ValueError(f"profile file {path} does not exist")
    return path


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``over`` laid on top, table by table (values, lists included, are replaced)."""
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def _read_profile(path: Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    if path.resolve() in seen:
        raise ValueError(f"profile {path} extends itself (via {' -> '.join(p.name for p in seen)})")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"profile file {path} is not valid TOML: {exc}") from exc
    base = data.pop("extends", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ValueError(f"profile {path}: 'extends' must be a profile name or a .toml path, got {base!r}")
    merged = _merge(_read_profile(_profile_path(base, path.parent), (*seen, path.resolve())), data)
    own = data.get("sweep", {})
    if "seeds" in own and "extra_seeds" not in own:  # extra seeds belong to the seeds they extend
        merged["sweep"].pop("extra_seeds", None)
    return merged


def load_profile(name_or_path: str | Path) -> Profile:
    """Load a built-in profile by name (``smoke``, ``quick``, ``paper``) or a TOML file by path.

    A file may start with ``extends = "quick"`` (a built-in name, or a path relative to the file): it
    is then that profile with the file's tables laid on top, key by key (except that a file which sets
    ``[sweep] seeds`` drops the base's ``[sweep.extra_seeds]`` unless it sets its own). The ablations in
    ``rtw/profiles/ablations/`` are written this way.
    """
    path = _profile_path(name_or_path)
    return Profile(_read_profile(path), path.stem)


# --- checks before anything is written ------------------------------------------------------------
def known_tasks() -> tuple[str, ...]:
    """Every task a job can name: the tasks of :data:`rtw.envs.TASKS` and the Table III proxy."""
    from rtw.envs import TASKS

    return (*sorted(TASKS), PROXY_TASK)


KNOWN_METHODS = (*METHODS, *CONTROLLER_METHODS)
"""Every method a job can name: the training methods and the controllers that do not learn."""
_CONTROLLER_TASKS = {"mppi": ("nav", "offroad"), "mppi_local": ("nav",), "heuristic": ("offroad",)}


def validate_job(job: Job) -> None:
    """Raise ``ValueError`` naming the known values for an unknown task or method, a controller on a
    task it has no baseline for, or a negative seed."""
    tasks = known_tasks()
    if job.task not in tasks:
        raise ValueError(f"unknown task {job.task!r}; known tasks are {', '.join(tasks)}")
    if job.method not in KNOWN_METHODS:
        raise ValueError(f"unknown method {job.method!r}; known methods are {', '.join(KNOWN_METHODS)}")
    if job.method in _CONTROLLER_TASKS and job.task not in _CONTROLLER_TASKS[job.method]:
        runs_on = ", ".join(_CONTROLLER_TASKS[job.method])
        raise ValueError(f"no {job.method!r} baseline for task {job.task!r}; it runs on {runs_on}")
    if isinstance(job.seed, bool) or not isinstance(job.seed, int) or job.seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {job.seed!r}")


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
    saved = _flat(json.loads(path.read_text()))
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
    validate_job(job)  # bad names, a profile without the task's table: refused before any folder is made
    if job.task != PROXY_TASK:
        profile.run_config(job.task, job.method if job.method in METHODS else "er", job.seed)
    folder = job.folder(Path(out), profile.name)
    if extend and (job.method in CONTROLLER_METHODS or job.task == PROXY_TASK):
        raise ValueError(f"only training runs can be extended, not {job.task}/{job.method}")
    if (folder / "eval.json").exists() and not extend:  # finished (by another sweep since this one listed it)
        change = config_change(profile, job, out)
        if change:
            raise _refuse_changed(folder, change)
        return _job_summary(job, json.loads((folder / "eval.json").read_text()), 0.0)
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
            result = json.loads((run.dir / "eval.json").read_text())
    finally:
        (folder / "lock").unlink(missing_ok=True)
    return _job_summary(job, result, time.perf_counter() - t0)


def _job_summary(job: Job, result: dict[str, Any], wall_s: float) -> dict[str, Any]:
    """The one-line summary of a finished job from its ``eval.json`` content."""
    s = result["summary"]
    return {
        "task": job.task,
        "method": job.method,
        "seed": job.seed,
        "success_rate": s["success_rate"],
        "time_s": _defined(s.get("time_s")),  # None (JSON null) when no episode succeeded
        "wall_s": wall_s,
    }


def _defined(x: Any) -> Any:
    """``x``, or ``None`` for a NaN or infinite float (undefined: JSON has no NaN)."""
    return None if isinstance(x, float) and not math.isfinite(x) else x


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


def evaluate_proxy_job(profile: Profile, job: Job, out: Path, folder: Path) -> dict[str, Any]:
    """Run the Table III proxy with the trained off-road student of ``job.method``/``job.seed``."""
    from rtw.checkpoints import load_policy
    from rtw.proxy import run_proxy

    source = Job("offroad", job.method, job.seed)
    if job_state(source, out, profile.name) != "done":
        raise ValueError(f"the proxy needs the finished run offroad/{job.method}/seed{job.seed} first")
    controller = load_policy(source.folder(out, profile.name) / "checkpoint.pt")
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
    progress_every_s: float = 60.0,
    data: str | Path | None = "data",
) -> list[dict[str, Any]]:
    """Run every unfinished job of a profile; finished jobs are skipped, partial ones resumed.

    Every ``progress_every_s`` (0: never) each run in flight is shown through ``echo`` (task, method,
    seed, steps, success; :mod:`rtw.sweep_progress`); those lines and every finished-run line are
    appended to ``<out>/<profile>/sweep.log``.

    :param data: where runs parked by another machine wait (``<data>/_inflight``, :mod:`rtw.parking`):
        they are copied into ``out`` first and resumed; ``None`` skips that.

    :param workers: parallel processes for the local backend (one run per core).
    :param backend: ``"local"`` (a process pool) or ``"ray"``: one Ray task of 1 CPU per run, on the
        cluster of an earlier ``ray.init(address=...)``, else on the one ``RAY_ADDRESS`` names, else on a
        local cluster of ``workers`` CPUs started here.
    :param only: restrict to these jobs (default: the whole profile).
    :param echo: receives one line per finished run.
    """
    profile = load_profile(profile_name)
    out = Path(out)
    if data is not None:
        picked, stale = unpark(out, profile.name, data, profile.saved_config, lambda f: _lock_is_held(f / "lock"))
        if picked:
            echo(f"sweep {profile.name}: resuming {len(picked)} runs parked in {Path(data) / INFLIGHT}")
        for folder in stale:
            echo(f"sweep {profile.name}: not resuming {folder}: parked with another config (delete it to retrain)")
    jobs = list(only) if only is not None else profile.jobs()
    for job in jobs:
        validate_job(job)
    todo = [j for j in jobs if job_state(j, out, profile.name) != "done"]
    changed = [(j, c) for j in jobs if j not in todo and (c := config_change(profile, j, out))]
    if changed:  # finished under another config: skipping them would pass old results off as the new config's
        job, change = changed[0]
        more = f" (and {len(changed) - 1} more runs)" if len(changed) > 1 else ""
        raise _refuse_changed(job.folder(out, profile.name), change + more)
    results: list[dict[str, Any]] = []
    if not todo:
        echo(f"sweep {profile.name}: nothing to do, every run is done")
        return results
    in_flight = [(f"{j.task}/{j.method}/seed{j.seed}", j.folder(out, profile.name)) for j in todo]
    monitor = SweepMonitor(
        in_flight, out / profile.name / LOG_NAME, echo, progress_every_s, lambda lock: _lock_is_held(lock)
    )

    def echo_and_log(line: str) -> None:
        echo(line)
        monitor.log(line)

    echo_and_log(f"sweep {profile.name}: {len(todo)} runs to do, backend={backend}, workers={workers}")
    with monitor:
        # the Table III proxy drives trained off-road students: it runs after the training jobs
        for phase in ([j for j in todo if j.task != PROXY_TASK], [j for j in todo if j.task == PROXY_TASK]):
            if phase:
                results += _execute(str(profile_name), phase, str(out), workers, backend, echo_and_log)
    return results


def _execute(profile_name: str, jobs: list[Job], out: str, workers: int, backend: str, echo: Any) -> list[dict]:
    if backend == "ray":
        import ray

        if not ray.is_initialized():  # a caller's ray.init(address=...) is kept
            if os.environ.get("RAY_ADDRESS"):  # an existing cluster: its nodes and CPUs
                ray.init()
            else:  # a local cluster of `workers` CPUs
                ray.init(num_cpus=workers, include_dashboard=False)
        # workers may run elsewhere (another node, another working directory): absolute paths only;
        # on a multi-node cluster, `out` must be on a file system that every node shares
        out = str(Path(out).resolve())
        if profile_name.endswith(".toml"):
            profile_name = str(Path(profile_name).resolve())
        remote = ray.remote(num_cpus=1)(_run_job_safely)
        pending, done_results = [remote.remote(profile_name, j, out) for j in jobs], []
        while pending:  # in the order they finish, as the local pool reports them
            ready, pending = ray.wait(pending, num_returns=1)
            done_results.append(_echo_result(ray.get(ready[0]), echo))
        return done_results
    if backend != "local":
        raise ValueError(f"unknown backend {backend!r}; use 'local' or 'ray'")
    if workers <= 1:
        return [_echo_result(_run_job_safely(profile_name, job, out), echo) for job in jobs]
    results = []
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_run_job_safely, profile_name, j, out) for j in jobs]
        for fut in as_completed(futures):
            results.append(_echo_result(fut.result(), echo))
    return results


def _echo_result(r: dict[str, Any], echo: Any) -> dict[str, Any]:
    if "error" in r:
        echo(f"FAILED {r['task']}/{r['method']}/seed{r['seed']}:\n{r['error']}")
    elif "skipped" in r:
        echo(f"skipped {r['task']}/{r['method']}/seed{r['seed']}: {r['skipped']}")
    else:
        t = r["time_s"]
        t_txt = f"{t:.2f} s" if t is not None and t == t else "n/a"
        echo(
            f"done {r['task']}/{r['method']}/seed{r['seed']}: success {100 * r['success_rate']:.1f} %, "
            f"time {t_txt}, wall {r['wall_s']:.0f} s"
        )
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
