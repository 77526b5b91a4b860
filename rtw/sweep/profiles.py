"""Profiles: the TOML files that say what a sweep runs, parsed and checked, and the jobs they list.

A *profile* is a TOML file (``rtw/profiles/{smoke,quick,paper}.toml`` or any path) with a
``[sweep]`` table (tasks, methods, seeds) and one table per task whose fields are those of
:class:`rtw.runs.config.RunConfig` (``[nav]``, ``[nav.student]``, ``[nav.teacher]``, ``[nav.eval]``,
``[nav.env]``). :mod:`rtw.sweep.jobs` runs them.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rtw.checks import check_fields, check_names, field_names
from rtw.envs import TASKS
from rtw.method.teacher_config import TeacherConfig
from rtw.runs.config import METHODS, SEED_MAX, EvalConfig, RunConfig, StudentConfig
from rtw.runs.files import config_as_saved

if TYPE_CHECKING:
    from rtw.evaluation.proxy import ProxyConfig

PROFILE_DIR = Path(__file__).resolve().parent.parent / "profiles"
PROFILES = tuple(sorted(p.stem for p in PROFILE_DIR.glob("*.toml")))
GROUPS = tuple(sorted(d.name for d in PROFILE_DIR.iterdir() if d.is_dir() and any(d.glob("*.toml"))))
"""The folders of ``rtw/profiles/`` (``ablations``, ``calibration``, ...): the results of a profile in one of
them live in ``<out>/<group>/<name>/`` and ``data/<group>/<name>/`` (:func:`result_set_of`)."""
TOP_KEYS = ("extends", "sweep", "proxy", *sorted(TASKS))
"""What a profile file may hold at its top level: ``extends``, the ``[sweep]`` and ``[proxy]`` tables and
one table per task."""
SWEEP_KEYS = ("tasks", "methods", "seeds", "extra_seeds", "mppi", "heuristic", "proxy", "description")
PROXY_TASK = "offroad_proxy"
"""Run folders of the Table III proxy: ``<out>/[<group>/]<profile>/offroad_proxy/<method>/seed<k>/eval.json``."""
PAPER_METHODS = ("er", "rr", "rtw")
"""The paper's three methods: Table II's rows first in a profile's jobs, and the students the Table III
proxy drives."""
CONTROLLER_METHODS = ("mppi", "mppi_local", "heuristic")
"""Methods evaluated without training: MPPI (privileged) and, off-road, the straight-at-goal heuristic."""


@dataclass(frozen=True)
class Job:
    """One run of a sweep, of one of three kinds (:attr:`kind`): a student trained on ``task`` with
    ``method``; a baseline that does not learn evaluated on ``task`` (``method`` one of
    ``CONTROLLER_METHODS``); or the Table III proxy (``task`` ``PROXY_TASK``) driving the trained off-road
    student of ``method`` and ``seed``. The kind decides how the job runs; the folder layout is the same."""

    task: str
    method: str
    seed: int

    @property
    def kind(self) -> str:
        """``"train"``, ``"baseline"`` or ``"proxy"``."""
        if self.task == PROXY_TASK:
            return "proxy"
        return "baseline" if self.method in CONTROLLER_METHODS else "train"

    @property
    def student(self) -> Job:
        """The off-road training run that this proxy job drives (for a proxy job only)."""
        if self.kind != "proxy":
            raise ValueError(f"{self.task}/{self.method}/seed{self.seed} is not a Table III proxy job")
        return Job("offroad", self.method, self.seed)

    @property
    def proxy(self) -> Job:
        """The Table III proxy job that drives this off-road student (for an off-road training job only)."""
        if self.task != "offroad" or self.kind != "train":
            raise ValueError(f"{self.task}/{self.method}/seed{self.seed} is not an off-road student")
        return Job(PROXY_TASK, self.method, self.seed)

    def folder(self, out: Path, profile: str) -> Path:
        return Path(out) / profile / self.task / self.method / f"seed{self.seed}"


class Profile:
    """A parsed, validated profile.

    :param data: the TOML content.
    :param name: the profile's name (the file stem).
    :param result_set: the folder of its runs under ``<out>/`` and ``data/`` (default: ``name``;
        ``<group>/<name>`` for a built-in profile of a group, :func:`result_set_of`).
    """

    def __init__(self, data: dict[str, Any], name: str, result_set: str | None = None) -> None:
        self.name = name
        self.result_set = result_set or name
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

    def env(self, task: str) -> dict[str, Any]:
        """The task's env settings as its runs resolve them (``[<task>.env]`` over ``extends``)."""
        return dict(self.run_config(task, self.methods[0] if self.methods else "er", 0).env)

    def check_env(self, task: str) -> None:
        """Raise ``ValueError`` for an override of ``[<task>.env]`` (``[proxy]`` for the proxy) that the
        task's config refuses (an unknown field, a bad value), before anything is built or written."""
        from rtw import envs

        if task == PROXY_TASK:
            cfg = self.proxy_config()
            where, task, env = "[proxy]", "offroad", {**cfg.env, "difficulty": cfg.difficulty}
        else:
            where, env = f"[{task}.env]", self.env(task)
        try:
            envs.task_config(task, **env)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"profile {self.name!r}, {where}: {exc}") from exc

    def saved_config(self, task: str, method: str, seed: int) -> dict[str, Any]:
        """:meth:`run_config` as its run folder's ``config.json`` holds it."""
        return config_as_saved(self.run_config(task, method, seed))

    def proxy_config(self, seed: int = 0) -> ProxyConfig:
        """The Table III proxy's :class:`rtw.evaluation.proxy.ProxyConfig` from the profile's ``[proxy]`` table."""
        from rtw.evaluation.proxy import ProxyConfig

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
            out += [Job(t, "mppi", 0) for t in self.tasks if t in _CONTROLLER_TASKS["mppi"]]
            out += [Job("nav", "mppi_local", 0)] if "nav" in self.tasks else []
        if self.heuristic and "offroad" in self.tasks:
            out.append(Job("offroad", "heuristic", 0))
        if self.proxy and "offroad" in self.tasks:
            out += [Job(PROXY_TASK, m, s) for s in self.seeds for m in PAPER_METHODS if m in self.methods]
        return out


def result_set_of(path: Path) -> str:
    """The folder of a profile file's runs: ``<group>/<stem>`` for a file of a group of ``rtw/profiles/``
    (``ablations/nav_rtw_lag0``), else its stem (``quick``, or a file of the user's own)."""
    path = Path(path).resolve()
    if path.parent.parent == PROFILE_DIR.resolve() and path.parent.name in GROUPS:
        return f"{path.parent.name}/{path.stem}"
    return path.stem


def _profile_path(name_or_path: str | Path, relative_to: Path | None = None) -> Path:
    path = Path(name_or_path)
    grouped = PROFILE_DIR / f"{name_or_path}.toml"  # a grouped built-in by its result set, "ablations/nav_rtw_lag0"
    if path.suffix != ".toml" and grouped.parent.name in GROUPS and grouped.exists():
        return grouped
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
    check_names(data, TOP_KEYS, "top-level keys or tables", prefix=f"profile file {path}: ", error=ValueError)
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
    return Profile(_read_profile(path), path.stem, result_set_of(path))


# --- checks before anything is written ------------------------------------------------------------
def known_tasks() -> tuple[str, ...]:
    """Every task a job can name: the tasks of :data:`rtw.envs.TASKS` (the paper's and the tiny one, then
    the Gymnasium tasks) and the Table III proxy."""
    return (*TASKS, PROXY_TASK)


KNOWN_METHODS = (*METHODS, *CONTROLLER_METHODS)
"""Every method a job can name: the training methods and the controllers that do not learn."""
_CONTROLLER_TASKS = {"mppi": ("nav", "offroad"), "mppi_local": ("nav",), "heuristic": ("offroad",)}


def validate_job(job: Job) -> None:
    """Raise ``ValueError`` naming the known values for an unknown task or method, a controller on a
    task it has no baseline for, or a seed outside ``[0, SEED_MAX]``."""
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
    if job.seed > SEED_MAX:
        raise ValueError(f"seed must be at most 2**32 - 1 = {SEED_MAX} (NumPy's seeds), got {job.seed}")


def profile_names(names: str | Path | Iterable[str | Path]) -> list[str]:
    """The profiles that ``names`` stands for, in order, without repeats: each a built-in name, a
    ``.toml`` path, or a folder of profiles (every ``*.toml`` in it, sorted). A folder name that is not
    a folder of ``.toml`` files here is looked up under ``rtw/profiles/`` (``landscape``,
    ``ablations``). The same file named twice (by name, relative or absolute path) counts once.

    :raises ValueError: nothing named, a folder without profiles, or two files of one name (their runs
        and results would carry the same profile name).
    """
    items = [names] if isinstance(names, str | Path) else list(names)
    if not items:
        raise ValueError("no profile named")
    found: list[str] = []
    for item in items:
        text, local, builtin = str(item), Path(item), PROFILE_DIR / str(item)
        if text in PROFILES or local.suffix == ".toml" or not (local.is_dir() or builtin.is_dir()):
            found.append(text)
            continue
        folder = local if local.is_dir() and any(local.glob("*.toml")) else builtin if builtin.is_dir() else local
        tomls = sorted(folder.glob("*.toml"))
        if not tomls:
            raise ValueError(f"profile folder {folder} holds no .toml profile")
        found += [str(t) for t in tomls]
    unique: dict[Path, str] = {}
    by_stem: dict[str, Path] = {}
    for name in found:
        path = _profile_path(name).resolve()
        if path in unique:
            continue
        if path.stem in by_stem:
            raise ValueError(
                f"profiles {by_stem[path.stem]} and {path} share the name {path.stem!r} "
                "(their results would be confused)"
            )
        unique[path], by_stem[path.stem] = name, path
    return list(unique.values())
