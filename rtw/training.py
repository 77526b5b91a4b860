"""Algorithm 1 of the paper on Stable-Baselines3: one ``learn()`` call for the student.

Each PPO rollout is one iteration. At rollout start, :class:`WeightCallback` asks the weight
source for ``w`` and hands it to the :class:`rtw.shaping.RewardWeighting` wrapper, which rebuilds
every step's reward as ``p + sum_k w_k r_k``; at rollout end it tells the source the iteration's
statistics and appends a row to ``progress.csv``.

A run folder holds ``config.json`` (resolved config), ``provenance.json``, ``progress.csv`` (one row
per iteration), ``checkpoint.pt`` (student, weight source, env and RNG state; atomically replaced),
``tb/`` (TensorBoard), and at the end ``eval.json``. ``resume=True`` continues a killed run from
its last checkpoint; on the NumPy tasks the continued run is step-for-step the uninterrupted one.
"""

from __future__ import annotations

import io
import json
import os
import platform
import random
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecEnv, VecMonitor, VecNormalize

from rtw import envs
from rtw.rewards import RewardSpec
from rtw.shaping import RewardWeighting
from rtw.teacher import Teacher, TeacherConfig
from rtw.weights import Fixed, Random, Schedule, WeightSource

METHODS = ("er", "rr", "rtw", "schedule", "half", "primary_only")
"""ER: expert weights; RR: uniform random each iteration; RTW: the teacher; schedule: linear
annealing from ``schedule_start`` to ``schedule_end``; half: all weights fixed at 0.5 (a control
separating "adaptive weights" from "auxiliary terms at half scale"); primary_only: all auxiliary
weights 0 (the sparse primary reward alone, a control for whether shaping helps at all)."""


@dataclass
class StudentConfig:
    """The student's PPO (Table I, "Student"). ``n_steps`` is SB3's rollout length per env."""

    learning_rate: float = 3e-4
    """Adam step size."""
    n_steps: int = 256
    """Steps per env per iteration (Table I "timesteps/iter")."""
    batch_size: int = 64
    """PPO minibatch size."""
    n_epochs: int = 10
    """PPO epochs per iteration."""
    n_envs: int = 8
    """Parallel environments."""
    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    """Hidden layers of both the policy and the value network."""
    gamma: float = 0.99
    """Discount per control step."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clip range."""
    ent_coef: float = 0.0
    """Entropy bonus."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Gradient clipping."""
    log_std_init: float = 0.0
    """Initial log std of the Gaussian policy."""
    normalize_reward: bool = False
    """Wrap the shaped reward in ``VecNormalize(norm_reward=True)`` (for +1000 goal bonuses)."""
    normalize_obs: bool = False
    """Normalise observations with running statistics (``VecNormalize(norm_obs=True)``); the
    statistics are saved in the checkpoint and applied, frozen, in evaluation."""
    vec: str = "dummy"
    """``"dummy"`` (one process) or ``"subproc"`` (one process per env; PyBullet tasks only)."""

    def __post_init__(self) -> None:
        for name in ("n_steps", "batch_size", "n_epochs", "n_envs"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"student {name} must be >= 1, got {getattr(self, name)}")
        if self.learning_rate <= 0:
            raise ValueError(f"student learning_rate must be > 0, got {self.learning_rate}")
        if self.batch_size > self.n_steps * self.n_envs:
            raise ValueError(
                f"student batch_size {self.batch_size} exceeds the rollout size "
                f"n_steps * n_envs = {self.n_steps * self.n_envs}"
            )
        if self.vec not in ("dummy", "subproc"):
            raise ValueError(f"student vec must be 'dummy' or 'subproc', got {self.vec!r}")


@dataclass
class EvalConfig:
    """Evaluation during and after training (deterministic policy, held-out instances)."""

    every_iterations: int = 10
    """Periodic evaluation period in iterations (0 disables it)."""
    periodic_instances: int = 20
    """Held-out instances used by the periodic evaluation (the first ones of the eval split)."""
    final_instances: int = 100
    """Held-out instances of the final evaluation (``eval.json``)."""
    max_envs: int = 100
    """At most this many envs evaluate in parallel (PyBullet tasks: keep small)."""


@dataclass
class RunConfig:
    """Everything that defines one training run (the resolved config written to ``config.json``)."""

    task: str = "tiny"
    """Task name (see :data:`rtw.envs.TASKS`)."""
    method: str = "rtw"
    """Weight source (see :data:`METHODS`)."""
    seed: int = 0
    """Seed of the student, the envs and the weight source."""
    total_timesteps: int = 20_000
    """Student environment steps (rounded up to whole iterations)."""
    student: StudentConfig = field(default_factory=StudentConfig)
    teacher: TeacherConfig = field(default_factory=TeacherConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    env: dict[str, Any] = field(default_factory=dict)
    """Overrides of the task's config dataclass for training and evaluation."""
    schedule_start: list[float] | None = None
    """Schedule method: first weights (default: expert weights)."""
    schedule_end: list[float] | None = None
    """Schedule method: final weights (default: zeros, the training wheels removed)."""
    schedule_fraction: float = 1.0
    """Schedule method: fraction of the run over which the weights ramp."""
    checkpoint_every: int = 10
    """Iterations between checkpoints."""
    torch_threads: int = 1
    """``torch.set_num_threads`` for this run (a sweep runs one run per core)."""

    def __post_init__(self) -> None:
        if isinstance(self.student, dict):
            self.student = StudentConfig(**self.student)
        if isinstance(self.teacher, dict):
            self.teacher = TeacherConfig(**self.teacher)
        if isinstance(self.eval, dict):
            self.eval = EvalConfig(**self.eval)
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; known methods are {METHODS}")
        if self.task not in envs.TASKS:
            raise ValueError(f"unknown task {self.task!r}; known tasks are {sorted(envs.TASKS)}")
        if self.total_timesteps < 1:
            raise ValueError(f"total_timesteps must be >= 1, got {self.total_timesteps}")
        if self.checkpoint_every < 1:
            raise ValueError(f"checkpoint_every must be >= 1, got {self.checkpoint_every}")
        if not 0 < self.schedule_fraction <= 1:
            raise ValueError(f"schedule_fraction must be in (0, 1], got {self.schedule_fraction}")

    @property
    def iteration_steps(self) -> int:
        return self.student.n_steps * self.student.n_envs

    @property
    def n_iterations(self) -> int:
        return -(-self.total_timesteps // self.iteration_steps)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def make_weight_source(cfg: RunConfig, spec: RewardSpec) -> WeightSource:
    """The weight source of ``cfg.method`` for a task with reward terms ``spec``."""
    k = spec.n_aux
    if cfg.method == "er":
        return Fixed(spec.expert_weights)
    if cfg.method == "half":
        return Fixed(np.full(k, 0.5))
    if cfg.method == "primary_only":
        return Fixed(np.zeros(k))
    if cfg.method == "rr":
        return Random(k, seed=cfg.seed)
    if cfg.method == "schedule":
        start = spec.expert_weights if cfg.schedule_start is None else cfg.schedule_start
        end = np.zeros(k) if cfg.schedule_end is None else cfg.schedule_end
        return Schedule(start, end, max(1, round(cfg.schedule_fraction * cfg.n_iterations)))
    return Teacher(k, cfg.teacher, seed=cfg.seed + 1)


def make_student_env(cfg: RunConfig) -> tuple[VecEnv, RewardWeighting, VecEnv]:
    """``(outer, weighting, raw)``: the raw task env, ``VecMonitor`` inside the weighting wrapper,
    and ``VecNormalize`` outside it if ``normalize_reward`` or ``normalize_obs``."""
    extra = {"vec": cfg.student.vec} if cfg.task == "offroad" else {}
    raw = envs.make(cfg.task, cfg.student.n_envs, cfg.seed, split="train", **cfg.env, **extra)
    weighting = RewardWeighting(VecMonitor(raw), envs.reward_spec(cfg.task))
    outer: VecEnv = weighting
    if cfg.student.normalize_reward or cfg.student.normalize_obs:
        outer = VecNormalize(
            weighting,
            norm_obs=cfg.student.normalize_obs,
            norm_reward=cfg.student.normalize_reward,
            gamma=cfg.student.gamma,
        )
    return outer, weighting, raw


def make_student(cfg: RunConfig, env: VecEnv) -> PPO:
    s = cfg.student
    return PPO(
        "MlpPolicy",
        env,
        learning_rate=s.learning_rate,
        n_steps=s.n_steps,
        batch_size=s.batch_size,
        n_epochs=s.n_epochs,
        gamma=s.gamma,
        gae_lambda=s.gae_lambda,
        clip_range=s.clip_range,
        ent_coef=s.ent_coef,
        vf_coef=s.vf_coef,
        max_grad_norm=s.max_grad_norm,
        policy_kwargs={
            "net_arch": {"pi": list(s.net_arch), "vf": list(s.net_arch)},
            "log_std_init": s.log_std_init,
        },
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )


# --- files ---------------------------------------------------------------------------------------
def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a crash leaves either the old or the new file."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def config_as_saved(cfg: RunConfig) -> dict[str, Any]:
    """``cfg`` as ``config.json`` holds it (JSON types), for comparing with a saved run."""
    return json.loads(json.dumps(cfg.to_dict(), default=_json_default))


def portable_argv(argv: list[str]) -> list[str]:
    """The command line without this machine's absolute paths (``/home/me/x/runs`` -> ``<path>/runs``)."""
    return [f"<path>/{Path(a).name}" if os.path.isabs(a) else a for a in argv]


def provenance(cfg: RunConfig) -> dict[str, Any]:
    """Git commit, package versions, machine and command line of this run."""
    root = Path(__file__).resolve().parent.parent

    def git(*args: str) -> str:
        try:
            out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10)
            return out.stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    versions = {}
    for pkg in ("rtw", "torch", "stable-baselines3", "gymnasium", "numpy", "pybullet", "casadi"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return {
        "git_commit": git("rev-parse", "HEAD"),
        "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
        "versions": versions,
        "python": sys.version.split()[0],
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
        "seed": cfg.seed,
        "argv": portable_argv(sys.argv),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


# --- the callback ----------------------------------------------------------------------------------
class WeightCallback(BaseCallback):
    """Asks the weight source at each rollout start and tells it at each rollout end (Algorithm 1).

    :param source: the weight source (ER, RR, schedule or the RTW teacher).
    :param weighting: the wrapper that applies the weights (held directly, not via ``set_attr``).
    :param on_iteration_end: called with the iteration's progress row (``Run`` appends it to progress.csv).
    :param on_iteration_start: called with the iteration index before the weights are asked
        (checkpoints are written here, after the previous PPO update).
    """

    def __init__(
        self,
        source: WeightSource,
        weighting: RewardWeighting,
        on_iteration_end: Callable[[dict[str, Any]], None] | None = None,
        on_iteration_start: Callable[[], None] | None = None,
    ) -> None:
        super().__init__()
        self.source = source
        self.weighting = weighting
        self.on_iteration_end = on_iteration_end
        self.on_iteration_start = on_iteration_start
        self.weights = weighting.weights
        self._t0 = 0.0

    def _on_rollout_start(self) -> None:
        if self.on_iteration_start is not None:
            self.on_iteration_start()
        self.weights = self.source.ask()
        self.weighting.set_weights(self.weights)
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        stats = self.weighting.pop_stats()
        log = self.source.tell(stats)
        spec = self.weighting.spec
        row: dict[str, Any] = {
            "iteration": self.source.iteration - 1,
            "timesteps": self.num_timesteps,
            "rollout_s": time.perf_counter() - self._t0,
            "primary_mean": stats.primary_mean,
            "success_rate": stats.success_rate,
            "n_episodes": stats.n_episodes,
            "expert_return_mean": stats.expert_return_mean,
        }
        for name, w, r in zip(spec.auxiliary, self.weights, stats.aux_means, strict=True):
            row[f"w_{name}"] = float(w)
            row[f"aux_{name}"] = float(r)
        row.update({f"teacher_{k}": v for k, v in log.items()})
        for key, value in row.items():
            if key not in ("iteration", "timesteps") and np.isfinite(value):
                ns = "weights" if key.startswith("w_") else "teacher" if key.startswith("teacher_") else "student"
                self.logger.record(f"{ns}/{key.removeprefix('teacher_')}", value)
        if self.on_iteration_end is not None:
            self.on_iteration_end(row)


# --- the run ---------------------------------------------------------------------------------------
class Run:
    """One training run in its folder: build, train with checkpoints, resume, final evaluation.

    :param cfg: the resolved run config.
    :param run_dir: the run folder (created).
    :param progress_bar: show a tqdm bar over iterations.
    """

    def __init__(self, cfg: RunConfig, run_dir: str | Path, progress_bar: bool = False) -> None:
        self.cfg = cfg
        self.dir = Path(run_dir)
        self.progress_bar = progress_bar
        self.rows: list[dict[str, Any]] = []
        self.checkpoint_path = self.dir / "checkpoint.pt"

    @property
    def finished(self) -> bool:
        return (self.dir / "eval.json").exists()

    def check_config(self) -> None:
        """Raise if the folder already holds a run of a different config."""
        config_path = self.dir / "config.json"
        if not config_path.exists():
            return
        saved = json.loads(config_path.read_text())
        if saved != config_as_saved(self.cfg):
            raise ValueError(
                f"run folder {self.dir} holds a run with a different config; use another --out folder, "
                "delete it, or (to train it for more steps) raise total_timesteps and pass --extend"
            )

    def train(self, resume: bool = True, stop_after_iterations: int | None = None) -> PPO:
        """Train to ``total_timesteps`` (continuing from a checkpoint if ``resume``); return the student.

        :param stop_after_iterations: stop early after this many iterations of this call (tests use
            it to simulate a kill: the run folder is then left as a crash would leave it).
        """
        cfg = self.cfg
        th.set_num_threads(cfg.torch_threads)
        self.dir.mkdir(parents=True, exist_ok=True)
        config_path = self.dir / "config.json"
        if resume:
            self.check_config()
        write_json(config_path, cfg.to_dict())
        env, weighting, raw = make_student_env(cfg)
        spec = weighting.spec
        source = make_weight_source(cfg, spec)
        checkpoint = None
        if resume and self.checkpoint_path.exists():
            checkpoint = load_checkpoint(self.checkpoint_path)
        if checkpoint is None:
            write_json(self.dir / "provenance.json", provenance(cfg))
            model = make_student(cfg, env)
            self.rows = []
        else:
            # envs that can restore their state (the NumPy tasks) continue their episodes step for step;
            # the others (PyBullet) are reset: their in-progress episodes restart on resume
            restorable = checkpoint["env"] is not None and hasattr(raw, "load_state_dict")
            model = PPO.load(io.BytesIO(checkpoint["student"]), env=env, device="cpu", force_reset=not restorable)
            source.load_state_dict(checkpoint["source"])
            self.rows = checkpoint["rows"]
            _restore_env_state(env, weighting, raw, checkpoint)
            _set_rng_state(checkpoint["rng"])
        model.set_logger(configure(str(self.dir / "tb"), ["tensorboard"]))

        from rtw.evaluate import periodic_evaluator  # evaluation imports training's helpers

        evaluator = periodic_evaluator(cfg)
        bar = None
        if self.progress_bar:
            from tqdm.auto import tqdm

            bar = tqdm(total=cfg.n_iterations, initial=len(self.rows), desc=f"{cfg.task}/{cfg.method}/s{cfg.seed}")
        started_at = len(self.rows)
        t_start, cpu_start = time.perf_counter(), time.process_time()
        wall_offset = self.rows[-1]["wall_s"] if self.rows else 0.0
        cpu_offset = self.rows[-1].get("cpu_s", 0.0) if self.rows else 0.0

        class _Stop(Exception):
            pass

        def iteration_start() -> None:
            it = source.iteration
            if it > started_at and it % cfg.checkpoint_every == 0:
                self.save_checkpoint(model, source, env, weighting, raw)
            if stop_after_iterations is not None and it - started_at >= stop_after_iterations:
                raise _Stop

        def iteration_end(row: dict[str, Any]) -> None:
            row["wall_s"] = wall_offset + time.perf_counter() - t_start
            row["cpu_s"] = cpu_offset + time.process_time() - cpu_start  # this process's CPU time
            if evaluator is not None and evaluator.due(row["iteration"], cfg.n_iterations):
                row.update(evaluator(model, env))
            self.rows.append(row)
            atomic_write_text(self.dir / "progress.csv", pd.DataFrame(self.rows).to_csv(index=False))
            if bar is not None:
                w = " ".join(f"{row[f'w_{n}']:.2f}" for n in spec.auxiliary)
                bar.set_postfix_str(f"succ={row['success_rate']:.2f} w=[{w}]")
                bar.update(1)

        callback = WeightCallback(source, weighting, iteration_end, iteration_start)
        remaining = cfg.n_iterations * cfg.iteration_steps - model.num_timesteps
        try:
            if remaining > 0:
                model.learn(remaining, callback=callback, reset_num_timesteps=False)
        except _Stop:
            env.close()
            return model
        finally:
            if bar is not None:
                bar.close()
        self.save_checkpoint(model, source, env, weighting, raw)
        self.model, self.env = model, env
        return model

    def save_checkpoint(
        self, model: PPO, source: WeightSource, env: VecEnv, weighting: RewardWeighting, raw: VecEnv
    ) -> None:
        """Atomically write student, weight source, env and RNG state at an iteration boundary."""
        buf = io.BytesIO()
        model.save(buf)
        monitor = weighting.venv
        state = {
            "format": 1,
            "student": buf.getvalue(),
            "source": source.state_dict(),
            "rows": self.rows,
            "rng": _get_rng_state(),
            "monitor": {k: getattr(monitor, k) for k in ("episode_returns", "episode_lengths", "episode_count")},
            "env": raw.state_dict() if hasattr(raw, "state_dict") else None,
            "normalize": _normalize_state(env),
            "student_cfg": asdict(self.cfg.student),
        }
        data = io.BytesIO()
        th.save(state, data)
        atomic_write_bytes(self.checkpoint_path, data.getvalue())


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint written by :meth:`Run.save_checkpoint`, or raise naming the bad file."""
    try:
        state = th.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises several types for truncated or foreign files
        raise ValueError(f"checkpoint {path} is corrupt or not an rtw checkpoint ({exc})") from exc
    if not isinstance(state, dict) or state.get("format") != 1:
        raise ValueError(f"checkpoint {path} is not an rtw checkpoint (format 1)")
    return state


def _normalize_state(env: VecEnv) -> dict[str, Any] | None:
    if isinstance(env, VecNormalize):
        return {"ret_rms": env.ret_rms, "returns": env.returns, "obs_rms": env.obs_rms}
    return None


def _restore_env_state(env: VecEnv, weighting: RewardWeighting, raw: VecEnv, ckpt: dict[str, Any]) -> None:
    monitor = weighting.venv
    for k, v in ckpt["monitor"].items():
        setattr(monitor, k, v)
    if ckpt["env"] is not None and hasattr(raw, "load_state_dict"):
        raw.load_state_dict(ckpt["env"])
    if ckpt["normalize"] is not None and isinstance(env, VecNormalize):
        env.ret_rms = ckpt["normalize"]["ret_rms"]
        env.returns = ckpt["normalize"]["returns"]
        env.obs_rms = ckpt["normalize"]["obs_rms"]


def obs_normalizer(env: VecEnv | None, checkpoint: dict[str, Any] | None = None):
    """A frozen observation normaliser (callable) of a run, or ``None`` if it trains on raw observations.

    :param env: the live training env (its ``VecNormalize`` statistics are used as they are now).
    :param checkpoint: a loaded checkpoint, used when no live env is given.
    """
    rms, clip, eps = None, 10.0, 1e-8
    if isinstance(env, VecNormalize):
        if not env.norm_obs:
            return None
        rms, clip, eps = env.obs_rms, env.clip_obs, env.epsilon
    elif checkpoint is not None and checkpoint.get("normalize") is not None:
        cfg = checkpoint.get("student_cfg", {})
        if not cfg.get("normalize_obs", False):
            return None
        rms = checkpoint["normalize"]["obs_rms"]
    if rms is None:
        return None
    mean, var = np.array(rms.mean), np.array(rms.var)

    def normalize(obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - mean) / np.sqrt(var + eps), -clip, clip).astype(np.float32)

    return normalize


def _get_rng_state() -> dict[str, Any]:
    return {"torch": th.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}  # noqa: NPY002


def _set_rng_state(state: dict[str, Any]) -> None:
    th.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])  # noqa: NPY002  (SB3 shuffles minibatches with it)
    random.setstate(state["python"])


def extend_run(cfg: RunConfig, run_dir: str | Path) -> bool:
    """Prepare the run in ``run_dir`` to continue to ``cfg.total_timesteps`` (more than it was trained for).

    Allowed when ``cfg`` differs from the saved config in ``total_timesteps`` only, upwards, and the
    method does not depend on the length of training (every method but ``schedule``; the learning
    rates are constant). The run's final evaluation is kept as ``eval_<timesteps>.json`` and the
    extension is recorded in ``provenance.json``. Returns whether the run was extended (``False``
    when the configs are equal: nothing to do).
    """
    run_dir = Path(run_dir)
    config_path = run_dir / "config.json"
    if not config_path.exists():
        raise FileNotFoundError(f"{run_dir} holds no run to extend (no config.json)")
    saved = json.loads(config_path.read_text())
    new = config_as_saved(cfg)
    if saved == new:
        return False
    differing = sorted(k for k in set(saved) | set(new) if saved.get(k) != new.get(k))
    if differing != ["total_timesteps"]:
        raise ValueError(f"cannot extend {run_dir}: its config differs in {differing}, not only in total_timesteps")
    if new["total_timesteps"] < saved["total_timesteps"]:
        raise ValueError(
            f"cannot extend {run_dir} from {saved['total_timesteps']} to fewer steps ({new['total_timesteps']})"
        )
    if cfg.method == "schedule":
        raise ValueError(f"cannot extend {run_dir}: the schedule's ramp depends on total_timesteps")
    final = run_dir / "eval.json"
    if final.exists():
        timesteps = json.loads(final.read_text()).get("timesteps", saved["total_timesteps"])
        final.replace(run_dir / f"eval_{timesteps}.json")
    prov_path = run_dir / "provenance.json"
    prov = json.loads(prov_path.read_text()) if prov_path.exists() else {}
    prov.setdefault("extensions", []).append(
        {"from_total_timesteps": saved["total_timesteps"], "to_total_timesteps": new["total_timesteps"]}
    )
    write_json(prov_path, prov)
    write_json(config_path, cfg.to_dict())
    return True


def train(
    cfg: RunConfig, run_dir: str | Path, resume: bool = True, progress_bar: bool = False, extend: bool = False
) -> Run:
    """Train one run into ``run_dir`` and write its final evaluation ``eval.json``.

    :param extend: continue a run trained for fewer steps to ``cfg.total_timesteps`` (:func:`extend_run`).
    """
    from rtw.evaluate import final_evaluation

    if extend and (Path(run_dir) / "config.json").exists():
        extend_run(cfg, run_dir)
    run = Run(cfg, run_dir, progress_bar=progress_bar)
    if run.finished:
        run.check_config()
        return run
    model = run.train(resume=resume)
    result = final_evaluation(cfg, model, run.env)
    run.env.close()
    write_json(run.dir / "eval.json", result)
    return run
